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
//! * Sampling `Delta` = [`super::ordered::SAMPLE_SECONDS`] = 1.35 ms (100 steps, Nyquist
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
use crate::util::spectra::{
    fit_lorentzian, lorentzian, FitOptions, LorentzFit, LorentzModel, MeanRemoval, PsdOptions,
    Spectrum, Window, DEFAULT_MASK_HALF_WIDTH, DEFAULT_MAX_ITER,
};
use crate::util::stats;
use crate::verdict::{Check, Verdict};
use serde::{Deserialize, Serialize};
use serde_json::json;
use statrs::distribution::{ContinuousCDF, Normal, StudentsT};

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
/// Measured time per run at full size, s (the issue's "at least 100 s").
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
        sample: super::ordered::SAMPLE_SECONDS,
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

// ---------------------------------------------------------------- scenes

/// The random packing of `n` modules from the one-module `base` (poured, x periodic, no wall
/// across x): every species count times `n`, the x extent of the domain times `n` (from
/// `domain.lo`), name `<base>_n<n>` and a description saying so; everything else unchanged.
/// `n = 1` returns `base` unchanged. The poured builder then inserts and settles `60 n`
/// grains in the `n x 32 mm` period.
pub fn random_modules(base: &Scene, n: usize) -> Result<Scene, String> {
    if n == 0 {
        return Err("random_modules: N = 0, need at least one module".into());
    }
    if n == 1 {
        return Ok(base.clone());
    }
    let mut s = base.clone();
    let ParticlesSpec::Poured(pour) = &mut s.particles else {
        return Err("random_modules: the base scene must use the poured builder".into());
    };
    let base_grains: usize = pour.species.iter().map(|sp| sp.count).sum();
    for sp in pour.species.iter_mut() {
        sp.count *= n;
    }
    if !s.domain.periodic[0] {
        return Err("random_modules: the base scene must be periodic along x".into());
    }
    if let Some(w) = s
        .walls
        .iter()
        .find(|w| crate::scene::parse_normal(&w.normal).is_some_and(|(a, _)| a == 0))
    {
        return Err(format!(
            "random_modules: wall `{}` faces along x; the base scene must have none",
            w.name
        ));
    }
    let l = s.domain.hi[0] - s.domain.lo[0];
    s.domain.hi[0] = s.domain.lo[0] + n as f64 * l;
    let base_name = base.name.clone().unwrap_or_else(|| BASE_SCENE.to_string());
    s.name = Some(format!("{base_name}_n{n}"));
    let grains = base_grains * n;
    s.description = Some(format!(
        "{n} modules of {base_name} side by side: {grains} grains (every species count x {n}), x period {} mm (x {n}); otherwise {base_name} unchanged. Generated by study::claims::scaling::random_modules.",
        crate::scene::num(n as f64 * l * 1e3)
    ));
    Ok(s)
}

/// The committed text of the scene of `n` modules: a comment header and the scene's canonical
/// TOML ([`Scene::to_toml`]), which parses back to [`random_modules`]`(base, n)`.
pub fn module_scene_text(base: &Scene, n: usize) -> Result<String, String> {
    let s = random_modules(base, n)?;
    let toml = s.to_toml().map_err(|e| e.to_string())?;
    Ok(format!(
        "# {} -- generated by `claim_scaling --write-scenes` from {BASE_SCENE}.toml\n\
         # (study::claims::scaling::random_modules); do not edit: regenerate.\n\
         # {}\n\n{}",
        s.name.clone().unwrap_or_default(),
        s.description.clone().unwrap_or_default(),
        toml
    ))
}

/// The scene of an ordered [`ModulePacking`] from a hexagonal `base` scene of one module: the
/// packing's rows, columns and vacancies (explicit, no named layout, no `reflect_z`), the x
/// extent `2 R columns`, and for a stack the top plate and the domain's top raised by the
/// stack's extra height (the headroom above the packing is the base's). Errors when the base
/// is not hexagonal or its lattice is not the module's.
pub fn ordered_scene(
    base: &Scene,
    packing: &ModulePacking,
    module_rows: usize,
    module_columns: usize,
    name: &str,
) -> Result<Scene, String> {
    let mut s = base.clone();
    let ParticlesSpec::Hexagonal(crate::scene::HexagonalSpec {
        radius,
        rows,
        columns,
        layout,
        vacancies,
        reflect_z,
        ..
    }) = &mut s.particles
    else {
        return Err("ordered_scene: the base scene must use the hexagonal builder".into());
    };
    if *rows != module_rows || *columns != module_columns {
        return Err(format!(
            "ordered_scene: the base lattice is {} x {}, the module {module_rows} x {module_columns}",
            rows, columns
        ));
    }
    let r = *radius;
    let extra = (packing.rows - module_rows) as f64 * 3f64.sqrt() * r;
    *rows = packing.rows;
    *columns = packing.columns;
    *layout = None;
    *reflect_z = false;
    *vacancies = Some(
        packing
            .vacancies
            .iter()
            .map(|s: &Site| [s.row, s.col])
            .collect(),
    );
    s.domain.hi[0] = s.domain.lo[0] + 2.0 * r * packing.columns as f64;
    if extra > 0.0 {
        s.domain.hi[2] += extra;
        for w in &mut s.walls {
            if w.normal == "-z" {
                w.position += extra;
            }
        }
    }
    s.name = Some(name.to_string());
    s.description = Some(format!(
        "{} modules ({}), {} grains, c = {:.3}; generated by study::claims::scaling::ordered_scene",
        packing.modules(),
        if packing.stacked {
            "stacked along z, top module defect-free"
        } else {
            "side by side along x"
        },
        packing.grains(),
        packing.concentration()
    ));
    Ok(s)
}

// ---------------------------------------------------------------- per run

/// How a run's `D` was obtained ([`estimate_d`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DMethod {
    /// The single Lorentzian, `tau` determined by the band.
    Lorentzian,
    /// The band is the plateau (knee above it): `D = 2 pi` times its level ([`plateau_fit`]).
    Plateau,
}

/// The level `L` of a flat spectrum over bins `bins` of `spec`, fitted like
/// [`crate::util::spectra::fit_lorentzian`] fits its two parameters: data
/// `y_i = ln S_i + v_i/2 + v_i^2/12` (log-bias corrected), variance `var_i = v_i + v_i^2/2 +
/// v_i^3/6`, weights `1/var_i`; `ln L` the weighted mean; its variance the sandwich
/// `sum_ij w_i w_j C_ij / (sum w)^2` with the bins' correlations `C_ij`
/// ([`Spectrum::rel_cov`]), multiplied by `chi^2/dof` when that exceeds 1. It is the `tau -> 0`
/// limit of the Lorentzian. Returns `(D = 2 pi L, its error, chi^2/dof)`; `None` with fewer
/// than [`crate::util::spectra::MIN_FIT_BINS`] bins or a non-positive bin.
pub fn plateau_fit(spec: &Spectrum, bins: &[usize]) -> Option<(f64, f64, f64)> {
    if bins.len() < crate::util::spectra::MIN_FIT_BINS
        || bins
            .iter()
            .any(|&i| !(spec.psd[i] > 0.0 && spec.rel_var[i] > 0.0))
    {
        return None;
    }
    let y: Vec<f64> = bins
        .iter()
        .map(|&i| {
            let v = spec.rel_var[i];
            spec.psd[i].ln() + v / 2.0 + v * v / 12.0
        })
        .collect();
    let w: Vec<f64> = bins
        .iter()
        .map(|&i| {
            let v = spec.rel_var[i];
            1.0 / (v + v * v / 2.0 + v * v * v / 6.0)
        })
        .collect();
    let sw: f64 = w.iter().sum();
    let mu = w.iter().zip(&y).map(|(a, b)| a * b).sum::<f64>() / sw;
    let mut var = 0.0;
    for (a, &i) in bins.iter().enumerate() {
        var += w[a]; // w_a^2 C_aa with C_aa = var_a = 1/w_a
        for (c, &j) in bins.iter().enumerate().skip(a + 1) {
            var += 2.0 * w[a] * w[c] * spec.rel_cov(i, j);
        }
    }
    var /= sw * sw;
    let chi2: f64 = w.iter().zip(&y).map(|(a, b)| a * (b - mu).powi(2)).sum();
    let chi2_dof = chi2 / (bins.len() - 1) as f64;
    if chi2_dof > 1.0 {
        var *= chi2_dof;
    }
    let d = 2.0 * std::f64::consts::PI * mu.exp();
    Some((d, d * var.sqrt(), chi2_dof))
}

/// The bins [`crate::util::spectra::fit_lorentzian`] fits with `opts`: frequency in
/// `[f_min, f_max]`, raw bins above [`crate::util::spectra::LOWEST_FIT_RAW_BIN`], and no raw
/// frequency within `mask_half_width` of a driving harmonic.
pub fn band_bins(spec: &Spectrum, opts: &FitOptions) -> Vec<usize> {
    let f_max = opts.f_max.unwrap_or(f64::INFINITY);
    (0..spec.len())
        .filter(|&i| {
            let f = spec.freq[i];
            if f < opts.f_min
                || f > f_max
                || spec.k_first[i] <= crate::util::spectra::LOWEST_FIT_RAW_BIN
            {
                return false;
            }
            match opts.drive_freq {
                Some(fd) => {
                    let (lo, hi) = spec.freq_range(i);
                    let h_lo = ((lo - opts.mask_half_width) / fd).ceil().max(1.0);
                    h_lo * fd - opts.mask_half_width > hi
                }
                None => true,
            }
        })
        .collect()
}

/// `tau` below which the knee `1/(2 pi tau)` lies above the fit band: the band then sees the
/// plateau only.
pub fn plateau_tau() -> f64 {
    1.0 / (2.0 * std::f64::consts::PI * FIT_F_MAX)
}

/// The rule for a run's `D` (fixed before the full runs; added after the quick default showed
/// bands without a knee at `Gamma = 0.7`, where `tau ~ 2 ms` puts the knee near 80 Hz):
///
/// 1. the single-Lorentzian fit ([`fit_options`]) converged and determined `tau`
///    (`tau_constrained`): `D = 2 pi L(0)` of the fit ([`DMethod::Lorentzian`]);
/// 2. otherwise, if the fit's `tau` (its last iterate when it did not converge) is below
///    [`plateau_tau`] -- the knee lies above the band, which is then the plateau, and `tau` has
///    no gradient (the normal matrix is singular) -- `D = 2 pi` times the plateau level over the
///    same bins ([`plateau_fit`], [`DMethod::Plateau`]);
/// 3. otherwise (the band shows only the `1/f^2` side, or the fit failed for another reason) the
///    run has no `D`.
pub fn estimate_d(spec: &Spectrum) -> RunD {
    let opts = fit_options();
    let (lorentz, tau, error) = match fit_lorentzian(spec, &opts) {
        Ok(f) => {
            let t = f.tau;
            (Some(f), t, None)
        }
        Err(e) => {
            let t = match &e {
                crate::util::spectra::SpectraError::NoConvergence { tau, .. } => *tau,
                _ => f64::NAN,
            };
            (None, t, Some(e.to_string()))
        }
    };
    if let Some(f) = lorentz.as_ref().filter(|f| f.tau_constrained) {
        return RunD {
            method: Some(DMethod::Lorentzian),
            d: f.d,
            d_err: f.d_err,
            tau: f.tau,
            chi2_per_dof: f.chi2_per_dof,
            n_bins: f.n_bins,
            lorentz_error: None,
            lorentz,
        };
    }
    let bins = band_bins(spec, &opts);
    if tau < plateau_tau() {
        if let Some((d, d_err, c)) = plateau_fit(spec, &bins) {
            return RunD {
                method: Some(DMethod::Plateau),
                d,
                d_err,
                tau: f64::NAN,
                chi2_per_dof: c,
                n_bins: bins.len(),
                lorentz_error: error,
                lorentz,
            };
        }
    }
    RunD {
        method: None,
        d: f64::NAN,
        d_err: f64::NAN,
        tau,
        chi2_per_dof: f64::NAN,
        n_bins: bins.len(),
        lorentz_error: error.or_else(|| {
            Some(format!(
                "tau = {tau:e} s not constrained by the band and above {:e} s (no plateau)",
                plateau_tau()
            ))
        }),
        lorentz,
    }
}

/// A run's `D` by the rule of [`estimate_d`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunD {
    /// How `D` was obtained; `None`: no `D` for this run.
    pub method: Option<DMethod>,
    /// `D`, m^2/s, and its error (`NaN` without a method).
    pub d: f64,
    pub d_err: f64,
    /// `tau` of the Lorentzian, s (`NaN` for the plateau).
    pub tau: f64,
    /// `chi^2/dof` of the fit used.
    pub chi2_per_dof: f64,
    /// Bins of the band.
    pub n_bins: usize,
    /// The Lorentzian fit when it returned one.
    pub lorentz: Option<LorentzFit>,
    /// Why the Lorentzian fit failed or was not used.
    pub lorentz_error: Option<String>,
}

/// The `D` of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunFit {
    pub label: String,
    pub modules: usize,
    pub gamma: f64,
    pub seed: u64,
    pub d: RunD,
}

impl RunFit {
    /// `(D, d_err, tau)` when the run has a `D`.
    pub fn value(&self) -> Option<(f64, f64, f64)> {
        self.d.method.map(|_| (self.d.d, self.d.d_err, self.d.tau))
    }
}

/// [`estimate_d`] of every run's stored spectrum (runs without a spectrum or with an unknown
/// label are skipped).
pub fn run_fits(results: &[RunResult]) -> Vec<RunFit> {
    results
        .iter()
        .filter_map(|r| {
            let spec = r.spectrum.as_ref()?;
            let modules = modules_of(&r.label)?;
            Some(RunFit {
                label: r.label.clone(),
                modules,
                gamma: r.gamma,
                seed: r.seed,
                d: estimate_d(spec),
            })
        })
        .collect()
}

/// The mean of spectra of equal binning (bin by bin; relative variances divided by their
/// number, as for independent estimates of one spectrum). `None` when empty or when the
/// binnings differ.
pub fn mean_spectrum(specs: &[&Spectrum]) -> Option<Spectrum> {
    let first = *specs.first()?;
    if specs
        .iter()
        .any(|s| s.k_first != first.k_first || s.count != first.count || s.dt != first.dt)
    {
        return None;
    }
    let n = specs.len() as f64;
    let mut m = first.clone();
    for (i, p) in m.psd.iter_mut().enumerate() {
        *p = specs.iter().map(|s| s.psd[i]).sum::<f64>() / n;
    }
    m.rel_var.iter_mut().for_each(|v| *v /= n);
    m.lag_cov.iter_mut().for_each(|v| *v /= n);
    m.n_segments = specs.iter().map(|s| s.n_segments).sum();
    Some(m)
}

// ---------------------------------------------------------------- points

