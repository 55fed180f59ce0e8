//! The cylindrical cell's collective rotation about its axis (paper Fig. 3d):
//!
//! ```text
//! Omega_c(t) = N^-1 sum_i |r_i|^-2 (r_i x v_i)_z = N^-1 sum_i (x_i v_yi - y_i v_xi) / (x_i^2 + y_i^2)
//! ```
//!
//! rad/s, with `r_i = (x_i, y_i)` the grain's position in the horizontal plane measured from the
//! cell's axis (the z axis through `x = y = 0`, where the scene's curved walls stand). The
//! paper writes `|r_i|`; we read `r_i` as the horizontal position from the axis, which makes
//! each term the grain's angular velocity about the axis (with the 3D position the term would
//! depend on where z = 0 is). A grain exactly on the axis has no defined angle and contributes
//! 0 (it still counts in `N`).
//!
//! [`SwirlRecorder`] samples `Omega_c(t)` together with the coordination number `Z(t)`
//! ([`super::coordination`], neighbour margin `delta`) every `every` steps, for the co-variation
//! of Fig. 3d. Cost: `O(N)` for `Omega_c` and one cell-list build for `Z` per sample, on the
//! sampled steps only, and nothing unless a run asks for it
//! ([`crate::study::claims::run::Probes::swirl_every`]); it reads the state and never writes it.
//! Memory: two `f32` per sample.

use super::{Frame, Observer};
use crate::engine::Simulation;
use serde::{Deserialize, Serialize};

/// `Omega_c = N^-1 sum_i (x_i v_yi - y_i v_xi) / (x_i^2 + y_i^2)` of positions `pos` (m) and
/// velocities `vel` (m/s), rad/s; grains on the axis contribute 0; 0 for no grain.
pub fn collective_rotation(pos: &[[f64; 3]], vel: &[[f64; 3]]) -> f64 {
    if pos.is_empty() {
        return 0.0;
    }
    let mut s = 0.0;
    for (x, v) in pos.iter().zip(vel) {
        let r2 = x[0] * x[0] + x[1] * x[1];
        if r2 > 0.0 {
            s += (x[0] * v[1] - x[1] * v[0]) / r2;
        }
    }
    s / pos.len() as f64
}

/// Records `Z(t)` and `Omega_c(t)` every `every` steps.
pub struct SwirlRecorder {
    origin: u64,
    every: u64,
    delta: f64,
    record: SwirlRecord,
}

/// What a [`SwirlRecorder`] recorded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SwirlRecord {
    /// Sampling interval, s.
    pub interval: f64,
    /// The neighbour margin `delta` of `Z`, m.
    pub delta: f64,
    /// `Z` at every sample (the first one interval after the start).
    pub z: Vec<f32>,
    /// `Omega_c` at every sample, rad/s.
    pub omega_c: Vec<f32>,
}

impl SwirlRecorder {
    /// Start at the simulation's current step: a sample every `every` steps (0 counts as 1)
    /// with the neighbour margin `delta`, m.
    pub fn start(sim: &Simulation, every: u64, delta: f64) -> SwirlRecorder {
        let every = every.max(1);
        SwirlRecorder {
            origin: sim.step,
            every,
            delta,
            record: SwirlRecord {
                interval: every as f64 * sim.dt,
                delta,
                z: Vec::new(),
                omega_c: Vec::new(),
            },
        }
    }

    /// The record.
    pub fn finish(self) -> SwirlRecord {
        self.record
    }
}

impl Observer for SwirlRecorder {
    fn every(&self) -> u64 {
        self.every
    }
    fn origin(&self) -> u64 {
        self.origin
    }
    fn observe(&mut self, f: &Frame) {
        let s = &f.sim.state;
        self.record
            .z
            .push(super::coordination(f.sim, self.delta) as f32);
        self.record
            .omega_c
            .push(collective_rotation(&s.pos, &s.vel) as f32);
    }
}

/// Version of [`SwirlRecord`]'s meaning; part of the key of the members with
/// [`crate::study::claims::run::Probes::swirl_every`] only.
pub const SWIRL_FORMAT: u32 = 1;
