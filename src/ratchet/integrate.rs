//! Integrators of the ratchet model.
//!
//! All three return the same [`RunOutput`]: `x` and `x_u` sampled on the grid `t_j = j h`
//! (`h = RunParams::sample_dt`, `j = 0..=T/h`) plus slip counts.
//!
//! 1. [`run_euler`]: fixed-step Euler–Maruyama, the baseline a reader would write. The phase
//!    `s` is updated from the region of `dx` at the *end* of each step. Stable only for
//!    `dt (1 + |eps|) k (1/gamma + 1/gamma_u) < 2`; with the caption values the slip rate is
//!    `~750 s^-1`, so `dt = 1e-4` gives `0.075` per step.
//! 2. [`run_euler_events`]: the same Euler–Maruyama increments, but every switch (HS entry,
//!    LS entry, `dx = 0` where `K` changes) is located inside the step on the straight-line
//!    path of the step, the step is split there and the remainder is redone with the new
//!    coefficients (drift re-evaluated at the switch point, forcing at the switch time, the
//!    remaining share of the step's Gaussian increment). Valid for `D >= 0`.
//! 3. [`run_exact`] (`D = 0` only): between switches the equations are linear with constant
//!    coefficients and cosine forcing, so the piecewise closed form
//!    `dx(t) = e^{-c (t - t0)} (dx0 - A P(t0)) + A P(t)`,
//!    `P(t) = (c cos wt + w sin wt) / (c^2 + w^2)`, with `c = K/gamma` (stick) or
//!    `c = K (1/gamma + 1/gamma_u)` (slip), and
//!    `x_u(t) = x_u0 + s (K/gamma_u) [ (dx0 - A P(t0)) (1 - e^{-c tau}) / c + A (Q(t) - Q(t0)) ]`,
//!    `Q(t) = (c sin wt - w cos wt) / (w (c^2 + w^2))`, is exact. Switch times are found by
//!    Brent's method on `dx(t) - threshold` after bracketing on a grid of spacing
//!    `<= RunParams::exact_check_dt`
//!    (capped at `1/(8 f)`); a threshold touched and left between two grid points is caught by
//!    locating the extremum of `dx` (root of `d(dx)/dt`) whenever the slope changes sign
//!    towards the threshold.

use super::model::{Model, Phase};
use super::params::RunParams;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;

/// Recompute `cos(omega t)`, `sin(omega t)` from libm every this many steps (the recurrence in
/// between rotates by `omega dt` and accumulates `~1e-16` per step).
const TRIG_RESYNC_STEPS: usize = 256;
/// Fixed odd constant mixed into the PCG state: realization `r` of base seed `seed` uses
/// `Pcg64::new(PCG_STATE_MIX ^ seed, r)`, i.e. PCG stream number `r`.
pub const PCG_STATE_MIX: u128 = 0xcafe_f00d_d15e_a5e5_0123_4567_89ab_cdef;
/// At most this many switches are processed inside one Euler step (a safeguard).
const MAX_EVENTS_PER_STEP: usize = 16;

/// The random generator of realization `realization` for base seed `seed` (documented
/// derivation: PCG-XSL-RR 128/64 with state `PCG_STATE_MIX ^ seed` and stream `realization`).
pub fn realization_rng(seed: u64, realization: u64) -> Pcg64 {
    Pcg64::new(PCG_STATE_MIX ^ seed as u128, realization as u128)
}

/// Samples of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOutput {
    /// Sampling interval `h` (s).
    pub sample_dt: f64,
    /// `x(t_j)`, `t_j = j h`, `j = 0..=T/h`.
    pub x: Vec<f64>,
    /// `x_u(t_j)`.
    pub xu: Vec<f64>,
    /// Number of stick -> slip switches in the whole run.
    pub slips_total: u64,
    /// Number of stick -> slip switches at `t > T0`.
    pub slips_measured: u64,
}

struct Grid {
    n_samples: usize,
    steps_per_sample: usize,
    sample_of_t0: usize,
}

fn grid(run: &RunParams) -> Grid {
    let steps_per_sample = (run.sample_dt / run.dt).round() as usize;
    Grid {
        n_samples: (run.t_total / run.sample_dt).round() as usize,
        steps_per_sample,
        sample_of_t0: (run.t_transient / run.sample_dt).round() as usize,
    }
}

