//! `bench_threads`: one run on 1 and 2 threads against LAMMPS serial and `mpirun -np 2` on the
//! cubic cell, the 24-module packing and a 10 400-grain scene, and our speed-up on 2 threads
//! against the size; writes `report/bench/threads.json` and `threads.png`
//! ([`granular_drift::study::bench::threads`], where the method is described).

use clap::Parser;
use granular_drift::study::bench::threads::{self, Config};
use granular_drift::study::bench::{check_out, count_in, scale_arg};
use granular_drift::verdict::command_line;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "bench_threads",
    about = "One run on 1 and 2 threads: ours (--threads 1 / --threads 2) against LAMMPS serial and mpirun -np 2 on cubic3d (2600 grains), the 24-module quasi-2D packing (1440) and cubic3d_n4 (10400), same settled state and steps, runs in turn in separate processes; then our speed-up on exactly 2 threads against the size (240 to 10400 grains). Writes report/bench/threads.json and threads.png. Needs lmp and mpirun (Debian: lammps, openmpi-bin)"
)]
struct Cli {
    /// Rounds per scene and pairs per point of the curve (medians reported), 3 to 100.
    #[arg(long, default_value_t = 5, value_parser = count_in(3, 100))]
    runs: usize,
    /// Scale the simulated durations (1.0 = 0.27 s cubic3d, 0.2 s of the 24 modules, 0.054 s
    /// of cubic3d_n4), 0.001 to 100.
    #[arg(long, default_value_t = 1.0, value_parser = scale_arg, allow_negative_numbers = true)]
    scale: f64,
    /// Leave out the curve against the size.
    #[arg(long)]
    no_curve: bool,
    /// Output JSON (an existing file is replaced only with --overwrite); the figure goes next
    /// to it with the extension .png.
    #[arg(long, default_value = "report/bench/threads.json")]
    out: PathBuf,
    /// Replace the output files if they exist (such as the committed results).
    #[arg(long)]
    overwrite: bool,
    /// Internal: one measurement (`ours,<scene>,<csv>,<steps>,<threads>[,exact][,equal]`);
    /// prints JSON.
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
        return match threads::child(spec) {
            Ok(json) => {
                println!("{json}");
                ExitCode::SUCCESS
            }
            Err(e) => fail(e),
        };
    }
    let png = cli.out.with_extension("png");
    for f in [&cli.out, &png] {
        if let Err(e) = check_out(f, cli.overwrite) {
            return fail(e);
        }
    }
    let exe = match std::env::current_exe() {
        Ok(e) => e,
        Err(e) => return fail(format!("cannot find own executable: {e}")),
    };
    let args: Vec<String> = std::env::args().skip(1).collect();
    let cfg = Config {
        runs: cli.runs,
        scale: cli.scale,
        no_curve: cli.no_curve,
        command: command_line("bench_threads", &args),
    };
    let report = match threads::run(&exe, &cfg) {
        Ok(r) => r,
        Err(e) => return fail(e),
    };
    for l in report.lines() {
        println!("{l}");
    }
    if let Some(d) = cli.out.parent() {
        let _ = std::fs::create_dir_all(d);
    }
    if let Err(e) = report.write(&cli.out).and_then(|()| report.figure(&png)) {
        return fail(e);
    }
    eprintln!("wrote {} and {}", cli.out.display(), png.display());
    ExitCode::SUCCESS
}
