//! The `drift crosscheck` report: our engine and LAMMPS (`lmp`) from the identical settled
//! state, compared step by step over a trajectory (largest position, velocity and angular
//! velocity difference, first step over 1e-9 m), against the one-ulp self-divergence controls
//! that show where chaos takes over, and, with `stats`, in their long-run statistics with
//! block standard errors (optionally beside LIGGGHTS). Writes `crosscheck.json` and
//! `position_diff.png`; the checks themselves are [`super::crosscheck`].

use super::crosscheck as xc;
use crate::util::error::{RunError, SceneError};
use std::path::PathBuf;

/// What `drift crosscheck` compares, and where it writes.
#[derive(Debug, Clone, PartialEq)]
pub struct CrosscheckConfig {
    /// Scene file (TOML).
    pub scene: PathBuf,
    /// Trajectory horizon in steps.
    pub steps: u64,
    /// Compare every this many steps.
    pub every: u64,
    /// Output directory (LAMMPS runs in its `lammps_trajectory` and `lammps_stats`
    /// subdirectories, removed afterwards unless `keep_lammps`).
    pub out: PathBuf,
    /// Also compare statistics over a long run.
    pub stats: bool,
    /// Length of the statistics run, steps (the scene's duration when `None`).
    pub stats_steps: Option<u64>,
    /// Sampling interval of the statistics, steps (the scene's sample interval when `None`).
    pub stats_every: Option<u64>,
    /// Number of blocks of the block-averaged standard errors.
    pub blocks: usize,
    /// With `stats`, also run LIGGGHTS from the same state (reported, not bounded).
    pub liggghts: bool,
    /// Further one-ulp controls, each perturbing another grain.
    pub controls: usize,
    /// Keep LAMMPS's working directories.
    pub keep_lammps: bool,
    /// Build even if dt exceeds the stability estimate.
    pub force: bool,
}

