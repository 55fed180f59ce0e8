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
        // the committed text inputs (summaries, CSV files, READMEs, per-run records), no figures
        for e in std::fs::read_dir(&src).unwrap() {
            let p = e.unwrap().path();
            let keep = p.is_file()
                && p.extension()
                    .is_some_and(|x| x == "json" || x == "csv" || x == "md" || x == "jsonl");
            if keep {
                std::fs::copy(&p, dst.join(p.file_name().unwrap())).unwrap();
            }
        }
        // the committed per-run records (claim_scaling's sealed run files, RULES_V2 12)
        if src.join("runs").is_dir() {
            copy_tree(&src.join("runs"), &dst.join("runs"));
        }
        // claim_robustness's per-variant records (RULES_V2 7)
        if src.join("v2").is_dir() {
            copy_tree(&src.join("v2"), &dst.join("v2"));
        }
    }
    copy_regime_map(tmp.path());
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

/// A fresh report root in the temporary directory (`gd-<tag>-<pid>`) holding copies of
/// `files` of the committed `claim`: `(root, claim dir)`.
fn committed_copy(tag: &str, claim: &str, files: &[&str]) -> (PathBuf, PathBuf) {
    let root = std::env::temp_dir().join(format!("gd-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let dst = root.join(claim);
    std::fs::create_dir_all(&dst).unwrap();
    for f in files {
        std::fs::copy(report().join(claim).join(f), dst.join(f)).unwrap();
    }
    (root, dst)
}

/// A copy of the directory tree `from` at `to`.
fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let q = to.join(p.file_name().unwrap());
        if p.is_dir() {
            copy_tree(&p, &q);
        } else {
            std::fs::copy(&p, &q).unwrap();
        }
    }
}

/// The v2 checks of `claim` in a copy of its committed inputs at `root`: name, verdict, reason.
fn claim_checks(root: &Path, claim: &str) -> Vec<(String, Option<Verdict>, Option<String>)> {
    let claims = write_all(root).expect("v2");
    let c = claims.iter().find(|c| c.claim == claim).expect(claim);
    c.checks
        .iter()
        .map(|k| (k.name.clone(), k.verdict(), k.reason.clone()))
        .collect()
}

