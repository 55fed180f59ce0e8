//! Running a scene with its outputs: `timeseries.csv`, an optional LAMMPS text dump,
//! `meta.json`, atomic checkpoints, a progress bar, Ctrl-C handling and resume.
//!
//! Output directory layout:
//! * `timeseries.csv`: `#` lines documenting each column and its unit, then a CSV header
//!   `step,t,<observables...>` and one row per sample (the first at t = 0);
//! * `dump.lammpstrj`: LAMMPS text dump (`id type radius x y z vx vy vz wx wy wz`, wrapped
//!   positions), which OVITO opens;
//! * `checkpoint.bin`: the latest checkpoint (written to a temporary file, fsynced, renamed),
//!   sealed ([`crate::util::seal`]) under the run's id with the crate version and a blake3
//!   checksum; it records the length and the blake3 hash of `timeseries.csv` and
//!   `dump.lammpstrj` at that step, so that resume refuses outputs of another run, or cut or
//!   edited ones, instead of padding or mixing them;
//! * `meta.json`: run id, seed, scene hash, crate version, steps, wall seconds, final digest;
//! * `run.lock`: held while a `drift run` or `drift resume` writes the directory
//!   ([`crate::util::lock`]), so that two processes never write one output set.
//!
//! `drift run` refuses an output directory that is not empty unless told to overwrite (then it
//! removes the files above before it builds); both checks come before the build, so that a long
//! pour or settle is not lost to an unusable directory. So does the projection of the outputs'
//! sizes ([`project_outputs`], every number at its longest): a run whose outputs would exceed the
//! free space of the directory's file system is refused before the build when the grain count
//! is known, and in any case before the first step, unless [`FreeSpace::Ignore`]
//! (`--ignore-free-space`). No output or checkpoint is written of a state that is not finite
//! (the run stops with an error naming the grain, the step and the quantity; the last good
//! checkpoint stays), and a checkpoint whose write fails leaves no temporary file.

use crate::build::{build_valid, sim_config, BuildOptions};
use crate::engine::{EngineSnapshot, Needs, Simulation};
use crate::observe::TimeSeries;
use crate::scene::{Scene, ValidScene};
use crate::util::error::RunError;
use crate::util::fs::human_bytes;
use serde::{Deserialize, Serialize};
use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Steps between progress/interrupt checks.
const CHUNK_STEPS: u64 = 2000;

/// Checkpoint format version (2: sealed, with the run id and the outputs' hashes).
const CHECKPOINT_VERSION: u32 = 2;

/// The files a run writes into its output directory (removed by an overwriting run).
pub const RUN_FILES: [&str; 4] = [
    "checkpoint.bin",
    "meta.json",
    "timeseries.csv",
    "dump.lammpstrj",
];

/// The lock file of a run's output directory.
pub const RUN_LOCK: &str = "run.lock";

/// A checkpoint on disk (the content of the sealed `checkpoint.bin`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Checkpoint {
    pub format: u32,
    pub crate_version: String,
    /// The run's id (also the key of the seal), made when `drift run` started it.
    pub run_id: String,
    /// Hash of the embedded scene, checked against it on resume.
    pub scene_hash: String,
    pub scene_toml: String,
    pub scene_file: String,
    pub base_dir: Option<PathBuf>,
    pub threads: usize,
    pub force: bool,
    pub end_step: u64,
    pub engine: EngineSnapshot,
    /// Bytes of `timeseries.csv` and `dump.lammpstrj` at the checkpoint.
    pub timeseries_bytes: u64,
    pub dump_bytes: u64,
    /// blake3 (hex) of those bytes.
    pub timeseries_blake3: String,
    pub dump_blake3: String,
    pub wall_seconds: f64,
}

/// Options of `drift run`.
#[derive(Debug, Clone)]
pub struct RunOptions {
    pub out_dir: PathBuf,
    pub build: BuildOptions,
    pub progress: bool,
    /// Replace a previous run's files in `out_dir` (otherwise a non-empty `out_dir` is refused).
    pub overwrite: bool,
}

/// What a finished run reports.
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    pub run_id: String,
    pub scene: String,
    pub scene_hash: String,
    pub seed: u64,
    pub crate_version: String,
    pub grains: usize,
    pub steps: u64,
    pub dt: f64,
    pub simulated_seconds: f64,
    pub wall_seconds: f64,
    pub threads: usize,
    pub neighbor_rebuilds: u64,
    pub final_state_digest: String,
}

