//! `ratchet_accuracy`: error of the drift velocity against wall time for the ratchet
//! integrators, over a range of steps, at `D = 0` where the exact piecewise solution is the
//! reference. Writes `accuracy.csv`, `summary.json` and `accuracy.png`.
//!
//! Error of a run: `max over test points |v - v_ref| / |v_ref|`, test points
//! `eps = 0.5`, `A_x in {15, 20, 30}` (drift of both signs), `F* = 1`, caption parameters,
//! `T = 200 s`, `T0 = 20 s`. Reference: `exact` with a bracketing grid of `1e-3 s`. Wall time
//! is the sum over the test points, one thread, single run each. "Step for 1 % error" is the
//! largest step whose error and the errors of all smaller steps tried are `<= 1 %`.

use super::observe::run_stats;
use super::params::{ModelParams, ParamError, RunParams};
use super::report::{ClaimError, DEFAULT_PARAMS};
use super::sweep::ClaimFile;
use super::{run_euler, run_euler_events, run_exact, Model};
use crate::util::fs::{write_csv_atomic, write_json_atomic};
use crate::util::plot::{palette, save_png, Figure, Series};
use crate::verdict::crate_version;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Required relative accuracy of the drift.
pub const TARGET_REL_ERROR: f64 = 0.01;
/// Plotted floor for errors that are exactly zero (log axis).
const ERROR_FLOOR: f64 = 1e-12;
/// Steps tried with the Euler integrators, s.
pub const EULER_STEPS: [f64; 10] = [1e-3, 5e-4, 2e-4, 1e-4, 5e-5, 2e-5, 1e-5, 5e-6, 2e-6, 1e-6];
/// Bracketing grids tried with the exact integrator, s.
pub const EXACT_STEPS: [f64; 4] = [0.0625, 0.025, 0.01, 0.005];
/// The integrators, in the order they run.
pub const INTEGRATORS: [&str; 3] = ["euler", "euler_events", "exact"];

/// How `ratchet_accuracy` runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// Parameter file (`[model]`, `[run]`); [`DEFAULT_PARAMS`] when `None`, the built-in
    /// defaults if that does not exist either.
    pub params: Option<PathBuf>,
    /// Driving amplitudes of the test points.
    pub a_values: Vec<f64>,
    /// Asymmetry of the test points.
    pub epsilon: f64,
    /// Output directory.
    pub out_dir: PathBuf,
}

/// One integrator at one step.
#[derive(serde::Serialize, Clone, Debug)]
pub struct Row {
    /// `euler`, `euler_events` or `exact`.
    pub integrator: &'static str,
    /// Time step (Euler) or bracketing grid (exact), s.
    pub step: f64,
    /// Wall time over the test points, s.
    pub wall_seconds: f64,
    /// Largest relative error of the drift over the test points.
    pub max_rel_error: f64,
    /// The drift at each test point.
    pub drifts: Vec<f64>,
}

/// Largest step such that it and every smaller step of `integrator` meet the target.
pub fn step_needed(rows: &[Row], integrator: &str) -> Option<f64> {
    let mut r: Vec<&Row> = rows.iter().filter(|r| r.integrator == integrator).collect();
    r.sort_by(|a, b| a.step.total_cmp(&b.step));
    let mut best = None;
    for row in r {
        if row.max_rel_error <= TARGET_REL_ERROR {
            best = Some(row.step);
        } else {
            break;
        }
    }
    best
}

