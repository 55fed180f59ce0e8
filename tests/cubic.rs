//! `claim_cubic` (`src/study/claims/cubic.rs`): the drift rule on synthetic data (every verdict
//! reachable), block means, and a tiny real run of the claim on the 2600-grain cell (shortened
//! settling; snapshot).

mod common;

use common::TempDir;
use granular_drift::observe::contacts::ContactRecord;
use granular_drift::study::claims::cubic::{self, *};
use granular_drift::study::claims::harness::SweepConfig;
use granular_drift::verdict::Verdict;
use std::path::Path;

#[test]
fn drift_verdicts_reach_every_value() {
    use Verdict::*;
    assert_eq!(decide_drift(&[20.0, 1.0]), (Reproduced, 0.5));
    assert_eq!(decide_drift(&[20.0, 1.0, 2.0]).0, Inconclusive);
    assert_eq!(decide_drift(&[1.0, 2.0]).0, NotReproduced);
    assert_eq!(decide_drift(&[]).0, Inconclusive);
    assert!((DRIFT_CHI2 - (-2.0 * 0.0027f64.ln())).abs() < 1e-3);
}

#[test]
fn block_means_and_the_xy_drift_of_a_record() {
    let (m, se) = block_mean(&[1.0, 3.0, 2.0, 2.0, 5.0], 2);
    assert_eq!((m, se), (2.0, 0.0));
    assert!(block_mean(&[1.0, 2.0], 2).1.is_nan());
    // V_x alternates around 1 mm/s, V_y around 0: drifts along x
    let n = 400;
    let rec = ContactRecord {
        interval: 0.01,
        delta: 1e-4,
        z: vec![4.0; n],
        vx: (0..n)
            .map(|i| 1e-3 + if (i / 100) % 2 == 0 { 1e-5 } else { -1e-5 })
            .collect(),
        vy: (0..n)
            .map(|i| if (i / 100) % 2 == 0 { 1e-5 } else { -1e-5 })
            .collect(),
    };
    let d = drift_xy(&rec, 1.0);
    assert!((d[0] - 1e-3).abs() < 1e-9, "{d:?}");
    assert!(d[4] > DRIFT_CHI2, "{d:?}");
}

#[test]
fn the_orientation_is_unwrapped_and_follows_z_when_they_change_together() {
    // a velocity turning at 1 rad/s for 20 s: the orientation grows past pi without jumps
    let (dt, n) = (0.01, 2000);
    let vx: Vec<f64> = (0..n).map(|i| (i as f64 * dt).cos()).collect();
    let vy: Vec<f64> = (0..n).map(|i| (i as f64 * dt).sin()).collect();
    let th = orientation(&vx, &vy, 1);
    assert_eq!(th.len(), n);
    assert!(
        (th[n - 1] - (n - 1) as f64 * dt).abs() < 1e-9,
        "{}",
        th[n - 1]
    );
    assert!(th.windows(2).all(|w| (w[1] - w[0]).abs() < 0.02));
    assert_eq!(orientation(&vx, &vy, 5).len(), n - 4);
    // Z steps at random instants, the drift turns by 1 rad at each of them: co-variation; the
    // same turns at other instants: none
    let mut rng = 12345u64;
    let mut next = || {
        rng = rng
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (rng >> 33) as f64 / (1u64 << 31) as f64
    };
    let (dt, n) = (0.01, 60_000);
    let jumps: Vec<bool> = (0..n).map(|_| next() < 0.002).collect();
    let other: Vec<bool> = (0..n).map(|_| next() < 0.002).collect();
    let mut record = |turns: &[bool]| {
        let (mut z, mut a) = (4.0f64, 0.0f64);
        let (mut zs, mut xs, mut ys) = (Vec::new(), Vec::new(), Vec::new());
        for i in 0..n {
            if jumps[i] {
                z += if next() < 0.5 { 0.05 } else { -0.05 };
            }
            if turns[i] {
                a += 1.0;
            }
            zs.push(z as f32);
            xs.push((1e-3 * a.cos()) as f32);
            ys.push((1e-3 * a.sin()) as f32);
        }
        ContactRecord {
            interval: dt,
            delta: 1e-4,
            z: zs,
            vx: xs,
            vy: ys,
        }
    };
    let with = orientation_covariation(&record(&jumps));
    let without = orientation_covariation(&record(&other));
    assert!(with.excess > 5.0 * with.surrogate_sd, "{with:?}");
    assert!(
        without.excess.abs() < 3.0 * without.surrogate_sd,
        "{without:?}"
    );
}

fn r6(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let e = 10f64.powi(5 - x.abs().log10().floor() as i32);
    (x * e).round() / e
}

#[test]
fn tiny_claim_run_snapshot() {
    let t = TempDir::new("cubic-claim");
    // the cell with a short settling, in a scenes directory of its own
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/scenes/cubic3d.toml");
    let text = std::fs::read_to_string(src).expect("scene");
    assert!(text.contains("settle_time = 0.5"));
    std::fs::create_dir_all(t.join("scenes")).unwrap();
    std::fs::write(
        t.join("scenes/cubic3d.toml"),
        text.replace("settle_time = 0.5", "settle_time = 0.05"),
    )
    .unwrap();
    let cfg = SweepConfig {
        seeds: Some(1),
        time: Some(0.1),
        block: Some(0.05),
        transient: Some(0.0),
        threads: 1,
        runs_dir: t.join("runs"),
        report: Some(t.join("report")),
        scenes: t.join("scenes"),
        progress: false,
        ..SweepConfig::default()
    };
    let v = cubic::claim_cubic(&cfg, std::time::Instant::now()).expect("claim");
    assert!(v.is_some());
    let dir = t.join("report/claim_cubic");
    for f in [
        "summary.json",
        "README.md",
        "runs.csv",
        "theta_xy.png",
        "fig3c.png",
    ] {
        assert!(dir.join(f).exists(), "{f}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["runs"], 1);
    let checks = summary["metrics"]["checks"].as_array().expect("checks");
    let snap = serde_json::json!({
        "checks": checks.iter().map(|c| serde_json::json!({"name": c["name"], "verdict": c["verdict"],
            "value": c["value"].as_f64().map(r6)})).collect::<Vec<_>>(),
        "drift": checks[0]["details"]["per_run"][0]["chi2"].as_f64().map(r6),
    });
    insta::assert_json_snapshot!("tiny_cubic_claim", snap);
    let e = cubic::claim_cubic(
        &SweepConfig {
            gammas: Some(vec![1.0]),
            ..cfg.clone()
        },
        std::time::Instant::now(),
    )
    .expect_err("--gammas")
    .to_string();
    assert!(e.starts_with("--gammas"), "{e}");
}
