//! `claim_rotations` (supplement, "Persistent motion of single particles' angular velocity",
//! the theta panels and the bottom-layer panels): single-grain rotations
//! `theta_{y i}(t) = integral omega_{y i} dt` in the quasi-2D setups.
//!
//! The paper: random packings with hard walls in x (Gamma 0.85) show persistent rotations of
//! almost all grains and no collective drift; with periodic x (Gamma 0.7) persistent rotations
//! and the collective drift at once; the defect-free ordered packing FC shows no long memory;
//! TR and TL show persistent rotations with "approximately specular" distributions of senses;
//! SD shows long memory in single grains although it has no net drift; the bottom grains of
//! TR/TL rotate in the sense that, rolling, would carry them the way the packing drifts, with
//! `<R omega_y> / <v_x>` only partly 1 (they also slide). All at f = 100 Hz.
//!
//! # Measures (fixed before any run)
//!
//! Angles are accumulated every step ([`crate::observe::rotation`]) over the measured window,
//! cut into the drift's blocks. Per grain, about y:
//!
//! * rate `Omega_i = theta_i(t_end) / T` (rad/s) with the block error `se_i = std(block rates) /
//!   sqrt(blocks)`;
//! * **persistent** when `|Omega_i| > PERSIST_K se_i` (its angle drifts beyond its own block
//!   noise: long memory) and `|Omega_i| >= MIN_PERSISTENT_RATE` (an evident rotation, not a
//!   creep of a fraction of a degree);
//! * a run's **persistent fraction**: persistent grains over all grains.
//!
//! A family (setup at its `Gamma`) is persistent when the median persistent fraction over its
//! runs is at least [`PERSISTENT_FRACTION`], not persistent when at most
//! [`NOT_PERSISTENT_FRACTION`]. With 10 blocks a grain with no memory passes the `3 se` test
//! with probability about 0.015 (Student t, 9 degrees of freedom), far below either threshold.
//!
//! Mirror (TR -> TL): the reflection `x -> -x` maps `omega_y -> -omega_y`, so the distribution
//! of `Omega_y` over TL's grains should be that of `-Omega_y` over TR's. Per seed, the
//! Wasserstein-1 distance `D_m = W1(Omega_TR, -Omega_TL)` against `D_i = W1(Omega_TR,
//! Omega_TL)`; the seed-to-seed noise `D_0` is the median W1 between two seeds of the same
//! layout, the asymmetry `D_a` the median of `W1(Omega, -Omega)` over the runs
//! ([`mirror_specular`]).
//!
//! Rolling: the bottom layer (grains starting less than one smallest radius above the lowest
//! grain) per run: block means over its grains of `R_i omega_{y i}` and of `v_{x i}`, ratio
//! `r = <R omega_y> / <v_x>` (pure rolling on the plate: `v_x - R omega_y = 0`, `r = 1`) with a
//! delta-method error, over the runs whose bottom layer translates significantly
//! ([`bottom_rolling`]).

use super::harness::{self, Finish, Plan, Sizes, SweepConfig};
use super::rules::{
    combine, decide_persistence, persistent, persistent_fraction, rates, INTACT_WINDOW_FRACTION,
    MIN_PERSISTENT_RATE, NOT_PERSISTENT_FRACTION, NULL_FAIL_K, PERSISTENT_FRACTION, PERSIST_K,
    SIGNIFICANCE_K,
};
use super::run::{
    DemRun, Point, Probes, RunResult, Timing, ROTATION_TRACE_SECONDS, SAMPLE_SECONDS,
};
use crate::observe::rotation::{RotationOptions, RotationRecord};
use crate::scene::{MotionSpec, Scene, WallSpec};
use crate::study::error::StudyError;
use crate::util::plot::{palette, Figure, Series};
use crate::util::stats;
use crate::verdict::{Check, Verdict};
use serde_json::json;

/// The rotation axis of the quasi-2D panels: y (normal to the side walls; the disks' axis).
pub const AXIS_Y: usize = 1;

/// `Gamma` of the periodic panels (SM Fig. 2Dl b-f, Connect a).
pub const DRIFT_GAMMA: f64 = 0.7;

/// `Gamma` of the hard-x-wall random packing (SM Fig. 2Dl a).
pub const HARD_WALL_GAMMA: f64 = 0.85;

/// The bottom layer: grains starting less than this many smallest radii above the lowest one
/// (hexagonal rows are `sqrt(3) R` apart).
pub const BOTTOM_LAYER_DZ_RADII: f64 = 1.0;

/// Pure rolling is `r = 1`; a ratio whose `3 se` interval lies inside `1 +- PURE_ROLLING_TOL` is
/// pure rolling (no sliding: the paper's "only partially satisfied" fails).
pub const PURE_ROLLING_TOL: f64 = 0.1;

/// The mirror rule's bars (shared with the plate profiles of claim_mirror, so they live in the
/// kit's rules).
pub use super::rules::{MIRROR_NOISE_FACTOR, MIRROR_PASS_RATIO};

/// Quantiles on which the Wasserstein-1 distance is evaluated.
pub const W1_QUANTILES: usize = 200;

/// `Gamma` of the supplement's bottom-layer panel c (TR/TL, "going toward higher Gamma").
pub const HIGH_GAMMA: f64 = 1.25;

/// Panel c: a run's bottom layer "rotates in both senses" when it has at least one persistent
/// grain of each sign; a run counts only with at least this many persistent bottom grains.
pub const MIN_PERSISTENT_BOTTOM: usize = 2;

/// Panel c and d checks need at least this many qualifying runs to decide.
pub const MIN_DECIDING_RUNS: usize = 2;

/// The random packings' scene.
pub const RANDOM_SCENE: &str = "quasi2d_random";

/// The families: label, what it is, `Gamma`. The first six are the supplement's theta panels
/// a-f; the last four its bottom-layer panels c (TR/TL at `Gamma` 1.25) and d (TR/TL with hard x
/// walls, [`hard_x_walls`]).
pub const FAMILIES: [(&str, &str, f64); 10] = [
    (
        "random_walls",
        "random packing, hard x walls",
        HARD_WALL_GAMMA,
    ),
    ("random", "random packing, periodic x", DRIFT_GAMMA),
    ("fc", "ordered, no defects (FC)", DRIFT_GAMMA),
    ("tr", "ordered, TR defects", DRIFT_GAMMA),
    ("tl", "ordered, TL defects", DRIFT_GAMMA),
    ("sd", "ordered, symmetric defects (SD)", DRIFT_GAMMA),
    ("tr_g125", "ordered, TR defects", HIGH_GAMMA),
    ("tl_g125", "ordered, TL defects", HIGH_GAMMA),
    ("tr_walls", "ordered, TR defects, hard x walls", DRIFT_GAMMA),
    ("tl_walls", "ordered, TL defects, hard x walls", DRIFT_GAMMA),
];

/// The number of the supplement's theta panels (a-f) among [`FAMILIES`].
pub const THETA_PANELS: usize = 6;

/// Sizes: default 3 seeds, 1 s transient, 10 s measured in 1 s blocks; `--full` 5 seeds,
/// 30 s measured. The `Gamma` of each family is the paper's ([`FAMILIES`]).
pub fn sizes() -> Sizes {
    let timing = Timing {
        transient: 1.0,
        measure: 10.0,
        block: 1.0,
        sample: SAMPLE_SECONDS,
    };
    Sizes {
        gammas: vec![DRIFT_GAMMA, HARD_WALL_GAMMA, HIGH_GAMMA],
        seeds: 3,
        timing,
        full_gammas: vec![DRIFT_GAMMA, HARD_WALL_GAMMA, HIGH_GAMMA],
        full_seeds: 5,
        full_timing: Timing {
            measure: 30.0,
            ..timing
        },
    }
}

