//! `claim_sliding`: the sliding-dominated motion and the plate's frictional asymmetry (paper
//! Fig. 3f-h and Fig. 4a-c; the supplement's contact model).
//!
//! The runs ([`SlidingRun`]) are the ordered mirror pair BL/BR at the paper's `Gamma = 1.25`
//! (Fig. 4a-c) and at [`DRIFT_GAMMA`], where today's layouts keep their structure and drift,
//! and random packings at [`RANDOM_GAMMAS`] with several pour seeds. BL and BR follow a
//! reading of the paper's layouts ([`SweepConfig::reading`], default
//! [`super::ordered::DEFAULT_READING`], as the ordered claims): [`mirror_pair`] makes them from
//! the FC scene with [`super::layouts::candidate_scene`]. The claim ([`claim_sliding`]) writes
//! [`SweepConfig::report_dir`]`("claim_sliding")` (quick default `report/quick/`, `--full`
//! `report/`), another reading than the default under `<report root>/readings/<reading>/`.
//! Every run records the
//! bottom plate densely ([`crate::observe::sliding`]: definitions of the sliding instants,
//! layers, stick-slip measure and `gamma+-` are there, fixed before any run) over its whole
//! measured window, measures the centre-of-mass drift like every DEM claim, and for ordered
//! packings runs the structure probe from the start of the vibration so that every analysed
//! window carries its intact fraction: a verdict on a broken structure is labelled as such.
//!
//! The decision rules ([`sliding_carries_displacement`], [`stick_slip_between_layers`],
//! [`drift_towards_lower_friction`], [`mirror_swaps_gammas`]) are functions of the runs'
//! results with every threshold a named constant here; their cores ([`decide_fraction`],
//! [`decide_stick_slip`], [`decide_binomial`]) are plain functions of numbers.

use super::harness::{self, Plan, SweepConfig};
use super::layouts::Candidate;
use super::rules::{
    combine, decide_binomial, FRACTION_PASS, INTACT_WINDOW_FRACTION, SIGNIFICANCE_K, WILSON_Z,
};
use super::run::{
    member_key, member_scene, steps, structure_spec, RunResult, Timing, Windows,
    SLIDING_RESULT_FORMAT,
};
use crate::build::{build_valid, BuildOptions};
use crate::model::lattice::Layout;
use crate::observe::sliding::{
    self, analyse, classes, cumulative, Cumulative, Definition, GrainContactSample, Layers,
    SlideClass, SlidingAnalysis, SlidingRecorder, DENSE_EVERY_STEPS,
};
use crate::observe::{self, drift::CmDrift, structure, Observer};
use crate::scene::Scene;
use crate::study::error::StudyError;
use crate::util::plot::{save_panels_png, Figure, Series};
use crate::util::stats;
use crate::verdict::{Check, Verdict};
use serde::{Deserialize, Serialize};
use serde_json::json;
use std::path::{Path, PathBuf};

/// The paper's `Gamma` of Fig. 4a-c (BL).
pub const PAPER_GAMMA: f64 = 1.25;
/// The `Gamma` where today's BL/BR (reading `plate_mirror-settle`, the committed scenes') keep
/// their layout and drift (`report/claim_mirror`: BL
/// -0.037, BR +0.038 mm/s at 0.7; the structure probe finds them broken within about 0.1 s at
/// `Gamma >= 1.0`).
pub const DRIFT_GAMMA: f64 = 0.7;
/// The ordered runs' `Gamma`.
pub const ORDERED_GAMMAS: [f64; 2] = [DRIFT_GAMMA, PAPER_GAMMA];
/// The random packings' `Gamma` (the issue's 0.7 and 1.5).
pub const RANDOM_GAMMAS: [f64; 2] = [0.7, 1.5];

/// The labels of the mirror pair.
pub const MIRROR_LABELS: [&str; 2] = ["bl", "br"];
/// The random scene's default file.
pub const DEFAULT_RANDOM_SCENE: &str = "quasi2d_random";

/// Length of the Fig. 4a/4c excerpt kept per run, from the start of the measured window, s
/// (10 driving periods).
pub const FIGURE_SECONDS: f64 = 0.1;
/// Length of the per-grain excerpt kept per run, s (5 periods).
pub const DETAIL_SECONDS: f64 = 0.05;

/// "Most of the net displacement": the sliding fraction must exceed one half.
pub const MOST_FRACTION: f64 = 0.5;
/// The smallest stick-slip excess (rise or drop over the surrogate, in units of the bottom
/// layer's displacement over the same time) that counts as an effect: 10 %.
pub const MIN_RELATIVE_EFFECT: f64 = 0.1;
/// A run enters the stick-slip check with at least this many sliding ends.
pub const MIN_EVENTS: usize = 10;
/// Ordered (lattice) or random (poured) packing: decides the layer rule.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Family {
    Ordered,
    Random,
}

impl Family {
    pub fn as_str(self) -> &'static str {
        match self {
            Family::Ordered => "ordered",
            Family::Random => "random",
        }
    }
}

/// What the structure probe saw over a run's analysed window (ordered packings).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StructureState {
    /// Fraction of the analysed window covered by intact segments.
    pub intact_fraction: f64,
    /// Survival time from the start of the vibration, s (censored when `never_broke`).
    #[serde(deserialize_with = "crate::util::serde_nan::f64")]
    pub survival_time: f64,
    pub never_broke: bool,
    /// Whether the layout was intact at the start of the analysed window (the layers were
    /// taken from that snapshot).
    pub intact_at_start: bool,
}

/// The Fig. 4a/4c excerpt of a run: the first [`FIGURE_SECONDS`] of the dense record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Excerpt {
    /// Time from the start of the measured window, s.
    pub t: Vec<f64>,
    /// Summed `F_c = mu |F^N| - |F^T_x|`, N.
    pub fc: Vec<f64>,
    /// `mu |F^N|`, N.
    pub cap: Vec<f64>,
    pub class: Vec<SlideClass>,
    pub class_cap: Vec<SlideClass>,
    /// `Delta X(t) - Delta X(t_0)`, m.
    pub delta_x: Vec<f64>,
}

/// What one run leaves behind.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SlidingResult {
    pub label: String,
    pub family: Family,
    pub gamma: f64,
    pub seed: u64,
    /// The centre-of-mass drift over the measured window, as in every DEM claim.
    pub drift: RunResult,
    pub analysis: SlidingAnalysis,
    pub structure: Option<StructureState>,
    pub excerpt: Excerpt,
    /// Fig. 4b curves over the whole window, every half period.
    pub cumulative: Cumulative,
    /// Fig. 3f-h: binned `F^T_x` (N) against the bottom layer's summed `v_x` (m/s).
    pub binned: Vec<(f64, f64)>,
    /// Every plate contact in the first [`DETAIL_SECONDS`] (per grain).
    pub detail: Vec<GrainContactSample>,
    /// Wall-clock seconds of the run.
    pub wall_seconds: f64,
}

impl SlidingResult {
    /// The run's drift is significant on its own (`|<V_x^CM>| > SIGNIFICANCE_K se`).
    pub fn drifts(&self) -> bool {
        self.drift.drifts()
    }

    /// The analysed window counts as intact ([`INTACT_WINDOW_FRACTION`]); `None` for random
    /// packings.
    pub fn intact(&self) -> Option<bool> {
        self.structure
            .as_ref()
            .map(|s| s.intact_fraction >= INTACT_WINDOW_FRACTION)
    }

    /// A result from an analysis alone (tests and what-if analyses): drift `vx_mean +- vx_se`
    /// over `measured` seconds, no structure, empty figures.
    pub fn synthetic(
        label: &str,
        family: Family,
        gamma: f64,
        seed: u64,
        vx_mean: f64,
        vx_se: f64,
        analysis: SlidingAnalysis,
    ) -> SlidingResult {
        SlidingResult {
            label: label.into(),
            family,
            gamma,
            seed,
            drift: RunResult::synthetic(label, gamma, seed, vx_mean, vx_se, 1.0, 1.0),
            analysis,
            structure: None,
            excerpt: Excerpt {
                t: Vec::new(),
                fc: Vec::new(),
                cap: Vec::new(),
                class: Vec::new(),
                class_cap: Vec::new(),
                delta_x: Vec::new(),
            },
            cumulative: Cumulative {
                t: Vec::new(),
                sliding: Vec::new(),
                other: Vec::new(),
                x_cm: Vec::new(),
            },
            binned: Vec::new(),
            detail: Vec::new(),
            wall_seconds: 0.0,
        }
    }
}

