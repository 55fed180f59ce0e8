//! `claim_scaling`: size effects of random and ordered packings (paper, "System's size effects",
//! Fig. 4d-e; supplement, "Size effects", Fig. "SystemSize").
//!
//! # The runs
//!
//! Random packings of `N` modules ([`random_modules`]): the base scene `quasi2d_random` (60
//! grains, radii 1.5/2/2.5 mm in equal numbers, x period 32 mm) with every species count and the
//! x period multiplied by `N` and the same poured builder (insertion, 1 s settle), one pour seed
//! per realization. The committed scenes `scaling/quasi2d_random_n<N>.toml` are this function's output
//! ([`module_scene_text`]; `tests/scaling.rs` checks that they match). Each run measures
//! `<V_x^CM>` with block errors and `sigma^2(V_x^CM)` ([`crate::observe::drift::CmDrift`]) and
//! the Welch spectrum of the interval means of `V_x^CM` ([`crate::observe::spectrum`]).
//!
//! # Spectrum and `D` (fixed before any run)
//!
//! * Sampling `Delta` = [`super::run::SAMPLE_SECONDS`] = 1.35 ms (100 steps, Nyquist
//!   370 Hz): the mean of `V_x^CM` over each interval, for the reasons in
//!   [`crate::observe::spectrum`] (exact `D` at `f -> 0`, no aliasing of the driving
//!   harmonics).
//! * Welch: Hann window, 50 % overlap, the series' mean removed, segment length
//!   [`PSD_SEGMENT_LEN`] = 16384 samples (22.1 s, resolution 0.045 Hz, so the paper's 0.1 Hz
//!   lies above the first bins the fit may use) or, for runs too short to hold
//!   [`MIN_WELCH_SEGMENTS`] segments of it, the largest power of two that does
//!   ([`psd_options`]); raw bins merged into [`LOG_BINS_PER_DECADE`] logarithmic bins.
//! * Fit: one Lorentzian `L(f) = (D/2pi)/(1 + (2 pi f tau)^2)`
//!   ([`crate::util::spectra::fit_lorentzian`]) over `FIT_F_MIN = 0.1 Hz` (the paper's) to
//!   [`FIT_F_MAX`] = 40 Hz, the highest frequency at which the interval mean's `sinc^2` loss stays
//!   below [`BOXCAR_TOLERANCE`] = 1 % (40.8 Hz at 1.35 ms), i.e. 0.11 of Nyquist, where the
//!   aliasing of a sampled Lorentzian is negligible too, so the continuous model
//!   ([`LorentzModel::Continuous`]) is used and no correction is applied; multiples of
//!   [`MASK_FREQ`] = 50 Hz are masked (+- 5 Hz: the driving's harmonics and its period-doubling
//!   subharmonics, all outside this band). `D = 2 pi L(0)` is the paper's diffusivity of the
//!   fast component (`lim <dx^2>/t`). When the fit does not determine `tau` and its `tau` puts
//!   the knee above 40 Hz, `D` is 2 pi times the plateau level ([`estimate_d`]).
//!
//! # Points and estimators
//!
//! A [`SizePoint`] combines the realizations of one `N` and `Gamma`:
//!
//! * **Drift magnitude.** The sign of a random packing's drift is set by the realization, and
//!   the x-reflected packing is as probable as the packing, so the ensemble mean of the signed
//!   `<V_x^CM>` is zero whatever `N` and says nothing about the size effect. The paper's picture
//!   ("many disordered granular patches each pushing the whole system in a different direction")
//!   makes `<V_x^CM>` a mean of `~N` independent pushes, whose spread over realizations scales
//!   as `N^-1/2`. The estimator is therefore the spread itself, the noise-corrected root mean
//!   square over realizations `A = sqrt(mean_i V_i^2 - mean_i se_i^2)` (`se_i` the run's block
//!   error: `E V_i^2 = s^2 + se_i^2`, so `A^2` is unbiased for the ensemble variance `s^2`).
//!   `<|V|>` has the same exponent when the distribution keeps its shape (Gaussian by the
//!   central limit: `<|V|> = sqrt(2/pi) s`), but it is biased upward by the measurement noise
//!   (its floor is `sqrt(2/pi) se`), which flattens the exponent exactly where the drift is
//!   smallest; it is reported beside `A` (with its own exponent) and not used by the checks.
//!   Error of `ln A`: for Gaussian `V_i ~ N(0, s^2 + se_i^2)`,
//!   `Var(mean V_i^2) = (2/n^2) sum_i (s^2 + se_i^2)^2`, so
//!   `sigma(ln A) = sqrt(2 sum_i (A^2 + se_i^2)^2) / (2 n A^2)` (`1/sqrt(2n)` without noise).
//!   A point with `A^2 <= 0` (no drift resolved) is left out of the fits and listed.
//! * **`D`.** Mean over realizations of the runs' fitted `D` (the paper's "average values of the
//!   plateau"); standard error `max(std/sqrt(n), sqrt(sum d_err_i^2)/n)` as for the drift
//!   ([`super::run::Point`]). The fit of the realization-averaged spectrum is reported beside it.
//! * **`D/<V>^2 = D / A^2`**, s: the time after which the drift shows, `sigma(ln) =
//!   sqrt(sigma(ln D)^2 + 4 sigma(ln A)^2)`.
//!
//! Exponents: weighted least squares of `ln y` on `ln N` with weights `1/sigma(ln y)^2`
//! ([`fit_power_law`]); if `chi^2/dof > 1` the slope's variance is multiplied by it and the
//! interval uses Student's t with `dof = points - 2`, otherwise the normal quantile (the
//! per-point errors are then taken as known); [`CONFIDENCE`] = 95 %.
//!
//! # Ordered packings
//!
//! [`crate::model::modules`] builds rows of `N` modules with `c = 1/N, 0.5, 1` and stacks with a
//! defect-free top module from any module reading; [`ordered_scene`] turns one into a scene from
//! a hexagonal base scene. The checks [`ordered_decreasing`] and [`ordered_levels_off`] take
//! the drifts against `N`. [`claim_scaling`] runs them on the module of [`ORDERED_LAYOUT`] under
//! the configured reading ([`reading_families`], through [`super::layouts::candidate_scene`]) at
//! [`ORDERED_GAMMA`] and decides on the intact parts of the windows ([`ordered_points`]).
//!
//! The stacks of more than one module (runs `ord_z_*`, [`ordered_probes`]) also count the
//! bottom plate's sliding states over their measured window every
//! [`STACK_SLIDING_EVERY_STEPS`] steps ([`crate::observe::sliding::SlidingCounter`], streamed:
//! no record kept); the other runs do not, and their keys are those of the runs without it.
//! A stack's sliding fraction is the mean over its seeds of the runs' `F_c` fraction
//! (sliding samples over samples in contact, [`crate::observe::sliding::Definition::FcSummed`]),
//! and [`stack_sliding`] decides the paper's "for packings higher than N = 5 the sliding
//! condition is never satisfied" on these per-`N` fractions ([`stack_fractions`]).