/// The hard-x-wall version of a periodic quasi-2D scene: x no longer periodic, two static
/// walls at the box's x ends with the side walls' law (`contacts.side_wall`: the frictionless
/// PMMA of the supplement; the paper gives the hard x walls no other law). An ordered
/// (hexagonal) scene keeps every site of its layout: the box grows by one radius to the
/// packing's extent and the lattice starts one radius right of the left wall
/// (`particles.x_walls`, the rule fixed before any walled ordered run; the paper does not say how
/// its TR/TL "without periodic boundary conditions" were cut).
pub fn hard_x_walls(base: &Scene) -> Result<Scene, String> {
    let mut s = base.clone();
    let name = s.name.clone().unwrap_or_else(|| "(unnamed)".into());
    if !s.domain.periodic[0] {
        return Err(format!("scene {name}: x is not periodic"));
    }
    if let crate::scene::ParticlesSpec::Hexagonal(h) = &mut s.particles {
        h.x_walls = true;
        // to the nanometre, as a scene file writes it
        s.domain.hi[0] = ((s.domain.hi[0] + h.radius) * 1e9).round() / 1e9;
    }
    let law = s
        .walls
        .iter()
        .find(|w| w.normal.ends_with('y'))
        .map(|w| w.contact.clone())
        .ok_or_else(|| format!("scene {name}: no side wall (normal +-y) to copy the law of"))?;
    s.domain.periodic[0] = false;
    s.name = Some(format!("{name}_xwalls"));
    for (name, normal, position) in [
        ("left", "+x", s.domain.lo[0]),
        ("right", "-x", s.domain.hi[0]),
    ] {
        s.walls.push(WallSpec {
            name: name.into(),
            normal: normal.into(),
            position,
            contact: law.clone(),
            motion: MotionSpec::Static,
        });
    }
    Ok(s)
}

/// Per grain `(Omega_y, se)` of a record.
pub fn rates_y(rec: &RotationRecord) -> Vec<(f64, f64)> {
    rates(rec, AXIS_Y)
}

/// A run's per-grain `(Omega_y, se)`: [`rates_y`] of its angles, or for a result rebuilt from a
/// committed record the rates the record keeps (`derived.omega_y`, `derived.omega_y_se`).
pub fn rates_y_of(r: &RunResult) -> Option<Vec<(f64, f64)>> {
    if let Some(rec) = &r.rotations {
        return Some(rates_y(rec));
    }
    let (w, se) = (r.derived_f64s("omega_y")?, r.derived_f64s("omega_y_se")?);
    Some(w.into_iter().zip(se).collect())
}

/// A run's [`bottom_layer`] from its angles, or the record's.
pub fn bottom_layer_of(r: &RunResult) -> Option<BottomLayer> {
    match &r.rotations {
        Some(rec) => bottom_layer(rec),
        None => r.derived_field("bottom_layer"),
    }
}

/// A run's [`layer_senses`] from its angles, or the record's.
pub fn layer_senses_of(r: &RunResult) -> Option<LayerSenses> {
    match &r.rotations {
        Some(rec) => layer_senses(rec),
        None => r.derived_field("layer_senses"),
    }
}

/// What the claim's records keep of a run beyond the common fields and the structure summary
/// (`report/RULES_V2.md` 8): per grain `(Omega_y, se)`, the bottom layer's block means and
/// grains ([`bottom_layer`]) and the persistent grains by layer ([`layer_senses`]).
pub fn derived(r: &RunResult) -> Option<serde_json::Value> {
    let rates = rates_y_of(r)?;
    Some(json!({
        "omega_y": rates.iter().map(|x| x.0).collect::<Vec<_>>(),
        "omega_y_se": rates.iter().map(|x| x.1).collect::<Vec<_>>(),
        "bottom_layer": bottom_layer_of(r),
        "layer_senses": layer_senses_of(r),
    }))
}

/// The verdict on "no collective drift" of a point: reproduced when `|mean| <= SIGNIFICANCE_K
/// se`, not reproduced beyond `NULL_FAIL_K se`, inconclusive between (or without an error).
pub fn decide_no_drift(p: &Point) -> Verdict {
    let z = p.z();
    if !z.is_finite() && p.mean != 0.0 {
        return if p.se == 0.0 {
            Verdict::NotReproduced
        } else {
            Verdict::Inconclusive
        };
    }
    if z <= SIGNIFICANCE_K {
        Verdict::Reproduced
    } else if z > NULL_FAIL_K {
        Verdict::NotReproduced
    } else {
        Verdict::Inconclusive
    }
}

/// Wasserstein-1 distance between two empirical distributions, `integral_0^1 |F^-1(u) -
/// G^-1(u)| du` on [`W1_QUANTILES`] mid-point quantiles (lower empirical quantile). `NaN` when
/// either is empty.
pub fn wasserstein1(a: &[f64], b: &[f64]) -> f64 {
    if a.is_empty() || b.is_empty() {
        return f64::NAN;
    }
    let sorted = |x: &[f64]| {
        let mut v = x.to_vec();
        v.sort_by(f64::total_cmp);
        v
    };
    let (a, b) = (sorted(a), sorted(b));
    let q = |v: &[f64], u: f64| v[((u * v.len() as f64) as usize).min(v.len() - 1)];
    let m = W1_QUANTILES;
    (0..m)
        .map(|j| {
            let u = (j as f64 + 0.5) / m as f64;
            (q(&a, u) - q(&b, u)).abs()
        })
        .sum::<f64>()
        / m as f64
}

/// The numbers of the mirror check.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MirrorStats {
    /// Median over seeds of `W1(Omega_TR, -Omega_TL)`, rad/s.
    pub d_mirror: f64,
    /// Median over seeds of `W1(Omega_TR, Omega_TL)`, rad/s.
    pub d_identity: f64,
    /// Median over the runs of both layouts of `W1(Omega, -Omega)`: how far a layout's own
    /// distribution is from symmetric, rad/s.
    pub d_asymmetry: f64,
    /// Median over pairs of seeds of one layout of their W1, rad/s.
    pub d_noise: f64,
    /// Seeds compared.
    pub seeds: usize,
}

/// The mirror check's core: per seed (same index in both lists) the two layouts' grain rates.
/// Informative when the layouts' own distributions are asymmetric beyond the seed-to-seed
/// noise (`D_a > MIRROR_NOISE_FACTOR D_0`; a symmetric distribution is its own mirror image and
/// cannot tell the mirror from the identity). Reproduced when informative and `D_m <=
/// MIRROR_PASS_RATIO D_i`; not reproduced when informative and `D_m >= D_i` (the mirror maps TR
/// no closer to TL than the identity); otherwise inconclusive (also with fewer than two seeds,
/// no noise estimate).
pub fn mirror_specular(tr: &[Vec<f64>], tl: &[Vec<f64>]) -> (Verdict, MirrorStats) {
    let n = tr.len().min(tl.len());
    let neg = |v: &[f64]| v.iter().map(|x| -x).collect::<Vec<f64>>();
    let dm: Vec<f64> = (0..n).map(|s| wasserstein1(&tr[s], &neg(&tl[s]))).collect();
    let di: Vec<f64> = (0..n).map(|s| wasserstein1(&tr[s], &tl[s])).collect();
    let da: Vec<f64> = tr
        .iter()
        .chain(tl.iter())
        .map(|v| wasserstein1(v, &neg(v)))
        .collect();
    let mut noise = Vec::new();
    for l in [tr, tl] {
        for a in 0..l.len() {
            for b in a + 1..l.len() {
                noise.push(wasserstein1(&l[a], &l[b]));
            }
        }
    }
    let med = |v: &[f64]| {
        let f: Vec<f64> = v.iter().cloned().filter(|x| x.is_finite()).collect();
        if f.is_empty() {
            f64::NAN
        } else {
            stats::median(&f)
        }
    };
    let st = MirrorStats {
        d_mirror: med(&dm),
        d_identity: med(&di),
        d_asymmetry: med(&da),
        d_noise: med(&noise),
        seeds: n,
    };
    let finite = [st.d_mirror, st.d_identity, st.d_asymmetry, st.d_noise]
        .iter()
        .all(|x| x.is_finite());
    let informative = st.d_asymmetry > MIRROR_NOISE_FACTOR * st.d_noise;
    let v = if !(finite && informative) {
        Verdict::Inconclusive
    } else if st.d_mirror <= MIRROR_PASS_RATIO * st.d_identity {
        Verdict::Reproduced
    } else if st.d_mirror >= st.d_identity {
        Verdict::NotReproduced
    } else {
        Verdict::Inconclusive
    };
    (v, st)
}

