//! The claim's CSV files, tables, figures and README parts.

use super::*;

// ---------------------------------------------------------------- report

/// `points.csv`: one row per `N` and `Gamma`.
pub fn write_points_csv(path: &std::path::Path, points: &[SizePoint]) -> Result<(), String> {
    let rows: Vec<Vec<String>> = points
        .iter()
        .map(|p| {
            [
                p.modules as f64,
                p.gamma,
                p.runs as f64,
                p.grains as f64,
                p.drift_mean,
                p.drift_mean_se,
                p.drift_abs_mean,
                p.drift_abs_sd,
                p.drift_rms,
                p.drift_rms_ln_se,
                p.noise_ms,
                p.var_mean,
                p.var_sd,
                p.d_runs as f64,
                p.d_mean,
                p.d_sd,
                p.d_se,
                p.tau_mean,
                p.d_of_mean_spectrum,
                p.d_of_mean_spectrum_err,
                p.ratio,
                p.ratio_ln_se,
            ]
            .iter()
            .map(|x| x.to_string())
            .collect()
        })
        .collect();
    crate::util::fs::write_csv_atomic(
        path,
        &[
            "modules",
            "gamma",
            "runs",
            "grains",
            "drift_mean_m_per_s",
            "drift_mean_se",
            "drift_abs_mean_m_per_s",
            "drift_abs_sd",
            "drift_rms_A_m_per_s",
            "drift_rms_ln_se",
            "noise_ms_m2_per_s2",
            "vx_var_mean_m2_per_s2",
            "vx_var_sd",
            "d_runs",
            "d_mean_m2_per_s",
            "d_sd",
            "d_se",
            "tau_mean_s",
            "d_of_mean_spectrum_m2_per_s",
            "d_of_mean_spectrum_err",
            "ratio_d_over_a2_s",
            "ratio_ln_se",
        ],
        &rows,
    )
    .map_err(|e| e.to_string())
}

/// `run_fits.csv`: one row per run: its `D`, how it was obtained, the Lorentzian's parameters.
pub fn write_fits_csv(path: &std::path::Path, fits: &[RunFit]) -> Result<(), String> {
    let rows: Vec<Vec<String>> = fits
        .iter()
        .map(|f| {
            let l = |h: fn(&LorentzFit) -> f64| {
                f.d.lorentz
                    .as_ref()
                    .map_or(String::new(), |x| h(x).to_string())
            };
            vec![
                f.modules.to_string(),
                f.gamma.to_string(),
                f.seed.to_string(),
                f.d.method.map_or("none".into(), |m| {
                    serde_json::to_value(m)
                        .ok()
                        .and_then(|v| v.as_str().map(String::from))
                        .unwrap_or_default()
                }),
                f.d.d.to_string(),
                f.d.d_err.to_string(),
                f.d.chi2_per_dof.to_string(),
                f.d.n_bins.to_string(),
                l(|x| x.d),
                l(|x| x.tau),
                l(|x| x.tau_err),
                f.d.lorentz
                    .as_ref()
                    .map_or(String::new(), |x| x.tau_constrained.to_string()),
                f.d.lorentz_error.clone().unwrap_or_default(),
            ]
        })
        .collect();
    crate::util::fs::write_csv_atomic(
        path,
        &[
            "modules",
            "gamma",
            "seed",
            "d_method",
            "d_m2_per_s",
            "d_err",
            "chi2_per_dof",
            "bins",
            "lorentz_d",
            "lorentz_tau_s",
            "lorentz_tau_err",
            "lorentz_tau_constrained",
            "lorentz_error",
        ],
        &rows,
    )
    .map_err(|e| e.to_string())
}

