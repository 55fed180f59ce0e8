//! `claim_cubic` (paper Fig. 1h, Fig. 3c, the supplement's cubic trajectory and theta panels):
//! the 3D cubic cell (2600 grains, 98 x 98 mm^2, x and y periodic, f = 200 Hz, Gamma = 10.5 as
//! the supplement's trajectories) shows a collective drift of `V_xy^CM`, persistent `theta_x`
//! and `theta_y` of single grains, and `|V_xy^CM|` changing together with `Z(t)`.
//!
//! # Measures (fixed before any run)
//!
//! * drift: `V_x^CM` and `V_y^CM` sampled every 100 steps ([`crate::observe::contacts`]), per
//!   run the window means with block errors; the run drifts when `chi2 = (V_x / se_x)^2 + (V_y
//!   / se_y)^2 > DRIFT_CHI2` (two degrees of freedom, the tail probability of the project's
//!   two-sided 3 standard errors). Reproduced when at least half of the runs drift, not
//!   reproduced when none does, otherwise inconclusive.
//! * rotations: the persistence rule of [`super::rotations`] (|Omega| > 3 se and >= 0.01
//!   rad/s per grain; a run's fraction; median over runs against 0.5 and 0.2), about x and
//!   about y separately; reproduced when both axes are persistent, not reproduced when either
//!   is not persistent, otherwise inconclusive.
//! * Fig. 3c: the co-variation of [`super::contacts`] with `|V_xy^CM|` in place of `V_x^CM`.

use super::harness::{self, Finish, Plan, Sizes, SweepConfig};
use super::rules::{decide_persistence, persistent_fraction};
use super::run::{DemRun, Probes, RunResult, Timing, SAMPLE_SECONDS};
use crate::observe::contacts::ContactRecord;
use crate::observe::rotation::RotationOptions;
use crate::study::error::StudyError;
use crate::util::plot::{palette, Figure, Series};
use crate::verdict::{Check, Verdict};
use serde_json::json;

/// The cubic cell's scene.
pub const SCENE: &str = "cubic3d";

/// `Gamma` of the supplement's cubic trajectories.
pub const GAMMA: f64 = 10.5;

/// A run drifts when `(V_x/se_x)^2 + (V_y/se_y)^2` exceeds this: `-2 ln(0.0027)`, the chi-square
/// (2 dof) quantile of the two-sided 3-standard-error tail.
pub const DRIFT_CHI2: f64 = 11.829;

/// Grains drawn in the theta panels (the paper shows "a subset of grains").
pub const PANEL_GRAINS: usize = 40;

/// Sizes: default 2 pour seeds, 0.5 s transient, 4 s measured in 1 s blocks; `--full` 5 seeds,
/// 30 s measured.
pub fn sizes() -> Sizes {
    let timing = Timing {
        transient: 0.5,
        measure: 4.0,
        block: 1.0,
        sample: SAMPLE_SECONDS,
    };
    Sizes {
        gammas: vec![GAMMA],
        seeds: 2,
        timing,
        full_gammas: vec![GAMMA],
        full_seeds: 5,
        full_timing: Timing {
            measure: 30.0,
            ..timing
        },
    }
}

/// A run's horizontal drift: `(V_x, se_x, V_y, se_y, chi2)`.
pub fn drift_xy(rec: &ContactRecord, block_seconds: f64) -> [f64; 5] {
    let b = (block_seconds / rec.interval).round() as usize;
    let (vx, sx) = crate::util::blocks::block_mean(&rec.vx, b);
    let (vy, sy) = crate::util::blocks::block_mean(&rec.vy, b);
    [vx, sx, vy, sy, (vx / sx).powi(2) + (vy / sy).powi(2)]
}

