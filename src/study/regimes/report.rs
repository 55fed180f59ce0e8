//! `report/explore_regimes/`: `summary.json` (per variant the boundaries with their intervals
//! and, per `Gamma` and family, the regime labels, in the form the claims' verdicts read),
//! `runs.csv` (every run's compact record), `points.csv`, `boundaries.csv`,
//! `restitution.csv`, `null_model.csv`, the phase diagrams, the boundary-shift figure and a
//! generated `README.md` that includes the hand-written `discussion.md` of the directory.

use super::figures::{boundaries, phase_figure, shift_figure};
use super::map::{MapPoint, VariantMap};
use super::null::LayoutNull;
use super::restitution::RestitutionRow;
use super::rules::{self, Boundary, Edge, Row};
use super::variants::Variant;
use crate::study::error::StudyError;
use crate::util::fs::{write_atomic, write_csv_atomic, write_json_atomic};
use crate::util::markdown::{escape_cell, table};
use crate::util::plot::{save_panels_png, save_png};
use serde_json::{json, Value};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The plan as the report states it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PlanSummary {
    /// `--full` or the quick default.
    pub full: bool,
    /// The random packings' grid (nominal `Gamma`).
    pub random_gammas: Vec<f64>,
    /// The ordered layouts' grid.
    pub ordered_gammas: Vec<f64>,
    pub random_seeds: usize,
    pub ordered_seeds: usize,
    pub readings: Vec<String>,
    pub layouts: Vec<String>,
    /// `(transient, measured, block)` of the random packings' runs, s.
    pub random_timing: (f64, f64, f64),
    /// The same for the ordered layouts.
    pub ordered_timing: (f64, f64, f64),
}

/// Everything the report shows.
pub struct Screen<'a> {
    pub plan: PlanSummary,
    /// Every run's record.
    pub rows: &'a [Row],
    /// The variants with their maps, in list order (the paper's first).
    pub maps: Vec<(Variant, VariantMap)>,
    pub restitution: &'a [RestitutionRow],
    /// `(plate damping factor, grain-plate restitution at 0.1 m/s, R = 2 mm, paper dt)`.
    pub plate_restitution: &'a [(f64, f64)],
    /// The whole-window null model per reading.
    pub null: &'a [(String, Vec<LayoutNull>)],
    /// Runs run now and reused.
    pub ran: usize,
    pub reused: usize,
    /// Wall seconds of this invocation.
    pub wall_seconds: f64,
    /// The command that produced it.
    pub command: String,
    /// What the screen cost, and what the full screen costs.
    pub cost: CostTables,
}

/// The cost of the screen.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct CostTables {
    /// CPU seconds per simulated second by kind of run (`random`, `ordered`, `stiff`), measured
    /// on this sweep's finished runs.
    pub rates: Vec<(String, f64)>,
    /// This sweep's runs per variant, measured.
    pub measured: Vec<super::screen::Cost>,
    /// The full screen per variant, estimated from `rates` (the quick default only).
    pub full_estimate: Vec<super::screen::Cost>,
}

/// `x` for a table: 3 significant digits, `-` for `None` / `NaN`.
fn g3(x: Option<f64>) -> String {
    match x {
        Some(v) if v.is_finite() => format!("{}", super::restitution::round_significant(v, 3)),
        _ => "-".into(),
    }
}

/// A boundary in words: `1.41 [1, 2]`, `< 0.5 (hi 0.707)`, `> 45.3 (lo 32)`.
pub fn boundary_text(b: &Boundary) -> String {
    let lo = b.lo.map_or("open".to_string(), |v| g3(Some(v)));
    let hi = b.hi.map_or("open".to_string(), |v| g3(Some(v)));
    let mut s = match b.edge {
        Edge::NoData => "no data".to_string(),
        Edge::Inside => format!("{} [{lo}, {hi}]", g3(b.estimate)),
        Edge::Below => format!("< {} [{lo}, {hi}]", g3(b.grid.map(|g| g.0))),
        Edge::Above => format!("> {} [{lo}, {hi}]", g3(b.grid.map(|g| g.1))),
    };
    if !b.monotone {
        s.push_str(" (re-entrant)");
    }
    s
}

fn boundary_json(b: &Boundary) -> Value {
    json!({"edge": b.edge, "estimate": b.estimate, "lo": b.lo, "hi": b.hi,
           "last_yes": b.last_yes, "first_no": b.first_no, "monotone": b.monotone,
           "grid": b.grid.map(|g| [g.0, g.1]), "text": boundary_text(b)})
}

fn vote_json(v: &rules::Vote) -> Value {
    json!([v.yes, v.n])
}

fn label_json(p: &MapPoint) -> Value {
    json!({"family": p.family, "reading": p.reading, "packing": p.packing, "gamma": p.gamma,
           "runs": p.runs, "stopped": p.stopped,
           "intact": p.labels.intact, "fluid": p.labels.fluid,
           "drift_significant": p.labels.drift_significant,
           "votes": {"intact": p.intact.as_ref().map(vote_json), "fluid": vote_json(&p.fluid),
                     "fluid_msd": vote_json(&p.fluid_msd), "drift": vote_json(&p.drift)}})
}

/// The variant's change in words.
pub fn change_text(v: &Variant) -> String {
    use super::variants::Change::*;
    match v.change {
        Paper => "none (the supplement's table)".into(),
        GrainGammaN {
            restitution,
            gamma_n,
        } => format!("grain-grain gamma_n = {gamma_n:e} /(s m) (e = {restitution} at 0.1 m/s)"),
        GrainGammaT(f) => format!("grain-grain gamma_t x {f}"),
        GrainMu(m) => format!("grain-grain mu = {m}"),
        PlateMu(m) => format!("grain-plate mu = {m} (both plates)"),
        PlateDamping(f) => format!("grain-plate gamma_n and gamma_t x {f}"),
        FrictionlessLid => "the lid without tangential interaction".into(),
        NoLid => format!(
            "no lid (box raised to {} m)",
            super::variants::NO_LID_HEIGHT
        ),
        SideGap(f) => format!("side-wall gap 2 R_max x {f}"),
        VelocitySpread(f) => format!("lattice velocity spread x {f}"),
        PeakToPeak => "Gamma read as 2 A omega^2 / g (amplitude halved at a nominal Gamma)".into(),
        Stiffer(f) => format!("moduli x {f}, restitution kept, dt / sqrt({f})"),
    }
}

