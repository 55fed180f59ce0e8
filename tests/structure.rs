//! The structure probe (`src/observe/structure.rs`): synthetic lattice states with known
//! vacancies, translations, noise, mirror images and moved grains; the per-run track; and two
//! real runs of the ordered scenes (TL breaks at Gamma = 1.25, BL holds at Gamma = 0.7).

use granular_drift::build::BuildOptions;
use granular_drift::model::lattice::{mirrored_x, Lattice, Layout, Site};
use granular_drift::model::state::State;
use granular_drift::observe::structure::{
    match_positions, match_state, Snapshot, StructureError, StructureSpec, StructureTrack,
    BREAK_PERSISTENCE, DEFAULT_TOLERANCE_FRACTION,
};
use granular_drift::scene::Scene;
use rand_distr::{Distribution, Normal};
use std::path::Path;

const MANIFEST: &str = env!("CARGO_MANIFEST_DIR");
/// The paper's grain radius, m.
const R: f64 = 2.0e-3;
/// Steel density, kg/m^3.
const RHO: f64 = 8000.0;
/// Agreement of offsets computed from exact lattice positions, m (rounding only).
const EXACT: f64 = 1e-12;
/// Columns of the module.
const COLS: usize = 9;

/// The module placed away from the origin, so a frame error (x_lo or floor ignored) shows.
fn lattice() -> Lattice {
    Lattice::module(R).placed(3.0e-3, 2.0e-3, 1.0e-3)
}

fn spec(lat: Lattice, layout: Layout) -> StructureSpec {
    StructureSpec::with_default_tolerance(lat, &layout.vacancies())
        .unwrap_or_else(|e| panic!("{e}"))
}

fn snap(spec: &StructureSpec, st: &State) -> Snapshot {
    match_state(spec, st, spec.lattice.period_x()).unwrap_or_else(|e| panic!("{e}"))
}

/// Translate every grain by `dx` (m) along x, wrapped into `[x_lo, x_lo + L)` with the image
/// counts kept so that the unwrapped position moves by exactly `dx` (as the engine keeps them).
fn translated(st: &State, dx: f64, x_lo: f64, period: f64) -> State {
    let mut t = st.clone();
    for k in 0..t.len() {
        let u = st.pos[k][0] + dx;
        let n = ((u - x_lo) / period).floor();
        t.pos[k][0] = u - n * period;
        t.image[k][0] = st.image[k][0] + n as i32;
    }
    t
}

/// Add independent Gaussian noise `N(0, sigma^2)` (m) to every x and z.
fn noisy(st: &State, sigma: f64, seed: u64) -> State {
    let mut rng = rand_pcg::Pcg64::new(seed as u128, 0x7374_7275_6374);
    let g = Normal::new(0.0, sigma).unwrap_or_else(|e| panic!("{e}"));
    let mut t = st.clone();
    for p in &mut t.pos {
        p[0] += g.sample(&mut rng);
        p[2] += g.sample(&mut rng);
    }
    t
}

/// Index of the grain built on `site` by `Lattice::state(vacancies, _)` (site order).
fn grain_on(lat: &Lattice, vacancies: &[Site], site: Site) -> usize {
    lat.occupied(vacancies)
        .iter()
        .position(|&s| s == site)
        .unwrap_or_else(|| panic!("{site:?} is vacant"))
}

fn sorted(mut v: Vec<Site>) -> Vec<Site> {
    v.sort();
    v
}

