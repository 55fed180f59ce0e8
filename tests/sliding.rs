//! claim_sliding (paper Fig. 3f-h, 4a-c): the dense plate recorder against the analytic
//! slide-to-roll of a single grain, the recorder's sums against the engine's totals, its
//! windows and its zero cost, the layer rules, the sliding analysis and every decision rule on
//! synthetic series (each verdict reached), and a snapshot of a tiny sweep.

mod common;

use common::TempDir;
use granular_drift::build::{build, BuildOptions};
use granular_drift::engine::Simulation;
use granular_drift::observe::sliding::{
    self, analyse, classify, decompose, gammas, measure_sliding_fraction, sliding_fraction,
    sliding_intervals, stick_slip, Definition, Layers, PlateSample, SlideClass, SlidingCounter,
    SlidingFraction, SlidingRecord, SlidingRecorder,
};
use granular_drift::observe::{self, structure};
use granular_drift::scene::{
    load_scene, GrainSpec, HexagonalSpec, ListSpec, MotionSpec, ParticlesSpec, PouredSpec, Scene,
};
use granular_drift::study::claims::harness::SweepConfig;
use granular_drift::study::claims::rules::{self, decide_binomial};
use granular_drift::study::claims::sliding::SceneChoice;
use granular_drift::study::claims::sliding::{
    self as claim, decide_fraction, decide_stick_slip, Family, SlidingResult, SlidingRun,
};
use granular_drift::study::claims::{
    ordered,
    run::{structure_spec, Timing},
};
use granular_drift::study::sweep::{run_members, Shard, SweepOptions};
use granular_drift::verdict::Verdict::{self, Inconclusive, NotReproduced, Reproduced};
use std::path::Path;

fn scene(name: &str, settle: f64) -> Scene {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("experiments/scenes")
        .join(format!("{name}.toml"));
    let mut s = load_scene(&p).expect("scene").into_scene();
    match &mut s.particles {
        ParticlesSpec::Hexagonal(HexagonalSpec { settle_time, .. })
        | ParticlesSpec::Poured(PouredSpec { settle_time, .. }) => *settle_time = settle,
        _ => {}
    }
    s
}

fn sim(s: &Scene) -> Simulation {
    build(s, "test", &BuildOptions::default()).expect("build")
}

const G: f64 = 9.81;

/// One grain launched along a static frictional floor at `v0`: it slides until friction has
/// brought its contact point to rest, then rolls. For a solid sphere (`I = 0.4 m R^2`) under
/// a constant sliding friction `mu m g`, `v = v0 - mu g t` and `R w = 2.5 mu g t` meet at
/// `t* = 2 v0 / (7 mu g)`.
#[test]
fn a_single_grain_has_f_c_zero_while_it_slides_and_positive_when_it_rolls() {
    let v0 = 0.2;
    let mut s = scene("quasi2d_random", 0.3);
    let r = 2e-3;
    s.particles = ParticlesSpec::List(ListSpec {
        grains: vec![GrainSpec {
            radius: r,
            // at the static overlap under its weight (about 1 um), so that it does not bounce
            pos: [0.01, 0.002, r - 0.97e-6],
            vel: [v0, 0.0, 0.0],
            omega: [0.0; 3],
        }],
    });
    for w in &mut s.walls {
        w.motion = MotionSpec::Static;
    }
    let mut sim = sim(&s);
    let b = observe::bottom_wall(&sim).expect("floor");
    let mu = sim.walls[b].coeffs.mu;
    let t_star = 2.0 * v0 / (7.0 * mu * G);
    let steps = (3.0 * t_star / sim.dt) as u64;
    let s0 = sim.step;
    let mut rec =
        SlidingRecorder::new(&sim, b, 1, &[(s0, s0 + steps)], None, true).expect("recorder");
    observe::drive(&mut sim, steps, &mut [&mut rec]).expect("drive");
    let rec = rec.finish();
    assert_eq!(rec.samples.len(), steps as usize);
    assert_eq!(rec.grains.len(), steps as usize, "one contact per step");
    let t = |i: usize| (rec.samples[i].step - s0) as f64 * sim.dt;
    let mut last_capped = None;
    let mut rolling_fc = Vec::new();
    for (i, c) in rec.grains.iter().enumerate() {
        let p = &rec.samples[c.sample as usize];
        let cap = mu * c.normal.abs();
        assert!(c.normal > 0.0, "the floor pushes the grain up");
        // the per-grain F_c and the summed one are the same for one grain
        assert_eq!(c.fc(mu), p.fc(mu));
        if c.capped {
            last_capped = Some(i);
            assert!(
                c.fc(mu).abs() <= 1e-12 * cap,
                "sliding: F_c = {} N against mu|F^N| = {cap} N at t = {}",
                c.fc(mu),
                t(i)
            );
            assert_eq!(classify(p, mu, Definition::CapAll), SlideClass::Sliding);
            assert_eq!(classify(p, mu, Definition::FcSummed), SlideClass::Sliding);
        }
        if t(i) < 0.9 * t_star {
            assert!(c.capped, "slides until t* = {t_star} s (t = {})", t(i));
        }
        if t(i) > 1.5 * t_star {
            // rolling: below the cap. The law's tangential spring, loaded to the cap when the
            // grain stops sliding, then oscillates with a damping ratio of about 1e-3 (plate
            // law at this overlap), so |F^T_x| comes back close to the cap at each peak: F_c
            // stays positive but not large.
            assert!(!c.capped);
            assert!(
                c.fc(mu) > 0.0,
                "rolling: F_c = {} N, mu|F^N| = {cap} N at t = {}",
                c.fc(mu),
                t(i)
            );
            assert_eq!(classify(p, mu, Definition::CapAll), SlideClass::Stuck);
            rolling_fc.push(c.fc(mu) / cap);
        }
    }
    let t_roll = t(last_capped.expect("the grain slid"));
    assert!(
        (t_roll / t_star - 1.0).abs() < 0.05,
        "slide-to-roll at {t_roll} s, analytic {t_star} s"
    );
    let mean_fc = rolling_fc.iter().sum::<f64>() / rolling_fc.len() as f64;
    assert!(mean_fc > 0.2, "mean F_c / mu|F^N| while rolling: {mean_fc}");
    // the rolling speed is 5/7 v0
    let v = sim.state.vel[0][0];
    assert!((v / (5.0 / 7.0 * v0) - 1.0).abs() < 0.02, "v = {v}");
    // the sliding fraction: the law's cap is on for t* of the 3 t* recorded; the F_c
    // definition adds the rolling instants whose spring oscillation comes within
    // SLIDING_EPS of the cap (a superset: a capped contact has F_c = 0)
    let f = sliding::sliding_fraction(&rec);
    assert!((f.fraction_cap - 1.0 / 3.0).abs() < 0.01, "{f:?}");
    assert!(f.sliding_fc >= f.sliding_cap, "{f:?}");
    assert!(f.fraction_fc - f.fraction_cap < 0.05, "{f:?}");
}

