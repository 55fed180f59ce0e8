//! `accuracy_cost`: what the paper's two time-saving choices cost in accuracy, against wall time.
//!
//! The choices (supplement, "Details and calibration of the simulation"): the time step
//! `dt = 0.2 t_ray` and Young's moduli softened by 10^3 (steel) and 10^2 (PMMA). Two series:
//! - **time step**: `dt / t_ray` in {0.025, 0.05, 0.1, 0.2, 0.4} at the paper's moduli;
//! - **modulus**: the paper's moduli times 1, 10, 100, 1000 (x1000 makes the steel real,
//!   ~210 GPa), each at its own `dt = 0.2 t_ray(Y)`.
//!
//! `t_ray = pi R sqrt(2 (1 + nu) rho / Y) / (0.163 nu + 0.8766)` (supplement eq. for t_ray)
//! is evaluated for the R = 2 mm grain of the table, which gives the table's 6.75e-5 s (so
//! 0.2 t_ray is the paper's dt = 1.35e-5 s); `t_ray` scales as `Y^{-1/2}`.
//!
//! **What a modulus factor `s` scales.** In the supplement `kn = (4/3) (sum (1 - nu^2)/Y)^-1`
//! and `kt = 8 (sum (2 - nu)/G)^-1` with `G = Y / (2 (1 + nu))`, so both are linear in the
//! moduli: multiplying every material's Y by `s` (steel and PMMA alike, Poisson ratios kept)
//! multiplies every `kn` and `kt` by `s`. The damping coefficients are not material constants
//! (the paper calibrated them a posteriori), so two choices are reported:
//! - `restitution-kept` (the default, used for every run of the statistical part):
//!   `gamma_n, gamma_t` times `s^{3/5}`. With LAMMPS's law
//!   `F = sqrt(R delta) (kn delta - m gamma_n v_n)` (and the same form tangentially) the
//!   substitution `t -> s^{-2/5} t`, `delta -> s^{-2/5} delta` maps the contact equations onto
//!   themselves exactly when `gamma ~ kn^{3/5}`: every restitution coefficient stays the same
//!   at every impact speed and only the contact time and overlap shrink by `s^{-2/5}`.
//!   A stiffer grain calibrated to the same dissipation, in other words.
//! - `gamma-fixed` (impact only): the table's `gamma_n, gamma_t` kept, so restitution changes
//!   with `s` (`1 - e ~ gamma kn^{-3/5}`).
//!
//! **Errors.** Impact: restitution `e = v_out / v_in` and contact time (zero crossings of the
//! overlap, interpolated linearly within the step) of one R = 2 mm steel grain hitting the
//! static plate (steel-PMMA law) head-on at 0.1 m/s, no gravity, against a converged run at
//! `dt = 0.001 t_ray` of the same modulus (time-step series) or of x1000 (modulus series).
//! Statistics: variance of Vx_cm and mean translational kinetic energy of quasi2d_random at
//! Gamma = 1.5, each packing poured and settled with the run's own laws and dt, then
//! `warm-up + T` seconds vibrated with samples every 1.35 ms after the warm-up; block standard
//! errors; errors against the finest time step (time-step series) or x1000 (modulus series),
//! with the combined standard error so that noise can be told from error.
//! The cost of a run is the wall time per simulated second of the vibrated quasi2d_random run,
//! single thread (runs execute two at a time on a pool of `--threads` threads).

use crate::build::{build, BuildOptions};
use crate::engine::{SimConfig, Simulation};
use crate::model::contact::Coeffs;
use crate::model::neighbor::BoxGeom;
use crate::model::state::State;
use crate::model::walls::{Motion, Wall};
use crate::scene::{rayleigh_time, Scene};
use crate::study::error::StudyError;
use crate::study::impact::follow_impact;
use crate::util::fs::write_atomic;
use crate::util::markdown;
use crate::util::plot::{palette, save_panels_png, Figure, Series};
use crate::util::stats::{block_average, mean, Estimate};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Time steps of the time-step series, in units of t_ray.
const DT_RATIOS: [f64; 5] = [0.025, 0.05, 0.1, 0.2, 0.4];
/// Modulus factors of the modulus series (1 = the paper's softened moduli).
const Y_FACTORS: [f64; 4] = [1.0, 10.0, 100.0, 1000.0];
/// The paper's choice: dt = 0.2 t_ray at the softened moduli.
const PAPER_DT_RATIO: f64 = 0.2;
/// Time step of the converged impact reference, in units of t_ray.
const IMPACT_REFERENCE_DT_RATIO: f64 = 0.001;
/// Radius whose Rayleigh time defines t_ray (the table's 6.75e-5 s), m.
const T_RAY_RADIUS: f64 = 2.0e-3;
/// Impact: grain radius (m) and normal speed (m/s).
const IMPACT_RADIUS: f64 = 2.0e-3;
const IMPACT_SPEED: f64 = 0.1;
/// Exponent of the damping coefficients against the modulus factor (restitution kept).
const GAMMA_EXPONENT: f64 = 0.6;
/// Sampling interval of the statistics (the scene's: 100 paper steps), s.
const SAMPLE_INTERVAL: f64 = 1.35e-3;
/// Blocks of the block standard errors.
const BLOCKS: usize = 10;
/// Cost measurement: simulated seconds per timing and timings per variant (median), run one
/// at a time after the statistics from each run's final state.
const COST_SECONDS: f64 = 0.1;
const COST_REPEATS: usize = 3;

/// One point of a series: the modulus factor and dt / t_ray.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
struct Variant {
    young_factor: f64,
    dt_over_t_ray: f64,
}

