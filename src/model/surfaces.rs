//! Curved container walls: the inner surface of a z-axis cylinder and of a z-axis cone, with
//! the geometry, the operation order and the conventions of LAMMPS 29 Sep 2021 (classic
//! GRANULAR package), so that the engine can reproduce its wall forces to the bit.
//!
//! * [`ZCylinder`] is `fix wall/gran ... zcylinder Rc` (`FixWallGran::post_force`): the axis is
//!   the z axis through `x = y = 0` (this LAMMPS version has no centre argument);
//!   `delxy = sqrt(x^2 + y^2)`, `delr = Rc - delxy`; in contact when `delr <= R` and
//!   `!(rsq > R^2)` with `del = (-delr/delxy) (x, y, 0)` (from the wall point to the centre,
//!   pointing to the axis), overlap `R - |del|`, curvature `rwall = -2 Rc` inside (`+2 Rc`
//!   outside).
//! * [`Cone`] is `region ID cone z c1 c2 Rlo Rhi lo hi side in [open k]` as seen by
//!   `fix wall/gran/region` (`RegCone::surface_interior`, `RegCone::surface_exterior`,
//!   `Region::surface`): the current radius is `R(z) = Rlo + (z - lo) (Rhi - Rlo) / (hi - lo)`;
//!   interior contacts are the side (the grain projected on the generator of its meridian
//!   half-plane, clamped to the segment, contact when `dist < cutoff`, curvature
//!   `-2 R(z_s)` at the contact point) and the two flat end caps; a grain whose centre is
//!   outside the cone gets no interior contact. With an open face `Region::surface` adds the
//!   exterior contact (nearest point of the half trapezoid, curvature also `-2 R(z_s)`).
//! * [`polyhertz`] is the curvature factor of `FixWallGran::hertz_history`:
//!   `sqrt(delta R)` for a flat wall (`rwall = 0`), else `sqrt(delta R rwall / (rwall + R))`,
//!   i.e. `R_eff = R rwall / (rwall + R)`; it is NaN when `rwall < 0` and `|rwall| < R`
//!   ([`curvature_finite`]).
//! * A moving cone is a LAMMPS dynamic region (`move NULL NULL v_dz`): the grain is moved back
//!   by the displacement, `z - dz` ([`region_displacement`]), and the wall velocity is the
//!   backward difference `(dz(n) - dz(n-1)) / dt` ([`region_velocity`], `Region::set_velocity`),
//!   not the analytic derivative. A vibrating cylinder (`wiggle z`) does not move its geometry;
//!   its wall velocity is the analytic [`crate::model::walls::Motion::at`].
//!
//! Units: SI (m, s, m/s). Sources: LAMMPS `src/GRANULAR/fix_wall_gran.cpp`,
//! `src/GRANULAR/fix_wall_gran_region.cpp`, `src/region_cone.cpp`, `src/region.cpp`; the
//! commits read are listed in `report/cylinder/ASSUMPTIONS.md`, section 3.

#![warn(missing_docs)]

use crate::model::contact::Coeffs;
use crate::model::walls::Motion;

/// LAMMPS `iwall` of a cone's `lo` end cap (interior) and of the exterior contact.
pub const IWALL_LO: u8 = 0;
/// LAMMPS `iwall` of a cone's `hi` end cap.
pub const IWALL_HI: u8 = 1;
/// LAMMPS `iwall` of a cone's lateral surface.
pub const IWALL_SIDE: u8 = 2;
/// LAMMPS `RegCone::tmax` for an interior cone: the most contacts one grain may have
/// (`fix wall/gran/region` stops with "Too many wall/gran/region contacts" beyond it).
pub const CONE_MAX_CONTACTS: usize = 2;
/// LAMMPS `RegCone::cmax`: the size of the region's contact buffer.
const CONE_BUFFER: usize = 3;

/// One grain-surface contact, as the wall kernel receives it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SurfaceContact {
    /// From the contact point on the surface to the grain centre, m (`dx, dy, dz` of
    /// `FixWallGran`, `delx, dely, delz` of a region contact).
    pub del: [f64; 3],
    /// Squared distance handed to `hertz_history`, m^2: `del . del` for the cylinder,
    /// `r * r` of the region's distance for a cone (LAMMPS computes them so).
    pub rsq: f64,
    /// Distance between the centre and the contact point, m (`sqrt(rsq)`, as the kernel takes
    /// it).
    pub r: f64,
    /// Wall curvature radius in LAMMPS's convention, m: 0 flat, negative concave (`-2 Rc`
    /// inside a cylinder, `-2 R(z_s)` on a cone), positive convex.
    pub rwall: f64,
    /// LAMMPS `iwall` (cone: [`IWALL_LO`], [`IWALL_HI`], [`IWALL_SIDE`]; cylinder: 0); the key
    /// that matches a contact to its stored tangential history.
    pub iwall: u8,
}

