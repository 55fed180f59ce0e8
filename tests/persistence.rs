//! Persistence you can trust (issue 16): a run's output directory is refused when it holds
//! anything (unless overwriting) and while another run writes it; resume refuses a damaged or
//! unsealed checkpoint and outputs that are cut, edited or another run's (no padding ever); the
//! step count of resume cannot overflow; and property tests mutate stored results and
//! checkpoints (truncation, bit flips, swaps) and check that every mutation is detected.

mod common;

use common::TempDir;
use granular_drift::run::{RunOptions, Runner};
use granular_drift::scene::Scene;
use granular_drift::study::sweep::{load_stored, store, Stored};
use proptest::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

const MANIFEST: &str = env!("CARGO_MANIFEST_DIR");

/// The bad-scene base (two grains, vibrating plate) for `steps` steps, sampled every 10 steps;
/// `seed` also sets the second grain's start speed (the base's grains are listed, so the seed
/// alone would not change the run).
fn scene(steps: u64, seed: u64) -> Scene {
    let text = std::fs::read_to_string(Path::new(MANIFEST).join("tests/scenes/base.toml"))
        .expect("base scene")
        .replace(
            "vel = [0.1, 0.0, 0.0]",
            &format!("vel = [{:?}, 0.0, 0.0]", 0.1 * seed as f64),
        );
    let mut s = Scene::from_toml_str(&text, "base.toml").expect("base scene");
    s.run.duration = granular_drift::scene::Duration {
        steps: Some(steps),
        seconds: None,
    };
    s.run.seed = seed;
    s
}

fn opts(dir: &Path, overwrite: bool) -> RunOptions {
    RunOptions {
        out_dir: dir.to_path_buf(),
        build: Default::default(),
        progress: false,
        overwrite,
    }
}

fn run_into(dir: &Path, steps: u64, seed: u64, overwrite: bool) -> Result<String, String> {
    let mut r = Runner::new(scene(steps, seed), "base.toml", opts(dir, overwrite))
        .map_err(|e| e.to_string())?;
    r.run()
        .map(|s| s.final_state_digest)
        .map_err(|e| e.to_string())
}

fn resume_err(ck: &Path) -> String {
    match Runner::resume(ck, Some(10), false) {
        Ok(_) => String::new(),
        Err(e) => e.to_string(),
    }
}

#[test]
fn out_dir_is_refused_when_not_empty_or_busy() {
    let d = TempDir::new("persist-out");
    let out = d.join("o");
    run_into(&out, 300, 1, false).expect("first run");
    let e = run_into(&out, 300, 1, false).expect_err("not empty");
    assert!(
        e.contains("not empty") && e.contains("checkpoint.bin") && e.contains("--overwrite"),
        "{e}"
    );
    // overwriting replaces the previous run: its checkpoint is gone before the new one builds
    let first = std::fs::read(out.join("checkpoint.bin")).expect("ck");
    run_into(&out, 200, 2, true).expect("overwrite");
    assert_ne!(
        std::fs::read(out.join("checkpoint.bin")).expect("ck"),
        first
    );
    // a directory another live run holds is refused, whatever the flags
    let busy = d.join("busy");
    let holder = Runner::new(scene(100, 1), "base.toml", opts(&busy, false)).expect("holder");
    let e = run_into(&busy, 100, 1, true).expect_err("busy");
    assert!(
        e.contains("another drift run is writing this directory"),
        "{e}"
    );
    let e = resume_err(&out.join("checkpoint.bin"));
    assert!(e.is_empty(), "an unrelated directory resumes: {e}");
    drop(holder);
    assert!(!busy.join("run.lock").exists(), "the lock is released");
}

#[test]
fn resume_refuses_outputs_that_do_not_belong_to_its_checkpoint() {
    let d = TempDir::new("persist-resume");
    let (a, b) = (d.join("a"), d.join("b"));
    run_into(&a, 300, 1, false).expect("a");
    run_into(&b, 300, 2, false).expect("b");
    let ts = a.join("timeseries.csv");
    let good = std::fs::read(&ts).expect("ts");
    // cut: refused, and nothing is padded
    std::fs::write(&ts, &good[..good.len() / 2]).expect("cut");
    let e = resume_err(&a.join("checkpoint.bin"));
    assert!(e.contains("was cut or replaced"), "{e}");
    assert_eq!(std::fs::read(&ts).expect("ts").len(), good.len() / 2);
    // another run's time series: refused
    std::fs::copy(b.join("timeseries.csv"), &ts).expect("swap");
    let e = resume_err(&a.join("checkpoint.bin"));
    assert!(
        e.contains("belongs to another run or was edited") || e.contains("cut or replaced"),
        "{e}"
    );
    // one digit edited: refused
    let mut edited = good.clone();
    let k = edited.len() - 5;
    edited[k] = if edited[k] == b'1' { b'2' } else { b'1' };
    std::fs::write(&ts, &edited).expect("edit");
    assert!(resume_err(&a.join("checkpoint.bin")).contains("belongs to another run"));
    // the original plus rows written after the checkpoint: those rows are dropped, and it resumes
    let mut longer = good.clone();
    longer.extend_from_slice(b"999,1.0,2.0,3.0\n");
    std::fs::write(&ts, &longer).expect("longer");
    let mut r = Runner::resume(&a.join("checkpoint.bin"), Some(10), false).expect("resumes");
    r.run().expect("run");
    let after = std::fs::read(&ts).expect("ts");
    assert!(after.starts_with(&good) && !after.contains(&0u8));
    assert!(!String::from_utf8_lossy(&after).contains("999,1.0"));
}

