//! The ordered packings: rows along x and stacks along z of modules, their points over the intact parts of the windows, and their checks.

use super::*;

// ---------------------------------------------------------------- ordered checks

/// The drift of one ordered packing size: mean over realizations of the signed `<V_x^CM>`
/// and its standard error, m/s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SizeDrift {
    pub modules: usize,
    pub mean: f64,
    pub se: f64,
}

/// Two-sided normal quantile of the ordered checks' ratio intervals ([`CONFIDENCE`]).
pub(crate) fn ratio_quantile() -> f64 {
    Normal::new(0.0, 1.0)
        .map(|n| n.inverse_cdf(0.5 * (1.0 + CONFIDENCE)))
        .unwrap_or(1.96)
}

/// `r = V(largest N) / V(reference)` (signed: a drift that reverses counts as negative) and its
/// [`CONFIDENCE`] interval from first-order error propagation; `None` unless the reference
/// drift is significant (`|V| > SIGNIFICANCE_K se`).
pub fn drift_ratio(reference: &SizeDrift, largest: &SizeDrift) -> Option<(f64, f64, f64)> {
    if !(reference.mean.abs() > crate::study::claims::rules::SIGNIFICANCE_K * reference.se) {
        return None;
    }
    let r = largest.mean / reference.mean;
    let rel = ((largest.se / reference.mean).powi(2) + (r * reference.se / reference.mean).powi(2))
        .sqrt();
    let q = ratio_quantile();
    Some((r, r - q * rel, r + q * rel))
}

/// The drift has weakened at the largest `N` when the interval of `r` lies below this.
pub const DECREASE_RATIO_MAX: f64 = 0.5;
/// A finite concentration keeps a drift when the interval of `r` lies at or above this.
pub const LEVEL_RATIO_MIN: f64 = 0.25;

/// `c = 1/N` rows and vertical stacks: "the weakening of the drift" / "the drift is suppressed
/// for large N". With `r` = drift at the largest `N` over the single module's
/// ([`drift_ratio`]): reproduced if the whole interval is below [`DECREASE_RATIO_MAX`], not
/// reproduced if it is at or above it, inconclusive otherwise or when the single module's drift
/// is not significant. Value: `r`.
pub fn ordered_decreasing(name: &str, statement: &str, drifts: &[SizeDrift]) -> Check {
    let (reference, largest) = ends(drifts);
    let ratio = reference.zip(largest).and_then(|(a, b)| drift_ratio(a, b));
    let verdict = match ratio {
        None => Verdict::Inconclusive,
        Some((_, _, hi)) if hi < DECREASE_RATIO_MAX => Verdict::Reproduced,
        Some((_, lo, _)) if lo >= DECREASE_RATIO_MAX => Verdict::NotReproduced,
        Some(_) => Verdict::Inconclusive,
    };
    Check {
        name: name.to_string(),
        statement: statement.to_string(),
        criterion: format!(
            "r = <V>(largest N) / <V>(smallest N) (signed, means over realizations), {}% interval by error \
             propagation; needs |<V>(smallest N)| > {} se; reproduced if the interval lies below \
             {DECREASE_RATIO_MAX}, not_reproduced if it lies at or above {DECREASE_RATIO_MAX}, else \
             inconclusive; value = r",
            CONFIDENCE * 100.0,
            crate::study::claims::rules::SIGNIFICANCE_K
        ),
        verdict,
        value: ratio.map_or(f64::NAN, |r| r.0),
        details: json!({"drifts": drifts, "ratio": ratio}),
    }
}

/// Finite `c` (0.5, 1): "a non zero-asymptotic `<V>` whose magnitude depends on c". With `r` as
/// in [`ordered_decreasing`] against the single module's drift `reference`: reproduced if the
/// whole interval is at or above [`LEVEL_RATIO_MIN`], not reproduced if it lies below it,
/// inconclusive otherwise or when the reference drift is not significant. Value: `r`.
pub fn ordered_levels_off(
    name: &str,
    statement: &str,
    reference: &SizeDrift,
    drifts: &[SizeDrift],
) -> Check {
    let (_, largest) = ends(drifts);
    let ratio = largest.and_then(|b| drift_ratio(reference, b));
    let verdict = match ratio {
        None => Verdict::Inconclusive,
        Some((_, lo, _)) if lo >= LEVEL_RATIO_MIN => Verdict::Reproduced,
        Some((_, _, hi)) if hi < LEVEL_RATIO_MIN => Verdict::NotReproduced,
        Some(_) => Verdict::Inconclusive,
    };
    Check {
        name: name.to_string(),
        statement: statement.to_string(),
        criterion: format!(
            "r = <V>(largest N) / <V>(single module) (signed), {}% interval by error propagation; needs \
             |<V>(single module)| > {} se; reproduced if the interval lies at or above {LEVEL_RATIO_MIN}, \
             not_reproduced if it lies below {LEVEL_RATIO_MIN}, else inconclusive; value = r",
            CONFIDENCE * 100.0,
            crate::study::claims::rules::SIGNIFICANCE_K
        ),
        verdict,
        value: ratio.map_or(f64::NAN, |r| r.0),
        details: json!({"reference": reference, "drifts": drifts, "ratio": ratio}),
    }
}