fn cpu_of(rows: &[Row], variant: &str) -> (usize, f64) {
    let r: Vec<&Row> = rows.iter().filter(|r| r.variant == variant).collect();
    (r.len(), r.iter().map(|r| r.cpu_seconds).sum())
}

/// The variants of the fixed list that this screen did not run (the quick default and a
/// `--variants` subset leave some out).
pub fn variants_not_run(s: &Screen) -> Vec<&'static str> {
    super::variants::variants()
        .iter()
        .map(|v| v.name)
        .filter(|n| !s.maps.iter().any(|(v, _)| v.name == *n))
        .collect()
}

/// The command that runs the variants this screen left out (with the ones it ran: every
/// finished run is reused), or `None` when none is left out.
pub fn rest_command(s: &Screen) -> Option<String> {
    let rest = variants_not_run(s);
    if rest.is_empty() {
        return None;
    }
    let mut all: Vec<&str> = s
        .maps
        .iter()
        .map(|(v, _)| v.name)
        .filter(|n| *n != "paper")
        .collect();
    all.extend(rest);
    Some(format!(
        "cargo run --release --bin explore_regimes -- --full --variants {}",
        all.join(",")
    ))
}

/// Whether this is the whole screen: `--full` and every variant of the list.
pub fn complete(s: &Screen) -> bool {
    s.plan.full && variants_not_run(s).is_empty()
}

/// Version of `summary.json`'s layout (README, "summary.json"): bump it when a field a reader
/// relies on changes.
pub const SUMMARY_SCHEMA: u32 = 1;

/// The README's "Power of the windows": what the windows and seeds of this screen can see, and,
/// from the paper variant's random packings, the smallest drift each Gamma could call
/// significant (the larger of `DRIFT_K` corrected errors and the magnitude floor).
pub fn power_text(s: &Screen) -> String {
    use crate::util::stats::median;
    let mut md = String::from("## Power of the windows\n\n");
    let p = &s.plan;
    let (ot, om) = (p.ordered_timing.0, p.ordered_timing.1);
    let _ = writeln!(md, "- ordered layouts: *intact* asks the layout to hold over {:.1} s of the {om} s measured window (after the scene's settle and the {ot} s transient), a lenient bar next to the ordered claims' windows: a layout that lasts a few seconds is intact here. So `Gamma_s` found here is an upper bound of the long-window one; a layout *broken* here is broken for those claims too. With {} velocity seeds a clear vote is unanimous.", rules::INTACT_WINDOW_FRACTION * om, p.ordered_seeds);
    let _ = writeln!(md, "- random packings: *fluid* averages the neighbour changes over {:.0} lags of {} s; with {} pour seeds a clear vote needs {} of them. *Drift significant* needs |<Vx_cm>| above {} blocking-corrected standard errors of {:.0} blocks of {} s and a displacement of {} R_min over the {} s window; the smallest drift each Gamma could call significant, from the paper variant's runs (median over seeds):\n", p.random_timing.1 / crate::observe::fluidity::FLUIDITY_LAG_SECONDS, crate::observe::fluidity::FLUIDITY_LAG_SECONDS, p.random_seeds, clear_majority(p.random_seeds), rules::DRIFT_K, p.random_timing.1 / p.random_timing.2, p.random_timing.2, rules::DRIFT_FLOOR_RMIN, p.random_timing.1);
    let rows: Vec<&Row> = s
        .rows
        .iter()
        .filter(|r| r.variant == "paper" && r.reading.is_none() && r.completed())
        .collect();
    let mut gs: Vec<f64> = rows.iter().map(|r| r.gamma).collect();
    gs.sort_by(f64::total_cmp);
    gs.dedup();
    md.push_str(&table(
        &[
            "Gamma",
            "runs",
            "median 3 se max(1, r), m/s",
            "floor, m/s",
            "smallest significant drift, m/s",
            "median abs(<Vx_cm>), m/s",
        ],
        gs.iter().map(|&g| {
            let rr: Vec<&&Row> = rows.iter().filter(|r| r.gamma == g).collect();
            let se = median(
                &rr.iter()
                    .map(|r| rules::DRIFT_K * r.corrected_se())
                    .collect::<Vec<_>>(),
            );
            let floor = median(
                &rr.iter()
                    .map(|r| rules::DRIFT_FLOOR_RMIN * r.rmin / r.measured)
                    .collect::<Vec<_>>(),
            );
            let v = median(&rr.iter().map(|r| r.vx_mean.abs()).collect::<Vec<_>>());
            vec![
                g3(Some(g)),
                rr.len().to_string(),
                g3(Some(se)),
                g3(Some(floor)),
                g3(Some(se.max(floor))),
                g3(Some(v)),
            ]
        }),
    ));
    md.push('\n');
    md
}

/// The smallest count of `n` seeds whose Wilson interval at `CLEAR_Z` excludes 1/2.
fn clear_majority(n: usize) -> String {
    (0..=n)
        .find(|&k| crate::study::claims::rules::wilson(k, n, rules::CLEAR_Z).0 > 0.5)
        .map_or("-".to_string(), |k| k.to_string())
}

