//! `bench_vs_lammps`: our engine against LAMMPS (`lmp`) on the same deck, single thread, and the
//! throughput of an ensemble of independent quasi2d_random runs on 1 and 2 threads.
//!
//! **Engine against LAMMPS.** For quasi2d_random and cubic3d the parent builds the scene once
//! (pour and settle, as `drift lammps` does), writes the LAMMPS deck of the settled state with
//! the shared deck writer ([`granular_drift::interop::lammps::deck`]) and the same state as a CSV file
//! (every number printed so that it reads back to the same bits). Then it runs, alternately,
//! ours, LAMMPS, ours, LAMMPS, ... each in its own process for the same number of steps:
//! - ours: a child process of this binary reads the scene with `builder = "csv"` on that file,
//!   builds the simulation and times `Simulation::run(steps)`;
//! - LAMMPS: `lmp -in in.lammps` with `OMP_NUM_THREADS=1`, its "Loop time" read from the log.
//!
//! Both loop times exclude set-up (reading, neighbour list, first forces): LAMMPS's "Loop
//! time" covers the `run` command after its set-up, ours the `run` call after
//! `Simulation::new`. The whole-process wall times (start to exit, set-up and reading included)
//! are recorded too. The speed ratio is `LAMMPS loop time / our loop time` (ours faster when
//! above 1), from the medians and, as a check on drifts of the machine's speed, the median of the
//! ratios of the interleaved pairs.
//!
//! **Ensemble.** Eight quasi2d_random packings (run seeds 1 to 8, each poured and settled,
//! untimed) vibrate for the same number of steps as independent simulations (one thread each)
//! in a rayon pool of 1 and of 2 threads, alternately, each measurement in a fresh child
//! process. The throughput ratio is `wall(1 thread) / wall(2 threads)`.
//!
//! Timings on a shared machine are noisy: the JSON records the load average before and after,
//! the command and every single run.

use clap::Parser;
use granular_drift::build::{build, build_valid, BuildOptions};
use granular_drift::interop::lammps::{deck, DeckOptions};
use granular_drift::model::state::State;
use granular_drift::run::write_atomic;
use granular_drift::scene::{CsvSpec, ParticlesSpec, Scene, ValidScene};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// Speed targets of issue 5: ours / LAMMPS.
const TARGET_QUASI2D: f64 = 2.0;
const TARGET_CUBIC3D: f64 = 1.5;
/// Target of the ensemble throughput ratio, 2 threads / 1 thread.
const TARGET_ENSEMBLE: f64 = 1.8;
/// Simulated seconds at `--scale 1`: quasi2d_random, cubic3d, each ensemble member.
const SECONDS_QUASI2D: f64 = 2.0;
const SECONDS_CUBIC3D: f64 = 0.2;
const SECONDS_ENSEMBLE: f64 = 2.0;

#[derive(Parser)]
#[command(
    name = "bench_vs_lammps",
    about = "Our engine against LAMMPS on the same deck and steps (quasi2d_random, cubic3d), single thread, runs interleaved; and an ensemble of independent quasi2d_random runs on 1 vs 2 threads. Writes report/bench/vs_lammps.json"
)]
struct Cli {
    /// Runs per engine and scene, and per thread count of the ensemble (median reported; at
    /// least 3).
    #[arg(long, default_value_t = 5)]
    runs: usize,
    /// Scale the simulated durations (1.0 = 2 s quasi2d_random, 0.2 s cubic3d, 2 s per
    /// ensemble member).
    #[arg(long, default_value_t = 1.0)]
    scale: f64,
    /// Output JSON.
    #[arg(long, default_value = "report/bench/vs_lammps.json")]
    out: PathBuf,
    /// Members of the ensemble.
    #[arg(long, default_value_t = 8)]
    ensemble: usize,
    /// Internal: one measurement (`ours,<scene>,<csv>,<steps>` or
    /// `ensemble,<threads>,<dir>,<members>,<steps>`); prints JSON.
    #[arg(long, hide = true)]
    child: Option<String>,
}

