//! Scene files: everything a run needs, in SI units, as plain serde data.
//!
//! A scene is parsed from TOML with unknown fields rejected ([`Scene::from_toml_str`]), then
//! checked field by field ([`Scene::validate`]), which returns it resolved into model types
//! ([`ValidScene`]: walls with axis, sign, motion and contact law, the particle builder, every
//! count in steps, the box). The build layer takes only a [`ValidScene`], so validation runs once
//! per built run and nothing downstream checks again. Every error names the file, the field
//! path, the bad value and the allowed range:
//!
//! ```text
//! scene.toml:7:7: TOML syntax error: invalid string; expected `"`, `'`
//! scene.toml:5:1: unknown field `run.dtt`, expected one of `dt`, `duration`, ...
//! scene.toml:4:1: missing required field `run.dt`
//! scene.toml:37:57: field `walls[0].motion.frequency`: invalid type: string "100 Hz", expected f64
//! scene.toml: field `particles.grains[1].radius` = -0.002: must be finite and > 0 m
//! scene.toml: grain ids 1 and 2 overlap at the start by 1.000e-3 m = 0.500 of the smaller radius (allowed at most 0.01): ...
//! ```
//!
//! `tests/scenes/bad/` holds one fixture per kind of error, with its expected message.
//!
//! The layer's files: `format` (the serde types), `validate` (one check per table and
//! the limits: [`MAX_STEPS`], [`MAX_SEED`], [`MIN_STEPS_PER_PERIOD`], ...), `valid` (the
//! [`ValidScene`]), `locate` (naming the field of a TOML error), [`start`] (the start checks),
//! [`lattice`] (the hexagonal builder resolved) and [`memory`] (the expected memory against the
//! process's limit).
//!
//! ```toml
//! name = "example"
//! [run]
//! dt = 1.35e-5                 # s
//! duration = { seconds = 2.0 } # or { steps = 1000 }
//! seed = 1
//! gravity = [0.0, 0.0, -9.81]  # m/s^2
//!
//! [grains]
//! density = 8000.0             # kg/m^3
//!
//! [contacts.grain_grain]       # required: grain-grain law
//! kn = 153e6                   # Pa
//! kt = 190e6                   # Pa
//! gamma_n = 3.1e4              # 1/(s m)
//! gamma_t = 9.3e3              # 1/(s m)
//! mu = 0.5
//!
//! [domain]
//! lo = [0.0, 0.0, 0.0]
//! hi = [0.032, 0.005, 0.05]
//! periodic = [true, false, false]
//!
//! [[walls]]
//! name = "bottom"
//! normal = "+z"                # grains are on the +z side of this plane
//! position = 0.0               # m
//! contact = "plate"            # a key of [contacts]
//! motion = { kind = "vibrating", gamma = 1.5, frequency = 100.0 }
//!
//! [particles]
//! builder = "poured"
//! species = [{ radius = 1.5e-3, count = 20 }]
//! settle_time = 1.0
//!
//! [output]
//! observables = ["x_cm", "vx_cm", "kinetic_energy"]
//! sample_interval = 1e-3       # s, a multiple of dt
//! ```

#![warn(missing_docs)]

pub mod columns;
pub mod lattice;
pub mod memory;
pub mod start;

mod format;
mod locate;
mod sweep;
mod valid;
mod validate;

pub use format::{
    CsvSpec, Domain, Duration, GrainMaterial, GrainSpec, HexagonalSpec, ListSpec, MotionSpec,
    OutputSpec, ParticlesSpec, PouredSpec, RunSpec, Scene, Species, SurfaceSpec, VibratingSpec,
    WallSpec,
};
pub use valid::{
    LatticeStart, Output, Particles, Pour, Settle, ValidScene, ValidSurface, ValidWall,
};
pub(crate) use validate::MULTIPLE_TOL;
pub use validate::{
    DENSEST_PACKING, MAX_BOX_CELLS, MAX_GRAINS, MAX_LATTICE_SIDE, MAX_SEED, MAX_STEPS,
    MIN_STEPS_PER_PERIOD,
};

use crate::util::error::SceneError;
use std::path::Path;

/// Largest scene file read, bytes: 64 MiB, about 700000 grains listed inline (larger packings
/// belong in a CSV file, [`CsvSpec`]), so that a scene's text and its parsed tables stay far
/// inside memory.
pub const MAX_SCENE_BYTES: u64 = 64 << 20;

