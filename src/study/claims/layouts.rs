//! `explore_layouts` (issue 9): which reading of the paper's Fig. 1b-g keeps its ordered
//! structure under vibration. Every candidate (a [`Reading`] of the layouts and a
//! [`Preparation`] of the packing) is run at the survival grid [`SURVIVAL_GAMMAS`] with the
//! structure probe on, and the candidate is *admissible* by a rule on survival alone, written
//! here before any run ([`admission`]); the drifts of every candidate are reported beside, never
//! used by the rule. [`select`] picks the reading the ordered claims run by default.
//!
//! The rule (fixed before the exploration was run): a candidate is admissible when each of its
//! B layouts (BL and BR), run at `Gamma = ADMISSION_GAMMA` (the paper's Fig. 4a-c value, where
//! its BL drifts), stays intact over at least [`ADMISSION_INTACT_FRACTION`] of the measured
//! window in more than half of the seeds. Among admissible candidates the one with the largest
//! mean intact fraction over its four asymmetric layouts and the whole survival grid is
//! selected (ties: the order of [`Candidate::all`]). With no admissible candidate, the one with
//! the largest value of that same score is selected and flagged as not admissible.
//!
//! History of the rule, for the record: the first version's fallback was the largest median
//! intact fraction of the B layouts at `ADMISSION_GAMMA`. A one-seed, 2 s smoke run of every
//! candidate at `Gamma = 1.25` (before the exploration proper, and before any drift was looked
//! at) broke every B layout within 0.15 s, so that score is zero for all candidates and its tie
//! rule alone would pick. The fallback now uses the selection score, which also counts the
//! lower Gamma of the grid; the admission rule itself is unchanged.

use super::run::{Point, RunResult};
use crate::model::lattice::{Layout, Reading};
use crate::scene::{ParticlesSpec, Scene};
use crate::study::error::StudyError;
use crate::util::stats;
use serde::{Deserialize, Serialize};

/// The survival grid: the Gamma values at which every candidate is run.
pub const SURVIVAL_GAMMAS: [f64; 4] = [0.7, 1.0, 1.25, 1.5];

/// The Gamma of the admission rule: the paper's value for Fig. 4a-c (BL drifts there).
pub const ADMISSION_GAMMA: f64 = 1.25;

/// A B layout passes in a seed when it is intact over at least this fraction of the measured
/// window.
pub const ADMISSION_INTACT_FRACTION: f64 = 0.8;

/// The settling time of the [`Preparation::Settled`] packings (the committed scenes'), s.
pub const SETTLE_SECONDS: f64 = 0.5;

/// How the ordered packing is prepared before the vibration starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Preparation {
    /// Gaussian velocities, then [`SETTLE_SECONDS`] under gravity with static walls (the
    /// committed scenes).
    Settled,
    /// Gaussian velocities on the exact lattice and the vibration at once: the paper's text
    /// describes the lattice and the velocities and says nothing about a settle.
    Unsettled,
}

impl Preparation {
    /// Both, in report order.
    pub const ALL: [Preparation; 2] = [Preparation::Settled, Preparation::Unsettled];

    /// `settle` or `nosettle`.
    pub fn name(self) -> &'static str {
        match self {
            Preparation::Settled => "settle",
            Preparation::Unsettled => "nosettle",
        }
    }

    /// The settling time, s.
    pub fn settle_time(self) -> f64 {
        match self {
            Preparation::Settled => SETTLE_SECONDS,
            Preparation::Unsettled => 0.0,
        }
    }
}

/// One candidate of the exploration: a reading and a preparation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Candidate {
    /// Where the layouts' vacancies sit.
    pub reading: Reading,
    /// How the packing is prepared.
    pub prep: Preparation,
}

impl Candidate {
    /// Every candidate, readings first (the order breaks ties of [`select`]).
    pub fn all() -> Vec<Candidate> {
        Reading::ALL
            .iter()
            .flat_map(|&reading| {
                Preparation::ALL
                    .iter()
                    .map(move |&prep| Candidate { reading, prep })
            })
            .collect()
    }

    /// `plate_mirror-settle`.
    pub fn name(&self) -> String {
        format!("{}-{}", self.reading.name(), self.prep.name())
    }

    /// The candidate of a name, if any.
    pub fn from_name(name: &str) -> Option<Candidate> {
        Candidate::all().into_iter().find(|c| c.name() == name)
    }

