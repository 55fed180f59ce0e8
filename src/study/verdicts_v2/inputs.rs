//! What a claim's v2 rules read from the repository: its committed `summary.json` and
//! `runs.csv` (RULES_V2 section 10, item 2).

use super::regime_map::RegimeMap;
use crate::study::claims::fluid::REGIME_RUNS_CSV;
use crate::study::error::StudyError;
use crate::verdict::{V1Entry, Verdict};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;

/// A claim's committed inputs.
#[derive(Debug, Clone)]
pub struct Inputs {
    /// Claim identifier.
    pub claim: String,
    /// The committed `summary.json`.
    pub summary: Value,
    /// The committed `runs.csv`, one map per row (column -> cell), empty when absent.
    pub runs: Vec<BTreeMap<String, String>>,
    /// The claim's report directory.
    pub dir: std::path::PathBuf,
    /// The committed regime map's paper variant (`None`: not committed).
    pub regime: Option<RegimeMap>,
    /// The committed `regime_runs.csv` (claim_fluidization's runs where the map says the
    /// packing is fluid, RULES_V2 4.1), one map per row; empty when absent.
    pub regime_runs: Vec<BTreeMap<String, String>>,
}

impl Inputs {
    /// Read `dir/<claim>/summary.json` (`None` when absent) and its `runs.csv`.
    pub fn read(dir: &Path, claim: &str) -> Result<Option<Inputs>, StudyError> {
        let p = dir.join(claim).join("summary.json");
        let Ok(text) = std::fs::read_to_string(&p) else {
            return Ok(None);
        };
        let summary: Value = serde_json::from_str(&text).map_err(|e| {
            StudyError::Claim(format!("{}: not a summary (JSON: {e})", p.display()))
        })?;
        let runs = read_csv(&dir.join(claim).join("runs.csv"))?;
        Ok(Some(Inputs {
            claim: claim.into(),
            summary,
            runs,
            dir: dir.join(claim),
            regime: RegimeMap::read(dir)?,
            regime_runs: read_csv(&dir.join(claim).join(REGIME_RUNS_CSV))?,
        }))
    }

    /// The committed v1 overall verdict.
    pub fn v1_verdict(&self) -> Option<Verdict> {
        serde_json::from_value(self.summary["verdict"].clone()).ok()
    }

    /// The committed v1 check `name` (its JSON), if any.
    pub fn v1_check(&self, name: &str) -> Option<&Value> {
        self.summary["metrics"]["checks"]
            .as_array()?
            .iter()
            .find(|c| c["name"] == name)
    }

    /// The v1 entry of check `name` with the reason of the change.
    pub fn v1(&self, name: &str, change: &str) -> Option<V1Entry> {
        let c = self.v1_check(name)?;
        Some(V1Entry {
            verdict: serde_json::from_value(c["verdict"].clone()).ok()?,
            value: c["value"].as_f64(),
            change: change.into(),
        })
    }

    /// The details of v1 check `name` (`Null` if absent).
    pub fn details(&self, name: &str) -> &Value {
        static NULL: Value = Value::Null;
        self.v1_check(name).map_or(&NULL, |c| &c["details"])
    }

    /// `metrics.<key>`.
    pub fn metric(&self, key: &str) -> &Value {
        &self.summary["metrics"][key]
    }
}

/// A committed CSV file as maps (simple comma-separated cells, no quoting: the claims write
/// numbers and labels only). An absent file is empty.
pub fn read_csv(p: &Path) -> Result<Vec<BTreeMap<String, String>>, StudyError> {
    let Ok(text) = std::fs::read_to_string(p) else {
        return Ok(Vec::new());
    };
    let mut lines = text.lines();
    let Some(head) = lines.next() else {
        return Ok(Vec::new());
    };
    let cols: Vec<&str> = head.split(',').collect();
    let mut out = Vec::new();
    for (i, l) in lines.enumerate() {
        if l.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = l.split(',').collect();
        if cells.len() != cols.len() {
            return Err(StudyError::Claim(format!(
                "{} line {}: {} cells, the header has {}",
                p.display(),
                i + 2,
                cells.len(),
                cols.len()
            )));
        }
        out.push(
            cols.iter()
                .zip(cells)
                .map(|(c, v)| (c.to_string(), v.to_string()))
                .collect(),
        );
    }
    Ok(out)
}

/// A cell as a number (`NaN` when empty or not a number).
pub fn num(row: &BTreeMap<String, String>, col: &str) -> f64 {
    row.get(col)
        .and_then(|s| s.parse::<f64>().ok())
        .unwrap_or(f64::NAN)
}

/// A JSON number (`NaN` when null or absent).
pub fn jf(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}