/// claim_scaling's three checks that need per-run records (RULES_V2 12) are decided from the
/// committed run files, and fall back to pending when one record of the committed runs is
/// missing: the records are matched to the committed CSV rows, not taken as found.
#[test]
fn claim_scalings_records_decide_its_pending_checks() {
    let (tmp, dst) = committed_copy(
        "v2-records",
        "claim_scaling",
        &["summary.json", "runs.csv", "ordered_runs.csv", "README.md"],
    );
    copy_tree(&report().join("claim_scaling/runs"), &dst.join("runs"));
    let needs = [
        "d_minimum_gamma_0_7",
        "ordered_asymptote_depends_on_c",
        "stack_sliding_never_above_5",
    ];
    let pending = |checks: &[(String, Option<Verdict>, Option<String>)], name: &str| {
        let c = checks.iter().find(|c| c.0 == name).expect(name);
        c.2.as_deref().is_some_and(|r| r.starts_with("pending"))
    };
    let with = claim_checks(&tmp, "claim_scaling");
    for n in needs {
        assert!(
            !pending(&with, n),
            "{n} should be decided from the records: {with:?}"
        );
    }
    // one record of a random run at Gamma 0.7 gone: the spectra rule is pending again
    let victim = std::fs::read_dir(dst.join("runs/scaling"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| {
            let n = p.file_name().unwrap().to_string_lossy().to_string();
            n.starts_with("random_n24-G0.7-")
        })
        .expect("a record of random_n24 at Gamma 0.7");
    std::fs::remove_file(victim).unwrap();
    let without = claim_checks(&tmp, "claim_scaling");
    assert!(pending(&without, "d_minimum_gamma_0_7"), "{without:?}");
    let _ = std::fs::remove_dir_all(&tmp);
}

/// claim_rotations' mirror check (RULES_V2 13): decided from version 1's statistics when every
/// run of TR and TL is intact (gating removes none), pending when one run is not.
#[test]
fn rotations_mirror_check_is_decided_only_when_nothing_is_gated_out() {
    let (tmp, dst) = committed_copy("v2-rot", "claim_rotations", &["summary.json", "README.md"]);
    copy_regime_map(&tmp);
    let name = "mirror_tr_tl_specular_senses";
    let check = |root: &Path| {
        let k = claim_checks(root, "claim_rotations")
            .into_iter()
            .find(|k| k.0 == name)
            .expect(name);
        (k.1, k.2)
    };
    let mut s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dst.join("summary.json")).unwrap()).unwrap();
    let fr = s["metrics"]["checks"]
        .as_array()
        .unwrap()
        .iter()
        .position(|c| c["name"] == name)
        .expect(name);
    let fractions = &s["metrics"]["checks"][fr]["details"]["structure"]["intact_fractions"];
    let all_intact = fractions
        .as_array()
        .unwrap()
        .iter()
        .all(|f| f.as_f64().unwrap() >= 0.8);
    assert!(all_intact, "the committed TR/TL runs are all intact");
    let (v, reason) = check(&tmp);
    let v1 = &s["metrics"]["checks"][fr]["verdict"];
    assert_eq!(
        serde_json::to_value(v.unwrap()).unwrap(),
        *v1,
        "decided as v1 on the same runs: {reason:?}"
    );
    assert!(!reason.as_deref().is_some_and(|r| r.starts_with("pending")));
    s["metrics"]["checks"][fr]["details"]["structure"]["intact_fractions"][0] =
        serde_json::json!(0.5);
    std::fs::write(dst.join("summary.json"), s.to_string()).unwrap();
    let (v, reason) = check(&tmp);
    assert_eq!(v, Some(Verdict::Inconclusive), "{reason:?}");
    assert!(reason.is_some_and(|r| r.starts_with("pending")));
    let _ = std::fs::remove_dir_all(&tmp);
}

fn copy_regime_map(root: &Path) {
    let src = report().join("explore_regimes/summary.json");
    if src.exists() {
        std::fs::create_dir_all(root.join("explore_regimes")).unwrap();
        std::fs::copy(&src, root.join("explore_regimes/summary.json")).unwrap();
    }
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

/// The v2 step a claim binary runs after writing its summary (issue 29 item 3, issue 30 item
/// 3), on a copy of the committed claim_mirror result: it stores the same v2 block make_report
/// stores, and claim_symmetry's rules decided on claim_mirror's runs (the same sweep) give
/// claim_symmetry's committed v2 verdicts.
#[test]
fn after_run_stores_v2_and_decides_the_shared_checks_as_claim_symmetry() {
    use granular_drift::study::verdicts_v2::{after_run, SHARED_SYMMETRY_CHECKS};
    let (tmp, dst) = committed_copy(
        "after-run",
        "claim_mirror",
        &["summary.json", "runs.csv", "README.md", "runs_v2.jsonl"],
    );
    copy_regime_map(&tmp);
    let done = after_run(&tmp, "claim_mirror")
        .expect("after_run")
        .expect("a summary");
    let stored: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dst.join("summary.json")).unwrap()).unwrap();
    let old = committed();
    let mirror = old.iter().find(|c| c.claim == "claim_mirror").unwrap();
    assert_eq!(
        stored["metrics"]["v2"],
        serde_json::to_value(mirror).unwrap()
    );
    let symmetry = old.iter().find(|c| c.claim == "claim_symmetry").unwrap();
    assert_eq!(done.shared.len(), SHARED_SYMMETRY_CHECKS.len());
    for (claim, c) in &done.shared {
        assert_eq!(claim, "claim_symmetry");
        let own = symmetry
            .checks
            .iter()
            .find(|k| k.name == c.name)
            .unwrap_or_else(|| panic!("claim_symmetry has no {}", c.name));
        assert_eq!(c.outcome, own.outcome, "{}", c.name);
        assert_eq!(c.value, own.value, "{}", c.name);
        assert!(!c.statement.is_empty(), "{} has no statement", c.name);
    }
    // the README holds the plain words; the links of a quick README resolve
    let readme = std::fs::read_to_string(dst.join("README.md")).unwrap();
    assert!(readme.contains("### In plain words"));
    let words = done.plain_words(Some(Path::new("report/quick/claim_mirror")));
    let from = report().join("quick").join("claim_mirror");
    let mut links = 0;
    for part in words.split("](").skip(1) {
        let target = &part[..part.find(')').unwrap()];
        links += 1;
        // resolved lexically: report/quick/ exists only after a quick run
        let mut resolved = from.clone();
        for c in Path::new(target).components() {
            match c {
                std::path::Component::ParentDir => {
                    resolved.pop();
                }
                c => resolved.push(c),
            }
        }
        assert!(
            resolved.exists(),
            "{target} does not resolve from report/quick/claim_mirror"
        );
    }
    assert_eq!(links, 2, "{words}");
    let _ = std::fs::remove_dir_all(&tmp);
}

