//! Exclusive claims on a piece of work shared through a directory by any number of processes
//! (and threads): a claim is a lock file created with `create_new` (`O_EXCL`), holding the
//! holder's pid, host, start time and a nonce, kept fresh by a heartbeat and removed when the
//! claim is dropped.
//!
//! A lock whose holder is gone is stale and is taken over: on the same host when the holder's
//! process no longer exists (`/proc/<pid>`), on any host when its heartbeat is older than
//! [`STALE_AFTER`]. A lock file that is empty, not a holder's record or unreadable names no
//! holder: it is live while young (a holder may be writing it right now) and stale once its
//! modification time is older than [`STALE_AFTER`], like a silent heartbeat. The take-over itself is serialized by a second `create_new` file
//! (`<lock>.takeover`) and removes the lock only if it still holds the content judged stale, so
//! that two processes that both find a stale lock never both win.

use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

/// Interval at which a held claim refreshes its lock file's modification time.
pub const HEARTBEAT: Duration = Duration::from_secs(20);

/// A lock whose heartbeat is older than this is stale whatever its host (ten heartbeats: a
/// holder stalled that long, or on another host that died).
pub const STALE_AFTER: Duration = Duration::from_secs(200);

/// A take-over marker older than this is left over from a process that died while taking over,
/// and is removed.
const TAKEOVER_STALE: Duration = Duration::from_secs(30);

static NONCE_SEQ: AtomicU64 = AtomicU64::new(0);

/// Who holds a lock, as written in the lock file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Holder {
    /// Process id of the holder.
    pub pid: u32,
    /// Host name of the holder.
    pub host: String,
    /// When the claim was made, seconds since the Unix epoch.
    pub started_unix: u64,
    /// Unique per claim (pid, time, sequence).
    pub nonce: String,
}

impl std::fmt::Display for Holder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.pid == 0 && self.host == UNKNOWN_HOST {
            return write!(
                f,
                "an unnamed holder: the lock file {}; it is taken over once it is older than {} s",
                self.nonce,
                STALE_AFTER.as_secs()
            );
        }
        write!(f, "process {} on host {}", self.pid, self.host)
    }
}

/// The host of a [`Holder`] read from a lock file that names none.
const UNKNOWN_HOST: &str = "?";

impl Holder {
    /// The holder of a lock file that names none (`why` says what the file holds).
    fn unnamed(why: &str) -> Holder {
        Holder {
            pid: 0,
            host: UNKNOWN_HOST.into(),
            started_unix: 0,
            nonce: why.into(),
        }
    }
}

/// A lock file as read: its text, or, when it cannot be read, its length and modification
/// time (so that a take-over removes only the file that was judged).
#[derive(Debug, Clone, PartialEq)]
enum Seen {
    /// The content (lossy UTF-8).
    Text(String),
    /// An unreadable file's length and modification time.
    Unreadable(u64, Option<SystemTime>),
}

impl Seen {
    /// The holder the file names, if any.
    fn holder(&self) -> Option<Holder> {
        match self {
            Seen::Text(t) => serde_json::from_str(t).ok(),
            Seen::Unreadable(..) => None,
        }
    }

    /// What a file that names no holder holds, for messages.
    fn describe(&self) -> String {
        match self {
            Seen::Text(t) if t.trim().is_empty() => {
                "is empty (being written now, or left by a process killed while writing it)".into()
            }
            Seen::Text(_) => "does not hold a holder's record".into(),
            Seen::Unreadable(..) => "cannot be read".into(),
        }
    }
}

/// Read the lock file `path`: None when it does not exist.
fn look(path: &Path) -> Option<Seen> {
    match std::fs::read(path) {
        Ok(b) => Some(Seen::Text(String::from_utf8_lossy(&b).into_owned())),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
        Err(_) => {
            let m = std::fs::metadata(path).ok()?;
            Some(Seen::Unreadable(m.len(), m.modified().ok()))
        }
    }
}

/// This machine's host name (`/proc/sys/kernel/hostname`, `$HOSTNAME`, or `unknown`).
pub fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "unknown".into())
}

fn now_unix() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs())
}

/// Whether process `pid` of this host exists; `None` when this platform cannot tell (no
/// `/proc`).
fn pid_alive(pid: u32) -> Option<bool> {
    if !Path::new("/proc/self").exists() {
        return None;
    }
    Some(Path::new(&format!("/proc/{pid}")).exists())
}

/// A held claim: the lock file exists and names us; dropping it removes the file.
#[derive(Debug)]
pub struct Claim {
    path: PathBuf,
    holder: Holder,
    stop: Option<mpsc::Sender<()>>,
    heartbeat: Option<std::thread::JoinHandle<()>>,
}

