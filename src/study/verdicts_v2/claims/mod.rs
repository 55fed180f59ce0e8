//! The v2 rules of every claim (RULES_V2 section 4) on the committed inputs ([`Inputs`]).
//!
//! One file per claim family: `fluidization`, `ordered` (claim_symmetry, claim_mirror),
//! `sliding`, `covariation` (claim_contacts, claim_cubic, claim_cylinder), `rotations`,
//! `scaling`, `ratchet` and `robustness`. This file holds the dispatch ([`compute`]), the check
//! `Builder` with its `Spec`, and the helpers the families share, so that a check reads as its
//! data (name, setting, words, criterion, change, source) plus its rule: `count_fraction` (the
//! fraction rule's `(k, n)`), `verdict_of` (reproduced / not / inconclusive from two
//! conditions), `decision` (a reason kept only when inconclusive), `gated` (structure broken,
//! too few runs, else the rule), `with_margin`, `all_hold`, `v1_result`, `items`, `per_run`.

use super::inputs::Inputs;
use super::{ClaimV2, PENDING};
use crate::study::claims::rules::STRUCTURE_BROKEN;
use crate::study::claims::rules::{decide_fraction, Decision, FRACTION_PASS, MIN_POINT_RUNS};
use crate::study::error::StudyError;
use crate::verdict::{CheckV2, Consistency, Outcome, Setting, Verdict, REGIME_ABSENT_REASON};
use serde_json::Value;

mod covariation;
mod fluidization;
mod ordered;
mod ratchet;
mod robustness;
pub use robustness::decide_cell as robustness_cell;
mod rotations;
mod scaling;
mod sliding;

/// The claims with v2 rules, in the order they are computed (claim_robustness last: its base
/// is the other claims' v2 verdicts).
pub const CLAIMS_V2: &[&str] = &[
    "claim_fluidization",
    "claim_symmetry",
    "claim_mirror",
    "claim_sliding",
    "claim_contacts",
    "claim_rotations",
    "claim_cubic",
    "claim_cylinder",
    "claim_scaling",
    "claim_ratchet",
    "claim_robustness",
];

/// Smallest radius of the random quasi-2D packings, m (`quasi2d_random`).
const R_RANDOM: f64 = 1.5e-3;
/// Radius of the ordered packings, the 3D cells and the cylinder's grains, m.
const R_ORDERED: f64 = 2e-3;
/// The ratchet's magnitude floor `v_tol` (1e-3 of its natural drift scale f gamma F*/k = 2),
/// as the claim's criterion states it.
const RATCHET_V_TOL: f64 = 2e-3;
/// The cylinder's radius R_c, m (every geometry).
const R_CYLINDER: f64 = 55.3e-3;

/// The source of the checks decided on the v1 checks' per-run details.
const DETAILS_SOURCE: &str = "committed summary.json (the v1 checks' per-run details)";

/// The identities of version 1 (V2_SPEC 5): in version 2 each is a consistency check, never
/// evidence. `tests/verdicts_v2.rs` checks that none is decided as evidence.
pub const IDENTITIES: &[&str] = &[
    "drift_towards_lower_friction",
    "mirror_swaps_gammas",
    "threshold_no_drift_below",
    "fstar_large_traps",
    "exact_mirror_pairs_reverse",
    "random_walls_no_drift",
];

/// Compute the v2 block of `inp`'s claim (`earlier`: the claims computed before it).
pub fn compute(inp: &Inputs, earlier: &[ClaimV2]) -> Result<ClaimV2, StudyError> {
    let mut b = Builder::new(inp);
    match inp.claim.as_str() {
        "claim_fluidization" => fluidization::fluidization(&mut b),
        "claim_symmetry" => ordered::symmetry(&mut b),
        "claim_mirror" => ordered::mirror(&mut b),
        "claim_sliding" => sliding::sliding_checks(&mut b),
        "claim_contacts" => covariation::contacts_checks(&mut b),
        "claim_rotations" => rotations::rotations(&mut b),
        "claim_cubic" => covariation::cubic(&mut b),
        "claim_cylinder" => covariation::cylinder(&mut b),
        "claim_scaling" => scaling::scaling(&mut b)?,
        "claim_ratchet" => ratchet::ratchet(&mut b),
        "claim_robustness" => return robustness::robustness(inp, earlier),
        other => {
            return Err(StudyError::Claim(format!(
                "{other}: no version 2 rules (known: {})",
                CLAIMS_V2.join(", ")
            )))
        }
    }
    Ok(ClaimV2::new(
        &inp.claim,
        inp.v1_verdict(),
        b.checks,
        b.notes,
    ))
}

struct Builder<'a> {
    inp: &'a Inputs,
    checks: Vec<CheckV2>,
    notes: Vec<String>,
}

