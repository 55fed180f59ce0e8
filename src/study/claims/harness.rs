//! Command line and sweep driver shared by `claim_symmetry`, `claim_mirror` and
//! `claim_fluidization`.
//!
//! Each run's result is kept in `<runs-dir>/<family>/<key>.json` (see [`crate::study::sweep`]): a
//! sweep that is interrupted (Ctrl-C, crash, time limit) and restarted runs only the members
//! that have no result yet, and two claims that need the same run (same scene, `Gamma`, seed,
//! windows) share it. `--shard k/n` runs one slice for a cluster job array and writes no
//! summary; `--merge` collects all slices and writes it.

use super::{DemRun, Point, Probes, RunResult, Timing};
use crate::scene::Scene;
use crate::study::experiment::{self, Check, Summary, Verdict};
use crate::study::sweep::{self, Shard, SweepOptions};
use crate::util::plot::{save_png, Figure, Series};
use serde_json::json;
use std::path::{Path, PathBuf};

/// Options shared by the DEM claim binaries.
#[derive(clap::Args, Debug, Clone)]
pub struct SweepArgs {
    /// Run the paper's size instead of the quick default (see the binary's description).
    #[arg(long)]
    pub full: bool,
    /// Override the Gamma grid, comma-separated (e.g. 0.7,0.9,1.0).
    #[arg(long, value_delimiter = ',')]
    pub gammas: Option<Vec<f64>>,
    /// Override the number of realizations (seeds first-seed, first-seed + 1, ...).
    #[arg(long)]
    pub seeds: Option<usize>,
    /// First seed of the realizations.
    #[arg(long, default_value_t = 1)]
    pub first_seed: u64,
    /// Override the measured time per run, simulated seconds (after the transient).
    #[arg(long)]
    pub time: Option<f64>,
    /// Override the discarded transient per run, simulated seconds.
    #[arg(long)]
    pub transient: Option<f64>,
    /// Override the block length of the block averages, s.
    #[arg(long)]
    pub block: Option<f64>,
    /// Runs in parallel (0: one per core). Results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Run only slice k of n (0-based, e.g. 3/8) and write no summary; then --merge.
    #[arg(long)]
    pub shard: Option<String>,
    /// Collect the results of all slices (run nothing) and write the summary.
    #[arg(long, conflicts_with = "shard")]
    pub merge: bool,
    /// Directory of the per-run results (resume and sharing between claims).
    #[arg(long, default_value = "target/claim-runs")]
    pub runs_dir: PathBuf,
    /// Report root; the claim writes report/<claim>/.
    #[arg(long, default_value = "report")]
    pub report: PathBuf,
    /// Directory of the scene files.
    #[arg(long, default_value = "experiments/scenes")]
    pub scenes: PathBuf,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Re-run N of the finished runs (evenly spread over the sweep) and check that they give
    /// the stored results bit for bit (wall time aside), e.g. after an engine change; exits
    /// with an error naming any run that differs.
    #[arg(long, default_value_t = 0)]
    pub verify: usize,
}

/// What a sweep covers.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub gammas: Vec<f64>,
    pub seeds: Vec<u64>,
    pub timing: Timing,
}

/// A claim's default and `--full` plans, before the command line's overrides.
#[derive(Debug, Clone)]
pub struct Sizes {
    pub gammas: Vec<f64>,
    pub seeds: usize,
    pub timing: Timing,
    pub full_gammas: Vec<f64>,
    pub full_seeds: usize,
    pub full_timing: Timing,
}

