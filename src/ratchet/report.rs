//! `claim_ratchet`: the ratchet model's claims run end to end. Loads the parameter file and
//! the command line's overrides ([`load`]), runs the sweep in parallel (bit-identical for any
//! thread count), decides every statement with [`super::claims::evaluate`], and writes
//! `drift.csv`, `points.csv`, the figures, and `summary.json` with the generated `README.md`
//! through the claims' shared writer ([`crate::verdict::ClaimReport`]).

use super::claims::{evaluate, Criteria};
use super::integrate::PCG_STATE_MIX;
use super::observe::PointResult;
use super::params::{IntegratorKind, ModelParams, ParamError, RunParams};
use super::sweep::{integrate, job_count, point_params, resolve_integrator, run_sweep, ClaimFile};
use super::{Model, SweepSpec};
use crate::util::fs::write_csv_atomic;
use crate::util::plot::{palette, save_panels_png, save_png, Figure, Series};
use crate::util::progress::{Display, Progress};
use crate::verdict::{hash_bytes, ClaimReport, Verdict};
use std::path::Path;
use std::time::Instant;

/// The claim's identifier.
pub const CLAIM: &str = "claim_ratchet";
/// The parameter file read when none is given (the caption values of the supplement's Fig. 4).
pub const DEFAULT_PARAMS: &str = "experiments/scenes/ratchet_default.toml";
/// The claim's statement (the registry of claims, `study::claims::RATCHET`, refers to it).
pub const STATEMENT: &str = "Supplement, stick-slip ratchet model (Fig. 4e and text): above an amplitude threshold related to F* there is a net drift; F* = 0 and F* >> A_x give none; eps = 0 gives none; eps -> -eps reflects the drift curve; the drift changes sign as A_x grows at fixed eps; with D = 1e-3 the SNR curve stays close to the deterministic one.";
/// The output directory when none is given.
pub const DEFAULT_OUT: &str = "report/claim_ratchet";

/// `claim_ratchet --help` after the statement: what it runs and where it reads and writes.
pub fn help() -> String {
    format!(
        "Runs the stick-slip ratchet model of the supplement (Eqs. modeltot) over a grid of driving amplitudes \
         A_x, asymmetries eps, noise intensities D and thresholds F*, in parallel (rayon; results are bit-identical \
         for any thread count), and writes {DEFAULT_OUT}/ (--out-dir). Parameters come from a TOML file ([model], \
         [run], [sweep] tables; default {DEFAULT_PARAMS}, caption values if absent); flags override it."
    )
}

/// Errors of `claim_ratchet`.
#[derive(Debug, thiserror::Error)]
pub enum ClaimError {
    /// A parameter is out of range or the parameter file is unreadable.
    #[error(transparent)]
    Params(#[from] ParamError),
    /// An output file could not be written.
    #[error(transparent)]
    Fs(#[from] crate::util::fs::FsError),
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] crate::util::plot::PlotError),
    /// The parameters could not be serialized for their hash.
    #[error("cannot serialize the parameters: {0}")]
    Toml(#[from] toml::ser::Error),
}

/// Values that replace the parameter file's (each `None` keeps the file's).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Overrides {
    /// `run.t_total`, s.
    pub t_total: Option<f64>,
    /// `run.t_transient`, s.
    pub t_transient: Option<f64>,
    /// `run.dt`, s.
    pub dt: Option<f64>,
    /// `run.sample_dt`, s.
    pub sample_dt: Option<f64>,
    /// `run.realizations`.
    pub realizations: Option<usize>,
    /// `run.seed`.
    pub seed: Option<u64>,
    /// `run.integrator`.
    pub integrator: Option<IntegratorKind>,
    /// `sweep.a_count`.
    pub a_count: Option<usize>,
    /// `sweep.a_max`.
    pub a_max: Option<f64>,
    /// `sweep.epsilons`.
    pub epsilons: Option<Vec<f64>>,
    /// `sweep.noise_ds`.
    pub noise_ds: Option<Vec<f64>>,
    /// `sweep.f_stars`.
    pub f_stars: Option<Vec<f64>>,
}

/// A loaded, validated claim: the parameters, where they came from, the sweep.
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The parameters after the overrides.
    pub file: ClaimFile,
    /// Where they came from (a path, `defaults`, `+ command line`), as named in errors.
    pub origin: String,
    /// The sweep grid.
    pub spec: SweepSpec,
}

