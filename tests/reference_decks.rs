//! The committed LAMMPS decks in `reference/` are exactly what `drift lammps` writes for the
//! scenes in `experiments/scenes/` today: every DEM scene (a file with a `[particles]` table) has
//! `reference/<scene>/in.lammps` and `data.lmp`, each regenerated here through the library (the
//! build and settle of `drift lammps`, one thread) and compared byte for byte.
//!
//! To refresh after a scene or the deck writer changed, from the repository root:
//! `cargo run --release --bin drift -- lammps experiments/scenes/<scene>.toml --out reference/<scene>`.
//!
//! LAMMPS itself reads each committed deck (its `run` replaced by `info fixes regions` and
//! `run 0`) and lists the fixes and regions it holds, which must be exactly those the scene
//! asks for: a repeated ID would have silently replaced a fix. Without `lmp` that test says so
//! and passes, unless REQUIRE_LAMMPS=1.

mod common;

use granular_drift::interop::crosscheck::lammps_available;
use granular_drift::interop::ids::sanitize;
use granular_drift::interop::lammps::scene_deck;
use granular_drift::model::surfaces::Shape;
use granular_drift::scene::load_scene;
use std::path::{Path, PathBuf};
use std::process::Command;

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

fn have_lammps() -> bool {
    if lammps_available() {
        return true;
    }
    if std::env::var("REQUIRE_LAMMPS").as_deref() == Ok("1") {
        panic!("REQUIRE_LAMMPS=1 but `lmp` cannot be started (apt-get install lammps)");
    }
    eprintln!("SKIPPED: `lmp` not found; install Debian's lammps package to read the committed decks with LAMMPS");
    false
}

/// The `(id, style)` pairs of one `Fix information:` or `Region information:` block of LAMMPS's
/// `info` output (`Fix[  1]:      integ,            style = nve/sphere,       group = all`).
fn info_block(screen: &str, title: &str, entry: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut lines = screen.lines().skip_while(|l| l.trim() != title);
    lines.next();
    for l in lines {
        let Some(rest) = l.trim().strip_prefix(entry) else {
            break;
        };
        let rest = &rest[rest.find(':').map_or(0, |i| i + 1)..];
        let mut parts = rest.split(',').map(str::trim);
        let id = parts.next().unwrap_or("").to_string();
        let style = parts
            .find_map(|p| p.strip_prefix("style = "))
            .unwrap_or("")
            .to_string();
        out.push((id, style));
    }
    out
}

#[test]
fn lammps_holds_exactly_the_fixes_and_regions_of_each_scene() {
    if !have_lammps() {
        return;
    }
    let tmp = common::TempDir::new("ref-lmp");
    let mut failures = Vec::new();
    for name in dem_scenes() {
        let scene = load_scene(&root().join(format!("experiments/scenes/{name}.toml")))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        // what the scene asks for, in deck order
        let mut fixes = vec![("integ".to_string(), "nve/sphere".to_string())];
        let mut regions = Vec::new();
        for w in scene.walls() {
            fixes.push((format!("wall_{}", sanitize(&w.name)), "wall/gran".into()));
        }
        for s in scene.surfaces() {
            let id = format!("surf_{}", sanitize(&s.name));
            match s.shape {
                Shape::Cylinder(_) => fixes.push((id, "wall/gran".into())),
                Shape::Cone(_) => {
                    regions.push((id.clone(), "cone".to_string()));
                    fixes.push((id, "wall/gran/region".into()));
                }
            }
        }
        if scene.gravity().iter().any(|g| *g != 0.0) {
            fixes.push(("grav".into(), "gravity".into()));
        }
        let dir = tmp.join(&name);
        std::fs::create_dir_all(&dir).expect("temp dir");
        let deck = std::fs::read_to_string(root().join("reference").join(&name).join("in.lammps"))
            .expect("in.lammps");
        let runs = deck.lines().filter(|l| l.starts_with("run ")).count();
        assert_eq!(
            runs, 1,
            "{name}: one `run` line expected in the committed deck"
        );
        let probe: String = deck
            .lines()
            .map(|l| {
                if l.starts_with("run ") {
                    "info fixes regions\nrun 0".to_string()
                } else {
                    l.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join("\n");
        std::fs::write(dir.join("in.lammps"), probe).expect("write deck");
        std::fs::copy(
            root().join("reference").join(&name).join("data.lmp"),
            dir.join("data.lmp"),
        )
        .expect("copy data.lmp");
        let out = Command::new("lmp")
            .args(["-in", "in.lammps", "-log", "none", "-nocite"])
            .current_dir(&dir)
            .output()
            .expect("lmp starts");
        let screen = String::from_utf8_lossy(&out.stdout);
        if !out.status.success() {
            failures.push(format!(
                "{name}: lmp failed ({}): {}",
                out.status,
                screen.lines().rev().take(5).collect::<Vec<_>>().join(" | ")
            ));
            continue;
        }
        // LAMMPS's own history fix of the pair style is not the scene's
        let held: Vec<(String, String)> = info_block(&screen, "Fix information:", "Fix[")
            .into_iter()
            .filter(|(id, _)| !id.starts_with("NEIGH_HISTORY"))
            .collect();
        if held != fixes {
            failures.push(format!(
                "{name}: LAMMPS holds the fixes {held:?}, the scene asks for {fixes:?}"
            ));
        }
        let held_regions = info_block(&screen, "Region information:", "Region[");
        if held_regions != regions {
            failures.push(format!(
                "{name}: LAMMPS holds the regions {held_regions:?}, the scene asks for {regions:?}"
            ));
        }
        // a vibrating wall keeps its wiggle in the deck LAMMPS read
        for w in scene.walls() {
            let id = format!("fix wall_{} ", sanitize(&w.name));
            let line = deck.lines().find(|l| l.starts_with(&id)).unwrap_or("");
            if line.contains(" wiggle ") != w.vibration.is_some() {
                failures.push(format!("{name}: wall `{}`: {line}", w.name));
            }
        }
        eprintln!(
            "{name}: LAMMPS holds {} fixes and {} regions, as the scene asks",
            held.len(),
            held_regions.len()
        );
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
