//! The generated `report/README.md`: the claims table with their verdicts, the figures, the
//! benchmarks, the LAMMPS cross-checks, and every assumption and deviation from the paper,
//! collected from what the experiment binaries left under `report/` (`make_report` writes it;
//! it only reads results).

use crate::study::claims::harness::QUICK_REPORT_ROOT;
use crate::study::claims::{Claim, CLAIMS};
use crate::study::error::StudyError;
use serde_json::Value;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Assumptions and deviations of the whole project, stated once (claim-specific ones come from
/// each summary's `metrics.assumptions`).
pub const PROJECT_ASSUMPTIONS: &[&str] = &[
    "Grain density rho = 8000 kg/m^3: the paper does not give it; the supplement's t_ray = 6.75e-5 s for R_min = 2 mm with Y = 210 MPa and nu = 0.293 holds only for this value.",
    "Contact law: LAMMPS classic `gran/hertz/history` and `fix wall/gran hertz/history` (the code the authors ran), not the supplement's formula, which integrates sqrt(xi) ds in the tangential history. The torque lever is R, not R - delta/2, and the Coulomb cap includes the normal damping.",
    "Wall vibration: LAMMPS `wiggle`, z(t) = z0 + A (1 - cos(2 pi f t)), the paper's A cos(2 pi f t) up to a phase; Gamma = A (2 pi f)^2 / g with g = 9.81 m/s^2.",
    "Poured packings: grains inserted at random without overlap (solid fraction 0.2 of the insertion region), settled under gravity with static walls and no lid for `settle_time`, then t = 0 with the settled velocities and zero contact history.",
    "The quasi-2D side walls are frictionless (kt = gamma_t = mu = 0) with the grain-plate normal law, as the supplement says.",
    "Cubic 3D cell: Gamma = 10.5, the value of the supplement's cubic trajectories (the main text does not fix it).",
    "Ordered quasi-2D packings: the vacancy layouts FC, SD, BL, BR, TL, TR were designed from the paper's text and captions (its Fig. 1 images are not available to us); see packings/README.md.",
    "DEM claims: a point's standard error is the larger of the spread over realizations / sqrt(n) and the pooled 1 s block errors; significance is |mean| > 3 se; every threshold is a named constant in src/study/claims/.",
    "Softened moduli (the paper's choice) are kept in every claim; accuracy_cost/ shows that at Gamma = 1.5 they change Var Vx_cm and the mean kinetic energy far beyond noise against real steel, which the paper assumes does not matter.",
    "Neighbour-list skin 0.4 R_min by default: a numerical choice that affects rebuild timing (and hence rounding), not the physics.",
];

/// The status of one paper claim in `dir`: `(verdict, note)`.
fn claim_status(dir: &Path, c: &Claim) -> (String, String) {
    let Some(s) = read_json(&dir.join(c.binary).join("summary.json")) else {
        return (
            "not run".into(),
            format!(
                "no committed full-size result: `cargo run --release --bin {} -- --full`",
                c.binary
            ),
        );
    };
    let verdict = s["verdict"].as_str().unwrap_or("?").to_string();
    if !c.ordered {
        return (verdict, String::new());
    }
    let default = crate::study::claims::layouts::DEFAULT_READING;
    // the ordered claims write their reading at `metrics.reading`; claim_scaling, whose
    // ordered part is one of two, at `metrics.ordered.reading`
    let reading = s["metrics"]["reading"]
        .as_str()
        .or_else(|| s["metrics"]["ordered"]["reading"].as_str());
    let note = match reading {
        Some(r) if r == default => format!("reading `{r}`"),
        Some(r) => format!(
            "**stale**: ran reading `{r}`, the default is now `{default}`; rerun with `--full`"
        ),
        None => format!(
            "**stale**: ran before the structure probe and the readings (whole windows of the \
             committed scenes' layouts); the default reading is now `{default}`; rerun with `--full`"
        ),
    };
    (verdict, note)
}

/// The directories under which a claim writes its runs on another choice than the default:
/// `(directory under the report root, what a subdirectory names)`: `--reading NAME` of the
/// ordered claims, `--geometry NAME` of `claim_cylinder`, `--ordered-gamma G` of
/// `claim_scaling` (a candidate of its ordered-Gamma rule other than the rule's choice).
const VARIANT_DIRS: &[(&str, &str)] = &[
    ("readings", "reading"),
    ("geometries", "geometry"),
    ("ordered_gamma", "ordered Gamma"),
];

/// The other choices a claim was run on: `(what, name, path relative to dir)` for every
/// `<variant dir>/<name>/<binary>/summary.json` under `dir` ([`VARIANT_DIRS`]), sorted.
fn other_variants(dir: &Path, binary: &str) -> Vec<(&'static str, String, String)> {
    let mut out = Vec::new();
    for &(sub, what) in VARIANT_DIRS {
        let mut found: Vec<(&'static str, String, String)> = std::fs::read_dir(dir.join(sub))
            .map(|r| {
                r.filter_map(|e| e.ok())
                    .filter(|e| e.path().join(binary).join("summary.json").exists())
                    .map(|e| {
                        let name = e.file_name().to_string_lossy().to_string();
                        let rel = format!("{sub}/{name}/{binary}");
                        (what, name, rel)
                    })
                    .collect()
            })
            .unwrap_or_default();
        found.sort();
        out.extend(found);
    }
    out
}

/// A sweep's time for the claims table: its wall time when it was computed in one invocation
/// (`metrics.sweep_timing`; reused runs cost nothing), else `run s` and the sum of its runs' own
/// wall times (`metrics.run_seconds_total`), else the invocation's wall time; `-` when none is
/// known.
fn sweep_seconds(s: &Value) -> String {
    if let Some(w) = s["metrics"]["sweep_timing"]["wall_seconds"].as_f64() {
        return format!("{w:.1}");
    }
    if let Some(r) = s["metrics"]["run_seconds_total"]
        .as_f64()
        .filter(|r| *r > 0.0)
    {
        return format!("run s {r:.0}");
    }
    s["wall_seconds"]
        .as_f64()
        .map_or("-".into(), |w| format!("{w:.1}"))
}

fn read_json(p: &Path) -> Option<Value> {
    serde_json::from_str(&std::fs::read_to_string(p).ok()?).ok()
}

fn fmt_num(v: &Value) -> String {
    match v.as_f64() {
        Some(x) if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e4) => format!("{x:.3e}"),
        Some(x) => format!("{x:.4}"),
        None => v.to_string(),
    }
}

/// The name of the quick default's directory inside the report root (`quick`).
fn quick_dir_name() -> Option<&'static str> {
    Path::new(QUICK_REPORT_ROOT)
        .file_name()
        .and_then(|n| n.to_str())
}

