//! Scene to LIGGGHTS-PUBLIC 3.8 input deck, data file and plate meshes (Debian's `liggghts`),
//! for a statistical comparison with a second DEM code.
//!
//! The deck uses the stiffness-based Hertz model with tangential history, so the paper's
//! coefficients carry over unchanged: `pair_style gran model hertz/stiffness tangential history`
//! and `fix wall/gran model hertz/stiffness tangential history`, with `kn`, `kt`, `gamman`,
//! `gammat` and `coefficientFriction` given per atom-type pair (`fix property/global ...
//! peratomtypepair`). LIGGGHTS's `hertz/stiffness` (source `normal_model_hertz_stiffness.h`)
//! computes, with `a = sqrt(R_eff delta)`,
//! `Fn = a kn delta - a m_eff gamman v_n` and `Ft = -a kt s - a m_eff gammat v_t` (before the
//! Coulomb limit), the same as LAMMPS `gran/hertz/history` with `kn, kt` in Pa and
//! `gamman, gammat` in 1/(s m) (damping multiplied by the effective mass: `absolute_damping`
//! off, the default). Walls have `R_eff = R_i`, `m_eff = m_i` in both codes.
//!
//! Material types: type 1 is every grain; each contact law used by a wall gets its own type
//! (2, 3, ... in the order of first use). The matrices hold the grain-grain law at (1,1), a
//! wall's law at (1,t) and (t,1), and the grain-grain law again at the wall-wall entries, which
//! no contact uses.
//!
//! Walls: a static wall is a primitive plane (`primitive type t zplane pos`); a vibrating wall
//! is a two-triangle mesh spanning the box (`fix mesh/surface`, an ASCII STL written next to the
//! deck) moved by `fix move/mesh ... viblin`. Our motion `p0 + A [cos(phi) - cos(w t + phi)]`
//! has the velocity `A w sin(w t + phi)`; viblin's velocity is `-a w sin(w t + phase)`, so the
//! deck passes `amplitude = -A`, `phase = phi`, `period = 1 / f` (any phase is expressible,
//! unlike LAMMPS `wiggle`). Along non-periodic axes the box is widened so that the moving
//! meshes stay inside it; no grain reaches the widened margins (the walls confine them).
//!
//! LIGGGHTS is not LAMMPS (DESIGN.md section 4): its Coulomb cap acts on the elastic part of the
//! tangential force only and it drops the tangential damping while sliding, its torque lever is
//! `R - delta/2`, and its meshes move incrementally (`x += v(t) dt`) rather than to the exact
//! position. The same coefficients therefore give a different model in the details, and a
//! comparison with LIGGGHTS is statistical and reported, not bounded.
//!
//! Anything the deck cannot express is refused with a message naming the field: a wall on a
//! periodic axis, an unknown wall normal or contact law, a vibrating wall whose mesh would
//! have no extent.

use super::ids::sanitize;
use crate::build::default_skin;
use crate::model::neighbor::clamp_skin;
use crate::model::state::State;
use crate::scene::{ValidScene, AXES};
use crate::util::error::SceneError;
use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;

/// Name of the Debian LIGGGHTS binary.
pub const BINARY: &str = "liggghts";
/// File names the deck refers to.
pub const INPUT_FILE: &str = "in.liggghts";
pub const DATA_FILE: &str = "data.liggghts";
pub const DUMP_FILE: &str = "dump.liggghts";
pub const COM_FILE: &str = "com.txt";

/// Options of the generated deck.
#[derive(Debug, Clone)]
pub struct LiggghtsOptions {
    /// Steps to run.
    pub steps: u64,
    /// Dump and centre-of-mass interval in steps (0: neither).
    pub every: u64,
}

/// A deck: the input script, the data file and one STL mesh per vibrating wall
/// (`(file name, text)`).
#[derive(Debug, Clone)]
pub struct LiggghtsDeck {
    pub input: String,
    pub data: String,
    pub meshes: Vec<(String, String)>,
}

/// Shortest text that reads back to the same f64 (Rust's `{:e}` is round-trip exact).
fn num(x: f64) -> String {
    format!("{x:e}")
}

