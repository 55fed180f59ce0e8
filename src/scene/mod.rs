//! Scene files: everything a run needs, in SI units, as plain serde data.
//!
//! A scene is parsed from TOML with unknown fields rejected ([`Scene::from_toml_str`]), then
//! checked field by field ([`Scene::validate`]) before anything is built. Every error names the
//! file, the field path, the bad value and the allowed range:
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

pub mod columns;
pub mod lattice;
pub mod start;

use crate::model::contact::Coeffs;
use crate::util::error::SceneError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// How long to run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Duration {
    pub steps: Option<u64>,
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
    /// Master seed (pouring, initial velocities).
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
    pub lo: [f64; 3],
    pub hi: [f64; 3],
    pub periodic: [bool; 3],
}

/// How a wall moves.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum MotionSpec {
    Static,
    /// `p(t) = p0 + A [cos(phase) - cos(2 pi f t + phase)]`, `v(t) = A w sin(2 pi f t + phase)`.
    /// `phase = 0` is LAMMPS `wiggle`. Give `amplitude` (m) or `gamma` (`A w^2 / |g|`).
    Vibrating {
        #[serde(default)]
        amplitude: Option<f64>,
        #[serde(default)]
        gamma: Option<f64>,
        frequency: f64,
        #[serde(default)]
        phase: f64,
    },
}

impl MotionSpec {
    /// Vibration amplitude, m: `amplitude`, or `Gamma |g| / (2 pi f)^2` from `gamma` with
    /// `gnorm = |g|` (m/s^2); 0 for a static wall.
    pub fn amplitude(&self, gnorm: f64) -> f64 {
        match *self {
            MotionSpec::Static => 0.0,
            MotionSpec::Vibrating {
                amplitude,
                gamma,
                frequency,
                ..
            } => amplitude.unwrap_or_else(|| {
                crate::model::walls::Motion::amplitude_for_gamma(
                    gamma.unwrap_or(0.0),
                    frequency,
                    gnorm,
                )
            }),
        }
    }
}

/// One flat wall.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    pub name: String,
    /// `+x`, `-x`, `+y`, `-y`, `+z` or `-z`: the wall's normal, pointing to the grains.
    pub normal: String,
    /// Position of the plane along its axis at t = 0, m.
    pub position: f64,
    /// Key of the `[contacts]` table that gives the grain-wall law.
    pub contact: String,
    pub motion: MotionSpec,
}

/// One grain given explicitly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GrainSpec {
    pub radius: f64,
    pub pos: [f64; 3],
    #[serde(default)]
    pub vel: [f64; 3],
    #[serde(default)]
    pub omega: [f64; 3],
}

/// One species of a poured packing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Species {
    pub radius: f64,
    pub count: usize,
}

fn default_fill() -> f64 {
    0.2
}

/// Where the initial state comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "builder", rename_all = "snake_case", deny_unknown_fields)]
pub enum ParticlesSpec {
    /// Grains listed in the scene.
    List { grains: Vec<GrainSpec> },
    /// A CSV file (path relative to the scene file) with header
    /// `x,y,z,radius` and optionally `vx,vy,vz,wx,wy,wz`.
    Csv { path: PathBuf },
    /// Random insertion without overlap above the lowest wall, then settling under gravity with
    /// all walls static and the walls facing down (-normal on the gravity axis) removed, for
    /// `settle_time` seconds. The seed is `pour_seed` or else the run seed.
    Poured {
        species: Vec<Species>,
        settle_time: f64,
        #[serde(default)]
        pour_seed: Option<u64>,
        /// Solid volume fraction of the insertion region (0, 0.4].
        #[serde(default = "default_fill")]
        fill_fraction: f64,
    },
    /// Equal spheres on a hexagonal lattice in the x-z plane ([`crate::model::lattice`]): `rows` rows of
    /// `columns` sites, spacing `2 radius`, rows `sqrt(3) radius` apart with alternate rows
    /// offset by `radius`, the bottom row on the floor (`+z` wall), the cell starting at
    /// `domain.lo[0]` with x period `2 radius columns` (must equal the domain's), the plane in
    /// the middle of the y walls. Vacancies: a named `layout` of the paper's 7 x 9 module
    /// (`fc`, `sd`, `bl`, `br`, `tl`, `tr`) or an explicit `vacancies = [[row, col], ...]`
    /// (neither: full crystal); `reflect_z` reflects them through the mid-plane
    /// (`row -> rows - 1 - row`). Initial `vx`, `vz` Gaussian with standard deviation
    /// `velocity_std` (m/s), `vy = 0`, seed `velocity_seed` or else the run seed; `mirror_x`
    /// builds the exact mirror image (`x -> -x`) of that packing and its velocities. Then the
    /// grains settle for `settle_time` s under gravity with all walls static and the lids
    /// removed, as the poured builder does.
    Hexagonal {
        /// Grain radius, m.
        radius: f64,
        rows: usize,
        columns: usize,
        /// A named layout of the 7 x 9 module: `fc`, `sd`, `bl`, `br`, `tl` or `tr`.
        #[serde(default)]
        layout: Option<String>,
        #[serde(default)]
        vacancies: Option<Vec<[usize; 2]>>,
        #[serde(default)]
        mirror_x: bool,
        #[serde(default)]
        reflect_z: bool,
        /// Standard deviation of `vx` and `vz`, m/s.
        velocity_std: f64,
        #[serde(default)]
        velocity_seed: Option<u64>,
        /// Settling time under gravity before t = 0, s.
        settle_time: f64,
    },
}

/// Largest number of rows or columns of a hexagonal lattice.
pub const MAX_LATTICE_SIDE: usize = 100_000;

/// The `[output]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Columns of `timeseries.csv` (see [`columns::Column`]); empty means no time series.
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
    #[serde(default)]
    pub name: Option<String>,
    #[serde(default)]
    pub description: Option<String>,
    pub run: RunSpec,
    pub grains: GrainMaterial,
    pub contacts: BTreeMap<String, Coeffs>,
    pub domain: Domain,
    #[serde(default)]
    pub walls: Vec<WallSpec>,
    pub particles: ParticlesSpec,
    #[serde(default)]
    pub output: OutputSpec,
}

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

/// Parse a wall normal such as `+z` into (axis, sign).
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

