//! `claim_ratchet`: the stick-slip ratchet model's claims (supplement, Fig. 4 and the text
//! after it). Sweeps `A_x`, `eps`, `D`, `F*`, decides every statement with the criteria of
//! `granular_drift::ratchet::claims`, and writes `report/claim_ratchet/{summary.json,
//! drift.csv, points.csv, README.md, *.png}`.

use clap::Parser;
use granular_drift::ratchet::claims::{evaluate, Criteria};
use granular_drift::ratchet::integrate::PCG_STATE_MIX;
use granular_drift::ratchet::sweep::{
    integrate, job_count, point_params, resolve_integrator, run_sweep, ClaimFile,
};
use granular_drift::ratchet::{IntegratorKind, Model, PointResult, RunParams};
use granular_drift::study::experiment::{
    crate_version, hash_bytes, print_verdict_table, Summary, Verdict,
};
use granular_drift::util::fs::{write_atomic, write_csv_atomic, write_json_atomic};
use granular_drift::util::plot::{palette, save_panels_png, save_png, Figure, Series};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::time::Instant;

const CLAIM: &str = "claim_ratchet";
const DEFAULT_PARAMS: &str = "experiments/scenes/ratchet_default.toml";

#[derive(Parser, Debug)]
#[command(
    about = "Stick-slip ratchet model: sweep A_x, eps, D, F* and decide the supplement's claims",
    long_about = "Runs the stick-slip ratchet model of the supplement (Eqs. modeltot) over a grid of \
driving amplitudes A_x, asymmetries eps, noise intensities D and thresholds F*, in parallel \
(rayon; results are bit-identical for any thread count), and writes report/claim_ratchet/. \
Parameters come from a TOML file ([model], [run], [sweep] tables; default \
experiments/scenes/ratchet_default.toml, caption values if absent); flags override it."
)]
struct Args {
    /// Parameter file (TOML with [model], [run], [sweep]).
    #[arg(long)]
    params: Option<PathBuf>,
    /// Total time T (s).
    #[arg(long)]
    t_total: Option<f64>,
    /// Transient T0 (s).
    #[arg(long)]
    t_transient: Option<f64>,
    /// Euler time step (s).
    #[arg(long)]
    dt: Option<f64>,
    /// SNR sampling interval h (s).
    #[arg(long)]
    sample_dt: Option<f64>,
    /// Noise realizations per point with D > 0.
    #[arg(long)]
    realizations: Option<usize>,
    /// Base seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Integrator.
    #[arg(long, value_enum)]
    integrator: Option<IntegratorKind>,
    /// Number of A_x values.
    #[arg(long)]
    a_count: Option<usize>,
    /// Largest A_x.
    #[arg(long)]
    a_max: Option<f64>,
    /// Asymmetries, comma separated (e.g. -0.5,0,0.5).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    epsilons: Option<Vec<f64>>,
    /// Noise intensities, comma separated.
    #[arg(long, value_delimiter = ',')]
    noise_ds: Option<Vec<f64>>,
    /// Thresholds F*, comma separated.
    #[arg(long, value_delimiter = ',')]
    f_stars: Option<Vec<f64>>,
    /// Output directory.
    #[arg(long, default_value = "report/claim_ratchet")]
    out_dir: PathBuf,
    /// Rayon threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
}

fn fail(msg: impl std::fmt::Display) -> ! {
    eprintln!("error: {msg}");
    std::process::exit(2)
}

