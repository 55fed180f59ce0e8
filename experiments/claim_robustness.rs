//! `claim_robustness`: every DEM claim's key checks re-decided under the choices the paper does
//! not fix (issue 13): stiffness x10 and x100 with the restitution kept, dt / 2, the
//! preparation of the packing, the settle time, the measured window and the reading of the
//! ordered layouts; a check is robust when every variant keeps its base verdict
//! ([`granular_drift::study::claims::robustness`]). The quick default writes
//! `report/quick/claim_robustness/`, `--full` writes `report/claim_robustness/`.

#[path = "cli/mod.rs"]
mod cli;

use clap::Parser;
use granular_drift::study::claims::robustness;

#[derive(Parser)]
#[command(
    name = "claim_robustness",
    about = "Every DEM claim's key checks re-decided under stiffness x10/x100, dt/2, the preparation, \
the settle, the window and the reading: robust when every variant keeps the base verdict",
    long_about = "Re-decides key checks of claim_fluidization, claim_symmetry and claim_mirror with the \
claims' own rules on runs under variants of the choices the paper does not fix: every Young's \
modulus x10 and x100 with the restitution kept (kn, kt x s, gamma x s^(3/5), dt = 0.2 t_ray(Y), as in \
accuracy_cost); dt / 2; the preparation (random packings: grains inserted at random into the closed \
box at rest and a settle of 3 free-fall times, against the pour; ordered: with and without the \
0.5 s settle); the settle x2; the measured window x2; the other readings of the ordered layouts. \
A check is robust when every variant keeps its base verdict (the claim's own runs, found under the \
same keys), not robust when some variant reaches the opposite decided verdict (the table names \
them), otherwise inconclusive.\n\n\
Default (the issue's priorities at the claims' quick windows; measured: 510 CPU-s for its 50 DEM \
runs plus 28 CPU-s for the ratchet part, about 4.5 min on 2 free cores; that measurement took 24 min \
wall on a 2-core machine shared with other jobs at load 9): the fluidized drift at \
Gamma 12 and 16 under stiffness x10 and x100 (3 pour seeds, 1 s transient + 20 s measured); the \
variance set by the driving at Gamma 0.7 and 2 poured and inserted; the z-mirror of BL/BR at Gamma \
0.7 under stiffness x10 (5 seeds, 1 s + 10 s). --full: every variant on the fluidized drift, all but \
x100 on the coherence, the variance, and the z-mirror and asymmetric drift of BL, BR, TL, TR at \
Gamma 0.7, at the claims' --full windows (10 pour seeds, 40 s; 5 seeds, 20 s): 420 runs, measured at \
5141 CPU-s, 0.71 h on 2 cores (0.65 h when the claims' own --full base runs are stored in --runs-dir; \
report/claim_robustness/), plus about 90 CPU-s for the ratchet part (both eps, the fine onset grid of 41 points); a job array: \
experiments/slurm/claim_robustness.sh. --gammas replaces every row's grid. The ratchet's \
noise sensitivity (granular_drift::ratchet::noise; claim_ratchet's pre-registered verdict is left as \
it is): the D = 0 curve with the same integrator as D > 0, the D ladder 1e-6..1e-3, a finer A_x grid \
across the observed onset of the D = 0 drift, and the SNR distance with and without that window \
(ratchet_noise.md/.json/.csv/.png). Interrupted sweeps \
resume from --runs-dir (random/ and ordered/, shared with the claims); --shard k/n and --merge \
split a sweep over a job array.\n\n\
Writes summary.json, table.csv, robustness.png and README.md into report/quick/claim_robustness/ \
(the quick default, not tracked by git) or report/claim_robustness/ (--full); --report DIR writes \
DIR/claim_robustness/."
)]
struct Cli {
    #[command(flatten)]
    sweep: cli::SweepArgs,
    /// Skip the ratchet's noise sensitivity (ratchet_noise.*), which otherwise runs whenever
    /// the summary is written (also with --merge).
    #[arg(long)]
    no_ratchet: bool,
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let no_ratchet = cli.no_ratchet;
    cli::run_claim("claim_robustness", &cli.sweep, |cfg, started| {
        robustness::claim_with_ratchet(cfg, started, !no_ratchet)
    })
}
