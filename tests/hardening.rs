//! Issue 33's hostile-user cases, each refused with a message that names the file, the field,
//! the value and the range (or run to a clean error):
//!
//! * `tests/scenes/harden/`: one fixture per refusal of a scene (duplicate names, fields a
//!   motion kind does not use, walls whose motion leaves no room for the grains, special files
//!   as CSV sources, a contact law that overflows the stability estimate), each with an
//!   `.expected` substring of its message; all messages snapshotted together;
//! * `tests/scenes/limits/`: scenes valid on a large machine and refused under a memory limit
//!   (`--max-memory`, `ulimit -v`) or for outputs beyond the disk, run through `drift`;
//! * special files (FIFO, `/dev/zero`) refused without blocking, command-line bounds, deck IDs,
//!   locks that name no holder, and the temporary file of a checkpoint whose write fails.

mod common;

use granular_drift::build::{build, BuildOptions};
use granular_drift::scene::Scene;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const MANIFEST: &str = env!("CARGO_MANIFEST_DIR");

fn harden_dir() -> PathBuf {
    Path::new(MANIFEST).join("tests/scenes/harden")
}

/// Parse, validate and build a scene the way `drift run` does; `Err` holds the message.
fn load_and_build(rel: &str) -> Result<(), String> {
    let path = Path::new(MANIFEST).join(rel);
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{rel}: {e}"))?;
    let scene = Scene::from_toml_str(&text, rel).map_err(|e| e.to_string())?;
    let opts = BuildOptions {
        threads: 1,
        base_dir: path.parent().map(Path::to_path_buf),
        ..BuildOptions::default()
    };
    build(&scene, rel, &opts)
        .map(|_| ())
        .map_err(|e| e.to_string().replace(&format!("{MANIFEST}/"), ""))
}

fn drift(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_drift"))
        .args(args)
        .current_dir(MANIFEST)
        .output()
        .expect("drift runs")
}

