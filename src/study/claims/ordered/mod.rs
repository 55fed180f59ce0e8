//! Decision rules of `claim_symmetry` and `claim_mirror` (paper Fig. 2c-d, section "Effect of
//! symmetries"), as functions of the combined [`Point`]s of the ordered packings; the sweep the
//! two claims share ([`run_sweep`]), its figures, and the claims themselves
//! ([`claim_symmetry`], [`claim_mirror`]).
//!
//! Every threshold is a named constant here, fixed before any run. Layout labels are the
//! [`crate::model::lattice::Layout`] keys: `fc`, `sd`, `bl`, `br`, `tl`, `tr`.

/// The default reading, defined in [`super::layouts`]; re-exported here because the committed
/// reports (claim_scaling's notes) name it by this path.
pub use super::layouts::DEFAULT_READING;
use super::layouts::{reading_config, LAYOUTS};
use super::rules::{NULL_FAIL_K, SIGNIFICANCE_K};
use super::run::{find, Point};
use super::run::{PLATE_GAMMA, SAMPLE_SECONDS};
use crate::study::error::StudyError;
use crate::verdict::{Check, Verdict};
use serde_json::json;

pub mod mirror_pairs;
pub mod plate_profile;

/// The mirror-symmetric layouts (no drift expected).
pub const SYMMETRIC: [&str; 2] = ["fc", "sd"];
/// The asymmetric layouts (drift expected at low `Gamma`).
pub const ASYMMETRIC: [&str; 4] = ["bl", "br", "tl", "tr"];
/// Pairs related by `x -> -x` (the paper's "mirrored with respect to the z-axis").
pub const Z_MIRROR_PAIRS: [(&str, &str); 2] = [("bl", "br"), ("tl", "tr")];
/// Pairs related by the reflection through the horizontal mid-plane (the paper's "reflection
/// with respect to x").
pub const X_REFLECTION_PAIRS: [(&str, &str); 2] = [("bl", "tl"), ("br", "tr")];

/// "Low Gamma" for the drift of asymmetric layouts: `Gamma <= LOW_GAMMA_MAX`, below the
/// sign-change window of Fig. 2d.
pub const LOW_GAMMA_MAX: f64 = 0.8;
/// The window of Fig. 2d where the sign of the drift changes at fixed layout.
pub const ZOOM: (f64, f64) = (0.8, 1.05);
/// Mirror pairs must have magnitude ratio within `[1 / MIRROR_RATIO_MAX, MIRROR_RATIO_MAX]`.
pub const MIRROR_RATIO_MAX: f64 = 2.0;
/// A pass fraction of the mirror test at or above this (but below 1) is inconclusive, below it
/// not reproduced.
pub const MIRROR_INCONCLUSIVE_FRACTION: f64 = 0.75;

fn gammas(points: &[Point]) -> Vec<f64> {
    let mut g: Vec<f64> = points.iter().map(|p| p.gamma).collect();
    g.sort_by(f64::total_cmp);
    g.dedup();
    g
}

fn point_json(p: &Point) -> serde_json::Value {
    json!({"layout": p.label, "gamma": p.gamma, "mean": p.mean, "se": p.se, "z": p.z()})
}

/// FC and SD: `|<V_x^CM>| <= 3 se` at every `Gamma`. Reproduced when all are, not reproduced
/// when any exceeds `NULL_FAIL_K` standard errors, otherwise inconclusive. Value: largest `z`.
pub fn symmetric_no_drift(points: &[Point]) -> Check {
    let sel: Vec<&Point> = points
        .iter()
        .filter(|p| SYMMETRIC.contains(&p.label.as_str()))
        .collect();
    let zmax = sel.iter().map(|p| p.z()).fold(f64::NAN, f64::max);
    let verdict = if sel.is_empty() {
        Verdict::Inconclusive
    } else {
        Verdict::from_upper_bound(zmax, SIGNIFICANCE_K, NULL_FAIL_K)
    };
    Check {
        name: "symmetric_layouts_no_drift".into(),
        statement: "Net drifts are never observed in the FC and SD cases".into(),
        criterion: format!(
            "for FC and SD at every Gamma, |<Vx_cm>| <= {SIGNIFICANCE_K} se: reproduced if all, \
             not_reproduced if any > {NULL_FAIL_K} se, else inconclusive; value = largest |mean|/se"
        ),
        verdict,
        value: zmax,
        details: json!({"points": sel.iter().map(|p| point_json(p)).collect::<Vec<_>>()}),
    }
}

/// BL, BR, TL, TR at every `Gamma <= LOW_GAMMA_MAX`: significant drift. Reproduced when all
/// such points are significant, not reproduced when fewer than half are, otherwise
/// inconclusive (also when the grid has no low `Gamma`). Value: the significant fraction.
pub fn asymmetric_drift(points: &[Point]) -> Check {
    let sel: Vec<&Point> = points
        .iter()
        .filter(|p| ASYMMETRIC.contains(&p.label.as_str()) && p.gamma <= LOW_GAMMA_MAX)
        .collect();
    let sig = sel.iter().filter(|p| p.significant()).count();
    let frac = if sel.is_empty() {
        f64::NAN
    } else {
        sig as f64 / sel.len() as f64
    };
    Check {
        name: "asymmetric_layouts_drift".into(),
        statement: "for all asymmetric configurations net drifts are observed".into(),
        criterion: format!(
            "BL, BR, TL, TR at every grid Gamma <= {LOW_GAMMA_MAX}: |<Vx_cm>| > {SIGNIFICANCE_K} se; \
             reproduced if all, not_reproduced if fewer than half, else inconclusive; value = \
             significant fraction"
        ),
        verdict: Verdict::from_lower_bound(frac, 1.0, 0.5),
        value: frac,
        details: json!({"points": sel.iter().map(|p| point_json(p)).collect::<Vec<_>>()}),
    }
}

/// The smallest grid `Gamma` from which on no asymmetric layout drifts significantly (`None`
/// if some layout still drifts at the largest `Gamma`). Reported, not decided: beyond about
/// `Gamma = 1.2` the drifts are small against the noise, so "vanishes" here means "not
/// resolved by this sweep".
pub fn vanishing_gamma(points: &[Point]) -> Option<f64> {
    let gs = gammas(points);
    let drifting = |g: f64| {
        ASYMMETRIC
            .iter()
            .any(|l| find(points, l, g).is_some_and(|p| p.significant()))
    };
    let mut out = None;
    for &g in gs.iter().rev() {
        if drifting(g) {
            break;
        }
        out = Some(g);
    }
    out
}

