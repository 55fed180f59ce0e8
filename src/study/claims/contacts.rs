//! `claim_contacts` (paper Fig. 3a-b): in random packings the coordination number of the
//! contact network `Z(t) = N^-1 sum_ij Theta(R_i + R_j + delta - |r_ij|)` and the drift
//! `V_x^CM(t)`, both smoothed with a running average, "often change together", and such changes
//! of `Z` "can be smaller than 1 %".
//!
//! # Measures (fixed before any run)
//!
//! * `delta = COORDINATION_DELTA_FRACTION R_min` = 0.1 x 1.5 mm = 0.15 mm (the paper: `0 <
//!   delta << R_i + R_j`, no value; [`crate::observe::COORDINATION_DELTA_FRACTION`]);
//! * both series sampled every [`COVARIATION_SAMPLE_STEPS`] steps (1.35 ms) and smoothed with a centred
//!   running mean of [`SMOOTH_SECONDS`] (50 vibration periods);
//! * changes over non-overlapping lags of [`LAG_SECONDS`]: `dZ_k = Z_s(t_k + L) - Z_s(t_k)`,
//!   `dV_k` likewise;
//! * co-variation `C = pearson(|dZ|, |dV|)` (both change at the same times, whatever the
//!   signs);
//! * surrogate: the same with `V` shifted circularly by `j` x [`SURROGATE_SHIFT_SECONDS`], `j =
//!   1, 2, ...` up to the window (the shift breaks the timing, keeps each series' statistics);
//!   per run the excess `e = C - mean(C_surrogate)` with the surrogates' standard deviation as
//!   its error;
//! * "smaller than 1 %": the median of `|dZ| / <Z>` over the changes whose `|dV|` is in the top
//!   [`TOP_FRACTION`] of the run's changes.

use super::harness::{self, Finish, Plan, Sizes, SweepConfig};
use super::rules::{
    analyse, decide_covariation, running_mean, Covariation, COVARIATION_SAMPLE_STEPS, LAG_SECONDS,
    MIN_EXCESS, SIGNIFICANCE_K, SMOOTH_SECONDS, SURROGATE_SHIFT_SECONDS, TOP_FRACTION,
};
use super::run::{DemRun, Probes, RunResult, Timing, SAMPLE_SECONDS};
use crate::observe::contacts::ContactRecord;
use crate::scene::Scene;
use crate::study::error::StudyError;
use crate::util::plot::{Figure, Series};
use crate::util::stats;
use crate::verdict::{Check, Verdict};
use serde_json::json;

/// "Smaller than 1 %".
pub const SMALL_CHANGE: f64 = 0.01;

/// The random packings' scene.
pub const RANDOM_SCENE: &str = "quasi2d_random";

/// `Gamma` of the random packings: where our random packings drift intermittently (some
/// realizations drift, others not: `claim_fluidization`, `claim_rotations`), the paper's Fig.
/// 3a-b cases are from its Fig. 2a (values not given).
pub const GAMMAS: [f64; 2] = [0.7, 1.0];

/// Sizes: default 3 pour seeds, 1 s transient, 10 s measured (1 s blocks); `--full` 5 seeds,
/// 60 s.
pub fn sizes() -> Sizes {
    let timing = Timing {
        transient: 1.0,
        measure: 10.0,
        block: 1.0,
        sample: SAMPLE_SECONDS,
    };
    Sizes {
        gammas: GAMMAS.to_vec(),
        seeds: 3,
        timing,
        full_gammas: GAMMAS.to_vec(),
        full_seeds: 5,
        full_timing: Timing {
            measure: 60.0,
            ..timing
        },
    }
}

/// [`analyse`] of a run's record (`V_x^CM`).
pub fn analyse_record(rec: &ContactRecord) -> Covariation {
    let z: Vec<f64> = rec.z.iter().map(|x| *x as f64).collect();
    let v: Vec<f64> = rec.vx.iter().map(|x| *x as f64).collect();
    analyse(&z, &v, rec.interval)
}

/// The run's co-variation: [`analyse_record`] of its series, or, for a result rebuilt from a
/// committed record, the one the record keeps (`derived.covariation`).
pub fn covariation(r: &RunResult) -> Option<Covariation> {
    match &r.contacts {
        Some(c) => Some(analyse_record(c)),
        None => r.derived_field("covariation"),
    }
}

/// What the claim's records keep of a run beyond the common fields (`report/RULES_V2.md` 8):
/// its [`covariation`].
pub fn derived(r: &RunResult) -> Option<serde_json::Value> {
    covariation(r).map(|c| json!({ "covariation": c }))
}

/// The "smaller than 1 %" core: the median over runs of their [`Covariation::small_change`];
/// reproduced below [`SMALL_CHANGE`], not reproduced at or above it, inconclusive without runs.
pub fn decide_small(values: &[f64]) -> (Verdict, f64) {
    let f: Vec<f64> = values.iter().cloned().filter(|x| x.is_finite()).collect();
    if f.is_empty() {
        return (Verdict::Inconclusive, f64::NAN);
    }
    let m = stats::median(&f);
    (
        if m < SMALL_CHANGE {
            Verdict::Reproduced
        } else {
            Verdict::NotReproduced
        },
        m,
    )
}