/// Points of the same runs compare bit for bit; a changed mean or a point of other runs does not.
#[test]
fn same_points_counts_equal_points_of_the_same_runs() {
    use granular_drift::study::verdicts_v2::same_points;
    let s = |pts: serde_json::Value| serde_json::json!({"metrics": {"intact_points": pts}});
    let p = |l: &str, g: f64, n: u64, m: f64| serde_json::json!({"label": l, "gamma": g, "n": n, "mean": m, "se": 1e-7});
    let a = s(serde_json::json!([
        p("bl", 0.6, 5, 1e-6),
        p("br", 0.6, 5, 2e-6),
        p("fc", 0.8, 3, 1e-7)
    ]));
    let b = s(serde_json::json!([
        p("bl", 0.6, 5, 1e-6),
        p("br", 0.6, 5, 2.0000001e-6),
        p("fc", 0.8, 10, 1e-7)
    ]));
    assert_eq!(same_points(&a, &b), Some((1, 2)));
    assert_eq!(same_points(&a, &a), Some((3, 3)));
    assert_eq!(same_points(&a, &s(serde_json::json!([]))), None);
}

/// A discussion is current only when stamped with its summary's verdict digest (issue 29 item
/// 7): unstamped or stamped for other numbers, it is stale and its README says so; a stamp
/// made now is current; a changed verdict makes it stale again.
#[test]
fn discussions_are_checked_against_their_summaries() {
    use granular_drift::study::verdicts_v2::{stamp, state, verdict_digest, DiscussionState};
    let (tmp, d) = committed_copy(
        "discussion",
        "claim_mirror",
        &["summary.json", "runs.csv", "README.md"],
    );
    let read = |p: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    };
    let summary = read(&d.join("summary.json"));
    assert_eq!(state(&d, &summary), DiscussionState::Absent);
    std::fs::write(d.join("discussion.md"), "## Discussion\n\nIt drifts.\n").unwrap();
    assert!(matches!(
        state(&d, &summary),
        DiscussionState::Stale { stamp: None, .. }
    ));
    write_all(&tmp).unwrap();
    let readme = std::fs::read_to_string(d.join("README.md")).unwrap();
    assert!(readme.contains("**Stale discussion.**"), "no warning");
    let digest = stamp(&tmp, "claim_mirror").unwrap();
    assert_eq!(digest, verdict_digest(&read(&d.join("summary.json"))));
    let text = std::fs::read_to_string(d.join("discussion.md")).unwrap();
    assert!(text.ends_with("## Discussion\n\nIt drifts.\n"), "{text}");
    assert_eq!(
        state(&d, &read(&d.join("summary.json"))),
        DiscussionState::Current
    );
    write_all(&tmp).unwrap();
    let readme = std::fs::read_to_string(d.join("README.md")).unwrap();
    assert!(!readme.contains("**Stale discussion.**"), "warning kept");
    // stamping twice keeps one stamp line
    stamp(&tmp, "claim_mirror").unwrap();
    let again = std::fs::read_to_string(d.join("discussion.md")).unwrap();
    assert_eq!(again, text);
    // a changed verdict: stale
    let mut changed = read(&d.join("summary.json"));
    changed["verdict"] = serde_json::json!("reproduced");
    assert_ne!(verdict_digest(&changed), digest);
    assert!(matches!(state(&d, &changed), DiscussionState::Stale { .. }));
    // wall times do not enter the digest
    let mut timed = read(&d.join("summary.json"));
    timed["wall_seconds"] = serde_json::json!(1.0);
    assert_eq!(verdict_digest(&timed), digest);
    let _ = std::fs::remove_dir_all(&tmp);
}