#[test]
fn the_recorder_sums_equal_the_engine_totals_and_the_per_grain_records() {
    let s = scene("quasi2d_random", 0.3);
    let mut sim = sim(&s);
    let b = observe::bottom_wall(&sim).expect("bottom");
    let s0 = sim.step;
    let mut rec = SlidingRecorder::new(&sim, b, 1, &[(s0, s0 + 400)], None, true).unwrap();
    observe::drive(&mut sim, 400, &mut [&mut rec]).unwrap();
    let rec = rec.finish();
    // the engine's own totals, step by step, in a second identical run
    let mut again = self::sim(&s);
    let mut totals = Vec::new();
    for _ in 0..400 {
        again.set_needs(observe::Needs::WALL_CONTACTS);
        again.run(1).unwrap();
        again.set_needs(observe::Needs::NONE);
        totals.push(again.wall_forces()[b]);
    }
    assert_eq!(sim.state.digest(), again.state.digest());
    assert_eq!(rec.samples.len(), 400);
    let mut any = 0;
    for (i, (p, tot)) in rec.samples.iter().zip(&totals).enumerate() {
        assert_eq!(p.contacts as usize, tot.contacts, "sample {i}");
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (a.abs() + b.abs() + 1e-300);
        assert!(
            close(p.normal, tot.normal[2]),
            "normal {i}: {} {}",
            p.normal,
            tot.normal[2]
        );
        assert!(close(p.tangential_x, tot.tangential[0]), "tangential {i}");
        let mine: Vec<_> = rec
            .grains
            .iter()
            .filter(|c| c.sample as usize == i)
            .collect();
        assert_eq!(mine.len(), p.contacts as usize);
        let sn: f64 = mine.iter().map(|c| c.normal).sum();
        let st: f64 = mine.iter().map(|c| c.tangential_x).sum();
        assert!(
            close(sn, p.normal) && close(st, p.tangential_x),
            "per grain {i}"
        );
        assert_eq!(mine.iter().filter(|c| c.capped).count() as u32, p.capped);
        any += p.contacts;
    }
    assert!(any > 0, "the packing touches the plate");
}

#[test]
fn the_recorder_samples_inside_its_windows_only_and_changes_nothing() {
    let s = scene("quasi2d_random", 0.3);
    let mut plain = sim(&s);
    plain.run(1500).unwrap();
    assert!(
        plain.wall_contacts(0).is_empty(),
        "nobody asked: nothing recorded"
    );

    let mut watched = sim(&s);
    let b = observe::bottom_wall(&watched).unwrap();
    let s0 = watched.step;
    let windows = [
        (s0 + 100, s0 + 300),
        (s0 + 305, s0 + 309),
        (s0 + 1000, s0 + 1050),
    ];
    let mut rec = SlidingRecorder::new(&watched, b, 10, &windows, None, false).unwrap();
    observe::drive(&mut watched, 1500, &mut [&mut rec]).unwrap();
    assert_eq!(plain.state.digest(), watched.state.digest());
    let steps: Vec<u64> = rec.finish().samples.iter().map(|p| p.step - s0).collect();
    let want: Vec<u64> = (11..=30).chain(101..=105).map(|j| j * 10).collect();
    assert_eq!(
        steps, want,
        "window 2 is shorter than the interval and is dropped"
    );

    // refusals
    let w = &[(s0 + 10, s0 + 100), (s0 + 50, s0 + 200)];
    assert!(matches!(
        SlidingRecorder::new(&watched, b, 10, w, None, false),
        Err(sliding::SlidingError::Window { index: 1, .. })
    ));
    let e = SlidingRecorder::new(&watched, b, 20, &[(s0, s0 + 100)], None, false)
        .err()
        .expect("20 steps give 37 samples per period");
    assert!(matches!(e, sliding::SlidingError::Resolution { .. }), "{e}");
    assert!(e.to_string().contains("50"), "{e}");
    assert!(SlidingRecorder::new(&watched, b, 0, &[], None, false).is_err());
    assert!(SlidingRecorder::new(&watched, 9, 10, &[], None, false).is_err());
}

