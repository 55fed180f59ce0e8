//! Weighted power-law fits `y = a n^b` on log-log axes with a confidence interval of the
//! exponent (the size effects of `claim_scaling`, and any other scaling law).

use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, Normal, StudentsT};

/// A fitted power law `y = a N^b` ([`fit_power_law`] for the method).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PowerLaw {
    /// Exponent `b`.
    pub exponent: f64,
    /// Its standard error (after the `chi^2` scaling when applied).
    pub exponent_se: f64,
    /// The confidence interval of `b`.
    pub ci_lo: f64,
    pub ci_hi: f64,
    /// Prefactor `a` (`y` at `N = 1`).
    pub prefactor: f64,
    /// `chi^2` of the weighted fit and its degrees of freedom (`points - 2`).
    pub chi2: f64,
    pub dof: usize,
    /// Whether the variance was scaled by `chi^2/dof` (and Student's t used).
    pub scaled: bool,
    /// The quantile used for the interval.
    pub quantile: f64,
    /// Points fitted.
    pub points: usize,
}

impl PowerLaw {
    /// Whether `b0` lies in the interval.
    pub fn contains(&self, b0: f64) -> bool {
        self.ci_lo <= b0 && b0 <= self.ci_hi
    }

    /// Half-width of the interval.
    pub fn half_width(&self) -> f64 {
        0.5 * (self.ci_hi - self.ci_lo)
    }
}

/// Weighted least squares of `ln y` on `ln n` with `sigma(ln y) = ln_se` (weights
/// `1/sigma^2`), points with a non-finite or non-positive `y` or `ln_se` left out; `None` with
/// fewer than `min_points` points (at least 3: the interval needs a degree of freedom) or a
/// single `n`. If `chi^2/dof > 1` the slope's variance is multiplied by it and the interval at
/// `confidence` uses Student's t with `dof = points - 2`, otherwise the normal quantile (the
/// per-point errors are then taken as known).
pub fn fit_power_law(
    n: &[f64],
    y: &[f64],
    ln_se: &[f64],
    confidence: f64,
    min_points: usize,
) -> Option<PowerLaw> {
    let pts: Vec<(f64, f64, f64)> = n
        .iter()
        .zip(y)
        .zip(ln_se)
        .filter(|((&n, &y), &s)| n > 0.0 && y > 0.0 && y.is_finite() && s > 0.0 && s.is_finite())
        .map(|((&n, &y), &s)| (n.ln(), y.ln(), 1.0 / (s * s)))
        .collect();
    if pts.len() < min_points.max(3) {
        return None;
    }
    let (mut sw, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for &(x, yv, w) in &pts {
        sw += w;
        sx += w * x;
        sy += w * yv;
        sxx += w * x * x;
        sxy += w * x * yv;
    }
    let det = sw * sxx - sx * sx;
    if !(det > 1e-12 * sw * sxx) {
        return None;
    }
    let b = (sw * sxy - sx * sy) / det;
    let a = (sxx * sy - sx * sxy) / det;
    let chi2: f64 = pts
        .iter()
        .map(|&(x, yv, w)| w * (yv - a - b * x).powi(2))
        .sum();
    let dof = pts.len() - 2;
    let mut var_b = sw / det;
    let scaled = chi2 / dof as f64 > 1.0;
    let p = 0.5 * (1.0 + confidence);
    let quantile = if scaled {
        var_b *= chi2 / dof as f64;
        StudentsT::new(0.0, 1.0, dof as f64).ok()?.inverse_cdf(p)
    } else {
        Normal::new(0.0, 1.0).ok()?.inverse_cdf(p)
    };
    let se = var_b.sqrt();
    Some(PowerLaw {
        exponent: b,
        exponent_se: se,
        ci_lo: b - quantile * se,
        ci_hi: b + quantile * se,
        prefactor: a.exp(),
        chi2,
        dof,
        scaled,
        quantile,
        points: pts.len(),
    })
}
