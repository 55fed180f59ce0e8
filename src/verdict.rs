//! The verdict types shared by every `claim_*` binary, the DEM claims and the ratchet alike
//! (bottom layer: they know only `util`).
//!
//! A claim binary runs its sweep, decides one [`Check`] per statement with a criterion that is
//! written in code *before* the run, combines them into an overall [`Verdict`], prints a table
//! ([`print_verdict_table`]) and writes `report/<claim>/summary.json` and a generated
//! `README.md` ([`ClaimReport::write`]) plus CSV data. All files are written atomically
//! ([`crate::util::fs::write_atomic`]): a temporary file in the same directory is written,
//! fsynced and renamed over the target, so a crash never leaves a half-written report.

use crate::util::fs::{write_json_atomic, FsError};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::{Path, PathBuf};

/// Outcome of a claim check. Serialized as `reproduced` / `not_reproduced` / `inconclusive`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// The criterion was met.
    Reproduced,
    /// The criterion was clearly violated.
    NotReproduced,
    /// The data do not decide (e.g. between the two thresholds, or too noisy).
    Inconclusive,
}

impl Verdict {
    /// The serialized name (`reproduced`, `not_reproduced`, `inconclusive`).
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Reproduced => "reproduced",
            Verdict::NotReproduced => "not_reproduced",
            Verdict::Inconclusive => "inconclusive",
        }
    }

    /// Combine several verdicts into one: `not_reproduced` if any is, else `inconclusive` if
    /// any is, else `reproduced`. An empty list is `inconclusive` (nothing was tested).
    pub fn combine<I: IntoIterator<Item = Verdict>>(verdicts: I) -> Verdict {
        let mut any = false;
        let mut inconclusive = false;
        for v in verdicts {
            any = true;
            match v {
                Verdict::NotReproduced => return Verdict::NotReproduced,
                Verdict::Inconclusive => inconclusive = true,
                Verdict::Reproduced => {}
            }
        }
        if !any || inconclusive {
            Verdict::Inconclusive
        } else {
            Verdict::Reproduced
        }
    }

    /// Three-way decision on a scalar where *smaller is better*:
    /// `value <= pass` → reproduced, `value > fail` → not reproduced, otherwise (or `NaN`)
    /// inconclusive. Requires `pass <= fail`.
    pub fn from_upper_bound(value: f64, pass: f64, fail: f64) -> Verdict {
        debug_assert!(pass <= fail);
        if value.is_nan() {
            Verdict::Inconclusive
        } else if value <= pass {
            Verdict::Reproduced
        } else if value > fail {
            Verdict::NotReproduced
        } else {
            Verdict::Inconclusive
        }
    }

    /// Three-way decision on a scalar where *larger is better*:
    /// `value >= pass` → reproduced, `value < fail` → not reproduced, otherwise (or `NaN`)
    /// inconclusive. Requires `fail <= pass`.
    pub fn from_lower_bound(value: f64, pass: f64, fail: f64) -> Verdict {
        debug_assert!(fail <= pass);
        if value.is_nan() {
            Verdict::Inconclusive
        } else if value >= pass {
            Verdict::Reproduced
        } else if value < fail {
            Verdict::NotReproduced
        } else {
            Verdict::Inconclusive
        }
    }
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One statement of a claim, its criterion, the verdict and the number(s) behind it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Check {
    /// Short identifier, e.g. `eps_zero_no_drift`.
    pub name: String,
    /// The paper's statement being tested.
    pub statement: String,
    /// The decision rule, fixed before the run.
    pub criterion: String,
    /// The outcome.
    pub verdict: Verdict,
    /// The headline number the verdict rests on.
    pub value: f64,
    /// Free-form supporting numbers.
    pub details: serde_json::Value,
}

/// The `report/<claim>/summary.json` document.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Claim identifier, also the directory name under `report/`.
    pub claim: String,
    /// The paper's statement (overall).
    pub statement: String,
    /// The overall decision rule (how checks are combined, thresholds).
    pub criterion: String,
    /// Overall verdict.
    pub verdict: Verdict,
    /// Numbers behind the verdict; by convention `metrics.checks` holds the [`Check`] list and
    /// `metrics.assumptions` the assumptions made.
    pub metrics: serde_json::Value,
    /// Number of independent simulation runs performed.
    pub runs: usize,
    /// Seeds used (base seeds; per-run streams are derived as documented by the claim).
    pub seeds: Vec<u64>,
    /// Hashes (blake3, hex) of the scene/parameter files or canonical parameter strings.
    pub scene_hashes: Vec<String>,
    /// Crate version that produced the summary.
    pub version: String,
    /// Wall-clock time of the whole experiment in seconds.
    pub wall_seconds: f64,
}

impl Summary {
    /// Path `report_root/<claim>/summary.json`.
    pub fn path(&self, report_root: &Path) -> PathBuf {
        report_root.join(&self.claim).join("summary.json")
    }