impl SweepArgs {
    /// The plan after `--full` and the overrides, validated.
    pub fn plan(&self, s: &Sizes) -> Result<Plan, String> {
        let (g, n, mut t) = if self.full {
            (s.full_gammas.clone(), s.full_seeds, s.full_timing)
        } else {
            (s.gammas.clone(), s.seeds, s.timing)
        };
        let gammas = self.gammas.clone().unwrap_or(g);
        if gammas.is_empty() {
            return Err("--gammas: give at least one value".into());
        }
        for &x in &gammas {
            if !(0.0..=100.0).contains(&x) {
                return Err(format!("--gammas: {x} is outside [0, 100]"));
            }
        }
        let n = self.seeds.unwrap_or(n);
        if n == 0 {
            return Err("--seeds 0: need at least one realization".into());
        }
        if let Some(v) = self.time {
            t.measure = v;
        }
        if let Some(v) = self.transient {
            t.transient = v;
        }
        if let Some(v) = self.block {
            t.block = v;
        }
        if !(t.block > 0.0 && t.measure >= 2.0 * t.block && t.transient >= 0.0) {
            return Err(format!(
                "--time {} / --block {} / --transient {}: need block > 0, time >= 2 blocks, transient >= 0",
                t.measure, t.block, t.transient
            ));
        }
        Ok(Plan {
            gammas,
            seeds: (0..n as u64).map(|i| self.first_seed + i).collect(),
            timing: t,
        })
    }

    /// Load `<scenes>/<name>.toml`, validated.
    pub fn scene(&self, name: &str) -> Result<Scene, String> {
        let p = self.scenes.join(format!("{name}.toml"));
        if !p.exists() {
            return Err(format!(
                "{}: scene file not found (run from the repository root or pass --scenes DIR)",
                p.display()
            ));
        }
        crate::scene::load_scene(&p).map_err(|e| e.to_string())
    }
}

/// The members of a sweep: every `(family, Gamma, seed)` in that order, each measuring what
/// `probes(Gamma)` asks for.
pub fn members(
    families: &[(String, Scene)],
    plan: &Plan,
    probes: impl Fn(f64) -> Probes,
) -> Result<Vec<DemRun>, String> {
    let mut out = Vec::new();
    for (label, scene) in families {
        for &g in &plan.gammas {
            for &s in &plan.seeds {
                out.push(DemRun::new(label, scene, g, s, plan.timing, probes(g))?);
            }
        }
    }
    Ok(out)
}

/// What [`run`] did.
pub enum Outcome {
    /// A `--shard` slice finished; nothing to decide yet.
    Shard {
        ran: usize,
        reused: usize,
        members: usize,
    },
    /// All results are available, in member order.
    Complete {
        results: Vec<RunResult>,
        ran: usize,
        reused: usize,
    },
}

/// Re-run `n` members spread evenly over `members` and compare with `results` (same order).
pub fn verify(members: &[DemRun], results: &[RunResult], n: usize) -> Result<usize, String> {
    let n = n.min(members.len());
    let picks: Vec<usize> = (0..n).map(|k| k * members.len() / n.max(1)).collect();
    let checked: Vec<Result<(), String>> = {
        use rayon::prelude::*;
        picks
            .par_iter()
            .map(|&i| {
                let again = members[i].execute()?;
                let stored = &results[i];
                let same = RunResult {
                    wall_seconds: stored.wall_seconds,
                    ..again
                } == *stored;
                if same {
                    Ok(())
                } else {
                    Err(members[i].key().to_string())
                }
            })
            .collect()
    };
    let bad: Vec<String> = checked.into_iter().filter_map(|r| r.err()).collect();
    if bad.is_empty() {
        Ok(n)
    } else {
        Err(format!(
            "--verify: {} of {n} re-run members differ from their stored results: {}",
            bad.len(),
            bad.join(", ")
        ))
    }
}

/// Run (or merge) the sweep in `<runs-dir>/<family_dir>`; with `--verify N`, re-run `N` of the
/// finished members and compare.
pub fn run(members: &[DemRun], args: &SweepArgs, family_dir: &str) -> Result<Outcome, String> {
    let out = run_sweep(members, args, family_dir)?;
    if let (Outcome::Complete { results, .. }, true) = (&out, args.verify > 0) {
        let n = verify(members, results, args.verify)?;
        eprintln!("--verify: {n} re-run members match their stored results bit for bit");
    }
    Ok(out)
}

