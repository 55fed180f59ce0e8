//! The scene file format: plain serde data, SI units, unknown fields rejected.
//!
//! These types are what a TOML scene file deserializes into, before any check. Two tables are
//! internally tagged: `[particles]` by `builder` ([`ParticlesSpec`]) and a wall's `motion` by
//! `kind` ([`MotionSpec`]); each variant's fields are their own struct ([`ListSpec`],
//! [`CsvSpec`], [`PouredSpec`], [`HexagonalSpec`], [`VibratingSpec`]), so that a bad value inside
//! one can be located by deserializing that struct alone ([`super::locate`]).
//!
//! [`Scene::validate`](super::Scene::validate) turns a [`Scene`] into a
//! [`ValidScene`](super::ValidScene); nothing downstream reads these types without it.

use crate::model::contact::Coeffs;
use crate::util::error::SceneError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// How long to run: exactly one of the two (checked by validation).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Duration {
    /// Number of steps.
    pub steps: Option<u64>,
    /// Simulated time, s (rounded to whole steps of `run.dt`).
    pub seconds: Option<f64>,
}

fn default_overlap_fraction() -> f64 {
    0.1
}

/// The `[run]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Time step, s.
    pub dt: f64,
    /// Simulated duration after the initial state is built.
    pub duration: Duration,
    /// Master seed (pouring, initial velocities), in `[0, 2^63 - 1]` ([`super::MAX_SEED`]).
    pub seed: u64,
    /// Gravity vector, m/s^2.
    #[serde(default)]
    pub gravity: [f64; 3],
    /// Neighbour-list skin, m. Default: 0.2 of the smallest diameter ([`crate::build::default_skin`]).
    #[serde(default)]
    pub skin: Option<f64>,
    /// A run stops with an error when an overlap exceeds this fraction of the smaller radius.
    #[serde(default = "default_overlap_fraction")]
    pub max_overlap_fraction: f64,
    /// Start from the exact mirror image of the built (and settled) initial state under
    /// `x -> lo + hi - x` along the periodic x axis: `x` mirrored (image counts kept so that the
    /// unwrapped position is mirrored too), `v_x`, `w_y`, `w_z` negated
    /// ([`crate::model::lattice::mirrored_x`]). Any builder; x must be periodic. Absent from the
    /// TOML when false, so scenes without it keep their text and hash.
    #[serde(default, skip_serializing_if = "is_false")]
    pub mirror_x: bool,
}

fn is_false(b: &bool) -> bool {
    !*b
}

/// The `[grains]` table: the grain material.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GrainMaterial {
    /// Density, kg/m^3.
    pub density: f64,
    /// Poisson ratio (used only for the Rayleigh time estimate).
    #[serde(default)]
    pub poisson: Option<f64>,
    /// Young modulus, Pa (used only for the Rayleigh time estimate).
    #[serde(default)]
    pub young: Option<f64>,
}

/// The `[domain]` table: an axis-aligned box, periodic or not along each axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    /// Lower corner, m.
    pub lo: [f64; 3],
    /// Upper corner, m.
    pub hi: [f64; 3],
    /// Periodic along x, y, z.
    pub periodic: [bool; 3],
}

/// How a wall moves (the `motion` table, tagged by `kind`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum MotionSpec {
    /// `kind = "static"`: the wall stays at `position`.
    Static,
    /// `kind = "vibrating"`: see [`VibratingSpec`].
    Vibrating(VibratingSpec),
}

/// A sinusoidal wall motion: `p(t) = p0 + A [cos(phase) - cos(2 pi f t + phase)]`,
/// `v(t) = A w sin(2 pi f t + phase)`. `phase = 0` is LAMMPS `wiggle`. Give `amplitude` (m) or
/// `gamma` (`A w^2 / |g|`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VibratingSpec {
    /// Amplitude A, m.
    #[serde(default)]
    pub amplitude: Option<f64>,
    /// Reduced peak acceleration `Gamma = A w^2 / |g|`.
    #[serde(default)]
    pub gamma: Option<f64>,
    /// Frequency f, Hz.
    pub frequency: f64,
    /// Phase, rad.
    #[serde(default)]
    pub phase: f64,
}

