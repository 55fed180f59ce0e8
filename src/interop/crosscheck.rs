//! Trajectory cross-check against LAMMPS: run our engine and `lmp` from the identical initial
//! state (the deck of [`crate::interop::lammps`]) and compare unwrapped positions, velocities and angular
//! velocities frame by frame.
//!
//! Besides the trajectory comparison ([`trajectory`]) this module holds the controls and
//! statistics of `drift crosscheck`:
//! - [`self_divergence`]: our engine against itself with one grain's x moved by one ulp. When
//!   the two codes differ only through summation order, chaos amplifies rounding at the same
//!   rate in both comparisons, and agreement with LAMMPS must hold up to the horizon where the
//!   self-divergence reaches [`CHAOS_THRESHOLD`] ([`ChaosCheck::agreement_holds`]).
//! - [`our_samples`], [`lammps_samples`], [`compare_stats`]: long runs of both codes sampled
//!   every K steps (variance of Vx_cm, kinetic energy, coordination number, normal and
//!   tangential force of the bottom plate) compared with block-averaged standard errors.

use crate::build::{sim_config, BuildOptions};
use crate::engine::{Needs, Simulation};
use crate::interop::lammps::{
    bottom_wall, deck, deck_with, read_dump, Deck, DeckExtras, DeckOptions,
};
use crate::model::state::State;
use crate::scene::ValidScene;
use crate::util::error::RunError;
use crate::util::stats::{block_average, mean, Estimate};
use serde::Serialize;
use std::path::Path;
use std::process::Command;

/// Positions differing by more than this are reported as the first divergence, m.
pub const DIVERGENCE_THRESHOLD: f64 = 1e-9;

/// Horizon of the chaos control: the step where a difference first exceeds this, m.
pub const CHAOS_THRESHOLD: f64 = 1e-10;

/// Result of a trajectory comparison.
#[derive(Debug, Clone, Serialize)]
pub struct TrajectoryCheck {
    pub steps: u64,
    pub every: u64,
    pub grains: usize,
    pub max_position_diff: f64,
    pub max_velocity_diff: f64,
    pub max_angular_velocity_diff: f64,
    /// First compared step where some position differs by more than [`DIVERGENCE_THRESHOLD`].
    pub first_step_over_threshold: Option<u64>,
    /// (step, largest position difference) for every compared frame.
    pub position_diff_series: Vec<(u64, f64)>,
}

/// Whether a LAMMPS binary `lmp` can be started.
pub fn lammps_available() -> bool {
    Command::new("lmp")
        .arg("-h")
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false)
}

/// Run both engines for `steps` from `state` and compare every `every` steps; LAMMPS runs in
/// `work` (created).
pub fn trajectory(
    scene: &ValidScene,
    state: &State,
    steps: u64,
    every: u64,
    work: &Path,
) -> Result<TrajectoryCheck, RunError> {
    std::fs::create_dir_all(work).map_err(|e| RunError::io(work, e))?;
    let d = deck(
        scene,
        state,
        "crosscheck",
        &DeckOptions {
            steps,
            dump_every: every,
            data_file: "data.lmp".into(),
            dump_file: "dump.lammpstrj".into(),
        },
    )?;
    run_lammps(&d, work)?;
    let text = std::fs::read_to_string(work.join("dump.lammpstrj"))
        .map_err(|e| RunError::io(&work.join("dump.lammpstrj"), e))?;
    let frames = read_dump(&text).map_err(|m| RunError::Io {
        file: work.join("dump.lammpstrj").display().to_string(),
        message: m,
    })?;
    let cfg = sim_config(scene, state, &BuildOptions::default());
    let mut sim = Simulation::new(state.clone(), cfg)?;
    let per = sim.geom.periods();
    let mut res = TrajectoryCheck {
        steps,
        every,
        grains: state.len(),
        max_position_diff: 0.0,
        max_velocity_diff: 0.0,
        max_angular_velocity_diff: 0.0,
        first_step_over_threshold: None,
        position_diff_series: Vec::new(),
    };
    for f in &frames {
        if f.step < sim.step {
            continue;
        }
        sim.run(f.step - sim.step)?;
        let s = &sim.state;
        let mut dx = 0.0f64;
        for (k, (id, row)) in f.rows.iter().enumerate() {
            // columns after id: radius xu yu zu vx vy vz omegax omegay omegaz
            if row.len() < 10 || s.id[k] != *id {
                return Err(RunError::Io {
                    file: "dump.lammpstrj".into(),
                    message: format!("unexpected row for atom {id} at step {}", f.step),
                });
            }
            let u = s.unwrapped(k, per);
            for a in 0..3 {
                dx = dx.max((u[a] - row[1 + a]).abs());
                res.max_velocity_diff = res.max_velocity_diff.max((s.vel[k][a] - row[4 + a]).abs());
                res.max_angular_velocity_diff = res
                    .max_angular_velocity_diff
                    .max((s.omega[k][a] - row[7 + a]).abs());
            }
        }
        res.max_position_diff = res.max_position_diff.max(dx);
        if dx > DIVERGENCE_THRESHOLD && res.first_step_over_threshold.is_none() {
            res.first_step_over_threshold = Some(f.step);
        }
        res.position_diff_series.push((f.step, dx));
    }
    Ok(res)
}