/// The realizations of one `N` and `Gamma` combined (module doc).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SizePoint {
    /// Modules `N`.
    pub modules: usize,
    pub gamma: f64,
    /// Realizations.
    pub runs: usize,
    /// Grains per packing.
    pub grains: usize,
    /// Mean over realizations of the signed `<V_x^CM>`, m/s, and its standard error.
    pub drift_mean: f64,
    pub drift_mean_se: f64,
    /// `<|V|>`: mean over realizations of `|<V_x^CM>|`, m/s, and its standard deviation.
    pub drift_abs_mean: f64,
    pub drift_abs_sd: f64,
    /// `mean_i V_i^2`, m^2/s^2.
    pub drift_ms: f64,
    /// `mean_i se_i^2`, the runs' block-error contribution to `drift_ms`, m^2/s^2.
    pub noise_ms: f64,
    /// `A = sqrt(drift_ms - noise_ms)`, m/s (`NaN` when not positive).
    pub drift_rms: f64,
    /// `sigma(ln A)` (module doc).
    pub drift_rms_ln_se: f64,
    /// Mean and standard deviation over realizations of `sigma^2(V_x^CM)`, m^2/s^2.
    pub var_mean: f64,
    pub var_sd: f64,
    /// Runs with a `D` ([`estimate_d`]).
    pub d_runs: usize,
    /// Mean over those runs of `D`, m^2/s, its standard deviation and standard error.
    pub d_mean: f64,
    pub d_sd: f64,
    pub d_se: f64,
    /// Mean of the runs' `tau`, s (over the Lorentzian ones).
    pub tau_mean: f64,
    /// Runs whose `D` is the plateau's ([`DMethod::Plateau`]).
    pub d_plateau_runs: usize,
    /// `D` of the fit of the realization-averaged spectrum, m^2/s, and its error (cross-check).
    pub d_of_mean_spectrum: f64,
    pub d_of_mean_spectrum_err: f64,
    /// `D / A^2`, s, and `sigma(ln)` of it.
    pub ratio: f64,
    pub ratio_ln_se: f64,
    /// Per run, in seed order: seed, `<V_x^CM>`, block error, `D` (`NaN` without a fit).
    pub run_seeds: Vec<u64>,
    pub run_drift: Vec<f64>,
    pub run_drift_se: Vec<f64>,
    pub run_d: Vec<f64>,
}

impl SizePoint {
    /// `sigma(ln D)` of the point's `D`.
    pub fn d_ln_se(&self) -> f64 {
        self.d_se / self.d_mean
    }

    /// A synthetic point (tests and what-if analyses): drift spread `drift_rms` with
    /// `sigma(ln A) = drift_ln_se`, `D = d` with `sigma(ln D) = d_ln_se`, ten runs; the ratio
    /// and its error follow from them as in [`size_point`], the other fields are `NaN` or empty.
    pub fn synthetic(
        modules: usize,
        gamma: f64,
        drift_rms: f64,
        drift_ln_se: f64,
        d: f64,
        d_ln_se: f64,
    ) -> SizePoint {
        let nan = f64::NAN;
        SizePoint {
            modules,
            gamma,
            runs: 10,
            grains: modules * MODULE_GRAINS,
            drift_mean: nan,
            drift_mean_se: nan,
            drift_abs_mean: nan,
            drift_abs_sd: nan,
            drift_ms: drift_rms * drift_rms,
            noise_ms: 0.0,
            drift_rms,
            drift_rms_ln_se: drift_ln_se,
            var_mean: nan,
            var_sd: nan,
            d_runs: 10,
            d_mean: d,
            d_sd: nan,
            d_se: d * d_ln_se,
            tau_mean: nan,
            d_plateau_runs: 0,
            d_of_mean_spectrum: nan,
            d_of_mean_spectrum_err: nan,
            ratio: d / (drift_rms * drift_rms),
            ratio_ln_se: (d_ln_se * d_ln_se + 4.0 * drift_ln_se * drift_ln_se).sqrt(),
            run_seeds: Vec::new(),
            run_drift: Vec::new(),
            run_drift_se: Vec::new(),
            run_d: Vec::new(),
        }
    }
}

/// `A^2`, `sigma(ln A)` of drifts `v` with block errors `se` (module doc); `(NaN, NaN)` when
/// empty or when `A^2 <= 0`.
pub fn drift_spread(v: &[f64], se: &[f64]) -> (f64, f64) {
    let n = v.len();
    if n == 0 || se.len() != n {
        return (f64::NAN, f64::NAN);
    }
    let ms = v.iter().map(|x| x * x).sum::<f64>() / n as f64;
    let noise = se.iter().map(|x| x * x).sum::<f64>() / n as f64;
    let a2 = ms - noise;
    if !(a2 > 0.0) {
        return (f64::NAN, f64::NAN);
    }
    let s: f64 = se.iter().map(|e| (a2 + e * e).powi(2)).sum();
    (a2, (2.0 * s).sqrt() / (2.0 * n as f64 * a2))
}

/// Combine the runs of one family (`random_n<N>`) and `Gamma` with their fits.
pub fn size_point(runs: &[&RunResult], fits: &[&RunFit]) -> SizePoint {
    let mut runs = runs.to_vec();
    runs.sort_by_key(|r| r.seed);
    let n = runs.len();
    let v: Vec<f64> = runs.iter().map(|r| r.vx_mean).collect();
    let se: Vec<f64> = runs.iter().map(|r| r.vx_se).collect();
    let abs: Vec<f64> = v.iter().map(|x| x.abs()).collect();
    let vars: Vec<f64> = runs.iter().map(|r| r.vx_var).collect();
    let (a2, a_ln_se) = drift_spread(&v, &se);
    let fit_of = |seed: u64| fits.iter().find(|f| f.seed == seed).and_then(|f| f.value());
    let run_d: Vec<f64> = runs
        .iter()
        .map(|r| fit_of(r.seed).map_or(f64::NAN, |f| f.0))
        .collect();
    let ok: Vec<(f64, f64, f64)> = runs.iter().filter_map(|r| fit_of(r.seed)).collect();
    let ds: Vec<f64> = ok.iter().map(|f| f.0).collect();
    let d_runs = ds.len();
    let (d_mean, d_sd, d_se) = if d_runs >= MIN_D_RUNS {
        let spread = stats::std_error(&ds);
        let pooled = ok.iter().map(|f| f.1 * f.1).sum::<f64>().sqrt() / d_runs as f64;
        (stats::mean(&ds), stats::std_dev(&ds), spread.max(pooled))
    } else {
        (f64::NAN, f64::NAN, f64::NAN)
    };
    let specs: Vec<&Spectrum> = runs.iter().filter_map(|r| r.spectrum.as_ref()).collect();
    let mean_fit = mean_spectrum(&specs)
        .map(|m| estimate_d(&m))
        .filter(|f| f.method.is_some());
    let ratio = d_mean / a2;
    let ratio_ln_se = ((d_se / d_mean).powi(2) + 4.0 * a_ln_se * a_ln_se).sqrt();
    SizePoint {
        modules: runs.first().and_then(|r| modules_of(&r.label)).unwrap_or(0),
        gamma: runs.first().map_or(f64::NAN, |r| r.gamma),
        runs: n,
        grains: runs.first().map_or(0, |r| r.grains),
        drift_mean: stats::mean(&v),
        drift_mean_se: if n > 1 {
            stats::std_error(&v)
        } else {
            f64::NAN
        },
        drift_abs_mean: stats::mean(&abs),
        drift_abs_sd: if n > 1 {
            stats::std_dev(&abs)
        } else {
            f64::NAN
        },
        drift_ms: v.iter().map(|x| x * x).sum::<f64>() / n.max(1) as f64,
        noise_ms: se.iter().map(|x| x * x).sum::<f64>() / n.max(1) as f64,
        drift_rms: a2.sqrt(),
        drift_rms_ln_se: a_ln_se,
        var_mean: stats::mean(&vars),
        var_sd: if n > 1 {
            stats::std_dev(&vars)
        } else {
            f64::NAN
        },
        d_runs,
        d_mean,
        d_sd,
        d_se,
        tau_mean: {
            let t: Vec<f64> = ok.iter().map(|f| f.2).filter(|t| t.is_finite()).collect();
            if t.is_empty() {
                f64::NAN
            } else {
                stats::mean(&t)
            }
        },
        d_plateau_runs: fits
            .iter()
            .filter(|f| f.d.method == Some(DMethod::Plateau))
            .count(),
        d_of_mean_spectrum: mean_fit.as_ref().map_or(f64::NAN, |f| f.d),
        d_of_mean_spectrum_err: mean_fit.as_ref().map_or(f64::NAN, |f| f.d_err),
        ratio,
        ratio_ln_se,
        run_seeds: runs.iter().map(|r| r.seed).collect(),
        run_drift: v,
        run_drift_se: se,
        run_d,
    }
}

/// Group the runs of the random families by `(N, Gamma)` and combine them, sorted by
/// `Gamma` then `N`.
pub fn size_points(results: &[RunResult], fits: &[RunFit]) -> Vec<SizePoint> {
    let mut keys: Vec<(usize, f64)> = results
        .iter()
        .filter_map(|r| modules_of(&r.label).map(|n| (n, r.gamma)))
        .collect();
    keys.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    keys.dedup();
    keys.iter()
        .map(|&(n, g)| {
            let runs: Vec<&RunResult> = results
                .iter()
                .filter(|r| modules_of(&r.label) == Some(n) && r.gamma == g)
                .collect();
            let f: Vec<&RunFit> = fits
                .iter()
                .filter(|f| f.modules == n && f.gamma == g)
                .collect();
            size_point(&runs, &f)
        })
        .collect()
}

// ---------------------------------------------------------------- power laws

/// A fitted power law `y = a N^b` (module doc for the method).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PowerLaw {
    /// Exponent `b`.
    pub exponent: f64,
    /// Its standard error (after the `chi^2` scaling when applied).
    pub exponent_se: f64,
    /// The [`CONFIDENCE`] interval of `b`.
    pub ci_lo: f64,
    pub ci_hi: f64,
    /// Prefactor `a` (`y` at `N = 1`).
    pub prefactor: f64,
    /// `chi^2` of the weighted fit and its degrees of freedom (`points - 2`).
    pub chi2: f64,
    pub dof: usize,
    /// Whether the variance was scaled by `chi^2/dof` (and Student's t used).
    pub scaled: bool,
    /// The quantile used for the interval.
    pub quantile: f64,
    /// Points fitted.
    pub points: usize,
}

impl PowerLaw {
    /// Whether `b0` lies in the interval.
    pub fn contains(&self, b0: f64) -> bool {
        self.ci_lo <= b0 && b0 <= self.ci_hi
    }

    /// Half-width of the interval.
    pub fn half_width(&self) -> f64 {
        0.5 * (self.ci_hi - self.ci_lo)
    }
}

/// Weighted least squares of `ln y` on `ln n` with `sigma(ln y) = ln_se`, points with a
/// non-finite or non-positive `y` or `ln_se` left out; `None` with fewer than
/// [`MIN_FIT_POINTS`] points or a single `n`. Interval at `confidence` (module doc).
pub fn fit_power_law(n: &[f64], y: &[f64], ln_se: &[f64], confidence: f64) -> Option<PowerLaw> {
    let pts: Vec<(f64, f64, f64)> = n
        .iter()
        .zip(y)
        .zip(ln_se)
        .filter(|((&n, &y), &s)| n > 0.0 && y > 0.0 && y.is_finite() && s > 0.0 && s.is_finite())
        .map(|((&n, &y), &s)| (n.ln(), y.ln(), 1.0 / (s * s)))
        .collect();
    if pts.len() < MIN_FIT_POINTS {
        return None;
    }
    let (mut sw, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for &(x, yv, w) in &pts {
        sw += w;
        sx += w * x;
        sy += w * yv;
        sxx += w * x * x;
        sxy += w * x * yv;
    }
    let det = sw * sxx - sx * sx;
    if !(det > 1e-12 * sw * sxx) {
        return None;
    }
    let b = (sw * sxy - sx * sy) / det;
    let a = (sxx * sy - sx * sxy) / det;
    let chi2: f64 = pts
        .iter()
        .map(|&(x, yv, w)| w * (yv - a - b * x).powi(2))
        .sum();
    let dof = pts.len() - 2;
    let mut var_b = sw / det;
    let scaled = chi2 / dof as f64 > 1.0;
    let p = 0.5 * (1.0 + confidence);
    let quantile = if scaled {
        var_b *= chi2 / dof as f64;
        StudentsT::new(0.0, 1.0, dof as f64).ok()?.inverse_cdf(p)
    } else {
        Normal::new(0.0, 1.0).ok()?.inverse_cdf(p)
    };
    let se = var_b.sqrt();
    Some(PowerLaw {
        exponent: b,
        exponent_se: se,
        ci_lo: b - quantile * se,
        ci_hi: b + quantile * se,
        prefactor: a.exp(),
        chi2,
        dof,
        scaled,
        quantile,
        points: pts.len(),
    })
}

/// Which quantity of a [`SizePoint`] an exponent is fitted to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// The noise-corrected drift spread `A` (the checks' drift).
    DriftRms,
    /// `<|V|>` (reported only).
    DriftAbs,
    /// `D`.
    D,
    /// `D / A^2`.
    Ratio,
}

/// `(y, sigma(ln y))` of a point for `q`.
pub fn value(p: &SizePoint, q: Quantity) -> (f64, f64) {
    match q {
        Quantity::DriftRms => (p.drift_rms, p.drift_rms_ln_se),
        Quantity::DriftAbs => (
            p.drift_abs_mean,
            p.drift_abs_sd / (p.runs as f64).sqrt() / p.drift_abs_mean,
        ),
        Quantity::D => (p.d_mean, p.d_ln_se()),
        Quantity::Ratio => (p.ratio, p.ratio_ln_se),
    }
}

/// The exponent of `q` against `N` over the points at `gamma`.
pub fn exponent(points: &[SizePoint], gamma: f64, q: Quantity) -> Option<PowerLaw> {
    let sel: Vec<&SizePoint> = points.iter().filter(|p| p.gamma == gamma).collect();
    let n: Vec<f64> = sel.iter().map(|p| p.modules as f64).collect();
    let (y, s): (Vec<f64>, Vec<f64>) = sel.iter().map(|p| value(p, q)).unzip();
    fit_power_law(&n, &y, &s, CONFIDENCE)
}

// ---------------------------------------------------------------- checks

/// Verdict of an exponent that should equal `target` and differ from 0: reproduced if the
/// interval contains `target` and excludes 0 (lies on `target`'s side), not reproduced if it
/// excludes `target`, inconclusive if it contains both or there is no fit.
pub fn exponent_verdict(fit: Option<&PowerLaw>, target: f64) -> Verdict {
    match fit {
        None => Verdict::Inconclusive,
        Some(f) if !f.contains(target) => Verdict::NotReproduced,
        Some(f) if !f.contains(0.0) => Verdict::Reproduced,
        Some(_) => Verdict::Inconclusive,
    }
}

/// Verdict of an exponent that should be 0 ("flat"): not reproduced if the interval excludes
/// 0, reproduced if it contains 0 with a half-width at most [`FLAT_MAX_HALF_WIDTH`],
/// inconclusive otherwise or without a fit.
pub fn flat_verdict(fit: Option<&PowerLaw>) -> Verdict {
    match fit {
        None => Verdict::Inconclusive,
        Some(f) if !f.contains(0.0) => Verdict::NotReproduced,
        Some(f) if f.half_width() <= FLAT_MAX_HALF_WIDTH => Verdict::Reproduced,
        Some(_) => Verdict::Inconclusive,
    }
}

fn fit_details(
    points: &[SizePoint],
    gamma: f64,
    q: Quantity,
    fit: Option<&PowerLaw>,
) -> serde_json::Value {
    let rows: Vec<serde_json::Value> = points
        .iter()
        .filter(|p| p.gamma == gamma)
        .map(|p| {
            let (y, s) = value(p, q);
            json!({"modules": p.modules, "value": y, "ln_se": s, "runs": p.runs,
                "used": y > 0.0 && y.is_finite() && s > 0.0 && s.is_finite()})
        })
        .collect();
    json!({"gamma": gamma, "fit": fit, "points": rows})
}

