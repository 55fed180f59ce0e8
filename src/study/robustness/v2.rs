//! claim_robustness, version 2 (report/RULES_V2.md section 7): every key check re-decided under
//! each variant with the check's own **version 2** rule, on the grid where the claim's check
//! decides, with the claim's seeds. The base is the claim's committed v2 verdict (its own runs
//! on that grid, so it is not run again here); each variant's runs are committed as one sealed
//! records file per kind, `report/claim_robustness/v2/<random|ordered>/<variant>.jsonl`
//! ([`records_path`]), so that the
//! verdicts recompute from the repository alone and a variant can be run in a session of its
//! own (`claim_robustness --full --v2 <variant>`).
//!
//! The grids, fixed by the rule before any run (RULES_V2 7):
//! * random packings: claim_fluidization's full grid within the check's range (the fluidized
//!   drift Gamma > [`fluid::FLUID_GAMMA_MIN`], the variance Gamma <= [`fluid::DRIFT_GAMMA_MAX`],
//!   the coherence Gamma <= [`fluid::COHERENT_GAMMA_MAX`]), its 10 seeds, its 40 s window;
//! * ordered layouts: the (layout, Gamma) cells of the check's range at which the claim's
//!   committed runs (default reading) have an intact point (`metrics.intact_points` of
//!   `report/claim_mirror/summary.json`), with the claim's seeds there ([`SeedPolicy::FullZoom`]).

use super::*;
use crate::study::claims::fluid;
use crate::study::claims::harness::{self, Plan, SweepConfig};
use crate::study::claims::ordered::{self, SeedPolicy};
use crate::study::claims::run::{record, RunRecord};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// The subdirectory of claim_robustness's report directory with one records file per variant.
pub const V2_DIR: &str = "v2";

/// One row of version 2: a key check, the cells it decides on and its variants (no base).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct V2Row {
    pub check: KeyCheck,
    /// `(family, Gamma)`: `random` or a layout key.
    pub cells: Vec<(String, f64)>,
    /// The variants of the v1 row, without [`Variant::Base`].
    pub variants: Vec<Variant>,
}

/// The records file of `variant`'s runs of `kind` under claim_robustness's report directory
/// `dir`: `v2/<random|ordered>/<variant>.jsonl` (one file per kind, so that a variant's random
/// runs are committed when they are done, whatever its ordered runs).
pub fn records_path(dir: &Path, kind: Kind, variant: Variant) -> PathBuf {
    dir.join(V2_DIR)
        .join(kind.name())
        .join(format!("{}.jsonl", variant.name()))
}

/// The Gammas of claim_fluidization's full grid in the range of random check `check` (empty
/// for an ordered check).
pub fn random_gammas(check: KeyCheck) -> Vec<f64> {
    fluid::sizes()
        .full_gammas
        .into_iter()
        .filter(|&g| match check {
            KeyCheck::Fluidized => g > fluid::FLUID_GAMMA_MIN,
            KeyCheck::Variance => g <= fluid::DRIFT_GAMMA_MAX,
            KeyCheck::Coherent => g <= fluid::COHERENT_GAMMA_MAX,
            _ => false,
        })
        .collect()
}

/// The (layout, Gamma) cells of ordered check `check` at which `intact_points` (a claim's
/// `metrics.intact_points`) has a point: the z-mirror's pairs at every Gamma, the asymmetric
/// drift's four layouts at Gamma <= [`ordered::LOW_GAMMA_MAX`].
pub fn ordered_cells(check: KeyCheck, intact_points: &Value) -> Vec<(String, f64)> {
    let in_range = |label: &str, g: f64| match check {
        KeyCheck::ZMirror => ordered::Z_MIRROR_PAIRS
            .iter()
            .any(|(a, b)| *a == label || *b == label),
        KeyCheck::AsymmetricDrift => {
            ordered::ASYMMETRIC.contains(&label) && g <= ordered::LOW_GAMMA_MAX + 1e-9
        }
        _ => false,
    };
    let mut cells: Vec<(String, f64)> = intact_points
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|p| Some((p["label"].as_str()?.to_string(), p["gamma"].as_f64()?)))
                .filter(|(l, g)| in_range(l, *g))
                .collect()
        })
        .unwrap_or_default();
    cells.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
    cells.dedup();
    cells
}

