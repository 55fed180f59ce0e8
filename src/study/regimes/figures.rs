//! The map's figures, in the project's plot style ([`crate::util::plot`]):
//!
//! * [`phase_figure`]: one variant's phase diagram. `Gamma` on a log axis; one horizontal band
//!   per regime (1: random packings fluid, 2: random packings drifting, then one band per
//!   reading: ordered layouts intact; the top band: the paper's nominal values, its
//!   sign changes "with fixed structure" at `0.8 <= Gamma <= 1.05`, ordered structure destroyed
//!   at `Gamma ~ 3`, fluid at `Gamma > 10`, with thin vertical guides at those values). In a
//!   band, a large dot is a clear yes, a medium dot a majority yes the seeds do not make clear,
//!   a small grey dot a no; the boundary's interval is the bar above the dots, its estimate the
//!   black dot on it; a red dot below a band marks a grid point where a run stopped on the
//!   overlap guard.
//! * [`shift_figure`]: every boundary against the factor of each group of variants, one panel
//!   per group, the paper's map at the paper's value; bars are the intervals. A boundary beyond
//!   the grid is drawn just outside the grid's end, with its bar from the interval's end.

use super::map::VariantMap;
use super::rules::{Boundary, Clarity, Edge, Vote};
use super::variants::{Variant, GROUPS};
use crate::util::plot::{palette, Figure, Series};
use plotters::style::RGBColor;

/// The paper's nominal values drawn on the phase diagram.
pub const PAPER_ZOOM: (f64, f64) = (0.8, 1.05);
/// "moderate vibrations destroy the asymmetric configuration": `<V>` vanishes at `Gamma ~ 3`.
pub const PAPER_ORDERED_DESTROYED: f64 = 3.0;
/// "the system fluidizes (typically Gamma > 10)".
pub const PAPER_FLUID: f64 = 10.0;

/// The fraction of the plot's height one legend line takes in the paper's phase diagram
/// (about 28 px of the 850 px plot of a 1000 px tall figure), and the legend box's margins.
const LEGEND_LINE_FRACTION: f64 = 0.034;
const LEGEND_MARGIN_FRACTION: f64 = 0.03;

/// The fraction of a boundary-shift panel's height kept above the data for its legend.
const SHIFT_LEGEND_FRACTION: f64 = 0.42;

/// The paper's phase diagram's size in pixels (tall enough for its legend under the bands).
pub const PHASE_FIGURE_SIZE: (u32, u32) = (1300, 1000);

const GREY: RGBColor = RGBColor(150, 150, 150);
const RED: RGBColor = RGBColor(200, 30, 30);
const BLACK: RGBColor = RGBColor(0, 0, 0);

/// A band of the phase diagram: its label, colour and the votes of its points with its
/// boundary.
struct Band {
    label: String,
    votes: Vec<Vote>,
    boundary: Option<Boundary>,
    stopped: Vec<f64>,
}

fn grid_range(map: &VariantMap) -> (f64, f64) {
    let lo = map
        .points
        .iter()
        .map(|p| p.gamma)
        .fold(f64::INFINITY, f64::min);
    let hi = map.points.iter().map(|p| p.gamma).fold(0.0, f64::max);
    if lo.is_finite() && hi > 0.0 {
        (lo, hi)
    } else {
        (0.5, 45.0)
    }
}

fn bands(map: &VariantMap) -> Vec<Band> {
    let pts = |family: &dyn Fn(&super::map::MapPoint) -> bool| -> Vec<&super::map::MapPoint> {
        map.points.iter().filter(|p| family(p)).collect()
    };
    let random = pts(&|p| p.reading.is_none());
    let stopped = |ps: &[&super::map::MapPoint]| -> Vec<f64> {
        ps.iter()
            .filter(|p| p.stopped > 0)
            .map(|p| p.gamma)
            .collect()
    };
    let mut out = vec![
        Band {
            label: "1: random packings fluid".into(),
            votes: random.iter().map(|p| p.fluid).collect(),
            // Gamma_f is the upper edge of "not fluid": the same place
            boundary: map.gamma_f,
            stopped: stopped(&random),
        },
        Band {
            label: "2: random packings drift".into(),
            votes: random.iter().map(|p| p.drift).collect(),
            boundary: map.gamma_d,
            stopped: stopped(&random),
        },
    ];
    // the readings' asymmetric layouts pooled (Gamma_s), then every symmetric layout alone
    let symmetric = map
        .gamma_s_family
        .iter()
        .filter(|b| !b.pooled.iter().any(|p| super::map::asymmetric(p)));
    for b in map.gamma_s.iter().chain(symmetric) {
        let ps = pts(&|p| match &p.reading {
            Some(r) => *r == b.of || p.family == b.of,
            None => false,
        });
        let ps: Vec<&super::map::MapPoint> = ps
            .into_iter()
            .filter(|p| b.pooled.contains(&p.packing))
            .collect();
        let what = if b.pooled.len() > 1 {
            format!("{} {}", b.of, b.pooled.join("+"))
        } else {
            b.of.clone()
        };
        out.push(Band {
            label: format!("{}: intact, {what}", out.len() + 1),
            votes: b.votes.clone(),
            boundary: Some(b.boundary),
            stopped: stopped(&ps),
        });
    }
    out
}

