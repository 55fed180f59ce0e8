//! The sweep driver and outputs shared by `claim_symmetry`, `claim_mirror` and
//! `claim_fluidization` (`claim_sliding` and `explore_layouts` use its configuration and
//! summary writer).
//!
//! Each run's result is kept in `<runs-dir>/<family>/<key>.json` (see [`crate::study::sweep`]): a
//! sweep that is interrupted (Ctrl-C, crash, time limit) and restarted runs only the members
//! that have no result yet, and two claims that need the same run (same scene, `Gamma`, seed,
//! windows) share it. A [`SweepConfig::shard`] runs one slice for a cluster job array and writes
//! no summary; [`SweepConfig::merge`] collects all slices and writes it. The command line that
//! fills a [`SweepConfig`] lives with the binaries (`experiments/cli/mod.rs`).
//!
//! The quick default writes its report under [`QUICK_REPORT_ROOT`]`/<claim>/`, so that running it
//! never overwrites the committed full-size results of [`REPORT_ROOT`]`/<claim>/`, which only
//! `--full` (the paper's size) writes.

use super::run::{DemRun, Point, Probes, RunResult, Timing};
use crate::scene::{num, Scene};
use crate::study::error::StudyError;
use crate::study::sweep::{self, Shard, SweepOptions};
use crate::util::plot::{save_png, Figure, Series};
use crate::verdict::{Check, ClaimReport, Verdict};
use serde_json::json;
use std::path::{Path, PathBuf};

/// Report root of the `--full` runs: the committed results, `report/<claim>/`.
pub const REPORT_ROOT: &str = "report";
/// Report root of the quick default, `report/quick/<claim>/` (ignored by git).
pub const QUICK_REPORT_ROOT: &str = "report/quick";
/// Default directory of the per-run results.
pub const RUNS_DIR: &str = "target/claim-runs";
/// Default directory of the scene files.
pub const SCENES_DIR: &str = "experiments/scenes";

/// Largest `--time` and `--transient`, simulated seconds (about 28 h of simulated time, far
/// beyond the paper's windows of tens to hundreds of seconds).
pub const MAX_RUN_SECONDS: f64 = 1e5;
/// Largest `--threads`.
pub const MAX_THREADS: usize = 1024;
/// Largest `--seeds` (realizations per family and `Gamma`).
pub const MAX_REALIZATIONS: usize = 100_000;

/// How a DEM claim runs its sweep and where it writes: the command line's choices as plain
/// data (the binaries' `--full`, `--gammas`, ... options fill it).
#[derive(Debug, Clone, PartialEq)]
pub struct SweepConfig {
    /// The paper's size instead of the quick default.
    pub full: bool,
    /// Override of the `Gamma` grid.
    pub gammas: Option<Vec<f64>>,
    /// Override of the number of realizations (seeds `first_seed`, `first_seed + 1`, ...).
    pub seeds: Option<usize>,
    /// First seed of the realizations.
    pub first_seed: u64,
    /// Override of the measured time per run, simulated seconds.
    pub time: Option<f64>,
    /// Override of the discarded transient per run, simulated seconds.
    pub transient: Option<f64>,
    /// Override of the block length of the block averages, s.
    pub block: Option<f64>,
    /// Runs in parallel (0: one per core). Results do not depend on it.
    pub threads: usize,
    /// Run only this slice and write no summary.
    pub shard: Option<Shard>,
    /// Collect the results of all slices (run nothing) and write the summary.
    pub merge: bool,
    /// Directory of the per-run results.
    pub runs_dir: PathBuf,
    /// Report root (the claim writes `<report>/<claim>/`); `None`: [`REPORT_ROOT`] with `full`,
    /// [`QUICK_REPORT_ROOT`] without.
    pub report: Option<PathBuf>,
    /// Directory of the scene files.
    pub scenes: PathBuf,
    /// Progress on stderr (a bar on a terminal, plain lines otherwise).
    pub progress: bool,
    /// Re-run this many finished runs and check them bit for bit against the stored results.
    pub verify: usize,
    /// The reading of the ordered layouts (`--reading`; ordered claims only; `None`: the
    /// default reading).
    pub reading: Option<String>,
}

impl Default for SweepConfig {
    fn default() -> Self {
        SweepConfig {
            full: false,
            gammas: None,
            seeds: None,
            first_seed: 1,
            time: None,
            transient: None,
            block: None,
            threads: 0,
            shard: None,
            merge: false,
            runs_dir: PathBuf::from(RUNS_DIR),
            report: None,
            scenes: PathBuf::from(SCENES_DIR),
            progress: true,
            verify: 0,
            reading: None,
        }
    }
}

/// What a sweep covers.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The `Gamma` grid.
    pub gammas: Vec<f64>,
    /// The realizations' seeds.
    pub seeds: Vec<u64>,
    /// Windows of every run.
    pub timing: Timing,
}

/// A claim's default and `--full` plans, before the command line's overrides.
#[derive(Debug, Clone)]
pub struct Sizes {
    /// Quick default: `Gamma` grid.
    pub gammas: Vec<f64>,
    /// Quick default: realizations.
    pub seeds: usize,
    /// Quick default: windows.
    pub timing: Timing,
    /// `--full`: `Gamma` grid.
    pub full_gammas: Vec<f64>,
    /// `--full`: realizations.
    pub full_seeds: usize,
    /// `--full`: windows.
    pub full_timing: Timing,
}

/// A `Gamma` grid for `--help`: the values, or `n values in lo-hi` beyond eight.
pub fn gammas_text(g: &[f64]) -> String {
    if g.len() > 8 {
        let lo = g.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = g.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        return format!("{} values in {lo}-{hi}", g.len());
    }
    let v: Vec<String> = g.iter().map(|x| x.to_string()).collect();
    v.join(", ")
}

