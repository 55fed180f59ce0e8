//! Observables. Each is computed only on the steps it is sampled, from the state it needs; an
//! observable nobody asked for costs nothing.

use crate::engine::Simulation;
use std::fmt::Write as _;

/// Column documentation: name, unit, meaning.
pub const COLUMN_DOCS: &[(&str, &str, &str)] = &[
    ("step", "1", "time step index since t = 0"),
    ("t", "s", "simulated time step * dt"),
    (
        "x_cm",
        "m",
        "centre of mass x, unwrapped across periodic boundaries",
    ),
    ("y_cm", "m", "centre of mass y, unwrapped"),
    ("z_cm", "m", "centre of mass z, unwrapped"),
    (
        "vx_cm",
        "m/s",
        "centre-of-mass velocity x (sum m v / sum m)",
    ),
    ("vy_cm", "m/s", "centre-of-mass velocity y"),
    ("vz_cm", "m/s", "centre-of-mass velocity z"),
    (
        "kinetic_energy",
        "J",
        "translational kinetic energy sum m v^2 / 2",
    ),
    (
        "rotational_energy",
        "J",
        "rotational kinetic energy sum 0.4 m R^2 w^2 / 2",
    ),
    (
        "max_overlap",
        "1",
        "largest overlap over the smaller radius, grain-grain and grain-wall",
    ),
    (
        "coordination",
        "1",
        "Z = N^-1 sum_ij Theta(R_i + R_j + delta - r_ij), delta = 0.1 R_min (paper Fig. 3)",
    ),
    (
        "plate_normal_force",
        "N",
        "total normal force of the bottom plate on the grains, along its normal",
    ),
    (
        "plate_tangential_force_x",
        "N",
        "total x tangential force of the bottom plate on the grains",
    ),
    (
        "bottom_vx",
        "m/s",
        "sum of v_x over the grains touching the bottom plate",
    ),
];

/// The coordination number's neighbour margin as a fraction of the smallest radius: the
/// paper's `0 < delta << R_i + R_j` (Fig. 3 caption) is not given a value; our assumption.
pub const COORDINATION_DELTA_FRACTION: f64 = 0.1;

/// Coordination number `Z = N^-1 sum_{i != j} Theta(R_i + R_j + delta - |r_ij|)` (paper, Fig. 3),
/// counted exactly with a fresh cell list of skin `delta` (m) at the current positions.
pub fn coordination(sim: &Simulation, delta: f64) -> f64 {
    let s = &sim.state;
    if s.is_empty() {
        return 0.0;
    }
    let rmax = s.radius.iter().cloned().fold(0.0, f64::max);
    let mut nl = crate::model::neighbor::NeighborList::new(delta, rmax, false);
    nl.radius = s.radius.clone();
    let mut pos = s.pos.clone();
    let g = sim.geom;
    let l = g.len();
    for x in pos.iter_mut() {
        for a in 0..3 {
            if g.periodic[a] {
                x[a] -= l[a] * ((x[a] - g.lo[a]) / l[a]).floor();
            }
        }
    }
    nl.rebuild(&pos, &g, false);
    let mut n = 0usize;
    for (&[i, j], sh) in nl.pairs.iter().zip(&nl.shift) {
        let (i, j) = (i as usize, j as usize);
        let mut d2 = 0.0;
        for a in 0..3 {
            let d = pos[i][a] - (pos[j][a] + sh[a]);
            d2 += d * d;
        }
        let c = s.radius[i] + s.radius[j] + delta;
        if d2 < c * c {
            n += 1;
        }
    }
    2.0 * n as f64 / s.len() as f64
}

/// Index of the bottom plate: the first wall whose normal points against gravity.
pub fn bottom_wall(sim: &Simulation) -> Option<usize> {
    let g = sim.gravity;
    sim.walls.iter().position(|w| w.sign * g[w.axis] < 0.0)
}

/// Sum of `v_x` over the grains touching wall `w` at the current step.
pub fn touching_vx(sim: &Simulation, w: usize) -> f64 {
    let s = &sim.state;
    let wall = &sim.walls[w];
    let (pw, _) = wall.position(sim.step, sim.dt);
    (0..s.len())
        .filter(|&k| {
            let d = s.pos[k][wall.axis] - pw;
            d * d <= s.radius[k] * s.radius[k]
        })
        .map(|k| s.vel[k][0])
        .sum()
}

/// Centre of mass position (unwrapped) and velocity.
pub fn centre_of_mass(sim: &Simulation) -> ([f64; 3], [f64; 3]) {
    let s = &sim.state;
    let per = sim.geom.periods();
    let mut x = [0.0; 3];
    let mut v = [0.0; 3];
    let mut m = 0.0;
    for k in 0..s.len() {
        let u = s.unwrapped(k, per);
        for a in 0..3 {
            x[a] += s.mass[k] * u[a];
            v[a] += s.mass[k] * s.vel[k][a];
        }
        m += s.mass[k];
    }
    for a in 0..3 {
        x[a] /= m;
        v[a] /= m;
    }
    (x, v)
}

/// Translational kinetic energy, J.
pub fn kinetic_energy(sim: &Simulation) -> f64 {
    let s = &sim.state;
    (0..s.len())
        .map(|k| {
            let v = s.vel[k];
            0.5 * s.mass[k] * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        })
        .sum()
}

