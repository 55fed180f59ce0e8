//! `drift`: the general command-line tool of granular-drift.
//!
//! * `drift check <scene>`: validate a scene and print what will run.
//! * `drift run <scene> [--out DIR] [--seed S] [--time T | --steps N] [--threads N] [--force]`
//! * `drift resume <checkpoint> [--steps N]`
//! * `drift lammps <scene> [--out DIR] [--steps N] [--every K]`
//! * `drift liggghts <scene> [--out DIR] [--steps N] [--every K]`
//! * `drift crosscheck <scene> [--steps N] [--every K] [--out DIR] [--stats] [--stats-steps M] [--liggghts]`

use clap::{Parser, Subcommand};
use granular_drift::build::{scene_info, BuildOptions, BuildProgress, BuildStage, ProgressFn};
use granular_drift::run::{install_ctrlc, RunOptions, Runner};
use granular_drift::scene::{load_scene, Scene};
use granular_drift::util::error::RunError;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

#[derive(Parser)]
#[command(
    name = "drift",
    version,
    about = "Deterministic DEM of vibrated granular packings (Hertz-Mindlin with tangential history, LAMMPS gran/hertz/history semantics)",
    long_about = "Deterministic DEM of vibrated granular packings.\n\n\
        A scene file (TOML, SI units) states the time step, duration, seed, gravity, contact laws, \
        periodic box, walls and their motion, the particles and the outputs; see README.md.\n\
        Same scene + same seed gives bit-identical results on any thread count."
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Validate a scene and print grain count, active effects, dt against t_ray and the
    /// stability estimate, and the expected memory.
    Check {
        /// Scene file (TOML).
        scene: PathBuf,
    },
    /// Run a scene: writes timeseries.csv, dump.lammpstrj (if asked), checkpoint.bin and
    /// meta.json into the output directory, and prints the final-state digest last.
    Run {
        /// Scene file (TOML).
        scene: PathBuf,
        /// Output directory.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Override run.seed.
        #[arg(long)]
        seed: Option<u64>,
        /// Override the duration, in simulated seconds.
        #[arg(long, conflicts_with = "steps")]
        time: Option<f64>,
        /// Override the duration, in steps.
        #[arg(long)]
        steps: Option<u64>,
        /// Threads inside the simulation (results are identical for any value).
        #[arg(long, default_value_t = 1)]
        threads: usize,
        /// Run even if dt exceeds the stability estimate.
        #[arg(long)]
        force: bool,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Write a LAMMPS deck (in.lammps + data.lmp) holding the scene's exact initial state
    /// (after building/settling), for `lmp -in in.lammps` in the output directory.
    Lammps {
        /// Scene file (TOML).
        scene: PathBuf,
        /// Output directory for in.lammps and data.lmp.
        #[arg(long, default_value = "lammps")]
        out: PathBuf,
        /// Steps to run (default: the scene's duration).
        #[arg(long)]
        steps: Option<u64>,
        /// Dump interval in steps (0: no dump).
        #[arg(long, default_value_t = 0)]
        every: u64,
        /// Build even if dt exceeds the stability estimate.
        #[arg(long)]
        force: bool,
    },
    /// Write a LIGGGHTS-PUBLIC 3.8 deck (in.liggghts, data.liggghts and an STL mesh per
    /// vibrating plate) holding the scene's exact initial state, with the stiffness-based Hertz
    /// model and tangential history (the paper's coefficients unchanged), for
    /// `liggghts -in in.liggghts` in the output directory. LIGGGHTS's friction cap, sliding
    /// damping, lever and mesh motion differ from LAMMPS: compare statistics, not trajectories.
    Liggghts {
        /// Scene file (TOML).
        scene: PathBuf,
        /// Output directory.
        #[arg(long, default_value = "liggghts")]
        out: PathBuf,
        /// Steps to run (default: the scene's duration).
        #[arg(long)]
        steps: Option<u64>,
        /// Dump and centre-of-mass interval in steps (0: neither).
        #[arg(long, default_value_t = 0)]
        every: u64,
        /// Build even if dt exceeds the stability estimate.
        #[arg(long)]
        force: bool,
    },
    /// Run our engine and LAMMPS (`lmp`) from the identical (settled) initial state and compare:
    /// largest position/velocity difference, first step over 1e-9 m, the one-ulp self-divergence
    /// control, and with --stats the long-run statistics with block standard errors. Writes
    /// crosscheck.json and position_diff.png into the output directory.
    Crosscheck(CrosscheckArgs),
    /// Continue a run from its checkpoint, bit-identically, in the checkpoint's directory.
    Resume {
        /// checkpoint.bin written by `drift run`.
        checkpoint: PathBuf,
        /// Run this many more steps instead of up to the planned end.
        #[arg(long)]
        steps: Option<u64>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match real_main(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            match e {
                RunError::Interrupted { .. } | RunError::BuildInterrupted { .. } => {
                    ExitCode::from(130)
                }
                _ => ExitCode::from(1),
            }
        }
    }
}

