//! `explore_regimes` (issue 28): the stated model's regime map. Where in Gamma do the ordered
//! layouts stay intact, do random packings drift and do they fluidize, under the paper's table
//! and under each choice it leaves open ([`granular_drift::study::regimes`]). The quick default
//! writes `report/quick/explore_regimes/`, `--full` writes `report/explore_regimes/`.

#[path = "cli/mod.rs"]
mod cli;

use clap::{CommandFactory, FromArgMatches, Parser};
use granular_drift::study::regimes::{report::change_text, screen, variants};
use granular_drift::verdict::command_line;
use std::process::ExitCode;

// The command line; its `--help` comes from screen::ABOUT and screen::help().
#[derive(Parser)]
#[command(name = "explore_regimes")]
struct Cli {
    #[command(flatten)]
    sweep: cli::SweepArgs,
    /// Run only these variants, comma-separated (the paper's table is always added).
    #[arg(long, value_delimiter = ',')]
    variants: Option<Vec<String>>,
    /// Print the list of variants with their reasons and exit.
    #[arg(long)]
    list: bool,
}

fn main() -> ExitCode {
    let cmd = Cli::command()
        .about(screen::ABOUT)
        .long_about(screen::help());
    let mut m = cmd.get_matches();
    let cli = Cli::from_arg_matches_mut(&mut m).unwrap_or_else(|e| e.exit());
    if cli.list {
        for v in variants::variants() {
            println!(
                "{:<20} {}\n{:<20} ({:?}) {}\n",
                v.name,
                change_text(&v),
                "",
                v.families,
                v.justification
            );
        }
        return ExitCode::SUCCESS;
    }
    let args: Vec<String> = std::env::args().skip(1).collect();
    let command = command_line(screen::NAME, &args);
    let opts = screen::Options {
        variants: cli.variants.clone(),
    };
    cli::run_claim(screen::NAME, &cli.sweep, |cfg, started| {
        if let Some(readme) = screen::run(cfg, &opts, started, &command)? {
            println!("{}: wrote {}", screen::NAME, readme.display());
        }
        Ok(None)
    })
}
