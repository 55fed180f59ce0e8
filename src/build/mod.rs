//! From a [`ValidScene`] to a ready [`Simulation`]: the initial state built (explicit list, CSV
//! file, poured and settled, or a lattice, settled or not), every start-up check the scene's
//! validation could not do (the CSV file's grains, the settled packings, the time step against
//! the stability estimate of the radii present) done, and the engine configured from the
//! resolved walls and laws.
//!
//! [`build`] validates a [`Scene`] and builds it ([`build_valid`]); a caller that already holds
//! a [`ValidScene`] calls [`build_valid`], so a scene is validated once per built run.
//!
//! Random streams: the pouring builder draws from `Pcg64::new(seed, POUR_STREAM)` where `seed`
//! is `particles.pour_seed` or else `run.seed`; the hexagonal builder draws its initial
//! velocities from `Pcg64::new(seed, model::lattice::VELOCITY_STREAM)` where `seed` is
//! `particles.velocity_seed` or else `run.seed`; the list and CSV builders draw nothing.
//!
//! Long stages (the pour's insertion, the settling) report their progress to
//! [`BuildOptions::progress`] and stop with [`RunError::BuildInterrupted`] when
//! [`BuildOptions::cancel`] is set; the library installs no signal handler (the binaries do).

mod csv;
mod pack;

pub use csv::{read_csv, read_csv_capped, MAX_CSV_BYTES, MAX_CSV_LINE};
pub use pack::{POUR_CHUNK_GRAINS, POUR_STREAM, SETTLE_CHUNK_STEPS};

use crate::engine::{SimConfig, Simulation};
use crate::model::contact::stability_dt;
use crate::model::state::{sphere_mass, State};
use crate::model::surfaces::{effective_radius, Shape, SurfaceWall};
use crate::model::walls::Wall;
pub use crate::scene::start::{
    check_speeds, check_start, start_tolerance, START_OVERLAP_TOLERANCE, START_STEP_FRACTION,
};
use crate::scene::{num, rayleigh_time, Particles, Scene, Settle, ValidScene, AXES};
use crate::util::error::{RunError, SceneError};
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// A long stage of building.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BuildStage {
    /// Random insertion of the poured grains (`done` and `total` count grains).
    Pouring,
    /// Settling under gravity before t = 0 (`done` and `total` count steps).
    Settling,
}

impl BuildStage {
    /// What the stage does, for messages (`settling the initial packing`).
    pub fn describe(self) -> &'static str {
        match self {
            BuildStage::Pouring => "pouring the initial packing",
            BuildStage::Settling => "settling the initial packing",
        }
    }

    /// What `done` and `total` count.
    pub fn unit(self) -> &'static str {
        match self {
            BuildStage::Pouring => "grains",
            BuildStage::Settling => "steps",
        }
    }
}

/// Where a long stage of building is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BuildProgress {
    /// The stage.
    pub stage: BuildStage,
    /// Grains inserted or steps run so far.
    pub done: u64,
    /// Grains to insert or steps to run.
    pub total: u64,
}

/// A progress callback (called from the building thread, at least once at the start and once at
/// the end of each stage, and every [`SETTLE_CHUNK_STEPS`] steps or [`POUR_CHUNK_GRAINS`]
/// grains in between).
pub type ProgressFn = Arc<dyn Fn(BuildProgress) + Send + Sync>;

/// Largest number of threads inside one simulation (the claims' sweeps have the same bound):
/// more would spend the run creating threads, far beyond any machine's cores.
pub const MAX_THREADS: usize = 1024;

/// Refuse a thread count above [`MAX_THREADS`] (`file` names the scene).
pub fn check_threads(file: &str, threads: usize) -> Result<(), SceneError> {
    if threads > MAX_THREADS {
        return Err(SceneError::invalid(
            file,
            "--threads",
            threads,
            format!("must be in 0..={MAX_THREADS} (threads inside one simulation; 0 means 1)"),
        ));
    }
    Ok(())
}

