//! Bit-level probe of the curved-wall geometry against LAMMPS (`lmp`, 29 Sep 2021, GRANULAR):
//! static grains (no integrator, so positions and velocities stay as given) against a vibrating
//! `fix wall/gran hertz/history ... zcylinder ... wiggle z` and a `fix wall/gran/region` on a
//! `region cone ... open 2 move NULL NULL v_dz`. Every step, the force LAMMPS puts on each grain
//! must equal, to the last bit, the force of `model::surfaces` (contacts, curvature, the
//! region's displacement and backward-difference velocity, the per-contact history
//! bookkeeping) fed to the engine's `hertz_history` kernel. This checks the LAMMPS semantics
//! `report/cylinder/ASSUMPTIONS.md` section 3 was read from (newer sources) on the installed
//! version, before any engine code relies on them.
//! The curved walls' LAMMPS commands come from the deck writer
//! (`interop::lammps::surface_commands`, and the whole deck from `interop::lammps::deck` for the
//! moving grains), so these tests also pin the writer's output to LAMMPS's bits.
//! Without `lmp` the test says so and passes, unless REQUIRE_LAMMPS=1.

// component loops over several 3-vectors at once read better indexed
#![allow(clippy::needless_range_loop)]

mod common;

use common::TempDir;
use granular_drift::interop::crosscheck::lammps_available;
use granular_drift::interop::lammps::{read_dump, surface_commands};
use granular_drift::model::contact::{hertz_history, Coeffs};
use granular_drift::model::state::sphere_mass;
use granular_drift::model::surfaces::{
    polyhertz, region_displacement, region_velocity, Cone, OpenFaces, RegionHistory, Shape,
    ZCylinder,
};
use granular_drift::model::walls::Motion;
use granular_drift::scene::{Scene, ValidSurface, VibratingSpec};
use std::fmt::Write as _;
use std::process::Command;

const R: f64 = 2.0e-3;
const RC: f64 = 0.0553;
const RHO: f64 = 8000.0;
const DT: f64 = 1.35e-5;
const F: f64 = 200.0;
const GAMMA: f64 = 19.5;
const STEPS: u64 = 300;
const WALL: Coeffs = common::GRAIN_PLATE;

fn num(x: f64) -> String {
    format!("{x:e}")
}

/// One probe grain: position, velocity, angular velocity, and which wall acts on it.
struct Probe {
    x: [f64; 3],
    v: [f64; 3],
    w: [f64; 3],
    cylinder: bool,
}

fn funnel() -> Cone {
    let hi = (RC - R) * (15.0f64.to_radians()).tan();
    Cone::new(
        [0.0, 0.0],
        R,
        RC,
        0.0,
        hi,
        OpenFaces {
            hi: true,
            ..OpenFaces::default()
        },
    )
    .expect("cone")
}

fn probes(cone: &Cone) -> Vec<Probe> {
    let at = |r: f64, z: f64, phi: f64| [r * phi.cos(), r * phi.sin(), z];
    let a = (cone.hi - cone.lo).atan2(cone.radius_hi - cone.radius_lo);
    let (nr, nz) = (-a.sin(), a.cos());
    let d = R - 2e-5;
    let (rs, zs) = (
        0.5 * (cone.radius_lo + cone.radius_hi),
        0.5 * (cone.lo + cone.hi),
    );
    vec![
        // against the cylinder, moving and spinning
        Probe {
            x: at(RC - R + 2e-5, 0.03, 0.7),
            v: [0.01, -0.02, 0.03],
            w: [1.0, 2.0, 3.0],
            cylinder: true,
        },
        // on the cone's side, sliding and spinning
        Probe {
            x: at(rs + d * nr, zs + d * nz, 0.3),
            v: [0.005, 0.0, -0.01],
            w: [0.0, 0.0, 5.0],
            cylinder: false,
        },
        // in the corner of the flat bottom: side (clamped to the bottom's rim) and bottom
        Probe {
            x: at(cone.radius_lo - 0.3 * R, cone.lo + 0.8 * R, 2.5),
            v: [0.0; 3],
            w: [0.0; 3],
            cylinder: false,
        },
        // above the open top at the seam: exterior contact with the side
        Probe {
            x: at(cone.radius_hi - R, cone.hi + 0.6 * R, -1.5),
            v: [0.0, 0.0, 0.002],
            w: [0.0; 3],
            cylinder: false,
        },
    ]
}