/// The fields of a fraction as bits (NaN-safe equality).
fn fraction_bits(f: &SlidingFraction) -> [u64; 8] {
    [
        f.samples as u64,
        f.contact_samples as u64,
        f.sliding_fc as u64,
        f.sliding_cap as u64,
        f.fraction_fc.to_bits(),
        f.fraction_cap.to_bits(),
        f.grain_capped_fraction.to_bits(),
        f.grain_fc_small_fraction.to_bits(),
    ]
}

#[test]
fn the_streaming_counter_equals_the_sliding_fraction_of_the_recorded_window() {
    // the vibrated random packing (Gamma 1.5) for 4000 steps (5.4 periods): a window that
    // starts after the drive does and ends before it, sampled every 10 steps
    let s = scene("quasi2d_random", 0.3);
    let mut plain = sim(&s);
    plain.run(4000).unwrap();
    let mut sim = sim(&s);
    let b = observe::bottom_wall(&sim).unwrap();
    let s0 = sim.step;
    let window = (s0 + 105, s0 + 3905);
    let mut rec = SlidingRecorder::new(&sim, b, 10, &[window], None, false).unwrap();
    let mut count = SlidingCounter::new(&sim, b, 10, window).unwrap();
    observe::drive(&mut sim, 4000, &mut [&mut rec, &mut count]).unwrap();
    assert_eq!(
        plain.state.digest(),
        sim.state.digest(),
        "counting changes nothing"
    );
    let rec = rec.finish();
    let want = sliding_fraction(&rec);
    let got = count.finish();
    assert_eq!(want.samples, 380, "(105, 3905] every 10 steps from 105");
    assert!(
        want.sliding_fc > 0 && want.sliding_fc < want.contact_samples,
        "a window with both states: {want:?}"
    );
    assert_eq!(
        fraction_bits(&got),
        fraction_bits(&want),
        "{got:?} vs {want:?}"
    );

    // alone (no recorder beside it) it samples the same steps
    let mut again = self::sim(&s);
    let mut alone = SlidingCounter::new(&again, b, 10, window).unwrap();
    observe::drive(&mut again, 4000, &mut [&mut alone]).unwrap();
    assert_eq!(fraction_bits(&alone.finish()), fraction_bits(&want));

    // a window shorter than the interval holds nothing; the recorder's refusals
    let mut short = SlidingCounter::new(&again, b, 10, (again.step, again.step + 5)).unwrap();
    observe::drive(&mut again, 100, &mut [&mut short]).unwrap();
    assert_eq!(short.finish().samples, 0);
    assert!(short.finish().fraction_fc.is_nan());
    assert!(SlidingCounter::new(&again, b, 0, (0, 10)).is_err());
    assert!(SlidingCounter::new(&again, 9, 10, (0, 10)).is_err());
    assert!(matches!(
        SlidingCounter::new(&again, b, 10, (10, 10)),
        Err(sliding::SlidingError::Window { .. })
    ));
    assert!(matches!(
        SlidingCounter::new(&again, b, 20, (0, 100)),
        Err(sliding::SlidingError::Resolution { .. })
    ));
}

#[test]
fn layers_come_from_the_lattice_rows_or_from_heights() {
    let s = scene("quasi2d_ordered_bl", 0.05);
    let sim_o = sim(&s);
    let spec = structure_spec(&s.validate("quasi2d_ordered_bl").unwrap()).unwrap();
    let snap = structure::match_state(&spec, &sim_o.state, sim_o.geom.periods()[0]).unwrap();
    assert!(snap.intact);
    let l = Layers::from_snapshot(&snap).unwrap();
    // BL: row 0 is full (9 sites), row 1 has the vacancies (1,0) and (1,5)
    assert_eq!(l.bottom.len(), 9);
    assert_eq!(l.second.len(), 7);
    let zb = l
        .bottom
        .iter()
        .map(|&k| sim_o.state.pos[k][2])
        .fold(0.0, f64::max);
    let z2 = l
        .second
        .iter()
        .map(|&k| sim_o.state.pos[k][2])
        .fold(1.0, f64::min);
    assert!(z2 > zb + 2.5e-3, "row 1 sits sqrt(3) R above row 0");

    let r = scene("quasi2d_random", 0.3);
    let sim_r = sim(&r);
    let b = observe::bottom_wall(&sim_r).unwrap();
    let l = Layers::by_height(&sim_r, b).unwrap();
    let low = |k: usize| sim_r.state.pos[k][2] - sim_r.state.radius[k];
    let m = (0..sim_r.state.len())
        .map(low)
        .fold(f64::INFINITY, f64::min);
    assert!(l.bottom.iter().all(|&k| low(k) - m < 1.5e-3));
    assert!(l.second.iter().all(|&k| !l.bottom.contains(&k)));
    assert!(l.bottom.len() >= 5 && l.second.len() >= 3, "{l:?}");
    // every grain outside the bottom layer is higher than its lowest point + gap
    assert!((0..sim_r.state.len())
        .filter(|k| !l.bottom.contains(k))
        .all(|k| low(k) - m >= 1.5e-3));
}

