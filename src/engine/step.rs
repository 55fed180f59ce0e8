//! The stepping loop: velocity Verlet in LAMMPS's order (the module docs of
//! [`crate::engine`]), dispatched once per [`Simulation::run`] to a loop monomorphised over the
//! effects, and the force evaluation's order (pairs, planes, curved walls, gravity).

use super::{Simd, Simulation};
use crate::model::state::INERTIA_FACTOR;
use crate::util::error::RunError;

impl Simulation {
    /// Advance `n` steps: on the threads of [`Simulation::thread_plan`] (`threaded.rs`) when
    /// there are several and the steps need nothing the threaded step does not do (records
    /// asked for by [`Simulation::set_needs`], a list not matching the grains), otherwise on
    /// this thread. Both give the same bits.
    pub fn run(&mut self, n: u64) -> Result<(), RunError> {
        let e = self.effects;
        let team = self.exec.team.is_some()
            && n > 0
            && !self.records.needs.records()
            && self.nl.xref.len() == self.state.len();
        match (e.pair_friction, e.rotation, e.gravity, team) {
            (true, _, true, false) => self.advance::<true, true, true>(n),
            (true, _, false, false) => self.advance::<true, true, false>(n),
            (false, true, true, false) => self.advance::<false, true, true>(n),
            (false, true, false, false) => self.advance::<false, true, false>(n),
            (false, false, true, false) => self.advance::<false, false, true>(n),
            (false, false, false, false) => self.advance::<false, false, false>(n),
            (true, _, true, true) => self.advance_team::<true, true, true>(n),
            (true, _, false, true) => self.advance_team::<true, true, false>(n),
            (false, true, true, true) => self.advance_team::<false, true, true>(n),
            (false, true, false, true) => self.advance_team::<false, true, false>(n),
            (false, false, true, true) => self.advance_team::<false, false, true>(n),
            (false, false, false, true) => self.advance_team::<false, false, false>(n),
        }
    }

