//! The claims' per-run measurements, as observers: the centre-of-mass drift with its block
//! errors ([`CmDrift`]), per-grain tracks ([`GrainTracks`]), sampled curves for figures
//! ([`TraceRecorder`]) and the bottom plate's forces ([`PlateRecorder`]).
//!
//! Drift estimator (paper Fig. 2): `<V_x^CM> = (X_cm(t_end) - X_cm(t_0)) / (t_end - t_0)` over
//! the measured window, with `X_cm` unwrapped across the periodic boundary (exactly the time
//! average of `V_x^CM`, not a sampled one). Its standard error comes from block averaging: the
//! window is cut into blocks, each block's displacement over its length is one block velocity,
//! and `se = std(block velocities) / sqrt(n_blocks)`.

use super::{Frame, Needs, Observer};
use crate::engine::Simulation;
use crate::util::stats;
use serde::{Deserialize, Serialize};

/// Unwrapped x of grain `k`, m.
fn ux(sim: &Simulation, k: usize) -> f64 {
    sim.state.unwrapped(k, sim.geom.periods())[0]
}

/// The centre-of-mass drift and the variance of `V_x^CM`, sampled every `every` steps in
/// blocks of `block_samples` samples, from the step it was started at.
pub struct CmDrift {
    origin: u64,
    every: u64,
    block_samples: u64,
    dt: f64,
    x0: f64,
    x_prev: f64,
    in_block: u64,
    bv: f64,
    bvv: f64,
    sv: f64,
    svv: f64,
    samples: u64,
    vx_blocks: Vec<f64>,
    var_blocks: Vec<f64>,
}

/// What [`CmDrift`] measured.
#[derive(Debug, Clone, PartialEq)]
pub struct CmDriftResult {
    /// Length of the measured window, s (whole blocks).
    pub measured: f64,
    /// Block length, s.
    pub block: f64,
    /// `<V_x^CM>`, m/s (displacement over the finished blocks / their length).
    pub vx_mean: f64,
    /// Block standard error of `vx_mean`, m/s.
    pub vx_se: f64,
    /// The block velocities, m/s.
    pub vx_blocks: Vec<f64>,
    /// Time variance `sigma^2(V_x^CM)` of the sampled velocity, m^2/s^2.
    pub vx_var: f64,
    /// Block standard error of `vx_var`.
    pub vx_var_se: f64,
    /// Samples taken in finished blocks.
    pub samples: u64,
}

impl CmDrift {
    /// Start at the simulation's current step: samples every `every` steps, blocks of
    /// `block_samples` samples.
    pub fn start(sim: &Simulation, every: u64, block_samples: u64) -> CmDrift {
        let x0 = super::centre_of_mass(sim).0[0];
        CmDrift {
            origin: sim.step,
            every,
            block_samples: block_samples.max(1),
            dt: sim.dt,
            x0,
            x_prev: x0,
            in_block: 0,
            bv: 0.0,
            bvv: 0.0,
            sv: 0.0,
            svv: 0.0,
            samples: 0,
            vx_blocks: Vec::new(),
            var_blocks: Vec::new(),
        }
    }

    /// Block length in steps.
    pub fn block_steps(&self) -> u64 {
        self.block_samples * self.every
    }

    /// The result over the finished blocks.
    pub fn finish(&self) -> CmDriftResult {
        let n_blocks = self.vx_blocks.len();
        let block_steps = self.block_steps();
        let measured = n_blocks as f64 * block_steps as f64 * self.dt;
        let ns = self.samples as f64;
        let mv = self.sv / ns;
        CmDriftResult {
            measured,
            block: block_steps as f64 * self.dt,
            vx_mean: (self.x_prev - self.x0) / measured,
            vx_se: stats::std_error(&self.vx_blocks),
            vx_blocks: self.vx_blocks.clone(),
            vx_var: self.svv / ns - mv * mv,
            vx_var_se: stats::std_error(&self.var_blocks),
            samples: self.samples,
        }
    }
}