/// One run of our engine (child output).
#[derive(Serialize, Deserialize, Clone, Debug)]
struct OursChild {
    grains: usize,
    steps: u64,
    loop_seconds: f64,
    final_state_digest: String,
}

/// One ensemble measurement (child output).
#[derive(Serialize, Deserialize, Clone, Debug)]
struct EnsembleChild {
    threads: usize,
    members: usize,
    steps_per_member: u64,
    wall_seconds: f64,
}

#[derive(Serialize, Clone, Debug)]
struct Pair {
    ours_loop_seconds: f64,
    ours_process_seconds: f64,
    lammps_loop_seconds: f64,
    lammps_process_seconds: f64,
    /// `lammps_loop / ours_loop` of this interleaved pair.
    ratio: f64,
}

#[derive(Serialize)]
struct SceneBench {
    scene: String,
    grains: usize,
    steps: u64,
    simulated_seconds: f64,
    runs: Vec<Pair>,
    median_ours_loop_seconds: f64,
    median_lammps_loop_seconds: f64,
    median_ours_process_seconds: f64,
    median_lammps_process_seconds: f64,
    ours_steps_per_second: f64,
    lammps_steps_per_second: f64,
    /// `median LAMMPS loop / median our loop`: how many times faster ours is.
    speed_ratio_ours_over_lammps: f64,
    /// Median over the interleaved pairs of `LAMMPS loop / our loop`.
    median_pair_ratio: f64,
    /// The same ratio from whole-process times.
    process_ratio_ours_over_lammps: f64,
    target_ratio: f64,
    meets_target: bool,
}

#[derive(Serialize)]
struct EnsembleBench {
    scene: String,
    members: usize,
    steps_per_member: u64,
    simulated_seconds_per_member: f64,
    wall_seconds_1_thread: Vec<f64>,
    wall_seconds_2_threads: Vec<f64>,
    median_wall_seconds_1_thread: f64,
    median_wall_seconds_2_threads: f64,
    /// Member-steps per second.
    throughput_1_thread: f64,
    throughput_2_threads: f64,
    /// `median wall(1) / median wall(2)`.
    throughput_ratio: f64,
    /// Median of the interleaved pairs' `wall(1) / wall(2)`.
    median_pair_ratio: f64,
    target_ratio: f64,
    meets_target: bool,
}

#[derive(Serialize)]
struct Report {
    what: String,
    command: String,
    lammps: String,
    machine: String,
    load_average_before: String,
    load_average_after: String,
    scenes: Vec<SceneBench>,
    ensemble: EnsembleBench,
}

fn scene_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("experiments/scenes/{name}.toml"))
}

fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|_| "n/a".into())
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

/// The state as a CSV file for `builder = "csv"`; `{:e}` reads back to the same bits.
fn state_csv(st: &State) -> String {
    let mut s = String::from("x,y,z,radius,vx,vy,vz,wx,wy,wz\n");
    for k in 0..st.len() {
        let (p, v, w) = (st.pos[k], st.vel[k], st.omega[k]);
        let _ = writeln!(
            s,
            "{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}",
            p[0], p[1], p[2], st.radius[k], v[0], v[1], v[2], w[0], w[1], w[2]
        );
    }
    s
}

/// The scene `name` with its particles read from `csv` (single-thread build).
fn csv_scene(name: &str, csv: &Path) -> Result<(Scene, String), String> {
    let path = scene_path(name);
    let mut scene = Scene::from_file(&path).map_err(|e| e.to_string())?;
    scene.particles = ParticlesSpec::Csv(CsvSpec {
        path: csv.to_path_buf(),
    });
    Ok((scene, path.display().to_string()))
}

fn opts1() -> BuildOptions {
    BuildOptions {
        threads: 1,
        ..BuildOptions::default()
    }
}

/// Child: our engine from the CSV state, `steps` steps, loop timed.
fn child_ours(name: &str, csv: &Path, steps: u64) -> Result<OursChild, String> {
    let (scene, file) = csv_scene(name, csv)?;
    let mut sim = build(&scene, &file, &opts1()).map_err(|e| e.to_string())?;
    let t0 = Instant::now();
    sim.run(steps).map_err(|e| e.to_string())?;
    let loop_seconds = t0.elapsed().as_secs_f64();
    Ok(OursChild {
        grains: sim.state.len(),
        steps,
        loop_seconds,
        final_state_digest: sim.state.digest(),
    })
}

