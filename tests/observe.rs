//! The observation layer (`src/observe/`): observers sample on their schedule, the engine
//! computes what they need on those steps only, and nothing of it changes the motion. A run
//! that nobody observes leaves every record buffer empty.

use granular_drift::build::{build, BuildOptions};
use granular_drift::engine::{Needs, Simulation};
use granular_drift::observe::drift::{CmDrift, PlateRecorder};
use granular_drift::observe::{self, Frame, Observer};
use granular_drift::scene::{ListSpec, ParticlesSpec, PouredSpec, Scene};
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

fn sim(name: &str) -> Simulation {
    build(&scene(name), name, &BuildOptions::default()).expect("build")
}

/// Records the steps it was called on and what the engine had recorded then.
struct Spy {
    every: u64,
    origin: u64,
    needs: Needs,
    steps: Vec<u64>,
    contacts: Vec<usize>,
}

impl Observer for Spy {
    fn every(&self) -> u64 {
        self.every
    }
    fn origin(&self) -> u64 {
        self.origin
    }
    fn needs(&self) -> Needs {
        self.needs
    }
    fn observe(&mut self, f: &Frame) {
        self.steps.push(f.sim.step);
        self.contacts.push(f.sim.wall_contacts(0).len());
    }
}

fn spy(every: u64, origin: u64, needs: Needs) -> Spy {
    Spy {
        every,
        origin,
        needs,
        steps: Vec::new(),
        contacts: Vec::new(),
    }
}

#[test]
fn observers_sample_on_their_own_schedules() {
    let mut s = sim("quasi2d_random");
    s.run(5).expect("run");
    let mut a = spy(7, 3, Needs::NONE);
    let mut b = spy(10, 5, Needs::WALL_CONTACTS);
    observe::drive(&mut s, 40, &mut [&mut a, &mut b]).expect("drive");
    assert_eq!(s.step, 45);
    assert_eq!(a.steps, vec![10, 17, 24, 31, 38, 45]);
    assert_eq!(b.steps, vec![15, 25, 35, 45]);
    // the contacts are recorded on b's steps only: a sees them at 45 (shared with b) and an
    // empty list at 10 (before any recorded step), the last recorded list otherwise
    assert_eq!(a.contacts[0], 0);
    assert!(b.contacts.iter().all(|&c| c > 0), "{:?}", b.contacts);
    assert_eq!(a.contacts[5], b.contacts[3]);
    assert_eq!(
        s.needs(),
        Needs::NONE,
        "the needs are reset after the sampled step"
    );
    let mut z = spy(0, 0, Needs::NONE);
    assert!(observe::drive(&mut s, 10, &mut [&mut z]).is_err());
}

#[test]
fn nothing_asked_nothing_recorded_and_the_motion_is_the_same() {
    let steps = 3000;
    let mut plain = sim("quasi2d_random");
    plain.run(steps).expect("run");
    assert!(plain.wall_contacts(0).is_empty());
    assert_eq!(plain.max_overlap(), 0.0);
    assert!(plain.wall_forces().iter().all(|w| w.contacts == 0));

    let mut quiet = sim("quasi2d_random");
    observe::drive(&mut quiet, steps, &mut []).expect("drive");
    assert_eq!(plain.state.digest(), quiet.state.digest());
    assert!(quiet.wall_contacts(0).is_empty());

    let mut watched = sim("quasi2d_random");
    let b = observe::bottom_wall(&watched).expect("bottom plate");
    let mut plate = PlateRecorder::start(&watched, b, 1);
    let mut cm = CmDrift::start(&watched, 13, 4);
    let mut every = spy(1, 0, Needs::WALL_FORCES | Needs::MAX_OVERLAP);
    observe::drive(&mut watched, steps, &mut [&mut plate, &mut cm, &mut every]).expect("drive");
    assert_eq!(
        plain.state.digest(),
        watched.state.digest(),
        "observers that make the engine record every step must not change the motion"
    );
    assert!(!watched.wall_contacts(b).is_empty());
    assert!(watched.max_overlap() > 0.0);
    let stats = plate.finish(&watched, steps);
    assert_eq!(stats.samples.len(), steps as usize);
}

#[test]
fn the_plate_recorder_sees_the_coulomb_state_of_a_sliding_grain() {
    // a single grain pushed along a static frictional floor slides first (the cap is active),
    // then rolls without sliding once friction has matched the contact point's velocity
    let mut s = scene("quasi2d_random");
    s.particles = ParticlesSpec::List(ListSpec {
        grains: vec![granular_drift::scene::GrainSpec {
            radius: 2e-3,
            pos: [0.01, 0.002, 1.99e-3],
            vel: [0.2, 0.0, 0.0],
            omega: [0.0; 3],
        }],
    });
    for w in &mut s.walls {
        w.motion = granular_drift::scene::MotionSpec::Static;
    }
    let mut sim = build(&s, "slider", &BuildOptions::default()).expect("build");
    let b = observe::bottom_wall(&sim).expect("floor");
    let mut capped = Vec::new();
    for _ in 0..4000 {
        sim.set_needs(Needs::WALL_CONTACTS);
        sim.run(1).expect("run");
        if let Some(c) = sim.wall_contacts(b).first() {
            capped.push(c.capped);
        }
    }
    let first = capped
        .iter()
        .position(|&c| c)
        .expect("the grain slides at first");
    let last = capped.iter().rposition(|&c| c).expect("slides");
    assert!(first < 50, "sliding starts at once ({first})");
    assert!(
        last + 500 < capped.len(),
        "and stops: rolling without sliding for the last {} steps",
        capped.len() - last - 1
    );
}
