//! The runs of `claim_robustness`: every row's cells, their members, the sweep and its cost.

use super::*;

// ---------------------------------------------------------------- the sweep

/// The members of one cell (row, variant): every family, `Gamma` and seed, with the claim's
/// own probes; `scene_of(variant, family)` gives the family's scene before the variant's
/// [`Variant::apply`].
pub fn cell_members(
    row: &Row,
    variant: Variant,
    seeds: &[u64],
    timing: Timing,
    scene_of: &mut dyn FnMut(Variant, &str) -> Result<Scene, StudyError>,
) -> Result<Vec<DemRun>, StudyError> {
    let mut out = Vec::new();
    for f in &row.families {
        let base = scene_of(variant, f)?;
        let (scene, t) = variant.apply(&base, timing).map_err(StudyError::Claim)?;
        let seeds = if variant == Variant::Inserted {
            inserted_seeds(&scene, seeds).map_err(StudyError::Claim)?
        } else {
            seeds.to_vec()
        };
        let plan = crate::study::claims::harness::Plan {
            gammas: row.gammas.clone(),
            seeds,
            timing: t,
        };
        let fam = [(f.clone(), scene)];
        out.extend(match row.check.kind() {
            Kind::Random => crate::study::claims::harness::members(
                &fam,
                &plan,
                crate::study::claims::fluid::probes,
            )?,
            Kind::Ordered => crate::study::claims::ordered::members(
                &fam,
                &plan,
                crate::study::claims::ordered::SeedPolicy::Plan,
            )?,
        });
    }
    Ok(out)
}

/// One cell of the table, decided.
#[derive(Debug, Clone, Serialize)]
pub struct Cell {
    pub claim: String,
    pub check: String,
    pub variant: String,
    pub verdict: Verdict,
    pub value: f64,
    /// [`KeyCheck::key_numbers`].
    pub numbers: String,
    pub runs: usize,
    /// Sum of the runs' CPU seconds ([`run_cost`]).
    pub core_seconds: f64,
    /// Simulated seconds of the runs (settle, transient and window).
    pub simulated_seconds: f64,
    /// The check as the claim writes it.
    pub details: serde_json::Value,
}

/// Simulated seconds of a member: the builder's settle, the transient and the window.
pub fn simulated_seconds(m: &DemRun) -> f64 {
    let settle = match &m.scene.particles {
        ParticlesSpec::Poured(p) => p.settle_time,
        ParticlesSpec::Hexagonal(h) => h.settle_time,
        _ => 0.0,
    };
    settle + m.timing.transient + m.timing.measure
}

/// Cost of one variant over its distinct runs.
#[derive(Debug, Clone, Serialize)]
pub struct VariantCost {
    pub kind: Kind,
    pub variant: String,
    pub runs: usize,
    pub core_seconds: f64,
    pub simulated_seconds: f64,
    /// Core-seconds per simulated second.
    pub rate: f64,
    /// `rate` over the base's of the same kind.
    pub relative: f64,
    /// Runs whose CPU time was recorded (the others count with their wall time).
    pub cpu_timed_runs: usize,
}

/// A run's cost: the CPU seconds of its thread when recorded, else its wall seconds (results
/// stored before the CPU time was recorded; each run runs on one thread).
pub fn run_cost(r: &RunResult) -> f64 {
    r.cpu_seconds.unwrap_or(r.wall_seconds)
}

/// Everything the robustness sweep found.
pub struct Outcome {
    pub rows: Vec<Row>,
    pub cells: Vec<Cell>,
    pub decisions: Vec<(KeyCheck, Decision)>,
    pub costs: Vec<VariantCost>,
    pub ran: usize,
    pub reused: usize,
    pub runs: usize,
}

