//! The random packings: size points, their exponents against `N`, the checks, and the sensitivity of the drift check to the block length.

use super::*;

// ---------------------------------------------------------------- points

/// The realizations of one `N` and `Gamma` combined (module doc).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SizePoint {
    /// Modules `N`.
    pub modules: usize,
    pub gamma: f64,
    /// Realizations.
    pub runs: usize,
    /// Grains per packing.
    pub grains: usize,
    /// Mean over realizations of the signed `<V_x^CM>`, m/s, and its standard error.
    pub drift_mean: f64,
    pub drift_mean_se: f64,
    /// `<|V|>`: mean over realizations of `|<V_x^CM>|`, m/s, and its standard deviation.
    pub drift_abs_mean: f64,
    pub drift_abs_sd: f64,
    /// `mean_i V_i^2`, m^2/s^2.
    pub drift_ms: f64,
    /// `mean_i se_i^2`, the runs' block-error contribution to `drift_ms`, m^2/s^2.
    pub noise_ms: f64,
    /// `A = sqrt(drift_ms - noise_ms)`, m/s (`NaN` when not positive).
    pub drift_rms: f64,
    /// `sigma(ln A)` (module doc).
    pub drift_rms_ln_se: f64,
    /// Mean and standard deviation over realizations of `sigma^2(V_x^CM)`, m^2/s^2.
    pub var_mean: f64,
    pub var_sd: f64,
    /// Runs with a `D` ([`estimate_d`]).
    pub d_runs: usize,
    /// Mean over those runs of `D`, m^2/s, its standard deviation and standard error.
    pub d_mean: f64,
    pub d_sd: f64,
    pub d_se: f64,
    /// Mean of the runs' `tau`, s (over the Lorentzian ones).
    pub tau_mean: f64,
    /// Runs whose `D` is the plateau's ([`DMethod::Plateau`]).
    pub d_plateau_runs: usize,
    /// `D` of the fit of the realization-averaged spectrum, m^2/s, and its error (cross-check).
    pub d_of_mean_spectrum: f64,
    pub d_of_mean_spectrum_err: f64,
    /// `D / A^2`, s, and `sigma(ln)` of it.
    pub ratio: f64,
    pub ratio_ln_se: f64,
    /// Per run, in seed order: seed, `<V_x^CM>`, block error, `D` (`NaN` without a fit).
    pub run_seeds: Vec<u64>,
    pub run_drift: Vec<f64>,
    pub run_drift_se: Vec<f64>,
    pub run_d: Vec<f64>,
}

impl SizePoint {
    /// `sigma(ln D)` of the point's `D`.
    pub fn d_ln_se(&self) -> f64 {
        self.d_se / self.d_mean
    }

    /// A synthetic point (tests and what-if analyses): drift spread `drift_rms` with
    /// `sigma(ln A) = drift_ln_se`, `D = d` with `sigma(ln D) = d_ln_se`, ten runs; the ratio
    /// and its error follow from them as in [`size_point`], the other fields are `NaN` or empty.
    pub fn synthetic(
        modules: usize,
        gamma: f64,
        drift_rms: f64,
        drift_ln_se: f64,
        d: f64,
        d_ln_se: f64,
    ) -> SizePoint {
        let nan = f64::NAN;
        SizePoint {
            modules,
            gamma,
            runs: 10,
            grains: modules * MODULE_GRAINS,
            drift_mean: nan,
            drift_mean_se: nan,
            drift_abs_mean: nan,
            drift_abs_sd: nan,
            drift_ms: drift_rms * drift_rms,
            noise_ms: 0.0,
            drift_rms,
            drift_rms_ln_se: drift_ln_se,
            var_mean: nan,
            var_sd: nan,
            d_runs: 10,
            d_mean: d,
            d_sd: nan,
            d_se: d * d_ln_se,
            tau_mean: nan,
            d_plateau_runs: 0,
            d_of_mean_spectrum: nan,
            d_of_mean_spectrum_err: nan,
            ratio: d / (drift_rms * drift_rms),
            ratio_ln_se: (d_ln_se * d_ln_se + 4.0 * drift_ln_se * drift_ln_se).sqrt(),
            run_seeds: Vec::new(),
            run_drift: Vec::new(),
            run_drift_se: Vec::new(),
            run_d: Vec::new(),
        }
    }
}