#[test]
fn a_packing_at_rest_on_a_static_plate_never_slides() {
    let mut s = scene("quasi2d_random", 0.3);
    for w in &mut s.walls {
        w.motion = MotionSpec::Static;
    }
    let mut sim = sim(&s);
    let f = measure_sliding_fraction(&mut sim, 2000, 10).unwrap();
    assert_eq!(f.samples, 200);
    assert_eq!(f.contact_samples, 200);
    assert_eq!(f.sliding_fc, 0, "{f:?}");
    assert_eq!(f.fraction_fc, 0.0);
}

// ---- synthetic series ----

const MU: f64 = 0.5;
const P: usize = 80; // samples per period

/// A synthetic record: each period of `P` samples has `slide` sliding samples first (the
/// plate at its cap, `F^T_x = -mu F^N`) and sticks for the rest (`F^T_x = 0.2 mu F^N`). The
/// bottom layer moves `v_slide` per sample while sliding and `v_stick` while stuck; the second
/// layer follows with the lag `lag(i_in_period)` (metres, added to the bottom's position).
fn synth(
    periods: usize,
    slide: usize,
    v_slide: f64,
    v_stick: f64,
    lag: &dyn Fn(usize) -> f64,
) -> SlidingRecord {
    let mut samples = Vec::new();
    let mut x = 0.0;
    for i in 0..periods * P {
        let ph = i % P;
        let sl = ph < slide;
        if i > 0 {
            x += if sl { v_slide } else { v_stick };
        }
        samples.push(PlateSample {
            step: 10 * (i as u64 + 1),
            normal: 1.0,
            tangential_x: if sl { -MU } else { 0.2 * MU },
            contacts: 1,
            capped: sl as u32,
            fc_small: sl as u32,
            vx_touching: if sl { v_slide } else { v_stick },
            vx_bottom: if sl { v_slide } else { v_stick },
            x_bottom: x,
            x_second: x - lag(ph),
            x_cm: x,
        });
    }
    SlidingRecord {
        dt: 1e-4,
        every: 10,
        mu: MU,
        period: P as f64 * 1e-3,
        windows: vec![(0, 10 * (periods * P) as u64)],
        layers: None,
        samples,
        grains: Vec::new(),
    }
}

/// Stick-slip lag: during the slide the second layer lags behind by up to 1 um (grows
/// linearly), and catches up within 3 samples after the slide ends.
fn stick_slip_lag(slide: usize) -> impl Fn(usize) -> f64 {
    move |ph: usize| {
        if ph < slide {
            1e-6 * (ph + 1) as f64 / slide as f64
        } else {
            1e-6 * (1.0 - (ph + 1 - slide) as f64 / 3.0).max(0.0)
        }
    }
}

#[test]
fn the_decomposition_attributes_each_increment_to_its_end_samples() {
    let rec = synth(5, 20, 1e-7, 0.0, &|_| 0.0);
    let c = granular_drift::observe::sliding::classes(&rec, Definition::FcSummed);
    let d = decompose(&rec.samples, &c, 1e-3, P);
    let sum = d.dx_sliding + d.dx_stuck + d.dx_flight;
    assert!((sum - d.dx_bottom).abs() < 1e-18);
    assert!((d.dx_bottom - d.dx_cm).abs() < 1e-18);
    // the increments into the first sliding sample of each period are half stuck: 4 of them
    // (the first period starts sliding), each 1e-7 / 2
    assert!((d.dx_stuck - 4.0 * 0.5e-7).abs() < 1e-15, "{d:?}");
    assert!((d.time_sliding - 0.25).abs() < 1e-12);
    assert_eq!(d.blocks.len(), 4, "399 increments in blocks of 80");
    let iv = sliding_intervals(&c, 3);
    assert_eq!(iv.len(), 5);
    assert_eq!(iv[1], (80, 99));
    // gammas: F = -mu while sliding at v > 0, +0.2 mu at v = 0 (neither side)
    let ft: Vec<f64> = rec.samples.iter().map(|s| s.tangential_x).collect();
    let v: Vec<f64> = rec.samples.iter().map(|s| s.vx_bottom - 0.5e-7).collect();
    let g = gammas(&ft, &v, P);
    assert!((g.plus - MU / 0.5e-7).abs() < 1e-6 * g.plus, "{g:?}");
    assert!(
        (g.minus - 0.2 * MU / 0.5e-7).abs() < 1e-6 * g.minus,
        "{g:?}"
    );
}