fn gamma_tag(g: f64) -> String {
    format!("{g}").replace('.', "_")
}

/// Random packings: the exponent of the drift spread `A` against `N` at `gamma` is consistent
/// with `-1/2` and excludes 0 ([`exponent_verdict`]). Value: the exponent (`NaN` without a fit).
pub fn drift_exponent_check(points: &[SizePoint], gamma: f64) -> Check {
    let fit = exponent(points, gamma, Quantity::DriftRms);
    Check {
        name: format!("drift_exponent_gamma_{}", gamma_tag(gamma)),
        statement: "we observe a reduction of the drift as 1/sqrt(N) when the system size is scaled horizontally (random packings)".into(),
        criterion: format!(
            "Gamma = {gamma}: weighted fit of ln A against ln N, A = sqrt(mean V_i^2 - mean se_i^2) over the \
             realizations of each N (the spread of the signed drift; points with A^2 <= 0 left out, at least \
             {MIN_FIT_POINTS} points); {}% interval of the exponent: reproduced if it contains {DRIFT_EXPONENT} \
             and excludes 0, not_reproduced if it excludes {DRIFT_EXPONENT}, else inconclusive; value = exponent",
            CONFIDENCE * 100.0
        ),
        verdict: exponent_verdict(fit.as_ref(), DRIFT_EXPONENT),
        value: fit.map_or(f64::NAN, |f| f.exponent),
        details: fit_details(points, gamma, Quantity::DriftRms, fit.as_ref()),
    }
}

/// Random packings at `gamma > D_GAMMA_MIN`: the exponent of `D` against `N` is consistent with
/// `-1` and excludes 0. Value: the exponent.
pub fn d_exponent_check(points: &[SizePoint], gamma: f64) -> Check {
    let fit = exponent(points, gamma, Quantity::D);
    Check {
        name: format!("d_exponent_gamma_{}", gamma_tag(gamma)),
        statement: "For Gamma > 1 [the diffusivity D of the fast component] follows a scaling D ~ 1/N".into(),
        criterion: format!(
            "Gamma = {gamma}: weighted fit of ln D against ln N, D the mean over realizations of the runs' \
             D = 2 pi L(0) of a single Lorentzian fitted on [{FIT_F_MIN}, {FIT_F_MAX}] Hz (2 pi x the plateau \
             level when the fit leaves tau undetermined below 1/(2 pi {FIT_F_MAX} Hz); at least {MIN_D_RUNS} runs with a D per N, at least \
             {MIN_FIT_POINTS} N); {}% interval: reproduced if it \
             contains {D_EXPONENT} and excludes 0, not_reproduced if it excludes {D_EXPONENT}, else \
             inconclusive; value = exponent",
            CONFIDENCE * 100.0
        ),
        verdict: exponent_verdict(fit.as_ref(), D_EXPONENT),
        value: fit.map_or(f64::NAN, |f| f.exponent),
        details: fit_details(points, gamma, Quantity::D, fit.as_ref()),
    }
}

/// Random packings at `gamma > D_GAMMA_MIN`: `D/<V>^2 = D/A^2` is flat in `N`
/// ([`flat_verdict`]). Value: the exponent.
pub fn ratio_flat_check(points: &[SizePoint], gamma: f64) -> Check {
    let fit = exponent(points, gamma, Quantity::Ratio);
    Check {
        name: format!("ratio_flat_gamma_{}", gamma_tag(gamma)),
        statement: "In the former case [Gamma > 1] the quantity D/<Vx_cm>^2 ... is independent from N".into(),
        criterion: format!(
            "Gamma = {gamma}: weighted fit of ln(D/A^2) against ln N (sigma^2 = sigma^2(ln D) + 4 sigma^2(ln A)); \
             {}% interval of the exponent: not_reproduced if it excludes 0, reproduced if it contains 0 \
             with half-width <= {FLAT_MAX_HALF_WIDTH} (excluding -1 and +1), else inconclusive; value = exponent",
            CONFIDENCE * 100.0
        ),
        verdict: flat_verdict(fit.as_ref()),
        value: fit.map_or(f64::NAN, |f| f.exponent),
        details: fit_details(points, gamma, Quantity::Ratio, fit.as_ref()),
    }
}

/// The random-packing checks for the `Gamma` grid: the drift exponent at every `Gamma`, the
/// exponent of `D` and the flatness of `D/<V>^2` at every `Gamma > D_GAMMA_MIN`.
pub fn random_checks(points: &[SizePoint], gammas: &[f64]) -> Vec<Check> {
    let mut out: Vec<Check> = gammas
        .iter()
        .map(|&g| drift_exponent_check(points, g))
        .collect();
    for &g in gammas.iter().filter(|&&g| g > D_GAMMA_MIN) {
        out.push(d_exponent_check(points, g));
        out.push(ratio_flat_check(points, g));
    }
    out
}

// ---------------------------------------------------------------- block-length sensitivity

/// Block lengths, s, with which the drift's noise correction is recomputed beside the checks'
/// [`BLOCK`] ([`block_sensitivity`]): a run's block error `se_i` assumes that its blocks are
/// independent, so if the fluctuations of `V_x^CM` stay correlated over more than one block
/// the errors, and the noise `mean se_i^2` that `A` subtracts, come out too small. Fixed before
/// the merge of the full sweep; the checks keep [`BLOCK`].
pub const SENSITIVITY_BLOCKS: [f64; 3] = [BLOCK, 4.0, 10.0];

/// The standard error of a run's drift from its block velocities merged `k` at a time
/// (`blocks` of equal length, so a merged block's velocity is the mean of its `k`; a trailing
/// part shorter than `k` is dropped, [`stats::block_means`]): `std / sqrt(m)` over the `m`
/// merged blocks, m/s. `k = 1` is the run's own block error. `NaN` for `k = 0` or fewer than
/// two merged blocks.
pub fn merged_block_se(blocks: &[f64], k: usize) -> f64 {
    stats::std_error(&stats::block_means(blocks, k))
}

/// The drift exponent at one `Gamma` with the noise correction from blocks of `block` s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BlockSensitivity {
    pub gamma: f64,
    /// Nominal block length, s, and the blocks of the runs merged into one.
    pub block: f64,
    pub merged: usize,
    /// Median over the runs of (block error with these blocks) / (the run's own block error).
    pub median_se_ratio: f64,
    /// The exponent of `A` (`NaN` without a fit), its interval and the verdict the drift
    /// check would give with these errors.
    pub exponent: f64,
    pub ci_lo: f64,
    pub ci_hi: f64,
    pub points: usize,
    pub verdict: Verdict,
}

/// [`drift_exponent_check`] redone with every run's block error taken from its block
/// velocities merged to about `L` s ([`merged_block_se`]), for each `L` of
/// [`SENSITIVITY_BLOCKS`] and each `Gamma` of `gammas`. The first length is the checks' own
/// ([`BLOCK`], no merging), so its rows repeat the checks.
pub fn block_sensitivity(
    results: &[RunResult],
    fits: &[RunFit],
    gammas: &[f64],
) -> Vec<BlockSensitivity> {
    let mut out = Vec::new();
    for &len in &SENSITIVITY_BLOCKS {
        let merged_of = |r: &RunResult| ((len / r.block).round() as usize).max(1);
        let ratios: Vec<f64> = results
            .iter()
            .map(|r| super::run::blocking_ratio(&r.vx_blocks, merged_of(r)))
            .filter(|x| x.is_finite())
            .collect();
        let rebl: Vec<RunResult> = results
            .iter()
            .map(|r| {
                let mut r = r.clone();
                r.vx_se = merged_block_se(&r.vx_blocks, merged_of(&r));
                r
            })
            .collect();
        let pts = size_points(&rebl, fits);
        for &g in gammas {
            let fit = exponent(&pts, g, Quantity::DriftRms);
            out.push(BlockSensitivity {
                gamma: g,
                block: len,
                merged: results.first().map_or(0, merged_of),
                median_se_ratio: stats::median(&ratios),
                exponent: fit.as_ref().map_or(f64::NAN, |f| f.exponent),
                ci_lo: fit.as_ref().map_or(f64::NAN, |f| f.ci_lo),
                ci_hi: fit.as_ref().map_or(f64::NAN, |f| f.ci_hi),
                points: fit.as_ref().map_or(0, |f| f.points),
                verdict: exponent_verdict(fit.as_ref(), DRIFT_EXPONENT),
            });
        }
    }
    out
}

/// The README section of [`block_sensitivity`].
pub fn block_sensitivity_table(rows: &[BlockSensitivity]) -> String {
    let mut s = format!(
        "\n## Sensitivity of the drift checks to the block length\n\nA = sqrt(mean V_i^2 - mean se_i^2) subtracts \
         the runs' block errors se_i, which take the blocks as independent. Below, every run's se_i is recomputed \
         from its {BLOCK} s block velocities merged to longer blocks and the drift check redone (the first length \
         is the checks' own). The checks keep {BLOCK} s; a verdict that changes along a column depends on this choice.\n\n\
         | Gamma | block (s) | median se ratio | exponent of A | 95% interval | points | verdict |\n|---|---|---|---|---|---|---|\n"
    );
    for r in rows {
        s.push_str(&format!(
            "| {} | {} ({} merged) | {:.2} | {:.3} | [{:.3}, {:.3}] | {} | {} |\n",
            r.gamma,
            r.block,
            r.merged,
            r.median_se_ratio,
            r.exponent,
            r.ci_lo,
            r.ci_hi,
            r.points,
            r.verdict.as_str()
        ));
    }
    s
}

// ---------------------------------------------------------------- ordered checks

/// The drift of one ordered packing size: mean over realizations of the signed `<V_x^CM>`
/// and its standard error, m/s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SizeDrift {
    pub modules: usize,
    pub mean: f64,
    pub se: f64,
}

/// Two-sided normal quantile of the ordered checks' ratio intervals ([`CONFIDENCE`]).
fn ratio_quantile() -> f64 {
    Normal::new(0.0, 1.0)
        .map(|n| n.inverse_cdf(0.5 * (1.0 + CONFIDENCE)))
        .unwrap_or(1.96)
}

/// `r = V(largest N) / V(reference)` (signed: a drift that reverses counts as negative) and its
/// [`CONFIDENCE`] interval from first-order error propagation; `None` unless the reference
/// drift is significant (`|V| > SIGNIFICANCE_K se`).
pub fn drift_ratio(reference: &SizeDrift, largest: &SizeDrift) -> Option<(f64, f64, f64)> {
    if !(reference.mean.abs() > super::rules::SIGNIFICANCE_K * reference.se) {
        return None;
    }
    let r = largest.mean / reference.mean;
    let rel = ((largest.se / reference.mean).powi(2) + (r * reference.se / reference.mean).powi(2))
        .sqrt();
    let q = ratio_quantile();
    Some((r, r - q * rel, r + q * rel))
}

/// The drift has weakened at the largest `N` when the interval of `r` lies below this.
pub const DECREASE_RATIO_MAX: f64 = 0.5;
/// A finite concentration keeps a drift when the interval of `r` lies at or above this.
pub const LEVEL_RATIO_MIN: f64 = 0.25;

/// `c = 1/N` rows and vertical stacks: "the weakening of the drift" / "the drift is suppressed
/// for large N". With `r` = drift at the largest `N` over the single module's
/// ([`drift_ratio`]): reproduced if the whole interval is below [`DECREASE_RATIO_MAX`], not
/// reproduced if it is at or above it, inconclusive otherwise or when the single module's drift
/// is not significant. Value: `r`.
pub fn ordered_decreasing(name: &str, statement: &str, drifts: &[SizeDrift]) -> Check {
    let (reference, largest) = ends(drifts);
    let ratio = reference.zip(largest).and_then(|(a, b)| drift_ratio(a, b));
    let verdict = match ratio {
        None => Verdict::Inconclusive,
        Some((_, _, hi)) if hi < DECREASE_RATIO_MAX => Verdict::Reproduced,
        Some((_, lo, _)) if lo >= DECREASE_RATIO_MAX => Verdict::NotReproduced,
        Some(_) => Verdict::Inconclusive,
    };
    Check {
        name: name.to_string(),
        statement: statement.to_string(),
        criterion: format!(
            "r = <V>(largest N) / <V>(smallest N) (signed, means over realizations), {}% interval by error \
             propagation; needs |<V>(smallest N)| > {} se; reproduced if the interval lies below \
             {DECREASE_RATIO_MAX}, not_reproduced if it lies at or above {DECREASE_RATIO_MAX}, else \
             inconclusive; value = r",
            CONFIDENCE * 100.0,
            super::rules::SIGNIFICANCE_K
        ),
        verdict,
        value: ratio.map_or(f64::NAN, |r| r.0),
        details: json!({"drifts": drifts, "ratio": ratio}),
    }
}

/// Finite `c` (0.5, 1): "a non zero-asymptotic <V> whose magnitude depends on c". With `r` as
/// in [`ordered_decreasing`] against the single module's drift `reference`: reproduced if the
/// whole interval is at or above [`LEVEL_RATIO_MIN`], not reproduced if it lies below it,
/// inconclusive otherwise or when the reference drift is not significant. Value: `r`.
pub fn ordered_levels_off(
    name: &str,
    statement: &str,
    reference: &SizeDrift,
    drifts: &[SizeDrift],
) -> Check {
    let (_, largest) = ends(drifts);
    let ratio = largest.and_then(|b| drift_ratio(reference, b));
    let verdict = match ratio {
        None => Verdict::Inconclusive,
        Some((_, lo, _)) if lo >= LEVEL_RATIO_MIN => Verdict::Reproduced,
        Some((_, _, hi)) if hi < LEVEL_RATIO_MIN => Verdict::NotReproduced,
        Some(_) => Verdict::Inconclusive,
    };
    Check {
        name: name.to_string(),
        statement: statement.to_string(),
        criterion: format!(
            "r = <V>(largest N) / <V>(single module) (signed), {}% interval by error propagation; needs \
             |<V>(single module)| > {} se; reproduced if the interval lies at or above {LEVEL_RATIO_MIN}, \
             not_reproduced if it lies below {LEVEL_RATIO_MIN}, else inconclusive; value = r",
            CONFIDENCE * 100.0,
            super::rules::SIGNIFICANCE_K
        ),
        verdict,
        value: ratio.map_or(f64::NAN, |r| r.0),
        details: json!({"reference": reference, "drifts": drifts, "ratio": ratio}),
    }
}

/// The smallest and the largest `N` of `drifts`.
fn ends(drifts: &[SizeDrift]) -> (Option<&SizeDrift>, Option<&SizeDrift>) {
    (
        drifts.iter().min_by_key(|d| d.modules),
        drifts.iter().max_by_key(|d| d.modules),
    )
}

/// Stacks taller than this many modules never meet the sliding condition (paper: "for packings
/// higher than N = 5, the sliding condition mu |F^N| ~ |F^T_x| is never satisfied").
pub const SLIDING_MAX_MODULES: usize = 5;
/// "Never": a sliding fraction (fraction of the sampled steps in which the plate-grain contacts
/// slide) at or below this.
pub const SLIDING_NEVER: f64 = 1e-3;
/// A stack "slides" when its fraction exceeds this (ten times the "never" level).
pub const SLIDING_SEEN: f64 = 1e-2;

