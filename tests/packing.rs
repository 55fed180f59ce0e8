//! Ordered quasi-2D packings (`src/model/lattice.rs`, `src/scene/lattice.rs`): lattice geometry, the named layouts and their
//! symmetries, the mirror of a state, and the `quasi2d_ordered_*` scenes.

use granular_drift::build::{check_start, initial_state, BuildOptions};
use granular_drift::model::lattice::{
    gaussian_velocities, mirrored_x, tile_x, Lattice, Layout, Site, DOUBLE_DEFECT, MODULE_COLUMNS,
    MODULE_ROWS,
};
use granular_drift::model::state::State;
use granular_drift::scene::{ParticlesSpec, Scene};
use std::path::Path;

const MANIFEST: &str = env!("CARGO_MANIFEST_DIR");
/// The paper's grain radius, m.
const R: f64 = 2.0e-3;
/// Steel density, kg/m^3.
const RHO: f64 = 8000.0;
/// Position agreement of a mirrored grain and a lattice site, m (rounding of `L - x`).
const POS_TOL: f64 = 1e-12;
/// Short settle for the scene tests, s.
const TEST_SETTLE: f64 = 0.2;

fn module() -> Lattice {
    Lattice::module(R)
}

fn scene(key: &str) -> (Scene, String) {
    let rel = format!("experiments/scenes/quasi2d_ordered_{key}.toml");
    let s = Scene::from_file(&Path::new(MANIFEST).join(&rel)).unwrap_or_else(|e| panic!("{e}"));
    (s, rel)
}

/// The site of every grain of `st` (panics when a grain is off-lattice), sorted.
fn sites_of(lat: &Lattice, st: &State) -> Vec<Site> {
    let mut v: Vec<Site> = st
        .pos
        .iter()
        .map(|&p| {
            lat.site_of(p, POS_TOL)
                .unwrap_or_else(|| panic!("grain at {p:?} is not on a site"))
        })
        .collect();
    v.sort();
    v
}

#[test]
fn lattice_geometry_is_the_papers() {
    let lat = module();
    assert_eq!(lat.sites().len(), 63);
    assert!(
        (lat.period_x() - 0.036).abs() < 1e-15,
        "x period 18 R = 36 mm"
    );
    // bottom row touches the floor, in-row spacing 2R, rows sqrt(3) R apart, offset R
    let p00 = lat.position(Site::new(0, 0));
    let p01 = lat.position(Site::new(0, 1));
    let p10 = lat.position(Site::new(1, 0));
    let p11 = lat.position(Site::new(1, 1));
    assert_eq!(p00[2], R);
    assert!((p01[0] - p00[0] - 2.0 * R).abs() < 1e-15);
    assert!((p10[2] - p00[2] - 3f64.sqrt() * R).abs() < 1e-15);
    assert!((p00[0] - p10[0] - R).abs() < 1e-15, "odd rows offset by -R");
    // every grain touches its neighbours: (1,1) touches (0,0) and (0,1)
    for q in [p00, p01] {
        let d = ((p11[0] - q[0]).powi(2) + (p11[2] - q[2]).powi(2)).sqrt();
        assert!((d - 2.0 * R).abs() < 1e-15, "{d}");
    }
    assert!((lat.height() - (2.0 * R + 6.0 * 3f64.sqrt() * R)).abs() < 1e-15);
    for s in lat.sites() {
        assert_eq!(lat.site_of(lat.position(s), POS_TOL), Some(s));
    }
}

