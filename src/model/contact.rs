//! Contact kernels with the semantics of LAMMPS classic `pair_style gran/hertz/history` and
//! `fix wall/gran hertz/history` (LAMMPS 29 Sep 2021, `src/GRANULAR/pair_gran_hertz_history.cpp`
//! and `fix_wall_gran.cpp`). Formulas, in SI units:
//!
//! * `del = x_i - x_j` (or grain minus wall point), `r = |del|`, overlap `delta = R_i + R_j - r`,
//!   `R_eff = R_i R_j / (R_i + R_j)` (flat wall: `R_i`), `m_eff = m_i m_j / (m_i + m_j)`
//!   (wall: `m_i`), `a = sqrt(delta R_eff)` (`polyhertz`).
//! * Normal force along `del / r`: `F_n = a (kn delta - m_eff gamma_n v_n)` with
//!   `v_n = (v_i - v_j) . del / r` (damping scaled by `a` too).
//! * Relative tangential velocity at the contact: `v_t - (R_i w_i + R_j w_j) x del / r`.
//! * History `s`: each step add `v_rel_t dt`, then remove its component along `del` (projection,
//!   no rescale). Not updated in the set-up force evaluation (LAMMPS `setupflag`).
//! * Tangential force `F_t = -a (kt s + m_eff gamma_t v_rel_t)`; when `|F_t| > mu |F_n|` (with
//!   `F_n` including damping) `F_t` is scaled to the cap and `s` back-solved from it; when the
//!   spring is exactly zero the force is zero.
//! * Torque on `i`: `-R_i (del / r) x F_t`, on `j`: `-R_j (del / r) x F_t` (lever `R`, not
//!   `R - delta/2`).
//!
//! The supplement writes the history integral with an extra `sqrt(xi)`; LAMMPS does not, and we
//! follow LAMMPS (the code the paper's authors ran).
//!
//! Kernels are generic over `FRICTION`: with `false` the tangential branch, its history and the
//! torque vanish at compile time.

use serde::{Deserialize, Serialize};

/// Hertz-Mindlin contact coefficients with LAMMPS `gran/hertz/history` meaning (the scene
/// file's `[contacts.NAME]` tables deserialize straight into this type):
/// `F_n = sqrt(R_eff delta) (kn delta - m_eff gamma_n v_n)`,
/// `F_t = -sqrt(R_eff delta) (kt s + m_eff gamma_t v_t)`, capped at `mu |F_n|`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Coeffs {
    /// Normal elastic constant, Pa (= 4/3 of the effective Young modulus).
    pub kn: f64,
    /// Tangential elastic constant, Pa.
    pub kt: f64,
    /// Normal damping, 1/(s m).
    pub gamma_n: f64,
    /// Tangential damping, 1/(s m).
    pub gamma_t: f64,
    /// Coulomb friction coefficient (dimensionless).
    pub mu: f64,
}

impl Coeffs {
    /// True when the tangential law can produce a force: `mu > 0` and some tangential stiffness
    /// or damping. With `mu = 0` the LAMMPS law caps the tangential force at exactly zero, so the
    /// frictionless law is exact.
    pub fn frictional(&self) -> bool {
        self.mu > 0.0 && (self.kt > 0.0 || self.gamma_t > 0.0)
    }
}

/// What one contact evaluation produced.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ContactOut {
    /// Force on grain i, N.
    pub f: [f64; 3],
    /// `(del / r) x F_t`, N (torque on i is `-R_i` times this, on j `-R_j` times this).
    pub tcross: [f64; 3],
    /// Signed normal force magnitude `ccel r`, N (positive = repulsive).
    pub fnormal: f64,
    /// Tangential force on i, N.
    pub ft: [f64; 3],
    /// The Coulomb cap was active (`|F_t| > mu |F_n|` before capping: the contact slides);
    /// false for the frictionless law.
    pub capped: bool,
}

