//! Decision rules of `claim_fluidization` (paper Fig. 2a-b, section "Drifting disordered
//! packings"): random polydisperse quasi-2D packings, one pour seed per realization; its
//! figures ([`write_outputs`]) and the claim itself ([`claim_fluidization`]).
//!
//! Every threshold is a named constant here, fixed before any run.

use super::rules::{NULL_FAIL_K, SIGNIFICANCE_K};
use super::run::{Point, RunResult};
use crate::verdict::{Check, Verdict};
use serde_json::json;

/// "Low Gamma" where the packing keeps its structure: `Gamma <= COHERENT_GAMMA_MAX`.
pub const COHERENT_GAMMA_MAX: f64 = 1.0;
/// Coherence ([`super::run::GrainStats::coherence`], RMS deviation of the grains' displacements
/// from the centre of mass's, in units of the smallest radius) at or below which the grains
/// follow the centre of mass: they stay within half a small radius of the rigid drift.
pub const COHERENT_PASS: f64 = 0.5;
/// Coherence above which they clearly do not (a grain diameter's worth of relative motion).
pub const COHERENT_FAIL: f64 = 1.0;
/// The drift regime where the spreads of Fig. 2b are compared: `Gamma <= DRIFT_GAMMA_MAX`
/// (the paper's slow time scale diverges below about 3).
pub const DRIFT_GAMMA_MAX: f64 = 3.0;
/// Spread ratio (relative spread of `<V_x^CM>` over that of `sigma^2(V_x^CM)`) at or above
/// which "variance set by the driving, mean set by the packing" is reproduced.
pub const SPREAD_RATIO_PASS: f64 = 3.0;
/// Spread ratio below which it is not reproduced.
pub const SPREAD_RATIO_FAIL: f64 = 1.0;
/// Fluidized: `Gamma > FLUID_GAMMA_MIN` (paper: "typically Gamma > 10").
pub const FLUID_GAMMA_MIN: f64 = 10.0;

/// Every grain follows the centre of mass at low `Gamma`: every run with
/// `Gamma <= COHERENT_GAMMA_MAX` has coherence `<= COHERENT_PASS` (reproduced); any above
/// `COHERENT_FAIL` is not reproduced; otherwise inconclusive. Value: the largest coherence.
pub fn coherent_motion(runs: &[RunResult]) -> Check {
    let sel: Vec<(f64, u64, f64, f64)> = runs
        .iter()
        .filter(|r| r.gamma <= COHERENT_GAMMA_MAX)
        .filter_map(|r| {
            r.grain_stats
                .as_ref()
                .map(|g| (r.gamma, r.seed, g.coherence, r.vx_mean * r.measured))
        })
        .collect();
    let worst = sel.iter().map(|s| s.2).fold(f64::NAN, f64::max);
    let verdict = if sel.is_empty() {
        Verdict::Inconclusive
    } else {
        Verdict::from_upper_bound(worst, COHERENT_PASS, COHERENT_FAIL)
    };
    Check {
        name: "grains_follow_centre_of_mass".into(),
        statement: "At low values of Gamma all the system moves coherently with the center of mass".into(),
        criterion: format!(
            "coherence c = RMS over grains and time of (x_i(t) - x_i(t0)) - (X_cm(t) - X_cm(t0)), in \
             units of R_min, for every run with Gamma <= {COHERENT_GAMMA_MAX}: reproduced if all \
             c <= {COHERENT_PASS}, not_reproduced if any c > {COHERENT_FAIL}, else inconclusive; \
             value = largest c"
        ),
        verdict,
        value: worst,
        details: json!({"runs": sel.iter().map(|s| json!({"gamma": s.0, "seed": s.1,
            "coherence": s.2, "cm_displacement_m": s.3})).collect::<Vec<_>>()}),
    }
}

/// Relative spread over packings of `<V_x^CM>`: `std / rms` (the RMS, not the mean, so that
/// drifts of both signs count as a large spread).
pub fn mean_spread(p: &Point) -> f64 {
    let rms = (p.run_means.iter().map(|m| m * m).sum::<f64>() / p.run_means.len() as f64).sqrt();
    p.spread / rms
}

/// Relative spread over packings of `sigma^2(V_x^CM)`: `std / mean`.
pub fn variance_spread(p: &Point) -> f64 {
    p.var_spread / p.var_mean
}