    /// Write the summary as pretty JSON to `report_root/<claim>/summary.json`, atomically.
    pub fn write(&self, report_root: &Path) -> Result<PathBuf, FsError> {
        let path = self.path(report_root);
        write_json_atomic(&path, self)?;
        Ok(path)
    }
}

/// The crate version string recorded in every summary.
pub fn crate_version() -> String {
    env!("CARGO_PKG_VERSION").to_string()
}

/// Hex blake3 hash of some bytes (scene file contents or a canonical parameter string).
pub fn hash_bytes(bytes: &[u8]) -> String {
    blake3::hash(bytes).to_hex().to_string()
}

/// Render the checks as a fixed-width text table (name, verdict, value, criterion).
pub fn verdict_table(claim: &str, checks: &[Check], overall: Verdict) -> String {
    let wn = checks
        .iter()
        .map(|c| c.name.len())
        .max()
        .unwrap_or(5)
        .max(5);
    let mut s = format!("claim {claim}\n");
    s.push_str(&format!(
        "  {:<wn$}  {:<14}  {:>12}  criterion\n",
        "check", "verdict", "value"
    ));
    for c in checks {
        s.push_str(&format!(
            "  {:<wn$}  {:<14}  {:>12.4e}  {}\n",
            c.name,
            c.verdict.as_str(),
            c.value,
            c.criterion
        ));
    }
    s.push_str(&format!("  {:<wn$}  {}\n", "OVERALL", overall.as_str()));
    s
}

/// Print [`verdict_table`] to stdout.
pub fn print_verdict_table(claim: &str, checks: &[Check], overall: Verdict) {
    print!("{}", verdict_table(claim, checks, overall));
}

/// The Markdown verdict table of a claim's README: one row per check with its name, verdict,
/// value (4 decimals) and criterion (`|` escaped so that it stays one cell).
pub fn verdict_markdown(checks: &[Check]) -> String {
    use crate::util::markdown::{escape_cell, table};
    table(
        &["check", "verdict", "value", "criterion"],
        checks.iter().map(|c| {
            vec![
                format!("`{}`", c.name),
                format!("**{}**", c.verdict),
                format!("{:.4}", c.value),
                escape_cell(&c.criterion),
            ]
        }),
    )
}

/// The hand-written discussion kept beside a claim's generated README.
pub const DISCUSSION_FILE: &str = "discussion.md";

/// What every claim writes when it has decided: `summary.json`, the generated `README.md`
/// (title, command, statement, overall verdict, the verdict table, the claim's own body, then
/// the hand-written [`DISCUSSION_FILE`] of the same directory if there is one) and the verdict
/// table on stdout. Both the DEM claims (through `study::claims::harness::finish`) and
/// `claim_ratchet` end with [`ClaimReport::write`].
#[derive(Debug, Clone)]
pub struct ClaimReport {
    /// Claim identifier: the binary's name and the report directory's.
    pub claim: String,
    /// The README's title (the claim identifier when `None`).
    pub title: Option<String>,
    /// The command that made the results, e.g. `cargo run --release --bin claim_mirror`.
    pub command: String,
    /// The paper's statement (overall).
    pub statement: String,
    /// How the checks combine into the overall verdict.
    pub criterion: String,
    /// One check per statement, decided by criteria fixed before the run.
    pub checks: Vec<Check>,
    /// Numbers behind the verdict: a JSON object, to which `checks` is added as
    /// `metrics.checks`.
    pub metrics: serde_json::Value,
    /// Independent simulation runs behind the checks.
    pub runs: usize,
    /// Base seeds of the runs.
    pub seeds: Vec<u64>,
    /// Hashes of the scenes or canonical parameter strings.
    pub scene_hashes: Vec<String>,
    /// Wall-clock time of the whole experiment, s (recorded as `wall_seconds`).
    pub wall_seconds: f64,
    /// Markdown of the README after the verdict table: figures, tables, assumptions.
    pub body: String,
}

impl ClaimReport {
    /// The overall verdict: [`Verdict::combine`] of the checks.
    pub fn verdict(&self) -> Verdict {
        Verdict::combine(self.checks.iter().map(|c| c.verdict))
    }

    /// The `summary.json` document.
    pub fn summary(&self) -> Summary {
        let mut metrics = match &self.metrics {
            serde_json::Value::Object(_) => self.metrics.clone(),
            serde_json::Value::Null => serde_json::json!({}),
            other => serde_json::json!({ "value": other }),
        };
        metrics["checks"] = serde_json::json!(self.checks);
        Summary {
            claim: self.claim.clone(),
            statement: self.statement.clone(),
            criterion: self.criterion.clone(),
            verdict: self.verdict(),
            metrics,
            runs: self.runs,
            seeds: self.seeds.clone(),
            scene_hashes: self.scene_hashes.clone(),
            version: crate_version(),
            wall_seconds: self.wall_seconds,
        }
    }

