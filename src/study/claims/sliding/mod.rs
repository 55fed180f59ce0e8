//! `claim_sliding`: the sliding-dominated motion and the plate's frictional asymmetry (paper
//! Fig. 3f-h and Fig. 4a-c; the supplement's contact model).
//!
//! The runs ([`SlidingRun`]) are the ordered mirror pair BL/BR at the paper's `Gamma = 1.25`
//! (Fig. 4a-c) and at [`DRIFT_GAMMA`], where today's layouts keep their structure and drift,
//! and random packings at [`RANDOM_GAMMAS`] with several pour seeds. BL and BR follow a
//! reading of the paper's layouts ([`SweepConfig::reading`], default
//! [`super::layouts::DEFAULT_READING`], as the ordered claims): [`mirror_pair`] makes them from
//! the FC scene with [`super::layouts::candidate_scene`]. The claim ([`claim_sliding`]) writes
//! [`SweepConfig::report_dir`]`("claim_sliding")` (quick default `report/quick/`, `--full`
//! `report/`), another reading than the default under `<report root>/readings/<reading>/`.
//! Every run records the
//! bottom plate densely ([`crate::observe::sliding`]: definitions of the sliding instants,
//! layers, stick-slip measure and `gamma+-` are there, fixed before any run) over its whole
//! measured window, measures the centre-of-mass drift like every DEM claim, and for ordered
//! packings runs the structure probe from the start of the vibration so that every analysed
//! window carries its intact fraction: a verdict on a broken structure is labelled as such.
//!
//! The decision rules ([`sliding_carries_displacement`], [`stick_slip_between_layers`],
//! [`drift_towards_lower_friction`], [`mirror_swaps_gammas`]) are functions of the runs'
//! results with every threshold a named constant here; their cores ([`decide_fraction`],
//! [`decide_stick_slip`], [`decide_binomial`]) are plain functions of numbers.

use super::harness::{self, Plan, SweepConfig};
use super::layouts::Candidate;
use super::rules::{
    combine, decide_binomial, FRACTION_PASS, INTACT_WINDOW_FRACTION, SIGNIFICANCE_K, WILSON_Z,
};
use super::run::{
    member_key, member_scene, steps, structure_spec, RunResult, Timing, Windows,
    SLIDING_RESULT_FORMAT,
};
use crate::build::{build_valid, BuildOptions};
use crate::model::lattice::Layout;
use crate::observe::sliding::{
    self, analyse, classes, cumulative, Cumulative, Definition, GrainContactSample, Layers,
    SlideClass, SlidingAnalysis, SlidingRecorder, DENSE_EVERY_STEPS,
};
use crate::observe::{self, drift::CmDrift, structure, Observer};
use crate::scene::Scene;
use crate::study::error::StudyError;
use crate::util::plot::{save_panels_png, Figure, Series};
use crate::util::stats;
use crate::verdict::{Check, Verdict};
use serde::{Deserialize, Serialize};
use serde_json::json;
use std::path::{Path, PathBuf};

mod checks;
mod claim;
mod member;
mod outputs;

pub use self::checks::*;
pub use self::claim::*;
pub use self::member::*;
pub use self::outputs::*;

// ---------------------------------------------------------------- types

/// The paper's `Gamma` of Fig. 4a-c (BL).
pub const PAPER_GAMMA: f64 = 1.25;
/// The `Gamma` where today's BL/BR (reading `plate_mirror-settle`, the committed scenes') keep
/// their layout and drift (`report/claim_mirror`: BL
/// -0.037, BR +0.038 mm/s at 0.7; the structure probe finds them broken within about 0.1 s at
/// `Gamma >= 1.0`).
pub const DRIFT_GAMMA: f64 = 0.7;
/// The ordered runs' `Gamma`.
pub const ORDERED_GAMMAS: [f64; 2] = [DRIFT_GAMMA, PAPER_GAMMA];
/// The random packings' `Gamma` (the issue's 0.7 and 1.5).
pub const RANDOM_GAMMAS: [f64; 2] = [0.7, 1.5];

/// The labels of the mirror pair.
pub const MIRROR_LABELS: [&str; 2] = ["bl", "br"];
/// The random scene's default file.
pub const DEFAULT_RANDOM_SCENE: &str = "quasi2d_random";

/// Length of the Fig. 4a/4c excerpt kept per run, from the start of the measured window, s
/// (10 driving periods).
pub const FIGURE_SECONDS: f64 = 0.1;
/// Length of the per-grain excerpt kept per run, s (5 periods).
pub const DETAIL_SECONDS: f64 = 0.05;

