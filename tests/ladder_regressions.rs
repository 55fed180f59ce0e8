//! Regression tests for two engine bugs the validation ladder found: the Coulomb back-solve
//! dividing by kt = 0 in the frictional kernel, and a cell grid sized by the empty box.

mod common;

use common::*;
use granular_drift::engine::Simulation;
use granular_drift::model::contact::Coeffs;
use granular_drift::model::state::State;

#[test]
fn mu_zero_law_with_kt_zero_and_gamma_t_forced_through_frictional_kernel() {
    // A law with mu = 0 must give zero tangential force whatever kt and gamma_t are, so the
    // frictional kernel (forced) must reproduce the frictionless law bit for bit. `validate`
    // accepts kt = 0, gamma_t > 0 when mu = 0.
    let c = Coeffs {
        kt: 0.0,
        gamma_t: 1.0e5,
        mu: 0.0,
        ..GRAIN_PLATE
    };
    let r = 2e-3;
    let m = mass(r);
    let d_eq = (m * G / (c.kn * r.sqrt())).powf(2.0 / 3.0);
    let run = |force: bool| {
        let mut st = State::default();
        st.push(r, RHO, [0.0, 0.0, r - d_eq], [0.1, 0.0, 0.0], [0.0; 3]);
        let mut cfg = open_config(PAPER_DT, normal_only(GRAIN_GRAIN), 0.05);
        cfg.geom.lo[2] = 0.0;
        cfg.gravity = [0.0, 0.0, -G];
        cfg.walls = vec![floor(c)];
        cfg.force_friction_kernel = force;
        let mut sim = Simulation::new(st, cfg).expect("simulation");
        let res = sim.run(100);
        (
            res.map_err(|e| e.to_string()),
            sim.state.digest(),
            sim.state.vel[0],
        )
    };
    let plain = run(false);
    let forced = run(true);
    println!("plain {plain:?}\nforced {forced:?}");
    assert_eq!(plain, forced);
}

#[test]
fn neighbour_list_memory_does_not_scale_with_empty_box_volume() {
    // One grain falling freely in a 2 m non-periodic box: the cell list allocates
    // (2 m / cutoff)^3 = 476^3 = 1.1e8 cells (431 MB of i32 heads) and re-fills them on every
    // rebuild (every skin/2 of motion). With a 20 m box it is 1024^3 cells = 4.3 GB. Memory
    // for one grain should be O(1): this asserts below 64 MB.
    let mut st = State::default();
    st.push(2e-3, RHO, [0.0, 0.0, 0.5], [0.0, 0.0, 1.0], [0.0; 3]);
    let mut cfg = open_config(PAPER_DT, GRAIN_GRAIN, 1.0);
    cfg.gravity = [0.0, 0.0, -G];
    let sim = Simulation::new(st, cfg).expect("simulation");
    let bytes = sim.bytes();
    println!("one grain in a 2 m box: {bytes} bytes");
    assert!(bytes < 64 << 20, "{bytes} bytes for one grain");
}