/// Run every integrator at every step and write the outputs into `cfg.out_dir`; each console
/// line (the reference, one per run, the steps needed) is passed to `say` as it comes.
pub fn run(cfg: &Config, mut say: impl FnMut(String)) -> Result<Vec<Row>, ClaimError> {
    let path = cfg
        .params
        .clone()
        .unwrap_or_else(|| PathBuf::from(DEFAULT_PARAMS));
    let file = if path.exists() {
        ClaimFile::from_path(&path)?
    } else {
        ClaimFile::default()
    };
    let origin = path.display().to_string();
    let base_run = RunParams {
        realizations: 1,
        ..file.run
    };
    let models: Vec<Model> = cfg
        .a_values
        .iter()
        .map(|&a| {
            let p = ModelParams {
                epsilon: cfg.epsilon,
                a_x: a,
                noise_d: 0.0,
                ..file.model
            };
            p.validate(&origin)?;
            Ok(Model::new(p))
        })
        .collect::<Result<_, ParamError>>()?;
    base_run.validate(&origin, file.model.f)?;

    let reference: Vec<f64> = models
        .iter()
        .map(|m| {
            let run = RunParams {
                exact_check_dt: 1e-3,
                ..base_run
            };
            run_stats(&run_exact(m, &run), &run).drift
        })
        .collect();
    say(format!(
        "reference drifts (exact, check 1e-3): {reference:?}"
    ));

    let mut rows: Vec<Row> = Vec::new();
    for (name, steps) in [
        ("euler", &EULER_STEPS[..]),
        ("euler_events", &EULER_STEPS[..]),
        ("exact", &EXACT_STEPS[..]),
    ] {
        for &h in steps {
            let run = match name {
                "exact" => RunParams {
                    exact_check_dt: h,
                    ..base_run
                },
                _ => RunParams {
                    dt: h,
                    sample_dt: if (base_run.sample_dt / h).fract().abs() < 1e-9 {
                        base_run.sample_dt
                    } else {
                        0.5 / file.model.f
                    },
                    ..base_run
                },
            };
            run.validate("ratchet_accuracy step list", file.model.f)?;
            let t = Instant::now();
            let drifts: Vec<f64> = models
                .iter()
                .map(|m| {
                    let out = match name {
                        "euler" => run_euler(m, &run, 0),
                        "euler_events" => run_euler_events(m, &run, 0),
                        _ => run_exact(m, &run),
                    };
                    run_stats(&out, &run).drift
                })
                .collect();
            let wall = t.elapsed().as_secs_f64();
            let err = drifts
                .iter()
                .zip(&reference)
                .map(|(v, r)| ((v - r) / r).abs())
                .fold(0.0, f64::max);
            say(format!(
                "{name:<13} step {h:<8e} wall {wall:>8.4} s  max rel error {err:.3e}"
            ));
            rows.push(Row {
                integrator: name,
                step: h,
                wall_seconds: wall,
                max_rel_error: err,
                drifts,
            });
        }
    }

    let mut summary_needed = serde_json::Map::new();
    for name in INTEGRATORS {
        let n = step_needed(&rows, name);
        say(format!(
            "{name}: step needed for {}% error: {}",
            100.0 * TARGET_REL_ERROR,
            n.map_or("not reached in the tested range".to_string(), |v| format!(
                "{v:e} s"
            ))
        ));
        summary_needed.insert(name.into(), serde_json::json!(n));
    }

    let out = &cfg.out_dir;
    let csv: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            vec![
                r.integrator.to_string(),
                format!("{:e}", r.step),
                format!("{:e}", r.wall_seconds),
                format!("{:e}", r.max_rel_error),
            ]
        })
        .collect();
    write_csv_atomic(
        &out.join("accuracy.csv"),
        &["integrator", "step", "wall_seconds", "max_rel_error"],
        &csv,
    )?;
    let doc = serde_json::json!({
        "experiment": "ratchet_accuracy",
        "test_points": {"epsilon": cfg.epsilon, "a_x": cfg.a_values, "f_star": file.model.f_star,
                         "noise_d": 0.0, "t_total": base_run.t_total, "t_transient": base_run.t_transient},
        "reference": {"integrator": "exact", "exact_check_dt": 1e-3, "drifts": reference},
        "error": "max over test points of |v - v_ref| / |v_ref|",
        "target_rel_error": TARGET_REL_ERROR,
        "step_needed_for_target": summary_needed,
        "rows": rows,
        "version": crate_version(),
    });
    write_json_atomic(&out.join("summary.json"), &doc)?;
    plot(out, &rows)?;
    Ok(rows)
}

fn plot(out: &Path, rows: &[Row]) -> Result<(), ClaimError> {
    let mut f = Figure::new(
        "drift-velocity error against wall time (D = 0, eps = 0.5, T = 200 s)",
        "wall time (s, one thread, 3 test points)",
        "max relative error of v",
    )
    .log_axes(true, true);
    f.h_lines = vec![TARGET_REL_ERROR];
    for (i, name) in INTEGRATORS.into_iter().enumerate() {
        let label = match name {
            "euler" => "Euler–Maruyama (switch at step end)",
            "euler_events" => "exponential Euler, located switches",
            _ => "exact piecewise + Brent events",
        };
        let pts: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| r.integrator == name)
            .map(|r| (r.wall_seconds.max(1e-5), r.max_rel_error.max(ERROR_FLOOR)))
            .collect();
        f.series
            .push(Series::line_scatter(label, pts).with_color(palette(i)));
    }
    f.legend = plotters::chart::SeriesLabelPosition::UpperRight;
    save_png(&f, &out.join("accuracy.png"), 1100, 700)?;
    Ok(())
}
