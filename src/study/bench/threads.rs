//! `bench_threads`: one run on more threads, ours against LAMMPS, and the size from which our
//! threads pay.
//!
//! **Ours and LAMMPS on 1 and 2.** For the cubic cell (cubic3d, 2600 grains), the 24-module
//! quasi-2D packing (1440 grains, [`super::lammps::SCENE_MODULES`]) and four cubic cells side by
//! side (cubic3d_n4, 10400 grains) the parent builds the scene once (pour and settle), writes the
//! LAMMPS deck of the settled state and the same state as a CSV file (as `bench_vs_lammps`
//! does), then runs in turn, each in its own process for the same steps: ours with
//! `--threads 1`, ours with `--threads 2` (the engine's plan decides how many it uses, and the
//! report says), ours on 2 threads with the grains split equally (the split before
//! [`crate::engine::Balance::Measured`], to show what the measured balance gains), LAMMPS
//! serial and LAMMPS with `mpirun -np 2`. The order rotates from round to
//! round. Loop times only (LAMMPS's `Loop time`, ours the `Simulation::run` call); the speed-up
//! of each code is the median over the rounds of `loop(1) / loop(2)`. Our two runs must end on
//! the same digest.
//!
//! **The curve.** On scenes from 240 to 10400 grains (the `claim_scaling` packings of 4 to 24
//! modules, cubic3d, cubic3d_n4), ours on exactly 1 and exactly 2 threads
//! ([`crate::engine::Simulation::use_threads_exactly`], whatever the plan would use), alternating;
//! the speed-up against the size measures where threads start to pay
//! ([`crate::engine::MIN_GRAINS_PER_THREAD`]).
//!
//! The machine's load average is recorded before every round: on a shared machine the second
//! core is often busy, and a speed-up measured then is not the engine's.

use super::lammps::{
    create_dir, ext, lammps_version, run_lammps_on, settled_on, state_csv, write_file, OursChild,
    SCENE_MODULES,
};
use super::{check_figure, load_average, logical_cpus, spawn_child};
use crate::interop::lammps::{deck, DeckOptions};
use crate::study::error::StudyError;
use crate::util::plot::{palette, save_panels_png, Figure, Series};
use crate::util::stats::median;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Issue 32's targets: ours on 2 threads against 1, step loop.
pub const TARGET_CUBIC3D: f64 = 1.6;
/// The same for the 10 400-grain scene.
pub const TARGET_LARGE: f64 = 1.7;
/// A quasi-2D packing on `--threads 2` is at most this much slower than on one thread.
pub const TOLERANCE_QUASI2D: f64 = 1.1;

/// The scene past the paper's sizes: four cubic3d cells, 10 400 grains.
pub const SCENE_LARGE: &str = "cubic3d_n4";

/// The scenes against LAMMPS: name, simulated seconds at `scale = 1`, kind of target.
pub const PLAN: [(&str, f64, Target); 3] = [
    ("cubic3d", 0.27, Target::SpeedUp(TARGET_CUBIC3D)),
    (SCENE_MODULES, 0.2, Target::NotSlower(TOLERANCE_QUASI2D)),
    (SCENE_LARGE, 0.054, Target::SpeedUp(TARGET_LARGE)),
];

/// The scenes of the curve: name, simulated seconds at `scale = 1`.
pub const CURVE: [(&str, f64); 6] = [
    ("scaling/quasi2d_random_n4", 1.0),
    ("scaling/quasi2d_random_n8", 0.5),
    ("scaling/quasi2d_random_n16", 0.25),
    (SCENE_MODULES, 0.2),
    ("cubic3d", 0.27),
    (SCENE_LARGE, 0.054),
];

/// What a scene's 2-thread run must show.
#[derive(Debug, Clone, Copy, Serialize)]
pub enum Target {
    /// `loop(1) / loop(2)` at least this.
    SpeedUp(f64),
    /// `loop(2) / loop(1)` at most this.
    NotSlower(f64),
}

/// How `bench_threads` runs.
#[derive(Debug, Clone)]
pub struct Config {
    /// Rounds per scene (at least 3).
    pub runs: usize,
    /// Scale of the simulated durations.
    pub scale: f64,
    /// Leave the curve out.
    pub no_curve: bool,
    /// The command that made the results.
    pub command: String,
}

