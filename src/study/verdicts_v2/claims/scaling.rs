//! claim_scaling: v1's fitted exponents with their interval margins, and the ordered ratio
//! checks gated on a visibly drifting reference.

use super::super::inputs::jf;
use super::{decision, spec, v1_result, Builder, Spec, R_ORDERED};
use crate::study::claims::rules::{
    drift_floor, drift_state_bounded, Decision, DriftState, MIN_INTACT_SECONDS, STRUCTURE_BROKEN,
};
use crate::verdict::{Setting, Verdict};
use serde_json::{json, Value};

/// The bars an exponent's interval is measured against: (margin name, value).
type Targets = &'static [(&'static str, f64)];

const SCALING_SOURCE: &str = "committed summary.json (v1 fits) and ordered_points.csv";

pub(super) fn scaling(b: &mut Builder) {
    let inp = b.inp;
    let interval = |name: &str, targets: Targets| -> Decision {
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
        let (v, value) = v1_result(inp, name);
        decision(v, value, Value::Object(m), || {
            format!("the 95 % interval [{lo:.3}, {hi:.3}] does not decide")
        })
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
    // the exponents of D and of D/<V>^2, per Gamma > 1
    let d_checks: [(&str, &str, &str, Targets); 2] = [
        (
            "d_exponent_gamma",
            "unchanged (band [0.1, 40] Hz): the interval of the exponent of D against -1",
            "For Gamma > 1 it follows a scaling D ~ 1/N",
            &[("minus_one", -1.0)],
        ),
        (
            "ratio_flat_gamma",
            "unchanged: the interval of the exponent of D/<V>^2 against 0",
            "the quantity D/<V_x^CM>^2 ... is independent from N (Gamma > 1)",
            &[("zero", 0.0)],
        ),
    ];
    for gname in ["1_5", "3"] {
        for (stem, criterion, words, targets) in d_checks {
            let name = format!("{stem}_{gname}");
            b.evidence(
                Spec {
                    criterion: criterion.into(),
                    change: "unchanged; margins added",
                    ..spec(&name, Setting::Paper, words, SCALING_SOURCE)
                },
                interval(&name, targets),
                Value::Null,
            );
        }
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
            let (v, value) = v1_result(inp, name);
            decision(v, value, Value::Null, || {
                "the ratio's interval does not decide (or structure broken at the largest N)".into()
            })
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
