//! Power spectral density of a sampled signal (the centre-of-mass velocity `V(t)`) and the
//! single-Lorentzian fit that estimates the diffusivity `D` of its fast component.
//!
//! Source: Plati & Puglisi, Supplemental Material, section "Size effects" (the equation for
//! `S(f)`, Fig. "SystemSize" b, c) and main text Fig. 4e.
//!
//! # Normalization (the paper's, derived)
//!
//! The paper defines, for `f` of either sign,
//!
//! `S(f) = lim_{t->inf} 1/(2 pi t) |int_0^t V(t') exp(2 pi i f t') dt'|^2`.
//!
//! With `C(s) = <V(t) V(t+s)>` (stationary, mean removed) the Wiener-Khinchin theorem gives
//! `S(f) = (1/2pi) int C(s) exp(2 pi i f s) ds`, even in `f`. At `f = 0`,
//! `2 pi S(0) = int C(s) ds = lim <[x(t) - x(0)]^2> / t` with `x = int V dt`.
//! For an Ornstein-Uhlenbeck velocity, `C(s) = <V^2> exp(-|s|/tau)`, so
//! `int C(s) exp(2 pi i f s) ds = 2 <V^2> tau / (1 + (2 pi f tau)^2)` and
//!
//! `S(f) = (D / 2pi) / (1 + (2 pi f tau)^2)` with `D = 2 <V^2> tau = lim <dx^2>/t`.
//!
//! So the paper's `D_i = 2 pi L_i(0)` is the mean-square displacement per unit time, i.e.
//! **twice** the Einstein coefficient `D_E = <V^2> tau` (`<dx^2> ~ 2 D_E t`). The OU convention
//! that yields `D_i` is `dV = -(V/tau) dt + (sqrt(D_i)/tau) dW` (stationary
//! `<V^2> = D_i / (2 tau)`). With the textbook convention `dV = -(V/tau) dt +
//! (sqrt(2 D_E)/tau) dW` one gets `S(f) = (D_E/pi) / (1 + (2 pi f tau)^2)`, i.e.
//! `2 pi S(0) = 2 D_E`. Everything in this module uses the paper's `D`.
//!
//! # Estimator
//!
//! Welch average over `K` segments of `L` samples (hop `H`, window `w_n`, `U = sum_n w_n^2`):
//!
//! `S_k = (1/K) sum_s dt / (2 pi U) |sum_{n<L} w_n x_{sH+n} exp(-2 pi i k n / L)|^2`,
//! `f_k = k / (L dt)`.
//!
//! For the rectangular window (`U = L`) this is the discretized definition above with
//! `t = L dt`; dividing by `U` instead of `L` is the window correction that keeps
//! `E[S_k] = sigma^2 dt / (2 pi)` *exactly* for sampled white noise of variance `sigma^2`,
//! for any window. Hence for white noise `D = 2 pi S(0) = sigma^2 dt` (which is also
//! `<dx^2>/t` of `x = dt sum V_n`).
//!
//! **One- vs two-sided:** only `f_k >= 0` (`k = 0 ..= L/2`) is returned, with the paper's
//! two-sided values (not doubled), so `D = 2 pi S(0)` holds as written and
//! `<V^2> = 2 pi int_{-inf}^{inf} S df = 4 pi int_0^{f_Nyquist} S df`.
//!
//! **Sampling (aliasing):** a series sampled at `dt` estimates the aliased spectrum
//! `sum_m S(f + m/dt)` (Poisson summation). For a sampled OU process this is the closed form
//! [`lorentzian_sampled`]; the plain [`lorentzian`] is accurate only for `f << 1/dt`.
//!
//! **Mean removal:** the paper's `S` keeps the drift: the slow component gives the `1/f^2`
//! rise below ~0.1 Hz and a non-zero mean gives a divergence at `f = 0`. By default
//! ([`MeanRemoval::Global`]) the mean over the whole series is subtracted first; with a constant
//! offset this changes only raw bins `k = 0` (rectangular) or `k = 0, 1` (periodic Hann), which
//! the fit never uses. [`MeanRemoval::PerSegment`] subtracts each segment's own mean.
//!
//! # Statistics of the estimate
//!
//! For a Gaussian process whose spectrum is smooth over a few `df = 1/(L dt)` ("locally
//! white"), the relative covariance of two raw bins `k, k'` of the Welch average is
//! `c(k - k') + c(k + k')` (the second term from the real-signal mirror `-k'`; it matters at
//! `k, k'` near `0` or Nyquist), with
//!
//! `c(d) = (1/K^2) sum_{j=-(K-1)}^{K-1} (K - |j|) rho_j(d)`,
//! `rho_j(d) = |sum_n w_n w_{n - jH} exp(-2 pi i d n / L)|^2 / U^2`
//!
//! (P. D. Welch, IEEE Trans. Audio Electroacoust. 15, 70 (1967)). A bin merging `m` raw bins (log binning)
//! has relative variance `v = (1/m^2) sum_{k,k' in bin} [c(k-k') + c(k+k')]`; its equivalent
//! number of averaged periodograms is `1/v`. With no overlap and the rectangular window
//! `v = 1/(K m)` exactly (`2/K` at `k = 0` and Nyquist). Hann without overlap: `v = 1/K` per
//! raw bin, `v -> (1 + 2 (4/9) + 2/36)/(K m) = 1.94/(K m)` for `m >> 1` merged bins (adjacent
//! Hann bins are correlated, `rho_0(1) = 4/9`, `rho_0(2) = 1/36`). Hann with 50 % overlap (the
//! default): `v ~ 1.055/K` per raw bin, `v -> ~2.1/(K m)`. The relative standard error of a
//! bin is `sqrt(v)`, i.e. `~ 1/sqrt(segments x bins merged)` up to these window factors.
//! (Checked by Monte Carlo, see `tests/spectra.rs`: over 200 OU realizations the fits'
//! standardized `chi^2` averages -0.01 +- 0.07 and the pulls of `D`, `tau` have standard
//! deviation 0.93-0.95 with the `chi^2`-scaled errors; 0.97-0.99 unscaled over 300.)

