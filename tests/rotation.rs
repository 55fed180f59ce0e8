//! The rotation probe (`src/observe/rotation.rs`): it integrates `theta = integral omega dt`
//! every step, measures what it says (a free spinner, a grain that rolls), and leaves the
//! motion bit for bit unchanged; a claim run without it carries none.

use granular_drift::build::{build, BuildOptions};
use granular_drift::observe::drift::CmDrift;
use granular_drift::observe::rotation::{RotationOptions, RotationTracker};
use granular_drift::observe::{self, Observer};
use granular_drift::scene::{GrainSpec, ListSpec, MotionSpec, ParticlesSpec, PouredSpec, Scene};
use granular_drift::study::claims::run::{DemRun, Probes, Timing};
use std::path::Path;

fn scene(name: &str) -> Scene {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("experiments/scenes")
        .join(format!("{name}.toml"));
    let mut s = Scene::from_file(&p).expect("scene");
    if let ParticlesSpec::Poured(PouredSpec { settle_time, .. }) = &mut s.particles {
        *settle_time = 0.3;
    }
    s
}

fn one_grain(pos: [f64; 3], vel: [f64; 3], omega: [f64; 3], gravity: bool) -> Scene {
    let mut s = scene("quasi2d_random");
    s.particles = ParticlesSpec::List(ListSpec {
        grains: vec![GrainSpec {
            radius: 2e-3,
            pos,
            vel,
            omega,
        }],
    });
    for w in &mut s.walls {
        w.motion = MotionSpec::Static;
    }
    if !gravity {
        s.run.gravity = [0.0; 3];
    }
    s
}

#[test]
fn a_free_spinner_turns_by_omega_t() {
    // no contact, no gravity: omega is constant and theta = omega t to rounding
    let s = one_grain([0.016, 0.0025, 0.025], [0.0; 3], [3.0, -7.0, 11.0], false);
    let mut sim = build(&s, "spinner", &BuildOptions::default()).expect("build");
    let mut rot = RotationTracker::start(&sim, 1000, Some(250));
    observe::drive(&mut sim, 5000, &mut [&mut rot]).expect("run");
    let t = 5000.0 * sim.dt;
    assert_eq!(rot.steps(), 5000);
    for (a, w) in [3.0, -7.0, 11.0].into_iter().enumerate() {
        let th = rot.theta()[0][a];
        assert!(
            (th - w * t).abs() <= 1e-12 * (w * t).abs(),
            "axis {a}: {th} vs {}",
            w * t
        );
    }
    let rec = rot.finish();
    assert_eq!(rec.blocks(), 5);
    assert_eq!(rec.trace_t.len(), 20);
    let r = rec.rate(0, 1);
    assert!((r.rate + 7.0).abs() < 1e-9, "{r:?}");
    assert!(r.se < 1e-9, "{r:?}");
}

#[test]
fn a_grain_that_rolls_on_the_floor_has_r_theta_y_equal_to_its_displacement() {
    // pushed along the static frictional floor, the grain slides, then rolls without sliding:
    // v_x = R omega_y (contact point at rest: v - R omega x z_hat = 0, x component
    // v_x - R omega_y), so R Delta theta_y / Delta x -> 1 and the sense is positive for +x
    let s = one_grain([0.01, 0.0025, 1.99e-3], [0.2, 0.0, 0.0], [0.0; 3], true);
    let mut sim = build(&s, "roller", &BuildOptions::default()).expect("build");
    sim.run(6000).expect("sliding phase");
    let mut rot = RotationTracker::start(&sim, 2000, None);
    observe::drive(&mut sim, 8000, &mut [&mut rot]).expect("run");
    let rec = rot.finish();
    let (w, v) = (rec.rate(0, 1), rec.vx(0));
    assert!(v.rate > 0.01, "the grain still moves: {v:?}");
    let ratio = 2e-3 * w.rate / v.rate;
    assert!((ratio - 1.0).abs() < 0.02, "R <omega_y> / <v_x> = {ratio}");
}

