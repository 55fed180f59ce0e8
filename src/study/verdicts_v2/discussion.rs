//! Discussions checked against the numbers they discuss (issue 29 item 7). A claim's
//! hand-written `discussion.md` carries on its first line the stamp
//! `<!-- discusses: <digest> -->`, the [`verdict_digest`] of the summary it was written for.
//! `make_report` recomputes the digest of every claim's summary; a discussion without a stamp,
//! or whose stamp differs, is *stale*: its claim's README says so in its generated v2 section
//! and report/README.md lists it. `make_report --stamp CLAIM` writes the current digest into a
//! discussion after a person has checked it against the tables.

use crate::study::error::StudyError;
use crate::util::fs::write_atomic;
use crate::verdict::DISCUSSION_FILE;
use serde_json::{json, Value};
use std::path::Path;

/// The stamp's opening.
pub const STAMP_OPEN: &str = "<!-- discusses: ";
/// The stamp's close.
pub const STAMP_CLOSE: &str = " -->";

/// The digest of what a discussion discusses: the first 16 hex digits of the blake3 hash of
/// the summary's verdicts and their numbers (the v1 overall verdict; every v1 check's name,
/// verdict and value; every v2 check's name, word and value; the v2 headlines), in a fixed
/// JSON layout. Wall times, paths and prose are left out, so re-running the same plan does not
/// change it, and any changed verdict or number does.
pub fn verdict_digest(summary: &Value) -> String {
    let m = &summary["metrics"];
    let v1: Vec<Value> = m["checks"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|c| json!([c["name"], c["verdict"], c["value"]]))
        .collect();
    let v2: Vec<Value> = m["v2"]["checks"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|c| {
            let word = c["outcome"]["verdict"]
                .as_str()
                .or_else(|| c["outcome"]["result"].as_str());
            json!([c["name"], word, c["value"]])
        })
        .collect();
    let doc = json!({
        "verdict": summary["verdict"],
        "v1": v1,
        "v2": v2,
        "headline_paper": m["v2"]["headline_paper"]["word"],
        "headline_extensions": m["v2"]["headline_extensions"]["word"],
    });
    let h = blake3::hash(doc.to_string().as_bytes());
    h.to_hex()[..16].to_string()
}

/// The stamp of a discussion's text (its first line), if any.
pub fn stamp_of(text: &str) -> Option<&str> {
    let first = text.lines().next()?.trim();
    first.strip_prefix(STAMP_OPEN)?.strip_suffix(STAMP_CLOSE)
}

/// A discussion's state against its summary.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DiscussionState {
    /// No `discussion.md`.
    Absent,
    /// Stamped with the summary's current digest.
    Current,
    /// No stamp, or another digest (`stamp`, `now`).
    Stale {
        /// The discussion's stamp (`None`: unstamped).
        stamp: Option<String>,
        /// The summary's digest now.
        now: String,
    },
}

/// The state of `claim_dir`'s discussion against `summary`.
pub fn state(claim_dir: &Path, summary: &Value) -> DiscussionState {
    let Ok(text) = std::fs::read_to_string(claim_dir.join(DISCUSSION_FILE)) else {
        return DiscussionState::Absent;
    };
    let now = verdict_digest(summary);
    match stamp_of(&text) {
        Some(s) if s == now => DiscussionState::Current,
        s => DiscussionState::Stale {
            stamp: s.map(str::to_string),
            now,
        },
    }
}

impl DiscussionState {
    /// The warning a stale discussion's README carries (empty otherwise).
    pub fn warning(&self) -> String {
        match self {
            DiscussionState::Stale { stamp, now } => format!(
                "**Stale discussion.** The hand-written discussion at the end of this page was \
                 written for other numbers than this summary's ({}; the summary's verdict digest \
                 is now `{now}`): read its words against the tables above, which are current. \
                 After checking it, `make_report --stamp <claim>` marks it current.\n",
                match stamp {
                    Some(s) => format!("its stamp `{s}`"),
                    None => "it has no stamp".into(),
                }
            ),
            _ => String::new(),
        }
    }
}

/// Write the current digest of `dir/<claim>/summary.json` as the first line of its discussion
/// (replacing an earlier stamp). Errors name the file.
pub fn stamp(dir: &Path, claim: &str) -> Result<String, StudyError> {
    let d = dir.join(claim);
    let sp = d.join("summary.json");
    let text = std::fs::read_to_string(&sp)
        .map_err(|e| StudyError::Claim(format!("{}: cannot read ({e})", sp.display())))?;
    let summary: Value = serde_json::from_str(&text)
        .map_err(|e| StudyError::Claim(format!("{}: not JSON ({e})", sp.display())))?;
    let dp = d.join(DISCUSSION_FILE);
    let disc = std::fs::read_to_string(&dp)
        .map_err(|e| StudyError::Claim(format!("{}: cannot read ({e})", dp.display())))?;
    let body = match stamp_of(&disc) {
        Some(_) => disc
            .split_once('\n')
            .map_or("", |(_, rest)| rest)
            .to_string(),
        None => disc,
    };
    let digest = verdict_digest(&summary);
    write_atomic(
        &dp,
        format!("{STAMP_OPEN}{digest}{STAMP_CLOSE}\n{body}").as_bytes(),
    )?;
    Ok(digest)
}
