//! The `hexagonal` particles table resolved into the lattice of [`crate::model::lattice`]: the
//! placed lattice, its vacancies and the initial-velocity draw.

use crate::model::lattice::{gaussian_velocities, mirrored_x, Lattice, Site};
use crate::model::state::State;

/// What a scene's `hexagonal` particles table asks for, resolved: the placed lattice and its
/// vacancies (after `reflect_z`, before `mirror_x`, which mirrors the built state).
#[derive(Debug, Clone, PartialEq)]
pub struct LatticeSpec {
    /// The placed lattice.
    pub lattice: Lattice,
    /// Vacant sites, sorted (after `reflect_z`).
    pub vacancies: Vec<Site>,
    /// Build the mirror image `x -> -x` of the state.
    pub mirror_x: bool,
    /// Standard deviation of the initial `vx` and `vz`, m/s.
    pub velocity_std: f64,
    /// Seed of the velocity draw.
    pub velocity_seed: u64,
}

impl LatticeSpec {
    /// The lattice `lattice` (already placed: cell edge, plane, floor) with `vacancies` as
    /// written in the scene, reflected through the mid-plane when `reflect_z`.
    pub fn new(
        lattice: Lattice,
        vacancies: Vec<Site>,
        reflect_z: bool,
        mirror_x: bool,
        velocity_std: f64,
        velocity_seed: u64,
    ) -> LatticeSpec {
        let mut v = vacancies;
        if reflect_z {
            v = lattice.reflect_sites_z(&v);
        }
        v.sort();
        LatticeSpec {
            lattice,
            vacancies: v,
            mirror_x,
            velocity_std,
            velocity_seed,
        }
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
