//! The regime map's pieces (issue 28), each on inputs whose answer is known: the fluidity
//! measure on synthetic configurations, the plate-contact counter on one grain, the digest of
//! a run with and without the new observers, the boundary rule on synthetic tables reaching
//! every outcome, the restitution calibration, the variants and the null model.

mod common;

use granular_drift::build::{build, BuildOptions};
use granular_drift::engine::Simulation;
use granular_drift::observe::fluidity::{lag_change, FluidityProbe, BOND_BREAK, BOND_FORM};
use granular_drift::observe::touch::TouchCounter;
use granular_drift::observe::{self, Observer};
use granular_drift::scene::{GrainSpec, ListSpec, MotionSpec, ParticlesSpec, PouredSpec, Scene};
use granular_drift::study::claims::harness::SweepConfig;
use granular_drift::study::regimes::null::{self, StoredRun};
use granular_drift::study::regimes::restitution;
use granular_drift::study::regimes::rules::{
    upper_edge, validity, Clarity, Edge, Row, Vote, DRIFT_FLOOR_RMIN,
};
use granular_drift::study::regimes::screen;
use granular_drift::study::regimes::variants::{self, Change, Families};
use rand::{Rng, SeedableRng};
use std::fmt::Write as _;

const R: f64 = 2e-3;
const PERIOD: f64 = 0.036;

/// A hexagonal crystal of 7 rows of 9 sites, R = 2 mm, x period 36 mm (unwrapped positions).
fn crystal() -> Vec<[f64; 3]> {
    let mut out = Vec::new();
    for r in 0..7 {
        for c in 0..9 {
            let x = 2.0 * R * c as f64 + if r % 2 == 1 { R } else { 0.0 };
            let z = R + r as f64 * 3f64.sqrt() * R;
            out.push([x, 0.002, z]);
        }
    }
    out
}

fn jitter(x: &[[f64; 3]], sigma: f64, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    x.iter()
        .map(|p| {
            let mut q = *p;
            q[0] += sigma * (rng.gen::<f64>() - 0.5) * 2.0;
            q[2] += sigma * (rng.gen::<f64>() - 0.5) * 2.0;
            q
        })
        .collect()
}

#[test]
fn a_rigid_drifting_crystal_is_not_fluid_and_a_shuffled_one_is() {
    let a = crystal();
    let n = a.len();
    let radius = vec![R; n];
    let mass = vec![1.0; n];
    let per = [PERIOD, 0.0, 0.0];
    // the whole crystal drifts 50 mm (more than a period) and rises 3 mm: nothing changes
    let drifted: Vec<[f64; 3]> = a
        .iter()
        .map(|p| [p[0] + 0.05, p[1], p[2] + 0.003])
        .collect();
    let c = lag_change(&a, &drifted, &radius, &mass, per, R);
    assert!(c.msd_rel < 1e-20, "rigid drift: msd_rel {}", c.msd_rel);
    assert_eq!(c.changed, 0);
    // with rattling of 5 % of R in the cages on top: still not fluid
    let rattled = jitter(&drifted, 0.05 * R, 1);
    let c = lag_change(&jitter(&a, 0.05 * R, 2), &rattled, &radius, &mass, per, R);
    assert!(c.msd_rel < 0.01, "rattling crystal: msd_rel {}", c.msd_rel);
    assert_eq!(c.changed, 0, "rattling changes no neighbour (hysteresis)");
    // shuffled: every grain takes the site of another chosen at random
    let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
    let mut perm: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        perm.swap(i, rng.gen_range(0..=i));
    }
    let shuffled: Vec<[f64; 3]> = perm.iter().map(|&j| a[j]).collect();
    let c = lag_change(&a, &shuffled, &radius, &mass, per, R);
    assert!(c.msd_rel > 10.0, "shuffled: msd_rel {}", c.msd_rel);
    assert!(
        c.changed_fraction > 0.9,
        "shuffled: changed fraction {}",
        c.changed_fraction
    );
    // the rule reads the measures
    let row = |msd, changed| Row {
        msd_rel: msd,
        changed_fraction: changed,
        ..synthetic_row(1.0, 1, 0.0, 1.0)
    };
    assert_eq!(row(0.0, 0.0).fluid(), Some(false));
    assert_eq!(row(c.msd_rel, c.changed_fraction).fluid(), Some(true));
    assert_eq!(row(c.msd_rel, c.changed_fraction).fluid_msd(), Some(true));
}

