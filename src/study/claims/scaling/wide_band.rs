//! `D` in the wide band and the `Gamma < 1` minimum of `D` at large `N` (RULES_V2 4.9,
//! `d_minimum_gamma_0_7`): the paper's "while for Gamma < 1 it seems to reach a minimum at
//! large N" (supplement, Fig. "SystemSize").
//!
//! # The band (fixed by the sampling, before the wide-band `D` was ever computed)
//!
//! The stored spectra are of the interval means of `V_x^CM` over `Delta` =
//! [`super::super::run::SAMPLE_SECONDS`] = 1.35 ms, whose response is
//! `R(f) = sinc^2(pi f Delta)` (`sinc x = sin x / x`). The band is `[FIT_F_MIN, F_WIDE]` with
//! `F_WIDE = 1 / (WIDE_BAND_DIVISOR Delta)` = 185 Hz (half the Nyquist frequency): above it
//! the first alias comes from at least `3 F_WIDE`, where a Lorentzian's `f^-2` tail and the
//! response (`R = 0.09` at 555 Hz against 0.81 at 185 Hz) leave the aliased power below about
//! 2 % of the measured power at the band's edge. The known response is divided out of every
//! bin at its mean frequency ([`corrected`]) before the fit; multiples of
//! [`super::MASK_FREQ`] = 50 Hz stay masked +- 5 Hz. A run's `D` in this band follows
//! [`super::estimate_d`]'s rule with the band's own plateau test
//! ([`super::estimate_d_in`]); a point's `D` is the mean over its runs with a `D` (at least
//! [`super::MIN_D_RUNS`]), error `max(std/sqrt(n), sqrt(sum d_err^2)/n)` as
//! [`super::size_point`]'s.
//!
//! # The rule
//!
//! Weighted power-law fit of `D` against `N` over the sizes `N >= N_LARGE` = 8 (the grid's
//! sizes at or above the geometric middle of its range, `sqrt(24) ~ 4.9`), 95 % interval
//! ([`crate::util::fit::fit_power_law`], [`super::CONFIDENCE`]): reproduced when the interval
//! excludes `-1` and reaches 0 or above (`D` no longer decreases at large `N`: a minimum or a
//! floor); not reproduced when it lies below 0 (`D` still decreases at the largest sizes);
//! otherwise inconclusive. The exponent over all `N` and the default band's `D` (0.1-40 Hz)
//! are shown beside as candidates, not used.

use super::*;

/// `F_WIDE = 1 / (WIDE_BAND_DIVISOR * Delta)`: half the Nyquist frequency `1/(2 Delta)`.
pub const WIDE_BAND_DIVISOR: f64 = 4.0;
/// Smallest `N` of the large-size fit: the grid's sizes at or above `sqrt(1 * 24) ~ 4.9`.
pub const N_LARGE: usize = 8;
/// The `Gamma` of the check (the paper's "Gamma < 1": the grid's 0.7).
pub const D_MINIMUM_GAMMA: f64 = 0.7;

/// The upper edge of the wide band for sampling interval `delta`, Hz.
pub fn f_wide(delta: f64) -> f64 {
    1.0 / (WIDE_BAND_DIVISOR * delta)
}

/// The response `sinc^2(pi f Delta)` of the mean over an interval `delta` at frequency `f`.
pub fn interval_mean_response(f: f64, delta: f64) -> f64 {
    let x = std::f64::consts::PI * f * delta;
    if x.abs() < 1e-12 {
        1.0
    } else {
        (x.sin() / x).powi(2)
    }
}

/// `spec` with the interval mean's response divided out of every bin at its mean frequency
/// (relative variances unchanged: the correction is a known factor per bin).
pub fn corrected(spec: &Spectrum) -> Spectrum {
    let mut s = spec.clone();
    for (p, &f) in s.psd.iter_mut().zip(&spec.freq) {
        *p /= interval_mean_response(f, spec.dt);
    }
    s
}

/// The fit options of the wide band for sampling interval `delta` (the default band's, with
/// `f_max = F_WIDE`).
pub fn wide_options(delta: f64) -> FitOptions {
    FitOptions {
        f_max: Some(f_wide(delta)),
        ..fit_options()
    }
}

/// A run's `D` in the wide band (response divided out).
pub fn wide_d(spec: &Spectrum) -> RunD {
    estimate_d_in(&corrected(spec), &wide_options(spec.dt))
}

/// One size's `D` at [`D_MINIMUM_GAMMA`] in one band.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BandPoint {
    pub modules: usize,
    /// Runs of the point, and those with a `D` (and of them by the plateau).
    pub runs: usize,
    pub d_runs: usize,
    pub plateau_runs: usize,
    /// Mean `D` (m^2/s), its standard error and `sigma(ln D)`; `NaN` below `MIN_D_RUNS`.
    pub d: f64,
    pub d_se: f64,
    pub d_ln_se: f64,
}

