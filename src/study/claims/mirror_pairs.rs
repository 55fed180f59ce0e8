//! Exact mirror runs (issue 9, item 5): a run and the run of the exact mirror image of its
//! initial state (`run.mirror_x`: `x -> lo + hi - x`, `v_x`, `w_y`, `w_z` negated, after the
//! build and the settle).
//!
//! Physics is mirror-symmetric, so the mirrored run is the mirror image of the first one for as
//! long as floating-point rounding (which the mirror does not commute with) has not been
//! amplified by the chaotic dynamics; [`divergence`] measures when that is (the first inexact
//! step and a 1e-10 m horizon). Past that horizon the two runs differ microscopically: if the
//! drift were set by details that chaos scrambles, their drifts would decorrelate, and a drift
//! that reverses in every pair is one that rounding-level differences do not change.
//! [`pairs_reverse`] decides on the drifts over the intact parts of the windows, counting only
//! pairs whose horizon falls inside the transient, and reports the pairs' magnitude ratio:
//! near 1, the pair is still one realization and its mirror at the scale of the drift (not two
//! independent realizations).

use super::rules::SIGNIFICANCE_K;
use super::run::{intact_estimate, RunResult};
use crate::build::{build_valid, BuildOptions};
use crate::scene::Scene;
use crate::study::error::StudyError;
use crate::verdict::{Check, Verdict};
use serde::{Deserialize, Serialize};
use serde_json::json;

/// The mirror residual at which a mirrored run counts as no longer the mirror image, m (the
/// horizon of the LAMMPS cross-check, `crosscheck::CHAOS_THRESHOLD`).
pub const MIRROR_HORIZON_M: f64 = 1e-10;

/// Pairs whose drifts both exceed this many block errors are compared.
pub const PAIR_SIGNIFICANCE_K: f64 = SIGNIFICANCE_K;

/// Reproduced when at least this fraction of the compared pairs reverses; not reproduced below
/// [`PAIRS_FAIL_FRACTION`]; in between inconclusive.
pub const PAIRS_PASS_FRACTION: f64 = 0.9;

/// See [`PAIRS_PASS_FRACTION`].
pub const PAIRS_FAIL_FRACTION: f64 = 0.5;

/// At least this many compared pairs are needed for a verdict.
pub const PAIRS_MIN: usize = 3;

/// How a run and its exact mirror image drift apart.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Divergence {
    /// Steps compared.
    pub steps: Vec<u64>,
    /// Largest mirror residual over the grains at each compared step,
    /// `max_k |u_b - (lo + hi - u_a)|` on the unwrapped x, together with `|z_b - z_a|`, m.
    pub residual: Vec<f64>,
    /// The first step with a non-zero residual (the runs are exact mirror images, bit for bit,
    /// before it).
    pub first_inexact_step: Option<u64>,
    /// The first step with a residual above [`MIRROR_HORIZON_M`].
    pub horizon_step: Option<u64>,
    /// Time step, s.
    pub dt: f64,
}

impl Divergence {
    /// The horizon in seconds (`None`: not reached in the steps compared).
    pub fn horizon_seconds(&self) -> Option<f64> {
        self.horizon_step.map(|s| s as f64 * self.dt)
    }
}

/// Run `scene` and its mirrored twin (`run.mirror_x` toggled on) for `steps`, comparing them
/// at every step and keeping the residual every `every` steps (and at the first inexact step
/// and the horizon). Both are built on one thread; the twin's initial state is the exact
/// mirror of the first's.
pub fn divergence(
    scene: &Scene,
    file: &str,
    steps: u64,
    every: u64,
) -> Result<Divergence, StudyError> {
    let mut twin = scene.clone();
    twin.run.mirror_x = true;
    let opts = BuildOptions {
        threads: 1,
        ..BuildOptions::default()
    };
    let va = scene.validate(file)?;
    let vb = twin.validate(file)?;
    let mut a = build_valid(&va, &opts)?;
    let mut b = build_valid(&vb, &opts)?;
    let g = va.geom();
    let per = g.periods();
    // the mirror's own constant (`mirrored_x`: x -> 2 x_lo + L - x), so that a bit-exact
    // mirror has a residual of exactly zero
    let centre2 = 2.0 * g.lo[0] + per[0];
    let residual = |a: &crate::engine::Simulation, b: &crate::engine::Simulation| {
        let mut m = 0.0f64;
        for k in 0..a.state.len() {
            let ua = a.state.unwrapped(k, per);
            let ub = b.state.unwrapped(k, per);
            m = m.max((ub[0] - (centre2 - ua[0])).abs());
            m = m.max((ub[2] - ua[2]).abs());
        }
        m
    };
    let every = every.max(1);
    let r0 = residual(&a, &b);
    let mut out = Divergence {
        steps: vec![0],
        residual: vec![r0],
        first_inexact_step: (r0 > 0.0).then_some(0),
        horizon_step: (r0 > MIRROR_HORIZON_M).then_some(0),
        dt: a.dt,
    };
    // compared at every step (a few operations per grain against a force evaluation), stored
    // every `every` steps and at the first inexact step and the horizon
    for step in 1..=steps {
        a.run(1)?;
        b.run(1)?;
        let r = residual(&a, &b);
        let first = r > 0.0 && out.first_inexact_step.is_none();
        let horizon = r > MIRROR_HORIZON_M && out.horizon_step.is_none();
        if first {
            out.first_inexact_step = Some(step);
        }
        if horizon {
            out.horizon_step = Some(step);
        }
        if first || horizon || step % every == 0 || step == steps {
            out.steps.push(step);
            out.residual.push(r);
        }
    }
    Ok(out)
}