impl Observer for CmDrift {
    fn every(&self) -> u64 {
        self.every
    }
    fn origin(&self) -> u64 {
        self.origin
    }
    fn observe(&mut self, f: &Frame) {
        let (x, v) = f.cm();
        let vx = v[0];
        self.bv += vx;
        self.bvv += vx * vx;
        self.in_block += 1;
        if self.in_block == self.block_samples {
            let xc = x[0];
            self.vx_blocks
                .push((xc - self.x_prev) / (self.block_steps() as f64 * self.dt));
            self.x_prev = xc;
            let bs = self.block_samples as f64;
            let m = self.bv / bs;
            self.var_blocks.push(self.bvv / bs - m * m);
            self.sv += self.bv;
            self.svv += self.bvv;
            self.samples += self.block_samples;
            self.bv = 0.0;
            self.bvv = 0.0;
            self.in_block = 0;
        }
    }
}

/// Per-grain results of a run with per-grain tracks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GrainStats {
    /// Time mean of `u_i(t) = x_i(t) - x_i(t_0)` (unwrapped), m, per grain (id order).
    pub mean_u: Vec<f64>,
    /// Block standard error of `mean_u`, m.
    pub mean_u_se: Vec<f64>,
    /// Time variance of `u_i(t)`, m^2.
    pub var_u: Vec<f64>,
    /// RMS over time of `d_i(t) = u_i(t) - (X_cm(t) - X_cm(t_0))`, m: how far grain `i`
    /// strays from following the centre of mass.
    pub rms_dev: Vec<f64>,
    /// Largest `|d_i(t)|` over grains and samples, m.
    pub max_dev: f64,
    /// Coherence measure: RMS over grains of `rms_dev`, in units of the smallest radius.
    pub coherence: f64,
}

/// Per-grain unwrapped `x_i(t)`: time mean and variance of its displacement with block
/// standard errors, and its deviation from the centre of mass's displacement. The grains are
/// kept in id order by the engine, so index `k` is grain id `k + 1`.
pub struct GrainTracks {
    origin: u64,
    every: u64,
    block_samples: u64,
    x0: Vec<f64>,
    x0_cm: f64,
    rmin: f64,
    in_block: u64,
    samples: u64,
    su: Vec<f64>,
    suu: Vec<f64>,
    sdd: Vec<f64>,
    bu: Vec<f64>,
    block_means: Vec<Vec<f64>>,
    max_dev: f64,
}

impl GrainTracks {
    /// Start at the simulation's current step, sampling like a [`CmDrift`] with the same
    /// `every` and `block_samples` (its statistics count finished blocks only).
    pub fn start(sim: &Simulation, every: u64, block_samples: u64) -> GrainTracks {
        let n = sim.state.len();
        GrainTracks {
            origin: sim.step,
            every,
            block_samples: block_samples.max(1),
            x0: (0..n).map(|k| ux(sim, k)).collect(),
            x0_cm: super::centre_of_mass(sim).0[0],
            rmin: sim
                .state
                .radius
                .iter()
                .cloned()
                .fold(f64::INFINITY, f64::min),
            in_block: 0,
            samples: 0,
            su: vec![0.0; n],
            suu: vec![0.0; n],
            sdd: vec![0.0; n],
            bu: vec![0.0; n],
            block_means: vec![Vec::new(); n],
            max_dev: 0.0,
        }
    }

    /// The statistics over the finished blocks.
    pub fn finish(&self) -> GrainStats {
        let n = self.x0.len();
        let nsf = self.samples as f64;
        let mean_u: Vec<f64> = self.su.iter().map(|s| s / nsf).collect();
        let var_u = self
            .suu
            .iter()
            .zip(&mean_u)
            .map(|(s2, m)| (s2 / nsf - m * m).max(0.0))
            .collect();
        let rms_dev: Vec<f64> = self.sdd.iter().map(|s| (s / nsf).sqrt()).collect();
        let coherence = (rms_dev.iter().map(|r| r * r).sum::<f64>() / n as f64).sqrt() / self.rmin;
        GrainStats {
            mean_u,
            mean_u_se: self
                .block_means
                .iter()
                .map(|b| stats::std_error(b))
                .collect(),
            var_u,
            rms_dev,
            max_dev: self.max_dev,
            coherence,
        }
    }
}

