//! Sweeps of independent runs for the experiment binaries: parallel, resumable, shardable.
//!
//! A sweep is a list of members (one simulation each), every member named by a stable key.
//! Each finished member's result is written atomically to `<dir>/<key>.json`, sealed with its
//! key, the crate version and a checksum ([`crate::util::seal`]); a sweep that is interrupted
//! and restarted reads those files back (checked) instead of running the members again. While a
//! member runs it is claimed by `<dir>/<key>.lock` ([`crate::util::lock`]), so that any number
//! of processes can share one directory and each member is computed once.
//! `--shard k/n` runs only the members whose index `i` has `i % n == k` (0-based `k`), so that
//! a cluster job array can split a sweep; `--merge` then collects every member's file, in member
//! order, and fails naming the members still missing. Members run in parallel on a thread pool;
//! each member is deterministic on its own, and results are returned in member order, so the
//! output does not depend on the thread count.

use super::error::StudyError;
use crate::util::progress::{Display, Progress};
use rayon::prelude::*;
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A finished member: its index, key and output.
pub type Done<T> = (usize, String, T);

/// What [`run_members`] returns: this shard's finished members in order, and the counts.
pub type SweepResult<T> = Result<(Vec<Done<T>>, SweepStats), StudyError>;

/// One run of a sweep.
pub trait Member: Sync {
    /// The member's result, stored as `<key>.json`.
    type Output: Serialize + DeserializeOwned + Send;
    /// Stable, file-name-safe key (letters, digits, `-`, `_`, `.`).
    fn key(&self) -> String;
    /// Run the member; the error is reported as [`StudyError::Member`] with the key.
    fn run(&self) -> Result<Self::Output, String>;
}

/// Which slice of a sweep this process runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 0-based index of this shard.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl Shard {
    /// The whole sweep.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Parse `k/n` with `0 <= k < n`.
    pub fn parse(s: &str) -> Result<Shard, StudyError> {
        let bad = || StudyError::Shard {
            value: s.to_string(),
        };
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = k.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// Whether member `i` belongs to this shard.
    pub fn owns(&self, i: usize) -> bool {
        i % self.count == self.index
    }
}

/// How to run a sweep.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// Directory of the per-member result files.
    pub dir: PathBuf,
    /// The slice of the members this process runs.
    pub shard: Shard,
    /// Worker threads (members run in parallel; 0 or 1 means one at a time).
    pub threads: usize,
    /// Show progress on stderr: a bar on a terminal, otherwise a plain line every 10 s.
    pub progress: bool,
}

impl Default for SweepOptions {
    /// The whole sweep in the current directory, one thread, no progress.
    fn default() -> Self {
        SweepOptions {
            dir: PathBuf::from("."),
            shard: Shard::ALL,
            threads: 1,
            progress: false,
        }
    }
}

/// What a sweep did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SweepStats {
    /// Members of this shard.
    pub members: usize,
    /// Members run now.
    pub ran: usize,
    /// Members whose result was already on disk, or was written meanwhile by another process
    /// that held their claim.
    pub reused: usize,
    /// Of `reused`: members another process was running when this sweep reached them, whose
    /// result this sweep waited for.
    pub waited: usize,
    /// Stored results that could not be used (damaged, unsealed, another member's) and were
    /// recomputed: `key: reason`, in member order.
    pub recomputed: Vec<String>,
}

/// Interval at which a sweep looks again at the members other processes are running.
pub const WAIT_POLL: std::time::Duration = std::time::Duration::from_millis(500);

fn check_key(key: &str) -> Result<(), StudyError> {
    if key.is_empty()
        || !key
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
    {
        return Err(StudyError::MemberKey {
            key: key.to_string(),
        });
    }
    Ok(())
}

fn member_path(dir: &Path, key: &str) -> Result<PathBuf, StudyError> {
    check_key(key)?;
    Ok(dir.join(format!("{key}.json")))
}

/// The lock file that claims member `key` while it runs.
pub fn lock_path(dir: &Path, key: &str) -> Result<PathBuf, StudyError> {
    check_key(key)?;
    Ok(dir.join(format!("{key}.lock")))
}

/// A stored result as found on disk.
#[derive(Debug)]
pub enum Stored<T> {
    /// No file.
    Absent,
    /// A sealed result of this key whose checksum matches.
    Valid(T),
    /// A file that must not be used; the reason (damaged, unsealed, another key's result).
    Unusable(String),
}

