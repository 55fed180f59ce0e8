//! What a DEM run leaves behind ([`RunResult`], small JSON in the sweep directory), and the
//! builders of synthetic results for tests and what-if analyses.

pub use crate::observe::drift::{gammas_pm, GrainStats, PlateStats, Trace};
use crate::observe::structure::{IntactDrift, StructureRecord, StructureTrack};
use crate::study::claims::rules::SIGNIFICANCE_K;
use serde::{Deserialize, Serialize};
// the probes' fields the results' docs name
#[cfg(doc)]
use super::Probes;

/// What the structure probe found in a run (see [`super::Probes::structure`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StructureSummary {
    /// The record from the start of the vibration (t = 0) to the end of the measured window.
    pub record: StructureRecord,
    /// The drift over the intact part of the measured window.
    pub intact: IntactDrift,
}

/// What one run leaves behind.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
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
    /// The grains' relative motion per lag ([`Probes::fluidity_every`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fluidity: Option<crate::observe::fluidity::FluidityRecord>,
    /// The bottom layer's flights and the lid's contacts ([`Probes::touch_every`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub touch: Option<crate::observe::touch::TouchRecord>,
    /// A claim's own per-run analysis of the time series, when this result was rebuilt from a
    /// committed record ([`super::RunRecord::to_result`]), which keeps the analysis and not the
    /// series; never in a run file (a run computes it from its series).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub derived: Option<serde_json::Value>,
    /// Wall-clock seconds this run took (build and settling included).
    pub wall_seconds: f64,
    /// CPU seconds of the thread that ran it (build and settling included; Linux, 10 ms
    /// resolution; `None` elsewhere and in results stored before it was recorded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cpu_seconds: Option<f64>,
}

impl RunResult {
    /// Field `name` of the claim's per-run analysis kept in a committed record
    /// ([`RunResult::derived`]), read as `T`; `None` in a result of a run (which has its series
    /// instead) or without that field.
    pub fn derived_field<T: serde::de::DeserializeOwned>(&self, name: &str) -> Option<T> {
        let v = self.derived.as_ref()?.get(name)?;
        serde_json::from_value(v.clone()).ok()
    }

    /// [`RunResult::derived_field`] for a number: `null` (how JSON writes NaN) reads back as
    /// NaN; `None` without the field.
    pub fn derived_f64(&self, name: &str) -> Option<f64> {
        let v = self.derived.as_ref()?.get(name)?;
        if v.is_null() {
            Some(f64::NAN)
        } else {
            v.as_f64()
        }
    }

    /// [`RunResult::derived_f64`] for an array of numbers (`null` entries read back as NaN).
    pub fn derived_f64s(&self, name: &str) -> Option<Vec<f64>> {
        let v = self.derived.as_ref()?.get(name)?.as_array()?;
        Some(v.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect())
    }

    /// `|<V_x^CM>| / se` of this run alone (its block error).
    pub fn z(&self) -> f64 {
        self.vx_mean.abs() / self.vx_se
    }

    /// The run drifts on its own: `|<V_x^CM>| > SIGNIFICANCE_K * se`.
    pub fn drifts(&self) -> bool {
        self.z() > SIGNIFICANCE_K
    }
}
impl StructureSummary {
    /// A synthetic record (tests and what-if analyses): no snapshots, and a window `window`
    /// (s from the start of the vibration) whose structure held `intact_time` seconds, the
    /// intact part drifting at `vx_mean +- vx_se`.
    pub fn synthetic(window: (f64, f64), intact_time: f64, vx_mean: f64, vx_se: f64) -> Self {
        StructureSummary {
            record: StructureRecord {
                track: StructureTrack::new(),
                x_cm: Vec::new(),
            },
            intact: IntactDrift {
                window,
                intact_time,
                intact_fraction: intact_time / (window.1 - window.0),
                vx_mean,
                vx_se,
                blocks: Vec::new(),
            },
        }
    }
}

impl RunResult {
    /// A synthetic run (tests and what-if analyses): `label` at `gamma` with `seed`, drift
    /// `vx_mean +- vx_se` over a measured window of `measured` seconds in blocks of `block`
    /// seconds, nothing else measured. Set other fields with `RunResult { .., ..synthetic }`.
    pub fn synthetic(
        label: &str,
        gamma: f64,
        seed: u64,
        vx_mean: f64,
        vx_se: f64,
        measured: f64,
        block: f64,
    ) -> RunResult {
        RunResult {
            label: label.to_string(),
            gamma,
            seed,
            measured,
            block,
            vx_mean,
            vx_se,
            ..RunResult::default()
        }
    }
}