impl Sizes {
    /// `--help`'s sizes, from the plans themselves: `Default: Gamma ..., n <seeds>, ... --full:
    /// ...`; `seeds` names the realizations (`pour seeds`, `velocity seeds`).
    pub fn help(&self, seeds: &str) -> String {
        let t = &self.timing;
        let f = &self.full_timing;
        format!(
            "Default: Gamma {}, {} {seeds}, {} s transient and {} s measured per run in {} s blocks. \
             --full: Gamma {}, {} {seeds}, {} s transient and {} s measured.",
            gammas_text(&self.gammas),
            self.seeds,
            t.transient,
            t.measure,
            t.block,
            gammas_text(&self.full_gammas),
            self.full_seeds,
            f.transient,
            f.measure
        )
    }
}

/// `--help`'s list of the checks: every check's name and criterion, as the claim decides them
/// (the checks computed on no runs, so that the criteria come from the code, constants
/// formatted in).
pub fn checks_help(checks: &[Check]) -> String {
    let mut s = String::from("Checks, each decided by a rule fixed before any run:");
    for c in checks {
        s.push_str(&format!("\n- {}: {}", c.name, c.criterion));
    }
    s
}

/// `--help`'s note on resuming and splitting a sweep whose runs live in `<runs-dir>/<dir>`.
pub fn resume_help(dir: &str) -> String {
    format!(
        "Interrupted sweeps resume from the finished runs in --runs-dir/{dir}; --shard k/n and --merge \
         split a sweep over a job array; --verify N re-runs N finished runs against their stored results."
    )
}

impl SweepConfig {
    /// The plan after `full` and the overrides, validated.
    pub fn plan(&self, s: &Sizes) -> Result<Plan, StudyError> {
        let (g, n, mut t) = if self.full {
            (s.full_gammas.clone(), s.full_seeds, s.full_timing)
        } else {
            (s.gammas.clone(), s.seeds, s.timing)
        };
        let gammas = self.gammas.clone().unwrap_or(g);
        if gammas.is_empty() {
            return Err(StudyError::invalid("--gammas", "give at least one value"));
        }
        for &x in &gammas {
            if !(0.0..=100.0).contains(&x) {
                return Err(StudyError::invalid(
                    "--gammas",
                    format!("{x} is outside [0, 100]"),
                ));
            }
        }
        let n = self.seeds.unwrap_or(n);
        if n == 0 {
            return Err(StudyError::invalid(
                "--seeds 0",
                "need at least one realization",
            ));
        }
        if n > MAX_REALIZATIONS {
            return Err(StudyError::invalid(
                format!("--seeds {n}"),
                format!("must be in 1..={MAX_REALIZATIONS}"),
            ));
        }
        let max_seed = crate::scene::MAX_SEED;
        let last = self
            .first_seed
            .checked_add(n as u64 - 1)
            .filter(|&l| l <= max_seed);
        if last.is_none() {
            return Err(StudyError::invalid(
                format!("--first-seed {} --seeds {n}", self.first_seed),
                format!(
                    "the seeds must stay in 0..={max_seed} (scene seeds are TOML integers): the first seed may be at most {}",
                    max_seed - (n as u64 - 1)
                ),
            ));
        }
        if self.threads > MAX_THREADS {
            return Err(StudyError::invalid(
                format!("--threads {}", self.threads),
                format!("must be in 0..={MAX_THREADS} (0: one per core)"),
            ));
        }
        if let Some(v) = self.time {
            if !(v > 0.0 && v <= MAX_RUN_SECONDS) {
                return Err(StudyError::invalid(
                    format!("--time {}", num(v)),
                    format!("must be in (0, {}] simulated seconds", num(MAX_RUN_SECONDS)),
                ));
            }
            t.measure = v;
        }
        if let Some(v) = self.transient {
            if !(0.0..=MAX_RUN_SECONDS).contains(&v) {
                return Err(StudyError::invalid(
                    format!("--transient {}", num(v)),
                    format!("must be in [0, {}] simulated seconds", num(MAX_RUN_SECONDS)),
                ));
            }
            t.transient = v;
        }
        if let Some(v) = self.block {
            if !(v >= t.sample && v <= MAX_RUN_SECONDS) {
                return Err(StudyError::invalid(
                    format!("--block {}", num(v)),
                    format!(
                        "must be in [{}, {}] s (at least the sampling interval) and at most half of the measured time",
                        num(t.sample),
                        num(MAX_RUN_SECONDS)
                    ),
                ));
            }
            t.block = v;
        }
        if !(t.block > 0.0 && t.measure >= 2.0 * t.block && t.transient >= 0.0) {
            return Err(StudyError::invalid(
                format!(
                    "--time {} / --block {} / --transient {}",
                    t.measure, t.block, t.transient
                ),
                "need block > 0, time >= 2 blocks, transient >= 0",
            ));
        }
        Ok(Plan {
            gammas,
            seeds: (0..n as u64).map(|i| self.first_seed + i).collect(),
            timing: t,
        })
    }

    /// Load `<scenes>/<name>.toml`, validated.
    pub fn scene(&self, name: &str) -> Result<Scene, StudyError> {
        let p = self.scenes.join(format!("{name}.toml"));
        if !p.exists() {
            return Err(StudyError::SceneNotFound { path: p });
        }
        Ok(crate::scene::load_scene(&p)?.into_scene())
    }

    /// The report root: `report` if given, else [`REPORT_ROOT`] for `full` and
    /// [`QUICK_REPORT_ROOT`] for the quick default.
    pub fn report_root(&self) -> PathBuf {
        match &self.report {
            Some(r) => r.clone(),
            None if self.full => PathBuf::from(REPORT_ROOT),
            None => PathBuf::from(QUICK_REPORT_ROOT),
        }
    }

    /// The directory claim `claim` writes: `<report root>/<claim>`.
    pub fn report_dir(&self, claim: &str) -> PathBuf {
        self.report_root().join(claim)
    }