/// The bottom layer of a record: the grains starting less than [`BOTTOM_LAYER_DZ_RADII`]
/// smallest radii above the lowest (indices).
fn bottom_grains(rec: &RotationRecord) -> Vec<usize> {
    let rmin = rec.radius.iter().cloned().fold(f64::INFINITY, f64::min);
    rec.bottom_layer(BOTTOM_LAYER_DZ_RADII * rmin)
}

/// A run's bottom layer: `(<R omega_y>, se, <v_x>, se, ratio, ratio se, grains)` from the block
/// means over the bottom grains ([`BOTTOM_LAYER_DZ_RADII`]); `None` with fewer than two blocks.
pub fn bottom_layer(rec: &RotationRecord) -> Option<BottomLayer> {
    let nb = rec.blocks();
    if nb < 2 {
        return None;
    }
    let grains = bottom_grains(rec);
    if grains.is_empty() {
        return None;
    }
    let ng = grains.len() as f64;
    let mut w = Vec::with_capacity(nb);
    let mut u = Vec::with_capacity(nb);
    for b in 0..nb {
        let (mut sw, mut su) = (0.0, 0.0);
        for &k in &grains {
            let (t0, x0) = if b == 0 {
                (0.0, rec.x0[k])
            } else {
                (rec.theta_blocks[b - 1][k][AXIS_Y], rec.x_blocks[b - 1][k])
            };
            sw += rec.radius[k] * (rec.theta_blocks[b][k][AXIS_Y] - t0) / rec.block;
            su += (rec.x_blocks[b][k] - x0) / rec.block;
        }
        w.push(sw / ng);
        u.push(su / ng);
    }
    let (mw, sw, mu, su) = (
        stats::mean(&w),
        stats::std_error(&w),
        stats::mean(&u),
        stats::std_error(&u),
    );
    let ratio = mw / mu;
    Some(BottomLayer {
        grains: grains.iter().map(|&k| k as u32 + 1).collect(),
        r_omega_y: mw,
        r_omega_y_se: sw,
        vx: mu,
        vx_se: su,
        ratio,
        ratio_se: ratio.abs() * ((sw / mw).powi(2) + (su / mu).powi(2)).sqrt(),
    })
}

/// A run's bottom layer (see [`bottom_layer`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BottomLayer {
    /// Grain ids.
    pub grains: Vec<u32>,
    /// Mean over the bottom grains and the window of `R omega_y`, m/s.
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub r_omega_y: f64,
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub r_omega_y_se: f64,
    /// Mean over the bottom grains and the window of `v_x`, m/s.
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub vx: f64,
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub vx_se: f64,
    /// `r = <R omega_y> / <v_x>` (1: pure rolling).
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub ratio: f64,
    /// Delta-method error of `ratio`.
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub ratio_se: f64,
}

impl BottomLayer {
    /// The layer translates significantly (`|<v_x>| > SIGNIFICANCE_K se`).
    pub fn translates(&self) -> bool {
        self.vx.abs() > SIGNIFICANCE_K * self.vx_se
    }
}

/// The rolling check's core on the per-run ratios `(r, se)` of the runs whose bottom layer
/// translates: combined over runs (`se = max(spread / sqrt(n), pooled)`). Reproduced when
/// `r - 3 se > 0` (the bottom grains roll the way they translate) and the interval
/// `r +- 3 se` lies outside `1 +- PURE_ROLLING_TOL` (not pure rolling: they also slide); not
/// reproduced when `r + 3 se < 0` (they turn against their translation) or the interval lies
/// inside `1 +- PURE_ROLLING_TOL` (pure rolling); otherwise, or without runs, inconclusive.
pub fn decide_rolling(ratios: &[(f64, f64)]) -> (Verdict, f64, f64) {
    let ok: Vec<(f64, f64)> = ratios
        .iter()
        .cloned()
        .filter(|(r, s)| r.is_finite() && s.is_finite())
        .collect();
    let (r, se) = combine(&ok);
    if ok.is_empty() || !r.is_finite() || !se.is_finite() {
        return (Verdict::Inconclusive, r, se);
    }
    let k = SIGNIFICANCE_K;
    let (lo, hi) = (r - k * se, r + k * se);
    let outside = hi < 1.0 - PURE_ROLLING_TOL || lo > 1.0 + PURE_ROLLING_TOL;
    let inside = lo >= 1.0 - PURE_ROLLING_TOL && hi <= 1.0 + PURE_ROLLING_TOL;
    let v = if lo > 0.0 && outside {
        Verdict::Reproduced
    } else if hi < 0.0 || inside {
        Verdict::NotReproduced
    } else {
        Verdict::Inconclusive
    };
    (v, r, se)
}

/// A run's persistent grains ([`persistent`]) split into its bottom layer (as
/// [`bottom_layer`]) and the grains above it, by sign of `Omega_y`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct LayerSenses {
    /// Grains of the bottom layer.
    pub bottom: usize,
    /// Persistent bottom grains turning with `Omega_y > 0` and `< 0`.
    pub bottom_pos: usize,
    pub bottom_neg: usize,
    /// Grains above the bottom layer.
    pub upper: usize,
    /// Persistent grains above the bottom layer (either sign).
    pub upper_persistent: usize,
}

impl LayerSenses {
    /// Persistent fraction of the bottom layer (`NaN` without grains).
    pub fn bottom_fraction(&self) -> f64 {
        (self.bottom_pos + self.bottom_neg) as f64 / self.bottom as f64
    }
    /// Persistent fraction of the grains above it (`NaN` without grains).
    pub fn upper_fraction(&self) -> f64 {
        self.upper_persistent as f64 / self.upper as f64
    }
}

/// [`LayerSenses`] of a record (`None` with fewer than two blocks or no bottom layer).
pub fn layer_senses(rec: &RotationRecord) -> Option<LayerSenses> {
    if rec.blocks() < 2 {
        return None;
    }
    let bottom = bottom_grains(rec);
    if bottom.is_empty() {
        return None;
    }
    let rates = rates_y(rec);
    let mut out = LayerSenses {
        bottom: bottom.len(),
        bottom_pos: 0,
        bottom_neg: 0,
        upper: rates.len() - bottom.len(),
        upper_persistent: 0,
    };
    for (k, &(w, se)) in rates.iter().enumerate() {
        if !persistent(w, se) {
            continue;
        }
        if bottom.contains(&k) {
            if w > 0.0 {
                out.bottom_pos += 1;
            } else {
                out.bottom_neg += 1;
            }
        } else {
            out.upper_persistent += 1;
        }
    }
    Some(out)
}

/// Panel c ("the bottom theta_y's for Gamma = 1.25 rotate in both the verses within the same
/// configuration") on per-run counts `(positive, negative)` of persistent bottom grains. A run
/// qualifies with at least [`MIN_PERSISTENT_BOTTOM`] persistent bottom grains and is *mixed*
/// when it has both signs. With fewer than [`MIN_DECIDING_RUNS`] runs: inconclusive. Not
/// reproduced when no run has a single persistent bottom grain (they do not rotate
/// persistently in either sense) or no qualifying run is mixed (at least
/// [`MIN_DECIDING_RUNS`] qualifying); reproduced when at least half of at least
/// [`MIN_DECIDING_RUNS`] qualifying runs are mixed; otherwise inconclusive. Returns the verdict,
/// the qualifying and the mixed runs.
pub fn decide_both_senses(runs: &[(usize, usize)]) -> (Verdict, usize, usize) {
    let qualifying: Vec<&(usize, usize)> = runs
        .iter()
        .filter(|(p, n)| p + n >= MIN_PERSISTENT_BOTTOM)
        .collect();
    let mixed = qualifying.iter().filter(|(p, n)| *p > 0 && *n > 0).count();
    let q = qualifying.len();
    let v = if runs.len() < MIN_DECIDING_RUNS {
        Verdict::Inconclusive
    } else if runs.iter().all(|(p, n)| p + n == 0) {
        Verdict::NotReproduced
    } else if q < MIN_DECIDING_RUNS {
        Verdict::Inconclusive
    } else if mixed == 0 {
        Verdict::NotReproduced
    } else if 2 * mixed >= q {
        Verdict::Reproduced
    } else {
        Verdict::Inconclusive
    };
    (v, q, mixed)
}