#[test]
fn every_layout_is_found_exactly() {
    let lat = lattice();
    for layout in Layout::ALL {
        let v = layout.vacancies();
        let st = lat.state(&v, RHO);
        let s = snap(&spec(lat, layout), &st);
        let name = layout.name();
        assert!(s.intact, "{name}: {s:?}");
        assert_eq!(s.vacant, v, "{name}");
        assert_eq!(s.translation, Some(0), "{name}");
        assert_eq!(s.defect_distance, 0, "{name}");
        assert!(s.off_site.is_empty() && s.conflicts.is_empty(), "{name}");
        assert_eq!(s.whole_sites, 0, "{name}");
        assert!(s.x_offset.abs() < EXACT, "{name}: x offset {}", s.x_offset);
        assert!(s.z_offset.abs() < EXACT, "{name}: z offset {}", s.z_offset);
        assert!(
            (s.x_order - 1.0).abs() < 1e-12,
            "{name}: order {}",
            s.x_order
        );
        assert!(
            s.max_site_distance < EXACT,
            "{name}: {}",
            s.max_site_distance
        );
        let sites: Vec<Site> = s.assignment.iter().map(|a| a.expect("on site")).collect();
        assert_eq!(sites, lat.occupied(&v), "{name}: grain by grain");
        assert_eq!(s.highest_vacancy_row, v.last().map(|x| x.row), "{name}");
        // every other layout's reference rejects it (none is a translate of another)
        for other in Layout::ALL {
            if other != layout {
                let o = snap(&spec(lat, other), &st);
                assert!(!o.intact, "{name} state seen as {}", other.name());
                assert!(o.defect_distance > 0);
            }
        }
    }
    // BL against BR's reference: best at k = 0, they differ by (1,5) vs (1,4)
    let bl = lat.state(&Layout::Bl.vacancies(), RHO);
    let s = snap(&spec(lat, Layout::Br), &bl);
    assert_eq!((s.defect_distance, s.best_translation), (2, 0));
}

#[test]
fn translations_keep_the_layout_with_the_right_k() {
    let lat = lattice();
    let l = lat.period_x();
    let a = 2.0 * R;
    // (shift, expected whole sites): fractional, near the phase cut at +-R, whole sites both
    // ways, and drifts of several periods (image counts)
    let cases: [(f64, i64); 10] = [
        (0.3 * R, 0),
        (-0.3 * R, 0),
        (0.95 * R, 0),
        (1.05 * R, 1),
        (2.0 * a, 2),
        (-3.0 * a, -3),
        (2.0 * a + 0.3 * R, 2),
        (-3.0 * a - 0.3 * R, -3),
        (3.0 * l + 0.3 * R, 27),
        (-2.0 * l - 4.0 * a + 0.7 * R, -22),
    ];
    for layout in Layout::ALL {
        let v = layout.vacancies();
        let sp = spec(lat, layout);
        let st = lat.state(&v, RHO);
        for (dx, whole) in cases {
            let t = translated(&st, dx, lat.x_lo, l);
            let s = snap(&sp, &t);
            let what = format!("{} shifted by {:.3} R", layout.name(), dx / R);
            assert!(s.intact, "{what}: {s:?}");
            let k = whole.rem_euclid(COLS as i64) as usize;
            assert_eq!(s.translation, Some(k), "{what}");
            assert_eq!(s.whole_sites, whole, "{what}");
            assert!(
                (s.x_offset - dx).abs() < 1e-9 * R.max(dx.abs()),
                "{what}: {}",
                s.x_offset
            );
            let expected_vacant = sorted(
                v.iter()
                    .map(|x| Site::new(x.row, (x.col + k) % COLS))
                    .collect(),
            );
            assert_eq!(s.vacant, expected_vacant, "{what}");
            assert_eq!(s.vacant_in_reference_frame(COLS), v, "{what}");
        }
    }
}

