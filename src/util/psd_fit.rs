//! Fits on Welch spectra ([`crate::util::spectra::Spectrum`]) beside the Lorentzian of
//! [`crate::util::spectra::fit_lorentzian`]: the level of a flat band (the `tau -> 0` limit),
//! the bins a fit uses, and the mean of spectra of equal binning.

use crate::util::spectra::{FitOptions, Spectrum};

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
