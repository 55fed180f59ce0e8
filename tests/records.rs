//! The per-run records a claim commits (`runs_v2.jsonl`, RULES_V2 sections 8 and 14): the
//! ordered sweep's records are the runs of the committed `runs.csv`, the v2 rules take the
//! floors' T and the plate profiles from them and fall back to the bounded forms without them,
//! the quick job compares its runs with them by key, and RULES_V2 6.1 / 6.2's extra seeds are
//! in the full plans.

use granular_drift::study::claims::harness::SweepConfig;
use granular_drift::study::claims::run::{record, RunRecord, RECORDS_FILE};
use granular_drift::study::claims::sliding::{
    random_stick_seeds, SceneChoice, FULL_RANDOM_STICK_SEEDS,
};
use granular_drift::study::verdicts_v2::{same_runs, write_all, Inputs};
use granular_drift::verdict::Verdict;
use std::path::{Path, PathBuf};

fn report() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("report")
}

/// A temporary report root holding copies of `files` of `claim`'s committed report directory.
fn committed_copy(tag: &str, claim: &str, files: &[&str]) -> PathBuf {
    let root = std::env::temp_dir().join(format!("gd-records-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(root.join(claim)).unwrap();
    for f in files {
        std::fs::copy(report().join(claim).join(f), root.join(claim).join(f)).unwrap();
    }
    root
}

/// The v2 check `name` of `claim` decided under `root`: verdict, reason, source.
fn check(root: &Path, claim: &str, name: &str) -> (Option<Verdict>, Option<String>, String) {
    let claims = write_all(root).expect("v2");
    let c = claims.iter().find(|c| c.claim == claim).expect(claim);
    let k = c.checks.iter().find(|k| k.name == name).expect(name);
    (k.verdict(), k.reason.clone(), k.source.clone())
}

#[test]
fn the_ordered_claims_commit_the_records_of_their_runs() {
    for claim in ["claim_mirror", "claim_symmetry"] {
        let inp = Inputs::read(&report(), claim).unwrap().expect(claim);
        let recs = inp.records.as_ref().unwrap_or_else(|| {
            panic!("{claim}: runs_v2.jsonl missing or not the runs of runs.csv")
        });
        assert!(recs.len() >= inp.runs.len(), "{claim}");
        // every ordered run carries its structure summary, every plate run its plate figures
        for r in recs {
            assert!(r.structure.is_some(), "{claim} {}: no structure", r.key);
            if r.gamma == granular_drift::study::claims::run::PLATE_GAMMA {
                let p = r.plate.as_ref().expect("a plate run's figures");
                assert!(p.x_cell.is_some() && !p.bottom.is_empty(), "{}", r.key);
            }
        }
    }
}

/// Every committed records file of report/ together stays under section 8's budget (5 MB).
#[test]
fn the_committed_records_stay_under_the_budget() {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            // the quick default's output is ignored by git
            if p.is_dir() && !p.ends_with("quick") {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "jsonl") {
                // every records file: the claims' runs_v2.jsonl and claim_robustness's
                // v2/<variant>.jsonl
                out.push(p);
            }
        }
    }
    let mut files = Vec::new();
    walk(&report(), &mut files);
    assert!(files.len() >= 2, "{files:?}");
    let size: u64 = files
        .iter()
        .map(|f| std::fs::metadata(f).unwrap().len())
        .sum();
    assert!(
        size < 5_000_000,
        "records over section 8's budget: {size} bytes in {files:?}"
    );
}