/// Read the stored result of `key` at `p`, checked ([`crate::util::seal::open_json`]): only a
/// sealed file of this key whose checksum matches and whose content parses is used.
pub fn load_stored<T: DeserializeOwned>(p: &Path, key: &str) -> Stored<T> {
    let text = match std::fs::read_to_string(p) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Stored::Absent,
        Err(e) => return Stored::Unusable(format!("cannot be read: {e}")),
    };
    match crate::util::seal::open_json(&text, key) {
        Ok((content, _)) => match serde_json::from_str(content) {
            Ok(v) => Stored::Valid(v),
            Err(e) => Stored::Unusable(format!("its content is not a result of this sweep: {e}")),
        },
        Err(e) => Stored::Unusable(e.to_string()),
    }
}

/// Write `out` as the sealed result of `key` at `p` (atomically).
pub fn store<T: Serialize>(p: &Path, key: &str, out: &T) -> Result<(), StudyError> {
    let json = serde_json::to_string_pretty(out).map_err(|source| StudyError::MemberJson {
        key: key.to_string(),
        source,
    })?;
    crate::util::fs::write_atomic(p, crate::util::seal::seal_json(key, &json).as_bytes())?;
    Ok(())
}

/// Move an unusable stored result aside to `<key>.json.unusable` (kept for inspection, replaced
/// by the next one).
fn set_aside(p: &Path) {
    let mut to = p.as_os_str().to_owned();
    to.push(".unusable");
    let _ = std::fs::rename(p, PathBuf::from(to));
}

/// One attempt at a member: its result, or `None` while another process holds its claim.
enum Attempt<T> {
    Done(T),
    Busy(crate::util::lock::Holder),
}

