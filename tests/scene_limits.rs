//! The limits of a scene that no TOML fixture can reach, and the build's long stages: seeds
//! beyond TOML's signed 64-bit integers (set from the command line or by code), `drift check`
//! reading a CSV builder's file, the resolved walls of a `ValidScene`, and the pour and the
//! settling reporting progress and stopping on the caller's cancel flag.

use granular_drift::build::{
    build, build_valid, BuildOptions, BuildProgress, BuildStage, SETTLE_CHUNK_STEPS,
};
use granular_drift::model::walls::Motion;
use granular_drift::scene::{ParticlesSpec, Scene, MAX_SEED};
use granular_drift::util::error::RunError;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

const MANIFEST: &str = env!("CARGO_MANIFEST_DIR");

fn base() -> Scene {
    Scene::from_file(&Path::new(MANIFEST).join("tests/scenes/base.toml")).expect("base scene")
}

/// The base scene with `count` poured grains of radius 2 mm settling for `settle` s, in a box
/// `height` m tall (the top wall at the box top), periodic along x and y.
fn poured(count: usize, settle: f64, height: f64) -> Scene {
    let text = std::fs::read_to_string(Path::new(MANIFEST).join("tests/scenes/base.toml"))
        .expect("base scene");
    let i = text.find("[particles]").expect("[particles]");
    let j = text.find("[output]").expect("[output]");
    let text = format!(
        "{}[particles]\nbuilder = \"poured\"\nspecies = [{{ radius = 2.0e-3, count = {count} }}]\nsettle_time = {settle:?}\n\n{}",
        &text[..i],
        &text[j..]
    )
    .replace("hi = [0.02, 0.01, 0.02]", &format!("hi = [0.02, 0.01, {height:?}]"))
    .replace("position = 0.02", &format!("position = {height:?}"))
    // no wall bounds y: make it periodic
    .replace("periodic = [true, false, false]", "periodic = [true, true, false]");
    Scene::from_toml_str(&text, "poured.toml").expect("poured scene")
}

