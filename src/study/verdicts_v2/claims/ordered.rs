//! claim_symmetry and claim_mirror: the ordered layouts' points ([`OPoint`]), their states with
//! the intact window bounded ([`ostate`]), and the structure notes.

use super::super::inputs::{jf, Inputs};
use super::{
    count_fraction, decision, items, regime_gate, regime_note, spec, verdict_of, Builder, Spec,
    R_ORDERED,
};
use crate::study::claims::ordered;
use crate::study::claims::rules::{
    decide_fraction, decide_null, decide_null_bounded, drift_floor, drift_state,
    drift_state_bounded, Decision, DriftState, FRACTION_PASS, MAJORITY, MIN_DECIDING_UNITS,
    MIN_INTACT_SECONDS, SIGNIFICANCE_K, STRUCTURE_BROKEN,
};
use crate::verdict::{Setting, Verdict};
use serde_json::{json, Value};

/// One ordered point: layout, Gamma, mean, se, and the window its floor is taken over, known
/// within `[t_lo, t_hi]` (equal ends when known).
struct OPoint {
    label: String,
    gamma: f64,
    mean: f64,
    se: f64,
    t_lo: f64,
    t_hi: f64,
}

/// The points of `v` (a summary's point list) with their window in `[t_lo, t_hi]`.
fn opoints(v: &Value, (t_lo, t_hi): (f64, f64)) -> Vec<OPoint> {
    v.as_array()
        .map(|a| {
            a.iter()
                .map(|p| OPoint {
                    label: p["label"].as_str().unwrap_or("").into(),
                    gamma: jf(&p["gamma"]),
                    mean: jf(&p["mean"]),
                    se: jf(&p["se"]),
                    t_lo,
                    t_hi,
                })
                .collect()
        })
        .unwrap_or_default()
}

/// The intact points of the committed summary. With the committed records (RULES_V2 section 2.2
/// and section 14) a point's window is the mean intact time of the runs that enter it (those
/// with an intact estimate, as many as the point's runs); without them, or when the records do
/// not give the point's runs, it is bounded in [MIN_INTACT_SECONDS, window] (section 10 item 3).
fn intact_opoints(inp: &Inputs, window: f64) -> Vec<OPoint> {
    let mut pts = opoints(inp.metric("intact_points"), (MIN_INTACT_SECONDS, window));
    let (Some(recs), Some(raw)) = (&inp.records, inp.metric("intact_points").as_array()) else {
        return pts;
    };
    for (p, r) in pts.iter_mut().zip(raw) {
        let times: Vec<f64> = recs
            .iter()
            .filter(|x| x.label == p.label && x.gamma == p.gamma)
            .filter_map(|x| x.intact_estimate().map(|e| e.2))
            .collect();
        if !times.is_empty() && Some(times.len() as u64) == r["n"].as_u64() {
            let t = times.iter().sum::<f64>() / times.len() as f64;
            (p.t_lo, p.t_hi) = (t, t);
        }
    }
    pts
}

/// A point's row in a check's details, with its `state` and its window.
fn opoint_row(p: &OPoint, state: DriftState) -> Value {
    json!({"layout": p.label, "gamma": p.gamma, "mean": p.mean, "se": p.se, "state": state.as_str(),
        "window_s": if p.t_lo == p.t_hi { json!(p.t_lo) } else { json!([p.t_lo, p.t_hi]) }})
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

/// A drift's state with its window bounded in [MIN_INTACT_SECONDS, window].
fn bounded_state(mean: f64, se: f64, window: f64) -> DriftState {
    drift_state_bounded(mean, se, R_ORDERED, MIN_INTACT_SECONDS, window)
}

/// A drift's state over an intact time `t` when the records give it, else bounded in
/// [MIN_INTACT_SECONDS, window].
fn run_state(mean: f64, se: f64, t: Option<f64>, window: f64) -> DriftState {
    match t {
        Some(t) => drift_state(mean, se, drift_floor(R_ORDERED, t)),
        None => bounded_state(mean, se, window),
    }
}

/// The intact time of the run of `label` at `gamma` with `seed` in the committed records, when
/// they hold it.
fn intact_time(inp: &Inputs, label: &str, gamma: f64, seed: Option<u64>) -> Option<f64> {
    let seed = seed?;
    inp.records
        .as_ref()?
        .iter()
        .find(|r| r.label == label && r.gamma == gamma && r.seed == seed)
        .and_then(|r| r.structure.as_ref().map(|s| s.intact_time))
}

/// The label of the exact mirror pairs' mirrored runs.
fn mirrored_label() -> String {
    format!("{}_mirror", ordered::MIRROR_PAIR_LAYOUT)
}

/// An intact point's state over its window (exact or bounded).
fn ostate(p: &OPoint) -> DriftState {
    drift_state_bounded(p.mean, p.se, R_ORDERED, p.t_lo, p.t_hi)
}

const ORDERED_SOURCE_BOUNDED: &str = "committed summary.json (intact_points, points, v1 details); \
     intact times not stored: floors bounded with T in [2 s, the window] (RULES_V2 section 10 item 3)";

const ORDERED_SOURCE_RECORDS: &str = "committed summary.json (intact_points, points, v1 details) \
     and runs_v2.jsonl (the runs' intact times: T of the floors, RULES_V2 sections 2.2 and 14; a \
     point whose runs the records do not give keeps its bounds, shown as its window)";

/// The source of the ordered checks: with or without the committed records.
fn ordered_source(inp: &Inputs) -> &'static str {
    if inp.records.is_some() {
        ORDERED_SOURCE_RECORDS
    } else {
        ORDERED_SOURCE_BOUNDED
    }
}

