//! The command line of `drift` (included by `experiments/drift.rs`): the subcommands and their
//! options, and their conversion to the library's plain configurations.

use clap::{Parser, Subcommand};
use granular_drift::build::MAX_THREADS;
use granular_drift::interop::crosscheck_report::CrosscheckConfig;
use granular_drift::scene::MAX_STEPS;
use std::path::PathBuf;

/// Largest number of one-ulp controls of `drift crosscheck` (each is a run of the horizon).
const MAX_CONTROLS: usize = 1000;

/// Largest number of blocks of `drift crosscheck --stats`.
const MAX_BLOCKS: usize = 100_000;

/// A count in `[lo, hi]`, or the error clap prints after the option and the value.
fn count_in<T>(s: &str, lo: T, hi: T, what: &str) -> Result<T, String>
where
    T: std::str::FromStr + PartialOrd + std::fmt::Display + Copy,
{
    let v: T = s
        .trim()
        .parse()
        .map_err(|_| format!("not a whole number; must be in {lo}..={hi} ({what})"))?;
    if v < lo || v > hi {
        return Err(format!("must be in {lo}..={hi} ({what})"));
    }
    Ok(v)
}

/// `--threads`: 0..=MAX_THREADS.
fn threads(s: &str) -> Result<usize, String> {
    count_in(
        s,
        0,
        MAX_THREADS,
        "threads inside one simulation; 0 means 1",
    )
}

/// A step count in 0..=MAX_STEPS.
fn steps0(s: &str) -> Result<u64, String> {
    count_in(s, 0, MAX_STEPS, "steps")
}

/// A step count in 1..=MAX_STEPS.
fn steps1(s: &str) -> Result<u64, String> {
    count_in(s, 1, MAX_STEPS, "steps")
}

/// `--controls`: 0..=MAX_CONTROLS.
fn controls(s: &str) -> Result<usize, String> {
    count_in(s, 0, MAX_CONTROLS, "one-ulp control runs")
}

/// `--blocks`: 2..=MAX_BLOCKS.
fn blocks(s: &str) -> Result<usize, String> {
    count_in(s, 2, MAX_BLOCKS, "blocks of the block averages")
}

/// `--time`: a finite number of seconds >= 0.
fn seconds(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| "not a number; must be a finite time >= 0 s".to_string())?;
    if !(v >= 0.0 && v.is_finite()) {
        return Err("must be a finite time >= 0 s".into());
    }
    Ok(v)
}

/// `--max-memory`: a size such as 4G (see `granular_drift::util::limits::parse_size`).
fn size(s: &str) -> Result<u64, String> {
    granular_drift::util::limits::parse_size(s)
}

#[derive(Parser)]
#[command(
    name = "drift",
    version,
    about = "Deterministic DEM of vibrated granular packings (Hertz-Mindlin with tangential history, LAMMPS gran/hertz/history semantics)",
    long_about = "Deterministic DEM of vibrated granular packings.\n\n\
        A scene file (TOML, SI units) states the time step, duration, seed, gravity, contact laws, \
        periodic box, walls and their motion, the particles and the outputs; see README.md.\n\
        Same scene + same seed gives bit-identical results on any thread count."
)]
pub struct Cli {
    /// The subcommand.
    #[command(subcommand)]
    pub cmd: Cmd,
}

