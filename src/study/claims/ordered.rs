//! Decision rules of `claim_symmetry` and `claim_mirror` (paper Fig. 2c-d, section "Effect of
//! symmetries"), as functions of the combined [`Point`]s of the ordered packings; the sweep the
//! two claims share ([`run_sweep`]), its figures, and the claims themselves
//! ([`claim_symmetry`], [`claim_mirror`]).
//!
//! Every threshold is a named constant here, fixed before any run. Layout labels are the
//! [`crate::model::lattice::Layout`] keys: `fc`, `sd`, `bl`, `br`, `tl`, `tr`.

use super::{find, Point, NULL_FAIL_K, SIGNIFICANCE_K};
use crate::study::error::StudyError;
use crate::study::experiment::{Check, Verdict};
use serde_json::json;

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

/// The `Gamma` at which the plate's forces are recorded (paper Fig. 3e-h: `Gamma = 0.7`).
pub const PLATE_GAMMA: f64 = 0.7;

/// Sampling interval of `V_x^CM`: 100 steps of the paper's dt (1.35 ms).
pub const SAMPLE_SECONDS: f64 = 1.35e-3;

/// Sizes of the ordered-packing sweeps, shared by `claim_symmetry` and `claim_mirror` so that
/// their runs coincide and are computed once. Default: `Gamma` in {0.7, 0.8, 0.9, 1.0, 1.25},
/// 5 velocity seeds, 1 s transient, 10 s measured in 1 s blocks. Full: the paper's grid
/// 0.6-3.0 with the zoom 0.8-1.05 in steps of 0.05, 5 seeds, 20 s measured.
pub fn sizes() -> super::harness::Sizes {
    let timing = super::Timing {
        transient: 1.0,
        measure: 10.0,
        block: 1.0,
        sample: SAMPLE_SECONDS,
    };
    super::harness::Sizes {
        gammas: vec![0.7, 0.8, 0.9, 1.0, 1.25],
        seeds: 5,
        timing,
        full_gammas: vec![
            0.6, 0.7, 0.8, 0.85, 0.9, 0.95, 1.0, 1.05, 1.25, 1.5, 2.0, 2.5, 3.0,
        ],
        full_seeds: 5,
        full_timing: super::Timing {
            measure: 20.0,
            ..timing
        },
    }
}

/// The six layouts, in the order of the figures.
pub const LAYOUTS: [&str; 6] = ["fc", "sd", "bl", "br", "tl", "tr"];

/// A finished ordered-packing sweep.
pub struct Sweep {
    /// The plan the runs followed.
    pub plan: super::harness::Plan,
    /// The layouts' scenes (label and scene).
    pub scenes: Vec<(String, crate::scene::Scene)>,
    /// Every run's result, in member order.
    pub results: Vec<super::RunResult>,
    /// The runs combined per layout and `Gamma`.
    pub points: Vec<Point>,
    /// Runs run now.
    pub ran: usize,
    /// Runs reused.
    pub reused: usize,
}

/// Run (or resume, or merge) the sweep of the six layouts shared by `claim_symmetry` and
/// `claim_mirror`; `None` after a `--shard` slice. Progress and the size go to stderr.
pub fn run_sweep(
    claim: &str,
    cfg: &super::harness::SweepConfig,
) -> Result<Option<Sweep>, StudyError> {
    use super::harness::{self, Outcome};
    let plan = cfg.plan(&sizes())?;
    let scenes = LAYOUTS
        .iter()
        .map(|l| Ok((l.to_string(), cfg.scene(&scene_name(l))?)))
        .collect::<Result<Vec<_>, StudyError>>()?;
    let members = harness::members(&scenes, &plan, |g| super::Probes {
        plate: g == PLATE_GAMMA,
        ..Default::default()
    })?;
    eprintln!(
        "{claim}: {} runs ({} layouts x {} Gamma x {} seeds, {} s transient + {} s measured each)",
        members.len(),
        LAYOUTS.len(),
        plan.gammas.len(),
        plan.seeds.len(),
        plan.timing.transient,
        plan.timing.measure
    );
    match harness::run(&members, cfg, "ordered")? {
        Outcome::Shard {
            ran,
            reused,
            members,
        } => {
            println!(
                "{claim}: shard done: {members} runs ({ran} run now, {reused} already done); \
                 run with --merge once every shard has finished"
            );
            Ok(None)
        }
        Outcome::Complete {
            results,
            ran,
            reused,
        } => Ok(Some(Sweep {
            points: super::points(&results),
            plan,
            scenes,
            results,
            ran,
            reused,
        })),
    }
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
    harness::save(
        &harness::drift_figure(
            "Fig. 2c: drift of the ordered packings (error bars: 1 se)",
            &sweep.points,
            &LAYOUTS,
            f64::NEG_INFINITY,
            f64::INFINITY,
        ),
        dir,
        "fig2c.png",
    )?;
    harness::save(
        &harness::drift_figure(
            "Fig. 2d: zoom on 0.8 <= Gamma <= 1.05",
            &sweep.points,
            &LAYOUTS,
            ZOOM.0,
            ZOOM.1,
        ),
        dir,
        "fig2d.png",
    )?;
    let (plate, plate_figs) = harness::plate_outputs(&sweep.results, dir, "fig3")?;
    let mut figs = figures();
    figs.extend(plate_figs);
    Ok((plate, figs))
}

