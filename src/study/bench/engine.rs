//! `bench_engine`: engine throughput on the paper's scenes, single thread.
//!
//! For quasi2d_random (2 s after settling) and cubic3d (0.2 s after settling) it runs five
//! times each, interleaved across the variants: the scene as given with its observables
//! sampled, the same with no observables, and the same with friction switched off (mu = 0
//! everywhere, which dispatches to the frictionless kernels). The report
//! (`report/bench/engine.json`) holds the median steps/s and particle-steps/s of each variant,
//! the engine's memory per grain and the process's peak resident memory. Each measurement runs
//! in a child process so the peak memory is the scene's own; settling is not timed.

use super::{check_figure, logical_cpus, peak_rss_bytes, scene_path, single_thread, spawn_child};
use crate::build::build;
use crate::observe::TimeSeries;
use crate::scene::Scene;
use crate::study::error::StudyError;
use crate::util::stats::median;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

/// The variants, in the order they run.
pub const VARIANTS: [&str; 3] = ["observables", "no_observables", "frictionless"];

/// The scenes: name, simulated seconds at scale 1, target particle-steps/s.
pub const PLAN: [(&str, f64, f64); 2] = [("quasi2d_random", 2.0, 2.0e7), ("cubic3d", 0.2, 2.5e7)];

/// One measurement (a child process's output).
#[derive(Serialize, Deserialize, Clone, Debug)]
pub struct One {
    /// Scene name.
    pub scene: String,
    /// Variant (one of [`VARIANTS`]).
    pub variant: String,
    /// Grains.
    pub grains: usize,
    /// Steps timed.
    pub steps: u64,
    /// Wall time of the timed steps, s.
    pub wall_seconds: f64,
    /// Steps per second.
    pub steps_per_second: f64,
    /// Grains times steps per second.
    pub particle_steps_per_second: f64,
    /// The engine's memory per grain, bytes.
    pub engine_bytes_per_grain: f64,
    /// The child process's peak resident memory, bytes.
    pub peak_rss_bytes: u64,
    /// Mean number of pairs in the neighbour list.
    pub mean_pairs: f64,
}

/// The runs of one variant and their medians.
#[derive(Serialize, Debug)]
pub struct Variant {
    /// Variant name.
    pub variant: String,
    /// Every run.
    pub runs: Vec<One>,
    /// Median steps per second.
    pub median_steps_per_second: f64,
    /// Median particle-steps per second.
    pub median_particle_steps_per_second: f64,
}

/// One scene's benchmark.
#[derive(Serialize, Debug)]
pub struct SceneBench {
    /// Scene name.
    pub scene: String,
    /// Grains.
    pub grains: usize,
    /// Simulated seconds per run.
    pub simulated_seconds: f64,
    /// The variants.
    pub variants: Vec<Variant>,
    /// Target of the `observables` variant, particle-steps/s.
    pub target_particle_steps_per_second: f64,
    /// Whether the `observables` variant's median meets the target.
    pub meets_target: bool,
    /// The engine's memory per grain, bytes.
    pub engine_bytes_per_grain: f64,
    /// Largest peak resident memory of the `observables` runs, bytes.
    pub peak_rss_bytes: u64,
}

/// `report/bench/engine.json`.
#[derive(Serialize, Debug)]
pub struct Report {
    /// What was measured.
    pub what: String,
    /// Threads of the engine.
    pub threads: usize,
    /// The machine.
    pub machine: String,
    /// One entry per scene.
    pub scenes: Vec<SceneBench>,
}

