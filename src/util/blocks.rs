//! Block estimates of sampled series: the mean and its block error, and the error from blocks
//! merged `k` at a time.

use crate::util::stats;

/// Mean and block error of a sampled series cut into blocks of `block` samples (remainder
/// dropped); `NaN` error with fewer than two blocks.
pub fn block_mean(x: &[f32], block: usize) -> (f64, f64) {
    let b = block.max(1);
    let means: Vec<f64> = x
        .chunks_exact(b)
        .map(|c| c.iter().map(|v| *v as f64).sum::<f64>() / b as f64)
        .collect();
    if means.len() < 2 {
        return (stats::mean(&means), f64::NAN);
    }
    (stats::mean(&means), stats::std_error(&means))
}

/// The standard error of a run's drift from its block velocities merged `k` at a time
/// (`blocks` of equal length, so a merged block's velocity is the mean of its `k`; a trailing
/// part shorter than `k` is dropped, [`stats::block_means`]): `std / sqrt(m)` over the `m`
/// merged blocks, m/s. `k = 1` is the run's own block error. `NaN` for `k = 0` or fewer than
/// two merged blocks.
pub fn merged_block_se(blocks: &[f64], k: usize) -> f64 {
    stats::std_error(&stats::block_means(blocks, k))
}
