//! The builders that make their packing: the pour (random insertion) and the settling stage of
//! the poured and lattice builders, with progress reports and cancellation.

use super::{default_skin, surfaces, walls, BuildOptions, BuildProgress, BuildStage};
use crate::engine::{SimConfig, Simulation};
use crate::model::neighbor::BoxGeom;
use crate::model::state::{sphere_mass, State};
use crate::model::surfaces::Shape;
use crate::scene::{Pour, Settle, ValidScene};
use crate::util::error::{RunError, SceneError};
use rand::Rng;

/// PCG stream of the pouring builder ("pour").
pub const POUR_STREAM: u128 = 0x706f_7572;

/// Maximum random insertion attempts per grain before the pour gives up.
const MAX_INSERT_ATTEMPTS: usize = 100_000;

/// Steps between two looks at the cancel flag (and two progress reports) while settling.
pub const SETTLE_CHUNK_STEPS: u64 = 2000;

/// Grains inserted between two looks at the cancel flag (and two progress reports) while
/// pouring.
pub const POUR_CHUNK_GRAINS: usize = 1000;

impl BuildOptions {
    /// Whether the caller asked to stop.
    fn cancelled(&self) -> bool {
        self.cancel
            .as_ref()
            .is_some_and(|c| c.load(std::sync::atomic::Ordering::SeqCst))
    }

    /// Report progress to the caller's callback, if any.
    fn report(&self, stage: BuildStage, done: u64, total: u64) {
        if let Some(p) = &self.progress {
            p(BuildProgress { stage, done, total });
        }
    }
}

/// The error of a build stopped by the cancel flag.
fn interrupted(scene: &ValidScene, stage: BuildStage, done: u64, total: u64) -> RunError {
    RunError::BuildInterrupted {
        file: scene.file().to_string(),
        stage: stage.describe(),
        done,
        total,
        unit: stage.unit(),
    }
}

/// Random insertion without overlap in the box above the bottom wall, filling a region tall
/// enough for `fill_fraction`, then settling with static walls and no lid.
pub(super) fn pour(scene: &ValidScene, p: &Pour, opts: &BuildOptions) -> Result<State, RunError> {
    let (st, ins) = insert(scene, p, opts)?;
    // settle: static walls, lids removed, domain stretched to hold the insertion region
    let mut geom = scene.geom();
    let ga = p.gravity_axis;
    geom.lo[ga] = geom.lo[ga].min(ins.zlo - ins.rmax);
    geom.hi[ga] = geom.hi[ga].max(ins.zhi + ins.rmax);
    settle(scene, st, p.settle, geom, ins.rmin, opts)
}

/// What [`insert`] tells [`pour`]'s settle: the insertion region along gravity and the radii's
/// range, m.
pub(super) struct Insertion {
    zlo: f64,
    zhi: f64,
    rmax: f64,
    rmin: f64,
}

/// The insertion of [`pour`] alone: every grain placed at rest without overlap in the
/// insertion region (same draws as the pour), or the error naming the grain that did not fit.
pub(super) fn insert(
    scene: &ValidScene,
    p: &Pour,
    opts: &BuildOptions,
) -> Result<(State, Insertion), RunError> {
    let g = scene.gravity();
    // the gravity axis: largest |g| component (validation: not periodic)
    let ga = p.gravity_axis;
    let down = g[ga].signum();
    let rho = scene.density();
    let mut radii: Vec<f64> = p
        .species
        .iter()
        .flat_map(|s| std::iter::repeat_n(s.radius, s.count))
        .collect();
    let mut rng = rand_pcg::Pcg64::new(p.seed as u128, POUR_STREAM);
    // Fisher-Yates with our own stream, for a documented order
    for k in (1..radii.len()).rev() {
        let j = rng.gen_range(0..=k);
        radii.swap(k, j);
    }
    // lateral extent along each non-gravity axis: between the walls on that axis (or the
    // domain), and along gravity from the floor wall up
    let (lo, hi) = scene.between_walls();
    let vol: f64 = radii.iter().map(|&r| sphere_mass(r, 1.0)).sum();
    let mut area = 1.0;
    for a in 0..3 {
        if a != ga {
            area *= hi[a] - lo[a];
        }
    }
    let shapes: Vec<Shape> = scene.surfaces().iter().map(|s| s.shape).collect();
    let (zlo, zhi) = if !shapes.is_empty() {
        // inside curved walls (validation: gravity along -z): from the box's floor up to the
        // height where the container's volume holds the grains at the fill fraction
        (
            lo[2],
            container_height(lo, hi, &shapes, vol / p.fill_fraction),
        )
    } else {
        let height = vol / (p.fill_fraction * area);
        if down < 0.0 {
            (lo[ga], lo[ga] + height)
        } else {
            (hi[ga] - height, hi[ga])
        }
    };
    let rmax = radii.iter().cloned().fold(0.0, f64::max);
    let periodic = scene.geom().periodic;
    let per = scene.geom().periods();
    let total = radii.len() as u64;
    opts.report(BuildStage::Pouring, 0, total);
    let mut st = State::default();
    for &r in &radii {
        let mut placed = false;
        for _ in 0..MAX_INSERT_ATTEMPTS {
            let mut q = [0.0; 3];
            let mut ok = true;
            for a in 0..3 {
                let (l, h) = if a == ga { (zlo, zhi) } else { (lo[a], hi[a]) };
                let (l, h) = if periodic[a] && a != ga {
                    (l, h)
                } else {
                    (l + r, h - r)
                };
                if h < l {
                    ok = false;
                    break;
                }
                q[a] = if h > l { rng.gen_range(l..h) } else { l };
            }
            if !ok {
                break;
            }
            // inside every curved wall, a radius away from it (none in a plane-only scene:
            // the same draws as before curved walls existed)
            if !shapes.iter().all(|s| s.clear_inside(q, r)) {
                continue;
            }
            let clear = (0..st.len()).all(|k| {
                let mut d2 = 0.0;
                for a in 0..3 {
                    let mut d = q[a] - st.pos[k][a];
                    if per[a] > 0.0 {
                        d -= per[a] * (d / per[a]).round();
                    }
                    d2 += d * d;
                }
                let s = r + st.radius[k];
                d2 > s * s
            });
            if clear {
                st.push(r, rho, q, [0.0; 3], [0.0; 3]);
                placed = true;
                break;
            }
        }
        if !placed {
            return Err(SceneError::invalid(
                scene.file(),
                "particles.fill_fraction",
                p.fill_fraction,
                format!(
                    "could not insert grain {} of radius {r} m without overlap after {MAX_INSERT_ATTEMPTS} attempts: lower fill_fraction",
                    st.len() + 1
                ),
            )
            .into());
        }
        if st.len() % POUR_CHUNK_GRAINS == 0 {
            opts.report(BuildStage::Pouring, st.len() as u64, total);
            if opts.cancelled() {
                return Err(interrupted(
                    scene,
                    BuildStage::Pouring,
                    st.len() as u64,
                    total,
                ));
            }
        }
    }
    opts.report(BuildStage::Pouring, total, total);
    let rmin = radii.iter().cloned().fold(f64::INFINITY, f64::min);
    Ok((
        st,
        Insertion {
            zlo,
            zhi,
            rmax,
            rmin,
        },
    ))
}

