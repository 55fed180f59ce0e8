//! The regime rules of the map, fixed in code before any run of the screen: what makes one run
//! intact, fluid or drifting ([`Row`] in, `bool` out), how the runs of one point vote
//! ([`Vote`]), and where a regime ends along the `Gamma` grid ([`upper_edge`]), with an
//! interval from the grid and the seeds.
//!
//! # Per run
//!
//! * **intact** (ordered layouts): the structure probe found the layout intact over at least
//!   [`INTACT_WINDOW_FRACTION`] of the measured window (the ">= 80 % of the window";
//!   the same bar as the layout exploration's admission rule);
//! * **fluid**: on average over the lag windows, more than [`FLUID_CHANGED_FRACTION`] of the
//!   grains changed neighbours within one lag ([`crate::observe::fluidity`]): most grains left
//!   their cage within a second. Shown beside it and not used by `Gamma_f`: the relative mean
//!   square displacement above [`FLUID_MSD_RMIN2`] `R_min^2` per lag (a grain wanders a
//!   radius relative to the centre of mass every second);
//! * **drift significant**: `|<V_x^CM>| > DRIFT_K se'` with `se' = se max(1, r)`, `se` the
//!   1 s block error and `r` the blocking ratio ([`blocking_ratio`]: the error from blocks
//!   [`BLOCKING_K`] times longer over the error as run; above 1 when the velocity stays
//!   correlated beyond a block and the block error understates the uncertainty), **and** the
//!   centre of mass moved at least [`DRIFT_FLOOR_RMIN`] of the smallest radius over the window
//!   (the magnitude floor, see the constant);
//! * a run that stopped on the engine's overlap guard has no result: it counts in no vote and
//!   marks the point as outside the model's validity ([`Validity`]).
//!
//! # Per point and along the grid
//!
//! The runs of one family at one `Gamma` vote: `yes` of `n`. The point is *majority yes* when
//! `2 yes > n` ("most seeds"; a tie is not most), *clear yes* when the Wilson score interval of
//! `yes / n` at [`CLEAR_Z`] standard errors lies above 1/2, *clear no* when it lies below,
//! *mixed* otherwise (with 3 seeds only a unanimous vote is clear, with 5 seeds 4 of 5 is).
//!
//! A boundary is the upper edge of a regime that holds at low `Gamma` ([`upper_edge`]): the
//! last majority-yes grid point `g_y` and the next grid point bracket it; its estimate is their
//! geometric mean (the grid is log-spaced); its interval runs from the last clear-yes point at
//! or below `g_y` to the first clear-no point above it, so that a point whose vote the seeds do
//! not decide widens the interval instead of moving the estimate. An end with no such point is
//! open (beyond the grid). `Gamma_s` is the upper edge of *intact*, `Gamma_d` of *drift
//! significant* (random packings), and `Gamma_f` the upper edge of *not fluid*.

use serde::{Deserialize, Serialize};

/// A run is intact when its layout held over at least this fraction of the measured window
/// (the claims' shared bar, also the layout exploration's admission rule).
pub use crate::study::claims::rules::INTACT_WINDOW_FRACTION;

/// A run is fluid when, on average over its lag windows, more than this fraction of the grains
/// changed neighbours within one lag (most grains: a half).
pub const FLUID_CHANGED_FRACTION: f64 = 0.5;

/// The relative mean square displacement per lag above which a run counts as fluid by the
/// second measure, `R_min^2` (shown beside the rule, not used by `Gamma_f`).
pub const FLUID_MSD_RMIN2: f64 = 1.0;

/// A drift is significant beyond this many (blocking-corrected) standard errors: the claims'
/// shared three standard errors.
pub const DRIFT_K: f64 = crate::study::claims::rules::SIGNIFICANCE_K;

/// The blocking check merges this many blocks (a 10 s window of 1 s blocks keeps 5 merged
/// blocks; a merge of 4, the claims' summary figure, would keep 2).
pub const BLOCKING_K: usize = 2;

