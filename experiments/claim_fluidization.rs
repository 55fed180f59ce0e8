//! `claim_fluidization` (paper Fig. 2a-b): decided by
//! [`granular_drift::study::claims::fluid`]; `--help` (from the registry of claims) says what it
//! runs, decides and writes.

#[path = "cli/mod.rs"]
mod cli;

use clap::Parser;
use granular_drift::study::claims::{fluid, FLUIDIZATION};

#[derive(Parser)]
#[command(name = "claim_fluidization")]
struct Cli {
    #[command(flatten)]
    sweep: cli::SweepArgs,
}

fn main() -> std::process::ExitCode {
    let cli: Cli = cli::parse(&FLUIDIZATION, &fluid::help());
    cli::run_claim(FLUIDIZATION.binary, &cli.sweep, fluid::claim_fluidization)
}