fn real_main(cli: Cli) -> Result<(), RunError> {
    match cli.cmd {
        Cmd::Check { scene } => {
            let s = load_scene(&scene)?;
            let opts = BuildOptions {
                base_dir: scene.parent().map(|p| p.to_path_buf()),
                ..BuildOptions::default()
            };
            let i = scene_info(&s, &opts)?;
            println!("scene: {}", scene.display());
            println!("grains: {}", i.grains);
            println!(
                "steps: {} (dt = {:.4e} s, {:.4e} s simulated)",
                i.steps,
                i.dt,
                i.steps as f64 * i.dt
            );
            match i.t_ray {
                Some(t) => println!(
                    "dt / t_ray: {:.4} (t_ray = {:.4e} s for the smallest grain)",
                    i.dt / t,
                    t
                ),
                None => println!("dt / t_ray: n/a (give grains.young and grains.poisson)"),
            }
            let verdict = if i.dt <= i.dt_stability {
                "ok"
            } else {
                "ABOVE: refused unless --force"
            };
            println!(
                "dt / stability estimate: {:.4} ({verdict}; estimate {:.4e} s)",
                i.dt / i.dt_stability,
                i.dt_stability
            );
            println!("active effects:");
            for e in &i.effects {
                println!("  - {e}");
            }
            let b = i.expected_bytes;
            println!(
                "expected memory: {:.1} kB ({} B per grain)",
                b as f64 / 1024.0,
                b / i.grains.max(1)
            );
            if s.dt() > i.dt_stability {
                return Err(granular_drift::util::error::SceneError::invalid(
                    &scene.display().to_string(),
                    "run.dt",
                    s.dt(),
                    format!("must be <= the stability estimate {:.4e} s (pass --force to `drift run` to run anyway)", i.dt_stability),
                )
                .into());
            }
            Ok(())
        }
        Cmd::Run {
            scene,
            out,
            seed,
            time,
            steps,
            threads,
            force,
            quiet,
        } => {
            let file = scene.display().to_string();
            let mut s = Scene::from_file(&scene)?;
            if let Some(seed) = seed {
                s.run.seed = seed;
            }
            if let Some(t) = time {
                if !(t >= 0.0 && t.is_finite()) {
                    return Err(granular_drift::util::error::SceneError::invalid(
                        &file,
                        "--time",
                        t,
                        "must be >= 0 s",
                    )
                    .into());
                }
                s.run.duration = granular_drift::scene::Duration {
                    steps: None,
                    seconds: Some(t),
                };
            }
            if let Some(n) = steps {
                s.run.duration = granular_drift::scene::Duration {
                    steps: Some(n),
                    seconds: None,
                };
            }
            let cancel = install_ctrlc_with_cancel();
            let opts = RunOptions {
                out_dir: out.clone(),
                build: BuildOptions {
                    threads,
                    force,
                    base_dir: scene.parent().map(|p| p.to_path_buf()),
                    cancel: Some(cancel),
                    progress: (!quiet).then(build_progress_bar),
                },
                progress: !quiet,
            };
            eprintln!("building {} ...", scene.display());
            let mut r = Runner::new(s, &file, opts)?;
            eprintln!(
                "running {} grains for {} steps into {}",
                r.sim.state.len(),
                r.end_step,
                out.display()
            );
            let sum = r.run()?;
            report(&sum);
            Ok(())
        }
        Cmd::Lammps {
            scene,
            out,
            steps,
            every,
            force,
        } => {
            let file = scene.display().to_string();
            let (d, grains) =
                granular_drift::interop::lammps::scene_deck(&scene, &file, steps, every, force)?;
            std::fs::create_dir_all(&out).map_err(|e| RunError::io(&out, e))?;
            granular_drift::run::write_atomic(&out.join("in.lammps"), d.input.as_bytes())?;
            granular_drift::run::write_atomic(&out.join("data.lmp"), d.data.as_bytes())?;
            println!(
                "wrote {}/in.lammps and data.lmp ({grains} grains)",
                out.display()
            );
            Ok(())
        }
        Cmd::Liggghts {
            scene,
            out,
            steps,
            every,
            force,
        } => {
            let file = scene.display().to_string();
            let (d, grains) =
                granular_drift::interop::liggghts::scene_deck(&scene, &file, steps, every, force)?;
            granular_drift::interop::liggghts::write_deck(&d, &out)?;
            let meshes: Vec<&str> = d.meshes.iter().map(|m| m.0.as_str()).collect();
            println!(
                "wrote {}/{} and {}{}{} ({grains} grains)",
                out.display(),
                granular_drift::interop::liggghts::INPUT_FILE,
                granular_drift::interop::liggghts::DATA_FILE,
                if meshes.is_empty() { "" } else { ", " },
                meshes.join(", ")
            );
            Ok(())
        }
        Cmd::Crosscheck(args) => crosscheck_cmd(args),
        Cmd::Resume {
            checkpoint,
            steps,
            quiet,
        } => {
            install_ctrlc();
            let mut r = Runner::resume(&checkpoint, steps, !quiet)?;
            eprintln!("resuming at step {} up to step {}", r.sim.step, r.end_step);
            let sum = r.run()?;
            report(&sum);
            Ok(())
        }
    }
}