impl Variant {
    fn dt(&self, t_ray1: f64) -> f64 {
        self.dt_over_t_ray * t_ray1 / self.young_factor.sqrt()
    }
    fn key(&self) -> String {
        format!("Yx{}_dt{}", self.young_factor, self.dt_over_t_ray)
    }
}

/// Scale a law for modulus factor `s`: `kn, kt` times `s`; `gamma_n, gamma_t` times
/// `s^{3/5}` when `keep_restitution`, else unchanged.
fn scale_law(c: Coeffs, s: f64, keep_restitution: bool) -> Coeffs {
    let g = if keep_restitution {
        s.powf(GAMMA_EXPONENT)
    } else {
        1.0
    };
    Coeffs {
        kn: c.kn * s,
        kt: c.kt * s,
        gamma_n: c.gamma_n * g,
        gamma_t: c.gamma_t * g,
        mu: c.mu,
    }
}

/// Outcome of one grain-plate impact, as recorded in `accuracy_cost.json`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct PlateImpact {
    /// Normal restitution `v_out / v_in`.
    pub restitution: f64,
    /// Contact time (interpolated zero crossings of the overlap), s.
    pub contact_time: f64,
    /// Steps in contact.
    pub steps_in_contact: u64,
}

/// One grain of radius `IMPACT_RADIUS` and density `rho` hits the static plate `z = 0` (law
/// `plate`, normal part only: a head-on impact has no tangential motion) at `IMPACT_SPEED`,
/// starting `2 v dt` above it, no gravity. The overlap's zero crossings are interpolated
/// linearly between the steps that bracket them ([`follow_impact`]).
pub fn plate_impact(plate: Coeffs, rho: f64, dt: f64) -> Result<PlateImpact, StudyError> {
    let (r, v) = (IMPACT_RADIUS, IMPACT_SPEED);
    let mut st = State::default();
    st.push(
        r,
        rho,
        [0.0, 0.0, r + 2.0 * v * dt],
        [0.0, 0.0, -v],
        [0.0; 3],
    );
    let c = Coeffs {
        kt: 0.0,
        gamma_t: 0.0,
        mu: 0.0,
        ..plate
    };
    let cfg = SimConfig {
        dt,
        geom: BoxGeom {
            lo: [-0.01, -0.01, 0.0],
            hi: [0.01, 0.01, 0.01],
            periodic: [false; 3],
        },
        gravity: [0.0; 3],
        grain_grain: c,
        surfaces: Vec::new(),
        walls: vec![Wall {
            name: "plate".into(),
            axis: 2,
            sign: 1.0,
            p0: 0.0,
            motion: Motion::STATIC,
            coeffs: c,
            frictional: false,
            contact: "plate".into(),
            history: vec![],
        }],
        skin: 2e-4,
        max_overlap_fraction: 0.2,
        threads: 1,
        force_friction_kernel: false,
    };
    let mut sim = Simulation::new(st, cfg)?;
    // the contact lasts ~5e-4 s at the paper's moduli; 10x that bounds every variant
    let max_steps = (5e-3 / dt).ceil() as u64 + 10;
    let i = follow_impact(
        &mut sim,
        |s| r - s.state.pos[0][2],
        |s| s.state.vel[0][2],
        max_steps,
    )
    .map_err(|e| StudyError::Claim(format!("impact at dt = {dt:e} s: {e}")))?;
    Ok(PlateImpact {
        restitution: i.restitution,
        contact_time: i.contact_time,
        steps_in_contact: i.steps_in_contact,
    })
}

/// Samples of one statistical run.
#[derive(Debug, Clone, Serialize)]
struct StatRun {
    variant: Variant,
    seed: u64,
    dt: f64,
    steps: u64,
    /// Wall seconds of the vibrated run (warm-up included), single thread.
    wall_seconds: f64,
    /// Wall seconds per simulated second (in the pool, other runs alongside).
    wall_per_simulated_second: f64,
    var_vx: Estimate,
    ke: Estimate,
}

/// Variance of a series (mean of squared deviations from the overall mean) with the block
/// standard error of that mean.
fn variance_estimate(x: &[f64], block_len: usize) -> Estimate {
    let m = mean(x);
    let sq: Vec<f64> = x.iter().map(|v| (v - m) * (v - m)).collect();
    block_average(&sq, block_len)
}

/// Every Young's modulus of `scene` times `s` with the restitution kept: every contact law's
/// `kn, kt` times `s`, `gamma_n, gamma_t` times `s^{3/5}` (see the module's documentation),
/// the grains' `young` times `s`. The time step is left alone (the caller sets it, e.g. to
/// `0.2 t_ray(Y)`, which scales as `s^{-1/2}`). Used by `accuracy_cost`'s modulus series and by
/// `claim_robustness`'s stiffness variants.
pub fn stiffen(scene: &mut Scene, s: f64) {
    for c in scene.contacts.values_mut() {
        let k = scale_law(*c, s, true);
        c.kn = k.kn;
        c.kt = k.kt;
        c.gamma_n = k.gamma_n;
        c.gamma_t = k.gamma_t;
    }
    if let Some(y) = scene.grains.young.as_mut() {
        *y *= s;
    }
}

/// quasi2d_random with modulus factor `v.young_factor` (restitution kept), dt `dt`, run seed
/// `seed` (which also seeds the pour), no outputs.
fn stat_scene(base: &Scene, v: Variant, dt: f64, seed: u64) -> Scene {
    let mut s = base.clone();
    s.run.dt = dt;
    s.run.seed = seed;
    s.output = Default::default();
    stiffen(&mut s, v.young_factor);
    s
}