use nalgebra::{Matrix2, Vector2};
use rustfft::{num_complex::Complex, FftPlanner};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use thiserror::Error;

/// Default Welch segment length (samples). Resolution `df = 1/(L dt)`: 0.12 Hz at
/// `dt = 1e-3 s`, 0.09 Hz at `dt = 1.35e-3 s`; choose `L` so that `df` is a few times smaller
/// than the fit's `f_min` (paper: 0.1 Hz).
pub const DEFAULT_SEGMENT_LEN: usize = 8192;

/// Default overlap of consecutive Welch segments, as a fraction of the segment length
/// (50 %, the usual choice with the Hann window).
pub const DEFAULT_OVERLAP: f64 = 0.5;

/// Shortest accepted segment (samples).
pub const MIN_SEGMENT_LEN: usize = 16;

/// Largest raw-bin distance `d` for which the covariance table `c(d)` is kept (see the
/// module doc). For the Hann window `c(d)` vanishes beyond `d = 2` without overlap and decays
/// like `d^-6` with it (`c(4) = 0` to 4 digits at 50 %); for the rectangular window with 50 %
/// overlap it decays like `d^-2`, and the neglected tail `sum_{d > 256} c(d)` is below
/// `1e-4 c(0)`.
pub const LAG_REACH: usize = 256;

/// Lower edge of the fitted band (Hz): the paper fits only `f >~ 0.1 Hz`, above the `1/f^2`
/// part of the slow component (SM, "Size effects").
pub const DEFAULT_F_MIN: f64 = 0.1;

/// Driving frequency (Hz) whose harmonics are masked: 100 Hz in the paper's quasi-2D
/// simulations (the 200 Hz of the other geometries is a harmonic of it). SM Fig. "SystemSize"
/// c: "The peaks at f ~ 100 Hz are related to the period of the external driving".
pub const DEFAULT_DRIVE_FREQ: f64 = 100.0;

/// Half-width (Hz) of the band excluded around each harmonic `h f_drive`. A pure sinusoid
/// seen through the Hann window leaks `~ 1/(pi^2 d^6)` of its peak power at `d` bins, so a few
/// hertz are ample at `df ~ 0.1 Hz`; widen it for a broadened DEM peak.
pub const DEFAULT_MASK_HALF_WIDTH: f64 = 5.0;

/// Fewest bins a fit accepts: two parameters plus at least two degrees of freedom.
pub const MIN_FIT_BINS: usize = 4;

/// Default iteration limit of the Levenberg-Marquardt fit.
pub const DEFAULT_MAX_ITER: usize = 200;

/// Convergence: an accepted step changing `ln D` and `ln tau` by less than this (relative
/// change of `D`, `tau`) ends the iteration.
pub const STEP_TOL: f64 = 1e-10;

/// Convergence when no step decreases `chi^2` any more (damping at [`LAMBDA_MAX`]): accepted
/// if the undamped Gauss-Newton step is below this in `ln D`, `ln tau` (rounding level).
pub const STALL_STEP_TOL: f64 = 1e-6;

/// Initial Levenberg-Marquardt damping.
pub const LAMBDA_INIT: f64 = 1e-3;

/// Largest Levenberg-Marquardt damping before the iteration is declared stalled.
pub const LAMBDA_MAX: f64 = 1e12;

/// Factor by which the damping grows after a rejected step and shrinks after an accepted one.
pub const LAMBDA_FACTOR: f64 = 10.0;

/// A fit whose `sigma(ln tau)` exceeds this (tau uncertain by more than a factor `e`) is
/// flagged `tau_constrained = false`: the band then sees only the plateau (`tau` too short;
/// `D` is still the plateau) or only the `1/f^2` tail. A heuristic: the linearized error is
/// itself unreliable when the knee is outside the band.
pub const MAX_LN_TAU_ERR: f64 = 1.0;

/// Raw bins `k <= LOWEST_FIT_RAW_BIN` are never fitted: mean removal with the Hann window
/// changes `k = 0` and `k = 1`.
pub const LOWEST_FIT_RAW_BIN: usize = 1;

/// Errors of [`psd`] and [`fit_lorentzian`]; each names the bad value and the allowed range.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SpectraError {
    /// Not enough samples or bins.
    #[error("too few {what}: got {got}, need at least {need}")]
    TooFewPoints {
        /// What was counted (samples, bins in the band ...).
        what: String,
        /// How many there are.
        got: usize,
        /// How many are needed.
        need: usize,
    },
    /// A NaN or infinite input value.
    #[error("non-finite {what} at index {index}: {value} (must be finite)")]
    NonFinite {
        /// Which input.
        what: String,
        /// Index of the first bad value.
        index: usize,
        /// The bad value.
        value: f64,
    },
    /// A PSD bin in the fit band that is zero or negative, so that its logarithm is undefined.
    #[error("{what} at index {index} is {value}: must be > 0 to be fitted in log space")]
    NonPositive {
        /// Which value.
        what: String,
        /// Bin index in the spectrum.
        index: usize,
        /// The bad value.
        value: f64,
    },
    /// An option outside its allowed range.
    #[error("option `{name}` = {value}: allowed {allowed}")]
    InvalidOption {
        /// Option name.
        name: &'static str,
        /// The value given.
        value: String,
        /// The allowed range.
        allowed: &'static str,
    },
    /// The Levenberg-Marquardt fit did not converge.
    #[error(
        "Lorentzian fit did not converge after {iterations} iterations: {reason} (last D = {d:e}, \
         tau = {tau:e} s, chi2 = {chi2:e})"
    )]
    NoConvergence {
        /// Iterations performed.
        iterations: usize,
        /// Why it stopped.
        reason: String,
        /// Last accepted `D`.
        d: f64,
        /// Last accepted `tau` (s).
        tau: f64,
        /// Last accepted `chi^2`.
        chi2: f64,
    },
}

