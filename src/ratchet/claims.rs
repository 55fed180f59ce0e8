//! Verdict logic of `claim_ratchet` (supplement, text around Fig. 4e), as pure functions of
//! the sweep rows so that tests can drive every outcome with synthetic data.
//!
//! All thresholds live in [`Criteria`] and were fixed before the sweep was first run:
//! - "no drift" at a point means `|v| <= v_tol + k_sigma * stderr`, "drift" means the
//!   opposite. `v_tol = 2e-3` is `1e-3` of the natural drift scale `f gamma F*/k = 2` (one
//!   slip of size `gamma F*/k` per driving period, caption values); `k_sigma = 3`.
//! - A statement "there is no drift in set S" is reproduced if at least 95 % of the points
//!   of S show no drift, not reproduced below 80 %, inconclusive in between (a 3-sigma test
//!   fails by chance in ~0.3 % of noisy points; chaos can add a few more).
//! - The slip threshold is the linear stick estimate [`Model::stick_threshold_amplitude`];
//!   "below the threshold" means `A_x <= 0.8 A_th` (margin for the kink of `K` and the
//!   start-up transient, which are neglected by the estimate).
//! - Reflection: `|v(eps, A) + v(-eps, A)| <= v_tol + k_sigma sqrt(se1^2 + se2^2)`, same
//!   95 % / 80 % rule over all `A` at `F* = 1`.
//! - Sign changes: the drift curve at fixed `eps`, `F* = 1`, `D = 0`, restricted to points
//!   with drift, changes sign at least twice as `A_x` grows (every `eps != 0`).
//! - Noise: relative L2 distance between the `D = 1e-3` and `D = 0` SNR curves over `A_x` at
//!   `F* = 1`, for each `eps != 0`: `<= 0.25` reproduced, `> 0.5` not reproduced.

use super::model::Model;
use super::observe::PointResult;
use super::params::ModelParams;
use crate::util::stats;
use crate::verdict::{Check, Verdict};
use serde::{Deserialize, Serialize};
use serde_json::json;

/// Decision thresholds (fixed before running the sweep).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Criteria {
    /// Absolute drift tolerance of "no drift".
    pub v_tol: f64,
    /// Number of standard errors allowed.
    pub k_sigma: f64,
    /// Pass fraction for "reproduced" in all-points statements.
    pub pass_fraction: f64,
    /// Below this pass fraction: "not reproduced".
    pub fail_fraction: f64,
    /// "Below threshold" means `A_x <= threshold_margin * A_th`.
    pub threshold_margin: f64,
    /// Minimum number of sign changes.
    pub min_sign_changes: usize,
    /// Relative L2 SNR distance for "reproduced".
    pub noise_pass_distance: f64,
    /// Relative L2 SNR distance above which "not reproduced".
    pub noise_fail_distance: f64,
    /// The `F*` of the caption (the curves of Fig. 4e).
    pub f_star_caption: f64,
    /// `F*` standing for "`F*` much larger than `A_x`".
    pub f_star_large: f64,
    /// The noise of Fig. 4e's noisy curve.
    pub noise_d: f64,
}

impl Default for Criteria {
    fn default() -> Self {
        Self {
            v_tol: 2e-3,
            k_sigma: 3.0,
            pass_fraction: 0.95,
            fail_fraction: 0.80,
            threshold_margin: 0.8,
            min_sign_changes: 2,
            noise_pass_distance: 0.25,
            noise_fail_distance: 0.5,
            f_star_caption: 1.0,
            f_star_large: 1000.0,
            noise_d: 1e-3,
        }
    }
}

fn se(r: &PointResult) -> f64 {
    if r.drift_stderr.is_finite() {
        r.drift_stderr
    } else {
        0.0
    }
}

impl Criteria {
    /// `|v| <= v_tol + k_sigma * stderr`.
    pub fn no_drift(&self, r: &PointResult) -> bool {
        r.drift.abs() <= self.v_tol + self.k_sigma * se(r)
    }