/// One sweep member: a scene at one `Gamma` with one seed, its plate recorded densely.
#[derive(Debug, Clone)]
pub struct SlidingRun {
    pub label: String,
    pub family: Family,
    pub scene: Scene,
    pub gamma: f64,
    pub seed: u64,
    pub timing: Timing,
    key: String,
}

impl SlidingRun {
    /// The member for `base` at `gamma` with `seed` (the scene's own output section is
    /// ignored; its duration becomes the transient plus the measured window).
    pub fn new(
        label: &str,
        family: Family,
        base: &Scene,
        gamma: f64,
        seed: u64,
        timing: Timing,
    ) -> Result<SlidingRun, String> {
        if !(gamma >= 0.0 && gamma.is_finite()) {
            return Err(format!("Gamma {gamma}: must be finite and >= 0"));
        }
        if !(timing.block > 0.0 && timing.sample > 0.0 && timing.transient >= 0.0) {
            return Err(format!(
                "timing {timing:?}: need block > 0, sample > 0, transient >= 0"
            ));
        }
        if !(timing.measure >= 2.0 * timing.block && timing.measure.is_finite()) {
            return Err(format!(
                "measured time {} s must hold at least two blocks of {} s",
                timing.measure, timing.block
            ));
        }
        if family == Family::Ordered {
            let valid = base.validate(label).map_err(|e| e.to_string())?;
            if structure_spec(&valid).is_none() {
                return Err(format!(
                    "{label}: an ordered family needs a hexagonal scene (the layers come from its lattice)"
                ));
            }
        }
        let scene = member_scene(base, gamma, seed, timing);
        let key = member_key(
            label,
            gamma,
            seed,
            &scene,
            &format!(
                "sliding{SLIDING_RESULT_FORMAT}|{family:?}|{timing:?}|{DENSE_EVERY_STEPS}|{}|{}|{}",
                sliding::SLIDING_EPS,
                FIGURE_SECONDS,
                crate::verdict::crate_version()
            ),
        )?;
        Ok(SlidingRun {
            key,
            label: label.to_string(),
            family,
            scene,
            gamma,
            seed,
            timing,
        })
    }

    /// The stable key of the member.
    pub fn key(&self) -> &str {
        &self.key
    }

    /// Run: the transient (with the structure probe for ordered packings), the layers at the
    /// start of the measured window, then the window with the centre-of-mass drift, the dense
    /// plate record over all of it and the per-grain record over its first
    /// [`DETAIL_SECONDS`].
    pub fn execute(&self) -> Result<SlidingResult, String> {
        let started = std::time::Instant::now();
        let file = format!("{} (Gamma {}, seed {})", self.label, self.gamma, self.seed);
        let err = |e: String| format!("{file}: {e}");
        let valid = self.scene.validate(&file).map_err(|e| e.to_string())?;
        let mut sim =
            build_valid(&valid, &BuildOptions::default()).map_err(|e| err(e.to_string()))?;
        let dt = sim.dt;
        let Windows {
            sample_steps,
            block_samples,
            block_steps,
            n_blocks,
            ..
        } = Windows::new(self.timing, dt);
        let every = DENSE_EVERY_STEPS;
        // the dense record starts one sample before the measured window, so that its
        // increments cover the window exactly
        let transient_steps = steps(self.timing.transient, dt).max(every);
        let bottom = observe::bottom_wall(&sim).ok_or_else(|| {
            err("the sliding claim needs a bottom plate (a wall facing against gravity)".into())
        })?;
        let spec = match self.family {
            Family::Ordered => Some(
                structure_spec(&valid)
                    .ok_or_else(|| err("an ordered family needs a hexagonal scene".into()))?,
            ),
            Family::Random => None,
        };
        let mut probe = match &spec {
            Some(s) => Some(
                structure::StructureProbe::start(
                    &sim,
                    s.clone(),
                    steps(structure::SNAPSHOT_SECONDS, dt),
                )
                .map_err(|e| err(e.to_string()))?,
            ),
            None => None,
        };
        let run_err = |e: crate::util::error::RunError| err(e.to_string());
        let pre = transient_steps - every;
        match probe.as_mut() {
            Some(p) => observe::drive(&mut sim, pre, &mut [p]).map_err(run_err)?,
            None => sim.run(pre).map_err(run_err)?,
        }
        let (layers, intact_at_start) = match &spec {
            Some(s) => {
                let snap = structure::match_state(s, &sim.state, sim.geom.periods()[0])
                    .map_err(|e| err(e.to_string()))?;
                (
                    Layers::from_snapshot(&snap).map_err(|e| err(e.to_string()))?,
                    snap.intact,
                )
            }
            None => (
                Layers::by_height(&sim, bottom).map_err(|e| err(e.to_string()))?,
                false,
            ),
        };
        let s0 = sim.step;
        let window_steps = n_blocks * block_steps;
        let s1 = s0 + every + window_steps;
        let mut dense = SlidingRecorder::new(
            &sim,
            bottom,
            every,
            &[(s0, s1)],
            Some(layers.clone()),
            false,
        )
        .map_err(|e| err(e.to_string()))?;
        let d_end = s0 + every + steps(DETAIL_SECONDS, dt).min(window_steps);
        let mut detail =
            SlidingRecorder::new(&sim, bottom, every, &[(s0 + every, d_end)], None, true)
                .map_err(|e| err(e.to_string()))?;
        {
            let mut obs: Vec<&mut dyn Observer> = vec![&mut dense];
            if let Some(p) = probe.as_mut() {
                obs.push(p);
            }
            observe::drive(&mut sim, every, &mut obs).map_err(run_err)?;
        }
        let mut cm = CmDrift::start(&sim, sample_steps, block_samples);
        {
            let mut obs: Vec<&mut dyn Observer> = vec![&mut cm, &mut dense, &mut detail];
            if let Some(p) = probe.as_mut() {
                obs.push(p);
            }
            observe::drive(&mut sim, window_steps, &mut obs).map_err(run_err)?;
        }
        let rec = dense.finish();
        let dense_block = ((block_steps as f64 / every as f64).round() as usize).max(1);
        let analysis = analyse(&rec, dense_block);
        let d = cm.finish();
        let structure = match probe {
            Some(p) => {
                let record = p.finish().map_err(|e| err(e.to_string()))?;
                let t0 = transient_steps as f64 * dt;
                let t1 = (transient_steps + window_steps) as f64 * dt;
                let intact = structure::intact_drift(&record, t0, t1, 1);
                Some(StructureState {
                    intact_fraction: intact.intact_fraction,
                    survival_time: record.track.survival_time.unwrap_or(f64::NAN),
                    never_broke: record.track.never_broke,
                    intact_at_start,
                })
            }
            None => None,
        };
        let fc_classes = classes(&rec, Definition::FcSummed);
        let cap_classes = classes(&rec, Definition::CapAll);
        let dts = every as f64 * dt;
        let nfig = (((FIGURE_SECONDS / dts).round() as usize) + 1).min(rec.samples.len());
        let s_first = rec.samples.first().copied().unwrap_or_default();
        let dx0 = s_first.x_bottom - s_first.x_second;
        let excerpt = Excerpt {
            t: (0..nfig).map(|i| i as f64 * dts).collect(),
            fc: rec.samples[..nfig].iter().map(|s| s.fc(rec.mu)).collect(),
            cap: rec.samples[..nfig]
                .iter()
                .map(|s| rec.mu * s.normal.abs())
                .collect(),
            class: fc_classes[..nfig].to_vec(),
            class_cap: cap_classes[..nfig].to_vec(),
            delta_x: rec.samples[..nfig]
                .iter()
                .map(|s| s.x_bottom - s.x_second - dx0)
                .collect(),
        };
        let stride = ((rec.period_samples() / 2.0).round() as usize).max(1);
        let cumulative = cumulative(&rec.samples, &fc_classes, dts, stride);
        let pts: Vec<[f32; 3]> = rec
            .samples
            .iter()
            .map(|s| [s.tangential_x as f32, s.vx_bottom as f32, s.normal as f32])
            .collect();
        let binned = harness::binned_force(&pts, 30);
        let detail = detail.finish().grains;
        Ok(SlidingResult {
            label: self.label.clone(),
            family: self.family,
            gamma: self.gamma,
            seed: self.seed,
            drift: RunResult {
                label: self.label.clone(),
                gamma: self.gamma,
                seed: self.seed,
                grains: sim.state.len(),
                measured: d.measured,
                block: d.block,
                vx_mean: d.vx_mean,
                vx_se: d.vx_se,
                vx_blocks: d.vx_blocks,
                vx_var: d.vx_var,
                vx_var_se: d.vx_var_se,
                wall_seconds: started.elapsed().as_secs_f64(),
                ..RunResult::default()
            },
            analysis,
            structure,
            excerpt,
            cumulative,
            binned,
            detail,
            wall_seconds: started.elapsed().as_secs_f64(),
        })
    }
}