#[test]
fn successive_snapshots_count_whole_site_translations() {
    // BL drifting by 0.2 R per snapshot over 24 snapshots: 4.6 R = 2.3 sites -> 2 whole sites
    let lat = lattice();
    let sp = spec(lat, Layout::Bl);
    let st = lat.state(&Layout::Bl.vacancies(), RHO);
    let mut track = StructureTrack::new();
    let mut prev: Option<f64> = None;
    for i in 0..24 {
        let dx = 0.2 * R * i as f64;
        let s = snap(&sp, &translated(&st, dx, lat.x_lo, lat.period_x()));
        assert!(s.intact);
        if let Some(p) = prev {
            assert!((s.x_offset - p - 0.2 * R).abs() < 1e-9 * R, "step {i}");
        }
        prev = Some(s.x_offset);
        track
            .push(0.05 * i as f64, &s)
            .unwrap_or_else(|e| panic!("{e}"));
    }
    assert_eq!(track.site_translations, 2);
    assert_eq!(track.intact_fraction, Some(1.0));
    assert!(track.never_broke);
}

#[test]
fn thermal_noise_keeps_the_layout() {
    // 0.05 R Gaussian noise on x and z, on top of a translation by 2 columns + 0.3 R
    let lat = lattice();
    let l = lat.period_x();
    let dx = 4.0 * R + 0.3 * R;
    for layout in Layout::ALL {
        let v = layout.vacancies();
        let sp = spec(lat, layout);
        let st = translated(&lat.state(&v, RHO), dx, lat.x_lo, l);
        let n = st.len() as f64;
        for seed in 0..20 {
            let s = snap(&sp, &noisy(&st, 0.05 * R, seed));
            let what = format!("{} seed {seed}", layout.name());
            assert!(s.intact, "{what}: {s:?}");
            assert_eq!(s.translation, Some(2), "{what}");
            assert_eq!(s.whole_sites, 2, "{what}");
            // circular mean: sd about 0.05 R / sqrt(N); median of z: about 1.25 times that
            let bound = 5.0 * 1.25 * 0.05 * R / n.sqrt();
            assert!((s.x_offset - dx).abs() < bound, "{what}: x {}", s.x_offset);
            assert!(s.z_offset.abs() < bound, "{what}: z {}", s.z_offset);
            assert!(s.x_order > 0.95, "{what}: order {}", s.x_order);
        }
    }
}

#[test]
fn the_z_offset_is_estimated() {
    // exact for a rigid shift; a shift of 0.45 R plus 0.05 R noise would put roughly one grain
    // in five beyond the 0.5 R tolerance if it were not removed
    let lat = lattice();
    let v = Layout::Tl.vacancies();
    let sp = spec(lat, Layout::Tl);
    for dz in [4.0e-5, -3.0e-5, 0.45 * R, -0.4 * R] {
        let mut st = lat.state(&v, RHO);
        st.pos.iter_mut().for_each(|p| p[2] += dz);
        let s = snap(&sp, &st);
        assert!(s.intact, "dz {dz}");
        assert!((s.z_offset - dz).abs() < EXACT, "dz {dz}: {}", s.z_offset);
        let s = snap(&sp, &noisy(&st, 0.05 * R, 7));
        assert!(s.intact, "dz {dz} with noise: {s:?}");
    }
}

#[test]
fn the_mirror_image_of_bl_is_br() {
    let lat = lattice();
    let l = lat.period_x();
    for (a, b) in [(Layout::Bl, Layout::Br), (Layout::Tl, Layout::Tr)] {
        let st = lat.state(&a.vacancies(), RHO);
        for dx in [0.0, 0.3 * R, -2.0 * R - 0.4 * R] {
            let m = mirrored_x(&translated(&st, dx, lat.x_lo, l), lat.x_lo, l);
            let s = snap(&spec(lat, b), &m);
            let what = format!("mirrored {} shifted by {:.1} R", a.name(), dx / R);
            assert!(s.intact, "{what}: {s:?}");
            assert!(
                (s.x_phase + dx - 2.0 * R * (dx / (2.0 * R)).round()).abs() < 1e-9 * R,
                "{what}: the mirror moves the other way, phase {}",
                s.x_phase
            );
            assert!(
                !snap(&spec(lat, a), &m).intact,
                "{what} is not {}",
                a.name()
            );
        }
    }
}

