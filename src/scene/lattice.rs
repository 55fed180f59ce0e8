//! The `hexagonal` particles table resolved into the lattice of [`crate::model::lattice`]: the
//! placed lattice, its vacancies and the initial-velocity draw.

use super::{parse_normal, ParticlesSpec, Scene};
use crate::model::lattice::{gaussian_velocities, mirrored_x, Lattice, Layout, Site};
use crate::model::state::State;

/// What a scene's `hexagonal` particles table asks for, resolved: the placed lattice and its
/// vacancies (after `reflect_z`, before `mirror_x`, which mirrors the built state).
#[derive(Debug, Clone, PartialEq)]
pub struct LatticeSpec {
    pub lattice: Lattice,
    pub vacancies: Vec<Site>,
    pub mirror_x: bool,
    pub velocity_std: f64,
    pub velocity_seed: u64,
}

impl LatticeSpec {
    /// Resolve a validated scene's `hexagonal` particles: the cell starts at `domain.lo[0]`, the
    /// floor is the highest `+z` wall (or `domain.lo[2]`), the plane is the middle of the space
    /// between the y walls. `None` for another builder.
    pub fn from_scene(scene: &Scene) -> Option<LatticeSpec> {
        let ParticlesSpec::Hexagonal {
            radius,
            rows,
            columns,
            layout,
            vacancies,
            mirror_x,
            reflect_z,
            velocity_std,
            velocity_seed,
            ..
        } = &scene.particles
        else {
            return None;
        };
        let (mut lo, mut hi) = (scene.domain.lo, scene.domain.hi);
        for w in &scene.walls {
            if let Some((a, sign)) = parse_normal(&w.normal) {
                if sign > 0.0 {
                    lo[a] = lo[a].max(w.position);
                } else {
                    hi[a] = hi[a].min(w.position);
                }
            }
        }
        let lattice = Lattice::hexagonal(*radius, *rows, *columns).placed(
            scene.domain.lo[0],
            0.5 * (lo[1] + hi[1]),
            lo[2],
        );
        let mut v: Vec<Site> = match (layout, vacancies) {
            (Some(name), _) => Layout::from_name(name)
                .map(Layout::vacancies)
                .unwrap_or_default(),
            (None, Some(v)) => v.iter().map(|&[row, col]| Site { row, col }).collect(),
            (None, None) => Vec::new(),
        };
        if *reflect_z {
            v = lattice.reflect_sites_z(&v);
        }
        v.sort();
        Some(LatticeSpec {
            lattice,
            vacancies: v,
            mirror_x: *mirror_x,
            velocity_std: *velocity_std,
            velocity_seed: velocity_seed.unwrap_or(scene.run.seed),
        })
    }

    /// The state before settling: grains in site order, Gaussian velocities, mirrored if asked
    /// (so `mirror_x = true` gives the exact mirror image of the same packing and velocities).
    pub fn state(&self, density: f64) -> State {
        let mut st = self.lattice.state(&self.vacancies, density);
        gaussian_velocities(&mut st, self.velocity_std, self.velocity_seed);
        if self.mirror_x {
            st = mirrored_x(&st, self.lattice.x_lo, self.lattice.period_x());
            // a fresh packing: the grain mirrored from x_lo onto x_lo + L is wrapped to x_lo
            st.image.iter_mut().for_each(|im| *im = [0; 3]);
        }
        st
    }
}