/// Whether the LIGGGHTS binary can be started (`liggghts -h` prints its banner; it exits with
/// status 1 after the help text, so the banner is what is checked).
pub fn liggghts_available() -> bool {
    // Run in the temporary directory: LIGGGHTS writes `log.liggghts` into its working
    // directory even for `-h`.
    Command::new(BINARY)
        .arg("-h")
        .current_dir(std::env::temp_dir())
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).contains("LIGGGHTS"))
        .unwrap_or(false)
}

/// ASCII STL of the rectangle `{x_axis = position} x [lo, hi]` over the two other axes, as
/// two triangles with the normal `sign` along `axis`.
fn plate_stl(
    name: &str,
    axis: usize,
    sign: f64,
    position: f64,
    lo: [f64; 3],
    hi: [f64; 3],
) -> String {
    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
    let corner = |a: f64, b: f64| {
        let mut p = [0.0; 3];
        p[axis] = position;
        p[u] = a;
        p[v] = b;
        p
    };
    let c = [
        corner(lo[u], lo[v]),
        corner(hi[u], lo[v]),
        corner(hi[u], hi[v]),
        corner(lo[u], hi[v]),
    ];
    let mut n = [0.0; 3];
    n[axis] = sign;
    let mut s = format!("solid {name}\n");
    // (u, v, axis) is right-handed, so the corners run counter-clockwise seen from +axis;
    // reverse them for a wall facing -axis
    let tris: [[usize; 3]; 2] = if sign > 0.0 {
        [[0, 1, 2], [0, 2, 3]]
    } else {
        [[0, 2, 1], [0, 3, 2]]
    };
    for t in tris {
        let _ = writeln!(
            s,
            "  facet normal {} {} {}\n    outer loop",
            num(n[0]),
            num(n[1]),
            num(n[2])
        );
        for k in t {
            let _ = writeln!(
                s,
                "      vertex {} {} {}",
                num(c[k][0]),
                num(c[k][1]),
                num(c[k][2])
            );
        }
        s.push_str("    endloop\n  endfacet\n");
    }
    let _ = writeln!(s, "endsolid {name}");
    s
}

/// Build a scene file exactly as `drift lammps` does (validation, time-step check, building or
/// settling with one thread) and write its LIGGGHTS deck for the scene's duration (or
/// `steps`), with a dump and centre-of-mass series every `every` steps (0: none).
pub fn scene_deck(
    path: &Path,
    file: &str,
    steps: Option<u64>,
    every: u64,
    force: bool,
) -> Result<(LiggghtsDeck, usize), crate::util::error::RunError> {
    let (s, sim) = crate::build::build_file(path, file, force)?;
    let d = deck(
        &s,
        &sim.state,
        file,
        &LiggghtsOptions {
            steps: steps.unwrap_or(s.steps()),
            every,
        },
    )?;
    Ok((d, sim.state.len()))
}

/// Write `d` into `dir` (created): the input, the data file and the meshes.
pub fn write_deck(d: &LiggghtsDeck, dir: &Path) -> Result<(), crate::util::error::RunError> {
    std::fs::create_dir_all(dir).map_err(|e| crate::util::error::RunError::io(dir, e))?;
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        crate::util::fs::write_atomic(&p, text.as_bytes())
            .map_err(|e| crate::util::error::RunError::io(&p, e))
    };
    write(INPUT_FILE, &d.input)?;
    write(DATA_FILE, &d.data)?;
    for (name, text) in &d.meshes {
        write(name, text)?;
    }
    Ok(())
}