impl VibratingSpec {
    /// Vibration amplitude, m: `amplitude`, or `Gamma |g| / (2 pi f)^2` from `gamma` with
    /// `gnorm = |g|` (m/s^2).
    pub fn amplitude(&self, gnorm: f64) -> f64 {
        self.amplitude.unwrap_or_else(|| {
            crate::model::walls::Motion::amplitude_for_gamma(
                self.gamma.unwrap_or(0.0),
                self.frequency,
                gnorm,
            )
        })
    }
}

impl MotionSpec {
    /// Vibration amplitude, m ([`VibratingSpec::amplitude`]); 0 for a static wall.
    pub fn amplitude(&self, gnorm: f64) -> f64 {
        match self {
            MotionSpec::Static => 0.0,
            MotionSpec::Vibrating(v) => v.amplitude(gnorm),
        }
    }
}

/// One flat wall (an element of `[[walls]]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    /// Name, used in messages and decks.
    pub name: String,
    /// `+x`, `-x`, `+y`, `-y`, `+z` or `-z`: the wall's normal, pointing to the grains.
    pub normal: String,
    /// Position of the plane along its axis at t = 0, m.
    pub position: f64,
    /// Key of the `[contacts]` table that gives the grain-wall law.
    pub contact: String,
    /// How the wall moves.
    pub motion: MotionSpec,
}

/// One curved container wall (an element of `[[surfaces]]`): the inner surface of a cylinder
/// or of a cone, both around the z axis through `x = y = 0`, with LAMMPS semantics
/// ([`crate::model::surfaces`]). Which fields apply depends on `kind` (validation refuses the
/// others):
///
/// * `kind = "zcylinder"`: `radius` (m); LAMMPS `fix wall/gran ... zcylinder`.
/// * `kind = "cone"`: `radius_lo`, `radius_hi` (m, at `z_lo` and `z_hi`), `z_lo`, `z_hi` (m, the
///   rest position), optional `open` (faces without a wall: `"lo"`, `"hi"`, `"side"`); grains
///   inside; LAMMPS `region cone z 0 0 ... side in` with `fix wall/gran/region`.
///
/// `motion` moves the surface along z ([`MotionSpec`]; a vibrating cone needs `phase = 0`).
/// The optional fields are absent from the canonical TOML when not given.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceSpec {
    /// Name, used in messages and decks.
    pub name: String,
    /// `"zcylinder"` or `"cone"`.
    pub kind: String,
    /// Cylinder radius, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Cone radius at `z_lo`, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius_lo: Option<f64>,
    /// Cone radius at `z_hi`, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius_hi: Option<f64>,
    /// Lower end of the cone at rest, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z_lo: Option<f64>,
    /// Upper end of the cone at rest, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z_hi: Option<f64>,
    /// The cone's faces without a wall (`"lo"`, `"hi"`, `"side"`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub open: Vec<String>,
    /// Key of the `[contacts]` table that gives the grain-wall law.
    pub contact: String,
    /// How the surface moves along z.
    pub motion: MotionSpec,
}

/// One grain given explicitly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GrainSpec {
    /// Radius, m.
    pub radius: f64,
    /// Position, m.
    pub pos: [f64; 3],
    /// Velocity, m/s.
    #[serde(default)]
    pub vel: [f64; 3],
    /// Angular velocity, rad/s.
    #[serde(default)]
    pub omega: [f64; 3],
}

/// One species of a poured packing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Species {
    /// Radius, m.
    pub radius: f64,
    /// Number of grains.
    pub count: usize,
}

fn default_fill() -> f64 {
    0.2
}

/// Where the initial state comes from (the `[particles]` table, tagged by `builder`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "builder", rename_all = "snake_case")]
pub enum ParticlesSpec {
    /// `builder = "list"`: grains listed in the scene.
    List(ListSpec),
    /// `builder = "csv"`: grains read from a CSV file.
    Csv(CsvSpec),
    /// `builder = "poured"`: random insertion, then settling under gravity.
    Poured(PouredSpec),
    /// `builder = "hexagonal"`: a hexagonal lattice in the x-z plane.
    Hexagonal(HexagonalSpec),
}

/// Grains listed in the scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ListSpec {
    /// The grains, in id order (ids 1, 2, ...).
    pub grains: Vec<GrainSpec>,
}