/// Stacks: the sliding condition is never met above [`SLIDING_MAX_MODULES`] modules, from the
/// sliding fraction per `N` ([`stack_fractions`]: per stack the mean over seeds of the runs'
/// `F_c` fractions, counted every [`STACK_SLIDING_EVERY_STEPS`] steps). Reproduced if every
/// stack with `N > SLIDING_MAX_MODULES` has a fraction `<= SLIDING_NEVER`, not reproduced if any
/// exceeds [`SLIDING_SEEN`], inconclusive otherwise or without such a stack. Value: the largest
/// fraction above `SLIDING_MAX_MODULES`.
pub fn stack_sliding(fractions: &[(usize, f64)]) -> Check {
    let above: Vec<f64> = fractions
        .iter()
        .filter(|(n, _)| *n > SLIDING_MAX_MODULES)
        .map(|(_, f)| *f)
        .collect();
    let worst = above.iter().cloned().fold(f64::NAN, f64::max);
    let verdict = if above.is_empty() {
        Verdict::Inconclusive
    } else {
        Verdict::from_upper_bound(worst, SLIDING_NEVER, SLIDING_SEEN)
    };
    Check {
        name: "stack_sliding_never_above_5".into(),
        statement: "for packings higher than N = 5, the sliding condition mu |F^N| ~ |F^T_x| is never satisfied".into(),
        criterion: format!(
            "sliding fraction of the plate contacts per stack height (samples every {STACK_SLIDING_EVERY_STEPS} steps \
             of the measured window with F_c <= {} mu |F^N| on the summed plate forces, over the samples in contact; \
             mean over seeds): reproduced if every stack with N > {SLIDING_MAX_MODULES} has <= {SLIDING_NEVER}, \
             not_reproduced if any has > {SLIDING_SEEN}, else inconclusive (also without a stack above N = \
             {SLIDING_MAX_MODULES}); value = largest fraction above N = {SLIDING_MAX_MODULES}",
            crate::observe::sliding::SLIDING_EPS
        ),
        verdict,
        value: worst,
        details: json!({"fractions": fractions}),
    }
}

/// Sampling interval of the stacks' sliding count, steps: the dense interval of
/// `claim_sliding` ([`crate::observe::sliding::DENSE_EVERY_STEPS`], 74 samples per 100 Hz
/// period at `dt = 1.35e-5 s`), so that a sliding phase of a few hundredths of a period is
/// seen and the stacks' fractions compare with the single module's of that claim. A count, not
/// a record: 7.4e5 samples of a 100 s window cost no memory.
pub const STACK_SLIDING_EVERY_STEPS: u64 = crate::observe::sliding::DENSE_EVERY_STEPS;

/// Whether the runs of an ordered packing count the plate's sliding: the stacks of more than
/// one module (`ord_z_*`, [`packing_label`]). The stack of one module is the row of one module
/// (`ord_x_D`), which does not: its key stays that of the rows.
pub fn counts_sliding(run: &str) -> bool {
    run.starts_with("ord_z_")
}

/// The probes of an ordered packing's runs: the structure probe, and for the stacks
/// ([`counts_sliding`]) the sliding count every [`STACK_SLIDING_EVERY_STEPS`] steps.
pub fn ordered_probes(run: &str) -> super::run::Probes {
    super::run::Probes {
        structure: true,
        sliding_every: counts_sliding(run).then_some(STACK_SLIDING_EVERY_STEPS),
        ..Default::default()
    }
}

/// The sweep members of the ordered packings `runs` (`(run label, scene)`) on `plan`, each with
/// its [`ordered_probes`], in the order of `runs`.
pub fn ordered_members(
    runs: &[(String, Scene)],
    plan: &super::harness::Plan,
) -> Result<Vec<super::run::DemRun>, crate::study::error::StudyError> {
    let mut out = Vec::new();
    for run in runs {
        let probes = ordered_probes(&run.0);
        out.extend(super::harness::members(
            std::slice::from_ref(run),
            plan,
            |_| probes,
        )?);
    }
    Ok(out)
}

/// `(N, fraction)` of every stack with a measured sliding fraction
/// ([`OrderedPoint::sliding_fraction`]), in increasing `N`: the input of [`stack_sliding`].
pub fn stack_fractions(points: &[OrderedPoint]) -> Vec<(usize, f64)> {
    let mut v: Vec<(usize, f64)> = points
        .iter()
        .filter(|p| p.kind == OrderedKind::Stack)
        .filter_map(|p| p.sliding_fraction.map(|f| (p.modules, f)))
        .collect();
    v.sort_by_key(|x| x.0);
    v
}

// ---------------------------------------------------------------- cost

/// Measured cost of the runs of one `N`: mean wall seconds per run (build, settle, transient
/// and measured window; one thread per run) and the cost per grain and simulated second.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SizeCost {
    pub modules: usize,
    pub runs: usize,
    pub grains: usize,
    /// Simulated seconds per run: settle + transient + measured window.
    pub simulated_seconds: f64,
    pub mean_wall_seconds: f64,
    /// `mean_wall_seconds / (grains * simulated_seconds)`, s.
    pub seconds_per_grain_second: f64,
    /// The same in CPU seconds: the mean of the runs' own thread CPU seconds
    /// ([`RunResult::cpu_seconds`]) when every run of the size has one; else the wall cost
    /// times the invocation's CPU time over the sum of its runs' wall times (`NaN` when the
    /// invocation did not run every member either). On a machine shared with other work the
    /// runs' wall times include waiting; their CPU times do not.
    pub cpu_seconds_per_grain_second: f64,
}

/// The settle time of a poured scene, s (0 for another builder).
pub fn settle_seconds(scene: &Scene) -> f64 {
    match &scene.particles {
        ParticlesSpec::Poured(p) => p.settle_time,
        ParticlesSpec::Hexagonal(h) => h.settle_time,
        _ => 0.0,
    }
}

/// CPU seconds per grain and simulated second of the runs `sel` (mean wall seconds `wall`,
/// `grain_seconds` = grains x simulated seconds of one run): the mean of the runs' thread CPU
/// seconds when every run has one (results stored before it was recorded have none), else
/// `cpu_over_wall x wall`, else `NaN`.
fn cpu_per_grain_second(
    sel: &[&RunResult],
    cpu_over_wall: Option<f64>,
    wall: f64,
    grain_seconds: f64,
) -> f64 {
    let cpu: Option<Vec<f64>> = sel.iter().map(|r| r.cpu_seconds).collect();
    cpu.filter(|c| !c.is_empty())
        .map(|c| stats::mean(&c))
        .or(cpu_over_wall.map(|f| f * wall))
        .map_or(f64::NAN, |cpu| cpu / grain_seconds)
}

/// Per `N`, the measured cost of the runs in `results` (`settle` s of settling each);
/// `cpu_over_wall`: the invocation's CPU seconds over the sum of the runs' wall seconds, when
/// it ran every member.
pub fn costs(
    results: &[RunResult],
    timing: &Timing,
    settle: f64,
    cpu_over_wall: Option<f64>,
) -> Vec<SizeCost> {
    let mut ns: Vec<usize> = results
        .iter()
        .filter_map(|r| modules_of(&r.label))
        .collect();
    ns.sort();
    ns.dedup();
    ns.into_iter()
        .map(|n| {
            let sel: Vec<&RunResult> = results
                .iter()
                .filter(|r| modules_of(&r.label) == Some(n))
                .collect();
            let wall = stats::mean(&sel.iter().map(|r| r.wall_seconds).collect::<Vec<_>>());
            let grains = sel.first().map_or(0, |r| r.grains);
            let sim =
                settle + timing.transient + sel.first().map_or(timing.measure, |r| r.measured);
            SizeCost {
                modules: n,
                runs: sel.len(),
                grains,
                simulated_seconds: sim,
                mean_wall_seconds: wall,
                seconds_per_grain_second: wall / (grains as f64 * sim),
                cpu_seconds_per_grain_second: cpu_per_grain_second(
                    &sel,
                    cpu_over_wall,
                    wall,
                    grains as f64 * sim,
                ),
            }
        })
        .collect()
}

/// CPU seconds of a sweep of `modules x gammas x seeds` runs of `settle + transient + measure`
/// simulated seconds, at the cost per grain and simulated second of the largest measured `N`
/// (CPU-based when known, else wall-based). `NaN` without a measurement.
pub fn cost_estimate(
    measured: &[SizeCost],
    modules: &[usize],
    gammas: usize,
    seeds: usize,
    simulated_seconds: f64,
) -> f64 {
    let Some(c) = measured.iter().max_by_key(|c| c.modules) else {
        return f64::NAN;
    };
    let grain_seconds: f64 = modules
        .iter()
        .map(|&n| (n * MODULE_GRAINS) as f64 * simulated_seconds)
        .sum();
    let per = if c.cpu_seconds_per_grain_second.is_finite() {
        c.cpu_seconds_per_grain_second
    } else {
        c.seconds_per_grain_second
    };
    grain_seconds * (gammas * seeds) as f64 * per
}

// ---------------------------------------------------------------- report

/// `points.csv`: one row per `N` and `Gamma`.
pub fn write_points_csv(path: &std::path::Path, points: &[SizePoint]) -> Result<(), String> {
    let rows: Vec<Vec<String>> = points
        .iter()
        .map(|p| {
            [
                p.modules as f64,
                p.gamma,
                p.runs as f64,
                p.grains as f64,
                p.drift_mean,
                p.drift_mean_se,
                p.drift_abs_mean,
                p.drift_abs_sd,
                p.drift_rms,
                p.drift_rms_ln_se,
                p.noise_ms,
                p.var_mean,
                p.var_sd,
                p.d_runs as f64,
                p.d_mean,
                p.d_sd,
                p.d_se,
                p.tau_mean,
                p.d_of_mean_spectrum,
                p.d_of_mean_spectrum_err,
                p.ratio,
                p.ratio_ln_se,
            ]
            .iter()
            .map(|x| x.to_string())
            .collect()
        })
        .collect();
    crate::util::fs::write_csv_atomic(
        path,
        &[
            "modules",
            "gamma",
            "runs",
            "grains",
            "drift_mean_m_per_s",
            "drift_mean_se",
            "drift_abs_mean_m_per_s",
            "drift_abs_sd",
            "drift_rms_A_m_per_s",
            "drift_rms_ln_se",
            "noise_ms_m2_per_s2",
            "vx_var_mean_m2_per_s2",
            "vx_var_sd",
            "d_runs",
            "d_mean_m2_per_s",
            "d_sd",
            "d_se",
            "tau_mean_s",
            "d_of_mean_spectrum_m2_per_s",
            "d_of_mean_spectrum_err",
            "ratio_d_over_a2_s",
            "ratio_ln_se",
        ],
        &rows,
    )
    .map_err(|e| e.to_string())
}

/// `run_fits.csv`: one row per run: its `D`, how it was obtained, the Lorentzian's parameters.
pub fn write_fits_csv(path: &std::path::Path, fits: &[RunFit]) -> Result<(), String> {
    let rows: Vec<Vec<String>> = fits
        .iter()
        .map(|f| {
            let l = |h: fn(&LorentzFit) -> f64| {
                f.d.lorentz
                    .as_ref()
                    .map_or(String::new(), |x| h(x).to_string())
            };
            vec![
                f.modules.to_string(),
                f.gamma.to_string(),
                f.seed.to_string(),
                f.d.method.map_or("none".into(), |m| {
                    serde_json::to_value(m)
                        .ok()
                        .and_then(|v| v.as_str().map(String::from))
                        .unwrap_or_default()
                }),
                f.d.d.to_string(),
                f.d.d_err.to_string(),
                f.d.chi2_per_dof.to_string(),
                f.d.n_bins.to_string(),
                l(|x| x.d),
                l(|x| x.tau),
                l(|x| x.tau_err),
                f.d.lorentz
                    .as_ref()
                    .map_or(String::new(), |x| x.tau_constrained.to_string()),
                f.d.lorentz_error.clone().unwrap_or_default(),
            ]
        })
        .collect();
    crate::util::fs::write_csv_atomic(
        path,
        &[
            "modules",
            "gamma",
            "seed",
            "d_method",
            "d_m2_per_s",
            "d_err",
            "chi2_per_dof",
            "bins",
            "lorentz_d",
            "lorentz_tau_s",
            "lorentz_tau_err",
            "lorentz_tau_constrained",
            "lorentz_error",
        ],
        &rows,
    )
    .map_err(|e| e.to_string())
}

/// Markdown tables: the points, the exponents of every quantity at every `Gamma`, and the cost.
pub fn tables(points: &[SizePoint], gammas: &[f64], cost: &[SizeCost]) -> String {
    let mut s = String::from(
        "## Points (over realizations)\n\n| N | Gamma | runs | grains | mean <Vx_cm> (mm/s) | <\\|V\\|> (mm/s) | A (mm/s) | sigma(ln A) | sigma^2(Vx_cm) (mm^2/s^2) | D (mm^2/s) | se(D) | fits (plateau) | tau (ms) | D of mean spectrum (mm^2/s) | D/A^2 (s) |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for p in points {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {:.4} +- {:.4} | {:.4} | {:.4} | {:.2} | {:.4} | {:.4e} | {:.2e} | {} ({}) | {:.2} | {:.4e} | {:.3} |\n",
            p.modules,
            p.gamma,
            p.runs,
            p.grains,
            p.drift_mean * 1e3,
            p.drift_mean_se * 1e3,
            p.drift_abs_mean * 1e3,
            p.drift_rms * 1e3,
            p.drift_rms_ln_se,
            p.var_mean * 1e6,
            p.d_mean * 1e6,
            p.d_se * 1e6,
            p.d_runs,
            p.d_plateau_runs,
            p.tau_mean * 1e3,
            p.d_of_mean_spectrum * 1e6,
            p.ratio
        ));
    }
    s.push_str("\n## Exponents against N\n\n| Gamma | quantity | exponent | se | 95% interval | points | chi2/dof | scaled |\n|---|---|---|---|---|---|---|---|\n");
    for &g in gammas {
        for (q, name) in [
            (Quantity::DriftRms, "A (drift spread, checks)"),
            (Quantity::DriftAbs, "<|V|> (reported)"),
            (Quantity::D, "D"),
            (Quantity::Ratio, "D/A^2"),
        ] {
            match exponent(points, g, q) {
                Some(f) => s.push_str(&format!(
                    "| {g} | {} | {:.3} | {:.3} | [{:.3}, {:.3}] | {} | {:.2} | {} |\n",
                    name.replace('|', "\\|"),
                    f.exponent,
                    f.exponent_se,
                    f.ci_lo,
                    f.ci_hi,
                    f.points,
                    f.chi2 / f.dof as f64,
                    f.scaled
                )),
                None => s.push_str(&format!(
                    "| {g} | {} | - | - | - | fewer than {MIN_FIT_POINTS} | - | - |\n",
                    name.replace('|', "\\|")
                )),
            }
        }
    }
    s.push_str("\n## Cost (measured)\n\n| N | grains | runs | simulated s per run | mean wall s per run | wall s per grain per simulated s | CPU s per grain per simulated s |\n|---|---|---|---|---|---|---|\n");
    for c in cost {
        s.push_str(&format!(
            "| {} | {} | {} | {:.1} | {:.1} | {:.3e} | {:.3e} |\n",
            c.modules,
            c.grains,
            c.runs,
            c.simulated_seconds,
            c.mean_wall_seconds,
            c.seconds_per_grain_second,
            c.cpu_seconds_per_grain_second
        ));
    }
    s
}

