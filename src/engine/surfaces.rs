//! Curved walls in the force evaluation: LAMMPS `fix wall/gran hertz/history ... zcylinder`
//! and `fix wall/gran/region hertz/history` on a `region cone` (semantics and sources in
//! [`crate::model::surfaces`]). Evaluated after the planes, in scene order, and only when the
//! simulation has curved walls: a plane-only simulation never enters this module.
//!
//! Per contact the kernel is the planes' [`hertz_history`] with LAMMPS's inputs: `del` and
//! `rsq` from the geometry, `overlap = R - r`, `polyhertz` with the wall's curvature, `m_eff = m`,
//! the relative velocity `v - (0, 0, v_wall)`, `R w` for the rotation.

use super::{Needs, Simulation, Violation};
use crate::model::contact::{hertz_history, Coeffs, ContactOut};
use crate::model::state::State;
use crate::model::surfaces::{
    polyhertz, RegionHistory, Shape, SurfaceContact, TooManyContacts, CONE_MAX_CONTACTS,
};
use crate::model::walls::{GrainWallContact, WallForce};

impl Simulation {
    /// Candidates of every curved wall: grains whose distance to the wall over its whole
    /// motion ([`crate::model::surfaces::SurfaceWall::distance_bound`]) is below `R + skin/2`
    /// at a rebuild, in grain order; the others cannot touch before the next rebuild and their
    /// histories are cleared (LAMMPS clears them whenever a grain does not touch). A grain
    /// outside the container is reported as an overlap violation.
    pub(super) fn rebuild_surface_candidates(&mut self) {
        let half = 0.5 * self.nl.skin;
        let (step, dt) = (self.step, self.dt);
        let s = &self.state;
        self.wall_cache
            .surf_cand
            .resize(self.surfaces.len(), Vec::new());
        for (w, cand) in self
            .surfaces
            .iter_mut()
            .zip(self.wall_cache.surf_cand.iter_mut())
        {
            cand.clear();
            for k in 0..s.len() {
                let (x, r) = (s.pos[k], s.radius[k]);
                let behind = w.behind(x, step, dt);
                let d = w.distance_bound(x);
                if behind {
                    self.violation.get_or_insert_with(|| Violation {
                        who: format!("grain {} behind wall {}", s.id[k], w.name),
                        overlap: r + d,
                        fraction: (r + d) / r,
                    });
                }
                if behind || d < r + half {
                    cand.push(k as u32);
                } else if w.frictional {
                    match w.shape {
                        Shape::Cylinder(_) => w.history[k] = [0.0; 3],
                        Shape::Cone(_) => w.region_history[k] = RegionHistory::default(),
                    }
                }
            }
        }
    }

    /// Forces of every curved wall on its candidates.
    pub(super) fn surface_forces_all(&mut self, update: bool) {
        for w in 0..self.surfaces.len() {
            let wf = if self.surfaces[w].frictional {
                self.surface_loop::<true>(w, update)
            } else {
                self.surface_loop::<false>(w, update)
            };
            if self.records.needs.records() {
                self.records.surface_forces[w] = wf;
            }
        }
    }

