//! One sweep member of a DEM claim ([`DemRun`]), its windows ([`Timing`], [`Windows`]), its
//! stable key ([`member_key`]) and every version constant that a stored run's key carries
//! ([`FORMATS`]).
//!
//! A member's key is `{label}-G{gamma}-s{seed}-{hash}`, the hash taken over the member scene's
//! TOML and a text naming everything else the result depends on: the result format, the
//! timing, the probes ([`super::Probes`]), the crate version and the formats of the probes it
//! runs. A stored result is reused only under the same key, so a change of meaning bumps a
//! format here (and re-runs only the members that carry it).

use super::probes::ProbeSet;
use super::{Probes, RunResult};
use crate::build::{build_valid, BuildOptions};
use crate::observe::structure;
use crate::scene::{HexagonalSpec, MotionSpec, ParticlesSpec, PouredSpec, Scene, VibratingSpec};
use serde::{Deserialize, Serialize};

/// Sampling interval of `V_x^CM` in every claim's runs: 100 steps of the paper's dt (1.35 ms).
pub const SAMPLE_SECONDS: f64 = 1.35e-3;

/// Version of [`RunResult`]'s meaning; part of every member key, so that results written by
/// an older analysis are never reused.
pub const RESULT_FORMAT: u32 = 2;

/// Version of [`PlateStats`]; part of the key of the members with [`Probes::plate`] only, so
/// that a change of the plate's record re-runs just those.
pub const PLATE_FORMAT: u32 = 2;

/// Version of the sliding count ([`crate::observe::sliding::SlidingFraction`] with
/// [`crate::observe::sliding::SLIDING_EPS`]); part of the key of the members with
/// [`Probes::sliding_every`] only.
pub const SLIDING_COUNT_FORMAT: u32 = 1;

/// Version of [`super::StructureSummary`]; part of the key of the members with
/// [`Probes::structure`].
pub const STRUCTURE_FORMAT: u32 = 1;

/// Version of the structure reference of runs with `run.mirror_x` (part of their key only).
pub const MIRRORED_STRUCTURE_FORMAT: u32 = 2;

/// Version of `claim_sliding`'s per-run result (its `SlidingResult`, and the analysis constants
/// of [`crate::observe::sliding`]); part of the key of every member of that claim. Not the
/// sliding count of [`SLIDING_COUNT_FORMAT`].
pub const SLIDING_RESULT_FORMAT: u32 = 1;

/// One version constant that stored run keys carry.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Format {
    /// The constant's name.
    pub name: &'static str,
    /// Its value.
    pub version: u32,
    /// The text it is written with in a key (`{tag}{version}`).
    pub tag: &'static str,
    /// Which members carry it.
    pub carried_by: &'static str,
}

/// Every version constant of the stored runs' keys, in one table: bump one when the meaning of
/// what it versions changes, and only the members that carry it run again. (The three probe
/// formats of the observation layer are defined beside their recorders and listed here.)
pub const FORMATS: [Format; 9] = [
    Format {
        name: "RESULT_FORMAT",
        version: RESULT_FORMAT,
        tag: "",
        carried_by: "every DemRun (the key's first field)",
    },
    Format {
        name: "PLATE_FORMAT",
        version: PLATE_FORMAT,
        tag: "|plate",
        carried_by: "DemRun with Probes::plate",
    },
    Format {
        name: "STRUCTURE_FORMAT",
        version: STRUCTURE_FORMAT,
        tag: "|structure",
        carried_by: "DemRun with Probes::structure",
    },
    Format {
        name: "MIRRORED_STRUCTURE_FORMAT",
        version: MIRRORED_STRUCTURE_FORMAT,
        tag: "|mirrored-reference",
        carried_by: "DemRun with Probes::structure and run.mirror_x",
    },
    Format {
        name: "SLIDING_COUNT_FORMAT",
        version: SLIDING_COUNT_FORMAT,
        tag: "|sliding",
        carried_by: "DemRun with Probes::sliding_every",
    },
    Format {
        name: "observe::rotation::ROTATION_FORMAT",
        version: crate::observe::rotation::ROTATION_FORMAT,
        tag: "|rotations",
        carried_by: "DemRun with Probes::rotations",
    },
    Format {
        name: "observe::contacts::CONTACTS_FORMAT",
        version: crate::observe::contacts::CONTACTS_FORMAT,
        tag: "|contacts",
        carried_by: "DemRun with Probes::contacts_every",
    },
    Format {
        name: "observe::swirl::SWIRL_FORMAT",
        version: crate::observe::swirl::SWIRL_FORMAT,
        tag: "|swirl",
        carried_by: "DemRun with Probes::swirl_every",
    },
    Format {
        name: "SLIDING_RESULT_FORMAT",
        version: SLIDING_RESULT_FORMAT,
        tag: "sliding",
        carried_by: "every member of claim_sliding (its key's first field)",
    },
];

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

