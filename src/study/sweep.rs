//! Sweeps of independent runs for the experiment binaries: parallel, resumable, shardable.
//!
//! A sweep is a list of members (one simulation each), every member named by a stable key.
//! Each finished member's result is written atomically to `<dir>/<key>.json`; a sweep that is
//! interrupted and restarted reads those files back instead of running the members again.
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

/// What a sweep did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SweepStats {
    /// Members of this shard.
    pub members: usize,
    /// Members run now.
    pub ran: usize,
    /// Members whose result was already on disk.
    pub reused: usize,
}

fn member_path(dir: &Path, key: &str) -> Result<PathBuf, StudyError> {
    if key.is_empty()
        || !key
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
    {
        return Err(StudyError::MemberKey {
            key: key.to_string(),
        });
    }
    Ok(dir.join(format!("{key}.json")))
}

fn load<T: DeserializeOwned>(p: &Path) -> Option<T> {
    let text = std::fs::read_to_string(p).ok()?;
    serde_json::from_str(&text).ok()
}

/// Run this shard's members (reusing finished ones) and return `(index, key, output)` in
/// member order.
pub fn run_members<M: Member>(members: &[M], opts: &SweepOptions) -> SweepResult<M::Output> {
    std::fs::create_dir_all(&opts.dir).map_err(|e| StudyError::io("create", &opts.dir, e))?;
    let mine: Vec<usize> = (0..members.len()).filter(|&i| opts.shard.owns(i)).collect();
    let mut keys = std::collections::BTreeSet::new();
    for m in members {
        if !keys.insert(m.key()) {
            return Err(StudyError::DuplicateKey { key: m.key() });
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
    let work = |&i: &usize| -> Result<Done<M::Output>, StudyError> {
        let m = &members[i];
        let key = m.key();
        let p = member_path(&opts.dir, &key)?;
        if let Some(out) = load::<M::Output>(&p) {
            reused.fetch_add(1, Ordering::Relaxed);
            bar.skip(1);
            return Ok((i, key, out));
        }
        let out = m.run().map_err(|message| StudyError::Member {
            key: key.clone(),
            message,
        })?;
        let json = serde_json::to_string_pretty(&out).map_err(|source| StudyError::MemberJson {
            key: key.clone(),
            source,
        })?;
        crate::util::fs::write_atomic(&p, json.as_bytes())?;
        ran.fetch_add(1, Ordering::Relaxed);
        bar.inc(1);
        Ok((i, key, out))
    };
    let results: Vec<Result<Done<M::Output>, StudyError>> = if opts.threads > 1 {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(opts.threads)
            .build()?;
        pool.install(|| mine.par_iter().map(work).collect())
    } else {
        mine.iter().map(work).collect()
    };
    bar.finish();
    let mut out = Vec::with_capacity(results.len());
    for r in results {
        out.push(r?);
    }
    Ok((
        out,
        SweepStats {
            members: mine.len(),
            ran: ran.into_inner(),
            reused: reused.into_inner(),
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
        match load::<M::Output>(&p) {
            Some(o) => out.push((i, key, o)),
            None => missing.push(key),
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
