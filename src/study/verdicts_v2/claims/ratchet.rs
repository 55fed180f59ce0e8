//! claim_ratchet: the supplement's ratchet model; its exact zeros are consistency checks, the
//! drift above the threshold and v1's all-points fractions evidence.

use super::super::inputs::{jf, num, read_csv};
use super::{
    all_hold, count_fraction, decision, items, spec, v1_result, Builder, Spec, RATCHET_V_TOL,
};
use crate::study::claims::rules::{Decision, MAJORITY, SIGNIFICANCE_K};
use crate::verdict::{Setting, Verdict};
use serde_json::{json, Value};
use std::collections::BTreeMap;

/// The numbers of an identity's consistency check: nothing to decide as evidence.
fn identity(value: Option<f64>, margin: Value) -> Decision {
    Decision {
        verdict: Verdict::Inconclusive,
        value,
        margin,
        reason: None,
    }
}

pub(super) fn ratchet(b: &mut Builder) {
    let inp = b.inp;
    let src = "committed summary.json (the ratchet's points; the model's own floor v_tol)";
    let det = inp.details("threshold_no_drift_below");
    let below = jf(&det["points_below"]);
    let ok = jf(&det["no_drift_below"]);
    b.consistency(
        Spec {
            criterion: "below the linear stick estimate A_th the upper variable never slips: holds when every point below 0.8 A_th has no drift".into(),
            change: "an exact zero by construction below the threshold; the part that could fail is drift_above_threshold",
            ..spec("threshold_no_drift_below", Setting::Paper, "the supplement's ratchet, at the caption's parameters", src)
        },
        all_hold(below > 0.0, ok == below),
        identity(Some(ok), json!({"points_below": below})),
        Value::Null,
    );
    // drift_above_threshold: the points of drift.csv above A_th(eps), eps != 0, F* = 1
    let thresholds: Vec<(f64, f64)> = items(&det["thresholds"])
        .map(|t| (jf(&t["epsilon"]), jf(&t["a_threshold"])))
        .collect();
    let pts = read_csv(&inp.dir.join("drift.csv")).unwrap_or_default();
    let above = |p: &&BTreeMap<String, String>| {
        let eps = num(p, "epsilon");
        let Some(&(_, ath)) = thresholds.iter().find(|t| t.0 == eps) else {
            return false;
        };
        eps != 0.0 && num(p, "f_star") == 1.0 && num(p, "a_x") > ath
    };
    let (k, n) = count_fraction(&pts, above, |p| {
        num(p, "drift").abs() > RATCHET_V_TOL + SIGNIFICANCE_K * num(p, "drift_stderr")
    });
    b.fraction(
        Spec {
            statement: "after an amplitude threshold ... the system exhibits a net motion",
            criterion: format!("the points with A_x > A_th(eps), eps != 0, F* = 1, every D: a point drifts when |v| > {RATCHET_V_TOL} + 3 se; fraction rule against {MAJORITY}"),
            v1: Some("threshold_no_drift_below"),
            change: "split from threshold_no_drift_below: v1's 'drift at >= 1 point above A_th' was the only part that could fail",
            ..spec("drift_above_threshold", Setting::Paper, "the supplement's ratchet, at the caption's parameters", "committed report/claim_ratchet/drift.csv and the thresholds of the summary")
        },
        (k, n),
        MAJORITY,
        json!({"points": n, "drifting": k}),
    );
    let det = inp.details("fstar_large_traps");
    let has_points = jf(&det["points"]) > 0.0;
    b.consistency(
        Spec {
            criterion: "F* >> A_x puts the slip threshold out of reach: zero slips and zero drift at every point".into(),
            change: "an exact zero by construction. Independent test: none",
            ..spec("fstar_large_traps", Setting::Paper, "the supplement's ratchet", src)
        },
        all_hold(has_points, det["passing"] == det["points"]),
        identity(det["passing"].as_f64(), Value::Null),
        Value::Null,
    );
    for name in [
        "fstar_zero_no_drift",
        "eps_zero_no_drift",
        "reflection_eps_minus_eps",
        "sign_changes",
        "noise_close_to_deterministic",
    ] {
        let (v, value) = v1_result(inp, name);
        let det = inp.details(name);
        let margin = if det["points"].is_number() {
            json!({"passing_fraction": jf(&det["passing"]) / jf(&det["points"])})
        } else if det["pairs"].is_number() {
            json!({"passing_fraction": jf(&det["passing"]) / jf(&det["pairs"])})
        } else {
            Value::Null
        };
        let criterion = inp.v1_check(name).and_then(|c| c["criterion"].as_str());
        b.evidence(
            Spec {
                criterion: criterion.unwrap_or("").to_string(),
                change: "unchanged (the model's magnitude floor v_tol and the all-points fractions already have their band)",
                ..spec(name, Setting::Paper, "the supplement's ratchet, at the caption's parameters", src)
            },
            decision(v, value, margin, || "as v1".into()),
            Value::Null,
        );
    }
}
