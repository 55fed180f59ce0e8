//! The engine's benchmarks: throughput on the paper's scenes ([`engine`], `bench_engine`), the
//! speed against LAMMPS on the same deck ([`lammps`], `bench_vs_lammps`), and one run on 1 and 2
//! threads against LAMMPS serial and on 2 MPI ranks ([`threads`], `bench_threads`).
//!
//! Every measurement runs in a fresh child process (the benchmark binary started again with
//! `--child <spec>`, which calls the measurement here and prints its result as JSON), so that
//! the peak memory is the scene's own and runs of different variants do not share caches or
//! allocators. Runs of the variants are interleaved (A B C A B C ...), so that a drift of the
//! shared machine's speed affects every variant alike, and medians are reported
//! ([`crate::util::stats::median`]).

pub mod engine;
pub mod lammps;
pub mod threads;

use crate::build::BuildOptions;
use crate::study::error::StudyError;
use serde::de::DeserializeOwned;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// A clap value parser for a count in `lo..=hi` (`--runs`, `--repeats`, ...): refuses other
/// values with the value and the range (clap adds the option).
pub fn count_in(lo: usize, hi: usize) -> impl Fn(&str) -> Result<usize, String> + Clone {
    move |s: &str| {
        let n: usize = s
            .trim()
            .parse()
            .map_err(|_| format!("`{s}` is not a whole number; allowed: {lo}..={hi}"))?;
        if (lo..=hi).contains(&n) {
            Ok(n)
        } else {
            Err(format!("{n} is out of range; allowed: {lo}..={hi}"))
        }
    }
}

/// Smallest and largest `--scale` of the benchmarks' simulated durations.
pub const SCALE_RANGE: (f64, f64) = (1e-3, 100.0);

/// A clap value parser for `--scale`: a finite number in [`SCALE_RANGE`].
pub fn scale_arg(s: &str) -> Result<f64, String> {
    let (lo, hi) = SCALE_RANGE;
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number; allowed: {lo}..={hi}"))?;
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(format!(
            "{v} is out of range; allowed: a finite number in {lo}..={hi}"
        ))
    }
}

/// Refuse to replace an existing results file `out` (such as a committed `report/bench/*.json`)
/// unless `overwrite`: checked before a benchmark starts, so that a run meant as a try does not
/// replace the committed figures.
pub fn check_out(out: &Path, overwrite: bool) -> Result<(), StudyError> {
    if out.exists() && !overwrite {
        return Err(StudyError::invalid(
            format!("--out {}", out.display()),
            "the file exists (committed results are kept): pass --overwrite to replace it, or \
             give another --out",
        ));
    }
    if out.is_dir() {
        return Err(StudyError::invalid(
            format!("--out {}", out.display()),
            "is a directory; expected a file name",
        ));
    }
    Ok(())
}

/// Refuse a measurement that is empty or not a finite positive number (`what` names it).
pub fn check_figure(what: &str, v: f64) -> Result<f64, StudyError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(StudyError::invalid(
            what.to_string(),
            format!("measured {v}: a result must be a finite number > 0 (nothing written)"),
        ))
    }
}

/// The crate's scene `experiments/scenes/<name>.toml` (absolute, from the build's manifest
/// directory, so that a benchmark runs from any working directory).
pub fn scene_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("experiments/scenes/{name}.toml"))
}

/// `/proc/loadavg`, trimmed (`n/a` where it cannot be read).
pub fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|_| "n/a".into())
}

/// Peak resident memory of this process (`VmHWM` of `/proc/self/status`), bytes; 0 where it
/// cannot be read.
pub fn peak_rss_bytes() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| {
                l.split_whitespace()
                    .nth(1)
                    .and_then(|v| v.parse::<u64>().ok())
            })
        })
        .map_or(0, |kb| kb * 1024)
}

/// Logical CPUs of the machine.
pub fn logical_cpus() -> usize {
    std::thread::available_parallelism().map_or(0, |n| n.get())
}

/// Build options of every benchmark: one thread, no `--force`.
pub fn single_thread() -> BuildOptions {
    BuildOptions {
        threads: 1,
        ..BuildOptions::default()
    }
}

/// Run `exe --child <spec>` and parse its stdout as JSON; returns the output and the child
/// process's wall time, s.
pub fn spawn_child<T: DeserializeOwned>(exe: &Path, spec: &str) -> Result<(T, f64), StudyError> {
    let t0 = Instant::now();
    let out = Command::new(exe)
        .arg("--child")
        .arg(spec)
        .output()
        .map_err(|e| {
            StudyError::external(
                exe.display().to_string(),
                format!("cannot start child: {e}"),
            )
        })?;
    let wall = t0.elapsed().as_secs_f64();
    if !out.status.success() {
        return Err(StudyError::external(
            exe.display().to_string(),
            format!(
                "child `{spec}` failed: {}",
                String::from_utf8_lossy(&out.stderr)
            ),
        ));
    }
    let v = serde_json::from_slice(&out.stdout).map_err(|e| {
        StudyError::external(exe.display().to_string(), format!("bad child output: {e}"))
    })?;
    Ok((v, wall))
}