/// Panel d ("without periodic boundary conditions along the x-axis, the coordinated rolling of
/// the bottom particles disappears and their motion is not persistent ... the long memory effect
/// of the rotations is very strong on the upper layers") on the per-run persistent fractions of
/// the bottom layer and of the grains above it: medians `m_b`, `m_u` over the runs. Reproduced
/// when `m_b <= NOT_PERSISTENT_FRACTION` and `m_u >= PERSISTENT_FRACTION`; not reproduced when
/// `m_b >= PERSISTENT_FRACTION` or `m_u <= NOT_PERSISTENT_FRACTION`; otherwise, or with fewer
/// than [`MIN_DECIDING_RUNS`] runs, inconclusive. Returns the verdict, `m_b`, `m_u`.
pub fn decide_walls_layers(bottom: &[f64], upper: &[f64]) -> (Verdict, f64, f64) {
    let b: Vec<f64> = bottom.iter().cloned().filter(|x| x.is_finite()).collect();
    let u: Vec<f64> = upper.iter().cloned().filter(|x| x.is_finite()).collect();
    if b.len() < MIN_DECIDING_RUNS || u.len() < MIN_DECIDING_RUNS {
        return (Verdict::Inconclusive, f64::NAN, f64::NAN);
    }
    let (mb, mu) = (stats::median(&b), stats::median(&u));
    let v = if mb <= NOT_PERSISTENT_FRACTION && mu >= PERSISTENT_FRACTION {
        Verdict::Reproduced
    } else if mb >= PERSISTENT_FRACTION || mu <= NOT_PERSISTENT_FRACTION {
        Verdict::NotReproduced
    } else {
        Verdict::Inconclusive
    };
    (v, mb, mu)
}

/// The intact fractions of the runs' windows that carry the structure probe.
fn intact_fractions(runs: &[&RunResult]) -> Vec<f64> {
    runs.iter()
        .map(|r| super::layouts::window_intact(r))
        .filter(|x| x.is_finite())
        .collect()
}

/// A check's verdict behind [`structure_gate`]: inconclusive when the gate closed.
fn gated(decided: Verdict, gate: &Option<String>) -> Verdict {
    if gate.is_some() {
        Verdict::Inconclusive
    } else {
        decided
    }
}

/// Per run, its seed and its [`LayerSenses`].
fn senses_of(runs: &[&RunResult]) -> Vec<(u64, Option<LayerSenses>)> {
    runs.iter().map(|r| (r.seed, layer_senses_of(r))).collect()
}

/// The structure gate of the bottom-layer panels c and d (fixed before their runs): a check of
/// an ordered layout is decided only when the median intact fraction of its runs' windows is at
/// least [`INTACT_WINDOW_FRACTION`]; otherwise it is inconclusive and this says why (`None`:
/// decide).
pub fn structure_gate(runs: &[&RunResult]) -> Option<String> {
    let fr = intact_fractions(runs);
    if fr.is_empty() {
        return None;
    }
    let m = stats::median(&fr);
    (m < INTACT_WINDOW_FRACTION).then(|| {
        format!(
            "the layout did not hold: median intact fraction {m:.2} < {INTACT_WINDOW_FRACTION}, so the check measures another structure and is not decided"
        )
    })
}

fn group<'a>(results: &'a [RunResult], label: &str) -> Vec<&'a RunResult> {
    results.iter().filter(|r| r.label == label).collect()
}

/// The structure label of a group of ordered runs: `n/a` without the probe, else `intact`,
/// `broken` or `partly broken` by the windows' intact fractions ([`INTACT_WINDOW_FRACTION`]).
pub fn structure_label(runs: &[&RunResult]) -> (String, serde_json::Value) {
    let fr = intact_fractions(runs);
    if fr.is_empty() {
        return (
            "n/a (random packing)".into(),
            json!({"label": "n/a", "runs_with_probe": 0}),
        );
    }
    let intact = fr.iter().filter(|f| **f >= INTACT_WINDOW_FRACTION).count();
    let label = if intact == fr.len() {
        "intact"
    } else if intact == 0 {
        "broken"
    } else {
        "partly broken"
    };
    let mean = stats::mean(&fr);
    (
        format!(
            "structure {label}: intact over {:.0} % of the measured windows on average, {intact} of {} runs intact (>= {:.0} % of the window){}",
            100.0 * mean,
            fr.len(),
            100.0 * INTACT_WINDOW_FRACTION,
            if label == "intact" { "" } else { "; decided on a layout that did not hold" }
        ),
        json!({"label": label, "mean_intact_fraction": mean, "runs_intact": intact,
            "runs_with_probe": fr.len(), "intact_fractions": fr}),
    )
}

fn fractions(runs: &[&RunResult]) -> Vec<f64> {
    runs.iter()
        .map(|r| rates_y_of(r).map_or(f64::NAN, |x| persistent_fraction(&x)))
        .collect()
}

fn per_run(runs: &[&RunResult]) -> Vec<serde_json::Value> {
    runs.iter()
        .map(|r| {
            let rates = rates_y_of(r).unwrap_or_default();
            let abs: Vec<f64> = rates.iter().map(|x| x.0.abs()).collect();
            let (pos, neg) =
                rates
                    .iter()
                    .filter(|(w, s)| persistent(*w, *s))
                    .fold((0, 0), |a, (w, _)| {
                        if *w > 0.0 {
                            (a.0 + 1, a.1)
                        } else {
                            (a.0, a.1 + 1)
                        }
                    });
            json!({"seed": r.seed, "vx_mean": r.vx_mean, "vx_se": r.vx_se, "drifts": r.drifts(),
                "persistent_fraction": persistent_fraction(&rates),
                "persistent_positive": pos, "persistent_negative": neg,
                "median_abs_rate_y": if abs.is_empty() { f64::NAN } else { stats::median(&abs) },
                "intact_fraction": super::layouts::window_intact(r)})
        })
        .collect()
}

fn describe(label: &str) -> (&'static str, f64) {
    FAMILIES
        .iter()
        .find(|f| f.0 == label)
        .map_or(("?", f64::NAN), |f| (f.1, f.2))
}

fn persistence_criterion(expect: bool) -> String {
    format!(
        "per grain Omega_y = theta_y(T)/T with block error se (angles integrated every step); persistent \
         if |Omega_y| > {PERSIST_K} se and |Omega_y| >= {MIN_PERSISTENT_RATE} rad/s; per run the persistent \
         fraction; median over runs m: {}",
        if expect {
            format!("persistent if m >= {PERSISTENT_FRACTION}, not if m <= {NOT_PERSISTENT_FRACTION}")
        } else {
            format!("reproduced (not persistent) if m <= {NOT_PERSISTENT_FRACTION}, not_reproduced if m >= {PERSISTENT_FRACTION}")
        }
    )
}

