//! Draw the ordered quasi-2D packings (paper Fig. 1b-g): for every layout, the initial lattice
//! and the state after the builder's settling, as circles in the x-z plane with the vacant sites
//! marked, into `report/packings/`.
//!
//! Usage: `draw_packings [--root DIR]` (DIR: the crate root, default `.`). Writes
//! `report/packings/layouts.png` (the six initial lattices, like Fig. 1), `settled.png` (the six
//! settled states), `<layout>.png` (initial and settled side by side) and `settled.json` (per
//! layout: grains, the largest displacement from the lattice site after settling, and the sites
//! empty after settling, a grain counting as on a site within [`ON_SITE_TOLERANCE`] radii).

use granular_drift::build::{initial_state, BuildOptions};
use granular_drift::model::lattice::{Lattice, Layout, Site};
use granular_drift::model::state::State;
use granular_drift::scene::Scene;
use granular_drift::util::plot::{palette, save_panels_png, Figure, Series};
use std::path::{Path, PathBuf};

/// A grain is on a site when its centre is within this many radii of it (x modulo the period).
const ON_SITE_TOLERANCE: f64 = 0.25;
/// Points per drawn circle.
const CIRCLE_POINTS: usize = 49;
/// Metres to millimetres.
const MM: f64 = 1e3;

/// A circle of centre `c` and radius `r` as a closed polyline, clipped to `x in [lo, hi]`
/// (points outside become NaN, which breaks the line: plotters would clamp them to the edge).
fn circle(c: (f64, f64), r: f64, (lo, hi): (f64, f64)) -> Vec<(f64, f64)> {
    (0..CIRCLE_POINTS)
        .map(|k| {
            let t = 2.0 * std::f64::consts::PI * k as f64 / (CIRCLE_POINTS - 1) as f64;
            let x = c.0 + r * t.cos();
            if (lo..=hi).contains(&x) {
                (x, c.1 + r * t.sin())
            } else {
                (f64::NAN, f64::NAN)
            }
        })
        .collect()
}

/// One panel: grains of `st` as circles (periodic images drawn at the cell edges), vacant sites
/// of the lattice as vermillion rings with a cross, the symmetry-breaking grain in orange.
fn panel(
    title: &str,
    lat: &Lattice,
    st: &State,
    vacant: &[Site],
    highlight: Option<Site>,
) -> Figure {
    let r = lat.radius * MM;
    let l = lat.period_x() * MM;
    let x0 = lat.x_lo * MM;
    let grain_color = palette(0);
    let hot = palette(4);
    let vac_color = palette(1);
    let mut fig = Figure::new(title, "x (mm)", "z (mm)");
    fig.x_range = Some((x0, x0 + l));
    fig.y_range = Some((lat.floor * MM - 1.0, lat.floor * MM + 40.0));
    fig.h_lines = vec![lat.floor * MM];
    let hl = highlight.map(|s| lat.position(s));
    let mut first = [true; 3];
    for k in 0..st.len() {
        let (x, z) = (st.pos[k][0] * MM, st.pos[k][2] * MM);
        let is_hot = hl.is_some_and(|p| {
            let mut dx = st.pos[k][0] - p[0];
            dx -= lat.period_x() * (dx / lat.period_x()).round();
            (dx * dx + (st.pos[k][2] - p[2]).powi(2)).sqrt() < ON_SITE_TOLERANCE * lat.radius
        });
        let (color, idx, label) = if is_hot {
            (hot, 1, "symmetry-breaking grain")
        } else {
            (grain_color, 0, "grain")
        };
        for shift in [-l, 0.0, l] {
            let cx = x + shift;
            if cx + r < x0 || cx - r > x0 + l {
                continue;
            }
            let lab = if first[idx] && shift == 0.0 {
                first[idx] = false;
                label
            } else {
                ""
            };
            fig.series
                .push(Series::line(lab, circle((cx, z), r * 0.97, (x0, x0 + l))).with_color(color));
            if (x0..=x0 + l).contains(&cx) {
                fig.series.push(
                    Series::scatter("", vec![(cx, z)])
                        .with_color(color)
                        .with_size(2),
                );
            }
        }
    }
    for &s in vacant {
        let p = lat.position(s);
        let (x, z) = (p[0] * MM, p[2] * MM);
        for shift in [-l, 0.0, l] {
            let cx = x + shift;
            if cx + r < x0 || cx - r > x0 + l {
                continue;
            }
            let lab = if first[2] && shift == 0.0 {
                first[2] = false;
                "vacant site"
            } else {
                ""
            };
            let c = vac_color;
            fig.series.push(
                Series::line(lab, circle((cx, z), r * 0.9, (x0, x0 + l)))
                    .with_color(c)
                    .with_size(1),
            );
            let d = r * 0.5;
            if !(x0..=x0 + l).contains(&cx) {
                continue;
            }
            fig.series.push(
                Series::line("", vec![(cx - d, z - d), (cx + d, z + d)])
                    .with_color(c)
                    .with_size(1),
            );
            fig.series.push(
                Series::line("", vec![(cx - d, z + d), (cx + d, z - d)])
                    .with_color(c)
                    .with_size(1),
            );
        }
    }
    fig
}

