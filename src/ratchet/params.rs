//! Parameters of the stick-slip ratchet model and of a run, read from TOML and validated.
//!
//! Defaults are the supplement's Fig. 4 caption values (Plati & Puglisi, SM section "A
//! stick-slip ratchet model"): `k = 1 s^-2`, `gamma = 1 s`, `f = 2 s^-1`, `1/gamma_u = 500`,
//! `M = 10`, `F* = 1`. `epsilon`, `A_x` and `D` are swept by the experiments.

use serde::{Deserialize, Serialize};
use std::path::Path;

/// Caption value: stiffness scale `k` (s^-2).
pub const CAPTION_K: f64 = 1.0;
/// Caption value: mobility of the lower variable enters as `1/gamma`, `gamma` (s).
pub const CAPTION_GAMMA: f64 = 1.0;
/// Caption value: driving frequency `f` (s^-1).
pub const CAPTION_F: f64 = 2.0;
/// Caption value: mobility of the upper variable `1/gamma_u` (the caption writes "500 s").
pub const CAPTION_INV_GAMMA_U: f64 = 500.0;
/// Caption value: low-strain ratio `M` (dimensionless, `M > max(1 + eps, 1 - eps)`).
pub const CAPTION_M: f64 = 10.0;
/// Caption value: force threshold `F*` (force per mobility; same units as `A_x`).
pub const CAPTION_F_STAR: f64 = 1.0;

/// Physical parameters of Eqs. (modeltot) of the supplement.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModelParams {
    /// Stiffness scale `k` (s^-2).
    pub k: f64,
    /// `gamma` (s): the lower variable's mobility is `1/gamma`.
    pub gamma: f64,
    /// Driving frequency `f` (s^-1) of `A_x cos(2 pi f t)`.
    pub f: f64,
    /// `1/gamma_u`: the upper variable's mobility while slipping.
    pub inv_gamma_u: f64,
    /// `M`: the low-strain region is `|dx| < gamma F* / (M k)`.
    pub m: f64,
    /// `F*`: the high-strain region is `K(dx) dx / gamma > F*` on either side.
    pub f_star: f64,
    /// Asymmetry `epsilon` of `K(dx) = [1 + sign(dx) eps] k`, `-1 < eps < 1`.
    pub epsilon: f64,
    /// Driving amplitude `A_x` (length / s).
    pub a_x: f64,
    /// Noise intensity `D` (length^2 / s) of `sqrt(2 D) eta(t)`.
    pub noise_d: f64,
}

impl Default for ModelParams {
    fn default() -> Self {
        Self {
            k: CAPTION_K,
            gamma: CAPTION_GAMMA,
            f: CAPTION_F,
            inv_gamma_u: CAPTION_INV_GAMMA_U,
            m: CAPTION_M,
            f_star: CAPTION_F_STAR,
            epsilon: 0.5,
            a_x: 20.0,
            noise_d: 0.0,
        }
    }
}

/// Which integrator to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorKind {
    /// Fixed-step Euler–Maruyama; stick/slip switched at the end of each step.
    Euler,
    /// Euler–Maruyama with every switch (thresholds and `dx = 0`) located inside the step.
    EulerEvents,
    /// Exact piecewise closed-form solution with root-found switch times (`D = 0` only).
    Exact,
    /// `Exact` when `D = 0`, `EulerEvents` otherwise.
    Auto,
}

/// Time discretisation and observation settings of one run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunParams {
    /// Total simulated time `T` (s), starting at `t = 0`.
    pub t_total: f64,
    /// Transient `T0` (s) discarded before measuring.
    pub t_transient: f64,
    /// Time step `dt` (s) of the Euler schemes.
    pub dt: f64,
    /// Largest interval (s) between the sign checks that bracket switches in the `exact`
    /// integrator (capped at `1/(8 f)`; the sampling grid is always a check point).
    pub exact_check_dt: f64,
    /// Sampling interval `h` (s) of `x_u` for the SNR (`dx_u/dt` is sampled as
    /// `(x_u(t + h) - x_u(t)) / h` on the grid `t = T0 + j h`).
    pub sample_dt: f64,
    /// Block length (s) for the time-block standard error of the drift of one run.
    pub block_seconds: f64,
    /// Base seed of the noise (realization `r` uses PCG stream `r`).
    pub seed: u64,
    /// Independent noise realizations per parameter point when `D > 0`.
    pub realizations: usize,
    /// Integrator.
    pub integrator: IntegratorKind,
}

impl Default for RunParams {
    fn default() -> Self {
        Self {
            t_total: 200.0,
            t_transient: 20.0,
            dt: 1e-4,
            exact_check_dt: 0.025,
            sample_dt: 0.025,
            block_seconds: 10.0,
            seed: 20220,
            realizations: 4,
            integrator: IntegratorKind::Auto,
        }
    }
}

/// A parameter file: `[model]` and `[run]` tables (both optional, defaults as above).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ParamFile {
    /// Model parameters.
    pub model: ModelParams,
    /// Run parameters.
    pub run: RunParams,
}