fn stat_run(
    base: &Scene,
    file: &str,
    t_ray1: f64,
    v: Variant,
    seed: u64,
    warmup: f64,
    seconds: f64,
) -> Result<(StatRun, Simulation), StudyError> {
    let err = |e: crate::util::error::RunError| StudyError::Claim(format!("{}: {e}", v.key()));
    let dt = v.dt(t_ray1);
    let scene = stat_scene(base, v, dt, seed);
    let opts = BuildOptions {
        threads: 1,
        ..BuildOptions::default()
    };
    let mut sim = build(&scene, file, &opts).map_err(err)?;
    let every = ((SAMPLE_INTERVAL / dt).round() as u64).max(1);
    let warm_steps = (warmup / dt).round() as u64;
    let samples = (seconds / (every as f64 * dt)).round() as u64;
    let t0 = Instant::now();
    sim.run(warm_steps).map_err(err)?;
    let (mut vx, mut ke) = (Vec::new(), Vec::new());
    for _ in 0..samples {
        sim.run(every).map_err(err)?;
        vx.push(crate::observe::centre_of_mass(&sim).1[0]);
        ke.push(crate::observe::kinetic_energy(&sim));
    }
    let wall = t0.elapsed().as_secs_f64();
    let steps = warm_steps + samples * every;
    let bl = (vx.len() / BLOCKS).max(1);
    Ok((
        StatRun {
            variant: v,
            seed,
            dt,
            steps,
            wall_seconds: wall,
            wall_per_simulated_second: wall / (steps as f64 * dt),
            var_vx: variance_estimate(&vx, bl),
            ke: block_average(&ke, bl),
        },
        sim,
    ))
}

/// Combine the seeds of one variant: the mean of the per-seed estimates, with the larger of
/// two standard errors: from the per-seed block errors (`sqrt(sum se^2) / n`) and, with two or
/// more seeds, from the spread of the per-seed means (`std / sqrt(n)`), which also covers the
/// packing-to-packing variation that blocks of one run cannot see.
fn combine(runs: &[&StatRun], f: fn(&StatRun) -> Estimate) -> Estimate {
    let n = runs.len() as f64;
    let means: Vec<f64> = runs.iter().map(|r| f(r).mean).collect();
    let m = mean(&means);
    let se_blocks = runs
        .iter()
        .map(|r| f(r).stderr * f(r).stderr)
        .sum::<f64>()
        .sqrt()
        / n;
    let se_seeds = if runs.len() >= 2 {
        crate::util::stats::std_error(&means)
    } else {
        0.0
    };
    Estimate {
        mean: m,
        stderr: se_blocks.max(se_seeds),
        n: runs.iter().map(|r| f(r).n).sum(),
    }
}

/// Relative error `a / b - 1` with its standard error from both estimates (first order).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct RelErr {
    /// `a / b - 1`.
    pub value: f64,
    /// Its first-order standard error.
    pub stderr: f64,
    /// `|value| > 2 stderr`: the difference is resolved above the noise.
    pub resolved: bool,
}

fn rel_err(a: Estimate, b: Estimate) -> RelErr {
    let r = a.mean / b.mean;
    let se = r * ((a.stderr / a.mean).powi(2) + (b.stderr / b.mean).powi(2)).sqrt();
    let value = r - 1.0;
    RelErr {
        value,
        stderr: se.abs(),
        resolved: value.abs() > 2.0 * se.abs(),
    }
}

/// One row of the table: a variant of one series.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Row {
    /// `time step` or `modulus`.
    pub series: String,
    /// Modulus factor (1 = the paper's softened moduli).
    pub young_factor: f64,
    /// Time step over `t_ray` of the paper's moduli.
    pub dt_over_t_ray: f64,
    /// Time step, s.
    pub dt: f64,
    /// The paper's choice (x1, 0.2 t_ray).
    pub is_paper_choice: bool,
    /// Wall seconds per simulated second (median of the cost timings).
    pub wall_per_simulated_second: f64,
    /// The grain-plate impact at this variant.
    pub impact: PlateImpact,
    /// Relative error of the restitution against the series' reference.
    pub impact_restitution_rel_err: f64,
    /// Relative error of the contact time against the series' reference.
    pub impact_contact_time_rel_err: f64,
    /// Variance of Vx_cm over the seeds.
    pub var_vx: Estimate,
    /// Its relative error (`None` for the reference row).
    pub var_vx_rel_err: Option<RelErr>,
    /// Mean translational kinetic energy over the seeds.
    pub ke: Estimate,
    /// Its relative error (`None` for the reference row).
    pub ke_rel_err: Option<RelErr>,
}

/// The impact with the table's gammas kept while `kn, kt` scale (the other choice).
#[derive(Serialize, Deserialize)]
struct GammaFixedRow {
    young_factor: f64,
    dt_over_t_ray: f64,
    restitution: f64,
    contact_time: f64,
    converged_restitution: f64,
    converged_contact_time: f64,
}

/// How `accuracy_cost` runs.
#[derive(Debug, Clone, PartialEq)]
pub struct AccuracyConfig {
    /// Output directory.
    pub out: PathBuf,
    /// Longer statistics: [`FULL_SECONDS`] per run and [`FULL_SEEDS`] seeds instead of
    /// [`QUICK_SECONDS`] and [`QUICK_SEEDS`].
    pub full: bool,
    /// Vibrated seconds per statistical run after the warm-up (overrides `full`).
    pub seconds: Option<f64>,
    /// Warm-up after settling, not sampled, s.
    pub warmup: f64,
    /// Independent packings (run seeds 1..N) per statistical variant (overrides `full`).
    pub seeds: Option<u64>,
    /// Threads of the pool running the statistical runs (each run is single-threaded).
    pub threads: usize,
    /// The command that made the results, recorded in the outputs.
    pub command: String,
}

