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
    /// Mark the discussion of CLAIM (e.g. claim_mirror) as written for its summary's current
    /// numbers (its first line becomes the summary's verdict digest), after checking it by hand
    /// against the tables; then write the report. Repeatable.
    #[arg(long, value_name = "CLAIM")]
    stamp: Vec<String>,
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    // the v2 blocks first (the digest covers them), then the stamps, then the report
    if !cli.stamp.is_empty() {
        if let Err(e) = granular_drift::study::verdicts_v2::write_all_with(&cli.dir, true) {
            eprintln!("error: {e}");
            return std::process::ExitCode::FAILURE;
        }
    }
    for claim in &cli.stamp {
        match granular_drift::study::verdicts_v2::stamp(&cli.dir, claim) {
            Ok(d) => println!("stamped {claim}'s discussion with {d}"),
            Err(e) => {
                eprintln!("error: --stamp {claim}: {e}");
                return std::process::ExitCode::FAILURE;
            }
        }
    }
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
