//! The screen's driver (`explore_regimes`): the plan after the command line's overrides, the
//! families' scenes, the sweep through the claims' harness (resumable, shardable, progress),
//! the maps, the cost, and the report.

use super::map::build_map;
use super::run::{members, Family, Plan, RegimeResult, RegimeRun};
use super::variants::Variant;
use crate::scene::{ParticlesSpec, Scene};
use crate::study::claims::harness::{self, SweepConfig, REPORT_ROOT, RUNS_DIR};
use crate::study::claims::{layouts, ordered};
use crate::study::error::StudyError;
use std::path::{Path, PathBuf};

/// The binary's name and its report directory.
pub const NAME: &str = "explore_regimes";

/// The random packing's scene.
pub const RANDOM_SCENE: &str = "quasi2d_random";

/// Where `--full` keeps its runs unless `--runs-dir` says otherwise: inside the committed
/// report, so that finished runs are committed as the screen goes.
pub const FULL_RUNS_DIR: &str = "report/explore_regimes/runs";

/// The options of `explore_regimes` beyond the claims' [`SweepConfig`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Options {
    /// Run only these variants (names of [`super::variants::variants`]); the paper's is always
    /// added (every map is compared with it).
    pub variants: Option<Vec<String>>,
}

/// The plan of `cfg` (quick or `--full`, with `--gammas`, `--seeds`, `--first-seed`,
/// `--time`, `--transient`, `--block`, `--reading` applied to every family) and `opts`.
pub fn plan(cfg: &SweepConfig, opts: &Options) -> Result<Plan, StudyError> {
    let mut p = if cfg.full {
        Plan::full()
    } else {
        Plan::quick()
    };
    // the claims' validation of the overrides, on the random packings' sizes
    let sizes = harness::Sizes {
        gammas: p.random_gammas.clone(),
        seeds: p.random_seeds.len(),
        timing: p.random_timing,
        full_gammas: p.random_gammas.clone(),
        full_seeds: p.random_seeds.len(),
        full_timing: p.random_timing,
    };
    let checked = cfg.plan(&sizes)?;
    if let Some(g) = &cfg.gammas {
        p.random_gammas = g.clone();
        p.ordered_gammas = g
            .iter()
            .copied()
            .filter(|&x| x <= super::run::ORDERED_GAMMA_MAX)
            .collect();
        p.peak_to_peak_shared = false;
    }
    if cfg.seeds.is_some() || cfg.first_seed != 1 {
        p.random_seeds = checked.seeds.clone();
        let n = cfg.seeds.unwrap_or(p.ordered_seeds.len()) as u64;
        p.ordered_seeds = (0..n).map(|i| cfg.first_seed + i).collect();
    }
    for t in [&mut p.random_timing, &mut p.ordered_timing] {
        if let Some(v) = cfg.time {
            t.measure = v;
        }
        if let Some(v) = cfg.transient {
            t.transient = v;
        }
        if let Some(v) = cfg.block {
            t.block = v;
        }
        if t.measure < 2.0 * t.block {
            return Err(StudyError::invalid(
                format!("--time {} / --block {}", t.measure, t.block),
                "the measured time must hold at least two blocks",
            ));
        }
    }
    if let Some(r) = &cfg.reading {
        ordered::reading(Some(r)).map_err(|m| StudyError::invalid("--reading", m))?;
        p.readings = vec![r.clone()];
    }
    if let Some(names) = &opts.variants {
        let mut vs: Vec<Variant> = vec![super::variants::by_name("paper").expect("paper")];
        for n in names {
            let v = super::variants::by_name(n).ok_or_else(|| {
                let all: Vec<&str> = super::variants::variants().iter().map(|v| v.name).collect();
                StudyError::invalid(
                    format!("--variants {n}"),
                    format!("must be one of {}", all.join(", ")),
                )
            })?;
            if !vs.contains(&v) {
                vs.push(v);
            }
        }
        p.variants = vs;
    }
    Ok(p)
}

/// The families' scenes: the random packing, then every reading's layouts (made from the FC
/// scene by the layout exploration's [`layouts::candidate_scene`]).
pub fn families(cfg: &SweepConfig, plan: &Plan) -> Result<Vec<Family>, StudyError> {
    let mut out = vec![Family {
        reading: None,
        packing: "random".into(),
        scene: cfg.scene(RANDOM_SCENE)?,
    }];
    if plan.ordered_gammas.is_empty() {
        return Ok(out);
    }
    let base = cfg.scene(layouts::BASE_SCENE)?;
    for r in &plan.readings {
        let cand = ordered::reading(Some(r)).map_err(|m| StudyError::invalid("reading", m))?;
        for l in &plan.layouts {
            let layout = crate::model::lattice::Layout::from_name(l)
                .ok_or_else(|| StudyError::invalid(format!("layout {l}"), "unknown layout"))?;
            let scene = layouts::candidate_scene(&base, cand, layout)
                .map_err(|m| StudyError::invalid(format!("reading {r}"), m))?;
            out.push(Family {
                reading: Some(r.clone()),
                packing: l.clone(),
                scene,
            });
        }
    }
    Ok(out)
}