/// The smallest and the largest `N` of `drifts`.
pub(crate) fn ends(drifts: &[SizeDrift]) -> (Option<&SizeDrift>, Option<&SizeDrift>) {
    (
        drifts.iter().min_by_key(|d| d.modules),
        drifts.iter().max_by_key(|d| d.modules),
    )
}

/// Stacks taller than this many modules never meet the sliding condition (paper: "for packings
/// higher than N = 5, the sliding condition mu |F^N| ~ |F^T_x| is never satisfied").
pub const SLIDING_MAX_MODULES: usize = 5;
/// "Never": a sliding fraction (fraction of the sampled steps in which the plate-grain contacts
/// slide) at or below this.
pub const SLIDING_NEVER: f64 = 1e-3;
/// A stack "slides" when its fraction exceeds this (ten times the "never" level).
pub const SLIDING_SEEN: f64 = 1e-2;

/// Stacks: the sliding condition is never met above [`SLIDING_MAX_MODULES`] modules, from the
/// sliding fraction per `N` ([`stack_fractions`]: per stack the mean over seeds of the runs'
/// `F_c` fractions, counted every [`STACK_SLIDING_EVERY_STEPS`] steps). Reproduced if every
/// stack with `N > SLIDING_MAX_MODULES` has a fraction `<= SLIDING_NEVER`, not reproduced if any
/// exceeds [`SLIDING_SEEN`], inconclusive otherwise or without such a stack. Value: the largest
/// fraction above `SLIDING_MAX_MODULES`.
pub fn stack_sliding(fractions: &[(usize, f64)]) -> Check {
    let above: Vec<f64> = fractions
        .iter()
        .filter(|(n, _)| *n > SLIDING_MAX_MODULES)
        .map(|(_, f)| *f)
        .collect();
    let worst = above.iter().cloned().fold(f64::NAN, f64::max);
    let verdict = if above.is_empty() {
        Verdict::Inconclusive
    } else {
        Verdict::from_upper_bound(worst, SLIDING_NEVER, SLIDING_SEEN)
    };
    Check {
        name: "stack_sliding_never_above_5".into(),
        statement: "for packings higher than N = 5, the sliding condition mu |F^N| ~ |F^T_x| is never satisfied".into(),
        criterion: format!(
            "sliding fraction of the plate contacts per stack height (samples every {STACK_SLIDING_EVERY_STEPS} steps \
             of the measured window with F_c <= {} mu |F^N| on the summed plate forces, over the samples in contact; \
             mean over seeds): reproduced if every stack with N > {SLIDING_MAX_MODULES} has <= {SLIDING_NEVER}, \
             not_reproduced if any has > {SLIDING_SEEN}, else inconclusive (also without a stack above N = \
             {SLIDING_MAX_MODULES}); value = largest fraction above N = {SLIDING_MAX_MODULES}",
            crate::observe::sliding::SLIDING_EPS
        ),
        verdict,
        value: worst,
        details: json!({"fractions": fractions}),
    }
}

/// Sampling interval of the stacks' sliding count, steps: the dense interval of
/// `claim_sliding` ([`crate::observe::sliding::DENSE_EVERY_STEPS`], 74 samples per 100 Hz
/// period at `dt = 1.35e-5 s`), so that a sliding phase of a few hundredths of a period is
/// seen and the stacks' fractions compare with the single module's of that claim. A count, not
/// a record: 7.4e5 samples of a 100 s window cost no memory.
pub const STACK_SLIDING_EVERY_STEPS: u64 = crate::observe::sliding::DENSE_EVERY_STEPS;

/// Whether the runs of an ordered packing count the plate's sliding: the stacks of more than
/// one module (`ord_z_*`, [`packing_label`]). The stack of one module is the row of one module
/// (`ord_x_D`), which does not: its key stays that of the rows.
pub fn counts_sliding(run: &str) -> bool {
    run.starts_with("ord_z_")
}

/// The probes of an ordered packing's runs: the structure probe, and for the stacks
/// ([`counts_sliding`]) the sliding count every [`STACK_SLIDING_EVERY_STEPS`] steps.
pub fn ordered_probes(run: &str) -> crate::study::claims::run::Probes {
    crate::study::claims::run::Probes {
        structure: true,
        sliding_every: counts_sliding(run).then_some(STACK_SLIDING_EVERY_STEPS),
        ..Default::default()
    }
}

