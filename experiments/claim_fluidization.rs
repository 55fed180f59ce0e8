//! `claim_fluidization`: random polydisperse quasi-2D packings drift coherently at low `Gamma`
//! and lose the drift once they fluidize (paper Fig. 2a-b).
//!
//! Runs quasi2d_random with several pour seeds (one packing each) on a `Gamma` grid from 0.5
//! to 16 and decides: at `Gamma <= 1` every grain follows the centre of mass; the variance of
//! `V_x^CM` is set by the driving (small spread over packings) while `<V_x^CM>` depends on the
//! packing (large spread); `<V_x^CM>` vanishes for `Gamma > 10`. Writes
//! `report/claim_fluidization/` (summary.json, points.csv, runs.csv, grains.csv, fig2a.png,
//! fig2b.png).

use clap::Parser;
use granular_drift::study::claims::harness::{self, Finish, Outcome, SweepArgs};
use granular_drift::study::claims::{fluid, points, Probes, RunResult};
use granular_drift::util::plot::{save_panels_png, Figure, Series};
use std::process::exit;
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "claim_fluidization",
    about = "Paper Fig. 2a-b: coherent drift of random packings at low Gamma and its loss when they fluidize",
    long_about = "Paper Fig. 2a-b: random polydisperse quasi-2D packings (60 grains, radii 1.5/2/2.5 mm, \
poured; one pour seed per packing). At Gamma <= 1 every grain follows the centre of mass; the \
variance of Vx_cm is set by the driving while <Vx_cm> depends on the packing; <Vx_cm> vanishes \
for Gamma > 10.\n\n\
Default (about 2 minutes on 2 cores): Gamma = 0.5, 0.7, 1, 2, 4, 8, 12, 16, three pour seeds, 1 s \
transient and 20 s measured per run. --full: 13 values of Gamma in 0.5-16, ten pour seeds, 40 s \
measured. Interrupted sweeps resume from the finished runs in --runs-dir; --shard k/n and \
--merge split a sweep over a job array.\n\n\
Writes report/claim_fluidization/{summary.json, points.csv, runs.csv, grains.csv, fig2a.png, fig2b.png}."
)]
struct Cli {
    #[command(flatten)]
    sweep: SweepArgs,
}

fn fail(msg: impl std::fmt::Display) -> ! {
    eprintln!("claim_fluidization: {msg}");
    exit(2)
}

/// Fig. 2a: per packing, every grain's displacement (thin) and the centre of mass's (thick) at
/// the run's `Gamma`.
fn trajectories(r: &RunResult) -> Figure {
    let mut fig = Figure::new(
        format!("Gamma {} pour seed {}", r.gamma, r.seed),
        "t (s)",
        "x - x(t0) (mm)",
    );
    if let Some(tr) = &r.trace {
        for (k, x) in tr.x.iter().enumerate() {
            let pts =
                tr.t.iter()
                    .zip(x)
                    .map(|(t, x)| (*t, *x as f64 * 1e3))
                    .collect();
            let label = if k == 0 { "grains" } else { "" };
            fig = fig.with(
                Series::line(label, pts)
                    .with_color(plotters::style::RGBColor(170, 170, 170))
                    .with_size(1),
            );
        }
        let pts =
            tr.t.iter()
                .zip(&tr.x_cm)
                .map(|(t, x)| (*t, x * 1e3))
                .collect();
        fig = fig.with(
            Series::line("centre of mass", pts)
                .with_color(plotters::style::RGBColor(200, 30, 30))
                .with_size(3),
        );
    }
    fig.legend = plotters::prelude::SeriesLabelPosition::UpperLeft;
    fig
}

