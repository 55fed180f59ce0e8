//! The version 2 decisions of one claim right after its binary ran (issue 29 item 3, issue 30
//! item 3): the claim's `metrics.v2` and README section are written by the binary itself (so
//! re-running a claim no longer drops them until `make_report`), and the binary prints, in
//! plain words, what was decided, why the rest is undecided and where the committed full
//! result and the reproduction summary are.

use super::{compute, store_with, ClaimV2, Inputs, PENDING};
use crate::study::claims::harness::REPORT_ROOT;
use crate::study::claims::run::RunRecord;
use crate::study::error::StudyError;
use crate::verdict::{CheckKind, CheckV2, Outcome, Verdict};
use std::path::{Path, PathBuf};

/// The checks of `claim_symmetry` whose inputs are the ordered sweep's points alone, so that
/// `claim_mirror`, which runs the same sweep, decides them on its own runs too (its main job
/// then shows the drift of the asymmetric layouts, Fig. 2c, beside the mirror checks).
pub const SHARED_SYMMETRY_CHECKS: [&str; 3] = [
    "symmetric_layouts_no_drift",
    "asymmetric_layouts_drift",
    "ordered_drift_vanishes_near_3",
];

/// What a claim's binary decided under the v2 rules.
#[derive(Debug, Clone)]
pub struct AfterRun {
    /// The claim's v2 block (stored in its summary).
    pub v2: ClaimV2,
    /// Checks of another claim decided on the same runs (`(claim, check)`), not stored in this
    /// claim's summary.
    pub shared: Vec<(String, CheckV2)>,
    /// The report root the claim wrote into.
    pub root: PathBuf,
    /// Outside the committed report: of the points (`intact_points` and `points`) made of the
    /// same runs as a point of the committed full result, how many equal it bit for bit
    /// (`(equal, comparable)`); `None` when nothing is comparable.
    pub committed_points: Option<(usize, usize)>,
    /// Outside the committed report: of this run's records whose key is a record of the
    /// committed full result (the same member: layout, Gamma, seed, scene, timing and probes),
    /// how many equal it bit for bit (`(equal, comparable)`, [`same_runs`]); `None` when either
    /// side has no records or nothing is comparable.
    pub committed_runs: Option<(usize, usize)>,
}

/// Decide `claim` under the v2 rules from what its binary just wrote under `root`, store the
/// v2 block in its `summary.json` and README, and return it with the shared checks. `None` when
/// the claim wrote no summary there.
pub fn after_run(root: &Path, claim: &str) -> Result<Option<AfterRun>, StudyError> {
    let Some(mut inputs) = Inputs::read(root, claim)? else {
        return Ok(None);
    };
    inputs.with_committed_regime(root)?;
    let earlier = if claim == "claim_robustness" {
        earlier_claims(root)?
    } else {
        Vec::new()
    };
    let v2 = compute(&inputs, &earlier)?;
    let shared = shared_checks(&inputs)?;
    let committed = if root != Path::new(REPORT_ROOT) {
        Inputs::read(Path::new(REPORT_ROOT), claim)?
    } else {
        None
    };
    let committed_points = committed
        .as_ref()
        .and_then(|c| same_points(&inputs.summary, &c.summary));
    let committed_runs = committed.as_ref().and_then(|c| {
        let (Some(a), Some(b)) = (&inputs.records, &c.records) else {
            return None;
        };
        same_runs(a, b)
    });
    let done = AfterRun {
        v2,
        shared,
        root: root.to_path_buf(),
        committed_points,
        committed_runs,
    };
    store_with(&done, &inputs)?;
    Ok(Some(done))
}

/// Of the points of `a` (`metrics.intact_points` and `metrics.points`) whose layout, Gamma and
/// run count match a point of `b`, how many have the same mean and error to the bit:
/// `(equal, comparable)`, `None` when none is comparable. The runs are deterministic, so a
/// point of the same runs that differs means the runs differ (another engine, scene or plan).
pub fn same_points(a: &serde_json::Value, b: &serde_json::Value) -> Option<(usize, usize)> {
    let (mut same, mut n) = (0, 0);
    for key in ["intact_points", "points"] {
        let (Some(pa), Some(pb)) = (a["metrics"][key].as_array(), b["metrics"][key].as_array())
        else {
            continue;
        };
        for p in pa {
            let twin = pb
                .iter()
                .find(|q| q["label"] == p["label"] && q["gamma"] == p["gamma"] && q["n"] == p["n"]);
            if let Some(q) = twin {
                n += 1;
                if q["mean"] == p["mean"] && q["se"] == p["se"] {
                    same += 1;
                }
            }
        }
    }
    (n > 0).then_some((same, n))
}