/// The seeds and windows of `kind`'s runs: the claims' own (claim_fluidization's for the
/// random packings, the ordered claims' for the layouts), quick or `--full`, with the command
/// line's overrides.
pub fn kind_plan(
    cfg: &crate::study::claims::harness::SweepConfig,
    kind: Kind,
) -> Result<crate::study::claims::harness::Plan, StudyError> {
    match kind {
        Kind::Random => cfg.plan(&crate::study::claims::fluid::sizes()),
        Kind::Ordered => cfg.plan(&crate::study::claims::ordered::sizes()),
    }
}

/// The rows of `cfg` (quick or full; `--gammas` replaces every row's grid).
pub fn rows_of(cfg: &crate::study::claims::harness::SweepConfig, base: Candidate) -> Vec<Row> {
    let mut rows = if cfg.full {
        full_rows(base)
    } else {
        quick_rows()
    };
    if let Some(g) = &cfg.gammas {
        for r in &mut rows {
            r.gammas = g.clone();
        }
    }
    rows
}

/// The family scenes of `cfg` under a variant: the random packing's scene for the family
/// `random`, else the ordered layout's scene in the variant's reading and preparation
/// ([`Variant::candidate`]; each candidate's scenes are read once).
pub(crate) fn scene_source(
    cfg: &crate::study::claims::harness::SweepConfig,
    base: Candidate,
) -> Result<impl FnMut(Variant, &str) -> Result<Scene, StudyError> + '_, StudyError> {
    let random = cfg.scene(crate::study::claims::fluid::SCENE)?;
    let mut ordered_cache: Vec<(Candidate, Vec<(String, Scene)>)> = Vec::new();
    Ok(
        move |v: Variant, family: &str| -> Result<Scene, StudyError> {
            if family == crate::study::claims::fluid::LABEL {
                return Ok(random.clone());
            }
            let c = v.candidate(base);
            if !ordered_cache.iter().any(|(k, _)| *k == c) {
                let (_, scenes) = crate::study::claims::ordered::reading_scenes(cfg, c)?;
                ordered_cache.push((c, scenes));
            }
            let (_, scenes) = ordered_cache
                .iter()
                .find(|(k, _)| *k == c)
                .ok_or_else(|| StudyError::Claim("reading cache".into()))?;
            scenes
                .iter()
                .find(|(l, _)| l == family)
                .map(|(_, s)| s.clone())
                .ok_or_else(|| StudyError::Invalid {
                    what: format!("family {family}"),
                    message: "not a layout of the ordered claims".into(),
                })
        },
    )
}

/// Every cell's members for `cfg`: per row and variant, the member indices into the distinct
/// members of each kind (the random ones, then the ordered ones).
#[allow(clippy::type_complexity)]
pub fn plan_members(
    cfg: &crate::study::claims::harness::SweepConfig,
    rows: &[Row],
    base: Candidate,
) -> Result<(Vec<DemRun>, Vec<DemRun>, Vec<Vec<Vec<(Kind, usize)>>>), StudyError> {
    let mut scene_of = scene_source(cfg, base)?;
    let rp = kind_plan(cfg, Kind::Random)?;
    let op = kind_plan(cfg, Kind::Ordered)?;
    let mut lists: [Vec<DemRun>; 2] = [Vec::new(), Vec::new()];
    let mut index: [std::collections::HashMap<String, usize>; 2] = Default::default();
    let mut cells = Vec::new();
    for r in rows {
        let (k, plan) = match r.check.kind() {
            Kind::Random => (0, &rp),
            Kind::Ordered => (1, &op),
        };
        let mut per_variant = Vec::new();
        for &v in &r.variants {
            let ms = cell_members(r, v, &plan.seeds, plan.timing, &mut scene_of)?;
            let mut idx = Vec::new();
            for m in ms {
                let i = match index[k].get(m.key()) {
                    Some(&i) => i,
                    None => {
                        let i = lists[k].len();
                        index[k].insert(m.key().to_string(), i);
                        lists[k].push(m);
                        i
                    }
                };
                idx.push((r.check.kind(), i));
            }
            per_variant.push(idx);
        }
        cells.push(per_variant);
    }
    let [random_members, ordered_members] = lists;
    Ok((random_members, ordered_members, cells))
}