/// Write the LIGGGHTS deck for `scene` starting from `state` (at step 0).
pub fn deck(
    scene: &ValidScene,
    state: &State,
    file: &str,
    opts: &LiggghtsOptions,
) -> Result<LiggghtsDeck, SceneError> {
    if let Some(s) = scene.surfaces().first() {
        return Err(SceneError::Unsupported {
            file: file.to_string(),
            message: format!(
                "surfaces[{}] (`{}`): the LIGGGHTS deck writes flat walls only; curved walls are exported to LAMMPS (`drift lammps`)",
                s.index, s.name
            ),
        });
    }
    let geom = scene.geom();
    let g = scene.gravity();
    let gnorm = crate::scene::norm(g);
    let rmax = state.radius.iter().cloned().fold(0.0, f64::max);
    let rmin = state.radius.iter().cloned().fold(f64::INFINITY, f64::min);

    // material types: 1 = grains, then one per wall contact law in order of first use
    // (validation: every wall is normal to a non-periodic axis and names a known law)
    let mut laws: Vec<String> = Vec::new();
    let mut law_coeffs = Vec::new();
    let mut wall_type = Vec::new();
    let mut lo = geom.lo;
    let mut hi = geom.hi;
    for w in scene.walls() {
        let axis = w.axis;
        let t = match laws.iter().position(|l| *l == w.contact) {
            Some(i) => i + 2,
            None => {
                laws.push(w.contact.clone());
                law_coeffs.push(w.coeffs);
                laws.len() + 1
            }
        };
        wall_type.push(t);
        if let Some(v) = &w.vibration {
            // the mesh sweeps p0 + A cos(phi) -/+ A; keep it inside the box with a margin
            let a = w.motion.amplitude;
            let centre = w.position + a * v.phase.cos();
            let margin = rmax;
            lo[axis] = lo[axis].min(centre - a - margin);
            hi[axis] = hi[axis].max(centre + a + margin);
        }
    }
    let ntypes = laws.len() + 1;
    let gg = scene.grain_grain();
    let law_of = |i: usize, j: usize| {
        // types are 1-based; (1, t) and (t, 1) hold the wall law of type t
        let t = if i == 1 {
            j
        } else if j == 1 {
            i
        } else {
            1
        };
        if t == 1 {
            gg
        } else {
            law_coeffs[t - 2]
        }
    };
    let matrix = |name: &str, f: &dyn Fn(&crate::model::contact::Coeffs) -> f64| {
        let mut s = format!("fix m_{name} all property/global {name} peratomtypepair {ntypes}");
        for i in 1..=ntypes {
            for j in 1..=ntypes {
                let _ = write!(s, " {}", num(f(&law_of(i, j))));
            }
        }
        s.push('\n');
        s
    };

    let mut input = String::new();
    let _ = writeln!(
        input,
        "# LIGGGHTS-PUBLIC 3.8 deck generated by granular-drift {} from {} (scene hash {})",
        env!("CARGO_PKG_VERSION"),
        file,
        scene.hash()
    );
    let _ = writeln!(
        input,
        "# run: liggghts -in {INPUT_FILE}   (or mpirun -np N liggghts -in {INPUT_FILE})"
    );
    input.push_str(
        "# model: hertz/stiffness + tangential history; LIGGGHTS caps only the elastic tangential force,\n\
         # drops tangential damping while sliding, uses the lever R - delta/2 and moves meshes incrementally:\n\
         # compare statistics with our engine, not trajectories\n",
    );
    let _ = writeln!(input, "# material types: 1 = grains{}", {
        let mut s = String::new();
        for (i, l) in laws.iter().enumerate() {
            let _ = write!(s, ", {} = walls with law `{l}`", i + 2);
        }
        s
    });
    input.push_str("units si\natom_style granular\natom_modify map array sort 0 0.0\n");
    let bnd: Vec<&str> = (0..3)
        .map(|a| if geom.periodic[a] { "p" } else { "f" })
        .collect();
    let _ = writeln!(input, "boundary {} {} {}", bnd[0], bnd[1], bnd[2]);
    input.push_str("newton off\ncommunicate single vel yes\n");
    let _ = writeln!(input, "read_data {DATA_FILE}");
    let skin = clamp_skin(scene.skin().unwrap_or(default_skin(rmin)), rmax, &geom);
    let _ = writeln!(input, "neighbor {} bin", num(skin));
    input.push_str("neigh_modify delay 0 every 1 check yes\n");
    input.push_str(&matrix("kn", &|c| c.kn));
    input.push_str(&matrix("kt", &|c| c.kt));
    input.push_str(&matrix("gamman", &|c| c.gamma_n));
    input.push_str(&matrix("gammat", &|c| c.gamma_t));
    input.push_str(&matrix("coefficientFriction", &|c| c.mu));
    input.push_str("pair_style gran model hertz/stiffness tangential history\npair_coeff * *\n");
    let _ = writeln!(input, "timestep {}", num(scene.dt()));
    if gnorm > 0.0 {
        let _ = writeln!(
            input,
            "fix grav all gravity {} vector {} {} {}",
            num(gnorm),
            num(g[0] / gnorm),
            num(g[1] / gnorm),
            num(g[2] / gnorm)
        );
    }
    let mut meshes = Vec::new();
    let mut moving = Vec::new();
    for (k, w) in scene.walls().iter().enumerate() {
        let (axis, sign) = (w.axis, w.sign);
        let name = sanitize(&w.name);
        let t = wall_type[k];
        match &w.vibration {
            None => {
                let _ = writeln!(
                    input,
                    "fix wall_{name} all wall/gran model hertz/stiffness tangential history primitive type {t} {}plane {}",
                    AXES[axis],
                    num(w.position)
                );
            }
            Some(vib) => {
                // (validation: the box has an extent along every axis, so the mesh is not empty)
                let stl = format!("mesh_{name}.stl");
                meshes.push((
                    stl.clone(),
                    plate_stl(&name, axis, sign, w.position, geom.lo, geom.hi),
                ));
                let _ = writeln!(
                    input,
                    "fix mesh_{name} all mesh/surface file {stl} type {t}"
                );
                let a = w.motion.amplitude;
                let mut ax = [0.0; 3];
                ax[axis] = 1.0;
                moving.push(format!(
                    "fix move_{name} all move/mesh mesh mesh_{name} viblin axis {} {} {} order 1 amplitude {} phase {} period {}",
                    num(ax[0]),
                    num(ax[1]),
                    num(ax[2]),
                    num(-a),
                    num(vib.phase),
                    num(1.0 / vib.frequency)
                ));
            }
        }
    }
    let mesh_names: Vec<String> = scene
        .walls()
        .iter()
        .filter(|w| w.vibration.is_some())
        .map(|w| format!("mesh_{}", sanitize(&w.name)))
        .collect();
    if !mesh_names.is_empty() {
        // LIGGGHTS allows one mesh wall fix, holding every mesh
        let _ = writeln!(
            input,
            "fix plates all wall/gran model hertz/stiffness tangential history mesh n_meshes {} meshes {}",
            mesh_names.len(),
            mesh_names.join(" ")
        );
    }
    for m in &moving {
        input.push_str(m);
        input.push('\n');
    }
    input.push_str("fix integ all nve/sphere\n");
    if opts.every > 0 {
        let k = opts.every;
        let _ = writeln!(
            input,
            "dump d all custom {k} {DUMP_FILE} id radius xu yu zu vx vy vz omegax omegay omegaz"
        );
        // full precision: one %.17g per float column (LIGGGHTS takes the whole line's format)
        input.push_str("dump_modify d sort id format \"%d");
        for _ in 0..10 {
            input.push_str(" %.17g");
        }
        input.push_str("\"\n");
        input.push_str("compute c_ke all ke\n");
        for ax in AXES {
            let _ = writeln!(input, "variable {ax}cm equal xcm(all,{ax})");
        }
        for ax in AXES {
            let _ = writeln!(input, "variable v{ax}cm equal vcm(all,{ax})");
        }
        let _ = writeln!(
            input,
            "fix com all ave/time {k} 1 {k} v_xcm v_ycm v_zcm v_vxcm v_vycm v_vzcm c_c_ke file {COM_FILE}"
        );
    }
    input.push_str("thermo_style custom step atoms ke\nthermo 1000\n");
    let _ = writeln!(input, "run {}", opts.steps);

    let mut data = String::new();
    let _ = writeln!(
        data,
        "LIGGGHTS data file generated by granular-drift from {file}\n"
    );
    let _ = writeln!(data, "{} atoms\n{ntypes} atom types\n", state.len());
    for a in 0..3 {
        let _ = writeln!(
            data,
            "{} {} {}lo {}hi",
            num(lo[a]),
            num(hi[a]),
            AXES[a],
            AXES[a]
        );
    }
    data.push_str("\nAtoms\n\n");
    crate::interop::lammps::write_atoms_and_velocities(&mut data, state, scene.density());
    let mut origins = Vec::new();
    for w in scene.walls() {
        let what = format!("walls[{}] (`{}`)", w.index, w.name);
        for prefix in ["wall", "mesh", "move"] {
            origins.push((format!("{prefix}_{}", sanitize(&w.name)), what.clone()));
        }
    }
    super::ids::check_unique(&input, &origins, file, "LIGGGHTS")?;
    Ok(LiggghtsDeck {
        input,
        data,
        meshes,
    })
}

