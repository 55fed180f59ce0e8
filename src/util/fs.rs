//! Durable, atomic file writes: the one writer every output of the crate goes through.
//!
//! A file is written to a temporary name in the target's directory, flushed to disk, renamed
//! over the target, and the directory itself is flushed, so that after a crash the target holds
//! either its old or its new content, never a mix, and a rename that returned is durable.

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
    let io = |action: &'static str, p: &Path| {
        let p = p.to_path_buf();
        move |source| FsError::Io {
            action,
            path: p,
            source,
        }
    };
    {
        let mut f = std::fs::File::create(&tmp).map_err(io("create", &tmp))?;
        f.write_all(bytes).map_err(io("write", &tmp))?;
        f.sync_all().map_err(io("sync", &tmp))?;
    }
    std::fs::rename(&tmp, path).map_err(io("rename into", path))?;
    if let Ok(d) = std::fs::File::open(&dir) {
        let _ = d.sync_all();
    }
    Ok(())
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
}
