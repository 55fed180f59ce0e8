//! claim_fluidization: coherence at low Gamma, the variance set by the driving, the drift
//! vanishing when fluidized.

use super::super::inputs::num;
use super::super::regime_map::{FluidRuns, REGIME_SEEDS};
use super::{count_fraction, shown_dir, spec, with_margin, Builder, Spec, R_RANDOM};
use crate::study::claims::fluid;
use crate::study::claims::rules::Decision;
use crate::study::claims::rules::{
    decide_fraction, decide_null, differ, drift_floor, spread, FRACTION_PASS, MAJORITY,
    MIN_DECIDING_UNITS, MIN_POINT_RUNS,
};
use crate::verdict::{Setting, Verdict, REGIME_ABSENT_REASON};
use serde_json::{json, Value};

pub(super) fn fluidization(b: &mut Builder) {
    let fluid_source = format!("committed {}/runs.csv", shown_dir(&b.inp.dir));
    let fluid_source = fluid_source.as_str();
    let runs = &b.inp.runs;
    // grains_follow_centre_of_mass
    let low: Vec<f64> = runs
        .iter()
        .filter(|r| num(r, "gamma") <= fluid::COHERENT_GAMMA_MAX)
        .map(|r| num(r, "coherence_over_rmin"))
        .filter(|c| c.is_finite())
        .collect();
    let (k, n) = count_fraction(&low, |_| true, |c| **c <= fluid::COHERENT_PASS);
    let largest = low.iter().cloned().fold(f64::NAN, f64::max);
    let d = with_margin(
        decide_fraction(k, n, MAJORITY),
        "largest_coherence",
        json!(largest),
    );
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
                fluid_source,
            )
        },
        d,
        json!({"runs": n, "coherent": k}),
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
    let mut states = Vec::new();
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
        states.push(state);
        points.push(json!({
            "gamma": g, "runs": at.len(), "p_v": sv.p, "chi2_v": sv.chi2, "sd_v": sv.sd,
            "floor_v": vf, "v_differs": dv, "p_sigma2": ss.p, "chi2_sigma2": ss.chi2,
            "sigma2_differs": ds,
            "state": match state { Some(true) => "agrees", Some(false) => "disagrees", None => "undetermined" },
        }));
    }
    b.fraction(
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
                fluid_source,
            )
        },
        count_fraction(&states, |s| s.is_some(), |s| **s == Some(true)),
        FRACTION_PASS,
        json!({"points": points}),
    );

    // drift_vanishes_when_fluidized
    let fluid_units = |rows: &[std::collections::BTreeMap<String, String>],
                       keep: &dyn Fn(f64) -> bool|
     -> Vec<(f64, f64, f64)> {
        rows.iter()
            .filter(|r| keep(num(r, "gamma")))
            .map(|r| {
                (
                    num(r, "vx_mean_m_per_s"),
                    num(r, "vx_se_blocks"),
                    drift_floor(R_RANDOM, num(r, "measured_s")),
                )
            })
            .collect()
    };
    let units = fluid_units(runs, &|g| g > fluid::FLUID_GAMMA_MIN);
    let mut d = decide_null(&units);
    let grid = distinct(runs.iter().map(|r| num(r, "gamma")));
    let nominal: Vec<f64> = grid
        .iter()
        .cloned()
        .filter(|g| *g > fluid::FLUID_GAMMA_MIN)
        .collect();
    let map = b.inp.regime.clone();
    if map.as_ref().is_some_and(|m| m.fluid_absent(&nominal)) {
        d.verdict = Verdict::Inconclusive;
        d.reason = Some(REGIME_ABSENT_REASON.into());
    }
    b.evidence(
        Spec {
            criterion: format!(
                "null rule over the runs with Gamma > {}: reproduced when every run is still \
                 (|m| + 3 se < v_f, or |m| <= 3 se with 3 se < v_f; v_f = 0.15 mm / T); \
                 not_reproduced when a run has |m| > 5 se and |m| >= v_f; inconclusive with \
                 the reason \"{REGIME_ABSENT_REASON}\" when every such Gamma of the grid lies \
                 below the lower end of the map's Gamma_f interval (RULES_V2 3)",
                fluid::FLUID_GAMMA_MIN
            ),
            change: "the drift floor 0.1 R_min over the window (V2_SPEC 2)",
            ..spec(
                "drift_vanishes_when_fluidized",
                Setting::Paper,
                "raising Gamma up to values for which the system fluidizes (typically Gamma > 10), the CM performs Brownian-like trajectories and <V_x^CM> vanishes",
                fluid_source,
            )
        },
        d,
        json!({"runs": units.len(), "gammas": nominal}),
    );
    fn regime_spec(criterion: String, source: &str) -> Spec<'_> {
        Spec {
            statement: "<V_x^CM> vanishes where the packing is fluid (regime version)",
            criterion,
            v1: None,
            ..spec(
                "drift_vanishes_when_fluidized_regime",
                Setting::regime("drift_vanishes_when_fluidized"),
                "paper (regime): decided where the runs are fluid by report/explore_regimes",
                source,
            )
        }
    }
    let Some(map) = map else {
        b.pending(
            regime_spec(
                "the null rule over the runs that are fluid by the regime map (RULES_V2 4.1)"
                    .into(),
                "report/explore_regimes/summary.json (not committed)",
            ),
            "regime map pending (report/explore_regimes/summary.json)",
        );
        return;
    };
    b.notes.push(map.note());
    let gamma_f = map
        .gamma_f
        .as_ref()
        .map_or("none".to_string(), |i| i.text.clone());
    match map.fluid_runs(&grid) {
        FluidRuns::Claim { above } => {
            let units = fluid_units(runs, &|g| g > above);
            b.evidence(
                regime_spec(
                    format!(
                        "the null rule over the claim's runs at Gamma above {above}, the upper \
                         end of the map's Gamma_f {gamma_f} (RULES_V2 4.1)"
                    ),
                    fluid_source,
                ),
                decide_null(&units),
                json!({"runs": units.len(), "above": above}),
            );
        }
        FluidRuns::Regime { gammas } => {
            let criterion = format!(
                "the claim's grid has no Gamma above the map's Gamma_f {gamma_f}: the null rule \
                 over the regime runs, {REGIME_SEEDS} pour seeds at each of the map's {} \
                 smallest fluid Gammas {gammas:?}, the claim's full windows (RULES_V2 4.1, 6.4)",
                gammas.len()
            );
            let rows = &b.inp.regime_runs;
            let units = fluid_units(rows, &|g| gammas.iter().any(|x| (x - g).abs() < 1e-9));
            let source = format!("committed {}/regime_runs.csv", shown_dir(&b.inp.dir));
            let source = source.as_str();
            if units.is_empty() {
                b.pending(
                    regime_spec(criterion, source),
                    "regime runs not made (`cargo run --release --bin claim_fluidization -- --regime`)",
                );
            } else {
                let expected = REGIME_SEEDS * gammas.len();
                let mut d = decide_null(&units);
                if units.len() < expected {
                    d = Decision::inconclusive(&format!(
                        "{} of the {expected} regime runs committed",
                        units.len()
                    ));
                }
                b.evidence(
                    regime_spec(criterion, source),
                    d,
                    json!({"runs": units.len(), "gammas": gammas}),
                );
            }
        }
        FluidRuns::NoFluid => b.evidence(
            regime_spec(
                "the null rule over the runs the map labels fluid (RULES_V2 4.1)".into(),
                "report/explore_regimes/summary.json",
            ),
            Decision::inconclusive("no fluid run in the model"),
            Value::Null,
        ),
    }
}

/// The distinct values of `xs`, ascending.
fn distinct(xs: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut v: Vec<f64> = xs.collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}
