//! The plate's Coulomb state at high acquisition rate, and the sliding analysis of the paper's
//! Fig. 4a-c and Fig. 3f-h.
//!
//! # What is recorded
//!
//! [`SlidingRecorder`] is an observer that, every `every` steps **inside chosen windows only**
//! (step ranges `(start, end]`), asks the engine for the grain-wall contacts of the bottom plate
//! ([`Needs::WALL_CONTACTS`]) and keeps one [`PlateSample`] per sampled step: the summed normal
//! force `F^N` (along the plate's normal, positive when it pushes the grains away), the summed
//! tangential force `F^T_x`, how many contacts there are, how many of them are at the contact
//! law's own Coulomb cap (`capped`: `|F_t| = mu |F_n|`, the grain slides on the plate), and the
//! mean unwrapped x of the two lowest layers and of the centre of mass. With `per_grain` it also
//! keeps every contact ([`GrainContactSample`]). Outside its windows the recorder is not due,
//! so the engine records nothing for it: zero cost when not asked, and the motion is
//! bit-identical with or without it (the engine's records never feed back into the forces).
//!
//! The sampling interval must resolve the 100 Hz driving: at least
//! [`MIN_SAMPLES_PER_PERIOD`] samples per period (`k <= 14` steps at the paper's
//! `dt = 1.35e-5 s`); the claims use [`DENSE_EVERY_STEPS`].
//!
//! # Sliding instants (fixed before any run)
//!
//! The paper (main text, Fig. 4a; SM, contact model): `F_c(t) = mu |F^N| - |F^T_x|` "is zero if
//! the grain and the plate surfaces slide on each other"; the sliding instants are those with
//! `F_c ~ 0`. Under the LAMMPS law a contact either sticks (`|F_t| < mu |F_n|`) or sits exactly
//! at the cap (`|F_t| = mu |F_n|`).
//!
//! **`F_c` is taken on the summed forces** of the plate on the grains touching it,
//! `F_c = mu |sum_j F^N_j| - |sum_j F^T_{x,j}|`, because (i) the paper's `F^T_x` is the plate's
//! total force throughout (Fig. 3f-h, and `dV_x^CM/dt = F^T_x / M_tot`), (ii) the quantity it is
//! compared with, the displacement of the bottom *layer*, needs a layer-level state, and (iii)
//! the summed `F_c` vanishes exactly when every touching grain is at its cap with the same sign
//! of `F^T_x` and no y component (`|sum F^T_x| <= sum |F^T_{x,j}| <= mu sum |F^N_j|`): the
//! bottom layer as a whole slides. The per-grain states are kept beside it (fraction of
//! contacts capped, fraction with a per-grain `F_c,j <= eps mu |F^N_j|`).
//!
//! A sample is classified ([`SlideClass`]) as
//! * `Flight` when no grain touches the plate (then `F^N = F^T_x = 0` and the paper's `F_c` is
//!   0 as well: flight is kept apart instead of being counted as sliding, see below);
//! * otherwise `Sliding` or `Stuck` by one of two definitions ([`Definition`]):
//!   - [`Definition::FcSummed`] (**the one the verdicts use**, the paper's observable):
//!     `F_c <= SLIDING_EPS * mu |F^N|` with [`SLIDING_EPS`] = 0.05;
//!   - [`Definition::CapAll`] (shown beside it): every touching grain is at the law's cap.
//!
//! The paper's literal `F_c ~ 0` also holds in flight; the analysis reports that reading too
//! (`sliding + flight`), beside the verdict's (sliding in contact only).
//!
//! # Displacements (Fig. 4b)
//!
//! With `X_b(t_i)` the mean unwrapped x of the bottom layer at sample `i`, each increment
//! `X_b(t_{i+1}) - X_b(t_i)` is split in halves between the classes of its two end samples
//! (trapezoid attribution: no class is favoured by where the increment is sampled), so that
//! `Delta X^b_sl + Delta X^b_st + Delta X^b_fl = X_b(t_last) - X_b(t_first)` exactly, and
//! `Delta X^b_ot = Delta X^b_st + Delta X^b_fl`.
//!
//! # Layers (Fig. 4c)
//!
//! The bottom layer and the one above it are fixed at the start of a window ([`Layers`]):
//! lattice rows 0 and 1 of the structure probe's assignment for ordered packings
//! ([`Layers::from_snapshot`]), and for random ones by height ([`Layers::by_height`]): with
//! `b_k` the lowest point of grain `k` above the plate's axis origin, the bottom layer is every
//! grain with `b_k - min b < LAYER_GAP_FRACTION * R_min`, the second layer the same rule applied
//! to the remaining grains.
//!
//! # Stick-slip (Fig. 4c)
//!
//! `Delta X(t) = X_b(t) - X_2(t)`. A *sliding interval* is a maximal run of at least
//! [`MIN_SLIDE_SAMPLES`] consecutive `Sliding` samples; its *end* `e` is its last sample, its
//! orientation `s_e` the sign of the bottom layer's displacement over the interval. Around each
//! end, `D_e(tau) = s_e (Delta X(t_e + tau) - Delta X(t_e))`; the paper's "slowly increases
//! during the sliding ... then suddenly decreases when the sliding condition ceases" is
//! `rise = D_e(0) - D_e(-w) > 0` and `drop = D_e(0) - D_e(+w) > 0` with
//! `w = RISE_DROP_PERIOD_FRACTION` of a driving period. The surrogate takes the same events at
//! `t_e + j T / SURROGATE_SHIFTS`, `j = 1 .. SURROGATE_SHIFTS - 1` (the same orientation, the
//! same series, every phase of the period but the sliding end's), averaged: what an end at an
//! unrelated time shows. The excesses over the surrogate, in units of the bottom layer's mean
//! `|X_b(t_e) - X_b(t_e - w)|`, are the run's stick-slip measure ([`StickSlip`]).
//!
//! # Frictional asymmetry (Fig. 3f-h)
//!
//! `gamma+- = |<F^T_x | v_x >< 0>| / |<v_x | v_x >< 0>|` over the samples, with `v_x` the summed
//! x velocity of the bottom layer (the paper: "`v_x = sum_j v_xj` where the index `j` refers to
//! the bottom particles"), and beside it of the grains touching the plate ([`Gammas`]).
//!
//! An identity constrains these numbers: with `S_F+-` and `S_v+-` the sums of `F^T_x` and of
//! `v_x` over the samples with `v_x >< 0`, `gamma+ / gamma- = (|S_F+| / S_v+) / (|S_F-| /
//! |S_v-|)`, and whenever the time mean of `F^T_x` vanishes (`S_F+ = -S_F-`: a steady state in
//! which the plate is the only horizontal force on the packing), `gamma+ / gamma- = |S_v-| /
//! S_v+` whatever the force law. Then `gamma+ < gamma-` exactly when the mean of `v_x` is
//! positive: "the drift occurs towards lower friction" restates the sign of the bottom layer's
//! mean velocity (tested in `tests/sliding.rs`).