#[test]
fn mirror_and_reflection_map_the_lattice_onto_itself() {
    for (rows, cols) in [(7, 9), (6, 9), (7, 10), (4, 2)] {
        let lat = Lattice::hexagonal(R, rows, cols);
        let l = lat.period_x();
        let mut m: Vec<Site> = lat.sites().iter().map(|&s| lat.mirror_x(s)).collect();
        let mut z: Vec<Site> = lat.sites().iter().map(|&s| lat.reflect_z(s)).collect();
        m.sort();
        z.sort();
        assert_eq!(m, lat.sites(), "mirror is a bijection ({rows}x{cols})");
        assert_eq!(z, lat.sites(), "reflection is a bijection ({rows}x{cols})");
        for s in lat.sites() {
            assert_eq!(lat.mirror_x(lat.mirror_x(s)), s);
            // the mirror really is x -> L - x (mod L)
            let (p, q) = (lat.position(s), lat.position(lat.mirror_x(s)));
            let mut dx = (l - p[0]) - q[0];
            dx -= l * (dx / l).round();
            assert!(dx.abs() < POS_TOL, "{s:?}: {dx}");
            assert_eq!(p[2], q[2]);
            // the reflection is the mid-plane reflection in z; in x exact for odd rows, shifted
            // by +R (a glide) for even rows
            let q = lat.position(lat.reflect_z(s));
            let zmid = lat.floor + 0.5 * lat.height();
            assert!((q[2] - (2.0 * zmid - p[2])).abs() < 1e-15);
            let shift = if rows % 2 == 1 { 0.0 } else { R };
            let mut dx = q[0] - (p[0] + shift);
            dx -= l * (dx / l).round();
            assert!(dx.abs() < POS_TOL, "{s:?}: {dx}");
        }
    }
}

#[test]
fn grain_counts_are_63_59_60() {
    let lat = module();
    for (layout, n) in [
        (Layout::Fc, 63),
        (Layout::Sd, 59),
        (Layout::Bl, 60),
        (Layout::Br, 60),
        (Layout::Tl, 60),
        (Layout::Tr, 60),
    ] {
        let v = layout.vacancies();
        assert!(v.iter().all(|&s| lat.contains(s)), "{layout:?}");
        assert_eq!(lat.state(&v, RHO).len(), n, "{layout:?}");
        // the nine bottom grains are always present (paper: j in [1, 9])
        if matches!(layout, Layout::Fc | Layout::Sd | Layout::Bl | Layout::Br) {
            assert!(v.iter().all(|s| s.row > 0), "{layout:?}");
        }
    }
}

#[test]
fn mirror_of_bl_is_br_site_by_site() {
    let lat = module();
    for (a, b) in [(Layout::Bl, Layout::Br), (Layout::Tl, Layout::Tr)] {
        // on sites
        assert_eq!(lat.mirror_sites_x(&a.vacancies()), b.vacancies(), "{a:?}");
        assert_eq!(lat.mirror_sites_x(&b.vacancies()), a.vacancies(), "{b:?}");
        // on states: every mirrored grain of A sits on an occupied site of B, one to one
        let sa = lat.state(&a.vacancies(), RHO);
        let sb = lat.state(&b.vacancies(), RHO);
        let m = mirrored_x(&sa, lat.x_lo, lat.period_x());
        assert_eq!(sites_of(&lat, &m), sites_of(&lat, &sb), "{a:?} -> {b:?}");
        // and the layout itself is not mirror-symmetric
        assert_ne!(a.vacancies(), b.vacancies());
    }
}

