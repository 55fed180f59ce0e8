//! claim_robustness: not a paper claim; each check's robustness over the variants, its base the
//! claim's committed v2 verdict.

use super::super::inputs::Inputs;
use super::super::{ClaimV2, RobustnessRow};
use super::items;
use crate::verdict::{Robustness, Verdict};

pub(super) fn robustness(inp: &Inputs, earlier: &[ClaimV2]) -> ClaimV2 {
    let mut rows = Vec::new();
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
        let Some(base) = base else {
            rows.push(RobustnessRow {
                check: full.into(),
                base: Verdict::Inconclusive,
                variants: Vec::new(),
                robustness: Robustness::Undecided,
                v1,
                reason: Some("the claim's v2 verdict is not computed".into()),
            });
            continue;
        };
        let variants: Vec<(String, Option<Verdict>)> = inp.summary["metrics"]["variants"]
            .as_object()
            .map(|o| {
                o.keys()
                    .filter(|k| *k != "base")
                    .map(|k| (k.clone(), None))
                    .collect()
            })
            .unwrap_or_default();
        let r = Robustness::decide(base, &variants.iter().map(|v| v.1).collect::<Vec<_>>());
        rows.push(RobustnessRow {
            check: full.into(),
            base,
            variants,
            robustness: r,
            v1,
            reason: Some(if base == Verdict::Inconclusive {
                "the base (the claim's committed v2 verdict) is inconclusive".into()
            } else {
                "variants' runs not stored: their v2 verdicts are pending".into()
            }),
        });
    }
    let mut v = ClaimV2::new(
        &inp.claim,
        inp.v1_verdict(),
        Vec::new(),
        vec![
            "claim_robustness is not a paper claim: its words are robust / not_robust / undecided, its base is the claim's committed v2 verdict (RULES_V2 section 7 and section 10 item 4).".into(),
        ],
    );
    v.headline_paper.note = Some("robustness, not a paper claim".into());
    v.robustness = rows;
    v
}
