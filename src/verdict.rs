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
/// The line of a generated README after which its [`DISCUSSION_FILE`] is copied (so that
/// `make_report` can refresh the copy when the discussion is revised).
pub const DISCUSSION_MARK: &str = "<!-- discussion.md follows: hand-written -->";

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
            md.push_str(DISCUSSION_MARK);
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

// ---------------------------------------------------------------- rules version 2

/// The rules version of the v2 verdicts (issue 29; the rules are in `report/RULES_V2.md`).
pub const RULES_VERSION: u32 = 2;

/// What kind of check a v2 check is (report/RULES_V2.md section 1): only `evidence` (a test
/// that can fail on the model's runs) enters a claim's headline; a `consistency` check (a
/// relation that holds by construction, a conservation law, the geometry or an exact symmetry:
/// what the issue calls an identity) is shown apart and never counted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CheckKind {
    /// A test that can fail: decided `reproduced` / `not_reproduced` / `inconclusive`.
    Evidence,
    /// A relation that holds by construction: `holds` / `fails` / `untested`.
    Consistency,
}

/// The words of a consistency check: `holds`, `fails` (a bug), `untested` (no unit qualified).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Consistency {
    /// The relation holds on the runs.
    Holds,
    /// The relation fails: would mean a bug.
    Fails,
    /// No unit qualified.
    Untested,
}

impl Consistency {
    /// The serialized word.
    pub fn as_str(self) -> &'static str {
        match self {
            Consistency::Holds => "holds",
            Consistency::Fails => "fails",
            Consistency::Untested => "untested",
        }
    }
}

impl fmt::Display for Consistency {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The words of a robustness check (claim_robustness, RULES_V2 section 7), never a
/// [`Verdict`]: `robust` (every variant keeps the base verdict), `not_robust` (some variant
/// reaches the opposite decided verdict), `undecided` (the base is inconclusive, or some
/// variant no longer decides, or a variant's runs are not stored).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Robustness {
    /// Every variant keeps the base verdict.
    Robust,
    /// Some variant reaches the opposite decided verdict.
    NotRobust,
    /// The base is inconclusive or some variant does not decide.
    Undecided,
}

impl Robustness {
    /// The serialized word.
    pub fn as_str(self) -> &'static str {
        match self {
            Robustness::Robust => "robust",
            Robustness::NotRobust => "not_robust",
            Robustness::Undecided => "undecided",
        }
    }

    /// The robustness rule (v1's rule, `study::claims::robustness::decide`, in its own words):
    /// `base` the claim's verdict, `variants` the same check's verdicts under each variant
    /// (`None`: the variant's runs are not available). The base inconclusive: `undecided`;
    /// else some variant reaching the opposite decided verdict: `not_robust`; else some variant
    /// inconclusive or missing: `undecided`; else (every variant keeps it) `robust`.
    pub fn decide(base: Verdict, variants: &[Option<Verdict>]) -> Robustness {
        if base == Verdict::Inconclusive {
            return Robustness::Undecided;
        }
        let flipped = variants
            .iter()
            .any(|v| matches!(v, Some(x) if *x != Verdict::Inconclusive && *x != base));
        if flipped {
            Robustness::NotRobust
        } else if variants.iter().all(|v| *v == Some(base)) {
            Robustness::Robust
        } else {
            Robustness::Undecided
        }
    }
}

impl fmt::Display for Robustness {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The reason a nominal check gives when the paper's regime is absent from the model at the
/// paper's Gamma (V2_SPEC 6); its `paper (regime)` version then counts for the paper headline.
pub const REGIME_ABSENT_REASON: &str =
    "regime absent in the model at this Gamma (see explore_regimes)";

/// The setting a check is decided in (RULES_V2 section 3).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "tag", rename_all = "snake_case")]
pub enum Setting {
    /// The Gamma, layout and geometry the paper names for the statement.
    Paper,
    /// The paper names none; the value our pre-registered rule `rule` chose (counts as paper).
    PaperByRule {
        /// The rule's name, e.g. `COHERENT_GAMMA_MAX = 1`.
        rule: String,
    },
    /// The regime-based version of the nominal check `nominal`: counts as paper only when the
    /// nominal check is inconclusive with [`REGIME_ABSENT_REASON`].
    PaperRegime {
        /// The name of the nominal check it stands beside.
        nominal: String,
    },
    /// Another Gamma, packing, reading, geometry or candidate than the paper's.
    Extension,
}

impl Setting {
    /// The tag shown in the report: `paper`, `paper (not stated; ours by rule R)`,
    /// `paper (regime)`, `extension`.
    pub fn label(&self) -> String {
        match self {
            Setting::Paper => "paper".into(),
            Setting::PaperByRule { rule } => format!("paper (not stated; ours by rule {rule})"),
            Setting::PaperRegime { .. } => "paper (regime)".into(),
            Setting::Extension => "extension".into(),
        }
    }

