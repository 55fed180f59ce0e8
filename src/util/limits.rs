//! The machine's limits a run meets before it starts: the memory the process may still
//! allocate ([`memory_limit`]) and the free space of a file system ([`free_space`]); and the
//! parsing of the size options of the command lines ([`parse_size`]).
//!
//! The memory limit is the smallest of what this machine and this process allow (Linux):
//! `MemAvailable` of `/proc/meminfo`; the control group's `memory.max` less its
//! `memory.current` (cgroup v2); the address-space limit (`ulimit -v`, `RLIMIT_AS`) less the
//! process's `VmSize`; and the data limit (`RLIMIT_DATA`) less its `VmData`. A binary may set
//! its own limit instead (`--max-memory`), once, for the whole process
//! ([`set_memory_limit`]); the scene layer compares its expected memory with this limit before
//! any large allocation.

use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

/// The limit set by [`set_memory_limit`], bytes (0: none set, the machine's limit applies).
static MEMORY_OVERRIDE: AtomicU64 = AtomicU64::new(0);

/// A memory limit and where it comes from (for messages).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MemoryLimit {
    /// Bytes the process may still allocate.
    pub bytes: u64,
    /// Where the limit comes from: `--max-memory`, `MemAvailable of /proc/meminfo`, ...
    pub source: String,
}

impl std::fmt::Display for MemoryLimit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} ({})",
            crate::util::fs::human_bytes(self.bytes),
            self.source
        )
    }
}

/// Set the process's memory limit (the binaries' `--max-memory`); `None` returns to the
/// machine's limit.
pub fn set_memory_limit(bytes: Option<u64>) {
    let stored = match bytes {
        Some(b) => b.max(1),
        None => 0,
    };
    MEMORY_OVERRIDE.store(stored, Ordering::SeqCst);
}

/// The memory this process may still allocate: the limit set by [`set_memory_limit`], or else
/// [`machine_memory`].
pub fn memory_limit() -> MemoryLimit {
    match MEMORY_OVERRIDE.load(Ordering::SeqCst) {
        0 => machine_memory(),
        b => MemoryLimit {
            bytes: b,
            source: "set with --max-memory".into(),
        },
    }
}

/// A `key:   <number> kB` line of a `/proc` file, in bytes.
fn proc_kb(text: &str, key: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with(key))?;
    let kb: u64 = line[key.len()..]
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    kb.checked_mul(1024)
}

/// A resource limit of this process, bytes (None when unlimited or unknown).
fn rlimit(resource: libc::__rlimit_resource_t) -> Option<u64> {
    let mut r = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit writes one `rlimit` through a valid pointer to a local.
    let ok = unsafe { libc::getrlimit(resource, &mut r) } == 0;
    (ok && r.rlim_cur != libc::RLIM_INFINITY).then_some(r.rlim_cur)
}

/// The cgroup v2 memory left to this process's control group, bytes (None when unlimited or
/// unknown).
fn cgroup_memory() -> Option<u64> {
    let cg = std::fs::read_to_string("/proc/self/cgroup").ok()?;
    let rel = cg.lines().find_map(|l| l.strip_prefix("0::"))?.trim();
    let dir = Path::new("/sys/fs/cgroup").join(rel.trim_start_matches('/'));
    let max: u64 = std::fs::read_to_string(dir.join("memory.max"))
        .ok()?
        .trim()
        .parse()
        .ok()?;
    let current: u64 = std::fs::read_to_string(dir.join("memory.current"))
        .ok()
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or(0);
    Some(max.saturating_sub(current))
}

