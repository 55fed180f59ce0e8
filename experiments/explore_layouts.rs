//! `explore_layouts`: which reading of the paper's Fig. 1b-g keeps its ordered structure under
//! vibration (issue 9). Runs every candidate (reading x preparation) on the survival grid with
//! the structure probe, applies the admission rule fixed in `src/study/claims/layouts.rs` (on
//! survival only) and writes `<report>/explore_layouts/`.

#[path = "cli/mod.rs"]
mod cli;

use clap::Parser;
use granular_drift::study::claims::layouts;
use granular_drift::study::error::StudyError;
use granular_drift::verdict::Verdict;
use std::process::ExitCode;
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "explore_layouts",
    about = "Which reading of the paper's ordered layouts keeps its structure under vibration",
    long_about = "Runs FC, SD, BL, BR, TL, TR under every candidate reading of the paper's \
Fig. 1b-g (plate_mirror: today's, T layouts reflected through the packing's mid-plane; \
cluster_flip: T layouts reflected through the defect cluster's own row, near the plate; \
eight_columns: 8 sites per row with the text's 32 mm period) and preparation (settle: 0.5 s \
under gravity before the vibration, as the committed scenes; nosettle: the exact lattice with \
Gaussian velocities) at Gamma = 0.7, 1.0, 1.25, 1.5 with the structure probe, and decides \
which candidates are admissible by a rule on survival alone: BL and BR intact over >= 80 % of \
the measured window at Gamma = 1.25 in more than half of the seeds.\n\n\
Default (84 s wall, 158 CPU-s measured on 2 cores): Gamma = 0.7 and 1.25, 1 seed, 5 s measured (64 runs), \
writes report/quick/explore_layouts/. --full: the four Gamma, 5 seeds, 20 s measured (the \
rule's window; 640 runs: 17155 s of run time, about 2.4 h wall, on 2 cores shared with other jobs; on 2 idle \
cores about 30 min, from the 5.5 s per run of claim_mirror --full's 870 runs of the same length), writes \
report/explore_layouts/. Runs are kept in --runs-dir (resume, --shard k/n and --merge as for \
the claims).\n\n\
Writes summary.json, survival.csv, drift.csv, survival.png and README.md."
)]
struct Cli {
    #[command(flatten)]
    sweep: cli::SweepArgs,
}

fn run(
    cfg: &granular_drift::study::claims::harness::SweepConfig,
    started: Instant,
) -> Result<Option<Verdict>, StudyError> {
    let Some(e) = layouts::run(cfg)? else {
        return Ok(None);
    };
    let dir = cfg.report_dir("explore_layouts");
    layouts::write_outputs(&dir, &e, cfg.full, started.elapsed().as_secs_f64())?;
    match &e.selection {
        Some(s) => println!(
            "explore_layouts: selected {} ({}); wrote {}",
            s.selected,
            if s.admissible {
                "admissible"
            } else {
                "no candidate admissible: fallback"
            },
            dir.display()
        ),
        None => println!("explore_layouts: no candidate; wrote {}", dir.display()),
    }
    Ok(None)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    cli::run_claim("explore_layouts", &cli.sweep, run)
}