fn run_sweep(members: &[DemRun], args: &SweepArgs, family_dir: &str) -> Result<Outcome, String> {
    let dir = args.runs_dir.join(family_dir);
    if args.merge {
        let all = sweep::merge(members, &dir)?;
        return Ok(Outcome::Complete {
            results: all.into_iter().map(|d| d.2).collect(),
            ran: 0,
            reused: members.len(),
        });
    }
    let shard = match &args.shard {
        Some(s) => Shard::parse(s)?,
        None => Shard::ALL,
    };
    let threads = if args.threads == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        args.threads
    };
    let opts = SweepOptions {
        dir,
        shard,
        threads,
        progress: !args.quiet,
    };
    let (done, stats) = sweep::run_members(members, &opts)?;
    if shard != Shard::ALL {
        return Ok(Outcome::Shard {
            ran: stats.ran,
            reused: stats.reused,
            members: stats.members,
        });
    }
    Ok(Outcome::Complete {
        results: done.into_iter().map(|d| d.2).collect(),
        ran: stats.ran,
        reused: stats.reused,
    })
}

/// `report/<claim>/points.csv`: one row per family and `Gamma`.
pub fn write_points_csv(path: &Path, points: &[Point]) -> Result<(), String> {
    let rows: Vec<Vec<String>> = points
        .iter()
        .map(|p| {
            vec![
                p.label.clone(),
                p.gamma.to_string(),
                p.n.to_string(),
                p.mean.to_string(),
                p.se.to_string(),
                p.se_spread.to_string(),
                p.se_blocks.to_string(),
                p.spread.to_string(),
                p.z().to_string(),
                p.var_mean.to_string(),
                p.var_spread.to_string(),
                p.runs_significant.to_string(),
                p.runs_significant_positive.to_string(),
            ]
        })
        .collect();
    crate::util::fs::write_csv_atomic(
        path,
        &[
            "family",
            "gamma",
            "runs",
            "vx_mean_m_per_s",
            "vx_se",
            "vx_se_spread",
            "vx_se_blocks",
            "vx_spread_over_runs",
            "z",
            "vx_var_mean_m2_per_s2",
            "vx_var_spread_over_runs",
            "runs_significant",
            "runs_significant_positive",
        ],
        &rows,
    )
    .map_err(|e| e.to_string())
}

/// `report/<claim>/runs.csv`: one row per run.
pub fn write_runs_csv(path: &Path, runs: &[RunResult]) -> Result<(), String> {
    let rows: Vec<Vec<String>> = runs
        .iter()
        .map(|r| {
            vec![
                r.label.clone(),
                r.gamma.to_string(),
                r.seed.to_string(),
                r.vx_mean.to_string(),
                r.vx_se.to_string(),
                r.vx_var.to_string(),
                r.vx_var_se.to_string(),
                r.grain_stats
                    .as_ref()
                    .map_or(String::new(), |g| g.coherence.to_string()),
                r.measured.to_string(),
                r.block.to_string(),
                format!("{:.2}", r.wall_seconds),
            ]
        })
        .collect();
    crate::util::fs::write_csv_atomic(
        path,
        &[
            "family",
            "gamma",
            "seed",
            "vx_mean_m_per_s",
            "vx_se_blocks",
            "vx_var_m2_per_s2",
            "vx_var_se",
            "coherence_over_rmin",
            "measured_s",
            "block_s",
            "wall_seconds",
        ],
        &rows,
    )
    .map_err(|e| e.to_string())
}