/// Options that come from the caller rather than the scene.
#[derive(Clone, Default)]
pub struct BuildOptions {
    /// Threads inside one simulation (1 when 0).
    pub threads: usize,
    /// Run even when dt exceeds the stability estimate.
    pub force: bool,
    /// Directory the scene's relative paths refer to.
    pub base_dir: Option<std::path::PathBuf>,
    /// When set (for example by the binary's Ctrl-C handler), the pour and the settling stop
    /// at their next look at it with [`RunError::BuildInterrupted`].
    pub cancel: Option<Arc<AtomicBool>>,
    /// Progress of the pour and the settling.
    pub progress: Option<ProgressFn>,
}

impl std::fmt::Debug for BuildOptions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BuildOptions")
            .field("threads", &self.threads)
            .field("force", &self.force)
            .field("base_dir", &self.base_dir)
            .field("cancel", &self.cancel)
            .field("progress", &self.progress.as_ref().map(|_| "Fn"))
            .finish()
    }
}

/// What `drift check` reports about a scene.
#[derive(Debug, Clone)]
pub struct SceneInfo {
    /// Number of grains (a CSV file's counted by reading it).
    pub grains: usize,
    /// The physics in play, one line each.
    pub effects: Vec<String>,
    /// Time step, s.
    pub dt: f64,
    /// Rayleigh time of the smallest grain, s (when the scene gives `young` and `poisson`).
    pub t_ray: Option<f64>,
    /// Stability estimate of the time step ([`stability_estimate`]), s.
    pub dt_stability: f64,
    /// Steps of the run.
    pub steps: u64,
    /// Expected peak memory of a run, bytes ([`expected_memory`]).
    pub expected_bytes: u64,
}

/// The engine's walls. `settling` makes every wall static and drops the walls whose normal
/// points along gravity (the lids), as the pouring builder needs.
pub fn walls(scene: &ValidScene, settling: bool) -> Vec<Wall> {
    let g = scene.gravity();
    scene
        .walls()
        .iter()
        .filter(|w| !(settling && w.is_lid(g)))
        .map(|w| w.to_wall(settling))
        .collect()
}

/// The default skin: a fifth of the smallest diameter. A numerical choice only (it sets when the
/// neighbour list is rebuilt, not the physics); on cubic3d at Gamma = 10.5 it runs about 5%
/// faster than a tenth, and makes no measurable difference on quasi2d_random.
pub fn default_skin(rmin: f64) -> f64 {
    0.4 * rmin
}

/// Stability estimate of the scene's time step (see [`stability_dt`]) over every contact law in
/// use and every radius present, s. NaN when any law's estimate is not a number (a law whose
/// products overflow), which every comparison treats as refused.
pub fn stability_estimate(scene: &ValidScene, radii: &[f64]) -> f64 {
    let rho = scene.density();
    let f = scene.max_overlap_fraction();
    let gg = scene.grain_grain();
    let mut uniq: Vec<f64> = radii.to_vec();
    uniq.sort_by(f64::total_cmp);
    uniq.dedup();
    let mut best = f64::INFINITY;
    for (a, &ra) in uniq.iter().enumerate() {
        for &rb in &uniq[a..] {
            let (ma, mb) = (sphere_mass(ra, rho), sphere_mass(rb, rho));
            let reff = ra * rb / (ra + rb);
            let meff = ma * mb / (ma + mb);
            best = lower(best, stability_dt(&gg, reff, meff, f * ra.min(rb)));
        }
        for w in scene.walls() {
            best = lower(
                best,
                stability_dt(&w.coeffs, ra, sphere_mass(ra, rho), f * ra),
            );
        }
        for s in scene.surfaces() {
            let reff = effective_radius(ra, stiffest_curvature(&s.shape));
            best = lower(
                best,
                stability_dt(&s.coeffs, reff, sphere_mass(ra, rho), f * ra),
            );
        }
    }
    best
}

/// The smaller of two estimates, NaN if either is (`f64::min` would drop a NaN and let an
/// estimate that could not be computed pass).
fn lower(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.min(b)
    }
}

/// The curvature `rwall` of a curved wall (LAMMPS's convention, m) whose contact is the
/// stiffest: the concave `-2 Rc` of a cylinder, and `-2 min(Rlo, Rhi)` on a cone's side (the
/// effective radius `R rwall / (rwall + R)` grows as `|rwall|` shrinks towards `R`). Flat
/// (`0`) for a cone that is only a flat cap.
pub fn stiffest_curvature(shape: &Shape) -> f64 {
    match shape {
        Shape::Cylinder(c) => -2.0 * c.radius,
        Shape::Cone(c) if c.open.side => 0.0,
        Shape::Cone(c) => -2.0 * c.radius_lo.min(c.radius_hi),
    }
}