fn main() {
    let started = Instant::now();
    let args = Args::parse();
    if args.threads > 0 {
        if let Err(e) = rayon::ThreadPoolBuilder::new()
            .num_threads(args.threads)
            .build_global()
        {
            fail(format!("cannot set --threads {}: {e}", args.threads));
        }
    }
    let (mut file, origin) = match &args.params {
        Some(p) => (
            ClaimFile::from_path(p).unwrap_or_else(|e| fail(e)),
            p.display().to_string(),
        ),
        None if Path::new(DEFAULT_PARAMS).exists() => (
            ClaimFile::from_path(Path::new(DEFAULT_PARAMS)).unwrap_or_else(|e| fail(e)),
            DEFAULT_PARAMS.to_string(),
        ),
        None => (ClaimFile::default(), "defaults".to_string()),
    };
    let r = &mut file.run;
    if let Some(v) = args.t_total {
        r.t_total = v;
    }
    if let Some(v) = args.t_transient {
        r.t_transient = v;
    }
    if let Some(v) = args.dt {
        r.dt = v;
    }
    if let Some(v) = args.sample_dt {
        r.sample_dt = v;
    }
    if let Some(v) = args.realizations {
        r.realizations = v;
    }
    if let Some(v) = args.seed {
        r.seed = v;
    }
    if let Some(v) = args.integrator {
        r.integrator = v;
    }
    let s = &mut file.sweep;
    if let Some(v) = args.a_count {
        s.a_count = v;
    }
    if let Some(v) = args.a_max {
        s.a_max = v;
    }
    if let Some(v) = args.epsilons.clone() {
        s.epsilons = v;
    }
    if let Some(v) = args.noise_ds.clone() {
        s.noise_ds = v;
    }
    if let Some(v) = args.f_stars.clone() {
        s.f_stars = v;
    }
    let origin = if args.t_total.is_some()
        || args.dt.is_some()
        || args.a_count.is_some()
        || args.epsilons.is_some()
    {
        format!("{origin} + command line")
    } else {
        origin
    };
    file.model.validate(&origin).unwrap_or_else(|e| fail(e));
    file.run
        .validate(&origin, file.model.f)
        .unwrap_or_else(|e| fail(e));
    let spec = file.sweep.to_spec(&origin).unwrap_or_else(|e| fail(e));
    for p in spec.points() {
        point_params(&file.model, p)
            .validate(&origin)
            .unwrap_or_else(|e| fail(e));
    }
    let canonical = toml::to_string(&file).unwrap_or_else(|e| fail(e));
    let scene_hash = hash_bytes(canonical.as_bytes());

    let n_jobs = job_count(&file.run, &spec);
    println!(
        "{CLAIM}: {} points, {} runs, T = {} s, T0 = {} s, dt = {}, threads = {}",
        spec.points().len(),
        n_jobs,
        file.run.t_total,
        file.run.t_transient,
        file.run.dt,
        rayon::current_num_threads()
    );
    let pb = ProgressBar::new(n_jobs as u64);
    pb.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} runs  {elapsed_precise} eta {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let sweep_start = Instant::now();
    let rows = run_sweep(&file.model, &file.run, &spec, || pb.inc(1));
    pb.finish_and_clear();
    let sweep_seconds = sweep_start.elapsed().as_secs_f64();
    println!("sweep finished in {sweep_seconds:.2} s");

    let criteria = Criteria::default();
    let checks = evaluate(&criteria, &file.model, &rows);
    let overall = Verdict::combine(checks.iter().map(|c| c.verdict));
    print_verdict_table(CLAIM, &checks, overall);

    let out = &args.out_dir;
    write_outputs(out, &rows).unwrap_or_else(|e| fail(e));
    figures(out, &file, &rows).unwrap_or_else(|e| fail(e));

    let wall = started.elapsed().as_secs_f64();
    let integrators: Vec<String> = file
        .sweep
        .noise_ds
        .iter()
        .map(|&d| format!("D={d}: {:?}", resolve_integrator(file.run.integrator, d)))
        .collect();
    let summary = Summary {
        claim: CLAIM.into(),
        statement: "Supplement, stick-slip ratchet model (Fig. 4e and text): above an amplitude threshold related to F* there is a net drift; F* = 0 and F* >> A_x give none; eps = 0 gives none; eps -> -eps reflects the drift curve; the drift changes sign as A_x grows at fixed eps; with D = 1e-3 the SNR curve stays close to the deterministic one.".into(),
        criterion: "Overall: not_reproduced if any check is not_reproduced, else inconclusive if any is inconclusive, else reproduced. Per-check rules in metrics.checks[].criterion; thresholds in metrics.criteria, fixed before the first run.".into(),
        verdict: overall,
        metrics: serde_json::json!({
            "checks": checks,
            "criteria": criteria,
            "sweep_seconds": sweep_seconds,
            "threads": rayon::current_num_threads(),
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
        runs: n_jobs,
        seeds: vec![file.run.seed],
        scene_hashes: vec![scene_hash],
        version: crate_version(),
        wall_seconds: wall,
    };
    let path = out.join("summary.json");
    write_json_atomic(&path, &summary).unwrap_or_else(|e| fail(e));
    write_readme(out, &summary, &file, sweep_seconds).unwrap_or_else(|e| fail(e));
    println!("wrote {} (wall {wall:.2} s)", path.display());
}

fn fmt(v: f64) -> String {
    format!("{v:e}")
}

fn write_outputs(out: &Path, rows: &[PointResult]) -> Result<(), String> {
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
    )
    .map_err(|e| e.to_string())?;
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
    )
    .map_err(|e| e.to_string())
}