impl Observer for GrainTracks {
    fn every(&self) -> u64 {
        self.every
    }
    fn origin(&self) -> u64 {
        self.origin
    }
    fn observe(&mut self, f: &Frame) {
        let dcm = f.cm().0[0] - self.x0_cm;
        for k in 0..self.x0.len() {
            let u = ux(f.sim, k) - self.x0[k];
            self.su[k] += u;
            self.suu[k] += u * u;
            self.bu[k] += u;
            let d = u - dcm;
            self.sdd[k] += d * d;
            self.max_dev = self.max_dev.max(d.abs());
        }
        self.in_block += 1;
        if self.in_block == self.block_samples {
            let bs = self.block_samples as f64;
            for k in 0..self.bu.len() {
                self.block_means[k].push(self.bu[k] / bs);
                self.bu[k] = 0.0;
            }
            self.samples += self.block_samples;
            self.in_block = 0;
        }
    }
}

/// Sampled curves for figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trace {
    /// Time since the start of the measured window, s.
    pub t: Vec<f64>,
    /// `X_cm(t) - X_cm(t_0)`, m.
    pub x_cm: Vec<f64>,
    /// Per grain `u_i(t)`, m (empty without per-grain tracks).
    pub x: Vec<Vec<f32>>,
}

/// Keeps `X_cm(t)` (and each grain's `u_i(t)` when asked) every `samples` samples of
/// `sample_steps` steps.
pub struct TraceRecorder {
    origin: u64,
    sample_steps: u64,
    samples: u64,
    dt: f64,
    taken: u64,
    x0_cm: f64,
    x0: Vec<f64>,
    trace: Trace,
}

impl TraceRecorder {
    /// Start at the simulation's current step; `grains` also keeps every grain's curve.
    pub fn start(sim: &Simulation, sample_steps: u64, samples: u64, grains: bool) -> Self {
        let n = if grains { sim.state.len() } else { 0 };
        TraceRecorder {
            origin: sim.step,
            sample_steps,
            samples: samples.max(1),
            dt: sim.dt,
            taken: 0,
            x0_cm: super::centre_of_mass(sim).0[0],
            x0: (0..n).map(|k| ux(sim, k)).collect(),
            trace: Trace {
                t: Vec::new(),
                x_cm: Vec::new(),
                x: vec![Vec::new(); n],
            },
        }
    }

    /// The curves kept.
    pub fn finish(self) -> Trace {
        self.trace
    }
}

impl Observer for TraceRecorder {
    fn every(&self) -> u64 {
        self.sample_steps * self.samples
    }
    fn origin(&self) -> u64 {
        self.origin
    }
    fn observe(&mut self, f: &Frame) {
        self.taken += 1;
        // the index of this sample in units of `sample_steps`, as the time base of the figures
        let sample_index = self.taken * self.samples;
        let tr = &mut self.trace;
        tr.t.push(sample_index as f64 * self.sample_steps as f64 * self.dt);
        tr.x_cm.push(f.cm().0[0] - self.x0_cm);
        for k in 0..tr.x.len() {
            tr.x[k].push((ux(f.sim, k) - self.x0[k]) as f32);
        }
    }
}

/// The bottom plate seen by a run that recorded it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlateStats {
    /// Per sample `[F^T_x, V_b, F^N]`: total x tangential force of the plate on the grains
    /// (N), total `v_x` of the grains touching it (m/s), total normal force (N, along +z).
    pub samples: Vec<[f32; 3]>,
    /// `gamma+ = |<F^T_x | V_b > 0>| / <V_b | V_b > 0>`, N s/m (paper Fig. 3 caption; NaN
    /// without a sample of that sign).
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub gamma_plus: f64,
    /// `gamma- = |<F^T_x | V_b < 0>| / |<V_b | V_b < 0>|`, N s/m.
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub gamma_minus: f64,
    /// Per grain that touched the plate: `[id, x at t0 (wrapped, m), time-averaged |F^N| (N),
    /// time-averaged F^T_x (N), time-averaged overlap (m), fraction of samples in contact]`;
    /// averages count the samples without contact as zero.
    pub bottom_grains: Vec<[f64; 6]>,
}

