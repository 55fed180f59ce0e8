//! `explore_layouts`: which reading of the paper's Fig. 1b-g keeps its ordered structure under
//! vibration (issue 9). Runs every candidate (reading x preparation) on the survival grid with
//! the structure probe, applies the admission rule fixed in `src/study/claims/layouts.rs` (on
//! survival only) and writes `report/explore_layouts/`.

use clap::Parser;
use granular_drift::study::claims::harness::SweepArgs;
use granular_drift::study::claims::layouts;
use std::process::exit;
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
Default (a few minutes on 2 cores): 2 seeds, 5 s measured. --full: 5 seeds, 20 s measured (the \
rule's window; about 20 minutes on 2 idle cores). Runs are kept in --runs-dir (resume, \
--shard k/n and --merge as for the claims).\n\n\
Writes <report>/explore_layouts/{summary.json, survival.csv, drift.csv, survival.png, README.md}."
)]
struct Cli {
    #[command(flatten)]
    sweep: SweepArgs,
}

fn main() {
    let started = Instant::now();
    let cli = Cli::parse();
    let args = &cli.sweep;
    let fail = |e: String| -> ! {
        eprintln!("explore_layouts: {e}");
        exit(2)
    };
    let Some(e) = layouts::run(args).unwrap_or_else(|e| fail(e)) else {
        return;
    };
    let dir = args.report.join("explore_layouts");
    layouts::write_outputs(&dir, &e, args.full, started.elapsed().as_secs_f64())
        .unwrap_or_else(|e| fail(e));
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
}
