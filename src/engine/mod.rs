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

#![warn(missing_docs)]

use crate::model::contact::{hertz_history, Coeffs};
use crate::model::neighbor::{BoxGeom, NeighborList};
use crate::model::state::{State, INERTIA_FACTOR};
use crate::model::surfaces::{RegionHistory, Shape, SurfaceWall};
use crate::model::walls::{GrainWallContact, Wall, WallForce};
use crate::util::error::RunError;
use rayon::prelude::*;

mod lanes;
mod needs;
mod surfaces;
pub use needs::Needs;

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

#[derive(Debug, Clone, Copy, Default)]
struct PairOut {
    f: [f64; 3],
    tc: [f64; 3],
    touch: bool,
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
    /// What the force evaluations compute besides the forces (see [`Needs`]).
    needs: Needs,
    /// Per-wall force totals of the last step with [`Needs::records`].
    wall_forces: Vec<WallForce>,
    /// Per wall, the grain contacts of the last step with [`Needs::WALL_CONTACTS`].
    wall_contacts: Vec<Vec<GrainWallContact>>,
    /// The same two per curved wall.
    surface_forces: Vec<WallForce>,
    surface_contacts: Vec<Vec<GrainWallContact>>,
    /// Per curved wall, the grains that may touch it before the next rebuild.
    surf_cand: Vec<Vec<u32>>,
    /// Largest overlap over the radius of the smaller grain in the last step with
    /// [`Needs::records`].
    max_overlap: f64,
    threads: usize,
    pool: Option<rayon::ThreadPool>,
    /// `(dt/2) / m` of each grain, once per axis.
    dtfm3: Vec<f64>,
    dtirot: Vec<f64>,
    /// `m g` per coordinate, and the gravity it was computed with.
    weight: Vec<f64>,
    weight_g: Option<[f64; 3]>,
    violation: Option<Violation>,
    pair_buf: Vec<PairOut>,
    /// Touching pairs of the current step (single-thread path).
    touch_buf: Vec<u32>,
    /// Per grain, the force and the torque of the frictional pair lanes, `[x, y, z, 0]` (N,
    /// N m): one vector addition a grain and pair instead of three (single-thread path).
    lane_force: Vec<LaneSum>,
    /// Pairs touching in the last single-thread evaluation, and the list (rebuild count,
    /// length) they refer to.
    touch_prev: Vec<u32>,
    touch_prev_key: Option<(u64, usize)>,
    /// `(R_i + R_j)^2` per listed pair, and the rebuild it belongs to.
    pair_cut: Vec<f64>,
    /// [`pair_consts`] per listed pair, from the same rebuild.
    pair_k: Vec<[f64; 4]>,
    pair_cut_rebuild: Option<u64>,
    /// The vector unit of the lane kernels.
    simd: Simd,
    /// Per wall, the grains that may touch it before the next rebuild.
    wall_cand: Vec<Vec<u32>>,
    /// Their `R^2`, in the same order.
    wall_cand_r2: Vec<Vec<f64>>,
    /// Candidates of one wall touching it in the current step.
    wall_touch: Vec<u32>,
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
        let threads = cfg.threads.max(1);
        let pool = if threads > 1 {
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .map_err(|e| RunError::Io {
                        file: "(thread pool)".into(),
                        message: e.to_string(),
                    })?,
            )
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
            needs: Needs::NONE,
            wall_forces: vec![WallForce::default(); nwalls],
            wall_contacts: vec![Vec::new(); nwalls],
            surface_forces: vec![WallForce::default(); nsurf],
            surface_contacts: vec![Vec::new(); nsurf],
            surf_cand: Vec::new(),
            max_overlap: 0.0,
            threads,
            pool,
            dtfm3,
            dtirot,
            weight: Vec::new(),
            weight_g: None,
            violation: None,
            pair_buf: Vec::new(),
            touch_buf: Vec::new(),
            lane_force: Vec::new(),
            touch_prev: Vec::new(),
            touch_prev_key: None,
            pair_cut: Vec::new(),
            pair_k: Vec::new(),
            pair_cut_rebuild: None,
            simd: Simd::detect(),
            wall_cand: Vec::new(),
            wall_cand_r2: Vec::new(),
            wall_touch: Vec::new(),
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
        self.simd = Simd::Baseline;
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.step as f64 * self.dt
    }

    /// Threads used inside one step.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// What the next force evaluations compute besides the forces; [`Needs::NONE`] (the
    /// default) computes nothing else.
    pub fn set_needs(&mut self, needs: Needs) {
        self.needs = needs;
    }

    /// The current [`Needs`].
    pub fn needs(&self) -> Needs {
        self.needs
    }

    /// Per wall, the force totals of the last step taken with [`Needs::records`] (N).
    pub fn wall_forces(&self) -> &[WallForce] {
        &self.wall_forces
    }

    /// Per curved wall, the force totals of the last step taken with [`Needs::records`] (N).
    pub fn surface_forces(&self) -> &[WallForce] {
        &self.surface_forces
    }

    /// The grain contacts of curved wall `w` in the last step taken with
    /// [`Needs::WALL_CONTACTS`] (one entry per contact: a grain may touch a cone twice).
    pub fn surface_contacts(&self, w: usize) -> &[GrainWallContact] {
        &self.surface_contacts[w]
    }

    /// The grain contacts of wall `w` in the last step taken with [`Needs::WALL_CONTACTS`]
    /// (empty until such a step).
    pub fn wall_contacts(&self, w: usize) -> &[GrainWallContact] {
        &self.wall_contacts[w]
    }

    /// The largest overlap over the smaller radius in the last step taken with
    /// [`Needs::records`].
    pub fn max_overlap(&self) -> f64 {
        self.max_overlap
    }

    /// Advance `n` steps.
    pub fn run(&mut self, n: u64) -> Result<(), RunError> {
        let e = self.effects;
        match (e.pair_friction, e.rotation, e.gravity) {
            (true, _, true) => self.advance::<true, true, true>(n),
            (true, _, false) => self.advance::<true, true, false>(n),
            (false, true, true) => self.advance::<false, true, true>(n),
            (false, true, false) => self.advance::<false, true, false>(n),
            (false, false, true) => self.advance::<false, false, true>(n),
            (false, false, false) => self.advance::<false, false, false>(n),
        }
    }

    fn advance<const PF: bool, const RF: bool, const G: bool>(
        &mut self,
        n: u64,
    ) -> Result<(), RunError> {
        if n == 0 {
            return Ok(());
        }
        self.step += 1;
        let mut far = self.kick_drift::<RF, false>();
        let mut left = n;
        loop {
            if far {
                self.check_finite()?;
                self.wrap();
                let geom = self.geom;
                self.nl.rebuild(&self.state.pos, &geom, true);
                self.rebuild_wall_candidates();
            }
            self.compute_forces::<PF, RF, G>(true);
            if self.violation.is_some() {
                self.check_violation()?;
            }
            left -= 1;
            if left == 0 {
                self.half_kick::<RF>();
                return Ok(());
            }
            // the closing half kick of this step and the opening one of the next in one pass
            // (both with these forces, applied one after the other as two separate steps would)
            self.step += 1;
            far = self.kick_drift::<RF, true>();
        }
    }

    /// Half kick and drift of one step, with (`TWICE`) the closing half kick of the previous
    /// step first; returns whether the list needs a rebuild ([`NeighborList::needs_rebuild`],
    /// evaluated on the drifted positions in the same pass).
    #[inline]
    fn kick_drift<const RF: bool, const TWICE: bool>(&mut self) -> bool {
        let n = self.state.len();
        if self.nl.xref.len() != n {
            if TWICE {
                self.half_kick::<RF>();
            }
            self.half_kick_drift::<RF>();
            return true;
        }
        #[cfg(target_arch = "x86_64")]
        if self.simd == Simd::Avx2 {
            // SAFETY: `Simd::Avx2` is only ever set when the processor reports AVX2.
            return unsafe { self.kick_drift_avx2::<RF, TWICE>() };
        }
        self.kick_drift_pass::<RF, TWICE>()
    }

    /// [`Self::kick_drift_pass`] compiled with AVX2 (four coordinates per register; no FMA, so
    /// every value goes through the same operations).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn kick_drift_avx2<const RF: bool, const TWICE: bool>(&mut self) -> bool {
        self.kick_drift_pass::<RF, TWICE>()
    }

    /// The pass of [`Self::kick_drift`] once the list matches the grains.
    #[inline(always)]
    fn kick_drift_pass<const RF: bool, const TWICE: bool>(&mut self) -> bool {
        let dt = self.dt;
        let s = &mut self.state;
        // per coordinate (the factor repeated for the three axes of a grain)
        let vel = s.vel.as_flattened_mut();
        let pos = s.pos.as_flattened_mut();
        for (((v, x), f), m) in vel
            .iter_mut()
            .zip(pos.iter_mut())
            .zip(s.force.as_flattened())
            .zip(&self.dtfm3)
        {
            if TWICE {
                *v += m * f;
            }
            *v += m * f;
            *x += dt * *v;
        }
        let trig = 0.25 * self.nl.skin * self.nl.skin;
        let mut far = false;
        for (x, q) in s.pos.iter().zip(&self.nl.xref) {
            let d = [x[0] - q[0], x[1] - q[1], x[2] - q[2]];
            let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            far |= !(d2 <= trig);
        }
        if RF {
            if TWICE {
                rotate_twice(&mut s.omega, &s.torque, &self.dtirot);
            } else {
                rotate(&mut s.omega, &s.torque, &self.dtirot);
            }
        }
        far
    }

    #[inline]
    fn half_kick_drift<const RF: bool>(&mut self) {
        let dt = self.dt;
        let s = &mut self.state;
        let vel = s.vel.as_flattened_mut();
        let pos = s.pos.as_flattened_mut();
        for (((v, x), f), m) in vel
            .iter_mut()
            .zip(pos.iter_mut())
            .zip(s.force.as_flattened())
            .zip(&self.dtfm3)
        {
            *v += m * f;
            *x += dt * *v;
        }
        if RF {
            rotate(&mut s.omega, &s.torque, &self.dtirot);
        }
    }

    #[inline]
    fn half_kick<const RF: bool>(&mut self) {
        let s = &mut self.state;
        let vel = s.vel.as_flattened_mut();
        for ((v, f), m) in vel.iter_mut().zip(s.force.as_flattened()).zip(&self.dtfm3) {
            *v += m * f;
        }
        if RF {
            rotate(&mut s.omega, &s.torque, &self.dtirot);
        }
    }

    /// Wrap periodic coordinates into `[lo, hi)` and count the images (LAMMPS `Domain::pbc`).
    fn wrap(&mut self) {
        let g = self.geom;
        let l = g.len();
        let s = &mut self.state;
        for k in 0..s.pos.len() {
            for a in 0..3 {
                if !g.periodic[a] {
                    continue;
                }
                let x = &mut s.pos[k][a];
                if *x < g.lo[a] {
                    *x += l[a];
                    s.image[k][a] -= 1;
                }
                if *x >= g.hi[a] {
                    *x -= l[a];
                    *x = x.max(g.lo[a]);
                    s.image[k][a] += 1;
                }
            }
        }
    }

    /// Refuse a state that is not finite: any position, velocity, angular velocity, force or
    /// torque; any grain's translational (`m |v|^2 / 2`) or rotational (`0.2 m R^2 |w|^2`)
    /// kinetic energy (a finite but huge velocity overflows there: 1e155 m/s); and the sums of
    /// both over the grains, which the time series reports. The error names the grain, the step
    /// and the quantity. Runs at every neighbour-list rebuild (a state blowing up moves its
    /// grains past the skin, so a rebuild follows within the step), at the start, and when the
    /// runner writes an output or a checkpoint.
    pub fn check_finite(&self) -> Result<(), RunError> {
        let s = &self.state;
        let bad = |k: usize, what: String| RunError::NonFinite {
            grain: s.id[k],
            step: self.step,
            time: self.time(),
            what,
            checkpoint: String::new(),
        };
        let norm2 = |v: [f64; 3]| v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
        let (mut ke, mut re) = (0.0f64, 0.0f64);
        for k in 0..s.len() {
            for (what, v) in [
                ("position", s.pos[k]),
                ("velocity", s.vel[k]),
                ("angular velocity", s.omega[k]),
                ("force", s.force[k]),
                ("torque", s.torque[k]),
            ] {
                if !(v[0].is_finite() && v[1].is_finite() && v[2].is_finite()) {
                    return Err(bad(k, format!("{what} = {v:?}")));
                }
            }
            let m = s.mass[k];
            let e = 0.5 * m * norm2(s.vel[k]);
            if !e.is_finite() {
                return Err(bad(
                    k,
                    format!(
                        "kinetic energy m |v|^2 / 2 = {e:?} J (velocity = {:?} m/s)",
                        s.vel[k]
                    ),
                ));
            }
            let r = s.radius[k];
            let w = 0.2 * m * r * r * norm2(s.omega[k]);
            if !w.is_finite() {
                return Err(bad(
                    k,
                    format!(
                        "rotational energy 0.2 m R^2 |w|^2 = {w:?} J (angular velocity = {:?} rad/s)",
                        s.omega[k]
                    ),
                ));
            }
            ke += e;
            re += w;
            if !(ke.is_finite() && re.is_finite()) {
                return Err(bad(
                    k,
                    format!(
                        "the kinetic energies summed up to this grain overflow: translational {ke:?} J, rotational {re:?} J"
                    ),
                ));
            }
        }
        Ok(())
    }

    fn check_violation(&mut self) -> Result<(), RunError> {
        if let Some(v) = self.violation.take() {
            return Err(RunError::Overlap {
                who: v.who,
                step: self.step,
                time: self.time(),
                overlap: v.overlap,
                fraction: v.fraction,
                limit: self.max_overlap_fraction,
                checkpoint: String::new(),
            });
        }
        Ok(())
    }

    fn compute_forces_dispatch(&mut self, update: bool) {
        let e = self.effects;
        match (e.pair_friction, e.rotation, e.gravity) {
            (true, _, true) => self.compute_forces::<true, true, true>(update),
            (true, _, false) => self.compute_forces::<true, true, false>(update),
            (false, true, true) => self.compute_forces::<false, true, true>(update),
            (false, true, false) => self.compute_forces::<false, true, false>(update),
            (false, false, true) => self.compute_forces::<false, false, true>(update),
            (false, false, false) => self.compute_forces::<false, false, false>(update),
        }
    }

    fn compute_forces<const PF: bool, const RF: bool, const G: bool>(&mut self, update: bool) {
        {
            let s = &mut self.state;
            for f in s.force.iter_mut() {
                *f = [0.0; 3];
            }
            if RF {
                for t in s.torque.iter_mut() {
                    *t = [0.0; 3];
                }
            }
        }
        if self.needs.records() {
            self.max_overlap = 0.0;
        }
        if self.pool.is_some() {
            self.pair_forces_threaded::<PF>(update);
        } else {
            self.pair_forces_direct::<PF>(update);
        }
        self.wall_forces_all(update);
        if !self.surfaces.is_empty() {
            self.surface_forces_all(update);
        }
        if G {
            // the weight `m g` per coordinate, recomputed when gravity changes
            let g = self.gravity;
            let n = self.state.len();
            if self.weight_g != Some(g) || self.weight.len() != 3 * n {
                self.weight.clear();
                self.weight.extend(
                    self.state
                        .mass
                        .iter()
                        .flat_map(|&m| [m * g[0], m * g[1], m * g[2]]),
                );
                self.weight_g = Some(g);
            }
            let force = self.state.force.as_flattened_mut();
            for (f, w) in force.iter_mut().zip(&self.weight) {
                *f += w;
            }
        }
    }

    /// `(R_i + R_j)^2` and [`pair_consts`] of every listed pair, recomputed after each
    /// rebuild of the list.
    fn refresh_pair_cut(&mut self) {
        let nl = &self.nl;
        // the constants are kept only for frictional pairs; a friction switched on since the
        // last refresh (a public field) must not find them missing
        let consts_ok = !self.effects.pair_friction || self.pair_k.len() == nl.pairs.len();
        if self.pair_cut_rebuild == Some(nl.rebuilds)
            && self.pair_cut.len() == nl.pairs.len()
            && consts_ok
        {
            return;
        }
        let r = &self.state.radius;
        self.pair_cut.clear();
        self.pair_cut.extend(nl.pairs.iter().map(|&[i, j]| {
            let radsum = r[i as usize] + r[j as usize];
            radsum * radsum
        }));
        self.pair_k.clear();
        if self.effects.pair_friction {
            let m = &self.state.mass;
            self.pair_k
                .extend(nl.pairs.iter().map(|&pr| pair_consts(r, m, pr)));
        }
        self.pair_cut_rebuild = Some(nl.rebuilds);
    }

    fn pair_forces_direct<const PF: bool>(&mut self, update: bool) {
        self.refresh_pair_cut();
        let c = self.grain_grain;
        let record = self.needs.records();
        let s = &mut self.state;
        let nl = &mut self.nl;
        let ctx = PairCtx {
            c: &c,
            dt: self.dt,
            frac: self.max_overlap_fraction,
            update,
            pos: &s.pos,
            vel: &s.vel,
            omega: &s.omega,
            radius: &s.radius,
            mass: &s.mass,
            pairs: &nl.pairs,
            shifts: &nl.shift,
        };
        let (force, torque) = (&mut s.force[..], &mut s.torque[..]);
        let mut max_ov = self.max_overlap;
        // phase 1: touch test of every pair, the touching ones compacted in list order.
        // Every evaluation leaves a zero history on each pair not touching, so when the last
        // evaluation ran here on the same list, only the pairs it found touching can hold a
        // history to clear; otherwise every pair's history is checked.
        let np = ctx.pairs.len();
        let tracked = PF && self.touch_prev_key == Some((nl.rebuilds, np));
        let geo = TouchGeom {
            pos: &s.pos,
            pairs: &nl.pairs,
            cut: &self.pair_cut,
            code: &nl.shift_code,
            table: &nl.shift_table,
        };
        if self.touch_buf.len() < np {
            self.touch_buf.resize(np, 0);
        }
        let n = if PF && !tracked {
            touch_pass_dispatch::<true>(self.simd, &geo, &mut nl.shear, &mut self.touch_buf)
        } else {
            touch_pass_dispatch::<false>(self.simd, &geo, &mut [], &mut self.touch_buf)
        };
        let touching = &self.touch_buf[..n];
        if tracked {
            // the pairs touching in the last evaluation and not now (both lists sorted)
            let mut b = 0usize;
            for &p in &self.touch_prev {
                while b < touching.len() && touching[b] < p {
                    b += 1;
                }
                if b < touching.len() && touching[b] == p {
                    continue;
                }
                let sh = &mut nl.shear[p as usize];
                if *sh != [0.0; 3] {
                    *sh = [0.0; 3];
                }
            }
        }
        // phase 2: the contact law on the touching pairs, in list order (the pairs left out
        // add nothing, so every grain sums the same terms in the same order as a single pass);
        // with friction, four pairs at a time through the lane kernel, the rest one by one
        let mut dummy = [0.0; 3];
        let shear_all = &mut nl.shear[..];
        let rest = if PF {
            // the four-component sums when they pay (see `LANE_SUMS_MAX_GRAINS`), all zero
            // between evaluations (`lanes_phase2` leaves them so)
            let sums = if force.len() <= LANE_SUMS_MAX_GRAINS && touching.len() >= lanes::LANES {
                if self.lane_force.len() != force.len() {
                    self.lane_force.clear();
                    self.lane_force.resize(force.len(), LaneSum::default());
                }
                Some(&mut self.lane_force[..])
            } else {
                None
            };
            let done = lanes_phase2_dispatch(
                self.simd,
                &ctx,
                &self.pair_k,
                touching,
                shear_all,
                (force, torque, sums),
                record,
                &mut max_ov,
                &mut self.violation,
                &s.id,
            );
            &touching[done..]
        } else {
            touching
        };
        for &p in rest {
            let p = p as usize;
            let (del, rsq, _) = pair_geometry(&ctx, p);
            let shear = if PF { &mut shear_all[p] } else { &mut dummy };
            let (o, overlap, rmin) = pair_contact::<PF>(&ctx, p, del, rsq, shear);
            add_pair::<PF>(
                &ctx,
                p,
                o.f,
                o.tcross,
                (overlap, rmin),
                force,
                torque,
                (record, &mut max_ov),
                &mut self.violation,
                &s.id,
            );
        }
        if PF {
            self.touch_prev.clear();
            self.touch_prev.extend_from_slice(touching);
            self.touch_prev_key = Some((nl.rebuilds, np));
        }
        self.max_overlap = max_ov;
    }

    /// Pair forces into a per-pair buffer in parallel, then a per-grain gather in pair order:
    /// every grain sums exactly the same terms in exactly the same order as
    /// [`Self::pair_forces_direct`], so results are bit-identical whatever the thread count.
    fn pair_forces_threaded<const PF: bool>(&mut self, update: bool) {
        self.touch_prev_key = None;
        if PF {
            self.refresh_pair_cut();
        }
        let c = self.grain_grain;
        let dt = self.dt;
        let frac = self.max_overlap_fraction;
        let np = self.nl.pairs.len();
        self.pair_buf.resize(np, PairOut::default());
        let pool = self.pool.take().expect("thread pool");
        let s = &mut self.state;
        let nl = &mut self.nl;
        let (pos, vel, omega, radius, mass) = (&s.pos, &s.vel, &s.omega, &s.radius, &s.mass);
        let pairs = &nl.pairs;
        let shifts = &nl.shift;
        let chunk = (np / (4 * pool.current_num_threads())).max(256);
        let ctx = PairCtx {
            c: &c,
            dt,
            frac,
            update,
            pos,
            vel,
            omega,
            radius,
            mass,
            pairs,
            shifts,
        };
        let red = |a: ChunkRes, b: ChunkRes| {
            let v = match (a.1, b.1) {
                (Some(x), Some(y)) => Some(if x.0 <= y.0 { x } else { y }),
                (x, y) => x.or(y),
            };
            (a.0.max(b.0), v)
        };
        let buf_chunks = self.pair_buf.par_chunks_mut(chunk).enumerate();
        let (simd, consts) = (self.simd, &self.pair_k[..]);
        let (max_ov, viol) = pool.install(|| {
            if PF {
                buf_chunks
                    .zip(nl.shear.par_chunks_mut(chunk))
                    .map(|((ci, buf), shear)| {
                        pair_chunk_lanes_dispatch(simd, &ctx, consts, ci * chunk, buf, shear)
                    })
                    .reduce(|| (0.0, None), red)
            } else {
                buf_chunks
                    .map(|(ci, buf)| pair_chunk::<PF>(&ctx, ci * chunk, buf, &mut []))
                    .reduce(|| (0.0, None), red)
            }
        });
        let buf = &self.pair_buf;
        let (start, list) = (&nl.csr_start, &nl.csr_pair);
        let gchunk = 64;
        pool.install(|| {
            s.force
                .par_chunks_mut(gchunk)
                .zip(s.torque.par_chunks_mut(gchunk))
                .enumerate()
                .for_each(|(ci, (fch, tch))| {
                    for (q, (fk, tk)) in fch.iter_mut().zip(tch.iter_mut()).enumerate() {
                        let k = ci * gchunk + q;
                        let rk = radius[k];
                        for &p in &list[start[k] as usize..start[k + 1] as usize] {
                            let o = &buf[p as usize];
                            if !o.touch {
                                continue;
                            }
                            if pairs[p as usize][0] as usize == k {
                                fk[0] += o.f[0];
                                fk[1] += o.f[1];
                                fk[2] += o.f[2];
                            } else {
                                fk[0] -= o.f[0];
                                fk[1] -= o.f[1];
                                fk[2] -= o.f[2];
                            }
                            if PF {
                                tk[0] -= rk * o.tc[0];
                                tk[1] -= rk * o.tc[1];
                                tk[2] -= rk * o.tc[2];
                            }
                        }
                    }
                });
        });
        if self.needs.records() {
            self.max_overlap = self.max_overlap.max(max_ov);
        }
        if let Some((p, overlap, fraction)) = viol {
            let [i, j] = pairs[p];
            self.violation.get_or_insert_with(|| Violation {
                who: format!("grains {} and {}", s.id[i as usize], s.id[j as usize]),
                overlap,
                fraction,
            });
        }
        self.pool = Some(pool);
    }

    /// Wall contact candidates: grains whose distance to the range the plane sweeps is below
    /// `R + skin/2` at a rebuild (none of the others can touch before the next rebuild; their
    /// history is zeroed, as LAMMPS does for any grain not touching). A grain found behind a
    /// wall is reported as an overlap violation.
    fn rebuild_wall_candidates(&mut self) {
        let half = 0.5 * self.nl.skin;
        let s = &self.state;
        self.wall_cand.resize(self.walls.len(), Vec::new());
        self.wall_cand_r2.resize(self.walls.len(), Vec::new());
        let lists = self.wall_cand.iter_mut().zip(self.wall_cand_r2.iter_mut());
        for (w, (cand, cand_r2)) in self.walls.iter_mut().zip(lists) {
            let (lo, hi) = w.range();
            cand.clear();
            cand_r2.clear();
            for k in 0..s.len() {
                let x = s.pos[k][w.axis];
                let r = s.radius[k];
                let dist = if x < lo {
                    lo - x
                } else if x > hi {
                    x - hi
                } else {
                    0.0
                };
                let behind = if w.sign > 0.0 { x < lo } else { x > hi };
                if behind {
                    self.violation.get_or_insert_with(|| Violation {
                        who: format!("grain {} behind wall {}", s.id[k], w.name),
                        overlap: r + dist,
                        fraction: (r + dist) / r,
                    });
                }
                if dist < r + half || behind {
                    cand.push(k as u32);
                    cand_r2.push(r * r);
                } else if w.frictional && w.history[k] != [0.0; 3] {
                    w.history[k] = [0.0; 3];
                }
            }
        }
        if !self.surfaces.is_empty() {
            self.rebuild_surface_candidates();
        }
    }

    fn wall_forces_all(&mut self, update: bool) {
        let step = self.step;
        let dt = self.dt;
        let record = self.needs.records();
        for w in 0..self.walls.len() {
            let wf = if self.walls[w].frictional {
                match self.walls[w].axis {
                    0 => self.wall_loop::<true, 0>(w, step, dt, update),
                    1 => self.wall_loop::<true, 1>(w, step, dt, update),
                    _ => self.wall_loop::<true, 2>(w, step, dt, update),
                }
            } else {
                match self.walls[w].axis {
                    0 => self.wall_loop::<false, 0>(w, step, dt, update),
                    1 => self.wall_loop::<false, 1>(w, step, dt, update),
                    _ => self.wall_loop::<false, 2>(w, step, dt, update),
                }
            };
            if record {
                self.wall_forces[w] = wf;
            }
        }
    }

    /// One wall against every grain (LAMMPS `FixWallGran::hertz_history` with a flat wall:
    /// `R_eff = R_i`, `m_eff = m_i`, wall velocity in the relative velocity).
    fn wall_loop<const WF: bool, const AXIS: usize>(
        &mut self,
        w: usize,
        step: u64,
        dt: f64,
        update: bool,
    ) -> WallForce {
        let record = self.needs.records();
        if self.wall_cand[w].is_empty() {
            // no grain can touch the wall before the next rebuild (the lid above a packing):
            // nothing to compute, not even where the wall is
            self.wall_contacts[w].clear();
            return WallForce::default();
        }
        let frac = self.max_overlap_fraction;
        let wall = &mut self.walls[w];
        let (pw, vw) = wall.position(step, dt);
        let a = AXIS;
        debug_assert_eq!(wall.axis, AXIS);
        let c = wall.coeffs;
        let s = &mut self.state;
        let mut tot = WallForce::default();
        let mut max_ov = self.max_overlap;
        let keep = self.needs.contains(Needs::WALL_CONTACTS);
        let contacts = &mut self.wall_contacts[w];
        if record {
            contacts.clear();
        }
        // phase 1: touch test (`rsq > R^2`: apart) of every candidate, the touching ones
        // compacted in candidate order; the history of a grain not touching is zeroed
        let cand = &self.wall_cand[w];
        if self.wall_touch.len() < cand.len() {
            self.wall_touch.resize(cand.len(), 0);
        }
        let out = &mut self.wall_touch[..cand.len()];
        // the arrays as local slices (their lengths stay in registers)
        let (pos, vel, omega, radius, mass) = (
            &s.pos[..],
            &s.vel[..],
            &s.omega[..],
            &s.radius[..],
            &s.mass[..],
        );
        let (force, torque) = (&mut s.force[..], &mut s.torque[..]);
        let history = &mut wall.history[..];
        let n = wall_touch_dispatch::<WF, AXIS>(
            self.simd,
            pos,
            pw,
            cand,
            &self.wall_cand_r2[w],
            history,
            out,
        );
        // phase 2: the contact law on the touching grains, in candidate order; a frictionless
        // wall without records four grains at a time through the lane kernel (each grain
        // touches a wall once, so every grain still adds the same terms in the same order)
        let mut dummy = [0.0; 3];
        let done = if !WF && !record {
            let ctx = WallLanes {
                c: &c,
                pw,
                vw,
                sign: wall.sign,
                frac,
                pos,
                vel,
                radius,
                mass,
            };
            let (done, bad) = wall_lanes_dispatch::<AXIS>(self.simd, &ctx, &out[..n], force);
            if let Some((k, depth, rad)) = bad {
                self.violation.get_or_insert_with(|| Violation {
                    who: format!("grain {} and wall {}", s.id[k], wall.name),
                    overlap: depth,
                    fraction: depth / rad,
                });
            }
            done
        } else {
            0
        };
        for &k in &out[done..n] {
            let k = k as usize;
            let d = pos[k][a] - pw;
            let rad = radius[k];
            let rsq = d * d;
            let r = lanes::wall_distance(d);
            let overlap = rad - r;
            let depth = rad - wall.sign * d;
            if depth > frac * rad {
                self.violation.get_or_insert_with(|| Violation {
                    who: format!("grain {} and wall {}", s.id[k], wall.name),
                    overlap: depth,
                    fraction: depth / rad,
                });
            }
            if record {
                max_ov = max_ov.max(overlap / rad);
            }
            let polyhertz = (overlap * rad).sqrt();
            let meff = mass[k];
            let mut del = [0.0; 3];
            del[a] = d;
            let v = vel[k];
            let mut vr = v;
            vr[a] = v[a] - vw;
            let wsum = if WF {
                let om = omega[k];
                [rad * om[0], rad * om[1], rad * om[2]]
            } else {
                [0.0; 3]
            };
            let shear = if WF { &mut history[k] } else { &mut dummy };
            let o = hertz_history::<WF, true>(
                &c, del, rsq, r, overlap, polyhertz, meff, vr, wsum, shear, dt, update,
            );
            let f = &mut force[k];
            f[0] += o.f[0];
            f[1] += o.f[1];
            f[2] += o.f[2];
            if WF {
                let t = &mut torque[k];
                t[0] -= rad * o.tcross[0];
                t[1] -= rad * o.tcross[1];
                t[2] -= rad * o.tcross[2];
            }
            if record {
                tot.normal[a] += o.f[a] - o.ft[a];
                for b in 0..3 {
                    if b != a {
                        tot.normal[b] += o.f[b] - o.ft[b];
                    }
                    tot.tangential[b] += o.ft[b];
                }
                tot.contacts += 1;
                if keep {
                    let mut normal = [0.0; 3];
                    for b in 0..3 {
                        normal[b] = o.f[b] - o.ft[b];
                    }
                    contacts.push(GrainWallContact {
                        grain: k as u32,
                        normal,
                        tangential: o.ft,
                        overlap,
                        capped: WF && o.capped,
                    });
                }
            }
        }
        if record {
            self.max_overlap = max_ov;
        }
        tot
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
            + self.pair_buf.capacity() * std::mem::size_of::<PairOut>()
            + self.pair_cut.capacity() * 8
            + self.pair_k.capacity() * 32
            + (self.touch_buf.capacity() + self.touch_prev.capacity()) * 4
            + self.lane_force.capacity() * 64
            + self
                .wall_cand
                .iter()
                .zip(&self.wall_cand_r2)
                .map(|(k, r)| k.capacity() * 4 + r.capacity() * 8)
                .sum::<usize>()
            + self.wall_touch.capacity() * 4
            + self
                .surfaces
                .iter()
                .map(|w| {
                    w.history.capacity() * 24
                        + w.region_history.capacity() * std::mem::size_of::<RegionHistory>()
                })
                .sum::<usize>()
            + self
                .surf_cand
                .iter()
                .map(|k| k.capacity() * 4)
                .sum::<usize>()
    }
}

