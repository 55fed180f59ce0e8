//! The sweep harness: shards partition the members, an interrupted sweep reuses finished
//! members, merge collects every shard in member order and names what is missing, and results
//! do not depend on the thread count.

mod common;

use common::TempDir;
use granular_drift::study::sweep::{merge, run_members, Member, Shard, SweepOptions};
use std::sync::atomic::{AtomicUsize, Ordering};

static RUNS: AtomicUsize = AtomicUsize::new(0);

struct Sq {
    k: u64,
    fail: bool,
}

impl Member for Sq {
    type Output = (u64, f64);
    fn key(&self) -> String {
        format!("m{:03}", self.k)
    }
    fn run(&self) -> Result<(u64, f64), String> {
        RUNS.fetch_add(1, Ordering::SeqCst);
        if self.fail {
            return Err("interrupted".into());
        }
        // a small deterministic computation
        let mut x = self.k as f64;
        for _ in 0..1000 {
            x = (x * 1.000001).sin() + self.k as f64;
        }
        Ok((self.k * self.k, x))
    }
}

fn dir(name: &str) -> TempDir {
    TempDir::new(&format!("sweep-{name}"))
}

fn members(n: u64, fail_from: u64) -> Vec<Sq> {
    (0..n)
        .map(|k| Sq {
            k,
            fail: k >= fail_from,
        })
        .collect()
}

#[test]
fn shard_parsing() {
    assert_eq!(
        Shard::parse("1/4").expect("1/4"),
        Shard { index: 1, count: 4 }
    );
    for bad in ["4/4", "1", "a/b", "0/0", "-1/3"] {
        let e = Shard::parse(bad).expect_err(bad).to_string();
        assert!(e.contains(bad) && e.contains("0 <= k < n"), "{e}");
    }
}

#[test]
fn shards_partition_resume_and_merge() {
    let d = dir("shards");
    let ms = members(23, u64::MAX);
    // merge before anything ran names the missing members
    let e = merge(&ms, &d).expect_err("nothing ran yet").to_string();
    assert!(e.contains("23 of 23") && e.contains("m000"), "{e}");
    let mut seen = Vec::new();
    for k in 0..3 {
        let opts = SweepOptions {
            dir: d.to_path_buf(),
            shard: Shard { index: k, count: 3 },
            threads: 2,
            progress: false,
        };
        let (out, stats) = run_members(&ms, &opts).expect("shard");
        assert_eq!(stats.ran, out.len());
        seen.extend(out.iter().map(|o| o.0));
    }
    seen.sort();
    assert_eq!(
        seen,
        (0..23).collect::<Vec<_>>(),
        "the shards cover every member once"
    );
    let all = merge(&ms, &d).expect("merge");
    assert_eq!(all.len(), 23);
    assert!(all
        .iter()
        .enumerate()
        .all(|(i, o)| o.0 == i && o.2 .0 == (i * i) as u64));
    // running again reuses everything
    let opts = SweepOptions {
        dir: d.to_path_buf(),
        shard: Shard::ALL,
        threads: 1,
        progress: false,
    };
    let (_, stats) = run_members(&ms, &opts).expect("again");
    assert_eq!((stats.ran, stats.reused), (0, 23));
}

#[test]
fn interrupted_sweep_resumes_without_redoing_finished_members() {
    let d = dir("resume");
    let opts = SweepOptions {
        dir: d.to_path_buf(),
        shard: Shard::ALL,
        threads: 1,
        progress: false,
    };
    // members 10.. fail: the sweep stops with an error naming the member
    let e = run_members(&members(16, 10), &opts)
        .expect_err("must fail")
        .to_string();
    assert!(e.contains("m010") && e.contains("interrupted"), "{e}");
    let before = RUNS.load(Ordering::SeqCst);
    let (out, stats) = run_members(&members(16, u64::MAX), &opts).expect("resume");
    assert_eq!(stats.reused, 10);
    assert_eq!(stats.ran, 6);
    assert!(RUNS.load(Ordering::SeqCst) - before >= 6);
    assert_eq!(out.len(), 16);
}

