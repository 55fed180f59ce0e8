//! The threaded step gives the same bits as one thread, for any number of threads.
//!
//! The engine splits the grains among its threads by space (`src/engine/threaded.rs`); every
//! grain still sums the same terms in the same order, so the state after any number of steps
//! must be the same bits on 1, 2, 3 and 7 threads (`Simulation::use_threads_exactly` makes the
//! team that size whatever the machine's CPUs and the size rule say). The runs cross many
//! neighbour-list rebuilds (each re-splits the grains), alternate threaded runs with steps
//! that record (which run on one thread), and stop on overlap violations found by different
//! members.

mod common;

use common::*;
use granular_drift::build;
use granular_drift::engine::{Balance, Needs, Simulation, ThreadPlan, MIN_GRAINS_PER_THREAD};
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

fn sim(valid: &ValidScene, st: &State, members: usize) -> Simulation {
    let cfg = build::sim_config(valid, st, &opts());
    let mut sim = Simulation::new(st.clone(), cfg).expect("simulation");
    sim.use_threads_exactly(members).expect("threads");
    sim
}

/// `chunks` runs of `steps` steps each, every one followed by a recorded step (the pattern of
/// `drift run` sampling a time series); the digest after each chunk, or the error.
fn trace(valid: &ValidScene, st: &State, members: usize, chunks: usize, steps: u64) -> Vec<String> {
    trace_with(valid, st, (members, Balance::Measured), chunks, steps)
}

/// [`trace`] with the grains shared among the threads by `balance`.
fn trace_with(
    valid: &ValidScene,
    st: &State,
    (members, balance): (usize, Balance),
    chunks: usize,
    steps: u64,
) -> Vec<String> {
    let mut s = sim(valid, st, members);
    s.set_balance(balance);
    let mut out = Vec::new();
    for _ in 0..chunks {
        if let Err(e) = s.run(steps) {
            out.push(format!("error: {e}"));
            return out;
        }
        s.set_needs(Needs::MAX_OVERLAP);
        if let Err(e) = s.run(1) {
            out.push(format!("error: {e}"));
            return out;
        }
        s.set_needs(Needs::NONE);
        out.push(format!(
            "{} rebuilds {} max overlap {:e}",
            s.state.digest(),
            s.nl.rebuilds,
            s.max_overlap()
        ));
    }
    out
}

fn same_on_every_team(name: &str, chunks: usize, steps: u64) {
    let (valid, st) = poured(name);
    let one = trace(&valid, &st, 1, chunks, steps);
    assert!(!one.last().expect("chunks").starts_with("error"), "{one:?}");
    for members in [2, 3, 7] {
        let many = trace(&valid, &st, members, chunks, steps);
        for (c, (a, b)) in one.iter().zip(&many).enumerate() {
            assert_eq!(a, b, "{name}: {members} threads differ after chunk {c}");
        }
        assert_eq!(one.len(), many.len());
    }
}

#[test]
fn cubic3d_same_bits_on_1_2_3_and_7_threads() {
    same_on_every_team("cubic3d.toml", 6, 400);
}

/// The split follows the members' measured speed by default; equal and far-from-equal fixed
/// shares must give the same bits as one thread (a split moves work, never a term).
#[test]
fn cubic3d_same_bits_whatever_the_balance() {
    let (valid, st) = poured("cubic3d.toml");
    let one = trace(&valid, &st, 1, 4, 400);
    assert!(!one.last().expect("chunks").starts_with("error"), "{one:?}");
    for (members, balance) in [
        (2, Balance::Equal),
        (2, Balance::Fixed(&[0.8, 0.2])),
        (3, Balance::Fixed(&[0.15, 0.6, 0.25])),
        (4, Balance::Fixed(&[0.05, 0.05, 0.1, 0.8])),
    ] {
        let many = trace_with(&valid, &st, (members, balance), 4, 400);
        assert_eq!(one, many, "{members} threads, {balance:?}");
    }
}

#[test]
fn quasi2d_random_same_bits_on_1_2_3_and_7_threads() {
    // 60 grains on up to 7 threads: thin parts, most pairs across a cut
    same_on_every_team("quasi2d_random.toml", 8, 2500);
}

#[test]
fn the_24_module_packing_same_bits_on_1_2_3_and_7_threads() {
    same_on_every_team("scaling/quasi2d_random_n24.toml", 4, 1500);
}

#[test]
fn a_violation_stops_every_team_with_the_same_error() {
    let (valid, mut st) = poured("cubic3d.toml");
    // two grains thrown at each other and a third into the bottom plate, in different parts
    let n = st.len();
    st.vel[n / 3] = [0.0, 0.0, -80.0];
    st.vel[2 * n / 3] = [80.0, 0.0, 0.0];
    let one = trace(&valid, &st, 1, 2, 100);
    assert!(
        one.last().expect("chunks").contains("overlap too large"),
        "{one:?}"
    );
    for members in [2, 3, 7] {
        assert_eq!(
            trace(&valid, &st, members, 2, 100),
            one,
            "{members} threads"
        );
    }
}

#[test]
fn small_scenes_use_one_thread_and_say_why() {
    let p = ThreadPlan::new(2, 60, false);
    assert_eq!(p.used, 1);
    let why = p.to_string();
    assert!(why.contains("60 grains") && why.contains("1 used"), "{why}");
    let p = ThreadPlan::new(2, 2 * MIN_GRAINS_PER_THREAD, false);
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    assert_eq!(p.used, 2.min(cpus));
    let p = ThreadPlan::new(100_000, 10 * MIN_GRAINS_PER_THREAD, false);
    assert!(p.used <= cpus && p.reason.is_some(), "{p:?}");
    let p = ThreadPlan::new(2, 10 * MIN_GRAINS_PER_THREAD, true);
    assert_eq!(p.used, 1);
    assert!(p.to_string().contains("curved walls"), "{p}");
}

#[test]
fn a_blow_up_stops_every_team_with_the_same_error() {
    // the cubic cell with a grain-grain damping of 1e300 (the blow-up of issue 33): the
    // contacts' forces overflow within steps; every team stops with the single-thread error
    let (valid, st) = poured("cubic3d.toml");
    let run = |members: usize| {
        let mut cfg = build::sim_config(&valid, &st, &opts());
        cfg.grain_grain.gamma_n = 1e300;
        let mut s = Simulation::new(st.clone(), cfg).expect("simulation");
        s.use_threads_exactly(members).expect("threads");
        let mut out = Vec::new();
        for _ in 0..4 {
            match s.run(50) {
                Ok(()) => out.push(s.state.digest()),
                Err(e) => {
                    out.push(format!("error at step {}: {e}", s.step));
                    break;
                }
            }
        }
        out
    };
    let one = run(1);
    let last = one.last().expect("chunks");
    assert!(
        last.starts_with("error") && last.contains("non-finite"),
        "{one:?}"
    );
    for members in [2, 3, 7] {
        assert_eq!(run(members), one, "{members} threads");
    }
}