#[test]
fn resume_steps_cannot_overflow() {
    let d = TempDir::new("persist-steps");
    run_into(&d, 300, 1, false).expect("run");
    let e = resume_err(&d.join("checkpoint.bin"));
    assert!(e.is_empty(), "{e}");
    let e = match Runner::resume(&d.join("checkpoint.bin"), Some(u64::MAX), false) {
        Ok(_) => panic!("u64::MAX steps accepted"),
        Err(e) => e.to_string(),
    };
    assert!(
        e.contains("--steps") && e.contains("18446744073709551615") && e.contains("at most"),
        "{e}"
    );
}

/// A finished run's checkpoint and its directory, and a second run's checkpoint (another
/// seed), made once for the property tests.
struct Fixture {
    _dir: TempDir,
    ck: Vec<u8>,
    other: Vec<u8>,
    run_dir: std::path::PathBuf,
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let d = TempDir::new("persist-prop");
        let (a, b) = (d.join("a"), d.join("b"));
        run_into(&a, 300, 1, false).expect("a");
        run_into(&b, 300, 2, false).expect("b");
        Fixture {
            ck: std::fs::read(a.join("checkpoint.bin")).expect("ck"),
            other: std::fs::read(b.join("checkpoint.bin")).expect("ck"),
            run_dir: a,
            _dir: d,
        }
    })
}

/// Resume from `bytes` written as the checkpoint of the fixture's run: `Err` text, or empty.
fn try_checkpoint(bytes: &[u8]) -> String {
    use std::sync::Mutex;
    static LOCK: Mutex<()> = Mutex::new(());
    let _g = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let f = fixture();
    let p = f.run_dir.join("mutated.bin");
    std::fs::write(&p, bytes).expect("write");
    let ts = std::fs::read(f.run_dir.join("timeseries.csv")).expect("ts");
    let e = match Runner::resume(&p, Some(1), false) {
        Ok(_) => String::new(),
        Err(e) => e.to_string(),
    };
    // an undetected mutation must not change the fixture for the next case
    std::fs::write(f.run_dir.join("timeseries.csv"), ts).expect("restore");
    e
}

#[test]
fn pristine_and_swapped_checkpoints() {
    let f = fixture();
    assert_eq!(try_checkpoint(&f.ck), "", "the pristine checkpoint resumes");
    // another run's checkpoint in this run's directory: its outputs are not this one's
    let e = try_checkpoint(&f.other);
    assert!(e.contains("belongs to another run"), "{e}");
}

#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
struct Result3 {
    label: String,
    seed: u64,
    vx_mean: f64,
    blocks: Vec<f64>,
    note: Option<String>,
}

fn result(seed: u64) -> Result3 {
    Result3 {
        label: "bl".into(),
        seed,
        vx_mean: -1.25e-4 * seed as f64,
        blocks: (0..8)
            .map(|k| (k as f64 * 0.37 + seed as f64).sin())
            .collect(),
        note: None,
    }
}

/// The sealed stored results of members `m1` and `m2`, written once.
fn stored() -> &'static (TempDir, Vec<u8>, Vec<u8>) {
    static S: OnceLock<(TempDir, Vec<u8>, Vec<u8>)> = OnceLock::new();
    S.get_or_init(|| {
        let d = TempDir::new("persist-stored");
        store(&d.join("m1.json"), "m1", &result(1)).expect("store");
        store(&d.join("m2.json"), "m2", &result(2)).expect("store");
        let a = std::fs::read(d.join("m1.json")).expect("m1");
        let b = std::fs::read(d.join("m2.json")).expect("m2");
        (d, a, b)
    })
}

/// Load `bytes` as the stored result of `m1` (in a file of its own per call).
fn load_as_m1(bytes: &[u8], tag: &str) -> Stored<Result3> {
    let (d, _, _) = stored();
    let p = d.join(format!("case-{tag}-{}.json", std::process::id()));
    std::fs::write(&p, bytes).expect("write");
    let r = load_stored::<Result3>(&p, "m1");
    let _ = std::fs::remove_file(&p);
    r
}