#[test]
fn one_grain_that_moves_out_of_its_bonds_changes_neighbours() {
    // two grains at contact; one moves across the hysteresis band: bonded -> apart
    let s = 2.0 * R;
    let a = vec![[0.0, 0.0, 0.0], [s, 0.0, 0.0]];
    let radius = vec![R; 2];
    let mass = vec![1.0; 2];
    let per = [0.0; 3];
    let moved = |d: f64| vec![[0.0, 0.0, 0.0], [d, 0.0, 0.0]];
    let c = lag_change(&a, &moved(1.01 * BOND_BREAK * s), &radius, &mass, per, R);
    assert_eq!(c.changed, 2);
    // inside the band: no change either way
    let c = lag_change(
        &a,
        &moved(0.5 * (BOND_FORM + BOND_BREAK) * s),
        &radius,
        &mass,
        per,
        R,
    );
    assert_eq!(c.changed, 0);
    // across the period: the minimum image counts (grain 1 at x = 36 mm - s is at contact)
    let per = [PERIOD, 0.0, 0.0];
    let b = vec![[0.0, 0.0, 0.0], [PERIOD - s, 0.0, 0.0]];
    let c = lag_change(&a, &b, &radius, &mass, per, R);
    assert_eq!(c.changed, 0, "still bonded through the periodic boundary");
}

fn random_scene() -> Scene {
    let p = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/experiments/scenes/quasi2d_random.toml"
    );
    let mut s = Scene::from_file(std::path::Path::new(p)).expect("scene");
    if let ParticlesSpec::Poured(PouredSpec { settle_time, .. }) = &mut s.particles {
        *settle_time = 0.3;
    }
    s
}

fn set_gamma(s: &mut Scene, gamma: f64) {
    for w in &mut s.walls {
        if let MotionSpec::Vibrating(v) = &mut w.motion {
            v.gamma = Some(gamma);
            v.amplitude = None;
        }
    }
}

fn one_grain(z: f64, lid: Option<f64>) -> Simulation {
    let mut s = random_scene();
    s.particles = ParticlesSpec::List(ListSpec {
        grains: vec![GrainSpec {
            radius: R,
            pos: [0.01, 0.0025, z],
            vel: [0.0; 3],
            omega: [0.0; 3],
        }],
    });
    for w in &mut s.walls {
        w.motion = MotionSpec::Static;
    }
    if let Some(l) = lid {
        let top = s.walls.iter_mut().find(|w| w.normal == "-z").expect("lid");
        top.position = l;
    }
    build(&s, "one grain", &BuildOptions::default()).expect("build")
}

#[test]
fn the_touch_counter_sees_a_flight_and_a_squeezed_grain() {
    // dropped from 5 mm: free fall for 32 ms, a contact of about 0.5 ms, then a bounce
    let mut sim = one_grain(R + 5e-3, None);
    let steps = (0.04 / sim.dt).round() as u64;
    let mut t = TouchCounter::start(&sim, 10);
    observe::drive(&mut sim, steps, &mut [&mut t]).expect("drive");
    let r = t.finish();
    assert!(r.has_bottom && r.has_lid);
    assert_eq!(r.samples as u64, steps / 10);
    let f = r.flight_fraction();
    assert!(
        (0.005..0.03).contains(&(1.0 - f)),
        "in contact for {:.4} of the time",
        1.0 - f
    );
    assert_eq!(r.lid_samples, 0);
    assert_eq!(r.lid_fraction(), 0.0);
    // squeezed between the plate and a lid 10 um too low: always on both, the lid pushing far
    // more than the weight
    let mut sim = one_grain(R, Some(2.0 * R - 1e-5));
    let mut t = TouchCounter::start(&sim, 10);
    observe::drive(&mut sim, 2000, &mut [&mut t]).expect("drive");
    let r = t.finish();
    assert_eq!(r.flight_samples, 0);
    assert_eq!(r.lid_fraction(), 1.0);
    assert!(
        r.lid_force_over_weight() > 5.0,
        "lid force / weight {}",
        r.lid_force_over_weight()
    );
    assert!(r.lid_force_max_over_weight() >= r.lid_force_over_weight());
}

