//! Statistics of the full cylindrical cell (`experiments/scenes/cylinder3d.toml`: 2600 grains
//! poured and settled in the funnel-based cylinder under a lid, Gamma = 19.5, f = 200 Hz)
//! against LAMMPS (`lmp`, 29 Sep 2021) run from the deck the writer makes for the same settled
//! state.
//!
//! The trajectories diverge by chaos within a fraction of a second, so the test compares
//! window statistics, and measures the spread they have for that reason alone: our engine is
//! run from the same state and from three copies with one grain's x moved by one ulp (the
//! project's chaos control). LAMMPS, whose rounding differs from ours, is one more member of
//! that ensemble if the two codes have the same physics. The rule, fixed before the first run:
//! for each statistic `s`, with the four runs' mean `m` and standard deviation `sd`, LAMMPS must
//! fall inside the two-sided 99 % prediction interval of one new draw,
//! `|s_lammps - m| <= t_{0.995, 3} sd sqrt(1 + 1/4)` (Student's t with 3 degrees of freedom,
//! [`T_9950_3DOF`]), and the ensemble must not be degenerate (`sd > 0`: the perturbed runs did
//! diverge). The bound is the ensemble's own spread; it is never widened to pass.
//!
//! Statistics, sampled every [`EVERY`] steps over the window after [`TRANSIENT_STEPS`] and
//! averaged over it: the packing height `<z>` (mean grain height, m), the translational kinetic
//! energy per grain (J), the coordination `Z` (neighbour margin 0.1 R), and the collective
//! rotation `Omega_c` (rad/s, [`granular_drift::observe::swirl::collective_rotation`]).
//!
//! Cost: the 0.5 s settle (about 40 k steps), then 4 runs of ours and one of LAMMPS over
//! [`TRANSIENT_STEPS`] + [`WINDOW_STEPS`] steps: about a minute on 2 cores.
//! Without `lmp` the test says so and passes, unless REQUIRE_LAMMPS=1.

// `!(x > 0.0)` rejects NaN too, on purpose
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod common;

use common::TempDir;
use granular_drift::build::{build_file, sim_config, BuildOptions};
use granular_drift::engine::Simulation;
use granular_drift::interop::crosscheck::{lammps_available, perturb_grain_one_ulp};
use granular_drift::interop::lammps::{deck, read_dump, DeckOptions};
use granular_drift::model::state::{sphere_mass, State};
use granular_drift::observe::swirl::collective_rotation;
use std::path::Path;
use std::process::Command;

/// Steps discarded after the common start (0.1 s, 20 vibration periods).
const TRANSIENT_STEPS: u64 = 7400;
/// Steps of the measured window (0.3 s, 60 vibration periods).
const WINDOW_STEPS: u64 = 22_200;
/// Sampling interval, steps.
const EVERY: u64 = 200;
/// Our ensemble: the unperturbed run and one-ulp perturbations of these grain indices.
const PERTURBED: [usize; 3] = [0, 1300, 2599];
/// Student's t quantile `t_{0.995}` with 3 degrees of freedom (two-sided 99 %).
const T_9950_3DOF: f64 = 5.841;
/// Neighbour margin of `Z`, as a fraction of the radius (the claims' value).
const DELTA_FRACTION: f64 = 0.1;

const NAMES: [&str; 4] = ["mean_z", "ke_per_grain", "coordination", "omega_c"];

fn have_lammps() -> bool {
    if lammps_available() {
        return true;
    }
    if std::env::var("REQUIRE_LAMMPS").as_deref() == Ok("1") {
        panic!("REQUIRE_LAMMPS=1 but `lmp` cannot be started (apt-get install lammps)");
    }
    eprintln!("SKIPPED: `lmp` not found");
    false
}

/// The four statistics of one sample: positions, velocities, radii, density.
fn sample(pos: &[[f64; 3]], vel: &[[f64; 3]], rad: &[f64], rho: f64) -> [f64; 4] {
    let n = pos.len() as f64;
    let mean_z = pos.iter().map(|x| x[2]).sum::<f64>() / n;
    let ke = pos
        .iter()
        .zip(vel)
        .zip(rad)
        .map(|((_, v), r)| 0.5 * sphere_mass(*r, rho) * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]))
        .sum::<f64>()
        / n;
    // Z = N^-1 sum_{i != j} Theta(R_i + R_j + delta - |r_ij|), every pair counted twice
    let mut pairs = 0usize;
    for i in 0..pos.len() {
        for j in i + 1..pos.len() {
            let d = DELTA_FRACTION * rad[i].min(rad[j]);
            let s = rad[i] + rad[j] + d;
            let dx = pos[i][0] - pos[j][0];
            let dy = pos[i][1] - pos[j][1];
            let dz = pos[i][2] - pos[j][2];
            if dx * dx + dy * dy + dz * dz < s * s {
                pairs += 1;
            }
        }
    }
    [
        mean_z,
        ke,
        2.0 * pairs as f64 / n,
        collective_rotation(pos, vel),
    ]
}

