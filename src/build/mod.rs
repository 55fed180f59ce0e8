//! From a validated [`Scene`] to a ready [`Simulation`]: contact laws and walls resolved, the
//! initial state built (explicit list, CSV file, or poured and settled), and every start-up check
//! (overlaps, grains outside the box, time step against the stability estimate) done.
//!
//! Random streams: the pouring builder draws from `Pcg64::new(seed, POUR_STREAM)` where `seed`
//! is `particles.pour_seed` or else `run.seed`; the hexagonal builder draws its initial
//! velocities from `Pcg64::new(seed, model::lattice::VELOCITY_STREAM)` where `seed` is
//! `particles.velocity_seed` or else `run.seed`; the list and CSV builders draw nothing.

use crate::engine::{SimConfig, Simulation};
use crate::model::contact::{stability_dt, Coeffs};
use crate::model::neighbor::BoxGeom;
use crate::model::state::{sphere_mass, State};
use crate::model::walls::{Motion, Wall};
pub use crate::scene::start::{check_start, geometry, start_tolerance, START_OVERLAP_TOLERANCE};
use crate::scene::{parse_normal, rayleigh_time, MotionSpec, ParticlesSpec, Scene, AXES};
use crate::util::error::{RunError, SceneError};
use rand::Rng;
use std::path::Path;

/// PCG stream of the pouring builder ("pour").
pub const POUR_STREAM: u128 = 0x706f_7572;

/// Maximum random insertion attempts per grain before the pour gives up.
const MAX_INSERT_ATTEMPTS: usize = 100_000;

/// Options that come from the command line rather than the scene.
#[derive(Debug, Clone, Default)]
pub struct BuildOptions {
    /// Threads inside one simulation (1 when 0).
    pub threads: usize,
    /// Run even when dt exceeds the stability estimate.
    pub force: bool,
    /// Directory the scene's relative paths refer to.
    pub base_dir: Option<std::path::PathBuf>,
}

/// What `drift check` reports about a scene.
#[derive(Debug, Clone)]
pub struct SceneInfo {
    pub grains: Option<usize>,
    pub effects: Vec<String>,
    pub dt: f64,
    pub t_ray: Option<f64>,
    pub dt_stability: f64,
    pub steps: u64,
    pub expected_bytes: Option<usize>,
}

/// Resolve the grain-grain law.
pub fn grain_grain(scene: &Scene) -> Coeffs {
    scene.contacts["grain_grain"]
}

/// Build the walls. `settling` makes every wall static and drops the walls whose normal points
/// along gravity (the lids), as the pouring builder needs.
pub fn walls(scene: &Scene, settling: bool) -> Vec<Wall> {
    let g = scene.run.gravity;
    let gnorm = crate::scene::norm(g);
    let mut out = Vec::new();
    for w in &scene.walls {
        let (axis, sign) = parse_normal(&w.normal).expect("validated normal");
        if settling && sign * g[axis] > 0.0 {
            continue;
        }
        let motion = match w.motion {
            MotionSpec::Static => Motion::STATIC,
            _ if settling => Motion::STATIC,
            MotionSpec::Vibrating {
                frequency, phase, ..
            } => Motion::vibrating(w.motion.amplitude(gnorm), frequency, phase),
        };
        let p = scene.contacts[&w.contact];
        out.push(Wall {
            name: w.name.clone(),
            axis,
            sign,
            p0: w.position,
            motion,
            coeffs: p,
            frictional: p.frictional(),
            contact: w.contact.clone(),
            history: Vec::new(),
        });
    }
    out
}

/// The default skin: a fifth of the smallest diameter. A numerical choice only (it sets when the
/// neighbour list is rebuilt, not the physics); on cubic3d at Gamma = 10.5 it runs about 5%
/// faster than a tenth, and makes no measurable difference on quasi2d_random.
pub fn default_skin(rmin: f64) -> f64 {
    0.4 * rmin
}