/// "Most of the net displacement": the sliding fraction must exceed one half.
pub const MOST_FRACTION: f64 = 0.5;
/// The smallest stick-slip excess (rise or drop over the surrogate, in units of the bottom
/// layer's displacement over the same time) that counts as an effect: 10 %.
pub const MIN_RELATIVE_EFFECT: f64 = 0.1;
/// A run enters the stick-slip check with at least this many sliding ends.
pub const MIN_EVENTS: usize = 10;
/// Ordered (lattice) or random (poured) packing: decides the layer rule.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Family {
    Ordered,
    Random,
}

impl Family {
    pub fn as_str(self) -> &'static str {
        match self {
            Family::Ordered => "ordered",
            Family::Random => "random",
        }
    }
}

/// What the structure probe saw over a run's analysed window (ordered packings).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StructureState {
    /// Fraction of the analysed window covered by intact segments.
    pub intact_fraction: f64,
    /// Survival time from the start of the vibration, s (censored when `never_broke`).
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub survival_time: f64,
    pub never_broke: bool,
    /// Whether the layout was intact at the start of the analysed window (the layers were
    /// taken from that snapshot).
    pub intact_at_start: bool,
}

/// The Fig. 4a/4c excerpt of a run: the first [`FIGURE_SECONDS`] of the dense record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Excerpt {
    /// Time from the start of the measured window, s.
    pub t: Vec<f64>,
    /// Summed `F_c = mu |F^N| - |F^T_x|`, N.
    pub fc: Vec<f64>,
    /// `mu |F^N|`, N.
    pub cap: Vec<f64>,
    pub class: Vec<SlideClass>,
    pub class_cap: Vec<SlideClass>,
    /// `Delta X(t) - Delta X(t_0)`, m.
    pub delta_x: Vec<f64>,
}

/// What one run leaves behind.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SlidingResult {
    pub label: String,
    pub family: Family,
    pub gamma: f64,
    pub seed: u64,
    /// The centre-of-mass drift over the measured window, as in every DEM claim.
    pub drift: RunResult,
    pub analysis: SlidingAnalysis,
    pub structure: Option<StructureState>,
    pub excerpt: Excerpt,
    /// Fig. 4b curves over the whole window, every half period.
    pub cumulative: Cumulative,
    /// Fig. 3f-h: binned `F^T_x` (N) against the bottom layer's summed `v_x` (m/s).
    pub binned: Vec<(f64, f64)>,
    /// Every plate contact in the first [`DETAIL_SECONDS`] (per grain).
    pub detail: Vec<GrainContactSample>,
    /// Wall-clock seconds of the run.
    pub wall_seconds: f64,
}

impl SlidingResult {
    /// The run's drift is significant on its own (`|<V_x^CM>| > SIGNIFICANCE_K se`).
    pub fn drifts(&self) -> bool {
        self.drift.drifts()
    }

    /// The analysed window counts as intact ([`INTACT_WINDOW_FRACTION`]); `None` for random
    /// packings.
    pub fn intact(&self) -> Option<bool> {
        self.structure
            .as_ref()
            .map(|s| s.intact_fraction >= INTACT_WINDOW_FRACTION)
    }

    /// A result from an analysis alone (tests and what-if analyses): drift `vx_mean +- vx_se`
    /// over `measured` seconds, no structure, empty figures.
    pub fn synthetic(
        label: &str,
        family: Family,
        gamma: f64,
        seed: u64,
        vx_mean: f64,
        vx_se: f64,
        analysis: SlidingAnalysis,
    ) -> SlidingResult {
        SlidingResult {
            label: label.into(),
            family,
            gamma,
            seed,
            drift: RunResult::synthetic(label, gamma, seed, vx_mean, vx_se, 1.0, 1.0),
            analysis,
            structure: None,
            excerpt: Excerpt {
                t: Vec::new(),
                fc: Vec::new(),
                cap: Vec::new(),
                class: Vec::new(),
                class_cap: Vec::new(),
                delta_x: Vec::new(),
            },
            cumulative: Cumulative {
                t: Vec::new(),
                sliding: Vec::new(),
                other: Vec::new(),
                x_cm: Vec::new(),
            },
            binned: Vec::new(),
            detail: Vec::new(),
            wall_seconds: 0.0,
        }
    }
}