impl harness::Timed for SlidingResult {
    fn without_times(&self) -> Self {
        SlidingResult {
            wall_seconds: 0.0,
            drift: self.drift.without_times(),
            ..self.clone()
        }
    }
}

impl crate::study::sweep::Member for SlidingRun {
    type Output = SlidingResult;
    fn key(&self) -> String {
        self.key.clone()
    }
    fn run(&self) -> Result<SlidingResult, String> {
        self.execute()
    }
}

/// One family of runs: a label, its packing kind and its scene.
#[derive(Debug, Clone)]
pub struct FamilySpec {
    pub label: String,
    pub family: Family,
    pub scene: Scene,
    /// Where the scene came from (file stem), for the summary.
    pub source: String,
}

/// The members: every family at each of its `Gamma` with every seed, in that order.
pub fn members(
    families: &[(FamilySpec, Vec<f64>)],
    seeds: &[u64],
    timing: Timing,
) -> Result<Vec<SlidingRun>, String> {
    let mut out = Vec::new();
    for (f, gammas) in families {
        for &g in gammas {
            for &s in seeds {
                out.push(SlidingRun::new(&f.label, f.family, &f.scene, g, s, timing)?);
            }
        }
    }
    Ok(out)
}

/// The core of [`sliding_carries_displacement`]: per-run sliding fractions `(f, se)` of the
/// qualifying runs and their mean sliding time fraction. Reproduced when the combined
/// fraction's lower bound `f - SIGNIFICANCE_K se` exceeds both [`MOST_FRACTION`] and the time
/// fraction (the sliding instants carry most of the displacement, and more than their share
/// of the time); not reproduced when its upper bound `f + SIGNIFICANCE_K se` is below
/// [`MOST_FRACTION`]; otherwise (or without runs, or without an error) inconclusive. Returns
/// the verdict, the fraction and its error.
pub fn decide_fraction(fracs: &[(f64, f64)], time_fraction: f64) -> (Verdict, f64, f64) {
    let (f, se) = combine(fracs);
    if fracs.is_empty() || !f.is_finite() || !se.is_finite() {
        return (Verdict::Inconclusive, f, se);
    }
    let lo = f - SIGNIFICANCE_K * se;
    let hi = f + SIGNIFICANCE_K * se;
    let v = if lo > MOST_FRACTION && lo > time_fraction {
        Verdict::Reproduced
    } else if hi < MOST_FRACTION {
        Verdict::NotReproduced
    } else {
        Verdict::Inconclusive
    };
    (v, f, se)
}

/// The core of [`stick_slip_between_layers`]: per-run relative excesses `(value, se)` of the
/// rise and of the drop over the surrogate. Reproduced when both combined excesses exceed
/// `SIGNIFICANCE_K se`; not reproduced when either one's upper bound `x + SIGNIFICANCE_K se`
/// is below [`MIN_RELATIVE_EFFECT`]; otherwise inconclusive. Returns the verdict and the
/// combined `(rise, rise_se, drop, drop_se)`.
pub fn decide_stick_slip(rise: &[(f64, f64)], drop: &[(f64, f64)]) -> (Verdict, [f64; 4]) {
    let (r, rs) = combine(rise);
    let (d, ds) = combine(drop);
    let nums = [r, rs, d, ds];
    if rise.is_empty() || drop.is_empty() || nums.iter().any(|x| !x.is_finite()) {
        return (Verdict::Inconclusive, nums);
    }
    let k = SIGNIFICANCE_K;
    let v = if r > k * rs && d > k * ds {
        Verdict::Reproduced
    } else if r + k * rs < MIN_RELATIVE_EFFECT || d + k * ds < MIN_RELATIVE_EFFECT {
        Verdict::NotReproduced
    } else {
        Verdict::Inconclusive
    };
    (v, nums)
}

fn group(results: &[SlidingResult], family: Family, gamma: f64) -> Vec<&SlidingResult> {
    results
        .iter()
        .filter(|r| r.family == family && r.gamma.to_bits() == gamma.to_bits())
        .collect()
}

/// The structure label of a group of runs: `n/a` for random packings, else `intact` when every
/// run's analysed window is intact ([`INTACT_WINDOW_FRACTION`]), `broken` when none is,
/// `partly broken` otherwise; with the mean intact fraction.
pub fn structure_label(runs: &[&SlidingResult]) -> (String, serde_json::Value) {
    let fr: Vec<f64> = runs
        .iter()
        .filter_map(|r| r.structure.as_ref().map(|s| s.intact_fraction))
        .collect();
    if fr.is_empty() {
        return (
            "n/a (random packing)".into(),
            json!({"label": "n/a", "runs_with_probe": 0}),
        );
    }
    let intact = runs.iter().filter(|r| r.intact() == Some(true)).count();
    let label = if intact == fr.len() {
        "intact"
    } else if intact == 0 {
        "broken"
    } else {
        "partly broken"
    };
    let mean = stats::mean(&fr);
    (
        format!(
            "structure {label}: intact over {:.0} % of the analysed windows on average, {intact} of {} runs intact (>= {:.0} % of the window)",
            100.0 * mean,
            fr.len(),
            100.0 * INTACT_WINDOW_FRACTION
        ),
        json!({"label": label, "mean_intact_fraction": mean, "runs_intact": intact,
            "runs_with_probe": fr.len(), "intact_fractions": fr}),
    )
}

fn group_name(family: Family, gamma: f64) -> String {
    format!("{}_G{gamma}", family.as_str())
}

/// The sliding instants carry the net displacement (Fig. 4b) for the runs of `family` at
/// `gamma` whose drift is significant on its own: `Delta X^b_sl / Delta X_cm` per run with
/// its block error, combined over the runs and decided by [`decide_fraction`] (verdicts'
/// definition, [`Definition::FcSummed`] in contact); the cap definition and the literal reading
/// (sliding or flight) are shown beside it.
pub fn sliding_carries_displacement(
    results: &[SlidingResult],
    family: Family,
    gamma: f64,
) -> Check {
    let runs = group(results, family, gamma);
    let q: Vec<&&SlidingResult> = runs.iter().filter(|r| r.drifts()).collect();
    let fr: Vec<(f64, f64)> = q
        .iter()
        .map(|r| {
            let f = r.analysis.fractions.sliding;
            (f.value, f.se)
        })
        .collect();
    let time: Vec<f64> = q
        .iter()
        .map(|r| r.analysis.decomposition.time_sliding)
        .collect();
    let tf = stats::mean(&time);
    let (verdict, f, se) = decide_fraction(&fr, if tf.is_finite() { tf } else { 0.0 });
    let beside = |sel: &dyn Fn(&SlidingResult) -> (f64, f64)| {
        let v: Vec<(f64, f64)> = q.iter().map(|r| sel(r)).collect();
        let (m, s) = combine(&v);
        json!({"mean": m, "se": s})
    };
    let (label, sdet) = structure_label(&runs);
    Check {
        name: format!("sliding_carries_displacement_{}", group_name(family, gamma)),
        statement: format!(
            "the main contribution to the irreversible motion occurs when F_c ~ 0: Delta X^b_sl \
             accounts for most of X_cm's net displacement, Delta X^b_ot for little \
             [{} packings, Gamma {gamma}; {label}]",
            family.as_str()
        ),
        criterion: format!(
            "runs drifting on their own (|<Vx_cm>| > {SIGNIFICANCE_K} se); per run f = Delta X^b_sl / \
             Delta X_cm (sliding: F_c <= {} mu|F^N| on the summed plate forces, plate touched; \
             block errors), combined over runs (se = max(spread/sqrt(n), pooled)); reproduced if \
             f - {SIGNIFICANCE_K} se > {MOST_FRACTION} and > the sliding time fraction, \
             not_reproduced if f + {SIGNIFICANCE_K} se < {MOST_FRACTION}, else inconclusive; value = f",
            sliding::SLIDING_EPS
        ),
        verdict,
        value: f,
        details: json!({
            "se": se,
            "qualifying_runs": q.len(),
            "runs": runs.len(),
            "sliding_time_fraction": tf,
            "other_fraction": beside(&|r| (r.analysis.fractions.other.value, r.analysis.fractions.other.se)),
            "cap_definition_fraction": beside(&|r| (r.analysis.fractions_cap.sliding.value, r.analysis.fractions_cap.sliding.se)),
            "literal_sliding_or_flight_fraction": beside(&|r| (r.analysis.fractions.sliding_or_flight.value, r.analysis.fractions.sliding_or_flight.se)),
            "structure": sdet,
            "per_run": runs.iter().map(|r| json!({
                "label": r.label, "seed": r.seed, "vx_mean": r.drift.vx_mean, "z": r.drift.z(),
                "drifts": r.drifts(),
                "f_sliding": r.analysis.fractions.sliding.value,
                "f_sliding_se": r.analysis.fractions.sliding.se,
                "f_other": r.analysis.fractions.other.value,
                "f_cap": r.analysis.fractions_cap.sliding.value,
                "f_sliding_or_flight": r.analysis.fractions.sliding_or_flight.value,
                "time_sliding": r.analysis.decomposition.time_sliding,
                "time_flight": r.analysis.decomposition.time_flight,
                "time_sliding_cap": r.analysis.decomposition_cap.time_sliding,
                "agreement_fc_cap": r.analysis.agreement,
                "intact_fraction": r.structure.as_ref().map(|s| s.intact_fraction),
            })).collect::<Vec<_>>(),
        }),
    }
}

