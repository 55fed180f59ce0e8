//! The screen's runs: the plan (grids, families, seeds, windows, fixed here before any run),
//! one member per distinct run ([`RegimeRun`], measured through the claims' probe set
//! [`ProbeSet`] with the fluidity probe and the touch counter added), its compact stored result
//! ([`RegimeResult`], about 1 kB, so that the full screen's runs are committed), and the
//! record the rules read ([`super::rules::Row`]).
//!
//! A run that the engine's overlap guard stops is not an error of the sweep: its result says
//! where it stopped ([`GuardStop`]) and the map records the point as beyond the model's
//! validity ([`super::rules::Validity`]). The guard itself (`run.max_overlap_fraction`, 0.1 of
//! the smaller radius) is the scenes' and is never loosened.

use super::rules::Row;
use super::variants::{Change, Variant};
use crate::build::{build_valid, BuildOptions};
use crate::scene::Scene;
use crate::study::claims::run::{
    member_key, member_scene, steps, thread_cpu_seconds, ProbeSet, Probes, Timing, Windows,
    SAMPLE_SECONDS,
};
use crate::util::error::RunError;
use serde::{Deserialize, Serialize};

/// Version of [`RegimeResult`]'s meaning; part of every member's key.
pub const REGIMES_FORMAT: u32 = 1;

/// The first `Gamma` of the grid.
pub const GRID_START: f64 = 0.5;
/// Points of the grid: `GRID_START 2^(k/2)`, `k = 0 .. GRID_POINTS - 1` (0.5 to 45.3: the
/// issue's "from 0.5 ... at least to Gamma 40", a factor `sqrt 2` apart).
pub const GRID_POINTS: usize = 14;
/// The ordered layouts run up to this `Gamma`: the paper's "moderate vibrations destroy the
/// asymmetric configuration" at `Gamma ~ 3` and the next grid point above it (a layout still
/// intact at 4 shows as intact beyond the grid, above the paper's value, which is all the map
/// needs; in the committed ordered runs every reading breaks from `Gamma` 0.8).
pub const ORDERED_GAMMA_MAX: f64 = 4.0;
/// True `Gamma` below the grid that the peak-to-peak reading needs for its nominal 0.5 and
/// 0.707 (the rest of its runs are the paper's at half the nominal `Gamma`).
pub const PEAK_TO_PEAK_LOW: [f64; 2] = [0.25, 0.354];
/// Realizations: pour seeds of the random packing (the issue's >= 5).
pub const RANDOM_SEEDS: usize = 5;
/// Realizations: velocity seeds of each ordered layout (the issue's >= 3).
pub const ORDERED_SEEDS: usize = 3;
/// The ordered layouts of the map (the issue's BL, BR and FC).
pub const LAYOUTS: [&str; 3] = ["bl", "br", "fc"];
/// The fluidity probe's lag in the runs, s.
pub const LAG_SECONDS: f64 = crate::observe::fluidity::FLUIDITY_LAG_SECONDS;
/// The touch counter's and the sliding count's interval, s: the claims' dense interval at the
/// paper's dt (10 steps of 1.35e-5 s), kept in seconds for the stiffer grains' smaller dt.
pub const TOUCH_SECONDS: f64 = crate::observe::touch::TOUCH_EVERY_STEPS as f64 * 1.35e-5;

/// The grid, rounded to 3 significant digits (a short decimal in every key and table).
pub fn grid() -> Vec<f64> {
    (0..GRID_POINTS)
        .map(|k| super::restitution::round_significant(GRID_START * 2f64.powf(k as f64 / 2.0), 3))
        .collect()
}

/// The readings of the ordered layouts: the ordered claims' default and the committed scenes'.
pub fn readings() -> Vec<String> {
    use crate::study::claims::layouts::{DEFAULT_READING, TODAY_READING};
    vec![DEFAULT_READING.to_string(), TODAY_READING.to_string()]
}

