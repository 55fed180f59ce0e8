//! `claim_rotations` (`src/study/claims/rotations.rs`): the decision rules on synthetic data
//! (every verdict reachable), the hard-x-wall scene, the bottom layer, and a tiny real run of
//! the claim (snapshot).

mod common;

use common::claims::{checks_snapshot, r6, read_summary, scenes_dir, summary_checks, tiny_config};
use common::TempDir;
use granular_drift::observe::rotation::RotationRecord;
use granular_drift::study::claims::harness::SweepConfig;
use granular_drift::study::claims::rotations::{self as rot, *};
use granular_drift::study::claims::rules::{decide_persistence, persistent, persistent_fraction};
use granular_drift::study::claims::run::{Point, RunResult};
use granular_drift::verdict::Verdict;

/// A record of `rates.len()` grains over `blocks` blocks of 1 s: grain `k` turns about y at
/// `rates[k]` rad/s plus `noise[k] * (-1)^b` in block `b` (a block noise that cancels over
/// pairs of blocks), moves along x at `vx` m/s; heights `z0`, radius 2 mm.
fn record(rates: &[f64], noise: &[f64], vx: f64, z0: &[f64], blocks: usize) -> RotationRecord {
    let n = rates.len();
    let mut theta = vec![[0.0; 3]; n];
    let mut x = vec![0.0; n];
    let (mut tb, mut xb) = (Vec::new(), Vec::new());
    for b in 0..blocks {
        let sign = if b % 2 == 0 { 1.0 } else { -1.0 };
        for k in 0..n {
            theta[k][1] += rates[k] + sign * noise[k];
            x[k] += vx;
        }
        tb.push(theta.clone());
        xb.push(x.clone());
    }
    RotationRecord {
        dt: 1e-3,
        block: 1.0,
        radius: vec![2e-3; n],
        x0: vec![0.0; n],
        z0: z0.to_vec(),
        theta_blocks: tb,
        x_blocks: xb,
        trace_t: Vec::new(),
        trace_theta: Vec::new(),
        trace_stride: 1,
    }
}

fn result(label: &str, seed: u64, vx: (f64, f64), rec: Option<RotationRecord>) -> RunResult {
    RunResult {
        label: label.into(),
        gamma: 0.7,
        seed,
        grains: rec.as_ref().map_or(0, |r| r.grains()),
        measured: 10.0,
        block: 1.0,
        vx_mean: vx.0,
        vx_se: vx.1,
        vx_blocks: Vec::new(),
        vx_var: 0.0,
        vx_var_se: 0.0,
        grain_stats: None,
        trace: None,
        plate: None,
        structure: None,
        spectrum: None,
        sliding: None,
        rotations: rec,
        contacts: None,
        swirl: None,
        fluidity: None,
        touch: None,
        derived: None,
        wall_seconds: 0.0,
        cpu_seconds: None,
    }
}

#[test]
fn a_grain_is_persistent_beyond_its_block_noise_and_the_rate_floor() {
    assert!(persistent(0.5, 0.1));
    assert!(!persistent(0.5, 0.2), "|Omega| = 2.5 se");
    assert!(!persistent(0.009, 1e-6), "below the rate floor");
    assert!(!persistent(f64::NAN, 0.0));
    // a record: grain 0 turns steadily, grain 1 only fluctuates, grain 2 turns within noise
    let rec = record(&[1.0, 0.0, 0.05], &[0.01, 0.5, 1.0], 0.0, &[0.0; 3], 10);
    let r = rates_y(&rec);
    assert!((r[0].0 - 1.0).abs() < 1e-12);
    assert_eq!(persistent_fraction(&r), 1.0 / 3.0);
    assert!(persistent_fraction(&[]).is_nan());
}