#[test]
fn pristine_and_swapped_stored_results() {
    let (_, a, b) = stored();
    assert!(matches!(load_as_m1(a, "pristine"), Stored::Valid(r) if r == result(1)));
    match load_as_m1(b, "swap") {
        Stored::Unusable(why) => assert!(why.contains("`m2`"), "{why}"),
        other => panic!("a swapped result was not detected: {other:?}"),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    #[test]
    fn every_cut_of_a_checkpoint_is_refused(frac in 0.0f64..1.0) {
        let ck = &fixture().ck;
        let n = ((ck.len() as f64) * frac) as usize;
        let e = try_checkpoint(&ck[..n.min(ck.len() - 1)]);
        prop_assert!(e.contains("bad checkpoint"), "cut to {} of {}: {}", n, ck.len(), e);
    }

    #[test]
    fn every_bit_flip_of_a_checkpoint_is_refused(pos in 0usize..1 << 30, bit in 0u8..8) {
        let mut ck = fixture().ck.clone();
        let i = pos % ck.len();
        ck[i] ^= 1 << bit;
        let e = try_checkpoint(&ck);
        prop_assert!(e.contains("bad checkpoint"), "byte {} bit {}: {}", i, bit, e);
    }

    #[test]
    fn every_cut_of_a_stored_result_is_detected(frac in 0.0f64..1.0) {
        let a = &stored().1;
        let n = ((a.len() as f64) * frac) as usize;
        let r = load_as_m1(&a[..n.min(a.len() - 1)], "cut");
        prop_assert!(matches!(r, Stored::Unusable(_)), "cut to {}: {:?}", n, r);
    }

    #[test]
    fn every_bit_flip_of_a_stored_result_is_detected(pos in 0usize..1 << 30, bit in 0u8..8) {
        let mut a = stored().1.clone();
        let i = pos % a.len();
        a[i] ^= 1 << bit;
        let r = load_as_m1(&a, "flip");
        prop_assert!(matches!(r, Stored::Unusable(_)), "byte {} bit {}: {:?}", i, bit, r);
    }
}

/// The output directory is checked before the build: a pour and settle that would be stopped
/// by the (already set) cancel flag is never reached when the directory is unusable.
#[test]
fn out_dir_is_checked_before_the_build() {
    use std::sync::atomic::AtomicBool;
    use std::sync::Arc;
    let text = std::fs::read_to_string(Path::new(MANIFEST).join("tests/scenes/base.toml"))
        .expect("base scene");
    let (i, j) = (
        text.find("[particles]").expect("[particles]"),
        text.find("[output]").expect("[output]"),
    );
    let text = format!(
        "{}[particles]\nbuilder = \"poured\"\nspecies = [{{ radius = 2.0e-3, count = 20 }}]\nsettle_time = 0.05\n\n{}",
        &text[..i],
        &text[j..]
    )
    .replace("periodic = [true, false, false]", "periodic = [true, true, false]");
    let poured = Scene::from_toml_str(&text, "poured.toml").expect("poured scene");
    let cancelled = |dir: &Path| RunOptions {
        build: granular_drift::build::BuildOptions {
            cancel: Some(Arc::new(AtomicBool::new(true))),
            ..Default::default()
        },
        ..opts(dir, false)
    };
    let d = TempDir::new("persist-order");
    let full = d.join("full");
    std::fs::create_dir_all(&full).expect("dir");
    std::fs::write(full.join("notes.txt"), "keep me").expect("file");
    let e = Runner::new(poured.clone(), "poured.toml", cancelled(&full))
        .err()
        .expect("refused")
        .to_string();
    assert!(e.contains("not empty (notes.txt)"), "{e}");
    assert_eq!(
        std::fs::read_to_string(full.join("notes.txt")).expect("kept"),
        "keep me"
    );
    // overwriting removes the previous run's checkpoint before building: a new run stopped
    // before its first checkpoint leaves nothing that resume would take for it
    let old = d.join("old");
    run_into(&old, 100, 1, false).expect("old run");
    let e = Runner::new(
        poured.clone(),
        "poured.toml",
        RunOptions {
            overwrite: true,
            ..cancelled(&old)
        },
    )
    .err()
    .expect("cancelled")
    .to_string();
    assert!(e.contains("interrupted while"), "{e}");
    assert!(!old.join("checkpoint.bin").exists() && !old.join("timeseries.csv").exists());
    // the control: into an empty directory the build starts and the cancel flag stops it
    let e = Runner::new(poured, "poured.toml", cancelled(&d.join("empty")))
        .err()
        .expect("cancelled")
        .to_string();
    assert!(e.contains("interrupted while"), "{e}");
}