/// The assumptions both ordered claims state.
pub fn assumptions() -> Vec<String> {
    vec![
        "Layouts as in report/packings: a 7 x 9 module, our reading of Fig. 1b-g (the images are not \
         in the LaTeX source)."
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
            "Fig. 2c: <Vx_cm> against Gamma for the six layouts, mean over the velocity seeds, error bars one standard error".into(),
        ),
        (
            "fig2d.png".into(),
            "Fig. 2d: the same, zoomed on 0.8 <= Gamma <= 1.05 where the paper sees the sign change".into(),
        ),
    ]
}

/// `claim_symmetry` (paper Fig. 2c): run the shared sweep, decide
/// [`symmetric_no_drift`] and [`asymmetric_drift`], report the vanishing `Gamma`, write
/// [`harness::SweepConfig::report_dir`]`("claim_symmetry")`. `None` after a shard slice.
///
/// [`harness::SweepConfig::report_dir`]: super::harness::SweepConfig::report_dir
pub fn claim_symmetry(
    cfg: &super::harness::SweepConfig,
    started: std::time::Instant,
) -> Result<Option<Verdict>, StudyError> {
    use super::harness::{self, Finish};
    const CLAIM: &str = "claim_symmetry";
    let Some(sweep) = run_sweep(CLAIM, cfg)? else {
        return Ok(None);
    };
    let pts = &sweep.points;
    let checks = vec![symmetric_no_drift(pts), asymmetric_drift(pts)];
    let (plate, figures) = write_outputs(&cfg.report_dir(CLAIM), &sweep)?;
    let gmax = sweep.plan.gammas.iter().cloned().fold(f64::NAN, f64::max);
    harness::finish(
        cfg,
        Finish {
            claim: CLAIM,
            statement: "Net drifts are never observed in the FC and SD cases, whereas for all asymmetric \
                        configurations they are; <Vx_cm> vanishes for Gamma ~ 3",
            criterion: "overall = not_reproduced if any check is, else inconclusive if any is, else reproduced; \
                        the vanishing Gamma is reported, not decided",
            checks,
            metrics: json!({
                "points": pts,
                "plate": plate,
                "vanishing_gamma": vanishing_gamma(pts),
                "vanishing_gamma_note": format!(
                    "smallest grid Gamma from which on no asymmetric layout has |<Vx_cm>| > 3 se \
                     (null if one still drifts at the largest grid Gamma, {gmax}); paper: about 3"),
            }),
            assumptions: assumptions(),
            results: &sweep.results,
            plan: &sweep.plan,
            scenes: &sweep.scenes,
            started,
            ran: sweep.ran,
            reused: sweep.reused,
            figures,
            tables: format!("## Points\n\n{}", harness::points_table(pts)),
        },
    )
    .map(Some)
}

/// `claim_mirror` (paper Fig. 2c-d): run the shared sweep, decide [`z_mirror_reverses`],
/// [`x_reflection`] and [`sign_inversions`], write the report of `claim_mirror`. `None` after a
/// shard slice.
pub fn claim_mirror(
    cfg: &super::harness::SweepConfig,
    started: std::time::Instant,
) -> Result<Option<Verdict>, StudyError> {
    use super::harness::{self, Finish};
    const CLAIM: &str = "claim_mirror";
    let Some(sweep) = run_sweep(CLAIM, cfg)? else {
        return Ok(None);
    };
    let pts = &sweep.points;
    let checks = vec![
        z_mirror_reverses(pts),
        x_reflection(pts),
        sign_inversions(pts),
    ];
    let (plate, figures) = write_outputs(&cfg.report_dir(CLAIM), &sweep)?;
    let sign_counts: Vec<_> = ASYMMETRIC
        .iter()
        .map(|l| (l.to_string(), sign_changes(pts, l, ZOOM)))
        .collect();
    harness::finish(
        cfg,
        Finish {
            claim: CLAIM,
            statement: "when the defect configuration is mirrored with respect to the z-axis, e.g. BL -> BR \
                        or TR -> TL, at a given Gamma <Vx_cm> changes its sign remaining with comparable \
                        magnitude; a reflection with respect to x changes the magnitude, the sign only for \
                        a few Gamma; at fixed layout the sign changes several times in 0.8 <= Gamma <= 1.05",
            criterion: "overall = not_reproduced if any check is, else inconclusive if any is, else reproduced",
            checks,
            metrics: json!({
                "points": pts,
                "plate": plate,
                "sign_changes_in_zoom": sign_counts,
            }),
            assumptions: assumptions(),
            results: &sweep.results,
            plan: &sweep.plan,
            scenes: &sweep.scenes,
            started,
            ran: sweep.ran,
            reused: sweep.reused,
            figures,
            tables: format!("## Points\n\n{}", harness::points_table(pts)),
        },
    )
    .map(Some)
}
