//! `claim_rotations` (the supplement's theta panels): decided by
//! [`granular_drift::study::claims::rotations`]; `--help` (from the registry of claims) says what it
//! runs, decides and writes.

#[path = "cli/mod.rs"]
mod cli;

use clap::Parser;
use granular_drift::study::claims::{rotations, ROTATIONS};

#[derive(Parser)]
#[command(name = "claim_rotations")]
struct Cli {
    #[command(flatten)]
    sweep: cli::SweepArgs,
}

fn main() -> std::process::ExitCode {
    let cli: Cli = cli::parse(&ROTATIONS, &rotations::help());
    cli::run_claim(ROTATIONS.binary, &cli.sweep, rotations::claim_rotations)
}