/// `<V_x^CM>` (mm/s) against `Gamma` with standard-error bars, one series per family, only
/// the points with `lo <= Gamma <= hi`.
pub fn drift_figure(title: &str, points: &[Point], families: &[&str], lo: f64, hi: f64) -> Figure {
    let mut fig = Figure::new(title, "Gamma", "<Vx_cm> (mm/s)");
    fig.h_lines.push(0.0);
    for f in families {
        let mut sel: Vec<&Point> = points
            .iter()
            .filter(|p| p.label == *f && p.gamma >= lo && p.gamma <= hi)
            .collect();
        sel.sort_by(|a, b| a.gamma.total_cmp(&b.gamma));
        if sel.is_empty() {
            continue;
        }
        fig = fig.with(
            Series::line_scatter(
                f.to_uppercase(),
                sel.iter().map(|p| (p.gamma, p.mean * 1e3)).collect(),
            )
            .with_y_err(sel.iter().map(|p| p.se * 1e3).collect()),
        );
    }
    fig
}

/// Save a figure as `dir/name` (900 x 600).
pub fn save(fig: &Figure, dir: &Path, name: &str) -> Result<PathBuf, String> {
    let p = dir.join(name);
    save_png(fig, &p, 900, 600).map_err(|e| e.to_string())?;
    Ok(p)
}

/// Everything a claim's summary needs besides its checks.
pub struct Finish<'a> {
    pub claim: &'a str,
    pub statement: &'a str,
    pub criterion: &'a str,
    pub checks: Vec<Check>,
    pub metrics: serde_json::Value,
    pub assumptions: Vec<String>,
    pub results: &'a [RunResult],
    pub plan: &'a Plan,
    pub scenes: &'a [(String, Scene)],
    pub started: std::time::Instant,
    pub ran: usize,
    pub reused: usize,
    /// Figures of `report/<claim>/`: file name and caption.
    pub figures: Vec<(String, String)>,
    /// Markdown tables of the numbers behind the checks.
    pub tables: String,
}

/// A Markdown table of points: family, `Gamma`, `<V_x^CM>` +- se (mm/s), `z`, runs.
pub fn points_table(points: &[Point]) -> String {
    let mut s = String::from(
        "| family | Gamma | <Vx_cm> (mm/s) | se (mm/s) | z = abs(mean)/se | sigma^2(Vx_cm) (mm^2/s^2) | runs | runs drifting on their own (+x / -x) |\n|---|---|---|---|---|---|---|---|\n",
    );
    for p in points {
        s.push_str(&format!(
            "| {} | {} | {:.4} | {:.4} | {:.1} | {:.3} | {} | {} ({} / {}) |\n",
            p.label.to_uppercase(),
            p.gamma,
            p.mean * 1e3,
            p.se * 1e3,
            p.z(),
            p.var_mean * 1e6,
            p.n,
            p.runs_significant,
            p.runs_significant_positive,
            p.runs_significant - p.runs_significant_positive
        ));
    }
    s
}

/// `report/<claim>/README.md`: verdicts, criteria, figures, tables, assumptions, and the
/// hand-written `discussion.md` of the same directory if there is one (regenerating the README
/// keeps it).
fn write_readme(dir: &Path, f: &Finish, verdict: Verdict, summary: &Summary) -> Result<(), String> {
    let mut md = format!(
        "# {}\n\nGenerated by `cargo run --release --bin {}{}`; do not edit (the discussion below is \
         `discussion.md`).\n\n**Statement** (paper): {}\n\n**Overall verdict: {}** ({})\n\n\
         | check | verdict | value | criterion |\n|---|---|---|---|\n",
        f.claim,
        f.claim,
        if summary.metrics["full"].as_bool() == Some(true) { " -- --full" } else { "" },
        f.statement,
        verdict,
        f.criterion
    );
    for c in &f.checks {
        md.push_str(&format!(
            "| `{}` | **{}** | {:.4} | {} |\n",
            c.name,
            c.verdict,
            c.value,
            c.criterion.replace('|', "\\|")
        ));
    }
    md.push_str(&format!(
        "\n{} runs; Gamma grid {:?}; seeds {:?}; per run {} s transient, {:.3} s measured in blocks of \
         {:.5} s; wall time of this invocation {:.0} s ({} runs run now, {} reused), {:.0} s of run \
         time in all{}.\n\n",
        summary.runs,
        f.plan.gammas,
        f.plan.seeds,
        f.plan.timing.transient,
        f.results.first().map_or(f64::NAN, |r| r.measured),
        f.results.first().map_or(f64::NAN, |r| r.block),
        summary.wall_seconds,
        f.ran,
        f.reused,
        summary.metrics["run_seconds_total"].as_f64().unwrap_or(f64::NAN),
        match summary.metrics["sweep_timing"]["wall_seconds"].as_f64() {
            Some(w) => format!("; the whole sweep, run in one invocation, took {w:.0} s wall"),
            None => String::new(),
        }
    ));
    for (file, caption) in &f.figures {
        md.push_str(&format!("![{caption}]({file})\n\n*{caption}*\n\n"));
    }
    md.push_str(&f.tables);
    md.push_str("\n## Assumptions\n\n");
    for a in &f.assumptions {
        md.push_str(&format!("- {a}\n"));
    }
    if let Ok(d) = std::fs::read_to_string(dir.join("discussion.md")) {
        md.push('\n');
        md.push_str(&d);
    }
    crate::util::fs::write_atomic(&dir.join("README.md"), md.as_bytes()).map_err(|e| e.to_string())
}

