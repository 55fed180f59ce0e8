//! `claim_fluidization`: random polydisperse quasi-2D packings drift coherently at low `Gamma`
//! and lose the drift once they fluidize (paper Fig. 2a-b).
//!
//! Runs quasi2d_random with several pour seeds (one packing each) on a `Gamma` grid from 0.5
//! to 16 and decides: at `Gamma <= 1` every grain follows the centre of mass; the variance of
//! `V_x^CM` is set by the driving (small spread over packings) while `<V_x^CM>` depends on the
//! packing (large spread); `<V_x^CM>` vanishes for `Gamma > 10`
//! ([`granular_drift::study::claims::fluid::claim_fluidization`]). The quick default writes
//! `report/quick/claim_fluidization/`, `--full` writes `report/claim_fluidization/`.

#[path = "cli/mod.rs"]
mod cli;

use clap::Parser;
use granular_drift::study::claims::fluid;

#[derive(Parser)]
#[command(
    name = "claim_fluidization",
    about = "Paper Fig. 2a-b: coherent drift of random packings at low Gamma and its loss when they fluidize",
    long_about = "Paper Fig. 2a-b: random polydisperse quasi-2D packings (60 grains, radii 1.5/2/2.5 mm, \
poured; one pour seed per packing). At Gamma <= 1 every grain follows the centre of mass; the \
variance of Vx_cm is set by the driving while <Vx_cm> depends on the packing; <Vx_cm> vanishes \
for Gamma > 10.\n\n\
Default (about 2 minutes on 2 cores): Gamma = 0.5, 0.7, 1, 2, 4, 8, 12, 16, three pour seeds, 1 s \
transient and 20 s measured per run. --full: 13 values of Gamma in 0.5-16, ten pour seeds, 40 s \
measured. Interrupted sweeps resume from the finished runs in --runs-dir; --shard k/n and \
--merge split a sweep over a job array.\n\n\
Writes summary.json, points.csv, runs.csv, grains.csv, fig2a.png, fig2b.png, the plate figures \
and README.md into report/quick/claim_fluidization/ (the quick default, not tracked by git, so it \
never overwrites the committed full-size results) or report/claim_fluidization/ (--full); \
--report DIR writes DIR/claim_fluidization/."
)]
struct Cli {
    #[command(flatten)]
    sweep: cli::SweepArgs,
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    cli::run_claim("claim_fluidization", &cli.sweep, fluid::claim_fluidization)
}
