//! Measured binary impacts: one contact followed step by step from approach to separation,
//! giving the contact time, the peak overlap, the normal restitution and the energy balance.
//! Used by the validation ladder (`tests/common`) and by `accuracy_cost`.
//!
//! The contact time is the time between the two zero crossings of the overlap `delta`, each
//! located by linear interpolation between the two steps that bracket it:
//! `t_cross = t - dt delta(t) / (delta(t) - delta(t - dt))`.

use crate::engine::Simulation;
use crate::util::error::RunError;

/// Outcome of one binary impact, measured step by step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Impact {
    /// Largest sampled overlap, m.
    pub peak_overlap: f64,
    /// Time between the two zero crossings of the overlap, each located by linear
    /// interpolation between the steps that bracket it, s.
    pub contact_time: f64,
    /// Normal restitution: outgoing over incoming normal relative speed.
    pub restitution: f64,
    /// Steps spent in contact.
    pub steps_in_contact: u64,
    /// Kinetic + rotational energy before the contact, J.
    pub energy_before: f64,
    /// Kinetic + rotational energy after the contact, J.
    pub energy_after: f64,
}

/// Why an impact could not be measured.
#[derive(Debug, thiserror::Error)]
pub enum ImpactError {
    /// The grains do not approach at the start.
    #[error("the grains must approach at the start (normal relative velocity {vn} m/s)")]
    NotApproaching {
        /// The normal relative velocity at the start (positive = separating), m/s.
        vn: f64,
    },
    /// The grains touch at the start.
    #[error("the grains must start apart (overlap {overlap} m)")]
    NotApart {
        /// The overlap at the start, m.
        overlap: f64,
    },
    /// The contact did not close, or did not open again, within the allowed steps.
    #[error("the contact did not close and open within {max_steps} steps (dt = {dt:e} s)")]
    NoRebound {
        /// The steps allowed.
        max_steps: u64,
        /// The time step, s.
        dt: f64,
    },
    /// The simulation failed.
    #[error(transparent)]
    Run(#[from] RunError),
}

/// Kinetic + rotational energy, J.
fn energy(s: &Simulation) -> f64 {
    crate::observe::kinetic_energy(s) + crate::observe::rotational_energy(s)
}

/// Run `sim` one step at a time, with `overlap(sim)` the signed overlap of the one contact
/// (negative while apart) and `vn(sim)` the normal relative velocity (positive = separating),
/// until the contact has opened again, at most `max_steps` steps.
pub fn follow_impact(
    sim: &mut Simulation,
    overlap: impl Fn(&Simulation) -> f64,
    vn: impl Fn(&Simulation) -> f64,
    max_steps: u64,
) -> Result<Impact, ImpactError> {
    let v_in = -vn(sim);
    if !(v_in > 0.0) {
        return Err(ImpactError::NotApproaching { vn: -v_in });
    }
    let energy_before = energy(sim);
    let dt = sim.dt;
    let mut prev = overlap(sim);
    if !(prev < 0.0) {
        return Err(ImpactError::NotApart { overlap: prev });
    }
    let mut t_in = None;
    let mut t_out = None;
    let mut peak = 0.0f64;
    let mut steps_in_contact = 0;
    for _ in 0..max_steps {
        sim.run(1)?;
        let d = overlap(sim);
        let t = sim.time();
        if d > 0.0 {
            steps_in_contact += 1;
            peak = peak.max(d);
            if t_in.is_none() {
                // linear interpolation of the zero crossing between t - dt and t
                t_in = Some(t - dt * d / (d - prev));
            }
        } else if t_in.is_some() {
            t_out = Some(t - dt * d / (d - prev));
            break;
        }
        prev = d;
    }
    let (Some(t_in), Some(t_out)) = (t_in, t_out) else {
        return Err(ImpactError::NoRebound { max_steps, dt });
    };
    Ok(Impact {
        peak_overlap: peak,
        contact_time: t_out - t_in,
        restitution: vn(sim) / v_in,
        steps_in_contact,
        energy_before,
        energy_after: energy(sim),
    })
}