/// Phase 1 of a wall: the touch test (`rsq > R^2`: apart, `rsq = d^2` with `d` the grain
/// minus the wall along `AXIS`) of every candidate, the touching ones compacted in candidate
/// order into `out`; with `WF` the history of a grain not touching is zeroed (as in the pair
/// touch pass). Returns their number.
#[inline(always)]
fn wall_touch_dispatch<const WF: bool, const AXIS: usize>(
    simd: Simd,
    pos: &[[f64; 3]],
    pw: f64,
    cand: &[u32],
    cand_r2: &[f64],
    history: &mut [[f64; 3]],
    out: &mut [u32],
) -> usize {
    #[cfg(target_arch = "x86_64")]
    if simd == Simd::Avx2 {
        // SAFETY: `Simd::Avx2` is only ever set when the processor reports AVX2.
        return unsafe { wall_touch_avx2::<WF, AXIS>(pos, pw, cand, cand_r2, history, out) };
    }
    let _ = simd;
    wall_touch::<WF, AXIS>(pos, pw, cand, cand_r2, history, out, 0, 0)
}

/// [`wall_touch_dispatch`] from candidate `first` on, `n` touching ones being already in `out`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn wall_touch<const WF: bool, const AXIS: usize>(
    pos: &[[f64; 3]],
    pw: f64,
    cand: &[u32],
    cand_r2: &[f64],
    history: &mut [[f64; 3]],
    out: &mut [u32],
    first: usize,
    mut n: usize,
) -> usize {
    for (&k, &rad2) in cand.iter().zip(cand_r2).skip(first) {
        let d = pos[k as usize][AXIS] - pw;
        let rsq = d * d;
        let touch = !(rsq > rad2);
        out[n] = k;
        n += touch as usize;
        if WF {
            clear_if_apart(&mut history[k as usize], touch);
        }
    }
    n
}

