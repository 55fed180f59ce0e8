//! Structure probe for the ordered packings: assign every grain to a site of the hexagonal
//! lattice, find the vacant sites and decide whether the layout (a set of vacancies, up to a
//! whole-site translation along x) is still intact.
//!
//! A claim about an ordered layout (BL drifts one way, BR the other) is tested only while that
//! layout exists. Under vibration our vacancies rise to the free top (`report/packings/README.md`),
//! so a run needs to know, at a fixed interval, whether its layout still stands. This module is
//! the pure part: [`match_state`] turns one state into a [`Snapshot`], and [`StructureTrack`]
//! turns the snapshots of one run into per-run statistics. Nothing here runs unless the caller
//! calls it; one snapshot costs `O(N + sites + columns |reference|)` time and memory.
//!
//! # Frame
//!
//! The lattice is [`Lattice`]: radius `R`, `rows` x `columns` sites, site spacing `a = 2R` along
//! x, row spacing `h = sqrt(3) R`, period `L = a columns`, site `(r, c)` at
//!
//! ```text
//! x(r, c) = x_lo + o_r + a c,     o_r = R (r even), 0 (r odd)
//! z(r)    = floor + R + r h
//! ```
//!
//! A grain `k` is seen through its unwrapped `u_k = x_k + n_k L` (`n_k` = image count along x)
//! and its height `z_k`; y is ignored (quasi-2D: the side walls hold every grain at the plane).
//! All lengths are in m.
//!
//! # Offsets
//!
//! The packing drifts along x and rides on the plate, so the matcher first estimates a common
//! offset `(x_phase, z_offset)` and compares grains with the sites shifted by it:
//!
//! * **z offset** `dz`: the median over grains of `z_k - z(r_k)`, `r_k` the nearest row. The
//!   median ignores the few grains that are between rows. The compression under the packing's
//!   weight and the plate's motion are a few tens of micrometres, far below `h / 2 = 1.7 mm`, so
//!   the nearest row of a grain does not depend on `dz` at that level.
//! * **x phase** `phi`, defined modulo the site spacing `a`: a translation by a whole site is the
//!   same layout (translated by one column), but a translation by `R` is not a symmetry (even and
//!   odd rows are offset by `R`), so the phase is taken against each grain's *own row's* sites.
//!   It is the circular mean of the grains' residuals:
//!
//!   ```text
//!   theta_k = 2 pi (u_k - x_lo - o_{r_k}) / a
//!   phi     = a / (2 pi) * atan2( sum_k sin theta_k, sum_k cos theta_k )   in (-R, R]
//!   ```
//!
//!   A plain mean of residuals wrapped into `[-R, R)` breaks when the phase is near `+-R`
//!   (grains fall on both sides of the cut); the circular mean has no cut. It is computed twice:
//!   over every grain, then over the *inliers* (grains within the tolerance of their nearest site
//!   once the first estimate is removed), so grains that left their site do not pull it; `dz` is
//!   re-estimated over the same inliers. The resultant length of the first pass,
//!   `x_order = |sum_k exp(i theta_k)| / N` in `[0, 1]`, is 1 for a perfect crystal
//!   (`exp(-(2 pi sigma / a)^2 / 2) = 0.988` for Gaussian noise `sigma = 0.05 R`) and falls
//!   towards 0 as the crystal melts.
//! * **unwrapped x offset**: the phase says nothing about whole sites. These come from the
//!   collective displacement of the unwrapped centre of mass from the reference layout's,
//!
//!   ```text
//!   X_cm       = (1/N) sum_k u_k - (1/N_ref) sum_{s occupied in the reference} x(s)
//!   whole_sites = round((X_cm - phi) / a),       x_offset = phi + a whole_sites
//!   ```
//!
//!   For a rigid translation of the reference layout by `s` (grains wrapped with their image
//!   counts kept consistent, as the engine does), `X_cm = s` exactly and `x_offset = s`. So
//!   successive snapshots of one run give `x_offset` continuous in time, and the whole-site
//!   translations are `round(Delta x_offset / a)`. The reference sites are taken at their
//!   positions in `[x_lo, x_lo + L)`, as [`Lattice::state`] builds them: a state whose grains
//!   were wrapped otherwise (e.g. a grain of an odd row's column 0, at `x = x_lo`, that the
//!   settle moved slightly left and the builder wrapped to `x_lo + L` with image count 0) has a constant `X_cm` bias of `L / N` per such grain, which
//!   cancels in differences within a run and changes `whole_sites` only when the total bias
//!   exceeds `R` (more than `N / columns` such grains). A grain that moves by `d` while the rest
//!   of the crystal stays changes `X_cm` by `d / N` (`2R / 60 = 0.033 R` for a hop to the next
//!   site of our 60-grain layouts).
//!
//! # Assignment and the intact rule
//!
//! With `xi_k = u_k - x_lo - phi` and `zeta_k = z_k - floor - R - dz`, the nearest site of grain
//! `k` is searched in the two rows around `zeta_k / h` (clamped to the lattice); in each the
//! column is `round((xi_k - o_r) / a)` taken modulo `columns`. (A site two rows away is always
//! farther: its `|dz|` exceeds `h`, while some site of an adjacent row is within
//! `sqrt(dz^2 + R^2)`.) The distance `d_k` is measured in the x-z plane. Then:
//!
//! * grain `k` *fills* its nearest site when `d_k <= tolerance`; otherwise it is **off-site**
//!   (listed with its nearest site and distance; it fills nothing);
//! * a site that is the nearest site of two or more grains is a **conflict** (whether or not
//!   they are within the tolerance);
//! * a site that no grain fills is **vacant**;
//! * translation by `k` columns: `T_k (r, c) = (r, (c + k) mod columns)` (the same `k` in every
//!   row, since a shift by `k a` moves every row by `k` sites);
//! * the **defect distance** is `D = min_k |V symmetric-difference T_k(reference)|`, the smallest
//!   number of sites by which the vacant set `V` differs from a translated reference (0 when it
//!   equals one; a grain that drops into a neighbouring vacancy gives `D = 2`);
//! * **intact** = no off-site grain, no conflict and `D = 0`; `translation` is that `k`.
//!
//! Ties between translations (e.g. FC, whose empty reference matches every `k`) are broken
//! towards `whole_sites mod columns`, the translation the collective offset predicts, then
//! towards the smaller `k`.