/// Window applied to each Welch segment before the FFT.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Window {
    /// `w_n = 1`. No leakage control: sidelobes fall as `d^-2` in power, so a strong low-
    /// frequency component (the drift) or the driving peak biases distant bins.
    Rectangular,
    /// Periodic ("DFT-even") Hann, `w_n = sin^2(pi n / L)`, `n = 0 .. L-1`. Power sidelobes
    /// fall as `d^-6`; a constant leaks only into `k = 0, 1`.
    Hann,
}

impl Window {
    /// The `len` window coefficients `w_n` (dimensionless).
    pub fn coefficients(self, len: usize) -> Vec<f64> {
        match self {
            Window::Rectangular => vec![1.0; len],
            Window::Hann => (0..len)
                .map(|n| {
                    let s = (PI * n as f64 / len as f64).sin();
                    s * s
                })
                .collect(),
        }
    }
}

/// Which mean is subtracted before the transform (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum MeanRemoval {
    /// Keep the data as they are (a non-zero mean then dominates raw bins `k = 0, 1`).
    None,
    /// Subtract the mean over the whole series (default).
    Global,
    /// Subtract each segment's own mean.
    PerSegment,
}

/// Options of [`psd`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PsdOptions {
    /// Welch segment length `L` (samples), `MIN_SEGMENT_LEN <= L <= samples.len()`; any
    /// length works, powers of two are fastest. Resolution `df = 1/(L dt)`.
    pub segment_len: usize,
    /// Overlap of consecutive segments as a fraction of `L`, `0 <= overlap < 1`; the hop is
    /// `H = max(1, round(L (1 - overlap)))`.
    pub overlap: f64,
    /// Segment window.
    pub window: Window,
    /// Mean-removal policy.
    pub mean_removal: MeanRemoval,
    /// `None`: one bin per FFT frequency. `Some(b)`: bin `k = 0` alone, then raw bins
    /// `k >= 1` merged into logarithmic bins `floor(b log10 k)` (`b` bins per decade,
    /// `b > 0`); each output bin is the arithmetic mean of its raw bins.
    pub log_bins_per_decade: Option<f64>,
}

impl Default for PsdOptions {
    fn default() -> Self {
        Self {
            segment_len: DEFAULT_SEGMENT_LEN,
            overlap: DEFAULT_OVERLAP,
            window: Window::Hann,
            mean_removal: MeanRemoval::Global,
            log_bins_per_decade: None,
        }
    }
}

/// Welch estimate of the paper's `S(f)` at `f >= 0` (two-sided values, see the module doc).
///
/// Bin `i` is the mean of raw FFT bins `k_first[i] .. k_first[i] + count[i]`, raw bin `k` at
/// `f_k = k df`. Units: `freq` in Hz, `psd` in `[V]^2 s` (`m^2/s` for `V` in m/s), so that
/// `2 pi psd` is a diffusivity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Spectrum {
    /// Sampling interval (s).
    pub dt: f64,
    /// Raw frequency spacing `df = 1/(L dt)` (Hz).
    pub df: f64,
    /// Segment length `L` (samples).
    pub segment_len: usize,
    /// Hop `H` between segment starts (samples).
    pub hop: usize,
    /// Number `K` of segments averaged.
    pub n_segments: usize,
    /// Samples covered by the segments (`(K-1) H + L`); later samples are unused.
    pub n_used: usize,
    /// Window used.
    pub window: Window,
    /// Mean removal used.
    pub mean_removal: MeanRemoval,
    /// Mean frequency of each bin (Hz).
    pub freq: Vec<f64>,
    /// Estimated `S` of each bin (`[V]^2 s`).
    pub psd: Vec<f64>,
    /// First raw FFT bin of each bin.
    pub k_first: Vec<usize>,
    /// Number of raw FFT bins merged in each bin.
    pub count: Vec<usize>,
    /// Relative variance `v = Var(S_hat)/S^2` of each bin (module doc); relative standard
    /// error `sqrt(v)`, equivalent number of averaged periodograms `1/v`.
    pub rel_var: Vec<f64>,
    /// Covariance table `c(d)`, `d = 0 ..= min(LAG_REACH, L/2)` (module doc); `1/c(0)` is the
    /// effective number of independent segments.
    pub lag_cov: Vec<f64>,
}

impl Spectrum {
    /// Number of bins.
    pub fn len(&self) -> usize {
        self.freq.len()
    }

    /// `true` if there are no bins.
    pub fn is_empty(&self) -> bool {
        self.freq.is_empty()
    }

    /// Nyquist frequency `1/(2 dt)` (Hz).
    pub fn nyquist(&self) -> f64 {
        0.5 / self.dt
    }

    /// Effective number of independent segments `1/c(0)` (`= K` without overlap).
    pub fn effective_segments(&self) -> f64 {
        1.0 / self.lag_cov[0]
    }

    /// Relative standard error `sqrt(v)` of bin `i` (dimensionless).
    pub fn rel_err(&self, i: usize) -> f64 {
        self.rel_var[i].sqrt()
    }

    /// Lowest and highest raw frequency `(k_first df, (k_first + count - 1) df)` of bin `i`
    /// (Hz).
    pub fn freq_range(&self, i: usize) -> (f64, f64) {
        let k0 = self.k_first[i];
        let k1 = k0 + self.count[i] - 1;
        (k0 as f64 * self.df, k1 as f64 * self.df)
    }

    /// Relative covariance `Cov(S_i, S_j) / (S_i S_j)` of bins `i`, `j` in the locally-white
    /// Gaussian approximation: `(1/(m_i m_j)) sum_{k in i, k' in j} [c(k-k') + c(k+k')]`
    /// (module doc). Equals `rel_var[i]` for `i == j`.
    pub fn rel_cov(&self, i: usize, j: usize) -> f64 {
        let (a0, a1) = (self.k_first[i], self.k_first[i] + self.count[i] - 1);
        let (b0, b1) = (self.k_first[j], self.k_first[j] + self.count[j] - 1);
        pair_cov_sum(&self.lag_cov, self.segment_len, a0, a1, b0, b1)
            / (self.count[i] as f64 * self.count[j] as f64)
    }
}

