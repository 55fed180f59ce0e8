//! The DEM claims of the paper (Fig. 2): the runs they need, what each run measures, and how
//! runs combine into the points the verdicts rest on.
//!
//! * [`DemRun`] is one sweep member: a scene with its vibration `Gamma` and seed overridden,
//!   run for a transient and then a measured window of whole blocks. It measures only what its
//!   [`Probes`] ask for; the centre-of-mass drift is always measured.
//! * [`RunResult`] is what a run leaves behind (small JSON in the sweep directory).
//! * [`Point`] combines the runs of one layout/packing family at one `Gamma`.
//! * [`ordered`] decides `claim_symmetry` and `claim_mirror`, [`fluid`] `claim_fluidization`;
//!   their decision rules are plain functions of points, tested on synthetic inputs.
//! * [`harness`] is the command line and the sweep driver shared by the three binaries.
//!
//! Drift estimator: `<V_x^CM> = (X_cm(t_end) - X_cm(t_0)) / (t_end - t_0)` over the measured
//! window, with `X_cm` unwrapped across the periodic boundary (exactly the time average of
//! `V_x^CM`, not a sampled one). Its standard error comes from block averaging: the window is
//! cut into blocks of [`Timing::block`] seconds, each block's displacement over its length is
//! one block velocity, and `se = std(block velocities) / sqrt(n_blocks)`.

pub mod fluid;
pub mod harness;
pub mod ordered;

use crate::build::{build, BuildOptions};
use crate::observe;
use crate::scene::{HexagonalSpec, MotionSpec, ParticlesSpec, PouredSpec, Scene, VibratingSpec};
use crate::util::stats;
use serde::{Deserialize, Serialize};

/// Version of [`RunResult`]'s meaning; part of every member key, so that results written by
/// an older analysis are never reused.
pub const RESULT_FORMAT: u32 = 2;

/// Version of [`PlateStats`]; part of the key of the members with [`Probes::plate`] only, so
/// that a change of the plate's record re-runs just those.
pub const PLATE_FORMAT: u32 = 2;

/// A result is *significant* when `|mean| > SIGNIFICANCE_K * se` and *consistent with zero*
/// when `|mean| <= SIGNIFICANCE_K * se` (the "3 standard errors").
pub const SIGNIFICANCE_K: f64 = 3.0;

/// A null check (no drift expected) fails outright only beyond this many standard errors;
/// between [`SIGNIFICANCE_K`] and this it is inconclusive.
pub const NULL_FAIL_K: f64 = 5.0;

/// The time windows of a run, seconds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Timing {
    /// Vibrated time discarded before measuring (after the scene's settling), s.
    pub transient: f64,
    /// Measured time, s (rounded to whole blocks, at least two).
    pub measure: f64,
    /// Block length of the block averages, s (rounded to whole samples).
    pub block: f64,
    /// Interval between samples of `V_x^CM` (and of the grains), s (rounded to whole steps).
    pub sample: f64,
}

/// What a run measures besides the centre-of-mass drift and the variance of `V_x^CM`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct Probes {
    /// Per-grain unwrapped `x_i(t)`: time mean and variance of its displacement with block
    /// standard errors, and its deviation from the centre of mass's displacement.
    pub grains: bool,
    /// Keep `X_cm(t)` (and `x_i(t)` when `grains`) every this many seconds, for figures.
    pub trace_every: Option<f64>,
    /// The bottom plate's forces in every sampled step (recorded in those steps only): total
    /// x tangential and normal force against the total `v_x` of the grains touching it, and
    /// per bottom grain the time-averaged normal force and overlap (paper Fig. 3e-h).
    pub plate: bool,
}

/// One sweep member: a scene at one `Gamma` with one seed.
#[derive(Debug, Clone)]
pub struct DemRun {
    /// Family label (`bl`, `fc`, `random`, ...).
    pub label: String,
    /// The scene with `Gamma`, seed and duration applied.
    pub scene: Scene,
    pub gamma: f64,
    pub seed: u64,
    pub timing: Timing,
    pub probes: Probes,
    key: String,
}