/// Vibrated seconds per statistical run, quick default and `full`.
pub const QUICK_SECONDS: f64 = 8.0;
/// Vibrated seconds per statistical run with `full`.
pub const FULL_SECONDS: f64 = 40.0;
/// Seeds per statistical variant, quick default.
pub const QUICK_SEEDS: u64 = 2;
/// Seeds per statistical variant with `full`.
pub const FULL_SEEDS: u64 = 4;

/// Run both series and write `accuracy_cost.json`, `accuracy_cost.csv`, `README.md` and
/// `error_vs_wall_time.png` into `cfg.out`; progress goes to stderr. Returns the rows of the
/// table ([`table`] renders them for the console).
pub fn run(cfg: &AccuracyConfig) -> Result<Vec<Row>, StudyError> {
    let cli = cfg;
    let seconds = cli.seconds.unwrap_or(if cli.full {
        FULL_SECONDS
    } else {
        QUICK_SECONDS
    });
    let seeds = cli
        .seeds
        .unwrap_or(if cli.full { FULL_SEEDS } else { QUICK_SEEDS });
    if !(seconds > 0.0 && seconds.is_finite()) {
        return Err(StudyError::invalid(
            format!("--seconds = {seconds}"),
            "must be a finite number > 0",
        ));
    }
    if !(cli.warmup >= 0.0 && cli.warmup.is_finite()) {
        return Err(StudyError::invalid(
            format!("--warmup = {}", cli.warmup),
            "must be >= 0",
        ));
    }
    if seeds == 0 {
        return Err(StudyError::invalid("--seeds = 0", "must be >= 1"));
    }
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("experiments/scenes/quasi2d_random.toml");
    let file = "experiments/scenes/quasi2d_random.toml";
    let base = Scene::from_file(&path)?;
    let rho = base.grains.density;
    let (y1, nu) = match (base.grains.young, base.grains.poisson) {
        (Some(y), Some(nu)) => (y, nu),
        _ => {
            return Err(StudyError::invalid(
                file,
                "grains.young and grains.poisson are needed for t_ray",
            ))
        }
    };
    let t_ray1 = rayleigh_time(T_RAY_RADIUS, rho, y1, nu);
    let plate1 = base.contacts["plate"];

    // the two series; the paper's point (x1, 0.2) belongs to both
    let mut variants: Vec<Variant> = DT_RATIOS
        .iter()
        .map(|&r| Variant {
            young_factor: 1.0,
            dt_over_t_ray: r,
        })
        .collect();
    for &s in &Y_FACTORS[1..] {
        variants.push(Variant {
            young_factor: s,
            dt_over_t_ray: PAPER_DT_RATIO,
        });
    }

    // impacts (cheap, one thread)
    eprintln!("impacts ...");
    let converged = |s: f64, keep: bool| {
        let v = Variant {
            young_factor: s,
            dt_over_t_ray: IMPACT_REFERENCE_DT_RATIO,
        };
        plate_impact(scale_law(plate1, s, keep), rho, v.dt(t_ray1))
    };
    let mut impacts = Vec::new();
    for v in &variants {
        impacts.push(plate_impact(
            scale_law(plate1, v.young_factor, true),
            rho,
            v.dt(t_ray1),
        )?);
    }
    let mut conv = Vec::new();
    for &s in &Y_FACTORS {
        conv.push((s, converged(s, true)?));
    }
    let conv_of = |s: f64| conv.iter().find(|c| c.0 == s).map(|c| c.1);
    let mut gamma_fixed = Vec::new();
    for &s in &Y_FACTORS {
        let v = Variant {
            young_factor: s,
            dt_over_t_ray: PAPER_DT_RATIO,
        };
        let a = plate_impact(scale_law(plate1, s, false), rho, v.dt(t_ray1))?;
        let c = converged(s, false)?;
        gamma_fixed.push(GammaFixedRow {
            young_factor: s,
            dt_over_t_ray: PAPER_DT_RATIO,
            restitution: a.restitution,
            contact_time: a.contact_time,
            converged_restitution: c.restitution,
            converged_contact_time: c.contact_time,
        });
    }

    // statistical runs: longest first so that the pool stays busy
    let mut jobs: Vec<(Variant, u64)> = variants
        .iter()
        .flat_map(|&v| (1..=seeds).map(move |s| (v, s)))
        .collect();
    jobs.sort_by(|a, b| {
        let cost = |v: &Variant| 1.0 / v.dt(t_ray1);
        cost(&b.0).total_cmp(&cost(&a.0))
    });
    let total_steps: f64 = jobs
        .iter()
        .map(|(v, _)| (1.0 + cli.warmup + seconds) / v.dt(t_ray1))
        .sum();
    eprintln!(
        "statistics: {} runs ({} variants x {seeds} seeds), {} s vibrated after {} s warm-up, {:.2e} steps in all, on {} threads ...",
        jobs.len(),
        variants.len(),
        seconds,
        cli.warmup,
        total_steps,
        cli.threads
    );
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(cli.threads.max(1))
        .build()?;
    let t_all = Instant::now();
    let results: Vec<Result<(StatRun, Simulation), StudyError>> = pool.install(|| {
        jobs.par_iter()
            .with_max_len(1)
            .map(|&(v, seed)| {
                let r = stat_run(&base, file, t_ray1, v, seed, cli.warmup, seconds);
                if let Ok((r, _)) = &r {
                    eprintln!(
                        "  {} seed {seed}: {:.1} s wall ({:.2} s per simulated s)",
                        v.key(),
                        r.wall_seconds,
                        r.wall_per_simulated_second
                    );
                }
                r
            })
            .collect()
    });
    let wall_all = t_all.elapsed().as_secs_f64();
    let mut runs = Vec::new();
    let mut finals: Vec<(Variant, Simulation)> = Vec::new();
    for r in results {
        let (run, sim) = r?;
        if !finals.iter().any(|f| f.0 == run.variant) {
            finals.push((run.variant, sim));
        }
        runs.push(run);
    }
    // the cost: one run at a time (this thread), COST_REPEATS rounds over the variants
    eprintln!("cost: {COST_REPEATS} rounds of {COST_SECONDS} s per variant, one at a time ...");
    let mut timings: Vec<Vec<f64>> = vec![Vec::new(); finals.len()];
    for _ in 0..COST_REPEATS {
        for (k, (v, sim)) in finals.iter_mut().enumerate() {
            let n = (COST_SECONDS / v.dt(t_ray1)).round() as u64;
            let t0 = Instant::now();
            sim.run(n)
                .map_err(|e| StudyError::Claim(format!("{}: {e}", v.key())))?;
            timings[k].push(t0.elapsed().as_secs_f64() / (n as f64 * v.dt(t_ray1)));
        }
    }
    let cost_of = |v: &Variant| -> f64 {
        finals
            .iter()
            .position(|f| f.0 == *v)
            .map_or(f64::NAN, |k| crate::util::stats::median(&timings[k]))
    };
    let of = |v: &Variant| -> Vec<&StatRun> { runs.iter().filter(|r| r.variant == *v).collect() };
    let est = |v: &Variant| {
        let rs = of(v);
        (
            combine(&rs, |r| r.var_vx),
            combine(&rs, |r| r.ke),
            cost_of(v),
        )
    };
    let finest = variants[0];
    let stiffest = *variants.last().unwrap_or(&finest);
    let (ref_var_dt, ref_ke_dt, _) = est(&finest);
    let (ref_var_y, ref_ke_y, _) = est(&stiffest);
    let ref_imp_y =
        conv_of(1000.0).ok_or_else(|| StudyError::Claim("no x1000 impact reference".into()))?;
    let mut rows = Vec::new();
    for (v, imp) in variants.iter().zip(&impacts) {
        let (var, ke, cost) = est(v);
        let paper = v.young_factor == 1.0 && v.dt_over_t_ray == PAPER_DT_RATIO;
        let in_dt = v.young_factor == 1.0;
        let in_y = v.dt_over_t_ray == PAPER_DT_RATIO;
        let mut push = |series: &str, ri: PlateImpact, rv: Estimate, rk: Estimate, is_ref: bool| {
            rows.push(Row {
                series: series.into(),
                young_factor: v.young_factor,
                dt_over_t_ray: v.dt_over_t_ray,
                dt: v.dt(t_ray1),
                is_paper_choice: paper,
                wall_per_simulated_second: cost,
                impact: *imp,
                impact_restitution_rel_err: imp.restitution / ri.restitution - 1.0,
                impact_contact_time_rel_err: imp.contact_time / ri.contact_time - 1.0,
                var_vx: var,
                var_vx_rel_err: (!is_ref).then(|| rel_err(var, rv)),
                ke,
                ke_rel_err: (!is_ref).then(|| rel_err(ke, rk)),
            })
        };
        if in_dt {
            let ri =
                conv_of(1.0).ok_or_else(|| StudyError::Claim("no x1 impact reference".into()))?;
            push("time step", ri, ref_var_dt, ref_ke_dt, *v == finest);
        }
        if in_y {
            push("modulus", ref_imp_y, ref_var_y, ref_ke_y, *v == stiffest);
        }
    }

    // ---- outputs ----
    std::fs::create_dir_all(&cli.out).map_err(|e| StudyError::io("create", &cli.out, e))?;
    let command = cli.command.clone();
    let json = serde_json::json!({
        "what": "error against wall time of the paper's time step and softened modulus; see README.md",
        "command": command,
        "t_ray_paper_moduli_s": t_ray1,
        "t_ray_definition": "Rayleigh time of the R = 2 mm grain (supplement formula); t_ray(Y) = t_ray(x1) / sqrt(factor)",
        "modulus_scaling": "factor s multiplies every kn and kt by s (supplement: kn, kt linear in the moduli) and every gamma_n, gamma_t by s^(3/5), which keeps every restitution coefficient (the contact equations are invariant under t -> s^(-2/5) t); steel and PMMA moduli are scaled alike",
        "impact": {
            "what": "R = 2 mm steel grain on the static plate (steel-PMMA normal law), head-on at 0.1 m/s, no gravity",
            "reference": "the same modulus (time-step series) or x1000 (modulus series) at dt = 0.001 t_ray",
            "converged": conv.iter().map(|(s, i)| serde_json::json!({"young_factor": s, "impact": i})).collect::<Vec<_>>(),
            "gamma_fixed_variant": gamma_fixed,
        },
        "statistics": {
            "scene": file,
            "vibrated_seconds_sampled": seconds,
            "warmup_seconds": cli.warmup,
            "settle": "each run pours and settles (1 s, the scene's settle_time) with its own laws and dt; run seed = pour seed",
            "seeds_per_variant": seeds,
            "sample_interval_s": SAMPLE_INTERVAL,
            "blocks_per_run": BLOCKS,
            "reference": "time-step series: dt = 0.025 t_ray; modulus series: x1000 at 0.2 t_ray(Y)",
            "errors": "relative error a/b - 1 with first-order standard error from both block errors; resolved = |error| > 2 standard errors",
            "pool_threads": cli.threads,
            "cost": format!("wall_per_simulated_second of a row: median of {COST_REPEATS} timings of {COST_SECONDS} simulated s from the run's final state, one run at a time, single thread (the runs' own wall times in the pool, with another run alongside, are in `runs`)"),
            "wall_seconds_all_runs": wall_all,
            "runs": runs,
        },
        "rows": rows,
        "load_average_after": std::fs::read_to_string("/proc/loadavg").map(|s| s.trim().to_string()).unwrap_or_default(),
    });
    let text = serde_json::to_string_pretty(&json).map_err(|source| {
        StudyError::Fs(crate::util::fs::FsError::Json {
            path: cli.out.join("accuracy_cost.json"),
            source,
        })
    })?;
    write_atomic(&cli.out.join("accuracy_cost.json"), text.as_bytes())?;
    write_atomic(&cli.out.join("accuracy_cost.csv"), csv(&rows).as_bytes())?;
    let readme = readme(
        &rows,
        &gamma_fixed,
        &conv,
        t_ray1,
        (seconds, cli.warmup, seeds),
        &command,
    );
    write_atomic(&cli.out.join("README.md"), readme.as_bytes())?;
    plot(&rows, &cli.out.join("error_vs_wall_time.png"))?;
    Ok(rows)
}