    /// Worker threads: `threads`, or one per core when it is 0.
    pub fn worker_threads(&self) -> usize {
        if self.threads == 0 {
            std::thread::available_parallelism().map_or(1, |n| n.get())
        } else {
            self.threads
        }
    }
}

/// The members of a sweep: every `(family, Gamma, seed)` in that order, each measuring what
/// `probes(Gamma)` asks for.
pub fn members(
    families: &[(String, Scene)],
    plan: &Plan,
    probes: impl Fn(f64) -> Probes,
) -> Result<Vec<DemRun>, StudyError> {
    let mut out = Vec::new();
    for (label, scene) in families {
        for &g in &plan.gammas {
            for &s in &plan.seeds {
                out.push(
                    DemRun::new(label, scene, g, s, plan.timing, probes(g))
                        .map_err(StudyError::Claim)?,
                );
            }
        }
    }
    Ok(out)
}

/// A stored result whose wall-clock and CPU times (which differ from run to run) can be
/// cleared, so that a re-run compares with it bit for bit (`--verify`).
pub trait Timed {
    /// The result with its times zeroed (or dropped).
    fn without_times(&self) -> Self;
}

impl Timed for RunResult {
    fn without_times(&self) -> Self {
        RunResult {
            wall_seconds: 0.0,
            cpu_seconds: None,
            ..self.clone()
        }
    }
}

/// What [`run`] did.
pub enum Outcome<T = RunResult> {
    /// A `--shard` slice finished; nothing to decide yet.
    Shard {
        /// Members run now.
        ran: usize,
        /// Members whose result was already stored.
        reused: usize,
        /// Members of the slice.
        members: usize,
    },
    /// All results are available, in member order.
    Complete {
        /// One result per member, in member order.
        results: Vec<T>,
        /// Members run now.
        ran: usize,
        /// Members whose result was already stored.
        reused: usize,
    },
}

/// The results of a complete sweep, in member order, and what ran.
#[derive(Debug, Clone)]
pub struct Complete<T = RunResult> {
    /// One result per member, in member order.
    pub results: Vec<T>,
    /// Members run by this invocation.
    pub ran: usize,
    /// Members whose result was already stored.
    pub reused: usize,
}

impl<T> Outcome<T> {
    /// The results of a complete sweep as `(results, ran, reused)`; after a `--shard` slice,
    /// `None`, having printed `<claim>: shard done: ...` (what every claim binary says then).
    pub fn into_complete(self, claim: &str) -> Option<(Vec<T>, usize, usize)> {
        match self {
            Outcome::Shard {
                ran,
                reused,
                members,
            } => {
                println!(
                    "{claim}: shard done: {members} runs ({ran} run now, {reused} already done); \
                     run with --merge once every shard has finished"
                );
                None
            }
            Outcome::Complete {
                results,
                ran,
                reused,
            } => Some((results, ran, reused)),
        }
    }
}

/// Re-run `n` members spread evenly over `members` and compare with `results` (same order),
/// as the JSON they are stored as (so that NaN, stored as null, equals NaN), times aside
/// ([`Timed`]); the error names every member that differs.
pub fn verify<M>(members: &[M], results: &[M::Output], n: usize) -> Result<usize, StudyError>
where
    M: sweep::Member,
    M::Output: Timed + Sync,
{
    let n = n.min(members.len());
    let picks: Vec<usize> = (0..n).map(|k| k * members.len() / n.max(1)).collect();
    let checked: Vec<Result<bool, StudyError>> = {
        use rayon::prelude::*;
        picks
            .par_iter()
            .with_max_len(1)
            .map(|&i| {
                let again = members[i].run().map_err(StudyError::Claim)?;
                let stored = &results[i];
                Ok(serde_json::to_string(&again.without_times()).ok()
                    == serde_json::to_string(&stored.without_times()).ok())
            })
            .collect()
    };
    let mut differ = Vec::new();
    for (r, &i) in checked.into_iter().zip(&picks) {
        if !r? {
            differ.push(members[i].key());
        }
    }
    if differ.is_empty() {
        Ok(n)
    } else {
        Err(StudyError::Verify { differ, checked: n })
    }
}

/// Run (or merge) the sweep in `<runs-dir>/<family_dir>`; with `verify > 0`, re-run that many
/// of the finished members and compare.
pub fn run<M>(
    members: &[M],
    cfg: &SweepConfig,
    family_dir: &str,
) -> Result<Outcome<M::Output>, StudyError>
where
    M: sweep::Member,
    M::Output: Timed + Sync,
{
    let out = run_sweep(members, cfg, family_dir)?;
    if let (Outcome::Complete { results, .. }, true) = (&out, cfg.verify > 0) {
        let n = verify(members, results, cfg.verify)?;
        eprintln!("--verify: {n} re-run members match their stored results bit for bit");
    }
    Ok(out)
}

/// [`run`] of DEM members in `<runs-dir>/<family_dir>`; a `--merge` that finds runs missing
/// there re-decides from the committed per-run records of `claim`
/// (`<report>/<claim>/runs_v2.jsonl`, `report/RULES_V2.md` section 8) when they hold every
/// member, all of them taken from the records ([`super::run::RunRecord::to_result`]; the claim
/// then keeps the figures that need the runs' time series as committed); otherwise the missing
/// runs are the error.
pub fn run_or_records(
    claim: &str,
    members: &[super::run::DemRun],
    cfg: &SweepConfig,
    family_dir: &str,
) -> Result<Outcome, StudyError> {
    run_or_records_with(claim, members, cfg, family_dir, |r| Some(r.to_result()))
}

