//! The DEM claims (`claim_symmetry`, `claim_mirror`, `claim_fluidization`): every decision
//! rule returns each of its verdicts on synthetic inputs, a tiny real sweep of each claim is
//! snapshotted, and the sweep's results do not depend on the thread count and resume.

mod common;

use common::claims::{quick_scene, r6};
use common::TempDir;
use granular_drift::scene::Scene;
use granular_drift::study::claims::{
    fluid, harness, ordered,
    run::{points, DemRun, GrainStats, Point, Probes, RunResult, Timing, SAMPLE_SECONDS},
};
use granular_drift::study::sweep::{run_members, Shard, SweepOptions};
use granular_drift::verdict::{Check, Verdict};
use std::path::Path;

use Verdict::{Inconclusive, NotReproduced, Reproduced};

fn p(label: &str, gamma: f64, mean: f64, se: f64) -> Point {
    Point::synthetic(label, gamma, mean, se)
}

// ---- claim_symmetry ----

#[test]
fn symmetric_no_drift_gives_all_three_verdicts() {
    let base = |z_sd: f64| {
        vec![
            p("fc", 0.7, 1.0, 1.0),
            p("sd", 0.7, z_sd, 1.0),
            p("bl", 0.7, 100.0, 1.0), // asymmetric layouts are ignored here
        ]
    };
    assert_eq!(ordered::symmetric_no_drift(&base(2.9)).verdict, Reproduced);
    assert_eq!(
        ordered::symmetric_no_drift(&base(-4.0)).verdict,
        Inconclusive
    );
    assert_eq!(
        ordered::symmetric_no_drift(&base(6.0)).verdict,
        NotReproduced
    );
    assert_eq!(ordered::symmetric_no_drift(&base(6.0)).value, 6.0);
    assert_eq!(ordered::symmetric_no_drift(&[]).verdict, Inconclusive);
}

#[test]
fn asymmetric_drift_gives_all_three_verdicts() {
    let grid = |sig: usize| -> Vec<Point> {
        ["bl", "br", "tl", "tr"]
            .iter()
            .enumerate()
            .map(|(i, l)| p(l, 0.7, if i < sig { -10.0 } else { 1.0 }, 1.0))
            .chain([p("fc", 0.7, 0.0, 1.0), p("bl", 2.0, 0.0, 1.0)]) // not low Gamma / symmetric
            .collect()
    };
    assert_eq!(ordered::asymmetric_drift(&grid(4)).verdict, Reproduced);
    assert_eq!(ordered::asymmetric_drift(&grid(2)).verdict, Inconclusive);
    assert_eq!(ordered::asymmetric_drift(&grid(1)).verdict, NotReproduced);
    // No low Gamma on the grid: nothing decided.
    assert_eq!(
        ordered::asymmetric_drift(&[p("bl", 1.0, 9.0, 1.0)]).verdict,
        Inconclusive
    );
}

#[test]
fn vanishing_gamma_is_the_first_gamma_of_the_quiet_tail() {
    let pts = vec![
        p("bl", 0.7, 10.0, 1.0),
        p("bl", 1.0, 0.0, 1.0),
        p("bl", 1.5, 5.0, 1.0),
        p("bl", 2.0, 1.0, 1.0),
        p("br", 3.0, 2.0, 1.0),
    ];
    assert_eq!(ordered::vanishing_gamma(&pts), Some(2.0));
    assert_eq!(ordered::vanishing_gamma(&pts[..3]), None);
}

// ---- claim_mirror ----

fn pairs(bl: f64, br: f64, tl: f64, tr: f64) -> Vec<Point> {
    vec![
        p("bl", 0.7, bl, 1.0),
        p("br", 0.7, br, 1.0),
        p("tl", 0.7, tl, 1.0),
        p("tr", 0.7, tr, 1.0),
    ]
}

