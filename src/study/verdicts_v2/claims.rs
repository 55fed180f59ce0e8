//! The v2 rules of every claim (RULES_V2 section 4) on the committed inputs ([`Inputs`]).

use super::inputs::{jf, num, Inputs};
use super::{ClaimV2, RobustnessRow, PENDING};
use crate::study::claims::rules::{
    combine, decide_covariation_v2, decide_fraction, decide_null, decide_null_bounded,
    decide_persistence_v2, differ, drift_floor, drift_state, drift_state_bounded, drift_state_xy,
    intact_window, rotation_floor, spread, Decision, DriftState, FRACTION_PASS, MAJORITY,
    MIN_DECIDING_UNITS, MIN_INTACT_SECONDS, MIN_POINT_RUNS, SIGNIFICANCE_K, STRUCTURE_BROKEN,
};
use crate::study::claims::{contacts, fluid, ordered, sliding};
use crate::study::error::StudyError;
use crate::verdict::{CheckV2, Consistency, Outcome, Robustness, Setting, Verdict};
use serde_json::{json, Value};

/// The claims with v2 rules, in the order they are computed (claim_robustness last: its base
/// is the other claims' v2 verdicts).
pub const CLAIMS_V2: &[&str] = &[
    "claim_fluidization",
    "claim_symmetry",
    "claim_mirror",
    "claim_sliding",
    "claim_contacts",
    "claim_rotations",
    "claim_cubic",
    "claim_cylinder",
    "claim_scaling",
    "claim_ratchet",
    "claim_robustness",
];

/// Smallest radius of the random quasi-2D packings, m (`quasi2d_random`).
const R_RANDOM: f64 = 1.5e-3;
/// Radius of the ordered packings, the 3D cells and the cylinder's grains, m.
const R_ORDERED: f64 = 2e-3;
/// The ratchet's magnitude floor `v_tol` (1e-3 of its natural drift scale f gamma F*/k = 2),
/// as the claim's criterion states it.
const RATCHET_V_TOL: f64 = 2e-3;
/// The cylinder's radius R_c, m (every geometry).
const R_CYLINDER: f64 = 55.3e-3;

/// The identities of version 1 (V2_SPEC 5): in version 2 each is a consistency check, never
/// evidence. `tests/verdicts_v2.rs` checks that none is decided as evidence.
pub const IDENTITIES: &[&str] = &[
    "drift_towards_lower_friction",
    "mirror_swaps_gammas",
    "threshold_no_drift_below",
    "fstar_large_traps",
    "exact_mirror_pairs_reverse",
    "random_walls_no_drift",
];

/// Compute the v2 block of `inp`'s claim (`earlier`: the claims computed before it).
pub fn compute(inp: &Inputs, earlier: &[ClaimV2]) -> Result<ClaimV2, StudyError> {
    let mut b = Builder::new(inp);
    match inp.claim.as_str() {
        "claim_fluidization" => fluidization(&mut b),
        "claim_symmetry" => symmetry(&mut b),
        "claim_mirror" => mirror(&mut b),
        "claim_sliding" => sliding_checks(&mut b),
        "claim_contacts" => contacts_checks(&mut b),
        "claim_rotations" => rotations(&mut b),
        "claim_cubic" => cubic(&mut b),
        "claim_cylinder" => cylinder(&mut b),
        "claim_scaling" => scaling(&mut b),
        "claim_ratchet" => ratchet(&mut b),
        "claim_robustness" => return Ok(robustness(inp, earlier)),
        other => {
            return Err(StudyError::Claim(format!(
                "{other}: no version 2 rules (known: {})",
                CLAIMS_V2.join(", ")
            )))
        }
    }
    Ok(ClaimV2::new(
        &inp.claim,
        inp.v1_verdict(),
        b.checks,
        b.notes,
    ))
}

struct Builder<'a> {
    inp: &'a Inputs,
    checks: Vec<CheckV2>,
    notes: Vec<String>,
}

/// What a new check carries besides its decision.
struct Spec<'s> {
    name: &'s str,
    statement: &'s str,
    criterion: String,
    setting: Setting,
    words: &'s str,
    source: &'s str,
    v1: Option<&'s str>,
    change: &'s str,
    structure: Option<String>,
}

impl<'a> Builder<'a> {
    fn new(inp: &'a Inputs) -> Self {
        Builder {
            inp,
            checks: Vec::new(),
            notes: Vec::new(),
        }
    }

    fn statement(&self, s: &Spec) -> String {
        if !s.statement.is_empty() {
            return s.statement.to_string();
        }
        s.v1.and_then(|n| self.inp.v1_check(n))
            .and_then(|c| c["statement"].as_str())
            .unwrap_or("")
            .to_string()
    }

    fn evidence(&mut self, s: Spec, d: Decision, details: Value) {
        let statement = self.statement(&s);
        self.checks.push(CheckV2 {
            name: s.name.into(),
            statement,
            criterion: s.criterion,
            outcome: Outcome::Evidence { verdict: d.verdict },
            setting: s.setting,
            setting_words: s.words.into(),
            value: d.value,
            margin: d.margin,
            reason: d.reason,
            structure: s.structure,
            source: s.source.into(),
            v1: s.v1.and_then(|n| self.inp.v1(n, s.change)),
            details,
        });
    }

    fn consistency(&mut self, s: Spec, result: Consistency, d: Decision, details: Value) {
        let statement = self.statement(&s);
        self.checks.push(CheckV2 {
            name: s.name.into(),
            statement,
            criterion: s.criterion,
            outcome: Outcome::Consistency { result },
            setting: s.setting,
            setting_words: s.words.into(),
            value: d.value,
            margin: d.margin,
            reason: d.reason,
            structure: s.structure,
            source: s.source.into(),
            v1: s.v1.and_then(|n| self.inp.v1(n, s.change)),
            details,
        });
    }

    fn pending(&mut self, s: Spec, what: &str) {
        let d = Decision::inconclusive(&format!("{PENDING}: {what}"));
        self.evidence(s, d, Value::Null);
    }
}

/// The consistency word of a fraction decision: reproduced holds, not reproduced fails,
/// inconclusive untested.
fn as_consistency(d: &Decision) -> Consistency {
    match d.verdict {
        Verdict::Reproduced => Consistency::Holds,
        Verdict::NotReproduced => Consistency::Fails,
        Verdict::Inconclusive => Consistency::Untested,
    }
}

fn spec<'s>(name: &'s str, setting: Setting, words: &'s str, source: &'s str) -> Spec<'s> {
    Spec {
        name,
        statement: "",
        criterion: String::new(),
        setting,
        words,
        source,
        v1: Some(name),
        change: "",
        structure: None,
    }
}

// ================================================================ claim_fluidization

const FLUID_SOURCE: &str = "committed report/claim_fluidization/runs.csv";

fn fluidization(b: &mut Builder) {
    let runs = &b.inp.runs;
    // grains_follow_centre_of_mass
    let low: Vec<f64> = runs
        .iter()
        .filter(|r| num(r, "gamma") <= fluid::COHERENT_GAMMA_MAX)
        .map(|r| num(r, "coherence_over_rmin"))
        .filter(|c| c.is_finite())
        .collect();
    let k = low.iter().filter(|c| **c <= fluid::COHERENT_PASS).count();
    let mut d = decide_fraction(k, low.len(), MAJORITY);
    let largest = low.iter().cloned().fold(f64::NAN, f64::max);
    if let Value::Object(m) = &mut d.margin {
        m.insert("largest_coherence".into(), json!(largest));
    }
    b.evidence(
        Spec {
            criterion: format!(
                "runs with Gamma <= {}: a run is coherent when c <= {} R_min; fraction rule \
                 (Wilson z = 2, at least {MIN_DECIDING_UNITS} runs) against the bar {MAJORITY}; \
                 value = the coherent fraction (the largest c beside)",
                fluid::COHERENT_GAMMA_MAX,
                fluid::COHERENT_PASS
            ),
            change: "the largest coherence over all runs can only grow as runs are added; a \
                     fraction converges (RULES_V2 4.1)",
            ..spec(
                "grains_follow_centre_of_mass",
                Setting::by_rule("COHERENT_GAMMA_MAX = 1"),
                "At low values of Gamma all the system moves coherently with the center of mass (CM) (Fig. 2a)",
                FLUID_SOURCE,
            )
        },
        d,
        json!({"runs": low.len(), "coherent": k}),
    );

    // variance_set_by_driving
    let mut gammas: Vec<f64> = runs
        .iter()
        .map(|r| num(r, "gamma"))
        .filter(|g| *g <= fluid::DRIFT_GAMMA_MAX)
        .collect();
    gammas.sort_by(f64::total_cmp);
    gammas.dedup();
    let mut points = Vec::new();
    let (mut agree, mut decided) = (0, 0);
    for g in gammas {
        let at: Vec<_> = runs.iter().filter(|r| num(r, "gamma") == g).collect();
        if at.len() < MIN_POINT_RUNS {
            points.push(json!({"gamma": g, "state": "too few runs", "runs": at.len()}));
            continue;
        }
        let v: Vec<(f64, f64)> = at
            .iter()
            .map(|r| (num(r, "vx_mean_m_per_s"), num(r, "vx_se_blocks")))
            .collect();
        let s: Vec<(f64, f64)> = at
            .iter()
            .map(|r| (num(r, "vx_var_m2_per_s2"), num(r, "vx_var_se")))
            .collect();
        let t = at.iter().map(|r| num(r, "measured_s")).sum::<f64>() / at.len() as f64;
        let vf = drift_floor(R_RANDOM, t);
        let (Some(sv), Some(ss)) = (spread(&v), spread(&s)) else {
            points.push(json!({"gamma": g, "state": "no errors"}));
            continue;
        };
        let dv = differ(&sv, Some(vf));
        let ds = differ(&ss, None);
        let state = match (dv, ds) {
            (Some(true), Some(false)) => Some(true),
            (Some(false), _) | (_, Some(true)) => Some(false),
            _ => None,
        };
        if let Some(a) = state {
            decided += 1;
            if a {
                agree += 1;
            }
        }
        points.push(json!({
            "gamma": g, "runs": at.len(), "p_v": sv.p, "chi2_v": sv.chi2, "sd_v": sv.sd,
            "floor_v": vf, "v_differs": dv, "p_sigma2": ss.p, "chi2_sigma2": ss.chi2,
            "sigma2_differs": ds,
            "state": match state { Some(true) => "agrees", Some(false) => "disagrees", None => "undetermined" },
        }));
    }
    let d = decide_fraction(agree, decided, FRACTION_PASS);
    b.evidence(
        Spec {
            criterion: format!(
                "per Gamma <= {} with >= {MIN_POINT_RUNS} packings: <V> differs when the chi2 of \
                 the packings' drifts about their weighted mean (block errors) has p < 0.01 and \
                 their sd >= the floor 0.1 R_min / T, does not when p >= 0.05 or sd < floor; \
                 sigma^2 likewise (no floor); a point agrees when <V> differs and sigma^2 does \
                 not, disagrees when <V> does not or sigma^2 does; fraction of agreeing points \
                 against {FRACTION_PASS}",
                fluid::DRIFT_GAMMA_MAX
            ),
            change: "v1's numerator std/rms is at most sqrt(n/(n-1)) for any zero-mean drift: \
                     each half is now tested against its own noise (RULES_V2 4.1)",
            ..spec(
                "variance_set_by_driving",
                Setting::by_rule("DRIFT_GAMMA_MAX = 3"),
                "short time properties as sigma^2(V_x^CM) are fully determined by the driving parameters, while <V_x^CM> sensibly depends on the packing configuration (Fig. 2b)",
                FLUID_SOURCE,
            )
        },
        d,
        json!({"points": points}),
    );

    // drift_vanishes_when_fluidized
    let units: Vec<(f64, f64, f64)> = runs
        .iter()
        .filter(|r| num(r, "gamma") > fluid::FLUID_GAMMA_MIN)
        .map(|r| {
            (
                num(r, "vx_mean_m_per_s"),
                num(r, "vx_se_blocks"),
                drift_floor(R_RANDOM, num(r, "measured_s")),
            )
        })
        .collect();
    let d = decide_null(&units);
    b.evidence(
        Spec {
            criterion: format!(
                "null rule over the runs with Gamma > {}: reproduced when every run is still \
                 (|m| + 3 se < v_f, or |m| <= 3 se with 3 se < v_f; v_f = 0.15 mm / T); \
                 not_reproduced when a run has |m| > 5 se and |m| >= v_f",
                fluid::FLUID_GAMMA_MIN
            ),
            change: "the drift floor 0.1 R_min over the window (V2_SPEC 2)",
            ..spec(
                "drift_vanishes_when_fluidized",
                Setting::Paper,
                "raising Gamma up to values for which the system fluidizes (typically Gamma > 10), the CM performs Brownian-like trajectories and <V_x^CM> vanishes",
                FLUID_SOURCE,
            )
        },
        d,
        json!({"runs": units.len()}),
    );
    b.pending(
        Spec {
            statement: "<V_x^CM> vanishes where the packing is fluid (regime version)",
            criterion: "the null rule over the runs that are fluid by the regime map (RULES_V2 4.1)".into(),
            v1: None,
            ..spec(
                "drift_vanishes_when_fluidized_regime",
                Setting::regime("drift_vanishes_when_fluidized"),
                "paper (regime): decided where the runs are fluid by report/explore_regimes",
                "report/explore_regimes/summary.json (not committed)",
            )
        },
        "regime map pending (report/explore_regimes/summary.json)",
    );
}

