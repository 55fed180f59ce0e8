//! Single-grain rotation angles (supplement, "Persistent motion of single particles' angular
//! velocity"): `theta_{alpha i}(t) = integral_0^t omega_{alpha i}(t') dt'`, rad, for every grain
//! `i` and axis `alpha = x, y, z`, from the start of the observed window.
//!
//! # Why every step
//!
//! The plates vibrate at 100 Hz, a period of 741 steps of the paper's `dt = 1.35e-5 s`, and
//! `omega` follows the plate within each period. Sampling `omega` every 100 steps (the claims'
//! `V_x^CM` interval) and summing `omega dt_sample` would alias that motion into a spurious
//! drift of `theta` whenever the sampling and the vibration share a phase pattern. The
//! [`RotationTracker`] therefore samples every step ([`Observer::every`] = 1) and integrates
//! by the trapezoid rule,
//!
//! ```text
//! theta_{n+1} = theta_n + dt (omega_n + omega_{n+1}) / 2
//! ```
//!
//! with `omega_n` the angular velocity at the end of step `n` (after the closing half kick).
//! The engine's own update of an angle would use the half-step velocity
//! `omega_{n+1/2} = omega_n + (dt/2) T_n / I`; the trapezoid sum differs from that sum by the
//! telescoping term `(dt/4) (T_end - T_0) / I`, bounded and not growing with the window, so the
//! two agree to `O(dt)` rad at every time (the engine does not carry angles: a grain's
//! orientation plays no part in the Hertz-Mindlin forces of spheres).
//!
//! # Cost
//!
//! Nothing unless asked: the tracker exists only in runs that request it
//! ([`crate::study::claims::run::Probes::rotations`]). When it runs it needs no engine data
//! ([`Needs::NONE`]) but makes [`super::drive`] advance the engine one step at a time; the
//! measured cost of that is stated with the probe (`experiments/bench_rotation.rs`). It reads
//! `omega` only and never writes the state, so the motion is bit-identical with and without it
//! (`tests/rotation.rs`).
//!
//! # Record
//!
//! Besides the running angles, the tracker keeps, at the end of every block of
//! `block_steps` steps (the claims' blocks of the drift estimate), every grain's angles and
//! unwrapped x; and, every `trace_steps` steps, the angles as `f32` for figures. Memory:
//! `O(N (blocks + traces))`.

use super::{Frame, Needs, Observer};
use crate::engine::Simulation;
use crate::util::stats;
use serde::{Deserialize, Serialize};

/// Accumulates every grain's rotation angles every step from the step it was started at.
pub struct RotationTracker {
    origin: u64,
    dt: f64,
    block_steps: u64,
    trace_steps: Option<u64>,
    trace_stride: usize,
    theta: Vec<[f64; 3]>,
    omega_prev: Vec<[f64; 3]>,
    done: u64,
    record: RotationRecord,
}

/// What a [`RotationTracker`] recorded. Grain index `k` is grain id `k + 1` (the engine keeps
/// the grains in id order).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RotationRecord {
    /// Time step, s.
    pub dt: f64,
    /// Block length, s.
    pub block: f64,
    /// Radii, m, per grain.
    pub radius: Vec<f64>,
    /// Unwrapped x at the start of the window, m, per grain.
    pub x0: Vec<f64>,
    /// Height z at the start of the window, m, per grain.
    pub z0: Vec<f64>,
    /// Per finished block `b` (in order), per grain: `theta(t_b)`, rad, `t_b` the end of
    /// block `b` (angles are 0 at the start of the window).
    pub theta_blocks: Vec<Vec<[f64; 3]>>,
    /// Per finished block, per grain: unwrapped x at the end of the block, m.
    pub x_blocks: Vec<Vec<f64>>,
    /// Times of the trace samples from the start of the window, s.
    pub trace_t: Vec<f64>,
    /// Per trace sample, per traced grain: `theta`, rad (`f32`: figures only). The traced
    /// grains are the indices `0, s, 2 s, ...` with `s` = [`Self::trace_stride`].
    pub trace_theta: Vec<Vec<[f32; 3]>>,
    /// Every how many grains the trace keeps one (1: every grain).
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub trace_stride: usize,
}