/// Fig. 2b: `sigma^2(V_x^CM)` is set by the driving (small spread over packings) while
/// `<V_x^CM>` depends on the packing (large spread). For each `Gamma <= DRIFT_GAMMA_MAX` the
/// ratio `mean_spread / variance_spread`; reproduced when the median ratio is at least
/// `SPREAD_RATIO_PASS`, not reproduced below `SPREAD_RATIO_FAIL`, otherwise inconclusive.
pub fn variance_set_by_driving(points: &[Point]) -> Check {
    let sel: Vec<&Point> = points
        .iter()
        .filter(|p| p.gamma <= DRIFT_GAMMA_MAX && p.n >= 2)
        .collect();
    let ratios: Vec<f64> = sel
        .iter()
        .map(|p| mean_spread(p) / variance_spread(p))
        .collect();
    let med = if ratios.is_empty() {
        f64::NAN
    } else {
        crate::util::stats::median(&ratios)
    };
    Check {
        name: "variance_set_by_driving".into(),
        statement: "short time properties as the time variance sigma^2(Vx_cm) are fully determined \
                    by the driving parameters, while <Vx_cm> sensibly depends on the packing"
            .into(),
        criterion: format!(
            "for Gamma <= {DRIFT_GAMMA_MAX}: ratio r = [std/rms of <Vx_cm> over packings] / [std/mean \
             of sigma^2(Vx_cm) over packings]; reproduced if median r >= {SPREAD_RATIO_PASS}, \
             not_reproduced if < {SPREAD_RATIO_FAIL}, else inconclusive; value = median r"
        ),
        verdict: Verdict::from_lower_bound(med, SPREAD_RATIO_PASS, SPREAD_RATIO_FAIL),
        value: med,
        details: json!({"points": sel.iter().zip(&ratios).map(|(p, r)| json!({
            "gamma": p.gamma, "mean_spread": mean_spread(p), "variance_spread": variance_spread(p),
            "ratio": r})).collect::<Vec<_>>()}),
    }
}

/// Fluidized packings do not drift: every run with `Gamma > FLUID_GAMMA_MIN` has
/// `|<V_x^CM>| <= 3 se` (its own block error): reproduced if all, not reproduced if any beyond
/// `NULL_FAIL_K` se, otherwise inconclusive (also when the grid has no such `Gamma`).
/// Value: the largest `|mean| / se`.
pub fn drift_vanishes_when_fluidized(runs: &[RunResult]) -> Check {
    let sel: Vec<&RunResult> = runs.iter().filter(|r| r.gamma > FLUID_GAMMA_MIN).collect();
    let zmax = sel.iter().map(|r| r.z()).fold(f64::NAN, f64::max);
    let verdict = if sel.is_empty() {
        Verdict::Inconclusive
    } else {
        Verdict::from_upper_bound(zmax, SIGNIFICANCE_K, NULL_FAIL_K)
    };
    Check {
        name: "drift_vanishes_when_fluidized".into(),
        statement: "raising Gamma up to values for which the system fluidizes (typically Gamma > 10), \
                    the CM performs Brownian-like trajectories and <Vx_cm> vanishes"
            .into(),
        criterion: format!(
            "every run with Gamma > {FLUID_GAMMA_MIN}: |<Vx_cm>| <= {SIGNIFICANCE_K} se (block error): \
             reproduced if all, not_reproduced if any > {NULL_FAIL_K} se, else inconclusive; value = \
             largest |mean|/se"
        ),
        verdict,
        value: zmax,
        details: json!({"runs": sel.iter().map(|r| json!({"gamma": r.gamma, "seed": r.seed,
            "mean": r.vx_mean, "se": r.vx_se, "z": r.z()})).collect::<Vec<_>>()}),
    }
}

/// The family label of the random packings.
pub const LABEL: &str = "random";
/// The scene of the random packings.
pub const SCENE: &str = "quasi2d_random";
/// Trace interval of the figure curves, s.
pub const TRACE_SECONDS: f64 = 0.1;

/// Sizes of the random-packing sweep. Default: `Gamma` in {0.5, 0.7, 1, 2, 4, 8, 12, 16},
/// 3 pour seeds (one packing each), 1 s transient, 20 s measured in 1 s blocks. Full: 13
/// values 0.5-16, 10 pour seeds, 40 s measured.
pub fn sizes() -> super::harness::Sizes {
    let timing = super::run::Timing {
        transient: 1.0,
        measure: 20.0,
        block: 1.0,
        sample: super::run::SAMPLE_SECONDS,
    };
    super::harness::Sizes {
        gammas: vec![0.5, 0.7, 1.0, 2.0, 4.0, 8.0, 12.0, 16.0],
        seeds: 3,
        timing,
        full_gammas: vec![
            0.5, 0.7, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 10.0, 12.0, 14.0, 16.0,
        ],
        full_seeds: 10,
        full_timing: super::run::Timing {
            measure: 40.0,
            ..timing
        },
    }
}

