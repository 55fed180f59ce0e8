//! `claim_cylinder` (paper Fig. 1i, Fig. 3d, the supplement's cylinder panels): in the 3D
//! cylindrical cell with a conical base (2600 grains, f = 200 Hz; the cell's dimensions are
//! assumptions, `report/cylinder/ASSUMPTIONS.md`) the collective motion is a rotation about the
//! axis, `Omega_c(t) = N^-1 sum_i |r_i|^-2 (r_i x v_i)_z` ([`crate::observe::swirl`]), which
//! changes together with `Z(t)` (Fig. 3d), and single grains rotate persistently about z
//! (`theta_z`, the supplement's cylinder panel at Gamma = 19.5; its trajectories at 39.8).
//!
//! # Measures and decision rules (fixed before any run)
//!
//! Every run measures `Omega_c` and `Z` every [`super::rules::COVARIATION_SAMPLE_STEPS`] steps (`Z` with
//! the neighbour margin [`crate::observe::COORDINATION_DELTA_FRACTION`] of the radius) and
//! every grain's angles every step ([`crate::observe::rotation`]), at both `Gamma` of
//! [`GAMMAS`].
//!
//! * collective rotation: per run the window mean of `Omega_c` with its block error (1 s
//!   blocks); the run rotates when `|Omega_c| > SIGNIFICANCE_K se`. Reproduced when at least
//!   half of the runs rotate, not reproduced when none does, otherwise inconclusive (the rule
//!   of `claim_cubic`'s drift, one component).
//! * Fig. 3d: the co-variation rule of [`super::contacts`] with `Omega_c` in place of
//!   `V_x^CM` (`pearson(|dZ|, |dOmega_c|)` of the smoothed series against time-shifted
//!   surrogates), combined over all runs.
//! * `theta_z`: the persistence rule of [`super::rotations`] about z (a grain is persistent
//!   when `|Omega_z| > 3 se` and `>= 0.01 rad/s`; the median over runs of the persistent
//!   fraction against 0.5 and 0.2), at each `Gamma` separately.
//!
//! Overall: not reproduced if any check is, else inconclusive if any is, else reproduced.

use super::harness::{self, Finish, Plan, Sizes, SweepConfig};
use super::rules::SIGNIFICANCE_K;
use super::rules::{decide_persistence, persistent_fraction};
use super::run::{DemRun, Probes, RunResult, Timing, SAMPLE_SECONDS};
use crate::observe::rotation::RotationOptions;
use crate::observe::swirl::SwirlRecord;
use crate::study::error::StudyError;
use crate::util::plot::{palette, Figure, Series};
use crate::verdict::{Check, Verdict};
use serde_json::json;

/// The cylindrical cell's scene.
pub const SCENE: &str = "cylinder3d";

/// One geometry of the cell: the base ([`SCENE`]) or a sensitivity variant pre-registered in
/// `report/cylinder/ASSUMPTIONS.md` ("Sensitivity runs that must be pre-registered with the
/// claim") before any cylinder run. A variant changes one assumed dimension and nothing else;
/// its verdicts are reported beside the base's, never in place of them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Geometry {
    /// The name `--geometry` takes.
    pub name: &'static str,
    /// Its scene in the scenes directory (without `.toml`).
    pub scene: &'static str,
    /// What it changes.
    pub description: &'static str,
}

/// The geometries `claim_cylinder` can run: the base first. Of the variants pre-registered in
/// ASSUMPTIONS.md, the three that are scene changes only are here (funnel slope 10 and 30
/// degrees, no lid); the cone pointing up and the flat-wall `R_eff` need engine options that do
/// not exist yet.
pub const GEOMETRIES: &[Geometry] = &[
    Geometry {
        name: "base",
        scene: SCENE,
        description: "cylinder radius 55.3 mm, 15-degree funnel, lid 40 mm above the seam",
    },
    Geometry {
        name: "slope10",
        scene: "cylinder3d_slope10",
        description: "the funnel at 10 degrees (height 9.40 mm), the lid kept 40 mm above the seam",
    },
    Geometry {
        name: "slope30",
        scene: "cylinder3d_slope30",
        description:
            "the funnel at 30 degrees (height 30.77 mm), the lid kept 40 mm above the seam",
    },
    Geometry {
        name: "nolid",
        scene: "cylinder3d_nolid",
        description: "no lid: the cell open at the top",
    },
];