/// Process CPU time (user + system) so far, s, from `/proc/self/stat` (Linux; `None`
/// elsewhere).
pub fn process_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name: state is field 3, utime 14, stime 15.
    let rest = stat.rsplit_once(')')?.1;
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let utime: f64 = fields.get(11)?.parse().ok()?;
    let stime: f64 = fields.get(12)?.parse().ok()?;
    // USER_HZ is 100 on every Linux configuration in practice.
    Some((utime + stime) / 100.0)
}

/// How long the whole sweep took when it was computed in one invocation: recorded when this
/// invocation ran every member, otherwise carried over from the claim's previous summary if
/// that one covered the same plan (so reusing finished runs does not lose the figure).
fn sweep_timing(args: &SweepArgs, f: &Finish) -> serde_json::Value {
    let plan = json!({"gammas": f.plan.gammas, "seeds": f.plan.seeds, "timing": f.plan.timing});
    if f.ran == f.results.len() && f.ran > 0 {
        let threads = if args.threads == 0 {
            std::thread::available_parallelism().map_or(1, |n| n.get())
        } else {
            args.threads
        };
        return json!({"plan": plan, "wall_seconds": f.started.elapsed().as_secs_f64(),
            "cpu_seconds": process_cpu_seconds(), "runs": f.ran, "threads": threads,
            "load_average": std::fs::read_to_string("/proc/loadavg").ok().map(|s| s.trim().to_string())});
    }
    let old = std::fs::read_to_string(args.report.join(f.claim).join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok());
    let Some(old) = old else {
        return serde_json::Value::Null;
    };
    let m = &old["metrics"];
    if m["sweep_timing"]["plan"] == plan {
        return m["sweep_timing"].clone();
    }
    serde_json::Value::Null
}