fn curve(rows: &[PointResult], eps: f64, d: f64, fs: f64) -> Vec<&PointResult> {
    rows.iter()
        .filter(|r| r.epsilon == eps && r.noise_d == d && r.f_star == fs)
        .collect()
}

fn figures(out: &Path, file: &ClaimFile, rows: &[PointResult]) -> Result<(), String> {
    let fs = 1.0;
    // Fig. 4e: SNR against A_x (F* = 1), one panel per noise level.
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
    )
    .map_err(|e| e.to_string())?;
    save_panels_png(
        &dpanels,
        dpanels.len().min(2),
        &out.join("drift_vs_a.png"),
        1600,
        650,
    )
    .map_err(|e| e.to_string())?;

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
    save_png(&f, &out.join("drift_fstar.png"), 1000, 650).map_err(|e| e.to_string())?;

    // Fig. 4d and 4c: one deterministic trajectory, eps = 0.5, A_x = 15, F* = 1 (exact).
    let model = Model::new(granular_drift::ratchet::ModelParams {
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
    save_png(&f4d, &out.join("fig4d_trajectory.png"), 1000, 650).map_err(|e| e.to_string())?;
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
    save_png(&f4c, &out.join("fig4c_stick_slip.png"), 1000, 650).map_err(|e| e.to_string())
}

fn write_readme(
    out: &Path,
    s: &Summary,
    file: &ClaimFile,
    sweep_seconds: f64,
) -> Result<(), String> {
    let checks = s.metrics["checks"].as_array().cloned().unwrap_or_default();
    let mut md = String::new();
    md.push_str("# claim_ratchet: the stick-slip ratchet model\n\n");
    md.push_str("Generated by `cargo run --release --bin claim_ratchet`. Parameters: `experiments/scenes/ratchet_default.toml` (caption of the supplement's Fig. 4: k = 1, gamma = 1, f = 2, 1/gamma_u = 500, M = 10, F* = 1; eps, A_x, D and F* swept).\n\n");
    md.push_str(&format!("**Overall verdict: {}**\n\n", s.verdict));
    md.push_str("| check | verdict | value | criterion |\n|---|---|---|---|\n");
    for c in &checks {
        md.push_str(&format!(
            "| {} | {} | {} | {} |\n",
            c["name"].as_str().unwrap_or(""),
            c["verdict"].as_str().unwrap_or(""),
            c["value"],
            c["criterion"].as_str().unwrap_or("")
        ));
    }
    md.push_str("\n### Numbers behind each check\n\n");
    for c in &checks {
        md.push_str(&format!(
            "- `{}`: `{}`\n",
            c["name"].as_str().unwrap_or(""),
            c["details"]
        ));
    }
    md.push_str("\nThe noise check compares SNR curves; the drift-curve distances and correlations are listed beside it (`drift_rel_l2`, `drift_pearson`).\n\n");
    md.push_str(&what_did_not_reproduce(&checks));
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
        "Sweep time: {sweep_seconds:.1} s on {} threads; whole program {:.1} s.\n\n",
        rayon::current_num_threads(),
        s.wall_seconds
    ));
    md.push_str("## Figures\n\n- `fig4e_snr.png`: SNR against A_x (after Fig. 4e)\n- `drift_vs_a.png`: drift velocity with standard errors\n- `drift_fstar.png`: drift for F* = 1, 0, 1000\n- `fig4d_trajectory.png`: x and x_u against t (after Fig. 4d)\n- `fig4c_stick_slip.png`: |dx| stick-slip with the HS (both sides) and LS boundaries dashed (after Fig. 4c)\n\nData: `drift.csv` (`epsilon,a_x,noise_d,f_star,drift,drift_stderr,snr`), `points.csv` (slip counts).\n");
    write_atomic(&out.join("README.md"), md.as_bytes()).map_err(|e| e.to_string())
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
    let mut md = String::from(
        "## What did not reproduce, and why as far as we know
\n",
    );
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
