//! claim_scaling: v1's fitted exponents with their interval margins, and the ordered ratio
//! checks gated on a visibly drifting reference.

use super::super::inputs::jf;
use super::{decision, spec, v1_result, Builder, Spec, R_ORDERED};
use crate::study::claims::layouts::window_intact;
use crate::study::claims::rules::{
    drift_floor, drift_state, drift_state_bounded, intact_window, Decision, DriftState,
    INTACT_WINDOW_FRACTION, MIN_INTACT_SECONDS, MIN_POINT_RUNS, SIGNIFICANCE_K, STRUCTURE_BROKEN,
};
use crate::study::claims::run::{intact_estimate, RunResult};
use crate::study::claims::scaling::{
    d_minimum, D_EXPONENT, MIN_FIT_POINTS, N_LARGE, SLIDING_MAX_MODULES, SLIDING_NEVER,
    SLIDING_SEEN,
};
use crate::study::error::StudyError;
use crate::verdict::{Setting, Verdict};
use serde_json::{json, Value};

/// The bars an exponent's interval is measured against: (margin name, value).
type Targets = &'static [(&'static str, f64)];

const SCALING_SOURCE: &str = "committed summary.json (v1 fits) and ordered_points.csv";

pub(super) fn scaling(b: &mut Builder) -> Result<(), StudyError> {
    let inp = b.inp;
    // the committed per-run records (report/claim_scaling/runs/scaling/, the sealed run files
    // of the committed sweep), matched to the committed CSVs; None: not committed
    let random = inp.stored_runs(RUNS_SUB, "runs.csv")?;
    let ordered = inp.stored_runs(RUNS_SUB, "ordered_runs.csv")?;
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
    let d_spec = Spec {
        statement: "for Gamma < 1 it seems to reach a minimum at large N",
        criterion: format!(
            "RULES_V2 4.9 d_minimum_gamma_0_7: D of each run in the band [0.1 Hz, F_WIDE = 1/(4 Delta)] with the \
             interval mean's response sinc^2(pi f Delta) divided out (estimate_d's rule), a point's D the mean over its \
             runs; weighted fit of ln D on ln N over N >= {N_LARGE}: reproduced if the 95 % interval excludes -1 and \
             reaches 0 or above, not_reproduced if it lies below 0, else inconclusive"
        ),
        v1: None,
        ..spec("d_minimum_gamma_0_7", Setting::Paper, "while for Gamma < 1 it seems to reach a minimum at large N", RECORDS_SOURCE)
    };
    match &random {
        None => b.pending(
            d_spec,
            "the committed runs' spectra (report/claim_scaling/runs) are not stored",
        ),
        Some(runs) => {
            let m = d_minimum(runs);
            let d = match &m.large {
                None => Decision::inconclusive(&format!(
                    "fewer than {MIN_FIT_POINTS} sizes N >= {N_LARGE} with a wide-band D"
                )),
                Some(f) => Decision {
                    verdict: m.verdict,
                    value: Some(f.exponent),
                    margin: json!({
                        "upper_bound": f.ci_hi,
                        "interval_distance_to_minus_one": interval_distance(f.ci_lo, f.ci_hi, D_EXPONENT),
                    }),
                    reason: (m.verdict == Verdict::Inconclusive).then(|| {
                        format!(
                            "the 95 % interval [{:.3}, {:.3}] contains -1 and reaches 0",
                            f.ci_lo, f.ci_hi
                        )
                    }),
                },
            };
            b.evidence(d_spec, d, json!(m));
        }
    }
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
        let t_ref = ordered
            .as_deref()
            .and_then(|runs| point_run(inp, jf(&r["mean"])).map(|l| mean_intact_time(runs, &l)));
        let st = match t_ref {
            Some(t) if t.is_finite() => {
                drift_state(jf(&r["mean"]), jf(&r["se"]), drift_floor(R_ORDERED, t))
            }
            _ => drift_state_bounded(
                jf(&r["mean"]),
                jf(&r["se"]),
                R_ORDERED,
                MIN_INTACT_SECONDS,
                window,
            ),
        };
        let d = if !jf(&r["mean"]).is_finite() {
            Decision::inconclusive(STRUCTURE_BROKEN)
        } else if st != DriftState::Drifts {
            Decision {
                verdict: Verdict::Inconclusive,
                value: None,
                margin: match t_ref {
                    Some(t) => json!({"reference_drift_in_floors": jf(&r["mean"]).abs() / drift_floor(R_ORDERED, t), "reference_intact_seconds": t}),
                    None => json!({"reference_drift_in_largest_floors": jf(&r["mean"]).abs() / drift_floor(R_ORDERED, MIN_INTACT_SECONDS), "reference_drift_in_smallest_floors": jf(&r["mean"]).abs() / drift_floor(R_ORDERED, window)}),
                },
                reason: Some(match t_ref {
                    Some(t) => format!("the reference drift is {} (not visibly drifting: floor 0.2 mm / T, T = {t:.1} s, the reference's mean intact time)", st.as_str()),
                    None => format!("the reference drift is {} (not visibly drifting: floor 0.2 mm / T, T in [2 s, {window} s])", st.as_str()),
                }),
            }
        } else {
            let (v, value) = v1_result(inp, name);
            decision(v, value, Value::Null, || {
                "the ratio's interval does not decide (or structure broken at the largest N)".into()
            })
        };
        b.evidence(
            Spec {
                criterion: "v1's ratio rule, with the reference drift in the state drifts (floor 0.2 mm / T, T the reference point's mean intact time from the committed records; bounded in [2 s, the window] without them)".into(),
                change: "the reference must drift visibly",
                structure: Some("intact parts of the runs (points with >= 3 runs intact 2 s)".into()),
                ..spec(name, Setting::by_rule("ordered_gamma_rule (Gamma 0.7), layout BL"), words, SCALING_SOURCE)
            },
            d,
            json!({"reference": r, "reference_state": st.as_str(), "reference_intact_seconds": t_ref}),
        );
    }
    let asym_spec = Spec {
        statement: "For finite defect concentration instead, we observe a non zero-asymptotic <V_x^CM> whose magnitude depends on c",
        criterion: "RULES_V2 4.9 ordered_asymptote_depends_on_c: the largest-N intact points of c = 0.5 and c = 1, d = ||V_1| - |V_0.5||, se_d combined, v_f the floor of the pair's mean intact time; reproduced if d > 3 se_d and d >= v_f, not_reproduced if d + 3 se_d < v_f, else inconclusive (structure broken when either point is missing)".into(),
        v1: None,
        structure: Some("intact parts of the runs (points with >= 3 runs intact 2 s)".into()),
        ..spec("ordered_asymptote_depends_on_c", Setting::by_rule("ordered_gamma_rule (Gamma 0.7)"), "whose magnitude depends on c", RECORDS_SOURCE)
    };
    let largest = |prefix: &str| -> Option<&Value> {
        inp.metric("ordered")["points"]
            .as_array()?
            .iter()
            .filter(|p| p["label"].as_str().is_some_and(|l| l.starts_with(prefix)))
            .filter(|p| jf(&p["intact"]["mean"]).is_finite())
            .max_by_key(|p| p["modules"].as_u64().unwrap_or(0))
    };
    match (largest("ord_c05_n"), largest("ord_c1_n"), &ordered) {
        (Some(_), Some(_), None) => b.pending(
            asym_spec,
            "the points' intact times (report/claim_scaling/runs) are not stored",
        ),
        (Some(a), Some(c), Some(runs)) => {
            let (va, sa) = (jf(&a["intact"]["mean"]), jf(&a["intact"]["se"]));
            let (vc, sc) = (jf(&c["intact"]["mean"]), jf(&c["intact"]["se"]));
            let ta = mean_intact_time(runs, a["run"].as_str().unwrap_or_default());
            let tc = mean_intact_time(runs, c["run"].as_str().unwrap_or_default());
            let d = (vc.abs() - va.abs()).abs();
            let se = (sa * sa + sc * sc).sqrt();
            let v_f = drift_floor(R_ORDERED, 0.5 * (ta + tc));
            let k = SIGNIFICANCE_K;
            let verdict = if d > k * se && d >= v_f {
                Verdict::Reproduced
            } else if d + k * se < v_f {
                Verdict::NotReproduced
            } else {
                Verdict::Inconclusive
            };
            let dec = Decision {
                verdict,
                value: Some(d),
                margin: json!({"d_over_floor": d / v_f, "d_over_se": d / se}),
                reason: (verdict == Verdict::Inconclusive).then(|| {
                    "the difference is neither visibly nonzero nor visibly below the floor"
                        .to_string()
                }),
            };
            b.evidence(
                asym_spec,
                dec,
                json!({"c05": a, "c1": c, "intact_seconds": [ta, tc], "floor": v_f}),
            );
        }
        (a, c, _) => {
            let missing: Vec<&str> = [("c = 0.5", a.is_none()), ("c = 1", c.is_none())]
                .iter()
                .filter(|x| x.1)
                .map(|x| x.0)
                .collect();
            b.evidence(
                asym_spec,
                Decision::inconclusive(&format!(
                    "{STRUCTURE_BROKEN}: no intact point of {} at any N",
                    missing.join(" or ")
                )),
                Value::Null,
            );
        }
    }
    let stack_spec = Spec {
        criterion: format!(
            "v1's thresholds (every stack N > {SLIDING_MAX_MODULES} <= {SLIDING_NEVER} reproduced, any > {SLIDING_SEEN} not) on the \
             stacks' runs whose window is intact (intact fraction >= {INTACT_WINDOW_FRACTION}), at least {MIN_POINT_RUNS} of them per \
             stack; a stack N > {SLIDING_MAX_MODULES} without them: inconclusive, structure broken (RULES_V2 4.9)"
        ),
        change: "gating (a broken stack is not the paper's ordered stack)",
        structure: Some(format!("runs whose window is intact (>= {INTACT_WINDOW_FRACTION})")),
        ..spec("stack_sliding_never_above_5", Setting::by_rule("ordered_gamma_rule (Gamma 0.7)"), "for packings higher than N = 5, the sliding condition mu|F^N| ~ |F^T_x| is never satisfied", RECORDS_SOURCE)
    };
    match &ordered {
        None => b.pending(
            stack_spec,
            "the stacks' per-run intact windows (report/claim_scaling/runs) are not stored",
        ),
        Some(runs) => {
            let stacks: Vec<(u64, String)> = inp.metric("ordered")["points"]
                .as_array()
                .into_iter()
                .flatten()
                .filter(|p| {
                    p["label"]
                        .as_str()
                        .is_some_and(|l| l.starts_with("ord_stack_n"))
                })
                .filter(|p| {
                    p["modules"]
                        .as_u64()
                        .is_some_and(|n| n as usize > SLIDING_MAX_MODULES)
                })
                .map(|p| {
                    (
                        p["modules"].as_u64().unwrap_or(0),
                        p["run"].as_str().unwrap_or_default().to_string(),
                    )
                })
                .collect();
            let mut rows = Vec::new();
            let mut broken = Vec::new();
            for (n, run) in &stacks {
                let f: Vec<f64> = runs
                    .iter()
                    .filter(|r| &r.label == run && intact_window(window_intact(r)))
                    .filter_map(|r| r.sliding.map(|s| s.fraction_fc))
                    .filter(|x| x.is_finite())
                    .collect();
                if f.len() < MIN_POINT_RUNS {
                    broken.push(format!("N = {n}: {} intact runs", f.len()));
                    rows.push(json!({"modules": n, "intact_runs": f.len(), "fraction": null}));
                } else {
                    let m = f.iter().sum::<f64>() / f.len() as f64;
                    rows.push(json!({"modules": n, "intact_runs": f.len(), "fraction": m}));
                }
            }
            let worst = rows
                .iter()
                .map(|r| jf(&r["fraction"]))
                .filter(|x| x.is_finite())
                .fold(f64::NAN, f64::max);
            let dec = if stacks.is_empty() {
                Decision::inconclusive("no stack above N = 5")
            } else if !broken.is_empty() {
                Decision::inconclusive(&format!("{STRUCTURE_BROKEN}: {}", broken.join("; ")))
            } else {
                let verdict = Verdict::from_upper_bound(worst, SLIDING_NEVER, SLIDING_SEEN);
                Decision {
                    verdict,
                    value: Some(worst),
                    margin: json!({"largest_minus_never": worst - SLIDING_NEVER}),
                    reason: (verdict == Verdict::Inconclusive).then(|| {
                        format!(
                            "the largest fraction lies between {SLIDING_NEVER} and {SLIDING_SEEN}"
                        )
                    }),
                }
            };
            b.evidence(stack_spec, dec, json!({"stacks": rows}));
        }
    }
    Ok(())
}