/// `points.csv`, `runs.csv`, `run_fits.csv`, `fig4e.png` and `sm_psd.png` (at the grid `Gamma`
/// nearest 1.5, the supplement's) in `dir`; returns the figures with their captions.
pub fn write_report_files(
    dir: &std::path::Path,
    results: &[RunResult],
    fits: &[RunFit],
    points: &[SizePoint],
    gammas: &[f64],
) -> Result<Vec<(String, String)>, String> {
    use crate::util::plot::save_panels_png;
    write_points_csv(&dir.join("points.csv"), points)?;
    super::harness::write_runs_csv(&dir.join("runs.csv"), results).map_err(|e| e.to_string())?;
    write_fits_csv(&dir.join("run_fits.csv"), fits)?;
    let e = |x: crate::util::plot::PlotError| x.to_string();
    save_panels_png(&fig4e(points, gammas), 3, &dir.join("fig4e.png"), 1800, 550).map_err(e)?;
    let g = nearest(gammas, 1.5);
    save_panels_png(
        &psd_panels(results, points, g),
        2,
        &dir.join("sm_psd.png"),
        1500,
        600,
    )
    .map_err(e)?;
    Ok(vec![
        ("fig4e.png".into(), "Fig. 4e after the paper: drift spread A (dots <|V|>), D and D/A^2 against N for random packings, one series per Gamma, error bars one standard error, grey lines N^-1/2 and N^-1".into()),
        ("sm_psd.png".into(), format!("SM Fig. SystemSize b-c after the paper at Gamma {g}: the PSD of Vx_cm of every realization at the largest N and their mean; the realization-averaged PSD of each N with its single-Lorentzian fit (line) and the plateau D/2pi of the runs' mean D (grey)")),
    ])
}

/// The summary's metrics: the points, the options, the runs without `D`, the cost and the
/// full sweep's estimate (its caller adds `cpu_over_run_wall`).
pub fn metrics(
    modules: &[usize],
    points: &[SizePoint],
    fits: &[RunFit],
    popts: &PsdOptions,
    cost: &[SizeCost],
    settle: f64,
) -> serde_json::Value {
    let full_sim = settle + TRANSIENT + FULL_MEASURE;
    let full_cpu = cost_estimate(cost, &FULL_MODULES, GAMMAS.len(), FULL_SEEDS, full_sim);
    let failed: Vec<&RunFit> = fits.iter().filter(|f| f.d.method.is_none()).collect();
    json!({
        "modules": modules,
        "points": points,
        "psd_options": popts,
        "fit_options": fit_options(),
        "runs_without_d": failed,
        "d_by_plateau": fits.iter().filter(|f| f.d.method == Some(DMethod::Plateau)).count(),
        "cost_by_modules": cost,
        "full_sweep_cpu_seconds_estimate": full_cpu,
        "full_sweep_estimate_note": format!(
            "CPU seconds of the --full sweep (N = {FULL_MODULES:?}, {} Gamma, {FULL_SEEDS} seeds, {full_sim} simulated s \
             per run) at the measured cost per grain and simulated second of the largest N of this sweep",
            GAMMAS.len()),
    })
}

/// `cpu_over_run_wall` of the claim's previous summary under `report_root` when it covered the
/// same sweep (modules and plan, and the same ordered packings and plan), so that a `--merge`
/// or a re-analysis keeps the CPU-based cost measured by the invocation that ran the runs.
pub fn previous_cpu_over_wall(
    report_root: &std::path::Path,
    plan: &super::harness::Plan,
    modules: &[usize],
    ordered_plan: Option<&super::harness::Plan>,
    ordered_runs: &[String],
) -> Option<f64> {
    let text = std::fs::read_to_string(report_root.join("claim_scaling/summary.json")).ok()?;
    let old: serde_json::Value = serde_json::from_str(&text).ok()?;
    let m = &old["metrics"];
    let ordered_same = match ordered_plan {
        None => m["ordered"].is_null(),
        Some(p) => {
            m["ordered"]["runs"] == json!(ordered_runs)
                && m["ordered"]["plan"]
                    == json!({"gammas": p.gammas, "seeds": p.seeds, "timing": p.timing})
        }
    };
    let same = m["modules"] == json!(modules)
        && ordered_same
        && m["sweep_timing"]["plan"]
            == json!({"gammas": plan.gammas, "seeds": plan.seeds, "timing": plan.timing});
    if same {
        m["cpu_over_run_wall"].as_f64()
    } else {
        None
    }
}

/// The assumptions listed in the claim's README.
pub fn assumptions(
    popts: &PsdOptions,
    ordered: Option<(super::layouts::Candidate, f64)>,
) -> Vec<String> {
    let mut a = vec![
        format!("N modules = the base scene {BASE_SCENE} with every species count and the x period times N \
                 (poured and settled 1 s as the base); the paper does not say how its large random packings were made."),
        "Drift magnitude: A = sqrt(mean V_i^2 - mean se_i^2) over the realizations (the spread of the signed drift, \
         noise-corrected), because the sign of a random packing's drift is set by the realization and the signed \
         mean is zero by symmetry; <|V|> is reported beside it (same exponent for a distribution of fixed shape, but \
         biased up by the noise).".into(),
        "Vx_cm for the spectrum: its mean over each 1.35 ms sample interval (from the unwrapped X_cm), not the \
         instantaneous value: exact D at f -> 0 and no aliasing of the driving harmonics (700 Hz would fold to 40.7 Hz).".into(),
        format!("Welch: Hann, 50 % overlap, mean removed, segments of {} samples, {LOG_BINS_PER_DECADE} log bins per \
                 decade; one Lorentzian fitted on [{FIT_F_MIN}, {FIT_F_MAX}] Hz (the paper's 0.1 Hz; the upper edge where \
                 the interval mean's sinc^2 loss stays below {} %), multiples of {MASK_FREQ} Hz masked; D = 2 pi L(0) = \
                 lim <dx^2>/t; when the fit does not determine tau and its tau lies below 1/(2 pi {FIT_F_MAX} Hz) (the knee above \
                 the band) D = 2 pi x the plateau level (a converged fit with a determined tau is kept, knee in the band or not).",
                popts.segment_len, BOXCAR_TOLERANCE * 100.0),
        "D of a point: the mean over realizations of the runs' D (the paper's average plateau); error max(spread/sqrt(n), \
         pooled fit errors).".into(),
        "Exponents: weighted least squares in log-log; 95 % intervals with Student's t and the chi^2/dof scaling when \
         the scatter exceeds the errors, the normal quantile otherwise.".into(),
        "Drift checks on the random packings use A, not <|V|> as the issue words it: the deviation is stated here \
         because <|V|> carries the noise floor sqrt(2/pi) se; both exponents are in the table.".into(),
        format!("Block errors of the drift from {BLOCK} s blocks (taken as independent); the drift checks redone with \
                 the blocks merged to {:?} s are in the section \"Sensitivity of the drift checks to the block length\".",
                &SENSITIVITY_BLOCKS[1..]),
    ];
    match ordered {
        Some((r, gamma)) => a.extend([
            format!("Ordered packings (Fig. 4d): the module is layout {} of the reading {} (the layout exploration's \
                     candidate; default study::claims::ordered::DEFAULT_READING, --reading picks another), built by \
                     layouts::candidate_scene on quasi2d_ordered_fc (its lattice, vacancies, x period and settle) and \
                     replicated by model::modules: rows along x with the asymmetric modules spread evenly (module \
                     indices floor(i N / n_defective): c = 1/N module 0, c = 0.5 every other module), stacks along z \
                     with every module asymmetric except the top one (the paper shows the stack at c = 1).",
                    ORDERED_LAYOUT.name(), r.name()),
            format!("Ordered runs with layout {} (the layout of the paper's Fig. 4a-c, to which the size paragraph refers; \
                     the paper names none for Fig. 4d) at Gamma {gamma}{}. The paper states no Gamma for Fig. 4d; its Fig. 4a-c \
                     run BL at 1.25. The default is fixed by a rule on structure survival alone \
                     (scaling::ordered_gamma_rule, written before any ordered size run at the chosen value): the first of \
                     {ORDERED_GAMMA_CANDIDATES:?} at which the reading's {} module kept a median intact fraction >= \
                     {ORDERED_MIN_INTACT} of the window in the full layout exploration (report/explore_layouts/). There \
                     BL of every reading breaks within 0.15 s at Gamma 1.0 and 1.25, so the rule gives {ORDERED_GAMMA}; \
                     at 1.25 every size check would be decided on a structure that no longer exists. Every candidate \
                     runs with --ordered-gamma G (written under <report>/ordered_gamma/<G>/).",
                    ORDERED_LAYOUT.name(),
                    if gamma == ORDERED_GAMMA { " (the rule's choice)" } else { " (given by --ordered-gamma; not the rule's choice)" },
                    ORDERED_LAYOUT.name()),
            "Ordered drifts are decided over the intact parts of the windows (as claim_symmetry and claim_mirror: a run \
             counts when its structure held >= 2 s, a point needs >= 3 such runs); a size whose structure did not \
             hold has no point, and a check that needs it is inconclusive. Whole-window verdicts are reported beside.".into(),
            "Packings that are the same (the row of one module, the stack of one module; c = 1/N and c = 0.5 at N = 2) \
             are run once and shared by the families (run labels ord_x_<D/F per module>, ord_z_<bottom to top>).".into(),
            format!("Stacks' sliding (no sliding above N = {SLIDING_MAX_MODULES}): the stacks of more than one module count \
                     the bottom plate's state every {STACK_SLIDING_EVERY_STEPS} steps of the measured window \
                     (observe::sliding::SlidingCounter); a sample slides when F_c = mu |F^N| - |F^T_x| <= {} mu |F^N| on the \
                     summed plate forces (claim_sliding's definition), the fraction is over the samples with a grain on the \
                     plate (flight apart), and a stack's fraction is the mean over its seeds. The stack of one module is the \
                     row of one module and is not counted (claim_sliding measures the single module).",
                    crate::observe::sliding::SLIDING_EPS),
        ]),
        None => a.push("Ordered packings (Fig. 4d) were not run in this invocation (empty --ordered-x and --ordered-z).".into()),
    }
    a
}

/// The `Gamma` of `gammas` nearest `target`.
pub fn nearest(gammas: &[f64], target: f64) -> f64 {
    gammas
        .iter()
        .cloned()
        .min_by(|a, b| (a - target).abs().total_cmp(&(b - target).abs()))
        .unwrap_or(target)
}

/// Fig. 4e after the paper, three panels against `N` (log-log), one series per `Gamma`: the
/// drift spread `A` (with `<|V|>` as dots) and the `N^-1/2` reference; `D` and the `N^-1`
/// reference; `D/A^2`. Error bars: one standard error (`A sigma(ln A)` etc.).
pub fn fig4e(points: &[SizePoint], gammas: &[f64]) -> Vec<crate::util::plot::Figure> {
    use crate::util::plot::{palette, Figure, Series};
    let mut fa = Figure::new(
        "Drift spread A over realizations (dots: <|V|>)",
        "N (modules of 60 grains)",
        "A (mm/s)",
    )
    .log_axes(true, true);
    let mut fd =
        Figure::new("Fast-component diffusivity D", "N", "D (mm^2/s)").log_axes(true, true);
    let mut fr = Figure::new("D / A^2", "N", "D/A^2 (s)").log_axes(true, true);
    let err = |y: f64, s: f64| (y * s).min(0.9 * y);
    for (i, &g) in gammas.iter().enumerate() {
        let sel: Vec<&SizePoint> = points.iter().filter(|p| p.gamma == g).collect();
        let c = palette(i);
        let ok = |y: f64| y.is_finite() && y > 0.0;
        let pick = |q: Quantity| -> (Vec<(f64, f64)>, Vec<f64>) {
            sel.iter()
                .map(|p| (p.modules as f64, value(p, q)))
                .filter(|(_, (y, _))| ok(*y))
                .map(|(n, (y, s))| ((n, y * 1.0), err(y, s)))
                .unzip()
        };
        let (pa, ea) = pick(Quantity::DriftRms);
        fa = fa.with(
            Series::line_scatter(
                format!("Gamma {g}"),
                pa.iter().map(|&(n, y)| (n, y * 1e3)).collect(),
            )
            .with_y_err(ea.iter().map(|e| e * 1e3).collect())
            .with_color(c),
        );
        let (pv, _) = pick(Quantity::DriftAbs);
        fa = fa.with(
            Series::scatter("", pv.iter().map(|&(n, y)| (n, y * 1e3)).collect())
                .with_color(c)
                .with_size(2),
        );
        let (pd, ed) = pick(Quantity::D);
        fd = fd.with(
            Series::line_scatter(
                format!("Gamma {g}"),
                pd.iter().map(|&(n, y)| (n, y * 1e6)).collect(),
            )
            .with_y_err(ed.iter().map(|e| e * 1e6).collect())
            .with_color(c),
        );
        let (pr, er) = pick(Quantity::Ratio);
        fr = fr.with(
            Series::line_scatter(format!("Gamma {g}"), pr)
                .with_y_err(er)
                .with_color(c),
        );
        if i == 0 {
            let n_max = sel.iter().map(|p| p.modules).max().unwrap_or(1) as f64;
            if let Some(&(n0, a0)) = pa.first() {
                fa = fa.with(
                    Series::line(
                        "N^-1/2",
                        vec![(n0, a0 * 1e3), (n_max, a0 * 1e3 * (n_max / n0).powf(-0.5))],
                    )
                    .with_color(plotters::style::RGBColor(150, 150, 150))
                    .with_size(1),
                );
            }
            if let Some(&(n0, d0)) = pd.first() {
                fd = fd.with(
                    Series::line("N^-1", vec![(n0, d0 * 1e6), (n_max, d0 * 1e6 * n0 / n_max)])
                        .with_color(plotters::style::RGBColor(150, 150, 150))
                        .with_size(1),
                );
            }
        }
    }
    vec![fa, fd, fr]
}