#[test]
fn the_new_observers_leave_the_digest_unchanged() {
    let mut s = random_scene();
    set_gamma(&mut s, 3.0);
    let mut plain = build(&s, "plain", &BuildOptions::default()).expect("build");
    let mut watched = build(&s, "watched", &BuildOptions::default()).expect("build");
    assert_eq!(plain.state.digest(), watched.state.digest(), "same build");
    let steps = (0.3 / plain.dt).round() as u64;
    plain.run(steps).expect("run");
    let lag = (0.1 / watched.dt).round() as u64;
    let mut fl = FluidityProbe::start(&watched, lag);
    let mut touch = TouchCounter::start(&watched, 10);
    {
        let mut obs: Vec<&mut dyn Observer> = vec![&mut fl, &mut touch];
        observe::drive(&mut watched, steps, &mut obs).expect("drive");
    }
    assert_eq!(
        plain.state.digest(),
        watched.state.digest(),
        "the fluidity probe and the touch counter must not change the motion"
    );
    let rec = fl.finish();
    assert_eq!(rec.msd_rel.len() as u64, steps / lag);
    assert!(rec.mean_msd_rel().is_finite());
    let t = touch.finish();
    assert_eq!(t.samples as u64, steps / 10);
    assert!(
        t.flight_fraction() > 0.0,
        "Gamma 3 throws the packing off the plate"
    );
}

/// A completed synthetic run at `gamma` with `seed`, drift `vx +- se` over a 10 s window.
fn synthetic_row(gamma: f64, seed: u64, vx: f64, se: f64) -> Row {
    Row {
        variant: "paper".into(),
        reading: None,
        packing: "random".into(),
        gamma,
        seed,
        stopped: None,
        rmin: 1.5e-3,
        measured: 10.0,
        vx_mean: vx,
        vx_se: se,
        blocking: 1.0,
        vx_var: 0.0,
        intact_fraction: f64::NAN,
        msd_rel: f64::NAN,
        changed_fraction: f64::NAN,
        flight_fraction: f64::NAN,
        sliding_fraction: f64::NAN,
        lid_fraction: f64::NAN,
        lid_force_over_weight: f64::NAN,
        cpu_seconds: 0.0,
    }
}

fn v(gamma: f64, yes: usize, n: usize) -> Vote {
    Vote { gamma, yes, n }
}

#[test]
fn votes_are_clear_with_three_unanimous_seeds_or_four_of_five() {
    assert_eq!(v(1.0, 3, 3).clarity(), Clarity::ClearYes);
    assert_eq!(v(1.0, 2, 3).clarity(), Clarity::Mixed);
    assert_eq!(v(1.0, 0, 3).clarity(), Clarity::ClearNo);
    assert_eq!(v(1.0, 4, 5).clarity(), Clarity::ClearYes);
    assert_eq!(v(1.0, 3, 5).clarity(), Clarity::Mixed);
    assert_eq!(v(1.0, 1, 5).clarity(), Clarity::ClearNo);
    assert!(v(1.0, 2, 4).clarity() == Clarity::Mixed && !v(1.0, 2, 4).majority());
    assert!(v(1.0, 3, 5).majority());
}

#[test]
fn the_boundary_rule_reaches_every_outcome() {
    // no data
    assert_eq!(upper_edge(&[]).edge, Edge::NoData);
    assert_eq!(upper_edge(&[v(1.0, 0, 0)]).edge, Edge::NoData);
    // inside, clean: yes yes | no no
    let b = upper_edge(&[v(0.5, 5, 5), v(1.0, 5, 5), v(2.0, 0, 5), v(4.0, 0, 5)]);
    assert_eq!(b.edge, Edge::Inside);
    assert_eq!((b.last_yes, b.first_no), (Some(1.0), Some(2.0)));
    assert_eq!(b.estimate, Some(2f64.sqrt()));
    assert_eq!((b.lo, b.hi), (Some(1.0), Some(2.0)));
    assert!(b.monotone);
    // inside, the seeds undecided on both sides of the bracket widen the interval
    let b = upper_edge(&[
        v(0.5, 5, 5),
        v(1.0, 3, 5),
        v(2.0, 2, 5),
        v(4.0, 1, 5),
        v(8.0, 0, 5),
    ]);
    assert_eq!((b.last_yes, b.first_no), (Some(1.0), Some(2.0)));
    assert_eq!((b.lo, b.hi), (Some(0.5), Some(4.0)));
    // inside with open ends: no clear point on either side
    let b = upper_edge(&[v(0.5, 2, 3), v(1.0, 1, 3)]);
    assert_eq!(b.edge, Edge::Inside);
    assert_eq!((b.lo, b.hi), (None, None));
    // below the grid: not even the lowest point is most seeds
    let b = upper_edge(&[v(0.5, 1, 3), v(1.0, 0, 3)]);
    assert_eq!(b.edge, Edge::Below);
    assert_eq!((b.estimate, b.lo, b.hi), (None, None, Some(1.0)));
    // above the grid
    let b = upper_edge(&[v(0.5, 3, 3), v(1.0, 2, 3)]);
    assert_eq!(b.edge, Edge::Above);
    assert_eq!((b.last_yes, b.lo, b.hi), (Some(1.0), Some(0.5), None));
    // re-entrant: the regime comes back above a gap; the last edge counts and is flagged
    let b = upper_edge(&[v(4.0, 0, 3), v(0.5, 3, 3), v(1.0, 0, 3), v(2.0, 3, 3)]);
    assert_eq!(b.edge, Edge::Inside, "the votes need not be sorted");
    assert_eq!((b.last_yes, b.first_no), (Some(2.0), Some(4.0)));
    assert!(!b.monotone);
}