fn opt_err(e: &Option<RelErr>) -> (String, String) {
    match e {
        Some(r) => (format!("{:+.3e}", r.value), format!("{:.1e}", r.stderr)),
        None => ("ref".into(), String::new()),
    }
}

fn csv(rows: &[Row]) -> String {
    let mut s = String::from(
        "series,young_factor,dt_over_t_ray,dt_s,paper_choice,wall_s_per_simulated_s,restitution,restitution_rel_err,contact_time_s,contact_time_rel_err,var_vx_m2_s2,var_vx_se,var_vx_rel_err,var_vx_rel_err_se,ke_j,ke_se,ke_rel_err,ke_rel_err_se\n",
    );
    for r in rows {
        let (ve, vse) = r
            .var_vx_rel_err
            .map_or((String::new(), String::new()), |e| {
                (format!("{:e}", e.value), format!("{:e}", e.stderr))
            });
        let (ke, kse) = r.ke_rel_err.map_or((String::new(), String::new()), |e| {
            (format!("{:e}", e.value), format!("{:e}", e.stderr))
        });
        let _ = writeln!(
            s,
            "{},{},{},{:e},{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{ve},{vse},{:e},{:e},{ke},{kse}",
            r.series,
            r.young_factor,
            r.dt_over_t_ray,
            r.dt,
            r.is_paper_choice,
            r.wall_per_simulated_second,
            r.impact.restitution,
            r.impact_restitution_rel_err,
            r.impact.contact_time,
            r.impact_contact_time_rel_err,
            r.var_vx.mean,
            r.var_vx.stderr,
            r.ke.mean,
            r.ke.stderr
        );
    }
    s
}