    /// The sweep family of one of the candidate's layouts. FC and SD do not depend on how the
    /// T layouts are read, so candidates with the same lattice and preparation share them
    /// (`7x9-settle-fc`); the asymmetric layouts are the candidate's own
    /// (`cluster_flip-settle-tl`).
    pub fn family(&self, layout: Layout) -> String {
        match layout {
            Layout::Fc | Layout::Sd => {
                let (r, c) = self.reading.shape();
                format!("{r}x{c}-{}-{}", self.prep.name(), layout.key())
            }
            _ => format!("{}-{}", self.name(), layout.key()),
        }
    }
}

/// The scene of `layout` under `candidate`, made from an ordered base scene (one of the
/// committed `quasi2d_ordered_*`): the reading's lattice with its explicit vacancies, the x
/// period of the lattice, the preparation's settling time; everything else (materials, walls,
/// velocities) from the base. `Err` when the base is not a hexagonal scene.
pub fn candidate_scene(
    base: &Scene,
    candidate: Candidate,
    layout: Layout,
) -> Result<Scene, String> {
    let mut s = base.clone();
    let ParticlesSpec::Hexagonal(crate::scene::HexagonalSpec {
        radius,
        rows,
        columns,
        layout: named,
        vacancies,
        mirror_x,
        reflect_z,
        settle_time,
        ..
    }) = &mut s.particles
    else {
        return Err(format!(
            "scene `{}`: the layout exploration needs an ordered (hexagonal) base scene",
            base.name.as_deref().unwrap_or("(unnamed)")
        ));
    };
    let (r, c) = candidate.reading.shape();
    *rows = r;
    *columns = c;
    *named = None;
    *vacancies = Some(
        candidate
            .reading
            .vacancies(layout)
            .iter()
            .map(|s| [s.row, s.col])
            .collect(),
    );
    *mirror_x = false;
    *reflect_z = false;
    *settle_time = candidate.prep.settle_time();
    // the x period 2 R columns, to the nanometre (as a scene file writes it: 0.036, 0.032)
    let period = (2.0 * *radius * c as f64 * 1e9).round() / 1e9;
    s.domain.hi[0] = s.domain.lo[0] + period;
    s.name = Some(candidate.family(layout));
    s.description = Some(format!(
        "ordered layout {} of reading {} ({}), prepared: {}",
        layout.name(),
        candidate.reading.name(),
        candidate.reading.description(),
        candidate.prep.name()
    ));
    Ok(s)
}

/// Every family of the exploration with its scene, each shared family once, in report order.
pub fn families(base: &Scene, candidates: &[Candidate]) -> Result<Vec<(String, Scene)>, String> {
    let mut out: Vec<(String, Scene)> = Vec::new();
    for &cand in candidates {
        for l in Layout::ALL {
            let f = cand.family(l);
            if out.iter().any(|(g, _)| *g == f) {
                continue;
            }
            out.push((f, candidate_scene(base, cand, l)?));
        }
    }
    Ok(out)
}

/// The intact fraction of a run's measured window (`NaN` without the structure probe).
pub fn window_intact(r: &RunResult) -> f64 {
    r.structure
        .as_ref()
        .map_or(f64::NAN, |s| s.intact.intact_fraction)
}

/// The survival of one family at one Gamma over its seeds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Survival {
    /// Sweep family (`cluster_flip-settle-bl`).
    pub family: String,
    /// Gamma.
    pub gamma: f64,
    /// Per seed (seed order): intact fraction of the measured window.
    pub intact: Vec<f64>,
    /// Per seed: the survival time from the start of the vibration, s (censored at the end of
    /// the run when the layout never broke).
    pub survival_time: Vec<f64>,
    /// Per seed: whether the layout never broke.
    pub never_broke: Vec<bool>,
    /// Median and mean of `intact`.
    pub median_intact: f64,
    /// Mean of `intact`.
    pub mean_intact: f64,
    /// Seeds with `intact >= ADMISSION_INTACT_FRACTION`.
    pub seeds_passing: usize,
}

