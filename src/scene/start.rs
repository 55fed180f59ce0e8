//! The start checks of a scene's initial state: every value finite, every grain inside the box
//! and clear of the walls, no pair overlapping beyond the tolerance ([`check_start`]), and no
//! grain fast enough to cross a sizeable part of the smallest radius in one step
//! ([`check_speeds`]). Used by validation (for the explicit `list` and the lattice builders) and
//! by the builders for the states they make (CSV, pour, settled lattice).

use super::valid::{Particles, ValidScene, ValidSurface, ValidWall};
use super::{num, AXES};
use crate::model::neighbor::BoxGeom;
use crate::model::state::State;
use crate::util::error::SceneError;

/// Grains may overlap at the start by at most this fraction of the smaller radius.
pub const START_OVERLAP_TOLERANCE: f64 = 0.01;

/// A grain of a given initial state (list, CSV, the lattice's velocity draw) may move at most
/// this fraction of the smallest radius in one step: `|v| dt <= 0.05 r_min`. Two grains meeting
/// head-on at that speed close their gap by `0.1 r_min` in one step, the default
/// `run.max_overlap_fraction` at which a run stops: a faster start would overshoot the overlap
/// limit within the step of its first contact (and, on a periodic axis, could cross the box in
/// a few steps), whatever the contact law.
pub const START_STEP_FRACTION: f64 = 0.05;

/// Check the start: every radius, position, velocity and angular velocity finite, no grain
/// outside the box or behind/into a wall, no pair overlapping beyond [`start_tolerance`], and
/// the size checks of [`check_grain_size`] with the largest radius present. Errors name the
/// grains by their source (`particles.grains[k]`, the CSV data row, or the poured grain's
/// index).
pub fn check_start(scene: &ValidScene, st: &State) -> Result<(), SceneError> {
    let file = scene.file();
    let d = scene.geom();
    let tol = start_tolerance(scene);
    let label = |k: usize| scene.grain_label(k);
    let coord = |k: usize, a: usize| -> String {
        match scene.particles() {
            Particles::List(_) => format!("field `particles.grains[{k}].pos[{a}]`"),
            _ => format!("{} column `{}`", label(k), AXES[a]),
        }
    };
    for k in 0..st.len() {
        for (what, unit, v) in [
            ("position", "m", st.pos[k]),
            ("velocity", "m/s", st.vel[k]),
            ("angular velocity", "rad/s", st.omega[k]),
        ] {
            if !v.iter().all(|x| x.is_finite()) {
                return Err(SceneError::invalid(
                    file,
                    "particles",
                    format!("{} {what} {v:?} {unit}", label(k)),
                    "every position, velocity and angular velocity of the initial state must be finite",
                ));
            }
        }
    }
    let rmax = st.radius.iter().cloned().fold(0.0, f64::max);
    if !(rmax > 0.0 && rmax.is_finite()) || st.radius.iter().any(|r| !(*r > 0.0)) {
        return Err(SceneError::invalid(
            file,
            "particles",
            format!("{} grains, largest radius {rmax:?}", st.len()),
            "needs at least one grain, every radius finite and > 0 m",
        ));
    }
    check_grain_size(scene, rmax)?;
    for k in 0..st.len() {
        for a in 0..3 {
            let x = st.pos[k][a];
            let inside = if d.periodic[a] {
                x >= d.lo[a] && x < d.hi[a]
            } else {
                x >= d.lo[a] && x <= d.hi[a]
            };
            if !inside {
                return Err(SceneError::Outside {
                    file: file.into(),
                    grain: st.id[k],
                    field: coord(k, a),
                    coord: x,
                    lo: d.lo[a],
                    hi: d.hi[a],
                    why: format!(
                        "outside the domain along {}{}",
                        AXES[a],
                        if d.periodic[a] {
                            " (periodic: hi excluded)"
                        } else {
                            ""
                        }
                    ),
                });
            }
        }
        for w in scene.walls() {
            let (a, sign) = (w.axis, w.sign);
            let r = st.radius[k];
            let gap = sign * (st.pos[k][a] - w.position);
            let need = r * (1.0 - tol);
            if !(gap >= need) {
                let (lo, hi) = if sign > 0.0 {
                    (w.position + need, f64::INFINITY)
                } else {
                    (f64::NEG_INFINITY, w.position - need)
                };
                return Err(SceneError::Outside {
                    file: file.into(),
                    grain: st.id[k],
                    field: coord(k, a),
                    coord: st.pos[k][a],
                    lo,
                    hi,
                    why: format!(
                        "behind or into wall `{}` ({} at {} = {:?} m; radius {:?} m, overlap tolerance {tol} of the radius)",
                        w.name, w.normal, AXES[a], w.position, r
                    ),
                });
            }
        }
    }
    let surfaces: Vec<_> = scene
        .surfaces()
        .iter()
        .map(|s| (s, s.to_surface(false)))
        .collect();
    for k in 0..st.len() {
        let (x, r) = (st.pos[k], st.radius[k]);
        for (s, w) in &surfaces {
            // the depth of the grain in the surface at rest (step 0), m
            let depth = w.depth(x, r, 0, scene.dt());
            if !(depth <= r * tol) {
                return Err(SceneError::invalid(
                    file,
                    format!("surfaces[{}]", s.index),
                    format!("{} at {x:?} m (radius {r:?} m)", label(k)),
                    format!(
                        "the grain is behind or into surface `{}` by {depth:.4e} m; at most {tol} of its radius is allowed at the start",
                        s.name
                    ),
                ));
            }
        }
    }
    let geom = scene.geom();
    let mut nl = crate::model::neighbor::NeighborList::new(0.0, rmax, false);
    nl.rebuild(&st.pos, &geom, false);
    for (p, &[i, j]) in nl.pairs.iter().enumerate() {
        let (i, j) = (i as usize, j as usize);
        let sh = nl.shift[p];
        let del: Vec<f64> = (0..3)
            .map(|a| st.pos[i][a] - (st.pos[j][a] + sh[a]))
            .collect();
        let r = (del[0] * del[0] + del[1] * del[1] + del[2] * del[2]).sqrt();
        let ov = st.radius[i] + st.radius[j] - r;
        let rmin = st.radius[i].min(st.radius[j]);
        if ov > tol * rmin {
            return Err(SceneError::Overlap {
                file: file.into(),
                a: st.id[i],
                b: st.id[j],
                who: format!(
                    "{} at {:?} m (radius {:?} m) and {} at {:?} m (radius {:?} m)",
                    label(i),
                    st.pos[i],
                    st.radius[i],
                    label(j),
                    st.pos[j],
                    st.radius[j]
                ),
                overlap: ov,
                fraction: ov / rmin,
                tolerance: tol,
            });
        }
    }
    // the packing fits where the moving walls come closest
    let fraction = super::sweep::closest_fraction(&d, scene.walls(), scene.surfaces());
    if fraction < 1.0 {
        let solid: f64 = st
            .radius
            .iter()
            .map(|r| super::validate::sphere_volume(*r))
            .sum();
        let (lo, hi) = scene.between_walls();
        let space = super::validate::container_volume(lo, hi, scene.surfaces()) * fraction;
        if !(solid <= super::DENSEST_PACKING * space) {
            return Err(SceneError::invalid(
                file,
                "particles",
                format!("{} grains, solid volume {solid:.4e} m^3", st.len()),
                format!(
                    "the grains do not fit where the moving walls come closest: the space between them is then {space:.4e} m^3 ({fraction:.4} of it at rest) and at most {} of it can be solid (densest sphere packing); lower the amplitude or gamma",
                    super::DENSEST_PACKING
                ),
            ));
        }
    }
    Ok(())
}

