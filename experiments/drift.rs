//! `drift`: the general command-line tool of granular-drift.
//!
//! * `drift check <scene>`: validate a scene and print what will run.
//! * `drift run <scene> [--out DIR] [--seed S] [--time T | --steps N] [--threads N] [--force]`
//! * `drift resume <checkpoint> [--steps N]`
//! * `drift lammps <scene> [--out DIR] [--steps N] [--every K]`
//! * `drift liggghts <scene> [--out DIR] [--steps N] [--every K]`
//! * `drift crosscheck <scene> [--steps N] [--every K] [--out DIR] [--stats] [--stats-steps M] [--liggghts]`
//!
//! The commands are [`granular_drift::study::tool`] and
//! [`granular_drift::interop::crosscheck_report`]; the options are in `cli/drift.rs`.

#[path = "cli/drift.rs"]
mod cli;

use clap::Parser;
use cli::{Cli, Cmd};
use granular_drift::interop::crosscheck_report::crosscheck;
use granular_drift::run::install_ctrlc;
use granular_drift::study::tool::{self, RunCommand};
use granular_drift::util::error::RunError;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = Cli::parse();
    match real_main(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            match e {
                RunError::Interrupted { .. } => ExitCode::from(130),
                _ => ExitCode::from(1),
            }
        }
    }
}

fn real_main(cli: Cli) -> Result<(), RunError> {
    match cli.cmd {
        Cmd::Check { scene } => {
            let r = tool::check(&scene)?;
            for l in &r.lines {
                println!("{l}");
            }
            match r.refused {
                Some(e) => Err(e.into()),
                None => Ok(()),
            }
        }
        Cmd::Run {
            scene,
            out,
            seed,
            time,
            steps,
            threads,
            force,
            quiet,
        } => {
            install_ctrlc();
            let sum = tool::run(&RunCommand {
                scene,
                out,
                seed,
                time,
                steps,
                threads,
                force,
                progress: !quiet,
            })?;
            tool::summary_lines(&sum)
                .iter()
                .for_each(|l| println!("{l}"));
            Ok(())
        }
        Cmd::Lammps {
            scene,
            out,
            steps,
            every,
            force,
        } => {
            println!(
                "{}",
                tool::write_lammps_deck(&scene, &out, steps, every, force)?
            );
            Ok(())
        }
        Cmd::Liggghts {
            scene,
            out,
            steps,
            every,
            force,
        } => {
            println!(
                "{}",
                tool::write_liggghts_deck(&scene, &out, steps, every, force)?
            );
            Ok(())
        }
        Cmd::Crosscheck(args) => crosscheck(&args.config(), |l| println!("{l}")),
        Cmd::Resume {
            checkpoint,
            steps,
            quiet,
        } => {
            install_ctrlc();
            let sum = tool::resume(&checkpoint, steps, !quiet)?;
            tool::summary_lines(&sum)
                .iter()
                .for_each(|l| println!("{l}"));
            Ok(())
        }
    }
}
