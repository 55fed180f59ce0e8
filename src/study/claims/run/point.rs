//! How runs combine: the [`Point`] of one family at one `Gamma` (over whole windows or over
//! the intact parts of ordered runs' windows) and the blocking check of a run's error.

use super::RunResult;
use crate::study::claims::rules::{MIN_INTACT_RUNS, MIN_INTACT_SECONDS, SIGNIFICANCE_K};
use crate::util::stats;
use serde::{Deserialize, Serialize};

/// The runs of one family at one `Gamma`, combined.
///
/// `se = max(se_spread, se_blocks)`: `se_spread = std(run means) / sqrt(n)` is the error of
/// the mean over independent realizations; `se_blocks = sqrt(sum se_i^2) / n` pools the runs'
/// block errors. With five realizations the spread alone is a noisy estimate of the error, and
/// block errors alone miss realization-to-realization differences, so the larger of the two is
/// used (fixed before any run).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Point {
    pub label: String,
    pub gamma: f64,
    /// Number of runs.
    pub n: usize,
    /// Mean over runs of `<V_x^CM>`, m/s.
    pub mean: f64,
    /// Its standard error, m/s (see the type's documentation).
    pub se: f64,
    pub se_spread: f64,
    pub se_blocks: f64,
    /// Standard deviation over runs of `<V_x^CM>`, m/s.
    pub spread: f64,
    /// Mean over runs of `sigma^2(V_x^CM)`, m^2/s^2.
    pub var_mean: f64,
    /// Standard deviation over runs of `sigma^2(V_x^CM)`.
    pub var_spread: f64,
    /// The runs' `<V_x^CM>`, in seed order.
    pub run_means: Vec<f64>,
    /// The runs' block errors.
    pub run_se: Vec<f64>,
    /// Runs whose own drift is significant (`|mean| > SIGNIFICANCE_K * block se`).
    pub runs_significant: usize,
    /// Of those, the ones drifting towards +x.
    pub runs_significant_positive: usize,
}

impl Point {
    /// Combine runs (all of one family and `Gamma`).
    pub fn from_runs(runs: &[&RunResult]) -> Point {
        let means: Vec<f64> = runs.iter().map(|r| r.vx_mean).collect();
        let ses: Vec<f64> = runs.iter().map(|r| r.vx_se).collect();
        let vars: Vec<f64> = runs.iter().map(|r| r.vx_var).collect();
        Point::from_estimates(
            &runs.first().map(|r| r.label.clone()).unwrap_or_default(),
            runs.first().map(|r| r.gamma).unwrap_or(f64::NAN),
            means,
            ses,
            vars,
        )
    }

    /// Combine per-run estimates `means +- ses` (and the runs' `sigma^2(V_x^CM)`, `vars`) of one
    /// family at one `Gamma` (see the type's documentation for `se`).
    pub fn from_estimates(
        label: &str,
        gamma: f64,
        means: Vec<f64>,
        ses: Vec<f64>,
        vars: Vec<f64>,
    ) -> Point {
        let n = means.len();
        let se_spread = if n > 1 {
            stats::std_error(&means)
        } else {
            f64::NAN
        };
        let se_blocks = ses.iter().map(|s| s * s).sum::<f64>().sqrt() / n.max(1) as f64;
        let se = if se_spread.is_nan() {
            se_blocks
        } else {
            se_spread.max(se_blocks)
        };
        let drifts = |m: f64, e: f64| m.abs() / e > SIGNIFICANCE_K;
        Point {
            label: label.to_string(),
            gamma,
            n,
            mean: stats::mean(&means),
            se,
            se_spread,
            se_blocks,
            spread: if n > 1 {
                stats::std_dev(&means)
            } else {
                f64::NAN
            },
            var_mean: stats::mean(&vars),
            var_spread: if n > 1 {
                stats::std_dev(&vars)
            } else {
                f64::NAN
            },
            runs_significant: means
                .iter()
                .zip(&ses)
                .filter(|(m, e)| drifts(**m, **e))
                .count(),
            runs_significant_positive: means
                .iter()
                .zip(&ses)
                .filter(|(m, e)| drifts(**m, **e) && **m > 0.0)
                .count(),
            run_means: means,
            run_se: ses,
        }
    }

    /// A synthetic point (tests and what-if analyses): `mean +- se` from `n` runs.
    pub fn synthetic(label: &str, gamma: f64, mean: f64, se: f64) -> Point {
        Point {
            label: label.to_string(),
            gamma,
            n: 5,
            mean,
            se,
            se_spread: se,
            se_blocks: se,
            spread: se * 5f64.sqrt(),
            var_mean: f64::NAN,
            var_spread: f64::NAN,
            run_means: Vec::new(),
            run_se: Vec::new(),
            runs_significant: 0,
            runs_significant_positive: 0,
        }
    }