#[test]
fn tl_is_bl_reflected_through_the_mid_plane() {
    let lat = module();
    assert_eq!(
        lat.reflect_sites_z(&Layout::Bl.vacancies()),
        Layout::Tl.vacancies()
    );
    assert_eq!(
        lat.reflect_sites_z(&Layout::Br.vacancies()),
        Layout::Tr.vacancies()
    );
    // the double defect: two adjacent sites, over bottom site (0, 4) in BL and in BR (one of its
    // upper neighbours and the site straight above it)
    let under = lat.position(Site::new(0, 4));
    for d in [DOUBLE_DEFECT.to_vec(), lat.mirror_sites_x(&DOUBLE_DEFECT)] {
        let (a, b) = (lat.position(d[0]), lat.position(d[1]));
        let ab = ((b[0] - a[0]).powi(2) + (b[2] - a[2]).powi(2)).sqrt();
        assert!((ab - 2.0 * R).abs() < 1e-15, "adjacent pair {d:?}");
        let low = if a[2] < b[2] { a } else { b };
        let high = if a[2] < b[2] { b } else { a };
        let dl = ((low[0] - under[0]).powi(2) + (low[2] - under[2]).powi(2)).sqrt();
        assert!((dl - 2.0 * R).abs() < 1e-15 && low[2] > under[2], "{d:?}");
        assert!(
            (high[0] - under[0]).abs() < 1e-15,
            "{d:?}: straight above site 4"
        );
        assert!(
            d.iter().all(|s| Layout::Bl.vacancies().contains(s))
                || d.iter().all(|s| Layout::Br.vacancies().contains(s))
        );
    }
    // the symmetry-breaking grain is the SD vacancy the layout fills
    for layout in [Layout::Bl, Layout::Br, Layout::Tl, Layout::Tr] {
        let g = layout.symmetry_breaking_grain().expect("asymmetric layout");
        assert!(!layout.vacancies().contains(&g), "{layout:?}");
        let sd = if matches!(layout, Layout::Tl | Layout::Tr) {
            lat.reflect_sites_z(&Layout::Sd.vacancies())
        } else {
            Layout::Sd.vacancies()
        };
        let mut filled = layout.vacancies();
        filled.push(g);
        filled.sort();
        assert_eq!(
            filled, sd,
            "{layout:?} = SD (reflected for T) with one grain back"
        );
    }
    // left/right: BL's and TL's grain left of the mirror line x = 9R, BR's and TR's right
    let centre = 0.5 * lat.period_x();
    for (layout, left) in [
        (Layout::Bl, true),
        (Layout::Tl, true),
        (Layout::Br, false),
        (Layout::Tr, false),
    ] {
        let x = lat.position(layout.symmetry_breaking_grain().expect("grain"))[0];
        assert_eq!(x < centre, left, "{layout:?} at x = {x}");
    }
}

#[test]
fn fc_and_sd_are_mirror_symmetric() {
    let lat = module();
    for layout in [Layout::Fc, Layout::Sd] {
        let v = layout.vacancies();
        assert_eq!(lat.mirror_sites_x(&v), v, "{layout:?}");
        let st = lat.state(&v, RHO);
        let m = mirrored_x(&st, lat.x_lo, lat.period_x());
        assert_eq!(sites_of(&lat, &m), sites_of(&lat, &st), "{layout:?}");
    }
    // and none of the four asymmetric layouts is symmetric under any of the lattice's mirror
    // lines: x -> 2 k R - x for k = 0..period (the mirror composed with a row-preserving shift)
    for layout in [Layout::Bl, Layout::Br, Layout::Tl, Layout::Tr] {
        let v = layout.vacancies();
        for shift in 0..MODULE_COLUMNS {
            let w = tile_shift(&lat.mirror_sites_x(&v), shift);
            assert_ne!(
                w, v,
                "{layout:?} is symmetric about a mirror line shifted by {shift}"
            );
        }
    }
}

/// Shift every site by `k` columns (a translation by `2 k R`, a lattice symmetry), sorted.
fn tile_shift(v: &[Site], k: usize) -> Vec<Site> {
    let mut w: Vec<Site> = v
        .iter()
        .map(|s| Site::new(s.row, (s.col + k) % MODULE_COLUMNS))
        .collect();
    w.sort();
    w
}

#[test]
fn mirrored_state_mirrors_velocities_images_and_spins() {
    let lat = module();
    let mut st = lat.state(&Layout::Bl.vacancies(), RHO);
    gaussian_velocities(&mut st, 0.01, 7);
    st.omega[3] = [1.0, 2.0, 3.0];
    st.image[5] = [2, 0, 0];
    let l = lat.period_x();
    let m = mirrored_x(&st, lat.x_lo, l);
    for k in 0..st.len() {
        let (u, v) = (
            st.unwrapped(k, [l, 0.0, 0.0]),
            m.unwrapped(k, [l, 0.0, 0.0]),
        );
        assert!((v[0] - (l - u[0])).abs() < POS_TOL, "grain {k}");
        assert!((0.0..l).contains(&m.pos[k][0]), "grain {k} wrapped");
        assert_eq!(m.vel[k], [-st.vel[k][0], st.vel[k][1], st.vel[k][2]]);
        assert_eq!(m.pos[k][1..], st.pos[k][1..]);
    }
    assert_eq!(m.omega[3], [1.0, -2.0, -3.0]);
    // mirroring twice gives the state back (to rounding)
    let mm = mirrored_x(&m, lat.x_lo, l);
    for k in 0..st.len() {
        assert!((mm.pos[k][0] - st.pos[k][0]).abs() < POS_TOL);
        assert_eq!(mm.image[k], st.image[k]);
        assert_eq!(mm.vel[k], st.vel[k]);
    }
}