/// A revised discussion reaches its README: the copy after the mark is replaced, the rest kept.
#[test]
fn a_revised_discussion_replaces_its_copy_in_the_readme() {
    use granular_drift::study::verdicts_v2::refresh_discussion;
    use granular_drift::verdict::DISCUSSION_MARK;
    let tmp = std::env::temp_dir().join(format!("gd-refresh-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).unwrap();
    let readme = format!("# x\n\ntables\n\n{DISCUSSION_MARK}\nold words\n");
    assert_eq!(
        refresh_discussion(&readme, &tmp),
        readme,
        "no discussion.md"
    );
    std::fs::write(tmp.join("discussion.md"), "new words\n").unwrap();
    assert_eq!(
        refresh_discussion(&readme, &tmp),
        format!("# x\n\ntables\n\n{DISCUSSION_MARK}\nnew words\n")
    );
    assert_eq!(refresh_discussion("# x\n", &tmp), "# x\n", "no mark");
    let _ = std::fs::remove_dir_all(&tmp);
}

/// RULES_V2 3 wired to the committed regime map: with the map, claim_sliding's ordered checks
/// at the paper's Gamma 1.25 (above the default reading's Gamma_s interval) are inconclusive
/// with the regime-absent reason and their regime versions at 0.7 count for the paper headline
/// in their place; without it, the same checks keep their own reason and the regime versions
/// count with the extensions.
#[test]
fn the_regime_map_moves_a_nominal_check_to_its_regime_version() {
    use granular_drift::verdict::{counts_for_paper, REGIME_ABSENT_REASON};
    if !report().join("explore_regimes/summary.json").exists() {
        return;
    }
    let decide = |with_map: bool| -> ClaimV2 {
        let (tmp, _) = committed_copy(
            &format!("regime-gate-{with_map}"),
            "claim_sliding",
            &["summary.json", "runs.csv", "README.md"],
        );
        if with_map {
            copy_regime_map(&tmp);
        }
        let all = write_all(&tmp).expect("v2");
        let _ = std::fs::remove_dir_all(&tmp);
        all.into_iter()
            .find(|c| c.claim == "claim_sliding")
            .unwrap()
    };
    let nominal = "sliding_carries_displacement_ordered_G1.25";
    let regime = "sliding_carries_displacement_ordered_G0.7";
    for with_map in [true, false] {
        let c = decide(with_map);
        let n = c.checks.iter().find(|k| k.name == nominal).unwrap();
        let r = c.checks.iter().find(|k| k.name == regime).unwrap();
        assert_eq!(
            n.reason.as_deref() == Some(REGIME_ABSENT_REASON),
            with_map,
            "{nominal}: {:?}",
            n.reason
        );
        assert_eq!(counts_for_paper(n, &c.checks), !with_map);
        assert_eq!(counts_for_paper(r, &c.checks), with_map);
    }
}
