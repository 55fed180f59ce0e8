//! Flat walls, static or vibrating, with the motion of LAMMPS `fix wall/gran ... wiggle`.
//!
//! A vibrating wall sits at `p(t) = p0 + A [cos(phi) - cos(w t + phi)]` and moves at
//! `v(t) = A w sin(w t + phi)`, with `t = step * dt` evaluated as `(w * step) * dt` and
//! `w = 2 pi / (1 / f)` as LAMMPS does (`phi = 0` is exactly LAMMPS `wiggle`; `fix_wall_gran.cpp`,
//! `post_force`). Peak-to-peak displacement is `2A` and `Gamma = A w^2 / |g|`. The paper writes
//! `z(t) = A cos(2 pi f t)`, which is the same motion up to a phase.

use crate::model::contact::Coeffs;

/// Closed-form wall motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    /// Amplitude A, m (0 for a static wall).
    pub amplitude: f64,
    /// Angular frequency w = 2 pi f, rad/s.
    pub omega: f64,
    /// Phase phi, rad.
    pub phase: f64,
    /// `A cos(phi)`, m: the constant part of the position, computed once (the same product of
    /// the same values, so the positions keep their bits); private, so that every motion is
    /// made by [`Motion::vibrating`] or [`Motion::STATIC`] and it always matches.
    rest: f64,
}

impl Motion {
    /// No motion.
    pub const STATIC: Motion = Motion {
        amplitude: 0.0,
        omega: 0.0,
        phase: 0.0,
        rest: 0.0,
    };

    /// Vibration at frequency `f` (Hz) and amplitude `a` (m); `w = 2 pi / (1/f)` in LAMMPS's
    /// operation order (its `wiggle` takes the period).
    pub fn vibrating(a: f64, f: f64, phase: f64) -> Motion {
        Motion {
            amplitude: a,
            omega: 2.0 * std::f64::consts::PI / (1.0 / f),
            phase,
            rest: a * phase.cos(),
        }
    }

    /// Amplitude for a given Gamma: `A = Gamma |g| / w^2`, m.
    pub fn amplitude_for_gamma(gamma: f64, f: f64, g: f64) -> f64 {
        let w = 2.0 * std::f64::consts::PI * f;
        gamma * g / (w * w)
    }

    /// Position (for rest position `p0`) and velocity along the wall's axis at `step`,
    /// evaluated as LAMMPS does: `(p0 + A cos(phi)) - A cos(arg)`, `arg = (w step) dt + phi`.
    #[inline]
    pub fn at(&self, p0: f64, step: u64, dt: f64) -> (f64, f64) {
        if self.amplitude == 0.0 {
            return (p0, 0.0);
        }
        let arg = self.omega * step as f64 * dt + self.phase;
        (
            p0 + self.rest - self.amplitude * arg.cos(),
            self.amplitude * self.omega * arg.sin(),
        )
    }
}

/// A flat wall.
#[derive(Debug, Clone)]
pub struct Wall {
    /// Name (from the scene), for messages.
    pub name: String,
    /// Axis of the normal (0, 1, 2).
    pub axis: usize,
    /// +1 when grains are on the + side of the plane, -1 otherwise.
    pub sign: f64,
    /// Rest position of the plane along its axis, m.
    pub p0: f64,
    /// How the plane moves.
    pub motion: Motion,
    /// The grain-wall contact law.
    pub coeffs: Coeffs,
    /// Whether the grain-wall law has a tangential part.
    pub frictional: bool,
    /// Name of the contact set in the scene.
    pub contact: String,
    /// Tangential history, one slot per grain (empty when frictionless).
    pub history: Vec<[f64; 3]>,
}

impl Wall {
    /// Position and velocity of the plane at `step`.
    #[inline]
    pub fn position(&self, step: u64, dt: f64) -> (f64, f64) {
        self.motion.at(self.p0, step, dt)
    }

    /// Lowest and highest position the plane reaches.
    pub fn range(&self) -> (f64, f64) {
        let m = &self.motion;
        let c = self.p0 + m.rest;
        (c - m.amplitude, c + m.amplitude)
    }
}

/// One grain's contact with a wall in a step whose needs asked for the contacts, forces in N on
/// the grain, overlap in m.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GrainWallContact {
    /// Index of the grain in the state arrays.
    pub grain: u32,
    /// Normal force (vector), N.
    pub normal: [f64; 3],
    /// Tangential force (vector), N.
    pub tangential: [f64; 3],
    /// Overlap `R_i - |d|`, m.
    pub overlap: f64,
    /// The Coulomb cap of the tangential law was active: `|F_t|` was set to `mu |F_n|`
    /// (sliding); always false for a frictionless law.
    pub capped: bool,
}

/// Force totals exerted by one wall on the grains during the last recorded step, N.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WallForce {
    /// Sum of normal forces (vector).
    pub normal: [f64; 3],
    /// Sum of tangential forces (vector).
    pub tangential: [f64; 3],
    /// Number of grains touching.
    pub contacts: usize,
}