/// Fixed-step Euler–Maruyama:
/// `x += dt (A cos(w t_n) - K(dx) dx / gamma) + sqrt(2 D dt) xi_n`,
/// `x_u += dt s K(dx) dx / gamma_u`, then `s` from the region of the new `dx`.
/// With `D = 0` no random numbers are drawn and the run is exactly mirror-symmetric.
pub fn run_euler(model: &Model, run: &RunParams, realization: u64) -> RunOutput {
    if model.p.noise_d > 0.0 {
        euler_impl::<true>(model, run, realization)
    } else {
        euler_impl::<false>(model, run, realization)
    }
}

fn euler_impl<const NOISE: bool>(model: &Model, run: &RunParams, realization: u64) -> RunOutput {
    let g = grid(run);
    let dt = run.dt;
    let mut rng = realization_rng(run.seed, realization);
    let amp = model.noise_amp * dt.sqrt();
    let (kp, kn, k0) = (model.k_pos, model.k_neg, model.p.k);
    let ig = model.inv_gamma;
    let igu = model.p.inv_gamma_u;
    let a = model.p.a_x;
    let (hp, hn, ls) = (model.hs_pos, model.hs_neg, model.ls);
    let (rc, rs) = ((model.omega * dt).cos(), (model.omega * dt).sin());

    let mut x = 0.0f64;
    let mut xu = 0.0f64;
    let mut slip = false;
    let mut xs = Vec::with_capacity(g.n_samples + 1);
    let mut xus = Vec::with_capacity(g.n_samples + 1);
    xs.push(x);
    xus.push(xu);
    let mut slips_total = 0u64;
    let mut slips_measured = 0u64;
    let mut n: usize = 0;
    let mut zs = [0.0f64; TRIG_RESYNC_STEPS];
    for j in 0..g.n_samples {
        let mut left = g.steps_per_sample;
        while left > 0 {
            let chunk = left.min(TRIG_RESYNC_STEPS);
            let t = n as f64 * dt;
            let (mut s, mut c) = (model.omega * t).sin_cos();
            let mut new_slips = 0u64;
            // the chunk's Gaussian numbers drawn first, in step order (the same draws from the
            // same generator as one per step), so that the step loop below has no branch on
            // the sampler
            if NOISE {
                for z in &mut zs[..chunk] {
                    *z = StandardNormal.sample(&mut rng);
                }
            }
            for &z in &zs[..chunk] {
                let d = x - xu;
                // K(dx) and the phase picked without branches (with noise the signs flip
                // unpredictably); the values are those of the branches
                let kk = if d > 0.0 {
                    kp
                } else if d < 0.0 {
                    kn
                } else {
                    k0
                };
                let fs = kk * d;
                let mut xn = x + dt * (a * c - fs * ig);
                if NOISE {
                    xn += amp * z;
                }
                let slid = xu + dt * (fs * igu);
                xu = if slip { slid } else { xu };
                x = xn;
                let dn = x - xu;
                let enter = (dn > hp) | (dn < -hn);
                let leave = !enter & (dn.abs() < ls);
                new_slips += u64::from(enter & !slip);
                slip = enter | (slip & !leave);
                let c2 = c * rc - s * rs;
                s = s * rc + c * rs;
                c = c2;
            }
            slips_total += new_slips;
            if j >= g.sample_of_t0 {
                slips_measured += new_slips;
            }
            n += chunk;
            left -= chunk;
        }
        xs.push(x);
        xus.push(xu);
    }
    RunOutput {
        sample_dt: run.sample_dt,
        x: xs,
        xu: xus,
        slips_total,
        slips_measured,
    }
}

/// Sign of `dx` as an integer (`0` for `dx = 0`).
#[inline]
fn sgn(d: f64) -> i8 {
    if d > 0.0 {
        1
    } else if d < 0.0 {
        -1
    } else {
        0
    }
}

/// `K` for the side `side` (`0` means `dx = 0`, `K = k`).
#[inline]
fn k_of_side(model: &Model, side: i8) -> f64 {
    match side {
        1 => model.k_pos,
        -1 => model.k_neg,
        _ => model.p.k,
    }
}