/// The sweep members of the ordered packings `runs` (`(run label, scene)`) on `plan`, each with
/// its [`ordered_probes`], in the order of `runs`.
pub fn ordered_members(
    runs: &[(String, Scene)],
    plan: &crate::study::claims::harness::Plan,
) -> Result<Vec<crate::study::claims::run::DemRun>, crate::study::error::StudyError> {
    let mut out = Vec::new();
    for run in runs {
        let probes = ordered_probes(&run.0);
        out.extend(crate::study::claims::harness::members(
            std::slice::from_ref(run),
            plan,
            |_| probes,
        )?);
    }
    Ok(out)
}

/// `(N, fraction)` of every stack with a measured sliding fraction
/// ([`OrderedPoint::sliding_fraction`]), in increasing `N`: the input of [`stack_sliding`].
pub fn stack_fractions(points: &[OrderedPoint]) -> Vec<(usize, f64)> {
    let mut v: Vec<(usize, f64)> = points
        .iter()
        .filter(|p| p.kind == OrderedKind::Stack)
        .filter_map(|p| p.sliding_fraction.map(|f| (p.modules, f)))
        .collect();
    v.sort_by_key(|x| x.0);
    v
}

// ---------------------------------------------------------------- ordered families

/// Shards of the committed job-array script `experiments/slurm/claim_scaling.sh` (its `SHARDS`
/// and `--array=0-29`; `tests/scaling.rs` checks that they agree).
pub const SLURM_SHARDS: usize = 30;

/// Module counts of the ordered rows along x at full size (`c = 0.5` uses the even ones).
pub const ORDERED_X_MODULES: [usize; 5] = [1, 2, 4, 6, 8];
/// Module counts of the ordered stacks along z at full size (the paper's sliding statement is
/// about `N > 5`).
pub const ORDERED_Z_MODULES: [usize; 7] = [1, 2, 3, 4, 5, 6, 7];
/// Module counts of the ordered rows of the quick default.
pub const ORDERED_DEFAULT_X_MODULES: [usize; 3] = [1, 2, 4];
/// Module counts of the ordered stacks of the quick default.
pub const ORDERED_DEFAULT_Z_MODULES: [usize; 3] = [1, 2, 3];

/// The asymmetric module of the ordered size study: layout BL of the configured reading. The
/// paper does not name the layout of Fig. 4d; BL is the layout of Fig. 4a-c, the panels the
/// size-effect paragraph belongs to (its sliding statement refers to Fig. 4a). Fixed before
/// any ordered size run.
pub const ORDERED_LAYOUT: crate::model::lattice::Layout = crate::model::lattice::Layout::Bl;
/// The candidates for the ordered size study's `Gamma`, from the paper's value downwards: the
/// paper does not state Fig. 4d's `Gamma`; the panels the size-effect paragraph belongs to
/// (Fig. 4a-c) run BL at 1.25. The others are the layout exploration's survival grid below it
/// ([`crate::study::claims::layouts::SURVIVAL_GAMMAS`]).
pub const ORDERED_GAMMA_CANDIDATES: [f64; 3] = [1.25, 1.0, 0.7];
/// The rule's threshold: the module layout's median intact fraction of the measured window
/// over the exploration's seeds.
pub const ORDERED_MIN_INTACT: f64 = 0.5;

/// The rule that fixes the ordered size study's `Gamma`, on structure survival alone (never on
/// drift; written before any ordered size run at the chosen value): the first of
/// [`ORDERED_GAMMA_CANDIDATES`] (the paper's 1.25 first) at which the module layout
/// ([`ORDERED_LAYOUT`]) of `reading` kept a median intact fraction of at least
/// [`ORDERED_MIN_INTACT`] in the full layout exploration `table`; when none did, the smallest
/// candidate. A claim about a structure is tested only where the structure exists: at a
/// `Gamma` where the single module already dissolves, every size check would be decided on
/// nothing. Returns the choice and, per candidate, the median intact fraction found (`None`:
/// not in the table), for the report.
pub fn ordered_gamma_rule(
    table: &[crate::study::claims::layouts::Survival],
    reading: crate::study::claims::layouts::Candidate,
) -> (f64, Vec<(f64, Option<f64>)>) {
    let family = reading.family(ORDERED_LAYOUT);
    let found: Vec<(f64, Option<f64>)> = ORDERED_GAMMA_CANDIDATES
        .iter()
        .map(|&g| {
            let m = table
                .iter()
                .find(|r| r.family == family && (r.gamma - g).abs() < 1e-9)
                .map(|r| r.median_intact);
            (g, m)
        })
        .collect();
    let smallest = ORDERED_GAMMA_CANDIDATES
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let chosen = found
        .iter()
        .find(|(_, m)| m.is_some_and(|m| m >= ORDERED_MIN_INTACT))
        .map_or(smallest, |&(g, _)| g);
    (chosen, found)
}

