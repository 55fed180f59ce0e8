//! The ratchet's noise sensitivity (issue 13, item 4): what the pre-registered check
//! `noise_close_to_deterministic` of `claim_ratchet` measures, taken apart. The check itself,
//! its criterion and its verdict stay as they are (decided in [`super::claims`]); this is a
//! sensitivity analysis reported beside it by `claim_robustness`, and decides nothing.
//!
//! The pre-registered check compares the SNR curve over `A_x` at `D = 1e-3` (Euler-Maruyama
//! with located switches) against `D = 0` (the exact piecewise solution). Four things are
//! separated here, all at `F* = 1` for each `eps != 0` of the claim:
//! 1. **the integrator**: `D = 0` with the same integrator as `D > 0` (`euler_events`), against
//!    the exact solution: the distance an integrator change alone makes;
//! 2. **the noise ladder**: `D` in [`D_LADDER`] (1e-6 to 1e-3), each against both `D = 0`
//!    references;
//! 3. **the onset**: a finer `A_x` grid of [`FINE_COUNT`] points across the onset window
//!    `|A_x - A_on| <= ONSET_HALF_WIDTH A_on`, where noise starts slips below the deterministic
//!    threshold. `A_on` is the onset of drift of the `D = 0` exact curve on the claim's grid
//!    ([`observed_onset`]: midway between the last grid point without drift and the first with
//!    drift, by the claim's own "no drift" test), a property of the reference alone. (The
//!    first version centred the window on the linear stick estimate `A_th`
//!    ([`super::Model::stick_threshold_amplitude`], 8.44 at the caption's values); the `D = 0`
//!    curve does not drift anywhere in that window, its onset lies near 12.75, so the window
//!    missed the onset. `A_th` is still reported.)
//! 4. **the distance with and without the onset window**: the relative L2 distance of the SNR
//!    curves over the claim's grid, over all of it and over its points outside the window.

use super::model::Model;
use super::observe::PointResult;
use super::params::{IntegratorKind, ModelParams, RunParams};
use super::sweep::{run_sweep, SweepSpec};
use crate::util::stats;
use serde::{Deserialize, Serialize};

/// The noise ladder (length^2 / s): four decades up to the caption's `D = 1e-3`.
pub const D_LADDER: [f64; 4] = [1e-6, 1e-5, 1e-4, 1e-3];

/// Half-width of the onset window, in units of `A_th`: the claim's "below the threshold"
/// margin (0.8 `A_th`) rounded out to a symmetric quarter of `A_th` on both sides.
pub const ONSET_HALF_WIDTH: f64 = 0.25;

/// Points of the fine `A_x` grid across the onset window (`--full`).
pub const FINE_COUNT: usize = 41;

/// The `F*` of the check (the caption's).
pub const F_STAR: f64 = 1.0;

/// What to run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NoiseSpec {
    /// The asymmetries (`eps != 0` of the claim).
    pub epsilons: Vec<f64>,
    /// The claim's `A_x` grid.
    pub a_values: Vec<f64>,
    /// The noise intensities `D > 0`.
    pub d_ladder: Vec<f64>,
    /// Points of the fine grid across the onset window.
    pub fine_count: usize,
}

impl NoiseSpec {
    /// The claim's grid (`A_x` = 0..40 in 81 points, `eps = +-0.5`), the whole ladder and
    /// [`FINE_COUNT`] fine points.
    pub fn full() -> NoiseSpec {
        NoiseSpec {
            epsilons: vec![-0.5, 0.5],
            a_values: SweepSpec::linspace(0.0, 40.0, 81),
            d_ladder: D_LADDER.to_vec(),
            fine_count: FINE_COUNT,
        }
    }

    /// The quick default: `eps = 0.5` only (the claim's reflection check shows `-eps`
    /// mirrors it), the claim's grid, the ladder, 21 fine points.
    pub fn quick() -> NoiseSpec {
        NoiseSpec {
            epsilons: vec![0.5],
            fine_count: 21,
            ..NoiseSpec::full()
        }
    }
}

/// The linear stick estimate `A_th` of `eps` at `F* = 1`.
pub fn stick_estimate(base: &ModelParams, epsilon: f64) -> f64 {
    Model::new(ModelParams {
        epsilon,
        f_star: F_STAR,
        ..*base
    })
    .stick_threshold_amplitude()
}