/// Stability estimate of the scene's time step (see [`stability_dt`]) over every contact law in
/// use and every radius present, s.
pub fn stability_estimate(scene: &Scene, radii: &[f64]) -> f64 {
    let rho = scene.grains.density;
    let f = scene.run.max_overlap_fraction;
    let gg = grain_grain(scene);
    let mut uniq: Vec<f64> = radii.to_vec();
    uniq.sort_by(f64::total_cmp);
    uniq.dedup();
    let mut best = f64::INFINITY;
    for (a, &ra) in uniq.iter().enumerate() {
        for &rb in &uniq[a..] {
            let (ma, mb) = (sphere_mass(ra, rho), sphere_mass(rb, rho));
            let reff = ra * rb / (ra + rb);
            let meff = ma * mb / (ma + mb);
            best = best.min(stability_dt(&gg, reff, meff, f * ra.min(rb)));
        }
        for w in &scene.walls {
            // validation guarantees the key; an unknown one cannot constrain dt
            if let Some(&p) = scene.contacts.get(&w.contact) {
                let c = p;
                best = best.min(stability_dt(&c, ra, sphere_mass(ra, rho), f * ra));
            }
        }
    }
    best
}

/// Everything `drift check` prints, without building the particles.
pub fn scene_info(scene: &Scene) -> SceneInfo {
    let radii = scene.radii();
    let gg = scene.contacts["grain_grain"];
    let mut effects = vec![];
    if crate::scene::norm(scene.run.gravity) > 0.0 {
        effects.push(format!("gravity {:?} m/s^2", scene.run.gravity));
    }
    effects.push(format!(
        "grain-grain Hertz contact{}",
        if gg.frictional() {
            ", tangential history + Coulomb friction, torques and rotation"
        } else {
            ", frictionless (no tangential force, history or rotation)"
        }
    ));
    for w in &scene.walls {
        let c = scene.contacts[&w.contact];
        let motion = match w.motion {
            MotionSpec::Static => "static".to_string(),
            MotionSpec::Vibrating {
                amplitude,
                gamma,
                frequency,
                ..
            } => match (amplitude, gamma) {
                (Some(a), _) => format!("vibrating A = {a:.4e} m at {frequency} Hz"),
                (_, Some(g)) => format!("vibrating Gamma = {g} at {frequency} Hz"),
                _ => "vibrating".into(),
            },
        };
        effects.push(format!(
            "wall `{}` (normal {}, {}, {})",
            w.name,
            w.normal,
            if c.frictional() {
                "frictional"
            } else {
                "frictionless"
            },
            motion
        ));
    }
    for a in 0..3 {
        if scene.domain.periodic[a] {
            effects.push(format!(
                "periodic along {} (L = {:.4e} m)",
                AXES[a],
                scene.domain.hi[a] - scene.domain.lo[a]
            ));
        }
    }
    if !scene.output.observables.is_empty() {
        effects.push(format!(
            "observables: {}",
            scene.output.observables.join(", ")
        ));
    }
    let t_ray = match (scene.grains.young, scene.grains.poisson, scene.min_radius()) {
        (Some(y), Some(nu), Some(r)) => Some(rayleigh_time(r, scene.grains.density, y, nu)),
        _ => None,
    };
    let n = scene.grain_count();
    SceneInfo {
        grains: n,
        effects,
        dt: scene.run.dt,
        t_ray,
        dt_stability: stability_estimate(scene, &radii),
        steps: scene.total_steps(),
        // state ~180 B, pair list with history ~8 pairs x 56 B, wall history 24 B per wall
        expected_bytes: n.map(|n| n * (180 + 8 * 56 + 24 * scene.walls.len())),
    }
}

fn rel_path(base: &Option<std::path::PathBuf>, p: &Path) -> std::path::PathBuf {
    match base {
        Some(b) if p.is_relative() => b.join(p),
        _ => p.to_path_buf(),
    }
}

/// Columns a particle CSV file may have, with their units.
const CSV_COLUMNS: [(&str, &str); 10] = [
    ("x", "m"),
    ("y", "m"),
    ("z", "m"),
    ("radius", "m"),
    ("vx", "m/s"),
    ("vy", "m/s"),
    ("vz", "m/s"),
    ("wx", "rad/s"),
    ("wy", "rad/s"),
    ("wz", "rad/s"),
];

