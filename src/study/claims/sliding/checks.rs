//! The decision rules of `claim_sliding` and their cores on numbers.

use super::*;

// ---------------------------------------------------------------- checks

/// The core of [`sliding_carries_displacement`]: per-run sliding fractions `(f, se)` of the
/// qualifying runs and their mean sliding time fraction. Reproduced when the combined
/// fraction's lower bound `f - SIGNIFICANCE_K se` exceeds both [`MOST_FRACTION`] and the time
/// fraction (the sliding instants carry most of the displacement, and more than their share
/// of the time); not reproduced when its upper bound `f + SIGNIFICANCE_K se` is below
/// [`MOST_FRACTION`]; otherwise (or without runs, or without an error) inconclusive. Returns
/// the verdict, the fraction and its error.
pub fn decide_fraction(fracs: &[(f64, f64)], time_fraction: f64) -> (Verdict, f64, f64) {
    let (f, se) = combine(fracs);
    if fracs.is_empty() || !f.is_finite() || !se.is_finite() {
        return (Verdict::Inconclusive, f, se);
    }
    let lo = f - SIGNIFICANCE_K * se;
    let hi = f + SIGNIFICANCE_K * se;
    let v = if lo > MOST_FRACTION && lo > time_fraction {
        Verdict::Reproduced
    } else if hi < MOST_FRACTION {
        Verdict::NotReproduced
    } else {
        Verdict::Inconclusive
    };
    (v, f, se)
}

/// The core of [`stick_slip_between_layers`]: per-run relative excesses `(value, se)` of the
/// rise and of the drop over the surrogate. Reproduced when both combined excesses exceed
/// `SIGNIFICANCE_K se`; not reproduced when either one's upper bound `x + SIGNIFICANCE_K se`
/// is below [`MIN_RELATIVE_EFFECT`]; otherwise inconclusive. Returns the verdict and the
/// combined `(rise, rise_se, drop, drop_se)`.
pub fn decide_stick_slip(rise: &[(f64, f64)], drop: &[(f64, f64)]) -> (Verdict, [f64; 4]) {
    let (r, rs) = combine(rise);
    let (d, ds) = combine(drop);
    let nums = [r, rs, d, ds];
    if rise.is_empty() || drop.is_empty() || nums.iter().any(|x| !x.is_finite()) {
        return (Verdict::Inconclusive, nums);
    }
    let k = SIGNIFICANCE_K;
    let v = if r > k * rs && d > k * ds {
        Verdict::Reproduced
    } else if r + k * rs < MIN_RELATIVE_EFFECT || d + k * ds < MIN_RELATIVE_EFFECT {
        Verdict::NotReproduced
    } else {
        Verdict::Inconclusive
    };
    (v, nums)
}

pub(crate) fn group(results: &[SlidingResult], family: Family, gamma: f64) -> Vec<&SlidingResult> {
    results
        .iter()
        .filter(|r| r.family == family && r.gamma.to_bits() == gamma.to_bits())
        .collect()
}

/// The structure label of a group of runs: `n/a` for random packings, else `intact` when every
/// run's analysed window is intact ([`INTACT_WINDOW_FRACTION`]), `broken` when none is,
/// `partly broken` otherwise; with the mean intact fraction.
pub fn structure_label(runs: &[&SlidingResult]) -> (String, serde_json::Value) {
    let fr: Vec<f64> = runs
        .iter()
        .filter_map(|r| r.structure.as_ref().map(|s| s.intact_fraction))
        .collect();
    if fr.is_empty() {
        return (
            "n/a (random packing)".into(),
            json!({"label": "n/a", "runs_with_probe": 0}),
        );
    }
    let intact = runs.iter().filter(|r| r.intact() == Some(true)).count();
    let label = if intact == fr.len() {
        "intact"
    } else if intact == 0 {
        "broken"
    } else {
        "partly broken"
    };
    let mean = stats::mean(&fr);
    (
        format!(
            "structure {label}: intact over {:.0} % of the analysed windows on average, {intact} of {} runs intact (>= {:.0} % of the window)",
            100.0 * mean,
            fr.len(),
            100.0 * INTACT_WINDOW_FRACTION
        ),
        json!({"label": label, "mean_intact_fraction": mean, "runs_intact": intact,
            "runs_with_probe": fr.len(), "intact_fractions": fr}),
    )
}