/// [`wall_touch`] four candidates at a time with AVX2 (the same subtraction, square and
/// comparison lane by lane); the candidates left over go through [`wall_touch`].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn wall_touch_avx2<const WF: bool, const AXIS: usize>(
    pos: &[[f64; 3]],
    pw: f64,
    cand: &[u32],
    cand_r2: &[f64],
    history: &mut [[f64; 3]],
    out: &mut [u32],
) -> usize {
    use std::arch::x86_64::*;
    let nc = cand.len().min(cand_r2.len());
    let out = &mut out[..nc];
    let wall = _mm256_set1_pd(pw);
    let mut n = 0usize;
    let mut c = 0usize;
    while c + 4 <= nc {
        let k: &[u32; 4] = cand[c..c + 4].try_into().expect("four candidates");
        let x = map4(*k, |k| pos[k as usize][AXIS]);
        let d = _mm256_sub_pd(_mm256_set_pd(x[3], x[2], x[1], x[0]), wall);
        let rsq = _mm256_mul_pd(d, d);
        // `!(rsq > R^2)`: not greater, true when unordered
        let touch = _mm256_cmp_pd::<_CMP_NGT_UQ>(rsq, _mm256_loadu_pd(cand_r2[c..c + 4].as_ptr()));
        let bits = _mm256_movemask_pd(touch) as usize;
        // `n <= c`, so the four next slots are inside the buffer
        let o: &mut [u32; 4] = (&mut out[n..n + 4]).try_into().expect("four slots");
        let mut m = 0usize;
        for l in 0..4 {
            let t = (bits >> l) & 1;
            o[m & 3] = k[l];
            m += t;
            if WF {
                clear_if_apart(&mut history[k[l] as usize], t != 0);
            }
        }
        n += m;
        c += 4;
    }
    wall_touch::<WF, AXIS>(pos, pw, cand, cand_r2, history, out, c, n)
}