/// Window means of the samples.
fn means(samples: &[[f64; 4]]) -> [f64; 4] {
    let mut m = [0.0; 4];
    for s in samples {
        for a in 0..4 {
            m[a] += s[a] / samples.len() as f64;
        }
    }
    m
}

/// Our engine from `st` for the whole horizon; the window means.
fn ours(valid: &granular_drift::scene::ValidScene, st: State) -> [f64; 4] {
    let opts = BuildOptions {
        threads: 1,
        ..Default::default()
    };
    let cfg = sim_config(valid, &st, &opts);
    let mut sim = Simulation::new(st, cfg).expect("simulation");
    let rho = valid.density();
    sim.run(TRANSIENT_STEPS).expect("transient");
    let mut s = Vec::new();
    for _ in 0..WINDOW_STEPS / EVERY {
        sim.run(EVERY).expect("window");
        s.push(sample(
            &sim.state.pos,
            &sim.state.vel,
            &sim.state.radius,
            rho,
        ));
    }
    means(&s)
}

#[test]
fn full_cylinder_cell_statistics_agree_with_lammps_within_the_chaos_spread() {
    if !have_lammps() {
        return;
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let (valid, sim) = build_file(
        &root.join("experiments/scenes/cylinder3d.toml"),
        "cylinder3d.toml",
        false,
    )
    .expect("the cylinder scene builds");
    let st = sim.state.clone();
    let rho = valid.density();
    assert_eq!(st.len(), 2600);
    let steps = TRANSIENT_STEPS + WINDOW_STEPS;
    let d = deck(
        &valid,
        &st,
        "cylinder3d.toml",
        &DeckOptions {
            steps,
            dump_every: EVERY,
            data_file: "data.lmp".into(),
            dump_file: "dump.txt".into(),
        },
    )
    .expect("deck");
    let dir = TempDir::new("xc-cylinder-stats");
    std::fs::write(dir.path().join("in.lammps"), &d.input).expect("write deck");
    std::fs::write(dir.path().join("data.lmp"), &d.data).expect("write data");
    // LAMMPS in its own process while our ensemble runs
    let lmp = Command::new("lmp")
        .args(["-in", "in.lammps", "-log", "none", "-screen", "none"])
        .current_dir(dir.path())
        .spawn()
        .expect("start lmp");
    let mut starts = vec![st.clone()];
    starts.extend(PERTURBED.iter().map(|&k| perturb_grain_one_ulp(&st, k)));
    let ens: Vec<[f64; 4]> = std::thread::scope(|s| {
        let hs: Vec<_> = starts
            .into_iter()
            .map(|x| {
                let v = &valid;
                s.spawn(move || ours(v, x))
            })
            .collect();
        hs.into_iter().map(|h| h.join().expect("run")).collect()
    });
    let out = lmp.wait_with_output().expect("lmp");
    assert!(out.status.success(), "lmp failed: {out:?}");
    let text = std::fs::read_to_string(dir.path().join("dump.txt")).expect("dump");
    let frames = read_dump(&text).expect("parse dump");
    // columns after id: radius, xu yu zu, vx vy vz, omega
    let lam: Vec<[f64; 4]> = frames
        .iter()
        .filter(|f| f.step > TRANSIENT_STEPS)
        .map(|f| {
            let rad: Vec<f64> = f.rows.iter().map(|r| r.1[0]).collect();
            let pos: Vec<[f64; 3]> = f.rows.iter().map(|r| [r.1[1], r.1[2], r.1[3]]).collect();
            let vel: Vec<[f64; 3]> = f.rows.iter().map(|r| [r.1[4], r.1[5], r.1[6]]).collect();
            assert_eq!(pos.len(), 2600, "LAMMPS lost grains at step {}", f.step);
            sample(&pos, &vel, &rad, rho)
        })
        .collect();
    assert_eq!(lam.len() as u64, WINDOW_STEPS / EVERY);
    let lam = means(&lam);
    let m = ens.len() as f64;
    let mut failures = Vec::new();
    for a in 0..4 {
        let xs: Vec<f64> = ens.iter().map(|e| e[a]).collect();
        let mean = xs.iter().sum::<f64>() / m;
        let sd = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (m - 1.0)).sqrt();
        let bound = T_9950_3DOF * sd * (1.0 + 1.0 / m).sqrt();
        let dev = (lam[a] - mean).abs();
        eprintln!(
            "{:>13}: LAMMPS {:.6e}, ours {:.6e} (sd {:.3e}, members {:?}), |diff| {:.3e}, bound {:.3e} ({:.2} of it)",
            NAMES[a],
            lam[a],
            mean,
            sd,
            xs,
            dev,
            bound,
            dev / bound
        );
        if !(sd > 0.0) {
            failures.push(format!("{}: the perturbed runs did not diverge", NAMES[a]));
        }
        if !(dev <= bound) {
            failures.push(format!(
                "{}: LAMMPS {:e} outside ours {mean:e} +- {bound:e}",
                NAMES[a], lam[a]
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