pub(crate) fn group_name(family: Family, gamma: f64) -> String {
    format!("{}_G{gamma}", family.as_str())
}

/// The sliding instants carry the net displacement (Fig. 4b) for the runs of `family` at
/// `gamma` whose drift is significant on its own: `Delta X^b_sl / Delta X_cm` per run with
/// its block error, combined over the runs and decided by [`decide_fraction`] (verdicts'
/// definition, [`Definition::FcSummed`] in contact); the cap definition and the literal reading
/// (sliding or flight) are shown beside it.
pub fn sliding_carries_displacement(
    results: &[SlidingResult],
    family: Family,
    gamma: f64,
) -> Check {
    let runs = group(results, family, gamma);
    let q: Vec<&&SlidingResult> = runs.iter().filter(|r| r.drifts()).collect();
    let fr: Vec<(f64, f64)> = q
        .iter()
        .map(|r| {
            let f = r.analysis.fractions.sliding;
            (f.value, f.se)
        })
        .collect();
    let time: Vec<f64> = q
        .iter()
        .map(|r| r.analysis.decomposition.time_sliding)
        .collect();
    let tf = stats::mean(&time);
    let (verdict, f, se) = decide_fraction(&fr, if tf.is_finite() { tf } else { 0.0 });
    let beside = |sel: &dyn Fn(&SlidingResult) -> (f64, f64)| {
        let v: Vec<(f64, f64)> = q.iter().map(|r| sel(r)).collect();
        let (m, s) = combine(&v);
        json!({"mean": m, "se": s})
    };
    let (label, sdet) = structure_label(&runs);
    Check {
        name: format!("sliding_carries_displacement_{}", group_name(family, gamma)),
        statement: format!(
            "the main contribution to the irreversible motion occurs when F_c ~ 0: Delta X^b_sl \
             accounts for most of X_cm's net displacement, Delta X^b_ot for little \
             [{} packings, Gamma {gamma}; {label}]",
            family.as_str()
        ),
        criterion: format!(
            "runs drifting on their own (|<Vx_cm>| > {SIGNIFICANCE_K} se); per run f = Delta X^b_sl / \
             Delta X_cm (sliding: F_c <= {} mu|F^N| on the summed plate forces, plate touched; \
             block errors), combined over runs (se = max(spread/sqrt(n), pooled)); reproduced if \
             f - {SIGNIFICANCE_K} se > {MOST_FRACTION} and > the sliding time fraction, \
             not_reproduced if f + {SIGNIFICANCE_K} se < {MOST_FRACTION}, else inconclusive; value = f",
            sliding::SLIDING_EPS
        ),
        verdict,
        value: f,
        details: json!({
            "se": se,
            "qualifying_runs": q.len(),
            "runs": runs.len(),
            "sliding_time_fraction": tf,
            "other_fraction": beside(&|r| (r.analysis.fractions.other.value, r.analysis.fractions.other.se)),
            "cap_definition_fraction": beside(&|r| (r.analysis.fractions_cap.sliding.value, r.analysis.fractions_cap.sliding.se)),
            "literal_sliding_or_flight_fraction": beside(&|r| (r.analysis.fractions.sliding_or_flight.value, r.analysis.fractions.sliding_or_flight.se)),
            "structure": sdet,
            "per_run": runs.iter().map(|r| json!({
                "label": r.label, "seed": r.seed, "vx_mean": r.drift.vx_mean, "z": r.drift.z(),
                "drifts": r.drifts(),
                "f_sliding": r.analysis.fractions.sliding.value,
                "f_sliding_se": r.analysis.fractions.sliding.se,
                "f_other": r.analysis.fractions.other.value,
                "f_cap": r.analysis.fractions_cap.sliding.value,
                "f_sliding_or_flight": r.analysis.fractions.sliding_or_flight.value,
                "time_sliding": r.analysis.decomposition.time_sliding,
                "time_flight": r.analysis.decomposition.time_flight,
                "time_sliding_cap": r.analysis.decomposition_cap.time_sliding,
                "agreement_fc_cap": r.analysis.agreement,
                "intact_fraction": r.structure.as_ref().map(|s| s.intact_fraction),
            })).collect::<Vec<_>>(),
        }),
    }
}