fn group(results: &[RunResult], gamma: f64) -> Vec<&RunResult> {
    results
        .iter()
        .filter(|r| r.gamma.to_bits() == gamma.to_bits())
        .collect()
}

/// The checks at one `Gamma`: co-variation, and the size of `Z`'s changes.
pub fn checks_at(results: &[RunResult], gamma: f64) -> Vec<Check> {
    let runs = group(results, gamma);
    let an: Vec<(u64, f64, bool, Covariation)> = runs
        .iter()
        .filter_map(|r| covariation(r).map(|c| (r.seed, r.vx_mean, r.drifts(), c)))
        .collect();
    let ex: Vec<(f64, f64)> = an.iter().map(|a| (a.3.excess, a.3.surrogate_sd)).collect();
    let (v, e, se) = decide_covariation(&ex);
    let (vs, m) = decide_small(&an.iter().map(|a| a.3.small_change).collect::<Vec<_>>());
    let per_run: Vec<serde_json::Value> = an
        .iter()
        .map(|a| json!({"seed": a.0, "vx_mean": a.1, "drifts": a.2, "covariation": a.3}))
        .collect();
    vec![
        Check {
            name: format!("z_and_drift_change_together_G{gamma}"),
            statement: format!(
                "Z(t) and V_x^CM(t), smoothed, often change together [random packings, Gamma {gamma}]"
            ),
            criterion: format!(
                "Z with delta = 0.1 R_min, sampled every {COVARIATION_SAMPLE_STEPS} steps, running mean {SMOOTH_SECONDS} s, \
                 changes over {LAG_SECONDS} s lags; C = pearson(|dZ|, |dV|); surrogates: V shifted circularly by \
                 multiples of {SURROGATE_SHIFT_SECONDS} s; per run e = C - mean(C_surr) +- sd(C_surr), combined \
                 over runs (se = max(spread/sqrt(n), pooled)); reproduced if e > {SIGNIFICANCE_K} se and e > \
                 {MIN_EXCESS}, not_reproduced if e + {SIGNIFICANCE_K} se < {MIN_EXCESS}, else inconclusive; value = e"
            ),
            verdict: v,
            value: e,
            details: json!({"se": se, "runs": an.len(), "per_run": per_run}),
        },
        Check {
            name: format!("z_changes_below_1_percent_G{gamma}"),
            statement: format!(
                "the changes of Z(t) that go with changes of the drift can be smaller than 1 % [random packings, Gamma {gamma}]"
            ),
            criterion: format!(
                "per run the median |dZ|/<Z> over the changes whose |dV| is in the top {TOP_FRACTION} (same smoothing \
                 and lags); median over runs m; reproduced if m < {SMALL_CHANGE}, else not_reproduced (inconclusive \
                 without runs); value = m"
            ),
            verdict: vs,
            value: m,
            details: json!({"runs": an.len()}),
        },
    ]
}

/// Every check of the claim.
pub fn checks(results: &[RunResult], gammas: &[f64]) -> Vec<Check> {
    gammas.iter().flat_map(|&g| checks_at(results, g)).collect()
}

/// The members: the random packing at every `Gamma` and seed with the contact recorder.
pub fn members(scene: &Scene, plan: &Plan) -> Result<Vec<DemRun>, StudyError> {
    let probes = Probes {
        contacts_every: Some(COVARIATION_SAMPLE_STEPS),
        ..Default::default()
    };
    harness::members(&[("random".to_string(), scene.clone())], plan, |_| probes)
}

/// `fig3ab.png`: smoothed `V_x^CM` and `Z` of the first two runs of every `Gamma`, one row per
/// run (left `V_x^CM`, right `Z`).
pub fn write_figures(
    dir: &std::path::Path,
    results: &[RunResult],
    gammas: &[f64],
) -> Result<Vec<(String, String)>, StudyError> {
    let mut panels = Vec::new();
    for &g in gammas {
        for r in group(results, g).into_iter().take(2) {
            let Some(c) = &r.contacts else { continue };
            let w = ((SMOOTH_SECONDS / c.interval).round() as usize).max(1);
            let z: Vec<f64> = c.z.iter().map(|x| *x as f64).collect();
            let v: Vec<f64> = c.vx.iter().map(|x| *x as f64).collect();
            let t0 = 0.5 * w as f64 * c.interval;
            let pts = |x: &[f64], scale: f64| -> Vec<(f64, f64)> {
                running_mean(x, w)
                    .iter()
                    .enumerate()
                    .map(|(i, y)| (t0 + i as f64 * c.interval, y * scale))
                    .collect()
            };
            let mut fv = Figure::new(
                format!("Gamma {g}, seed {}: V_x^CM smoothed", r.seed),
                "t (s)",
                "V_x^CM (mm/s)",
            );
            fv.h_lines.push(0.0);
            panels.push(fv.with(Series::line("", pts(&v, 1e3))));
            panels.push(
                Figure::new(
                    format!("Gamma {g}, seed {}: Z smoothed", r.seed),
                    "t (s)",
                    "Z",
                )
                .with(Series::line("", pts(&z, 1.0))),
            );
        }
    }
    let caption = format!("Fig. 3a-b after the paper: V_x^CM(t) (left) and Z(t) (right, delta = 0.1 R_min) smoothed with a {SMOOTH_SECONDS} s running mean, first two pour seeds of each Gamma");
    if panels.is_empty() {
        // rebuilt from the records, which keep no series: the committed figure stays
        return Ok(harness::kept_figure(dir, "fig3ab.png", &caption));
    }
    let h = 300 * panels.len().div_ceil(2).max(1) as u32;
    crate::util::plot::save_panels_png(&panels, 2, &dir.join("fig3ab.png"), 1400, h)
        .map_err(StudyError::from)?;
    Ok(vec![("fig3ab.png".into(), caption)])
}

