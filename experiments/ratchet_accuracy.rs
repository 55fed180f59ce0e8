//! `ratchet_accuracy`: error of the drift velocity against wall time for the ratchet
//! integrators at `D = 0`, against the exact piecewise solution; writes
//! `report/ratchet_accuracy/{accuracy.csv, summary.json, accuracy.png}`
//! ([`granular_drift::ratchet::accuracy`]).

use clap::Parser;
use granular_drift::ratchet::accuracy::{self, Config};
use std::path::PathBuf;

#[derive(Parser, Debug)]
#[command(about = "Drift-velocity error against wall time for the ratchet integrators (D = 0)")]
struct Args {
    /// Parameter file ([model], [run]; default experiments/scenes/ratchet_default.toml).
    #[arg(long)]
    params: Option<PathBuf>,
    /// Driving amplitudes of the test points.
    #[arg(long, value_delimiter = ',', default_value = "15,20,30")]
    a_values: Vec<f64>,
    /// Asymmetry of the test points.
    #[arg(long, default_value_t = 0.5, allow_hyphen_values = true)]
    epsilon: f64,
    /// Output directory.
    #[arg(long, default_value = "report/ratchet_accuracy")]
    out_dir: PathBuf,
}

fn main() -> std::process::ExitCode {
    let a = Args::parse();
    let cfg = Config {
        params: a.params,
        a_values: a.a_values,
        epsilon: a.epsilon,
        out_dir: a.out_dir,
    };
    match accuracy::run(&cfg, |line| println!("{line}")) {
        Ok(_) => {
            println!("wrote {}", cfg.out_dir.display());
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::from(2)
        }
    }
}