impl SurfaceContact {
    /// Overlap `R - r` for a grain of radius `rad`, m.
    #[inline]
    pub fn overlap(&self, rad: f64) -> f64 {
        rad - self.r
    }
}

/// The curvature factor `polyhertz` of LAMMPS `FixWallGran::hertz_history`, in its operation
/// order: `sqrt((R - r) R)` for `rwall == 0`, else `sqrt((R - r) R rwall / (rwall + R))`;
/// `overlap = R - r`, m; result in m.
#[inline]
pub fn polyhertz(overlap: f64, rad: f64, rwall: f64) -> f64 {
    if rwall == 0.0 {
        (overlap * rad).sqrt()
    } else {
        (overlap * rad * rwall / (rwall + rad)).sqrt()
    }
}

/// Effective radius of the grain-wall Hertz contact in LAMMPS's convention: `R` for a flat
/// wall, `R rwall / (rwall + R)` otherwise (`2 R Rc / (2 Rc - R)` inside a cylinder), m.
pub fn effective_radius(rad: f64, rwall: f64) -> f64 {
    if rwall == 0.0 {
        rad
    } else {
        rad * rwall / (rwall + rad)
    }
}

/// Whether [`polyhertz`] is finite for a grain of radius `rad` on a wall of curvature `rwall`:
/// flat, convex, or concave with `|rwall| > R`. LAMMPS returns NaN (or infinity) otherwise.
pub fn curvature_finite(rad: f64, rwall: f64) -> bool {
    rwall >= 0.0 || -rwall > rad
}

/// Displacement along z of a LAMMPS dynamic region moved by the equal-style variable
/// `dz = A - A*cos(w*step*dt)` at timestep `step`, m: `A - A cos((w step) dt)`, 0 when `A = 0`.
/// `omega` is `w` in rad/s (written to the deck with all its bits).
#[inline]
pub fn region_displacement(amplitude: f64, omega: f64, step: u64, dt: f64) -> f64 {
    if amplitude == 0.0 {
        return 0.0;
    }
    amplitude - amplitude * (omega * step as f64 * dt).cos()
}

/// Wall velocity of that region at timestep `step`, m/s: LAMMPS `Region::set_velocity`,
/// `(dz(step) - dz(step - 1)) / dt`, and 0 at timestep 0. It lags the analytic `A w sin(w t)`
/// by half a step (relative difference of order `w dt / 2`).
#[inline]
pub fn region_velocity(amplitude: f64, omega: f64, step: u64, dt: f64) -> f64 {
    if step == 0 || amplitude == 0.0 {
        return 0.0;
    }
    (region_displacement(amplitude, omega, step, dt)
        - region_displacement(amplitude, omega, step - 1, dt))
        / dt
}

/// The inner surface of a cylinder of radius `radius` around the z axis through `x = y = 0`
/// (LAMMPS `zcylinder`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZCylinder {
    /// Radius `Rc`, m.
    pub radius: f64,
}

impl ZCylinder {
    /// The contact of a grain at `x` with radius `rad`, or `None` when apart (LAMMPS: no
    /// contact when `Rc - delxy > R`, or when `rsq > R^2`). The operations are LAMMPS's:
    /// `dx = (-delr / delxy) * x`, `rsq = dx*dx + dy*dy + dz*dz` with `dz = 0`.
    #[inline]
    pub fn contact(&self, x: [f64; 3], rad: f64) -> Option<SurfaceContact> {
        let delxy = (x[0] * x[0] + x[1] * x[1]).sqrt();
        let delr = self.radius - delxy;
        if delr > rad {
            return None;
        }
        let dx = -delr / delxy * x[0];
        let dy = -delr / delxy * x[1];
        let dz = 0.0;
        let rsq = dx * dx + dy * dy + dz * dz;
        if rsq > rad * rad {
            return None;
        }
        let rwall = if delxy < self.radius {
            -2.0 * self.radius
        } else {
            2.0 * self.radius
        };
        Some(SurfaceContact {
            del: [dx, dy, dz],
            rsq,
            r: rsq.sqrt(),
            rwall,
            iwall: 0,
        })
    }