/// `sum_{k in [a0,a1], k' in [b0,b1]} [c(|k-k'|) + c(mirror(k+k'))]`, where `c` is zero beyond
/// the table and `mirror(s) = min(s, L - s)`.
fn pair_cov_sum(c: &[f64], len: usize, a0: usize, a1: usize, b0: usize, b1: usize) -> f64 {
    let reach = (c.len() - 1) as i64;
    let (a0, a1, b0, b1) = (a0 as i64, a1 as i64, b0 as i64, b1 as i64);
    let mut total = 0.0;
    // Difference term: pairs with k - k' = d.
    let d_lo = (a0 - b1).max(-reach);
    let d_hi = (a1 - b0).min(reach);
    for d in d_lo..=d_hi {
        let n = (a1.min(b1 + d) - a0.max(b0 + d) + 1).max(0);
        total += n as f64 * c[d.unsigned_abs() as usize];
    }
    // Mirror term: pairs with k + k' = s, contributing at s <= reach or L - s <= reach.
    let len = len as i64;
    let s_lo = a0 + b0;
    let s_hi = a1 + b1;
    let mut add_sum = |s_from: i64, s_to: i64| {
        for s in s_from.max(s_lo)..=s_to.min(s_hi) {
            let n = (a1.min(s - b0) - a0.max(s - b1) + 1).max(0);
            let m = s.min(len - s);
            if (0..=reach).contains(&m) {
                total += n as f64 * c[m as usize];
            }
        }
    };
    add_sum(0, reach);
    add_sum((len - reach).max(reach + 1), len);
    total
}

/// Welch estimate of the paper's `S(f) = lim 1/(2 pi t) |int_0^t V e^{2 pi i f t'} dt'|^2`
/// (SM "Size effects") from `samples` of `V` taken every `dt` seconds; see the module doc for
/// the normalization (`D = 2 pi S(0)`), window correction, mean removal and error model.
///
/// Errors: `dt` not finite and > 0, invalid options, a non-finite sample (its index is
/// named), fewer samples than `max(segment_len, MIN_SEGMENT_LEN)`.
pub fn psd(samples: &[f64], dt: f64, opts: &PsdOptions) -> Result<Spectrum, SpectraError> {
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(SpectraError::InvalidOption {
            name: "dt",
            value: format!("{dt:e}"),
            allowed: "finite and > 0 (s)",
        });
    }
    if opts.segment_len < MIN_SEGMENT_LEN {
        return Err(SpectraError::InvalidOption {
            name: "segment_len",
            value: opts.segment_len.to_string(),
            allowed: "at least MIN_SEGMENT_LEN = 16 samples",
        });
    }
    if !(opts.overlap >= 0.0 && opts.overlap < 1.0) {
        return Err(SpectraError::InvalidOption {
            name: "overlap",
            value: opts.overlap.to_string(),
            allowed: "0 <= overlap < 1",
        });
    }
    if let Some(b) = opts.log_bins_per_decade {
        if !(b > 0.0 && b.is_finite()) {
            return Err(SpectraError::InvalidOption {
                name: "log_bins_per_decade",
                value: b.to_string(),
                allowed: "finite and > 0",
            });
        }
    }
    if samples.len() < opts.segment_len {
        return Err(SpectraError::TooFewPoints {
            what: "samples (one segment at least)".into(),
            got: samples.len(),
            need: opts.segment_len,
        });
    }
    if let Some((index, &value)) = samples.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(SpectraError::NonFinite {
            what: "sample".into(),
            index,
            value,
        });
    }

    let len = opts.segment_len;
    let hop = ((len as f64 * (1.0 - opts.overlap)).round() as usize).clamp(1, len);
    let n_segments = 1 + (samples.len() - len) / hop;
    let n_used = (n_segments - 1) * hop + len;
    let w = opts.window.coefficients(len);
    let u: f64 = w.iter().map(|x| x * x).sum();

    let global_mean = match opts.mean_removal {
        MeanRemoval::Global => samples.iter().sum::<f64>() / samples.len() as f64,
        _ => 0.0,
    };
    let n_half = len / 2 + 1;
    let mut planner = FftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(len);
    let mut buf = vec![Complex::new(0.0, 0.0); len];
    let mut scratch = vec![Complex::new(0.0, 0.0); fft.get_inplace_scratch_len()];
    let mut acc = vec![0.0; n_half];
    for s in 0..n_segments {
        let seg = &samples[s * hop..s * hop + len];
        let m = match opts.mean_removal {
            MeanRemoval::PerSegment => seg.iter().sum::<f64>() / len as f64,
            _ => global_mean,
        };
        for (b, (&x, &wn)) in buf.iter_mut().zip(seg.iter().zip(&w)) {
            *b = Complex::new((x - m) * wn, 0.0);
        }
        fft.process_with_scratch(&mut buf, &mut scratch);
        for (a, b) in acc.iter_mut().zip(&buf) {
            *a += b.norm_sqr();
        }
    }
    let scale = dt / (2.0 * PI * u * n_segments as f64);
    let raw: Vec<f64> = acc.iter().map(|a| a * scale).collect();
    let lag_cov = lag_covariance(&w, hop, n_segments, &mut planner);
    let df = 1.0 / (len as f64 * dt);

    // Bin boundaries.
    let mut k_first = Vec::new();
    let mut count = Vec::new();
    match opts.log_bins_per_decade {
        None => {
            k_first.extend(0..n_half);
            count.resize(n_half, 1);
        }
        Some(b) => {
            k_first.push(0);
            count.push(1);
            let group = |k: usize| (b * (k as f64).log10() + 1e-9).floor() as i64;
            let mut k = 1;
            while k < n_half {
                let g = group(k);
                let start = k;
                while k < n_half && group(k) == g {
                    k += 1;
                }
                k_first.push(start);
                count.push(k - start);
            }
        }
    }
    let freq = k_first
        .iter()
        .zip(&count)
        .map(|(&k0, &m)| (k0 as f64 + 0.5 * (m as f64 - 1.0)) * df)
        .collect();
    let psd = k_first
        .iter()
        .zip(&count)
        .map(|(&k0, &m)| raw[k0..k0 + m].iter().sum::<f64>() / m as f64)
        .collect();
    let rel_var = k_first
        .iter()
        .zip(&count)
        .map(|(&k0, &m)| {
            pair_cov_sum(&lag_cov, len, k0, k0 + m - 1, k0, k0 + m - 1) / (m as f64 * m as f64)
        })
        .collect();
    Ok(Spectrum {
        dt,
        df,
        segment_len: len,
        hop,
        n_segments,
        n_used,
        window: opts.window,
        mean_removal: opts.mean_removal,
        freq,
        psd,
        k_first,
        count,
        rel_var,
        lag_cov,
    })
}

