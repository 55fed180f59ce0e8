//! `claim_symmetry`: mirror-symmetric packings (FC, SD) do not drift, asymmetric ones (BL, BR,
//! TL, TR) do (paper Fig. 2c).
//!
//! Runs the six ordered layouts on a `Gamma` grid with five velocity seeds each and decides:
//! FC and SD have `|<V_x^CM>|` within 3 standard errors of zero at every `Gamma`; the
//! asymmetric layouts drift significantly at low `Gamma`. Reports where the drift stops being
//! resolved (the paper: about `Gamma = 3`)
//! ([`granular_drift::study::claims::ordered::claim_symmetry`]). The quick default writes
//! `report/quick/claim_symmetry/`, `--full` writes `report/claim_symmetry/`. The runs are
//! shared with `claim_mirror`.

#[path = "cli/mod.rs"]
mod cli;

use clap::Parser;
use granular_drift::study::claims::ordered;

#[derive(Parser)]
#[command(
    name = "claim_symmetry",
    about = "Paper Fig. 2c: no drift for the symmetric layouts FC and SD, drift for the asymmetric ones",
    long_about = "Paper Fig. 2c: the mirror-symmetric ordered packings FC and SD do not drift \
(|<Vx_cm>| within 3 standard errors of zero at every Gamma), the asymmetric BL, BR, TL, TR do \
at low Gamma; reports the Gamma from which no drift is resolved (the paper: about 3).\n\n\
Default (about 7 minutes on 2 cores; 414 s wall measured): the six ordered layouts of the \
reading (--reading, default the layout exploration's selection) at Gamma = 0.7, 0.8, 0.9, 1.0, \
1.25, five velocity seeds, 1 s transient and 10 s measured per run; the checks decide on the \
parts of the windows where the layout is intact. --full: the paper's grid 0.6-3.0 with \
the zoom 0.8-1.05 in steps of 0.025 (10 seeds there), 20 s measured: 870 runs, measured \
at 4037 s of run time and 34 min wall on 2 idle cores (reading eight_columns-settle, 2026-12-24), up to \
about 5 times more on a loaded machine; a job array in experiments/slurm/claim_ordered.sh. The runs are shared with \
claim_mirror. Interrupted sweeps resume from the finished runs in --runs-dir; --shard k/n and \
--merge split a sweep over a job array.\n\n\
Writes summary.json, points.csv, runs.csv, fig2c.png, fig2d.png, the plate figures and README.md \
into report/quick/claim_symmetry/ (the quick default, not tracked by git, so it never overwrites \
the committed full-size results) or report/claim_symmetry/ (--full); --report DIR writes \
DIR/claim_symmetry/."
)]
struct Cli {
    #[command(flatten)]
    sweep: cli::SweepArgs,
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    cli::run_claim("claim_symmetry", &cli.sweep, ordered::claim_symmetry)
}