/// Child: `members` simulations from `dir/member_<k>.csv`, each one thread, run to `steps` in
/// a pool of `threads` threads; only the runs are timed.
fn child_ensemble(
    threads: usize,
    dir: &Path,
    members: usize,
    steps: u64,
) -> Result<EnsembleChild, String> {
    let mut sims = Vec::new();
    for k in 0..members {
        let (scene, file) = csv_scene("quasi2d_random", &dir.join(format!("member_{k}.csv")))?;
        sims.push(build(&scene, &file, &opts1()).map_err(|e| e.to_string())?);
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| e.to_string())?;
    let t0 = Instant::now();
    let res: Vec<Result<(), String>> = pool.install(|| {
        sims.par_iter_mut()
            .with_max_len(1)
            .map(|s| s.run(steps).map_err(|e| e.to_string()))
            .collect()
    });
    let wall = t0.elapsed().as_secs_f64();
    for r in res {
        r?;
    }
    Ok(EnsembleChild {
        threads,
        members,
        steps_per_member: steps,
        wall_seconds: wall,
    })
}

fn run_child(spec: &str) -> Result<String, String> {
    let p: Vec<&str> = spec.split(',').collect();
    let num = |s: &str, what: &str| -> Result<u64, String> {
        s.parse::<u64>()
            .map_err(|_| format!("--child `{spec}`: {what} `{s}` is not a whole number"))
    };
    let json = match p[..] {
        ["ours", name, csv, steps] => {
            serde_json::to_string(&child_ours(name, Path::new(csv), num(steps, "steps")?)?)
        }
        ["ensemble", threads, dir, members, steps] => serde_json::to_string(&child_ensemble(
            num(threads, "threads")? as usize,
            Path::new(dir),
            num(members, "members")? as usize,
            num(steps, "steps")?,
        )?),
        _ => return Err(format!("bad --child `{spec}`")),
    };
    json.map_err(|e| e.to_string())
}