/// Magnitude floor of a drift: the centre of mass must move at least this fraction of the
/// smallest radius over the measured window (0.15 mm in 10 s for the random packing's 1.5 mm
/// grains). Reason: a tenth of a radius is about what a video tracking of the grains at a few
/// pixels per radius resolves; a smaller displacement, however significant statistically,
/// leaves no visible trace in trajectories like the paper's Fig. 2a and would not be called a
/// drift in an experiment. It is the verdicts' floor, defined once
/// ([`crate::study::claims::rules::DRIFT_FLOOR_RADII`]), so that the map and the checks call the
/// same motion a drift.
pub const DRIFT_FLOOR_RMIN: f64 = crate::study::claims::rules::DRIFT_FLOOR_RADII;

/// A vote is clear when its Wilson score interval at this many standard errors excludes 1/2.
pub const CLEAR_Z: f64 = 1.0;

/// The compact record of one run of the map: the numbers the rules read (and the CSVs keep).
/// A run stopped on the overlap guard has `stopped` set and every measurement `NaN`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// The variant of the model (`paper`, `e0.9`, ...).
    pub variant: String,
    /// The reading of the ordered layouts (`None` for random packings).
    pub reading: Option<String>,
    /// The packing: `random`, or the ordered layout (`bl`, `br`, `fc`).
    pub packing: String,
    /// The `Gamma` of the map's axis (for the peak-to-peak reading: the nominal one).
    pub gamma: f64,
    pub seed: u64,
    /// Where the overlap guard stopped the run: simulated time from the start of the
    /// vibration, s (`None`: it ran to the end).
    pub stopped: Option<f64>,
    /// The smallest radius, m.
    pub rmin: f64,
    /// The measured window, s.
    pub measured: f64,
    /// `<V_x^CM>`, m/s, and its 1 s block error.
    pub vx_mean: f64,
    pub vx_se: f64,
    /// [`blocking_ratio`] with [`BLOCKING_K`].
    pub blocking: f64,
    /// `sigma^2(V_x^CM)`, m^2/s^2.
    pub vx_var: f64,
    /// Intact fraction of the measured window (`NaN` for random packings).
    pub intact_fraction: f64,
    /// Mean relative mean square displacement per lag, `R_min^2`.
    pub msd_rel: f64,
    /// Mean fraction of the grains that changed neighbours per lag.
    pub changed_fraction: f64,
    /// Fraction of the samples with the bottom layer in flight.
    pub flight_fraction: f64,
    /// Sliding fraction of the bottom plate (claim_sliding's `F_c` definition; of the samples
    /// in contact).
    pub sliding_fraction: f64,
    /// Fraction of the samples with a grain on the lid (0 without a lid).
    pub lid_fraction: f64,
    /// Time mean of the lid's normal force over the packing's weight.
    pub lid_force_over_weight: f64,
    /// CPU seconds of the run (build and settling included).
    pub cpu_seconds: f64,
}

/// Blocking check (the claims' [`crate::study::claims::run::blocking_ratio`]): the standard
/// error from blocks merged `k` at a time over the error of the blocks as run.
pub use crate::study::claims::run::blocking_ratio;

impl Row {
    /// The family's name: `random`, or `<reading>/<layout>`.
    pub fn family(&self) -> String {
        match &self.reading {
            Some(r) => format!("{r}/{}", self.packing),
            None => self.packing.clone(),
        }
    }

    /// The run ran to the end.
    pub fn completed(&self) -> bool {
        self.stopped.is_none()
    }

    /// Intact over [`INTACT_WINDOW_FRACTION`] of the window (`None`: no structure probe or
    /// stopped).
    pub fn intact(&self) -> Option<bool> {
        (self.completed() && self.intact_fraction.is_finite())
            .then_some(self.intact_fraction >= INTACT_WINDOW_FRACTION)
    }

    /// Fluid by the neighbour changes (`None`: stopped or not measured).
    pub fn fluid(&self) -> Option<bool> {
        (self.completed() && self.changed_fraction.is_finite())
            .then_some(self.changed_fraction > FLUID_CHANGED_FRACTION)
    }