// The only crate items this module uses (one statement, for the crate's folder reorganisation).
use crate::model::lattice::{Lattice, Site};
use crate::model::state::State;

use serde::{Deserialize, Serialize};
use std::fmt;

/// Default [`StructureSpec::tolerance`], in units of the grain radius `R`: a grain farther than
/// `0.5 R` (1 mm for `R = 2 mm`) from its nearest site is off-site, i.e. a quarter of the way
/// (`2R`) to a neighbouring site. Measured on the committed scenes (seed 1, snapshots every
/// 0.01 s for 3 s): at Gamma = 0.7 every grain of FC, SD, BL and BR stays within `0.02 R` of its
/// site; at Gamma = 1.0 FC's within `0.12 R`; at Gamma = 1.25 grains of FC's free top row bounce
/// up to `0.41 R` away and come back while the crystal stays whole (with `0.3 R` FC would have
/// counted as broken for three frames in a row). Gaussian noise of `sigma = 0.05 R` on x and z
/// puts a grain beyond `0.5 R` with probability `exp(-(0.5 / 0.05)^2 / 2) = 2e-22`.
pub const DEFAULT_TOLERANCE_FRACTION: f64 = 0.5;

/// The tolerance must be below `MAX_TOLERANCE_FRACTION R` (strictly). At `R` a grain halfway
/// between two sites of a row (distance `R` from both) would count as filling one of them.
pub const MAX_TOLERANCE_FRACTION: f64 = 1.0;

/// A layout breaks at the first snapshot of the first run of at least `BREAK_PERSISTENCE`
/// consecutive snapshots that are not intact. Three, so that one or two noisy frames (a grain of
/// the free top row bounced beyond the tolerance, a grain caught mid-hop that returns) do not
/// count as a break, while a real rearrangement, which does not undo itself, is still caught: at
/// the intended snapshot interval of 0.05 s (5 periods of the 100 Hz vibration) the layout must
/// stay broken for 0.1 s (10 periods) after the first bad frame. If bad frames were independent
/// with probability `p` each, a false break would need `p^3` per frame. The break time is the
/// time of the first bad frame of the run, so the persistence delays the decision, not the
/// recorded time. Measured on the committed scenes (seed 1, Gamma = 0.7, 1.0, 1.25, snapshots
/// every 0.01 s for 3 s): no layout that went bad was ever intact again, and the one reversible
/// excursion seen (FC's top row at Gamma = 1.25) lasted 0.03 s and stays within the default
/// tolerance.
pub const BREAK_PERSISTENCE: usize = 3;

/// [`match_state`]'s `period` must equal the lattice's `2 R columns` to this relative accuracy.
pub const PERIOD_REL_TOL: f64 = 1e-9;

