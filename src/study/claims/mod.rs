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
//!   [`sliding`] decides `claim_sliding` on its own runs (the plate recorded densely), with
//!   rules on per-run results; [`layouts`] is the layout exploration (`explore_layouts`).
//! * [`harness`] is the configuration, the sweep driver and the summary writer shared by the
//!   DEM claim binaries.
//!
//! Drift estimator: `<V_x^CM> = (X_cm(t_end) - X_cm(t_0)) / (t_end - t_0)` over the measured
//! window, with `X_cm` unwrapped across the periodic boundary (exactly the time average of
//! `V_x^CM`, not a sampled one). Its standard error comes from block averaging: the window is
//! cut into blocks of [`Timing::block`] seconds, each block's displacement over its length is
//! one block velocity, and `se = std(block velocities) / sqrt(n_blocks)`.

pub mod contacts;
pub mod cubic;
pub mod cylinder;
pub mod fluid;
pub mod harness;
pub mod layouts;
pub mod mirror_pairs;
pub mod ordered;
pub mod robustness;
pub mod rotations;
pub mod scaling;
pub mod sliding;

/// Sampling interval of `V_x^CM` in every claim's runs: 100 steps of the paper's dt (1.35 ms).
pub const SAMPLE_SECONDS: f64 = 1.35e-3;

use crate::build::{build_valid, BuildOptions};
pub use crate::observe::drift::{gammas_pm, GrainStats, PlateStats, Trace};
use crate::observe::{
    self,
    drift::{CmDrift, GrainTracks, PlateRecorder, TraceRecorder},
    structure, Observer,
};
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
    /// The structure probe ([`crate::observe::structure`]) every
    /// [`crate::observe::structure::SNAPSHOT_SECONDS`] from the start of the vibration: whether
    /// the ordered layout is intact, its survival time, and the drift over the intact part of
    /// the measured window. Ordered (hexagonal) scenes only.
    #[serde(default)]
    pub structure: bool,
    /// Keep the mean of `V_x^CM` over every sample interval and store its Welch spectrum
    /// with these options ([`crate::observe::spectrum`]); `RunResult::spectrum`.
    #[serde(default)]
    pub spectrum: Option<crate::util::spectra::PsdOptions>,
    /// Count the bottom plate's sliding states every this many steps over the measured window
    /// ([`crate::observe::sliding::SlidingCounter`]: the fraction of the sampled steps in which
    /// the plate-grain contacts slide, streamed, no record kept); `RunResult::sliding`.
    #[serde(default)]
    pub sliding_every: Option<u64>,
    /// Accumulate every grain's rotation angles `theta_alpha_i(t)` every step over the measured
    /// window ([`crate::observe::rotation::RotationTracker`]); `RunResult::rotations`.
    #[serde(default)]
    pub rotations: Option<crate::observe::rotation::RotationOptions>,
    /// Record `Z(t)` (neighbour margin [`crate::observe::COORDINATION_DELTA_FRACTION`] of the
    /// smallest radius) and `V^CM(t)` every this many steps over the measured window
    /// ([`crate::observe::contacts::ContactRecorder`]); `RunResult::contacts`.
    #[serde(default)]
    pub contacts_every: Option<u64>,
    /// Record `Z(t)` and the collective rotation about the z axis `Omega_c(t)` every this many
    /// steps over the measured window ([`crate::observe::swirl::SwirlRecorder`]);
    /// `RunResult::swirl`.
    #[serde(default)]
    pub swirl_every: Option<u64>,
}

