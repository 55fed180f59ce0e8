//! Cross-check against LAMMPS (`lmp`, GRANULAR package). Non-chaotic cases: our engine and
//! LAMMPS start from the identical state (the generated deck) and must agree within 1e-10 m
//! over the whole horizon. The chaotic case (quasi2d_random at Gamma = 1.5, settled packing)
//! diverges through chaos amplifying rounding: our engine against itself with one grain moved by
//! one ulp must diverge at the same rate, agreement with LAMMPS must hold up to the horizon where
//! that self-divergence reaches 1e-10 m, and over 10 s the variance of Vx_cm and the mean kinetic
//! energy must agree within 10% or within their combined statistical error.
//! Without `lmp` the tests say so and pass, unless REQUIRE_LAMMPS=1.

mod common;

use common::TempDir;
use granular_drift::build::{build, build_valid, initial_state, BuildOptions};
use granular_drift::interop::crosscheck::{
    chaos_check, compare_stats, lammps_available, lammps_samples, our_samples, self_divergence,
    trajectory, CHAOS_THRESHOLD,
};
use granular_drift::scene::{load_scene, ListSpec, MotionSpec, Scene, ValidScene};
use std::path::Path;

/// Agreement required over the horizon, m (issue: non-chaotic cases agree within 1e-10 m).
const POSITION_BOUND: f64 = 1e-10;

fn have_lammps() -> bool {
    if lammps_available() {
        return true;
    }
    if std::env::var("REQUIRE_LAMMPS").as_deref() == Ok("1") {
        panic!("REQUIRE_LAMMPS=1 but `lmp` cannot be started (apt-get install lammps)");
    }
    eprintln!(
        "SKIPPED: `lmp` not found; install Debian's lammps package to run the LAMMPS cross-check"
    );
    false
}

fn work(name: &str) -> TempDir {
    TempDir::new(&format!("xc-{name}"))
}

const BASE: &str = concat!(
    r#"
[run]
dt = 1.35e-5
duration = { steps = 2000 }
seed = 1
gravity = [0.0, 0.0, -9.81]
[grains]
density = 8000.0
"#,
    grain_grain_toml!(),
    grain_plate_toml!(),
    r#"[domain]
lo = [0.0, 0.0, 0.0]
hi = [0.02, 0.02, 0.02]
periodic = [true, true, false]
"#,
);

fn check(scene: &Scene, steps: u64, name: &str) -> f64 {
    let scene = scene.validate(name).expect("valid scene");
    let st = initial_state(&scene, &BuildOptions::default()).expect("state");
    let r = trajectory(&scene, &st, steps, 10, &work(name)).expect("cross-check");
    eprintln!(
        "{name}: {} grains, {} steps: max |dx| = {:.3e} m, max |dv| = {:.3e} m/s, max |dw| = {:.3e} rad/s",
        r.grains, r.steps, r.max_position_diff, r.max_velocity_diff, r.max_angular_velocity_diff
    );
    assert_eq!(
        r.position_diff_series.len() as u64,
        steps / 10 + 1,
        "every frame compared"
    );
    assert!(
        r.max_position_diff <= POSITION_BOUND,
        "{name}: positions differ by {:.3e} m > {POSITION_BOUND:e} m (first over 1e-9 m at step {:?})",
        r.max_position_diff,
        r.first_step_over_threshold
    );
    r.max_position_diff
}

#[test]
fn one_grain_bouncing_and_sliding_on_a_vibrating_frictional_plate() {
    if !have_lammps() {
        return;
    }
    let text = format!(
        "{BASE}{}",
        r#"
[[walls]]
name = "bottom"
normal = "+z"
position = 0.0
contact = "plate"
motion = { kind = "vibrating", gamma = 3.0, frequency = 100.0 }
[particles]
builder = "list"
grains = [ { radius = 2e-3, pos = [0.01, 0.01, 0.0021], vel = [0.05, 0.02, -0.01], omega = [0.0, 3.0, 0.0] } ]
"#
    );
    let s = Scene::from_toml_str(&text, "one_grain").expect("scene");
    s.validate("one_grain").expect("valid");
    check(&s, 2000, "one_grain");
}

#[test]
fn two_grains_in_an_oblique_frictional_collision() {
    if !have_lammps() {
        return;
    }
    let text = format!(
        "{}{}",
        BASE.replace("gravity = [0.0, 0.0, -9.81]", "gravity = [0.0, 0.0, 0.0]"),
        r#"
[particles]
builder = "list"
grains = [
  { radius = 2e-3, pos = [0.006, 0.010, 0.010], vel = [0.3, 0.0, 0.05], omega = [0.0, 0.0, 20.0] },
  { radius = 1.5e-3, pos = [0.0105, 0.0115, 0.0100], vel = [-0.2, 0.0, 0.0], omega = [5.0, 0.0, 0.0] },
]
"#
    );
    let s = Scene::from_toml_str(&text, "oblique").expect("scene");
    s.validate("oblique").expect("valid");
    check(&s, 2000, "oblique");
}