/// Per-grain results of a run with [`Probes::grains`].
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

/// The bottom plate seen by a run with [`Probes::plate`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlateStats {
    /// Per sample `[F^T_x, V_b, F^N]`: total x tangential force of the plate on the grains
    /// (N), total `v_x` of the grains touching it (m/s), total normal force (N, along +z).
    pub samples: Vec<[f32; 3]>,
    /// `gamma+ = |<F^T_x | V_b > 0>| / <V_b | V_b > 0>`, N s/m (paper Fig. 3 caption).
    pub gamma_plus: f64,
    /// `gamma- = |<F^T_x | V_b < 0>| / |<V_b | V_b < 0>|`, N s/m.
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

/// Sampled curves for figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trace {
    /// Time since the start of the measured window, s.
    pub t: Vec<f64>,
    /// `X_cm(t) - X_cm(t_0)`, m.
    pub x_cm: Vec<f64>,
    /// Per grain `u_i(t)`, m (empty without [`Probes::grains`]).
    pub x: Vec<Vec<f32>>,
}

/// What one run leaves behind.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    pub label: String,
    pub gamma: f64,
    pub seed: u64,
    pub grains: usize,
    /// Length of the measured window, s (whole blocks).
    pub measured: f64,
    /// Block length actually used, s.
    pub block: f64,
    /// `<V_x^CM>`, m/s (displacement over the window / its length).
    pub vx_mean: f64,
    /// Block standard error of `vx_mean`, m/s.
    pub vx_se: f64,
    /// The block velocities, m/s.
    pub vx_blocks: Vec<f64>,
    /// Time variance `sigma^2(V_x^CM)` of the sampled velocity, m^2/s^2.
    pub vx_var: f64,
    /// Block standard error of `vx_var`.
    pub vx_var_se: f64,
    pub grain_stats: Option<GrainStats>,
    pub trace: Option<Trace>,
    pub plate: Option<PlateStats>,
    /// Wall-clock seconds this run took (build and settling included).
    pub wall_seconds: f64,
}

impl RunResult {
    /// `|<V_x^CM>| / se` of this run alone (its block error).
    pub fn z(&self) -> f64 {
        self.vx_mean.abs() / self.vx_se
    }

    /// The run drifts on its own: `|<V_x^CM>| > SIGNIFICANCE_K * se`.
    pub fn drifts(&self) -> bool {
        self.z() > SIGNIFICANCE_K
    }
}

/// Set the vibration of every vibrating wall to `gamma` (amplitude from `Gamma`).
pub fn set_gamma(scene: &mut Scene, gamma: f64) {
    for w in &mut scene.walls {
        if let MotionSpec::Vibrating(VibratingSpec {
            amplitude: a,
            gamma: g,
            ..
        }) = &mut w.motion
        {
            *a = None;
            *g = Some(gamma);
        }
    }
}

/// Set the run seed and the builder's own seed (pour or velocity seed) to `seed`.
pub fn set_seed(scene: &mut Scene, seed: u64) {
    scene.run.seed = seed;
    match &mut scene.particles {
        ParticlesSpec::Poured(PouredSpec { pour_seed, .. }) => *pour_seed = Some(seed),
        ParticlesSpec::Hexagonal(HexagonalSpec { velocity_seed, .. }) => {
            *velocity_seed = Some(seed)
        }
        _ => {}
    }
}

fn steps(interval: f64, dt: f64) -> u64 {
    (interval / dt).round().max(1.0) as u64
}