    /// Signed distance from the grain centre to the surface, m: `Rc - sqrt(x^2 + y^2)`,
    /// positive inside.
    #[inline]
    pub fn gap(&self, x: [f64; 3]) -> f64 {
        self.radius - (x[0] * x[0] + x[1] * x[1]).sqrt()
    }

    /// Unit normal of the surface at the point nearest to `x`, pointing into the container
    /// (towards the axis); `None` on the axis, where it is undefined.
    pub fn inward_normal(&self, x: [f64; 3]) -> Option<[f64; 3]> {
        let rho = (x[0] * x[0] + x[1] * x[1]).sqrt();
        if rho == 0.0 {
            None
        } else {
            Some([-x[0] / rho, -x[1] / rho, 0.0])
        }
    }
}

/// Up to `CONE_BUFFER` contacts of one grain with a cone, in LAMMPS's order.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Contacts {
    n: usize,
    c: [SurfaceContact; CONE_BUFFER],
}

impl Contacts {
    /// The contacts, in the order LAMMPS processes them.
    pub fn as_slice(&self) -> &[SurfaceContact] {
        &self.c[..self.n]
    }

    /// Number of contacts.
    pub fn len(&self) -> usize {
        self.n
    }

    /// True when there is no contact.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
}

/// Which faces of a cone carry no wall (LAMMPS `open 1`, `open 2`, `open 3`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct OpenFaces {
    /// The `lo` end cap is open (`open 1`).
    pub lo: bool,
    /// The `hi` end cap is open (`open 2`).
    pub hi: bool,
    /// The lateral surface is open (`open 3`).
    pub side: bool,
}

impl OpenFaces {
    /// Any face open: LAMMPS then evaluates both the interior and the exterior contacts.
    pub fn any(&self) -> bool {
        self.lo || self.hi || self.side
    }
}

/// A cone (or truncated cone) around the z axis through `(c[0], c[1])`, between `z = lo`
/// (radius `radius_lo`) and `z = hi` (radius `radius_hi`), grains inside (LAMMPS
/// `region cone z c1 c2 Rlo Rhi lo hi side in`), in its rest position; a moving cone is
/// evaluated at `x - (0, 0, dz)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cone {
    /// Axis position `(c1, c2)` in the xy plane, m.
    pub c: [f64; 2],
    /// Radius at `lo`, m.
    pub radius_lo: f64,
    /// Radius at `hi`, m.
    pub radius_hi: f64,
    /// Lower end, m.
    pub lo: f64,
    /// Upper end, m.
    pub hi: f64,
    /// Faces without a wall.
    pub open: OpenFaces,
}

/// Why a cone cannot be built (LAMMPS's own checks of `region cone`, plus `hi > lo`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ConeError {
    /// A radius is negative or not finite.
    Radius(f64),
    /// Both radii are zero.
    ZeroRadii,
    /// `hi <= lo` (LAMMPS refuses `hi == lo`; we also refuse a reversed cone).
    Length {
        /// The `lo` given.
        lo: f64,
        /// The `hi` given.
        hi: f64,
    },
}

impl std::fmt::Display for ConeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ConeError::Radius(r) => write!(f, "cone radius {r} must be finite and >= 0"),
            ConeError::ZeroRadii => write!(f, "cone radii cannot both be 0"),
            ConeError::Length { lo, hi } => {
                write!(f, "cone ends lo = {lo}, hi = {hi}: hi must be above lo")
            }
        }
    }
}

impl std::error::Error for ConeError {}

impl Cone {
    /// A checked cone.
    pub fn new(
        c: [f64; 2],
        radius_lo: f64,
        radius_hi: f64,
        lo: f64,
        hi: f64,
        open: OpenFaces,
    ) -> Result<Cone, ConeError> {
        for r in [radius_lo, radius_hi] {
            if !(r.is_finite() && r >= 0.0) {
                return Err(ConeError::Radius(r));
            }
        }
        if radius_lo == 0.0 && radius_hi == 0.0 {
            return Err(ConeError::ZeroRadii);
        }
        if !(lo.is_finite() && hi.is_finite() && hi > lo) {
            return Err(ConeError::Length { lo, hi });
        }
        Ok(Cone {
            c,
            radius_lo,
            radius_hi,
            lo,
            hi,
            open,
        })
    }