/// Line and column (1-based, column in characters) of a byte offset.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut line = 1;
    let mut col = 1;
    for (i, c) in text.char_indices() {
        if i >= offset {
            break;
        }
        if c == '\n' {
            line += 1;
            col = 1;
        } else {
            col += 1;
        }
    }
    (line, col)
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

/// Where each key, value and table of a TOML text sits, as field paths such as
/// `walls[1].motion.gamma`. Used to name the field of a serde error from its span. The scanner
/// is lenient and never fails: it is run only on text that already parsed as TOML.
mod locate {
    #[derive(Debug, Clone, PartialEq)]
    pub enum Seg {
        Key(String),
        Index(usize),
    }

    pub fn fmt_path(p: &[Seg]) -> String {
        let mut s = String::new();
        for seg in p {
            match seg {
                Seg::Key(k) => {
                    if !s.is_empty() {
                        s.push('.');
                    }
                    s.push_str(k);
                }
                Seg::Index(i) => s.push_str(&format!("[{i}]")),
            }
        }
        s
    }

    #[derive(Debug, Clone, Copy, PartialEq)]
    pub enum Kind {
        Key,
        Value,
        Table,
    }

    #[derive(Debug, Clone)]
    pub struct Entry {
        pub start: usize,
        pub end: usize,
        pub path: Vec<Seg>,
        pub kind: Kind,
    }

    const MAX_DEPTH: usize = 64;

    fn is_bare(c: u8) -> bool {
        c.is_ascii_alphanumeric() || c == b'_' || c == b'-'
    }

    struct Scanner<'a> {
        b: &'a [u8],
        pos: usize,
        out: Vec<Entry>,
    }

    impl Scanner<'_> {
        fn peek(&self) -> Option<u8> {
            self.b.get(self.pos).copied()
        }
        fn at(&self, k: usize) -> Option<u8> {
            self.b.get(self.pos + k).copied()
        }
        fn skip_ws(&mut self) {
            while matches!(self.peek(), Some(b' ' | b'\t')) {
                self.pos += 1;
            }
        }
        fn skip_line(&mut self) {
            while !matches!(self.peek(), None | Some(b'\n')) {
                self.pos += 1;
            }
        }
        fn skip_ws_nl(&mut self) {
            loop {
                let p = self.pos;
                self.skip_ws();
                if self.peek() == Some(b'#') {
                    self.skip_line();
                }
                if matches!(self.peek(), Some(b'\n' | b'\r')) {
                    self.pos += 1;
                }
                if self.pos == p {
                    break;
                }
            }
        }
        fn lossy(&self, s: usize, e: usize) -> String {
            let e = e.min(self.b.len());
            let s = s.min(e);
            String::from_utf8_lossy(&self.b[s..e]).into_owned()
        }

        /// A bare or quoted key: its text and span.
        fn simple_key(&mut self) -> Option<(String, usize, usize)> {
            let start = self.pos;
            match self.peek()? {
                q @ (b'"' | b'\'') => {
                    self.pos += 1;
                    let s = self.pos;
                    while let Some(c) = self.peek() {
                        if c == b'\\' && q == b'"' {
                            self.pos += 2;
                            continue;
                        }
                        if c == q || c == b'\n' {
                            break;
                        }
                        self.pos += 1;
                    }
                    let text = self.lossy(s, self.pos);
                    if self.peek() == Some(q) {
                        self.pos += 1;
                    }
                    self.pos = self.pos.min(self.b.len());
                    Some((text, start, self.pos))
                }
                c if is_bare(c) => {
                    while matches!(self.peek(), Some(c) if is_bare(c)) {
                        self.pos += 1;
                    }
                    Some((self.lossy(start, self.pos), start, self.pos))
                }
                _ => None,
            }
        }

        /// A dotted key after `prefix`; records an entry for each of its parts.
        fn dotted_key(&mut self, prefix: &[Seg]) -> Option<Vec<Seg>> {
            let mut path = prefix.to_vec();
            loop {
                self.skip_ws();
                let (k, s, e) = self.simple_key()?;
                path.push(Seg::Key(k));
                self.out.push(Entry {
                    start: s,
                    end: e,
                    path: path.clone(),
                    kind: Kind::Key,
                });
                self.skip_ws();
                if self.peek() == Some(b'.') {
                    self.pos += 1;
                } else {
                    return Some(path);
                }
            }
        }

        fn keyval(&mut self, prefix: &[Seg], depth: usize) {
            let Some(path) = self.dotted_key(prefix) else {
                return;
            };
            self.skip_ws();
            if self.peek() != Some(b'=') {
                return;
            }
            self.pos += 1;
            self.skip_ws();
            self.value(path, depth);
        }

        fn string(&mut self, q: u8) {
            let triple = self.at(1) == Some(q) && self.at(2) == Some(q);
            self.pos += if triple { 3 } else { 1 };
            while let Some(c) = self.peek() {
                if c == b'\\' && q == b'"' {
                    self.pos += 2;
                    continue;
                }
                if triple {
                    if c == q && self.at(1) == Some(q) && self.at(2) == Some(q) {
                        self.pos += 3;
                        while self.peek() == Some(q) {
                            self.pos += 1;
                        }
                        break;
                    }
                } else if c == q {
                    self.pos += 1;
                    break;
                } else if c == b'\n' {
                    break;
                }
                self.pos += 1;
            }
            self.pos = self.pos.min(self.b.len());
        }

        fn value(&mut self, path: Vec<Seg>, depth: usize) {
            let start = self.pos;
            if depth > MAX_DEPTH {
                self.skip_line();
                return;
            }
            match self.peek() {
                None => return,
                Some(b'{') => {
                    self.pos += 1;
                    loop {
                        self.skip_ws_nl();
                        match self.peek() {
                            None => break,
                            Some(b'}') => {
                                self.pos += 1;
                                break;
                            }
                            Some(b',') => self.pos += 1,
                            Some(_) => {
                                let p = self.pos;
                                self.keyval(&path, depth + 1);
                                if self.pos == p {
                                    self.pos += 1;
                                }
                            }
                        }
                    }
                }
                Some(b'[') => {
                    self.pos += 1;
                    let mut idx = 0;
                    loop {
                        self.skip_ws_nl();
                        match self.peek() {
                            None => break,
                            Some(b']') => {
                                self.pos += 1;
                                break;
                            }
                            Some(b',') => {
                                self.pos += 1;
                                idx += 1;
                            }
                            Some(_) => {
                                let p = self.pos;
                                let mut q = path.clone();
                                q.push(Seg::Index(idx));
                                self.value(q, depth + 1);
                                if self.pos == p {
                                    self.pos += 1;
                                }
                            }
                        }
                    }
                }
                Some(q @ (b'"' | b'\'')) => self.string(q),
                Some(_) => {
                    while !matches!(
                        self.peek(),
                        None | Some(b',' | b']' | b'}' | b'\n' | b'\r' | b'#')
                    ) {
                        self.pos += 1;
                    }
                    let mut e = self.pos;
                    while e > start && matches!(self.b[e - 1], b' ' | b'\t') {
                        e -= 1;
                    }
                    self.out.push(Entry {
                        start,
                        end: e,
                        path,
                        kind: Kind::Value,
                    });
                    return;
                }
            }
            self.out.push(Entry {
                start,
                end: self.pos,
                path,
                kind: Kind::Value,
            });
        }
    }

    /// Every key, value and `[table]` of `text` with its span and field path.
    pub fn scan(text: &str) -> Vec<Entry> {
        let mut s = Scanner {
            b: text.as_bytes(),
            pos: 0,
            out: Vec::new(),
        };
        let mut prefix: Vec<Seg> = Vec::new();
        // arrays of tables seen so far (key path, number of elements)
        let mut aot: Vec<(Vec<String>, usize)> = Vec::new();
        let mut open: Option<usize> = None;
        loop {
            s.skip_ws_nl();
            let Some(c) = s.peek() else { break };
            if c != b'[' {
                let p = s.pos;
                s.keyval(&prefix, 0);
                if s.pos == p {
                    s.pos += 1;
                }
                continue;
            }
            let start = s.pos;
            if let Some(i) = open {
                s.out[i].end = start;
            }
            let double = s.at(1) == Some(b'[');
            s.pos += if double { 2 } else { 1 };
            let mut keys: Vec<String> = Vec::new();
            let mut spans: Vec<(usize, usize)> = Vec::new();
            loop {
                s.skip_ws();
                match s.simple_key() {
                    Some((k, a, b)) => {
                        keys.push(k);
                        spans.push((a, b));
                    }
                    None => break,
                }
                s.skip_ws();
                if s.peek() == Some(b'.') {
                    s.pos += 1;
                } else {
                    break;
                }
            }
            s.skip_ws();
            for _ in 0..2 {
                if s.peek() == Some(b']') {
                    s.pos += 1;
                }
            }
            let mut path = Vec::new();
            for n in 0..keys.len() {
                let kp = &keys[..=n];
                path.push(Seg::Key(keys[n].clone()));
                s.out.push(Entry {
                    start: spans[n].0,
                    end: spans[n].1,
                    path: path.clone(),
                    kind: Kind::Key,
                });
                if double && n + 1 == keys.len() {
                    aot.retain(|(p, _)| !(p.len() > kp.len() && p.starts_with(kp)));
                    let idx = match aot.iter_mut().find(|(p, _)| p.as_slice() == kp) {
                        Some(e) => {
                            e.1 += 1;
                            e.1 - 1
                        }
                        None => {
                            aot.push((kp.to_vec(), 1));
                            0
                        }
                    };
                    path.push(Seg::Index(idx));
                } else if let Some((_, c)) = aot.iter().find(|(p, _)| p.as_slice() == kp) {
                    path.push(Seg::Index(c.saturating_sub(1)));
                }
            }
            s.out.push(Entry {
                start,
                end: text.len(),
                path: path.clone(),
                kind: Kind::Table,
            });
            open = Some(s.out.len() - 1);
            prefix = path;
        }
        s.out
    }

    /// The entry a serde error span points at: exactly a key, exactly a value, a `[table]`
    /// starting there, or else the smallest entry containing the span.
    pub fn resolve(entries: &[Entry], start: usize, end: usize) -> Option<&Entry> {
        let exact = |k: Kind| {
            entries
                .iter()
                .find(|e| e.kind == k && e.start == start && e.end == end)
        };
        exact(Kind::Key)
            .or_else(|| exact(Kind::Value))
            .or_else(|| {
                entries
                    .iter()
                    .find(|e| e.kind == Kind::Table && e.start == start)
            })
            .or_else(|| {
                entries
                    .iter()
                    .filter(|e| e.start <= start && end <= e.end && e.start < e.end)
                    .min_by_key(|e| e.end - e.start)
            })
    }
}