/// The table `c(d) = (1/K^2) sum_j (K - |j|) rho_j(d)`, `d = 0 ..= min(LAG_REACH, L/2)`, with
/// `rho_j(d) = |sum_n w_n w_{n-jH} e^{-2 pi i d n/L}|^2 / U^2` (module doc).
fn lag_covariance(w: &[f64], hop: usize, k: usize, planner: &mut FftPlanner<f64>) -> Vec<f64> {
    let len = w.len();
    let reach = LAG_REACH.min(len / 2);
    let u: f64 = w.iter().map(|x| x * x).sum();
    let fft = planner.plan_fft_forward(len);
    let mut c = vec![0.0; reach + 1];
    let mut buf = vec![Complex::new(0.0, 0.0); len];
    let mut j = 0;
    while j < k && j * hop < len {
        let shift = j * hop;
        for (n, b) in buf.iter_mut().enumerate() {
            let p = if n >= shift { w[n] * w[n - shift] } else { 0.0 };
            *b = Complex::new(p, 0.0);
        }
        fft.process(&mut buf);
        let weight = if j == 0 {
            k as f64
        } else {
            2.0 * (k - j) as f64
        };
        for (cd, b) in c.iter_mut().zip(&buf) {
            *cd += weight * b.norm_sqr() / (u * u);
        }
        j += 1;
    }
    let k2 = (k * k) as f64;
    c.iter_mut().for_each(|x| *x /= k2);
    c
}

/// Lorentzian of the paper (SM "Size effects"): `L(f) = (D / 2pi) / (1 + (2 pi f tau)^2)`,
/// the `S(f)` of a continuous-time OU velocity with `D = 2 <V^2> tau` (module doc).
/// Units: `f` Hz, `tau` s, `D` `[V]^2 s`; returns `[V]^2 s`.
pub fn lorentzian(f: f64, d: f64, tau: f64) -> f64 {
    let x = 2.0 * PI * f * tau;
    d / (2.0 * PI) / (1.0 + x * x)
}

/// Aliased Lorentzian `sum_m L(f + m/dt)`: what a series of the same OU process *sampled* at
/// `dt` has as its spectrum (the AR(1) spectrum of the exact discretization), in closed form
///
/// `(D / 2pi) (a/2) sinh(a) / (cosh(a) - cos(2 pi f dt))`, `a = dt / tau`.
///
/// It tends to [`lorentzian`] for `f, 1/tau << 1/dt`; its value at `f = 0` is
/// `(D/2pi) (a/2) coth(a/2)`, i.e. `D/2pi (1 + a^2/12 + ...)`.
/// Units as [`lorentzian`]; `dt` in s.
pub fn lorentzian_sampled(f: f64, d: f64, tau: f64, dt: f64) -> f64 {
    d * sampled_shape(f, tau, dt).0
}

/// `(h, dh/dln tau / h)` with `h = L/D` of the sampled Lorentzian, evaluated stably through
/// `u = e^{-a}`: `sinh a / (cosh a - cos th) = (1 - u^2) / (1 + u^2 - 2 u cos th)`.
fn sampled_shape(f: f64, tau: f64, dt: f64) -> (f64, f64) {
    let a = dt / tau;
    let u = (-a).exp();
    let one_m_u = -(-a).exp_m1();
    let one_m_u2 = -(-2.0 * a).exp_m1();
    let half_th = PI * f * dt;
    let s = half_th.sin();
    let q = one_m_u * one_m_u + 4.0 * u * s * s;
    let g = one_m_u2 / q;
    let h = 0.5 * a * g / (2.0 * PI);
    // d ln h / d a = 1/a + coth(a) - g;  d/d ln tau = -a d/da.
    let dlnh_da = 1.0 / a + (1.0 + u * u) / one_m_u2 - g;
    (h, -a * dlnh_da)
}

/// Lorentzian model fitted by [`fit_lorentzian`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum LorentzModel {
    /// [`lorentzian`], the paper's single Lorentzian `L_1(f)` (default). Biased at
    /// `f` approaching Nyquist because the data are aliased (relative excess
    /// `~ (1 + (2 pi f tau)^2) (dt/tau)^2 / 12` at `f << 1/dt`).
    Continuous,
    /// [`lorentzian_sampled`], exact for an OU process sampled at the spectrum's `dt`; same
    /// `D` and `tau`.
    Sampled,
}

impl LorentzModel {
    /// Model value at `f` (Hz) for `D`, `tau` (s), sampling `dt` (s) (ignored by
    /// `Continuous`).
    pub fn eval(self, f: f64, d: f64, tau: f64, dt: f64) -> f64 {
        match self {
            LorentzModel::Continuous => lorentzian(f, d, tau),
            LorentzModel::Sampled => lorentzian_sampled(f, d, tau, dt),
        }
    }