#[test]
fn z_mirror_gives_all_three_verdicts() {
    assert_eq!(
        ordered::z_mirror_reverses(&pairs(-20.0, 15.0, 8.0, -12.0)).verdict,
        Reproduced
    );
    // Same sign for one pair of two: pass fraction 0.5.
    assert_eq!(
        ordered::z_mirror_reverses(&pairs(-20.0, -15.0, 8.0, -12.0)).verdict,
        NotReproduced
    );
    // Magnitude ratio 3 > 2 fails too.
    assert_eq!(
        ordered::z_mirror_reverses(&pairs(-30.0, 10.0, 8.0, -12.0)).value,
        0.5
    );
    // Three of four qualifying pairs pass: 0.75 is inconclusive.
    let mut four = pairs(-20.0, 15.0, 8.0, -12.0);
    four.extend(pairs(-20.0, 15.0, 8.0, 12.0).into_iter().map(|mut q| {
        q.gamma = 0.8;
        q
    }));
    four.extend(pairs(-20.0, 15.0, 8.0, -12.0).into_iter().map(|mut q| {
        q.gamma = 0.9;
        q
    }));
    let c = ordered::z_mirror_reverses(&four);
    assert_eq!((c.verdict, c.value), (Inconclusive, 5.0 / 6.0));
    // Nothing significant: nothing decided.
    assert_eq!(
        ordered::z_mirror_reverses(&pairs(1.0, -1.0, 1.0, -1.0)).verdict,
        Inconclusive
    );
}

#[test]
fn x_reflection_gives_all_three_verdicts() {
    // BL/TL and BR/TR keep their sign, magnitudes differ by far more than 3 combined se.
    assert_eq!(
        ordered::x_reflection(&pairs(-20.0, 20.0, -8.0, 8.0)).verdict,
        Reproduced
    );
    // Both pairs reverse.
    assert_eq!(
        ordered::x_reflection(&pairs(-20.0, 20.0, 8.0, -8.0)).verdict,
        NotReproduced
    );
    // Same sign but equal magnitudes: the magnitude never changes.
    assert_eq!(
        ordered::x_reflection(&pairs(-20.0, 20.0, -20.0, 20.0)).verdict,
        NotReproduced
    );
    // Only one qualifying pair.
    assert_eq!(
        ordered::x_reflection(&pairs(-20.0, 20.0, -8.0, 1.0)).verdict,
        Inconclusive
    );
}

fn zoom(label: &str, means: &[f64]) -> Vec<Point> {
    [0.8, 0.85, 0.9, 0.95, 1.0]
        .iter()
        .zip(means)
        .map(|(g, m)| p(label, *g, *m, 1.0))
        .collect()
}

#[test]
fn sign_inversions_give_all_three_verdicts() {
    let v = |pts: Vec<Point>| ordered::sign_inversions(&pts);
    let c = v(zoom("bl", &[-10.0, 8.0, 1.0, -6.0, -7.0]));
    assert_eq!((c.verdict, c.value), (Reproduced, 2.0));
    // One change only.
    assert_eq!(
        v(zoom("tr", &[-10.0, -8.0, 1.0, 6.0, 7.0])).verdict,
        Inconclusive
    );
    // No change with five significant points.
    assert_eq!(
        v(zoom("tl", &[-10.0, -8.0, -5.0, -6.0, -7.0])).verdict,
        NotReproduced
    );
    // No change but only two significant points: cannot show two changes.
    assert_eq!(
        v(zoom("br", &[-10.0, 1.0, 0.0, 2.0, -7.0])).verdict,
        Inconclusive
    );
    // Outside the window does not count.
    let mut outside = zoom("bl", &[-10.0, -8.0, -5.0, -6.0, -7.0]);
    outside.push(p("bl", 1.25, 9.0, 1.0));
    assert_eq!(ordered::sign_changes(&outside, "bl", ordered::ZOOM), 0);
}

// ---- claim_fluidization ----