/// Stick-slip between the two lowest layers (Fig. 4c) for the runs of `family` at `gamma`
/// with at least [`MIN_EVENTS`] sliding ends: the relative rise and drop of `Delta X` at the
/// ends of sliding intervals over the time-shifted surrogate
/// ([`crate::observe::sliding::StickSlip`]), combined over runs and decided by
/// [`decide_stick_slip`]; the cap definition shown beside it.
pub fn stick_slip_between_layers(results: &[SlidingResult], family: Family, gamma: f64) -> Check {
    let runs = group(results, family, gamma);
    let q: Vec<&crate::observe::sliding::StickSlip> = runs
        .iter()
        .filter_map(|r| r.analysis.stick_slip.as_ref())
        .filter(|s| s.events >= MIN_EVENTS)
        .collect();
    let rise: Vec<(f64, f64)> = q.iter().map(|s| (s.rel_rise, s.rel_rise_se)).collect();
    let drop: Vec<(f64, f64)> = q.iter().map(|s| (s.rel_drop, s.rel_drop_se)).collect();
    let (verdict, nums) = decide_stick_slip(&rise, &drop);
    let cap: Vec<&crate::observe::sliding::StickSlip> = runs
        .iter()
        .filter_map(|r| r.analysis.stick_slip_cap.as_ref())
        .filter(|s| s.events >= MIN_EVENTS)
        .collect();
    let cr = combine(
        &cap.iter()
            .map(|s| (s.rel_rise, s.rel_rise_se))
            .collect::<Vec<_>>(),
    );
    let cd = combine(
        &cap.iter()
            .map(|s| (s.rel_drop, s.rel_drop_se))
            .collect::<Vec<_>>(),
    );
    let (label, sdet) = structure_label(&runs);
    Check {
        name: format!("stick_slip_between_layers_{}", group_name(family, gamma)),
        statement: format!(
            "the difference Delta X of the mean x of the lowest layer and the one above it slowly \
             increases during the sliding of the bottom layer and suddenly decreases when the sliding \
             condition ceases [{} packings, Gamma {gamma}; {label}]",
            family.as_str()
        ),
        criterion: format!(
            "runs with >= {MIN_EVENTS} ends of sliding intervals (>= {} sliding samples); per run the \
             rise D(0) - D(-w) and the drop D(0) - D(+w) of the oriented Delta X at the ends, w = {} \
             period, minus the same at ends shifted by j/{} period (j = 1..{}), over the bottom \
             layer's |displacement| in w; combined over runs; reproduced if both > {SIGNIFICANCE_K} se, \
             not_reproduced if either + {SIGNIFICANCE_K} se < {MIN_RELATIVE_EFFECT}, else \
             inconclusive; value = relative drop excess",
            sliding::MIN_SLIDE_SAMPLES,
            sliding::RISE_DROP_PERIOD_FRACTION,
            sliding::SURROGATE_SHIFTS,
            sliding::SURROGATE_SHIFTS - 1
        ),
        verdict,
        value: nums[2],
        details: json!({
            "qualifying_runs": q.len(), "runs": runs.len(),
            "rel_rise": nums[0], "rel_rise_se": nums[1], "rel_drop": nums[2], "rel_drop_se": nums[3],
            "cap_definition": {"rel_rise": cr.0, "rel_rise_se": cr.1, "rel_drop": cd.0, "rel_drop_se": cd.1, "runs": cap.len()},
            "structure": sdet,
            "per_run": runs.iter().map(|r| {
                let s = r.analysis.stick_slip.as_ref();
                json!({"label": r.label, "seed": r.seed,
                    "events": s.map(|s| s.events), "rel_rise": s.map(|s| s.rel_rise),
                    "rel_drop": s.map(|s| s.rel_drop), "rise_m": s.map(|s| s.rise),
                    "drop_m": s.map(|s| s.drop), "rise_surrogate_m": s.map(|s| s.rise_surrogate),
                    "drop_surrogate_m": s.map(|s| s.drop_surrogate), "scale_m": s.map(|s| s.scale),
                    "intact_fraction": r.structure.as_ref().map(|s| s.intact_fraction)})
            }).collect::<Vec<_>>(),
        }),
    }
}