/// The README's description of `summary.json` (schema [`SUMMARY_SCHEMA`]).
pub const SCHEMA_TEXT: &str = "## summary.json\n\n\
Schema 1 (`schema`). Top level: `complete` (true only for `--full` with every variant of the list), `full`, `variants_run`, `variants_not_run`, `command_for_the_rest` (null when complete), `plan` (grids, seeds, readings, layouts, `(transient, measured, block)` windows in s), `rules` (each rule in words), `paper_nominal` (the paper's Gamma values drawn on the figures), `reaching_paper` (the variants that move a boundary to the paper's value, each `{variant, boundary, interval}`: the rule of item 4), `restitution`, `plate_restitution`, `null_model`, run counts, `cost`, `command`, `version`, and `variants`, one object per variant run:\n\n\
- `name`, `group`, `factor`, `paper_factor`, `families` (`All`, `Random`, `Ordered`: which families it changes), `change`, `justification`, `runs`, `cpu_seconds`;\n\
- `boundaries`: `gamma_s` (a list, one per reading: `of` the reading, `pooled` its asymmetric layouts voting together, e.g. `[\"bl\", \"br\"]`, `boundary`), `gamma_s_family` (a list, one per ordered family: `of` = `<reading>/<layout>`, `boundary`; both lists empty when the variant runs no ordered layout), `gamma_d`, `gamma_f` (deciding: neighbour changes), `gamma_f_msd` (beside: relative MSD); each of the last three a boundary or null when the variant does not run random packings;\n\
- a **boundary** is `{edge, estimate, lo, hi, last_yes, first_no, monotone, grid, text}`: `edge` is `NoData` (no point voted), `Below` (not even the grid's lowest point is in the regime: the regime ends below `grid[0]`), `Inside` (the regime's upper edge lies between `last_yes` and `first_no`, `estimate` their geometric mean, the interval `[lo, hi]`, either end null when open beyond the grid), `Above` (the grid's highest point is still in the regime: the edge is above `grid[1]`); `monotone` false flags a regime that comes back above a gap; `text` is the README's rendering. All Gamma are nominal (the variant's own axis: for `peak_to_peak`, the nominal Gamma a reader of the paper would quote);\n\
- `validity`: per family, `first_stop` (the lowest grid Gamma where a run stopped on the overlap guard, null: none), `last_clean` (the grid point below it), `stops` as `[Gamma, runs stopped, runs]`;\n\
- `labels`: one object per family and grid Gamma: `family` (`random` or `<reading>/<layout>`), `reading` (null for random), `packing` (`random`, `bl`, `br`, `fc`), `gamma` (nominal), `runs`, `stopped`, the point's regime labels `intact` (ordered families only, else null), `fluid`, `drift_significant` (true / false by majority of the completed runs, null when none completed), and `votes` `{intact, fluid, fluid_msd, drift}` each `[yes, completed runs]` (`intact` null for random packings).\n\n\
A reader that wants \"is Gamma G fluid in the paper's model\" takes the variant `paper`, the label with `family` `random` and `gamma` G and reads `fluid`; \"does an intact structure exist above Gamma 0.8\" reads `intact` of the ordered families' labels with `gamma` > 0.8, or `boundaries.gamma_s_family[*].boundary`. The per-run measurements are in `runs.csv`, the per-point medians in `points.csv`.\n\n";

/// `summary.json`'s content.
/// Whether `x` lies in the boundary's interval `[lo, hi]` (an open end reaches beyond the grid;
/// a boundary with no data contains nothing).
pub fn interval_contains(b: &Boundary, x: f64) -> bool {
    b.edge != Edge::NoData && b.lo.is_none_or(|lo| lo <= x) && b.hi.is_none_or(|hi| x <= hi)
}

/// Issue 28 item 4's trigger: a variant **moves a boundary to the paper's value** when the
/// paper's nominal value lies in the variant's interval and not in the paper table's: `Gamma_s`
/// of a reading against the paper's `Gamma ~ 3` ([`super::figures::PAPER_ORDERED_DESTROYED`]),
/// `Gamma_f` against its "typically Gamma > 10" ([`super::figures::PAPER_FLUID`]). Such a
/// variant is to be rerun on the affected claims as a named model variant. Returns
/// `(variant, boundary, the variant's interval)` for each.
pub fn reaching_paper(s: &Screen) -> Vec<(String, String, String)> {
    use super::figures::{PAPER_FLUID, PAPER_ORDERED_DESTROYED};
    let Some((_, paper)) = s.maps.iter().find(|(v, _)| v.name == "paper") else {
        return Vec::new();
    };
    let moved = |b: &Boundary, p: Option<&Boundary>, x: f64| {
        interval_contains(b, x) && !p.is_some_and(|p| interval_contains(p, x))
    };
    let mut out = Vec::new();
    for (v, m) in s.maps.iter().filter(|(v, _)| v.name != "paper") {
        for b in &m.gamma_s {
            let p = paper
                .gamma_s
                .iter()
                .find(|q| q.of == b.of)
                .map(|q| &q.boundary);
            if moved(&b.boundary, p, PAPER_ORDERED_DESTROYED) {
                out.push((
                    v.name.to_string(),
                    format!("Gamma_s ({})", b.of),
                    boundary_text(&b.boundary),
                ));
            }
        }
        if let Some(b) = &m.gamma_f {
            if moved(b, paper.gamma_f.as_ref(), PAPER_FLUID) {
                out.push((v.name.to_string(), "Gamma_f".into(), boundary_text(b)));
            }
        }
    }
    out
}