/// `A^2`, `sigma(ln A)` of drifts `v` with block errors `se` (module doc); `(NaN, NaN)` when
/// empty or when `A^2 <= 0`.
pub fn drift_spread(v: &[f64], se: &[f64]) -> (f64, f64) {
    let n = v.len();
    if n == 0 || se.len() != n {
        return (f64::NAN, f64::NAN);
    }
    let ms = v.iter().map(|x| x * x).sum::<f64>() / n as f64;
    let noise = se.iter().map(|x| x * x).sum::<f64>() / n as f64;
    let a2 = ms - noise;
    if !(a2 > 0.0) {
        return (f64::NAN, f64::NAN);
    }
    let s: f64 = se.iter().map(|e| (a2 + e * e).powi(2)).sum();
    (a2, (2.0 * s).sqrt() / (2.0 * n as f64 * a2))
}

/// Combine the runs of one family (`random_n<N>`) and `Gamma` with their fits.
pub fn size_point(runs: &[&RunResult], fits: &[&RunFit]) -> SizePoint {
    let mut runs = runs.to_vec();
    runs.sort_by_key(|r| r.seed);
    let n = runs.len();
    let v: Vec<f64> = runs.iter().map(|r| r.vx_mean).collect();
    let se: Vec<f64> = runs.iter().map(|r| r.vx_se).collect();
    let abs: Vec<f64> = v.iter().map(|x| x.abs()).collect();
    let vars: Vec<f64> = runs.iter().map(|r| r.vx_var).collect();
    let (a2, a_ln_se) = drift_spread(&v, &se);
    let fit_of = |seed: u64| fits.iter().find(|f| f.seed == seed).and_then(|f| f.value());
    let run_d: Vec<f64> = runs
        .iter()
        .map(|r| fit_of(r.seed).map_or(f64::NAN, |f| f.0))
        .collect();
    let ok: Vec<(f64, f64, f64)> = runs.iter().filter_map(|r| fit_of(r.seed)).collect();
    let ds: Vec<f64> = ok.iter().map(|f| f.0).collect();
    let d_runs = ds.len();
    let (d_mean, d_sd, d_se) = if d_runs >= MIN_D_RUNS {
        let spread = stats::std_error(&ds);
        let pooled = ok.iter().map(|f| f.1 * f.1).sum::<f64>().sqrt() / d_runs as f64;
        (stats::mean(&ds), stats::std_dev(&ds), spread.max(pooled))
    } else {
        (f64::NAN, f64::NAN, f64::NAN)
    };
    let specs: Vec<&Spectrum> = runs.iter().filter_map(|r| r.spectrum.as_ref()).collect();
    let mean_fit = mean_spectrum(&specs)
        .map(|m| estimate_d(&m))
        .filter(|f| f.method.is_some());
    let ratio = d_mean / a2;
    let ratio_ln_se = ((d_se / d_mean).powi(2) + 4.0 * a_ln_se * a_ln_se).sqrt();
    SizePoint {
        modules: runs.first().and_then(|r| modules_of(&r.label)).unwrap_or(0),
        gamma: runs.first().map_or(f64::NAN, |r| r.gamma),
        runs: n,
        grains: runs.first().map_or(0, |r| r.grains),
        drift_mean: stats::mean(&v),
        drift_mean_se: if n > 1 {
            stats::std_error(&v)
        } else {
            f64::NAN
        },
        drift_abs_mean: stats::mean(&abs),
        drift_abs_sd: if n > 1 {
            stats::std_dev(&abs)
        } else {
            f64::NAN
        },
        drift_ms: v.iter().map(|x| x * x).sum::<f64>() / n.max(1) as f64,
        noise_ms: se.iter().map(|x| x * x).sum::<f64>() / n.max(1) as f64,
        drift_rms: a2.sqrt(),
        drift_rms_ln_se: a_ln_se,
        var_mean: stats::mean(&vars),
        var_sd: if n > 1 {
            stats::std_dev(&vars)
        } else {
            f64::NAN
        },
        d_runs,
        d_mean,
        d_sd,
        d_se,
        tau_mean: {
            let t: Vec<f64> = ok.iter().map(|f| f.2).filter(|t| t.is_finite()).collect();
            if t.is_empty() {
                f64::NAN
            } else {
                stats::mean(&t)
            }
        },
        d_plateau_runs: fits
            .iter()
            .filter(|f| f.d.method == Some(DMethod::Plateau))
            .count(),
        d_of_mean_spectrum: mean_fit.as_ref().map_or(f64::NAN, |f| f.d),
        d_of_mean_spectrum_err: mean_fit.as_ref().map_or(f64::NAN, |f| f.d_err),
        ratio,
        ratio_ln_se,
        run_seeds: runs.iter().map(|r| r.seed).collect(),
        run_drift: v,
        run_drift_se: se,
        run_d,
    }
}