use super::{Frame, Needs, Observer};
use crate::engine::Simulation;
use crate::observe::structure::Snapshot;
use crate::util::stats;
use serde::{Deserialize, Serialize};

/// `F_c <= SLIDING_EPS * mu |F^N|` is sliding. 5 %: a contact at the cap has `F_c = 0` up to
/// rounding, and one whose tangential force leans `18 deg` out of the x-z plane (frictionless
/// side walls let the grains move slightly along y) still has `F_c = (1 - cos 18 deg) mu |F^N|
/// = 0.049 mu |F^N|`; a sticking contact is counted as sliding only in the last 5 % of its
/// approach to the cap.
pub const SLIDING_EPS: f64 = 0.05;

/// Sampling interval of the dense recording in the claims, steps: 74 samples per 100 Hz period
/// at the paper's `dt = 1.35e-5 s` (above [`MIN_SAMPLES_PER_PERIOD`]).
pub const DENSE_EVERY_STEPS: u64 = 10;

/// The dense recording must take at least this many samples per driving period.
pub const MIN_SAMPLES_PER_PERIOD: f64 = 50.0;

/// A sliding interval needs at least this many consecutive sliding samples (3 x 10 steps =
/// 0.4 ms, 4 % of a period), so that a single flickering sample is not an event.
pub const MIN_SLIDE_SAMPLES: usize = 3;

/// The rise and drop of `Delta X` are taken over `w` = this fraction of a driving period
/// before and after the end of a sliding interval (1.25 ms at 100 Hz).
pub const RISE_DROP_PERIOD_FRACTION: f64 = 0.125;

/// The aligned average is kept for `tau` in `[-H, H]`, `H` = this many driving periods.
pub const ALIGN_HALF_WINDOW_PERIODS: f64 = 0.5;

/// The surrogate averages the shifts `j T / SURROGATE_SHIFTS`, `j = 1 .. SURROGATE_SHIFTS - 1`.
pub const SURROGATE_SHIFTS: usize = 8;

/// Random packings: a layer is the grains whose lowest point lies within this fraction of the
/// smallest radius of the layer's lowest grain (1.5 mm for the random scene).
pub const LAYER_GAP_FRACTION: f64 = 1.0;

/// What the recorder and the layer rules refuse.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SlidingError {
    /// The sampling interval is 0.
    #[error("sliding recorder: sampling interval of 0 steps (must be >= 1)")]
    Every,
    /// A window is empty or the windows overlap / are not in increasing order.
    #[error("sliding recorder: window {index} = ({start}, {end}] steps: windows must satisfy start < end and follow each other without overlap")]
    Window { index: usize, start: u64, end: u64 },
    /// The wall index does not exist.
    #[error("sliding recorder: wall {wall} does not exist (the simulation has {walls} walls)")]
    Wall { wall: usize, walls: usize },
    /// Too few samples per driving period.
    #[error("sliding recorder: {every} steps of {dt} s give {per_period:.1} samples per driving period; need at least {MIN_SAMPLES_PER_PERIOD}")]
    Resolution {
        every: u64,
        dt: f64,
        per_period: f64,
    },
    /// A layer came out empty.
    #[error("layers ({rule:?}): the {which} layer is empty")]
    EmptyLayer {
        rule: LayerRule,
        which: &'static str,
    },
}

/// How the two lowest layers were found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LayerRule {
    /// Lattice rows 0 and 1 of the structure probe's assignment (ordered packings).
    LatticeRows,
    /// By the height of the grains' lowest points (random packings; module docs).
    Height,
}

/// The bottom layer and the one just above it, as grain indices (state order, increasing).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Layers {
    pub rule: LayerRule,
    pub bottom: Vec<usize>,
    pub second: Vec<usize>,
}

impl Layers {
    /// Ordered packings: the grains the snapshot assigns to lattice row 0 (bottom) and row 1.
    /// Off-site grains belong to no layer.
    pub fn from_snapshot(snap: &Snapshot) -> Result<Layers, SlidingError> {
        let row = |r: usize| -> Vec<usize> {
            snap.assignment
                .iter()
                .enumerate()
                .filter(|(_, s)| s.is_some_and(|s| s.row == r))
                .map(|(k, _)| k)
                .collect()
        };
        Layers::checked(LayerRule::LatticeRows, row(0), row(1))
    }

    /// Random packings: by the height of the lowest point of each grain along the normal of
    /// wall `wall` (module docs).
    pub fn by_height(sim: &Simulation, wall: usize) -> Result<Layers, SlidingError> {
        let w = sim.walls.get(wall).ok_or(SlidingError::Wall {
            wall,
            walls: sim.walls.len(),
        })?;
        let s = &sim.state;
        let low: Vec<f64> = (0..s.len())
            .map(|k| w.sign * s.pos[k][w.axis] - s.radius[k])
            .collect();
        let rmin = s.radius.iter().cloned().fold(f64::INFINITY, f64::min);
        let gap = LAYER_GAP_FRACTION * rmin;
        let all: Vec<usize> = (0..s.len()).collect();
        let layer = |cands: &[usize]| -> Vec<usize> {
            let m = cands.iter().map(|&k| low[k]).fold(f64::INFINITY, f64::min);
            cands
                .iter()
                .copied()
                .filter(|&k| low[k] - m < gap)
                .collect()
        };
        let bottom = layer(&all);
        let rest: Vec<usize> = all.into_iter().filter(|k| !bottom.contains(k)).collect();
        let second = layer(&rest);
        Layers::checked(LayerRule::Height, bottom, second)
    }