#[test]
fn persistence_verdicts_reach_every_value() {
    use Verdict::*;
    assert_eq!(
        decide_persistence(&[0.9, 0.8, 0.2], true),
        (Reproduced, 0.8)
    );
    assert_eq!(decide_persistence(&[0.1, 0.0, 0.3], true).0, NotReproduced);
    assert_eq!(decide_persistence(&[0.3, 0.35, 0.4], true).0, Inconclusive);
    assert_eq!(decide_persistence(&[0.1, 0.0, 0.3], false).0, Reproduced);
    assert_eq!(decide_persistence(&[0.9, 0.6, 0.3], false).0, NotReproduced);
    assert_eq!(decide_persistence(&[0.3], false).0, Inconclusive);
    assert_eq!(decide_persistence(&[], true).0, Inconclusive);
    assert_eq!(decide_persistence(&[f64::NAN], false).0, Inconclusive);
}

#[test]
fn no_drift_verdicts() {
    use Verdict::*;
    assert_eq!(
        decide_no_drift(&Point::synthetic("x", 0.7, 2.0, 1.0)),
        Reproduced
    );
    assert_eq!(
        decide_no_drift(&Point::synthetic("x", 0.7, 4.0, 1.0)),
        Inconclusive
    );
    assert_eq!(
        decide_no_drift(&Point::synthetic("x", 0.7, 6.0, 1.0)),
        NotReproduced
    );
    assert_eq!(
        decide_no_drift(&Point::synthetic("x", 0.7, 0.0, 0.0)),
        Reproduced
    );
    assert_eq!(
        decide_no_drift(&Point::synthetic("x", 0.7, 1.0, 0.0)),
        NotReproduced
    );
}

#[test]
fn wasserstein_distance_of_shifted_and_equal_samples() {
    let a: Vec<f64> = (0..100).map(|i| i as f64 / 10.0).collect();
    let b: Vec<f64> = a.iter().map(|x| x + 0.5).collect();
    assert!((wasserstein1(&a, &b) - 0.5).abs() < 1e-12);
    assert_eq!(wasserstein1(&a, &a), 0.0);
    // order and size do not matter for equal distributions
    let mut c = a.clone();
    c.reverse();
    c.extend(a.iter());
    assert!(wasserstein1(&a, &c) < 0.06);
    assert!(wasserstein1(&a, &[]).is_nan());
}

/// Three seeds of a skewed distribution of rates (mostly negative, a few large positive), with
/// a small seed-to-seed jitter.
fn skewed(seed: u64) -> Vec<f64> {
    (0..60)
        .map(|i| {
            let j = ((i as u64 * 7 + seed * 13) % 11) as f64 * 1e-3;
            if i % 6 == 0 {
                0.5 + j
            } else {
                -0.1 - j
            }
        })
        .collect()
}

#[test]
fn mirror_verdicts_reach_every_value() {
    use Verdict::*;
    let tr: Vec<Vec<f64>> = (1..=3).map(skewed).collect();
    let mirrored: Vec<Vec<f64>> = (4..=6)
        .map(|s| skewed(s).iter().map(|x| -x).collect())
        .collect();
    let (v, st) = mirror_specular(&tr, &mirrored);
    assert_eq!(v, Reproduced, "{st:?}");
    assert!(st.d_mirror < 0.1 * st.d_identity);
    // TL the same as TR (no reflection of the senses)
    let same: Vec<Vec<f64>> = (4..=6).map(skewed).collect();
    assert_eq!(mirror_specular(&tr, &same).0, NotReproduced);
    // symmetric distributions: mirror and identity alike, not informative
    let sym = |s: u64| -> Vec<f64> {
        let v = skewed(s);
        v.iter()
            .chain(v.iter().map(|x| -x).collect::<Vec<_>>().iter())
            .cloned()
            .collect()
    };
    let (a, b): (Vec<_>, Vec<_>) = ((1..=3).map(sym).collect(), (4..=6).map(sym).collect());
    assert_eq!(mirror_specular(&a, &b).0, Inconclusive);
    // one seed: no noise estimate
    assert_eq!(mirror_specular(&tr[..1], &mirrored[..1]).0, Inconclusive);
}