/// Windows of the full screen, sized so that the whole screen runs in about an hour of one core
/// (short windows that the rules allow, their power stated in the README):
///
/// * random packings 0.5 s transient + 8 s measured in 1 s blocks: the blocking check merges
///   2 blocks ([`super::rules::BLOCKING_K`]) and keeps 4; the drift floor is 0.1 R_min over 8 s
///   ([`super::rules::DRIFT_FLOOR_RMIN`]); the fluidity measure averages 8 lags of 1 s;
/// * ordered layouts 0.5 s transient + 3 s measured: "intact" needs the layout held over
///   2.4 s of it (after the 0.5 s settle and the transient), a lenient bar next to the claims'
///   windows (a layout that lasts 4 s is intact here, not over 40 s), so that `Gamma_s` found
///   here is an upper bound of the long-window one; 3 blocks leave no blocking check for the
///   ordered drift, which no boundary uses.
pub fn full_timing(random: bool) -> Timing {
    Timing {
        transient: 0.5,
        measure: if random { 8.0 } else { 3.0 },
        block: 1.0,
        sample: SAMPLE_SECONDS,
    }
}

/// Windows of the quick default: 0.5 s transient + 4 s measured for every family.
pub fn quick_timing() -> Timing {
    Timing {
        transient: 0.5,
        measure: 4.0,
        block: 1.0,
        sample: SAMPLE_SECONDS,
    }
}

/// What the screen covers.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub full: bool,
    pub variants: Vec<Variant>,
    /// The random packings' grid (nominal `Gamma`).
    pub random_gammas: Vec<f64>,
    /// The ordered layouts' grid.
    pub ordered_gammas: Vec<f64>,
    pub random_seeds: Vec<u64>,
    pub ordered_seeds: Vec<u64>,
    pub readings: Vec<String>,
    pub layouts: Vec<String>,
    pub random_timing: Timing,
    pub ordered_timing: Timing,
    /// The peak-to-peak reading shares the paper's runs (the default grid: its nominal `Gamma`
    /// are the paper's true ones doubled; with another grid it runs its own at half).
    pub peak_to_peak_shared: bool,
}

impl Plan {
    /// The full screen: every variant, the whole grid.
    pub fn full() -> Plan {
        let g = grid();
        Plan {
            full: true,
            variants: super::variants::variants(),
            ordered_gammas: g
                .iter()
                .copied()
                .filter(|&x| x <= ORDERED_GAMMA_MAX)
                .collect(),
            random_gammas: g,
            random_seeds: (1..=RANDOM_SEEDS as u64).collect(),
            ordered_seeds: (1..=ORDERED_SEEDS as u64).collect(),
            readings: readings(),
            layouts: LAYOUTS.iter().map(|s| s.to_string()).collect(),
            random_timing: full_timing(true),
            ordered_timing: full_timing(false),
            peak_to_peak_shared: true,
        }
    }

    /// The quick default (a tiny map, under a few minutes on 2 cores): the paper's table and
    /// `e0.7`; random packings at 5 points of the grid with 3 seeds; BL and FC of the default
    /// reading at 3 points with 2 seeds; 4 s windows.
    pub fn quick() -> Plan {
        let g = grid();
        let pick = |ks: &[usize]| ks.iter().map(|&k| g[k]).collect::<Vec<f64>>();
        let by = |n: &str| super::variants::by_name(n).expect("a variant of the list");
        Plan {
            full: false,
            variants: vec![by("paper"), by("e0.7")],
            random_gammas: pick(&[0, 3, 6, 9, 12]),
            ordered_gammas: pick(&[0, 2, 4]),
            random_seeds: vec![1, 2, 3],
            ordered_seeds: vec![1, 2],
            readings: readings()[..1].to_vec(),
            layouts: vec!["bl".into(), "fc".into()],
            random_timing: quick_timing(),
            ordered_timing: quick_timing(),
            peak_to_peak_shared: false,
        }
    }

    /// The report's summary of the plan.
    pub fn summary(&self) -> super::report::PlanSummary {
        let t = |t: &Timing| (t.transient, t.measure, t.block);
        super::report::PlanSummary {
            full: self.full,
            random_gammas: self.random_gammas.clone(),
            ordered_gammas: self.ordered_gammas.clone(),
            random_seeds: self.random_seeds.len(),
            ordered_seeds: self.ordered_seeds.len(),
            readings: self.readings.clone(),
            layouts: self.layouts.clone(),
            random_timing: t(&self.random_timing),
            ordered_timing: t(&self.ordered_timing),
        }
    }
}

/// Where the overlap guard stopped a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GuardStop {
    /// Simulated time from the start of the vibration, s.
    pub time: f64,
    pub step: u64,
    /// The overlap over the smaller radius, and the guard's limit.
    pub fraction: f64,
    pub limit: f64,
    /// Which contact.
    pub who: String,
}