/// The supplement's PSD panels after Fig. "SystemSize" b-c at `gamma`: (b) every realization's
/// spectrum at the largest `N` (grey) and their mean (red); (c) the realization-averaged
/// spectrum of each `N` (points) with the fitted Lorentzian over the fit band (line) and its
/// plateau `D/2pi` (grey). `psd` in mm^2/s.
pub fn psd_panels(
    results: &[RunResult],
    points: &[SizePoint],
    gamma: f64,
) -> Vec<crate::util::plot::Figure> {
    use crate::util::plot::{palette, Figure, Series};
    use plotters::style::RGBColor;
    let at: Vec<&RunResult> = results
        .iter()
        .filter(|r| r.gamma == gamma && r.spectrum.is_some() && modules_of(&r.label).is_some())
        .collect();
    let n_max = at
        .iter()
        .filter_map(|r| modules_of(&r.label))
        .max()
        .unwrap_or(0);
    let curve = |s: &Spectrum| -> Vec<(f64, f64)> {
        (1..s.len()).map(|i| (s.freq[i], s.psd[i] * 1e6)).collect()
    };
    let mut fb = Figure::new(
        format!("PSD of Vx_cm, N = {n_max}, Gamma {gamma}: realizations and mean"),
        "f (Hz)",
        "S(f) (mm^2/s)",
    )
    .log_axes(true, true);
    let biggest: Vec<&Spectrum> = at
        .iter()
        .filter(|r| modules_of(&r.label) == Some(n_max))
        .filter_map(|r| r.spectrum.as_ref())
        .collect();
    for s in &biggest {
        fb = fb.with(
            Series::line("", curve(s))
                .with_color(RGBColor(180, 180, 180))
                .with_size(1),
        );
    }
    if let Some(m) = mean_spectrum(&biggest) {
        fb = fb.with(
            Series::line(format!("mean of {}", biggest.len()), curve(&m))
                .with_color(RGBColor(200, 30, 30))
                .with_size(2),
        );
    }
    let mut fc = Figure::new(
        format!(
            "Single-Lorentzian fit on [{FIT_F_MIN}, {FIT_F_MAX}] Hz, Gamma {gamma} (grey: D/2pi)"
        ),
        "f (Hz)",
        "S(f) (mm^2/s)",
    )
    .log_axes(true, true);
    let mut ns: Vec<usize> = at.iter().filter_map(|r| modules_of(&r.label)).collect();
    ns.sort();
    ns.dedup();
    for (i, &n) in ns.iter().enumerate() {
        let specs: Vec<&Spectrum> = at
            .iter()
            .filter(|r| modules_of(&r.label) == Some(n))
            .filter_map(|r| r.spectrum.as_ref())
            .collect();
        let Some(m) = mean_spectrum(&specs) else {
            continue;
        };
        let c = palette(i);
        fc = fc.with(
            Series::scatter(format!("N = {n}"), curve(&m))
                .with_color(c)
                .with_size(2),
        );
        let e = estimate_d(&m);
        if e.method.is_some() {
            let tau = if e.tau.is_finite() { e.tau } else { 0.0 };
            let band: Vec<(f64, f64)> = band_bins(&m, &fit_options())
                .iter()
                .map(|&b| (m.freq[b], lorentzian(m.freq[b], e.d, tau) * 1e6))
                .collect();
            fc = fc.with(Series::line("", band).with_color(c).with_size(2));
        }
        if let Some(p) = points.iter().find(|p| p.modules == n && p.gamma == gamma) {
            let h = p.d_mean / (2.0 * std::f64::consts::PI) * 1e6;
            if h.is_finite() {
                fc = fc.with(
                    Series::line("", vec![(FIT_F_MIN, h), (FIT_F_MAX, h)])
                        .with_color(RGBColor(120, 120, 120))
                        .with_size(1),
                );
            }
        }
    }
    fc.legend = plotters::prelude::SeriesLabelPosition::LowerLeft;
    fb.legend = plotters::prelude::SeriesLabelPosition::LowerLeft;
    vec![fb, fc]
}

/// Fig. 4d after the paper for the ordered packings: `<V_x^CM>` (mm/s) against `N`, one series
/// per family (`c = 1/N`, `0.5`, `1` along x, the vertical stack), error bars one standard error.
pub fn fig4d(families: &[(String, Vec<SizeDrift>)]) -> crate::util::plot::Figure {
    use crate::util::plot::{Figure, Series};
    let mut f = Figure::new(
        "Ordered packings: drift against size",
        "N",
        "<Vx_cm> (mm/s)",
    );
    f.h_lines.push(0.0);
    for (name, ds) in families {
        let mut ds = ds.clone();
        ds.sort_by_key(|d| d.modules);
        f = f.with(
            Series::line_scatter(
                name.clone(),
                ds.iter()
                    .map(|d| (d.modules as f64, d.mean * 1e3))
                    .collect(),
            )
            .with_y_err(ds.iter().map(|d| d.se * 1e3).collect()),
        );
    }
    f
}

// ---------------------------------------------------------------- the claim

/// `claim_scaling --help`: the runs, the checks, the sizes and the measured cost.
pub fn help() -> String {
    let o = ordered_sizes();
    format!(
        "Random packings: N modules (N x {MODULE_GRAINS} grains poured in an N x 32 mm period, the scenes \
         {SCENE_SUBDIR}/quasi2d_random_n<N>.toml), one pour seed per realization. Per run: <Vx_cm> with block \
         errors, sigma^2(Vx_cm), the Welch spectrum of Vx_cm (interval means every {} ms) and D = 2 pi L(0) of a \
         single Lorentzian fitted on [{FIT_F_MIN}, {FIT_F_MAX}] Hz (2 pi x the plateau when the fit leaves tau \
         undetermined with the knee above the band). N = {} by default, {} with --full (--modules).\n\n\
         Ordered packings: the {} module of the layout reading (--reading) replicated along x with c = 1/N, 0.5, 1 \
         (N = {} by default, {} with --full) and along z with a defect-free top module (N = {} by default, {} with \
         --full), with the structure probe, at Gamma {ORDERED_GAMMA}: the paper gives no Gamma for Fig. 4d, and \
         the rule ordered_gamma_rule (the first of {ORDERED_GAMMA_CANDIDATES:?} at which the reading's module \
         kept a median intact fraction >= {ORDERED_MIN_INTACT} in the committed layout exploration) picks it; \
         --ordered-gamma G runs another candidate (under <report>/ordered_gamma/<G>/). The ordered checks decide on \
         the drift over the intact parts of the windows.\n\n{}\n\nRandom part: {} Ordered part: {} \
         Measured: the default about 460 CPU-s (under 4 minutes on 2 idle cores); --full 360 runs, about 17-20 CPU \
         hours (the README's \"Full sweep estimate\"; run it sharded, experiments/slurm/claim_scaling.sh, \
         {SLURM_SHARDS} shards). --gammas sets the random packings' grid only; --seeds, --time, --transient and \
         --block apply to both parts; give a merge the same grid options as its shards. Another --reading than the \
         default writes under <report>/readings/<reading>/. {}",
        1e3 * super::run::SAMPLE_SECONDS,
        grid_text(&DEFAULT_MODULES),
        grid_text(&FULL_MODULES),
        ORDERED_LAYOUT.name().to_uppercase(),
        grid_text(&ORDERED_DEFAULT_X_MODULES),
        grid_text(&ORDERED_X_MODULES),
        grid_text(&ORDERED_DEFAULT_Z_MODULES),
        grid_text(&ORDERED_Z_MODULES),
        super::harness::checks_help(
            &random_checks(&[], &GAMMAS)
                .into_iter()
                .chain(ordered_checks(&[], &[]))
                .chain([stack_sliding(&[])])
                .collect::<Vec<_>>()
        ),
        sizes().help("pour seeds"),
        o.help("velocity seeds"),
        super::harness::resume_help(super::SCALING.runs_dir())
    )
}

/// A module grid for `--help`: `1, 2, 4`.
fn grid_text(n: &[usize]) -> String {
    n.iter()
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Write the scenes `scaling/quasi2d_random_n<N>.toml` of [`FULL_MODULES`] (`N > 1`) into
/// `scenes` from its base scene ([`module_scene_text`]); returns the paths written.
pub fn write_module_scenes(
    scenes: &std::path::Path,
) -> Result<Vec<std::path::PathBuf>, crate::study::error::StudyError> {
    use crate::study::error::StudyError;
    let cfg = super::harness::SweepConfig {
        scenes: scenes.to_path_buf(),
        ..Default::default()
    };
    let base = cfg.scene(BASE_SCENE)?;
    let mut out = Vec::new();
    for &n in FULL_MODULES.iter().filter(|&&n| n > 1) {
        let text = module_scene_text(&base, n).map_err(StudyError::Claim)?;
        let p = scenes.join(format!("{}.toml", scene_name(n)));
        crate::util::fs::write_atomic(&p, text.as_bytes())?;
        out.push(p);
    }
    Ok(out)
}

/// The module grids of a `claim_scaling` run; `None` takes the default's (or, with `--full`,
/// the full) grid.
#[derive(Debug, Clone, Default)]
pub struct Grid {
    /// Random packings: module counts ([`DEFAULT_MODULES`], [`FULL_MODULES`]).
    pub modules: Option<Vec<usize>>,
    /// Ordered rows along x ([`ORDERED_DEFAULT_X_MODULES`], [`ORDERED_X_MODULES`]).
    pub ordered_x: Option<Vec<usize>>,
    /// Ordered stacks along z ([`ORDERED_DEFAULT_Z_MODULES`], [`ORDERED_Z_MODULES`]).
    pub ordered_z: Option<Vec<usize>>,
    /// `Gamma` of the ordered part (`None`: [`ORDERED_GAMMA`], the rule's choice).
    pub ordered_gamma: Option<f64>,
}

/// The configuration with the report redirected for an ordered `Gamma` other than
/// [`ORDERED_GAMMA`]: `<report>/ordered_gamma/<Gamma>/`, so that another candidate never
/// overwrites the rule's results. Errors: a `Gamma` that is not finite and positive.
pub fn ordered_gamma_config(
    cfg: &super::harness::SweepConfig,
    gamma: Option<f64>,
) -> Result<super::harness::SweepConfig, crate::study::error::StudyError> {
    let mut c = cfg.clone();
    if let Some(g) = gamma {
        if !(g.is_finite() && g > 0.0) {
            return Err(crate::study::error::StudyError::Invalid {
                what: format!("--ordered-gamma {g}"),
                message: "must be a finite Gamma > 0 (the rule's default is 0.7; the paper's Fig. 4a-c use 1.25)"
                    .into(),
            });
        }
        if g != ORDERED_GAMMA {
            c.report = Some(cfg.report_root().join("ordered_gamma").join(format!("{g}")));
        }
    }
    Ok(c)
}

/// Run (or resume, or merge) `claim_scaling` on `grid`: load and check the random scenes, build
/// the ordered packings of the configured reading ([`ordered_setup`]), run both parts as one
/// sweep (so that `--shard`/`--merge` cover both), fit the spectra, decide, write
/// `<report>/claim_scaling/` (`<report>/readings/<reading>/claim_scaling/` for another reading
/// than [`super::ordered::DEFAULT_READING`]). `None` after a `--shard` slice.
pub fn claim_scaling(
    cfg: &super::harness::SweepConfig,
    grid: Grid,
    started: std::time::Instant,
) -> Result<Option<Verdict>, crate::study::error::StudyError> {
    use super::harness::{self, Finish};
    use crate::study::error::StudyError;
    let claim = &super::SCALING;
    let (_, cfg) = super::ordered::reading_config(cfg)?;
    let cfg = ordered_gamma_config(&cfg, grid.ordered_gamma)?;
    let cfg = &cfg;
    let plan = cfg.plan(&sizes())?;
    let modules = grid.modules.unwrap_or_else(|| {
        if cfg.full {
            FULL_MODULES.to_vec()
        } else {
            DEFAULT_MODULES.to_vec()
        }
    });
    if modules.contains(&0) {
        return Err(StudyError::Invalid {
            what: format!("--modules {modules:?}"),
            message: "module counts must be >= 1".into(),
        });
    }
    let base = cfg.scene(BASE_SCENE)?;
    let mut scenes = Vec::new();
    for &n in &modules {
        let s = cfg.scene(&scene_name(n))?;
        if s != random_modules(&base, n).map_err(StudyError::Claim)? {
            return Err(StudyError::Claim(format!(
                "{}.toml does not match the base scene scaled to N = {n}: regenerate with claim_scaling --write-scenes",
                scene_name(n)
            )));
        }
        scenes.push((label(n), s));
    }
    let ordered = ordered_setup(cfg, grid.ordered_x, grid.ordered_z, grid.ordered_gamma)?;
    if modules.is_empty() && ordered.is_none() {
        return Err(StudyError::Invalid {
            what: "--modules / --ordered-x / --ordered-z".into(),
            message: "every grid is empty: nothing to run".into(),
        });
    }
    let popts = psd_options(plan.timing.measure, plan.timing.sample);
    let mut members = harness::members(&scenes, &plan, |_| super::run::Probes {
        spectrum: Some(popts),
        ..Default::default()
    })?;
    let random_members = members.len();
    if let Some(o) = &ordered {
        members.extend(ordered_members(&o.runs, &o.plan)?);
    }
    eprintln!(
        "{}: {} runs: random N = {modules:?} x {} Gamma x {} pour seeds, {} s transient + {} s measured each \
         (Welch segments of {} samples){}",
        claim.binary,
        members.len(),
        plan.gammas.len(),
        plan.seeds.len(),
        plan.timing.transient,
        plan.timing.measure,
        popts.segment_len,
        ordered.as_ref().map_or(String::new(), |o| format!(
            "; ordered ({}, module {}): {} packings at Gamma {} x {} velocity seeds, {} s + {} s each",
            o.reading.name(),
            ORDERED_LAYOUT.name(),
            o.runs.len(),
            o.gamma,
            o.plan.seeds.len(),
            o.plan.timing.transient,
            o.plan.timing.measure
        ))
    );
    let Some((all, ran, reused)) =
        harness::run(&members, cfg, claim.runs_dir())?.into_complete(claim.binary)
    else {
        return Ok(None);
    };
    let results = &all[..random_members];
    let ordered_results = &all[random_members..];
    let fits = run_fits(results);
    let pts = size_points(results, &fits);
    let mut checks = if modules.is_empty() {
        Vec::new()
    } else {
        random_checks(&pts, &plan.gammas)
    };
    let settle = settle_seconds(&base);
    let run_wall: f64 = all.iter().map(|r| r.wall_seconds).sum();
    let o_plan = ordered.as_ref().map(|o| &o.plan);
    let o_runs: Vec<String> = ordered
        .as_ref()
        .map_or(Vec::new(), |o| o.runs.iter().map(|r| r.0.clone()).collect());
    let cpu_over_wall = if ran == all.len() && ran > 0 {
        harness::process_cpu_seconds().map(|c| c / run_wall)
    } else {
        previous_cpu_over_wall(&cfg.report_root(), &plan, &modules, o_plan, &o_runs)
    };
    let cost = costs(results, &plan.timing, settle, cpu_over_wall);
    let dir = cfg.report_dir(claim.binary);
    std::fs::create_dir_all(&dir)
        .map_err(|e| StudyError::Claim(format!("{}: {e}", dir.display())))?;
    let mut figures = if modules.is_empty() {
        Vec::new()
    } else {
        write_report_files(&dir, results, &fits, &pts, &plan.gammas).map_err(StudyError::Claim)?
    };
    let mut m = metrics(&modules, &pts, &fits, &popts, &cost, settle);
    m["cpu_over_run_wall"] = json!(cpu_over_wall);
    let mut tables = tables(&pts, &plan.gammas, &cost);
    if !modules.is_empty() {
        let sens = block_sensitivity(results, &fits, &plan.gammas);
        tables.push_str(&block_sensitivity_table(&sens));
        m["block_sensitivity"] = json!(sens);
    }
    let mut scenes_all = scenes.clone();
    if let Some(o) = &ordered {
        let opts = ordered_points(&o.families, ordered_results);
        let (rows, stack) = family_drifts(&opts, true);
        checks.extend(ordered_checks(&rows, &stack));
        checks.push(stack_sliding(&stack_fractions(&opts)));
        let (wrows, wstack) = family_drifts(&opts, false);
        let whole: Vec<serde_json::Value> = ordered_checks(&wrows, &wstack)
            .iter()
            .map(|c| json!({"name": c.name, "verdict": c.verdict, "value": c.value}))
            .collect();
        let ocost = ordered_costs(&o.runs, ordered_results, &o.plan.timing, cpu_over_wall);
        let full_runs = reading_families(
            &cfg.scene(super::layouts::BASE_SCENE)?,
            o.reading,
            &ORDERED_X_MODULES,
            &ORDERED_Z_MODULES,
        )
        .map(|f| ordered_runs(&f))
        .map_err(StudyError::Claim)?;
        let full_cpu =
            ordered_cost_estimate(&ocost, &full_runs, FULL_SEEDS, TRANSIENT, FULL_MEASURE);
        m["ordered"] = json!({
            "reading": o.reading.name(),
            "module_layout": ORDERED_LAYOUT.name(),
            "gamma": o.gamma,
            "gamma_rule": ORDERED_GAMMA == o.gamma,
            "plan": {"gammas": o.plan.gammas, "seeds": o.plan.seeds, "timing": o.plan.timing},
            "runs": o_runs,
            "points": opts,
            "whole_window_checks": whole,
            "cost_by_packing": ocost,
            "full_sweep_cpu_seconds_estimate": full_cpu,
            "full_sweep_packings": full_runs.len(),
            "full_sweep_estimate_note": format!(
                "CPU seconds of the ordered part of --full ({} packings: rows N = {ORDERED_X_MODULES:?}, stacks N = \
                 {ORDERED_Z_MODULES:?}; {FULL_SEEDS} seeds; settle + {TRANSIENT} + {FULL_MEASURE} simulated s per run) at the \
                 largest measured cost per grain and simulated second of this sweep's ordered packings",
                full_runs.len()),
        });
        let total = m["full_sweep_cpu_seconds_estimate"]
            .as_f64()
            .unwrap_or(f64::NAN)
            + full_cpu;
        m["full_sweep_cpu_seconds_estimate_total"] = json!(total);
        write_ordered_csv(&dir.join("ordered_points.csv"), &opts).map_err(StudyError::Claim)?;
        harness::write_runs_csv(&dir.join("ordered_runs.csv"), ordered_results)?;
        crate::util::plot::save_panels_png(
            &fig4d_panels(&opts),
            2,
            &dir.join("fig4d.png"),
            1500,
            600,
        )
        .map_err(|e| StudyError::Claim(e.to_string()))?;
        figures.push((
            "fig4d.png".into(),
            format!(
                "Fig. 4d after the paper: <Vx_cm> of the ordered packings (module {} of reading {}, Gamma {}) \
                 against N, rows along x at c = 1/N, 0.5, 1 and the stack along z (top module defect-free); left over the \
                 intact parts of the windows (the checks; sizes whose structure did not hold are missing), right over whole \
                 windows; error bars one standard error",
                ORDERED_LAYOUT.name(),
                o.reading.name(),
                o.gamma
            ),
        ));
        tables.push_str(&ordered_table(&opts, &ocost, o.gamma));
        let random_cpu = m["full_sweep_cpu_seconds_estimate"]
            .as_f64()
            .unwrap_or(f64::NAN);
        let full_members =
            FULL_MODULES.len() * GAMMAS.len() * FULL_SEEDS + full_runs.len() * FULL_SEEDS;
        tables.push_str(&format!(
            "\n## Full sweep estimate (from the costs above)\n\n`--full`: {full_members} runs; random part {:.1} CPU hours, \
             ordered part {:.1} CPU hours, total {:.1} CPU hours (one core per run; at the measured costs above, \
             per grain and simulated second of the largest random N and the costliest ordered packing). On the {SLURM_SHARDS} \
             shards of `experiments/slurm/claim_scaling.sh`: about {:.1} hours per shard on average.\n",
            random_cpu / 3600.0,
            full_cpu / 3600.0,
            (random_cpu + full_cpu) / 3600.0,
            (random_cpu + full_cpu) / 3600.0 / SLURM_SHARDS as f64
        ));
        scenes_all.extend(o.runs.iter().cloned());
    }
    harness::finish(
        cfg,
        Finish {
            claim,
            criterion: "overall = not_reproduced if any check is, else inconclusive if any is, else reproduced; \
                        the ordered checks decide on the intact parts of the windows (whole-window verdicts beside)",
            checks,
            metrics: m,
            assumptions: assumptions(&popts, ordered.as_ref().map(|o| (o.reading, o.gamma))),
            results: &all,
            plan: &plan,
            scenes: &scenes_all,
            started,
            ran,
            reused,
            figures,
            tables,
        },
    )
    .map(Some)
}

// ---------------------------------------------------------------- ordered families

/// Shards of the committed job-array script `experiments/slurm/claim_scaling.sh` (its `SHARDS`
/// and `--array=0-29`; `tests/scaling.rs` checks that they agree).
pub const SLURM_SHARDS: usize = 30;

/// Module counts of the ordered rows along x at full size (`c = 0.5` uses the even ones).
pub const ORDERED_X_MODULES: [usize; 5] = [1, 2, 4, 6, 8];
/// Module counts of the ordered stacks along z at full size (the paper's sliding statement is
/// about `N > 5`).
pub const ORDERED_Z_MODULES: [usize; 7] = [1, 2, 3, 4, 5, 6, 7];
/// Module counts of the ordered rows of the quick default.
pub const ORDERED_DEFAULT_X_MODULES: [usize; 3] = [1, 2, 4];
/// Module counts of the ordered stacks of the quick default.
pub const ORDERED_DEFAULT_Z_MODULES: [usize; 3] = [1, 2, 3];

/// The asymmetric module of the ordered size study: layout BL of the configured reading. The
/// paper does not name the layout of Fig. 4d; BL is the layout of Fig. 4a-c, the panels the
/// size-effect paragraph belongs to (its sliding statement refers to Fig. 4a). Fixed before
/// any ordered size run.
pub const ORDERED_LAYOUT: crate::model::lattice::Layout = crate::model::lattice::Layout::Bl;
/// The candidates for the ordered size study's `Gamma`, from the paper's value downwards: the
/// paper does not state Fig. 4d's `Gamma`; the panels the size-effect paragraph belongs to
/// (Fig. 4a-c) run BL at 1.25. The others are the layout exploration's survival grid below it
/// ([`super::layouts::SURVIVAL_GAMMAS`]).
pub const ORDERED_GAMMA_CANDIDATES: [f64; 3] = [1.25, 1.0, 0.7];
/// The rule's threshold: the module layout's median intact fraction of the measured window
/// over the exploration's seeds.
pub const ORDERED_MIN_INTACT: f64 = 0.5;

/// The rule that fixes the ordered size study's `Gamma`, on structure survival alone (never on
/// drift; written before any ordered size run at the chosen value): the first of
/// [`ORDERED_GAMMA_CANDIDATES`] (the paper's 1.25 first) at which the module layout
/// ([`ORDERED_LAYOUT`]) of `reading` kept a median intact fraction of at least
/// [`ORDERED_MIN_INTACT`] in the full layout exploration `table`; when none did, the smallest
/// candidate. A claim about a structure is tested only where the structure exists: at a
/// `Gamma` where the single module already dissolves, every size check would be decided on
/// nothing. Returns the choice and, per candidate, the median intact fraction found (`None`:
/// not in the table), for the report.
pub fn ordered_gamma_rule(
    table: &[super::layouts::Survival],
    reading: super::layouts::Candidate,
) -> (f64, Vec<(f64, Option<f64>)>) {
    let family = reading.family(ORDERED_LAYOUT);
    let found: Vec<(f64, Option<f64>)> = ORDERED_GAMMA_CANDIDATES
        .iter()
        .map(|&g| {
            let m = table
                .iter()
                .find(|r| r.family == family && (r.gamma - g).abs() < 1e-9)
                .map(|r| r.median_intact);
            (g, m)
        })
        .collect();
    let smallest = ORDERED_GAMMA_CANDIDATES
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let chosen = found
        .iter()
        .find(|(_, m)| m.is_some_and(|m| m >= ORDERED_MIN_INTACT))
        .map_or(smallest, |&(g, _)| g);
    (chosen, found)
}

/// `Gamma` of the ordered size study by default: [`ordered_gamma_rule`] applied to the
/// committed full layout exploration (`report/explore_layouts/summary.json`) gives 0.7 for
/// every reading (BL of every reading and preparation breaks within 0.15 s at 1.0 and 1.25;
/// `tests/scaling.rs` checks the constant against the committed table). `--ordered-gamma`
/// runs another candidate (its report goes under `<report>/ordered_gamma/<Gamma>/`), e.g. the
/// paper's 1.25. `--gammas` does not change it (it sets the random packings' grid).
pub const ORDERED_GAMMA: f64 = 0.7;
/// Measured time per ordered run of the quick default, s (the ordered claims' block of 1 s;
/// the fewest blocks whose intact part can count are [`super::rules::MIN_INTACT_SECONDS`]).
pub const ORDERED_DEFAULT_MEASURE: f64 = 5.0;
/// Block length of the ordered runs, s (the ordered claims').
pub const ORDERED_BLOCK: f64 = 1.0;

/// The sizes of the ordered part: one `Gamma` ([`ORDERED_GAMMA`]), [`DEFAULT_SEEDS`] velocity
/// seeds and [`ORDERED_DEFAULT_MEASURE`] s by default; [`FULL_SEEDS`] seeds and
/// [`FULL_MEASURE`] s (the issue's "at least 100 s") with `--full`; transient [`TRANSIENT`],
/// blocks of [`ORDERED_BLOCK`].
pub fn ordered_sizes() -> super::harness::Sizes {
    ordered_sizes_at(ORDERED_GAMMA)
}

/// [`ordered_sizes`] at another `Gamma` (`--ordered-gamma`).
pub fn ordered_sizes_at(gamma: f64) -> super::harness::Sizes {
    let timing = Timing {
        transient: TRANSIENT,
        measure: ORDERED_DEFAULT_MEASURE,
        block: ORDERED_BLOCK,
        sample: super::ordered::SAMPLE_SECONDS,
    };
    super::harness::Sizes {
        gammas: vec![gamma],
        seeds: DEFAULT_SEEDS,
        timing,
        full_gammas: vec![gamma],
        full_seeds: FULL_SEEDS,
        full_timing: Timing {
            measure: FULL_MEASURE,
            ..timing
        },
    }
}

/// How an ordered family is replicated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum OrderedKind {
    /// Side by side along x with a defect concentration.
    Row(crate::model::modules::Concentration),
    /// Stacked along z, top module defect-free.
    Stack,
}

