//! A run's `D` from its spectrum: the single Lorentzian, or the plateau level when the knee lies above the band.

use super::*;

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
    estimate_d_in(spec, &fit_options())
}

/// [`estimate_d`]'s rule over the band of `opts` (the plateau test at `tau < 1/(2 pi f_max)`,
/// [`plateau_tau`] for the default band): the wide band of `d_minimum_gamma_0_7`
/// (`super::wide_band`) uses it with its own edge.
pub fn estimate_d_in(spec: &Spectrum, opts: &FitOptions) -> RunD {
    let f_max = opts.f_max.unwrap_or(0.5 / spec.dt);
    let plateau_tau = 1.0 / (2.0 * std::f64::consts::PI * f_max);
    let (lorentz, tau, error) = match fit_lorentzian(spec, opts) {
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
    let bins = band_bins(spec, opts);
    if tau < plateau_tau {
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
                "tau = {tau:e} s not constrained by the band and above {plateau_tau:e} s (no plateau)"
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