    fn checked(
        rule: LayerRule,
        bottom: Vec<usize>,
        second: Vec<usize>,
    ) -> Result<Layers, SlidingError> {
        if bottom.is_empty() {
            return Err(SlidingError::EmptyLayer {
                rule,
                which: "bottom",
            });
        }
        if second.is_empty() {
            return Err(SlidingError::EmptyLayer {
                rule,
                which: "second",
            });
        }
        Ok(Layers {
            rule,
            bottom,
            second,
        })
    }
}

/// One sampled step of the bottom plate (forces in N on the grains, positions in m, velocities
/// in m/s).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct PlateSample {
    /// The step.
    pub step: u64,
    /// `sum_j F^N_j` along the plate's normal (positive: pushes the grains off the plate).
    pub normal: f64,
    /// `sum_j F^T_{x,j}`.
    pub tangential_x: f64,
    /// Grains touching the plate.
    pub contacts: u32,
    /// Of which at the law's Coulomb cap.
    pub capped: u32,
    /// Of which with a per-grain `F_c,j = mu |F^N_j| - |F^T_{x,j}| <= SLIDING_EPS mu |F^N_j|`.
    pub fc_small: u32,
    /// `sum v_x` of the grains touching the plate.
    pub vx_touching: f64,
    /// `sum v_x` of the bottom layer (0 without layers).
    pub vx_bottom: f64,
    /// Mean unwrapped x of the bottom layer (0 without layers).
    pub x_bottom: f64,
    /// Mean unwrapped x of the second layer (0 without layers).
    pub x_second: f64,
    /// Unwrapped x of the centre of mass.
    pub x_cm: f64,
}

impl PlateSample {
    /// `F_c = mu |F^N| - |F^T_x|` on the summed forces, N.
    pub fn fc(&self, mu: f64) -> f64 {
        mu * self.normal.abs() - self.tangential_x.abs()
    }
}

/// One grain's contact with the plate in one sample (recorders with `per_grain`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GrainContactSample {
    /// Index of the sample in [`SlidingRecord::samples`].
    pub sample: u32,
    /// Index of the grain in the state.
    pub grain: u32,
    /// `F^N_j` along the plate's normal, N.
    pub normal: f64,
    /// `F^T_{x,j}`, N.
    pub tangential_x: f64,
    /// `|F^T_j|` (all components), N.
    pub tangential_abs: f64,
    /// At the law's cap.
    pub capped: bool,
}

impl GrainContactSample {
    /// The per-grain `F_c,j = mu |F^N_j| - |F^T_{x,j}|`, N.
    pub fn fc(&self, mu: f64) -> f64 {
        mu * self.normal.abs() - self.tangential_x.abs()
    }
}

/// What a [`SlidingRecorder`] kept.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SlidingRecord {
    /// Time step, s.
    pub dt: f64,
    /// Sampling interval, steps.
    pub every: u64,
    /// Friction coefficient of the plate's law.
    pub mu: f64,
    /// The driving period of the plate, s (`NaN` for a static plate).
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub period: f64,
    /// The windows, `(start, end]` in steps.
    pub windows: Vec<(u64, u64)>,
    pub layers: Option<Layers>,
    pub samples: Vec<PlateSample>,
    /// Every contact of every sample (empty unless `per_grain`).
    pub grains: Vec<GrainContactSample>,
}

impl SlidingRecord {
    /// Samples per driving period (`NaN` for a static plate).
    pub fn period_samples(&self) -> f64 {
        self.period / (self.every as f64 * self.dt)
    }
}

/// Dense recording of the bottom plate's Coulomb state inside chosen windows (module docs).
///
/// The schedule moves from window to window: after its last sample in a window the recorder
/// sets its origin to the next window's start ([`Observer::origin`] is read anew after every
/// sample), and after the last window it is never due again.
pub struct SlidingRecorder {
    wall: usize,
    axis: usize,
    sign: f64,
    every: u64,
    windows: Vec<(u64, u64)>,
    current: usize,
    origin: u64,
    per_grain: bool,
    periods: [f64; 3],
    record: SlidingRecord,
}

impl SlidingRecorder {
    /// Record wall `wall` every `every` steps in the windows `(start, end]` (steps, increasing,
    /// not overlapping; a window shorter than `every` holds no sample and is dropped). `layers`
    /// adds the two lowest layers' positions; `per_grain` keeps every contact. A vibrating wall
    /// must be sampled at least [`MIN_SAMPLES_PER_PERIOD`] times per period.
    pub fn new(
        sim: &Simulation,
        wall: usize,
        every: u64,
        windows: &[(u64, u64)],
        layers: Option<Layers>,
        per_grain: bool,
    ) -> Result<SlidingRecorder, SlidingError> {
        if every == 0 {
            return Err(SlidingError::Every);
        }
        let w = sim.walls.get(wall).ok_or(SlidingError::Wall {
            wall,
            walls: sim.walls.len(),
        })?;
        let mut prev_end = 0u64;
        for (i, &(a, b)) in windows.iter().enumerate() {
            if a >= b || (i > 0 && a < prev_end) {
                return Err(SlidingError::Window {
                    index: i,
                    start: a,
                    end: b,
                });
            }
            prev_end = b;
        }
        let period = if w.motion.amplitude != 0.0 && w.motion.omega > 0.0 {
            std::f64::consts::TAU / w.motion.omega
        } else {
            f64::NAN
        };
        let per_period = period / (every as f64 * sim.dt);
        if per_period < MIN_SAMPLES_PER_PERIOD {
            return Err(SlidingError::Resolution {
                every,
                dt: sim.dt,
                per_period,
            });
        }
        let kept: Vec<(u64, u64)> = windows
            .iter()
            .copied()
            .filter(|&(a, b)| b - a >= every)
            .collect();
        let mut r = SlidingRecorder {
            wall,
            axis: w.axis,
            sign: w.sign,
            every,
            windows: kept.clone(),
            current: 0,
            origin: 0,
            per_grain,
            periods: sim.geom.periods(),
            record: SlidingRecord {
                dt: sim.dt,
                every,
                mu: w.coeffs.mu,
                period,
                windows: kept,
                layers,
                samples: Vec::new(),
                grains: Vec::new(),
            },
        };
        r.origin = r.window_origin();
        Ok(r)
    }

