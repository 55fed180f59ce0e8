//! `bench_ratchet`: steps per second of the ratchet integrators (release build, several runs,
//! median).
//!
//! Each measurement runs one trajectory of `t_total` seconds at step `dt` on one thread
//! (caption parameters, `eps = 0.5`, `A_x = 20`), repeated `repeats` times; the median wall
//! time ([`crate::util::stats::median`]) gives steps/s. The target is `>= 1e8`
//! Euler–Maruyama steps/s per thread with noise (the speed issue's second step; the first asked
//! for 5e7).

use super::params::{ModelParams, ParamError, RunParams};
use super::{run_euler, run_euler_events, run_exact, Model};
use crate::util::stats::median;
use crate::verdict::{crate_version, Verdict};
use std::time::Instant;

/// Target: Euler–Maruyama steps per second per thread (the worst case, with noise).
pub const TARGET_STEPS_PER_SECOND: f64 = 1e8;

/// The measured cases: integrator and noise intensity `D`.
pub const CASES: [(&str, f64); 5] = [
    ("euler", 0.0),
    ("euler", 1e-3),
    ("euler_events", 0.0),
    ("euler_events", 1e-3),
    ("exact", 0.0),
];

/// One integrator at one noise level.
#[derive(serde::Serialize, Debug, Clone)]
pub struct Entry {
    /// `euler`, `euler_events` or `exact`.
    pub integrator: &'static str,
    /// Noise intensity.
    pub noise_d: f64,
    /// Steps of one run (`T / dt`; for `exact` the equivalent).
    pub steps: u64,
    /// Median wall time of a run, s.
    pub median_seconds: f64,
    /// Fastest run, s.
    pub min_seconds: f64,
    /// Slowest run, s.
    pub max_seconds: f64,
    /// `steps / median_seconds`.
    pub steps_per_second: f64,
}

impl Entry {
    /// The console line.
    pub fn line(&self) -> String {
        format!(
            "{:<13} D={:<6} {:>10} steps  median {:.4} s  -> {:.3e} steps/s{}",
            self.integrator,
            self.noise_d,
            self.steps,
            self.median_seconds,
            self.steps_per_second,
            if self.integrator == "exact" {
                "  (exact: 'steps' = T/dt equivalent; brackets switches on a 0.025 s grid)"
            } else {
                ""
            }
        )
    }
}

/// The benchmark's result.
#[derive(Debug, Clone)]
pub struct Report {
    /// One entry per case of [`CASES`].
    pub entries: Vec<Entry>,
    /// The slowest Euler–Maruyama case, steps/s.
    pub euler_worst: f64,
    /// Whether it meets [`TARGET_STEPS_PER_SECOND`].
    pub verdict: Verdict,
    /// `report/bench/ratchet.json`.
    pub json: serde_json::Value,
}

/// Measure every case of [`CASES`]: `repeats` runs of `t_total` seconds at step `dt`.
pub fn run(t_total: f64, dt: f64, repeats: usize) -> Result<Report, ParamError> {
    let run = RunParams {
        t_total,
        t_transient: 0.0,
        dt,
        sample_dt: 0.025,
        ..RunParams::default()
    };
    run.validate("command line", ModelParams::default().f)?;
    let steps = (t_total / dt).round() as u64;
    let mut entries = Vec::new();
    let mut sink = 0.0;
    for (name, d) in CASES {
        let model = Model::new(ModelParams {
            epsilon: 0.5,
            a_x: 20.0,
            noise_d: d,
            ..ModelParams::default()
        });
        let mut times = Vec::new();
        for r in 0..repeats.max(1) {
            let t = Instant::now();
            let out = match name {
                "euler" => run_euler(&model, &run, r as u64),
                "euler_events" => run_euler_events(&model, &run, r as u64),
                _ => run_exact(&model, &run),
            };
            times.push(t.elapsed().as_secs_f64());
            sink += out.xu[out.xu.len() - 1];
        }
        let med = median(&times);
        entries.push(Entry {
            integrator: name,
            noise_d: d,
            steps,
            median_seconds: med,
            min_seconds: times.iter().cloned().fold(f64::INFINITY, f64::min),
            max_seconds: times.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
            steps_per_second: steps as f64 / med,
        });
    }
    let euler_worst = entries
        .iter()
        .filter(|e| e.integrator == "euler")
        .map(|e| e.steps_per_second)
        .fold(f64::INFINITY, f64::min);
    let verdict = if euler_worst >= TARGET_STEPS_PER_SECOND {
        Verdict::Reproduced
    } else {
        Verdict::NotReproduced
    };
    let json = serde_json::json!({
        "benchmark": "ratchet integrators, one thread",
        "parameters": {"epsilon": 0.5, "a_x": 20.0, "t_total": t_total, "dt": dt,
                        "repeats": repeats, "statistic": "median wall time"},
        "target_euler_steps_per_second": TARGET_STEPS_PER_SECOND,
        "euler_worst_steps_per_second": euler_worst,
        "target_met": verdict == Verdict::Reproduced,
        "entries": entries,
        "version": crate_version(),
        "checksum_ignore": sink,
    });
    Ok(Report {
        entries,
        euler_worst,
        verdict,
        json,
    })
}