/// The survival table: one row per family and Gamma, in the results' order.
pub fn survival(results: &[RunResult]) -> Vec<Survival> {
    let mut keys: Vec<(String, u64)> = Vec::new();
    for r in results {
        let k = (r.label.clone(), r.gamma.to_bits());
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    keys.iter()
        .map(|(f, g)| {
            let runs: Vec<&RunResult> = results
                .iter()
                .filter(|r| r.label == *f && r.gamma.to_bits() == *g)
                .collect();
            let intact: Vec<f64> = runs.iter().map(|r| window_intact(r)).collect();
            fn rec(r: &RunResult) -> Option<&crate::observe::structure::StructureTrack> {
                r.structure.as_ref().map(|s| &s.record.track)
            }
            Survival {
                family: f.clone(),
                gamma: f64::from_bits(*g),
                survival_time: runs
                    .iter()
                    .map(|r| rec(r).and_then(|t| t.survival_time).unwrap_or(f64::NAN))
                    .collect(),
                never_broke: runs
                    .iter()
                    .map(|r| rec(r).is_some_and(|t| t.never_broke))
                    .collect(),
                median_intact: stats::median(&intact),
                mean_intact: stats::mean(&intact),
                seeds_passing: intact
                    .iter()
                    .filter(|&&x| x >= ADMISSION_INTACT_FRACTION)
                    .count(),
                intact,
            }
        })
        .collect()
}

/// The admission of one candidate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Admission {
    /// `plate_mirror-settle`.
    pub candidate: String,
    /// Per B layout (BL, BR): seeds passing at `ADMISSION_GAMMA` and seeds run.
    pub b_layouts: Vec<(String, usize, usize)>,
    /// Both B layouts pass in more than half of their seeds.
    pub admissible: bool,
    /// Mean intact fraction over the asymmetric layouts and the survival grid (the selection
    /// score).
    pub score: f64,
    /// Median intact fraction of the B layouts at `ADMISSION_GAMMA` (reported).
    pub b_median: f64,
}

fn rows_of<'a>(table: &'a [Survival], family: &str) -> Vec<&'a Survival> {
    table.iter().filter(|s| s.family == family).collect()
}

/// The admission rule of the module docs, applied to one candidate's rows of the survival
/// table (it reads survival only).
pub fn admission(candidate: Candidate, table: &[Survival]) -> Admission {
    let at = |l: Layout| {
        rows_of(table, &candidate.family(l))
            .into_iter()
            .find(|s| s.gamma.to_bits() == ADMISSION_GAMMA.to_bits())
    };
    let mut b = Vec::new();
    let mut admissible = true;
    let mut b_intact = Vec::new();
    for l in [Layout::Bl, Layout::Br] {
        match at(l) {
            Some(s) => {
                let n = s.intact.len();
                b.push((l.key().to_string(), s.seeds_passing, n));
                admissible &= n > 0 && 2 * s.seeds_passing > n;
                b_intact.extend(s.intact.iter().copied());
            }
            None => {
                b.push((l.key().to_string(), 0, 0));
                admissible = false;
            }
        }
    }
    let all: Vec<f64> = [Layout::Bl, Layout::Br, Layout::Tl, Layout::Tr]
        .iter()
        .flat_map(|&l| {
            rows_of(table, &candidate.family(l))
                .into_iter()
                .flat_map(|s| s.intact.clone())
        })
        .collect();
    Admission {
        candidate: candidate.name(),
        b_layouts: b,
        admissible,
        score: if all.is_empty() {
            f64::NAN
        } else {
            stats::mean(&all)
        },
        b_median: if b_intact.is_empty() {
            f64::NAN
        } else {
            stats::median(&b_intact)
        },
    }
}

/// The outcome of [`select`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Selection {
    /// The selected candidate's name.
    pub selected: String,
    /// Whether it is admissible (false: no candidate was, and the fallback picked it).
    pub admissible: bool,
    /// Every candidate's admission, in order.
    pub admissions: Vec<Admission>,
}

/// The selection rule of the module docs.
pub fn select(candidates: &[Candidate], table: &[Survival]) -> Option<Selection> {
    let admissions: Vec<Admission> = candidates.iter().map(|&c| admission(c, table)).collect();
    let better = |a: f64, b: f64| a > b || (b.is_nan() && !a.is_nan());
    let mut pick: Option<usize> = None;
    for (i, a) in admissions.iter().enumerate() {
        if a.admissible && pick.is_none_or(|p| better(a.score, admissions[p].score)) {
            pick = Some(i);
        }
    }
    let admissible = pick.is_some();
    if pick.is_none() {
        for (i, a) in admissions.iter().enumerate() {
            if pick.is_none_or(|p| better(a.score, admissions[p].score)) {
                pick = Some(i);
            }
        }
    }
    let p = pick?;
    Some(Selection {
        selected: admissions[p].candidate.clone(),
        admissible,
        admissions,
    })
}