/// A two-point line.
fn segment(a: (f64, f64), b: (f64, f64), color: RGBColor, width: u32) -> Series {
    Series::line("", vec![a, b])
        .with_color(color)
        .with_size(width)
}

/// The boundary's interval as drawn: `(lo, hi)` with open ends at the grid's ends / 1.25.
fn drawn_interval(b: &Boundary, grid: (f64, f64)) -> Option<(f64, f64)> {
    if b.edge == Edge::NoData {
        return None;
    }
    Some((b.lo.unwrap_or(grid.0 / 1.25), b.hi.unwrap_or(grid.1 * 1.25)))
}

/// Where a boundary's estimate is drawn: the estimate, or just outside the grid's end.
fn drawn_estimate(b: &Boundary, grid: (f64, f64)) -> Option<f64> {
    match b.edge {
        Edge::Inside => b.estimate,
        Edge::Below => Some(grid.0 / 1.15),
        Edge::Above => Some(grid.1 * 1.15),
        Edge::NoData => None,
    }
}

/// One variant's phase diagram (module doc); with `legend`, room below the bands for it (drawn
/// at [`PHASE_FIGURE_SIZE`]), without (the panels of every variant), no legend.
pub fn phase_figure(map: &VariantMap, title: &str, legend: bool) -> Figure {
    let grid = grid_range(map);
    let bands = bands(map);
    let top = bands.len() as f64 + 1.0;
    let xr = (grid.0 / 1.6, grid.1 * 1.6);
    let mut fig = Figure::new(
        title,
        "Gamma",
        format!(
            "band (1..{}: regimes, {}: paper)",
            bands.len(),
            bands.len() + 1
        ),
    )
    .log_axes(true, false);
    fig.x_range = Some(xr);
    // room below the bands for the legend (one line per band, the bar, the guard, the paper):
    // the legend's fraction f of the plot's height below a span of `top + 0.2` bands
    let f = (LEGEND_LINE_FRACTION * (bands.len() as f64 + 3.0) + LEGEND_MARGIN_FRACTION).min(0.6);
    let legend_room = if legend {
        f * (top + 0.2) / (1.0 - f)
    } else {
        0.0
    };
    fig.y_range = Some((0.4 - legend_room, top + 0.6));
    fig.legend = plotters::prelude::SeriesLabelPosition::LowerRight;
    for g in [
        PAPER_ZOOM.0,
        PAPER_ZOOM.1,
        PAPER_ORDERED_DESTROYED,
        PAPER_FLUID,
    ] {
        fig.series.push(segment((g, 0.5), (g, top + 0.4), GREY, 1));
    }
    let mut labelled_interval = false;
    let mut labelled_stop = false;
    for (i, b) in bands.iter().enumerate() {
        let y = i as f64 + 1.0;
        let c = palette(i);
        let light = RGBColor(
            ((c.0 as u16 + 2 * 255) / 3) as u8,
            ((c.1 as u16 + 2 * 255) / 3) as u8,
            ((c.2 as u16 + 2 * 255) / 3) as u8,
        );
        let at = |f: &dyn Fn(&Vote) -> bool| -> Vec<(f64, f64)> {
            b.votes
                .iter()
                .filter(|v| v.n > 0 && f(v))
                .map(|v| (v.gamma, y))
                .collect()
        };
        fig.series.push(
            Series::scatter(b.label.clone(), at(&|v| v.clarity() == Clarity::ClearYes))
                .with_color(c)
                .with_size(6),
        );
        fig.series.push(
            Series::scatter(
                "",
                at(&|v| v.majority() && v.clarity() != Clarity::ClearYes),
            )
            .with_color(light)
            .with_size(5),
        );
        fig.series.push(
            Series::scatter("", at(&|v| !v.majority()))
                .with_color(GREY)
                .with_size(2),
        );
        if let Some(bd) = &b.boundary {
            if let (Some((lo, hi)), Some(e)) = (drawn_interval(bd, grid), drawn_estimate(bd, grid))
            {
                let mut s = segment((lo, y + 0.28), (hi, y + 0.28), c, 4);
                if !labelled_interval {
                    s.label = "boundary interval (bar), estimate (black)".into();
                    labelled_interval = true;
                }
                fig.series.push(s);
                fig.series.push(
                    Series::scatter("", vec![(e, y + 0.28)])
                        .with_color(BLACK)
                        .with_size(4),
                );
            }
        }
        if !b.stopped.is_empty() {
            let mut s = Series::scatter("", b.stopped.iter().map(|&g| (g, y - 0.3)).collect())
                .with_color(RED)
                .with_size(4);
            if !labelled_stop {
                s.label = "a run stopped on the overlap guard".into();
                labelled_stop = true;
            }
            fig.series.push(s);
        }
    }
    // the paper's band
    let p = palette(6);
    let mut zoom = segment((PAPER_ZOOM.0, top), (PAPER_ZOOM.1, top), p, 8);
    zoom.label = format!(
        "{}: paper: sign changes 0.8-1.05, ordered destroyed ~3, fluid > 10",
        bands.len() + 1
    );
    fig.series.push(zoom);
    fig.series.push(
        Series::scatter("", vec![(PAPER_ORDERED_DESTROYED, top)])
            .with_color(p)
            .with_size(6),
    );
    fig.series
        .push(segment((PAPER_FLUID, top), (xr.1, top), p, 8));
    if !legend {
        for s in &mut fig.series {
            s.label.clear();
        }
    }
    fig
}

