//! Verdict logic of claim_ratchet on synthetic inputs, and an insta snapshot of a small sweep.

use granular_drift::ratchet::claims::{evaluate, Criteria};
use granular_drift::ratchet::sweep::{run_sweep, SweepSpec};
use granular_drift::ratchet::{IntegratorKind, ModelParams, PointResult, RunParams};
use granular_drift::verdict::Verdict;

/// A synthetic drift curve: zero below A = 12, then sign changes at A = 20 and A = 30.
fn g(a: f64) -> f64 {
    if a < 12.0 {
        0.0
    } else if a < 20.0 {
        0.1
    } else if a < 30.0 {
        -0.1
    } else {
        0.1
    }
}

fn synthetic(noise_scale: f64, eps_zero_drift: f64) -> Vec<PointResult> {
    let mut rows = Vec::new();
    for &fs in &[1.0, 0.0, 1000.0] {
        for &d in &[0.0, 1e-3] {
            for &e in &[-0.5f64, 0.0, 0.5] {
                for i in 0..=40 {
                    let a = i as f64;
                    let mut v = if fs == 1.0 { e.signum() * g(a) } else { 0.0 };
                    if e == 0.0 {
                        v = eps_zero_drift;
                    }
                    let snr = if d > 0.0 { v * noise_scale } else { v };
                    rows.push(PointResult {
                        epsilon: e,
                        a_x: a,
                        noise_d: d,
                        f_star: fs,
                        drift: v,
                        drift_stderr: 1e-4,
                        snr,
                        slips: if fs == 1000.0 { 0.0 } else { 10.0 },
                        realizations: 1,
                    });
                }
            }
        }
    }
    rows
}

fn verdict_of(rows: &[PointResult], name: &str) -> Verdict {
    let checks = evaluate(&Criteria::default(), &ModelParams::default(), rows);
    checks.iter().find(|c| c.name == name).expect(name).verdict
}

#[test]
fn all_reproduced_on_ideal_data() {
    let rows = synthetic(1.0, 0.0);
    let checks = evaluate(&Criteria::default(), &ModelParams::default(), &rows);
    for c in &checks {
        assert_eq!(
            c.verdict,
            Verdict::Reproduced,
            "{}: {:?}",
            c.name,
            c.details
        );
    }
    assert_eq!(
        Verdict::combine(checks.iter().map(|c| c.verdict)),
        Verdict::Reproduced
    );
}

#[test]
fn each_statement_can_fail() {
    // eps = 0 drifting everywhere.
    assert_eq!(
        verdict_of(&synthetic(1.0, 0.5), "eps_zero_no_drift"),
        Verdict::NotReproduced
    );
    // Noisy SNR curve 3x the deterministic one: distance 2 > 0.5.
    assert_eq!(
        verdict_of(&synthetic(3.0, 0.0), "noise_close_to_deterministic"),
        Verdict::NotReproduced
    );
    // Drift below the threshold.
    let mut rows = synthetic(1.0, 0.0);
    for r in rows.iter_mut().filter(|r| r.f_star == 1.0 && r.a_x < 8.0) {
        r.drift = 0.2 * r.epsilon.signum();
    }
    assert_eq!(
        verdict_of(&rows, "threshold_no_drift_below"),
        Verdict::NotReproduced
    );
    // No reflection: the eps < 0 curve has the same sign as eps > 0.
    let mut rows = synthetic(1.0, 0.0);
    for r in rows.iter_mut().filter(|r| r.epsilon < 0.0) {
        r.drift = -r.drift;
    }
    assert_eq!(
        verdict_of(&rows, "reflection_eps_minus_eps"),
        Verdict::NotReproduced
    );
    // A single-signed curve: no sign change.
    let mut rows = synthetic(1.0, 0.0);
    for r in rows.iter_mut() {
        r.drift = r.drift.abs() * r.epsilon.signum();
    }
    assert_eq!(verdict_of(&rows, "sign_changes"), Verdict::NotReproduced);
    // Slips while F* >> A_x.
    let mut rows = synthetic(1.0, 0.0);
    for r in rows.iter_mut().filter(|r| r.f_star == 1000.0) {
        r.slips = 3.0;
    }
    assert_eq!(
        verdict_of(&rows, "fstar_large_traps"),
        Verdict::NotReproduced
    );
    // F* = 0 drifting.
    let mut rows = synthetic(1.0, 0.0);
    for r in rows.iter_mut().filter(|r| r.f_star == 0.0) {
        r.drift = 0.3;
    }
    assert_eq!(
        verdict_of(&rows, "fstar_zero_no_drift"),
        Verdict::NotReproduced
    );
}

#[test]
fn inconclusive_between_thresholds() {
    // SNR distance 0.35: between 0.25 and 0.5.
    assert_eq!(
        verdict_of(&synthetic(1.35, 0.0), "noise_close_to_deterministic"),
        Verdict::Inconclusive
    );
    // eps = 0 drifting at 10 % of its points: pass fraction 0.9, between 0.8 and 0.95.
    let mut rows = synthetic(1.0, 0.0);
    for (k, r) in rows.iter_mut().filter(|r| r.epsilon == 0.0).enumerate() {
        if k % 10 == 0 {
            r.drift = 0.05;
        }
    }
    assert_eq!(
        verdict_of(&rows, "eps_zero_no_drift"),
        Verdict::Inconclusive
    );
}

fn round(v: f64) -> f64 {
    if v == 0.0 {
        0.0
    } else {
        let p = 10f64.powi(7 - v.abs().log10().ceil() as i32);
        (v * p).round() / p
    }
}

#[test]
fn small_sweep_snapshot() {
    let r = RunParams {
        t_total: 20.0,
        t_transient: 10.0,
        block_seconds: 2.0,
        realizations: 2,
        integrator: IntegratorKind::Auto,
        ..RunParams::default()
    };
    let spec = SweepSpec {
        epsilons: vec![-0.5, 0.0, 0.5],
        a_values: vec![5.0, 15.0, 25.0],
        noise_ds: vec![0.0, 1e-3],
        f_stars: vec![1.0],
    };
    let rows = run_sweep(&ModelParams::default(), &r, &spec, || {});
    let table: Vec<_> = rows
        .iter()
        .map(|p| {
            serde_json::json!({
                "eps": p.epsilon, "a_x": p.a_x, "d": p.noise_d,
                "drift": round(p.drift), "snr": round(p.snr), "slips": p.slips,
            })
        })
        .collect();
    insta::assert_json_snapshot!("ratchet_small_sweep", table);
}