/// Item 4's trigger reads a boundary's interval: a paper value inside it (open ends included)
/// is reached; no data reaches nothing.
#[test]
fn a_paper_value_is_reached_inside_the_interval() {
    use granular_drift::study::regimes::report::interval_contains;
    let b = upper_edge(&[v(0.5, 5, 5), v(1.0, 5, 5), v(2.0, 0, 5), v(4.0, 0, 5)]);
    assert!(interval_contains(&b, 1.5) && interval_contains(&b, 2.0));
    assert!(!interval_contains(&b, 3.0) && !interval_contains(&b, 0.9));
    let above = upper_edge(&[v(0.5, 3, 3), v(1.0, 2, 3)]);
    assert!(interval_contains(&above, 3.0), "open above the grid");
    assert!(!interval_contains(&upper_edge(&[]), 3.0));
}

#[test]
fn a_drift_counts_above_three_corrected_errors_and_the_floor() {
    // 10 s window, R_min 1.5 mm: the floor is 0.1 R_min / 10 s = 15 um/s
    let floor = DRIFT_FLOOR_RMIN * 1.5e-3 / 10.0;
    assert_eq!(
        synthetic_row(1.0, 1, 10.0 * floor, floor).drift_significant(),
        Some(true)
    );
    assert_eq!(
        synthetic_row(1.0, 1, 10.0 * floor, 4.0 * floor).drift_significant(),
        Some(false)
    );
    // significant (z = 100) but below the floor
    assert_eq!(
        synthetic_row(1.0, 1, 0.5 * floor, 0.005 * floor).drift_significant(),
        Some(false)
    );
    // the blocking ratio inflates the error: z = 5 becomes 2.5
    let mut r = synthetic_row(1.0, 1, 5.0 * floor, floor);
    assert_eq!(r.drift_significant(), Some(true));
    r.blocking = 2.0;
    assert_eq!(r.drift_significant(), Some(false));
    // a ratio below 1 never shrinks it
    r.blocking = 0.5;
    assert_eq!(r.corrected_se(), floor);
    // a stopped run does not vote, and the validity boundary finds it
    let mut s = synthetic_row(2.0, 2, 0.0, 1.0);
    s.stopped = Some(0.4);
    assert_eq!(s.drift_significant(), None);
    let rows = [
        synthetic_row(1.0, 1, 0.0, 1.0),
        s.clone(),
        synthetic_row(2.0, 1, 0.0, 1.0),
    ];
    let refs: Vec<&Row> = rows.iter().collect();
    let val = validity(&refs);
    assert_eq!((val.first_stop, val.last_clean), (Some(2.0), Some(1.0)));
    assert_eq!(val.stops, vec![(2.0, 1, 2)]);
    assert_eq!(validity(&refs[..1]).first_stop, None);
}