/// The geometry of a `--geometry` name (`None`: the base), or an error listing the names.
pub fn geometry(name: Option<&str>) -> Result<Geometry, StudyError> {
    let name = name.unwrap_or(GEOMETRIES[0].name);
    GEOMETRIES
        .iter()
        .find(|g| g.name == name)
        .copied()
        .ok_or_else(|| {
            let names: Vec<&str> = GEOMETRIES.iter().map(|g| g.name).collect();
            StudyError::invalid(
                "--geometry",
                format!("{name:?}: must be one of {}", names.join(", ")),
            )
        })
}

/// The configuration with the report directory of `g`: a variant writes under
/// `<report root>/geometries/<name>/`, the base where every claim writes.
pub fn geometry_config(cfg: &SweepConfig, g: Geometry) -> SweepConfig {
    let mut c = cfg.clone();
    if g.name != GEOMETRIES[0].name {
        c.report = Some(cfg.report_root().join("geometries").join(g.name));
    }
    c
}

/// `Gamma` of the supplement's cylinder panels: 19.5 (`theta_z` of single grains) and 39.8
/// (the grains' xy trajectories, a slow rigid-body rotation).
pub const GAMMAS: [f64; 2] = [19.5, 39.8];

/// Axis index of z.
pub const AXIS_Z: usize = 2;

/// Grains drawn in the `theta_z` panels (the paper shows "a subset of grains").
pub const PANEL_GRAINS: usize = 40;

/// The `theta_z` traces keep every this many grains (2600 / 65 = 40 = [`PANEL_GRAINS`]): the
/// figure draws these only, so a run stores 40 traces, not 2600.
pub const TRACE_STRIDE: usize = 65;

/// Interval of the `theta_z` traces kept for the figures, s (20 vibration periods; coarser
/// than `claim_rotations`' 0.05 s, as 2600 grains make every trace sample 31 kB).
pub const TRACE_SECONDS: f64 = 0.1;

/// Sizes: default 1 pour seed per `Gamma`, 1 s transient, 6 s measured in 1 s blocks;
/// `--full` 5 seeds, 30 s measured.
pub fn sizes() -> Sizes {
    let timing = Timing {
        transient: 1.0,
        measure: 6.0,
        block: 1.0,
        sample: SAMPLE_SECONDS,
    };
    Sizes {
        gammas: GAMMAS.to_vec(),
        seeds: 1,
        timing,
        full_gammas: GAMMAS.to_vec(),
        full_seeds: 5,
        full_timing: Timing {
            measure: 30.0,
            ..timing
        },
    }
}

/// A run's collective rotation: `(Omega_c, se)` of the window (block means of the samples,
/// blocks of `block_seconds`), rad/s.
pub fn rotation_of(rec: &SwirlRecord, block_seconds: f64) -> (f64, f64) {
    let b = (block_seconds / rec.interval).round() as usize;
    crate::util::blocks::block_mean(&rec.omega_c, b)
}