/// Group the runs of the random families by `(N, Gamma)` and combine them, sorted by
/// `Gamma` then `N`.
pub fn size_points(results: &[RunResult], fits: &[RunFit]) -> Vec<SizePoint> {
    let mut keys: Vec<(usize, f64)> = results
        .iter()
        .filter_map(|r| modules_of(&r.label).map(|n| (n, r.gamma)))
        .collect();
    keys.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    keys.dedup();
    keys.iter()
        .map(|&(n, g)| {
            let runs: Vec<&RunResult> = results
                .iter()
                .filter(|r| modules_of(&r.label) == Some(n) && r.gamma == g)
                .collect();
            let f: Vec<&RunFit> = fits
                .iter()
                .filter(|f| f.modules == n && f.gamma == g)
                .collect();
            size_point(&runs, &f)
        })
        .collect()
}

// ---------------------------------------------------------------- power laws

/// Which quantity of a [`SizePoint`] an exponent is fitted to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// The noise-corrected drift spread `A` (the checks' drift).
    DriftRms,
    /// `<|V|>` (reported only).
    DriftAbs,
    /// `D`.
    D,
    /// `D / A^2`.
    Ratio,
}

/// `(y, sigma(ln y))` of a point for `q`.
pub fn value(p: &SizePoint, q: Quantity) -> (f64, f64) {
    match q {
        Quantity::DriftRms => (p.drift_rms, p.drift_rms_ln_se),
        Quantity::DriftAbs => (
            p.drift_abs_mean,
            p.drift_abs_sd / (p.runs as f64).sqrt() / p.drift_abs_mean,
        ),
        Quantity::D => (p.d_mean, p.d_ln_se()),
        Quantity::Ratio => (p.ratio, p.ratio_ln_se),
    }
}

/// The exponent of `q` against `N` over the points at `gamma`.
pub fn exponent(points: &[SizePoint], gamma: f64, q: Quantity) -> Option<PowerLaw> {
    let sel: Vec<&SizePoint> = points.iter().filter(|p| p.gamma == gamma).collect();
    let n: Vec<f64> = sel.iter().map(|p| p.modules as f64).collect();
    let (y, s): (Vec<f64>, Vec<f64>) = sel.iter().map(|p| value(p, q)).unzip();
    fit_power_law(&n, &y, &s, CONFIDENCE, MIN_FIT_POINTS)
}

// ---------------------------------------------------------------- checks

/// Verdict of an exponent that should equal `target` and differ from 0: reproduced if the
/// interval contains `target` and excludes 0 (lies on `target`'s side), not reproduced if it
/// excludes `target`, inconclusive if it contains both or there is no fit.
pub fn exponent_verdict(fit: Option<&PowerLaw>, target: f64) -> Verdict {
    match fit {
        None => Verdict::Inconclusive,
        Some(f) if !f.contains(target) => Verdict::NotReproduced,
        Some(f) if !f.contains(0.0) => Verdict::Reproduced,
        Some(_) => Verdict::Inconclusive,
    }
}

/// Verdict of an exponent that should be 0 ("flat"): not reproduced if the interval excludes
/// 0, reproduced if it contains 0 with a half-width at most [`FLAT_MAX_HALF_WIDTH`],
/// inconclusive otherwise or without a fit.
pub fn flat_verdict(fit: Option<&PowerLaw>) -> Verdict {
    match fit {
        None => Verdict::Inconclusive,
        Some(f) if !f.contains(0.0) => Verdict::NotReproduced,
        Some(f) if f.half_width() <= FLAT_MAX_HALF_WIDTH => Verdict::Reproduced,
        Some(_) => Verdict::Inconclusive,
    }
}

pub(crate) fn fit_details(
    points: &[SizePoint],
    gamma: f64,
    q: Quantity,
    fit: Option<&PowerLaw>,
) -> serde_json::Value {
    let rows: Vec<serde_json::Value> = points
        .iter()
        .filter(|p| p.gamma == gamma)
        .map(|p| {
            let (y, s) = value(p, q);
            json!({"modules": p.modules, "value": y, "ln_se": s, "runs": p.runs,
                "used": y > 0.0 && y.is_finite() && s > 0.0 && s.is_finite()})
        })
        .collect();
    json!({"gamma": gamma, "fit": fit, "points": rows})
}

pub(crate) fn gamma_tag(g: f64) -> String {
    format!("{g}").replace('.', "_")
}

