//! `claim_scaling` itself: the sweep of both parts, `--help`, and the module scenes.

use super::*;

// ---------------------------------------------------------------- the claim

/// `claim_scaling --help`: the runs, the checks, the sizes and the measured cost.
pub fn help() -> String {
    let o = ordered_sizes();
    format!(
        "Random packings: N modules (N x {MODULE_GRAINS} grains poured in an N x 32 mm period, the scenes \
         {SCENE_SUBDIR}/quasi2d_random_n<N>.toml), one pour seed per realization. Per run: <Vx_cm> with block \
         errors, sigma^2(Vx_cm), the Welch spectrum of Vx_cm (interval means every {} ms) and D = 2 pi L(0) of a \
         single Lorentzian fitted on [{FIT_F_MIN}, {FIT_F_MAX}] Hz (2 pi x the plateau when the fit leaves tau \
         undetermined with the knee above the band). N = {} by default, {} with --full (--modules).\n\n\
         Ordered packings: the {} module of the layout reading (--reading) replicated along x with c = 1/N, 0.5, 1 \
         (N = {} by default, {} with --full) and along z with a defect-free top module (N = {} by default, {} with \
         --full), with the structure probe, at Gamma {ORDERED_GAMMA}: the paper gives no Gamma for Fig. 4d, and \
         the rule ordered_gamma_rule (the first of {ORDERED_GAMMA_CANDIDATES:?} at which the reading's module \
         kept a median intact fraction >= {ORDERED_MIN_INTACT} in the committed layout exploration) picks it; \
         --ordered-gamma G runs another candidate (under <report>/ordered_gamma/<G>/). The ordered checks decide on \
         the drift over the intact parts of the windows.\n\n{}\n\nRandom part: {} Ordered part: {} \
         Measured: the default about 460 CPU-s (under 4 minutes on 2 idle cores); --full 420 runs (360 + RULES_V2 6.3's 60 extra pour seeds at Gamma 1.5 and 3), 14.8 CPU \
         hours measured (11.7 + 3.1; the README's \"Full sweep estimate\" gives the estimate; run it sharded, experiments/slurm/claim_scaling.sh, \
         {SLURM_SHARDS} shards). --gammas sets the random packings' grid only; --seeds, --time, --transient and \
         --block apply to both parts; give a merge the same grid options as its shards. Another --reading than the \
         default writes under <report>/readings/<reading>/. {}",
        1e3 * crate::study::claims::run::SAMPLE_SECONDS,
        grid_text(&DEFAULT_MODULES),
        grid_text(&FULL_MODULES),
        ORDERED_LAYOUT.name().to_uppercase(),
        grid_text(&ORDERED_DEFAULT_X_MODULES),
        grid_text(&ORDERED_X_MODULES),
        grid_text(&ORDERED_DEFAULT_Z_MODULES),
        grid_text(&ORDERED_Z_MODULES),
        crate::study::claims::harness::checks_help(
            &random_checks(&[], &GAMMAS)
                .into_iter()
                .chain(ordered_checks(&[], &[]))
                .chain([stack_sliding(&[])])
                .collect::<Vec<_>>()
        ),
        sizes().help("pour seeds"),
        o.help("velocity seeds"),
        crate::study::claims::harness::resume_help(crate::study::claims::SCALING.runs_dir())
    )
}