#[test]
fn a_grain_dropped_into_a_vacancy_changes_the_layout() {
    let lat = lattice();
    // BL: grain (3,4) (upper-left neighbour of the vacancy (2,4)) drops into (2,4)
    // TL: grain (5,4) (upper-left neighbour of the vacancy (4,4)) drops into (4,4): the
    // double defect becomes the horizontal pair (5,4)-(5,5)
    for (layout, from, to) in [
        (Layout::Bl, Site::new(3, 4), Site::new(2, 4)),
        (Layout::Tl, Site::new(5, 4), Site::new(4, 4)),
    ] {
        let v = layout.vacancies();
        let mut st = lat.state(&v, RHO);
        let k = grain_on(&lat, &v, from);
        st.pos[k] = lat.position(to);
        let st = translated(&st, 0.4 * R, lat.x_lo, lat.period_x());
        let s = snap(&spec(lat, layout), &st);
        let expected = sorted(
            v.iter()
                .copied()
                .filter(|&x| x != to)
                .chain([from])
                .collect(),
        );
        let name = layout.name();
        assert!(!s.intact, "{name}");
        assert_eq!(s.vacant, expected, "{name}");
        assert_eq!(s.defect_distance, 2, "{name}");
        assert_eq!(s.translation, None, "{name}");
        assert!(s.off_site.is_empty() && s.conflicts.is_empty(), "{name}");
        assert_eq!(s.assignment[k], Some(to), "{name}");
        assert_eq!(s.highest_vacancy_row, Some(from.row), "{name}");
        assert_eq!(
            s.vacancy_rows(),
            expected.iter().map(|x| x.row).collect::<Vec<_>>()
        );
    }
}

#[test]
fn a_grain_halfway_between_two_sites_is_off_site() {
    let lat = lattice();
    let v = Layout::Bl.vacancies();
    let sp = spec(lat, Layout::Bl);
    // along its row, from (1,4) towards the vacancy (1,5); and diagonally from (3,4) towards
    // the vacancy (2,4): both at distance R from the two sites
    for (from, to) in [
        (Site::new(1, 4), Site::new(1, 5)),
        (Site::new(3, 4), Site::new(2, 4)),
    ] {
        let mut st = lat.state(&v, RHO);
        let k = grain_on(&lat, &v, from);
        let (p, q) = (lat.position(from), lat.position(to));
        st.pos[k] = [0.5 * (p[0] + q[0]), p[1], 0.5 * (p[2] + q[2])];
        let s = snap(&sp, &st);
        assert!(!s.intact);
        assert_eq!(s.off_site.len(), 1, "{from:?}: {:?}", s.off_site);
        let o = &s.off_site[0];
        assert_eq!(o.grain, k);
        assert!(o.nearest == from || o.nearest == to, "{o:?}");
        assert!((o.distance - R).abs() < 1e-9 * R, "{o:?}");
        assert_eq!(s.assignment[k], None);
        // its site is vacant now and it fills nothing
        assert_eq!(s.vacant, sorted(v.iter().copied().chain([from]).collect()));
        assert_eq!(s.defect_distance, 1);
    }
}

#[test]
fn two_grains_on_one_site_are_a_conflict() {
    let lat = lattice();
    let v = Layout::Bl.vacancies();
    let mut st = lat.state(&v, RHO);
    let (i, j) = (
        grain_on(&lat, &v, Site::new(3, 4)),
        grain_on(&lat, &v, Site::new(3, 5)),
    );
    let p = lat.position(Site::new(3, 5));
    st.pos[i] = [p[0] - 0.1 * R, p[1], p[2]];
    let s = snap(&spec(lat, Layout::Bl), &st);
    assert!(!s.intact);
    assert_eq!(s.conflicts.len(), 1, "{:?}", s.conflicts);
    assert_eq!(s.conflicts[0].site, Site::new(3, 5));
    assert_eq!(s.conflicts[0].grains, vec![i.min(j), i.max(j)]);
    assert!(s.off_site.is_empty());
    assert!(s.vacant.contains(&Site::new(3, 4)));
}