/// Of the records `a` whose key is a record of `b` (the same member), how many equal it bit for
/// bit in every number but the run's wall and CPU time: `(equal, comparable)`, `None` when none
/// is comparable. The runs are deterministic, so a member whose record differs ran differently
/// (another engine or platform).
pub fn same_runs(a: &[RunRecord], b: &[RunRecord]) -> Option<(usize, usize)> {
    let timeless = |r: &RunRecord| RunRecord {
        wall_seconds: 0.0,
        cpu_seconds: None,
        ..r.clone()
    };
    let (mut same, mut n) = (0, 0);
    for r in a {
        if let Some(q) = b.iter().find(|q| q.key == r.key) {
            n += 1;
            // bit for bit: compare the JSON texts (NaN-safe, exact for f64)
            let text = |x: &RunRecord| serde_json::to_string(&timeless(x)).unwrap_or_default();
            if text(r) == text(q) {
                same += 1;
            }
        }
    }
    (n > 0).then_some((same, n))
}

/// The checks of another claim that `inputs`' claim decides on its own runs: for
/// `claim_mirror`, [`SHARED_SYMMETRY_CHECKS`] under claim_symmetry's rules; empty otherwise.
pub fn shared_checks(inputs: &Inputs) -> Result<Vec<(String, CheckV2)>, StudyError> {
    let mut shared = Vec::new();
    if inputs.claim == "claim_mirror" {
        let as_symmetry = Inputs {
            claim: "claim_symmetry".into(),
            ..inputs.clone()
        };
        // the statements come from claim_symmetry's own checks (its summary is not read)
        let own = [
            crate::study::claims::ordered::symmetric_no_drift(&[]),
            crate::study::claims::ordered::asymmetric_drift(&[]),
        ];
        for mut c in compute(&as_symmetry, &[])?.checks {
            if SHARED_SYMMETRY_CHECKS.contains(&c.name.as_str()) {
                if c.statement.is_empty() {
                    if let Some(o) = own.iter().find(|o| o.name == c.name) {
                        c.statement = o.statement.clone();
                    }
                }
                shared.push(("claim_symmetry".to_string(), c));
            }
        }
    }
    Ok(shared)
}

/// The v2 blocks of every claim before claim_robustness under `root` (not written).
fn earlier_claims(root: &Path) -> Result<Vec<ClaimV2>, StudyError> {
    let mut out = Vec::new();
    for c in super::CLAIMS_V2 {
        if *c == "claim_robustness" {
            break;
        }
        if let Some(inp) = Inputs::read(root, c)? {
            let v = compute(&inp, &out)?;
            out.push(v);
        }
    }
    Ok(out)
}

/// Why an undecided check is undecided, in a few words: the structure, too few units, inputs
/// not stored, or the rule's own reason.
pub fn why_undecided(c: &CheckV2) -> String {
    let r = c.reason.clone().unwrap_or_default();
    if r.starts_with(PENDING) {
        return format!("its inputs are not stored ({r})");
    }
    if r.contains("structure broken") || r == "no unit" {
        return match &c.structure {
            Some(s) if s.starts_with(r.as_str()) => s.clone(),
            Some(s) => format!("{r}: {s}"),
            None => r,
        };
    }
    if r.is_empty() {
        return "the numbers fall between the rule's two bars".into();
    }
    match &c.structure {
        // too few units: say where the structure did not hold
        Some(s) if r.contains("too few") && s.starts_with("structure broken") => {
            format!("{r}; a unit needs intact points drifting visibly, and {s}")
        }
        _ => r,
    }
}

