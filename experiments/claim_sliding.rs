//! `claim_sliding`: the sliding-dominated motion and the plate's frictional asymmetry (paper
//! Fig. 3f-h, Fig. 4a-c).
//!
//! Runs the ordered mirror pair BL/BR at Gamma = 0.7 (where today's layouts keep their
//! structure and drift) and at the paper's 1.25, and random packings at Gamma = 0.7 and 1.5
//! with several pour seeds; records the bottom plate every 10 steps over every measured window
//! and decides: the sliding instants carry the net displacement; stick-slip between the two
//! lowest layers; the drift points to the side of lower friction; the mirror pair swaps
//! gamma+ and gamma-. Writes `report/claim_sliding/`.

use clap::Parser;
use granular_drift::study::claims::harness::SweepArgs;
use granular_drift::study::claims::sliding::{self, SceneChoice};
use std::process::exit;
use std::time::Instant;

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
the structure probe's intact fraction, and a verdict on a broken structure says so. Choose other \
ordered scenes (e.g. another layout reading) with --ordered-scenes. Interrupted sweeps resume from \
--runs-dir/sliding; --shard k/n and --merge split a sweep over a job array.\n\n\
Writes report/claim_sliding/{summary.json, README.md, runs.csv, fig4a_fc.png, fig4a_per_grain.png, \
fig4b_displacements.png, fig4c_stick_slip.png, fig4c_aligned.png, fig3fh_force_velocity.png}."
)]
struct Cli {
    #[command(flatten)]
    sweep: SweepArgs,
    /// The ordered mirror pair: two scene file stems in --scenes, B-left first (labels bl, br).
    #[arg(long, value_delimiter = ',', num_args = 2,
        default_values_t = sliding::DEFAULT_ORDERED_SCENES.map(String::from))]
    ordered_scenes: Vec<String>,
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

fn fail(msg: impl std::fmt::Display) -> ! {
    eprintln!("claim_sliding: {msg}");
    exit(2)
}

fn main() {
    let started = Instant::now();
    let cli = Cli::parse();
    let [a, b] = <[String; 2]>::try_from(cli.ordered_scenes.clone()).unwrap_or_else(|_| {
        fail("--ordered-scenes: give exactly two scene stems (B-left, B-right)")
    });
    let choice = SceneChoice {
        ordered: [a, b],
        random: cli.random_scene.clone(),
        random_gammas: cli.random_gammas.clone(),
        skip_ordered: cli.no_ordered,
        skip_random: cli.no_random,
    };
    let args = &cli.sweep;
    let Some(sweep) =
        sliding::run_sweep("claim_sliding", args, &choice).unwrap_or_else(|e| fail(e))
    else {
        return;
    };
    if args.verify > 0 {
        let n = sliding::verify(&sweep, args.verify).unwrap_or_else(|e| fail(e));
        eprintln!("--verify: {n} re-run members match their stored results bit for bit");
    }
    sliding::finish("claim_sliding", args, &sweep, started).unwrap_or_else(|e| fail(e));
}