/// Write `d` into `work` (created) as `in.lammps` and `data.lmp` and run `lmp` there.
pub fn run_lammps(d: &Deck, work: &Path) -> Result<(), RunError> {
    std::fs::create_dir_all(work).map_err(|e| RunError::io(work, e))?;
    std::fs::write(work.join("in.lammps"), &d.input).map_err(|e| RunError::io(work, e))?;
    std::fs::write(work.join("data.lmp"), &d.data).map_err(|e| RunError::io(work, e))?;
    let out = Command::new("lmp")
        .args(["-in", "in.lammps", "-log", "log.lammps", "-screen", "none"])
        .current_dir(work)
        .output()
        .map_err(|e| RunError::Io {
            file: "lmp".into(),
            message: format!("cannot start LAMMPS: {e}"),
        })?;
    if !out.status.success() {
        let log = std::fs::read_to_string(work.join("log.lammps")).unwrap_or_default();
        return Err(RunError::Io {
            file: "lmp".into(),
            message: format!(
                "LAMMPS failed ({}): {}",
                out.status,
                log.lines().rev().take(5).collect::<Vec<_>>().join(" | ")
            ),
        });
    }
    Ok(())
}

/// First step of `series` whose value exceeds `threshold`.
pub fn first_over(series: &[(u64, f64)], threshold: f64) -> Option<u64> {
    series.iter().find(|p| p.1 > threshold).map(|p| p.0)
}

/// Exponential growth rate of a divergence series, 1/s: least-squares slope of `ln d` against
/// time over the frames with `lo < d < hi` (the exponential regime, between rounding noise and
/// saturation). `None` with fewer than three such frames.
pub fn growth_rate(series: &[(u64, f64)], dt: f64, lo: f64, hi: f64) -> Option<f64> {
    let (t, l): (Vec<f64>, Vec<f64>) = series
        .iter()
        .filter(|p| p.1 > lo && p.1 < hi)
        .map(|p| (p.0 as f64 * dt, p.1.ln()))
        .unzip();
    if t.len() < 3 {
        return None;
    }
    crate::util::stats::linear_fit(&t, &l).map(|f| f.slope)
}

/// Band of differences over which [`growth_rate`] fits the exponential regime, m.
pub const GROWTH_BAND: (f64, f64) = (1e-13, 1e-7);

/// The next f64 above `x` (finite `x`).
fn next_up(x: f64) -> f64 {
    if x == 0.0 {
        f64::from_bits(1)
    } else if x > 0.0 {
        f64::from_bits(x.to_bits() + 1)
    } else {
        f64::from_bits(x.to_bits() - 1)
    }
}

/// `state` with grain index 0's x moved up by one ulp (the perturbation of the chaos control).
pub fn perturb_one_ulp(state: &State) -> State {
    perturb_grain_one_ulp(state, 0)
}

/// `state` with grain index `k`'s x moved up by one ulp.
pub fn perturb_grain_one_ulp(state: &State, k: usize) -> State {
    let mut p = state.clone();
    p.pos[k][0] = next_up(p.pos[k][0]);
    p
}

/// Largest difference of unwrapped positions between two runs of the same grains, m.
fn max_position_diff(a: &Simulation, b: &Simulation) -> f64 {
    let per = a.geom.periods();
    let mut d = 0.0f64;
    for k in 0..a.state.len() {
        let (u, v) = (a.state.unwrapped(k, per), b.state.unwrapped(k, per));
        for ax in 0..3 {
            d = d.max((u[ax] - v[ax]).abs());
        }
    }
    d
}

