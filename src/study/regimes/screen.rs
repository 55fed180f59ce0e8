//! The screen's driver (`explore_regimes`): the plan after the command line's overrides, the
//! families' scenes, the sweep through the claims' harness (resumable, shardable, progress),
//! the maps, the cost, and the report.

use super::map::build_map;
use super::run::{members, Family, Plan, RegimeResult, RegimeRun};
use super::variants::Variant;
use crate::scene::{ParticlesSpec, Scene};
use crate::study::claims::harness::{self, SweepConfig, REPORT_ROOT, RUNS_DIR};
use crate::study::claims::layouts;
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
        layouts::reading(Some(r)).map_err(|m| StudyError::invalid("--reading", m))?;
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
        let cand = layouts::reading(Some(r)).map_err(|m| StudyError::invalid("reading", m))?;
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

/// `explore_regimes --help` in one line.
pub const ABOUT: &str = "The stated model's regime map: Gamma_s (ordered layouts stop being intact), Gamma_d (random packings stop drifting), Gamma_f (random packings become fluid), under the paper's table and one change at a time of what it leaves open";

/// The body of `explore_regimes --help`, formatted from the plan's, the rules' and the
/// variants' constants (no number typed twice).
pub fn help() -> String {
    use super::rules;
    use super::run::{self, Plan};
    let full = Plan::full();
    let quick = Plan::quick();
    let g = run::grid();
    let t = |t: &crate::study::claims::run::Timing| {
        format!(
            "{} s transient + {} s measured in {} s blocks",
            t.transient, t.measure, t.block
        )
    };
    let names = |p: &Plan| {
        p.variants
            .iter()
            .map(|v| v.name)
            .collect::<Vec<_>>()
            .join(", ")
    };
    let layouts = run::LAYOUTS.join(", ").to_uppercase();
    format!(
        "The stated model's regime map (issue 28).\n\n\
Runs random packings ({RANDOM_SCENE}, one pour seed per realization) and the ordered {layouts} of the \
readings {readings} on a log-spaced Gamma grid ({g0} to {g1}, {n} points a factor sqrt 2 apart; the ordered \
layouts up to {omax}) at the scenes' f = 100 Hz. Every run carries the structure probe (ordered), the fluidity \
probe (per {lag} s lag: the relative mean square displacement in R_min^2 and the fraction of the grains that \
changed neighbours), the bottom layer's flight fraction and the lid's contacts, the bottom plate's sliding \
fraction (claim_sliding's definition), the drift with its block error and the blocking check, and \
sigma^2(Vx_cm). The rules (src/study/regimes/rules.rs, fixed before any run): intact = the layout held over \
>= {intact} of the measured window; fluid = on average more than {fluid} of the grains changed neighbours per \
lag; drift significant = |<Vx_cm>| > {k} blocking-corrected standard errors and a displacement >= {floor} \
R_min over the window; a point says yes by majority of its seeds, clear when the Wilson interval at {z} \
standard error excludes 1/2; each boundary (Gamma_s, Gamma_d, Gamma_f) is a regime's upper edge with an \
interval from the grid and the seeds. A run stopped by the engine's overlap guard is recorded as the limit \
of the model's validity (the guard is never loosened).\n\n\
The variants (src/study/regimes/variants.rs, fixed before any run; --list prints them with their reasons): \
{all}.\n\n\
Default (a tiny map, about a minute of CPU): the variants {qv}; random packings at Gamma {qrg:?} ({qrs} seeds), \
{ql} of the reading {qr} at {qog:?} ({qos} seeds), {qt}; its README estimates the full screen's cost per \
variant from the measured rates; writes report/quick/explore_regimes/. --full: every variant, the whole grid, \
{frs} pour seeds and {fos} velocity seeds; random packings {frt}, ordered layouts {fot} (short windows the \
rules allow; the README states the power they leave); 1.06 CPU hours measured (3434 distinct runs); its runs are kept in \
{FULL_RUNS_DIR}/ (compact, committed) unless --runs-dir says otherwise; writes report/explore_regimes/. Run it \
sharded with --shard k/n, then --merge (experiments/slurm/explore_regimes.sh); finished runs are never redone. \
--variants runs a subset (the paper's is always added; the README then says which variants did not run and \
the command that runs them); --gammas, --seeds, --time, --transient and --block apply to every family; \
--reading restricts the ordered layouts to one reading.\n\n\
Writes summary.json (schema {schema}: per variant the boundaries with their intervals and per Gamma and family \
the regime labels; the README's 'summary.json' section describes it), runs.csv, points.csv, boundaries.csv, \
restitution.csv, null_model.csv (the whole-window null model of the ordered claims' sign changes, from their \
committed runs), phase_diagram.png, phase_diagrams_all.png, boundary_shift.png and README.md (--report DIR \
writes DIR/explore_regimes/).",
        readings = full.readings.join(" and "),
        g0 = g[0],
        g1 = g[g.len() - 1],
        n = g.len(),
        omax = run::ORDERED_GAMMA_MAX,
        lag = run::LAG_SECONDS,
        intact = rules::INTACT_WINDOW_FRACTION,
        fluid = rules::FLUID_CHANGED_FRACTION,
        k = rules::DRIFT_K,
        floor = rules::DRIFT_FLOOR_RMIN,
        z = rules::CLEAR_Z,
        all = names(&full),
        qv = names(&quick),
        qrg = quick.random_gammas,
        qrs = quick.random_seeds.len(),
        ql = quick.layouts.join(", ").to_uppercase(),
        qr = quick.readings.join(", "),
        qog = quick.ordered_gammas,
        qos = quick.ordered_seeds.len(),
        qt = t(&quick.random_timing),
        frs = full.random_seeds.len(),
        fos = full.ordered_seeds.len(),
        frt = t(&full.random_timing),
        fot = t(&full.ordered_timing),
        schema = super::report::SUMMARY_SCHEMA,
    )
}
