//! The start checks of a scene's initial state: every grain inside the box and clear of the
//! walls, no pair overlapping beyond the tolerance. Used by validation (for the explicit
//! `list` and the lattice builders) and by the builders after they made the state.

use super::{parse_normal, ParticlesSpec, Scene, AXES};
use crate::model::neighbor::BoxGeom;
use crate::model::state::State;
use crate::util::error::SceneError;

/// Grains may overlap at the start by at most this fraction of the smaller radius.
pub const START_OVERLAP_TOLERANCE: f64 = 0.01;

/// Box geometry of the scene.
pub fn geometry(scene: &Scene) -> BoxGeom {
    BoxGeom {
        lo: scene.domain.lo,
        hi: scene.domain.hi,
        periodic: scene.domain.periodic,
    }
}

/// Check the start: no grain outside the box or behind/into a wall, no pair overlapping beyond
/// [`START_OVERLAP_TOLERANCE`], and the sizes checks of [`Scene::check_grain_size`] with the
/// largest radius present. Errors name the grains by their source (`particles.grains[k]`, the CSV
/// data row, or the poured grain's index).
pub fn check_start(scene: &Scene, st: &State, file: &str) -> Result<(), SceneError> {
    let d = &scene.domain;
    let tol = start_tolerance(scene);
    let label = |k: usize| -> String {
        match &scene.particles {
            ParticlesSpec::List { .. } => format!("`particles.grains[{k}]`"),
            ParticlesSpec::Csv { path } => format!("`{}` data row {}", path.display(), k + 1),
            ParticlesSpec::Poured { .. } => format!("poured grain {k}"),
            ParticlesSpec::Hexagonal { .. } => format!("lattice grain {k}"),
        }
    };
    let coord = |k: usize, a: usize| -> String {
        match &scene.particles {
            ParticlesSpec::List { .. } => format!("field `particles.grains[{k}].pos[{a}]`"),
            _ => format!("{} column `{}`", label(k), AXES[a]),
        }
    };
    let rmax = st.radius.iter().cloned().fold(0.0, f64::max);
    if !(rmax > 0.0 && rmax.is_finite()) {
        return Err(SceneError::invalid(
            file,
            "particles",
            format!("{} grains, largest radius {rmax:?}", st.len()),
            "needs at least one grain, every radius finite and > 0 m",
        ));
    }
    scene.check_grain_size(rmax, file)?;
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
        for w in &scene.walls {
            let Some((a, sign)) = parse_normal(&w.normal) else {
                return Err(SceneError::invalid(
                    file,
                    format!("wall `{}` normal", w.name),
                    format!("{:?}", w.normal),
                    "must be one of \"+x\", \"-x\", \"+y\", \"-y\", \"+z\", \"-z\"",
                ));
            };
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
    let geom = geometry(scene);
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
    Ok(())
}

/// Overlap tolerated at the start, as a fraction of the smaller radius: grains given by the user
/// (list, CSV) may overlap by [`START_OVERLAP_TOLERANCE`]; a poured packing carries its own
/// weight in its overlaps, so the run's `max_overlap_fraction` applies to it.
pub fn start_tolerance(scene: &Scene) -> f64 {
    match scene.particles {
        ParticlesSpec::Poured { .. } => scene.run.max_overlap_fraction,
        ParticlesSpec::Hexagonal { settle_time, .. } if settle_time > 0.0 => {
            scene.run.max_overlap_fraction
        }
        _ => START_OVERLAP_TOLERANCE,
    }
}
