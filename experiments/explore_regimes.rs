//! `explore_regimes` (issue 28): the stated model's regime map. Where in Gamma do the ordered
//! layouts stay intact, do random packings drift and do they fluidize, under the paper's table
//! and under each choice it leaves open ([`granular_drift::study::regimes`]). The quick default
//! writes `report/quick/explore_regimes/`, `--full` writes `report/explore_regimes/`.

#[path = "cli/mod.rs"]
mod cli;

use clap::Parser;
use granular_drift::study::regimes::{report::change_text, screen, variants};
use granular_drift::verdict::command_line;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "explore_regimes",
    about = "The stated model's regime map: Gamma_s (ordered layouts stop being intact), Gamma_d (random packings stop drifting), Gamma_f (random packings become fluid), under the paper's table and one change at a time of what it leaves open",
    long_about = "The stated model's regime map (issue 28).\n\n\
Runs random packings (quasi2d_random, one pour seed per realization) and the ordered BL, BR and FC of the \
ordered claims' default reading and of plate_mirror-settle on a log-spaced Gamma grid (0.5 to 45, a factor \
sqrt 2 apart; the ordered layouts up to 4) at f = 100 Hz. Every run carries the structure probe (ordered), \
the fluidity probe (per 1 s lag: the relative mean square displacement in R_min^2 and the fraction of the \
grains that changed neighbours), the bottom layer's flight fraction and the lid's contacts, the bottom plate's \
sliding fraction (claim_sliding's definition), the drift with its block error and the blocking check, and \
sigma^2(Vx_cm). The rules (src/study/regimes/rules.rs, fixed before any run) decide per run whether it is \
intact, fluid and drifting, per point by majority with a Wilson check of the seeds, and place each boundary \
(Gamma_s, Gamma_d, Gamma_f) with an interval from the grid and the seeds. A run stopped by the engine's overlap \
guard is recorded as the limit of the model's validity (the guard is never loosened).\n\n\
The variants (src/study/regimes/variants.rs, fixed before any run; --list prints them with their reasons): the \
paper's table, then one change at a time: grain-grain restitution 0.95, 0.9, 0.7, grain-grain gamma_t x0.1 and \
x10, grain-grain and grain-plate friction 0.3 and 0.8, plate damping x0.1 and x10, a frictionless lid and no \
lid, the side-wall gap 2 R (1 +- 1e-3), the lattices' velocity spread x0 and x5, Gamma read as peak-to-peak, \
stiffer grains (x10, restitution kept; random packings).\n\n\
Default (a tiny map, about a minute on 2 cores): the paper's table and e = 0.7, random packings at Gamma 0.5, \
1.41, 4, 11.3, 32 (3 seeds), BL and FC of the default reading at 0.5, 1, 2 (2 seeds), 4 s measured; its README \
estimates the full screen's cost per variant from the measured rates. --full: every variant, the whole grid, \
5 pour seeds and 3 velocity seeds, 0.5 s transient + 8 s measured (random) and 0.5 s + 3 s (ordered), \
short windows the rules allow (their power is stated in the README); about an hour of one core; its runs \
are kept in report/explore_regimes/runs/ (compact, committed) unless --runs-dir says otherwise; run it sharded \
(--shard k/n, then --merge; experiments/slurm/explore_regimes.sh). --variants runs a subset (the paper's is always \
added); --gammas, --seeds, --time, --transient and --block apply to every family; --reading restricts the \
ordered layouts to one reading.\n\n\
Writes summary.json (per variant the boundaries with their intervals and per Gamma and family the regime labels), \
runs.csv, points.csv, boundaries.csv, restitution.csv, null_model.csv (the whole-window null model of the ordered \
claims' sign changes, from their committed runs), phase_diagram.png, phase_diagrams_all.png, boundary_shift.png \
and README.md into report/quick/explore_regimes/ or report/explore_regimes/ (--full; --report DIR writes \
DIR/explore_regimes/)."
)]
struct Cli {
    #[command(flatten)]
    sweep: cli::SweepArgs,
    /// Run only these variants, comma-separated (the paper's table is always added).
    #[arg(long, value_delimiter = ',')]
    variants: Option<Vec<String>>,
    /// Print the list of variants with their reasons and exit.
    #[arg(long)]
    list: bool,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if cli.list {
        for v in variants::variants() {
            println!(
                "{:<20} {}\n{:<20} ({:?}) {}\n",
                v.name,
                change_text(&v),
                "",
                v.families,
                v.justification
            );
        }
        return ExitCode::SUCCESS;
    }
    let args: Vec<String> = std::env::args().skip(1).collect();
    let command = command_line(screen::NAME, &args);
    let opts = screen::Options {
        variants: cli.variants.clone(),
    };
    cli::run_claim(screen::NAME, &cli.sweep, |cfg, started| {
        if let Some(readme) = screen::run(cfg, &opts, started, &command)? {
            println!("{}: wrote {}", screen::NAME, readme.display());
        }
        Ok(None)
    })
}