/// Axis index from a letter.
pub fn axis_index(c: char) -> Option<usize> {
    match c {
        'x' => Some(0),
        'y' => Some(1),
        'z' => Some(2),
        _ => None,
    }
}

/// Axis letter from an index.
pub const AXES: [char; 3] = ['x', 'y', 'z'];

/// Parse a wall normal such as `+z` into (axis, sign). Validation does this once per wall
/// ([`ValidWall::axis`], [`ValidWall::sign`]).
pub fn parse_normal(s: &str) -> Option<(usize, f64)> {
    let mut ch = s.chars();
    let sign = match ch.next()? {
        '+' => 1.0,
        '-' => -1.0,
        _ => return None,
    };
    let a = axis_index(ch.next()?)?;
    if ch.next().is_some() {
        return None;
    }
    Some((a, sign))
}

/// Format a number for a message: shortest round-trip form, with an exponent for magnitudes
/// below 1e-3 or from 1e6 up (`1e-5`, `8000.0`, `1.53e8`, `NaN`, `inf`).
pub fn num(v: f64) -> String {
    let a = v.abs();
    if v.is_finite() && a != 0.0 && !(1e-3..1e6).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v:?}")
    }
}

/// Euclidean norm of a vector.
pub(crate) fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// Rayleigh time `t_ray = pi R sqrt(2 (1 + nu) rho / Y) / (0.163 nu + 0.8766)`, s
/// (supplement eq. `tray`, after Rackl et al. 2017).
pub fn rayleigh_time(radius: f64, density: f64, young: f64, poisson: f64) -> f64 {
    std::f64::consts::PI * radius * (2.0 * (1.0 + poisson) * density / young).sqrt()
        / (0.163 * poisson + 0.8766)
}

/// Number of steps in `interval` if it is a positive multiple of `dt` (within a relative
/// 1e-9).
pub fn steps_in(interval: f64, dt: f64) -> Option<u64> {
    if !(interval > 0.0) || !interval.is_finite() {
        return None;
    }
    let n = (interval / dt).round();
    if n >= 1.0 && ((interval / dt) - n).abs() <= MULTIPLE_TOL * n.max(1.0) {
        Some(n as u64)
    } else {
        None
    }
}