/// What a new check carries besides its decision.
struct Spec<'s> {
    name: &'s str,
    statement: &'s str,
    criterion: String,
    setting: Setting,
    words: &'s str,
    source: &'s str,
    v1: Option<&'s str>,
    change: &'s str,
    structure: Option<String>,
}

impl<'a> Builder<'a> {
    fn new(inp: &'a Inputs) -> Self {
        Builder {
            inp,
            checks: Vec::new(),
            notes: Vec::new(),
        }
    }

    fn statement(&self, s: &Spec) -> String {
        if !s.statement.is_empty() {
            return s.statement.to_string();
        }
        s.v1.and_then(|n| self.inp.v1_check(n))
            .and_then(|c| c["statement"].as_str())
            .unwrap_or("")
            .to_string()
    }

    /// Push the check `s` with `outcome` and the rest of `d`.
    fn push(&mut self, s: Spec, outcome: Outcome, d: Decision, details: Value) {
        let statement = self.statement(&s);
        self.checks.push(CheckV2 {
            name: s.name.into(),
            statement,
            criterion: s.criterion,
            outcome,
            setting: s.setting,
            setting_words: s.words.into(),
            value: d.value,
            margin: d.margin,
            reason: d.reason,
            structure: s.structure,
            source: s.source.into(),
            v1: s.v1.and_then(|n| self.inp.v1(n, s.change)),
            details,
        });
    }

    /// An evidence check decided by `d`.
    fn evidence(&mut self, s: Spec, d: Decision, details: Value) {
        let verdict = d.verdict;
        self.push(s, Outcome::Evidence { verdict }, d, details);
    }

    /// An evidence check decided by the fraction rule on `(k, n)` against `bar`.
    fn fraction(&mut self, s: Spec, (k, n): (usize, usize), bar: f64, details: Value) {
        self.evidence(s, decide_fraction(k, n, bar), details);
    }

    /// A consistency check with `result`, its numbers from `d`.
    fn consistency(&mut self, s: Spec, result: Consistency, d: Decision, details: Value) {
        self.push(s, Outcome::Consistency { result }, d, details);
    }

    /// A consistency check whose result is `d`'s verdict read as a consistency
    /// ([`as_consistency`]).
    fn consistency_of(&mut self, s: Spec, d: Decision, details: Value) {
        self.consistency(s, as_consistency(&d), d, details);
    }

    /// A consistency check decided by the fraction rule on `(k, n)` against [`FRACTION_PASS`].
    fn fraction_consistency(&mut self, s: Spec, (k, n): (usize, usize), details: Value) {
        self.consistency_of(s, decide_fraction(k, n, FRACTION_PASS), details);
    }

    fn pending(&mut self, s: Spec, what: &str) {
        let d = Decision::inconclusive(&format!("{PENDING}: {what}"));
        self.evidence(s, d, Value::Null);
    }
}

/// The consistency word of a fraction decision: reproduced holds, not reproduced fails,
/// inconclusive untested.
fn as_consistency(d: &Decision) -> Consistency {
    match d.verdict {
        Verdict::Reproduced => Consistency::Holds,
        Verdict::NotReproduced => Consistency::Fails,
        Verdict::Inconclusive => Consistency::Untested,
    }
}

/// The consistency of an all-points identity: untested without points, holds when every
/// point passes, fails otherwise.
fn all_hold(has_points: bool, all_pass: bool) -> Consistency {
    if !has_points {
        Consistency::Untested
    } else if all_pass {
        Consistency::Holds
    } else {
        Consistency::Fails
    }
}

/// A claim directory as a source names it: relative as read (`report/readings/.../claim_x`);
/// an absolute one (a `--report` copy) as the committed report would name it, from its last
/// `report` component on, else `report/` and its part from the last `readings` or `geometries`
/// component on (or its last component), so that no machine's path enters a summary and a
/// copy's sources read as the committed ones.
fn shown_dir(dir: &std::path::Path) -> String {
    if dir.is_relative() {
        return dir.display().to_string();
    }
    let parts: Vec<String> = dir
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if let Some(i) = parts.iter().rposition(|c| c == "report") {
        return parts[i..].join("/");
    }
    let from = parts
        .iter()
        .rposition(|c| c == "readings" || c == "geometries")
        .unwrap_or(parts.len().saturating_sub(1));
    format!("report/{}", parts[from..].join("/"))
}

fn spec<'s>(name: &'s str, setting: Setting, words: &'s str, source: &'s str) -> Spec<'s> {
    Spec {
        name,
        statement: "",
        criterion: String::new(),
        setting,
        words,
        source,
        v1: Some(name),
        change: "",
        structure: None,
    }
}

/// The fraction rule's units: `(k, n)` with `n` the items `counted` and `k` those of them that
/// also `agree`.
fn count_fraction<T>(
    items: impl IntoIterator<Item = T>,
    counted: impl Fn(&T) -> bool,
    agrees: impl Fn(&T) -> bool,
) -> (usize, usize) {
    let (mut k, mut n) = (0, 0);
    for x in items {
        if counted(&x) {
            n += 1;
            if agrees(&x) {
                k += 1;
            }
        }
    }
    (k, n)
}

