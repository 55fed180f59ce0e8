//! Shared fixtures of the tests: the paper's contact laws (as [`Coeffs`] and as scene TOML),
//! temporary directories ([`TempDir`]), construction helpers of the validation ladder
//! (`tests/ladder_*.rs`), impacts and gases; [`claims`]: the fixtures of the claim tests.
//!
//! Every test file includes this module with `mod common;`, so helpers a given file does not
//! use would warn: hence the `dead_code` allowance.
#![allow(dead_code)]
// Index loops over the three axes read like the formulas they implement (as in the library).
#![allow(clippy::needless_range_loop)]

use granular_drift::build::BuildOptions;
use granular_drift::engine::{SimConfig, Simulation};
use granular_drift::model::contact::Coeffs;
use granular_drift::model::neighbor::BoxGeom;
use granular_drift::model::state::State;
use granular_drift::model::walls::{Motion, Wall};
use granular_drift::scene::Scene;
use std::path::{Path, PathBuf};

pub mod claims;

/// Grain density, kg/m^3 (DESIGN.md section 8: reproduces t_ray = 6.75e-5 s for R = 2 mm).
pub const RHO: f64 = 8000.0;
/// The paper's time step, s (0.2 t_ray).
pub const PAPER_DT: f64 = 1.35e-5;
/// Standard gravity used by the scenes, m/s^2.
pub const G: f64 = 9.81;

/// Steel-steel law of the supplement's table.
pub const GRAIN_GRAIN: Coeffs = Coeffs {
    kn: 153e6,
    kt: 190e6,
    gamma_n: 3.1e4,
    gamma_t: 9.3e3,
    mu: 0.5,
};

/// Steel-PMMA law of the supplement's table (the vibrating plates).
pub const GRAIN_PLATE: Coeffs = Coeffs {
    kn: 61.7e6,
    kt: 72.5e6,
    gamma_n: 1.2e7,
    gamma_t: 1.0e5,
    mu: 0.5,
};

/// The steel-steel law of the supplement's table as a scene's `[contacts.grain_grain]` table
/// (the values of [`GRAIN_GRAIN`]; `paper_law_tables_are_the_coefficients` checks it), for
/// `concat!` into scene text.
#[macro_export]
macro_rules! grain_grain_toml {
    () => {
        "[contacts.grain_grain]\nkn = 153e6\nkt = 190e6\ngamma_n = 3.1e4\ngamma_t = 9.3e3\nmu = 0.5\n"
    };
}

/// The steel-PMMA law of the supplement's table as a scene's `[contacts.plate]` table (the
/// values of [`GRAIN_PLATE`]).
#[macro_export]
macro_rules! grain_plate_toml {
    () => {
        "[contacts.plate]\nkn = 61.7e6\nkt = 72.5e6\ngamma_n = 1.2e7\ngamma_t = 1.0e5\nmu = 0.5\n"
    };
}

/// Counter that makes every [`TempDir`] of a process distinct.
static TEMP_SEQ: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// A fresh, empty directory for one test, `<system temp>/granular-drift-<tag>-<pid>-<n>`:
/// unique per process and call, created now and removed when dropped, unless the test is
/// failing: then it is kept for inspection and its path printed.
pub struct TempDir {
    path: PathBuf,
}

