//! `claim_contacts` (`src/study/claims/contacts.rs`): smoothing, changes, the co-variation
//! against its time-shifted surrogate on synthetic series (every verdict reachable), the
//! contact recorder leaving the motion unchanged, and a tiny real run of the claim (snapshot).

mod common;

use common::TempDir;
use granular_drift::build::{build, BuildOptions};
use granular_drift::observe::contacts::ContactRecorder;
use granular_drift::observe::drift::CmDrift;
use granular_drift::observe::{self, Observer};
use granular_drift::scene::{ParticlesSpec, PouredSpec, Scene};
use granular_drift::study::claims::contacts::{self as con, *};
use granular_drift::study::claims::harness::SweepConfig;
use granular_drift::study::claims::rules::{analyse, changes, decide_covariation, running_mean};
use granular_drift::verdict::Verdict;
use std::path::{Path, PathBuf};

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/scenes")
}

#[test]
fn running_mean_and_changes() {
    let x: Vec<f64> = (0..10).map(|i| i as f64).collect();
    assert_eq!(
        running_mean(&x, 3),
        vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]
    );
    assert!(running_mean(&x, 11).is_empty());
    assert_eq!(changes(&x, 4), vec![4.0, 4.0]);
}

/// A deterministic pseudo-random sequence in [-0.5, 0.5).
fn noise(seed: u64, n: usize) -> Vec<f64> {
    let mut s = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (0..n)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        })
        .collect()
}

/// Piecewise-constant levels switching at random times: `(level series, switch times)`.
fn steps(seed: u64, n: usize, every: usize) -> Vec<f64> {
    let r = noise(seed, n / every + 1);
    (0..n).map(|i| r[i / every]).collect()
}

#[test]
fn series_that_jump_together_covary_beyond_the_surrogate() {
    // dt = 0.01 s: smoothing 50 samples, lag 50, shifts of 100; 40 s of data
    let n = 4000;
    let dt = 0.01;
    let mut together = Vec::new();
    let mut apart = Vec::new();
    for seed in 0..6 {
        // the same switching times (levels of random size), plus small independent noise
        let lv = steps(seed, n, 150);
        let jumps: Vec<f64> = lv.iter().map(|x| 30.0 + 0.3 * x).collect();
        let v: Vec<f64> = lv
            .iter()
            .zip(noise(seed + 100, n))
            .map(|(l, e)| 1e-3 * l + 1e-5 * e)
            .collect();
        let a = analyse(&jumps, &v, dt);
        assert!(a.surrogates >= 30, "{a:?}");
        together.push((a.excess, a.surrogate_sd));
        // independent switching
        let v2: Vec<f64> = steps(seed + 1000, n, 170)
            .iter()
            .map(|l| 1e-3 * l)
            .collect();
        let b = analyse(&jumps, &v2, dt);
        apart.push((b.excess, b.surrogate_sd));
    }
    let (v, e, _) = decide_covariation(&together);
    assert_eq!(v, Verdict::Reproduced, "e = {e}, {together:?}");
    let (v, e, se) = decide_covariation(&apart);
    assert_ne!(v, Verdict::Reproduced, "e = {e} +- {se}");
}

#[test]
fn covariation_verdicts_reach_every_value() {
    use Verdict::*;
    assert_eq!(
        decide_covariation(&[(0.5, 0.05), (0.6, 0.05)]).0,
        Reproduced
    );
    assert_eq!(
        decide_covariation(&[(0.0, 0.01), (0.01, 0.01)]).0,
        NotReproduced
    );
    assert_eq!(decide_covariation(&[(0.2, 0.3)]).0, Inconclusive);
    assert_eq!(decide_covariation(&[]).0, Inconclusive);
    assert_eq!(decide_small(&[0.005, 0.002, 0.02]), (Reproduced, 0.005));
    assert_eq!(decide_small(&[0.05, 0.02]).0, NotReproduced);
    assert_eq!(decide_small(&[f64::NAN]).0, Inconclusive);
}

#[test]
fn the_contact_recorder_leaves_the_motion_unchanged() {
    let p = scenes_dir().join("quasi2d_random.toml");
    let mut s = Scene::from_file(&p).expect("scene");
    if let ParticlesSpec::Poured(PouredSpec { settle_time, .. }) = &mut s.particles {
        *settle_time = 0.3;
    }
    let mut a = build(&s, "plain", &BuildOptions::default()).expect("build");
    let mut b = build(&s, "recorded", &BuildOptions::default()).expect("build");
    let mut cm_a = CmDrift::start(&a, 100, 10);
    let mut cm_b = CmDrift::start(&b, 100, 10);
    let mut rec = ContactRecorder::start(&b, 100, 1.5e-4);
    observe::drive(&mut a, 5000, &mut [&mut cm_a]).expect("run");
    {
        let mut obs: Vec<&mut dyn Observer> = vec![&mut cm_b, &mut rec];
        observe::drive(&mut b, 5000, &mut obs).expect("run");
    }
    assert_eq!(a.state.digest(), b.state.digest());
    let r = rec.finish();
    assert_eq!(r.z.len(), 50);
    // a settled quasi-2D packing: every grain touches a few others
    assert!(r.z.iter().all(|z| *z > 2.0 && *z < 6.0), "{:?}", r.z);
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
    let t = TempDir::new("contacts-claim");
    let cfg = SweepConfig {
        seeds: Some(1),
        time: Some(4.0),
        block: Some(1.0),
        transient: Some(0.0),
        threads: 2,
        runs_dir: t.join("runs"),
        report: Some(t.join("report")),
        scenes: scenes_dir(),
        progress: false,
        ..SweepConfig::default()
    };
    let v = con::claim_contacts(&cfg, std::time::Instant::now()).expect("claim");
    assert!(v.is_some());
    let dir = t.join("report/claim_contacts");
    for f in ["summary.json", "README.md", "runs.csv", "fig3ab.png"] {
        assert!(dir.join(f).exists(), "{f}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["runs"], 2);
    let checks = summary["metrics"]["checks"].as_array().expect("checks");
    assert_eq!(checks.len(), 4);
    let snap = serde_json::json!({
        "checks": checks.iter().map(|c| serde_json::json!({"name": c["name"], "verdict": c["verdict"],
            "value": c["value"].as_f64().map(r6)})).collect::<Vec<_>>(),
    });
    insta::assert_json_snapshot!("tiny_contacts_claim", snap);
}