    /// A shorthand for [`Setting::PaperByRule`].
    pub fn by_rule(rule: &str) -> Setting {
        Setting::PaperByRule { rule: rule.into() }
    }

    /// A shorthand for [`Setting::PaperRegime`].
    pub fn regime(nominal: &str) -> Setting {
        Setting::PaperRegime {
            nominal: nominal.into(),
        }
    }
}

/// The outcome of a v2 check: a [`Verdict`] for evidence, a [`Consistency`] word for a
/// consistency check. The type keeps the two apart: a consistency check has no verdict to
/// count.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Outcome {
    /// An evidence check's verdict.
    Evidence {
        /// The verdict.
        verdict: Verdict,
    },
    /// A consistency check's result.
    Consistency {
        /// The result.
        result: Consistency,
    },
}

impl Outcome {
    /// The kind of check.
    pub fn kind(&self) -> CheckKind {
        match self {
            Outcome::Evidence { .. } => CheckKind::Evidence,
            Outcome::Consistency { .. } => CheckKind::Consistency,
        }
    }

    /// The verdict of an evidence check, `None` for a consistency check.
    pub fn verdict(&self) -> Option<Verdict> {
        match self {
            Outcome::Evidence { verdict } => Some(*verdict),
            Outcome::Consistency { .. } => None,
        }
    }

    /// The word shown (`reproduced`, ..., `holds`, ...).
    pub fn word(&self) -> &'static str {
        match self {
            Outcome::Evidence { verdict } => verdict.as_str(),
            Outcome::Consistency { result } => result.as_str(),
        }
    }
}

/// A check's version 1 verdict and value, kept beside its version 2 one, with the reason of
/// the change.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct V1Entry {
    /// The version 1 verdict (as committed).
    pub verdict: Verdict,
    /// The version 1 value (`None` when it was not a number).
    pub value: Option<f64>,
    /// Why the rule changed (RULES_V2 section 4).
    pub change: String,
}

/// One check under the version 2 rules.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CheckV2 {
    /// Identifier (v1's name when the statement is the same).
    pub name: String,
    /// The paper's statement.
    pub statement: String,
    /// The v2 rule.
    pub criterion: String,
    /// Verdict (evidence) or result (consistency), with the kind.
    #[serde(flatten)]
    pub outcome: Outcome,
    /// The setting tag.
    pub setting: Setting,
    /// The paper's words naming the setting (or "ours by rule ...").
    pub setting_words: String,
    /// The headline number (`None`: not a number, e.g. nothing qualified).
    pub value: Option<f64>,
    /// The margins against the bars (value - bar, z of the deciding quantity, ...): a JSON
    /// object; `null` when undecided.
    pub margin: serde_json::Value,
    /// Why it is inconclusive / untested ("structure broken", "too few: 3 units", ...).
    pub reason: Option<String>,
    /// The structure state of the runs used (ordered layouts), else `None`.
    pub structure: Option<String>,
    /// What the v2 verdict was computed from (the per-run records, the committed runs.csv,
    /// ...).
    pub source: String,
    /// The version 1 verdict beside (`None`: a new check).
    pub v1: Option<V1Entry>,
    /// Supporting numbers.
    pub details: serde_json::Value,
}

impl CheckV2 {
    /// The verdict of an evidence check (`None` for consistency).
    pub fn verdict(&self) -> Option<Verdict> {
        self.outcome.verdict()
    }
}

/// A headline word: a [`Verdict`] or `mixed` (a headline word only, never a check's).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HeadlineWord {
    /// Every counted check is reproduced.
    Reproduced,
    /// Every decided check is not_reproduced, and at least one is decided.
    NotReproduced,
    /// No check is decided (or there is none).
    Inconclusive,
    /// Otherwise.
    Mixed,
}

impl HeadlineWord {
    /// The serialized word.
    pub fn as_str(self) -> &'static str {
        match self {
            HeadlineWord::Reproduced => "reproduced",
            HeadlineWord::NotReproduced => "not_reproduced",
            HeadlineWord::Inconclusive => "inconclusive",
            HeadlineWord::Mixed => "mixed",
        }
    }
}

