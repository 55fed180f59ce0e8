//! The committed LAMMPS decks in `reference/` are exactly what `drift lammps` writes for the
//! scenes in `experiments/scenes/` today: every DEM scene (a file with a `[particles]` table) has
//! `reference/<scene>/in.lammps` and `data.lmp`, each regenerated here through the library (the
//! build and settle of `drift lammps`, one thread) and compared byte for byte.
//!
//! To refresh after a scene or the deck writer changed, from the repository root:
//! `cargo run --release --bin drift -- lammps experiments/scenes/<scene>.toml --out reference/<scene>`.

mod common;

use granular_drift::interop::lammps::scene_deck;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Names of the DEM scenes (files with a `[particles]` table), sorted.
fn dem_scenes() -> Vec<String> {
    let dir = root().join("experiments/scenes");
    let mut out = Vec::new();
    for e in std::fs::read_dir(&dir).expect("experiments/scenes") {
        let p = e.expect("dir entry").path();
        if p.extension().and_then(|x| x.to_str()) != Some("toml") {
            continue;
        }
        let text = std::fs::read_to_string(&p).expect("scene text");
        if text.lines().any(|l| l.trim() == "[particles]") {
            let stem = p.file_stem().and_then(|s| s.to_str()).expect("utf-8 name");
            out.push(stem.to_string());
        }
    }
    out.sort();
    out
}

fn committed_decks() -> Vec<String> {
    let dir = root().join("reference");
    let mut out = Vec::new();
    if let Ok(rd) = std::fs::read_dir(&dir) {
        for e in rd {
            let p = e.expect("dir entry").path();
            if p.is_dir() {
                out.push(p.file_name().expect("name").to_string_lossy().into_owned());
            }
        }
    }
    out.sort();
    out
}

fn first_difference(a: &str, b: &str) -> String {
    for (n, (x, y)) in a.lines().zip(b.lines()).enumerate() {
        if x != y {
            return format!("line {}: committed `{x}`, regenerated `{y}`", n + 1);
        }
    }
    format!(
        "lengths differ: committed {} lines, regenerated {} lines",
        a.lines().count(),
        b.lines().count()
    )
}

#[test]
fn every_dem_scene_has_a_committed_deck_and_nothing_else_does() {
    let scenes = dem_scenes();
    assert!(
        scenes.iter().any(|s| s == "quasi2d_random") && scenes.iter().any(|s| s == "cubic3d"),
        "DEM scenes found: {scenes:?}"
    );
    assert_eq!(
        committed_decks(),
        scenes,
        "reference/ must hold one deck per DEM scene in experiments/scenes/ \
         (regenerate with `cargo run --release --bin drift -- lammps experiments/scenes/<scene>.toml --out reference/<scene>`)"
    );
}

#[test]
fn committed_decks_match_the_regenerated_ones_byte_for_byte() {
    let tmp = common::TempDir::new("ref");
    let mut failures = Vec::new();
    for name in dem_scenes() {
        // the name `drift lammps` records when run from the repository root
        let label = format!("experiments/scenes/{name}.toml");
        let path = root().join(&label);
        let t0 = std::time::Instant::now();
        let (d, n) = scene_deck(&path, &label, None, 0, false)
            .unwrap_or_else(|e| panic!("{label}: cannot generate its deck: {e}"));
        eprintln!(
            "{name}: {n} grains, deck regenerated in {:.2} s",
            t0.elapsed().as_secs_f64()
        );
        // also written out, so a failing run leaves the regenerated deck to diff against
        let out = tmp.join(&name);
        std::fs::create_dir_all(&out).expect("temp dir");
        std::fs::write(out.join("in.lammps"), &d.input).expect("write in.lammps");
        std::fs::write(out.join("data.lmp"), &d.data).expect("write data.lmp");
        for (file, fresh) in [("in.lammps", &d.input), ("data.lmp", &d.data)] {
            let committed = Path::new("reference").join(&name).join(file);
            match std::fs::read_to_string(root().join(&committed)) {
                Ok(text) if text == *fresh => {}
                Ok(text) => failures.push(format!(
                    "{}: differs from the regenerated deck ({}); regenerate with `cargo run --release --bin drift -- lammps {label} --out reference/{name}`",
                    committed.display(),
                    first_difference(&text, fresh)
                )),
                Err(e) => failures.push(format!("{}: cannot read: {e}", committed.display())),
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
