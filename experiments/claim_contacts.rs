//! `claim_contacts` (paper Fig. 3a-b): decided by
//! [`granular_drift::study::claims::contacts`]; `--help` (from the registry of claims) says what it
//! runs, decides and writes.

#[path = "cli/mod.rs"]
mod cli;

use clap::Parser;
use granular_drift::study::claims::{contacts, CONTACTS};

#[derive(Parser)]
#[command(name = "claim_contacts")]
struct Cli {
    #[command(flatten)]
    sweep: cli::SweepArgs,
}

fn main() -> std::process::ExitCode {
    let cli: Cli = cli::parse(&CONTACTS, &contacts::help());
    cli::run_claim(CONTACTS.binary, &cli.sweep, contacts::claim_contacts)
}