/// Untagged stand-ins for the internally tagged enums, whose errors carry no inner span in
/// serde: parsing a scene again through them finds the span of a bad value inside `[particles]`
/// or a wall's `motion`. Their fields are read by serde only.
#[allow(dead_code)]
mod shadow {
    use super::{GrainSpec, Species};
    use serde::Deserialize;

    #[derive(Deserialize)]
    pub struct Doc {
        #[serde(default)]
        pub particles: Option<Particles>,
        #[serde(default)]
        pub walls: Option<Vec<Wall>>,
    }

    #[derive(Deserialize)]
    pub struct Particles {
        #[serde(default)]
        pub builder: Option<String>,
        #[serde(default)]
        pub grains: Option<Vec<GrainSpec>>,
        #[serde(default)]
        pub path: Option<std::path::PathBuf>,
        #[serde(default)]
        pub species: Option<Vec<Species>>,
        #[serde(default)]
        pub settle_time: Option<f64>,
        #[serde(default)]
        pub pour_seed: Option<u64>,
        #[serde(default)]
        pub fill_fraction: Option<f64>,
    }

    #[derive(Deserialize)]
    pub struct Wall {
        #[serde(default)]
        pub motion: Option<Motion>,
    }

    #[derive(Deserialize)]
    pub struct Motion {
        #[serde(default)]
        pub kind: Option<String>,
        #[serde(default)]
        pub amplitude: Option<f64>,
        #[serde(default)]
        pub gamma: Option<f64>,
        #[serde(default)]
        pub frequency: Option<f64>,
        #[serde(default)]
        pub phase: Option<f64>,
    }
}

/// The first backquoted word of a serde message (`unknown field `dtt`, ...` gives `dtt`).
fn quoted_name(message: &str, prefix: &str) -> Option<String> {
    let rest = message.strip_prefix(prefix)?.strip_prefix('`')?;
    Some(rest[..rest.find('`')?].to_string())
}

