//! Bad scenes get a clear error: every fixture in `tests/scenes/bad/` has exactly one defect and
//! an `.expected` file with a substring its message must contain (the field path and the value).
//! All messages are snapshotted together in `tests/snapshots/scene_errors__bad_fixture_messages.snap`.

mod common;

use granular_drift::build::{build, scene_info, BuildOptions};
use granular_drift::scene::Scene;
use std::path::{Path, PathBuf};
use std::process::Command;

const MANIFEST: &str = env!("CARGO_MANIFEST_DIR");

fn bad_dir() -> PathBuf {
    Path::new(MANIFEST).join("tests/scenes/bad")
}

/// Names (without `.toml`) of the bad fixtures, sorted.
fn fixtures() -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(bad_dir())
        .expect("tests/scenes/bad exists")
        .filter_map(|e| {
            let p = e.ok()?.path();
            if p.extension()? != "toml" {
                return None;
            }
            Some(p.file_stem()?.to_string_lossy().into_owned())
        })
        .collect();
    names.sort();
    names
}

/// Strip the machine-specific checkout prefix from a message.
fn relative(msg: &str) -> String {
    msg.replace(&format!("{MANIFEST}/"), "")
}

/// Parse, validate and build a scene the way `drift run` does (the scene label relative to the
/// crate, relative paths resolved against the scene's directory). `Err` holds the message.
fn load_and_build(rel: &str, force: bool) -> Result<(), String> {
    let path = Path::new(MANIFEST).join(rel);
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{rel}: {e}"))?;
    let scene = Scene::from_toml_str(&text, rel).map_err(|e| e.to_string())?;
    scene.validate(rel).map_err(|e| e.to_string())?;
    let opts = BuildOptions {
        threads: 1,
        force,
        base_dir: path.parent().map(Path::to_path_buf),
        ..BuildOptions::default()
    };
    build(&scene, rel, &opts)
        .map(|_| ())
        .map_err(|e| relative(&e.to_string()))
}

fn fixture_rel(name: &str) -> String {
    format!("tests/scenes/bad/{name}.toml")
}

#[test]
fn base_scene_builds() {
    // every bad fixture is this scene with one defect
    load_and_build("tests/scenes/base.toml", false).expect("the base scene is valid");
}

#[test]
fn every_fixture_has_an_expected_message() {
    let names = fixtures();
    assert!(names.len() >= 25, "only {} fixtures", names.len());
    for entry in std::fs::read_dir(bad_dir()).unwrap() {
        let p = entry.unwrap().path();
        let stem = p.file_stem().unwrap().to_string_lossy().into_owned();
        match p.extension().and_then(|e| e.to_str()) {
            Some("toml") => assert!(
                p.with_extension("expected").exists(),
                "{stem}.toml has no {stem}.expected"
            ),
            Some("expected") => assert!(
                p.with_extension("toml").exists(),
                "{stem}.expected has no {stem}.toml"
            ),
            Some("csv") => {}
            _ => panic!("unexpected file in tests/scenes/bad: {}", p.display()),
        }
    }
}

#[test]
fn bad_fixtures_fail_with_their_expected_message() {
    let mut lines = Vec::new();
    let mut failures = Vec::new();
    for name in fixtures() {
        let rel = fixture_rel(&name);
        let expected = std::fs::read_to_string(bad_dir().join(format!("{name}.expected")))
            .unwrap()
            .trim()
            .to_string();
        assert!(!expected.is_empty(), "{name}.expected is empty");
        match load_and_build(&rel, false) {
            Ok(()) => failures.push(format!("{name}: accepted, expected an error")),
            Err(msg) => {
                if !msg.contains(&expected) {
                    failures.push(format!(
                        "{name}: message\n    {msg}\n  does not contain\n    {expected}"
                    ));
                }
                if !msg.contains(&rel) && !name.starts_with("csv_") {
                    failures.push(format!("{name}: message does not name the file: {msg}"));
                }
                assert!(
                    !msg.contains(MANIFEST),
                    "{name}: absolute path in message: {msg}"
                );
                lines.push(format!("{name}: {msg}"));
            }
        }
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
    insta::assert_snapshot!("bad_fixture_messages", lines.join("\n"));
}

#[test]
fn force_accepts_dt_above_the_stability_estimate() {
    let rel = fixture_rel("dt_above_stability");
    let err = load_and_build(&rel, false).unwrap_err();
    assert!(err.contains("--force"), "{err}");
    load_and_build(&rel, true).expect("--force accepts a dt above the stability estimate");
}

#[test]
fn experiment_scenes_parse_and_validate() {
    let dir = Path::new(MANIFEST).join("experiments/scenes");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let rel = format!(
            "experiments/scenes/{}",
            p.file_name().unwrap().to_string_lossy()
        );
        let text = std::fs::read_to_string(&p).unwrap();
        // experiments/scenes also holds the ratchet model's parameter files: a DEM scene is a
        // TOML file with a [particles] table
        let table: toml::Table = text.parse().unwrap_or_else(|e| panic!("{rel}: {e}"));
        if !table.contains_key("particles") {
            continue;
        }
        let scene = Scene::from_toml_str(&text, &rel).unwrap_or_else(|e| panic!("{e}"));
        let scene = scene.validate(&rel).unwrap_or_else(|e| panic!("{e}"));
        let info = scene_info(&scene, &BuildOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        assert!(
            info.dt <= info.dt_stability,
            "{rel}: dt {} above the stability estimate {}",
            info.dt,
            info.dt_stability
        );
        assert!(info.steps > 0, "{rel}: no steps");
        n += 1;
    }
    assert!(n >= 2, "only {n} scenes in experiments/scenes");
}

/// Run `drift` from the crate root.
fn drift(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_drift"))
        .args(args)
        .current_dir(MANIFEST)
        .output()
        .expect("drift runs")
}

#[test]
fn drift_check_reports_bad_scenes_on_stderr() {
    for (name, expected) in [
        (
            "unknown_run_field",
            "tests/scenes/bad/unknown_run_field.toml:5:1: unknown field `run.dtt`",
        ),
        (
            "overlap_at_start",
            "tests/scenes/bad/overlap_at_start.toml: grain ids 1 and 2 overlap at the start",
        ),
        ("dt_above_stability", "pass --force"),
    ] {
        let out = drift(&["check", &fixture_rel(name)]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{name}: drift check succeeded");
        assert_eq!(out.status.code(), Some(1), "{name}: {stderr}");
        assert!(
            stderr.starts_with("error: ") && stderr.contains(expected),
            "{name}: stderr {stderr:?} does not contain {expected:?}"
        );
    }
    let ok = drift(&["check", "tests/scenes/base.toml"]);
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
}

#[test]
fn drift_run_refuses_a_bad_scene_and_writes_nothing() {
    let tmp = common::TempDir::new("scene-errors-run-refused");
    let out_dir = tmp.join("out");
    let out = drift(&[
        "run",
        &fixture_rel("grain_behind_wall"),
        "--quiet",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("grain id 1 is behind or into wall `bottom`"),
        "{stderr}"
    );
    assert!(!out_dir.join("checkpoint.bin").exists());
}