/// Read `params` (or [`DEFAULT_PARAMS`] if it exists, else the built-in defaults), apply the
/// overrides and validate everything, every sweep point included.
pub fn load(params: Option<&Path>, ov: &Overrides) -> Result<Loaded, ParamError> {
    let (mut file, origin) = match params {
        Some(p) => (ClaimFile::from_path(p)?, p.display().to_string()),
        None if Path::new(DEFAULT_PARAMS).exists() => (
            ClaimFile::from_path(Path::new(DEFAULT_PARAMS))?,
            DEFAULT_PARAMS.to_string(),
        ),
        None => (ClaimFile::default(), "defaults".to_string()),
    };
    let r = &mut file.run;
    let set = |t: &mut f64, v: Option<f64>| {
        if let Some(v) = v {
            *t = v;
        }
    };
    set(&mut r.t_total, ov.t_total);
    set(&mut r.t_transient, ov.t_transient);
    set(&mut r.dt, ov.dt);
    set(&mut r.sample_dt, ov.sample_dt);
    if let Some(v) = ov.realizations {
        r.realizations = v;
    }
    if let Some(v) = ov.seed {
        r.seed = v;
    }
    if let Some(v) = ov.integrator {
        r.integrator = v;
    }
    let s = &mut file.sweep;
    if let Some(v) = ov.a_count {
        s.a_count = v;
    }
    set(&mut s.a_max, ov.a_max);
    for (t, v) in [
        (&mut s.epsilons, &ov.epsilons),
        (&mut s.noise_ds, &ov.noise_ds),
        (&mut s.f_stars, &ov.f_stars),
    ] {
        if let Some(v) = v {
            *t = v.clone();
        }
    }
    let origin =
        if ov.t_total.is_some() || ov.dt.is_some() || ov.a_count.is_some() || ov.epsilons.is_some()
        {
            format!("{origin} + command line")
        } else {
            origin
        };
    file.model.validate(&origin)?;
    file.run.validate(&origin, file.model.f)?;
    let spec = file.sweep.to_spec(&origin)?;
    for p in spec.points() {
        point_params(&file.model, p).validate(&origin)?;
    }
    Ok(Loaded { file, origin, spec })
}

fn fmt(v: f64) -> String {
    format!("{v:e}")
}

/// `drift.csv` (drift, its standard error and the SNR per point) and `points.csv` (slip counts
/// and realizations per point) in `out`.
pub fn write_tables(out: &Path, rows: &[PointResult]) -> Result<(), ClaimError> {
    let data: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            vec![
                fmt(r.epsilon),
                fmt(r.a_x),
                fmt(r.noise_d),
                fmt(r.f_star),
                fmt(r.drift),
                fmt(r.drift_stderr),
                fmt(r.snr),
            ]
        })
        .collect();
    write_csv_atomic(
        &out.join("drift.csv"),
        &[
            "epsilon",
            "a_x",
            "noise_d",
            "f_star",
            "drift",
            "drift_stderr",
            "snr",
        ],
        &data,
    )?;
    let detail: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            vec![
                fmt(r.epsilon),
                fmt(r.a_x),
                fmt(r.noise_d),
                fmt(r.f_star),
                fmt(r.slips),
                r.realizations.to_string(),
            ]
        })
        .collect();
    write_csv_atomic(
        &out.join("points.csv"),
        &[
            "epsilon",
            "a_x",
            "noise_d",
            "f_star",
            "slips_after_t0_per_run",
            "realizations",
        ],
        &detail,
    )?;
    Ok(())
}

fn curve(rows: &[PointResult], eps: f64, d: f64, fs: f64) -> Vec<&PointResult> {
    rows.iter()
        .filter(|r| r.epsilon == eps && r.noise_d == d && r.f_star == fs)
        .collect()
}