#[test]
fn rolling_verdicts_reach_every_value() {
    use Verdict::*;
    assert_eq!(decide_rolling(&[(0.5, 0.05), (0.6, 0.05)]).0, Reproduced);
    assert_eq!(decide_rolling(&[(1.3, 0.02), (1.4, 0.02)]).0, Reproduced);
    assert_eq!(
        decide_rolling(&[(1.0, 0.01), (1.01, 0.01)]).0,
        NotReproduced
    );
    assert_eq!(
        decide_rolling(&[(-0.5, 0.05), (-0.6, 0.05)]).0,
        NotReproduced
    );
    assert_eq!(decide_rolling(&[(0.5, 0.5)]).0, Inconclusive);
    assert_eq!(decide_rolling(&[(0.95, 0.05)]).0, Inconclusive);
    assert_eq!(decide_rolling(&[]).0, Inconclusive);
}

#[test]
fn the_bottom_layer_is_the_lowest_row_and_its_ratio_is_r_omega_over_v() {
    // two rows 3.46 mm apart (sqrt(3) R); the bottom row rolls at omega = -0.25 rad/s and moves
    // at -1 mm/s: R omega / v = 2e-3 * 0.25 / 1e-3 = 0.5
    let z = [2.0e-3, 2.01e-3, 2.0e-3, 5.46e-3, 5.46e-3];
    let rec = record(&[-0.25, -0.25, -0.25, 3.0, 3.0], &[0.01; 5], -1e-3, &z, 10);
    assert_eq!(rec.bottom_layer(2e-3), vec![0, 1, 2]);
    let b = bottom_layer(&rec).expect("layer");
    assert_eq!(b.grains, vec![1, 2, 3]);
    assert!((b.ratio - 0.5).abs() < 1e-9, "{b:?}");
    assert!(b.translates());
    assert!(bottom_layer(&record(&[1.0], &[0.0], 0.0, &[0.0], 1)).is_none());
}

#[test]
fn the_checks_on_synthetic_runs() {
    use Verdict::*;
    let steady = |r: f64| record(&[r; 10], &[0.01; 10], 0.0, &[0.0; 10], 10);
    let noisy = || record(&[0.0; 10], &[0.3; 10], 0.0, &[0.0; 10], 10);
    let mut res = Vec::new();
    for s in 1..=3 {
        res.push(result("random_walls", s, (0.0, 1e-6), Some(steady(0.5))));
        res.push(result("random", s, (1e-3, 1e-5), Some(steady(-0.5))));
        res.push(result("fc", s, (0.0, 1e-6), Some(noisy())));
        res.push(result("sd", s, (1e-3, 1e-5), Some(steady(0.2))));
    }
    let c = checks(&res);
    let get = |n: &str| c.iter().find(|c| c.name == n).expect(n);
    assert_eq!(
        get("random_walls_persistent_without_drift").verdict,
        Reproduced
    );
    assert_eq!(get("random_persistent_with_drift").verdict, Reproduced);
    assert_eq!(get("fc_not_persistent").verdict, Reproduced);
    assert_eq!(
        get("sd_persistent_without_drift").verdict,
        NotReproduced,
        "SD drifts at 100 se"
    );
    // no TR/TL runs: nothing to decide
    assert_eq!(get("mirror_tr_tl_specular_senses").verdict, Inconclusive);
    assert_eq!(get("tr_bottom_layer_rolling").verdict, Inconclusive);
    assert_eq!(get("tl_persistent").verdict, Inconclusive);
    assert!(get("fc_not_persistent")
        .statement
        .contains("n/a (random packing)"));
}

#[test]
fn hard_x_walls_replace_the_period_with_frictionless_walls() {
    let cfg = SweepConfig {
        scenes: scenes_dir(),
        ..SweepConfig::default()
    };
    let base = cfg.scene(RANDOM_SCENE).expect("scene");
    let s = hard_x_walls(&base).expect("walls");
    assert!(!s.domain.periodic[0]);
    let x: Vec<_> = s.walls.iter().filter(|w| w.normal.ends_with('x')).collect();
    assert_eq!(x.len(), 2);
    assert!(x.iter().all(|w| w.contact == "side_wall"));
    assert_eq!(x[0].position, s.domain.lo[0]);
    assert_eq!(x[1].position, s.domain.hi[0]);
    s.validate("xwalls").expect("a valid scene");
    assert!(hard_x_walls(&s)
        .expect_err("twice")
        .contains("not periodic"));
}

