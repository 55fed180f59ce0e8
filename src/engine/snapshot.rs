//! The checkpoint state of a simulation: what [`Simulation::snapshot`] captures beyond the
//! grains and how [`Simulation::restore`] rebuilds a simulation that continues bit for bit.

use super::{SimConfig, Simulation};
use crate::model::state::State;
use crate::model::surfaces::{RegionHistory, Shape, SurfaceWall};
use crate::util::error::RunError;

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