    /// The generated README, with `discussion` (the hand-written part) appended.
    pub fn readme(&self, discussion: Option<&str>) -> String {
        let mut md = format!(
            "# {}\n\nGenerated by `{}`; do not edit (the discussion below is `{DISCUSSION_FILE}`).\n\n\
             **Statement** (paper): {}\n\n**Overall verdict: {}** ({})\n\n",
            self.title.as_deref().unwrap_or(&self.claim),
            self.command,
            self.statement,
            self.verdict(),
            self.criterion
        );
        md.push_str(&verdict_markdown(&self.checks));
        md.push('\n');
        md.push_str(&self.body);
        if let Some(d) = discussion {
            md.push('\n');
            md.push_str(d);
        }
        md
    }

    /// Write `dir/summary.json` and `dir/README.md` (keeping `dir/discussion.md`) atomically and
    /// print the verdict table; returns the summary written.
    pub fn write(&self, dir: &Path) -> Result<Summary, FsError> {
        let summary = self.summary();
        write_json_atomic(&dir.join("summary.json"), &summary)?;
        let discussion = std::fs::read_to_string(dir.join(DISCUSSION_FILE)).ok();
        crate::util::fs::write_atomic(
            &dir.join("README.md"),
            self.readme(discussion.as_deref()).as_bytes(),
        )?;
        print_verdict_table(&self.claim, &self.checks, summary.verdict);
        Ok(summary)
    }
}

/// `cargo run --release --bin <claim>`, with ` -- <args>` when the program was given arguments
/// (`args`: the arguments after the program name).
pub fn command_line(bin: &str, args: &[String]) -> String {
    format!(
        "cargo run --release --bin {bin}{}{}",
        if args.is_empty() { "" } else { " -- " },
        args.join(" ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(name: &str, verdict: Verdict, value: f64) -> Check {
        Check {
            name: name.into(),
            statement: "s".into(),
            criterion: "|v| <= 1".into(),
            verdict,
            value,
            details: serde_json::Value::Null,
        }
    }

    #[test]
    fn claim_report_readme_and_summary() {
        let r = ClaimReport {
            claim: "claim_x".into(),
            title: None,
            command: command_line("claim_x", &["--full".into()]),
            statement: "it drifts".into(),
            criterion: "all checks".into(),
            checks: vec![
                check("a", Verdict::Reproduced, 1.0),
                check("b", Verdict::Inconclusive, f64::NAN),
            ],
            metrics: serde_json::json!({"k": 1}),
            runs: 3,
            seeds: vec![1, 2],
            scene_hashes: vec![],
            wall_seconds: 1.5,
            body: "body\n".into(),
        };
        assert_eq!(r.verdict(), Verdict::Inconclusive);
        let md = r.readme(Some("## Discussion\n"));
        assert!(md.starts_with(
            "# claim_x\n\nGenerated by `cargo run --release --bin claim_x -- --full`; do not edit"
        ));
        assert!(md.contains("**Overall verdict: inconclusive** (all checks)"));
        assert!(md.contains("| `a` | **reproduced** | 1.0000 | \\|v\\| <= 1 |\n"));
        assert!(md.contains("| `b` | **inconclusive** | NaN |"));
        assert!(md.ends_with("|\n\nbody\n\n## Discussion\n"), "{md}");
        let s = r.summary();
        assert_eq!(s.metrics["k"], 1);
        assert_eq!(s.metrics["checks"][0]["name"], "a");
        assert_eq!(s.version, crate_version());
    }

    #[test]
    fn verdict_serialization_and_combination() {
        assert_eq!(
            serde_json::to_string(&Verdict::NotReproduced).unwrap(),
            "\"not_reproduced\""
        );
        assert_eq!(
            Verdict::combine([Verdict::Reproduced, Verdict::Inconclusive]),
            Verdict::Inconclusive
        );
        assert_eq!(
            Verdict::combine([Verdict::Inconclusive, Verdict::NotReproduced]),
            Verdict::NotReproduced
        );
        assert_eq!(Verdict::combine([Verdict::Reproduced]), Verdict::Reproduced);
        assert_eq!(Verdict::combine([]), Verdict::Inconclusive);
        assert_eq!(
            Verdict::from_upper_bound(0.1, 0.2, 0.5),
            Verdict::Reproduced
        );
        assert_eq!(
            Verdict::from_upper_bound(0.3, 0.2, 0.5),
            Verdict::Inconclusive
        );
        assert_eq!(
            Verdict::from_upper_bound(0.6, 0.2, 0.5),
            Verdict::NotReproduced
        );
        assert_eq!(
            Verdict::from_lower_bound(f64::NAN, 0.9, 0.5),
            Verdict::Inconclusive
        );
    }
}
