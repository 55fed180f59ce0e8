//! Field-by-field validation, one function per table, and the limits it enforces.
//!
//! [`Scene::validate`] checks `[run]`, `[grains]`, `[contacts]`, `[domain]`, `[[walls]]`,
//! `[particles]` and `[output]` in that order, resolving each into the model types of a
//! [`ValidScene`] as it goes; then the sizes that depend on the largest radius, and, for the
//! builders whose state is known without building (an explicit `list`, a lattice), the start
//! checks of [`super::start`]. The first problem found is returned, naming the file, the field,
//! the value and the allowed range.
//!
//! Besides the ranges of each field: wall and surface names are unique per kind; a builder's
//! grain count must fit the process's memory limit before its grains are made
//! ([`super::memory`]); and the walls and cone faces that move must leave room for the grains at
//! their closest approach ([`super::sweep`]): a grain's diameter between facing bounds, the
//! lattice's height above its floor, the poured grains' volume.

use super::columns::Column;
use super::format::{
    fmt_duration, fmt_motion, HexagonalSpec, ListSpec, MotionSpec, ParticlesSpec, PouredSpec,
    Scene, VibratingSpec,
};
use super::lattice::LatticeSpec;
use super::valid::{
    between_walls, LatticeStart, Output, Particles, Pour, Settle, ValidScene, ValidSurface,
    ValidWall,
};
use super::{norm, num, parse_normal, steps_in, AXES};
use crate::model::contact::Coeffs;
use crate::model::lattice::{Lattice, Layout, Site, MODULE_COLUMNS, MODULE_ROWS};
use crate::model::neighbor::BoxGeom;
use crate::model::state::State;
use crate::model::surfaces::{Cone, OpenFaces, Shape, ZCylinder};
use crate::model::walls::Motion;
use crate::util::error::SceneError;

/// Largest number of steps a scene may ask for, for its run (`run.duration`) and for each
/// settling stage (`particles.settle_time`), and largest output interval in steps: 1e11 steps
/// is more than a day of the fastest scene at 1e6 steps/s, and keeps every step count and its
/// sums far inside `u64` (and exactly representable as `f64`).
pub const MAX_STEPS: u64 = 100_000_000_000;

/// Largest seed (`run.seed`, `particles.pour_seed`, `particles.velocity_seed`): TOML integers
/// are signed 64-bit, so a larger seed could not be written back into the scene that
/// checkpoints embed and hashes are computed from.
pub const MAX_SEED: u64 = i64::MAX as u64;

/// A vibrating wall needs at least this many steps per period: `f dt <= 1/20`, a tenth of the
/// Nyquist limit `f dt = 1/2`. The grains feel the plate through its position sampled once a
/// step, whose second difference is the acceleration `A w^2 [sin(pi f dt) / (pi f dt)]^2`: at
/// 20 steps per period that is within 1% (0.8%) of `A w^2`, so `Gamma` is what the scene says; at
/// the Nyquist limit the sampled plate is static (`sin(w t)` sampled at `t = k / (2 f)` is zero).
pub const MIN_STEPS_PER_PERIOD: f64 = 20.0;

/// Largest number of grains a poured scene may ask for.
pub const MAX_GRAINS: usize = 10_000_000;

/// Largest box volume in cubes of the largest grain diameter (bounds the neighbour grid).
pub const MAX_BOX_CELLS: f64 = 1e7;

/// Densest packing fraction of equal spheres (Kepler), an upper bound for any packing.
pub const DENSEST_PACKING: f64 = 0.7405;

/// Largest number of rows or columns of a hexagonal lattice.
pub const MAX_LATTICE_SIDE: usize = 100_000;

/// Relative tolerance for "is a multiple of dt".
pub(crate) const MULTIPLE_TOL: f64 = 1e-9;

pub(super) fn sphere_volume(r: f64) -> f64 {
    4.0 / 3.0 * std::f64::consts::PI * r * r * r
}

/// Slices of the numerical volume of a container with curved walls ([`container_volume`]).
const VOLUME_SLICES: usize = 4000;

/// Volume of the space between the walls (`lo`, `hi`: the box between the planes) and inside
/// every curved wall, m^3: the midpoint sum over [`VOLUME_SLICES`] slices along z of the
/// cross-section `min(box area, pi r(z)^2)`, `r(z)` the smallest
/// [`Shape::section_radius`] (an estimate: the disc is not clipped by the box's corners). The
/// box's volume without curved walls.
pub(crate) fn container_volume(lo: [f64; 3], hi: [f64; 3], surfaces: &[ValidSurface]) -> f64 {
    let area = (hi[0] - lo[0]).max(0.0) * (hi[1] - lo[1]).max(0.0);
    let height = (hi[2] - lo[2]).max(0.0);
    if surfaces.is_empty() {
        return area * height;
    }
    let dz = height / VOLUME_SLICES as f64;
    (0..VOLUME_SLICES)
        .map(|i| {
            let z = lo[2] + (i as f64 + 0.5) * dz;
            let disc = surfaces
                .iter()
                .filter_map(|s| s.shape.section_radius(z))
                .map(|r| std::f64::consts::PI * r * r)
                .fold(area, f64::min);
            disc * dz
        })
        .sum()
}

/// The validation of one scene: its file name for the messages.
struct Check<'a> {
    scene: &'a Scene,
    file: &'a str,
}