    /// `|mean| / se` (infinite when `se == 0` and `mean != 0`).
    pub fn z(&self) -> f64 {
        if self.mean == 0.0 {
            0.0
        } else {
            self.mean.abs() / self.se
        }
    }

    /// `|mean| > SIGNIFICANCE_K * se`.
    pub fn significant(&self) -> bool {
        self.z() > SIGNIFICANCE_K
    }
}

/// Group results by `(label, gamma)` in order of first appearance and combine each group.
pub fn points(results: &[RunResult]) -> Vec<Point> {
    let mut order: Vec<(String, u64)> = Vec::new();
    let mut groups: std::collections::HashMap<(String, u64), Vec<&RunResult>> =
        std::collections::HashMap::new();
    for r in results {
        let k = (r.label.clone(), r.gamma.to_bits());
        if !groups.contains_key(&k) {
            order.push(k.clone());
        }
        groups.entry(k).or_default().push(r);
    }
    order.iter().map(|k| Point::from_runs(&groups[k])).collect()
}

/// The run's drift over the intact part of its window, `(mean, se)`, when it counts (the
/// structure probe ran, the structure held for [`MIN_INTACT_SECONDS`] and gave a block error).
pub fn intact_estimate(r: &RunResult) -> Option<(f64, f64)> {
    let s = r.structure.as_ref()?;
    let d = &s.intact;
    (d.intact_time >= MIN_INTACT_SECONDS - 1e-9 && d.vx_se.is_finite() && d.vx_mean.is_finite())
        .then_some((d.vx_mean, d.vx_se))
}

/// The point of one family at one `Gamma` over the intact parts of its runs' windows: the runs
/// with an [`intact_estimate`] combined like [`Point::from_runs`]; `None` with fewer than
/// [`MIN_INTACT_RUNS`] such runs (the structure the family names does not hold there, so the
/// point cannot test a claim about it).
pub fn intact_point(runs: &[&RunResult]) -> Option<Point> {
    let est: Vec<(f64, f64, f64)> = runs
        .iter()
        .filter_map(|r| intact_estimate(r).map(|(m, e)| (m, e, r.vx_var)))
        .collect();
    if est.len() < MIN_INTACT_RUNS {
        return None;
    }
    let first = runs.first()?;
    Some(Point::from_estimates(
        &first.label,
        first.gamma,
        est.iter().map(|e| e.0).collect(),
        est.iter().map(|e| e.1).collect(),
        est.iter().map(|e| e.2).collect(),
    ))
}

/// [`intact_point`] of every family and `Gamma` that has one, in order of first appearance.
pub fn intact_points(results: &[RunResult]) -> Vec<Point> {
    points(results)
        .iter()
        .filter_map(|p| {
            let runs: Vec<&RunResult> = results
                .iter()
                .filter(|r| r.label == p.label && r.gamma.to_bits() == p.gamma.to_bits())
                .collect();
            intact_point(&runs)
        })
        .collect()
}

/// The point of `label` at `gamma`, if any.
pub fn find<'a>(points: &'a [Point], label: &str, gamma: f64) -> Option<&'a Point> {
    points
        .iter()
        .find(|p| p.label == label && p.gamma.to_bits() == gamma.to_bits())
}

/// Blocking check of a run's error: the standard error from blocks `k` times longer (block
/// velocities averaged `k` at a time, remainder dropped) over the standard error from the
/// blocks as run. About 1 when the blocks outlast the velocity's correlation time; clearly
/// above 1 when they do not, and the block error then understates the uncertainty. `NaN` with
/// fewer than `2 k` blocks.
pub fn blocking_ratio(blocks: &[f64], k: usize) -> f64 {
    if k == 0 || blocks.len() < 2 * k {
        return f64::NAN;
    }
    let coarse: Vec<f64> = blocks.chunks_exact(k).map(stats::mean).collect();
    stats::std_error(&coarse) / stats::std_error(blocks)
}

/// Median over runs of [`blocking_ratio`] with `k = 4` (runs with too few blocks skipped),
/// per `Gamma`, for the summaries.
pub fn blocking_by_gamma(results: &[RunResult]) -> Vec<(f64, f64)> {
    let mut gs: Vec<f64> = results.iter().map(|r| r.gamma).collect();
    gs.sort_by(f64::total_cmp);
    gs.dedup();
    gs.into_iter()
        .map(|g| {
            let r: Vec<f64> = results
                .iter()
                .filter(|r| r.gamma == g)
                .map(|r| blocking_ratio(&r.vx_blocks, 4))
                .filter(|x| x.is_finite())
                .collect();
            (
                g,
                if r.is_empty() {
                    f64::NAN
                } else {
                    stats::median(&r)
                },
            )
        })
        .collect()
}