/// Run LIGGGHTS on the deck in `dir` (written by [`write_deck`]); the log goes to
/// `dir/log.liggghts`, the screen output to `dir/screen.liggghts`. Errors carry the log's last lines.
pub fn run_liggghts(dir: &Path) -> Result<(), crate::util::error::RunError> {
    let out = Command::new(BINARY)
        .args([
            "-in",
            INPUT_FILE,
            "-log",
            "log.liggghts",
            "-echo",
            "none",
            "-screen",
            // not `none`: LIGGGHTS 3.8 crashes then (its mesh code writes to the screen
            // unconditionally)
            "screen.liggghts",
        ])
        .env("OMP_NUM_THREADS", "1")
        .current_dir(dir)
        .output()
        .map_err(|e| crate::util::error::RunError::Io {
            file: BINARY.into(),
            message: format!("cannot start LIGGGHTS: {e}"),
        })?;
    let log = std::fs::read_to_string(dir.join("log.liggghts")).unwrap_or_default();
    if !out.status.success() || log.contains("ERROR") {
        return Err(crate::util::error::RunError::Io {
            file: dir.join("log.liggghts").display().to_string(),
            message: format!(
                "LIGGGHTS failed ({}): {}",
                out.status,
                log.lines().rev().take(5).collect::<Vec<_>>().join(" | ")
            ),
        });
    }
    Ok(())
}

