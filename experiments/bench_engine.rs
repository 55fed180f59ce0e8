//! `bench_engine`: engine throughput on the paper's scenes, single thread.
//!
//! For quasi2d_random (2 s after settling) and cubic3d (0.2 s after settling) it runs five
//! times each, interleaved across the variants: the scene as given with its observables
//! sampled, the same with no observables, and the same with friction switched off (mu = 0
//! everywhere, which dispatches to the frictionless kernels). It writes
//! `report/bench/engine.json` with the median steps/s and particle-steps/s of each variant, the
//! engine's memory per grain and the process's peak resident memory. Each measurement runs in a
//! child process so the peak memory is the scene's own; settling is not timed.

use clap::Parser;
use granular_drift::build::{build, BuildOptions};
use granular_drift::observe::TimeSeries;
use granular_drift::run::write_atomic;
use granular_drift::scene::Scene;
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "bench_engine",
    about = "Engine throughput (particle-steps/s) on quasi2d_random and cubic3d, single thread, median of 5 interleaved runs per variant; writes report/bench/engine.json"
)]
struct Cli {
    /// Runs per variant (median reported).
    #[arg(long, default_value_t = 5)]
    runs: usize,
    /// Scale the simulated durations (1.0 = 2 s quasi2d, 0.2 s cubic3d).
    #[arg(long, default_value_t = 1.0)]
    scale: f64,
    /// Output JSON.
    #[arg(long, default_value = "report/bench/engine.json")]
    out: PathBuf,
    /// Internal: run one measurement `scene,variant,seconds` and print JSON.
    #[arg(long, hide = true)]
    child: Option<String>,
}

#[derive(Serialize, serde::Deserialize, Clone, Debug)]
struct One {
    scene: String,
    variant: String,
    grains: usize,
    steps: u64,
    wall_seconds: f64,
    steps_per_second: f64,
    particle_steps_per_second: f64,
    engine_bytes_per_grain: f64,
    peak_rss_bytes: u64,
    mean_pairs: f64,
}

#[derive(Serialize)]
struct Variant {
    variant: String,
    runs: Vec<One>,
    median_steps_per_second: f64,
    median_particle_steps_per_second: f64,
}

#[derive(Serialize)]
struct SceneBench {
    scene: String,
    grains: usize,
    simulated_seconds: f64,
    variants: Vec<Variant>,
    target_particle_steps_per_second: f64,
    meets_target: bool,
    engine_bytes_per_grain: f64,
    peak_rss_bytes: u64,
}

#[derive(Serialize)]
struct Report {
    what: String,
    threads: usize,
    machine: String,
    scenes: Vec<SceneBench>,
}

fn peak_rss() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| {
                l.split_whitespace()
                    .nth(1)
                    .and_then(|v| v.parse::<u64>().ok())
            })
        })
        .map_or(0, |kb| kb * 1024)
}

fn scene_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("experiments/scenes/{name}.toml"))
}

