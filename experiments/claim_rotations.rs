//! `claim_rotations`: single-grain persistent rotations (supplement, the theta panels and the
//! bottom-layer panels).
//!
//! Runs the random packing with hard x walls (Gamma 0.85) and with periodic x, and FC, TR, TL
//! and SD of the ordered claims' reading (Gamma 0.7), TR and TL at Gamma 1.25 and with hard x
//! walls (the bottom-layer panels c and d), accumulating every grain's angles
//! `theta_alpha_i(t) = integral omega_alpha_i dt` every step, and decides
//! ([`granular_drift::study::claims::rotations::checks`]): persistence without drift (hard x
//! walls, SD), persistence with the drift (periodic random), none in FC, TR/TL specular, the
//! bottom layer's rolling ratio, both senses in the bottom layer at Gamma 1.25, a still bottom
//! layer under persistent upper layers with hard x walls. The quick default writes `report/quick/claim_rotations/`,
//! `--full` writes `report/claim_rotations/`.

#[path = "cli/mod.rs"]
mod cli;

use clap::Parser;
use granular_drift::study::claims::rotations;

#[derive(Parser)]
#[command(
    name = "claim_rotations",
    about = "Supplement, theta panels: persistent single-grain rotations theta_y(t) in random packings \
(hard x walls and periodic), none in FC, TR/TL specular, SD persistent without drift, bottom-layer rolling",
    long_about = "Supplement, 'Persistent motion of single particles' angular velocity': theta_alpha_i(t) = \
integral omega_alpha_i dt, integrated every step (sampling omega every 100 steps would alias the 100 Hz \
motion). Per grain Omega_y = theta_y(T)/T with its block error; persistent if |Omega_y| > 3 se and >= 0.01 \
rad/s; a family is persistent when the median persistent fraction over its runs is >= 0.5, not persistent \
when <= 0.2. Checks: random packing with hard x walls (Gamma 0.85) persistent without drift; periodic random \
(Gamma 0.7) persistent with the drift; FC not persistent; TR and TL persistent; TR/TL specular (W1 distances of the Omega_y \
distributions, mirror against identity against seed noise); SD persistent without drift; TR and TL bottom \
layer: <R omega_y>/<v_x> > 0 but not 1 (rolling with sliding); TR and TL at Gamma 1.25: bottom grains \
rotating in both senses within one run (panel c); TR and TL with hard x walls (the box grows by one radius \
to the packing's extent, every site kept) at Gamma 0.7: bottom layer not persistent, the layers above \
persistent (panel d). The panel c and d checks are decided only while the layout holds (median intact \
fraction >= 0.8), otherwise inconclusive.\n\n\
Default: 10 families x 3 seeds, 1 s transient and 10 s measured (1 s blocks) per run (the six theta \
families measured 103 CPU-s for their 18 runs; the 30 runs about 170 CPU-s, 1.5 min on 2 free cores). \
--full: 5 seeds, 30 s measured (50 runs; the six theta families' 30 took 361 s of run time). Ordered layouts follow --reading (default the ordered claims' eight_columns-settle) and carry \
the structure probe; a check on a layout that did not hold says so. --gammas is refused: every setup runs \
at the paper's Gamma. Interrupted sweeps resume from --runs-dir/rotations; --shard k/n and --merge split a \
sweep over a job array.\n\n\
Writes summary.json, runs.csv, theta_panels.png, theta_bottom_tr_tl.png, theta_bottom_c_d.png, \
rolling_ratio.png, rates.png \
and README.md into report/quick/claim_rotations/ (the quick default, not tracked by git) or \
report/claim_rotations/ (--full); --report DIR writes DIR/claim_rotations/."
)]
struct Cli {
    #[command(flatten)]
    sweep: cli::SweepArgs,
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    cli::run_claim("claim_rotations", &cli.sweep, rotations::claim_rotations)
}
