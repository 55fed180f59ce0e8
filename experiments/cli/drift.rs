//! The command line of `drift` (included by `experiments/drift.rs`): the subcommands and their
//! options, and their conversion to the library's plain configurations.

use clap::{Parser, Subcommand};
use granular_drift::interop::crosscheck_report::CrosscheckConfig;
use std::path::PathBuf;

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
        #[arg(long, conflicts_with = "steps")]
        time: Option<f64>,
        /// Override the duration, in steps.
        #[arg(long)]
        steps: Option<u64>,
        /// Threads inside the simulation (results are identical for any value).
        #[arg(long, default_value_t = 1)]
        threads: usize,
        /// Run even if dt exceeds the stability estimate.
        #[arg(long)]
        force: bool,
        /// Replace a previous run in the output directory (its checkpoint.bin, meta.json,
        /// timeseries.csv and dump.lammpstrj); without it a non-empty directory is refused.
        #[arg(long)]
        overwrite: bool,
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
        /// Steps to run (default: the scene's duration).
        #[arg(long)]
        steps: Option<u64>,
        /// Dump interval in steps (0: no dump).
        #[arg(long, default_value_t = 0)]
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
        /// Steps to run (default: the scene's duration).
        #[arg(long)]
        steps: Option<u64>,
        /// Dump and centre-of-mass interval in steps (0: neither).
        #[arg(long, default_value_t = 0)]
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
        /// Run this many more steps instead of up to the planned end.
        #[arg(long)]
        steps: Option<u64>,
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
    /// Trajectory horizon in steps.
    #[arg(long, default_value_t = 20000)]
    pub steps: u64,
    /// Compare every K steps.
    #[arg(long, default_value_t = 10)]
    pub every: u64,
    /// Output directory (LAMMPS runs in its `lammps_trajectory` and `lammps_stats`
    /// subdirectories, removed afterwards unless --keep-lammps).
    #[arg(long, default_value = "crosscheck")]
    pub out: PathBuf,
    /// Also compare statistics over a long run (the scene's duration unless --stats-steps).
    #[arg(long)]
    pub stats: bool,
    /// Length of the statistics run, in steps.
    #[arg(long)]
    pub stats_steps: Option<u64>,
    /// Sampling interval of the statistics, in steps (default: the scene's sample interval).
    #[arg(long)]
    pub stats_every: Option<u64>,
    /// Number of blocks of the block-averaged standard errors.
    #[arg(long, default_value_t = 20)]
    pub blocks: usize,
    /// With --stats, also run LIGGGHTS (Debian's `liggghts`) from the same state and report its
    /// variance of Vx_cm and mean kinetic energy beside ours (reported, not bounded: its
    /// friction cap and levers differ from LAMMPS's).
    #[arg(long)]
    pub liggghts: bool,
    /// Further one-ulp controls, each perturbing another grain (evenly spaced indices), to show
    /// the spread of the self-divergence horizon.
    #[arg(long, default_value_t = 8)]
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
