//! The observation layer: everything measured on a running simulation.
//!
//! An [`Observer`] samples the simulation every [`Observer::every`] steps (counted from its
//! [`Observer::origin`]) and declares, as [`Needs`] flags, the engine data it reads on those
//! steps (wall forces, grain-wall contacts, overlaps). [`drive`] advances the engine to each
//! step where some observer samples, asks the engine for the union of the needs of the
//! observers due on that step only, and hands them a [`Frame`], which computes the quantities
//! several observers share (the centre of mass) once. An effect nobody asks for costs nothing:
//! on the other steps the engine evaluates forces and nothing else, and a run with no observer
//! is a plain [`Simulation::run`].
//!
//! * [`quantities`]: pure functions of the state (centre of mass, energies, coordination,
//!   overlaps, the bottom plate);
//! * [`series`]: the scene's time series (`output.observables`);
//! * [`drift`]: the claims' per-run measurements (centre-of-mass drift with block errors,
//!   per-grain tracks, traces, the bottom plate's forces);
//! * [`structure`]: the ordered packings' lattice sites, vacancies and whether the layout is
//!   intact;
//! * [`sliding`]: the bottom plate's Coulomb state at high rate inside chosen windows, and the
//!   sliding analysis (Fig. 3f-h, 4a-c);
//! * [`spectrum`]: the centre-of-mass velocity kept as a series for its power spectrum;
//! * [`rotation`]: every grain's rotation angles, integrated every step;
//! * [`contacts`]: the coordination number `Z(t)` and `V^CM(t)` as time series;
//! * [`swirl`]: the cylindrical cell's collective rotation `Omega_c(t)` with `Z(t)`;
//! * [`fluidity`]: the grains' motion relative to each other over a fixed lag;
//! * [`touch`]: the bottom layer's flight and the grains' contacts with the lid.

pub mod contacts;
pub mod drift;
pub mod fluidity;
pub mod quantities;
pub mod rotation;
pub mod series;
pub mod sliding;
pub mod spectrum;
pub mod structure;
pub mod swirl;
pub mod touch;

pub use crate::engine::Needs;
use crate::engine::Simulation;
use crate::util::error::RunError;
pub use quantities::*;
pub use series::TimeSeries;
use std::cell::OnceCell;

/// Something measured on a running simulation.
pub trait Observer {
    /// Sampling interval in steps (at least 1).
    fn every(&self) -> u64;

    /// The step the schedule counts from: the observer samples at `origin + j * every`,
    /// `j >= 1`. Default 0. [`drive`] reads `every` and `origin` anew after every sample, so an
    /// observer may move its schedule (a windowed recorder jumps to its next window).
    fn origin(&self) -> u64 {
        0
    }

    /// The engine data this observer reads on its sampled steps.
    fn needs(&self) -> Needs {
        Needs::NONE
    }

    /// Take one sample of the step just completed.
    fn observe(&mut self, frame: &Frame);
}

/// One sampled step as the observers see it: the simulation and the quantities they share,
/// each computed at most once per step.
pub struct Frame<'a> {
    /// The simulation, after the sampled step.
    pub sim: &'a Simulation,
    cm: OnceCell<([f64; 3], [f64; 3])>,
}

impl<'a> Frame<'a> {
    /// The frame of the simulation's current step.
    pub fn new(sim: &'a Simulation) -> Frame<'a> {
        Frame {
            sim,
            cm: OnceCell::new(),
        }
    }

    /// Centre-of-mass position (unwrapped, m) and velocity (m/s), see
    /// [`quantities::centre_of_mass`].
    pub fn cm(&self) -> ([f64; 3], [f64; 3]) {
        *self.cm.get_or_init(|| centre_of_mass(self.sim))
    }
}

/// Whether an observer samples at `step`.
fn due(o: &dyn Observer, step: u64) -> bool {
    let e = o.every();
    step > o.origin() && (step - o.origin()) % e == 0
}

/// The first step after `step` at which `o` samples.
fn next_sample(o: &dyn Observer, step: u64) -> u64 {
    let (e, origin) = (o.every(), o.origin());
    if step < origin {
        return origin + e;
    }
    step + e - (step - origin) % e
}

/// Advance `sim` by `steps`, letting every observer sample on its schedule. Each segment up to
/// the next sampled step runs with [`Needs::NONE`]; the sampled step itself runs with the union
/// of the needs of the observers due then. The motion is bit-identical to `sim.run(steps)`
/// (splitting a run changes no operation) and to any other set of observers.
///
/// Errors: an observer with `every() == 0`, or the engine's own errors.
pub fn drive(
    sim: &mut Simulation,
    steps: u64,
    observers: &mut [&mut dyn Observer],
) -> Result<(), RunError> {
    if let Some(o) = observers.iter().position(|o| o.every() == 0) {
        return Err(RunError::Observer {
            message: format!("observer {o} has a sampling interval of 0 steps (must be >= 1)"),
        });
    }
    let end = sim
        .step
        .checked_add(steps)
        .ok_or_else(|| RunError::Observer {
            message: format!("step count {} + {steps} overflows", sim.step),
        })?;
    while sim.step < end {
        let s = sim.step;
        let next = observers
            .iter()
            .map(|o| next_sample(&**o, s))
            .min()
            .unwrap_or(end)
            .min(end);
        let mut needs = Needs::NONE;
        let mut any = false;
        for o in observers.iter() {
            if due(&**o, next) {
                needs |= o.needs();
                any = true;
            }
        }
        if needs.is_empty() {
            sim.run(next - s)?;
        } else {
            sim.run(next - s - 1)?;
            sim.set_needs(needs);
            let r = sim.run(1);
            sim.set_needs(Needs::NONE);
            r?;
        }
        if any {
            let frame = Frame::new(sim);
            for o in observers.iter_mut() {
                if due(&**o, next) {
                    o.observe(&frame);
                }
            }
        }
    }
    Ok(())
}