#[test]
fn the_map_labels_points_and_finds_its_boundaries() {
    use granular_drift::study::regimes::map::build_map;
    let floor = DRIFT_FLOOR_RMIN * 1.5e-3 / 10.0;
    let mut rows = Vec::new();
    for (g, drifting, changed) in [(0.5, 3, 0.0), (1.0, 3, 0.1), (2.0, 1, 0.7), (4.0, 0, 0.9)] {
        for s in 0..3u64 {
            let vx = if (s as usize) < drifting {
                10.0 * floor
            } else {
                0.0
            };
            rows.push(Row {
                changed_fraction: changed,
                msd_rel: 4.0 * changed,
                ..synthetic_row(g, s + 1, vx, floor)
            });
            rows.push(Row {
                reading: Some("r1".into()),
                packing: "bl".into(),
                intact_fraction: if g < 1.5 { 1.0 } else { 0.0 },
                ..synthetic_row(g, s + 1, 0.0, floor)
            });
        }
    }
    let m = build_map("paper", &rows);
    let gd = m.gamma_d.expect("random");
    assert_eq!((gd.last_yes, gd.first_no), (Some(1.0), Some(2.0)));
    let gf = m.gamma_f.expect("random");
    assert_eq!((gf.last_yes, gf.first_no), (Some(1.0), Some(2.0)));
    assert_eq!(m.gamma_s.len(), 1);
    assert_eq!(m.gamma_s[0].of, "r1");
    assert_eq!(m.gamma_s[0].boundary.first_no, Some(2.0));
    assert_eq!(m.gamma_s_family[0].of, "r1/bl");
    let p = m
        .points
        .iter()
        .find(|p| p.family == "r1/bl" && p.gamma == 2.0)
        .expect("point");
    assert_eq!(p.labels.intact, Some(false));
    let p = m
        .points
        .iter()
        .find(|p| p.family == "random" && p.gamma == 4.0)
        .expect("point");
    assert_eq!(
        (p.labels.fluid, p.labels.drift_significant),
        (Some(true), Some(false))
    );
    assert_eq!(p.labels.intact, None);
    // the report of a screen of two variants: every file, the labels in the summary
    use granular_drift::study::regimes::report::{self, PlanSummary, Screen};
    let mut e07 = rows.clone();
    for r in &mut e07 {
        r.variant = "e0.7".into();
        if r.reading.is_some() && r.gamma == 2.0 {
            r.intact_fraction = 1.0;
        }
    }
    let all: Vec<Row> = rows.iter().chain(&e07).cloned().collect();
    let screen = Screen {
        plan: PlanSummary {
            full: false,
            random_gammas: vec![0.5, 1.0, 2.0, 4.0],
            ordered_gammas: vec![0.5, 1.0, 2.0, 4.0],
            random_seeds: 3,
            ordered_seeds: 3,
            readings: vec!["r1".into()],
            layouts: vec!["bl".into()],
            random_timing: (1.0, 10.0, 1.0),
            ordered_timing: (1.0, 10.0, 1.0),
        },
        rows: &all,
        maps: vec![
            (variants::by_name("paper").unwrap(), m.clone()),
            (variants::by_name("e0.7").unwrap(), build_map("e0.7", &e07)),
        ],
        restitution: &[],
        plate_restitution: &[(1.0, 0.69)],
        null: &[],
        ran: 0,
        reused: all.len(),
        wall_seconds: 0.0,
        command: "test".into(),
        cost: Default::default(),
    };
    let dir = common::TempDir::new("regimes-report");
    let readme = report::write(&dir, &screen).expect("report");
    for f in [
        "summary.json",
        "runs.csv",
        "points.csv",
        "boundaries.csv",
        "null_model.csv",
        "restitution.csv",
        "phase_diagram.png",
        "phase_diagrams_all.png",
        "boundary_shift.png",
    ] {
        assert!(dir.join(f).exists(), "{f} written");
    }
    let text = std::fs::read_to_string(readme).expect("readme");
    assert!(text.contains("| `e0.7` |"), "{text}");
    let sum: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let e = &sum["variants"][1];
    assert_eq!(e["name"], "e0.7");
    assert_eq!(e["boundaries"]["gamma_s"][0]["boundary"]["first_no"], 4.0);
    let lab = e["labels"]
        .as_array()
        .unwrap()
        .iter()
        .find(|l| l["family"] == "random" && l["gamma"] == 4.0)
        .unwrap();
    assert_eq!(lab["fluid"], true);
    // a partial screen says so: not complete, which variants did not run, how to run them
    assert_eq!(sum["schema"], report::SUMMARY_SCHEMA);
    assert_eq!(sum["complete"], false);
    assert_eq!(sum["variants_run"], serde_json::json!(["paper", "e0.7"]));
    let rest = sum["variants_not_run"].as_array().unwrap();
    assert_eq!(rest.len(), variants::variants().len() - 2);
    assert!(rest.iter().any(|v| v == "stiff_x10"));
    let cmd = sum["command_for_the_rest"].as_str().unwrap();
    assert!(cmd.contains("--full --variants e0.7,e0.95,"), "{cmd}");
    assert!(text.contains("**Not the whole screen (the quick default).**"));
    assert!(text.contains("## summary.json"));
}