/// The engine's curved walls; `settling` makes them static.
pub fn surfaces(scene: &ValidScene, settling: bool) -> Vec<SurfaceWall> {
    scene
        .surfaces()
        .iter()
        .map(|s| s.to_surface(settling))
        .collect()
}

/// Everything `drift check` prints. Builds nothing, but reads a `csv` builder's file (relative
/// to `opts.base_dir`) and runs its start checks, so a bad file is reported here too.
pub fn scene_info(scene: &ValidScene, opts: &BuildOptions) -> Result<SceneInfo, SceneError> {
    let (grains, radii) = match scene.particles() {
        Particles::Csv(path) => {
            let st = read_scene_csv(scene, path, opts)?;
            (st.len(), st.radius)
        }
        // every other builder's count is known without building
        _ => (scene.grain_count().unwrap_or_default(), scene.radii()),
    };
    let g = scene.gravity();
    let gg = scene.grain_grain();
    let mut effects = vec![];
    if crate::scene::norm(g) > 0.0 {
        effects.push(format!("gravity {g:?} m/s^2"));
    }
    effects.push(format!(
        "grain-grain Hertz contact{}",
        if gg.frictional() {
            ", tangential history + Coulomb friction, torques and rotation"
        } else {
            ", frictionless (no tangential force, history or rotation)"
        }
    ));
    for w in scene.walls() {
        let motion = match &w.vibration {
            None => "static".to_string(),
            Some(v) => match (v.amplitude, v.gamma) {
                (Some(a), _) => format!("vibrating A = {a:.4e} m at {} Hz", v.frequency),
                (_, Some(g)) => format!("vibrating Gamma = {g} at {} Hz", v.frequency),
                _ => "vibrating".into(),
            },
        };
        effects.push(format!(
            "wall `{}` (normal {}, {}, {})",
            w.name,
            w.normal,
            if w.coeffs.frictional() {
                "frictional"
            } else {
                "frictionless"
            },
            motion
        ));
    }
    for s in scene.surfaces() {
        let motion = match &s.vibration {
            None => "static".to_string(),
            Some(v) => match (v.amplitude, v.gamma) {
                (Some(a), _) => format!("vibrating along z, A = {a:.4e} m at {} Hz", v.frequency),
                (_, Some(g)) => format!("vibrating along z, Gamma = {g} at {} Hz", v.frequency),
                _ => "vibrating".into(),
            },
        };
        let what = match s.shape {
            Shape::Cylinder(c) => format!("cylinder radius {:.4e} m around the z axis", c.radius),
            Shape::Cone(c) => format!(
                "cone radius {:.4e} m at z = {:.4e} m to {:.4e} m at z = {:.4e} m{}",
                c.radius_lo,
                c.lo,
                c.radius_hi,
                c.hi,
                match (c.open.lo, c.open.hi, c.open.side) {
                    (false, false, false) => String::new(),
                    (lo, hi, side) => format!(
                        ", open:{}{}{}",
                        if lo { " lo" } else { "" },
                        if hi { " hi" } else { "" },
                        if side { " side" } else { "" }
                    ),
                }
            ),
        };
        effects.push(format!(
            "curved wall `{}` ({what}, LAMMPS curvature, {}, {motion})",
            s.name,
            if s.coeffs.frictional() {
                "frictional"
            } else {
                "frictionless"
            },
        ));
    }
    let geom = scene.geom();
    for a in 0..3 {
        if geom.periodic[a] {
            effects.push(format!(
                "periodic along {} (L = {:.4e} m)",
                AXES[a],
                geom.hi[a] - geom.lo[a]
            ));
        }
    }
    let observables = &scene.output().observables;
    if !observables.is_empty() {
        effects.push(format!("observables: {}", observables.join(", ")));
    }
    let material = &scene.scene().grains;
    let rmin = radii.iter().cloned().reduce(f64::min);
    let t_ray = match (material.young, material.poisson, rmin) {
        (Some(y), Some(nu), Some(r)) => Some(rayleigh_time(r, scene.density(), y, nu)),
        _ => None,
    };
    Ok(SceneInfo {
        grains,
        effects,
        dt: scene.dt(),
        t_ray,
        dt_stability: stability_estimate(scene, &radii),
        steps: scene.steps(),
        expected_bytes: expected_memory(scene, grains, &radii),
    })
}