/// Run the cross-check of `a.scene` and write `crosscheck.json` and `position_diff.png` into
/// `a.out`; the console report goes to `say` line by line, progress to stderr.
pub fn crosscheck(a: &CrosscheckConfig, mut say: impl FnMut(String)) -> Result<(), RunError> {
    let file = a.scene.display().to_string();
    if a.every == 0 {
        return Err(SceneError::invalid(&file, "--every", 0, "must be >= 1 step").into());
    }
    if a.steps == 0 {
        return Err(SceneError::invalid(&file, "--steps", 0, "must be >= 1 step").into());
    }
    if !xc::lammps_available() {
        return Err(RunError::Io {
            file: "lmp".into(),
            message: "cannot start LAMMPS (`lmp -h` failed); install Debian's lammps package"
                .into(),
        });
    }
    eprintln!("building {file} ...");
    let (s, sim) = crate::build::build_file(&a.scene, &file, a.force)?;
    let state = sim.state.clone();
    drop(sim);
    std::fs::create_dir_all(&a.out).map_err(|e| RunError::io(&a.out, e))?;
    let dt = s.dt();
    eprintln!(
        "trajectory: {} grains, {} steps, compared every {}",
        state.len(),
        a.steps,
        a.every
    );
    let t0 = std::time::Instant::now();
    let traj = xc::trajectory(
        &s,
        &state,
        a.steps,
        a.every,
        &a.out.join("lammps_trajectory"),
    )?;
    let t_traj = t0.elapsed().as_secs_f64();
    let t0 = std::time::Instant::now();
    let own = xc::self_divergence(&s, &state, a.steps, a.every)?;
    let t_self = t0.elapsed().as_secs_f64();
    let chaos = xc::chaos_check(&traj, &own, dt);
    // the spread of the self-divergence horizon over which grain is perturbed
    let n = state.len();
    let mut spread = Vec::new();
    for c in 1..=a.controls.min(n.saturating_sub(1)) {
        let k = c * n / (a.controls.min(n.saturating_sub(1)) + 1);
        let d = xc::self_divergence_of(&s, &state, k, a.steps, a.every)?;
        spread.push(serde_json::json!({
            "perturbed_grain": d.perturbed_grain,
            "first_step_over_1e-10_m": d.first_step_over_1e10,
            "growth_rate_per_s": xc::growth_rate(&d.position_diff_series, dt, xc::GROWTH_BAND.0, xc::GROWTH_BAND.1),
        }));
    }
    let horizons: Vec<u64> = spread
        .iter()
        .filter_map(|v| v["first_step_over_1e-10_m"].as_u64())
        .chain(own.first_step_over_1e10)
        .collect();
    let fmt_step = |x: Option<u64>| match x {
        Some(k) => format!("{k} (t = {:.4e} s)", k as f64 * dt),
        None => format!("none within {} steps", a.steps),
    };
    say(format!("scene: {file} ({} grains)", state.len()));
    say(format!(
        "ours vs LAMMPS, {} steps: max |dx| = {:.3e} m, max |dv| = {:.3e} m/s, max |dw| = {:.3e} rad/s",
        a.steps, traj.max_position_diff, traj.max_velocity_diff, traj.max_angular_velocity_diff
    ));
    say(format!(
        "first step over 1e-9 m: {}",
        fmt_step(traj.first_step_over_threshold)
    ));
    say(format!(
        "first step over 1e-10 m: ours vs LAMMPS {}; ours vs ours (grain {} x + 1 ulp) {}",
        fmt_step(chaos.lammps_first_step_over_1e10),
        own.perturbed_grain,
        fmt_step(chaos.self_first_step_over_1e10)
    ));
    let rate = |r: Option<f64>| r.map_or("n/a".to_string(), |r| format!("{r:.1} 1/s"));
    say(format!(
        "growth rate of ln|dx| over [{:e}, {:e}] m: ours vs LAMMPS {}, ours vs ours {}",
        xc::GROWTH_BAND.0,
        xc::GROWTH_BAND.1,
        rate(chaos.lammps_growth_rate),
        rate(chaos.self_growth_rate)
    ));
    say(format!(
        "agreement with LAMMPS within 1e-10 m up to the self-divergence horizon: {} (largest difference before it {:.3e} m)",
        if chaos.agreement_holds { "yes" } else { "NO" },
        chaos.lammps_max_diff_before_self_horizon
    ));
    if !horizons.is_empty() {
        let (lo, hi) = (
            horizons.iter().min().copied().unwrap_or(0),
            horizons.iter().max().copied().unwrap_or(0),
        );
        say(format!(
            "self-divergence horizon over {} one-ulp controls (different perturbed grains): steps {lo} to {hi}; ours vs LAMMPS {}",
            horizons.len(),
            fmt_step(chaos.lammps_first_step_over_1e10)
        ));
    }
    let mut stats_json = serde_json::Value::Null;
    if a.stats {
        let n = a.stats_steps.unwrap_or(s.steps());
        let k = match a.stats_every {
            Some(k) => k,
            None => s.output().sample_every.unwrap_or(100),
        };
        if k == 0 {
            return Err(SceneError::invalid(&file, "--stats-every", 0, "must be >= 1 step").into());
        }
        eprintln!(
            "statistics: {n} steps sampled every {k}, {} blocks",
            a.blocks
        );
        let t0 = std::time::Instant::now();
        let ours = xc::our_samples(&s, &state, &file, n, k)?;
        let t_ours = t0.elapsed().as_secs_f64();
        let t0 = std::time::Instant::now();
        let lmp = xc::lammps_samples(&s, &state, &file, n, k, &a.out.join("lammps_stats"))?;
        let t_lmp = t0.elapsed().as_secs_f64();
        if ours.step != lmp.step {
            return Err(RunError::Io {
                file: a.out.join("lammps_stats/stats.txt").display().to_string(),
                message: format!(
                    "LAMMPS sampled {} steps, ours {}: the sample steps differ",
                    lmp.step.len(),
                    ours.step.len()
                ),
            });
        }
        // the realisation-to-realisation control: ours from the one-ulp perturbed state
        let t0 = std::time::Instant::now();
        let ours_ulp = xc::our_samples(&s, &xc::perturb_one_ulp(&state), &file, n, k)?;
        let t_ulp = t0.elapsed().as_secs_f64();
        let rows = xc::compare_stats(&ours, &lmp, a.blocks);
        let self_rows = xc::compare_stats(&ours, &ours_ulp, a.blocks);
        let block_len = ours.step.len() / a.blocks.max(2);
        say(format!(
            "statistics over {n} steps ({:.4} s), {} samples every {k} steps, {} blocks of {block_len} samples ({:.4} s):",
            n as f64 * dt,
            ours.step.len(),
            a.blocks.max(2),
            block_len as f64 * k as f64 * dt
        ));
        say(format!(
            "{:<68} {:>24} {:>24} {:>9} {:>6}",
            "statistic", "ours", "LAMMPS", "rel diff", "agree"
        ));
        for r in &rows {
            say(format!(
                "{:<68} {:>24} {:>24} {:>8.2}% {:>6}",
                format!("{} [{}]", r.name, r.unit),
                format!("{:.4e} ± {:.1e}", r.ours.mean, r.ours.stderr),
                format!("{:.4e} ± {:.1e}", r.lammps.mean, r.lammps.stderr),
                100.0 * r.relative_difference,
                if r.agree { "yes" } else { "NO" }
            ));
        }
        say("control: ours against ours from the one-ulp perturbed state (another realisation of the same dynamics):".into());
        for r in &self_rows {
            say(format!(
                "{:<68} {:>24} {:>24} {:>8.2}% {:>6}",
                format!("{} [{}]", r.name, r.unit),
                format!("{:.4e} ± {:.1e}", r.ours.mean, r.ours.stderr),
                format!("{:.4e} ± {:.1e}", r.lammps.mean, r.lammps.stderr),
                100.0 * r.relative_difference,
                if r.agree { "yes" } else { "NO" }
            ));
        }
        let mut liggghts_json = serde_json::Value::Null;
        if a.liggghts {
            let t0 = std::time::Instant::now();
            let lig = crate::interop::liggghts::samples(
                &s,
                &state,
                &file,
                n,
                k,
                &a.out.join("liggghts_stats"),
            )?;
            let t_lig = t0.elapsed().as_secs_f64();
            if lig.step != ours.step {
                return Err(RunError::Io {
                    file: a.out.join("liggghts_stats").display().to_string(),
                    message: format!(
                        "LIGGGHTS dumped {} samples, ours {}: the sample steps differ",
                        lig.step.len(),
                        ours.step.len()
                    ),
                });
            }
            let lrows: Vec<xc::StatRow> = xc::compare_stats(&ours, &lig, a.blocks)
                .into_iter()
                .take(2)
                .collect();
            say("LIGGGHTS (reported, not bounded):".into());
            for r in &lrows {
                say(format!(
                    "{:<68} {:>24} {:>24} {:>8.2}%",
                    format!("{} [{}]", r.name, r.unit),
                    format!("{:.4e} ± {:.1e}", r.ours.mean, r.ours.stderr),
                    format!("{:.4e} ± {:.1e}", r.lammps.mean, r.lammps.stderr),
                    100.0 * r.relative_difference
                ));
            }
            liggghts_json = serde_json::json!({
                "note": "column `lammps` of each row holds LIGGGHTS here; reported, not bounded \
                         (LIGGGHTS's Coulomb cap and torque levers differ from LAMMPS's, DESIGN \
                         section 4); `agree` uses the LAMMPS criterion for reference only",
                "rows": lrows,
                "liggghts_wall_seconds": t_lig,
            });
        }
        stats_json = serde_json::json!({
            "liggghts": liggghts_json,
            "steps": n,
            "seconds": n as f64 * dt,
            "sample_every_steps": k,
            "samples": ours.step.len(),
            "blocks": a.blocks.max(2),
            "block_length_samples": block_len,
            "block_length_seconds": block_len as f64 * k as f64 * dt,
            "criterion": format!(
                "agree = relative difference <= {} or |ours - lammps| <= sqrt(se_ours^2 + se_lammps^2) (one sigma)",
                xc::STAT_RELATIVE_TOLERANCE
            ),
            "definitions": {
                "variance of Vx_cm": "mean over samples of (vx_cm - mean vx_cm)^2; LAMMPS: vcm(all,x)",
                "mean kinetic energy": "translational, sum m v^2 / 2; LAMMPS: compute ke",
                "mean coordination number": "2 x grain-grain contacts (overlap > 0) / N; LAMMPS: compute contact/atom summed / N",
                "bottom plate forces": "total force of the bottom plate on the grains at the sampled step: normal = component along the plate normal, tangential = magnitude of the in-plane total; LAMMPS: fix wall/gran ... contacts, per-atom forces reduced with compute reduce sum"
            },
            "rows": rows,
            "self_control": {
                "what": "ours against ours started from the one-ulp perturbed state: the spread between two realisations of the same dynamics (the `lammps` fields hold the perturbed run)",
                "rows": self_rows,
            },
            "wall_seconds": { "ours": t_ours, "lammps": t_lmp, "ours_one_ulp": t_ulp },
        });
    }
    let series: Vec<serde_json::Value> = traj
        .position_diff_series
        .iter()
        .zip(&own.position_diff_series)
        .map(|(l, o)| serde_json::json!([l.0, l.1, o.1]))
        .collect();
    let doc = serde_json::json!({
        "scene": file,
        "scene_hash": s.hash(),
        "grains": state.len(),
        "dt": dt,
        "initial_state_digest": state.digest(),
        "trajectory": {
            "steps": a.steps,
            "every": a.every,
            "max_position_diff_m": traj.max_position_diff,
            "max_velocity_diff_m_per_s": traj.max_velocity_diff,
            "max_angular_velocity_diff_rad_per_s": traj.max_angular_velocity_diff,
            "first_step_over_1e-9_m": traj.first_step_over_threshold,
            "first_step_over_1e-10_m": chaos.lammps_first_step_over_1e10,
            "wall_seconds": t_traj,
        },
        "self_divergence": {
            "perturbed_grain": own.perturbed_grain,
            "x_before": own.x_before,
            "x_after": own.x_after,
            "first_step_over_1e-10_m": own.first_step_over_1e10,
            "first_step_over_1e-9_m": own.first_step_over_1e9,
            "wall_seconds": t_self,
        },
        "chaos": chaos,
        "self_divergence_controls": {
            "what": "further one-ulp controls, each perturbing the x of another grain: the spread of the self-divergence horizon",
            "controls": spread,
            "first_step_over_1e-10_m_min": horizons.iter().min(),
            "first_step_over_1e-10_m_max": horizons.iter().max(),
        },
        "position_diff_series_columns": ["step", "ours_vs_lammps_m", "ours_vs_ours_1ulp_m"],
        "position_diff_series": series,
        "statistics": stats_json,
        "lammps": "Debian lmp (GRANULAR package); deck from granular_drift::interop::lammps",
    });
    let json = serde_json::to_string_pretty(&doc).map_err(|e| RunError::Io {
        file: "crosscheck.json".into(),
        message: e.to_string(),
    })?;
    let json_path = a.out.join("crosscheck.json");
    crate::util::fs::write_atomic(&json_path, json.as_bytes())
        .map_err(|e| RunError::io(&json_path, e))?;
    plot_divergence(&traj, &own, dt, &a.out.join("position_diff.png"))?;
    if !a.keep_lammps {
        for d in ["lammps_trajectory", "lammps_stats", "liggghts_stats"] {
            let _ = std::fs::remove_dir_all(a.out.join(d));
        }
    }
    say(format!(
        "wrote {}/crosscheck.json and position_diff.png",
        a.out.display()
    ));
    Ok(())
}