/// What can go wrong when matching or tracking.
#[derive(Debug, Clone, PartialEq)]
pub enum StructureError {
    /// The lattice has no site or a radius that is not a positive finite number.
    Lattice {
        radius: f64,
        rows: usize,
        columns: usize,
    },
    /// The tolerance is not in `(0, MAX_TOLERANCE_FRACTION R)`.
    Tolerance { tolerance: f64, radius: f64 },
    /// A reference vacancy is not a site of the lattice.
    SiteOutside {
        site: Site,
        rows: usize,
        columns: usize,
    },
    /// A reference vacancy is listed twice.
    DuplicateSite { site: Site },
    /// The x period given is not the lattice's.
    Period { period: f64, lattice: f64 },
    /// A grain's position is NaN or infinite.
    NonFinite { grain: usize },
    /// A snapshot time that is not finite or not after the previous one.
    Time { time: f64, previous: Option<f64> },
}

impl fmt::Display for StructureError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StructureError::Lattice {
                radius,
                rows,
                columns,
            } => write!(
                f,
                "structure lattice: radius {radius:?} m, {rows} x {columns} sites: need a positive finite radius and at least one site"
            ),
            StructureError::Tolerance { tolerance, radius } => write!(
                f,
                "structure tolerance = {tolerance:?} m: must be in (0, {MAX_TOLERANCE_FRACTION} R) = (0, {:?}) m",
                MAX_TOLERANCE_FRACTION * radius
            ),
            StructureError::SiteOutside {
                site,
                rows,
                columns,
            } => write!(
                f,
                "structure reference vacancy ({}, {}) is not a site of the {rows} x {columns} lattice",
                site.row, site.col
            ),
            StructureError::DuplicateSite { site } => write!(
                f,
                "structure reference vacancy ({}, {}) is listed twice",
                site.row, site.col
            ),
            StructureError::Period { period, lattice } => write!(
                f,
                "structure: x period {period:?} m differs from the lattice period {lattice:?} m"
            ),
            StructureError::NonFinite { grain } => {
                write!(f, "structure: grain index {grain} has a non-finite position")
            }
            StructureError::Time { time, previous } => match previous {
                Some(p) => write!(
                    f,
                    "structure track: snapshot time {time:?} s must be finite and after the previous one, {p:?} s"
                ),
                None => write!(f, "structure track: snapshot time {time:?} s must be finite"),
            },
        }
    }
}

impl std::error::Error for StructureError {}

/// What [`match_state`] compares a state with: the lattice (placed in the box, as
/// `LatticeSpec::from_scene` gives it), the layout's vacancies and the on-site tolerance.
#[derive(Debug, Clone, PartialEq)]
pub struct StructureSpec {
    pub lattice: Lattice,
    /// The layout's vacancies (any order, no duplicates).
    pub reference: Vec<Site>,
    /// Largest distance in the x-z plane of a grain from the site it fills, m; in
    /// `(0, MAX_TOLERANCE_FRACTION R)`.
    pub tolerance: f64,
}

impl StructureSpec {
    /// A checked spec; `reference` is stored sorted.
    pub fn new(
        lattice: Lattice,
        reference: &[Site],
        tolerance: f64,
    ) -> Result<StructureSpec, StructureError> {
        let mut reference = reference.to_vec();
        reference.sort();
        let spec = StructureSpec {
            lattice,
            reference,
            tolerance,
        };
        spec.check()?;
        Ok(spec)
    }

    /// A checked spec with the tolerance `DEFAULT_TOLERANCE_FRACTION R`.
    pub fn with_default_tolerance(
        lattice: Lattice,
        reference: &[Site],
    ) -> Result<StructureSpec, StructureError> {
        StructureSpec::new(
            lattice,
            reference,
            DEFAULT_TOLERANCE_FRACTION * lattice.radius,
        )
    }

    /// Check the lattice, the tolerance and the reference (done by every [`match_positions`]).
    pub fn check(&self) -> Result<(), StructureError> {
        self.reference_grid().map(|_| ())
    }

    /// The reference as a row-major grid of `rows * columns` flags, after the checks.
    fn reference_grid(&self) -> Result<Vec<bool>, StructureError> {
        let lat = &self.lattice;
        let r = lat.radius;
        if !(r > 0.0 && r.is_finite()) || lat.rows == 0 || lat.columns == 0 {
            return Err(StructureError::Lattice {
                radius: r,
                rows: lat.rows,
                columns: lat.columns,
            });
        }
        if !(self.tolerance > 0.0 && self.tolerance < MAX_TOLERANCE_FRACTION * r) {
            return Err(StructureError::Tolerance {
                tolerance: self.tolerance,
                radius: r,
            });
        }
        let mut grid = vec![false; lat.rows * lat.columns];
        for &s in &self.reference {
            if !lat.contains(s) {
                return Err(StructureError::SiteOutside {
                    site: s,
                    rows: lat.rows,
                    columns: lat.columns,
                });
            }
            let i = s.row * lat.columns + s.col;
            if grid[i] {
                return Err(StructureError::DuplicateSite { site: s });
            }
            grid[i] = true;
        }
        Ok(grid)
    }
}