/// The onset of drift of a `D = 0` curve: along increasing `A_x`, midway between the last point
/// without drift before the first point with drift (the claim's test,
/// [`super::claims::Criteria::no_drift`]) and that point; `None` when no point drifts.
pub fn observed_onset(curve: &[&PointResult]) -> Option<f64> {
    let c = super::claims::Criteria::default();
    let mut pts: Vec<&PointResult> = curve.to_vec();
    pts.sort_by(|a, b| a.a_x.total_cmp(&b.a_x));
    let k = pts.iter().position(|r| !c.no_drift(r))?;
    Some(if k == 0 {
        pts[0].a_x
    } else {
        0.5 * (pts[k - 1].a_x + pts[k].a_x)
    })
}

/// The onset window `[(1 - w) A_on, (1 + w) A_on]`.
pub fn onset_window(a_on: f64) -> (f64, f64) {
    (
        (1.0 - ONSET_HALF_WIDTH) * a_on,
        (1.0 + ONSET_HALF_WIDTH) * a_on,
    )
}

/// One distance between two SNR curves (and the drift curves beside).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Distance {
    pub epsilon: f64,
    /// `D` of the compared curve (0 for the integrator comparison).
    pub noise_d: f64,
    /// `exact` or `euler_events`: the `D = 0` reference.
    pub reference: String,
    /// `claim_grid` or `fine_onset`.
    pub grid: String,
    /// `all` or `outside_onset`.
    pub window: String,
    /// Points compared.
    pub points: usize,
    /// `||SNR_D - SNR_ref|| / ||SNR_ref||`.
    pub snr_rel_l2: f64,
    /// The same for the drift curves.
    pub drift_rel_l2: f64,
}

/// Everything the analysis found.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct NoiseReport {
    pub spec: NoiseSpec,
    /// Per `eps`: `(eps, A_th, A_on, window lo, window hi)` (the linear stick estimate, the
    /// observed onset of the `D = 0` curve and the window around it).
    pub onsets: Vec<(f64, f64, f64, f64, f64)>,
    /// The `D = 0` curves of the exact integrator (claim grid, then fine grid).
    pub exact: Vec<PointResult>,
    /// The `euler_events` curves, `D = 0` and the ladder (claim grid, then fine grid).
    pub euler_events: Vec<PointResult>,
    pub distances: Vec<Distance>,
    /// Runs integrated.
    pub runs: usize,
}

fn curve<'a>(rows: &'a [PointResult], eps: f64, d: f64, grid: &[f64]) -> Vec<&'a PointResult> {
    grid.iter()
        .filter_map(|a| {
            rows.iter()
                .find(|r| r.epsilon == eps && r.noise_d == d && r.a_x == *a)
        })
        .collect()
}

/// The distance of curve `c` from `reference` over the `A_x` values `keep` selects.
fn distance(
    c: &[&PointResult],
    reference: &[&PointResult],
    keep: impl Fn(f64) -> bool,
) -> (usize, f64, f64) {
    let pairs: Vec<(&PointResult, &PointResult)> = c
        .iter()
        .zip(reference)
        .filter(|(a, b)| a.a_x == b.a_x && keep(a.a_x))
        .map(|(a, b)| (*a, *b))
        .collect();
    let s1: Vec<f64> = pairs.iter().map(|p| p.0.snr).collect();
    let s0: Vec<f64> = pairs.iter().map(|p| p.1.snr).collect();
    let v1: Vec<f64> = pairs.iter().map(|p| p.0.drift).collect();
    let v0: Vec<f64> = pairs.iter().map(|p| p.1.drift).collect();
    (
        pairs.len(),
        stats::relative_l2_distance(&s1, &s0),
        stats::relative_l2_distance(&v1, &v0),
    )
}