/// The drift points to the side of lower friction (Fig. 3f-h with Fig. 2d): over every run
/// (ordered and random) whose drift is significant and whose `gamma+ - gamma-` (against the
/// bottom layer's `v_x`) is significant, the fraction with `sign(<V_x^CM>) = -sign(gamma+ -
/// gamma-)`, decided by [`decide_binomial`]. In a steady state this is an identity of momentum
/// balance (module docs of [`crate::observe::sliding`]): the check confirms the paper's
/// statement but adds no evidence beyond the sign of the drift.
pub fn drift_towards_lower_friction(results: &[SlidingResult]) -> Check {
    let mut rows = Vec::new();
    let (mut n, mut k, mut drifting) = (0usize, 0usize, 0usize);
    for r in results {
        let g = r.analysis.gammas_bottom;
        let sig = g.significant(SIGNIFICANCE_K);
        let ok = (r.drift.vx_mean > 0.0) == (g.diff < 0.0);
        if r.drifts() {
            drifting += 1;
            if sig {
                n += 1;
                k += ok as usize;
            }
        }
        rows.push(json!({"label": r.label, "gamma": r.gamma, "seed": r.seed,
            "vx_mean": r.drift.vx_mean, "z": r.drift.z(), "gamma_plus": g.plus,
            "gamma_minus": g.minus, "diff_se": g.diff_se, "asymmetry_significant": sig,
            "towards_lower_gamma": ok,
            "gamma_plus_touching": r.analysis.gammas_touching.plus,
            "gamma_minus_touching": r.analysis.gammas_touching.minus,
            "intact_fraction": r.structure.as_ref().map(|s| s.intact_fraction)}));
    }
    let (verdict, p, ci) = decide_binomial(k, n);
    let broken = results
        .iter()
        .filter(|r| r.drifts() && r.intact() == Some(false))
        .count();
    Check {
        name: "drift_towards_lower_friction".into(),
        statement: format!(
            "the drift occurs towards lower friction: gamma+- = |<F^T_x | v_x >< 0>| / |<v_x | v_x >< 0>| \
             is lower on the side the packing drifts to [ordered and random; {broken} of the \
             drifting runs are ordered runs on a broken structure]"
        ),
        criterion: format!(
            "runs with |<Vx_cm>| > {SIGNIFICANCE_K} se and |gamma+ - gamma-| > {SIGNIFICANCE_K} se \
             (v_x summed over the bottom layer, block errors); fraction p drifting towards the lower \
             gamma; reproduced if p >= {FRACTION_PASS} and the Wilson interval (z = {WILSON_Z}) lies \
             above 0.5, not_reproduced if it lies below {FRACTION_PASS}, else inconclusive; value = p"
        ),
        verdict,
        value: p,
        details: json!({"qualifying_runs": n, "agreeing": k, "drifting_runs": drifting,
            "wilson_interval": [ci.0, ci.1], "runs": rows,
            "note": "identity (crate::observe::sliding docs): when the time mean of F^T_x over the window \
                vanishes (steady state, the plate the only horizontal force), gamma+ / gamma- = \
                sum(|v_x|; v_x < 0) / sum(v_x; v_x > 0) whatever the force law, so gamma+ < gamma- exactly \
                when the bottom layer's mean v_x is positive: the check restates the sign of the drift"}),
    }
}

