//! `claim_sliding`: the sliding-dominated motion and the plate's frictional asymmetry (paper
//! Fig. 3f-h, Fig. 4a-c).
//!
//! Runs the ordered mirror pair BL/BR of the configured reading (`--reading`, default the
//! ordered claims' one) at Gamma = 0.7 (where today's layouts keep their structure and drift)
//! and at the paper's 1.25, and random packings at Gamma = 0.7 and 1.5 with several pour seeds;
//! records the bottom plate every 10 steps over every measured window and decides: the sliding
//! instants carry the net displacement; stick-slip between the two lowest layers; the drift
//! points to the side of lower friction; the mirror pair swaps gamma+ and gamma-
//! ([`granular_drift::study::claims::sliding::claim_sliding`]). The quick default writes
//! `report/quick/claim_sliding/`, `--full` writes `report/claim_sliding/`.

#[path = "cli/mod.rs"]
mod cli;

use clap::Parser;
use granular_drift::study::claims::sliding::{self, SceneChoice};

#[derive(Parser)]
#[command(
    name = "claim_sliding",
    about = "Paper Fig. 3f-h, 4a-c: the drift happens while the bottom grains slide on the plate; \
stick-slip between layers; the drift goes towards lower plate friction",
    long_about = "Paper Fig. 3f-h and 4a-c: F_c = mu|F^N| - |F^T_x| ~ 0 (the bottom layer slides on the \
plate) carries the irreversible motion; the two lowest layers show stick-slip; gamma+- = \
|<F^T_x | v_x >< 0>| / |<v_x | v_x >< 0>| is lower on the side of the drift and swaps under the \
z-mirror.\n\n\
Default (a few minutes on 2 cores): BL and BR at Gamma = 0.7 and 1.25, random packings at 0.7 and \
1.5, 3 seeds, 1 s transient and 5 s measured per run. --full: 10 seeds, 20 s measured. The plate \
is recorded every 10 steps (74 samples per period) over every measured window; ordered runs carry \
the structure probe's intact fraction, and a verdict on a broken structure says so. BL and BR \
follow --reading (made from the FC scene of --scenes, as in claim_symmetry and claim_mirror); \
another reading than the default writes under <report>/readings/<reading>/. Interrupted sweeps \
resume from --runs-dir/sliding; --shard k/n and --merge split a sweep over a job array.\n\n\
Writes summary.json, runs.csv, fig4a_fc.png, fig4a_per_grain.png, fig4b_displacements.png, \
fig4c_stick_slip.png, fig4c_aligned.png, fig3fh_force_velocity.png and README.md into \
report/quick/claim_sliding/ (the quick default, not tracked by git, so it never overwrites the \
committed full-size results) or report/claim_sliding/ (--full); --report DIR writes \
DIR/claim_sliding/."
)]
struct Cli {
    #[command(flatten)]
    sweep: cli::SweepArgs,
    /// The random packings' scene file stem in --scenes (one pour seed per realization).
    #[arg(long, default_value = sliding::DEFAULT_RANDOM_SCENE)]
    random_scene: String,
    /// The random packings' Gamma grid, comma-separated (--gammas sets the ordered one).
    #[arg(long, value_delimiter = ',', default_values_t = sliding::RANDOM_GAMMAS.to_vec())]
    random_gammas: Vec<f64>,
    /// Run only the random packings.
    #[arg(long, conflicts_with = "no_random")]
    no_ordered: bool,
    /// Run only the ordered packings.
    #[arg(long)]
    no_random: bool,
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let choice = SceneChoice {
        random: cli.random_scene.clone(),
        random_gammas: cli.random_gammas.clone(),
        skip_ordered: cli.no_ordered,
        skip_random: cli.no_random,
    };
    cli::run_claim("claim_sliding", &cli.sweep, |cfg, started| {
        sliding::claim_sliding(cfg, &choice, started)
    })
}