    /// `(h, dln h/dln tau)` with `h = L / D`.
    fn shape(self, f: f64, tau: f64, dt: f64) -> (f64, f64) {
        match self {
            LorentzModel::Continuous => {
                let x = 2.0 * PI * f * tau;
                let x2 = x * x;
                (1.0 / (2.0 * PI * (1.0 + x2)), -2.0 * x2 / (1.0 + x2))
            }
            LorentzModel::Sampled => sampled_shape(f, tau, dt),
        }
    }
}

/// Options of [`fit_lorentzian`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FitOptions {
    /// Lowest bin frequency fitted (Hz), `>= 0`; default [`DEFAULT_F_MIN`] = 0.1 Hz (paper).
    pub f_min: f64,
    /// Highest bin frequency fitted (Hz), `> f_min`; `None`: up to the last bin (Nyquist).
    pub f_max: Option<f64>,
    /// Driving frequency (Hz) whose harmonics `h f_drive`, `h = 1, 2, ...`, are masked;
    /// `None`: no mask. Default [`DEFAULT_DRIVE_FREQ`].
    pub drive_freq: Option<f64>,
    /// Half-width (Hz) of each masked band; a bin is dropped if its raw-frequency range meets
    /// `[h f_drive - w, h f_drive + w]`. Default [`DEFAULT_MASK_HALF_WIDTH`].
    pub mask_half_width: f64,
    /// Model fitted.
    pub model: LorentzModel,
    /// Iteration limit, `>= 1`.
    pub max_iter: usize,
    /// If `true`, a fit that does not converge is returned with `converged = false` instead
    /// of [`SpectraError::NoConvergence`].
    pub allow_unconverged: bool,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            f_min: DEFAULT_F_MIN,
            f_max: None,
            drive_freq: Some(DEFAULT_DRIVE_FREQ),
            mask_half_width: DEFAULT_MASK_HALF_WIDTH,
            model: LorentzModel::Continuous,
            max_iter: DEFAULT_MAX_ITER,
            allow_unconverged: false,
        }
    }
}

/// Result of [`fit_lorentzian`]: `S(f) ~ L(f) = (D/2pi) / (1 + (2 pi f tau)^2)` over the band,
/// `D = 2 pi L(0)` the paper's fast-component diffusivity (SM "Size effects").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LorentzFit {
    /// Model fitted.
    pub model: LorentzModel,
    /// `D = 2 pi L(0)` (`[V]^2 s`, m^2/s for `V` in m/s).
    pub d: f64,
    /// Standard error of `D` (`D sigma_{ln D}`).
    pub d_err: f64,
    /// Correlation time `tau` (s).
    pub tau: f64,
    /// Standard error of `tau` (`tau sigma_{ln tau}`).
    pub tau_err: f64,
    /// Covariance matrix of `(ln D, ln tau)` (after the `chi^2` scaling below).
    pub ln_cov: [[f64; 2]; 2],
    /// `chi^2 = sum_i (y_i - m_i)^2 / var_i` in log space (see [`fit_lorentzian`]).
    pub chi2: f64,
    /// Degrees of freedom `n_bins - 2`.
    pub dof: usize,
    /// `chi2 / dof`.
    pub chi2_per_dof: f64,
    /// `true` if the covariance was multiplied by `chi2_per_dof` (done when it is > 1).
    pub covariance_scaled: bool,
    /// Bins used.
    pub n_bins: usize,
    /// Indices (into the spectrum) of the bins used, ascending.
    pub bins: Vec<usize>,
    /// Bins in `[f_min, f_max]` dropped by the driving-frequency mask.
    pub n_masked: usize,
    /// Iterations performed.
    pub iterations: usize,
    /// Whether the iteration met the convergence criterion ([`STEP_TOL`], [`STALL_STEP_TOL`]).
    pub converged: bool,
    /// `sigma(ln tau) <= MAX_LN_TAU_ERR`: `tau` is determined by the band. When `false`, the
    /// band shows no knee; `D` is then meaningful only if the band is the plateau.
    pub tau_constrained: bool,
}