fn tmp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("scene_limits_{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

fn drift(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_drift"))
        .args(args)
        .current_dir(MANIFEST)
        .output()
        .expect("drift runs")
}

#[test]
fn seeds_beyond_signed_64_bits_are_refused_and_never_hash_to_the_empty_string() {
    let range = format!("must be in [0, {MAX_SEED}]");
    for seed in [MAX_SEED + 1, u64::MAX] {
        let mut s = base();
        s.run.seed = seed;
        let e = s
            .validate("base.toml")
            .expect_err("seed refused")
            .to_string();
        assert!(
            e.contains(&format!("field `run.seed` = {seed}")) && e.contains(&range),
            "{e}"
        );
        // the scene cannot be written as TOML: an error, not an empty string
        assert!(s.to_toml().is_err(), "to_toml of seed {seed}");
        assert!(s.hash().is_err(), "hash of seed {seed}");
    }
    let mut s = poured(20, 0.0, 0.02);
    if let ParticlesSpec::Poured(p) = &mut s.particles {
        p.pour_seed = Some(u64::MAX);
    }
    let e = s.validate("poured.toml").expect_err("pour seed refused");
    assert!(e.to_string().contains("field `particles.pour_seed`"), "{e}");
    // the largest seed round-trips and hashes apart from seed 1
    let mut s = base();
    s.run.seed = MAX_SEED;
    let v = s.validate("base.toml").expect("seed 2^63 - 1 is valid");
    let back = Scene::from_toml_str(v.to_toml(), "back").expect("reads back");
    assert_eq!(back, s);
    assert_ne!(v.hash(), base().validate("base.toml").expect("base").hash());
    assert_eq!(v.hash(), s.hash().expect("hash"));
}

#[test]
fn drift_run_refuses_a_seed_beyond_signed_64_bits() {
    let out = tmp("seed");
    let o = drift(&[
        "run",
        "tests/scenes/base.toml",
        "--seed",
        "18446744073709551615",
        "--quiet",
        "--out",
        out.to_str().expect("utf8"),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("field `run.seed` = 18446744073709551615")
            && err.contains("9223372036854775807"),
        "{err}"
    );
    assert!(!out.join("checkpoint.bin").exists());
}

#[test]
fn drift_check_reads_the_csv_of_a_csv_builder() {
    // every bad CSV fixture fails `check` with the message `run` gives
    let bad = Path::new(MANIFEST).join("tests/scenes/bad");
    let mut n = 0;
    for e in std::fs::read_dir(&bad).expect("bad fixtures") {
        let p = e.expect("entry").path();
        let stem = p.file_stem().expect("stem").to_string_lossy().into_owned();
        if !(stem.starts_with("csv_") && p.extension().is_some_and(|x| x == "toml")) {
            continue;
        }
        let expected = std::fs::read_to_string(p.with_extension("expected")).expect("expected");
        let o = drift(&["check", &format!("tests/scenes/bad/{stem}.toml")]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{stem}: {err}");
        assert!(err.contains(expected.trim()), "{stem}: {err}");
        n += 1;
    }
    assert!(n >= 5, "only {n} CSV fixtures");
    // a good CSV scene: check counts its grains
    let dir = tmp("csv_ok");
    let text = std::fs::read_to_string(bad.join("csv_overlap.toml"))
        .expect("fixture")
        .replace("csv_overlap.csv", "grains.csv");
    std::fs::write(dir.join("scene.toml"), text).expect("write scene");
    std::fs::write(
        dir.join("grains.csv"),
        "x,y,z,radius\n0.005,0.005,0.005,0.002\n0.015,0.005,0.005,0.002\n0.010,0.005,0.012,0.002\n",
    )
    .expect("write csv");
    let o = drift(&["check", dir.join("scene.toml").to_str().expect("utf8")]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains("grains: 3\n"), "{out}");
}

#[test]
fn validated_walls_are_resolved_into_model_types() {
    let v = base().validate("base.toml").expect("base");
    let w = &v.walls()[0];
    assert_eq!((w.axis, w.sign, w.position), (2, 1.0, 0.0));
    assert_eq!(w.coeffs, base().contacts["plate"]);
    let a = Motion::amplitude_for_gamma(1.5, 100.0, 9.81);
    assert_eq!(w.motion, Motion::vibrating(a, 100.0, 0.0));
    let top = &v.walls()[1];
    assert_eq!((top.axis, top.sign, top.motion), (2, -1.0, Motion::STATIC));
    assert_eq!(v.steps(), 10);
    assert_eq!(v.output().sample_every, Some(10));
    assert_eq!(v.grain_count(), Some(2));
}

/// Progress reports collected by a callback.
fn recorder() -> (
    Arc<Mutex<Vec<BuildProgress>>>,
    granular_drift::build::ProgressFn,
) {
    let seen = Arc::new(Mutex::new(Vec::new()));
    let s = seen.clone();
    (
        seen,
        Arc::new(move |p: BuildProgress| s.lock().expect("lock").push(p)),
    )
}

#[test]
fn settling_reports_progress_and_is_unchanged_by_it() {
    // 0.05 s of settling at dt = 1e-5 s: 5000 steps, three chunks
    let s = poured(20, 0.05, 0.02);
    let plain = build(&s, "poured.toml", &BuildOptions::default()).expect("build");
    let (seen, progress) = recorder();
    let opts = BuildOptions {
        progress: Some(progress),
        ..BuildOptions::default()
    };
    let watched = build(&s, "poured.toml", &opts).expect("build with progress");
    assert_eq!(plain.state.digest(), watched.state.digest());
    let seen = seen.lock().expect("lock").clone();
    let settling: Vec<u64> = seen
        .iter()
        .filter(|p| p.stage == BuildStage::Settling)
        .map(|p| p.done)
        .collect();
    assert_eq!(
        settling,
        vec![0, SETTLE_CHUNK_STEPS, 2 * SETTLE_CHUNK_STEPS, 5000]
    );
    assert!(seen
        .iter()
        .filter(|p| p.stage == BuildStage::Settling)
        .all(|p| p.total == 5000));
    let pouring: Vec<(u64, u64)> = seen
        .iter()
        .filter(|p| p.stage == BuildStage::Pouring)
        .map(|p| (p.done, p.total))
        .collect();
    assert_eq!(pouring.first(), Some(&(0, 20)));
    assert_eq!(pouring.last(), Some(&(20, 20)));
}

#[test]
fn cancel_flag_stops_the_settling_with_a_typed_error() {
    let s = poured(20, 0.05, 0.02);
    let v = s.validate("poured.toml").expect("valid");
    // set before building: stops before the first settling step
    let opts = BuildOptions {
        cancel: Some(Arc::new(AtomicBool::new(true))),
        ..BuildOptions::default()
    };
    match build_valid(&v, &opts) {
        Err(e @ RunError::BuildInterrupted { .. }) => {
            let m = e.to_string();
            assert!(
                m.starts_with("poured.toml: interrupted while settling the initial packing (0 of 5000 steps done)"),
                "{m}"
            );
        }
        Err(e) => panic!("wrong error: {e}"),
        Ok(_) => panic!("a cancelled build succeeded"),
    }
    // set during the settling (as a Ctrl-C handler would): stops at the next chunk
    let flag = Arc::new(AtomicBool::new(false));
    let f = flag.clone();
    let opts = BuildOptions {
        cancel: Some(flag),
        progress: Some(Arc::new(move |p: BuildProgress| {
            if p.stage == BuildStage::Settling && p.done > 0 {
                f.store(true, Ordering::SeqCst);
            }
        })),
        ..BuildOptions::default()
    };
    match build_valid(&v, &opts) {
        Err(RunError::BuildInterrupted {
            stage, done, total, ..
        }) => {
            assert_eq!(stage, BuildStage::Settling.describe());
            assert_eq!((done, total), (SETTLE_CHUNK_STEPS, 5000));
        }
        Err(e) => panic!("wrong error: {e}"),
        Ok(_) => panic!("a cancelled build succeeded"),
    }
}

#[test]
fn cancel_flag_stops_a_large_pour() {
    // 2000 grains in a 2 cm x 1 cm x 1 m column: the flag is seen after the first 1000
    let s = poured(2000, 0.05, 1.0);
    let opts = BuildOptions {
        cancel: Some(Arc::new(AtomicBool::new(true))),
        ..BuildOptions::default()
    };
    match build(&s, "poured.toml", &opts) {
        Err(RunError::BuildInterrupted {
            stage, done, total, ..
        }) => {
            assert_eq!(stage, BuildStage::Pouring.describe());
            assert_eq!((done, total), (1000, 2000));
        }
        Err(e) => panic!("wrong error: {e}"),
        Ok(_) => panic!("a cancelled build succeeded"),
    }
}