/// z-mirror: for BL/BR and TL/TR at each `Gamma` where both drift significantly, opposite
/// signs and magnitude ratio within `[1/2, 2]`. Reproduced when every such point passes (and
/// there is at least one), inconclusive when none qualifies or the pass fraction is at least
/// `MIRROR_INCONCLUSIVE_FRACTION`, not reproduced below. Value: the pass fraction.
pub fn z_mirror_reverses(points: &[Point]) -> Check {
    let mut rows = Vec::new();
    let (mut qual, mut pass) = (0usize, 0usize);
    for g in gammas(points) {
        for (a, b) in Z_MIRROR_PAIRS {
            let (Some(pa), Some(pb)) = (find(points, a, g), find(points, b, g)) else {
                continue;
            };
            let both = pa.significant() && pb.significant();
            let ratio = pa.mean.abs() / pb.mean.abs();
            let ok = pa.mean * pb.mean < 0.0
                && (1.0 / MIRROR_RATIO_MAX..=MIRROR_RATIO_MAX).contains(&ratio);
            if both {
                qual += 1;
                pass += ok as usize;
            }
            rows.push(
                json!({"pair": format!("{a}/{b}"), "gamma": g, "mean_a": pa.mean,
                "se_a": pa.se, "mean_b": pb.mean, "se_b": pb.se, "ratio": ratio,
                "both_significant": both, "pass": both && ok}),
            );
        }
    }
    let frac = if qual == 0 {
        f64::NAN
    } else {
        pass as f64 / qual as f64
    };
    Check {
        name: "z_mirror_reverses_drift".into(),
        statement: "when the defect configuration is mirrored with respect to the z-axis (BL -> BR, \
                    TR -> TL), <Vx_cm> changes its sign remaining with comparable magnitude"
            .into(),
        criterion: format!(
            "pairs BL/BR, TL/TR at each Gamma where both |mean| > {SIGNIFICANCE_K} se: opposite signs \
             and |a|/|b| in [{}, {MIRROR_RATIO_MAX}]; reproduced if all pass (>= 1 pair), \
             inconclusive if none qualifies or pass fraction >= {MIRROR_INCONCLUSIVE_FRACTION}, else \
             not_reproduced; value = pass fraction",
            1.0 / MIRROR_RATIO_MAX
        ),
        verdict: Verdict::from_lower_bound(frac, 1.0, MIRROR_INCONCLUSIVE_FRACTION),
        value: frac,
        details: json!({"qualifying": qual, "passing": pass, "pairs": rows}),
    }
}

/// x-reflection: for BL/TL and BR/TR at each `Gamma` where both drift significantly, count the
/// sign reversals and the magnitude changes (`||a| - |b|| > 3 sqrt(se_a^2 + se_b^2)`).
/// Reproduced when reversals are fewer than half of the qualifying points ("the sign reverses
/// just for a few values") and the magnitude changes at at least half of them; inconclusive
/// with fewer than two qualifying points; otherwise not reproduced. Value: reversal fraction.
pub fn x_reflection(points: &[Point]) -> Check {
    let mut rows = Vec::new();
    let (mut qual, mut rev, mut mag) = (0usize, 0usize, 0usize);
    for g in gammas(points) {
        for (a, b) in X_REFLECTION_PAIRS {
            let (Some(pa), Some(pb)) = (find(points, a, g), find(points, b, g)) else {
                continue;
            };
            let both = pa.significant() && pb.significant();
            let reversed = pa.mean * pb.mean < 0.0;
            let changed = (pa.mean.abs() - pb.mean.abs()).abs()
                > SIGNIFICANCE_K * (pa.se * pa.se + pb.se * pb.se).sqrt();
            if both {
                qual += 1;
                rev += reversed as usize;
                mag += changed as usize;
            }
            rows.push(
                json!({"pair": format!("{a}/{b}"), "gamma": g, "mean_a": pa.mean,
                "se_a": pa.se, "mean_b": pb.mean, "se_b": pb.se, "both_significant": both,
                "sign_reversed": reversed, "magnitude_changed": changed}),
            );
        }
    }
    let (rev_frac, mag_frac) = if qual == 0 {
        (f64::NAN, f64::NAN)
    } else {
        (rev as f64 / qual as f64, mag as f64 / qual as f64)
    };
    let verdict = if qual < 2 {
        Verdict::Inconclusive
    } else if rev_frac < 0.5 && mag_frac >= 0.5 {
        Verdict::Reproduced
    } else {
        Verdict::NotReproduced
    };
    Check {
        name: "x_reflection_changes_magnitude".into(),
        statement: "a reflection of the configuration with respect to x always changes the magnitude \
                    of the drift but the sign reverses just for a few values of Gamma"
            .into(),
        criterion: format!(
            "pairs BL/TL, BR/TR at each Gamma where both |mean| > {SIGNIFICANCE_K} se: reproduced if \
             sign reversals < 1/2 of them and magnitude changes (> {SIGNIFICANCE_K} combined se) at \
             >= 1/2; inconclusive with < 2 qualifying points; else not_reproduced; value = reversal \
             fraction"
        ),
        verdict,
        value: rev_frac,
        details: json!({"qualifying": qual, "reversed": rev, "magnitude_changed": mag,
            "magnitude_changed_fraction": mag_frac, "pairs": rows}),
    }
}

/// Sign changes of `<V_x^CM>` with `Gamma` at fixed layout, counted over the significant
/// points in order of `Gamma`.
pub fn sign_changes(points: &[Point], label: &str, range: (f64, f64)) -> usize {
    let mut seq: Vec<&Point> = points
        .iter()
        .filter(|p| p.label == label && p.gamma >= range.0 && p.gamma <= range.1)
        .filter(|p| p.significant())
        .collect();
    seq.sort_by(|a, b| a.gamma.total_cmp(&b.gamma));
    seq.windows(2)
        .filter(|w| w[0].mean * w[1].mean < 0.0)
        .count()
}