impl Check<'_> {
    fn inv<T>(
        &self,
        field: &str,
        value: impl std::fmt::Display,
        allowed: &str,
    ) -> Result<T, SceneError> {
        Err(SceneError::invalid(self.file, field, value, allowed))
    }

    /// Names are unique per kind: `names[k]` (of `table[k]`) must not repeat an earlier name.
    /// A name identifies its wall in messages, in the observables of the bottom plate and in
    /// the LAMMPS and LIGGGHTS decks (`fix wall_<name>`: a second fix of the same ID silently
    /// replaces the first in LAMMPS).
    fn unique_name(
        &self,
        table: &str,
        what: &str,
        names: &[&str],
        k: usize,
    ) -> Result<(), SceneError> {
        if let Some(j) = names[..k].iter().position(|n| *n == names[k]) {
            return self.inv(
                &format!("{table}[{k}].name"),
                format!("{:?}", names[k]),
                &format!(
                    "is already the name of {table}[{j}]: every {what} needs its own name (names identify the {what}s in messages and in the LAMMPS and LIGGGHTS decks)"
                ),
            );
        }
        Ok(())
    }

    /// The expected memory of `grains` grains of largest radius `rmax` against the process's
    /// limit ([`super::memory`]), before they are made; `field` and `value` name the count.
    fn memory(
        &self,
        field: &str,
        value: String,
        grains: usize,
        geom: &BoxGeom,
        rmax: f64,
    ) -> Result<(), SceneError> {
        let cells = if rmax > 0.0 && rmax.is_finite() {
            super::memory::box_cells(geom.lo, geom.hi, rmax)
        } else {
            1.0
        };
        super::memory::check(
            self.file,
            field,
            value,
            grains as u64,
            self.scene.walls.len(),
            self.scene.surfaces.len(),
            cells,
        )
    }

    /// A seed in `[0, MAX_SEED]`.
    fn seed(&self, field: &str, seed: u64) -> Result<(), SceneError> {
        if seed > MAX_SEED {
            return self.inv(
                field,
                seed,
                &format!(
                    "must be in [0, {MAX_SEED}] (TOML integers are signed 64-bit: a larger seed could not be written into checkpoints and scene hashes)"
                ),
            );
        }
        Ok(())
    }

    /// `time / dt` rounded, as a step count at most [`MAX_STEPS`] (`what` says what it counts).
    fn steps_of(&self, field: &str, time: f64, dt: f64, what: &str) -> Result<u64, SceneError> {
        let n = (time / dt).round();
        if !(n <= MAX_STEPS as f64) {
            return self.inv(
                field,
                num(time),
                &format!(
                    "{what} is {n:e} steps of run.dt = {} s; at most {MAX_STEPS} ({:e}) steps are supported",
                    num(dt),
                    MAX_STEPS as f64
                ),
            );
        }
        Ok(n as u64)
    }

    /// `[run]`: the time step, the duration in steps, gravity, the overlap limit, the skin and
    /// the seed.
    fn run(&self) -> Result<(f64, u64), SceneError> {
        let r = &self.scene.run;
        if !(r.dt > 0.0 && r.dt.is_finite()) {
            return self.inv("run.dt", num(r.dt), "must be a finite time step > 0 s");
        }
        let steps = match (r.duration.steps, r.duration.seconds) {
            (Some(_), Some(_)) | (None, None) => {
                return self.inv(
                    "run.duration",
                    fmt_duration(&r.duration),
                    "give exactly one of `steps` (a count) or `seconds` (s)",
                )
            }
            (None, Some(t)) if !(t >= 0.0 && t.is_finite()) => {
                return self.inv("run.duration.seconds", num(t), "must be finite and >= 0 s");
            }
            (None, Some(t)) => self.steps_of("run.duration.seconds", t, r.dt, "the duration")?,
            (Some(n), None) if n > MAX_STEPS => {
                return self.inv(
                    "run.duration.steps",
                    n,
                    &format!("must be at most {MAX_STEPS} ({:e}) steps", MAX_STEPS as f64),
                );
            }
            (Some(n), None) => n,
        };
        for (a, g) in r.gravity.iter().enumerate() {
            if !g.is_finite() {
                return self.inv(
                    &format!("run.gravity[{a}]"),
                    num(*g),
                    "must be finite (m/s^2)",
                );
            }
        }
        if !(r.max_overlap_fraction > 0.0 && r.max_overlap_fraction <= 0.5) {
            return self.inv(
                "run.max_overlap_fraction",
                num(r.max_overlap_fraction),
                "must be in (0, 0.5]",
            );
        }
        if let Some(s) = r.skin {
            if !(s > 0.0 && s.is_finite()) {
                return self.inv("run.skin", num(s), "must be finite and > 0 m");
            }
        }
        self.seed("run.seed", r.seed)?;
        Ok((r.dt, steps))
    }

    /// `[grains]`: density, Poisson ratio, Young modulus.
    fn grains(&self) -> Result<f64, SceneError> {
        let g = &self.scene.grains;
        if !(g.density > 0.0 && g.density.is_finite()) {
            return self.inv(
                "grains.density",
                num(g.density),
                "must be finite and > 0 kg/m^3",
            );
        }
        if let Some(nu) = g.poisson {
            if !(-1.0 < nu && nu < 0.5) {
                return self.inv("grains.poisson", num(nu), "must be in (-1, 0.5)");
            }
        }
        if let Some(y) = g.young {
            if !(y > 0.0 && y.is_finite()) {
                return self.inv("grains.young", num(y), "must be finite and > 0 Pa");
            }
        }
        Ok(g.density)
    }

    /// `[contacts]`: the grain-grain law is present and every law is in range.
    fn contacts(&self) -> Result<Coeffs, SceneError> {
        let contacts = &self.scene.contacts;
        let Some(&grain_grain) = contacts.get("grain_grain") else {
            let keys: Vec<_> = contacts.keys().map(|k| k.as_str()).collect();
            return self.inv(
                "contacts.grain_grain",
                "(missing)",
                &format!(
                    "the grain-grain contact law [contacts.grain_grain] is required (found: {})",
                    if keys.is_empty() {
                        "none".to_string()
                    } else {
                        keys.join(", ")
                    }
                ),
            );
        };
        for (name, c) in contacts {
            let f = |k: &str| format!("contacts.{name}.{k}");
            if !(c.kn > 0.0 && c.kn.is_finite()) {
                return self.inv(&f("kn"), num(c.kn), "must be finite and > 0 Pa");
            }
            for (k, v, unit) in [
                ("kt", c.kt, "Pa"),
                ("gamma_n", c.gamma_n, "1/(s m)"),
                ("gamma_t", c.gamma_t, "1/(s m)"),
            ] {
                if !(v >= 0.0 && v.is_finite()) {
                    return self.inv(&f(k), num(v), &format!("must be finite and >= 0 {unit}"));
                }
            }
            if !(c.mu >= 0.0 && c.mu.is_finite()) {
                return self.inv(&f("mu"), num(c.mu), "must be finite and >= 0");
            }
            if c.mu > 0.0 && c.kt == 0.0 && c.gamma_t > 0.0 {
                return self.inv(
                    &f("kt"),
                    num(c.kt),
                    "must be > 0 when mu > 0 and gamma_t > 0 (the Coulomb back-solve divides by kt)",
                );
            }
        }
        Ok(grain_grain)
    }

    /// `[domain]`: a finite box with `lo < hi` along each axis.
    fn domain(&self) -> Result<BoxGeom, SceneError> {
        let d = &self.scene.domain;
        for a in 0..3 {
            if !d.lo[a].is_finite() {
                return self.inv(
                    &format!("domain.lo[{a}]"),
                    num(d.lo[a]),
                    "must be finite (m)",
                );
            }
            if !(d.hi[a].is_finite() && d.hi[a] > d.lo[a] && (d.hi[a] - d.lo[a]).is_finite()) {
                return self.inv(
                    &format!("domain.hi[{a}]"),
                    num(d.hi[a]),
                    &format!("must be finite and > domain.lo[{a}] = {} m", num(d.lo[a])),
                );
            }
        }
        Ok(BoxGeom {
            lo: d.lo,
            hi: d.hi,
            periodic: d.periodic,
        })
    }

    /// `[[walls]]`: normals, positions, contact laws and motions, resolved.
    fn walls(&self, geom: &BoxGeom, dt: f64) -> Result<Vec<ValidWall>, SceneError> {
        let mut out = Vec::with_capacity(self.scene.walls.len());
        let names: Vec<&str> = self.scene.walls.iter().map(|w| w.name.as_str()).collect();
        for (k, w) in self.scene.walls.iter().enumerate() {
            let f = |x: &str| format!("walls[{k}].{x}");
            self.unique_name("walls", "wall", &names, k)?;
            let Some((axis, sign)) = parse_normal(&w.normal) else {
                return self.inv(
                    &f("normal"),
                    format!("{:?}", w.normal),
                    "must be one of \"+x\", \"-x\", \"+y\", \"-y\", \"+z\", \"-z\" (the side the grains are on)",
                );
            };
            if geom.periodic[axis] {
                return self.inv(
                    &f("normal"),
                    format!("{:?}", w.normal),
                    &format!(
                        "a wall cannot stand on the periodic axis {}: make domain.periodic[{axis}] false or orient the wall along a non-periodic axis",
                        AXES[axis]
                    ),
                );
            }
            if !(w.position >= geom.lo[axis] && w.position <= geom.hi[axis]) {
                return self.inv(
                    &f("position"),
                    num(w.position),
                    &format!(
                        "must lie inside the domain along {}: [{}, {}] m",
                        AXES[axis],
                        num(geom.lo[axis]),
                        num(geom.hi[axis])
                    ),
                );
            }
            let Some(&coeffs) = self.scene.contacts.get(&w.contact) else {
                let keys: Vec<_> = self.scene.contacts.keys().map(|s| s.as_str()).collect();
                return self.inv(
                    &f("contact"),
                    format!("{:?}", w.contact),
                    &format!("must be a key of [contacts]: {}", keys.join(", ")),
                );
            };
            let (motion, vibration) = self.motion(&f, &w.motion, dt)?;
            out.push(ValidWall {
                index: k,
                name: w.name.clone(),
                normal: w.normal.clone(),
                axis,
                sign,
                position: w.position,
                contact: w.contact.clone(),
                coeffs,
                motion,
                vibration,
            });
        }
        Ok(out)
    }

    /// A wall's or surface's `motion` (`f` makes the field name: `walls[0].motion`, ...):
    /// frequency, phase, exactly one of amplitude or gamma, enough steps per period; the motion
    /// with its amplitude resolved and the vibration as written.
    fn motion(
        &self,
        f: &dyn Fn(&str) -> String,
        m: &MotionSpec,
        dt: f64,
    ) -> Result<(Motion, Option<VibratingSpec>), SceneError> {
        let gnorm = norm(self.scene.run.gravity);
        Ok(match *m {
            MotionSpec::Static => (Motion::STATIC, None),
            MotionSpec::Vibrating(v) => {
                if !(v.frequency > 0.0 && v.frequency.is_finite()) {
                    return self.inv(
                        &f("motion.frequency"),
                        num(v.frequency),
                        "must be finite and > 0 Hz",
                    );
                }
                if !v.phase.is_finite() {
                    return self.inv(&f("motion.phase"), num(v.phase), "must be finite (rad)");
                }
                match (v.amplitude, v.gamma) {
                    (Some(_), Some(_)) | (None, None) => {
                        return self.inv(
                        &f("motion"),
                        fmt_motion(m),
                        "a vibrating wall needs exactly one of `amplitude` (m) or `gamma` (A w^2 / |g|)",
                    );
                    }
                    (Some(a), None) if !(a >= 0.0 && a.is_finite()) => {
                        return self.inv(
                            &f("motion.amplitude"),
                            num(a),
                            "must be finite and >= 0 m",
                        );
                    }
                    (None, Some(gm)) if !(gm >= 0.0 && gm.is_finite()) => {
                        return self.inv(&f("motion.gamma"), num(gm), "must be finite and >= 0");
                    }
                    (None, Some(gm)) if gnorm == 0.0 => {
                        return self.inv(
                        &f("motion.gamma"),
                        num(gm),
                        "needs non-zero run.gravity (Gamma = A w^2 / |g|); give `amplitude` in m instead",
                    );
                    }
                    _ => {}
                }
                let fdt = v.frequency * dt;
                if !(fdt <= 1.0 / MIN_STEPS_PER_PERIOD) {
                    return self.inv(
                    &f("motion.frequency"),
                    num(v.frequency),
                    &format!(
                        "f x run.dt = {} ({} steps per period); at least {MIN_STEPS_PER_PERIOD} steps per period are required (f x dt <= {}, a tenth of the Nyquist limit 0.5) so that the sampled plate keeps its acceleration A w^2 within 1%: lower run.dt to at most {} s or the frequency",
                        num(fdt),
                        num(1.0 / fdt),
                        num(1.0 / MIN_STEPS_PER_PERIOD),
                        num(1.0 / (MIN_STEPS_PER_PERIOD * v.frequency))
                    ),
                );
                }
                let a = v.amplitude(gnorm);
                if !a.is_finite() {
                    return self.inv(
                        &f("motion"),
                        fmt_motion(m),
                        &format!("gives a non-finite amplitude {a:?} m"),
                    );
                }
                (Motion::vibrating(a, v.frequency, v.phase), Some(v))
            }
        })
    }

    /// `[[surfaces]]`: kinds, the fields of each kind, geometry inside the domain, contact laws
    /// and motions (a cone's phase must be 0), resolved. `rmax` is the largest grain radius
    /// known before building (None for a CSV file: the bounds that need it are checked by the
    /// start checks of the built state).
    fn surfaces(
        &self,
        geom: &BoxGeom,
        dt: f64,
        rmax: Option<f64>,
    ) -> Result<Vec<ValidSurface>, SceneError> {
        let mut out = Vec::with_capacity(self.scene.surfaces.len());
        let names: Vec<&str> = self
            .scene
            .surfaces
            .iter()
            .map(|w| w.name.as_str())
            .collect();
        for (k, w) in self.scene.surfaces.iter().enumerate() {
            let f = |x: &str| format!("surfaces[{k}].{x}");
            self.unique_name("surfaces", "curved wall", &names, k)?;
            for a in 0..2 {
                if geom.periodic[a] {
                    return self.inv(
                        &format!("domain.periodic[{a}]"),
                        "true",
                        &format!(
                            "a curved wall (surfaces[{k}], `{}`) closes the container in x and y: {} must not be periodic",
                            w.name, AXES[a]
                        ),
                    );
                }
            }
            let given = |field: &str, v: bool| -> Result<(), SceneError> {
                if v {
                    return self.inv(
                        &f(field),
                        "(given)",
                        &format!("does not apply to kind = {:?}: remove it", w.kind),
                    );
                }
                Ok(())
            };
            let need = |field: &str, v: Option<f64>| -> Result<f64, SceneError> {
                match v {
                    None => self.inv(
                        &f(field),
                        "(missing)",
                        &format!("required for kind = {:?} (m)", w.kind),
                    ),
                    Some(x) if !x.is_finite() => self.inv(&f(field), num(x), "must be finite (m)"),
                    Some(x) => Ok(x),
                }
            };
            // the container's widest radius, checked against the domain below
            let (shape, widest) = match w.kind.as_str() {
                "zcylinder" => {
                    given("radius_lo", w.radius_lo.is_some())?;
                    given("radius_hi", w.radius_hi.is_some())?;
                    given("z_lo", w.z_lo.is_some())?;
                    given("z_hi", w.z_hi.is_some())?;
                    given("open", !w.open.is_empty())?;
                    let rc = need("radius", w.radius)?;
                    let rmin_allowed = rmax.unwrap_or(0.0);
                    if !(rc > rmin_allowed) {
                        return self.inv(
                            &f("radius"),
                            num(rc),
                            &format!(
                                "must be > the largest grain radius ({} m), so that a grain fits inside",
                                num(rmin_allowed)
                            ),
                        );
                    }
                    (Shape::Cylinder(ZCylinder { radius: rc }), rc)
                }
                "cone" => {
                    given("radius", w.radius.is_some())?;
                    let rlo = need("radius_lo", w.radius_lo)?;
                    let rhi = need("radius_hi", w.radius_hi)?;
                    let zlo = need("z_lo", w.z_lo)?;
                    let zhi = need("z_hi", w.z_hi)?;
                    for (field, r) in [("radius_lo", rlo), ("radius_hi", rhi)] {
                        if !(r >= 0.0) {
                            return self.inv(&f(field), num(r), "must be >= 0 m");
                        }
                    }
                    if rlo == 0.0 && rhi == 0.0 {
                        return self.inv(
                            &f("radius_hi"),
                            num(rhi),
                            "radius_lo and radius_hi cannot both be 0 m",
                        );
                    }
                    if !(zhi > zlo) {
                        return self.inv(
                            &f("z_hi"),
                            num(zhi),
                            &format!("must be > surfaces[{k}].z_lo = {} m", num(zlo)),
                        );
                    }
                    if geom.periodic[2] {
                        return self.inv(
                            "domain.periodic[2]",
                            "true",
                            &format!("a cone (surfaces[{k}]) needs a non-periodic z axis"),
                        );
                    }
                    for (field, z) in [("z_lo", zlo), ("z_hi", zhi)] {
                        if !(z >= geom.lo[2] && z <= geom.hi[2]) {
                            return self.inv(
                                &f(field),
                                num(z),
                                &format!(
                                    "must lie inside the domain along z: [{}, {}] m",
                                    num(geom.lo[2]),
                                    num(geom.hi[2])
                                ),
                            );
                        }
                    }
                    // LAMMPS's curvature factor sqrt(delta R rwall / (rwall + R)) with
                    // rwall = -2 R(z_s) is NaN when R(z_s) < R / 2 (model::surfaces); every
                    // lateral contact point has R(z_s) >= min(radius_lo, radius_hi)
                    let narrow = rlo.min(rhi);
                    if let Some(r) = rmax {
                        if !(narrow > 0.5 * r) {
                            let field = if rlo <= rhi { "radius_lo" } else { "radius_hi" };
                            return self.inv(
                                &f(field),
                                num(narrow),
                                &format!(
                                    "must be > half the largest grain radius ({} m): LAMMPS's curvature factor of a cone contact, sqrt(delta R rwall / (rwall + R)) with rwall = -2 R(z), is not finite where the cone's radius is below R / 2 (truncate the cone)",
                                    num(0.5 * r)
                                ),
                            );
                        }
                    }
                    let mut open = OpenFaces::default();
                    for (j, face) in w.open.iter().enumerate() {
                        let slot = match face.as_str() {
                            "lo" => &mut open.lo,
                            "hi" => &mut open.hi,
                            "side" => &mut open.side,
                            _ => {
                                return self.inv(
                                    &f(&format!("open[{j}]")),
                                    format!("{face:?}"),
                                    "must be one of \"lo\", \"hi\", \"side\"",
                                )
                            }
                        };
                        if *slot {
                            return self.inv(
                                &f(&format!("open[{j}]")),
                                format!("{face:?}"),
                                "is listed twice",
                            );
                        }
                        *slot = true;
                    }
                    let cone = Cone::new([0.0, 0.0], rlo, rhi, zlo, zhi, open).map_err(|e| {
                        SceneError::invalid(self.file, f("kind"), "\"cone\"", e.to_string())
                    })?;
                    (Shape::Cone(cone), rlo.max(rhi))
                }
                other => {
                    return self.inv(
                        &f("kind"),
                        format!("{other:?}"),
                        "must be \"zcylinder\" (inner surface of a cylinder around the z axis through x = y = 0) or \"cone\" (inside of a cone around that axis)",
                    )
                }
            };
            for a in 0..2 {
                if !(geom.lo[a] <= -widest && geom.hi[a] >= widest) {
                    return self.inv(
                        &format!("domain.lo[{a}]"),
                        num(geom.lo[a]),
                        &format!(
                            "the domain must contain surfaces[{k}] (`{}`, radius {} m around {} = 0): domain.lo[{a}] <= {} m and domain.hi[{a}] >= {} m",
                            w.name,
                            num(widest),
                            AXES[a],
                            num(-widest),
                            num(widest)
                        ),
                    );
                }
            }
            let Some(&coeffs) = self.scene.contacts.get(&w.contact) else {
                let keys: Vec<_> = self.scene.contacts.keys().map(|s| s.as_str()).collect();
                return self.inv(
                    &f("contact"),
                    format!("{:?}", w.contact),
                    &format!("must be a key of [contacts]: {}", keys.join(", ")),
                );
            };
            let (motion, vibration) = self.motion(&f, &w.motion, dt)?;
            if let (Shape::Cone(_), Some(v)) = (shape, vibration) {
                if v.phase != 0.0 {
                    return self.inv(
                        &f("motion.phase"),
                        num(v.phase),
                        "must be 0 for a cone: a vibrating cone is a LAMMPS dynamic region moved by A - A cos(w t) (the wiggle phase), with the backward-difference wall velocity",
                    );
                }
            }
            out.push(ValidSurface {
                index: k,
                name: w.name.clone(),
                shape,
                contact: w.contact.clone(),
                coeffs,
                motion,
                vibration,
            });
        }
        // a cone continued by a cylinder of its top radius must leave its top face open
        for c in &out {
            let Shape::Cone(cone) = c.shape else { continue };
            for s in &out {
                let Shape::Cylinder(cyl) = s.shape else {
                    continue;
                };
                let continued = (cone.radius_hi - cyl.radius).abs() <= MULTIPLE_TOL * cyl.radius;
                if continued && !cone.open.hi {
                    return self.inv(
                        &format!("surfaces[{}].open", c.index),
                        format!("{:?}", self.scene.surfaces[c.index].open),
                        &format!(
                            "must contain \"hi\": the cylinder surfaces[{}] (`{}`) continues the cone at its top radius {} m, so its top face is the way into the cylinder, not a wall",
                            s.index,
                            s.name,
                            num(cyl.radius)
                        ),
                    );
                }
            }
        }
        Ok(out)
    }

    /// `[particles]`, by builder.
    fn particles(
        &self,
        geom: &BoxGeom,
        walls: &[ValidWall],
        surfaces: &[ValidSurface],
        density: f64,
        dt: f64,
    ) -> Result<Particles, SceneError> {
        match &self.scene.particles {
            ParticlesSpec::List(l) => self.list(l, geom, density),
            ParticlesSpec::Csv(c) => {
                if c.path.as_os_str().is_empty() {
                    return self.inv(
                        "particles.path",
                        "\"\"",
                        "must name a CSV file (relative to the scene file)",
                    );
                }
                Ok(Particles::Csv(c.path.clone()))
            }
            ParticlesSpec::Poured(p) => self.poured(p, geom, walls, surfaces, dt),
            ParticlesSpec::Hexagonal(h) => self.hexagonal(h, geom, walls, density, dt),
        }
    }

    /// The `list` builder: every grain's radius and vectors, as the state at step 0.
    fn list(&self, l: &ListSpec, geom: &BoxGeom, density: f64) -> Result<Particles, SceneError> {
        if l.grains.is_empty() {
            return self.inv("particles.grains", "[]", "needs at least one grain");
        }
        if l.grains.len() > MAX_GRAINS {
            return self.inv(
                "particles.grains",
                format!("{} grains", l.grains.len()),
                &format!("at most {MAX_GRAINS} grains are supported"),
            );
        }
        let rmax = l.grains.iter().map(|g| g.radius).fold(0.0, f64::max);
        self.memory(
            "particles.grains",
            format!("{} grains", l.grains.len()),
            l.grains.len(),
            geom,
            rmax,
        )?;
        let mut st = State::default();
        for (k, gr) in l.grains.iter().enumerate() {
            if !(gr.radius > 0.0 && gr.radius.is_finite()) {
                return self.inv(
                    &format!("particles.grains[{k}].radius"),
                    num(gr.radius),
                    "must be finite and > 0 m",
                );
            }
            for (nm, v) in [("pos", gr.pos), ("vel", gr.vel), ("omega", gr.omega)] {
                for a in 0..3 {
                    if !v[a].is_finite() {
                        return self.inv(
                            &format!("particles.grains[{k}].{nm}[{a}]"),
                            num(v[a]),
                            "must be finite",
                        );
                    }
                }
            }
            st.push(gr.radius, density, gr.pos, gr.vel, gr.omega);
        }
        Ok(Particles::List(st))
    }

    /// A settling time: finite, >= 0, at most [`MAX_STEPS`] steps.
    fn settle(&self, time: f64, dt: f64) -> Result<Settle, SceneError> {
        if !(time >= 0.0 && time.is_finite()) {
            return self.inv(
                "particles.settle_time",
                num(time),
                "must be finite and >= 0 s",
            );
        }
        let steps = self.steps_of("particles.settle_time", time, dt, "the settling")?;
        Ok(Settle { time, steps })
    }

    /// The `poured` builder: species, settling, fill fraction, gravity along a non-periodic axis
    /// with a floor against it, and room for the grains.
    fn poured(
        &self,
        p: &PouredSpec,
        geom: &BoxGeom,
        walls: &[ValidWall],
        surfaces: &[ValidSurface],
        dt: f64,
    ) -> Result<Particles, SceneError> {
        if p.species.is_empty() {
            return self.inv("particles.species", "[]", "needs at least one species");
        }
        let mut total: usize = 0;
        for (k, s) in p.species.iter().enumerate() {
            if !(s.radius > 0.0 && s.radius.is_finite()) {
                return self.inv(
                    &format!("particles.species[{k}].radius"),
                    num(s.radius),
                    "must be finite and > 0 m",
                );
            }
            if s.count == 0 {
                return self.inv(
                    &format!("particles.species[{k}].count"),
                    "0",
                    "must be >= 1",
                );
            }
            total = total.saturating_add(s.count);
            if total > MAX_GRAINS {
                return self.inv(
                    &format!("particles.species[{k}].count"),
                    s.count,
                    &format!("the total grain count must be at most {MAX_GRAINS}"),
                );
            }
        }
        let rmax = p.species.iter().map(|s| s.radius).fold(0.0, f64::max);
        self.memory(
            "particles.species",
            format!("{} species, {total} grains", p.species.len()),
            total,
            geom,
            rmax,
        )?;
        let settle = self.settle(p.settle_time, dt)?;
        if !(p.fill_fraction > 0.0 && p.fill_fraction <= 0.4) {
            return self.inv(
                "particles.fill_fraction",
                num(p.fill_fraction),
                "must be in (0, 0.4] (solid volume fraction of the insertion region)",
            );
        }
        let gv = self.scene.run.gravity;
        if norm(gv) == 0.0 {
            return self.inv(
                "run.gravity",
                format!("{gv:?}"),
                "the poured builder needs non-zero gravity to settle the grains",
            );
        }
        // the builder's gravity axis: the largest |g| component
        let ga = (0..3)
            .max_by(|&a, &b| gv[a].abs().total_cmp(&gv[b].abs()))
            .unwrap_or(2);
        if geom.periodic[ga] {
            return self.inv(
                "run.gravity",
                format!("{gv:?}"),
                &format!(
                    "the poured builder needs gravity along a non-periodic axis, but {} is periodic",
                    AXES[ga]
                ),
            );
        }
        let down_z = ga == 2 && gv[2] < 0.0;
        if !surfaces.is_empty() && !down_z {
            return self.inv(
                "run.gravity",
                format!("{gv:?}"),
                "the poured builder with curved walls (around the z axis) needs gravity along -z",
            );
        }
        // a cone with a closed bottom face is a floor too
        let cone_floor = surfaces
            .iter()
            .any(|s| matches!(s.shape, Shape::Cone(c) if !c.open.lo));
        if !cone_floor && !walls.iter().any(|w| w.axis == ga && w.is_floor(gv)) {
            return self.inv(
                "walls",
                format!("{} wall(s), none a floor", walls.len()),
                &format!(
                    "the poured builder needs a floor: a wall with normal \"{}{}\" (against gravity)",
                    if gv[ga] < 0.0 { '+' } else { '-' },
                    AXES[ga]
                ),
            );
        }
        let solid: f64 = p
            .species
            .iter()
            .map(|s| s.count as f64 * sphere_volume(s.radius))
            .sum();
        let (lo, hi) = between_walls(geom, walls);
        let space = container_volume(lo, hi, surfaces);
        if !(solid <= DENSEST_PACKING * space) {
            return self.inv(
                "particles.species",
                format!("{} grains, solid volume {:.4e} m^3", total, solid),
                &format!(
                    "the grains do not fit: the space between the walls{} is {space:.4e} m^3 and at most {DENSEST_PACKING} of it can be solid (densest sphere packing)",
                    if surfaces.is_empty() {
                        ""
                    } else {
                        " and inside the curved walls"
                    }
                ),
            );
        }
        // ... also where the moving walls come closest
        let fraction = super::sweep::closest_fraction(geom, walls, surfaces);
        if !(solid <= DENSEST_PACKING * space * fraction) {
            return self.inv(
                "particles.species",
                format!("{} grains, solid volume {:.4e} m^3", total, solid),
                &format!(
                    "the grains do not fit where the moving walls come closest: {:.4} of the space between the walls at rest ({space:.4e} m^3) is left then, {:.4e} m^3, and at most {DENSEST_PACKING} of it can be solid (densest sphere packing); lower the amplitude or the grain count",
                    fraction,
                    space * fraction
                ),
            );
        }
        let seed = p.pour_seed.unwrap_or(self.scene.run.seed);
        self.seed("particles.pour_seed", seed)?;
        Ok(Particles::Poured(Pour {
            species: p.species.clone(),
            seed,
            fill_fraction: p.fill_fraction,
            settle,
            gravity_axis: ga,
        }))
    }

    /// The `hexagonal` builder (see [`HexagonalSpec`]): sizes, vacancies, velocities, settling,
    /// and a box, gravity and walls the lattice fits.
    fn hexagonal(
        &self,
        h: &HexagonalSpec,
        geom: &BoxGeom,
        walls: &[ValidWall],
        density: f64,
        dt: f64,
    ) -> Result<Particles, SceneError> {
        let (radius, rows, columns) = (h.radius, h.rows, h.columns);
        if !(radius > 0.0 && radius.is_finite()) {
            return self.inv("particles.radius", num(radius), "must be finite and > 0 m");
        }
        if !(1..=MAX_LATTICE_SIDE).contains(&rows) {
            return self.inv(
                "particles.rows",
                rows,
                &format!("must be in [1, {MAX_LATTICE_SIDE}]"),
            );
        }
        if !(2..=MAX_LATTICE_SIDE).contains(&columns) {
            return self.inv(
                "particles.columns",
                columns,
                &format!(
                    "must be in [2, {MAX_LATTICE_SIDE}] (the x period holds at least two diameters)"
                ),
            );
        }
        if rows * columns > MAX_GRAINS {
            return self.inv(
                "particles.rows",
                rows,
                &format!(
                    "rows x columns = {} sites; at most {MAX_GRAINS} grains are supported",
                    rows * columns
                ),
            );
        }
        // before the lattice's state is made
        self.memory(
            "particles.rows",
            format!("{rows} (x {columns} columns)"),
            rows * columns,
            geom,
            radius,
        )?;
        let layout = match &h.layout {
            None => None,
            Some(name) => match Layout::from_name(name) {
                Some(l) => Some(l),
                None => {
                    let names: Vec<String> = Layout::ALL
                        .iter()
                        .map(|l| format!("\"{}\"", l.key()))
                        .collect();
                    return self.inv(
                        "particles.layout",
                        format!("{name:?}"),
                        &format!("must be one of {}", names.join(", ")),
                    );
                }
            },
        };
        let vacancies: Vec<Site> = match (layout, &h.vacancies) {
            (Some(l), Some(_)) => {
                return self.inv(
                    "particles.vacancies",
                    format!("(given with layout = {:?})", l.key()),
                    "give at most one of `layout` (a named layout) or `vacancies` (explicit [row, col] sites)",
                );
            }
            (Some(l), None) if (rows, columns) != (MODULE_ROWS, MODULE_COLUMNS) => {
                return self.inv(
                    "particles.layout",
                    format!("{:?}", l.key()),
                    &format!(
                        "the named layouts are defined on the {MODULE_ROWS} x {MODULE_COLUMNS} module, but the lattice is {rows} x {columns}: set rows = {MODULE_ROWS}, columns = {MODULE_COLUMNS} or give explicit `vacancies`"
                    ),
                );
            }
            (Some(l), None) => l.vacancies(),
            (None, Some(v)) => {
                for (k, &[row, col]) in v.iter().enumerate() {
                    if row >= rows || col >= columns {
                        return self.inv(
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
                        return self.inv(
                            &format!("particles.vacancies[{k}]"),
                            format!("[{row}, {col}]"),
                            "is listed twice",
                        );
                    }
                }
                if v.len() >= rows * columns {
                    return self.inv(
                        "particles.vacancies",
                        format!("{} sites", v.len()),
                        "leaves no grain: at least one site must stay occupied",
                    );
                }
                v.iter().map(|&[row, col]| Site { row, col }).collect()
            }
            (None, None) => Vec::new(),
        };
        if !(h.velocity_std >= 0.0 && h.velocity_std.is_finite()) {
            return self.inv(
                "particles.velocity_std",
                num(h.velocity_std),
                "must be finite and >= 0 m/s",
            );
        }
        let settle = self.settle(h.settle_time, dt)?;
        if h.x_walls {
            if geom.periodic[0] {
                return self.inv(
                    "domain.periodic[0]",
                    "true",
                    "particles.x_walls = true puts hard walls in x: must be false",
                );
            }
            if h.mirror_x {
                return self.inv(
                    "particles.mirror_x",
                    "true",
                    "not with particles.x_walls = true (the mirror of the walled box maps no site onto a site): must be false",
                );
            }
            for (normal, axis, sign) in [("+x", 0, 1.0), ("-x", 0, -1.0)] {
                if !walls.iter().any(|w| (w.axis, w.sign) == (axis, sign)) {
                    return self.inv(
                        "walls",
                        format!("no wall with normal \"{normal}\""),
                        "particles.x_walls = true needs a wall with normal \"+x\" and one with \"-x\"",
                    );
                }
            }
        } else if !geom.periodic[0] {
            return self.inv(
                "domain.periodic[0]",
                "false",
                "the hexagonal builder tiles x periodically: must be true (or set particles.x_walls = true)",
            );
        }
        if geom.periodic[2] {
            return self.inv(
                "domain.periodic[2]",
                "true",
                "the hexagonal builder stacks rows on a floor along z: must be false",
            );
        }
        let period = 2.0 * radius * columns as f64;
        // the cell starts at domain.lo[0] (periodic) or one radius right of the left wall
        let (lo, hi) = between_walls(geom, walls);
        let (x0, x1, extent, what) = if h.x_walls {
            (
                lo[0],
                hi[0],
                period + radius,
                "2 x radius x columns + radius (the walled packing's extent)",
            )
        } else {
            (
                geom.lo[0],
                geom.hi[0],
                period,
                "the lattice period 2 x radius x columns",
            )
        };
        let lx = x1 - x0;
        if !((lx - extent).abs() <= MULTIPLE_TOL * extent) {
            return self.inv(
                if h.x_walls { "walls" } else { "domain.hi[0]" },
                num(x1),
                &format!(
                    "the x length {} m must equal {what} = {} m ({} = {} m)",
                    num(lx),
                    num(extent),
                    if h.x_walls {
                        "the left x wall"
                    } else {
                        "domain.lo[0]"
                    },
                    num(x0)
                ),
            );
        }
        let g = self.scene.run.gravity;
        if !(g[0] == 0.0 && g[1] == 0.0 && g[2] < 0.0) {
            return self.inv(
                "run.gravity",
                format!("{g:?}"),
                "the hexagonal builder stacks rows on the floor: gravity must point along -z (g_x = g_y = 0, g_z < 0)",
            );
        }
        if !walls.iter().any(|w| (w.axis, w.sign) == (2, 1.0)) {
            return self.inv(
                "walls",
                format!("{} wall(s), none a floor", walls.len()),
                "the hexagonal builder needs a floor: a wall with normal \"+z\"",
            );
        }
        let seed = h.velocity_seed.unwrap_or(self.scene.run.seed);
        self.seed("particles.velocity_seed", seed)?;
        // the floor is the highest +z wall, the plane is the middle of the space between the
        // y walls
        let lattice = Lattice::hexagonal(radius, rows, columns).placed(
            if h.x_walls { x0 + radius } else { x0 },
            0.5 * (lo[1] + hi[1]),
            lo[2],
        );
        let spec = LatticeSpec::new(
            lattice,
            vacancies,
            h.reflect_z,
            h.mirror_x,
            h.velocity_std,
            seed,
        );
        let top = spec.lattice.floor + spec.lattice.height();
        let ceiling = walls
            .iter()
            .filter(|w| (w.axis, w.sign) == (2, -1.0))
            .map(|w| w.position)
            .fold(geom.hi[2], f64::min);
        if !(top <= ceiling) {
            return self.inv(
                "particles.rows",
                rows,
                &format!(
                    "the lattice reaches z = {top:.4e} m (floor {} m + 2R + (rows - 1) sqrt(3) R) but the ceiling is at {} m",
                    num(spec.lattice.floor),
                    num(ceiling)
                ),
            );
        }
        // the lattice rides on the floor: it must fit where the floor and the ceiling (or the
        // domain's top) come closest
        if let Some((_, moving)) = super::sweep::tightest(geom, walls, &[], 2) {
            let height = top - spec.lattice.floor;
            if !(height <= moving) {
                return self.inv(
                    "particles.rows",
                    rows,
                    &format!(
                        "the lattice is {height:.4e} m tall (2R + (rows - 1) sqrt(3) R) but the moving walls leave {} m between the floor and the ceiling at their closest approach: lower the amplitude or gamma, or the rows",
                        num(moving)
                    ),
                );
            }
        }
        let state = spec.state(density);
        Ok(Particles::Lattice(LatticeStart {
            spec,
            state,
            settle,
        }))
    }

    /// `[output]`: known observables, listed once, and intervals that are multiples of dt.
    fn output(&self, dt: f64) -> Result<Output, SceneError> {
        let o = &self.scene.output;
        for (k, name) in o.observables.iter().enumerate() {
            if Column::from_name(name).is_none() {
                return self.inv(
                    &format!("output.observables[{k}]"),
                    format!("{name:?}"),
                    &format!("must be one of {}", Column::names()),
                );
            }
            if o.observables[..k].contains(name) {
                return self.inv(
                    &format!("output.observables[{k}]"),
                    format!("{name:?}"),
                    "is listed twice",
                );
            }
        }
        if !o.observables.is_empty() && o.sample_interval.is_none() {
            return self.inv(
                "output.sample_interval",
                "(missing)",
                "required when output.observables is not empty (s, a multiple of run.dt)",
            );
        }
        let every = |nm: &str, v: Option<f64>| -> Result<Option<u64>, SceneError> {
            let Some(v) = v else { return Ok(None) };
            let field = format!("output.{nm}");
            let n = (v / dt).round();
            if v > 0.0 && v.is_finite() && !(n <= MAX_STEPS as f64) {
                return self.inv(
                    &field,
                    num(v),
                    &format!(
                        "is {n:e} steps of run.dt = {} s; at most {MAX_STEPS} ({:e}) steps are supported",
                        num(dt),
                        MAX_STEPS as f64
                    ),
                );
            }
            let Some(n) = steps_in(v, dt) else {
                return self.inv(
                    &field,
                    num(v),
                    &format!(
                        "must be a positive multiple of run.dt = {} s (within a relative {MULTIPLE_TOL:e})",
                        num(dt)
                    ),
                );
            };
            Ok(Some(n))
        };
        Ok(Output {
            observables: o.observables.clone(),
            sample_every: every("sample_interval", o.sample_interval)?,
            dump_every: every("dump_interval", o.dump_interval)?,
            checkpoint_every: every("checkpoint_interval", o.checkpoint_interval)?,
        })
    }
}