/// What one run of the screen leaves behind (compact: no time series).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RegimeResult {
    pub label: String,
    /// The true `Gamma` of the run.
    pub gamma: f64,
    pub seed: u64,
    pub grains: usize,
    /// The smallest radius, m, and the time step, s.
    pub rmin: f64,
    pub dt: f64,
    /// Where the overlap guard stopped the run (`None`: it ran to the end; then nothing below
    /// is measured).
    pub stop: Option<GuardStop>,
    /// The measured window, s, and its block length.
    pub measured: f64,
    pub block: f64,
    /// `<V_x^CM>`, m/s, its block error, the block velocities and `sigma^2(V_x^CM)`.
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub vx_mean: f64,
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub vx_se: f64,
    pub vx_blocks: Vec<f64>,
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub vx_var: f64,
    /// The structure probe (ordered layouts): intact fraction of the measured window, the
    /// survival time from the start of the vibration (censored when it never broke), s.
    pub intact_fraction: Option<f64>,
    pub survival_time: Option<f64>,
    pub never_broke: Option<bool>,
    /// The drift over the intact part of the measured window (the ordered claims' estimate,
    /// [`crate::observe::structure::IntactDrift`]): intact time, s, `<V_x^CM>` and its block
    /// error, m/s (`None` without the structure probe).
    pub intact_time: Option<f64>,
    pub intact_vx_mean: Option<f64>,
    pub intact_vx_se: Option<f64>,
    /// The fluidity probe, per lag window: relative MSD (`R_min^2`), fraction of the grains that
    /// changed neighbours.
    pub msd_rel: Vec<f64>,
    pub changed_fraction: Vec<f64>,
    /// The touch counter.
    pub touch: Option<crate::observe::touch::TouchRecord>,
    /// The bottom plate's sliding fraction (claim_sliding's `F_c` definition, of the samples in
    /// contact; `None` without a contact sample), and the whole count.
    pub sliding_fraction: Option<f64>,
    pub sliding: Option<crate::observe::sliding::SlidingFraction>,
    pub wall_seconds: f64,
    pub cpu_seconds: Option<f64>,
}

impl crate::study::claims::harness::Timed for RegimeResult {
    fn without_times(&self) -> Self {
        RegimeResult {
            wall_seconds: 0.0,
            cpu_seconds: None,
            ..self.clone()
        }
    }
}

impl RegimeResult {
    /// The rules' record of this run as variant `variant`'s run of `reading`/`packing` at the
    /// map's `gamma` (nominal).
    pub fn row(&self, variant: &str, reading: Option<&str>, packing: &str, gamma: f64) -> Row {
        let mean = |v: &[f64]| {
            if v.is_empty() {
                f64::NAN
            } else {
                crate::util::stats::mean(v)
            }
        };
        let stopped = self.stop.is_some();
        let t = self.touch.as_ref();
        let nan_if = |x: f64| if stopped { f64::NAN } else { x };
        Row {
            variant: variant.to_string(),
            reading: reading.map(str::to_string),
            packing: packing.to_string(),
            gamma,
            seed: self.seed,
            stopped: self.stop.as_ref().map(|s| s.time),
            rmin: self.rmin,
            measured: self.measured,
            vx_mean: nan_if(self.vx_mean),
            vx_se: nan_if(self.vx_se),
            blocking: super::rules::blocking_ratio(&self.vx_blocks, super::rules::BLOCKING_K),
            vx_var: nan_if(self.vx_var),
            intact_fraction: self.intact_fraction.unwrap_or(f64::NAN),
            msd_rel: mean(&self.msd_rel),
            changed_fraction: mean(&self.changed_fraction),
            flight_fraction: t.map_or(f64::NAN, |t| t.flight_fraction()),
            sliding_fraction: self.sliding_fraction.unwrap_or(f64::NAN),
            lid_fraction: t.map_or(f64::NAN, |t| t.lid_fraction()),
            lid_force_over_weight: t.map_or(f64::NAN, |t| t.lid_force_over_weight()),
            cpu_seconds: self.cpu_seconds.unwrap_or(self.wall_seconds),
        }
    }
}