/// What the frictionless wall lanes read: the law, the wall's position and velocity along its
/// axis, its sign, the overlap limit and the grain arrays.
struct WallLanes<'a> {
    c: &'a Coeffs,
    pw: f64,
    vw: f64,
    sign: f64,
    frac: f64,
    pos: &'a [[f64; 3]],
    vel: &'a [[f64; 3]],
    radius: &'a [f64],
    mass: &'a [f64],
}

/// [`wall_lanes`] compiled for the vector unit found at run time (see
/// [`lanes_phase2_dispatch`]).
#[inline(always)]
fn wall_lanes_dispatch<const AXIS: usize>(
    simd: Simd,
    x: &WallLanes,
    touching: &[u32],
    force: &mut [[f64; 3]],
) -> (usize, Option<(usize, f64, f64)>) {
    #[cfg(target_arch = "x86_64")]
    if simd == Simd::Avx2 {
        // SAFETY: `Simd::Avx2` is only ever set when the processor reports AVX2.
        return unsafe { wall_lanes_avx2::<AXIS>(x, touching, force) };
    }
    let _ = simd;
    wall_lanes::<AXIS>(x, touching, force, lanes::wall_frictionless_x4)
}

/// [`wall_lanes`] with AVX2 enabled (no FMA).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn wall_lanes_avx2<const AXIS: usize>(
    x: &WallLanes,
    touching: &[u32],
    force: &mut [[f64; 3]],
) -> (usize, Option<(usize, f64, f64)>) {
    wall_lanes::<AXIS>(x, touching, force, |c, d, rad, meff, va, vw| {
        // SAFETY: this function is only called when the processor reports AVX2.
        unsafe { lanes::wall_frictionless_avx2(c, d, rad, meff, va, vw) }
    })
}

