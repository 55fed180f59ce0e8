//! `claim_mirror`: mirroring the defect layout through the vertical plane (`x -> -x`, the
//! paper's "reflection with respect to z") reverses the drift (paper Fig. 2c-d).
//!
//! Runs the six ordered layouts (FC, SD, BL, BR, TL, TR) on a `Gamma` grid with five velocity
//! seeds each, and decides: BL/BR and TL/TR drift in opposite directions with comparable
//! magnitude; the x-reflection (BL/TL, BR/TR) changes the magnitude and only sometimes the
//! sign; the sign changes at least twice with `Gamma` in 0.8-1.05 at fixed layout. Writes
//! `report/claim_mirror/` (summary.json, points.csv, runs.csv, fig2c.png, fig2d.png). The runs
//! are shared with `claim_symmetry` (same directory, same keys): whichever runs second reuses
//! them.

use clap::Parser;
use granular_drift::study::claims::harness::{self, Finish, SweepArgs};
use granular_drift::study::claims::ordered;
use std::process::exit;
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "claim_mirror",
    about = "Paper Fig. 2c-d: mirror-image defect layouts (BL/BR, TL/TR) drift in opposite directions",
    long_about = "Paper Fig. 2c-d: mirror-image defect layouts (BL/BR, TL/TR) drift in opposite \
directions with comparable magnitude; the x-reflection (BL/TL, BR/TR) changes the magnitude and \
only sometimes the sign; the sign of the drift changes more than once with Gamma in 0.8-1.05.\n\n\
Default (about 8 minutes on 2 cores): the six ordered layouts at Gamma = 0.7, 0.8, 0.9, 1.0, \
1.25, five velocity seeds, 1 s transient and 10 s measured per run. --full: the paper's grid \
0.6-3.0 with the zoom 0.8-1.05 in steps of 0.05, 20 s measured. The runs are shared with \
claim_symmetry. Interrupted sweeps resume from the finished runs in --runs-dir; --shard k/n and \
--merge split a sweep over a job array.\n\n\
Writes report/claim_mirror/{summary.json, points.csv, runs.csv, fig2c.png, fig2d.png}."
)]
struct Cli {
    #[command(flatten)]
    sweep: SweepArgs,
    /// The reading of the paper's layouts (see report/packings/README.md): plate_mirror-settle,
    /// plate_mirror-nosettle, cluster_flip-settle, cluster_flip-nosettle, eight_columns-settle,
    /// eight_columns-nosettle. Default: the one explore_layouts selected. Another reading
    /// writes under <report>/readings/<reading>/.
    #[arg(long)]
    reading: Option<String>,
}

fn fail(msg: impl std::fmt::Display) -> ! {
    eprintln!("claim_mirror: {msg}");
    exit(2)
}

fn main() {
    let started = Instant::now();
    let cli = Cli::parse();
    let reading = ordered::reading(cli.reading.as_deref()).unwrap_or_else(|e| fail(e));
    let mut args = cli.sweep.clone();
    if reading.name() != ordered::DEFAULT_READING {
        args.report = args.report.join("readings").join(reading.name());
    }
    let args = &args;
    let Some(sweep) = ordered::run_sweep("claim_mirror", args, reading).unwrap_or_else(|e| fail(e))
    else {
        return;
    };
    let pts = &sweep.points;
    let checks = ordered::mirror_checks(&sweep);
    let (plate, figures) = ordered::write_outputs(&args.report.join("claim_mirror"), &sweep)
        .unwrap_or_else(|e| fail(e));
    let sign_counts: Vec<_> = ordered::ASYMMETRIC
        .iter()
        .map(|l| {
            (
                l.to_string(),
                ordered::sign_changes(&sweep.intact, l, ordered::ZOOM),
            )
        })
        .collect();
    harness::finish(
        args,
        Finish {
            claim: "claim_mirror",
            statement: "when the defect configuration is mirrored with respect to the z-axis, e.g. BL -> BR \
                        or TR -> TL, at a given Gamma <Vx_cm> changes its sign remaining with comparable \
                        magnitude; a reflection with respect to x changes the magnitude, the sign only for \
                        a few Gamma; at fixed layout the sign changes several times in 0.8 <= Gamma <= 1.05",
            criterion: "overall = not_reproduced if any check is, else inconclusive if any is, else reproduced",
            checks,
            metrics: serde_json::json!({
                "points": pts,
                "intact_points": sweep.intact,
                "reading": reading.name(),
                "whole_window_checks": ordered::whole_window_checks(pts, "claim_mirror"),
                "plate": plate,
                "sign_changes_in_zoom": sign_counts,
            }),
            assumptions: ordered::assumptions(reading),
            results: &sweep.results,
            plan: &sweep.plan,
            scenes: &sweep.scenes,
            started,
            ran: sweep.ran,
            reused: sweep.reused,
            figures,
            tables: ordered::tables(&sweep, "claim_mirror"),
        },
    )
    .unwrap_or_else(|e| fail(e));
}