/// "Persistent rotations of almost all grains and no collective drift" for `label` (hard-x-wall
/// random packings, SD): persistence ([`decide_persistence`]) and no drift ([`decide_no_drift`]
/// on the point of the runs): reproduced when both are, not reproduced when either is not,
/// otherwise inconclusive. Value: the median persistent fraction.
pub fn persistent_without_drift(results: &[RunResult], label: &str) -> Check {
    let runs = group(results, label);
    let (pv, m) = decide_persistence(&fractions(&runs), true);
    let point = Point::from_runs(&runs);
    let dv = if runs.is_empty() {
        Verdict::Inconclusive
    } else {
        decide_no_drift(&point)
    };
    let verdict = Verdict::combine([pv, dv]);
    let (slabel, sdet) = structure_label(&runs);
    let (what, gamma) = describe(label);
    Check {
        name: format!("{label}_persistent_without_drift"),
        statement: format!(
            "single grains rotate persistently (almost all of them) while the packing has no collective drift [{what}, Gamma {gamma}; {slabel}]"
        ),
        criterion: format!(
            "{}; and <Vx_cm> over the runs (se = max(spread/sqrt(n), pooled block errors)) consistent with 0: \
             |mean| <= {SIGNIFICANCE_K} se, fails beyond {NULL_FAIL_K} se; reproduced if both hold, not_reproduced \
             if either fails, else inconclusive; value = m",
            persistence_criterion(true)
        ),
        verdict,
        value: m,
        details: json!({"persistence": pv, "no_drift": dv, "drift_point": point,
            "structure": sdet, "per_run": per_run(&runs)}),
    }
}

/// Random packings with periodic x: persistent rotations and the collective drift at once.
/// Reproduced when the family is persistent and at least one run drifts on its own with a
/// persistent fraction of at least [`PERSISTENT_FRACTION`]; not reproduced when the family is
/// not persistent; otherwise inconclusive.
pub fn persistent_with_drift(results: &[RunResult], label: &str) -> Check {
    let runs = group(results, label);
    let fr = fractions(&runs);
    let (pv, m) = decide_persistence(&fr, true);
    let both = runs
        .iter()
        .zip(&fr)
        .filter(|(r, f)| r.drifts() && **f >= PERSISTENT_FRACTION)
        .count();
    let verdict = match pv {
        Verdict::Reproduced if both > 0 => Verdict::Reproduced,
        Verdict::NotReproduced => Verdict::NotReproduced,
        _ => Verdict::Inconclusive,
    };
    let (what, gamma) = describe(label);
    Check {
        name: format!("{label}_persistent_with_drift"),
        statement: format!(
            "single-grain persistent rotations and the collective drift are observed at the same time [{what}, Gamma {gamma}]"
        ),
        criterion: format!(
            "{}; reproduced if persistent and >= 1 run drifts on its own (|<Vx_cm>| > {SIGNIFICANCE_K} se) \
             with its own fraction >= {PERSISTENT_FRACTION}; not_reproduced if not persistent; else inconclusive; value = m",
            persistence_criterion(true)
        ),
        verdict,
        value: m,
        details: json!({"persistence": pv, "runs_drifting_and_persistent": both,
            "runs_drifting": runs.iter().filter(|r| r.drifts()).count(), "per_run": per_run(&runs)}),
    }
}

/// TR and TL: "also in all these cases the persistent motion of the grains rotation is observed"
/// ([`decide_persistence`] expecting persistence). Added after the first quick run had shown
/// the TR and TL panels, with the thresholds fixed before it (the issue's list of checks had
/// left this statement of the paper out).
pub fn persistent_layout(results: &[RunResult], label: &str) -> Check {
    let runs = group(results, label);
    let (verdict, m) = decide_persistence(&fractions(&runs), true);
    let (slabel, sdet) = structure_label(&runs);
    let (what, gamma) = describe(label);
    Check {
        name: format!("{label}_persistent"),
        statement: format!(
            "single grains rotate persistently [{what}, Gamma {gamma}; {slabel}; check added after the first quick run, thresholds fixed before it]"
        ),
        criterion: format!("{}; value = m", persistence_criterion(true)),
        verdict,
        value: m,
        details: json!({"structure": sdet, "per_run": per_run(&runs)}),
    }
}

/// FC: no evident long-memory rotation ([`decide_persistence`] expecting none).
pub fn not_persistent(results: &[RunResult], label: &str) -> Check {
    let runs = group(results, label);
    let (verdict, m) = decide_persistence(&fractions(&runs), false);
    let (slabel, sdet) = structure_label(&runs);
    let (what, gamma) = describe(label);
    Check {
        name: format!("{label}_not_persistent"),
        statement: format!(
            "no evident long memory in the single-grain rotations [{what}, Gamma {gamma}; {slabel}]"
        ),
        criterion: format!("{}; value = m", persistence_criterion(false)),
        verdict,
        value: m,
        details: json!({"structure": sdet, "per_run": per_run(&runs)}),
    }
}

/// TR -> TL: mirrored distributions of rotation senses ([`mirror_specular`] on the runs of the
/// same seeds). Value: `D_m / D_i`.
pub fn mirrored_senses(results: &[RunResult], pair: (&str, &str)) -> Check {
    let (a, b) = (group(results, pair.0), group(results, pair.1));
    let seeds: Vec<u64> = a
        .iter()
        .map(|r| r.seed)
        .filter(|s| b.iter().any(|q| q.seed == *s))
        .collect();
    let rates = |g: &[&RunResult]| -> Vec<Vec<f64>> {
        seeds
            .iter()
            .filter_map(|s| g.iter().find(|r| r.seed == *s))
            .map(|r| {
                rates_y_of(r)
                    .map(|x| x.into_iter().map(|x| x.0).collect())
                    .unwrap_or_default()
            })
            .collect()
    };
    let (verdict, st) = mirror_specular(&rates(&a), &rates(&b));
    let mut all = a.clone();
    all.extend(b.iter());
    let (slabel, sdet) = structure_label(&all);
    Check {
        name: format!("mirror_{}_{}_specular_senses", pair.0, pair.1),
        statement: format!(
            "the distribution of the rotation senses of {} and {} is approximately specular [Gamma {DRIFT_GAMMA}; {slabel}]",
            pair.0.to_uppercase(),
            pair.1.to_uppercase()
        ),
        criterion: format!(
            "per seed, W1 distances of the grains' Omega_y distributions ({W1_QUANTILES} quantiles): D_m = W1({a}, -{b}) \
             (the x mirror flips omega_y), D_i = W1({a}, {b}); D_0 = median W1 between two seeds of one layout, D_a = \
             median W1(Omega, -Omega) over the runs (asymmetry); medians over seeds; informative if D_a > \
             {MIRROR_NOISE_FACTOR} D_0; reproduced if informative and D_m <= \
             {MIRROR_PASS_RATIO} D_i, not_reproduced if informative and D_m >= D_i, else inconclusive; value = D_m / D_i",
            a = pair.0.to_uppercase(),
            b = pair.1.to_uppercase()
        ),
        verdict,
        value: st.d_mirror / st.d_identity,
        details: json!({"stats": st, "structure": sdet, "seeds": seeds,
            pair.0: per_run(&a), pair.1: per_run(&b)}),
    }
}

/// Bottom grains of `label`: they roll in the sense of their translation but not purely
/// ([`decide_rolling`] over the runs whose bottom layer translates). Value: the combined ratio.
pub fn bottom_rolling(results: &[RunResult], label: &str) -> Check {
    let runs = group(results, label);
    let layers: Vec<(u64, Option<BottomLayer>, f64)> = runs
        .iter()
        .map(|r| (r.seed, bottom_layer_of(r), r.vx_mean))
        .collect();
    let q: Vec<(f64, f64)> = layers
        .iter()
        .filter_map(|(_, l, _)| l.as_ref())
        .filter(|l| l.translates())
        .map(|l| (l.ratio, l.ratio_se))
        .collect();
    let (verdict, r, se) = decide_rolling(&q);
    let (slabel, sdet) = structure_label(&runs);
    let (_, gamma) = describe(label);
    Check {
        name: format!("{label}_bottom_layer_rolling"),
        statement: format!(
            "the bottom grains rotate in the sense that, rolling, would carry them the way they (and the packing) move, \
             but <R omega_y>/<v_x> ~ 1 (pure rolling) holds only partly: they also slide [{}, Gamma {gamma}; {slabel}]",
            label.to_uppercase()
        ),
        criterion: format!(
            "bottom layer = grains starting < {BOTTOM_LAYER_DZ_RADII} R_min above the lowest; per run r = <R omega_y>/<v_x> \
             over the layer's block means (delta-method se), runs whose layer translates (|<v_x>| > {SIGNIFICANCE_K} se); \
             combined over runs; reproduced if r - {SIGNIFICANCE_K} se > 0 and r +- {SIGNIFICANCE_K} se lies outside \
             1 +- {PURE_ROLLING_TOL}; not_reproduced if r + {SIGNIFICANCE_K} se < 0 or the interval lies inside 1 +- \
             {PURE_ROLLING_TOL}; else inconclusive; value = r"
        ),
        verdict,
        value: r,
        details: json!({"se": se, "qualifying_runs": q.len(), "structure": sdet,
            "per_run": layers.iter().map(|(s, l, v)| json!({"seed": s, "vx_cm": v, "bottom": l})).collect::<Vec<_>>()}),
    }
}

