//! `claim_scaling`: size effects of random packings (paper Fig. 4e and the supplement's
//! Fig. "SystemSize" b-c): the drift falls as N^-1/2, the fast-component diffusivity D as
//! N^-1 for Gamma > 1, and D/<V>^2 does not depend on N
//! ([`granular_drift::study::claims::scaling::claim_scaling`]). The quick default writes
//! `report/quick/claim_scaling/`, `--full` writes `report/claim_scaling/`. The ordered part
//! (Fig. 4d): module BL of the layout reading (`--reading`, default the one the ordered claims
//! use) replicated along x at c = 1/N, 0.5, 1 and along z with a defect-free top module.

#[path = "cli/mod.rs"]
mod cli;

use clap::Parser;
use granular_drift::study::claims::{scaling, SCALING};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "claim_scaling")]
struct Cli {
    #[command(flatten)]
    sweep: cli::SweepArgs,
    /// Random packings: module counts N, comma-separated (default 1,2,4; with --full
    /// 1,2,4,8,16,24); `--modules` without a value runs none.
    #[arg(long, value_delimiter = ',', num_args = 0..)]
    modules: Option<Vec<usize>>,
    /// Ordered rows along x: module counts (default 1,2,4; with --full 1,2,4,6,8); c = 0.5 uses
    /// the even ones; `--ordered-x` without a value runs none.
    #[arg(long, value_delimiter = ',', num_args = 0..)]
    ordered_x: Option<Vec<usize>>,
    /// Ordered stacks along z: module counts (default 1,2,3; with --full 1..7); `--ordered-z` without a value
    /// runs none.
    #[arg(long, value_delimiter = ',', num_args = 0..)]
    ordered_z: Option<Vec<usize>>,
    /// Gamma of the ordered part (default 0.7, the survival rule's choice; the paper's Fig.
    /// 4a-c use 1.25). Another value writes under <report>/ordered_gamma/<G>/.
    #[arg(long)]
    ordered_gamma: Option<f64>,
    /// Write the scenes scaling/quasi2d_random_n<N>.toml of the full grid into --scenes from
    /// the base scene (study::claims::scaling::random_modules) and exit.
    #[arg(long)]
    write_scenes: bool,
}

fn main() -> ExitCode {
    let cli: Cli = cli::parse(&SCALING, &scaling::help());
    if cli.write_scenes {
        return match scaling::write_module_scenes(&cli.sweep.scenes) {
            Ok(paths) => {
                for p in paths {
                    println!("wrote {}", p.display());
                }
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("claim_scaling: {e}");
                ExitCode::from(2)
            }
        };
    }
    let grid = scaling::Grid {
        modules: cli.modules.clone(),
        ordered_x: cli.ordered_x.clone(),
        ordered_z: cli.ordered_z.clone(),
        ordered_gamma: cli.ordered_gamma,
    };
    cli::run_claim(SCALING.binary, &cli.sweep, |cfg, started| {
        scaling::claim_scaling(cfg, grid, started)
    })
}