/// Rotational kinetic energy, J.
pub fn rotational_energy(sim: &Simulation) -> f64 {
    let s = &sim.state;
    (0..s.len())
        .map(|k| {
            let w = s.omega[k];
            let i = crate::model::state::INERTIA_FACTOR * s.mass[k] * s.radius[k] * s.radius[k];
            0.5 * i * (w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
        })
        .sum()
}

/// Every touching listed pair as `(i, j, overlap)`, overlap in m.
fn pair_overlaps(sim: &Simulation) -> impl Iterator<Item = (usize, usize, f64)> + '_ {
    let s = &sim.state;
    sim.nl
        .pairs
        .iter()
        .zip(&sim.nl.shift)
        .filter_map(move |(&[i, j], sh)| {
            let (i, j) = (i as usize, j as usize);
            let mut d2 = 0.0;
            for a in 0..3 {
                let d = s.pos[i][a] - (s.pos[j][a] + sh[a]);
                d2 += d * d;
            }
            let ov = s.radius[i] + s.radius[j] - d2.sqrt();
            (ov > 0.0).then_some((i, j, ov))
        })
}

/// Largest overlap over the smaller radius, from the neighbour list and the walls' positions
/// (for a wall, the depth `R - n . (x - p)`, so a grain behind a wall counts fully).
pub fn max_overlap(sim: &Simulation) -> f64 {
    let s = &sim.state;
    let mut m = pair_overlaps(sim)
        .map(|(i, j, ov)| ov / s.radius[i].min(s.radius[j]))
        .fold(0.0f64, f64::max);
    for w in &sim.walls {
        let (pw, _) = w.position(sim.step, sim.dt);
        for k in 0..s.len() {
            let ov = s.radius[k] - w.sign * (s.pos[k][w.axis] - pw);
            if ov > 0.0 {
                m = m.max(ov / s.radius[k]);
            }
        }
    }
    m
}

/// Potential energy of the elastic normal springs, `2/5 kn sqrt(R_eff) delta^{5/2}` summed over
/// contacts (grain-grain and grain-wall), J.
pub fn normal_elastic_energy(sim: &Simulation) -> f64 {
    let s = &sim.state;
    let kn = sim.grain_grain.kn;
    let mut e: f64 = pair_overlaps(sim)
        .map(|(i, j, ov)| {
            let (ri, rj) = (s.radius[i], s.radius[j]);
            0.4 * kn * (ri * rj / (ri + rj)).sqrt() * ov.powf(2.5)
        })
        .sum();
    for w in &sim.walls {
        let (pw, _) = w.position(sim.step, sim.dt);
        for k in 0..s.len() {
            let ov = s.radius[k] - (s.pos[k][w.axis] - pw).abs();
            if ov > 0.0 {
                e += 0.4 * w.coeffs.kn * s.radius[k].sqrt() * ov.powf(2.5);
            }
        }
    }
    e
}

/// The time-series probe: the scene's chosen columns.
pub struct TimeSeries {
    columns: Vec<String>,
}

impl TimeSeries {
    pub fn new(columns: &[String]) -> Self {
        TimeSeries {
            columns: columns.to_vec(),
        }
    }

    /// `#` lines documenting each column, then the CSV header.
    pub fn header(&self) -> String {
        let mut h = String::from("# granular-drift time series\n");
        let mut names = vec!["step".to_string(), "t".to_string()];
        names.extend(self.columns.iter().cloned());
        for n in &names {
            if let Some((_, unit, doc)) = COLUMN_DOCS.iter().find(|c| c.0 == n) {
                let _ = writeln!(h, "# {n} [{unit}]: {doc}");
            }
        }
        h.push_str(&names.join(","));
        h.push('\n');
        h
    }

    /// Whether a column needs the wall forces recorded during the sampled step's force
    /// evaluation (the runner then sets `Simulation::record` for that step only).
    pub fn needs_record(&self) -> bool {
        self.columns.iter().any(|c| c.starts_with("plate_"))
    }

    /// One CSV row for the current state.
    pub fn row(&mut self, sim: &Simulation) -> String {
        let need_cm = self.columns.iter().any(|c| c.ends_with("_cm"));
        let (x, v) = if need_cm {
            centre_of_mass(sim)
        } else {
            ([0.0; 3], [0.0; 3])
        };
        let mut line = format!("{},{:e}", sim.step, sim.time());
        for c in &self.columns {
            let val = match c.as_str() {
                "x_cm" => x[0],
                "y_cm" => x[1],
                "z_cm" => x[2],
                "vx_cm" => v[0],
                "vy_cm" => v[1],
                "vz_cm" => v[2],
                "kinetic_energy" => kinetic_energy(sim),
                "rotational_energy" => rotational_energy(sim),
                "max_overlap" => max_overlap(sim),
                "coordination" => {
                    let rmin = sim
                        .state
                        .radius
                        .iter()
                        .cloned()
                        .fold(f64::INFINITY, f64::min);
                    coordination(sim, COORDINATION_DELTA_FRACTION * rmin)
                }
                "plate_normal_force" => bottom_wall(sim).map_or(f64::NAN, |b| {
                    let w = &sim.walls[b];
                    w.sign * sim.wall_forces[b].normal[w.axis]
                }),
                "plate_tangential_force_x" => {
                    bottom_wall(sim).map_or(f64::NAN, |b| sim.wall_forces[b].tangential[0])
                }
                "bottom_vx" => bottom_wall(sim).map_or(f64::NAN, |b| touching_vx(sim, b)),
                _ => f64::NAN,
            };
            let _ = write!(line, ",{val:e}");
        }
        line.push('\n');
        line
    }
}