/// A grain that fills no site: farther than the tolerance from its nearest site.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OffSite {
    /// Index of the grain in the state.
    pub grain: usize,
    /// Its nearest site (the lattice clamped to its rows, so a grain above the top row gets a
    /// top-row site).
    pub nearest: Site,
    /// Its distance from that site in the x-z plane, m.
    pub distance: f64,
}

/// A site that is the nearest site of two or more grains.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Conflict {
    pub site: Site,
    /// Indices of the grains, increasing.
    pub grains: Vec<usize>,
}

/// One state seen through a [`StructureSpec`] (module docs for every formula).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    /// Number of grains matched.
    pub grains: usize,
    /// The site spacing `a = 2R` along x, m.
    pub site_spacing: f64,
    /// Collective x offset of the lattice, unwrapped: `phi + a whole_sites`, m.
    pub x_offset: f64,
    /// Its phase modulo the site spacing, `phi` in `(-R, R]`, m.
    pub x_phase: f64,
    /// Whole sites in `x_offset`: `round((X_cm - phi) / a)`.
    pub whole_sites: i64,
    /// Resultant length of the grains' x phases over every grain, in `[0, 1]` (1 = every grain
    /// at the same phase; 0 for no grain).
    pub x_order: f64,
    /// Collective z offset of the packing from the lattice (median over inliers), m.
    pub z_offset: f64,
    /// Per grain (state order), the site it fills, `None` when off-site. Sites are in the frame
    /// shifted by `phi` only, so a layout translated by whole sites shows up in the columns.
    pub assignment: Vec<Option<Site>>,
    /// The sites no grain fills, sorted (by row, then column).
    pub vacant: Vec<Site>,
    /// The grains that fill no site, by increasing index.
    pub off_site: Vec<OffSite>,
    /// The sites claimed by several grains, sorted by site.
    pub conflicts: Vec<Conflict>,
    /// The `k` in `0..columns` with `vacant = T_k(reference)`, if any.
    pub translation: Option<usize>,
    /// The `k` that minimises the defect distance (ties: module docs).
    pub best_translation: usize,
    /// `min_k |vacant symmetric-difference T_k(reference)|`, sites.
    pub defect_distance: usize,
    /// The highest row that holds a vacancy, `None` when every site is filled.
    pub highest_vacancy_row: Option<usize>,
    /// No off-site grain, no conflict and `defect_distance == 0`.
    pub intact: bool,
    /// The largest distance of a grain from the site it fills (x-z plane, m; 0 when none
    /// fills one): how close the on-site grains come to the tolerance.
    pub max_site_distance: f64,
}

impl Snapshot {
    /// The row of every vacancy, in the order of [`Snapshot::vacant`] (non-decreasing).
    pub fn vacancy_rows(&self) -> Vec<usize> {
        self.vacant.iter().map(|s| s.row).collect()
    }

    /// The vacancies of the best translated reference frame mapped back to the reference's
    /// columns: `T_{-k}(vacant)` with `k = best_translation`, sorted. Equal to the reference when
    /// intact; otherwise it shows where the vacancies went relative to where they were put.
    pub fn vacant_in_reference_frame(&self, columns: usize) -> Vec<Site> {
        let mut v: Vec<Site> = self
            .vacant
            .iter()
            .map(|s| Site::new(s.row, (s.col + columns - self.best_translation) % columns))
            .collect();
        v.sort();
        v
    }
}

/// Match a state: positions along the periodic x axis are unwrapped with the image counts,
/// `u = x + image_x period` (`period` in m, must be the lattice's `2 R columns`). `period = 0`
/// is a non-periodic x (the walled box of the scene's `particles.x_walls`): positions are taken
/// as they are, and the columns still wrap, so a grain pushed past the last column counts on
/// the first (a row slid by whole sites reads as the translated layout, as in the periodic box).
pub fn match_state(
    spec: &StructureSpec,
    state: &State,
    period: f64,
) -> Result<Snapshot, StructureError> {
    let lp = spec.lattice.period_x();
    if period != 0.0 && !((period - lp).abs() <= PERIOD_REL_TOL * lp) {
        return Err(StructureError::Period {
            period,
            lattice: lp,
        });
    }
    let xz: Vec<[f64; 2]> = state
        .pos
        .iter()
        .zip(&state.image)
        .map(|(p, im)| [p[0] + im[0] as f64 * period, p[2]])
        .collect();
    match_positions(spec, &xz)
}