/// Markdown tables: the points, the exponents of every quantity at every `Gamma`, and the cost.
pub fn tables(points: &[SizePoint], gammas: &[f64], cost: &[SizeCost]) -> String {
    let mut s = String::from(
        "## Points (over realizations)\n\n| N | Gamma | runs | grains | mean <Vx_cm> (mm/s) | <\\|V\\|> (mm/s) | A (mm/s) | sigma(ln A) | sigma^2(Vx_cm) (mm^2/s^2) | D (mm^2/s) | se(D) | fits (plateau) | tau (ms) | D of mean spectrum (mm^2/s) | D/A^2 (s) |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for p in points {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {:.4} +- {:.4} | {:.4} | {:.4} | {:.2} | {:.4} | {:.4e} | {:.2e} | {} ({}) | {:.2} | {:.4e} | {:.3} |\n",
            p.modules,
            p.gamma,
            p.runs,
            p.grains,
            p.drift_mean * 1e3,
            p.drift_mean_se * 1e3,
            p.drift_abs_mean * 1e3,
            p.drift_rms * 1e3,
            p.drift_rms_ln_se,
            p.var_mean * 1e6,
            p.d_mean * 1e6,
            p.d_se * 1e6,
            p.d_runs,
            p.d_plateau_runs,
            p.tau_mean * 1e3,
            p.d_of_mean_spectrum * 1e6,
            p.ratio
        ));
    }
    s.push_str("\n## Exponents against N\n\n| Gamma | quantity | exponent | se | 95% interval | points | chi2/dof | scaled |\n|---|---|---|---|---|---|---|---|\n");
    for &g in gammas {
        for (q, name) in [
            (Quantity::DriftRms, "A (drift spread, checks)"),
            (Quantity::DriftAbs, "<|V|> (reported)"),
            (Quantity::D, "D"),
            (Quantity::Ratio, "D/A^2"),
        ] {
            match exponent(points, g, q) {
                Some(f) => s.push_str(&format!(
                    "| {g} | {} | {:.3} | {:.3} | [{:.3}, {:.3}] | {} | {:.2} | {} |\n",
                    name.replace('|', "\\|"),
                    f.exponent,
                    f.exponent_se,
                    f.ci_lo,
                    f.ci_hi,
                    f.points,
                    f.chi2 / f.dof as f64,
                    f.scaled
                )),
                None => s.push_str(&format!(
                    "| {g} | {} | - | - | - | fewer than {MIN_FIT_POINTS} | - | - |\n",
                    name.replace('|', "\\|")
                )),
            }
        }
    }
    s.push_str("\n## Cost (measured)\n\n| N | grains | runs | simulated s per run | mean wall s per run | wall s per grain per simulated s | CPU s per grain per simulated s |\n|---|---|---|---|---|---|---|\n");
    for c in cost {
        s.push_str(&format!(
            "| {} | {} | {} | {:.1} | {:.1} | {:.3e} | {:.3e} |\n",
            c.modules,
            c.grains,
            c.runs,
            c.simulated_seconds,
            c.mean_wall_seconds,
            c.seconds_per_grain_second,
            c.cpu_seconds_per_grain_second
        ));
    }
    s
}

/// `points.csv`, `runs.csv`, `run_fits.csv`, `fig4e.png` and `sm_psd.png` (at the grid `Gamma`
/// nearest 1.5, the supplement's) in `dir`; returns the figures with their captions.
pub fn write_report_files(
    dir: &std::path::Path,
    results: &[RunResult],
    fits: &[RunFit],
    points: &[SizePoint],
    gammas: &[f64],
) -> Result<Vec<(String, String)>, String> {
    use crate::util::plot::save_panels_png;
    write_points_csv(&dir.join("points.csv"), points)?;
    crate::study::claims::harness::write_runs_csv(&dir.join("runs.csv"), results)
        .map_err(|e| e.to_string())?;
    write_fits_csv(&dir.join("run_fits.csv"), fits)?;
    let e = |x: crate::util::plot::PlotError| x.to_string();
    save_panels_png(&fig4e(points, gammas), 3, &dir.join("fig4e.png"), 1800, 550).map_err(e)?;
    let g = nearest(gammas, 1.5);
    save_panels_png(
        &psd_panels(results, points, g),
        2,
        &dir.join("sm_psd.png"),
        1500,
        600,
    )
    .map_err(e)?;
    Ok(vec![
        ("fig4e.png".into(), "Fig. 4e after the paper: drift spread A (dots <|V|>), D and D/A^2 against N for random packings, one series per Gamma, error bars one standard error, grey lines N^-1/2 and N^-1".into()),
        ("sm_psd.png".into(), format!("SM Fig. SystemSize b-c after the paper at Gamma {g}: the PSD of Vx_cm of every realization at the largest N and their mean; the realization-averaged PSD of each N with its single-Lorentzian fit (line) and the plateau D/2pi of the runs' mean D (grey)")),
    ])
}