impl DemRun {
    /// The member for `base` at `gamma` with `seed`. The scene's duration becomes the
    /// transient plus the measured window and its own output section is ignored (a member
    /// writes only its result).
    pub fn new(
        label: &str,
        base: &Scene,
        gamma: f64,
        seed: u64,
        timing: Timing,
        probes: Probes,
    ) -> Result<DemRun, String> {
        if !(gamma >= 0.0 && gamma.is_finite()) {
            return Err(format!("Gamma {gamma}: must be finite and >= 0"));
        }
        for (name, v) in [
            ("transient", timing.transient),
            ("measure", timing.measure),
            ("block", timing.block),
            ("sample", timing.sample),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(format!("timing.{name} = {v}: must be finite and >= 0"));
            }
        }
        if !(timing.block > 0.0 && timing.sample > 0.0) {
            return Err("timing.block and timing.sample must be > 0".into());
        }
        if timing.measure < 2.0 * timing.block {
            return Err(format!(
                "measured time {} s must hold at least two blocks of {} s",
                timing.measure, timing.block
            ));
        }
        let mut scene = base.clone();
        set_gamma(&mut scene, gamma);
        set_seed(&mut scene, seed);
        scene.output = Default::default();
        scene.run.duration.steps = None;
        scene.run.duration.seconds = Some(timing.transient + timing.measure);
        let mut h = blake3::Hasher::new();
        h.update(scene.to_toml().map_err(|e| e.to_string())?.as_bytes());
        h.update(
            format!(
                "{RESULT_FORMAT}|{timing:?}|{probes:?}|{}{}",
                crate::study::experiment::crate_version(),
                if probes.plate {
                    format!("|plate{PLATE_FORMAT}")
                } else {
                    String::new()
                }
            )
            .as_bytes(),
        );
        let hash = h.finalize().to_hex()[..12].to_string();
        let key = format!("{label}-G{gamma}-s{seed}-{hash}");
        Ok(DemRun {
            label: label.to_string(),
            scene,
            gamma,
            seed,
            timing,
            probes,
            key,
        })
    }

    /// The stable key of the member (family, `Gamma`, seed and a hash of everything else).
    pub fn key(&self) -> &str {
        &self.key
    }

    /// Run the simulation and measure.
    pub fn execute(&self) -> Result<RunResult, String> {
        let started = std::time::Instant::now();
        let file = format!("{} (Gamma {}, seed {})", self.label, self.gamma, self.seed);
        let mut sim =
            build(&self.scene, &file, &BuildOptions::default()).map_err(|e| e.to_string())?;
        let dt = sim.dt;
        let t = self.timing;
        let sample_steps = steps(t.sample, dt);
        let block_samples = steps(t.block, dt * sample_steps as f64);
        let block_steps = block_samples * sample_steps;
        let n_blocks = ((t.measure / (block_steps as f64 * dt)).round() as u64).max(2);
        let transient_steps = steps(t.transient, dt);
        let trace_samples = self
            .probes
            .trace_every
            .map(|e| steps(e, dt * sample_steps as f64));
        let n = sim.state.len();
        let rmin = sim
            .state
            .radius
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min);
        let periods = sim.geom.periods();
        let err = |e: crate::util::error::RunError| format!("{file}: {e}");
        if transient_steps > 0 {
            sim.run(transient_steps).map_err(err)?;
        }
        let ux = |sim: &crate::engine::Simulation, k: usize| sim.state.unwrapped(k, periods)[0];
        // The grains are kept in id order by the engine, so index k is grain id k + 1.
        let x0_cm = observe::centre_of_mass(&sim).0[0];
        let x0: Vec<f64> = if self.probes.grains {
            (0..n).map(|k| ux(&sim, k)).collect()
        } else {
            Vec::new()
        };
        let mut vx_blocks = Vec::with_capacity(n_blocks as usize);
        let mut var_blocks = Vec::with_capacity(n_blocks as usize);
        let (mut sv, mut svv, mut ns) = (0.0, 0.0, 0u64);
        let g = self.probes.grains;
        let mut su = vec![0.0; if g { n } else { 0 }];
        let mut suu = su.clone();
        let mut sdd = su.clone();
        let mut u_block_means: Vec<Vec<f64>> = vec![Vec::new(); su.len()];
        let mut max_dev: f64 = 0.0;
        let mut trace = trace_samples.map(|_| Trace {
            t: Vec::new(),
            x_cm: Vec::new(),
            x: vec![Vec::new(); if g { n } else { 0 }],
        });
        let mut x_prev = x0_cm;
        let bottom = if self.probes.plate {
            Some(observe::bottom_wall(&sim).ok_or_else(|| {
                format!(
                    "{file}: the plate probe needs a bottom plate (a wall facing against gravity)"
                )
            })?)
        } else {
            None
        };
        if bottom.is_some() && sample_steps < 2 {
            return Err(format!(
                "{file}: the plate probe needs a sample interval of at least 2 steps"
            ));
        }
        let mut plate_samples: Vec<[f32; 3]> = Vec::new();
        let mut per_grain = vec![[0.0f64; 4]; if bottom.is_some() { n } else { 0 }];
        let x_start: Vec<f64> = sim.state.pos.iter().map(|p| p[0]).collect();
        let mut sample_index = 0u64;
        for _ in 0..n_blocks {
            let (mut bv, mut bvv) = (0.0, 0.0);
            let mut bu = vec![0.0; su.len()];
            for _ in 0..block_samples {
                if let Some(b) = bottom {
                    // Record the plate's contacts in the sampled step only.
                    sim.run(sample_steps - 1).map_err(err)?;
                    sim.record = true;
                    sim.record_contacts = true;
                    sim.run(1).map_err(err)?;
                    sim.record = false;
                    sim.record_contacts = false;
                    let (mut ft, mut fz, mut vb) = (0.0, 0.0, 0.0);
                    for c in &sim.wall_contacts[b] {
                        let k = c.grain as usize;
                        ft += c.tangential[0];
                        fz += c.normal[2];
                        vb += sim.state.vel[k][0];
                        let e = &mut per_grain[k];
                        e[0] += c.normal[2].abs();
                        e[1] += c.tangential[0];
                        e[2] += c.overlap;
                        e[3] += 1.0;
                    }
                    plate_samples.push([ft as f32, vb as f32, fz as f32]);
                } else {
                    sim.run(sample_steps).map_err(err)?;
                }
                sample_index += 1;
                let (x, v) = observe::centre_of_mass(&sim);
                let (xc, vx) = (x[0], v[0]);
                bv += vx;
                bvv += vx * vx;
                let dcm = xc - x0_cm;
                if g {
                    for k in 0..n {
                        let u = ux(&sim, k) - x0[k];
                        su[k] += u;
                        suu[k] += u * u;
                        bu[k] += u;
                        let d = u - dcm;
                        sdd[k] += d * d;
                        max_dev = max_dev.max(d.abs());
                    }
                }
                if let (Some(tr), Some(every)) = (trace.as_mut(), trace_samples) {
                    if sample_index % every == 0 {
                        tr.t.push(sample_index as f64 * sample_steps as f64 * dt);
                        tr.x_cm.push(dcm);
                        for k in 0..tr.x.len() {
                            tr.x[k].push((ux(&sim, k) - x0[k]) as f32);
                        }
                    }
                }
            }
            let xc = observe::centre_of_mass(&sim).0[0];
            vx_blocks.push((xc - x_prev) / (block_steps as f64 * dt));
            x_prev = xc;
            let m = bv / block_samples as f64;
            var_blocks.push(bvv / block_samples as f64 - m * m);
            sv += bv;
            svv += bvv;
            ns += block_samples;
            for k in 0..bu.len() {
                u_block_means[k].push(bu[k] / block_samples as f64);
            }
        }
        let measured = n_blocks as f64 * block_steps as f64 * dt;
        let vx_mean = (x_prev - x0_cm) / measured;
        let mv = sv / ns as f64;
        let grain_stats = g.then(|| {
            let nsf = ns as f64;
            let mean_u: Vec<f64> = su.iter().map(|s| s / nsf).collect();
            let var_u = suu
                .iter()
                .zip(&mean_u)
                .map(|(s2, m)| (s2 / nsf - m * m).max(0.0))
                .collect();
            let rms_dev: Vec<f64> = sdd.iter().map(|s| (s / nsf).sqrt()).collect();
            let coherence = (rms_dev.iter().map(|r| r * r).sum::<f64>() / n as f64).sqrt() / rmin;
            GrainStats {
                mean_u,
                mean_u_se: u_block_means.iter().map(|b| stats::std_error(b)).collect(),
                var_u,
                rms_dev,
                max_dev,
                coherence,
            }
        });
        let plate = bottom.map(|_| {
            let (gamma_plus, gamma_minus) = gammas_pm(&plate_samples);
            let nsf = ns as f64;
            let bottom_grains = per_grain
                .iter()
                .enumerate()
                .filter(|(_, e)| e[3] > 0.0)
                .map(|(k, e)| {
                    [
                        sim.state.id[k] as f64,
                        x_start[k],
                        e[0] / nsf,
                        e[1] / nsf,
                        e[2] / nsf,
                        e[3] / nsf,
                    ]
                })
                .collect();
            PlateStats {
                samples: plate_samples,
                gamma_plus,
                gamma_minus,
                bottom_grains,
            }
        });
        Ok(RunResult {
            label: self.label.clone(),
            gamma: self.gamma,
            seed: self.seed,
            grains: n,
            measured,
            block: block_steps as f64 * dt,
            vx_mean,
            vx_se: stats::std_error(&vx_blocks),
            vx_blocks,
            vx_var: svv / ns as f64 - mv * mv,
            vx_var_se: stats::std_error(&var_blocks),
            grain_stats,
            trace,
            plate,
            wall_seconds: started.elapsed().as_secs_f64(),
        })
    }
}