/// Run (or resume, or merge) every cell's runs and decide the table; `None` after a
/// `--shard` slice.
pub fn run(
    cfg: &crate::study::claims::harness::SweepConfig,
    base: Candidate,
) -> Result<Option<Outcome>, StudyError> {
    use crate::study::claims::harness::{self, Outcome as Sweep};
    let rows = rows_of(cfg, base);
    let (rm, om, cells) = plan_members(cfg, &rows, base)?;
    eprintln!(
        "claim_robustness: {} runs of random packings, {} of ordered layouts ({} rows)",
        rm.len(),
        om.len(),
        rows.len()
    );
    let mut results: [Vec<RunResult>; 2] = [Vec::new(), Vec::new()];
    let (mut ran, mut reused, mut sharded) = (0, 0, false);
    for (k, (members, dir)) in [(&rm, Kind::Random.name()), (&om, Kind::Ordered.name())]
        .into_iter()
        .enumerate()
    {
        if members.is_empty() {
            continue;
        }
        match harness::run(members, cfg, dir)? {
            Sweep::Shard {
                ran: a,
                reused: b,
                members: n,
            } => {
                sharded = true;
                println!("claim_robustness: shard of the {dir} runs done: {n} runs ({a} run now, {b} already done)");
            }
            Sweep::Complete {
                results: r,
                ran: a,
                reused: b,
            } => {
                results[k] = r;
                ran += a;
                reused += b;
            }
        }
    }
    if sharded {
        println!("claim_robustness: run with --merge once every shard has finished");
        return Ok(None);
    }
    let members = [&rm, &om];
    let pick = |idx: &[(Kind, usize)]| -> Vec<RunResult> {
        idx.iter()
            .map(|(k, i)| results[(*k == Kind::Ordered) as usize][*i].clone())
            .collect()
    };
    let mut out_cells = Vec::new();
    let mut decisions = Vec::new();
    for (r, per_variant) in rows.iter().zip(&cells) {
        let mut verdicts = Vec::new();
        let mut base_verdict = Verdict::Inconclusive;
        for (v, idx) in r.variants.iter().zip(per_variant) {
            let runs = pick(idx);
            let check = r.check.decide(&runs);
            let sim: f64 = idx
                .iter()
                .map(|(k, i)| simulated_seconds(&members[(*k == Kind::Ordered) as usize][*i]))
                .sum();
            if *v == Variant::Base {
                base_verdict = check.verdict;
            } else {
                verdicts.push((v.name(), check.verdict));
            }
            out_cells.push(Cell {
                claim: r.check.claim().into(),
                check: r.check.name().into(),
                variant: v.name(),
                verdict: check.verdict,
                value: check.value,
                numbers: r.check.key_numbers(&runs),
                runs: runs.len(),
                core_seconds: runs.iter().map(run_cost).sum(),
                simulated_seconds: sim,
                details: check.details,
            });
        }
        decisions.push((r.check, decide(base_verdict, &verdicts)));
    }
    let costs = variant_costs(&rows, &cells, &members, &results);
    Ok(Some(Outcome {
        runs: rm.len() + om.len(),
        rows,
        cells: out_cells,
        decisions,
        costs,
        ran,
        reused,
    }))
}

