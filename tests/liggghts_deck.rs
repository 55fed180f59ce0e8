//! LIGGGHTS-PUBLIC 3.8 decks (`drift liggghts`, `granular_drift::interop::liggghts`):
//! - the deck of quasi2d_random is pinned by a snapshot, and its data file holds the same
//!   grains, to the byte, as the committed LAMMPS reference deck;
//! - a scene LIGGGHTS cannot express is refused with a message naming the wall;
//! - with Debian's `liggghts` installed: a grain resting on a vibrating plate (Gamma = 0.5)
//!   follows our wall motion `p0 + A (1 - cos w t)` (checks the sign, phase and amplitude of the
//!   `viblin` translation), and quasi2d_random runs 300 steps with every grain kept inside the
//!   box. Without `liggghts` these say so and pass, unless `REQUIRE_LIGGGHTS=1`.

mod common;

use common::TempDir;
use granular_drift::build::{build_valid, BuildOptions};
use granular_drift::interop::lammps::read_dump;
use granular_drift::interop::liggghts::{
    deck, liggghts_available, run_liggghts, scene_deck, write_deck, LiggghtsOptions, COM_FILE,
    DUMP_FILE,
};
use granular_drift::scene::Scene;
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn scene_file(name: &str) -> PathBuf {
    root().join(format!("experiments/scenes/{name}.toml"))
}

/// `true` when liggghts can run; otherwise prints why the test is skipped (or panics when
/// `REQUIRE_LIGGGHTS=1`).
fn have_liggghts(test: &str) -> bool {
    if liggghts_available() {
        return true;
    }
    if std::env::var("REQUIRE_LIGGGHTS").as_deref() == Ok("1") {
        panic!("{test}: `liggghts` is not available and REQUIRE_LIGGGHTS=1");
    }
    eprintln!(
        "{test}: SKIPPED, `liggghts` not found (apt-get install -y --no-install-recommends liggghts)"
    );
    false
}

fn work_dir(name: &str) -> TempDir {
    TempDir::new(&format!("liggghts-{name}"))
}

/// Lines of a data file's `Atoms` and `Velocities` sections (the numbers, not the headers).
fn body_lines(data: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut on = false;
    for l in data.lines() {
        let t = l.trim();
        if t.starts_with("Atoms") || t.starts_with("Velocities") {
            on = true;
            continue;
        }
        if on && !t.is_empty() {
            out.push(t.to_string());
        }
    }
    out
}

#[test]
fn quasi2d_random_deck_snapshot_and_same_state_as_lammps() {
    let path = scene_file("quasi2d_random");
    let (d, grains) = scene_deck(
        &path,
        "experiments/scenes/quasi2d_random.toml",
        Some(1000),
        100,
        false,
    )
    .expect("deck");
    assert_eq!(grains, 60);
    let mut text = d.input.clone();
    for (name, stl) in &d.meshes {
        text.push_str(&format!("\n==== {name}\n{stl}"));
    }
    insta::assert_snapshot!("liggghts_quasi2d_random_deck", text);
    // the data file holds the state the LAMMPS reference deck holds, number for number
    let lammps = std::fs::read_to_string(root().join("reference/quasi2d_random/data.lmp"))
        .expect("reference/quasi2d_random/data.lmp");
    let (a, b) = (body_lines(&d.data), body_lines(&lammps));
    assert_eq!(a.len(), 120, "60 atom lines and 60 velocity lines");
    assert_eq!(a, b, "LIGGGHTS and LAMMPS data files hold different grains");
    // the box is widened along z so the vibrating meshes stay inside; x, y are the scene's
    assert!(d.data.contains("0e0 3.2e-2 xlo xhi"), "{}", d.data);
    assert!(d.data.contains("0e0 5e-3 ylo yhi"), "{}", d.data);
}

#[test]
fn wall_on_periodic_axis_is_refused() {
    let path = scene_file("quasi2d_random");
    let mut s = Scene::from_file(&path).expect("scene");
    // make y periodic: the side walls (normal +-y) cannot be planes any more
    s.domain.periodic[1] = true;
    // the deck takes a validated scene, and validation refuses it
    let e = s
        .validate("quasi2d_random.toml")
        .expect_err("a wall on a periodic axis must be refused");
    let m = e.to_string();
    assert!(
        m.contains("walls[2]") && m.contains("periodic axis y"),
        "message: {m}"
    );
}