/// Fig. 2d: multiple sign inversions in `0.8 <= Gamma <= 1.05` at fixed layout. Reproduced
/// when some asymmetric layout changes sign at least twice; not reproduced at no change although
/// some layout has at least three significant points in the window; otherwise inconclusive (one
/// change, or a grid too coarse or too noisy to show two). Value: the largest count.
pub fn sign_inversions(points: &[Point]) -> Check {
    let counts: Vec<(String, usize)> = ASYMMETRIC
        .iter()
        .map(|l| (l.to_string(), sign_changes(points, l, ZOOM)))
        .collect();
    let best = counts.iter().map(|c| c.1).max().unwrap_or(0);
    // Two changes need at least three significant points of one layout in the window.
    let resolvable = ASYMMETRIC.iter().any(|l| {
        points
            .iter()
            .filter(|p| p.label == *l && p.gamma >= ZOOM.0 && p.gamma <= ZOOM.1)
            .filter(|p| p.significant())
            .count()
            >= 3
    });
    let verdict = match best {
        _ if best >= 2 => Verdict::Reproduced,
        0 if resolvable => Verdict::NotReproduced,
        _ => Verdict::Inconclusive,
    };
    let grid: Vec<f64> = gammas(points)
        .into_iter()
        .filter(|g| *g >= ZOOM.0 && *g <= ZOOM.1)
        .collect();
    Check {
        name: "sign_inversions_with_gamma".into(),
        statement: "a variation of Gamma keeping the same layout of defects brings to multiple \
                    inversions of sgn(<Vx_cm>) in the region 0.8 <= Gamma <= 1.05"
            .into(),
        criterion: format!(
            "per asymmetric layout, sign changes between consecutive significant (> {SIGNIFICANCE_K} se) \
             points in {} <= Gamma <= {}: reproduced if some layout has >= 2; not_reproduced at 0 if \
             some layout has >= 3 significant points there; else inconclusive; value = largest count",
            ZOOM.0, ZOOM.1
        ),
        verdict,
        value: best as f64,
        details: json!({"grid": grid, "counts": counts}),
    }
}

/// The scene file of an ordered layout: `quasi2d_ordered_<layout>`.
pub fn scene_name(layout: &str) -> String {
    format!("quasi2d_ordered_{layout}")
}

/// The step of the full sweep's grid inside [`ZOOM`] (Fig. 2d's window), where the sign of the
/// drift is said to change several times.
pub const FULL_ZOOM_STEP: f64 = 0.025;

/// Realizations of the full sweep at the `Gamma` inside [`ZOOM`] (elsewhere the plan's
/// seeds, five).
pub const FULL_ZOOM_SEEDS: usize = 10;

/// The `Gamma` of the full sweep below [`ZOOM`] where the default reading's asymmetric layouts
/// stay intact (report/explore_layouts/): `report/RULES_V2.md` 6.1.
pub const FULL_LOW_GAMMAS: [f64; 2] = [0.6, 0.7];

/// Realizations of the full sweep at [`FULL_LOW_GAMMAS`] (`report/RULES_V2.md` 6.1, fixed before
/// the runs: 15 per layout, was the plan's 5): more seeds shrink the points' errors by sqrt(3)
/// where the structure holds and the drift states are decided.
pub const FULL_LOW_SEEDS: usize = 15;

/// The full sweep's grid inside [`ZOOM`]: `0.8, 0.825, ..., 1.05`.
pub fn full_zoom_gammas() -> Vec<f64> {
    let n = ((ZOOM.1 - ZOOM.0) / FULL_ZOOM_STEP).round() as usize;
    (0..=n)
        .map(|k| ((ZOOM.0 + k as f64 * FULL_ZOOM_STEP) * 1000.0).round() / 1000.0)
        .collect()
}

/// The quick default's `Gamma` grid, chosen by [`quick_gammas`] (issue 30 item 2) from the
/// committed full result of `claim_mirror` (`report/claim_mirror/summary.json`, the default
/// reading): the full grid's `Gamma` where every asymmetric layout has an intact point (0.6, 0.7),
/// and the next one of the full grid above them (0.8), where they break, to show the break.
/// `tests/claims_dem.rs` checks that the rule applied to the committed result gives this grid,
/// so a new full result that moves the survival limit fails the test until the grid follows.
pub const QUICK_GAMMAS: [f64; 3] = [0.6, 0.7, 0.8];

/// The rule behind [`QUICK_GAMMAS`]; it reads the structure only, never a drift or a verdict:
/// from a full sweep's grid `full_grid` and its intact points `intact` (`(layout,
/// Gamma)` pairs, [`super::run::intact_points`]), keep every `Gamma` of the grid at which all
/// of [`ASYMMETRIC`] have an intact point (the checks of both ordered claims decide only on
/// intact points), then add the smallest grid `Gamma` above the largest kept one (the survival
/// limit: the quick job shows the break). Empty when no `Gamma` qualifies.
pub fn quick_gammas(full_grid: &[f64], intact: &[(String, f64)]) -> Vec<f64> {
    let mut grid = full_grid.to_vec();
    grid.sort_by(f64::total_cmp);
    grid.dedup();
    let held = |g: f64| {
        ASYMMETRIC.iter().all(|l| {
            intact
                .iter()
                .any(|(m, h)| m == l && h.to_bits() == g.to_bits())
        })
    };
    let mut out: Vec<f64> = grid.iter().copied().filter(|&g| held(g)).collect();
    if let Some(&top) = out.last() {
        if let Some(&next) = grid.iter().find(|&&g| g > top) {
            out.push(next);
        }
    }
    out
}

/// Sizes of the ordered-packing sweeps, shared by `claim_symmetry` and `claim_mirror` so that
/// their runs coincide and are computed once. Default: `Gamma` in [`QUICK_GAMMAS`] with
/// [`QUICK_SEEDS`] velocity seeds and the full sweep's windows (1 s transient, 20 s measured in
/// 1 s blocks), so that every quick run is one of the full sweep's runs (same key, same bits:
/// the quick job checks them run by run against the committed records). Full: the paper's grid
/// 0.6-3.0 with the zoom 0.8-1.05 in steps of [`FULL_ZOOM_STEP`] ([`FULL_ZOOM_SEEDS`] seeds
/// there, [`FULL_LOW_SEEDS`] at [`FULL_LOW_GAMMAS`], 5 elsewhere), 20 s measured.
pub fn sizes() -> super::harness::Sizes {
    let timing = super::run::Timing {
        transient: 1.0,
        measure: 20.0,
        block: 1.0,
        sample: SAMPLE_SECONDS,
    };
    super::harness::Sizes {
        gammas: QUICK_GAMMAS.to_vec(),
        seeds: QUICK_SEEDS,
        timing,
        full_gammas: [0.6, 0.7]
            .into_iter()
            .chain(full_zoom_gammas())
            .chain([1.25, 1.5, 2.0, 2.5, 3.0])
            .collect(),
        full_seeds: 5,
        full_timing: timing,
    }
}