/// A claim's headline over a set of evidence checks, with its tally.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Headline {
    /// The word.
    pub word: HeadlineWord,
    /// Counted checks reproduced.
    pub reproduced: usize,
    /// Counted checks not reproduced.
    pub not_reproduced: usize,
    /// Counted checks inconclusive.
    pub inconclusive: usize,
    /// The names of the counted checks.
    pub checks: Vec<String>,
    /// A note (e.g. "no evidence check at the paper's setting").
    pub note: Option<String>,
}

impl Headline {
    /// The headline rule (V2_SPEC 1) on verdicts: `reproduced` if every one is reproduced
    /// (at least one); `not_reproduced` if every decided one is not_reproduced and at least
    /// one is decided; `inconclusive` if none is decided; otherwise `mixed`.
    pub fn of(named: &[(String, Verdict)]) -> Headline {
        let count = |v: Verdict| named.iter().filter(|(_, x)| *x == v).count();
        let (r, n, i) = (
            count(Verdict::Reproduced),
            count(Verdict::NotReproduced),
            count(Verdict::Inconclusive),
        );
        let word = if r + n == 0 {
            HeadlineWord::Inconclusive
        } else if n == 0 && i == 0 {
            HeadlineWord::Reproduced
        } else if r == 0 {
            HeadlineWord::NotReproduced
        } else {
            HeadlineWord::Mixed
        };
        Headline {
            word,
            reproduced: r,
            not_reproduced: n,
            inconclusive: i,
            checks: named.iter().map(|(s, _)| s.clone()).collect(),
            note: named
                .is_empty()
                .then(|| "no evidence check in this setting".to_string()),
        }
    }

    /// The headline as shown: the word, and for `mixed` its tally
    /// (`mixed: 2 reproduced, 1 not_reproduced, 3 inconclusive`; zero counts left out).
    pub fn display(&self) -> String {
        if self.word != HeadlineWord::Mixed {
            return self.word.as_str().to_string();
        }
        let mut parts = Vec::new();
        for (k, w) in [
            (self.reproduced, "reproduced"),
            (self.not_reproduced, "not_reproduced"),
            (self.inconclusive, "inconclusive"),
        ] {
            if k > 0 {
                parts.push(format!("{k} {w}"));
            }
        }
        format!("mixed: {}", parts.join(", "))
    }
}

/// Whether a check counts for the paper headline (RULES_V2 sections 1 and 3): an evidence check
/// tagged `paper` or `paper (not stated; ours by rule ...)`, or a `paper (regime)` check whose
/// nominal check is inconclusive with [`REGIME_ABSENT_REASON`]. A nominal check replaced so by
/// its regime version is not counted itself.
pub fn counts_for_paper(c: &CheckV2, all: &[CheckV2]) -> bool {
    if c.outcome.kind() != CheckKind::Evidence {
        return false;
    }
    match &c.setting {
        Setting::Paper | Setting::PaperByRule { .. } => !replaced_by_regime(c, all),
        Setting::PaperRegime { nominal } => {
            all.iter().any(|n| &n.name == nominal && regime_absent(n))
        }
        Setting::Extension => false,
    }
}

fn regime_absent(nominal: &CheckV2) -> bool {
    nominal.verdict() == Some(Verdict::Inconclusive)
        && nominal.reason.as_deref() == Some(REGIME_ABSENT_REASON)
}

fn replaced_by_regime(c: &CheckV2, all: &[CheckV2]) -> bool {
    regime_absent(c)
        && all
            .iter()
            .any(|r| matches!(&r.setting, Setting::PaperRegime { nominal } if nominal == &c.name))
}

/// The two headlines of a claim: `(paper, extensions)`. Paper: the checks that
/// [`counts_for_paper`]; extensions: the other evidence checks (extension-tagged, and
/// `paper (regime)` versions that do not count as paper). Consistency checks enter neither.
pub fn headlines(checks: &[CheckV2]) -> (Headline, Headline) {
    let mut paper = Vec::new();
    let mut ext = Vec::new();
    for c in checks {
        let Some(v) = c.verdict() else { continue };
        if counts_for_paper(c, checks) {
            paper.push((c.name.clone(), v));
        } else if matches!(c.setting, Setting::Extension | Setting::PaperRegime { .. }) {
            ext.push((c.name.clone(), v));
        }
    }
    let mut p = Headline::of(&paper);
    if paper.is_empty() {
        p.note = Some("no evidence check at the paper's setting".into());
    }
    (p, Headline::of(&ext))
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
        assert!(
            md.ends_with(&format!("|\n\nbody\n\n{DISCUSSION_MARK}\n## Discussion\n")),
            "{md}"
        );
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
