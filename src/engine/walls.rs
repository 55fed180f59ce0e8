//! The flat walls: contact candidates at each list build, then per wall a touch pass over its
//! candidates and the contact law on the touching grains (LAMMPS `fix wall/gran hertz/history`
//! with a plane), four grains at a time through the lane kernel for a frictionless wall on a
//! step without records.

use super::pairs::clear_if_apart;
use super::simd::{map4, wall_lanes_dispatch, wall_touch_dispatch};
use super::{lanes, Needs, Simd, Simulation, Violation};
use crate::model::contact::{hertz_history, Coeffs};
use crate::model::walls::{GrainWallContact, WallForce};

impl Simulation {
    /// Wall contact candidates: grains whose distance to the range the plane sweeps is below
    /// `R + skin/2` at a rebuild (none of the others can touch before the next rebuild; their
    /// history is zeroed, as LAMMPS does for any grain not touching). A grain found behind a
    /// wall is reported as an overlap violation.
    pub(super) fn rebuild_wall_candidates(&mut self) {
        let half = 0.5 * self.nl.skin;
        let s = &self.state;
        self.wall_cache.cand.resize(self.walls.len(), Vec::new());
        self.wall_cache.cand_r2.resize(self.walls.len(), Vec::new());
        let lists = self
            .wall_cache
            .cand
            .iter_mut()
            .zip(self.wall_cache.cand_r2.iter_mut());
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

    pub(super) fn wall_forces_all(&mut self, update: bool) {
        let step = self.step;
        let dt = self.dt;
        let record = self.records.needs.records();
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
                self.records.wall_forces[w] = wf;
            }
        }
    }

    /// One wall against every grain (LAMMPS `FixWallGran::hertz_history` with a flat wall:
    /// `R_eff = R_i`, `m_eff = m_i`, wall velocity in the relative velocity).
    pub(super) fn wall_loop<const WF: bool, const AXIS: usize>(
        &mut self,
        w: usize,
        step: u64,
        dt: f64,
        update: bool,
    ) -> WallForce {
        let record = self.records.needs.records();
        if self.wall_cache.cand[w].is_empty() {
            // no grain can touch the wall before the next rebuild (the lid above a packing):
            // nothing to compute, not even where the wall is
            self.records.wall_contacts[w].clear();
            return WallForce::default();
        }
        let frac = self.max_overlap_fraction;
        let wall = &mut self.walls[w];
        let (pw, vw) = wall.position(step, dt);
        debug_assert_eq!(wall.axis, AXIS);
        let s = &mut self.state;
        let mut tot = WallForce::default();
        let mut max_ov = self.records.max_overlap;
        let keep = self.records.needs.contains(Needs::WALL_CONTACTS);
        let contacts = &mut self.records.wall_contacts[w];
        if record {
            contacts.clear();
        }
        let law = WallLaw {
            c: wall.coeffs,
            pw,
            vw,
            sign: wall.sign,
            frac,
            dt,
            update,
        };
        let mut g = Grains {
            pos: &s.pos,
            vel: &s.vel,
            omega: &s.omega,
            radius: &s.radius,
            mass: &s.mass,
            force: &mut s.force,
            torque: &mut s.torque,
        };
        let rec = if record {
            Some(WallRecord {
                tot: &mut tot,
                contacts,
                keep,
                max_ov: &mut max_ov,
            })
        } else {
            None
        };
        let bad = wall_pass::<WF, AXIS>(
            self.exec.simd,
            &law,
            &mut g,
            &mut wall.history,
            &self.wall_cache.cand[w],
            &self.wall_cache.cand_r2[w],
            &mut self.wall_cache.touch,
            rec,
        );
        if let Some((k, depth, rad)) = bad {
            self.violation.get_or_insert_with(|| Violation {
                who: format!("grain {} and wall {}", s.id[k], wall.name),
                overlap: depth,
                fraction: depth / rad,
            });
        }
        if record {
            self.records.max_overlap = max_ov;
        }
        tot
    }
}

/// The per-grain arrays of a force evaluation: the whole state (single thread) or the local
/// copy of a part of the grains (`threaded.rs`), indexed alike by every kernel.
pub(super) struct Grains<'a> {
    pub(super) pos: &'a [[f64; 3]],
    pub(super) vel: &'a [[f64; 3]],
    pub(super) omega: &'a [[f64; 3]],
    pub(super) radius: &'a [f64],
    pub(super) mass: &'a [f64],
    pub(super) force: &'a mut [[f64; 3]],
    pub(super) torque: &'a mut [[f64; 3]],
}

/// One flat wall's law and motion in a step: the coefficients, its position and velocity along
/// its axis, its sign, the overlap limit, the time step and whether histories are updated.
pub(super) struct WallLaw {
    pub(super) c: Coeffs,
    pub(super) pw: f64,
    pub(super) vw: f64,
    pub(super) sign: f64,
    pub(super) frac: f64,
    pub(super) dt: f64,
    pub(super) update: bool,
}

