//! `claim_scaling`: size effects of random packings (paper Fig. 4e and the supplement's
//! Fig. "SystemSize" b-c): the drift falls as N^-1/2, the fast-component diffusivity D as
//! N^-1 for Gamma > 1, and D/<V>^2 does not depend on N. The decision rules, estimators and
//! figures are in `study::claims::scaling`; this binary parses the command line and runs them.
//! The ordered part (Fig. 4d) waits for the layout reading of issue 9.

use clap::Parser;
use granular_drift::study::claims::harness::{self, Finish, Outcome, SweepArgs};
use granular_drift::study::claims::{scaling, Probes};
use granular_drift::util::plot::save_panels_png;
use std::process::exit;
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "claim_scaling",
    about = "Paper Fig. 4e and SM Fig. SystemSize: size effects of random packings (drift ~ N^-1/2, D ~ 1/N, D/<V>^2 flat)",
    long_about = "Paper Fig. 4e and the supplement's size-effect figure: random packings of N modules (N x 60 \
grains poured in an N x 32 mm period, the scenes quasi2d_random_n<N>.toml), one pour seed per realization, at \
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
    /// Write the scenes quasi2d_random_n<N>.toml of the full grid into --scenes from the base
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
    let cpu_over_wall = (ran == results.len() && ran > 0)
        .then(harness::process_cpu_seconds)
        .flatten()
        .map(|c| c / run_wall);
    let cost = scaling::costs(&results, &plan.timing, settle, cpu_over_wall);
    let full_sim = settle + scaling::TRANSIENT + scaling::FULL_MEASURE;
    let full_cpu = scaling::cost_estimate(
        &cost,
        &scaling::FULL_MODULES,
        scaling::GAMMAS.len(),
        scaling::FULL_SEEDS,
        full_sim,
    );
    let dir = args.report.join("claim_scaling");
    let g_psd = scaling::nearest(&plan.gammas, 1.5);
    let write = || -> Result<(), String> {
        scaling::write_points_csv(&dir.join("points.csv"), &pts)?;
        harness::write_runs_csv(&dir.join("runs.csv"), &results)?;
        scaling::write_fits_csv(&dir.join("run_fits.csv"), &fits)?;
        let e = |x: granular_drift::util::plot::PlotError| x.to_string();
        save_panels_png(
            &scaling::fig4e(&pts, &plan.gammas),
            3,
            &dir.join("fig4e.png"),
            1800,
            550,
        )
        .map_err(e)?;
        save_panels_png(
            &scaling::psd_panels(&results, &pts, g_psd),
            2,
            &dir.join("sm_psd.png"),
            1500,
            600,
        )
        .map_err(e)
    };
    write().unwrap_or_else(|e| fail(e));
    let failed: Vec<_> = fits.iter().filter(|f| f.d.method.is_none()).collect();
    harness::finish(
        args,
        Finish {
            claim: "claim_scaling",
            statement: "Random packings scaled horizontally: a reduction of the drift as 1/sqrt(N); for Gamma > 1 the \
                        diffusivity of the fast fluctuations follows D ~ 1/N and D/<Vx_cm>^2 is independent of N",
            criterion: "overall = not_reproduced if any check is, else inconclusive if any is, else reproduced",
            checks,
            metrics: serde_json::json!({
                "modules": modules,
                "points": pts,
                "psd_options": popts,
                "fit_options": scaling::fit_options(),
                "runs_without_d": failed,
                "d_by_plateau": fits.iter().filter(|f| f.d.method == Some(scaling::DMethod::Plateau)).count(),
                "cost_by_modules": cost,
                "cpu_over_run_wall": cpu_over_wall,
                "full_sweep_cpu_seconds_estimate": full_cpu,
                "full_sweep_estimate_note": format!(
                    "CPU seconds of the --full sweep (N = {:?}, {} Gamma, {} seeds, {full_sim} simulated s per run) at \
                     the measured cost per grain and simulated second of the largest N of this sweep",
                    scaling::FULL_MODULES, scaling::GAMMAS.len(), scaling::FULL_SEEDS),
            }),
            assumptions: vec![
                format!("N modules = the base scene {} with every species count and the x period times N (poured and \
                         settled 1 s as the base); the paper does not say how its large random packings were made.", scaling::BASE_SCENE),
                "Drift magnitude: A = sqrt(mean V_i^2 - mean se_i^2) over the realizations (the spread of the signed \
                 drift, noise-corrected), because the sign of a random packing's drift is set by the realization and \
                 the signed mean is zero by symmetry; <|V|> is reported beside it (same exponent for a distribution \
                 of fixed shape, but biased up by noise).".into(),
                "Vx_cm for the spectrum: its mean over each 1.35 ms sample interval (from the unwrapped X_cm), not the \
                 instantaneous value: exact D at f -> 0 and no aliasing of the driving harmonics (700 Hz would fold \
                 to 40.7 Hz).".into(),
                format!("Welch: Hann, 50 % overlap, mean removed, segments of {} samples, {} log bins per decade; fit of \
                         one Lorentzian on [{}, {}] Hz (the paper's 0.1 Hz; upper edge where the interval mean's sinc^2 \
                         loss stays below {} %), 100 Hz harmonics masked; D = 2 pi L(0) = lim <dx^2>/t.",
                        popts.segment_len, scaling::LOG_BINS_PER_DECADE, scaling::FIT_F_MIN, scaling::FIT_F_MAX,
                        scaling::BOXCAR_TOLERANCE * 100.0),
                "D of a point: the mean over realizations of the runs' fitted D (the paper's average plateau); error \
                 max(spread/sqrt(n), pooled fit errors).".into(),
                "Exponents: weighted least squares in log-log; 95 % intervals with Student's t and the chi^2/dof \
                 scaling when the scatter exceeds the errors, the normal quantile otherwise.".into(),
                "Ordered packings (Fig. 4d) are not run yet: they wait for the layout reading of issue 9; the module \
                 builders and their checks are ready (model::modules, scaling::ordered_*).".into(),
            ],
            results: &results,
            plan: &plan,
            scenes: &scenes,
            started,
            ran,
            reused,
            figures: vec![
                ("fig4e.png".into(), "Fig. 4e after the paper: drift spread A (dots <|V|>), D and D/A^2 against N for random packings, one series per Gamma, error bars one standard error, grey lines N^-1/2 and N^-1".into()),
                ("sm_psd.png".into(), format!("SM Fig. SystemSize b-c after the paper at Gamma {g_psd}: the PSD of Vx_cm of every realization at the largest N and their mean; the realization-averaged PSD of each N with its single-Lorentzian fit (line) and the plateau D/2pi of the runs' mean D (grey)")),
            ],
            tables: scaling::tables(&pts, &plan.gammas, &cost),
        },
    )
    .unwrap_or_else(|e| fail(e));
}