#[test]
fn settled_quasi2d_random_under_weak_vibration() {
    if !have_lammps() {
        return;
    }
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/scenes/quasi2d_random.toml");
    let mut s = Scene::from_file(&p).expect("scene");
    for w in &mut s.walls {
        if let MotionSpec::Vibrating(v) = &mut w.motion {
            v.gamma = Some(0.5);
        }
    }
    // the settled packing, used as the initial state of both codes
    let sim = build(&s, "quasi2d_random", &BuildOptions::default()).expect("build");
    s.particles = granular_drift::scene::ParticlesSpec::List(ListSpec {
        grains: (0..sim.state.len())
            .map(|k| granular_drift::scene::GrainSpec {
                radius: sim.state.radius[k],
                pos: sim.state.pos[k],
                vel: sim.state.vel[k],
                omega: sim.state.omega[k],
            })
            .collect(),
    });
    check(&s, 2000, "quasi2d_weak");
}

/// quasi2d_random as committed (Gamma = 1.5) and its settled packing.
fn quasi2d_random() -> (ValidScene, granular_drift::model::state::State) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/scenes/quasi2d_random.toml");
    let s = load_scene(&p).expect("scene");
    let sim = build_valid(&s, &BuildOptions::default()).expect("build");
    (s, sim.state)
}

/// Largest tolerated relative difference between the exponential growth rates of the two
/// divergences (ours vs LAMMPS, ours vs ours + 1 ulp); measured: about 2%.
const GROWTH_RATE_TOLERANCE: f64 = 0.3;

#[test]
fn chaotic_quasi2d_agrees_with_lammps_up_to_the_one_ulp_self_divergence_horizon() {
    if !have_lammps() {
        return;
    }
    let (s, st) = quasi2d_random();
    let (steps, every) = (6000, 10);
    let lmp = trajectory(&s, &st, steps, every, &work("quasi2d_chaos")).expect("cross-check");
    let own = self_divergence(&s, &st, steps, every).expect("self-divergence");
    let c = chaos_check(&lmp, &own, s.dt());
    eprintln!(
        "quasi2d_random Gamma 1.5: first step over 1e-10 m: ours vs LAMMPS {:?}, ours vs ours (1 ulp) {:?}; \
         largest ours-vs-LAMMPS difference before the self horizon {:.3e} m; growth rates {:?} vs {:?} 1/s",
        c.lammps_first_step_over_1e10,
        c.self_first_step_over_1e10,
        c.lammps_max_diff_before_self_horizon,
        c.lammps_growth_rate,
        c.self_growth_rate
    );
    let horizon = c
        .self_first_step_over_1e10
        .expect("the one-ulp control reaches 1e-10 m within the horizon (the case is chaotic)");
    assert!(
        c.agreement_holds,
        "ours vs LAMMPS differ by {:.3e} m > {CHAOS_THRESHOLD:e} m before step {horizon}, where the one-ulp self-divergence reaches it",
        c.lammps_max_diff_before_self_horizon
    );
    let (rl, ro) = (
        c.lammps_growth_rate.expect("ours-vs-LAMMPS growth rate"),
        c.self_growth_rate.expect("self growth rate"),
    );
    assert!(
        rl > 0.0 && ro > 0.0 && (rl - ro).abs() <= GROWTH_RATE_TOLERANCE * ro,
        "divergence rates differ: ours vs LAMMPS {rl:.1} 1/s, ours vs ours {ro:.1} 1/s"
    );
}

#[test]
fn quasi2d_random_ten_seconds_statistics_agree_with_lammps() {
    if !have_lammps() {
        return;
    }
    let (s, st) = quasi2d_random();
    let steps = s.steps();
    assert!(
        steps as f64 * s.dt() >= 10.0,
        "the scene runs 10 s ({} steps)",
        steps
    );
    let every = 100;
    let t0 = std::time::Instant::now();
    let ours = our_samples(&s, &st, "quasi2d_random", steps, every).expect("ours");
    let t_ours = t0.elapsed().as_secs_f64();
    let t0 = std::time::Instant::now();
    let lmp = lammps_samples(
        &s,
        &st,
        "quasi2d_random",
        steps,
        every,
        &work("quasi2d_stats"),
    )
    .expect("LAMMPS");
    let t_lmp = t0.elapsed().as_secs_f64();
    assert_eq!(ours.step, lmp.step, "same sampled steps");
    let rows = compare_stats(&ours, &lmp, 20);
    eprintln!(
        "{steps} steps, {} samples, 20 blocks; ours {t_ours:.1} s, LAMMPS {t_lmp:.1} s",
        ours.step.len()
    );
    for r in &rows {
        eprintln!(
            "{} [{}]: ours {:.4e} ± {:.1e}, LAMMPS {:.4e} ± {:.1e}, rel diff {:.2}%, combined se {:.1e}, agree {}",
            r.name,
            r.unit,
            r.ours.mean,
            r.ours.stderr,
            r.lammps.mean,
            r.lammps.stderr,
            100.0 * r.relative_difference,
            r.combined_stderr,
            r.agree
        );
    }
    for name in ["variance of Vx_cm", "mean kinetic energy"] {
        let r = rows.iter().find(|r| r.name == name).expect("row");
        assert!(
            r.agree,
            "{name}: ours {:.4e} ± {:.1e}, LAMMPS {:.4e} ± {:.1e}: neither within 10% nor within the combined error {:.1e}",
            r.ours.mean, r.ours.stderr, r.lammps.mean, r.lammps.stderr, r.combined_stderr
        );
    }
}