// ================================================================ ordered (symmetry, mirror)

/// One ordered point: layout, Gamma, mean, se, and per-run means and errors.
struct OPoint {
    label: String,
    gamma: f64,
    mean: f64,
    se: f64,
}

fn opoints(v: &Value) -> Vec<OPoint> {
    v.as_array()
        .map(|a| {
            a.iter()
                .map(|p| OPoint {
                    label: p["label"].as_str().unwrap_or("").into(),
                    gamma: jf(&p["gamma"]),
                    mean: jf(&p["mean"]),
                    se: jf(&p["se"]),
                })
                .collect()
        })
        .unwrap_or_default()
}

/// The measured window of the ordered sweep, s.
fn ordered_window(inp: &Inputs) -> f64 {
    let t = jf(inp.metric("measured_seconds"));
    if t.is_finite() {
        t
    } else {
        20.0
    }
}

/// An intact point's state with its window bounded in [MIN_INTACT_SECONDS, window].
fn ostate(p: &OPoint, window: f64) -> DriftState {
    drift_state_bounded(p.mean, p.se, R_ORDERED, MIN_INTACT_SECONDS, window)
}

const ORDERED_SOURCE: &str = "committed summary.json (intact_points, points, v1 details); intact \
     times not stored: floors bounded with T in [2 s, the window] (RULES_V2 section 10 item 3)";

fn reading_setting(inp: &Inputs, paper: Setting) -> Setting {
    if inp.metric("reading").as_str() == Some(ordered::DEFAULT_READING) {
        paper
    } else {
        Setting::Extension
    }
}

fn structure_note(intact: &[OPoint], labels: &[&str], gammas: &[f64]) -> String {
    let mut missing = Vec::new();
    for l in labels {
        for g in gammas {
            if !intact.iter().any(|p| p.label == *l && p.gamma == *g) {
                missing.push(format!("{l} {g}"));
            }
        }
    }
    if missing.is_empty() {
        "intact at every (layout, Gamma)".into()
    } else {
        format!(
            "structure broken (no intact point: fewer than 3 runs held 2 s) at {}",
            missing.join(", ")
        )
    }
}

fn grid(inp: &Inputs) -> Vec<f64> {
    inp.metric("gammas")
        .as_array()
        .map(|a| a.iter().filter_map(|g| g.as_f64()).collect())
        .unwrap_or_default()
}

