//! Fixtures of the claim tests (`tests/claims_dem.rs`, `contacts.rs`, `cubic.rs`,
//! `cylinder.rs`, `rotations.rs`, `scaling.rs`, `sliding.rs`): the committed scenes, shortened
//! or copied with edits into a test's own scenes directory, the configuration of a tiny claim
//! run, the readers of its `summary.json`, and [`r6`], the rounding of the snapshots.

use granular_drift::scene::{load_scene, HexagonalSpec, ParticlesSpec, PouredSpec, Scene};
use granular_drift::study::claims::harness::SweepConfig;
use std::path::{Path, PathBuf};

/// The committed scenes, `experiments/scenes/`.
pub fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/scenes")
}

/// The committed scene `experiments/scenes/<name>.toml`, validated.
pub fn scene(name: &str) -> Scene {
    load_scene(&scenes_dir().join(format!("{name}.toml")))
        .unwrap_or_else(|e| panic!("scene {name}: {e}"))
        .into_scene()
}

/// [`scene`] with `settle` s of settling (a lattice or a poured packing; tiny runs only).
pub fn quick_scene(name: &str, settle: f64) -> Scene {
    let mut s = scene(name);
    match &mut s.particles {
        ParticlesSpec::Hexagonal(HexagonalSpec { settle_time, .. })
        | ParticlesSpec::Poured(PouredSpec { settle_time, .. }) => *settle_time = settle,
        _ => {}
    }
    s
}

/// The text of `experiments/scenes/<name>.toml` with each `(from, to)` of `edits` replaced
/// (each `from` must occur, so that an edit of the committed scene fails here, not silently).
pub fn scene_text(name: &str, edits: &[(&str, &str)]) -> String {
    let p = scenes_dir().join(format!("{name}.toml"));
    let mut text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    for (from, to) in edits {
        assert!(text.contains(from), "{name}.toml holds {from:?}");
        text = text.replace(from, to);
    }
    text
}

/// Write [`scene_text`]`(name, edits)` as `<dir>/scenes/<name>.toml` and return the scenes
/// directory `<dir>/scenes` (for [`SweepConfig::scenes`]).
pub fn copy_scene(dir: &Path, name: &str, edits: &[(&str, &str)]) -> PathBuf {
    let scenes = dir.join("scenes");
    std::fs::create_dir_all(&scenes).expect("scenes dir");
    std::fs::write(scenes.join(format!("{name}.toml")), scene_text(name, edits))
        .expect("write scene");
    scenes
}

/// The configuration of a tiny claim run in `dir` (runs in `<dir>/runs`, the report in
/// `<dir>/report`): one seed, `time` s measured in blocks of `block` s, no transient,
/// `threads` threads, no progress bar, the scenes of `scenes`.
pub fn tiny_config(
    dir: &Path,
    scenes: PathBuf,
    time: f64,
    block: f64,
    threads: usize,
) -> SweepConfig {
    SweepConfig {
        seeds: Some(1),
        time: Some(time),
        block: Some(block),
        transient: Some(0.0),
        threads,
        runs_dir: dir.join("runs"),
        report: Some(dir.join("report")),
        scenes,
        progress: false,
        ..SweepConfig::default()
    }
}

/// The `summary.json` of the report directory `dir`, with the files it must hold beside it
/// (`expected`, each checked to exist).
pub fn read_summary(dir: &Path, expected: &[&str]) -> serde_json::Value {
    for f in expected {
        assert!(dir.join(f).exists(), "{}", dir.join(f).display());
    }
    let p = dir.join("summary.json");
    let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The checks of a summary (`metrics.checks`).
pub fn summary_checks(summary: &serde_json::Value) -> &[serde_json::Value] {
    summary["metrics"]["checks"]
        .as_array()
        .expect("metrics.checks")
}

/// The checks of a summary as the snapshots show them: name, verdict and value to [`r6`].
pub fn checks_snapshot(checks: &[serde_json::Value]) -> Vec<serde_json::Value> {
    checks
        .iter()
        .map(|c| {
            serde_json::json!({"name": c["name"], "verdict": c["verdict"],
                "value": c["value"].as_f64().map(r6)})
        })
        .collect()
}

/// Round to 6 significant digits for the snapshots (the bits are pinned by the determinism
/// tests; here the numbers are for a reader).
pub fn r6(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let e = 10f64.powi(5 - x.abs().log10().floor() as i32);
    (x * e).round() / e
}
