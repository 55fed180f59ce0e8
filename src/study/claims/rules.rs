//! The shared decision cores of the DEM claims: plain functions of numbers (and of the
//! observation layer's records), every threshold a named constant fixed before any run. A
//! claim decides its statements with these and its own constants; the cores are tested on
//! synthetic inputs (`tests/`), so that each reaches all three verdicts.
//!
//! * **Significance**: a drift or an excess is significant beyond [`SIGNIFICANCE_K`] standard
//!   errors; a null check fails outright only beyond [`NULL_FAIL_K`]; per-run estimates
//!   combine with [`combine`].
//! * **Wilson**: `k` of `n` runs agree ([`wilson`], [`decide_binomial`]).
//! * **Persistence** of single-grain rotations ([`persistent`], [`persistent_fraction`],
//!   [`decide_persistence`]).
//! * **Co-variation** of two smoothed series against circularly shifted surrogates
//!   ([`analyse`], [`decide_covariation`]).
//! * **Intact gating** of ordered runs on the structure probe's record
//!   ([`INTACT_WINDOW_FRACTION`], [`MIN_INTACT_SECONDS`], [`MIN_INTACT_RUNS`]).

use crate::observe::rotation::RotationRecord;
use crate::util::stats;
use crate::verdict::Verdict;

// ---------------------------------------------------------------- significance

/// A result is *significant* when `|mean| > SIGNIFICANCE_K * se` and *consistent with zero*
/// when `|mean| <= SIGNIFICANCE_K * se` (the "3 standard errors").
pub const SIGNIFICANCE_K: f64 = 3.0;

/// A null check (no drift expected) fails outright only beyond this many standard errors;
/// between [`SIGNIFICANCE_K`] and this it is inconclusive.
pub const NULL_FAIL_K: f64 = 5.0;

/// Mean and standard error of per-run values `(value, se)`: over two or more runs
/// `se = max(std / sqrt(n), sqrt(sum se_i^2) / n)` (as [`super::run::Point`]), over one run its own
/// error. `(NaN, NaN)` for none.
pub fn combine(values: &[(f64, f64)]) -> (f64, f64) {
    let v: Vec<f64> = values.iter().map(|x| x.0).collect();
    let n = v.len();
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let pooled = values.iter().map(|x| x.1 * x.1).sum::<f64>().sqrt() / n as f64;
    let se = if n >= 2 {
        let s = stats::std_error(&v);
        if pooled.is_finite() {
            s.max(pooled)
        } else {
            s
        }
    } else {
        pooled
    };
    (stats::mean(&v), se)
}

// ---------------------------------------------------------------- Wilson

/// The Wilson score interval's `z` (about 95 %).
pub const WILSON_Z: f64 = 2.0;

/// Binomial checks: reproduced when the fraction is at least this and its Wilson interval lies
/// above one half; not reproduced when the interval lies below it. The paper states "the
/// drift occurs towards lower friction" without exceptions; 0.8 allows one run in five.
pub const FRACTION_PASS: f64 = 0.8;