/// Stick-slip between the two lowest layers (Fig. 4c) for the runs of `family` at `gamma`
/// with at least [`MIN_EVENTS`] sliding ends: the relative rise and drop of `Delta X` at the
/// ends of sliding intervals over the time-shifted surrogate
/// ([`crate::observe::sliding::StickSlip`]), combined over runs and decided by
/// [`decide_stick_slip`]; the cap definition shown beside it.
pub fn stick_slip_between_layers(results: &[SlidingResult], family: Family, gamma: f64) -> Check {
    let runs = group(results, family, gamma);
    let q: Vec<&crate::observe::sliding::StickSlip> = runs
        .iter()
        .filter_map(|r| r.analysis.stick_slip.as_ref())
        .filter(|s| s.events >= MIN_EVENTS)
        .collect();
    let rise: Vec<(f64, f64)> = q.iter().map(|s| (s.rel_rise, s.rel_rise_se)).collect();
    let drop: Vec<(f64, f64)> = q.iter().map(|s| (s.rel_drop, s.rel_drop_se)).collect();
    let (verdict, nums) = decide_stick_slip(&rise, &drop);
    let cap: Vec<&crate::observe::sliding::StickSlip> = runs
        .iter()
        .filter_map(|r| r.analysis.stick_slip_cap.as_ref())
        .filter(|s| s.events >= MIN_EVENTS)
        .collect();
    let cr = combine(
        &cap.iter()
            .map(|s| (s.rel_rise, s.rel_rise_se))
            .collect::<Vec<_>>(),
    );
    let cd = combine(
        &cap.iter()
            .map(|s| (s.rel_drop, s.rel_drop_se))
            .collect::<Vec<_>>(),
    );
    let (label, sdet) = structure_label(&runs);
    Check {
        name: format!("stick_slip_between_layers_{}", group_name(family, gamma)),
        statement: format!(
            "the difference Delta X of the mean x of the lowest layer and the one above it slowly \
             increases during the sliding of the bottom layer and suddenly decreases when the sliding \
             condition ceases [{} packings, Gamma {gamma}; {label}]",
            family.as_str()
        ),
        criterion: format!(
            "runs with >= {MIN_EVENTS} ends of sliding intervals (>= {} sliding samples); per run the \
             rise D(0) - D(-w) and the drop D(0) - D(+w) of the oriented Delta X at the ends, w = {} \
             period, minus the same at ends shifted by j/{} period (j = 1..{}), over the bottom \
             layer's |displacement| in w; combined over runs; reproduced if both > {SIGNIFICANCE_K} se, \
             not_reproduced if either + {SIGNIFICANCE_K} se < {MIN_RELATIVE_EFFECT}, else \
             inconclusive; value = relative drop excess",
            sliding::MIN_SLIDE_SAMPLES,
            sliding::RISE_DROP_PERIOD_FRACTION,
            sliding::SURROGATE_SHIFTS,
            sliding::SURROGATE_SHIFTS - 1
        ),
        verdict,
        value: nums[2],
        details: json!({
            "qualifying_runs": q.len(), "runs": runs.len(),
            "rel_rise": nums[0], "rel_rise_se": nums[1], "rel_drop": nums[2], "rel_drop_se": nums[3],
            "cap_definition": {"rel_rise": cr.0, "rel_rise_se": cr.1, "rel_drop": cd.0, "rel_drop_se": cd.1, "runs": cap.len()},
            "structure": sdet,
            "per_run": runs.iter().map(|r| {
                let s = r.analysis.stick_slip.as_ref();
                json!({"label": r.label, "seed": r.seed,
                    "events": s.map(|s| s.events), "rel_rise": s.map(|s| s.rel_rise),
                    "rel_drop": s.map(|s| s.rel_drop), "rise_m": s.map(|s| s.rise),
                    "drop_m": s.map(|s| s.drop), "rise_surrogate_m": s.map(|s| s.rise_surrogate),
                    "drop_surrogate_m": s.map(|s| s.drop_surrogate), "scale_m": s.map(|s| s.scale),
                    "intact_fraction": r.structure.as_ref().map(|s| s.intact_fraction)})
            }).collect::<Vec<_>>(),
        }),
    }
}

/// The drift points to the side of lower friction (Fig. 3f-h with Fig. 2d): over every run
/// (ordered and random) whose drift is significant and whose `gamma+ - gamma-` (against the
/// bottom layer's `v_x`) is significant, the fraction with `sign(<V_x^CM>) = -sign(gamma+ -
/// gamma-)`, decided by [`decide_binomial`]. In a steady state this is an identity of momentum
/// balance (module docs of [`crate::observe::sliding`]): the check confirms the paper's
/// statement but adds no evidence beyond the sign of the drift.
pub fn drift_towards_lower_friction(results: &[SlidingResult]) -> Check {
    let mut rows = Vec::new();
    let (mut n, mut k, mut drifting) = (0usize, 0usize, 0usize);
    for r in results {
        let g = r.analysis.gammas_bottom;
        let sig = g.significant(SIGNIFICANCE_K);
        let ok = (r.drift.vx_mean > 0.0) == (g.diff < 0.0);
        if r.drifts() {
            drifting += 1;
            if sig {
                n += 1;
                k += ok as usize;
            }
        }
        rows.push(json!({"label": r.label, "gamma": r.gamma, "seed": r.seed,
            "vx_mean": r.drift.vx_mean, "z": r.drift.z(), "gamma_plus": g.plus,
            "gamma_minus": g.minus, "diff_se": g.diff_se, "asymmetry_significant": sig,
            "towards_lower_gamma": ok,
            "gamma_plus_touching": r.analysis.gammas_touching.plus,
            "gamma_minus_touching": r.analysis.gammas_touching.minus,
            "intact_fraction": r.structure.as_ref().map(|s| s.intact_fraction)}));
    }
    let (verdict, p, ci) = decide_binomial(k, n);
    let broken = results
        .iter()
        .filter(|r| r.drifts() && r.intact() == Some(false))
        .count();
    Check {
        name: "drift_towards_lower_friction".into(),
        statement: format!(
            "the drift occurs towards lower friction: gamma+- = |<F^T_x | v_x >< 0>| / |<v_x | v_x >< 0>| \
             is lower on the side the packing drifts to [ordered and random; {broken} of the \
             drifting runs are ordered runs on a broken structure]"
        ),
        criterion: format!(
            "runs with |<Vx_cm>| > {SIGNIFICANCE_K} se and |gamma+ - gamma-| > {SIGNIFICANCE_K} se \
             (v_x summed over the bottom layer, block errors); fraction p drifting towards the lower \
             gamma; reproduced if p >= {FRACTION_PASS} and the Wilson interval (z = {WILSON_Z}) lies \
             above 0.5, not_reproduced if it lies below {FRACTION_PASS}, else inconclusive; value = p"
        ),
        verdict,
        value: p,
        details: json!({"qualifying_runs": n, "agreeing": k, "drifting_runs": drifting,
            "wilson_interval": [ci.0, ci.1], "runs": rows,
            "note": "identity (crate::observe::sliding docs): when the time mean of F^T_x over the window \
                vanishes (steady state, the plate the only horizontal force), gamma+ / gamma- = \
                sum(|v_x|; v_x < 0) / sum(v_x; v_x > 0) whatever the force law, so gamma+ < gamma- exactly \
                when the bottom layer's mean v_x is positive: the check restates the sign of the drift"}),
    }
}