fn child(spec: &str) -> Result<One, String> {
    let parts: Vec<&str> = spec.split(',').collect();
    let [name, variant, secs] = parts[..] else {
        return Err(format!("bad --child `{spec}`"));
    };
    let secs: f64 = secs.parse().map_err(|_| format!("bad seconds `{secs}`"))?;
    let path = scene_path(name);
    let mut scene = Scene::from_file(&path).map_err(|e| e.to_string())?;
    let file = path.display().to_string();
    let opts = BuildOptions {
        threads: 1,
        ..BuildOptions::default()
    };
    // the packing is always poured and settled with the scene's own laws
    let mut sim = build(&scene, &file, &opts).map_err(|e| e.to_string())?;
    if variant == "frictionless" {
        // then friction is switched off for the timed run: mu = 0 dispatches to the
        // frictionless kernels (no tangential force, history, torque or rotation)
        for c in scene.contacts.values_mut() {
            c.mu = 0.0;
        }
        let valid = scene.validate(&file).map_err(|e| e.to_string())?;
        let cfg = granular_drift::build::sim_config(&valid, &sim.state, &opts);
        sim = granular_drift::engine::Simulation::new(sim.state.clone(), cfg)
            .map_err(|e| e.to_string())?;
    }
    let steps = (secs / scene.run.dt).round() as u64;
    let sample = scene
        .output
        .sample_interval
        .and_then(|v| granular_drift::scene::steps_in(v, scene.run.dt))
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
        sim.run(k).map_err(|e| e.to_string())?;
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
        peak_rss_bytes: peak_rss(),
        mean_pairs: pairs_sum / pairs_n.max(1.0),
    })
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    if let Some(spec) = &cli.child {
        return match child(spec) {
            Ok(one) => {
                println!("{}", serde_json::to_string(&one).unwrap_or_default());
                std::process::ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {e}");
                std::process::ExitCode::FAILURE
            }
        };
    }
    let exe = match std::env::current_exe() {
        Ok(e) => e,
        Err(e) => {
            eprintln!("error: cannot find own executable: {e}");
            return std::process::ExitCode::FAILURE;
        }
    };
    let plan = [
        ("quasi2d_random", 2.0 * cli.scale, 2.0e7),
        ("cubic3d", 0.2 * cli.scale, 2.5e7),
    ];
    let variants = ["observables", "no_observables", "frictionless"];
    let mut scenes = Vec::new();
    for (name, secs, target) in plan {
        let mut vs = Vec::new();
        // runs interleaved across variants (A B C A B C ...) so that a drift of the machine's
        // speed affects every variant alike
        let mut all: Vec<Vec<One>> = vec![Vec::new(); variants.len()];
        for r in 0..cli.runs {
            for (vi, v) in variants.iter().enumerate() {
                eprintln!("{name} / {v}: run {} of {}", r + 1, cli.runs);
                let out = std::process::Command::new(&exe)
                    .arg("--child")
                    .arg(format!("{name},{v},{secs}"))
                    .output();
                match out {
                    Ok(o) if o.status.success() => match serde_json::from_slice::<One>(&o.stdout) {
                        Ok(one) => all[vi].push(one),
                        Err(e) => eprintln!("error: bad child output: {e}"),
                    },
                    Ok(o) => {
                        eprintln!(
                            "error: child failed: {}",
                            String::from_utf8_lossy(&o.stderr)
                        );
                        return std::process::ExitCode::FAILURE;
                    }
                    Err(e) => {
                        eprintln!("error: cannot start child: {e}");
                        return std::process::ExitCode::FAILURE;
                    }
                }
            }
        }
        for (&v, runs) in variants.iter().zip(all) {
            let ms = median(runs.iter().map(|r| r.steps_per_second).collect());
            let mp = median(runs.iter().map(|r| r.particle_steps_per_second).collect());
            println!("{name:16} {v:15} median {ms:10.0} steps/s  {mp:.3e} particle-steps/s");
            vs.push(Variant {
                variant: v.into(),
                runs,
                median_steps_per_second: ms,
                median_particle_steps_per_second: mp,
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
        println!(
            "{name}: {:.3e} particle-steps/s against the target {target:.1e} ({}); engine memory {bpg:.0} B/grain, process peak {:.1} MB",
            best,
            if best >= target { "met" } else { "NOT met" },
            rss as f64 / 1e6
        );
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
    let rep = Report {
        what: "single-thread engine throughput after settling; the `observables` variant samples the scene's time-series columns at its sample interval, `no_observables` samples nothing, `frictionless` sets mu = 0 in every contact law".into(),
        threads: 1,
        machine: format!("{} logical CPUs", std::thread::available_parallelism().map_or(0, |n| n.get())),
        scenes,
    };
    if let Some(d) = cli.out.parent() {
        let _ = std::fs::create_dir_all(d);
    }
    let json = serde_json::to_string_pretty(&rep).unwrap_or_default();
    if let Err(e) = write_atomic(&cli.out, json.as_bytes()) {
        eprintln!("error: {e}");
        return std::process::ExitCode::FAILURE;
    }
    eprintln!("wrote {}", cli.out.display());
    std::process::ExitCode::SUCCESS
}