/// The summary's metrics: the points, the options, the runs without `D`, the cost and the
/// full sweep's estimate (its caller adds `cpu_over_run_wall`).
pub fn metrics(
    modules: &[usize],
    points: &[SizePoint],
    fits: &[RunFit],
    popts: &PsdOptions,
    cost: &[SizeCost],
    settle: f64,
) -> serde_json::Value {
    let full_sim = settle + TRANSIENT + FULL_MEASURE;
    let full_cpu = cost_estimate(cost, &FULL_MODULES, GAMMAS.len(), FULL_SEEDS, full_sim);
    let failed: Vec<&RunFit> = fits.iter().filter(|f| f.d.method.is_none()).collect();
    json!({
        "modules": modules,
        "points": points,
        "psd_options": popts,
        "fit_options": fit_options(),
        "runs_without_d": failed,
        "d_by_plateau": fits.iter().filter(|f| f.d.method == Some(DMethod::Plateau)).count(),
        "cost_by_modules": cost,
        "full_sweep_cpu_seconds_estimate": full_cpu,
        "full_sweep_estimate_note": format!(
            "CPU seconds of the --full sweep (N = {FULL_MODULES:?}, {} Gamma, {FULL_SEEDS} seeds, {full_sim} simulated s \
             per run) at the measured cost per grain and simulated second of the largest N of this sweep",
            GAMMAS.len()),
    })
}

/// `cpu_over_run_wall` of the claim's previous summary under `report_root` when it covered the
/// same sweep (modules and plan, and the same ordered packings and plan), so that a `--merge`
/// or a re-analysis keeps the CPU-based cost measured by the invocation that ran the runs.
pub fn previous_cpu_over_wall(
    report_root: &std::path::Path,
    plan: &crate::study::claims::harness::Plan,
    modules: &[usize],
    ordered_plan: Option<&crate::study::claims::harness::Plan>,
    ordered_runs: &[String],
) -> Option<f64> {
    let text = std::fs::read_to_string(report_root.join("claim_scaling/summary.json")).ok()?;
    let old: serde_json::Value = serde_json::from_str(&text).ok()?;
    let m = &old["metrics"];
    let ordered_same = match ordered_plan {
        None => m["ordered"].is_null(),
        Some(p) => {
            m["ordered"]["runs"] == json!(ordered_runs)
                && m["ordered"]["plan"]
                    == json!({"gammas": p.gammas, "seeds": p.seeds, "timing": p.timing})
        }
    };
    let same = m["modules"] == json!(modules)
        && ordered_same
        && m["sweep_timing"]["plan"]
            == json!({"gammas": plan.gammas, "seeds": plan.seeds, "timing": plan.timing});
    if same {
        m["cpu_over_run_wall"].as_f64()
    } else {
        None
    }
}