/// Grain-grain (or grain-wall, with `radj = 0` conventions handled by the caller through
/// `polyhertz`) Hertz history contact.
///
/// Inputs: `del = x_i - x_j`, `rsq = |del|^2 < (R_i + R_j)^2`, `vr = v_i - v_j`,
/// `wsum = R_i w_i + R_j w_j` (for a wall: `R_i w_i`), `overlap_term = radsum - r` computed by the
/// caller, `polyhertz = sqrt(delta R_eff)`, `shear` the contact's history (unused if
/// `!FRICTION`), `dt` the step, `update` false in the set-up evaluation.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn hertz_history<const FRICTION: bool, const WALL: bool>(
    c: &Coeffs,
    del: [f64; 3],
    rsq: f64,
    r: f64,
    overlap: f64,
    polyhertz: f64,
    meff: f64,
    vr: [f64; 3],
    wsum: [f64; 3],
    shear: &mut [f64; 3],
    dt: f64,
    update: bool,
) -> ContactOut {
    let rinv = 1.0 / r;
    let rsqinv = 1.0 / rsq;
    // normal component of the relative velocity
    let vnnr = vr[0] * del[0] + vr[1] * del[1] + vr[2] * del[2];
    // normal force: Hertzian contact + normal velocity damping, both scaled by polyhertz
    let damp = meff * c.gamma_n * vnnr * rsqinv;
    let ccel = (c.kn * overlap * rinv - damp) * polyhertz;
    let mut out = ContactOut {
        f: [del[0] * ccel, del[1] * ccel, del[2] * ccel],
        tcross: [0.0; 3],
        fnormal: ccel * r,
        ft: [0.0; 3],
        capped: false,
    };
    if !FRICTION {
        return out;
    }
    // LAMMPS: the pair multiplies by 1/rsq, fix wall/gran divides by rsq
    let vn = if WALL {
        [
            del[0] * vnnr / rsq,
            del[1] * vnnr / rsq,
            del[2] * vnnr / rsq,
        ]
    } else {
        [
            del[0] * vnnr * rsqinv,
            del[1] * vnnr * rsqinv,
            del[2] * vnnr * rsqinv,
        ]
    };
    let vt = [vr[0] - vn[0], vr[1] - vn[1], vr[2] - vn[2]];
    // relative rotational velocity (R_i w_i + R_j w_j) / r
    let wr = [wsum[0] * rinv, wsum[1] * rinv, wsum[2] * rinv];
    // relative tangential velocity at the contact point
    let vtr = [
        vt[0] - (del[2] * wr[1] - del[1] * wr[2]),
        vt[1] - (del[0] * wr[2] - del[2] * wr[0]),
        vt[2] - (del[1] * wr[0] - del[0] * wr[1]),
    ];
    if update {
        shear[0] += vtr[0] * dt;
        shear[1] += vtr[1] * dt;
        shear[2] += vtr[2] * dt;
    }
    // LAMMPS takes |shear| after the increment and before the projection; only its being
    // non-zero matters below.
    let shear_nonzero = shear[0] != 0.0 || shear[1] != 0.0 || shear[2] != 0.0;
    // rotate the shear displacement into the tangent plane
    let rsht = (shear[0] * del[0] + shear[1] * del[1] + shear[2] * del[2]) * rsqinv;
    if update {
        shear[0] -= rsht * del[0];
        shear[1] -= rsht * del[1];
        shear[2] -= rsht * del[2];
    }
    // tangential force: spring + tangential velocity damping
    let mgt = meff * c.gamma_t;
    let mut fs = [
        -polyhertz * (c.kt * shear[0] + mgt * vtr[0]),
        -polyhertz * (c.kt * shear[1] + mgt * vtr[1]),
        -polyhertz * (c.kt * shear[2] + mgt * vtr[2]),
    ];
    let fsmag = (fs[0] * fs[0] + fs[1] * fs[1] + fs[2] * fs[2]).sqrt();
    let fcap = c.mu * (ccel * r).abs();
    // Coulomb cap: when `fsmag > fcap` (sliding) and the spring is non-zero, scale the force to
    // the cap and back-solve the spring; sliding with a zero spring gives zero force. Both
    // outcomes are computed and one is picked without a branch (a sliding test that the
    // processor mispredicts stalls the whole contact pipeline); the picked values are the same
    // operations as the branches would do.
    let slide = fsmag > fcap;
    let ratio = fcap / fsmag;
    // LAMMPS divides by kt; a law without a spring (kt = 0) has nothing to back-solve (LAMMPS
    // would produce NaN here).
    let d = if c.kt > 0.0 {
        [
            mgt * vtr[0] / c.kt,
            mgt * vtr[1] / c.kt,
            mgt * vtr[2] / c.kt,
        ]
    } else {
        [0.0; 3]
    };
    // all-ones masks, opaque to the compiler so that it keeps them as masks
    let m_slide = std::hint::black_box((slide as u64).wrapping_neg());
    let m_rescale = m_slide & std::hint::black_box((shear_nonzero as u64).wrapping_neg());
    for k in 0..3 {
        shear[k] = pick(m_rescale, ratio * (shear[k] + d[k]) - d[k], shear[k]);
        fs[k] = pick(m_slide, pick(m_rescale, fs[k] * ratio, 0.0), fs[k]);
    }
    out.f[0] += fs[0];
    out.f[1] += fs[1];
    out.f[2] += fs[2];
    out.ft = fs;
    out.capped = slide;
    out.tcross = [
        rinv * (del[1] * fs[2] - del[2] * fs[1]),
        rinv * (del[2] * fs[0] - del[0] * fs[2]),
        rinv * (del[0] * fs[1] - del[1] * fs[0]),
    ];
    out
}