fn main() {
    let started = Instant::now();
    let cli = Cli::parse();
    let args = &cli.sweep;
    let plan = args.plan(&fluid::sizes()).unwrap_or_else(|e| fail(e));
    let scenes = vec![(
        fluid::LABEL.to_string(),
        args.scene(fluid::SCENE).unwrap_or_else(|e| fail(e)),
    )];
    let probes = |g: f64| Probes {
        grains: true,
        trace_every: Some(fluid::TRACE_SECONDS),
        plate: g == granular_drift::study::claims::ordered::PLATE_GAMMA,
        ..Default::default()
    };
    let members = harness::members(&scenes, &plan, probes).unwrap_or_else(|e| fail(e));
    eprintln!(
        "claim_fluidization: {} runs ({} Gamma x {} packings, {} s transient + {} s measured each)",
        members.len(),
        plan.gammas.len(),
        plan.seeds.len(),
        plan.timing.transient,
        plan.timing.measure
    );
    let (results, ran, reused) = match harness::run(&members, args, "random") {
        Ok(Outcome::Shard {
            ran,
            reused,
            members,
        }) => {
            println!("claim_fluidization: shard done: {members} runs ({ran} run now, {reused} already done); run with --merge once every shard has finished");
            return;
        }
        Ok(Outcome::Complete {
            results,
            ran,
            reused,
        }) => (results, ran, reused),
        Err(e) => fail(e),
    };
    let pts = points(&results);
    let checks = vec![
        fluid::coherent_motion(&results),
        fluid::variance_set_by_driving(&pts),
        fluid::drift_vanishes_when_fluidized(&results),
    ];
    let dir = args.report.join("claim_fluidization");
    let write = || -> Result<(serde_json::Value, Vec<(String, String)>), String> {
        harness::write_points_csv(&dir.join("points.csv"), &pts)?;
        harness::write_runs_csv(&dir.join("runs.csv"), &results)?;
        // Per grain: time mean and variance of the unwrapped displacement, with block errors.
        let mut rows = Vec::new();
        for r in &results {
            if let Some(g) = &r.grain_stats {
                for k in 0..g.mean_u.len() {
                    rows.push(vec![
                        r.gamma.to_string(),
                        r.seed.to_string(),
                        (k + 1).to_string(),
                        g.mean_u[k].to_string(),
                        g.mean_u_se[k].to_string(),
                        g.var_u[k].to_string(),
                        g.rms_dev[k].to_string(),
                    ]);
                }
            }
        }
        granular_drift::util::fs::write_csv_atomic(
            &dir.join("grains.csv"),
            &[
                "gamma",
                "pour_seed",
                "grain_id",
                "mean_u_m",
                "mean_u_se_m",
                "var_u_m2",
                "rms_dev_from_cm_m",
            ],
            &rows,
        )
        .map_err(|e| e.to_string())?;
        // Fig. 2a: the packings at the grid Gamma nearest 0.7, and at the largest Gamma.
        let nearest = |target: f64| {
            plan.gammas
                .iter()
                .cloned()
                .min_by(|a, b| (a - target).abs().total_cmp(&(b - target).abs()))
                .unwrap_or(target)
        };
        let g_hi = plan
            .gammas
            .iter()
            .cloned()
            .fold(f64::NEG_INFINITY, f64::max);
        let g_lo = nearest(0.7);
        let mut panels = Vec::new();
        for g in [g_lo, g_hi] {
            for r in results.iter().filter(|r| r.gamma == g).take(4) {
                panels.push(trajectories(r));
            }
        }
        let cols = results
            .iter()
            .filter(|r| r.gamma == g_lo)
            .count()
            .clamp(1, 4);
        let rows_n = panels.len().div_ceil(cols).max(1) as u32;
        save_panels_png(
            &panels,
            cols,
            &dir.join("fig2a.png"),
            450 * cols as u32,
            350 * rows_n,
        )
        .map_err(|e| e.to_string())?;
        // Fig. 2b: <Vx_cm> and sigma^2(Vx_cm) against Gamma, error bars = spread over packings.
        let mut sorted: Vec<_> = pts.iter().collect();
        sorted.sort_by(|a, b| a.gamma.total_cmp(&b.gamma));
        let mut mean = Figure::new(
            "<Vx_cm> over packings (bars: std)",
            "Gamma",
            "<Vx_cm> (mm/s)",
        )
        .log_axes(true, false)
        .with(
            Series::line_scatter(
                "mean over packings",
                sorted.iter().map(|p| (p.gamma, p.mean * 1e3)).collect(),
            )
            .with_y_err(sorted.iter().map(|p| p.spread * 1e3).collect()),
        )
        .with(Series::scatter(
            "single packings",
            results.iter().map(|r| (r.gamma, r.vx_mean * 1e3)).collect(),
        ));
        mean.h_lines.push(0.0);
        let var = Figure::new(
            "sigma^2(Vx_cm) over packings (bars: std)",
            "Gamma",
            "sigma^2(Vx_cm) (mm^2/s^2)",
        )
        .log_axes(true, true)
        .with(
            Series::line_scatter(
                "mean over packings",
                sorted.iter().map(|p| (p.gamma, p.var_mean * 1e6)).collect(),
            )
            .with_y_err(sorted.iter().map(|p| p.var_spread * 1e6).collect()),
        );
        save_panels_png(&[mean, var], 2, &dir.join("fig2b.png"), 1400, 550)
            .map_err(|e| e.to_string())?;
        harness::plate_outputs(&results, &dir, "fig3")
    };
    let (plate, plate_figs) = write().unwrap_or_else(|e| fail(e));
    harness::finish(
        args,
        Finish {
            claim: "claim_fluidization",
            statement: "At low Gamma all the system moves coherently with the center of mass; sigma^2(Vx_cm) \
                        is determined by the driving while <Vx_cm> depends on the packing; once the system \
                        fluidizes (Gamma > 10) <Vx_cm> vanishes",
            criterion: "overall = not_reproduced if any check is, else inconclusive if any is, else reproduced",
            checks,
            metrics: serde_json::json!({
                "points": pts,
                "plate": plate,
                "drifting_fraction_low_gamma": fluid::drifting_fraction(&results),
                "drifting_fraction_note": format!(
                    "fraction of runs with Gamma <= {} whose own |<Vx_cm>| > 3 block se",
                    fluid::DRIFT_GAMMA_MAX),
            }),
            assumptions: vec![
                "One pour seed per packing; the pour settles 1 s under gravity with static walls (scene).".into(),
                "Coherence measure: RMS over grains and samples of the deviation of a grain's unwrapped \
                 displacement from the centre of mass's, over R_min (1.5 mm)."
                    .into(),
                "Spreads over packings: sample standard deviations over the pour seeds.".into(),
                "Gamma set through the amplitude at f = 100 Hz on both plates, as in the paper.".into(),
            ],
            results: &results,
            plan: &plan,
            scenes: &scenes,
            started,
            ran,
            reused,
            figures: [vec![
                ("fig2a.png".into(), "Fig. 2a: x_i(t) - x_i(t0) of every grain (grey) and of the centre of mass (red) for each packing, at the grid Gamma nearest 0.7 (top) and the largest Gamma (bottom)".into()),
                ("fig2b.png".into(), "Fig. 2b: <Vx_cm> and sigma^2(Vx_cm) against Gamma, mean over packings, error bars the standard deviation over packings (as the paper's)".into()),
            ], plate_figs].concat(),
            tables: format!("## Points (over packings)\n\n{}", harness::points_table(&pts)),
        },
    )
    .unwrap_or_else(|e| fail(e));
}
