//! The cylindrical cell (issue 15) above the engine: the `[[surfaces]]` scene tables, the
//! poured builder inside the container, the stability estimate with the curved `R_eff`, the deck
//! writer's curved-wall commands, the `Omega_c` observable and `claim_cylinder`'s decision
//! rules on synthetic data, and a tiny end-to-end claim run.

mod common;

use granular_drift::build::{build_valid, stability_estimate, stiffest_curvature, BuildOptions};
use granular_drift::interop::lammps::{deck, surface_commands, DeckOptions};
use granular_drift::model::surfaces::{effective_radius, Shape};
use granular_drift::observe::swirl::collective_rotation;
use granular_drift::scene::{MotionSpec, Scene};
use granular_drift::study::claims::cylinder;
use granular_drift::study::claims::harness::SweepConfig;
use granular_drift::verdict::Verdict;
use std::path::Path;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn cylinder_scene() -> Scene {
    Scene::from_file(&Path::new(ROOT).join("experiments/scenes/cylinder3d.toml")).expect("scene")
}

/// The cylinder scene with `count` grains and `settle` s of settling.
fn small(count: usize, settle: f64) -> Scene {
    let text = std::fs::read_to_string(Path::new(ROOT).join("experiments/scenes/cylinder3d.toml"))
        .expect("scene text");
    let text = text
        .replace("count = 2600", &format!("count = {count}"))
        .replace("settle_time = 0.5", &format!("settle_time = {settle}"));
    Scene::from_toml_str(&text, "small.toml").expect("small scene")
}

#[test]
fn the_cylinder_scene_validates_with_its_assumed_geometry() {
    let v = cylinder_scene().validate("cylinder3d.toml").expect("valid");
    assert_eq!(v.grain_count(), Some(2600));
    let s = v.surfaces();
    assert_eq!(s.len(), 2);
    let Shape::Cylinder(c) = s[0].shape else {
        panic!("surfaces[0] is the cylinder")
    };
    let Shape::Cone(k) = s[1].shape else {
        panic!("surfaces[1] is the cone")
    };
    assert_eq!(c.radius, 0.0553);
    assert_eq!(k.radius_hi, c.radius);
    assert!(k.open.hi && !k.open.lo && !k.open.side);
    // 15 degrees from the horizontal, to the scene's 6 digits
    let slope = ((k.hi - k.lo) / (k.radius_hi - k.radius_lo))
        .atan()
        .to_degrees();
    assert!((slope - 15.0).abs() < 1e-4, "{slope}");
    // the lid 40 mm above the seam
    assert!((v.walls()[0].position - k.hi - 0.04).abs() < 1e-12);
    // everything moves together
    assert_eq!(s[0].motion, v.walls()[0].motion);
    assert_eq!(s[1].motion, v.walls()[0].motion);
    // the canonical TOML reads back to the same scene
    let again = Scene::from_toml_str(v.to_toml(), "again.toml").expect("round trip");
    assert_eq!(&again, v.scene());
}

#[test]
fn a_scene_without_surfaces_writes_no_surfaces_table() {
    let mut s = cylinder_scene();
    s.surfaces.clear();
    assert!(!s.to_toml().expect("toml").contains("surfaces"));
}

#[test]
fn the_stability_estimate_uses_the_curved_effective_radius() {
    let v = cylinder_scene().validate("cylinder3d.toml").expect("valid");
    let r = 2e-3;
    // the cone's narrowest radius gives the stiffest curved contact
    let cone = v.surfaces()[1].shape;
    assert_eq!(stiffest_curvature(&cone), -2.0 * 2e-3);
    assert_eq!(effective_radius(r, -4e-3), 2.0 * r);
    // walls a hundred times stiffer, so that they set the estimate (the grain-grain contact
    // does in the scene)
    let stiff = |mut s: Scene| {
        if let Some(c) = s.contacts.get_mut("plate") {
            c.kn *= 100.0;
        }
        s
    };
    let v = stiff(cylinder_scene())
        .validate("stiff.toml")
        .expect("valid");
    let with = stability_estimate(&v, &[r]);
    // the same scene without its curved walls
    let mut flat = stiff(cylinder_scene());
    flat.surfaces.clear();
    flat.walls[0].normal = "-z".into();
    flat.walls.push(granular_drift::scene::WallSpec {
        name: "floor".into(),
        normal: "+z".into(),
        position: 0.0,
        contact: "plate".into(),
        motion: MotionSpec::Static,
    });
    flat.domain.periodic = [true, true, false];
    let fv = flat.validate("flat.toml").expect("flat scene");
    let without = stability_estimate(&fv, &[r]);
    assert!(with < without, "{with} !< {without}");
}