/// A module grid for `--help`: `1, 2, 4`.
pub(crate) fn grid_text(n: &[usize]) -> String {
    n.iter()
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Write the scenes `scaling/quasi2d_random_n<N>.toml` of [`FULL_MODULES`] (`N > 1`) into
/// `scenes` from its base scene ([`module_scene_text`]); returns the paths written.
pub fn write_module_scenes(
    scenes: &std::path::Path,
) -> Result<Vec<std::path::PathBuf>, crate::study::error::StudyError> {
    use crate::study::error::StudyError;
    let cfg = crate::study::claims::harness::SweepConfig {
        scenes: scenes.to_path_buf(),
        ..Default::default()
    };
    let base = cfg.scene(BASE_SCENE)?;
    let mut out = Vec::new();
    for &n in FULL_MODULES.iter().filter(|&&n| n > 1) {
        let text = module_scene_text(&base, n).map_err(StudyError::Claim)?;
        let p = scenes.join(format!("{}.toml", scene_name(n)));
        crate::util::fs::write_atomic(&p, text.as_bytes())?;
        out.push(p);
    }
    Ok(out)
}

/// The module grids of a `claim_scaling` run; `None` takes the default's (or, with `--full`,
/// the full) grid.
#[derive(Debug, Clone, Default)]
pub struct Grid {
    /// Random packings: module counts ([`DEFAULT_MODULES`], [`FULL_MODULES`]).
    pub modules: Option<Vec<usize>>,
    /// Ordered rows along x ([`ORDERED_DEFAULT_X_MODULES`], [`ORDERED_X_MODULES`]).
    pub ordered_x: Option<Vec<usize>>,
    /// Ordered stacks along z ([`ORDERED_DEFAULT_Z_MODULES`], [`ORDERED_Z_MODULES`]).
    pub ordered_z: Option<Vec<usize>>,
    /// `Gamma` of the ordered part (`None`: [`ORDERED_GAMMA`], the rule's choice).
    pub ordered_gamma: Option<f64>,
}

/// The configuration with the report redirected for an ordered `Gamma` other than
/// [`ORDERED_GAMMA`]: `<report>/ordered_gamma/<Gamma>/`, so that another candidate never
/// overwrites the rule's results. Errors: a `Gamma` that is not finite and positive.
pub fn ordered_gamma_config(
    cfg: &crate::study::claims::harness::SweepConfig,
    gamma: Option<f64>,
) -> Result<crate::study::claims::harness::SweepConfig, crate::study::error::StudyError> {
    let mut c = cfg.clone();
    if let Some(g) = gamma {
        if !(g.is_finite() && g > 0.0) {
            return Err(crate::study::error::StudyError::Invalid {
                what: format!("--ordered-gamma {g}"),
                message: "must be a finite Gamma > 0 (the rule's default is 0.7; the paper's Fig. 4a-c use 1.25)"
                    .into(),
            });
        }
        if g != ORDERED_GAMMA {
            c.report = Some(cfg.report_root().join("ordered_gamma").join(format!("{g}")));
        }
    }
    Ok(c)
}

/// The Gammas at which `--full` runs [`FULL_RATIO_SEEDS`] pour seeds per `N` instead of
/// [`FULL_SEEDS`] (RULES_V2 6.3, fixed before the runs): the `D/<V>^2` checks' Gammas, whose
/// intervals were too wide at 10 realizations (half-widths 0.55 and 0.51 against 0.5).
pub const FULL_RATIO_GAMMAS: [f64; 2] = [1.5, 3.0];
/// Pour seeds per `N` at [`FULL_RATIO_GAMMAS`] in `--full` (RULES_V2 6.3).
pub const FULL_RATIO_SEEDS: usize = 15;

/// The plan of the extra random members of RULES_V2 6.3: for `--full` without `--gammas` or
/// `--seeds`, the seeds after the plan's up to [`FULL_RATIO_SEEDS`] at those of
/// [`FULL_RATIO_GAMMAS`] in the plan, with the plan's windows; otherwise `None` (an overridden
/// grid runs what it names).
pub fn ratio_seeds(
    cfg: &crate::study::claims::harness::SweepConfig,
    plan: &crate::study::claims::harness::Plan,
) -> Option<crate::study::claims::harness::Plan> {
    if !(cfg.full && cfg.gammas.is_none() && cfg.seeds.is_none()) {
        return None;
    }
    let first = plan.seeds.first().copied().unwrap_or(1);
    let have = plan.seeds.len() as u64;
    let seeds: Vec<u64> = (have..FULL_RATIO_SEEDS as u64).map(|i| first + i).collect();
    let gammas: Vec<f64> = FULL_RATIO_GAMMAS
        .into_iter()
        .filter(|g| plan.gammas.contains(g))
        .collect();
    (!seeds.is_empty() && !gammas.is_empty()).then_some(crate::study::claims::harness::Plan {
        gammas,
        seeds,
        timing: plan.timing,
    })
}

/// Members of `--full` with `ordered_packings` distinct ordered packings: the random grid at
/// [`FULL_SEEDS`], the extra seeds of [`ratio_seeds`], the ordered packings at [`FULL_SEEDS`].
pub fn full_sweep_members(ordered_packings: usize) -> usize {
    FULL_MODULES.len() * GAMMAS.len() * FULL_SEEDS
        + FULL_MODULES.len() * FULL_RATIO_GAMMAS.len() * (FULL_RATIO_SEEDS - FULL_SEEDS)
        + ordered_packings * FULL_SEEDS
}

/// Run (or resume, or merge) `claim_scaling` on `grid`: load and check the random scenes, build
/// the ordered packings of the configured reading ([`ordered_setup`]), run both parts as one
/// sweep (so that `--shard`/`--merge` cover both), fit the spectra, decide, write
/// `<report>/claim_scaling/` (`<report>/readings/<reading>/claim_scaling/` for another reading
/// than [`crate::study::claims::layouts::DEFAULT_READING`]). `None` after a `--shard` slice.
pub fn claim_scaling(
    cfg: &crate::study::claims::harness::SweepConfig,
    grid: Grid,
    started: std::time::Instant,
) -> Result<Option<Verdict>, crate::study::error::StudyError> {
    use crate::study::claims::harness::{self, Finish};
    use crate::study::error::StudyError;
    let claim = &crate::study::claims::SCALING;
    let (_, cfg) = crate::study::claims::layouts::reading_config(cfg)?;
    let cfg = ordered_gamma_config(&cfg, grid.ordered_gamma)?;
    let cfg = &cfg;
    let plan = cfg.plan(&sizes())?;
    let modules = grid.modules.unwrap_or_else(|| {
        if cfg.full {
            FULL_MODULES.to_vec()
        } else {
            DEFAULT_MODULES.to_vec()
        }
    });
    if modules.contains(&0) {
        return Err(StudyError::Invalid {
            what: format!("--modules {modules:?}"),
            message: "module counts must be >= 1".into(),
        });
    }
    let base = cfg.scene(BASE_SCENE)?;
    let mut scenes = Vec::new();
    for &n in &modules {
        let s = cfg.scene(&scene_name(n))?;
        if s != random_modules(&base, n).map_err(StudyError::Claim)? {
            return Err(StudyError::Claim(format!(
                "{}.toml does not match the base scene scaled to N = {n}: regenerate with claim_scaling --write-scenes",
                scene_name(n)
            )));
        }
        scenes.push((label(n), s));
    }
    let ordered = ordered_setup(cfg, grid.ordered_x, grid.ordered_z, grid.ordered_gamma)?;
    if modules.is_empty() && ordered.is_none() {
        return Err(StudyError::Invalid {
            what: "--modules / --ordered-x / --ordered-z".into(),
            message: "every grid is empty: nothing to run".into(),
        });
    }
    let popts = psd_options(plan.timing.measure, plan.timing.sample);
    let mut members = harness::members(&scenes, &plan, |_| crate::study::claims::run::Probes {
        spectrum: Some(popts),
        ..Default::default()
    })?;
    let extra = ratio_seeds(cfg, &plan);
    if let Some(x) = &extra {
        members.extend(harness::members(&scenes, x, |_| {
            crate::study::claims::run::Probes {
                spectrum: Some(popts),
                ..Default::default()
            }
        })?);
    }
    let random_members = members.len();
    if let Some(o) = &ordered {
        members.extend(ordered_members(&o.runs, &o.plan)?);
    }
    eprintln!(
        "{}: {} runs: random N = {modules:?} x {} Gamma x {} pour seeds{}, {} s transient + {} s measured each \
         (Welch segments of {} samples){}",
        claim.binary,
        members.len(),
        plan.gammas.len(),
        plan.seeds.len(),
        extra.as_ref().map_or(String::new(), |x| format!(
            " ({FULL_RATIO_SEEDS} at Gamma {:?}, RULES_V2 6.3)",
            x.gammas
        )),
        plan.timing.transient,
        plan.timing.measure,
        popts.segment_len,
        ordered.as_ref().map_or(String::new(), |o| format!(
            "; ordered ({}, module {}): {} packings at Gamma {} x {} velocity seeds, {} s + {} s each",
            o.reading.name(),
            ORDERED_LAYOUT.name(),
            o.runs.len(),
            o.gamma,
            o.plan.seeds.len(),
            o.plan.timing.transient,
            o.plan.timing.measure
        ))
    );
    let Some((all, ran, reused)) =
        harness::run(&members, cfg, claim.runs_dir())?.into_complete(claim.binary)
    else {
        return Ok(None);
    };
    let results = &all[..random_members];
    let ordered_results = &all[random_members..];
    let fits = run_fits(results);
    let pts = size_points(results, &fits);
    let mut checks = if modules.is_empty() {
        Vec::new()
    } else {
        random_checks(&pts, &plan.gammas)
    };
    let settle = settle_seconds(&base);
    let run_wall: f64 = all.iter().map(|r| r.wall_seconds).sum();
    let o_plan = ordered.as_ref().map(|o| &o.plan);
    let o_runs: Vec<String> = ordered
        .as_ref()
        .map_or(Vec::new(), |o| o.runs.iter().map(|r| r.0.clone()).collect());
    let cpu_over_wall = if ran == all.len() && ran > 0 {
        harness::process_cpu_seconds().map(|c| c / run_wall)
    } else {
        previous_cpu_over_wall(&cfg.report_root(), &plan, &modules, o_plan, &o_runs)
    };
    let cost = costs(results, &plan.timing, settle, cpu_over_wall);
    let dir = cfg.report_dir(claim.binary);
    std::fs::create_dir_all(&dir)
        .map_err(|e| StudyError::Claim(format!("{}: {e}", dir.display())))?;
    let mut figures = if modules.is_empty() {
        Vec::new()
    } else {
        write_report_files(&dir, results, &fits, &pts, &plan.gammas).map_err(StudyError::Claim)?
    };
    let mut m = metrics(&modules, &pts, &fits, &popts, &cost, settle);
    m["cpu_over_run_wall"] = json!(cpu_over_wall);
    let mut tables = tables(&pts, &plan.gammas, &cost);
    if let Some(x) = extra.as_ref().filter(|_| !modules.is_empty()) {
        m["extra_seeds"] = json!({
            "rule": "RULES_V2 6.3",
            "gammas": x.gammas,
            "seeds": x.seeds,
        });
        tables.push_str(&format!(
            "\n## Extra pour seeds (RULES_V2 6.3)\n\nAt Gamma {:?} the random packings run {FULL_RATIO_SEEDS} pour \
             seeds per N (seeds {:?} beside the grid's {:?}), fixed before the runs for the D/<V>^2 checks, whose \
             interval width is set by the number of realizations; every check at those Gammas uses all their runs.\n",
            x.gammas, x.seeds, plan.seeds
        ));
    }
    if !modules.is_empty() {
        let sens = block_sensitivity(results, &fits, &plan.gammas);
        tables.push_str(&block_sensitivity_table(&sens));
        m["block_sensitivity"] = json!(sens);
    }
    let mut scenes_all = scenes.clone();
    if let Some(o) = &ordered {
        let opts = ordered_points(&o.families, ordered_results);
        let (rows, stack) = family_drifts(&opts, true);
        checks.extend(ordered_checks(&rows, &stack));
        checks.push(stack_sliding(&stack_fractions(&opts)));
        let (wrows, wstack) = family_drifts(&opts, false);
        let whole: Vec<serde_json::Value> = ordered_checks(&wrows, &wstack)
            .iter()
            .map(|c| json!({"name": c.name, "verdict": c.verdict, "value": c.value}))
            .collect();
        let ocost = ordered_costs(&o.runs, ordered_results, &o.plan.timing, cpu_over_wall);
        let full_runs = reading_families(
            &cfg.scene(crate::study::claims::layouts::BASE_SCENE)?,
            o.reading,
            &ORDERED_X_MODULES,
            &ORDERED_Z_MODULES,
        )
        .map(|f| ordered_runs(&f))
        .map_err(StudyError::Claim)?;
        let full_cpu =
            ordered_cost_estimate(&ocost, &full_runs, FULL_SEEDS, TRANSIENT, FULL_MEASURE);
        m["ordered"] = json!({
            "reading": o.reading.name(),
            "module_layout": ORDERED_LAYOUT.name(),
            "gamma": o.gamma,
            "gamma_rule": ORDERED_GAMMA == o.gamma,
            "plan": {"gammas": o.plan.gammas, "seeds": o.plan.seeds, "timing": o.plan.timing},
            "runs": o_runs,
            "points": opts,
            "whole_window_checks": whole,
            "cost_by_packing": ocost,
            "full_sweep_cpu_seconds_estimate": full_cpu,
            "full_sweep_packings": full_runs.len(),
            "full_sweep_estimate_note": format!(
                "CPU seconds of the ordered part of --full ({} packings: rows N = {ORDERED_X_MODULES:?}, stacks N = \
                 {ORDERED_Z_MODULES:?}; {FULL_SEEDS} seeds; settle + {TRANSIENT} + {FULL_MEASURE} simulated s per run) at the \
                 largest measured cost per grain and simulated second of this sweep's ordered packings",
                full_runs.len()),
        });
        let total = m["full_sweep_cpu_seconds_estimate"]
            .as_f64()
            .unwrap_or(f64::NAN)
            + full_cpu;
        m["full_sweep_cpu_seconds_estimate_total"] = json!(total);
        write_ordered_csv(&dir.join("ordered_points.csv"), &opts).map_err(StudyError::Claim)?;
        harness::write_runs_csv(&dir.join("ordered_runs.csv"), ordered_results)?;
        crate::util::plot::save_panels_png(
            &fig4d_panels(&opts),
            2,
            &dir.join("fig4d.png"),
            1500,
            600,
        )
        .map_err(|e| StudyError::Claim(e.to_string()))?;
        figures.push((
            "fig4d.png".into(),
            format!(
                "Fig. 4d after the paper: <Vx_cm> of the ordered packings (module {} of reading {}, Gamma {}) \
                 against N, rows along x at c = 1/N, 0.5, 1 and the stack along z (top module defect-free); left over the \
                 intact parts of the windows (the checks; sizes whose structure did not hold are missing), right over whole \
                 windows; error bars one standard error",
                ORDERED_LAYOUT.name(),
                o.reading.name(),
                o.gamma
            ),
        ));
        tables.push_str(&ordered_table(&opts, &ocost, o.gamma));
        let random_cpu = m["full_sweep_cpu_seconds_estimate"]
            .as_f64()
            .unwrap_or(f64::NAN);
        let full_members = full_sweep_members(full_runs.len());
        tables.push_str(&format!(
            "\n## Full sweep estimate (from the costs above)\n\n`--full`: {full_members} runs; random part {:.1} CPU hours, \
             ordered part {:.1} CPU hours, total {:.1} CPU hours (one core per run; at the measured costs above, \
             per grain and simulated second of the largest random N and the costliest ordered packing). On the {SLURM_SHARDS} \
             shards of `experiments/slurm/claim_scaling.sh`: about {:.1} hours per shard on average.\n",
            random_cpu / 3600.0,
            full_cpu / 3600.0,
            (random_cpu + full_cpu) / 3600.0,
            (random_cpu + full_cpu) / 3600.0 / SLURM_SHARDS as f64
        ));
        scenes_all.extend(o.runs.iter().cloned());
    }
    harness::finish(
        cfg,
        Finish {
            claim,
            criterion: "overall = not_reproduced if any check is, else inconclusive if any is, else reproduced; \
                        the ordered checks decide on the intact parts of the windows (whole-window verdicts beside)",
            checks,
            metrics: m,
            assumptions: assumptions(&popts, ordered.as_ref().map(|o| (o.reading, o.gamma))),
            results: &all,
            plan: &plan,
            scenes: &scenes_all,
            started,
            ran,
            reused,
            figures,
            tables,
        },
    )
    .map(Some)
}
