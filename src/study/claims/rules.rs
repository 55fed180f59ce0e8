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
/// evident rotation on the paper's theta panels whatever its block error. The same reason as
/// [`DRIFT_FLOOR_RADII`]: over the shortest measured window of a rotation claim (10 s) a grain
/// turning at 0.01 rad/s turns 0.1 rad, so a mark on its rim moves 0.1 R, the tenth of a radius
/// a tracking camera resolves (version 2 keeps it).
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
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Covariation {
    /// `C` of the run.
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub c: f64,
    /// Mean over the surrogates.
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub surrogate_mean: f64,
    /// Standard deviation over the surrogates.
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub surrogate_sd: f64,
    /// Surrogates.
    pub surrogates: usize,
    /// `C - surrogate_mean`.
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub excess: f64,
    /// Median `|dZ| / <Z>` over the top [`TOP_FRACTION`] of `|dV|`.
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub small_change: f64,
    /// Relative standard deviation of the smoothed `Z` over the window.
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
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

// ================================================================ rules version 2
//
// The shared cores of the version 2 rules (issue 29; report/RULES_V2.md section 2). Version
// 1's cores above stay as they are: every claim keeps its v1 verdict beside the v2 one.

/// A centre-of-mass drift is *visible* only when its displacement over the measured window is
/// at least this many smallest radii (0.15 mm for the random packings, R_min = 1.5 mm; 0.2 mm
/// for the ordered ones, the 3D cells and the cylinder, R = 2 mm). Reason: that is the smallest
/// net displacement a camera tracking the centre of mass could tell from the vibration in one
/// window (sub-pixel tracking resolves about a tenth of a grain radius), and it is about six
/// times the plate's own amplitude at Gamma 1, f = 100 Hz (A = g Gamma / (2 pi f)^2 = 25 um).
/// The regimes map (`study::regimes`) uses the same 0.1 R_min over the window.
pub const DRIFT_FLOOR_RADII: f64 = 0.1;

/// The floor velocity `v_f = DRIFT_FLOOR_RADII r_min / window` (m/s) of a drift measured over
/// `window` seconds with smallest radius `r_min` (m). The window is the one the estimate is made
/// over: the measured window, the intact time of an ordered run's intact part, the mean of a
/// point's runs' windows.
pub fn drift_floor(r_min: f64, window: f64) -> f64 {
    DRIFT_FLOOR_RADII * r_min / window
}

/// The state of a drift measurement (RULES_V2 2.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DriftState {
    /// `|m| > 3 se` and `|m| >= v_f`: significant and visible.
    Drifts,
    /// `|m| + 3 se < v_f`, or `|m| <= 3 se` with `3 se < v_f`: a visible drift is excluded.
    Still,
    /// Otherwise: too noisy to exclude a visible drift, or significant but straddling the floor.
    Undetermined,
}

impl DriftState {
    /// `drifts`, `still`, `undetermined`.
    pub fn as_str(self) -> &'static str {
        match self {
            DriftState::Drifts => "drifts",
            DriftState::Still => "still",
            DriftState::Undetermined => "undetermined",
        }
    }
}

/// The state of a drift `m +- se` against the floor velocity `v_f` (all in the same units).
/// Non-finite inputs are undetermined.
pub fn drift_state(m: f64, se: f64, v_f: f64) -> DriftState {
    if !(m.is_finite() && se.is_finite() && v_f.is_finite()) || se < 0.0 {
        return DriftState::Undetermined;
    }
    let k = SIGNIFICANCE_K;
    if m.abs() > k * se && m.abs() >= v_f {
        DriftState::Drifts
    } else if m.abs() + k * se < v_f || (m.abs() <= k * se && k * se < v_f) {
        DriftState::Still
    } else {
        DriftState::Undetermined
    }
}

/// The state of a drift whose window is known only to lie in `[t_lo, t_hi]` (e.g. an ordered
/// point's intact time, between [`MIN_INTACT_SECONDS`] and the measured window, when the runs'
/// intact times are not stored): the state of [`drift_state`] when it is the same at both
/// ends, otherwise undetermined. Exact, because each state is monotone in the floor: `drifts`
/// holds for floors up to `|m|`, `still` for floors above a bound, so equal states at both ends
/// hold on the whole interval.
pub fn drift_state_bounded(m: f64, se: f64, r_min: f64, t_lo: f64, t_hi: f64) -> DriftState {
    let a = drift_state(m, se, drift_floor(r_min, t_lo));
    let b = drift_state(m, se, drift_floor(r_min, t_hi));
    if a == b {
        a
    } else {
        DriftState::Undetermined
    }
}

