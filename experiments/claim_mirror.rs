//! `claim_mirror`: mirroring the defect layout through the vertical plane (`x -> -x`, the
//! paper's "reflection with respect to z") reverses the drift (paper Fig. 2c-d).
//!
//! Runs the six ordered layouts (FC, SD, BL, BR, TL, TR) on a `Gamma` grid with five velocity
//! seeds each, and decides: BL/BR and TL/TR drift in opposite directions with comparable
//! magnitude; the x-reflection (BL/TL, BR/TR) changes the magnitude and only sometimes the
//! sign; the sign changes at least twice with `Gamma` in 0.8-1.05 at fixed layout
//! ([`granular_drift::study::claims::ordered::claim_mirror`]). The quick default writes
//! `report/quick/claim_mirror/`, `--full` writes `report/claim_mirror/`. The runs are shared
//! with `claim_symmetry` (same directory, same keys): whichever runs second reuses them.

#[path = "cli/mod.rs"]
mod cli;

use clap::Parser;
use granular_drift::study::claims::ordered;

#[derive(Parser)]
#[command(
    name = "claim_mirror",
    about = "Paper Fig. 2c-d: mirror-image defect layouts (BL/BR, TL/TR) drift in opposite directions",
    long_about = "Paper Fig. 2c-d: mirror-image defect layouts (BL/BR, TL/TR) drift in opposite \
directions with comparable magnitude; the x-reflection (BL/TL, BR/TR) changes the magnitude and \
only sometimes the sign; the sign of the drift changes more than once with Gamma in 0.8-1.05.\n\n\
Default (about 7 minutes on 2 cores; 414 s wall measured): the six ordered layouts of the \
reading (--reading, default the layout exploration's selection) at Gamma = 0.7, 0.8, 0.9, 1.0, \
1.25, five velocity seeds, 1 s transient and 10 s measured per run; the checks decide on the \
parts of the windows where the layout is intact. BL's exact mirror pairs (run.mirror_x) at Gamma 0.7 are run beside. --full: the paper's grid 0.6-3.0 with \
the zoom 0.8-1.05 in steps of 0.025 (10 seeds there), 20 s measured: 870 runs, measured \
at 4037 s of run time and 34 min wall on 2 idle cores (reading eight_columns-settle, 2026-12-24), up to \
about 5 times more on a loaded machine; a job array in experiments/slurm/claim_ordered.sh. The runs are shared with \
claim_symmetry. Interrupted sweeps resume from the finished runs in --runs-dir; --shard k/n and \
--merge split a sweep over a job array.\n\n\
Writes summary.json, points.csv, runs.csv, fig2c.png, fig2d.png, the plate figures and README.md \
into report/quick/claim_mirror/ (the quick default, not tracked by git, so it never overwrites \
the committed full-size results) or report/claim_mirror/ (--full); --report DIR writes \
DIR/claim_mirror/."
)]
struct Cli {
    #[command(flatten)]
    sweep: cli::SweepArgs,
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    cli::run_claim("claim_mirror", &cli.sweep, ordered::claim_mirror)
}