/// The collective-rotation check's core on the runs' `(Omega_c, se)`: a run rotates when
/// `|Omega_c| > SIGNIFICANCE_K se`; reproduced when at least half of the runs do, not
/// reproduced when none does, otherwise (or without a finite run) inconclusive. Returns the
/// verdict and the fraction rotating.
pub fn decide_rotation(runs: &[(f64, f64)]) -> (Verdict, f64) {
    let ok: Vec<(f64, f64)> = runs
        .iter()
        .cloned()
        .filter(|(m, s)| m.is_finite() && s.is_finite())
        .collect();
    if ok.is_empty() {
        return (Verdict::Inconclusive, f64::NAN);
    }
    let k = ok
        .iter()
        .filter(|(m, s)| m.abs() > SIGNIFICANCE_K * s)
        .count();
    let f = k as f64 / ok.len() as f64;
    let v = if 2 * k >= ok.len() {
        Verdict::Reproduced
    } else if k == 0 {
        Verdict::NotReproduced
    } else {
        Verdict::Inconclusive
    };
    (v, f)
}

/// The co-variation of one run's `Z` and `Omega_c` ([`super::rules::analyse`]).
pub fn covariation_of(rec: &SwirlRecord) -> super::rules::Covariation {
    let z: Vec<f64> = rec.z.iter().map(|x| *x as f64).collect();
    let w: Vec<f64> = rec.omega_c.iter().map(|x| *x as f64).collect();
    super::rules::analyse(&z, &w, rec.interval)
}

/// The run's collective rotation `(mean, se)` of `Omega_c` ([`rotation_of`] its series), or
/// for a result rebuilt from a committed record the one the record keeps.
pub fn rotation(r: &RunResult) -> Option<(f64, f64)> {
    match &r.swirl {
        Some(s) => Some(rotation_of(s, r.block)),
        None => Some((r.derived_f64("omega_c")?, r.derived_f64("omega_c_se")?)),
    }
}

/// The run's co-variation of `Z` and `Omega_c` ([`covariation_of`] its series, or the
/// record's).
pub fn covariation(r: &RunResult) -> Option<super::rules::Covariation> {
    match &r.swirl {
        Some(s) => Some(covariation_of(s)),
        None => r.derived_field("covariation"),
    }
}

/// The run's persistent fraction about z (the rotation rule on its angles, or the record's).
pub fn persistent_fraction_z(r: &RunResult) -> Option<f64> {
    match &r.rotations {
        Some(rec) => Some(persistent_fraction(&super::rules::rates(rec, AXIS_Z))),
        None => r.derived_f64("persistent_fraction_z"),
    }
}

/// What the claim's records keep of a run beyond the common fields (`report/RULES_V2.md` 8):
/// [`rotation`], [`covariation`] and [`persistent_fraction_z`].
pub fn derived(r: &RunResult) -> Option<serde_json::Value> {
    let (m, se) = rotation(r)?;
    Some(json!({
        "omega_c": m,
        "omega_c_se": se,
        "covariation": covariation(r)?,
        "persistent_fraction_z": persistent_fraction_z(r)?,
    }))
}

/// The `theta_z` check at `gamma`.
fn theta_z_check(results: &[RunResult], gamma: f64) -> Check {
    let fr: Vec<(u64, f64)> = results
        .iter()
        .filter(|r| r.gamma.to_bits() == gamma.to_bits())
        .filter_map(|r| persistent_fraction_z(r).map(|f| (r.seed, f)))
        .collect();
    let (v, m) = decide_persistence(&fr.iter().map(|x| x.1).collect::<Vec<_>>(), true);
    Check {
        name: format!("cylinder_persistent_theta_z_G{gamma}"),
        statement: format!(
            "single grains of the cylindrical cell rotate persistently about z [Gamma {gamma}, f = 200 Hz]"
        ),
        criterion: format!(
            "the rule of claim_rotations about z (|Omega_z| > {} se and >= {} rad/s; median persistent fraction m over \
             the runs at this Gamma: reproduced if m >= {}, not_reproduced if m <= {}, else inconclusive); value = m",
            super::rules::PERSIST_K,
            super::rules::MIN_PERSISTENT_RATE,
            super::rules::PERSISTENT_FRACTION,
            super::rules::NOT_PERSISTENT_FRACTION
        ),
        verdict: v,
        value: m,
        details: json!({"per_run": fr.iter().map(|(s, f)| json!({"seed": s, "persistent_fraction": f})).collect::<Vec<_>>()}),
    }
}