/// `a` where the mask `m` is all ones, `b` where it is zero, on the bits.
#[inline(always)]
fn pick(m: u64, a: f64, b: f64) -> f64 {
    f64::from_bits((a.to_bits() & m) | (b.to_bits() & !m))
}

/// Hertz theory for `F = kn sqrt(R_eff) delta^{3/2}` without damping: peak overlap of a head-on
/// impact at relative speed `v`, `delta_max = (5 m_eff v^2 / (4 kn sqrt(R_eff)))^{2/5}`, m.
pub fn hertz_peak_overlap(kn: f64, reff: f64, meff: f64, v: f64) -> f64 {
    (5.0 * meff * v * v / (4.0 * kn * reff.sqrt())).powf(0.4)
}

/// `int_0^1 dx / sqrt(1 - x^{5/2})` = 1.4716..., the Hertz contact-time integral.
pub const HERTZ_TIME_INTEGRAL: f64 = 1.471_6;

/// Hertz contact duration of an undamped head-on impact: `t_c = 2 I delta_max / v`, s, with
/// `I =` [`HERTZ_TIME_INTEGRAL`] (Johnson, *Contact Mechanics*, §11.4).
pub fn hertz_contact_time(kn: f64, reff: f64, meff: f64, v: f64) -> f64 {
    2.0 * HERTZ_TIME_INTEGRAL * hertz_peak_overlap(kn, reff, meff, v) / v
}

/// Explicit-integration stability estimate for one contact law, s.
///
/// At the largest overlap a run accepts, `delta = f R_min`, the Hertz contact linearises to
/// a normal stiffness `k_n' = 3/2 kn sqrt(R_eff delta)` acting on `m_eff`, and a tangential
/// stiffness `k_t' = kt sqrt(R_eff delta)` acting on the rolling-coupled mass
/// `m_eff / 3.5` (for solid spheres, `1/m_t = (1 + R^2/I)(1/m_i + 1/m_j)` with `I = 0.4 m R^2`).
/// Velocity Verlet on a damped oscillator with frequency `w` and damping ratio `z` is stable for
/// `dt < 2 (sqrt(1 + z^2) - z) / w`; the estimate is the smaller of the two modes. The bound is
/// evaluated as `2 / (hypot(z, 1) + z) / w`, the same value without the cancellation of
/// `sqrt(1 + z^2) - z` at large `z` or the overflow of `z^2` (which made a heavily damped law,
/// `gamma_n = 1e300`, look stable): it goes to `1 / (w z) = 2 m / damp` as `z` grows, and to 0
/// when the law overflows double precision.
pub fn stability_dt(c: &Coeffs, reff: f64, meff: f64, delta: f64) -> f64 {
    let a = (reff * delta).sqrt();
    let crit = |k: f64, m: f64, damp: f64| {
        if k <= 0.0 {
            return f64::INFINITY;
        }
        let w = (k / m).sqrt();
        let z = damp / (2.0 * m * w);
        2.0 / (z.hypot(1.0) + z) / w
    };
    let normal = crit(1.5 * c.kn * a, meff, meff * c.gamma_n * a);
    let mt = meff / 3.5;
    let tangential = if c.mu > 0.0 {
        crit(c.kt * a, mt, meff * c.gamma_t * a)
    } else {
        f64::INFINITY
    };
    normal.min(tangential)
}
