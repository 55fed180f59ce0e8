//! Determinism and no lost work: same scene + seed gives the same bits, whatever the thread
//! count; a run of 2T equals T + checkpoint + resume T; Ctrl-C writes a checkpoint that resumes
//! bit-identically; a blown-up run stops with an error that names the grain, the step and the
//! time, and keeps the last good checkpoint.

mod common;

use common::TempDir;
use granular_drift::build::BuildOptions;
use granular_drift::run::{RunOptions, Runner};
use granular_drift::scene::{Duration, Scene};
use std::path::{Path, PathBuf};
use std::process::Command;

fn scene_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("experiments/scenes")
        .join(name)
}

fn tmp(name: &str) -> TempDir {
    TempDir::new(&format!("test-{name}"))
}

/// quasi2d_random with a short pour, to keep the tests quick.
fn quick_scene(steps: u64) -> Scene {
    let mut s = Scene::from_file(&scene_path("quasi2d_random.toml")).expect("scene");
    if let granular_drift::scene::ParticlesSpec::Poured(granular_drift::scene::PouredSpec {
        settle_time,
        ..
    }) = &mut s.particles
    {
        *settle_time = 0.3;
    }
    s.run.duration = Duration {
        steps: Some(steps),
        seconds: None,
    };
    s.output.checkpoint_interval = Some(s.run.dt * 1000.0);
    s
}

/// A small 3D periodic box (x and y periodic), so that 2 threads split a real pair list.
fn quick_3d(steps: u64) -> Scene {
    let mut s = Scene::from_file(&scene_path("cubic3d.toml")).expect("scene");
    s.domain.hi = [0.03, 0.03, 0.04];
    for w in &mut s.walls {
        if w.name == "top" {
            w.position = 0.04;
        }
    }
    if let granular_drift::scene::ParticlesSpec::Poured(granular_drift::scene::PouredSpec {
        species,
        settle_time,
        ..
    }) = &mut s.particles
    {
        species[0].count = 300;
        *settle_time = 0.2;
    }
    s.run.duration = Duration {
        steps: Some(steps),
        seconds: None,
    };
    s.output.checkpoint_interval = None;
    s
}

fn run(scene: Scene, dir: &Path, threads: usize) -> String {
    let opts = RunOptions {
        out_dir: dir.to_path_buf(),
        build: BuildOptions {
            threads,
            ..BuildOptions::default()
        },
        progress: false,
        overwrite: false,
    };
    let mut r = Runner::new(scene, "test-scene", opts).expect("build");
    r.run().expect("run").final_state_digest
}

#[test]
fn same_seed_same_digest_other_seed_differs() {
    let a = run(quick_scene(3000), &tmp("seed-a"), 1);
    let b = run(quick_scene(3000), &tmp("seed-b"), 1);
    assert_eq!(a, b);
    let mut s = quick_scene(3000);
    s.run.seed = 2;
    let c = run(s, &tmp("seed-c"), 1);
    assert_ne!(a, c, "a different pour seed must give a different packing");
}

/// The cubic cell (2600 grains: enough for the engine's plan to use 2 threads where the
/// machine has them) with a shorter settling.
fn cubic_cell(steps: u64) -> Scene {
    let mut s = Scene::from_file(&scene_path("cubic3d.toml")).expect("scene");
    if let granular_drift::scene::ParticlesSpec::Poured(granular_drift::scene::PouredSpec {
        settle_time,
        ..
    }) = &mut s.particles
    {
        *settle_time = 0.2;
    }
    s.run.duration = Duration {
        steps: Some(steps),
        seconds: None,
    };
    s.output.checkpoint_interval = None;
    s
}

#[test]
fn one_and_two_threads_agree_bit_for_bit() {
    // the small scenes run on one thread whatever --threads says (the engine's plan); the
    // cubic cell on two (pour, settle and run); tests/threads.rs forces teams of 2 to 4 on
    // every size
    let a = run(quick_scene(3000), &tmp("thr-q1"), 1);
    let b = run(quick_scene(3000), &tmp("thr-q2"), 2);
    assert_eq!(a, b, "quasi2d_random: 1 vs 2 threads");
    let a = run(quick_3d(1500), &tmp("thr-c1"), 1);
    let b = run(quick_3d(1500), &tmp("thr-c2"), 2);
    assert_eq!(a, b, "3D periodic box: 1 vs 2 threads");
    let a = run(cubic_cell(1500), &tmp("thr-k1"), 1);
    let b = run(cubic_cell(1500), &tmp("thr-k2"), 2);
    assert_eq!(a, b, "cubic3d: 1 vs 2 threads");
}

#[test]
fn two_t_equals_t_plus_checkpoint_plus_resume_t() {
    let whole_dir = tmp("resume-whole");
    let whole = run(quick_scene(4000), &whole_dir, 1);
    let dir = tmp("resume-half");
    let _half = run(quick_scene(2000), &dir, 1);
    let mut r = Runner::resume(&dir.join("checkpoint.bin"), Some(2000), false).expect("resume");
    let resumed = r.run().expect("run").final_state_digest;
    assert_eq!(whole, resumed);
    // the time series of the resumed run continues the first half exactly
    let a = std::fs::read_to_string(whole_dir.join("timeseries.csv")).expect("ts");
    let b = std::fs::read_to_string(dir.join("timeseries.csv")).expect("ts");
    assert_eq!(a, b);
}

