//! Statistics shared by every experiment: mean, standard deviation, standard error, block
//! averaging with an explicit block length, an ordinary least-squares line fit, the median, and
//! Student's t for the significance of a mean over few realizations. This is the crate's one
//! statistics module: the median and Student's t come from `statrs` (outside the hot path),
//! the sums are written out here so that their order, and hence their bits, is fixed.
//!
//! Conventions (all functions):
//! - `std` is the *sample* standard deviation (divisor `n - 1`); it is `NaN` for `n < 2`.
//! - Sums are accumulated left to right in slice order, so results are deterministic.
//! - Empty input gives `NaN` (never a panic), so a caller can detect "no data".

/// Arithmetic mean `sum(x) / n`; `NaN` for an empty slice.
pub fn mean(x: &[f64]) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    x.iter().sum::<f64>() / x.len() as f64
}

/// Unbiased sample variance `sum((x - mean)^2) / (n - 1)` (two-pass); `NaN` for `n < 2`.
pub fn variance(x: &[f64]) -> f64 {
    if x.len() < 2 {
        return f64::NAN;
    }
    let m = mean(x);
    x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (x.len() - 1) as f64
}

/// Sample standard deviation `sqrt(variance)`; `NaN` for `n < 2`.
pub fn std_dev(x: &[f64]) -> f64 {
    variance(x).sqrt()
}

/// Population standard deviation (divisor `n`); `NaN` for an empty slice, `0` for one value.
/// Use it for the spread of a *time series* (e.g. a signal-to-noise ratio), not for errors.
pub fn std_dev_population(x: &[f64]) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    let m = mean(x);
    (x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / x.len() as f64).sqrt()
}

/// Standard error of the mean of independent samples, `std / sqrt(n)`; `NaN` for `n < 2`.
pub fn std_error(x: &[f64]) -> f64 {
    std_dev(x) / (x.len() as f64).sqrt()
}

/// Mean with its standard error, for reporting `value ± error`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Estimate {
    /// Point estimate.
    pub mean: f64,
    /// One-sigma standard error of `mean` (`NaN` when it cannot be estimated).
    pub stderr: f64,
    /// Number of (effectively) independent samples behind the estimate.
    pub n: usize,
}

impl Estimate {
    /// Mean and standard error of independent samples.
    pub fn from_samples(x: &[f64]) -> Self {
        Self {
            mean: mean(x),
            stderr: std_error(x),
            n: x.len(),
        }
    }

    /// `true` if `|mean - target| <= k * stderr + tol` (a `NaN` stderr counts as zero).
    pub fn consistent_with(&self, target: f64, k: f64, tol: f64) -> bool {
        let se = if self.stderr.is_nan() {
            0.0
        } else {
            self.stderr
        };
        (self.mean - target).abs() <= k * se + tol
    }
}

/// Block averaging of a correlated time series with a *stated* block length.
///
/// The series is cut into `floor(n / block_len)` consecutive non-overlapping blocks of
/// `block_len` samples (a trailing remainder is dropped); the block means are treated as
/// independent samples. Returns the mean of the block means and their standard error
/// `std(block means) / sqrt(n_blocks)`. `NaN` stderr if fewer than two blocks fit.
/// The block length must exceed the correlation time for the error to be honest; callers
/// state the length they use in their reports.
pub fn block_average(x: &[f64], block_len: usize) -> Estimate {
    let blocks = block_means(x, block_len);
    Estimate::from_samples(&blocks)
}

/// The block means used by [`block_average`] (empty if `block_len == 0` or too few samples).
pub fn block_means(x: &[f64], block_len: usize) -> Vec<f64> {
    if block_len == 0 {
        return Vec::new();
    }
    x.chunks_exact(block_len).map(mean).collect()
}