pub fn summary(s: &Screen) -> Value {
    let variants: Vec<Value> = s
        .maps
        .iter()
        .map(|(v, m)| {
            let (runs, cpu) = cpu_of(s.rows, v.name);
            json!({
                "name": v.name, "group": v.group, "factor": v.factor,
                "paper_factor": v.paper_factor(), "families": v.families,
                "change": change_text(v), "justification": v.justification,
                "boundaries": {
                    "gamma_s": m.gamma_s.iter().map(|b| json!({"of": b.of, "pooled": b.pooled, "boundary": boundary_json(&b.boundary)})).collect::<Vec<_>>(),
                    "gamma_s_family": m.gamma_s_family.iter().map(|b| json!({"of": b.of, "boundary": boundary_json(&b.boundary)})).collect::<Vec<_>>(),
                    "gamma_f": m.gamma_f.as_ref().map(boundary_json),
                    "gamma_f_msd": m.gamma_f_msd.as_ref().map(boundary_json),
                    "gamma_d": m.gamma_d.as_ref().map(boundary_json),
                },
                "validity": m.validity.iter().map(|(f, val)| json!({"family": f, "first_stop": val.first_stop,
                    "last_clean": val.last_clean, "stops": val.stops})).collect::<Vec<_>>(),
                "labels": m.points.iter().map(label_json).collect::<Vec<_>>(),
                "runs": runs, "cpu_seconds": cpu,
            })
        })
        .collect();
    let cpu: f64 = s.rows.iter().map(|r| r.cpu_seconds).sum();
    json!({
        "claim": "explore_regimes",
        "statement": "where in Gamma the stated model has its regimes (ordered layouts intact, random packings drifting, random packings fluid), and how the choices the paper leaves open move them",
        "schema": SUMMARY_SCHEMA,
        "full": s.plan.full,
        "complete": complete(s),
        "variants_run": s.maps.iter().map(|(v, _)| v.name).collect::<Vec<_>>(),
        "variants_not_run": variants_not_run(s),
        "command_for_the_rest": rest_command(s),
        "plan": s.plan,
        "rules": {
            "intact": format!("intact fraction of the measured window >= {}", rules::INTACT_WINDOW_FRACTION),
            "fluid": format!("mean fraction of grains changing neighbours per {} s lag > {} (bonds < {} (R_i + R_j), apart > {} (R_i + R_j))",
                crate::observe::fluidity::FLUIDITY_LAG_SECONDS, rules::FLUID_CHANGED_FRACTION,
                crate::observe::fluidity::BOND_FORM, crate::observe::fluidity::BOND_BREAK),
            "fluid_msd_beside": format!("relative MSD per lag > {} R_min^2", rules::FLUID_MSD_RMIN2),
            "drift_significant": format!("|<Vx_cm>| > {} se max(1, blocking ratio (x{} blocks)) and displacement over the window >= {} R_min",
                rules::DRIFT_K, rules::BLOCKING_K, rules::DRIFT_FLOOR_RMIN),
            "majority": "more than half of the point's completed runs",
            "clear": format!("Wilson score interval at {} standard errors excludes 1/2", rules::CLEAR_Z),
            "boundary": "upper edge of the regime: bracket [last majority-yes grid point, next grid point], estimate their geometric mean; interval from the last clear-yes point at or below the bracket to the first clear-no point above it (open: beyond the grid)",
            "gamma_s": "upper edge of 'intact' per reading over its asymmetric layouts (BL, BR) pooled; per family beside (the defect-free FC among them)",
            "gamma_d": "upper edge of 'drift significant' (random packings)",
            "gamma_f": "upper edge of 'not fluid' (random packings)",
            "validity": "the first grid point where a run stopped on the engine's overlap guard (never loosened)",
        },
        "paper_nominal": {"sign_changes_with_fixed_structure": [super::figures::PAPER_ZOOM.0, super::figures::PAPER_ZOOM.1],
                          "ordered_destroyed": super::figures::PAPER_ORDERED_DESTROYED,
                          "fluid_above": super::figures::PAPER_FLUID},
        "variants": variants,
        "reaching_paper": reaching_paper(s).iter().map(|(v, b, t)| json!({"variant": v, "boundary": b, "interval": t})).collect::<Vec<_>>(),
        "restitution": s.restitution,
        "plate_restitution": s.plate_restitution.iter().map(|(f, e)| json!({"plate_damping_factor": f, "e": e})).collect::<Vec<_>>(),
        "null_model": s.null.iter().map(|(r, ls)| json!({"reading": r, "layouts": ls})).collect::<Vec<_>>(),
        "runs": s.rows.len(),
        "runs_stopped": s.rows.iter().filter(|r| !r.completed()).count(),
        "runs_this_invocation": s.ran,
        "runs_reused": s.reused,
        "cpu_seconds_runs": cpu,
        "cost": s.cost,
        "wall_seconds": s.wall_seconds,
        "command": s.command,
        "version": crate::verdict::crate_version(),
    })
}

fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        String::new()
    }
}

fn opt(x: Option<f64>) -> String {
    x.map(num).unwrap_or_default()
}