/// The drift of one family at one Gamma, over the whole window and over its intact part.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DriftRow {
    /// Sweep family.
    pub family: String,
    /// Gamma.
    pub gamma: f64,
    /// The point over the whole measured windows.
    pub whole: Point,
    /// The point over the intact parts (`None` when too few runs keep the structure long
    /// enough, see [`super::run::intact_point`]).
    pub intact: Option<Point>,
}

/// The drift table of every family and Gamma, whole windows and intact parts.
pub fn drifts(results: &[RunResult]) -> Vec<DriftRow> {
    let whole = super::run::points(results);
    whole
        .into_iter()
        .map(|p| {
            let runs: Vec<&RunResult> = results
                .iter()
                .filter(|r| r.label == p.label && r.gamma.to_bits() == p.gamma.to_bits())
                .collect();
            DriftRow {
                family: p.label.clone(),
                gamma: p.gamma,
                intact: super::run::intact_point(&runs),
                whole: p,
            }
        })
        .collect()
}

/// Sizes of the exploration. Default: two seeds, 5 s measured (a few minutes on 2 cores);
/// full: five seeds, 20 s measured (the windows of the admission rule), both with a 1 s
/// transient, 1 s blocks and the survival grid.
pub fn sizes() -> super::harness::Sizes {
    let timing = super::run::Timing {
        transient: 1.0,
        measure: 5.0,
        block: 1.0,
        sample: super::run::SAMPLE_SECONDS,
    };
    super::harness::Sizes {
        // the quick default: the lowest Gamma and the rule's, one seed (64 runs, a few minutes)
        gammas: vec![SURVIVAL_GAMMAS[0], ADMISSION_GAMMA],
        seeds: 1,
        timing,
        full_gammas: SURVIVAL_GAMMAS.to_vec(),
        full_seeds: 5,
        full_timing: super::run::Timing {
            measure: 20.0,
            ..timing
        },
    }
}

/// The base scene of every candidate: the committed FC scene (materials, walls, velocities).
pub const BASE_SCENE: &str = "quasi2d_ordered_fc";

/// A finished exploration.
pub struct Exploration {
    /// The plan run.
    pub plan: super::harness::Plan,
    /// Families and their scenes.
    pub families: Vec<(String, Scene)>,
    /// Every run, in member order.
    pub results: Vec<RunResult>,
    /// The survival table.
    pub survival: Vec<Survival>,
    /// The drift table.
    pub drifts: Vec<DriftRow>,
    /// The selection (`None` without candidates).
    pub selection: Option<Selection>,
    /// Runs run now and reused.
    pub ran: usize,
    /// Runs reused from the runs directory.
    pub reused: usize,
}

/// Run (or resume, or merge) the exploration; `None` after a `--shard` slice.
pub fn run(cfg: &super::harness::SweepConfig) -> Result<Option<Exploration>, StudyError> {
    use super::harness;
    let plan = cfg.plan(&sizes())?;
    let base = cfg.scene(BASE_SCENE)?;
    let candidates = Candidate::all();
    let fams = families(&base, &candidates).map_err(StudyError::Claim)?;
    for (f, s) in &fams {
        s.validate(f)?;
    }
    let members = harness::members(&fams, &plan, |_| super::run::Probes {
        structure: true,
        ..Default::default()
    })?;
    eprintln!(
        "explore_layouts: {} runs ({} candidates, {} families x {} Gamma x {} seeds, {} s transient + {} s measured each)",
        members.len(),
        candidates.len(),
        fams.len(),
        plan.gammas.len(),
        plan.seeds.len(),
        plan.timing.transient,
        plan.timing.measure
    );
    let Some((results, ran, reused)) =
        harness::run(&members, cfg, "layouts")?.into_complete("explore_layouts")
    else {
        return Ok(None);
    };
    let survival = survival(&results);
    let selection = select(&candidates, &survival);
    Ok(Some(Exploration {
        drifts: drifts(&results),
        survival,
        selection,
        plan,
        families: fams,
        results,
        ran,
        reused,
    }))
}

