//! The room a moving container leaves for its grains: along each non-periodic axis, the space
//! between every bound on the low side (a wall with a `+` normal, a cone's closed `lo` face,
//! the domain's `lo` face) and every bound on the high side (`-` normals, a cone's closed `hi`
//! face, the domain's `hi` face) at their closest approach over the motion.
//!
//! A bound at rest position `p0` moving as `p0 + A [cos(phi) - cos(w t + phi)]` sweeps
//! `[p0 + A cos(phi) - A, p0 + A cos(phi) + A]`. Two bounds at the same angular frequency `w`
//! keep the gap `g0 - [A_h cos(w t + phi_h) - A_l cos(w t + phi_l)]`, a sinusoid about
//! `g0 = (p0_h + A_h cos(phi_h)) - (p0_l + A_l cos(phi_l))` of amplitude
//! `|A_h e^{i phi_h} - A_l e^{i phi_l}| = sqrt(A_h^2 + A_l^2 - 2 A_h A_l cos(phi_h - phi_l))`:
//! two plates shaken together keep their gap. At different frequencies the gap comes as close
//! as the extremes allow (the lowest high bound less the highest low bound), the value taken.

use super::valid::{ValidSurface, ValidWall};
use super::{num, AXES};
use crate::model::neighbor::BoxGeom;
use crate::model::surfaces::Shape;
use crate::model::walls::Motion;
use crate::util::error::SceneError;

/// One bound of the grains' space along an axis.
#[derive(Debug, Clone)]
pub(super) struct Bound {
    /// How messages name it (`wall \`bottom\` (walls[0], normal +z)`).
    pub what: String,
    /// The field of its motion (`walls[0].motion`), or of the domain face.
    pub field: String,
    /// The motion as written, for messages.
    pub written: String,
    /// Rest position, m.
    pub p0: f64,
    /// The motion (static for a domain face).
    pub motion: Motion,
}

impl Bound {
    /// Centre of the sweep, m.
    fn centre(&self) -> f64 {
        self.p0 + self.motion.amplitude * self.motion.phase.cos()
    }

    /// Lowest and highest position, m.
    pub fn range(&self) -> (f64, f64) {
        let c = self.centre();
        (c - self.motion.amplitude, c + self.motion.amplitude)
    }

    /// Whether it moves.
    pub fn moves(&self) -> bool {
        self.motion.amplitude > 0.0
    }
}

/// The smallest gap between the low bound `l` and the high bound `h` over the motion, m (see
/// the module's doc).
pub(super) fn min_gap(l: &Bound, h: &Bound) -> f64 {
    let (ml, mh) = (l.motion, h.motion);
    if l.moves() && h.moves() && ml.omega == mh.omega {
        let g0 = h.centre() - l.centre();
        let (al, ah) = (ml.amplitude, mh.amplitude);
        let amp2 = ah * ah + al * al - 2.0 * ah * al * (mh.phase - ml.phase).cos();
        g0 - amp2.max(0.0).sqrt()
    } else {
        h.range().0 - l.range().1
    }
}

/// The low and the high bounds along `axis` (none on a periodic axis).
pub(super) fn bounds(
    geom: &BoxGeom,
    walls: &[ValidWall],
    surfaces: &[ValidSurface],
    axis: usize,
) -> (Vec<Bound>, Vec<Bound>) {
    let (mut lows, mut highs) = (Vec::new(), Vec::new());
    if geom.periodic[axis] {
        return (lows, highs);
    }
    let fmt = |v: &Option<super::VibratingSpec>| match v {
        None => super::format::fmt_motion(&super::MotionSpec::Static),
        Some(v) => super::format::fmt_motion(&super::MotionSpec::Vibrating(*v)),
    };
    for w in walls.iter().filter(|w| w.axis == axis) {
        let b = Bound {
            what: format!(
                "wall `{}` (walls[{}], normal {})",
                w.name, w.index, w.normal
            ),
            field: format!("walls[{}].motion", w.index),
            written: fmt(&w.vibration),
            p0: w.position,
            motion: w.motion,
        };
        if w.sign > 0.0 {
            lows.push(b);
        } else {
            highs.push(b);
        }
    }
    if axis == 2 {
        for s in surfaces {
            let Shape::Cone(c) = s.shape else { continue };
            for (open, p0, face) in [(c.open.lo, c.lo, "lo"), (c.open.hi, c.hi, "hi")] {
                if open {
                    continue;
                }
                let b = Bound {
                    what: format!(
                        "the closed {face} face of cone `{}` (surfaces[{}])",
                        s.name, s.index
                    ),
                    field: format!("surfaces[{}].motion", s.index),
                    written: fmt(&s.vibration),
                    p0,
                    motion: s.motion,
                };
                if face == "lo" {
                    lows.push(b);
                } else {
                    highs.push(b);
                }
            }
        }
    }
    // the domain's faces last, so that messages name a wall where one is as close
    for (side, face) in [(&mut lows, "lo"), (&mut highs, "hi")] {
        let p0 = if face == "lo" {
            geom.lo[axis]
        } else {
            geom.hi[axis]
        };
        side.push(Bound {
            what: format!("the domain's {face} face (domain.{face}[{axis}])"),
            field: format!("domain.{face}[{axis}]"),
            written: num(p0),
            p0,
            motion: Motion::STATIC,
        });
    }
    (lows, highs)
}