/// Mirrored layouts swap `gamma+` and `gamma-` (Fig. 3f): for every seed and `Gamma` at which
/// both runs of the mirror pair have a significant `gamma+ - gamma-`, the fraction with opposite
/// signs, decided by [`decide_binomial`].
pub fn mirror_swaps_gammas(results: &[SlidingResult], pair: [&str; 2]) -> Check {
    let mut rows = Vec::new();
    let (mut n, mut k) = (0usize, 0usize);
    for a in results.iter().filter(|r| r.label == pair[0]) {
        let Some(b) = results.iter().find(|r| {
            r.label == pair[1] && r.seed == a.seed && r.gamma.to_bits() == a.gamma.to_bits()
        }) else {
            continue;
        };
        let (ga, gb) = (a.analysis.gammas_bottom, b.analysis.gammas_bottom);
        let both = ga.significant(SIGNIFICANCE_K) && gb.significant(SIGNIFICANCE_K);
        let swapped = ga.diff * gb.diff < 0.0;
        if both {
            n += 1;
            k += swapped as usize;
        }
        rows.push(json!({"gamma": a.gamma, "seed": a.seed, "diff_a": ga.diff,
            "diff_a_se": ga.diff_se, "diff_b": gb.diff, "diff_b_se": gb.diff_se,
            "both_significant": both, "swapped": swapped,
            "intact_a": a.structure.as_ref().map(|s| s.intact_fraction),
            "intact_b": b.structure.as_ref().map(|s| s.intact_fraction)}));
    }
    let (verdict, p, ci) = decide_binomial(k, n);
    Check {
        name: "mirror_swaps_gammas".into(),
        statement: format!(
            "the frictional asymmetry is inverted under z-reflection of the packing: {} and {} swap \
             gamma+ and gamma-",
            pair[0].to_uppercase(),
            pair[1].to_uppercase()
        ),
        criterion: format!(
            "pairs ({a}, {b}) with the same seed and Gamma where both |gamma+ - gamma-| > \
             {SIGNIFICANCE_K} se; fraction p with opposite signs; reproduced if p >= {FRACTION_PASS} \
             and the Wilson interval (z = {WILSON_Z}) lies above 0.5, not_reproduced if it lies below \
             {FRACTION_PASS}, else inconclusive; value = p",
            a = pair[0],
            b = pair[1]
        ),
        verdict,
        value: p,
        details: json!({"qualifying_pairs": n, "swapped": k, "wilson_interval": [ci.0, ci.1],
            "pairs": rows}),
    }
}

/// The groups `(family, Gamma)` present in `results`, in order of first appearance.
pub fn groups(results: &[SlidingResult]) -> Vec<(Family, f64)> {
    let mut out: Vec<(Family, f64)> = Vec::new();
    for r in results {
        if !out
            .iter()
            .any(|g| g.0 == r.family && g.1.to_bits() == r.gamma.to_bits())
        {
            out.push((r.family, r.gamma));
        }
    }
    out
}

/// Every check of the claim: per group the displacement and the stick-slip checks, then the
/// two asymmetry checks.
pub fn checks(results: &[SlidingResult]) -> Vec<Check> {
    let mut out = Vec::new();
    for (f, g) in groups(results) {
        out.push(sliding_carries_displacement(results, f, g));
    }
    for (f, g) in groups(results) {
        out.push(stick_slip_between_layers(results, f, g));
    }
    out.push(drift_towards_lower_friction(results));
    out.push(mirror_swaps_gammas(results, MIRROR_LABELS));
    out
}

/// `claim_sliding --help`: the runs, the checks, the sizes and the measured cost.
pub fn help() -> String {
    let mut shown = Vec::new();
    for (f, g) in [
        (Family::Ordered, DRIFT_GAMMA),
        (Family::Random, RANDOM_GAMMAS[0]),
    ] {
        shown.push(sliding_carries_displacement(&[], f, g));
        shown.push(stick_slip_between_layers(&[], f, g));
    }
    shown.push(drift_towards_lower_friction(&[]));
    shown.push(mirror_swaps_gammas(&[], MIRROR_LABELS));
    format!(
        "BL and BR of --reading (made from the FC scene of --scenes, as in claim_symmetry and claim_mirror) at \
         Gamma {} (--gammas), random packings at Gamma {} (--random-gammas). The plate is recorded every \
         {DENSE_EVERY_STEPS} steps over every measured window; ordered runs carry the structure probe's intact \
         fraction, and a verdict on a broken structure says so. The first two checks are made for every family \
         and Gamma (shown here for one of each).\n\n{}\n\n{} The default takes a few minutes on 2 cores. Another \
         reading than the default writes under <report>/readings/<reading>/. {}",
        super::harness::gammas_text(&ORDERED_GAMMAS),
        super::harness::gammas_text(&RANDOM_GAMMAS),
        harness::checks_help(&shown),
        sizes().help("seeds"),
        harness::resume_help(super::SLIDING.runs_dir())
    )
}

/// The sizes of the sweep: default and `--full`.
pub fn sizes() -> harness::Sizes {
    let timing = Timing {
        transient: 1.0,
        measure: 5.0,
        block: 1.0,
        sample: super::ordered::SAMPLE_SECONDS,
    };
    harness::Sizes {
        gammas: ORDERED_GAMMAS.to_vec(),
        seeds: 3,
        timing,
        full_gammas: ORDERED_GAMMAS.to_vec(),
        full_seeds: 10,
        full_timing: Timing {
            measure: 20.0,
            ..timing
        },
    }
}

/// The first run of a group, preferring `label` (for the example panels).
fn example<'a>(
    results: &'a [SlidingResult],
    family: Family,
    gamma: f64,
    label: &str,
) -> Option<&'a SlidingResult> {
    let g = group(results, family, gamma);
    g.iter()
        .find(|r| r.label == label)
        .or_else(|| g.first())
        .copied()
}

fn marks(t: &[f64], y: &[f64], c: &[SlideClass], want: SlideClass, scale: f64) -> Vec<(f64, f64)> {
    t.iter()
        .zip(y)
        .zip(c)
        .filter(|(_, &cl)| cl == want)
        .map(|((&t, &y), _)| (t * 1e3, y * scale))
        .collect()
}

