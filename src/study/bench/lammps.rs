//! `bench_vs_lammps`: our engine against LAMMPS (`lmp`) on the same deck, single thread, and the
//! throughput of an ensemble of independent quasi2d_random runs on 1 and 2 threads.
//!
//! **Engine against LAMMPS.** For quasi2d_random, cubic3d and the 24-module quasi-2D packing
//! (1440 grains, [`SCENE_MODULES`]) the parent builds the scene once
//! (pour and settle, as `drift lammps` does), writes the LAMMPS deck of the settled state with
//! the shared deck writer ([`crate::interop::lammps::deck`]) and the same state as a CSV file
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

use super::{load_average, logical_cpus, scene_path, single_thread, spawn_child};
use crate::build::{build, build_valid};
use crate::interop::lammps::{deck, DeckOptions};
use crate::model::state::State;
use crate::scene::{CsvSpec, ParticlesSpec, Scene, ValidScene};
use crate::study::error::StudyError;
use crate::util::stats::median;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// Speed target of issue 17 on quasi2d_random: ours / LAMMPS.
pub const TARGET_QUASI2D: f64 = 3.0;
/// Speed target of issue 17 on cubic3d: ours / LAMMPS.
pub const TARGET_CUBIC3D: f64 = 2.0;
/// Speed target of issue 17 on the 24-module quasi-2D packing: ours / LAMMPS.
pub const TARGET_MODULES: f64 = 3.0;
/// Target of the ensemble throughput ratio (issue 17), 2 threads / 1 thread.
pub const TARGET_ENSEMBLE: f64 = 1.9;
/// Simulated seconds of quasi2d_random at `scale = 1`.
pub const SECONDS_QUASI2D: f64 = 2.0;
/// Simulated seconds of cubic3d at `scale = 1`.
pub const SECONDS_CUBIC3D: f64 = 0.2;
/// The 24-module quasi-2D packing (1440 grains, 24 x 32 mm period): the committed scene of
/// [`crate::study::claims::scaling::scene_name`]`(24)` (the scenes of `claim_scaling`).
pub const SCENE_MODULES: &str = "scaling/quasi2d_random_n24";
/// Simulated seconds of the 24-module packing at `scale = 1`.
pub const SECONDS_MODULES: f64 = 0.2;
/// Simulated seconds of each ensemble member at `scale = 1`.
pub const SECONDS_ENSEMBLE: f64 = 2.0;

/// How `bench_vs_lammps` runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// Runs per engine and scene, and per thread count of the ensemble (at least 3).
    pub runs: usize,
    /// Scale of the simulated durations.
    pub scale: f64,
    /// Members of the ensemble (at least 2).
    pub ensemble: usize,
    /// The command that made the results, recorded in the report.
    pub command: String,
}

/// One run of our engine (child output).
#[derive(Serialize, Deserialize, Clone, Debug)]
pub struct OursChild {
    /// Grains.
    pub grains: usize,
    /// Steps run.
    pub steps: u64,
    /// Wall time of `Simulation::run`, s.
    pub loop_seconds: f64,
    /// Digest of the final state.
    pub final_state_digest: String,
    /// Threads the run used ([`crate::engine::Simulation::threads`]).
    #[serde(default = "one")]
    pub threads_used: usize,
}

fn one() -> usize {
    1
}

/// One ensemble measurement (child output).
#[derive(Serialize, Deserialize, Clone, Debug)]
pub struct EnsembleChild {
    /// Threads of the pool.
    pub threads: usize,
    /// Members.
    pub members: usize,
    /// Steps of each member.
    pub steps_per_member: u64,
    /// Wall time of all runs, s.
    pub wall_seconds: f64,
}

/// One interleaved pair of runs, ours then LAMMPS.
#[derive(Serialize, Clone, Debug)]
pub struct Pair {
    /// Our loop time, s.
    pub ours_loop_seconds: f64,
    /// Our whole process, s.
    pub ours_process_seconds: f64,
    /// LAMMPS's `Loop time`, s.
    pub lammps_loop_seconds: f64,
    /// LAMMPS's whole process, s.
    pub lammps_process_seconds: f64,
    /// `lammps_loop / ours_loop` of this interleaved pair.
    pub ratio: f64,
}