#[test]
fn the_probe_leaves_the_motion_bit_for_bit_unchanged() {
    let s = scene("quasi2d_random");
    let mut a = build(&s, "plain", &BuildOptions::default()).expect("build");
    let mut b = build(&s, "probed", &BuildOptions::default()).expect("build");
    let mut cm_a = CmDrift::start(&a, 100, 10);
    let mut cm_b = CmDrift::start(&b, 100, 10);
    let mut rot = RotationTracker::start(&b, 1000, Some(100));
    observe::drive(&mut a, 12_345, &mut [&mut cm_a]).expect("run");
    {
        let mut obs: Vec<&mut dyn Observer> = vec![&mut cm_b, &mut rot];
        observe::drive(&mut b, 12_345, &mut obs).expect("run");
    }
    assert_eq!(a.state.digest(), b.state.digest());
    assert_eq!(cm_a.finish(), cm_b.finish());
    // and the angles moved: the grains of a vibrated packing rotate
    assert!(rot.theta().iter().any(|t| t[1].abs() > 1e-4));
}

#[test]
fn a_claim_run_carries_angles_only_when_asked() {
    let s = scene("quasi2d_random");
    let t = Timing {
        transient: 0.02,
        measure: 0.1,
        block: 0.05,
        sample: 1.35e-3,
    };
    let plain = DemRun::new("random", &s, 0.7, 1, t, Probes::default()).expect("member");
    let probed = DemRun::new(
        "random",
        &s,
        0.7,
        1,
        t,
        Probes {
            rotations: Some(RotationOptions {
                trace_every: Some(0.01),
                trace_stride: None,
            }),
            ..Default::default()
        },
    )
    .expect("member");
    assert_ne!(plain.key(), probed.key(), "the probe is part of the key");
    let (ra, rb) = (
        plain.execute().expect("run"),
        probed.execute().expect("run"),
    );
    assert!(ra.rotations.is_none());
    let rec = rb.rotations.as_ref().expect("angles");
    assert_eq!(rec.blocks(), 2);
    assert_eq!(rec.grains(), 60);
    // 2 blocks of 37 samples of 100 steps (7400 steps), a trace sample every 741 steps
    assert_eq!(rec.trace_t.len(), 7400 / 741);
    assert_eq!(
        (ra.vx_mean, ra.vx_blocks.clone(), ra.vx_var),
        (rb.vx_mean, rb.vx_blocks.clone(), rb.vx_var)
    );
    // the stored form round-trips
    let back: granular_drift::study::claims::run::RunResult =
        serde_json::from_str(&serde_json::to_string(&rb).expect("json")).expect("parse");
    assert_eq!(back.rotations, rb.rotations);
    // a trace stride keeps grains 0, 7, 14, ... of the same angles, and is part of the key
    let strided = DemRun::new(
        "random",
        &s,
        0.7,
        1,
        t,
        Probes {
            rotations: Some(RotationOptions {
                trace_every: Some(0.01),
                trace_stride: Some(7),
            }),
            ..Default::default()
        },
    )
    .expect("member");
    assert_ne!(strided.key(), probed.key());
    let rc = strided.execute().expect("run");
    let sc = rc.rotations.as_ref().expect("angles");
    assert_eq!(sc.trace_stride, 7);
    assert_eq!(sc.theta_blocks, rec.theta_blocks);
    assert_eq!(sc.trace_t, rec.trace_t);
    for (a, b) in sc.trace_theta.iter().zip(&rec.trace_theta) {
        assert_eq!(a.len(), 60_usize.div_ceil(7));
        for (q, th) in a.iter().enumerate() {
            assert_eq!(*th, b[7 * q]);
        }
    }
    // one grain's series by its index: the same in both, absent where the stride skips it
    assert_eq!(sc.trace_of(14, 1), rec.trace_of(14, 1));
    assert_eq!(
        sc.trace_of(14, 1).expect("traced").len(),
        rec.trace_t.len() + 1
    );
    assert_eq!(sc.trace_of(3, 1), None);
    assert_eq!(sc.trace_of(63, 1), None, "past the last grain");
    let back: granular_drift::study::claims::run::RunResult =
        serde_json::from_str(&serde_json::to_string(&rc).expect("json")).expect("parse");
    assert_eq!(back.rotations, rc.rotations);
}