/// The nearest site of a point of the shifted frame (`xi`, `zeta`, m; module docs): row, column
/// (not reduced modulo `columns`), squared distance.
fn nearest_site(lat: &Lattice, xi: f64, zeta: f64) -> (usize, i64, f64) {
    let r = lat.radius;
    let a = 2.0 * r;
    let h = lat.row_spacing();
    let top = (lat.rows - 1) as f64;
    let r0 = (zeta / h).floor().clamp(0.0, top) as usize;
    let r1 = (r0 + 1).min(lat.rows - 1);
    let mut best = (r0, 0i64, f64::INFINITY);
    for row in [r0, r1] {
        let o = if row % 2 == 0 { r } else { 0.0 };
        let j = ((xi - o) / a).round();
        let dx = xi - o - a * j;
        let dz = zeta - row as f64 * h;
        let d2 = dx * dx + dz * dz;
        if d2 < best.2 {
            best = (row, j as i64, d2);
        }
    }
    best
}

/// Nearest row of a height `zeta` of the shifted frame, clamped to the lattice.
fn nearest_row(lat: &Lattice, zeta: f64) -> usize {
    (zeta / lat.row_spacing())
        .round()
        .clamp(0.0, (lat.rows - 1) as f64) as usize
}

/// Median (the lower middle element for an even count); 0 for none. `O(n)`.
fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let m = (v.len() - 1) / 2;
    let (_, x, _) = v.select_nth_unstable_by(m, f64::total_cmp);
    *x
}

/// Circular mean phase `a / (2 pi) atan2(S, C)` and resultant length `|(C, S)| / n` of the
/// points selected by `keep`; `(0, 0)` for none.
fn circular_mean(
    lat: &Lattice,
    xz: &[[f64; 2]],
    rows: &[usize],
    keep: impl Fn(usize) -> bool,
) -> (f64, f64) {
    let r = lat.radius;
    let a = 2.0 * r;
    let (mut c, mut s, mut n) = (0.0, 0.0, 0usize);
    for (k, p) in xz.iter().enumerate() {
        if !keep(k) {
            continue;
        }
        let o = if rows[k] % 2 == 0 { r } else { 0.0 };
        let theta = std::f64::consts::TAU * (p[0] - lat.x_lo - o) / a;
        c += theta.cos();
        s += theta.sin();
        n += 1;
    }
    if n == 0 {
        return (0.0, 0.0);
    }
    (
        a / std::f64::consts::TAU * s.atan2(c),
        (c * c + s * s).sqrt() / n as f64,
    )
}

