//! `bench_ratchet`: steps per second of the ratchet integrators (release build, several runs,
//! median); writes `report/bench/ratchet.json` ([`granular_drift::ratchet::bench`]).

use clap::Parser;
use granular_drift::ratchet::bench::{self, TARGET_STEPS_PER_SECOND};
use granular_drift::study::bench::{check_figure, check_out, count_in};
use granular_drift::util::fs::write_json_atomic;
use granular_drift::verdict::Verdict;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(about = "Benchmark the ratchet integrators (steps per second, median of repeats)")]
struct Args {
    /// Simulated time per run (s); a whole number of driving periods.
    #[arg(long, default_value_t = 200.0)]
    t_total: f64,
    /// Time step (s).
    #[arg(long, default_value_t = 1e-4)]
    dt: f64,
    /// Repeats per measurement (the median is reported), 1 to 100.
    #[arg(long, default_value_t = 7, value_parser = count_in(1, 100))]
    repeats: usize,
    /// Output JSON (an existing file is replaced only with --overwrite).
    #[arg(long, default_value = "report/bench/ratchet.json")]
    out: PathBuf,
    /// Replace the output file if it exists (such as the committed results).
    #[arg(long)]
    overwrite: bool,
}

fn main() -> ExitCode {
    let args = Args::parse();
    if let Err(e) = check_out(&args.out, args.overwrite) {
        eprintln!("error: {e}");
        return ExitCode::from(2);
    }
    let r = match bench::run(args.t_total, args.dt, args.repeats) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    for e in &r.entries {
        println!("{}", e.line());
    }
    if r.entries.is_empty() {
        eprintln!("error: no measurement (nothing written)");
        return ExitCode::FAILURE;
    }
    let figures = r
        .entries
        .iter()
        .map(|e| {
            (
                format!("{} D={} steps/s", e.integrator, e.noise_d),
                e.steps_per_second,
            )
        })
        .chain([(
            "Euler–Maruyama worst case steps/s".to_string(),
            r.euler_worst,
        )]);
    for (what, v) in figures {
        if let Err(e) = check_figure(&what, v) {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    }
    println!(
        "Euler–Maruyama worst case {:.3e} steps/s per thread; target {TARGET_STEPS_PER_SECOND:.0e}: {}",
        r.euler_worst,
        if r.verdict == Verdict::Reproduced { "met" } else { "NOT met" }
    );
    if let Err(e) = write_json_atomic(&args.out, &r.json) {
        eprintln!("error: {e}");
        return ExitCode::FAILURE;
    }
    println!("wrote {}", args.out.display());
    ExitCode::SUCCESS
}