/// `Gamma` of the ordered size study by default: [`ordered_gamma_rule`] applied to the
/// committed full layout exploration (`report/explore_layouts/summary.json`) gives 0.7 for
/// every reading (BL of every reading and preparation breaks within 0.15 s at 1.0 and 1.25;
/// `tests/scaling.rs` checks the constant against the committed table). `--ordered-gamma`
/// runs another candidate (its report goes under `<report>/ordered_gamma/<Gamma>/`), e.g. the
/// paper's 1.25. `--gammas` does not change it (it sets the random packings' grid).
pub const ORDERED_GAMMA: f64 = 0.7;
/// Measured time per ordered run of the quick default, s (the ordered claims' block of 1 s;
/// the fewest blocks whose intact part can count are [`crate::study::claims::rules::MIN_INTACT_SECONDS`]).
pub const ORDERED_DEFAULT_MEASURE: f64 = 5.0;
/// Block length of the ordered runs, s (the ordered claims').
pub const ORDERED_BLOCK: f64 = 1.0;

/// The sizes of the ordered part: one `Gamma` ([`ORDERED_GAMMA`]), [`DEFAULT_SEEDS`] velocity
/// seeds and [`ORDERED_DEFAULT_MEASURE`] s by default; [`FULL_SEEDS`] seeds and
/// [`FULL_MEASURE`] s (the issue's "at least 100 s") with `--full`; transient [`TRANSIENT`],
/// blocks of [`ORDERED_BLOCK`].
pub fn ordered_sizes() -> crate::study::claims::harness::Sizes {
    ordered_sizes_at(ORDERED_GAMMA)
}

/// [`ordered_sizes`] at another `Gamma` (`--ordered-gamma`).
pub fn ordered_sizes_at(gamma: f64) -> crate::study::claims::harness::Sizes {
    let timing = Timing {
        transient: TRANSIENT,
        measure: ORDERED_DEFAULT_MEASURE,
        block: ORDERED_BLOCK,
        sample: crate::study::claims::run::SAMPLE_SECONDS,
    };
    crate::study::claims::harness::Sizes {
        gammas: vec![gamma],
        seeds: DEFAULT_SEEDS,
        timing,
        full_gammas: vec![gamma],
        full_seeds: FULL_SEEDS,
        full_timing: Timing {
            measure: FULL_MEASURE,
            ..timing
        },
    }
}

/// How an ordered family is replicated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum OrderedKind {
    /// Side by side along x with a defect concentration.
    Row(crate::model::modules::Concentration),
    /// Stacked along z, top module defect-free.
    Stack,
}

impl OrderedKind {
    /// The family's name in tables and figures: `c = 1/N`, `c = 0.5`, `c = 1`, `stack`.
    pub fn name(self) -> &'static str {
        match self {
            OrderedKind::Row(c) => c.name(),
            OrderedKind::Stack => "stack (top module defect-free)",
        }
    }
}

/// One ordered packing of the size study: its family, `N`, the packing, its scene and the
/// label of the runs that measure it ([`packing_label`]: families that build the same packing
/// share their runs).
#[derive(Debug, Clone)]
pub struct OrderedFamily {
    /// `ord_<c1n|c05|c1>_n<N>` or `ord_stack_n<N>`.
    pub label: String,
    pub kind: OrderedKind,
    pub modules: usize,
    pub packing: ModulePacking,
    pub scene: Scene,
    /// The sweep label of the packing's runs ([`packing_label`]).
    pub run: String,
}

/// The sweep label of an ordered packing, from its modules' defects (`D` asymmetric, `F`
/// defect-free): `ord_x_<modules left to right>` for a row, `ord_z_<modules bottom to top>`
/// for a stack; a stack of one module is the row of one module (`ord_x_D`), the same packing.
/// Equal labels mean equal packings when the module is the same, so the row of two modules
/// with `c = 1/N` and the one with `c = 0.5` (`ord_x_DF`) run once.
pub fn packing_label(p: &ModulePacking) -> String {
    let pattern: String = p
        .defective
        .iter()
        .map(|&d| if d { 'D' } else { 'F' })
        .collect();
    if p.stacked && p.modules() > 1 {
        format!("ord_z_{pattern}")
    } else {
        format!("ord_x_{pattern}")
    }
}

/// The asymmetric module of a reading: its lattice shape and the vacancies of
/// [`ORDERED_LAYOUT`] under it.
pub fn reading_module(
    reading: crate::study::claims::layouts::Candidate,
) -> Result<crate::model::modules::Module, String> {
    let (rows, columns) = reading.reading.shape();
    crate::model::modules::Module::new(rows, columns, &reading.reading.vacancies(ORDERED_LAYOUT))
}