/// Whether a run refuses outputs larger than the free space of their file system.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FreeSpace {
    /// Refuse, before the first step (the default).
    #[default]
    Check,
    /// Run anyway (`drift run --ignore-free-space`).
    Ignore,
}

/// The longest `{:e}` form of an f64 (`-2.2250738585072014e-308`), bytes.
const LONGEST_NUMBER: u64 = 24;

/// Checkpoint bytes per grain at most, for a projection before the state exists: the state
/// (id, radius, mass, position, velocity, angular velocity, force, torque, image: 152 B), the
/// neighbour list's reference position (24 B) and six touching pairs' histories (32 B each); a
/// frictional wall adds 24 B, a curved wall 72 B. Measured checkpoints hold 224 B (3D FCC, 12
/// neighbours) and 281 B (quasi-2D lattice, four walls) per grain.
const CHECKPOINT_BYTES_PER_GRAIN: u64 = 152 + 24 + 6 * 32;

/// The projected size of every output of a run, at most (each number printed at its longest).
#[derive(Debug, Clone, PartialEq)]
pub struct OutputProjection {
    /// Per output file: its name, the bytes the run adds to it, how they were counted.
    pub files: Vec<(String, u64, String)>,
    /// Bytes the run needs on the file system at its peak: every addition, and the checkpoint
    /// twice (the new one is written beside the old before it replaces it).
    pub peak: u64,
}

impl OutputProjection {
    /// One line per file, then the peak, for `drift check` and `drift run`.
    pub fn lines(&self) -> Vec<String> {
        let mut out: Vec<String> = self
            .files
            .iter()
            .map(|(name, b, how)| format!("{name}: at most {} ({how})", human_bytes(*b)))
            .collect();
        out.push(format!(
            "in all: at most {} on the file system at the peak (the checkpoint counted twice: a new one is written beside the old)",
            human_bytes(self.peak)
        ));
        out
    }
}

/// The projection of the outputs of `scene` with `grains` grains from step `from` (a new run:
/// 0, whose state is written too) to step `to`, with checkpoints of `checkpoint` bytes
/// (None: `CHECKPOINT_BYTES_PER_GRAIN` per grain and the scene's text).
pub fn project_outputs(
    scene: &ValidScene,
    grains: usize,
    from: u64,
    to: u64,
    checkpoint: Option<u64>,
) -> OutputProjection {
    let o = scene.output();
    let n = grains as u64;
    let step_digits = to.max(1).to_string().len() as u64;
    // the samples at multiples of `every` in (from, to], and step 0 of a new run
    let samples = |every: u64| -> u64 {
        let later = (to / every).saturating_sub(from / every);
        later + u64::from(from == 0)
    };
    let mut files = Vec::new();
    let mut peak = 0u64;
    if let (false, Some(every)) = (o.observables.is_empty(), o.sample_every) {
        let rows = samples(every);
        let header = if from == 0 {
            crate::observe::TimeSeries::new(&o.observables)
                .header()
                .len() as u64
        } else {
            0
        };
        let cols = o.observables.len() as u64;
        // step, time and the columns, each number at its longest, commas and the newline
        let row = step_digits + 2 + LONGEST_NUMBER * (1 + cols) + cols;
        let b = header.saturating_add(rows.saturating_mul(row));
        files.push((
            "timeseries.csv".into(),
            b,
            format!("{rows} rows of at most {row} bytes"),
        ));
        peak = peak.saturating_add(b);
    }
    if let Some(every) = o.dump_every {
        let frames = samples(every);
        let id_digits = n.max(1).to_string().len() as u64;
        // the header lines of `write_dump` and one line per grain (id, type, ten numbers)
        let head =
            15 + step_digits + 1 + 22 + id_digits + 1 + 26 + 3 * (2 * LONGEST_NUMBER + 2) + 51;
        let line = id_digits + 3 + 10 * LONGEST_NUMBER + 9 + 1;
        let frame = head.saturating_add(n.saturating_mul(line));
        let b = frames.saturating_mul(frame);
        files.push((
            "dump.lammpstrj".into(),
            b,
            format!("{frames} frames of {grains} grains, at most {frame} bytes each"),
        ));
        peak = peak.saturating_add(b);
    }
    let per_grain = CHECKPOINT_BYTES_PER_GRAIN
        + 24 * scene.walls().len() as u64
        + 72 * scene.surfaces().len() as u64;
    let formula = n
        .saturating_mul(per_grain)
        .saturating_add(2 * scene.to_toml().len() as u64 + 1024);
    let ck = checkpoint.map_or(formula, |c| c.max(formula));
    files.push((
        "checkpoint.bin".into(),
        ck,
        format!("the state of {grains} grains, replaced at each checkpoint"),
    ));
    peak = peak.saturating_add(ck.saturating_mul(2));
    files.push(("meta.json".into(), 4096, "the run's summary".into()));
    peak = peak.saturating_add(4096);
    OutputProjection { files, peak }
}