/// A CSV file (path relative to the scene file) with header `x,y,z,radius` and optionally
/// `vx,vy,vz,wx,wy,wz` ([`crate::build::read_csv`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CsvSpec {
    /// Path of the CSV file, relative to the scene file's directory.
    pub path: PathBuf,
}

/// Random insertion without overlap above the lowest wall, then settling under gravity with
/// all walls static and the walls facing down (-normal on the gravity axis) removed, for
/// `settle_time` seconds. The seed is `pour_seed` or else the run seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PouredSpec {
    /// The species poured, shuffled together.
    pub species: Vec<Species>,
    /// Settling time under gravity before t = 0, s.
    pub settle_time: f64,
    /// Seed of the insertion (default: `run.seed`), in `[0, 2^63 - 1]`.
    #[serde(default)]
    pub pour_seed: Option<u64>,
    /// Solid volume fraction of the insertion region (0, 0.4].
    #[serde(default = "default_fill")]
    pub fill_fraction: f64,
}

/// Equal spheres on a hexagonal lattice in the x-z plane ([`crate::model::lattice`]): `rows`
/// rows of `columns` sites, spacing `2 radius`, rows `sqrt(3) radius` apart with alternate rows
/// offset by `radius`, the bottom row on the floor (`+z` wall), the cell starting at
/// `domain.lo[0]` with x period `2 radius columns` (must equal the domain's), the plane in the
/// middle of the y walls. Vacancies: a named `layout` of the paper's 7 x 9 module (`fc`, `sd`,
/// `bl`, `br`, `tl`, `tr`) or an explicit `vacancies = [[row, col], ...]` (neither: full
/// crystal); `reflect_z` reflects them through the mid-plane (`row -> rows - 1 - row`). Initial
/// `vx`, `vz` Gaussian with standard deviation `velocity_std` (m/s), `vy = 0`, seed
/// `velocity_seed` or else the run seed; `mirror_x` builds the exact mirror image (`x -> -x`) of
/// that packing and its velocities. Then the grains settle for `settle_time` s under gravity
/// with all walls static and the lids removed, as the poured builder does.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HexagonalSpec {
    /// Grain radius, m.
    pub radius: f64,
    /// Number of rows (along z).
    pub rows: usize,
    /// Number of sites per row (along x).
    pub columns: usize,
    /// A named layout of the 7 x 9 module: `fc`, `sd`, `bl`, `br`, `tl` or `tr`.
    #[serde(default)]
    pub layout: Option<String>,
    /// Explicit vacant sites `[row, col]`.
    #[serde(default)]
    pub vacancies: Option<Vec<[usize; 2]>>,
    /// Build the mirror image `x -> -x` of the packing and its velocities.
    #[serde(default)]
    pub mirror_x: bool,
    /// Reflect the vacancies through the mid-plane (`row -> rows - 1 - row`).
    #[serde(default)]
    pub reflect_z: bool,
    /// Standard deviation of `vx` and `vz`, m/s.
    pub velocity_std: f64,
    /// Seed of the velocity draw (default: `run.seed`), in `[0, 2^63 - 1]`.
    #[serde(default)]
    pub velocity_seed: Option<u64>,
    /// Settling time under gravity before t = 0, s.
    pub settle_time: f64,
    /// Hard walls in x instead of the periodic x (the supplement's TR/TL "without periodic
    /// boundary conditions"): x must not be periodic and the box between the x walls must be the
    /// packing's extent `2 radius columns + radius`; the lattice then starts at the left wall
    /// `+ radius`, so every site of the periodic layout is kept and none overlaps a wall (the
    /// odd rows touch the left wall, the even rows the right one, each row has a slack of one
    /// radius). Not with `mirror_x` (the mirror of a walled box is not a lattice map).
    #[serde(default, skip_serializing_if = "is_false")]
    pub x_walls: bool,
}

/// The `[output]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Columns of `timeseries.csv` (see [`super::columns::Column`]); empty means no time series.
    #[serde(default)]
    pub observables: Vec<String>,
    /// Sampling interval of the time series, s (a multiple of dt).
    #[serde(default)]
    pub sample_interval: Option<f64>,
    /// Interval of the LAMMPS-format text dump, s (a multiple of dt); none means no dump.
    #[serde(default)]
    pub dump_interval: Option<f64>,
    /// Interval of checkpoints, s (a multiple of dt); a final checkpoint is always written.
    #[serde(default)]
    pub checkpoint_interval: Option<f64>,
}

