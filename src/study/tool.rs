//! The commands of the general `drift` tool, as library calls: the scene check's report, a run
//! with the command line's overrides, resume, and the LAMMPS and LIGGGHTS decks (the
//! cross-check is [`crate::interop::crosscheck_report`]). Each returns what the tool prints;
//! progress goes to stderr. The library installs no signal handler: a program that wants
//! Ctrl-C to checkpoint and stop passes a flag its handler sets (`RunCommand::cancel`, the
//! `stop` of [`resume`]).

use crate::build::{scene_info, BuildOptions, ProgressFn};
use crate::run::{project_outputs, FreeSpace, RunOptions, RunSummary, Runner};
use crate::scene::{load_scene, Scene};
use crate::util::error::{RunError, SceneError};
use crate::util::fs::human_bytes;
use crate::util::limits::memory_limit;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// What `drift check` found.
#[derive(Debug)]
pub struct CheckReport {
    /// The report, one line each: grains, steps, dt against t_ray and the stability
    /// estimate, the active effects, the expected memory.
    pub lines: Vec<String>,
    /// Set when `drift run` would refuse the scene (dt above the stability estimate).
    pub refused: Option<SceneError>,
}

/// Validate the scene file `scene` and describe what will run.
pub fn check(scene: &Path) -> Result<CheckReport, RunError> {
    let s = load_scene(scene)?;
    let opts = BuildOptions {
        base_dir: scene.parent().map(|p| p.to_path_buf()),
        ..BuildOptions::default()
    };
    let i = scene_info(&s, &opts)?;
    let mut lines = vec![format!("scene: {}", scene.display())];
    lines.push(format!("grains: {}", i.grains));
    lines.push(format!(
        "steps: {} (dt = {:.4e} s, {:.4e} s simulated)",
        i.steps,
        i.dt,
        i.steps as f64 * i.dt
    ));
    lines.push(match i.t_ray {
        Some(t) => format!(
            "dt / t_ray: {:.4} (t_ray = {:.4e} s for the smallest grain)",
            i.dt / t,
            t
        ),
        None => "dt / t_ray: n/a (give grains.young and grains.poisson)".into(),
    });
    let verdict = if i.dt <= i.dt_stability {
        "ok"
    } else {
        "ABOVE: refused unless --force"
    };
    lines.push(if i.dt_stability > 0.0 && i.dt_stability.is_finite() {
        let ratio = i.dt / i.dt_stability;
        format!(
            "dt / stability estimate: {} ({verdict}; estimate {:.4e} s)",
            if ratio < 1e4 {
                format!("{ratio:.4}")
            } else {
                format!("{ratio:.4e}")
            },
            i.dt_stability
        )
    } else {
        format!(
            "dt / stability estimate: n/a ({verdict}; the estimate is {:e} s: a contact law overflows double precision)",
            i.dt_stability
        )
    });
    lines.push("active effects:".into());
    for e in &i.effects {
        lines.push(format!("  - {e}"));
    }
    let b = i.expected_bytes;
    lines.push(format!(
        "expected memory: {} ({} B per grain; limit {})",
        human_bytes(b),
        b / (i.grains.max(1) as u64),
        memory_limit()
    ));
    lines.extend(
        project_outputs(&s, i.grains, 0, i.steps, None)
            .lines()
            .into_iter()
            .map(|l| format!("outputs, {l}")),
    );
    let refused = (!(s.dt() <= i.dt_stability)).then(|| {
        SceneError::invalid(
            &scene.display().to_string(),
            "run.dt",
            crate::scene::num(s.dt()),
            format!(
                "must be <= the stability estimate {:.4e} s (pass --force to `drift run` to run anyway)",
                i.dt_stability
            ),
        )
    });
    Ok(CheckReport { lines, refused })
}

/// `drift run`: a scene with the command line's overrides.
#[derive(Clone)]
pub struct RunCommand {
    /// Scene file (TOML).
    pub scene: PathBuf,
    /// Output directory.
    pub out: PathBuf,
    /// Override of `run.seed`.
    pub seed: Option<u64>,
    /// Override of the duration, simulated seconds.
    pub time: Option<f64>,
    /// Override of the duration, steps.
    pub steps: Option<u64>,
    /// Threads inside the simulation (results are identical for any value).
    pub threads: usize,
    /// Run even if dt exceeds the stability estimate.
    pub force: bool,
    /// Replace a previous run in `out` (otherwise a non-empty `out` is refused).
    pub overwrite: bool,
    /// Run even when the projected outputs exceed the free space of the output directory's
    /// file system.
    pub ignore_free_space: bool,
    /// Progress bar.
    pub progress: bool,
    /// Set (by the program's Ctrl-C handler) to stop the pour or the settling; nothing is
    /// written then.
    pub cancel: Option<Arc<AtomicBool>>,
    /// Progress of the pour and the settling.
    pub build_progress: Option<ProgressFn>,
}

