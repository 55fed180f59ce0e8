//! The runs every DEM claim is made of: what one run is and measures, what it leaves behind,
//! and how runs combine into the points the verdicts rest on.
//!
//! * [`DemRun`] ([`member`]) is one sweep member: a scene with its vibration `Gamma` and seed
//!   overridden, run for a transient and then a measured window of whole blocks, under a stable
//!   key ([`member_key`]; every version constant a key carries is in [`FORMATS`]).
//! * [`Probes`] ([`probes`]) say what a run measures besides the centre-of-mass drift, which is
//!   always measured; [`ProbeSet`] starts and finishes the observers they ask for.
//! * [`RunResult`] ([`result`]) is what a run leaves behind (small JSON in the sweep
//!   directory), with builders of synthetic results for tests.
//! * [`RunRecord`] ([`record`]) is the compact record of a run a claim commits
//!   (`runs_v2.jsonl`, `report/RULES_V2.md` section 8).
//! * [`Point`] ([`point`]) combines the runs of one layout/packing family at one `Gamma`.
//!
//! Drift estimator: `<V_x^CM> = (X_cm(t_end) - X_cm(t_0)) / (t_end - t_0)` over the measured
//! window, with `X_cm` unwrapped across the periodic boundary (exactly the time average of
//! `V_x^CM`, not a sampled one). Its standard error comes from block averaging: the window is
//! cut into blocks of [`Timing::block`] seconds, each block's displacement over its length is
//! one block velocity, and `se = std(block velocities) / sqrt(n_blocks)`.

pub mod member;
pub mod point;
pub mod probes;
pub mod record;
pub mod result;

pub use member::{
    member_key, member_scene, set_gamma, set_seed, steps, structure_spec, thread_cpu_seconds,
    DemRun, Format, Timing, Windows, FORMATS, MIRRORED_STRUCTURE_FORMAT, PLATE_FORMAT,
    RESULT_FORMAT, SAMPLE_SECONDS, SLIDING_COUNT_FORMAT, SLIDING_RESULT_FORMAT, STRUCTURE_FORMAT,
};
pub use point::{
    blocking_by_gamma, blocking_ratio, find, intact_estimate, intact_point, intact_points, points,
    Point,
};
pub use probes::{ProbeSet, Probes, PLATE_GAMMA, ROTATION_TRACE_SECONDS};
pub use record::{RunRecord, RECORDS_FILE};
pub use result::{gammas_pm, GrainStats, PlateStats, RunResult, StructureSummary, Trace};