/// The console table of the rows: series, modulus factor, dt / t_ray, cost, restitution and
/// the relative errors with their standard errors; the paper's choice marked.
pub fn table(rows: &[Row]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<10} {:>6} {:>6} {:>9} {:>8} {:>10} {:>10} {:>11} {:>9} {:>11} {:>9}",
        "series",
        "Y x",
        "dt/tr",
        "wall/sim",
        "e",
        "e err",
        "t_c err",
        "Var vx err",
        "± se",
        "KE err",
        "± se"
    );
    for r in rows {
        let (ve, vse) = opt_err(&r.var_vx_rel_err);
        let (ke, kse) = opt_err(&r.ke_rel_err);
        let _ = writeln!(
            s,
            "{:<10} {:>6} {:>6} {:>8.2}s {:>8.5} {:>+10.2e} {:>+10.2e} {:>11} {:>9} {:>11} {:>9}{}",
            r.series,
            r.young_factor,
            r.dt_over_t_ray,
            r.wall_per_simulated_second,
            r.impact.restitution,
            r.impact_restitution_rel_err,
            r.impact_contact_time_rel_err,
            ve,
            vse,
            ke,
            kse,
            if r.is_paper_choice { "  <- paper" } else { "" }
        );
    }
    s
}

fn readme(
    rows: &[Row],
    gf: &[GammaFixedRow],
    conv: &[(f64, PlateImpact)],
    t_ray1: f64,
    (seconds, warmup, seeds): (f64, f64, u64),
    command: &str,
) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# What accuracy costs in time\n");
    let _ = writeln!(
        s,
        "Generated by `{command}`. Costs are wall seconds per simulated second of the vibrated quasi2d_random run, single thread, timed one run at a time (median of {COST_REPEATS} timings of {COST_SECONDS} s) on a shared 2-core machine: indicative, the ratios between rows are what matters.\n"
    );
    let _ = writeln!(
        s,
        "The paper saves time twice (supplement, \"Details and calibration\"): `dt = 0.2 t_ray` and Young's moduli softened 1000x (steel) and 100x (PMMA). Two series measure what each costs:\n\n\
        - **time step**: `dt / t_ray` = 0.025, 0.05, 0.1, 0.2, 0.4 at the paper's moduli, with `t_ray` = {t_ray1:.4e} s (supplement formula at R = 2 mm, the table's 6.75e-5 s);\n\
        - **modulus**: every Young's modulus times 1, 10, 100, 1000 (x1000 is real steel; PMMA is scaled alike), each at its own `dt = 0.2 t_ray(Y)`, `t_ray ~ Y^(-1/2)`.\n"
    );
    let _ = writeln!(
        s,
        "**What the modulus factor `s` scales.** The supplement derives `kn = (4/3) (sum (1 - nu^2) / Y)^-1` and `kt = 8 (sum (2 - nu) / G)^-1`, `G = Y / (2 (1 + nu))`: both are linear in the moduli, so every `kn` and `kt` (grain-grain, grain-plate, side wall) is multiplied by `s`. The damping coefficients are not material constants (the paper calibrated them a posteriori); here they are multiplied by `s^(3/5)`, which keeps every restitution coefficient exactly: with LAMMPS's law `F = sqrt(R delta) (kn delta - m gamma v)` the substitution `t -> s^(-2/5) t`, `delta -> s^(-2/5) delta` maps the contact equations onto themselves when `gamma ~ kn^(3/5)`. A stiffer grain calibrated to the same dissipation, in other words; contact times shrink as `s^(-2/5)`. (Keeping the table's gammas instead changes the restitution itself; see the last table.)\n"
    );
    let _ = writeln!(
        s,
        "**Errors.** *Impact*: restitution `e` and contact time of one R = 2 mm grain hitting the static plate head-on at 0.1 m/s (steel-PMMA law, no gravity), against a converged run at `dt = 0.001 t_ray` of the same modulus (time-step series) or of x1000 (modulus series). *Statistics*: variance of Vx_cm and mean translational kinetic energy of quasi2d_random at Gamma = 1.5; each run pours and settles its own packing with its own laws and dt (1 s), vibrates {warmup} s unsampled and then {seconds} s sampled every 1.35 ms ({seeds} seed(s) per row); standard errors from {BLOCKS} blocks per run. Their errors are against the finest time step (0.025 t_ray) or x1000, with one standard error of the difference; an error is *resolved* when it exceeds two standard errors. The same simulated time is used for every row, so the stiff rows cost up to 32x more; statistics of chaotic runs from different packings differ by noise even without any error, which the standard errors measure.\n"
    );
    let _ = writeln!(s, "{}", summary(rows));
    let f = |e: &Option<RelErr>| match e {
        Some(e) => format!(
            "{:+.3} ± {:.3}{}",
            e.value,
            e.stderr,
            if e.resolved { " (resolved)" } else { "" }
        ),
        None => "reference".into(),
    };
    s.push_str(&markdown::table(
        &[
            "series",
            "Y x",
            "dt / t_ray",
            "wall s per sim s",
            "e",
            "e rel err",
            "t_c (s)",
            "t_c rel err",
            "Var Vx_cm (m²/s²)",
            "rel err ± se",
            "mean KE (J)",
            "rel err ± se",
        ],
        rows.iter().map(|r| {
            vec![
                format!(
                    "{}{}",
                    r.series,
                    if r.is_paper_choice {
                        " (**paper**)"
                    } else {
                        ""
                    }
                ),
                r.young_factor.to_string(),
                r.dt_over_t_ray.to_string(),
                format!("{:.2}", r.wall_per_simulated_second),
                format!("{:.5}", r.impact.restitution),
                format!("{:+.2e}", r.impact_restitution_rel_err),
                format!("{:.4e}", r.impact.contact_time),
                format!("{:+.2e}", r.impact_contact_time_rel_err),
                format!("{:.3e} ± {:.1e}", r.var_vx.mean, r.var_vx.stderr),
                f(&r.var_vx_rel_err),
                format!("{:.3e} ± {:.1e}", r.ke.mean, r.ke.stderr),
                f(&r.ke_rel_err),
            ]
        }),
    ));
    let _ = writeln!(
        s,
        "\nConverged impacts (`dt = 0.001 t_ray`, restitution kept):\n"
    );
    s.push_str(&markdown::table(
        &["Y x", "e", "t_c (s)", "steps in contact"],
        conv.iter().map(|(f, i)| {
            vec![
                f.to_string(),
                format!("{:.6}", i.restitution),
                format!("{:.4e}", i.contact_time),
                i.steps_in_contact.to_string(),
            ]
        }),
    ));
    let _ = writeln!(
        s,
        "\nThe other choice, table gammas kept while `kn, kt` scale (impact at 0.2 t_ray and converged):\n"
    );
    s.push_str(&markdown::table(
        &[
            "Y x",
            "e (0.2 t_ray)",
            "e (converged)",
            "t_c (0.2 t_ray)",
            "t_c (converged)",
        ],
        gf.iter().map(|g| {
            vec![
                g.young_factor.to_string(),
                format!("{:.5}", g.restitution),
                format!("{:.5}", g.converged_restitution),
                format!("{:.4e}", g.contact_time),
                format!("{:.4e}", g.converged_contact_time),
            ]
        }),
    ));
    let _ = writeln!(
        s,
        "\n![error against wall time](error_vs_wall_time.png)\n\nFiles: `accuracy_cost.json` (every run, estimates, settings), `accuracy_cost.csv` (the table), `error_vs_wall_time.png` (|relative error| against wall time per simulated second, log axes; the paper's choice is the large marker; statistical errors carry one-standard-error bars)."
    );
    s
}

