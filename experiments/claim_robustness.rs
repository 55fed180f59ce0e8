//! `claim_robustness`: every DEM claim's key checks re-decided under the choices the paper does
//! not fix (issue 13): stiffness x10 and x100 with the restitution kept, dt / 2, the
//! preparation of the packing, the settle time, the measured window and the reading of the
//! ordered layouts; a check is robust when every variant keeps its base verdict
//! ([`granular_drift::study::claims::robustness`]). The quick default writes
//! `report/quick/claim_robustness/`, `--full` writes `report/claim_robustness/`.

#[path = "cli/mod.rs"]
mod cli;

use clap::Parser;
use granular_drift::study::claims::{robustness, ROBUSTNESS};

#[derive(Parser)]
#[command(name = "claim_robustness")]
struct Cli {
    #[command(flatten)]
    sweep: cli::SweepArgs,
    /// Skip the ratchet's noise sensitivity (ratchet_noise.*), which otherwise runs whenever
    /// the summary is written (also with --merge).
    #[arg(long)]
    no_ratchet: bool,
}

fn main() -> std::process::ExitCode {
    let cli: Cli = cli::parse(&ROBUSTNESS, &robustness::help());
    let no_ratchet = cli.no_ratchet;
    cli::run_claim(ROBUSTNESS.binary, &cli.sweep, |cfg, started| {
        robustness::claim_with_ratchet(cfg, started, !no_ratchet)
    })
}