/// Combine the checks, write `summary.json`, print the verdict table; returns the verdict.
pub fn finish(args: &SweepArgs, f: Finish) -> Result<Verdict, String> {
    let verdict = Verdict::combine(f.checks.iter().map(|c| c.verdict));
    let run_seconds: f64 = f.results.iter().map(|r| r.wall_seconds).sum();
    let mut metrics = json!({
        "checks": f.checks,
        "assumptions": f.assumptions,
        "gammas": f.plan.gammas,
        "timing": f.plan.timing,
        "block_seconds": f.results.first().map(|r| r.block),
        "measured_seconds": f.results.first().map(|r| r.measured),
        "runs_this_invocation": f.ran,
        "runs_reused": f.reused,
        "run_seconds_total": run_seconds,
        "blocking_ratio_by_gamma": super::blocking_by_gamma(f.results),
        "blocking_ratio_note": "per Gamma, median over runs of se(blocks 4x longer) / se(blocks as run): \
            about 1 when the blocks outlast the correlation time of Vx_cm, above 1 when the block \
            errors understate the uncertainty",
        "full": args.full,
    });
    if let (Some(m), serde_json::Value::Object(extra)) =
        (metrics.as_object_mut(), f.metrics.clone())
    {
        m.extend(extra);
    }
    metrics["sweep_timing"] = sweep_timing(args, &f);
    let summary = Summary {
        claim: f.claim.to_string(),
        statement: f.statement.to_string(),
        criterion: f.criterion.to_string(),
        verdict,
        metrics,
        runs: f.results.len(),
        seeds: f.plan.seeds.clone(),
        scene_hashes: f
            .scenes
            .iter()
            .map(|(l, s)| format!("{l}:{}", s.hash()))
            .collect(),
        version: experiment::crate_version(),
        wall_seconds: f.started.elapsed().as_secs_f64(),
    };
    let path = summary.write(&args.report).map_err(|e| e.to_string())?;
    write_readme(&args.report.join(f.claim), &f, verdict, &summary)?;
    experiment::print_verdict_table(f.claim, &f.checks, verdict);
    println!(
        "{} runs ({} run now, {} reused; {:.0} s of run time), wall {:.1} s; wrote {}",
        f.results.len(),
        f.ran,
        f.reused,
        run_seconds,
        summary.wall_seconds,
        path.display()
    );
    Ok(verdict)
}

/// Binned mean of `F^T_x` against `V_b` (paper Fig. 3f-h: "scatter plots with bins"):
/// `nbins` equal bins between the 1st and 99th percentile of `V_b`; returns `(V_b, F^T_x)`
/// bin centres and means of the non-empty bins.
pub fn binned_force(samples: &[[f32; 3]], nbins: usize) -> Vec<(f64, f64)> {
    if samples.is_empty() || nbins == 0 {
        return Vec::new();
    }
    let mut v: Vec<f64> = samples.iter().map(|s| s[1] as f64).collect();
    v.sort_by(f64::total_cmp);
    let q = |f: f64| v[((v.len() - 1) as f64 * f).round() as usize];
    let (lo, hi) = (q(0.01), q(0.99));
    if !(hi > lo) {
        return Vec::new();
    }
    let w = (hi - lo) / nbins as f64;
    let mut acc = vec![(0.0, 0usize); nbins];
    for s in samples {
        let x = s[1] as f64;
        if x < lo || x > hi {
            continue;
        }
        let b = (((x - lo) / w) as usize).min(nbins - 1);
        acc[b].0 += s[0] as f64;
        acc[b].1 += 1;
    }
    acc.iter()
        .enumerate()
        .filter(|(_, a)| a.1 > 0)
        .map(|(b, a)| (lo + (b as f64 + 0.5) * w, a.0 / a.1 as f64))
        .collect()
}