/// Sites of `lat` with no grain of `st` within the tolerance, and the largest distance of a
/// grain from its nearest site (m).
fn empty_sites(lat: &Lattice, st: &State) -> (Vec<Site>, f64) {
    let tol = ON_SITE_TOLERANCE * lat.radius;
    let mut taken = Vec::new();
    let mut worst: f64 = 0.0;
    for k in 0..st.len() {
        // nearest site by brute force (63 sites)
        let mut best = (f64::INFINITY, None);
        for s in lat.sites() {
            let p = lat.position(s);
            let mut dx = st.pos[k][0] - p[0];
            dx -= lat.period_x() * (dx / lat.period_x()).round();
            let d = (dx * dx + (st.pos[k][2] - p[2]).powi(2)).sqrt();
            if d < best.0 {
                best = (d, Some(s));
            }
        }
        worst = worst.max(best.0);
        if best.0 <= tol {
            taken.extend(best.1);
        }
    }
    let empty = lat
        .sites()
        .into_iter()
        .filter(|s| !taken.contains(s))
        .collect();
    (empty, worst)
}

fn fmt_sites(v: &[Site]) -> String {
    let s: Vec<String> = v
        .iter()
        .map(|s| format!("[{}, {}]", s.row, s.col))
        .collect();
    format!("[{}]", s.join(", "))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let root = match args.iter().position(|a| a == "--root") {
        Some(i) => PathBuf::from(args.get(i + 1).ok_or("--root needs a directory")?),
        None => PathBuf::from("."),
    };
    let out = root.join("report/packings");
    std::fs::create_dir_all(&out)?;
    let mut initial_panels = Vec::new();
    let mut settled_panels = Vec::new();
    let mut json = Vec::new();
    for layout in Layout::ALL {
        let key = layout.key().to_string();
        let rel = format!("experiments/scenes/quasi2d_ordered_{key}.toml");
        let path = root.join(&rel);
        let scene = Scene::from_file(&path)?.validate(&rel)?;
        let spec = scene.lattice().ok_or("not a hexagonal scene")?;
        let lat = spec.lattice;
        let st0 = spec.state(scene.density());
        let t0 = std::time::Instant::now();
        let opts = BuildOptions {
            threads: 1,
            base_dir: path.parent().map(Path::to_path_buf),
            ..BuildOptions::default()
        };
        let st1 = initial_state(&scene, &opts)?;
        let secs = t0.elapsed().as_secs_f64();
        let hot = layout.symmetry_breaking_grain();
        let settle = scene.settle().map_or(0.0, |s| s.time);
        let a = panel(
            &format!("{} initial ({} grains)", layout.name(), st0.len()),
            &lat,
            &st0,
            &spec.vacancies,
            hot,
        );
        let (empty, worst) = empty_sites(&lat, &st1);
        let b = panel(
            &format!("{} after {settle} s settling", layout.name()),
            &lat,
            &st1,
            &empty,
            hot,
        );
        save_panels_png(
            &[a.clone(), b.clone()],
            2,
            &out.join(format!("{key}.png")),
            1240,
            670,
        )?;
        println!(
            "{}: {} grains, vacancies {}, empty after settling {}, max distance from a site {:.3} R ({secs:.1} s)",
            layout.name(),
            st0.len(),
            fmt_sites(&spec.vacancies),
            fmt_sites(&empty),
            worst / lat.radius
        );
        json.push(format!(
            "  {{\"layout\": \"{}\", \"grains\": {}, \"vacancies\": {}, \"settle_time\": {settle}, \"empty_after_settling\": {}, \"max_distance_from_site_over_r\": {:.4}, \"symmetry_breaking_grain\": {}}}",
            layout.name(),
            st0.len(),
            fmt_sites(&spec.vacancies),
            fmt_sites(&empty),
            worst / lat.radius,
            hot.map_or("null".to_string(), |s| format!("[{}, {}]", s.row, s.col))
        ));
        initial_panels.push(a);
        settled_panels.push(b);
    }
    save_panels_png(&initial_panels, 3, &out.join("layouts.png"), 1860, 1340)?;
    save_panels_png(&settled_panels, 3, &out.join("settled.png"), 1860, 1340)?;
    std::fs::write(
        out.join("settled.json"),
        format!("[\n{}\n]\n", json.join(",\n")),
    )?;
    println!("wrote {}", out.display());
    Ok(())
}