fn reading_setting(inp: &Inputs, paper: Setting) -> Setting {
    if inp.metric("reading").as_str() == Some(ordered::DEFAULT_READING) {
        paper
    } else {
        Setting::Extension
    }
}

/// A check of the ordered sweep in the paper's setting (an extension in another reading).
fn ordered_spec<'s>(inp: &Inputs, name: &'s str, words: &'s str) -> Spec<'s> {
    spec(
        name,
        reading_setting(inp, Setting::Paper),
        words,
        ordered_source(inp),
    )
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

/// The grid Gammas that `keep`.
fn grid_where(g: &[f64], keep: impl Fn(f64) -> bool) -> Vec<f64> {
    g.iter().cloned().filter(|x| keep(*x)).collect()
}

pub(super) fn symmetry(b: &mut Builder) {
    let inp = b.inp;
    if let Some(n) = regime_note(inp) {
        b.notes.push(n);
    }
    let t = ordered_window(inp);
    let intact = intact_opoints(inp, t);
    let whole = opoints(inp.metric("points"), (t, t));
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
                drift_floor(R_ORDERED, p.t_hi),
                drift_floor(R_ORDERED, p.t_lo),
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
            ..ordered_spec(inp, "symmetric_layouts_no_drift", "Net drifts are never observed in the FC and SD cases (Fig. 2c)")
        },
        d,
        json!({"points": sym.iter().map(|p| opoint_row(p, ostate(p))).collect::<Vec<_>>()}),
    );

    // asymmetric_layouts_drift: per layout
    let low = |x: f64| x <= ordered::LOW_GAMMA_MAX + 1e-9;
    let mut states = Vec::new();
    let mut smallest_floors = f64::INFINITY;
    for l in ordered::ASYMMETRIC {
        let pts: Vec<&OPoint> = intact
            .iter()
            .filter(|p| p.label == l && low(p.gamma))
            .collect();
        let st: Vec<DriftState> = pts.iter().map(|p| ostate(p)).collect();
        let state = if pts.is_empty() {
            "structure broken"
        } else if st.contains(&DriftState::Drifts) {
            let best = pts
                .iter()
                .zip(&st)
                .filter(|(_, s)| **s == DriftState::Drifts)
                .map(|(p, _)| p.mean.abs() / drift_floor(R_ORDERED, p.t_lo))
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
    let any_still = states.iter().any(|s| s.1 == "still");
    let other: Vec<String> = states
        .iter()
        .filter(|s| s.1 != "drifts" && s.1 != "still")
        .map(|s| format!("{} {}", s.0, s.1))
        .collect();
    let d = decision(
        verdict_of(drifting == 4, any_still),
        Some(drifting as f64),
        json!({"drifting_minus_4": drifting as f64 - 4.0, "smallest_best_drift_in_largest_floors": if smallest_floors.is_finite() { json!(smallest_floors) } else { Value::Null }}),
        || format!("not every layout drifts: {}", other.join(", ")),
    );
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
            structure: Some(structure_note(&intact, &ordered::ASYMMETRIC, &grid_where(&g, low))),
            ..spec(
                "asymmetric_layouts_drift",
                reading_setting(inp, Setting::by_rule("LOW_GAMMA_MAX = 0.8")),
                "whereas for all asymmetric configurations they are (Fig. 2c)",
                ordered_source(inp),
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
    for l in items(&det["layouts"]) {
        let label = l["layout"].as_str().unwrap_or_default();
        let runs = items(&l["per_gamma"]).flat_map(|pg| {
            let g = jf(&pg["gamma"]);
            items(&pg["runs"]).map(move |r| {
                let seed = r["seed"].as_u64();
                let t_run = intact_time(inp, label, g, seed);
                (jf(&r["intact_mean"]), jf(&r["intact_se"]), t_run)
            })
        });
        let (k, n) = count_fraction(
            runs,
            |&(m, s, tr)| m.is_finite() && run_state(m, s, tr, t) == DriftState::Drifts,
            |&(m, _, _)| m > 0.0,
        );
        let p = ordered::binomial_two_sided(k as u64, n as u64);
        if n >= ordered::BALANCE_MIN_RUNS {
            decided_layouts += 1;
            pmin = pmin.min(p);
            if p < ordered::BALANCE_FAIL_P {
                any_fail = true;
            }
        }
        rows.push(json!({"layout": l["layout"], "drifting_runs": n, "towards_plus_x": k, "p_two_sided": p}));
    }
    let d = if any_fail || (decided_layouts > 0 && pmin >= ordered::BALANCE_PASS_P) {
        Decision {
            verdict: if any_fail {
                Verdict::NotReproduced
            } else {
                Verdict::Reproduced
            },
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
            ..ordered_spec(
                inp,
                "symmetric_layouts_drift_both_ways",
                "Net drifts are never observed in the FC and SD cases (Fig. 2c grid)",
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
            structure: Some(near_3_structure(inp, band)),
            ..spec(
                "ordered_drift_vanishes_near_3",
                reading_setting(inp, Setting::Paper),
                "<V_x^CM> vanishes for Gamma ~= 3 because moderate vibrations destroy the asymmetric configuration of defects (Fig. 2c caption)",
                "committed summary.json (points: whole windows, exact window)",
            )
        },
        d,
        json!({"points": near.iter().map(|p| opoint_row(p, drift_state(p.mean, p.se, drift_floor(R_ORDERED, t)))).collect::<Vec<_>>()}),
    );
}

/// The structure note of ordered_drift_vanishes_near_3: whole windows; with the records, the
/// asymmetric layouts' mean intact fraction at the grid Gammas of `band`.
fn near_3_structure(inp: &Inputs, band: (f64, f64)) -> String {
    let head = "whole windows (the statement is about a destroyed structure)";
    let Some(recs) = &inp.records else {
        return format!("{head}; the runs' intact fractions are not stored");
    };
    let f: Vec<f64> = recs
        .iter()
        .filter(|r| {
            ordered::ASYMMETRIC.contains(&r.label.as_str())
                && r.gamma >= band.0
                && r.gamma <= band.1
        })
        .filter_map(|r| r.structure.as_ref().map(|s| s.intact_fraction))
        .filter(|x| x.is_finite())
        .collect();
    if f.is_empty() {
        return format!("{head}; no asymmetric run in the band");
    }
    format!(
        "{head}; the asymmetric layouts' runs there are intact over {:.2} of their windows on \
         average ({} runs, records)",
        f.iter().sum::<f64>() / f.len() as f64,
        f.len()
    )
}

fn point<'p>(pts: &'p [OPoint], l: &str, g: f64) -> Option<&'p OPoint> {
    pts.iter()
        .find(|p| p.label == l && (p.gamma - g).abs() < 1e-9)
}

pub(super) fn mirror(b: &mut Builder) {
    let inp = b.inp;
    if let Some(n) = regime_note(inp) {
        b.notes.push(n);
    }
    let t = ordered_window(inp);
    let intact = intact_opoints(inp, t);
    let g = grid(inp);

    // z_mirror_reverses_drift: (qualifies, passes, row) per unit with a point
    let mut units = Vec::new();
    for (a, c) in ordered::Z_MIRROR_PAIRS {
        for &gm in &g {
            let (pa, pc) = (point(&intact, a, gm), point(&intact, c, gm));
            let (sa, sc) = (pa.map(ostate), pc.map(ostate));
            let qualifies = sa == Some(DriftState::Drifts) && sc == Some(DriftState::Drifts);
            let mut pass = false;
            if let (true, Some(pa), Some(pc)) = (qualifies, pa, pc) {
                let ratio = pa.mean.abs() / pc.mean.abs();
                pass = pa.mean * pc.mean < 0.0
                    && (1.0 / ordered::MIRROR_RATIO_MAX..=ordered::MIRROR_RATIO_MAX)
                        .contains(&ratio);
            }
            if pa.is_some() || pc.is_some() {
                units.push((
                    qualifies,
                    pass,
                    json!({"pair": format!("{a}/{c}"), "gamma": gm,
                    "state_a": sa.map_or("structure broken", |s| s.as_str()),
                    "state_b": sc.map_or("structure broken", |s| s.as_str()),
                    "qualifies": qualifies, "pass": pass}),
                ));
            }
        }
    }
    b.fraction(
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
            ..ordered_spec(inp, "z_mirror_reverses_drift", "when the defect configuration is mirrored with respect to the z-axis ... at a given value of Gamma, <V_x^CM> changes its sign remaining with comparable magnitude (every Gamma of Fig. 2c)")
        },
        count_fraction(&units, |u| u.0, |u| u.1),
        FRACTION_PASS,
        json!({"units": units.into_iter().map(|u| u.2).collect::<Vec<_>>()}),
    );

    // x_reflection_changes_magnitude: (sign kept, magnitude changed or unchanged) per unit
    let mut signs = Vec::new();
    let mut magnitudes = Vec::new();
    let mut units = Vec::new();
    for (a, c) in ordered::X_REFLECTION_PAIRS {
        for &gm in &g {
            let (Some(pa), Some(pc)) = (point(&intact, a, gm), point(&intact, c, gm)) else {
                continue;
            };
            if ostate(pa) != DriftState::Drifts || ostate(pc) != DriftState::Drifts {
                continue;
            }
            // the pair's floor: the mean of the two points' windows (known or bounded)
            let f_lo = drift_floor(R_ORDERED, 0.5 * (pa.t_hi + pc.t_hi));
            let f_hi = drift_floor(R_ORDERED, 0.5 * (pa.t_lo + pc.t_lo));
            let same = pa.mean * pc.mean > 0.0;
            signs.push(same);
            let dm = (pa.mean.abs() - pc.mean.abs()).abs();
            let sd = pa.se.hypot(pc.se);
            let (changed, st) = if dm > SIGNIFICANCE_K * sd && dm >= f_hi {
                (Some(true), "changed")
            } else if dm + SIGNIFICANCE_K * sd < f_lo {
                (Some(false), "unchanged")
            } else {
                (None, "undetermined")
            };
            magnitudes.push(changed);
            units.push(json!({"pair": format!("{a}/{c}"), "gamma": gm, "sign_kept": same, "magnitude": st}));
        }
    }
    let (kept, nq) = count_fraction(&signs, |_| true, |s| **s);
    let (changed, nm) = count_fraction(&magnitudes, |m| m.is_some(), |m| **m == Some(true));
    let ds = decide_fraction(kept, nq, MAJORITY);
    let dmag = decide_fraction(changed, nm, FRACTION_PASS);
    let v = match (ds.verdict, dmag.verdict) {
        (Verdict::Reproduced, Verdict::Reproduced) => Verdict::Reproduced,
        (Verdict::NotReproduced, _) | (_, Verdict::NotReproduced) => Verdict::NotReproduced,
        _ => Verdict::Inconclusive,
    };
    let d = decision(
        v,
        ds.value,
        json!({"sign_kept": ds.margin, "magnitude_changed": dmag.margin}),
        || {
            format!(
                "sign kept: {}; magnitude changed: {}",
                ds.reason.clone().unwrap_or_else(|| ds.verdict.to_string()),
                dmag.reason
                    .clone()
                    .unwrap_or_else(|| dmag.verdict.to_string())
            )
        },
    );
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
            ..ordered_spec(inp, "x_reflection_changes_magnitude", "A reflection of the configuration with respect to x always changes the magnitude of the drift but the sign reverses just for a few values of Gamma")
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
                .filter(|p| ostate(p) == DriftState::Drifts)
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
    let decide_inv = |best: usize, most: usize, reason_none: &str| {
        decision(
            verdict_of(best >= 2, best == 0 && most >= 3),
            Some(best as f64),
            json!({"largest_count_minus_2": best as f64 - 2.0}),
            || reason_none.to_string(),
        )
    };
    let (lo, hi) = ordered::ZOOM;
    let (best, most, rows) = count(lo, hi);
    let zoom_intact = intact
        .iter()
        .any(|p| ordered::ASYMMETRIC.contains(&p.label.as_str()) && p.gamma >= lo && p.gamma <= hi);
    let mut d = decide_inv(
        best,
        most,
        if zoom_intact {
            "fewer than 2 sign changes between drifting points and fewer than 3 drifting points"
        } else {
            STRUCTURE_BROKEN
        },
    );
    regime_gate(inp, lo, &mut d);
    b.evidence(
        Spec {
            criterion: "per asymmetric layout, sign changes between consecutive intact points in the state drifts in 0.8 <= Gamma <= 1.05: reproduced if some layout has >= 2; not_reproduced at 0 changes when some layout has >= 3 drifting points there; else inconclusive".into(),
            change: "the floor (an undetermined or still point's sign is not counted)",
            structure: Some(structure_note(&intact, &ordered::ASYMMETRIC, &grid_where(&g, |x| x >= lo && x <= hi))),
            ..ordered_spec(inp, "sign_inversions_with_gamma", "a variation of Gamma with keeping the same layout of defects brings to multiple inversions of sgn(<V_x^CM>) in the region 0.8 <= Gamma <= 1.05 (Fig. 2d)")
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
    if inp.regime.is_none() {
        d.reason = Some(match d.reason {
            Some(r) => format!("{r}; regime map pending (counts with the extensions)"),
            None => "regime map pending (counts with the extensions)".into(),
        });
    }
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
                ordered_source(inp),
            )
        },
        d,
        json!({"layouts": rows}),
    );

    // exact_mirror_pairs_reverse: consistency
    let det = inp.details("exact_mirror_pairs_reverse");
    let horizon_ok = jf(&det["horizon_seconds"]) <= jf(&det["transient_seconds"]);
    let (k, n) = count_fraction(
        items(&det["pairs"]),
        |p| {
            let seed = p["seed"].as_u64();
            let (ta, tb) = (
                intact_time(
                    inp,
                    ordered::MIRROR_PAIR_LAYOUT,
                    crate::study::claims::run::PLATE_GAMMA,
                    seed,
                ),
                intact_time(
                    inp,
                    &mirrored_label(),
                    crate::study::claims::run::PLATE_GAMMA,
                    seed,
                ),
            );
            run_state(jf(&p["drift"]), jf(&p["drift_se"]), ta, t) == DriftState::Drifts
                && run_state(jf(&p["mirror_drift"]), jf(&p["mirror_drift_se"]), tb, t)
                    == DriftState::Drifts
        },
        |p| jf(&p["drift"]) * jf(&p["mirror_drift"]) < 0.0,
    );
    let d = if horizon_ok {
        decide_fraction(k, n, FRACTION_PASS)
    } else {
        Decision::inconclusive("the mirror horizon is not inside the transient")
    };
    b.consistency_of(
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
                ordered_source(inp),
            )
        },
        d,
        json!({"pairs_both_drifting": n, "reversed": k}),
    );
    plate_profile(b);
}

