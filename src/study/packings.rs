//! Drawings of the ordered quasi-2D packings (paper Fig. 1b-g): for every layout, the initial
//! lattice and the state after the builder's settling, as circles in the x-z plane with the
//! vacant sites marked (`draw_packings` writes them into `report/packings/`): `layouts.png`
//! (the six initial lattices, like Fig. 1), `settled.png` (the six settled states),
//! `<layout>.png` (initial and settled side by side) and `settled.json` (per layout: grains,
//! the largest displacement from the lattice site after settling, and the sites empty after
//! settling, a grain counting as on a site within [`ON_SITE_TOLERANCE`] radii).

use crate::build::{initial_state, BuildOptions};
use crate::model::lattice::{Lattice, Layout, Site};
use crate::model::state::State;
use crate::scene::Scene;
use crate::study::error::StudyError;
use crate::util::plot::{palette, save_panels_png, Figure, Series};
use std::path::{Path, PathBuf};

/// A grain is on a site when its centre is within this many radii of it (x modulo the period).
pub const ON_SITE_TOLERANCE: f64 = 0.25;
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
pub fn panel(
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
pub fn empty_sites(lat: &Lattice, st: &State) -> (Vec<Site>, f64) {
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

/// Sites as `[[row, col], ...]`.
pub fn fmt_sites(v: &[Site]) -> String {
    let s: Vec<String> = v
        .iter()
        .map(|s| format!("[{}, {}]", s.row, s.col))
        .collect();
    format!("[{}]", s.join(", "))
}

/// One drawn layout.
#[derive(Debug, Clone)]
pub struct DrawnLayout {
    /// The layout's name (`FC`, `SD`, ...).
    pub name: &'static str,
    /// Grains of the lattice.
    pub grains: usize,
    /// The vacant sites of the layout.
    pub vacancies: Vec<Site>,
    /// Sites with no grain on them after settling.
    pub empty_after_settling: Vec<Site>,
    /// Largest distance of a grain from its nearest site after settling, over the radius.
    pub max_distance_over_r: f64,
    /// Settling time of the scene, s.
    pub settle_time: f64,
    /// The grain that breaks the mirror symmetry, if the layout has one.
    pub symmetry_breaking_grain: Option<Site>,
    /// Wall time of the build (lattice and settling), s.
    pub build_seconds: f64,
}

impl DrawnLayout {
    /// The console line of the layout.
    pub fn line(&self) -> String {
        format!(
            "{}: {} grains, vacancies {}, empty after settling {}, max distance from a site {:.3} R ({:.1} s)",
            self.name,
            self.grains,
            fmt_sites(&self.vacancies),
            fmt_sites(&self.empty_after_settling),
            self.max_distance_over_r,
            self.build_seconds
        )
    }

    /// The layout's entry of `settled.json` (one line).
    pub fn json(&self) -> String {
        format!(
            "  {{\"layout\": \"{}\", \"grains\": {}, \"vacancies\": {}, \"settle_time\": {}, \"empty_after_settling\": {}, \"max_distance_from_site_over_r\": {:.4}, \"symmetry_breaking_grain\": {}}}",
            self.name,
            self.grains,
            fmt_sites(&self.vacancies),
            self.settle_time,
            fmt_sites(&self.empty_after_settling),
            self.max_distance_over_r,
            self.symmetry_breaking_grain
                .map_or("null".to_string(), |s| format!("[{}, {}]", s.row, s.col))
        )
    }
}

/// The directory the drawings go to, under the crate root `root`.
pub const PACKINGS_DIR: &str = "report/packings";

/// Draw every layout of `<root>/experiments/scenes/quasi2d_ordered_<layout>.toml` into
/// `<root>/report/packings/`; returns the layouts drawn and the output directory.
pub fn draw_packings(root: &Path) -> Result<(Vec<DrawnLayout>, PathBuf), StudyError> {
    let out = root.join(PACKINGS_DIR);
    std::fs::create_dir_all(&out).map_err(|e| StudyError::io("create", &out, e))?;
    let mut initial_panels = Vec::new();
    let mut settled_panels = Vec::new();
    let mut drawn = Vec::new();
    for layout in Layout::ALL {
        let key = layout.key().to_string();
        let rel = format!("experiments/scenes/quasi2d_ordered_{key}.toml");
        let path = root.join(&rel);
        let scene = Scene::from_file(&path)?;
        let valid = scene.validate(&rel)?;
        let spec = valid
            .lattice()
            .ok_or_else(|| StudyError::invalid(&rel, "not a hexagonal scene"))?
            .clone();
        let lat = spec.lattice;
        let st0 = spec.state(scene.grains.density);
        let t0 = std::time::Instant::now();
        let opts = BuildOptions {
            threads: 1,
            base_dir: path.parent().map(Path::to_path_buf),
            ..BuildOptions::default()
        };
        let st1 = initial_state(&valid, &opts)?;
        let secs = t0.elapsed().as_secs_f64();
        let hot = layout.symmetry_breaking_grain();
        let settle = match &scene.particles {
            crate::scene::ParticlesSpec::Hexagonal(h) => h.settle_time,
            _ => 0.0,
        };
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
        drawn.push(DrawnLayout {
            name: layout.name(),
            grains: st0.len(),
            vacancies: spec.vacancies.clone(),
            empty_after_settling: empty,
            max_distance_over_r: worst / lat.radius,
            settle_time: settle,
            symmetry_breaking_grain: hot,
            build_seconds: secs,
        });
        initial_panels.push(a);
        settled_panels.push(b);
    }
    save_panels_png(&initial_panels, 3, &out.join("layouts.png"), 1860, 1340)?;
    save_panels_png(&settled_panels, 3, &out.join("settled.png"), 1860, 1340)?;
    let json: Vec<String> = drawn.iter().map(DrawnLayout::json).collect();
    crate::util::fs::write_atomic(
        &out.join("settled.json"),
        format!("[\n{}\n]\n", json.join(",\n")).as_bytes(),
    )?;
    Ok((drawn, out))
}