impl crate::study::sweep::Member for DemRun {
    type Output = RunResult;
    fn key(&self) -> String {
        self.key.clone()
    }
    fn run(&self) -> Result<RunResult, String> {
        self.execute()
    }
}

/// The runs of one family at one `Gamma`, combined.
///
/// `se = max(se_spread, se_blocks)`: `se_spread = std(run means) / sqrt(n)` is the error of
/// the mean over independent realizations; `se_blocks = sqrt(sum se_i^2) / n` pools the runs'
/// block errors. With five realizations the spread alone is a noisy estimate of the error, and
/// block errors alone miss realization-to-realization differences, so the larger of the two is
/// used (fixed before any run).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Point {
    pub label: String,
    pub gamma: f64,
    /// Number of runs.
    pub n: usize,
    /// Mean over runs of `<V_x^CM>`, m/s.
    pub mean: f64,
    /// Its standard error, m/s (see the type's documentation).
    pub se: f64,
    pub se_spread: f64,
    pub se_blocks: f64,
    /// Standard deviation over runs of `<V_x^CM>`, m/s.
    pub spread: f64,
    /// Mean over runs of `sigma^2(V_x^CM)`, m^2/s^2.
    pub var_mean: f64,
    /// Standard deviation over runs of `sigma^2(V_x^CM)`.
    pub var_spread: f64,
    /// The runs' `<V_x^CM>`, in seed order.
    pub run_means: Vec<f64>,
    /// The runs' block errors.
    pub run_se: Vec<f64>,
    /// Runs whose own drift is significant (`|mean| > SIGNIFICANCE_K * block se`).
    pub runs_significant: usize,
    /// Of those, the ones drifting towards +x.
    pub runs_significant_positive: usize,
}