/// Where a wall pass with records puts them: the force totals, the contacts (`keep`) and the
/// largest overlap over the radius.
pub(super) struct WallRecord<'a> {
    pub(super) tot: &'a mut WallForce,
    pub(super) contacts: &'a mut Vec<GrainWallContact>,
    pub(super) keep: bool,
    pub(super) max_ov: &'a mut f64,
}

/// One flat wall against its candidates `cand` (grain indices into `g`, in increasing order,
/// with their `R^2`): phase 1 the touch test of every candidate, the touching ones compacted in
/// candidate order (the history of a grain not touching is zeroed); phase 2 the contact law on
/// the touching grains in candidate order, a frictionless wall without records four grains at
/// a time through the lane kernel (each grain touches a wall once, so every grain still adds the
/// same terms in the same order). Returns the first overlap violation `(grain, depth, R)`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn wall_pass<const WF: bool, const AXIS: usize>(
    simd: Simd,
    law: &WallLaw,
    g: &mut Grains,
    history: &mut [[f64; 3]],
    cand: &[u32],
    cand_r2: &[f64],
    touch: &mut Vec<u32>,
    mut rec: Option<WallRecord>,
) -> Option<(usize, f64, f64)> {
    let a = AXIS;
    let (c, pw, vw, frac, dt, update) = (&law.c, law.pw, law.vw, law.frac, law.dt, law.update);
    let record = rec.is_some();
    if touch.len() < cand.len() {
        touch.resize(cand.len(), 0);
    }
    let out = &mut touch[..cand.len()];
    // the arrays as local slices (their lengths stay in registers)
    let (pos, vel, omega, radius, mass) = (g.pos, g.vel, g.omega, g.radius, g.mass);
    let (force, torque) = (&mut g.force[..], &mut g.torque[..]);
    let history = &mut history[..];
    let n = wall_touch_dispatch::<WF, AXIS>(simd, pos, pw, cand, cand_r2, history, out);
    let mut dummy = [0.0; 3];
    let mut first = None;
    let done = if !WF && !record {
        let ctx = WallLanes {
            c,
            pw,
            vw,
            sign: law.sign,
            frac,
            pos,
            vel,
            radius,
            mass,
        };
        let (done, bad) = wall_lanes_dispatch::<AXIS>(simd, &ctx, &out[..n], force);
        first = bad;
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
        let depth = rad - law.sign * d;
        if depth > frac * rad && first.is_none() {
            first = Some((k, depth, rad));
        }
        if let Some(rec) = &mut rec {
            *rec.max_ov = rec.max_ov.max(overlap / rad);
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
            c, del, rsq, r, overlap, polyhertz, meff, vr, wsum, shear, dt, update,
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
        if let Some(rec) = &mut rec {
            let tot = &mut *rec.tot;
            tot.normal[a] += o.f[a] - o.ft[a];
            for b in 0..3 {
                if b != a {
                    tot.normal[b] += o.f[b] - o.ft[b];
                }
                tot.tangential[b] += o.ft[b];
            }
            tot.contacts += 1;
            if rec.keep {
                let mut normal = [0.0; 3];
                for b in 0..3 {
                    normal[b] = o.f[b] - o.ft[b];
                }
                rec.contacts.push(GrainWallContact {
                    grain: k as u32,
                    normal,
                    tangential: o.ft,
                    overlap,
                    capped: WF && o.capped,
                });
            }
        }
    }
    first
}

/// [`wall_touch_dispatch`] from candidate `first` on, `n` touching ones being already in `out`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn wall_touch<const WF: bool, const AXIS: usize>(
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

/// What the frictionless wall lanes read: the law, the wall's position and velocity along its
/// axis, its sign, the overlap limit and the grain arrays.
pub(super) struct WallLanes<'a> {
    pub(super) c: &'a Coeffs,
    pub(super) pw: f64,
    pub(super) vw: f64,
    pub(super) sign: f64,
    pub(super) frac: f64,
    pub(super) pos: &'a [[f64; 3]],
    pub(super) vel: &'a [[f64; 3]],
    pub(super) radius: &'a [f64],
    pub(super) mass: &'a [f64],
}

/// Phase 2 of a frictionless wall without records on the touching grains in groups of
/// [`lanes::LANES`] through `law` ([`lanes::wall_frictionless_x4`] or its AVX2 form, the same
/// bits), the forces added grain by grain in candidate order as the scalar loop does. Returns
/// how many leading grains it handled and the first overlap violation `(grain, depth, R)` (the
/// depth `R - sign d` beyond `frac R`).
#[inline(always)]
pub(super) fn wall_lanes<const AXIS: usize>(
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