/// Per kind and variant, the cost of its distinct runs.
pub(crate) fn variant_costs(
    rows: &[Row],
    cells: &[Vec<Vec<(Kind, usize)>>],
    members: &[&Vec<DemRun>; 2],
    results: &[Vec<RunResult>; 2],
) -> Vec<VariantCost> {
    let mut seen: Vec<(Kind, Variant, std::collections::BTreeSet<usize>)> = Vec::new();
    for (r, per_variant) in rows.iter().zip(cells) {
        for (v, idx) in r.variants.iter().zip(per_variant) {
            let k = r.check.kind();
            let pos = match seen.iter().position(|(a, b, _)| *a == k && b == v) {
                Some(p) => p,
                None => {
                    seen.push((k, *v, Default::default()));
                    seen.len() - 1
                }
            };
            seen[pos].2.extend(idx.iter().map(|x| x.1));
        }
    }
    let mut out: Vec<VariantCost> = seen
        .iter()
        .map(|(k, v, set)| {
            let j = (*k == Kind::Ordered) as usize;
            let core: f64 = set.iter().map(|&i| run_cost(&results[j][i])).sum();
            let timed = set
                .iter()
                .filter(|&&i| results[j][i].cpu_seconds.is_some())
                .count();
            let sim: f64 = set.iter().map(|&i| simulated_seconds(&members[j][i])).sum();
            VariantCost {
                kind: *k,
                variant: v.name(),
                runs: set.len(),
                core_seconds: core,
                simulated_seconds: sim,
                rate: core / sim,
                relative: f64::NAN,
                cpu_timed_runs: timed,
            }
        })
        .collect();
    for i in 0..out.len() {
        let base = out
            .iter()
            .find(|c| c.kind == out[i].kind && c.variant == "base")
            .map_or(f64::NAN, |c| c.rate);
        out[i].relative = out[i].rate / base;
    }
    out
}

/// The estimated core-seconds of `members` (of `kind`) from measured rates: a variant's own
/// measured rate when `costs` has it, else the base rate of its kind times the step ratio of
/// its time step (stiffness `sqrt(f)`, dt / 2 two), the others at the base rate. Returns
/// (estimate, of which base runs).
pub fn estimate(members: &[(Kind, Variant, f64)], costs: &[VariantCost]) -> (f64, f64) {
    let rate = |k: Kind, v: Variant| -> f64 {
        if let Some(c) = costs
            .iter()
            .find(|c| c.kind == k && c.variant == v.name() && c.rate.is_finite())
        {
            return c.rate;
        }
        let base = costs
            .iter()
            .find(|c| c.kind == k && c.variant == "base")
            .or_else(|| costs.iter().find(|c| c.variant == "base"))
            .map_or(f64::NAN, |c| c.rate);
        base * match v {
            Variant::Stiffness(f) => (f as f64).sqrt(),
            Variant::HalfDt => 2.0,
            _ => 1.0,
        }
    };
    let mut total = 0.0;
    let mut base = 0.0;
    for &(k, v, sim) in members {
        let c = rate(k, v) * sim;
        total += c;
        if v == Variant::Base {
            base += c;
        }
    }
    (total, base)
}

/// The members of the `--full` table as (kind, variant, simulated seconds), each distinct run
/// once.
pub fn full_plan_seconds(
    cfg: &crate::study::claims::harness::SweepConfig,
    base: Candidate,
) -> Result<Vec<(Kind, Variant, f64)>, StudyError> {
    let full = crate::study::claims::harness::SweepConfig {
        full: true,
        gammas: None,
        seeds: None,
        time: None,
        transient: None,
        block: None,
        ..cfg.clone()
    };
    let rows = rows_of(&full, base);
    let (rm, om, cells) = plan_members(&full, &rows, base)?;
    let members = [&rm, &om];
    let mut seen = std::collections::BTreeSet::new();
    let mut out = Vec::new();
    for (r, per_variant) in rows.iter().zip(&cells) {
        for (v, idx) in r.variants.iter().zip(per_variant) {
            for &(k, i) in idx {
                if seen.insert((k == Kind::Ordered, i)) {
                    let m = &members[(k == Kind::Ordered) as usize][i];
                    out.push((k, *v, simulated_seconds(m)));
                }
            }
        }
    }
    Ok(out)
}
