//! How fluid a packing is: the grains' motion relative to each other over a fixed lag, measured
//! the same way in every run (issue 28's regime map; fixed before any of its runs).
//!
//! # The two measures
//!
//! Configurations are taken every lag `tau` ([`FLUIDITY_LAG_SECONDS`], 100 periods of the
//! 100 Hz driving, so that every comparison is made at the same phase of the plate and the
//! grains' rattling in their cages at the driving frequency cancels). Between two
//! configurations `a` (at `t`) and `b` (at `t + tau`), with unwrapped positions:
//!
//! * **relative mean square displacement**, in units of `R_min^2`:
//!   `msd_rel = N^-1 sum_i |(b_i - a_i) - (B_cm - A_cm)|^2 / R_min^2`, where `A_cm`, `B_cm` are
//!   the mass-weighted centres of mass. A packing that drifts as a rigid block has
//!   `msd_rel = 0` however far it moves; grains that wander through the packing have
//!   `msd_rel` of order one and above.
//! * **fraction of grains that changed neighbours** (the bond-breaking measure of Yamamoto &
//!   Onuki, Phys. Rev. E 58, 3515 (1998), with their thresholds): grains `i, j` are *bonded* in
//!   a configuration when `r_ij < BOND_FORM (R_i + R_j)`, and *apart* when
//!   `r_ij > BOND_BREAK (R_i + R_j)` (`r_ij` the minimum-image distance across the periodic
//!   axes). Grain `i` changed neighbours over the lag when some `j` was bonded at `t` and apart
//!   at `t + tau`, or apart at `t` and bonded at `t + tau`. The gap between the two
//!   thresholds (0.4 of a contact distance, about one radius) is hysteresis: a contact that
//!   opens and closes with the vibration, or a packing that dilates during a flight, changes
//!   no neighbour; only a grain that has left its cage does.
//!
//! Per run the record keeps both measures for every lag window of the measured window (back to
//! back, from the probe's start) and their means.
//!
//! Cost: `O(N^2)` pair distances per lag (1770 pairs for the 60-grain packings, once a
//! simulated second) and one copy of the unwrapped positions; it reads the state and never
//! writes it, needs nothing from the engine ([`super::Needs::NONE`]) and is not built unless a
//! run asks for it, so a run without it pays nothing and moves the same with or without it.

use super::{Frame, Observer};
use crate::engine::Simulation;
use serde::{Deserialize, Serialize};

/// The lag `tau` of both measures, s: 100 periods of the paper's 100 Hz driving (module doc).
pub const FLUIDITY_LAG_SECONDS: f64 = 1.0;

/// Grains are bonded when closer than this many contact distances `R_i + R_j` (Yamamoto &
/// Onuki 1998, `A_1 = 1.1`).
pub const BOND_FORM: f64 = 1.1;

/// Grains are apart when farther than this many contact distances (Yamamoto & Onuki 1998,
/// `A_2 = 1.5`).
pub const BOND_BREAK: f64 = 1.5;

/// Version of [`FluidityRecord`]'s meaning; part of the key of the runs that measure it.
pub const FLUIDITY_FORMAT: u32 = 1;

/// What one lag changed (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LagChange {
    /// Relative mean square displacement, units of `R_min^2`.
    pub msd_rel: f64,
    /// Grains that changed neighbours.
    pub changed: usize,
    /// Fraction of the grains that changed neighbours.
    pub changed_fraction: f64,
}

/// Minimum-image separation `x_i - x_j` across the periodic axes (`periods[a] = 0`: not
/// periodic).
fn separation(xi: [f64; 3], xj: [f64; 3], periods: [f64; 3]) -> [f64; 3] {
    let mut d = [0.0; 3];
    for a in 0..3 {
        d[a] = xi[a] - xj[a];
        if periods[a] > 0.0 {
            d[a] -= periods[a] * (d[a] / periods[a]).round();
        }
    }
    d
}

fn norm2(d: [f64; 3]) -> f64 {
    d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
}

/// Mass-weighted centre of unwrapped positions.
fn centre(x: &[[f64; 3]], mass: &[f64]) -> [f64; 3] {
    let mut c = [0.0; 3];
    let mut m = 0.0;
    for (p, &mk) in x.iter().zip(mass) {
        for a in 0..3 {
            c[a] += mk * p[a];
        }
        m += mk;
    }
    c.map(|v| v / m)
}