/// The figures: `fig4e_snr.png` (SNR against `A_x` at `F* = 1`, one panel per noise level,
/// after Fig. 4e), `drift_vs_a.png`, `drift_fstar.png`, and one deterministic trajectory
/// (`eps = 0.5`, `A_x = 15`, `F* = 1`, exact integrator): `fig4d_trajectory.png` and
/// `fig4c_stick_slip.png` with the HS and LS boundaries (after Fig. 4c-d).
pub fn figures(out: &Path, file: &ClaimFile, rows: &[PointResult]) -> Result<(), ClaimError> {
    let fs = 1.0;
    let mut panels = Vec::new();
    let mut dpanels = Vec::new();
    for &d in &file.sweep.noise_ds {
        let mut f = Figure::new(
            format!("SNR of dx_u/dt, F* = {fs}, D = {d}"),
            "A_x",
            "SNR = mean/std of dx_u/dt",
        );
        f.h_lines = vec![0.0];
        let mut g = Figure::new(format!("drift velocity, F* = {fs}, D = {d}"), "A_x", "v");
        g.h_lines = vec![0.0];
        for (i, &e) in file.sweep.epsilons.iter().enumerate() {
            let c = curve(rows, e, d, fs);
            f.series.push(
                Series::line_scatter(
                    format!("eps = {e}"),
                    c.iter().map(|r| (r.a_x, r.snr)).collect(),
                )
                .with_color(palette(i)),
            );
            g.series.push(
                Series::line_scatter(
                    format!("eps = {e}"),
                    c.iter().map(|r| (r.a_x, r.drift)).collect(),
                )
                .with_y_err(c.iter().map(|r| r.drift_stderr).collect())
                .with_color(palette(i)),
            );
        }
        panels.push(f);
        dpanels.push(g);
    }
    save_panels_png(
        &panels,
        panels.len().min(2),
        &out.join("fig4e_snr.png"),
        1600,
        650,
    )?;
    save_panels_png(
        &dpanels,
        dpanels.len().min(2),
        &out.join("drift_vs_a.png"),
        1600,
        650,
    )?;

    // All F*: drift at D = 0.
    let mut f = Figure::new("drift velocity for each F* (D = 0, eps = 0.5)", "A_x", "v");
    f.h_lines = vec![0.0];
    for (i, &fsv) in file.sweep.f_stars.iter().enumerate() {
        let c = curve(rows, 0.5, 0.0, fsv);
        f.series.push(
            Series::line_scatter(
                format!("F* = {fsv}"),
                c.iter().map(|r| (r.a_x, r.drift)).collect(),
            )
            .with_color(palette(i)),
        );
    }
    save_png(&f, &out.join("drift_fstar.png"), 1000, 650)?;

    // Fig. 4d and 4c: one deterministic trajectory, eps = 0.5, A_x = 15, F* = 1 (exact).
    let model = Model::new(ModelParams {
        epsilon: 0.5,
        a_x: 15.0,
        noise_d: 0.0,
        f_star: 1.0,
        ..file.model
    });
    let run = RunParams {
        t_total: 10.0,
        t_transient: 0.0,
        sample_dt: 1e-3,
        exact_check_dt: 1e-3,
        integrator: IntegratorKind::Exact,
        ..file.run
    };
    let tr = integrate(&model, &run, 0);
    let t: Vec<f64> = (0..tr.x.len()).map(|j| j as f64 * run.sample_dt).collect();
    let f4d = Figure::new(
        "x and x_u against t (eps = 0.5, A_x = 15, F* = 1, D = 0)",
        "t",
        "position",
    )
    .with(Series::line(
        "x",
        t.iter().copied().zip(tr.x.iter().copied()).collect(),
    ))
    .with(Series::line(
        "x_u",
        t.iter().copied().zip(tr.xu.iter().copied()).collect(),
    ));
    save_png(&f4d, &out.join("fig4d_trajectory.png"), 1000, 650)?;
    let dabs: Vec<(f64, f64)> = t
        .iter()
        .zip(tr.x.iter().zip(&tr.xu))
        .filter(|(tt, _)| **tt >= 5.0 && **tt <= 7.0)
        .map(|(tt, (x, xu))| (*tt, (x - xu).abs()))
        .collect();
    let mut f4c = Figure::new(
        "stick-slip of |dx| = |x - x_u| (eps = 0.5, A_x = 15, F* = 1, D = 0)",
        "t",
        "|dx|",
    )
    .with(Series::line("|dx|", dabs));
    f4c.h_lines = vec![model.hs_pos, model.hs_neg, model.ls];
    save_png(&f4c, &out.join("fig4c_stick_slip.png"), 1000, 650)?;
    Ok(())
}

