//! The time stepper: velocity Verlet in the order of LAMMPS `fix nve/sphere`, Hertz history
//! contacts, flat (vibrating) walls and gravity.
//!
//! One step (`run_style verlet`, LAMMPS `verlet.cpp`):
//! 1. `step += 1`;
//! 2. half kick and drift: `v += (dt/2) f / m`, `x += dt v`, `w += (dt/2) T / (0.4 m R^2)`;
//! 3. if some grain moved more than half the skin since the last rebuild: wrap the periodic
//!    coordinates into the box and rebuild the neighbour list (history carried over);
//! 4. forces at `x(t + dt)` with the half-step velocities: pairs in list order, then walls in
//!    scene order (each at its position at `t = step dt`), then gravity `m g`;
//! 5. half kick `v += (dt/2) f / m`, `w += (dt/2) T / I`.
//!
//! Within one [`Simulation::run`], step 5 of a step and step 2 of the next share one pass over
//! the grains, which also evaluates the rebuild criterion of step 3; every value goes through
//! the same operations in the same order as in separate passes.
//!
//! The set-up force evaluation (at construction) does not update the tangential history, as in
//! LAMMPS `setup()`.
//!
//! Curved walls (cylinder, cone: [`crate::model::surfaces`]) come after the planes in step 4,
//! in their own loop that a plane-only simulation never enters (`surfaces.rs`).
//!
//! Only the effects the scene asks for are compiled into the stepping loop: [`Simulation::run`]
//! dispatches once to a monomorphised loop over `(pair friction, rotation, gravity)`; a
//! frictionless contact law has no tangential branch, history or torque, and without any friction
//! the angular velocities are not integrated at all.
//!
//! The files: `step.rs` the stepping loop and its dispatch (kick, drift, wrap, the force
//! evaluation's order), `pairs.rs` the grain-grain passes (single-thread and threaded),
//! `walls.rs` the flat walls, `surfaces.rs` the curved ones, `simd.rs` the vector unit and the
//! AVX2 entry points of the kernels (`lanes.rs` holds the lane arithmetic itself), `snapshot.rs`
//! the checkpoint state.

#![warn(missing_docs)]

use crate::model::contact::Coeffs;
use crate::model::neighbor::{BoxGeom, NeighborList};
use crate::model::state::{State, INERTIA_FACTOR};
use crate::model::surfaces::{RegionHistory, Shape, SurfaceWall};
use crate::model::walls::{GrainWallContact, Wall, WallForce};
use crate::util::error::RunError;

mod lanes;
mod needs;
mod pairs;
mod simd;
mod snapshot;
mod step;
mod surfaces;
mod team;
mod threaded;
mod walls;
pub use needs::Needs;
pub use snapshot::EngineSnapshot;
/// Most threads one simulation is asked to run on (more are refused where a command line sets
/// them, and [`ThreadPlan`] uses at most this many).
pub const MAX_THREADS: usize = 1024;

use pairs::PassCache;
use simd::Simd;
pub use threaded::{Balance, ThreadPlan, MIN_GRAINS_PER_THREAD, SHARE_RANGE};

/// Which effects the built simulation contains.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Effects {
    /// Grain-grain tangential law active.
    pub pair_friction: bool,
    /// Some tangential law active: torques and angular velocities integrated.
    pub rotation: bool,
    /// Gravity non-zero.
    pub gravity: bool,
}

/// Everything needed to build a [`Simulation`] besides the state.
#[derive(Debug, Clone)]
pub struct SimConfig {
    /// Time step, s.
    pub dt: f64,
    /// The box and its periodic axes.
    pub geom: BoxGeom,
    /// Gravity, m/s^2.
    pub gravity: [f64; 3],
    /// The grain-grain contact law.
    pub grain_grain: Coeffs,
    /// The walls, in scene order.
    pub walls: Vec<Wall>,
    /// The curved walls, in scene order (their forces come after the planes').
    pub surfaces: Vec<SurfaceWall>,
    /// Neighbour-list skin, m (clamped to what the box allows).
    pub skin: f64,
    /// A step stops with an error when an overlap exceeds this fraction of the smaller radius.
    pub max_overlap_fraction: f64,
    /// Threads inside one step (1 for the single-thread path).
    pub threads: usize,
    /// Use the frictional kernel even when the law is frictionless (tests only).
    pub force_friction_kernel: bool,
}

