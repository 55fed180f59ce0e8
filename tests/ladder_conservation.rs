//! Validation ladder, conservation laws and invariants: energy with no damping and no friction,
//! momentum with periodic boundaries, invariance under a shift by one period, the frictional
//! kernel with `mu = 0` against the frictionless law, and exact free fall.

// Index loops over the three axes read like the formulas they implement (as in the library).
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use granular_drift::build;
use granular_drift::engine::Simulation;
use granular_drift::model::state::State;
use granular_drift::observe::{kinetic_energy, normal_elastic_energy};

/// The gas of the energy and momentum tests: 240 grains (radii 1.5/2/2.5 mm) in the periodic
/// cube of side 31.25 mm, packing fraction 0.296, velocity components uniform in
/// [-0.3, 0.3] m/s.
fn dense_gas() -> State {
    let st = gas(240, 7, 0.3);
    let phi = gas_packing_fraction(&st);
    assert!((0.28..0.32).contains(&phi), "packing fraction {phi}");
    st
}

/// Step of the gas tests: a quarter of the paper's step. Typical relative speeds of ~0.5 m/s
/// give Hertz contacts of t_c ~ 2.2e-4 s (R_eff ~ 1 mm), i.e. ~65 steps per contact.
const GAS_DT: f64 = PAPER_DT / 4.0;

#[test]
fn energy_conserved_without_damping_or_friction() {
    // Velocity Verlet conserves a shadow energy for smooth forces; the Hertz force is only C^1 at
    // contact onset (F ~ delta^{3/2}), so each contact leaves an energy error that scales like
    // (dt/t_c)^3.4 (ladder_contact::hertz_head_on_impact measures 1e-10 at 1000 steps per
    // contact). With ~65 steps per contact that is ~1e-6 of the pair's energy per contact, and
    // over 1e5 steps (0.34 s, ~100 contacts per grain) the accumulated relative drift is
    // expected at the 1e-5 level (measured 2.2e-5; at the paper's dt, 4x larger, it is
    // 1.9e-3). The bound is the ladder's 1e-4.
    let mut sim = Simulation::new(dense_gas(), gas_config(GAS_DT, elastic_only(GRAIN_GRAIN)))
        .expect("gas simulation");
    let energy = |s: &Simulation| kinetic_energy(s) + normal_elastic_energy(s);
    let e0 = energy(&sim);
    let mut worst = 0.0f64;
    let mut max_elastic = 0.0f64;
    for _ in 0..100 {
        sim.run(1000).expect("gas run");
        worst = worst.max((energy(&sim) / e0 - 1.0).abs());
        max_elastic = max_elastic.max(normal_elastic_energy(&sim));
    }
    println!(
        "energy: worst relative drift {worst:.3e} over 1e5 steps, {} rebuilds",
        sim.nl.rebuilds
    );
    // the test is only meaningful if contacts store energy while it runs
    assert!(max_elastic > 1e-6 * e0, "no contacts sampled");
    assert!(
        worst < 1e-4,
        "relative energy drift {worst:.3e} over 1e5 steps"
    );
}

/// Total momentum, kg m/s, and the scale `sum m |v|` it is compared with.
fn momentum(sim: &Simulation) -> ([f64; 3], f64) {
    let s = &sim.state;
    let mut p = [0.0; 3];
    let mut scale = 0.0;
    for k in 0..s.len() {
        for a in 0..3 {
            p[a] += s.mass[k] * s.vel[k][a];
        }
        let v = s.vel[k];
        scale += s.mass[k] * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    }
    (p, scale)
}

