//! `claim_robustness` itself: the decision, the summary, the README, the figure, the ratchet's noise sensitivity and `--help`.

use super::*;

// ---------------------------------------------------------------- the claim

/// The claim's name: the binary and its report directory.
pub const CLAIM: &str = crate::study::claims::ROBUSTNESS.binary;

/// The rule, as the summary states it.
pub const RULE: &str = "per check: robust when every variant keeps the base verdict (the claim's own runs); \
    not_robust when some variant reaches the opposite decided verdict (named); inconclusive when the base \
    verdict is inconclusive or some variant no longer decides (named); per claim: not_robust if any of its \
    checks is, else inconclusive if any is, else robust";

pub(crate) fn fmt_num(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.3}")
    } else {
        "-".into()
    }
}

/// `claim_robustness`: run (or resume, or merge) the table, decide every row by [`decide`],
/// write `summary.json`, `README.md`, `table.csv` and `robustness.png` into
/// [`crate::study::claims::harness::SweepConfig::report_dir`]`("claim_robustness")`. `None` after a shard
/// slice.
pub fn claim(
    cfg: &crate::study::claims::harness::SweepConfig,
    started: std::time::Instant,
) -> Result<Option<Verdict>, StudyError> {
    use crate::verdict::ClaimReport;
    use serde_json::json;
    let base = crate::study::claims::layouts::reading(cfg.reading.as_deref()).map_err(|m| {
        StudyError::Invalid {
            what: "--reading".into(),
            message: m,
        }
    })?;
    let Some(out) = run(cfg, base)? else {
        return Ok(None);
    };
    let dir = cfg.report_dir(CLAIM);
    std::fs::create_dir_all(&dir).map_err(|e| StudyError::io("create", &dir, e))?;
    let rp = kind_plan(cfg, Kind::Random)?;
    let op = kind_plan(cfg, Kind::Ordered)?;
    // the estimate of --full from the costs measured here
    let full = full_plan_seconds(cfg, base)?;
    let (est, est_base) = estimate(&full, &out.costs);
    let full_runs = full.len();
    let full_base_runs = full.iter().filter(|m| m.1 == Variant::Base).count();
    // checks: one per row
    let mut checks = Vec::new();
    for (r, (k, d)) in out.rows.iter().zip(&out.decisions) {
        let cells: Vec<&Cell> = out
            .cells
            .iter()
            .filter(|c| c.check == k.name() && c.claim == k.claim())
            .collect();
        checks.push(Check {
            name: format!("{}/{}", k.claim(), k.name()),
            statement: format!(
                "{}'s check {} keeps its verdict under the choices the paper does not fix ({})",
                k.claim(),
                k.name(),
                r.variants
                    .iter()
                    .filter(|v| **v != Variant::Base)
                    .map(|v| v.name())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            criterion: RULE.into(),
            verdict: d.robustness.verdict(),
            value: d.flipped.len() as f64,
            details: json!({"robustness": d.robustness.as_str(), "base": d.base,
                "flipped": d.flipped, "undecided": d.undecided,
                "families": r.families, "gammas": r.gammas,
                "cells": cells.iter().map(|c| json!({"variant": c.variant, "verdict": c.verdict,
                    "value": c.value, "numbers": c.numbers, "runs": c.runs,
                    "core_seconds": c.core_seconds})).collect::<Vec<_>>()}),
        });
    }
    let mut claims: Vec<&str> = out.rows.iter().map(|r| r.check.claim()).collect();
    claims.dedup();
    let per_claim: Vec<(String, Robustness)> = claims
        .iter()
        .map(|c| {
            let rs: Vec<Robustness> = out
                .decisions
                .iter()
                .filter(|(k, _)| k.claim() == *c)
                .map(|(_, d)| d.robustness)
                .collect();
            (c.to_string(), combine(&rs))
        })
        .collect();
    // table.csv
    let rows_csv: Vec<Vec<String>> = out
        .cells
        .iter()
        .map(|c| {
            vec![
                c.claim.clone(),
                c.check.clone(),
                c.variant.clone(),
                c.verdict.as_str().into(),
                c.value.to_string(),
                c.runs.to_string(),
                format!("{:.1}", c.core_seconds),
                format!("{:.1}", c.simulated_seconds),
                c.numbers.clone(),
            ]
        })
        .collect();
    crate::util::fs::write_csv_atomic(
        &dir.join("table.csv"),
        &[
            "claim",
            "check",
            "variant",
            "verdict",
            "value",
            "runs",
            "core_seconds",
            "simulated_seconds",
            "key_numbers",
        ],
        &rows_csv,
    )?;
    figure(&dir.join("robustness.png"), &out)?;
    let cpu = crate::study::claims::harness::process_cpu_seconds();
    let wall = started.elapsed().as_secs_f64();
    let metrics = json!({
        "rule": RULE,
        "reading": base.name(),
        "per_claim": per_claim.iter().map(|(c, r)| json!({"claim": c, "robustness": r.as_str()})).collect::<Vec<_>>(),
        "rows": out.rows,
        "cells": out.cells,
        "variant_costs": out.costs,
        "variants": out.rows.iter().flat_map(|r| r.variants.iter().map(|v| (v.name(), v.describe())))
            .collect::<std::collections::BTreeMap<_, _>>(),
        "random_plan": {"seeds": rp.seeds, "timing": rp.timing},
        "ordered_plan": {"seeds": op.seeds, "timing": op.timing, "reading": base.name()},
        "runs_this_invocation": out.ran,
        "runs_reused": out.reused,
        "invocation": {"wall_seconds": wall, "cpu_seconds": cpu,
            "threads": cfg.worker_threads(),
            "load_average": std::fs::read_to_string("/proc/loadavg").ok().map(|s| s.trim().to_string())},
        "full_estimate": {"runs": full_runs, "base_runs": full_base_runs,
            "core_seconds": est, "core_seconds_of_base_runs": est_base,
            "hours_on_2_cores": est / 7200.0,
            "hours_on_2_cores_without_base": (est - est_base) / 7200.0,
            "note": "from the core-seconds per simulated second measured here per variant (unmeasured variants: the base rate times their step ratio); the base runs are the claims' own --full runs, free when those are stored in --runs-dir"},
        "full": cfg.full,
    });
    let body = readme_body(
        &out,
        &per_claim,
        &rp,
        &op,
        base,
        (full_runs, full_base_runs, est, est_base),
        wall,
        cpu,
    );
    let report = ClaimReport {
        claim: CLAIM.into(),
        title: Some(
            "claim_robustness: the verdicts under the choices the paper does not fix".into(),
        ),
        command: format!(
            "cargo run --release --bin {CLAIM}{}",
            if cfg.full { " -- --full" } else { "" }
        ),
        statement: crate::study::claims::ROBUSTNESS.statement.into(),
        criterion: RULE.into(),
        checks,
        metrics,
        runs: out.runs,
        seeds: rp.seeds.clone(),
        scene_hashes: Vec::new(),
        wall_seconds: wall,
        body,
    };
    let summary = report.write(&dir)?;
    println!(
        "{} runs ({} run now, {} reused), wall {:.1} s, CPU {}; --full estimated at {:.0} core-s ({:.2} h on 2 cores; {:.2} h without its {} base runs); wrote {}",
        out.runs,
        out.ran,
        out.reused,
        wall,
        cpu.map_or("-".into(), |c| format!("{c:.0} s")),
        est,
        est / 7200.0,
        (est - est_base) / 7200.0,
        full_base_runs,
        dir.join("summary.json").display()
    );
    Ok(Some(summary.verdict))
}

#[allow(clippy::too_many_arguments)]
pub(crate) fn readme_body(
    out: &Outcome,
    per_claim: &[(String, Robustness)],
    rp: &crate::study::claims::harness::Plan,
    op: &crate::study::claims::harness::Plan,
    base: Candidate,
    est: (usize, usize, f64, f64),
    wall: f64,
    cpu: Option<f64>,
) -> String {
    use crate::util::markdown::table;
    let mut md = format!(
        "Every row re-decides one check of a DEM claim with the claim's own rule on runs under each variant; \
         the base column is the claim's own runs (same keys: stored results are reused). {RULE}.\n\n\
         Random packings: seeds {:?}, per run the scene's settle, {} s transient, {} s measured in {} s blocks. \
         Ordered layouts (reading `{}`): seeds {:?}, {} s transient, {} s measured. {} runs ({} run now, {} reused); \
         this invocation took {:.0} s wall, {} CPU.\n\n",
        rp.seeds,
        rp.timing.transient,
        rp.timing.measure,
        rp.timing.block,
        base.name(),
        op.seeds,
        op.timing.transient,
        op.timing.measure,
        out.runs,
        out.ran,
        out.reused,
        wall,
        cpu.map_or("-".into(), |c| format!("{c:.0} s"))
    );
    md.push_str("## Robustness\n\n");
    md.push_str(&table(
        &[
            "claim",
            "check",
            "base verdict",
            "robustness",
            "flipped by",
            "no longer decided under",
        ],
        out.decisions.iter().enumerate().map(|(i, (k, d))| {
            // one anchor per claim (its first row), which the claims' READMEs link
            let first = out.decisions[..i]
                .iter()
                .all(|(j, _)| j.claim() != k.claim());
            vec![
                if first {
                    format!("<a id=\"{}\"></a>{}", k.claim(), k.claim())
                } else {
                    k.claim().to_string()
                },
                format!("`{}`", k.name()),
                d.base.as_str().to_string(),
                format!("**{}**", d.robustness.as_str()),
                d.flipped.join(", "),
                d.undecided.join(", "),
            ]
        }),
    ));
    md.push_str("\nPer claim (over the checks above): ");
    md.push_str(
        &per_claim
            .iter()
            .map(|(c, r)| format!("{c} **{}**", r.as_str()))
            .collect::<Vec<_>>()
            .join(", "),
    );
    md.push_str(".\n\n## Claim x variant\n\n");
    md.push_str(&table(
        &[
            "claim",
            "check",
            "variant",
            "verdict",
            "value",
            "key numbers (mm/s, mm^2/s^2; ± one se)",
            "runs",
            "core-s",
        ],
        out.cells.iter().map(|c| {
            vec![
                c.claim.clone(),
                format!("`{}`", c.check),
                c.variant.clone(),
                c.verdict.as_str().to_string(),
                fmt_num(c.value),
                c.numbers.clone(),
                c.runs.to_string(),
                format!("{:.0}", c.core_seconds),
            ]
        }),
    ));
    md.push_str("\n![robustness.png](robustness.png)\n\n*Each check's value per variant (numbered as in the legend), with the check's pass and fail thresholds (dashed).*\n\n## Variants and their cost\n\n");
    let mut descr: Vec<(Kind, Variant)> = Vec::new();
    for r in &out.rows {
        for v in &r.variants {
            if !descr.contains(&(r.check.kind(), *v)) {
                descr.push((r.check.kind(), *v));
            }
        }
    }
    md.push_str(&table(
        &[
            "packings",
            "variant",
            "what changes",
            "runs",
            "core-s",
            "core-s per simulated s",
            "x base",
        ],
        descr.iter().map(|(k, v)| {
            let c = out
                .costs
                .iter()
                .find(|c| c.kind == *k && c.variant == v.name());
            vec![
                format!("{k:?}").to_lowercase(),
                v.name(),
                v.describe(),
                c.map_or("-".into(), |c| {
                    if c.cpu_timed_runs == c.runs {
                        c.runs.to_string()
                    } else {
                        format!(
                            "{} ({} timed by wall clock)",
                            c.runs,
                            c.runs - c.cpu_timed_runs
                        )
                    }
                }),
                c.map_or("-".into(), |c| format!("{:.0}", c.core_seconds)),
                c.map_or("-".into(), |c| format!("{:.3}", c.rate)),
                c.map_or("-".into(), |c| format!("{:.2}", c.relative)),
            ]
        }),
    ));
    md.push_str(&format!(
        "\nCore-seconds are the CPU seconds of the thread of each run (one thread per run; a stored result \
         without a recorded CPU time counts with its wall time). `--full`: {} runs, estimated from these rates at {:.0} core-s, \
         {:.2} h on 2 cores; {} of them are base runs ({:.0} core-s), the claims' own `--full` runs, free when \
         those are stored: {:.2} h without them.\n\nThe ratchet's noise sensitivity (beside claim_ratchet's \
         pre-registered check, which it leaves as it is): [ratchet_noise.md](ratchet_noise.md).\n",
        est.0,
        est.2,
        est.2 / 7200.0,
        est.1,
        est.3,
        (est.2 - est.3) / 7200.0
    ));
    md
}

/// `robustness.png`: one panel per row, the check's value against the variant's number.
pub(crate) fn figure(path: &std::path::Path, out: &Outcome) -> Result<(), StudyError> {
    use crate::util::plot::{save_panels_png, Figure, Series};
    let mut panels = Vec::new();
    for r in &out.rows {
        let mut fig = Figure::new(
            format!("{} / {}", r.check.claim(), r.check.name()),
            "variant",
            "value of the check",
        );
        fig.h_lines.extend(r.check.thresholds());
        for (i, v) in r.variants.iter().enumerate() {
            let Some(c) = out
                .cells
                .iter()
                .find(|c| c.check == r.check.name() && c.variant == v.name())
            else {
                continue;
            };
            let pts = if c.value.is_finite() {
                vec![(i as f64 + 1.0, c.value)]
            } else {
                Vec::new()
            };
            fig = fig.with(Series::scatter(
                format!(
                    "{}: {} ({}{})",
                    i + 1,
                    v.name(),
                    c.verdict.as_str(),
                    if c.value.is_finite() {
                        ""
                    } else {
                        ", no value"
                    }
                ),
                pts,
            ));
        }
        fig.x_range = Some((0.5, r.variants.len() as f64 + 0.5));
        // room above the points for the legend
        let vals: Vec<f64> = out
            .cells
            .iter()
            .filter(|c| c.check == r.check.name() && c.value.is_finite())
            .map(|c| c.value)
            .chain(r.check.thresholds())
            .collect();
        let hi = vals.iter().cloned().fold(0.0, f64::max);
        let lo = vals.iter().cloned().fold(0.0, f64::min);
        fig.y_range = Some((lo, lo + 1.6 * (hi - lo).max(1e-9)));
        panels.push(fig);
    }
    let cols = panels.len().clamp(1, 3);
    let rows = panels.len().div_ceil(cols).max(1) as u32;
    save_panels_png(&panels, cols, path, 600 * cols as u32, 450 * rows)?;
    Ok(())
}

/// The ratchet's noise sensitivity ([`crate::ratchet::noise`]) with claim_ratchet's
/// parameters: `ratchet_noise.json/.csv/.png/.md` beside the summary.
pub fn ratchet_noise(cfg: &crate::study::claims::harness::SweepConfig) -> Result<(), StudyError> {
    use crate::ratchet::{noise, report};
    let started = std::time::Instant::now();
    let loaded =
        report::load(None, &Default::default()).map_err(|e| StudyError::Claim(e.to_string()))?;
    let mut spec = if cfg.full {
        noise::NoiseSpec::full()
    } else {
        noise::NoiseSpec::quick()
    };
    spec.a_values = loaded.spec.a_values.clone();
    let eps: Vec<f64> = loaded
        .spec
        .epsilons
        .iter()
        .copied()
        .filter(|e| *e != 0.0)
        .collect();
    if cfg.full {
        spec.epsilons = eps;
    } else {
        spec.epsilons = eps.into_iter().filter(|e| *e > 0.0).take(1).collect();
    }
    eprintln!(
        "claim_robustness: the ratchet's noise sensitivity (eps {:?}, {} A_x + {} across the onset, D = 0 and {:?})",
        spec.epsilons,
        spec.a_values.len(),
        spec.fine_count,
        spec.d_ladder
    );
    let r = noise::run(&loaded.file.model, &loaded.file.run, &spec);
    let dir = cfg.report_dir(CLAIM);
    noise::write(&dir, &r)?;
    // the committed value of the pre-registered check, for the table
    let committed =
        std::fs::read_to_string(std::path::Path::new(report::DEFAULT_OUT).join("summary.json"))
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .and_then(|v| {
                v["metrics"]["checks"].as_array().and_then(|cs| {
                    cs.iter()
                        .find(|c| c["name"] == "noise_close_to_deterministic")
                        .and_then(|c| c["value"].as_f64())
                })
            });
    let md = format!(
        "# claim_robustness: the ratchet's noise sensitivity\n\nGenerated by `{}`; {} runs in {:.0} s wall.\n\n{}",
        if cfg.full { "cargo run --release --bin claim_robustness -- --full" } else { "cargo run --release --bin claim_robustness" },
        r.runs,
        started.elapsed().as_secs_f64(),
        r.markdown(committed)
    );
    crate::util::fs::write_atomic(&dir.join("ratchet_noise.md"), md.as_bytes())?;
    println!(
        "claim_robustness: ratchet noise sensitivity ({} runs, {:.0} s) in {}",
        r.runs,
        started.elapsed().as_secs_f64(),
        dir.join("ratchet_noise.md").display()
    );
    Ok(())
}

/// The rows of a plan for `--help`: per row the check, its families and Gamma grid, and the
/// variants.
pub(crate) fn rows_help(rows: &[Row]) -> String {
    rows.iter()
        .map(|r| {
            format!(
                "- {} ({}): {} at Gamma {}: {}",
                r.check.name(),
                r.check.claim(),
                r.families.join(", "),
                crate::study::claims::harness::gammas_text(&r.gammas),
                r.variants
                    .iter()
                    .map(|v| v.name())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// `claim_robustness --help`: the rule, the variants and rows of both plans, the measured cost.
pub fn help() -> String {
    let base =
        crate::study::claims::layouts::reading(None).expect("the default reading is a candidate");
    let mut described: Vec<(String, String)> = Vec::new();
    for r in quick_rows().iter().chain(full_rows(base).iter()) {
        for v in &r.variants {
            if !described.iter().any(|d| d.0 == v.name()) {
                described.push((v.name(), v.describe()));
            }
        }
    }
    format!(
        "Re-decides key checks of the claims with their own rules on runs under variants of the choices the \
         paper does not fix (the base runs are the claims' own, found under the same keys). Rule: {RULE}.\n\n\
         The variants:\n{}\n\nDefault (the issue's priorities at the claims' quick windows):\n{}\n\n--full:\n{}\n\n\
         --gammas replaces every row's grid. Measured: the default 510 CPU-s for its DEM runs plus 28 CPU-s for the \
         ratchet part (about 4.5 min on 2 free cores, 24 min wall on a 2-core machine shared at load 9); --full 420 \
         runs, 5141 CPU-s, 0.71 h on 2 cores (0.65 h when the claims' own --full base runs are stored in \
         --runs-dir; report/claim_robustness/), plus about 90 CPU-s for the ratchet part; a job array: \
         experiments/slurm/claim_robustness.sh. The ratchet's noise sensitivity (granular_drift::ratchet::noise; \
         claim_ratchet's pre-registered verdict is left as it is; --no-ratchet skips it): the D = 0 curve with the \
         same integrator as D > 0, a ladder of D, a finer A_x grid across the observed onset of the D = 0 drift, \
         and the SNR distance with and without that window. Runs are shared with the claims in --runs-dir/{{{}}}; \
         --shard k/n and --merge split a sweep over a job array.",
        described
            .iter()
            .map(|(n, d)| format!("- {n}: {d}"))
            .collect::<Vec<_>>()
            .join("\n"),
        rows_help(&quick_rows()),
        rows_help(&full_rows(base)),
        crate::study::claims::ROBUSTNESS.runs_dirs.join(",")
    )
}

/// [`claim`], then (when `ratchet` and the summary was written) [`ratchet_noise`]: what
/// `claim_robustness` runs. `None` after a shard slice.
pub fn claim_with_ratchet(
    cfg: &crate::study::claims::harness::SweepConfig,
    started: std::time::Instant,
    ratchet: bool,
) -> Result<Option<Verdict>, StudyError> {
    let v = claim(cfg, started)?;
    if v.is_some() && ratchet {
        ratchet_noise(cfg)?;
    }
    Ok(v)
}