/// The checks of the claim.
pub fn checks(results: &[RunResult]) -> Vec<Check> {
    let rot: Vec<(&RunResult, (f64, f64))> = results
        .iter()
        .filter_map(|r| rotation(r).map(|x| (r, x)))
        .collect();
    let (rv, rf) = decide_rotation(&rot.iter().map(|x| x.1).collect::<Vec<_>>());
    let cov: Vec<(&RunResult, super::rules::Covariation)> = results
        .iter()
        .filter_map(|r| covariation(r).map(|c| (r, c)))
        .collect();
    let (cv, ce, cse) = super::rules::decide_covariation(
        &cov.iter()
            .map(|c| (c.1.excess, c.1.surrogate_sd))
            .collect::<Vec<_>>(),
    );
    let mut out = vec![
        Check {
            name: "cylinder_collective_rotation".into(),
            statement: "the cylindrical cell's collective motion is a rotation about its axis: Omega_c differs from 0 \
                        [Gamma 19.5 and 39.8, f = 200 Hz]"
                .into(),
            criterion: format!(
                "per run Omega_c = N^-1 sum_i (x_i v_yi - y_i v_xi)/(x_i^2 + y_i^2) sampled every {} steps, window mean \
                 with block errors; rotates if |Omega_c| > {SIGNIFICANCE_K} se; reproduced if at least half of the runs \
                 rotate, not_reproduced if none, else inconclusive; value = fraction rotating",
                super::rules::COVARIATION_SAMPLE_STEPS
            ),
            verdict: rv,
            value: rf,
            details: json!({"per_run": rot.iter().map(|(r, (m, s))| json!({"gamma": r.gamma, "seed": r.seed,
                "omega_c": m, "omega_c_se": s})).collect::<Vec<_>>()}),
        },
        Check {
            name: "cylinder_z_and_rotation_change_together".into(),
            statement: "Omega_c(t) and Z(t), smoothed, change together in the cylindrical cell (Fig. 3d)".into(),
            criterion: "the co-variation rule of claim_contacts with Omega_c in place of V_x^CM, combined over all runs; \
                        value = combined excess"
                .into(),
            verdict: cv,
            value: ce,
            details: json!({"se": cse, "per_run": cov.iter().map(|(r, c)| json!({"gamma": r.gamma, "seed": r.seed,
                "covariation": c})).collect::<Vec<_>>()}),
        },
    ];
    for g in GAMMAS {
        out.push(theta_z_check(results, g));
    }
    out
}

/// The members: the cell at each of [`GAMMAS`] for every seed, with the angles and the
/// `Omega_c` and `Z` recorder.
pub fn members(scene: &crate::scene::Scene, plan: &Plan) -> Result<Vec<DemRun>, StudyError> {
    let probes = Probes {
        rotations: Some(RotationOptions {
            trace_every: Some(TRACE_SECONDS),
            trace_stride: Some(TRACE_STRIDE),
        }),
        swirl_every: Some(super::rules::COVARIATION_SAMPLE_STEPS),
        ..Default::default()
    };
    harness::members(&[("cylinder".to_string(), scene.clone())], plan, |_| probes)
}

/// Points per smoothing window drawn in `fig3d.png` (plotting only).
const PLOT_POINTS_PER_WINDOW: usize = 20;