    /// The origin for the current window, or one that is never due after the last.
    fn window_origin(&self) -> u64 {
        match self.windows.get(self.current) {
            Some(&(a, _)) => a,
            None => u64::MAX - self.every,
        }
    }

    /// The record.
    pub fn finish(self) -> SlidingRecord {
        self.record
    }
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

impl Observer for SlidingRecorder {
    fn every(&self) -> u64 {
        self.every
    }
    fn origin(&self) -> u64 {
        self.origin
    }
    fn needs(&self) -> Needs {
        Needs::WALL_CONTACTS
    }
    fn observe(&mut self, f: &Frame) {
        let sim = f.sim;
        let step = sim.step;
        // windows that ended before this step (e.g. while the recorder was not driven)
        while self
            .windows
            .get(self.current)
            .is_some_and(|&(_, end)| end < step)
        {
            self.current += 1;
        }
        let window = self.windows.get(self.current).copied();
        if let Some((_, end)) = window.filter(|&(a, e)| a < step && step <= e) {
            self.record_sample(f);
            // the next sample would fall beyond this window: move to the next one
            if step + self.every > end {
                self.current += 1;
            }
        }
        self.origin = self.window_origin();
    }
}

impl SlidingRecorder {
    fn record_sample(&mut self, f: &Frame) {
        let sim = f.sim;
        let index = self.record.samples.len() as u32;
        let grains = if self.per_grain {
            Some((&mut self.record.grains, index))
        } else {
            None
        };
        let mut s = plate_sample(sim, self.wall, self.axis, self.sign, self.record.mu, grains);
        if let Some(l) = &self.record.layers {
            let ux = |k: usize| sim.state.unwrapped(k, self.periods)[0];
            let mean_x = |g: &[usize]| g.iter().map(|&k| ux(k)).sum::<f64>() / g.len() as f64;
            s.x_bottom = mean_x(&l.bottom);
            s.x_second = mean_x(&l.second);
            s.vx_bottom = l.bottom.iter().map(|&k| sim.state.vel[k][0]).sum();
        }
        s.x_cm = f.cm().0[0];
        self.record.samples.push(s);
    }
}

/// The contact part of a [`PlateSample`] of wall `wall` (normal along `axis` with `sign`, law
/// friction `mu`) at the simulation's current step: the summed forces, the contact counts and
/// the touching grains' `sum v_x` (the layer and centre-of-mass fields are left 0). With
/// `grains`, every contact is pushed there as sample `index`. Shared by [`SlidingRecorder`]
/// and [`SlidingCounter`], so that both classify the same numbers.
fn plate_sample(
    sim: &Simulation,
    wall: usize,
    axis: usize,
    sign: f64,
    mu: f64,
    mut grains: Option<(&mut Vec<GrainContactSample>, u32)>,
) -> PlateSample {
    let mut s = PlateSample {
        step: sim.step,
        ..Default::default()
    };
    for c in sim.wall_contacts(wall) {
        let k = c.grain as usize;
        let n_along = c.normal[axis] * sign;
        let n_abs = norm(c.normal);
        s.normal += n_along;
        s.tangential_x += c.tangential[0];
        s.contacts += 1;
        s.capped += c.capped as u32;
        if mu * n_abs - c.tangential[0].abs() <= SLIDING_EPS * mu * n_abs {
            s.fc_small += 1;
        }
        s.vx_touching += sim.state.vel[k][0];
        if let Some((out, index)) = grains.as_mut() {
            out.push(GrainContactSample {
                sample: *index,
                grain: c.grain,
                normal: n_along,
                tangential_x: c.tangential[0],
                tangential_abs: norm(c.tangential),
                capped: c.capped,
            });
        }
    }
    s
}

/// A streaming [`SlidingFraction`]: every `every` steps inside one window `(start, end]` it
/// takes the bottom plate's contact state ([`Needs::WALL_CONTACTS`], the same numbers as a
/// [`SlidingRecorder`]'s samples), classifies it under both [`Definition`]s ([`classify`]) and
/// keeps only counts, so its memory does not grow with the window (a 100 s window at
/// `dt = 1.35e-5 s` sampled every 10 steps is 7.4e5 samples, 70 MB as a record). Its
/// [`SlidingCounter::finish`] equals [`sliding_fraction`] of the record a recorder with the
/// same wall, interval and window keeps (tested in `tests/sliding.rs`). Outside its window it
/// is never due: zero cost, and the motion is bit-identical with or without it.
pub struct SlidingCounter {
    wall: usize,
    axis: usize,
    sign: f64,
    mu: f64,
    every: u64,
    window: (u64, u64),
    origin: u64,
    samples: usize,
    contact_samples: usize,
    sliding_fc: usize,
    sliding_cap: usize,
    contacts: u64,
    capped: u64,
    fc_small: u64,
}

impl SlidingCounter {
    /// Count wall `wall` every `every` steps in the window `(start, end]` (steps). Refuses what
    /// [`SlidingRecorder::new`] refuses: an interval of 0, a missing wall, an empty window
    /// (`start >= end`), and fewer than [`MIN_SAMPLES_PER_PERIOD`] samples per period of a
    /// vibrating wall.
    pub fn new(
        sim: &Simulation,
        wall: usize,
        every: u64,
        window: (u64, u64),
    ) -> Result<SlidingCounter, SlidingError> {
        // the same checks, with the same messages, as the recorder of this one window
        let rec = SlidingRecorder::new(sim, wall, every, &[window], None, false)?;
        let w = &sim.walls[wall];
        let mut c = SlidingCounter {
            wall,
            axis: w.axis,
            sign: w.sign,
            mu: w.coeffs.mu,
            every,
            window,
            origin: 0,
            samples: 0,
            contact_samples: 0,
            sliding_fc: 0,
            sliding_cap: 0,
            contacts: 0,
            capped: 0,
            fc_small: 0,
        };
        // a window shorter than the interval holds no sample (the recorder drops it)
        c.origin = if rec.windows.is_empty() {
            u64::MAX - every
        } else {
            window.0
        };
        Ok(c)
    }