impl Scene {
    /// Field-by-field validation of everything that can be checked without building the
    /// particles (and, for an explicit `list` and a lattice, the start checks of
    /// [`super::start`]: overlaps, grains outside the box or behind a wall, speeds). `file`
    /// names the scene in messages. Returns the scene resolved ([`ValidScene`]), which the build
    /// layer consumes.
    pub fn validate(&self, file: &str) -> Result<ValidScene, SceneError> {
        let check = Check { scene: self, file };
        let (dt, steps) = check.run()?;
        let density = check.grains()?;
        let grain_grain = check.contacts()?;
        let geom = check.domain()?;
        let walls = check.walls(&geom, dt)?;
        let surfaces = check.surfaces(&geom, dt, self.max_radius())?;
        let particles = check.particles(&geom, &walls, &surfaces, density, dt)?;
        if self.run.mirror_x && !geom.periodic[0] {
            return Err(SceneError::invalid(
                file,
                "run.mirror_x",
                "true",
                "needs a periodic x axis (domain.periodic[0] = true): the mirror image is taken \
                 about the periodic cell",
            ));
        }
        if let Some(rmax) = self.max_radius() {
            super::start::grain_size(file, &geom, &walls, &surfaces, rmax)?;
        }
        let output = check.output(dt)?;
        let toml = self.to_toml().map_err(|e| match e {
            SceneError::Invalid {
                field,
                value,
                allowed,
                ..
            } => SceneError::Invalid {
                file: file.to_string(),
                field,
                value,
                allowed,
            },
            e => e,
        })?;
        let valid = ValidScene {
            scene: self.clone(),
            file: file.to_string(),
            toml,
            dt,
            steps,
            seed: self.run.seed,
            gravity: self.run.gravity,
            skin: self.run.skin,
            max_overlap_fraction: self.run.max_overlap_fraction,
            mirror_x: self.run.mirror_x,
            density,
            geom,
            grain_grain,
            walls,
            surfaces,
            particles,
            output,
        };
        match valid.particles() {
            Particles::List(st) => {
                super::start::check_start(&valid, st)?;
                super::start::check_speeds(&valid, st)?;
            }
            Particles::Lattice(l) => {
                // the lattice before settling: exact contacts, no overlap, inside the box
                super::start::check_start(&valid, &l.state)?;
                super::start::check_speeds(&valid, &l.state)?;
            }
            _ => {}
        }
        Ok(valid)
    }
}
