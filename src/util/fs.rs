//! Durable, atomic file writes: the one writer every output of the crate goes through; and the
//! one reader of the files a user hands in (scenes, CSV files, checkpoints).
//!
//! A file is written to a temporary name in the target's directory, flushed to disk, renamed
//! over the target, and the directory itself is flushed, so that after a crash the target holds
//! either its old or its new content, never a mix, and a rename that returned is durable. On
//! every error the temporary file is removed.
//!
//! An input is opened without blocking (`O_NONBLOCK`: a FIFO without a writer would block the
//! open forever), checked on the opened file to be a regular file (not a FIFO, a device such
//! as `/dev/zero`, a socket or a directory) no larger than the caller's cap, and read through
//! that cap, so that no input is read without bound ([`open_regular`], [`read_regular`]).

use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Counter that makes every temporary file name unique within the process.
static TMP_SEQ: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// Errors of the durable file writers.
#[derive(Debug, thiserror::Error)]
pub enum FsError {
    /// An I/O operation on `path` failed.
    #[error("cannot {action} `{path}`: {source}")]
    Io {
        /// What was being done (create, write, sync, rename).
        action: &'static str,
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// Serialization to JSON failed.
    #[error("cannot serialize JSON for `{path}`: {source}")]
    Json {
        /// The target file.
        path: PathBuf,
        /// The underlying error.
        source: serde_json::Error,
    },
}

/// Write `bytes` to `path` atomically: create the parent directory, write a temporary file
/// `.<name>.tmp.<pid>.<n>` (unique per call) next to the target, fsync it, rename it over `path`, and fsync the
/// directory (best effort on platforms that do not support it).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), FsError> {
    write_atomic_with(path, |f| f.write_all(bytes))
}

/// [`write_atomic`] with the content written by `fill` (the tests inject write failures here).
fn write_atomic_with(
    path: &Path,
    fill: impl FnOnce(&mut std::fs::File) -> std::io::Result<()>,
) -> Result<(), FsError> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::create_dir_all(&dir).map_err(|source| FsError::Io {
        action: "create directory",
        path: dir.clone(),
        source,
    })?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    // unique per process and per call, so that concurrent writers of the same target (threads
    // of one sweep, or several processes sharing a directory) never share a temporary file
    let seq = TMP_SEQ.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = dir.join(format!(".{name}.tmp.{}.{seq}", std::process::id()));
    let written = write_then_rename(&tmp, path, fill);
    if written.is_err() {
        // a full disk, a quota, a cut write: never leave the temporary file behind
        let _ = std::fs::remove_file(&tmp);
        return written;
    }
    if let Ok(d) = std::fs::File::open(&dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// Create `tmp`, fill it with `fill`, fsync it and rename it over `path` (the caller removes
/// `tmp` when this fails).
fn write_then_rename(
    tmp: &Path,
    path: &Path,
    fill: impl FnOnce(&mut std::fs::File) -> std::io::Result<()>,
) -> Result<(), FsError> {
    let io = |action: &'static str, p: &Path| {
        let p = p.to_path_buf();
        move |source| FsError::Io {
            action,
            path: p,
            source,
        }
    };
    let mut f = std::fs::File::create(tmp).map_err(io("create", tmp))?;
    fill(&mut f).map_err(io("write", tmp))?;
    f.sync_all().map_err(io("sync", tmp))?;
    drop(f);
    std::fs::rename(tmp, path).map_err(io("rename into", path))
}

/// What a file type is, for messages (`a FIFO (named pipe)`, `a character device`, ...).
fn kind_of(t: &std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if t.is_dir() {
        "a directory"
    } else if t.is_fifo() {
        "a FIFO (named pipe)"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_socket() {
        "a socket"
    } else if t.is_file() {
        "a regular file"
    } else {
        "not a regular file"
    }
}

/// A byte count for messages: `7.07 GB`, `512 B` (decimal units).
pub fn human_bytes(b: u64) -> String {
    let x = b as f64;
    for (unit, scale) in [("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)] {
        if x >= scale {
            return format!("{:.2} {unit}", x / scale);
        }
    }
    format!("{b} B")
}

/// Open `path` for reading if it is a regular file of at most `max_bytes` bytes; returns the
/// file and its length. The open does not block (`O_NONBLOCK`, which regular files ignore), and
/// the type and the size are those of the opened file (`fstat`), so a path swapped between a
/// check and the open cannot slip through. The errors (kind `InvalidInput` for a file that is
/// not regular or too large) say what the path is and the cap; `what` names the input in them
/// (`scene file`, `CSV file`, `checkpoint`).
pub fn open_regular(
    path: &Path,
    max_bytes: u64,
    what: &str,
) -> std::io::Result<(std::fs::File, u64)> {
    use std::os::unix::fs::OpenOptionsExt;
    let f = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)?;
    let meta = f.metadata()?;
    let t = meta.file_type();
    if !t.is_file() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!(
                "is {}, not a regular file: only regular files are read as a {what}",
                kind_of(&t)
            ),
        ));
    }
    let len = meta.len();
    if len > max_bytes {
        return Err(too_large(len, max_bytes, what));
    }
    Ok((f, len))
}