/// A finished ordered-packing sweep.
pub struct Sweep {
    /// The reading the layouts follow.
    pub reading: super::layouts::Candidate,
    /// The plan (inside [`ZOOM`] a full sweep has [`FULL_ZOOM_SEEDS`] seeds).
    pub plan: super::harness::Plan,
    /// The layouts' scenes.
    pub scenes: Vec<(String, crate::scene::Scene)>,
    /// Every member, in order.
    pub members: Vec<super::run::DemRun>,
    /// Every run, in member order.
    pub results: Vec<super::run::RunResult>,
    /// Points over the whole measured windows.
    pub points: Vec<Point>,
    /// Points over the intact parts of the windows (only where the structure held,
    /// [`super::run::intact_point`]): the ones the checks decide on.
    pub intact: Vec<Point>,
    /// Runs run now and reused.
    pub ran: usize,
    /// Runs reused.
    pub reused: usize,
}

/// Velocity seeds of the quick default at each of its `Gamma` (issue 30: about 3 minutes of
/// sweep on 2 cores): the fewest runs an intact point needs ([`super::rules::MIN_INTACT_RUNS`]),
/// fixed by the rules before any quick result was read (was 5, and 3 at the break point: 258 s
/// of sweep, 1.4 times the budget). The full sweep's first seeds, so every quick run is a run of
/// the committed full result.
pub const QUICK_SEEDS: usize = super::rules::MIN_INTACT_RUNS;

/// How many realizations an ordered sweep runs at each `Gamma`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeedPolicy {
    /// The plan's seeds at every `Gamma`.
    Plan,
    /// [`FULL_ZOOM_SEEDS`] inside [`ZOOM`] and [`FULL_LOW_SEEDS`] at [`FULL_LOW_GAMMAS`] (a full
    /// sweep without a `--gammas` override).
    FullZoom,
}

impl SeedPolicy {
    /// The policy of `cfg`: [`SeedPolicy::FullZoom`] for `--full` without `--gammas`,
    /// otherwise [`SeedPolicy::Plan`].
    pub fn of(cfg: &super::harness::SweepConfig) -> SeedPolicy {
        if cfg.full && cfg.gammas.is_none() {
            SeedPolicy::FullZoom
        } else {
            SeedPolicy::Plan
        }
    }

    /// The seeds of `plan` at `gamma`.
    pub fn seeds(self, plan: &super::harness::Plan, gamma: f64) -> Vec<u64> {
        let first = plan.seeds.first().copied().unwrap_or(1);
        match self {
            SeedPolicy::FullZoom
                if (ZOOM.0..=ZOOM.1).contains(&gamma) && FULL_ZOOM_SEEDS > plan.seeds.len() =>
            {
                (0..FULL_ZOOM_SEEDS as u64).map(|i| first + i).collect()
            }
            SeedPolicy::FullZoom
                if FULL_LOW_GAMMAS.contains(&gamma) && FULL_LOW_SEEDS > plan.seeds.len() =>
            {
                (0..FULL_LOW_SEEDS as u64).map(|i| first + i).collect()
            }
            _ => plan.seeds.clone(),
        }
    }
}

/// The members of an ordered sweep: every layout, `Gamma` and seed, the seeds per `Gamma` by
/// `policy`.
pub fn members(
    scenes: &[(String, crate::scene::Scene)],
    plan: &super::harness::Plan,
    policy: SeedPolicy,
) -> Result<Vec<super::run::DemRun>, StudyError> {
    let mut out = Vec::new();
    for (label, scene) in scenes {
        for &g in &plan.gammas {
            let probes = super::run::Probes {
                plate: g == PLATE_GAMMA,
                structure: true,
                ..Default::default()
            };
            for s in policy.seeds(plan, g) {
                out.push(
                    super::run::DemRun::new(label, scene, g, s, plan.timing, probes)
                        .map_err(StudyError::Claim)?,
                );
            }
        }
    }
    Ok(out)
}

/// The plan of `cfg` and the six layouts' scenes of `reading`
/// ([`super::layouts::layout_scenes`]), in the order of [`LAYOUTS`].
pub fn reading_scenes(
    cfg: &super::harness::SweepConfig,
    reading: super::layouts::Candidate,
) -> Result<(super::harness::Plan, Vec<(String, crate::scene::Scene)>), StudyError> {
    Ok((
        cfg.plan(&sizes())?,
        super::layouts::layout_scenes(cfg, reading)?,
    ))
}

/// Run (or resume, or merge) the sweep of the six layouts of `reading` shared by
/// `claim_symmetry` and `claim_mirror`; `None` after a `--shard` slice. Progress and the size go
/// to stderr.
pub fn run_sweep(
    claim: &str,
    cfg: &super::harness::SweepConfig,
    reading: super::layouts::Candidate,
) -> Result<Option<Sweep>, StudyError> {
    let (plan, scenes) = reading_scenes(cfg, reading)?;
    let policy = SeedPolicy::of(cfg);
    let members = members(&scenes, &plan, policy)?;
    eprintln!(
        "{claim}: {} runs (reading {}: {} layouts x {} Gamma x {} seeds{}, {} s transient + {} s measured each)",
        members.len(),
        reading.name(),
        LAYOUTS.len(),
        plan.gammas.len(),
        plan.seeds.len(),
        match policy {
            SeedPolicy::FullZoom =>
                format!(
                    " ({FULL_ZOOM_SEEDS} inside {} <= Gamma <= {}, {FULL_LOW_SEEDS} at {FULL_LOW_GAMMAS:?})",
                    ZOOM.0, ZOOM.1
                ),
            SeedPolicy::Plan => String::new(),
        },
        plan.timing.transient,
        plan.timing.measure
    );
    let Some((results, ran, reused)) =
        super::harness::run_or_records(claim, &members, cfg, "ordered")?.into_complete(claim)
    else {
        return Ok(None);
    };
    Ok(Some(Sweep {
        reading,
        points: super::run::points(&results),
        intact: super::run::intact_points(&results),
        plan,
        scenes,
        members,
        results,
        ran,
        reused,
    }))
}

/// The per-run records of `sweep` (every member, in order) and of the runs of `pairs` that are
/// not the sweep's own (the mirrored runs, and originals of seeds the sweep does not run), by
/// key: what `runs_v2.jsonl` holds (`report/RULES_V2.md` section 8). The pairs' divergence is in
/// the summary (`metrics.mirror_divergence`), not a record.
pub fn records(
    sweep: &Sweep,
    pairs: Option<(&[super::run::DemRun], &MirrorPairs)>,
) -> Vec<super::run::RunRecord> {
    use super::run::RunRecord;
    let mut out: Vec<RunRecord> = sweep
        .members
        .iter()
        .zip(&sweep.results)
        .map(|(m, r)| RunRecord::of(m, r))
        .collect();
    if let Some((members, p)) = pairs {
        for (m, r) in members.iter().zip(p.originals.iter().chain(&p.mirrored)) {
            if !out.iter().any(|x| x.key == m.key()) {
                out.push(RunRecord::of(m, r));
            }
        }
    }
    out
}

