//! Command-line options shared by the DEM claim binaries (every `claim_*` but `claim_ratchet`,
//! and `explore_layouts`), included by each with `#[path = "cli/mod.rs"] mod cli;`, and their
//! `--help` ([`parse`]). The library sees only the plain [`SweepConfig`] these options fill.

use granular_drift::study::claims::harness::{SweepConfig, RUNS_DIR, SCENES_DIR};
use granular_drift::study::claims::Claim;
use granular_drift::study::error::StudyError;
use granular_drift::study::sweep::Shard;
use granular_drift::verdict::Verdict;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

/// Options shared by the DEM claim binaries.
#[derive(clap::Args, Debug, Clone)]
pub struct SweepArgs {
    /// Run the paper's size instead of the quick default (see the binary's description).
    #[arg(long)]
    pub full: bool,
    /// Override the Gamma grid, comma-separated (e.g. 0.7,0.9,1.0).
    #[arg(long, value_delimiter = ',')]
    pub gammas: Option<Vec<f64>>,
    /// Override the number of realizations (seeds first-seed, first-seed + 1, ...).
    #[arg(long)]
    pub seeds: Option<usize>,
    /// First seed of the realizations.
    #[arg(long, default_value_t = 1)]
    pub first_seed: u64,
    /// Override the measured time per run, simulated seconds (after the transient).
    #[arg(long)]
    pub time: Option<f64>,
    /// Override the discarded transient per run, simulated seconds.
    #[arg(long)]
    pub transient: Option<f64>,
    /// Override the block length of the block averages, s.
    #[arg(long)]
    pub block: Option<f64>,
    /// Runs in parallel (0: one per core). Results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Run only slice k of n (0-based, e.g. 3/8) and write no summary; then --merge.
    #[arg(long, value_parser = Shard::parse)]
    pub shard: Option<Shard>,
    /// Collect the results of all slices (run nothing) and write the summary.
    #[arg(long, conflicts_with = "shard")]
    pub merge: bool,
    /// Directory of the per-run results (resume and sharing between claims).
    #[arg(long, default_value = RUNS_DIR)]
    pub runs_dir: PathBuf,
    /// Report root; the claim writes DIR/<claim>/ [default: report/quick, or report with --full].
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    /// Directory of the scene files.
    #[arg(long, default_value = SCENES_DIR)]
    pub scenes: PathBuf,
    /// No progress display (otherwise a bar on a terminal, a line every 10 s in a log).
    #[arg(long)]
    pub quiet: bool,
    /// Re-run N of the finished runs (evenly spread over the sweep) and check that they give
    /// the stored results bit for bit (wall time aside), e.g. after an engine change; exits
    /// with an error naming any run that differs.
    #[arg(long, default_value_t = 0)]
    pub verify: usize,
    /// The reading of the paper's ordered layouts (claim_symmetry, claim_mirror, claim_sliding):
    /// one of plate_mirror-settle, plate_mirror-nosettle, cluster_flip-settle,
    /// cluster_flip-nosettle, eight_columns-settle, eight_columns-nosettle
    /// (report/packings/README.md). Default: the reading explore_layouts selected; another one
    /// writes under <report>/readings/<reading>/.
    #[arg(long)]
    pub reading: Option<String>,
}

impl SweepArgs {
    /// The library's configuration.
    pub fn config(&self) -> SweepConfig {
        SweepConfig {
            full: self.full,
            gammas: self.gammas.clone(),
            seeds: self.seeds,
            first_seed: self.first_seed,
            time: self.time,
            transient: self.transient,
            block: self.block,
            threads: self.threads,
            shard: self.shard,
            merge: self.merge,
            runs_dir: self.runs_dir.clone(),
            report: self.report.clone(),
            scenes: self.scenes.clone(),
            progress: !self.quiet,
            verify: self.verify,
            reading: self.reading.clone(),
        }
    }
}

/// Run a DEM claim and turn its outcome into the exit code: 0 when it finished (whatever the
/// verdict) or a shard slice is done, 2 with the error on stderr otherwise.
pub fn run_claim(
    claim: &str,
    args: &SweepArgs,
    f: impl FnOnce(&SweepConfig, Instant) -> Result<Option<Verdict>, StudyError>,
) -> ExitCode {
    let cfg = args.config();
    let root = report_root(claim, &cfg);
    let before = root
        .as_ref()
        .ok()
        .and_then(|r| stamp(&r.join(claim).join("summary.json")));
    let outcome = f(&cfg, Instant::now()).and_then(|v| match (v, root) {
        (Some(_), Ok(root)) => decide_v2(claim, &root, before),
        (Some(_), Err(e)) => Err(e),
        (None, _) => Ok(()),
    });
    match outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{claim}: {e}");
            ExitCode::from(2)
        }
    }
}

/// The report root `claim` writes under with `cfg` (an ordered claim's under its reading's).
fn report_root(claim: &str, cfg: &SweepConfig) -> Result<std::path::PathBuf, StudyError> {
    let ordered = granular_drift::study::claims::claim(claim).is_some_and(|c| c.ordered);
    Ok(if ordered {
        granular_drift::study::claims::layouts::reading_config(cfg)?
            .1
            .report_root()
    } else {
        cfg.report_root()
    })
}

/// What tells a rewritten file from the one before: its modification time, length and (on
/// Unix) inode; the summary is written by renaming a new file over the old, so a rewrite gets
/// a new inode even within one tick of the file system's clock, whose coarse mtime can be
/// earlier than a `SystemTime` read just before (a fast merge took the old summary for fresh
/// that way).
type Stamp = Option<(Option<std::time::SystemTime>, u64, u64)>;

fn stamp(path: &std::path::Path) -> Stamp {
    let m = std::fs::metadata(path).ok()?;
    #[cfg(unix)]
    let ino = std::os::unix::fs::MetadataExt::ino(&m);
    #[cfg(not(unix))]
    let ino = 0;
    Some((m.modified().ok(), m.len(), ino))
}

/// After a claim wrote its summary: decide it under the v2 rules, store them beside v1 (its
/// summary's `metrics.v2` and README) and print the plain-words account. Skipped when the
/// claim's summary was not written by this invocation (its stamp is the one from `before`).
fn decide_v2(claim: &str, root: &std::path::Path, before: Stamp) -> Result<(), StudyError> {
    let now = stamp(&root.join(claim).join("summary.json"));
    if now.is_none() || now == before {
        return Ok(());
    }
    if let Some(done) = granular_drift::study::verdicts_v2::after_run(root, claim)? {
        println!("\n{}", done.plain_words(None));
    }
    Ok(())
}

/// Parse the command line of `claim`'s binary, its `--help` made from the registry of claims
/// ([`Claim::about`], [`Claim::long_about`] with [`Claim::help`], which the claim's module
/// writes from its constants): no help text is typed in a binary.
// explore_layouts, not a claim, includes this module and keeps its own help
#[allow(dead_code)]
pub fn parse<T: clap::Parser>(claim: &Claim) -> T {
    let body = claim.help.map(|h| h()).unwrap_or_default();
    let cmd = T::command()
        .about(claim.about())
        .long_about(claim.long_about(&body));
    let mut m = cmd.get_matches();
    T::from_arg_matches_mut(&mut m).unwrap_or_else(|e| e.exit())
}