impl AfterRun {
    /// The plain-words account the binary prints and the README holds: decided checks with
    /// their rule and numbers, undecided ones with the reason, consistency checks apart, and
    /// the links to the committed full result and the reproduction summary.
    pub fn plain_words(&self, readme_dir: Option<&Path>) -> String {
        let link = |target: PathBuf| -> String {
            match readme_dir {
                Some(d) => crate::util::markdown::relative_link(d, &target),
                None => target.display().to_string(),
            }
        };
        let claim = &self.v2.claim;
        let evidence: Vec<(String, &CheckV2)> = self
            .v2
            .checks
            .iter()
            .filter(|c| c.outcome.kind() == CheckKind::Evidence)
            .map(|c| (claim.clone(), c))
            .chain(self.shared.iter().map(|(cl, c)| (cl.clone(), c)))
            .collect();
        let decided: Vec<&(String, &CheckV2)> = evidence
            .iter()
            .filter(|(_, c)| c.outcome.verdict() != Some(Verdict::Inconclusive))
            .collect();
        let undecided: Vec<&(String, &CheckV2)> = evidence
            .iter()
            .filter(|(_, c)| c.outcome.verdict() == Some(Verdict::Inconclusive))
            .collect();
        let mut md = String::from("### In plain words\n\n");
        if !self.v2.robustness.is_empty() {
            md.push_str(&format!(
                "{claim} is not a paper claim: it says whether other claims' verdicts survive the \
                 choices the paper leaves open (robust / not_robust / undecided, table above).\n"
            ));
            return md;
        }
        md.push_str(&format!(
            "Rules version 2 (report/RULES_V2.md), paper statements checked on these runs: {} \
             decided, {} undecided; {claim}'s headline at the paper's setting **{}**.\n\n",
            decided.len(),
            undecided.len(),
            self.v2.headline_paper.display()
        ));
        let name = |cl: &str, c: &CheckV2| {
            if cl == claim {
                format!("`{}`", c.name)
            } else {
                format!("`{}` ({cl}'s rule on the same runs)", c.name)
            }
        };
        if decided.is_empty() {
            md.push_str("- Nothing decided on these runs.\n");
        }
        for (cl, c) in &decided {
            md.push_str(&format!(
                "- Decided: {} is **{}**. Statement: {}. Rule: {}.{}\n",
                name(cl, c),
                c.outcome.word(),
                if c.statement.is_empty() {
                    &c.setting_words
                } else {
                    &c.statement
                },
                c.criterion,
                details_words(c)
            ));
        }
        for (cl, c) in &undecided {
            md.push_str(&format!(
                "- Undecided: {}: {}.\n",
                name(cl, c),
                why_undecided(c)
            ));
        }
        let cons: Vec<&CheckV2> = self
            .v2
            .checks
            .iter()
            .filter(|c| c.outcome.kind() == CheckKind::Consistency)
            .collect();
        for c in cons {
            if let Outcome::Consistency { result } = c.outcome {
                md.push_str(&format!(
                    "- Consistency check (not evidence): `{}` {}.\n",
                    c.name,
                    result.as_str()
                ));
            }
        }
        let full = Path::new(REPORT_ROOT).join(claim).join("README.md");
        let page = Path::new(REPORT_ROOT).join("README.md");
        if let Some((same, n)) = &self.committed_runs {
            md.push_str(&format!(
                "\nAgainst the committed full result: {same} of the {n} runs that are runs of it \
                 (the same member key: layout, Gamma, seed, scene, timing and probes) are equal to \
                 its committed records (runs_v2.jsonl) bit for bit.\n"
            ));
        }
        if let Some((same, n)) = &self.committed_points {
            md.push_str(&format!(
                "\nAgainst the committed full result: {same} of the {n} points made of the same runs \
                 (same layout, Gamma and seeds) are equal to it bit for bit.\n"
            ));
        }
        if self.root != Path::new(REPORT_ROOT) {
            md.push_str(&format!(
                "\nThis is not the committed result: its checks are decided on this run's grid and \
                 seeds only, and the committed full-size result, decided on the paper's whole grid, \
                 can differ. The committed full-size result of {claim}: [{}]({}); every claim at a \
                 glance: the reproduction summary at the top of [{}]({}).\n",
                full.display(),
                link(full.clone()),
                page.display(),
                link(page.clone())
            ));
        } else {
            md.push_str(&format!(
                "\nEvery claim at a glance: the reproduction summary at the top of [{}]({}).\n",
                page.display(),
                link(page.clone())
            ));
        }
        md
    }
}

/// A decided check's per-unit states in words, when its details list them (`layouts` with
/// `state`, or `points` with `state`).
fn details_words(c: &CheckV2) -> String {
    let d = &c.details;
    for key in ["layouts", "points"] {
        let Some(a) = d[key].as_array() else { continue };
        let parts: Vec<String> = a
            .iter()
            .filter_map(|u| {
                let state = u["state"].as_str()?;
                let who = u["layout"].as_str()?;
                Some(match u["gamma"].as_f64() {
                    Some(g) => format!("{who} {g} {state}"),
                    None => format!("{who} {state}"),
                })
            })
            .collect();
        if !parts.is_empty() {
            return format!(" Per unit: {}.", parts.join(", "));
        }
    }
    String::new()
}