    /// The fraction over the samples taken (`NaN` fractions without a contact sample).
    pub fn finish(&self) -> SlidingFraction {
        let nc = self.contact_samples as f64;
        let contacts = self.contacts as f64;
        SlidingFraction {
            samples: self.samples,
            contact_samples: self.contact_samples,
            sliding_fc: self.sliding_fc,
            sliding_cap: self.sliding_cap,
            fraction_fc: self.sliding_fc as f64 / nc,
            fraction_cap: self.sliding_cap as f64 / nc,
            grain_capped_fraction: self.capped as f64 / contacts,
            grain_fc_small_fraction: self.fc_small as f64 / contacts,
        }
    }
}

impl Observer for SlidingCounter {
    fn every(&self) -> u64 {
        self.every
    }
    fn origin(&self) -> u64 {
        self.origin
    }
    fn needs(&self) -> Needs {
        Needs::WALL_CONTACTS
    }
    fn observe(&mut self, f: &Frame) {
        let step = f.sim.step;
        let (a, e) = self.window;
        if a < step && step <= e {
            let s = plate_sample(f.sim, self.wall, self.axis, self.sign, self.mu, None);
            self.samples += 1;
            if s.contacts > 0 {
                self.contact_samples += 1;
                self.contacts += s.contacts as u64;
                self.capped += s.capped as u64;
                self.fc_small += s.fc_small as u64;
            }
            if classify(&s, self.mu, Definition::FcSummed) == SlideClass::Sliding {
                self.sliding_fc += 1;
            }
            if classify(&s, self.mu, Definition::CapAll) == SlideClass::Sliding {
                self.sliding_cap += 1;
            }
        }
        if step + self.every > e {
            // the next sample would fall beyond the window: never due again
            self.origin = u64::MAX - self.every;
        }
    }
}

/// How a sample in contact is decided sliding or stuck (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Definition {
    /// `F_c <= SLIDING_EPS mu |F^N|` on the summed forces (the verdicts' definition).
    FcSummed,
    /// Every touching grain at the law's Coulomb cap.
    CapAll,
}

/// The state of the bottom plate's contact in one sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SlideClass {
    Sliding,
    Stuck,
    /// No grain touches the plate.
    Flight,
}

/// The class of one sample under `def` (module docs).
pub fn classify(s: &PlateSample, mu: f64, def: Definition) -> SlideClass {
    if s.contacts == 0 {
        return SlideClass::Flight;
    }
    let sliding = match def {
        Definition::FcSummed => s.fc(mu) <= SLIDING_EPS * mu * s.normal.abs(),
        Definition::CapAll => s.capped == s.contacts,
    };
    if sliding {
        SlideClass::Sliding
    } else {
        SlideClass::Stuck
    }
}

/// The classes of every sample of a record under `def`.
pub fn classes(rec: &SlidingRecord, def: Definition) -> Vec<SlideClass> {
    rec.samples
        .iter()
        .map(|s| classify(s, rec.mu, def))
        .collect()
}

/// The bottom layer's displacement split by the class of the instants (module docs), m.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Decomposition {
    /// Samples used.
    pub samples: usize,
    /// Time from the first to the last sample, s.
    pub span: f64,
    /// `X_cm(t_last) - X_cm(t_first)`.
    pub dx_cm: f64,
    /// `X_b(t_last) - X_b(t_first)` = the sum of the three parts.
    pub dx_bottom: f64,
    /// `Delta X^b_sl`.
    pub dx_sliding: f64,
    /// The stuck part of `Delta X^b_ot`.
    pub dx_stuck: f64,
    /// The flight part of `Delta X^b_ot`.
    pub dx_flight: f64,
    /// Fractions of the samples in each class.
    pub time_sliding: f64,
    pub time_stuck: f64,
    pub time_flight: f64,
    /// Per block of `block_samples` increments: `[sliding, stuck, flight, cm]` displacements.
    pub blocks: Vec<[f64; 4]>,
}

impl Decomposition {
    /// `Delta X^b_ot = Delta X^b_st + Delta X^b_fl`.
    pub fn dx_other(&self) -> f64 {
        self.dx_stuck + self.dx_flight
    }
}

