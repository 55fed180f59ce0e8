//! `bench_vs_lammps`: our engine against LAMMPS (`lmp`) on the same deck (quasi2d_random, cubic3d
//! and the 24-module quasi-2D packing of 1440 grains), single thread, runs
//! interleaved in separate processes, and the throughput of an ensemble of independent
//! quasi2d_random runs on 1 and 2 threads; writes `report/bench/vs_lammps.json`
//! ([`granular_drift::study::bench::lammps`], where the method is described).

use clap::Parser;
use granular_drift::study::bench::lammps::{self, Config};
use granular_drift::study::bench::{check_out, count_in, scale_arg};
use granular_drift::verdict::command_line;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "bench_vs_lammps",
    about = "Our engine against LAMMPS on the same deck and steps (quasi2d_random, cubic3d, the 1440-grain 24-module quasi-2D packing), single thread, runs interleaved; and an ensemble of independent quasi2d_random runs on 1 vs 2 threads. Writes report/bench/vs_lammps.json"
)]
struct Cli {
    /// Runs per engine and scene, and per thread count of the ensemble (median reported; 3 to
    /// 100).
    #[arg(long, default_value_t = 5, value_parser = count_in(3, 100))]
    runs: usize,
    /// Scale the simulated durations (1.0 = 2 s quasi2d_random, 0.2 s cubic3d, 0.2 s of the 24-module packing, 2 s per
    /// ensemble member), 0.001 to 100.
    #[arg(long, default_value_t = 1.0, value_parser = scale_arg, allow_negative_numbers = true)]
    scale: f64,
    /// Output JSON (an existing file is replaced only with --overwrite).
    #[arg(long, default_value = "report/bench/vs_lammps.json")]
    out: PathBuf,
    /// Replace the output file if it exists (such as the committed results).
    #[arg(long)]
    overwrite: bool,
    /// Members of the ensemble, 2 to 64.
    #[arg(long, default_value_t = 8, value_parser = count_in(2, 64))]
    ensemble: usize,
    /// Internal: one measurement (`ours,<scene>,<csv>,<steps>` or
    /// `ensemble,<threads>,<dir>,<members>,<steps>`); prints JSON.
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
        return match lammps::child(spec) {
            Ok(json) => {
                println!("{json}");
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
    let args: Vec<String> = std::env::args().skip(1).collect();
    let cfg = Config {
        runs: cli.runs,
        scale: cli.scale,
        ensemble: cli.ensemble,
        command: command_line("bench_vs_lammps", &args),
    };
    let report = match lammps::run(&exe, &cfg) {
        Ok(r) => r,
        Err(e) => return fail(e),
    };
    for l in report.lines() {
        println!("{l}");
    }
    if let Some(d) = cli.out.parent() {
        let _ = std::fs::create_dir_all(d);
    }
    if let Err(e) = report.write(&cli.out) {
        return fail(e);
    }
    eprintln!("wrote {}", cli.out.display());
    ExitCode::SUCCESS
}