/// One round on one scene.
#[derive(Serialize, Debug, Clone)]
pub struct Round {
    /// Load average before the round.
    pub load_average: String,
    /// Our loop times on `--threads 1` and `--threads 2`, s.
    pub ours_1: f64,
    /// See `ours_1`.
    pub ours_2: f64,
    /// Ours on `--threads 2` with the grains split equally ([`crate::engine::Balance::Equal`]),
    /// the split before the measured balance, s.
    pub ours_2_equal: f64,
    /// LAMMPS's loop times serial and on `mpirun -np 2`, s.
    pub lammps_1: f64,
    /// See `lammps_1`.
    pub lammps_2: f64,
}

/// One scene against LAMMPS.
#[derive(Serialize, Debug)]
pub struct SceneThreads {
    /// Scene.
    pub scene: String,
    /// Grains.
    pub grains: usize,
    /// Steps of every run.
    pub steps: u64,
    /// Threads our `--threads 2` run used, and the engine's reason when it is 1.
    pub ours_threads_used: usize,
    /// See `ours_threads_used`.
    pub ours_plan: String,
    /// Every round.
    pub rounds: Vec<Round>,
    /// Medians of the loop times, s.
    pub median_ours_1: f64,
    /// See `median_ours_1`.
    pub median_ours_2: f64,
    /// See `median_ours_1`.
    pub median_ours_2_equal: f64,
    /// See `median_ours_1`.
    pub median_lammps_1: f64,
    /// See `median_ours_1`.
    pub median_lammps_2: f64,
    /// Median over the rounds of our `loop(1) / loop(2)`.
    pub ours_speed_up: f64,
    /// Median over the rounds of our `loop(1) / loop(2)` with the equal split.
    pub ours_speed_up_equal: f64,
    /// Median over the rounds of `loop(2, equal split) / loop(2, measured balance)`: above 1,
    /// the measured balance is faster.
    pub balance_gain: f64,
    /// Median over the rounds of LAMMPS's `loop(1) / loop(2)`.
    pub lammps_speed_up: f64,
    /// Median over the rounds of `LAMMPS loop(2) / our loop(2)`.
    pub ours_2_over_lammps_2: f64,
    /// The target.
    pub target: Target,
    /// Whether our speed-up meets it.
    pub meets_target: bool,
    /// Our final digest (the same on 1 and 2 threads, checked).
    pub final_state_digest: String,
}

/// One point of the curve.
#[derive(Serialize, Debug)]
pub struct CurvePoint {
    /// Scene.
    pub scene: String,
    /// Grains.
    pub grains: usize,
    /// Steps of every run.
    pub steps: u64,
    /// Loop times on exactly 1 and 2 threads, s, and the load average before each pair.
    pub one: Vec<f64>,
    /// See `one`.
    pub two: Vec<f64>,
    /// See `one`.
    pub loads: Vec<String>,
    /// Median over the pairs of `loop(1) / loop(2)`.
    pub speed_up: f64,
}

/// `report/bench/threads.json`.
#[derive(Serialize, Debug)]
pub struct Report {
    /// What was measured.
    pub what: String,
    /// The command that made it.
    pub command: String,
    /// The machine.
    pub machine: String,
    /// LAMMPS and the MPI launcher.
    pub lammps: String,
    /// Load averages before and after.
    pub load_average_before: String,
    /// See `load_average_before`.
    pub load_average_after: String,
    /// Ours and LAMMPS on 1 and 2.
    pub scenes: Vec<SceneThreads>,
    /// The speed-up of our 2 threads against the size.
    pub curve: Vec<CurvePoint>,
}

/// The settled scene `name` in `work/<name>/`: deck, data file and state CSV; returns
/// (grains, steps, CSV path).
fn prepare(work: &Path, name: &str, secs: f64) -> Result<(usize, u64, PathBuf), StudyError> {
    eprintln!("{name}: building (pour and settle) ...");
    let threads = logical_cpus().clamp(1, 2);
    let (scene, state, file) = settled_on(name, None, threads)?;
    let steps = ((secs / scene.dt()).round() as u64).max(1);
    let dir = work.join(name.replace('/', "_"));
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
    Ok((state.len(), steps, csv))
}

fn ours(
    exe: &Path,
    name: &str,
    csv: &Path,
    steps: u64,
    threads: usize,
    (exact, equal): (bool, bool),
) -> Result<OursChild, StudyError> {
    let spec = format!(
        "ours,{name},{},{steps},{threads}{}{}",
        csv.display(),
        if exact { ",exact" } else { "" },
        if equal { ",equal" } else { "" }
    );
    let (o, _): (OursChild, f64) = spawn_child(exe, &spec)?;
    if o.steps != steps {
        return Err(StudyError::external(
            exe.display().to_string(),
            format!("our child ran {} steps, expected {steps}", o.steps),
        ));
    }
    Ok(o)
}