/// Simulated seconds of one run: settle, transient and measured window.
pub fn simulated_seconds(m: &RegimeRun) -> f64 {
    let settle = match &m.scene.particles {
        ParticlesSpec::Poured(p) => p.settle_time,
        ParticlesSpec::Hexagonal(h) => h.settle_time,
        _ => 0.0,
    };
    settle + m.timing.transient + m.timing.measure
}

/// The cost of one variant's map, estimated or measured.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Cost {
    pub variant: String,
    /// Distinct runs the variant adds (shared ones counted with the first variant using them).
    pub runs: usize,
    /// Their simulated seconds.
    pub simulated_seconds: f64,
    /// CPU seconds: measured (`measured`) or estimated from the rates.
    pub cpu_seconds: f64,
    pub measured: bool,
}

/// CPU seconds per simulated second by kind of run (`random`, `ordered`, `stiff`: a time
/// step `sqrt 10` smaller) from finished runs.
pub fn rates(runs: &[RegimeRun], results: &[RegimeResult]) -> Vec<(String, f64)> {
    let kind = |m: &RegimeRun| {
        if m.scene.run.dt < 1.0e-5 {
            "stiff"
        } else if m.label == "random" {
            "random"
        } else {
            "ordered"
        }
    };
    let mut out: Vec<(String, f64)> = Vec::new();
    for k in ["random", "ordered", "stiff"] {
        let (mut cpu, mut sim) = (0.0, 0.0);
        for (m, r) in runs.iter().zip(results) {
            if kind(m) == k && r.stop.is_none() {
                cpu += r.cpu_seconds.unwrap_or(r.wall_seconds);
                sim += simulated_seconds(m);
            }
        }
        if sim > 0.0 {
            out.push((k.to_string(), cpu / sim));
        }
    }
    out
}

/// The full screen's cost per variant, from `rates` (a stiff run without a measured rate
/// costs the random rate times `sqrt 10`, its time step's ratio).
pub fn full_cost_estimate(
    cfg: &SweepConfig,
    rates: &[(String, f64)],
) -> Result<Vec<Cost>, StudyError> {
    let plan = Plan::full();
    let fams = families(cfg, &plan)?;
    let (runs, uses) = members(&plan, &fams).map_err(StudyError::Claim)?;
    let rate = |k: &str| rates.iter().find(|r| r.0 == k).map(|r| r.1);
    let random = rate("random").unwrap_or(f64::NAN);
    let mut seen = vec![false; runs.len()];
    let mut out: Vec<Cost> = plan
        .variants
        .iter()
        .map(|v| Cost {
            variant: v.name.to_string(),
            runs: 0,
            simulated_seconds: 0.0,
            cpu_seconds: 0.0,
            measured: false,
        })
        .collect();
    for u in &uses {
        if std::mem::replace(&mut seen[u.member], true) {
            continue;
        }
        let m = &runs[u.member];
        let s = simulated_seconds(m);
        let r = if m.scene.run.dt < 1.0e-5 {
            rate("stiff").unwrap_or(random * 10f64.sqrt())
        } else if m.label == "random" {
            random
        } else {
            rate("ordered").unwrap_or(f64::NAN)
        };
        let c = &mut out[u.variant];
        c.runs += 1;
        c.simulated_seconds += s;
        c.cpu_seconds += s * r;
    }
    Ok(out)
}

/// The measured cost per variant of a finished sweep (runs counted with the first variant
/// using them).
pub fn measured_cost(
    plan: &Plan,
    runs: &[RegimeRun],
    uses: &[super::run::Use],
    results: &[RegimeResult],
) -> Vec<Cost> {
    let mut seen = vec![false; runs.len()];
    let mut out: Vec<Cost> = plan
        .variants
        .iter()
        .map(|v| Cost {
            variant: v.name.to_string(),
            runs: 0,
            simulated_seconds: 0.0,
            cpu_seconds: 0.0,
            measured: true,
        })
        .collect();
    for u in uses {
        if std::mem::replace(&mut seen[u.member], true) {
            continue;
        }
        let c = &mut out[u.variant];
        c.runs += 1;
        c.simulated_seconds += simulated_seconds(&runs[u.member]);
        let r = &results[u.member];
        c.cpu_seconds += r.cpu_seconds.unwrap_or(r.wall_seconds);
    }
    out
}