/// Run `cmd.scene` with its overrides into `cmd.out`.
pub fn run(cmd: &RunCommand) -> Result<RunSummary, RunError> {
    let file = cmd.scene.display().to_string();
    let mut s = Scene::from_file(&cmd.scene)?;
    if let Some(seed) = cmd.seed {
        s.run.seed = seed;
    }
    if let Some(t) = cmd.time {
        if !(t >= 0.0 && t.is_finite()) {
            return Err(SceneError::invalid(&file, "--time", t, "must be >= 0 s").into());
        }
        s.run.duration = crate::scene::Duration {
            steps: None,
            seconds: Some(t),
        };
    }
    if let Some(n) = cmd.steps {
        s.run.duration = crate::scene::Duration {
            steps: Some(n),
            seconds: None,
        };
    }
    let opts = RunOptions {
        out_dir: cmd.out.clone(),
        build: BuildOptions {
            threads: cmd.threads,
            force: cmd.force,
            base_dir: cmd.scene.parent().map(|p| p.to_path_buf()),
            cancel: cmd.cancel.clone(),
            progress: cmd.build_progress.clone(),
        },
        progress: cmd.progress,
        overwrite: cmd.overwrite,
    };
    eprintln!("building {} ...", cmd.scene.display());
    let mut r = Runner::create(s, &file, opts, free_space(cmd.ignore_free_space))?;
    eprintln!(
        "running {} grains for {} steps into {} on {}",
        r.sim.state.len(),
        r.end_step,
        cmd.out.display(),
        r.sim.thread_plan()
    );
    print_projection(&r);
    r.run()
}

fn free_space(ignore: bool) -> FreeSpace {
    if ignore {
        FreeSpace::Ignore
    } else {
        FreeSpace::Check
    }
}

/// The projected outputs and the free space, on stderr, before the first step.
fn print_projection(r: &Runner) {
    for l in r.projection.lines() {
        eprintln!("  {l}");
    }
    match r.free_bytes {
        Some(b) => eprintln!(
            "  free on the output's file system: {}{}",
            human_bytes(b),
            if r.projection.peak > b {
                " (LESS than the outputs need: running anyway, as --ignore-free-space asks)"
            } else {
                ""
            }
        ),
        None => eprintln!("  free on the output's file system: unknown (cannot be read)"),
    }
}

/// `drift resume`: continue from `checkpoint`, `steps` more steps or up to the planned end
/// (refused when the outputs would exceed the free space, unless `ignore_free_space`); stops
/// with a checkpoint when `stop` is set.
pub fn resume(
    checkpoint: &Path,
    steps: Option<u64>,
    progress: bool,
    ignore_free_space: bool,
    stop: Option<std::sync::Arc<AtomicBool>>,
) -> Result<RunSummary, RunError> {
    let mut r = Runner::resume_with(checkpoint, steps, progress, free_space(ignore_free_space))?;
    if let Some(flag) = stop {
        r.stop_on(flag);
    }
    eprintln!(
        "resuming at step {} up to step {} on {}",
        r.sim.step,
        r.end_step,
        r.sim.thread_plan()
    );
    print_projection(&r);
    r.run()
}

/// The two closing lines of a run: its size and speed, then the final-state digest (last, so
/// that scripts can read it with `tail -1`).
pub fn summary_lines(s: &RunSummary) -> [String; 2] {
    [
        format!(
            "grains: {}  steps: {}  simulated: {:.6} s  wall: {:.2} s  ({:.3e} particle-steps/s)",
            s.grains,
            s.steps,
            s.simulated_seconds,
            s.wall_seconds,
            s.grains as f64 * s.steps as f64 / s.wall_seconds.max(1e-12)
        ),
        format!("final-state-digest: {}", s.final_state_digest),
    ]
}

/// `drift lammps`: write `in.lammps` and `data.lmp` of the scene's initial state into `out`;
/// returns the line to print.
pub fn write_lammps_deck(
    scene: &Path,
    out: &Path,
    steps: Option<u64>,
    every: u64,
    force: bool,
) -> Result<String, RunError> {
    let file = scene.display().to_string();
    let (d, grains) = crate::interop::lammps::scene_deck(scene, &file, steps, every, force)?;
    std::fs::create_dir_all(out).map_err(|e| RunError::io(out, e))?;
    crate::run::write_atomic(&out.join("in.lammps"), d.input.as_bytes())?;
    crate::run::write_atomic(&out.join("data.lmp"), d.data.as_bytes())?;
    Ok(format!(
        "wrote {}/in.lammps and data.lmp ({grains} grains)",
        out.display()
    ))
}

/// `drift liggghts`: write the LIGGGHTS deck (input, data and one STL mesh per vibrating
/// plate) of the scene's initial state into `out`; returns the line to print.
pub fn write_liggghts_deck(
    scene: &Path,
    out: &Path,
    steps: Option<u64>,
    every: u64,
    force: bool,
) -> Result<String, RunError> {
    use crate::interop::liggghts;
    let file = scene.display().to_string();
    let (d, grains) = liggghts::scene_deck(scene, &file, steps, every, force)?;
    liggghts::write_deck(&d, out)?;
    let meshes: Vec<&str> = d.meshes.iter().map(|m| m.0.as_str()).collect();
    Ok(format!(
        "wrote {}/{} and {}{}{} ({grains} grains)",
        out.display(),
        liggghts::INPUT_FILE,
        liggghts::DATA_FILE,
        if meshes.is_empty() { "" } else { ", " },
        meshes.join(", ")
    ))
}
