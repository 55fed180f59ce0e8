//! The version 2 decision cores (`study::claims::rules`, report/RULES_V2.md section 2) and the
//! v2 verdict types (`verdict`): every rule on synthetic inputs reaching each of its outcomes.

use granular_drift::study::claims::rules::{
    decide_covariation_v2, decide_fraction, decide_null, decide_persistence_v2, differ,
    drift_floor, drift_state, drift_state_bounded, drift_state_xy, rotation_floor, spread,
    DriftState, DRIFT_FLOOR_RADII, FRACTION_PASS, MAJORITY, MIN_DECIDING_UNITS, MIN_POINT_RUNS,
};
use granular_drift::verdict::{
    headlines, CheckV2, Consistency, Headline, HeadlineWord, Outcome, Robustness, Setting, Verdict,
    REGIME_ABSENT_REASON,
};

const R: Verdict = Verdict::Reproduced;
const N: Verdict = Verdict::NotReproduced;
const I: Verdict = Verdict::Inconclusive;

#[test]
fn the_floor_is_a_tenth_of_a_radius_over_the_window() {
    assert_eq!(DRIFT_FLOOR_RADII, 0.1);
    // random packings over 40 s: 0.15 mm / 40 s = 3.75 um/s
    assert!((drift_floor(1.5e-3, 40.0) - 3.75e-6).abs() < 1e-15);
    // ordered over 20 s: 0.2 mm / 20 s = 10 um/s
    assert!((drift_floor(2e-3, 20.0) - 1e-5).abs() < 1e-15);
    // the cylinder: 0.2 mm sqrt(2) / (55.3 mm 30 s)
    let f = rotation_floor(2e-3, 55.3e-3, 30.0);
    assert!((f - 0.1 * 2e-3 * 2f64.sqrt() / (55.3e-3 * 30.0)).abs() < 1e-15);
}

#[test]
fn drift_states_reach_all_three() {
    let vf = 1e-5;
    // significant and visible
    assert_eq!(drift_state(2e-5, 1e-6, vf), DriftState::Drifts);
    assert_eq!(drift_state(-2e-5, 1e-6, vf), DriftState::Drifts);
    // significant but invisible: the TL/TR pair, 0.08 um/s against 10 um/s
    assert_eq!(drift_state(8.0e-8, 1.0e-8, vf), DriftState::Still);
    // not significant, and the test could see a visible drift
    assert_eq!(drift_state(1e-6, 2e-6, vf), DriftState::Still);
    // too noisy to exclude a visible drift
    assert_eq!(drift_state(1e-6, 5e-6, vf), DriftState::Undetermined);
    // significant, interval straddles the floor
    assert_eq!(drift_state(9e-6, 2e-6, vf), DriftState::Undetermined);
    assert_eq!(drift_state(f64::NAN, 1.0, vf), DriftState::Undetermined);
}

#[test]
fn bounded_windows_decide_only_where_both_ends_agree() {
    let r = 2e-3;
    // floors 100 um/s (2 s) and 10 um/s (20 s)
    assert_eq!(
        drift_state_bounded(2e-4, 1e-5, r, 2.0, 20.0),
        DriftState::Drifts
    );
    assert_eq!(
        drift_state_bounded(1e-6, 1e-6, r, 2.0, 20.0),
        DriftState::Still
    );
    // drifts over 20 s, not over 2 s
    assert_eq!(
        drift_state_bounded(5e-5, 1e-6, r, 2.0, 20.0),
        DriftState::Undetermined
    );
    // equal ends are the exact state
    assert_eq!(
        drift_state_bounded(5e-5, 1e-6, r, 20.0, 20.0),
        drift_state(5e-5, 1e-6, drift_floor(r, 20.0))
    );
}

#[test]
fn two_component_states_reach_all_three() {
    let vf = 1e-5;
    assert_eq!(
        drift_state_xy(3e-5, 2e-6, 1e-6, 2e-6, vf),
        DriftState::Drifts
    );
    assert_eq!(
        drift_state_xy(1e-7, 1e-7, 1e-7, 1e-7, vf),
        DriftState::Still
    );
    assert_eq!(
        drift_state_xy(1e-6, 1e-6, 1e-6, 1e-6, vf),
        DriftState::Still
    );
    assert_eq!(
        drift_state_xy(1e-6, 5e-6, 1e-6, 5e-6, vf),
        DriftState::Undetermined
    );
    // significant, slower than the floor, box reaching above it
    assert_eq!(
        drift_state_xy(8e-6, 1e-6, 0.0, 1e-6, vf),
        DriftState::Undetermined
    );
}