/// The plate figures of the runs that recorded the plate: `<prefix>_force_velocity.png`
/// (binned `F^T_x` against `V_b`, one series per family and seed, with `gamma+-` in the
/// legend), `<prefix>_bottom_profile.png` (time-averaged `|F^N|` of each bottom grain
/// against its x) and `bottom_grains.csv` (per run and bottom grain: x, time-averaged normal
/// and x tangential force, overlap, contact fraction). Returns the `gamma+-` table as JSON and the figures with captions.
pub fn plate_outputs(
    results: &[RunResult],
    dir: &Path,
    prefix: &str,
) -> Result<(serde_json::Value, Vec<(String, String)>), String> {
    let with: Vec<&RunResult> = results.iter().filter(|r| r.plate.is_some()).collect();
    if with.is_empty() {
        return Ok((serde_json::Value::Null, Vec::new()));
    }
    let gamma = with[0].gamma;
    let mut fv = Figure::new(
        format!("Plate force against bottom-grain velocity, Gamma {gamma}"),
        "V_b = sum of vx of the grains on the plate (mm/s)",
        "F^T_x of the plate (mN)",
    );
    fv.h_lines.push(0.0);
    let mut prof = Figure::new(
        format!("Bottom grains: time-averaged plate normal force, Gamma {gamma}"),
        "x of the grain at t0 (mm)",
        "<|F^N|> (mN)",
    );
    let mut rows = Vec::new();
    let mut by_family: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for r in &with {
        let Some(pl) = &r.plate else { continue };
        rows.push(json!({"family": r.label, "gamma": r.gamma, "seed": r.seed,
            "gamma_plus": pl.gamma_plus, "gamma_minus": pl.gamma_minus,
            "ratio_plus_over_minus": pl.gamma_plus / pl.gamma_minus}));
        match by_family.iter_mut().find(|f| f.0 == r.label) {
            Some(f) => f.1.push((pl.gamma_plus, pl.gamma_minus)),
            None => by_family.push((r.label.clone(), vec![(pl.gamma_plus, pl.gamma_minus)])),
        }
        // One curve per family (its first seed) keeps the figure readable.
        if with
            .iter()
            .find(|q| q.label == r.label)
            .is_some_and(|q| q.seed == r.seed)
        {
            let pts = binned_force(&pl.samples, 30)
                .into_iter()
                .map(|(v, f)| (v * 1e3, f * 1e3))
                .collect();
            fv = fv.with(Series::line_scatter(
                format!(
                    "{} seed {}: g+ {:.3}, g- {:.3} N s/m",
                    r.label.to_uppercase(),
                    r.seed,
                    pl.gamma_plus,
                    pl.gamma_minus
                ),
                pts,
            ));
            prof = prof.with(Series::scatter(
                format!("{} seed {}", r.label.to_uppercase(), r.seed),
                pl.bottom_grains
                    .iter()
                    .map(|g| (g[1] * 1e3, g[2] * 1e3))
                    .collect(),
            ));
        }
    }
    let mut csv = Vec::new();
    for r in &with {
        if let Some(pl) = &r.plate {
            for g in &pl.bottom_grains {
                let mut row = vec![r.label.clone(), r.gamma.to_string(), r.seed.to_string()];
                row.extend(g.iter().map(|x| x.to_string()));
                csv.push(row);
            }
        }
    }
    crate::util::fs::write_csv_atomic(
        &dir.join("bottom_grains.csv"),
        &[
            "family",
            "gamma",
            "seed",
            "grain_id",
            "x_t0_m",
            "mean_abs_normal_force_N",
            "mean_tangential_force_x_N",
            "mean_overlap_m",
            "contact_fraction",
        ],
        &csv,
    )
    .map_err(|e| e.to_string())?;
    let a = format!("{prefix}_force_velocity.png");
    let b = format!("{prefix}_bottom_profile.png");
    save(&fv, dir, &a)?;
    save(&prof, dir, &b)?;
    let means: Vec<serde_json::Value> = by_family
        .iter()
        .map(|(l, g)| {
            let gp: Vec<f64> = g.iter().map(|x| x.0).collect();
            let gm: Vec<f64> = g.iter().map(|x| x.1).collect();
            json!({"family": l, "gamma_plus_mean": crate::util::stats::mean(&gp),
                "gamma_minus_mean": crate::util::stats::mean(&gm),
                "gamma_plus_se": crate::util::stats::std_error(&gp),
                "gamma_minus_se": crate::util::stats::std_error(&gm)})
        })
        .collect();
    Ok((
        json!({"gamma": gamma, "per_family": means, "per_run": rows,
            "definition": "gamma+- = |<F^T_x | V_b >< 0>| / |<V_b | V_b >< 0>| (paper Fig. 3 caption), \
                N s/m, from the plate's forces in the sampled steps"}),
        vec![
            (a, format!("Fig. 3f-h after the paper: binned x tangential force of the bottom plate against the total x velocity of the grains touching it, Gamma {gamma}, first seed of each family; gamma+- in the legend")),
            (b, format!("Fig. 3e after the paper: time-averaged normal force of the plate on each bottom grain against the grain's x, Gamma {gamma}")),
        ],
    ))
}