fn symmetry(b: &mut Builder) {
    let inp = b.inp;
    let t = ordered_window(inp);
    let intact = opoints(inp.metric("intact_points"));
    let whole = opoints(inp.metric("points"));
    let g = grid(inp);

    // symmetric_layouts_no_drift
    let sym: Vec<&OPoint> = intact
        .iter()
        .filter(|p| ordered::SYMMETRIC.contains(&p.label.as_str()))
        .collect();
    let units: Vec<(f64, f64, f64, f64)> = sym
        .iter()
        .map(|p| {
            (
                p.mean,
                p.se,
                drift_floor(R_ORDERED, t),
                drift_floor(R_ORDERED, MIN_INTACT_SECONDS),
            )
        })
        .collect();
    let d = if units.is_empty() {
        Decision::inconclusive(STRUCTURE_BROKEN)
    } else {
        decide_null_bounded(&units)
    };
    b.evidence(
        Spec {
            criterion: "null rule over the intact points of FC and SD at every Gamma (floor 0.2 mm / T, T the intact time)".into(),
            change: "the drift floor; the structure state named",
            structure: Some(structure_note(&intact, &ordered::SYMMETRIC, &g)),
            ..spec(
                "symmetric_layouts_no_drift",
                reading_setting(inp, Setting::Paper),
                "Net drifts are never observed in the FC and SD cases (Fig. 2c)",
                ORDERED_SOURCE,
            )
        },
        d,
        json!({"points": sym.iter().map(|p| json!({"layout": p.label, "gamma": p.gamma, "mean": p.mean, "se": p.se, "state": ostate(p, t).as_str()})).collect::<Vec<_>>()}),
    );

    // asymmetric_layouts_drift: per layout
    let mut states = Vec::new();
    let mut smallest_floors = f64::INFINITY;
    for l in ordered::ASYMMETRIC {
        let pts: Vec<&OPoint> = intact
            .iter()
            .filter(|p| p.label == l && p.gamma <= ordered::LOW_GAMMA_MAX + 1e-9)
            .collect();
        let st: Vec<DriftState> = pts.iter().map(|p| ostate(p, t)).collect();
        let state = if pts.is_empty() {
            "structure broken"
        } else if st.contains(&DriftState::Drifts) {
            let best = pts
                .iter()
                .zip(&st)
                .filter(|(_, s)| **s == DriftState::Drifts)
                .map(|(p, _)| p.mean.abs() / drift_floor(R_ORDERED, MIN_INTACT_SECONDS))
                .fold(0.0, f64::max);
            smallest_floors = smallest_floors.min(best);
            "drifts"
        } else if st.iter().all(|s| *s == DriftState::Still) {
            "still"
        } else {
            "undetermined"
        };
        states.push((l, state, pts.len()));
    }
    let drifting = states.iter().filter(|s| s.1 == "drifts").count();
    let still: Vec<&str> = states
        .iter()
        .filter(|s| s.1 == "still")
        .map(|s| s.0)
        .collect();
    let other: Vec<String> = states
        .iter()
        .filter(|s| s.1 != "drifts" && s.1 != "still")
        .map(|s| format!("{} {}", s.0, s.1))
        .collect();
    let d = Decision {
        verdict: if drifting == 4 {
            Verdict::Reproduced
        } else if !still.is_empty() {
            Verdict::NotReproduced
        } else {
            Verdict::Inconclusive
        },
        value: Some(drifting as f64),
        margin: json!({"drifting_minus_4": drifting as f64 - 4.0, "smallest_best_drift_in_largest_floors": if smallest_floors.is_finite() { json!(smallest_floors) } else { Value::Null }}),
        reason: (drifting != 4 && still.is_empty())
            .then(|| format!("not every layout drifts: {}", other.join(", "))),
    };
    b.evidence(
        Spec {
            criterion: format!(
                "per layout BL, BR, TL, TR from its intact points at Gamma <= {}: drifts when one \
                 point drifts (|m| > 3 se and >= 0.2 mm / T), still when every one is still, \
                 structure broken without an intact point; reproduced when all four drift, \
                 not_reproduced when one is still, else inconclusive",
                ordered::LOW_GAMMA_MAX
            ),
            change: "counted per layout (\"for all asymmetric configurations\"): a layout whose structure never held no longer passes unseen; the floor",
            structure: Some(structure_note(&intact, &ordered::ASYMMETRIC, &g.iter().cloned().filter(|x| *x <= ordered::LOW_GAMMA_MAX + 1e-9).collect::<Vec<_>>())),
            ..spec(
                "asymmetric_layouts_drift",
                reading_setting(inp, Setting::by_rule("LOW_GAMMA_MAX = 0.8")),
                "whereas for all asymmetric configurations they are (Fig. 2c)",
                ORDERED_SOURCE,
            )
        },
        d,
        json!({"layouts": states.iter().map(|s| json!({"layout": s.0, "state": s.1, "intact_points": s.2})).collect::<Vec<_>>()}),
    );

    // symmetric_layouts_drift_both_ways: per-run intact estimates from v1's details
    let det = inp.details("symmetric_layouts_drift_both_ways");
    let mut rows = Vec::new();
    let mut pmin = f64::INFINITY;
    let mut decided_layouts = 0;
    let mut any_fail = false;
    for l in det["layouts"].as_array().into_iter().flatten() {
        let (mut n, mut k) = (0u64, 0u64);
        for pg in l["per_gamma"].as_array().into_iter().flatten() {
            for r in pg["runs"].as_array().into_iter().flatten() {
                let (m, s) = (jf(&r["intact_mean"]), jf(&r["intact_se"]));
                if !m.is_finite() {
                    continue;
                }
                if drift_state_bounded(m, s, R_ORDERED, MIN_INTACT_SECONDS, t) == DriftState::Drifts
                {
                    n += 1;
                    if m > 0.0 {
                        k += 1;
                    }
                }
            }
        }
        let p = ordered::binomial_two_sided(k, n);
        if n as usize >= ordered::BALANCE_MIN_RUNS {
            decided_layouts += 1;
            pmin = pmin.min(p);
            if p < ordered::BALANCE_FAIL_P {
                any_fail = true;
            }
        }
        rows.push(json!({"layout": l["layout"], "drifting_runs": n, "towards_plus_x": k, "p_two_sided": p}));
    }
    let d = if any_fail {
        Decision {
            verdict: Verdict::NotReproduced,
            value: Some(pmin),
            margin: json!({"smallest_p_minus_0_05": pmin - ordered::BALANCE_PASS_P}),
            reason: None,
        }
    } else if decided_layouts > 0 && pmin >= ordered::BALANCE_PASS_P {
        Decision {
            verdict: Verdict::Reproduced,
            value: Some(pmin),
            margin: json!({"smallest_p_minus_0_05": pmin - ordered::BALANCE_PASS_P}),
            reason: None,
        }
    } else {
        Decision {
            verdict: Verdict::Inconclusive,
            value: pmin.is_finite().then_some(pmin),
            margin: Value::Null,
            reason: Some(if decided_layouts == 0 {
                format!(
                    "too few runs drifting visibly on their own (fewer than {} per layout)",
                    ordered::BALANCE_MIN_RUNS
                )
            } else {
                "the smallest p lies between 0.01 and 0.05".into()
            }),
        }
    };
    b.evidence(
        Spec {
            criterion: format!(
                "per FC, SD over all Gamma: runs whose intact-part drift is in the state drifts \
                 (floor 0.2 mm / T), k towards +x of n; two-sided binomial p against 1/2: \
                 reproduced if every layout with n >= {} has p >= 0.05, not if any p < 0.01",
                ordered::BALANCE_MIN_RUNS
            ),
            change: "a run drifts on its own only when visibly (the floor)",
            structure: Some("per-run intact parts (runs whose layout held 2 s)".into()),
            ..spec(
                "symmetric_layouts_drift_both_ways",
                reading_setting(inp, Setting::Paper),
                "Net drifts are never observed in the FC and SD cases (Fig. 2c grid)",
                ORDERED_SOURCE,
            )
        },
        d,
        json!({"layouts": rows}),
    );

    // ordered_drift_vanishes_near_3: whole-window points, exact window
    let band = (2.4, 3.6);
    let near: Vec<&OPoint> = whole
        .iter()
        .filter(|p| {
            ordered::ASYMMETRIC.contains(&p.label.as_str())
                && p.gamma >= band.0
                && p.gamma <= band.1
        })
        .collect();
    let units: Vec<(f64, f64, f64)> = near
        .iter()
        .map(|p| (p.mean, p.se, drift_floor(R_ORDERED, t)))
        .collect();
    let d = if units.len() < 2 {
        Decision::inconclusive(&format!("too few points: {} (at least 2)", units.len()))
    } else {
        decide_null(&units)
    };
    b.evidence(
        Spec {
            statement: "<V_x^CM> vanishes for Gamma ~= 3 because moderate vibrations destroy the asymmetric configuration of defects",
            criterion: format!(
                "the asymmetric layouts' whole-window points at the grid Gammas in [{}, {}]: the null rule with the floor 0.2 mm / {t} s",
                band.0, band.1
            ),
            v1: None,
            structure: Some("whole windows (the statement is about a destroyed structure); the runs' intact fractions are not stored".into()),
            ..spec(
                "ordered_drift_vanishes_near_3",
                reading_setting(inp, Setting::Paper),
                "<V_x^CM> vanishes for Gamma ~= 3 because moderate vibrations destroy the asymmetric configuration of defects (Fig. 2c caption)",
                "committed summary.json (points: whole windows, exact window)",
            )
        },
        d,
        json!({"points": near.iter().map(|p| json!({"layout": p.label, "gamma": p.gamma, "mean": p.mean, "se": p.se, "state": drift_state(p.mean, p.se, drift_floor(R_ORDERED, t)).as_str()})).collect::<Vec<_>>()}),
    );
}

fn point<'p>(pts: &'p [OPoint], l: &str, g: f64) -> Option<&'p OPoint> {
    pts.iter()
        .find(|p| p.label == l && (p.gamma - g).abs() < 1e-9)
}