/// Refuse `projection` when it exceeds the free space of the file system of `dir` (unless
/// `free` is [`FreeSpace::Ignore`]); returns the free bytes (None when they cannot be read).
fn check_free_space(
    dir: &Path,
    projection: &OutputProjection,
    free: FreeSpace,
) -> Result<Option<u64>, RunError> {
    let avail = crate::util::limits::free_space(dir).ok();
    if let (Some(a), FreeSpace::Check) = (avail, free) {
        if projection.peak > a {
            let parts: Vec<String> = projection
                .files
                .iter()
                .map(|(n, b, _)| format!("{n} {}", human_bytes(*b)))
                .collect();
            return Err(RunError::Io {
                file: dir.display().to_string(),
                message: format!(
                    "the run's outputs would need up to {} ({}; the checkpoint twice while it is replaced), more than the {} free on this file system: raise output.sample_interval or output.dump_interval, shorten the run, free space or choose another --out (or pass --ignore-free-space to run anyway); nothing was run",
                    human_bytes(projection.peak),
                    parts.join(", "),
                    human_bytes(a)
                ),
            });
        }
    }
    Ok(avail)
}

/// Write `bytes` to `path` atomically ([`crate::util::fs::write_atomic`]), as a [`RunError`].
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), RunError> {
    crate::util::fs::write_atomic(path, bytes).map_err(|e| RunError::io(path, e))
}

/// An output file that hashes every byte written to it.
struct Hashed {
    w: BufWriter<File>,
    hash: blake3::Hasher,
}

impl Write for Hashed {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.w.write(buf)?;
        self.hash.update(&buf[..n]);
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.w.flush()
    }
}

/// Open `p` to continue it after a checkpoint that recorded its first `len` bytes with hash
/// `hex`: refuse a file that is shorter (cut) or whose first `len` bytes differ (another run's,
/// or edited); drop what was written after the checkpoint.
fn reopen_checked(p: &Path, len: u64, hex: &str) -> Result<Hashed, RunError> {
    use std::io::{Read, Seek};
    let name = p
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let mut f = OpenOptions::new()
        .read(true)
        .write(true)
        .open(p)
        .map_err(|e| RunError::io(p, format!("{e}; the checkpoint expects {len} bytes of it")))?;
    let have = f.metadata().map_err(|e| RunError::io(p, e))?.len();
    if have < len {
        return Err(RunError::Checkpoint {
            file: p.display().to_string(),
            message: format!(
                "{name} has {have} bytes, its checkpoint recorded {len}: the file was cut or replaced; refusing to resume (nothing is padded)"
            ),
        });
    }
    let mut hash = blake3::Hasher::new();
    let mut left = len;
    let mut buf = vec![0u8; 1 << 20];
    while left > 0 {
        let n = (left as usize).min(buf.len());
        f.read_exact(&mut buf[..n])
            .map_err(|e| RunError::io(p, e))?;
        hash.update(&buf[..n]);
        left -= n as u64;
    }
    if hash.finalize().to_hex().as_str() != hex {
        return Err(RunError::Checkpoint {
            file: p.display().to_string(),
            message: format!(
                "the first {len} bytes of {name} are not those its checkpoint recorded: the output belongs to another run or was edited; refusing to resume"
            ),
        });
    }
    f.set_len(len).map_err(|e| RunError::io(p, e))?;
    f.seek(std::io::SeekFrom::Start(len))
        .map_err(|e| RunError::io(p, e))?;
    Ok(Hashed {
        w: BufWriter::new(f),
        hash,
    })
}