#[test]
fn results_do_not_depend_on_threads() {
    let (t1, t2) = (dir("t1"), dir("t2"));
    let a = run_members(
        &members(12, u64::MAX),
        &SweepOptions {
            dir: t1.to_path_buf(),
            shard: Shard::ALL,
            threads: 1,
            progress: false,
        },
    )
    .expect("1 thread")
    .0;
    let b = run_members(
        &members(12, u64::MAX),
        &SweepOptions {
            dir: t2.to_path_buf(),
            shard: Shard::ALL,
            threads: 2,
            progress: false,
        },
    )
    .expect("2 threads")
    .0;
    let bits = |v: &Vec<(usize, String, (u64, f64))>| {
        v.iter()
            .map(|o| (o.0, o.2 .0, o.2 .1.to_bits()))
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&a), bits(&b));
}

#[test]
fn duplicate_or_unsafe_keys_are_refused() {
    struct K(&'static str);
    impl Member for K {
        type Output = u8;
        fn key(&self) -> String {
            self.0.into()
        }
        fn run(&self) -> Result<u8, String> {
            Ok(0)
        }
    }
    let keys = dir("keys");
    let opts = SweepOptions {
        dir: keys.to_path_buf(),
        shard: Shard::ALL,
        threads: 1,
        progress: false,
    };
    let e = run_members(&[K("a"), K("a")], &opts)
        .expect_err("duplicate")
        .to_string();
    assert!(e.contains("share the key `a`"), "{e}");
    let e = run_members(&[K("../x")], &opts)
        .expect_err("unsafe")
        .to_string();
    assert!(e.contains("`../x`"), "{e}");
}

/// A member that takes a little while and logs every run to `log` (one line per run, appended,
/// so that threads and processes sharing the directory can be counted).
struct Logged {
    k: u64,
    log: std::path::PathBuf,
}

impl Member for Logged {
    type Output = (u64, f64);
    fn key(&self) -> String {
        format!("c{:03}", self.k)
    }
    fn run(&self) -> Result<(u64, f64), String> {
        use std::io::Write;
        std::thread::sleep(std::time::Duration::from_millis(15));
        let mut f = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&self.log)
            .map_err(|e| e.to_string())?;
        // one write per line: O_APPEND keeps whole writes of concurrent writers apart
        f.write_all(format!("{}\n", self.key()).as_bytes())
            .map_err(|e| e.to_string())?;
        let mut x = self.k as f64;
        for _ in 0..1000 {
            x = (x * 1.000001).sin() + self.k as f64;
        }
        Ok((self.k * 3, x))
    }
}

fn logged(n: u64, log: &std::path::Path) -> Vec<Logged> {
    (0..n)
        .map(|k| Logged {
            k,
            log: log.to_path_buf(),
        })
        .collect()
}

fn bits(v: &[(usize, String, (u64, f64))]) -> Vec<(usize, String, u64, u64)> {
    v.iter()
        .map(|o| (o.0, o.1.clone(), o.2 .0, o.2 .1.to_bits()))
        .collect()
}

fn run_counts(log: &std::path::Path) -> std::collections::BTreeMap<String, usize> {
    let mut m = std::collections::BTreeMap::new();
    for l in std::fs::read_to_string(log).unwrap_or_default().lines() {
        *m.entry(l.to_string()).or_insert(0) += 1;
    }
    m
}

const N_SHARED: u64 = 24;

/// The reference: one sweep alone in its own directory.
fn single_sweep() -> Vec<(usize, String, u64, u64)> {
    let d = dir("single");
    let log = d.join("runs.log");
    let (out, stats) = run_members(
        &logged(N_SHARED, &log),
        &SweepOptions {
            dir: d.join("runs"),
            ..SweepOptions::default()
        },
    )
    .expect("single sweep");
    assert_eq!(stats.ran, N_SHARED as usize);
    bits(&out)
}

