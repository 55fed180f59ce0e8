//! Contact history survives periodic boundary crossings and neighbour-list rebuilds: the same
//! drifting frictional packing simulated in two frames shifted by half a period (so grains cross
//! the boundary and lists are rebuilt at different moments) follows the same relative
//! trajectory to rounding. Losing or misassigning one tangential spring would show up as a
//! difference of order (force / mass) dt^2, many orders above rounding.

use granular_drift::build::{build_valid, sim_config, BuildOptions};
use granular_drift::engine::Simulation;
use granular_drift::scene::Scene;
use std::path::Path;

/// Largest allowed difference of positions between the two frames after 1000 steps, m.
/// Rounding differences start at ~1e-18 m; a lost history gives ~1e-7 m within a few steps.
const BOUND: f64 = 1e-10;

#[test]
fn history_survives_periodic_crossings_and_rebuilds() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/scenes/quasi2d_random.toml");
    let mut scene = Scene::from_file(&p).expect("scene");
    if let granular_drift::scene::ParticlesSpec::Poured(granular_drift::scene::PouredSpec {
        settle_time,
        ..
    }) = &mut scene.particles
    {
        *settle_time = 0.3;
    }
    let scene = scene.validate("quasi2d").expect("valid scene");
    let base = build_valid(&scene, &BuildOptions::default()).expect("build");
    let l = scene.geom().hi[0] - scene.geom().lo[0];
    let mut st = base.state.clone();
    for v in st.vel.iter_mut() {
        v[0] += 0.05; // the whole packing slides along x and crosses the boundary
    }
    let mut shifted = st.clone();
    for x in shifted.pos.iter_mut() {
        x[0] += 0.5 * l;
        if x[0] >= l {
            x[0] -= l;
        }
    }
    let opts = BuildOptions::default();
    let mut a = Simulation::new(st.clone(), sim_config(&scene, &st, &opts)).expect("a");
    let mut b = Simulation::new(shifted.clone(), sim_config(&scene, &shifted, &opts)).expect("b");
    // Horizon: long enough for boundary crossings and rebuilds with live histories, short
    // enough that rounding (amplified by the packing's chaos, measured by the one-ulp control
    // below: ~6e-15 m at 1000 steps, ~2e-11 m at 2000) stays far below the bound.
    let steps: u64 = 1000;
    a.run(steps).expect("run a");
    b.run(steps).expect("run b");
    // control: same frame, one coordinate of one grain moved by one ulp
    let mut c_st = st.clone();
    c_st.pos[0][2] = f64::from_bits(c_st.pos[0][2].to_bits() + 1);
    let mut c = Simulation::new(c_st.clone(), sim_config(&scene, &c_st, &opts)).expect("c");
    c.run(steps).expect("run c");
    let mut ctrl = 0.0f64;
    for k in 0..a.state.len() {
        for ax in 0..3 {
            ctrl = ctrl.max(
                (a.state.unwrapped(k, a.geom.periods())[ax]
                    - c.state.unwrapped(k, c.geom.periods())[ax])
                    .abs(),
            );
        }
    }
    eprintln!("one-ulp control divergence {ctrl:.3e} m");
    let per = a.geom.periods();
    let mut crossings = 0;
    let mut worst = 0.0f64;
    let mut hist_nonzero = 0;
    for k in 0..a.state.len() {
        let ua = a.state.unwrapped(k, per);
        let ub = b.state.unwrapped(k, per);
        crossings += a.state.image[k][0].abs() + b.state.image[k][0].abs();
        for ax in 0..3 {
            let mut d = ua[ax] - ub[ax];
            if ax == 0 {
                // frames differ by L/2, and by one period for grains wrapped at the start
                d += 0.5 * l;
                d -= l * (d / l).round();
            }
            worst = worst.max(d.abs());
        }
    }
    for s in &a.nl.shear {
        if *s != [0.0; 3] {
            hist_nonzero += 1;
        }
    }
    eprintln!(
        "crossings {crossings}, rebuilds {} / {}, live pair histories {hist_nonzero}, worst difference {worst:.3e} m",
        a.nl.rebuilds, b.nl.rebuilds
    );
    assert!(crossings > 0, "the test must actually cross the boundary");
    assert!(hist_nonzero > 10, "the test must carry tangential history");
    assert!(worst < BOUND, "frames differ by {worst:.3e} m");
}