/// Run LIGGGHTS from `state` for `steps` in `work` and read, every `every` steps of its dump,
/// the centre-of-mass x velocity `sum m v_x / sum m` and the translational kinetic energy
/// `sum m v^2 / 2` (J), with `m = 4/3 pi R^3 rho` from the dumped radii and the scene's
/// density. The other columns of [`crate::interop::crosscheck::Samples`] stay empty: this comparison is
/// statistical and reported, not bounded (LIGGGHTS's Coulomb cap and levers differ from
/// LAMMPS's, DESIGN section 4).
pub fn samples(
    scene: &ValidScene,
    state: &State,
    file: &str,
    steps: u64,
    every: u64,
    work: &Path,
) -> Result<crate::interop::crosscheck::Samples, crate::util::error::RunError> {
    let every = every.max(1);
    let d = deck(scene, state, file, &LiggghtsOptions { steps, every })?;
    write_deck(&d, work)?;
    run_liggghts(work)?;
    let path = work.join(DUMP_FILE);
    let text =
        std::fs::read_to_string(&path).map_err(|e| crate::util::error::RunError::io(&path, e))?;
    let bad = |m: String| crate::util::error::RunError::Io {
        file: path.display().to_string(),
        message: m,
    };
    let frames = crate::interop::lammps::read_dump(&text).map_err(bad)?;
    let rho = scene.density();
    let mut out = crate::interop::crosscheck::Samples::default();
    for f in frames.iter().filter(|f| f.step > 0) {
        let (mut m_sum, mut px, mut ke) = (0.0, 0.0, 0.0);
        for (id, row) in &f.rows {
            // columns after id: radius xu yu zu vx vy vz omegax omegay omegaz
            if row.len() < 7 {
                return Err(bad(format!(
                    "step {}: grain {id} has {} columns, expected 10",
                    f.step,
                    row.len()
                )));
            }
            let m = 4.0 / 3.0 * std::f64::consts::PI * row[0].powi(3) * rho;
            let v = [row[4], row[5], row[6]];
            m_sum += m;
            px += m * v[0];
            ke += 0.5 * m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        }
        out.step.push(f.step);
        out.vx_cm.push(px / m_sum);
        out.kinetic_energy.push(ke);
    }
    Ok(out)
}