/// The sweep configuration the runs go through: `--full` keeps them in [`FULL_RUNS_DIR`]
/// unless `--runs-dir` names another directory; the quick default in `<runs-dir>/<NAME>`.
fn runs_location(cfg: &SweepConfig) -> (SweepConfig, &'static str) {
    let mut c = cfg.clone();
    if cfg.full && cfg.runs_dir.as_path() == Path::new(RUNS_DIR) {
        let p = PathBuf::from(FULL_RUNS_DIR);
        c.runs_dir = p.parent().map(Path::to_path_buf).unwrap_or_default();
        return (c, "runs");
    }
    (c, NAME)
}

/// The restitution table of the restitution variants (and the paper's), computed.
pub fn restitution_rows(
    plan: &Plan,
) -> Result<Vec<super::restitution::RestitutionRow>, StudyError> {
    use super::variants::Change;
    let mut rows = vec![(
        "paper".to_string(),
        None,
        super::restitution::GRAIN_GRAIN.gamma_n,
    )];
    for v in super::variants::variants() {
        if let Change::GrainGammaN {
            restitution,
            gamma_n,
        } = v.change
        {
            if plan.full || plan.variants.contains(&v) {
                rows.push((v.name.to_string(), Some(restitution), gamma_n));
            }
        }
    }
    super::restitution::restitution_table(&rows).map_err(StudyError::Claim)
}

/// The grain-plate restitution at the plate-damping factors 0.1, 1, 10 (R = 2 mm, 0.1 m/s,
/// the runs' dt), from the random scene's plate law.
pub fn plate_restitution(random: &Scene) -> Result<Vec<(f64, f64)>, StudyError> {
    let plate = *random
        .contacts
        .get("plate")
        .ok_or_else(|| StudyError::invalid("quasi2d_random", "no [contacts.plate]"))?;
    [0.1, 1.0, 10.0]
        .iter()
        .map(|&f| {
            let law = crate::model::contact::Coeffs {
                gamma_n: plate.gamma_n * f,
                gamma_t: plate.gamma_t * f,
                ..plate
            };
            crate::study::accuracy::plate_impact(law, random.grains.density, random.run.dt)
                .map(|i| (f, i.restitution))
        })
        .collect()
}

/// Run (or resume, or merge) the screen and write `<report root>/explore_regimes/`; `None`
/// after a `--shard` slice. Progress and the size go to stderr.
pub fn run(
    cfg: &SweepConfig,
    opts: &Options,
    started: std::time::Instant,
    command: &str,
) -> Result<Option<PathBuf>, StudyError> {
    let plan = plan(cfg, opts)?;
    let fams = families(cfg, &plan)?;
    let (runs, uses) = members(&plan, &fams).map_err(StudyError::Claim)?;
    let sim_total: f64 = runs.iter().map(simulated_seconds).sum();
    let what = format!(
        "{} variants; random packings {} Gamma x {} seeds, ordered {} readings x {} layouts x {} Gamma x {} seeds; {:.0} simulated seconds in all",
        plan.variants.len(),
        plan.random_gammas.len(),
        plan.random_seeds.len(),
        plan.readings.len(),
        plan.layouts.len(),
        plan.ordered_gammas.len(),
        plan.ordered_seeds.len(),
        sim_total
    );
    let (rcfg, family_dir) = runs_location(cfg);
    let Some(done) = harness::complete(NAME, &runs, &rcfg, family_dir, &what)? else {
        return Ok(None);
    };
    let results = done.results;
    let rows: Vec<super::rules::Row> = uses
        .iter()
        .map(|u| {
            results[u.member].row(
                plan.variants[u.variant].name,
                u.reading.as_deref(),
                &u.packing,
                u.gamma,
            )
        })
        .collect();
    let maps = plan
        .variants
        .iter()
        .map(|v| {
            let vr: Vec<super::rules::Row> = rows
                .iter()
                .filter(|r| r.variant == v.name)
                .cloned()
                .collect();
            (*v, build_map(v.name, &vr))
        })
        .collect();
    let restitution = restitution_rows(&plan)?;
    let plate = plate_restitution(&fams[0].scene)?;
    let null = match super::null::committed(Path::new(REPORT_ROOT)) {
        Ok(n) => n,
        Err(e) => {
            eprintln!("{NAME}: the null model is left out: {e}");
            Vec::new()
        }
    };
    let measured = measured_cost(&plan, &runs, &uses, &results);
    let rates = rates(&runs, &results);
    let estimate = if plan.full {
        Vec::new()
    } else {
        full_cost_estimate(cfg, &rates)?
    };
    let screen = super::report::Screen {
        plan: plan.summary(),
        rows: &rows,
        maps,
        restitution: &restitution,
        plate_restitution: &plate,
        null: &null,
        ran: done.ran,
        reused: done.reused,
        wall_seconds: started.elapsed().as_secs_f64(),
        command: command.to_string(),
        cost: super::report::CostTables {
            rates,
            measured,
            full_estimate: estimate,
        },
    };
    let dir = cfg.report_dir(NAME);
    let readme = super::report::write(&dir, &screen)?;
    Ok(Some(readme))
}