impl Probes {
    /// The part of a member's key that names the probes. The probes that existed before the
    /// structure probe keep the text of the derived `Debug` of that time, so that the keys of
    /// runs without the new probe (and their stored results) stay valid.
    fn key_text(&self) -> String {
        let mut t = format!(
            "Probes {{ grains: {:?}, trace_every: {:?}, plate: {:?} }}",
            self.grains, self.trace_every, self.plate
        );
        if self.structure {
            t.push_str(&format!(
                "|structure{STRUCTURE_FORMAT}@{}",
                crate::observe::structure::SNAPSHOT_SECONDS
            ));
        }
        if let Some(o) = &self.spectrum {
            t.push_str(&format!("|spectrum{o:?}"));
        }
        if let Some(k) = self.sliding_every {
            t.push_str(&format!("|sliding{SLIDING_FORMAT}@{k}"));
        }
        if let Some(o) = &self.rotations {
            t.push_str(&format!(
                "|rotations{}@{:?}",
                crate::observe::rotation::ROTATION_FORMAT,
                o.trace_every
            ));
            // only when set, so that the keys of the runs without a stride stay valid
            if let Some(k) = o.trace_stride {
                t.push_str(&format!("/stride{k}"));
            }
        }
        if let Some(k) = self.contacts_every {
            t.push_str(&format!(
                "|contacts{}@{k}",
                crate::observe::contacts::CONTACTS_FORMAT
            ));
        }
        if let Some(k) = self.swirl_every {
            t.push_str(&format!(
                "|swirl{}@{k}",
                crate::observe::swirl::SWIRL_FORMAT
            ));
        }
        t
    }
}

/// Version of the sliding count ([`crate::observe::sliding::SlidingFraction`] with
/// [`crate::observe::sliding::SLIDING_EPS`]); part of the key of the members with
/// [`Probes::sliding_every`] only.
pub const SLIDING_FORMAT: u32 = 1;

/// Version of [`StructureSummary`]; part of the key of the members with [`Probes::structure`].
pub const STRUCTURE_FORMAT: u32 = 1;

/// What the structure probe found in a run (see [`Probes::structure`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StructureSummary {
    /// The record from the start of the vibration (t = 0) to the end of the measured window.
    pub record: crate::observe::structure::StructureRecord,
    /// The drift over the intact part of the measured window.
    pub intact: crate::observe::structure::IntactDrift,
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
    /// The structure probe's record and the drift over the intact part of the window.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub structure: Option<StructureSummary>,
    /// Welch spectrum of the interval means of `V_x^CM` over the measured window
    /// ([`Probes::spectrum`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spectrum: Option<crate::util::spectra::Spectrum>,
    /// The bottom plate's sliding fraction over the measured window ([`Probes::sliding_every`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sliding: Option<crate::observe::sliding::SlidingFraction>,
    /// Every grain's rotation angles over the measured window ([`Probes::rotations`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotations: Option<crate::observe::rotation::RotationRecord>,
    /// `Z(t)` and `V^CM(t)` over the measured window ([`Probes::contacts_every`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contacts: Option<crate::observe::contacts::ContactRecord>,
    /// `Z(t)` and `Omega_c(t)` over the measured window ([`Probes::swirl_every`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub swirl: Option<crate::observe::swirl::SwirlRecord>,
    /// Wall-clock seconds this run took (build and settling included).
    pub wall_seconds: f64,
    /// CPU seconds of the thread that ran it (build and settling included; Linux, 10 ms
    /// resolution; `None` elsewhere and in results stored before it was recorded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cpu_seconds: Option<f64>,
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