/// Split the bottom layer's displacement of `samples` by `classes` (same length), with block
/// sums over `block_samples` increments (the last, partial block dropped from the blocks only).
pub fn decompose(
    samples: &[PlateSample],
    classes: &[SlideClass],
    dt_sample: f64,
    block_samples: usize,
) -> Decomposition {
    let n = samples.len().min(classes.len());
    let slot = |c: SlideClass| match c {
        SlideClass::Sliding => 0usize,
        SlideClass::Stuck => 1,
        SlideClass::Flight => 2,
    };
    let mut tot = [0.0f64; 3];
    let mut blocks = Vec::new();
    let mut blk = [0.0f64; 4];
    let bs = block_samples.max(1);
    for i in 0..n.saturating_sub(1) {
        let d = samples[i + 1].x_bottom - samples[i].x_bottom;
        for c in [classes[i], classes[i + 1]] {
            tot[slot(c)] += 0.5 * d;
            blk[slot(c)] += 0.5 * d;
        }
        blk[3] += samples[i + 1].x_cm - samples[i].x_cm;
        if (i + 1) % bs == 0 {
            blocks.push(blk);
            blk = [0.0; 4];
        }
    }
    let count = |c: SlideClass| classes[..n].iter().filter(|&&x| x == c).count() as f64;
    let nf = n.max(1) as f64;
    Decomposition {
        samples: n,
        span: n.saturating_sub(1) as f64 * dt_sample,
        dx_cm: if n > 0 {
            samples[n - 1].x_cm - samples[0].x_cm
        } else {
            0.0
        },
        dx_bottom: if n > 0 {
            samples[n - 1].x_bottom - samples[0].x_bottom
        } else {
            0.0
        },
        dx_sliding: tot[0],
        dx_stuck: tot[1],
        dx_flight: tot[2],
        time_sliding: count(SlideClass::Sliding) / nf,
        time_stuck: count(SlideClass::Stuck) / nf,
        time_flight: count(SlideClass::Flight) / nf,
        blocks,
    }
}

/// A ratio with its standard error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Ratio {
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub value: f64,
    /// Delta-method standard error from the blocks (`NaN` with fewer than two).
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub se: f64,
    pub blocks: usize,
}

/// `sum(num) / sum(den)` over blocks with the delta-method error of a ratio of means,
/// `se = sqrt(sum_b (num_b - r den_b)^2 / (n (n - 1))) / |mean(den)|`.
pub fn block_ratio(num: &[f64], den: &[f64]) -> Ratio {
    let n = num.len().min(den.len());
    let sn: f64 = num[..n].iter().sum();
    let sd: f64 = den[..n].iter().sum();
    let r = sn / sd;
    let se = if n >= 2 {
        let md = sd / n as f64;
        let ss: f64 = (0..n).map(|b| (num[b] - r * den[b]).powi(2)).sum();
        (ss / (n as f64 * (n as f64 - 1.0))).sqrt() / md.abs()
    } else {
        f64::NAN
    };
    Ratio {
        value: r,
        se,
        blocks: n,
    }
}

/// The fractions of `X_cm`'s net displacement carried by each class, with block errors.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Fractions {
    /// `Delta X^b_sl / Delta X_cm` (the verdicts' quantity).
    pub sliding: Ratio,
    /// `Delta X^b_ot / Delta X_cm`.
    pub other: Ratio,
    /// `(Delta X^b_sl + Delta X^b_fl) / Delta X_cm`: the literal `F_c ~ 0` reading.
    pub sliding_or_flight: Ratio,
}

/// [`Fractions`] of a decomposition, from its blocks.
pub fn fractions(d: &Decomposition) -> Fractions {
    let col = |f: &dyn Fn(&[f64; 4]) -> f64| d.blocks.iter().map(f).collect::<Vec<f64>>();
    let cm = col(&|b| b[3]);
    Fractions {
        sliding: block_ratio(&col(&|b| b[0]), &cm),
        other: block_ratio(&col(&|b| b[1] + b[2]), &cm),
        sliding_or_flight: block_ratio(&col(&|b| b[0] + b[2]), &cm),
    }
}

/// Maximal runs of at least `min_len` consecutive `Sliding` samples: `(first, last)` indices.
pub fn sliding_intervals(classes: &[SlideClass], min_len: usize) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < classes.len() {
        if classes[i] != SlideClass::Sliding {
            i += 1;
            continue;
        }
        let a = i;
        while i + 1 < classes.len() && classes[i + 1] == SlideClass::Sliding {
            i += 1;
        }
        if i + 1 - a >= min_len.max(1) {
            out.push((a, i));
        }
        i += 1;
    }
    out
}

/// The stick-slip measure of one run (module docs); lengths in m.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StickSlip {
    /// Sliding intervals found / ends used (the aligned window and every shift must fit).
    pub intervals: usize,
    pub events: usize,
    /// `w` and `H` in samples.
    pub w: usize,
    pub half_window: usize,
    /// Means over events of `rise`, `drop`, their surrogates, and the scale
    /// `|X_b(t_e) - X_b(t_e - w)|`.
    pub rise: f64,
    pub drop: f64,
    pub rise_surrogate: f64,
    pub drop_surrogate: f64,
    pub scale: f64,
    /// `(rise - rise_surrogate) / scale` and its standard error over events.
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub rel_rise: f64,
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub rel_rise_se: f64,
    /// `(drop - drop_surrogate) / scale` and its standard error over events.
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub rel_drop: f64,
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub rel_drop_se: f64,
    /// `<D_e(tau)>` for `tau = -H .. H` samples, and its surrogate.
    pub aligned: Vec<f64>,
    pub aligned_surrogate: Vec<f64>,
}