/// The tightest pair of bounds along `axis` over the motion: `(gap at rest, smallest gap)`
/// (None on a periodic axis).
pub(super) fn tightest(
    geom: &BoxGeom,
    walls: &[ValidWall],
    surfaces: &[ValidSurface],
    axis: usize,
) -> Option<(f64, f64)> {
    let (lows, highs) = bounds(geom, walls, surfaces, axis);
    let mut rest = f64::INFINITY;
    let mut moving = f64::INFINITY;
    for l in &lows {
        for h in &highs {
            rest = rest.min(h.p0 - l.p0);
            moving = moving.min(min_gap(l, h));
        }
    }
    (rest.is_finite()).then_some((rest, moving))
}

/// The fraction of the space between the bounds at rest that is left at their closest
/// approach: the product over the axes of the tightest smallest gap over the tightest gap at
/// rest ([`tightest`]; 1 when nothing moves, 0 when the bounds meet).
pub(super) fn closest_fraction(
    geom: &BoxGeom,
    walls: &[ValidWall],
    surfaces: &[ValidSurface],
) -> f64 {
    (0..3)
        .filter_map(|a| tightest(geom, walls, surfaces, a))
        .map(|(rest, moving)| {
            if rest > 0.0 && moving < rest {
                (moving / rest).max(0.0)
            } else {
                1.0
            }
        })
        .product()
}

/// Refuse a moving wall or cone face whose sweep leaves less than one largest grain diameter
/// `2 rmax` (less the start tolerance `tol` of the radius) between it and a bound it faces,
/// along every non-periodic axis. Pairs of static bounds are left to the rest-position checks.
pub(super) fn check_room(
    file: &str,
    geom: &BoxGeom,
    walls: &[ValidWall],
    surfaces: &[ValidSurface],
    rmax: f64,
    tol: f64,
) -> Result<(), SceneError> {
    let need = 2.0 * rmax * (1.0 - tol);
    for axis in 0..3 {
        let (lows, highs) = bounds(geom, walls, surfaces, axis);
        for l in &lows {
            for h in &highs {
                if !(l.moves() || h.moves()) {
                    continue;
                }
                let gap = min_gap(l, h);
                if gap >= need {
                    continue;
                }
                // name the moving bound with the larger amplitude
                let (m, other) = if h.motion.amplitude > l.motion.amplitude {
                    (h, l)
                } else {
                    (l, h)
                };
                let (lo, hi) = m.range();
                let at = |b: &Bound| {
                    let (lo, hi) = b.range();
                    if b.moves() {
                        format!("{} in [{}, {}] m", AXES[axis], num(lo), num(hi))
                    } else {
                        format!("{} = {} m", AXES[axis], num(lo))
                    }
                };
                return Err(SceneError::invalid(
                    file,
                    &m.field,
                    &m.written,
                    format!(
                        "{} sweeps {} in [{}, {}] m (amplitude {} m); at its closest approach to {} ({}) the gap is {} m, less than the largest grain diameter {} m: the motion leaves no room for the grains (lower the amplitude or gamma, or widen the box)",
                        m.what,
                        AXES[axis],
                        num(lo),
                        num(hi),
                        num(m.motion.amplitude),
                        other.what,
                        at(other),
                        num(gap),
                        num(2.0 * rmax)
                    ),
                ));
            }
        }
    }
    Ok(())
}