impl Point {
    /// Combine runs (all of one family and `Gamma`).
    pub fn from_runs(runs: &[&RunResult]) -> Point {
        let means: Vec<f64> = runs.iter().map(|r| r.vx_mean).collect();
        let ses: Vec<f64> = runs.iter().map(|r| r.vx_se).collect();
        let vars: Vec<f64> = runs.iter().map(|r| r.vx_var).collect();
        let n = runs.len();
        let se_spread = if n > 1 {
            stats::std_error(&means)
        } else {
            f64::NAN
        };
        let se_blocks = ses.iter().map(|s| s * s).sum::<f64>().sqrt() / n.max(1) as f64;
        let se = if se_spread.is_nan() {
            se_blocks
        } else {
            se_spread.max(se_blocks)
        };
        Point {
            label: runs.first().map(|r| r.label.clone()).unwrap_or_default(),
            gamma: runs.first().map(|r| r.gamma).unwrap_or(f64::NAN),
            n,
            mean: stats::mean(&means),
            se,
            se_spread,
            se_blocks,
            spread: if n > 1 {
                stats::std_dev(&means)
            } else {
                f64::NAN
            },
            var_mean: stats::mean(&vars),
            var_spread: if n > 1 {
                stats::std_dev(&vars)
            } else {
                f64::NAN
            },
            runs_significant: runs.iter().filter(|r| r.drifts()).count(),
            runs_significant_positive: runs
                .iter()
                .filter(|r| r.drifts() && r.vx_mean > 0.0)
                .count(),
            run_means: means,
            run_se: ses,
        }
    }