#[test]
fn the_pour_inserts_and_settles_every_grain_inside_the_container() {
    let scene = small(300, 0.2);
    let v = scene.validate("small.toml").expect("valid");
    let sim = build_valid(
        &v,
        &BuildOptions {
            threads: 1,
            ..Default::default()
        },
    )
    .expect("poured and settled");
    assert_eq!(sim.state.len(), 300);
    let shapes: Vec<Shape> = v.surfaces().iter().map(|s| s.shape).collect();
    let tol = 0.1;
    for k in 0..sim.state.len() {
        let (x, r) = (sim.state.pos[k], sim.state.radius[k]);
        for s in &shapes {
            // settled: in contact at most by the run's overlap limit
            assert!(
                s.clear_inside(x, r * (1.0 - tol)),
                "grain {k} at {x:?} outside {s:?}"
            );
        }
        assert!(x[2] < v.walls()[0].position, "grain {k} above the lid");
    }
    // the packing sits in the funnel: its lowest grain near the bottom disc
    let zmin = sim
        .state
        .pos
        .iter()
        .map(|x| x[2])
        .fold(f64::INFINITY, f64::min);
    assert!(zmin < 0.01, "{zmin}");
}

#[test]
fn too_many_grains_for_the_container_are_refused() {
    let scene = small(60_000, 0.1);
    let e = scene.validate("big.toml").unwrap_err().to_string();
    assert!(
        e.contains("particles.species") && e.contains("inside the curved walls"),
        "{e}"
    );
}

#[test]
fn the_deck_writes_the_cylinder_and_the_moving_cone() {
    let v = cylinder_scene().validate("cylinder3d.toml").expect("valid");
    let mut st = granular_drift::model::state::State::default();
    st.push(2e-3, 8000.0, [0.0, 0.0, 0.01], [0.0; 3], [0.0; 3]);
    let d = deck(
        &v,
        &st,
        "cylinder3d.toml",
        &DeckOptions {
            steps: 10,
            dump_every: 0,
            data_file: "data.lmp".into(),
            dump_file: "dump.txt".into(),
        },
    )
    .expect("deck");
    let a = v.surfaces()[0].motion.amplitude;
    let lines: Vec<&str> = d.input.lines().collect();
    let pos = |p: &str| {
        lines
            .iter()
            .position(|l| l.starts_with(p))
            .unwrap_or_else(|| panic!("no `{p}` in\n{}", d.input))
    };
    let cyl = pos("fix surf_side all wall/gran hertz/history");
    assert!(lines[cyl].ends_with(&format!("zcylinder 5.53e-2 wiggle z {a:e} 5e-3")));
    let var = pos("variable surf_base_dz equal");
    assert_eq!(
        lines[var],
        format!(
            "variable surf_base_dz equal {a:e}-{a:e}*cos({:e}*step*1.35e-5)",
            v.surfaces()[1].motion.omega
        )
    );
    let reg = pos("region surf_base cone z");
    assert!(lines[reg].ends_with("side in open 2 move NULL NULL v_surf_base_dz units box"));
    let fix = pos("fix surf_base all wall/gran/region hertz/history");
    // planes, then the surfaces in scene order, then gravity: the engine's force order
    assert!(pos("fix wall_lid") < cyl && cyl < var && var < reg && reg < fix);
    assert!(fix < pos("fix grav"));
    // a static surface has no motion keywords
    let mut s = v.surfaces()[1].clone();
    s.vibration = None;
    s.motion = granular_drift::model::walls::Motion::STATIC;
    let text = surface_commands(&s, "all", 1.35e-5, "x").expect("static cone");
    assert!(
        !text.contains("move") && !text.contains("variable"),
        "{text}"
    );
    // a phase cannot be written
    let mut s = v.surfaces()[0].clone();
    if let Some(vib) = s.vibration.as_mut() {
        vib.phase = 0.5;
    }
    let e = surface_commands(&s, "all", 1.35e-5, "x")
        .unwrap_err()
        .to_string();
    assert!(e.contains("surfaces[0].motion.phase"), "{e}");
    // LIGGGHTS has no curved walls: refused, not dropped
    let e = granular_drift::interop::liggghts::deck(
        &v,
        &st,
        "cylinder3d.toml",
        &granular_drift::interop::liggghts::LiggghtsOptions {
            steps: 10,
            every: 0,
        },
    )
    .map(|_| ())
    .unwrap_err()
    .to_string();
    assert!(e.contains("surfaces[0]"), "{e}");
}