/// Refuse a grain that would move more than [`START_STEP_FRACTION`] of the smallest radius in
/// one step (`|v| dt > 0.05 r_min`). The error names the source of the speed: the listed
/// grain's `vel`, the CSV file and its data row, or the lattice's `velocity_std`.
pub fn check_speeds(scene: &ValidScene, st: &State) -> Result<(), SceneError> {
    let rmin = st.radius.iter().cloned().fold(f64::INFINITY, f64::min);
    let dt = scene.dt();
    let limit = START_STEP_FRACTION * rmin;
    for k in 0..st.len() {
        let v = st.vel[k];
        // |v| without overflow for huge components
        let speed = v.iter().fold(0.0f64, |acc, x| acc.hypot(*x));
        if !(speed * dt <= limit) {
            let why = format!(
                "would move |v| dt = {} m per step (|v| = {} m/s, run.dt = {} s), more than {START_STEP_FRACTION} of the smallest radius ({} m): at most {} m/s is allowed; lower the speed or run.dt",
                num(sig4(speed * dt)),
                num(sig4(speed)),
                num(dt),
                num(rmin),
                num(sig4(limit / dt))
            );
            let file = scene.file();
            return Err(match (scene.particles(), &scene.scene().particles) {
                (Particles::Csv(path), _) => SceneError::invalid(
                    file,
                    "particles.path",
                    format!("{:?}", path.display().to_string()),
                    format!("data row {}: grain id {} {why}", k + 1, st.id[k]),
                ),
                (Particles::Lattice(_), super::ParticlesSpec::Hexagonal(h)) => SceneError::invalid(
                    file,
                    "particles.velocity_std",
                    num(h.velocity_std),
                    format!("with this draw, lattice grain {k} (id {}) {why}", st.id[k]),
                ),
                _ => SceneError::invalid(
                    file,
                    format!("particles.grains[{k}].vel"),
                    format!("{v:?}"),
                    format!("grain id {} {why}", st.id[k]),
                ),
            });
        }
    }
    Ok(())
}