struct Outputs {
    dir: PathBuf,
    ts: Option<(TimeSeries, Hashed)>,
    dump: Option<Hashed>,
    sample_every: u64,
    dump_every: u64,
    ckpt_every: u64,
}

impl Outputs {
    fn open(
        scene: &ValidScene,
        dir: &Path,
        resume: Option<&Checkpoint>,
    ) -> Result<Outputs, RunError> {
        std::fs::create_dir_all(dir).map_err(|e| RunError::io(dir, e))?;
        let o = scene.output();
        let sample_every = o.sample_every.unwrap_or(0);
        let dump_every = o.dump_every.unwrap_or(0);
        let ckpt_every = o.checkpoint_every.unwrap_or(0);
        let open = |name: &str, keep: Option<(u64, &str)>| -> Result<Hashed, RunError> {
            let p = dir.join(name);
            match keep {
                Some((len, hex)) => reopen_checked(&p, len, hex),
                None => Ok(Hashed {
                    w: BufWriter::new(File::create(&p).map_err(|e| RunError::io(&p, e))?),
                    hash: blake3::Hasher::new(),
                }),
            }
        };
        let ts = if !o.observables.is_empty() && sample_every > 0 {
            let probe = TimeSeries::new(&o.observables);
            let mut w = open(
                "timeseries.csv",
                resume.map(|c| (c.timeseries_bytes, c.timeseries_blake3.as_str())),
            )?;
            if resume.is_none() {
                w.write_all(probe.header().as_bytes())
                    .map_err(|e| RunError::io(&dir.join("timeseries.csv"), e))?;
            }
            Some((probe, w))
        } else {
            None
        };
        let dump = if dump_every > 0 {
            Some(open(
                "dump.lammpstrj",
                resume.map(|c| (c.dump_bytes, c.dump_blake3.as_str())),
            )?)
        } else {
            None
        };
        Ok(Outputs {
            dir: dir.to_path_buf(),
            ts,
            dump,
            sample_every,
            dump_every,
            ckpt_every,
        })
    }

    /// Flush and fsync both outputs; returns their lengths in bytes and their blake3 hashes.
    fn flush(&mut self) -> Result<[(u64, String); 2], RunError> {
        fn sync(w: &mut Hashed, p: &Path) -> Result<(u64, String), RunError> {
            w.flush().map_err(|e| RunError::io(p, e))?;
            w.w.get_ref().sync_data().map_err(|e| RunError::io(p, e))?;
            let len =
                w.w.get_ref()
                    .metadata()
                    .map_err(|e| RunError::io(p, e))?
                    .len();
            Ok((len, w.hash.finalize().to_hex().to_string()))
        }
        let none = || (0, blake3::Hasher::new().finalize().to_hex().to_string());
        let ts = match &mut self.ts {
            Some((_, w)) => sync(w, &self.dir.join("timeseries.csv"))?,
            None => none(),
        };
        let dump = match &mut self.dump {
            Some(w) => sync(w, &self.dir.join("dump.lammpstrj"))?,
            None => none(),
        };
        Ok([ts, dump])
    }

    fn on_step(&mut self, sim: &Simulation) -> Result<(), RunError> {
        let step = sim.step;
        if self.sample_every > 0 && step % self.sample_every == 0 {
            if let Some((probe, w)) = &mut self.ts {
                let line = probe.row(sim);
                w.write_all(line.as_bytes())
                    .map_err(|e| RunError::io(&self.dir.join("timeseries.csv"), e))?;
            }
        }
        if self.dump_every > 0 && step % self.dump_every == 0 {
            if let Some(w) = &mut self.dump {
                write_dump(w, sim)
                    .map_err(|e| RunError::io(&self.dir.join("dump.lammpstrj"), e))?;
            }
        }
        Ok(())
    }
}