impl TempDir {
    /// Create the directory.
    pub fn new(tag: &str) -> TempDir {
        let n = TEMP_SEQ.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let path =
            std::env::temp_dir().join(format!("granular-drift-{tag}-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir_all(&path)
            .unwrap_or_else(|e| panic!("cannot create {}: {e}", path.display()));
        TempDir { path }
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl std::ops::Deref for TempDir {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.path
    }
}

impl AsRef<Path> for TempDir {
    fn as_ref(&self) -> &Path {
        &self.path
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("kept {} for inspection", self.path.display());
        } else {
            let _ = std::fs::remove_dir_all(&self.path);
        }
    }
}

/// Only the normal elastic part of a law: no damping, no friction.
pub fn elastic_only(c: Coeffs) -> Coeffs {
    Coeffs {
        kn: c.kn,
        kt: 0.0,
        gamma_n: 0.0,
        gamma_t: 0.0,
        mu: 0.0,
    }
}

/// The normal part of a law (elastic + damping), without friction.
pub fn normal_only(c: Coeffs) -> Coeffs {
    Coeffs {
        kt: 0.0,
        gamma_t: 0.0,
        mu: 0.0,
        ..c
    }
}

/// Mass of a solid sphere of radius `r` at density [`RHO`], kg.
pub fn mass(r: f64) -> f64 {
    granular_drift::model::state::sphere_mass(r, RHO)
}

/// A configuration with no walls, no gravity, a non-periodic box `[-l, l]^3`. Keep `l` small:
/// the cell grid has `(2 l / cutoff)^3` cells whatever the number of grains.
pub fn open_config(dt: f64, c: Coeffs, l: f64) -> SimConfig {
    SimConfig {
        dt,
        geom: BoxGeom {
            lo: [-l; 3],
            hi: [l; 3],
            periodic: [false; 3],
        },
        gravity: [0.0; 3],
        grain_grain: c,
        surfaces: Vec::new(),
        walls: vec![],
        skin: 2e-4,
        max_overlap_fraction: 0.1,
        threads: 1,
        force_friction_kernel: false,
    }
}

/// A static flat wall at `z = 0` with grains on its `+z` side.
pub fn floor(c: Coeffs) -> Wall {
    Wall {
        name: "floor".into(),
        axis: 2,
        sign: 1.0,
        p0: 0.0,
        motion: Motion::STATIC,
        coeffs: c,
        frictional: c.mu > 0.0 && (c.kt > 0.0 || c.gamma_t > 0.0),
        contact: "plate".into(),
        history: vec![],
    }
}

/// Outcome of one binary impact, measured step by step (the library's measurement, which
/// `accuracy_cost` uses too).
pub use granular_drift::study::impact::Impact;

/// Run `sim` one step at a time, with `overlap(sim)` the signed overlap of the one contact
/// (negative while apart) and `vn(sim)` the normal relative velocity (positive = separating),
/// until the contact has opened again ([`granular_drift::study::impact::follow_impact`]).
/// Panics if the grains do not start apart and approaching, or if the contact never closes or
/// never opens within `max_steps`.
pub fn follow_impact(
    sim: &mut Simulation,
    overlap: impl Fn(&Simulation) -> f64,
    vn: impl Fn(&Simulation) -> f64,
    max_steps: u64,
) -> Impact {
    granular_drift::study::impact::follow_impact(sim, overlap, vn, max_steps)
        .unwrap_or_else(|e| panic!("impact: {e}"))
}

/// Head-on impact of two grains of radius `r` along x at relative speed `v` (each moves at
/// `v/2` towards the other), starting `2 v dt` apart, with law `c`, time step `dt`, no gravity.
pub fn head_on(c: Coeffs, r: f64, v: f64, dt: f64, max_overlap_fraction: f64) -> Impact {
    let mut st = State::default();
    let gap = 2.0 * v * dt;
    let x = r + 0.5 * gap;
    st.push(r, RHO, [-x, 0.0, 0.0], [0.5 * v, 0.0, 0.0], [0.0; 3]);
    st.push(r, RHO, [x, 0.0, 0.0], [-0.5 * v, 0.0, 0.0], [0.0; 3]);
    let mut cfg = open_config(dt, c, 0.1);
    cfg.max_overlap_fraction = max_overlap_fraction;
    let mut sim = Simulation::new(st, cfg).expect("two-grain simulation");
    follow_impact(
        &mut sim,
        |s| 2.0 * r - (s.state.pos[1][0] - s.state.pos[0][0]),
        |s| s.state.vel[1][0] - s.state.vel[0][0],
        100_000_000,
    )
}

/// One grain of radius `r` hitting the static plate `z = 0` head-on at speed `v`, starting
/// `2 v dt` above it, no gravity.
pub fn plate_impact(c: Coeffs, r: f64, v: f64, dt: f64, max_overlap_fraction: f64) -> Impact {
    let mut st = State::default();
    st.push(
        r,
        RHO,
        [0.0, 0.0, r + 2.0 * v * dt],
        [0.0, 0.0, -v],
        [0.0; 3],
    );
    let mut cfg = open_config(dt, normal_only(GRAIN_GRAIN), 0.1);
    cfg.max_overlap_fraction = max_overlap_fraction;
    cfg.geom.lo[2] = 0.0;
    cfg.walls = vec![floor(c)];
    let mut sim = Simulation::new(st, cfg).expect("grain-plate simulation");
    follow_impact(
        &mut sim,
        |s| r - s.state.pos[0][2],
        |s| s.state.vel[0][2],
        100_000_000,
    )
}

/// Path of a scene shipped with the crate.
#[macro_export]
macro_rules! scene_path {
    ($name:literal) => {
        concat!(env!("CARGO_MANIFEST_DIR"), "/experiments/scenes/", $name)
    };
}

/// Load and parse a scene file (not validated).
pub fn load_scene(path: &str) -> Scene {
    let text = std::fs::read_to_string(path).expect("read scene");
    Scene::from_toml_str(&text, path).expect("parse scene")
}

/// The single-threaded build options of the tests.
pub fn opts() -> BuildOptions {
    BuildOptions {
        threads: 1,
        force: false,
        base_dir: None,
        ..BuildOptions::default()
    }
}

/// Drop the scene's outputs (their intervals must be multiples of `run.dt`, which tests
/// change).
pub fn strip_output(scene: &mut Scene) {
    scene.output = Default::default();
}

/// Kinetic + rotational energy, J.
pub fn kinetic_total(sim: &Simulation) -> f64 {
    granular_drift::observe::kinetic_energy(sim) + granular_drift::observe::rotational_energy(sim)
}

/// True when every position, velocity and angular velocity is finite.
pub fn all_finite(sim: &Simulation) -> bool {
    let s = &sim.state;
    (0..s.len()).all(|k| {
        s.pos[k]
            .iter()
            .chain(&s.vel[k])
            .chain(&s.omega[k])
            .all(|x| x.is_finite())
    })
}

/// One grain of radius `r` hitting the static plate `z = 0` (law `c`) with velocity `vel`
/// (`vel[2] < 0`) and angular velocity `omega`, starting `2 |v_z| dt` above it; gravity off, so
/// kinetic + rotational energy is the whole mechanical energy away from the plate.
pub fn oblique_plate_impact(c: Coeffs, r: f64, vel: [f64; 3], omega: [f64; 3], dt: f64) -> Impact {
    let mut st = State::default();
    st.push(r, RHO, [0.0, 0.0, r - 2.0 * vel[2] * dt], vel, omega);
    let mut cfg = open_config(dt, normal_only(GRAIN_GRAIN), 0.05);
    cfg.geom.lo[2] = 0.0;
    cfg.walls = vec![floor(c)];
    let mut sim = Simulation::new(st, cfg).expect("grain-plate simulation");
    follow_impact(
        &mut sim,
        |s| r - s.state.pos[0][2],
        |s| s.state.vel[0][2],
        100_000_000,
    )
}

/// Side of the periodic cube of the gas tests, m: a power of two, so that adding or removing
/// one period is exact for positions on the grid of [`gas`].
pub const GAS_BOX: f64 = 0.031_25;

/// A dilute-to-dense gas in the fully periodic cube `[0, GAS_BOX)^3`: `n` grains of radii
/// 1.5, 2.0, 2.5 mm in turn, placed by random sequential insertion without overlap, with
/// velocity components uniform in `[-v, v]` and the mean momentum removed. Positions are
/// multiples of `2^-57` m, so `x + GAS_BOX` and `x - GAS_BOX` are exact in f64 (both are
/// integers below `2^53` times `2^-57`). Deterministic: `Pcg64::new(seed, 0x0067_6173)`.
pub fn gas(n: usize, seed: u64, v: f64) -> State {
    use rand::Rng;
    let mut rng = rand_pcg::Pcg64::new(seed as u128, 0x0067_6173);
    let radii = [1.5e-3, 2.0e-3, 2.5e-3];
    let l = GAS_BOX;
    let grid = (2.0f64).powi(-57);
    let cells = 1u64 << 52; // GAS_BOX / grid
    let mut st = State::default();
    for k in 0..n {
        let r = radii[k % 3];
        let mut placed = false;
        for _ in 0..1_000_000 {
            let p: [f64; 3] = std::array::from_fn(|_| rng.gen_range(0..cells) as f64 * grid);
            let clear = (0..st.len()).all(|j| {
                let mut d2 = 0.0;
                for a in 0..3 {
                    let mut d = p[a] - st.pos[j][a];
                    d -= l * (d / l).round();
                    d2 += d * d;
                }
                let s = r + st.radius[j];
                d2 > s * s
            });
            if clear {
                let vel = std::array::from_fn(|_| rng.gen_range(-v..v));
                st.push(r, RHO, p, vel, [0.0; 3]);
                placed = true;
                break;
            }
        }
        assert!(placed, "could not insert grain {k}");
    }
    let m = st.total_mass();
    for a in 0..3 {
        let p: f64 = (0..st.len()).map(|k| st.mass[k] * st.vel[k][a]).sum();
        for k in 0..st.len() {
            st.vel[k][a] -= p / m;
        }
    }
    st
}

/// Fully periodic configuration of the gas tests: no walls, no gravity, law `c`.
pub fn gas_config(dt: f64, c: Coeffs) -> SimConfig {
    SimConfig {
        dt,
        geom: BoxGeom {
            lo: [0.0; 3],
            hi: [GAS_BOX; 3],
            periodic: [true; 3],
        },
        gravity: [0.0; 3],
        grain_grain: c,
        surfaces: Vec::new(),
        walls: vec![],
        skin: 3e-4,
        max_overlap_fraction: 0.1,
        threads: 1,
        force_friction_kernel: false,
    }
}

/// Packing fraction of a state in the gas cube.
pub fn gas_packing_fraction(st: &State) -> f64 {
    let v: f64 = st
        .radius
        .iter()
        .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r * r * r)
        .sum();
    v / GAS_BOX.powi(3)
}