/// Mirrored layouts swap `gamma+` and `gamma-` (Fig. 3f): for every seed and `Gamma` at which
/// both runs of the mirror pair have a significant `gamma+ - gamma-`, the fraction with opposite
/// signs, decided by [`decide_binomial`].
pub fn mirror_swaps_gammas(results: &[SlidingResult], pair: [&str; 2]) -> Check {
    let mut rows = Vec::new();
    let (mut n, mut k) = (0usize, 0usize);
    for a in results.iter().filter(|r| r.label == pair[0]) {
        let Some(b) = results.iter().find(|r| {
            r.label == pair[1] && r.seed == a.seed && r.gamma.to_bits() == a.gamma.to_bits()
        }) else {
            continue;
        };
        let (ga, gb) = (a.analysis.gammas_bottom, b.analysis.gammas_bottom);
        let both = ga.significant(SIGNIFICANCE_K) && gb.significant(SIGNIFICANCE_K);
        let swapped = ga.diff * gb.diff < 0.0;
        if both {
            n += 1;
            k += swapped as usize;
        }
        rows.push(json!({"gamma": a.gamma, "seed": a.seed, "diff_a": ga.diff,
            "diff_a_se": ga.diff_se, "diff_b": gb.diff, "diff_b_se": gb.diff_se,
            "both_significant": both, "swapped": swapped,
            "intact_a": a.structure.as_ref().map(|s| s.intact_fraction),
            "intact_b": b.structure.as_ref().map(|s| s.intact_fraction)}));
    }
    let (verdict, p, ci) = decide_binomial(k, n);
    Check {
        name: "mirror_swaps_gammas".into(),
        statement: format!(
            "the frictional asymmetry is inverted under z-reflection of the packing: {} and {} swap \
             gamma+ and gamma-",
            pair[0].to_uppercase(),
            pair[1].to_uppercase()
        ),
        criterion: format!(
            "pairs ({a}, {b}) with the same seed and Gamma where both |gamma+ - gamma-| > \
             {SIGNIFICANCE_K} se; fraction p with opposite signs; reproduced if p >= {FRACTION_PASS} \
             and the Wilson interval (z = {WILSON_Z}) lies above 0.5, not_reproduced if it lies below \
             {FRACTION_PASS}, else inconclusive; value = p",
            a = pair[0],
            b = pair[1]
        ),
        verdict,
        value: p,
        details: json!({"qualifying_pairs": n, "swapped": k, "wilson_interval": [ci.0, ci.1],
            "pairs": rows}),
    }
}

/// The groups `(family, Gamma)` present in `results`, in order of first appearance.
pub fn groups(results: &[SlidingResult]) -> Vec<(Family, f64)> {
    let mut out: Vec<(Family, f64)> = Vec::new();
    for r in results {
        if !out
            .iter()
            .any(|g| g.0 == r.family && g.1.to_bits() == r.gamma.to_bits())
        {
            out.push((r.family, r.gamma));
        }
    }
    out
}

/// Every check of the claim: per group the displacement and the stick-slip checks, then the
/// two asymmetry checks.
pub fn checks(results: &[SlidingResult]) -> Vec<Check> {
    let mut out = Vec::new();
    for (f, g) in groups(results) {
        out.push(sliding_carries_displacement(results, f, g));
    }
    for (f, g) in groups(results) {
        out.push(stick_slip_between_layers(results, f, g));
    }
    out.push(drift_towards_lower_friction(results));
    out.push(mirror_swaps_gammas(results, MIRROR_LABELS));
    out
}