/// The chi-square of two independent components at which a two-component drift is
/// significant: the 2-dof tail probability of 3 standard errors (`claim_cubic`'s `DRIFT_CHI2`).
pub const DRIFT_CHI2_2D: f64 = 11.829;

/// The state of a two-component drift `(vx +- sx, vy +- sy)` against the floor `v_f`
/// (RULES_V2 2.2): `drifts` when `chi2 > DRIFT_CHI2_2D` and the speed `>= v_f`; `still` when
/// the largest speed in the 3-se box is below `v_f`, or `chi2 <= DRIFT_CHI2_2D` with
/// `3 sqrt(sx^2 + sy^2) < v_f`; otherwise undetermined.
pub fn drift_state_xy(vx: f64, sx: f64, vy: f64, sy: f64, v_f: f64) -> DriftState {
    if ![vx, sx, vy, sy, v_f].iter().all(|x| x.is_finite()) || sx <= 0.0 || sy <= 0.0 {
        return DriftState::Undetermined;
    }
    let k = SIGNIFICANCE_K;
    let chi2 = (vx / sx).powi(2) + (vy / sy).powi(2);
    let speed = vx.hypot(vy);
    if chi2 > DRIFT_CHI2_2D && speed >= v_f {
        DriftState::Drifts
    } else if (vx.abs() + k * sx).hypot(vy.abs() + k * sy) < v_f
        || (chi2 <= DRIFT_CHI2_2D && k * sx.hypot(sy) < v_f)
    {
        DriftState::Still
    } else {
        DriftState::Undetermined
    }
}

/// The floor of the cylinder's collective rotation `Omega_c` (rad/s) over `window` s: the drift
/// floor at the grains' RMS distance from the axis, `R_c / sqrt(2)` (the RMS radius of a disc of
/// radius `R_c`): `Omega_f = DRIFT_FLOOR_RADII r_min sqrt(2) / (R_c window)`.
pub fn rotation_floor(r_min: f64, r_c: f64, window: f64) -> f64 {
    DRIFT_FLOOR_RADII * r_min * std::f64::consts::SQRT_2 / (r_c * window)
}

/// A v2 decision: the verdict, its headline value, its margins against the bars and, when
/// inconclusive, the reason.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Decision {
    /// The verdict.
    pub verdict: Verdict,
    /// The headline number (`None`: nothing to show).
    pub value: Option<f64>,
    /// The margins (a JSON object), `null` when nothing was decided.
    pub margin: serde_json::Value,
    /// Why it is inconclusive (also set for a decided check when a note applies).
    pub reason: Option<String>,
}

impl Decision {
    /// An inconclusive decision with `reason`.
    pub fn inconclusive(reason: &str) -> Decision {
        Decision {
            verdict: Verdict::Inconclusive,
            value: None,
            margin: serde_json::Value::Null,
            reason: Some(reason.to_string()),
        }
    }
}

/// Every combined estimate (a point, a combined fraction or excess, a median of per-run
/// fractions) needs at least this many runs; fewer is inconclusive ("too few runs"). Reason:
/// [`combine`]'s spread term needs two runs and is a poor error estimate with two; 3 is the
/// project's rule for a point over intact parts ([`MIN_INTACT_RUNS`]).
pub const MIN_POINT_RUNS: usize = 3;

/// The mirror rule (a layout's distribution or profile against its z-mirror partner; claim_rotations'
/// senses, claim_mirror's plate profiles, RULES_V2 4.3 and 4.6): reproduced when
/// `D_m <= MIRROR_PASS_RATIO D_i` (the mirror maps one layout onto the other at most half as far
/// as the identity does).
pub const MIRROR_PASS_RATIO: f64 = 0.5;

/// The mirror rule is informative only when `D_a > MIRROR_NOISE_FACTOR D_0` (the layouts'
/// distributions are asymmetric beyond the seed-to-seed noise; a symmetric one is its own
/// mirror image and cannot tell the mirror from the identity); otherwise inconclusive.
pub const MIRROR_NOISE_FACTOR: f64 = 2.0;

/// A measurement `(mean, se, floor)` of a unit (a point or a run) of a null rule.
pub type NullUnit = (f64, f64, f64);

/// The null rule (RULES_V2 2.3) over units that should not drift: reproduced when every unit
/// is `still` (at least one unit); not reproduced when some unit has `|m| > NULL_FAIL_K se` and
/// `|m| >= v_f`; otherwise inconclusive. Value: the number of units not still; margins: the
/// largest z and the largest `|m| / v_f`.
pub fn decide_null(units: &[NullUnit]) -> Decision {
    let b: Vec<NullUnitBounded> = units.iter().map(|&(m, s, f)| (m, s, f, f)).collect();
    decide_null_bounded(&b)
}

