//! Ratchet model: exact symmetry, analytic checks, convergence, determinism, parameter errors.

use granular_drift::ratchet::observe::run_stats;
use granular_drift::ratchet::sweep::{run_sweep, SweepSpec};
use granular_drift::ratchet::{
    run_euler, run_euler_events, run_exact, IntegratorKind, Model, ModelParams, ParamError,
    ParamFile, RunOutput, RunParams,
};

fn model(eps: f64, a: f64) -> Model {
    Model::new(ModelParams {
        epsilon: eps,
        a_x: a,
        ..ModelParams::default()
    })
}

fn run(t_total: f64, dt: f64, sample_dt: f64) -> RunParams {
    let r = RunParams {
        t_total,
        t_transient: 0.0,
        dt,
        exact_check_dt: 0.025,
        sample_dt,
        block_seconds: t_total,
        realizations: 1,
        ..RunParams::default()
    };
    r.validate("test", 2.0).expect("valid test run");
    r
}

/// `b` is the exact negative of `a`: `b == -a` as IEEE values (signed zeros compare equal),
/// and bit-identical wherever the value is non-zero.
fn assert_mirror(a: &RunOutput, b: &RunOutput, what: &str) {
    assert_eq!(a.x.len(), b.x.len());
    for (j, ((xa, xb), (ua, ub))) in a.x.iter().zip(&b.x).zip(a.xu.iter().zip(&b.xu)).enumerate() {
        for (p, q, name) in [(xa, xb, "x"), (ua, ub, "x_u")] {
            assert!(
                *q == -*p && (*p == 0.0 || (-*p).to_bits() == q.to_bits()),
                "{what}: {name} sample {j}: {p:e} vs {q:e}"
            );
        }
    }
    assert_eq!(a.slips_total, b.slips_total, "{what}: slip counts");
}

#[test]
fn mirror_symmetry_is_exact_bit_for_bit() {
    // (eps, A) -> (-eps, -A) maps the trajectory to its negative, exactly, with D = 0.
    let r = run(20.0, 1e-4, 0.025);
    for &(eps, a) in &[(0.5, 20.0), (0.3, 15.0), (-0.5, 38.0)] {
        let (m, mm) = (model(eps, a), model(-eps, -a));
        let e1 = run_euler(&m, &r, 0);
        assert!(e1.slips_total > 0, "the test must exercise slips");
        assert_mirror(&e1, &run_euler(&mm, &r, 0), "euler");
        assert_mirror(
            &run_euler_events(&m, &r, 0),
            &run_euler_events(&mm, &r, 0),
            "events",
        );
        assert_mirror(&run_exact(&m, &r), &run_exact(&mm, &r), "exact");
    }
}

#[test]
fn stuck_phase_matches_closed_form() {
    // eps = 0 (K = k), F* = 1000: never slips, x_u = 0, and
    // x(t) = A/(c^2+w^2) [c cos wt + w sin wt - c e^{-ct}], c = k/gamma.
    let m = Model::new(ModelParams {
        epsilon: 0.0,
        a_x: 7.0,
        f_star: 1000.0,
        ..ModelParams::default()
    });
    let r = run(5.0, 1e-5, 0.005);
    let c = m.p.k / m.p.gamma;
    let w = m.omega;
    let a = m.p.a_x;
    let exact =
        |t: f64| a / (c * c + w * w) * (c * (w * t).cos() + w * (w * t).sin() - c * (-c * t).exp());
    for (name, out, tol) in [
        // The closed form itself: only rounding.
        ("exact", run_exact(&m, &r), 1e-12),
        // Exponential Euler with exact forcing integral: O(dt) from freezing the forcing.
        ("events", run_euler_events(&m, &r, 0), 1e-4),
        // Euler: O(dt) with the forcing at the left end, A dt / 2 ~ 4e-5.
        ("euler", run_euler(&m, &r, 0), 1e-4),
    ] {
        assert_eq!(out.slips_total, 0, "{name}");
        let mut worst = 0.0f64;
        for (j, (x, xu)) in out.x.iter().zip(&out.xu).enumerate() {
            assert_eq!(*xu, 0.0, "{name}: x_u moved while stuck");
            worst = worst.max((x - exact(j as f64 * r.sample_dt)).abs());
        }
        assert!(
            worst < tol,
            "{name}: max |x - closed form| = {worst:e} >= {tol:e}"
        );
    }
}

#[test]
fn exact_solution_agrees_with_fine_integrators() {
    // A drifting, slipping case. The exact scheme must not depend on its bracketing grid, and
    // the time-stepping schemes must converge to it: exponential Euler with located switches
    // at least quadratically between dt = 1e-3 and 1e-4 in the final x_u, Euler at least
    // linearly-ish (error ratio > 3 for a tenfold smaller dt).
    let m = model(0.5, 15.0);
    let r = run(10.0, 1e-4, 0.025);
    let ex = run_exact(&m, &r);
    let ex2 = run_exact(
        &m,
        &RunParams {
            exact_check_dt: 0.002,
            ..r
        },
    );
    assert!(ex.slips_total >= 10);
    let last = |o: &RunOutput| o.xu[o.xu.len() - 1];
    assert!(
        (last(&ex) - last(&ex2)).abs() < 1e-10,
        "exact depends on its check grid"
    );
    let err = |o: &RunOutput| (last(o) - last(&ex)).abs();
    let ev = |dt: f64| err(&run_euler_events(&m, &run(10.0, dt, 0.025), 0));
    let (e3, e4) = (ev(1e-3), ev(1e-4));
    assert!(e4 < 1e-4, "events at dt = 1e-4: error {e4:e}");
    assert!(
        e4 < e3 / 20.0 || e4 < 1e-9,
        "events convergence: {e3:e} -> {e4:e}"
    );
    let eu = |dt: f64| err(&run_euler(&m, &run(10.0, dt, 0.025), 0));
    let (u5, u6) = (eu(1e-5), eu(1e-6));
    assert!(u6 < u5 / 3.0, "euler convergence: {u5:e} -> {u6:e}");
    assert!(u6 < 1e-2, "euler at dt = 1e-6: error {u6:e}");
}

