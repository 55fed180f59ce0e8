//! `claim_fluidization` (paper Fig. 2a-b): decided by
//! [`granular_drift::study::claims::fluid`]; `--help` (from the registry of claims) says what it
//! runs, decides and writes.

#[path = "cli/mod.rs"]
mod cli;

use clap::Parser;
use granular_drift::study::claims::{fluid, FLUIDIZATION};
use granular_drift::study::error::StudyError;
use granular_drift::study::verdicts_v2::regime_map::{FluidRuns, RegimeMap, REGIME_SEEDS};

#[derive(Parser)]
#[command(name = "claim_fluidization")]
struct Cli {
    #[command(flatten)]
    sweep: cli::SweepArgs,
    /// Make the regime runs of `drift_vanishes_when_fluidized_regime` (RULES_V2 4.1): when the
    /// committed regime map (report/explore_regimes/summary.json) finds the packing fluid only
    /// above the claim's grid, 10 pour seeds at each of the map's two smallest fluid Gammas,
    /// the full sweep's 40 s windows (about 20 runs, a few CPU minutes); written to
    /// report/claim_fluidization/regime_runs.csv, then the claim's v2 rules are decided again.
    /// Implies the committed report (as --full); --gammas and --seeds are the rule's.
    #[arg(long, conflicts_with_all = ["gammas", "seeds", "time", "transient", "block"])]
    regime: bool,
}

fn main() -> std::process::ExitCode {
    let cli: Cli = cli::parse(&FLUIDIZATION);
    if cli.regime {
        return match regime(&cli.sweep) {
            Ok(()) => std::process::ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("claim_fluidization --regime: {e}");
                std::process::ExitCode::from(2)
            }
        };
    }
    cli::run_claim(FLUIDIZATION.binary, &cli.sweep, fluid::claim_fluidization)
}

/// `--regime`: the rule of RULES_V2 4.1 on the committed map, the runs, the v2 rules again.
fn regime(args: &cli::SweepArgs) -> Result<(), StudyError> {
    let mut cfg = args.config();
    cfg.full = true;
    let root = cfg.report_root();
    let map = RegimeMap::read(&root)?.ok_or_else(|| {
        StudyError::Claim(format!(
            "{}: no regime map committed (run `cargo run --release --bin explore_regimes -- --full`)",
            root.join("explore_regimes/summary.json").display()
        ))
    })?;
    let grid = fluid::sizes().full_gammas;
    match map.fluid_runs(&grid) {
        FluidRuns::Regime { gammas } => {
            eprintln!(
                "claim_fluidization --regime: the map finds the packing fluid from Gamma_f {} \
                 (fluid grid Gammas {:?}); the claim's grid ends at {:?}: {REGIME_SEEDS} pour \
                 seeds at {gammas:?}",
                map.gamma_f.as_ref().map_or("-", |i| i.text.as_str()),
                map.fluid_gammas,
                grid.last()
            );
            if fluid::claim_fluidization_regime(&cfg, &gammas, REGIME_SEEDS)?.is_none() {
                return Ok(());
            }
            if let Some(done) =
                granular_drift::study::verdicts_v2::after_run(&root, FLUIDIZATION.binary)?
            {
                println!("\n{}", done.plain_words(None));
            }
            Ok(())
        }
        FluidRuns::Claim { above } => {
            eprintln!(
                "claim_fluidization --regime: nothing to run: the claim's grid has Gammas above \
                 {above}, where the map finds the packing fluid; the regime check decides on them"
            );
            Ok(())
        }
        FluidRuns::NoFluid => {
            eprintln!(
                "claim_fluidization --regime: nothing to run: the map labels no grid Gamma fluid"
            );
            Ok(())
        }
    }
}