#[test]
fn stick_slip_is_seen_against_the_surrogate_and_absent_in_a_rigid_packing() {
    let rec = synth(40, 20, 1e-7, 0.0, &stick_slip_lag(20));
    let c = granular_drift::observe::sliding::classes(&rec, Definition::FcSummed);
    let ss = stick_slip(&rec.samples, &c, P as f64).expect("events");
    assert!(ss.events >= 30, "{}", ss.events);
    assert!(ss.rel_rise > 0.5 && ss.rel_drop > 0.5, "{ss:?}");
    assert!(ss.rel_rise > 10.0 * ss.rel_rise_se && ss.rel_drop > 10.0 * ss.rel_drop_se);
    // a rigid packing: the second layer moves with the bottom one
    let rigid = synth(40, 20, 1e-7, 0.0, &|_| 0.0);
    let c = granular_drift::observe::sliding::classes(&rigid, Definition::FcSummed);
    let ss0 = stick_slip(&rigid.samples, &c, P as f64).expect("events");
    assert_eq!(ss0.rel_rise, 0.0);
    assert_eq!(ss0.rel_drop, 0.0);
    // decisions
    let (v, _) = decide_stick_slip(
        &[(ss.rel_rise, ss.rel_rise_se); 3],
        &[(ss.rel_drop, ss.rel_drop_se); 3],
    );
    assert_eq!(v, Reproduced);
    let (v, _) = decide_stick_slip(&[(0.0, 0.001); 3], &[(0.0, 0.001); 3]);
    assert_eq!(v, NotReproduced);
    let (v, _) = decide_stick_slip(&[(0.3, 0.2), (0.5, 0.2)], &[(0.3, 0.2), (0.5, 0.2)]);
    assert_eq!(v, Inconclusive);
    assert_eq!(decide_stick_slip(&[], &[]).0, Inconclusive);
}

fn result(
    label: &str,
    fam: Family,
    g: f64,
    seed: u64,
    vx: f64,
    rec: &SlidingRecord,
) -> SlidingResult {
    SlidingResult::synthetic(
        label,
        fam,
        g,
        seed,
        vx,
        0.01 * vx.abs() + 1e-12,
        analyse(rec, P),
    )
}

#[test]
fn the_sliding_displacement_check_reaches_every_verdict() {
    // sliding carries the motion: 25 % of the time, all of the displacement
    let carried = synth(20, 20, 1e-7, 0.0, &|_| 0.0);
    // motion while stuck only
    let stuck = synth(20, 20, 0.0, 1e-7, &|_| 0.0);
    // uniform motion: sliding carries its share of the time (25 %), not most
    let uniform = synth(20, 20, 1e-7, 1e-7, &|_| 0.0);
    let mk = |rec: &SlidingRecord| -> Vec<SlidingResult> {
        (1..=3)
            .map(|s| result("random", Family::Random, 0.7, s, 1e-3, rec))
            .collect()
    };
    let a = claim::sliding_carries_displacement(&mk(&carried), Family::Random, 0.7);
    assert_eq!(a.verdict, Reproduced, "{a:?}");
    assert!((a.value - 1.0).abs() < 0.03, "{}", a.value);
    let b = claim::sliding_carries_displacement(&mk(&stuck), Family::Random, 0.7);
    assert_eq!(b.verdict, NotReproduced, "{b:?}");
    let c = claim::sliding_carries_displacement(&mk(&uniform), Family::Random, 0.7);
    assert_eq!(c.verdict, NotReproduced, "{c:?}");
    assert!((c.value - 0.25).abs() < 0.02);
    // no run drifts significantly: nothing to decide
    let quiet: Vec<SlidingResult> = (1..=3)
        .map(|s| {
            SlidingResult::synthetic(
                "random",
                Family::Random,
                0.7,
                s,
                1e-5,
                1e-5,
                analyse(&carried, P),
            )
        })
        .collect();
    let d = claim::sliding_carries_displacement(&quiet, Family::Random, 0.7);
    assert_eq!(d.verdict, Inconclusive);
    // the pure rule
    assert_eq!(
        decide_fraction(&[(0.9, 0.01), (0.95, 0.01)], 0.3).0,
        Reproduced
    );
    assert_eq!(
        decide_fraction(&[(0.9, 0.01), (0.95, 0.01)], 0.95).0,
        Inconclusive
    );
    assert_eq!(decide_fraction(&[(0.6, 0.2)], 0.1).0, Inconclusive);
    assert_eq!(
        decide_fraction(&[(0.1, 0.05), (0.2, 0.05)], 0.1).0,
        NotReproduced
    );
    assert_eq!(decide_fraction(&[], 0.1).0, Inconclusive);
    // and the stick-slip check on the same kind of series
    let ss = synth(30, 20, 1e-7, 0.0, &stick_slip_lag(20));
    let runs: Vec<SlidingResult> = (1..=3)
        .map(|s| result("random", Family::Random, 0.7, s, 1e-3, &ss))
        .collect();
    let k = claim::stick_slip_between_layers(&runs, Family::Random, 0.7);
    assert_eq!(k.verdict, Reproduced, "{k:?}");
    let k = claim::stick_slip_between_layers(&mk(&carried), Family::Random, 0.7);
    assert_eq!(k.verdict, NotReproduced, "{k:?}");
}