/// The stick-slip measure of `samples` classified by `classes`, with `period_samples` samples
/// per driving period; `None` when no event fits.
pub fn stick_slip(
    samples: &[PlateSample],
    classes: &[SlideClass],
    period_samples: f64,
) -> Option<StickSlip> {
    let n = samples.len().min(classes.len());
    if !(period_samples.is_finite() && period_samples > 0.0) || n == 0 {
        return None;
    }
    let w = ((RISE_DROP_PERIOD_FRACTION * period_samples).round() as usize).max(1);
    let h = ((ALIGN_HALF_WINDOW_PERIODS * period_samples).round() as usize).max(w);
    let shifts: Vec<usize> = (1..SURROGATE_SHIFTS)
        .map(|j| (j as f64 * period_samples / SURROGATE_SHIFTS as f64).round() as usize)
        .collect();
    let max_shift = shifts.iter().copied().max().unwrap_or(0);
    let dxl: Vec<f64> = samples[..n]
        .iter()
        .map(|s| s.x_bottom - s.x_second)
        .collect();
    let xb: Vec<f64> = samples[..n].iter().map(|s| s.x_bottom).collect();
    let intervals = sliding_intervals(&classes[..n], MIN_SLIDE_SAMPLES);
    let (mut d_rise, mut d_drop, mut scale) = (Vec::new(), Vec::new(), Vec::new());
    let (mut rise, mut drop, mut rise_s, mut drop_s) = (0.0, 0.0, 0.0, 0.0);
    let mut aligned = vec![0.0; 2 * h + 1];
    let mut aligned_s = vec![0.0; 2 * h + 1];
    for &(a, e) in &intervals {
        if e < h || e + max_shift + h >= n {
            continue;
        }
        let o = (xb[e] - xb[a]).signum();
        if o == 0.0 || !o.is_finite() {
            continue;
        }
        let d = |c: usize, j: usize| o * (dxl[j] - dxl[c]);
        let r = d(e, e) - d(e, e - w);
        let p = d(e, e) - d(e, e + w);
        let (mut rs, mut ps) = (0.0, 0.0);
        for &sh in &shifts {
            let c = e + sh;
            rs += d(c, c) - d(c, c - w);
            ps += d(c, c) - d(c, c + w);
            for (t, v) in aligned_s.iter_mut().enumerate() {
                *v += d(c, c + t - h) / shifts.len() as f64;
            }
        }
        rs /= shifts.len() as f64;
        ps /= shifts.len() as f64;
        for (t, v) in aligned.iter_mut().enumerate() {
            *v += d(e, e + t - h);
        }
        rise += r;
        drop += p;
        rise_s += rs;
        drop_s += ps;
        d_rise.push(r - rs);
        d_drop.push(p - ps);
        scale.push((xb[e] - xb[e - w]).abs());
    }
    let m = d_rise.len();
    if m == 0 {
        return None;
    }
    let mf = m as f64;
    for v in aligned.iter_mut().chain(aligned_s.iter_mut()) {
        *v /= mf;
    }
    let sc = stats::mean(&scale);
    Some(StickSlip {
        intervals: intervals.len(),
        events: m,
        w,
        half_window: h,
        rise: rise / mf,
        drop: drop / mf,
        rise_surrogate: rise_s / mf,
        drop_surrogate: drop_s / mf,
        scale: sc,
        rel_rise: stats::mean(&d_rise) / sc,
        rel_rise_se: stats::std_error(&d_rise) / sc,
        rel_drop: stats::mean(&d_drop) / sc,
        rel_drop_se: stats::std_error(&d_drop) / sc,
        aligned,
        aligned_surrogate: aligned_s,
    })
}

/// `gamma+-` of one velocity (module docs), N s/m, with block errors.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Gammas {
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub plus: f64,
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub minus: f64,
    /// `gamma+ - gamma-` and its standard error over blocks.
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub diff: f64,
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub diff_se: f64,
    /// Samples with `v_x > 0` and `v_x < 0`.
    pub n_plus: usize,
    pub n_minus: usize,
}

impl Gammas {
    /// `|gamma+ - gamma-| > k se`.
    pub fn significant(&self, k: f64) -> bool {
        self.diff.abs() > k * self.diff_se
    }
}

fn gamma_pm(force: &[f64], vel: &[f64]) -> (f64, f64, usize, usize) {
    let side = |pos: bool| {
        let (mut f, mut v, mut n) = (0.0, 0.0, 0usize);
        for (&fi, &vi) in force.iter().zip(vel) {
            if (pos && vi > 0.0) || (!pos && vi < 0.0) {
                f += fi;
                v += vi;
                n += 1;
            }
        }
        let g = if n == 0 {
            f64::NAN
        } else {
            (f / n as f64).abs() / (v / n as f64).abs()
        };
        (g, n)
    };
    let (p, np) = side(true);
    let (m, nm) = side(false);
    (p, m, np, nm)
}

/// `gamma+-` of `force` against `vel` (same length), with the error of their difference from
/// blocks of `block_samples` samples.
pub fn gammas(force: &[f64], vel: &[f64], block_samples: usize) -> Gammas {
    let (plus, minus, n_plus, n_minus) = gamma_pm(force, vel);
    let bs = block_samples.max(1);
    let diffs: Vec<f64> = force
        .chunks_exact(bs)
        .zip(vel.chunks_exact(bs))
        .map(|(f, v)| {
            let (p, m, _, _) = gamma_pm(f, v);
            p - m
        })
        .filter(|d| d.is_finite())
        .collect();
    Gammas {
        plus,
        minus,
        diff: plus - minus,
        diff_se: stats::std_error(&diffs),
        n_plus,
        n_minus,
    }
}

/// How often the bottom layer slides on the plate: the measurement behind the supplement's
/// "for packings higher than N = 5 the sliding condition is never satisfied".
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SlidingFraction {
    pub samples: usize,
    /// Samples with at least one grain on the plate.
    pub contact_samples: usize,
    /// Samples sliding under [`Definition::FcSummed`] / [`Definition::CapAll`].
    pub sliding_fc: usize,
    pub sliding_cap: usize,
    /// `sliding_fc / contact_samples` (`NaN` without contact).
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub fraction_fc: f64,
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub fraction_cap: f64,
    /// Fractions of the touching contacts that are capped, over all samples' contacts.
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub grain_capped_fraction: f64,
    /// Fraction of the contacts with a per-grain `F_c,j <= SLIDING_EPS mu |F^N_j|`.
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub grain_fc_small_fraction: f64,
}

/// The sliding fraction of a record (no layers needed).
pub fn sliding_fraction(rec: &SlidingRecord) -> SlidingFraction {
    let contact: Vec<&PlateSample> = rec.samples.iter().filter(|s| s.contacts > 0).collect();
    let fc = classes(rec, Definition::FcSummed)
        .iter()
        .filter(|&&c| c == SlideClass::Sliding)
        .count();
    let cap = classes(rec, Definition::CapAll)
        .iter()
        .filter(|&&c| c == SlideClass::Sliding)
        .count();
    let nc = contact.len() as f64;
    let contacts: f64 = contact.iter().map(|s| s.contacts as f64).sum();
    SlidingFraction {
        samples: rec.samples.len(),
        contact_samples: contact.len(),
        sliding_fc: fc,
        sliding_cap: cap,
        fraction_fc: fc as f64 / nc,
        fraction_cap: cap as f64 / nc,
        grain_capped_fraction: contact.iter().map(|s| s.capped as f64).sum::<f64>() / contacts,
        grain_fc_small_fraction: contact.iter().map(|s| s.fc_small as f64).sum::<f64>() / contacts,
    }
}