/// Write `points.csv`, `runs.csv`, `fig2c.png` (all layouts, all `Gamma`), `fig2d.png` (the
/// zoom) and the plate figures into `dir`; returns the plate metrics and every figure with its
/// caption.
pub fn write_outputs(
    dir: &std::path::Path,
    sweep: &Sweep,
) -> Result<(serde_json::Value, Vec<(String, String)>), StudyError> {
    use super::harness;
    harness::write_points_csv(&dir.join("points.csv"), &sweep.points)?;
    harness::write_runs_csv(&dir.join("runs.csv"), &sweep.results)?;
    for (pts, suffix, what) in [
        (&sweep.intact, "", "intact parts of the windows"),
        (&sweep.points, "_whole", "whole windows"),
    ] {
        harness::save(
            &harness::drift_figure(
                &format!("Fig. 2c: drift of the ordered packings, {what} (error bars: 1 se)"),
                pts,
                &LAYOUTS,
                f64::NEG_INFINITY,
                f64::INFINITY,
            ),
            dir,
            &format!("fig2c{suffix}.png"),
        )?;
        harness::save(
            &harness::drift_figure(
                &format!("Fig. 2d: zoom on 0.8 <= Gamma <= 1.05, {what}"),
                pts,
                &LAYOUTS,
                ZOOM.0,
                ZOOM.1,
            ),
            dir,
            &format!("fig2d{suffix}.png"),
        )?;
    }
    let (plate, plate_figs) = harness::plate_outputs(&sweep.results, dir, "fig3")?;
    let mut figs = figures();
    figs.extend(plate_figs);
    Ok((plate, figs))
}

/// The assumptions both ordered claims state.
pub fn assumptions(reading: super::layouts::Candidate) -> Vec<String> {
    vec![
        format!(
            "Layouts of reading {} ({}); the paper's Fig. 1 images are not in the LaTeX source, the \
             readings and the rule that selects one are in report/packings/README.md and \
             report/explore_layouts/.",
            reading.name(),
            reading.reading.description()
        ),
        "Decided on the intact parts of the windows (structure probe every 0.05 s; a run counts \
         when its layout held >= 2 s of the window, a point needs >= 3 such runs); the whole-window \
         results are shown beside."
            .into(),
        "Standard error of a point: the larger of (spread over seeds) / sqrt(n) and the pooled block \
         errors of the runs."
            .into(),
        "Gamma set through the amplitude at f = 100 Hz on both plates, as in the paper.".into(),
        "Each run: the scene's settling (0.5 s, static walls), then a discarded vibrated transient, \
         then the measured window."
            .into(),
    ]
}

/// The drift figures of the ordered claims, with captions.
fn figures() -> Vec<(String, String)> {
    vec![
        (
            "fig2c.png".into(),
            "Fig. 2c: <Vx_cm> against Gamma for the six layouts over the intact parts of the windows (decided on; points only where the structure held), mean over the velocity seeds, error bars one standard error".into(),
        ),
        (
            "fig2d.png".into(),
            "Fig. 2d: the same, zoomed on 0.8 <= Gamma <= 1.05 where the paper sees the sign change".into(),
        ),
        (
            "fig2c_whole.png".into(),
            "Fig. 2c over the whole measured windows, whatever the structure became (not decided on)".into(),
        ),
        (
            "fig2d_whole.png".into(),
            "Fig. 2d over the whole measured windows (not decided on)".into(),
        ),
    ]
}

/// The balance test of the symmetric layouts needs at least this many runs that drift on their
/// own (fewer: inconclusive).
pub const BALANCE_MIN_RUNS: usize = 6;

/// Two-sided binomial p-value at or above this: the directions are balanced (reproduced).
pub const BALANCE_PASS_P: f64 = 0.05;

/// Two-sided binomial p-value below this: the directions are not balanced (not reproduced);
/// between the two, inconclusive.
pub const BALANCE_FAIL_P: f64 = 0.01;

/// Two-sided p-value of `k` successes in `n` fair Bernoulli trials: `min(1, 2 min(P(X <= k),
/// P(X >= k)))`, `X ~ Binomial(n, 1/2)`.
pub fn binomial_two_sided(k: u64, n: u64) -> f64 {
    use statrs::distribution::{Binomial, DiscreteCDF};
    if n == 0 {
        return 1.0;
    }
    let Ok(b) = Binomial::new(0.5, n) else {
        return f64::NAN;
    };
    let lower = b.cdf(k);
    let upper = if k == 0 { 1.0 } else { 1.0 - b.cdf(k - 1) };
    (2.0 * lower.min(upper)).min(1.0)
}

/// Each run's own drift over the intact part of its window when it counts, else `None`.
fn run_intact_z(r: &super::run::RunResult) -> Option<(f64, f64)> {
    super::run::intact_estimate(r)
}