/// Run the analysis with the claim's model and run parameters (`run.integrator` is replaced:
/// exact for the reference, `euler_events` for the rest). Deterministic for any thread count
/// ([`run_sweep`]).
pub fn run(base: &ModelParams, run: &RunParams, spec: &NoiseSpec) -> NoiseReport {
    let mut exact = Vec::new();
    let mut ee = Vec::new();
    let mut onsets = Vec::new();
    let mut distances = Vec::new();
    let mut runs = 0;
    let ee_run = RunParams {
        integrator: IntegratorKind::EulerEvents,
        ..*run
    };
    let exact_run = RunParams {
        integrator: IntegratorKind::Exact,
        ..*run
    };
    for &e in &spec.epsilons {
        let mut ds = vec![0.0];
        ds.extend(spec.d_ladder.iter().copied());
        let sweep = |grid: &[f64], noise: &[f64]| SweepSpec {
            epsilons: vec![e],
            a_values: grid.to_vec(),
            noise_ds: noise.to_vec(),
            f_stars: vec![F_STAR],
        };
        // the reference first: its onset places the window
        let ex = sweep(&spec.a_values, &[0.0]);
        runs += super::sweep::job_count(&exact_run, &ex);
        let reference = run_sweep(base, &exact_run, &ex, || {});
        let refs: Vec<&PointResult> = reference.iter().collect();
        let a_on = observed_onset(&refs).unwrap_or(f64::NAN);
        exact.extend(reference);
        let (lo, hi) = onset_window(a_on);
        onsets.push((e, stick_estimate(base, e), a_on, lo, hi));
        let fine = if a_on.is_finite() {
            SweepSpec::linspace(lo, hi, spec.fine_count)
        } else {
            Vec::new()
        };
        let fx = sweep(&fine, &[0.0]);
        runs += super::sweep::job_count(&exact_run, &fx);
        exact.extend(run_sweep(base, &exact_run, &fx, || {}));
        for grid in [&spec.a_values, &fine] {
            let st = sweep(grid, &ds);
            runs += super::sweep::job_count(&ee_run, &st);
            ee.extend(run_sweep(base, &ee_run, &st, || {}));
        }
        let outside = |a: f64| a < lo || a > hi;
        for (grid, name) in [(&spec.a_values, "claim_grid"), (&fine, "fine_onset")] {
            let r_exact = curve(&exact, e, 0.0, grid);
            let r_ee = curve(&ee, e, 0.0, grid);
            let windows: &[(&str, bool)] = if name == "claim_grid" {
                &[("all", false), ("outside_onset", true)]
            } else {
                &[("all", false)]
            };
            for &(wname, cut) in windows {
                let keep = |a: f64| !cut || outside(a);
                // the integrator alone
                let (n, s, v) = distance(&r_ee, &r_exact, keep);
                distances.push(Distance {
                    epsilon: e,
                    noise_d: 0.0,
                    reference: "exact".into(),
                    grid: name.into(),
                    window: wname.into(),
                    points: n,
                    snr_rel_l2: s,
                    drift_rel_l2: v,
                });
                for &d in &spec.d_ladder {
                    let c = curve(&ee, e, d, grid);
                    for (rname, reference) in [("exact", &r_exact), ("euler_events", &r_ee)] {
                        let (n, s, v) = distance(&c, reference, keep);
                        distances.push(Distance {
                            epsilon: e,
                            noise_d: d,
                            reference: rname.into(),
                            grid: name.into(),
                            window: wname.into(),
                            points: n,
                            snr_rel_l2: s,
                            drift_rel_l2: v,
                        });
                    }
                }
            }
        }
    }
    NoiseReport {
        spec: spec.clone(),
        onsets,
        exact,
        euler_events: ee,
        distances,
        runs,
    }
}

impl NoiseReport {
    /// The distance of one comparison, if computed.
    pub fn find(
        &self,
        eps: f64,
        d: f64,
        reference: &str,
        grid: &str,
        window: &str,
    ) -> Option<&Distance> {
        self.distances.iter().find(|x| {
            x.epsilon == eps
                && x.noise_d == d
                && x.reference == reference
                && x.grid == grid
                && x.window == window
        })
    }