/// A unit of the null rule whose floor is known only within `[small, large]` (a window known
/// within bounds, RULES_V2 section 10 item 3): `(mean, se, smallest floor, largest floor)`.
pub type NullUnitBounded = (f64, f64, f64, f64);

/// [`decide_null`] with floors known within bounds: a unit is still when it is still at the
/// smallest floor (then at every floor), it fails the rule when it exceeds `NULL_FAIL_K se` and
/// the largest floor (then every floor). Equal bounds are [`decide_null`].
pub fn decide_null_bounded(units: &[NullUnitBounded]) -> Decision {
    if units.is_empty() {
        return Decision::inconclusive("no unit");
    }
    let fails = units
        .iter()
        .filter(|&&(m, s, _, fl)| m.abs() > NULL_FAIL_K * s && m.abs() >= fl)
        .count();
    let z_max = units
        .iter()
        .map(|&(m, s, _, _)| m.abs() / s)
        .fold(f64::NEG_INFINITY, f64::max);
    let floors_max = units
        .iter()
        .map(|&(m, _, fs, _)| m.abs() / fs)
        .fold(f64::NEG_INFINITY, f64::max);
    let not_still = units
        .iter()
        .filter(|&&(m, s, fs, _)| drift_state(m, s, fs) != DriftState::Still)
        .count();
    let (verdict, reason) = if not_still == 0 {
        (Verdict::Reproduced, None)
    } else if fails > 0 {
        (Verdict::NotReproduced, None)
    } else {
        (
            Verdict::Inconclusive,
            Some(format!(
                "{not_still} of {} units not still (too noisy to exclude a visible drift, or \
                 significant below {NULL_FAIL_K} se)",
                units.len()
            )),
        )
    };
    Decision {
        verdict,
        value: Some(not_still as f64),
        margin: serde_json::json!({
            "largest_z": z_max,
            "largest_drift_in_floors": floors_max,
            "units": units.len(),
            "still": units.len() - not_still,
            "failing": fails,
        }),
        reason,
    }
}

/// A fraction is decided only with at least this many units (pairs, runs, layouts, points as
/// the rule counts): with fewer the Wilson interval (z = 2) cannot exclude one half with one
/// exception, and version 1 decided `mirror_swaps_gammas` on 3 pairs against a 0.8 bar.
pub const MIN_DECIDING_UNITS: usize = 5;

/// The bar of statements about the typical case ("often", "can be", "most", the typical
/// packing or run).
pub const MAJORITY: f64 = 0.5;

/// The fraction rule (RULES_V2 2.4): `k` agreeing units of `n` (undetermined units not counted
/// in `n`) against the bar `bar` ([`FRACTION_PASS`] for statements made as a rule, [`MAJORITY`]
/// for the typical case). Fewer than [`MIN_DECIDING_UNITS`]: inconclusive ("too few: n
/// units"); reproduced when `k/n >= bar` and the Wilson lower bound is above one half; not
/// reproduced when the Wilson upper bound is below `bar`; otherwise inconclusive. Margins:
/// `p - bar` and the interval.
pub fn decide_fraction(k: usize, n: usize, bar: f64) -> Decision {
    let ci = wilson(k, n, WILSON_Z);
    let p = if n > 0 { k as f64 / n as f64 } else { f64::NAN };
    let margin = serde_json::json!({
        "fraction_minus_bar": p - bar, "bar": bar, "wilson": [ci.0, ci.1], "k": k, "n": n
    });
    if n < MIN_DECIDING_UNITS {
        return Decision {
            verdict: Verdict::Inconclusive,
            value: (n > 0).then_some(p),
            margin,
            reason: Some(format!(
                "too few: {n} units (at least {MIN_DECIDING_UNITS})"
            )),
        };
    }
    let (verdict, reason) = if p >= bar && ci.0 > 0.5 {
        (Verdict::Reproduced, None)
    } else if ci.1 < bar {
        (Verdict::NotReproduced, None)
    } else {
        (
            Verdict::Inconclusive,
            Some(format!(
                "Wilson interval [{:.3}, {:.3}] straddles the bar {bar} (or one half)",
                ci.0, ci.1
            )),
        )
    };
    Decision {
        verdict,
        value: Some(p),
        margin,
        reason,
    }
}

/// The spread of independent estimates `(m_i, se_i)` about their weighted mean (weights
/// `1 / se_i^2`): `chi2 = sum (m_i - m_w)^2 / se_i^2` with `n - 1` degrees of freedom and its
/// upper-tail p-value.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Spread {
    /// The weighted mean.
    pub weighted_mean: f64,
    /// The chi-square about it.
    pub chi2: f64,
    /// Degrees of freedom `n - 1`.
    pub dof: usize,
    /// `P(chi2_dof >= chi2)`.
    pub p: f64,
    /// The standard deviation of the `m_i` (their spread, the visible part).
    pub sd: f64,
}