#[test]
fn velocities_are_gaussian_deterministic_and_in_plane() {
    let lat = module();
    let mk = |seed| {
        let mut st = lat.state(&[], RHO);
        gaussian_velocities(&mut st, 0.01, seed);
        st
    };
    let (a, b, c) = (mk(1), mk(1), mk(2));
    assert_eq!(a.digest(), b.digest());
    assert_ne!(a.digest(), c.digest());
    assert!(a.vel.iter().all(|v| v[1] == 0.0));
    let xs: Vec<f64> = a.vel.iter().flat_map(|v| [v[0], v[2]]).collect();
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let sd = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
    // 126 draws: the sample sd is within ~4 standard errors (0.01 / sqrt(252)) of 0.01
    assert!((sd - 0.01).abs() < 4.0 * 0.01 / (2.0 * n).sqrt(), "sd {sd}");
    assert!(mean.abs() < 4.0 * 0.01 / n.sqrt(), "mean {mean}");
}

#[test]
fn tile_x_replicates_the_module() {
    let v = Layout::Bl.vacancies();
    let t = tile_x(&v, MODULE_COLUMNS, 3);
    assert_eq!(t.len(), 9);
    let wide = Lattice::hexagonal(R, MODULE_ROWS, 3 * MODULE_COLUMNS);
    assert_eq!(wide.state(&t, RHO).len(), 3 * 60);
    // the mirror of the tiled BL is the tiled BR
    assert_eq!(
        wide.mirror_sites_x(&t),
        tile_x(&Layout::Br.vacancies(), MODULE_COLUMNS, 3)
    );
}

#[test]
fn every_ordered_scene_validates_and_builds_without_overlap() {
    let opts = BuildOptions {
        threads: 1,
        ..Default::default()
    };
    for layout in Layout::ALL {
        let key = layout.key().to_string();
        let (mut s, rel) = scene(&key);
        let v = s.validate(&rel).unwrap_or_else(|e| panic!("{e}"));
        let spec = v.lattice().expect("hexagonal").clone();
        assert_eq!(spec.vacancies, layout.vacancies(), "{rel}");
        let n = spec.lattice.state(&spec.vacancies, RHO).len();
        assert_eq!(v.grain_count(), Some(n), "{rel}");
        // the lattice before settling: no overlap at all, on the floor, between the side walls
        let st0 = spec.state(v.density());
        check_start(&v, &st0).unwrap_or_else(|e| panic!("{e}"));
        let zmin = st0.pos.iter().map(|p| p[2]).fold(f64::INFINITY, f64::min);
        assert_eq!(zmin, R, "{rel}: bottom row on the plate");
        assert!(st0.pos.iter().all(|p| p[1] == 2.0e-3), "{rel}: y = gap / 2");
        // a short settle, then the build's start checks
        if let ParticlesSpec::Hexagonal(granular_drift::scene::HexagonalSpec {
            settle_time, ..
        }) = &mut s.particles
        {
            *settle_time = TEST_SETTLE;
        }
        let v = s.validate(&rel).unwrap_or_else(|e| panic!("{e}"));
        let st = initial_state(&v, &opts).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(st.len(), n, "{rel}");
        // the crystal is kept: every grain within a tenth of a radius of a lattice site
        for (k, p) in st.pos.iter().enumerate() {
            assert!(
                spec.lattice.site_of(*p, 0.1 * R).is_some(),
                "{rel}: grain {k} at {p:?} left the lattice during the {TEST_SETTLE} s settle"
            );
        }
    }
}