/// Our engine against itself with one grain's x moved up by one ulp.
#[derive(Debug, Clone, Serialize)]
pub struct SelfDivergence {
    /// Id of the perturbed grain.
    pub perturbed_grain: u32,
    /// Its x before and after the perturbation, m.
    pub x_before: f64,
    pub x_after: f64,
    /// First compared step where the positions differ by more than [`CHAOS_THRESHOLD`].
    pub first_step_over_1e10: Option<u64>,
    /// First compared step over [`DIVERGENCE_THRESHOLD`].
    pub first_step_over_1e9: Option<u64>,
    /// (step, largest position difference) for every compared frame.
    pub position_diff_series: Vec<(u64, f64)>,
}

/// Run our engine twice from `state`, the second time with grain index 0's x moved up by one
/// ulp, and compare unwrapped positions at step 0 and every `every` steps up to `steps`.
pub fn self_divergence(
    scene: &ValidScene,
    state: &State,
    steps: u64,
    every: u64,
) -> Result<SelfDivergence, RunError> {
    self_divergence_of(scene, state, 0, steps, every)
}

/// [`self_divergence`] with grain index `k` perturbed instead of grain index 0.
pub fn self_divergence_of(
    scene: &ValidScene,
    state: &State,
    k: usize,
    steps: u64,
    every: u64,
) -> Result<SelfDivergence, RunError> {
    if k >= state.len() {
        return Err(RunError::Io {
            file: "(self-divergence)".into(),
            message: format!("grain index {k} out of range ({} grains)", state.len()),
        });
    }
    let every = every.max(1);
    let cfg = sim_config(scene, state, &BuildOptions::default());
    let mut a = Simulation::new(state.clone(), cfg.clone())?;
    let pert = perturb_grain_one_ulp(state, k);
    let (x_before, x_after) = (state.pos[k][0], pert.pos[k][0]);
    let mut b = Simulation::new(pert, cfg)?;
    let mut series = vec![(0, max_position_diff(&a, &b))];
    // the frames of a LAMMPS dump every `every` steps: multiples of `every` up to `steps`
    while a.step + every <= steps {
        a.run(every)?;
        b.run(every)?;
        series.push((a.step, max_position_diff(&a, &b)));
    }
    Ok(SelfDivergence {
        perturbed_grain: state.id[k],
        x_before,
        x_after,
        first_step_over_1e10: first_over(&series, CHAOS_THRESHOLD),
        first_step_over_1e9: first_over(&series, DIVERGENCE_THRESHOLD),
        position_diff_series: series,
    })
}

/// The chaos control: ours against LAMMPS and ours against ours (one ulp) over one horizon.
#[derive(Debug, Clone, Serialize)]
pub struct ChaosCheck {
    /// First compared step where ours and LAMMPS differ by more than [`CHAOS_THRESHOLD`].
    pub lammps_first_step_over_1e10: Option<u64>,
    /// The same for the one-ulp self-divergence.
    pub self_first_step_over_1e10: Option<u64>,
    /// Largest ours-vs-LAMMPS position difference before the self-divergence horizon, m.
    pub lammps_max_diff_before_self_horizon: f64,
    /// Whether agreement with LAMMPS (within [`CHAOS_THRESHOLD`]) holds at every compared step
    /// before the self-divergence reaches [`CHAOS_THRESHOLD`] (false when it never does within
    /// the horizon and LAMMPS diverges, or when the frames differ).
    pub agreement_holds: bool,
    /// Growth rates of `ln(position difference)` over [`GROWTH_BAND`], 1/s.
    pub lammps_growth_rate: Option<f64>,
    pub self_growth_rate: Option<f64>,
}

/// Compare the two divergences (same frames: same `steps` and `every`).
pub fn chaos_check(lmp: &TrajectoryCheck, own: &SelfDivergence, dt: f64) -> ChaosCheck {
    let sh = own.first_step_over_1e10;
    let horizon = sh.unwrap_or(u64::MAX);
    let before = lmp
        .position_diff_series
        .iter()
        .filter(|p| p.0 < horizon)
        .map(|p| p.1)
        .fold(0.0, f64::max);
    let same_frames = lmp.position_diff_series.len() == own.position_diff_series.len();
    ChaosCheck {
        lammps_first_step_over_1e10: first_over(&lmp.position_diff_series, CHAOS_THRESHOLD),
        self_first_step_over_1e10: sh,
        lammps_max_diff_before_self_horizon: before,
        agreement_holds: same_frames && before <= CHAOS_THRESHOLD,
        lammps_growth_rate: growth_rate(
            &lmp.position_diff_series,
            dt,
            GROWTH_BAND.0,
            GROWTH_BAND.1,
        ),
        self_growth_rate: growth_rate(&own.position_diff_series, dt, GROWTH_BAND.0, GROWTH_BAND.1),
    }
}

