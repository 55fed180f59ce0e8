//! `drift`: the general command-line tool of granular-drift.
//!
//! * `drift check <scene> [--max-memory SIZE]`: validate a scene and print what will run.
//! * `drift run <scene> [--out DIR] [--seed S] [--time T | --steps N] [--threads N] [--force] [--overwrite] [--ignore-free-space] [--max-memory SIZE]`
//! * `drift resume <checkpoint> [--steps N] [--ignore-free-space] [--max-memory SIZE]`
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
use granular_drift::build::{BuildProgress, BuildStage, ProgressFn};
use granular_drift::interop::crosscheck_report::crosscheck;
use granular_drift::study::tool::{self, RunCommand};
use granular_drift::util::error::RunError;
use granular_drift::util::limits::set_memory_limit;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

fn main() -> ExitCode {
    let cli = Cli::parse();
    match real_main(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            match e {
                RunError::Interrupted { .. } | RunError::BuildInterrupted { .. } => {
                    ExitCode::from(130)
                }
                _ => ExitCode::from(1),
            }
        }
    }
}

fn real_main(cli: Cli) -> Result<(), RunError> {
    match cli.cmd {
        Cmd::Check { scene, max_memory } => {
            set_memory_limit(max_memory);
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
            overwrite,
            ignore_free_space,
            max_memory,
            quiet,
        } => {
            set_memory_limit(max_memory);
            let cancel = install_ctrlc();
            let sum = tool::run(&RunCommand {
                scene,
                out,
                seed,
                time,
                steps,
                threads,
                force,
                overwrite,
                ignore_free_space,
                progress: !quiet,
                cancel: Some(cancel),
                build_progress: (!quiet).then(build_progress_bar),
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
            ignore_free_space,
            max_memory,
            quiet,
        } => {
            set_memory_limit(max_memory);
            let stop = install_ctrlc();
            let sum = tool::resume(&checkpoint, steps, !quiet, ignore_free_space, Some(stop))?;
            tool::summary_lines(&sum)
                .iter()
                .for_each(|l| println!("{l}"));
            Ok(())
        }
    }
}

/// Ctrl-C sets the returned flag: the pour or the settling stops (nothing written), a run
/// checkpoints and stops at its next check.
fn install_ctrlc() -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    let set = flag.clone();
    let _ = ctrlc::set_handler(move || set.store(true, Ordering::SeqCst));
    flag
}

/// A progress bar on stderr for the pour and the settling.
fn build_progress_bar() -> ProgressFn {
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg} [{elapsed_precise}] {bar:40} {pos}/{len} ({per_sec}, eta {eta})",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let stage: Mutex<Option<BuildStage>> = Mutex::new(None);
    Arc::new(move |p: BuildProgress| {
        let mut last = stage.lock().unwrap_or_else(|e| e.into_inner());
        if *last != Some(p.stage) {
            *last = Some(p.stage);
            bar.reset();
            bar.set_message(format!("{} ({})", p.stage.describe(), p.stage.unit()));
            bar.set_length(p.total);
        }
        bar.set_position(p.done);
        if p.stage == BuildStage::Settling && p.done >= p.total {
            bar.finish_and_clear();
        }
    })
}