/// One distinct run of the screen.
#[derive(Debug, Clone)]
pub struct RegimeRun {
    /// `random` or `<reading>-<layout>` (file-name safe).
    pub label: String,
    /// The scene with the variant applied and `Gamma`, seed and duration set.
    pub scene: Scene,
    /// The true `Gamma`.
    pub gamma: f64,
    pub seed: u64,
    pub timing: Timing,
    pub probes: Probes,
    key: String,
}

impl RegimeRun {
    /// The member of `base` (a family's scene with the variant applied) at true `gamma` with
    /// `seed`: every probe of the map (the structure probe when `ordered`).
    pub fn new(
        label: &str,
        base: &Scene,
        gamma: f64,
        seed: u64,
        timing: Timing,
        ordered: bool,
    ) -> Result<RegimeRun, String> {
        let dt = base.run.dt;
        let probes = Probes {
            structure: ordered,
            sliding_every: Some(steps(TOUCH_SECONDS, dt)),
            fluidity_every: Some(steps(LAG_SECONDS, dt)),
            touch_every: Some(steps(TOUCH_SECONDS, dt)),
            ..Default::default()
        };
        let scene = member_scene(base, gamma, seed, timing);
        let key = member_key(
            label,
            gamma,
            seed,
            &scene,
            &format!(
                "regimes{REGIMES_FORMAT}|{timing:?}|{}|{}",
                probes.key_text(),
                crate::verdict::crate_version()
            ),
        )?;
        Ok(RegimeRun {
            label: label.to_string(),
            scene,
            gamma,
            seed,
            timing,
            probes,
            key,
        })
    }

    /// The member's key.
    pub fn key(&self) -> &str {
        &self.key
    }

    /// Build, settle, run the transient and the measured window with the probes; a stop on
    /// the overlap guard is a result ([`GuardStop`]), any other failure an error.
    pub fn execute(&self) -> Result<RegimeResult, String> {
        let started = std::time::Instant::now();
        let cpu0 = thread_cpu_seconds();
        let file = format!("{} (Gamma {}, seed {})", self.label, self.gamma, self.seed);
        let valid = self.scene.validate(&file).map_err(|e| e.to_string())?;
        let mut sim = build_valid(&valid, &BuildOptions::default()).map_err(|e| e.to_string())?;
        let named = |e: String| format!("{file}: {e}");
        let w = Windows::new(self.timing, sim.dt);
        let rmin = sim
            .state
            .radius
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min);
        let mut out = RegimeResult {
            label: self.label.clone(),
            gamma: self.gamma,
            seed: self.seed,
            grains: sim.state.len(),
            rmin,
            dt: sim.dt,
            stop: None,
            measured: (w.n_blocks * w.block_steps) as f64 * w.dt,
            block: w.block_steps as f64 * w.dt,
            vx_mean: f64::NAN,
            vx_se: f64::NAN,
            vx_blocks: Vec::new(),
            vx_var: f64::NAN,
            intact_fraction: None,
            survival_time: None,
            never_broke: None,
            intact_time: None,
            intact_vx_mean: None,
            intact_vx_se: None,
            msd_rel: Vec::new(),
            changed_fraction: Vec::new(),
            touch: None,
            sliding_fraction: None,
            sliding: None,
            wall_seconds: 0.0,
            cpu_seconds: None,
        };
        let stopped = |e: RunError| -> Result<GuardStop, String> {
            match e {
                RunError::Overlap {
                    who,
                    step,
                    time,
                    fraction,
                    limit,
                    ..
                } => Ok(GuardStop {
                    time,
                    step,
                    fraction,
                    limit,
                    who,
                }),
                e => Err(format!("{file}: {e}")),
            }
        };
        let mut probes = ProbeSet::new(&self.probes, &valid, &sim, w).map_err(named)?;
        let ran = probes.run_transient(&mut sim).and_then(|()| {
            probes
                .start_window(&sim)
                .map_err(|message| RunError::Observer { message })?;
            probes.run_window(&mut sim)
        });
        match ran {
            Err(e) => out.stop = Some(stopped(e)?),
            Ok(()) => {
                let r = probes.finish(&sim).map_err(named)?;
                out.measured = r.measured;
                out.block = r.block;
                out.vx_mean = r.vx_mean;
                out.vx_se = r.vx_se;
                out.vx_blocks = r.vx_blocks;
                out.vx_var = r.vx_var;
                if let Some(s) = &r.structure {
                    out.intact_fraction = Some(s.intact.intact_fraction);
                    out.survival_time = s.record.track.survival_time;
                    out.never_broke = Some(s.record.track.never_broke);
                    let finite = |x: f64| x.is_finite().then_some(x);
                    out.intact_time = Some(s.intact.intact_time);
                    out.intact_vx_mean = finite(s.intact.vx_mean);
                    out.intact_vx_se = finite(s.intact.vx_se);
                }
                if let Some(f) = r.fluidity {
                    out.msd_rel = f.msd_rel;
                    out.changed_fraction = f.changed_fraction;
                }
                out.touch = r.touch;
                out.sliding_fraction = r.sliding.map(|s| s.fraction_fc).filter(|x| x.is_finite());
                out.sliding = r.sliding;
            }
        }
        out.wall_seconds = started.elapsed().as_secs_f64();
        out.cpu_seconds = thread_cpu_seconds().zip(cpu0).map(|(b, a)| b - a);
        Ok(out)
    }
}