/// FC and SD run by run: the runs that drift significantly on their own (over the intact part
/// of their window, `|mean| > SIGNIFICANCE_K` block errors) must drift in both directions alike
/// if no direction is preferred. Per symmetric layout, pooled over every `Gamma`: `k` of the `n`
/// such runs drift towards +x; two-sided binomial test against 1/2. Reproduced when every
/// layout with at least [`BALANCE_MIN_RUNS`] such runs has `p >= BALANCE_PASS_P` (and at least
/// one layout has that many), not reproduced when some layout has `p < BALANCE_FAIL_P`,
/// otherwise inconclusive. Value: the smallest p.
pub fn symmetric_directions_balanced(results: &[super::run::RunResult]) -> Check {
    let mut rows = Vec::new();
    let mut pmin = f64::NAN;
    let mut tested = 0usize;
    let mut fail = false;
    for l in SYMMETRIC {
        let sig: Vec<(f64, f64, u64)> = results
            .iter()
            .filter(|r| r.label == l)
            .filter_map(|r| run_intact_z(r).map(|(m, e)| (m, e, r.seed)))
            .filter(|(m, e, _)| m.abs() > SIGNIFICANCE_K * e)
            .collect();
        let n = sig.len() as u64;
        let k = sig.iter().filter(|x| x.0 > 0.0).count() as u64;
        let p = binomial_two_sided(k, n);
        if sig.len() >= BALANCE_MIN_RUNS {
            tested += 1;
            pmin = if pmin.is_nan() { p } else { pmin.min(p) };
            fail |= p < BALANCE_FAIL_P;
        }
        let per_gamma: Vec<serde_json::Value> = {
            let mut gs: Vec<f64> = results
                .iter()
                .filter(|r| r.label == l)
                .map(|r| r.gamma)
                .collect();
            gs.sort_by(f64::total_cmp);
            gs.dedup();
            gs.iter()
                .map(|&g| {
                    let runs: Vec<serde_json::Value> = results
                        .iter()
                        .filter(|r| r.label == l && r.gamma == g)
                        .map(|r| {
                            let (m, e) = run_intact_z(r).unwrap_or((f64::NAN, f64::NAN));
                            json!({"seed": r.seed, "whole_mean": r.vx_mean, "whole_se": r.vx_se,
                                "intact_mean": m, "intact_se": e})
                        })
                        .collect();
                    json!({"gamma": g, "runs": runs})
                })
                .collect()
        };
        rows.push(
            json!({"layout": l, "drifting_runs": n, "towards_plus_x": k, "p_two_sided": p,
            "per_gamma": per_gamma}),
        );
    }
    let verdict = if fail {
        Verdict::NotReproduced
    } else if tested > 0 && pmin >= BALANCE_PASS_P {
        Verdict::Reproduced
    } else {
        Verdict::Inconclusive
    };
    Check {
        name: "symmetric_layouts_drift_both_ways".into(),
        statement: "Net drifts are never observed in the FC and SD cases: single runs that drift do so \
                    in either direction alike"
            .into(),
        criterion: format!(
            "per FC, SD over all Gamma: runs drifting on their own (intact part, |mean| > {SIGNIFICANCE_K} \
             block se), k towards +x of n; two-sided binomial p vs 1/2: reproduced if every layout with \
             n >= {BALANCE_MIN_RUNS} has p >= {BALANCE_PASS_P} (>= 1 such layout), not_reproduced if any \
             p < {BALANCE_FAIL_P}, else inconclusive; value = smallest p"
        ),
        verdict,
        value: pmin,
        details: json!({"layouts": rows}),
    }
}

/// The checks of `claim_symmetry`, decided on the intact parts of the windows.
pub fn symmetry_checks(sw: &Sweep) -> Vec<Check> {
    vec![
        symmetric_no_drift(&sw.intact),
        asymmetric_drift(&sw.intact),
        symmetric_directions_balanced(&sw.results),
    ]
}

/// The checks of `claim_mirror`, decided on the intact parts of the windows.
pub fn mirror_checks(sw: &Sweep) -> Vec<Check> {
    vec![
        z_mirror_reverses(&sw.intact),
        x_reflection(&sw.intact),
        sign_inversions(&sw.intact),
    ]
}

/// The same checks on the whole windows (the structure not asked for), shown beside the
/// decided ones: `(name, verdict, value)`.
pub fn whole_window_checks(points: &[Point], claim: &str) -> Vec<(String, Verdict, f64)> {
    let checks = if claim == "claim_mirror" {
        vec![
            z_mirror_reverses(points),
            x_reflection(points),
            sign_inversions(points),
        ]
    } else {
        vec![symmetric_no_drift(points), asymmetric_drift(points)]
    };
    checks
        .into_iter()
        .map(|c| (c.name, c.verdict, c.value))
        .collect()
}