#[test]
fn bad_input_is_refused() {
    let lat = lattice();
    let bl = Layout::Bl.vacancies();
    for tol in [0.0, -1e-4, R, 2.0 * R, f64::NAN] {
        assert!(matches!(
            StructureSpec::new(lat, &bl, tol),
            Err(StructureError::Tolerance { .. })
        ));
    }
    assert!(matches!(
        StructureSpec::new(lat, &[Site::new(7, 0)], 0.3 * R),
        Err(StructureError::SiteOutside { .. })
    ));
    assert!(matches!(
        StructureSpec::new(lat, &[Site::new(1, 1), Site::new(1, 1)], 0.3 * R),
        Err(StructureError::DuplicateSite { .. })
    ));
    let sp = spec(lat, Layout::Bl);
    let st = lat.state(&bl, RHO);
    assert!(matches!(
        match_state(&sp, &st, 0.032),
        Err(StructureError::Period { .. })
    ));
    // period 0: a non-periodic x (walled box); the built layout matches as it is
    let walled = match_state(&sp, &st, 0.0).expect("a walled box");
    assert_eq!(walled.vacant, sp.reference);
    assert!(matches!(
        match_positions(&sp, &[[0.0, f64::NAN]]),
        Err(StructureError::NonFinite { grain: 0 })
    ));
    let mut t = StructureTrack::new();
    let s = snap(&sp, &st);
    assert!(t.push(1.0, &s).is_ok());
    assert!(matches!(t.push(1.0, &s), Err(StructureError::Time { .. })));
    assert!(matches!(
        t.push(f64::INFINITY, &s),
        Err(StructureError::Time { .. })
    ));
    assert_eq!(t.snapshots, 1, "refused snapshots are not counted");
    assert!((DEFAULT_TOLERANCE_FRACTION * R - sp.tolerance).abs() < EXACT);
}

#[test]
fn the_track_ignores_short_glitches_and_dates_the_break() {
    assert_eq!(BREAK_PERSISTENCE, 3, "the pattern below is written for 3");
    let lat = lattice();
    let v = Layout::Bl.vacancies();
    let sp = spec(lat, Layout::Bl);
    let good = snap(&sp, &lat.state(&v, RHO));
    let mut broken_state = lat.state(&v, RHO);
    broken_state.pos[grain_on(&lat, &v, Site::new(3, 4))] = lat.position(Site::new(2, 4));
    let bad = snap(&sp, &broken_state);
    assert!(good.intact && !bad.intact);
    // I I B I B B I B B B I B : glitches of 1 and 2 frames, then the break at index 7
    let pattern = "IIBIBBIBBBIB";
    let mut t = StructureTrack::new();
    for (i, c) in pattern.chars().enumerate() {
        let s = if c == 'I' { &good } else { &bad };
        t.push(0.1 + 0.05 * i as f64, s)
            .unwrap_or_else(|e| panic!("{e}"));
        if i == 6 {
            assert!(t.never_broke);
            assert_eq!(
                t.survival_time,
                Some(0.1 + 0.05 * 6.0),
                "censored at the last frame"
            );
        }
    }
    let time = |i: usize| 0.1 + 0.05 * i as f64;
    assert_eq!(t.snapshots, 12);
    assert_eq!(t.intact_snapshots, 5);
    assert_eq!(t.intact_fraction, Some(5.0 / 12.0));
    assert!(!t.never_broke);
    assert_eq!(t.survival_time, Some(time(7)));
    assert_eq!(
        t.intact_intervals,
        vec![
            (time(0), time(1)),
            (time(3), time(3)),
            (time(6), time(6)),
            (time(10), time(10))
        ]
    );
    assert_eq!(t.trailing_not_intact, 1);
    assert_eq!(
        t.defect_distance,
        pattern
            .chars()
            .map(|c| if c == 'I' { 0 } else { 2 })
            .collect::<Vec<_>>()
    );
    assert_eq!(t.highest_vacancy_row[0], Some(2));
    assert_eq!(t.highest_vacancy_row[2], Some(3));
    assert_eq!(t.last_vacant, bad.vacant);
    // a trailing bad run shorter than the persistence is not a break
    let mut u = StructureTrack::new();
    for (i, s) in [&good, &good, &bad, &bad].into_iter().enumerate() {
        u.push(time(i), s).unwrap_or_else(|e| panic!("{e}"));
    }
    assert!(u.never_broke);
    assert_eq!(u.survival_time, Some(time(3)));
    // JSON round trip
    let json = serde_json::to_string(&t).unwrap_or_else(|e| panic!("{e}"));
    let back: StructureTrack = serde_json::from_str(&json).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(back, t);
}