/// The assumptions listed in the claim's README.
pub fn assumptions(
    popts: &PsdOptions,
    ordered: Option<(crate::study::claims::layouts::Candidate, f64)>,
) -> Vec<String> {
    let mut a = vec![
        format!("N modules = the base scene {BASE_SCENE} with every species count and the x period times N \
                 (poured and settled 1 s as the base); the paper does not say how its large random packings were made."),
        "Drift magnitude: A = sqrt(mean V_i^2 - mean se_i^2) over the realizations (the spread of the signed drift, \
         noise-corrected), because the sign of a random packing's drift is set by the realization and the signed \
         mean is zero by symmetry; <|V|> is reported beside it (same exponent for a distribution of fixed shape, but \
         biased up by the noise).".into(),
        "Vx_cm for the spectrum: its mean over each 1.35 ms sample interval (from the unwrapped X_cm), not the \
         instantaneous value: exact D at f -> 0 and no aliasing of the driving harmonics (700 Hz would fold to 40.7 Hz).".into(),
        format!("Welch: Hann, 50 % overlap, mean removed, segments of {} samples, {LOG_BINS_PER_DECADE} log bins per \
                 decade; one Lorentzian fitted on [{FIT_F_MIN}, {FIT_F_MAX}] Hz (the paper's 0.1 Hz; the upper edge where \
                 the interval mean's sinc^2 loss stays below {} %), multiples of {MASK_FREQ} Hz masked; D = 2 pi L(0) = \
                 lim <dx^2>/t; when the fit does not determine tau and its tau lies below 1/(2 pi {FIT_F_MAX} Hz) (the knee above \
                 the band) D = 2 pi x the plateau level (a converged fit with a determined tau is kept, knee in the band or not).",
                popts.segment_len, BOXCAR_TOLERANCE * 100.0),
        "D of a point: the mean over realizations of the runs' D (the paper's average plateau); error max(spread/sqrt(n), \
         pooled fit errors).".into(),
        "Exponents: weighted least squares in log-log; 95 % intervals with Student's t and the chi^2/dof scaling when \
         the scatter exceeds the errors, the normal quantile otherwise.".into(),
        "Drift checks on the random packings use A, not <|V|> as the issue words it: the deviation is stated here \
         because <|V|> carries the noise floor sqrt(2/pi) se; both exponents are in the table.".into(),
        format!("Block errors of the drift from {BLOCK} s blocks (taken as independent); the drift checks redone with \
                 the blocks merged to {:?} s are in the section \"Sensitivity of the drift checks to the block length\".",
                &SENSITIVITY_BLOCKS[1..]),
    ];
    match ordered {
        Some((r, gamma)) => a.extend([
            format!("Ordered packings (Fig. 4d): the module is layout {} of the reading {} (the layout exploration's \
                     candidate; default study::claims::ordered::DEFAULT_READING, --reading picks another), built by \
                     layouts::candidate_scene on quasi2d_ordered_fc (its lattice, vacancies, x period and settle) and \
                     replicated by model::modules: rows along x with the asymmetric modules spread evenly (module \
                     indices floor(i N / n_defective): c = 1/N module 0, c = 0.5 every other module), stacks along z \
                     with every module asymmetric except the top one (the paper shows the stack at c = 1).",
                    ORDERED_LAYOUT.name(), r.name()),
            format!("Ordered runs with layout {} (the layout of the paper's Fig. 4a-c, to which the size paragraph refers; \
                     the paper names none for Fig. 4d) at Gamma {gamma}{}. The paper states no Gamma for Fig. 4d; its Fig. 4a-c \
                     run BL at 1.25. The default is fixed by a rule on structure survival alone \
                     (scaling::ordered_gamma_rule, written before any ordered size run at the chosen value): the first of \
                     {ORDERED_GAMMA_CANDIDATES:?} at which the reading's {} module kept a median intact fraction >= \
                     {ORDERED_MIN_INTACT} of the window in the full layout exploration (report/explore_layouts/). There \
                     BL of every reading breaks within 0.15 s at Gamma 1.0 and 1.25, so the rule gives {ORDERED_GAMMA}; \
                     at 1.25 every size check would be decided on a structure that no longer exists. Every candidate \
                     runs with --ordered-gamma G (written under <report>/ordered_gamma/<G>/).",
                    ORDERED_LAYOUT.name(),
                    if gamma == ORDERED_GAMMA { " (the rule's choice)" } else { " (given by --ordered-gamma; not the rule's choice)" },
                    ORDERED_LAYOUT.name()),
            "Ordered drifts are decided over the intact parts of the windows (as claim_symmetry and claim_mirror: a run \
             counts when its structure held >= 2 s, a point needs >= 3 such runs); a size whose structure did not \
             hold has no point, and a check that needs it is inconclusive. Whole-window verdicts are reported beside.".into(),
            "Packings that are the same (the row of one module, the stack of one module; c = 1/N and c = 0.5 at N = 2) \
             are run once and shared by the families (run labels ord_x_<D/F per module>, ord_z_<bottom to top>).".into(),
            format!("Stacks' sliding (no sliding above N = {SLIDING_MAX_MODULES}): the stacks of more than one module count \
                     the bottom plate's state every {STACK_SLIDING_EVERY_STEPS} steps of the measured window \
                     (observe::sliding::SlidingCounter); a sample slides when F_c = mu |F^N| - |F^T_x| <= {} mu |F^N| on the \
                     summed plate forces (claim_sliding's definition), the fraction is over the samples with a grain on the \
                     plate (flight apart), and a stack's fraction is the mean over its seeds. The stack of one module is the \
                     row of one module and is not counted (claim_sliding measures the single module).",
                    crate::observe::sliding::SLIDING_EPS),
        ]),
        None => a.push("Ordered packings (Fig. 4d) were not run in this invocation (empty --ordered-x and --ordered-z).".into()),
    }
    a
}

/// The `Gamma` of `gammas` nearest `target`.
pub fn nearest(gammas: &[f64], target: f64) -> f64 {
    gammas
        .iter()
        .cloned()
        .min_by(|a, b| (a - target).abs().total_cmp(&(b - target).abs()))
        .unwrap_or(target)
}