fn mirror(b: &mut Builder) {
    let inp = b.inp;
    let t = ordered_window(inp);
    let intact = opoints(inp.metric("intact_points"));
    let g = grid(inp);
    let f_lo = drift_floor(R_ORDERED, t);
    let f_hi = drift_floor(R_ORDERED, MIN_INTACT_SECONDS);

    // z_mirror_reverses_drift
    let mut units = Vec::new();
    let (mut k, mut n) = (0, 0);
    for (a, c) in ordered::Z_MIRROR_PAIRS {
        for &gm in &g {
            let (pa, pc) = (point(&intact, a, gm), point(&intact, c, gm));
            let (sa, sc) = (pa.map(|p| ostate(p, t)), pc.map(|p| ostate(p, t)));
            let qualifies = sa == Some(DriftState::Drifts) && sc == Some(DriftState::Drifts);
            let mut pass = false;
            if let (true, Some(pa), Some(pc)) = (qualifies, pa, pc) {
                let ratio = pa.mean.abs() / pc.mean.abs();
                pass = pa.mean * pc.mean < 0.0
                    && (1.0 / ordered::MIRROR_RATIO_MAX..=ordered::MIRROR_RATIO_MAX)
                        .contains(&ratio);
                n += 1;
                if pass {
                    k += 1;
                }
            }
            if pa.is_some() || pc.is_some() {
                units.push(json!({"pair": format!("{a}/{c}"), "gamma": gm,
                    "state_a": sa.map_or("structure broken", |s| s.as_str()),
                    "state_b": sc.map_or("structure broken", |s| s.as_str()),
                    "qualifies": qualifies, "pass": pass}));
            }
        }
    }
    let d = decide_fraction(k, n, FRACTION_PASS);
    b.evidence(
        Spec {
            criterion: format!(
                "units (pair BL/BR or TL/TR, Gamma) with both intact points in the state drifts \
                 (|m| > 3 se and >= 0.2 mm / T); a unit passes with opposite signs and |a|/|b| \
                 in [1/{0}, {0}]; fraction rule against {FRACTION_PASS} with at least \
                 {MIN_DECIDING_UNITS} units",
                ordered::MIRROR_RATIO_MAX
            ),
            change: "v1 reproduced on one pair at 1.6 um over 20 s (1e-3 R): the floor, and a fraction needs 5 units",
            structure: Some(structure_note(&intact, &ordered::ASYMMETRIC, &g)),
            ..spec(
                "z_mirror_reverses_drift",
                reading_setting(inp, Setting::Paper),
                "when the defect configuration is mirrored with respect to the z-axis ... at a given value of Gamma, <V_x^CM> changes its sign remaining with comparable magnitude (every Gamma of Fig. 2c)",
                ORDERED_SOURCE,
            )
        },
        d,
        json!({"units": units}),
    );

    // x_reflection_changes_magnitude
    let (mut kept, mut nq, mut changed, mut nm) = (0, 0, 0, 0);
    let mut units = Vec::new();
    for (a, c) in ordered::X_REFLECTION_PAIRS {
        for &gm in &g {
            let (Some(pa), Some(pc)) = (point(&intact, a, gm), point(&intact, c, gm)) else {
                continue;
            };
            if ostate(pa, t) != DriftState::Drifts || ostate(pc, t) != DriftState::Drifts {
                continue;
            }
            nq += 1;
            let same = pa.mean * pc.mean > 0.0;
            if same {
                kept += 1;
            }
            let dm = (pa.mean.abs() - pc.mean.abs()).abs();
            let sd = pa.se.hypot(pc.se);
            let st = if dm > SIGNIFICANCE_K * sd && dm >= f_hi {
                nm += 1;
                changed += 1;
                "changed"
            } else if dm + SIGNIFICANCE_K * sd < f_lo {
                nm += 1;
                "unchanged"
            } else {
                "undetermined"
            };
            units.push(json!({"pair": format!("{a}/{c}"), "gamma": gm, "sign_kept": same, "magnitude": st}));
        }
    }
    let ds = decide_fraction(kept, nq, MAJORITY);
    let dmag = decide_fraction(changed, nm, FRACTION_PASS);
    let v = match (ds.verdict, dmag.verdict) {
        (Verdict::Reproduced, Verdict::Reproduced) => Verdict::Reproduced,
        (Verdict::NotReproduced, _) | (_, Verdict::NotReproduced) => Verdict::NotReproduced,
        _ => Verdict::Inconclusive,
    };
    let d = Decision {
        verdict: v,
        value: ds.value,
        margin: json!({"sign_kept": ds.margin, "magnitude_changed": dmag.margin}),
        reason: (v == Verdict::Inconclusive).then(|| {
            format!(
                "sign kept: {}; magnitude changed: {}",
                ds.reason.clone().unwrap_or_else(|| ds.verdict.to_string()),
                dmag.reason
                    .clone()
                    .unwrap_or_else(|| dmag.verdict.to_string())
            )
        }),
    };
    b.evidence(
        Spec {
            criterion: format!(
                "units (pair BL/TL or BR/TR, Gamma) with both intact points drifting: sign kept \
                 fraction against {MAJORITY}; magnitude changed (||a| - |b|| > 3 se and >= the \
                 floor; unchanged when d + 3 se < floor) fraction against {FRACTION_PASS}; \
                 reproduced when both halves are, not when either is"
            ),
            change: "v1 had no inconclusive band (two qualifying points decided); the floor on the magnitude change",
            structure: Some(structure_note(&intact, &ordered::ASYMMETRIC, &g)),
            ..spec(
                "x_reflection_changes_magnitude",
                reading_setting(inp, Setting::Paper),
                "A reflection of the configuration with respect to x always changes the magnitude of the drift but the sign reverses just for a few values of Gamma",
                ORDERED_SOURCE,
            )
        },
        d,
        json!({"units": units}),
    );

    // sign_inversions_with_gamma (nominal window) and its regime version
    let count = |lo: f64, hi: f64| -> (usize, usize, Vec<Value>) {
        let mut best = 0;
        let mut most_points = 0;
        let mut rows = Vec::new();
        for l in ordered::ASYMMETRIC {
            let mut pts: Vec<&OPoint> = intact
                .iter()
                .filter(|p| p.label == l && p.gamma >= lo - 1e-9 && p.gamma <= hi + 1e-9)
                .filter(|p| ostate(p, t) == DriftState::Drifts)
                .collect();
            pts.sort_by(|a, b| a.gamma.total_cmp(&b.gamma));
            let changes = pts
                .windows(2)
                .filter(|w| w[0].mean * w[1].mean < 0.0)
                .count();
            best = best.max(changes);
            most_points = most_points.max(pts.len());
            rows.push(json!({"layout": l, "drifting_points": pts.len(), "sign_changes": changes}));
        }
        (best, most_points, rows)
    };
    let decide_inv = |best: usize, most: usize, reason_none: &str| Decision {
        verdict: if best >= 2 {
            Verdict::Reproduced
        } else if best == 0 && most >= 3 {
            Verdict::NotReproduced
        } else {
            Verdict::Inconclusive
        },
        value: Some(best as f64),
        margin: json!({"largest_count_minus_2": best as f64 - 2.0}),
        reason: (best < 2 && !(best == 0 && most >= 3)).then(|| reason_none.to_string()),
    };
    let (lo, hi) = ordered::ZOOM;
    let (best, most, rows) = count(lo, hi);
    let zoom_intact = intact
        .iter()
        .any(|p| ordered::ASYMMETRIC.contains(&p.label.as_str()) && p.gamma >= lo && p.gamma <= hi);
    let d = decide_inv(
        best,
        most,
        if zoom_intact {
            "fewer than 2 sign changes between drifting points and fewer than 3 drifting points"
        } else {
            STRUCTURE_BROKEN
        },
    );
    b.evidence(
        Spec {
            criterion: "per asymmetric layout, sign changes between consecutive intact points in the state drifts in 0.8 <= Gamma <= 1.05: reproduced if some layout has >= 2; not_reproduced at 0 changes when some layout has >= 3 drifting points there; else inconclusive".into(),
            change: "the floor (an undetermined or still point's sign is not counted)",
            structure: Some(structure_note(&intact, &ordered::ASYMMETRIC, &g.iter().cloned().filter(|x| *x >= lo && *x <= hi).collect::<Vec<_>>())),
            ..spec(
                "sign_inversions_with_gamma",
                reading_setting(inp, Setting::Paper),
                "a variation of Gamma with keeping the same layout of defects brings to multiple inversions of sgn(<V_x^CM>) in the region 0.8 <= Gamma <= 1.05 (Fig. 2d)",
                ORDERED_SOURCE,
            )
        },
        d,
        json!({"layouts": rows}),
    );
    let (best, most, rows) = count(f64::NEG_INFINITY, f64::INFINITY);
    let mut d = decide_inv(
        best,
        most,
        "fewer than 2 sign changes between drifting points",
    );
    d.reason = Some(match d.reason {
        Some(r) => format!("{r}; regime map pending (counts with the extensions)"),
        None => "regime map pending (counts with the extensions)".into(),
    });
    b.evidence(
        Spec {
            statement: "the sign of <V_x^CM> changes with Gamma at fixed (intact) structure (regime version)",
            criterion: "the same count on the intact, drifting points of every grid Gamma".into(),
            v1: None,
            structure: Some("intact points only".into()),
            ..spec(
                "sign_inversions_with_gamma_regime",
                Setting::regime("sign_inversions_with_gamma"),
                "paper (regime): Fig. 2d, the sign changes with fixed structure",
                ORDERED_SOURCE,
            )
        },
        d,
        json!({"layouts": rows}),
    );

    // exact_mirror_pairs_reverse: consistency
    let det = inp.details("exact_mirror_pairs_reverse");
    let horizon_ok = jf(&det["horizon_seconds"]) <= jf(&det["transient_seconds"]);
    let (mut k, mut n) = (0, 0);
    for p in det["pairs"].as_array().into_iter().flatten() {
        let (a, sa, c, sc) = (
            jf(&p["drift"]),
            jf(&p["drift_se"]),
            jf(&p["mirror_drift"]),
            jf(&p["mirror_drift_se"]),
        );
        if drift_state_bounded(a, sa, R_ORDERED, MIN_INTACT_SECONDS, t) == DriftState::Drifts
            && drift_state_bounded(c, sc, R_ORDERED, MIN_INTACT_SECONDS, t) == DriftState::Drifts
        {
            n += 1;
            if a * c < 0.0 {
                k += 1;
            }
        }
    }
    let mut d = decide_fraction(k, n, FRACTION_PASS);
    if !horizon_ok {
        d = Decision::inconclusive("the mirror horizon is not inside the transient");
    }
    let result = as_consistency(&d);
    b.consistency(
        Spec {
            criterion: format!(
                "pairs (run, exact mirror of its initial state) at Gamma 0.7 whose both sides \
                 drift (state drifts): holds when at least {FRACTION_PASS} of at least \
                 {MIN_DECIDING_UNITS} reverse, fails below, untested otherwise"
            ),
            change: "a run and its exact mirror image are one realization and its mirror: the equations' symmetry, not the paper's BL/BR statement",
            ..spec(
                "exact_mirror_pairs_reverse",
                Setting::Paper,
                "Gamma 0.7 of Fig. 3e-h",
                ORDERED_SOURCE,
            )
        },
        result,
        d,
        json!({"pairs_both_drifting": n, "reversed": k}),
    );
    b.pending(
        Spec {
            statement: "Each profile is asymmetric and properly inverted under a z-reflection (Fig. 3e)",
            criterion: "RULES_V2 4.3 plate_profile_inverted_by_z_mirror".into(),
            v1: None,
            ..spec(
                "plate_profile_inverted_by_z_mirror",
                reading_setting(inp, Setting::by_rule("PLATE_GAMMA = 0.7")),
                "The profiles, along x of the mean normal pressure and the mean compenetration ... Fig. 3e",
                "the plate runs' intact fractions (not stored)",
            )
        },
        "the plate runs' intact fractions are not in the committed bottom_grains.csv",
    );
}

// ================================================================ claim_sliding

const SLIDING_SOURCE: &str = "committed report/claim_sliding/runs.csv and summary.json details";