fn one() -> usize {
    1
}

fn is_one(s: &usize) -> bool {
    *s == 1
}

impl RotationRecord {
    /// `theta` about `axis` of grain `k` over the trace, starting at `(0, 0)` (the window's
    /// start), `(s, rad)`; `None` when the trace skips grain `k` ([`Self::trace_stride`]).
    pub fn trace_of(&self, k: usize, axis: usize) -> Option<Vec<(f64, f64)>> {
        let stride = self.trace_stride.max(1);
        let q = k / stride;
        if k % stride != 0 || self.trace_theta.first().is_some_and(|s| q >= s.len()) {
            return None;
        }
        Some(
            std::iter::once((0.0, 0.0))
                .chain(
                    self.trace_t
                        .iter()
                        .zip(&self.trace_theta)
                        .map(|(t, th)| (*t, th[q][axis] as f64)),
                )
                .collect(),
        )
    }
}

fn unwrapped_x(sim: &Simulation, k: usize) -> f64 {
    sim.state.unwrapped(k, sim.geom.periods())[0]
}

impl RotationTracker {
    /// Start at the simulation's current step (angles 0): blocks of `block_steps` steps, a
    /// trace sample every `trace_steps` steps (`None`: no trace). Zero intervals count as 1.
    pub fn start(sim: &Simulation, block_steps: u64, trace_steps: Option<u64>) -> RotationTracker {
        let n = sim.state.len();
        RotationTracker {
            origin: sim.step,
            dt: sim.dt,
            block_steps: block_steps.max(1),
            trace_steps: trace_steps.map(|t| t.max(1)),
            trace_stride: 1,
            theta: vec![[0.0; 3]; n],
            omega_prev: sim.state.omega.clone(),
            done: 0,
            record: RotationRecord {
                dt: sim.dt,
                block: block_steps.max(1) as f64 * sim.dt,
                radius: sim.state.radius.clone(),
                x0: (0..n).map(|k| unwrapped_x(sim, k)).collect(),
                z0: sim.state.pos.iter().map(|p| p[2]).collect(),
                theta_blocks: Vec::new(),
                x_blocks: Vec::new(),
                trace_t: Vec::new(),
                trace_theta: Vec::new(),
                trace_stride: 1,
            },
        }
    }

    /// Keep only every `stride`-th grain (indices `0, stride, ...`) in the trace (0 counts as
    /// 1): a figure of a subset of a large packing then stores that subset only.
    pub fn with_trace_stride(mut self, stride: usize) -> RotationTracker {
        self.trace_stride = stride.max(1);
        self.record.trace_stride = self.trace_stride;
        self
    }

    /// The running angles, rad, per grain.
    pub fn theta(&self) -> &[[f64; 3]] {
        &self.theta
    }

    /// Steps integrated so far.
    pub fn steps(&self) -> u64 {
        self.done
    }

    /// The record (finished blocks only).
    pub fn finish(self) -> RotationRecord {
        self.record
    }
}

impl Observer for RotationTracker {
    fn every(&self) -> u64 {
        1
    }
    fn origin(&self) -> u64 {
        self.origin
    }
    fn needs(&self) -> Needs {
        Needs::NONE
    }
    fn observe(&mut self, f: &Frame) {
        let sim = f.sim;
        let h = 0.5 * self.dt;
        for ((th, prev), w) in self
            .theta
            .iter_mut()
            .zip(self.omega_prev.iter_mut())
            .zip(&sim.state.omega)
        {
            for a in 0..3 {
                th[a] += h * (prev[a] + w[a]);
            }
            *prev = *w;
        }
        self.done += 1;
        if self.done % self.block_steps == 0 {
            self.record.theta_blocks.push(self.theta.clone());
            self.record
                .x_blocks
                .push((0..sim.state.len()).map(|k| unwrapped_x(sim, k)).collect());
        }
        if let Some(t) = self.trace_steps {
            if self.done % t == 0 {
                self.record.trace_t.push(self.done as f64 * self.dt);
                self.record.trace_theta.push(
                    self.theta
                        .iter()
                        .step_by(self.trace_stride)
                        .map(|v| [v[0] as f32, v[1] as f32, v[2] as f32])
                        .collect(),
                );
            }
        }
    }
}