/// Write `runs.csv` and the figures into `dir`; returns the figures with captions.
pub fn write_outputs(
    dir: &Path,
    results: &[SlidingResult],
) -> Result<Vec<(String, String)>, StudyError> {
    std::fs::create_dir_all(dir).map_err(|e| StudyError::io("create", dir, e))?;
    let rows: Vec<Vec<String>> = results
        .iter()
        .map(|r| {
            let a = &r.analysis;
            let ss = a.stick_slip.as_ref();
            vec![
                r.label.clone(),
                r.gamma.to_string(),
                r.seed.to_string(),
                r.drift.vx_mean.to_string(),
                r.drift.vx_se.to_string(),
                a.decomposition.dx_cm.to_string(),
                a.decomposition.dx_sliding.to_string(),
                a.decomposition.dx_stuck.to_string(),
                a.decomposition.dx_flight.to_string(),
                a.fractions.sliding.value.to_string(),
                a.fractions.sliding.se.to_string(),
                a.fractions_cap.sliding.value.to_string(),
                a.decomposition.time_sliding.to_string(),
                a.decomposition.time_flight.to_string(),
                a.decomposition_cap.time_sliding.to_string(),
                a.agreement.to_string(),
                ss.map_or(String::new(), |s| s.events.to_string()),
                ss.map_or(String::new(), |s| s.rel_rise.to_string()),
                ss.map_or(String::new(), |s| s.rel_drop.to_string()),
                a.gammas_bottom.plus.to_string(),
                a.gammas_bottom.minus.to_string(),
                a.gammas_bottom.diff_se.to_string(),
                a.gammas_touching.plus.to_string(),
                a.gammas_touching.minus.to_string(),
                a.sliding_fraction.grain_capped_fraction.to_string(),
                r.structure
                    .as_ref()
                    .map_or(String::new(), |s| s.intact_fraction.to_string()),
                r.structure
                    .as_ref()
                    .map_or(String::new(), |s| s.survival_time.to_string()),
                a.bottom_grains.to_string(),
                a.second_grains.to_string(),
                format!("{:.2}", r.wall_seconds),
            ]
        })
        .collect();
    crate::util::fs::write_csv_atomic(
        &dir.join("runs.csv"),
        &[
            "family",
            "gamma",
            "seed",
            "vx_mean_m_per_s",
            "vx_se",
            "dx_cm_m",
            "dx_bottom_sliding_m",
            "dx_bottom_stuck_m",
            "dx_bottom_flight_m",
            "f_sliding",
            "f_sliding_se",
            "f_sliding_cap",
            "time_sliding",
            "time_flight",
            "time_sliding_cap",
            "agreement_fc_cap",
            "sliding_ends",
            "rel_rise_excess",
            "rel_drop_excess",
            "gamma_plus_bottom_N_s_per_m",
            "gamma_minus_bottom",
            "gamma_diff_se",
            "gamma_plus_touching",
            "gamma_minus_touching",
            "grain_capped_fraction",
            "intact_fraction",
            "survival_time_s",
            "bottom_layer_grains",
            "second_layer_grains",
            "wall_seconds",
        ],
        &rows,
    )?;
    let gs = groups(results);
    let save = |figs: &[Figure], name: &str| -> Result<(), StudyError> {
        let cols = figs.len().clamp(1, 2);
        let rows = figs.len().div_ceil(cols).max(1);
        save_panels_png(
            figs,
            cols,
            &dir.join(name),
            900 * cols as u32,
            520 * rows as u32,
        )?;
        Ok(())
    };
    let title = |r: &SlidingResult| {
        let st = r.structure.as_ref().map_or(String::new(), |s| {
            format!(", intact {:.0} %", 100.0 * s.intact_fraction)
        });
        format!(
            "{} Gamma {} seed {}{st}",
            r.label.to_uppercase(),
            r.gamma,
            r.seed
        )
    };
    let mut fa = Vec::new();
    let mut fb = Vec::new();
    let mut fc = Vec::new();
    let mut fd = Vec::new();
    for &(f, g) in &gs {
        let Some(r) = example(results, f, g, MIRROR_LABELS[0]) else {
            continue;
        };
        let e = &r.excerpt;
        let mut a = Figure::new(
            format!("Fig. 4a: F_c(t), {}", title(r)),
            "t (ms)",
            "F_c = mu|F^N| - |F^T_x| (mN)",
        );
        a.h_lines.push(0.0);
        a = a
            .with(Series::line(
                "F_c (summed)",
                e.t.iter()
                    .zip(&e.fc)
                    .map(|(t, y)| (t * 1e3, y * 1e3))
                    .collect(),
            ))
            .with(Series::scatter(
                "sliding (F_c <= eps mu|F^N|)",
                marks(&e.t, &e.fc, &e.class, SlideClass::Sliding, 1e3),
            ))
            .with(Series::scatter(
                "flight (no contact)",
                marks(&e.t, &e.fc, &e.class, SlideClass::Flight, 1e3),
            ));
        fa.push(a);
        let c = &r.cumulative;
        let b = Figure::new(
            format!("Fig. 4b: displacements, {}", title(r)),
            "t (s)",
            "displacement (mm)",
        )
        .with(Series::line(
            "X_cm",
            c.t.iter()
                .zip(&c.x_cm)
                .map(|(t, y)| (*t, y * 1e3))
                .collect(),
        ))
        .with(Series::line(
            "Delta X^b_sl",
            c.t.iter()
                .zip(&c.sliding)
                .map(|(t, y)| (*t, y * 1e3))
                .collect(),
        ))
        .with(Series::line(
            "Delta X^b_ot",
            c.t.iter()
                .zip(&c.other)
                .map(|(t, y)| (*t, y * 1e3))
                .collect(),
        ));
        fb.push(b);
        let mut cc = Figure::new(
            format!("Fig. 4c: Delta X(t) - Delta X(0), {}", title(r)),
            "t (ms)",
            "Delta X (um)",
        );
        cc.h_lines.push(0.0);
        cc = cc
            .with(Series::line(
                "Delta X",
                e.t.iter()
                    .zip(&e.delta_x)
                    .map(|(t, y)| (t * 1e3, y * 1e6))
                    .collect(),
            ))
            .with(Series::scatter(
                "sliding instants",
                marks(&e.t, &e.delta_x, &e.class, SlideClass::Sliding, 1e6),
            ));
        fc.push(cc);
        // the aligned average over every run of the group
        let ss: Vec<&crate::observe::sliding::StickSlip> = group(results, f, g)
            .iter()
            .filter_map(|r| r.analysis.stick_slip.as_ref())
            .filter(|s| s.events >= MIN_EVENTS)
            .collect();
        if let Some(first) = ss.first() {
            let h = first.half_window;
            let dts_ms = r.analysis.dt_sample * 1e3;
            let same: Vec<&&crate::observe::sliding::StickSlip> =
                ss.iter().filter(|s| s.half_window == h).collect();
            let avg = |sel: &dyn Fn(&crate::observe::sliding::StickSlip) -> &Vec<f64>| {
                (0..=2 * h)
                    .map(|t| {
                        let v: Vec<f64> = same.iter().map(|s| sel(s)[t]).collect();
                        ((t as f64 - h as f64) * dts_ms, stats::mean(&v) * 1e6)
                    })
                    .collect::<Vec<_>>()
            };
            let mut d = Figure::new(
                format!(
                    "Fig. 4c aligned: {} Gamma {g}, {} runs with >= {MIN_EVENTS} ends of sliding intervals",
                    f.as_str(),
                    same.len()
                ),
                "tau from the end of sliding (ms)",
                "oriented Delta X(t_e + tau) - Delta X(t_e) (um)",
            );
            d.h_lines.push(0.0);
            d = d
                .with(Series::line(
                    "aligned on sliding ends",
                    avg(&|s| &s.aligned),
                ))
                .with(Series::line(
                    "surrogate (ends shifted by j/8 period)",
                    avg(&|s| &s.aligned_surrogate),
                ));
            fd.push(d);
        }
    }
    let mut figs = Vec::new();
    if !fa.is_empty() {
        save(&fa, "fig4a_fc.png")?;
        figs.push(("fig4a_fc.png".to_string(), "Fig. 4a after the paper: the summed F_c = mu|F^N| - |F^T_x| of the bottom plate over the first 0.1 s of the measured window, one run per family and Gamma; marks: sliding instants (verdicts' definition) and flight".to_string()));
        save(&fb, "fig4b_displacements.png")?;
        figs.push(("fig4b_displacements.png".to_string(), "Fig. 4b after the paper: X_cm(t) and the bottom layer's displacement accumulated in the sliding instants (Delta X^b_sl) and in all others (Delta X^b_ot), over the whole measured window".to_string()));
        save(&fc, "fig4c_stick_slip.png")?;
        figs.push(("fig4c_stick_slip.png".to_string(), "Fig. 4c after the paper: Delta X(t), the mean x of the lowest layer minus that of the layer above it (relative to its start value), with the sliding instants marked".to_string()));
    }
    if !fd.is_empty() {
        save(&fd, "fig4c_aligned.png")?;
        figs.push(("fig4c_aligned.png".to_string(), "The stick-slip check: Delta X oriented by the direction of the bottom layer's slide, averaged on the ends of sliding intervals (tau = 0), against the surrogate (the same events shifted by j/8 of a period, j = 1..7)".to_string()));
    }
    // Fig. 3f-h: binned force against velocity, one panel per group, one curve per label/seed 1
    let mut fh = Vec::new();
    for &(f, g) in &gs {
        let mut fig = Figure::new(
            format!("Fig. 3f-h: {} packings, Gamma {g}", f.as_str()),
            "v_x = sum of vx of the bottom layer (mm/s)",
            "F^T_x of the plate (mN)",
        );
        fig.h_lines.push(0.0);
        let mut seen: Vec<String> = Vec::new();
        for r in group(results, f, g) {
            let tag = if f == Family::Ordered {
                r.label.clone()
            } else {
                format!("{} seed {}", r.label, r.seed)
            };
            if seen.contains(&tag) || (f == Family::Random && seen.len() >= 3) {
                continue;
            }
            seen.push(tag.clone());
            let ga = r.analysis.gammas_bottom;
            fig = fig.with(Series::line_scatter(
                format!(
                    "{} (seed {}): g+ {:.3}, g- {:.3} N s/m",
                    tag.to_uppercase(),
                    r.seed,
                    ga.plus,
                    ga.minus
                ),
                r.binned.iter().map(|(v, y)| (v * 1e3, y * 1e3)).collect(),
            ));
        }
        fh.push(fig);
    }
    if !fh.is_empty() {
        save(&fh, "fig3fh_force_velocity.png")?;
        figs.push(("fig3fh_force_velocity.png".to_string(), "Fig. 3f-h after the paper: binned x tangential force of the plate against the summed x velocity of the bottom layer, from the dense record (every 10 steps); gamma+- in the legend".to_string()));
    }
    // per-grain F_c of the first run's detail window
    if let Some(r) = results.first() {
        let mu = r.analysis.mu;
        let dts = r.analysis.dt_sample;
        let mut grains: Vec<u32> = r.detail.iter().map(|c| c.grain).collect();
        grains.sort_unstable();
        grains.dedup();
        let mut fig = Figure::new(
            format!("Per-grain F_c,j = mu|F^N_j| - |F^T_x,j|, {}", title(r)),
            "t (ms)",
            "F_c,j (mN)",
        );
        fig.h_lines.push(0.0);
        for g in grains.iter().take(12) {
            fig = fig.with(Series::line(
                format!("grain {}", g + 1),
                r.detail
                    .iter()
                    .filter(|c| c.grain == *g)
                    .map(|c| (c.sample as f64 * dts * 1e3, c.fc(mu) * 1e3))
                    .collect(),
            ));
        }
        save(&[fig], "fig4a_per_grain.png")?;
        figs.push(("fig4a_per_grain.png".to_string(), "Per-grain F_c,j of the grains touching the plate over the first 0.05 s (first run): zero while a grain slides at its Coulomb cap".to_string()));
    }
    Ok(figs)
}

