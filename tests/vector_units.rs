//! The lane kernels give the same bits on every vector unit and report overlap violations as
//! the scalar loops do.
//!
//! The engine detects AVX2 at run time and otherwise uses the target's baseline (SSE2 on
//! x86-64). Both compile the same kernels, which keep every IEEE operation and its order, so
//! the state must agree bit for bit; `Simulation::use_baseline_vector_unit` makes the baseline
//! path testable on a machine with AVX2 (on one without, both runs take it and the comparison
//! is trivially equal; the golden digests of tests/determinism.rs still pin the bits).
//!
//! A violation (an overlap beyond `max_overlap_fraction` of a radius) found inside a group of
//! four lanes must name the same pair or grain-wall contact as the scalar loop: the first in
//! list order, with the same overlap.

mod common;

use common::*;
use granular_drift::build;
use granular_drift::engine::Simulation;
use granular_drift::model::state::State;
use granular_drift::scene::ValidScene;

fn poured(name: &str) -> (ValidScene, State) {
    let file = format!("{}/experiments/scenes/{name}", env!("CARGO_MANIFEST_DIR"));
    let mut scene = load_scene(&file);
    strip_output(&mut scene);
    let valid = scene.validate(&file).expect("valid scene");
    let st = build::initial_state(&valid, &opts()).expect("poured state");
    (valid, st)
}

/// `steps` steps from `st` on exactly `threads` threads (a team of that size even where the
/// engine's plan would use one thread), on the baseline unit when `baseline`; the final state's
/// digest, or the run's error as text.
fn run(valid: &ValidScene, st: &State, threads: usize, baseline: bool, steps: u64) -> String {
    let cfg = build::sim_config(valid, st, &opts());
    let mut sim = Simulation::new(st.clone(), cfg).expect("simulation");
    sim.use_threads_exactly(threads).expect("threads");
    if baseline {
        sim.use_baseline_vector_unit();
    }
    match sim.run(steps) {
        Ok(()) => sim.state.digest(),
        Err(e) => format!("error: {e}"),
    }
}

fn all_four_agree(name: &str, steps: u64) {
    let (valid, st) = poured(name);
    let reference = run(&valid, &st, 1, false, steps);
    assert!(!reference.starts_with("error"), "{reference}");
    for (threads, baseline) in [(1, true), (2, false), (2, true)] {
        assert_eq!(
            run(&valid, &st, threads, baseline, steps),
            reference,
            "{name}: {threads} thread(s), baseline unit {baseline}"
        );
    }
}

#[test]
fn quasi2d_random_same_bits_on_every_vector_unit_and_thread_count() {
    all_four_agree("quasi2d_random.toml", 20_000);
}

#[test]
fn cubic3d_same_bits_on_every_vector_unit_and_thread_count() {
    all_four_agree("cubic3d.toml", 1_000);
}

/// The index of the grain nearest the packing's mean height (contacts all around it).
fn middle_grain(st: &State) -> usize {
    let n = st.len();
    let cz: f64 = st.pos.iter().map(|p| p[2]).sum::<f64>() / n as f64;
    (0..n)
        .min_by(|&a, &b| {
            let da = (st.pos[a][2] - cz).abs();
            let db = (st.pos[b][2] - cz).abs();
            da.total_cmp(&db)
        })
        .expect("grains")
}

/// The first run's error must be an overlap violation naming `who`, the same whatever the unit
/// and the thread count.
fn violation_everywhere(valid: &ValidScene, st: &State, who: &str) {
    let reference = run(valid, st, 1, false, 200);
    assert!(
        reference.contains("overlap too large") && reference.contains(who),
        "expected a violation of {who}: {reference}"
    );
    for (threads, baseline) in [(1, true), (2, false), (2, true)] {
        assert_eq!(
            run(valid, st, threads, baseline, 200),
            reference,
            "{threads} thread(s), baseline unit {baseline}"
        );
    }
}

#[test]
fn a_pair_violation_among_many_contacts_names_the_pair_on_every_path() {
    // grain k of the settled packing thrown at 60 m/s (4 radii in 0.1 ms) onto its nearest
    // neighbour: the overlap exceeds the limit within a step or two, while dozens of other
    // pairs touch, so the pair goes through the four-lane kernels
    let (valid, mut st) = poured("quasi2d_random.toml");
    let period = build::sim_config(&valid, &st, &opts()).geom.len()[0];
    let k = middle_grain(&st);
    // the separation of j from k, the periodic x taken at its nearest image
    let sep = |j: usize| {
        let (pj, pk) = (st.pos[j], st.pos[k]);
        let mut d = [pj[0] - pk[0], pj[1] - pk[1], pj[2] - pk[2]];
        d[0] -= period * (d[0] / period).round();
        d
    };
    let dist2 = |j: usize| sep(j).iter().map(|d| d * d).sum::<f64>();
    let j = (0..st.len())
        .filter(|&j| j != k)
        .min_by(|&a, &b| dist2(a).total_cmp(&dist2(b)))
        .expect("a neighbour");
    let dir = sep(j);
    let norm = dist2(j).sqrt();
    st.vel[k] = dir.map(|d| 60.0 * d / norm);
    let (a, b) = (st.id[k].min(st.id[j]), st.id[k].max(st.id[j]));
    let reference = run(&valid, &st, 1, false, 200);
    assert!(
        reference.contains("overlap too large: grains"),
        "expected a pair violation: {reference}"
    );
    // the thrown grain is in the reported pair (it may hit another grain before j)
    assert!(
        reference.contains(&format!("grains {} and", st.id[k]))
            || reference.contains(&format!("and {} at step", st.id[k])),
        "grain {} (aimed at {a}/{b}) not named: {reference}",
        st.id[k]
    );
    violation_everywhere(&valid, &st, "grains");
}

#[test]
fn a_side_wall_violation_among_many_contacts_names_the_grain_on_every_path() {
    // grain k thrown at 60 m/s into the frictionless front wall (y = 0) while most grains
    // touch it: the grain goes through the frictionless four-lane wall kernel
    let (valid, mut st) = poured("quasi2d_random.toml");
    let touching = (0..st.len())
        .filter(|&i| st.pos[i][1] < st.radius[i])
        .count();
    assert!(touching >= 8, "only {touching} grains touch the front wall");
    let k = middle_grain(&st);
    st.vel[k] = [0.0, -60.0, 0.0];
    let who = format!("grain {} and wall front", st.id[k]);
    violation_everywhere(&valid, &st, &who);
}