/// Run `drift` with `args`, killed if it has not exited after `limit`: `(output, elapsed)`;
/// panics naming the command when it had to be killed (it blocked).
fn drift_within(args: &[&str], limit: Duration) -> (Output, Duration) {
    let t0 = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_drift"))
        .args(args)
        .current_dir(MANIFEST)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("drift starts");
    loop {
        if child.try_wait().expect("wait").is_some() {
            let elapsed = t0.elapsed();
            return (child.wait_with_output().expect("output"), elapsed);
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("drift {args:?} had not exited after {limit:?}: it blocked");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn every_hardening_fixture_is_refused_with_its_expected_message() {
    let mut names: Vec<String> = std::fs::read_dir(harden_dir())
        .expect("tests/scenes/harden")
        .filter_map(|e| {
            let p = e.ok()?.path();
            (p.extension()? == "toml").then(|| p.file_stem().unwrap().to_string_lossy().into())
        })
        .collect();
    names.sort();
    assert!(names.len() >= 10, "{names:?}");
    let mut lines = Vec::new();
    let mut failures = Vec::new();
    for name in &names {
        let rel = format!("tests/scenes/harden/{name}.toml");
        let expected = std::fs::read_to_string(harden_dir().join(format!("{name}.expected")))
            .unwrap_or_else(|_| panic!("{name}.expected"))
            .trim()
            .to_string();
        match load_and_build(&rel) {
            Ok(()) => failures.push(format!("{name}: accepted, expected an error")),
            Err(msg) => {
                if !msg.contains(&expected) {
                    failures.push(format!("{name}:\n    {msg}\n  lacks\n    {expected}"));
                }
                if !msg.contains(&rel) {
                    failures.push(format!("{name}: the message does not name the file: {msg}"));
                }
                lines.push(format!("{name}: {msg}"));
            }
        }
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
    insta::assert_snapshot!("hardening_fixture_messages", lines.join("\n"));
}

/// The base scene with `edit` applied, parsed and validated (`Err`: the message).
fn base_with(edit: impl Fn(String) -> String) -> Result<(), String> {
    let text =
        edit(std::fs::read_to_string(Path::new(MANIFEST).join("tests/scenes/base.toml")).unwrap());
    Scene::from_toml_str(&text, "t.toml")
        .and_then(|s| s.validate("t.toml").map(|_| ()))
        .map_err(|e| e.to_string())
}

#[test]
fn plates_shaken_together_keep_their_gap_and_pass() {
    // 9 mm of amplitude each, in phase, in a box 5 cm tall: the 2 cm gap never changes
    let together = |s: String| {
        s.replace("hi = [0.02, 0.01, 0.02]", "hi = [0.02, 0.01, 0.05]")
            .replace(
                "motion = { kind = \"vibrating\", gamma = 1.5, frequency = 100.0 }",
                "motion = { kind = \"vibrating\", amplitude = 9e-3, frequency = 100.0 }",
            )
            .replace(
                "motion = { kind = \"static\" }",
                "motion = { kind = \"vibrating\", amplitude = 9e-3, frequency = 100.0 }",
            )
    };
    base_with(together).expect("in-phase plates keep their gap");
    // the same plates at different frequencies come as close as their extremes allow: the
    // floor reaches 18 mm, the lid stays above 20 mm: 2 mm, less than a grain
    let apart = |s: String| together(s).replacen("frequency = 100.0 }", "frequency = 90.0 }", 1);
    let e = base_with(apart).unwrap_err();
    assert!(
        e.contains("field `walls[0].motion`")
            && e.contains("sweeps z in [0.0, 0.018] m")
            && e.contains("less than the largest grain diameter 0.004 m"),
        "{e}"
    );
}

#[test]
fn every_tagged_table_refuses_fields_its_kind_does_not_use() {
    let cone = std::fs::read_to_string(
        Path::new(MANIFEST).join("tests/scenes/bad/surface_cone_phase.toml"),
    )
    .unwrap();
    let t = cone.replacen(
        "motion = { kind = \"vibrating\", gamma = 1.5, frequency = 100.0 }",
        "motion = { kind = \"static\", amplitude = 1e-3 }",
        1,
    );
    let e = Scene::from_toml_str(&t, "c.toml").unwrap_err().to_string();
    assert!(
        e.contains(
            "unknown field `surfaces[0].motion.amplitude`: kind = \"static\" takes no other field"
        ),
        "{e}"
    );
    // an array-of-tables motion is located too, with its line and column
    let t = std::fs::read_to_string(Path::new(MANIFEST).join("tests/scenes/base.toml"))
        .unwrap()
        .replace(
            "motion = { kind = \"static\" }",
            "[walls.motion]\nkind = \"static\"\nphase = 0.0",
        );
    let e = Scene::from_toml_str(&t, "b.toml").unwrap_err().to_string();
    assert!(e.starts_with("b.toml:4"), "{e}");
    assert!(e.contains("unknown field `walls[1].motion.phase`"), "{e}");
    // the same rule as the struct variants
    let t = std::fs::read_to_string(Path::new(MANIFEST).join("tests/scenes/base.toml"))
        .unwrap()
        .replace(
            "gamma = 1.5, frequency = 100.0",
            "gamma = 1.5, frequency = 100.0, radius = 1.0",
        );
    let e = Scene::from_toml_str(&t, "b.toml").unwrap_err().to_string();
    assert!(e.contains("unknown field `walls[0].motion.radius`"), "{e}");
}

#[test]
fn fifo_and_dev_zero_are_refused_within_a_second() {
    let tmp = common::TempDir::new("harden-fifo");
    let fifo = tmp.join("scene.toml");
    let csv_fifo = tmp.join("grains.csv");
    for p in [&fifo, &csv_fifo] {
        let st = Command::new("mkfifo").arg(p).status().expect("mkfifo runs");
        assert!(st.success(), "mkfifo {}", p.display());
    }
    // a scene whose CSV source is the FIFO (no writer: an open without O_NONBLOCK blocks)
    let base = std::fs::read_to_string(Path::new(MANIFEST).join("tests/scenes/base.toml")).unwrap();
    let i = base.find("[particles]").unwrap();
    let j = base.find("[output]").unwrap();
    let csv_scene = tmp.join("csv_fifo.toml");
    std::fs::write(
        &csv_scene,
        format!(
            "{}[particles]\nbuilder = \"csv\"\npath = \"grains.csv\"\n\n{}",
            &base[..i],
            &base[j..]
        ),
    )
    .unwrap();
    let zero_scene = "tests/scenes/harden/csv_dev_zero.toml";
    let cases: [(&str, &str); 4] = [
        (
            fifo.to_str().unwrap(),
            "is a FIFO (named pipe), not a regular file",
        ),
        ("/dev/zero", "is a character device, not a regular file"),
        (
            csv_scene.to_str().unwrap(),
            "is a FIFO (named pipe), not a regular file",
        ),
        (zero_scene, "is a character device, not a regular file"),
    ];
    for (scene, why) in cases {
        for cmd in ["check", "run"] {
            let out = tmp.join(format!("out-{cmd}"));
            let args: Vec<&str> = match cmd {
                "check" => vec!["check", scene],
                _ => vec!["run", scene, "--quiet", "--out", out.to_str().unwrap()],
            };
            let (o, elapsed) = drift_within(&args, Duration::from_secs(1));
            let e = stderr(&o);
            assert_eq!(o.status.code(), Some(1), "{args:?}: {e}");
            assert!(e.contains(why), "{args:?}: {e}");
            eprintln!(
                "drift {cmd} {scene}: refused in {:.3} s",
                elapsed.as_secs_f64()
            );
        }
    }
}

#[test]
fn a_scene_over_the_memory_limit_is_refused_before_its_grains_are_made() {
    let scene = "tests/scenes/limits/lattice_10m.toml";
    // the 10 million grains would take about 1.8 GB as a bare state alone: a process limited
    // to 1 GB of address space that made them would abort; it refuses instead, naming the limit
    let o = Command::new("bash")
        .args([
            "-c",
            &format!(
                "ulimit -v 1000000 && exec {} check {scene}",
                env!("CARGO_BIN_EXE_drift")
            ),
        ])
        .current_dir(MANIFEST)
        .output()
        .expect("bash runs");
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains(
            "field `particles.rows` = 1000 (x 10000 columns): the run would need about 18.00 GB"
        ) && e.contains("the address-space limit (ulimit -v)"),
        "{e}"
    );
    for cmd in ["check", "run"] {
        let tmp = common::TempDir::new("harden-mem");
        let out = tmp.join("out");
        let mut args = vec![cmd, scene, "--max-memory", "4G"];
        if cmd == "run" {
            args.extend(["--quiet", "--out", out.to_str().unwrap()]);
        }
        let o = drift(&args);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{e}");
        assert!(
            e.contains("more than the memory limit 4.00 GB (set with --max-memory)"),
            "{e}"
        );
        assert!(!out.join("checkpoint.bin").exists());
    }
    // a bad size is refused by the option itself
    let o = drift(&["check", scene, "--max-memory", "4X"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("invalid value '4X' for '--max-memory <SIZE>'"));
}

#[test]
fn the_csv_builder_stops_at_the_grains_the_memory_limit_holds() {
    let scene = "tests/scenes/limits/csv_1000.toml";
    let o = drift(&["check", scene]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("grains: 1000"));
    let o = drift(&["check", scene, "--max-memory", "1M"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("grains_1000.csv:574: more than 572 grains: the memory limit 1.00 MB (set with --max-memory) holds 572 grains"),
        "{e}"
    );
}

#[test]
fn outputs_beyond_the_free_space_are_refused_before_the_first_step() {
    let scene = "tests/scenes/limits/outputs_beyond_the_disk.toml";
    let o = drift(&["check", scene]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("outputs, timeseries.csv: at most 8.80 TB (100000000001 rows")
            && text.contains("outputs, dump.lammpstrj: at most 78.70 TB"),
        "{text}"
    );
    let tmp = common::TempDir::new("harden-space");
    let out = tmp.join("out");
    let o = drift(&["run", scene, "--quiet", "--out", out.to_str().unwrap()]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("the run's outputs would need up to 87.50 TB (timeseries.csv 8.80 TB, dump.lammpstrj 78.70 TB")
            && e.contains("free on this file system")
            && e.contains("--ignore-free-space")
            && e.contains("nothing was run"),
        "{e}"
    );
    // refused before the build and the first step: nothing but the (released) lock was made
    let left: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert!(left.is_empty(), "{left:?}");
    // a run within the free space says what it will write before it starts
    let ok = tmp.join("ok");
    let o = drift(&[
        "run",
        "tests/scenes/base.toml",
        "--quiet",
        "--out",
        ok.to_str().unwrap(),
    ]);
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    assert!(
        e.contains("timeseries.csv: at most") && e.contains("free on the output's file system"),
        "{e}"
    );
}

#[test]
fn command_line_counts_are_bounded_with_option_value_and_range() {
    for (args, needle) in [
        (
            vec!["run", "tests/scenes/base.toml", "--threads", "100000"],
            "invalid value '100000' for '--threads <THREADS>': must be in 0..=1024",
        ),
        (
            vec!["run", "tests/scenes/base.toml", "--steps", "200000000000"],
            "invalid value '200000000000' for '--steps <STEPS>': must be in 0..=100000000000",
        ),
        (
            vec!["run", "tests/scenes/base.toml", "--time", "nan"],
            "invalid value 'nan' for '--time <TIME>': must be a finite time >= 0 s",
        ),
        (
            vec![
                "crosscheck",
                "tests/scenes/base.toml",
                "--controls",
                "1000000",
            ],
            "invalid value '1000000' for '--controls <CONTROLS>': must be in 0..=1000",
        ),
        (
            vec!["crosscheck", "tests/scenes/base.toml", "--every", "0"],
            "invalid value '0' for '--every <EVERY>': must be in 1..=100000000000",
        ),
    ] {
        let (o, _) = drift_within(&args, Duration::from_secs(10));
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert!(e.contains(needle), "{args:?}: {e}");
    }
    // the library refuses too (a program calling it with a thread count from elsewhere)
    let scene = Scene::from_file(&Path::new(MANIFEST).join("tests/scenes/base.toml")).unwrap();
    let opts = BuildOptions {
        threads: 100_000,
        ..BuildOptions::default()
    };
    let e = build(&scene, "base.toml", &opts)
        .err()
        .expect("refused")
        .to_string();
    assert!(
        e.contains("field `--threads` = 100000: must be in 0..=1024"),
        "{e}"
    );
    // claim_ratchet's grid
    for (opt, v) in [
        ("--a-count", "1000000000000"),
        ("--realizations", "0"),
        ("--threads", "5000"),
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_claim_ratchet"))
            .args([opt, v, "--out-dir", "/nonexistent/never-written"])
            .output()
            .expect("claim_ratchet runs");
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{opt} {v}: {e}");
        assert!(
            e.contains(&format!("invalid value '{v}' for '{opt}"))
                && e.contains("must be a whole number in"),
            "{e}"
        );
    }
}

#[test]
fn deck_writers_refuse_names_that_meet_in_one_id() {
    let tmp = common::TempDir::new("harden-ids");
    let text = std::fs::read_to_string(Path::new(MANIFEST).join("tests/scenes/base.toml"))
        .unwrap()
        .replace("name = \"bottom\"", "name = \"plate-a\"")
        .replace("name = \"top\"", "name = \"plate_a\"")
        .replace(
            "motion = { kind = \"static\" }",
            "motion = { kind = \"vibrating\", gamma = 1.5, frequency = 100.0 }",
        );
    let scene = tmp.join("ids.toml");
    std::fs::write(&scene, text).unwrap();
    // the names differ, so the scene is valid; the LAMMPS deck would hold `fix wall_plate_a`
    // twice, the LIGGGHTS deck (vibrating plates are meshes there) `fix mesh_plate_a`
    let o = drift(&["check", scene.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    for (cmd, code, id) in [
        ("lammps", "LAMMPS", "wall_plate_a"),
        ("liggghts", "LIGGGHTS", "mesh_plate_a"),
    ] {
        let out = tmp.join(cmd);
        let o = drift(&[cmd, scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{e}");
        assert!(
            e.contains(&format!("the {code} deck would define fix `{id}` twice"))
                && e.contains("walls[0] (`plate-a`) and walls[1] (`plate_a`) give the same ID"),
            "{e}"
        );
        assert!(!out.exists(), "{cmd}: nothing written");
    }
}

#[test]
fn a_lock_that_names_no_holder_is_taken_over_after_the_usual_age() {
    let tmp = common::TempDir::new("harden-lock");
    let out = tmp.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let lock = out.join("run.lock");
    std::fs::write(&lock, b"").unwrap();
    let run = || {
        drift(&[
            "run",
            "tests/scenes/base.toml",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ])
    };
    let o = run();
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("the lock file is empty")
            && e.contains("taken over once it is older than 200 s"),
        "{e}"
    );
    let f = std::fs::OpenOptions::new().write(true).open(&lock).unwrap();
    f.set_modified(std::time::SystemTime::now() - Duration::from_secs(300))
        .unwrap();
    drop(f);
    let o = run();
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    assert!(e.contains("stale lock (the lock file is empty"), "{e}");
    assert!(!lock.exists(), "released after the run");
}

#[test]
fn a_failed_checkpoint_write_leaves_no_temporary_file() {
    // the injected failure: a file-size limit of 1 kB (`ulimit -f 1`, SIGXFSZ ignored so
    // that the write returns EFBIG), below the size of the base scene's checkpoint; the run has
    // no time series, so the checkpoint is the first file to reach the limit
    let tmp = common::TempDir::new("harden-tmp");
    let text = std::fs::read_to_string(Path::new(MANIFEST).join("tests/scenes/base.toml"))
        .unwrap()
        .replace(
            "observables = [\"x_cm\", \"kinetic_energy\"]\nsample_interval = 1.0e-4",
            "checkpoint_interval = 5.0e-5",
        );
    let scene = tmp.join("ck.toml");
    std::fs::write(&scene, text).unwrap();
    let out = tmp.join("out");
    let o = Command::new("bash")
        .args([
            "-c",
            &format!(
                "trap '' XFSZ; ulimit -f 1 && exec {} run {} --quiet --out {}",
                env!("CARGO_BIN_EXE_drift"),
                scene.display(),
                out.display()
            ),
        ])
        .output()
        .expect("bash runs");
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("checkpoint.bin") && e.contains("File too large"),
        "{e}"
    );
    let left: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        !left
            .iter()
            .any(|n| n.contains(".tmp.") || n.starts_with(".drift-write-test")),
        "{left:?}"
    );
    assert!(!left.iter().any(|n| n == "run.lock"), "{left:?}");
}

#[test]
fn a_blown_up_run_stops_at_the_step_it_overflows_and_keeps_the_last_good_checkpoint() {
    let scene = "tests/scenes/limits/blow_up.toml";
    // the engine alone: its guard at the neighbour-list rebuilds stops the run, at the first
    // rebuild that sees the overflow (step 102: the velocity that overflows comes from the
    // closing half kick of step 101, after that step's rebuild; the runner, which looks at the
    // end of every stretch it runs, names step 101)
    let s = Scene::from_file(&Path::new(MANIFEST).join(scene)).unwrap();
    let opts = BuildOptions {
        threads: 1,
        force: true,
        ..BuildOptions::default()
    };
    let mut sim = build(&s, scene, &opts).expect("builds with --force");
    match sim.run(200) {
        Err(granular_drift::util::error::RunError::NonFinite {
            grain, step, what, ..
        }) => {
            assert_eq!((grain, step), (1, 102), "{what}");
            assert!(
                what.starts_with("kinetic energy m |v|^2 / 2 = inf J"),
                "{what}"
            );
        }
        other => panic!("the blow-up was not caught: {other:?}"),
    }
    // drift check refuses the law; drift run (forced) and drift resume exit non-zero
    let o = drift(&["check", scene]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stdout).contains("ABOVE: refused unless --force"));
    let tmp = common::TempDir::new("harden-blowup");
    let out = tmp.join("out");
    let o = drift(&[
        "run",
        scene,
        "--force",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    let ck = out.join("checkpoint.bin");
    assert!(
        e.contains("non-finite state: grain 1 at step 101 (t = 1.010000e-3 s): kinetic energy")
            && e.contains(&format!(
                "the last good checkpoint is kept: {}",
                ck.display()
            )),
        "{e}"
    );
    // no output holds a value that is not finite: the rows stop at step 100
    let ts = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let last = ts.lines().last().unwrap();
    assert!(last.starts_with("100,"), "{last}");
    assert!(!ts.contains("inf") && !ts.contains("NaN"), "{last}");
    assert!(!out.join("meta.json").exists());
    let o = drift(&["resume", ck.to_str().unwrap(), "--quiet"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("non-finite state: grain 1 at step 101"), "{e}");
}
