//! Exact mirror runs (`run.mirror_x`, `study::claims::ordered::mirror_pairs`): the mirrored initial state
//! is the mirror image of the built one, a run and its mirror stay mirror images until rounding
//! is amplified, and the pair verdict on synthetic drifts reaches all three outcomes.

use granular_drift::build::{initial_state, BuildOptions};
use granular_drift::model::lattice::mirrored_x;
use granular_drift::observe::structure::{IntactDrift, StructureRecord, StructureTrack};
use granular_drift::scene::{ParticlesSpec, Scene};
use granular_drift::study::claims::ordered::mirror_pairs::{divergence, pairs_reverse, Divergence};
use granular_drift::study::claims::run::{RunResult, StructureSummary};
use granular_drift::verdict::Verdict;
use std::path::Path;

fn bl_scene() -> Scene {
    let p =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/scenes/quasi2d_ordered_bl.toml");
    let mut s = Scene::from_file(&p).expect("BL scene");
    if let ParticlesSpec::Hexagonal(h) = &mut s.particles {
        h.settle_time = 0.05;
    }
    s
}

#[test]
fn the_mirrored_start_is_the_mirror_image_of_the_built_state() {
    let scene = bl_scene();
    let mut twin = scene.clone();
    twin.run.mirror_x = true;
    let va = scene.validate("bl").expect("valid");
    let vb = twin.validate("bl").expect("valid");
    let opts = BuildOptions::default();
    let a = initial_state(&va, &opts).expect("built");
    let b = initial_state(&vb, &opts).expect("built");
    let g = va.geom();
    let m = mirrored_x(&a, g.lo[0], g.hi[0] - g.lo[0]);
    assert_eq!(b.pos, m.pos);
    assert_eq!(b.vel, m.vel);
    assert_eq!(b.omega, m.omega);
    assert_eq!(b.image, m.image);
    // and it is a different state: the BL layout is not mirror-symmetric
    assert_ne!(a.pos, b.pos);
    // the option leaves the scene text of scenes without it unchanged
    let run_table = |s: &Scene| {
        let v: toml::Value = toml::from_str(&s.to_toml().expect("toml")).expect("parse");
        v["run"].get("mirror_x").cloned()
    };
    assert_eq!(run_table(&scene), None);
    assert_eq!(run_table(&twin), Some(toml::Value::Boolean(true)));
}

#[test]
fn a_run_and_its_mirror_stay_mirror_images_over_the_first_steps() {
    let d = divergence(&bl_scene(), "bl", 2000, 100).expect("runs");
    assert_eq!(d.steps.len(), d.residual.len());
    assert_eq!(d.steps.last(), Some(&2000));
    assert!(d.residual[0] < 1e-15, "start residual {}", d.residual[0]);
    // compared at every step: a first inexact step is the step itself, and kept
    if let Some(k) = d.first_inexact_step {
        let i = d.steps.iter().position(|&s| s == k).expect("kept");
        assert!(d.residual[i] > 0.0);
        assert!(d.residual[..i].iter().all(|&r| r == 0.0));
    }
    // A wrong mirror (a sign of v_x or of the spin) shows within a few steps at the level of
    // v dt ~ 1e-8 m; rounding needs far longer to grow to the horizon.
    let worst = d.residual.iter().cloned().fold(0.0, f64::max);
    assert!(worst < 1e-12, "residual over 2000 steps: {worst}");
    assert!(d.horizon_step.is_none());
}

fn run(seed: u64, drift: Option<(f64, f64)>) -> RunResult {
    let (m, se, t) = match drift {
        Some((m, se)) => (m, se, 10.0),
        None => (f64::NAN, f64::NAN, 0.0),
    };
    RunResult {
        label: "bl".into(),
        gamma: 1.25,
        seed,
        grains: 62,
        measured: 10.0,
        block: 1.0,
        vx_mean: m,
        vx_se: se,
        vx_blocks: Vec::new(),
        vx_var: 1.0,
        vx_var_se: 0.0,
        grain_stats: None,
        trace: None,
        plate: None,
        structure: Some(StructureSummary {
            record: StructureRecord {
                track: StructureTrack::new(),
                x_cm: Vec::new(),
            },
            intact: IntactDrift {
                window: (1.0, 11.0),
                intact_time: t,
                intact_fraction: t / 10.0,
                vx_mean: m,
                vx_se: se,
                blocks: Vec::new(),
            },
        }),
        spectrum: None,
        sliding: None,
        rotations: None,
        contacts: None,
        swirl: None,
        fluidity: None,
        touch: None,
        derived: None,
        wall_seconds: 0.0,
        cpu_seconds: None,
    }
}

fn div(horizon: Option<u64>) -> Divergence {
    Divergence {
        steps: vec![0, 100],
        residual: vec![0.0, 0.0],
        first_inexact_step: None,
        horizon_step: horizon,
        dt: 1e-5,
    }
}

