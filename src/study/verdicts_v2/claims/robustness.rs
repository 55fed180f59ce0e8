//! claim_robustness: not a paper claim; each check's robustness over the variants, its base the
//! claim's committed v2 verdict, each variant decided by the check's own v2 rule on the
//! variant's committed runs (`report/claim_robustness/v2/<random|ordered>/<variant>.jsonl`,
//! RULES_V2 section 7).

use super::super::inputs::Inputs;
use super::super::{ClaimV2, RobustnessRow, VariantCell};
use super::{compute, items};
use crate::study::claims::harness;
use crate::study::claims::run::{self, record, RunRecord, RunResult};
use crate::study::error::StudyError;
use crate::study::robustness::v2::{self as rv2, V2Row};
use crate::study::robustness::{Kind, Variant, CLAIM};
use crate::verdict::{CheckV2, Robustness, Verdict};
use serde_json::json;
use std::collections::BTreeMap;

pub(super) fn robustness(inp: &Inputs, earlier: &[ClaimV2]) -> Result<ClaimV2, StudyError> {
    let base_reading = crate::study::claims::layouts::reading(None).map_err(StudyError::Claim)?;
    // the ordered cells come from the committed claim_mirror next to this claim
    let root = inp.dir.parent().unwrap_or(&inp.dir);
    let (rows, grid_note) = match rv2::mirror_intact(root) {
        Ok(mi) => (rv2::v2_rows(base_reading, &mi), None),
        Err(e) => (
            rv2::v2_rows(base_reading, &serde_json::Value::Null),
            Some(format!("the ordered cells are unknown ({e})")),
        ),
    };
    // each variant's committed records, read once
    let mut recs: BTreeMap<(&str, String), Option<Vec<RunRecord>>> = BTreeMap::new();
    for v in rv2::all_variants(&rows) {
        for kind in [Kind::Random, Kind::Ordered] {
            let path = rv2::records_path(&inp.dir, kind, v);
            recs.insert((kind.name(), v.name()), record::read(&path, CLAIM)?);
        }
    }
    let mut out = Vec::new();
    for c in items(&inp.summary["metrics"]["checks"]) {
        let full = c["name"].as_str().unwrap_or("");
        let Some((claim, check)) = full.split_once('/') else {
            continue;
        };
        let v1 = match c["verdict"].as_str() {
            Some("reproduced") => Some(Robustness::Robust),
            Some("not_reproduced") => Some(Robustness::NotRobust),
            Some("inconclusive") => Some(Robustness::Undecided),
            _ => None,
        };
        let base = earlier
            .iter()
            .find(|e| e.claim == claim)
            .and_then(|e| e.checks.iter().find(|k| k.name == check))
            .and_then(|k| k.verdict());
        let row = rows
            .iter()
            .find(|r| r.check.claim() == claim && r.check.name() == check);
        let (Some(base), Some(row)) = (base, row) else {
            out.push(RobustnessRow {
                check: full.into(),
                base: base.unwrap_or(Verdict::Inconclusive),
                variants: Vec::new(),
                robustness: Robustness::Undecided,
                v1,
                reason: Some(if base.is_none() {
                    "the claim's v2 verdict is not computed".into()
                } else {
                    "no version 2 row for this check".into()
                }),
            });
            continue;
        };
        let mut variants = Vec::new();
        let mut pending = Vec::new();
        for &v in &row.variants {
            let key = (row.check.kind().name(), v.name());
            let check = match recs.get(&key).and_then(|r| r.as_ref()) {
                Some(all) => cell_check(row, v, all, inp)?,
                None => None,
            };
            if check.as_ref().and_then(|k| k.verdict()).is_none() {
                pending.push(v.name());
            }
            variants.push(VariantCell {
                variant: v.name(),
                verdict: check.as_ref().and_then(|k| k.verdict()),
                value: check.as_ref().and_then(|k| k.value),
                reason: check.as_ref().and_then(|k| k.reason.clone()),
                margin: check.map_or(serde_json::Value::Null, |k| k.margin),
            });
        }
        let r = Robustness::decide(
            base,
            &variants.iter().map(|v| v.verdict).collect::<Vec<_>>(),
        );
        let flipped: Vec<&str> = variants
            .iter()
            .filter(|c| matches!(c.verdict, Some(x) if x != Verdict::Inconclusive && x != base))
            .map(|c| c.variant.as_str())
            .collect();
        let undecided: Vec<&str> = variants
            .iter()
            .filter(|c| c.verdict == Some(Verdict::Inconclusive))
            .map(|c| c.variant.as_str())
            .collect();
        let mut why = Vec::new();
        if base == Verdict::Inconclusive {
            why.push("the base (the claim's committed v2 verdict) is inconclusive".to_string());
        }
        if !flipped.is_empty() {
            why.push(format!("flipped by {}", flipped.join(", ")));
        }
        if !undecided.is_empty() {
            why.push(format!("no longer decided under {}", undecided.join(", ")));
        }
        if !pending.is_empty() {
            why.push(format!(
                "runs not committed for {} (`cargo run --release --bin claim_robustness -- --full --v2 {}`)",
                pending.join(", "),
                pending.join(",")
            ));
        }
        if let Some(n) = &grid_note {
            if row.check.kind() == Kind::Ordered {
                why.push(n.clone());
            }
        }
        out.push(RobustnessRow {
            check: full.into(),
            base,
            variants,
            robustness: r,
            v1,
            reason: (!why.is_empty()).then(|| why.join("; ")),
        });
    }
    let mut v = ClaimV2::new(
        &inp.claim,
        inp.v1_verdict(),
        Vec::new(),
        vec![
            "claim_robustness is not a paper claim: its words are robust / not_robust / undecided, its base is the claim's committed v2 verdict (RULES_V2 section 7 and section 10 item 4).".into(),
            "Each variant is decided by the check's own version 2 rule on the variant's committed runs (report/claim_robustness/v2/<random|ordered>/<variant>.jsonl) over the cells where the claim's check decides, with the claim's seeds (RULES_V2 section 7); the v1 table below is v1's grid.".into(),
        ],
    );
    v.headline_paper.note = Some("robustness, not a paper claim".into());
    v.robustness = out;
    Ok(v)
}