#[test]
fn the_calibrated_gamma_n_are_the_rules_output() {
    let table = [
        (0.95, variants::GAMMA_N_E095),
        (0.9, variants::GAMMA_N_E090),
        (0.7, variants::GAMMA_N_E070),
    ];
    let found: Vec<f64> = table
        .iter()
        .map(|(e, _)| restitution::calibrate(*e).expect("calibrate"))
        .collect();
    println!("the rule gives gamma_n = {found:?}");
    for (&(e, g), &found) in table.iter().zip(&found) {
        assert_eq!(found, g, "the rule gives {found:e} for e = {e}");
        let got = restitution::calibration_restitution(g).expect("impact");
        assert!((got - e).abs() < 0.005, "gamma_n {g:e} gives e = {got}");
    }
    // the table's value is nearly elastic
    let e0 = restitution::calibration_restitution(restitution::GRAIN_GRAIN.gamma_n).expect("e0");
    assert!(e0 > 0.999, "the table's gamma_n gives e = {e0}");
    assert!(restitution::calibrate(1.5).is_err());
}

#[test]
fn every_variant_applies_to_its_families_and_the_scenes_stay_valid() {
    let vs = variants::variants();
    let mut names: Vec<&str> = vs.iter().map(|v| v.name).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), vs.len(), "names are unique");
    assert_eq!(vs[0].change, Change::Paper);
    let ordered_path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/experiments/scenes/quasi2d_ordered_fc.toml"
    );
    let ordered = Scene::from_file(std::path::Path::new(ordered_path)).expect("scene");
    let random = random_scene();
    for v in &vs {
        assert!(!v.justification.is_empty());
        assert!(
            v.paper_factor().is_finite(),
            "{}: group {}",
            v.name,
            v.group
        );
        for (base, is_random) in [(&random, true), (&ordered, false)] {
            if !v.changes(is_random) {
                continue;
            }
            let mut s = base.clone();
            v.apply(&mut s).unwrap_or_else(|e| panic!("{e}"));
            // as a sweep member: its own output section dropped
            s.output = Default::default();
            s.validate(v.name)
                .unwrap_or_else(|e| panic!("{}: {e}", v.name));
            let changed = s
                != Scene {
                    output: Default::default(),
                    ..base.clone()
                };
            let identity = matches!(v.change, Change::Paper | Change::PeakToPeak);
            assert_eq!(
                changed, !identity,
                "{}: the scene changes iff the variant does",
                v.name
            );
        }
    }
    // spot checks of what each kind changes
    let mut s = random.clone();
    variants::by_name("side_gap_+1e-3")
        .unwrap()
        .apply(&mut s)
        .unwrap();
    assert_eq!(s.domain.hi[1], 0.005005);
    let mut s = random.clone();
    variants::by_name("no_lid").unwrap().apply(&mut s).unwrap();
    assert!(s.walls.iter().all(|w| w.normal != "-z"));
    let mut s = random.clone();
    variants::by_name("lid_frictionless")
        .unwrap()
        .apply(&mut s)
        .unwrap();
    let lid = s.walls.iter().find(|w| w.normal == "-z").unwrap();
    assert_eq!(s.contacts[&lid.contact].mu, 0.0);
    assert_eq!(
        s.contacts["plate"].mu, 0.5,
        "the bottom plate keeps its friction"
    );
    let mut s = ordered.clone();
    variants::by_name("velocity_x0")
        .unwrap()
        .apply(&mut s)
        .unwrap();
    assert!(matches!(&s.particles, ParticlesSpec::Hexagonal(h) if h.velocity_std == 0.0));
    assert!(variants::by_name("velocity_x5")
        .unwrap()
        .apply(&mut random.clone())
        .is_err());
    assert_eq!(
        variants::by_name("velocity_x5").unwrap().families,
        Families::Ordered
    );
    assert_eq!(
        variants::by_name("peak_to_peak").unwrap().true_gamma(3.0),
        1.5
    );
}

fn stored(gamma: f64, seed: u64, vx: f64, se: f64) -> StoredRun {
    StoredRun {
        gamma,
        seed,
        vx_mean: vx,
        vx_se: se,
    }
}