/// Every ordered packing of the size study for one module: rows of `x_modules` modules at
/// `c = 1/N, 0.5, 1` (`c = 0.5` only for even `N`) and stacks of `z_modules` modules, each as a
/// scene from the hexagonal one-module `base` ([`ordered_scene`]; the scene is named after its
/// [`packing_label`]).
pub fn ordered_families(
    base: &Scene,
    module: &crate::model::modules::Module,
    x_modules: &[usize],
    z_modules: &[usize],
) -> Result<Vec<OrderedFamily>, String> {
    use crate::model::modules::{row_with_concentration, stack_of_modules, Concentration};
    let mut out = Vec::new();
    let mut push = |label: String, kind, n, packing: ModulePacking| -> Result<(), String> {
        let run = packing_label(&packing);
        let scene = ordered_scene(base, &packing, module.rows, module.columns, &run)?;
        out.push(OrderedFamily {
            label,
            kind,
            modules: n,
            packing,
            scene,
            run,
        });
        Ok(())
    };
    for c in Concentration::ALL {
        for &n in x_modules {
            if c == Concentration::Half && n % 2 == 1 {
                continue;
            }
            let packing = row_with_concentration(module, n, c)?;
            push(
                format!("ord_{}_n{n}", c.key()),
                OrderedKind::Row(c),
                n,
                packing,
            )?;
        }
    }
    for &n in z_modules {
        let packing = stack_of_modules(module, n)?;
        push(format!("ord_stack_n{n}"), OrderedKind::Stack, n, packing)?;
    }
    Ok(out)
}

/// The ordered families of the configured reading: the module scene is
/// [`crate::study::claims::layouts::candidate_scene`] of [`ORDERED_LAYOUT`] on the FC base scene (the same
/// builder as the ordered claims' scenes: the reading's lattice, vacancies, x period and
/// preparation), replicated by [`ordered_families`].
pub fn reading_families(
    fc_base: &Scene,
    reading: crate::study::claims::layouts::Candidate,
    x_modules: &[usize],
    z_modules: &[usize],
) -> Result<Vec<OrderedFamily>, String> {
    let module_scene =
        crate::study::claims::layouts::candidate_scene(fc_base, reading, ORDERED_LAYOUT)?;
    let module = reading_module(reading)?;
    ordered_families(&module_scene, &module, x_modules, z_modules)
}

/// The distinct packings of `families`, each once, as `(run label, scene)` in order of first
/// appearance: the sweep's ordered families.
pub fn ordered_runs(families: &[OrderedFamily]) -> Vec<(String, Scene)> {
    let mut out: Vec<(String, Scene)> = Vec::new();
    for f in families {
        if !out.iter().any(|(l, _)| *l == f.run) {
            out.push((f.run.clone(), f.scene.clone()));
        }
    }
    out
}

/// The drift of one ordered family at one `N`, over whole windows and over the intact parts
/// of the windows ([`crate::study::claims::run::intact_point`]: `None` when fewer than
/// [`crate::study::claims::rules::MIN_INTACT_RUNS`] runs kept the structure for [`crate::study::claims::rules::MIN_INTACT_SECONDS`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OrderedPoint {
    /// The family label (`ord_c1n_n4`).
    pub label: String,
    pub kind: OrderedKind,
    pub modules: usize,
    pub grains: usize,
    /// The concentration built: asymmetric modules / N.
    pub concentration: f64,
    /// The runs' label ([`packing_label`]).
    pub run: String,
    /// Over the whole measured windows.
    pub whole: crate::study::claims::run::Point,
    /// Over the intact parts (the checks decide on these).
    pub intact: Option<crate::study::claims::run::Point>,
    /// Runs whose structure held for [`crate::study::claims::rules::MIN_INTACT_SECONDS`] ([`crate::study::claims::run::intact_estimate`]),
    /// also when they are too few for a point.
    #[serde(default)]
    pub intact_runs: usize,
    /// Mean over runs of the intact fraction of the measured window.
    pub intact_fraction: f64,
    /// Mean over the runs that counted it ([`counts_sliding`]) of the plate's `F_c` sliding
    /// fraction over the measured window (`None` when no run did or none had a contact).
    #[serde(default)]
    pub sliding_fraction: Option<f64>,
    /// Runs whose sliding fraction entered the mean.
    #[serde(default)]
    pub sliding_runs: usize,
}

/// The [`OrderedPoint`] of every family, from the sweep's results (runs of other labels are
/// ignored; a family without runs is left out).
pub fn ordered_points(families: &[OrderedFamily], results: &[RunResult]) -> Vec<OrderedPoint> {
    families
        .iter()
        .filter_map(|f| {
            let runs: Vec<&RunResult> = results.iter().filter(|r| r.label == f.run).collect();
            if runs.is_empty() {
                return None;
            }
            let fr: Vec<f64> = runs
                .iter()
                .map(|r| crate::study::claims::layouts::window_intact(r))
                .filter(|x| x.is_finite())
                .collect();
            let sl: Vec<f64> = runs
                .iter()
                .filter_map(|r| r.sliding.map(|s| s.fraction_fc))
                .filter(|x| x.is_finite())
                .collect();
            Some(OrderedPoint {
                label: f.label.clone(),
                kind: f.kind,
                modules: f.modules,
                grains: f.packing.grains(),
                concentration: f.packing.concentration(),
                run: f.run.clone(),
                whole: crate::study::claims::run::Point::from_runs(&runs),
                intact: crate::study::claims::run::intact_point(&runs),
                intact_runs: runs
                    .iter()
                    .filter(|r| crate::study::claims::run::intact_estimate(r).is_some())
                    .count(),
                intact_fraction: if fr.is_empty() {
                    f64::NAN
                } else {
                    stats::mean(&fr)
                },
                sliding_fraction: (!sl.is_empty()).then(|| stats::mean(&sl)),
                sliding_runs: sl.len(),
            })
        })
        .collect()
}