// ---- real runs of the ordered scenes ----

/// Snapshot interval of the real runs, s.
const SNAPSHOT_INTERVAL: f64 = 0.05;

/// Load a committed ordered scene, set Gamma, build it (settle included) on one thread.
fn built(key: &str, gamma: f64) -> (StructureSpec, granular_drift::engine::Simulation, f64) {
    let rel = format!("experiments/scenes/quasi2d_ordered_{key}.toml");
    let mut scene =
        Scene::from_file(&Path::new(MANIFEST).join(&rel)).unwrap_or_else(|e| panic!("{e}"));
    granular_drift::study::claims::run::set_gamma(&mut scene, gamma);
    let valid = scene.validate(key).unwrap_or_else(|e| panic!("{e}"));
    let ls = valid.lattice().expect("a hexagonal scene");
    let sp = StructureSpec::with_default_tolerance(ls.lattice, &ls.vacancies)
        .unwrap_or_else(|e| panic!("{e}"));
    let opts = BuildOptions {
        threads: 1,
        ..Default::default()
    };
    let sim = granular_drift::build::build_valid(&valid, &opts).unwrap_or_else(|e| panic!("{e}"));
    let dt = scene.run.dt;
    (sp, sim, dt)
}

/// Run `sim` for up to `t_max` s of vibration, a snapshot every [`SNAPSHOT_INTERVAL`] (the
/// first at t = 0).
fn observe(
    sp: &StructureSpec,
    sim: &mut granular_drift::engine::Simulation,
    dt: f64,
    t_max: f64,
) -> (StructureTrack, Vec<Snapshot>) {
    let steps = (SNAPSHOT_INTERVAL / dt).round() as u64;
    let period = sp.lattice.period_x();
    let mut track = StructureTrack::new();
    let mut snaps = Vec::new();
    loop {
        let s = match_state(sp, &sim.state, period).unwrap_or_else(|e| panic!("{e}"));
        track.push(sim.time(), &s).unwrap_or_else(|e| panic!("{e}"));
        snaps.push(s);
        if sim.time() + 0.5 * dt * steps as f64 > t_max {
            break;
        }
        sim.run(steps).unwrap_or_else(|e| panic!("{e}"));
    }
    (track, snaps)
}

fn summary(name: &str, track: &StructureTrack, snaps: &[Snapshot]) {
    println!(
        "{name}: {} snapshots, intact fraction {:?}, survival {:?} s (never broke: {}), intervals {:?}, site translations {}",
        track.snapshots,
        track.intact_fraction,
        track.survival_time,
        track.never_broke,
        track.intact_intervals,
        track.site_translations
    );
    for (t, s) in track.times.iter().zip(snaps) {
        let far = s.off_site.iter().map(|o| o.distance).fold(0.0, f64::max);
        println!(
            "  t {t:.2} intact {} D {} k {:?} whole {} x {:+.4} mm z {:+.4} mm order {:.3} vacant {:?} on-site within {:.3} R, off-site {} (max {:.2} R) conflicts {}",
            s.intact,
            s.defect_distance,
            s.translation,
            s.whole_sites,
            s.x_offset * 1e3,
            s.z_offset * 1e3,
            s.x_order,
            s.vacant.iter().map(|v| (v.row, v.col)).collect::<Vec<_>>(),
            s.max_site_distance / R,
            s.off_site.len(),
            far / R,
            s.conflicts.len()
        );
    }
}