#[test]
fn the_asymmetry_checks_reach_every_verdict() {
    // gamma+ > gamma- (friction higher moving +x) on `lo_minus`; its mirror the other way
    let series = |plus_hi: bool| -> SlidingRecord {
        let mut r = synth(20, 20, 1e-7, 0.0, &|_| 0.0);
        for (i, s) in r.samples.iter_mut().enumerate() {
            let v = if (i / 7) % 2 == 0 { 1e-3 } else { -1e-3 };
            let g = if (v > 0.0) == plus_hi { 2.0 } else { 1.0 };
            s.vx_bottom = v * (1.0 + 0.1 * ((i % 5) as f64));
            s.tangential_x = -g * s.vx_bottom;
        }
        r
    };
    let hi_plus = series(true); // drift expected towards -x
    let hi_minus = series(false); // towards +x
    let g = analyse(&hi_plus, P).gammas_bottom;
    assert!(
        (g.plus - 2.0).abs() < 1e-9 && (g.minus - 1.0).abs() < 1e-9,
        "{g:?}"
    );
    let runs = |agree: usize, n: usize| -> Vec<SlidingResult> {
        (0..n)
            .flat_map(|s| {
                let ok = s < agree;
                let seed = s as u64 + 1;
                vec![
                    result(
                        "bl",
                        Family::Ordered,
                        0.7,
                        seed,
                        if ok { -1e-3 } else { 1e-3 },
                        &hi_plus,
                    ),
                    result(
                        "br",
                        Family::Ordered,
                        0.7,
                        seed,
                        if ok { 1e-3 } else { -1e-3 },
                        &hi_minus,
                    ),
                ]
            })
            .collect()
    };
    let c = claim::drift_towards_lower_friction(&runs(5, 5));
    assert_eq!(c.verdict, Reproduced, "{c:?}");
    assert_eq!(c.value, 1.0);
    let c = claim::drift_towards_lower_friction(&runs(2, 5));
    assert_eq!(c.verdict, NotReproduced, "{c:?}");
    let c = claim::drift_towards_lower_friction(&runs(1, 1));
    assert_eq!(c.verdict, Inconclusive, "{c:?}");
    let m = claim::mirror_swaps_gammas(&runs(5, 5), ["bl", "br"]);
    assert_eq!(m.verdict, Reproduced, "{m:?}");
    assert_eq!(m.details["qualifying_pairs"], 5);
    // no swap: both of the same sign
    let same: Vec<SlidingResult> = (1..=5)
        .flat_map(|s| {
            vec![
                result("bl", Family::Ordered, 0.7, s, -1e-3, &hi_plus),
                result("br", Family::Ordered, 0.7, s, 1e-3, &hi_plus),
            ]
        })
        .collect();
    assert_eq!(
        claim::mirror_swaps_gammas(&same, ["bl", "br"]).verdict,
        NotReproduced
    );
    assert_eq!(
        claim::mirror_swaps_gammas(&[], ["bl", "br"]).verdict,
        Inconclusive
    );
    // the pure rule and its interval
    assert_eq!(decide_binomial(10, 10).0, Reproduced);
    assert_eq!(decide_binomial(5, 10).0, NotReproduced);
    assert_eq!(decide_binomial(3, 3).0, Inconclusive);
    assert_eq!(decide_binomial(0, 0).0, Inconclusive);
    let (lo, hi) = rules::wilson(10, 10, 2.0);
    assert!(
        (lo - 5.0 / 7.0).abs() < 1e-12 && (hi - 1.0).abs() < 1e-12,
        "{lo} {hi}"
    );
}

// ---- a tiny real sweep ----

fn r6(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let e = 10f64.powi(5 - x.abs().log10().floor() as i32);
    (x * e).round() / e
}