#[test]
fn both_senses_verdicts_reach_every_value() {
    use Verdict::*;
    // mixed runs: reproduced; one sign only: not; nothing persistent: not; too few: inconclusive
    assert_eq!(decide_both_senses(&[(2, 1), (1, 3)]).0, Reproduced);
    assert_eq!(
        decide_both_senses(&[(2, 1), (3, 0), (0, 4)]).0,
        Inconclusive
    );
    assert_eq!(decide_both_senses(&[(3, 0), (0, 4)]).0, NotReproduced);
    assert_eq!(
        decide_both_senses(&[(0, 0), (0, 0), (0, 0)]).0,
        NotReproduced
    );
    assert_eq!(decide_both_senses(&[(1, 0), (0, 0)]).0, Inconclusive);
    assert_eq!(decide_both_senses(&[(2, 2)]).0, Inconclusive);
    assert_eq!(decide_both_senses(&[(2, 1), (1, 3)]).1, 2);
}

#[test]
fn walls_layers_verdicts_reach_every_value() {
    use Verdict::*;
    assert_eq!(decide_walls_layers(&[0.0, 0.1], &[0.8, 0.9]).0, Reproduced);
    assert_eq!(
        decide_walls_layers(&[0.6, 0.7], &[0.8, 0.9]).0,
        NotReproduced
    );
    assert_eq!(
        decide_walls_layers(&[0.0, 0.1], &[0.1, 0.0]).0,
        NotReproduced
    );
    assert_eq!(
        decide_walls_layers(&[0.3, 0.3], &[0.8, 0.9]).0,
        Inconclusive
    );
    assert_eq!(decide_walls_layers(&[0.0], &[0.9]).0, Inconclusive);
}

#[test]
fn layer_senses_split_the_bottom_row_from_the_rest() {
    // bottom row: one grain turning +, one -, one not at all; above: two persistent, one not
    let z = [2.0e-3, 2.0e-3, 2.0e-3, 5.46e-3, 5.46e-3, 5.46e-3];
    let rec = record(
        &[0.5, -0.5, 0.0, 2.0, -2.0, 0.0],
        &[0.01, 0.01, 0.3, 0.01, 0.01, 0.3],
        0.0,
        &z,
        10,
    );
    let s = layer_senses(&rec).expect("layers");
    assert_eq!((s.bottom, s.bottom_pos, s.bottom_neg), (3, 1, 1));
    assert_eq!((s.upper, s.upper_persistent), (3, 2));
    assert!((s.bottom_fraction() - 2.0 / 3.0).abs() < 1e-12);
    // the panel-c check on two such runs: mixed in both
    let res = vec![
        result("tr_g125", 1, (0.0, 1e-6), Some(rec.clone())),
        result("tr_g125", 2, (0.0, 1e-6), Some(rec)),
    ];
    let c = bottom_both_senses(&res, "tr_g125");
    assert_eq!(c.verdict, Verdict::Reproduced, "{c:?}");
    assert_eq!(c.value, 1.0);
}