/// One frame of a LAMMPS text dump.
pub fn write_dump(w: &mut impl Write, sim: &Simulation) -> std::io::Result<()> {
    let g = sim.geom;
    let s = &sim.state;
    writeln!(w, "ITEM: TIMESTEP\n{}", sim.step)?;
    writeln!(w, "ITEM: NUMBER OF ATOMS\n{}", s.len())?;
    let b: Vec<&str> = (0..3)
        .map(|a| if g.periodic[a] { "pp" } else { "ff" })
        .collect();
    writeln!(w, "ITEM: BOX BOUNDS {} {} {}", b[0], b[1], b[2])?;
    for a in 0..3 {
        writeln!(w, "{:e} {:e}", g.lo[a], g.hi[a])?;
    }
    writeln!(w, "ITEM: ATOMS id type radius x y z vx vy vz wx wy wz")?;
    for k in 0..s.len() {
        let (p, v, o) = (s.pos[k], s.vel[k], s.omega[k]);
        writeln!(
            w,
            "{} 1 {:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e}",
            s.id[k], s.radius[k], p[0], p[1], p[2], v[0], v[1], v[2], o[0], o[1], o[2]
        )?;
    }
    Ok(())
}

fn scene_label(file: &str) -> String {
    file.to_string()
}

/// Run a scene from its start, or from a checkpoint.
pub struct Runner {
    pub scene: ValidScene,
    pub scene_file: String,
    pub sim: Simulation,
    pub end_step: u64,
    opts: RunOptions,
    outputs: Outputs,
    wall_before: f64,
    /// The checkpoint this run resumed from, if any (the last good one until a new is written).
    resumed_from: Option<PathBuf>,
    /// The run's id (the key of its checkpoints).
    pub run_id: String,
    /// The projected size of the outputs from the start (or the checkpoint) to the end step.
    pub projection: OutputProjection,
    /// Free bytes of the output directory's file system when the run was set up (None when
    /// they cannot be read).
    pub free_bytes: Option<u64>,
    /// The output directory's lock, held while this runner exists.
    _lock: crate::util::lock::Claim,
}

/// Claim the output directory `dir` (created if missing) for this process: refused while
/// another live `drift` process holds it.
fn lock_dir(dir: &Path) -> Result<crate::util::lock::Claim, RunError> {
    std::fs::create_dir_all(dir).map_err(|e| RunError::io(dir, e))?;
    let p = dir.join(RUN_LOCK);
    match crate::util::lock::try_claim(&p, |why| {
        eprintln!(
            "warning: {}: stale lock ({why}); taking the directory over",
            p.display()
        )
    })
    .map_err(|e| RunError::io(&p, e))?
    {
        crate::util::lock::Attempt::Claimed(c) => Ok(c),
        crate::util::lock::Attempt::Busy(h) => Err(RunError::Io {
            file: dir.display().to_string(),
            message: format!(
                "another drift run is writing this directory ({h}, {}); wait for it or choose another --out",
                p.display()
            ),
        }),
    }
}

/// Make `dir` ready for a new run before anything is built: claim it, refuse it when it holds
/// anything (unless `overwrite`, which removes a previous run's [`RUN_FILES`]), and check that
/// it is writable.
fn prepare_out_dir(dir: &Path, overwrite: bool) -> Result<crate::util::lock::Claim, RunError> {
    if dir.exists() && !dir.is_dir() {
        return Err(RunError::io(dir, "exists and is not a directory"));
    }
    let lock = lock_dir(dir)?;
    let mut found: Vec<String> = std::fs::read_dir(dir)
        .map_err(|e| RunError::io(dir, e))?
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n != RUN_LOCK && !n.starts_with(&format!("{RUN_LOCK}.")))
        .collect();
    found.sort();
    if !found.is_empty() {
        if !overwrite {
            let shown = found.iter().take(5).cloned().collect::<Vec<_>>().join(", ");
            return Err(RunError::Io {
                file: dir.display().to_string(),
                message: format!(
                    "the output directory is not empty ({shown}{}); pass --overwrite to replace a previous run there, or choose another --out",
                    if found.len() > 5 { ", ..." } else { "" }
                ),
            });
        }
        for f in RUN_FILES {
            let p = dir.join(f);
            match std::fs::remove_file(&p) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => return Err(RunError::io(&p, e)),
            }
        }
    }
    let probe = dir.join(format!(".drift-write-test.{}", std::process::id()));
    let written = std::fs::write(&probe, b"");
    // removed whether or not the write went through (a failed write may leave the file)
    let _ = std::fs::remove_file(&probe);
    written.map_err(|e| RunError::io(dir, format!("not writable: {e}")))?;
    Ok(lock)
}

