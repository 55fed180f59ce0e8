//! granular-drift: reproduction of Plati & Puglisi, *Collective drifts in vibrated granular
//! packings: the interplay of friction and structure*.

// Index loops over the three axes read like the formulas they implement.
#![allow(clippy::needless_range_loop, clippy::too_many_arguments)]
// `!(x > 0.0)` is the NaN-rejecting form of a range check, used on purpose.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod analysis;
pub mod build;
pub mod claims;
pub mod contact;
pub mod crosscheck;
pub mod engine;
pub mod error;
pub mod experiment;
pub mod lammps;
pub mod liggghts;
pub mod neighbor;
pub mod packing;
pub mod plot;
pub mod probe;
pub mod ratchet;
pub mod run;
pub mod scene;
pub mod state;
pub mod sweep;
pub mod util;
pub mod walls;