/// Wilson score interval of `k` successes in `n` trials at `z` standard errors; `(0, 1)` for
/// `n = 0`.
pub fn wilson(k: usize, n: usize, z: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let nf = n as f64;
    let p = k as f64 / nf;
    let z2 = z * z;
    let den = 1.0 + z2 / nf;
    let centre = (p + z2 / (2.0 * nf)) / den;
    let half = z * (p * (1.0 - p) / nf + z2 / (4.0 * nf * nf)).sqrt() / den;
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// The core of the binomial checks: `k` of `n` agree. Reproduced when `k / n >=
/// FRACTION_PASS` and the Wilson interval ([`WILSON_Z`]) lies above one half; not reproduced
/// when the interval lies below [`FRACTION_PASS`]; otherwise (or `n = 0`) inconclusive.
/// Returns the verdict, the fraction and the interval.
pub fn decide_binomial(k: usize, n: usize) -> (Verdict, f64, (f64, f64)) {
    let ci = wilson(k, n, WILSON_Z);
    if n == 0 {
        return (Verdict::Inconclusive, f64::NAN, ci);
    }
    let p = k as f64 / n as f64;
    let v = if p >= FRACTION_PASS && ci.0 > 0.5 {
        Verdict::Reproduced
    } else if ci.1 < FRACTION_PASS {
        Verdict::NotReproduced
    } else {
        Verdict::Inconclusive
    };
    (v, p, ci)
}

// ---------------------------------------------------------------- persistence

/// A grain is persistent when `|Omega| > PERSIST_K se` (the project's 3 standard errors).
pub const PERSIST_K: f64 = SIGNIFICANCE_K;

/// ... and `|Omega| >=` this, rad/s: below, a grain turns less than 6 degrees in 10 s, not an
/// evident rotation on the paper's theta panels whatever its block error.
pub const MIN_PERSISTENT_RATE: f64 = 0.01;

/// A family is persistent ("almost all the grains") when its median persistent fraction is at
/// least this.
pub const PERSISTENT_FRACTION: f64 = 0.5;

/// A family is not persistent ("no evident long memory") when its median persistent fraction
/// is at most this; between the two thresholds, inconclusive.
pub const NOT_PERSISTENT_FRACTION: f64 = 0.2;

/// Whether a grain whose rate about an axis is `rate +- se` (rad/s) is persistent.
pub fn persistent(rate: f64, se: f64) -> bool {
    rate.is_finite() && rate.abs() >= MIN_PERSISTENT_RATE && rate.abs() > PERSIST_K * se
}

/// Per grain `(Omega, se)` about `axis` of a record.
pub fn rates(rec: &RotationRecord, axis: usize) -> Vec<(f64, f64)> {
    (0..rec.grains())
        .map(|k| {
            let r = rec.rate(k, axis);
            (r.rate, r.se)
        })
        .collect()
}

/// Persistent fraction of a set of grain rates.
pub fn persistent_fraction(rates: &[(f64, f64)]) -> f64 {
    if rates.is_empty() {
        return f64::NAN;
    }
    rates.iter().filter(|(r, s)| persistent(*r, *s)).count() as f64 / rates.len() as f64
}

/// The verdict on "persistent" from the runs' persistent fractions (`expect_persistent`:
/// the claim is that the family is persistent; otherwise that it is not): the median fraction
/// against [`PERSISTENT_FRACTION`] and [`NOT_PERSISTENT_FRACTION`]. Returns the verdict and the
/// median.
pub fn decide_persistence(fractions: &[f64], expect_persistent: bool) -> (Verdict, f64) {
    let f: Vec<f64> = fractions
        .iter()
        .cloned()
        .filter(|x| x.is_finite())
        .collect();
    if f.is_empty() {
        return (Verdict::Inconclusive, f64::NAN);
    }
    let m = stats::median(&f);
    let yes = m >= PERSISTENT_FRACTION;
    let no = m <= NOT_PERSISTENT_FRACTION;
    let v = match (expect_persistent, yes, no) {
        (true, true, _) | (false, _, true) => Verdict::Reproduced,
        (true, _, true) | (false, true, _) => Verdict::NotReproduced,
        _ => Verdict::Inconclusive,
    };
    (v, m)
}

// ---------------------------------------------------------------- co-variation

/// `Z` and `V^CM` are sampled every this many steps (the claims' sampling of `V_x^CM`).
pub const COVARIATION_SAMPLE_STEPS: u64 = 100;

/// Width of the centred running mean, s.
pub const SMOOTH_SECONDS: f64 = 0.5;

/// Lag of the changes, s (one smoothing width: consecutive changes barely overlap).
pub const LAG_SECONDS: f64 = SMOOTH_SECONDS;

/// Step of the surrogates' circular shifts, s (two smoothing widths).
pub const SURROGATE_SHIFT_SECONDS: f64 = 1.0;

/// The co-variation's smallest excess over the surrogate that counts as "change together".
pub const MIN_EXCESS: f64 = 0.1;

/// The largest changes of `V`: this top fraction of `|dV|`.
pub const TOP_FRACTION: f64 = 0.1;

/// Centred running mean of width `w` samples (odd widths centre exactly; the ends, where the
/// window does not fit, are dropped): `x.len() - w + 1` values.
pub fn running_mean(x: &[f64], w: usize) -> Vec<f64> {
    let w = w.max(1);
    if x.len() < w {
        return Vec::new();
    }
    let mut out = Vec::with_capacity(x.len() - w + 1);
    let mut s: f64 = x[..w].iter().sum();
    out.push(s / w as f64);
    for k in w..x.len() {
        s += x[k] - x[k - w];
        out.push(s / w as f64);
    }
    out
}

/// Changes over non-overlapping lags of `lag` samples: `x[k + lag] - x[k]`, `k = 0, lag, ...`.
pub fn changes(x: &[f64], lag: usize) -> Vec<f64> {
    let lag = lag.max(1);
    (0..)
        .map(|j| j * lag)
        .take_while(|k| k + lag < x.len())
        .map(|k| x[k + lag] - x[k])
        .collect()
}

/// The co-variation `pearson(|dZ|, |dV|)` of two raw series (smoothed over `w` samples, changes
/// over `lag` samples); `NaN` with fewer than three changes.
pub fn covariation(z: &[f64], v: &[f64], w: usize, lag: usize) -> f64 {
    let dz: Vec<f64> = changes(&running_mean(z, w), lag)
        .iter()
        .map(|x| x.abs())
        .collect();
    let dv: Vec<f64> = changes(&running_mean(v, w), lag)
        .iter()
        .map(|x| x.abs())
        .collect();
    let n = dz.len().min(dv.len());
    if n < 3 {
        return f64::NAN;
    }
    stats::pearson(&dz[..n], &dv[..n])
}

/// One run's co-variation against its surrogates.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Covariation {
    /// `C` of the run.
    pub c: f64,
    /// Mean over the surrogates.
    pub surrogate_mean: f64,
    /// Standard deviation over the surrogates.
    pub surrogate_sd: f64,
    /// Surrogates.
    pub surrogates: usize,
    /// `C - surrogate_mean`.
    pub excess: f64,
    /// Median `|dZ| / <Z>` over the top [`TOP_FRACTION`] of `|dV|`.
    pub small_change: f64,
    /// Relative standard deviation of the smoothed `Z` over the window.
    pub z_relative_sd: f64,
}