/// Invalid parameters or an unreadable parameter file.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ParamError {
    /// A field is outside its allowed range.
    #[error("{origin}: field `{field}` = {value} is invalid; allowed: {allowed}")]
    OutOfRange {
        /// Where the value came from (file path, `command line` or `defaults`).
        origin: String,
        /// Dotted field path, e.g. `model.epsilon`.
        field: String,
        /// The offending value.
        value: String,
        /// The allowed range.
        allowed: String,
    },
    /// The file could not be read.
    #[error("cannot read parameter file `{path}`: {message}")]
    Io {
        /// File path.
        path: String,
        /// OS error.
        message: String,
    },
    /// The TOML is malformed or has unknown/mistyped fields.
    #[error("parameter file `{path}`: {message}")]
    Parse {
        /// File path.
        path: String,
        /// Parser message (names the field and the line).
        message: String,
    },
}

impl ParamFile {
    /// Read and parse a TOML parameter file (not yet validated: call [`ParamFile::validate`]
    /// after applying command-line overrides).
    pub fn from_path(path: &Path) -> Result<Self, ParamError> {
        let text = std::fs::read_to_string(path).map_err(|e| ParamError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// Parse TOML text; `origin` names the source in error messages.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, ParamError> {
        toml::from_str(text).map_err(|e| ParamError::Parse {
            path: origin.to_string(),
            message: e.to_string().trim_end().to_string(),
        })
    }

    /// Check every field; `origin` names the source in error messages.
    pub fn validate(&self, origin: &str) -> Result<(), ParamError> {
        self.model.validate(origin)?;
        self.run.validate(origin, self.model.f)
    }
}

fn bad(origin: &str, field: &str, value: impl ToString, allowed: &str) -> ParamError {
    ParamError::OutOfRange {
        origin: origin.to_string(),
        field: field.to_string(),
        value: value.to_string(),
        allowed: allowed.to_string(),
    }
}

fn positive(origin: &str, field: &str, v: f64) -> Result<(), ParamError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(bad(origin, field, v, "finite and > 0"))
    }
}

/// `true` if `a / b` is within `1e-9` of a positive integer.
pub fn is_multiple(a: f64, b: f64) -> bool {
    let r = a / b;
    r.round() >= 1.0 && (r - r.round()).abs() < 1e-9 * r.max(1.0)
}

impl ModelParams {
    /// Check ranges (the supplement requires `-1 < eps < 1` and `M > max(1 + eps, 1 - eps)`).
    pub fn validate(&self, origin: &str) -> Result<(), ParamError> {
        positive(origin, "model.k", self.k)?;
        positive(origin, "model.gamma", self.gamma)?;
        positive(origin, "model.f", self.f)?;
        positive(origin, "model.inv_gamma_u", self.inv_gamma_u)?;
        if !(self.epsilon.is_finite() && self.epsilon > -1.0 && self.epsilon < 1.0) {
            return Err(bad(
                origin,
                "model.epsilon",
                self.epsilon,
                "-1 < epsilon < 1",
            ));
        }
        let mmin = (1.0 + self.epsilon).max(1.0 - self.epsilon);
        if !(self.m.is_finite() && self.m > mmin) {
            return Err(bad(
                origin,
                "model.m",
                self.m,
                &format!("M > max(1 + epsilon, 1 - epsilon) = {mmin}"),
            ));
        }
        if !(self.f_star.is_finite() && self.f_star >= 0.0) {
            return Err(bad(origin, "model.f_star", self.f_star, "finite and >= 0"));
        }
        if !self.a_x.is_finite() {
            return Err(bad(origin, "model.a_x", self.a_x, "finite"));
        }
        if !(self.noise_d.is_finite() && self.noise_d >= 0.0) {
            return Err(bad(
                origin,
                "model.noise_d",
                self.noise_d,
                "finite and >= 0",
            ));
        }
        Ok(())
    }
}

impl RunParams {
    /// Check ranges and that `T`, `T0` and `h` are whole multiples of `dt` and that `T0`, `T`
    /// are whole driving periods `1/f` (so the drift estimator does not pick up the
    /// oscillation).
    pub fn validate(&self, origin: &str, f: f64) -> Result<(), ParamError> {
        positive(origin, "run.dt", self.dt)?;
        positive(origin, "run.exact_check_dt", self.exact_check_dt)?;
        positive(origin, "run.t_total", self.t_total)?;
        positive(origin, "run.sample_dt", self.sample_dt)?;
        positive(origin, "run.block_seconds", self.block_seconds)?;
        let period = 1.0 / f;
        if !(self.t_transient.is_finite()
            && self.t_transient >= 0.0
            && self.t_transient < self.t_total)
        {
            return Err(bad(
                origin,
                "run.t_transient",
                self.t_transient,
                &format!("0 <= t_transient < t_total = {}", self.t_total),
            ));
        }
        if !is_multiple(self.sample_dt, self.dt) {
            return Err(bad(
                origin,
                "run.sample_dt",
                self.sample_dt,
                &format!("a whole multiple of run.dt = {}", self.dt),
            ));
        }
        for (name, v) in [
            ("run.t_total", self.t_total),
            ("run.t_transient", self.t_transient),
            ("run.block_seconds", self.block_seconds),
        ] {
            if v > 0.0 && !is_multiple(v, period) {
                return Err(bad(
                    origin,
                    name,
                    v,
                    &format!("a whole number of driving periods 1/f = {period}"),
                ));
            }
            if v > 0.0 && !is_multiple(v, self.sample_dt) {
                return Err(bad(
                    origin,
                    name,
                    v,
                    &format!("a whole multiple of run.sample_dt = {}", self.sample_dt),
                ));
            }
        }
        if self.realizations == 0 {
            return Err(bad(origin, "run.realizations", 0, ">= 1"));
        }
        Ok(())
    }
}