/// plate_profile_inverted_by_z_mirror (RULES_V2 4.3): from the committed records of the BL and
/// BR plate runs at PLATE_GAMMA whose window is intact; pending without records.
fn plate_profile(b: &mut Builder) {
    use crate::study::claims::ordered::plate_profile::{compare, decide, profiles, Profile};
    use crate::study::claims::rules::{INTACT_WINDOW_FRACTION, MIN_POINT_RUNS};
    use crate::study::claims::run::PLATE_GAMMA;
    let inp = b.inp;
    let spec_of = |source: &'static str| {
        Spec {
        statement: "Each profile is asymmetric and properly inverted under a z-reflection (Fig. 3e)",
        criterion: format!(
            "BL and BR plate runs at Gamma {PLATE_GAMMA} intact over >= {INTACT_WINDOW_FRACTION} \
             of the window (>= {MIN_POINT_RUNS} per layout); per profile (|F^N|, overlap; each \
             grain over the run's mean) D_m = D(P_BR, M P_BL), D_i = D(P_BR, P_BL) per seed, \
             D_0 the seed noise, D_a = D(P, M P); asymmetric when D_a > 2 D_0, symmetric when \
             D_a <= D_0; reproduced when asymmetric and D_m <= 0.5 D_i, not when symmetric or \
             D_m >= D_i; both profiles (RULES_V2 4.3)"
        ),
        v1: None,
        ..spec(
            "plate_profile_inverted_by_z_mirror",
            reading_setting(inp, Setting::by_rule("PLATE_GAMMA = 0.7")),
            "The profiles, along x of the mean normal pressure and the mean compenetration ... Fig. 3e",
            source,
        )
    }
    };
    let Some(recs) = &inp.records else {
        b.pending(
            spec_of("the plate runs' records (runs_v2.jsonl, not committed)"),
            "the plate runs' intact fractions and per-grain profiles are not committed",
        );
        return;
    };
    // per layout (BL, BR) the intact runs' profiles: normal force and overlap
    let mut force: [Vec<(u64, Profile)>; 2] = [Vec::new(), Vec::new()];
    let mut overlap: [Vec<(u64, Profile)>; 2] = [Vec::new(), Vec::new()];
    let mut cell = None;
    let mut counts = [(0usize, 0usize); 2];
    for (k, layout) in ["bl", "br"].into_iter().enumerate() {
        // the sweep's own runs (the rows of runs.csv): not the exact pairs' extra originals
        for r in recs.iter().filter(|r| {
            r.label == layout
                && r.gamma == PLATE_GAMMA
                && super::super::inputs::record_in_runs(r, &inp.runs)
        }) {
            let (Some(st), Some(pl)) = (&r.structure, &r.plate) else {
                continue;
            };
            counts[k].0 += 1;
            if !(st.intact_fraction >= INTACT_WINDOW_FRACTION) {
                continue;
            }
            counts[k].1 += 1;
            cell = cell.or(pl.x_cell);
            if let Some((f, o)) = profiles(&pl.bottom) {
                force[k].push((r.seed, f));
                overlap[k].push((r.seed, o));
            }
        }
    }
    let source = "committed runs_v2.jsonl (the plate runs' intact fractions and bottom grains)";
    let structure = format!(
        "intact over >= {INTACT_WINDOW_FRACTION} of the window: BL {} of {}, BR {} of {} plate \
         runs (with a profile: {} and {})",
        counts[0].1,
        counts[0].0,
        counts[1].1,
        counts[1].0,
        force[0].len(),
        force[1].len()
    );
    let too_few_profiles = force.iter().any(|r| r.len() < MIN_POINT_RUNS);
    let undecided = match cell {
        None if counts.iter().any(|c| c.0 == 0) => Some("no plate runs of BL and BR in the records"),
        None if counts.iter().any(|c| c.1 == 0) => Some(STRUCTURE_BROKEN),
        None => Some("the plate records carry no periodic x cell"),
        Some(_) if too_few_profiles && counts.iter().any(|c| c.1 < MIN_POINT_RUNS) => {
            Some(STRUCTURE_BROKEN)
        }
        Some(_) if too_few_profiles => Some(
            "too few intact plate runs with a profile (a mean |F^N| or overlap that is not positive)",
        ),
        Some(_) => None,
    };
    let (Some(cell), None) = (cell, undecided) else {
        let why = undecided.unwrap_or(STRUCTURE_BROKEN);
        b.evidence(
            Spec {
                structure: Some(structure),
                ..spec_of(source)
            },
            Decision::inconclusive(why),
            Value::Null,
        );
        return;
    };
    let tol = 0.5 * R_ORDERED;
    let (force, overlap) = (
        compare(&force[0], &force[1], cell, tol),
        compare(&overlap[0], &overlap[1], cell, tol),
    );
    let (d, details) = match (&force, &overlap) {
        (Ok(f), Ok(o)) => {
            let (sf, vf) = decide(f);
            let (so, vo) = decide(o);
            let v = match (vf, vo) {
                (Verdict::Reproduced, Verdict::Reproduced) => Verdict::Reproduced,
                (Verdict::NotReproduced, _) | (_, Verdict::NotReproduced) => Verdict::NotReproduced,
                _ => Verdict::Inconclusive,
            };
            let margin = |s: &crate::study::claims::ordered::plate_profile::ProfileStats| {
                json!({"asymmetry_over_noise": s.d_asymmetry / s.d_noise,
                    "mirror_over_identity_minus_0_5": s.d_mirror / s.d_identity - 0.5})
            };
            (
                decision(
                    v,
                    Some(f.d_mirror / f.d_identity),
                    json!({"normal_force": margin(f), "overlap": margin(o)}),
                    || format!("normal force {vf} ({sf:?}), overlap {vo} ({so:?})"),
                ),
                json!({"normal_force": {"stats": f, "shape": sf, "verdict": vf},
                    "overlap": {"stats": o, "shape": so, "verdict": vo}, "cell_m": cell}),
            )
        }
        (Err(e), _) | (_, Err(e)) => (Decision::inconclusive(e), Value::Null),
    };
    b.evidence(
        Spec {
            structure: Some(structure),
            ..spec_of(source)
        },
        d,
        details,
    );
}
