//! Validation ladder, hard cases that must stay numerically stable: Gamma = 20 shaking, a
//! 500-grain column at rest, dt = 0.5 t_ray, a refused dt, grazing frictional impacts and a
//! 10 m/s head-on impact; and a stability estimate that holds for damping far beyond any
//! physical law instead of overflowing into "ok".

mod common;

use common::*;
use granular_drift::build;
use granular_drift::engine::{Needs, Simulation};
use granular_drift::model::contact::stability_dt;
use granular_drift::model::state::State;
use granular_drift::scene::{MotionSpec, Scene, VibratingSpec};

/// Run a built quasi-2D simulation for `steps`, recording overlaps on every step; returns the
/// largest overlap fraction and the largest grain speed seen (sampled every 10 steps) and
/// checks the state stays finite.
fn run_watched(sim: &mut Simulation, steps: u64) -> (f64, f64) {
    sim.set_needs(Needs::MAX_OVERLAP);
    let mut max_ov = 0.0f64;
    let mut max_v = 0.0f64;
    for k in 0..steps {
        sim.run(1)
            .expect("run stays within the overlap limit and finite");
        max_ov = max_ov.max(sim.max_overlap());
        if k % 10 == 0 {
            for v in &sim.state.vel {
                max_v = max_v.max((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt());
            }
        }
    }
    assert!(all_finite(sim), "non-finite state");
    (max_ov, max_v)
}

/// Both plates of the quasi-2D scene shaken at `gamma` (100 Hz, LAMMPS phase).
fn quasi2d_at_gamma(gamma: f64) -> Scene {
    let mut scene = load_scene(scene_path!("quasi2d_random.toml"));
    strip_output(&mut scene);
    for w in scene.walls.iter_mut().filter(|w| w.contact == "plate") {
        w.motion = MotionSpec::Vibrating(VibratingSpec {
            amplitude: None,
            gamma: Some(gamma),
            frequency: 100.0,
            phase: 0.0,
        });
    }
    scene
}

/// Speed ceiling of the shaken quasi-2D cell, m/s. A grain leaving a plate that moves at
/// v_p = Gamma g / w gains at most (1 + e) v_p per impact and keeps e of its speed, so
/// repeated impacts saturate at (1 + e) v_p / (1 - e); falling across the cell adds
/// sqrt(2 g H). e is taken as 0.79, the largest grain-plate restitution of the ladder's table
/// (v = 0.01 m/s; it is lower at higher speed), and grain-grain collisions (nearly elastic,
/// masses within a factor 4.6) can at most double a speed: the ceiling is twice the sum. An
/// unstable integrator grows energy exponentially and crosses it within a few periods.
fn speed_ceiling(gamma: f64, height: f64) -> f64 {
    let vp = gamma * G / (2.0 * std::f64::consts::PI * 100.0);
    let e = 0.79;
    2.0 * ((1.0 + e) * vp / (1.0 - e) + (2.0 * G * height).sqrt())
}

#[test]
fn gamma_20_quasi2d_two_seconds_stays_stable() {
    let scene = quasi2d_at_gamma(20.0);
    let file = "quasi2d_random.toml (Gamma = 20)";
    let mut sim = build::build(&scene, file, &opts()).expect("build");
    let steps = (2.0 / scene.run.dt).round() as u64;
    let (max_ov, max_v) = run_watched(&mut sim, steps);
    let ceiling = speed_ceiling(20.0, 0.05);
    println!(
        "Gamma 20, 2 s: max overlap {max_ov:.4} R (limit {}), max speed {max_v:.3} m/s (ceiling {ceiling:.2})",
        scene.run.max_overlap_fraction
    );
    assert!(max_ov < scene.run.max_overlap_fraction);
    assert!(max_ov > 0.0, "no contact recorded");
    assert!(
        max_v < ceiling,
        "speed {max_v} m/s above the physical ceiling {ceiling}"
    );
}

#[test]
fn half_rayleigh_time_step_stays_stable() {
    // dt = 0.5 t_ray of the smallest grain (R = 1.5 mm): 2.53e-5 s, 2.5 times the paper's
    // 0.2 t_ray, still below the engine's stability estimate (3.18e-5 s), so the build accepts
    // it. Pour, settle and shake at the scene's Gamma = 1.5 for 3 s.
    let mut scene = quasi2d_at_gamma(1.5);
    let y = scene.grains.young.expect("young");
    let nu = scene.grains.poisson.expect("poisson");
    let rmin = scene.min_radius().expect("radii");
    let t_ray = granular_drift::scene::rayleigh_time(rmin, scene.grains.density, y, nu);
    scene.run.dt = 0.5 * t_ray;
    let valid = scene.validate("q").expect("valid scene");
    assert!(scene.run.dt < build::stability_estimate(&valid, &scene.radii()));
    let mut sim = build::build(&scene, "quasi2d_random.toml (dt = t_ray/2)", &opts())
        .expect("build at dt = t_ray / 2");
    let steps = (3.0 / scene.run.dt).round() as u64;
    let (max_ov, max_v) = run_watched(&mut sim, steps);
    let ceiling = speed_ceiling(1.5, 0.05);
    println!(
        "dt = {:.4e} s = t_ray/2, 3 s: max overlap {max_ov:.4} R, max speed {max_v:.3} m/s (ceiling {ceiling:.2})",
        scene.run.dt
    );
    assert!(max_ov < scene.run.max_overlap_fraction);
    assert!(
        max_v < ceiling,
        "speed {max_v} m/s above the physical ceiling {ceiling}"
    );
}

#[test]
fn time_step_above_stability_limit_is_refused() {
    let mut scene = load_scene(scene_path!("quasi2d_random.toml"));
    strip_output(&mut scene);
    let valid = scene.validate("q").expect("valid scene");
    let est = build::stability_estimate(&valid, &scene.radii());
    // just below the estimate: accepted
    scene.run.dt = 0.99 * est;
    let valid = scene.validate("q").expect("valid scene");
    build::check_dt(&valid, &scene.radii(), false).expect("dt below the estimate");
    // above: refused by build, with the field named
    scene.run.dt = 1.01 * est;
    let err = match build::build(&scene, "quasi2d_random.toml", &opts()) {
        Ok(_) => panic!("dt = 1.01 x the stability estimate was accepted"),
        Err(e) => e.to_string(),
    };
    println!("refused: {err}");
    assert!(err.contains("run.dt"), "error does not name run.dt: {err}");
    assert!(err.contains("stability"), "error does not say why: {err}");
    // and --force overrides it
    scene.run.dt = 1.01 * est;
    let valid = scene.validate("q").expect("valid scene");
    let forced = build::check_dt(&valid, &scene.radii(), true);
    assert!(forced.is_ok());
}

/// A single-file vertical column of `n` R = 2 mm grains on a static plate at z = 0, each at
/// the height where its contacts carry the weight above them: contact k (below grain k,
/// counted from the bottom) carries W_k = (n - k) m g, so its overlap is
/// (W_k / (kn sqrt(R_eff)))^{2/3} with R_eff = R/2 between grains and R at the plate.
/// `perturb` multiplies each overlap by 1 + perturb * u, u uniform in [-1, 1].
fn column(n: usize, perturb: f64) -> (State, Vec<f64>) {
    use rand::Rng;
    let mut rng = rand_pcg::Pcg64::new(11, 0x636f_6c75);
    let r = 2e-3;
    let m = mass(r);
    let mut st = State::default();
    let mut predicted = vec![];
    let mut z = 0.0;
    for k in 0..n {
        let w = (n - k) as f64 * m * G;
        let k_eff = if k == 0 {
            GRAIN_PLATE.kn * r.sqrt()
        } else {
            GRAIN_GRAIN.kn * (0.5 * r).sqrt()
        };
        let d = (w / k_eff).powf(2.0 / 3.0);
        predicted.push(d);
        let d = d * (1.0 + perturb * rng.gen_range(-1.0..1.0));
        z += if k == 0 { r - d } else { 2.0 * r - d };
        st.push(r, RHO, [0.0, 0.0, z], [0.0; 3], [0.0; 3]);
    }
    (st, predicted)
}

fn column_sim(st: State) -> Simulation {
    let mut cfg = open_config(PAPER_DT, GRAIN_GRAIN, 0.01);
    cfg.geom.lo[2] = 0.0;
    cfg.geom.hi[2] = 2.1;
    cfg.gravity = [0.0, 0.0, -G];
    cfg.walls = vec![floor(GRAIN_PLATE)];
    Simulation::new(st, cfg).expect("column")
}

/// Overlaps of the column's contacts, bottom (plate) first.
fn column_overlaps(sim: &Simulation) -> Vec<f64> {
    let s = &sim.state;
    (0..s.len())
        .map(|k| {
            if k == 0 {
                s.radius[0] - s.pos[0][2]
            } else {
                s.radius[k] + s.radius[k - 1] - (s.pos[k][2] - s.pos[k - 1][2])
            }
        })
        .collect()
}

#[test]
fn column_of_500_grains_rests_at_hertz_overlaps() {
    // Paper laws (friction is inert: the column is exactly vertical, so every contact normal is
    // exactly z and no tangential velocity arises), paper dt, 1 s.
    let n = 500;
    let (st, predicted) = column(n, 0.0);
    let mut sim = column_sim(st);
    let z0: Vec<f64> = sim.state.pos.iter().map(|p| p[2]).collect();
    let mut max_ke = 0.0f64;
    let mut max_creep = 0.0f64;
    for _ in 0..20 {
        sim.run(3700).expect("column run");
        max_ke = max_ke.max(kinetic_total(&sim));
        for (p, z) in sim.state.pos.iter().zip(&z0) {
            max_creep = max_creep.max((p[2] - z).abs());
        }
    }
    let ov = column_overlaps(&sim);
    let worst = ov
        .iter()
        .zip(&predicted)
        .map(|(a, b)| (a / b - 1.0).abs())
        .fold(0.0, f64::max);
    println!(
        "column at rest, 1 s: worst overlap error {worst:.2e}, max KE {max_ke:.2e} J, max creep {max_creep:.2e} m, bottom overlap {:.4e} m, top {:.4e} m",
        ov[0],
        ov[n - 1]
    );
    // Rounding only: positions up to z = 2 m carry ulp 4.4e-16 m and the smallest overlap
    // (top contact) is 6.6e-7 m, so overlaps are exact to ~1e-9 relative; 1e-6 is the bound.
    // A wrong R_eff (R instead of R/2), exponent, m_eff or weight would put the column out
    // of equilibrium by O(1) of an overlap.
    assert!(
        worst < 1e-6,
        "overlaps differ from the weight prediction by {worst:.3e}"
    );
    // At rest: the force imbalance is rounding of forces ~1 N (eps ~ 1e-16 N), which moves
    // grains by far less than 1e-12 m and gives kinetic energies far below 1e-18 J
    // (1e-15 of m g R for one grain).
    assert!(max_creep < 1e-12, "column creeps by {max_creep:.3e} m");
    assert!(max_ke < 1e-18, "kinetic energy {max_ke:.3e} J at rest");
}

#[test]
fn perturbed_column_kinetic_energy_decays() {
    // The same column with every overlap off by up to 1% (seeded): it must relax towards the
    // weight prediction. Contact damping dissipates the fast modes; slow modes of a 500-grain
    // Hertz chain are weakly damped (grain-grain e ~ 0.9997), so only the decay of the kinetic
    // energy is asserted: without dissipation the time-averaged kinetic energy of the
    // oscillating chain would stay at about half the injected energy, so a fall by 4x over 1 s
    // (measured 12x) needs working damping, and any energy growth fails it.
    let n = 500;
    let (st, predicted) = column(n, 0.01);
    let mut sim = column_sim(st);
    let zc = |s: &Simulation| s.state.pos.iter().map(|p| p[2]).sum::<f64>() / n as f64;
    let mut ke_early = 0.0f64;
    for _ in 0..10 {
        sim.run(74).expect("column run");
        ke_early = ke_early.max(kinetic_total(&sim));
    }
    let mut samples = vec![];
    for _ in 0..200 {
        sim.run(370).expect("column run");
        samples.push((kinetic_total(&sim), zc(&sim)));
    }
    let ke_late = samples[180..].iter().map(|s| s.0).fold(0.0, f64::max);
    let ov = column_overlaps(&sim);
    let worst = ov
        .iter()
        .zip(&predicted)
        .map(|(a, b)| (a / b - 1.0).abs())
        .fold(0.0, f64::max);
    let zc_a: f64 = samples[100..150].iter().map(|s| s.1).sum::<f64>() / 50.0;
    let zc_b: f64 = samples[150..].iter().map(|s| s.1).sum::<f64>() / 50.0;
    println!(
        "perturbed column: KE max first 10 ms {ke_early:.3e} J, last 0.1 s {ke_late:.3e} J; worst overlap error {worst:.3e}; mean height drift {:.3e} m",
        zc_b - zc_a
    );
    assert!(
        ke_late < 0.25 * ke_early,
        "kinetic energy did not decay: {ke_early:.3e} -> {ke_late:.3e} J"
    );
}

#[test]
fn grazing_frictional_plate_impacts_gain_no_energy() {
    // One R = 2 mm grain hits the static frictional plate (paper grain-plate law) at shallow
    // angles (|v_z| / v_x from 0.01 to 0.33), without and with spin (back- and top-spin up to
    // R w = 2 m/s, plus a spin about x), gravity off, at the paper's dt and at dt/10. Normal
    // forces do no work on the tangential motion, so both the total kinetic + rotational
    // energy and its tangential part (1/2 m v_t^2 + 1/2 I w^2) can only decrease through
    // damping and Coulomb sliding. No tolerance: the smallest loss measured over these cases
    // is 0.6% of the total and > 0.1% of the tangential part, far above rounding (~1e-16).
    let r = 2e-3;
    let m = mass(r);
    let inertia = 0.4 * m * r * r;
    let tangential = |v: [f64; 3], w: [f64; 3]| {
        0.5 * m * (v[0] * v[0] + v[1] * v[1])
            + 0.5 * inertia * (w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
    };
    let mut cases = 0;
    let mut least_loss = f64::INFINITY;
    for &dt in &[PAPER_DT, PAPER_DT / 10.0] {
        for &vz in &[0.01, 0.1] {
            for &vx in &[0.3, 1.0] {
                for &wy in &[-1000.0, -300.0, 0.0, 300.0, 1000.0] {
                    for &wx in &[0.0, 200.0] {
                        let (vel, om) = ([vx, 0.0, -vz], [wx, wy, 0.0]);
                        let mut st = State::default();
                        st.push(r, RHO, [0.0, 0.0, r + 2.0 * vz * dt], vel, om);
                        let mut cfg = open_config(dt, normal_only(GRAIN_GRAIN), 0.05);
                        cfg.geom.lo[2] = 0.0;
                        cfg.walls = vec![floor(GRAIN_PLATE)];
                        let mut sim = Simulation::new(st, cfg).expect("grazing impact");
                        let et0 = tangential(vel, om);
                        let imp = follow_impact(
                            &mut sim,
                            |s| r - s.state.pos[0][2],
                            |s| s.state.vel[0][2],
                            10_000_000,
                        );
                        let et1 = tangential(sim.state.vel[0], sim.state.omega[0]);
                        let what = format!("dt {dt:.2e} v ({vx}, 0, -{vz}) w ({wx}, {wy}, 0)");
                        assert!(all_finite(&sim), "{what}: non-finite");
                        assert!(
                            imp.energy_after <= imp.energy_before,
                            "{what}: energy {:.6e} -> {:.6e} J",
                            imp.energy_before,
                            imp.energy_after
                        );
                        assert!(
                            et1 <= et0,
                            "{what}: tangential energy {et0:.6e} -> {et1:.6e} J"
                        );
                        least_loss = least_loss.min(1.0 - imp.energy_after / imp.energy_before);
                        cases += 1;
                    }
                }
            }
        }
    }
    println!("grazing: {cases} impacts, smallest relative energy loss {least_loss:.3e}");
}

#[test]
fn ten_metres_per_second_head_on_stays_finite() {
    // Two R = 2 mm grains, paper grain-grain law, 10 m/s relative speed: the undamped Hertz
    // peak overlap is 4.1e-4 m = 0.21 R, so the overlap limit is raised to 0.5 and dt must
    // respect stability_dt at that overlap (2.84e-5 s). Run at that limit and at the paper's
    // dt (which respects it): the state stays finite, the grains separate (receding, apart),
    // and the peak overlap stays below the undamped Hertz value plus one step of approach.
    let r = 2e-3;
    let m = mass(r);
    let (reff, meff) = (0.5 * r, 0.5 * m);
    let v = 10.0;
    let limit = stability_dt(&GRAIN_GRAIN, reff, meff, 0.5 * r);
    assert!(PAPER_DT < limit);
    let dm = granular_drift::model::contact::hertz_peak_overlap(GRAIN_GRAIN.kn, reff, meff, v);
    for dt in [limit, PAPER_DT] {
        let imp = head_on(GRAIN_GRAIN, r, v, dt, 0.5);
        println!(
            "10 m/s at dt {dt:.3e}: peak overlap {:.4} R (Hertz {:.4} R), e = {:.5}, {} steps",
            imp.peak_overlap / r,
            dm / r,
            imp.restitution,
            imp.steps_in_contact
        );
        assert!(
            imp.restitution.is_finite() && imp.restitution > 0.0,
            "grains do not separate"
        );
        assert!(
            imp.peak_overlap < dm + v * dt,
            "peak overlap {:.4e} m",
            imp.peak_overlap
        );
    }
}

#[test]
fn the_stability_estimate_falls_with_damping_and_never_overflows_into_ok() {
    // Velocity Verlet on a damped oscillator is stable for dt < 2 (sqrt(1 + z^2) - z) / w,
    // which tends to 1 / (w z) = 2 m / c as the damping ratio z grows (c = m_eff gamma_n a).
    // The cancellation of sqrt(1 + z^2) - z made it 0 at gamma_n = 1e12 and the overflow of
    // z^2 made it infinite (a scene that looked stable) at gamma_n = 1e300.
    let r = 2e-3;
    let (reff, meff) = (0.5 * r, 0.5 * mass(r));
    let delta = 0.1 * r;
    let a = (reff * delta).sqrt();
    let mut last = f64::INFINITY;
    for gn in [0.0, 3.1e4, 1e8, 1e12, 1e50, 1e150, 1e200, 1e300, f64::MAX] {
        let law = granular_drift::model::contact::Coeffs {
            gamma_n: gn,
            ..GRAIN_GRAIN
        };
        let dt = stability_dt(&law, reff, meff, delta);
        println!("gamma_n = {gn:e}: stability estimate {dt:e} s");
        assert!(dt.is_finite() && dt >= 0.0, "gamma_n = {gn:e}: {dt}");
        assert!(dt <= last, "gamma_n = {gn:e}: {dt:e} above {last:e}");
        if (1e50..1e300).contains(&gn) {
            // the tangential mode (gamma_t unchanged) is slower: the normal asymptote holds
            let asymptote = 2.0 * meff / (meff * gn * a);
            assert!(
                ((dt - asymptote) / asymptote).abs() < 1e-9,
                "gamma_n = {gn:e}: {dt:e} vs {asymptote:e}"
            );
        }
        last = dt;
    }
    // the scene with gamma_n = 1e300 is refused at the paper's time step, also by check_dt
    let mut scene = Scene::from_file(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes/base.toml"),
    )
    .expect("base");
    scene.contacts.get_mut("grain_grain").expect("law").gamma_n = 1e300;
    let valid = scene.validate("base.toml").expect("valid");
    let est = build::stability_estimate(&valid, &scene.radii());
    assert!(est < 1e-290, "{est:e}");
    let e = build::check_dt(&valid, &scene.radii(), false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("must be <= the stability estimate"), "{e}");
}