impl Claim {
    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for Claim {
    fn drop(&mut self) {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        if let Some(h) = self.heartbeat.take() {
            let _ = h.join();
        }
        // remove the lock only while it is still ours (a holder judged stale and taken over
        // must not remove its successor's lock)
        if read_holder(&self.path).is_some_and(|h| h.nonce == self.holder.nonce) {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

/// What [`try_claim`] found.
#[derive(Debug)]
pub enum Attempt {
    /// The work is ours.
    Claimed(Claim),
    /// A live holder has it.
    Busy(Holder),
}

fn read_holder(path: &Path) -> Option<Holder> {
    let text = std::fs::read_to_string(path).ok()?;
    serde_json::from_str(&text).ok()
}

/// Why the lock at `path` (content `text`, parsed `holder`) is stale, or `None` if it is live.
fn stale_reason(path: &Path, holder: Option<&Holder>) -> Option<String> {
    let age = std::fs::metadata(path)
        .and_then(|m| m.modified())
        .ok()
        .and_then(|t| SystemTime::now().duration_since(t).ok())
        .unwrap_or_default();
    if let Some(h) = holder {
        if h.host == host_name() && h.pid != std::process::id() && pid_alive(h.pid) == Some(false) {
            return Some(format!("{h} no longer exists"));
        }
    }
    if age > STALE_AFTER {
        return Some(format!(
            "no heartbeat for {:.0} s (more than {} s)",
            age.as_secs_f64(),
            STALE_AFTER.as_secs()
        ));
    }
    None
}

fn io_err(path: &Path, e: std::io::Error) -> std::io::Error {
    std::io::Error::new(e.kind(), format!("{}: {e}", path.display()))
}

/// Remove the stale lock `path` if it still holds `seen`, serialized by `<path>.takeover`.
fn take_over(path: &Path, seen: &Seen) -> std::io::Result<()> {
    let marker = path.with_extension("lock.takeover");
    match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&marker)
    {
        Ok(_) => {
            if look(path).as_ref() == Some(seen) {
                let _ = std::fs::remove_file(path);
            }
            let _ = std::fs::remove_file(&marker);
            Ok(())
        }
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
            let old = std::fs::metadata(&marker)
                .and_then(|m| m.modified())
                .ok()
                .and_then(|t| SystemTime::now().duration_since(t).ok())
                .is_some_and(|a| a > TAKEOVER_STALE);
            if old {
                let _ = std::fs::remove_file(&marker);
            }
            Ok(())
        }
        Err(e) => Err(io_err(&marker, e)),
    }
}

/// Remove the lock file `path` if it exists and its holder is gone (a holder killed after its
/// work was finished but before it released the lock); returns whether it was removed.
pub fn clear_if_stale(path: &Path) -> bool {
    let Some(seen) = look(path) else {
        return false;
    };
    if stale_reason(path, seen.holder().as_ref()).is_none() {
        return false;
    }
    take_over(path, &seen).is_ok() && !path.exists()
}

/// Try to claim the work guarded by the lock file `path`: create it (with `create_new`), or
/// take it over when its holder is gone (the reason is passed to `on_stale`), or report the
/// live holder.
pub fn try_claim(path: &Path, mut on_stale: impl FnMut(&str)) -> std::io::Result<Attempt> {
    let mut last = None;
    for _ in 0..4 {
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)
        {
            Ok(mut f) => {
                let pid = std::process::id();
                let holder = Holder {
                    pid,
                    host: host_name(),
                    started_unix: now_unix(),
                    nonce: format!(
                        "{pid}-{}-{}",
                        SystemTime::now()
                            .duration_since(UNIX_EPOCH)
                            .map_or(0, |d| d.as_nanos()),
                        NONCE_SEQ.fetch_add(1, Ordering::Relaxed)
                    ),
                };
                let text = serde_json::to_string(&holder).map_err(std::io::Error::other)?;
                f.write_all(text.as_bytes())
                    .and_then(|()| f.sync_all())
                    .map_err(|e| io_err(path, e))?;
                let (tx, rx) = mpsc::channel::<()>();
                let p = path.to_path_buf();
                let heartbeat = std::thread::spawn(move || {
                    while let Err(mpsc::RecvTimeoutError::Timeout) = rx.recv_timeout(HEARTBEAT) {
                        if let Ok(f) = std::fs::OpenOptions::new().write(true).open(&p) {
                            let _ = f.set_modified(SystemTime::now());
                        }
                    }
                });
                return Ok(Attempt::Claimed(Claim {
                    path: path.to_path_buf(),
                    holder,
                    stop: Some(tx),
                    heartbeat: Some(heartbeat),
                }));
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                let Some(seen) = look(path) else {
                    continue; // released meanwhile: try again
                };
                let holder = seen.holder();
                match stale_reason(path, holder.as_ref()) {
                    Some(why) => {
                        let why = match &holder {
                            Some(_) => why,
                            None => format!("the lock file {}; {why}", seen.describe()),
                        };
                        on_stale(&why);
                        take_over(path, &seen)?;
                    }
                    None => {
                        // a lock being written right now has no content yet: a live holder
                        // until it is older than STALE_AFTER
                        last = Some(holder.unwrap_or_else(|| Holder::unnamed(&seen.describe())));
                        break;
                    }
                }
            }
            Err(e) => return Err(io_err(path, e)),
        }
    }
    match last {
        Some(h) => Ok(Attempt::Busy(h)),
        // four rounds of released or taken-over locks: report as busy and try again later
        None => Ok(Attempt::Busy(read_holder(path).unwrap_or_else(|| {
            Holder::unnamed("changed hands four times while it was read")
        }))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("gd_lock_{name}_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn claim_is_exclusive_and_released() {
        let d = tmp("excl");
        let p = d.join("a.lock");
        let a = try_claim(&p, |_| {}).unwrap();
        assert!(matches!(a, Attempt::Claimed(_)));
        match try_claim(&p, |_| {}).unwrap() {
            Attempt::Busy(h) => assert_eq!(h.pid, std::process::id()),
            Attempt::Claimed(_) => panic!("claimed twice"),
        }
        drop(a);
        assert!(!p.exists(), "released on drop");
        assert!(matches!(
            try_claim(&p, |_| {}).unwrap(),
            Attempt::Claimed(_)
        ));
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn lock_of_a_dead_process_is_taken_over() {
        let d = tmp("stale");
        let p = d.join("a.lock");
        let dead = Holder {
            pid: 999_999_999, // above any pid_max
            host: host_name(),
            started_unix: 0,
            nonce: "x".into(),
        };
        std::fs::write(&p, serde_json::to_string(&dead).unwrap()).unwrap();
        let mut why = String::new();
        let a = try_claim(&p, |w| why = w.to_string()).unwrap();
        assert!(matches!(a, Attempt::Claimed(_)), "{a:?}");
        assert!(
            why.contains("999999999") && why.contains("no longer exists"),
            "{why}"
        );
        // a lock of another host is not judged by its pid
        drop(a);
        let other = Holder {
            host: format!("{}-elsewhere", host_name()),
            ..dead
        };
        std::fs::write(&p, serde_json::to_string(&other).unwrap()).unwrap();
        assert!(matches!(try_claim(&p, |_| {}).unwrap(), Attempt::Busy(_)));
        // ... but by its heartbeat: silent for longer than STALE_AFTER, it is taken over
        let f = std::fs::OpenOptions::new().write(true).open(&p).unwrap();
        f.set_modified(SystemTime::now() - STALE_AFTER - Duration::from_secs(5))
            .unwrap();
        drop(f);
        let mut why = String::new();
        let a = try_claim(&p, |w| why = w.to_string()).unwrap();
        assert!(matches!(a, Attempt::Claimed(_)), "{a:?}");
        assert!(why.contains("no heartbeat"), "{why}");
        drop(a);
        std::fs::remove_dir_all(&d).unwrap();
    }

    /// Age the lock file `p` by more than [`STALE_AFTER`].
    fn age(p: &Path) {
        let f = std::fs::OpenOptions::new().write(true).open(p).unwrap();
        f.set_modified(SystemTime::now() - STALE_AFTER - Duration::from_secs(5))
            .unwrap();
    }

    #[test]
    fn an_empty_or_unreadable_lock_is_live_while_young_and_stale_after_the_usual_age() {
        let d = tmp("unnamed");
        let p = d.join("run.lock");
        for (content, what) in [
            (&b""[..], "is empty"),
            (&b"{\"pid\": 3"[..], "does not hold a holder's record"),
            (&[0xffu8, 0x00, 0xfe][..], "does not hold a holder's record"),
        ] {
            std::fs::write(&p, content).unwrap();
            match try_claim(&p, |_| {}).unwrap() {
                Attempt::Busy(h) => {
                    let s = h.to_string();
                    assert!(s.contains(what) && s.contains("200 s"), "{s}");
                }
                Attempt::Claimed(_) => panic!("a young unnamed lock was taken"),
            }
            age(&p);
            let mut why = String::new();
            let a = try_claim(&p, |w| why = w.to_string()).unwrap();
            assert!(matches!(a, Attempt::Claimed(_)), "{a:?}");
            assert!(why.contains(what) && why.contains("no heartbeat"), "{why}");
            drop(a);
            assert!(!p.exists());
        }
        // unreadable (no read permission; root reads anyway, so only where it is refused)
        std::fs::write(&p, b"x").unwrap();
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o000)).unwrap();
        if std::fs::read(&p).is_err() {
            assert!(matches!(try_claim(&p, |_| {}).unwrap(), Attempt::Busy(_)));
            std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o644)).unwrap();
            age(&p);
            std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o000)).unwrap();
            let mut why = String::new();
            let a = try_claim(&p, |w| why = w.to_string()).unwrap();
            assert!(matches!(a, Attempt::Claimed(_)), "{a:?}");
            assert!(why.contains("cannot be read"), "{why}");
        }
        let _ = std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o644));
        std::fs::remove_dir_all(&d).unwrap();
    }
}