#[test]
fn concurrent_sweeps_in_threads_compute_each_member_once() {
    let reference = single_sweep();
    let d = dir("threads");
    let log = d.join("runs.log");
    let runs = d.join("runs");
    let all: Vec<_> = std::thread::scope(|s| {
        let hs: Vec<_> = (0..4)
            .map(|t| {
                let (runs, log) = (runs.clone(), log.clone());
                s.spawn(move || {
                    // different thread counts and shard-free: every sweep covers every member
                    run_members(
                        &logged(N_SHARED, &log),
                        &SweepOptions {
                            dir: runs,
                            threads: 1 + t % 3,
                            ..SweepOptions::default()
                        },
                    )
                    .expect("concurrent sweep")
                })
            })
            .collect();
        hs.into_iter().map(|h| h.join().expect("thread")).collect()
    });
    for (out, stats) in &all {
        assert_eq!(bits(out), reference, "same results as a single sweep");
        assert_eq!(stats.ran + stats.reused, N_SHARED as usize);
    }
    let ran: usize = all.iter().map(|a| a.1.ran).sum();
    assert_eq!(ran, N_SHARED as usize, "every member ran once in all");
    let counts = run_counts(&log);
    assert_eq!(counts.len(), N_SHARED as usize);
    assert!(counts.values().all(|&c| c == 1), "{counts:?}");
    // no lock is left behind
    let left: Vec<_> = std::fs::read_dir(&runs)
        .expect("runs")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| !n.ends_with(".json"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

/// Child mode of [`concurrent_sweeps_in_processes_compute_each_member_once`]: runs the shared
/// sweep in the directory named by `GD_SWEEP_CHILD_DIR` and writes its results next to it.
#[test]
fn child_sweep_process() {
    let Ok(d) = std::env::var("GD_SWEEP_CHILD_DIR") else {
        return;
    };
    let d = std::path::PathBuf::from(d);
    let (out, stats) = run_members(
        &logged(N_SHARED, &d.join("runs.log")),
        &SweepOptions {
            dir: d.join("runs"),
            threads: 2,
            ..SweepOptions::default()
        },
    )
    .expect("child sweep");
    let text = format!("{:?}\n{}\n", bits(&out), stats.ran);
    std::fs::write(d.join(format!("child-{}.txt", std::process::id())), text).expect("write");
}

#[test]
fn concurrent_sweeps_in_processes_compute_each_member_once() {
    let reference = single_sweep();
    let d = dir("processes");
    let exe = std::env::current_exe().expect("test binary");
    let children: Vec<_> = (0..3)
        .map(|_| {
            std::process::Command::new(&exe)
                .args(["--exact", "child_sweep_process", "--test-threads", "1"])
                .env("GD_SWEEP_CHILD_DIR", d.to_path_buf())
                .stdout(std::process::Stdio::null())
                .spawn()
                .expect("spawn")
        })
        .collect();
    for mut c in children {
        assert!(c.wait().expect("wait").success());
    }
    let mut ran = 0;
    let mut reports = 0;
    for e in std::fs::read_dir(&*d).expect("dir").filter_map(|e| e.ok()) {
        let name = e.file_name().to_string_lossy().into_owned();
        if !name.starts_with("child-") {
            continue;
        }
        let text = std::fs::read_to_string(e.path()).expect("read");
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some(format!("{reference:?}").as_str()));
        ran += lines
            .next()
            .and_then(|l| l.parse::<usize>().ok())
            .expect("ran");
        reports += 1;
    }
    assert_eq!(reports, 3);
    assert_eq!(ran, N_SHARED as usize, "every member ran once in all");
    let counts = run_counts(&d.join("runs.log"));
    assert!(
        counts.len() == N_SHARED as usize && counts.values().all(|&c| c == 1),
        "{counts:?}"
    );
}

#[test]
fn stale_claim_is_taken_over_and_live_claim_is_waited_for() {
    use granular_drift::study::sweep::lock_path;
    use granular_drift::util::lock::{host_name, try_claim, Attempt, Holder};
    let d = dir("claims");
    let log = d.join("runs.log");
    let runs = d.join("runs");
    std::fs::create_dir_all(&runs).expect("runs");
    let ms = logged(6, &log);
    // member c001 is claimed by a process that died (kill -9): taken over
    let dead = Holder {
        pid: 999_999_999,
        host: host_name(),
        started_unix: 0,
        nonce: "dead".into(),
    };
    std::fs::write(
        lock_path(&runs, "c001").expect("path"),
        serde_json::to_string(&dead).expect("json"),
    )
    .expect("stale lock");
    // member c003 is held by a live claim, released without a result after a while: the sweep
    // waits, then computes it itself
    let held = match try_claim(&lock_path(&runs, "c003").expect("path"), |_| {}).expect("claim") {
        Attempt::Claimed(c) => c,
        Attempt::Busy(h) => panic!("busy: {h}"),
    };
    let (out, stats) = std::thread::scope(|s| {
        let h = s.spawn(|| {
            run_members(
                &ms,
                &SweepOptions {
                    dir: runs.clone(),
                    ..SweepOptions::default()
                },
            )
        });
        std::thread::sleep(std::time::Duration::from_millis(700));
        assert!(!h.is_finished(), "the sweep waits for the held member");
        drop(held);
        h.join().expect("thread").expect("sweep")
    });
    assert_eq!(out.len(), 6);
    assert_eq!((stats.ran, stats.reused), (6, 0));
    assert!(run_counts(&log).values().all(|&c| c == 1));
    // a holder killed after storing c002's result but before releasing the claim leaves the
    // lock: the next sweep reuses the result and removes the lock
    let leftover = lock_path(&runs, "c002").expect("path");
    std::fs::write(&leftover, serde_json::to_string(&dead).expect("json")).expect("lock");
    let (_, stats) = run_members(
        &ms,
        &SweepOptions {
            dir: runs.clone(),
            ..SweepOptions::default()
        },
    )
    .expect("again");
    assert_eq!((stats.ran, stats.reused), (0, 6));
    assert!(!leftover.exists(), "the leftover lock is removed");
}

#[test]
fn damaged_unsealed_and_swapped_results_are_recomputed() {
    let d = dir("damaged");
    let log = d.join("runs.log");
    let runs = d.join("runs");
    let opts = SweepOptions {
        dir: runs.clone(),
        ..SweepOptions::default()
    };
    let ms = logged(5, &log);
    let (first, _) = run_members(&ms, &opts).expect("first");
    let f = |k: &str| runs.join(format!("{k}.json"));
    // c000: a value edited; c001: the result of c002 copied over it; c002: cut short;
    // c003: an unsealed result (the format before checksums)
    let text = std::fs::read_to_string(f("c000")).expect("read");
    let edited = text.replacen("0,", "1,", 1);
    assert_ne!(edited, text);
    std::fs::write(f("c000"), edited).expect("edit");
    std::fs::copy(f("c002"), f("c001")).expect("swap");
    let t2 = std::fs::read_to_string(f("c002")).expect("read");
    std::fs::write(f("c002"), &t2[..t2.len() / 2]).expect("cut");
    std::fs::write(f("c003"), serde_json::to_string(&first[3].2).expect("json")).expect("old");
    // merge names them instead of using them
    let e = merge(&ms, &runs).expect_err("unusable").to_string();
    assert!(
        e.contains("4 of 5") && e.contains("c001 (holds the content of `c002`"),
        "{e}"
    );
    let (again, stats) = run_members(&ms, &opts).expect("again");
    assert_eq!((stats.ran, stats.reused), (4, 1));
    let why = stats.recomputed.join("\n");
    assert!(why.contains("c000: damaged: checksum mismatch"), "{why}");
    assert!(why.contains("c001: holds the content of `c002`"), "{why}");
    assert!(why.contains("c002: damaged"), "{why}");
    assert!(why.contains("c003: not a sealed file"), "{why}");
    assert_eq!(bits(&again), bits(&first));
    assert!(runs.join("c000.json.unusable").exists());
    let (_, stats) = run_members(&ms, &opts).expect("third");
    assert_eq!((stats.ran, stats.reused), (0, 5));
}