/// HS threshold (as a positive distance) on side `side`.
#[inline]
fn hs_of_side(model: &Model, side: i8) -> f64 {
    if side >= 0 {
        model.hs_pos
    } else {
        model.hs_neg
    }
}

/// Exponential Euler–Maruyama with switches located inside the step (see the module docs).
///
/// Over a (sub)step of length `h` with `K` and `s` fixed, the forcing and the noise are frozen
/// into one constant rate `g = (1/h) int A cos(w t) dt + sqrt(2 D dt) xi / dt` (the forcing
/// integral is exact; `xi` is the step's standard normal) and the linear part is solved
/// exactly: `dx(tau) = g/c + (dx0 - g/c) e^{-c tau}` with `c = K (1/gamma + s/gamma_u)`, and
/// `x_u(tau) = x_u0 + s (K/gamma_u) [ (g/c) tau + (dx0 - g/c)(1 - e^{-c tau}) / c ]`.
/// This path is monotone in `tau`, so the earliest switch on it — HS entry while stuck, LS
/// entry while slipping, or `dx = 0` (where `K` jumps) — has the closed form
/// `tau* = ln((dx0 - g/c) / (thr - g/c)) / c`. The state is advanced to it, the switch is
/// applied and the rest of the step is redone with the new coefficients, the forcing
/// integral over the remainder and the same noise rate (linear interpolation of the Brownian
/// path inside the step). Treating the stiff slip exactly is what keeps the slip length
/// accurate at `dt = 1e-4`, where the slip rate times `dt` is `0.075`.
pub fn run_euler_events(model: &Model, run: &RunParams, realization: u64) -> RunOutput {
    let g = grid(run);
    let dt = run.dt;
    let noise = model.p.noise_d > 0.0;
    let mut rng = realization_rng(run.seed, realization);
    let amp = model.noise_amp * dt.sqrt();
    let inv_dt = 1.0 / dt;
    let aw = model.p.a_x / model.omega;
    let ls = model.ls;
    let (rc, rs) = ((model.omega * dt).cos(), (model.omega * dt).sin());
    // Rates c[side + 1][phase] and the full-step factors e^{-c dt}, (1 - e^{-c dt}) / c.
    let rate = |side: i8, phase: Phase| -> f64 {
        let kk = k_of_side(model, side);
        match phase {
            Phase::Stick => kk * model.inv_gamma,
            Phase::Slip => kk * (model.inv_gamma + model.p.inv_gamma_u),
        }
    };
    // (c, e^{-c dt}, (1 - e^{-c dt}) / c, 1 / c) for each side and phase.
    let mut full = [[(0.0f64, 0.0f64, 0.0f64, 0.0f64); 2]; 3];
    for (si, side) in [-1i8, 0, 1].into_iter().enumerate() {
        for (pi, ph) in [Phase::Stick, Phase::Slip].into_iter().enumerate() {
            let c = rate(side, ph);
            let em1 = -(-c * dt).exp_m1(); // 1 - e^{-c dt}
            full[si][pi] = (c, 1.0 - em1, em1 / c, 1.0 / c);
        }
    }

    #[derive(Clone, Copy, Default)]
    struct Fast {
        e: f64,
        ome: f64,
        inv_c: f64,
        kig: f64,
    }
    let mut fast = [[Fast::default(); 2]; 3];
    for si in 0..3 {
        for pi in 0..2 {
            let (_, e, ome, inv_c) = full[si][pi];
            fast[si][pi] = Fast {
                e,
                ome,
                inv_c,
                kig: k_of_side(model, si as i8 - 1) * model.p.inv_gamma_u,
            };
        }
    }

    let mut x = 0.0f64;
    let mut xu = 0.0f64;
    let mut phase = Phase::Stick;
    let mut xs = Vec::with_capacity(g.n_samples + 1);
    let mut xus = Vec::with_capacity(g.n_samples + 1);
    xs.push(x);
    xus.push(xu);
    let mut slips_total = 0u64;
    let mut slips_measured = 0u64;
    let mut n: usize = 0;
    for j in 0..g.n_samples {
        let mut left = g.steps_per_sample;
        while left > 0 {
            let chunk = left.min(TRIG_RESYNC_STEPS);
            let t = n as f64 * dt;
            let (mut sn, mut cs) = (model.omega * t).sin_cos();
            let mut new_slips = 0u64;
            for i in 0..chunk {
                let z: f64 = if noise {
                    StandardNormal.sample(&mut rng)
                } else {
                    0.0
                };
                let noise_rate = amp * z * inv_dt;
                let c_next = cs * rc - sn * rs;
                let s_next = sn * rc + cs * rs;
                let d0 = x - xu;
                let mut side = sgn(d0);
                let mut h = dt; // remaining length of the step
                let mut forcing_int = aw * (s_next - sn);
                // Fast path: the whole step stays on one side of every switch.
                if side != 0 {
                    let slip = phase == Phase::Slip;
                    let f = &fast[(side + 1) as usize][usize::from(slip)];
                    let geq = (forcing_int * inv_dt + noise_rate) * f.inv_c;
                    let hom = d0 - geq;
                    let d1 = geq + hom * f.e;
                    let switch = if slip {
                        d1.abs() < ls
                    } else {
                        d1 > model.hs_pos || d1 < -model.hs_neg
                    } || (side > 0 && d1 < 0.0)
                        || (side < 0 && d1 > 0.0);
                    if !switch {
                        if slip {
                            xu += f.kig * (geq * dt + hom * f.ome);
                        }
                        x = xu + d1;
                        sn = s_next;
                        cs = c_next;
                        continue;
                    }
                }
                // Slow path. The region rule at the start of the step is a no-op when all
                // switches were located; it is kept as a safeguard.
                let ph = model.update_phase(phase, d0);
                if ph == Phase::Slip && phase == Phase::Stick {
                    new_slips += 1;
                }
                phase = ph;
                let mut first = true;
                for _ in 0..MAX_EVENTS_PER_STEP {
                    let d = x - xu;
                    let pi = usize::from(phase == Phase::Slip);
                    let (c, e, one_m_e_over_c, geq) = if first {
                        let (c, e, ome, inv_c) = full[(side + 1) as usize][pi];
                        (c, e, ome, (forcing_int * inv_dt + noise_rate) * inv_c)
                    } else {
                        let c = rate(side, phase);
                        let em1 = -(-c * h).exp_m1();
                        (c, 1.0 - em1, em1 / c, (forcing_int / h + noise_rate) / c)
                    };
                    let hom = d - geq;
                    let d1 = geq + hom * e;
                    let kig = k_of_side(model, side) * model.p.inv_gamma_u;
                    // Earliest switch on the monotone path d -> d1.
                    let mut thr_ev: Option<(f64, Event)> = None;
                    let mut consider = |thr: f64, ev: Event| {
                        // On a monotone path the first threshold reached is the one nearest d.
                        match thr_ev {
                            Some((t0, _)) if (t0 - d).abs() <= (thr - d).abs() => {}
                            _ => thr_ev = Some((thr, ev)),
                        }
                    };
                    match phase {
                        Phase::Stick => {
                            if side >= 0 && d <= model.hs_pos && d1 > model.hs_pos {
                                consider(model.hs_pos, Event::ToSlip);
                            }
                            if side <= 0 && d >= -model.hs_neg && d1 < -model.hs_neg {
                                consider(-model.hs_neg, Event::ToSlip);
                            }
                        }
                        Phase::Slip => {
                            if ls > 0.0 {
                                if side > 0 && d >= ls && d1 < ls {
                                    consider(ls, Event::ToStick);
                                }
                                if side < 0 && d <= -ls && d1 > -ls {
                                    consider(-ls, Event::ToStick);
                                }
                            }
                        }
                    }
                    if (side > 0 && d1 < 0.0) || (side < 0 && d1 > 0.0) {
                        consider(0.0, Event::Zero);
                    }
                    let Some((thr, ev)) = thr_ev else {
                        if phase == Phase::Slip {
                            xu += kig * (geq * h + hom * one_m_e_over_c);
                        }
                        x = xu + d1;
                        break;
                    };
                    // tau* = ln(hom / (thr - geq)) / c, clamped to [0, h].
                    let ratio = hom / (thr - geq);
                    let tau = if ratio > 0.0 {
                        (ratio.ln() / c).clamp(0.0, h)
                    } else {
                        0.0
                    };
                    if phase == Phase::Slip {
                        xu += kig * (geq * tau + hom * (-(-c * tau).exp_m1()) / c);
                    }
                    x = xu + thr;
                    match ev {
                        Event::ToSlip => {
                            phase = Phase::Slip;
                            new_slips += 1;
                            if side == 0 {
                                side = sgn(d1);
                            }
                        }
                        Event::ToStick => phase = Phase::Stick,
                        Event::Zero => {
                            side = -side;
                            if phase == Phase::Stick && hs_of_side(model, side) <= 0.0 {
                                phase = Phase::Slip;
                                new_slips += 1;
                            }
                        }
                        Event::None => unreachable!(),
                    }
                    h -= tau;
                    if h <= 0.0 {
                        break;
                    }
                    first = false;
                    let te = (n + i + 1) as f64 * dt - h;
                    forcing_int = aw * (s_next - (model.omega * te).sin());
                }
                sn = s_next;
                cs = c_next;
            }
            slips_total += new_slips;
            if j >= g.sample_of_t0 {
                slips_measured += new_slips;
            }
            n += chunk;
            left -= chunk;
        }
        xs.push(x);
        xus.push(xu);
    }
    RunOutput {
        sample_dt: run.sample_dt,
        x: xs,
        xu: xus,
        slips_total,
        slips_measured,
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Event {
    None,
    ToSlip,
    ToStick,
    Zero,
}

/// One segment of the exact piecewise solution: constant `K`, constant `s`, from `t0`.
#[derive(Debug, Clone, Copy)]
pub struct Segment {
    /// Start time.
    pub t0: f64,
    /// `dx(t0)`.
    pub d0: f64,
    /// `x_u(t0)`.
    pub xu0: f64,
    /// Relaxation rate `c` of `dx`.
    pub c: f64,
    /// `K` on this segment.
    pub kk: f64,
    /// Phase on this segment.
    pub phase: Phase,
    /// Driving amplitude `A`.
    pub a: f64,
    /// `omega`.
    pub omega: f64,
    /// `dx0 - A P(t0)`: amplitude of the decaying homogeneous part.
    pub hom: f64,
    /// `A Q(t0)`.
    pub aq0: f64,
    /// `1 / (c^2 + omega^2)`.
    pub inv_den: f64,
    /// Mobility of the upper variable `1/gamma_u`.
    pub igu: f64,
}

impl Segment {
    /// Segment starting at `(t0, dx0, x_u0)` with stiffness `K = kk` and phase `phase`.
    pub fn new(model: &Model, t0: f64, d0: f64, xu0: f64, kk: f64, phase: Phase) -> Self {
        let c = match phase {
            Phase::Stick => kk * model.inv_gamma,
            Phase::Slip => kk * (model.inv_gamma + model.p.inv_gamma_u),
        };
        let w = model.omega;
        let inv_den = 1.0 / (c * c + w * w);
        let (s, co) = (w * t0).sin_cos();
        let a = model.p.a_x;
        let p0 = (c * co + w * s) * inv_den;
        let q0 = (c * s - w * co) * inv_den / w;
        Self {
            t0,
            d0,
            xu0,
            c,
            kk,
            phase,
            a,
            omega: w,
            hom: d0 - a * p0,
            aq0: a * q0,
            inv_den,
            igu: model.p.inv_gamma_u,
        }
    }

    /// `dx(t)` and `d(dx)/dt` at `t`.
    #[inline]
    pub fn eval(&self, t: f64) -> (f64, f64) {
        let (s, co) = (self.omega * t).sin_cos();
        let e = (-self.c * (t - self.t0)).exp();
        let p = (self.c * co + self.omega * s) * self.inv_den;
        let d = e * self.hom + self.a * p;
        (d, -self.c * d + self.a * co)
    }

    /// `x_u(t)`.
    pub fn xu(&self, t: f64) -> f64 {
        match self.phase {
            Phase::Stick => self.xu0,
            Phase::Slip => {
                let tau = t - self.t0;
                let (s, co) = (self.omega * t).sin_cos();
                let q = (self.c * s - self.omega * co) * self.inv_den / self.omega;
                let integral =
                    self.hom * (-(-self.c * tau).exp_m1()) / self.c + (self.a * q - self.aq0);
                self.xu0 + (self.kk * self.igu) * integral
            }
        }
    }
}

/// Brent's method for a root of `f` in `[a, b]` with `f(a) f(b) <= 0` (values supplied).
/// Returns the abscissa to within `tol` (absolute). Deterministic, at most 100 iterations.
pub fn brent<F: FnMut(f64) -> f64>(
    mut f: F,
    mut a: f64,
    mut b: f64,
    mut fa: f64,
    mut fb: f64,
    tol: f64,
) -> f64 {
    if fa == 0.0 {
        return a;
    }
    if fb == 0.0 {
        return b;
    }
    let mut c = a;
    let mut fc = fa;
    let mut d = b - a;
    let mut e = d;
    for _ in 0..100 {
        if (fb > 0.0) == (fc > 0.0) {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol1 = 2.0 * f64::EPSILON * b.abs() + 0.5 * tol;
        let xm = 0.5 * (c - b);
        if xm.abs() <= tol1 || fb == 0.0 {
            return b;
        }
        if e.abs() >= tol1 && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * xm * s;
                q = 1.0 - s;
            } else {
                let qq = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * xm * qq * (qq - r) - (b - a) * (r - 1.0));
                q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            }
            p = p.abs();
            let min1 = 3.0 * xm * q - (tol1 * q).abs();
            let min2 = (e * q).abs();
            if 2.0 * p < min1.min(min2) {
                e = d;
                d = p / q;
            } else {
                d = xm;
                e = d;
            }
        } else {
            d = xm;
            e = d;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol1 { d } else { tol1.copysign(xm) };
        fb = f(b);
    }
    b
}

/// Exact piecewise solution with event location (`D = 0`; any noise setting is ignored —
/// callers must not use it with `D > 0`). `run.exact_check_dt` is the spacing of the sign
/// checks (capped at `1/(8 f)`); `run.dt` is not used.
pub fn run_exact(model: &Model, run: &RunParams) -> RunOutput {
    let g = grid(run);
    let h = run.sample_dt;
    let check = run.exact_check_dt.min(0.125 * model.period());
    let tol = 1e-13;

    let mut phase = Phase::Stick;
    let mut side: i8 = initial_side(model, 0.0);
    let mut slips_total = 0u64;
    let mut slips_measured = 0u64;
    if side != 0 && hs_of_side(model, side) <= 0.0 {
        phase = Phase::Slip;
        slips_total += 1;
    }
    let mut seg = Segment::new(model, 0.0, 0.0, 0.0, k_of_side(model, side), phase);
    let mut t = 0.0f64;
    let (mut d_t, mut dd_t) = seg.eval(0.0);
    let mut xs = Vec::with_capacity(g.n_samples + 1);
    let mut xus = Vec::with_capacity(g.n_samples + 1);
    xs.push(0.0);
    xus.push(0.0);
    let t0_measure = g.sample_of_t0 as f64 * h;
    for j in 1..=g.n_samples {
        let t_target = j as f64 * h;
        while t < t_target {
            let tb = if t + check >= t_target - 1e-12 * check {
                t_target
            } else {
                t + check
            };
            // Process events in (t, tb].
            loop {
                let (db, ddb) = seg.eval(tb);
                match next_event(model, &seg, phase, side, t, d_t, dd_t, tb, db, ddb, tol) {
                    None => {
                        t = tb;
                        d_t = db;
                        dd_t = ddb;
                        break;
                    }
                    Some((te, thr, ev)) => {
                        let xu_e = seg.xu(te);
                        match ev {
                            Event::ToSlip => {
                                phase = Phase::Slip;
                                slips_total += 1;
                                if te > t0_measure {
                                    slips_measured += 1;
                                }
                            }
                            Event::ToStick => phase = Phase::Stick,
                            Event::Zero => {
                                side = if side == 0 {
                                    initial_side(model, te)
                                } else {
                                    -side
                                };
                                if phase == Phase::Stick && hs_of_side(model, side) <= 0.0 {
                                    phase = Phase::Slip;
                                    slips_total += 1;
                                    if te > t0_measure {
                                        slips_measured += 1;
                                    }
                                }
                            }
                            Event::None => unreachable!(),
                        }
                        seg = Segment::new(model, te, thr, xu_e, k_of_side(model, side), phase);
                        t = te;
                        let (d, dd) = seg.eval(te);
                        d_t = d;
                        dd_t = dd;
                    }
                }
            }
        }
        let (d, _) = seg.eval(t_target);
        let xu = seg.xu(t_target);
        xs.push(xu + d);
        xus.push(xu);
    }
    RunOutput {
        sample_dt: h,
        x: xs,
        xu: xus,
        slips_total,
        slips_measured,
    }
}

/// Side of `dx` just after time `t` when `dx(t) = 0`: sign of `A cos(w t)`, or of
/// `-A w sin(w t)` if the slope vanishes; `0` if `A = 0` (nothing ever moves).
fn initial_side(model: &Model, t: f64) -> i8 {
    let (s, c) = (model.omega * t).sin_cos();
    let slope = model.p.a_x * c;
    if slope != 0.0 {
        sgn(slope)
    } else {
        sgn(-model.p.a_x * s)
    }
}

/// Earliest switch of the current segment in `(ta, tb]`: `(time, threshold, kind)`.
#[allow(clippy::too_many_arguments)]
fn next_event(
    model: &Model,
    seg: &Segment,
    phase: Phase,
    side: i8,
    ta: f64,
    da: f64,
    dda: f64,
    tb: f64,
    db: f64,
    ddb: f64,
    tol: f64,
) -> Option<(f64, f64, Event)> {
    // Candidates: (threshold, direction: +1 rising through it / -1 falling, kind).
    let mut cands: [(f64, f64, Event); 3] = [(0.0, 0.0, Event::None); 3];
    let mut nc = 0;
    let mut push = |c: (f64, f64, Event)| {
        cands[nc] = c;
        nc += 1;
    };
    if side == 0 {
        // dx = 0 and A = 0 (no motion) or at the very start: the side is fixed by the slope.
        if model.p.a_x == 0.0 {
            return None;
        }
    }
    match phase {
        Phase::Stick => {
            if side >= 0 {
                push((model.hs_pos, 1.0, Event::ToSlip));
            }
            if side <= 0 {
                push((-model.hs_neg, -1.0, Event::ToSlip));
            }
        }
        Phase::Slip => {
            if model.ls > 0.0 {
                if side > 0 {
                    push((model.ls, -1.0, Event::ToStick));
                } else if side < 0 {
                    push((-model.ls, 1.0, Event::ToStick));
                }
            }
        }
    }
    if side > 0 {
        push((0.0, -1.0, Event::Zero));
    } else if side < 0 {
        push((0.0, 1.0, Event::Zero));
    }
    let mut best: Option<(f64, f64, Event)> = None;
    for &(thr, dir, ev) in &cands[..nc] {
        let gfun = |d: f64| dir * (d - thr);
        let (mut a, mut ga) = (ta, gfun(da));
        let dd_a = dda;
        if ga >= 0.0 {
            // Starting on the threshold (just switched there): step off it inward.
            if dir * dd_a >= 0.0 {
                continue; // not moving inward: degenerate grazing, ignore
            }
            let p = ta + ((tb - ta) * 1e-9).max(4.0 * f64::EPSILON * ta.abs());
            if p >= tb {
                continue;
            }
            let (dp, _) = seg.eval(p);
            if gfun(dp) >= 0.0 {
                continue;
            }
            a = p;
            ga = gfun(dp);
        }
        let gb = gfun(db);
        let te = if gb >= 0.0 {
            brent(|t| gfun(seg.eval(t).0), a, tb, ga, gb, tol)
        } else if dir * dd_a > 0.0 && dir * ddb < 0.0 {
            // An extremum towards the threshold lies in (a, tb): is it beyond the threshold?
            let (_, ddp) = seg.eval(a);
            if dir * ddp <= 0.0 {
                continue;
            }
            let tm = brent(|t| seg.eval(t).1, a, tb, ddp, ddb, tol);
            let (dm, _) = seg.eval(tm);
            let gm = gfun(dm);
            if gm < 0.0 {
                continue;
            }
            brent(|t| gfun(seg.eval(t).0), a, tm, ga, gm, tol)
        } else {
            continue;
        };
        let better = match best {
            None => true,
            Some((tbst, _, _)) => te < tbst,
        };
        if better {
            best = Some((te, thr, ev));
        }
    }
    best
}