/// The expected peak memory of a run of `scene` with `grains` grains of radii `radii`, bytes
/// ([`crate::scene::memory::expected_bytes`]).
pub fn expected_memory(scene: &ValidScene, grains: usize, radii: &[f64]) -> u64 {
    let rmax = radii.iter().cloned().fold(0.0, f64::max);
    let g = scene.geom();
    let cells = if rmax > 0.0 {
        crate::scene::memory::box_cells(g.lo, g.hi, rmax)
    } else {
        1.0
    };
    crate::scene::memory::expected_bytes(
        grains as u64,
        scene.walls().len(),
        scene.surfaces().len(),
        cells,
    )
}

fn rel_path(base: &Option<std::path::PathBuf>, p: &Path) -> std::path::PathBuf {
    match base {
        Some(b) if p.is_relative() => b.join(p),
        _ => p.to_path_buf(),
    }
}

/// Read the `csv` builder's file (relative to `opts.base_dir`) and run the start checks and the
/// speed checks on its grains.
fn read_scene_csv(
    scene: &ValidScene,
    path: &Path,
    opts: &BuildOptions,
) -> Result<State, SceneError> {
    // the grains this scene may hold in the memory limit, so that the reading stops there
    let (cap, why) = crate::scene::memory::grain_cap(
        crate::scene::MAX_GRAINS,
        scene.walls().len(),
        scene.surfaces().len(),
    );
    let full = rel_path(&opts.base_dir, path);
    let st = read_csv_capped(&full, scene.density(), cap, &why).map_err(|e| match e {
        SceneError::Io { file: f, message } => SceneError::invalid(
            scene.file(),
            "particles.path",
            format!("{:?}", path.display().to_string()),
            format!("cannot read the CSV file {f}: {message}"),
        ),
        e => e,
    })?;
    check_start(scene, &st)?;
    check_speeds(scene, &st)?;
    Ok(st)
}

/// The start checks of a settled packing. A grain still above the box along the gravity axis
/// `axis` after settling means the settling was too short, and the message says so (naming
/// `particles.settle_time`); a grain that left through a side with no wall is named as such.
fn check_settled(
    scene: &ValidScene,
    st: &State,
    settle: Settle,
    axis: usize,
) -> Result<(), SceneError> {
    check_start(scene, st).map_err(|e| match e {
        SceneError::Outside {
            file,
            grain,
            field,
            coord,
            lo,
            hi,
            why,
        } => {
            let after = format!("after settling for {} s ({} steps)", num(settle.time), settle.steps);
            let (blo, bhi) = scene.between_walls();
            let up = -scene.gravity()[axis].signum();
            let k = st.id.iter().position(|&id| id == grain).unwrap_or(0);
            let (x, r) = (st.pos[k][axis], st.radius[k]);
            let above = if up > 0.0 { x + r > bhi[axis] } else { x - r < blo[axis] };
            if above {
                SceneError::invalid(
                    &file,
                    "particles.settle_time",
                    num(settle.time),
                    format!(
                        "{after}, {field} = {coord:?} m: grain id {grain} is {why} (allowed range [{lo:?}, {hi:?}] m): the packing has not come down into the box; raise particles.settle_time"
                    ),
                )
            } else {
                SceneError::Outside {
                    file,
                    grain,
                    field,
                    coord,
                    lo,
                    hi,
                    why: format!(
                        "{why} {after}: it left through a side with no wall (bound that axis with walls or make it periodic)"
                    ),
                }
            }
        }
        e => e,
    })
}

/// Build the initial state of a valid scene: the listed grains, the CSV file's (checked here),
/// the pour or the lattice, settled (and checked) when the scene asks for it.
pub fn initial_state(scene: &ValidScene, opts: &BuildOptions) -> Result<State, RunError> {
    let st = built_state(scene, opts)?;
    if scene.mirror_x() {
        // the exact mirror image of the built state about the periodic x cell
        let g = scene.geom();
        return Ok(crate::model::lattice::mirrored_x(
            &st,
            g.lo[0],
            g.hi[0] - g.lo[0],
        ));
    }
    Ok(st)
}