/// Samples of the statistics, one per sampled step (step 0 excluded).
#[derive(Debug, Clone, Default, Serialize)]
pub struct Samples {
    pub step: Vec<u64>,
    /// Centre-of-mass velocity x, m/s.
    pub vx_cm: Vec<f64>,
    /// Translational kinetic energy, J.
    pub kinetic_energy: Vec<f64>,
    /// Mean number of grain-grain contacts per grain (2 contacts / N).
    pub coordination: Vec<f64>,
    /// Total normal force of the bottom plate on the grains (along its normal), N.
    pub bottom_normal_force: Vec<f64>,
    /// Magnitude of the total tangential force of the bottom plate on the grains, N.
    pub bottom_tangential_force: Vec<f64>,
}

/// Number of grain-grain contacts (overlap > 0) in the current state.
fn contacts(sim: &Simulation) -> usize {
    let s = &sim.state;
    let mut n = 0;
    for (p, &[i, j]) in sim.nl.pairs.iter().enumerate() {
        let (i, j) = (i as usize, j as usize);
        let sh = sim.nl.shift[p];
        let mut d2 = 0.0;
        for a in 0..3 {
            let d = s.pos[i][a] - (s.pos[j][a] + sh[a]);
            d2 += d * d;
        }
        let r = s.radius[i] + s.radius[j];
        if d2 < r * r {
            n += 1;
        }
    }
    n
}

fn bottom_index(scene: &ValidScene, file: &str) -> Result<(usize, usize), RunError> {
    let b = bottom_wall(scene).ok_or_else(|| crate::util::error::SceneError::Unsupported {
        file: file.to_string(),
        message: "statistics need a bottom plate (a wall whose normal points against gravity)"
            .into(),
    })?;
    Ok((b, scene.walls()[b].axis))
}

/// Run our engine from `state` for `steps`, sampling every `every` steps.
pub fn our_samples(
    scene: &ValidScene,
    state: &State,
    file: &str,
    steps: u64,
    every: u64,
) -> Result<Samples, RunError> {
    let every = every.max(1);
    let (b, axis) = bottom_index(scene, file)?;
    let cfg = sim_config(scene, state, &BuildOptions::default());
    let mut sim = Simulation::new(state.clone(), cfg)?;
    let n = state.len() as f64;
    let mut out = Samples::default();
    while sim.step + every <= steps {
        sim.run(every - 1)?;
        sim.set_needs(Needs::WALL_FORCES);
        sim.run(1)?;
        sim.set_needs(Needs::NONE);
        let (_, v) = crate::observe::centre_of_mass(&sim);
        let wf = sim.wall_forces()[b];
        let f: Vec<f64> = (0..3).map(|a| wf.normal[a] + wf.tangential[a]).collect();
        let ft: f64 = (0..3)
            .filter(|&a| a != axis)
            .map(|a| f[a] * f[a])
            .sum::<f64>()
            .sqrt();
        out.step.push(sim.step);
        out.vx_cm.push(v[0]);
        out.kinetic_energy
            .push(crate::observe::kinetic_energy(&sim));
        out.coordination.push(2.0 * contacts(&sim) as f64 / n);
        out.bottom_normal_force.push(f[axis]);
        out.bottom_tangential_force.push(ft);
    }
    Ok(out)
}