/// [`Spread`] of `(m_i, se_i)`; `None` with fewer than two estimates or a non-positive error.
pub fn spread(values: &[(f64, f64)]) -> Option<Spread> {
    use statrs::distribution::{ChiSquared, ContinuousCDF};
    if values.len() < 2
        || values
            .iter()
            .any(|(m, s)| !m.is_finite() || !s.is_finite() || *s <= 0.0)
    {
        return None;
    }
    let w: Vec<f64> = values.iter().map(|(_, s)| 1.0 / (s * s)).collect();
    let sw: f64 = w.iter().sum();
    let mw = values.iter().zip(&w).map(|((m, _), w)| m * w).sum::<f64>() / sw;
    let chi2: f64 = values.iter().map(|(m, s)| ((m - mw) / s).powi(2)).sum();
    let dof = values.len() - 1;
    let p = ChiSquared::new(dof as f64).ok()?.sf(chi2);
    let ms: Vec<f64> = values.iter().map(|x| x.0).collect();
    Some(Spread {
        weighted_mean: mw,
        chi2,
        dof,
        p,
        sd: stats::std_dev(&ms),
    })
}

/// Estimates differ beyond their noise when the spread's p-value is below this.
pub const P_DIFFER: f64 = 0.01;

/// Estimates do not differ when the spread's p-value is at least this (between the two:
/// undetermined). The two levels of the project's balance test.
pub const P_SAME: f64 = 0.05;

/// Whether estimates differ: `Some(true)` when `p < P_DIFFER` (and, with a floor, their
/// standard deviation is at least `floor`), `Some(false)` when `p >= P_SAME` (or the standard
/// deviation is below `floor`), `None` in between.
pub fn differ(s: &Spread, floor: Option<f64>) -> Option<bool> {
    let visible = floor.is_none_or(|f| s.sd >= f);
    if s.p < P_DIFFER && visible {
        Some(true)
    } else if s.p >= P_SAME || !visible {
        Some(false)
    } else {
        None
    }
}

/// The co-variation rule of version 2: [`decide_covariation`]'s rule (`e > 3 se` and `e >
/// MIN_EXCESS` reproduced, `e + 3 se < MIN_EXCESS` not) with at least [`MIN_POINT_RUNS`] runs
/// and its margins (`e - 3 se`, `e - MIN_EXCESS`).
pub fn decide_covariation_v2(runs: &[(f64, f64)]) -> Decision {
    let ok: Vec<(f64, f64)> = runs
        .iter()
        .cloned()
        .filter(|(e, s)| e.is_finite() && s.is_finite())
        .collect();
    if ok.len() < MIN_POINT_RUNS {
        return Decision::inconclusive(&format!(
            "too few runs: {} (at least {MIN_POINT_RUNS})",
            ok.len()
        ));
    }
    let (v, e, se) = decide_covariation(&ok);
    Decision {
        verdict: v,
        value: Some(e),
        margin: serde_json::json!({
            "excess_minus_3se": e - SIGNIFICANCE_K * se,
            "excess_minus_bar": e - MIN_EXCESS,
            "se": se,
            "runs": ok.len(),
        }),
        reason: (v == Verdict::Inconclusive)
            .then(|| "the excess's interval straddles the bar".to_string()),
    }
}

/// The persistence rule of version 2: [`decide_persistence`] with at least [`MIN_POINT_RUNS`]
/// runs and its margins (the median - 0.5 and - 0.2).
pub fn decide_persistence_v2(fractions: &[f64], expect_persistent: bool) -> Decision {
    let n = fractions.iter().filter(|x| x.is_finite()).count();
    if n < MIN_POINT_RUNS {
        return Decision::inconclusive(&format!("too few runs: {n} (at least {MIN_POINT_RUNS})"));
    }
    let (v, m) = decide_persistence(fractions, expect_persistent);
    Decision {
        verdict: v,
        value: Some(m),
        margin: serde_json::json!({
            "median_minus_persistent_bar": m - PERSISTENT_FRACTION,
            "median_minus_not_persistent_bar": m - NOT_PERSISTENT_FRACTION,
            "runs": n,
        }),
        reason: (v == Verdict::Inconclusive)
            .then(|| "the median lies between the two bars".to_string()),
    }
}

/// Whether an ordered run's whole window counts as intact (RULES_V2 2.5): its layout held for
/// at least [`INTACT_WINDOW_FRACTION`] of the window.
pub fn intact_window(intact_fraction: f64) -> bool {
    intact_fraction.is_finite() && intact_fraction >= INTACT_WINDOW_FRACTION
}

/// The reason of a check whose units are all on broken structure.
pub const STRUCTURE_BROKEN: &str = "structure broken";