/// The drifts of every family against `N`, over the intact parts (`intact`) or the whole
/// windows: rows per concentration and the stack. A point without a value (no intact point)
/// is kept with `NaN`, so that a check on that family cannot decide on a shorter grid.
pub fn family_drifts(
    points: &[OrderedPoint],
    intact: bool,
) -> (
    Vec<(crate::model::modules::Concentration, Vec<SizeDrift>)>,
    Vec<SizeDrift>,
) {
    use crate::model::modules::Concentration;
    let drift = |p: &OrderedPoint| {
        let pt = if intact {
            p.intact.as_ref()
        } else {
            Some(&p.whole)
        };
        SizeDrift {
            modules: p.modules,
            mean: pt.map_or(f64::NAN, |q| q.mean),
            se: pt.map_or(f64::NAN, |q| q.se),
        }
    };
    let of = |k: OrderedKind| -> Vec<SizeDrift> {
        let mut v: Vec<SizeDrift> = points.iter().filter(|p| p.kind == k).map(drift).collect();
        v.sort_by_key(|d| d.modules);
        v
    };
    (
        Concentration::ALL
            .iter()
            .map(|&c| (c, of(OrderedKind::Row(c))))
            .collect(),
        of(OrderedKind::Stack),
    )
}

/// The ordered checks from the drifts of each family against `N`: `c = 1/N` decreasing,
/// `c = 0.5` and `c = 1` levelling off against the single defective module (the `N = 1` point
/// of `c = 1`), the stack decreasing. A family without points gives an inconclusive check.
pub fn ordered_checks(
    rows: &[(crate::model::modules::Concentration, Vec<SizeDrift>)],
    stack: &[SizeDrift],
) -> Vec<Check> {
    use crate::model::modules::Concentration;
    let get = |c: Concentration| {
        rows.iter()
            .find(|r| r.0 == c)
            .map(|r| r.1.clone())
            .unwrap_or_default()
    };
    let single = get(Concentration::All)
        .into_iter()
        .chain(get(Concentration::OneModule))
        .find(|d| d.modules == 1);
    let unknown = SizeDrift {
        modules: 1,
        mean: f64::NAN,
        se: f64::NAN,
    };
    let reference = single.unwrap_or(unknown);
    vec![
        ordered_decreasing(
            "ordered_c1n_weakens",
            "increasing the system size along x with a vanishing concentration of defects (c = 1/N) leads to the weakening of the drift",
            &get(Concentration::OneModule),
        ),
        ordered_levels_off(
            "ordered_c05_levels_off",
            "For finite defect concentration instead, we observe a non zero-asymptotic <Vx_cm> whose magnitude depends on c (c = 0.5)",
            &reference,
            &get(Concentration::Half),
        ),
        ordered_levels_off(
            "ordered_c1_levels_off",
            "For finite defect concentration instead, we observe a non zero-asymptotic <Vx_cm> whose magnitude depends on c (c = 1)",
            &reference,
            &get(Concentration::All),
        ),
        ordered_decreasing(
            "ordered_stack_suppressed",
            "Regarding the vertical size-scaling, we note that the drift is suppressed for large N",
            stack,
        ),
    ]
}

/// Measured cost of the runs of one ordered packing (as [`SizeCost`], keyed by run label).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OrderedCost {
    /// The runs' label ([`packing_label`]).
    pub run: String,
    pub runs: usize,
    pub grains: usize,
    /// Simulated seconds per run: settle + transient + measured window.
    pub simulated_seconds: f64,
    pub mean_wall_seconds: f64,
    /// `mean_wall_seconds / (grains * simulated_seconds)`, s.
    pub seconds_per_grain_second: f64,
    /// The same in CPU seconds (see [`SizeCost::cpu_seconds_per_grain_second`]).
    pub cpu_seconds_per_grain_second: f64,
}

/// Per ordered packing of `runs` (label, scene), the measured cost of its results.
pub fn ordered_costs(
    runs: &[(String, Scene)],
    results: &[RunResult],
    timing: &Timing,
    cpu_over_wall: Option<f64>,
) -> Vec<OrderedCost> {
    runs.iter()
        .filter_map(|(label, scene)| {
            let sel: Vec<&RunResult> = results.iter().filter(|r| r.label == *label).collect();
            let first = sel.first()?;
            let wall = stats::mean(&sel.iter().map(|r| r.wall_seconds).collect::<Vec<_>>());
            let sim = settle_seconds(scene) + timing.transient + first.measured;
            let per = wall / (first.grains as f64 * sim);
            Some(OrderedCost {
                run: label.clone(),
                runs: sel.len(),
                grains: first.grains,
                simulated_seconds: sim,
                mean_wall_seconds: wall,
                seconds_per_grain_second: per,
                cpu_seconds_per_grain_second: cpu_per_grain_second(
                    &sel,
                    cpu_over_wall,
                    wall,
                    first.grains as f64 * sim,
                ),
            })
        })
        .collect()
}