/// Write `report/explore_layouts/`: `summary.json` (plan, admissions, selection, the survival
/// and drift tables), `survival.csv`, `drift.csv`, `survival.png` and a generated `README.md`.
pub fn write_outputs(
    dir: &std::path::Path,
    e: &Exploration,
    full: bool,
    wall_seconds: f64,
) -> Result<(), StudyError> {
    use crate::util::fs::{write_atomic, write_csv_atomic, write_json_atomic};
    use crate::util::plot::{save_png, Figure, Series};
    let summary = serde_json::json!({
        "claim": "explore_layouts",
        "rule": RULE,
        "full": full,
        "plan": {"gammas": e.plan.gammas, "seeds": e.plan.seeds, "timing": e.plan.timing},
        "candidates": Candidate::all().iter().map(|c| serde_json::json!({
            "name": c.name(), "reading": c.reading.name(),
            "description": c.reading.description(), "preparation": c.prep.name()})).collect::<Vec<_>>(),
        "selection": e.selection,
        "survival": e.survival,
        "drifts": e.drifts,
        "runs": e.results.len(),
        "runs_this_invocation": e.ran,
        "runs_reused": e.reused,
        "run_seconds_total": e.results.iter().map(|r| r.wall_seconds).sum::<f64>(),
        "wall_seconds": wall_seconds,
        "version": crate::verdict::crate_version(),
        "scene_hashes": e.families.iter().map(|(f, s)| format!("{f}:{}", s.hash().unwrap_or_default())).collect::<Vec<_>>(),
    });
    write_json_atomic(&dir.join("summary.json"), &summary)?;
    let rows: Vec<Vec<String>> = e
        .survival
        .iter()
        .map(|s| {
            vec![
                s.family.clone(),
                s.gamma.to_string(),
                s.intact.len().to_string(),
                s.median_intact.to_string(),
                s.mean_intact.to_string(),
                s.seeds_passing.to_string(),
                stats::median(&s.survival_time).to_string(),
                s.never_broke.iter().filter(|b| **b).count().to_string(),
            ]
        })
        .collect();
    write_csv_atomic(
        &dir.join("survival.csv"),
        &[
            "family",
            "gamma",
            "seeds",
            "median_intact_fraction",
            "mean_intact_fraction",
            "seeds_intact_ge_0.8",
            "median_survival_time_s",
            "seeds_never_broke",
        ],
        &rows,
    )?;
    let rows: Vec<Vec<String>> = e
        .drifts
        .iter()
        .map(|d| {
            let (im, ise, iz, inn) = match &d.intact {
                Some(p) => (p.mean, p.se, p.z(), p.n),
                None => (f64::NAN, f64::NAN, f64::NAN, 0),
            };
            vec![
                d.family.clone(),
                d.gamma.to_string(),
                d.whole.mean.to_string(),
                d.whole.se.to_string(),
                d.whole.z().to_string(),
                im.to_string(),
                ise.to_string(),
                iz.to_string(),
                inn.to_string(),
            ]
        })
        .collect();
    write_csv_atomic(
        &dir.join("drift.csv"),
        &[
            "family",
            "gamma",
            "vx_mean_whole_m_per_s",
            "se_whole",
            "z_whole",
            "vx_mean_intact_m_per_s",
            "se_intact",
            "z_intact",
            "runs_intact",
        ],
        &rows,
    )?;
    // survival figure: median intact fraction of each candidate's BL and TL against Gamma
    let mut fig = Figure::new(
        "Survival of the asymmetric layouts (median over seeds of the intact fraction)",
        "Gamma",
        "intact fraction of the measured window",
    );
    fig.h_lines.push(ADMISSION_INTACT_FRACTION);
    for c in Candidate::all() {
        for l in [Layout::Bl, Layout::Tl] {
            let f = c.family(l);
            let pts: Vec<(f64, f64)> = e
                .survival
                .iter()
                .filter(|s| s.family == f)
                .map(|s| (s.gamma, s.median_intact))
                .collect();
            if !pts.is_empty() {
                fig = fig.with(Series::line_scatter(f, pts));
            }
        }
    }
    save_png(&fig, &dir.join("survival.png"), 1000, 650)?;
    write_atomic(
        &dir.join("README.md"),
        readme(e, full, wall_seconds).as_bytes(),
    )?;
    Ok(())
}

/// The rule, as written in the report.
pub const RULE: &str = "admissible: BL and BR each intact over >= 80 % of the measured window at \
    Gamma = 1.25 in more than half of the seeds (survival only, never drift); selected: the \
    admissible candidate with the largest mean intact fraction over BL, BR, TL, TR and the whole \
    survival grid (ties: candidate order); with none admissible, the candidate with the largest \
    value of that score, flagged as not admissible";