/// A contact that went beyond the allowed overlap.
#[derive(Debug, Clone)]
pub struct Violation {
    /// The grains (or grain and wall) in contact.
    pub who: String,
    /// The overlap, m.
    pub overlap: f64,
    /// The overlap over the smaller radius.
    pub fraction: f64,
}

/// A built simulation.
pub struct Simulation {
    /// The grains.
    pub state: State,
    /// Steps taken since t = 0.
    pub step: u64,
    /// Time step, s.
    pub dt: f64,
    /// The box and its periodic axes.
    pub geom: BoxGeom,
    /// Gravity, m/s^2.
    pub gravity: [f64; 3],
    /// The grain-grain contact law.
    pub grain_grain: Coeffs,
    /// The walls with their tangential histories.
    pub walls: Vec<Wall>,
    /// The curved walls with their tangential histories.
    pub surfaces: Vec<SurfaceWall>,
    /// The neighbour (pair) list with the pairs' tangential histories.
    pub nl: NeighborList,
    /// The effects compiled into the stepping loop.
    pub effects: Effects,
    /// A step stops with an error when an overlap exceeds this fraction of the smaller radius.
    pub max_overlap_fraction: f64,
    /// What the force evaluations compute besides the forces, and what they recorded.
    records: Records,
    /// Per-grain factors of the kicks and the weight.
    kick: KickConsts,
    /// What the pair passes keep between evaluations.
    pair_cache: PairCache,
    /// What the wall passes keep between list builds.
    wall_cache: WallCache,
    /// Threads and vector unit.
    exec: Exec,
    /// The first overlap violation of the current evaluation, reported after it.
    violation: Option<Violation>,
}

/// What the force evaluations compute besides the forces ([`Needs`]) and the records of the
/// last step taken with [`Needs::records`].
struct Records {
    /// What the next force evaluations compute besides the forces.
    needs: Needs,
    /// Per-wall force totals of the last step with [`Needs::records`].
    wall_forces: Vec<WallForce>,
    /// Per wall, the grain contacts of the last step with [`Needs::WALL_CONTACTS`].
    wall_contacts: Vec<Vec<GrainWallContact>>,
    /// The same two per curved wall.
    surface_forces: Vec<WallForce>,
    surface_contacts: Vec<Vec<GrainWallContact>>,
    /// Largest overlap over the radius of the smaller grain in the last step with
    /// [`Needs::records`].
    max_overlap: f64,
}

/// Per-grain constants of the integrator.
struct KickConsts {
    /// `(dt/2) / m` of each grain, once per axis.
    dtfm3: Vec<f64>,
    /// `(dt/2) / (0.4 m R^2)` of each grain.
    dtirot: Vec<f64>,
    /// `m g` per coordinate, and the gravity it was computed with.
    weight: Vec<f64>,
    weight_g: Option<[f64; 3]>,
}

/// What the single-thread grain-grain pass keeps from one evaluation to the next (see
/// `pairs.rs`).
#[derive(Default)]
struct PairCache {
    /// Touching pairs, lane sums and the pairs touching in the last evaluation.
    pass: PassCache,
    /// `(R_i + R_j)^2` per listed pair, and the rebuild it belongs to.
    cut: Vec<f64>,
    /// `pairs::pair_consts` per listed pair, from the same rebuild.
    consts: Vec<[f64; 4]>,
    rebuild: Option<u64>,
}

/// What the wall passes keep between list builds (see `walls.rs`).
#[derive(Default)]
struct WallCache {
    /// Per wall, the grains that may touch it before the next rebuild.
    cand: Vec<Vec<u32>>,
    /// Their `R^2`, in the same order.
    cand_r2: Vec<Vec<f64>>,
    /// Candidates of one wall touching it in the current step.
    touch: Vec<u32>,
    /// Per curved wall, the grains that may touch it before the next rebuild.
    surf_cand: Vec<Vec<u32>>,
}

/// How a step is executed: threads and vector unit.
struct Exec {
    /// Threads asked for and used, and why ([`ThreadPlan`]).
    plan: ThreadPlan,
    /// The threads of a threaded simulation (`plan.used > 1`).
    team: Option<team::Team>,
    /// The members' parts of the grains, kept between runs (see `threaded.rs`).
    parts: threaded::Parts,
    /// The vector unit of the lane kernels.
    simd: Simd,
}

