//! `accuracy_cost`: what the paper's two time-saving choices (`dt = 0.2 t_ray` and Young's
//! moduli softened by 10^3 and 10^2) cost in accuracy, against wall time: a time-step series
//! and a modulus series, each measured on a grain-plate impact and on the statistics of
//! quasi2d_random ([`granular_drift::study::accuracy`], where the method is described).

use clap::Parser;
use granular_drift::study::accuracy::{self, AccuracyConfig};
use granular_drift::verdict::command_line;
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "accuracy_cost",
    about = "Error against wall time of the paper's time step (dt/t_ray 0.025..0.4) and softened modulus (x1..x1000): grain-plate impact (restitution, contact time) and quasi2d_random statistics (Var Vx_cm, mean KE) with standard errors; writes report/accuracy_cost/"
)]
struct Cli {
    /// Output directory.
    #[arg(long, default_value = "report/accuracy_cost")]
    out: PathBuf,
    /// Longer statistics: 40 s per run and 4 seeds (about 15 min on 2 idle cores) instead of 8 s
    /// and 2 seeds (about 2 min).
    #[arg(long)]
    full: bool,
    /// Vibrated seconds per statistical run after the warm-up (overrides the default/--full).
    #[arg(long)]
    seconds: Option<f64>,
    /// Warm-up after settling, not sampled, s.
    #[arg(long, default_value_t = 0.5)]
    warmup: f64,
    /// Independent packings (run seeds 1..N) per statistical variant (overrides --full).
    #[arg(long)]
    seeds: Option<u64>,
    /// Threads of the pool running the statistical runs (each run is single-threaded).
    #[arg(long, default_value_t = 2)]
    threads: usize,
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let args: Vec<String> = std::env::args().skip(1).collect();
    let cfg = AccuracyConfig {
        out: cli.out,
        full: cli.full,
        seconds: cli.seconds,
        warmup: cli.warmup,
        seeds: cli.seeds,
        threads: cli.threads,
        command: command_line("accuracy_cost", &args),
    };
    match accuracy::run(&cfg) {
        Ok(rows) => {
            print!("{}", accuracy::table(&rows));
            eprintln!(
                "wrote {}/accuracy_cost.json, accuracy_cost.csv, README.md, error_vs_wall_time.png",
                cfg.out.display()
            );
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