/// One R = 2 mm grain resting on the bottom plate vibrating at Gamma = 0.5, 100 Hz (it stays
/// in contact: the plate's acceleration never exceeds g/2).
const RESTING_GRAIN: &str = concat!(
    r#"
name = "resting_grain"
description = "one grain on a plate vibrating at Gamma = 0.5"
[run]
dt = 1.35e-5
duration = { steps = 1500 }
seed = 1
gravity = [0.0, 0.0, -9.81]
[grains]
density = 8000.0
"#,
    grain_grain_toml!(),
    grain_plate_toml!(),
    r#"[domain]
lo = [0.0, 0.0, 0.0]
hi = [0.016, 0.016, 0.02]
periodic = [true, true, false]
[[walls]]
name = "bottom"
normal = "+z"
position = 0.0
contact = "plate"
motion = { kind = "vibrating", gamma = 0.5, frequency = 100.0 }
[particles]
builder = "list"
grains = [{ radius = 2.0e-3, pos = [0.008, 0.008, 2.0e-3], vel = [0.0, 0.0, 0.0], omega = [0.0, 0.0, 0.0] }]
"#,
);

#[test]
fn grain_on_vibrating_plate_follows_our_wall_motion() {
    if !have_liggghts("grain_on_vibrating_plate_follows_our_wall_motion") {
        return;
    }
    let s = Scene::from_toml_str(RESTING_GRAIN, "resting_grain.toml")
        .expect("scene")
        .validate("resting_grain.toml")
        .expect("valid scene");
    let sim = build_valid(
        &s,
        &BuildOptions {
            threads: 1,
            force: false,
            base_dir: None,
            ..BuildOptions::default()
        },
    )
    .expect("build");
    let steps = 1500;
    let every = 25;
    let d = deck(
        &s,
        &sim.state,
        "resting_grain.toml",
        &LiggghtsOptions { steps, every },
    )
    .expect("deck");
    let dir = work_dir("resting");
    write_deck(&d, &dir).expect("write deck");
    run_liggghts(&dir).expect("liggghts run");
    let frames = read_dump(&std::fs::read_to_string(dir.join(DUMP_FILE)).expect("dump"))
        .expect("parse dump");
    assert_eq!(frames.len() as u64, steps / every + 1);
    // plate: p0 + A (1 - cos w t). The grain rides on it at z = R - delta + plate, where the
    // overlap delta carries the weight plus the plate's acceleration: Hertz,
    // m (g + a_plate) = kn sqrt(R) delta^{3/2}. Frames after the first quarter period (the
    // settling bounce from zero overlap, strongly damped) are compared.
    let w = 2.0 * std::f64::consts::PI * 100.0;
    let a = 0.5 * 9.81 / (w * w);
    let (r, kn) = (2.0e-3, 61.7e6);
    let m = granular_drift::model::state::sphere_mass(r, 8000.0);
    let mut worst = 0.0f64;
    for f in frames
        .iter()
        .filter(|f| f.step as f64 * s.dt() > 0.25 / 100.0)
    {
        let t = f.step as f64 * s.dt();
        let z = f.rows[0].1[3]; // radius xu yu zu ...
        let plate = a * (1.0 - (w * t).cos());
        let acc = a * w * w * (w * t).cos();
        let delta = (m * (9.81 + acc) / (kn * r.sqrt())).powf(2.0 / 3.0);
        worst = worst.max((z - (r - delta + plate)).abs());
    }
    // A = 1.24e-5 m. A wrong sign or a sine instead of a cosine would be off by up to 2A; the
    // incremental mesh motion (x += v dt) and the damped oscillation about the quasi-static
    // overlap stay below 0.1 A (measured 0.04 A)
    println!("largest |z - (R - delta + plate)| = {worst:.3e} m (A = {a:.3e} m)");
    assert!(
        worst < 0.1 * a,
        "grain departs from the plate motion by {worst:.3e} m (A = {a:.3e} m)"
    );
}

#[test]
fn quasi2d_random_runs_in_liggghts() {
    if !have_liggghts("quasi2d_random_runs_in_liggghts") {
        return;
    }
    let steps = 300;
    let (d, grains) = scene_deck(
        &scene_file("quasi2d_random"),
        "quasi2d_random.toml",
        Some(steps),
        100,
        false,
    )
    .expect("deck");
    let dir = work_dir("quasi2d");
    write_deck(&d, &dir).expect("write deck");
    run_liggghts(&dir).expect("liggghts run");
    let log = std::fs::read_to_string(dir.join("log.liggghts")).expect("log");
    assert!(
        log.contains(&format!("for {steps} steps with {grains} atoms")),
        "log: {}",
        log.lines().rev().take(20).collect::<Vec<_>>().join("\n")
    );
    let frames = read_dump(&std::fs::read_to_string(dir.join(DUMP_FILE)).expect("dump"))
        .expect("parse dump");
    let last = frames.last().expect("frames");
    assert_eq!(last.step, steps);
    assert_eq!(last.rows.len(), grains);
    for (id, row) in &last.rows {
        let (y, z) = (row[2], row[3]);
        assert!(
            row.iter().all(|v| v.is_finite()) && (0.0..=0.005).contains(&y) && z > 0.0 && z < 0.05,
            "grain {id} at y = {y}, z = {z}"
        );
    }
    let com = std::fs::read_to_string(dir.join(COM_FILE)).expect("com series");
    let rows = com
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .count();
    assert_eq!(rows as u64, steps / 100 + 1, "com rows: {com}");
}