fn write_csvs(dir: &Path, s: &Screen) -> Result<(), StudyError> {
    let rows: Vec<Vec<String>> = s
        .rows
        .iter()
        .map(|r| {
            vec![
                r.variant.clone(),
                r.family(),
                num(r.gamma),
                r.seed.to_string(),
                opt(r.stopped),
                num(r.vx_mean),
                num(r.vx_se),
                num(r.blocking),
                num(r.vx_var),
                num(r.intact_fraction),
                num(r.msd_rel),
                num(r.changed_fraction),
                num(r.flight_fraction),
                num(r.sliding_fraction),
                num(r.lid_fraction),
                num(r.lid_force_over_weight),
                format!("{:.2}", r.cpu_seconds),
                r.intact().map_or(String::new(), |b| b.to_string()),
                r.fluid().map_or(String::new(), |b| b.to_string()),
                r.drift_significant()
                    .map_or(String::new(), |b| b.to_string()),
            ]
        })
        .collect();
    write_csv_atomic(
        &dir.join("runs.csv"),
        &[
            "variant",
            "family",
            "gamma",
            "seed",
            "stopped_at_s",
            "vx_mean_m_per_s",
            "vx_se_blocks",
            "blocking_ratio",
            "vx_var_m2_per_s2",
            "intact_fraction",
            "msd_rel_rmin2",
            "changed_fraction",
            "flight_fraction",
            "sliding_fraction",
            "lid_fraction",
            "lid_force_over_weight",
            "cpu_seconds",
            "intact",
            "fluid",
            "drift_significant",
        ],
        &rows,
    )?;
    let mut points = Vec::new();
    let mut bounds = Vec::new();
    for (v, m) in &s.maps {
        for p in &m.points {
            let vote =
                |x: Option<&rules::Vote>| x.map_or(String::new(), |x| format!("{}/{}", x.yes, x.n));
            let lab = |x: Option<bool>| x.map_or(String::new(), |b| b.to_string());
            points.push(vec![
                v.name.to_string(),
                p.family.clone(),
                num(p.gamma),
                p.runs.to_string(),
                p.stopped.to_string(),
                vote(p.intact.as_ref()),
                vote(Some(&p.fluid)),
                vote(Some(&p.fluid_msd)),
                vote(Some(&p.drift)),
                lab(p.labels.intact),
                lab(p.labels.fluid),
                lab(p.labels.drift_significant),
                num(p.median_intact_fraction),
                num(p.median_changed_fraction),
                num(p.median_msd_rel),
                num(p.median_abs_vx),
                num(p.detectable_vx),
                num(p.median_vx_var),
                num(p.median_flight_fraction),
                num(p.median_sliding_fraction),
                num(p.median_lid_fraction),
                num(p.median_lid_force_over_weight),
            ]);
        }
        let mut all: Vec<(String, Boundary)> = boundaries(m);
        all.extend(
            m.gamma_s_family
                .iter()
                .filter(|b| b.pooled.iter().any(|p| super::map::asymmetric(p)))
                .map(|b| (format!("Gamma_s {}", b.of), b.boundary)),
        );
        if let Some(b) = m.gamma_f_msd {
            all.push(("Gamma_f (msd, beside)".into(), b));
        }
        for (name, b) in all {
            bounds.push(vec![
                v.name.to_string(),
                name,
                format!("{:?}", b.edge).to_lowercase(),
                opt(b.estimate),
                opt(b.lo),
                opt(b.hi),
                opt(b.last_yes),
                opt(b.first_no),
                b.monotone.to_string(),
            ]);
        }
    }
    write_csv_atomic(
        &dir.join("points.csv"),
        &[
            "variant",
            "family",
            "gamma",
            "runs",
            "stopped",
            "intact_votes",
            "fluid_votes",
            "fluid_msd_votes",
            "drift_votes",
            "intact",
            "fluid",
            "drift_significant",
            "median_intact_fraction",
            "median_changed_fraction",
            "median_msd_rel_rmin2",
            "median_abs_vx_m_per_s",
            "detectable_vx_m_per_s",
            "median_vx_var_m2_per_s2",
            "median_flight_fraction",
            "median_sliding_fraction",
            "median_lid_fraction",
            "median_lid_force_over_weight",
        ],
        &points,
    )?;
    write_csv_atomic(
        &dir.join("boundaries.csv"),
        &[
            "variant", "boundary", "edge", "estimate", "lo", "hi", "last_yes", "first_no",
            "monotone",
        ],
        &bounds,
    )?;
    let mut rest = Vec::new();
    for r in s.restitution {
        for c in &r.cells {
            rest.push(vec![
                r.variant.clone(),
                opt(r.target),
                num(r.gamma_n),
                num(c.0),
                num(c.1),
                num(c.2),
                num(c.3),
            ]);
        }
    }
    write_csv_atomic(
        &dir.join("restitution.csv"),
        &[
            "variant",
            "target_e",
            "gamma_n",
            "radius_m",
            "speed_m_per_s",
            "e_paper_dt",
            "e_converged",
        ],
        &rest,
    )?;
    let mut nulls = Vec::new();
    for (reading, ls) in s.null {
        for l in ls {
            nulls.push(vec![
                reading.clone(),
                l.layout.clone(),
                l.gammas.len().to_string(),
                l.runs_per_point.to_string(),
                l.realizations.to_string(),
                l.observed.sign_changes.to_string(),
                l.observed.significant_sign_changes.to_string(),
                num(l.observed.max_abs),
                num(l.resampled.sign_changes.mean),
                num(l.null.sign_changes.mean),
                num(l.null.multiple_inversions),
                num(l.null.significant_sign_changes.mean),
                num(l.null.multiple_significant_inversions),
                num(l.null.max_abs.q50),
                num(l.null.max_abs.q95),
                num(l.p_sign_changes),
                num(l.p_significant_sign_changes),
                num(l.p_max_abs),
            ]);
        }
    }
    write_csv_atomic(
        &dir.join("null_model.csv"),
        &[
            "reading",
            "layout",
            "zoom_points",
            "stored_runs_per_point",
            "realizations",
            "observed_sign_changes",
            "observed_significant_sign_changes",
            "observed_max_abs_vx",
            "resampled_mean_sign_changes",
            "null_mean_sign_changes",
            "null_p_at_least_2",
            "null_mean_significant_sign_changes",
            "null_p_at_least_2_significant",
            "null_median_max_abs_vx",
            "null_q95_max_abs_vx",
            "p_sign_changes",
            "p_significant_sign_changes",
            "p_max_abs",
        ],
        &nulls,
    )?;
    Ok(())
}

