//! `bench_rotation`: what the rotation probe ([`granular_drift::observe::rotation`]) costs. One
//! claim run (quasi2d_random, Gamma 0.7, seed 1) with and without
//! `Probes::rotations`, each in its own child process, in interleaved pairs; prints the wall
//! time of every child process, the median ratio with/without over the pairs, and checks that
//! both runs give the same drift bit for bit.

use clap::Parser;
use granular_drift::observe::rotation::RotationOptions;
use granular_drift::scene::Scene;
use granular_drift::study::claims::run::{DemRun, Probes, Timing, SAMPLE_SECONDS};
use granular_drift::util::stats;
use std::path::PathBuf;
use std::process::{Command, ExitCode};
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "bench_rotation",
    about = "Cost of the rotation probe: whole-process wall time of one claim run (quasi2d_random, \
Gamma 0.7, 0.5 s transient + 4 s measured after the scene's 1 s settling) with and without the \
angles accumulated every step, in interleaved child processes; median ratio over the pairs"
)]
struct Cli {
    /// Pairs of runs (with, without).
    #[arg(long, default_value_t = 5)]
    pairs: usize,
    /// Measured simulated seconds per run.
    #[arg(long, default_value_t = 4.0)]
    time: f64,
    /// The scene file.
    #[arg(long, default_value = "experiments/scenes/quasi2d_random.toml")]
    scene: PathBuf,
    /// Internal: run one member, `on` or `off`, and print its drift.
    #[arg(long, hide = true)]
    child: Option<String>,
}

fn member(cli: &Cli, on: bool) -> Result<DemRun, String> {
    let scene = Scene::from_file(&cli.scene).map_err(|e| e.to_string())?;
    let timing = Timing {
        transient: 0.5,
        measure: cli.time,
        block: 1.0,
        sample: SAMPLE_SECONDS,
    };
    let probes = Probes {
        rotations: on.then_some(RotationOptions {
            trace_every: Some(0.05),
            trace_stride: None,
        }),
        ..Default::default()
    };
    DemRun::new("random", &scene, 0.7, 1, timing, probes)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Some(mode) = &cli.child {
        let on = mode == "on";
        return match member(&cli, on).and_then(|m| m.execute()) {
            Ok(r) => {
                println!("{:?} {:?}", r.vx_mean.to_bits(), r.vx_blocks);
                // the process's own CPU time (user + system) on the last line
                println!(
                    "{}",
                    granular_drift::study::claims::harness::process_cpu_seconds()
                        .unwrap_or(f64::NAN)
                );
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("bench_rotation: {e}");
                ExitCode::FAILURE
            }
        };
    }
    let exe = match std::env::current_exe() {
        Ok(e) => e,
        Err(e) => {
            eprintln!("bench_rotation: cannot find own executable: {e}");
            return ExitCode::FAILURE;
        }
    };
    // (wall s, the run's drift as text, the child's CPU s)
    let one = |mode: &str| -> Result<(f64, String, f64), String> {
        let t = Instant::now();
        let out = Command::new(&exe)
            .args(["--child", mode, "--time", &cli.time.to_string()])
            .arg("--scene")
            .arg(&cli.scene)
            .output()
            .map_err(|e| format!("child: {e}"))?;
        if !out.status.success() {
            return Err(String::from_utf8_lossy(&out.stderr).into_owned());
        }
        let wall = t.elapsed().as_secs_f64();
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        let (drift, cpu) = text.trim_end().rsplit_once('\n').unwrap_or((&text, "NaN"));
        Ok((
            wall,
            drift.to_string(),
            cpu.trim().parse().unwrap_or(f64::NAN),
        ))
    };
    let (mut ratios, mut cpu_ratios) = (Vec::new(), Vec::new());
    let (mut with, mut without) = (Vec::new(), Vec::new());
    for p in 0..cli.pairs {
        // alternate which one goes first, so a drifting machine load favours neither
        let order = if p % 2 == 0 {
            ["on", "off"]
        } else {
            ["off", "on"]
        };
        let mut got = [(0.0, String::new(), 0.0), (0.0, String::new(), 0.0)];
        for m in order {
            match one(m) {
                Ok(r) => got[usize::from(m == "off")] = r,
                Err(e) => {
                    eprintln!("bench_rotation: {e}");
                    return ExitCode::FAILURE;
                }
            }
        }
        if got[0].1 != got[1].1 {
            eprintln!("bench_rotation: the drift differs with the probe: {got:?}");
            return ExitCode::FAILURE;
        }
        println!(
            "pair {p}: wall with {:.2} s, without {:.2} s, ratio {:.4}; CPU with {:.2} s, without {:.2} s, ratio {:.4}",
            got[0].0,
            got[1].0,
            got[0].0 / got[1].0,
            got[0].2,
            got[1].2,
            got[0].2 / got[1].2
        );
        with.push(got[0].0);
        without.push(got[1].0);
        ratios.push(got[0].0 / got[1].0);
        cpu_ratios.push(got[0].2 / got[1].2);
    }
    println!(
        "median wall: with {:.2} s, without {:.2} s; median ratio with/without: wall {:.4}, CPU {:.4} over {} pairs (drift identical in every pair)",
        stats::median(&with),
        stats::median(&without),
        stats::median(&ratios),
        stats::median(&cpu_ratios),
        cli.pairs
    );
    ExitCode::SUCCESS
}