/// Read grains from a CSV file with header `x,y,z,radius[,vx,vy,vz,wx,wy,wz]` (any order;
/// blank lines and lines starting with `#` are skipped). Every error names the file, the line
/// and the column.
pub fn read_csv(path: &Path, density: f64) -> Result<State, SceneError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| SceneError::Io {
        file: file.clone(),
        message: e.to_string(),
    })?;
    let csv_err = |line: usize, message: String| SceneError::Csv {
        file: file.clone(),
        line,
        message,
    };
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let Some((hl, header)) = lines.next() else {
        return Err(csv_err(
            1,
            "empty file: expected a header `x,y,z,radius[,vx,vy,vz,wx,wy,wz]`".into(),
        ));
    };
    let hl = hl + 1;
    let cols: Vec<&str> = header.split(',').map(|s| s.trim()).collect();
    let allowed: Vec<&str> = CSV_COLUMNS.iter().map(|c| c.0).collect();
    for (k, c) in cols.iter().enumerate() {
        if !allowed.contains(c) {
            return Err(csv_err(
                hl,
                format!(
                    "unknown column `{c}` in header `{header}`; allowed columns: {}",
                    allowed.join(", ")
                ),
            ));
        }
        if cols[..k].contains(c) {
            return Err(csv_err(
                hl,
                format!("column `{c}` appears twice in header `{header}`"),
            ));
        }
    }
    // column index of each known field, in CSV_COLUMNS order
    let idx: Vec<Option<usize>> = allowed
        .iter()
        .map(|name| cols.iter().position(|c| c == name))
        .collect();
    for (k, name) in allowed[..4].iter().enumerate() {
        if idx[k].is_none() {
            return Err(csv_err(
                hl,
                format!("missing column `{name}` in header `{header}`; required: x, y, z, radius"),
            ));
        }
    }
    let mut st = State::default();
    for (ln, line) in lines {
        let ln = ln + 1;
        let vals: Vec<&str> = line.split(',').map(|s| s.trim()).collect();
        if vals.len() != cols.len() {
            return Err(csv_err(
                ln,
                format!(
                    "{} values for the {} columns of the header `{header}`",
                    vals.len(),
                    cols.len()
                ),
            ));
        }
        let mut v = [0.0; 10];
        for (k, (name, unit)) in CSV_COLUMNS.iter().enumerate() {
            let Some(c) = idx[k] else { continue };
            let s = vals[c];
            let x: f64 = s.parse().map_err(|_| {
                csv_err(
                    ln,
                    format!("column `{name}` = `{s}` is not a number (expected a finite number, {unit})"),
                )
            })?;
            if !x.is_finite() {
                return Err(csv_err(
                    ln,
                    format!("column `{name}` = {x:?}: must be finite ({unit})"),
                ));
            }
            v[k] = x;
        }
        if !(v[3] > 0.0) {
            return Err(csv_err(
                ln,
                format!("column `radius` = {:?}: must be > 0 m", v[3]),
            ));
        }
        st.push(
            v[3],
            density,
            [v[0], v[1], v[2]],
            [v[4], v[5], v[6]],
            [v[7], v[8], v[9]],
        );
    }
    if st.is_empty() {
        return Err(csv_err(hl + 1, "no grains after the header".into()));
    }
    Ok(st)
}

