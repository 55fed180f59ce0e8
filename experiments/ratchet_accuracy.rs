//! `ratchet_accuracy`: error of the drift velocity against wall time for the ratchet
//! integrators, over a range of steps, at `D = 0` where the exact piecewise solution is the
//! reference. Writes `report/ratchet_accuracy/{accuracy.csv, summary.json, accuracy.png}`.
//!
//! Error of a run: `max over test points |v - v_ref| / |v_ref|`, test points
//! `eps = 0.5`, `A_x in {15, 20, 30}` (drift of both signs), `F* = 1`, caption parameters,
//! `T = 200 s`, `T0 = 20 s`. Reference: `exact` with a bracketing grid of `1e-3 s`. Wall time
//! is the sum over the test points, one thread, single run each. "Step for 1 % error" is the
//! largest step whose error and the errors of all smaller steps tried are `<= 1 %`.

use clap::Parser;
use granular_drift::ratchet::observe::run_stats;
use granular_drift::ratchet::sweep::ClaimFile;
use granular_drift::ratchet::{
    run_euler, run_euler_events, run_exact, Model, ModelParams, RunParams,
};
use granular_drift::study::experiment::crate_version;
use granular_drift::util::fs::{write_csv_atomic, write_json_atomic};
use granular_drift::util::plot::{palette, save_png, Figure, Series};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Required relative accuracy of the drift.
const TARGET_REL_ERROR: f64 = 0.01;
/// Plotted floor for errors that are exactly zero (log axis).
const ERROR_FLOOR: f64 = 1e-12;

#[derive(Parser, Debug)]
#[command(about = "Drift-velocity error against wall time for the ratchet integrators (D = 0)")]
struct Args {
    /// Parameter file ([model], [run]; default experiments/scenes/ratchet_default.toml).
    #[arg(long)]
    params: Option<PathBuf>,
    /// Driving amplitudes of the test points.
    #[arg(long, value_delimiter = ',', default_value = "15,20,30")]
    a_values: Vec<f64>,
    /// Asymmetry of the test points.
    #[arg(long, default_value_t = 0.5, allow_hyphen_values = true)]
    epsilon: f64,
    /// Output directory.
    #[arg(long, default_value = "report/ratchet_accuracy")]
    out_dir: PathBuf,
}

fn fail(msg: impl std::fmt::Display) -> ! {
    eprintln!("error: {msg}");
    std::process::exit(2)
}

#[derive(serde::Serialize, Clone)]
struct Row {
    integrator: &'static str,
    step: f64,
    wall_seconds: f64,
    max_rel_error: f64,
    drifts: Vec<f64>,
}

fn main() {
    let args = Args::parse();
    let path = args
        .params
        .clone()
        .unwrap_or_else(|| PathBuf::from("experiments/scenes/ratchet_default.toml"));
    let file = if path.exists() {
        ClaimFile::from_path(&path).unwrap_or_else(|e| fail(e))
    } else {
        ClaimFile::default()
    };
    let origin = path.display().to_string();
    let base_run = RunParams {
        realizations: 1,
        ..file.run
    };
    let models: Vec<Model> = args
        .a_values
        .iter()
        .map(|&a| {
            let p = ModelParams {
                epsilon: args.epsilon,
                a_x: a,
                noise_d: 0.0,
                ..file.model
            };
            p.validate(&origin).unwrap_or_else(|e| fail(e));
            Model::new(p)
        })
        .collect();
    base_run
        .validate(&origin, file.model.f)
        .unwrap_or_else(|e| fail(e));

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
    println!("reference drifts (exact, check 1e-3): {reference:?}");

    let euler_steps = [1e-3, 5e-4, 2e-4, 1e-4, 5e-5, 2e-5, 1e-5, 5e-6, 2e-6, 1e-6];
    let exact_steps = [0.0625, 0.025, 0.01, 0.005];
    let mut rows: Vec<Row> = Vec::new();
    for (name, steps) in [
        ("euler", &euler_steps[..]),
        ("euler_events", &euler_steps[..]),
        ("exact", &exact_steps[..]),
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
            if let Err(e) = run.validate("ratchet_accuracy step list", file.model.f) {
                fail(e);
            }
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
            println!("{name:<13} step {h:<8e} wall {wall:>8.4} s  max rel error {err:.3e}");
            rows.push(Row {
                integrator: name,
                step: h,
                wall_seconds: wall,
                max_rel_error: err,
                drifts,
            });
        }
    }

    let needed = |name: &str| -> Option<f64> {
        // Largest step such that it and every smaller step meet the target.
        let mut r: Vec<&Row> = rows.iter().filter(|r| r.integrator == name).collect();
        r.sort_by(|a, b| a.step.partial_cmp(&b.step).expect("finite"));
        let mut best = None;
        for row in r {
            if row.max_rel_error <= TARGET_REL_ERROR {
                best = Some(row.step);
            } else {
                break;
            }
        }
        best
    };
    let mut summary_needed = serde_json::Map::new();
    for name in ["euler", "euler_events", "exact"] {
        let n = needed(name);
        println!(
            "{name}: step needed for {}% error: {}",
            100.0 * TARGET_REL_ERROR,
            n.map_or("not reached in the tested range".to_string(), |v| format!(
                "{v:e} s"
            ))
        );
        summary_needed.insert(name.into(), serde_json::json!(n));
    }

    let out = &args.out_dir;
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
    )
    .unwrap_or_else(|e| fail(e));
    let doc = serde_json::json!({
        "experiment": "ratchet_accuracy",
        "test_points": {"epsilon": args.epsilon, "a_x": args.a_values, "f_star": file.model.f_star,
                         "noise_d": 0.0, "t_total": base_run.t_total, "t_transient": base_run.t_transient},
        "reference": {"integrator": "exact", "exact_check_dt": 1e-3, "drifts": reference},
        "error": "max over test points of |v - v_ref| / |v_ref|",
        "target_rel_error": TARGET_REL_ERROR,
        "step_needed_for_target": summary_needed,
        "rows": rows,
        "version": crate_version(),
    });
    write_json_atomic(&out.join("summary.json"), &doc).unwrap_or_else(|e| fail(e));
    plot(out, &rows).unwrap_or_else(|e| fail(e));
    println!("wrote {}", out.display());
}

fn plot(out: &Path, rows: &[Row]) -> Result<(), String> {
    let mut f = Figure::new(
        "drift-velocity error against wall time (D = 0, eps = 0.5, T = 200 s)",
        "wall time (s, one thread, 3 test points)",
        "max relative error of v",
    )
    .log_axes(true, true);
    f.h_lines = vec![TARGET_REL_ERROR];
    for (i, name) in ["euler", "euler_events", "exact"].into_iter().enumerate() {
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
    save_png(&f, &out.join("accuracy.png"), 1100, 700).map_err(|e| e.to_string())
}