#[derive(Subcommand)]
pub enum Cmd {
    /// Validate a scene and print grain count, active effects, dt against t_ray and the
    /// stability estimate, and the expected memory.
    Check {
        /// Scene file (TOML).
        scene: PathBuf,
        /// Memory limit the expected memory is compared with, e.g. 4G or 512Mi [default: the
        /// machine's available memory, the control group's and `ulimit -v`'s limits].
        #[arg(long, value_parser = size, value_name = "SIZE")]
        max_memory: Option<u64>,
    },
    /// Run a scene: writes timeseries.csv, dump.lammpstrj (if asked), checkpoint.bin and
    /// meta.json into the output directory, and prints the final-state digest last.
    Run {
        /// Scene file (TOML).
        scene: PathBuf,
        /// Output directory.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Override run.seed.
        #[arg(long)]
        seed: Option<u64>,
        /// Override the duration, in simulated seconds.
        #[arg(long, conflicts_with = "steps", value_parser = seconds)]
        time: Option<f64>,
        /// Override the duration, in steps (at most 1e11).
        #[arg(long, value_parser = steps0)]
        steps: Option<u64>,
        /// Threads inside the simulation, 0..=1024 (results are identical for any value).
        #[arg(long, default_value_t = 1, value_parser = threads)]
        threads: usize,
        /// Run even if dt exceeds the stability estimate.
        #[arg(long)]
        force: bool,
        /// Replace a previous run in the output directory (its checkpoint.bin, meta.json,
        /// timeseries.csv and dump.lammpstrj); without it a non-empty directory is refused.
        #[arg(long)]
        overwrite: bool,
        /// Run even when the projected outputs exceed the free space of the output
        /// directory's file system (otherwise refused before the first step).
        #[arg(long)]
        ignore_free_space: bool,
        /// Memory limit the expected memory is compared with before anything large is
        /// allocated, e.g. 4G or 512Mi [default: the machine's available memory, the control
        /// group's and `ulimit -v`'s limits].
        #[arg(long, value_parser = size, value_name = "SIZE")]
        max_memory: Option<u64>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Write a LAMMPS deck (in.lammps + data.lmp) holding the scene's exact initial state
    /// (after building/settling), for `lmp -in in.lammps` in the output directory.
    Lammps {
        /// Scene file (TOML).
        scene: PathBuf,
        /// Output directory for in.lammps and data.lmp.
        #[arg(long, default_value = "lammps")]
        out: PathBuf,
        /// Steps to run (default: the scene's duration; at most 1e11).
        #[arg(long, value_parser = steps0)]
        steps: Option<u64>,
        /// Dump interval in steps (0: no dump; at most 1e11).
        #[arg(long, default_value_t = 0, value_parser = steps0)]
        every: u64,
        /// Build even if dt exceeds the stability estimate.
        #[arg(long)]
        force: bool,
    },
    /// Write a LIGGGHTS-PUBLIC 3.8 deck (in.liggghts, data.liggghts and an STL mesh per
    /// vibrating plate) holding the scene's exact initial state, with the stiffness-based Hertz
    /// model and tangential history (the paper's coefficients unchanged), for
    /// `liggghts -in in.liggghts` in the output directory. LIGGGHTS's friction cap, sliding
    /// damping, lever and mesh motion differ from LAMMPS: compare statistics, not trajectories.
    Liggghts {
        /// Scene file (TOML).
        scene: PathBuf,
        /// Output directory.
        #[arg(long, default_value = "liggghts")]
        out: PathBuf,
        /// Steps to run (default: the scene's duration; at most 1e11).
        #[arg(long, value_parser = steps0)]
        steps: Option<u64>,
        /// Dump and centre-of-mass interval in steps (0: neither; at most 1e11).
        #[arg(long, default_value_t = 0, value_parser = steps0)]
        every: u64,
        /// Build even if dt exceeds the stability estimate.
        #[arg(long)]
        force: bool,
    },
    /// Run our engine and LAMMPS (`lmp`) from the identical (settled) initial state and compare:
    /// largest position/velocity difference, first step over 1e-9 m, the one-ulp self-divergence
    /// control, and with --stats the long-run statistics with block standard errors. Writes
    /// crosscheck.json and position_diff.png into the output directory.
    Crosscheck(CrosscheckArgs),
    /// Continue a run from its checkpoint, bit-identically, in the checkpoint's directory.
    Resume {
        /// checkpoint.bin written by `drift run`.
        checkpoint: PathBuf,
        /// Run this many more steps instead of up to the planned end (at most 1e11).
        #[arg(long)]
        steps: Option<u64>,
        /// Run even when the projected outputs exceed the free space of the checkpoint
        /// directory's file system.
        #[arg(long)]
        ignore_free_space: bool,
        /// Memory limit (as for `drift run`), e.g. 4G; a checkpoint larger than it is not read.
        #[arg(long, value_parser = size, value_name = "SIZE")]
        max_memory: Option<u64>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
}

/// Options of `drift crosscheck`.
#[derive(clap::Args)]
pub struct CrosscheckArgs {
    /// Scene file (TOML).
    pub scene: PathBuf,
    /// Trajectory horizon in steps (1..=1e11).
    #[arg(long, default_value_t = 20000, value_parser = steps1)]
    pub steps: u64,
    /// Compare every K steps (1..=1e11).
    #[arg(long, default_value_t = 10, value_parser = steps1)]
    pub every: u64,
    /// Output directory (LAMMPS runs in its `lammps_trajectory` and `lammps_stats`
    /// subdirectories, removed afterwards unless --keep-lammps).
    #[arg(long, default_value = "crosscheck")]
    pub out: PathBuf,
    /// Also compare statistics over a long run (the scene's duration unless --stats-steps).
    #[arg(long)]
    pub stats: bool,
    /// Length of the statistics run, in steps (1..=1e11).
    #[arg(long, value_parser = steps1)]
    pub stats_steps: Option<u64>,
    /// Sampling interval of the statistics, in steps (default: the scene's sample interval;
    /// 1..=1e11).
    #[arg(long, value_parser = steps1)]
    pub stats_every: Option<u64>,
    /// Number of blocks of the block-averaged standard errors (2..=100000).
    #[arg(long, default_value_t = 20, value_parser = blocks)]
    pub blocks: usize,
    /// With --stats, also run LIGGGHTS (Debian's `liggghts`) from the same state and report its
    /// variance of Vx_cm and mean kinetic energy beside ours (reported, not bounded: its
    /// friction cap and levers differ from LAMMPS's).
    #[arg(long)]
    pub liggghts: bool,
    /// Further one-ulp controls, each perturbing another grain (evenly spaced indices), to show
    /// the spread of the self-divergence horizon (0..=1000).
    #[arg(long, default_value_t = 8, value_parser = controls)]
    pub controls: usize,
    /// Keep LAMMPS's working directories (deck, data, dump, statistics, log) in the output
    /// directory instead of removing them after a successful comparison.
    #[arg(long)]
    pub keep_lammps: bool,
    /// Build even if dt exceeds the stability estimate.
    #[arg(long)]
    pub force: bool,
}

impl CrosscheckArgs {
    /// The library's configuration.
    pub fn config(&self) -> CrosscheckConfig {
        CrosscheckConfig {
            scene: self.scene.clone(),
            steps: self.steps,
            every: self.every,
            out: self.out.clone(),
            stats: self.stats,
            stats_steps: self.stats_steps,
            stats_every: self.stats_every,
            blocks: self.blocks,
            liggghts: self.liggghts,
            controls: self.controls,
            keep_lammps: self.keep_lammps,
            force: self.force,
        }
    }
}