/// Random insertion without overlap in the box above the bottom wall, filling a region tall
/// enough for `fill_fraction`, then settling with static walls and no lid.
fn pour(scene: &Scene, file: &str, seed: u64, opts: &BuildOptions) -> Result<State, RunError> {
    let ParticlesSpec::Poured {
        species,
        settle_time,
        fill_fraction,
        ..
    } = &scene.particles
    else {
        unreachable!()
    };
    let g = scene.run.gravity;
    // the gravity axis: largest |g| component; it must not be periodic
    let ga = (0..3)
        .max_by(|&a, &b| g[a].abs().total_cmp(&g[b].abs()))
        .unwrap_or(2);
    let down = g[ga].signum();
    if scene.domain.periodic[ga] {
        return Err(SceneError::invalid(
            file,
            "run.gravity",
            format!("{g:?}"),
            "the poured builder needs gravity along a non-periodic axis",
        )
        .into());
    }
    let rho = scene.grains.density;
    let mut radii: Vec<f64> = species
        .iter()
        .flat_map(|s| std::iter::repeat_n(s.radius, s.count))
        .collect();
    let mut rng = rand_pcg::Pcg64::new(seed as u128, POUR_STREAM);
    // Fisher-Yates with our own stream, for a documented order
    for k in (1..radii.len()).rev() {
        let j = rng.gen_range(0..=k);
        radii.swap(k, j);
    }
    // lateral extent along each non-gravity axis: between the walls on that axis (or the
    // domain), and along gravity from the floor wall up
    let mut lo = scene.domain.lo;
    let mut hi = scene.domain.hi;
    for w in &scene.walls {
        let (a, sign) = parse_normal(&w.normal).expect("validated");
        if sign > 0.0 {
            lo[a] = lo[a].max(w.position);
        } else {
            hi[a] = hi[a].min(w.position);
        }
    }
    let vol: f64 = radii.iter().map(|&r| sphere_mass(r, 1.0)).sum();
    let mut area = 1.0;
    for a in 0..3 {
        if a != ga {
            area *= hi[a] - lo[a];
        }
    }
    let height = vol / (fill_fraction * area);
    let (zlo, zhi) = if down < 0.0 {
        (lo[ga], lo[ga] + height)
    } else {
        (hi[ga] - height, hi[ga])
    };
    let rmax = radii.iter().cloned().fold(0.0, f64::max);
    let mut st = State::default();
    for &r in &radii {
        let mut placed = false;
        for _ in 0..MAX_INSERT_ATTEMPTS {
            let mut p = [0.0; 3];
            let mut ok = true;
            for a in 0..3 {
                let (l, h) = if a == ga { (zlo, zhi) } else { (lo[a], hi[a]) };
                let (l, h) = if scene.domain.periodic[a] && a != ga {
                    (l, h)
                } else {
                    (l + r, h - r)
                };
                if h < l {
                    ok = false;
                    break;
                }
                p[a] = if h > l { rng.gen_range(l..h) } else { l };
            }
            if !ok {
                break;
            }
            let per = geometry(scene).periods();
            let clear = (0..st.len()).all(|k| {
                let mut d2 = 0.0;
                for a in 0..3 {
                    let mut d = p[a] - st.pos[k][a];
                    if per[a] > 0.0 {
                        d -= per[a] * (d / per[a]).round();
                    }
                    d2 += d * d;
                }
                let s = r + st.radius[k];
                d2 > s * s
            });
            if clear {
                st.push(r, rho, p, [0.0; 3], [0.0; 3]);
                placed = true;
                break;
            }
        }
        if !placed {
            return Err(SceneError::invalid(
                file,
                "particles.fill_fraction",
                fill_fraction,
                format!(
                    "could not insert grain {} of radius {r} m without overlap after {MAX_INSERT_ATTEMPTS} attempts: lower fill_fraction",
                    st.len() + 1
                ),
            )
            .into());
        }
    }
    // settle: static walls, lids removed, domain stretched to hold the insertion region
    let mut geom = geometry(scene);
    geom.lo[ga] = geom.lo[ga].min(zlo - rmax);
    geom.hi[ga] = geom.hi[ga].max(zhi + rmax);
    let rmin = radii.iter().cloned().fold(f64::INFINITY, f64::min);
    settle(scene, st, *settle_time, geom, rmin, opts)
}

/// Run `st` for `settle_time` s under the scene's gravity with every wall static and the lids
/// removed ([`walls`] with `settling`), in the box `geom`; then bring it back to step 0: positions
/// unwrapped and wrapped again (image counts zero), forces and torques dropped, contact history
/// discarded. Used by the poured and the hexagonal builders.
fn settle(
    scene: &Scene,
    st: State,
    settle_time: f64,
    geom: BoxGeom,
    rmin: f64,
    opts: &BuildOptions,
) -> Result<State, RunError> {
    let steps = (settle_time / scene.run.dt).round() as u64;
    let mut sim = Simulation::new(
        st,
        SimConfig {
            dt: scene.run.dt,
            geom,
            gravity: scene.run.gravity,
            grain_grain: grain_grain(scene),
            walls: walls(scene, true),
            skin: scene.run.skin.unwrap_or(default_skin(rmin)),
            max_overlap_fraction: scene.run.max_overlap_fraction,
            threads: opts.threads,
            force_friction_kernel: false,
        },
    )?;
    sim.run(steps)?;
    let mut st = sim.state;
    // back to step 0: unwrapped positions wrapped again, history and forces dropped
    let len = geom.len();
    for k in 0..st.len() {
        let u = st.unwrapped(
            k,
            [
                if geom.periodic[0] { len[0] } else { 0.0 },
                if geom.periodic[1] { len[1] } else { 0.0 },
                if geom.periodic[2] { len[2] } else { 0.0 },
            ],
        );
        st.pos[k] = u;
        st.image[k] = [0; 3];
        for a in 0..3 {
            if geom.periodic[a] {
                let l = len[a];
                let x = &mut st.pos[k][a];
                *x -= l * ((*x - geom.lo[a]) / l).floor();
                if *x >= geom.hi[a] {
                    *x -= l;
                }
                *x = x.max(geom.lo[a]);
            }
        }
        st.force[k] = [0.0; 3];
        st.torque[k] = [0.0; 3];
    }
    Ok(st)
}