    /// One curved wall against its candidates, in candidate order; the contacts of one grain
    /// in the geometry's order (cone: exterior, or side then `lo` then `hi`).
    fn surface_loop<const WF: bool>(&mut self, w: usize, update: bool) -> WallForce {
        let (step, dt) = (self.step, self.dt);
        let record = self.records.needs.records();
        let keep = self.records.needs.contains(Needs::WALL_CONTACTS);
        let frac = self.max_overlap_fraction;
        let wall = &mut self.surfaces[w];
        let dz = wall.displacement(step, dt);
        let vz = wall.velocity(step, dt);
        let law = wall.coeffs;
        let shape = wall.shape;
        let s = &mut self.state;
        let contacts = &mut self.records.surface_contacts[w];
        if record {
            contacts.clear();
        }
        let mut tot = WallForce::default();
        let mut max_ov = self.records.max_overlap;
        let mut dummy = [0.0; 3];
        for &k in &self.wall_cache.surf_cand[w] {
            let k = k as usize;
            let (x, rad) = (s.pos[k], s.radius[k]);
            let one = |cn: &SurfaceContact, shear: &mut [f64; 3], s: &mut State| {
                let overlap = rad - cn.r;
                let o = apply::<WF>(&law, cn, k, rad, overlap, vz, shear, s, dt, update);
                (o, overlap)
            };
            let mut seen: [(ContactOut, f64); CONE_MAX_CONTACTS] = Default::default();
            let mut nseen = 0;
            match shape {
                Shape::Cylinder(cyl) => match cyl.contact(x, rad) {
                    None => {
                        if WF {
                            wall.history[k] = [0.0; 3];
                        }
                    }
                    Some(cn) => {
                        let shear = if WF { &mut wall.history[k] } else { &mut dummy };
                        seen[0] = one(&cn, shear, s);
                        nseen = 1;
                    }
                },
                Shape::Cone(cone) => {
                    let cs = cone.surface_moved(x, dz, rad);
                    let list = cs.as_slice();
                    if list.len() > CONE_MAX_CONTACTS {
                        self.violation.get_or_insert_with(|| Violation {
                            who: format!(
                                "grain {} and wall {}: {} contacts (LAMMPS allows {})",
                                s.id[k],
                                wall.name,
                                list.len(),
                                CONE_MAX_CONTACTS
                            ),
                            overlap: rad - list[0].r,
                            fraction: (rad - list[0].r) / rad,
                        });
                    }
                    let list = &list[..list.len().min(CONE_MAX_CONTACTS)];
                    let slots = if WF {
                        let mut iw = [0u8; CONE_MAX_CONTACTS];
                        for (i, c) in list.iter().enumerate() {
                            iw[i] = c.iwall;
                        }
                        match wall.region_history[k].update(&iw[..list.len()]) {
                            Ok(c2r) => c2r,
                            Err(TooManyContacts(_)) => unreachable!("list cut to the limit"),
                        }
                    } else {
                        [0, 0]
                    };
                    for (ic, cn) in list.iter().enumerate() {
                        let shear = if WF {
                            &mut wall.region_history[k].h[slots[ic]]
                        } else {
                            &mut dummy
                        };
                        seen[ic] = one(cn, shear, s);
                    }
                    nseen = list.len();
                }
            }
            if nseen == 0 {
                continue;
            }
            let behind = wall.behind(x, step, dt);
            for (o, overlap) in &seen[..nseen] {
                let depth = if behind {
                    rad + (rad - overlap)
                } else {
                    *overlap
                };
                if depth > frac * rad {
                    self.violation.get_or_insert_with(|| Violation {
                        who: format!("grain {} and wall {}", s.id[k], wall.name),
                        overlap: depth,
                        fraction: depth / rad,
                    });
                }
                if record {
                    max_ov = max_ov.max(overlap / rad);
                    let mut normal = [0.0; 3];
                    for b in 0..3 {
                        normal[b] = o.f[b] - o.ft[b];
                        tot.normal[b] += normal[b];
                        tot.tangential[b] += o.ft[b];
                    }
                    tot.contacts += 1;
                    if keep {
                        contacts.push(GrainWallContact {
                            grain: k as u32,
                            normal,
                            tangential: o.ft,
                            overlap: *overlap,
                            capped: WF && o.capped,
                        });
                    }
                }
            }
        }
        if record {
            self.records.max_overlap = max_ov;
        }
        tot
    }
}

/// The contact law for one grain-wall contact, added to the grain's force and torque (LAMMPS
/// `FixWallGran::hertz_history` with `rwall` from the geometry).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn apply<const WF: bool>(
    law: &Coeffs,
    cn: &SurfaceContact,
    k: usize,
    rad: f64,
    overlap: f64,
    vz: f64,
    shear: &mut [f64; 3],
    s: &mut State,
    dt: f64,
    update: bool,
) -> ContactOut {
    let v = s.vel[k];
    // LAMMPS `v - vwall` with vwall = (0, 0, vz): `v_x - 0 = v_x` on the bits
    let vr = [v[0], v[1], v[2] - vz];
    let wsum = if WF {
        let om = s.omega[k];
        [rad * om[0], rad * om[1], rad * om[2]]
    } else {
        [0.0; 3]
    };
    let o = hertz_history::<WF, true>(
        law,
        cn.del,
        cn.rsq,
        cn.r,
        overlap,
        polyhertz(overlap, rad, cn.rwall),
        s.mass[k],
        vr,
        wsum,
        shear,
        dt,
        update,
    );
    let f = &mut s.force[k];
    f[0] += o.f[0];
    f[1] += o.f[1];
    f[2] += o.f[2];
    if WF {
        let t = &mut s.torque[k];
        t[0] -= rad * o.tcross[0];
        t[1] -= rad * o.tcross[1];
        t[2] -= rad * o.tcross[2];
    }
    o
}