/// `theta_xy^CM(t)` (Fig. 3c): the orientation `atan2(V_y, V_x)` of the centre of mass's
/// velocity smoothed by the running mean of `w` samples ([`super::rules::running_mean`]),
/// unwrapped (no step larger than pi between samples), rad; `vx.len() - w + 1` values centred
/// like the running mean.
pub fn orientation(vx: &[f64], vy: &[f64], w: usize) -> Vec<f64> {
    let (sx, sy) = (
        super::rules::running_mean(vx, w),
        super::rules::running_mean(vy, w),
    );
    let mut out: Vec<f64> = Vec::with_capacity(sx.len());
    for (a, b) in sx.iter().zip(&sy) {
        let mut t = b.atan2(*a);
        if let Some(&prev) = out.last() {
            t += std::f64::consts::TAU * ((prev - t) / std::f64::consts::TAU).round();
        }
        out.push(t);
    }
    out
}

/// The co-variation of `Z(t)` with `theta_xy^CM(t)` ([`orientation`] over
/// [`super::rules::SMOOTH_SECONDS`]): `Z` is trimmed to the orientation's centres, then the
/// rule of claim_contacts ([`super::rules::analyse`]) smooths both again with the same width,
/// so the orientation is smoothed twice and `Z` once, with their centres aligned.
pub fn orientation_covariation(rec: &ContactRecord) -> super::rules::Covariation {
    let w = ((super::rules::SMOOTH_SECONDS / rec.interval).round() as usize).max(1);
    let vx: Vec<f64> = rec.vx.iter().map(|x| *x as f64).collect();
    let vy: Vec<f64> = rec.vy.iter().map(|x| *x as f64).collect();
    let theta = orientation(&vx, &vy, w);
    let h = (w - 1) / 2;
    let z: Vec<f64> = rec
        .z
        .iter()
        .skip(h)
        .take(theta.len())
        .map(|x| *x as f64)
        .collect();
    super::rules::analyse(&z, &theta, rec.interval)
}

