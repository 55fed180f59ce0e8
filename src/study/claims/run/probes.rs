//! What a DEM run measures ([`Probes`], part of its key) and the probe set that starts and
//! finishes the observers the probes ask for ([`ProbeSet`]).
//!
//! A new probe touches this file only (a field of [`Probes`], its text in
//! [`Probes::key_text`], its observer in [`ProbeSet`]) and one field of
//! [`super::RunResult`] (which has a `Default`, so no other literal changes).

use super::member::{steps, structure_spec, Windows, SLIDING_COUNT_FORMAT, STRUCTURE_FORMAT};
use super::{RunResult, StructureSummary};
use crate::engine::Simulation;
use crate::observe::{
    self,
    contacts::ContactRecorder,
    drift::{CmDrift, GrainTracks, PlateRecorder, TraceRecorder},
    rotation::RotationTracker,
    sliding::SlidingCounter,
    spectrum::CmVelocitySeries,
    structure::{self, StructureProbe},
    swirl::SwirlRecorder,
    Observer,
};
use crate::scene::ValidScene;
use crate::util::error::RunError;
use serde::{Deserialize, Serialize};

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
    pub fn key_text(&self) -> String {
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
            t.push_str(&format!("|sliding{SLIDING_COUNT_FORMAT}@{k}"));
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

/// The observers of one run, started from its [`Probes`]: the structure probe watches from the
/// start of the vibration ([`ProbeSet::new`], [`ProbeSet::run_transient`]), the others the
/// measured window ([`ProbeSet::start_window`]); [`ProbeSet::finish`] turns them into a
/// [`RunResult`] (without the run's label, `Gamma`, seed and times, which the member adds).
/// The centre-of-mass drift is always measured. Errors are the observers' own, without the
/// run's name.
pub struct ProbeSet {
    probes: Probes,
    w: Windows,
    structure: Option<StructureProbe>,
    cm: Option<CmDrift>,
    grains: Option<GrainTracks>,
    trace: Option<TraceRecorder>,
    plate: Option<PlateRecorder>,
    series: Option<CmVelocitySeries>,
    sliding: Option<SlidingCounter>,
    rotations: Option<RotationTracker>,
    contacts: Option<ContactRecorder>,
    swirl: Option<SwirlRecorder>,
}

/// The smallest radius of the simulation's grains, m.
fn smallest_radius(sim: &Simulation) -> f64 {
    sim.state
        .radius
        .iter()
        .cloned()
        .fold(f64::INFINITY, f64::min)
}

impl ProbeSet {
    /// The probe set of `probes` on the freshly built `sim` of `valid`, with the windows `w`:
    /// starts the structure probe (its snapshots count from the start of the vibration).
    pub fn new(
        probes: &Probes,
        valid: &ValidScene,
        sim: &Simulation,
        w: Windows,
    ) -> Result<ProbeSet, String> {
        let structure = if probes.structure {
            let spec = structure_spec(valid)
                .ok_or("the structure probe needs an ordered (hexagonal) packing")?;
            let every = steps(structure::SNAPSHOT_SECONDS, w.dt);
            Some(StructureProbe::start(sim, spec, every).map_err(|e| e.to_string())?)
        } else {
            None
        };
        Ok(ProbeSet {
            probes: *probes,
            w,
            structure,
            cm: None,
            grains: None,
            trace: None,
            plate: None,
            series: None,
            sliding: None,
            rotations: None,
            contacts: None,
            swirl: None,
        })
    }

    /// Run the discarded transient ([`Windows::transient_steps`]), with the structure probe
    /// when it is asked for.
    pub fn run_transient(&mut self, sim: &mut Simulation) -> Result<(), RunError> {
        let n = self.w.transient_steps;
        if n > 0 {
            match self.structure.as_mut() {
                Some(p) => observe::drive(sim, n, &mut [p])?,
                None => sim.run(n)?,
            }
        }
        Ok(())
    }

    /// Start the observers of the measured window (after the transient).
    pub fn start_window(&mut self, sim: &Simulation) -> Result<(), String> {
        let (p, w) = (self.probes, self.w);
        let dt = w.dt;
        let bottom =
            if p.plate {
                Some(observe::bottom_wall(sim).ok_or(
                    "the plate probe needs a bottom plate (a wall facing against gravity)",
                )?)
            } else {
                None
            };
        self.cm = Some(CmDrift::start(sim, w.sample_steps, w.block_samples));
        self.grains = p
            .grains
            .then(|| GrainTracks::start(sim, w.sample_steps, w.block_samples));
        self.trace = p.trace_every.map(|e| {
            let every = steps(e, dt * w.sample_steps as f64);
            TraceRecorder::start(sim, w.sample_steps, every, p.grains)
        });
        self.plate = bottom.map(|b| PlateRecorder::start(sim, b, w.sample_steps));
        self.series = p
            .spectrum
            .map(|_| CmVelocitySeries::start(sim, w.sample_steps));
        self.sliding = match p.sliding_every {
            Some(k) => {
                let b = observe::bottom_wall(sim).ok_or(
                    "the sliding count needs a bottom plate (a wall facing against gravity)",
                )?;
                let s0 = sim.step;
                Some(
                    SlidingCounter::new(sim, b, k, (s0, s0 + w.measured_steps()))
                        .map_err(|e| e.to_string())?,
                )
            }
            None => None,
        };
        self.rotations = p.rotations.map(|o| {
            RotationTracker::start(sim, w.block_steps, o.trace_every.map(|e| steps(e, dt)))
                .with_trace_stride(o.trace_stride.unwrap_or(1))
        });
        self.contacts = p.contacts_every.map(|k| {
            ContactRecorder::start(
                sim,
                k,
                observe::COORDINATION_DELTA_FRACTION * smallest_radius(sim),
            )
        });
        self.swirl = p.swirl_every.map(|k| {
            SwirlRecorder::start(
                sim,
                k,
                observe::COORDINATION_DELTA_FRACTION * smallest_radius(sim),
            )
        });
        Ok(())
    }

    /// The observers of the measured window, the centre-of-mass drift first.
    pub fn observers(&mut self) -> Vec<&mut dyn Observer> {
        let mut obs: Vec<&mut dyn Observer> = Vec::new();
        if let Some(o) = self.cm.as_mut() {
            obs.push(o);
        }
        if let Some(o) = self.swirl.as_mut() {
            obs.push(o);
        }
        if let Some(o) = self.rotations.as_mut() {
            obs.push(o);
        }
        if let Some(o) = self.contacts.as_mut() {
            obs.push(o);
        }
        if let Some(o) = self.sliding.as_mut() {
            obs.push(o);
        }
        if let Some(o) = self.series.as_mut() {
            obs.push(o);
        }
        if let Some(o) = self.plate.as_mut() {
            obs.push(o);
        }
        if let Some(o) = self.grains.as_mut() {
            obs.push(o);
        }
        if let Some(o) = self.trace.as_mut() {
            obs.push(o);
        }
        if let Some(o) = self.structure.as_mut() {
            obs.push(o);
        }
        obs
    }

    /// Run the measured window ([`Windows::measured_steps`]) with every observer.
    pub fn run_window(&mut self, sim: &mut Simulation) -> Result<(), RunError> {
        let n = self.w.measured_steps();
        observe::drive(sim, n, &mut self.observers())
    }

    /// What the observers measured, as a [`RunResult`] with an empty label, `Gamma` 0, seed 0
    /// and no times (the member fills those in).
    pub fn finish(self, sim: &Simulation) -> Result<RunResult, String> {
        let w = self.w;
        let cm = self
            .cm
            .ok_or("the probe set finished before its window started")?;
        let d = cm.finish();
        let spectrum = match (&self.series, &self.probes.spectrum) {
            (Some(s), Some(o)) => Some(
                s.spectrum(d.samples as usize, o)
                    .map_err(|e| format!("spectrum of Vx_cm: {e}"))?,
            ),
            _ => None,
        };
        let structure = match self.structure {
            Some(p) => {
                let record = p.finish().map_err(|e| e.to_string())?;
                let t0 = w.transient_steps as f64 * w.dt;
                let t1 = (w.transient_steps + w.n_blocks * w.block_steps) as f64 * w.dt;
                let block_snaps = (w.timing.block / structure::SNAPSHOT_SECONDS)
                    .round()
                    .max(1.0) as usize;
                let intact = structure::intact_drift(&record, t0, t1, block_snaps);
                Some(StructureSummary { record, intact })
            }
            None => None,
        };
        Ok(RunResult {
            grains: sim.state.len(),
            measured: d.measured,
            block: d.block,
            vx_mean: d.vx_mean,
            vx_se: d.vx_se,
            vx_blocks: d.vx_blocks,
            vx_var: d.vx_var,
            vx_var_se: d.vx_var_se,
            grain_stats: self.grains.map(|g| g.finish()),
            trace: self.trace.map(TraceRecorder::finish),
            plate: self.plate.map(|p| p.finish(sim, d.samples)),
            structure,
            spectrum,
            sliding: self.sliding.map(|c| c.finish()),
            rotations: self.rotations.map(|r| r.finish()),
            contacts: self.contacts.map(|c| c.finish()),
            swirl: self.swirl.map(|c| c.finish()),
            ..RunResult::default()
        })
    }
}