/// The poured builder's insertion alone (no settle, so it costs only the overlap tests): `Ok`
/// with the grains at rest where the pour places them, or the error naming the grain that
/// found no room (`particles.fill_fraction`); `None` for another builder.
pub fn pour_insertion(scene: &ValidScene) -> Option<Result<State, RunError>> {
    match scene.particles() {
        Particles::Poured(p) => {
            Some(pack::insert(scene, p, &BuildOptions::default()).map(|(st, _)| st))
        }
        _ => None,
    }
}

/// The initial state as the particle builder makes it (before `run.mirror_x`).
fn built_state(scene: &ValidScene, opts: &BuildOptions) -> Result<State, RunError> {
    Ok(match scene.particles() {
        // checked by validation
        Particles::List(st) => st.clone(),
        Particles::Csv(path) => read_scene_csv(scene, path, opts)?,
        Particles::Poured(p) => {
            let st = pack::pour(scene, p, opts)?;
            check_settled(scene, &st, p.settle, p.gravity_axis)?;
            st
        }
        Particles::Lattice(l) if l.settle.time > 0.0 => {
            let r = l.spec.lattice.radius;
            let st = pack::settle(scene, l.state.clone(), l.settle, scene.geom(), r, opts)?;
            // the lattice stacks along z, gravity along -z
            check_settled(scene, &st, l.settle, 2)?;
            st
        }
        // checked by validation
        Particles::Lattice(l) => l.state.clone(),
    })
}

/// Simulation configuration for a scene and state.
pub fn sim_config(scene: &ValidScene, st: &State, opts: &BuildOptions) -> SimConfig {
    let rmin = st.radius.iter().cloned().fold(f64::INFINITY, f64::min);
    SimConfig {
        dt: scene.dt(),
        geom: scene.geom(),
        gravity: scene.gravity(),
        grain_grain: scene.grain_grain(),
        surfaces: surfaces(scene, false),
        walls: walls(scene, false),
        skin: scene.skin().unwrap_or(default_skin(rmin)),
        max_overlap_fraction: scene.max_overlap_fraction(),
        threads: opts.threads,
        force_friction_kernel: false,
    }
}

/// Validate `scene` (`file` names it in errors) and build it ([`build_valid`]).
pub fn build(scene: &Scene, file: &str, opts: &BuildOptions) -> Result<Simulation, RunError> {
    build_valid(&scene.validate(file)?, opts)
}

/// Check the time step, build the initial state and the simulation of a valid scene.
pub fn build_valid(scene: &ValidScene, opts: &BuildOptions) -> Result<Simulation, RunError> {
    check_threads(scene.file(), opts.threads)?;
    check_dt(scene, &scene.radii(), opts.force)?;
    let st = initial_state(scene, opts)?;
    check_dt(scene, &st.radius, opts.force)?;
    let cfg = sim_config(scene, &st, opts);
    Simulation::new(st, cfg)
}

/// Read and validate the scene file at `path` (`file` names it in errors and decks) and build
/// it on one thread, with its relative paths taken from the file's directory: the set-up every
/// deck writer and cross-check shares.
pub fn build_file(
    path: &Path,
    file: &str,
    force: bool,
) -> Result<(ValidScene, Simulation), RunError> {
    let scene = Scene::from_file(path)?.validate(file)?;
    let opts = BuildOptions {
        threads: 1,
        force,
        base_dir: path.parent().map(|p| p.to_path_buf()),
        ..BuildOptions::default()
    };
    let sim = build_valid(&scene, &opts)?;
    Ok((scene, sim))
}

/// Refuse a time step above the stability estimate of `radii` unless forced.
pub fn check_dt(scene: &ValidScene, radii: &[f64], force: bool) -> Result<(), SceneError> {
    if radii.is_empty() {
        return Ok(());
    }
    let est = stability_estimate(scene, radii);
    if !(scene.dt() <= est) && !force {
        return Err(SceneError::invalid(
            scene.file(),
            "run.dt",
            num(scene.dt()),
            format!(
                "must be <= the stability estimate {est:.4e} s (Hertz contact linearised at the overlap limit {}; pass --force to run anyway)",
                scene.max_overlap_fraction()
            ),
        ));
    }
    Ok(())
}