/// Read, parse and validate a scene file (the file's path names it in errors). To change a
/// scene before building it, read it with [`Scene::from_file`] instead and let the build
/// validate it, once.
pub fn load_scene(path: &Path) -> Result<ValidScene, SceneError> {
    Scene::from_file(path)?.validate(&path.display().to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = include_str!("../../tests/scenes/base.toml");

    fn err(text: &str) -> String {
        Scene::from_toml_str(text, "t.toml")
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn dotted_and_quoted_keys_are_named() {
        let t = BASE.replace("[run]\n", "[run]\nextra.depth = 3\n");
        assert!(
            err(&t).contains("t.toml:5:1: unknown field `run.extra`"),
            "{}",
            err(&t)
        );
        let t = BASE.replace(
            "mu = 0.5\n\n[contacts.plate]",
            "mu = 0.5\nlaw.name = \"x\"\n\n[contacts.plate]",
        );
        assert!(
            err(&t).contains("unknown field `contacts.grain_grain.law`"),
            "{}",
            err(&t)
        );
        let t = BASE.replace("[grains]\n", "[grains]\n\"den sity\" = 1\n");
        assert!(
            err(&t).contains("unknown field `grains.den sity`"),
            "{}",
            err(&t)
        );
    }

    #[test]
    fn strings_and_comments_do_not_confuse_the_locator() {
        let t = BASE.replace(
            "name = \"base\"",
            "name = \"[[walls]] = {\"\ndescription = '''\n[run]\nx = 1\n'''  # [grains] ]",
        );
        let t = t.replace("position = 0.02", "position = 0.02\ncolour = 1");
        assert!(
            err(&t).contains("unknown field `walls[1].colour`"),
            "{}",
            err(&t)
        );
    }

    #[test]
    fn inline_tables_and_arrays_of_tables() {
        let t = BASE.replace(
            "[contacts.plate]",
            "[contacts.glass]\nkn = 1.0\nkt = 1.0\ngamma_n = 1.0\ngamma_t = 1.0\nmu = \"high\"\n\n[contacts.plate]",
        );
        assert!(
            err(&t).contains("field `contacts.glass.mu`: invalid type: string \"high\""),
            "{}",
            err(&t)
        );
        let t = format!(
            "{BASE}\n[[walls]]\nname = \"third\"\nnormal = \"+y\"\nposition = 0.0\ncontact = \"plate\"\nmotion = {{ kind = \"vibrating\", amplitude = 1e-3, frequency = [1] }}\n"
        );
        assert!(
            err(&t).contains("field `walls[2].motion.frequency`: invalid type: sequence"),
            "{}",
            err(&t)
        );
    }

    #[test]
    fn syntax_errors_give_line_and_column() {
        let t = BASE.replace("seed = 1", "seed = 1 2");
        assert!(
            err(&t).starts_with("t.toml:7:10: TOML syntax error"),
            "{}",
            err(&t)
        );
    }

    /// The base scene with its `[particles]` table replaced by `particles`.
    fn with_particles(particles: &str) -> String {
        let i = BASE.find("[particles]").expect("[particles]");
        let j = BASE.find("[output]").expect("[output]");
        format!("{}{particles}\n\n{}", &BASE[..i], &BASE[j..])
    }

    #[test]
    fn errors_inside_tagged_tables_name_the_field() {
        let poured = with_particles(
            "[particles]\nbuilder = \"poured\"\nspecies = [{ radius = 2e-3, count = 5 }]\nsettle_time = \"long\"",
        );
        assert!(
            err(&poured).contains("field `particles.settle_time`: invalid type: string \"long\""),
            "{}",
            err(&poured)
        );
        let species = poured
            .replace("count = 5", "count = -5")
            .replace("\"long\"", "0.1");
        assert!(
            err(&species)
                .contains("field `particles.species[0].count`: invalid value: integer `-5`"),
            "{}",
            err(&species)
        );
        let hex = with_particles(
            "[particles]\nbuilder = \"hexagonal\"\nradius = 2e-3\nrows = 2\ncolumns = 5\nvacancies = [[0, 1.5]]\nvelocity_std = 0.0\nsettle_time = 0.0",
        );
        assert!(
            err(&hex)
                .contains("field `particles.vacancies[0][1]`: invalid type: floating point `1.5`"),
            "{}",
            err(&hex)
        );
        let csv = with_particles("[particles]\nbuilder = \"csv\"\npath = 3");
        assert!(
            err(&csv).contains("field `particles.path`: invalid type: integer `3`"),
            "{}",
            err(&csv)
        );
        let motion = BASE.replace("gamma = 1.5, frequency", "gamma = \"x\", frequency");
        assert!(
            err(&motion).contains("field `walls[0].motion.gamma`: invalid type: string \"x\""),
            "{}",
            err(&motion)
        );
    }

    #[test]
    fn every_tag_has_its_variant_pass() {
        // the tags the second look at a tagged table knows are the serde names of the variants
        let scene = Scene::from_toml_str(BASE, "t.toml").expect("base");
        let hex = HexagonalSpec {
            radius: 1.0,
            rows: 1,
            columns: 2,
            layout: None,
            vacancies: None,
            mirror_x: false,
            reflect_z: false,
            velocity_std: 0.0,
            velocity_seed: None,
            settle_time: 0.0,
            x_walls: false,
        };
        let poured = PouredSpec {
            species: vec![],
            settle_time: 0.0,
            pour_seed: None,
            fill_fraction: 0.2,
        };
        for p in [
            ParticlesSpec::List(ListSpec { grains: vec![] }),
            ParticlesSpec::Csv(CsvSpec { path: "a".into() }),
            ParticlesSpec::Poured(poured),
            ParticlesSpec::Hexagonal(hex),
        ] {
            let mut s = scene.clone();
            s.particles = p;
            let t: toml::Table = s.to_toml().expect("toml").parse().expect("table");
            let tag = t["particles"]["builder"]
                .as_str()
                .expect("builder")
                .to_string();
            assert!(locate::BUILDERS.iter().any(|(n, _)| *n == tag), "{tag}");
        }
        let t: toml::Table = scene.to_toml().expect("toml").parse().expect("table");
        let kind = t["walls"][0]["motion"]["kind"].as_str().expect("kind");
        assert!(locate::MOTIONS.iter().any(|(n, _)| *n == kind), "{kind}");
    }

    #[test]
    fn numbers_are_short() {
        assert_eq!(num(1e-5), "1e-5");
        assert_eq!(num(153e6), "1.53e8");
        assert_eq!(num(8000.0), "8000.0");
        assert_eq!(num(0.5), "0.5");
        assert_eq!(num(f64::NAN), "NaN");
        assert_eq!(num(f64::NEG_INFINITY), "-inf");
    }
}