#[test]
fn the_null_model_tells_noise_from_a_pattern() {
    let gammas: Vec<f64> = (0..11).map(|k| 0.8 + 0.025 * k as f64).collect();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
    // pure noise: zero-mean runs of spread 1 with block errors 0.5
    let noise: Vec<StoredRun> = gammas
        .iter()
        .flat_map(|&g| (1..=10).map(move |s| (g, s)))
        .map(|(g, s)| stored(g, s, rng.gen::<f64>() * 2.0 - 1.0, 0.5))
        .collect();
    let n = null::layout_null("bl", &noise, 5, 4000, 1).expect("null");
    assert_eq!(n.runs_per_point, 10);
    assert!(
        n.null.multiple_inversions > 0.9,
        "noise alone inverts the sign repeatedly"
    );
    assert!(n.p_sign_changes > 0.01);
    // a strong pattern: the sign alternates with Gamma, far beyond the noise
    let pattern: Vec<StoredRun> = gammas
        .iter()
        .enumerate()
        .flat_map(|(i, &g)| (1..=10).map(move |s| (i, g, s)))
        .map(|(i, g, s)| {
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
            stored(g, s, sign * (20.0 + 0.1 * s as f64), 0.5)
        })
        .collect();
    let p = null::layout_null("bl", &pattern, 5, 4000, 1).expect("null");
    assert_eq!(p.observed.significant_sign_changes, 10);
    assert!(p.p_significant_sign_changes < 0.01);
    assert_eq!(p.resampled.significant_sign_changes.q05, 10.0);
    // too few runs per point
    assert!(null::layout_null("bl", &pattern[..3], 5, 10, 1).is_none());
}

#[test]
fn the_null_model_reads_the_committed_ordered_runs() {
    let root = env!("CARGO_MANIFEST_DIR");
    let csv = std::fs::read_to_string(format!("{root}/report/claim_symmetry/runs.csv"))
        .expect("runs.csv");
    let runs = null::parse_runs_csv(&csv, "runs.csv").expect("parse");
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(format!("{root}/report/claim_symmetry/summary.json"))
            .expect("summary"),
    )
    .expect("json");
    let intact = null::intact_points(&summary, "summary.json").expect("intact points");
    let out = null::reading_null(&runs, &intact);
    let layouts: Vec<&str> = out.iter().map(|l| l.layout.as_str()).collect();
    assert!(
        !layouts.contains(&"fc"),
        "FC holds in the zoom: not a broken layout"
    );
    assert!(
        layouts.contains(&"bl") && layouts.contains(&"br"),
        "{layouts:?}"
    );
    for l in &out {
        assert_eq!(l.gammas.len(), 11);
        assert!(l.runs_per_point >= 5);
    }
    assert!(null::parse_runs_csv("family,gamma\nbl,x\n", "bad.csv").is_err());
}

#[test]
#[ignore = "prints the committed null model; run by hand"]
fn print_committed_null_model() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("report");
    for (reading, ls) in null::committed(&root).expect("null") {
        for l in ls {
            println!(
                "{reading} {}: obs sc {} sig-sc {} sig {} max {:.3e} | null sc {:.2} (P>=2 {:.3}) sig-sc {:.2} q95 max {:.3e} | resampled sc {:.2} sig-sc {:.2} | p {:.3} {:.3} {:.3}",
                l.layout, l.observed.sign_changes, l.observed.significant_sign_changes, l.observed.significant, l.observed.max_abs,
                l.null.sign_changes.mean, l.null.multiple_inversions, l.null.significant_sign_changes.mean, l.null.max_abs.q95,
                l.resampled.sign_changes.mean, l.resampled.significant_sign_changes.mean,
                l.p_sign_changes, l.p_significant_sign_changes, l.p_max_abs
            );
        }
    }
}

/// `x` with 6 significant digits (`-` for null).
fn r6(v: &serde_json::Value) -> String {
    match v.as_f64() {
        Some(0.0) => "0".into(),
        Some(x) => format!("{x:.5e}"),
        None => match v {
            serde_json::Value::Null => "-".into(),
            other => other.to_string(),
        },
    }
}

// ---- a tiny regime map, end to end ----
//
// A tiny regime map run end to end through `explore_regimes`'s library (issue 28): the random
// packing and the default reading's BL and FC at Gamma 0.5 and 4, one seed, 2 s windows, the
// paper's table only. The snapshot holds every label, vote and boundary of the map and the
// runs' measurements rounded to 6 significant digits (the runs are deterministic; a change
// here means the engine, a probe or a rule changed).