use super::run::{RunResult, Timing};
use crate::model::lattice::Site;
use crate::model::modules::ModulePacking;
use crate::scene::{ParticlesSpec, Scene};
use crate::util::blocks::merged_block_se;
use crate::util::fit::{fit_power_law, PowerLaw};
use crate::util::psd_fit::{band_bins, mean_spectrum, plateau_fit};
use crate::util::spectra::{
    fit_lorentzian, lorentzian, FitOptions, LorentzFit, LorentzModel, MeanRemoval, PsdOptions,
    Spectrum, Window, DEFAULT_MASK_HALF_WIDTH, DEFAULT_MAX_ITER,
};
use crate::util::stats;
use crate::verdict::{Check, Verdict};
use serde::{Deserialize, Serialize};
use serde_json::json;
use statrs::distribution::{ContinuousCDF, Normal};

mod claim;
mod cost;
mod points;
mod report;
mod rows_stacks;
mod scenes;
mod spectra;
mod wide_band;

pub use self::claim::*;
pub use self::cost::*;
pub use self::points::*;
pub use self::report::*;
pub use self::rows_stacks::*;
pub use self::scenes::*;
pub use self::spectra::*;
pub use self::wide_band::*;

// ---------------------------------------------------------------- the sweep

/// The base scene of the random packings (one module).
pub const BASE_SCENE: &str = "quasi2d_random";
/// Grains of one random module (the base scene's).
pub const MODULE_GRAINS: usize = 60;
/// The paper's `Gamma` values for the size effects.
pub const GAMMAS: [f64; 3] = [0.7, 1.5, 3.0];
/// Module counts of the full sweep: up to the paper's 24 (supplement, Fig. "SystemSize" b).
pub const FULL_MODULES: [usize; 6] = [1, 2, 4, 8, 16, 24];
/// Module counts of the quick default.
pub const DEFAULT_MODULES: [usize; 3] = [1, 2, 4];
/// Realizations (pour seeds) per point at full size: the paper's ten.
pub const FULL_SEEDS: usize = 10;
/// Realizations per point of the quick default.
pub const DEFAULT_SEEDS: usize = 3;
/// Measured time per run at full size, s (the "at least 100 s").
pub const FULL_MEASURE: f64 = 100.0;
/// Measured time per run of the quick default, s.
pub const DEFAULT_MEASURE: f64 = 20.0;
/// Vibrated time discarded before measuring, s (as `claim_fluidization`).
pub const TRANSIENT: f64 = 1.0;
/// Block length of the drift's block errors, s.
pub const BLOCK: f64 = 2.0;

