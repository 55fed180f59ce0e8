//! claim_rotations: the grains' persistent rotations, with and without a collective drift, gated
//! per run on the intact structure.

use super::super::inputs::jf;
use super::{
    decision, gated, items, per_run, regime_gate, regime_note, spec, v1_result, verdict_of,
    Builder, Spec, DETAILS_SOURCE, R_ORDERED, R_RANDOM,
};

/// The Gamma of the paper's rotation panel for the bottom layer's two senses (Fig. 2Connect c).
const ROTATION_PAPER_GAMMA: f64 = 1.25;
use crate::study::claims::rotations::{MIRROR_NOISE_FACTOR, MIRROR_PASS_RATIO};
use crate::study::claims::rules::{
    combine, decide_null, decide_persistence_v2, drift_floor, drift_state, intact_window, Decision,
    DriftState, MIN_POINT_RUNS, SIGNIFICANCE_K, STRUCTURE_BROKEN,
};
use crate::verdict::{Setting, Verdict};
use serde_json::{json, Value};

/// The runs' persistent fractions.
fn persistent_fractions(runs: &[&Value]) -> Vec<f64> {
    runs.iter().map(|r| jf(&r["persistent_fraction"])).collect()
}

/// Whether a run's window is intact (>= 80 %).
fn run_intact(r: &Value) -> bool {
    intact_window(jf(&r["intact_fraction"]))
}