/// One scene against LAMMPS.
#[derive(Serialize, Debug)]
pub struct SceneBench {
    /// Scene name.
    pub scene: String,
    /// Grains.
    pub grains: usize,
    /// Steps of every run.
    pub steps: u64,
    /// Simulated seconds of every run.
    pub simulated_seconds: f64,
    /// Every pair.
    pub runs: Vec<Pair>,
    /// Median of our loop times, s.
    pub median_ours_loop_seconds: f64,
    /// Median of LAMMPS's loop times, s.
    pub median_lammps_loop_seconds: f64,
    /// Median of our process times, s.
    pub median_ours_process_seconds: f64,
    /// Median of LAMMPS's process times, s.
    pub median_lammps_process_seconds: f64,
    /// Our steps per second (median loop).
    pub ours_steps_per_second: f64,
    /// LAMMPS's steps per second (median loop).
    pub lammps_steps_per_second: f64,
    /// `median LAMMPS loop / median our loop`: how many times faster ours is.
    pub speed_ratio_ours_over_lammps: f64,
    /// Median over the interleaved pairs of `LAMMPS loop / our loop`.
    pub median_pair_ratio: f64,
    /// The same ratio from whole-process times.
    pub process_ratio_ours_over_lammps: f64,
    /// The target of the speed ratio.
    pub target_ratio: f64,
    /// Whether the speed ratio meets it.
    pub meets_target: bool,
}

/// The ensemble on 1 and 2 threads.
#[derive(Serialize, Debug)]
pub struct EnsembleBench {
    /// Scene of the members.
    pub scene: String,
    /// Members.
    pub members: usize,
    /// Steps of each member.
    pub steps_per_member: u64,
    /// Simulated seconds of each member.
    pub simulated_seconds_per_member: f64,
    /// Wall times on 1 thread, s.
    pub wall_seconds_1_thread: Vec<f64>,
    /// Wall times on 2 threads, s.
    pub wall_seconds_2_threads: Vec<f64>,
    /// Median on 1 thread, s.
    pub median_wall_seconds_1_thread: f64,
    /// Median on 2 threads, s.
    pub median_wall_seconds_2_threads: f64,
    /// Member-steps per second.
    pub throughput_1_thread: f64,
    /// Member-steps per second.
    pub throughput_2_threads: f64,
    /// `median wall(1) / median wall(2)`.
    pub throughput_ratio: f64,
    /// Median of the interleaved pairs' `wall(1) / wall(2)`.
    pub median_pair_ratio: f64,
    /// Target of the throughput ratio.
    pub target_ratio: f64,
    /// Whether the throughput ratio meets it.
    pub meets_target: bool,
}

/// `report/bench/vs_lammps.json`.
#[derive(Serialize, Debug)]
pub struct Report {
    /// What was measured.
    pub what: String,
    /// The command that made it.
    pub command: String,
    /// LAMMPS's version and settings.
    pub lammps: String,
    /// The machine.
    pub machine: String,
    /// Load average before the runs.
    pub load_average_before: String,
    /// Load average after the runs.
    pub load_average_after: String,
    /// The scenes against LAMMPS.
    pub scenes: Vec<SceneBench>,
    /// The ensemble.
    pub ensemble: EnsembleBench,
}

pub(super) fn ext(message: impl Into<String>) -> StudyError {
    StudyError::external("lmp", message)
}