/// The seed a scene's builder uses.
pub fn builder_seed(scene: &Scene) -> u64 {
    match &scene.particles {
        ParticlesSpec::Poured { pour_seed, .. } => pour_seed.unwrap_or(scene.run.seed),
        ParticlesSpec::Hexagonal { velocity_seed, .. } => velocity_seed.unwrap_or(scene.run.seed),
        _ => scene.run.seed,
    }
}

/// Build the initial state of a validated scene.
pub fn initial_state(scene: &Scene, file: &str, opts: &BuildOptions) -> Result<State, RunError> {
    let rho = scene.grains.density;
    let st = match &scene.particles {
        ParticlesSpec::List { grains } => {
            let mut st = State::default();
            for g in grains {
                st.push(g.radius, rho, g.pos, g.vel, g.omega);
            }
            st
        }
        ParticlesSpec::Csv { path } => {
            read_csv(&rel_path(&opts.base_dir, path), rho).map_err(|e| match e {
                SceneError::Io { file: f, message } => SceneError::invalid(
                    file,
                    "particles.path",
                    format!("{:?}", path.display().to_string()),
                    format!("cannot read the CSV file {f}: {message}"),
                ),
                e => e,
            })?
        }
        ParticlesSpec::Poured { .. } => pour(scene, file, builder_seed(scene), opts)?,
        ParticlesSpec::Hexagonal {
            radius,
            settle_time,
            ..
        } => {
            let Some(spec) = crate::scene::lattice::LatticeSpec::from_scene(scene) else {
                unreachable!("a hexagonal scene resolves to a lattice")
            };
            let st = spec.state(rho);
            if *settle_time > 0.0 {
                settle(scene, st, *settle_time, geometry(scene), *radius, opts)?
            } else {
                st
            }
        }
    };
    check_start(scene, &st, file)?;
    Ok(st)
}

/// Simulation configuration for a scene and state.
pub fn sim_config(scene: &Scene, st: &State, opts: &BuildOptions) -> SimConfig {
    let rmin = st.radius.iter().cloned().fold(f64::INFINITY, f64::min);
    SimConfig {
        dt: scene.run.dt,
        geom: geometry(scene),
        gravity: scene.run.gravity,
        grain_grain: grain_grain(scene),
        walls: walls(scene, false),
        skin: scene.run.skin.unwrap_or(default_skin(rmin)),
        max_overlap_fraction: scene.run.max_overlap_fraction,
        threads: opts.threads,
        force_friction_kernel: false,
    }
}

/// Validate, check the time step, build the initial state and the simulation.
pub fn build(scene: &Scene, file: &str, opts: &BuildOptions) -> Result<Simulation, RunError> {
    scene.validate(file)?;
    check_dt(scene, file, &scene.radii(), opts.force)?;
    let st = initial_state(scene, file, opts)?;
    check_dt(scene, file, &st.radius, opts.force)?;
    let cfg = sim_config(scene, &st, opts);
    Simulation::new(st, cfg)
}

/// Load and validate the scene file at `path` and build it on one thread, with its relative
/// paths taken from the file's directory: the set-up every deck writer and cross-check shares
/// (`file` names the scene in errors and decks).
pub fn build_file(path: &Path, file: &str, force: bool) -> Result<(Scene, Simulation), RunError> {
    let scene = crate::scene::load_scene(path)?;
    let opts = BuildOptions {
        threads: 1,
        force,
        base_dir: path.parent().map(|p| p.to_path_buf()),
    };
    let sim = build(&scene, file, &opts)?;
    Ok((scene, sim))
}

/// Refuse a time step above the stability estimate unless forced.
pub fn check_dt(scene: &Scene, file: &str, radii: &[f64], force: bool) -> Result<(), SceneError> {
    if radii.is_empty() {
        return Ok(());
    }
    let est = stability_estimate(scene, radii);
    if scene.run.dt > est && !force {
        return Err(SceneError::invalid(
            file,
            "run.dt",
            crate::scene::num(scene.run.dt),
            format!(
                "must be <= the stability estimate {est:.4e} s (Hertz contact linearised at the overlap limit {}; pass --force to run anyway)",
                scene.run.max_overlap_fraction
            ),
        ));
    }
    Ok(())
}