/// Random packings: the exponent of the drift spread `A` against `N` at `gamma` is consistent
/// with `-1/2` and excludes 0 ([`exponent_verdict`]). Value: the exponent (`NaN` without a fit).
pub fn drift_exponent_check(points: &[SizePoint], gamma: f64) -> Check {
    let fit = exponent(points, gamma, Quantity::DriftRms);
    Check {
        name: format!("drift_exponent_gamma_{}", gamma_tag(gamma)),
        statement: "we observe a reduction of the drift as 1/sqrt(N) when the system size is scaled horizontally (random packings)".into(),
        criterion: format!(
            "Gamma = {gamma}: weighted fit of ln A against ln N, A = sqrt(mean V_i^2 - mean se_i^2) over the \
             realizations of each N (the spread of the signed drift; points with A^2 <= 0 left out, at least \
             {MIN_FIT_POINTS} points); {}% interval of the exponent: reproduced if it contains {DRIFT_EXPONENT} \
             and excludes 0, not_reproduced if it excludes {DRIFT_EXPONENT}, else inconclusive; value = exponent",
            CONFIDENCE * 100.0
        ),
        verdict: exponent_verdict(fit.as_ref(), DRIFT_EXPONENT),
        value: fit.map_or(f64::NAN, |f| f.exponent),
        details: fit_details(points, gamma, Quantity::DriftRms, fit.as_ref()),
    }
}

/// Random packings at `gamma > D_GAMMA_MIN`: the exponent of `D` against `N` is consistent with
/// `-1` and excludes 0. Value: the exponent.
pub fn d_exponent_check(points: &[SizePoint], gamma: f64) -> Check {
    let fit = exponent(points, gamma, Quantity::D);
    Check {
        name: format!("d_exponent_gamma_{}", gamma_tag(gamma)),
        statement: "For Gamma > 1 [the diffusivity D of the fast component] follows a scaling D ~ 1/N".into(),
        criterion: format!(
            "Gamma = {gamma}: weighted fit of ln D against ln N, D the mean over realizations of the runs' \
             D = 2 pi L(0) of a single Lorentzian fitted on [{FIT_F_MIN}, {FIT_F_MAX}] Hz (2 pi x the plateau \
             level when the fit leaves tau undetermined below 1/(2 pi {FIT_F_MAX} Hz); at least {MIN_D_RUNS} runs with a D per N, at least \
             {MIN_FIT_POINTS} N); {}% interval: reproduced if it \
             contains {D_EXPONENT} and excludes 0, not_reproduced if it excludes {D_EXPONENT}, else \
             inconclusive; value = exponent",
            CONFIDENCE * 100.0
        ),
        verdict: exponent_verdict(fit.as_ref(), D_EXPONENT),
        value: fit.map_or(f64::NAN, |f| f.exponent),
        details: fit_details(points, gamma, Quantity::D, fit.as_ref()),
    }
}

/// Random packings at `gamma > D_GAMMA_MIN`: `D/<V>^2 = D/A^2` is flat in `N`
/// ([`flat_verdict`]). Value: the exponent.
pub fn ratio_flat_check(points: &[SizePoint], gamma: f64) -> Check {
    let fit = exponent(points, gamma, Quantity::Ratio);
    Check {
        name: format!("ratio_flat_gamma_{}", gamma_tag(gamma)),
        statement: "In the former case [Gamma > 1] the quantity D/<Vx_cm>^2 ... is independent from N".into(),
        criterion: format!(
            "Gamma = {gamma}: weighted fit of ln(D/A^2) against ln N (sigma^2 = sigma^2(ln D) + 4 sigma^2(ln A)); \
             {}% interval of the exponent: not_reproduced if it excludes 0, reproduced if it contains 0 \
             with half-width <= {FLAT_MAX_HALF_WIDTH} (excluding -1 and +1), else inconclusive; value = exponent",
            CONFIDENCE * 100.0
        ),
        verdict: flat_verdict(fit.as_ref()),
        value: fit.map_or(f64::NAN, |f| f.exponent),
        details: fit_details(points, gamma, Quantity::Ratio, fit.as_ref()),
    }
}

/// The random-packing checks for the `Gamma` grid: the drift exponent at every `Gamma`, the
/// exponent of `D` and the flatness of `D/<V>^2` at every `Gamma > D_GAMMA_MIN`.
pub fn random_checks(points: &[SizePoint], gammas: &[f64]) -> Vec<Check> {
    let mut out: Vec<Check> = gammas
        .iter()
        .map(|&g| drift_exponent_check(points, g))
        .collect();
    for &g in gammas.iter().filter(|&&g| g > D_GAMMA_MIN) {
        out.push(d_exponent_check(points, g));
        out.push(ratio_flat_check(points, g));
    }
    out
}