pub(super) fn rotations(b: &mut Builder) {
    let inp = b.inp;
    if let Some(n) = regime_note(inp) {
        b.notes.push(n);
    }
    let t = jf(inp.metric("measured_seconds"));
    // random_walls: persistence (evidence) and no drift (consistency)
    let det = inp.details("random_walls_persistent_without_drift").clone();
    let f = persistent_fractions(&per_run(&det));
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
    b.consistency_of(
        Spec {
            statement: "the presence of hard walls in the x direction prevents the occurrence of the collective drift",
            criterion: "the null rule on the runs' point (floor 0.15 mm / T)".into(),
            v1: Some("random_walls_persistent_without_drift"),
            change: "the hard x walls bound X_cm to the box: geometry, not evidence. Independent test: none",
            ..spec("random_walls_no_drift", Setting::Paper, "Gamma 0.85, hard walls", DETAILS_SOURCE)
        },
        d,
        Value::Null,
    );
    // random_persistent_with_drift
    let runs = per_run(inp.details("random_persistent_with_drift"));
    let dp = decide_persistence_v2(&persistent_fractions(&runs), true);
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
        decision(
            v,
            dp.value,
            json!({"persistence": dp.margin, "runs_drifting_visibly_and_persistent": both}),
            || "no run drifts visibly while persistent, or the median lies between the bars".into(),
        ),
        Value::Null,
    );
    // ordered persistence checks, gated per run
    for (name, expect, words) in [
        ("fc_not_persistent", false, "there is not any evident long memory effect in the single particle rotational dynamics (FC, Gamma 0.7)"),
        ("tr_persistent", true, "Also in all these cases the persistent motion of the grains rotation is observed (TR, Gamma 0.7)"),
        ("tl_persistent", true, "Also in all these cases the persistent motion of the grains rotation is observed (TL, Gamma 0.7)"),
    ] {
        let runs = per_run(inp.details(name));
        let ok: Vec<&Value> = runs.iter().copied().filter(|r| run_intact(r)).collect();
        let d = if ok.is_empty() {
            Decision::inconclusive(STRUCTURE_BROKEN)
        } else {
            decide_persistence_v2(&persistent_fractions(&ok), expect)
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
    let runs = per_run(inp.details("sd_persistent_without_drift"));
    let ok: Vec<&Value> = runs.iter().copied().filter(|r| run_intact(r)).collect();
    let d = if ok.len() < MIN_POINT_RUNS {
        Decision::inconclusive(STRUCTURE_BROKEN)
    } else {
        let dp = decide_persistence_v2(&persistent_fractions(&ok), true);
        let drifts: Vec<(f64, f64)> = ok
            .iter()
            .map(|r| (jf(&r["vx_mean"]), jf(&r["vx_se"])))
            .collect();
        let (m, s) = combine(&drifts);
        let dn = decide_null(&[(m, s, drift_floor(R_ORDERED, t))]);
        let v = Verdict::combine([dp.verdict, dn.verdict]);
        decision(
            v,
            dp.value,
            json!({"persistence": dp.margin, "no_drift": dn.margin}),
            || "a half is undecided".into(),
        )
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
        let intact: Vec<&Value> = runs
            .iter()
            .copied()
            .filter(|r| intact_window(intact_of(&r["seed"])))
            .collect();
        let q: Vec<(f64, f64)> = intact
            .iter()
            .filter(|r| {
                drift_state(
                    jf(&r["bottom"]["vx"]),
                    jf(&r["bottom"]["vx_se"]),
                    drift_floor(R_ORDERED, t),
                ) == DriftState::Drifts
            })
            .map(|r| (jf(&r["bottom"]["ratio"]), jf(&r["bottom"]["ratio_se"])))
            .collect();
        let too_few = || {
            format!(
                "too few intact runs whose bottom layer translates visibly: {}",
                q.len()
            )
        };
        let d = gated(intact.is_empty(), q.len(), too_few, || {
            let (r, s) = combine(&q);
            let k = SIGNIFICANCE_K;
            let tol = crate::study::claims::rotations::PURE_ROLLING_TOL;
            let outside = r + k * s < 1.0 - tol || r - k * s > 1.0 + tol;
            let inside = r - k * s >= 1.0 - tol && r + k * s <= 1.0 + tol;
            decision(
                verdict_of(r - k * s > 0.0 && outside, r + k * s < 0.0 || inside),
                Some(r),
                json!({"ratio_minus_3se": r - k * s, "se": s, "runs": q.len()}),
                || "the ratio's interval reaches 0 or the pure-rolling band".into(),
            )
        });
        b.evidence(
            Spec {
                criterion: "intact runs whose bottom layer translates visibly (state drifts, floor 0.2 mm / T), at least 3: r = <R omega_y>/<v_x> combined; reproduced if r - 3 se > 0 and r +- 3 se outside 1 +- 0.1; not if r + 3 se < 0 or inside".into(),
                change: "the floor; gating; at least 3 runs",
                structure: Some(format!("{} of {} runs intact", intact.len(), runs.len())),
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
        let fr: Vec<f64> = items(&s["intact_fractions"]).map(jf).collect();
        let intact = fr.iter().filter(|x| intact_window(**x)).count();
        let gate = |source: &'static str| Spec {
            criterion: "v1's rule on the runs whose window is intact (RULES_V2 4.6)".into(),
            change: "gating per run",
            structure: Some(format!("{intact} of {} runs intact", fr.len())),
            ..spec(name, Setting::Paper, words, source)
        };
        let mut absent = Decision::inconclusive(STRUCTURE_BROKEN);
        if name.contains("_g125_") && regime_gate(inp, ROTATION_PAPER_GAMMA, &mut absent) {
            // RULES_V2 3: no intact layout at the paper's Gamma in the model (no regime
            // version: the statement contrasts 1.25 with 0.7 at one layout, RULES_V2 4.6)
            b.evidence(gate(DETAILS_SOURCE), absent, Value::Null);
        } else if !fr.is_empty() && intact == 0 {
            b.evidence(
                gate(DETAILS_SOURCE),
                Decision::inconclusive(STRUCTURE_BROKEN),
                Value::Null,
            );
        } else if name == "mirror_tr_tl_specular_senses"
            && !fr.is_empty()
            && intact == fr.len()
            && jf(&inp.details(name)["stats"]["seeds"]) >= MIN_POINT_RUNS as f64
        {
            // every run of both layouts is intact: the gated runs are v1's runs, so v1's
            // statistics on them are the v2 rule's (RULES_V2 4.6: gating, at least
            // MIN_POINT_RUNS seed pairs, rule unchanged)
            let st = &inp.details(name)["stats"];
            let (v, value) = v1_result(inp, name);
            let d = decision(
                v,
                value,
                json!({
                    "mirror_over_identity_minus_pass": jf(&st["d_mirror"]) / jf(&st["d_identity"]) - MIRROR_PASS_RATIO,
                    "asymmetry_over_noise_minus_factor": jf(&st["d_asymmetry"]) / jf(&st["d_noise"]) - MIRROR_NOISE_FACTOR,
                }),
                || "not informative, or D_m between 0.5 D_i and D_i".into(),
            );
            b.evidence(gate(DETAILS_SOURCE), d, st.clone());
        } else {
            b.pending(
                gate("per-grain rates of the intact runs (not stored)"),
                "the per-grain rates of the intact runs are not stored",
            );
        }
    }
}