impl crate::study::sweep::Member for RegimeRun {
    type Output = RegimeResult;
    fn key(&self) -> String {
        self.key.clone()
    }
    fn run(&self) -> Result<RegimeResult, String> {
        self.execute()
    }
}

/// One use of a run by a variant's map: the variant, the family, the map's (nominal) `Gamma`,
/// and the index of the run among the distinct members.
#[derive(Debug, Clone, PartialEq)]
pub struct Use {
    pub variant: usize,
    pub reading: Option<String>,
    pub packing: String,
    pub gamma: f64,
    pub member: usize,
}

/// A family of the screen: the random packing or one reading's layout, with its scene.
#[derive(Debug, Clone)]
pub struct Family {
    pub reading: Option<String>,
    pub packing: String,
    pub scene: Scene,
}

impl Family {
    /// `random` or `<reading>-<layout>`.
    pub fn label(&self) -> String {
        match &self.reading {
            Some(r) => format!("{r}-{}", self.packing),
            None => self.packing.clone(),
        }
    }
}

/// The map's grid of `variant` for a family whose own grid is `grid`, as `(nominal, true)`
/// `Gamma` pairs: the grid itself; for the peak-to-peak reading with `shared`, the two low
/// points and the grid's first `n - 2` points doubled (so that its runs are the paper's at
/// half the nominal `Gamma`), otherwise the grid at half its `Gamma`.
pub fn variant_grid(v: &Variant, grid: &[f64], shared: bool) -> Vec<(f64, f64)> {
    match v.change {
        Change::PeakToPeak if shared => PEAK_TO_PEAK_LOW
            .iter()
            .chain(grid.iter().take(grid.len().saturating_sub(2)))
            .map(|&t| (2.0 * t, t))
            .collect(),
        _ => grid.iter().map(|&g| (g, v.true_gamma(g))).collect(),
    }
}

/// The distinct members of the screen and every use of them, in the order variant, family,
/// `Gamma`, seed (a run two variants share, as the peak-to-peak reading shares the paper's,
/// is one member).
pub fn members(plan: &Plan, families: &[Family]) -> Result<(Vec<RegimeRun>, Vec<Use>), String> {
    let mut runs: Vec<RegimeRun> = Vec::new();
    let mut index: std::collections::HashMap<String, usize> = std::collections::HashMap::new();
    let mut uses = Vec::new();
    for (vi, v) in plan.variants.iter().enumerate() {
        for f in families {
            let random = f.reading.is_none();
            if !v.changes(random) {
                continue;
            }
            let mut scene = f.scene.clone();
            v.apply(&mut scene)?;
            let (grid, seeds, timing) = if random {
                (&plan.random_gammas, &plan.random_seeds, plan.random_timing)
            } else {
                (
                    &plan.ordered_gammas,
                    &plan.ordered_seeds,
                    plan.ordered_timing,
                )
            };
            for (nominal, true_gamma) in variant_grid(v, grid, plan.peak_to_peak_shared) {
                for &s in seeds {
                    let m = RegimeRun::new(&f.label(), &scene, true_gamma, s, timing, !random)?;
                    let i = *index.entry(m.key().to_string()).or_insert_with(|| {
                        runs.push(m);
                        runs.len() - 1
                    });
                    uses.push(Use {
                        variant: vi,
                        reading: f.reading.clone(),
                        packing: f.packing.clone(),
                        gamma: nominal,
                        member: i,
                    });
                }
            }
        }
    }
    Ok((runs, uses))
}