/// Fig. 4e after the paper, three panels against `N` (log-log), one series per `Gamma`: the
/// drift spread `A` (with `<|V|>` as dots) and the `N^-1/2` reference; `D` and the `N^-1`
/// reference; `D/A^2`. Error bars: one standard error (`A sigma(ln A)` etc.).
pub fn fig4e(points: &[SizePoint], gammas: &[f64]) -> Vec<crate::util::plot::Figure> {
    use crate::util::plot::{palette, Figure, Series};
    let mut fa = Figure::new(
        "Drift spread A over realizations (dots: <|V|>)",
        "N (modules of 60 grains)",
        "A (mm/s)",
    )
    .log_axes(true, true);
    let mut fd =
        Figure::new("Fast-component diffusivity D", "N", "D (mm^2/s)").log_axes(true, true);
    let mut fr = Figure::new("D / A^2", "N", "D/A^2 (s)").log_axes(true, true);
    let err = |y: f64, s: f64| (y * s).min(0.9 * y);
    for (i, &g) in gammas.iter().enumerate() {
        let sel: Vec<&SizePoint> = points.iter().filter(|p| p.gamma == g).collect();
        let c = palette(i);
        let ok = |y: f64| y.is_finite() && y > 0.0;
        let pick = |q: Quantity| -> (Vec<(f64, f64)>, Vec<f64>) {
            sel.iter()
                .map(|p| (p.modules as f64, value(p, q)))
                .filter(|(_, (y, _))| ok(*y))
                .map(|(n, (y, s))| ((n, y * 1.0), err(y, s)))
                .unzip()
        };
        let (pa, ea) = pick(Quantity::DriftRms);
        fa = fa.with(
            Series::line_scatter(
                format!("Gamma {g}"),
                pa.iter().map(|&(n, y)| (n, y * 1e3)).collect(),
            )
            .with_y_err(ea.iter().map(|e| e * 1e3).collect())
            .with_color(c),
        );
        let (pv, _) = pick(Quantity::DriftAbs);
        fa = fa.with(
            Series::scatter("", pv.iter().map(|&(n, y)| (n, y * 1e3)).collect())
                .with_color(c)
                .with_size(2),
        );
        let (pd, ed) = pick(Quantity::D);
        fd = fd.with(
            Series::line_scatter(
                format!("Gamma {g}"),
                pd.iter().map(|&(n, y)| (n, y * 1e6)).collect(),
            )
            .with_y_err(ed.iter().map(|e| e * 1e6).collect())
            .with_color(c),
        );
        let (pr, er) = pick(Quantity::Ratio);
        fr = fr.with(
            Series::line_scatter(format!("Gamma {g}"), pr)
                .with_y_err(er)
                .with_color(c),
        );
        if i == 0 {
            let n_max = sel.iter().map(|p| p.modules).max().unwrap_or(1) as f64;
            if let Some(&(n0, a0)) = pa.first() {
                fa = fa.with(
                    Series::line(
                        "N^-1/2",
                        vec![(n0, a0 * 1e3), (n_max, a0 * 1e3 * (n_max / n0).powf(-0.5))],
                    )
                    .with_color(plotters::style::RGBColor(150, 150, 150))
                    .with_size(1),
                );
            }
            if let Some(&(n0, d0)) = pd.first() {
                fd = fd.with(
                    Series::line("N^-1", vec![(n0, d0 * 1e6), (n_max, d0 * 1e6 * n0 / n_max)])
                        .with_color(plotters::style::RGBColor(150, 150, 150))
                        .with_size(1),
                );
            }
        }
    }
    vec![fa, fd, fr]
}