/// Phase 2 of a frictionless wall without records on the touching grains in groups of
/// [`lanes::LANES`] through `law` ([`lanes::wall_frictionless_x4`] or its AVX2 form, the same
/// bits), the forces added grain by grain in candidate order as the scalar loop does. Returns
/// how many leading grains it handled and the first overlap violation `(grain, depth, R)` (the
/// depth `R - sign d` beyond `frac R`).
#[inline(always)]
fn wall_lanes<const AXIS: usize>(
    x: &WallLanes,
    touching: &[u32],
    force: &mut [[f64; 3]],
    law: impl Fn(&Coeffs, &[f64; 4], &[f64; 4], &[f64; 4], &[f64; 4], f64) -> ([f64; 4], [f64; 4]),
) -> (usize, Option<(usize, f64, f64)>) {
    use lanes::LANES;
    let n = x.pos.len();
    let (pos, vel, radius, mass) = (&x.pos[..n], &x.vel[..n], &x.radius[..n], &x.mass[..n]);
    let force = &mut force[..n];
    let chunks = touching.chunks_exact(LANES);
    let done = touching.len() - chunks.remainder().len();
    let mut bad = None;
    for q in chunks {
        let k: [usize; LANES] = [q[0] as usize, q[1] as usize, q[2] as usize, q[3] as usize];
        let d = map4(k, |k| pos[k][AXIS] - x.pw);
        let rad = map4(k, |k| radius[k]);
        let meff = map4(k, |k| mass[k]);
        let va = map4(k, |k| vel[k][AXIS]);
        let (f, _) = law(x.c, &d, &rad, &meff, &va, x.vw);
        for l in 0..LANES {
            let depth = rad[l] - x.sign * d[l];
            if depth > x.frac * rad[l] && bad.is_none() {
                bad = Some((k[l], depth, rad[l]));
            }
            // the other two components are signed zeros, which leave a force sum's bits
            // unchanged (see `wall_frictionless_x4`)
            force[k[l]][AXIS] += f[l];
        }
    }
    (done, bad)
}

/// `a.map(f)` on four lanes, written out so that it always inlines into the lane kernels:
/// the standard library's array `map` and `from_fn` were left as calls inside them (about 5 %
/// of quasi2d_random's time under `perf`). The lanes are evaluated in order 0..4, as `map`
/// does.
#[inline(always)]
fn map4<T: Copy, U>(a: [T; 4], mut f: impl FnMut(T) -> U) -> [U; 4] {
    [f(a[0]), f(a[1]), f(a[2]), f(a[3])]
}

/// `std::array::from_fn(f)` on four lanes, written out (see [`map4`]).
#[inline(always)]
fn from_fn4<U>(mut f: impl FnMut(usize) -> U) -> [U; 4] {
    [f(0), f(1), f(2), f(3)]
}

const _: () = assert!(lanes::LANES == 4, "map4 and from_fn4 assume four lanes");

type ChunkRes = (f64, Option<(usize, f64, f64)>);

struct PairCtx<'a> {
    c: &'a Coeffs,
    dt: f64,
    frac: f64,
    update: bool,
    pos: &'a [[f64; 3]],
    vel: &'a [[f64; 3]],
    omega: &'a [[f64; 3]],
    radius: &'a [f64],
    mass: &'a [f64],
    pairs: &'a [[u32; 2]],
    shifts: &'a [[f64; 3]],
}

/// `del = x_i - (x_j + shift)`, `rsq = |del|^2` and `R_i + R_j` of listed pair `p`.
#[inline(always)]
fn pair_geometry(x: &PairCtx, p: usize) -> ([f64; 3], f64, f64) {
    let [i, j] = x.pairs[p];
    let (i, j) = (i as usize, j as usize);
    let sh = x.shifts[p];
    let (xi, xj) = (x.pos[i], x.pos[j]);
    let del = [
        xi[0] - (xj[0] + sh[0]),
        xi[1] - (xj[1] + sh[1]),
        xi[2] - (xj[2] + sh[2]),
    ];
    let rsq = del[0] * del[0] + del[1] * del[1] + del[2] * del[2];
    (del, rsq, x.radius[i] + x.radius[j])
}

/// What the touch test reads: positions, pairs, `(R_i + R_j)^2` per pair and the periodic
/// shifts as codes into a table of the very shift vectors of the list.
struct TouchGeom<'a> {
    pos: &'a [[f64; 3]],
    pairs: &'a [[u32; 2]],
    cut: &'a [f64],
    code: &'a [u8],
    table: &'a [[f64; 3]; 32],
}

/// Touch test of every listed pair in list order: touching unless `rsq >= (R_i + R_j)^2`
/// (`del = x_i - (x_j + shift)`, as in [`pair_geometry`]). The touching pairs are written, in
/// the same order, to the front of `buf` (branch-free: each pair is stored at the next free
/// slot, which advances only when it touches); returns their number. With `CHECK` the history
/// of every pair not touching is zeroed (`shear` then has one entry per pair).
#[inline(always)]
fn touch_pass_dispatch<const CHECK: bool>(
    simd: Simd,
    g: &TouchGeom,
    shear: &mut [[f64; 3]],
    buf: &mut [u32],
) -> usize {
    #[cfg(target_arch = "x86_64")]
    if simd == Simd::Avx2 {
        // SAFETY: `Simd::Avx2` is only ever set when the processor reports AVX2.
        return unsafe { touch_pass_avx2::<CHECK>(g, shear, buf) };
    }
    let _ = simd;
    touch_pass::<CHECK>(g, shear, buf, 0, 0)
}

/// [`touch_pass_dispatch`] on the pairs from `first` on, the first `n` touching ones being
/// already in `buf`; returns the new count.
#[inline(never)]
fn touch_pass<const CHECK: bool>(
    g: &TouchGeom,
    shear: &mut [[f64; 3]],
    buf: &mut [u32],
    first: usize,
    mut n: usize,
) -> usize {
    let np = g.pairs.len();
    let pos = g.pos;
    let out = &mut buf[..np];
    let geom = g
        .pairs
        .iter()
        .zip(g.code)
        .zip(g.cut)
        .enumerate()
        .skip(first);
    for (p, ((pr, &code), &cut)) in geom {
        let (xi, xj) = (pos[pr[0] as usize], pos[pr[1] as usize]);
        let sh = &g.table[code as usize & 31];
        let del = [
            xi[0] - (xj[0] + sh[0]),
            xi[1] - (xj[1] + sh[1]),
            xi[2] - (xj[2] + sh[2]),
        ];
        let rsq = del[0] * del[0] + del[1] * del[1] + del[2] * del[2];
        // the negated test keeps a NaN distance on the contact path, as a single pass would
        let touch = !(rsq >= cut);
        out[n] = p as u32;
        n += touch as usize;
        if CHECK {
            clear_if_apart(&mut shear[p], touch);
        }
    }
    n
}

/// Zero a pair's history when it does not touch: `s != [0.0; 3]` on the bits (some component
/// neither +0 nor -0, NaN included), masked out when touching: a single, rarely taken branch
/// (the opaque mask keeps the compiler from splitting it into an unpredictable branch on
/// `touch`).
#[inline(always)]
fn clear_if_apart(s: &mut [f64; 3], touch: bool) {
    let bits = (s[0].to_bits() | s[1].to_bits() | s[2].to_bits()) << 1;
    let mask = std::hint::black_box((touch as u64).wrapping_sub(1));
    if bits & mask != 0 {
        *s = [0.0; 3];
    }
}

/// [`touch_pass`] four pairs at a time with AVX2: the same subtractions, additions,
/// multiplications and comparison lane by lane (no FMA), so the same pairs in the same order;
/// the pairs left over go through [`touch_pass`].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn touch_pass_avx2<const CHECK: bool>(
    g: &TouchGeom,
    shear: &mut [[f64; 3]],
    buf: &mut [u32],
) -> usize {
    use std::arch::x86_64::*;
    let np = g.pairs.len();
    let (pos, pairs, code, cut) = (g.pos, g.pairs, &g.code[..np], &g.cut[..np]);
    let out = &mut buf[..np];
    // the three components of four points as three vectors (x, y and z of points 0..4)
    #[inline(always)]
    unsafe fn gather3(a: [&[f64; 3]; 4]) -> [__m256d; 3] {
        let xy: [__m128d; 4] = map4(a, |v| _mm_loadu_pd(v.as_ptr()));
        let x0y0x2y2 = _mm256_insertf128_pd(_mm256_castpd128_pd256(xy[0]), xy[2], 1);
        let x1y1x3y3 = _mm256_insertf128_pd(_mm256_castpd128_pd256(xy[1]), xy[3], 1);
        [
            _mm256_unpacklo_pd(x0y0x2y2, x1y1x3y3),
            _mm256_unpackhi_pd(x0y0x2y2, x1y1x3y3),
            _mm256_set_pd(a[3][2], a[2][2], a[1][2], a[0][2]),
        ]
    }
    let ng = pos.len();
    let mut n = 0usize;
    let mut p = 0usize;
    while p + 4 <= np {
        let pr: &[[u32; 2]; 4] = pairs[p..p + 4].try_into().expect("four pairs");
        // all eight grain indices below the grain count, in one test (`max(k, n - 1) = n - 1`)
        let idx = _mm256_loadu_si256(pr.as_ptr().cast());
        let last = _mm256_set1_epi32(ng.wrapping_sub(1).min(u32::MAX as usize) as u32 as i32);
        let ok = _mm256_cmpeq_epi32(_mm256_max_epu32(idx, last), last);
        assert!(
            ng > 0 && _mm256_movemask_epi8(ok) == -1,
            "pair index beyond the grains"
        );
        // SAFETY: every index was just checked to be below `pos.len()`.
        let at = |k: u32| unsafe { pos.get_unchecked(k as usize) };
        let xi = gather3(map4(*pr, |q| at(q[0])));
        let xj = gather3(map4(*pr, |q| at(q[1])));
        let codes: &[u8; 4] = code[p..p + 4].try_into().expect("four codes");
        let sh = gather3(map4(*codes, |c| &g.table[c as usize & 31]));
        let da = |a: usize| _mm256_sub_pd(xi[a], _mm256_add_pd(xj[a], sh[a]));
        let d: [__m256d; 3] = [da(0), da(1), da(2)];
        let rsq = _mm256_add_pd(
            _mm256_add_pd(_mm256_mul_pd(d[0], d[0]), _mm256_mul_pd(d[1], d[1])),
            _mm256_mul_pd(d[2], d[2]),
        );
        // `!(rsq >= cut)`: not greater or equal, true when unordered (a NaN distance)
        let touch = _mm256_cmp_pd::<_CMP_NGE_UQ>(rsq, _mm256_loadu_pd(cut[p..p + 4].as_ptr()));
        let bits = _mm256_movemask_pd(touch) as usize;
        // `n <= p`, so the four next slots are inside the buffer
        let o: &mut [u32; 4] = (&mut out[n..n + 4]).try_into().expect("four slots");
        let mut k = 0usize;
        for l in 0..4 {
            let t = (bits >> l) & 1;
            o[k & 3] = (p + l) as u32;
            k += t;
            if CHECK {
                clear_if_apart(&mut shear[p + l], t != 0);
            }
        }
        n += k;
        p += 4;
    }
    touch_pass::<CHECK>(g, shear, buf, p, n)
}