#[test]
fn fstar_zero_and_large_limits() {
    let r = RunParams {
        t_transient: 5.0,
        ..run(25.0, 1e-4, 0.025)
    };
    // F* = 1000: trapped, x_u never moves.
    let m = Model::new(ModelParams {
        f_star: 1000.0,
        ..ModelParams::default()
    });
    let o = run_exact(&m, &r);
    assert!(o.xu.iter().all(|&u| u == 0.0));
    // F* = 0: always slipping, the drift vanishes (bounded dx, whole periods).
    let m0 = Model::new(ModelParams {
        f_star: 0.0,
        ..ModelParams::default()
    });
    for o in [
        run_exact(&m0, &r),
        run_euler_events(&m0, &r, 0),
        run_euler(&m0, &r, 0),
    ] {
        let s = run_stats(&o, &r);
        assert!(s.drift.abs() < 1e-6, "F* = 0 drift {}", s.drift);
        assert!(o.xu.iter().any(|&u| u != 0.0), "x_u must move when F* = 0");
    }
}

#[test]
fn sweep_is_identical_on_one_and_two_threads() {
    let base = ModelParams::default();
    let r = RunParams {
        t_total: 10.0,
        t_transient: 5.0,
        block_seconds: 1.0,
        realizations: 3,
        integrator: IntegratorKind::Auto,
        ..RunParams::default()
    };
    let spec = SweepSpec {
        epsilons: vec![0.5],
        a_values: vec![14.0, 20.0],
        noise_ds: vec![0.0, 1e-3],
        f_stars: vec![1.0],
    };
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| run_sweep(&base, &r, &spec, || {}));
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap()
        .install(|| run_sweep(&base, &r, &spec, || {}));
    assert_eq!(one, two);
    // Different realizations of the noise differ (the streams are independent).
    let m = Model::new(ModelParams {
        noise_d: 1e-3,
        ..base
    });
    assert_ne!(run_euler_events(&m, &r, 0).x, run_euler_events(&m, &r, 1).x);
}

#[test]
fn parameter_errors_name_file_field_value_and_range() {
    let e =
        ParamFile::from_toml_str("[model]\nepsilon = 0.5\nbogus = 1\n", "scene.toml").unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("scene.toml") && msg.contains("bogus"), "{msg}");

    let f = ParamFile::from_toml_str("[model]\nepsilon = 1.5\n", "scene.toml").unwrap();
    let e = f.validate("scene.toml").unwrap_err();
    assert_eq!(
        e,
        ParamError::OutOfRange {
            origin: "scene.toml".into(),
            field: "model.epsilon".into(),
            value: "1.5".into(),
            allowed: "-1 < epsilon < 1".into()
        }
    );
    let f = ParamFile::from_toml_str("[model]\nm = 1.2\n", "s.toml").unwrap();
    assert!(f
        .validate("s.toml")
        .unwrap_err()
        .to_string()
        .contains("model.m"));
    let f = ParamFile::from_toml_str("[run]\nt_total = 200.2\n", "s.toml").unwrap();
    let msg = f.validate("s.toml").unwrap_err().to_string();
    assert!(
        msg.contains("run.t_total") && msg.contains("200.2") && msg.contains("periods"),
        "{msg}"
    );
    // The shipped example file parses and validates.
    let text = std::fs::read_to_string("experiments/scenes/ratchet_default.toml").unwrap();
    let cf: granular_drift::ratchet::sweep::ClaimFile = toml::from_str(&text).unwrap();
    cf.model.validate("ratchet_default.toml").unwrap();
    cf.run.validate("ratchet_default.toml", cf.model.f).unwrap();
    assert!(
        cf.sweep
            .to_spec("ratchet_default.toml")
            .unwrap()
            .a_values
            .len()
            >= 81
    );
}

/// The bits of the Euler-Maruyama integrator with noise, pinned: a regression digest (blake3
/// of every sample of x and x_u as IEEE bits, and the slip counts) of two realizations. Any
/// change to the arithmetic or to the order of the Gaussian draws shows up here; a change
/// that is meant to alter the bits must say so and update the snapshot.
#[test]
fn euler_with_noise_bits_are_pinned() {
    let m = Model::new(ModelParams {
        noise_d: 0.05,
        ..model(0.5, 20.0).p
    });
    let r = run(5.0, 1e-4, 0.025);
    let mut lines = Vec::new();
    for realization in 0..2 {
        let out = run_euler(&m, &r, realization);
        assert!(out.slips_total > 0, "the pinned run must slip");
        let mut h = blake3::Hasher::new();
        for v in out.x.iter().chain(&out.xu) {
            h.update(&v.to_bits().to_le_bytes());
        }
        lines.push(format!(
            "realization {realization}: samples {} slips {}/{} x_end {:e} digest {}",
            out.x.len(),
            out.slips_total,
            out.slips_measured,
            out.x[out.x.len() - 1],
            h.finalize().to_hex()
        ));
    }
    insta::assert_snapshot!("euler_with_noise_bits", lines.join("\n"));
}