#[test]
fn mirror_x_scene_builds_the_mirror_image() {
    let (mut s, rel) = scene("bl");
    if let ParticlesSpec::Hexagonal(granular_drift::scene::HexagonalSpec { settle_time, .. }) =
        &mut s.particles
    {
        *settle_time = 0.0;
    }
    let opts = BuildOptions::default();
    let v = s.validate(&rel).unwrap_or_else(|e| panic!("{e}"));
    let a = initial_state(&v, &opts).unwrap_or_else(|e| panic!("{e}"));
    if let ParticlesSpec::Hexagonal(granular_drift::scene::HexagonalSpec { mirror_x, .. }) =
        &mut s.particles
    {
        *mirror_x = true;
    }
    let v = s.validate(&rel).unwrap_or_else(|e| panic!("{e}"));
    let b = initial_state(&v, &opts).unwrap_or_else(|e| panic!("{e}"));
    let lat = v.lattice().expect("hexagonal").lattice;
    let m = mirrored_x(&a, lat.x_lo, lat.period_x());
    for k in 0..a.len() {
        assert!((m.pos[k][0] - b.pos[k][0]).abs() < POS_TOL, "grain {k}");
        assert_eq!(m.vel[k], b.vel[k], "grain {k}");
    }
    // grain by grain it is BR's site set
    let br = Layout::Br.vacancies();
    assert_eq!(sites_of(&lat, &b), sites_of(&lat, &lat.state(&br, RHO)));
}

/// Vibration time of the layout-survival test, s.
const TEST_VIBRATION: f64 = 1.0;

/// The sites with no grain within `tol` m once the mean x displacement `shift` (m) is removed.
fn empty_sites(lat: &Lattice, st: &State, shift: f64, tol: f64) -> Vec<Site> {
    let l = lat.period_x();
    lat.sites()
        .into_iter()
        .filter(|&s| {
            let p = lat.position(s);
            !st.pos.iter().any(|q| {
                let mut dx = q[0] - shift - p[0];
                dx -= l * (dx / l).round();
                (dx * dx + (q[2] - p[2]).powi(2)).sqrt() < tol
            })
        })
        .collect()
}

#[test]
fn bl_and_br_keep_their_layout_under_the_scene_vibration() {
    // the committed scenes (Gamma = 0.7, seed 1) run for 1 s: every vacancy stays where it was
    // put (up to the collective drift); at Gamma = 1.0 the double defect rises to the top row
    // within 1 s (report/packings/README.md)
    let opts = BuildOptions {
        threads: 1,
        ..Default::default()
    };
    for layout in [Layout::Bl, Layout::Br] {
        let (s, rel) = scene(layout.key());
        let v = s.validate(&rel).unwrap_or_else(|e| panic!("{e}"));
        let lat = v.lattice().expect("hexagonal").lattice;
        let mut sim =
            granular_drift::build::build_valid(&v, &opts).unwrap_or_else(|e| panic!("{e}"));
        let n = sim.state.len();
        let l = [lat.period_x(), 0.0, 0.0];
        let x0: f64 = (0..n).map(|k| sim.state.unwrapped(k, l)[0]).sum::<f64>() / n as f64;
        sim.run((TEST_VIBRATION / s.run.dt).round() as u64)
            .unwrap_or_else(|e| panic!("{e}"));
        let x1: f64 = (0..n).map(|k| sim.state.unwrapped(k, l)[0]).sum::<f64>() / n as f64;
        let empty = empty_sites(&lat, &sim.state, x1 - x0, 0.25 * R);
        assert_eq!(empty, layout.vacancies(), "{rel} after {TEST_VIBRATION} s");
    }
}

// ---- readings of Fig. 1b-g (model::lattice::Reading) ----

use granular_drift::model::lattice::Reading;