/// `fig3d.png` (smoothed `Omega_c` and `Z` of the first run at each `Gamma`) and
/// `theta_z.png` (`theta_z` of [`PANEL_GRAINS`] grains of the first run at each `Gamma`).
pub fn write_figures(
    dir: &std::path::Path,
    results: &[RunResult],
) -> Result<Vec<(String, String)>, StudyError> {
    let firsts: Vec<&RunResult> = GAMMAS
        .iter()
        .filter_map(|g| results.iter().find(|r| r.gamma.to_bits() == g.to_bits()))
        .collect();
    let mut d3 = Vec::new();
    let mut th = Vec::new();
    for r in &firsts {
        if let Some(c) = &r.swirl {
            let w = ((super::rules::SMOOTH_SECONDS / c.interval).round() as usize).max(1);
            let t0 = 0.5 * w as f64 * c.interval;
            // drawn at PLOT_POINTS_PER_WINDOW points per smoothing window: the running mean
            // keeps sample-to-sample jitter that, drawn at every sample, looks like two lines;
            // the smoothed series the checks use is not decimated
            let every = (w / PLOT_POINTS_PER_WINDOW).max(1);
            let sm = |x: &[f32]| -> Vec<(f64, f64)> {
                let x: Vec<f64> = x.iter().map(|v| *v as f64).collect();
                super::rules::running_mean(&x, w)
                    .iter()
                    .enumerate()
                    .step_by(every)
                    .map(|(i, y)| (t0 + i as f64 * c.interval, *y))
                    .collect()
            };
            d3.push(
                Figure::new(
                    format!("Omega_c smoothed, Gamma {}, seed {}", r.gamma, r.seed),
                    "t (s)",
                    "Omega_c (rad/s)",
                )
                .with(Series::line("", sm(&c.omega_c))),
            );
            d3.push(
                Figure::new(
                    format!("Z smoothed, Gamma {}, seed {}", r.gamma, r.seed),
                    "t (s)",
                    "Z",
                )
                .with(Series::line("", sm(&c.z))),
            );
        }
        if let Some(rec) = &r.rotations {
            let mut f = Figure::new(
                format!(
                    "cylinder, theta_z of {PANEL_GRAINS} grains, Gamma {}, seed {}",
                    r.gamma, r.seed
                ),
                "t (s)",
                "theta_z (rad)",
            );
            // the traced grains (none without a trace sample)
            let stride = rec.trace_stride.max(1);
            let traced = if rec.trace_theta.is_empty() {
                0
            } else {
                PANEL_GRAINS
            };
            for k in (0..rec.grains()).step_by(stride).take(traced) {
                if let Some(pts) = rec.trace_of(k, AXIS_Z) {
                    f = f.with(Series::line("", pts).with_color(palette(k)));
                }
            }
            th.push(f);
        }
    }
    let captions = [
        ("fig3d.png", "Fig. 3d after the paper: Omega_c(t) and Z(t) smoothed over 0.5 s, the first run at Gamma 19.5 (top) and 39.8 (bottom)".to_string()),
        ("theta_z.png", format!("The supplement's cylinder theta panel after the paper: theta_z(t) of {PANEL_GRAINS} grains (every 65th), the first run at Gamma 19.5 and 39.8")),
    ];
    let mut out = Vec::new();
    for ((name, caption), panels) in captions.into_iter().zip([d3, th]) {
        if panels.is_empty() {
            // rebuilt from the records, which keep no series
            out.extend(harness::kept_figure(dir, name, &caption));
            continue;
        }
        let (w, h) = if name == "fig3d.png" {
            (1200, 800)
        } else {
            (1400, 500)
        };
        crate::util::plot::save_panels_png(&panels, 2, &dir.join(name), w, h)
            .map_err(StudyError::from)?;
        out.push((name.to_string(), caption));
    }
    Ok(out)
}

/// `claim_cylinder --help`: the checks, the sizes and the measured cost.
pub fn help() -> String {
    format!(
        "The cell of experiments/scenes/{SCENE}.toml (assumed dimensions, report/cylinder/ASSUMPTIONS.md; \
         --geometry runs a pre-registered variant under <report>/geometries/NAME/).\n\n{}\n\n{} The default's \
         short windows allow few blocks and few changes, so its verdicts carry little weight; the full size is \
         the test. Measured: the default 145 s wall, 280 s of run time for its 2 runs on 2 shared cores at load ~7 \
         (19-27 s of run time per simulated second); --full 2849 CPU-s (257-297 CPU-s per run), 0.4 h on 2 cores \
         (report/claim_cylinder/); the theta_z traces keep the {PANEL_GRAINS} grains drawn, so a stored full run is \
         about 13 MB. --gammas is refused. {}",
        harness::checks_help(&checks(&[])),
        sizes().help("pour seeds per Gamma"),
        harness::resume_help(super::CYLINDER.runs_dir())
    )
}