#[test]
fn null_rule_reaches_all_three() {
    let vf = 1e-5;
    let still = (1e-7, 1e-7, vf);
    let d = decide_null(&[still, still]);
    assert_eq!(d.verdict, R);
    assert_eq!(d.margin["still"], 2);
    // a clearly significant, visible drift fails it
    assert_eq!(decide_null(&[still, (1e-4, 1e-6, vf)]).verdict, N);
    // significant but tiny: the v1 rule failed this, v2 calls it still
    assert_eq!(decide_null(&[(8e-8, 1e-8, vf)]).verdict, R);
    // too noisy
    let d = decide_null(&[still, (1e-6, 5e-6, vf)]);
    assert_eq!(d.verdict, I);
    assert!(d.reason.is_some());
    // visible and significant beyond 3 but not 5 se
    assert_eq!(decide_null(&[(4e-5, 1e-5, vf)]).verdict, I);
    assert_eq!(decide_null(&[]).verdict, I);
}

#[test]
fn fraction_rule_reaches_all_three_with_both_bars() {
    assert_eq!(MIN_DECIDING_UNITS, 5);
    assert_eq!(decide_fraction(10, 10, FRACTION_PASS).verdict, R);
    assert_eq!(decide_fraction(1, 10, FRACTION_PASS).verdict, N);
    assert_eq!(decide_fraction(6, 10, FRACTION_PASS).verdict, I);
    // the mirror_swaps_gammas: 1 of 3 pairs was not_reproduced in v1; too few now
    let d = decide_fraction(1, 3, FRACTION_PASS);
    assert_eq!(d.verdict, I);
    assert!(d.reason.unwrap().starts_with("too few"));
    assert_eq!(decide_fraction(4, 4, FRACTION_PASS).verdict, I);
    // majority bar
    assert_eq!(decide_fraction(18, 20, MAJORITY).verdict, R);
    assert_eq!(decide_fraction(2, 20, MAJORITY).verdict, N);
    assert_eq!(decide_fraction(11, 20, MAJORITY).verdict, I);
    let d = decide_fraction(18, 20, MAJORITY);
    assert!((d.margin["fraction_minus_bar"].as_f64().unwrap() - 0.4).abs() < 1e-12);
}

#[test]
fn spread_against_block_errors_reaches_both_sides() {
    // five packings with equal means: no spread beyond the noise
    let same: Vec<(f64, f64)> = (0..5)
        .map(|i| (1.0 + 0.1 * ((i % 2) as f64 - 0.5), 1.0))
        .collect();
    let s = spread(&same).unwrap();
    assert_eq!(s.dof, 4);
    assert!(s.p > 0.9);
    assert_eq!(differ(&s, None), Some(false));
    // means 10 errors apart
    let far: Vec<(f64, f64)> = (0..5).map(|i| (10.0 * i as f64, 1.0)).collect();
    let s = spread(&far).unwrap();
    assert!(s.p < 1e-6);
    assert_eq!(differ(&s, None), Some(true));
    // significant but below a floor: not a visible difference
    assert_eq!(differ(&s, Some(1e3)), Some(false));
    // in between: chi2 with p in [0.01, 0.05)
    let mid = [(0.0, 1.0), (2.9, 1.0), (0.0, 1.0), (2.9, 1.0), (0.0, 1.0)];
    let s = spread(&mid).unwrap();
    assert!(s.p >= 0.01 && s.p < 0.05, "{}", s.p);
    assert_eq!(differ(&s, None), None);
    assert!(spread(&[(1.0, 1.0)]).is_none());
}

#[test]
fn covariation_and_persistence_v2_need_three_runs() {
    assert_eq!(MIN_POINT_RUNS, 3);
    assert_eq!(decide_covariation_v2(&[(0.5, 0.01); 3]).verdict, R);
    assert_eq!(decide_covariation_v2(&[(0.0, 0.01); 3]).verdict, N);
    assert_eq!(decide_covariation_v2(&[(0.08, 0.05); 3]).verdict, I);
    assert_eq!(decide_covariation_v2(&[(0.5, 0.01); 2]).verdict, I);
    assert_eq!(decide_persistence_v2(&[0.9, 0.8, 0.7], true).verdict, R);
    assert_eq!(decide_persistence_v2(&[0.1, 0.0, 0.1], true).verdict, N);
    assert_eq!(decide_persistence_v2(&[0.3, 0.3, 0.3], true).verdict, I);
    assert_eq!(decide_persistence_v2(&[0.9, 0.9], true).verdict, I);
}

fn check(name: &str, outcome: Outcome, setting: Setting, reason: Option<&str>) -> CheckV2 {
    CheckV2 {
        name: name.into(),
        statement: String::new(),
        criterion: String::new(),
        outcome,
        setting,
        setting_words: String::new(),
        value: None,
        margin: serde_json::Value::Null,
        reason: reason.map(str::to_string),
        structure: None,
        source: String::new(),
        v1: None,
        details: serde_json::Value::Null,
    }
}

