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