/// The state as a CSV file for `builder = "csv"`; `{:e}` reads back to the same bits.
pub fn state_csv(st: &State) -> String {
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
fn csv_scene(name: &str, csv: &Path) -> Result<(Scene, String), StudyError> {
    let path = scene_path(name);
    let mut scene = Scene::from_file(&path)?;
    scene.particles = ParticlesSpec::Csv(CsvSpec {
        path: csv.to_path_buf(),
    });
    Ok((scene, path.display().to_string()))
}

/// Child: our engine from the CSV state, `steps` steps on `threads` threads (as the engine's
/// plan decides; `exact`: a team of exactly that many whatever the plan says), loop timed.
pub(super) fn child_ours(
    name: &str,
    csv: &Path,
    steps: u64,
    threads: usize,
    (exact, balance): (bool, crate::engine::Balance),
) -> Result<OursChild, StudyError> {
    let (scene, file) = csv_scene(name, csv)?;
    let opts = crate::build::BuildOptions {
        threads,
        ..single_thread()
    };
    let mut sim = build(&scene, &file, &opts)?;
    if exact {
        sim.use_threads_exactly(threads)?;
    }
    sim.set_balance(balance);
    let t0 = Instant::now();
    sim.run(steps)?;
    let loop_seconds = t0.elapsed().as_secs_f64();
    Ok(OursChild {
        grains: sim.state.len(),
        steps,
        loop_seconds,
        final_state_digest: sim.state.digest(),
        threads_used: sim.threads(),
    })
}

/// Child: `members` simulations from `dir/member_<k>.csv`, each one thread, run to `steps` in
/// a pool of `threads` threads; only the runs are timed.
fn child_ensemble(
    threads: usize,
    dir: &Path,
    members: usize,
    steps: u64,
) -> Result<EnsembleChild, StudyError> {
    let mut sims = Vec::new();
    for k in 0..members {
        let (scene, file) = csv_scene("quasi2d_random", &dir.join(format!("member_{k}.csv")))?;
        sims.push(build(&scene, &file, &single_thread())?);
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    let t0 = Instant::now();
    let res: Vec<Result<(), crate::util::error::RunError>> = pool.install(|| {
        sims.par_iter_mut()
            .with_max_len(1)
            .map(|s| s.run(steps))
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

/// The child's measurement, `ours,<scene>,<csv>,<steps>[,<threads>[,exact]]` or
/// `ensemble,<threads>,<dir>,<members>,<steps>`; returns its JSON.
pub fn child(spec: &str) -> Result<String, StudyError> {
    let p: Vec<&str> = spec.split(',').collect();
    let bad = |m: String| StudyError::invalid(format!("--child `{spec}`"), m);
    let num = |s: &str, what: &str| -> Result<u64, StudyError> {
        s.parse::<u64>()
            .map_err(|_| bad(format!("{what} `{s}` is not a whole number")))
    };
    let json = match p[..] {
        ["ours", name, csv, steps] => serde_json::to_string(&child_ours(
            name,
            Path::new(csv),
            num(steps, "steps")?,
            1,
            (false, crate::engine::Balance::Measured),
        )?),
        ["ours", name, csv, steps, threads, ref flags @ ..] => {
            let threads = num(threads, "threads")? as usize;
            if !(1..=crate::engine::MAX_THREADS).contains(&threads) {
                return Err(bad(format!(
                    "threads {threads}: allowed 1..={}",
                    crate::engine::MAX_THREADS
                )));
            }
            if let Some(f) = flags.iter().find(|f| !matches!(**f, "exact" | "equal")) {
                return Err(bad(format!("flag `{f}`: allowed exact, equal")));
            }
            let balance = if flags.contains(&"equal") {
                crate::engine::Balance::Equal
            } else {
                crate::engine::Balance::Measured
            };
            serde_json::to_string(&child_ours(
                name,
                Path::new(csv),
                num(steps, "steps")?,
                threads,
                (flags.contains(&"exact"), balance),
            )?)
        }
        ["ensemble", threads, dir, members, steps] => serde_json::to_string(&child_ensemble(
            num(threads, "threads")? as usize,
            Path::new(dir),
            num(members, "members")? as usize,
            num(steps, "steps")?,
        )?),
        _ => return Err(bad("expected ours,... or ensemble,...".into())),
    };
    json.map_err(|e| bad(e.to_string()))
}

/// Run `lmp` in `work` (which holds `in.lammps`, `data.lmp`) on one thread; returns (loop
/// seconds, steps, atoms) from the log's "Loop time of T on P procs for N steps with M atoms"
/// and the process's wall time.
pub fn run_lammps(work: &Path) -> Result<(f64, u64, usize, f64), StudyError> {
    run_lammps_on(work, 1)
}

/// The MPI launcher's command for `np` ranks of `lmp` ([`run_lammps_on`]).
pub const MPIRUN: &str = "mpirun -np <np> --bind-to none lmp";

/// [`run_lammps`] on `np` MPI processes (`mpirun -np <np> --bind-to none lmp ...`, one OpenMP
/// thread each; Open MPI's refusal to run as root is lifted for the call) when `np > 1`.
pub fn run_lammps_on(work: &Path, np: usize) -> Result<(f64, u64, usize, f64), StudyError> {
    let t0 = Instant::now();
    let lmp = ["-in", "in.lammps", "-log", "log.lammps", "-screen", "none"];
    let mut cmd = if np > 1 {
        let mut c = Command::new("mpirun");
        c.args(["-np", &np.to_string(), "--bind-to", "none", "lmp"])
            .args(lmp)
            .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
            .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1");
        c
    } else {
        let mut c = Command::new("lmp");
        c.args(lmp);
        c
    };
    let out = cmd
        .env("OMP_NUM_THREADS", "1")
        .current_dir(work)
        .output()
        .map_err(|e| {
            ext(if np > 1 {
                format!("cannot start `mpirun` (Debian: apt-get install openmpi-bin): {e}")
            } else {
                format!("cannot start LAMMPS (`lmp`): {e}")
            })
        })?;
    let wall = t0.elapsed().as_secs_f64();
    let log_path = work.join("log.lammps");
    let log =
        std::fs::read_to_string(&log_path).map_err(|e| StudyError::io("read", &log_path, e))?;
    if !out.status.success() {
        return Err(ext(format!(
            "LAMMPS failed ({}): {}",
            out.status,
            log.lines().rev().take(5).collect::<Vec<_>>().join(" | ")
        )));
    }
    let line = log
        .lines()
        .find(|l| l.starts_with("Loop time of"))
        .ok_or_else(|| ext(format!("{}: no `Loop time of` line", log_path.display())))?;
    let w: Vec<&str> = line.split_whitespace().collect();
    // Loop time of T on P procs for N steps with M atoms
    let bad = || ext(format!("{}: cannot parse `{line}`", log_path.display()));
    let t: f64 = w.get(3).and_then(|s| s.parse().ok()).ok_or_else(bad)?;
    let procs: u64 = w.get(5).and_then(|s| s.parse().ok()).ok_or_else(bad)?;
    let steps: u64 = w.get(8).and_then(|s| s.parse().ok()).ok_or_else(bad)?;
    let atoms: usize = w.get(11).and_then(|s| s.parse().ok()).ok_or_else(bad)?;
    if procs != np as u64 {
        return Err(ext(format!(
            "LAMMPS ran on {procs} processes, expected {np}"
        )));
    }
    Ok((t, steps, atoms, wall))
}

/// The first line of `lmp -h` naming the version.
pub fn lammps_version() -> String {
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
pub(super) fn settled(
    name: &str,
    seed: Option<u64>,
) -> Result<(ValidScene, State, String), StudyError> {
    settled_on(name, seed, 1)
}

/// [`settled`] on `threads` threads (the same bits).
pub(super) fn settled_on(
    name: &str,
    seed: Option<u64>,
    threads: usize,
) -> Result<(ValidScene, State, String), StudyError> {
    let path = scene_path(name);
    let mut scene = Scene::from_file(&path)?;
    if let Some(s) = seed {
        scene.run.seed = s;
    }
    let file = path.display().to_string();
    let scene = scene.validate(&file)?;
    let opts = crate::build::BuildOptions {
        threads,
        ..single_thread()
    };
    let sim = build_valid(&scene, &opts)?;
    Ok((scene, sim.state, file))
}

pub(super) fn write_file(p: PathBuf, b: &str) -> Result<(), StudyError> {
    std::fs::write(&p, b).map_err(|e| StudyError::io("write", p, e))
}

pub(super) fn create_dir(d: &Path) -> Result<(), StudyError> {
    std::fs::create_dir_all(d).map_err(|e| StudyError::io("create", d, e))
}

/// Our engine against LAMMPS on scene `name`: `secs` simulated seconds, `runs` interleaved
/// pairs, deck and state in `work/<name>/`.
pub fn bench_scene(
    exe: &Path,
    work: &Path,
    name: &str,
    secs: f64,
    target: f64,
    runs: usize,
) -> Result<SceneBench, StudyError> {
    eprintln!("{name}: building (pour and settle) ...");
    let (scene, state, file) = settled(name, None)?;
    let steps = ((secs / scene.dt()).round() as u64).max(1);
    let dir = work.join(name);
    create_dir(&dir)?;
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
    )?;
    write_file(dir.join("in.lammps"), &d.input)?;
    write_file(dir.join("data.lmp"), &d.data)?;
    let csv = dir.join("state.csv");
    write_file(csv.clone(), &state_csv(&state))?;
    let spec = format!("ours,{name},{},{steps}", csv.display());
    let mut pairs = Vec::new();
    for r in 0..runs {
        eprintln!("{name}: run {} of {runs} (ours, then LAMMPS)", r + 1);
        let (o, op): (OursChild, f64) = spawn_child(exe, &spec)?;
        if o.grains != state.len() || o.steps != steps {
            return Err(StudyError::external(
                exe.display().to_string(),
                format!(
                    "our child ran {} grains for {} steps, expected {} for {steps}",
                    o.grains,
                    o.steps,
                    state.len()
                ),
            ));
        }
        let (lt, ls, la, lp) = run_lammps(&dir)?;
        if ls != steps || la != state.len() {
            return Err(ext(format!(
                "LAMMPS ran {la} atoms for {ls} steps, expected {} for {steps}",
                state.len()
            )));
        }
        pairs.push(Pair {
            ours_loop_seconds: o.loop_seconds,
            ours_process_seconds: op,
            lammps_loop_seconds: lt,
            lammps_process_seconds: lp,
            ratio: lt / o.loop_seconds,
        });
    }
    let m = |f: fn(&Pair) -> f64| median(&pairs.iter().map(f).collect::<Vec<_>>());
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

/// The ensemble of `members` quasi2d_random runs (run seeds 1..members, settled untimed) on 1
/// and 2 threads, `runs` interleaved measurements of each.
pub fn bench_ensemble(
    exe: &Path,
    work: &Path,
    members: usize,
    secs: f64,
    runs: usize,
) -> Result<EnsembleBench, StudyError> {
    let dir = work.join("ensemble");
    create_dir(&dir)?;
    let mut dt = 0.0;
    for k in 0..members {
        eprintln!(
            "ensemble: building member {} of {members} (run seed {})",
            k + 1,
            k + 1
        );
        let (scene, state, _) = settled("quasi2d_random", Some(k as u64 + 1))?;
        dt = scene.dt();
        write_file(dir.join(format!("member_{k}.csv")), &state_csv(&state))?;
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
    let (m1, m2) = (median(&w1), median(&w2));
    let pair = median(&w1.iter().zip(&w2).map(|(a, b)| a / b).collect::<Vec<_>>());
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

/// The whole benchmark: both scenes against LAMMPS, then the ensemble; the children are
/// `exe --child ...`, the scratch files go to a per-process directory under the system's
/// temporary directory (removed afterwards). Progress on stderr.
pub fn run(exe: &Path, cfg: &Config) -> Result<Report, StudyError> {
    if cfg.runs < 3 {
        return Err(StudyError::invalid(
            format!("--runs = {}", cfg.runs),
            "must be >= 3",
        ));
    }
    if !(cfg.scale > 0.0 && cfg.scale.is_finite()) {
        return Err(StudyError::invalid(
            format!("--scale = {}", cfg.scale),
            "must be a finite number > 0",
        ));
    }
    if cfg.ensemble < 2 {
        return Err(StudyError::invalid(
            format!("--ensemble = {}", cfg.ensemble),
            "must be >= 2",
        ));
    }
    if !crate::interop::crosscheck::lammps_available() {
        return Err(ext(
            "cannot start LAMMPS (`lmp -h` failed); install Debian's lammps package",
        ));
    }
    let work = std::env::temp_dir().join(format!("bench_vs_lammps_{}", std::process::id()));
    create_dir(&work)?;
    let before = load_average();
    let plan = [
        ("quasi2d_random", SECONDS_QUASI2D, TARGET_QUASI2D),
        ("cubic3d", SECONDS_CUBIC3D, TARGET_CUBIC3D),
        (SCENE_MODULES, SECONDS_MODULES, TARGET_MODULES),
    ];
    let mut scenes = Vec::new();
    for (name, secs, target) in plan {
        scenes.push(bench_scene(
            exe,
            &work,
            name,
            secs * cfg.scale,
            target,
            cfg.runs,
        )?);
    }
    let ensemble = bench_ensemble(
        exe,
        &work,
        cfg.ensemble,
        SECONDS_ENSEMBLE * cfg.scale,
        cfg.runs,
    )?;
    let after = load_average();
    let _ = std::fs::remove_dir_all(&work);
    Ok(Report {
        what: "single-thread loop times (set-up excluded: LAMMPS `Loop time`, ours the `Simulation::run` call) of our engine and LAMMPS from the same settled state for the same steps, alternating ours/LAMMPS, each run in its own process; ratio = LAMMPS time / our time (ours faster when > 1). Whole-process times include reading the state (LAMMPS data file, our CSV scene) and set-up. Ensemble: independent quasi2d_random runs (run seeds 1..N, settled untimed), one thread each, in a rayon pool of 1 or 2 threads, alternating; ratio = wall(1) / wall(2)".into(),
        command: cfg.command.clone(),
        lammps: format!("{} (Debian package), OMP_NUM_THREADS=1, no MPI", lammps_version()),
        machine: format!(
            "{} logical CPUs, shared (timings noisy; see the load averages)",
            logical_cpus()
        ),
        load_average_before: before,
        load_average_after: after,
        scenes,
        ensemble,
    })
}

impl Report {
    /// The console table: per scene the medians and ratios against the target, then the
    /// ensemble and the load averages.
    pub fn lines(&self) -> Vec<String> {
        let mut out = vec![format!(
            "{:<26} {:>7} {:>8} {:>11} {:>11} {:>11} {:>11} {:>7} {:>7} {:>7}  target",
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
        )];
        for s in &self.scenes {
            out.push(format!(
                "{:<26} {:>7} {:>8} {:>10.3}s {:>10.3}s {:>10.3}s {:>10.3}s {:>6.2}x {:>6.2}x {:>6.2}x  >= {:.1}x {}",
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
            ));
        }
        let ens = &self.ensemble;
        out.push(format!(
            "ensemble of {} quasi2d_random runs x {} steps: 1 thread {:.3} s, 2 threads {:.3} s (medians): throughput ratio {:.2} (pairs {:.2}), target >= {:.1}: {}",
            ens.members,
            ens.steps_per_member,
            ens.median_wall_seconds_1_thread,
            ens.median_wall_seconds_2_threads,
            ens.throughput_ratio,
            ens.median_pair_ratio,
            ens.target_ratio,
            if ens.meets_target { "met" } else { "NOT met" }
        ));
        out.push(format!(
            "load average before: {}; after: {}",
            self.load_average_before, self.load_average_after
        ));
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