/// [`Covariation`] of raw series sampled every `dt` seconds (constants of the module).
pub fn analyse(z: &[f64], v: &[f64], dt: f64) -> Covariation {
    let w = ((SMOOTH_SECONDS / dt).round() as usize).max(1);
    let lag = ((LAG_SECONDS / dt).round() as usize).max(1);
    let shift = ((SURROGATE_SHIFT_SECONDS / dt).round() as usize).max(1);
    let n = z.len().min(v.len());
    let c = covariation(&z[..n], &v[..n], w, lag);
    let mut cs = Vec::new();
    let mut s = shift;
    while s + shift <= n {
        let vs: Vec<f64> = (0..n).map(|i| v[(i + s) % n]).collect();
        let x = covariation(&z[..n], &vs, w, lag);
        if x.is_finite() {
            cs.push(x);
        }
        s += shift;
    }
    let (m, sd) = if cs.len() >= 2 {
        (stats::mean(&cs), stats::std_dev(&cs))
    } else {
        (f64::NAN, f64::NAN)
    };
    let zs = running_mean(&z[..n], w);
    let zmean = stats::mean(&zs);
    let dz = changes(&zs, lag);
    let dv = changes(&running_mean(&v[..n], w), lag);
    let k = dz.len().min(dv.len());
    let mut idx: Vec<usize> = (0..k).collect();
    idx.sort_by(|a, b| dv[*b].abs().total_cmp(&dv[*a].abs()));
    let top = ((k as f64 * TOP_FRACTION).ceil() as usize).clamp(1, k.max(1));
    let rel: Vec<f64> = idx
        .iter()
        .take(top.min(k))
        .map(|&i| dz[i].abs() / zmean)
        .collect();
    Covariation {
        c,
        surrogate_mean: m,
        surrogate_sd: sd,
        surrogates: cs.len(),
        excess: c - m,
        small_change: if rel.is_empty() {
            f64::NAN
        } else {
            stats::median(&rel)
        },
        z_relative_sd: if zs.len() >= 2 {
            stats::std_dev(&zs) / zmean
        } else {
            f64::NAN
        },
    }
}

/// The co-variation check's core on the runs' `(excess, surrogate sd)`: combined over runs
/// (`se = max(spread / sqrt(n), pooled)`). Reproduced when `e > SIGNIFICANCE_K se` and `e >
/// MIN_EXCESS`; not reproduced when `e + SIGNIFICANCE_K se < MIN_EXCESS`; otherwise, or without
/// runs, inconclusive.
pub fn decide_covariation(runs: &[(f64, f64)]) -> (Verdict, f64, f64) {
    let ok: Vec<(f64, f64)> = runs
        .iter()
        .cloned()
        .filter(|(e, s)| e.is_finite() && s.is_finite())
        .collect();
    let (e, se) = combine(&ok);
    if ok.is_empty() || !e.is_finite() || !se.is_finite() {
        return (Verdict::Inconclusive, e, se);
    }
    let k = SIGNIFICANCE_K;
    let v = if e > k * se && e > MIN_EXCESS {
        Verdict::Reproduced
    } else if e + k * se < MIN_EXCESS {
        Verdict::NotReproduced
    } else {
        Verdict::Inconclusive
    };
    (v, e, se)
}

// ---------------------------------------------------------------- intact gating

/// An ordered run's analysed window counts as *intact* when the structure probe finds the
/// layout intact over at least this fraction of it (the example rule of the structure issue).
pub const INTACT_WINDOW_FRACTION: f64 = 0.8;

/// A run's drift over the intact part of its window counts when the structure held for at
/// least this long inside the window, s (two of the 1 s blocks, the fewest that give a block
/// error).
pub const MIN_INTACT_SECONDS: f64 = 2.0;

/// A point over intact parts needs at least this many runs whose structure held for
/// [`MIN_INTACT_SECONDS`] (with five seeds: more than half).
pub const MIN_INTACT_RUNS: usize = 3;