/// Run this shard's members (reusing finished ones) and return `(index, key, output)` in
/// member order.
///
/// Any number of processes (and threads) may run the same sweep on one directory at once:
/// each member is claimed by a lock file `<key>.lock` ([`crate::util::lock`]) while it runs,
/// so it is computed once; a sweep skips the members another live process holds and, once its
/// own are done, waits for their results (or takes a member over when its holder dies). Stored
/// results are sealed ([`crate::util::seal`]): a damaged, unsealed or misplaced one is reported
/// (stderr and [`SweepStats::recomputed`]), moved aside to `<key>.json.unusable` and
/// recomputed.
pub fn run_members<M: Member>(members: &[M], opts: &SweepOptions) -> SweepResult<M::Output> {
    std::fs::create_dir_all(&opts.dir).map_err(|e| StudyError::io("create", &opts.dir, e))?;
    let mine: Vec<usize> = (0..members.len()).filter(|&i| opts.shard.owns(i)).collect();
    let mut keys = std::collections::BTreeSet::new();
    for m in members {
        let k = m.key();
        check_key(&k)?;
        if !keys.insert(k.clone()) {
            return Err(StudyError::DuplicateKey { key: k });
        }
    }
    let bar = Progress::new(
        "sweep",
        mine.len() as u64,
        "runs",
        "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} runs (eta {eta}) {msg}",
        if opts.progress {
            Display::Auto
        } else {
            Display::Hidden
        },
    );
    let reused = AtomicUsize::new(0);
    let ran = AtomicUsize::new(0);
    let waited = AtomicUsize::new(0);
    let recomputed = std::sync::Mutex::new(Vec::<(usize, String)>::new());
    let note = |i: usize, key: &str, p: &Path, why: &str| {
        let line = format!("{}: {why}; recomputing {key}", p.display());
        bar.note(&format!("warning: {line}"));
        if let Ok(mut r) = recomputed.lock() {
            r.push((i, format!("{key}: {why}")));
        }
    };
    let attempt = |i: usize, waiting: bool| -> Result<Attempt<M::Output>, StudyError> {
        let m = &members[i];
        let key = m.key();
        let p = member_path(&opts.dir, &key)?;
        let lock = lock_path(&opts.dir, &key)?;
        if let Stored::Valid(out) = load_stored::<M::Output>(&p, &key) {
            // a holder killed between storing the result and releasing its claim leaves the
            // lock behind: remove it
            if lock.exists() {
                crate::util::lock::clear_if_stale(&lock);
            }
            reused.fetch_add(1, Ordering::Relaxed);
            if waiting {
                waited.fetch_add(1, Ordering::Relaxed);
            }
            bar.skip(1);
            return Ok(Attempt::Done(out));
        }
        let claim = match crate::util::lock::try_claim(&lock, |why| {
            bar.note(&format!(
                "warning: {}: stale claim ({why}); taking {key} over",
                lock.display()
            ))
        })
        .map_err(|e| StudyError::io("claim", &lock, e))?
        {
            crate::util::lock::Attempt::Busy(h) => return Ok(Attempt::Busy(h)),
            crate::util::lock::Attempt::Claimed(c) => c,
        };
        // read again under the claim: another process may have finished the member between
        // the first look and the claim
        match load_stored::<M::Output>(&p, &key) {
            Stored::Valid(out) => {
                drop(claim);
                reused.fetch_add(1, Ordering::Relaxed);
                if waiting {
                    waited.fetch_add(1, Ordering::Relaxed);
                }
                bar.skip(1);
                return Ok(Attempt::Done(out));
            }
            Stored::Unusable(why) => {
                note(i, &key, &p, &why);
                set_aside(&p);
            }
            Stored::Absent => {}
        }
        let out = m.run().map_err(|message| StudyError::Member {
            key: key.clone(),
            message,
        })?;
        store(&p, &key, &out)?;
        drop(claim);
        ran.fetch_add(1, Ordering::Relaxed);
        bar.inc(1);
        Ok(Attempt::Done(out))
    };
    let pool = if opts.threads > 1 {
        Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(opts.threads)
                .build()?,
        )
    } else {
        None
    };
    let round = |todo: &[usize], waiting: bool| -> Vec<Result<Attempt<M::Output>, StudyError>> {
        match &pool {
            // one member per rayon job (`with_max_len(1)`): members differ in cost by up to
            // two orders of magnitude (claim_scaling's 60- to 1440-grain packings), and rayon's
            // default leaves of many members run serially to their end, so the last leaf kept
            // one core busy while the other stood idle (claim_scaling --full, 2 threads: its
            // last 9 runs on one core). The order of the results is the members' either way.
            Some(pool) => pool.install(|| {
                todo.par_iter()
                    .with_max_len(1)
                    .map(|&i| attempt(i, waiting))
                    .collect()
            }),
            None => todo.iter().map(|&i| attempt(i, waiting)).collect(),
        }
    };
    let mut done: Vec<Option<M::Output>> = (0..members.len()).map(|_| None).collect();
    let mut todo = mine.clone();
    let mut waiting = false;
    let mut first_error = None;
    while !todo.is_empty() {
        if waiting {
            std::thread::sleep(WAIT_POLL);
        }
        let results = round(&todo, waiting);
        let mut busy = Vec::new();
        let mut holders = Vec::new();
        for (r, &i) in results.into_iter().zip(&todo) {
            match r {
                Ok(Attempt::Done(out)) => done[i] = Some(out),
                Ok(Attempt::Busy(h)) => {
                    busy.push(i);
                    holders.push(h);
                }
                Err(e) => {
                    if first_error.is_none() {
                        first_error = Some(e);
                    }
                }
            }
        }
        if first_error.is_some() {
            break;
        }
        if !waiting && !busy.is_empty() {
            let mut who: Vec<String> = holders.iter().map(|h| h.to_string()).collect();
            who.sort();
            who.dedup();
            bar.note(&format!(
                "{} of {} members are being run by another sweep ({}); waiting for their results",
                busy.len(),
                mine.len(),
                who.join(", ")
            ));
        }
        todo = busy;
        waiting = true;
    }
    bar.finish();
    if let Some(e) = first_error {
        return Err(e);
    }
    let out: Vec<Done<M::Output>> = mine
        .iter()
        .filter_map(|&i| done[i].take().map(|o| (i, members[i].key(), o)))
        .collect();
    let mut notes = recomputed.into_inner().unwrap_or_default();
    notes.sort_by_key(|n| n.0);
    Ok((
        out,
        SweepStats {
            members: mine.len(),
            ran: ran.into_inner(),
            reused: reused.into_inner(),
            waited: waited.into_inner(),
            recomputed: notes.into_iter().map(|n| n.1).collect(),
        },
    ))
}

/// Collect every member's result from `dir` (after all shards ran), in member order.
pub fn merge<M: Member>(members: &[M], dir: &Path) -> Result<Vec<Done<M::Output>>, StudyError> {
    let mut out = Vec::with_capacity(members.len());
    let mut missing = Vec::new();
    for (i, m) in members.iter().enumerate() {
        let key = m.key();
        let p = member_path(dir, &key)?;
        match load_stored::<M::Output>(&p, &key) {
            Stored::Valid(o) => out.push((i, key, o)),
            Stored::Absent => missing.push(key),
            Stored::Unusable(why) => missing.push(format!("{key} ({why})")),
        }
    }
    if !missing.is_empty() {
        return Err(StudyError::Missing {
            dir: dir.to_path_buf(),
            missing,
            total: members.len(),
        });
    }
    Ok(out)
}
