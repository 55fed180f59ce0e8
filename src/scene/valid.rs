//! The validated scene: what [`Scene::validate`] returns and the build layer consumes. Every
//! value in it is checked and resolved into model types: the walls' axis, sign, motion and
//! contact law, the grain-grain law, the particle builder (the listed grains as a state, the CSV
//! path, the pour, the lattice), the time step and every count in steps, gravity, the skin and
//! the box. Nothing downstream parses or checks the scene's text fields again.
//!
//! A `ValidScene` can only be made by [`Scene::validate`] (its fields are private); it keeps the
//! scene it came from ([`ValidScene::scene`]) and that scene's canonical TOML
//! ([`ValidScene::to_toml`]), so a valid scene always has a hash.

use super::format::{Scene, Species, VibratingSpec};
use super::lattice::LatticeSpec;
use crate::model::contact::Coeffs;
use crate::model::neighbor::BoxGeom;
use crate::model::state::State;
use crate::model::surfaces::{Shape, SurfaceWall};
use crate::model::walls::{Motion, Wall};
use std::path::PathBuf;

/// A scene that passed [`Scene::validate`], with everything resolved.
#[derive(Debug, Clone)]
pub struct ValidScene {
    pub(super) scene: Scene,
    pub(super) file: String,
    pub(super) toml: String,
    pub(super) dt: f64,
    pub(super) steps: u64,
    pub(super) seed: u64,
    pub(super) gravity: [f64; 3],
    pub(super) skin: Option<f64>,
    pub(super) max_overlap_fraction: f64,
    pub(super) mirror_x: bool,
    pub(super) density: f64,
    pub(super) geom: BoxGeom,
    pub(super) grain_grain: Coeffs,
    pub(super) walls: Vec<ValidWall>,
    pub(super) surfaces: Vec<ValidSurface>,
    pub(super) particles: Particles,
    pub(super) output: Output,
}

/// A wall, resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidWall {
    /// Index in the scene's `[[walls]]` (messages name it `walls[index]`).
    pub index: usize,
    /// The wall's name.
    pub name: String,
    /// The normal as written (`+z`), for messages and decks.
    pub normal: String,
    /// Axis of the normal (0, 1, 2).
    pub axis: usize,
    /// +1 when the grains are on the + side of the plane, -1 otherwise.
    pub sign: f64,
    /// Rest position of the plane along its axis, m.
    pub position: f64,
    /// Name of the grain-wall contact law (a key of `[contacts]`).
    pub contact: String,
    /// The grain-wall contact law.
    pub coeffs: Coeffs,
    /// The motion, amplitude resolved (from `gamma` and gravity when given that way).
    pub motion: Motion,
    /// The vibration as written (None for a static wall), for messages and decks.
    pub vibration: Option<VibratingSpec>,
}

impl ValidWall {
    /// Whether the wall's normal points along gravity `g` (a lid, removed while settling).
    pub fn is_lid(&self, g: [f64; 3]) -> bool {
        self.sign * g[self.axis] > 0.0
    }

    /// Whether the wall's normal points against gravity `g` (a floor).
    pub fn is_floor(&self, g: [f64; 3]) -> bool {
        self.sign * g[self.axis] < 0.0
    }

    /// The model wall; `settling` makes it static.
    pub fn to_wall(&self, settling: bool) -> Wall {
        Wall {
            name: self.name.clone(),
            axis: self.axis,
            sign: self.sign,
            p0: self.position,
            motion: if settling {
                Motion::STATIC
            } else {
                self.motion
            },
            coeffs: self.coeffs,
            frictional: self.coeffs.frictional(),
            contact: self.contact.clone(),
            history: Vec::new(),
        }
    }
}

/// A curved wall (cylinder or cone around the z axis through `x = y = 0`), resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidSurface {
    /// Index in the scene's `[[surfaces]]` (messages name it `surfaces[index]`).
    pub index: usize,
    /// The surface's name.
    pub name: String,
    /// The geometry at rest.
    pub shape: Shape,
    /// Name of the grain-wall contact law (a key of `[contacts]`).
    pub contact: String,
    /// The grain-wall contact law.
    pub coeffs: Coeffs,
    /// The motion along z, amplitude resolved.
    pub motion: Motion,
    /// The vibration as written (None for a static surface), for messages and decks.
    pub vibration: Option<VibratingSpec>,
}

impl ValidSurface {
    /// The model wall; `settling` makes it static.
    pub fn to_surface(&self, settling: bool) -> SurfaceWall {
        let motion = if settling {
            Motion::STATIC
        } else {
            self.motion
        };
        SurfaceWall::new(&self.name, self.shape, motion, self.coeffs, &self.contact)
    }
}

/// A settling stage before t = 0 (poured and lattice builders).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settle {
    /// `particles.settle_time`, s.
    pub time: f64,
    /// The same in steps of `run.dt` (rounded), at most [`super::MAX_STEPS`].
    pub steps: u64,
}

/// A pour, resolved ([`super::PouredSpec`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Pour {
    /// The species, in the scene's order.
    pub species: Vec<Species>,
    /// Seed of the insertion: `pour_seed` or else `run.seed`.
    pub seed: u64,
    /// Solid volume fraction of the insertion region.
    pub fill_fraction: f64,
    /// The settling stage.
    pub settle: Settle,
    /// The gravity axis (largest `|g|` component; not periodic).
    pub gravity_axis: usize,
}

/// A lattice start, resolved ([`super::HexagonalSpec`]).
#[derive(Debug, Clone, PartialEq)]
pub struct LatticeStart {
    /// The placed lattice, vacancies and velocity draw.
    pub spec: LatticeSpec,
    /// The state before settling (start checks passed).
    pub state: State,
    /// The settling stage (`steps = 0`: none).
    pub settle: Settle,
}

