//! The scene's time series (`output.observables`): one CSV row per sampled step with the
//! columns of [`crate::scene::columns::Column`], each computed from the state at that step and
//! asking the engine only for what it needs ([`TimeSeries::needs`]).

use super::quantities::{
    bottom_wall, centre_of_mass, coordination, kinetic_energy, max_overlap, rotational_energy,
    touching_vx, COORDINATION_DELTA_FRACTION,
};
use crate::engine::{Needs, Simulation};
use crate::scene::columns::Column;
use std::fmt::Write as _;

/// Documentation of the two leading columns: name, unit, meaning.
pub const LEADING_COLUMNS: [(&str, &str, &str); 2] = [
    ("step", "1", "time step index since t = 0"),
    ("t", "s", "simulated time step * dt"),
];

/// What a column asks the engine for on the sampled step: the plate's forces come out of the
/// force evaluation of that step; everything else is computed from the state afterwards.
pub fn column_needs(c: Column) -> Needs {
    match c {
        Column::PlateNormalForce | Column::PlateTangentialForceX => Needs::WALL_FORCES,
        _ => Needs::NONE,
    }
}

/// The time-series probe: the scene's chosen columns.
pub struct TimeSeries {
    /// The names as given and their columns (`None` for a name that is not a column, which a
    /// validated scene never has: it is written as NaN).
    columns: Vec<(String, Option<Column>)>,
}

impl TimeSeries {
    /// The probe for the names of `output.observables`.
    pub fn new(columns: &[String]) -> Self {
        TimeSeries {
            columns: columns
                .iter()
                .map(|n| (n.clone(), Column::from_name(n)))
                .collect(),
        }
    }

    /// `#` lines documenting each column, then the CSV header.
    pub fn header(&self) -> String {
        let mut h = String::from("# granular-drift time series\n");
        for (n, unit, doc) in LEADING_COLUMNS {
            let _ = writeln!(h, "# {n} [{unit}]: {doc}");
        }
        for (_, c) in &self.columns {
            if let Some(c) = c {
                let (n, unit, doc) = c.doc();
                let _ = writeln!(h, "# {n} [{unit}]: {doc}");
            }
        }
        let mut names: Vec<&str> = LEADING_COLUMNS.iter().map(|c| c.0).collect();
        names.extend(self.columns.iter().map(|(n, _)| n.as_str()));
        h.push_str(&names.join(","));
        h.push('\n');
        h
    }

    /// The engine data the columns need on the sampled step (the runner sets them for that
    /// step only).
    pub fn needs(&self) -> Needs {
        self.columns
            .iter()
            .filter_map(|(_, c)| *c)
            .fold(Needs::NONE, |n, c| n | column_needs(c))
    }

    /// One CSV row for the current state.
    pub fn row(&mut self, sim: &Simulation) -> String {
        let need_cm = self.columns.iter().any(|(_, c)| {
            matches!(
                c,
                Some(
                    Column::XCm
                        | Column::YCm
                        | Column::ZCm
                        | Column::VxCm
                        | Column::VyCm
                        | Column::VzCm
                )
            )
        });
        let (x, v) = if need_cm {
            centre_of_mass(sim)
        } else {
            ([0.0; 3], [0.0; 3])
        };
        let mut line = format!("{},{:e}", sim.step, sim.time());
        for (_, c) in &self.columns {
            let val = match c {
                Some(Column::XCm) => x[0],
                Some(Column::YCm) => x[1],
                Some(Column::ZCm) => x[2],
                Some(Column::VxCm) => v[0],
                Some(Column::VyCm) => v[1],
                Some(Column::VzCm) => v[2],
                Some(Column::KineticEnergy) => kinetic_energy(sim),
                Some(Column::RotationalEnergy) => rotational_energy(sim),
                Some(Column::MaxOverlap) => max_overlap(sim),
                Some(Column::Coordination) => {
                    let rmin = sim
                        .state
                        .radius
                        .iter()
                        .cloned()
                        .fold(f64::INFINITY, f64::min);
                    coordination(sim, COORDINATION_DELTA_FRACTION * rmin)
                }
                Some(Column::PlateNormalForce) => bottom_wall(sim).map_or(f64::NAN, |b| {
                    let w = &sim.walls[b];
                    w.sign * sim.wall_forces()[b].normal[w.axis]
                }),
                Some(Column::PlateTangentialForceX) => {
                    bottom_wall(sim).map_or(f64::NAN, |b| sim.wall_forces()[b].tangential[0])
                }
                Some(Column::BottomVx) => {
                    bottom_wall(sim).map_or(f64::NAN, |b| touching_vx(sim, b))
                }
                None => f64::NAN,
            };
            let _ = write!(line, ",{val:e}");
        }
        line.push('\n');
        line
    }
}