/// The contact law on touching pair `p` with its `del` and `rsq` from [`pair_geometry`]: the
/// contact output, the overlap and the smaller radius.
#[inline(always)]
fn pair_contact<const PF: bool>(
    x: &PairCtx,
    p: usize,
    del: [f64; 3],
    rsq: f64,
    shear: &mut [f64; 3],
) -> (crate::model::contact::ContactOut, f64, f64) {
    let [i, j] = x.pairs[p];
    let (i, j) = (i as usize, j as usize);
    let (radi, radj) = (x.radius[i], x.radius[j]);
    let radsum = radi + radj;
    let r = rsq.sqrt();
    let overlap = radsum - r;
    let polyhertz = (overlap * radi * radj / radsum).sqrt();
    let (mi, mj) = (x.mass[i], x.mass[j]);
    let meff = mi * mj / (mi + mj);
    let (vi, vj) = (x.vel[i], x.vel[j]);
    let vr = [vi[0] - vj[0], vi[1] - vj[1], vi[2] - vj[2]];
    let wsum = if PF {
        let (wi, wj) = (x.omega[i], x.omega[j]);
        [
            radi * wi[0] + radj * wj[0],
            radi * wi[1] + radj * wj[1],
            radi * wi[2] + radj * wj[2],
        ]
    } else {
        [0.0; 3]
    };
    let o = hertz_history::<PF, false>(
        x.c, del, rsq, r, overlap, polyhertz, meff, vr, wsum, shear, x.dt, x.update,
    );
    (o, overlap, radi.min(radj))
}

/// One listed pair: `None` when not touching (its history is then zeroed), otherwise the
/// contact output, the overlap and the smaller radius.
#[inline(always)]
fn pair_eval<const PF: bool>(
    x: &PairCtx,
    p: usize,
    shear: &mut [f64; 3],
) -> Option<(crate::model::contact::ContactOut, f64, f64)> {
    let (del, rsq, radsum) = pair_geometry(x, p);
    if rsq >= radsum * radsum {
        if PF && *shear != [0.0; 3] {
            *shear = [0.0; 3];
        }
        return None;
    }
    Some(pair_contact::<PF>(x, p, del, rsq, shear))
}

/// Pair forces of the pairs `first..first + buf.len()` into `buf` (threaded path).
fn pair_chunk<const PF: bool>(
    x: &PairCtx,
    first: usize,
    buf: &mut [PairOut],
    shear: &mut [[f64; 3]],
) -> ChunkRes {
    let mut max_ov = 0.0f64;
    let mut viol: Option<(usize, f64, f64)> = None;
    let mut dummy = [0.0; 3];
    for (q, out) in buf.iter_mut().enumerate() {
        let p = first + q;
        let sh_ref = if PF { &mut shear[q] } else { &mut dummy };
        match pair_eval::<PF>(x, p, sh_ref) {
            None => out.touch = false,
            Some((o, overlap, rmin)) => {
                if overlap > x.frac * rmin && viol.is_none() {
                    viol = Some((p, overlap, overlap / rmin));
                }
                max_ov = max_ov.max(overlap / rmin);
                *out = PairOut {
                    f: o.f,
                    tc: o.tcross,
                    touch: true,
                };
            }
        }
    }
    (max_ov, viol)
}

/// [`pair_chunk`] with friction through the lane kernel ([`lanes_batches`]), compiled for the
/// vector unit found at run time: the same results in the same buffer slots, the same
/// histories, the same first violation and largest overlap of the chunk.
#[inline(always)]
fn pair_chunk_lanes_dispatch(
    simd: Simd,
    x: &PairCtx,
    consts: &[[f64; 4]],
    first: usize,
    buf: &mut [PairOut],
    shear: &mut [[f64; 3]],
) -> ChunkRes {
    #[cfg(target_arch = "x86_64")]
    if simd == Simd::Avx2 {
        // SAFETY: `Simd::Avx2` is only ever set when the processor reports AVX2.
        return unsafe { pair_chunk_lanes_avx2(x, consts, first, buf, shear) };
    }
    let _ = simd;
    pair_chunk_lanes(x, consts, first, buf, shear)
}

/// [`pair_chunk_lanes`] with AVX2 enabled (no FMA).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn pair_chunk_lanes_avx2(
    x: &PairCtx,
    consts: &[[f64; 4]],
    first: usize,
    buf: &mut [PairOut],
    shear: &mut [[f64; 3]],
) -> ChunkRes {
    pair_chunk_lanes(x, consts, first, buf, shear)
}

/// See [`pair_chunk_lanes_dispatch`]: blocks of up to 256 pairs, each a touch test in list
/// order (a pair apart gets `touch = false` and a zero history, as in [`pair_eval`]), then
/// the touching ones through the lanes and the few left over one by one.
#[inline(always)]
fn pair_chunk_lanes(
    x: &PairCtx,
    consts: &[[f64; 4]],
    first: usize,
    buf: &mut [PairOut],
    shear: &mut [[f64; 3]],
) -> ChunkRes {
    const BLOCK: usize = 256;
    let mut max_ov = 0.0f64;
    let mut viol: Option<(usize, f64, f64)> = None;
    let mut list = [0u32; BLOCK];
    let shear = &mut shear[..buf.len()];
    for start in (0..buf.len()).step_by(BLOCK) {
        let end = (start + BLOCK).min(buf.len());
        let mut m = 0usize;
        for q in start..end {
            let p = first + q;
            let (_, rsq, radsum) = pair_geometry(x, p);
            if rsq >= radsum * radsum {
                let sh = &mut shear[q];
                if *sh != [0.0; 3] {
                    *sh = [0.0; 3];
                }
                buf[q].touch = false;
            } else {
                list[m] = p as u32;
                m += 1;
            }
        }
        let touching = &list[..m];
        let mut note = |p: usize, f: [f64; 3], tc: [f64; 3], overlap: f64, rmin: f64| {
            if overlap > x.frac * rmin && viol.is_none() {
                viol = Some((p, overlap, overlap / rmin));
            }
            max_ov = max_ov.max(overlap / rmin);
            buf[p - first] = PairOut { f, tc, touch: true };
        };
        let done = lanes_batches(x, consts, touching, shear, first, |p, _, o| {
            note(p, o.f, o.tcross, o.overlap, o.rmin)
        });
        for &p in &touching[done..] {
            let p = p as usize;
            let (del, rsq, _) = pair_geometry(x, p);
            let (o, overlap, rmin) = pair_contact::<true>(x, p, del, rsq, &mut shear[p - first]);
            note(p, o.f, o.tcross, overlap, rmin);
        }
    }
    (max_ov, viol)
}

/// One evaluated pair `p` of the single-thread path, scalar or lane: the overlap violation
/// (the first in list order is kept) and the largest overlap noted, then the force `f` added to
/// grain i and taken from grain j and, with friction, the torques `-R (del / r) x F_t` from
/// `tcross` -- the same operations in the same order whichever kernel evaluated the pair.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn add_pair<const PF: bool>(
    ctx: &PairCtx,
    p: usize,
    f: [f64; 3],
    tcross: [f64; 3],
    (overlap, rmin): (f64, f64),
    force: &mut [[f64; 3]],
    torque: &mut [[f64; 3]],
    (record, max_ov): (bool, &mut f64),
    violation: &mut Option<Violation>,
    ids: &[u32],
) {
    let [i, j] = ctx.pairs[p];
    let (i, j) = (i as usize, j as usize);
    if overlap > ctx.frac * rmin {
        violation.get_or_insert_with(|| Violation {
            who: format!("grains {} and {}", ids[i], ids[j]),
            overlap,
            fraction: overlap / rmin,
        });
    }
    if record {
        *max_ov = max_ov.max(overlap / rmin);
    }
    // the radii are read only for the torques (a frictionless run does not load them)
    let rad = if PF {
        (ctx.radius[i], ctx.radius[j])
    } else {
        (0.0, 0.0)
    };
    scatter_pair::<PF>(force, torque, [i, j], f, tcross, rad);
}

