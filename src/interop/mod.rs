//! Other codes: LAMMPS and LIGGGHTS decks written from a scene, and the cross-check that runs
//! LAMMPS from the same state as our engine.

pub mod crosscheck;
pub mod crosscheck_report;
pub mod ids;
pub mod lammps;
pub mod liggghts;
