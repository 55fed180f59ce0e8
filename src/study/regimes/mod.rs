//! `explore_regimes` (issue 28): where, in `Gamma`, the stated model has its regimes (ordered
//! structure intact, random packings drifting, random packings fluid), and how the choices the
//! paper leaves open move them.
//!
//! * [`rules`]: the per-run criteria, the votes of a point and the boundary rule
//!   (`Gamma_s`, `Gamma_f`, `Gamma_d` with intervals from the grid and the seeds), written
//!   before any run of the screen;
//! * [`map`]: one variant's map (points, regime labels, boundaries, validity) from the runs'
//!   compact records;
//! * [`variants`]: the screen's list, fixed before any run, with each entry's reason;
//! * [`restitution`]: the grain-grain restitution of a `gamma_n`, measured with the impact
//!   ladder, and the rule that picks `gamma_n` for a target restitution;
//! * [`null`]: the whole-window null model of the ordered claims' sign changes (Fig. 2c-d);
//! * [`run`]: the plan, the members (through the claims' probe set) and their compact results;
//! * [`screen`]: the driver (plan after the overrides, sweep, maps, cost, report);
//! * [`figures`]: the phase diagram and the boundary-shift figure;
//! * [`report`]: `report/explore_regimes/` (summary, CSVs, figures, README).

pub mod figures;
pub mod map;
pub mod null;
pub mod report;
pub mod restitution;
pub mod rules;
pub mod run;
pub mod screen;
pub mod variants;