/// Run this binary as a child with `spec`; returns its parsed output and the process's wall
/// time.
fn spawn_child<T: for<'a> Deserialize<'a>>(exe: &Path, spec: &str) -> Result<(T, f64), String> {
    let t0 = Instant::now();
    let out = Command::new(exe)
        .arg("--child")
        .arg(spec)
        .output()
        .map_err(|e| format!("cannot start child: {e}"))?;
    let wall = t0.elapsed().as_secs_f64();
    if !out.status.success() {
        return Err(format!(
            "child `{spec}` failed: {}",
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    let v = serde_json::from_slice(&out.stdout).map_err(|e| format!("bad child output: {e}"))?;
    Ok((v, wall))
}

/// Run `lmp` in `work` (which holds `in.lammps`, `data.lmp`) on one thread; returns (loop
/// seconds, steps, atoms) from the log's "Loop time of T on P procs for N steps with M atoms"
/// and the process's wall time.
fn run_lammps(work: &Path) -> Result<(f64, u64, usize, f64), String> {
    let t0 = Instant::now();
    let out = Command::new("lmp")
        .args(["-in", "in.lammps", "-log", "log.lammps", "-screen", "none"])
        .env("OMP_NUM_THREADS", "1")
        .current_dir(work)
        .output()
        .map_err(|e| format!("cannot start LAMMPS (`lmp`): {e}"))?;
    let wall = t0.elapsed().as_secs_f64();
    let log_path = work.join("log.lammps");
    let log =
        std::fs::read_to_string(&log_path).map_err(|e| format!("{}: {e}", log_path.display()))?;
    if !out.status.success() {
        return Err(format!(
            "LAMMPS failed ({}): {}",
            out.status,
            log.lines().rev().take(5).collect::<Vec<_>>().join(" | ")
        ));
    }
    let line = log
        .lines()
        .find(|l| l.starts_with("Loop time of"))
        .ok_or_else(|| format!("{}: no `Loop time of` line", log_path.display()))?;
    let w: Vec<&str> = line.split_whitespace().collect();
    // Loop time of T on P procs for N steps with M atoms
    let bad = || format!("{}: cannot parse `{line}`", log_path.display());
    let t: f64 = w.get(3).and_then(|s| s.parse().ok()).ok_or_else(bad)?;
    let procs: u64 = w.get(5).and_then(|s| s.parse().ok()).ok_or_else(bad)?;
    let steps: u64 = w.get(8).and_then(|s| s.parse().ok()).ok_or_else(bad)?;
    let atoms: usize = w.get(11).and_then(|s| s.parse().ok()).ok_or_else(bad)?;
    if procs != 1 {
        return Err(format!("LAMMPS ran on {procs} processes, expected 1"));
    }
    Ok((t, steps, atoms, wall))
}

fn lammps_version() -> String {
    Command::new("lmp")
        .arg("-h")
        .output()
        .ok()
        .and_then(|o| {
            String::from_utf8_lossy(&o.stdout)
                .lines()
                .find(|l| l.contains("Large-scale"))
                .map(|l| l.trim().to_string())
        })
        .unwrap_or_else(|| "lmp (version unknown)".into())
}

/// Build `name` (poured and settled, single thread) with run seed `seed` (the scene's when
/// `None`).
fn settled(name: &str, seed: Option<u64>) -> Result<(ValidScene, State, String), String> {
    let path = scene_path(name);
    let mut scene = Scene::from_file(&path).map_err(|e| e.to_string())?;
    if let Some(s) = seed {
        scene.run.seed = s;
    }
    let file = path.display().to_string();
    let scene = scene.validate(&file).map_err(|e| e.to_string())?;
    let sim = build_valid(&scene, &opts1()).map_err(|e| e.to_string())?;
    Ok((scene, sim.state, file))
}

fn bench_scene(
    exe: &Path,
    work: &Path,
    name: &str,
    secs: f64,
    target: f64,
    runs: usize,
) -> Result<SceneBench, String> {
    eprintln!("{name}: building (pour and settle) ...");
    let (scene, state, file) = settled(name, None)?;
    let steps = ((secs / scene.dt()).round() as u64).max(1);
    let dir = work.join(name);
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let d = deck(
        &scene,
        &state,
        &file,
        &DeckOptions {
            steps,
            dump_every: 0,
            data_file: "data.lmp".into(),
            dump_file: "dump.lammpstrj".into(),
        },
    )
    .map_err(|e| e.to_string())?;
    let w =
        |p: PathBuf, b: &str| std::fs::write(&p, b).map_err(|e| format!("{}: {e}", p.display()));
    w(dir.join("in.lammps"), &d.input)?;
    w(dir.join("data.lmp"), &d.data)?;
    let csv = dir.join("state.csv");
    w(csv.clone(), &state_csv(&state))?;
    let spec = format!("ours,{name},{},{steps}", csv.display());
    let mut pairs = Vec::new();
    for r in 0..runs {
        eprintln!("{name}: run {} of {runs} (ours, then LAMMPS)", r + 1);
        let (o, op): (OursChild, f64) = spawn_child(exe, &spec)?;
        if o.grains != state.len() || o.steps != steps {
            return Err(format!(
                "our child ran {} grains for {} steps, expected {} for {steps}",
                o.grains,
                o.steps,
                state.len()
            ));
        }
        let (lt, ls, la, lp) = run_lammps(&dir)?;
        if ls != steps || la != state.len() {
            return Err(format!(
                "LAMMPS ran {la} atoms for {ls} steps, expected {} for {steps}",
                state.len()
            ));
        }
        pairs.push(Pair {
            ours_loop_seconds: o.loop_seconds,
            ours_process_seconds: op,
            lammps_loop_seconds: lt,
            lammps_process_seconds: lp,
            ratio: lt / o.loop_seconds,
        });
    }
    let m = |f: fn(&Pair) -> f64| median(pairs.iter().map(f).collect());
    let (ol, ll) = (m(|p| p.ours_loop_seconds), m(|p| p.lammps_loop_seconds));
    let (opr, lpr) = (
        m(|p| p.ours_process_seconds),
        m(|p| p.lammps_process_seconds),
    );
    let ratio = ll / ol;
    Ok(SceneBench {
        scene: name.into(),
        grains: state.len(),
        steps,
        simulated_seconds: steps as f64 * scene.dt(),
        median_ours_loop_seconds: ol,
        median_lammps_loop_seconds: ll,
        median_ours_process_seconds: opr,
        median_lammps_process_seconds: lpr,
        ours_steps_per_second: steps as f64 / ol,
        lammps_steps_per_second: steps as f64 / ll,
        speed_ratio_ours_over_lammps: ratio,
        median_pair_ratio: m(|p| p.ratio),
        process_ratio_ours_over_lammps: lpr / opr,
        target_ratio: target,
        meets_target: ratio >= target,
        runs: pairs,
    })
}

fn bench_ensemble(
    exe: &Path,
    work: &Path,
    members: usize,
    secs: f64,
    runs: usize,
) -> Result<EnsembleBench, String> {
    let dir = work.join("ensemble");
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut dt = 0.0;
    for k in 0..members {
        eprintln!(
            "ensemble: building member {} of {members} (run seed {})",
            k + 1,
            k + 1
        );
        let (scene, state, _) = settled("quasi2d_random", Some(k as u64 + 1))?;
        dt = scene.dt();
        let p = dir.join(format!("member_{k}.csv"));
        std::fs::write(&p, state_csv(&state)).map_err(|e| format!("{}: {e}", p.display()))?;
    }
    let steps = ((secs / dt).round() as u64).max(1);
    let (mut w1, mut w2) = (Vec::new(), Vec::new());
    for r in 0..runs {
        for threads in [1usize, 2] {
            eprintln!(
                "ensemble: run {} of {runs}, {members} members on {threads} thread(s)",
                r + 1
            );
            let spec = format!("ensemble,{threads},{},{members},{steps}", dir.display());
            let (e, _): (EnsembleChild, f64) = spawn_child(exe, &spec)?;
            if threads == 1 {
                w1.push(e.wall_seconds);
            } else {
                w2.push(e.wall_seconds);
            }
        }
    }
    let (m1, m2) = (median(w1.clone()), median(w2.clone()));
    let pair = median(w1.iter().zip(&w2).map(|(a, b)| a / b).collect());
    let total = members as f64 * steps as f64;
    Ok(EnsembleBench {
        scene: "quasi2d_random".into(),
        members,
        steps_per_member: steps,
        simulated_seconds_per_member: steps as f64 * dt,
        wall_seconds_1_thread: w1,
        wall_seconds_2_threads: w2,
        median_wall_seconds_1_thread: m1,
        median_wall_seconds_2_threads: m2,
        throughput_1_thread: total / m1,
        throughput_2_threads: total / m2,
        throughput_ratio: m1 / m2,
        median_pair_ratio: pair,
        target_ratio: TARGET_ENSEMBLE,
        meets_target: m1 / m2 >= TARGET_ENSEMBLE,
    })
}

fn real_main(cli: &Cli) -> Result<(), String> {
    if cli.runs < 3 {
        return Err(format!("--runs = {}: must be >= 3", cli.runs));
    }
    if !(cli.scale > 0.0 && cli.scale.is_finite()) {
        return Err(format!(
            "--scale = {}: must be a finite number > 0",
            cli.scale
        ));
    }
    if cli.ensemble < 2 {
        return Err(format!("--ensemble = {}: must be >= 2", cli.ensemble));
    }
    if !granular_drift::interop::crosscheck::lammps_available() {
        return Err(
            "cannot start LAMMPS (`lmp -h` failed); install Debian's lammps package".into(),
        );
    }
    let exe = std::env::current_exe().map_err(|e| format!("cannot find own executable: {e}"))?;
    let work = std::env::temp_dir().join(format!("bench_vs_lammps_{}", std::process::id()));
    std::fs::create_dir_all(&work).map_err(|e| format!("{}: {e}", work.display()))?;
    let before = loadavg();
    let plan = [
        ("quasi2d_random", SECONDS_QUASI2D, TARGET_QUASI2D),
        ("cubic3d", SECONDS_CUBIC3D, TARGET_CUBIC3D),
    ];
    let mut scenes = Vec::new();
    for (name, secs, target) in plan {
        scenes.push(bench_scene(
            &exe,
            &work,
            name,
            secs * cli.scale,
            target,
            cli.runs,
        )?);
    }
    let ens = bench_ensemble(
        &exe,
        &work,
        cli.ensemble,
        SECONDS_ENSEMBLE * cli.scale,
        cli.runs,
    )?;
    let after = loadavg();
    let _ = std::fs::remove_dir_all(&work);
    println!(
        "{:<16} {:>7} {:>8} {:>11} {:>11} {:>11} {:>11} {:>7} {:>7} {:>7}  target",
        "scene",
        "grains",
        "steps",
        "ours loop",
        "LAMMPS loop",
        "ours proc",
        "LAMMPS proc",
        "ratio",
        "pairs",
        "proc"
    );
    for s in &scenes {
        println!(
            "{:<16} {:>7} {:>8} {:>10.3}s {:>10.3}s {:>10.3}s {:>10.3}s {:>6.2}x {:>6.2}x {:>6.2}x  >= {:.1}x {}",
            s.scene,
            s.grains,
            s.steps,
            s.median_ours_loop_seconds,
            s.median_lammps_loop_seconds,
            s.median_ours_process_seconds,
            s.median_lammps_process_seconds,
            s.speed_ratio_ours_over_lammps,
            s.median_pair_ratio,
            s.process_ratio_ours_over_lammps,
            s.target_ratio,
            if s.meets_target { "met" } else { "NOT met" }
        );
    }
    println!(
        "ensemble of {} quasi2d_random runs x {} steps: 1 thread {:.3} s, 2 threads {:.3} s (medians): throughput ratio {:.2} (pairs {:.2}), target >= {:.1}: {}",
        ens.members,
        ens.steps_per_member,
        ens.median_wall_seconds_1_thread,
        ens.median_wall_seconds_2_threads,
        ens.throughput_ratio,
        ens.median_pair_ratio,
        ens.target_ratio,
        if ens.meets_target { "met" } else { "NOT met" }
    );
    println!("load average before: {before}; after: {after}");
    let args: Vec<String> = std::env::args().skip(1).collect();
    let rep = Report {
        what: "single-thread loop times (set-up excluded: LAMMPS `Loop time`, ours the `Simulation::run` call) of our engine and LAMMPS from the same settled state for the same steps, alternating ours/LAMMPS, each run in its own process; ratio = LAMMPS time / our time (ours faster when > 1). Whole-process times include reading the state (LAMMPS data file, our CSV scene) and set-up. Ensemble: independent quasi2d_random runs (run seeds 1..N, settled untimed), one thread each, in a rayon pool of 1 or 2 threads, alternating; ratio = wall(1) / wall(2)".into(),
        command: format!(
            "cargo run --release --bin bench_vs_lammps{}{}",
            if args.is_empty() { "" } else { " -- " },
            args.join(" ")
        ),
        lammps: format!("{} (Debian package), OMP_NUM_THREADS=1, no MPI", lammps_version()),
        machine: format!(
            "{} logical CPUs, shared (timings noisy; see the load averages)",
            std::thread::available_parallelism().map_or(0, |n| n.get())
        ),
        load_average_before: before,
        load_average_after: after,
        scenes,
        ensemble: ens,
    };
    if let Some(d) = cli.out.parent() {
        let _ = std::fs::create_dir_all(d);
    }
    let json = serde_json::to_string_pretty(&rep).map_err(|e| e.to_string())?;
    write_atomic(&cli.out, json.as_bytes()).map_err(|e| e.to_string())?;
    eprintln!("wrote {}", cli.out.display());
    Ok(())
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    if let Some(spec) = &cli.child {
        return match run_child(spec) {
            Ok(json) => {
                println!("{json}");
                std::process::ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {e}");
                std::process::ExitCode::FAILURE
            }
        };
    }
    match real_main(&cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