/// "Where the paper's choice sits", from the table.
fn summary(rows: &[Row]) -> String {
    let find = |series: &str, y: f64, r: f64| {
        rows.iter()
            .find(|x| x.series == series && x.young_factor == y && x.dt_over_t_ray == r)
    };
    let (Some(p), Some(pm), Some(half), Some(real)) = (
        find("time step", 1.0, PAPER_DT_RATIO),
        find("modulus", 1.0, PAPER_DT_RATIO),
        find("time step", 1.0, PAPER_DT_RATIO / 2.0),
        find("modulus", 1000.0, PAPER_DT_RATIO),
    ) else {
        return String::new();
    };
    let st = |e: &Option<RelErr>| match e {
        Some(e) => format!(
            "{:+.1}% ± {:.1}%{}",
            100.0 * e.value,
            100.0 * e.stderr,
            if e.resolved {
                " (resolved)"
            } else {
                " (within noise)"
            }
        ),
        None => "reference".into(),
    };
    format!(
        "**Where the paper's choice sits.** At `dt = 0.2 t_ray` with the softened moduli a run costs {:.2} s per simulated second. \
         *Time step*: against `dt = 0.025 t_ray` (8x the steps), the impact restitution is off by {:+.2e} and the contact time by {:+.2e} (relative); \
         Var Vx_cm by {} and the mean kinetic energy by {}. Halving dt (cost x{:.1}) gives {:+.2e}, {:+.2e}, {} and {}. \
         *Modulus*: the real steel modulus (x1000, at its own 0.2 t_ray) costs x{:.1}. Against it, the softened run's restitution is off by {:+.2e} (kept by construction; the remainder is the time step), \
         its contact time by {:+.2e} (contacts last (1000)^(2/5) = 15.8x longer), Var Vx_cm by {} and the mean kinetic energy by {}.\n",
        p.wall_per_simulated_second,
        p.impact_restitution_rel_err,
        p.impact_contact_time_rel_err,
        st(&p.var_vx_rel_err),
        st(&p.ke_rel_err),
        half.wall_per_simulated_second / p.wall_per_simulated_second,
        half.impact_restitution_rel_err,
        half.impact_contact_time_rel_err,
        st(&half.var_vx_rel_err),
        st(&half.ke_rel_err),
        real.wall_per_simulated_second / pm.wall_per_simulated_second,
        pm.impact_restitution_rel_err,
        pm.impact_contact_time_rel_err,
        st(&pm.var_vx_rel_err),
        st(&pm.ke_rel_err),
    )
}

