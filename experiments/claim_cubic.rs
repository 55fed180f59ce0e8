//! `claim_cubic`: the 3D cubic cell's collective drift, persistent theta_x and theta_y, and the
//! co-variation of |V_xy^CM| with Z(t) (paper Fig. 1h, 3c, the supplement's cubic panels);
//! decided by [`granular_drift::study::claims::cubic::checks`].

#[path = "cli/mod.rs"]
mod cli;

use clap::Parser;
use granular_drift::study::claims::cubic;

#[derive(Parser)]
#[command(
    name = "claim_cubic",
    about = "Paper Fig. 1h, 3c and the supplement's cubic panels: the 2600-grain cubic cell (x, y periodic, \
f = 200 Hz, Gamma 10.5) drifts in xy, its grains rotate persistently about x and y, |V_xy^CM| changes with Z(t)",
    long_about = "The 2600-grain cubic cell of experiments/scenes/cubic3d.toml (98 x 98 mm^2, x and y periodic, \
f = 200 Hz, Gamma 10.5 as the supplement's trajectories). Checks: a run drifts when (V_x/se_x)^2 + (V_y/se_y)^2 > \
11.83 (block errors), reproduced when at least half of the runs do; theta_x and theta_y persistent by the rule of \
claim_rotations; |V_xy^CM| and Z(t) change together by the rule of claim_contacts, and so do the \
orientation theta_xy^CM of the drift and Z(t) (Fig. 3c).\n\n\
Default: 2 pour seeds, 0.5 s transient and 4 s measured (short: the windows allow few blocks and few \
changes, so its verdicts carry little weight; the full size is the test). Measured 149 s wall and 98 \
CPU-s for the 2 runs on the 2 shared cores at load ~7. --full: 5 seeds, 30 s measured (1161 s of run time, report/claim_cubic/). --gammas is refused.\n\n\
Writes summary.json, runs.csv, theta_xy.png, fig3c.png and README.md into report/quick/claim_cubic/ (quick default) \
or report/claim_cubic/ (--full); --report DIR writes DIR/claim_cubic/."
)]
struct Cli {
    #[command(flatten)]
    sweep: cli::SweepArgs,
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    cli::run_claim("claim_cubic", &cli.sweep, cubic::claim_cubic)
}