#[test]
fn omega_c_of_a_rigid_rotation_is_its_angular_velocity() {
    let w = 0.7;
    let pos: Vec<[f64; 3]> = (0..50)
        .map(|k| {
            let (r, phi) = (0.002 + 0.001 * k as f64, 0.37 * k as f64);
            [r * phi.cos(), r * phi.sin(), 0.001 * k as f64]
        })
        .collect();
    // v = w z x r, plus any vertical and radial motion, which does not rotate
    let vel: Vec<[f64; 3]> = pos
        .iter()
        .map(|x| [-w * x[1] + 0.3 * x[0], w * x[0] + 0.3 * x[1], 0.5])
        .collect();
    assert!((collective_rotation(&pos, &vel) - w).abs() < 1e-12);
    // a grain on the axis counts in N and adds nothing
    let mut p2 = pos.clone();
    let mut v2 = vel.clone();
    p2.push([0.0, 0.0, 0.01]);
    v2.push([1.0, 1.0, 0.0]);
    assert!((collective_rotation(&p2, &v2) - w * 50.0 / 51.0).abs() < 1e-12);
    assert_eq!(collective_rotation(&[], &[]), 0.0);
}

#[test]
fn the_rotation_rule_on_synthetic_runs() {
    use cylinder::decide_rotation;
    assert_eq!(
        decide_rotation(&[(1.0, 0.1), (0.0, 0.1)]).0,
        Verdict::Reproduced
    );
    assert_eq!(
        decide_rotation(&[(1.0, 0.1), (0.0, 0.1), (0.2, 0.1)]).0,
        Verdict::Inconclusive
    );
    assert_eq!(
        decide_rotation(&[(0.2, 0.1), (-0.25, 0.1)]).0,
        Verdict::NotReproduced
    );
    // exactly 3 se does not count
    assert_eq!(decide_rotation(&[(0.3, 0.1)]).0, Verdict::NotReproduced);
    assert_eq!(decide_rotation(&[]).0, Verdict::Inconclusive);
    assert_eq!(decide_rotation(&[(f64::NAN, 0.1)]).0, Verdict::Inconclusive);
}

