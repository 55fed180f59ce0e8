//! The DEM claims of the paper: the runs they need ([`run`]), the harness that sweeps and
//! reports them ([`harness`]), the shared decision cores ([`rules`]) and one module per claim.
//!
//! * [`run`]: one sweep member ([`run::DemRun`]), what it measures ([`run::Probes`]) and
//!   leaves behind ([`run::RunResult`]), and how runs combine ([`run::Point`]).
//! * [`harness`]: the configuration, the sweep driver (generic over
//!   [`crate::study::sweep::Member`]) and the summary writer shared by the DEM claim binaries.
//! * [`rules`]: significance, Wilson intervals, persistence, co-variation and intact gating.
//! * [`ordered`] decides `claim_symmetry` and `claim_mirror`, [`fluid`] `claim_fluidization`;
//!   their decision rules are plain functions of points, tested on synthetic inputs.
//!   [`sliding`] decides `claim_sliding` on its own runs (the plate recorded densely), with
//!   rules on per-run results; [`layouts`] is the layout exploration (`explore_layouts`).

pub mod contacts;
pub mod cubic;
pub mod cylinder;
pub mod fluid;
pub mod harness;
pub mod layouts;
pub mod mirror_pairs;
pub mod ordered;
pub mod robustness;
pub mod rotations;
pub mod rules;
pub mod run;
pub mod scaling;
pub mod sliding;
