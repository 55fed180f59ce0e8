//! `claim_sliding` itself: `--help`, the sizes, the sweep and the summary.

use super::*;

// ---------------------------------------------------------------- the claim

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
         and Gamma (shown here for one of each).\n\n{}\n\n{} A full sweep runs {FULL_RANDOM_STICK_SEEDS} pour seeds of \
         the random packing at Gamma {RANDOM_STICK_GAMMA} (report/RULES_V2.md 6.2). The default takes a few minutes \
         on 2 cores. Another reading than the default writes under <report>/readings/<reading>/. {}",
        crate::study::claims::harness::gammas_text(&ORDERED_GAMMAS),
        crate::study::claims::harness::gammas_text(&RANDOM_GAMMAS),
        harness::checks_help(&shown),
        sizes().help("seeds"),
        harness::resume_help(crate::study::claims::SLIDING.runs_dir())
    )
}

/// The sizes of the sweep: default and `--full`.
pub fn sizes() -> harness::Sizes {
    let timing = Timing {
        transient: 1.0,
        measure: 5.0,
        block: 1.0,
        sample: crate::study::claims::run::SAMPLE_SECONDS,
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

// ---------------------------------------------------------------- the claim 2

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
/// [`crate::study::claims::layouts::DEFAULT_READING`]): BL and BR of that reading, made from the FC scene by
/// [`crate::study::claims::layouts::candidate_scene`].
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
/// FC scene [`crate::study::claims::layouts::BASE_SCENE`] of `cfg`'s scene directory.
pub fn mirror_pair(cfg: &SweepConfig, reading: Candidate) -> Result<[FamilySpec; 2], StudyError> {
    let base = cfg.scene(crate::study::claims::layouts::BASE_SCENE)?;
    let one = |label: &str, layout: Layout| -> Result<FamilySpec, StudyError> {
        let scene = crate::study::claims::layouts::candidate_scene(&base, reading, layout)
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
                crate::study::claims::layouts::BASE_SCENE
            ),
        })
    };
    Ok([
        one(MIRROR_LABELS[0], Layout::Bl)?,
        one(MIRROR_LABELS[1], Layout::Br)?,
    ])
}

/// The `Gamma` of the random packings whose stick-slip check gets more pour seeds in a full
/// sweep ([`FULL_RANDOM_STICK_SEEDS`]).
pub const RANDOM_STICK_GAMMA: f64 = 1.5;

/// Pour seeds of the random packing at [`RANDOM_STICK_GAMMA`] in a full sweep
/// (`report/RULES_V2.md` 6.2, fixed before the runs: 70, was the plan's 10), for
/// `stick_slip_between_layers_random_G1.5`.
pub const FULL_RANDOM_STICK_SEEDS: usize = 70;

/// The seeds beyond the plan's `seeds` that a full sweep without a `--seeds` override runs for
/// the random packing at [`RANDOM_STICK_GAMMA`] (when it runs that `Gamma`): up to
/// [`FULL_RANDOM_STICK_SEEDS`] in all, consecutive after the plan's.
pub fn random_stick_seeds(cfg: &SweepConfig, seeds: &[u64], choice: &SceneChoice) -> Vec<u64> {
    if !cfg.full
        || cfg.seeds.is_some()
        || choice.skip_random
        || !choice.random_gammas.contains(&RANDOM_STICK_GAMMA)
    {
        return Vec::new();
    }
    let first = seeds.first().copied().unwrap_or(1);
    (seeds.len()..FULL_RANDOM_STICK_SEEDS)
        .map(|i| first + i as u64)
        .collect()
}

/// Run (resume, merge, or verify) the sweep in `<runs-dir>/sliding` through
/// [`harness::complete_with`] (a merge without the runs re-decides from the committed records,
/// [`SlidingResult::from_record`]); `None` after a `--shard` slice.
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
    let mut members = members(&families, &p.seeds, p.timing).map_err(StudyError::Claim)?;
    let extra = random_stick_seeds(cfg, &p.seeds, choice);
    if let Some((f, _)) = families.iter().find(|f| f.0.family == Family::Random) {
        for &s in &extra {
            members.push(
                SlidingRun::new(
                    &f.label,
                    f.family,
                    &f.scene,
                    RANDOM_STICK_GAMMA,
                    s,
                    p.timing,
                )
                .map_err(StudyError::Claim)?,
            );
        }
    }
    let mut all_g: Vec<f64> = families.iter().flat_map(|f| f.1.clone()).collect();
    all_g.sort_by(f64::total_cmp);
    all_g.dedup();
    let plan = Plan { gammas: all_g, ..p };
    let what = format!(
        "{}{} seeds{}, {} s transient + {} s measured each, plate recorded every {} steps",
        if choice.skip_ordered {
            String::new()
        } else {
            format!("BL/BR of reading {}, ", reading.name())
        },
        plan.seeds.len(),
        if extra.is_empty() {
            String::new()
        } else {
            format!(
                " ({FULL_RANDOM_STICK_SEEDS} of the random packing at Gamma {RANDOM_STICK_GAMMA}, \
                 report/RULES_V2.md 6.2)"
            )
        },
        plan.timing.transient,
        plan.timing.measure,
        DENSE_EVERY_STEPS
    );
    let Some(done) = harness::complete_with(
        claim,
        &members,
        cfg,
        crate::study::claims::SLIDING.runs_dir(),
        &what,
        SlidingResult::from_record,
    )?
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
    claim: &crate::study::claims::Claim,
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
    let verdict = harness::finish(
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
    )?;
    let records: Vec<_> = sweep
        .members
        .iter()
        .zip(&sweep.results)
        .map(|(m, r)| r.record(m))
        .collect();
    harness::write_record_file(cfg, claim.binary, &records)?;
    Ok(verdict)
}

/// `claim_sliding` (paper Fig. 3f-h, 4a-c): run the sweep (BL and BR of the configured reading,
/// [`SweepConfig::reading`], and the random packings of `choice`), re-run `cfg.verify` of its
/// members against their stored results, decide and write
/// [`SweepConfig::report_dir`]`("claim_sliding")`; a reading other than
/// [`crate::study::claims::layouts::DEFAULT_READING`] writes under `<report root>/readings/<reading>/`, as the
/// ordered claims do. `None` after a shard slice.
pub fn claim_sliding(
    cfg: &SweepConfig,
    choice: &SceneChoice,
    started: std::time::Instant,
) -> Result<Option<Verdict>, StudyError> {
    let claim = &crate::study::claims::SLIDING;
    let (reading, rcfg) = crate::study::claims::layouts::reading_config(cfg)?;
    let Some(sweep) = run_sweep(claim.binary, &rcfg, reading, choice)? else {
        return Ok(None);
    };
    // the other mode's report directory, for its timing (only where the default roots apply)
    let other = cfg.report.is_none().then(|| {
        let flipped = SweepConfig {
            full: !cfg.full,
            ..cfg.clone()
        };
        crate::study::claims::layouts::reading_config(&flipped)
            .map(|(_, c)| c.report_dir(claim.binary).join("summary.json"))
    });
    let other = other.transpose()?;
    finish(claim, &rcfg, &sweep, other, started).map(Some)
}