/// CPU seconds of the ordered part of a sweep over the packings `runs` with `seeds`
/// realizations of `transient + measure` s after each scene's settle, at the largest cost per
/// grain and simulated second measured over the packings of `measured` (CPU-based when known,
/// else wall-based): the stacks cost more per grain than the rows (the quick default: about
/// 7.6e-3 against 5.7e-3 CPU s), so the largest is the safe figure. `NaN` without a
/// measurement.
pub fn ordered_cost_estimate(
    measured: &[OrderedCost],
    runs: &[(String, Scene)],
    seeds: usize,
    transient: f64,
    measure: f64,
) -> f64 {
    let per = measured
        .iter()
        .map(|c| {
            if c.cpu_seconds_per_grain_second.is_finite() {
                c.cpu_seconds_per_grain_second
            } else {
                c.seconds_per_grain_second
            }
        })
        .filter(|x| x.is_finite())
        .fold(f64::NAN, f64::max);
    runs.iter()
        .map(|(_, s)| {
            let grains = match &s.particles {
                ParticlesSpec::Hexagonal(h) => {
                    h.rows * h.columns - h.vacancies.as_ref().map_or(0, |v| v.len())
                }
                _ => 0,
            };
            grains as f64 * (settle_seconds(s) + transient + measure)
        })
        .sum::<f64>()
        * seeds as f64
        * per
}

/// `ordered_points.csv`: one row per ordered family and `N`.
pub fn write_ordered_csv(path: &std::path::Path, points: &[OrderedPoint]) -> Result<(), String> {
    let f = |x: Option<f64>| x.map_or(String::new(), |v| v.to_string());
    let rows: Vec<Vec<String>> = points
        .iter()
        .map(|p| {
            vec![
                p.label.clone(),
                p.kind.name().to_string(),
                p.modules.to_string(),
                p.grains.to_string(),
                p.concentration.to_string(),
                p.run.clone(),
                p.whole.n.to_string(),
                p.whole.mean.to_string(),
                p.whole.se.to_string(),
                p.intact_runs.to_string(),
                f(p.intact.as_ref().map(|q| q.mean)),
                f(p.intact.as_ref().map(|q| q.se)),
                p.intact_fraction.to_string(),
                f(p.sliding_fraction),
                p.sliding_runs.to_string(),
            ]
        })
        .collect();
    crate::util::fs::write_csv_atomic(
        path,
        &[
            "family",
            "kind",
            "modules",
            "grains",
            "concentration",
            "run_label",
            "runs",
            "vx_mean_m_per_s",
            "vx_se",
            "intact_runs",
            "intact_vx_mean_m_per_s",
            "intact_vx_se",
            "mean_intact_fraction",
            "sliding_fraction_fc",
            "sliding_runs",
        ],
        &rows,
    )
    .map_err(|e| e.to_string())
}

/// Markdown table of the ordered points.
pub fn ordered_table(points: &[OrderedPoint], costs: &[OrderedCost], gamma: f64) -> String {
    let mut s = format!(
        "\n## Ordered packings (Gamma {gamma}, module {} of the reading)\n\n| family | N | grains | c | runs label | runs | <Vx_cm> whole windows (mm/s) | intact runs | <Vx_cm> intact parts (mm/s) | mean intact fraction | plate sliding fraction (F_c, mean over runs) |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
        ORDERED_LAYOUT.name()
    );
    for p in points {
        let intact = p
            .intact
            .as_ref()
            .map_or("- (too few intact runs)".to_string(), |q| {
                format!("{:.4} +- {:.4}", q.mean * 1e3, q.se * 1e3)
            });
        let sliding = match (p.sliding_fraction, counts_sliding(&p.run)) {
            (Some(f), _) => format!("{f:.2e} ({} runs)", p.sliding_runs),
            (None, true) => "- (no run counted it)".to_string(),
            (None, false) => "- (not counted)".to_string(),
        };
        s.push_str(&format!(
            "| {} | {} | {} | {:.3} | `{}` | {} | {:.4} +- {:.4} | {} | {} | {:.3} | {} |\n",
            p.kind.name(),
            p.modules,
            p.grains,
            p.concentration,
            p.run,
            p.whole.n,
            p.whole.mean * 1e3,
            p.whole.se * 1e3,
            p.intact_runs,
            intact,
            p.intact_fraction,
            sliding
        ));
    }
    s.push_str("\n## Cost of the ordered runs (measured)\n\n| runs label | grains | runs | simulated s per run | mean wall s per run | wall s per grain per simulated s | CPU s per grain per simulated s |\n|---|---|---|---|---|---|---|\n");
    for c in costs {
        s.push_str(&format!(
            "| `{}` | {} | {} | {:.1} | {:.1} | {:.3e} | {:.3e} |\n",
            c.run,
            c.grains,
            c.runs,
            c.simulated_seconds,
            c.mean_wall_seconds,
            c.seconds_per_grain_second,
            c.cpu_seconds_per_grain_second
        ));
    }
    s
}