/// Per layout and `Gamma`: runs, runs whose structure held long enough to count
/// ([`super::run::intact_estimate`]), and the median intact fraction of the windows.
pub fn survival_rows(results: &[super::run::RunResult]) -> Vec<(String, f64, usize, usize, f64)> {
    let mut keys: Vec<(String, u64)> = Vec::new();
    for r in results {
        let k = (r.label.clone(), r.gamma.to_bits());
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    keys.into_iter()
        .map(|(l, g)| {
            let runs: Vec<&super::run::RunResult> = results
                .iter()
                .filter(|r| r.label == l && r.gamma.to_bits() == g)
                .collect();
            let fr: Vec<f64> = runs
                .iter()
                .map(|r| super::layouts::window_intact(r))
                .filter(|x| x.is_finite())
                .collect();
            (
                l,
                f64::from_bits(g),
                runs.len(),
                runs.iter()
                    .filter(|r| super::run::intact_estimate(r).is_some())
                    .count(),
                if fr.is_empty() {
                    f64::NAN
                } else {
                    crate::util::stats::median(&fr)
                },
            )
        })
        .collect()
}

/// The Markdown tables of an ordered claim's README: the structure's survival, the points
/// decided on (intact parts) and the whole-window points, and the whole-window verdicts.
pub fn tables(sw: &Sweep, claim: &str) -> String {
    let mut md = format!(
        "## Reading and structure\n\nLayouts of reading `{}` ({}). The checks decide on the intact parts \
         of the windows: per run, the drift over the snapshots (every 0.05 s) at which the layout is \
         intact, counted when it held for at least {} s inside the measured window; a point needs at \
         least {} such runs, otherwise the structure the layout names does not exist there and the \
         point is left out of the checks.\n\n| layout | Gamma | runs | runs with the structure held | \
         median intact fraction of the window |\n|---|---|---|---|---|\n",
        sw.reading.name(),
        sw.reading.reading.description(),
        super::rules::MIN_INTACT_SECONDS,
        super::rules::MIN_INTACT_RUNS
    );
    for (l, g, n, k, f) in survival_rows(&sw.results) {
        md.push_str(&format!(
            "| {} | {g} | {n} | {k} | {f:.2} |\n",
            l.to_uppercase()
        ));
    }
    md.push_str("\n## Points over the intact parts (decided on)\n\n");
    md.push_str(&super::harness::points_table(&sw.intact));
    md.push_str("\n## Points over the whole windows (not decided on)\n\n");
    md.push_str(&super::harness::points_table(&sw.points));
    md.push_str(
        "\nThe same checks on the whole windows:\n\n| check | verdict | value |\n|---|---|---|\n",
    );
    for (n, v, x) in whole_window_checks(&sw.points, claim) {
        md.push_str(&format!("| `{n}` | {v} | {x:.4} |\n"));
    }
    md
}

/// The sizes and sweep notes both ordered claims' `--help` share.
fn sweep_help(other: &str) -> String {
    format!(
        "{} Inside {} <= Gamma <= {} a full sweep runs {FULL_ZOOM_SEEDS} seeds (grid step {FULL_ZOOM_STEP}), and \
         {FULL_LOW_SEEDS} at Gamma {FULL_LOW_GAMMAS:?} (report/RULES_V2.md 6.1). The \
         six layouts follow the reading of --reading (default {DEFAULT_READING}, the layout exploration's \
         selection); the checks decide on the parts of the windows where the layout is intact. Measured: the \
         default 3 to 4 minutes on 2 idle cores (57 runs: 238 s wall, 458 CPU-seconds, 2026-12-25, on a \
         machine where a run costs 8.0 CPU-seconds; about 3 minutes at the 6.0 of the machine that \
         measured the former grid); --full 990 runs and 10 exact-mirror runs at 2.1 CPU hours \
         (7.6 CPU-seconds a run, median) and 68 min wall on 2 cores shared with builds (reading \
         eight_columns-settle, 2026-12-25), up to about 3 times more on a loaded machine; a job \
         array in experiments/slurm/claim_ordered.sh. The runs are shared with {other}; another reading than the \
         default writes under <report>/readings/<reading>/. {}",
        sizes().help("velocity seeds"),
        ZOOM.0,
        ZOOM.1,
        super::harness::resume_help(super::SYMMETRY.runs_dir())
    )
}

/// `claim_symmetry --help`: the checks, the sizes and the measured cost.
pub fn symmetry_help() -> String {
    format!(
        "{}\n\nThe Gamma from which no asymmetric layout drifts is reported (the paper: about 3), not decided.\n\n{}",
        super::harness::checks_help(&[
            symmetric_no_drift(&[]),
            asymmetric_drift(&[]),
            symmetric_directions_balanced(&[]),
        ]),
        sweep_help("claim_mirror")
    )
}

/// `claim_mirror --help`: the checks, the sizes and the measured cost.
pub fn mirror_help() -> String {
    format!(
        "{}\n- and, from the exact mirror pairs ({} at Gamma {PLATE_GAMMA} and the runs of the mirror images of \
         their initial states, run.mirror_x), the pairs' drifts reverse.\n\n{}",
        super::harness::checks_help(&[
            z_mirror_reverses(&[]),
            x_reflection(&[]),
            sign_inversions(&[]),
        ]),
        MIRROR_PAIR_LAYOUT.to_uppercase(),
        sweep_help("claim_symmetry")
    )
}

/// `claim_symmetry` (paper Fig. 2c): run the shared sweep of the configured reading, decide
/// [`symmetry_checks`] on the intact parts of the windows (the whole-window checks are shown
/// beside), report the vanishing `Gamma`, write
/// [`harness::SweepConfig::report_dir`]`("claim_symmetry")`. `None` after a shard slice.
///
/// [`harness::SweepConfig::report_dir`]: super::harness::SweepConfig::report_dir
pub fn claim_symmetry(
    cfg: &super::harness::SweepConfig,
    started: std::time::Instant,
) -> Result<Option<Verdict>, StudyError> {
    use super::harness::{self, Finish};
    let claim = &super::SYMMETRY;
    const CLAIM: &str = super::SYMMETRY.binary;
    let (reading, cfg) = reading_config(cfg)?;
    let cfg = &cfg;
    let Some(sweep) = run_sweep(CLAIM, cfg, reading)? else {
        return Ok(None);
    };
    let pts = &sweep.points;
    let checks = symmetry_checks(&sweep);
    let (plate, figures) = write_outputs(&cfg.report_dir(CLAIM), &sweep)?;
    let gmax = sweep.plan.gammas.iter().cloned().fold(f64::NAN, f64::max);
    let verdict = harness::finish(
        cfg,
        Finish {
            claim,
            criterion: "overall = not_reproduced if any check is, else inconclusive if any is, else reproduced; \
                        decided on the intact parts of the windows; the vanishing Gamma is reported, not decided",
            checks,
            metrics: json!({
                "reading": reading.name(),
                "points": pts,
                "intact_points": sweep.intact,
                "whole_window_checks": whole_window_checks(pts, CLAIM),
                "plate": plate,
                "vanishing_gamma": vanishing_gamma(&sweep.intact),
                "vanishing_gamma_whole_window": vanishing_gamma(pts),
                "vanishing_gamma_note": format!(
                    "smallest grid Gamma from which on no asymmetric layout has |<Vx_cm>| > 3 se \
                     (null if one still drifts at the largest grid Gamma, {gmax}); paper: about 3"),
            }),
            assumptions: assumptions(reading),
            results: &sweep.results,
            plan: &sweep.plan,
            scenes: &sweep.scenes,
            started,
            ran: sweep.ran,
            reused: sweep.reused,
            figures,
            tables: tables(&sweep, CLAIM),
        },
    )?;
    harness::write_record_file(cfg, CLAIM, &records(&sweep, None))?;
    Ok(Some(verdict))
}

/// `claim_mirror` (paper Fig. 2c-d): run the shared sweep of the configured reading, decide
/// [`mirror_checks`] on the intact parts of the windows (whole-window checks beside), write the
/// report of `claim_mirror`. `None` after a shard slice.
pub fn claim_mirror(
    cfg: &super::harness::SweepConfig,
    started: std::time::Instant,
) -> Result<Option<Verdict>, StudyError> {
    use super::harness::{self, Finish};
    let claim = &super::MIRROR;
    const CLAIM: &str = super::MIRROR.binary;
    let (reading, cfg) = reading_config(cfg)?;
    let cfg = &cfg;
    let Some(sweep) = run_sweep(CLAIM, cfg, reading)? else {
        // a shard slice: run this shard's slice of the exact mirror pairs too
        let (plan, scenes) = reading_scenes(cfg, reading)?;
        mirror_pair_sweep(cfg, &plan, &scenes)?;
        return Ok(None);
    };
    let pts = &sweep.points;
    let mut checks = mirror_checks(&sweep);
    let pairs = mirror_pair_sweep(cfg, &sweep.plan, &sweep.scenes)?;
    if let Some(p) = &pairs {
        checks.push(mirror_pairs::pairs_reverse(
            &p.originals,
            &p.mirrored,
            &p.divergence,
            sweep.plan.timing.transient,
        ));
    }
    let (plate, mut figures) = write_outputs(&cfg.report_dir(CLAIM), &sweep)?;
    if let Some(p) = &pairs {
        figures.push(mirror_figure(&cfg.report_dir(CLAIM), p)?);
    }
    let sign_counts: Vec<_> = ASYMMETRIC
        .iter()
        .map(|l| (l.to_string(), sign_changes(&sweep.intact, l, ZOOM)))
        .collect();
    let verdict = harness::finish(
        cfg,
        Finish {
            claim,
            criterion: "overall = not_reproduced if any check is, else inconclusive if any is, else reproduced; \
                        decided on the intact parts of the windows",
            checks,
            metrics: json!({
                "reading": reading.name(),
                "points": pts,
                "intact_points": sweep.intact,
                "whole_window_checks": whole_window_checks(pts, CLAIM),
                "plate": plate,
                "sign_changes_in_zoom": sign_counts,
                "mirror_divergence": pairs.as_ref().map(|p| &p.divergence),
            }),
            assumptions: assumptions(reading),
            results: &sweep.results,
            plan: &sweep.plan,
            scenes: &sweep.scenes,
            started,
            ran: sweep.ran,
            reused: sweep.reused,
            figures,
            tables: tables(&sweep, CLAIM),
        },
    )?;
    let pair_members = mirror_pair_members(cfg, &sweep.plan, &sweep.scenes)?;
    let recs = records(&sweep, pairs.as_ref().map(|p| (pair_members.as_slice(), p)));
    harness::write_record_file(cfg, CLAIM, &recs)?;
    Ok(Some(verdict))
}

/// Realizations of the exact mirror pairs: the plan's seeds, or [`FULL_ZOOM_SEEDS`] in a full
/// sweep.
pub fn mirror_pair_seeds(
    cfg: &super::harness::SweepConfig,
    plan: &super::harness::Plan,
) -> Vec<u64> {
    let first = plan.seeds.first().copied().unwrap_or(1);
    let n = if cfg.full {
        plan.seeds.len().max(FULL_ZOOM_SEEDS)
    } else {
        plan.seeds.len()
    };
    (0..n as u64).map(|i| first + i).collect()
}

/// The layout whose exact mirror pairs are run: BL (its layout holds at [`PLATE_GAMMA`]).
pub const MIRROR_PAIR_LAYOUT: &str = "bl";

/// What the exact-mirror sweep found.
pub struct MirrorPairs {
    /// The runs of [`MIRROR_PAIR_LAYOUT`] at [`PLATE_GAMMA`], in seed order.
    pub originals: Vec<super::run::RunResult>,
    /// The runs of the exact mirrors of their initial states, in seed order.
    pub mirrored: Vec<super::run::RunResult>,
    /// The divergence of the first seed's pair over the transient.
    pub divergence: mirror_pairs::Divergence,
}

/// The members of the exact mirror pairs (issue 9): [`MIRROR_PAIR_LAYOUT`] at [`PLATE_GAMMA`]
/// with [`mirror_pair_seeds`], each run and the run of its mirrored initial state
/// (`run.mirror_x`), with the plate and structure probes of the ordered sweep (so the originals
/// of the plan's seeds are the sweep's own runs): the originals first, then the mirrors, in
/// seed order. Empty when the grid has no [`PLATE_GAMMA`].
pub fn mirror_pair_members(
    cfg: &super::harness::SweepConfig,
    plan: &super::harness::Plan,
    scenes: &[(String, crate::scene::Scene)],
) -> Result<Vec<super::run::DemRun>, StudyError> {
    if !plan.gammas.contains(&PLATE_GAMMA) {
        return Ok(Vec::new());
    }
    let Some((_, scene)) = scenes.iter().find(|(l, _)| l == MIRROR_PAIR_LAYOUT) else {
        return Ok(Vec::new());
    };
    let mut twin = scene.clone();
    twin.run.mirror_x = true;
    let probes = super::run::Probes {
        plate: true,
        structure: true,
        ..Default::default()
    };
    let seeds = mirror_pair_seeds(cfg, plan);
    let mut members = Vec::new();
    for (label, sc) in [
        (MIRROR_PAIR_LAYOUT.to_string(), scene),
        (format!("{MIRROR_PAIR_LAYOUT}_mirror"), &twin),
    ] {
        for &s in &seeds {
            members.push(
                super::run::DemRun::new(&label, sc, PLATE_GAMMA, s, plan.timing, probes)
                    .map_err(StudyError::Claim)?,
            );
        }
    }
    Ok(members)
}

/// The exact mirror pairs of `claim_mirror`: the runs of [`mirror_pair_members`] and the
/// divergence of the first pair over the transient, compared at every step (kept every 100). `None` when
/// there are no pairs or after a shard slice (the slice of the pairs is run then, as the
/// main sweep's).
pub fn mirror_pair_sweep(
    cfg: &super::harness::SweepConfig,
    plan: &super::harness::Plan,
    scenes: &[(String, crate::scene::Scene)],
) -> Result<Option<MirrorPairs>, StudyError> {
    use super::harness::Outcome;
    use super::MIRROR;
    let members = mirror_pair_members(cfg, plan, scenes)?;
    if members.is_empty() {
        return Ok(None);
    }
    let n = members.len() / 2;
    eprintln!(
        "claim_mirror: {} exact mirror pair runs ({n} seeds of {} at Gamma {PLATE_GAMMA})",
        members.len(),
        MIRROR_PAIR_LAYOUT.to_uppercase()
    );
    let Outcome::Complete { results, .. } =
        super::harness::run_or_records(MIRROR.binary, &members, cfg, "ordered")?
    else {
        return Ok(None);
    };
    let mut first = members[0].scene.clone();
    first.run.duration.seconds = Some(plan.timing.transient);
    let steps = (plan.timing.transient / first.run.dt).round() as u64;
    let divergence = mirror_pairs::divergence(&first, MIRROR_PAIR_LAYOUT, steps, 100)?;
    Ok(Some(MirrorPairs {
        originals: results[..n].to_vec(),
        mirrored: results[n..].to_vec(),
        divergence,
    }))
}

/// `mirror_divergence.png`: the mirror residual of the first pair against time.
fn mirror_figure(dir: &std::path::Path, p: &MirrorPairs) -> Result<(String, String), StudyError> {
    use crate::util::plot::{Figure, Series};
    let d = &p.divergence;
    let pts: Vec<(f64, f64)> = d
        .steps
        .iter()
        .zip(&d.residual)
        .filter(|(_, r)| **r > 0.0)
        .map(|(s, r)| (*s as f64 * d.dt, *r))
        .collect();
    let mut fig = Figure::new(
        "A run and its exact mirror image: largest mirror residual of the grains",
        "t (s)",
        "max |x_b - (lo + hi - x_a)|, |z_b - z_a| (m)",
    )
    .log_axes(false, true);
    fig.h_lines.push(mirror_pairs::MIRROR_HORIZON_M);
    fig = fig.with(Series::line("BL seed 1 against its mirror", pts));
    super::harness::save(&fig, dir, "mirror_divergence.png")?;
    Ok((
        "mirror_divergence.png".into(),
        format!(
            "Exact mirror run: the mirror residual of BL (seed 1, Gamma {PLATE_GAMMA}) and the run of the mirror image of its initial state, compared at every step of the transient (drawn every 100): bit for bit the mirror image before step {:?}, above 1e-10 m from step {:?}",
            d.first_inexact_step, d.horizon_step
        ),
    ))
}