fn readme(e: &Exploration, full: bool, wall: f64) -> String {
    let mut md = format!(
        "# explore_layouts\n\nGenerated by `cargo run --release --bin explore_layouts{}`; do not edit \
         (the readings are explained in [../packings/README.md](../packings/README.md)).\n\n\
         Which reading of the paper's Fig. 1b-g keeps its ordered structure under vibration. Every \
         candidate (a reading and a preparation) runs FC, SD, BL, BR, TL, TR at Gamma = {:?}, seeds \
         {:?}, {} s transient and {} s measured, with the structure probe (a snapshot every 0.05 s: \
         every grain assigned to a lattice site allowing for the packing's drift; *intact* when the \
         vacancies are the layout's, up to a translation by whole sites, and no grain is off its \
         site).\n\n**Rule, fixed in code before the runs** (`src/study/claims/layouts.rs`): {RULE}.\n\n",
        if full { " -- --full" } else { "" },
        e.plan.gammas,
        e.plan.seeds,
        e.plan.timing.transient,
        e.plan.timing.measure
    );
    if let Some(sel) = &e.selection {
        md.push_str(&format!(
            "**Selected: `{}`** ({}).\n\n| candidate | BL seeds intact >= 0.8 at 1.25 | BR | admissible | score (mean intact, asymmetric, all Gamma) | B median at 1.25 |\n|---|---|---|---|---|---|\n",
            sel.selected,
            if sel.admissible { "admissible" } else { "no candidate is admissible: fallback rule" }
        ));
        for a in &sel.admissions {
            let b = |i: usize| {
                a.b_layouts
                    .get(i)
                    .map_or("-".to_string(), |x| format!("{} / {}", x.1, x.2))
            };
            md.push_str(&format!(
                "| {} | {} | {} | {} | {:.3} | {:.3} |\n",
                a.candidate,
                b(0),
                b(1),
                a.admissible,
                a.score,
                a.b_median
            ));
        }
    }
    md.push_str("\n![survival](survival.png)\n\n## Survival\n\nMedian over seeds of the intact fraction of the measured window (in brackets: median survival time from the start of the vibration, s; `*` when no seed broke).\n\n| family |");
    for g in &e.plan.gammas {
        md.push_str(&format!(" Gamma {g} |"));
    }
    md.push_str("\n|---|");
    for _ in &e.plan.gammas {
        md.push_str("---|");
    }
    md.push('\n');
    for (f, _) in &e.families {
        md.push_str(&format!("| {f} |"));
        for g in &e.plan.gammas {
            match e
                .survival
                .iter()
                .find(|s| s.family == *f && s.gamma.to_bits() == g.to_bits())
            {
                Some(s) => md.push_str(&format!(
                    " {:.2} ({:.2}{}) |",
                    s.median_intact,
                    stats::median(&s.survival_time),
                    if s.never_broke.iter().all(|b| *b) {
                        "*"
                    } else {
                        ""
                    }
                )),
                None => md.push_str(" - |"),
            }
        }
        md.push('\n');
    }
    md.push_str(
        "\n## Drift of every candidate\n\n<Vx_cm> in mm/s over the whole measured window and over its \
         intact part (runs whose layout held at least 2 s inside the window, at least 3 such runs; \
         `-` otherwise). Shown for information: the rule above does not read it.\n\n\
         | family | Gamma | whole (mm/s) | z | intact part (mm/s) | z | runs |\n|---|---|---|---|---|---|---|\n",
    );
    for d in &e.drifts {
        let (im, iz, n) = match &d.intact {
            Some(p) => (
                format!("{:.4} +- {:.4}", p.mean * 1e3, p.se * 1e3),
                format!("{:.1}", p.z()),
                p.n,
            ),
            None => ("-".into(), "-".into(), 0),
        };
        md.push_str(&format!(
            "| {} | {} | {:.4} +- {:.4} | {:.1} | {} | {} | {} |\n",
            d.family,
            d.gamma,
            d.whole.mean * 1e3,
            d.whole.se * 1e3,
            d.whole.z(),
            im,
            iz,
            n
        ));
    }
    md.push_str(&format!(
        "\n{} runs ({} run now, {} reused), {:.0} s of run time, wall {:.0} s.\n",
        e.results.len(),
        e.ran,
        e.reused,
        e.results.iter().map(|r| r.wall_seconds).sum::<f64>(),
        wall
    ));
    md
}
