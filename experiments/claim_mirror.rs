//! `claim_mirror` (paper Fig. 2c-d): decided by
//! [`granular_drift::study::claims::ordered`]; `--help` (from the registry of claims) says what it
//! runs, decides and writes.

#[path = "cli/mod.rs"]
mod cli;

use clap::Parser;
use granular_drift::study::claims::{ordered, MIRROR};

#[derive(Parser)]
#[command(name = "claim_mirror")]
struct Cli {
    #[command(flatten)]
    sweep: cli::SweepArgs,
}

fn main() -> std::process::ExitCode {
    let cli: Cli = cli::parse(&MIRROR, &ordered::mirror_help());
    cli::run_claim(MIRROR.binary, &cli.sweep, ordered::claim_mirror)
}