#[test]
fn a_tiny_map_is_stable() {
    let runs = common::TempDir::new("regimes-map-runs");
    let report = common::TempDir::new("regimes-map-report");
    let cfg = SweepConfig {
        gammas: Some(vec![0.5, 4.0]),
        seeds: Some(1),
        time: Some(2.0),
        transient: Some(0.2),
        runs_dir: runs.to_path_buf(),
        report: Some(report.to_path_buf()),
        scenes: std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/scenes"),
        progress: false,
        ..SweepConfig::default()
    };
    let opts = screen::Options {
        variants: Some(Vec::new()),
    };
    let readme = screen::run(&cfg, &opts, std::time::Instant::now(), "test")
        .expect("screen")
        .expect("complete");
    assert!(readme.exists());
    let dir = report.join(screen::NAME);
    let sum: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(sum["runs"], 6);
    let v = &sum["variants"][0];
    assert_eq!(v["name"], "paper");
    let mut snap = String::new();
    for (name, b) in [
        ("gamma_d", &v["boundaries"]["gamma_d"]),
        ("gamma_f", &v["boundaries"]["gamma_f"]),
        ("gamma_f_msd", &v["boundaries"]["gamma_f_msd"]),
    ] {
        let _ = writeln!(snap, "{name}: {}", b["text"].as_str().unwrap_or("-"));
    }
    for b in v["boundaries"]["gamma_s_family"].as_array().unwrap() {
        let _ = writeln!(
            snap,
            "gamma_s {}: {}",
            b["of"].as_str().unwrap(),
            b["boundary"]["text"].as_str().unwrap()
        );
    }
    for l in v["labels"].as_array().unwrap() {
        let _ = writeln!(
            snap,
            "{} G{}: intact {} fluid {} drift {} votes {}",
            l["family"].as_str().unwrap(),
            l["gamma"],
            l["intact"],
            l["fluid"],
            l["drift_significant"],
            l["votes"]
        );
    }
    // the runs' measurements
    let csv = std::fs::read_to_string(dir.join("runs.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let keep = [
        "family",
        "gamma",
        "seed",
        "stopped_at_s",
        "vx_mean_m_per_s",
        "vx_se_blocks",
        "intact_fraction",
        "msd_rel_rmin2",
        "changed_fraction",
        "flight_fraction",
        "sliding_fraction",
        "lid_fraction",
    ];
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        let cells: Vec<String> = keep
            .iter()
            .map(|k| {
                let i = header.iter().position(|h| h == k).unwrap();
                let s = f[i];
                match s.parse::<f64>() {
                    Ok(x) if k.contains("fraction") || k.contains("vx") || k.contains("msd") => {
                        r6(&serde_json::json!(x))
                    }
                    _ => s.to_string(),
                }
            })
            .collect();
        let _ = writeln!(snap, "{}", cells.join(" "));
    }
    insta::assert_snapshot!("regimes_tiny_map", snap);
}

#[test]
fn the_slurm_script_names_only_options_of_the_binary() {
    let script = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("experiments/slurm/explore_regimes.sh"),
    )
    .expect("experiments/slurm/explore_regimes.sh");
    let shards: usize = script
        .lines()
        .find_map(|l| l.strip_prefix("SHARDS="))
        .and_then(|v| v.trim().parse().ok())
        .expect("SHARDS=<n>");
    assert!(script.contains(&format!("#SBATCH --array=0-{}\n", shards - 1)));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_explore_regimes"))
        .arg("--help")
        .output()
        .expect("--help");
    let help = String::from_utf8_lossy(&out.stdout).to_string();
    let mut checked = 0;
    for line in script.lines() {
        if line.starts_with("exec ") || line.contains("explore_regimes --full --merge") {
            for flag in line.split_whitespace().filter(|w| w.starts_with("--")) {
                let flag = flag.trim_matches('"');
                assert!(help.contains(flag), "{flag} of `{line}` is not an option");
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 3, "the exec line and the two merges");
    assert!(script.contains("--shard \"${SLURM_ARRAY_TASK_ID}/${SHARDS}\""));
}

#[test]
fn the_slurm_script_states_the_full_screens_run_count() {
    use granular_drift::study::regimes::run::{members, Plan};
    let cfg = SweepConfig {
        full: true,
        scenes: std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/scenes"),
        ..SweepConfig::default()
    };
    let plan = screen::plan(&cfg, &screen::Options::default()).expect("plan");
    assert_eq!(plan, Plan::full());
    let fams = screen::families(&cfg, &plan).expect("families");
    let (runs, uses) = members(&plan, &fams).expect("members");
    let distinct: std::collections::BTreeSet<&str> = runs.iter().map(|m| m.key()).collect();
    assert_eq!(distinct.len(), runs.len());
    assert!(
        uses.len() > runs.len(),
        "peak_to_peak shares the paper's runs"
    );
    let script = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("experiments/slurm/explore_regimes.sh"),
    )
    .expect("experiments/slurm/explore_regimes.sh");
    let text = format!("# The full screen is {} distinct runs", runs.len());
    assert!(script.contains(&text), "the script does not say {text:?}");
}