    /// Fluid by the relative mean square displacement (shown beside the rule).
    pub fn fluid_msd(&self) -> Option<bool> {
        (self.completed() && self.msd_rel.is_finite()).then_some(self.msd_rel > FLUID_MSD_RMIN2)
    }

    /// The blocking-corrected standard error `se max(1, r)` (`se` when `r` is `NaN`).
    pub fn corrected_se(&self) -> f64 {
        if self.blocking.is_finite() {
            self.vx_se * self.blocking.max(1.0)
        } else {
            self.vx_se
        }
    }

    /// `|<V_x^CM>|` over the corrected error.
    pub fn z(&self) -> f64 {
        self.vx_mean.abs() / self.corrected_se()
    }

    /// The centre of mass's displacement over the window in units of `R_min`.
    pub fn displacement_rmin(&self) -> f64 {
        self.vx_mean.abs() * self.measured / self.rmin
    }

    /// The drift is significant and above the floor (`None`: stopped).
    pub fn drift_significant(&self) -> Option<bool> {
        self.completed()
            .then(|| self.z() > DRIFT_K && self.displacement_rmin() >= DRIFT_FLOOR_RMIN)
    }
}

/// How the runs of one point voted on one question.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Vote {
    pub gamma: f64,
    /// Runs answering yes.
    pub yes: usize,
    /// Runs that answered (stopped runs and runs without the measurement do not).
    pub n: usize,
}

/// A point's vote read with the seeds' uncertainty (module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Clarity {
    /// The Wilson interval lies above 1/2.
    ClearYes,
    /// It lies below 1/2.
    ClearNo,
    /// It contains 1/2.
    Mixed,
}

use crate::study::claims::rules::wilson;

impl Vote {
    /// Count the answers (`None`s do not vote).
    pub fn of(gamma: f64, answers: impl IntoIterator<Item = Option<bool>>) -> Vote {
        let (mut yes, mut n) = (0, 0);
        for a in answers.into_iter().flatten() {
            n += 1;
            yes += a as usize;
        }
        Vote { gamma, yes, n }
    }

    /// More than half of the runs say yes.
    pub fn majority(&self) -> bool {
        2 * self.yes > self.n
    }

    /// The vote read with [`CLEAR_Z`].
    pub fn clarity(&self) -> Clarity {
        let (lo, hi) = wilson(self.yes, self.n, CLEAR_Z);
        if lo > 0.5 {
            Clarity::ClearYes
        } else if hi < 0.5 {
            Clarity::ClearNo
        } else {
            Clarity::Mixed
        }
    }
}

/// Where a boundary lies relative to the grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Edge {
    /// No point voted.
    NoData,
    /// Not even the lowest point is majority yes: the regime ends below the grid.
    Below,
    /// Between two grid points.
    Inside,
    /// The highest point is still majority yes: the regime extends beyond the grid.
    Above,
}

/// The upper edge of a regime along the grid (module doc).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Boundary {
    pub edge: Edge,
    /// Geometric mean of the bracket ([`Edge::Inside`] only).
    pub estimate: Option<f64>,
    /// The last majority-yes grid point (`None`: none).
    pub last_yes: Option<f64>,
    /// The grid point after it (`None`: none).
    pub first_no: Option<f64>,
    /// Low end of the interval: the last clear-yes point at or below `last_yes` (`None`: open,
    /// below the grid).
    pub lo: Option<f64>,
    /// High end: the first clear-no point above `last_yes` (`None`: open, above the grid).
    pub hi: Option<f64>,
    /// No majority-no point lies below `last_yes` (the regime does not come back).
    pub monotone: bool,
    /// The grid's range, `(lowest, highest)` voting `Gamma`.
    pub grid: Option<(f64, f64)>,
}