/// A run's windows in steps of the built simulation (`dt`), from its [`Timing`]: every
/// interval rounded to whole steps (at least one), the block to whole samples and the measured
/// window to whole blocks (at least two).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Windows {
    /// The windows in seconds, as asked for.
    pub timing: Timing,
    /// The simulation's time step, s.
    pub dt: f64,
    /// Steps between two samples of `V_x^CM`.
    pub sample_steps: u64,
    /// Samples in a block.
    pub block_samples: u64,
    /// Steps in a block.
    pub block_steps: u64,
    /// Blocks in the measured window.
    pub n_blocks: u64,
    /// Steps of the discarded transient.
    pub transient_steps: u64,
}

impl Windows {
    /// The windows of `t` at time step `dt`.
    pub fn new(t: Timing, dt: f64) -> Windows {
        let sample_steps = steps(t.sample, dt);
        let block_samples = steps(t.block, dt * sample_steps as f64);
        let block_steps = block_samples * sample_steps;
        let n_blocks = ((t.measure / (block_steps as f64 * dt)).round() as u64).max(2);
        Windows {
            timing: t,
            dt,
            sample_steps,
            block_samples,
            block_steps,
            n_blocks,
            transient_steps: steps(t.transient, dt),
        }
    }

    /// Steps of the measured window (whole blocks).
    pub fn measured_steps(&self) -> u64 {
        self.n_blocks * self.block_steps
    }
}

/// `interval` in whole steps of `dt`, at least one.
pub fn steps(interval: f64, dt: f64) -> u64 {
    (interval / dt).round().max(1.0) as u64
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
                crate::verdict::crate_version(),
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
    /// with the observers the probes ask for ([`ProbeSet`]).
    pub fn execute(&self) -> Result<RunResult, String> {
        let started = std::time::Instant::now();
        let cpu0 = thread_cpu_seconds();
        let file = format!("{} (Gamma {}, seed {})", self.label, self.gamma, self.seed);
        let valid = self.scene.validate(&file).map_err(|e| e.to_string())?;
        let mut sim = build_valid(&valid, &BuildOptions::default()).map_err(|e| e.to_string())?;
        let named = |e: String| format!("{file}: {e}");
        let run_err = |e: crate::util::error::RunError| format!("{file}: {e}");
        let w = Windows::new(self.timing, sim.dt);
        let mut probes = ProbeSet::new(&self.probes, &valid, &sim, w).map_err(named)?;
        probes.run_transient(&mut sim).map_err(run_err)?;
        probes.start_window(&sim).map_err(named)?;
        probes.run_window(&mut sim).map_err(run_err)?;
        let measured = probes.finish(&sim).map_err(named)?;
        Ok(RunResult {
            label: self.label.clone(),
            gamma: self.gamma,
            seed: self.seed,
            wall_seconds: started.elapsed().as_secs_f64(),
            cpu_seconds: thread_cpu_seconds().zip(cpu0).map(|(b, a)| b - a),
            ..measured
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