#[test]
fn the_pair_verdict_reaches_all_three_outcomes() {
    let originals: Vec<RunResult> = (1..=4).map(|s| run(s, Some((1e-3, 1e-5)))).collect();
    let reversed: Vec<RunResult> = (1..=4).map(|s| run(s, Some((-1e-3, 1e-5)))).collect();
    let same: Vec<RunResult> = (1..=4).map(|s| run(s, Some((1e-3, 1e-5)))).collect();
    let half: Vec<RunResult> = (1..=4)
        .map(|s| run(s, Some((if s % 4 == 0 { 1e-3 } else { -1e-3 }, 1e-5))))
        .collect();
    let inside = div(Some(10_000)); // 0.1 s, inside a 1 s transient
    let c = pairs_reverse(&originals, &reversed, &inside, 1.0);
    assert_eq!(c.verdict, Verdict::Reproduced);
    assert_eq!(c.value, 1.0);
    assert_eq!(c.details["median_magnitude_ratio"], 1.0);
    let c = pairs_reverse(&originals, &same, &inside, 1.0);
    assert_eq!(c.verdict, Verdict::NotReproduced);
    assert_eq!(c.value, 0.0);
    let c = pairs_reverse(&originals, &half, &inside, 1.0);
    assert_eq!(c.verdict, Verdict::Inconclusive);
    assert_eq!(c.value, 0.75);
    // no horizon inside the transient: the pairs are not independent realizations
    let c = pairs_reverse(&originals, &reversed, &div(None), 1.0);
    assert_eq!(c.verdict, Verdict::Inconclusive);
    let c = pairs_reverse(&originals, &reversed, &div(Some(200_000)), 1.0);
    assert_eq!(c.verdict, Verdict::Inconclusive);
    // broken structures and insignificant drifts do not count
    let broken: Vec<RunResult> = (1..=4)
        .map(|s| run(s, if s <= 2 { None } else { Some((-1e-3, 1e-5)) }))
        .collect();
    let c = pairs_reverse(&originals, &broken, &inside, 1.0);
    assert_eq!(c.verdict, Verdict::Inconclusive, "two pairs < PAIRS_MIN");
    let noisy: Vec<RunResult> = (1..=4).map(|s| run(s, Some((-1e-3, 1e-3)))).collect();
    let c = pairs_reverse(&originals, &noisy, &inside, 1.0);
    assert!(c.value.is_nan());
    assert_eq!(c.verdict, Verdict::Inconclusive);
}

/// The pairs' originals are the ordered sweep's own runs at the plate Gamma (one stored result
/// for both), the mirrors are new members, and a full sweep has the zoom's number of seeds.
#[test]
fn the_pair_originals_are_the_sweeps_own_runs() {
    use granular_drift::study::claims::harness::SweepConfig;
    use granular_drift::study::claims::{layouts, ordered, run::PLATE_GAMMA};
    let cfg = SweepConfig {
        scenes: Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/scenes"),
        ..SweepConfig::default()
    };
    let reading = layouts::reading(None).expect("default reading");
    let (plan, scenes) = ordered::reading_scenes(&cfg, reading).expect("scenes");
    let pairs = ordered::mirror_pair_members(&cfg, &plan, &scenes).expect("pairs");
    let n = plan.seeds.len();
    assert_eq!(pairs.len(), 2 * n);
    let sweep: Vec<String> = ordered::members(&scenes, &plan, ordered::SeedPolicy::of(&cfg))
        .expect("members")
        .iter()
        .map(|m| m.key().to_string())
        .collect();
    for (k, m) in pairs.iter().enumerate() {
        assert_eq!(m.gamma, PLATE_GAMMA);
        assert_eq!(sweep.contains(&m.key().to_string()), k < n, "{}", m.key());
        assert_eq!(m.scene.run.mirror_x, k >= n);
    }
    let full = SweepConfig {
        full: true,
        ..cfg.clone()
    };
    let (fplan, fscenes) = ordered::reading_scenes(&full, reading).expect("scenes");
    let fpairs = ordered::mirror_pair_members(&full, &fplan, &fscenes).expect("pairs");
    assert_eq!(
        fpairs.len(),
        2 * ordered::FULL_ZOOM_SEEDS.max(fplan.seeds.len())
    );
}

/// The structure reference of a mirrored run is the mirror of the layout: the exact mirror of
/// BL's start is intact against it (and not against BL's own vacancies).
#[test]
fn a_mirrored_run_is_intact_against_the_mirrored_layout() {
    use granular_drift::observe::structure::match_state;
    use granular_drift::study::claims::run::structure_spec;
    let mut twin = bl_scene();
    twin.run.mirror_x = true;
    let vb = twin.validate("bl").expect("valid");
    let spec = structure_spec(&vb).expect("hexagonal");
    let st = initial_state(&vb, &BuildOptions::default()).expect("built");
    let period = vb.geom().periods()[0];
    assert!(match_state(&spec, &st, period).expect("match").intact);
    let va = bl_scene().validate("bl").expect("valid");
    let plain = structure_spec(&va).expect("hexagonal");
    assert!(!match_state(&plain, &st, period).expect("match").intact);
}