/// The v2 verdict of `row`'s check on the runs of `variant` among `all` (that variant's
/// committed records) in the row's cells, decided by the check's claim's own v2 rules
/// ([`compute`]) on inputs made of those runs alone; `None` when a cell has no run (the
/// records are not the row's grid). `inp`: claim_robustness's inputs (the regime map).
pub fn decide_cell(
    row: &V2Row,
    variant: Variant,
    all: &[RunRecord],
    inp: &Inputs,
) -> Result<Option<Verdict>, StudyError> {
    Ok(cell_check(row, variant, all, inp)?.and_then(|k| k.verdict()))
}

/// [`decide_cell`]'s whole v2 check (verdict, value, margin, reason).
fn cell_check(
    row: &V2Row,
    variant: Variant,
    all: &[RunRecord],
    inp: &Inputs,
) -> Result<Option<CheckV2>, StudyError> {
    let mut cell_runs: Vec<RunRecord> = Vec::new();
    for (label, g) in &row.cells {
        let at: Vec<&RunRecord> = all
            .iter()
            .filter(|r| r.label == *label && r.gamma == *g)
            .collect();
        if at.is_empty() {
            return Ok(None);
        }
        cell_runs.extend(at.into_iter().cloned());
    }
    let sub = cell_inputs(row, variant, cell_runs, inp);
    let v2 = compute(&sub, &[])?;
    Ok(v2.checks.into_iter().find(|k| k.name == row.check.name()))
}

/// The inputs of the check's claim made of `recs` alone, as the claim's committed files would
/// give them: claim_fluidization's `runs.csv` rows, or the ordered sweep's points, intact
/// points and records; the regime map is the committed one.
fn cell_inputs(row: &V2Row, variant: Variant, recs: Vec<RunRecord>, inp: &Inputs) -> Inputs {
    let claim = row.check.claim().to_string();
    match row.check.kind() {
        Kind::Random => Inputs {
            claim,
            summary: json!({"metrics": {}}),
            runs: recs.iter().map(fluid_row).collect(),
            dir: inp.dir.clone(),
            regime: inp.regime.clone(),
            regime_runs: Vec::new(),
            records: None,
        },
        Kind::Ordered => {
            let results: Vec<RunResult> = recs.iter().map(RunRecord::to_result).collect();
            let mut gammas: Vec<f64> = results.iter().map(|r| r.gamma).collect();
            gammas.sort_by(f64::total_cmp);
            gammas.dedup();
            let reading = crate::study::claims::layouts::reading(None)
                .map(|b| variant.candidate(b).name())
                .unwrap_or_default();
            Inputs {
                claim,
                summary: json!({"metrics": {
                    "reading": reading,
                    "gammas": gammas,
                    "points": run::points(&results),
                    "intact_points": run::intact_points(&results),
                    "measured_seconds": results.first().map(|r| r.measured),
                }}),
                runs: Vec::new(),
                dir: inp.dir.clone(),
                regime: inp.regime.clone(),
                regime_runs: Vec::new(),
                records: Some(recs),
            }
        }
    }
}

/// A record as a row of claim_fluidization's `runs.csv` ([`harness::runs_csv_row`] of the run
/// it rebuilds), the coherence from `derived.coherence` where a compacted record keeps it.
fn fluid_row(r: &RunRecord) -> BTreeMap<String, String> {
    let mut row: BTreeMap<String, String> = harness::RUNS_CSV_COLUMNS
        .iter()
        .map(|c| c.to_string())
        .zip(harness::runs_csv_row(&r.to_result()))
        .collect();
    if let Some(c) = r.derived.as_ref().and_then(|d| d["coherence"].as_f64()) {
        row.insert("coherence_over_rmin".into(), c.to_string());
    }
    row
}