fn deck(cone: &Cone, ps: &[Probe], motion: &Motion) -> (String, String) {
    let mut data = String::from("curved-wall probe\n\n");
    let _ = writeln!(data, "{} atoms\n1 atom types\n", ps.len());
    data.push_str(
        "-6e-2 6e-2 xlo xhi\n-6e-2 6e-2 ylo yhi\n-1e-2 6e-2 zlo zhi\n\nAtoms # sphere\n\n",
    );
    for (k, p) in ps.iter().enumerate() {
        let _ = writeln!(
            data,
            "{} 1 {} {} {} {} {}",
            k + 1,
            num(2.0 * R),
            num(RHO),
            num(p.x[0]),
            num(p.x[1]),
            num(p.x[2])
        );
    }
    data.push_str("\nVelocities\n\n");
    for (k, p) in ps.iter().enumerate() {
        let _ = writeln!(
            data,
            "{} {} {} {} {} {} {}",
            k + 1,
            num(p.v[0]),
            num(p.v[1]),
            num(p.v[2]),
            num(p.w[0]),
            num(p.w[1]),
            num(p.w[2])
        );
    }
    let ids = |cyl: bool| -> String {
        ps.iter()
            .enumerate()
            .filter(|(_, p)| p.cylinder == cyl)
            .map(|(k, _)| (k + 1).to_string())
            .collect::<Vec<_>>()
            .join(" ")
    };
    let mut input = String::new();
    input.push_str("units si\natom_style sphere\ndimension 3\nboundary f f f\nnewton off\n");
    input.push_str("comm_modify vel yes\natom_modify map array sort 0 0.0\nread_data data.lmp\n");
    input.push_str("pair_style gran/hertz/history 153e6 190e6 3.1e4 9.3e3 0.5 1\npair_coeff * *\n");
    let _ = writeln!(input, "neighbor 8e-4 bin\ntimestep {}", num(DT));
    let _ = writeln!(
        input,
        "group cyl id {}\ngroup cone id {}",
        ids(true),
        ids(false)
    );
    // the curved walls' commands from the deck writer, each on its group of probes
    let surface = |index: usize, name: &str, shape: Shape| ValidSurface {
        index,
        name: name.to_string(),
        shape,
        contact: "plate".into(),
        coeffs: WALL,
        motion: *motion,
        vibration: Some(VibratingSpec {
            amplitude: Some(motion.amplitude),
            gamma: None,
            frequency: F,
            phase: 0.0,
        }),
    };
    let side = surface(0, "side", Shape::Cylinder(ZCylinder { radius: RC }));
    let base = surface(1, "base", Shape::Cone(*cone));
    input.push_str(&surface_commands(&side, "cyl", DT, "probe").expect("cylinder commands"));
    input.push_str(&surface_commands(&base, "cone", DT, "probe").expect("cone commands"));
    input.push_str("dump d all custom 1 dump.txt id fx fy fz\n");
    input.push_str("dump_modify d sort id format float %.17g\n");
    let _ = writeln!(input, "thermo 1000\nrun {STEPS}");
    (input, data)
}

/// Deliberately wrong variants of our side, to show that the comparison can fail: the cone's
/// analytic velocity instead of LAMMPS's backward difference, flat walls instead of LAMMPS's
/// curvature.
#[derive(Clone, Copy, PartialEq)]
enum Variant {
    Lammps,
    AnalyticConeVelocity,
    FlatCurvature,
}