fn sliding_checks(b: &mut Builder) {
    let inp = b.inp;
    let t = jf(inp.metric("measured_seconds"));
    let groups: [(&str, f64, bool); 4] = [
        ("ordered", sliding::DRIFT_GAMMA, true),
        ("ordered", sliding::PAPER_GAMMA, true),
        ("random", 0.7, false),
        ("random", 1.5, false),
    ];
    let setting = |ord: bool, g: f64| -> (Setting, &'static str) {
        if !ord {
            (Setting::Extension, "our extension (random packings)")
        } else if (g - sliding::PAPER_GAMMA).abs() < 1e-9 {
            (
                Setting::Paper,
                "These three panels are obtained with BL and Gamma = 1.25 (Fig. 4 caption)",
            )
        } else {
            (
                Setting::regime(&format!(
                    "sliding_carries_displacement_ordered_G{}",
                    sliding::PAPER_GAMMA
                )),
                "paper (regime): the layout's regime, intact BL at the Gamma where it holds",
            )
        }
    };
    for (fam, g, ord) in groups {
        let rows: Vec<_> = inp
            .runs
            .iter()
            .filter(|r| (num(r, "gamma") - g).abs() < 1e-9)
            .filter(|r| {
                let f = r.get("family").map(String::as_str).unwrap_or("");
                if ord {
                    sliding::MIRROR_LABELS.contains(&f)
                } else {
                    !sliding::MIRROR_LABELS.contains(&f)
                }
            })
            .collect();
        let r_min = if ord { R_ORDERED } else { R_RANDOM };
        let intact = |r: &&&std::collections::BTreeMap<String, String>| {
            !ord || intact_window(num(r, "intact_fraction"))
        };
        let n_intact = rows.iter().filter(intact).count();
        let structure = ord.then(|| {
            format!(
                "{n_intact} of {} runs intact over >= 80 % of the window",
                rows.len()
            )
        });
        // sliding_carries_displacement
        let q: Vec<_> = rows
            .iter()
            .filter(intact)
            .filter(|r| {
                drift_state(
                    num(r, "vx_mean_m_per_s"),
                    num(r, "vx_se"),
                    drift_floor(r_min, t),
                ) == DriftState::Drifts
            })
            .collect();
        let name = format!("sliding_carries_displacement_{fam}_G{g}");
        let d = if ord && n_intact == 0 {
            Decision::inconclusive(STRUCTURE_BROKEN)
        } else if q.len() < MIN_POINT_RUNS {
            Decision::inconclusive(&format!(
                "too few runs drifting visibly: {} (at least {MIN_POINT_RUNS})",
                q.len()
            ))
        } else {
            let f: Vec<(f64, f64)> = q
                .iter()
                .map(|r| (num(r, "f_sliding"), num(r, "f_sliding_se")))
                .collect();
            let (fm, fs) = combine(&f);
            let tf = q.iter().map(|r| num(r, "time_sliding")).sum::<f64>() / q.len() as f64;
            let k = SIGNIFICANCE_K;
            let v = if fm - k * fs > 0.5 && fm - k * fs > tf {
                Verdict::Reproduced
            } else if fm + k * fs < 0.5 {
                Verdict::NotReproduced
            } else {
                Verdict::Inconclusive
            };
            Decision {
                verdict: v,
                value: Some(fm),
                margin: json!({"f_minus_3se_minus_half": fm - k * fs - 0.5, "f_minus_3se_minus_time_fraction": fm - k * fs - tf, "half_minus_f_plus_3se": 0.5 - fm - k * fs, "runs": q.len()}),
                reason: (v == Verdict::Inconclusive)
                    .then(|| "the interval straddles 1/2 or the time fraction".into()),
            }
        };
        let (st, words) = setting(ord, g);
        b.evidence(
            Spec {
                criterion: format!("runs whose drift is visible (state drifts, floor 0.1 R_min / T){}; at least {MIN_POINT_RUNS}; f = Delta X^b_sl / Delta X_cm combined: reproduced if f - 3 se > 0.5 and > the sliding time fraction, not if f + 3 se < 0.5", if ord { " and whose window is intact" } else { "" }),
                change: "a fraction of a sub-floor displacement is a fraction of nothing; gating; at least 3 runs",
                structure: structure.clone(),
                ..spec(&name, st, words, SLIDING_SOURCE)
            },
            d,
            json!({"qualifying_runs": q.len(), "runs": rows.len()}),
        );
        // stick_slip_between_layers
        let q: Vec<_> = rows
            .iter()
            .filter(intact)
            .filter(|r| num(r, "sliding_ends") >= sliding::MIN_EVENTS as f64)
            .filter(|r| {
                num(r, "rel_rise_excess").is_finite() && num(r, "rel_drop_excess").is_finite()
            })
            .collect();
        let name = format!("stick_slip_between_layers_{fam}_G{g}");
        let d = if ord && n_intact == 0 {
            Decision::inconclusive(STRUCTURE_BROKEN)
        } else if q.len() < MIN_POINT_RUNS {
            Decision::inconclusive(&format!(
                "too few runs with >= {} sliding ends: {} (at least {MIN_POINT_RUNS})",
                sliding::MIN_EVENTS,
                q.len()
            ))
        } else {
            let rise: Vec<(f64, f64)> = q
                .iter()
                .map(|r| (num(r, "rel_rise_excess"), f64::NAN))
                .collect();
            let drop: Vec<(f64, f64)> = q
                .iter()
                .map(|r| (num(r, "rel_drop_excess"), f64::NAN))
                .collect();
            let (rm, rs) = combine(&rise);
            let (dm, ds) = combine(&drop);
            let k = SIGNIFICANCE_K;
            let e = sliding::MIN_RELATIVE_EFFECT;
            let ok = |m: f64, s: f64| m > k * s && m >= e;
            let v = if ok(rm, rs) && ok(dm, ds) {
                Verdict::Reproduced
            } else if rm + k * rs < e || dm + k * ds < e {
                Verdict::NotReproduced
            } else {
                Verdict::Inconclusive
            };
            let (sm, ss) = if rm <= dm { (rm, rs) } else { (dm, ds) };
            Decision {
                verdict: v,
                value: Some(sm),
                margin: json!({"smaller_minus_3se": sm - k * ss, "smaller_minus_effect": sm - e, "rise": rm, "rise_se": rs, "drop": dm, "drop_se": ds, "runs": q.len()}),
                reason: (v == Verdict::Inconclusive)
                    .then(|| "an excess's interval straddles its bars".into()),
            }
        };
        let (st, words) = setting(ord, g);
        let st = match st {
            Setting::PaperRegime { .. } => Setting::regime(&format!(
                "stick_slip_between_layers_ordered_G{}",
                sliding::PAPER_GAMMA
            )),
            s => s,
        };
        b.evidence(
            Spec {
                criterion: format!("runs with >= {} sliding ends{}; at least {MIN_POINT_RUNS}; the relative rise and drop excesses combined over runs (spread error): reproduced when both are > 3 se and >= {}, not when either + 3 se < {}", sliding::MIN_EVENTS, if ord { " and an intact window" } else { "" }, sliding::MIN_RELATIVE_EFFECT, sliding::MIN_RELATIVE_EFFECT),
                change: "v1 decided not_reproduced on BL 0 % intact (gating); the same effect size on both sides",
                structure,
                ..spec(&name, st, words, SLIDING_SOURCE)
            },
            d,
            json!({"qualifying_runs": q.len()}),
        );
    }

    // drift_towards_lower_friction: consistency
    let det = inp.details("drift_towards_lower_friction");
    let (mut k, mut n) = (0, 0);
    for r in det["runs"].as_array().into_iter().flatten() {
        let ord = sliding::MIRROR_LABELS.contains(&r["label"].as_str().unwrap_or(""));
        let vx = jf(&r["vx_mean"]);
        let se = (vx / jf(&r["z"])).abs();
        let st = drift_state(
            vx,
            se,
            drift_floor(if ord { R_ORDERED } else { R_RANDOM }, t),
        );
        if st == DriftState::Drifts && r["asymmetry_significant"] == true {
            n += 1;
            if r["towards_lower_gamma"] == true {
                k += 1;
            }
        }
    }
    let d = decide_fraction(k, n, FRACTION_PASS);
    b.consistency(
        Spec {
            criterion: format!("runs drifting visibly with a significant gamma+ - gamma-: holds when at least {FRACTION_PASS} of at least {MIN_DECIDING_UNITS} drift towards the lower gamma"),
            change: "momentum balance: gamma+ < gamma- exactly when the bottom layer's mean v_x is positive (its own note); restates the drift's sign. Independent test: none",
            ..spec("drift_towards_lower_friction", Setting::Paper, "Comparing with Fig. 2d clarifies that the drift occurs towards lower friction (Fig. 3f)", SLIDING_SOURCE)
        },
        as_consistency(&d),
        d,
        json!({"runs": n, "agreeing": k}),
    );
    let det = inp.details("mirror_swaps_gammas");
    let (mut k, mut n) = (0, 0);
    for p in det["pairs"].as_array().into_iter().flatten() {
        if p["both_significant"] == true
            && intact_window(jf(&p["intact_a"]))
            && intact_window(jf(&p["intact_b"]))
        {
            n += 1;
            if p["swapped"] == true {
                k += 1;
            }
        }
    }
    let d = decide_fraction(k, n, FRACTION_PASS);
    b.consistency(
        Spec {
            criterion: format!("pairs (BL, BR) of the same seed and Gamma, both windows intact, both asymmetries significant: holds when at least {FRACTION_PASS} of at least {MIN_DECIDING_UNITS} swap"),
            change: "by momentum balance the sign of gamma+ - gamma- is the bottom layer's drift's sign: the swap restates that BL and BR drift in opposite directions. Independent test: none beyond z_mirror_reverses_drift",
            ..spec("mirror_swaps_gammas", Setting::Paper, "also this frictional asymmetry is inverted under z-reflection of packing (Fig. 3f)", SLIDING_SOURCE)
        },
        as_consistency(&d),
        d,
        json!({"pairs": n, "swapped": k}),
    );
}

// ================================================================ co-variation claims

fn covariation_runs(det: &Value) -> Vec<(f64, f64)> {
    det["per_run"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|r| {
            (
                jf(&r["covariation"]["excess"]),
                jf(&r["covariation"]["surrogate_sd"]),
            )
        })
        .collect()
}

const DETAILS_SOURCE: &str = "committed summary.json (the v1 checks' per-run details)";

fn contacts_checks(b: &mut Builder) {
    for g in contacts::GAMMAS {
        let (st, words) = if (g - 0.7).abs() < 1e-9 {
            (
                Setting::by_rule("the grid Gamma nearest 0.7, the Gamma of our Fig. 2a panels"),
                "Fig. 3a-b compares Z(t) with V_x^CM(t): they often change together",
            )
        } else {
            (
                Setting::Extension,
                "our extension (Gamma 1.0: the paper names none)",
            )
        };
        let gname = if g == 1.0 {
            "1".to_string()
        } else {
            format!("{g}")
        };
        let name = format!("z_and_drift_change_together_G{gname}");
        let det = b.inp.details(&name).clone();
        let d = decide_covariation_v2(&covariation_runs(&det));
        b.evidence(
            Spec {
                criterion: "the co-variation excess combined over runs: reproduced if e > 3 se and e > 0.1, not if e + 3 se < 0.1; at least 3 runs".into(),
                change: "at least 3 runs; margins",
                ..spec(&name, st.clone(), words, DETAILS_SOURCE)
            },
            d,
            Value::Null,
        );
        let small: Vec<f64> = det["per_run"]
            .as_array()
            .into_iter()
            .flatten()
            .map(|r| jf(&r["covariation"]["small_change"]))
            .filter(|x| x.is_finite())
            .collect();
        let k = small
            .iter()
            .filter(|x| **x < contacts::SMALL_CHANGE)
            .count();
        let mut d = decide_fraction(k, small.len(), MAJORITY);
        if let Value::Object(m) = &mut d.margin {
            m.insert("median".into(), json!(crate::util::stats::median(&small)));
        }
        let name = format!("z_changes_below_1_percent_G{gname}");
        b.evidence(
            Spec {
                criterion: format!("units = runs; a run agrees when its median |dZ|/<Z> over the top 10 % of |dV| is < {}; fraction rule against {MAJORITY}", contacts::SMALL_CHANGE),
                change: "no inconclusive band in v1: median < bar is the majority fraction with its Wilson band and 5 runs",
                ..spec(&name, st, "changes of Z(t) can be smaller than 1 %", DETAILS_SOURCE)
            },
            d,
            json!({"runs": small.len(), "below": k}),
        );
    }
}

