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
use granular_drift::study::claims::SLIDING;

#[derive(Parser)]
#[command(name = "claim_sliding")]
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
    let cli: Cli = cli::parse(&SLIDING, &sliding::help());
    let choice = SceneChoice {
        random: cli.random_scene.clone(),
        random_gammas: cli.random_gammas.clone(),
        skip_ordered: cli.no_ordered,
        skip_random: cli.no_random,
    };
    cli::run_claim(SLIDING.binary, &cli.sweep, |cfg, started| {
        sliding::claim_sliding(cfg, &choice, started)
    })
}