/// [`run_or_records`] for any member kind: `rebuild` makes a member's output from its record
/// (`None`: the record cannot stand in for it, and the runs stay missing).
pub fn run_or_records_with<M>(
    claim: &str,
    members: &[M],
    cfg: &SweepConfig,
    family_dir: &str,
    rebuild: impl Fn(&super::run::RunRecord) -> Option<M::Output>,
) -> Result<Outcome<M::Output>, StudyError>
where
    M: sweep::Member,
    M::Output: Timed + Sync,
{
    match run(members, cfg, family_dir) {
        Err(StudyError::Missing {
            dir,
            missing,
            total,
        }) if cfg.merge => {
            let keys: Vec<String> = members.iter().map(|m| m.key()).collect();
            let rebuilt = super::run::record::records_of_claim(&cfg.report_root(), claim, &keys)?
                .and_then(|(recs, path)| {
                    Some((recs.iter().map(&rebuild).collect::<Option<Vec<_>>>()?, path))
                });
            match rebuilt {
                Some((results, path)) => {
                    eprintln!(
                        "{claim}: {} of {total} runs are not in {}: every run re-decided from the \
                         committed records {} (report/RULES_V2.md 8; the figures that need time \
                         series are kept as committed)",
                        missing.len(),
                        dir.display(),
                        path.display()
                    );
                    Ok(Outcome::Complete {
                        results,
                        ran: 0,
                        reused: members.len(),
                    })
                }
                None => Err(StudyError::Missing {
                    dir,
                    missing,
                    total,
                }),
            }
        }
        other => other,
    }
}

/// [`complete`] of DEM members through [`run_or_records`]: a `--merge` without the runs
/// re-decides from the claim's committed records.
pub fn complete_dem(
    claim: &str,
    members: &[super::run::DemRun],
    cfg: &SweepConfig,
    family_dir: &str,
    what: &str,
) -> Result<Option<Complete>, StudyError> {
    complete_with(claim, members, cfg, family_dir, what, |r| {
        Some(r.to_result())
    })
}

/// [`complete`] through [`run_or_records_with`]: a `--merge` without the runs re-decides from
/// the claim's committed records, each member's output rebuilt by `rebuild`.
pub fn complete_with<M>(
    claim: &str,
    members: &[M],
    cfg: &SweepConfig,
    family_dir: &str,
    what: &str,
    rebuild: impl Fn(&super::run::RunRecord) -> Option<M::Output>,
) -> Result<Option<Complete<M::Output>>, StudyError>
where
    M: sweep::Member,
    M::Output: Timed + Sync,
{
    eprintln!("{claim}: {} runs ({what})", members.len());
    Ok(completed(
        claim,
        run_or_records_with(claim, members, cfg, family_dir, rebuild)?,
    ))
}

/// The results of a complete sweep, `None` after a `--shard` slice (having said so).
fn completed<T>(claim: &str, outcome: Outcome<T>) -> Option<Complete<T>> {
    outcome
        .into_complete(claim)
        .map(|(results, ran, reused)| Complete {
            results,
            ran,
            reused,
        })
}

/// A figure a merge from the records cannot redraw (it needs the runs' time series): kept
/// as committed when `dir` has it, its caption saying so; left out when it has not.
pub fn kept_figure(dir: &Path, name: &str, caption: &str) -> Vec<(String, String)> {
    if dir.join(name).exists() {
        vec![(
            name.to_string(),
            format!("{caption} (kept as committed: its time series are not in the per-run records this merge re-decided from)"),
        )]
    } else {
        Vec::new()
    }
}

/// Write the per-run records of `claim` (`<report>/<claim>/runs_v2.jsonl`, `report/RULES_V2.md`
/// section 8): one [`super::run::RunRecord`] per member, in member order, with the claim's
/// per-run analysis `derived` of each result.
pub fn write_records(
    cfg: &SweepConfig,
    claim: &str,
    members: &[super::run::DemRun],
    results: &[RunResult],
    derived: impl Fn(&RunResult) -> Option<serde_json::Value>,
) -> Result<(), StudyError> {
    let records: Vec<super::run::RunRecord> = members
        .iter()
        .zip(results)
        .map(|(m, r)| super::run::RunRecord::of(m, r).with_derived(derived(r)))
        .collect();
    write_record_file(cfg, claim, &records)
}

/// Write `records` as `<report>/<claim>/runs_v2.jsonl` (sealed; a claim sharing another's
/// sweep writes none when that claim's file holds them, [`super::run::record::write_claim`]).
pub fn write_record_file(
    cfg: &SweepConfig,
    claim: &str,
    records: &[super::run::RunRecord],
) -> Result<(), StudyError> {
    super::run::record::write_claim(&cfg.report_root(), claim, records).map(|_| ())
}

/// [`run`] for a claim: prints `<claim>: <n> runs (<what>)` first, then runs (or merges, and
/// verifies) the sweep in `<runs-dir>/<family_dir>`; `None` after a `--shard` slice (having
/// said so).
pub fn complete<M>(
    claim: &str,
    members: &[M],
    cfg: &SweepConfig,
    family_dir: &str,
    what: &str,
) -> Result<Option<Complete<M::Output>>, StudyError>
where
    M: sweep::Member,
    M::Output: Timed + Sync,
{
    eprintln!("{claim}: {} runs ({what})", members.len());
    Ok(completed(claim, run(members, cfg, family_dir)?))
}

fn run_sweep<M: sweep::Member>(
    members: &[M],
    cfg: &SweepConfig,
    family_dir: &str,
) -> Result<Outcome<M::Output>, StudyError> {
    let dir = cfg.runs_dir.join(family_dir);
    if cfg.merge {
        let all = sweep::merge(members, &dir)?;
        return Ok(Outcome::Complete {
            results: all.into_iter().map(|d| d.2).collect(),
            ran: 0,
            reused: members.len(),
        });
    }
    let shard = cfg.shard.unwrap_or(Shard::ALL);
    let opts = SweepOptions {
        dir,
        shard,
        threads: cfg.worker_threads(),
        progress: cfg.progress,
    };
    let (done, stats) = sweep::run_members(members, &opts)?;
    if shard != Shard::ALL {
        return Ok(Outcome::Shard {
            ran: stats.ran,
            reused: stats.reused,
            members: stats.members,
        });
    }
    Ok(Outcome::Complete {
        results: done.into_iter().map(|d| d.2).collect(),
        ran: stats.ran,
        reused: stats.reused,
    })
}

