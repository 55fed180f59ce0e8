//! Observables of the ratchet model.
//!
//! - Drift velocity `v = (x_u(T) - x_u(T0)) / (T - T0)`. `T0` and `T` are whole driving
//!   periods (enforced by [`RunParams::validate`]) so a periodic oscillation adds nothing.
//! - `dx_u/dt` is sampled on the fixed grid `t_j = T0 + j h` as the finite difference
//!   `u_j = (x_u(t_{j+1}) - x_u(t_j)) / h` (`h = RunParams::sample_dt`, default `0.025 s`,
//!   i.e. 20 samples per driving period). The slips last milliseconds, so an instantaneous
//!   sample would almost always read zero; the finite difference over `h` is the velocity a
//!   camera sampling at `1/h` would measure. `mean(u) = v` exactly.
//! - `SNR = mean(u) / std(u)` with the population standard deviation of the `u_j` (pooled over
//!   realizations when `D > 0`); `SNR = 0` when `std(u) = 0` (no motion at all).
//! - Uncertainty of `v`: for one run, the standard error of block velocities over blocks of
//!   `RunParams::block_seconds` (default 10 s, 20 periods); for `D > 0`, the standard error
//!   over independent realizations.

use super::integrate::RunOutput;
use super::params::RunParams;
use crate::util::stats;
use serde::{Deserialize, Serialize};

/// Statistics of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunStats {
    /// Drift velocity `v`.
    pub drift: f64,
    /// Standard error of `v` from time blocks of `block_seconds` (`NaN` if < 2 blocks).
    pub drift_block_stderr: f64,
    /// `dx_u/dt` samples `u_j` after `T0`.
    pub u: Vec<f64>,
    /// Stick -> slip switches after `T0`.
    pub slips: u64,
}

/// Statistics of one run from its samples.
pub fn run_stats(out: &RunOutput, run: &RunParams) -> RunStats {
    let h = out.sample_dt;
    let j0 = (run.t_transient / h).round() as usize;
    let j1 = out.xu.len() - 1;
    let drift = (out.xu[j1] - out.xu[j0]) / ((j1 - j0) as f64 * h);
    let u: Vec<f64> = out.xu[j0..=j1]
        .windows(2)
        .map(|w| (w[1] - w[0]) / h)
        .collect();
    let block_len = (run.block_seconds / h).round() as usize;
    let blk = stats::block_average(&u, block_len);
    RunStats {
        drift,
        drift_block_stderr: blk.stderr,
        u,
        slips: out.slips_measured,
    }
}

/// `mean(u) / std(u)` (population std), `0` if `std(u) = 0` or there are no samples.
pub fn snr(u: &[f64]) -> f64 {
    if u.is_empty() {
        return 0.0;
    }
    let s = stats::std_dev_population(u);
    if s > 0.0 {
        stats::mean(u) / s
    } else {
        0.0
    }
}

/// One row of a sweep: a parameter point and its observables.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointResult {
    /// `epsilon`.
    pub epsilon: f64,
    /// `A_x`.
    pub a_x: f64,
    /// `D`.
    pub noise_d: f64,
    /// `F*`.
    pub f_star: f64,
    /// Drift velocity (mean over realizations when `D > 0`).
    pub drift: f64,
    /// Its standard error (see the module docs).
    pub drift_stderr: f64,
    /// Signal-to-noise ratio of `dx_u/dt`.
    pub snr: f64,
    /// Mean number of slips per run after `T0`.
    pub slips: f64,
    /// Number of runs behind the row.
    pub realizations: usize,
}

/// Combine the runs of one parameter point (in realization order). With several
/// realizations the drift is their mean and its standard error is the larger of the
/// ensemble standard error (`std(v_r)/sqrt(R)`) and the standard error of all time blocks of
/// all realizations pooled (`block_len` samples per block) — the conservative choice when few
/// realizations are available.
pub fn aggregate(point: (f64, f64, f64, f64), runs: &[RunStats], block_len: usize) -> PointResult {
    let (epsilon, a_x, noise_d, f_star) = point;
    let drifts: Vec<f64> = runs.iter().map(|r| r.drift).collect();
    let (drift, drift_stderr) = if runs.len() >= 2 {
        let e = stats::Estimate::from_samples(&drifts);
        let blocks: Vec<f64> = runs
            .iter()
            .flat_map(|r| stats::block_means(&r.u, block_len))
            .collect();
        let pooled = stats::std_error(&blocks);
        (
            e.mean,
            e.stderr.max(if pooled.is_nan() { 0.0 } else { pooled }),
        )
    } else {
        (drifts[0], runs[0].drift_block_stderr)
    };
    let pooled: Vec<f64> = runs.iter().flat_map(|r| r.u.iter().copied()).collect();
    PointResult {
        epsilon,
        a_x,
        noise_d,
        f_star,
        drift,
        drift_stderr,
        snr: snr(&pooled),
        slips: runs.iter().map(|r| r.slips as f64).sum::<f64>() / runs.len() as f64,
        realizations: runs.len(),
    }
}