/// Our forces on every probe at every step 0..=STEPS (step 0: the set-up evaluation, history
/// not updated).
fn ours(cone: &Cone, ps: &[Probe], motion: &Motion, variant: Variant) -> Vec<Vec<[f64; 3]>> {
    let rwall = |r: f64| {
        if variant == Variant::FlatCurvature {
            0.0
        } else {
            r
        }
    };
    let cyl = ZCylinder { radius: RC };
    let mut shear = vec![[0.0; 3]; ps.len()];
    let mut hist = vec![RegionHistory::default(); ps.len()];
    let mut out = Vec::new();
    for n in 0..=STEPS {
        let update = n > 0;
        let mut frame = Vec::new();
        for (k, p) in ps.iter().enumerate() {
            let m = sphere_mass(R, RHO);
            let wsum = [R * p.w[0], R * p.w[1], R * p.w[2]];
            let mut f = [0.0; 3];
            if p.cylinder {
                let vz = motion.at(0.0, n, DT).1;
                match cyl.contact(p.x, R) {
                    None => shear[k] = [0.0; 3],
                    Some(c) => {
                        let ov = R - c.r;
                        let vr = [p.v[0], p.v[1], p.v[2] - vz];
                        let o = hertz_history::<true, true>(
                            &WALL,
                            c.del,
                            c.rsq,
                            c.r,
                            ov,
                            polyhertz(ov, R, rwall(c.rwall)),
                            m,
                            vr,
                            wsum,
                            &mut shear[k],
                            DT,
                            update,
                        );
                        for a in 0..3 {
                            f[a] += o.f[a];
                        }
                    }
                }
            } else {
                let dz = region_displacement(motion.amplitude, motion.omega, n, DT);
                let vz = if variant == Variant::AnalyticConeVelocity {
                    motion.at(0.0, n, DT).1
                } else {
                    region_velocity(motion.amplitude, motion.omega, n, DT)
                };
                let cs = cone.surface_moved(p.x, dz, R);
                let iw: Vec<u8> = cs.as_slice().iter().map(|c| c.iwall).collect();
                let c2r = hist[k].update(&iw).expect("at most two contacts");
                for (ic, c) in cs.as_slice().iter().enumerate() {
                    let ov = R - c.r;
                    let vr = [p.v[0], p.v[1], p.v[2] - vz];
                    let o = hertz_history::<true, true>(
                        &WALL,
                        c.del,
                        c.rsq,
                        c.r,
                        ov,
                        polyhertz(ov, R, rwall(c.rwall)),
                        m,
                        vr,
                        wsum,
                        &mut hist[k].h[c2r[ic]],
                        DT,
                        update,
                    );
                    for a in 0..3 {
                        f[a] += o.f[a];
                    }
                }
            }
            frame.push(f);
        }
        out.push(frame);
    }
    out
}

#[test]
fn static_grains_on_the_vibrating_cylinder_and_cone_get_the_lammps_forces_bit_for_bit() {
    if !lammps_available() {
        if std::env::var("REQUIRE_LAMMPS").as_deref() == Ok("1") {
            panic!("REQUIRE_LAMMPS=1 but `lmp` cannot be started");
        }
        eprintln!("SKIPPED: `lmp` not found");
        return;
    }
    let cone = funnel();
    let ps = probes(&cone);
    let motion = Motion::vibrating(Motion::amplitude_for_gamma(GAMMA, F, 9.81), F, 0.0);
    // each probe touches what it is meant to touch at rest
    assert!(ZCylinder { radius: RC }.contact(ps[0].x, R).is_some());
    let kinds: Vec<usize> = ps[1..].iter().map(|p| cone.surface(p.x, R).len()).collect();
    assert_eq!(kinds, vec![1, 2, 1]);

    let dir = TempDir::new("xc-surfaces");
    let (input, data) = deck(&cone, &ps, &motion);
    std::fs::write(dir.path().join("in.probe"), &input).expect("write deck");
    std::fs::write(dir.path().join("data.lmp"), &data).expect("write data");
    let run = Command::new("lmp")
        .args(["-in", "in.probe", "-log", "none", "-screen", "none"])
        .current_dir(dir.path())
        .output()
        .expect("run lmp");
    assert!(run.status.success(), "lmp failed: {:?}", run);
    let text = std::fs::read_to_string(dir.path().join("dump.txt")).expect("dump");
    let frames = read_dump(&text).expect("parse dump");
    assert_eq!(frames.len() as u64, STEPS + 1);

    let want = ours(&cone, &ps, &motion, Variant::Lammps);
    // the wrong variants differ from LAMMPS (so the exact agreement below is not a tautology)
    for v in [Variant::AnalyticConeVelocity, Variant::FlatCurvature] {
        let wrong = ours(&cone, &ps, &motion, v);
        let differs = frames.iter().zip(&wrong).any(|(fr, mine)| {
            fr.rows
                .iter()
                .zip(mine)
                .any(|((_, vals), f)| (0..3).any(|a| vals[a].to_bits() != f[a].to_bits()))
        });
        assert!(differs, "a deliberately wrong variant matched LAMMPS");
    }
    let mut worst = 0.0f64;
    for (fr, mine) in frames.iter().zip(&want) {
        for ((id, vals), f) in fr.rows.iter().zip(mine) {
            for a in 0..3 {
                let d = (vals[a] - f[a]).abs() / f[a].abs().max(1e-300);
                worst = worst.max(d);
                assert_eq!(
                    vals[a].to_bits(),
                    f[a].to_bits(),
                    "step {} atom {id} axis {a}: LAMMPS {:e} ours {:e}",
                    fr.step,
                    vals[a],
                    f[a]
                );
            }
        }
    }
    eprintln!("largest relative difference: {worst:e}");
}

