//! Sweeps and the claims: everything that turns runs into the paper's answers.
//!
//! - [`sweep`]: parallel, resumable, shardable sweeps of independent runs.
//! - [`claims`]: the DEM claims (harness, decision rules, figures).
//! - [`impact`]: measured binary impacts (restitution, contact time).
//! - [`accuracy`]: `accuracy_cost`, the cost of the paper's time step and softened moduli.
//! - [`mod@bench`]: the engine benchmarks (`bench_engine`, `bench_vs_lammps`).
//! - [`packings`]: drawings of the ordered packings.
//! - [`report`]: the generated `report/README.md`.
//! - [`robustness`]: `claim_robustness`, the claims' key checks re-decided under the choices the
//!   paper does not fix: a study over the claims, so it sits beside them and imports them.
//! - [`tool`]: the commands of the general `drift` tool (check, run, resume, decks).
//! - [`error`]: the layer's error type.

pub mod accuracy;
pub mod bench;
pub mod claims;
pub mod error;
pub mod impact;
pub mod packings;
pub mod regimes;
pub mod report;
pub mod robustness;
pub mod sweep;
pub mod tool;
pub mod verdicts_v2;