/// A Markdown table per group: drifts, fractions, stick-slip, gammas, structure.
pub fn tables(results: &[SlidingResult]) -> String {
    let mut s = String::from(
        "## Per run\n\n| family | Gamma | seed | <Vx_cm> (mm/s) | z | f_sl (F_c) | f_sl (cap) | f_sl+fl | time sliding / flight | agreement F_c-cap | ends | rise / drop excess | g+ / g- (N s/m) | intact |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in results {
        let a = &r.analysis;
        let ss = a.stick_slip.as_ref();
        s.push_str(&format!(
            "| {} | {} | {} | {:.4} | {:.1} | {:.2} ± {:.2} | {:.2} | {:.2} | {:.2} / {:.2} | {:.2} | {} | {} | {:.3} / {:.3} | {} |\n",
            r.label.to_uppercase(),
            r.gamma,
            r.seed,
            r.drift.vx_mean * 1e3,
            r.drift.z(),
            a.fractions.sliding.value,
            a.fractions.sliding.se,
            a.fractions_cap.sliding.value,
            a.fractions.sliding_or_flight.value,
            a.decomposition.time_sliding,
            a.decomposition.time_flight,
            a.agreement,
            ss.map_or(0, |s| s.events),
            ss.map_or("-".to_string(), |s| format!("{:.2} / {:.2}", s.rel_rise, s.rel_drop)),
            a.gammas_bottom.plus,
            a.gammas_bottom.minus,
            r.structure
                .as_ref()
                .map_or("n/a".to_string(), |s| format!("{:.0} %", 100.0 * s.intact_fraction)),
        ));
    }
    s
}

/// The assumptions the claim states.
pub fn assumptions(reading: Option<Candidate>) -> Vec<String> {
    let ordered = match reading {
        Some(c) => format!(
            "Ordered layouts: BL and BR of reading {} ({}), made from the FC scene {}; the paper's Fig. 1 images are not in the LaTeX source, the readings and the rule that selects one are in report/packings/README.md and report/explore_layouts/",
            c.name(),
            c.reading.description(),
            super::layouts::BASE_SCENE
        ),
        None => "Ordered layouts: not run".to_string(),
    };
    vec![
        format!("Sliding instants (fixed before any run): F_c = mu|sum F^N| - |sum F^T_x| on the plate's summed forces <= {} mu|F^N| with at least one grain on the plate (verdicts); every touching grain at the law's Coulomb cap (shown beside); instants without contact are flight, kept apart (the literal F_c ~ 0 reading, sliding or flight, shown beside).", sliding::SLIDING_EPS),
        format!("Dense plate recording every {DENSE_EVERY_STEPS} steps (74 samples per 100 Hz period at dt = 1.35e-5 s) over the whole measured window; each increment of the bottom layer's mean x is split in halves between the classes of its two end samples."),
        format!("Layers fixed at the start of the measured window: lattice rows 0 and 1 of the structure probe's assignment (ordered), by the height of the grains' lowest points within {} R_min (random).", sliding::LAYER_GAP_FRACTION),
        format!("{ordered}; the structure probe's intact fraction labels every analysed window; a window counts as intact from {:.0} % on.", 100.0 * INTACT_WINDOW_FRACTION),
        "gamma+- against the summed v_x of the bottom layer (the paper's 'bottom particles'); against the grains touching the plate shown beside.".into(),
    ]
}

/// The timings kept in the summary: `timings.default` and `timings.full`, the current mode's
/// measured now (`now`; `None` if this invocation did not run every run), the other carried
/// over from the earlier summaries `summaries` (read in order, the first entry found wins).
pub fn timings(
    summaries: &[PathBuf],
    full: bool,
    now: Option<serde_json::Value>,
) -> serde_json::Value {
    let (this, other) = if full {
        ("full", "default")
    } else {
        ("default", "full")
    };
    let mut out = serde_json::Map::new();
    for p in summaries {
        let Some(old) = std::fs::read_to_string(p)
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        else {
            continue;
        };
        for k in [this, other] {
            let v = &old["metrics"]["timings"][k];
            if !v.is_null() && !out.contains_key(k) {
                out.insert(k.to_string(), v.clone());
            }
        }
    }
    if let Some(n) = now {
        out.insert(this.to_string(), n);
    }
    serde_json::Value::Object(out)
}

/// Plan of a sliding sweep (for the harness's summary): the union of the grids.
pub fn plan(gammas: Vec<f64>, seeds: Vec<u64>, timing: Timing) -> Plan {
    Plan {
        gammas,
        seeds,
        timing,
    }
}

/// The random packings and which families run. The ordered mirror pair comes from the
/// configuration's reading ([`SweepConfig::reading`], default
/// [`super::ordered::DEFAULT_READING`]): BL and BR of that reading, made from the FC scene by
/// [`super::layouts::candidate_scene`].
#[derive(Debug, Clone)]
pub struct SceneChoice {
    /// The random packings' scene file stem in the configuration's scene directory.
    pub random: String,
    /// The random packings' `Gamma` (default [`RANDOM_GAMMAS`]).
    pub random_gammas: Vec<f64>,
    /// Skip the ordered family.
    pub skip_ordered: bool,
    /// Skip the random family.
    pub skip_random: bool,
}

impl Default for SceneChoice {
    fn default() -> Self {
        SceneChoice {
            random: DEFAULT_RANDOM_SCENE.to_string(),
            random_gammas: RANDOM_GAMMAS.to_vec(),
            skip_ordered: false,
            skip_random: false,
        }
    }
}

/// A finished sliding sweep.
pub struct Sweep {
    /// The reading of the ordered layouts (also when the ordered family is skipped).
    pub reading: Candidate,
    pub plan: Plan,
    pub families: Vec<(FamilySpec, Vec<f64>)>,
    pub members: Vec<SlidingRun>,
    pub results: Vec<SlidingResult>,
    pub ran: usize,
    pub reused: usize,
}

