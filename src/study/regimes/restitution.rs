//! The grain-grain restitution a normal damping `gamma_n` gives, measured with the impact
//! ladder ([`crate::study::impact::follow_impact`]), and the `gamma_n` that gives a target
//! restitution, found by a rule (bisection on the measured restitution).
//!
//! The measurement: two grains of radius [`CALIBRATION_RADIUS`] and the scenes' density
//! [`DENSITY`] meet head-on at the relative speed [`CALIBRATION_SPEED`] (normal law of the
//! table's steel-steel contact with `gamma_n` replaced, no friction: a head-on impact has no
//! tangential motion; no gravity), stepped at the runs' time step [`PAPER_DT`], and
//! `e = v_out / v_in` of the normal relative velocity. With LAMMPS's law
//! `F = sqrt(R_eff delta) (kn delta - m_eff gamma_n v_n)` the restitution depends on the
//! impact speed (`1 - e ~ v^{1/5}` at small damping) and on the radius (`1 - e ~ R^2` at fixed
//! `gamma_n`, through `m_eff / kn` and `R_eff`): [`restitution_table`] shows both.
//!
//! The rule ([`calibrate`]), fixed before any run of the screen: bracket `gamma_n` upwards from
//! the table's value by doublings until `e` falls below the target, bisect 60 times on
//! `e(gamma_n) - e_target` (`e` decreases with `gamma_n`), and round the result to
//! [`CALIBRATION_DIGITS`] significant digits, so that the scene files hold a short decimal and
//! a change of the last bits of the engine cannot move the runs' keys. The variants' values in
//! [`super::variants`] are the rule's output, checked by `tests/regimes.rs`.

use crate::engine::{SimConfig, Simulation};
use crate::model::contact::Coeffs;
use crate::model::neighbor::BoxGeom;
use crate::model::state::State;
use crate::study::impact::follow_impact;

/// Radius of the calibration impact, m: the ordered lattice's grains and the random packing's
/// middle species.
pub const CALIBRATION_RADIUS: f64 = 2.0e-3;

/// Relative normal speed of the calibration impact, m/s: the plate's peak speed
/// `A omega = Gamma g / omega` at the geometric centre of the map's grid (`Gamma ~ 4.8`:
/// 0.075 m/s at 100 Hz), rounded to the suite's impact speed (`accuracy_cost`'s 0.1 m/s).
pub const CALIBRATION_SPEED: f64 = 0.1;

/// Grain density of the scenes, kg/m^3.
pub const DENSITY: f64 = 8000.0;

/// The runs' time step, s (0.2 t_ray, the paper's).
pub const PAPER_DT: f64 = 1.35e-5;

/// Significant digits the calibrated `gamma_n` is rounded to.
pub const CALIBRATION_DIGITS: i32 = 3;

/// The supplement's steel-steel law.
pub const GRAIN_GRAIN: Coeffs = Coeffs {
    kn: 153e6,
    kt: 190e6,
    gamma_n: 3.1e4,
    gamma_t: 9.3e3,
    mu: 0.5,
};

/// Restitution of a head-on impact of two grains of radius `r` (m) at relative speed `v` (m/s)
/// with the table's normal law and damping `gamma_n` (1/(s m)), stepped at `dt` (s).
pub fn grain_restitution(gamma_n: f64, r: f64, v: f64, dt: f64) -> Result<f64, String> {
    let law = Coeffs {
        kt: 0.0,
        gamma_t: 0.0,
        mu: 0.0,
        gamma_n,
        ..GRAIN_GRAIN
    };
    let mut st = State::default();
    let x = r + v * dt;
    st.push(r, DENSITY, [-x, 0.0, 0.0], [0.5 * v, 0.0, 0.0], [0.0; 3]);
    st.push(r, DENSITY, [x, 0.0, 0.0], [-0.5 * v, 0.0, 0.0], [0.0; 3]);
    let l = 20.0 * r;
    let cfg = SimConfig {
        dt,
        geom: BoxGeom {
            lo: [-l; 3],
            hi: [l; 3],
            periodic: [false; 3],
        },
        gravity: [0.0; 3],
        grain_grain: law,
        surfaces: Vec::new(),
        walls: Vec::new(),
        skin: 0.1 * r,
        max_overlap_fraction: 0.2,
        threads: 1,
        force_friction_kernel: false,
    };
    let mut sim = Simulation::new(st, cfg).map_err(|e| e.to_string())?;
    // the contact lasts ~2.5e-4 s at 0.1 m/s; 100x bounds every speed the table shows
    let max_steps = (0.05 / dt).ceil() as u64 + 10;
    let i = follow_impact(
        &mut sim,
        |s| 2.0 * r - (s.state.pos[1][0] - s.state.pos[0][0]),
        |s| s.state.vel[1][0] - s.state.vel[0][0],
        max_steps,
    )
    .map_err(|e| format!("grain-grain impact (gamma_n {gamma_n:e}, v {v} m/s): {e}"))?;
    Ok(i.restitution)
}

