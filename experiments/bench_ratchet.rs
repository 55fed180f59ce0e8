//! `bench_ratchet`: steps per second of the ratchet integrators (release build, several runs,
//! median). Writes `report/bench/ratchet.json`.
//!
//! Each measurement runs one trajectory of `--t-total` seconds at `dt = 1e-4` on one thread
//! (caption parameters, `eps = 0.5`, `A_x = 20`), repeated `--repeats` times; the median wall
//! time gives steps/s. The target of the issue is `>= 5e7` Euler–Maruyama steps/s per thread.

use clap::Parser;
use granular_drift::ratchet::{
    run_euler, run_euler_events, run_exact, Model, ModelParams, RunParams,
};
use granular_drift::study::experiment::Verdict;
use granular_drift::util::fs::write_json_atomic;
use std::path::PathBuf;
use std::time::Instant;

/// Target of the issue: Euler–Maruyama steps per second per thread.
const TARGET_STEPS_PER_SECOND: f64 = 5e7;

#[derive(Parser, Debug)]
#[command(about = "Benchmark the ratchet integrators (steps per second, median of repeats)")]
struct Args {
    /// Simulated time per run (s); a whole number of driving periods.
    #[arg(long, default_value_t = 200.0)]
    t_total: f64,
    /// Time step (s).
    #[arg(long, default_value_t = 1e-4)]
    dt: f64,
    /// Repeats per measurement (the median is reported).
    #[arg(long, default_value_t = 7)]
    repeats: usize,
    /// Output JSON.
    #[arg(long, default_value = "report/bench/ratchet.json")]
    out: PathBuf,
}

#[derive(serde::Serialize)]
struct Entry {
    integrator: &'static str,
    noise_d: f64,
    steps: u64,
    median_seconds: f64,
    min_seconds: f64,
    max_seconds: f64,
    steps_per_second: f64,
}

fn main() {
    let args = Args::parse();
    let run = RunParams {
        t_total: args.t_total,
        t_transient: 0.0,
        dt: args.dt,
        sample_dt: 0.025,
        ..RunParams::default()
    };
    if let Err(e) = run.validate("command line", ModelParams::default().f) {
        eprintln!("error: {e}");
        std::process::exit(2);
    }
    let steps = (args.t_total / args.dt).round() as u64;
    let mut entries = Vec::new();
    let cases: [(&'static str, f64); 5] = [
        ("euler", 0.0),
        ("euler", 1e-3),
        ("euler_events", 0.0),
        ("euler_events", 1e-3),
        ("exact", 0.0),
    ];
    let mut sink = 0.0;
    for (name, d) in cases {
        let model = Model::new(ModelParams {
            epsilon: 0.5,
            a_x: 20.0,
            noise_d: d,
            ..ModelParams::default()
        });
        let mut times = Vec::new();
        for r in 0..args.repeats.max(1) {
            let t = Instant::now();
            let out = match name {
                "euler" => run_euler(&model, &run, r as u64),
                "euler_events" => run_euler_events(&model, &run, r as u64),
                _ => run_exact(&model, &run),
            };
            times.push(t.elapsed().as_secs_f64());
            sink += out.xu[out.xu.len() - 1];
        }
        times.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
        let med = times[times.len() / 2];
        let e = Entry {
            integrator: name,
            noise_d: d,
            steps,
            median_seconds: med,
            min_seconds: times[0],
            max_seconds: times[times.len() - 1],
            steps_per_second: steps as f64 / med,
        };
        println!(
            "{:<13} D={:<6} {:>10} steps  median {:.4} s  -> {:.3e} steps/s{}",
            e.integrator,
            e.noise_d,
            e.steps,
            e.median_seconds,
            e.steps_per_second,
            if name == "exact" {
                "  (exact: 'steps' = T/dt equivalent; brackets switches on a 0.025 s grid)"
            } else {
                ""
            }
        );
        entries.push(e);
    }
    let em_worst = entries
        .iter()
        .filter(|e| e.integrator == "euler")
        .map(|e| e.steps_per_second)
        .fold(f64::INFINITY, f64::min);
    let verdict = if em_worst >= TARGET_STEPS_PER_SECOND {
        Verdict::Reproduced
    } else {
        Verdict::NotReproduced
    };
    println!(
        "Euler–Maruyama worst case {em_worst:.3e} steps/s per thread; target {TARGET_STEPS_PER_SECOND:.0e}: {}",
        if verdict == Verdict::Reproduced { "met" } else { "NOT met" }
    );
    let doc = serde_json::json!({
        "benchmark": "ratchet integrators, one thread",
        "parameters": {"epsilon": 0.5, "a_x": 20.0, "t_total": args.t_total, "dt": args.dt,
                        "repeats": args.repeats, "statistic": "median wall time"},
        "target_euler_steps_per_second": TARGET_STEPS_PER_SECOND,
        "euler_worst_steps_per_second": em_worst,
        "target_met": verdict == Verdict::Reproduced,
        "entries": entries,
        "version": granular_drift::study::experiment::crate_version(),
        "checksum_ignore": sink,
    });
    if let Err(e) = write_json_atomic(&args.out, &doc) {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
    println!("wrote {}", args.out.display());
}