/// The ordered mirror pair of `reading`, labelled [`MIRROR_LABELS`]: BL and BR made from the
/// FC scene [`super::layouts::BASE_SCENE`] of `cfg`'s scene directory.
pub fn mirror_pair(cfg: &SweepConfig, reading: Candidate) -> Result<[FamilySpec; 2], StudyError> {
    let base = cfg.scene(super::layouts::BASE_SCENE)?;
    let one = |label: &str, layout: Layout| -> Result<FamilySpec, StudyError> {
        let scene = super::layouts::candidate_scene(&base, reading, layout)
            .map_err(|m| StudyError::invalid(format!("reading {}", reading.name()), m))?;
        Ok(FamilySpec {
            label: label.to_string(),
            family: Family::Ordered,
            scene,
            source: format!(
                "{} ({} of reading {}, from {})",
                reading.family(layout),
                layout.name(),
                reading.name(),
                super::layouts::BASE_SCENE
            ),
        })
    };
    Ok([
        one(MIRROR_LABELS[0], Layout::Bl)?,
        one(MIRROR_LABELS[1], Layout::Br)?,
    ])
}

/// Run (resume, merge, or verify) the sweep in `<runs-dir>/sliding` through
/// [`harness::complete`]; `None` after a `--shard` slice.
/// The ordered families (BL and BR of `reading`) run at the plan's `Gamma` (`--gammas`
/// overrides them), the random one at `choice.random_gammas`.
pub fn run_sweep(
    claim: &str,
    cfg: &SweepConfig,
    reading: Candidate,
    choice: &SceneChoice,
) -> Result<Option<Sweep>, StudyError> {
    let p = cfg.plan(&sizes())?;
    if choice.skip_ordered && choice.skip_random {
        return Err(StudyError::invalid(
            "--no-ordered with --no-random",
            "nothing to run: skip at most one of the two families",
        ));
    }
    if choice.random_gammas.is_empty() && !choice.skip_random {
        return Err(StudyError::invalid(
            "--random-gammas",
            "give at least one value",
        ));
    }
    for &g in &choice.random_gammas {
        if !(0.0..=100.0).contains(&g) {
            return Err(StudyError::invalid(
                "--random-gammas",
                format!("{g} is outside [0, 100]"),
            ));
        }
    }
    let mut families = Vec::new();
    if !choice.skip_ordered {
        for f in mirror_pair(cfg, reading)? {
            families.push((f, p.gammas.clone()));
        }
    }
    if !choice.skip_random {
        families.push((
            FamilySpec {
                label: "random".into(),
                family: Family::Random,
                scene: cfg.scene(&choice.random)?,
                source: choice.random.clone(),
            },
            choice.random_gammas.clone(),
        ));
    }
    let members = members(&families, &p.seeds, p.timing).map_err(StudyError::Claim)?;
    let mut all_g: Vec<f64> = families.iter().flat_map(|f| f.1.clone()).collect();
    all_g.sort_by(f64::total_cmp);
    all_g.dedup();
    let plan = Plan { gammas: all_g, ..p };
    let what = format!(
        "{}{} seeds, {} s transient + {} s measured each, plate recorded every {} steps",
        if choice.skip_ordered {
            String::new()
        } else {
            format!("BL/BR of reading {}, ", reading.name())
        },
        plan.seeds.len(),
        plan.timing.transient,
        plan.timing.measure,
        DENSE_EVERY_STEPS
    );
    let Some(done) = harness::complete(claim, &members, cfg, super::SLIDING.runs_dir(), &what)?
    else {
        return Ok(None);
    };
    Ok(Some(Sweep {
        reading,
        plan,
        families,
        members,
        results: done.results,
        ran: done.ran,
        reused: done.reused,
    }))
}

/// Decide, write the figures, `runs.csv`, `summary.json` and the README into
/// [`SweepConfig::report_dir`]`(claim)`; returns the verdict. `other_summary` is the other
/// mode's summary (quick default or `--full`), whose timing is carried over.
pub fn finish(
    claim: &super::Claim,
    cfg: &SweepConfig,
    sweep: &Sweep,
    other_summary: Option<PathBuf>,
    started: std::time::Instant,
) -> Result<Verdict, StudyError> {
    let dir = cfg.report_dir(claim.binary);
    let checks = checks(&sweep.results);
    let figures = write_outputs(&dir, &sweep.results)?;
    let drift: Vec<RunResult> = sweep.results.iter().map(|r| r.drift.clone()).collect();
    let scenes: Vec<(String, Scene)> = sweep
        .families
        .iter()
        .map(|(f, _)| (f.label.clone(), f.scene.clone()))
        .collect();
    let run_seconds: f64 = sweep.results.iter().map(|r| r.wall_seconds).sum();
    let now = (sweep.ran == sweep.results.len() && sweep.ran > 0).then(|| {
        json!({"wall_seconds": started.elapsed().as_secs_f64(), "runs": sweep.ran,
            "threads": cfg.worker_threads(), "run_seconds_total": run_seconds,
            "plan": {"seeds": sweep.plan.seeds.len(), "timing": sweep.plan.timing,
                "gammas": sweep.plan.gammas},
            "load_average": std::fs::read_to_string("/proc/loadavg").ok().map(|s| s.trim().to_string())})
    });
    let mut summaries = vec![dir.join("summary.json")];
    summaries.extend(other_summary);
    let timings = timings(&summaries, cfg.full, now);
    let ordered_run = sweep
        .families
        .iter()
        .any(|(f, _)| f.family == Family::Ordered);
    let metrics = json!({
        "timings": timings,
        "timings_note": "default and --full sweeps, each measured when one invocation ran all its runs; the other mode's entry is carried over from its last summary",
        "reading": ordered_run.then(|| sweep.reading.name()),
        "scenes": sweep.families.iter().map(|(f, g)| json!({"label": f.label, "family": f.family,
            "scene": f.source, "gammas": g})).collect::<Vec<_>>(),
        "definitions": {
            "sliding_eps": sliding::SLIDING_EPS,
            "dense_every_steps": DENSE_EVERY_STEPS,
            "min_slide_samples": sliding::MIN_SLIDE_SAMPLES,
            "rise_drop_period_fraction": sliding::RISE_DROP_PERIOD_FRACTION,
            "surrogate_shifts": sliding::SURROGATE_SHIFTS,
            "layer_gap_fraction_of_rmin": sliding::LAYER_GAP_FRACTION,
            "verdict_definition": "F_c summed over the plate's contacts, <= eps mu|F^N|, plate touched",
            "beside": ["every touching grain at the law's Coulomb cap", "literal F_c ~ 0 (sliding or flight)"],
        },
        "sliding_fraction_per_run": sweep.results.iter().map(|r| json!({"label": r.label,
            "gamma": r.gamma, "seed": r.seed, "fraction_fc": r.analysis.sliding_fraction.fraction_fc,
            "fraction_cap": r.analysis.sliding_fraction.fraction_cap})).collect::<Vec<_>>(),
    });
    harness::finish(
        cfg,
        harness::Finish {
            claim,
            criterion: "overall = not_reproduced if any check is, else inconclusive if any is, else reproduced; \
                every check of an ordered group names the state of its structure",
            checks,
            metrics,
            assumptions: assumptions(ordered_run.then_some(sweep.reading)),
            results: &drift,
            plan: &sweep.plan,
            scenes: &scenes,
            started,
            ran: sweep.ran,
            reused: sweep.reused,
            figures,
            tables: tables(&sweep.results),
        },
    )
}

/// `claim_sliding` (paper Fig. 3f-h, 4a-c): run the sweep (BL and BR of the configured reading,
/// [`SweepConfig::reading`], and the random packings of `choice`), re-run `cfg.verify` of its
/// members against their stored results, decide and write
/// [`SweepConfig::report_dir`]`("claim_sliding")`; a reading other than
/// [`super::ordered::DEFAULT_READING`] writes under `<report root>/readings/<reading>/`, as the
/// ordered claims do. `None` after a shard slice.
pub fn claim_sliding(
    cfg: &SweepConfig,
    choice: &SceneChoice,
    started: std::time::Instant,
) -> Result<Option<Verdict>, StudyError> {
    let claim = &super::SLIDING;
    let (reading, rcfg) = super::ordered::reading_config(cfg)?;
    let Some(sweep) = run_sweep(claim.binary, &rcfg, reading, choice)? else {
        return Ok(None);
    };
    // the other mode's report directory, for its timing (only where the default roots apply)
    let other = cfg.report.is_none().then(|| {
        let flipped = SweepConfig {
            full: !cfg.full,
            ..cfg.clone()
        };
        super::ordered::reading_config(&flipped)
            .map(|(_, c)| c.report_dir(claim.binary).join("summary.json"))
    });
    let other = other.transpose()?;
    finish(claim, &rcfg, &sweep, other, started).map(Some)
}