/// The claim's part of the README (after the shared verdict table): the parameters, the
/// numbers behind each check, what did not reproduce, the assumptions, the timing, the figures.
fn readme_body(
    checks: &[serde_json::Value],
    file: &ClaimFile,
    sweep_seconds: f64,
    threads: usize,
    wall_seconds: f64,
) -> String {
    let mut md = String::new();
    md.push_str("Parameters: `experiments/scenes/ratchet_default.toml` (caption of the supplement's Fig. 4: k = 1, gamma = 1, f = 2, 1/gamma_u = 500, M = 10, F* = 1; eps, A_x, D and F* swept).\n\n");
    md.push_str("### Numbers behind each check\n\n");
    for c in checks {
        md.push_str(&format!(
            "- `{}`: `{}`\n",
            c["name"].as_str().unwrap_or(""),
            c["details"]
        ));
    }
    md.push_str("\nThe noise check compares SNR curves; the drift-curve distances and correlations are listed beside it (`drift_rel_l2`, `drift_pearson`).\n\n");
    md.push_str(&what_did_not_reproduce(checks));
    md.push_str("## Assumptions (not fixed by the paper)\n\n");
    md.push_str(&format!(
        "- Run length T = {} s, transient T0 = {} s (whole driving periods, so the oscillation of x_u cancels in v = (x_u(T) - x_u(T0))/(T - T0)). Start at t = 0 with x = x_u = 0, s = 0.\n",
        file.run.t_total, file.run.t_transient
    ));
    md.push_str(&format!(
        "- SNR grid: dx_u/dt sampled as (x_u(t+h) - x_u(t))/h with h = {} s on t = T0 + j h; SNR = mean/std (population std), pooled over realizations. Slips last milliseconds, so the finite difference is used instead of instantaneous values.\n",
        file.run.sample_dt
    ));
    md.push_str(&format!(
        "- Integrators: D = 0 with the exact piecewise solution (root-found switches); D > 0 with exponential Euler–Maruyama with located switches at dt = {}; {} noise realizations per point (PCG stream r for realization r, common to all points).\n",
        file.run.dt, file.run.realizations
    ));
    md.push_str("- \"No drift\" means |v| <= 2e-3 + 3 stderr (2e-3 = 1e-3 of the drift scale f gamma F*/k = 2). All-points statements pass at >= 95 % of points, fail below 80 %.\n");
    md.push_str("- The A_x threshold is the linear stick estimate A_th = F* sqrt(c^2 + omega^2)/c with c = k(1+|eps|)/gamma; \"below\" means A_x <= 0.8 A_th.\n");
    md.push_str("- \"Close to deterministic\" means relative L2 distance of the SNR curves (D = 1e-3 vs D = 0, over A_x at F* = 1) <= 0.25 (fail > 0.5).\n\n");
    md.push_str(&format!(
        "Sweep time: {sweep_seconds:.1} s on {threads} threads; whole program {wall_seconds:.1} s.\n\n",
    ));
    md.push_str("## Figures\n\n- `fig4e_snr.png`: SNR against A_x (after Fig. 4e)\n- `drift_vs_a.png`: drift velocity with standard errors\n- `drift_fstar.png`: drift for F* = 1, 0, 1000\n- `fig4d_trajectory.png`: x and x_u against t (after Fig. 4d)\n- `fig4c_stick_slip.png`: |dx| stick-slip with the HS (both sides) and LS boundaries dashed (after Fig. 4c)\n\nData: `drift.csv` (`epsilon,a_x,noise_d,f_star,drift,drift_stderr,snr`), `points.csv` (slip counts).\n");
    md
}

/// A plain statement of each check that did not reproduce, with its numbers.
fn what_did_not_reproduce(checks: &[serde_json::Value]) -> String {
    let failed: Vec<&serde_json::Value> = checks
        .iter()
        .filter(|c| c["verdict"].as_str() != Some("reproduced"))
        .collect();
    if failed.is_empty() {
        return String::new();
    }
    let mut md = String::from("## What did not reproduce, and why as far as we know\n\n");
    for c in failed {
        let name = c["name"].as_str().unwrap_or("");
        md.push_str(&format!(
            "- `{name}` is {}: measured {} against the criterion \"{}\".",
            c["verdict"].as_str().unwrap_or(""),
            c["value"],
            c["criterion"].as_str().unwrap_or("")
        ));
        if name == "noise_close_to_deterministic" {
            for e in c["details"]["per_epsilon"].as_array().into_iter().flatten() {
                md.push_str(&format!(
                    " For eps = {}: SNR distance {:.3} (Pearson {:.3}), drift-curve distance {:.3} (Pearson {:.3}).",
                    e["epsilon"],
                    e["snr_rel_l2"].as_f64().unwrap_or(f64::NAN),
                    e["snr_pearson"].as_f64().unwrap_or(f64::NAN),
                    e["drift_rel_l2"].as_f64().unwrap_or(f64::NAN),
                    e["drift_pearson"].as_f64().unwrap_or(f64::NAN)
                ));
            }
            md.push_str(
                " The drift curves with and without noise stay strongly correlated; the SNR curves differ \
                 mostly near the slip threshold, where noise starts slips below the deterministic \
                 threshold: the onset of drift moves to lower A_x and the sharp SNR peak broadens (see fig4e_snr.png). The \
                 paper's statement (\"the typical shape of the curve is close\") is qualitative; our \
                 criterion, fixed before the run, is a relative L2 distance of the SNR curves, which \
                 this shift of a sharp peak exceeds.",
            );
        }
        md.push('\n');
    }
    md.push('\n');
    md
}

