//! A tiny regime map run end to end through `explore_regimes`'s library (issue 28): the random
//! packing and the default reading's BL and FC at Gamma 0.5 and 4, one seed, 2 s windows, the
//! paper's table only. The snapshot holds every label, vote and boundary of the map and the
//! runs' measurements rounded to 6 significant digits (the runs are deterministic; a change
//! here means the engine, a probe or a rule changed).

mod common;

use granular_drift::study::claims::harness::SweepConfig;
use granular_drift::study::regimes::screen;
use std::fmt::Write as _;

/// `x` with 6 significant digits (`-` for null).
fn r6(v: &serde_json::Value) -> String {
    match v.as_f64() {
        Some(0.0) => "0".into(),
        Some(x) => format!("{x:.5e}"),
        None => match v {
            serde_json::Value::Null => "-".into(),
            other => other.to_string(),
        },
    }
}

#[test]
fn a_tiny_map_is_stable() {
    let runs = common::TempDir::new("regimes-map-runs");
    let report = common::TempDir::new("regimes-map-report");
    let cfg = SweepConfig {
        gammas: Some(vec![0.5, 4.0]),
        seeds: Some(1),
        time: Some(2.0),
        transient: Some(0.2),
        runs_dir: runs.to_path_buf(),
        report: Some(report.to_path_buf()),
        scenes: std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/scenes"),
        progress: false,
        ..SweepConfig::default()
    };
    let opts = screen::Options {
        variants: Some(Vec::new()),
    };
    let readme = screen::run(&cfg, &opts, std::time::Instant::now(), "test")
        .expect("screen")
        .expect("complete");
    assert!(readme.exists());
    let dir = report.join(screen::NAME);
    let sum: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(sum["runs"], 6);
    let v = &sum["variants"][0];
    assert_eq!(v["name"], "paper");
    let mut snap = String::new();
    for (name, b) in [
        ("gamma_d", &v["boundaries"]["gamma_d"]),
        ("gamma_f", &v["boundaries"]["gamma_f"]),
        ("gamma_f_msd", &v["boundaries"]["gamma_f_msd"]),
    ] {
        let _ = writeln!(snap, "{name}: {}", b["text"].as_str().unwrap_or("-"));
    }
    for b in v["boundaries"]["gamma_s_family"].as_array().unwrap() {
        let _ = writeln!(
            snap,
            "gamma_s {}: {}",
            b["of"].as_str().unwrap(),
            b["boundary"]["text"].as_str().unwrap()
        );
    }
    for l in v["labels"].as_array().unwrap() {
        let _ = writeln!(
            snap,
            "{} G{}: intact {} fluid {} drift {} votes {}",
            l["family"].as_str().unwrap(),
            l["gamma"],
            l["intact"],
            l["fluid"],
            l["drift_significant"],
            l["votes"]
        );
    }
    // the runs' measurements
    let csv = std::fs::read_to_string(dir.join("runs.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let keep = [
        "family",
        "gamma",
        "seed",
        "stopped_at_s",
        "vx_mean_m_per_s",
        "vx_se_blocks",
        "intact_fraction",
        "msd_rel_rmin2",
        "changed_fraction",
        "flight_fraction",
        "sliding_fraction",
        "lid_fraction",
    ];
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        let cells: Vec<String> = keep
            .iter()
            .map(|k| {
                let i = header.iter().position(|h| h == k).unwrap();
                let s = f[i];
                match s.parse::<f64>() {
                    Ok(x) if k.contains("fraction") || k.contains("vx") || k.contains("msd") => {
                        r6(&serde_json::json!(x))
                    }
                    _ => s.to_string(),
                }
            })
            .collect();
        let _ = writeln!(snap, "{}", cells.join(" "));
    }
    insta::assert_snapshot!("regimes_tiny_map", snap);
}

#[test]
fn the_slurm_script_names_only_options_of_the_binary() {
    let script = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("experiments/slurm/explore_regimes.sh"),
    )
    .expect("experiments/slurm/explore_regimes.sh");
    let shards: usize = script
        .lines()
        .find_map(|l| l.strip_prefix("SHARDS="))
        .and_then(|v| v.trim().parse().ok())
        .expect("SHARDS=<n>");
    assert!(script.contains(&format!("#SBATCH --array=0-{}\n", shards - 1)));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_explore_regimes"))
        .arg("--help")
        .output()
        .expect("--help");
    let help = String::from_utf8_lossy(&out.stdout).to_string();
    let mut checked = 0;
    for line in script.lines() {
        if line.starts_with("exec ") || line.contains("explore_regimes --full --merge") {
            for flag in line.split_whitespace().filter(|w| w.starts_with("--")) {
                let flag = flag.trim_matches('"');
                assert!(help.contains(flag), "{flag} of `{line}` is not an option");
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 3, "the exec line and the two merges");
    assert!(script.contains("--shard \"${SLURM_ARRAY_TASK_ID}/${SHARDS}\""));
}

#[test]
fn the_slurm_script_states_the_full_screens_run_count() {
    use granular_drift::study::regimes::run::{members, Plan};
    let cfg = SweepConfig {
        full: true,
        scenes: std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/scenes"),
        ..SweepConfig::default()
    };
    let plan = screen::plan(&cfg, &screen::Options::default()).expect("plan");
    assert_eq!(plan, Plan::full());
    let fams = screen::families(&cfg, &plan).expect("families");
    let (runs, uses) = members(&plan, &fams).expect("members");
    let distinct: std::collections::BTreeSet<&str> = runs.iter().map(|m| m.key()).collect();
    assert_eq!(distinct.len(), runs.len());
    assert!(
        uses.len() > runs.len(),
        "peak_to_peak shares the paper's runs"
    );
    let script = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("experiments/slurm/explore_regimes.sh"),
    )
    .expect("experiments/slurm/explore_regimes.sh");
    let text = format!("# The full screen is {} distinct runs", runs.len());
    assert!(script.contains(&text), "the script does not say {text:?}");
}
