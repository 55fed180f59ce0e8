//! `claim_symmetry` (paper Fig. 2c): decided by
//! [`granular_drift::study::claims::ordered`]; `--help` (from the registry of claims) says what it
//! runs, decides and writes.

#[path = "cli/mod.rs"]
mod cli;

use clap::Parser;
use granular_drift::study::claims::{ordered, SYMMETRY};

#[derive(Parser)]
#[command(name = "claim_symmetry")]
struct Cli {
    #[command(flatten)]
    sweep: cli::SweepArgs,
}

fn main() -> std::process::ExitCode {
    let cli: Cli = cli::parse(&SYMMETRY, &ordered::symmetry_help());
    cli::run_claim(SYMMETRY.binary, &cli.sweep, ordered::claim_symmetry)
}
