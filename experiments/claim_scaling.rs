//! `claim_scaling`: size effects of random packings (paper Fig. 4e and the supplement's
//! Fig. "SystemSize" b-c): the drift falls as N^-1/2, the fast-component diffusivity D as
//! N^-1 for Gamma > 1, and D/<V>^2 does not depend on N
//! ([`granular_drift::study::claims::scaling::claim_scaling`]). The quick default writes
//! `report/quick/claim_scaling/`, `--full` writes `report/claim_scaling/`. The ordered part
//! (Fig. 4d) waits for the layout reading of issue 9.

#[path = "cli/mod.rs"]
mod cli;

use clap::Parser;
use granular_drift::study::claims::scaling;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "claim_scaling",
    about = "Paper Fig. 4e and SM Fig. SystemSize: size effects of random packings (drift ~ N^-1/2, D ~ 1/N, D/<V>^2 flat)",
    long_about = "Paper Fig. 4e and the supplement's size-effect figure: random packings of N modules (N x 60 \
grains poured in an N x 32 mm period, the scenes scaling/quasi2d_random_n<N>.toml), one pour seed per \
realization, at Gamma = 0.7, 1.5, 3. Per run: <Vx_cm> with block errors, sigma^2(Vx_cm), the Welch spectrum \
of Vx_cm (interval means every 1.35 ms) and D = 2 pi L(0) of a single Lorentzian fitted on [0.1, 40] Hz \
(2 pi x the plateau when the band holds no knee). Checks: the exponent of the drift spread against N is \
consistent with -1/2 and excludes 0 (each Gamma); at Gamma > 1 the exponent of D is consistent with -1 and \
D/<V>^2 is flat.\n\n\
Default (about 3 minutes on 2 idle cores): N = 1, 2, 4, three pour seeds, 1 s transient and 20 s measured per \
run. --full: N = 1, 2, 4, 8, 16, 24, ten pour seeds, 100 s measured (about 11 CPU-hours: run it sharded, see \
experiments/slurm/claim_scaling.sh). Interrupted sweeps resume from the finished runs in --runs-dir; --shard \
k/n and --merge split a sweep over a job array.\n\n\
Writes summary.json, README.md, points.csv, runs.csv, run_fits.csv, fig4e.png and sm_psd.png into \
report/quick/claim_scaling/ (the quick default, not tracked by git) or report/claim_scaling/ (--full); \
--report DIR writes DIR/claim_scaling/."
)]
struct Cli {
    #[command(flatten)]
    sweep: cli::SweepArgs,
    /// Module counts N, comma-separated (default 1,2,4; with --full 1,2,4,8,16,24).
    #[arg(long, value_delimiter = ',')]
    modules: Option<Vec<usize>>,
    /// Write the scenes scaling/quasi2d_random_n<N>.toml of the full grid into --scenes from
    /// the base scene (study::claims::scaling::random_modules) and exit.
    #[arg(long)]
    write_scenes: bool,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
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
    let modules = cli.modules.clone();
    cli::run_claim("claim_scaling", &cli.sweep, |cfg, started| {
        scaling::claim_scaling(cfg, modules, started)
    })
}