/// What every run of the random packings measures (part of its key): the grains, the trace for
/// Fig. 2a, and the plate at [`super::run::PLATE_GAMMA`]. Shared with `claim_robustness`,
/// whose base runs are these.
pub fn probes(gamma: f64) -> super::run::Probes {
    super::run::Probes {
        grains: true,
        trace_every: Some(TRACE_SECONDS),
        plate: gamma == super::run::PLATE_GAMMA,
        ..Default::default()
    }
}

/// Fraction of the runs with `Gamma <= DRIFT_GAMMA_MAX` whose own drift is significant.
pub fn drifting_fraction(runs: &[RunResult]) -> f64 {
    let sel: Vec<&RunResult> = runs.iter().filter(|r| r.gamma <= DRIFT_GAMMA_MAX).collect();
    let sig = sel.iter().filter(|r| r.drifts()).count();
    sig as f64 / sel.len() as f64
}

/// Fig. 2a: per packing, every grain's displacement (thin, grey) and the centre of mass's
/// (thick, red) at the run's `Gamma`.
pub fn trajectories_figure(r: &RunResult) -> crate::util::plot::Figure {
    use crate::util::plot::{Figure, Series};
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

/// Write `points.csv`, `runs.csv`, `grains.csv` (per run and grain: time mean and variance of
/// the unwrapped displacement, with block errors), `fig2a.png`, `fig2b.png` and the plate
/// figures into `dir`; returns the plate metrics and every figure with its caption (fig2a
/// kept as committed when no run has its trajectories: a merge from the records).
pub fn write_outputs(
    dir: &std::path::Path,
    plan: &super::harness::Plan,
    results: &[RunResult],
    pts: &[Point],
) -> Result<(serde_json::Value, Vec<(String, String)>), crate::study::error::StudyError> {
    use super::harness;
    use crate::util::plot::{save_panels_png, Figure, Series};
    harness::write_points_csv(&dir.join("points.csv"), pts)?;
    harness::write_runs_csv(&dir.join("runs.csv"), results)?;
    let mut rows = Vec::new();
    for r in results {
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
    crate::util::fs::write_csv_atomic(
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
    )?;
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
            panels.push(trajectories_figure(r));
        }
    }
    let cols = results
        .iter()
        .filter(|r| r.gamma == g_lo)
        .count()
        .clamp(1, 4);
    let rows_n = panels.len().div_ceil(cols).max(1) as u32;
    let fig2a = "Fig. 2a: x_i(t) - x_i(t0) of every grain (grey) and of the centre of mass (red) for each packing, at the grid Gamma nearest 0.7 (top) and the largest Gamma (bottom)";
    let mut figures = Vec::new();
    if results.iter().any(|r| r.trace.is_some()) {
        save_panels_png(
            &panels,
            cols,
            &dir.join("fig2a.png"),
            450 * cols as u32,
            350 * rows_n,
        )?;
        figures.push(("fig2a.png".to_string(), fig2a.to_string()));
    } else {
        // rebuilt from the records, which keep no trajectories
        figures.extend(harness::kept_figure(dir, "fig2a.png", fig2a));
    }
    figures.push(("fig2b.png".into(), "Fig. 2b: <Vx_cm> and sigma^2(Vx_cm) against Gamma, mean over packings, error bars the standard deviation over packings (as the paper's)".into()));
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
    save_panels_png(&[mean, var], 2, &dir.join("fig2b.png"), 1400, 550)?;
    let (plate, plate_figs) = harness::plate_outputs(results, dir, "fig3")?;
    figures.extend(plate_figs);
    Ok((plate, figures))
}

/// `claim_fluidization --help`: the checks, the sizes and the measured cost.
pub fn help() -> String {
    format!(
        "{}\n\n{} The default takes about 2 minutes on 2 cores. {}\n\n`--regime` makes the \
         regime runs of the v2 check drift_vanishes_when_fluidized_regime (RULES_V2 4.1): 10 pour \
         seeds at the regime map's two smallest fluid Gammas (22.6 and 32 on the committed map), \
         40 s windows, about 1.5 minutes on one core, into {REGIME_RUNS_CSV}.",
        super::harness::checks_help(&[
            coherent_motion(&[]),
            variance_set_by_driving(&[]),
            drift_vanishes_when_fluidized(&[]),
        ]),
        sizes().help("pour seeds"),
        super::harness::resume_help(super::FLUIDIZATION.runs_dir())
    )
}