/// The drift check's core on the runs' `chi2`: reproduced when at least half of them exceed
/// [`DRIFT_CHI2`], not reproduced when none does, otherwise (or without runs) inconclusive.
pub fn decide_drift(chi2: &[f64]) -> (Verdict, f64) {
    let ok: Vec<f64> = chi2.iter().cloned().filter(|x| x.is_finite()).collect();
    if ok.is_empty() {
        return (Verdict::Inconclusive, f64::NAN);
    }
    let k = ok.iter().filter(|x| **x > DRIFT_CHI2).count();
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

/// The run's horizontal drift ([`drift_xy`] of its series, or the committed record's).
pub fn drift(r: &RunResult) -> Option<[f64; 5]> {
    match &r.contacts {
        Some(c) => Some(drift_xy(c, r.block)),
        None => {
            let f = |k: &str| r.derived_f64(k);
            Some([f("vx")?, f("vx_se")?, f("vy")?, f("vy_se")?, f("chi2")?])
        }
    }
}

/// The run's persistent fraction about `axis` (0: x, 1: y) from its angles, or the record's.
pub fn persistent_fraction_about(r: &RunResult, axis: usize) -> Option<f64> {
    match &r.rotations {
        Some(rec) => Some(persistent_fraction(&super::rules::rates(rec, axis))),
        None => r.derived_f64(["persistent_fraction_x", "persistent_fraction_y"][axis]),
    }
}

/// The run's co-variation of `Z` with `|V_xy^CM|` (`speed`) or with `theta_xy^CM` (not
/// `speed`), from its series or the record's.
pub fn covariation(r: &RunResult, speed: bool) -> Option<super::rules::Covariation> {
    match &r.contacts {
        Some(c) if speed => {
            let z: Vec<f64> = c.z.iter().map(|x| *x as f64).collect();
            let v: Vec<f64> =
                c.vx.iter()
                    .zip(&c.vy)
                    .map(|(a, b)| ((*a as f64).powi(2) + (*b as f64).powi(2)).sqrt())
                    .collect();
            Some(super::rules::analyse(&z, &v, c.interval))
        }
        Some(c) => Some(orientation_covariation(c)),
        None if speed => r.derived_field("speed_covariation"),
        None => r.derived_field("orientation_covariation"),
    }
}

/// What the claim's records keep of a run beyond the common fields (`report/RULES_V2.md` 8):
/// [`drift`], the persistent fractions about x and y, and the two co-variations.
pub fn derived(r: &RunResult) -> Option<serde_json::Value> {
    let d = drift(r)?;
    Some(json!({
        "vx": d[0], "vx_se": d[1], "vy": d[2], "vy_se": d[3], "chi2": d[4],
        "persistent_fraction_x": persistent_fraction_about(r, 0)?,
        "persistent_fraction_y": persistent_fraction_about(r, 1)?,
        "speed_covariation": covariation(r, true)?,
        "orientation_covariation": covariation(r, false)?,
    }))
}

/// The checks of the claim.
pub fn checks(results: &[RunResult]) -> Vec<Check> {
    let drifts: Vec<(u64, [f64; 5])> = results
        .iter()
        .filter_map(|r| drift(r).map(|d| (r.seed, d)))
        .collect();
    let (dv, df) = decide_drift(&drifts.iter().map(|d| d.1[4]).collect::<Vec<_>>());
    let frac = |axis: usize| -> Vec<f64> {
        results
            .iter()
            .filter_map(|r| persistent_fraction_about(r, axis))
            .collect()
    };
    let (fx, fy) = (frac(0), frac(1));
    let (vx, mx) = decide_persistence(&fx, true);
    let (vy, my) = decide_persistence(&fy, true);
    let rv = Verdict::combine([vx, vy]);
    let cov: Vec<(u64, super::rules::Covariation)> = results
        .iter()
        .filter_map(|r| covariation(r, true).map(|c| (r.seed, c)))
        .collect();
    let (cv, ce, cse) = super::rules::decide_covariation(
        &cov.iter()
            .map(|c| (c.1.excess, c.1.surrogate_sd))
            .collect::<Vec<_>>(),
    );
    let ocov: Vec<(u64, super::rules::Covariation)> = results
        .iter()
        .filter_map(|r| covariation(r, false).map(|c| (r.seed, c)))
        .collect();
    let (ov, oe, ose) = super::rules::decide_covariation(
        &ocov
            .iter()
            .map(|c| (c.1.excess, c.1.surrogate_sd))
            .collect::<Vec<_>>(),
    );
    vec![
        Check {
            name: "cubic_collective_drift_xy".into(),
            statement: format!("the cubic cell drifts collectively in the xy plane [Gamma {GAMMA}, f = 200 Hz]"),
            criterion: format!(
                "per run V_x^CM, V_y^CM sampled every 100 steps, window means with block errors; drifts if (V_x/se_x)^2 + \
                 (V_y/se_y)^2 > {DRIFT_CHI2}; reproduced if at least half of the runs drift, not_reproduced if none, else \
                 inconclusive; value = fraction drifting"
            ),
            verdict: dv,
            value: df,
            details: json!({"per_run": drifts.iter().map(|(s, d)| json!({"seed": s, "vx": d[0], "vx_se": d[1],
                "vy": d[2], "vy_se": d[3], "chi2": d[4]})).collect::<Vec<_>>()}),
        },
        Check {
            name: "cubic_persistent_theta_x_and_theta_y".into(),
            statement: format!("single grains of the cubic cell rotate persistently about x and about y [Gamma {GAMMA}]"),
            criterion: format!(
                "the rule of claim_rotations per axis (|Omega| > {} se and >= {} rad/s; median persistent fraction m over \
                 runs: persistent if m >= {}, not if m <= {}); reproduced if both axes persistent, not_reproduced if either \
                 is not, else inconclusive; value = the smaller m",
                super::rules::PERSIST_K,
                super::rules::MIN_PERSISTENT_RATE,
                super::rules::PERSISTENT_FRACTION,
                super::rules::NOT_PERSISTENT_FRACTION
            ),
            verdict: rv,
            value: mx.min(my),
            details: json!({"theta_x": {"verdict": vx, "median_fraction": mx, "fractions": fx},
                "theta_y": {"verdict": vy, "median_fraction": my, "fractions": fy}}),
        },
        Check {
            name: "cubic_z_and_speed_change_together".into(),
            statement: format!("|V_xy^CM|(t) and Z(t), smoothed, change together in the cubic cell (Fig. 3c) [Gamma {GAMMA}]"),
            criterion: "the co-variation rule of claim_contacts with |V_xy^CM| in place of V_x^CM; value = combined excess".into(),
            verdict: cv,
            value: ce,
            details: json!({"se": cse, "per_run": cov.iter().map(|(s, c)| json!({"seed": s, "covariation": c})).collect::<Vec<_>>()}),
        },
        Check {
            name: "cubic_z_and_orientation_change_together".into(),
            statement: format!("the orientation theta_xy^CM(t) of the drift and Z(t), smoothed, change together in the cubic cell (Fig. 3c) [Gamma {GAMMA}; check added with the orientation, rule fixed before its run]"),
            criterion: "theta_xy^CM = atan2(V_y, V_x) of the velocity smoothed like Z, unwrapped; the co-variation rule of \
                        claim_contacts with theta_xy^CM in place of V_x^CM (which smooths it once more; Z trimmed to the same \
                        centres); value = combined excess".into(),
            verdict: ov,
            value: oe,
            details: json!({"se": ose, "per_run": ocov.iter().map(|(s, c)| json!({"seed": s, "covariation": c})).collect::<Vec<_>>()}),
        },
    ]
}

/// The members: the cubic cell at [`GAMMA`] for every seed, with the angles and the contact
/// recorder.
pub fn members(scene: &crate::scene::Scene, plan: &Plan) -> Result<Vec<DemRun>, StudyError> {
    let probes = Probes {
        rotations: Some(RotationOptions {
            trace_every: Some(super::run::ROTATION_TRACE_SECONDS),
            trace_stride: None,
        }),
        contacts_every: Some(super::rules::COVARIATION_SAMPLE_STEPS),
        ..Default::default()
    };
    harness::members(&[("cubic".to_string(), scene.clone())], plan, |_| probes)
}

/// `theta_xy.png` (theta_x and theta_y of [`PANEL_GRAINS`] grains, first seed) and
/// `fig3c.png` (smoothed `|V_xy^CM|`, its orientation and `Z`, first seed).
pub fn write_figures(
    dir: &std::path::Path,
    results: &[RunResult],
) -> Result<Vec<(String, String)>, StudyError> {
    let Some(r) = results.first() else {
        return Ok(Vec::new());
    };
    let mut panels = Vec::new();
    if let Some(rec) = &r.rotations {
        for (axis, name) in [(1usize, "theta_y"), (0, "theta_x")] {
            let mut f = Figure::new(
                format!(
                    "cubic cell, {name} of {PANEL_GRAINS} grains, seed {}",
                    r.seed
                ),
                "t (s)",
                format!("{name} (rad)"),
            );
            let step = (rec.grains() / PANEL_GRAINS).max(1);
            for k in (0..rec.grains()).step_by(step).take(PANEL_GRAINS) {
                if let Some(pts) = rec.trace_of(k, axis) {
                    f = f.with(Series::line("", pts).with_color(palette(k)));
                }
            }
            panels.push(f);
        }
    }
    let theta_caption = format!("The supplement's cubic theta panels after the paper: theta_y(t) and theta_x(t) of {PANEL_GRAINS} grains (every 65th), first seed, Gamma {GAMMA}");
    let mut out = Vec::new();
    if panels.is_empty() {
        // rebuilt from the records, which keep no series
        out.extend(harness::kept_figure(dir, "theta_xy.png", &theta_caption));
    } else {
        crate::util::plot::save_panels_png(&panels, 2, &dir.join("theta_xy.png"), 1400, 500)
            .map_err(StudyError::from)?;
        out.push(("theta_xy.png".to_string(), theta_caption));
    }
    let mut c3 = Vec::new();
    if let Some(c) = &r.contacts {
        let w = ((super::rules::SMOOTH_SECONDS / c.interval).round() as usize).max(1);
        let t0 = 0.5 * w as f64 * c.interval;
        let sm = |x: Vec<f64>, scale: f64| -> Vec<(f64, f64)> {
            super::rules::running_mean(&x, w)
                .iter()
                .enumerate()
                .map(|(i, y)| (t0 + i as f64 * c.interval, y * scale))
                .collect()
        };
        let vx: Vec<f64> = c.vx.iter().map(|x| *x as f64).collect();
        let vy: Vec<f64> = c.vy.iter().map(|x| *x as f64).collect();
        // the orientation of the smoothed velocity
        let (sx, sy) = (sm(vx.clone(), 1.0), sm(vy.clone(), 1.0));
        let speed: Vec<(f64, f64)> = sx
            .iter()
            .zip(&sy)
            .map(|(a, b)| (a.0, 1e3 * (a.1 * a.1 + b.1 * b.1).sqrt()))
            .collect();
        let angle: Vec<(f64, f64)> = sx
            .iter()
            .zip(orientation(&vx, &vy, w))
            .map(|(a, t)| (a.0, t))
            .collect();
        c3.push(
            Figure::new("|V_xy^CM| of the smoothed velocity", "t (s)", "mm/s")
                .with(Series::line("", speed)),
        );
        c3.push(Figure::new("theta_xy^CM", "t (s)", "rad").with(Series::line("", angle)));
        c3.push(Figure::new("Z smoothed", "t (s)", "Z").with(Series::line(
            "",
            sm(c.z.iter().map(|x| *x as f64).collect(), 1.0),
        )));
    }
    let c3_caption = "Fig. 3c after the paper: |V_xy^CM| and its orientation theta_xy^CM (unwrapped) of the velocity smoothed over 0.5 s, and Z(t) smoothed alike, first seed";
    if c3.is_empty() {
        out.extend(harness::kept_figure(dir, "fig3c.png", c3_caption));
    } else {
        crate::util::plot::save_panels_png(&c3, 3, &dir.join("fig3c.png"), 1500, 420)
            .map_err(StudyError::from)?;
        out.push(("fig3c.png".to_string(), c3_caption.to_string()));
    }
    Ok(out)
}

/// `claim_cubic --help`: the checks, the sizes and the measured cost.
pub fn help() -> String {
    format!(
        "{}\n\n{} The default's short windows allow few blocks and few changes, so its verdicts carry little \
         weight; the full size is the test. Measured: the default 149 s wall and 98 CPU-s for its 2 runs on 2 \
         shared cores at load ~7, --full 1161 s of run time (report/claim_cubic/). --gammas is refused: the cell \
         runs at Gamma {GAMMA}. {}",
        harness::checks_help(&checks(&[])),
        sizes().help("pour seeds"),
        harness::resume_help(super::CUBIC.runs_dir())
    )
}

/// `claim_cubic`: run the sweep (or a shard), decide [`checks`], write the report. `None` after
/// a shard slice.
pub fn claim_cubic(
    cfg: &SweepConfig,
    started: std::time::Instant,
) -> Result<Option<Verdict>, StudyError> {
    let claim = &super::CUBIC;
    if cfg.gammas.is_some() {
        return Err(StudyError::invalid(
            "--gammas",
            "claim_cubic runs at the supplement's Gamma 10.5",
        ));
    }
    let plan = cfg.plan(&sizes())?;
    let scene = cfg.scene(SCENE)?;
    let members = members(&scene, &plan)?;
    let what = format!(
        "cubic cell, Gamma {GAMMA}, {} seeds, {} s transient + {} s measured each",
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
    let scenes = vec![("cubic".to_string(), scene)];
    let verdict = harness::finish(
        cfg,
        Finish {
            claim,
            criterion: "overall = not_reproduced if any check is, else inconclusive if any is, else reproduced",
            checks: checks(&results),
            metrics: json!({"drift_chi2": DRIFT_CHI2}),
            assumptions: vec![
                "Gamma 10.5 (the supplement's cubic trajectories; the main text does not fix it).".into(),
                "V_x^CM and V_y^CM from samples every 100 steps (block means of the samples).".into(),
                "Persistence and co-variation rules as claim_rotations and claim_contacts.".into(),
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