/// Moving grains in the engine against LAMMPS: a grain rolling down the vibrating cone's side,
/// one thrown at the vibrating cylinder above the seam, one on the cone's flat bottom, under
/// gravity, frictional laws; `fix nve/sphere` and the same fix order as the engine (walls, then
/// gravity). Positions must agree within the project's non-chaotic bound, 1e-10 m, at every
/// dumped step.
#[test]
fn moving_grains_in_the_vibrating_cell_follow_lammps() {
    use granular_drift::model::state::State;

    if !lammps_available() {
        if std::env::var("REQUIRE_LAMMPS").as_deref() == Ok("1") {
            panic!("REQUIRE_LAMMPS=1 but `lmp` cannot be started");
        }
        eprintln!("SKIPPED: `lmp` not found");
        return;
    }
    const RUN: u64 = 20_000;
    const EVERY: u64 = 100;
    const SKIN: f64 = 8e-4;
    let g = 9.81;
    let cone = funnel();
    let motion = Motion::vibrating(Motion::amplitude_for_gamma(GAMMA, F, g), F, 0.0);
    let a = (cone.hi - cone.lo).atan2(cone.radius_hi - cone.radius_lo);
    let (nr, nz) = (-a.sin(), a.cos());
    let at = |r: f64, z: f64, phi: f64| [r * phi.cos(), r * phi.sin(), z];
    let rs = cone.radius_lo + 0.6 * (cone.radius_hi - cone.radius_lo);
    let zs = cone.lo + 0.6 * (cone.hi - cone.lo);
    let d = R - 1e-6;
    let mut st = State::default();
    // resting on the side (it will roll down), a small azimuthal push
    let x = at(rs + d * nr, zs + d * nz, 0.4);
    st.push(
        R,
        RHO,
        x,
        [-0.01 * 0.4f64.sin(), 0.01 * 0.4f64.cos(), 0.0],
        [0.0; 3],
    );
    // thrown outward at the cylinder, above the seam
    let phi: f64 = 2.2;
    let x = at(RC - R - 5e-4, cone.hi + 4e-3, phi);
    st.push(
        R,
        RHO,
        x,
        [0.15 * phi.cos(), 0.15 * phi.sin(), 0.05],
        [0.0, 0.0, 3.0],
    );
    // on the flat bottom, near the axis
    st.push(R, RHO, [3e-4, -2e-4, R - 1e-6], [0.0; 3], [0.0; 3]);

    // the scene of these grains in the cell (the cone's exact ends written with all their
    // bits), its deck from the writer, and our engine built from the same scene
    let grains: Vec<String> = (0..st.len())
        .map(|k| {
            format!(
                "  {{ radius = {:?}, pos = {:?}, vel = {:?}, omega = {:?} }},",
                st.radius[k], st.pos[k], st.vel[k], st.omega[k]
            )
        })
        .collect();
    let law = |c: &Coeffs| {
        format!(
            "kn = {:?}\nkt = {:?}\ngamma_n = {:?}\ngamma_t = {:?}\nmu = {:?}",
            c.kn, c.kt, c.gamma_n, c.gamma_t, c.mu
        )
    };
    let vib = format!("{{ kind = \"vibrating\", gamma = {GAMMA:?}, frequency = {F:?} }}");
    let text = format!(
        r#"name = "cell-trajectories"
[run]
dt = {DT:?}
duration = {{ steps = {RUN} }}
seed = 1
gravity = [0.0, 0.0, {:?}]
skin = {SKIN:?}
[grains]
density = {RHO:?}
[contacts.grain_grain]
{}
[contacts.plate]
{}
[domain]
lo = [-0.06, -0.06, -0.01]
hi = [0.06, 0.06, 0.06]
periodic = [false, false, false]
[[surfaces]]
name = "side"
kind = "zcylinder"
radius = {RC:?}
contact = "plate"
motion = {vib}
[[surfaces]]
name = "base"
kind = "cone"
radius_lo = {:?}
radius_hi = {:?}
z_lo = {:?}
z_hi = {:?}
open = ["hi"]
contact = "plate"
motion = {vib}
[particles]
builder = "list"
grains = [
{}
]
"#,
        -g,
        law(&common::GRAIN_GRAIN),
        law(&WALL),
        cone.radius_lo,
        cone.radius_hi,
        cone.lo,
        cone.hi,
        grains.join("\n")
    );
    let valid = Scene::from_toml_str(&text, "cell.toml")
        .expect("scene parses")
        .validate("cell.toml")
        .expect("scene is valid");
    assert_eq!(valid.surfaces()[0].motion, motion);
    assert_eq!(valid.surfaces()[1].shape, Shape::Cone(cone));
    let deck = granular_drift::interop::lammps::deck(
        &valid,
        &st,
        "cell.toml",
        &granular_drift::interop::lammps::DeckOptions {
            steps: RUN,
            dump_every: EVERY,
            data_file: "data.lmp".into(),
            dump_file: "dump.txt".into(),
        },
    )
    .expect("deck");
    let dir = TempDir::new("xc-surfaces-run");
    std::fs::write(dir.path().join("in.run"), &deck.input).expect("write deck");
    std::fs::write(dir.path().join("data.lmp"), &deck.data).expect("write data");
    let out = Command::new("lmp")
        .args(["-in", "in.run", "-log", "none", "-screen", "none"])
        .current_dir(dir.path())
        .output()
        .expect("run lmp");
    assert!(out.status.success(), "lmp failed: {:?}", out);
    let text = std::fs::read_to_string(dir.path().join("dump.txt")).expect("dump");
    let frames = read_dump(&text).expect("parse dump");
    assert_eq!(frames.len() as u64, RUN / EVERY + 1);

    // our engine, built from the same scene
    let opts = granular_drift::build::BuildOptions {
        threads: 1,
        ..Default::default()
    };
    let x0 = st.pos.clone();
    let mut sim = granular_drift::build::build_valid(&valid, &opts).expect("simulation");
    let (mut dx, mut dv, mut exact) = (0.0f64, 0.0f64, true);
    let (mut travel, mut inward) = (0.0f64, f64::INFINITY);
    for fr in &frames {
        sim.run(fr.step - sim.step).expect("run");
        for (id, row) in &fr.rows {
            let k = (*id - 1) as usize;
            for a in 0..3 {
                // the writer's dump: radius, xu yu zu, vx vy vz, omega
                dx = dx.max((sim.state.pos[k][a] - row[1 + a]).abs());
                dv = dv.max((sim.state.vel[k][a] - row[4 + a]).abs());
                exact &= sim.state.pos[k][a].to_bits() == row[1 + a].to_bits();
            }
        }
        let p = sim.state.pos[0];
        travel = travel.max(((p[0] - x0[0][0]).powi(2) + (p[1] - x0[0][1]).powi(2)).sqrt());
        let (p, v) = (sim.state.pos[1], sim.state.vel[1]);
        inward = inward.min((p[0] * v[0] + p[1] * v[1]) / (p[0].hypot(p[1])));
    }
    eprintln!(
        "{RUN} steps: max |dx| = {dx:.3e} m, max |dv| = {dv:.3e} m/s, bit-identical: {exact}"
    );
    // the case is not trivial: the roller moved along the cone, the thrown grain came back
    // from the cylinder (its radial velocity turned inward)
    assert!(travel > 1e-3, "the roller stayed put: {travel:e} m");
    assert!(
        inward < 0.0,
        "the thrown grain never came back from the cylinder"
    );
    assert!(dx <= 1e-10, "positions differ by {dx:e} m");
    // with the deck writer's commands the agreement is exact
    assert!(exact, "positions are close but not bit-identical");
}