/// Match grains given as `[u, z]` (unwrapped x and z, m), in any order (module docs).
pub fn match_positions(spec: &StructureSpec, xz: &[[f64; 2]]) -> Result<Snapshot, StructureError> {
    let reference = spec.reference_grid()?;
    if let Some(k) = xz
        .iter()
        .position(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        return Err(StructureError::NonFinite { grain: k });
    }
    let lat = &spec.lattice;
    let (rows, cols) = (lat.rows, lat.columns);
    let nsites = rows * cols;
    let r = lat.radius;
    let a = 2.0 * r;
    let h = lat.row_spacing();
    let n = xz.len();
    let tol2 = spec.tolerance * spec.tolerance;
    let zeta0 = |z: f64| z - lat.floor - r;

    // pass 1: z offset over every grain, then the phase in each grain's own row
    let mut row: Vec<usize> = xz.iter().map(|p| nearest_row(lat, zeta0(p[1]))).collect();
    let mut dz: Vec<f64> = xz
        .iter()
        .zip(&row)
        .map(|(p, &rw)| zeta0(p[1]) - rw as f64 * h)
        .collect();
    let mut z_offset = median(&mut dz);
    for (k, p) in xz.iter().enumerate() {
        row[k] = nearest_row(lat, zeta0(p[1]) - z_offset);
    }
    let (phi1, x_order) = circular_mean(lat, xz, &row, |_| true);

    // pass 2: the same over the inliers of pass 1
    let inlier: Vec<bool> = xz
        .iter()
        .zip(row.iter_mut())
        .map(|(p, rw)| {
            let (r_near, _, d2) = nearest_site(lat, p[0] - lat.x_lo - phi1, zeta0(p[1]) - z_offset);
            *rw = r_near;
            d2 <= tol2
        })
        .collect();
    let mut phi = phi1;
    if inlier.iter().any(|&b| b) {
        let mut dz_in: Vec<f64> = xz
            .iter()
            .zip(&row)
            .zip(&inlier)
            .filter(|(_, &b)| b)
            .map(|((p, &rw), _)| zeta0(p[1]) - rw as f64 * h)
            .collect();
        z_offset = median(&mut dz_in);
        phi = circular_mean(lat, xz, &row, |k| inlier[k]).0;
    }

    // unwrapped offset from the centre of mass against the reference layout's
    let whole_sites = if n == 0 {
        0
    } else {
        let (mut sum_all, mut sum_ref) = (0.0, 0.0);
        for row in 0..rows {
            for col in 0..cols {
                let x = lat.position(Site::new(row, col))[0];
                sum_all += x;
                if reference[row * cols + col] {
                    sum_ref += x;
                }
            }
        }
        let n_ref = nsites - spec.reference.len();
        let c_ref = if n_ref > 0 {
            (sum_all - sum_ref) / n_ref as f64
        } else {
            lat.x_lo + 0.5 * lat.period_x()
        };
        let x_cm = xz.iter().map(|p| p[0]).sum::<f64>() / n as f64 - c_ref;
        ((x_cm - phi) / a).round() as i64
    };
    let x_offset = phi + a * whole_sites as f64;

    // assignment
    let mut assignment = Vec::with_capacity(n);
    let mut off_site = Vec::new();
    let mut claims = vec![0u32; nsites];
    let mut filled = vec![false; nsites];
    let mut nearest = Vec::with_capacity(n);
    let mut max_d2: f64 = 0.0;
    for (k, p) in xz.iter().enumerate() {
        let (rw, j, d2) = nearest_site(lat, p[0] - lat.x_lo - phi, zeta0(p[1]) - z_offset);
        let site = Site::new(rw, j.rem_euclid(cols as i64) as usize);
        let i = rw * cols + site.col;
        claims[i] += 1;
        nearest.push(i);
        if d2 <= tol2 {
            filled[i] = true;
            max_d2 = max_d2.max(d2);
            assignment.push(Some(site));
        } else {
            assignment.push(None);
            off_site.push(OffSite {
                grain: k,
                nearest: site,
                distance: d2.sqrt(),
            });
        }
    }
    let mut conflict_of = vec![usize::MAX; nsites];
    let mut conflicts: Vec<Conflict> = Vec::new();
    for i in 0..nsites {
        if claims[i] >= 2 {
            conflict_of[i] = conflicts.len();
            conflicts.push(Conflict {
                site: Site::new(i / cols, i % cols),
                grains: Vec::new(),
            });
        }
    }
    if !conflicts.is_empty() {
        for (k, &i) in nearest.iter().enumerate() {
            if conflict_of[i] != usize::MAX {
                conflicts[conflict_of[i]].grains.push(k);
            }
        }
    }
    let vacant: Vec<Site> = (0..nsites)
        .filter(|&i| !filled[i])
        .map(|i| Site::new(i / cols, i % cols))
        .collect();

    // the best whole-site translation of the reference
    let expected = whole_sites.rem_euclid(cols as i64) as usize;
    let circ = |k: usize| {
        let d = (k + cols - expected) % cols;
        d.min(cols - d)
    };
    let mut best = (usize::MAX, usize::MAX, 0usize); // (distance, circular gap, k)
    for k in 0..cols {
        let common = spec
            .reference
            .iter()
            .filter(|s| !filled[s.row * cols + (s.col + k) % cols])
            .count();
        let d = vacant.len() + spec.reference.len() - 2 * common;
        let key = (d, circ(k), k);
        if key < best {
            best = key;
        }
    }
    let (defect_distance, _, best_translation) = best;
    let translation = (defect_distance == 0).then_some(best_translation);
    let intact = translation.is_some() && off_site.is_empty() && conflicts.is_empty();
    Ok(Snapshot {
        grains: n,
        site_spacing: a,
        x_offset,
        x_phase: phi,
        whole_sites,
        x_order,
        z_offset,
        assignment,
        highest_vacancy_row: vacant.last().map(|s| s.row),
        vacant,
        off_site,
        conflicts,
        translation,
        best_translation,
        defect_distance,
        intact,
        max_site_distance: max_d2.sqrt(),
    })
}