    /// Current radius `Rlo + (z - lo) (Rhi - Rlo) / (hi - lo)`, m (LAMMPS's expression).
    #[inline]
    pub fn radius_at(&self, z: f64) -> f64 {
        self.radius_lo + (z - self.lo) * (self.radius_hi - self.radius_lo) / (self.hi - self.lo)
    }

    /// LAMMPS `RegCone::inside`: on or inside the cone's volume.
    pub fn inside(&self, x: [f64; 3]) -> bool {
        let del1 = x[0] - self.c[0];
        let del2 = x[1] - self.c[1];
        let dist = (del1 * del1 + del2 * del2).sqrt();
        dist <= self.radius_at(x[2]) && x[2] >= self.lo && x[2] <= self.hi
    }

    /// LAMMPS `RegCone::surface_interior` (z axis) for a point `x` in the cone's frame: the
    /// side (when `r > 0` and the side is closed), then the `lo` and `hi` caps (when closed),
    /// each when nearer than `cutoff`; nothing when `x` is outside the cone.
    pub fn surface_interior(&self, x: [f64; 3], cutoff: f64) -> Contacts {
        let mut out = Contacts::default();
        out.n = self.interior_into(x, cutoff, &mut out.c);
        out
    }

    /// LAMMPS `RegCone::surface_exterior` (z axis): at most one contact, with the nearest point
    /// of the half trapezoid (side and closed caps) when nearer than `cutoff`; nothing when `x`
    /// is inside the cone or far from it. The curvature is `-2 R(z_s)` for the side (LAMMPS's
    /// concave sign, kept) and 0 for a cap.
    pub fn surface_exterior(&self, x: [f64; 3], cutoff: f64) -> Contacts {
        let mut out = Contacts::default();
        out.n = self.exterior_into(x, cutoff, &mut out.c);
        out
    }

    /// LAMMPS `Region::surface` for this static interior cone: the interior contacts when no
    /// face is open; with an open face, exterior then interior contacts written into one
    /// buffer from its start (as LAMMPS does: one of the two is empty except on the surface
    /// itself, where the interior contacts overwrite the exterior one and the count is the
    /// sum).
    pub fn surface(&self, x: [f64; 3], cutoff: f64) -> Contacts {
        if !self.open.any() {
            return self.surface_interior(x, cutoff);
        }
        let mut out = Contacts::default();
        let ne = self.exterior_into(x, cutoff, &mut out.c);
        let ni = self.interior_into(x, cutoff, &mut out.c);
        // LAMMPS's buffer holds 3; more happens only on the surface itself
        out.n = (ne + ni).min(CONE_BUFFER);
        out
    }

    /// [`Cone::surface`] of the cone displaced by `dz` along z (a LAMMPS dynamic region moved by
    /// `move NULL NULL v_dz`): the point is moved back first, `x - (0, 0, dz)`, as
    /// `Region::inverse_transform` does (its `x - 0` and `y - 0` are the identity on the bits);
    /// the contact vectors are unchanged by a translation.
    pub fn surface_moved(&self, x: [f64; 3], dz: f64, cutoff: f64) -> Contacts {
        self.surface([x[0], x[1], x[2] - dz], cutoff)
    }

    /// Distance from `x` (cone frame) to the nearest closed face of the cone, m: the exact
    /// distance to the surface of revolution (its nearest point lies in the meridian half-plane
    /// of `x`), whether `x` is inside or not. For candidate lists and violation reports.
    pub fn distance(&self, x: [f64; 3]) -> f64 {
        let del1 = x[0] - self.c[0];
        let del2 = x[1] - self.c[1];
        let r = (del1 * del1 + del2 * del2).sqrt();
        let p = [r, x[2]];
        let mut best = f64::INFINITY;
        if !self.open.side {
            best = best.min(segment_distance_2d(
                [self.radius_lo, self.lo],
                [self.radius_hi, self.hi],
                p,
            ));
        }
        if !self.open.lo {
            best = best.min(segment_distance_2d(
                [0.0, self.lo],
                [self.radius_lo, self.lo],
                p,
            ));
        }
        if !self.open.hi {
            best = best.min(segment_distance_2d(
                [0.0, self.hi],
                [self.radius_hi, self.hi],
                p,
            ));
        }
        best
    }