/// Turn a serde error on syntactically valid TOML into a message naming the field path.
fn schema_error(text: &str, file: &str, err: &toml::de::Error) -> SceneError {
    use locate::{fmt_path, resolve, scan, Kind, Seg};
    let entries = scan(text);
    let message = err.message().trim().to_string();
    let mut span = err.span();
    let locate = |span: &Option<std::ops::Range<usize>>| {
        span.as_ref()
            .and_then(|s| resolve(&entries, s.start, s.end))
            .map(|e| (e.path.clone(), e.kind))
            .unwrap_or((Vec::new(), Kind::Table))
    };
    let (mut path, mut kind) = locate(&span);
    // errors inside internally tagged enums point at the whole enum: look again, untagged
    let tagged = matches!(path.first(), Some(Seg::Key(k)) if k == "particles")
        || matches!(path.get(2), Some(Seg::Key(k)) if k == "motion");
    if tagged {
        if let Err(e2) = toml::from_str::<shadow::Doc>(text) {
            let span2 = e2.span();
            let (p2, k2) = locate(&span2);
            if p2.len() > path.len() && p2.starts_with(&path) {
                (span, path, kind) = (span2, p2, k2);
            }
        }
    }
    let unknown = quoted_name(&message, "unknown field ");
    let missing = quoted_name(&message, "missing field ");
    if let (Some(k), true) = (&unknown, kind != Kind::Key) {
        // the span is the enclosing table: find the offending key inside it
        let (s, e) = span.as_ref().map_or((0, text.len()), |r| (r.start, r.end));
        if let Some(hit) = entries.iter().find(|x| {
            x.kind == Kind::Key
                && x.start >= s
                && x.end <= e
                && x.path.len() > path.len()
                && x.path.starts_with(&path)
                && x.path.last() == Some(&Seg::Key(k.clone()))
        }) {
            path = hit.path.clone();
            span = Some(hit.start..hit.end);
        } else {
            path.push(Seg::Key(k.clone()));
        }
    }
    let (line, column) = span.map_or((1, 1), |s| line_col(text, s.start));
    let here = fmt_path(&path);
    let message = if let Some(k) = unknown {
        let rest = message
            .strip_prefix(&format!("unknown field `{k}`"))
            .unwrap_or("");
        format!("unknown field `{here}`{rest}")
    } else if let Some(k) = missing {
        path.push(Seg::Key(k));
        format!("missing required field `{}`", fmt_path(&path))
    } else if here.is_empty() {
        message
    } else {
        format!("field `{here}`: {message}")
    };
    SceneError::Parse {
        file: file.to_string(),
        line,
        column,
        message,
    }
}

/// Rayleigh time `t_ray = pi R sqrt(2 (1 + nu) rho / Y) / (0.163 nu + 0.8766)`, s
/// (supplement eq. `tray`, after Rackl et al. 2017).
pub fn rayleigh_time(radius: f64, density: f64, young: f64, poisson: f64) -> f64 {
    std::f64::consts::PI * radius * (2.0 * (1.0 + poisson) * density / young).sqrt()
        / (0.163 * poisson + 0.8766)
}

/// Relative tolerance for "is a multiple of dt".
const MULTIPLE_TOL: f64 = 1e-9;

/// Number of steps in `interval` if it is a positive multiple of `dt`.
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

/// Load a scene file and validate it (the file's path names it in errors).
pub fn load_scene(path: &Path) -> Result<Scene, SceneError> {
    let s = Scene::from_file(path)?;
    s.validate(&path.display().to_string())?;
    Ok(s)
}