/// `x` rounded to 4 significant digits (for computed values in messages).
fn sig4(x: f64) -> f64 {
    format!("{x:.3e}").parse().unwrap_or(x)
}

/// Checks that depend on the largest grain radius `rmax` (known before building except for
/// CSV sources): every periodic length holds two largest diameters, facing walls leave room
/// for one, also at the closest approach of the walls and cone faces that move
/// (`super::sweep`), and the box is not absurdly large for its grains
/// ([`super::MAX_BOX_CELLS`]).
pub fn check_grain_size(scene: &ValidScene, rmax: f64) -> Result<(), SceneError> {
    grain_size(
        scene.file(),
        &scene.geom(),
        scene.walls(),
        scene.surfaces(),
        rmax,
    )
}

/// [`check_grain_size`] on the parts of a scene being validated.
pub(super) fn grain_size(
    file: &str,
    d: &BoxGeom,
    walls: &[ValidWall],
    surfaces: &[ValidSurface],
    rmax: f64,
) -> Result<(), SceneError> {
    for a in 0..3 {
        let l = d.hi[a] - d.lo[a];
        if d.periodic[a] && !(l >= 4.0 * rmax * (1.0 - super::MULTIPLE_TOL)) {
            return Err(SceneError::invalid(
                file,
                format!("domain.hi[{a}]"),
                num(d.hi[a]),
                format!(
                    "the periodic length along {} is {} m; it must be at least two largest grain diameters ({} m)",
                    AXES[a],
                    num(l),
                    num(4.0 * rmax)
                ),
            ));
        }
    }
    let cells: f64 = (0..3)
        .map(|a| ((d.hi[a] - d.lo[a]) / (2.0 * rmax)).max(1.0))
        .product();
    if !(cells <= super::MAX_BOX_CELLS) {
        return Err(SceneError::invalid(
            file,
            "domain.hi",
            format!("{:?}", d.hi),
            format!(
                "the box spans {cells:.3e} cubes of the largest grain diameter ({} m); at most {:e} are supported (the neighbour grid would not fit in memory)",
                num(2.0 * rmax),
                super::MAX_BOX_CELLS
            ),
        ));
    }
    for wp in walls.iter().filter(|w| w.sign > 0.0) {
        for wm in walls.iter().filter(|w| w.axis == wp.axis && w.sign < 0.0) {
            let gap = wm.position - wp.position;
            // the same tolerance as a grain against one wall in `check_start`
            let tol = 1.0 - START_OVERLAP_TOLERANCE;
            if !(gap >= 2.0 * rmax * tol) {
                return Err(SceneError::invalid(
                    file,
                    format!("walls[{}].position", wm.index),
                    num(wm.position),
                    format!(
                        "wall `{}` ({}) and wall `{}` (walls[{}], {} at {} m) leave a gap of {} m; it must be at least the largest grain diameter ({} m)",
                        wm.name,
                        wm.normal,
                        wp.name,
                        wp.index,
                        wp.normal,
                        num(wp.position),
                        num(gap),
                        num(2.0 * rmax)
                    ),
                ));
            }
        }
    }
    // the walls that move leave room for a grain at their closest approach
    super::sweep::check_room(file, d, walls, surfaces, rmax, START_OVERLAP_TOLERANCE)?;
    Ok(())
}

/// Overlap tolerated at the start, as a fraction of the smaller radius: grains given by the user
/// (list, CSV, an unsettled lattice) may overlap by [`START_OVERLAP_TOLERANCE`]; a poured or
/// settled packing carries its own weight in its overlaps, so the run's `max_overlap_fraction`
/// applies to it.
pub fn start_tolerance(scene: &ValidScene) -> f64 {
    match scene.particles() {
        Particles::Poured(_) => scene.max_overlap_fraction(),
        Particles::Lattice(l) if l.settle.time > 0.0 => scene.max_overlap_fraction(),
        _ => START_OVERLAP_TOLERANCE,
    }
}