impl OrderedKind {
    /// The family's name in tables and figures: `c = 1/N`, `c = 0.5`, `c = 1`, `stack`.
    pub fn name(self) -> &'static str {
        match self {
            OrderedKind::Row(c) => c.name(),
            OrderedKind::Stack => "stack (top module defect-free)",
        }
    }
}

/// One ordered packing of the size study: its family, `N`, the packing, its scene and the
/// label of the runs that measure it ([`packing_label`]: families that build the same packing
/// share their runs).
#[derive(Debug, Clone)]
pub struct OrderedFamily {
    /// `ord_<c1n|c05|c1>_n<N>` or `ord_stack_n<N>`.
    pub label: String,
    pub kind: OrderedKind,
    pub modules: usize,
    pub packing: ModulePacking,
    pub scene: Scene,
    /// The sweep label of the packing's runs ([`packing_label`]).
    pub run: String,
}

/// The sweep label of an ordered packing, from its modules' defects (`D` asymmetric, `F`
/// defect-free): `ord_x_<modules left to right>` for a row, `ord_z_<modules bottom to top>`
/// for a stack; a stack of one module is the row of one module (`ord_x_D`), the same packing.
/// Equal labels mean equal packings when the module is the same, so the row of two modules
/// with `c = 1/N` and the one with `c = 0.5` (`ord_x_DF`) run once.
pub fn packing_label(p: &ModulePacking) -> String {
    let pattern: String = p
        .defective
        .iter()
        .map(|&d| if d { 'D' } else { 'F' })
        .collect();
    if p.stacked && p.modules() > 1 {
        format!("ord_z_{pattern}")
    } else {
        format!("ord_x_{pattern}")
    }
}

/// The asymmetric module of a reading: its lattice shape and the vacancies of
/// [`ORDERED_LAYOUT`] under it.
pub fn reading_module(
    reading: super::layouts::Candidate,
) -> Result<crate::model::modules::Module, String> {
    let (rows, columns) = reading.reading.shape();
    crate::model::modules::Module::new(rows, columns, &reading.reading.vacancies(ORDERED_LAYOUT))
}

/// Every ordered packing of the size study for one module: rows of `x_modules` modules at
/// `c = 1/N, 0.5, 1` (`c = 0.5` only for even `N`) and stacks of `z_modules` modules, each as a
/// scene from the hexagonal one-module `base` ([`ordered_scene`]; the scene is named after its
/// [`packing_label`]).
pub fn ordered_families(
    base: &Scene,
    module: &crate::model::modules::Module,
    x_modules: &[usize],
    z_modules: &[usize],
) -> Result<Vec<OrderedFamily>, String> {
    use crate::model::modules::{row_with_concentration, stack_of_modules, Concentration};
    let mut out = Vec::new();
    let mut push = |label: String, kind, n, packing: ModulePacking| -> Result<(), String> {
        let run = packing_label(&packing);
        let scene = ordered_scene(base, &packing, module.rows, module.columns, &run)?;
        out.push(OrderedFamily {
            label,
            kind,
            modules: n,
            packing,
            scene,
            run,
        });
        Ok(())
    };
    for c in Concentration::ALL {
        for &n in x_modules {
            if c == Concentration::Half && n % 2 == 1 {
                continue;
            }
            let packing = row_with_concentration(module, n, c)?;
            push(
                format!("ord_{}_n{n}", c.key()),
                OrderedKind::Row(c),
                n,
                packing,
            )?;
        }
    }
    for &n in z_modules {
        let packing = stack_of_modules(module, n)?;
        push(format!("ord_stack_n{n}"), OrderedKind::Stack, n, packing)?;
    }
    Ok(out)
}

/// The ordered families of the configured reading: the module scene is
/// [`super::layouts::candidate_scene`] of [`ORDERED_LAYOUT`] on the FC base scene (the same
/// builder as the ordered claims' scenes: the reading's lattice, vacancies, x period and
/// preparation), replicated by [`ordered_families`].
pub fn reading_families(
    fc_base: &Scene,
    reading: super::layouts::Candidate,
    x_modules: &[usize],
    z_modules: &[usize],
) -> Result<Vec<OrderedFamily>, String> {
    let module_scene = super::layouts::candidate_scene(fc_base, reading, ORDERED_LAYOUT)?;
    let module = reading_module(reading)?;
    ordered_families(&module_scene, &module, x_modules, z_modules)
}

/// The distinct packings of `families`, each once, as `(run label, scene)` in order of first
/// appearance: the sweep's ordered families.
pub fn ordered_runs(families: &[OrderedFamily]) -> Vec<(String, Scene)> {
    let mut out: Vec<(String, Scene)> = Vec::new();
    for f in families {
        if !out.iter().any(|(l, _)| *l == f.run) {
            out.push((f.run.clone(), f.scene.clone()));
        }
    }
    out
}

/// The drift of one ordered family at one `N`, over whole windows and over the intact parts
/// of the windows ([`super::run::intact_point`]: `None` when fewer than
/// [`super::rules::MIN_INTACT_RUNS`] runs kept the structure for [`super::rules::MIN_INTACT_SECONDS`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OrderedPoint {
    /// The family label (`ord_c1n_n4`).
    pub label: String,
    pub kind: OrderedKind,
    pub modules: usize,
    pub grains: usize,
    /// The concentration built: asymmetric modules / N.
    pub concentration: f64,
    /// The runs' label ([`packing_label`]).
    pub run: String,
    /// Over the whole measured windows.
    pub whole: super::run::Point,
    /// Over the intact parts (the checks decide on these).
    pub intact: Option<super::run::Point>,
    /// Runs whose structure held for [`super::rules::MIN_INTACT_SECONDS`] ([`super::run::intact_estimate`]),
    /// also when they are too few for a point.
    #[serde(default)]
    pub intact_runs: usize,
    /// Mean over runs of the intact fraction of the measured window.
    pub intact_fraction: f64,
    /// Mean over the runs that counted it ([`counts_sliding`]) of the plate's `F_c` sliding
    /// fraction over the measured window (`None` when no run did or none had a contact).
    #[serde(default)]
    pub sliding_fraction: Option<f64>,
    /// Runs whose sliding fraction entered the mean.
    #[serde(default)]
    pub sliding_runs: usize,
}

