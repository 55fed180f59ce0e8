//! The contact network's coordination number and the centre of mass's velocity as time series
//! (paper Fig. 3a-c): `Z(t) = N^-1 sum_{i != j} Theta(R_i + R_j + delta - |r_ij|)`
//! ([`super::coordination`], a fresh cell list of skin `delta` at the sampled step) and
//! `V_x^CM(t)`, sampled together every `every` steps from the step the recorder was started at.
//!
//! Cost: one cell-list build of the packing (`O(N)`) per sample, on the sampled steps only, and
//! nothing unless a run asks for it ([`crate::study::claims::run::Probes::contacts_every`]); it reads
//! the state and never writes it. Memory: two `f32` per sample.

use super::{Frame, Observer};
use crate::engine::Simulation;
use serde::{Deserialize, Serialize};

/// Records `Z(t)` and `V_x^CM(t)` every `every` steps.
pub struct ContactRecorder {
    origin: u64,
    every: u64,
    delta: f64,
    record: ContactRecord,
}

/// What a [`ContactRecorder`] recorded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactRecord {
    /// Sampling interval, s.
    pub interval: f64,
    /// The neighbour margin `delta` of `Z`, m.
    pub delta: f64,
    /// `Z` at every sample (the first one interval after the start).
    pub z: Vec<f32>,
    /// `V_x^CM` at every sample, m/s.
    pub vx: Vec<f32>,
    /// `V_y^CM` at every sample, m/s (the cubic cell's second free direction).
    pub vy: Vec<f32>,
}

impl ContactRecorder {
    /// Start at the simulation's current step: a sample every `every` steps (0 counts as 1)
    /// with the neighbour margin `delta`, m.
    pub fn start(sim: &Simulation, every: u64, delta: f64) -> ContactRecorder {
        let every = every.max(1);
        ContactRecorder {
            origin: sim.step,
            every,
            delta,
            record: ContactRecord {
                interval: every as f64 * sim.dt,
                delta,
                z: Vec::new(),
                vx: Vec::new(),
                vy: Vec::new(),
            },
        }
    }

    /// The record.
    pub fn finish(self) -> ContactRecord {
        self.record
    }
}

impl Observer for ContactRecorder {
    fn every(&self) -> u64 {
        self.every
    }
    fn origin(&self) -> u64 {
        self.origin
    }
    fn observe(&mut self, f: &Frame) {
        let (_, v) = f.cm();
        self.record
            .z
            .push(super::coordination(f.sim, self.delta) as f32);
        self.record.vx.push(v[0] as f32);
        self.record.vy.push(v[1] as f32);
    }
}

/// Version of [`ContactRecord`]'s meaning; part of the key of the members with
/// [`crate::study::claims::run::Probes::contacts_every`] only.
pub const CONTACTS_FORMAT: u32 = 1;