/// Set the vibration of every vibrating wall and curved wall to `gamma` (amplitude from
/// `Gamma`).
pub fn set_gamma(scene: &mut Scene, gamma: f64) {
    let motions = scene
        .walls
        .iter_mut()
        .map(|w| &mut w.motion)
        .chain(scene.surfaces.iter_mut().map(|s| &mut s.motion));
    for motion in motions {
        if let MotionSpec::Vibrating(VibratingSpec {
            amplitude: a,
            gamma: g,
            ..
        }) = motion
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

/// A sweep member's scene: `base` at `gamma` with `seed`, its own output section dropped (a
/// member writes only its result) and its duration the transient plus the measured window.
pub fn member_scene(base: &Scene, gamma: f64, seed: u64, timing: Timing) -> Scene {
    let mut scene = base.clone();
    set_gamma(&mut scene, gamma);
    set_seed(&mut scene, seed);
    scene.output = Default::default();
    scene.run.duration.steps = None;
    scene.run.duration.seconds = Some(timing.transient + timing.measure);
    scene
}

/// A sweep member's stable key, `{label}-G{gamma}-s{seed}-{hash}`: the first 12 hex digits of
/// the blake3 hash of the member scene's TOML followed by `extra` (what else the result
/// depends on: formats, timing, probes, version).
pub fn member_key(
    label: &str,
    gamma: f64,
    seed: u64,
    scene: &Scene,
    extra: &str,
) -> Result<String, String> {
    let mut h = blake3::Hasher::new();
    h.update(scene.to_toml().map_err(|e| e.to_string())?.as_bytes());
    h.update(extra.as_bytes());
    let hash = h.finalize().to_hex()[..12].to_string();
    Ok(format!("{label}-G{gamma}-s{seed}-{hash}"))
}

/// Version of the structure reference of runs with `run.mirror_x` (part of their key only).
pub const MIRRORED_STRUCTURE_FORMAT: u32 = 2;

/// The structure probe's reference for a hexagonal scene: its lattice and its vacancies (those
/// of the built state: mirrored when the lattice spec or the run mirrors the packing); `None`
/// for another builder.
pub fn structure_spec(scene: &crate::scene::ValidScene) -> Option<structure::StructureSpec> {
    let l = scene.lattice()?;
    // the layout's vacancies as built: mirrored by the lattice's own `mirror_x`, and again by
    // the run's (`run.mirror_x` mirrors the whole built state)
    let reference = if l.mirror_x != scene.mirror_x() {
        l.lattice.mirror_sites_x(&l.vacancies)
    } else {
        l.vacancies.clone()
    };
    structure::StructureSpec::with_default_tolerance(l.lattice, &reference).ok()
}

/// CPU time (user + system) of the calling thread so far, s, from `/proc/thread-self/stat`
/// (Linux; `None` elsewhere).
pub fn thread_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
    let rest = stat.rsplit_once(')')?.1;
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let utime: f64 = fields.get(11)?.parse().ok()?;
    let stime: f64 = fields.get(12)?.parse().ok()?;
    // USER_HZ is 100 on every Linux configuration in practice.
    Some((utime + stime) / 100.0)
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
        let scene = member_scene(base, gamma, seed, timing);
        let key = member_key(
            label,
            gamma,
            seed,
            &scene,
            &format!(
                "{RESULT_FORMAT}|{timing:?}|{}|{}{}{}",
                probes.key_text(),
                crate::study::experiment::crate_version(),
                if probes.plate {
                    format!("|plate{PLATE_FORMAT}")
                } else {
                    String::new()
                },
                // the structure reference of a mirrored run was once taken unmirrored: those
                // stored results must not be reused
                if probes.structure && scene.run.mirror_x {
                    format!("|mirrored-reference{MIRRORED_STRUCTURE_FORMAT}")
                } else {
                    String::new()
                }
            ),
        )?;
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

    /// Run the simulation and measure: the transient, then the measured window of whole blocks
    /// with the observers the probes ask for ([`crate::observe::drift`]).
    pub fn execute(&self) -> Result<RunResult, String> {
        let started = std::time::Instant::now();
        let cpu0 = thread_cpu_seconds();
        let file = format!("{} (Gamma {}, seed {})", self.label, self.gamma, self.seed);
        let valid = self.scene.validate(&file).map_err(|e| e.to_string())?;
        let mut sim = build_valid(&valid, &BuildOptions::default()).map_err(|e| e.to_string())?;
        let dt = sim.dt;
        let t = self.timing;
        let sample_steps = steps(t.sample, dt);
        let block_samples = steps(t.block, dt * sample_steps as f64);
        let block_steps = block_samples * sample_steps;
        let n_blocks = ((t.measure / (block_steps as f64 * dt)).round() as u64).max(2);
        let transient_steps = steps(t.transient, dt);
        let n = sim.state.len();
        let err = |e: crate::util::error::RunError| format!("{file}: {e}");
        let mut structure = if self.probes.structure {
            let spec = structure_spec(&valid).ok_or_else(|| {
                format!("{file}: the structure probe needs an ordered (hexagonal) packing")
            })?;
            let every = steps(structure::SNAPSHOT_SECONDS, dt);
            Some(
                structure::StructureProbe::start(&sim, spec, every)
                    .map_err(|e| format!("{file}: {e}"))?,
            )
        } else {
            None
        };
        if transient_steps > 0 {
            match structure.as_mut() {
                Some(p) => observe::drive(&mut sim, transient_steps, &mut [p]).map_err(err)?,
                None => sim.run(transient_steps).map_err(err)?,
            }
        }
        let bottom = if self.probes.plate {
            Some(observe::bottom_wall(&sim).ok_or_else(|| {
                format!(
                    "{file}: the plate probe needs a bottom plate (a wall facing against gravity)"
                )
            })?)
        } else {
            None
        };
        let mut cm = CmDrift::start(&sim, sample_steps, block_samples);
        let mut grains = self
            .probes
            .grains
            .then(|| GrainTracks::start(&sim, sample_steps, block_samples));
        let mut trace = self.probes.trace_every.map(|e| {
            let every = steps(e, dt * sample_steps as f64);
            TraceRecorder::start(&sim, sample_steps, every, self.probes.grains)
        });
        let mut plate = bottom.map(|b| PlateRecorder::start(&sim, b, sample_steps));
        let mut series = self
            .probes
            .spectrum
            .map(|_| observe::spectrum::CmVelocitySeries::start(&sim, sample_steps));
        let measured_steps = n_blocks * block_steps;
        let mut sliding = match self.probes.sliding_every {
            Some(k) => {
                let b = observe::bottom_wall(&sim).ok_or_else(|| {
                    format!("{file}: the sliding count needs a bottom plate (a wall facing against gravity)")
                })?;
                let s0 = sim.step;
                Some(
                    observe::sliding::SlidingCounter::new(&sim, b, k, (s0, s0 + measured_steps))
                        .map_err(|e| format!("{file}: {e}"))?,
                )
            }
            None => None,
        };
        let mut rotations = self.probes.rotations.map(|o| {
            crate::observe::rotation::RotationTracker::start(
                &sim,
                block_steps,
                o.trace_every.map(|e| steps(e, dt)),
            )
            .with_trace_stride(o.trace_stride.unwrap_or(1))
        });
        let mut contacts = self.probes.contacts_every.map(|k| {
            let rmin = sim
                .state
                .radius
                .iter()
                .cloned()
                .fold(f64::INFINITY, f64::min);
            crate::observe::contacts::ContactRecorder::start(
                &sim,
                k,
                observe::COORDINATION_DELTA_FRACTION * rmin,
            )
        });
        let mut swirl = self.probes.swirl_every.map(|k| {
            let rmin = sim
                .state
                .radius
                .iter()
                .cloned()
                .fold(f64::INFINITY, f64::min);
            crate::observe::swirl::SwirlRecorder::start(
                &sim,
                k,
                observe::COORDINATION_DELTA_FRACTION * rmin,
            )
        });
        {
            let mut obs: Vec<&mut dyn Observer> = vec![&mut cm];
            if let Some(o) = swirl.as_mut() {
                obs.push(o);
            }
            if let Some(o) = rotations.as_mut() {
                obs.push(o);
            }
            if let Some(o) = contacts.as_mut() {
                obs.push(o);
            }
            if let Some(o) = sliding.as_mut() {
                obs.push(o);
            }
            if let Some(o) = series.as_mut() {
                obs.push(o);
            }
            if let Some(o) = plate.as_mut() {
                obs.push(o);
            }
            if let Some(o) = grains.as_mut() {
                obs.push(o);
            }
            if let Some(o) = trace.as_mut() {
                obs.push(o);
            }
            if let Some(o) = structure.as_mut() {
                obs.push(o);
            }
            observe::drive(&mut sim, measured_steps, &mut obs).map_err(err)?;
        }
        let d = cm.finish();
        let spectrum = match (&series, &self.probes.spectrum) {
            (Some(s), Some(o)) => Some(
                s.spectrum(d.samples as usize, o)
                    .map_err(|e| format!("{file}: spectrum of Vx_cm: {e}"))?,
            ),
            _ => None,
        };
        let structure = match structure {
            Some(p) => {
                let record = p.finish().map_err(|e| format!("{file}: {e}"))?;
                let t0 = transient_steps as f64 * dt;
                let t1 = (transient_steps + n_blocks * block_steps) as f64 * dt;
                let block_snaps = (t.block / structure::SNAPSHOT_SECONDS).round().max(1.0) as usize;
                let intact = structure::intact_drift(&record, t0, t1, block_snaps);
                Some(StructureSummary { record, intact })
            }
            None => None,
        };
        Ok(RunResult {
            label: self.label.clone(),
            gamma: self.gamma,
            seed: self.seed,
            grains: n,
            measured: d.measured,
            block: d.block,
            vx_mean: d.vx_mean,
            vx_se: d.vx_se,
            vx_blocks: d.vx_blocks,
            vx_var: d.vx_var,
            vx_var_se: d.vx_var_se,
            grain_stats: grains.map(|g| g.finish()),
            trace: trace.map(TraceRecorder::finish),
            plate: plate.map(|p| p.finish(&sim, d.samples)),
            structure,
            spectrum,
            sliding: sliding.map(|c| c.finish()),
            rotations: rotations.map(|r| r.finish()),
            contacts: contacts.map(|c| c.finish()),
            swirl: swirl.map(|c| c.finish()),
            wall_seconds: started.elapsed().as_secs_f64(),
            cpu_seconds: thread_cpu_seconds().zip(cpu0).map(|(b, a)| b - a),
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
        Point::from_estimates(
            &runs.first().map(|r| r.label.clone()).unwrap_or_default(),
            runs.first().map(|r| r.gamma).unwrap_or(f64::NAN),
            means,
            ses,
            vars,
        )
    }

    /// Combine per-run estimates `means +- ses` (and the runs' `sigma^2(V_x^CM)`, `vars`) of one
    /// family at one `Gamma` (see the type's documentation for `se`).
    pub fn from_estimates(
        label: &str,
        gamma: f64,
        means: Vec<f64>,
        ses: Vec<f64>,
        vars: Vec<f64>,
    ) -> Point {
        let n = means.len();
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
        let drifts = |m: f64, e: f64| m.abs() / e > SIGNIFICANCE_K;
        Point {
            label: label.to_string(),
            gamma,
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
            runs_significant: means
                .iter()
                .zip(&ses)
                .filter(|(m, e)| drifts(**m, **e))
                .count(),
            runs_significant_positive: means
                .iter()
                .zip(&ses)
                .filter(|(m, e)| drifts(**m, **e) && **m > 0.0)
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

/// A run's drift over the intact part of its window counts when the structure held for at
/// least this long inside the window, s (two of the 1 s blocks, the fewest that give a block
/// error).
pub const MIN_INTACT_SECONDS: f64 = 2.0;

/// A point over intact parts needs at least this many runs whose structure held for
/// [`MIN_INTACT_SECONDS`] (with five seeds: more than half).
pub const MIN_INTACT_RUNS: usize = 3;

/// The run's drift over the intact part of its window, `(mean, se)`, when it counts (the
/// structure probe ran, the structure held for [`MIN_INTACT_SECONDS`] and gave a block error).
pub fn intact_estimate(r: &RunResult) -> Option<(f64, f64)> {
    let s = r.structure.as_ref()?;
    let d = &s.intact;
    (d.intact_time >= MIN_INTACT_SECONDS - 1e-9 && d.vx_se.is_finite() && d.vx_mean.is_finite())
        .then_some((d.vx_mean, d.vx_se))
}

/// The point of one family at one `Gamma` over the intact parts of its runs' windows: the runs
/// with an [`intact_estimate`] combined like [`Point::from_runs`]; `None` with fewer than
/// [`MIN_INTACT_RUNS`] such runs (the structure the family names does not hold there, so the
/// point cannot test a claim about it).
pub fn intact_point(runs: &[&RunResult]) -> Option<Point> {
    let est: Vec<(f64, f64, f64)> = runs
        .iter()
        .filter_map(|r| intact_estimate(r).map(|(m, e)| (m, e, r.vx_var)))
        .collect();
    if est.len() < MIN_INTACT_RUNS {
        return None;
    }
    let first = runs.first()?;
    Some(Point::from_estimates(
        &first.label,
        first.gamma,
        est.iter().map(|e| e.0).collect(),
        est.iter().map(|e| e.1).collect(),
        est.iter().map(|e| e.2).collect(),
    ))
}

/// [`intact_point`] of every family and `Gamma` that has one, in order of first appearance.
pub fn intact_points(results: &[RunResult]) -> Vec<Point> {
    points(results)
        .iter()
        .filter_map(|p| {
            let runs: Vec<&RunResult> = results
                .iter()
                .filter(|r| r.label == p.label && r.gamma.to_bits() == p.gamma.to_bits())
                .collect();
            intact_point(&runs)
        })
        .collect()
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
