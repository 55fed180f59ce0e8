//! `draw_packings`: draw the ordered quasi-2D packings (paper Fig. 1b-g), the initial lattice
//! and the settled state of every layout, into `report/packings/`
//! ([`granular_drift::study::packings`]).

use clap::Parser;
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "draw_packings",
    about = "Draw the ordered layouts FC, SD, BL, BR, TL, TR (initial lattice and settled state) into report/packings/",
    long_about = "Draw the ordered quasi-2D packings (paper Fig. 1b-g): for every layout, the initial \
lattice and the state after the builder's settling, as circles in the x-z plane with the vacant \
sites marked. Writes report/packings/layouts.png (the six initial lattices), settled.png (the six \
settled states), <layout>.png (initial and settled side by side) and settled.json (per layout: \
grains, the sites empty after settling and the largest distance of a grain from its site)."
)]
struct Cli {
    /// The crate root: scenes are read from DIR/experiments/scenes/, drawings written to
    /// DIR/report/packings/.
    #[arg(long, value_name = "DIR", default_value = ".")]
    root: PathBuf,
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    match granular_drift::study::packings::draw_packings(&cli.root) {
        Ok((drawn, out)) => {
            for d in &drawn {
                println!("{}", d.line());
            }
            println!("wrote {}", out.display());
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
