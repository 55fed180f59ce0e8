//! The version 2 verdicts as committed (issue 29 "Must show"): recomputed from the repository
//! alone they equal the committed `metrics.v2` blocks; no identity is decided as evidence; the
//! robustness base equals the claim's committed v2 verdict; the one-page reproduction summary
//! at the top of report/README.md says what the summaries say.

use granular_drift::study::verdicts_v2::{
    parse_page, splice_page, splice_readme, write_all, ClaimV2, BEGIN, CLAIMS_V2, END, IDENTITIES,
    PAGE_BEGIN,
};
use granular_drift::verdict::{CheckKind, Verdict};
use std::path::{Path, PathBuf};

fn report() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("report")
}

fn committed() -> Vec<ClaimV2> {
    CLAIMS_V2
        .iter()
        .filter_map(|c| {
            let s: serde_json::Value = serde_json::from_str(
                &std::fs::read_to_string(report().join(c).join("summary.json")).ok()?,
            )
            .expect("summary JSON");
            Some(
                serde_json::from_value(s["metrics"]["v2"].clone()).unwrap_or_else(|e| {
                    panic!("{c}: metrics.v2 missing or malformed ({e}); run make_report")
                }),
            )
        })
        .collect()
}

#[test]
fn v2_recomputes_from_the_repository_alone() {
    let tmp_dir = std::env::temp_dir().join(format!("gd-verdicts-v2-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp_dir);
    std::fs::create_dir_all(&tmp_dir).unwrap();
    struct Tmp(PathBuf);
    impl Tmp {
        fn path(&self) -> &Path {
            &self.0
        }
    }
    impl Drop for Tmp {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
    let tmp = Tmp(tmp_dir);
    for c in CLAIMS_V2 {
        let src = report().join(c);
        if !src.join("summary.json").exists() {
            continue;
        }
        let dst = tmp.path().join(c);
        std::fs::create_dir_all(&dst).unwrap();
        // the committed text inputs (summaries, CSV files, READMEs), no figures
        for e in std::fs::read_dir(&src).unwrap() {
            let p = e.unwrap().path();
            let keep = p.is_file()
                && p.extension()
                    .is_some_and(|x| x == "json" || x == "csv" || x == "md");
            if keep {
                std::fs::copy(&p, dst.join(p.file_name().unwrap())).unwrap();
            }
        }
    }
    let fresh = write_all(tmp.path()).expect("v2");
    let old = committed();
    assert_eq!(fresh.len(), old.len());
    for (a, b) in fresh.iter().zip(&old) {
        assert_eq!(
            serde_json::to_value(a).unwrap(),
            serde_json::to_value(b).unwrap(),
            "{}: the committed metrics.v2 is stale",
            a.claim
        );
    }
    // idempotent: a second pass leaves the READMEs as they are
    let readme = std::fs::read_to_string(tmp.path().join("claim_mirror/README.md")).unwrap();
    write_all(tmp.path()).unwrap();
    let again = std::fs::read_to_string(tmp.path().join("claim_mirror/README.md")).unwrap();
    assert_eq!(readme, again);
    assert_eq!(readme.matches(BEGIN).count(), 1);
}

#[test]
fn no_v2_check_is_decided_from_an_identity() {
    let claims = committed();
    let mut seen = 0;
    for c in &claims {
        for k in &c.checks {
            if IDENTITIES.contains(&k.name.as_str()) {
                seen += 1;
                assert_eq!(
                    k.outcome.kind(),
                    CheckKind::Consistency,
                    "{}/{}",
                    c.claim,
                    k.name
                );
                assert!(k.verdict().is_none());
            }
        }
        // no consistency check enters a headline
        for h in [&c.headline_paper, &c.headline_extensions] {
            for name in &h.checks {
                let k = c
                    .checks
                    .iter()
                    .find(|k| &k.name == name)
                    .expect("counted check");
                assert_eq!(
                    k.outcome.kind(),
                    CheckKind::Evidence,
                    "{}/{}",
                    c.claim,
                    name
                );
            }
        }
    }
    assert_eq!(seen, IDENTITIES.len(), "every identity of v1 is shown");
}

#[test]
fn robustness_base_is_the_claims_committed_verdict() {
    let claims = committed();
    let rob = claims
        .iter()
        .find(|c| c.claim == "claim_robustness")
        .expect("claim_robustness");
    assert!(!rob.robustness.is_empty());
    for r in &rob.robustness {
        let (claim, check) = r.check.split_once('/').unwrap();
        let committed = claims
            .iter()
            .find(|c| c.claim == claim)
            .and_then(|c| c.checks.iter().find(|k| k.name == check))
            .and_then(|k| k.verdict());
        assert_eq!(Some(r.base), committed, "{}", r.check);
        if r.base == Verdict::Inconclusive {
            assert_eq!(r.robustness.as_str(), "undecided");
        }
    }
    assert!(
        rob.checks.is_empty(),
        "robustness rows are never verdict checks"
    );
}

#[test]
fn the_summary_page_says_what_the_summaries_say() {
    let readme = std::fs::read_to_string(report().join("README.md")).unwrap();
    assert!(
        readme.contains(PAGE_BEGIN),
        "report/README.md has no reproduction summary"
    );
    let rows = parse_page(&readme);
    let claims = committed();
    let mut expected = Vec::new();
    for c in &claims {
        for k in c.evidence() {
            expected.push((
                c.claim.clone(),
                k.name.clone(),
                k.outcome.word().to_string(),
            ));
        }
    }
    for c in &claims {
        for k in c.consistency() {
            expected.push((
                c.claim.clone(),
                k.name.clone(),
                k.outcome.word().to_string(),
            ));
        }
    }
    assert_eq!(rows, expected);
    for c in claims.iter().filter(|c| c.robustness.is_empty()) {
        assert!(
            readme.contains(&format!(
                "| `{}` | **{}** | {} |",
                c.claim,
                c.headline_paper.display(),
                c.headline_extensions.display()
            )),
            "{}: headline row",
            c.claim
        );
    }
    assert!(
        !readme.contains("| `claim_robustness` | **"),
        "robustness has no headline row"
    );
    // claim_robustness is not a row of the paper's claims table
    let paper = &readme[readme.find("## The paper's claims").unwrap()..];
    let paper = &paper[..paper.find("\n## ").unwrap_or(paper.len())];
    assert!(!paper.contains("`claim_robustness`"));
}

#[test]
fn splices_replace_their_sections() {
    let r = "# t\n\n**Overall verdict: x** (y)\n\n| table |\n";
    let one = splice_readme(r, &format!("{BEGIN}\nA\n{END}\n"));
    assert!(one.starts_with("# t\n\n**Overall verdict: x** (y)\n\n<!-- rules v2"));
    let two = splice_readme(&one, &format!("{BEGIN}\nB\n{END}\n"));
    assert!(two.contains("\nB\n") && !two.contains("\nA\n"));
    assert_eq!(two.matches(BEGIN).count(), 1);
    let page = format!("{PAGE_BEGIN}\nP\n<!-- end of reproduction summary -->\n");
    let md = splice_page("# r\n\nintro\n\n## A\n", &page);
    assert!(
        md.starts_with("# r\n\nintro\n\n<!-- reproduction summary"),
        "{md}"
    );
    assert_eq!(splice_page(&md, &page), md);
}