fn run(gamma: f64, seed: u64, mean: f64, se: f64, var: f64, coherence: f64) -> RunResult {
    RunResult {
        label: "random".into(),
        gamma,
        seed,
        grains: 2,
        measured: 10.0,
        block: 1.0,
        vx_mean: mean,
        vx_se: se,
        vx_blocks: Vec::new(),
        vx_var: var,
        vx_var_se: 0.0,
        grain_stats: Some(GrainStats {
            mean_u: vec![0.0; 2],
            mean_u_se: vec![0.0; 2],
            var_u: vec![0.0; 2],
            rms_dev: vec![0.0; 2],
            max_dev: 0.0,
            coherence,
        }),
        trace: None,
        plate: None,
        structure: None,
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

#[test]
fn coherent_motion_gives_all_three_verdicts() {
    let runs = |c: f64| {
        vec![
            run(0.7, 1, 1.0, 0.1, 1.0, 0.1),
            run(1.0, 2, 1.0, 0.1, 1.0, c),
            run(16.0, 1, 0.0, 1.0, 1.0, 9.0),
        ]
    };
    assert_eq!(fluid::coherent_motion(&runs(0.4)).verdict, Reproduced);
    assert_eq!(fluid::coherent_motion(&runs(0.7)).verdict, Inconclusive);
    assert_eq!(fluid::coherent_motion(&runs(1.5)).verdict, NotReproduced);
    assert_eq!(fluid::coherent_motion(&runs(1.5)).value, 1.5);
}

#[test]
fn variance_set_by_driving_gives_all_three_verdicts() {
    // Three packings: means spread widely, variances nearly equal.
    let pts = |means: [f64; 3], vars: [f64; 3]| {
        let rs: Vec<RunResult> = (0..3)
            .map(|i| run(0.7, i as u64, means[i], 0.01, vars[i], 0.1))
            .collect();
        points(&rs)
    };
    let good = fluid::variance_set_by_driving(&pts([0.5, -1.0, 0.1], [1.0, 1.05, 0.95]));
    assert_eq!(good.verdict, Reproduced, "{:?}", good);
    let mid = fluid::variance_set_by_driving(&pts([1.0, 1.2, 0.8], [1.0, 1.1, 0.9]));
    assert_eq!(mid.verdict, Inconclusive, "{:?}", mid);
    let bad = fluid::variance_set_by_driving(&pts([1.0, 1.01, 0.99], [1.0, 2.0, 0.5]));
    assert_eq!(bad.verdict, NotReproduced, "{:?}", bad);
}

#[test]
fn drift_vanishes_gives_all_three_verdicts() {
    let runs = |m: f64| {
        vec![
            run(0.7, 1, 50.0, 1.0, 1.0, 0.1),
            run(12.0, 1, 1.0, 1.0, 1.0, 5.0),
            run(16.0, 2, m, 1.0, 1.0, 5.0),
        ]
    };
    assert_eq!(
        fluid::drift_vanishes_when_fluidized(&runs(-2.0)).verdict,
        Reproduced
    );
    assert_eq!(
        fluid::drift_vanishes_when_fluidized(&runs(4.0)).verdict,
        Inconclusive
    );
    assert_eq!(
        fluid::drift_vanishes_when_fluidized(&runs(-6.0)).verdict,
        NotReproduced
    );
    assert_eq!(
        fluid::drift_vanishes_when_fluidized(&runs(0.0)[..1]).verdict,
        Inconclusive
    );
}

// ---- points ----

#[test]
fn point_error_is_the_larger_of_spread_and_pooled_blocks() {
    let rs = [
        run(0.7, 1, 1.0, 0.1, 1.0, 0.0),
        run(0.7, 2, 3.0, 0.1, 1.0, 0.0),
    ];
    let pt = Point::from_runs(&rs.iter().collect::<Vec<_>>());
    assert_eq!(pt.mean, 2.0);
    // spread: std([1, 3]) / sqrt(2) = 1; pooled blocks: sqrt(0.02) / 2.
    assert!((pt.se - 1.0).abs() < 1e-12 && pt.se == pt.se_spread);
    let rs = [
        run(0.7, 1, 1.0, 4.0, 1.0, 0.0),
        run(0.7, 2, 1.0, 4.0, 1.0, 0.0),
    ];
    let pt = Point::from_runs(&rs.iter().collect::<Vec<_>>());
    assert!((pt.se - 8f64.sqrt()).abs() < 1e-12 && pt.se == pt.se_blocks);
}

// ---- real tiny sweeps ----

fn tmp(tag: &str) -> TempDir {
    TempDir::new(&format!("claims-{tag}"))
}

const TINY: Timing = Timing {
    transient: 0.02,
    measure: 0.2,
    block: 0.05,
    sample: SAMPLE_SECONDS,
};

fn sweep(members: &[DemRun], dir: &Path, threads: usize) -> (Vec<RunResult>, usize) {
    let opts = SweepOptions {
        dir: dir.to_path_buf(),
        shard: Shard::ALL,
        threads,
        progress: false,
    };
    let (done, stats) = run_members(members, &opts).expect("sweep");
    (done.into_iter().map(|d| d.2).collect(), stats.ran)
}

fn digest(checks: &[Check], pts: &[Point]) -> serde_json::Value {
    serde_json::json!({
        "checks": checks.iter().map(|c| serde_json::json!({
            "name": c.name, "verdict": c.verdict, "value": r6(c.value)})).collect::<Vec<_>>(),
        "points": pts.iter().map(|p| serde_json::json!({
            "family": p.label, "gamma": p.gamma, "n": p.n, "mean": r6(p.mean), "se": r6(p.se),
            "var_mean": r6(p.var_mean)})).collect::<Vec<_>>(),
    })
}

fn ordered_members() -> Vec<DemRun> {
    let fams: Vec<(String, Scene)> = ["fc", "bl", "br"]
        .iter()
        .map(|l| (l.to_string(), quick_scene(&ordered::scene_name(l), 0.05)))
        .collect();
    let plan = harness::Plan {
        gammas: vec![0.7],
        seeds: vec![1, 2],
        timing: TINY,
    };
    harness::members(&fams, &plan, |_| Probes::default()).expect("members")
}

#[test]
fn tiny_ordered_sweep_snapshot_threads_and_resume() {
    let members = ordered_members();
    let d1 = tmp("ordered1");
    let d2 = tmp("ordered2");
    let (a, ran_a) = sweep(&members, &d1, 1);
    let (b, _) = sweep(&members, &d2, 2);
    assert_eq!(ran_a, members.len());
    // Only wall_seconds may differ between the two sweeps.
    let strip = |v: &[RunResult]| {
        v.iter()
            .map(|r| RunResult {
                wall_seconds: 0.0,
                cpu_seconds: None,
                ..r.clone()
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(strip(&a), strip(&b));
    // A restarted sweep reuses every finished run.
    let (c, ran_c) = sweep(&members, &d1, 2);
    assert_eq!(ran_c, 0);
    assert_eq!(c, a);
    let pts = points(&a);
    let symmetry = vec![
        ordered::symmetric_no_drift(&pts),
        ordered::asymmetric_drift(&pts),
    ];
    insta::assert_json_snapshot!("tiny_symmetry_sweep", digest(&symmetry, &pts));
    let mirror = vec![
        ordered::z_mirror_reverses(&pts),
        ordered::x_reflection(&pts),
        ordered::sign_inversions(&pts),
    ];
    insta::assert_json_snapshot!("tiny_mirror_sweep", digest(&mirror, &pts));
}

#[test]
fn tiny_random_sweep_snapshot() {
    let fams = vec![("random".to_string(), quick_scene(fluid::SCENE, 0.3))];
    let plan = harness::Plan {
        gammas: vec![0.7, 16.0],
        seeds: vec![1, 2],
        timing: TINY,
    };
    let probes = |g: f64| Probes {
        grains: true,
        trace_every: Some(0.05),
        plate: g == 0.7,
        structure: false,
        spectrum: None,
        sliding_every: None,
        rotations: None,
        contacts_every: None,
        swirl_every: None,
        fluidity_every: None,
        touch_every: None,
    };
    let members = harness::members(&fams, &plan, probes).expect("members");
    let d = tmp("random");
    let (res, _) = sweep(&members, &d, 2);
    for r in &res {
        let g = r.grain_stats.as_ref().expect("grain stats were asked for");
        assert_eq!(g.mean_u.len(), r.grains);
        let tr = r.trace.as_ref().expect("trace was asked for");
        assert_eq!(tr.x.len(), r.grains);
        assert_eq!(tr.t.len(), 4, "0.2 s traced every 0.05 s");
        // The drift estimate is the window's displacement over its length.
        assert!((r.vx_mean * r.measured - tr.x_cm[3]).abs() < 1e-15);
    }
    for r in res.iter().filter(|r| r.gamma == 0.7) {
        let pl = r.plate.as_ref().expect("plate probe at Gamma 0.7");
        assert_eq!(pl.samples.len(), 148, "0.2 s sampled every 100 steps");
        assert!(pl.gamma_plus.is_finite() && pl.gamma_minus.is_finite());
        assert!(!pl.bottom_grains.is_empty());
    }
    assert!(res
        .iter()
        .filter(|r| r.gamma == 16.0)
        .all(|r| r.plate.is_none()));
    let pts = points(&res);
    let checks = vec![
        fluid::coherent_motion(&res),
        fluid::variance_set_by_driving(&pts),
        fluid::drift_vanishes_when_fluidized(&res),
    ];
    insta::assert_json_snapshot!("tiny_random_sweep", digest(&checks, &pts));
}

#[test]
fn members_measure_only_what_is_asked_and_keys_track_the_inputs() {
    let members = ordered_members();
    let r = members[1].execute().expect("run");
    assert!(r.grain_stats.is_none() && r.trace.is_none());
    assert_eq!(r.vx_blocks.len(), 4);
    let keys: std::collections::BTreeSet<_> = members.iter().map(|m| m.key().to_string()).collect();
    assert_eq!(keys.len(), members.len());
    let s = quick_scene(&ordered::scene_name("bl"), 0.05);
    let k = |t: Timing| {
        DemRun::new("bl", &s, 0.7, 1, t, Probes::default())
            .unwrap()
            .key()
            .to_string()
    };
    assert_ne!(
        k(TINY),
        k(Timing {
            measure: 0.3,
            ..TINY
        })
    );
    assert!(k(TINY).starts_with("bl-G0.7-s1-"));
}

#[test]
fn members_refuse_bad_windows() {
    let s = quick_scene(&ordered::scene_name("bl"), 0.05);
    let e = DemRun::new(
        "bl",
        &s,
        0.7,
        1,
        Timing {
            measure: 0.05,
            ..TINY
        },
        Probes::default(),
    )
    .unwrap_err();
    assert!(e.contains("two blocks"), "{e}");
    let e = DemRun::new("bl", &s, f64::NAN, 1, TINY, Probes::default()).unwrap_err();
    assert!(e.contains("Gamma"), "{e}");
}

#[test]
fn plate_probe_sees_the_weight_and_leaves_the_bits_alone() {
    let s = quick_scene(&ordered::scene_name("bl"), 0.05);
    let t = Timing {
        measure: 0.4,
        ..TINY
    };
    let with = DemRun::new(
        "bl",
        &s,
        0.7,
        1,
        t,
        Probes {
            plate: true,
            ..Default::default()
        },
    )
    .unwrap()
    .execute()
    .unwrap();
    let without = DemRun::new("bl", &s, 0.7, 1, t, Probes::default())
        .unwrap()
        .execute()
        .unwrap();
    // Recording the contacts in the sampled steps does not change the trajectory.
    assert_eq!(with.vx_blocks, without.vx_blocks);
    assert_eq!(with.vx_var.to_bits(), without.vx_var.to_bits());
    let pl = with.plate.expect("plate stats");
    // Over 40 periods the plate carries the packing's weight on average (the lid is 40 mm up
    // and never touched at Gamma = 0.7): 60 grains of R = 2 mm, rho = 8000.
    let weight = 60.0 * 8000.0 * 4.0 / 3.0 * std::f64::consts::PI * 0.002f64.powi(3) * 9.81;
    let mean_fn: f64 =
        pl.samples.iter().map(|x| x[2] as f64).sum::<f64>() / pl.samples.len() as f64;
    assert!(
        (mean_fn / weight - 1.0).abs() < 0.05,
        "mean F_N {mean_fn} N vs weight {weight} N"
    );
    // The per-grain averages add up to the total.
    let per_grain: f64 = pl.bottom_grains.iter().map(|g| g[2]).sum();
    assert!(
        (per_grain / mean_fn - 1.0).abs() < 1e-4,
        "{per_grain} vs {mean_fn}"
    );
    // Nine bottom sites, all touching most of the time.
    assert!(pl.bottom_grains.iter().filter(|g| g[5] > 0.5).count() >= 8);
    // ... and the per-grain tangential averages add up to the total too.
    let ft: f64 = pl.samples.iter().map(|x| x[0] as f64).sum::<f64>() / pl.samples.len() as f64;
    let ft_grains: f64 = pl.bottom_grains.iter().map(|g| g[3]).sum();
    assert!(
        (ft_grains - ft).abs() <= 1e-4 * mean_fn,
        "{ft_grains} vs {ft}"
    );
}

#[test]
fn gammas_pm_follow_the_papers_definition() {
    // F = -2 v for v > 0, F = -0.5 v for v < 0.
    let samples: Vec<[f32; 3]> = [1.0f32, 2.0, -1.0, -3.0]
        .iter()
        .map(|&v| [if v > 0.0 { -2.0 * v } else { -0.5 * v }, v, 1.0])
        .collect();
    let (gp, gm) = granular_drift::study::claims::run::gammas_pm(&samples);
    assert!(
        (gp - 2.0).abs() < 1e-12 && (gm - 0.5).abs() < 1e-12,
        "{gp} {gm}"
    );
    assert!(granular_drift::study::claims::run::gammas_pm(&samples[..2])
        .1
        .is_nan());
}

#[test]
fn verify_accepts_stored_results_and_names_a_tampered_one() {
    let members = ordered_members();
    let d = tmp("verify");
    let (mut res, _) = sweep(&members, &d, 2);
    assert_eq!(harness::verify(&members, &res, 3).expect("verify"), 3);
    res[2].vx_blocks[0] = f64::from_bits(res[2].vx_blocks[0].to_bits() ^ 1);
    let e = harness::verify(&members, &res, 6).unwrap_err().to_string();
    assert!(e.contains(members[2].key()) && e.contains("1 of 6"), "{e}");
}

// ---- structure probe in the runs ----

#[test]
fn a_broken_layout_run_stores_and_reloads_with_its_nan_intact_drift() {
    // TL at Gamma 1.25 breaks within ~0.1 s: the intact part of a window after a 0.5 s
    // transient is empty, its drift NaN. The sweep must read the stored result back (NaN is
    // written as null) instead of taking it for a missing one and running it again.
    let scene = quick_scene("quasi2d_ordered_tl", 0.05);
    let timing = Timing {
        transient: 0.5,
        measure: 0.3,
        block: 0.1,
        sample: SAMPLE_SECONDS,
    };
    let probes = Probes {
        structure: true,
        ..Default::default()
    };
    let m = DemRun::new("tl", &scene, 1.25, 1, timing, probes).expect("member");
    let d = tmp("structure-nan");
    let opts = SweepOptions {
        dir: d.path().to_path_buf(),
        shard: Shard::ALL,
        threads: 1,
        progress: false,
    };
    let (first, s1) = run_members(std::slice::from_ref(&m), &opts).expect("sweep");
    assert_eq!(s1.ran, 1);
    let r = &first[0].2;
    let st = r.structure.as_ref().expect("structure record");
    assert!(!st.record.track.never_broke, "TL broke at Gamma 1.25");
    assert!(st.intact.vx_mean.is_nan() && st.intact.intact_time == 0.0);
    assert!(granular_drift::study::claims::run::intact_estimate(r).is_none());
    let (again, s2) = run_members(std::slice::from_ref(&m), &opts).expect("sweep");
    assert_eq!(
        (s2.ran, s2.reused),
        (0, 1),
        "the stored result is read back"
    );
    assert_eq!(
        serde_json::to_string(&again[0].2).unwrap(),
        serde_json::to_string(r).unwrap()
    );
    // and BL at Gamma 0.7 keeps its layout: the intact drift is the window's
    let scene = quick_scene("quasi2d_ordered_bl", 0.05);
    let m = DemRun::new("bl", &scene, 0.7, 1, timing, probes).expect("member");
    let r = m.execute().expect("run");
    let st = r.structure.as_ref().expect("structure");
    assert!(st.record.track.never_broke);
    assert!(st.intact.intact_fraction > 0.8, "{:?}", st.intact);
}

/// The quick default's grid is the rule's output on the committed full result (issue 30 item
/// 2): a new full result that moves the survival limit fails here until the grid follows.
#[test]
fn quick_grid_is_the_rule_applied_to_the_committed_full_result() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/report/claim_mirror/summary.json"
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).expect("committed summary"))
            .expect("JSON");
    assert_eq!(
        s["metrics"]["reading"].as_str(),
        Some(ordered::DEFAULT_READING),
        "the committed full result is not of the default reading"
    );
    let grid: Vec<f64> = s["metrics"]["gammas"]
        .as_array()
        .expect("gammas")
        .iter()
        .filter_map(|g| g.as_f64())
        .collect();
    let intact: Vec<(String, f64)> = s["metrics"]["intact_points"]
        .as_array()
        .expect("intact_points")
        .iter()
        .map(|p| {
            (
                p["label"].as_str().expect("label").to_string(),
                p["gamma"].as_f64().expect("gamma"),
            )
        })
        .collect();
    assert_eq!(ordered::quick_gammas(&grid, &intact), ordered::QUICK_GAMMAS);
}

/// The rule keeps the Gammas where all four asymmetric layouts hold and adds the next one.
#[test]
fn quick_grid_rule_keeps_intact_gammas_and_the_break() {
    let grid = [0.5, 0.6, 0.7, 0.8, 1.0];
    let all = |g: f64| {
        ordered::ASYMMETRIC
            .iter()
            .map(move |l| (l.to_string(), g))
            .collect::<Vec<_>>()
    };
    let mut intact: Vec<(String, f64)> = [0.5, 0.6].into_iter().flat_map(all).collect();
    // three of four at 0.7: not kept
    intact.extend(all(0.7).into_iter().skip(1));
    assert_eq!(ordered::quick_gammas(&grid, &intact), vec![0.5, 0.6, 0.7]);
    assert_eq!(ordered::quick_gammas(&grid, &[]), Vec::<f64>::new());
    // the largest grid Gamma intact: nothing above to add
    assert_eq!(ordered::quick_gammas(&grid, &all(1.0)), vec![1.0]);
}

/// Every run of the quick default (sweep and exact mirror pairs) is a run of `--full`: same
/// key, so the same bits (the quick job compares them with the committed records run by run).
#[test]
fn quick_runs_are_full_runs() {
    use granular_drift::study::claims::{harness::SweepConfig, layouts};
    let keys = |cfg: &SweepConfig| -> std::collections::BTreeSet<String> {
        let reading = layouts::reading(None).expect("default reading");
        let (plan, scenes) = ordered::reading_scenes(cfg, reading).expect("scenes");
        let mut k: std::collections::BTreeSet<String> =
            ordered::members(&scenes, &plan, ordered::SeedPolicy::of(cfg))
                .expect("members")
                .iter()
                .map(|m| m.key().to_string())
                .collect();
        k.extend(
            ordered::mirror_pair_members(cfg, &plan, &scenes)
                .expect("pairs")
                .iter()
                .map(|m| m.key().to_string()),
        );
        k
    };
    let quick = keys(&SweepConfig::default());
    let full = keys(&SweepConfig {
        full: true,
        ..SweepConfig::default()
    });
    let missing: Vec<&String> = quick.difference(&full).collect();
    assert!(!quick.is_empty());
    assert!(missing.is_empty(), "quick runs not in --full: {missing:?}");
}