/// `claim_fluidization` (paper Fig. 2a-b): run (or resume, or merge) the sweep of the random
/// packings, decide [`coherent_motion`], [`variance_set_by_driving`] and
/// [`drift_vanishes_when_fluidized`], write the report. `None` after a shard slice.
pub fn claim_fluidization(
    cfg: &super::harness::SweepConfig,
    started: std::time::Instant,
) -> Result<Option<Verdict>, crate::study::error::StudyError> {
    use super::harness::{self, Finish};
    let claim = &super::FLUIDIZATION;
    let plan = cfg.plan(&sizes())?;
    let scenes = vec![(LABEL.to_string(), cfg.scene(SCENE)?)];
    let members = harness::members(&scenes, &plan, probes)?;
    let what = format!(
        "{} Gamma x {} packings, {} s transient + {} s measured each",
        plan.gammas.len(),
        plan.seeds.len(),
        plan.timing.transient,
        plan.timing.measure
    );
    let Some(harness::Complete {
        results,
        ran,
        reused,
    }) = harness::complete_dem(claim.binary, &members, cfg, claim.runs_dir(), &what)?
    else {
        return Ok(None);
    };
    let pts = super::run::points(&results);
    let checks = vec![
        coherent_motion(&results),
        variance_set_by_driving(&pts),
        drift_vanishes_when_fluidized(&results),
    ];
    let (plate, figures) = write_outputs(&cfg.report_dir(claim.binary), &plan, &results, &pts)?;
    let verdict = harness::finish(
        cfg,
        Finish {
            claim,
            criterion: "overall = not_reproduced if any check is, else inconclusive if any is, else reproduced",
            checks,
            metrics: json!({
                "points": pts,
                "plate": plate,
                "drifting_fraction_low_gamma": drifting_fraction(&results),
                "drifting_fraction_note": format!(
                    "fraction of runs with Gamma <= {} whose own |<Vx_cm>| > 3 block se",
                    DRIFT_GAMMA_MAX),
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
            figures,
            tables: format!("## Points (over packings)\n\n{}", harness::points_table(&pts)),
        },
    )?;
    // the record keeps the grains' statistics (coherence, grains.csv) and the plate's figures
    harness::write_records(cfg, claim.binary, &members, &results, |_| None)?;
    Ok(Some(verdict))
}

/// The file of the regime runs in the claim's report directory (read by the v2 rules).
pub const REGIME_RUNS_CSV: &str = "regime_runs.csv";

/// RULES_V2 4.1 and 6.4, the regime runs of `drift_vanishes_when_fluidized_regime`: `seeds`
/// pour seeds (from `--first-seed`) at each of `gammas` (the regime map's smallest fluid grid
/// Gammas, chosen by `verdicts_v2::regime_map::RegimeMap::fluid_runs` before any such run),
/// with the full sweep's windows and probes, so that each is a run of the claim's own kind
/// (stored in its runs directory, resumable, shardable). Written to
/// `report/claim_fluidization/regime_runs.csv` in `runs.csv`'s columns and nowhere else: the
/// claim's own grid, points, figures and v1 checks are unchanged. The number of runs, `None`
/// after a shard slice.
pub fn claim_fluidization_regime(
    cfg: &super::harness::SweepConfig,
    gammas: &[f64],
    seeds: usize,
) -> Result<Option<usize>, crate::study::error::StudyError> {
    use super::harness;
    let claim = &super::FLUIDIZATION;
    let full = sizes();
    let regime = harness::Sizes {
        gammas: gammas.to_vec(),
        seeds,
        timing: full.full_timing,
        full_gammas: gammas.to_vec(),
        full_seeds: seeds,
        full_timing: full.full_timing,
    };
    let plan = cfg.plan(&regime)?;
    let scenes = vec![(LABEL.to_string(), cfg.scene(SCENE)?)];
    let members = harness::members(&scenes, &plan, probes)?;
    let what = format!(
        "regime runs: Gamma {:?} x {} packings, {} s transient + {} s measured each",
        plan.gammas,
        plan.seeds.len(),
        plan.timing.transient,
        plan.timing.measure
    );
    let Some(done) = harness::complete(
        &format!("{} --regime", claim.binary),
        &members,
        cfg,
        claim.runs_dir(),
        &what,
    )?
    else {
        return Ok(None);
    };
    let dir = cfg.report_dir(claim.binary);
    std::fs::create_dir_all(&dir)
        .map_err(|e| crate::study::error::StudyError::io("create", &dir, e))?;
    harness::write_runs_csv(&dir.join(REGIME_RUNS_CSV), &done.results)?;
    eprintln!(
        "{} --regime: {} runs ({} ran, {} reused) -> {}",
        claim.binary,
        done.results.len(),
        done.ran,
        done.reused,
        dir.join(REGIME_RUNS_CSV).display()
    );
    Ok(Some(done.results.len()))
}