/// Welch segment length at full size, samples (22.1 s at 1.35 ms).
pub const PSD_SEGMENT_LEN: usize = 16384;
/// Fewest Welch segments (50 % overlap) a run's spectrum averages; shorter runs use a shorter
/// power-of-two segment ([`psd_options`]).
pub const MIN_WELCH_SEGMENTS: usize = 4;
/// Logarithmic bins per decade of the stored spectra.
pub const LOG_BINS_PER_DECADE: f64 = 40.0;
/// Lower edge of the fit band, Hz (the paper's "f >~ 0.1 Hz").
pub const FIT_F_MIN: f64 = 0.1;
/// Largest loss `1 - sinc^2(pi f Delta)` of the interval means accepted in the fit band.
pub const BOXCAR_TOLERANCE: f64 = 0.01;
/// Upper edge of the fit band, Hz: below the [`BOXCAR_TOLERANCE`] limit (40.8 Hz at 1.35 ms).
pub const FIT_F_MAX: f64 = 40.0;

/// Fundamental of the masked frequencies, Hz: half the driving frequency, so that the mask
/// covers the driving's harmonics (100, 200, ... Hz) and the period-doubling subharmonics
/// (50, 150, ... Hz) that the quick default's spectra show at `Gamma = 1.5`; all lie above
/// [`FIT_F_MAX`], so the mask guards only a wider band.
pub const MASK_FREQ: f64 = 50.0;

/// Confidence level of the exponents' intervals.
pub const CONFIDENCE: f64 = 0.95;
/// The paper's exponent of the drift against `N` (random packings).
pub const DRIFT_EXPONENT: f64 = -0.5;
/// The paper's exponent of `D` against `N` at `Gamma > D_GAMMA_MIN`.
pub const D_EXPONENT: f64 = -1.0;
/// `D ~ 1/N` and `D/<V>^2` flat are claimed for `Gamma > D_GAMMA_MIN`.
pub const D_GAMMA_MIN: f64 = 1.0;
/// "Flat": the interval of the exponent of `D/<V>^2` must contain 0 and be at most this wide
/// on each side, so that it excludes the exponents `-1` (`D ~ 1/N`, drift constant) and `+1`
/// (`D` constant, drift `~ N^-1/2`) of the alternatives.
pub const FLAT_MAX_HALF_WIDTH: f64 = 0.5;
/// Fewest points (values of `N`) an exponent is fitted on.
pub const MIN_FIT_POINTS: usize = 3;
/// Fewest runs with a converged fit for a point's `D`.
pub const MIN_D_RUNS: usize = 2;