/// Drive `sim` for `steps` steps recording its bottom plate every `every` steps and return the
/// sliding fraction: the measurement for any packing (e.g. the vertically stacked packings of
/// the scaling claim), with no layers needed. Errors: no bottom plate, a bad interval, or the
/// engine's errors.
pub fn measure_sliding_fraction(
    sim: &mut Simulation,
    steps: u64,
    every: u64,
) -> Result<SlidingFraction, String> {
    let b = super::bottom_wall(sim)
        .ok_or("sliding fraction: no bottom plate (a wall facing against gravity)")?;
    let s0 = sim.step;
    let mut rec = SlidingRecorder::new(sim, b, every, &[(s0, s0 + steps)], None, false)
        .map_err(|e| e.to_string())?;
    super::drive(sim, steps, &mut [&mut rec]).map_err(|e| e.to_string())?;
    Ok(sliding_fraction(&rec.finish()))
}

/// Everything the claim keeps of one run's record (module docs for every quantity).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SlidingAnalysis {
    pub mu: f64,
    pub eps: f64,
    /// Sampling interval, steps, and samples per driving period.
    pub every: u64,
    /// Time between samples, s.
    pub dt_sample: f64,
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub period_samples: f64,
    pub layer_rule: Option<LayerRule>,
    pub bottom_grains: usize,
    pub second_grains: usize,
    /// The verdicts' reading ([`Definition::FcSummed`]) and the cap reading beside it.
    pub decomposition: Decomposition,
    pub decomposition_cap: Decomposition,
    pub fractions: Fractions,
    pub fractions_cap: Fractions,
    /// Fraction of the samples the two definitions classify alike.
    pub agreement: f64,
    pub stick_slip: Option<StickSlip>,
    pub stick_slip_cap: Option<StickSlip>,
    /// `gamma+-` against the bottom layer's summed `v_x` (verdicts) and against the touching
    /// grains' (beside it).
    pub gammas_bottom: Gammas,
    pub gammas_touching: Gammas,
    pub sliding_fraction: SlidingFraction,
}

/// Analyse a record with layers; blocks of `block_samples` samples for the errors.
pub fn analyse(rec: &SlidingRecord, block_samples: usize) -> SlidingAnalysis {
    let fc = classes(rec, Definition::FcSummed);
    let cap = classes(rec, Definition::CapAll);
    let dts = rec.every as f64 * rec.dt;
    let d = decompose(&rec.samples, &fc, dts, block_samples);
    let dc = decompose(&rec.samples, &cap, dts, block_samples);
    let n = fc.len();
    let agree = fc.iter().zip(&cap).filter(|(a, b)| a == b).count();
    let ps = rec.period_samples();
    let ft: Vec<f64> = rec.samples.iter().map(|s| s.tangential_x).collect();
    let vb: Vec<f64> = rec.samples.iter().map(|s| s.vx_bottom).collect();
    let vt: Vec<f64> = rec.samples.iter().map(|s| s.vx_touching).collect();
    SlidingAnalysis {
        mu: rec.mu,
        eps: SLIDING_EPS,
        every: rec.every,
        dt_sample: dts,
        period_samples: ps,
        layer_rule: rec.layers.as_ref().map(|l| l.rule),
        bottom_grains: rec.layers.as_ref().map_or(0, |l| l.bottom.len()),
        second_grains: rec.layers.as_ref().map_or(0, |l| l.second.len()),
        fractions: fractions(&d),
        fractions_cap: fractions(&dc),
        decomposition: d,
        decomposition_cap: dc,
        agreement: agree as f64 / n.max(1) as f64,
        stick_slip: stick_slip(&rec.samples, &fc, ps),
        stick_slip_cap: stick_slip(&rec.samples, &cap, ps),
        gammas_bottom: gammas(&ft, &vb, block_samples),
        gammas_touching: gammas(&ft, &vt, block_samples),
        sliding_fraction: sliding_fraction(rec),
    }
}

/// Fig. 4b curves: `Delta X^b_sl(t)`, `Delta X^b_ot(t)` and `X_cm(t) - X_cm(t_0)` (m) at every
/// `stride`-th sample, with `t` from the first sample (s).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cumulative {
    pub t: Vec<f64>,
    pub sliding: Vec<f64>,
    pub other: Vec<f64>,
    pub x_cm: Vec<f64>,
}

/// The running sums of [`decompose`] at every `stride`-th sample.
pub fn cumulative(
    samples: &[PlateSample],
    classes: &[SlideClass],
    dt_sample: f64,
    stride: usize,
) -> Cumulative {
    let n = samples.len().min(classes.len());
    let stride = stride.max(1);
    let mut c = Cumulative {
        t: Vec::new(),
        sliding: Vec::new(),
        other: Vec::new(),
        x_cm: Vec::new(),
    };
    let (mut sl, mut ot) = (0.0, 0.0);
    for i in 0..n {
        if i > 0 {
            let d = samples[i].x_bottom - samples[i - 1].x_bottom;
            for cl in [classes[i - 1], classes[i]] {
                if cl == SlideClass::Sliding {
                    sl += 0.5 * d;
                } else {
                    ot += 0.5 * d;
                }
            }
        }
        if i % stride == 0 || i + 1 == n {
            c.t.push(i as f64 * dt_sample);
            c.sliding.push(sl);
            c.other.push(ot);
            c.x_cm.push(samples[i].x_cm - samples[0].x_cm);
        }
    }
    c
}