/// Panel c: the bottom grains of `label` (TR or TL at [`HIGH_GAMMA`]) rotate in both senses
/// within one run ([`decide_both_senses`], behind [`structure_gate`]). Value: the fraction of
/// qualifying runs that are mixed. The details carry the rolling ratio, which the paper says is
/// "even more different from the unity" there (recorded, not decided: the paper shows no value).
pub fn bottom_both_senses(results: &[RunResult], label: &str) -> Check {
    let runs = group(results, label);
    let senses = senses_of(&runs);
    let counts: Vec<(usize, usize)> = senses
        .iter()
        .filter_map(|(_, s)| s.map(|s| (s.bottom_pos, s.bottom_neg)))
        .collect();
    let (decided, q, mixed) = decide_both_senses(&counts);
    let gate = structure_gate(&runs);
    let verdict = gated(decided, &gate);
    let (slabel, sdet) = structure_label(&runs);
    let (_, gamma) = describe(label);
    let ratios: Vec<serde_json::Value> = runs
        .iter()
        .map(|r| {
            let b = bottom_layer_of(r);
            json!({"seed": r.seed, "ratio": b.as_ref().map(|b| b.ratio),
                "ratio_se": b.as_ref().map(|b| b.ratio_se)})
        })
        .collect();
    Check {
        name: format!("{label}_bottom_layer_both_senses"),
        statement: format!(
            "at higher Gamma the bottom grains of one configuration rotate in both senses (supplement, bottom-layer panel c) [{}, Gamma {gamma}; {slabel}]",
            label.trim_end_matches("_g125").to_uppercase()
        ),
        criterion: format!(
            "decided only if the median intact fraction of the runs' windows is >= {INTACT_WINDOW_FRACTION}, else \
             inconclusive; bottom layer as in the rolling check; per run the persistent bottom grains by sign of \
             Omega_y (persistence as above); a run qualifies with >= {MIN_PERSISTENT_BOTTOM} of them and is mixed with \
             both signs; not_reproduced if no run has a persistent bottom grain or no qualifying run is mixed; \
             reproduced if >= half of >= {MIN_DECIDING_RUNS} qualifying runs are mixed; else inconclusive; value = \
             mixed / qualifying runs"
        ),
        verdict,
        value: mixed as f64 / q as f64,
        details: json!({"decided_without_gate": decided, "structure_gate": gate, "qualifying_runs": q,
            "mixed_runs": mixed, "structure": sdet,
            "per_run": senses.iter().map(|(s, l)| json!({"seed": s, "senses": l})).collect::<Vec<_>>(),
            "rolling_ratio": ratios}),
    }
}

/// Panel d: TR/TL with hard x walls: bottom layer not persistent, upper layers persistent
/// ([`decide_walls_layers`], behind [`structure_gate`]). Value: the median persistent fraction
/// of the grains above the bottom layer.
pub fn walls_bottom_still_upper_persistent(results: &[RunResult], label: &str) -> Check {
    let runs = group(results, label);
    let senses = senses_of(&runs);
    let (b, u): (Vec<f64>, Vec<f64>) = senses
        .iter()
        .filter_map(|(_, s)| s.map(|s| (s.bottom_fraction(), s.upper_fraction())))
        .unzip();
    let (decided, mb, mu) = decide_walls_layers(&b, &u);
    let gate = structure_gate(&runs);
    let verdict = gated(decided, &gate);
    let (slabel, sdet) = structure_label(&runs);
    let (_, gamma) = describe(label);
    let point = Point::from_runs(&runs);
    Check {
        name: format!("{label}_bottom_not_persistent_upper_persistent"),
        statement: format!(
            "without periodic x the bottom grains' rotation is not persistent while the upper layers keep a strong long memory (supplement, bottom-layer panel d) [{}, hard x walls, Gamma {gamma}; {slabel}]",
            label.trim_end_matches("_walls").to_uppercase()
        ),
        criterion: format!(
            "decided only if the median intact fraction of the runs' windows is >= {INTACT_WINDOW_FRACTION}, else \
             inconclusive; per run the persistent fractions of the bottom layer and of the grains above it \
             (persistence as above); medians m_b, m_u over >= {MIN_DECIDING_RUNS} runs: reproduced if m_b <= \
             {NOT_PERSISTENT_FRACTION} and m_u >= {PERSISTENT_FRACTION}; not_reproduced if m_b >= \
             {PERSISTENT_FRACTION} or m_u <= {NOT_PERSISTENT_FRACTION}; else inconclusive; value = m_u"
        ),
        verdict,
        value: mu,
        details: json!({"decided_without_gate": decided, "structure_gate": gate,
            "median_bottom_fraction": mb, "median_upper_fraction": mu, "drift_point": point,
            "structure": sdet,
            "per_run": senses.iter().map(|(s, l)| json!({"seed": s, "senses": l})).collect::<Vec<_>>()}),
    }
}

/// Every check of the claim, in the order of the supplement's panels.
pub fn checks(results: &[RunResult]) -> Vec<Check> {
    vec![
        persistent_without_drift(results, "random_walls"),
        persistent_with_drift(results, "random"),
        not_persistent(results, "fc"),
        persistent_layout(results, "tr"),
        persistent_layout(results, "tl"),
        mirrored_senses(results, ("tr", "tl")),
        persistent_without_drift(results, "sd"),
        bottom_rolling(results, "tr"),
        bottom_rolling(results, "tl"),
        bottom_both_senses(results, "tr_g125"),
        bottom_both_senses(results, "tl_g125"),
        walls_bottom_still_upper_persistent(results, "tr_walls"),
        walls_bottom_still_upper_persistent(results, "tl_walls"),
    ]
}

/// The probes of a family: the angles with a trace for figures; the structure probe on the
/// ordered ones.
fn probes(ordered: bool) -> Probes {
    Probes {
        structure: ordered,
        rotations: Some(RotationOptions {
            trace_every: Some(ROTATION_TRACE_SECONDS),
            trace_stride: None,
        }),
        ..Default::default()
    }
}

/// The families' scenes: the random packing with hard x walls and periodic, and FC, TR, TL, SD
/// of the ordered claims' reading (made from the FC scene, [`super::layouts::layout_scenes`]).
pub fn scenes(
    cfg: &SweepConfig,
    reading: super::layouts::Candidate,
) -> Result<Vec<(String, Scene)>, StudyError> {
    let random = cfg.scene(RANDOM_SCENE)?;
    let walls = hard_x_walls(&random).map_err(|m| StudyError::invalid(RANDOM_SCENE, m))?;
    let ordered = super::layouts::layout_scenes(cfg, reading)?;
    let mut out = vec![
        ("random_walls".to_string(), walls),
        ("random".to_string(), random),
    ];
    let layout = |l: &str| {
        ordered
            .iter()
            .find(|(x, _)| x == l)
            .map(|(_, s)| s.clone())
            .ok_or_else(|| StudyError::invalid(format!("layout {l}"), "not in the reading"))
    };
    for l in ["fc", "tr", "tl", "sd"] {
        out.push((l.to_string(), layout(l)?));
    }
    for l in ["tr", "tl"] {
        out.push((format!("{l}_g125"), layout(l)?));
    }
    for l in ["tr", "tl"] {
        let walled = hard_x_walls(&layout(l)?)
            .map_err(|m| StudyError::invalid(format!("layout {l} with hard x walls"), m))?;
        out.push((format!("{l}_walls"), walled));
    }
    Ok(out)
}