/// A new run's id: a hash of the scene, the host, the process and the time.
fn new_run_id(scene_hash: &str) -> String {
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let h = blake3::hash(
        format!(
            "{scene_hash}|{}|{}|{t}",
            crate::util::lock::host_name(),
            std::process::id()
        )
        .as_bytes(),
    );
    h.to_hex()[..20].to_string()
}

/// Largest `--steps` of `drift resume`: the scene's step limit.
pub const MAX_RESUME_STEPS: u64 = crate::scene::MAX_STEPS;

impl Runner {
    /// Stop at the next check of `flag` (every few thousand steps) with a checkpoint and
    /// [`RunError::Interrupted`], e.g. when the binary's Ctrl-C handler sets it; a new run's
    /// flag is [`RunOptions::build`]'s `cancel`, which also stops the pour and the settling.
    pub fn stop_on(&mut self, flag: std::sync::Arc<AtomicBool>) {
        self.opts.build.cancel = Some(flag);
    }

    /// Validate a scene, build its simulation and open its outputs ([`Runner::create`] with
    /// the free space checked).
    pub fn new(scene: Scene, scene_file: &str, opts: RunOptions) -> Result<Runner, RunError> {
        Runner::create(scene, scene_file, opts, FreeSpace::Check)
    }

    /// Validate a scene, claim and check the output directory, project the size of the
    /// outputs and (unless `free` says otherwise) refuse them when they exceed the free space
    /// of its file system, before the build when the grain count is known without it and in
    /// any case before the first step; then build the simulation and open its outputs.
    pub fn create(
        scene: Scene,
        scene_file: &str,
        opts: RunOptions,
        free: FreeSpace,
    ) -> Result<Runner, RunError> {
        let scene = scene.validate(scene_file)?;
        let lock = prepare_out_dir(&opts.out_dir, opts.overwrite)?;
        let end_step = scene.steps();
        if let Some(n) = scene.grain_count() {
            // before a long pour or settle is spent on a run that cannot be written
            check_free_space(
                &opts.out_dir,
                &project_outputs(&scene, n, 0, end_step, None),
                free,
            )?;
        }
        let sim = build_valid(&scene, &opts.build)?;
        let ck = bincode::serialized_size(&sim.snapshot()).ok();
        let projection = project_outputs(&scene, sim.state.len(), 0, end_step, ck);
        let free_bytes = check_free_space(&opts.out_dir, &projection, free)?;
        let outputs = Outputs::open(&scene, &opts.out_dir, None)?;
        let run_id = new_run_id(&scene.hash());
        let mut r = Runner {
            scene,
            scene_file: scene_label(scene_file),
            sim,
            end_step,
            opts,
            outputs,
            wall_before: 0.0,
            resumed_from: None,
            run_id,
            projection,
            free_bytes,
            _lock: lock,
        };
        r.outputs.on_step(&r.sim)?;
        Ok(r)
    }

    /// Continue from a checkpoint file; `extra_steps` runs that many steps more than the
    /// checkpoint's step instead of up to its planned end ([`Runner::resume_with`] with the
    /// free space checked).
    pub fn resume(
        path: &Path,
        extra_steps: Option<u64>,
        progress: bool,
    ) -> Result<Runner, RunError> {
        Runner::resume_with(path, extra_steps, progress, FreeSpace::Check)
    }