/// Both measures between configurations `a` and `b` of the same grains (unwrapped positions,
/// m; radii, m; masses, kg; `periods` the box lengths of the periodic axes, 0 elsewhere), with
/// `rmin` the unit of the displacement (m). Pure: the tests build the configurations by hand.
///
/// Panics when the slices differ in length (a programming error: both are one packing's).
pub fn lag_change(
    a: &[[f64; 3]],
    b: &[[f64; 3]],
    radius: &[f64],
    mass: &[f64],
    periods: [f64; 3],
    rmin: f64,
) -> LagChange {
    let n = a.len();
    assert!(
        b.len() == n && radius.len() == n && mass.len() == n,
        "lag_change: configurations of {} / {} / {} / {} grains",
        n,
        b.len(),
        radius.len(),
        mass.len()
    );
    if n == 0 {
        return LagChange {
            msd_rel: 0.0,
            changed: 0,
            changed_fraction: 0.0,
        };
    }
    let (ca, cb) = (centre(a, mass), centre(b, mass));
    let msd = (0..n)
        .map(|i| {
            let mut d = [0.0; 3];
            for k in 0..3 {
                d[k] = (b[i][k] - a[i][k]) - (cb[k] - ca[k]);
            }
            norm2(d)
        })
        .sum::<f64>()
        / n as f64;
    let mut changed = vec![false; n];
    for i in 0..n {
        for j in i + 1..n {
            let s = radius[i] + radius[j];
            let (form2, break2) = ((BOND_FORM * s).powi(2), (BOND_BREAK * s).powi(2));
            let ra = norm2(separation(a[i], a[j], periods));
            let rb = norm2(separation(b[i], b[j], periods));
            if (ra < form2 && rb > break2) || (ra > break2 && rb < form2) {
                changed[i] = true;
                changed[j] = true;
            }
        }
    }
    let c = changed.iter().filter(|&&x| x).count();
    LagChange {
        msd_rel: msd / (rmin * rmin),
        changed: c,
        changed_fraction: c as f64 / n as f64,
    }
}

/// What a [`FluidityProbe`] measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FluidityRecord {
    /// The lag, s (whole steps).
    pub lag: f64,
    /// The unit of `msd_rel`, m (the smallest radius).
    pub rmin: f64,
    /// Per lag window, back to back from the start: relative mean square displacement,
    /// `R_min^2`.
    pub msd_rel: Vec<f64>,
    /// Per lag window: fraction of the grains that changed neighbours.
    pub changed_fraction: Vec<f64>,
}

impl FluidityRecord {
    /// Mean of `msd_rel` over the lag windows (`NaN` without one).
    pub fn mean_msd_rel(&self) -> f64 {
        crate::util::stats::mean(&self.msd_rel)
    }

    /// Mean of `changed_fraction` over the lag windows (`NaN` without one).
    pub fn mean_changed_fraction(&self) -> f64 {
        crate::util::stats::mean(&self.changed_fraction)
    }
}

/// Takes the packing's configuration every `every` steps from the step it was started at and
/// measures each lag ([`lag_change`]).
pub struct FluidityProbe {
    origin: u64,
    every: u64,
    prev: Vec<[f64; 3]>,
    record: FluidityRecord,
}

/// Every grain's unwrapped position.
fn unwrapped(sim: &Simulation) -> Vec<[f64; 3]> {
    let per = sim.geom.periods();
    (0..sim.state.len())
        .map(|k| sim.state.unwrapped(k, per))
        .collect()
}

impl FluidityProbe {
    /// Start at the simulation's current step with a lag of `every` steps (0 counts as 1).
    pub fn start(sim: &Simulation, every: u64) -> FluidityProbe {
        let every = every.max(1);
        FluidityProbe {
            origin: sim.step,
            every,
            prev: unwrapped(sim),
            record: FluidityRecord {
                lag: every as f64 * sim.dt,
                rmin: sim
                    .state
                    .radius
                    .iter()
                    .cloned()
                    .fold(f64::INFINITY, f64::min),
                msd_rel: Vec::new(),
                changed_fraction: Vec::new(),
            },
        }
    }

    /// The record.
    pub fn finish(self) -> FluidityRecord {
        self.record
    }
}

impl Observer for FluidityProbe {
    fn every(&self) -> u64 {
        self.every
    }
    fn origin(&self) -> u64 {
        self.origin
    }
    fn observe(&mut self, f: &Frame) {
        let now = unwrapped(f.sim);
        let s = &f.sim.state;
        let c = lag_change(
            &self.prev,
            &now,
            &s.radius,
            &s.mass,
            f.sim.geom.periods(),
            self.record.rmin,
        );
        self.record.msd_rel.push(c.msd_rel);
        self.record.changed_fraction.push(c.changed_fraction);
        self.prev = now;
    }
}