/// The rows of version 2 for the configured reading `base`: the key checks and variants of
/// [`full_rows`], each on its v2 grid (`mirror_intact`: the committed claim_mirror's
/// `metrics.intact_points`).
pub fn v2_rows(base: Candidate, mirror_intact: &Value) -> Vec<V2Row> {
    full_rows(base)
        .into_iter()
        .map(|r| {
            let cells = match r.check.kind() {
                Kind::Random => random_gammas(r.check)
                    .into_iter()
                    .map(|g| (fluid::LABEL.to_string(), g))
                    .collect(),
                Kind::Ordered => ordered_cells(r.check, mirror_intact),
            };
            V2Row {
                check: r.check,
                cells,
                variants: r
                    .variants
                    .into_iter()
                    .filter(|v| *v != Variant::Base)
                    .collect(),
            }
        })
        .collect()
}

/// The committed claim_mirror's `metrics.intact_points` under `root` (an error naming the file
/// when it is absent or not a summary: the ordered grid is read from it).
pub fn mirror_intact(root: &Path) -> Result<Value, StudyError> {
    let p = root
        .join(crate::study::claims::MIRROR.binary)
        .join("summary.json");
    let text = std::fs::read_to_string(&p).map_err(|e| StudyError::io("read", &p, e))?;
    let v: Value = serde_json::from_str(&text)
        .map_err(|e| StudyError::Claim(format!("{}: not a summary (JSON: {e})", p.display())))?;
    Ok(v["metrics"]["intact_points"].clone())
}

/// The variants of `rows`, in table order, each once.
pub fn all_variants(rows: &[V2Row]) -> Vec<Variant> {
    let mut out: Vec<Variant> = Vec::new();
    for r in rows {
        for v in &r.variants {
            if !out.contains(v) {
                out.push(*v);
            }
        }
    }
    out
}

/// The distinct members `variant` runs over `rows`: `[random, ordered]`, each in cell order.
pub fn variant_members(
    cfg: &SweepConfig,
    base: Candidate,
    rows: &[V2Row],
    variant: Variant,
) -> Result<[Vec<DemRun>; 2], StudyError> {
    let mut scene_of = scene_source(cfg, base)?;
    let mut out: [Vec<DemRun>; 2] = [Vec::new(), Vec::new()];
    let mut seen = std::collections::HashSet::new();
    for r in rows.iter().filter(|r| r.variants.contains(&variant)) {
        let kind = r.check.kind();
        let plan = kind_plan(cfg, kind)?;
        let mut families: Vec<&str> = r.cells.iter().map(|c| c.0.as_str()).collect();
        families.dedup();
        for f in families {
            let gammas: Vec<f64> = r.cells.iter().filter(|c| c.0 == f).map(|c| c.1).collect();
            let (scene, t) = variant
                .apply(&scene_of(variant, f)?, plan.timing)
                .map_err(StudyError::Claim)?;
            let seeds = if variant == Variant::Inserted {
                inserted_seeds(&scene, &plan.seeds).map_err(StudyError::Claim)?
            } else {
                plan.seeds.clone()
            };
            let p = Plan {
                gammas,
                seeds,
                timing: t,
            };
            let fam = [(f.to_string(), scene)];
            let ms = match kind {
                Kind::Random => harness::members(&fam, &p, fluid::probes)?,
                Kind::Ordered => ordered::members(&fam, &p, SeedPolicy::FullZoom)?,
            };
            let k = (kind == Kind::Ordered) as usize;
            for m in ms {
                if seen.insert(m.key().to_string()) {
                    out[k].push(m);
                }
            }
        }
    }
    Ok(out)
}

/// A robustness record of a run: the claim's record ([`RunRecord::of`]) made [`compact`].
pub fn robustness_record(m: &DemRun, r: &RunResult) -> RunRecord {
    compact(RunRecord::of(m, r))
}