/// `report/<claim>/points.csv`: one row per family and `Gamma`.
pub fn write_points_csv(path: &Path, points: &[Point]) -> Result<(), StudyError> {
    let rows: Vec<Vec<String>> = points
        .iter()
        .map(|p| {
            vec![
                p.label.clone(),
                p.gamma.to_string(),
                p.n.to_string(),
                p.mean.to_string(),
                p.se.to_string(),
                p.se_spread.to_string(),
                p.se_blocks.to_string(),
                p.spread.to_string(),
                p.z().to_string(),
                p.var_mean.to_string(),
                p.var_spread.to_string(),
                p.runs_significant.to_string(),
                p.runs_significant_positive.to_string(),
            ]
        })
        .collect();
    crate::util::fs::write_csv_atomic(
        path,
        &[
            "family",
            "gamma",
            "runs",
            "vx_mean_m_per_s",
            "vx_se",
            "vx_se_spread",
            "vx_se_blocks",
            "vx_spread_over_runs",
            "z",
            "vx_var_mean_m2_per_s2",
            "vx_var_spread_over_runs",
            "runs_significant",
            "runs_significant_positive",
        ],
        &rows,
    )?;
    Ok(())
}

/// The columns of `report/<claim>/runs.csv` ([`runs_csv_row`]).
pub const RUNS_CSV_COLUMNS: [&str; 11] = [
    "family",
    "gamma",
    "seed",
    "vx_mean_m_per_s",
    "vx_se_blocks",
    "vx_var_m2_per_s2",
    "vx_var_se",
    "coherence_over_rmin",
    "measured_s",
    "block_s",
    "wall_seconds",
];

/// One run's row of `runs.csv`, in [`RUNS_CSV_COLUMNS`] order (numbers as Rust prints them,
/// which read back exactly; the coherence empty without grain statistics).
pub fn runs_csv_row(r: &RunResult) -> Vec<String> {
    vec![
        r.label.clone(),
        r.gamma.to_string(),
        r.seed.to_string(),
        r.vx_mean.to_string(),
        r.vx_se.to_string(),
        r.vx_var.to_string(),
        r.vx_var_se.to_string(),
        r.grain_stats
            .as_ref()
            .map_or(String::new(), |g| g.coherence.to_string()),
        r.measured.to_string(),
        r.block.to_string(),
        format!("{:.2}", r.wall_seconds),
    ]
}

/// `report/<claim>/runs.csv`: one row per run.
pub fn write_runs_csv(path: &Path, runs: &[RunResult]) -> Result<(), StudyError> {
    let rows: Vec<Vec<String>> = runs.iter().map(runs_csv_row).collect();
    crate::util::fs::write_csv_atomic(path, &RUNS_CSV_COLUMNS, &rows)?;
    Ok(())
}

/// `<V_x^CM>` (mm/s) against `Gamma` with standard-error bars, one series per family, only
/// the points with `lo <= Gamma <= hi`.
pub fn drift_figure(title: &str, points: &[Point], families: &[&str], lo: f64, hi: f64) -> Figure {
    let mut fig = Figure::new(title, "Gamma", "<Vx_cm> (mm/s)");
    fig.h_lines.push(0.0);
    for f in families {
        let mut sel: Vec<&Point> = points
            .iter()
            .filter(|p| p.label == *f && p.gamma >= lo && p.gamma <= hi)
            .collect();
        sel.sort_by(|a, b| a.gamma.total_cmp(&b.gamma));
        if sel.is_empty() {
            continue;
        }
        fig = fig.with(
            Series::line_scatter(
                f.to_uppercase(),
                sel.iter().map(|p| (p.gamma, p.mean * 1e3)).collect(),
            )
            .with_y_err(sel.iter().map(|p| p.se * 1e3).collect()),
        );
    }
    fig
}

/// Save a figure as `dir/name` (900 x 600).
pub fn save(fig: &Figure, dir: &Path, name: &str) -> Result<PathBuf, StudyError> {
    let p = dir.join(name);
    save_png(fig, &p, 900, 600)?;
    Ok(p)
}

/// Everything a claim's summary needs besides its checks.
pub struct Finish<'a> {
    /// The claim (its binary names the report directory; its statement is the summary's).
    pub claim: &'a super::Claim,
    /// How the checks combine.
    pub criterion: &'a str,
    /// One check per statement.
    pub checks: Vec<Check>,
    /// The claim's own metrics (merged into the common ones).
    pub metrics: serde_json::Value,
    /// Assumptions of the claim, listed in the README and the summary.
    pub assumptions: Vec<String>,
    /// Every run's result, in member order.
    pub results: &'a [RunResult],
    /// The plan the runs followed.
    pub plan: &'a Plan,
    /// The families' scenes (label and scene).
    pub scenes: &'a [(String, Scene)],
    /// When the program started.
    pub started: std::time::Instant,
    /// Runs run by this invocation.
    pub ran: usize,
    /// Runs reused from `runs_dir`.
    pub reused: usize,
    /// Figures of `report/<claim>/`: file name and caption.
    pub figures: Vec<(String, String)>,
    /// Markdown tables of the numbers behind the checks.
    pub tables: String,
}

/// A Markdown table of points: family, `Gamma`, `<V_x^CM>` +- se (mm/s), `z`, runs.
pub fn points_table(points: &[Point]) -> String {
    crate::util::markdown::table(
        &[
            "family",
            "Gamma",
            "<Vx_cm> (mm/s)",
            "se (mm/s)",
            "z = abs(mean)/se",
            "sigma^2(Vx_cm) (mm^2/s^2)",
            "runs",
            "runs drifting on their own (+x / -x)",
        ],
        points.iter().map(|p| {
            vec![
                p.label.to_uppercase(),
                p.gamma.to_string(),
                format!("{:.4}", p.mean * 1e3),
                format!("{:.4}", p.se * 1e3),
                format!("{:.1}", p.z()),
                format!("{:.3}", p.var_mean * 1e6),
                p.n.to_string(),
                format!(
                    "{} ({} / {})",
                    p.runs_significant,
                    p.runs_significant_positive,
                    p.runs_significant - p.runs_significant_positive
                ),
            ]
        }),
    )
}