fn lammps(dir: &Path, np: usize, steps: u64, grains: usize) -> Result<f64, StudyError> {
    let (t, s, a, _) = run_lammps_on(dir, np)?;
    if s != steps || a != grains {
        return Err(ext(format!(
            "LAMMPS ran {a} atoms for {s} steps, expected {grains} for {steps}"
        )));
    }
    Ok(t)
}

fn pair_median(a: &[f64], b: &[f64]) -> f64 {
    median(&a.iter().zip(b).map(|(x, y)| x / y).collect::<Vec<_>>())
}

/// One scene of [`PLAN`].
fn bench_scene(
    exe: &Path,
    work: &Path,
    (name, secs, target): (&str, f64, Target),
    runs: usize,
) -> Result<SceneThreads, StudyError> {
    let (grains, steps, csv) = prepare(work, name, secs)?;
    let dir = csv.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut rounds = Vec::new();
    let mut digest = String::new();
    let (mut used, mut plan) = (0, String::new());
    for r in 0..runs {
        let load = load_average();
        eprintln!("{name}: round {} of {runs} (load {load})", r + 1);
        let mut got = [0.0f64; 5];
        // the five runs in an order that rotates with the round
        for k in 0..5 {
            let which = (k + r) % 5;
            got[which] = match which {
                0 | 1 | 4 => {
                    let threads = if which == 0 { 1 } else { 2 };
                    let o = ours(exe, name, &csv, steps, threads, (false, which == 4))?;
                    if digest.is_empty() {
                        digest = o.final_state_digest.clone();
                    } else if o.final_state_digest != digest {
                        return Err(StudyError::external(
                            exe.display().to_string(),
                            format!(
                                "{name}: the final digest on --threads {threads} differs: {} against {digest}",
                                o.final_state_digest
                            ),
                        ));
                    }
                    if which == 1 {
                        used = o.threads_used;
                    }
                    o.loop_seconds
                }
                2 => lammps(&dir, 1, steps, grains)?,
                _ => lammps(&dir, 2, steps, grains)?,
            };
        }
        rounds.push(Round {
            load_average: load,
            ours_1: got[0],
            ours_2: got[1],
            ours_2_equal: got[4],
            lammps_1: got[2],
            lammps_2: got[3],
        });
    }
    if used < 2 {
        plan = crate::engine::ThreadPlan::new(2, grains, false).to_string();
    }
    let col = |f: fn(&Round) -> f64| rounds.iter().map(f).collect::<Vec<_>>();
    let (o1, o2, o2e, l1, l2) = (
        col(|r| r.ours_1),
        col(|r| r.ours_2),
        col(|r| r.ours_2_equal),
        col(|r| r.lammps_1),
        col(|r| r.lammps_2),
    );
    let what = |m: &str| format!("{name}: median {m}");
    let ours_speed_up = check_figure(&what("our speed-up"), pair_median(&o1, &o2))?;
    let lammps_speed_up = check_figure(&what("LAMMPS speed-up"), pair_median(&l1, &l2))?;
    let meets_target = match target {
        Target::SpeedUp(s) => ours_speed_up >= s,
        Target::NotSlower(s) => 1.0 / ours_speed_up <= s,
    };
    Ok(SceneThreads {
        scene: name.into(),
        grains,
        steps,
        ours_threads_used: used,
        ours_plan: plan,
        median_ours_1: check_figure(&what("ours 1"), median(&o1))?,
        median_ours_2: check_figure(&what("ours 2"), median(&o2))?,
        median_ours_2_equal: check_figure(&what("ours 2, equal split"), median(&o2e))?,
        median_lammps_1: check_figure(&what("LAMMPS 1"), median(&l1))?,
        median_lammps_2: check_figure(&what("LAMMPS 2"), median(&l2))?,
        ours_speed_up,
        ours_speed_up_equal: pair_median(&o1, &o2e),
        balance_gain: pair_median(&o2e, &o2),
        lammps_speed_up,
        ours_2_over_lammps_2: pair_median(&l2, &o2),
        target,
        meets_target,
        final_state_digest: digest,
        rounds,
    })
}