/// Run the claim on `loaded` and write everything into `out`: the sweep (with progress on
/// stderr unless `progress` is false), the checks, the tables, the figures, `summary.json` and
/// `README.md`; prints the verdict table. `started` is when the program started.
pub fn run_claim(
    loaded: &Loaded,
    out: &Path,
    progress: bool,
    started: Instant,
) -> Result<Verdict, ClaimError> {
    let Loaded { file, spec, .. } = loaded;
    let canonical = toml::to_string(file)?;
    let scene_hash = hash_bytes(canonical.as_bytes());
    let n_jobs = job_count(&file.run, spec);
    let threads = rayon::current_num_threads();
    println!(
        "{CLAIM}: {} points, {} runs, T = {} s, T0 = {} s, dt = {}, threads = {threads}",
        spec.points().len(),
        n_jobs,
        file.run.t_total,
        file.run.t_transient,
        file.run.dt,
    );
    let pb = Progress::new(
        CLAIM,
        n_jobs as u64,
        "runs",
        "{bar:40} {pos}/{len} runs  {elapsed_precise} eta {eta}",
        if progress {
            Display::Auto
        } else {
            Display::Hidden
        },
    );
    let sweep_start = Instant::now();
    let rows = run_sweep(&file.model, &file.run, spec, || pb.inc(1));
    pb.finish();
    let sweep_seconds = sweep_start.elapsed().as_secs_f64();
    println!("sweep finished in {sweep_seconds:.2} s");

    let criteria = Criteria::default();
    let checks = evaluate(&criteria, &file.model, &rows);
    write_tables(out, &rows)?;
    figures(out, file, &rows)?;

    let wall_seconds = started.elapsed().as_secs_f64();
    let integrators: Vec<String> = file
        .sweep
        .noise_ds
        .iter()
        .map(|&d| format!("D={d}: {:?}", resolve_integrator(file.run.integrator, d)))
        .collect();
    let checks_json: Vec<serde_json::Value> = checks.iter().map(|c| serde_json::json!(c)).collect();
    let report = ClaimReport {
        claim: CLAIM.into(),
        title: Some(format!("{CLAIM}: the stick-slip ratchet model")),
        command: format!("cargo run --release --bin {CLAIM}"),
        statement: STATEMENT.into(),
        criterion: "Overall: not_reproduced if any check is not_reproduced, else inconclusive if any is inconclusive, else reproduced. Per-check rules in metrics.checks[].criterion; thresholds in metrics.criteria, fixed before the first run.".into(),
        metrics: serde_json::json!({
            "criteria": criteria,
            "sweep_seconds": sweep_seconds,
            "threads": threads,
            "points": rows.len(),
            "assumptions": {
                "model": file.model,
                "run": file.run,
                "sweep": file.sweep,
                "integrators": integrators,
                "T_T0": "T0 = run.t_transient, T = run.t_total; both whole driving periods so the oscillation cancels in the drift estimator",
                "snr_grid": format!("dx_u/dt sampled as (x_u(t+h) - x_u(t))/h on t = T0 + j h, h = {} s ({} samples per period); SNR = mean/std (population), pooled over realizations; 0 if std = 0", file.run.sample_dt, (1.0 / (file.model.f * file.run.sample_dt)).round()),
                "drift_stderr": format!("D = 0: standard error of {} s block velocities of the single run; D > 0: max(ensemble stderr over realizations, stderr of pooled blocks)", file.run.block_seconds),
                "no_drift": format!("|v| <= {} + {} stderr", criteria.v_tol, criteria.k_sigma),
                "threshold_estimate": "A_th(eps) = F* sqrt(c^2 + omega^2)/c, c = k(1+|eps|)/gamma: the linear stick response reaching HS",
                "noise_streams": format!("realization r uses Pcg64::new({PCG_STATE_MIX:#x} ^ seed, r); the same r for every parameter point (common random numbers)"),
            },
        }),
        checks,
        runs: n_jobs,
        seeds: vec![file.run.seed],
        scene_hashes: vec![scene_hash],
        wall_seconds,
        body: readme_body(&checks_json, file, sweep_seconds, threads, wall_seconds),
    };
    let summary = report.write(out)?;
    println!(
        "wrote {} (wall {wall_seconds:.2} s)",
        out.join("summary.json").display()
    );
    Ok(summary.verdict)
}