/// One grain's mean rotation rate about one axis over a record's finished blocks.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RateEstimate {
    /// `Omega = theta(t_end) / (t_end - t_0)`, rad/s (exactly the time mean of `omega`).
    pub rate: f64,
    /// Block standard error of `rate`: `std(block rates) / sqrt(blocks)`, rad/s.
    pub se: f64,
}

impl RateEstimate {
    /// `|rate| / se` (`0` when `rate == 0`, infinite when `se == 0 < |rate|`).
    pub fn z(&self) -> f64 {
        if self.rate == 0.0 {
            0.0
        } else {
            self.rate.abs() / self.se
        }
    }
}

impl RotationRecord {
    /// Number of grains.
    pub fn grains(&self) -> usize {
        self.radius.len()
    }

    /// Number of finished blocks.
    pub fn blocks(&self) -> usize {
        self.theta_blocks.len()
    }

    /// Length of the finished blocks, s.
    pub fn measured(&self) -> f64 {
        self.blocks() as f64 * self.block
    }

    /// The block rates `(theta(t_b) - theta(t_{b-1})) / block` of grain `k` about `axis`,
    /// rad/s.
    pub fn block_rates(&self, k: usize, axis: usize) -> Vec<f64> {
        let mut prev = 0.0;
        self.theta_blocks
            .iter()
            .map(|b| {
                let r = (b[k][axis] - prev) / self.block;
                prev = b[k][axis];
                r
            })
            .collect()
    }

    /// Mean rotation rate of grain `k` about `axis` with its block error (`NaN` with fewer
    /// than two blocks).
    pub fn rate(&self, k: usize, axis: usize) -> RateEstimate {
        let n = self.blocks();
        if n < 2 {
            return RateEstimate {
                rate: f64::NAN,
                se: f64::NAN,
            };
        }
        RateEstimate {
            rate: self.theta_blocks[n - 1][k][axis] / self.measured(),
            se: stats::std_error(&self.block_rates(k, axis)),
        }
    }

    /// Mean x velocity of grain `k` over the finished blocks, `(x(t_end) - x(t_0)) / (t_end -
    /// t_0)`, m/s, with the block error of the block velocities (`NaN` with fewer than two
    /// blocks).
    pub fn vx(&self, k: usize) -> RateEstimate {
        let n = self.blocks();
        if n < 2 {
            return RateEstimate {
                rate: f64::NAN,
                se: f64::NAN,
            };
        }
        let mut prev = self.x0[k];
        let v: Vec<f64> = self
            .x_blocks
            .iter()
            .map(|b| {
                let r = (b[k] - prev) / self.block;
                prev = b[k];
                r
            })
            .collect();
        RateEstimate {
            rate: (self.x_blocks[n - 1][k] - self.x0[k]) / self.measured(),
            se: stats::std_error(&v),
        }
    }

    /// The grains of the bottom layer: those whose height at the start of the window is less
    /// than `dz` above the lowest grain's (index order).
    pub fn bottom_layer(&self, dz: f64) -> Vec<usize> {
        let zmin = self.z0.iter().cloned().fold(f64::INFINITY, f64::min);
        (0..self.grains())
            .filter(|&k| self.z0[k] < zmin + dz)
            .collect()
    }
}

/// Version of [`RotationRecord`]'s meaning; part of the key of the members with
/// [`crate::study::claims::run::Probes::rotations`] only.
pub const ROTATION_FORMAT: u32 = 1;

/// What a run asks of the rotation probe.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RotationOptions {
    /// Keep the angles every this many seconds for figures (`None`: no trace; the per-block
    /// record is always kept).
    pub trace_every: Option<f64>,
    /// Trace every this many grains only ([`RotationTracker::with_trace_stride`]; `None`: every
    /// grain). Left out of the serialized options when `None`, so runs without it keep their
    /// keys.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trace_stride: Option<usize>,
}