/// Where the initial state comes from, resolved.
#[derive(Debug, Clone, PartialEq)]
pub enum Particles {
    /// The listed grains as the state at step 0 (start checks passed).
    List(State),
    /// A CSV file, read when building: the path as written (relative to the scene's directory).
    Csv(PathBuf),
    /// A pour and its settling.
    Poured(Pour),
    /// A lattice and its settling.
    Lattice(LatticeStart),
}

/// The `[output]` table, resolved into steps.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Output {
    /// Columns of `timeseries.csv` (names of [`super::columns::Column`], no repeats).
    pub observables: Vec<String>,
    /// Sampling interval in steps (always given when `observables` is not empty).
    pub sample_every: Option<u64>,
    /// Dump interval in steps.
    pub dump_every: Option<u64>,
    /// Checkpoint interval in steps.
    pub checkpoint_every: Option<u64>,
}

impl ValidScene {
    /// The scene as written.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The scene as written, by value.
    pub fn into_scene(self) -> Scene {
        self.scene
    }

    /// The name of the scene in messages (its file).
    pub fn file(&self) -> &str {
        &self.file
    }

    /// The scene's canonical TOML ([`Scene::to_toml`]).
    pub fn to_toml(&self) -> &str {
        &self.toml
    }

    /// The scene hash ([`Scene::hash`]).
    pub fn hash(&self) -> String {
        super::format::toml_hash(&self.toml)
    }

    /// Time step, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Number of steps of the run (after the initial state is built), at most
    /// [`super::MAX_STEPS`].
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The run seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Gravity, m/s^2.
    pub fn gravity(&self) -> [f64; 3] {
        self.gravity
    }

    /// The skin given in the scene, m (None: the default of the build layer).
    pub fn skin(&self) -> Option<f64> {
        self.skin
    }

    /// Whether the run starts from the mirror image of the built state (`run.mirror_x`).
    pub fn mirror_x(&self) -> bool {
        self.mirror_x
    }

    /// Overlap (fraction of the smaller radius) at which a run stops.
    pub fn max_overlap_fraction(&self) -> f64 {
        self.max_overlap_fraction
    }

    /// Grain density, kg/m^3.
    pub fn density(&self) -> f64 {
        self.density
    }

    /// The box.
    pub fn geom(&self) -> BoxGeom {
        self.geom
    }

    /// The grain-grain contact law.
    pub fn grain_grain(&self) -> Coeffs {
        self.grain_grain
    }

    /// The walls, in the scene's order.
    pub fn walls(&self) -> &[ValidWall] {
        &self.walls
    }

    /// The curved walls, in the scene's order.
    pub fn surfaces(&self) -> &[ValidSurface] {
        &self.surfaces
    }

    /// The particle builder.
    pub fn particles(&self) -> &Particles {
        &self.particles
    }

    /// The outputs, in steps.
    pub fn output(&self) -> &Output {
        &self.output
    }

    /// The lattice of a `hexagonal` scene.
    pub fn lattice(&self) -> Option<&LatticeSpec> {
        match &self.particles {
            Particles::Lattice(l) => Some(&l.spec),
            _ => None,
        }
    }

    /// The settling stage, if the builder has one.
    pub fn settle(&self) -> Option<Settle> {
        match &self.particles {
            Particles::Poured(p) => Some(p.settle),
            Particles::Lattice(l) if l.settle.time > 0.0 => Some(l.settle),
            _ => None,
        }
    }

    /// Radii known before building, one per grain or species (empty for a CSV file).
    pub fn radii(&self) -> Vec<f64> {
        match &self.particles {
            Particles::List(st) => st.radius.clone(),
            Particles::Csv(_) => Vec::new(),
            Particles::Poured(p) => p.species.iter().map(|s| s.radius).collect(),
            Particles::Lattice(l) => vec![l.spec.lattice.radius],
        }
    }

    /// Number of grains known before building (None for a CSV file).
    pub fn grain_count(&self) -> Option<usize> {
        match &self.particles {
            Particles::List(st) => Some(st.len()),
            Particles::Csv(_) => None,
            Particles::Poured(p) => Some(p.species.iter().map(|s| s.count).sum()),
            Particles::Lattice(l) => Some(l.state.len()),
        }
    }

    /// The box between the walls: each axis bounded by the domain and by the walls facing into
    /// it, m (lower and upper corner).
    pub fn between_walls(&self) -> ([f64; 3], [f64; 3]) {
        between_walls(&self.geom, &self.walls)
    }

    /// How messages name grain `k` of a state this scene's builder made.
    pub fn grain_label(&self, k: usize) -> String {
        match &self.particles {
            Particles::List(_) => format!("`particles.grains[{k}]`"),
            Particles::Csv(path) => format!("`{}` data row {}", path.display(), k + 1),
            Particles::Poured(_) => format!("poured grain {k}"),
            Particles::Lattice(_) => format!("lattice grain {k}"),
        }
    }
}

/// The box between `walls` inside `geom` (see [`ValidScene::between_walls`]).
pub(super) fn between_walls(geom: &BoxGeom, walls: &[ValidWall]) -> ([f64; 3], [f64; 3]) {
    let (mut lo, mut hi) = (geom.lo, geom.hi);
    for w in walls {
        if w.sign > 0.0 {
            lo[w.axis] = lo[w.axis].max(w.position);
        } else {
            hi[w.axis] = hi[w.axis].min(w.position);
        }
    }
    (lo, hi)
}