/// The supplement's PSD panels after Fig. "SystemSize" b-c at `gamma`: (b) every realization's
/// spectrum at the largest `N` (grey) and their mean (red); (c) the realization-averaged
/// spectrum of each `N` (points) with the fitted Lorentzian over the fit band (line) and its
/// plateau `D/2pi` (grey). `psd` in mm^2/s.
pub fn psd_panels(
    results: &[RunResult],
    points: &[SizePoint],
    gamma: f64,
) -> Vec<crate::util::plot::Figure> {
    use crate::util::plot::{palette, Figure, Series};
    use plotters::style::RGBColor;
    let at: Vec<&RunResult> = results
        .iter()
        .filter(|r| r.gamma == gamma && r.spectrum.is_some() && modules_of(&r.label).is_some())
        .collect();
    let n_max = at
        .iter()
        .filter_map(|r| modules_of(&r.label))
        .max()
        .unwrap_or(0);
    let curve = |s: &Spectrum| -> Vec<(f64, f64)> {
        (1..s.len()).map(|i| (s.freq[i], s.psd[i] * 1e6)).collect()
    };
    let mut fb = Figure::new(
        format!("PSD of Vx_cm, N = {n_max}, Gamma {gamma}: realizations and mean"),
        "f (Hz)",
        "S(f) (mm^2/s)",
    )
    .log_axes(true, true);
    let biggest: Vec<&Spectrum> = at
        .iter()
        .filter(|r| modules_of(&r.label) == Some(n_max))
        .filter_map(|r| r.spectrum.as_ref())
        .collect();
    for s in &biggest {
        fb = fb.with(
            Series::line("", curve(s))
                .with_color(RGBColor(180, 180, 180))
                .with_size(1),
        );
    }
    if let Some(m) = mean_spectrum(&biggest) {
        fb = fb.with(
            Series::line(format!("mean of {}", biggest.len()), curve(&m))
                .with_color(RGBColor(200, 30, 30))
                .with_size(2),
        );
    }
    let mut fc = Figure::new(
        format!(
            "Single-Lorentzian fit on [{FIT_F_MIN}, {FIT_F_MAX}] Hz, Gamma {gamma} (grey: D/2pi)"
        ),
        "f (Hz)",
        "S(f) (mm^2/s)",
    )
    .log_axes(true, true);
    let mut ns: Vec<usize> = at.iter().filter_map(|r| modules_of(&r.label)).collect();
    ns.sort();
    ns.dedup();
    for (i, &n) in ns.iter().enumerate() {
        let specs: Vec<&Spectrum> = at
            .iter()
            .filter(|r| modules_of(&r.label) == Some(n))
            .filter_map(|r| r.spectrum.as_ref())
            .collect();
        let Some(m) = mean_spectrum(&specs) else {
            continue;
        };
        let c = palette(i);
        fc = fc.with(
            Series::scatter(format!("N = {n}"), curve(&m))
                .with_color(c)
                .with_size(2),
        );
        let e = estimate_d(&m);
        if e.method.is_some() {
            let tau = if e.tau.is_finite() { e.tau } else { 0.0 };
            let band: Vec<(f64, f64)> = band_bins(&m, &fit_options())
                .iter()
                .map(|&b| (m.freq[b], lorentzian(m.freq[b], e.d, tau) * 1e6))
                .collect();
            fc = fc.with(Series::line("", band).with_color(c).with_size(2));
        }
        if let Some(p) = points.iter().find(|p| p.modules == n && p.gamma == gamma) {
            let h = p.d_mean / (2.0 * std::f64::consts::PI) * 1e6;
            if h.is_finite() {
                fc = fc.with(
                    Series::line("", vec![(FIT_F_MIN, h), (FIT_F_MAX, h)])
                        .with_color(RGBColor(120, 120, 120))
                        .with_size(1),
                );
            }
        }
    }
    fc.legend = plotters::prelude::SeriesLabelPosition::LowerLeft;
    fb.legend = plotters::prelude::SeriesLabelPosition::LowerLeft;
    vec![fb, fc]
}

/// Fig. 4d after the paper for the ordered packings: `<V_x^CM>` (mm/s) against `N`, one series
/// per family (`c = 1/N`, `0.5`, `1` along x, the vertical stack), error bars one standard error.
pub fn fig4d(families: &[(String, Vec<SizeDrift>)]) -> crate::util::plot::Figure {
    use crate::util::plot::{Figure, Series};
    let mut f = Figure::new(
        "Ordered packings: drift against size",
        "N",
        "<Vx_cm> (mm/s)",
    );
    f.h_lines.push(0.0);
    for (name, ds) in families {
        let mut ds = ds.clone();
        ds.sort_by_key(|d| d.modules);
        f = f.with(
            Series::line_scatter(
                name.clone(),
                ds.iter()
                    .map(|d| (d.modules as f64, d.mean * 1e3))
                    .collect(),
            )
            .with_y_err(ds.iter().map(|d| d.se * 1e3).collect()),
        );
    }
    f
}