/// Per-run statistics of successive snapshots ([`StructureTrack::push`]), stored in the run's
/// JSON result. Times are the caller's (s, strictly increasing).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StructureTrack {
    /// The break persistence used ([`BREAK_PERSISTENCE`]), snapshots.
    pub persistence: usize,
    /// Snapshots seen.
    pub snapshots: usize,
    /// Of which intact.
    pub intact_snapshots: usize,
    /// `intact_snapshots / snapshots`; `None` before the first snapshot.
    pub intact_fraction: Option<f64>,
    /// The time of the first snapshot of the first run of at least `persistence` consecutive
    /// snapshots that are not intact (s); when there is no such run (`never_broke`), the time of
    /// the last snapshot, a right-censored lower bound. `None` before the first snapshot.
    pub survival_time: Option<f64>,
    /// True while no such run has occurred (then `survival_time` is censored). A trailing run
    /// of bad snapshots shorter than `persistence` is not (yet) a break.
    pub never_broke: bool,
    /// Maximal runs of consecutive intact snapshots, `(first, last)` snapshot times, s. A
    /// single intact snapshot gives `(t, t)`.
    pub intact_intervals: Vec<(f64, f64)>,
    /// The first snapshot's `x_offset`, m.
    pub x_offset_first: Option<f64>,
    /// The last snapshot's `x_offset`, m.
    pub x_offset_last: Option<f64>,
    /// Whole-site translations accumulated: `round((x_offset_last - x_offset_first) / a)`.
    pub site_translations: i64,
    /// Not-intact snapshots at the end of the series.
    pub trailing_not_intact: usize,
    /// The last snapshot's vacant sites.
    pub last_vacant: Vec<Site>,
    /// Series, one entry per snapshot: time, s.
    pub times: Vec<f64>,
    /// Intact or not.
    pub intact: Vec<bool>,
    /// Defect distance, sites.
    pub defect_distance: Vec<usize>,
    /// Highest vacancy row (`None`: no vacancy).
    pub highest_vacancy_row: Vec<Option<usize>>,
}

impl Default for StructureTrack {
    fn default() -> Self {
        StructureTrack::new()
    }
}

impl StructureTrack {
    /// An empty track with [`BREAK_PERSISTENCE`].
    pub fn new() -> StructureTrack {
        StructureTrack {
            persistence: BREAK_PERSISTENCE,
            snapshots: 0,
            intact_snapshots: 0,
            intact_fraction: None,
            survival_time: None,
            never_broke: true,
            intact_intervals: Vec::new(),
            x_offset_first: None,
            x_offset_last: None,
            site_translations: 0,
            trailing_not_intact: 0,
            last_vacant: Vec::new(),
            times: Vec::new(),
            intact: Vec::new(),
            defect_distance: Vec::new(),
            highest_vacancy_row: Vec::new(),
        }
    }

    /// Add the snapshot taken at time `t` (s, finite, after the previous one). `O(|vacant|)`.
    pub fn push(&mut self, t: f64, snap: &Snapshot) -> Result<(), StructureError> {
        let previous = self.times.last().copied();
        if !t.is_finite() || previous.is_some_and(|p| !(t > p)) {
            return Err(StructureError::Time { time: t, previous });
        }
        let was_intact = self.intact.last().copied().unwrap_or(false);
        self.times.push(t);
        self.intact.push(snap.intact);
        self.defect_distance.push(snap.defect_distance);
        self.highest_vacancy_row.push(snap.highest_vacancy_row);
        self.snapshots += 1;
        if snap.intact {
            self.intact_snapshots += 1;
            self.trailing_not_intact = 0;
            match self.intact_intervals.last_mut() {
                Some(iv) if was_intact => iv.1 = t,
                _ => self.intact_intervals.push((t, t)),
            }
        } else {
            self.trailing_not_intact += 1;
        }
        self.intact_fraction = Some(self.intact_snapshots as f64 / self.snapshots as f64);
        if self.never_broke {
            if self.trailing_not_intact >= self.persistence.max(1) {
                self.never_broke = false;
                self.survival_time = Some(self.times[self.times.len() - self.trailing_not_intact]);
            } else {
                self.survival_time = Some(t);
            }
        }
        let first = *self.x_offset_first.get_or_insert(snap.x_offset);
        self.x_offset_last = Some(snap.x_offset);
        self.site_translations = ((snap.x_offset - first) / snap.site_spacing).round() as i64;
        self.last_vacant.clone_from(&snap.vacant);
        Ok(())
    }
}

/// Snapshot interval of the structure probe in the claims' runs, s (0.05 s = 5 driving periods
/// at 100 Hz; fine enough that a break is dated within 0.05 s, coarse enough to cost nothing
/// against the dynamics).
pub const SNAPSHOT_SECONDS: f64 = 0.05;

/// The structure probe as an observer: one [`Snapshot`] every `every` steps, fed to a
/// [`StructureTrack`], with the centre of mass's unwrapped x at each snapshot (for the drift
/// over the intact part of a window, [`intact_drift`]).
pub struct StructureProbe {
    spec: StructureSpec,
    period: f64,
    every: u64,
    origin: u64,
    track: StructureTrack,
    x_cm: Vec<f64>,
    error: Option<StructureError>,
}

/// What a [`StructureProbe`] saw: the track and the centre of mass at each snapshot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StructureRecord {
    /// The track: intact flags, survival time, defect distance, highest vacancy row per
    /// snapshot (times counted from the probe's origin, s).
    pub track: StructureTrack,
    /// `X_cm` (unwrapped) at each snapshot, m.
    pub x_cm: Vec<f64>,
}

