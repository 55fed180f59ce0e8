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
use granular_drift::study::claims::scaling;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "claim_scaling",
    about = "Paper Fig. 4d-e and SM Fig. SystemSize: size effects of random packings (drift ~ N^-1/2, D ~ 1/N, D/<V>^2 flat) and of ordered packings (c = 1/N weakens, finite c levels off, stacks suppress the drift)",
    long_about = "Paper Fig. 4d-e and the supplement's size-effect figure.\n\n\
Random packings: N modules (N x 60 grains poured in an N x 32 mm period, the scenes \
scaling/quasi2d_random_n<N>.toml), one pour seed per realization, at Gamma = 0.7, 1.5, 3. Per run: <Vx_cm> \
with block errors, sigma^2(Vx_cm), the Welch spectrum of Vx_cm (interval means every 1.35 ms) and D = 2 pi L(0) \
of a single Lorentzian fitted on [0.1, 40] Hz (2 pi x the plateau when the fit leaves tau undetermined with the knee above the band). Checks: the \
exponent of the drift spread against N is consistent with -1/2 and excludes 0 (each Gamma); at Gamma > 1 the \
exponent of D is consistent with -1 and D/<V>^2 is flat.\n\n\
Ordered packings: the BL module of the layout reading (--reading; default the ordered claims' reading) \
replicated along x with c = 1/N, 0.5, 1 (asymmetric modules spread evenly) and along z (top module \
defect-free), with the structure probe, at Gamma = 0.7: the paper gives no Gamma for Fig. 4d (its Fig. 4a-c run BL \
at 1.25), and a rule on structure survival alone (scaling::ordered_gamma_rule: the first of 1.25, 1.0, 0.7 at \
which the reading's BL module stayed intact over half the window in the committed layout exploration) picks 0.7, \
since BL breaks within 0.15 s at 1.0 and 1.25; --ordered-gamma G runs another candidate (report under \
<report>/ordered_gamma/<G>/). Checks on the drift over the intact parts of the windows: c = 1/N weakens, c = 0.5 \
and 1 level off, the stack's drift falls.\n\n\
Default (about 460 CPU seconds: under 4 minutes on 2 idle cores, longer on a shared machine): random N = 1, 2, 4, three pour seeds, 1 s transient and 20 s \
measured per run; ordered rows N = 1, 2, 4 and stacks N = 1, 2, 3, three velocity seeds, 5 s measured. --full: \
random N = 1, 2, 4, 8, 16, 24 and ordered rows N = 1, 2, 4, 6, 8 and stacks N = 1..7, ten seeds, 100 s \
measured (360 runs, about 17-20 CPU hours: the README's \"Full sweep estimate\"; run it sharded, see \
experiments/slurm/claim_scaling.sh). --gammas sets the random packings' grid only; --seeds, --time, \
--transient and --block apply to both parts. Interrupted sweeps resume from the finished runs in --runs-dir; \
--shard k/n and --merge split a sweep over a job array (give a merge the same grid options as its shards).\n\n\
Writes summary.json, README.md, points.csv, runs.csv, run_fits.csv, ordered_points.csv, ordered_runs.csv, \
fig4e.png, sm_psd.png and fig4d.png into report/quick/claim_scaling/ (the quick default, not tracked by git) \
or report/claim_scaling/ (--full); --report DIR writes DIR/claim_scaling/; another --reading than the default \
writes under <report>/readings/<reading>/."
)]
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
    let grid = scaling::Grid {
        modules: cli.modules.clone(),
        ordered_x: cli.ordered_x.clone(),
        ordered_z: cli.ordered_z.clone(),
        ordered_gamma: cli.ordered_gamma,
    };
    cli::run_claim("claim_scaling", &cli.sweep, |cfg, started| {
        scaling::claim_scaling(cfg, grid, started)
    })
}