/// Result of an ordinary least-squares fit `y = intercept + slope * x`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LinearFit {
    /// Fitted slope.
    pub slope: f64,
    /// Fitted intercept.
    pub intercept: f64,
    /// Standard error of the slope (from the residual variance, `n - 2` dof).
    pub slope_stderr: f64,
    /// Standard error of the intercept.
    pub intercept_stderr: f64,
    /// Coefficient of determination `R^2` (`NaN` when `y` has zero variance).
    pub r_squared: f64,
    /// Number of points.
    pub n: usize,
}

/// Ordinary least-squares line through `(x_i, y_i)`. `None` if the lengths differ, there are
/// fewer than two points, or all `x` are equal. Standard errors are `NaN` for two points.
pub fn linear_fit(x: &[f64], y: &[f64]) -> Option<LinearFit> {
    let n = x.len();
    if n != y.len() || n < 2 {
        return None;
    }
    let mx = mean(x);
    let my = mean(y);
    let mut sxx = 0.0;
    let mut sxy = 0.0;
    let mut syy = 0.0;
    for (a, b) in x.iter().zip(y) {
        sxx += (a - mx) * (a - mx);
        sxy += (a - mx) * (b - my);
        syy += (b - my) * (b - my);
    }
    if sxx == 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let ssr: f64 = x
        .iter()
        .zip(y)
        .map(|(a, b)| {
            let r = b - (intercept + slope * a);
            r * r
        })
        .sum();
    let (slope_stderr, intercept_stderr) = if n > 2 {
        let s2 = ssr / (n - 2) as f64;
        (
            (s2 / sxx).sqrt(),
            (s2 * (1.0 / n as f64 + mx * mx / sxx)).sqrt(),
        )
    } else {
        (f64::NAN, f64::NAN)
    };
    let r_squared = if syy > 0.0 { 1.0 - ssr / syy } else { f64::NAN };
    Some(LinearFit {
        slope,
        intercept,
        slope_stderr,
        intercept_stderr,
        r_squared,
        n,
    })
}

/// Median of a slice (average of the two middle values for even length, `statrs`'s
/// definition); `NaN` if empty or if any value is `NaN`.
pub fn median(x: &[f64]) -> f64 {
    use statrs::statistics::{Data, Median};
    if x.is_empty() || x.iter().any(|v| v.is_nan()) {
        return f64::NAN;
    }
    Data::new(x.to_vec()).median()
}

/// Two-sided critical value of Student's t with `dof` degrees of freedom: the `t` with
/// `P(|T| <= t) = confidence`. With `n` realizations, a mean is significant at that confidence
/// when `|mean| / se > student_t_critical(confidence, n - 1)` (e.g. 2.776 for 95 % and five
/// realizations, against 1.960 for many). `NaN` unless `0 < confidence < 1` and `dof > 0`.
pub fn student_t_critical(confidence: f64, dof: f64) -> f64 {
    use statrs::distribution::{ContinuousCDF, StudentsT};
    if !(confidence > 0.0 && confidence < 1.0) {
        return f64::NAN;
    }
    match StudentsT::new(0.0, 1.0, dof) {
        Ok(t) => t.inverse_cdf(0.5 + 0.5 * confidence),
        Err(_) => f64::NAN,
    }
}

/// Two-sided p-value of `|T| >= |t|` for Student's t with `dof` degrees of freedom, e.g. of
/// `t = mean / se` against a zero mean; `NaN` if `t` is `NaN` or `dof <= 0`.
pub fn student_t_p_value(t: f64, dof: f64) -> f64 {
    use statrs::distribution::{ContinuousCDF, StudentsT};
    if t.is_nan() {
        return f64::NAN;
    }
    match StudentsT::new(0.0, 1.0, dof) {
        Ok(d) => 2.0 * d.sf(t.abs()),
        Err(_) => f64::NAN,
    }
}

/// Relative L2 distance `||a - b||_2 / ||b||_2` between two equally long series
/// (`NaN` if lengths differ or `||b|| = 0`).
pub fn relative_l2_distance(a: &[f64], b: &[f64]) -> f64 {
    if a.len() != b.len() {
        return f64::NAN;
    }
    let num: f64 = a.iter().zip(b).map(|(p, q)| (p - q) * (p - q)).sum();
    let den: f64 = b.iter().map(|q| q * q).sum();
    if den == 0.0 {
        f64::NAN
    } else {
        (num / den).sqrt()
    }
}