/// The smallest of the limits this machine and this process set (see the module's doc);
/// `u64::MAX` with the source `unknown` where none can be read.
pub fn machine_memory() -> MemoryLimit {
    let mut best = MemoryLimit {
        bytes: u64::MAX,
        source: "unknown: no limit could be read".into(),
    };
    let mut take = |bytes: Option<u64>, source: &str| {
        if let Some(b) = bytes {
            if b < best.bytes {
                best = MemoryLimit {
                    bytes: b,
                    source: source.into(),
                };
            }
        }
    };
    let meminfo = std::fs::read_to_string("/proc/meminfo").unwrap_or_default();
    take(
        proc_kb(&meminfo, "MemAvailable:"),
        "the machine's available memory, MemAvailable of /proc/meminfo",
    );
    take(
        cgroup_memory(),
        "the control group's memory.max less its memory.current",
    );
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    take(
        rlimit(libc::RLIMIT_AS).map(|l| l.saturating_sub(proc_kb(&status, "VmSize:").unwrap_or(0))),
        "the address-space limit (ulimit -v) less the process's VmSize",
    );
    take(
        rlimit(libc::RLIMIT_DATA)
            .map(|l| l.saturating_sub(proc_kb(&status, "VmData:").unwrap_or(0))),
        "the data-size limit (ulimit -d) less the process's VmData",
    );
    best
}

/// Bytes free for an unprivileged user on the file system holding `path` (`statvfs`:
/// `f_bavail x f_frsize`).
pub fn free_space(path: &Path) -> std::io::Result<u64> {
    use std::os::unix::ffi::OsStrExt;
    let c = std::ffi::CString::new(path.as_os_str().as_bytes())
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidInput, e))?;
    // SAFETY: an all-zero `statvfs` is a valid value of this plain C struct.
    let mut s: libc::statvfs = unsafe { std::mem::zeroed() };
    // SAFETY: `c` is a NUL-terminated path and `s` a valid, writable `statvfs`.
    if unsafe { libc::statvfs(c.as_ptr(), &mut s) } != 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok((s.f_bavail as u64).saturating_mul(s.f_frsize as u64))
}

/// Parse a size such as `4G`, `512M`, `2GiB`, `1.5e9` or `1000000` into bytes: a finite
/// number > 0 with an optional unit `k`, `M`, `G`, `T` (powers of 1000), `Ki`, `Mi`, `Gi`,
/// `Ti` (powers of 1024), each optionally followed by `B`; no unit means bytes.
pub fn parse_size(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let split = t
        .find(|c: char| c.is_ascii_alphabetic() && c != 'e' && c != 'E')
        .unwrap_or(t.len());
    let (num, unit) = t.split_at(split);
    let scale: f64 = match unit.trim() {
        "" | "B" => 1.0,
        "k" | "K" | "kB" | "KB" => 1e3,
        "M" | "MB" => 1e6,
        "G" | "GB" => 1e9,
        "T" | "TB" => 1e12,
        "Ki" | "KiB" => 1024.0,
        "Mi" | "MiB" => 1024.0 * 1024.0,
        "Gi" | "GiB" => 1024.0 * 1024.0 * 1024.0,
        "Ti" | "TiB" => 1024.0 * 1024.0 * 1024.0 * 1024.0,
        u => {
            return Err(format!(
                "unknown unit `{u}` in `{s}`: use k, M, G, T (powers of 1000) or Ki, Mi, Gi, Ti (powers of 1024), optionally followed by B"
            ))
        }
    };
    let x: f64 = num
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a size (a number with an optional unit, e.g. 4G)"))?;
    let b = x * scale;
    if !(b >= 1.0 && b < 2f64.powi(64)) {
        return Err(format!(
            "`{s}` = {b:e} bytes: must be in [1 B, 2^64 B) (e.g. 512M, 4G, 2GiB)"
        ));
    }
    Ok(b.round() as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_with_units() {
        assert_eq!(parse_size("4G"), Ok(4_000_000_000));
        assert_eq!(parse_size("2GiB"), Ok(2 << 30));
        assert_eq!(parse_size("512 MB"), Ok(512_000_000));
        assert_eq!(parse_size("1.5e3"), Ok(1500));
        assert_eq!(parse_size("100"), Ok(100));
        for bad in ["", "x", "4X", "-1G", "0", "nan", "inf", "1e30T"] {
            assert!(parse_size(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_machine_has_a_memory_limit_and_free_space() {
        let m = machine_memory();
        assert!(m.bytes > 0, "{m}");
        assert!(free_space(&std::env::temp_dir()).is_ok());
        assert!(free_space(Path::new("/no/such/dir/anywhere")).is_err());
    }
}