fn cubic(b: &mut Builder) {
    let inp = b.inp;
    let t = jf(inp.metric("measured_seconds"));
    let vf = drift_floor(R_ORDERED, t);
    let det = inp.details("cubic_collective_drift_xy");
    let states: Vec<DriftState> = det["per_run"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|r| {
            drift_state_xy(
                jf(&r["vx"]),
                jf(&r["vx_se"]),
                jf(&r["vy"]),
                jf(&r["vy_se"]),
                vf,
            )
        })
        .collect();
    let k = states.iter().filter(|s| **s == DriftState::Drifts).count();
    let n = states
        .iter()
        .filter(|s| **s != DriftState::Undetermined)
        .count();
    let words = "Collective drifts are observed also in the 3D realistic setups ... the cubic geometry shaken at Gamma = 10.5 (supplement)";
    b.evidence(
        Spec {
            criterion: format!("per run the two-component drift state (chi2 > 11.829 and speed >= 0.2 mm / T drifts; still when the 3-se box is below the floor); fraction of drifting over decided runs against {MAJORITY}"),
            change: "floor; the band and the minimum of 5 runs",
            ..spec("cubic_collective_drift_xy", Setting::Paper, words, DETAILS_SOURCE)
        },
        decide_fraction(k, n, MAJORITY),
        json!({"states": states.iter().map(|s| s.as_str()).collect::<Vec<_>>()}),
    );
    let det = inp.details("cubic_persistent_theta_x_and_theta_y");
    let fr = |axis: &str| -> Vec<f64> {
        det[axis]["fractions"]
            .as_array()
            .into_iter()
            .flatten()
            .map(jf)
            .collect()
    };
    let (dx, dy) = (
        decide_persistence_v2(&fr("theta_x"), true),
        decide_persistence_v2(&fr("theta_y"), true),
    );
    let v = Verdict::combine([dx.verdict, dy.verdict]);
    b.evidence(
        Spec {
            criterion: "the persistence rule about x and about y (median persistent fraction >= 0.5 persistent, <= 0.2 not; at least 3 runs); both must hold".into(),
            change: "at least 3 runs",
            ..spec("cubic_persistent_theta_x_and_theta_y", Setting::Paper, "we observe persistent dynamics for both theta_yi(t) and theta_xi(t) (supplement, Gamma 10.5)", DETAILS_SOURCE)
        },
        Decision {
            verdict: v,
            value: dx.value.zip(dy.value).map(|(a, c)| a.min(c)),
            margin: json!({"x": dx.margin, "y": dy.margin}),
            reason: (v == Verdict::Inconclusive).then(|| "a median lies between the bars".into()),
        },
        Value::Null,
    );
    for name in [
        "cubic_z_and_speed_change_together",
        "cubic_z_and_orientation_change_together",
    ] {
        let d = decide_covariation_v2(&covariation_runs(inp.details(name)));
        b.evidence(
            Spec {
                criterion: "the co-variation rule with at least 3 runs".into(),
                change: "at least 3 runs; margins",
                ..spec(
                    name,
                    Setting::Paper,
                    "similar correlations are present here too (Fig. 3c-d)",
                    DETAILS_SOURCE,
                )
            },
            d,
            Value::Null,
        );
    }
}

fn cylinder(b: &mut Builder) {
    let inp = b.inp;
    let t = jf(inp.metric("measured_seconds"));
    let geometry = inp
        .metric("geometry")
        .as_str()
        .unwrap_or("base")
        .to_string();
    let setting = |s: Setting| {
        if geometry == "base" {
            s
        } else {
            Setting::Extension
        }
    };
    let of = rotation_floor(R_ORDERED, R_CYLINDER, t);
    let det = inp.details("cylinder_collective_rotation");
    let states: Vec<DriftState> = det["per_run"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|r| drift_state(jf(&r["omega_c"]), jf(&r["omega_c_se"]), of))
        .collect();
    let k = states.iter().filter(|s| **s == DriftState::Drifts).count();
    let n = states
        .iter()
        .filter(|s| **s != DriftState::Undetermined)
        .count();
    b.evidence(
        Spec {
            criterion: format!("per run the rotation state of Omega_c against the azimuthal floor 0.1 R_min sqrt(2) / (R_c T) = {of:.3e} rad/s; fraction rotating over decided runs against {MAJORITY}, both Gammas pooled"),
            change: "the floor; the band and the minimum of 5 runs",
            ..spec("cylinder_collective_rotation", setting(Setting::Paper), "the collective motion is a rotation around the central axis (Fig. 3d)", DETAILS_SOURCE)
        },
        decide_fraction(k, n, MAJORITY),
        json!({"states": states.iter().map(|s| s.as_str()).collect::<Vec<_>>(), "floor_rad_per_s": of}),
    );
    let d = decide_covariation_v2(&covariation_runs(
        inp.details("cylinder_z_and_rotation_change_together"),
    ));
    b.evidence(
        Spec {
            criterion: "the co-variation rule with at least 3 runs".into(),
            change: "at least 3 runs; margins",
            ..spec(
                "cylinder_z_and_rotation_change_together",
                setting(Setting::Paper),
                "Fig. 3d",
                DETAILS_SOURCE,
            )
        },
        d,
        Value::Null,
    );
    for name in [
        "cylinder_persistent_theta_z_G19.5",
        "cylinder_persistent_theta_z_G39.8",
    ] {
        let f: Vec<f64> = inp.details(name)["per_run"]
            .as_array()
            .into_iter()
            .flatten()
            .map(|r| jf(&r["persistent_fraction"]))
            .collect();
        b.evidence(
            Spec {
                criterion: "the persistence rule about z (at least 3 runs)".into(),
                change: "at least 3 runs",
                ..spec(
                    name,
                    setting(Setting::Paper),
                    "the cylindrical setup with Gamma = 19.5 (a) ... theta_z (supplement)",
                    DETAILS_SOURCE,
                )
            },
            decide_persistence_v2(&f, true),
            Value::Null,
        );
    }
}

// ================================================================ claim_rotations

fn per_run(det: &Value) -> Vec<&Value> {
    det["per_run"].as_array().into_iter().flatten().collect()
}