#[test]
fn a_tiny_cylinder_claim_runs_end_to_end() {
    let t = common::TempDir::new("claim-cylinder");
    let t = t.path();
    let src = Path::new(ROOT).join("experiments/scenes/cylinder3d.toml");
    let text = std::fs::read_to_string(src).expect("scene");
    std::fs::create_dir_all(t.join("scenes")).unwrap();
    std::fs::write(
        t.join("scenes/cylinder3d.toml"),
        text.replace("count = 2600", "count = 200")
            .replace("settle_time = 0.5", "settle_time = 0.1"),
    )
    .unwrap();
    let cfg = SweepConfig {
        seeds: Some(1),
        time: Some(0.1),
        block: Some(0.05),
        transient: Some(0.0),
        threads: 2,
        runs_dir: t.join("runs"),
        report: Some(t.join("report")),
        scenes: t.join("scenes"),
        progress: false,
        ..SweepConfig::default()
    };
    let base = cylinder::geometry(None).expect("base");
    let v = cylinder::claim_cylinder(&cfg, base, std::time::Instant::now()).expect("claim");
    assert!(v.is_some());
    let dir = t.join("report/claim_cylinder");
    for f in [
        "summary.json",
        "README.md",
        "runs.csv",
        "fig3d.png",
        "theta_z.png",
    ] {
        assert!(dir.join(f).exists(), "{f}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["runs"], 2);
    let names: Vec<&str> = summary["metrics"]["checks"]
        .as_array()
        .expect("checks")
        .iter()
        .map(|c| c["name"].as_str().unwrap_or(""))
        .collect();
    assert_eq!(
        names,
        [
            "cylinder_collective_rotation",
            "cylinder_z_and_rotation_change_together",
            "cylinder_persistent_theta_z_G19.5",
            "cylinder_persistent_theta_z_G39.8"
        ]
    );
    let e = cylinder::claim_cylinder(
        &SweepConfig {
            gammas: Some(vec![1.0]),
            ..cfg.clone()
        },
        base,
        std::time::Instant::now(),
    )
    .expect_err("--gammas")
    .to_string();
    assert!(e.starts_with("--gammas"), "{e}");
    assert_eq!(summary["metrics"]["geometry"], "base");
}

/// The sensitivity geometries (pre-registered in report/cylinder/ASSUMPTIONS.md): each scene
/// validates and differs from the base in the one dimension it names, and nothing else; an
/// unknown name is refused with the list; a variant writes under `geometries/<name>/`.
#[test]
fn the_sensitivity_geometries_change_one_dimension_each() {
    let base = cylinder_scene().validate("cylinder3d.toml").expect("valid");
    let load = |name: &str| {
        let p = Path::new(ROOT).join(format!("experiments/scenes/{name}.toml"));
        Scene::from_file(&p)
            .unwrap_or_else(|e| panic!("{name}: {e}"))
            .validate(&format!("{name}.toml"))
            .unwrap_or_else(|e| panic!("{name}: {e}"))
    };
    let cone = |v: &granular_drift::scene::ValidScene| match v.surfaces()[1].shape {
        Shape::Cone(k) => k,
        _ => panic!("surfaces[1] is the cone"),
    };
    let bk = cone(&base);
    for g in cylinder::GEOMETRIES {
        let v = load(g.scene);
        assert_eq!(v.grain_count(), Some(2600), "{}", g.name);
        let k = cone(&v);
        let slope = ((k.hi - k.lo) / (k.radius_hi - k.radius_lo))
            .atan()
            .to_degrees();
        // the same cylinder, the same bottom disc, the same materials and driving
        assert_eq!(
            v.surfaces()[0].shape,
            base.surfaces()[0].shape,
            "{}",
            g.name
        );
        assert_eq!((k.radius_lo, k.radius_hi), (bk.radius_lo, bk.radius_hi));
        assert_eq!(v.surfaces()[1].motion, base.surfaces()[1].motion);
        let want_slope = match g.name {
            "slope10" => 10.0,
            "slope30" => 30.0,
            _ => 15.0,
        };
        assert!((slope - want_slope).abs() < 1e-4, "{}: {slope}", g.name);
        if g.name == "nolid" {
            assert!(v.walls().is_empty(), "nolid has no lid");
        } else {
            assert_eq!(v.walls().len(), 1, "{}", g.name);
            assert!(
                (v.walls()[0].position - k.hi - 0.04).abs() < 1e-12,
                "{}",
                g.name
            );
            assert_eq!(v.walls()[0].motion, base.walls()[0].motion);
        }
    }
    assert_eq!(cylinder::GEOMETRIES[0].scene, cylinder::SCENE);
    let e = cylinder::geometry(Some("cone_up"))
        .expect_err("unknown")
        .to_string();
    assert!(e.contains("base, slope10, slope30, nolid"), "{e}");
    let cfg = SweepConfig {
        report: Some("R".into()),
        ..SweepConfig::default()
    };
    let g = cylinder::geometry(Some("nolid")).expect("nolid");
    assert_eq!(
        cylinder::geometry_config(&cfg, g).report_dir("claim_cylinder"),
        Path::new("R/geometries/nolid/claim_cylinder")
    );
    let b = cylinder::geometry(None).expect("base");
    assert_eq!(
        cylinder::geometry_config(&cfg, b).report_dir("claim_cylinder"),
        Path::new("R/claim_cylinder")
    );
}

/// The seam test on a poured packing (issue 15, item 4): `count` grains poured into the cell
/// and settled, then shaken at the supplement's highest Gamma (39.8) for `seconds`; the engine
/// stops with an overlap violation if a grain gets behind a wall or deeper than its limit into
/// one, and at the end every grain is inside the cylinder, below the lid and inside the funnel
/// or above the seam.
fn poured_shake_without_leaks(count: usize, seconds: f64) {
    let text = std::fs::read_to_string(Path::new(ROOT).join("experiments/scenes/cylinder3d.toml"))
        .expect("scene text")
        .replace("count = 2600", &format!("count = {count}"))
        .replace("gamma = 19.5", "gamma = 39.8");
    let scene = Scene::from_toml_str(&text, "seam.toml").expect("scene");
    let v = scene.validate("seam.toml").expect("valid");
    let mut sim = build_valid(
        &v,
        &BuildOptions {
            threads: 1,
            ..Default::default()
        },
    )
    .expect("poured and settled");
    assert_eq!(sim.state.len(), count);
    let steps = (seconds / sim.dt).round() as u64;
    let t0 = std::time::Instant::now();
    let z0: Vec<f64> = sim.state.pos.iter().map(|x| x[2]).collect();
    let step0 = sim.step;
    sim.run(steps).expect("no overlap violation at Gamma 39.8");
    eprintln!(
        "{count} poured grains, {} steps (dt {} s) at Gamma 39.8: {:.1} s wall",
        sim.step - step0,
        sim.dt,
        t0.elapsed().as_secs_f64()
    );
    assert_eq!(sim.step - step0, steps);
    // the grains were shaken: most moved by more than a radius
    let moved = sim
        .state
        .pos
        .iter()
        .zip(&z0)
        .filter(|(x, z)| (x[2] - **z).abs() > 2e-3)
        .count();
    eprintln!("{moved} of {count} grains moved vertically by more than a radius");
    let shapes: Vec<Shape> = v.surfaces().iter().map(|s| s.shape).collect();
    // the container moves by at most 2 A from its rest position
    let a2 = 2.0 * 39.8 * 9.81 / (2.0 * std::f64::consts::PI * 200.0).powi(2);
    let lid = v.walls()[0].position;
    for k in 0..sim.state.len() {
        let x = sim.state.pos[k];
        assert!(x.iter().all(|c| c.is_finite()), "grain {k}: {x:?}");
        assert!(x[2] < lid + a2, "grain {k} above the lid: {x:?}");
        // inside every surface at the container's rest position or shifted by up to 2 A
        let inside = |dz: f64| {
            shapes
                .iter()
                .all(|s| s.clear_inside([x[0], x[1], x[2] - dz], 0.0))
        };
        assert!(
            inside(0.0) || inside(a2) || inside(-a2),
            "grain {k} outside the container: {x:?}"
        );
    }
}

#[test]
fn no_poured_grain_leaks_at_gamma_39_8() {
    // 300 grains poured, 10 s of shaking (740 741 steps; about 4 s wall)
    poured_shake_without_leaks(300, 10.0);
}

/// Full size and a long run: 2600 poured grains, 10 s at Gamma 39.8.
/// `cargo test --release --test cylinder -- --ignored`
#[test]
#[ignore]
fn no_poured_grain_leaks_at_full_size_over_10_s() {
    poured_shake_without_leaks(2600, 10.0);
}