impl Simulation {
    /// Build: wrap periodic coordinates, build the neighbour list and evaluate the set-up forces
    /// (tangential history not updated).
    pub fn new(state: State, cfg: SimConfig) -> Result<Simulation, RunError> {
        let n = state.len();
        let rmax = state.radius.iter().cloned().fold(0.0, f64::max);
        let skin = crate::model::neighbor::clamp_skin(cfg.skin, rmax, &cfg.geom);
        let pair_friction = cfg.grain_grain.mu > 0.0
            && (cfg.grain_grain.kt > 0.0 || cfg.grain_grain.gamma_t > 0.0)
            || cfg.force_friction_kernel;
        let mut walls = cfg.walls;
        let mut any_wall_friction = false;
        for w in &mut walls {
            w.frictional |= cfg.force_friction_kernel;
            if w.frictional {
                any_wall_friction = true;
                w.history = vec![[0.0; 3]; n];
            } else {
                w.history = Vec::new();
            }
        }
        let mut surfaces = cfg.surfaces;
        for w in &mut surfaces {
            w.frictional |= cfg.force_friction_kernel;
            w.history = Vec::new();
            w.region_history = Vec::new();
            if w.frictional {
                any_wall_friction = true;
                match w.shape {
                    Shape::Cylinder(_) => w.history = vec![[0.0; 3]; n],
                    Shape::Cone(_) => w.region_history = vec![RegionHistory::default(); n],
                }
            }
        }
        let effects = Effects {
            pair_friction,
            rotation: pair_friction || any_wall_friction,
            gravity: cfg.gravity != [0.0; 3],
        };
        let dtf = 0.5 * cfg.dt;
        let dtfrotate = dtf / INERTIA_FACTOR;
        let dtfm3 = state.mass.iter().flat_map(|m| [dtf / m; 3]).collect();
        let dtirot = state
            .radius
            .iter()
            .zip(&state.mass)
            .map(|(r, m)| dtfrotate / (r * r * m))
            .collect();
        let plan = ThreadPlan::new(cfg.threads, n, !surfaces.is_empty());
        let team = if plan.used > 1 {
            Some(team::Team::new(plan.used).map_err(|e| RunError::Io {
                file: "(engine threads)".into(),
                message: format!("cannot start {} threads: {e}", plan.used),
            })?)
        } else {
            None
        };
        let nwalls = walls.len();
        let nsurf = surfaces.len();
        let mut sim = Simulation {
            state,
            step: 0,
            dt: cfg.dt,
            geom: cfg.geom,
            gravity: cfg.gravity,
            grain_grain: cfg.grain_grain,
            walls,
            surfaces,
            nl: NeighborList::new(skin, rmax, pair_friction),
            effects,
            max_overlap_fraction: cfg.max_overlap_fraction,
            records: Records {
                needs: Needs::NONE,
                wall_forces: vec![WallForce::default(); nwalls],
                wall_contacts: vec![Vec::new(); nwalls],
                surface_forces: vec![WallForce::default(); nsurf],
                surface_contacts: vec![Vec::new(); nsurf],
                max_overlap: 0.0,
            },
            kick: KickConsts {
                dtfm3,
                dtirot,
                weight: Vec::new(),
                weight_g: None,
            },
            pair_cache: PairCache::default(),
            wall_cache: WallCache::default(),
            exec: Exec {
                plan,
                team,
                parts: threaded::Parts::default(),
                simd: Simd::detect(),
            },
            violation: None,
        };
        sim.nl.radius = sim.state.radius.clone();
        sim.check_finite()?;
        sim.wrap();
        let geom = sim.geom;
        sim.nl.rebuild(&sim.state.pos, &geom, false);
        sim.rebuild_wall_candidates();
        sim.compute_forces_dispatch(false);
        sim.check_violation()?;
        Ok(sim)
    }

    /// Runs the lane kernels with the target's baseline vector unit (SSE2 on x86-64) even
    /// where AVX2 was detected. Every kernel performs the same IEEE operations in the same
    /// order whichever unit runs it, so the results are bit-identical; this exists so that the
    /// tests can check exactly that on a machine with AVX2.
    pub fn use_baseline_vector_unit(&mut self) {
        self.exec.simd = Simd::Baseline;
    }