    /// Unit normal of the lateral surface in the meridian half-plane of `x`, pointing into the
    /// cone, as a 3D vector; `None` on the axis. For a funnel (`Rhi > Rlo`) it points towards
    /// the axis and up.
    pub fn side_inward_normal(&self, x: [f64; 3]) -> Option<[f64; 3]> {
        let del1 = x[0] - self.c[0];
        let del2 = x[1] - self.c[1];
        let r = (del1 * del1 + del2 * del2).sqrt();
        if r == 0.0 {
            return None;
        }
        let dr = self.radius_hi - self.radius_lo;
        let h = self.hi - self.lo;
        let len = (dr * dr + h * h).sqrt();
        let (nr, nz) = (-h / len, dr / len);
        Some([nr * del1 / r, nr * del2 / r, nz])
    }

    /// `surface_interior` writing into `buf` from index 0; returns the count.
    fn interior_into(
        &self,
        x: [f64; 3],
        cutoff: f64,
        buf: &mut [SurfaceContact; CONE_BUFFER],
    ) -> usize {
        let (c1, c2) = (self.c[0], self.c[1]);
        let (rlo, rhi, lo, hi) = (self.radius_lo, self.radius_hi, self.lo, self.hi);
        let del1 = x[0] - c1;
        let del2 = x[1] - c2;
        let r = (del1 * del1 + del2 * del2).sqrt();
        let currentradius = rlo + (x[2] - lo) * (rhi - rlo) / (hi - lo);
        // x is exterior to the cone
        if r > currentradius || x[2] < lo || x[2] > hi {
            return 0;
        }
        let mut n = 0;
        if r > 0.0 && !self.open.side {
            let surflo = [c1 + del1 * rlo / r, c2 + del2 * rlo / r, lo];
            let surfhi = [c1 + del1 * rhi / r, c2 + del2 * rhi / r, hi];
            let xs = point_on_line_segment(surflo, surfhi, x);
            let del = [x[0] - xs[0], x[1] - xs[1], x[2] - xs[2]];
            let dist = (del[0] * del[0] + del[1] * del[1] + del[2] * del[2]).sqrt();
            if dist < cutoff {
                buf[n] = region_contact(
                    del,
                    dist,
                    -2.0 * (rlo + (xs[2] - lo) * (rhi - rlo) / (hi - lo)),
                    IWALL_SIDE,
                );
                n += 1;
            }
        }
        let delta = x[2] - lo;
        if delta < cutoff && !self.open.lo {
            buf[n] = region_contact([0.0, 0.0, delta], delta, 0.0, IWALL_LO);
            n += 1;
        }
        let delta = hi - x[2];
        if delta < cutoff && !self.open.hi {
            buf[n] = region_contact([0.0, 0.0, -delta], delta, 0.0, IWALL_HI);
            n += 1;
        }
        n
    }

    /// `surface_exterior` writing `buf[0]` (also when it returns 0, as LAMMPS does once it has
    /// passed its early exits); returns the count.
    fn exterior_into(
        &self,
        x: [f64; 3],
        cutoff: f64,
        buf: &mut [SurfaceContact; CONE_BUFFER],
    ) -> usize {
        let (c1, c2) = (self.c[0], self.c[1]);
        let (rlo, rhi, lo, hi) = (self.radius_lo, self.radius_hi, self.lo, self.hi);
        let maxradius = rlo.max(rhi);
        let del1 = x[0] - c1;
        let del2 = x[1] - c2;
        let r = (del1 * del1 + del2 * del2).sqrt();
        let currentradius = rlo + (x[2] - lo) * (rhi - rlo) / (hi - lo);
        // far enough from the cone that there is no contact, or interior to it
        if r >= maxradius + cutoff || x[2] <= lo - cutoff || x[2] >= hi + cutoff {
            return 0;
        }
        if r < currentradius && x[2] > lo && x[2] < hi {
            return 0;
        }
        // the half trapezoid of the cone in the meridian plane of x
        let corner1 = [c1 + del1 * rlo / r, c2 + del2 * rlo / r, lo];
        let corner2 = [c1 + del1 * rhi / r, c2 + del2 * rhi / r, hi];
        let corner3 = [c1, c2, lo];
        let corner4 = [c1, c2, hi];
        let mut nearest = [0.0; 3];
        let mut distsq = BIG;
        let mut crad = 0.0;
        if !self.open.side {
            let xp = point_on_line_segment(corner1, corner2, x);
            distsq = closest(x, xp, &mut nearest, distsq);
            crad = -2.0 * (rlo + (nearest[2] - lo) * (rhi - rlo) / (hi - lo));
        }
        if !self.open.lo {
            let xp = point_on_line_segment(corner1, corner3, x);
            let prev = distsq;
            distsq = closest(x, xp, &mut nearest, distsq);
            if distsq < prev {
                crad = 0.0;
            }
        }
        if !self.open.hi {
            let xp = point_on_line_segment(corner2, corner4, x);
            let prev = distsq;
            distsq = closest(x, xp, &mut nearest, distsq);
            if distsq < prev {
                crad = 0.0;
            }
        }
        // Region::add_contact
        let del = [x[0] - nearest[0], x[1] - nearest[1], x[2] - nearest[2]];
        let dist = (del[0] * del[0] + del[1] * del[1] + del[2] * del[2]).sqrt();
        buf[0] = region_contact(del, dist, crad, IWALL_LO);
        usize::from(dist < cutoff)
    }
}

