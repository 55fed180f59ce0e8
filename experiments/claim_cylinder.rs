//! `claim_cylinder`: the 3D cylindrical cell's collective rotation Omega_c, its co-variation
//! with Z(t), and persistent theta_z of single grains; decided by
//! [`granular_drift::study::claims::cylinder::checks`].

#[path = "cli/mod.rs"]
mod cli;

use clap::Parser;
use granular_drift::study::claims::{cylinder, CYLINDER};

#[derive(Parser)]
#[command(name = "claim_cylinder")]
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
    let cli: Cli = cli::parse(&CYLINDER, &cylinder::help());
    let geometry = match cylinder::geometry(cli.geometry.as_deref()) {
        Ok(g) => g,
        Err(e) => {
            eprintln!("claim_cylinder: {e}");
            return std::process::ExitCode::from(2);
        }
    };
    cli::run_claim(CYLINDER.binary, &cli.sweep, |cfg, started| {
        cylinder::claim_cylinder(cfg, geometry, started)
    })
}