/// Pearson correlation coefficient of two equally long series (`NaN` if undefined).
pub fn pearson(a: &[f64], b: &[f64]) -> f64 {
    if a.len() != b.len() || a.len() < 2 {
        return f64::NAN;
    }
    let ma = mean(a);
    let mb = mean(b);
    let mut sab = 0.0;
    let mut saa = 0.0;
    let mut sbb = 0.0;
    for (p, q) in a.iter().zip(b) {
        sab += (p - ma) * (q - mb);
        saa += (p - ma) * (p - ma);
        sbb += (q - mb) * (q - mb);
    }
    sab / (saa * sbb).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn basic_moments() {
        let x = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(mean(&x), 2.5);
        assert!((variance(&x) - 5.0 / 3.0).abs() < 1e-15);
        assert!((std_error(&x) - (5.0f64 / 3.0 / 4.0).sqrt()).abs() < 1e-15);
        assert!(mean(&[]).is_nan());
        assert!(std_dev(&[1.0]).is_nan());
        assert_eq!(std_dev_population(&[2.0, 4.0]), 1.0);
    }

    #[test]
    fn blocks_drop_remainder() {
        let x = [1.0, 1.0, 3.0, 3.0, 100.0];
        let b = block_means(&x, 2);
        assert_eq!(b, vec![1.0, 3.0]);
        let e = block_average(&x, 2);
        assert_eq!(e.mean, 2.0);
        assert_eq!(e.n, 2);
        assert!((e.stderr - 1.0).abs() < 1e-15);
    }

    #[test]
    fn exact_line() {
        let x = [0.0, 1.0, 2.0, 3.0];
        let y = [1.0, 3.0, 5.0, 7.0];
        let f = linear_fit(&x, &y).unwrap();
        assert!((f.slope - 2.0).abs() < 1e-14);
        assert!((f.intercept - 1.0).abs() < 1e-14);
        assert!(f.slope_stderr < 1e-12);
        assert!((f.r_squared - 1.0).abs() < 1e-14);
        assert!(linear_fit(&[1.0, 1.0], &[0.0, 1.0]).is_none());
    }

    #[test]
    fn median_and_distances() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert_eq!(median(&[7.0]), 7.0);
        assert!(median(&[]).is_nan());
        assert!(median(&[1.0, f64::NAN, 2.0]).is_nan());
        // the middle pair is averaged as 0.5 (a + b), bit for bit
        let (a, b) = (0.1f64, 0.7f64);
        assert_eq!(
            median(&[b, 9.0, a, -3.0]).to_bits(),
            (0.5 * (a + b)).to_bits()
        );
        assert_eq!(relative_l2_distance(&[1.0, 1.0], &[1.0, 1.0]), 0.0);
        assert!((pearson(&[1.0, 2.0, 3.0], &[2.0, 4.0, 6.0]) - 1.0).abs() < 1e-15);
    }

    #[test]
    fn student_t_against_tables() {
        // two-sided 95 %: 12.706 (1 dof), 2.776 (4 dof), 1.960 in the normal limit
        assert!((student_t_critical(0.95, 1.0) - 12.7062).abs() < 1e-3);
        assert!((student_t_critical(0.95, 4.0) - 2.7764).abs() < 1e-3);
        assert!((student_t_critical(0.95, 1e6) - 1.95997).abs() < 1e-3);
        assert!(student_t_critical(1.0, 4.0).is_nan());
        assert!(student_t_critical(0.95, 0.0).is_nan());
        let p = student_t_p_value(2.7764, 4.0);
        assert!((p - 0.05).abs() < 1e-4, "{p}");
        assert!((student_t_p_value(-2.7764, 4.0) - p).abs() < 1e-15);
        assert!(student_t_p_value(f64::NAN, 4.0).is_nan());
    }
}
