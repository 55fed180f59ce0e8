//! The centre-of-mass velocity kept as a series for its power spectrum (SM "Size effects",
//! Fig. "SystemSize" b-c, main text Fig. 4e).
//!
//! # What is sampled
//!
//! [`CmVelocitySeries`] keeps, every `every` steps (`Delta = every dt` seconds), the mean of
//! `V_x^CM` over the sample interval just ended,
//!
//! `v_n = (X_cm(t_n) - X_cm(t_{n-1})) / Delta`,
//!
//! from the centre of mass unwrapped across the periodic boundary ([`super::centre_of_mass`]),
//! rather than the instantaneous `V_x^CM(t_n)`. Two reasons, fixed before any run:
//!
//! 1. `Delta sum_n v_n = X_cm(t_end) - X_cm(t_0)` exactly, so the series' `2 pi S(0)` is the
//!    diffusivity of the centre of mass's displacement (the paper's `D = lim <dx^2>/t`) with no
//!    discretization error at `f -> 0`, and `sum_n v_n e^{2 pi i f t_n} Delta` is the paper's
//!    `int V e^{2 pi i f t'} dt'` with `V` averaged over each interval.
//! 2. The interval mean is a boxcar filter, `|H(f)|^2 = sinc^2(pi f Delta)`, applied *before* the
//!    sampling: it suppresses the content above Nyquist that an instantaneous sample would fold
//!    into the fit band. At the claims' `Delta = 1.35e-3 s` (Nyquist 370 Hz) the driving
//!    harmonics at 700 and 800 Hz would alias to 40.7 and 59.3 Hz; the filter attenuates them by
//!    a factor 3.4e-3 and 5.4e-3 (in power).
//!
//! The price: below Nyquist the spectrum is multiplied by `sinc^2(pi f Delta) ~
//! 1 - (pi f Delta)^2 / 3` ([`boxcar_gain`]): 0.54 % low at 30 Hz, 1.5 % at 50 Hz for
//! `Delta = 1.35e-3 s`. A fit band that stops where this is negligible needs no correction.
//!
//! The series is kept in memory (8 bytes per sample: 0.6 MB for 100 s at 1.35 ms) and turned
//! into a Welch spectrum by [`CmVelocitySeries::spectrum`] with the paper's normalization
//! ([`crate::util::spectra::psd`]).

use super::{Frame, Observer};
use crate::engine::Simulation;
use crate::util::spectra::{psd, PsdOptions, SpectraError, Spectrum};
use std::f64::consts::PI;

/// `sinc^2(pi f Delta)`: the power gain at `f` (Hz) of the mean over a sample interval `Delta`
/// (s), which multiplies the spectrum of the series [`CmVelocitySeries`] keeps (module doc).
pub fn boxcar_gain(f: f64, delta: f64) -> f64 {
    let x = PI * f * delta;
    if x.abs() < 1e-8 {
        1.0
    } else {
        let s = x.sin() / x;
        s * s
    }
}

/// The highest frequency (Hz) at which the boxcar loss `1 - sinc^2(pi f Delta)` stays within
/// `tol` (a fraction), from the series `1 - sinc^2(x) = x^2/3 - 2 x^4/45 + ...`, solved by
/// bisection on the exact gain. `tol` in `(0, 0.5]`, `delta > 0` s.
pub fn boxcar_band_limit(delta: f64, tol: f64) -> f64 {
    // 1 - sinc^2 rises monotonically from 0 to 1 on [0, Nyquist] = [0, 1/(2 Delta)].
    let (mut lo, mut hi) = (0.0, 0.5 / delta);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if 1.0 - boxcar_gain(mid, delta) <= tol {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The mean of `V_x^CM` over each sample interval of `every` steps from the step it was
/// started at (module doc): `v_n = (X_cm(t_n) - X_cm(t_{n-1})) / (every dt)`, m/s.
pub struct CmVelocitySeries {
    origin: u64,
    every: u64,
    delta: f64,
    x_prev: f64,
    v: Vec<f64>,
}

impl CmVelocitySeries {
    /// Start at the simulation's current step, sampling every `every` steps (at least 1).
    pub fn start(sim: &Simulation, every: u64) -> CmVelocitySeries {
        let every = every.max(1);
        CmVelocitySeries {
            origin: sim.step,
            every,
            delta: every as f64 * sim.dt,
            x_prev: super::centre_of_mass(sim).0[0],
            v: Vec::new(),
        }
    }

    /// Sample interval `Delta = every dt`, s.
    pub fn sample_interval(&self) -> f64 {
        self.delta
    }

    /// The interval means so far, m/s.
    pub fn series(&self) -> &[f64] {
        &self.v
    }

    /// The first `n` interval means (all when `n` exceeds the count), m/s: the part inside a
    /// measured window that ends before the last sample.
    pub fn head(&self, n: usize) -> &[f64] {
        &self.v[..n.min(self.v.len())]
    }

    /// Welch spectrum of the first `n` samples in the paper's normalization
    /// ([`crate::util::spectra::psd`]; `psd` in m^2/s, so that `2 pi S(0)` is a diffusivity).
    pub fn spectrum(&self, n: usize, opts: &PsdOptions) -> Result<Spectrum, SpectraError> {
        psd(self.head(n), self.delta, opts)
    }
}

impl Observer for CmVelocitySeries {
    fn every(&self) -> u64 {
        self.every
    }
    fn origin(&self) -> u64 {
        self.origin
    }
    fn observe(&mut self, f: &Frame) {
        let x = f.cm().0[0];
        self.v.push((x - self.x_prev) / self.delta);
        self.x_prev = x;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boxcar_gain_and_band_limit() {
        assert_eq!(boxcar_gain(0.0, 1e-3), 1.0);
        let d = 1.35e-3;
        // the numbers quoted in the module doc
        assert!((1.0 - boxcar_gain(30.0, d) - 0.0054).abs() < 1e-4);
        assert!((1.0 - boxcar_gain(50.0, d) - 0.0149).abs() < 1e-4);
        assert!((boxcar_gain(700.0, d) - 3.35e-3).abs() < 1e-4);
        assert!((boxcar_gain(800.0, d) - 5.4e-3).abs() < 1e-4);
        // 1 % loss: x^2/3 = 0.01 to first order, i.e. f = sqrt(0.03)/(pi Delta) ~ 40.8 Hz
        let f = boxcar_band_limit(d, 0.01);
        assert!((1.0 - boxcar_gain(f, d) - 0.01).abs() < 1e-9);
        assert!((f - 0.03f64.sqrt() / (PI * d)).abs() < 0.3, "{f}");
    }
}