/// A whole scene file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// A short name.
    #[serde(default)]
    pub name: Option<String>,
    /// What the scene is for.
    #[serde(default)]
    pub description: Option<String>,
    /// Time step, duration, seed, gravity.
    pub run: RunSpec,
    /// The grain material.
    pub grains: GrainMaterial,
    /// Contact laws by name; `grain_grain` is required, walls name theirs.
    pub contacts: BTreeMap<String, Coeffs>,
    /// The box.
    pub domain: Domain,
    /// Flat walls.
    #[serde(default)]
    pub walls: Vec<WallSpec>,
    /// Curved walls (cylinder, cone). Absent from the TOML when empty, so that the text and
    /// the hash of every plane-only scene are unchanged.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub surfaces: Vec<SurfaceSpec>,
    /// The initial state's builder.
    pub particles: ParticlesSpec,
    /// What a run writes.
    #[serde(default)]
    pub output: OutputSpec,
}

impl Scene {
    /// Serialise back to TOML (embedded in checkpoints and metadata, and hashed). Fails only on
    /// a scene that validation refuses (an integer beyond TOML's signed 64 bits, such as a seed
    /// of 2^63 or more); the message names the scene by its `name`.
    pub fn to_toml(&self) -> Result<String, SceneError> {
        toml::to_string(self).map_err(|e| {
            SceneError::invalid(
                self.name.as_deref().unwrap_or("(scene)"),
                "(whole scene)",
                "(not representable)",
                format!("cannot be written as TOML: {e}"),
            )
        })
    }

    /// A stable hash of the scene's content: the first 16 hex digits of the blake3 hash of its
    /// canonical TOML ([`Scene::to_toml`]).
    pub fn hash(&self) -> Result<String, SceneError> {
        Ok(toml_hash(&self.to_toml()?))
    }

    /// Largest grain radius the scene can contain (without building it).
    pub fn max_radius(&self) -> Option<f64> {
        self.radii().into_iter().reduce(f64::max)
    }

    /// Smallest grain radius.
    pub fn min_radius(&self) -> Option<f64> {
        self.radii().into_iter().reduce(f64::min)
    }

    /// Radii known before building, one per grain or species (empty for CSV sources).
    pub fn radii(&self) -> Vec<f64> {
        match &self.particles {
            ParticlesSpec::List(l) => l.grains.iter().map(|g| g.radius).collect(),
            ParticlesSpec::Poured(p) => p.species.iter().map(|s| s.radius).collect(),
            ParticlesSpec::Hexagonal(h) => vec![h.radius],
            ParticlesSpec::Csv(_) => Vec::new(),
        }
    }
}

/// The scene hash of a canonical TOML text (see [`Scene::hash`]).
pub(crate) fn toml_hash(toml: &str) -> String {
    blake3::hash(toml.as_bytes()).to_hex()[..16].to_string()
}

/// A duration as TOML (`{ steps = 10, seconds = 1.0 }`), for messages.
pub(crate) fn fmt_duration(d: &Duration) -> String {
    let mut parts = Vec::new();
    if let Some(n) = d.steps {
        parts.push(format!("steps = {n}"));
    }
    if let Some(t) = d.seconds {
        parts.push(format!("seconds = {}", super::num(t)));
    }
    if parts.is_empty() {
        "{}".into()
    } else {
        format!("{{ {} }}", parts.join(", "))
    }
}

/// A wall motion as TOML, for messages.
pub(crate) fn fmt_motion(m: &MotionSpec) -> String {
    match m {
        MotionSpec::Static => "{ kind = \"static\" }".into(),
        MotionSpec::Vibrating(v) => {
            let mut parts = vec!["kind = \"vibrating\"".to_string()];
            if let Some(a) = v.amplitude {
                parts.push(format!("amplitude = {}", super::num(a)));
            }
            if let Some(g) = v.gamma {
                parts.push(format!("gamma = {}", super::num(g)));
            }
            parts.push(format!("frequency = {}", super::num(v.frequency)));
            if v.phase != 0.0 {
                parts.push(format!("phase = {}", super::num(v.phase)));
            }
            format!("{{ {} }}", parts.join(", "))
        }
    }
}