/// The per-run table of the README.
pub fn tables(results: &[RunResult]) -> String {
    let mut md = String::from("## Per run\n\n| Gamma | seed | <Vx_cm> (mm/s) | drifts | C | surrogate mean +- sd | excess | median abs(dZ)/<Z> at the top dV | sd(Z_s)/<Z> |\n|---|---|---|---|---|---|---|---|---|\n");
    for r in results {
        let Some(a) = covariation(r) else { continue };
        md.push_str(&format!(
            "| {} | {} | {:.4} | {} | {:.3} | {:.3} +- {:.3} | {:.3} | {:.5} | {:.5} |\n",
            r.gamma,
            r.seed,
            r.vx_mean * 1e3,
            r.drifts(),
            a.c,
            a.surrogate_mean,
            a.surrogate_sd,
            a.excess,
            a.small_change,
            a.z_relative_sd
        ));
    }
    md
}

/// `claim_contacts --help`: the checks, the sizes and the measured cost.
pub fn help() -> String {
    format!(
        "{}\n\n{} The default measured 38 s wall and 20 CPU-s for its 6 runs on 2 shared cores at load \
         ~9; --full was not run by us. {}",
        harness::checks_help(&checks(&[], &sizes().gammas)),
        sizes().help("pour seeds"),
        harness::resume_help(super::CONTACTS.runs_dir())
    )
}

/// `claim_contacts`: run the sweep (or a shard), decide [`checks`], write the report. `None`
/// after a shard slice.
pub fn claim_contacts(
    cfg: &SweepConfig,
    started: std::time::Instant,
) -> Result<Option<Verdict>, StudyError> {
    let claim = &super::CONTACTS;
    let plan = cfg.plan(&sizes())?;
    let scenes = vec![("random".to_string(), cfg.scene(RANDOM_SCENE)?)];
    let members = members(&scenes[0].1, &plan)?;
    let what = format!(
        "random packings: {} Gamma x {} seeds, {} s transient + {} s measured each",
        plan.gammas.len(),
        plan.seeds.len(),
        plan.timing.transient,
        plan.timing.measure
    );
    let Some(done) = harness::complete_dem(claim.binary, &members, cfg, claim.runs_dir(), &what)?
    else {
        return Ok(None);
    };
    let dir = cfg.report_dir(claim.binary);
    harness::write_runs_csv(&dir.join("runs.csv"), &done.results)?;
    let delta = crate::observe::COORDINATION_DELTA_FRACTION;
    let verdict = harness::finish(
        cfg,
        Finish {
            claim,
            criterion: "overall = not_reproduced if any check is, else inconclusive if any is, else reproduced",
            checks: checks(&done.results, &plan.gammas),
            metrics: json!({"delta_fraction_of_rmin": delta,
                "smooth_seconds": SMOOTH_SECONDS, "lag_seconds": LAG_SECONDS,
                "surrogate_shift_seconds": SURROGATE_SHIFT_SECONDS}),
            assumptions: vec![
                format!("delta = {delta} R_min = 0.15 mm (the paper gives 0 < delta << R_i + R_j and no value)."),
                format!("Running mean {SMOOTH_SECONDS} s (50 vibration periods), changes over {LAG_SECONDS} s, surrogates shifted by multiples of {SURROGATE_SHIFT_SECONDS} s: fixed before the runs; the paper gives no widths."),
                format!("Gamma {GAMMAS:?}: our random packings drift intermittently there; the paper's Fig. 3a-b Gamma is not given."),
                "Not done here: the cubic cell's |V_xy| and theta_xy (Fig. 3c, claim_cubic).".into(),
            ],
            results: &done.results,
            plan: &plan,
            scenes: &scenes,
            started,
            ran: done.ran,
            reused: done.reused,
            figures: write_figures(&dir, &done.results, &plan.gammas)?,
            tables: tables(&done.results),
        },
    )?;
    harness::write_records(cfg, claim.binary, &members, &done.results, derived)?;
    Ok(Some(verdict))
}
