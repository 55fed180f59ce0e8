//! Decision rules of `claim_fluidization` (paper Fig. 2a-b, section "Drifting disordered
//! packings"): random polydisperse quasi-2D packings, one pour seed per realization.
//!
//! Every threshold is a named constant here, fixed before any run.

use super::{Point, RunResult, NULL_FAIL_K, SIGNIFICANCE_K};
use crate::study::experiment::{Check, Verdict};
use serde_json::json;

/// "Low Gamma" where the packing keeps its structure: `Gamma <= COHERENT_GAMMA_MAX`.
pub const COHERENT_GAMMA_MAX: f64 = 1.0;
/// Coherence ([`super::GrainStats::coherence`], RMS deviation of the grains' displacements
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
    let timing = super::Timing {
        transient: 1.0,
        measure: 20.0,
        block: 1.0,
        sample: super::ordered::SAMPLE_SECONDS,
    };
    super::harness::Sizes {
        gammas: vec![0.5, 0.7, 1.0, 2.0, 4.0, 8.0, 12.0, 16.0],
        seeds: 3,
        timing,
        full_gammas: vec![
            0.5, 0.7, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 10.0, 12.0, 14.0, 16.0,
        ],
        full_seeds: 10,
        full_timing: super::Timing {
            measure: 40.0,
            ..timing
        },
    }
}

/// Fraction of the runs with `Gamma <= DRIFT_GAMMA_MAX` whose own drift is significant.
pub fn drifting_fraction(runs: &[RunResult]) -> f64 {
    let sel: Vec<&RunResult> = runs.iter().filter(|r| r.gamma <= DRIFT_GAMMA_MAX).collect();
    let sig = sel.iter().filter(|r| r.drifts()).count();
    sig as f64 / sel.len() as f64
}