/// Fig. 4d after the paper: `<V_x^CM>` against `N` per family, over the intact parts (left,
/// the points the checks use; a family's missing points are the sizes whose structure did not
/// hold, and its line breaks at them) and over whole windows (right).
pub fn fig4d_panels(points: &[OrderedPoint]) -> Vec<crate::util::plot::Figure> {
    let series = |intact: bool| -> Vec<(String, Vec<SizeDrift>)> {
        let (rows, stack) = family_drifts(points, intact);
        rows.into_iter()
            .map(|(c, v)| (format!("x, {}", c.name()), v))
            .chain(std::iter::once(("z stack".to_string(), stack)))
            .map(|(n, v)| {
                // a size without a point stays on the grid as NaN, so that its line breaks
                // there instead of joining its neighbours across it
                let v = v
                    .into_iter()
                    .map(|mut d| {
                        if !(d.mean.is_finite() && d.se.is_finite()) {
                            d.mean = f64::NAN;
                        }
                        d
                    })
                    .collect();
                (n, v)
            })
            .collect()
    };
    let intact = series(true);
    let none = intact
        .iter()
        .all(|(_, v)| v.iter().all(|d| d.mean.is_nan()));
    let mut a = fig4d(&intact);
    a.title = if none {
        "Intact parts of the windows (checks): no size kept its structure".into()
    } else {
        "Ordered packings, intact parts of the windows (checks)".into()
    };
    let mut b = fig4d(&series(false));
    b.title = "Ordered packings, whole windows".into();
    vec![a, b]
}

/// The ordered part of a `claim_scaling` sweep: the families of the reading, the distinct
/// packings run, and the plan.
#[derive(Debug, Clone)]
pub struct OrderedSetup {
    /// The reading the module follows.
    pub reading: crate::study::claims::layouts::Candidate,
    /// `Gamma` of every ordered run ([`ORDERED_GAMMA`] unless `--ordered-gamma`).
    pub gamma: f64,
    pub families: Vec<OrderedFamily>,
    /// The distinct packings, `(run label, scene)`.
    pub runs: Vec<(String, Scene)>,
    pub plan: crate::study::claims::harness::Plan,
}

/// The ordered part for `cfg` (its reading, default [`crate::study::claims::layouts::DEFAULT_READING`]; its
/// seed, time, transient and block overrides) at `gamma` (`None`: [`ORDERED_GAMMA`]) on the
/// module counts given (`None`: the default's or, with `cfg.full`, the full grid). `None`
/// when both grids are empty.
pub fn ordered_setup(
    cfg: &crate::study::claims::harness::SweepConfig,
    x_modules: Option<Vec<usize>>,
    z_modules: Option<Vec<usize>>,
    gamma: Option<f64>,
) -> Result<Option<OrderedSetup>, crate::study::error::StudyError> {
    use crate::study::error::StudyError;
    let reading = crate::study::claims::layouts::reading(cfg.reading.as_deref()).map_err(|m| {
        StudyError::Invalid {
            what: "--reading".into(),
            message: m,
        }
    })?;
    let pick = |given: Option<Vec<usize>>, full: &[usize], quick: &[usize]| {
        given.unwrap_or_else(|| if cfg.full { full } else { quick }.to_vec())
    };
    let x = pick(x_modules, &ORDERED_X_MODULES, &ORDERED_DEFAULT_X_MODULES);
    let z = pick(z_modules, &ORDERED_Z_MODULES, &ORDERED_DEFAULT_Z_MODULES);
    if x.is_empty() && z.is_empty() {
        return Ok(None);
    }
    if x.contains(&0) || z.contains(&0) {
        return Err(StudyError::Invalid {
            what: format!("--ordered-x {x:?} / --ordered-z {z:?}"),
            message: "module counts must be >= 1".into(),
        });
    }
    let ocfg = crate::study::claims::harness::SweepConfig {
        gammas: None,
        ..cfg.clone()
    };
    let gamma = gamma.unwrap_or(ORDERED_GAMMA);
    let plan = ocfg.plan(&ordered_sizes_at(gamma))?;
    let fc = cfg.scene(crate::study::claims::layouts::BASE_SCENE)?;
    let families = reading_families(&fc, reading, &x, &z).map_err(StudyError::Claim)?;
    let runs = ordered_runs(&families);
    Ok(Some(OrderedSetup {
        reading,
        gamma,
        families,
        runs,
        plan,
    }))
}