/// The restitution of the calibration impact ([`CALIBRATION_RADIUS`], [`CALIBRATION_SPEED`],
/// [`PAPER_DT`]).
pub fn calibration_restitution(gamma_n: f64) -> Result<f64, String> {
    grain_restitution(gamma_n, CALIBRATION_RADIUS, CALIBRATION_SPEED, PAPER_DT)
}

/// `x` rounded to `digits` significant digits.
pub fn round_significant(x: f64, digits: i32) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let e = x.abs().log10().floor() as i32 - (digits - 1);
    let s = 10f64.powi(e.abs());
    if e >= 0 {
        (x / s).round() * s
    } else {
        (x * s).round() / s
    }
}

/// The `gamma_n` (1/(s m)) whose calibration impact has restitution `target` (module doc:
/// bracket, bisect, round). Errors: a target outside `(0, e(table))`, or an impact that fails.
pub fn calibrate(target: f64) -> Result<f64, String> {
    let e0 = calibration_restitution(GRAIN_GRAIN.gamma_n)?;
    if !(target > 0.0 && target < e0) {
        return Err(format!(
            "restitution target {target}: must lie in (0, {e0}) (the table's gamma_n gives {e0})"
        ));
    }
    let (mut lo, mut hi) = (GRAIN_GRAIN.gamma_n, GRAIN_GRAIN.gamma_n);
    for _ in 0..64 {
        if calibration_restitution(hi)? < target {
            break;
        }
        lo = hi;
        hi *= 2.0;
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if calibration_restitution(mid)? > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(round_significant(0.5 * (lo + hi), CALIBRATION_DIGITS))
}

/// One row of the restitution table: a `gamma_n` and what it gives.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RestitutionRow {
    /// The variant's name.
    pub variant: String,
    /// Its target restitution (`None`: the table's value).
    pub target: Option<f64>,
    /// Grain-grain `gamma_n`, 1/(s m).
    pub gamma_n: f64,
    /// `(radius m, speed m/s, e at the runs' dt, e converged at dt / 100)`.
    pub cells: Vec<(f64, f64, f64, f64)>,
}

/// Radii of the table, m: the random packing's three species.
pub const TABLE_RADII: [f64; 3] = [1.5e-3, 2.0e-3, 2.5e-3];

/// Speeds of the table, m/s: the plate's peak speed is 0.008 m/s at `Gamma = 0.5` and 0.7 m/s
/// at `Gamma = 45`.
pub const TABLE_SPEEDS: [f64; 3] = [0.01, 0.1, 1.0];

/// The restitution of every `(variant, target, gamma_n)` at [`TABLE_RADII`] x
/// [`TABLE_SPEEDS`], at the runs' dt and converged (dt / 100).
pub fn restitution_table(
    rows: &[(String, Option<f64>, f64)],
) -> Result<Vec<RestitutionRow>, String> {
    rows.iter()
        .map(|(name, target, g)| {
            let mut cells = Vec::new();
            for &r in &TABLE_RADII {
                for &v in &TABLE_SPEEDS {
                    cells.push((
                        r,
                        v,
                        grain_restitution(*g, r, v, PAPER_DT)?,
                        grain_restitution(*g, r, v, PAPER_DT / 100.0)?,
                    ));
                }
            }
            Ok(RestitutionRow {
                variant: name.clone(),
                target: *target,
                gamma_n: *g,
                cells,
            })
        })
        .collect()
}