#[test]
fn momentum_conserved_with_periodic_boundaries() {
    // Pair forces are added to i and subtracted from j with the same bits, so the force sum is
    // zero up to the rounding of the per-grain sums; the only drift is the rounding of each
    // kick `v += (dt/2m) f` (relative 2^-53 of |v| per kick, two kicks per step). These errors
    // are independent across grains and steps, so after N = 1e5 steps the momentum error is a
    // random walk of ~sqrt(2 N n) kicks each ~2^-53 m|v|: relative to sum m|v| that is
    // ~eps sqrt(2N/n) ~ 3e-15. The bound 1e-12 is ~300 times that; a one-sided pair force, a
    // wrong periodic shift or a missing image would break momentum at O(1e-3) of the scale.
    let mut sim = Simulation::new(dense_gas(), gas_config(GAS_DT, elastic_only(GRAIN_GRAIN)))
        .expect("gas simulation");
    let (p0, scale0) = momentum(&sim);
    sim.run(100_000).expect("gas run");
    let (p1, scale1) = momentum(&sim);
    let scale = scale0.min(scale1);
    let err = (0..3).map(|a| (p1[a] - p0[a]).abs()).fold(0.0, f64::max) / scale;
    println!("momentum: relative change {err:.3e} (p0 {p0:?}, scale {scale:.3e})");
    // the run must have had contacts across the periodic boundaries
    assert!(
        sim.state.image.iter().any(|im| *im != [0; 3]),
        "no boundary crossings"
    );
    assert!(err < 1e-12, "relative momentum change {err:.3e}");
}

/// Bit patterns of positions, velocities and angular velocities.
fn bits(st: &State) -> Vec<u64> {
    (0..st.len())
        .flat_map(|k| {
            st.pos[k]
                .iter()
                .chain(&st.vel[k])
                .chain(&st.omega[k])
                .map(|x| x.to_bits())
                .collect::<Vec<_>>()
        })
        .collect()
}

#[test]
fn shift_by_one_period_changes_nothing() {
    // The gas positions are multiples of 2^-57 m in a box of side 2^-5 m, so `x + L` and its
    // wrap `(x + L) - L` are exact: the shifted start wraps back to the same bits at
    // construction, with image counts +1 (or -1). From then on the dynamics only see the wrapped
    // positions and the minimum-image shifts, so the whole trajectory must be bit-identical and
    // the unwrapped positions must differ by exactly one period. A code path that used the
    // unwrapped coordinates, or wrapped inexactly, breaks bit equality.
    let base = dense_gas();
    let run = |st: State| {
        let mut sim = Simulation::new(st, gas_config(GAS_DT, GRAIN_GRAIN)).expect("gas");
        sim.run(20_000).expect("gas run");
        sim.state
    };
    let reference = run(base.clone());
    for (axis, shift) in [(0usize, 1.0f64), (0, -1.0), (1, 1.0), (2, -1.0)] {
        let mut st = base.clone();
        for p in st.pos.iter_mut() {
            p[axis] += shift * GAS_BOX;
        }
        let shifted = run(st);
        assert_eq!(
            bits(&shifted),
            bits(&reference),
            "axis {axis}, shift {shift}"
        );
        for k in 0..reference.len() {
            let mut im = reference.image[k];
            im[axis] += shift as i32;
            assert_eq!(shifted.image[k], im, "grain {k} images, axis {axis}");
        }
    }
    // frictional law: the run above covers history and torques too
    assert!(
        reference.omega.iter().any(|w| *w != [0.0; 3]),
        "no rotation"
    );
    assert!(
        reference.image.iter().any(|im| *im != [0; 3]),
        "no crossings"
    );
}

