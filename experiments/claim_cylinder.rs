//! `claim_cylinder`: the 3D cylindrical cell's collective rotation Omega_c, its co-variation
//! with Z(t), and persistent theta_z of single grains; decided by
//! [`granular_drift::study::claims::cylinder::checks`].

#[path = "cli/mod.rs"]
mod cli;

use clap::Parser;
use granular_drift::study::claims::cylinder;

#[derive(Parser)]
#[command(
    name = "claim_cylinder",
    about = "Paper Fig. 1i, 3d and the supplement's cylinder panels: in the 2600-grain cylinder with a conical base \
(f = 200 Hz, Gamma 19.5 and 39.8) the collective motion is a rotation Omega_c about the axis, which changes with Z(t), \
and single grains rotate persistently about z",
    long_about = "The 2600-grain cell of experiments/scenes/cylinder3d.toml (cylinder radius 55.3 mm, 15-degree funnel \
base, lid 40 mm above the seam: assumed dimensions, report/cylinder/ASSUMPTIONS.md), f = 200 Hz, Gamma 19.5 and 39.8. \
Checks, fixed before any run: a run rotates when |Omega_c| > 3 block errors, reproduced when at least half of the runs \
do; Omega_c and Z(t) change together by the rule of claim_contacts; theta_z persistent at each Gamma by the rule of \
claim_rotations.\n\n\
Default: 1 pour seed per Gamma (2 runs), 1 s transient and 6 s measured (short: few blocks and few changes, so its \
verdicts carry little weight; the full size is the test). Measured: 145 s wall, 280 s of run time for the 2 runs \
on the 2 shared cores at load ~7 (216 s wall, 399 s of run time with a build beside), i.e. 19-27 s of run time per \
simulated second. --full: 5 seeds per Gamma (10 runs), 30 s measured: measured at 2849 CPU-s (257-297 CPU-s per run), \
0.4 h on 2 cores (report/claim_cylinder/); the theta_z traces keep the 40 grains drawn, so a stored full run \
is about 13 MB, mostly its per-block angles. --gammas is refused.\n\n\
Writes summary.json, runs.csv, fig3d.png, theta_z.png and README.md into report/quick/claim_cylinder/ (quick default) \
or report/claim_cylinder/ (--full); --report DIR writes DIR/claim_cylinder/."
)]
struct Cli {
    #[command(flatten)]
    sweep: cli::SweepArgs,
    /// The cell's geometry: base (the default, experiments/scenes/cylinder3d.toml) or a
    /// sensitivity variant pre-registered in report/cylinder/ASSUMPTIONS.md: slope10, slope30
    /// (the funnel at 10 or 30 degrees), nolid (no lid). A variant writes
    /// <report>/geometries/NAME/claim_cylinder/.
    #[arg(long, value_name = "NAME")]
    geometry: Option<String>,
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let geometry = match cylinder::geometry(cli.geometry.as_deref()) {
        Ok(g) => g,
        Err(e) => {
            eprintln!("claim_cylinder: {e}");
            return std::process::ExitCode::from(2);
        }
    };
    cli::run_claim("claim_cylinder", &cli.sweep, |cfg, started| {
        cylinder::claim_cylinder(cfg, geometry, started)
    })
}