/// The DEM part of a claim's README, after the verdict table: the runs, the figures, the
/// tables and the assumptions.
fn readme_body(
    f: &Finish,
    dir: &Path,
    runs: usize,
    wall_seconds: f64,
    metrics: &serde_json::Value,
) -> String {
    let mut md = format!(
        "{} runs; Gamma grid {:?}; seeds {:?}; per run {} s transient, {:.3} s measured in blocks of \
         {:.5} s; wall time of this invocation {:.0} s ({} runs run now, {} reused), {:.0} s of run \
         time in all{}.\n\n",
        runs,
        f.plan.gammas,
        f.plan.seeds,
        f.plan.timing.transient,
        f.results.first().map_or(f64::NAN, |r| r.measured),
        f.results.first().map_or(f64::NAN, |r| r.block),
        wall_seconds,
        f.ran,
        f.reused,
        metrics["run_seconds_total"].as_f64().unwrap_or(f64::NAN),
        match metrics["sweep_timing"]["wall_seconds"].as_f64() {
            Some(w) => format!("; the whole sweep, run in one invocation, took {w:.0} s wall"),
            None => String::new(),
        }
    );
    if f.claim.robustness_rows {
        md.push_str(&format!(
            "These verdicts under the choices the paper does not fix (stiffness, dt, preparation, \
             settle, window, reading): [claim_robustness]({}#{}).\n\n",
            crate::util::markdown::relative_link(
                dir,
                &Path::new(REPORT_ROOT)
                    .join("claim_robustness")
                    .join("README.md")
            ),
            f.claim.binary
        ));
    }
    for (file, caption) in &f.figures {
        md.push_str(&format!("![{caption}]({file})\n\n*{caption}*\n\n"));
    }
    md.push_str(&f.tables);
    md.push_str("\n## Assumptions\n\n");
    for a in &f.assumptions {
        md.push_str(&format!("- {a}\n"));
    }
    md
}

/// Process CPU time (user + system) so far, s, from `/proc/self/stat` (Linux; `None`
/// elsewhere).
pub fn process_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name: state is field 3, utime 14, stime 15.
    let rest = stat.rsplit_once(')')?.1;
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let utime: f64 = fields.get(11)?.parse().ok()?;
    let stime: f64 = fields.get(12)?.parse().ok()?;
    // USER_HZ is 100 on every Linux configuration in practice.
    Some((utime + stime) / 100.0)
}

/// How long the whole sweep took when it was computed in one invocation: recorded when this
/// invocation ran every member, otherwise carried over from the claim's previous summary if
/// that one covered the same plan (so reusing finished runs does not lose the figure).
fn sweep_timing(cfg: &SweepConfig, f: &Finish) -> serde_json::Value {
    let plan = json!({"gammas": f.plan.gammas, "seeds": f.plan.seeds, "timing": f.plan.timing});
    if f.ran == f.results.len() && f.ran > 0 {
        return json!({"plan": plan, "wall_seconds": f.started.elapsed().as_secs_f64(),
            "cpu_seconds": process_cpu_seconds(), "runs": f.ran, "threads": cfg.worker_threads(),
            "load_average": std::fs::read_to_string("/proc/loadavg").ok().map(|s| s.trim().to_string())});
    }
    let old = std::fs::read_to_string(cfg.report_dir(f.claim.binary).join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok());
    let Some(old) = old else {
        return serde_json::Value::Null;
    };
    let m = &old["metrics"];
    if m["sweep_timing"]["plan"] == plan {
        return m["sweep_timing"].clone();
    }
    serde_json::Value::Null
}

/// Combine the checks, write `summary.json` and the README into
/// [`SweepConfig::report_dir`] (through [`ClaimReport::write`]), print the verdict table;
/// returns the verdict.
pub fn finish(cfg: &SweepConfig, f: Finish) -> Result<Verdict, StudyError> {
    let run_seconds: f64 = f.results.iter().map(|r| r.wall_seconds).sum();
    let mut metrics = json!({
        "assumptions": f.assumptions,
        "gammas": f.plan.gammas,
        "timing": f.plan.timing,
        "block_seconds": f.results.first().map(|r| r.block),
        "measured_seconds": f.results.first().map(|r| r.measured),
        "runs_this_invocation": f.ran,
        "runs_reused": f.reused,
        "run_seconds_total": run_seconds,
        "blocking_ratio_by_gamma": super::run::blocking_by_gamma(f.results),
        "blocking_ratio_note": "per Gamma, median over runs of se(blocks 4x longer) / se(blocks as run): \
            about 1 when the blocks outlast the correlation time of Vx_cm, above 1 when the block \
            errors understate the uncertainty",
        "full": cfg.full,
    });
    if let (Some(m), serde_json::Value::Object(extra)) =
        (metrics.as_object_mut(), f.metrics.clone())
    {
        m.extend(extra);
    }
    metrics["sweep_timing"] = sweep_timing(cfg, &f);
    let dir = cfg.report_dir(f.claim.binary);
    let wall_seconds = f.started.elapsed().as_secs_f64();
    let mut report = ClaimReport {
        claim: f.claim.binary.to_string(),
        title: None,
        command: format!(
            "cargo run --release --bin {}{}",
            f.claim.binary,
            if cfg.full { " -- --full" } else { "" }
        ),
        statement: f.claim.statement.to_string(),
        criterion: f.criterion.to_string(),
        checks: f.checks.clone(),
        metrics,
        runs: f.results.len(),
        seeds: f.plan.seeds.clone(),
        scene_hashes: f
            .scenes
            .iter()
            .map(|(l, s)| Ok(format!("{l}:{}", s.hash()?)))
            .collect::<Result<_, crate::util::error::SceneError>>()?,
        wall_seconds,
        body: String::new(),
    };
    report.body = readme_body(&f, &dir, report.runs, wall_seconds, &report.metrics);
    let summary = report.write(&dir)?;
    println!(
        "{} runs ({} run now, {} reused; {:.0} s of run time), wall {:.1} s; wrote {}",
        f.results.len(),
        f.ran,
        f.reused,
        run_seconds,
        summary.wall_seconds,
        dir.join("summary.json").display()
    );
    Ok(summary.verdict)
}