/// `position_diff.png`: the largest position difference against time (log axis), ours
/// against LAMMPS and ours against the one-ulp control, with the 1e-10 and 1e-9 m lines.
fn plot_divergence(
    traj: &xc::TrajectoryCheck,
    own: &xc::SelfDivergence,
    dt: f64,
    path: &std::path::Path,
) -> Result<(), RunError> {
    use crate::util::plot::{palette, save_png, Figure, Series};
    let pts = |s: &[(u64, f64)]| -> Vec<(f64, f64)> {
        s.iter()
            .filter(|p| p.1 > 0.0)
            .map(|p| (p.0 as f64 * dt, p.1))
            .collect()
    };
    let mut f = Figure::new(
        "largest position difference (zero differences not shown)",
        "t (s)",
        "max |dx| (m)",
    )
    .log_axes(false, true)
    .with(Series::line("ours vs LAMMPS", pts(&traj.position_diff_series)).with_color(palette(0)))
    .with(
        Series::line(
            format!("ours vs ours, grain {} x + 1 ulp", own.perturbed_grain),
            pts(&own.position_diff_series),
        )
        .with_color(palette(1)),
    );
    f.h_lines = vec![1e-10, 1e-9];
    f.x_range = Some((0.0, traj.steps as f64 * dt));
    f.legend = plotters::prelude::SeriesLabelPosition::LowerRight;
    save_png(&f, path, 1000, 650).map_err(|e| RunError::Io {
        file: path.display().to_string(),
        message: e.to_string(),
    })
}