/// `claim_cylinder`: run the sweep (or a shard), decide [`checks`], write the report. `None`
/// after a shard slice.
pub fn claim_cylinder(
    cfg: &SweepConfig,
    geometry: Geometry,
    started: std::time::Instant,
) -> Result<Option<Verdict>, StudyError> {
    let claim = &super::CYLINDER;
    if cfg.gammas.is_some() {
        return Err(StudyError::invalid(
            "--gammas",
            "claim_cylinder runs at the supplement's Gamma 19.5 and 39.8",
        ));
    }
    let cfg = &geometry_config(cfg, geometry);
    let plan = cfg.plan(&sizes())?;
    let scene = cfg.scene(geometry.scene)?;
    let members = members(&scene, &plan)?;
    let what = format!(
        "cylindrical cell, geometry {}, Gamma {:?}, {} seeds, {} s transient + {} s measured each",
        geometry.name,
        plan.gammas,
        plan.seeds.len(),
        plan.timing.transient,
        plan.timing.measure
    );
    let Some(harness::Complete {
        results,
        ran,
        reused,
    }) = harness::complete_dem(claim.binary, &members, cfg, claim.runs_dir(), &what)?
    else {
        return Ok(None);
    };
    let dir = cfg.report_dir(claim.binary);
    harness::write_runs_csv(&dir.join("runs.csv"), &results)?;
    let figures = write_figures(&dir, &results)?;
    let scenes = vec![("cylinder".to_string(), scene)];
    let verdict = harness::finish(
        cfg,
        Finish {
            claim,
            criterion: "overall = not_reproduced if any check is, else inconclusive if any is, else reproduced",
            checks: checks(&results),
            metrics: json!({"gammas": GAMMAS, "significance_k": SIGNIFICANCE_K,
                "geometry": geometry.name, "geometry_description": geometry.description,
                "scene": geometry.scene}),
            assumptions: vec![
                "The base cell's dimensions are not in the paper and its reference's supplement was not found: \
                 cylinder radius 55.3 mm, 15-degree funnel base truncated by a 2 mm flat disc, lid 40 mm above the seam, no \
                 blade, every wall frictional with the paper's PMMA coefficients (report/cylinder/ASSUMPTIONS.md)."
                    .into(),
                format!(
                    "Geometry `{}` (scene {}.toml): {}; every other dimension is the base cell's; the other \
                     pre-registered geometries run with --geometry NAME and write \
                     <report>/geometries/NAME/claim_cylinder/.",
                    geometry.name, geometry.scene, geometry.description
                ),
                "Walls follow LAMMPS 2021: R_eff with the cylinder's and the cone's curvature; a grain at the seam \
                 feels both the cylinder and the cone's exterior rim contact; the cone's wall velocity is the \
                 backward difference of its displacement."
                    .into(),
                "|r_i| in Omega_c read as the horizontal distance from the axis.".into(),
                "Gamma 19.5 and 39.8 are the supplement's cylinder panels; Fig. 3d's Gamma is not given, so the \
                 co-variation combines both."
                    .into(),
                "Omega_c and Z from samples every 100 steps; persistence and co-variation rules as claim_rotations \
                 and claim_contacts."
                    .into(),
            ],
            results: &results,
            plan: &plan,
            scenes: &scenes,
            started,
            ran,
            reused,
            figures,
            tables: String::new(),
        },
    )?;
    harness::write_records(cfg, claim.binary, &members, &results, derived)?;
    Ok(Some(verdict))
}