/// Weighted nonlinear least-squares fit of one Lorentzian to `spec` over
/// `f_min <= freq <= f_max`, excluding bins that meet the driving-harmonic masks and raw bins
/// `k <= LOWEST_FIT_RAW_BIN` (SM "Size effects": fit above ~0.1 Hz, `D = D_1 = 2 pi L_1(0)`).
///
/// Method: parameters `theta = (ln D, ln tau)`; data `y_i = ln S_i + v_i/2 + v_i^2/12` (the
/// bias of the log of a Gamma-distributed estimate with `1/v_i` equivalent periodograms,
/// `E ln = ln S + psi(n) - ln n`), variance `var_i = v_i + v_i^2/2 + v_i^3/6` (`psi'(n)`); model
/// `m_i = ln( mean_{k in bin i} L(f_k) )`. Levenberg-Marquardt on
/// `chi^2 = sum_i (y_i - m_i)^2 / var_i`, started from a linear fit of `1/S` against `f^2`.
///
/// Errors of the parameters: sandwich covariance `A^-1 B A^-1` with `A = J^T W J`,
/// `B = J^T W C W J`, `W = diag(1/var_i)`, `C` the covariance of the `y_i` including the
/// correlation of neighbouring bins ([`Spectrum::rel_cov`]); it equals `A^-1` for independent
/// bins. **Rule:** if `chi2/dof > 1` the covariance is multiplied by `chi2/dof` (Birge ratio),
/// otherwise left as is.
///
/// Errors: invalid options, fewer than [`MIN_FIT_BINS`] bins left, a non-positive or
/// non-finite PSD bin in the band, no convergence within `max_iter` iterations (unless
/// `allow_unconverged`) or a singular normal matrix (`tau` not constrained by the band).
pub fn fit_lorentzian(spec: &Spectrum, opts: &FitOptions) -> Result<LorentzFit, SpectraError> {
    validate_fit(spec, opts)?;
    let f_max = opts.f_max.unwrap_or(f64::INFINITY);
    let mut used = Vec::new();
    let mut n_masked = 0;
    for i in 0..spec.len() {
        let f = spec.freq[i];
        if f < opts.f_min || f > f_max || spec.k_first[i] <= LOWEST_FIT_RAW_BIN {
            continue;
        }
        if let Some(fd) = opts.drive_freq {
            let (lo, hi) = spec.freq_range(i);
            let h_lo = ((lo - opts.mask_half_width) / fd).ceil().max(1.0);
            if h_lo * fd - opts.mask_half_width <= hi {
                n_masked += 1;
                continue;
            }
        }
        used.push(i);
    }
    if used.len() < MIN_FIT_BINS {
        return Err(SpectraError::TooFewPoints {
            what: format!(
                "unmasked bins in the fit band [{} Hz, {} Hz] (df = {:e} Hz, {} masked)",
                opts.f_min, f_max, spec.df, n_masked
            ),
            got: used.len(),
            need: MIN_FIT_BINS,
        });
    }
    for &i in &used {
        let s = spec.psd[i];
        if !s.is_finite() {
            return Err(SpectraError::NonFinite {
                what: "psd bin in the fit band".into(),
                index: i,
                value: s,
            });
        }
        if !(s > 0.0) {
            return Err(SpectraError::NonPositive {
                what: "psd bin in the fit band".into(),
                index: i,
                value: s,
            });
        }
        if !(spec.rel_var[i] > 0.0 && spec.rel_var[i].is_finite()) {
            return Err(SpectraError::NonFinite {
                what: "rel_var of a psd bin in the fit band".into(),
                index: i,
                value: spec.rel_var[i],
            });
        }
    }
    let y: Vec<f64> = used
        .iter()
        .map(|&i| {
            let v = spec.rel_var[i];
            spec.psd[i].ln() + v / 2.0 + v * v / 12.0
        })
        .collect();
    let var: Vec<f64> = used
        .iter()
        .map(|&i| {
            let v = spec.rel_var[i];
            v + v * v / 2.0 + v * v * v / 6.0
        })
        .collect();
    let problem = Problem {
        spec,
        model: opts.model,
        used: &used,
        y: &y,
        var: &var,
    };

    let mut theta = initial_guess(spec, &used);
    let mut cur = problem.eval(theta);
    if !cur.chi2.is_finite() {
        return Err(no_convergence(
            0,
            "non-finite chi2 at the starting point",
            theta,
            cur.chi2,
        ));
    }
    let mut lambda = LAMBDA_INIT;
    let mut converged = false;
    let mut iterations = 0;
    let mut reason = String::from("iteration limit reached");
    while iterations < opts.max_iter {
        iterations += 1;
        let mut a = cur.jtj;
        let floor = 1e-12 * (a[(0, 0)] + a[(1, 1)]);
        for d in 0..2 {
            a[(d, d)] += lambda * a[(d, d)].max(floor);
        }
        let step = a.try_inverse().map(|inv| inv * cur.jtr);
        let trial = step.map(|s| (s, problem.eval(theta + s)));
        match trial {
            Some((s, t)) if t.chi2.is_finite() && t.chi2 <= cur.chi2 => {
                theta += s;
                cur = t;
                lambda = (lambda / LAMBDA_FACTOR).max(1e-15);
                if s.amax() < STEP_TOL {
                    converged = true;
                    break;
                }
            }
            _ => {
                lambda *= LAMBDA_FACTOR;
                if lambda > LAMBDA_MAX {
                    let gn = cur.jtj.try_inverse().map(|inv| inv * cur.jtr);
                    match gn {
                        Some(g) if g.amax() < STALL_STEP_TOL => converged = true,
                        _ => reason = format!("no step decreases chi2 (damping {lambda:e})"),
                    }
                    break;
                }
            }
        }
    }
    if !converged && !opts.allow_unconverged {
        return Err(no_convergence(iterations, &reason, theta, cur.chi2));
    }

    let Some(a_inv) = cur.jtj.try_inverse() else {
        return Err(no_convergence(
            iterations,
            "singular normal matrix: tau is not constrained by the band",
            theta,
            cur.chi2,
        ));
    };
    let b = problem.middle(&cur.jac);
    let mut cov = a_inv * b * a_inv;
    let n_bins = used.len();
    let dof = n_bins - 2;
    let chi2_per_dof = cur.chi2 / dof as f64;
    let covariance_scaled = chi2_per_dof > 1.0;
    if covariance_scaled {
        cov *= chi2_per_dof;
    }
    if !(cov[(0, 0)] >= 0.0 && cov[(1, 1)] >= 0.0 && cov.iter().all(|x| x.is_finite())) {
        return Err(no_convergence(
            iterations,
            "non-finite or negative parameter variance",
            theta,
            cur.chi2,
        ));
    }
    let d = theta[0].exp();
    let tau = theta[1].exp();
    Ok(LorentzFit {
        model: opts.model,
        d,
        d_err: d * cov[(0, 0)].sqrt(),
        tau,
        tau_err: tau * cov[(1, 1)].sqrt(),
        ln_cov: [[cov[(0, 0)], cov[(0, 1)]], [cov[(1, 0)], cov[(1, 1)]]],
        chi2: cur.chi2,
        dof,
        chi2_per_dof,
        covariance_scaled,
        n_bins,
        bins: used.clone(),
        n_masked,
        iterations,
        converged,
        tau_constrained: cov[(1, 1)].sqrt() <= MAX_LN_TAU_ERR,
    })
}

fn no_convergence(iterations: usize, reason: &str, theta: Vector2<f64>, chi2: f64) -> SpectraError {
    SpectraError::NoConvergence {
        iterations,
        reason: reason.to_string(),
        d: theta[0].exp(),
        tau: theta[1].exp(),
        chi2,
    }
}