/// The boundaries of one map as `(name, boundary)`: `Gamma_s` per reading (asymmetric layouts
/// pooled) and per symmetric layout, `Gamma_d`, `Gamma_f`.
pub fn boundaries(map: &VariantMap) -> Vec<(String, Boundary)> {
    let mut out: Vec<(String, Boundary)> = map
        .gamma_s
        .iter()
        .map(|b| {
            (
                format!("Gamma_s {} {}", b.of, b.pooled.join("+")),
                b.boundary,
            )
        })
        .collect();
    out.extend(
        map.gamma_s_family
            .iter()
            .filter(|b| !b.pooled.iter().any(|p| super::map::asymmetric(p)))
            .map(|b| (format!("Gamma_s {}", b.of), b.boundary)),
    );
    if let Some(b) = map.gamma_d {
        out.push(("Gamma_d".into(), b));
    }
    if let Some(b) = map.gamma_f {
        out.push(("Gamma_f".into(), b));
    }
    out
}

/// Every boundary against each group's factor (module doc); `maps` holds the variants' maps,
/// `paper` the paper's. Panels in the order of [`GROUPS`] (the paper's own group left out).
pub fn shift_figure(maps: &[(Variant, &VariantMap)], paper: &VariantMap) -> Vec<Figure> {
    let names: Vec<String> = boundaries(paper).into_iter().map(|b| b.0).collect();
    let grid = grid_range(paper);
    let mut figs = Vec::new();
    for (group, paper_value, axis) in GROUPS.iter().filter(|g| g.0 != "paper") {
        let mut members: Vec<(f64, &VariantMap)> = vec![(*paper_value, paper)];
        members.extend(
            maps.iter()
                .filter(|(v, _)| v.group == *group)
                .map(|(v, m)| (v.factor, *m)),
        );
        if members.len() < 2 {
            continue;
        }
        let xs: Vec<f64> = members.iter().map(|m| m.0).collect();
        let (xmin, xmax) = xs
            .iter()
            .fold((f64::INFINITY, 0f64), |a, &x| (a.0.min(x), a.1.max(x)));
        let log_x = xmin > 0.0 && xmax / xmin >= 10.0;
        let mut fig = Figure::new(*group, *axis, "boundary Gamma").log_axes(log_x, true);
        // the data's decades below, room for the legend (upper right) above them
        let (lo, hi) = (grid.0 / 1.6, grid.1 * 1.6);
        let room = (hi / lo).powf(SHIFT_LEGEND_FRACTION / (1.0 - SHIFT_LEGEND_FRACTION));
        fig.y_range = Some((lo, hi * room));
        fig.x_range = Some(if log_x {
            (xmin / 2.0, xmax * 2.0)
        } else {
            let pad = ((xmax - xmin) * 0.15).max(0.05 * xmax.abs().max(1e-3));
            (xmin - pad, xmax + pad)
        });
        for (k, name) in names.iter().enumerate() {
            let c = palette(k);
            let shift = |x: f64| {
                let d = (k as f64 - (names.len() as f64 - 1.0) / 2.0) * 0.04;
                if log_x {
                    x * (1.0 + d)
                } else {
                    x + d * (xmax - xmin).max(1e-3)
                }
            };
            let mut pts = Vec::new();
            for (x, m) in &members {
                let Some((_, b)) = boundaries(m).into_iter().find(|b| b.0 == *name) else {
                    continue;
                };
                let (Some(e), Some((lo, hi))) =
                    (drawn_estimate(&b, grid), drawn_interval(&b, grid))
                else {
                    continue;
                };
                pts.push((shift(*x), e));
                fig.series
                    .push(segment((shift(*x), lo), (shift(*x), hi), c, 2));
            }
            fig.series.push(
                Series::scatter(name.clone(), pts)
                    .with_color(c)
                    .with_size(5),
            );
        }
        figs.push(fig);
    }
    figs
}