fn plot(rows: &[Row], path: &Path) -> Result<(), StudyError> {
    type Get = fn(&Row) -> Option<(f64, f64)>;
    let panels: [(&str, Get); 4] = [
        ("impact restitution e", |r| {
            Some((r.impact_restitution_rel_err.abs(), 0.0))
        }),
        ("impact contact time", |r| {
            Some((r.impact_contact_time_rel_err.abs(), 0.0))
        }),
        ("variance of Vx_cm", |r| {
            r.var_vx_rel_err.map(|e| (e.value.abs(), e.stderr))
        }),
        ("mean kinetic energy", |r| {
            r.ke_rel_err.map(|e| (e.value.abs(), e.stderr))
        }),
    ];
    let mut figs = Vec::new();
    for (title, get) in panels {
        let mut f = Figure::new(
            format!("{title}: |relative error|"),
            "wall s per simulated s",
            "|relative error|",
        )
        .log_axes(true, true);
        for (k, series) in ["time step", "modulus"].iter().enumerate() {
            let pts: Vec<(f64, f64, f64)> = rows
                .iter()
                .filter(|r| r.series == *series)
                .filter_map(|r| get(r).map(|(e, se)| (r.wall_per_simulated_second, e, se)))
                .filter(|p| p.1 > 0.0)
                .collect();
            if pts.is_empty() {
                continue;
            }
            let mut sr = Series::line_scatter(
                if k == 0 {
                    "time step (dt/t_ray 0.4 to 0.025)".to_string()
                } else {
                    "modulus (Y x1 to stiffer, 0.2 t_ray)".to_string()
                },
                pts.iter().map(|p| (p.0, p.1)).collect(),
            )
            .with_color(palette(k));
            if pts.iter().any(|p| p.2 > 0.0) {
                // bars clipped below at a tenth of the point (log axis)
                sr = sr.with_y_err(pts.iter().map(|p| p.2.min(0.9 * p.1)).collect());
            }
            f = f.with(sr);
        }
        let paper: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| r.is_paper_choice)
            .filter_map(|r| get(r).map(|(e, _)| (r.wall_per_simulated_second, e)))
            .filter(|p| p.1 > 0.0)
            .collect();
        if !paper.is_empty() {
            f = f.with(
                Series::scatter("paper: dt = 0.2 t_ray, softened", paper)
                    .with_color(palette(3))
                    .with_size(8),
            );
        }
        figs.push(f);
    }
    Ok(save_panels_png(&figs, 2, path, 1400, 1000)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The committed report is what the writers make of the committed JSON: the README and the
    /// CSV are generated from the numbers `accuracy_cost.json` records, byte for byte.
    #[test]
    fn committed_readme_and_csv_follow_from_the_committed_json() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("report/accuracy_cost");
        let Ok(text) = std::fs::read_to_string(dir.join("accuracy_cost.json")) else {
            return; // no committed report (e.g. a source tarball without report/)
        };
        let j: serde_json::Value = serde_json::from_str(&text).expect("json");
        let rows: Vec<Row> = serde_json::from_value(j["rows"].clone()).expect("rows");
        let gf: Vec<GammaFixedRow> =
            serde_json::from_value(j["impact"]["gamma_fixed_variant"].clone()).expect("gf");
        let conv: Vec<(f64, PlateImpact)> = j["impact"]["converged"]
            .as_array()
            .expect("converged")
            .iter()
            .map(|c| {
                (
                    c["young_factor"].as_f64().expect("factor"),
                    serde_json::from_value(c["impact"].clone()).expect("impact"),
                )
            })
            .collect();
        let st = &j["statistics"];
        let md = readme(
            &rows,
            &gf,
            &conv,
            j["t_ray_paper_moduli_s"].as_f64().expect("t_ray"),
            (
                st["vibrated_seconds_sampled"].as_f64().expect("seconds"),
                st["warmup_seconds"].as_f64().expect("warmup"),
                st["seeds_per_variant"].as_u64().expect("seeds"),
            ),
            j["command"].as_str().expect("command"),
        );
        let committed = std::fs::read_to_string(dir.join("README.md")).expect("README");
        assert_eq!(md, committed);
        let committed = std::fs::read_to_string(dir.join("accuracy_cost.csv")).expect("csv");
        assert_eq!(csv(&rows), committed);
    }
}