    /// Steps on a team of exactly `members` threads (1: one thread) whatever the plan says,
    /// so that the tests can check that the results are the same bits for any number of
    /// threads on any machine (the plan never uses more threads than logical CPUs).
    pub fn use_threads_exactly(&mut self, members: usize) -> Result<(), RunError> {
        let members = members.clamp(1, MAX_THREADS);
        self.exec.team = None;
        self.exec.parts.reset();
        if members > 1 {
            self.exec.team = Some(team::Team::new(members).map_err(|e| RunError::Io {
                file: "(engine threads)".into(),
                message: format!("cannot start {members} threads: {e}"),
            })?);
        }
        self.exec.plan = ThreadPlan {
            requested: members,
            used: members,
            reason: None,
        };
        Ok(())
    }

    /// How the threads share the grains ([`Balance`]; by default by their measured speed). The
    /// results are the same bits whatever the balance: it moves work, never a term.
    pub fn set_balance(&mut self, balance: Balance) {
        self.exec.parts.balance = balance;
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.step as f64 * self.dt
    }

    /// Threads used inside one step (see [`Simulation::thread_plan`]).
    pub fn threads(&self) -> usize {
        self.exec.plan.used
    }

    /// The threads asked for, the threads used and, when fewer are used, why.
    pub fn thread_plan(&self) -> &ThreadPlan {
        &self.exec.plan
    }

    /// What the next force evaluations compute besides the forces; [`Needs::NONE`] (the
    /// default) computes nothing else.
    pub fn set_needs(&mut self, needs: Needs) {
        self.records.needs = needs;
    }

    /// The current [`Needs`].
    pub fn needs(&self) -> Needs {
        self.records.needs
    }

    /// Per wall, the force totals of the last step taken with [`Needs::records`] (N).
    pub fn wall_forces(&self) -> &[WallForce] {
        &self.records.wall_forces
    }

    /// Per curved wall, the force totals of the last step taken with [`Needs::records`] (N).
    pub fn surface_forces(&self) -> &[WallForce] {
        &self.records.surface_forces
    }

    /// The grain contacts of curved wall `w` in the last step taken with
    /// [`Needs::WALL_CONTACTS`] (one entry per contact: a grain may touch a cone twice).
    pub fn surface_contacts(&self, w: usize) -> &[GrainWallContact] {
        &self.records.surface_contacts[w]
    }

    /// The grain contacts of wall `w` in the last step taken with [`Needs::WALL_CONTACTS`]
    /// (empty until such a step).
    pub fn wall_contacts(&self, w: usize) -> &[GrainWallContact] {
        &self.records.wall_contacts[w]
    }

    /// The largest overlap over the smaller radius in the last step taken with
    /// [`Needs::records`].
    pub fn max_overlap(&self) -> f64 {
        self.records.max_overlap
    }

    /// Bytes held by the simulation's arrays (state, list, histories, buffers).
    pub fn bytes(&self) -> usize {
        let n = self.state.len();
        // pos, vel, omega, force, torque; radius, mass; id; image; dtfm3 and weight (per
        // axis), dtirot
        let per_grain_state = 8 * 3 * 5 + 8 * 2 + 4 + 12 + 8 * 3 * 2 + 8;
        n * per_grain_state
            + self.nl.bytes()
            + self
                .walls
                .iter()
                .map(|w| w.history.capacity() * 24)
                .sum::<usize>()
            + self.pair_cache.cut.capacity() * 8
            + self.pair_cache.consts.capacity() * 32
            + self.pair_cache.pass.bytes()
            + self.exec.parts.bytes()
            + self
                .wall_cache
                .cand
                .iter()
                .zip(&self.wall_cache.cand_r2)
                .map(|(k, r)| k.capacity() * 4 + r.capacity() * 8)
                .sum::<usize>()
            + self.wall_cache.touch.capacity() * 4
            + self
                .surfaces
                .iter()
                .map(|w| {
                    w.history.capacity() * 24
                        + w.region_history.capacity() * std::mem::size_of::<RegionHistory>()
                })
                .sum::<usize>()
            + self
                .wall_cache
                .surf_cand
                .iter()
                .map(|k| k.capacity() * 4)
                .sum::<usize>()
    }
}