/// With the committed records the plate profile check is computed and the floors use the
/// runs' intact times; without them (or with records of other runs) the check is pending and
/// the floors are bounded, never decided on a guess.
#[test]
fn the_records_decide_the_plate_profile_and_their_absence_leaves_it_pending() {
    let name = "plate_profile_inverted_by_z_mirror";
    let files = ["summary.json", "runs.csv", "README.md", RECORDS_FILE];
    let root = committed_copy("with", "claim_mirror", &files);
    let (_, reason, source) = check(&root, "claim_mirror", name);
    assert!(
        !reason.clone().unwrap_or_default().starts_with("pending"),
        "{reason:?}"
    );
    assert!(source.contains("runs_v2.jsonl"), "{source}");
    let (_, _, z_source) = check(&root, "claim_mirror", "z_mirror_reverses_drift");
    assert!(z_source.contains("runs_v2.jsonl"), "{z_source}");

    // records of other runs: one run's record dropped (resealed, so the file itself is valid)
    let path = root.join("claim_mirror").join(RECORDS_FILE);
    let mut recs = record::read(&path, "claim_mirror").unwrap().unwrap();
    recs.remove(0);
    record::write(&path, "claim_mirror", &recs).unwrap();
    let (v, reason, _) = check(&root, "claim_mirror", name);
    assert_eq!(v, Some(Verdict::Inconclusive));
    assert!(reason.unwrap().starts_with("pending"));
    let (_, _, z_source) = check(&root, "claim_mirror", "z_mirror_reverses_drift");
    assert!(z_source.contains("bounded"), "{z_source}");

    // an edited record is refused with the file named
    let text = std::fs::read_to_string(&path).unwrap();
    let edited = text.replacen("\"vx_mean\":", "\"vx_mean\":1e-3,\"x\":", 1);
    std::fs::write(&path, edited).unwrap();
    let err = write_all(&root).unwrap_err().to_string();
    assert!(err.contains(RECORDS_FILE) && err.contains("seal"), "{err}");
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn same_runs_compares_by_key_and_ignores_the_runs_time() {
    let path = report().join("claim_mirror").join(RECORDS_FILE);
    let recs = record::read(&path, "claim_mirror").unwrap().unwrap();
    let a: Vec<RunRecord> = recs.iter().take(4).cloned().collect();
    assert_eq!(same_runs(&a, &recs), Some((4, 4)));
    let mut b = a.clone();
    b[0].wall_seconds += 1.0;
    b[1].vx_mean = f64::from_bits(b[1].vx_mean.to_bits() ^ 1);
    assert_eq!(same_runs(&b, &recs), Some((3, 4)));
    b[2].key.push('x');
    assert_eq!(same_runs(&b, &recs), Some((2, 3)));
    assert_eq!(same_runs(&b[2..3], &recs), None);
}

#[test]
fn the_full_sliding_sweep_adds_the_random_stick_seeds_and_nothing_else_does() {
    let full = SweepConfig {
        full: true,
        ..SweepConfig::default()
    };
    let plan_seeds: Vec<u64> = (1..=10).collect();
    let extra = random_stick_seeds(&full, &plan_seeds, &SceneChoice::default());
    assert_eq!(
        extra,
        (11..=FULL_RANDOM_STICK_SEEDS as u64).collect::<Vec<_>>()
    );
    assert!(
        random_stick_seeds(&SweepConfig::default(), &[1, 2, 3], &SceneChoice::default()).is_empty()
    );
    let seeds_given = SweepConfig {
        seeds: Some(10),
        ..full.clone()
    };
    assert!(random_stick_seeds(&seeds_given, &plan_seeds, &SceneChoice::default()).is_empty());
    let no_random = SceneChoice {
        skip_random: true,
        ..SceneChoice::default()
    };
    assert!(random_stick_seeds(&full, &plan_seeds, &no_random).is_empty());
}

/// `claim --full --merge` with an empty runs directory under `root`: (exit code, stderr).
fn merge_without_runs(claim_bin: &str, root: &Path) -> (Option<i32>, String) {
    merge_without_runs_with(claim_bin, &[], root)
}

/// [`merge_without_runs`] with the claim's `args` too (such as `--reading R`).
fn merge_without_runs_with(claim_bin: &str, args: &[&str], root: &Path) -> (Option<i32>, String) {
    let runs = root.join("no-runs");
    std::fs::create_dir_all(&runs).unwrap();
    let out = std::process::Command::new(claim_bin)
        .args(args)
        .args(["--full", "--merge", "--runs-dir"])
        .arg(&runs)
        .arg("--report")
        .arg(root)
        .output()
        .expect("the claim binary starts");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A claim directory under `report/` whose committed records stand in for its runs: the
/// directory, the binary, the binary's arguments besides `--full --merge`, and the tables the
/// merge writes (each compared byte for byte with the committed one).
type WithRecords = (
    &'static str,
    &'static str,
    &'static [&'static str],
    &'static [&'static str],
);

/// The claims whose committed records stand in for their runs (see [`WithRecords`]).
fn claims_with_records() -> Vec<WithRecords> {
    let mut v: Vec<WithRecords> = default_reading_claims()
        .into_iter()
        .map(|(c, b, t)| (c, b, &[][..], t))
        .collect();
    v.push((
        "readings/plate_mirror-settle/claim_sliding",
        env!("CARGO_BIN_EXE_claim_sliding"),
        &["--reading", "plate_mirror-settle"],
        &["runs.csv"],
    ));
    v.push((
        "geometries/slope10/claim_cylinder",
        env!("CARGO_BIN_EXE_claim_cylinder"),
        &["--geometry", "slope10"],
        &["runs.csv"],
    ));
    v
}