#[test]
fn tiny_sliding_sweep_snapshot_and_resume() {
    let timing = Timing {
        transient: 0.02,
        measure: 0.2,
        block: 0.05,
        sample: 1.35e-3,
    };
    let fams = vec![
        (
            claim::FamilySpec {
                label: "bl".into(),
                family: Family::Ordered,
                scene: scene("quasi2d_ordered_bl", 0.05),
                source: "quasi2d_ordered_bl".into(),
            },
            vec![0.7],
        ),
        (
            claim::FamilySpec {
                label: "random".into(),
                family: Family::Random,
                scene: scene("quasi2d_random", 0.3),
                source: "quasi2d_random".into(),
            },
            vec![1.5],
        ),
    ];
    let members: Vec<SlidingRun> = claim::members(&fams, &[1], timing).unwrap();
    let d = TempDir::new("sliding-sweep");
    let opts = |threads| SweepOptions {
        dir: d.path().to_path_buf(),
        shard: Shard::ALL,
        threads,
        progress: false,
    };
    let (a, st) = run_members(&members, &opts(2)).unwrap();
    assert_eq!(st.ran, 2);
    let (b, st) = run_members(&members, &opts(1)).unwrap();
    assert_eq!(
        st.ran, 0,
        "a restarted sweep reuses every run (NaN fields included)"
    );
    let res: Vec<SlidingResult> = a.into_iter().map(|x| x.2).collect();
    let back: Vec<SlidingResult> = b.into_iter().map(|x| x.2).collect();
    assert_eq!(
        serde_json::to_string(&res).unwrap(),
        serde_json::to_string(&back).unwrap()
    );
    for r in &res {
        let an = &r.analysis;
        // 0.2 s in blocks of 0.05 s, sampled every 10 steps, plus the sample before the window
        assert_eq!(an.decomposition.samples, 4 * 3700 / 10 + 1);
        assert_eq!(an.decomposition.blocks.len(), 4);
        let dcm = r.drift.vx_mean * r.drift.measured;
        assert!(
            (an.decomposition.dx_cm - dcm).abs() < 1e-12,
            "the dense record spans the drift's window: {} vs {dcm}",
            an.decomposition.dx_cm
        );
        assert_eq!(r.excerpt.t.len(), 742, "0.1 s every 10 steps, both ends");
        assert!(!r.detail.is_empty());
        assert_eq!(r.structure.is_some(), r.family == Family::Ordered);
    }
    let checks = claim::checks(&res);
    let snap = serde_json::json!({
        "runs": res.iter().map(|r| {
            let a = &r.analysis;
            serde_json::json!({
                "label": r.label, "gamma": r.gamma, "layers": [a.bottom_grains, a.second_grains],
                "vx_mean": r6(r.drift.vx_mean), "dx_cm": r6(a.decomposition.dx_cm),
                "dx_sliding": r6(a.decomposition.dx_sliding), "dx_stuck": r6(a.decomposition.dx_stuck),
                "dx_flight": r6(a.decomposition.dx_flight),
                "time": [r6(a.decomposition.time_sliding), r6(a.decomposition.time_stuck),
                    r6(a.decomposition.time_flight)],
                "time_cap": r6(a.decomposition_cap.time_sliding), "agreement": r6(a.agreement),
                "events": a.stick_slip.as_ref().map(|s| s.events),
                "gamma_pm": [r6(a.gammas_bottom.plus), r6(a.gammas_bottom.minus)],
                "grain_capped": r6(a.sliding_fraction.grain_capped_fraction),
                "intact": r.structure.as_ref().map(|s| r6(s.intact_fraction)),
            })
        }).collect::<Vec<_>>(),
        "checks": checks.iter().map(|c| serde_json::json!({"name": c.name, "verdict": c.verdict,
            "value": r6(c.value)})).collect::<Vec<_>>(),
    });
    insta::assert_json_snapshot!("tiny_sliding_sweep", snap);
    // the outputs are written
    let out = TempDir::new("sliding-report");
    let figs = claim::write_outputs(&out, &res).unwrap();
    for (f, _) in &figs {
        assert!(out.join(f).exists(), "{f}");
    }
    assert!(out.join("runs.csv").exists());
    let _: Verdict = checks[0].verdict;
}

#[test]
fn results_with_nan_fields_read_back() {
    // no contact at all and no motion: the gammas, fractions and sliding fractions are NaN,
    // which serde_json writes as null
    let mut rec = synth(2, 20, 0.0, 0.0, &|_| 0.0);
    for s in &mut rec.samples {
        s.contacts = 0;
        s.vx_bottom = 0.0;
        s.vx_touching = 0.0;
    }
    let a = analyse(&rec, P);
    assert!(a.gammas_bottom.plus.is_nan() && a.sliding_fraction.fraction_fc.is_nan());
    assert!(a.fractions.sliding.value.is_nan());
    let r = SlidingResult::synthetic("random", Family::Random, 0.7, 1, 0.0, 1.0, a);
    let text = serde_json::to_string(&r).unwrap();
    let back: SlidingResult = serde_json::from_str(&text).expect("NaN reads back");
    assert_eq!(serde_json::to_string(&back).unwrap(), text);
}

/// The identity of the module docs: with a vanishing time mean of the force, `gamma+ /
/// gamma- = |S_v-| / S_v+` whatever the force law, so the side of lower `gamma` is the sign of
/// the mean velocity.
#[test]
fn gamma_asymmetry_follows_from_momentum_balance() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
    for case in 0..50 {
        let n = 2000;
        let drift: f64 = rng.gen_range(-0.5..0.5);
        let v: Vec<f64> = (0..n).map(|_| drift + rng.gen_range(-1.0..1.0)).collect();
        // any force law, even one that is symmetric or pushes along v, then its mean removed
        let a: f64 = rng.gen_range(-2.0..2.0);
        let mut f: Vec<f64> = v
            .iter()
            .map(|&x| -a * x - 0.3 * x * x * x + rng.gen_range(-0.2..0.2))
            .collect();
        let m = f.iter().sum::<f64>() / n as f64;
        f.iter_mut().for_each(|x| *x -= m);
        let g = gammas(&f, &v, n);
        let sp: f64 = v.iter().filter(|&&x| x > 0.0).sum();
        let sm: f64 = v.iter().filter(|&&x| x < 0.0).map(|x| -x).sum();
        let ratio = g.plus / g.minus;
        assert!(
            (ratio - sm / sp).abs() < 1e-9 * ratio,
            "case {case}: {ratio} vs {}",
            sm / sp
        );
        let mean_v = v.iter().sum::<f64>() / n as f64;
        assert_eq!(g.plus < g.minus, mean_v > 0.0, "case {case}");
    }
}