/// Slice thickness of [`container_height`], as a fraction of the insertion volume's cube
/// root (fine enough for a pour region; the region's height only sets how loose the pour is).
const HEIGHT_SLICE_FRACTION: f64 = 1e-4;

/// Height above `lo[2]` at which the container between the planes (`lo`, `hi`: the box between
/// the walls; the box continues above `hi[2]`, as the lids are removed while settling) and
/// inside every curved wall holds `volume` m^3: the cross-section `min(box area, pi r(z)^2)`
/// with `r(z)` the smallest [`Shape::section_radius`], summed slice by slice from `lo[2]`, m.
fn container_height(lo: [f64; 3], hi: [f64; 3], shapes: &[Shape], volume: f64) -> f64 {
    let area = (hi[0] - lo[0]) * (hi[1] - lo[1]);
    let dz = HEIGHT_SLICE_FRACTION * volume.cbrt();
    let mut z = lo[2];
    let mut held = 0.0;
    // a section that never opens (all zero) is refused by validation's volume check; the
    // bound keeps the loop finite anyway
    for _ in 0..100_000_000u64 {
        if held >= volume {
            break;
        }
        let mid = z + 0.5 * dz;
        let a = shapes
            .iter()
            .filter_map(|s| s.section_radius(mid))
            .map(|r| std::f64::consts::PI * r * r)
            .fold(area, f64::min);
        held += a * dz;
        z += dz;
    }
    z
}

/// Run `st` for `settle.steps` steps under the scene's gravity with every wall static and the
/// lids removed ([`walls`] with `settling`), in the box `geom`, in chunks of
/// [`SETTLE_CHUNK_STEPS`] (bit-identical to one run: the engine's steps do not depend on how
/// they are grouped), reporting progress and honouring the cancel flag after each; then bring
/// it back to step 0: positions unwrapped and wrapped again (image counts zero), forces and
/// torques dropped, contact history discarded. Used by the poured and the hexagonal builders.
pub(super) fn settle(
    scene: &ValidScene,
    st: State,
    settle: Settle,
    geom: BoxGeom,
    rmin: f64,
    opts: &BuildOptions,
) -> Result<State, RunError> {
    let steps = settle.steps;
    let mut sim = Simulation::new(
        st,
        SimConfig {
            dt: scene.dt(),
            geom,
            gravity: scene.gravity(),
            grain_grain: scene.grain_grain(),
            surfaces: surfaces(scene, true),
            walls: walls(scene, true),
            skin: scene.skin().unwrap_or(default_skin(rmin)),
            max_overlap_fraction: scene.max_overlap_fraction(),
            threads: opts.threads,
            force_friction_kernel: false,
        },
    )?;
    opts.report(BuildStage::Settling, 0, steps);
    while sim.step < steps {
        if opts.cancelled() {
            return Err(interrupted(scene, BuildStage::Settling, sim.step, steps));
        }
        sim.run(SETTLE_CHUNK_STEPS.min(steps - sim.step))?;
        opts.report(BuildStage::Settling, sim.step, steps);
    }
    let mut st = sim.state;
    // back to step 0: unwrapped positions wrapped again, history and forces dropped
    let len = geom.len();
    for k in 0..st.len() {
        let u = st.unwrapped(
            k,
            [
                if geom.periodic[0] { len[0] } else { 0.0 },
                if geom.periodic[1] { len[1] } else { 0.0 },
                if geom.periodic[2] { len[2] } else { 0.0 },
            ],
        );
        st.pos[k] = u;
        st.image[k] = [0; 3];
        for a in 0..3 {
            if geom.periodic[a] {
                let l = len[a];
                let x = &mut st.pos[k][a];
                *x -= l * ((*x - geom.lo[a]) / l).floor();
                if *x >= geom.hi[a] {
                    *x -= l;
                }
                *x = x.max(geom.lo[a]);
            }
        }
        st.force[k] = [0.0; 3];
        st.torque[k] = [0.0; 3];
    }
    Ok(st)
}