impl Scene {
    /// Read and parse a scene file (no validation).
    pub fn from_file(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|e| SceneError::Io {
            file: path.display().to_string(),
            message: e.to_string(),
        })?;
        Scene::from_toml_str(&text, &path.display().to_string())
    }

    /// Parse TOML text; `file` names the source in errors. Syntax errors give the line and
    /// column; unknown, missing and mistyped fields are named by their full path
    /// (`walls[1].motion.gama`).
    pub fn from_toml_str(text: &str, file: &str) -> Result<Scene, SceneError> {
        if let Err(e) = text.parse::<toml::Table>() {
            let (line, column) = e.span().map_or((1, 1), |s| line_col(text, s.start));
            let msg: Vec<&str> = e.message().lines().map(str::trim).collect();
            return Err(SceneError::Parse {
                file: file.to_string(),
                line,
                column,
                message: format!("TOML syntax error: {}", msg.join("; ")),
            });
        }
        toml::from_str::<Scene>(text).map_err(|e| schema_error(text, file, &e))
    }

    /// Serialise back to TOML (used to embed the scene in checkpoints and metadata).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }

    /// A stable hash of the scene's content (blake3 of its canonical TOML), hex.
    pub fn hash(&self) -> String {
        blake3::hash(self.to_toml().as_bytes()).to_hex()[..16].to_string()
    }

    /// Largest grain radius the scene can contain (without building it).
    pub fn max_radius(&self) -> Option<f64> {
        self.radii().into_iter().reduce(f64::max)
    }

    /// Smallest grain radius.
    pub fn min_radius(&self) -> Option<f64> {
        self.radii().into_iter().reduce(f64::min)
    }

    /// Distinct radii known before building (empty for CSV sources).
    pub fn radii(&self) -> Vec<f64> {
        match &self.particles {
            ParticlesSpec::List { grains } => grains.iter().map(|g| g.radius).collect(),
            ParticlesSpec::Poured { species, .. } => species.iter().map(|s| s.radius).collect(),
            ParticlesSpec::Hexagonal { radius, .. } => vec![*radius],
            ParticlesSpec::Csv { .. } => Vec::new(),
        }
    }

    /// Number of grains known before building (None for CSV sources).
    pub fn grain_count(&self) -> Option<usize> {
        match &self.particles {
            ParticlesSpec::List { grains } => Some(grains.len()),
            ParticlesSpec::Poured { species, .. } => Some(
                species
                    .iter()
                    .fold(0usize, |n, s| n.saturating_add(s.count)),
            ),
            ParticlesSpec::Hexagonal { .. } => crate::scene::lattice::LatticeSpec::from_scene(self)
                .map(|l| {
                    (l.lattice.rows.saturating_mul(l.lattice.columns))
                        .saturating_sub(l.vacancies.len())
                }),
            ParticlesSpec::Csv { .. } => None,
        }
    }

    /// Total number of steps the run lasts.
    pub fn total_steps(&self) -> u64 {
        match (self.run.duration.steps, self.run.duration.seconds) {
            (Some(n), _) => n,
            (None, Some(t)) => (t / self.run.dt).round() as u64,
            (None, None) => 0,
        }
    }

    /// Field-by-field validation of everything that can be checked without building the
    /// particles (and, for an explicit `list`, the start checks of [`crate::scene::start::check_start`]:
    /// overlaps, grains outside the box or behind a wall). `file` names the scene in messages.
    ///
    /// After `Ok(())` every contact key, wall normal and radius the builder relies on is
    /// present and in range.
    pub fn validate(&self, file: &str) -> Result<(), SceneError> {
        let inv = |field: &str, value: String, allowed: &str| {
            Err(SceneError::invalid(file, field, value, allowed))
        };
        let r = &self.run;
        if !(r.dt > 0.0 && r.dt.is_finite()) {
            return inv("run.dt", num(r.dt), "must be a finite time step > 0 s");
        }
        match (r.duration.steps, r.duration.seconds) {
            (Some(_), Some(_)) | (None, None) => {
                return inv(
                    "run.duration",
                    fmt_duration(&r.duration),
                    "give exactly one of `steps` (a count) or `seconds` (s)",
                )
            }
            (None, Some(t)) if !(t >= 0.0 && t.is_finite()) => {
                return inv("run.duration.seconds", num(t), "must be finite and >= 0 s");
            }
            _ => {}
        }
        for (a, g) in r.gravity.iter().enumerate() {
            if !g.is_finite() {
                return inv(
                    &format!("run.gravity[{a}]"),
                    num(*g),
                    "must be finite (m/s^2)",
                );
            }
        }
        if !(r.max_overlap_fraction > 0.0 && r.max_overlap_fraction <= 0.5) {
            return inv(
                "run.max_overlap_fraction",
                num(r.max_overlap_fraction),
                "must be in (0, 0.5]",
            );
        }
        if let Some(s) = r.skin {
            if !(s > 0.0 && s.is_finite()) {
                return inv("run.skin", num(s), "must be finite and > 0 m");
            }
        }
        let g = &self.grains;
        if !(g.density > 0.0 && g.density.is_finite()) {
            return inv(
                "grains.density",
                num(g.density),
                "must be finite and > 0 kg/m^3",
            );
        }
        if let Some(nu) = g.poisson {
            if !(-1.0 < nu && nu < 0.5) {
                return inv("grains.poisson", num(nu), "must be in (-1, 0.5)");
            }
        }
        if let Some(y) = g.young {
            if !(y > 0.0 && y.is_finite()) {
                return inv("grains.young", num(y), "must be finite and > 0 Pa");
            }
        }
        if !self.contacts.contains_key("grain_grain") {
            let keys: Vec<_> = self.contacts.keys().map(|k| k.as_str()).collect();
            return inv(
                "contacts.grain_grain",
                "(missing)".into(),
                &format!(
                    "the grain-grain contact law [contacts.grain_grain] is required (found: {})",
                    if keys.is_empty() {
                        "none".to_string()
                    } else {
                        keys.join(", ")
                    }
                ),
            );
        }
        for (name, c) in &self.contacts {
            let f = |k: &str| format!("contacts.{name}.{k}");
            if !(c.kn > 0.0 && c.kn.is_finite()) {
                return inv(&f("kn"), num(c.kn), "must be finite and > 0 Pa");
            }
            for (k, v, unit) in [
                ("kt", c.kt, "Pa"),
                ("gamma_n", c.gamma_n, "1/(s m)"),
                ("gamma_t", c.gamma_t, "1/(s m)"),
            ] {
                if !(v >= 0.0 && v.is_finite()) {
                    return inv(&f(k), num(v), &format!("must be finite and >= 0 {unit}"));
                }
            }
            if !(c.mu >= 0.0 && c.mu.is_finite()) {
                return inv(&f("mu"), num(c.mu), "must be finite and >= 0");
            }
            if c.mu > 0.0 && c.kt == 0.0 && c.gamma_t > 0.0 {
                return inv(
                    &f("kt"),
                    num(c.kt),
                    "must be > 0 when mu > 0 and gamma_t > 0 (the Coulomb back-solve divides by kt)",
                );
            }
        }
        let d = &self.domain;
        for a in 0..3 {
            if !d.lo[a].is_finite() {
                return inv(
                    &format!("domain.lo[{a}]"),
                    num(d.lo[a]),
                    "must be finite (m)",
                );
            }
            if !(d.hi[a].is_finite() && d.hi[a] > d.lo[a] && (d.hi[a] - d.lo[a]).is_finite()) {
                return inv(
                    &format!("domain.hi[{a}]"),
                    num(d.hi[a]),
                    &format!("must be finite and > domain.lo[{a}] = {} m", num(d.lo[a])),
                );
            }
        }
        for (k, w) in self.walls.iter().enumerate() {
            let f = |x: &str| format!("walls[{k}].{x}");
            let Some((axis, _)) = parse_normal(&w.normal) else {
                return inv(
                    &f("normal"),
                    format!("{:?}", w.normal),
                    "must be one of \"+x\", \"-x\", \"+y\", \"-y\", \"+z\", \"-z\" (the side the grains are on)",
                );
            };
            if d.periodic[axis] {
                return inv(
                    &f("normal"),
                    format!("{:?}", w.normal),
                    &format!(
                        "a wall cannot stand on the periodic axis {}: make domain.periodic[{axis}] false or orient the wall along a non-periodic axis",
                        AXES[axis]
                    ),
                );
            }
            if !(w.position >= d.lo[axis] && w.position <= d.hi[axis]) {
                return inv(
                    &f("position"),
                    num(w.position),
                    &format!(
                        "must lie inside the domain along {}: [{}, {}] m",
                        AXES[axis],
                        num(d.lo[axis]),
                        num(d.hi[axis])
                    ),
                );
            }
            if !self.contacts.contains_key(&w.contact) {
                let keys: Vec<_> = self.contacts.keys().map(|s| s.as_str()).collect();
                return inv(
                    &f("contact"),
                    format!("{:?}", w.contact),
                    &format!("must be a key of [contacts]: {}", keys.join(", ")),
                );
            }
            if let MotionSpec::Vibrating {
                amplitude,
                gamma,
                frequency,
                phase,
            } = w.motion
            {
                if !(frequency > 0.0 && frequency.is_finite()) {
                    return inv(
                        &f("motion.frequency"),
                        num(frequency),
                        "must be finite and > 0 Hz",
                    );
                }
                if !phase.is_finite() {
                    return inv(&f("motion.phase"), num(phase), "must be finite (rad)");
                }
                match (amplitude, gamma) {
                    (Some(_), Some(_)) | (None, None) => {
                        return inv(
                            &f("motion"),
                            fmt_motion(&w.motion),
                            "a vibrating wall needs exactly one of `amplitude` (m) or `gamma` (A w^2 / |g|)",
                        );
                    }
                    (Some(a), None) if !(a >= 0.0 && a.is_finite()) => {
                        return inv(&f("motion.amplitude"), num(a), "must be finite and >= 0 m");
                    }
                    (None, Some(gm)) if !(gm >= 0.0 && gm.is_finite()) => {
                        return inv(&f("motion.gamma"), num(gm), "must be finite and >= 0");
                    }
                    (None, Some(gm)) if norm(self.run.gravity) == 0.0 => {
                        return inv(
                            &f("motion.gamma"),
                            num(gm),
                            "needs non-zero run.gravity (Gamma = A w^2 / |g|); give `amplitude` in m instead",
                        );
                    }
                    _ => {}
                }
            }
        }
        match &self.particles {
            ParticlesSpec::List { grains } => {
                if grains.is_empty() {
                    return inv("particles.grains", "[]".into(), "needs at least one grain");
                }
                for (k, gr) in grains.iter().enumerate() {
                    if !(gr.radius > 0.0 && gr.radius.is_finite()) {
                        return inv(
                            &format!("particles.grains[{k}].radius"),
                            num(gr.radius),
                            "must be finite and > 0 m",
                        );
                    }
                    for (nm, v) in [("pos", gr.pos), ("vel", gr.vel), ("omega", gr.omega)] {
                        for a in 0..3 {
                            if !v[a].is_finite() {
                                return inv(
                                    &format!("particles.grains[{k}].{nm}[{a}]"),
                                    num(v[a]),
                                    "must be finite",
                                );
                            }
                        }
                    }
                }
            }
            ParticlesSpec::Csv { path } => {
                if path.as_os_str().is_empty() {
                    return inv(
                        "particles.path",
                        "\"\"".into(),
                        "must name a CSV file (relative to the scene file)",
                    );
                }
            }
            ParticlesSpec::Poured {
                species,
                settle_time,
                fill_fraction,
                ..
            } => {
                if species.is_empty() {
                    return inv(
                        "particles.species",
                        "[]".into(),
                        "needs at least one species",
                    );
                }
                let mut total: usize = 0;
                for (k, s) in species.iter().enumerate() {
                    if !(s.radius > 0.0 && s.radius.is_finite()) {
                        return inv(
                            &format!("particles.species[{k}].radius"),
                            num(s.radius),
                            "must be finite and > 0 m",
                        );
                    }
                    if s.count == 0 {
                        return inv(
                            &format!("particles.species[{k}].count"),
                            "0".into(),
                            "must be >= 1",
                        );
                    }
                    total = total.saturating_add(s.count);
                    if total > MAX_GRAINS {
                        return inv(
                            &format!("particles.species[{k}].count"),
                            s.count.to_string(),
                            &format!("the total grain count must be at most {MAX_GRAINS}"),
                        );
                    }
                }
                if !(*settle_time >= 0.0 && settle_time.is_finite()) {
                    return inv(
                        "particles.settle_time",
                        num(*settle_time),
                        "must be finite and >= 0 s",
                    );
                }
                if !(*fill_fraction > 0.0 && *fill_fraction <= 0.4) {
                    return inv(
                        "particles.fill_fraction",
                        num(*fill_fraction),
                        "must be in (0, 0.4] (solid volume fraction of the insertion region)",
                    );
                }
                let gv = self.run.gravity;
                if norm(gv) == 0.0 {
                    return inv(
                        "run.gravity",
                        format!("{gv:?}"),
                        "the poured builder needs non-zero gravity to settle the grains",
                    );
                }
                // the builder's gravity axis: the largest |g| component
                let ga = (0..3)
                    .max_by(|&a, &b| gv[a].abs().total_cmp(&gv[b].abs()))
                    .unwrap_or(2);
                if d.periodic[ga] {
                    return inv(
                        "run.gravity",
                        format!("{gv:?}"),
                        &format!(
                            "the poured builder needs gravity along a non-periodic axis, but {} is periodic",
                            AXES[ga]
                        ),
                    );
                }
                let floor = self.walls.iter().any(|w| {
                    parse_normal(&w.normal).is_some_and(|(a, s)| a == ga && s * gv[ga] < 0.0)
                });
                if !floor {
                    return inv(
                        "walls",
                        format!("{} wall(s), none a floor", self.walls.len()),
                        &format!(
                            "the poured builder needs a floor: a wall with normal \"{}{}\" (against gravity)",
                            if gv[ga] < 0.0 { '+' } else { '-' },
                            AXES[ga]
                        ),
                    );
                }
                let solid: f64 = species
                    .iter()
                    .map(|s| s.count as f64 * sphere_volume(s.radius))
                    .sum();
                let space = self.space_between_walls();
                if !(solid <= DENSEST_PACKING * space) {
                    return inv(
                        "particles.species",
                        format!("{} grains, solid volume {:.4e} m^3", total, solid),
                        &format!(
                            "the grains do not fit: the space between the walls is {space:.4e} m^3 and at most {DENSEST_PACKING} of it can be solid (densest sphere packing)"
                        ),
                    );
                }
            }
            ParticlesSpec::Hexagonal { .. } => self.validate_hexagonal(file)?,
        }
        if let Some(rmax) = self.max_radius() {
            self.check_grain_size(rmax, file)?;
        }
        let o = &self.output;
        for (k, name) in o.observables.iter().enumerate() {
            if columns::Column::from_name(name).is_none() {
                return inv(
                    &format!("output.observables[{k}]"),
                    format!("{name:?}"),
                    &format!("must be one of {}", columns::Column::names()),
                );
            }
            if o.observables[..k].contains(name) {
                return inv(
                    &format!("output.observables[{k}]"),
                    format!("{name:?}"),
                    "is listed twice",
                );
            }
        }
        if !o.observables.is_empty() && o.sample_interval.is_none() {
            return inv(
                "output.sample_interval",
                "(missing)".into(),
                "required when output.observables is not empty (s, a multiple of run.dt)",
            );
        }
        for (nm, v) in [
            ("sample_interval", o.sample_interval),
            ("dump_interval", o.dump_interval),
            ("checkpoint_interval", o.checkpoint_interval),
        ] {
            if let Some(v) = v {
                if steps_in(v, r.dt).is_none() {
                    return inv(
                        &format!("output.{nm}"),
                        num(v),
                        &format!(
                            "must be a positive multiple of run.dt = {} s (within a relative {MULTIPLE_TOL:e})",
                            num(r.dt)
                        ),
                    );
                }
            }
        }
        if let ParticlesSpec::List { grains } = &self.particles {
            let mut st = crate::model::state::State::default();
            for gr in grains {
                st.push(gr.radius, self.grains.density, gr.pos, gr.vel, gr.omega);
            }
            crate::scene::start::check_start(self, &st, file)?;
        }
        if let Some(spec) = crate::scene::lattice::LatticeSpec::from_scene(self) {
            // the lattice before settling: exact contacts, no overlap, inside the box
            crate::scene::start::check_start(self, &spec.state(self.grains.density), file)?;
        }
        Ok(())
    }

    /// The field checks of the `hexagonal` builder (see [`ParticlesSpec::Hexagonal`]).
    fn validate_hexagonal(&self, file: &str) -> Result<(), SceneError> {
        let inv = |field: &str, value: String, allowed: &str| {
            Err(SceneError::invalid(file, field, value, allowed))
        };
        let ParticlesSpec::Hexagonal {
            radius,
            rows,
            columns,
            layout,
            vacancies,
            velocity_std,
            settle_time,
            ..
        } = &self.particles
        else {
            return Ok(());
        };
        let (radius, rows, columns) = (*radius, *rows, *columns);
        if !(radius > 0.0 && radius.is_finite()) {
            return inv("particles.radius", num(radius), "must be finite and > 0 m");
        }
        if !(1..=MAX_LATTICE_SIDE).contains(&rows) {
            return inv(
                "particles.rows",
                rows.to_string(),
                &format!("must be in [1, {MAX_LATTICE_SIDE}]"),
            );
        }
        if !(2..=MAX_LATTICE_SIDE).contains(&columns) {
            return inv(
                "particles.columns",
                columns.to_string(),
                &format!(
                    "must be in [2, {MAX_LATTICE_SIDE}] (the x period holds at least two diameters)"
                ),
            );
        }
        if rows * columns > MAX_GRAINS {
            return inv(
                "particles.rows",
                rows.to_string(),
                &format!(
                    "rows x columns = {} sites; at most {MAX_GRAINS} grains are supported",
                    rows * columns
                ),
            );
        }
        let layout = match layout {
            None => None,
            Some(name) => match crate::model::lattice::Layout::from_name(name) {
                Some(l) => Some(l),
                None => {
                    let names: Vec<String> = crate::model::lattice::Layout::ALL
                        .iter()
                        .map(|l| format!("\"{}\"", l.key()))
                        .collect();
                    return inv(
                        "particles.layout",
                        format!("{name:?}"),
                        &format!("must be one of {}", names.join(", ")),
                    );
                }
            },
        };
        match (layout, vacancies) {
            (Some(l), Some(_)) => {
                return inv(
                    "particles.vacancies",
                    format!("(given with layout = {:?})", l.key()),
                    "give at most one of `layout` (a named layout) or `vacancies` (explicit [row, col] sites)",
                );
            }
            (Some(l), None)
                if (rows, columns)
                    != (
                        crate::model::lattice::MODULE_ROWS,
                        crate::model::lattice::MODULE_COLUMNS,
                    ) =>
            {
                return inv(
                    "particles.layout",
                    format!("{:?}", l.key()),
                    &format!(
                        "the named layouts are defined on the {} x {} module, but the lattice is {rows} x {columns}: set rows = {}, columns = {} or give explicit `vacancies`",
                        crate::model::lattice::MODULE_ROWS,
                        crate::model::lattice::MODULE_COLUMNS,
                        crate::model::lattice::MODULE_ROWS,
                        crate::model::lattice::MODULE_COLUMNS
                    ),
                );
            }
            (None, Some(v)) => {
                for (k, &[row, col]) in v.iter().enumerate() {
                    if row >= rows || col >= columns {
                        return inv(
                            &format!("particles.vacancies[{k}]"),
                            format!("[{row}, {col}]"),
                            &format!(
                                "must be a site [row, col] with row in [0, {}] and col in [0, {}]",
                                rows - 1,
                                columns - 1
                            ),
                        );
                    }
                    if v[..k].contains(&[row, col]) {
                        return inv(
                            &format!("particles.vacancies[{k}]"),
                            format!("[{row}, {col}]"),
                            "is listed twice",
                        );
                    }
                }
                if v.len() >= rows * columns {
                    return inv(
                        "particles.vacancies",
                        format!("{} sites", v.len()),
                        "leaves no grain: at least one site must stay occupied",
                    );
                }
            }
            _ => {}
        }
        if !(*velocity_std >= 0.0 && velocity_std.is_finite()) {
            return inv(
                "particles.velocity_std",
                num(*velocity_std),
                "must be finite and >= 0 m/s",
            );
        }
        if !(*settle_time >= 0.0 && settle_time.is_finite()) {
            return inv(
                "particles.settle_time",
                num(*settle_time),
                "must be finite and >= 0 s",
            );
        }
        let d = &self.domain;
        if !d.periodic[0] {
            return inv(
                "domain.periodic[0]",
                "false".into(),
                "the hexagonal builder tiles x periodically: must be true",
            );
        }
        if d.periodic[2] {
            return inv(
                "domain.periodic[2]",
                "true".into(),
                "the hexagonal builder stacks rows on a floor along z: must be false",
            );
        }
        let period = 2.0 * radius * columns as f64;
        let lx = d.hi[0] - d.lo[0];
        if !((lx - period).abs() <= MULTIPLE_TOL * period) {
            return inv(
                "domain.hi[0]",
                num(d.hi[0]),
                &format!(
                    "the x length {} m must equal the lattice period 2 x radius x columns = {} m (domain.lo[0] = {} m)",
                    num(lx),
                    num(period),
                    num(d.lo[0])
                ),
            );
        }
        let g = self.run.gravity;
        if !(g[0] == 0.0 && g[1] == 0.0 && g[2] < 0.0) {
            return inv(
                "run.gravity",
                format!("{g:?}"),
                "the hexagonal builder stacks rows on the floor: gravity must point along -z (g_x = g_y = 0, g_z < 0)",
            );
        }
        if !self
            .walls
            .iter()
            .any(|w| parse_normal(&w.normal) == Some((2, 1.0)))
        {
            return inv(
                "walls",
                format!("{} wall(s), none a floor", self.walls.len()),
                "the hexagonal builder needs a floor: a wall with normal \"+z\"",
            );
        }
        let Some(spec) = crate::scene::lattice::LatticeSpec::from_scene(self) else {
            return Ok(());
        };
        let top = spec.lattice.floor + spec.lattice.height();
        let ceiling = self
            .walls
            .iter()
            .filter(|w| parse_normal(&w.normal) == Some((2, -1.0)))
            .map(|w| w.position)
            .fold(d.hi[2], f64::min);
        if !(top <= ceiling) {
            return inv(
                "particles.rows",
                rows.to_string(),
                &format!(
                    "the lattice reaches z = {top:.4e} m (floor {} m + 2R + (rows - 1) sqrt(3) R) but the ceiling is at {} m",
                    num(spec.lattice.floor),
                    num(ceiling)
                ),
            );
        }
        Ok(())
    }

    /// Volume of the box between the walls (each axis bounded by the domain and by the walls
    /// facing into it), m^3.
    pub fn space_between_walls(&self) -> f64 {
        let (mut lo, mut hi) = (self.domain.lo, self.domain.hi);
        for w in &self.walls {
            if let Some((a, sign)) = parse_normal(&w.normal) {
                if sign > 0.0 {
                    lo[a] = lo[a].max(w.position);
                } else {
                    hi[a] = hi[a].min(w.position);
                }
            }
        }
        (0..3).map(|a| (hi[a] - lo[a]).max(0.0)).product()
    }

    /// Checks that depend on the largest grain radius `rmax` (known before building except for
    /// CSV sources): every periodic length holds two largest diameters, facing walls leave room
    /// for one, and the box is not absurdly large for its grains.
    pub fn check_grain_size(&self, rmax: f64, file: &str) -> Result<(), SceneError> {
        let d = &self.domain;
        for a in 0..3 {
            let l = d.hi[a] - d.lo[a];
            if d.periodic[a] && !(l >= 4.0 * rmax * (1.0 - MULTIPLE_TOL)) {
                return Err(SceneError::invalid(
                    file,
                    format!("domain.hi[{a}]"),
                    num(d.hi[a]),
                    format!(
                        "the periodic length along {} is {} m; it must be at least two largest grain diameters ({} m)",
                        AXES[a],
                        num(l),
                        num(4.0 * rmax)
                    ),
                ));
            }
        }
        let cells: f64 = (0..3)
            .map(|a| ((d.hi[a] - d.lo[a]) / (2.0 * rmax)).max(1.0))
            .product();
        if !(cells <= MAX_BOX_CELLS) {
            return Err(SceneError::invalid(
                file,
                "domain.hi",
                format!("{:?}", d.hi),
                format!(
                    "the box spans {cells:.3e} cubes of the largest grain diameter ({} m); at most {MAX_BOX_CELLS:e} are supported (the neighbour grid would not fit in memory)",
                    num(2.0 * rmax)
                ),
            ));
        }
        for (i, wp) in self.walls.iter().enumerate() {
            let Some((a, 1.0)) = parse_normal(&wp.normal) else {
                continue;
            };
            for (j, wm) in self.walls.iter().enumerate() {
                if parse_normal(&wm.normal) != Some((a, -1.0)) {
                    continue;
                }
                let gap = wm.position - wp.position;
                // the same tolerance as a grain against one wall in `check_start`
                let tol = 1.0 - crate::scene::start::START_OVERLAP_TOLERANCE;
                if !(gap >= 2.0 * rmax * tol) {
                    return Err(SceneError::invalid(
                        file,
                        format!("walls[{j}].position"),
                        num(wm.position),
                        format!(
                            "wall `{}` ({}) and wall `{}` (walls[{i}], {} at {} m) leave a gap of {} m; it must be at least the largest grain diameter ({} m)",
                            wm.name,
                            wm.normal,
                            wp.name,
                            wp.normal,
                            num(wp.position),
                            num(gap),
                            num(2.0 * rmax)
                        ),
                    ));
                }
            }
        }
        Ok(())
    }
}