#[test]
fn a_walled_ordered_layout_keeps_every_site_inside_the_walls() {
    let cfg = SweepConfig {
        scenes: scenes_dir(),
        ..SweepConfig::default()
    };
    let base = cfg.scene("quasi2d_ordered_tr").expect("scene");
    let walled = hard_x_walls(&base).expect("walls");
    assert!(!walled.domain.periodic[0]);
    let r = 2e-3;
    assert!(
        (walled.domain.hi[0] - walled.domain.lo[0] - (base.domain.hi[0] - base.domain.lo[0] + r))
            .abs()
            < 1e-12
    );
    let valid = walled.validate("tr_walls").expect("a valid walled scene");
    let plain = base.validate("tr").expect("valid");
    let state = |v: &granular_drift::scene::ValidScene| v.lattice().expect("lattice").state(8000.0);
    let (a, b) = (state(&valid), state(&plain));
    assert_eq!(a.len(), b.len(), "every site kept");
    let (lo, hi) = (walled.domain.lo[0], walled.domain.hi[0]);
    for k in 0..a.len() {
        let x = a.pos[k][0];
        assert!(
            x - r >= lo - 1e-12 && x + r <= hi + 1e-12,
            "grain {k} at {x}"
        );
        // the same layout, shifted by one radius
        assert!((x - b.pos[k][0] - r).abs() < 1e-12);
    }
    // the walls are refused without the x walls or with the mirror
    let mut no_walls = walled.clone();
    no_walls.walls.retain(|w| !w.normal.ends_with('x'));
    let e = no_walls.validate("t").expect_err("no x walls").to_string();
    assert!(e.contains("x_walls"), "{e}");
    let mut short = walled.clone();
    short.domain.hi[0] -= r;
    short
        .walls
        .iter_mut()
        .filter(|w| w.normal == "-x")
        .for_each(|w| w.position -= r);
    let e = short.validate("t").expect_err("too short").to_string();
    assert!(e.contains("extent"), "{e}");
    let mut periodic = walled.clone();
    periodic.domain.periodic[0] = true;
    periodic.walls.retain(|w| !w.normal.ends_with('x'));
    let e = periodic.validate("t").expect_err("periodic").to_string();
    assert!(
        e.contains("domain.periodic[0]") && e.contains("x_walls"),
        "{e}"
    );
}

#[test]
fn tiny_claim_run_snapshot() {
    let t = TempDir::new("rotations-claim");
    let cfg = tiny_config(&t, scenes_dir(), 0.1, 0.05, 2);
    let started = std::time::Instant::now();
    let v = rot::claim_rotations(&cfg, started).expect("claim");
    assert!(v.is_some());
    let summary = read_summary(
        &t.join("report/claim_rotations"),
        &[
            "README.md",
            "runs.csv",
            "theta_panels.png",
            "theta_bottom_tr_tl.png",
            "rolling_ratio.png",
            "rates.png",
            "theta_bottom_c_d.png",
        ],
    );
    assert_eq!(summary["runs"], 10);
    let checks = summary_checks(&summary);
    assert_eq!(checks.len(), 13);
    // the stored runs: angles in every one, the structure probe in the ordered ones only
    let mut runs: Vec<RunResult> = Vec::new();
    for e in std::fs::read_dir(t.join("runs/rotations")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "json") {
            // a sealed file: the result is its "content"
            let v: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
            runs.push(serde_json::from_value(v["content"].clone()).expect("a run result"));
        }
    }
    runs.sort_by(|a, b| a.label.cmp(&b.label));
    assert_eq!(runs.len(), 10);
    for r in &runs {
        let rec = r.rotations.as_ref().expect("angles");
        assert_eq!(rec.blocks(), 2);
        assert_eq!(r.structure.is_some(), !r.label.starts_with("random"));
    }
    let snap = serde_json::json!({
        "runs": runs.iter().map(|r| {
            let rec = r.rotations.as_ref().unwrap();
            let rates = rates_y(rec);
            serde_json::json!({
                "label": r.label, "gamma": r.gamma, "grains": r.grains,
                "vx_mean": r6(r.vx_mean),
                "persistent_fraction": r6(persistent_fraction(&rates)),
                "rate_y_grain1": r6(rates[0].0),
                "theta_end_grain1": rec.theta_blocks.last().unwrap()[0].map(r6),
                "bottom_grains": bottom_layer(rec).map(|b| b.grains.len()),
            })
        }).collect::<Vec<_>>(),
        "checks": checks_snapshot(checks),
    });
    insta::assert_json_snapshot!("tiny_rotations_claim", snap);
    // --gammas is refused with the reason
    let e = rot::claim_rotations(
        &SweepConfig {
            gammas: Some(vec![1.0]),
            ..cfg.clone()
        },
        started,
    )
    .expect_err("--gammas")
    .to_string();
    assert!(e.starts_with("--gammas"), "{e}");
    // the quick default writes report/quick/claim_rotations
    assert_eq!(
        SweepConfig::default().report_dir("claim_rotations"),
        std::path::Path::new("report/quick/claim_rotations")
    );
}