/// The claims of the default reading and geometry with committed records: directory, binary,
/// tables.
fn default_reading_claims() -> Vec<(&'static str, &'static str, &'static [&'static str])> {
    vec![
        (
            "claim_mirror",
            env!("CARGO_BIN_EXE_claim_mirror"),
            &["runs.csv", "points.csv", "bottom_grains.csv"],
        ),
        (
            "claim_symmetry",
            env!("CARGO_BIN_EXE_claim_symmetry"),
            &["runs.csv", "points.csv", "bottom_grains.csv"],
        ),
        (
            "claim_fluidization",
            env!("CARGO_BIN_EXE_claim_fluidization"),
            &["runs.csv", "points.csv", "grains.csv", "bottom_grains.csv"],
        ),
        (
            "claim_contacts",
            env!("CARGO_BIN_EXE_claim_contacts"),
            &["runs.csv"],
        ),
        (
            "claim_rotations",
            env!("CARGO_BIN_EXE_claim_rotations"),
            &["runs.csv"],
        ),
        (
            "claim_sliding",
            env!("CARGO_BIN_EXE_claim_sliding"),
            &["runs.csv"],
        ),
        (
            "claim_cylinder",
            env!("CARGO_BIN_EXE_claim_cylinder"),
            &["runs.csv"],
        ),
        (
            "claim_cubic",
            env!("CARGO_BIN_EXE_claim_cubic"),
            &["runs.csv"],
        ),
    ]
}

/// RULES_V2 section 8's test: with the runs directory gone (a fresh checkout), `--merge`
/// re-decides each claim from its committed records and writes the committed summary (all but
/// the merge's own wall time), tables and records again, byte for byte.
#[test]
fn a_merge_without_runs_re_decides_from_the_committed_records() {
    for (claim, bin, args, tables) in claims_with_records() {
        // the committed directory as a fresh checkout has it (the figures that need the
        // runs' time series are kept from it), without the tables the merge must rewrite
        let root = committed_copy(&format!("merge-{}", claim.replace('/', "_")), claim, &[]);
        for e in std::fs::read_dir(report().join(claim)).unwrap() {
            let e = e.unwrap();
            if e.file_type().unwrap().is_file() && !tables.iter().any(|t| e.file_name() == *t) {
                std::fs::copy(e.path(), root.join(claim).join(e.file_name())).unwrap();
            }
        }
        // a claim that shares another's records reads them from that claim's file
        let shared = claim.rsplit_once('/').map_or(claim, |(_, c)| c).to_string();
        if let Some(other) = record::shared_with(&shared) {
            let dir = Path::new(claim)
                .parent()
                .unwrap_or(Path::new(""))
                .join(other);
            std::fs::create_dir_all(root.join(&dir)).unwrap();
            std::fs::copy(
                report().join(&dir).join(RECORDS_FILE),
                root.join(&dir).join(RECORDS_FILE),
            )
            .unwrap();
        }
        let (code, err) = merge_without_runs_with(bin, args, &root);
        assert_eq!(code, Some(0), "{claim}: {err}");
        assert!(
            err.contains("re-decided from the committed records"),
            "{claim}: {err}"
        );
        let strip = |t: &str| {
            let mut v: serde_json::Value = serde_json::from_str(t).unwrap();
            v.as_object_mut().unwrap().remove("wall_seconds");
            v
        };
        let read = |dir: &Path, f: &str| {
            std::fs::read_to_string(dir.join(claim).join(f))
                .unwrap_or_else(|e| panic!("{claim}/{f}: {e}"))
        };
        assert_eq!(
            strip(&read(&report(), "summary.json")),
            strip(&read(&root, "summary.json")),
            "{claim}: summary.json differs"
        );
        for f in tables.iter().copied() {
            assert!(
                read(&report(), f) == read(&root, f),
                "{claim}: {f} differs from the committed one"
            );
        }
        // the records: written again byte for byte, or (a claim whose records another's file
        // holds) not written, as committed
        let records = |dir: &Path| std::fs::read(dir.join(claim).join(RECORDS_FILE)).ok();
        assert!(
            records(&report()) == records(&root),
            "{claim}: {RECORDS_FILE} differs from the committed one (or exists on one side only)"
        );
        let _ = std::fs::remove_dir_all(&root);
    }
}

/// A records file that lacks one run cannot stand in for the runs: the merge fails naming the
/// missing run (it never decides on a subset).
#[test]
fn a_merge_without_runs_and_with_a_record_missing_fails() {
    let claim = "claim_symmetry";
    let root = committed_copy("merge-short", claim, &["summary.json"]);
    // claim_symmetry's committed records are claim_mirror's file (record::SHARED_RECORDS)
    let recs = record::read_claim(&report(), claim)
        .unwrap()
        .expect("committed records");
    let dropped = recs[7].key.clone();
    let short: Vec<RunRecord> = recs.into_iter().filter(|r| r.key != dropped).collect();
    record::write(&root.join(claim).join(RECORDS_FILE), claim, &short).unwrap();
    let (code, err) = merge_without_runs(env!("CARGO_BIN_EXE_claim_symmetry"), &root);
    assert_ne!(code, Some(0), "{err}");
    assert!(
        err.contains("have no result yet") && err.contains(&dropped[..12]),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&root);
}
