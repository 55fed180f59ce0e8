//! Running a scene with its outputs: `timeseries.csv`, an optional LAMMPS text dump,
//! `meta.json`, atomic checkpoints, a progress bar, Ctrl-C handling and resume.
//!
//! Output directory layout:
//! * `timeseries.csv`: `#` lines documenting each column and its unit, then a CSV header
//!   `step,t,<observables...>` and one row per sample (the first at t = 0);
//! * `dump.lammpstrj`: LAMMPS text dump (`id type radius x y z vx vy vz wx wy wz`, wrapped
//!   positions), which OVITO opens;
//! * `checkpoint.bin`: the latest checkpoint (written to a temporary file, fsynced, renamed);
//! * `meta.json`: seed, scene hash, crate version, steps, wall seconds, final digest.

use crate::build::{build_valid, sim_config, BuildOptions};
use crate::engine::{EngineSnapshot, Needs, Simulation};
use crate::observe::TimeSeries;
use crate::scene::{Scene, ValidScene};
use crate::util::error::RunError;
use serde::{Deserialize, Serialize};
use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Set by the Ctrl-C handler; the run loop checkpoints and stops when it sees it.
pub static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Install the Ctrl-C handler (once per process).
pub fn install_ctrlc() {
    let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::SeqCst));
}

/// Steps between progress/interrupt checks.
const CHUNK_STEPS: u64 = 2000;

/// Checkpoint format version.
const CHECKPOINT_VERSION: u32 = 1;

/// A checkpoint on disk.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Checkpoint {
    pub format: u32,
    pub crate_version: String,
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
    pub wall_seconds: f64,
}

/// Options of `drift run`.
#[derive(Debug, Clone)]
pub struct RunOptions {
    pub out_dir: PathBuf,
    pub build: BuildOptions,
    pub progress: bool,
}

/// What a finished run reports.
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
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

/// Write `bytes` to `path` atomically ([`crate::util::fs::write_atomic`]), as a [`RunError`].
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), RunError> {
    crate::util::fs::write_atomic(path, bytes).map_err(|e| RunError::io(path, e))
}