/// Sub-directory of claim_scaling's committed per-run records under `report/claim_scaling/runs/`.
const RUNS_SUB: &str = "scaling";

const RECORDS_SOURCE: &str =
    "committed per-run records report/claim_scaling/runs/scaling/ (the runs of runs.csv and ordered_runs.csv)";

/// Distance of the interval `[lo, hi]` to `t`: positive outside, minus the distance to the
/// nearer end inside.
fn interval_distance(lo: f64, hi: f64, t: f64) -> f64 {
    if t < lo {
        lo - t
    } else if t > hi {
        t - hi
    } else {
        -(t - lo).min(hi - t)
    }
}

/// The run label of the committed ordered point whose intact mean is `mean` (the reference
/// of a ratio check is such a point's drift, copied into the check's details).
fn point_run(inp: &super::super::inputs::Inputs, mean: f64) -> Option<String> {
    inp.metric("ordered")["points"]
        .as_array()?
        .iter()
        .find(|p| jf(&p["intact"]["mean"]).to_bits() == mean.to_bits())
        .and_then(|p| p["run"].as_str().map(String::from))
}

/// A point's mean intact time, s: the mean over the runs of `label` that enter its intact
/// part (intact for at least MIN_INTACT_SECONDS) of their intact times; NaN without such runs.
fn mean_intact_time(runs: &[RunResult], label: &str) -> f64 {
    let t: Vec<f64> = runs
        .iter()
        .filter(|r| r.label == label && intact_estimate(r).is_some())
        .filter_map(|r| r.structure.as_ref().map(|s| s.intact.intact_time))
        .collect();
    if t.is_empty() {
        f64::NAN
    } else {
        t.iter().sum::<f64>() / t.len() as f64
    }
}