    pub(super) fn advance<const PF: bool, const RF: bool, const G: bool>(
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
    /// step first; returns whether the list needs a rebuild ([`NeighborList::needs_rebuild`](crate::model::neighbor::NeighborList::needs_rebuild),
    /// evaluated on the drifted positions in the same pass).
    #[inline]
    pub(super) fn kick_drift<const RF: bool, const TWICE: bool>(&mut self) -> bool {
        let n = self.state.len();
        if self.nl.xref.len() != n {
            if TWICE {
                self.half_kick::<RF>();
            }
            self.half_kick_drift::<RF>();
            return true;
        }
        #[cfg(target_arch = "x86_64")]
        if self.exec.simd == Simd::Avx2 {
            // SAFETY: `Simd::Avx2` is only ever set when the processor reports AVX2.
            return unsafe { self.kick_drift_avx2::<RF, TWICE>() };
        }
        self.kick_drift_pass::<RF, TWICE>()
    }

    /// The pass of [`Self::kick_drift`] once the list matches the grains.
    #[inline(always)]
    pub(super) fn kick_drift_pass<const RF: bool, const TWICE: bool>(&mut self) -> bool {
        let s = &mut self.state;
        let g = KickGrains {
            pos: &mut s.pos,
            vel: &mut s.vel,
            omega: &mut s.omega,
            force: &s.force,
            torque: &s.torque,
            dtfm3: &self.kick.dtfm3,
            dtirot: &self.kick.dtirot,
            xref: &self.nl.xref,
        };
        kick_drift_grains::<RF, TWICE>(g, self.dt, self.nl.skin)
    }

    #[inline]
    pub(super) fn half_kick_drift<const RF: bool>(&mut self) {
        let dt = self.dt;
        let s = &mut self.state;
        let vel = s.vel.as_flattened_mut();
        let pos = s.pos.as_flattened_mut();
        for (((v, x), f), m) in vel
            .iter_mut()
            .zip(pos.iter_mut())
            .zip(s.force.as_flattened())
            .zip(&self.kick.dtfm3)
        {
            *v += m * f;
            *x += dt * *v;
        }
        if RF {
            rotate(&mut s.omega, &s.torque, &self.kick.dtirot);
        }
    }

    #[inline]
    pub(super) fn half_kick<const RF: bool>(&mut self) {
        let s = &mut self.state;
        half_kick_grains::<RF>(
            &mut s.vel,
            &mut s.omega,
            (&s.force, &s.torque),
            (&self.kick.dtfm3, &self.kick.dtirot),
        );
    }

    /// Wrap periodic coordinates into `[lo, hi)` and count the images (LAMMPS `Domain::pbc`).
    pub(super) fn wrap(&mut self) {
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
    /// torque; any grain's translational (`m |v|^2 / 2`) or rotational (`I |w|^2 / 2`,
    /// `I = 0.4 m R^2`) kinetic energy (a finite but huge velocity overflows there: 1e155 m/s);
    /// and the sums of both over the grains, which the time series reports. The error names the grain, the step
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
            let w = 0.5 * INERTIA_FACTOR * m * r * r * norm2(s.omega[k]);
            if !w.is_finite() {
                return Err(bad(
                    k,
                    format!(
                        "rotational energy I |w|^2 / 2 = {w:?} J (I = 0.4 m R^2; angular velocity = {:?} rad/s)",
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

    pub(super) fn check_violation(&mut self) -> Result<(), RunError> {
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

    pub(super) fn compute_forces_dispatch(&mut self, update: bool) {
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

    pub(super) fn compute_forces<const PF: bool, const RF: bool, const G: bool>(
        &mut self,
        update: bool,
    ) {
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
        if self.records.needs.records() {
            self.records.max_overlap = 0.0;
        }
        self.pair_forces_direct::<PF>(update);
        self.wall_forces_all(update);
        if !self.surfaces.is_empty() {
            self.surface_forces_all(update);
        }
        if G {
            // the weight `m g` per coordinate, recomputed when gravity changes
            let g = self.gravity;
            let n = self.state.len();
            if self.kick.weight_g != Some(g) || self.kick.weight.len() != 3 * n {
                self.kick.weight.clear();
                self.kick.weight.extend(
                    self.state
                        .mass
                        .iter()
                        .flat_map(|&m| [m * g[0], m * g[1], m * g[2]]),
                );
                self.kick.weight_g = Some(g);
            }
            add_weight(&mut self.state.force, &self.kick.weight);
        }
    }
}

/// The arrays of the kicks and the drift: the whole state (single thread) or the grains one
/// member of the threaded engine owns.
pub(super) struct KickGrains<'a> {
    pub(super) pos: &'a mut [[f64; 3]],
    pub(super) vel: &'a mut [[f64; 3]],
    pub(super) omega: &'a mut [[f64; 3]],
    pub(super) force: &'a [[f64; 3]],
    pub(super) torque: &'a [[f64; 3]],
    /// `(dt/2) / m` of each grain, once per axis, and `(dt/2) / (0.4 m R^2)`.
    pub(super) dtfm3: &'a [f64],
    pub(super) dtirot: &'a [f64],
    /// The positions the neighbour list was built from.
    pub(super) xref: &'a [[f64; 3]],
}

/// Half kick and drift of the grains of `g`, with (`TWICE`) the closing half kick of the
/// previous step first; returns whether some grain moved more than half the `skin` since the
/// list was built (evaluated on the drifted positions in the same pass).
#[inline(always)]
pub(super) fn kick_drift_grains<const RF: bool, const TWICE: bool>(
    g: KickGrains,
    dt: f64,
    skin: f64,
) -> bool {
    // per coordinate (the factor repeated for the three axes of a grain)
    let vel = g.vel.as_flattened_mut();
    let pos = g.pos.as_flattened_mut();
    for (((v, x), f), m) in vel
        .iter_mut()
        .zip(pos.iter_mut())
        .zip(g.force.as_flattened())
        .zip(g.dtfm3)
    {
        if TWICE {
            *v += m * f;
        }
        *v += m * f;
        *x += dt * *v;
    }
    let trig = 0.25 * skin * skin;
    let mut far = false;
    for (x, q) in g.pos.iter().zip(g.xref) {
        let d = [x[0] - q[0], x[1] - q[1], x[2] - q[2]];
        let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        far |= !(d2 <= trig);
    }
    if RF {
        if TWICE {
            rotate_twice(g.omega, g.torque, g.dtirot);
        } else {
            rotate(g.omega, g.torque, g.dtirot);
        }
    }
    far
}

/// The closing half kick `v += (dt/2) f / m`, `w += (dt/2) T / I` of a step.
#[inline(always)]
pub(super) fn half_kick_grains<const RF: bool>(
    vel: &mut [[f64; 3]],
    omega: &mut [[f64; 3]],
    (force, torque): (&[[f64; 3]], &[[f64; 3]]),
    (dtfm3, dtirot): (&[f64], &[f64]),
) {
    let vel = vel.as_flattened_mut();
    for ((v, f), m) in vel.iter_mut().zip(force.as_flattened()).zip(dtfm3) {
        *v += m * f;
    }
    if RF {
        rotate(omega, torque, dtirot);
    }
}

/// The weight `m g` (per coordinate) added to the forces.
#[inline(always)]
pub(super) fn add_weight(force: &mut [[f64; 3]], weight: &[f64]) {
    for (f, w) in force.as_flattened_mut().iter_mut().zip(weight) {
        *f += w;
    }
}

/// Two angular half kicks with the same torques, one after the other (see [`rotate`]).
#[inline(always)]
pub(super) fn rotate_twice(omega: &mut [[f64; 3]], torque: &[[f64; 3]], dtirot: &[f64]) {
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
pub(super) fn rotate(omega: &mut [[f64; 3]], torque: &[[f64; 3]], dtirot: &[f64]) {
    for ((w, t), r) in omega.iter_mut().zip(torque).zip(dtirot) {
        w[0] += r * t[0];
        w[1] += r * t[1];
        w[2] += r * t[2];
    }
}
