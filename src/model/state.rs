//! Particle state as struct-of-arrays, SI units.

use serde::{Deserialize, Serialize};

/// Moment of inertia factor of a solid sphere, `I = 0.4 m R^2` (LAMMPS `fix nve/sphere`).
pub const INERTIA_FACTOR: f64 = 0.4;

/// All grains. Index `k` is the grain's position in every array; `id[k]` is its stable id
/// (1-based, as in LAMMPS data files). Positions along periodic axes are kept inside the box
/// and `image` counts the periods crossed, so the unwrapped position is `pos + image * L`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct State {
    /// Stable ids, 1-based.
    pub id: Vec<u32>,
    /// Radii, m.
    pub radius: Vec<f64>,
    /// Masses, kg.
    pub mass: Vec<f64>,
    /// Positions (wrapped into the box along periodic axes), m.
    pub pos: Vec<[f64; 3]>,
    /// Velocities, m/s.
    pub vel: Vec<[f64; 3]>,
    /// Angular velocities, rad/s.
    pub omega: Vec<[f64; 3]>,
    /// Forces of the last evaluation, N.
    pub force: Vec<[f64; 3]>,
    /// Torques of the last evaluation, N m.
    pub torque: Vec<[f64; 3]>,
    /// Periods crossed along each axis.
    pub image: Vec<[i32; 3]>,
}

impl State {
    /// Number of grains.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// True when there is no grain.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Append a grain of the given radius and density at rest; returns its index.
    pub fn push(
        &mut self,
        radius: f64,
        density: f64,
        pos: [f64; 3],
        vel: [f64; 3],
        omega: [f64; 3],
    ) -> usize {
        let k = self.len();
        self.id.push(k as u32 + 1);
        self.radius.push(radius);
        self.mass.push(sphere_mass(radius, density));
        self.pos.push(pos);
        self.vel.push(vel);
        self.omega.push(omega);
        self.force.push([0.0; 3]);
        self.torque.push([0.0; 3]);
        self.image.push([0; 3]);
        k
    }

    /// Total mass, kg.
    pub fn total_mass(&self) -> f64 {
        self.mass.iter().sum()
    }

    /// Unwrapped position of grain `k` for box lengths `len` (0 on non-periodic axes).
    #[inline]
    pub fn unwrapped(&self, k: usize, len: [f64; 3]) -> [f64; 3] {
        let p = self.pos[k];
        let im = self.image[k];
        [
            p[0] + im[0] as f64 * len[0],
            p[1] + im[1] as f64 * len[1],
            p[2] + im[2] as f64 * len[2],
        ]
    }

    /// Hash of the bit patterns of every grain's id, position, velocity, angular velocity and
    /// image counts, in index order (blake3, hex).
    pub fn digest(&self) -> String {
        let mut h = blake3::Hasher::new();
        for k in 0..self.len() {
            h.update(&self.id[k].to_le_bytes());
            for a in 0..3 {
                h.update(&self.pos[k][a].to_bits().to_le_bytes());
                h.update(&self.vel[k][a].to_bits().to_le_bytes());
                h.update(&self.omega[k][a].to_bits().to_le_bytes());
                h.update(&self.image[k][a].to_le_bytes());
            }
        }
        h.finalize().to_hex().to_string()
    }
}

/// Mass of a solid sphere, `m = 4/3 pi R^3 rho`, kg, evaluated in the operation order of LAMMPS
/// `atom_style sphere` data files (`4 pi / 3 * r * r * r * density`) so both codes hold the same
/// bits.
pub fn sphere_mass(radius: f64, density: f64) -> f64 {
    4.0 * std::f64::consts::PI / 3.0 * radius * radius * radius * density
}
