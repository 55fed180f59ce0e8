//! `claim_ratchet`: the stick-slip ratchet model's claims (supplement, Fig. 4 and the text
//! after it). Sweeps `A_x`, `eps`, `D`, `F*`, decides every statement with the criteria of
//! `granular_drift::ratchet::claims`, and writes `report/claim_ratchet/{summary.json,
//! drift.csv, points.csv, README.md, *.png}` ([`granular_drift::ratchet::report`]).

use clap::{CommandFactory, FromArgMatches, Parser};
use granular_drift::ratchet::report::{self, Overrides, DEFAULT_OUT};
use granular_drift::ratchet::IntegratorKind;
use granular_drift::study::claims::RATCHET;
use std::path::PathBuf;
use std::process::ExitCode;

/// Largest `--a-count` and `--realizations`: a thousand times the defaults (81 values of A_x, 4
/// realizations); every (point, realization) is a run of the model and its result is held in
/// memory, so an unbounded count aborts on allocation instead of being refused.
const MAX_COUNT: usize = 100_000;

/// Largest `--threads` (the DEM binaries' bound).
const MAX_THREADS: usize = 1024;

/// A count in `[lo, hi]`, or the error clap prints after the option and the value.
fn count_in(s: &str, lo: usize, hi: usize) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(v) if (lo..=hi).contains(&v) => Ok(v),
        _ => Err(format!("must be a whole number in {lo}..={hi}")),
    }
}

#[derive(Parser, Debug)]
#[command(name = "claim_ratchet")]
struct Args {
    /// Parameter file (TOML with [model], [run], [sweep]).
    #[arg(long)]
    params: Option<PathBuf>,
    /// Total time T (s).
    #[arg(long)]
    t_total: Option<f64>,
    /// Transient T0 (s).
    #[arg(long)]
    t_transient: Option<f64>,
    /// Euler time step (s).
    #[arg(long)]
    dt: Option<f64>,
    /// SNR sampling interval h (s).
    #[arg(long)]
    sample_dt: Option<f64>,
    /// Noise realizations per point with D > 0 (1..=100000).
    #[arg(long, value_parser = |s: &str| count_in(s, 1, MAX_COUNT))]
    realizations: Option<usize>,
    /// Base seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Integrator.
    #[arg(long, value_enum)]
    integrator: Option<Integrator>,
    /// Number of A_x values (1..=100000).
    #[arg(long, value_parser = |s: &str| count_in(s, 1, MAX_COUNT))]
    a_count: Option<usize>,
    /// Largest A_x.
    #[arg(long)]
    a_max: Option<f64>,
    /// Asymmetries, comma separated (e.g. -0.5,0,0.5).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    epsilons: Option<Vec<f64>>,
    /// Noise intensities, comma separated.
    #[arg(long, value_delimiter = ',')]
    noise_ds: Option<Vec<f64>>,
    /// Thresholds F*, comma separated.
    #[arg(long, value_delimiter = ',')]
    f_stars: Option<Vec<f64>>,
    /// Output directory.
    #[arg(long, default_value = DEFAULT_OUT)]
    out_dir: PathBuf,
    /// Rayon threads (0: all cores; at most 1024).
    #[arg(long, default_value_t = 0, value_parser = |s: &str| count_in(s, 0, MAX_THREADS))]
    threads: usize,
}

/// The command line's names of [`IntegratorKind`].
#[derive(clap::ValueEnum, Debug, Clone, Copy)]
enum Integrator {
    /// Fixed-step Euler–Maruyama; stick/slip switched at the end of each step.
    Euler,
    /// Euler–Maruyama with every switch (thresholds and `dx = 0`) located inside the step.
    EulerEvents,
    /// Exact piecewise closed-form solution with root-found switch times (`D = 0` only).
    Exact,
    /// `Exact` when `D = 0`, `EulerEvents` otherwise.
    Auto,
}

impl From<Integrator> for IntegratorKind {
    fn from(i: Integrator) -> Self {
        match i {
            Integrator::Euler => IntegratorKind::Euler,
            Integrator::EulerEvents => IntegratorKind::EulerEvents,
            Integrator::Exact => IntegratorKind::Exact,
            Integrator::Auto => IntegratorKind::Auto,
        }
    }
}

fn main() -> ExitCode {
    let started = std::time::Instant::now();
    let cmd = Args::command().about(RATCHET.about()).long_about(format!(
        "Paper {}: {}\n\n{}",
        RATCHET.source,
        RATCHET.statement,
        report::help()
    ));
    let a = Args::from_arg_matches_mut(&mut cmd.get_matches()).unwrap_or_else(|e| e.exit());
    let fail = |e: &dyn std::fmt::Display| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    };
    if a.threads > 0 {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(a.threads);
        if let Err(e) = pool.build_global() {
            return fail(&format!("cannot set --threads {}: {e}", a.threads));
        }
    }
    let ov = Overrides {
        t_total: a.t_total,
        t_transient: a.t_transient,
        dt: a.dt,
        sample_dt: a.sample_dt,
        realizations: a.realizations,
        seed: a.seed,
        integrator: a.integrator.map(Into::into),
        a_count: a.a_count,
        a_max: a.a_max,
        epsilons: a.epsilons,
        noise_ds: a.noise_ds,
        f_stars: a.f_stars,
    };
    let loaded = match report::load(a.params.as_deref(), &ov) {
        Ok(l) => l,
        Err(e) => return fail(&e),
    };
    match report::run_claim(&loaded, &a.out_dir, true, started) {
        Ok(_) => ExitCode::SUCCESS,
        Err(e) => fail(&e),
    }
}
