//! `claim_cubic` (paper Fig. 1h, 3c, the supplement's cubic panels): decided by
//! [`granular_drift::study::claims::cubic`]; `--help` (from the registry of claims) says what it
//! runs, decides and writes.

#[path = "cli/mod.rs"]
mod cli;

use clap::Parser;
use granular_drift::study::claims::{cubic, CUBIC};

#[derive(Parser)]
#[command(name = "claim_cubic")]
struct Cli {
    #[command(flatten)]
    sweep: cli::SweepArgs,
}

fn main() -> std::process::ExitCode {
    let cli: Cli = cli::parse(&CUBIC, &cubic::help());
    cli::run_claim(CUBIC.binary, &cli.sweep, cubic::claim_cubic)
}
