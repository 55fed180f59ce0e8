//! claim_sliding: the sliding fraction and the stick-slip excesses per (family, Gamma), and the
//! two momentum-balance identities.

use super::super::inputs::{jf, num};
use super::{
    count_fraction, decision, gated, items, regime_gate, regime_note, shown_dir, spec, verdict_of,
    Builder, Spec, R_ORDERED, R_RANDOM,
};
use crate::study::claims::rules::{
    combine, drift_floor, drift_state, intact_window, DriftState, FRACTION_PASS,
    MIN_DECIDING_UNITS, MIN_POINT_RUNS, SIGNIFICANCE_K,
};
use crate::study::claims::sliding;
use crate::verdict::Setting;
use serde_json::json;

pub(super) fn sliding_checks(b: &mut Builder) {
    let inp = b.inp;
    let sliding_source = format!(
        "committed {}/runs.csv and summary.json details",
        shown_dir(&inp.dir)
    );
    let sliding_source = sliding_source.as_str();
    if let Some(n) = regime_note(inp) {
        b.notes.push(n);
    }
    let t = jf(inp.metric("measured_seconds"));
    let groups: [(&str, f64, bool); 4] = [
        ("ordered", sliding::DRIFT_GAMMA, true),
        ("ordered", sliding::PAPER_GAMMA, true),
        ("random", 0.7, false),
        ("random", 1.5, false),
    ];
    // another reading of the layouts than the default is our extension (RULES_V2 3)
    let other_reading = inp
        .metric("reading")
        .as_str()
        .is_some_and(|r| r != crate::study::claims::layouts::DEFAULT_READING);
    let setting = |ord: bool, g: f64| -> (Setting, &'static str) {
        if !ord {
            (Setting::Extension, "our extension (random packings)")
        } else if other_reading {
            (
                Setting::Extension,
                "our extension (another reading of the layouts, RULES_V2 3)",
            )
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
        let broken = ord && n_intact == 0;
        let structure = ord.then(|| {
            format!(
                "{n_intact} of {} runs intact over >= 80 % of the window",
                rows.len()
            )
        });
        let k = SIGNIFICANCE_K;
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
        let too_few = || {
            format!(
                "too few runs drifting visibly: {} (at least {MIN_POINT_RUNS})",
                q.len()
            )
        };
        let mut d = gated(broken, q.len(), too_few, || {
            let f: Vec<(f64, f64)> = q
                .iter()
                .map(|r| (num(r, "f_sliding"), num(r, "f_sliding_se")))
                .collect();
            let (fm, fs) = combine(&f);
            let tf = q.iter().map(|r| num(r, "time_sliding")).sum::<f64>() / q.len() as f64;
            decision(
                verdict_of(fm - k * fs > 0.5 && fm - k * fs > tf, fm + k * fs < 0.5),
                Some(fm),
                json!({"f_minus_3se_minus_half": fm - k * fs - 0.5, "f_minus_3se_minus_time_fraction": fm - k * fs - tf, "half_minus_f_plus_3se": 0.5 - fm - k * fs, "runs": q.len()}),
                || "the interval straddles 1/2 or the time fraction".into(),
            )
        });
        let paper_gamma = ord && (g - sliding::PAPER_GAMMA).abs() < 1e-9;
        if paper_gamma {
            regime_gate(inp, g, &mut d);
        }
        let (st, words) = setting(ord, g);
        b.evidence(
            Spec {
                criterion: format!("runs whose drift is visible (state drifts, floor 0.1 R_min / T){}; at least {MIN_POINT_RUNS}; f = Delta X^b_sl / Delta X_cm combined: reproduced if f - 3 se > 0.5 and > the sliding time fraction, not if f + 3 se < 0.5", if ord { " and whose window is intact" } else { "" }),
                change: "a fraction of a sub-floor displacement is a fraction of nothing; gating; at least 3 runs",
                structure: structure.clone(),
                ..spec(&name, st, words, sliding_source)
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
        let too_few = || {
            format!(
                "too few runs with >= {} sliding ends: {} (at least {MIN_POINT_RUNS})",
                sliding::MIN_EVENTS,
                q.len()
            )
        };
        let mut d = gated(broken, q.len(), too_few, || {
            let excess = |col: &str| -> (f64, f64) {
                combine(
                    &q.iter()
                        .map(|r| (num(r, col), f64::NAN))
                        .collect::<Vec<_>>(),
                )
            };
            let (rm, rs) = excess("rel_rise_excess");
            let (dm, ds) = excess("rel_drop_excess");
            let e = sliding::MIN_RELATIVE_EFFECT;
            let ok = |m: f64, s: f64| m > k * s && m >= e;
            let (sm, ss) = if rm <= dm { (rm, rs) } else { (dm, ds) };
            decision(
                verdict_of(ok(rm, rs) && ok(dm, ds), rm + k * rs < e || dm + k * ds < e),
                Some(sm),
                json!({"smaller_minus_3se": sm - k * ss, "smaller_minus_effect": sm - e, "rise": rm, "rise_se": rs, "drop": dm, "drop_se": ds, "runs": q.len()}),
                || "an excess's interval straddles its bars".into(),
            )
        });
        if paper_gamma {
            regime_gate(inp, g, &mut d);
        }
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
                ..spec(&name, st, words, sliding_source)
            },
            d,
            json!({"qualifying_runs": q.len()}),
        );
    }

    // drift_towards_lower_friction: consistency
    let visible = |r: &&serde_json::Value| {
        let ord = sliding::MIRROR_LABELS.contains(&r["label"].as_str().unwrap_or(""));
        let vx = jf(&r["vx_mean"]);
        let se = (vx / jf(&r["z"])).abs();
        let floor = drift_floor(if ord { R_ORDERED } else { R_RANDOM }, t);
        drift_state(vx, se, floor) == DriftState::Drifts
    };
    let (k, n) = count_fraction(
        items(&inp.details("drift_towards_lower_friction")["runs"]),
        |r| visible(r) && r["asymmetry_significant"] == true,
        |r| r["towards_lower_gamma"] == true,
    );
    b.fraction_consistency(
        Spec {
            criterion: format!("runs drifting visibly with a significant gamma+ - gamma-: holds when at least {FRACTION_PASS} of at least {MIN_DECIDING_UNITS} drift towards the lower gamma"),
            change: "momentum balance: gamma+ < gamma- exactly when the bottom layer's mean v_x is positive (its own note); restates the drift's sign. Independent test: none",
            ..spec("drift_towards_lower_friction", if other_reading { Setting::Extension } else { Setting::Paper }, "Comparing with Fig. 2d clarifies that the drift occurs towards lower friction (Fig. 3f)", sliding_source)
        },
        (k, n),
        json!({"runs": n, "agreeing": k}),
    );
    let (k, n) = count_fraction(
        items(&inp.details("mirror_swaps_gammas")["pairs"]),
        |p| {
            p["both_significant"] == true
                && intact_window(jf(&p["intact_a"]))
                && intact_window(jf(&p["intact_b"]))
        },
        |p| p["swapped"] == true,
    );
    b.fraction_consistency(
        Spec {
            criterion: format!("pairs (BL, BR) of the same seed and Gamma, both windows intact, both asymmetries significant: holds when at least {FRACTION_PASS} of at least {MIN_DECIDING_UNITS} swap"),
            change: "by momentum balance the sign of gamma+ - gamma- is the bottom layer's drift's sign: the swap restates that BL and BR drift in opposite directions. Independent test: none beyond z_mirror_reverses_drift",
            ..spec("mirror_swaps_gammas", if other_reading { Setting::Extension } else { Setting::Paper }, "also this frictional asymmetry is inverted under z-reflection of packing (Fig. 3f)", sliding_source)
        },
        (k, n),
        json!({"pairs": n, "swapped": k}),
    );
}
