//! The layout exploration (`src/study/claims/layouts.rs`): candidate scenes, the admission
//! rule on survival alone and the selection, each outcome reachable on synthetic tables.

use granular_drift::build::{build, BuildOptions};
use granular_drift::model::lattice::{Layout, Reading};
use granular_drift::scene::Scene;
use granular_drift::study::claims::layouts::{
    admission, candidate_scene, families, select, Candidate, Preparation, Survival, ADMISSION_GAMMA,
};
use std::path::Path;

mod common;
use common::TempDir;

fn base() -> Scene {
    Scene::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/scenes/quasi2d_ordered_fc.toml"),
    )
    .expect("scene")
}

#[test]
fn every_candidate_scene_validates_and_builds_its_reading() {
    let b = base();
    for c in Candidate::all() {
        for l in Layout::ALL {
            let s = candidate_scene(&b, c, l).expect("scene");
            s.validate("candidate").expect("valid");
            let sim = build(&s, "candidate", &BuildOptions::default()).expect("build");
            let (rows, cols) = c.reading.shape();
            assert_eq!(
                sim.state.len(),
                rows * cols - c.reading.vacancies(l).len(),
                "{} {}",
                c.name(),
                l.name()
            );
            assert!((sim.geom.len()[0] - 2.0 * 2e-3 * cols as f64).abs() < 1e-12);
        }
    }
    // shared families: FC and SD once per lattice and preparation
    let f = families(&b, &Candidate::all()).expect("families");
    assert_eq!(f.len(), 4 * 2 + 6 * 4);
    let names: Vec<&str> = f.iter().map(|x| x.0.as_str()).collect();
    assert!(names.contains(&"7x9-settle-fc") && names.contains(&"8x8-nosettle-sd"));
    assert!(names.contains(&"cluster_flip-nosettle-tr"));
    // today's reading with the settle is exactly today's scenes' packing
    let c = Candidate {
        reading: Reading::PlateMirror,
        prep: Preparation::Settled,
    };
    let ours = build(
        &candidate_scene(&b, c, Layout::Bl).unwrap(),
        "x",
        &BuildOptions::default(),
    )
    .unwrap();
    let bl = Scene::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/scenes/quasi2d_ordered_bl.toml"),
    )
    .unwrap();
    let today = build(&bl, "bl", &BuildOptions::default()).unwrap();
    assert_eq!(ours.state.digest(), today.state.digest());
}

fn row(family: &str, gamma: f64, intact: &[f64]) -> Survival {
    Survival {
        family: family.into(),
        gamma,
        intact: intact.to_vec(),
        survival_time: vec![1.0; intact.len()],
        never_broke: vec![false; intact.len()],
        median_intact: granular_drift::util::stats::median(intact),
        mean_intact: granular_drift::util::stats::mean(intact),
        seeds_passing: intact.iter().filter(|&&x| x >= 0.8).count(),
    }
}

/// A table in which candidate `c`'s B layouts have `b` as intact fractions at 1.25 and every
/// other asymmetric row has `other`.
fn table(c: Candidate, b: &[f64], other: f64) -> Vec<Survival> {
    let mut t = Vec::new();
    for l in [Layout::Bl, Layout::Br, Layout::Tl, Layout::Tr] {
        for g in [0.7, 1.0, ADMISSION_GAMMA, 1.5] {
            let v = if g == ADMISSION_GAMMA && matches!(l, Layout::Bl | Layout::Br) {
                b.to_vec()
            } else {
                vec![other; b.len()]
            };
            t.push(row(&c.family(l), g, &v));
        }
    }
    t
}

#[test]
fn admission_needs_both_b_layouts_intact_in_most_seeds() {
    let c = Candidate::all()[2];
    // three of five seeds at >= 0.8 for both: admissible
    let a = admission(c, &table(c, &[0.9, 0.85, 0.8, 0.1, 0.0], 0.0));
    assert!(a.admissible, "{a:?}");
    // two of five: not
    let a = admission(c, &table(c, &[0.9, 0.85, 0.79, 0.1, 0.0], 1.0));
    assert!(!a.admissible, "{a:?}");
    // one B layout failing is enough to refuse
    let mut t = table(c, &[1.0; 5], 1.0);
    for r in t.iter_mut() {
        if r.family == c.family(Layout::Br) && r.gamma == ADMISSION_GAMMA {
            *r = row(&r.family.clone(), ADMISSION_GAMMA, &[0.0; 5]);
        }
    }
    assert!(!admission(c, &t).admissible);
    // missing rows: not admissible
    assert!(!admission(c, &[]).admissible);
}

