//! `make_report`: writes `report/README.md` from what the experiment binaries left under
//! `report/`: the table of claims with their verdicts, the figures, the benchmarks, the LAMMPS
//! cross-checks, and every assumption and deviation from the paper
//! ([`granular_drift::study::report`]).
//!
//! It only reads results; run the experiments first (`claim_* --full`, `bench_*`,
//! `drift crosscheck`). The quick default's `report/quick/` is not part of the report.

use clap::Parser;
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "make_report",
    about = "Collect report/*/summary.json, benchmarks and cross-checks into report/README.md"
)]
struct Cli {
    /// Report directory.
    #[arg(long, default_value = "report")]
    dir: PathBuf,
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    match granular_drift::study::report::write_report(&cli.dir) {
        Ok(p) => {
            println!("wrote {}", p.display());
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