fn validate_fit(spec: &Spectrum, opts: &FitOptions) -> Result<(), SpectraError> {
    let n = spec.len();
    let consistent = spec.psd.len() == n
        && spec.k_first.len() == n
        && spec.count.len() == n
        && spec.rel_var.len() == n
        && spec.count.iter().all(|&m| m >= 1)
        && !spec.lag_cov.is_empty()
        && spec.dt > 0.0
        && spec.dt.is_finite()
        && spec.df > 0.0
        && spec.df.is_finite();
    if !consistent {
        return Err(SpectraError::InvalidOption {
            name: "spec",
            value: format!("{n} bins"),
            allowed: "a Spectrum as built by psd (equal-length bin vectors, count >= 1, dt > 0)",
        });
    }
    if !(opts.f_min >= 0.0 && opts.f_min.is_finite()) {
        return Err(SpectraError::InvalidOption {
            name: "f_min",
            value: opts.f_min.to_string(),
            allowed: "finite and >= 0 (Hz)",
        });
    }
    if let Some(f_max) = opts.f_max {
        if !(f_max > opts.f_min) {
            return Err(SpectraError::InvalidOption {
                name: "f_max",
                value: f_max.to_string(),
                allowed: "> f_min (Hz)",
            });
        }
    }
    if let Some(fd) = opts.drive_freq {
        if !(fd > 0.0 && fd.is_finite()) {
            return Err(SpectraError::InvalidOption {
                name: "drive_freq",
                value: fd.to_string(),
                allowed: "finite and > 0 (Hz), or None",
            });
        }
    }
    if !(opts.mask_half_width >= 0.0 && opts.mask_half_width.is_finite()) {
        return Err(SpectraError::InvalidOption {
            name: "mask_half_width",
            value: opts.mask_half_width.to_string(),
            allowed: "finite and >= 0 (Hz)",
        });
    }
    if opts.max_iter == 0 {
        return Err(SpectraError::InvalidOption {
            name: "max_iter",
            value: "0".into(),
            allowed: ">= 1",
        });
    }
    Ok(())
}

/// Start of the iteration: weighted linear fit of `1/S = (2pi/D) (1 + (2 pi tau)^2 f^2)`
/// against `f^2` (weights `S^2 / v`), falling back to the band's plateau and middle.
fn initial_guess(spec: &Spectrum, used: &[usize]) -> Vector2<f64> {
    let (mut sw, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for &i in used {
        let x = spec.freq[i] * spec.freq[i];
        let yv = 1.0 / spec.psd[i];
        let w = spec.psd[i] * spec.psd[i] / spec.rel_var[i];
        sw += w;
        sx += w * x;
        sy += w * yv;
        sxx += w * x * x;
        sxy += w * x * yv;
    }
    let det = sw * sxx - sx * sx;
    let alpha = (sxx * sy - sx * sxy) / det;
    let beta = (sw * sxy - sx * sy) / det;
    let f_mid = spec.freq[used[used.len() / 2]];
    let (d0, tau0) = if alpha > 0.0 && beta > 0.0 && alpha.is_finite() && beta.is_finite() {
        (2.0 * PI / alpha, (beta / alpha).sqrt() / (2.0 * PI))
    } else {
        (2.0 * PI * spec.psd[used[0]], 1.0 / (2.0 * PI * f_mid))
    };
    Vector2::new(d0.ln(), tau0.ln())
}

struct Problem<'a> {
    spec: &'a Spectrum,
    model: LorentzModel,
    used: &'a [usize],
    y: &'a [f64],
    var: &'a [f64],
}

struct Eval {
    chi2: f64,
    jtj: Matrix2<f64>,
    jtr: Vector2<f64>,
    jac: Vec<Vector2<f64>>,
}

impl Problem<'_> {
    /// `chi^2`, `J^T W J`, `J^T W r` (`r = y - m`) and the rows of `J` at `theta`.
    fn eval(&self, theta: Vector2<f64>) -> Eval {
        let tau = theta[1].exp();
        let mut chi2 = 0.0;
        let mut jtj = Matrix2::zeros();
        let mut jtr = Vector2::zeros();
        let mut jac = Vec::with_capacity(self.used.len());
        for (idx, &i) in self.used.iter().enumerate() {
            let k0 = self.spec.k_first[i];
            let (mut hs, mut dhs) = (0.0, 0.0);
            for k in k0..k0 + self.spec.count[i] {
                let (h, dlnh) = self.model.shape(k as f64 * self.spec.df, tau, self.spec.dt);
                hs += h;
                dhs += h * dlnh;
            }
            let m = theta[0] + (hs / self.spec.count[i] as f64).ln();
            let row = Vector2::new(1.0, dhs / hs);
            let r = self.y[idx] - m;
            let w = 1.0 / self.var[idx];
            chi2 += w * r * r;
            jtj += w * row * row.transpose();
            jtr += w * r * row;
            jac.push(row);
        }
        Eval {
            chi2,
            jtj,
            jtr,
            jac,
        }
    }

    /// `B = J^T W C W J` with `C_ii = var_i`, `C_ij = rel_cov(i, j)` for bins within
    /// [`LAG_REACH`] raw bins.
    fn middle(&self, jac: &[Vector2<f64>]) -> Matrix2<f64> {
        let reach = self.spec.lag_cov.len() - 1;
        let mut b = Matrix2::zeros();
        for a in 0..self.used.len() {
            let wa = 1.0 / self.var[a];
            b += wa * wa * self.var[a] * jac[a] * jac[a].transpose();
            let ia = self.used[a];
            let a_end = self.spec.k_first[ia] + self.spec.count[ia] - 1;
            for c in a + 1..self.used.len() {
                let ic = self.used[c];
                if self.spec.k_first[ic] > a_end + reach {
                    break;
                }
                let cov = self.spec.rel_cov(ia, ic);
                let wc = 1.0 / self.var[c];
                let term = wa * wc * cov * jac[a] * jac[c].transpose();
                b += term + term.transpose();
            }
        }
        b
    }
}