/// Ctrl-C sets the run loop's flag ([`granular_drift::run::INTERRUPTED`]: checkpoint and stop)
/// and the returned cancel flag of the build (the pour or the settling stops, nothing written).
fn install_ctrlc_with_cancel() -> Arc<AtomicBool> {
    let cancel = Arc::new(AtomicBool::new(false));
    let flag = cancel.clone();
    let _ = ctrlc::set_handler(move || {
        granular_drift::run::INTERRUPTED.store(true, Ordering::SeqCst);
        flag.store(true, Ordering::SeqCst);
    });
    cancel
}

/// A progress bar on stderr for the pour and the settling.
fn build_progress_bar() -> ProgressFn {
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg} [{elapsed_precise}] {bar:40} {pos}/{len} ({per_sec}, eta {eta})",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let stage: Mutex<Option<BuildStage>> = Mutex::new(None);
    Arc::new(move |p: BuildProgress| {
        let mut last = stage.lock().unwrap_or_else(|e| e.into_inner());
        if *last != Some(p.stage) {
            *last = Some(p.stage);
            bar.reset();
            bar.set_message(format!("{} ({})", p.stage.describe(), p.stage.unit()));
            bar.set_length(p.total);
        }
        bar.set_position(p.done);
        if p.stage == BuildStage::Settling && p.done >= p.total {
            bar.finish_and_clear();
        }
    })
}

fn report(s: &granular_drift::run::RunSummary) {
    println!(
        "grains: {}  steps: {}  simulated: {:.6} s  wall: {:.2} s  ({:.3e} particle-steps/s)",
        s.grains,
        s.steps,
        s.simulated_seconds,
        s.wall_seconds,
        s.grains as f64 * s.steps as f64 / s.wall_seconds.max(1e-12)
    );
    println!("final-state-digest: {}", s.final_state_digest);
}

/// Options of `drift crosscheck`.
#[derive(clap::Args)]
struct CrosscheckArgs {
    /// Scene file (TOML).
    scene: PathBuf,
    /// Trajectory horizon in steps.
    #[arg(long, default_value_t = 20000)]
    steps: u64,
    /// Compare every K steps.
    #[arg(long, default_value_t = 10)]
    every: u64,
    /// Output directory (LAMMPS runs in its `lammps_trajectory` and `lammps_stats`
    /// subdirectories, removed afterwards unless --keep-lammps).
    #[arg(long, default_value = "crosscheck")]
    out: PathBuf,
    /// Also compare statistics over a long run (the scene's duration unless --stats-steps).
    #[arg(long)]
    stats: bool,
    /// Length of the statistics run, in steps.
    #[arg(long)]
    stats_steps: Option<u64>,
    /// Sampling interval of the statistics, in steps (default: the scene's sample interval).
    #[arg(long)]
    stats_every: Option<u64>,
    /// Number of blocks of the block-averaged standard errors.
    #[arg(long, default_value_t = 20)]
    blocks: usize,
    /// With --stats, also run LIGGGHTS (Debian's `liggghts`) from the same state and report its
    /// variance of Vx_cm and mean kinetic energy beside ours (reported, not bounded: its
    /// friction cap and levers differ from LAMMPS's).
    #[arg(long)]
    liggghts: bool,
    /// Further one-ulp controls, each perturbing another grain (evenly spaced indices), to show
    /// the spread of the self-divergence horizon.
    #[arg(long, default_value_t = 8)]
    controls: usize,
    /// Keep LAMMPS's working directories (deck, data, dump, statistics, log) in the output
    /// directory instead of removing them after a successful comparison.
    #[arg(long)]
    keep_lammps: bool,
    /// Build even if dt exceeds the stability estimate.
    #[arg(long)]
    force: bool,
}

