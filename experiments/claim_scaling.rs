//! `claim_scaling`: size effects of random packings (paper Fig. 4e and the supplement's
//! Fig. "SystemSize" b-c): the drift falls as N^-1/2, the fast-component diffusivity D as
//! N^-1 for Gamma > 1, and D/<V>^2 does not depend on N. The decision rules, estimators and
//! figures are in `study::claims::scaling`; this binary parses the command line and runs them.
//! The ordered part (Fig. 4d) waits for the layout reading of issue 9.

use clap::Parser;
use granular_drift::study::claims::harness::{self, Finish, Outcome, SweepArgs};
use granular_drift::study::claims::{scaling, Probes};
use std::process::exit;
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "claim_scaling",
    about = "Paper Fig. 4e and SM Fig. SystemSize: size effects of random packings (drift ~ N^-1/2, D ~ 1/N, D/<V>^2 flat)",
    long_about = "Paper Fig. 4e and the supplement's size-effect figure: random packings of N modules (N x 60 \
grains poured in an N x 32 mm period, the scenes scaling/quasi2d_random_n<N>.toml), one pour seed per realization, at \
Gamma = 0.7, 1.5, 3. Per run: <Vx_cm> with block errors, sigma^2(Vx_cm), the Welch spectrum of Vx_cm (interval \
means every 1.35 ms) and D = 2 pi L(0) of a single Lorentzian fitted on [0.1, 40] Hz. Checks: the exponent of \
the drift spread against N is consistent with -1/2 and excludes 0 (each Gamma); at Gamma > 1 the exponent of D \
is consistent with -1 and D/<V>^2 is flat.\n\n\
Default (a few minutes on 2 cores): N = 1, 2, 4, three pour seeds, 1 s transient and 20 s measured per run. \
--full: N = 1, 2, 4, 8, 16, 24, ten pour seeds, 100 s measured (hours: run it sharded, see \
experiments/slurm/claim_scaling.sh). Interrupted sweeps resume from the finished runs in --runs-dir; --shard k/n \
and --merge split a sweep over a job array.\n\n\
Writes report/claim_scaling/{summary.json, README.md, points.csv, runs.csv, run_fits.csv, fig4e.png, sm_psd.png}."
)]
struct Cli {
    #[command(flatten)]
    sweep: SweepArgs,
    /// Module counts N, comma-separated (default 1,2,4; with --full 1,2,4,8,16,24).
    #[arg(long, value_delimiter = ',')]
    modules: Option<Vec<usize>>,
    /// Write the scenes scaling/quasi2d_random_n<N>.toml of the full grid into --scenes from the base
    /// scene (study::claims::scaling::random_modules) and exit.
    #[arg(long)]
    write_scenes: bool,
}

fn fail(msg: impl std::fmt::Display) -> ! {
    eprintln!("claim_scaling: {msg}");
    exit(2)
}

fn main() {
    let started = Instant::now();
    let cli = Cli::parse();
    let args = &cli.sweep;
    let base = args.scene(scaling::BASE_SCENE).unwrap_or_else(|e| fail(e));
    if cli.write_scenes {
        for &n in scaling::FULL_MODULES.iter().filter(|&&n| n > 1) {
            let text = scaling::module_scene_text(&base, n).unwrap_or_else(|e| fail(e));
            let p = args.scenes.join(format!("{}.toml", scaling::scene_name(n)));
            granular_drift::util::fs::write_atomic(&p, text.as_bytes()).unwrap_or_else(|e| fail(e));
            println!("wrote {}", p.display());
        }
        return;
    }
    let plan = args.plan(&scaling::sizes()).unwrap_or_else(|e| fail(e));
    let modules = cli.modules.clone().unwrap_or_else(|| {
        if args.full {
            scaling::FULL_MODULES.to_vec()
        } else {
            scaling::DEFAULT_MODULES.to_vec()
        }
    });
    if modules.is_empty() || modules.contains(&0) {
        fail("--modules: give module counts >= 1");
    }
    let scenes: Vec<(String, granular_drift::scene::Scene)> = modules
        .iter()
        .map(|&n| {
            let s = args.scene(&scaling::scene_name(n)).unwrap_or_else(|e| fail(e));
            if s != scaling::random_modules(&base, n).unwrap_or_else(|e| fail(e)) {
                fail(format!(
                    "{}.toml does not match the base scene scaled to N = {n}: regenerate with --write-scenes",
                    scaling::scene_name(n)
                ));
            }
            (scaling::label(n), s)
        })
        .collect();
    let popts = scaling::psd_options(plan.timing.measure, plan.timing.sample);
    let members = harness::members(&scenes, &plan, |_| Probes {
        spectrum: Some(popts),
        ..Default::default()
    })
    .unwrap_or_else(|e| fail(e));
    eprintln!(
        "claim_scaling: {} runs (N = {modules:?} x {} Gamma x {} pour seeds, {} s transient + {} s measured each; \
         Welch segments of {} samples)",
        members.len(),
        plan.gammas.len(),
        plan.seeds.len(),
        plan.timing.transient,
        plan.timing.measure,
        popts.segment_len
    );
    let (results, ran, reused) = match harness::run(&members, args, "scaling") {
        Ok(Outcome::Shard {
            ran,
            reused,
            members,
        }) => {
            println!("claim_scaling: shard done: {members} runs ({ran} run now, {reused} already done); run with --merge once every shard has finished");
            return;
        }
        Ok(Outcome::Complete {
            results,
            ran,
            reused,
        }) => (results, ran, reused),
        Err(e) => fail(e),
    };
    let fits = scaling::run_fits(&results);
    let pts = scaling::size_points(&results, &fits);
    let checks = scaling::random_checks(&pts, &plan.gammas);
    let settle = scaling::settle_seconds(&base);
    let run_wall: f64 = results.iter().map(|r| r.wall_seconds).sum();
    let cpu_over_wall = if ran == results.len() && ran > 0 {
        harness::process_cpu_seconds().map(|c| c / run_wall)
    } else {
        scaling::previous_cpu_over_wall(&args.report, &plan, &modules)
    };
    let cost = scaling::costs(&results, &plan.timing, settle, cpu_over_wall);
    let dir = args.report.join("claim_scaling");
    let figures = scaling::write_report_files(&dir, &results, &fits, &pts, &plan.gammas)
        .unwrap_or_else(|e| fail(e));
    let mut metrics = scaling::metrics(&modules, &pts, &fits, &popts, &cost, settle);
    metrics["cpu_over_run_wall"] = serde_json::json!(cpu_over_wall);
    harness::finish(
        args,
        Finish {
            claim: "claim_scaling",
            statement: scaling::STATEMENT,
            criterion: "overall = not_reproduced if any check is, else inconclusive if any is, else reproduced",
            checks,
            metrics,
            assumptions: scaling::assumptions(&popts),
            results: &results,
            plan: &plan,
            scenes: &scenes,
            started,
            ran,
            reused,
            figures,
            tables: scaling::tables(&pts, &plan.gammas, &cost),
        },
    )
    .unwrap_or_else(|e| fail(e));
}