    /// [`Runner::resume`], refusing (unless `free` says otherwise) outputs that would exceed
    /// the free space of the checkpoint directory's file system. Only a regular file no larger
    /// than the memory limit is read as a checkpoint.
    pub fn resume_with(
        path: &Path,
        extra_steps: Option<u64>,
        progress: bool,
        free: FreeSpace,
    ) -> Result<Runner, RunError> {
        let file = path.display().to_string();
        let limit = crate::util::limits::memory_limit();
        let bytes =
            crate::util::fs::read_regular(path, limit.bytes, "checkpoint").map_err(|e| {
                RunError::io(
                    path,
                    format!("cannot read the checkpoint: {e} (the memory limit {limit})"),
                )
            })?;
        let bad = |message: String| RunError::Checkpoint {
            file: file.clone(),
            message,
        };
        let (content, seal) = crate::util::seal::open_bytes(&bytes).map_err(|e| {
            bad(format!(
                "{e}; refusing to resume (start the run again with `drift run`)"
            ))
        })?;
        let ck: Checkpoint = bincode::deserialize(content).map_err(|e| {
            bad(format!(
                "the checksum holds but the content does not decode: {e}"
            ))
        })?;
        if ck.run_id != seal.key {
            return Err(bad(format!(
                "sealed for run {} but holds run {}",
                seal.key, ck.run_id
            )));
        }
        if ck.format != CHECKPOINT_VERSION {
            return Err(RunError::Checkpoint {
                file,
                message: format!(
                    "format {} (this build reads {CHECKPOINT_VERSION})",
                    ck.format
                ),
            });
        }
        if ck.crate_version != env!("CARGO_PKG_VERSION") {
            eprintln!(
                "warning: checkpoint written by granular-drift {}, resuming with {}",
                ck.crate_version,
                env!("CARGO_PKG_VERSION")
            );
        }
        // the embedded scene is validated again, as `drift run` did, dt check included
        let embedded = format!("{file} (embedded scene)");
        let scene = Scene::from_toml_str(&ck.scene_toml, &embedded)?.validate(&embedded)?;
        if scene.hash() != ck.scene_hash {
            return Err(bad(format!(
                "the embedded scene hashes to {}, the checkpoint recorded {}",
                scene.hash(),
                ck.scene_hash
            )));
        }
        crate::build::check_dt(&scene, &ck.engine.state.radius, ck.force)?;
        let end_step = match extra_steps {
            Some(n) if n > MAX_RESUME_STEPS => {
                return Err(crate::util::error::SceneError::invalid(
                    &file,
                    "--steps",
                    n,
                    format!("must be at most {MAX_RESUME_STEPS} (1e11) steps"),
                )
                .into())
            }
            Some(n) => ck.engine.step.checked_add(n).ok_or_else(|| {
                crate::util::error::SceneError::invalid(
                    &file,
                    "--steps",
                    n,
                    format!(
                        "step {} + {n} overflows a 64-bit step count",
                        ck.engine.step
                    ),
                )
            })?,
            None => ck.end_step,
        };
        let dir = path
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."));
        let lock = lock_dir(&dir)?;
        let bopts = BuildOptions {
            threads: ck.threads,
            force: ck.force,
            base_dir: ck.base_dir.clone(),
            ..BuildOptions::default()
        };
        crate::build::check_threads(&file, ck.threads)?;
        let cfg = sim_config(&scene, &ck.engine.state, &bopts);
        let sim = Simulation::restore(ck.engine.clone(), cfg).map_err(|e| match e {
            RunError::Checkpoint { message, .. } => RunError::Checkpoint {
                file: file.clone(),
                message,
            },
            e => e,
        })?;
        let projection = project_outputs(
            &scene,
            sim.state.len(),
            ck.engine.step,
            end_step,
            Some(bytes.len() as u64),
        );
        let free_bytes = check_free_space(&dir, &projection, free)?;
        let outputs = Outputs::open(&scene, &dir, Some(&ck))?;
        Ok(Runner {
            scene,
            scene_file: ck.scene_file,
            sim,
            end_step,
            opts: RunOptions {
                out_dir: dir,
                build: bopts,
                progress,
                overwrite: false,
            },
            outputs,
            wall_before: ck.wall_seconds,
            resumed_from: Some(path.to_path_buf()),
            run_id: ck.run_id,
            projection,
            free_bytes,
            _lock: lock,
        })
    }

    /// Write a checkpoint now (atomically); returns its path.
    pub fn checkpoint(&mut self, wall: f64) -> Result<PathBuf, RunError> {
        let [(ts, ts_hash), (dump, dump_hash)] = self.outputs.flush()?;
        let ck = Checkpoint {
            format: CHECKPOINT_VERSION,
            crate_version: env!("CARGO_PKG_VERSION").into(),
            run_id: self.run_id.clone(),
            scene_hash: self.scene.hash(),
            scene_toml: self.scene.to_toml().to_string(),
            scene_file: self.scene_file.clone(),
            base_dir: self.opts.build.base_dir.clone(),
            threads: self.opts.build.threads,
            force: self.opts.build.force,
            end_step: self.end_step,
            engine: self.sim.snapshot(),
            timeseries_bytes: ts,
            dump_bytes: dump,
            timeseries_blake3: ts_hash,
            dump_blake3: dump_hash,
            wall_seconds: wall,
        };
        let bytes = bincode::serialize(&ck).map_err(|e| RunError::Checkpoint {
            file: "checkpoint.bin".into(),
            message: e.to_string(),
        })?;
        let p = self.opts.out_dir.join("checkpoint.bin");
        write_atomic(&p, &crate::util::seal::seal_bytes(&self.run_id, &bytes))?;
        Ok(p)
    }