/// Binned mean of `F^T_x` against `V_b` (paper Fig. 3f-h: "scatter plots with bins"):
/// `nbins` equal bins between the 1st and 99th percentile of `V_b`; returns `(V_b, F^T_x)`
/// bin centres and means of the non-empty bins.
pub fn binned_force(samples: &[[f32; 3]], nbins: usize) -> Vec<(f64, f64)> {
    if samples.is_empty() || nbins == 0 {
        return Vec::new();
    }
    let mut v: Vec<f64> = samples.iter().map(|s| s[1] as f64).collect();
    v.sort_by(f64::total_cmp);
    let q = |f: f64| v[((v.len() - 1) as f64 * f).round() as usize];
    let (lo, hi) = (q(0.01), q(0.99));
    if !(hi > lo) {
        return Vec::new();
    }
    let w = (hi - lo) / nbins as f64;
    let mut acc = vec![(0.0, 0usize); nbins];
    for s in samples {
        let x = s[1] as f64;
        if x < lo || x > hi {
            continue;
        }
        let b = (((x - lo) / w) as usize).min(nbins - 1);
        acc[b].0 += s[0] as f64;
        acc[b].1 += 1;
    }
    acc.iter()
        .enumerate()
        .filter(|(_, a)| a.1 > 0)
        .map(|(b, a)| (lo + (b as f64 + 0.5) * w, a.0 / a.1 as f64))
        .collect()
}