/// One point of [`CURVE`].
fn bench_point(
    exe: &Path,
    work: &Path,
    (name, secs): (&str, f64),
    runs: usize,
) -> Result<CurvePoint, StudyError> {
    let (grains, steps, csv) = prepare(work, name, secs)?;
    let (mut one, mut two, mut loads) = (Vec::new(), Vec::new(), Vec::new());
    for r in 0..runs {
        let load = load_average();
        eprintln!("curve {name}: pair {} of {runs} (load {load})", r + 1);
        let order = if r % 2 == 0 { [1, 2] } else { [2, 1] };
        let mut got = [0.0; 2];
        let mut digests = Vec::new();
        for t in order {
            let o = ours(exe, name, &csv, steps, t, (true, false))?;
            got[t - 1] = o.loop_seconds;
            digests.push(o.final_state_digest);
        }
        if digests[0] != digests[1] {
            return Err(StudyError::external(
                exe.display().to_string(),
                format!("{name}: 1 and 2 threads end on different digests"),
            ));
        }
        one.push(got[0]);
        two.push(got[1]);
        loads.push(load);
    }
    let speed_up = check_figure(&format!("curve {name}"), pair_median(&one, &two))?;
    Ok(CurvePoint {
        scene: name.into(),
        grains,
        steps,
        one,
        two,
        loads,
        speed_up,
    })
}

/// `mpirun --version`'s first line.
fn mpirun_version() -> Result<String, StudyError> {
    let out = Command::new("mpirun")
        .arg("--version")
        .output()
        .map_err(|e| {
            ext(format!(
                "cannot start `mpirun` (Debian: apt-get install openmpi-bin): {e}"
            ))
        })?;
    Ok(String::from_utf8_lossy(&out.stdout)
        .lines()
        .next()
        .unwrap_or("mpirun")
        .trim()
        .to_string())
}

/// The whole benchmark (children `exe --child ...`, scratch files in the system's temporary
/// directory, removed afterwards). Progress on stderr.
pub fn run(exe: &Path, cfg: &Config) -> Result<Report, StudyError> {
    if cfg.runs < 3 {
        return Err(StudyError::invalid(
            format!("--runs {}", cfg.runs),
            "must be in 3..=100",
        ));
    }
    let (lo, hi) = super::SCALE_RANGE;
    if !(cfg.scale.is_finite() && (lo..=hi).contains(&cfg.scale)) {
        return Err(StudyError::invalid(
            format!("--scale {}", cfg.scale),
            format!("must be a finite number in {lo}..={hi}"),
        ));
    }
    if !crate::interop::crosscheck::lammps_available() {
        return Err(ext(
            "cannot start LAMMPS (`lmp -h` failed); install Debian's lammps package",
        ));
    }
    let mpi = mpirun_version()?;
    let work = std::env::temp_dir().join(format!("bench_threads_{}", std::process::id()));
    create_dir(&work)?;
    let before = load_average();
    let result = (|| {
        let mut scenes = Vec::new();
        for (name, secs, target) in PLAN {
            scenes.push(bench_scene(
                exe,
                &work,
                (name, secs * cfg.scale, target),
                cfg.runs,
            )?);
        }
        let mut curve = Vec::new();
        if !cfg.no_curve {
            for (name, secs) in CURVE {
                curve.push(bench_point(exe, &work, (name, secs * cfg.scale), cfg.runs)?);
            }
        }
        Ok::<_, StudyError>((scenes, curve))
    })();
    let _ = std::fs::remove_dir_all(&work);
    let (scenes, curve) = result?;
    Ok(Report {
        what: "loop times (set-up excluded: LAMMPS `Loop time`, ours the `Simulation::run` call) from the same settled state for the same steps, each run in its own process, the order rotating from round to round: ours on --threads 1, --threads 2 (the engine's plan decides how many it uses; the grains shared by the members' measured speed) and --threads 2 with an equal split, LAMMPS serial and on `mpirun -np 2 --bind-to none` (OMP_NUM_THREADS=1); speed-up = median over the rounds of loop(1) / loop(2). Curve: ours on exactly 1 and exactly 2 threads, alternating pairs".into(),
        command: cfg.command.clone(),
        machine: format!(
            "{} logical CPUs, shared (see the load averages: a speed-up measured while the second core is busy is not the engine's)",
            logical_cpus()
        ),
        lammps: format!("{} (Debian package); {mpi}", lammps_version()),
        load_average_before: before,
        load_average_after: load_average(),
        scenes,
        curve,
    })
}