    /// The Markdown section: the distance table and how to read it.
    pub fn markdown(&self, pre_registered: Option<f64>) -> String {
        let mut md = String::from(
            "## The ratchet's noise sensitivity (beside claim_ratchet's pre-registered check, which it does not change)\n\n",
        );
        md.push_str(&format!(
            "`claim_ratchet`'s check `noise_close_to_deterministic` compares SNR(A_x) at D = 1e-3 (Euler-Maruyama with located switches) with D = 0 (exact solution) by their relative L2 distance over A_x = 0..40 at F* = 1 (pass <= 0.25, fail > 0.5){}. Here: the same integrator at D = 0, the D ladder {:?}, a fine grid of {} points across the onset window |A_x - A_on| <= {} A_on (A_on: the onset of drift of the D = 0 exact curve on the claim's grid, by the claim's no-drift test), and the distance without that window. {} runs of the claim's run parameters.\n\n",
            pre_registered.map_or(String::new(), |v| format!("; its committed value is {v:.3}")),
            self.spec.d_ladder,
            self.spec.fine_count,
            ONSET_HALF_WIDTH,
            self.runs
        ));
        for &(e, a, on, lo, hi) in &self.onsets {
            md.push_str(&format!(
                "eps = {e}: onset of the D = 0 drift A_on = {on:.3} (the linear stick estimate A_th = {a:.3} lies below it, where the D = 0 curve has no drift), onset window [{lo:.3}, {hi:.3}].\n\n"
            ));
            md.push_str("| D | against D = 0 exact: all A | outside the onset window | fine onset grid | against D = 0 euler_events: all A | outside the onset window | fine onset grid |\n|---|---|---|---|---|---|---|\n");
            let mut ds = vec![0.0];
            ds.extend(self.spec.d_ladder.iter().copied());
            for d in ds {
                let cell = |r: &str, g: &str, w: &str| {
                    let f = |v: f64| {
                        if v != 0.0 && v.abs() < 1e-3 {
                            format!("{v:.1e}")
                        } else {
                            format!("{v:.3}")
                        }
                    };
                    self.find(e, d, r, g, w).map_or("-".into(), |x| {
                        format!("{} (drift {})", f(x.snr_rel_l2), f(x.drift_rel_l2))
                    })
                };
                let same = if d == 0.0 {
                    ["0 (itself)".to_string(), "0".into(), "0".into()]
                } else {
                    [
                        cell("euler_events", "claim_grid", "all"),
                        cell("euler_events", "claim_grid", "outside_onset"),
                        cell("euler_events", "fine_onset", "all"),
                    ]
                };
                md.push_str(&format!(
                    "| {} | {} | {} | {} | {} | {} | {} |\n",
                    if d == 0.0 {
                        "0 (euler_events)".to_string()
                    } else {
                        format!("{d:e}")
                    },
                    cell("exact", "claim_grid", "all"),
                    cell("exact", "claim_grid", "outside_onset"),
                    cell("exact", "fine_onset", "all"),
                    same[0],
                    same[1],
                    same[2]
                ));
            }
            md.push('\n');
        }
        md.push_str("Cells: relative L2 distance of the SNR curves (of the drift curves in brackets). The row D = 0 is the integrator change alone. ![ratchet_noise.png](ratchet_noise.png)\n");
        md
    }
}