fn too_large(len: u64, max_bytes: u64, what: &str) -> std::io::Error {
    std::io::Error::new(
        std::io::ErrorKind::InvalidInput,
        format!(
            "has {len} bytes ({}); a {what} may have at most {max_bytes} bytes ({})",
            human_bytes(len),
            human_bytes(max_bytes)
        ),
    )
}

/// Read the regular file `path` whole, at most `max_bytes` bytes ([`open_regular`]; a file that
/// grows past the cap while it is read is refused too).
pub fn read_regular(path: &Path, max_bytes: u64, what: &str) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    let (f, len) = open_regular(path, max_bytes, what)?;
    let mut buf = Vec::with_capacity(len as usize);
    f.take(max_bytes.saturating_add(1)).read_to_end(&mut buf)?;
    if buf.len() as u64 > max_bytes {
        return Err(too_large(buf.len() as u64, max_bytes, what));
    }
    Ok(buf)
}

/// [`read_regular`] as UTF-8 text.
pub fn read_regular_string(path: &Path, max_bytes: u64, what: &str) -> std::io::Result<String> {
    String::from_utf8(read_regular(path, max_bytes, what)?).map_err(|e| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "is not UTF-8 text (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            ),
        )
    })
}

/// Serialize `value` as pretty JSON (trailing newline) and write it atomically.
pub fn write_json_atomic<T: Serialize>(path: &Path, value: &T) -> Result<(), FsError> {
    let mut s = serde_json::to_string_pretty(value).map_err(|source| FsError::Json {
        path: path.to_path_buf(),
        source,
    })?;
    s.push('\n');
    write_atomic(path, s.as_bytes())
}

/// Write a CSV file atomically: one header line, then one line per row. Values are written
/// as given (callers format numbers, e.g. with `{:e}` or `{}` for round-trip precision);
/// fields containing a comma, quote or newline are quoted.
pub fn write_csv_atomic(path: &Path, header: &[&str], rows: &[Vec<String>]) -> Result<(), FsError> {
    let mut s = String::new();
    let quote = |f: &str| {
        if f.contains([',', '"', '\n']) {
            format!("\"{}\"", f.replace('"', "\"\""))
        } else {
            f.to_string()
        }
    };
    s.push_str(
        &header
            .iter()
            .map(|h| quote(h))
            .collect::<Vec<_>>()
            .join(","),
    );
    s.push('\n');
    for r in rows {
        s.push_str(&r.iter().map(|f| quote(f)).collect::<Vec<_>>().join(","));
        s.push('\n');
    }
    write_atomic(path, s.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_roundtrip() {
        let dir = std::env::temp_dir().join(format!("gd_harness_{}", std::process::id()));
        let p = dir.join("sub").join("x.csv");
        write_csv_atomic(
            &p,
            &["a", "b"],
            &[vec!["1".into(), "x,y".into()], vec!["2".into(), "3".into()]],
        )
        .unwrap();
        let s = std::fs::read_to_string(&p).unwrap();
        assert_eq!(s, "a,b\n1,\"x,y\"\n2,3\n");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    fn leftovers(dir: &Path) -> Vec<String> {
        std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(".tmp."))
            .collect()
    }

    #[test]
    fn a_failed_write_leaves_no_temporary_file() {
        let dir = std::env::temp_dir().join(format!("gd_fs_fail_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let target = dir.join("checkpoint.bin");
        std::fs::write(&target, b"old").unwrap();
        // the injected failure: part of the bytes written, then the error a full disk gives
        let e = write_atomic_with(&target, |f| {
            f.write_all(b"hal")?;
            Err(std::io::Error::from_raw_os_error(libc::ENOSPC))
        })
        .unwrap_err();
        assert!(e.to_string().contains("cannot write"), "{e}");
        assert_eq!(leftovers(&dir), Vec::<String>::new());
        // a rename that fails (a directory in the target's place) leaves nothing either
        let blocked = dir.join("blocked");
        std::fs::create_dir_all(blocked.join("inside")).unwrap();
        let e = write_atomic(&blocked, b"new").unwrap_err();
        assert!(e.to_string().contains("rename"), "{e}");
        assert_eq!(leftovers(&dir), Vec::<String>::new());
        assert_eq!(std::fs::read(&target).unwrap(), b"old");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn only_regular_files_within_the_cap_are_read() {
        let dir = std::env::temp_dir().join(format!("gd_fs_read_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.toml");
        std::fs::write(&p, "x = 1\n").unwrap();
        assert_eq!(read_regular_string(&p, 6, "scene file").unwrap(), "x = 1\n");
        let e = read_regular(&p, 5, "scene file").unwrap_err();
        assert!(
            e.to_string()
                .contains("has 6 bytes (6 B); a scene file may have at most 5 bytes"),
            "{e}"
        );
        let e = read_regular(&dir, 100, "scene file").unwrap_err();
        assert!(e.to_string().contains("is a directory"), "{e}");
        let e = read_regular(Path::new("/dev/zero"), 100, "CSV file").unwrap_err();
        assert!(
            e.to_string()
                .contains("is a character device, not a regular file"),
            "{e}"
        );
        std::fs::write(&p, [0xffu8, 0xfe]).unwrap();
        let e = read_regular_string(&p, 100, "scene file").unwrap_err();
        assert!(e.to_string().contains("not UTF-8"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