/// LAMMPS `RegCone`'s `BIG`.
const BIG: f64 = 1.0e20;

/// A region contact as `fix wall/gran/region` hands it to the kernel: `rsq = r * r`.
#[inline]
fn region_contact(del: [f64; 3], r: f64, rwall: f64, iwall: u8) -> SurfaceContact {
    let rsq = r * r;
    SurfaceContact {
        del,
        rsq,
        r: rsq.sqrt(),
        rwall,
        iwall,
    }
}

/// LAMMPS `MathExtra::dot3`.
#[inline]
fn dot3(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// LAMMPS `Region::point_on_line_segment`: the point of segment `a b` nearest to `c`
/// (`t = (c - a).(b - a) / |b - a|^2`, clamped to the ends).
#[inline]
fn point_on_line_segment(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [f64; 3] {
    let ba = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let ca = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let t = dot3(ca, ba) / dot3(ba, ba);
    if t <= 0.0 {
        a
    } else if t >= 1.0 {
        b
    } else {
        [a[0] + t * ba[0], a[1] + t * ba[1], a[2] + t * ba[2]]
    }
}

/// LAMMPS `RegCone::closest`: keep `near` in `nearest` when it is strictly nearer than `dsq`.
#[inline]
fn closest(x: [f64; 3], near: [f64; 3], nearest: &mut [f64; 3], dsq: f64) -> f64 {
    let d = [x[0] - near[0], x[1] - near[1], x[2] - near[2]];
    let rsq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    if rsq >= dsq {
        return dsq;
    }
    *nearest = near;
    rsq
}

/// Distance from `p` to the segment `a b` in a plane, m.
fn segment_distance_2d(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> f64 {
    let ba = [b[0] - a[0], b[1] - a[1]];
    let pa = [p[0] - a[0], p[1] - a[1]];
    let len2 = ba[0] * ba[0] + ba[1] * ba[1];
    let t = if len2 > 0.0 {
        ((pa[0] * ba[0] + pa[1] * ba[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let d = [pa[0] - t * ba[0], pa[1] - t * ba[1]];
    (d[0] * d[0] + d[1] * d[1]).sqrt()
}

/// Tangential histories of one grain's contacts with one region, with the bookkeeping of LAMMPS
/// `FixWallGranRegion` (`ncontact`, `walls`, `history_many`, `update_contacts`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RegionHistory {
    /// Stored contacts.
    pub n: u8,
    /// The `iwall` of each stored contact.
    pub iwall: [u8; CONE_MAX_CONTACTS],
    /// The tangential spring of each stored contact, m.
    pub h: [[f64; 3]; CONE_MAX_CONTACTS],
}

/// More region contacts for one grain than LAMMPS allows ([`CONE_MAX_CONTACTS`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TooManyContacts(pub usize);

impl RegionHistory {
    /// Match this step's contacts (their `iwall`s, in the region's order) to the stored
    /// histories, as `FixWallGranRegion::post_force` and `update_contacts` do: no contact
    /// forgets everything; a single contact with the single stored `iwall` keeps it; otherwise
    /// stored contacts that disappeared are deleted (the last one copied over them) and new
    /// ones are added with a zero history. Returns LAMMPS's `c2r`; contact `ic` uses the history
    /// slot `c2r[ic]` (for at most two contacts this is exactly the slot holding its `iwall`).
    pub fn update(&mut self, iwalls: &[u8]) -> Result<[usize; CONE_MAX_CONTACTS], TooManyContacts> {
        let nc = iwalls.len();
        if nc > CONE_MAX_CONTACTS {
            return Err(TooManyContacts(nc));
        }
        let mut c2r = [0usize; CONE_MAX_CONTACTS];
        if nc == 0 {
            self.n = 0;
            return Ok(c2r);
        }
        if nc == 1 {
            c2r[0] = 0;
            if self.n == 0 {
                self.n = 1;
                self.iwall[0] = iwalls[0];
                self.h[0] = [0.0; 3];
                return Ok(c2r);
            }
            if self.n == 1 && self.iwall[0] == iwalls[0] {
                return Ok(c2r);
            }
        }
        // update_contacts: delete stored contacts that are not in the new list
        let mut iold = 0;
        while iold < self.n as usize {
            if iwalls.contains(&self.iwall[iold]) {
                iold += 1;
            } else {
                let ilast = self.n as usize - 1;
                self.h[iold] = self.h[ilast];
                self.iwall[iold] = self.iwall[ilast];
                self.n -= 1;
            }
        }
        // add the new ones; c2r indexed as LAMMPS fills it
        let nold = self.n as usize;
        for (inew, &w) in iwalls.iter().enumerate() {
            match self.iwall[..nold].iter().position(|&s| s == w) {
                Some(m) => c2r[m] = inew,
                None => {
                    let iadd = self.n as usize;
                    c2r[iadd] = inew;
                    self.h[iadd] = [0.0; 3];
                    self.iwall[iadd] = w;
                    self.n += 1;
                }
            }
        }
        Ok(c2r)
    }
}

/// The shape of a curved wall.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// Inner surface of a z-axis cylinder through `x = y = 0` (LAMMPS `zcylinder`).
    Cylinder(ZCylinder),
    /// A z-axis cone, grains inside (LAMMPS `region cone ... side in` with
    /// `fix wall/gran/region`), moved rigidly along z by the wall's motion.
    Cone(Cone),
}

impl Shape {
    /// Radius of the container this shape bounds at height `z` (rest position), m: the
    /// cylinder's radius; for a cone `R(z)` between its ends, `0` below a closed `lo` face and
    /// above a closed `hi` face, `radius_lo` below an open `lo` face; `None` where the shape
    /// does not bound the container (above an open `hi` face). For pour regions and volume
    /// estimates, not for forces.
    pub fn section_radius(&self, z: f64) -> Option<f64> {
        match self {
            Shape::Cylinder(c) => Some(c.radius),
            Shape::Cone(c) => {
                if z < c.lo {
                    Some(if c.open.lo { c.radius_lo } else { 0.0 })
                } else if z > c.hi {
                    if c.open.hi {
                        None
                    } else {
                        Some(0.0)
                    }
                } else {
                    Some(c.radius_at(z))
                }
            }
        }
    }

    /// Whether a grain of radius `rad` centred at `x` (rest position) lies inside the container
    /// this shape bounds, at least `rad` from every wall of it: cylinder `Rc - sqrt(x^2 + y^2)
    /// >= R`; cone: the centre not below its top outside it ([`Cone::inside`]) and at least `R`
    /// from its closed faces ([`Cone::distance`]). For the pour's insertion test.
    pub fn clear_inside(&self, x: [f64; 3], rad: f64) -> bool {
        match self {
            Shape::Cylinder(c) => c.gap(x) >= rad,
            Shape::Cone(c) => (x[2] > c.hi || c.inside(x)) && c.distance(x) >= rad,
        }
    }
}

/// A curved container wall: its shape, its vibration along z, its grain-wall law and the
/// tangential histories of its contacts.
///
/// Motion: a cylinder vibrating along its own axis keeps its geometry and moves its surface at
/// the analytic `wiggle` velocity ([`Motion::at`]); a cone is a LAMMPS dynamic region moved by
/// [`region_displacement`] with the wall velocity [`region_velocity`] (the motion's phase must
/// be 0, as LAMMPS's `wiggle` and the deck's variable).
#[derive(Debug, Clone)]
pub struct SurfaceWall {
    /// Name (from the scene), for messages.
    pub name: String,
    /// The geometry at rest.
    pub shape: Shape,
    /// The vibration along z ([`Motion::STATIC`] for a static wall).
    pub motion: Motion,
    /// The grain-wall contact law.
    pub coeffs: Coeffs,
    /// Whether the law has a tangential part.
    pub frictional: bool,
    /// Name of the contact set in the scene.
    pub contact: String,
    /// Cylinder: one tangential history per grain (empty when frictionless), m.
    pub history: Vec<[f64; 3]>,
    /// Cone: the histories of each grain's contacts (empty when frictionless).
    pub region_history: Vec<RegionHistory>,
}

impl SurfaceWall {
    /// A wall with empty histories (the engine sizes them).
    pub fn new(name: &str, shape: Shape, motion: Motion, coeffs: Coeffs, contact: &str) -> Self {
        SurfaceWall {
            name: name.to_string(),
            shape,
            motion,
            frictional: coeffs.frictional(),
            coeffs,
            contact: contact.to_string(),
            history: Vec::new(),
            region_history: Vec::new(),
        }
    }

    /// Displacement of the geometry along z at `step`, m (0 for a cylinder, whose geometry does
    /// not change when it slides along its axis).
    #[inline]
    pub fn displacement(&self, step: u64, dt: f64) -> f64 {
        match self.shape {
            Shape::Cylinder(_) => 0.0,
            Shape::Cone(_) => {
                region_displacement(self.motion.amplitude, self.motion.omega, step, dt)
            }
        }
    }

    /// Velocity of the wall's surface along z at `step`, m/s.
    #[inline]
    pub fn velocity(&self, step: u64, dt: f64) -> f64 {
        match self.shape {
            Shape::Cylinder(_) => self.motion.at(0.0, step, dt).1,
            Shape::Cone(_) => region_velocity(self.motion.amplitude, self.motion.omega, step, dt),
        }
    }

    /// A lower bound of the distance from `x` to the wall over its whole motion, m (for
    /// candidate lists: a grain with `R + skin/2` below it may touch before the next rebuild).
    /// The distance to a surface translated by `s` along z is 1-Lipschitz in `s`, and the cone's
    /// displacement stays in `[0, 2A]`.
    pub fn distance_bound(&self, x: [f64; 3]) -> f64 {
        match self.shape {
            Shape::Cylinder(c) => c.gap(x).abs(),
            Shape::Cone(c) => {
                let a = self.motion.amplitude.abs();
                c.distance([x[0], x[1], x[2] - a]) - a
            }
        }
    }

    /// The contacts the force evaluation finds for a grain at `x` with radius `rad` at `step`
    /// (cylinder: at most one; cone: [`Cone::surface_moved`]), for observers.
    pub fn contacts(&self, x: [f64; 3], rad: f64, step: u64, dt: f64) -> Contacts {
        match self.shape {
            Shape::Cylinder(c) => {
                let mut out = Contacts::default();
                if let Some(one) = c.contact(x, rad) {
                    out.c[0] = one;
                    out.n = 1;
                }
                out
            }
            Shape::Cone(c) => c.surface_moved(x, self.displacement(step, dt), rad),
        }
    }

    /// Depth of a grain in the wall at `step`, m: `R` minus the distance from its centre to the
    /// wall when the centre is inside the container, `R` plus that distance when it is outside
    /// (a grain behind the wall counts fully, as for planes); positive when they overlap.
    pub fn depth(&self, x: [f64; 3], rad: f64, step: u64, dt: f64) -> f64 {
        let d = match self.shape {
            Shape::Cylinder(c) => return rad - c.gap(x),
            Shape::Cone(c) => c.distance([x[0], x[1], x[2] - self.displacement(step, dt)]),
        };
        if self.behind(x, step, dt) {
            rad + d
        } else {
            rad - d
        }
    }

    /// Whether the centre `x` is outside the container this wall bounds at `step`: beyond the
    /// cylinder, or below the cone's top outside the cone.
    pub fn behind(&self, x: [f64; 3], step: u64, dt: f64) -> bool {
        match self.shape {
            Shape::Cylinder(c) => c.gap(x) < 0.0,
            Shape::Cone(c) => {
                let p = [x[0], x[1], x[2] - self.displacement(step, dt)];
                p[2] <= c.hi && !c.inside(p)
            }
        }
    }
}