fn rotations(b: &mut Builder) {
    let inp = b.inp;
    let t = jf(inp.metric("measured_seconds"));
    // random_walls: persistence (evidence) and no drift (consistency)
    let det = inp.details("random_walls_persistent_without_drift").clone();
    let f: Vec<f64> = per_run(&det)
        .iter()
        .map(|r| jf(&r["persistent_fraction"]))
        .collect();
    b.evidence(
        Spec {
            statement: "In Fig. 2Dl a we plot theta_yi(t) for all the 60 grains ... shows a persistent motion for almost all the grains in the system",
            criterion: "the persistence rule expecting persistence (at least 3 runs)".into(),
            v1: Some("random_walls_persistent_without_drift"),
            change: "split: the no-drift half is the hard walls' geometry (consistency)",
            ..spec("random_walls_persistent", Setting::Paper, "Gamma 0.85, hard walls", DETAILS_SOURCE)
        },
        decide_persistence_v2(&f, true),
        Value::Null,
    );
    let p = &det["drift_point"];
    let d = decide_null(&[(jf(&p["mean"]), jf(&p["se"]), drift_floor(R_RANDOM, t))]);
    b.consistency(
        Spec {
            statement: "the presence of hard walls in the x direction prevents the occurrence of the collective drift",
            criterion: "the null rule on the runs' point (floor 0.15 mm / T)".into(),
            v1: Some("random_walls_persistent_without_drift"),
            change: "the hard x walls bound X_cm to the box: geometry, not evidence. Independent test: none",
            ..spec("random_walls_no_drift", Setting::Paper, "Gamma 0.85, hard walls", DETAILS_SOURCE)
        },
        as_consistency(&d),
        d,
        Value::Null,
    );
    // random_persistent_with_drift
    let det = inp.details("random_persistent_with_drift");
    let runs = per_run(det);
    let f: Vec<f64> = runs.iter().map(|r| jf(&r["persistent_fraction"])).collect();
    let dp = decide_persistence_v2(&f, true);
    let both = runs
        .iter()
        .filter(|r| {
            drift_state(jf(&r["vx_mean"]), jf(&r["vx_se"]), drift_floor(R_RANDOM, t))
                == DriftState::Drifts
                && jf(&r["persistent_fraction"]) >= 0.5
        })
        .count();
    let v = match dp.verdict {
        Verdict::NotReproduced => Verdict::NotReproduced,
        Verdict::Reproduced if both >= 1 => Verdict::Reproduced,
        _ => Verdict::Inconclusive,
    };
    b.evidence(
        Spec {
            criterion: "persistent family (persistence rule, at least 3 runs) and at least one run drifting visibly (state drifts, floor 0.15 mm / T) with its own persistent fraction >= 0.5".into(),
            change: "a run drifts only visibly (the floor)",
            ..spec("random_persistent_with_drift", Setting::Paper, "in the equivalent setup with PBC ... the single particle persistent motion and the collective one can be observed at the same time (Gamma 0.7)", DETAILS_SOURCE)
        },
        Decision {
            verdict: v,
            value: dp.value,
            margin: json!({"persistence": dp.margin, "runs_drifting_visibly_and_persistent": both}),
            reason: (v == Verdict::Inconclusive).then(|| "no run drifts visibly while persistent, or the median lies between the bars".into()),
        },
        Value::Null,
    );
    // ordered persistence checks, gated per run
    for (name, expect, words) in [
        ("fc_not_persistent", false, "there is not any evident long memory effect in the single particle rotational dynamics (FC, Gamma 0.7)"),
        ("tr_persistent", true, "Also in all these cases the persistent motion of the grains rotation is observed (TR, Gamma 0.7)"),
        ("tl_persistent", true, "Also in all these cases the persistent motion of the grains rotation is observed (TL, Gamma 0.7)"),
    ] {
        let runs = per_run(inp.details(name));
        let ok: Vec<f64> = runs
            .iter()
            .filter(|r| intact_window(jf(&r["intact_fraction"])))
            .map(|r| jf(&r["persistent_fraction"]))
            .collect();
        let d = if ok.is_empty() {
            Decision::inconclusive(STRUCTURE_BROKEN)
        } else {
            decide_persistence_v2(&ok, expect)
        };
        b.evidence(
            Spec {
                criterion: "the persistence rule on the runs whose window is intact (>= 80 %), at least 3".into(),
                change: "gating per run; at least 3 runs",
                structure: Some(format!("{} of {} runs intact", ok.len(), runs.len())),
                ..spec(name, Setting::Paper, words, DETAILS_SOURCE)
            },
            d,
            Value::Null,
        );
    }
    // sd_persistent_without_drift
    let det = inp.details("sd_persistent_without_drift");
    let runs = per_run(det);
    let ok: Vec<&&Value> = runs
        .iter()
        .filter(|r| intact_window(jf(&r["intact_fraction"])))
        .collect();
    let d = if ok.len() < MIN_POINT_RUNS {
        Decision::inconclusive(STRUCTURE_BROKEN)
    } else {
        let dp = decide_persistence_v2(
            &ok.iter()
                .map(|r| jf(&r["persistent_fraction"]))
                .collect::<Vec<_>>(),
            true,
        );
        let units: Vec<(f64, f64, f64)> = ok
            .iter()
            .map(|r| {
                (
                    jf(&r["vx_mean"]),
                    jf(&r["vx_se"]),
                    drift_floor(R_ORDERED, t),
                )
            })
            .collect();
        let (m, s) = combine(&units.iter().map(|u| (u.0, u.1)).collect::<Vec<_>>());
        let dn = decide_null(&[(m, s, drift_floor(R_ORDERED, t))]);
        let v = Verdict::combine([dp.verdict, dn.verdict]);
        Decision {
            verdict: v,
            value: dp.value,
            margin: json!({"persistence": dp.margin, "no_drift": dn.margin}),
            reason: (v == Verdict::Inconclusive).then(|| "a half is undecided".into()),
        }
    };
    b.evidence(
        Spec {
            criterion: "on the intact runs (>= 80 % of the window, at least 3): persistent, and their combined drift still by the null rule".into(),
            change: "v1 reproduced on SD with intact fraction 0.00: gating; the floor",
            structure: Some(format!("{} of {} runs intact", ok.len(), runs.len())),
            ..spec("sd_persistent_without_drift", Setting::Paper, "the SD case shows long memory effects just in the single particle dynamics (Gamma 0.7)", DETAILS_SOURCE)
        },
        d,
        Value::Null,
    );
    // bottom-layer rolling: the runs' intact fractions from the family's persistence check
    for (name, fam_check) in [
        ("tr_bottom_layer_rolling", "tr_persistent"),
        ("tl_bottom_layer_rolling", "tl_persistent"),
    ] {
        let intact_of = |seed: &Value| -> f64 {
            per_run(inp.details(fam_check))
                .iter()
                .find(|r| &r["seed"] == seed)
                .map_or(f64::NAN, |r| jf(&r["intact_fraction"]))
        };
        let runs = per_run(inp.details(name));
        let n_intact = runs
            .iter()
            .filter(|r| intact_window(intact_of(&r["seed"])))
            .count();
        let q: Vec<(f64, f64)> = runs
            .iter()
            .filter(|r| intact_window(intact_of(&r["seed"])))
            .filter(|r| {
                drift_state(
                    jf(&r["bottom"]["vx"]),
                    jf(&r["bottom"]["vx_se"]),
                    drift_floor(R_ORDERED, t),
                ) == DriftState::Drifts
            })
            .map(|r| (jf(&r["bottom"]["ratio"]), jf(&r["bottom"]["ratio_se"])))
            .collect();
        let d = if n_intact == 0 {
            Decision::inconclusive(STRUCTURE_BROKEN)
        } else if q.len() < MIN_POINT_RUNS {
            Decision::inconclusive(&format!(
                "too few intact runs whose bottom layer translates visibly: {}",
                q.len()
            ))
        } else {
            let (r, s) = combine(&q);
            let k = SIGNIFICANCE_K;
            let tol = crate::study::claims::rotations::PURE_ROLLING_TOL;
            let outside = r + k * s < 1.0 - tol || r - k * s > 1.0 + tol;
            let inside = r - k * s >= 1.0 - tol && r + k * s <= 1.0 + tol;
            let v = if r - k * s > 0.0 && outside {
                Verdict::Reproduced
            } else if r + k * s < 0.0 || inside {
                Verdict::NotReproduced
            } else {
                Verdict::Inconclusive
            };
            Decision {
                verdict: v,
                value: Some(r),
                margin: json!({"ratio_minus_3se": r - k * s, "se": s, "runs": q.len()}),
                reason: (v == Verdict::Inconclusive)
                    .then(|| "the ratio's interval reaches 0 or the pure-rolling band".into()),
            }
        };
        b.evidence(
            Spec {
                criterion: "intact runs whose bottom layer translates visibly (state drifts, floor 0.2 mm / T), at least 3: r = <R omega_y>/<v_x> combined; reproduced if r - 3 se > 0 and r +- 3 se outside 1 +- 0.1; not if r + 3 se < 0 or inside".into(),
                change: "the floor; gating; at least 3 runs",
                structure: Some(format!("{n_intact} of {} runs intact", runs.len())),
                ..spec(name, Setting::Paper, "the condition of pure rolling (<R omega_yi>/<v_xi> ~ 1) is only partially satisfied (Gamma 0.7)", DETAILS_SOURCE)
            },
            d,
            Value::Null,
        );
    }
    // checks whose per-run intact fractions are not matched to their runs in the details
    for (name, words) in [
        ("mirror_tr_tl_specular_senses", "the distribution of the trajectory verses for TR and TL is approximately specular (Gamma 0.7)"),
        ("tr_g125_bottom_layer_both_senses", "the bottom theta_yi's for Gamma = 1.25 rotate in both the verses within the same configuration"),
        ("tl_g125_bottom_layer_both_senses", "the bottom theta_yi's for Gamma = 1.25 rotate in both the verses within the same configuration"),
        ("tr_walls_bottom_not_persistent_upper_persistent", "without periodic boundary conditions along x, the coordinated rolling of the bottom particles disappears ... very strong on the upper layers (Gamma 0.7)"),
        ("tl_walls_bottom_not_persistent_upper_persistent", "without periodic boundary conditions along x, the coordinated rolling of the bottom particles disappears ... very strong on the upper layers (Gamma 0.7)"),
    ] {
        let s = &inp.details(name)["structure"];
        let fr: Vec<f64> = s["intact_fractions"].as_array().into_iter().flatten().map(jf).collect();
        let intact = fr.iter().filter(|x| intact_window(**x)).count();
        let structure = Some(format!("{intact} of {} runs intact", fr.len()));
        if !fr.is_empty() && intact == 0 {
            b.evidence(
                Spec { criterion: "v1's rule on the runs whose window is intact (RULES_V2 4.6)".into(), change: "gating per run", structure, ..spec(name, Setting::Paper, words, DETAILS_SOURCE) },
                Decision::inconclusive(STRUCTURE_BROKEN),
                Value::Null,
            );
        } else {
            b.pending(
                Spec { criterion: "v1's rule on the runs whose window is intact (RULES_V2 4.6)".into(), change: "gating per run", structure, ..spec(name, Setting::Paper, words, "per-grain rates of the intact runs (not stored)") },
                "the per-grain rates of the intact runs are not stored",
            );
        }
    }
}

// ================================================================ claim_scaling

const SCALING_SOURCE: &str = "committed summary.json (v1 fits) and ordered_points.csv";

fn scaling(b: &mut Builder) {
    let inp = b.inp;
    let interval = |name: &str, targets: &[(&str, f64)]| -> Decision {
        let c = inp.v1_check(name);
        let fit = &inp.details(name)["fit"];
        let (lo, hi) = (jf(&fit["ci_lo"]), jf(&fit["ci_hi"]));
        let mut m = serde_json::Map::new();
        for (k, t) in targets {
            let dist = if *t < lo {
                lo - t
            } else if *t > hi {
                t - hi
            } else {
                -(t - lo).min(hi - t)
            };
            m.insert(format!("interval_distance_to_{k}"), json!(dist));
        }
        let v: Verdict = c
            .and_then(|c| serde_json::from_value(c["verdict"].clone()).ok())
            .unwrap_or(Verdict::Inconclusive);
        Decision {
            verdict: v,
            value: c.and_then(|c| c["value"].as_f64()),
            margin: Value::Object(m),
            reason: (v == Verdict::Inconclusive)
                .then(|| format!("the 95 % interval [{lo:.3}, {hi:.3}] does not decide")),
        }
    };
    for (g, gname) in [(0.7, "0_7"), (1.5, "1_5"), (3.0, "3")] {
        let name = format!("drift_exponent_gamma_{gname}");
        let d = interval(&name, &[("minus_half", -0.5), ("zero", 0.0)]);
        b.evidence(
            Spec {
                criterion: "unchanged: reproduced if the 95 % interval of the exponent of A contains -1/2 and excludes 0; not if it excludes -1/2 (negative distance: inside)".into(),
                change: "unchanged (a scaling of a magnitude: no floor); margins added",
                ..spec(&name, Setting::by_rule(&format!("scaling::GAMMAS ({g})")), "we observe a reduction of the drift as 1/sqrt(N) when the system size is scaled horizontally (Fig. 4e)", SCALING_SOURCE)
            },
            d,
            Value::Null,
        );
    }
    for gname in ["1_5", "3"] {
        let name = format!("d_exponent_gamma_{gname}");
        b.evidence(
            Spec {
                criterion:
                    "unchanged (band [0.1, 40] Hz): the interval of the exponent of D against -1"
                        .into(),
                change: "unchanged; margins added",
                ..spec(
                    &name,
                    Setting::Paper,
                    "For Gamma > 1 it follows a scaling D ~ 1/N",
                    SCALING_SOURCE,
                )
            },
            interval(&name, &[("minus_one", -1.0)]),
            Value::Null,
        );
        let name = format!("ratio_flat_gamma_{gname}");
        b.evidence(
            Spec {
                criterion: "unchanged: the interval of the exponent of D/<V>^2 against 0".into(),
                change: "unchanged; margins added",
                ..spec(
                    &name,
                    Setting::Paper,
                    "the quantity D/<V_x^CM>^2 ... is independent from N (Gamma > 1)",
                    SCALING_SOURCE,
                )
            },
            interval(&name, &[("zero", 0.0)]),
            Value::Null,
        );
    }
    b.pending(
        Spec {
            statement: "for Gamma < 1 it seems to reach a minimum at large N",
            criterion: "RULES_V2 4.9 d_minimum_gamma_0_7 (band [0.1 Hz, 185 Hz], response divided out, fit over N >= 8)".into(),
            v1: None,
            ..spec("d_minimum_gamma_0_7", Setting::Paper, "while for Gamma < 1 it seems to reach a minimum at large N", "the wide-band spectra of report/claim_scaling/runs (not yet computed)")
        },
        "the wide-band D of the committed runs is not computed yet",
    );
    // ordered checks: the reference drift's state, T bounded in [2 s, window]
    let window = jf(inp.metric("measured_seconds"));
    let words = "increasing the system size along x with a vanishing concentration of defects (c = 1/N) leads to the weakening of the drift ... non zero-asymptotic <V_x^CM> ... the drift is suppressed for large N";
    for name in [
        "ordered_c1n_weakens",
        "ordered_c05_levels_off",
        "ordered_c1_levels_off",
        "ordered_stack_suppressed",
    ] {
        let det = inp.details(name);
        let r = if det["reference"].is_object() {
            &det["reference"]
        } else {
            &det["drifts"][0]
        };
        let st = drift_state_bounded(
            jf(&r["mean"]),
            jf(&r["se"]),
            R_ORDERED,
            MIN_INTACT_SECONDS,
            window,
        );
        let v1v: Verdict = inp
            .v1_check(name)
            .and_then(|c| serde_json::from_value(c["verdict"].clone()).ok())
            .unwrap_or(Verdict::Inconclusive);
        let d = if !jf(&r["mean"]).is_finite() {
            Decision::inconclusive(STRUCTURE_BROKEN)
        } else if st != DriftState::Drifts {
            Decision {
                verdict: Verdict::Inconclusive,
                value: None,
                margin: json!({"reference_drift_in_largest_floors": jf(&r["mean"]).abs() / drift_floor(R_ORDERED, MIN_INTACT_SECONDS), "reference_drift_in_smallest_floors": jf(&r["mean"]).abs() / drift_floor(R_ORDERED, window)}),
                reason: Some(format!("the reference drift is {} (not visibly drifting: floor 0.2 mm / T, T in [2 s, {window} s])", st.as_str())),
            }
        } else {
            Decision {
                verdict: v1v,
                value: inp.v1_check(name).and_then(|c| c["value"].as_f64()),
                margin: Value::Null,
                reason: (v1v == Verdict::Inconclusive).then(|| "the ratio's interval does not decide (or structure broken at the largest N)".into()),
            }
        };
        b.evidence(
            Spec {
                criterion: "v1's ratio rule, with the reference drift in the state drifts (floor 0.2 mm / T, T the reference's intact time, bounded in [2 s, the window] until the records carry it)".into(),
                change: "the reference must drift visibly",
                structure: Some("intact parts of the runs (points with >= 3 runs intact 2 s)".into()),
                ..spec(name, Setting::by_rule("ordered_gamma_rule (Gamma 0.7), layout BL"), words, SCALING_SOURCE)
            },
            d,
            json!({"reference": r, "reference_state": st.as_str()}),
        );
    }
    b.pending(
        Spec {
            statement: "For finite defect concentration instead, we observe a non zero-asymptotic <V_x^CM> whose magnitude depends on c",
            criterion: "RULES_V2 4.9 ordered_asymptote_depends_on_c".into(),
            v1: None,
            ..spec("ordered_asymptote_depends_on_c", Setting::by_rule("ordered_gamma_rule (Gamma 0.7)"), "whose magnitude depends on c", "the points' intact times (not stored)")
        },
        "the largest-N points' intact times are not stored",
    );
    b.pending(
        Spec {
            criterion: "v1's thresholds on the stacks' runs whose windows are intact (RULES_V2 4.9 and section 10 item 6)".into(),
            change: "gating (a broken stack is not the paper's ordered stack)",
            ..spec("stack_sliding_never_above_5", Setting::by_rule("ordered_gamma_rule (Gamma 0.7)"), "for packings higher than N = 5, the sliding condition mu|F^N| ~ |F^T_x| is never satisfied", "the stacks' per-run intact windows (not stored)")
        },
        "the stacks' per-run intact windows are not stored",
    );
}