/// The child's measurement (see [`super::lammps::child`]).
pub fn child(spec: &str) -> Result<String, StudyError> {
    super::lammps::child(spec)
}

impl Report {
    /// The console table.
    pub fn lines(&self) -> Vec<String> {
        let mut out = vec![format!(
            "{:<26} {:>6} {:>6} {:>9} {:>9} {:>7} {:>9} {:>9} {:>7} {:>9}  target",
            "scene",
            "grains",
            "steps",
            "ours 1",
            "ours 2",
            "x",
            "LAMMPS 1",
            "LAMMPS 2",
            "x",
            "ours/LMP"
        )];
        for s in &self.scenes {
            let target = match s.target {
                Target::SpeedUp(t) => format!(">= {t:.1}x"),
                Target::NotSlower(t) => format!("loop(2) <= {t:.1} loop(1)"),
            };
            out.push(format!(
                "{:<26} {:>6} {:>6} {:>8.3}s {:>8.3}s {:>6.2}x {:>8.3}s {:>8.3}s {:>6.2}x {:>8.2}x  {target}: {}{}",
                s.scene,
                s.grains,
                s.steps,
                s.median_ours_1,
                s.median_ours_2,
                s.ours_speed_up,
                s.median_lammps_1,
                s.median_lammps_2,
                s.lammps_speed_up,
                s.ours_2_over_lammps_2,
                if s.meets_target { "met" } else { "NOT met" },
                if s.ours_threads_used < 2 {
                    format!(" ({})", s.ours_plan)
                } else {
                    String::new()
                }
            ));
        }
        for p in &self.curve {
            out.push(format!(
                "curve {:<26} {:>6} grains: exactly 2 threads {:.2}x one (median of {} pairs)",
                p.scene,
                p.grains,
                p.speed_up,
                p.one.len()
            ));
        }
        for s in &self.scenes {
            out.push(format!(
                "{:<26} equal split on 2 threads: {:.3}s, {:.2}x one thread; the measured balance is {:.2}x faster (median of pairs)",
                s.scene, s.median_ours_2_equal, s.ours_speed_up_equal, s.balance_gain
            ));
        }
        out.push(format!(
            "load average before: {}; after: {}",
            self.load_average_before, self.load_average_after
        ));
        out
    }

    /// Write the report as pretty JSON to `out`, atomically.
    pub fn write(&self, out: &Path) -> Result<(), StudyError> {
        crate::util::fs::write_json_atomic(out, self)?;
        Ok(())
    }

    /// The speed-up figure: per scene ours and LAMMPS against threads, and the curve against
    /// the grains.
    pub fn figure(&self, png: &Path) -> Result<(), StudyError> {
        let mut left = Figure::new(
            "speed-up of one run on 2 threads",
            "threads (MPI ranks for LAMMPS)",
            "loop(1) / loop(threads)",
        );
        left.x_range = Some((0.9, 2.1));
        left.h_lines = vec![1.0, 2.0];
        for (i, s) in self.scenes.iter().enumerate() {
            left = left
                .with(
                    Series::line_scatter(
                        format!("ours {} ({})", s.scene, s.grains),
                        vec![(1.0, 1.0), (2.0, s.ours_speed_up)],
                    )
                    .with_color(palette(i)),
                )
                .with(
                    Series::scatter(
                        format!("ours {}, equal split", s.scene),
                        vec![(2.0, s.ours_speed_up_equal)],
                    )
                    .with_color(palette(i)),
                )
                .with(
                    Series::scatter(
                        format!("LAMMPS {}", s.scene),
                        vec![(1.0, 1.0), (2.0, s.lammps_speed_up)],
                    )
                    .with_color(palette(i)),
                );
        }
        let mut right = Figure::new(
            "ours on exactly 2 threads against the size",
            "grains",
            "loop(1 thread) / loop(2 threads)",
        )
        .log_axes(true, false);
        right.h_lines = vec![1.0];
        right = right.with(Series::line_scatter(
            "ours, 2 threads",
            self.curve
                .iter()
                .map(|p| (p.grains as f64, p.speed_up))
                .collect(),
        ));
        let figs = if self.curve.is_empty() {
            vec![left]
        } else {
            vec![left, right]
        };
        save_panels_png(&figs, figs.len(), png, 640 * figs.len() as u32, 480)?;
        Ok(())
    }
}