/// The figures: the paper's phase diagram, every variant's, the boundary shifts. Returns the
/// file names with captions.
fn write_figures(dir: &Path, s: &Screen) -> Result<Vec<(String, String)>, StudyError> {
    let mut out = Vec::new();
    let Some((_, paper)) = s.maps.iter().find(|(v, _)| v.name == "paper") else {
        return Ok(out);
    };
    save_png(
        &phase_figure(paper, "Regime map of the paper's table", true),
        &dir.join("phase_diagram.png"),
        super::figures::PHASE_FIGURE_SIZE.0,
        super::figures::PHASE_FIGURE_SIZE.1,
    )?;
    out.push(("phase_diagram.png".into(), "The paper's table: the model's regimes against Gamma (bands: 1 random packings fluid, 2 random packings drift, then per reading the ordered layouts intact; top: the paper's nominal values 0.8-1.05, ~3, > 10). Large dot: clear yes; medium: majority yes the seeds do not make clear; small grey: no; bar: the boundary's interval, black dot: its estimate; red: a run stopped on the overlap guard.".into()));
    let panels: Vec<_> = s
        .maps
        .iter()
        .map(|(v, m)| phase_figure(m, v.name, false))
        .collect();
    let cols = 4;
    let rows = panels.len().div_ceil(cols);
    save_panels_png(
        &panels,
        cols,
        &dir.join("phase_diagrams_all.png"),
        2400,
        420 * rows as u32,
    )?;
    out.push((
        "phase_diagrams_all.png".into(),
        "Every variant's map, in the order of the list (the same bands, numbered from the bottom, and marks as the paper's map; no legend)."
            .into(),
    ));
    let others: Vec<(Variant, &VariantMap)> = s
        .maps
        .iter()
        .filter(|(v, _)| v.name != "paper")
        .map(|(v, m)| (*v, m))
        .collect();
    let shift = shift_figure(&others, paper);
    if !shift.is_empty() {
        let rows = shift.len().div_ceil(3);
        save_panels_png(
            &shift,
            3,
            &dir.join("boundary_shift.png"),
            1800,
            450 * rows as u32,
        )?;
        out.push(("boundary_shift.png".into(), "Every boundary against the factor of each group of variants (the paper's value included); bars: intervals; a boundary beyond the grid is drawn just outside the grid's end.".into()));
    }
    Ok(out)
}