/// Write `ratchet_noise.json` (the whole report), `ratchet_noise.csv` (every curve point) and
/// `ratchet_noise.png` (SNR curves of the first `eps` on the claim's grid and across the onset,
/// and the distances against `D`) into `dir`.
pub fn write(dir: &std::path::Path, r: &NoiseReport) -> Result<(), super::report::ClaimError> {
    use crate::util::plot::{palette, save_panels_png, Figure, Series};
    crate::util::fs::write_json_atomic(&dir.join("ratchet_noise.json"), r)?;
    let mut rows = Vec::new();
    for (name, set) in [("exact", &r.exact), ("euler_events", &r.euler_events)] {
        for p in set.iter() {
            rows.push(vec![
                name.to_string(),
                p.epsilon.to_string(),
                p.a_x.to_string(),
                p.noise_d.to_string(),
                p.drift.to_string(),
                p.drift_stderr.to_string(),
                p.snr.to_string(),
                p.realizations.to_string(),
            ]);
        }
    }
    crate::util::fs::write_csv_atomic(
        &dir.join("ratchet_noise.csv"),
        &[
            "integrator",
            "epsilon",
            "a_x",
            "noise_d",
            "drift",
            "drift_stderr",
            "snr",
            "realizations",
        ],
        &rows,
    )?;
    let Some(&(e, _, _, lo, hi)) = r.onsets.first() else {
        return Ok(());
    };
    let mut panels = Vec::new();
    for (title, in_grid) in [
        (
            "claim grid",
            &(|a: f64| r.spec.a_values.contains(&a)) as &dyn Fn(f64) -> bool,
        ),
        (
            "across the onset window",
            &(|a: f64| a >= lo && a <= hi && !r.spec.a_values.contains(&a)) as &dyn Fn(f64) -> bool,
        ),
    ] {
        let mut fig = Figure::new(
            format!("SNR of dx_u/dt, eps = {e}, F* = 1: {title}"),
            "A_x",
            "SNR",
        );
        let mut add = |label: String, set: &[PointResult], d: f64, k: usize| {
            let mut pts: Vec<(f64, f64)> = set
                .iter()
                .filter(|p| p.epsilon == e && p.noise_d == d && in_grid(p.a_x))
                .map(|p| (p.a_x, p.snr))
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            fig.series
                .push(Series::line(label, pts).with_color(palette(k)));
        };
        add("D = 0, exact".into(), &r.exact, 0.0, 0);
        add("D = 0, euler_events".into(), &r.euler_events, 0.0, 1);
        for (k, &d) in r.spec.d_ladder.iter().enumerate() {
            add(format!("D = {d:e}"), &r.euler_events, d, k + 2);
        }
        panels.push(fig);
    }
    let mut fig = Figure::new(
        format!("SNR distance from D = 0, eps = {e}, claim grid"),
        "D",
        "relative L2 distance",
    )
    .log_axes(true, true);
    for (k, (rf, w)) in [
        ("exact", "all"),
        ("exact", "outside_onset"),
        ("euler_events", "all"),
        ("euler_events", "outside_onset"),
    ]
    .iter()
    .enumerate()
    {
        let pts: Vec<(f64, f64)> = r
            .spec
            .d_ladder
            .iter()
            .filter_map(|&d| r.find(e, d, rf, "claim_grid", w).map(|x| (d, x.snr_rel_l2)))
            .collect();
        fig = fig
            .with(Series::line_scatter(format!("against {rf}, {w}"), pts).with_color(palette(k)));
    }
    fig.h_lines.extend([0.25, 0.5]);
    panels.push(fig);
    save_panels_png(&panels, 3, &dir.join("ratchet_noise.png"), 1800, 550)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(a: f64, drift: f64) -> PointResult {
        PointResult {
            epsilon: 0.5,
            a_x: a,
            noise_d: 0.0,
            f_star: 1.0,
            drift,
            drift_stderr: 0.0,
            snr: 0.0,
            slips: 0.0,
            realizations: 1,
        }
    }

    #[test]
    fn the_onset_and_its_window() {
        let a = stick_estimate(&ModelParams::default(), 0.5);
        // c = k (1 + 0.5) / gamma = 1.5, omega = 4 pi: A_th = sqrt(c^2 + omega^2) / c
        let w = 4.0 * std::f64::consts::PI;
        assert!((a - (1.5f64.powi(2) + w * w).sqrt() / 1.5).abs() < 1e-9);
        let c = [
            point(13.0, 0.1),
            point(12.0, 0.0),
            point(12.5, 1e-3),
            point(14.0, -0.2),
        ];
        let refs: Vec<&PointResult> = c.iter().collect();
        // 12.5 drifts less than v_tol = 2e-3: the onset is between 12.5 and 13
        assert_eq!(observed_onset(&refs), Some(12.75));
        assert_eq!(observed_onset(&refs[1..3]), None);
        assert_eq!(onset_window(12.0), (9.0, 15.0));
    }

    #[test]
    fn a_small_analysis_compares_what_it_names() {
        let spec = NoiseSpec {
            epsilons: vec![0.5],
            a_values: vec![2.0, 14.0, 30.0],
            d_ladder: vec![1e-3],
            fine_count: 3,
        };
        let run = RunParams {
            t_total: 20.0,
            t_transient: 5.0,
            realizations: 2,
            ..RunParams::default()
        };
        let r = super::run(&ModelParams::default(), &run, &spec);
        // exact: 3 + 3 points; euler_events: D = 0 once, D = 1e-3 twice per point
        assert_eq!(r.runs, 6 + 3 * 3 * 2);
        let (_, _, on, lo, hi) = r.onsets[0];
        assert!(on > 2.0 && on <= 14.0, "{:?}", r.onsets);
        let outside = spec.a_values.iter().filter(|&&a| a < lo || a > hi).count();
        let all = r
            .find(0.5, 1e-3, "exact", "claim_grid", "all")
            .expect("all");
        let out = r
            .find(0.5, 1e-3, "exact", "claim_grid", "outside_onset")
            .expect("outside");
        assert_eq!((all.points, out.points), (3, outside));
        let integ = r
            .find(0.5, 0.0, "exact", "claim_grid", "all")
            .expect("integrator");
        assert!(integ.snr_rel_l2.is_finite());
        assert!(r
            .find(0.5, 1e-3, "euler_events", "fine_onset", "all")
            .is_some());
        assert!(r.markdown(Some(0.741)).contains("0.741"));
    }
}