struct Outputs {
    dir: PathBuf,
    ts: Option<(TimeSeries, BufWriter<File>)>,
    dump: Option<BufWriter<File>>,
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
        let open = |name: &str, keep: Option<u64>| -> Result<BufWriter<File>, RunError> {
            let p = dir.join(name);
            let f = match keep {
                Some(len) => {
                    let f = OpenOptions::new()
                        .write(true)
                        .open(&p)
                        .map_err(|e| RunError::io(&p, e))?;
                    f.set_len(len).map_err(|e| RunError::io(&p, e))?;
                    let mut f = f;
                    use std::io::Seek;
                    f.seek(std::io::SeekFrom::End(0))
                        .map_err(|e| RunError::io(&p, e))?;
                    f
                }
                None => File::create(&p).map_err(|e| RunError::io(&p, e))?,
            };
            Ok(BufWriter::new(f))
        };
        let ts = if !o.observables.is_empty() && sample_every > 0 {
            let probe = TimeSeries::new(&o.observables);
            let mut w = open("timeseries.csv", resume.map(|c| c.timeseries_bytes))?;
            if resume.is_none() {
                w.write_all(probe.header().as_bytes())
                    .map_err(|e| RunError::io(&dir.join("timeseries.csv"), e))?;
            }
            Some((probe, w))
        } else {
            None
        };
        let dump = if dump_every > 0 {
            Some(open("dump.lammpstrj", resume.map(|c| c.dump_bytes))?)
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

    /// Flush and fsync both outputs; returns their lengths in bytes.
    fn flush(&mut self) -> Result<(u64, u64), RunError> {
        fn sync(w: &mut BufWriter<File>, p: &Path) -> Result<u64, RunError> {
            w.flush().map_err(|e| RunError::io(p, e))?;
            w.get_ref().sync_data().map_err(|e| RunError::io(p, e))?;
            Ok(w.get_ref()
                .metadata()
                .map_err(|e| RunError::io(p, e))?
                .len())
        }
        let ts = match &mut self.ts {
            Some((_, w)) => sync(w, &self.dir.join("timeseries.csv"))?,
            None => 0,
        };
        let dump = match &mut self.dump {
            Some(w) => sync(w, &self.dir.join("dump.lammpstrj"))?,
            None => 0,
        };
        Ok((ts, dump))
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
}

impl Runner {
    /// Validate a scene, build its simulation and open its outputs.
    pub fn new(scene: Scene, scene_file: &str, opts: RunOptions) -> Result<Runner, RunError> {
        let scene = scene.validate(scene_file)?;
        let sim = build_valid(&scene, &opts.build)?;
        let outputs = Outputs::open(&scene, &opts.out_dir, None)?;
        let end_step = scene.steps();
        let mut r = Runner {
            scene,
            scene_file: scene_label(scene_file),
            sim,
            end_step,
            opts,
            outputs,
            wall_before: 0.0,
            resumed_from: None,
        };
        r.outputs.on_step(&r.sim)?;
        Ok(r)
    }

    /// Continue from a checkpoint file; `extra_steps` runs that many steps more than the
    /// checkpoint's step instead of up to its planned end.
    pub fn resume(
        path: &Path,
        extra_steps: Option<u64>,
        progress: bool,
    ) -> Result<Runner, RunError> {
        let file = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| RunError::io(path, e))?;
        let ck: Checkpoint = bincode::deserialize(&bytes).map_err(|e| RunError::Checkpoint {
            file: file.clone(),
            message: e.to_string(),
        })?;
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
        let embedded = format!("{file} (embedded scene)");
        let scene = Scene::from_toml_str(&ck.scene_toml, &embedded)?.validate(&embedded)?;
        let bopts = BuildOptions {
            threads: ck.threads,
            force: ck.force,
            base_dir: ck.base_dir.clone(),
            ..BuildOptions::default()
        };
        let cfg = sim_config(&scene, &ck.engine.state, &bopts);
        let sim = Simulation::restore(ck.engine.clone(), cfg).map_err(|e| match e {
            RunError::Checkpoint { message, .. } => RunError::Checkpoint {
                file: file.clone(),
                message,
            },
            e => e,
        })?;
        let dir = path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."));
        let outputs = Outputs::open(&scene, &dir, Some(&ck))?;
        let end_step = match extra_steps {
            Some(n) => sim.step + n,
            None => ck.end_step,
        };
        Ok(Runner {
            scene,
            scene_file: ck.scene_file,
            sim,
            end_step,
            opts: RunOptions {
                out_dir: dir,
                build: bopts,
                progress,
            },
            outputs,
            wall_before: ck.wall_seconds,
            resumed_from: Some(path.to_path_buf()),
        })
    }

    /// Write a checkpoint now (atomically); returns its path.
    pub fn checkpoint(&mut self, wall: f64) -> Result<PathBuf, RunError> {
        let (ts, dump) = self.outputs.flush()?;
        let ck = Checkpoint {
            format: CHECKPOINT_VERSION,
            crate_version: env!("CARGO_PKG_VERSION").into(),
            scene_toml: self.scene.to_toml().to_string(),
            scene_file: self.scene_file.clone(),
            base_dir: self.opts.build.base_dir.clone(),
            threads: self.opts.build.threads,
            force: self.opts.build.force,
            end_step: self.end_step,
            engine: self.sim.snapshot(),
            timeseries_bytes: ts,
            dump_bytes: dump,
            wall_seconds: wall,
        };
        let bytes = bincode::serialize(&ck).map_err(|e| RunError::Checkpoint {
            file: "checkpoint.bin".into(),
            message: e.to_string(),
        })?;
        let p = self.opts.out_dir.join("checkpoint.bin");
        write_atomic(&p, &bytes)?;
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
            if INTERRUPTED.load(Ordering::SeqCst) {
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