#[test]
fn every_reading_keeps_the_layouts_symmetries_and_about_sixty_grains() {
    for r in Reading::ALL {
        let lat = r.lattice(2e-3);
        let sites = lat.rows * lat.columns;
        for l in Layout::ALL {
            let v = r.vacancies(l);
            assert!(
                v.iter().all(|s| lat.contains(*s)),
                "{} {}",
                r.name(),
                l.name()
            );
            // the bottom row is full: the plate carries a whole row of grains
            assert!(v.iter().all(|s| s.row > 0), "{} {}", r.name(), l.name());
            let n = sites - v.len();
            assert!(
                (59..=64).contains(&n),
                "{} {}: {n} grains",
                r.name(),
                l.name()
            );
            let expect = match l {
                Layout::Fc => 0,
                Layout::Sd => 4,
                _ => 3,
            };
            assert_eq!(v.len(), expect, "{} {}", r.name(), l.name());
            let symmetric = lat.is_mirror_symmetric(&v);
            assert_eq!(
                symmetric,
                matches!(l, Layout::Fc | Layout::Sd),
                "{} {}: symmetric = {symmetric}",
                r.name(),
                l.name()
            );
            // the grain that breaks the symmetry is one of SD's vacancies (B) or its image (T),
            // and it is occupied in the layout
            if let Some(g) = r.symmetry_breaking_grain(l) {
                assert!(!v.contains(&g), "{} {}", r.name(), l.name());
            }
        }
        // BR and TR are the exact mirror images of BL and TL
        assert_eq!(
            r.vacancies(Layout::Br),
            lat.mirror_sites_x(&r.vacancies(Layout::Bl)),
            "{}",
            r.name()
        );
        assert_eq!(
            r.vacancies(Layout::Tr),
            lat.mirror_sites_x(&r.vacancies(Layout::Tl)),
            "{}",
            r.name()
        );
        // the four asymmetric layouts are four different layouts (not translations of each
        // other), and BL differs from BR in handedness
        let asym = [Layout::Bl, Layout::Br, Layout::Tl, Layout::Tr];
        for (i, a) in asym.iter().enumerate() {
            for b in &asym[i + 1..] {
                assert!(
                    !lat.same_layout(&r.vacancies(*a), &r.vacancies(*b)),
                    "{}: {} and {} are the same layout",
                    r.name(),
                    a.name(),
                    b.name()
                );
            }
        }
    }
}

#[test]
fn today_s_reading_is_the_named_layouts_of_the_scenes() {
    for l in Layout::ALL {
        assert_eq!(
            Reading::PlateMirror.vacancies(l),
            l.vacancies(),
            "{}",
            l.name()
        );
        assert_eq!(
            Reading::PlateMirror.symmetry_breaking_grain(l),
            l.symmetry_breaking_grain(),
            "{}",
            l.name()
        );
    }
}

#[test]
fn the_cluster_readings_keep_both_defect_clusters_near_the_plate() {
    // in ClusterFlip and EightColumns every vacancy of every layout is within the four lowest
    // rows; in PlateMirror the T layouts reach row 5 (under the free surface)
    for r in [Reading::ClusterFlip, Reading::EightColumns] {
        for l in Layout::ALL {
            assert!(
                r.vacancies(l).iter().all(|s| s.row <= 3),
                "{} {}: {:?}",
                r.name(),
                l.name(),
                r.vacancies(l)
            );
        }
    }
    assert!(Reading::PlateMirror
        .vacancies(Layout::Tl)
        .iter()
        .any(|s| s.row == 5));
    // ClusterFlip's TL is its BL reflected through row 2
    let tl = Reading::ClusterFlip.vacancies(Layout::Tl);
    let mut refl: Vec<Site> = Reading::ClusterFlip
        .vacancies(Layout::Bl)
        .iter()
        .map(|s| Site::new(4 - s.row, s.col))
        .collect();
    refl.sort();
    assert_eq!(tl, refl);
    assert_eq!(tl, vec![Site::new(2, 4), Site::new(3, 0), Site::new(3, 5)]);
}