    /// Run to the end step, writing every output. Errors keep the last good checkpoint.
    pub fn run(&mut self) -> Result<RunSummary, RunError> {
        let t0 = Instant::now();
        let start = self.sim.step;
        let total = self.end_step.saturating_sub(start);
        let bar = if self.opts.progress {
            let b = indicatif::ProgressBar::new(total);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} steps ({per_sec}, eta {eta})",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b
        } else {
            indicatif::ProgressBar::hidden()
        };
        let mut last_ckpt: Option<PathBuf> = self.resumed_from.clone();
        let every = |e: u64, s: u64| s.checked_div(e).map_or(u64::MAX, |q| (q + 1) * e);
        while self.sim.step < self.end_step {
            let s = self.sim.step;
            let next = every(self.outputs.sample_every, s)
                .min(every(self.outputs.dump_every, s))
                .min(every(self.outputs.ckpt_every, s))
                .min(self.end_step)
                .min(s + CHUNK_STEPS);
            // the engine data the columns need, computed in the sampled step only
            let needs = if self.outputs.sample_every > 0 && next % self.outputs.sample_every == 0 {
                self.outputs
                    .ts
                    .as_ref()
                    .map_or(Needs::NONE, |(p, _)| p.needs())
            } else {
                Needs::NONE
            };
            let stepped = if !needs.is_empty() {
                self.sim.run(next - s - 1).and_then(|()| {
                    self.sim.set_needs(needs);
                    let r = self.sim.run(1);
                    self.sim.set_needs(Needs::NONE);
                    r
                })
            } else {
                self.sim.run(next - s)
            };
            // no output or checkpoint of a state that is not finite (the engine checks at its
            // neighbour-list rebuilds; this covers the steps since the last one)
            let stepped = stepped.and_then(|()| self.sim.check_finite());
            if let Err(e) = stepped {
                bar.abandon();
                let _ = self.outputs.flush();
                let note = match &last_ckpt {
                    Some(p) => format!(": {}", p.display()),
                    None => " (none was written yet)".into(),
                };
                return Err(e.with_checkpoint(note));
            }
            self.outputs.on_step(&self.sim)?;
            let st = self.sim.step;
            if self.outputs.ckpt_every > 0
                && st % self.outputs.ckpt_every == 0
                && st < self.end_step
            {
                last_ckpt = Some(self.checkpoint(self.wall_before + t0.elapsed().as_secs_f64())?);
            }
            bar.set_position(st - start);
            if self
                .opts
                .build
                .cancel
                .as_ref()
                .is_some_and(|c| c.load(Ordering::SeqCst))
            {
                bar.abandon();
                let p = self.checkpoint(self.wall_before + t0.elapsed().as_secs_f64())?;
                return Err(RunError::Interrupted {
                    step: st,
                    checkpoint: p,
                });
            }
        }
        bar.finish_and_clear();
        let wall = self.wall_before + t0.elapsed().as_secs_f64();
        self.checkpoint(wall)?;
        let summary = RunSummary {
            run_id: self.run_id.clone(),
            scene: self.scene_file.clone(),
            scene_hash: self.scene.hash(),
            seed: self.scene.seed(),
            crate_version: env!("CARGO_PKG_VERSION").into(),
            grains: self.sim.state.len(),
            steps: self.sim.step,
            dt: self.sim.dt,
            simulated_seconds: self.sim.time(),
            wall_seconds: wall,
            threads: self.sim.threads(),
            neighbor_rebuilds: self.sim.nl.rebuilds,
            final_state_digest: self.sim.state.digest(),
        };
        let json = serde_json::to_string_pretty(&summary).map_err(|e| RunError::Io {
            file: "meta.json".into(),
            message: e.to_string(),
        })?;
        write_atomic(&self.opts.out_dir.join("meta.json"), json.as_bytes())?;
        Ok(summary)
    }
}