/// The [`OrderedPoint`] of every family, from the sweep's results (runs of other labels are
/// ignored; a family without runs is left out).
pub fn ordered_points(families: &[OrderedFamily], results: &[RunResult]) -> Vec<OrderedPoint> {
    families
        .iter()
        .filter_map(|f| {
            let runs: Vec<&RunResult> = results.iter().filter(|r| r.label == f.run).collect();
            if runs.is_empty() {
                return None;
            }
            let fr: Vec<f64> = runs
                .iter()
                .map(|r| super::layouts::window_intact(r))
                .filter(|x| x.is_finite())
                .collect();
            let sl: Vec<f64> = runs
                .iter()
                .filter_map(|r| r.sliding.map(|s| s.fraction_fc))
                .filter(|x| x.is_finite())
                .collect();
            Some(OrderedPoint {
                label: f.label.clone(),
                kind: f.kind,
                modules: f.modules,
                grains: f.packing.grains(),
                concentration: f.packing.concentration(),
                run: f.run.clone(),
                whole: super::run::Point::from_runs(&runs),
                intact: super::run::intact_point(&runs),
                intact_runs: runs
                    .iter()
                    .filter(|r| super::run::intact_estimate(r).is_some())
                    .count(),
                intact_fraction: if fr.is_empty() {
                    f64::NAN
                } else {
                    stats::mean(&fr)
                },
                sliding_fraction: (!sl.is_empty()).then(|| stats::mean(&sl)),
                sliding_runs: sl.len(),
            })
        })
        .collect()
}

/// The drifts of every family against `N`, over the intact parts (`intact`) or the whole
/// windows: rows per concentration and the stack. A point without a value (no intact point)
/// is kept with `NaN`, so that a check on that family cannot decide on a shorter grid.
pub fn family_drifts(
    points: &[OrderedPoint],
    intact: bool,
) -> (
    Vec<(crate::model::modules::Concentration, Vec<SizeDrift>)>,
    Vec<SizeDrift>,
) {
    use crate::model::modules::Concentration;
    let drift = |p: &OrderedPoint| {
        let pt = if intact {
            p.intact.as_ref()
        } else {
            Some(&p.whole)
        };
        SizeDrift {
            modules: p.modules,
            mean: pt.map_or(f64::NAN, |q| q.mean),
            se: pt.map_or(f64::NAN, |q| q.se),
        }
    };
    let of = |k: OrderedKind| -> Vec<SizeDrift> {
        let mut v: Vec<SizeDrift> = points.iter().filter(|p| p.kind == k).map(drift).collect();
        v.sort_by_key(|d| d.modules);
        v
    };
    (
        Concentration::ALL
            .iter()
            .map(|&c| (c, of(OrderedKind::Row(c))))
            .collect(),
        of(OrderedKind::Stack),
    )
}

/// The ordered checks from the drifts of each family against `N`: `c = 1/N` decreasing,
/// `c = 0.5` and `c = 1` levelling off against the single defective module (the `N = 1` point
/// of `c = 1`), the stack decreasing. A family without points gives an inconclusive check.
pub fn ordered_checks(
    rows: &[(crate::model::modules::Concentration, Vec<SizeDrift>)],
    stack: &[SizeDrift],
) -> Vec<Check> {
    use crate::model::modules::Concentration;
    let get = |c: Concentration| {
        rows.iter()
            .find(|r| r.0 == c)
            .map(|r| r.1.clone())
            .unwrap_or_default()
    };
    let single = get(Concentration::All)
        .into_iter()
        .chain(get(Concentration::OneModule))
        .find(|d| d.modules == 1);
    let unknown = SizeDrift {
        modules: 1,
        mean: f64::NAN,
        se: f64::NAN,
    };
    let reference = single.unwrap_or(unknown);
    vec![
        ordered_decreasing(
            "ordered_c1n_weakens",
            "increasing the system size along x with a vanishing concentration of defects (c = 1/N) leads to the weakening of the drift",
            &get(Concentration::OneModule),
        ),
        ordered_levels_off(
            "ordered_c05_levels_off",
            "For finite defect concentration instead, we observe a non zero-asymptotic <Vx_cm> whose magnitude depends on c (c = 0.5)",
            &reference,
            &get(Concentration::Half),
        ),
        ordered_levels_off(
            "ordered_c1_levels_off",
            "For finite defect concentration instead, we observe a non zero-asymptotic <Vx_cm> whose magnitude depends on c (c = 1)",
            &reference,
            &get(Concentration::All),
        ),
        ordered_decreasing(
            "ordered_stack_suppressed",
            "Regarding the vertical size-scaling, we note that the drift is suppressed for large N",
            stack,
        ),
    ]
}

/// Measured cost of the runs of one ordered packing (as [`SizeCost`], keyed by run label).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OrderedCost {
    /// The runs' label ([`packing_label`]).
    pub run: String,
    pub runs: usize,
    pub grains: usize,
    /// Simulated seconds per run: settle + transient + measured window.
    pub simulated_seconds: f64,
    pub mean_wall_seconds: f64,
    /// `mean_wall_seconds / (grains * simulated_seconds)`, s.
    pub seconds_per_grain_second: f64,
    /// The same in CPU seconds (see [`SizeCost::cpu_seconds_per_grain_second`]).
    pub cpu_seconds_per_grain_second: f64,
}

/// Per ordered packing of `runs` (label, scene), the measured cost of its results.
pub fn ordered_costs(
    runs: &[(String, Scene)],
    results: &[RunResult],
    timing: &Timing,
    cpu_over_wall: Option<f64>,
) -> Vec<OrderedCost> {
    runs.iter()
        .filter_map(|(label, scene)| {
            let sel: Vec<&RunResult> = results.iter().filter(|r| r.label == *label).collect();
            let first = sel.first()?;
            let wall = stats::mean(&sel.iter().map(|r| r.wall_seconds).collect::<Vec<_>>());
            let sim = settle_seconds(scene) + timing.transient + first.measured;
            let per = wall / (first.grains as f64 * sim);
            Some(OrderedCost {
                run: label.clone(),
                runs: sel.len(),
                grains: first.grains,
                simulated_seconds: sim,
                mean_wall_seconds: wall,
                seconds_per_grain_second: per,
                cpu_seconds_per_grain_second: cpu_per_grain_second(
                    &sel,
                    cpu_over_wall,
                    wall,
                    first.grains as f64 * sim,
                ),
            })
        })
        .collect()
}

/// CPU seconds of the ordered part of a sweep over the packings `runs` with `seeds`
/// realizations of `transient + measure` s after each scene's settle, at the largest cost per
/// grain and simulated second measured over the packings of `measured` (CPU-based when known,
/// else wall-based): the stacks cost more per grain than the rows (the quick default: about
/// 7.6e-3 against 5.7e-3 CPU s), so the largest is the safe figure. `NaN` without a
/// measurement.
pub fn ordered_cost_estimate(
    measured: &[OrderedCost],
    runs: &[(String, Scene)],
    seeds: usize,
    transient: f64,
    measure: f64,
) -> f64 {
    let per = measured
        .iter()
        .map(|c| {
            if c.cpu_seconds_per_grain_second.is_finite() {
                c.cpu_seconds_per_grain_second
            } else {
                c.seconds_per_grain_second
            }
        })
        .filter(|x| x.is_finite())
        .fold(f64::NAN, f64::max);
    runs.iter()
        .map(|(_, s)| {
            let grains = match &s.particles {
                ParticlesSpec::Hexagonal(h) => {
                    h.rows * h.columns - h.vacancies.as_ref().map_or(0, |v| v.len())
                }
                _ => 0,
            };
            grains as f64 * (settle_seconds(s) + transient + measure)
        })
        .sum::<f64>()
        * seeds as f64
        * per
}

/// `ordered_points.csv`: one row per ordered family and `N`.
pub fn write_ordered_csv(path: &std::path::Path, points: &[OrderedPoint]) -> Result<(), String> {
    let f = |x: Option<f64>| x.map_or(String::new(), |v| v.to_string());
    let rows: Vec<Vec<String>> = points
        .iter()
        .map(|p| {
            vec![
                p.label.clone(),
                p.kind.name().to_string(),
                p.modules.to_string(),
                p.grains.to_string(),
                p.concentration.to_string(),
                p.run.clone(),
                p.whole.n.to_string(),
                p.whole.mean.to_string(),
                p.whole.se.to_string(),
                p.intact_runs.to_string(),
                f(p.intact.as_ref().map(|q| q.mean)),
                f(p.intact.as_ref().map(|q| q.se)),
                p.intact_fraction.to_string(),
                f(p.sliding_fraction),
                p.sliding_runs.to_string(),
            ]
        })
        .collect();
    crate::util::fs::write_csv_atomic(
        path,
        &[
            "family",
            "kind",
            "modules",
            "grains",
            "concentration",
            "run_label",
            "runs",
            "vx_mean_m_per_s",
            "vx_se",
            "intact_runs",
            "intact_vx_mean_m_per_s",
            "intact_vx_se",
            "mean_intact_fraction",
            "sliding_fraction_fc",
            "sliding_runs",
        ],
        &rows,
    )
    .map_err(|e| e.to_string())
}

/// Markdown table of the ordered points.
pub fn ordered_table(points: &[OrderedPoint], costs: &[OrderedCost], gamma: f64) -> String {
    let mut s = format!(
        "\n## Ordered packings (Gamma {gamma}, module {} of the reading)\n\n| family | N | grains | c | runs label | runs | <Vx_cm> whole windows (mm/s) | intact runs | <Vx_cm> intact parts (mm/s) | mean intact fraction | plate sliding fraction (F_c, mean over runs) |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
        ORDERED_LAYOUT.name()
    );
    for p in points {
        let intact = p
            .intact
            .as_ref()
            .map_or("- (too few intact runs)".to_string(), |q| {
                format!("{:.4} +- {:.4}", q.mean * 1e3, q.se * 1e3)
            });
        let sliding = match (p.sliding_fraction, counts_sliding(&p.run)) {
            (Some(f), _) => format!("{f:.2e} ({} runs)", p.sliding_runs),
            (None, true) => "- (no run counted it)".to_string(),
            (None, false) => "- (not counted)".to_string(),
        };
        s.push_str(&format!(
            "| {} | {} | {} | {:.3} | `{}` | {} | {:.4} +- {:.4} | {} | {} | {:.3} | {} |\n",
            p.kind.name(),
            p.modules,
            p.grains,
            p.concentration,
            p.run,
            p.whole.n,
            p.whole.mean * 1e3,
            p.whole.se * 1e3,
            p.intact_runs,
            intact,
            p.intact_fraction,
            sliding
        ));
    }
    s.push_str("\n## Cost of the ordered runs (measured)\n\n| runs label | grains | runs | simulated s per run | mean wall s per run | wall s per grain per simulated s | CPU s per grain per simulated s |\n|---|---|---|---|---|---|---|\n");
    for c in costs {
        s.push_str(&format!(
            "| `{}` | {} | {} | {:.1} | {:.1} | {:.3e} | {:.3e} |\n",
            c.run,
            c.grains,
            c.runs,
            c.simulated_seconds,
            c.mean_wall_seconds,
            c.seconds_per_grain_second,
            c.cpu_seconds_per_grain_second
        ));
    }
    s
}

/// Fig. 4d after the paper: `<V_x^CM>` against `N` per family, over the intact parts (left,
/// the points the checks use; a family's missing points are the sizes whose structure did not
/// hold, and its line breaks at them) and over whole windows (right).
pub fn fig4d_panels(points: &[OrderedPoint]) -> Vec<crate::util::plot::Figure> {
    let series = |intact: bool| -> Vec<(String, Vec<SizeDrift>)> {
        let (rows, stack) = family_drifts(points, intact);
        rows.into_iter()
            .map(|(c, v)| (format!("x, {}", c.name()), v))
            .chain(std::iter::once(("z stack".to_string(), stack)))
            .map(|(n, v)| {
                // a size without a point stays on the grid as NaN, so that its line breaks
                // there instead of joining its neighbours across it
                let v = v
                    .into_iter()
                    .map(|mut d| {
                        if !(d.mean.is_finite() && d.se.is_finite()) {
                            d.mean = f64::NAN;
                        }
                        d
                    })
                    .collect();
                (n, v)
            })
            .collect()
    };
    let intact = series(true);
    let none = intact
        .iter()
        .all(|(_, v)| v.iter().all(|d| d.mean.is_nan()));
    let mut a = fig4d(&intact);
    a.title = if none {
        "Intact parts of the windows (checks): no size kept its structure".into()
    } else {
        "Ordered packings, intact parts of the windows (checks)".into()
    };
    let mut b = fig4d(&series(false));
    b.title = "Ordered packings, whole windows".into();
    vec![a, b]
}

/// The ordered part of a `claim_scaling` sweep: the families of the reading, the distinct
/// packings run, and the plan.
#[derive(Debug, Clone)]
pub struct OrderedSetup {
    /// The reading the module follows.
    pub reading: super::layouts::Candidate,
    /// `Gamma` of every ordered run ([`ORDERED_GAMMA`] unless `--ordered-gamma`).
    pub gamma: f64,
    pub families: Vec<OrderedFamily>,
    /// The distinct packings, `(run label, scene)`.
    pub runs: Vec<(String, Scene)>,
    pub plan: super::harness::Plan,
}

/// The ordered part for `cfg` (its reading, default [`super::ordered::DEFAULT_READING`]; its
/// seed, time, transient and block overrides) at `gamma` (`None`: [`ORDERED_GAMMA`]) on the
/// module counts given (`None`: the default's or, with `cfg.full`, the full grid). `None`
/// when both grids are empty.
pub fn ordered_setup(
    cfg: &super::harness::SweepConfig,
    x_modules: Option<Vec<usize>>,
    z_modules: Option<Vec<usize>>,
    gamma: Option<f64>,
) -> Result<Option<OrderedSetup>, crate::study::error::StudyError> {
    use crate::study::error::StudyError;
    let reading =
        super::ordered::reading(cfg.reading.as_deref()).map_err(|m| StudyError::Invalid {
            what: "--reading".into(),
            message: m,
        })?;
    let pick = |given: Option<Vec<usize>>, full: &[usize], quick: &[usize]| {
        given.unwrap_or_else(|| if cfg.full { full } else { quick }.to_vec())
    };
    let x = pick(x_modules, &ORDERED_X_MODULES, &ORDERED_DEFAULT_X_MODULES);
    let z = pick(z_modules, &ORDERED_Z_MODULES, &ORDERED_DEFAULT_Z_MODULES);
    if x.is_empty() && z.is_empty() {
        return Ok(None);
    }
    if x.contains(&0) || z.contains(&0) {
        return Err(StudyError::Invalid {
            what: format!("--ordered-x {x:?} / --ordered-z {z:?}"),
            message: "module counts must be >= 1".into(),
        });
    }
    let ocfg = super::harness::SweepConfig {
        gammas: None,
        ..cfg.clone()
    };
    let gamma = gamma.unwrap_or(ORDERED_GAMMA);
    let plan = ocfg.plan(&ordered_sizes_at(gamma))?;
    let fc = cfg.scene(super::layouts::BASE_SCENE)?;
    let families = reading_families(&fc, reading, &x, &z).map_err(StudyError::Claim)?;
    let runs = ordered_runs(&families);
    Ok(Some(OrderedSetup {
        reading,
        gamma,
        families,
        runs,
        plan,
    }))
}