impl StructureProbe {
    /// Start at the simulation's current step with snapshots every `every` steps, including
    /// one of the current state (time 0).
    pub fn start(
        sim: &crate::engine::Simulation,
        spec: StructureSpec,
        every: u64,
    ) -> Result<StructureProbe, StructureError> {
        spec.check()?;
        let period = sim.geom.periods()[0];
        let mut p = StructureProbe {
            spec,
            period,
            every: every.max(1),
            origin: sim.step,
            track: StructureTrack::new(),
            x_cm: Vec::new(),
            error: None,
        };
        p.snap(sim, 0.0, crate::observe::centre_of_mass(sim).0[0]);
        if let Some(e) = p.error.take() {
            return Err(e);
        }
        Ok(p)
    }

    fn snap(&mut self, sim: &crate::engine::Simulation, t: f64, x_cm: f64) {
        if self.error.is_some() {
            return;
        }
        let r =
            match_state(&self.spec, &sim.state, self.period).and_then(|s| self.track.push(t, &s));
        match r {
            Ok(()) => self.x_cm.push(x_cm),
            Err(e) => self.error = Some(e),
        }
    }

    /// The record, or the first error a snapshot met.
    pub fn finish(self) -> Result<StructureRecord, StructureError> {
        match self.error {
            Some(e) => Err(e),
            None => Ok(StructureRecord {
                track: self.track,
                x_cm: self.x_cm,
            }),
        }
    }
}

impl crate::observe::Observer for StructureProbe {
    fn every(&self) -> u64 {
        self.every
    }
    fn origin(&self) -> u64 {
        self.origin
    }
    fn observe(&mut self, f: &crate::observe::Frame) {
        let t = (f.sim.step - self.origin) as f64 * f.sim.dt;
        self.snap(f.sim, t, f.cm().0[0]);
    }
}

/// The drift of a run over the intact part of a window.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IntactDrift {
    /// The window, s (in the record's time base).
    pub window: (f64, f64),
    /// Time covered by intact segments inside the window, s.
    pub intact_time: f64,
    /// `intact_time` over the window's length.
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub intact_fraction: f64,
    /// `<V_x^CM>` over the intact segments: their summed displacement over their summed
    /// duration, m/s (`NaN` without intact time).
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub vx_mean: f64,
    /// Standard error from the block velocities (`NaN` with fewer than two blocks), m/s.
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub vx_se: f64,
    /// Block velocities: each intact segment cut into whole blocks, m/s.
    pub blocks: Vec<f64>,
}

/// The drift over the intact part of `[t0, t1]`: the snapshots inside the window are grouped
/// into maximal runs of consecutive intact snapshots (a *segment* spans from its first to its
/// last snapshot); `vx_mean = sum(dX) / sum(dt)` over the segments; every segment is cut into
/// whole blocks of `block_snaps` snapshot intervals, whose velocities give
/// `vx_se = std / sqrt(n)`.
pub fn intact_drift(rec: &StructureRecord, t0: f64, t1: f64, block_snaps: usize) -> IntactDrift {
    let tr = &rec.track;
    let inside: Vec<usize> = (0..tr.times.len())
        .filter(|&j| tr.times[j] >= t0 - 1e-9 && tr.times[j] <= t1 + 1e-9)
        .collect();
    let (mut dx, mut dt) = (0.0, 0.0);
    let mut blocks = Vec::new();
    let b = block_snaps.max(1);
    let mut j = 0usize;
    while j < inside.len() {
        if !tr.intact[inside[j]] {
            j += 1;
            continue;
        }
        let start = j;
        while j + 1 < inside.len() && tr.intact[inside[j + 1]] {
            j += 1;
        }
        let (a, e) = (inside[start], inside[j]);
        dx += rec.x_cm[e] - rec.x_cm[a];
        dt += tr.times[e] - tr.times[a];
        let mut k = a;
        while k + b <= e {
            blocks.push((rec.x_cm[k + b] - rec.x_cm[k]) / (tr.times[k + b] - tr.times[k]));
            k += b;
        }
        j += 1;
    }
    let len = t1 - t0;
    IntactDrift {
        window: (t0, t1),
        intact_time: dt,
        intact_fraction: if len > 0.0 { dt / len } else { f64::NAN },
        vx_mean: if dt > 0.0 { dx / dt } else { f64::NAN },
        vx_se: if blocks.len() >= 2 {
            crate::util::stats::std_error(&blocks)
        } else {
            f64::NAN
        },
        blocks,
    }
}
