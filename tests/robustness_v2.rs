//! claim_robustness version 2 (report/RULES_V2.md section 7): its grids follow the rule, and a
//! cell is decided by the check's own v2 rule: fed the claim's own committed runs on the row's
//! cells (the base variant), the cell path gives the claim's committed v2 verdict, so a
//! variant's verdict differs from the base only through its runs.

use granular_drift::study::claims::layouts::reading;
use granular_drift::study::claims::run::{record, RunRecord};
use granular_drift::study::robustness::v2::{self as rv2, V2Row};
use granular_drift::study::robustness::{KeyCheck, Variant};
use granular_drift::study::verdicts_v2::{compute, robustness_cell, Inputs};
use serde_json::json;
use std::path::{Path, PathBuf};

fn report() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("report")
}

fn rows() -> Vec<V2Row> {
    let base = reading(None).expect("default reading");
    rv2::v2_rows(
        base,
        &rv2::mirror_intact(&report()).expect("claim_mirror summary"),
    )
}

#[test]
fn random_grids_are_the_claims_full_grid_within_each_range() {
    assert_eq!(
        rv2::random_gammas(KeyCheck::Fluidized),
        vec![12.0, 14.0, 16.0]
    );
    assert_eq!(
        rv2::random_gammas(KeyCheck::Variance),
        vec![0.5, 0.7, 1.0, 1.5, 2.0, 3.0]
    );
    assert_eq!(rv2::random_gammas(KeyCheck::Coherent), vec![0.5, 0.7, 1.0]);
    assert!(rv2::random_gammas(KeyCheck::ZMirror).is_empty());
}

#[test]
fn ordered_cells_are_the_intact_points_in_each_checks_range() {
    let pts = json!([
        {"label": "fc", "gamma": 0.6}, {"label": "bl", "gamma": 0.6},
        {"label": "bl", "gamma": 1.0}, {"label": "tr", "gamma": 0.7},
        {"label": "sd", "gamma": 0.6}
    ]);
    let z = rv2::ordered_cells(KeyCheck::ZMirror, &pts);
    assert_eq!(
        z,
        vec![("bl".into(), 0.6), ("bl".into(), 1.0), ("tr".into(), 0.7)]
    );
    // the asymmetric drift decides at Gamma <= 0.8 only
    let a = rv2::ordered_cells(KeyCheck::AsymmetricDrift, &pts);
    assert_eq!(a, vec![("bl".into(), 0.6), ("tr".into(), 0.7)]);
    assert!(rv2::ordered_cells(KeyCheck::ZMirror, &json!(null)).is_empty());
}

#[test]
fn every_row_has_cells_and_no_base_variant() {
    for r in rows() {
        assert!(!r.cells.is_empty(), "{:?}", r.check);
        assert!(!r.variants.contains(&Variant::Base), "{:?}", r.check);
        assert!(!r.variants.is_empty(), "{:?}", r.check);
    }
}

/// The committed v2 verdict of `claim`'s check `check`, recomputed from the committed inputs.
fn committed_verdict(claim: &str, check: &str) -> Option<granular_drift::verdict::Verdict> {
    let inp = Inputs::read(&report(), claim).unwrap().expect("summary");
    compute(&inp, &[])
        .unwrap()
        .checks
        .iter()
        .find(|k| k.name == check)
        .and_then(|k| k.verdict())
}

#[test]
fn a_cell_of_the_claims_own_runs_gets_the_claims_committed_verdict() {
    let rob = Inputs::read(&report(), "claim_robustness")
        .unwrap()
        .expect("claim_robustness summary");
    for row in rows() {
        let claim = row.check.claim();
        // the claim's records as claim_robustness commits a variant's (compacted)
        let recs: Vec<RunRecord> = record::read_claim(&report(), claim)
            .unwrap()
            .unwrap_or_else(|| panic!("{claim}: committed records"))
            .into_iter()
            .map(rv2::compact)
            .collect();
        let cell = robustness_cell(&row, Variant::Base, &recs, &rob)
            .unwrap()
            .unwrap_or_else(|| panic!("{:?}: a cell without runs", row.check));
        assert_eq!(
            Some(cell),
            committed_verdict(claim, row.check.name()),
            "{claim}/{}",
            row.check.name()
        );
    }
}

#[test]
fn a_variant_without_a_run_in_a_cell_is_pending() {
    let rob = Inputs::read(&report(), "claim_robustness")
        .unwrap()
        .expect("claim_robustness summary");
    let row = rows()
        .into_iter()
        .find(|r| r.check == KeyCheck::Fluidized)
        .unwrap();
    let recs: Vec<RunRecord> = record::read_claim(&report(), "claim_fluidization")
        .unwrap()
        .unwrap()
        .into_iter()
        .filter(|r| r.gamma != 14.0)
        .collect();
    assert_eq!(
        robustness_cell(&row, Variant::Base, &recs, &rob).unwrap(),
        None
    );
}

#[test]
fn the_v2_cells_need_full_and_a_known_variant() {
    let bin = env!("CARGO_BIN_EXE_claim_robustness");
    let run = |args: &[&str]| {
        let out = std::process::Command::new(bin)
            .args(args)
            .output()
            .expect("claim_robustness starts");
        (
            out.status.success(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    let (ok, err) = run(&["--v2", "dt_half"]);
    assert!(
        !ok && err.contains("--v2") && err.contains("--full"),
        "{err}"
    );
    let (ok, err) = run(&["--full", "--v2", "stiffness_x3"]);
    assert!(!ok && err.contains("stiffness_x3"), "{err}");
    assert!(
        err.contains("dt_half") && err.contains("reading_cluster_flip"),
        "{err}"
    );
    let (ok, err) = run(&["--full", "--reading", "cluster_flip-settle", "--v2"]);
    assert!(!ok && err.contains("--reading"), "{err}");
}

/// The cells' base members are the claims' own runs, member key for member key: the v2 grid
/// and seeds are the claims' (a variant changes only what the variant changes).
#[test]
fn the_cells_base_members_are_the_claims_committed_runs() {
    use granular_drift::study::claims::harness::SweepConfig;
    let cfg = SweepConfig {
        full: true,
        ..SweepConfig::default()
    };
    let base = reading(None).unwrap();
    let mut rows = rows();
    for r in &mut rows {
        r.variants = vec![Variant::Base];
    }
    let [random, ordered] = rv2::variant_members(&cfg, base, &rows, Variant::Base).unwrap();
    for (members, claim) in [(&random, "claim_fluidization"), (&ordered, "claim_mirror")] {
        let keys: std::collections::HashSet<String> = record::read_claim(&report(), claim)
            .unwrap()
            .unwrap()
            .into_iter()
            .map(|r| r.key)
            .collect();
        assert!(!members.is_empty(), "{claim}");
        for m in members.iter() {
            assert!(
                keys.contains(m.key()),
                "{claim}: {} is not a committed run",
                m.key()
            );
        }
    }
    // random: 9 Gammas x 10 seeds; ordered: BL, BR, TL, TR at the intact Gammas, 15 seeds
    assert_eq!(random.len(), 90);
    let cells = rows
        .iter()
        .find(|r| r.check == KeyCheck::ZMirror)
        .unwrap()
        .cells
        .len();
    assert_eq!(ordered.len(), cells * 15);
}