/// The upper edge of the regime the votes answer yes to (module doc). Points with no vote are
/// left out; the votes need not be sorted.
pub fn upper_edge(votes: &[Vote]) -> Boundary {
    let mut v: Vec<Vote> = votes.iter().copied().filter(|v| v.n > 0).collect();
    v.sort_by(|a, b| a.gamma.total_cmp(&b.gamma));
    let none = Boundary {
        edge: Edge::NoData,
        estimate: None,
        last_yes: None,
        first_no: None,
        lo: None,
        hi: None,
        monotone: true,
        grid: None,
    };
    if v.is_empty() {
        return none;
    }
    let grid = Some((v[0].gamma, v[v.len() - 1].gamma));
    let clear_no_from = |i: usize| {
        v[i..]
            .iter()
            .find(|p| p.clarity() == Clarity::ClearNo)
            .map(|p| p.gamma)
    };
    let Some(y) = v.iter().rposition(|p| p.majority()) else {
        return Boundary {
            edge: Edge::Below,
            first_no: Some(v[0].gamma),
            hi: clear_no_from(0),
            grid,
            ..none
        };
    };
    let lo = v[..=y]
        .iter()
        .rev()
        .find(|p| p.clarity() == Clarity::ClearYes)
        .map(|p| p.gamma);
    let monotone = v[..y].iter().all(|p| p.majority());
    if y + 1 == v.len() {
        return Boundary {
            edge: Edge::Above,
            last_yes: Some(v[y].gamma),
            lo,
            monotone,
            grid,
            ..none
        };
    }
    let (a, b) = (v[y].gamma, v[y + 1].gamma);
    Boundary {
        edge: Edge::Inside,
        estimate: Some((a * b).sqrt()),
        last_yes: Some(a),
        first_no: Some(b),
        lo,
        hi: clear_no_from(y + 1),
        monotone,
        grid,
    }
}

/// Where the model stops being valid for one family: the runs stopped on the overlap guard.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Validity {
    /// The lowest grid `Gamma` at which a run stopped (`None`: none did).
    pub first_stop: Option<f64>,
    /// The grid point below it (`None`: none, or no stop).
    pub last_clean: Option<f64>,
    /// Per grid point with a stop: `(Gamma, runs stopped, runs)`.
    pub stops: Vec<(f64, usize, usize)>,
}

/// The validity boundary of `rows` (one family): the first grid point with a stopped run.
pub fn validity(rows: &[&Row]) -> Validity {
    let mut gs: Vec<f64> = rows.iter().map(|r| r.gamma).collect();
    gs.sort_by(f64::total_cmp);
    gs.dedup();
    let stops: Vec<(f64, usize, usize)> = gs
        .iter()
        .map(|&g| {
            let at: Vec<&&Row> = rows.iter().filter(|r| r.gamma == g).collect();
            (g, at.iter().filter(|r| !r.completed()).count(), at.len())
        })
        .filter(|s| s.1 > 0)
        .collect();
    let first_stop = stops.first().map(|s| s.0);
    let last_clean = first_stop.and_then(|f| gs.iter().rev().find(|&&g| g < f).copied());
    Validity {
        first_stop,
        last_clean,
        stops,
    }
}

/// One question the rules ask of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Question {
    Intact,
    Fluid,
    FluidMsd,
    DriftSignificant,
    /// The negation of [`Question::Fluid`] (its upper edge is `Gamma_f`).
    NotFluid,
    /// The negation of [`Question::FluidMsd`].
    NotFluidMsd,
}

impl Question {
    /// The run's answer (`None`: it does not vote).
    pub fn ask(self, r: &Row) -> Option<bool> {
        match self {
            Question::Intact => r.intact(),
            Question::Fluid => r.fluid(),
            Question::FluidMsd => r.fluid_msd(),
            Question::DriftSignificant => r.drift_significant(),
            Question::NotFluid => r.fluid().map(|f| !f),
            Question::NotFluidMsd => r.fluid_msd().map(|f| !f),
        }
    }
}

/// The votes on `q` of `rows`, one per `Gamma` (increasing).
pub fn votes(rows: &[&Row], q: Question) -> Vec<Vote> {
    let mut gs: Vec<f64> = rows.iter().map(|r| r.gamma).collect();
    gs.sort_by(f64::total_cmp);
    gs.dedup();
    gs.into_iter()
        .map(|g| Vote::of(g, rows.iter().filter(|r| r.gamma == g).map(|r| q.ask(r))))
        .collect()
}