/// Largest number of grains a poured scene may ask for.
pub const MAX_GRAINS: usize = 10_000_000;

/// Largest box volume in cubes of the largest grain diameter (bounds the neighbour grid).
pub const MAX_BOX_CELLS: f64 = 1e7;

/// Densest packing fraction of equal spheres (Kepler), an upper bound for any packing.
pub const DENSEST_PACKING: f64 = 0.7405;

fn sphere_volume(r: f64) -> f64 {
    4.0 / 3.0 * std::f64::consts::PI * r * r * r
}

/// A duration as TOML (`{ steps = 10, seconds = 1.0 }`).
fn fmt_duration(d: &Duration) -> String {
    let mut parts = Vec::new();
    if let Some(n) = d.steps {
        parts.push(format!("steps = {n}"));
    }
    if let Some(t) = d.seconds {
        parts.push(format!("seconds = {}", num(t)));
    }
    if parts.is_empty() {
        "{}".into()
    } else {
        format!("{{ {} }}", parts.join(", "))
    }
}

/// A wall motion as TOML.
fn fmt_motion(m: &MotionSpec) -> String {
    match *m {
        MotionSpec::Static => "{ kind = \"static\" }".into(),
        MotionSpec::Vibrating {
            amplitude,
            gamma,
            frequency,
            phase,
        } => {
            let mut parts = vec!["kind = \"vibrating\"".to_string()];
            if let Some(a) = amplitude {
                parts.push(format!("amplitude = {}", num(a)));
            }
            if let Some(g) = gamma {
                parts.push(format!("gamma = {}", num(g)));
            }
            parts.push(format!("frequency = {}", num(frequency)));
            if phase != 0.0 {
                parts.push(format!("phase = {}", num(phase)));
            }
            format!("{{ {} }}", parts.join(", "))
        }
    }
}

pub(crate) fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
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