/// `gamma+-` of the Fig. 3 caption from `(F^T_x, V_b)` samples: the conditional mean force
/// over the conditional mean velocity, for `V_b > 0` and for `V_b < 0`, as magnitudes. `NaN`
/// when a side has no sample.
pub fn gammas_pm(samples: &[[f32; 3]]) -> (f64, f64) {
    let side = |pos: bool| {
        let (mut f, mut v, mut n) = (0.0, 0.0, 0usize);
        for s in samples {
            let vb = s[1] as f64;
            if (pos && vb > 0.0) || (!pos && vb < 0.0) {
                f += s[0] as f64;
                v += vb;
                n += 1;
            }
        }
        if n == 0 {
            f64::NAN
        } else {
            (f / n as f64).abs() / (v / n as f64).abs()
        }
    };
    (side(true), side(false))
}

/// The bottom plate's forces in every sampled step (the engine records the grain-wall contacts
/// in those steps only, [`Needs::WALL_CONTACTS`]): total x tangential and normal force against
/// the total `v_x` of the grains touching it, and per bottom grain the time-averaged normal
/// force, x tangential force and overlap (paper Fig. 3e-h).
pub struct PlateRecorder {
    origin: u64,
    every: u64,
    wall: usize,
    x_start: Vec<f64>,
    samples: Vec<[f32; 3]>,
    per_grain: Vec<[f64; 4]>,
}

impl PlateRecorder {
    /// Start at the simulation's current step, recording wall `wall` every `every` steps.
    pub fn start(sim: &Simulation, wall: usize, every: u64) -> PlateRecorder {
        PlateRecorder {
            origin: sim.step,
            every,
            wall,
            x_start: sim.state.pos.iter().map(|p| p[0]).collect(),
            samples: Vec::new(),
            per_grain: vec![[0.0; 4]; sim.state.len()],
        }
    }

    /// The statistics, with the time averages taken over `samples` samples (the measured
    /// window's count, which may end before the last recorded sample).
    pub fn finish(self, sim: &Simulation, samples: u64) -> PlateStats {
        let (gamma_plus, gamma_minus) = gammas_pm(&self.samples);
        let nsf = samples as f64;
        let bottom_grains = self
            .per_grain
            .iter()
            .enumerate()
            .filter(|(_, e)| e[3] > 0.0)
            .map(|(k, e)| {
                [
                    sim.state.id[k] as f64,
                    self.x_start[k],
                    e[0] / nsf,
                    e[1] / nsf,
                    e[2] / nsf,
                    e[3] / nsf,
                ]
            })
            .collect();
        PlateStats {
            samples: self.samples,
            gamma_plus,
            gamma_minus,
            bottom_grains,
        }
    }
}

impl Observer for PlateRecorder {
    fn every(&self) -> u64 {
        self.every
    }
    fn origin(&self) -> u64 {
        self.origin
    }
    fn needs(&self) -> Needs {
        Needs::WALL_CONTACTS
    }
    fn observe(&mut self, f: &Frame) {
        let (mut ft, mut fz, mut vb) = (0.0, 0.0, 0.0);
        for c in f.sim.wall_contacts(self.wall) {
            let k = c.grain as usize;
            ft += c.tangential[0];
            fz += c.normal[2];
            vb += f.sim.state.vel[k][0];
            let e = &mut self.per_grain[k];
            e[0] += c.normal[2].abs();
            e[1] += c.tangential[0];
            e[2] += c.overlap;
            e[3] += 1.0;
        }
        self.samples.push([ft as f32, vb as f32, fz as f32]);
    }
}
