//! Which plates the packing touches: how often the bottom layer is in flight (no grain on the
//! bottom plate) and how often, and how hard, the grains reach the lid (issue 28's regime map).
//!
//! [`TouchCounter`] asks the engine, every `every` steps from the step it was started at, for
//! the per-wall force totals ([`Needs::WALL_FORCES`]: per wall the number of grains touching it
//! and the summed normal force) and keeps counts only, so its memory does not grow with the
//! window:
//!
//! * **flight**: a sample in which no grain touches the bottom plate (the wall facing against
//!   gravity, [`super::bottom_wall`]). Only grains of the bottom layer can touch the plate, so
//!   this is the fraction of the time the whole bottom layer is airborne;
//! * **lid contact**: a sample in which at least one grain touches the lid (the first wall
//!   facing along gravity, [`lid_wall`]), with the number of such grains and the lid's summed
//!   normal force, kept as its time mean and its largest sample, both also in units of the
//!   packing's weight `M |g|`.
//!
//! The interval must resolve the grains' impacts on the plates (a contact lasts about 40 steps
//! of the paper's dt at the softened moduli, see the restitution ladder); the regime map uses
//! [`TOUCH_EVERY_STEPS`]. The engine fills its records on the sampled steps only and the
//! records never feed back into the forces, so the motion is bit-identical with or without the
//! counter, and a run that does not ask for it pays nothing.

use super::{Frame, Needs, Observer};
use crate::engine::Simulation;
use serde::{Deserialize, Serialize};

/// Sampling interval of the regime map's counter, steps: the claims' dense interval
/// ([`super::sliding::DENSE_EVERY_STEPS`], 74 samples per 100 Hz period at the paper's dt),
/// so that a run asking for both the sliding count and this counter samples the same steps.
pub const TOUCH_EVERY_STEPS: u64 = super::sliding::DENSE_EVERY_STEPS;

/// Version of [`TouchRecord`]'s meaning; part of the key of the runs that measure it.
pub const TOUCH_FORMAT: u32 = 1;

/// Index of the lid: the first wall whose normal points along gravity (grains below it).
pub fn lid_wall(sim: &Simulation) -> Option<usize> {
    let g = sim.gravity;
    sim.walls.iter().position(|w| w.sign * g[w.axis] > 0.0)
}

/// What a [`TouchCounter`] counted.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TouchRecord {
    /// Sampling interval, s.
    pub interval: f64,
    /// Samples taken.
    pub samples: usize,
    /// Whether the simulation has a bottom plate (otherwise no flight is counted).
    pub has_bottom: bool,
    /// Whether the simulation has a lid (otherwise no lid contact is counted).
    pub has_lid: bool,
    /// Samples with no grain on the bottom plate.
    pub flight_samples: usize,
    /// Grains on the bottom plate, summed over the samples.
    pub bottom_contacts: u64,
    /// Samples with at least one grain on the lid.
    pub lid_samples: usize,
    /// Grains on the lid, summed over the samples.
    pub lid_contacts: u64,
    /// The lid's normal force on the grains, `|F^N|` summed over the samples, N.
    pub lid_force_sum: f64,
    /// The largest sampled `|F^N|` of the lid, N.
    pub lid_force_max: f64,
    /// The packing's weight `M |g|`, N.
    pub weight: f64,
}

impl TouchRecord {
    /// Fraction of the samples with the bottom layer in flight (`NaN` without a sample or a
    /// bottom plate).
    pub fn flight_fraction(&self) -> f64 {
        if self.samples == 0 || !self.has_bottom {
            return f64::NAN;
        }
        self.flight_samples as f64 / self.samples as f64
    }

    /// Fraction of the samples with a grain on the lid (`NaN` without a sample; 0 without a
    /// lid).
    pub fn lid_fraction(&self) -> f64 {
        if self.samples == 0 {
            return f64::NAN;
        }
        self.lid_samples as f64 / self.samples as f64
    }

    /// Time mean of the lid's normal force over the packing's weight (`NaN` without a sample).
    pub fn lid_force_over_weight(&self) -> f64 {
        if self.samples == 0 {
            return f64::NAN;
        }
        self.lid_force_sum / self.samples as f64 / self.weight
    }

    /// The largest sampled lid force over the packing's weight.
    pub fn lid_force_max_over_weight(&self) -> f64 {
        self.lid_force_max / self.weight
    }
}

/// Counts, every `every` steps, the grains touching the bottom plate and the lid (module doc).
pub struct TouchCounter {
    origin: u64,
    every: u64,
    bottom: Option<usize>,
    lid: Option<usize>,
    record: TouchRecord,
}

impl TouchCounter {
    /// Start at the simulation's current step, a sample every `every` steps (0 counts as 1).
    pub fn start(sim: &Simulation, every: u64) -> TouchCounter {
        let every = every.max(1);
        let bottom = super::bottom_wall(sim);
        let lid = lid_wall(sim);
        let g = sim.gravity;
        TouchCounter {
            origin: sim.step,
            every,
            bottom,
            lid,
            record: TouchRecord {
                interval: every as f64 * sim.dt,
                samples: 0,
                has_bottom: bottom.is_some(),
                has_lid: lid.is_some(),
                flight_samples: 0,
                bottom_contacts: 0,
                lid_samples: 0,
                lid_contacts: 0,
                lid_force_sum: 0.0,
                lid_force_max: 0.0,
                weight: sim.state.total_mass() * (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt(),
            },
        }
    }

    /// The counts.
    pub fn finish(&self) -> TouchRecord {
        self.record
    }
}

impl Observer for TouchCounter {
    fn every(&self) -> u64 {
        self.every
    }
    fn origin(&self) -> u64 {
        self.origin
    }
    fn needs(&self) -> Needs {
        Needs::WALL_FORCES
    }
    fn observe(&mut self, f: &Frame) {
        let forces = f.sim.wall_forces();
        let r = &mut self.record;
        r.samples += 1;
        if let Some(b) = self.bottom {
            let c = forces[b].contacts;
            r.bottom_contacts += c as u64;
            if c == 0 {
                r.flight_samples += 1;
            }
        }
        if let Some(l) = self.lid {
            let w = &forces[l];
            if w.contacts > 0 {
                r.lid_samples += 1;
                r.lid_contacts += w.contacts as u64;
                let n = w.normal;
                let fz = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
                r.lid_force_sum += fz;
                r.lid_force_max = r.lid_force_max.max(fz);
            }
        }
    }
}