/// The members: every family at its `Gamma` ([`FAMILIES`]) with every seed.
pub fn members(scenes: &[(String, Scene)], plan: &Plan) -> Result<Vec<DemRun>, StudyError> {
    let mut out = Vec::new();
    for (label, scene) in scenes {
        let (_, gamma) = describe(label);
        let ordered = !label.starts_with("random");
        for &s in &plan.seeds {
            out.push(
                DemRun::new(label, scene, gamma, s, plan.timing, probes(ordered))
                    .map_err(StudyError::Claim)?,
            );
        }
    }
    Ok(out)
}

/// One theta panel: `theta_y(t)` of every grain (or of `only`) of a run.
fn theta_panel(title: &str, r: &RunResult, only: Option<&[u32]>) -> Figure {
    let mut fig = Figure::new(title, "t (s)", "theta_y (rad)");
    fig.h_lines.push(0.0);
    let Some(rec) = &r.rotations else {
        return fig;
    };
    for k in 0..rec.grains() {
        if only.is_some_and(|o| !o.contains(&(k as u32 + 1))) {
            continue;
        }
        if let Some(pts) = rec.trace_of(k, AXIS_Y) {
            fig = fig.with(Series::line("", pts).with_color(palette(k)));
        }
    }
    fig
}

/// Write the figures: `theta_panels.png` (the supplement's six theta panels, first seed of each
/// family), `theta_bottom_tr_tl.png` (bottom layer of TR and TL), `rolling_ratio.png` (per run
/// `<R omega_y>/<v_x>` of the bottom layer) and `rates.png` (the distributions of `Omega_y`).
pub fn write_figures(
    dir: &std::path::Path,
    results: &[RunResult],
) -> Result<Vec<(String, String)>, StudyError> {
    let first = |l: &str| results.iter().find(|r| r.label == l);
    let mut panels = Vec::new();
    for (i, (l, what, g)) in FAMILIES[..THETA_PANELS].iter().enumerate() {
        let Some(r) = first(l) else { continue };
        let letter = (b'a' + i as u8) as char;
        panels.push(theta_panel(
            &format!("{letter}) {what}, Gamma {g}, seed {}", r.seed),
            r,
            None,
        ));
    }
    let err = |e: crate::util::plot::PlotError| StudyError::from(e);
    // results rebuilt from the records have no angle traces: the theta figures stay as committed
    let traces = results.iter().any(|r| r.rotations.is_some());
    if traces {
        crate::util::plot::save_panels_png(&panels, 3, &dir.join("theta_panels.png"), 1500, 900)
            .map_err(err)?;
    }
    let mut bottom = Vec::new();
    for l in ["tr", "tl"] {
        if let Some(r) = first(l) {
            let ids = bottom_layer_of(r).map(|b| b.grains).unwrap_or_default();
            bottom.push(theta_panel(
                &format!(
                    "{}: bottom layer ({} grains), Gamma {DRIFT_GAMMA}, seed {}",
                    l.to_uppercase(),
                    ids.len(),
                    r.seed
                ),
                r,
                Some(&ids),
            ));
        }
    }
    if traces {
        crate::util::plot::save_panels_png(
            &bottom,
            2,
            &dir.join("theta_bottom_tr_tl.png"),
            1200,
            500,
        )
        .map_err(err)?;
    }
    // panels c and d: bottom layer at Gamma 1.25, bottom layer and every grain with hard x walls
    let mut cd = Vec::new();
    for l in ["tr", "tl"] {
        for (fam, what, all) in [
            (
                format!("{l}_g125"),
                format!("Gamma {HIGH_GAMMA}, bottom layer"),
                false,
            ),
            (
                format!("{l}_walls"),
                "hard x walls, bottom layer".to_string(),
                false,
            ),
            (
                format!("{l}_walls"),
                "hard x walls, every grain".to_string(),
                true,
            ),
        ] {
            let Some(r) = first(&fam) else { continue };
            let ids = bottom_layer_of(r).map(|b| b.grains).unwrap_or_default();
            cd.push(theta_panel(
                &format!("{}: {what}, seed {}", l.to_uppercase(), r.seed),
                r,
                (!all).then_some(&ids[..]),
            ));
        }
    }
    let has_cd = !cd.is_empty();
    if has_cd && traces {
        crate::util::plot::save_panels_png(&cd, 3, &dir.join("theta_bottom_c_d.png"), 1500, 800)
            .map_err(err)?;
    }
    let mut roll = Figure::new(
        "Bottom layer: <R omega_y> / <v_x> per run (1 = pure rolling)",
        "seed",
        "<R omega_y> / <v_x>",
    );
    roll.h_lines.extend([0.0, 1.0]);
    for (i, l) in ["tr", "tl"].into_iter().enumerate() {
        let pts: Vec<(f64, f64, f64)> = results
            .iter()
            .filter(|r| r.label == l)
            .filter_map(|r| bottom_layer_of(r).map(|b| (r.seed as f64, b.ratio, b.ratio_se)))
            .collect();
        roll = roll.with(
            Series::scatter(
                l.to_uppercase(),
                pts.iter().map(|p| (p.0 + 0.1 * i as f64, p.1)).collect(),
            )
            .with_y_err(pts.iter().map(|p| p.2).collect()),
        );
    }
    harness::save(&roll, dir, "rolling_ratio.png")?;
    let mut rates = Figure::new(
        "Distribution of the grains' mean rotation rates (all seeds)",
        "quantile",
        "Omega_y (rad/s)",
    );
    rates.h_lines.push(0.0);
    for (l, _, _) in FAMILIES {
        let mut v: Vec<f64> = results
            .iter()
            .filter(|r| r.label == l)
            .filter_map(rates_y_of)
            .flat_map(|x| x.into_iter().map(|x| x.0))
            .collect();
        if v.is_empty() {
            continue;
        }
        v.sort_by(f64::total_cmp);
        let n = v.len() as f64;
        rates = rates.with(Series::line(
            l.to_uppercase(),
            v.iter()
                .enumerate()
                .map(|(i, x)| ((i as f64 + 0.5) / n, *x))
                .collect(),
        ));
    }
    harness::save(&rates, dir, "rates.png")?;
    let theta = |name: &str, caption: String| -> Vec<(String, String)> {
        if traces {
            vec![(name.to_string(), caption)]
        } else {
            harness::kept_figure(dir, name, &caption)
        }
    };
    let mut out = theta("theta_panels.png", format!(
        "The supplement's theta panels after the paper: theta_y(t) = integral omega_y dt of every grain over the measured window (first seed): a) random packing with hard x walls (Gamma {HARD_WALL_GAMMA}), b) random packing with periodic x, c) FC, d) TR, e) TL, f) SD (Gamma {DRIFT_GAMMA})"));
    out.extend(theta("theta_bottom_tr_tl.png", "theta_y(t) of the bottom-layer grains of TR and TL (first seed), after the supplement's bottom-layer panel a".into()));
    out.extend([
        ("rolling_ratio.png".into(), "Per run, <R omega_y>/<v_x> of the bottom layer (1 = pure rolling, 0 = no rotation), with its delta-method error".into()),
        ("rates.png".into(), "Quantile functions of the grains' mean rates Omega_y = theta_y(T)/T, all seeds pooled, per family; TR and TL are specular when one is the other turned upside down".into()),
    ]);
    if has_cd {
        out.extend(theta("theta_bottom_c_d.png", format!(
            "After the supplement's bottom-layer panels c and d (first seed): theta_y(t) of the bottom layer of TR and TL at Gamma {HIGH_GAMMA}, and of the bottom layer and of every grain of TR and TL with hard x walls at Gamma {DRIFT_GAMMA}")));
    }
    Ok(out)
}