/// Write `<dir>/README.md` from what the experiments left in `dir`: the claims table (every
/// `<claim>/summary.json` with a `claim` and a `verdict`), each claim's checks, figures and
/// assumptions, the benchmarks (`bench/engine.json`, `bench/vs_lammps.json`), the LAMMPS
/// cross-checks (`crosscheck/*/crosscheck.json`), the other result directories, and the
/// project's assumptions. The quick default's directory ([`QUICK_REPORT_ROOT`]) is left out:
/// the report shows the committed full-size results only. Returns the README's path.
pub fn write_report(dir: &Path) -> Result<PathBuf, StudyError> {
    // rules version 2 first: each claim's summary and README get their v2 block
    let v2 = crate::study::verdicts_v2::write_all_with(dir, true)?;
    let mut md = String::new();
    md.push_str("# granular-drift report\n\n");
    md.push_str(
        "Generated by `cargo run --release --bin make_report` from the results under `report/`. \
         Every verdict comes from a criterion written in code before the run; `not_reproduced` is a \
         result, stated with its numbers and, as far as we know, its reason.\n\n",
    );
    let stale: Vec<String> = v2
        .iter()
        .filter_map(|c| {
            let text = std::fs::read_to_string(dir.join(&c.claim).join("summary.json")).ok()?;
            let summary: serde_json::Value = serde_json::from_str(&text).ok()?;
            match crate::study::verdicts_v2::state(&dir.join(&c.claim), &summary) {
                crate::study::verdicts_v2::DiscussionState::Stale { .. } => {
                    Some(format!("[{0}]({0}/README.md)", c.claim))
                }
                _ => None,
            }
        })
        .collect();
    if !stale.is_empty() {
        md.push_str(&format!(
            "**Stale discussions** ({} claims): the hand-written discussions of {} were written \
             for other numbers than their summaries hold now (their verdict digests differ, or they \
             have none); each README says so above its tables, which are current.\n\n",
            stale.len(),
            stale.join(", ")
        ));
    }
    md.push_str("## The paper's claims\n\n| binary | paper | claim | verdict | note |\n|---|---|---|---|---|\n");
    // each claim's runs on other readings or geometries, found once for both tables
    let variants: Vec<_> = CLAIMS
        .iter()
        .map(|c| other_variants(dir, c.binary))
        .collect();
    for (c, others) in CLAIMS.iter().zip(&variants) {
        if c.binary == "claim_robustness" {
            // not a paper claim: its own table in the reproduction summary
            continue;
        }
        let (verdict, note) = claim_status(dir, c);
        let _ = writeln!(
            md,
            "| `{}` | {} | {} | **{verdict}** | {note} |",
            c.binary, c.source, c.title
        );
        // the same claim on the other readings or geometries, each a row of its own
        for (what, name, rel) in others {
            let Some(s) = read_json(&dir.join(rel).join("summary.json")) else {
                continue;
            };
            let _ = writeln!(
                md,
                "| `{}` | {} | the same, on {what} `{name}` | **{}** | [{rel}/]({rel}/) |",
                c.binary,
                c.source,
                s["verdict"].as_str().unwrap_or("?")
            );
        }
    }
    md.push_str("\nAn ordered claim's result depends on the reading of the paper's Fig. 1b-g and holds only while the layout does: see [explore_layouts/README.md](explore_layouts/README.md) and [packings/README.md](packings/README.md). The cylinder's result depends on the cell's dimensions, which the paper does not give: see the sensitivity table of [cylinder/ASSUMPTIONS.md](cylinder/ASSUMPTIONS.md). Where in Gamma the model has the regimes the paper's statements name (ordered layouts intact, random packings drifting or fluid), and how the choices the paper leaves open move them: [explore_regimes/README.md](explore_regimes/README.md).\n\n");
    // claims
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| StudyError::io("read", dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("summary.json").exists())
        .collect();
    entries.sort();
    // the claims run on other readings or geometries, after the defaults
    let mut variant_dirs: Vec<PathBuf> = variants
        .iter()
        .flatten()
        .map(|(_, _, rel)| dir.join(rel))
        .collect();
    variant_dirs.sort();
    entries.extend(variant_dirs);
    md.push_str("## Claims\n\nEach claim's headline under rules version 2 at the paper's setting beside its version 1 verdict and checks (claim_robustness, not a paper claim, is listed after the table in its own words).\n\nThe last column is the sweep's wall time when it was computed in one invocation, else (`run s` followed by the sum) the sum of its runs' own wall times, one core each: a merge that re-decides from stored runs or records costs nothing and is not shown as the sweep's time.\n\n| claim | statement | v2 (paper setting) | v1 verdict | v1 checks | runs | sweep wall s |\n|---|---|---|---|---|---|---|\n");
    let mut robustness_line = String::new();
    let mut details = String::new();
    for e in &entries {
        // only claim summaries (other binaries keep their own summary formats)
        let Some(s) = read_json(&e.join("summary.json"))
            .filter(|s| s["claim"].is_string() && s["verdict"].is_string())
        else {
            continue;
        };
        let claim = s["claim"].as_str().unwrap_or("?");
        // the path relative to the report root (`claim_x`, or `readings/<reading>/claim_x`)
        let name = e
            .strip_prefix(dir)
            .map(|r| r.to_string_lossy().replace('\\', "/"))
            .unwrap_or_else(|_| claim.to_string());
        let name = name.as_str();
        let checks = s["metrics"]["checks"]
            .as_array()
            .cloned()
            .unwrap_or_default();
        let passed = checks
            .iter()
            .filter(|c| c["verdict"].as_str() == Some("reproduced"))
            .count();
        let v2_word = v2
            .iter()
            .find(|c| c.claim == name)
            .map_or("-".to_string(), |c| c.headline_paper.display());
        if name == "claim_robustness" {
            robustness_line = format!(
                "\n[claim_robustness](claim_robustness/) is not a paper claim: whether the claims' \
                 checks keep their verdicts under the choices the paper leaves open, in its own words \
                 (robust / not_robust / undecided): the robustness table of the reproduction summary \
                 above ({} runs).\n",
                s["runs"]
            );
        } else {
            let _ = writeln!(
            md,
            "| [{name}]({name}/) | {} | **{v2_word}** | {} | {passed}/{} reproduced | {} | {} |",
            s["statement"].as_str().unwrap_or("").replace('|', "/"),
            s["verdict"].as_str().unwrap_or("?"),
            checks.len(),
            s["runs"],
            sweep_seconds(&s)
            );
        }
        let _ = writeln!(details, "### {name}\n\nDetails, the numbers behind each check and what did not reproduce: [{name}/README.md]({name}/README.md).\n");
        for c in &checks {
            let _ = writeln!(
                details,
                "- `{}`: **{}** (value {}): {}",
                c["name"].as_str().unwrap_or(""),
                c["verdict"].as_str().unwrap_or(""),
                fmt_num(&c["value"]),
                c["criterion"].as_str().unwrap_or("")
            );
        }
        let mut pngs: Vec<String> = std::fs::read_dir(e)
            .map(|r| {
                r.filter_map(|x| x.ok())
                    .map(|x| x.file_name().to_string_lossy().to_string())
                    .filter(|n| n.ends_with(".png"))
                    .collect()
            })
            .unwrap_or_default();
        pngs.sort();
        if !pngs.is_empty() {
            details.push('\n');
            for p in pngs {
                let _ = writeln!(details, "![{p}]({name}/{p})");
            }
        }
        if let Some(a) = s["metrics"]["assumptions"].as_array() {
            details.push_str("\nAssumptions of this claim:\n\n");
            for x in a {
                let _ = writeln!(
                    details,
                    "- {}",
                    x.as_str().map_or_else(|| x.to_string(), str::to_string)
                );
            }
        }
        details.push('\n');
    }
    md.push_str(&robustness_line);
    md.push('\n');
    md.push_str(&details);
    // benchmarks
    if let Some(b) = read_json(&dir.join("bench/engine.json")) {
        md.push_str("## Engine throughput (`cargo run --release --bin bench_engine`)\n\n");
        md.push_str("Single thread, median of interleaved runs, settling not timed.\n\n| scene | grains | variant | particle-steps/s | target | engine B/grain |\n|---|---|---|---|---|---|\n");
        for s in b["scenes"].as_array().into_iter().flatten() {
            for v in s["variants"].as_array().into_iter().flatten() {
                let _ = writeln!(
                    md,
                    "| {} | {} | {} | {:.3e} | {:.1e} | {:.0} |",
                    s["scene"].as_str().unwrap_or(""),
                    s["grains"],
                    v["variant"].as_str().unwrap_or(""),
                    v["median_particle_steps_per_second"]
                        .as_f64()
                        .unwrap_or(f64::NAN),
                    s["target_particle_steps_per_second"]
                        .as_f64()
                        .unwrap_or(f64::NAN),
                    s["engine_bytes_per_grain"].as_f64().unwrap_or(f64::NAN)
                );
            }
        }
        md.push('\n');
    }
    if let Some(b) = read_json(&dir.join("bench/vs_lammps.json")) {
        md.push_str("## Speed against LAMMPS (`cargo run --release --bin bench_vs_lammps`)\n\n");
        let _ = writeln!(
            md,
            "{}\n\nMachine: {}; load average before {}, after {}.\n\n| scene | steps | ours loop s | LAMMPS loop s | ratio (LAMMPS / ours) | target | met |\n|---|---|---|---|---|---|---|",
            b["what"].as_str().unwrap_or(""),
            b["machine"].as_str().unwrap_or(""),
            b["load_average_before"].as_str().unwrap_or("?"),
            b["load_average_after"].as_str().unwrap_or("?")
        );
        for s in b["scenes"].as_array().into_iter().flatten() {
            let _ = writeln!(
                md,
                "| {} | {} | {:.3} | {:.3} | {:.2} | {} | {} |",
                s["scene"].as_str().unwrap_or(""),
                s["steps"],
                s["median_ours_loop_seconds"].as_f64().unwrap_or(f64::NAN),
                s["median_lammps_loop_seconds"].as_f64().unwrap_or(f64::NAN),
                s["speed_ratio_ours_over_lammps"]
                    .as_f64()
                    .unwrap_or(f64::NAN),
                s["target_ratio"],
                s["meets_target"]
            );
        }
        let e = &b["ensemble"];
        let _ = writeln!(
            md,
            "\nEnsemble of {} independent {} runs, 1 against 2 threads: throughput ratio {:.2} (target {}, met: {}).\n",
            e["members"],
            e["scene"].as_str().unwrap_or(""),
            e["throughput_ratio"].as_f64().unwrap_or(f64::NAN),
            e["target_ratio"],
            e["meets_target"]
        );
    }
    // cross-checks
    let xc = dir.join("crosscheck");
    if xc.is_dir() {
        md.push_str("## Cross-check against LAMMPS (`drift crosscheck`)\n\n");
        md.push_str("See [crosscheck/](crosscheck/) for the JSON, the position-difference figures and the full tables.\n\n");
        let mut names: Vec<PathBuf> = std::fs::read_dir(&xc)
            .map(|r| {
                r.filter_map(|x| x.ok().map(|x| x.path()))
                    .filter(|p| p.join("crosscheck.json").exists())
                    .collect()
            })
            .unwrap_or_default();
        names.sort();
        for n in names {
            let label = n
                .file_name()
                .map(|s| s.to_string_lossy().to_string())
                .unwrap_or_default();
            let _ = writeln!(md, "- [{label}](crosscheck/{label}/): ![position difference](crosscheck/{label}/position_diff.png)");
        }
        md.push('\n');
    }
    md.push_str("## Other results\n\n");
    let mut others: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|r| {
            r.filter_map(|x| x.ok().map(|x| x.path()))
                .filter(|p| p.is_dir())
                .collect()
        })
        .unwrap_or_default();
    others.sort();
    for o in others {
        let label = o
            .file_name()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        // the quick default is left out; the claims on other readings and geometries are in the
        // claims tables
        if Some(label.as_str()) == quick_dir_name()
            || VARIANT_DIRS.iter().any(|&(sub, _)| sub == label)
        {
            continue;
        }
        let is_claim = read_json(&o.join("summary.json"))
            .is_some_and(|s| s["claim"].is_string() && s["verdict"].is_string());
        if is_claim {
            continue;
        }
        let doc = if o.join("README.md").exists() {
            format!("[{label}/README.md]({label}/README.md)")
        } else {
            format!("[{label}/]({label}/)")
        };
        let _ = writeln!(md, "- `{label}`: {doc}");
    }
    md.push('\n');
    md.push_str("## Assumptions and deviations from the paper (whole project)\n\n");
    for a in PROJECT_ASSUMPTIONS {
        let _ = writeln!(md, "- {a}");
    }
    let map = crate::study::verdicts_v2::regime_map::RegimeMap::read(dir)?;
    let md = crate::study::verdicts_v2::splice_page(
        &md,
        &crate::study::verdicts_v2::summary_page(&v2, map.as_ref()),
    );
    let out = dir.join("README.md");
    crate::util::fs::write_atomic(&out, md.as_bytes())?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sweeps_time_is_its_own_wall_time_else_the_sum_of_its_runs() {
        let one_go = serde_json::json!({"wall_seconds": 0.1,
            "metrics": {"sweep_timing": {"wall_seconds": 812.25}, "run_seconds_total": 1600.0}});
        assert_eq!(sweep_seconds(&one_go), "812.2");
        // a merge from records: its own 0.1 s is not the sweep's time
        let merged = serde_json::json!({"wall_seconds": 0.1,
            "metrics": {"sweep_timing": null, "run_seconds_total": 4300.4}});
        assert_eq!(sweep_seconds(&merged), "run s 4300");
        let bare = serde_json::json!({"wall_seconds": 2.0, "metrics": {}});
        assert_eq!(sweep_seconds(&bare), "2.0");
        assert_eq!(sweep_seconds(&serde_json::json!({})), "-");
    }

    #[test]
    fn the_report_lists_claims_and_leaves_out_the_quick_results() {
        let dir = std::env::temp_dir().join(format!("gd-report-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let summary = serde_json::json!({"claim": "claim_x", "statement": "a | b", "verdict": "reproduced",
            "runs": 3, "wall_seconds": 2.0,
            "metrics": {"checks": [{"name": "c", "verdict": "reproduced", "value": 0.5, "criterion": "k"}]}});
        for d in ["claim_x", "quick/claim_x"] {
            crate::util::fs::write_json_atomic(&dir.join(d).join("summary.json"), &summary)
                .expect("summary");
        }
        std::fs::create_dir_all(dir.join("packings")).expect("dir");
        let md = std::fs::read_to_string(write_report(&dir).expect("report")).expect("README");
        assert!(md.contains(
            "| [claim_x](claim_x/) | a / b | **-** | reproduced | 1/1 reproduced | 3 | 2.0 |"
        ));
        assert!(md.contains("- `c`: **reproduced** (value 0.5000): k"));
        assert!(md.contains("- `packings`: [packings/](packings/)"));
        assert!(!md.contains("quick"), "{md}");
        // every claim of the registry is listed, a missing result as not run
        // (claim_robustness is not a paper claim: its table is in the reproduction summary)
        for c in CLAIMS.iter().filter(|c| c.binary != "claim_robustness") {
            assert!(md.contains(&format!("| `{}` |", c.binary)), "{}", c.binary);
        }
        assert!(md.contains("**not run** | no committed full-size result"));
        // an ordered claim from another reading is flagged stale
        let stale = serde_json::json!({"claim": "claim_mirror", "statement": "s", "verdict": "reproduced",
            "runs": 1, "wall_seconds": 1.0, "metrics": {"reading": "no_such-reading", "checks": []}});
        crate::util::fs::write_json_atomic(&dir.join("claim_mirror/summary.json"), &stale)
            .expect("summary");
        let md = std::fs::read_to_string(write_report(&dir).expect("report")).expect("README");
        assert!(
            md.contains("**stale**: ran reading `no_such-reading`"),
            "{md}"
        );
        // claim_scaling keeps its reading under metrics.ordered: current, not stale
        let default = crate::study::claims::layouts::DEFAULT_READING;
        let scaling = serde_json::json!({"claim": "claim_scaling", "statement": "s", "verdict": "inconclusive",
            "runs": 1, "wall_seconds": 1.0, "metrics": {"ordered": {"reading": default}, "checks": []}});
        crate::util::fs::write_json_atomic(&dir.join("claim_scaling/summary.json"), &scaling)
            .expect("summary");
        let md = std::fs::read_to_string(write_report(&dir).expect("report")).expect("README");
        assert!(md.contains(&format!("reading `{default}`")), "{md}");
        assert_eq!(md.matches("**stale**").count(), 1, "{md}");
        // a run on another reading or geometry: its summary written, the report regenerated
        let with_variant = |rel: &str, summary: serde_json::Value| {
            crate::util::fs::write_json_atomic(&dir.join(rel).join("summary.json"), &summary)
                .expect("summary");
            std::fs::read_to_string(write_report(&dir).expect("report")).expect("README")
        };
        // a run on another reading is a row of its own in both tables, linked to its directory
        let md = with_variant(
            "readings/r1/claim_mirror",
            serde_json::json!({"claim": "claim_mirror", "statement": "s", "verdict": "inconclusive",
                "runs": 2, "wall_seconds": 1.0, "metrics": {"reading": "r1", "checks": []}}),
        );
        assert!(
            md.contains("the same, on reading `r1` | **inconclusive** | [readings/r1/claim_mirror/](readings/r1/claim_mirror/) |"),
            "{md}"
        );
        assert!(
            md.contains("| [readings/r1/claim_mirror](readings/r1/claim_mirror/) | s | **-** | inconclusive | 0/0 reproduced | 2 |"),
            "{md}"
        );
        assert!(!md.contains("- `readings`"), "{md}");
        let md = with_variant(
            "geometries/g1/claim_cylinder",
            serde_json::json!({"claim": "claim_cylinder", "statement": "c", "verdict": "reproduced",
                "runs": 4, "wall_seconds": 1.0, "metrics": {"geometry": "g1", "checks": []}}),
        );
        assert!(
            md.contains("the same, on geometry `g1` | **reproduced** | [geometries/g1/claim_cylinder/](geometries/g1/claim_cylinder/) |"),
            "{md}"
        );
        assert!(!md.contains("- `geometries`"), "{md}");
        let md = with_variant(
            "ordered_gamma/1.25/claim_scaling",
            serde_json::json!({"claim": "claim_scaling", "statement": "z", "verdict": "inconclusive",
                "runs": 3, "wall_seconds": 1.0, "metrics": {"checks": []}}),
        );
        assert!(
            md.contains("the same, on ordered Gamma `1.25` | **inconclusive** | [ordered_gamma/1.25/claim_scaling/](ordered_gamma/1.25/claim_scaling/) |"),
            "{md}"
        );
        assert!(!md.contains("- `ordered_gamma`"), "{md}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