/// The plate figures of the runs that recorded the plate: `<prefix>_force_velocity.png`
/// (binned `F^T_x` against `V_b`, one series per family and seed, with `gamma+-` in the
/// legend), `<prefix>_bottom_profile.png` (time-averaged `|F^N|` of each bottom grain
/// against its x) and `bottom_grains.csv` (per run and bottom grain: x, time-averaged normal
/// and x tangential force, overlap, contact fraction). Returns the `gamma+-` table as JSON and the figures with captions.
pub fn plate_outputs(
    results: &[RunResult],
    dir: &Path,
    prefix: &str,
) -> Result<(serde_json::Value, Vec<(String, String)>), StudyError> {
    let with: Vec<&RunResult> = results.iter().filter(|r| r.plate.is_some()).collect();
    if with.is_empty() {
        return Ok((serde_json::Value::Null, Vec::new()));
    }
    let gamma = with[0].gamma;
    let mut fv = Figure::new(
        format!("Plate force against bottom-grain velocity, Gamma {gamma}"),
        "V_b = sum of vx of the grains on the plate (mm/s)",
        "F^T_x of the plate (mN)",
    );
    fv.h_lines.push(0.0);
    let mut prof = Figure::new(
        format!("Bottom grains: time-averaged plate normal force, Gamma {gamma}"),
        "x of the grain at t0 (mm)",
        "<|F^N|> (mN)",
    );
    let mut rows = Vec::new();
    let mut by_family: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for r in &with {
        let Some(pl) = &r.plate else { continue };
        rows.push(json!({"family": r.label, "gamma": r.gamma, "seed": r.seed,
            "gamma_plus": pl.gamma_plus, "gamma_minus": pl.gamma_minus,
            "ratio_plus_over_minus": pl.gamma_plus / pl.gamma_minus}));
        match by_family.iter_mut().find(|f| f.0 == r.label) {
            Some(f) => f.1.push((pl.gamma_plus, pl.gamma_minus)),
            None => by_family.push((r.label.clone(), vec![(pl.gamma_plus, pl.gamma_minus)])),
        }
        // One curve per family (its first seed) keeps the figure readable.
        if with
            .iter()
            .find(|q| q.label == r.label)
            .is_some_and(|q| q.seed == r.seed)
        {
            let pts = binned_force(&pl.samples, 30)
                .into_iter()
                .map(|(v, f)| (v * 1e3, f * 1e3))
                .collect();
            fv = fv.with(Series::line_scatter(
                format!(
                    "{} seed {}: g+ {:.3}, g- {:.3} N s/m",
                    r.label.to_uppercase(),
                    r.seed,
                    pl.gamma_plus,
                    pl.gamma_minus
                ),
                pts,
            ));
            prof = prof.with(Series::scatter(
                format!("{} seed {}", r.label.to_uppercase(), r.seed),
                pl.bottom_grains
                    .iter()
                    .map(|g| (g[1] * 1e3, g[2] * 1e3))
                    .collect(),
            ));
        }
    }
    let mut csv = Vec::new();
    for r in &with {
        if let Some(pl) = &r.plate {
            for g in &pl.bottom_grains {
                let mut row = vec![r.label.clone(), r.gamma.to_string(), r.seed.to_string()];
                row.extend(g.iter().map(|x| x.to_string()));
                csv.push(row);
            }
        }
    }
    crate::util::fs::write_csv_atomic(
        &dir.join("bottom_grains.csv"),
        &[
            "family",
            "gamma",
            "seed",
            "grain_id",
            "x_t0_m",
            "mean_abs_normal_force_N",
            "mean_tangential_force_x_N",
            "mean_overlap_m",
            "contact_fraction",
        ],
        &csv,
    )?;
    let a = format!("{prefix}_force_velocity.png");
    let b = format!("{prefix}_bottom_profile.png");
    // Results rebuilt from the per-run records have no force samples (RULES_V2 8): the
    // binned-force figure is then kept as committed, or left out when there is none.
    let samples = with
        .iter()
        .any(|r| r.plate.as_ref().is_some_and(|p| !p.samples.is_empty()));
    let fv_caption = format!("Fig. 3f-h after the paper: binned x tangential force of the bottom plate against the total x velocity of the grains touching it, Gamma {gamma}, first seed of each family; gamma+- in the legend");
    let mut figures = Vec::new();
    if samples {
        save(&fv, dir, &a)?;
        figures.push((a, fv_caption));
    } else {
        figures.extend(kept_figure(dir, &a, &fv_caption));
    }
    save(&prof, dir, &b)?;
    figures.push((b, format!("Fig. 3e after the paper: time-averaged normal force of the plate on each bottom grain against the grain's x, Gamma {gamma}")));
    let means: Vec<serde_json::Value> = by_family
        .iter()
        .map(|(l, g)| {
            let gp: Vec<f64> = g.iter().map(|x| x.0).collect();
            let gm: Vec<f64> = g.iter().map(|x| x.1).collect();
            json!({"family": l, "gamma_plus_mean": crate::util::stats::mean(&gp),
                "gamma_minus_mean": crate::util::stats::mean(&gm),
                "gamma_plus_se": crate::util::stats::std_error(&gp),
                "gamma_minus_se": crate::util::stats::std_error(&gm)})
        })
        .collect();
    Ok((
        json!({"gamma": gamma, "per_family": means, "per_run": rows,
            "definition": "gamma+- = |<F^T_x | V_b >< 0>| / |<V_b | V_b >< 0>| (paper Fig. 3 caption), \
                N s/m, from the plate's forces in the sampled steps"}),
        figures,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quick_default_never_writes_the_committed_report() {
        let quick = SweepConfig::default();
        assert_eq!(
            quick.report_dir("claim_mirror"),
            Path::new("report/quick/claim_mirror")
        );
        let full = SweepConfig {
            full: true,
            ..SweepConfig::default()
        };
        assert_eq!(
            full.report_dir("claim_mirror"),
            Path::new("report/claim_mirror")
        );
        for full in [false, true] {
            let given = SweepConfig {
                full,
                report: Some("elsewhere".into()),
                ..SweepConfig::default()
            };
            assert_eq!(
                given.report_dir("claim_mirror"),
                Path::new("elsewhere/claim_mirror")
            );
        }
    }

    #[test]
    fn plan_applies_overrides_and_names_bad_values() {
        let t = Timing {
            transient: 1.0,
            measure: 10.0,
            block: 1.0,
            sample: 1e-3,
        };
        let sizes = Sizes {
            gammas: vec![0.7],
            seeds: 2,
            timing: t,
            full_gammas: vec![0.6, 0.7],
            full_seeds: 5,
            full_timing: Timing { measure: 20.0, ..t },
        };
        let p = SweepConfig {
            full: true,
            first_seed: 3,
            ..SweepConfig::default()
        }
        .plan(&sizes)
        .expect("plan");
        assert_eq!(p.gammas, vec![0.6, 0.7]);
        assert_eq!(p.seeds, vec![3, 4, 5, 6, 7]);
        assert_eq!(p.timing.measure, 20.0);
        let err = |c: SweepConfig| c.plan(&sizes).expect_err("bad").to_string();
        assert_eq!(
            err(SweepConfig {
                seeds: Some(0),
                ..SweepConfig::default()
            }),
            "--seeds 0: need at least one realization"
        );
        assert_eq!(
            err(SweepConfig {
                gammas: Some(vec![0.7, 200.0]),
                ..SweepConfig::default()
            }),
            "--gammas: 200 is outside [0, 100]"
        );
        assert!(err(SweepConfig {
            time: Some(1.5),
            ..SweepConfig::default()
        })
        .starts_with("--time 1.5 / --block 1 / --transient 1: need block > 0"));
        let bounded = [
            (
                SweepConfig {
                    first_seed: u64::MAX,
                    seeds: Some(2),
                    ..SweepConfig::default()
                },
                "--first-seed 18446744073709551615 --seeds 2: the seeds must stay in 0..=9223372036854775807",
            ),
            (
                SweepConfig {
                    first_seed: crate::scene::MAX_SEED,
                    seeds: Some(2),
                    ..SweepConfig::default()
                },
                "the first seed may be at most 9223372036854775806",
            ),
            (
                SweepConfig {
                    time: Some(1e300),
                    ..SweepConfig::default()
                },
                "--time 1e300: must be in (0, 100000.0] simulated seconds",
            ),
            (
                SweepConfig {
                    transient: Some(1e300),
                    ..SweepConfig::default()
                },
                "--transient 1e300: must be in [0, 100000.0]",
            ),
            (
                SweepConfig {
                    block: Some(1e-300),
                    ..SweepConfig::default()
                },
                "--block 1e-300: must be in [0.001, 100000.0] s",
            ),
            (
                SweepConfig {
                    threads: 100_000,
                    ..SweepConfig::default()
                },
                "--threads 100000: must be in 0..=1024",
            ),
            (
                SweepConfig {
                    seeds: Some(1_000_000),
                    ..SweepConfig::default()
                },
                "--seeds 1000000: must be in 1..=100000",
            ),
        ];
        for (c, want) in bounded {
            let e = err(c);
            assert!(e.contains(want), "{e}");
        }
        let missing = SweepConfig {
            scenes: "no/such/dir".into(),
            ..SweepConfig::default()
        }
        .scene("x")
        .expect_err("missing scene")
        .to_string();
        assert!(
            missing.contains("no/such/dir/x.toml: scene file not found"),
            "{missing}"
        );
    }
}