/// The per-family table of the README.
pub fn tables(results: &[RunResult]) -> String {
    let mut md = String::from(
        "## Per family\n\n| family | Gamma | runs | median persistent fraction | persistent + / - (all runs) | median abs(Omega_y) (rad/s) | <Vx_cm> (mm/s) +- se | runs drifting | intact fraction (mean) |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    for (l, what, g) in FAMILIES {
        let runs = group(results, l);
        if runs.is_empty() {
            continue;
        }
        let fr = fractions(&runs);
        let rates: Vec<(f64, f64)> = runs
            .iter()
            .filter_map(|r| rates_y_of(r))
            .flatten()
            .collect();
        let pos = rates
            .iter()
            .filter(|(w, s)| persistent(*w, *s) && *w > 0.0)
            .count();
        let neg = rates
            .iter()
            .filter(|(w, s)| persistent(*w, *s) && *w < 0.0)
            .count();
        let abs: Vec<f64> = rates.iter().map(|x| x.0.abs()).collect();
        let p = Point::from_runs(&runs);
        let it = intact_fractions(&runs);
        md.push_str(&format!(
            "| {} ({what}) | {g} | {} | {:.2} | {pos} / {neg} | {:.4} | {:.4} +- {:.4} | {} | {} |\n",
            l.to_uppercase(),
            runs.len(),
            stats::median(&fr),
            if abs.is_empty() { f64::NAN } else { stats::median(&abs) },
            p.mean * 1e3,
            p.se * 1e3,
            runs.iter().filter(|r| r.drifts()).count(),
            if it.is_empty() {
                "n/a".to_string()
            } else {
                format!("{:.2}", stats::mean(&it))
            }
        ));
    }
    md.push_str("\n## Bottom layer and the layers above it (panels c and d)\n\n| family | Gamma | seed | bottom grains | persistent + / - | grains above | persistent above | intact fraction |\n|---|---|---|---|---|---|---|---|\n");
    for l in ["tr", "tl", "tr_g125", "tl_g125", "tr_walls", "tl_walls"] {
        for r in group(results, l) {
            if let Some(s) = layer_senses_of(r) {
                md.push_str(&format!(
                    "| {} | {} | {} | {} | {} / {} | {} | {} | {:.2} |\n",
                    l.to_uppercase(),
                    r.gamma,
                    r.seed,
                    s.bottom,
                    s.bottom_pos,
                    s.bottom_neg,
                    s.upper,
                    s.upper_persistent,
                    super::layouts::window_intact(r)
                ));
            }
        }
    }
    md.push_str("\n## Bottom layer of TR and TL\n\n| family | seed | grains | <R omega_y> (mm/s) | <v_x> (mm/s) | ratio +- se | translates |\n|---|---|---|---|---|---|---|\n");
    for l in ["tr", "tl"] {
        for r in group(results, l) {
            if let Some(b) = bottom_layer_of(r) {
                md.push_str(&format!(
                    "| {} | {} | {} | {:.5} +- {:.5} | {:.5} +- {:.5} | {:.3} +- {:.3} | {} |\n",
                    l.to_uppercase(),
                    r.seed,
                    b.grains.len(),
                    b.r_omega_y * 1e3,
                    b.r_omega_y_se * 1e3,
                    b.vx * 1e3,
                    b.vx_se * 1e3,
                    b.ratio,
                    b.ratio_se,
                    b.translates()
                ));
            }
        }
    }
    md
}

/// The claim's assumptions.
pub fn assumptions(reading: super::layouts::Candidate) -> Vec<String> {
    vec![
        format!(
            "Ordered layouts FC, TR, TL, SD of reading {} ({}), made from the FC scene; every ordered run \
             carries the structure probe and each check names the state of its layout.",
            reading.name(),
            reading.reading.description()
        ),
        "Hard x walls: the random scene with x no longer periodic and two static walls at its x ends with the \
         side walls' frictionless law (the paper gives them no other)."
            .into(),
        format!(
            "theta integrated every step by the trapezoid rule from the start of the measured window; rates and \
             block errors over the drift's blocks; persistence thresholds {PERSIST_K} se and {MIN_PERSISTENT_RATE} \
             rad/s, family thresholds {PERSISTENT_FRACTION} / {NOT_PERSISTENT_FRACTION} (fixed before the runs)."
        ),
        "Only theta_y is decided on (the quasi-2D panels); theta_x and theta_z are recorded.".into(),
        format!(
            "Bottom-layer panels c and d: TR/TL at Gamma {HIGH_GAMMA}, and TR/TL with hard x walls (the side walls' \
             frictionless law) at Gamma {DRIFT_GAMMA}; the walled box keeps every site of the layout and grows by one \
             radius to the packing's extent (scene `particles.x_walls`; the paper does not say how its walled TR/TL were \
             cut); both checks are decided only while the layout holds (median intact fraction >= \
             {INTACT_WINDOW_FRACTION}); rules fixed before their runs."
        ),
        "Gamma set through the amplitude at f = 100 Hz on both plates, as in the paper.".into(),
    ]
}

/// `claim_rotations --help`: the checks, the sizes and the measured cost.
pub fn help() -> String {
    format!(
        "theta_alpha_i(t) = integral omega_alpha_i dt, integrated every step (sampling omega every 100 steps \
         would alias the 100 Hz motion), for {} families (label, setup, Gamma): {}.\n\n{}\n\n{} Measured: the \
         default's six theta families 103 CPU-s for their 18 runs, all its runs about 170 CPU-s (1.5 min on 2 free \
         cores); --full's six theta families 361 s of run time for their 30 runs. Ordered layouts follow --reading \
         (default {}) and carry the structure probe; a check on a layout that did not hold says so. --gammas is \
         refused: every setup runs at the paper's Gamma. {}",
        FAMILIES.len(),
        FAMILIES
            .iter()
            .map(|(l, what, g)| format!("{l} ({what}, {g})"))
            .collect::<Vec<_>>()
            .join("; "),
        harness::checks_help(&checks(&[])),
        sizes().help("seeds"),
        super::layouts::DEFAULT_READING,
        harness::resume_help(super::ROTATIONS.runs_dir())
    )
}

/// `claim_rotations`: run the sweep (or a shard), decide [`checks`], write the report. `None`
/// after a shard slice.
pub fn claim_rotations(
    cfg: &SweepConfig,
    started: std::time::Instant,
) -> Result<Option<Verdict>, StudyError> {
    let claim = &super::ROTATIONS;
    if cfg.gammas.is_some() {
        return Err(StudyError::invalid(
            "--gammas",
            "claim_rotations runs every setup at the paper's Gamma (0.85 with hard x walls, 0.7 otherwise)",
        ));
    }
    let (reading, cfg) = super::layouts::reading_config(cfg)?;
    let cfg = &cfg;
    let plan = cfg.plan(&sizes())?;
    let scenes = scenes(cfg, reading)?;
    let members = members(&scenes, &plan)?;
    let what = format!(
        "{} families x {} seeds, {} s transient + {} s measured each; reading {}",
        scenes.len(),
        plan.seeds.len(),
        plan.timing.transient,
        plan.timing.measure,
        reading.name()
    );
    let Some(harness::Complete {
        results,
        ran,
        reused,
    }) = harness::complete_dem(claim.binary, &members, cfg, claim.runs_dir(), &what)?
    else {
        return Ok(None);
    };
    let dir = cfg.report_dir(claim.binary);
    harness::write_runs_csv(&dir.join("runs.csv"), &results)?;
    let figures = write_figures(&dir, &results)?;
    let checks = checks(&results);
    let verdict = harness::finish(
        cfg,
        Finish {
            claim,
            criterion: "overall = not_reproduced if any check is, else inconclusive if any is, else reproduced; every \
                        check of ordered layouts names the state of their structure",
            checks,
            metrics: json!({"reading": reading.name(), "families": FAMILIES.iter().map(|f| json!({"label": f.0, "what": f.1, "gamma": f.2})).collect::<Vec<_>>()}),
            assumptions: assumptions(reading),
            results: &results,
            plan: &plan,
            scenes: &scenes,
            started,
            ran,
            reused,
            figures,
            tables: tables(&results),
        },
    )?;
    harness::write_records(cfg, claim.binary, &members, &results, derived)?;
    Ok(Some(verdict))
}