/// The force `f` added to grain i and taken from grain j and, with `PF` (friction), the
/// torques `-R_i tcross` and `-R_j tcross` (`tcross = (del / r) x F_t`): where a pair's
/// result reaches the grains on the scalar paths; the single-thread lanes do the same
/// operations on four-component sums ([`lanes_phase2`]).
#[inline(always)]
fn scatter_pair<const PF: bool>(
    force: &mut [[f64; 3]],
    torque: &mut [[f64; 3]],
    [i, j]: [usize; 2],
    f: [f64; 3],
    tcross: [f64; 3],
    (radi, radj): (f64, f64),
) {
    let fi = &mut force[i];
    fi[0] += f[0];
    fi[1] += f[1];
    fi[2] += f[2];
    let fj = &mut force[j];
    fj[0] -= f[0];
    fj[1] -= f[1];
    fj[2] -= f[2];
    if PF {
        let ti = &mut torque[i];
        ti[0] -= radi * tcross[0];
        ti[1] -= radi * tcross[1];
        ti[2] -= radi * tcross[2];
        let tj = &mut torque[j];
        tj[0] -= radj * tcross[0];
        tj[1] -= radj * tcross[1];
        tj[2] -= radj * tcross[2];
    }
}

/// [`lanes_phase2`] compiled for the widest vector unit found at run time (`simd`, from
/// [`Simd::detect`]); every variant does the same IEEE operations, so the results are the same
/// bits on any processor.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn lanes_phase2_dispatch(
    simd: Simd,
    ctx: &PairCtx,
    consts: &[[f64; 4]],
    touching: &[u32],
    shear_all: &mut [[f64; 3]],
    sums: Sums,
    record: bool,
    max_ov: &mut f64,
    violation: &mut Option<Violation>,
    ids: &[u32],
) -> usize {
    #[cfg(target_arch = "x86_64")]
    if simd == Simd::Avx2 {
        // SAFETY: `Simd::Avx2` is only ever set when the processor reports AVX2.
        return unsafe {
            lanes_phase2_avx2(
                ctx, consts, touching, shear_all, sums, record, max_ov, violation, ids,
            )
        };
    }
    let _ = simd;
    lanes_phase2(
        ctx, consts, touching, shear_all, sums, record, max_ov, violation, ids,
    )
}

/// [`lanes_phase2`] with AVX2 enabled (four lanes in one register; no FMA, so no operation is
/// fused).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
unsafe fn lanes_phase2_avx2(
    ctx: &PairCtx,
    consts: &[[f64; 4]],
    touching: &[u32],
    shear_all: &mut [[f64; 3]],
    sums: Sums,
    record: bool,
    max_ov: &mut f64,
    violation: &mut Option<Violation>,
    ids: &[u32],
) -> usize {
    lanes_phase2(
        ctx, consts, touching, shear_all, sums, record, max_ov, violation, ids,
    )
}

/// What the frictional pair lanes add to: the grains' forces and torques, both zero on entry
/// when there are four-component sums (one of each per grain, zero on entry and on return).
type Sums<'a> = (
    &'a mut [[f64; 3]],
    &'a mut [[f64; 3]],
    Option<&'a mut [LaneSum]>,
);

/// The pair lanes sum into [`LaneSum`]s up to this many grains (their sums, 64 bytes a grain,
/// then fit in 128 KiB) and straight into the grains' forces and torques above it: a
/// performance choice, the bits being the same either way. Measured on 2026-12-24
/// (`bench_engine --child SCENE,no_observables,T`, alternating runs, medians): with the sums,
/// the 60-grain quasi2d_random 1.01-1.04x and the 60-grain ordered BL packing 1.09x faster, the
/// 1440-grain 24-module packing 1.06x faster, the 2600-grain cubic3d 1.03x slower (the pass
/// that hands the sums to the grains costs more there than the vector additions save).
const LANE_SUMS_MAX_GRAINS: usize = 2048;

/// One grain's `[force, torque]` sums of the pair lanes, `[x, y, z, 0]` each (N, N m), on one
/// 64-byte cache line.
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(64))]
struct LaneSum([[f64; 4]; 2]);

/// The vector unit the lane kernels are compiled for, found once per simulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Simd {
    /// The target's baseline (SSE2 on x86-64: two lanes per register).
    Baseline,
    /// AVX2 (four lanes per register).
    Avx2,
}

impl Simd {
    fn detect() -> Simd {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            return Simd::Avx2;
        }
        Simd::Baseline
    }
}

/// Phase 2 of the single-thread frictional pair path on the touching pairs in groups of
/// [`lanes::LANES`] ([`lanes_batches`]): histories written back, overlap violations and the
/// largest overlap noted, and the forces and torques added pair by pair in list order, exactly
/// as the scalar loop ([`add_pair`]) does; with four-component sums ([`Sums`]) to one
/// `[x, y, z, 0]` sum of each per grain (one vector addition instead of three scalar ones),
/// which then becomes the grain's force and torque: those are zero on entry and the lanes'
/// terms come first, so each grain sums the same terms in the same order (`0 + a = a` for
/// every sum `a`, a force sum never being -0). The four-component sums are zero again on
/// return. `consts` holds per listed pair
/// `[R_i, R_j, m_eff, min(R_i, R_j)]` ([`pair_consts`]). Returns how many leading pairs it
/// handled (a multiple of [`lanes::LANES`]); the caller does the rest.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn lanes_phase2(
    ctx: &PairCtx,
    consts: &[[f64; 4]],
    touching: &[u32],
    shear_all: &mut [[f64; 3]],
    sums: Sums,
    record: bool,
    max_ov: &mut f64,
    violation: &mut Option<Violation>,
    ids: &[u32],
) -> usize {
    let n = ctx.pos.len();
    let (force, torque, acc) = sums;
    let (force, torque) = (&mut force[..n], &mut torque[..n]);
    // the violation and overlap bookkeeping is written out in both closures: one closure for
    // it, called from both, measured 1.035x slower on the ordered BL packing (9 alternating
    // `bench_engine --child quasi2d_ordered_bl,no_observables,2` runs)
    let Some(acc) = acc else {
        return lanes_batches(ctx, consts, touching, shear_all, 0, |_, [i, j], o| {
            if o.overlap > ctx.frac * o.rmin {
                note_violation(violation, ids, [i, j], o.overlap, o.rmin);
            }
            if record {
                *max_ov = max_ov.max(o.overlap / o.rmin);
            }
            scatter_pair::<true>(force, torque, [i, j], o.f, o.tcross, (o.radi, o.radj));
        });
    };
    let acc = &mut acc[..n];
    let done = lanes_batches(ctx, consts, touching, shear_all, 0, |_, [i, j], o| {
        if o.overlap > ctx.frac * o.rmin {
            note_violation(violation, ids, [i, j], o.overlap, o.rmin);
        }
        if record {
            *max_ov = max_ov.max(o.overlap / o.rmin);
        }
        // `scatter_pair` on four-component sums: the same operations on x, y and z
        let f = [o.f[0], o.f[1], o.f[2], 0.0];
        let tc = [o.tcross[0], o.tcross[1], o.tcross[2], 0.0];
        let ai = &mut acc[i].0;
        for c in 0..4 {
            ai[0][c] += f[c];
        }
        for c in 0..4 {
            ai[1][c] -= o.radi * tc[c];
        }
        let aj = &mut acc[j].0;
        for c in 0..4 {
            aj[0][c] -= f[c];
        }
        for c in 0..4 {
            aj[1][c] -= o.radj * tc[c];
        }
    });
    // the sums to the grains (every grain's force and torque are still zero here: the lanes
    // come first), and back to zero for the next evaluation
    for ((f, t), a) in force.iter_mut().zip(torque.iter_mut()).zip(acc.iter_mut()) {
        let s = &a.0;
        *f = [s[0][0], s[0][1], s[0][2]];
        *t = [s[1][0], s[1][1], s[1][2]];
        *a = LaneSum::default();
    }
    done
}

/// One pair's result out of [`lanes_batches`].
struct LaneOut {
    /// Force on grain i, N, and `(del / r) x F_t`, N.
    f: [f64; 3],
    tcross: [f64; 3],
    /// Overlap, m, and `min(R_i, R_j)`, `R_i`, `R_j`, m.
    overlap: f64,
    rmin: f64,
    radi: f64,
    radj: f64,
}