/// The child's measurement `scene,variant,seconds[,threads]`: build the scene (poured and
/// settled with its own laws on the same threads, untimed), then time `seconds` of simulated
/// time on `threads` threads (1 when not given).
pub fn child(spec: &str) -> Result<One, StudyError> {
    let parts: Vec<&str> = spec.split(',').collect();
    let bad = |m: String| StudyError::invalid(format!("--child `{spec}`"), m);
    let (name, variant, secs, threads) = match parts[..] {
        [name, variant, secs] => (name, variant, secs, "1"),
        [name, variant, secs, threads] => (name, variant, secs, threads),
        _ => return Err(bad("expected scene,variant,seconds[,threads]".into())),
    };
    let secs: f64 = secs
        .parse()
        .ok()
        .filter(|s: &f64| s.is_finite() && *s > 0.0)
        .ok_or_else(|| bad(format!("seconds `{secs}` must be a finite number > 0")))?;
    let threads: usize = threads
        .parse()
        .ok()
        .filter(|t| (1..=crate::engine::MAX_THREADS).contains(t))
        .ok_or_else(|| {
            bad(format!(
                "threads `{threads}` must be a whole number in 1..={}",
                crate::engine::MAX_THREADS
            ))
        })?;
    let path = scene_path(name);
    let mut scene = Scene::from_file(&path)?;
    let file = path.display().to_string();
    let opts = crate::build::BuildOptions {
        threads,
        ..single_thread()
    };
    // the packing is always poured and settled with the scene's own laws
    let mut sim = build(&scene, &file, &opts)?;
    if variant == "frictionless" {
        // then friction is switched off for the timed run: mu = 0 dispatches to the
        // frictionless kernels (no tangential force, history, torque or rotation)
        for c in scene.contacts.values_mut() {
            c.mu = 0.0;
        }
        let valid = scene.validate(&file)?;
        let cfg = crate::build::sim_config(&valid, &sim.state, &opts);
        sim = crate::engine::Simulation::new(sim.state.clone(), cfg)?;
    }
    let steps = (secs / scene.run.dt).round() as u64;
    let sample = scene
        .output
        .sample_interval
        .and_then(|v| crate::scene::steps_in(v, scene.run.dt))
        .unwrap_or(100);
    let observe = variant != "no_observables";
    let mut ts = TimeSeries::new(&scene.output.observables);
    let mut sink = 0usize;
    let mut pairs_sum = 0.0f64;
    let mut pairs_n = 0.0f64;
    let t0 = Instant::now();
    let mut done = 0;
    while done < steps {
        let k = sample.min(steps - done);
        sim.run(k)?;
        done += k;
        pairs_sum += sim.nl.pairs.len() as f64;
        pairs_n += 1.0;
        if observe {
            sink += ts.row(&sim).len();
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    std::hint::black_box(sink);
    let n = sim.state.len();
    Ok(One {
        scene: name.into(),
        variant: variant.into(),
        grains: n,
        steps,
        wall_seconds: wall,
        steps_per_second: steps as f64 / wall,
        particle_steps_per_second: (steps as f64 * n as f64) / wall,
        engine_bytes_per_grain: sim.bytes() as f64 / n as f64,
        peak_rss_bytes: peak_rss_bytes(),
        mean_pairs: pairs_sum / pairs_n.max(1.0),
    })
}

/// Run `runs` interleaved measurements of every variant of every scene of [`PLAN`] (durations
/// times `scale`), each in a child process `exe --child ...`; progress on stderr. Refuses
/// `runs = 0` and a `scale` that is not a finite number in [`super::SCALE_RANGE`], and any
/// median that is not a finite number > 0.
pub fn run(exe: &Path, runs: usize, scale: f64) -> Result<Report, StudyError> {
    if runs == 0 {
        return Err(StudyError::invalid("--runs 0", "must be in 1..=100"));
    }
    let (lo, hi) = super::SCALE_RANGE;
    if !(scale.is_finite() && (lo..=hi).contains(&scale)) {
        return Err(StudyError::invalid(
            format!("--scale {scale}"),
            format!("must be a finite number in {lo}..={hi}"),
        ));
    }
    let mut scenes = Vec::new();
    for (name, secs, target) in PLAN {
        let secs = secs * scale;
        let mut vs = Vec::new();
        // runs interleaved across variants (A B C A B C ...) so that a drift of the machine's
        // speed affects every variant alike
        let mut all: Vec<Vec<One>> = vec![Vec::new(); VARIANTS.len()];
        for r in 0..runs {
            for (vi, v) in VARIANTS.iter().enumerate() {
                eprintln!("{name} / {v}: run {} of {runs}", r + 1);
                let (one, _) = spawn_child::<One>(exe, &format!("{name},{v},{secs}"))?;
                all[vi].push(one);
            }
        }
        for (&v, runs) in VARIANTS.iter().zip(all) {
            let sps: Vec<f64> = runs.iter().map(|r| r.steps_per_second).collect();
            let psps: Vec<f64> = runs.iter().map(|r| r.particle_steps_per_second).collect();
            let what = |m: &str| format!("{name} / {v}: median {m} of {} runs", runs.len());
            vs.push(Variant {
                variant: v.into(),
                median_steps_per_second: check_figure(&what("steps/s"), median(&sps))?,
                median_particle_steps_per_second: check_figure(
                    &what("particle-steps/s"),
                    median(&psps),
                )?,
                runs,
            });
        }
        let first = &vs[0];
        let grains = first.runs.first().map_or(0, |r| r.grains);
        let bpg = first.runs.first().map_or(0.0, |r| r.engine_bytes_per_grain);
        let rss = first
            .runs
            .iter()
            .map(|r| r.peak_rss_bytes)
            .max()
            .unwrap_or(0);
        let best = first.median_particle_steps_per_second;
        scenes.push(SceneBench {
            scene: name.into(),
            grains,
            simulated_seconds: secs,
            target_particle_steps_per_second: target,
            meets_target: best >= target,
            engine_bytes_per_grain: bpg,
            peak_rss_bytes: rss,
            variants: vs,
        });
    }
    Ok(Report {
        what: "single-thread engine throughput after settling; the `observables` variant samples the scene's time-series columns at its sample interval, `no_observables` samples nothing, `frictionless` sets mu = 0 in every contact law".into(),
        threads: 1,
        machine: format!("{} logical CPUs", logical_cpus()),
        scenes,
    })
}

impl Report {
    /// The console summary: per scene and variant the medians, then per scene the target and
    /// the memory.
    pub fn lines(&self) -> Vec<String> {
        let mut out = Vec::new();
        for s in &self.scenes {
            let name = &s.scene;
            for v in &s.variants {
                out.push(format!(
                    "{name:16} {:15} median {:10.0} steps/s  {:.3e} particle-steps/s",
                    v.variant, v.median_steps_per_second, v.median_particle_steps_per_second
                ));
            }
            let best = s.variants[0].median_particle_steps_per_second;
            out.push(format!(
                "{name}: {:.3e} particle-steps/s against the target {:.1e} ({}); engine memory {:.0} B/grain, process peak {:.1} MB",
                best,
                s.target_particle_steps_per_second,
                if s.meets_target { "met" } else { "NOT met" },
                s.engine_bytes_per_grain,
                s.peak_rss_bytes as f64 / 1e6
            ));
        }
        out
    }

    /// Write the report as pretty JSON to `out`, atomically.
    pub fn write(&self, out: &Path) -> Result<(), StudyError> {
        let json = serde_json::to_string_pretty(self).map_err(|source| {
            StudyError::Fs(crate::util::fs::FsError::Json {
                path: out.to_path_buf(),
                source,
            })
        })?;
        crate::util::fs::write_atomic(out, json.as_bytes())?;
        Ok(())
    }
}