    /// A synthetic point (tests and what-if analyses): `mean +- se` from `n` runs.
    pub fn synthetic(label: &str, gamma: f64, mean: f64, se: f64) -> Point {
        Point {
            label: label.to_string(),
            gamma,
            n: 5,
            mean,
            se,
            se_spread: se,
            se_blocks: se,
            spread: se * 5f64.sqrt(),
            var_mean: f64::NAN,
            var_spread: f64::NAN,
            run_means: Vec::new(),
            run_se: Vec::new(),
            runs_significant: 0,
            runs_significant_positive: 0,
        }
    }

    /// `|mean| / se` (infinite when `se == 0` and `mean != 0`).
    pub fn z(&self) -> f64 {
        if self.mean == 0.0 {
            0.0
        } else {
            self.mean.abs() / self.se
        }
    }

    /// `|mean| > SIGNIFICANCE_K * se`.
    pub fn significant(&self) -> bool {
        self.z() > SIGNIFICANCE_K
    }
}

/// Group results by `(label, gamma)` in order of first appearance and combine each group.
pub fn points(results: &[RunResult]) -> Vec<Point> {
    let mut order: Vec<(String, u64)> = Vec::new();
    let mut groups: std::collections::HashMap<(String, u64), Vec<&RunResult>> =
        std::collections::HashMap::new();
    for r in results {
        let k = (r.label.clone(), r.gamma.to_bits());
        if !groups.contains_key(&k) {
            order.push(k.clone());
        }
        groups.entry(k).or_default().push(r);
    }
    order.iter().map(|k| Point::from_runs(&groups[k])).collect()
}

/// The point of `label` at `gamma`, if any.
pub fn find<'a>(points: &'a [Point], label: &str, gamma: f64) -> Option<&'a Point> {
    points
        .iter()
        .find(|p| p.label == label && p.gamma.to_bits() == gamma.to_bits())
}

/// Blocking check of a run's error: the standard error from blocks `k` times longer (block
/// velocities averaged `k` at a time, remainder dropped) over the standard error from the
/// blocks as run. About 1 when the blocks outlast the velocity's correlation time; clearly
/// above 1 when they do not, and the block error then understates the uncertainty. `NaN` with
/// fewer than `2 k` blocks.
pub fn blocking_ratio(blocks: &[f64], k: usize) -> f64 {
    if k == 0 || blocks.len() < 2 * k {
        return f64::NAN;
    }
    let coarse: Vec<f64> = blocks.chunks_exact(k).map(stats::mean).collect();
    stats::std_error(&coarse) / stats::std_error(blocks)
}

/// Median over runs of [`blocking_ratio`] with `k = 4` (runs with too few blocks skipped),
/// per `Gamma`, for the summaries.
pub fn blocking_by_gamma(results: &[RunResult]) -> Vec<(f64, f64)> {
    let mut gs: Vec<f64> = results.iter().map(|r| r.gamma).collect();
    gs.sort_by(f64::total_cmp);
    gs.dedup();
    gs.into_iter()
        .map(|g| {
            let r: Vec<f64> = results
                .iter()
                .filter(|r| r.gamma == g)
                .map(|r| blocking_ratio(&r.vx_blocks, 4))
                .filter(|x| x.is_finite())
                .collect();
            (
                g,
                if r.is_empty() {
                    f64::NAN
                } else {
                    stats::median(&r)
                },
            )
        })
        .collect()
}
