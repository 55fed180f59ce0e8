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

use rayon::prelude::*;
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A finished member: its index, key and output.
pub type Done<T> = (usize, String, T);

/// What [`run_members`] returns: this shard's finished members in order, and the counts.
pub type SweepResult<T> = Result<(Vec<Done<T>>, SweepStats), String>;

/// One run of a sweep.
pub trait Member: Sync {
    type Output: Serialize + DeserializeOwned + Send;
    /// Stable, file-name-safe key (letters, digits, `-`, `_`, `.`).
    fn key(&self) -> String;
    /// Run the member.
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
    pub fn parse(s: &str) -> Result<Shard, String> {
        let bad = || format!("--shard `{s}`: expected k/n with integers 0 <= k < n, e.g. 0/4");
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
    pub shard: Shard,
    /// Worker threads (members run in parallel; 0 or 1 means one at a time).
    pub threads: usize,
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

fn member_path(dir: &Path, key: &str) -> Result<PathBuf, String> {
    if key.is_empty()
        || !key
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
    {
        return Err(format!("sweep member key `{key}` must be non-empty and use only letters, digits, `-`, `_`, `.`"));
    }
    Ok(dir.join(format!("{key}.json")))
}

fn load<T: DeserializeOwned>(p: &Path) -> Option<T> {
    let text = std::fs::read_to_string(p).ok()?;
    serde_json::from_str(&text).ok()
}

fn write_atomic(p: &Path, bytes: &[u8]) -> Result<(), String> {
    crate::util::fs::write_atomic(p, bytes).map_err(|e| e.to_string())
}

/// Run this shard's members (reusing finished ones) and return `(index, key, output)` in
/// member order.
pub fn run_members<M: Member>(members: &[M], opts: &SweepOptions) -> SweepResult<M::Output> {
    std::fs::create_dir_all(&opts.dir)
        .map_err(|e| format!("{}: cannot create: {e}", opts.dir.display()))?;
    let mine: Vec<usize> = (0..members.len()).filter(|&i| opts.shard.owns(i)).collect();
    let mut keys = std::collections::BTreeSet::new();
    for m in members {
        if !keys.insert(m.key()) {
            return Err(format!("two sweep members share the key `{}`", m.key()));
        }
    }
    let bar = if opts.progress {
        let b = indicatif::ProgressBar::new(mine.len() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} runs (eta {eta}) {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    let reused = AtomicUsize::new(0);
    let ran = AtomicUsize::new(0);
    let work = |&i: &usize| -> Result<Done<M::Output>, String> {
        let m = &members[i];
        let key = m.key();
        let p = member_path(&opts.dir, &key)?;
        if let Some(out) = load::<M::Output>(&p) {
            reused.fetch_add(1, Ordering::Relaxed);
            bar.inc(1);
            return Ok((i, key, out));
        }
        let out = m.run().map_err(|e| format!("sweep member `{key}`: {e}"))?;
        let json =
            serde_json::to_string_pretty(&out).map_err(|e| format!("sweep member `{key}`: {e}"))?;
        write_atomic(&p, json.as_bytes())?;
        ran.fetch_add(1, Ordering::Relaxed);
        bar.inc(1);
        Ok((i, key, out))
    };
    let results: Vec<Result<Done<M::Output>, String>> = if opts.threads > 1 {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(opts.threads)
            .build()
            .map_err(|e| format!("thread pool: {e}"))?;
        pool.install(|| mine.par_iter().map(work).collect())
    } else {
        mine.iter().map(work).collect()
    };
    bar.finish_and_clear();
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
pub fn merge<M: Member>(
    members: &[M],
    dir: &Path,
) -> Result<Vec<(usize, String, M::Output)>, String> {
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
        let shown: Vec<_> = missing.iter().take(10).cloned().collect();
        return Err(format!(
            "{}: {} of {} sweep members have no result yet (run the missing shards first): {}{}",
            dir.display(),
            missing.len(),
            members.len(),
            shown.join(", "),
            if missing.len() > 10 { ", ..." } else { "" }
        ));
    }
    Ok(out)
}