/// Family label of the random packings of `n` modules: `random_n<n>`.
pub fn label(n: usize) -> String {
    format!("random_n{n}")
}

/// `N` of a family label made by [`label`].
pub fn modules_of(label: &str) -> Option<usize> {
    label.strip_prefix("random_n")?.parse().ok()
}

/// Directory, inside the scenes directory, of the generated scenes of `N > 1` modules. They
/// live apart from the hand-written scenes because they are derived data (checked against
/// [`random_modules`] by `tests/scaling.rs`), and so that the one-deck-per-scene rule of
/// `reference/` (`tests/reference_decks.rs`) does not ask for five LAMMPS decks of the same
/// physics as `quasi2d_random`'s, up to 1440 grains each.
pub const SCENE_SUBDIR: &str = "scaling";

/// Scene of `n` modules, relative to the scenes directory and without `.toml`: the base scene
/// for `n = 1`, else `scaling/quasi2d_random_n<n>`.
pub fn scene_name(n: usize) -> String {
    if n == 1 {
        BASE_SCENE.to_string()
    } else {
        format!("{SCENE_SUBDIR}/{BASE_SCENE}_n{n}")
    }
}

/// The sizes of the sweep (the module grid is separate: [`DEFAULT_MODULES`],
/// [`FULL_MODULES`]). Default: the three `Gamma`, [`DEFAULT_SEEDS`] pour seeds,
/// [`DEFAULT_MEASURE`] s; full: [`FULL_SEEDS`] seeds, [`FULL_MEASURE`] s.
pub fn sizes() -> super::harness::Sizes {
    let timing = Timing {
        transient: TRANSIENT,
        measure: DEFAULT_MEASURE,
        block: BLOCK,
        sample: super::run::SAMPLE_SECONDS,
    };
    super::harness::Sizes {
        gammas: GAMMAS.to_vec(),
        seeds: DEFAULT_SEEDS,
        timing,
        full_gammas: GAMMAS.to_vec(),
        full_seeds: FULL_SEEDS,
        full_timing: Timing {
            measure: FULL_MEASURE,
            ..timing
        },
    }
}

/// The Welch options of a run measuring `measure` s sampled every `sample` s: segment
/// [`PSD_SEGMENT_LEN`], or the largest power of two (at least 64) such that
/// [`MIN_WELCH_SEGMENTS`] half-overlapping segments fit, whichever is smaller; Hann, 50 %
/// overlap, global mean removed, [`LOG_BINS_PER_DECADE`] log bins.
pub fn psd_options(measure: f64, sample: f64) -> PsdOptions {
    let n = (measure / sample).floor().max(0.0) as usize;
    let fit = 2 * n / (MIN_WELCH_SEGMENTS + 1);
    let mut len = 64;
    while len * 2 <= fit && len * 2 <= PSD_SEGMENT_LEN {
        len *= 2;
    }
    PsdOptions {
        segment_len: len.min(PSD_SEGMENT_LEN),
        overlap: 0.5,
        window: Window::Hann,
        mean_removal: MeanRemoval::Global,
        log_bins_per_decade: Some(LOG_BINS_PER_DECADE),
    }
}

/// The fit options of every run's spectrum (module doc).
pub fn fit_options() -> FitOptions {
    FitOptions {
        f_min: FIT_F_MIN,
        f_max: Some(FIT_F_MAX),
        drive_freq: Some(MASK_FREQ),
        mask_half_width: DEFAULT_MASK_HALF_WIDTH,
        model: LorentzModel::Continuous,
        max_iter: DEFAULT_MAX_ITER,
        allow_unconverged: false,
    }
}