/// `d` with `key: value` added to its margins (when they are an object).
fn with_margin(mut d: Decision, key: &str, value: Value) -> Decision {
    if let Value::Object(m) = &mut d.margin {
        m.insert(key.into(), value);
    }
    d
}

/// Reproduced when `pass`, else not reproduced when `fail`, else inconclusive.
fn verdict_of(pass: bool, fail: bool) -> Verdict {
    if pass {
        Verdict::Reproduced
    } else if fail {
        Verdict::NotReproduced
    } else {
        Verdict::Inconclusive
    }
}

/// A decision whose reason (`why`) is kept only when `verdict` is inconclusive.
fn decision(
    verdict: Verdict,
    value: Option<f64>,
    margin: Value,
    why: impl FnOnce() -> String,
) -> Decision {
    Decision {
        verdict,
        value,
        margin,
        reason: (verdict == Verdict::Inconclusive).then(why),
    }
}

/// Gate a decision on the structure and the number of qualifying runs: inconclusive
/// ([`STRUCTURE_BROKEN`]) when `broken`, inconclusive (`too_few`) with fewer than
/// [`MIN_POINT_RUNS`] qualifying runs, else `decide()`.
fn gated(
    broken: bool,
    qualifying: usize,
    too_few: impl FnOnce() -> String,
    decide: impl FnOnce() -> Decision,
) -> Decision {
    if broken {
        Decision::inconclusive(STRUCTURE_BROKEN)
    } else if qualifying < MIN_POINT_RUNS {
        Decision::inconclusive(&too_few())
    } else {
        decide()
    }
}

/// The elements of a JSON array (none when `v` is not one).
/// RULES_V2 3 for an ordered statement whose nominal Gamma range starts at `g_lo`: when the
/// committed regime map says the claim's reading (`metrics.reading`) has no intact layout there
/// (`g_lo` above the upper end of its Gamma_s interval), the decision becomes inconclusive with
/// [`REGIME_ABSENT_REASON`] (its value and margin kept beside). Returns whether it did.
fn regime_gate(inp: &Inputs, g_lo: f64, d: &mut Decision) -> bool {
    let reading = inp.metric("reading").as_str().unwrap_or_default();
    let absent = inp
        .regime
        .as_ref()
        .and_then(|m| m.ordered_absent(reading, g_lo))
        .unwrap_or(false);
    if absent {
        d.verdict = Verdict::Inconclusive;
        d.reason = Some(REGIME_ABSENT_REASON.into());
    }
    absent
}

/// The map's line for an ordered claim's notes: the Gamma_s of its reading and what it says
/// about the paper's statements above Gamma 0.8 (issue 28 item 4).
fn regime_note(inp: &Inputs) -> Option<String> {
    let reading = inp.metric("reading").as_str()?;
    let i = inp.regime.as_ref()?.gamma_s_of(reading)?;
    Some(format!(
        "regime map (report/explore_regimes, the paper's table): the asymmetric layouts of the \
         reading {reading} stay intact up to Gamma_s = {}; at the paper's Gamma 1.25 and ~3 the \
         model has no intact layout (above {}), in 0.8-1.05 only up to {} at most",
        i.text, i.hi, i.hi
    ))
}

fn items(v: &Value) -> impl Iterator<Item = &Value> {
    v.as_array().into_iter().flatten()
}

/// The `per_run` entries of a v1 check's details.
fn per_run(det: &Value) -> Vec<&Value> {
    items(&det["per_run"]).collect()
}

/// v1's committed verdict (inconclusive when absent) and value of check `name`.
fn v1_result(inp: &Inputs, name: &str) -> (Verdict, Option<f64>) {
    let c = inp.v1_check(name);
    let v = c
        .and_then(|c| serde_json::from_value(c["verdict"].clone()).ok())
        .unwrap_or(Verdict::Inconclusive);
    (v, c.and_then(|c| c["value"].as_f64()))
}

#[cfg(test)]
mod shown_dir_tests {
    use super::shown_dir;
    use std::path::Path;

    #[test]
    fn a_source_names_the_directory_as_the_committed_report_does() {
        assert_eq!(shown_dir(Path::new("report/claim_x")), "report/claim_x");
        assert_eq!(shown_dir(Path::new("/tmp/gd-1/claim_x")), "report/claim_x");
        assert_eq!(
            shown_dir(Path::new("/tmp/gd-1/readings/r/claim_x")),
            "report/readings/r/claim_x"
        );
        assert_eq!(
            shown_dir(Path::new("/home/u/repo/report/geometries/g/claim_x")),
            "report/geometries/g/claim_x"
        );
    }
}