/// `drift crosscheck`.
fn crosscheck_cmd(a: CrosscheckArgs) -> Result<(), RunError> {
    use granular_drift::interop::crosscheck as xc;
    use granular_drift::util::error::SceneError;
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
    let (s, sim) = granular_drift::build::build_file(&a.scene, &file, a.force)?;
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
    println!("scene: {file} ({} grains)", state.len());
    println!(
        "ours vs LAMMPS, {} steps: max |dx| = {:.3e} m, max |dv| = {:.3e} m/s, max |dw| = {:.3e} rad/s",
        a.steps, traj.max_position_diff, traj.max_velocity_diff, traj.max_angular_velocity_diff
    );
    println!(
        "first step over 1e-9 m: {}",
        fmt_step(traj.first_step_over_threshold)
    );
    println!(
        "first step over 1e-10 m: ours vs LAMMPS {}; ours vs ours (grain {} x + 1 ulp) {}",
        fmt_step(chaos.lammps_first_step_over_1e10),
        own.perturbed_grain,
        fmt_step(chaos.self_first_step_over_1e10)
    );
    let rate = |r: Option<f64>| r.map_or("n/a".to_string(), |r| format!("{r:.1} 1/s"));
    println!(
        "growth rate of ln|dx| over [{:e}, {:e}] m: ours vs LAMMPS {}, ours vs ours {}",
        xc::GROWTH_BAND.0,
        xc::GROWTH_BAND.1,
        rate(chaos.lammps_growth_rate),
        rate(chaos.self_growth_rate)
    );
    println!(
        "agreement with LAMMPS within 1e-10 m up to the self-divergence horizon: {} (largest difference before it {:.3e} m)",
        if chaos.agreement_holds { "yes" } else { "NO" },
        chaos.lammps_max_diff_before_self_horizon
    );
    if !horizons.is_empty() {
        let (lo, hi) = (
            horizons.iter().min().copied().unwrap_or(0),
            horizons.iter().max().copied().unwrap_or(0),
        );
        println!(
            "self-divergence horizon over {} one-ulp controls (different perturbed grains): steps {lo} to {hi}; ours vs LAMMPS {}",
            horizons.len(),
            fmt_step(chaos.lammps_first_step_over_1e10)
        );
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
        println!(
            "statistics over {n} steps ({:.4} s), {} samples every {k} steps, {} blocks of {block_len} samples ({:.4} s):",
            n as f64 * dt,
            ours.step.len(),
            a.blocks.max(2),
            block_len as f64 * k as f64 * dt
        );
        println!(
            "{:<68} {:>24} {:>24} {:>9} {:>6}",
            "statistic", "ours", "LAMMPS", "rel diff", "agree"
        );
        for r in &rows {
            println!(
                "{:<68} {:>24} {:>24} {:>8.2}% {:>6}",
                format!("{} [{}]", r.name, r.unit),
                format!("{:.4e} ± {:.1e}", r.ours.mean, r.ours.stderr),
                format!("{:.4e} ± {:.1e}", r.lammps.mean, r.lammps.stderr),
                100.0 * r.relative_difference,
                if r.agree { "yes" } else { "NO" }
            );
        }
        println!("control: ours against ours from the one-ulp perturbed state (another realisation of the same dynamics):");
        for r in &self_rows {
            println!(
                "{:<68} {:>24} {:>24} {:>8.2}% {:>6}",
                format!("{} [{}]", r.name, r.unit),
                format!("{:.4e} ± {:.1e}", r.ours.mean, r.ours.stderr),
                format!("{:.4e} ± {:.1e}", r.lammps.mean, r.lammps.stderr),
                100.0 * r.relative_difference,
                if r.agree { "yes" } else { "NO" }
            );
        }
        let mut liggghts_json = serde_json::Value::Null;
        if a.liggghts {
            let t0 = std::time::Instant::now();
            let lig = granular_drift::interop::liggghts::samples(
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
            println!("LIGGGHTS (reported, not bounded):");
            for r in &lrows {
                println!(
                    "{:<68} {:>24} {:>24} {:>8.2}%",
                    format!("{} [{}]", r.name, r.unit),
                    format!("{:.4e} ± {:.1e}", r.ours.mean, r.ours.stderr),
                    format!("{:.4e} ± {:.1e}", r.lammps.mean, r.lammps.stderr),
                    100.0 * r.relative_difference
                );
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
    granular_drift::run::write_atomic(&a.out.join("crosscheck.json"), json.as_bytes())?;
    plot_divergence(&traj, &own, dt, &a.out.join("position_diff.png"))?;
    if !a.keep_lammps {
        for d in ["lammps_trajectory", "lammps_stats", "liggghts_stats"] {
            let _ = std::fs::remove_dir_all(a.out.join(d));
        }
    }
    println!(
        "wrote {}/crosscheck.json and position_diff.png",
        a.out.display()
    );
    Ok(())
}

fn plot_divergence(
    traj: &granular_drift::interop::crosscheck::TrajectoryCheck,
    own: &granular_drift::interop::crosscheck::SelfDivergence,
    dt: f64,
    path: &std::path::Path,
) -> Result<(), RunError> {
    use granular_drift::util::plot::{palette, save_png, Figure, Series};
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