// ---- the ordered pair's reading and the report directories ----

fn scenes_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/scenes")
}

#[test]
fn the_mirror_pair_is_bl_and_br_of_the_reading() {
    let cfg = SweepConfig {
        scenes: scenes_dir(),
        ..SweepConfig::default()
    };
    let default = ordered::reading(None).unwrap();
    assert_eq!(default.name(), ordered::DEFAULT_READING);
    let pair = claim::mirror_pair(&cfg, default).unwrap();
    assert_eq!(
        pair.iter().map(|f| f.label.as_str()).collect::<Vec<_>>(),
        claim::MIRROR_LABELS
    );
    let digests: Vec<String> = pair
        .iter()
        .map(|f| {
            assert_eq!(f.family, Family::Ordered);
            let v = f.scene.validate(&f.label).expect("valid");
            assert!(structure_spec(&v).is_some(), "{} is hexagonal", f.label);
            build(&f.scene, &f.label, &BuildOptions::default())
                .expect("build")
                .state
                .digest()
        })
        .collect();
    // when the default reading is the committed scenes' (today's), its BL/BR are the committed ones
    let today = ordered::reading(Some(ordered::TODAY_READING)).unwrap();
    if default == today {
        for (k, stem) in ["quasi2d_ordered_bl", "quasi2d_ordered_br"]
            .iter()
            .enumerate()
        {
            let s = load_scene(&scenes_dir().join(format!("{stem}.toml")))
                .unwrap()
                .into_scene();
            let d = build(&s, stem, &BuildOptions::default())
                .unwrap()
                .state
                .digest();
            assert_eq!(digests[k], d, "{stem}");
        }
    }
    // another reading gives other packings
    let other = ordered::reading(Some("eight_columns-nosettle")).unwrap();
    let [bl8, _] = claim::mirror_pair(&cfg, other).unwrap();
    assert_ne!(
        build(&bl8.scene, "bl8", &BuildOptions::default())
            .unwrap()
            .state
            .digest(),
        digests[0]
    );
    assert!(
        bl8.source.contains("eight_columns-nosettle"),
        "{}",
        bl8.source
    );
}

#[test]
fn claim_sliding_writes_the_quick_full_and_reading_directories() {
    let t = TempDir::new("sliding-claim");
    let tiny = SweepConfig {
        gammas: Some(vec![0.7]),
        seeds: Some(1),
        time: Some(0.1),
        block: Some(0.05),
        transient: Some(0.0),
        threads: 2,
        runs_dir: t.join("runs"),
        scenes: scenes_dir(),
        progress: false,
        ..SweepConfig::default()
    };
    let ordered_only = SceneChoice {
        skip_random: true,
        ..SceneChoice::default()
    };
    let started = std::time::Instant::now();
    // a reading other than the default writes under <report root>/readings/<reading>/
    let reading = "eight_columns-nosettle";
    assert_ne!(reading, ordered::DEFAULT_READING);
    let cfg = SweepConfig {
        report: Some(t.join("report")),
        reading: Some(reading.into()),
        ..tiny.clone()
    };
    let v = claim::claim_sliding(&cfg, &ordered_only, started).expect("claim");
    assert!(v.is_some());
    let dir = t
        .join("report/readings")
        .join(reading)
        .join("claim_sliding");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["metrics"]["reading"], reading);
    assert_eq!(summary["runs"], 2);
    assert!(summary["metrics"]["timings"]["default"]["wall_seconds"].is_number());
    assert!(!t.join("report/claim_sliding").exists());
    // the quick default and --full roots, as every DEM claim
    assert_eq!(
        ordered::reading_config(&tiny)
            .unwrap()
            .1
            .report_dir("claim_sliding"),
        Path::new("report/quick/claim_sliding")
    );
    let full = SweepConfig {
        full: true,
        reading: Some(reading.into()),
        ..tiny.clone()
    };
    assert_eq!(
        ordered::reading_config(&full)
            .unwrap()
            .1
            .report_dir("claim_sliding"),
        Path::new("report/readings/eight_columns-nosettle/claim_sliding")
    );
    // errors name the option
    let bad = SweepConfig {
        reading: Some("no_such".into()),
        ..cfg.clone()
    };
    let e = claim::claim_sliding(&bad, &ordered_only, started)
        .expect_err("unknown reading")
        .to_string();
    assert!(e.starts_with("--reading"), "{e}");
    let none = SceneChoice {
        skip_ordered: true,
        skip_random: true,
        ..SceneChoice::default()
    };
    let e = claim::claim_sliding(&cfg, &none, started)
        .expect_err("nothing to run")
        .to_string();
    assert!(e.contains("nothing to run"), "{e}");
}