/// The README's text.
pub fn readme(s: &Screen, figures: &[(String, String)], discussion: Option<&str>) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# explore_regimes: the stated model's regime map\n");
    let _ = writeln!(md, "Generated by `{}` ({}). {} runs ({} stopped on the overlap guard), {:.2} CPU hours of run time; {} run in this invocation, {} reused.\n",
        s.command, if s.plan.full { "the full screen" } else { "the quick default: a tiny map, not the committed results" },
        s.rows.len(), s.rows.iter().filter(|r| !r.completed()).count(),
        s.rows.iter().map(|r| r.cpu_seconds).sum::<f64>() / 3600.0, s.ran, s.reused);
    md.push_str("Where, in Gamma, does the model the paper states have the regimes its statements are tied to: ordered layouts keeping their defects, random packings drifting coherently, random packings fluid? And which of the choices the paper leaves open move them? The claims read the paper table's boundaries (report/RULES_V2.md sections 3 and 11): a statement whose nominal Gamma lies above the asymmetric layouts' Gamma_s interval is inconclusive there (\"regime absent in the model at this Gamma\") and its regime version decides, and claim_fluidization's regime runs sit at the map's smallest fluid Gammas. `summary.json` exposes, per variant, the boundaries with their intervals and, per Gamma and family, the regime labels (`intact`, `fluid`, `drift_significant`).\n\n");
    md.push_str("## Does a variant bring a regime to the paper's Gamma?\n\n");
    let _ = writeln!(md, "Rule (issue 28 item 4, `reaching_paper`): a variant moves a boundary to the paper's value when the paper's nominal value lies in the variant's interval and not in the paper table's: Gamma_s of a reading against the paper's Gamma ~ {} (\"moderate vibrations destroy the asymmetric configuration\"), Gamma_f against its \"typically Gamma > {}\". Such a variant would be rerun on the affected claims as a named model variant (never replacing the paper's table).\n", super::figures::PAPER_ORDERED_DESTROYED, super::figures::PAPER_FLUID);
    let reach = reaching_paper(s);
    if reach.is_empty() {
        let _ = writeln!(
            md,
            "**None of the {} variants run does**: no claim is rerun under a variant.\n",
            s.maps.len().saturating_sub(1)
        );
    } else {
        md.push_str(&table(
            &["variant", "boundary", "its interval"],
            reach
                .iter()
                .map(|(v, b, t)| vec![format!("`{v}`"), b.clone(), t.clone()]),
        ));
        md.push('\n');
    }
    md.push_str("## Coverage\n\n");
    let ran: Vec<String> = s
        .maps
        .iter()
        .map(|(v, _)| format!("`{}`", v.name))
        .collect();
    if complete(s) {
        let _ = writeln!(
            md,
            "The whole screen: every variant of the list ({}) on the full plan.\n",
            ran.len()
        );
    } else {
        let rest: Vec<String> = variants_not_run(s)
            .iter()
            .map(|n| format!("`{n}`"))
            .collect();
        let _ = writeln!(md, "**Not the whole screen{}.** Variants run ({}): {}. Variants of the list not run ({}): {}.{}\n",
            if s.plan.full { "" } else { " (the quick default)" },
            ran.len(), ran.join(", "), rest.len(), if rest.is_empty() { "none".to_string() } else { rest.join(", ") },
            match rest_command(s) {
                Some(c) if s.plan.full => format!(" They run with `{c}` (every finished run is reused; sharded: `experiments/slurm/explore_regimes.sh` with `PLAN_ARGS`)."),
                _ => String::new(),
            });
    }
    md.push_str("## Plan\n\n");
    let p = &s.plan;
    let _ = writeln!(md, "- random packings (the committed `quasi2d_random` scene, one pour seed per realization): {} seeds at Gamma {:?}; windows {} s transient + {} s measured in {} s blocks;", p.random_seeds, p.random_gammas, p.random_timing.0, p.random_timing.1, p.random_timing.2);
    let _ = writeln!(md, "- ordered layouts {:?} of the readings {:?}: {} velocity seeds at Gamma {:?}; windows {} s + {} s in {} s blocks;", p.layouts, p.readings, p.ordered_seeds, p.ordered_gammas, p.ordered_timing.0, p.ordered_timing.1, p.ordered_timing.2);
    md.push_str("- every run carries the structure probe (ordered), the fluidity probe (lag 1 s), the touch counter (bottom-layer flight, lid contacts; every 10 steps), the sliding count (claim_sliding's F_c definition, every 10 steps), the drift with its 1 s block errors and sigma^2(Vx_cm); a variant that does not change a family (the velocity spread for random packings, the stiffness for ordered ones) is not run for it.\n\n");
    md.push_str(&power_text(s));
    md.push_str("## Rules (fixed in `src/study/regimes/rules.rs` before any run)\n\n");
    let _ = writeln!(md, "- **intact** (a run): the layout held over >= {} of the measured window (structure probe);", rules::INTACT_WINDOW_FRACTION);
    let _ = writeln!(md, "- **fluid** (a run): on average more than {} of the grains changed neighbours within one {} s lag (bonded below {} (R_i + R_j), apart above {} (R_i + R_j), Yamamoto & Onuki 1998); beside it, not deciding: the relative mean square displacement per lag above {} R_min^2;", rules::FLUID_CHANGED_FRACTION, crate::observe::fluidity::FLUIDITY_LAG_SECONDS, crate::observe::fluidity::BOND_FORM, crate::observe::fluidity::BOND_BREAK, rules::FLUID_MSD_RMIN2);
    let _ = writeln!(md, "- **drift significant** (a run): |<Vx_cm>| > {} se max(1, r), r the blocking ratio (blocks merged {} at a time), and a displacement over the window of at least {} R_min (the magnitude floor: about what a video tracking resolves);", rules::DRIFT_K, rules::BLOCKING_K, rules::DRIFT_FLOOR_RMIN);
    md.push_str("- a point (a family at one Gamma) says **yes** by majority (more than half of its completed runs); a vote is **clear** when its Wilson interval at one standard error excludes 1/2 (3 seeds: unanimous; 5 seeds: 4 of 5);\n");
    md.push_str("- a **boundary** is the upper edge of a regime: bracketed by the last majority-yes grid point and the next one, estimated by their geometric mean, its interval running from the last clear-yes point at or below the bracket to the first clear-no point above it (`open`: beyond the grid); `re-entrant` flags a regime that comes back above a gap. **Gamma_s**: upper edge of *intact*, per reading over its asymmetric layouts BL and BR pooled (the paper's Gamma ~ 3 is where \"moderate vibrations destroy the asymmetric configuration of defects\"), and for the defect-free FC alone (BL and BR alone in `boundaries.csv`); **Gamma_d**: of *drift significant* (random packings); **Gamma_f**: of *not fluid* (random packings);\n");
    md.push_str("- a run stopped by the engine's overlap guard has no result and votes nowhere; the first grid point with such a run is the family's **validity** boundary (the guard is never loosened).\n\n");
    md.push_str("## The variants (fixed before any run of the screen)\n\n");
    md.push_str(&table(
        &["variant", "change", "families", "why"],
        s.maps.iter().map(|(v, _)| {
            vec![
                format!("`{}`", v.name),
                escape_cell(&change_text(v)),
                format!("{:?}", v.families).to_lowercase(),
                escape_cell(v.justification),
            ]
        }),
    ));
    md.push_str("\n### Restitution of each grain-grain gamma_n (the impact ladder)\n\n");
    md.push_str("Head-on impact of two grains, the table's normal law with gamma_n replaced, e = v_out / v_in; the rule picks gamma_n by bisection on e at R = 2 mm, 0.1 m/s and the runs' dt (1.35e-5 s), rounded to 3 digits. The restitution depends on speed and size (1 - e grows like v^(1/5) and R^2 at fixed gamma_n):\n\n");
    let mut header = vec!["variant".to_string(), "gamma_n /(s m)".to_string()];
    if let Some(r) = s.restitution.first() {
        for c in &r.cells {
            header.push(format!("R {} mm, {} m/s", c.0 * 1e3, c.1));
        }
    }
    let hdr: Vec<&str> = header.iter().map(String::as_str).collect();
    md.push_str(&table(
        &hdr,
        s.restitution.iter().map(|r| {
            let mut row = vec![format!("`{}`", r.variant), format!("{:e}", r.gamma_n)];
            row.extend(r.cells.iter().map(|c| format!("{:.4} ({:.4})", c.2, c.3)));
            row
        }),
    ));
    md.push_str("\nEach cell: e at the runs' dt (converged at dt / 100 in brackets).\n");
    if !s.plate_restitution.is_empty() {
        md.push_str("\nGrain-plate restitution (R = 2 mm on the static plate at 0.1 m/s, the runs' dt) under the plate-damping variants: ");
        let t: Vec<String> = s
            .plate_restitution
            .iter()
            .map(|(f, e)| format!("x{f}: e = {e:.4}"))
            .collect();
        md.push_str(&t.join(", "));
        md.push_str(".\n");
    }
    md.push_str("\n## Boundaries per variant\n\nEstimate [interval]; `<` / `>`: beyond the grid's end. Validity: the lowest Gamma at which a run stopped on the overlap guard, per family.\n\n");
    let names: Vec<String> = s
        .maps
        .first()
        .map(|(_, m)| boundaries(m).into_iter().map(|b| b.0).collect())
        .unwrap_or_default();
    let mut hdr: Vec<&str> = vec!["variant"];
    hdr.extend(names.iter().map(String::as_str));
    hdr.push("validity");
    hdr.push("runs");
    hdr.push("CPU h");
    md.push_str(&table(
        &hdr,
        s.maps.iter().map(|(v, m)| {
            let bs = boundaries(m);
            let mut row = vec![format!("`{}`", v.name)];
            for n in &names {
                let random = !n.starts_with("Gamma_s");
                row.push(match bs.iter().find(|b| b.0 == *n) {
                    Some(b) => boundary_text(&b.1),
                    None if !v.changes(random) && v.name != "paper" => {
                        "unchanged (not run)".to_string()
                    }
                    None => "not run".to_string(),
                });
            }
            let stops: Vec<String> = m
                .validity
                .iter()
                .filter_map(|(f, val)| val.first_stop.map(|g| format!("{f} at {}", g3(Some(g)))))
                .collect();
            row.push(if stops.is_empty() {
                "no stop".into()
            } else {
                stops.join("; ")
            });
            let (runs, cpu) = cpu_of(s.rows, v.name);
            row.push(runs.to_string());
            row.push(format!("{:.2}", cpu / 3600.0));
            row
        }),
    ));
    md.push_str("\nThe per-layout Gamma_s, Gamma_f by the mean square displacement, and every point's votes and medians (intact fraction, neighbour changes, MSD, |<Vx_cm>|, the smallest detectable drift, flight, sliding, lid contacts) are in `boundaries.csv` and `points.csv`; every run in `runs.csv`.\n\n");
    md.push_str("## Figures\n\n");
    for (f, c) in figures {
        let _ = writeln!(md, "![{}]({f})\n\n*{c}*\n", escape_cell(c));
    }
    md.push_str(SCHEMA_TEXT);
    md.push_str("## Cost\n\n");
    let rates: Vec<String> = s
        .cost
        .rates
        .iter()
        .map(|(k, r)| format!("{k} {r:.3}"))
        .collect();
    let _ = writeln!(md, "CPU seconds per simulated second, measured on this sweep's runs (build and settle included): {}.\n", if rates.is_empty() { "none finished".to_string() } else { rates.join(", ") });
    let cost_table = |c: &[super::screen::Cost]| {
        table(
            &["variant", "distinct runs", "simulated s", "CPU h"],
            c.iter().map(|c| {
                vec![
                    format!("`{}`", c.variant),
                    c.runs.to_string(),
                    format!("{:.0}", c.simulated_seconds),
                    format!("{:.2}", c.cpu_seconds / 3600.0),
                ]
            }),
        )
    };
    md.push_str("This sweep, measured (a run two variants share is counted with the first):\n\n");
    md.push_str(&cost_table(&s.cost.measured));
    let total: f64 = s.cost.measured.iter().map(|c| c.cpu_seconds).sum();
    let _ = writeln!(md, "\nIn all {:.2} CPU hours.\n", total / 3600.0);
    if !s.cost.full_estimate.is_empty() {
        md.push_str("The full screen (`--full`), estimated from these rates:\n\n");
        md.push_str(&cost_table(&s.cost.full_estimate));
        let total: f64 = s.cost.full_estimate.iter().map(|c| c.cpu_seconds).sum();
        let _ = writeln!(
            md,
            "\nIn all about {:.1} CPU hours: {:.1} h wall on 2 idle cores.\n",
            total / 3600.0,
            total / 7200.0
        );
    }
    md.push_str("## Whole-window null model of the ordered claims (Fig. 2c-d)\n\n");
    let _ = writeln!(md, "From the committed whole-window runs of `claim_symmetry` (shared with `claim_mirror`), for every layout with no intact point in the zoom {} <= Gamma <= {}: curves of {} realizations per zoom point. *Observed*: seeds 1-5 as stored; *resampled*: 5 of the stored seeds per point, {} times; *null*: 5 runs per point drawn from the layout's zoom runs with random signs (the same per-run noise, no Gamma dependence, no preferred direction). A point is significant beyond {} standard errors. p: the null's probability of at least the observed value.\n",
        super::null::ZOOM.0, super::null::ZOOM.1, super::null::NULL_REALIZATIONS, super::null::NULL_REPLICATES, super::null::NULL_SIGNIFICANCE_K);
    let mut rows = Vec::new();
    for (reading, ls) in s.null {
        for l in ls {
            rows.push(vec![
                reading.clone(),
                l.layout.clone(),
                format!(
                    "{} ({:.2})",
                    l.observed.sign_changes, l.resampled.sign_changes.mean
                ),
                format!(
                    "{:.2} ({:.3})",
                    l.null.sign_changes.mean, l.null.multiple_inversions
                ),
                format!(
                    "{} / {:.2}",
                    l.observed.significant_sign_changes, l.null.significant_sign_changes.mean
                ),
                format!(
                    "{:.1} / {:.1}",
                    l.observed.max_abs * 1e6,
                    l.null.max_abs.q95 * 1e6
                ),
                format!("{:.3}", l.p_sign_changes),
                format!("{:.3}", l.p_max_abs),
            ]);
        }
    }
    md.push_str(&table(
        &[
            "reading",
            "layout",
            "sign changes observed (resampled mean)",
            "null mean (P >= 2)",
            "significant sign changes observed / null mean",
            "max abs <V> um/s observed / null q95",
            "p sign changes",
            "p max",
        ],
        rows,
    ));
    md.push('\n');
    if let Some(d) = discussion {
        md.push_str(d);
        if !d.ends_with('\n') {
            md.push('\n');
        }
    }
    md
}

/// Write everything into `dir`; returns the README's path.
pub fn write(dir: &Path, s: &Screen) -> Result<PathBuf, StudyError> {
    std::fs::create_dir_all(dir).map_err(|e| StudyError::io("create", dir, e))?;
    write_json_atomic(&dir.join("summary.json"), &summary(s))?;
    write_csvs(dir, s)?;
    let figures = write_figures(dir, s)?;
    let discussion = std::fs::read_to_string(dir.join(crate::verdict::DISCUSSION_FILE)).ok();
    let p = dir.join("README.md");
    write_atomic(&p, readme(s, &figures, discussion.as_deref()).as_bytes())?;
    Ok(p)
}