fn ev(v: Verdict) -> Outcome {
    Outcome::Evidence { verdict: v }
}

#[test]
fn headline_words_and_tallies() {
    let named = |vs: &[Verdict]| -> Vec<(String, Verdict)> {
        vs.iter()
            .enumerate()
            .map(|(i, v)| (format!("c{i}"), *v))
            .collect()
    };
    assert_eq!(Headline::of(&named(&[R, R])).word, HeadlineWord::Reproduced);
    assert_eq!(
        Headline::of(&named(&[N, I])).word,
        HeadlineWord::NotReproduced
    );
    assert_eq!(
        Headline::of(&named(&[I, I])).word,
        HeadlineWord::Inconclusive
    );
    assert_eq!(Headline::of(&named(&[])).word, HeadlineWord::Inconclusive);
    let h = Headline::of(&named(&[R, R, R, R, R, R, N]));
    assert_eq!(h.word, HeadlineWord::Mixed);
    assert_eq!(h.display(), "mixed: 6 reproduced, 1 not_reproduced");
    let h = Headline::of(&named(&[R, I]));
    assert_eq!(h.display(), "mixed: 1 reproduced, 1 inconclusive");
}

#[test]
fn headlines_count_paper_evidence_only_and_regime_versions_by_the_rule() {
    let checks = vec![
        check("a", ev(R), Setting::Paper, None),
        check("b", ev(N), Setting::Extension, None),
        check("c", ev(R), Setting::by_rule("X = 1"), None),
        check(
            "id",
            Outcome::Consistency {
                result: Consistency::Holds,
            },
            Setting::Paper,
            None,
        ),
        check("nominal", ev(I), Setting::Paper, Some("structure broken")),
        check("nominal_regime", ev(N), Setting::regime("nominal"), None),
    ];
    let (p, e) = headlines(&checks);
    // the regime version does not count: its nominal is inconclusive for another reason
    assert_eq!(p.checks, vec!["a", "c", "nominal"]);
    assert_eq!(p.display(), "mixed: 2 reproduced, 1 inconclusive");
    assert_eq!(e.checks, vec!["b", "nominal_regime"]);
    assert_eq!(e.word, HeadlineWord::NotReproduced);
    // with the regime absent, the regime version replaces the nominal one
    let mut checks = checks;
    checks[4].reason = Some(REGIME_ABSENT_REASON.into());
    let (p, e) = headlines(&checks);
    assert_eq!(p.checks, vec!["a", "c", "nominal_regime"]);
    assert_eq!(p.display(), "mixed: 2 reproduced, 1 not_reproduced");
    assert_eq!(e.checks, vec!["b"]);
    // consistency only: no paper evidence
    let only = vec![checks[3].clone()];
    let (p, _) = headlines(&only);
    assert_eq!(p.word, HeadlineWord::Inconclusive);
    assert_eq!(
        p.note.as_deref(),
        Some("no evidence check at the paper's setting")
    );
}

#[test]
fn robustness_words_reach_all_three() {
    assert_eq!(
        Robustness::decide(R, &[Some(R), Some(R)]),
        Robustness::Robust
    );
    assert_eq!(Robustness::decide(N, &[Some(N)]), Robustness::Robust);
    assert_eq!(
        Robustness::decide(R, &[Some(R), Some(N)]),
        Robustness::NotRobust
    );
    assert_eq!(
        Robustness::decide(R, &[Some(I), Some(R)]),
        Robustness::Undecided
    );
    assert_eq!(Robustness::decide(R, &[None]), Robustness::Undecided);
    assert_eq!(Robustness::decide(I, &[Some(R)]), Robustness::Undecided);
    assert_eq!(
        serde_json::to_string(&Robustness::NotRobust).unwrap(),
        "\"not_robust\""
    );
}

#[test]
fn a_check_serializes_its_kind_and_outcome() {
    let c = check("a", ev(R), Setting::by_rule("X = 1"), None);
    let j = serde_json::to_value(&c).unwrap();
    assert_eq!(j["kind"], "evidence");
    assert_eq!(j["verdict"], "reproduced");
    assert_eq!(j["setting"]["tag"], "paper_by_rule");
    let back: CheckV2 = serde_json::from_value(j).unwrap();
    assert_eq!(back, c);
    let k = check(
        "k",
        Outcome::Consistency {
            result: Consistency::Untested,
        },
        Setting::Paper,
        None,
    );
    let j = serde_json::to_value(&k).unwrap();
    assert_eq!(j["kind"], "consistency");
    assert_eq!(j["result"], "untested");
    assert!(j.get("verdict").is_none());
}