/// One exact mirror pair's drifts over the intact parts of the windows, `(mean, block se)`,
/// m/s (`None` where a run's structure did not hold long enough, [`intact_estimate`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairDrift {
    /// The seed of both runs.
    pub seed: u64,
    /// The original run's drift.
    pub drift: Option<(f64, f64)>,
    /// The mirrored run's drift.
    pub mirror: Option<(f64, f64)>,
}

/// The drifts of exact mirror pairs, in the originals' order.
pub fn pair_drifts(runs: &[RunResult], mirrored: &[RunResult]) -> Vec<PairDrift> {
    runs.iter()
        .map(|r| {
            let m = mirrored
                .iter()
                .find(|m| m.seed == r.seed && m.gamma.to_bits() == r.gamma.to_bits());
            PairDrift {
                seed: r.seed,
                drift: intact_estimate(r),
                mirror: m.and_then(intact_estimate),
            }
        })
        .collect()
}

/// Exact mirror pairs reverse their drift: among the pairs in which both runs drift
/// significantly over the intact parts of their windows (`|mean| > PAIR_SIGNIFICANCE_K` block
/// errors), the fraction with opposite signs. Counted only when the mirror horizon (measured on
/// one pair, [`divergence`]) is shorter than the transient, so that the compared windows are
/// past it: the two runs are then independent realizations of mirror-image packings and a
/// reversal shows the structure setting the drift. Reproduced at a fraction `>=
/// PAIRS_PASS_FRACTION` with at least [`PAIRS_MIN`] pairs, not reproduced below
/// `PAIRS_FAIL_FRACTION`, otherwise inconclusive (also with fewer pairs or without a horizon
/// inside the transient). Value: the fraction.
pub fn pairs_reverse(
    runs: &[RunResult],
    mirrored: &[RunResult],
    div: &Divergence,
    transient: f64,
) -> Check {
    let pairs = pair_drifts(runs, mirrored);
    let sig = |e: &Option<(f64, f64)>| e.is_some_and(|(m, s)| m.abs() > PAIR_SIGNIFICANCE_K * s);
    let compared: Vec<&PairDrift> = pairs
        .iter()
        .filter(|p| sig(&p.drift) && sig(&p.mirror))
        .collect();
    let reversed = compared
        .iter()
        .filter(|p| {
            let (a, b) = (p.drift.map_or(0.0, |x| x.0), p.mirror.map_or(0.0, |x| x.0));
            a * b < 0.0
        })
        .count();
    let frac = if compared.is_empty() {
        f64::NAN
    } else {
        reversed as f64 / compared.len() as f64
    };
    // |mirror drift| / |drift| of the compared pairs: near 1 when the two runs, although past
    // the microscopic horizon, are still one realization and its mirror at the scale of the
    // drift (the horizon is a 1e-10 m residual, not a macroscopic decorrelation)
    let ratios: Vec<f64> = compared
        .iter()
        .filter_map(|p| Some((p.mirror?.0 / p.drift?.0).abs()))
        .collect();
    let median_ratio = crate::util::stats::median(&ratios);
    let past = div.horizon_seconds().is_some_and(|h| h < transient);
    let verdict = if !past || compared.len() < PAIRS_MIN {
        Verdict::Inconclusive
    } else {
        Verdict::from_lower_bound(frac, PAIRS_PASS_FRACTION, PAIRS_FAIL_FRACTION)
    };
    Check {
        name: "exact_mirror_pairs_reverse".into(),
        statement: "when the defect configuration is mirrored with respect to the z-axis <Vx_cm> changes \
                    its sign: a run and the run of the exact mirror image of its initial state, past the \
                    horizon where rounding makes them independent, drift in opposite directions"
            .into(),
        criterion: format!(
            "pairs (run, exact mirror of its initial state) at the plate Gamma where both drift over the \
             intact part (|mean| > {PAIR_SIGNIFICANCE_K} block se): fraction with opposite signs; \
             reproduced if >= {PAIRS_PASS_FRACTION} with >= {PAIRS_MIN} pairs, not_reproduced if < \
             {PAIRS_FAIL_FRACTION}, else inconclusive; inconclusive also when the mirror horizon \
             (residual > {MIRROR_HORIZON_M} m) is not inside the transient; value = fraction"
        ),
        verdict,
        value: frac,
        details: json!({
            "pairs": pairs.iter().map(|p| json!({"seed": p.seed,
                "drift": p.drift.map(|x| x.0), "drift_se": p.drift.map(|x| x.1),
                "mirror_drift": p.mirror.map(|x| x.0), "mirror_drift_se": p.mirror.map(|x| x.1)}))
                .collect::<Vec<_>>(),
            "compared": compared.len(),
            "reversed": reversed,
            "horizon_step": div.horizon_step,
            "horizon_seconds": div.horizon_seconds(),
            "first_inexact_step": div.first_inexact_step,
            "transient_seconds": transient,
            "median_magnitude_ratio": median_ratio,
            "note": "the horizon is microscopic (a 1e-10 m residual); a magnitude ratio near 1 says the pair is still one realization and its mirror at the scale of the drift, so a reversal shows that the drift does not depend on rounding-level differences, not that the two runs are independent realizations",
        }),
    }
}