/// TL's run, s of vibration: report/packings/README.md records the double defect in the top
/// row within 1-2 s even at Gamma = 0.7.
const TL_TIME: f64 = 2.0;

#[test]
fn tl_breaks_at_gamma_1_25() {
    let (sp, mut sim, dt) = built("tl", 1.25);
    let (track, snaps) = observe(&sp, &mut sim, dt, TL_TIME);
    summary("TL at Gamma 1.25", &track, &snaps);
    let first = &snaps[0];
    assert_eq!(track.times[0], 0.0);
    assert!(first.intact, "TL intact right after the settle: {first:?}");
    assert_eq!(first.translation, Some(0));
    assert_eq!(first.whole_sites, 0);
    assert!(
        !track.never_broke,
        "TL at Gamma 1.25 still intact after {TL_TIME} s"
    );
    let last = &snaps[snaps.len() - 1];
    assert!((track.times[track.snapshots - 1] - TL_TIME).abs() < 0.5 * SNAPSHOT_INTERVAL);
    assert_eq!(
        last.highest_vacancy_row,
        Some(sp.lattice.rows - 1),
        "a vacancy in the top row at the end: {:?}",
        last.vacant
    );
}

/// BL's run, s of vibration.
const BL_TIME: f64 = 1.0;

#[test]
fn bl_holds_at_gamma_0_7() {
    let (sp, mut sim, dt) = built("bl", 0.7);
    let (track, snaps) = observe(&sp, &mut sim, dt, BL_TIME);
    summary("BL at Gamma 0.7", &track, &snaps);
    assert!((track.times[track.snapshots - 1] - BL_TIME).abs() < 0.5 * SNAPSHOT_INTERVAL);
    assert_eq!(
        track.intact_fraction,
        Some(1.0),
        "BL intact at every snapshot"
    );
    assert!(track.never_broke);
    // a drift of a tenth of a millimetre is far from a whole site (4 mm)
    assert!(snaps
        .iter()
        .all(|s| s.translation == Some(0) && s.whole_sites == 0));
    assert_eq!(track.site_translations, 0);
}

/// Vibrated steps of the probe-digest test (0.3 s at the scenes' dt: BL breaks at Gamma 1.25
/// within about 0.1 s, so the probe sees intact and broken snapshots).
const DIGEST_TIME: f64 = 0.3;

#[test]
fn the_probe_leaves_the_state_digest_unchanged() {
    use granular_drift::observe::structure::StructureProbe;
    use granular_drift::observe::{self, Observer};
    let (sp, mut plain, dt) = built("bl", 1.25);
    let (_, mut probed, _) = built("bl", 1.25);
    assert_eq!(plain.state.digest(), probed.state.digest(), "same build");
    let steps = (DIGEST_TIME / dt).round() as u64;
    let every = (SNAPSHOT_INTERVAL / dt).round() as u64;
    let mut none: [&mut dyn Observer; 0] = [];
    observe::drive(&mut plain, steps, &mut none).unwrap_or_else(|e| panic!("{e}"));
    let mut probe = StructureProbe::start(&probed, sp, every).unwrap_or_else(|e| panic!("{e}"));
    observe::drive(&mut probed, steps, &mut [&mut probe]).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(plain.state.digest(), probed.state.digest());
    let rec = probe.finish().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(rec.track.snapshots as u64, steps / every + 1);
    assert!(
        !rec.track.never_broke,
        "the probe saw BL break at Gamma 1.25"
    );
}