// ================================================================ claim_ratchet

fn ratchet(b: &mut Builder) {
    let inp = b.inp;
    let src = "committed summary.json (the ratchet's points; the model's own floor v_tol)";
    let det = inp.details("threshold_no_drift_below");
    let below = jf(&det["points_below"]);
    let ok = jf(&det["no_drift_below"]);
    let result = if !(below > 0.0) {
        Consistency::Untested
    } else if ok == below {
        Consistency::Holds
    } else {
        Consistency::Fails
    };
    b.consistency(
        Spec {
            criterion: "below the linear stick estimate A_th the upper variable never slips: holds when every point below 0.8 A_th has no drift".into(),
            change: "an exact zero by construction below the threshold; the part that could fail is drift_above_threshold",
            ..spec("threshold_no_drift_below", Setting::Paper, "the supplement's ratchet, at the caption's parameters", src)
        },
        result,
        Decision { verdict: Verdict::Inconclusive, value: Some(ok), margin: json!({"points_below": below}), reason: None },
        Value::Null,
    );
    // drift_above_threshold: the points of drift.csv above A_th(eps), eps != 0, F* = 1
    let thresholds: Vec<(f64, f64)> = det["thresholds"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|t| (jf(&t["epsilon"]), jf(&t["a_threshold"])))
        .collect();
    let pts = super::inputs::read_csv(&inp.dir.join("drift.csv")).unwrap_or_default();
    let (mut k, mut n) = (0, 0);
    for p in &pts {
        let eps = num(p, "epsilon");
        let Some(&(_, ath)) = thresholds.iter().find(|t| t.0 == eps) else {
            continue;
        };
        if eps == 0.0 || num(p, "f_star") != 1.0 || !(num(p, "a_x") > ath) {
            continue;
        }
        n += 1;
        if num(p, "drift").abs() > RATCHET_V_TOL + SIGNIFICANCE_K * num(p, "drift_stderr") {
            k += 1;
        }
    }
    b.evidence(
        Spec {
            statement: "after an amplitude threshold ... the system exhibits a net motion",
            criterion: format!("the points with A_x > A_th(eps), eps != 0, F* = 1, every D: a point drifts when |v| > {RATCHET_V_TOL} + 3 se; fraction rule against {MAJORITY}"),
            v1: Some("threshold_no_drift_below"),
            change: "split from threshold_no_drift_below: v1's 'drift at >= 1 point above A_th' was the only part that could fail",
            ..spec("drift_above_threshold", Setting::Paper, "the supplement's ratchet, at the caption's parameters", "committed report/claim_ratchet/drift.csv and the thresholds of the summary")
        },
        decide_fraction(k, n, MAJORITY),
        json!({"points": n, "drifting": k}),
    );
    let det = inp.details("fstar_large_traps");
    let result = if jf(&det["points"]) > 0.0 && det["passing"] == det["points"] {
        Consistency::Holds
    } else if jf(&det["points"]) > 0.0 {
        Consistency::Fails
    } else {
        Consistency::Untested
    };
    b.consistency(
        Spec {
            criterion: "F* >> A_x puts the slip threshold out of reach: zero slips and zero drift at every point".into(),
            change: "an exact zero by construction. Independent test: none",
            ..spec("fstar_large_traps", Setting::Paper, "the supplement's ratchet", src)
        },
        result,
        Decision { verdict: Verdict::Inconclusive, value: det["passing"].as_f64(), margin: Value::Null, reason: None },
        Value::Null,
    );
    for name in [
        "fstar_zero_no_drift",
        "eps_zero_no_drift",
        "reflection_eps_minus_eps",
        "sign_changes",
        "noise_close_to_deterministic",
    ] {
        let c = inp.v1_check(name);
        let v: Verdict = c
            .and_then(|c| serde_json::from_value(c["verdict"].clone()).ok())
            .unwrap_or(Verdict::Inconclusive);
        let det = inp.details(name);
        let margin = if det["points"].is_number() {
            json!({"passing_fraction": jf(&det["passing"]) / jf(&det["points"])})
        } else if det["pairs"].is_number() {
            json!({"passing_fraction": jf(&det["passing"]) / jf(&det["pairs"])})
        } else {
            Value::Null
        };
        b.evidence(
            Spec {
                criterion: c.and_then(|c| c["criterion"].as_str()).unwrap_or("").to_string(),
                change: "unchanged (the model's magnitude floor v_tol and the all-points fractions already have their band)",
                ..spec(name, Setting::Paper, "the supplement's ratchet, at the caption's parameters", src)
            },
            Decision { verdict: v, value: c.and_then(|c| c["value"].as_f64()), margin, reason: (v == Verdict::Inconclusive).then(|| "as v1".into()) },
            Value::Null,
        );
    }
}

// ================================================================ claim_robustness

fn robustness(inp: &Inputs, earlier: &[ClaimV2]) -> ClaimV2 {
    let mut rows = Vec::new();
    for c in inp.summary["metrics"]["checks"]
        .as_array()
        .into_iter()
        .flatten()
    {
        let full = c["name"].as_str().unwrap_or("");
        let Some((claim, check)) = full.split_once('/') else {
            continue;
        };
        let v1 = match c["verdict"].as_str() {
            Some("reproduced") => Some(Robustness::Robust),
            Some("not_reproduced") => Some(Robustness::NotRobust),
            Some("inconclusive") => Some(Robustness::Undecided),
            _ => None,
        };
        let base = earlier
            .iter()
            .find(|e| e.claim == claim)
            .and_then(|e| e.checks.iter().find(|k| k.name == check))
            .and_then(|k| k.verdict());
        let Some(base) = base else {
            rows.push(RobustnessRow {
                check: full.into(),
                base: Verdict::Inconclusive,
                variants: Vec::new(),
                robustness: Robustness::Undecided,
                v1,
                reason: Some("the claim's v2 verdict is not computed".into()),
            });
            continue;
        };
        let variants: Vec<(String, Option<Verdict>)> = inp.summary["metrics"]["variants"]
            .as_object()
            .map(|o| {
                o.keys()
                    .filter(|k| *k != "base")
                    .map(|k| (k.clone(), None))
                    .collect()
            })
            .unwrap_or_default();
        let r = Robustness::decide(base, &variants.iter().map(|v| v.1).collect::<Vec<_>>());
        rows.push(RobustnessRow {
            check: full.into(),
            base,
            variants,
            robustness: r,
            v1,
            reason: Some(if base == Verdict::Inconclusive {
                "the base (the claim's committed v2 verdict) is inconclusive".into()
            } else {
                "variants' runs not stored: their v2 verdicts are pending".into()
            }),
        });
    }
    let mut v = ClaimV2::new(
        &inp.claim,
        inp.v1_verdict(),
        Vec::new(),
        vec![
            "claim_robustness is not a paper claim: its words are robust / not_robust / undecided, its base is the claim's committed v2 verdict (RULES_V2 section 7 and section 10 item 4).".into(),
        ],
    );
    v.headline_paper.note = Some("robustness, not a paper claim".into());
    v.robustness = rows;
    v
}