/// The frictional contact law ([`lanes::hertz_history_x4`]) on the touching pairs in groups of
/// [`lanes::LANES`]: the updated histories written back (`shear[p - base]` is pair `p`'s), then
/// `emit(p, [i, j], result)` called pair by pair in list order. Returns how many leading pairs
/// it handled (a multiple of [`lanes::LANES`]).
#[inline(always)]
fn lanes_batches(
    ctx: &PairCtx,
    consts: &[[f64; 4]],
    touching: &[u32],
    shear: &mut [[f64; 3]],
    base: usize,
    mut emit: impl FnMut(usize, [usize; 2], &LaneOut),
) -> usize {
    use lanes::{hertz_history_x4, PairsIn, LANES};
    // every per-grain array cut to the grain count and every per-pair one to the pair count,
    // so that one bounds test per index covers all of them
    let n = ctx.pos.len();
    let (pos, vel, omega) = (&ctx.pos[..n], &ctx.vel[..n], &ctx.omega[..n]);
    let np = ctx.pairs.len();
    let (pairs, shifts, consts) = (&ctx.pairs[..np], &ctx.shifts[..np], &consts[..np]);
    let chunks = touching.chunks_exact(LANES);
    let done = touching.len() - chunks.remainder().len();
    for q in chunks {
        let p: [usize; LANES] = [q[0] as usize, q[1] as usize, q[2] as usize, q[3] as usize];
        let ij: [[usize; 2]; LANES] = map4(p, |p| {
            let [i, j] = pairs[p];
            [i as usize, j as usize]
        });
        // `x_i - (x_j + shift)`, as in `pair_geometry`
        let del3: [[f64; 3]; LANES] = from_fn4(|l| {
            let (xi, xj, sh) = (pos[ij[l][0]], pos[ij[l][1]], shifts[p[l]]);
            [
                xi[0] - (xj[0] + sh[0]),
                xi[1] - (xj[1] + sh[1]),
                xi[2] - (xj[2] + sh[2]),
            ]
        });
        let k: [[f64; 4]; LANES] = map4(p, |p| consts[p]);
        let comp = |a: &[[f64; 3]; LANES], c: usize| [a[0][c], a[1][c], a[2][c], a[3][c]];
        let per3 = |a: [[f64; 3]; LANES]| [comp(&a, 0), comp(&a, 1), comp(&a, 2)];
        let kc = |c: usize| [k[0][c], k[1][c], k[2][c], k[3][c]];
        let inp = PairsIn {
            del: per3(del3),
            vi: per3(map4(ij, |ij| vel[ij[0]])),
            vj: per3(map4(ij, |ij| vel[ij[1]])),
            wi: per3(map4(ij, |ij| omega[ij[0]])),
            wj: per3(map4(ij, |ij| omega[ij[1]])),
            shear: per3(map4(p, |p| shear[p - base])),
            radi: kc(0),
            radj: kc(1),
            meff: kc(2),
            rmin: kc(3),
        };
        let o = hertz_history_x4(ctx.c, &inp, ctx.dt, ctx.update);
        for l in 0..LANES {
            shear[p[l] - base] = [o.shear[0][l], o.shear[1][l], o.shear[2][l]];
        }
        for l in 0..LANES {
            let out = LaneOut {
                f: [o.f[0][l], o.f[1][l], o.f[2][l]],
                tcross: [o.tcross[0][l], o.tcross[1][l], o.tcross[2][l]],
                overlap: o.overlap[l],
                rmin: inp.rmin[l],
                radi: inp.radi[l],
                radj: inp.radj[l],
            };
            emit(p[l], ij[l], &out);
        }
    }
    done
}

/// The first overlap violation of a force evaluation (later ones are ignored).
#[cold]
#[inline(never)]
fn note_violation(
    violation: &mut Option<Violation>,
    ids: &[u32],
    [i, j]: [usize; 2],
    overlap: f64,
    rmin: f64,
) {
    violation.get_or_insert_with(|| Violation {
        who: format!("grains {} and {}", ids[i], ids[j]),
        overlap,
        fraction: overlap / rmin,
    });
}

/// Per listed pair `[R_i, R_j, m_eff, min(R_i, R_j)]` with `m_eff = m_i m_j / (m_i + m_j)`:
/// the operations of [`pair_contact`], done once per list build.
fn pair_consts(radius: &[f64], mass: &[f64], [i, j]: [u32; 2]) -> [f64; 4] {
    let (i, j) = (i as usize, j as usize);
    let (radi, radj) = (radius[i], radius[j]);
    let (mi, mj) = (mass[i], mass[j]);
    [radi, radj, mi * mj / (mi + mj), radi.min(radj)]
}

/// What a checkpoint holds beyond the grain state: the neighbour-list reference positions and
/// every non-zero tangential history, so that a resumed run continues bit for bit.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct EngineSnapshot {
    /// Steps taken since t = 0.
    pub step: u64,
    /// The grains.
    pub state: State,
    /// The positions the neighbour list was last built from, m.
    pub xref: Vec<[f64; 3]>,
    /// Every pair with a non-zero tangential history, in list order, and its history, m.
    pub pair_history: Vec<([u32; 2], [f64; 3])>,
    /// Per wall, one tangential history per grain (empty for a frictionless wall), m; then per
    /// curved wall: a cylinder's history per grain, or a cone's three entries per grain
    /// (`[n, iwall_0, iwall_1]` as numbers, then the two stored histories). Kept in this one
    /// field so that the checkpoint format of plane-only scenes is unchanged.
    pub wall_history: Vec<Vec<[f64; 3]>>,
}

impl Simulation {
    /// Capture the full dynamical state.
    pub fn snapshot(&self) -> EngineSnapshot {
        let pair_history = if self.nl.history {
            self.nl
                .pairs
                .iter()
                .zip(&self.nl.shear)
                .filter(|(_, s)| **s != [0.0; 3])
                .map(|(p, s)| (*p, *s))
                .collect()
        } else {
            Vec::new()
        };
        EngineSnapshot {
            step: self.step,
            state: self.state.clone(),
            xref: self.nl.xref.clone(),
            pair_history,
            wall_history: self
                .walls
                .iter()
                .map(|w| w.history.clone())
                .chain(self.surfaces.iter().map(surface_history_entries))
                .collect(),
        }
    }

    /// Rebuild a simulation from a snapshot taken with the same configuration: the neighbour
    /// list is rebuilt from the reference positions it was built from, histories and forces are
    /// restored, nothing is recomputed.
    pub fn restore(snap: EngineSnapshot, cfg: SimConfig) -> Result<Simulation, RunError> {
        let mut sim = Simulation::new(snap.state.clone(), cfg)?;
        sim.state = snap.state;
        sim.step = snap.step;
        let geom = sim.geom;
        sim.nl.rebuild(&snap.xref, &geom, false);
        let now = std::mem::replace(&mut sim.state.pos, snap.xref.clone());
        sim.rebuild_wall_candidates();
        sim.state.pos = now;
        if sim.nl.history {
            let mut b = 0usize;
            for (key, s) in snap.pair_history {
                while b < sim.nl.pairs.len() && sim.nl.pairs[b] < key {
                    b += 1;
                }
                if b < sim.nl.pairs.len() && sim.nl.pairs[b] == key {
                    sim.nl.shear[b] = s;
                } else {
                    return Err(RunError::Checkpoint {
                        file: String::new(),
                        message: format!("history of pair {key:?} has no neighbour-list entry"),
                    });
                }
            }
        }
        if snap.wall_history.len() != sim.walls.len() + sim.surfaces.len() {
            return Err(RunError::Checkpoint {
                file: String::new(),
                message: "wall count differs from the scene".into(),
            });
        }
        let mut hist = snap.wall_history.into_iter();
        for (w, h) in sim.walls.iter_mut().zip(hist.by_ref()) {
            if w.frictional {
                w.history = h;
            }
        }
        for (w, h) in sim.surfaces.iter_mut().zip(hist) {
            restore_surface_history(w, h)?;
        }
        Ok(sim)
    }
}

/// A curved wall's histories as checkpoint entries (see [`EngineSnapshot::wall_history`]).
fn surface_history_entries(w: &SurfaceWall) -> Vec<[f64; 3]> {
    match w.shape {
        Shape::Cylinder(_) => w.history.clone(),
        Shape::Cone(_) => w
            .region_history
            .iter()
            .flat_map(|h| {
                [
                    [h.n as f64, h.iwall[0] as f64, h.iwall[1] as f64],
                    h.h[0],
                    h.h[1],
                ]
            })
            .collect(),
    }
}

/// The inverse of [`surface_history_entries`], for a wall built with the same configuration.
fn restore_surface_history(w: &mut SurfaceWall, h: Vec<[f64; 3]>) -> Result<(), RunError> {
    if !w.frictional {
        return Ok(());
    }
    let bad = |m: String| RunError::Checkpoint {
        file: String::new(),
        message: format!("history of curved wall {}: {m}", w.name),
    };
    match w.shape {
        Shape::Cylinder(_) => {
            if h.len() != w.history.len() {
                return Err(bad(format!(
                    "{} entries for {} grains",
                    h.len(),
                    w.history.len()
                )));
            }
            w.history = h;
        }
        Shape::Cone(_) => {
            if h.len() != 3 * w.region_history.len() {
                return Err(bad(format!(
                    "{} entries for {} grains (3 each)",
                    h.len(),
                    w.region_history.len()
                )));
            }
            for (r, e) in w.region_history.iter_mut().zip(h.chunks_exact(3)) {
                let [n, i0, i1] = e[0];
                let small = |v: f64| (0.0..=3.0).contains(&v) && v.fract() == 0.0;
                if !(small(n) && n <= 2.0 && small(i0) && small(i1)) {
                    return Err(bad(format!("bad contact record {:?}", e[0])));
                }
                *r = RegionHistory {
                    n: n as u8,
                    iwall: [i0 as u8, i1 as u8],
                    h: [e[1], e[2]],
                };
            }
        }
    }
    Ok(())
}

/// Two angular half kicks with the same torques, one after the other (see [`rotate`]).
#[inline(always)]
fn rotate_twice(omega: &mut [[f64; 3]], torque: &[[f64; 3]], dtirot: &[f64]) {
    for ((w, t), r) in omega.iter_mut().zip(torque).zip(dtirot) {
        w[0] += r * t[0];
        w[1] += r * t[1];
        w[2] += r * t[2];
        w[0] += r * t[0];
        w[1] += r * t[1];
        w[2] += r * t[2];
    }
}

/// Angular half kick `w += (dt/2) T / (0.4 m R^2)` (the factor is precomputed per grain).
#[inline(always)]
fn rotate(omega: &mut [[f64; 3]], torque: &[[f64; 3]], dtirot: &[f64]) {
    for ((w, t), r) in omega.iter_mut().zip(torque).zip(dtirot) {
        w[0] += r * t[0];
        w[1] += r * t[1];
        w[2] += r * t[2];
    }
}
