//! `claim_symmetry`: mirror-symmetric packings (FC, SD) do not drift, asymmetric ones (BL, BR,
//! TL, TR) do (paper Fig. 2c).
//!
//! Runs the six ordered layouts on a `Gamma` grid with five velocity seeds each and decides:
//! FC and SD have `|<V_x^CM>|` within 3 standard errors of zero at every `Gamma`; the
//! asymmetric layouts drift significantly at low `Gamma`. Reports where the drift stops being
//! resolved (the paper: about `Gamma = 3`). Writes `report/claim_symmetry/` (summary.json,
//! points.csv, runs.csv, fig2c.png, fig2d.png). The runs are shared with `claim_mirror`.

use clap::Parser;
use granular_drift::study::claims::harness::{self, Finish, SweepArgs};
use granular_drift::study::claims::ordered;
use std::process::exit;
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "claim_symmetry",
    about = "Paper Fig. 2c: no drift for the symmetric layouts FC and SD, drift for the asymmetric ones",
    long_about = "Paper Fig. 2c: the mirror-symmetric ordered packings FC and SD do not drift \
(|<Vx_cm>| within 3 standard errors of zero at every Gamma), the asymmetric BL, BR, TL, TR do \
at low Gamma; reports the Gamma from which no drift is resolved (the paper: about 3).\n\n\
Default (about 8 minutes on 2 cores): the six ordered layouts at Gamma = 0.7, 0.8, 0.9, 1.0, \
1.25, five velocity seeds, 1 s transient and 10 s measured per run. --full: the paper's grid \
0.6-3.0 with the zoom 0.8-1.05 in steps of 0.05, 20 s measured. The runs are shared with \
claim_mirror. Interrupted sweeps resume from the finished runs in --runs-dir; --shard k/n and \
--merge split a sweep over a job array.\n\n\
Writes report/claim_symmetry/{summary.json, points.csv, runs.csv, fig2c.png, fig2d.png}."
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
    eprintln!("claim_symmetry: {msg}");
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
    let Some(sweep) =
        ordered::run_sweep("claim_symmetry", args, reading).unwrap_or_else(|e| fail(e))
    else {
        return;
    };
    let pts = &sweep.points;
    let checks = ordered::symmetry_checks(&sweep);
    let (plate, figures) = ordered::write_outputs(&args.report.join("claim_symmetry"), &sweep)
        .unwrap_or_else(|e| fail(e));
    let gmax = sweep.plan.gammas.iter().cloned().fold(f64::NAN, f64::max);
    harness::finish(
        args,
        Finish {
            claim: "claim_symmetry",
            statement: "Net drifts are never observed in the FC and SD cases, whereas for all asymmetric \
                        configurations they are; <Vx_cm> vanishes for Gamma ~ 3",
            criterion: "overall = not_reproduced if any check is, else inconclusive if any is, else reproduced; \
                        the vanishing Gamma is reported, not decided",
            checks,
            metrics: serde_json::json!({
                "points": pts,
                "plate": plate,
                "intact_points": sweep.intact,
                "reading": reading.name(),
                "whole_window_checks": ordered::whole_window_checks(pts, "claim_symmetry"),
                "vanishing_gamma": ordered::vanishing_gamma(&sweep.intact),
                "vanishing_gamma_whole_window": ordered::vanishing_gamma(pts),
                "vanishing_gamma_note": format!(
                    "smallest grid Gamma from which on no asymmetric layout has |<Vx_cm>| > 3 se \
                     (null if one still drifts at the largest grid Gamma, {gmax}); paper: about 3"),
            }),
            assumptions: ordered::assumptions(reading),
            results: &sweep.results,
            plan: &sweep.plan,
            scenes: &sweep.scenes,
            started,
            ran: sweep.ran,
            reused: sweep.reused,
            figures,
            tables: ordered::tables(&sweep, "claim_symmetry"),
        },
    )
    .unwrap_or_else(|e| fail(e));
}