#[test]
fn selection_prefers_admissible_candidates_then_the_score() {
    let all = Candidate::all();
    let (a, b, z) = (all[0], all[3], all[5]);
    // b admissible, a not but with a higher score elsewhere: b is selected
    let mut t = table(a, &[0.5; 5], 1.0);
    t.extend(table(b, &[1.0; 5], 0.2));
    let s = select(&all, &t).expect("selection");
    assert_eq!(s.selected, b.name());
    assert!(s.admissible);
    // none admissible: the largest score wins, flagged
    let mut t = table(a, &[0.0; 5], 0.1);
    t.extend(table(z, &[0.0; 5], 0.6));
    let s = select(&all, &t).expect("selection");
    assert_eq!(s.selected, z.name());
    assert!(!s.admissible);
    // two admissible with equal scores: the first in candidate order
    let mut t = table(b, &[1.0; 5], 0.5);
    t.extend(table(z, &[1.0; 5], 0.5));
    assert_eq!(select(&all, &t).unwrap().selected, b.name());
}

/// The ordered claims' default reading is the one the committed full exploration selected
/// (`explore_layouts --full` writes `report/explore_layouts/summary.json`): changing either
/// without the other fails here. The summary must come from a full run of the current rule.
#[test]
fn the_default_reading_is_the_committed_explorations_selection() {
    use granular_drift::study::claims::layouts::DEFAULT_READING;
    use granular_drift::study::claims::layouts::RULE;
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("report/explore_layouts/summary.json");
    let text = std::fs::read_to_string(&p).expect("committed report/explore_layouts/summary.json");
    let v: serde_json::Value = serde_json::from_str(&text).expect("summary JSON");
    assert_eq!(
        v["full"],
        serde_json::Value::Bool(true),
        "not a full exploration"
    );
    assert_eq!(v["rule"].as_str(), Some(RULE), "summary from another rule");
    assert_eq!(v["selection"]["selected"].as_str(), Some(DEFAULT_READING));
    let names: Vec<String> = Candidate::all().iter().map(|c| c.name()).collect();
    let listed: Vec<&str> = v["candidates"]
        .as_array()
        .expect("candidates")
        .iter()
        .filter_map(|c| c["name"].as_str())
        .collect();
    assert_eq!(
        listed, names,
        "the candidates changed since the exploration"
    );
}

/// A tiny exploration end to end (every candidate's families at one Gamma, one seed, 0.3 s
/// measured): the survival table, the admissions and the selection, pinned by a snapshot
/// (rounded; the runs are deterministic).
#[test]
fn tiny_exploration_snapshot() {
    use granular_drift::study::claims::harness::SweepConfig;
    use granular_drift::study::claims::layouts;
    let t = TempDir::new("tiny-exploration");
    let cfg = SweepConfig {
        gammas: Some(vec![ADMISSION_GAMMA]),
        seeds: Some(1),
        time: Some(0.3),
        block: Some(0.1),
        transient: Some(0.0),
        threads: 2,
        runs_dir: t.join("runs"),
        scenes: Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/scenes"),
        progress: false,
        ..SweepConfig::default()
    };
    let e = layouts::run(&cfg).expect("exploration").expect("complete");
    assert_eq!(e.results.len(), e.families.len());
    let round = |x: f64| (x * 1000.0).round() / 1000.0;
    let rows: Vec<serde_json::Value> = e
        .survival
        .iter()
        .map(|s| {
            serde_json::json!({
                "family": s.family,
                "intact": s.intact.iter().map(|&x| round(x)).collect::<Vec<_>>(),
                "survival_time": s.survival_time.iter().map(|&x| round(x)).collect::<Vec<_>>(),
                "never_broke": s.never_broke,
            })
        })
        .collect();
    let sel = e.selection.expect("a selection");
    insta::assert_json_snapshot!(
        "tiny_exploration",
        serde_json::json!({
            "survival": rows,
            "selected": sel.selected,
            "admissible": sel.admissible,
            "admissions": sel.admissions.iter().map(|a| serde_json::json!({
                "candidate": a.candidate, "admissible": a.admissible, "score": round(a.score)
            })).collect::<Vec<_>>(),
        })
    );
}