// ---------------------------------------------------------------- block-length sensitivity

/// Block lengths, s, with which the drift's noise correction is recomputed beside the checks'
/// [`BLOCK`] ([`block_sensitivity`]): a run's block error `se_i` assumes that its blocks are
/// independent, so if the fluctuations of `V_x^CM` stay correlated over more than one block
/// the errors, and the noise `mean se_i^2` that `A` subtracts, come out too small. Fixed before
/// the merge of the full sweep; the checks keep [`BLOCK`].
pub const SENSITIVITY_BLOCKS: [f64; 3] = [BLOCK, 4.0, 10.0];

/// The drift exponent at one `Gamma` with the noise correction from blocks of `block` s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BlockSensitivity {
    pub gamma: f64,
    /// Nominal block length, s, and the blocks of the runs merged into one.
    pub block: f64,
    pub merged: usize,
    /// Median over the runs of (block error with these blocks) / (the run's own block error).
    pub median_se_ratio: f64,
    /// The exponent of `A` (`NaN` without a fit), its interval and the verdict the drift
    /// check would give with these errors.
    pub exponent: f64,
    pub ci_lo: f64,
    pub ci_hi: f64,
    pub points: usize,
    pub verdict: Verdict,
}

/// [`drift_exponent_check`] redone with every run's block error taken from its block
/// velocities merged to about `L` s ([`merged_block_se`]), for each `L` of
/// [`SENSITIVITY_BLOCKS`] and each `Gamma` of `gammas`. The first length is the checks' own
/// ([`BLOCK`], no merging), so its rows repeat the checks.
pub fn block_sensitivity(
    results: &[RunResult],
    fits: &[RunFit],
    gammas: &[f64],
) -> Vec<BlockSensitivity> {
    let mut out = Vec::new();
    for &len in &SENSITIVITY_BLOCKS {
        let merged_of = |r: &RunResult| ((len / r.block).round() as usize).max(1);
        let ratios: Vec<f64> = results
            .iter()
            .map(|r| crate::study::claims::run::blocking_ratio(&r.vx_blocks, merged_of(r)))
            .filter(|x| x.is_finite())
            .collect();
        let rebl: Vec<RunResult> = results
            .iter()
            .map(|r| {
                let mut r = r.clone();
                r.vx_se = merged_block_se(&r.vx_blocks, merged_of(&r));
                r
            })
            .collect();
        let pts = size_points(&rebl, fits);
        for &g in gammas {
            let fit = exponent(&pts, g, Quantity::DriftRms);
            out.push(BlockSensitivity {
                gamma: g,
                block: len,
                merged: results.first().map_or(0, merged_of),
                median_se_ratio: stats::median(&ratios),
                exponent: fit.as_ref().map_or(f64::NAN, |f| f.exponent),
                ci_lo: fit.as_ref().map_or(f64::NAN, |f| f.ci_lo),
                ci_hi: fit.as_ref().map_or(f64::NAN, |f| f.ci_hi),
                points: fit.as_ref().map_or(0, |f| f.points),
                verdict: exponent_verdict(fit.as_ref(), DRIFT_EXPONENT),
            });
        }
    }
    out
}

/// The README section of [`block_sensitivity`].
pub fn block_sensitivity_table(rows: &[BlockSensitivity]) -> String {
    let mut s = format!(
        "\n## Sensitivity of the drift checks to the block length\n\nA = sqrt(mean V_i^2 - mean se_i^2) subtracts \
         the runs' block errors se_i, which take the blocks as independent. Below, every run's se_i is recomputed \
         from its {BLOCK} s block velocities merged to longer blocks and the drift check redone (the first length \
         is the checks' own). The checks keep {BLOCK} s; a verdict that changes along a column depends on this choice.\n\n\
         | Gamma | block (s) | median se ratio | exponent of A | 95% interval | points | verdict |\n|---|---|---|---|---|---|---|\n"
    );
    for r in rows {
        s.push_str(&format!(
            "| {} | {} ({} merged) | {:.2} | {:.3} | [{:.3}, {:.3}] | {} | {} |\n",
            r.gamma,
            r.block,
            r.merged,
            r.median_se_ratio,
            r.exponent,
            r.ci_lo,
            r.ci_hi,
            r.points,
            r.verdict.as_str()
        ));
    }
    s
}