    fn fraction_verdict(&self, frac: f64) -> Verdict {
        Verdict::from_lower_bound(frac, self.pass_fraction, self.fail_fraction)
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + a.abs().max(b.abs()))
}

/// Number of sign changes of `v` along the (A-ordered) rows, counting only rows with drift.
pub fn sign_changes(c: &Criteria, rows: &[&PointResult]) -> usize {
    let signs: Vec<bool> = rows
        .iter()
        .filter(|r| !c.no_drift(r))
        .map(|r| r.drift > 0.0)
        .collect();
    signs.windows(2).filter(|w| w[0] != w[1]).count()
}

fn curve(rows: &[PointResult], eps: f64, d: f64, fs: f64) -> Vec<&PointResult> {
    let mut v: Vec<&PointResult> = rows
        .iter()
        .filter(|r| close(r.epsilon, eps) && close(r.noise_d, d) && close(r.f_star, fs))
        .collect();
    v.sort_by(|a, b| a.a_x.partial_cmp(&b.a_x).expect("finite A"));
    v
}

fn distinct(vals: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut v: Vec<f64> = Vec::new();
    for x in vals {
        if !v.iter().any(|&y| close(x, y)) {
            v.push(x);
        }
    }
    v.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
    v
}

/// All checks of the claim, in a fixed order. `base` supplies `k, gamma, f, M` for the
/// threshold estimate.
pub fn evaluate(c: &Criteria, base: &ModelParams, rows: &[PointResult]) -> Vec<Check> {
    let mut checks = Vec::new();
    let eps_all = distinct(rows.iter().map(|r| r.epsilon));
    let eps_nonzero: Vec<f64> = eps_all.iter().copied().filter(|e| *e != 0.0).collect();
    let ds = distinct(rows.iter().map(|r| r.noise_d));

    // 1. Threshold in A_x related to F*.
    {
        let mut below = 0usize;
        let mut below_ok = 0usize;
        let mut max_below = 0.0f64;
        let mut above_drift = 0usize;
        let mut thresholds = Vec::new();
        for &e in &eps_all {
            let m = Model::new(ModelParams {
                epsilon: e,
                f_star: c.f_star_caption,
                ..*base
            });
            let ath = m.stick_threshold_amplitude();
            thresholds.push(json!({"epsilon": e, "a_threshold": ath}));
            for r in rows
                .iter()
                .filter(|r| close(r.epsilon, e) && close(r.f_star, c.f_star_caption))
            {
                if r.a_x.abs() <= c.threshold_margin * ath {
                    below += 1;
                    if c.no_drift(r) {
                        below_ok += 1;
                    }
                    max_below = max_below.max(r.drift.abs());
                } else if r.a_x.abs() > ath && e != 0.0 && !c.no_drift(r) {
                    above_drift += 1;
                }
            }
        }
        let frac = if below > 0 {
            below_ok as f64 / below as f64
        } else {
            f64::NAN
        };
        let mut v = c.fraction_verdict(frac);
        if above_drift == 0 {
            v = Verdict::NotReproduced;
        }
        checks.push(Check {
            name: "threshold_no_drift_below".into(),
            statement: "After an amplitude threshold (related to F*) the system exhibits a net motion; below it there is no drift.".into(),
            criterion: format!(
                "F*={}: no drift (|v| <= {} + {} se) at >= {:.0}% of points with A_x <= {} A_th(eps) (A_th = linear stick estimate), and drift at >= 1 point with A_x > A_th, eps != 0",
                c.f_star_caption, c.v_tol, c.k_sigma, 100.0 * c.pass_fraction, c.threshold_margin
            ),
            verdict: v,
            value: frac,
            details: json!({"points_below": below, "no_drift_below": below_ok,
                "max_abs_drift_below": max_below, "points_above_with_drift": above_drift,
                "thresholds": thresholds}),
        });
    }

    // 2./3. F* = 0 and F* >> A_x.
    for (name, fs, statement) in [
        (
            "fstar_zero_no_drift",
            0.0,
            "In the limit F* = 0 (no stick-slip) there is no drift.",
        ),
        (
            "fstar_large_traps",
            c.f_star_large,
            "For F* >> A_x the system is always trapped with zero mean velocity.",
        ),
    ] {
        let sel: Vec<&PointResult> = rows.iter().filter(|r| close(r.f_star, fs)).collect();
        let trap = fs == c.f_star_large;
        let ok = sel
            .iter()
            .filter(|r| c.no_drift(r) && (!trap || r.slips == 0.0))
            .count();
        let frac = if sel.is_empty() {
            f64::NAN
        } else {
            ok as f64 / sel.len() as f64
        };
        let max_v = sel.iter().map(|r| r.drift.abs()).fold(0.0, f64::max);
        let max_slips = sel.iter().map(|r| r.slips).fold(0.0, f64::max);
        checks.push(Check {
            name: name.into(),
            statement: statement.into(),
            criterion: format!(
                "F*={fs}: fraction of points with no drift{} >= {} (reproduced), < {} (not reproduced)",
                if trap { " and zero slips after T0" } else { "" },
                c.pass_fraction, c.fail_fraction
            ),
            verdict: c.fraction_verdict(frac),
            value: frac,
            details: json!({"points": sel.len(), "passing": ok, "max_abs_drift": max_v,
                "max_slips_after_t0": max_slips}),
        });
    }

    // 4. eps = 0.
    {
        let sel: Vec<&PointResult> = rows.iter().filter(|r| r.epsilon == 0.0).collect();
        let ok = sel.iter().filter(|r| c.no_drift(r)).count();
        let frac = if sel.is_empty() {
            f64::NAN
        } else {
            ok as f64 / sel.len() as f64
        };
        let worst = sel
            .iter()
            .max_by(|a, b| a.drift.abs().partial_cmp(&b.drift.abs()).expect("finite"))
            .map(|r| json!({"a_x": r.a_x, "noise_d": r.noise_d, "f_star": r.f_star, "drift": r.drift, "drift_stderr": r.drift_stderr}));
        checks.push(Check {
            name: "eps_zero_no_drift".into(),
            statement: "For eps = 0 there is no mean drift, as for symmetric packings.".into(),
            criterion: format!(
                "eps=0, all A_x, D, F*: fraction with no drift >= {} (reproduced), < {} (not reproduced)",
                c.pass_fraction, c.fail_fraction
            ),
            verdict: c.fraction_verdict(frac),
            value: frac,
            details: json!({"points": sel.len(), "passing": ok, "worst": worst}),
        });
    }

    // 5. Reflection eps -> -eps.
    {
        let mut n = 0usize;
        let mut ok = 0usize;
        let mut max_z = 0.0f64;
        for &e in eps_nonzero.iter().filter(|e| **e > 0.0) {
            if !eps_all.iter().any(|x| close(*x, -e)) {
                continue;
            }
            for &d in &ds {
                let p = curve(rows, e, d, c.f_star_caption);
                let m = curve(rows, -e, d, c.f_star_caption);
                for (a, b) in p.iter().zip(&m) {
                    if !close(a.a_x, b.a_x) {
                        continue;
                    }
                    n += 1;
                    let s = (se(a).powi(2) + se(b).powi(2)).sqrt();
                    let dev = (a.drift + b.drift).abs();
                    if dev <= c.v_tol + c.k_sigma * s {
                        ok += 1;
                    }
                    max_z = max_z.max(dev);
                }
            }
        }
        let frac = if n > 0 {
            ok as f64 / n as f64
        } else {
            f64::NAN
        };
        checks.push(Check {
            name: "reflection_eps_minus_eps".into(),
            statement: "Reflection of the curves as eps -> -eps: v(-eps, A) = -v(eps, A).".into(),
            criterion: format!(
                "F*={}: fraction of (eps>0, A, D) with |v(eps)+v(-eps)| <= {} + {} sqrt(se1^2+se2^2) >= {} (reproduced), < {} (not)",
                c.f_star_caption, c.v_tol, c.k_sigma, c.pass_fraction, c.fail_fraction
            ),
            verdict: c.fraction_verdict(frac),
            value: frac,
            details: json!({"pairs": n, "passing": ok, "max_abs_sum": max_z}),
        });
    }

    // 6. Sign changes at fixed eps.
    {
        let mut counts = Vec::new();
        let mut det_counts = Vec::new();
        for &e in &eps_nonzero {
            for &d in &ds {
                let cv = curve(rows, e, d, c.f_star_caption);
                let n = sign_changes(c, &cv);
                counts.push(json!({"epsilon": e, "noise_d": d, "sign_changes": n}));
                if d == 0.0 {
                    det_counts.push(n);
                }
            }
        }
        let min = det_counts.iter().copied().min();
        let max = det_counts.iter().copied().max();
        let v = match (min, max) {
            (Some(mn), _) if mn >= c.min_sign_changes => Verdict::Reproduced,
            (_, Some(mx)) if mx < c.min_sign_changes => Verdict::NotReproduced,
            (None, _) => Verdict::Inconclusive,
            _ => Verdict::Inconclusive,
        };
        checks.push(Check {
            name: "sign_changes".into(),
            statement: "The drift changes sign as A_x changes at the same eps.".into(),
            criterion: format!(
                "F*={}, D=0: for every eps != 0 the drift (points with drift only) changes sign >= {} times over A_x (reproduced); no eps reaches it (not reproduced)",
                c.f_star_caption, c.min_sign_changes
            ),
            verdict: v,
            value: min.map_or(f64::NAN, |m| m as f64),
            details: json!({"counts": counts}),
        });
    }

    // 7. D = 1e-3 close to D = 0.
    {
        let mut dists = Vec::new();
        let mut worst = f64::NAN;
        for &e in &eps_nonzero {
            let c0 = curve(rows, e, 0.0, c.f_star_caption);
            let c1 = curve(rows, e, c.noise_d, c.f_star_caption);
            if c0.is_empty() || c0.len() != c1.len() {
                continue;
            }
            let s0: Vec<f64> = c0.iter().map(|r| r.snr).collect();
            let s1: Vec<f64> = c1.iter().map(|r| r.snr).collect();
            let v0: Vec<f64> = c0.iter().map(|r| r.drift).collect();
            let v1: Vec<f64> = c1.iter().map(|r| r.drift).collect();
            let d_snr = stats::relative_l2_distance(&s1, &s0);
            dists.push(json!({"epsilon": e, "snr_rel_l2": d_snr,
                "drift_rel_l2": stats::relative_l2_distance(&v1, &v0),
                "snr_pearson": stats::pearson(&s1, &s0),
                "drift_pearson": stats::pearson(&v1, &v0)}));
            if worst.is_nan() || d_snr > worst {
                worst = d_snr;
            }
        }
        checks.push(Check {
            name: "noise_close_to_deterministic".into(),
            statement: "For D = 1e-3 the typical shape of the SNR curve is close to the deterministic case.".into(),
            criterion: format!(
                "F*={}: max over eps != 0 of ||SNR_D - SNR_0|| / ||SNR_0|| (over A_x) <= {} (reproduced), > {} (not reproduced)",
                c.f_star_caption, c.noise_pass_distance, c.noise_fail_distance
            ),
            verdict: Verdict::from_upper_bound(worst, c.noise_pass_distance, c.noise_fail_distance),
            value: worst,
            details: json!({"per_epsilon": dists}),
        });
    }
    checks
}