fn write_scene(s: &Scene, dir: &Path) -> PathBuf {
    let p = dir.join("scene.toml");
    std::fs::write(&p, s.to_toml().expect("scene as TOML")).expect("write scene");
    p
}

#[test]
fn ctrl_c_writes_a_checkpoint_that_resumes_bit_identically() {
    let drift = env!("CARGO_BIN_EXE_drift");
    let steps = 400_000;
    let dir = tmp("ctrlc");
    let scene = write_scene(&quick_scene(steps), &dir);
    // reference: uninterrupted
    let out = Command::new(drift)
        .args(["run", scene.to_str().expect("utf8"), "--quiet", "--out"])
        .arg(dir.join("ref"))
        .output()
        .expect("drift run");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let reference = String::from_utf8_lossy(&out.stdout)
        .lines()
        .last()
        .unwrap_or("")
        .to_string();
    assert!(reference.starts_with("final-state-digest: "), "{reference}");
    // interrupted after a moment, then resumed
    let child = Command::new(drift)
        .args(["run", scene.to_str().expect("utf8"), "--quiet", "--out"])
        .arg(dir.join("int"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn");
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let _ = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status();
    let out = child.wait_with_output().expect("wait");
    let err = String::from_utf8_lossy(&out.stderr);
    if out.status.success() {
        // finished before the signal: nothing to resume, still must match
        let last = String::from_utf8_lossy(&out.stdout)
            .lines()
            .last()
            .unwrap_or("")
            .to_string();
        assert_eq!(last, reference);
        return;
    }
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted at step"), "{err}");
    let ck = dir.join("int/checkpoint.bin");
    assert!(ck.exists());
    let out = Command::new(drift)
        .args(["resume", ck.to_str().expect("utf8"), "--quiet"])
        .output()
        .expect("resume");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let resumed = String::from_utf8_lossy(&out.stdout)
        .lines()
        .last()
        .unwrap_or("")
        .to_string();
    assert_eq!(resumed, reference);
}

/// Two grains approaching head-on at 10 m/s overlap beyond 10% of a radius.
const HEAD_ON: &str = concat!(
    r#"
[run]
dt = 1.35e-5
duration = { steps = 400 }
seed = 1
[grains]
density = 8000.0
"#,
    grain_grain_toml!(),
    r#"[domain]
lo = [0.0, 0.0, 0.0]
hi = [0.05, 0.05, 0.05]
periodic = [false, false, false]
[particles]
builder = "list"
grains = [
  { radius = 2e-3, pos = [0.02, 0.025, 0.025], vel = [5.0, 0.0, 0.0] },
  { radius = 2e-3, pos = [0.03, 0.025, 0.025], vel = [-5.0, 0.0, 0.0] },
]
[output]
observables = ["x_cm", "max_overlap"]
sample_interval = 1.35e-4
checkpoint_interval = 1.35e-4
"#,
);

#[test]
fn blow_up_names_grain_step_time_and_keeps_checkpoint() {
    let dir = tmp("blowup");
    let p = dir.join("head_on.toml");
    std::fs::write(&p, HEAD_ON).expect("write");
    let out = Command::new(env!("CARGO_BIN_EXE_drift"))
        .args(["run", p.to_str().expect("utf8"), "--quiet", "--out"])
        .arg(dir.join("out"))
        .output()
        .expect("drift run");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("overlap too large: grains 1 and 2 at step"),
        "{err}"
    );
    assert!(err.contains("t = "), "{err}");
    assert!(
        err.contains("the last good checkpoint is kept") && err.contains("checkpoint.bin"),
        "the message must point at the last good checkpoint: {err}"
    );
    // the checkpoint resumes (and fails again at the same step: nothing was lost or changed)
    let ck = dir.join("out/checkpoint.bin");
    assert!(ck.exists());
    let again = Command::new(env!("CARGO_BIN_EXE_drift"))
        .args(["resume", ck.to_str().expect("utf8"), "--quiet"])
        .output()
        .expect("resume");
    let err2 = String::from_utf8_lossy(&again.stderr);
    let step = |e: &str| {
        let line = e.lines().find(|l| l.starts_with("error:"))?;
        line.split("at step ")
            .nth(1)?
            .split(' ')
            .next()
            .map(str::to_string)
    };
    assert!(err2.contains("checkpoint is kept: "), "{err2}");
    assert_eq!(step(&err), step(&err2), "{err} / {err2}");
}

/// Golden digests of the quick scenes: any change to the engine's arithmetic shows up here.
/// Update deliberately (`INSTA_UPDATE=always cargo test --release --test determinism`) and say
/// why in the commit.
#[test]
fn golden_digests() {
    let q = run(quick_scene(2000), &tmp("golden-q"), 1);
    let c = run(quick_3d(500), &tmp("golden-c"), 1);
    insta::assert_snapshot!(
        "golden_digests",
        format!("quasi2d_random quick: {q}\ncubic3d small: {c}\n")
    );
}