/// The points of the random runs at `gamma`, each run's `D` by `rule`, sorted by `N`.
pub fn band_points(
    results: &[RunResult],
    gamma: f64,
    rule: impl Fn(&Spectrum) -> RunD,
) -> Vec<BandPoint> {
    let mut by_n: std::collections::BTreeMap<usize, Vec<RunD>> = Default::default();
    for r in results.iter().filter(|r| r.gamma == gamma) {
        if let (Some(n), Some(s)) = (modules_of(&r.label), r.spectrum.as_ref()) {
            by_n.entry(n).or_default().push(rule(s));
        }
    }
    by_n.into_iter()
        .map(|(n, ds)| {
            let ok: Vec<&RunD> = ds.iter().filter(|d| d.method.is_some()).collect();
            let vals: Vec<f64> = ok.iter().map(|d| d.d).collect();
            let (d, d_se) = if ok.len() >= MIN_D_RUNS {
                let pooled =
                    ok.iter().map(|d| d.d_err * d.d_err).sum::<f64>().sqrt() / ok.len() as f64;
                (stats::mean(&vals), stats::std_error(&vals).max(pooled))
            } else {
                (f64::NAN, f64::NAN)
            };
            BandPoint {
                modules: n,
                runs: ds.len(),
                d_runs: ok.len(),
                plateau_runs: ok
                    .iter()
                    .filter(|d| d.method == Some(DMethod::Plateau))
                    .count(),
                d,
                d_se,
                d_ln_se: d_se / d,
            }
        })
        .collect()
}

/// The power law of `D` against `N` over the points with `N >= n_min`.
pub fn band_exponent(points: &[BandPoint], n_min: usize) -> Option<PowerLaw> {
    let sel: Vec<&BandPoint> = points.iter().filter(|p| p.modules >= n_min).collect();
    let n: Vec<f64> = sel.iter().map(|p| p.modules as f64).collect();
    let y: Vec<f64> = sel.iter().map(|p| p.d).collect();
    let s: Vec<f64> = sel.iter().map(|p| p.d_ln_se).collect();
    fit_power_law(&n, &y, &s, CONFIDENCE, MIN_FIT_POINTS)
}

/// The rule of the module doc on the large-`N` exponent's interval.
pub fn d_minimum_verdict(fit: Option<&PowerLaw>) -> Verdict {
    match fit {
        None => Verdict::Inconclusive,
        Some(f) if f.ci_hi < 0.0 => Verdict::NotReproduced,
        Some(f) if f.ci_lo > D_EXPONENT => Verdict::Reproduced,
        Some(_) => Verdict::Inconclusive,
    }
}

/// Everything `d_minimum_gamma_0_7` shows: the wide band's points and fits (the rule's on
/// `N >= N_LARGE`, the candidate over all `N`) and the default band's large-`N` fit beside.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DMinimum {
    pub gamma: f64,
    pub band_hz: [f64; 2],
    pub points: Vec<BandPoint>,
    pub large: Option<PowerLaw>,
    pub all_sizes: Option<PowerLaw>,
    pub default_band_points: Vec<BandPoint>,
    pub default_band_large: Option<PowerLaw>,
    pub verdict: Verdict,
}

/// `d_minimum_gamma_0_7` on `results` (the random runs; others are ignored).
pub fn d_minimum(results: &[RunResult]) -> DMinimum {
    let points = band_points(results, D_MINIMUM_GAMMA, wide_d);
    let dflt = band_points(results, D_MINIMUM_GAMMA, estimate_d);
    let large = band_exponent(&points, N_LARGE);
    let dt = results
        .iter()
        .find_map(|r| r.spectrum.as_ref().map(|s| s.dt))
        .unwrap_or(super::super::run::SAMPLE_SECONDS);
    DMinimum {
        gamma: D_MINIMUM_GAMMA,
        band_hz: [FIT_F_MIN, f_wide(dt)],
        all_sizes: band_exponent(&points, 1),
        default_band_large: band_exponent(&dflt, N_LARGE),
        default_band_points: dflt,
        verdict: d_minimum_verdict(large.as_ref()),
        large,
        points,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law(lo: f64, hi: f64) -> PowerLaw {
        PowerLaw {
            exponent: 0.5 * (lo + hi),
            exponent_se: 0.25 * (hi - lo),
            ci_lo: lo,
            ci_hi: hi,
            prefactor: 1.0,
            chi2: 1.0,
            dof: 1,
            scaled: false,
            quantile: 1.96,
            points: 3,
        }
    }

    #[test]
    fn the_rule_reaches_every_verdict() {
        assert_eq!(
            d_minimum_verdict(Some(&law(-0.6, 0.2))),
            Verdict::Reproduced
        );
        assert_eq!(
            d_minimum_verdict(Some(&law(-1.4, -0.2))),
            Verdict::NotReproduced
        );
        assert_eq!(
            d_minimum_verdict(Some(&law(-0.8, -0.1))),
            Verdict::NotReproduced
        );
        assert_eq!(
            d_minimum_verdict(Some(&law(-1.3, 0.4))),
            Verdict::Inconclusive
        );
        assert_eq!(d_minimum_verdict(None), Verdict::Inconclusive);
    }

    #[test]
    fn the_band_and_response_follow_the_sampling() {
        let d = 1.35e-3;
        assert!((f_wide(d) - 185.185).abs() < 0.01);
        assert!((interval_mean_response(f_wide(d), d) - 0.8106).abs() < 1e-3);
        assert!((interval_mean_response(3.0 * f_wide(d), d) - 0.0901).abs() < 1e-3);
        assert_eq!(interval_mean_response(0.0, d), 1.0);
    }
}