/// A record without what no key check's v2 rule reads (RULES_V2 section 8): the block
/// velocities of the whole window and of the intact part (the rules read their means and
/// block errors), the plate's bottom profile, and the per-grain displacement statistics, of
/// which the coherence is kept as `derived.coherence`. `tests/robustness_v2.rs` decides the
/// claims' own compacted records and gets their committed verdicts.
pub fn compact(mut rec: RunRecord) -> RunRecord {
    rec.plate = None;
    rec.vx_blocks.clear();
    if let Some(s) = rec.structure.as_mut() {
        s.intact_blocks.clear();
    }
    if let Some(g) = rec.grain_stats.take() {
        rec.derived = Some(serde_json::json!({"coherence": g.coherence}));
    }
    rec
}

/// Run (or resume, or merge) the v2 cells of the variants called `names` (every variant of
/// the rows when empty), write each finished variant's records file and re-decide claim_robustness's v2
/// block. Returns how many records files were written (0 after a `--shard` slice).
pub fn run_v2(cfg: &SweepConfig, base: Candidate, names: &[String]) -> Result<usize, StudyError> {
    if !cfg.full {
        return Err(StudyError::invalid(
            "--v2",
            "needs --full (its grids are the claims' full grids, RULES_V2 section 7)",
        ));
    }
    if base.name() != crate::study::claims::layouts::DEFAULT_READING {
        return Err(StudyError::invalid(
            "--v2 with --reading",
            format!(
                "version 2's bases are the default reading's ({}); other readings are variants",
                crate::study::claims::layouts::DEFAULT_READING
            ),
        ));
    }
    let root = cfg.report_root();
    let rows = v2_rows(base, &mirror_intact(&root)?);
    let known = all_variants(&rows);
    let chosen: Vec<Variant> = if names.is_empty() {
        known.clone()
    } else {
        names
            .iter()
            .map(|n| parse_variant(&known, n))
            .collect::<Result<_, _>>()?
    };
    let dir = cfg.report_dir(CLAIM);
    let mut written = 0;
    for v in chosen {
        let members = variant_members(cfg, base, &rows, v)?;
        for (k, kind) in [Kind::Random, Kind::Ordered].into_iter().enumerate() {
            if members[k].is_empty() {
                continue;
            }
            let sub = kind.name();
            eprintln!(
                "{CLAIM} v2: variant {}: {} runs of the {sub} packings",
                v.name(),
                members[k].len()
            );
            let harness::Outcome::Complete {
                results,
                ran,
                reused,
            } = harness::run(&members[k], cfg, sub)?
            else {
                println!(
                    "{CLAIM} v2: shard of variant {} ({sub}) done; run with --merge once every shard has finished",
                    v.name()
                );
                continue;
            };
            let records: Vec<RunRecord> = members[k]
                .iter()
                .zip(&results)
                .map(|(m, r)| robustness_record(m, r))
                .collect();
            let path = records_path(&dir, kind, v);
            if let Some(parent) = path.parent() {
                std::fs::create_dir_all(parent).map_err(|e| StudyError::io("create", parent, e))?;
            }
            record::write(&path, CLAIM, &records)?;
            println!(
                "{CLAIM} v2: variant {} ({sub}): {} runs ({ran} run now, {reused} reused) -> {}",
                v.name(),
                records.len(),
                path.display()
            );
            written += 1;
        }
    }
    if written > 0 {
        if let Some(done) = crate::study::verdicts_v2::after_run(&root, CLAIM)? {
            for r in &done.v2.robustness {
                println!(
                    "{CLAIM} v2: {} {} (base {}){}",
                    r.check,
                    r.robustness,
                    r.base,
                    r.reason
                        .as_deref()
                        .map_or(String::new(), |x| format!(": {x}"))
                );
            }
        }
    }
    Ok(written)
}

/// The variant called `name` among `rows`' variants (an error listing them otherwise).
pub fn parse_variant(rows_variants: &[Variant], name: &str) -> Result<Variant, StudyError> {
    rows_variants
        .iter()
        .find(|v| v.name() == name)
        .copied()
        .ok_or_else(|| {
            StudyError::invalid(
                format!("--v2 {name}"),
                format!(
                    "not a variant of version 2 (known: {})",
                    rows_variants
                        .iter()
                        .map(|v| v.name())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )
        })
}
