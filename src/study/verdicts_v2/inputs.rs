//! What a claim's v2 rules read from the repository: its committed `summary.json` and
//! `runs.csv` (RULES_V2 section 10, item 2).

use super::regime_map::RegimeMap;
use crate::study::claims::fluid::REGIME_RUNS_CSV;
use crate::study::claims::run::{RunRecord, RunResult};
use crate::study::error::StudyError;
use crate::study::sweep::Stored;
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
    /// The committed per-run records (`runs_v2.jsonl`, RULES_V2 section 8) when they are the
    /// runs of the committed `runs.csv` (every row has its record); `None` when absent or
    /// when they are records of other runs (a stale file).
    pub records: Option<Vec<RunRecord>>,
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
        let records = crate::study::claims::run::record::read_claim(dir, claim)?
            .filter(|r| records_are_the_runs(r, &runs));
        Ok(Some(Inputs {
            claim: claim.into(),
            summary,
            runs,
            dir: dir.join(claim),
            regime: RegimeMap::read(dir)?,
            regime_runs: read_csv(&dir.join(claim).join(REGIME_RUNS_CSV))?,
            records,
        }))
    }

    /// Outside the committed report (the quick default, `--report DIR`, `make_report --dir`),
    /// inputs under `root` without a regime map of their own read the committed one: the map is
    /// a property of the model, not of a run's grid.
    pub fn with_committed_regime(&mut self, root: &Path) -> Result<(), StudyError> {
        let committed = Path::new(crate::study::claims::harness::REPORT_ROOT);
        if self.regime.is_none() && root != committed {
            self.regime = RegimeMap::read(committed)?;
        }
        Ok(())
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

    /// The committed per-run records under `<claim dir>/runs/<sub>/` (the sealed run files a
    /// sweep stores) that are the runs of the committed CSV `csv` (columns `family`, `gamma`,
    /// `seed`, `measured_s`): the runs the committed summary decided on, in the CSV's order.
    /// `None` when the directory or the CSV is absent or a CSV row has no record (the records
    /// are then not committed, and a rule that needs them stays pending). A record that is
    /// damaged or is not a run result is an error naming the file.
    pub fn stored_runs(&self, sub: &str, csv: &str) -> Result<Option<Vec<RunResult>>, StudyError> {
        let dir = self.dir.join("runs").join(sub);
        let rows = read_csv(&self.dir.join(csv))?;
        let Ok(entries) = std::fs::read_dir(&dir) else {
            return Ok(None);
        };
        if rows.is_empty() {
            return Ok(None);
        }
        let mut paths: Vec<std::path::PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "json"))
            .collect();
        paths.sort();
        let mut all = Vec::with_capacity(paths.len());
        for p in &paths {
            let key = p.file_stem().and_then(|s| s.to_str()).unwrap_or_default();
            match crate::study::sweep::load_stored::<RunResult>(p, key) {
                Stored::Valid(r) => all.push(r),
                Stored::Absent => {}
                Stored::Unusable(why) => {
                    return Err(StudyError::Claim(format!("{}: {why}", p.display())))
                }
            }
        }
        let num = |row: &BTreeMap<String, String>, col: &str| -> Result<f64, StudyError> {
            row.get(col)
                .and_then(|v| v.parse::<f64>().ok())
                .ok_or_else(|| {
                    StudyError::Claim(format!(
                        "{}: column `{col}` missing or not a number ({:?})",
                        self.dir.join(csv).display(),
                        row.get(col)
                    ))
                })
        };
        let mut out = Vec::with_capacity(rows.len());
        for row in &rows {
            let (gamma, seed, measured) = (
                num(row, "gamma")?,
                num(row, "seed")?,
                num(row, "measured_s")?,
            );
            let family = row.get("family").map(String::as_str).unwrap_or_default();
            let hit = all.iter().find(|r| {
                r.label == family
                    && r.gamma == gamma
                    && r.seed as f64 == seed
                    && (r.measured - measured).abs() <= 1e-9 * measured.abs().max(1.0)
            });
            match hit {
                Some(r) => out.push(r.clone()),
                None => return Ok(None),
            }
        }
        Ok(Some(out))
    }
}

/// Whether `records` hold a record of every row of `runs` (columns `family`, `gamma`,
/// `seed`, `measured_s`, and `vx_mean_m_per_s` when the CSV has it; the same label, Gamma,
/// seed, measured window and drift): the records are then the runs the committed summary
/// decided on. False without rows.
pub fn records_are_the_runs(records: &[RunRecord], runs: &[BTreeMap<String, String>]) -> bool {
    !runs.is_empty()
        && runs.iter().all(|row| {
            let vx = row
                .get("vx_mean_m_per_s")
                .and_then(|v| v.parse::<f64>().ok());
            records.iter().any(|r| {
                row_is_record(row, r)
                    // the same numbers, not only the same member (a stale file of another
                    // engine has other drifts); the CSV's decimal text is exact to 1e-12
                    && vx.is_none_or(|v| (r.vx_mean - v).abs() <= 1e-12 * v.abs().max(1e-300))
            })
        })
}

/// Whether `r` is the run of one of the rows of `runs` (label, Gamma, seed and measured window).
pub fn record_in_runs(r: &RunRecord, runs: &[BTreeMap<String, String>]) -> bool {
    runs.iter().any(|row| row_is_record(row, r))
}

/// Whether the CSV row `row` (columns `family`, `gamma`, `seed`, `measured_s`) names the run of
/// `r`: the same label, Gamma, seed and measured window.
fn row_is_record(row: &BTreeMap<String, String>, r: &RunRecord) -> bool {
    let cell = |c: &str| row.get(c).and_then(|v| v.parse::<f64>().ok());
    row.get("family").map(String::as_str) == Some(r.label.as_str())
        && cell("gamma") == Some(r.gamma)
        && cell("seed") == Some(r.seed as f64)
        && cell("measured_s").is_some_and(|t| (r.measured - t).abs() <= 1e-9 * t.abs().max(1.0))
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
