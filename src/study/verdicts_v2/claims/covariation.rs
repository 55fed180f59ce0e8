//! The co-variation claims: claim_contacts, claim_cubic, claim_cylinder (co-variation excesses,
//! collective drift or rotation fractions, persistence).

use super::super::inputs::jf;
use super::{
    count_fraction, decision, items, per_run, spec, with_margin, Builder, Spec, DETAILS_SOURCE,
    R_CYLINDER, R_ORDERED,
};
use crate::study::claims::contacts;
use crate::study::claims::rules::{
    decide_covariation_v2, decide_fraction, decide_persistence_v2, drift_floor, drift_state,
    drift_state_xy, rotation_floor, DriftState, MAJORITY,
};
use crate::verdict::{Setting, Verdict};
use serde_json::{json, Value};

/// The per-run co-variation excesses and their surrogate errors.
fn covariation_runs(det: &Value) -> Vec<(f64, f64)> {
    per_run(det)
        .into_iter()
        .map(|r| {
            (
                jf(&r["covariation"]["excess"]),
                jf(&r["covariation"]["surrogate_sd"]),
            )
        })
        .collect()
}

/// The fraction of drifting runs over decided runs (`(k, n)`).
fn drifting_fraction(states: &[DriftState]) -> (usize, usize) {
    count_fraction(
        states,
        |s| **s != DriftState::Undetermined,
        |s| **s == DriftState::Drifts,
    )
}

/// The states' words, for the details.
fn state_words(states: &[DriftState]) -> Vec<&'static str> {
    states.iter().map(|s| s.as_str()).collect()
}

pub(super) fn contacts_checks(b: &mut Builder) {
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
        let small: Vec<f64> = per_run(&det)
            .into_iter()
            .map(|r| jf(&r["covariation"]["small_change"]))
            .filter(|x| x.is_finite())
            .collect();
        let (k, n) = count_fraction(&small, |_| true, |x| **x < contacts::SMALL_CHANGE);
        let median = crate::util::stats::median(&small);
        let d = with_margin(decide_fraction(k, n, MAJORITY), "median", json!(median));
        let name = format!("z_changes_below_1_percent_G{gname}");
        b.evidence(
            Spec {
                criterion: format!("units = runs; a run agrees when its median |dZ|/<Z> over the top 10 % of |dV| is < {}; fraction rule against {MAJORITY}", contacts::SMALL_CHANGE),
                change: "no inconclusive band in v1: median < bar is the majority fraction with its Wilson band and 5 runs",
                ..spec(&name, st, "changes of Z(t) can be smaller than 1 %", DETAILS_SOURCE)
            },
            d,
            json!({"runs": n, "below": k}),
        );
    }
}

/// The co-variation rule's check `name` (at least 3 runs) in `setting`.
fn covariation_check(b: &mut Builder, name: &str, setting: Setting, words: &str) {
    let d = decide_covariation_v2(&covariation_runs(b.inp.details(name)));
    b.evidence(
        Spec {
            criterion: "the co-variation rule with at least 3 runs".into(),
            change: "at least 3 runs; margins",
            ..spec(name, setting, words, DETAILS_SOURCE)
        },
        d,
        Value::Null,
    );
}

pub(super) fn cubic(b: &mut Builder) {
    let inp = b.inp;
    let t = jf(inp.metric("measured_seconds"));
    let vf = drift_floor(R_ORDERED, t);
    let states: Vec<DriftState> = per_run(inp.details("cubic_collective_drift_xy"))
        .into_iter()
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
    let words = "Collective drifts are observed also in the 3D realistic setups ... the cubic geometry shaken at Gamma = 10.5 (supplement)";
    b.fraction(
        Spec {
            criterion: format!("per run the two-component drift state (chi2 > 11.829 and speed >= 0.2 mm / T drifts; still when the 3-se box is below the floor); fraction of drifting over decided runs against {MAJORITY}"),
            change: "floor; the band and the minimum of 5 runs",
            ..spec("cubic_collective_drift_xy", Setting::Paper, words, DETAILS_SOURCE)
        },
        drifting_fraction(&states),
        MAJORITY,
        json!({"states": state_words(&states)}),
    );
    let det = inp.details("cubic_persistent_theta_x_and_theta_y");
    let fr = |axis: &str| -> Vec<f64> { items(&det[axis]["fractions"]).map(jf).collect() };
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
        decision(
            v,
            dx.value.zip(dy.value).map(|(a, c)| a.min(c)),
            json!({"x": dx.margin, "y": dy.margin}),
            || "a median lies between the bars".into(),
        ),
        Value::Null,
    );
    for name in [
        "cubic_z_and_speed_change_together",
        "cubic_z_and_orientation_change_together",
    ] {
        covariation_check(
            b,
            name,
            Setting::Paper,
            "similar correlations are present here too (Fig. 3c-d)",
        );
    }
}

pub(super) fn cylinder(b: &mut Builder) {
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
    let states: Vec<DriftState> = per_run(inp.details("cylinder_collective_rotation"))
        .into_iter()
        .map(|r| drift_state(jf(&r["omega_c"]), jf(&r["omega_c_se"]), of))
        .collect();
    b.fraction(
        Spec {
            criterion: format!("per run the rotation state of Omega_c against the azimuthal floor 0.1 R_min sqrt(2) / (R_c T) = {of:.3e} rad/s; fraction rotating over decided runs against {MAJORITY}, both Gammas pooled"),
            change: "the floor; the band and the minimum of 5 runs",
            ..spec("cylinder_collective_rotation", setting(Setting::Paper), "the collective motion is a rotation around the central axis (Fig. 3d)", DETAILS_SOURCE)
        },
        drifting_fraction(&states),
        MAJORITY,
        json!({"states": state_words(&states), "floor_rad_per_s": of}),
    );
    covariation_check(
        b,
        "cylinder_z_and_rotation_change_together",
        setting(Setting::Paper),
        "Fig. 3d",
    );
    for name in [
        "cylinder_persistent_theta_z_G19.5",
        "cylinder_persistent_theta_z_G39.8",
    ] {
        let f: Vec<f64> = per_run(inp.details(name))
            .into_iter()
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