/// Run LAMMPS from `state` for `steps` in `work`, sampling the same quantities every `every`
/// steps with the deck's statistics output ([`DeckExtras`]).
pub fn lammps_samples(
    scene: &ValidScene,
    state: &State,
    file: &str,
    steps: u64,
    every: u64,
    work: &Path,
) -> Result<Samples, RunError> {
    let every = every.max(1);
    let (_, axis) = bottom_index(scene, file)?;
    let d = deck_with(
        scene,
        state,
        file,
        &DeckOptions {
            steps,
            dump_every: 0,
            data_file: "data.lmp".into(),
            dump_file: "dump.lammpstrj".into(),
        },
        &DeckExtras {
            stats_every: every,
            stats_file: "stats.txt".into(),
        },
    )?;
    run_lammps(&d, work)?;
    let path = work.join("stats.txt");
    let text = std::fs::read_to_string(&path).map_err(|e| RunError::io(&path, e))?;
    let bad = |line: usize, m: &str| RunError::Io {
        file: path.display().to_string(),
        message: format!("line {line}: {m}"),
    };
    let n = state.len() as f64;
    let mut out = Samples::default();
    for (ln, l) in text.lines().enumerate() {
        let l = l.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let mut it = l.split_whitespace();
        let step: u64 = it
            .next()
            .and_then(|x| x.parse().ok())
            .ok_or_else(|| bad(ln + 1, "bad step"))?;
        let v: Vec<f64> = it
            .map(|x| x.parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| bad(ln + 1, &e.to_string()))?;
        if v.len() != crate::interop::lammps::STATS_COLUMNS.len() {
            return Err(bad(
                ln + 1,
                &format!(
                    "{} values, expected {}",
                    v.len(),
                    crate::interop::lammps::STATS_COLUMNS.len()
                ),
            ));
        }
        if step == 0 {
            continue;
        }
        let f = [v[3], v[4], v[5]];
        let ft: f64 = (0..3)
            .filter(|&a| a != axis)
            .map(|a| f[a] * f[a])
            .sum::<f64>()
            .sqrt();
        out.step.push(step);
        out.vx_cm.push(v[0]);
        out.kinetic_energy.push(v[1]);
        out.coordination.push(v[2] / n);
        out.bottom_normal_force.push(f[axis]);
        out.bottom_tangential_force.push(ft);
    }
    Ok(out)
}

/// One statistic of both codes side by side.
#[derive(Debug, Clone, Serialize)]
pub struct StatRow {
    pub name: String,
    pub unit: String,
    /// Block-averaged estimate from our engine.
    pub ours: Estimate,
    /// The same from LAMMPS.
    pub lammps: Estimate,
    /// `|ours - lammps| / |lammps|`.
    pub relative_difference: f64,
    /// `sqrt(se_ours^2 + se_lammps^2)`.
    pub combined_stderr: f64,
    /// Within 10% or within the combined standard error (one sigma).
    pub agree: bool,
}

/// Relative tolerance of the statistical comparison (issue: within 10%).
pub const STAT_RELATIVE_TOLERANCE: f64 = 0.10;

/// Variance of a series as the mean of its squared deviations from the overall mean, with the
/// block standard error of that mean.
fn variance_estimate(x: &[f64], block_len: usize) -> Estimate {
    let m = mean(x);
    let sq: Vec<f64> = x.iter().map(|v| (v - m) * (v - m)).collect();
    block_average(&sq, block_len)
}

/// Compare the statistics of two runs with `blocks` blocks each (block standard errors).
pub fn compare_stats(ours: &Samples, lmp: &Samples, blocks: usize) -> Vec<StatRow> {
    let blocks = blocks.max(2);
    let bl = |x: &[f64]| (x.len() / blocks).max(1);
    let row = |name: &str, unit: &str, a: Estimate, b: Estimate| {
        let rel = (a.mean - b.mean).abs() / b.mean.abs();
        let se = (a.stderr * a.stderr + b.stderr * b.stderr).sqrt();
        StatRow {
            name: name.into(),
            unit: unit.into(),
            ours: a,
            lammps: b,
            relative_difference: rel,
            combined_stderr: se,
            agree: rel <= STAT_RELATIVE_TOLERANCE || (a.mean - b.mean).abs() <= se,
        }
    };
    let mean_row = |name: &str, unit: &str, a: &[f64], b: &[f64]| {
        row(name, unit, block_average(a, bl(a)), block_average(b, bl(b)))
    };
    vec![
        row(
            "variance of Vx_cm",
            "m^2/s^2",
            variance_estimate(&ours.vx_cm, bl(&ours.vx_cm)),
            variance_estimate(&lmp.vx_cm, bl(&lmp.vx_cm)),
        ),
        mean_row(
            "mean kinetic energy",
            "J",
            &ours.kinetic_energy,
            &lmp.kinetic_energy,
        ),
        mean_row(
            "mean coordination number",
            "1",
            &ours.coordination,
            &lmp.coordination,
        ),
        mean_row(
            "mean normal force of the bottom plate",
            "N",
            &ours.bottom_normal_force,
            &lmp.bottom_normal_force,
        ),
        mean_row(
            "mean tangential force of the bottom plate (magnitude of the total)",
            "N",
            &ours.bottom_tangential_force,
            &lmp.bottom_tangential_force,
        ),
    ]
}