#[test]
fn mu_zero_frictional_kernel_equals_frictionless_law_bit_for_bit() {
    // With mu = 0 the Coulomb cap is 0: the frictional kernel scales the tangential force by
    // exactly 0 (it may become -0.0, and f + (-0.0) == f bit for bit), so forces, torques
    // (+-0) and every state bit must equal the frictionless dispatch's.
    //
    // Scene: the quasi-2D random packing (contacts, four walls, gravity, Gamma = 1.5 plates),
    // poured with the scene's friction, then run with mu = 0 in every law; the tangential
    // stiffness and damping are kept, so the frictional kernel computes a non-zero trial force
    // that the cap must cancel. (A frictionless pour does not settle in the scene's 1 s:
    // grain-grain collisions have e ~ 0.9997.)
    let file = "quasi2d_random.toml";
    let mut scene = load_scene(scene_path!("quasi2d_random.toml"));
    let valid = scene.validate(file).expect("valid scene");
    let o = opts();
    let st = build::initial_state(&valid, &o).expect("poured state");
    for c in scene.contacts.values_mut() {
        c.mu = 0.0;
    }
    let valid = scene.validate(file).expect("valid scene with mu = 0");
    let run = |force: bool| {
        let mut cfg = build::sim_config(&valid, &st, &o);
        cfg.force_friction_kernel = force;
        let mut sim = Simulation::new(st.clone(), cfg).expect("simulation");
        sim.run(20_000).expect("run");
        sim
    };
    let plain = run(false);
    let forced = run(true);
    assert!(!plain.effects.pair_friction && !plain.effects.rotation);
    assert!(forced.effects.pair_friction && forced.effects.rotation);
    // the frictional branch was exercised: the Coulomb back-solve left non-zero springs
    assert!(
        forced.nl.shear.iter().any(|s| *s != [0.0; 3]),
        "no tangential history in the forced run"
    );
    assert!(
        forced.walls[0].history.iter().any(|s| *s != [0.0; 3]),
        "no wall history in the forced run"
    );
    assert_eq!(plain.state.digest(), forced.state.digest());
}

#[test]
fn free_fall_is_exact_to_rounding() {
    // Velocity Verlet integrates constant acceleration exactly: v_{n+1/2} = v_n + g dt/2,
    // x_{n+1} = x_n + dt v_{n+1/2}, v_{n+1} = v_{n+1/2} + g dt/2 reproduce
    // x(t) = x0 + v0 t + g t^2 / 2 and v(t) = v0 + g t at t = n dt. Only rounding remains:
    // each step adds <= 2^-53 |x| to x and 2 * 2^-53 |v| to v; a velocity error made at step k
    // moves x by (N - k) dt times it. Summed over N steps the worst case is
    // N eps (|x|max + 2 T |v|max) with eps = 2^-53 ~ 1.1e-16, plus the rounding of the
    // reference formula. The bound uses 4 N eps times that scale.
    let g = [0.0, 0.0, -G];
    let x0 = [0.012, -0.034, 0.5];
    let v0 = [0.3, -0.2, 1.5];
    let mut st = State::default();
    st.push(2e-3, RHO, x0, v0, [0.0; 3]);
    let mut cfg = open_config(PAPER_DT, GRAIN_GRAIN, 0.2);
    // the grain stays inside: x in [0.012, 0.1], z in [0.5, 0.62]
    cfg.geom.hi[2] = 0.8;
    cfg.gravity = g;
    let mut sim = Simulation::new(st, cfg).expect("free fall");
    let n = 20_000u64;
    let t_end = n as f64 * PAPER_DT;
    let vmax = v0[2].abs() + G * t_end;
    let xmax = 1.0;
    let eps = f64::EPSILON / 2.0;
    let mut worst_x = 0.0f64;
    let mut worst_v = 0.0f64;
    for k in 1..=n {
        sim.run(1).expect("step");
        let t = k as f64 * PAPER_DT;
        for a in 0..3 {
            let x = x0[a] + v0[a] * t + 0.5 * g[a] * t * t;
            let v = v0[a] + g[a] * t;
            let bound_x = 4.0 * k as f64 * eps * (xmax + 2.0 * t * vmax);
            let bound_v = 4.0 * k as f64 * eps * vmax;
            let ex = (sim.state.pos[0][a] - x).abs();
            let ev = (sim.state.vel[0][a] - v).abs();
            worst_x = worst_x.max(ex / bound_x);
            worst_v = worst_v.max(ev / bound_v);
            assert!(
                ex <= bound_x,
                "step {k} axis {a}: x error {ex:.3e} > {bound_x:.3e}"
            );
            assert!(
                ev <= bound_v,
                "step {k} axis {a}: v error {ev:.3e} > {bound_v:.3e}"
            );
        }
    }
    println!("free fall: worst error / bound: x {worst_x:.3e}, v {worst_v:.3e}");
    // the discretisation error of a wrong integrator (e.g. Euler) would be g dt t / 2 ~ 1e-5 m
    let z = sim.state.pos[0][2];
    assert!((z - (x0[2] + v0[2] * t_end - 0.5 * G * t_end * t_end)).abs() < 1e-12);
}
