//! The benchmark binaries refuse counts and scales out of range (naming the option, the value
//! and the range) and never replace an existing results file, such as the committed
//! `report/bench/*.json`, without `--overwrite`; all before any measurement starts.

use granular_drift::study::bench::{check_figure, check_out, count_in, scale_arg};
use std::process::Command;

fn refused(exe: &str, args: &[&str]) -> String {
    let out = Command::new(exe)
        .args(args)
        .output()
        .expect("start the binary");
    assert!(
        !out.status.success(),
        "{exe} {args:?} must fail: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn scratch_out(tag: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("bench_args_{tag}_{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("scratch dir");
    d.join("results.json")
}

#[test]
fn bench_engine_refuses_runs_and_scales_out_of_range() {
    let exe = env!("CARGO_BIN_EXE_bench_engine");
    let out = scratch_out("engine");
    let out = out.to_str().expect("path");
    for (args, needle) in [
        (vec!["--runs", "0"], "'0' for '--runs <RUNS>'"),
        (vec!["--scale", "0"], "'0' for '--scale <SCALE>'"),
        (vec!["--scale", "nan"], "'nan' for '--scale <SCALE>'"),
        (vec!["--scale", "-1"], "'-1' for '--scale <SCALE>'"),
        (vec!["--scale", "inf"], "'inf' for '--scale <SCALE>'"),
    ] {
        let mut a = args.clone();
        a.extend(["--out", out]);
        let e = refused(exe, &a);
        assert!(e.contains(needle), "{args:?}: {e}");
        assert!(e.contains("allowed:"), "{args:?} gives no range: {e}");
    }
    assert!(
        !std::path::Path::new(out).exists(),
        "nothing may be written"
    );
}

#[test]
fn the_other_bench_binaries_refuse_counts_out_of_range() {
    for (exe, args, needle) in [
        (
            env!("CARGO_BIN_EXE_bench_vs_lammps"),
            vec!["--runs", "2"],
            "'2' for '--runs <RUNS>'",
        ),
        (
            env!("CARGO_BIN_EXE_bench_vs_lammps"),
            vec!["--scale", "nan"],
            "'nan' for '--scale <SCALE>'",
        ),
        (
            env!("CARGO_BIN_EXE_bench_vs_lammps"),
            vec!["--ensemble", "0"],
            "'0' for '--ensemble <ENSEMBLE>'",
        ),
        (
            env!("CARGO_BIN_EXE_bench_ratchet"),
            vec!["--repeats", "0"],
            "'0' for '--repeats <REPEATS>'",
        ),
    ] {
        let out = scratch_out("other");
        let mut a = args.clone();
        a.extend(["--out", out.to_str().expect("path")]);
        let e = refused(exe, &a);
        assert!(e.contains(needle), "{args:?}: {e}");
        assert!(e.contains("allowed:"), "{args:?} gives no range: {e}");
        assert!(!out.exists(), "nothing may be written");
    }
}

#[test]
fn bench_binaries_keep_existing_results_without_overwrite() {
    for (exe, extra) in [
        (env!("CARGO_BIN_EXE_bench_engine"), vec!["--runs", "1"]),
        (env!("CARGO_BIN_EXE_bench_vs_lammps"), vec!["--runs", "3"]),
        (env!("CARGO_BIN_EXE_bench_ratchet"), vec!["--repeats", "1"]),
        (env!("CARGO_BIN_EXE_bench_threads"), vec!["--runs", "3"]),
    ] {
        let out = scratch_out("keep");
        std::fs::write(&out, "{\"committed\": true}\n").expect("write");
        let mut a = extra.clone();
        a.extend(["--out", out.to_str().expect("path")]);
        let e = refused(exe, &a);
        assert!(e.contains("--overwrite"), "{exe}: {e}");
        assert_eq!(
            std::fs::read_to_string(&out).expect("read"),
            "{\"committed\": true}\n",
            "{exe} changed the file"
        );
    }
}

#[test]
fn the_default_outputs_are_the_committed_files_and_are_kept() {
    // run from the crate root, where `report/bench/engine.json` is committed: refused at once
    let root = env!("CARGO_MANIFEST_DIR");
    let committed = std::path::Path::new(root).join("report/bench/engine.json");
    assert!(committed.exists());
    let before = std::fs::read(&committed).expect("read");
    let out = Command::new(env!("CARGO_BIN_EXE_bench_engine"))
        .args(["--runs", "1"])
        .current_dir(root)
        .output()
        .expect("start");
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.contains("report/bench/engine.json") && e.contains("--overwrite"),
        "{e}"
    );
    assert_eq!(std::fs::read(&committed).expect("read"), before);
}

#[test]
fn the_checks_name_the_value_and_the_range() {
    let runs = count_in(1, 100);
    assert_eq!(runs("5"), Ok(5));
    let e = runs("0").unwrap_err();
    assert!(e.contains('0') && e.contains("1..=100"), "{e}");
    assert!(runs("x").unwrap_err().contains("1..=100"));
    assert_eq!(scale_arg("0.5"), Ok(0.5));
    for bad in ["0", "nan", "NaN", "inf", "-0.5", "1e9"] {
        let e = scale_arg(bad).unwrap_err();
        assert!(e.contains("allowed"), "{bad}: {e}");
    }
    assert!(check_figure("x", 1.0).is_ok());
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = check_figure("cubic3d steps/s", bad)
            .unwrap_err()
            .to_string();
        assert!(e.contains("cubic3d steps/s") && e.contains("finite"), "{e}");
    }
    let out = scratch_out("check");
    assert!(check_out(&out, false).is_ok());
    std::fs::write(&out, "x").expect("write");
    assert!(check_out(&out, false).is_err());
    assert!(check_out(&out, true).is_ok());
}
