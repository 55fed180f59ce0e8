//! `bench_engine`: engine throughput on the paper's scenes, single thread, three variants
//! (observables sampled, none, frictionless), interleaved runs in child processes, medians;
//! writes `report/bench/engine.json` ([`granular_drift::study::bench::engine`]).

use clap::Parser;
use granular_drift::study::bench::{check_out, count_in, engine, scale_arg};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "bench_engine",
    about = "Engine throughput (particle-steps/s) on quasi2d_random and cubic3d, single thread, median of 5 interleaved runs per variant; writes report/bench/engine.json"
)]
struct Cli {
    /// Runs per variant (median reported), 1 to 100.
    #[arg(long, default_value_t = 5, value_parser = count_in(1, 100))]
    runs: usize,
    /// Scale the simulated durations (1.0 = 2 s quasi2d, 0.2 s cubic3d), 0.001 to 100.
    #[arg(long, default_value_t = 1.0, value_parser = scale_arg, allow_negative_numbers = true)]
    scale: f64,
    /// Output JSON (an existing file is replaced only with --overwrite).
    #[arg(long, default_value = "report/bench/engine.json")]
    out: PathBuf,
    /// Replace the output file if it exists (such as the committed results).
    #[arg(long)]
    overwrite: bool,
    /// Internal: run one measurement `scene,variant,seconds` and print JSON.
    #[arg(long, hide = true)]
    child: Option<String>,
}

fn fail(e: impl std::fmt::Display) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::FAILURE
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Some(spec) = &cli.child {
        return match engine::child(spec) {
            Ok(one) => {
                println!("{}", serde_json::to_string(&one).unwrap_or_default());
                ExitCode::SUCCESS
            }
            Err(e) => fail(e),
        };
    }
    if let Err(e) = check_out(&cli.out, cli.overwrite) {
        return fail(e);
    }
    let exe = match std::env::current_exe() {
        Ok(e) => e,
        Err(e) => return fail(format!("cannot find own executable: {e}")),
    };
    let report = match engine::run(&exe, cli.runs, cli.scale) {
        Ok(r) => r,
        Err(e) => return fail(e),
    };
    for l in report.lines() {
        println!("{l}");
    }
    if let Err(e) = report.write(&cli.out) {
        return fail(e);
    }
    eprintln!("wrote {}", cli.out.display());
    ExitCode::SUCCESS
}
