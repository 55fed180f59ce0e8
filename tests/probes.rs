//! Observables that need extra data (wall forces recorded on the sampled steps, a fresh cell
//! list for the coordination number) must not change the dynamics, and must measure what they
//! say: on average the bottom plate carries the packing's weight.

mod common;

use granular_drift::run::{RunOptions, Runner};
use granular_drift::scene::Duration;
use granular_drift::scene::Scene;
use std::path::Path;

/// Run a short quasi2d_random with these columns: (digest, rows, header, weight in N).
fn run(columns: &[&str], dir: &str) -> (String, Vec<Vec<f64>>, Vec<String>, f64) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/scenes/quasi2d_random.toml");
    let mut s = Scene::from_file(&p).expect("scene");
    if let granular_drift::scene::ParticlesSpec::Poured(granular_drift::scene::PouredSpec {
        settle_time,
        ..
    }) = &mut s.particles
    {
        *settle_time = 0.5;
    }
    s.run.duration = Duration {
        steps: Some(40_000),
        seconds: None,
    };
    s.output.observables = columns.iter().map(|c| c.to_string()).collect();
    s.output.checkpoint_interval = None;
    let out = common::TempDir::new(&format!("probes-{dir}"));
    let mut r = Runner::new(
        s,
        "quasi2d_random",
        RunOptions {
            out_dir: out.to_path_buf(),
            build: Default::default(),
            progress: false,
            overwrite: false,
        },
    )
    .expect("build");
    let weight: f64 = r.sim.state.mass.iter().sum::<f64>() * 9.81;
    let digest = r.run().expect("run").final_state_digest;
    let text = std::fs::read_to_string(out.join("timeseries.csv")).expect("csv");
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<String> = lines
        .next()
        .expect("header")
        .split(',')
        .map(str::to_string)
        .collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().expect("number")).collect())
        .collect();
    (digest, rows, header, weight)
}

#[test]
fn recording_probes_do_not_change_the_dynamics_and_the_plate_carries_the_weight() {
    let (plain, _, _, _) = run(&["vx_cm"], "plain");
    let (rec, rows, h, weight) = run(
        &[
            "vx_cm",
            "coordination",
            "plate_normal_force",
            "plate_tangential_force_x",
            "bottom_vx",
        ],
        "rec",
    );
    assert_eq!(
        plain, rec,
        "recorded wall forces and extra probes must not change the state"
    );
    let col = |name: &str| h.iter().position(|c| c == name).expect(name);
    let (n, z) = (col("plate_normal_force"), col("coordination"));
    // skip t = 0 (set-up forces are not recorded) and average over the 0.54 s of samples
    let samples = &rows[1..];
    let mean_n = samples.iter().map(|r| r[n]).sum::<f64>() / samples.len() as f64;
    let mean_z = samples.iter().map(|r| r[z]).sum::<f64>() / samples.len() as f64;
    // time average of the plate force equals the weight up to the change of momentum of the
    // packing over the window (its centre of mass moves by microns at ~mm/s): 2 % is generous
    assert!(
        (mean_n / weight - 1.0).abs() < 0.02,
        "plate force {mean_n} N against weight {weight} N"
    );
    // a settled 2D-like packing has 2 to 6 neighbours per grain within delta
    assert!(mean_z > 2.0 && mean_z < 6.0, "coordination {mean_z}");
}
