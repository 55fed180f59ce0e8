//! One house style for every figure of the project (plotters, PNG, no system libraries).
//!
//! The font is DejaVu Sans, bundled in `src/util/plot/DejaVuSans.ttf` (licence in
//! `src/util/plot/DejaVuSans-LICENSE.txt`) and registered with plotters' `ab_glyph` backend under the
//! family name `sans-serif` the first time a figure is drawn, so rendering text needs no
//! fontconfig/freetype on the machine.
//!
//! Usage: build a [`Figure`] (title, axis labels, optional log axes and ranges) holding
//! [`Series`] (line, scatter or both, optional vertical error bars, optional explicit colour),
//! then [`save_png`] it, or lay several figures out as panels with [`save_panels_png`].

use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

/// The bundled font (DejaVu Sans, Bitstream Vera licence).
static FONT_BYTES: &[u8] = include_bytes!("plot/DejaVuSans.ttf");
/// The family name under which the bundled font is registered.
pub const FONT_FAMILY: &str = "sans-serif";
static REGISTER: Once = Once::new();

/// Register the bundled font with plotters (idempotent; called by every drawing function).
pub fn ensure_font() {
    REGISTER.call_once(|| {
        // The bytes are a valid TTF shipped with the crate; failure would be a packaging bug.
        plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT_BYTES)
            .map_err(|_| "invalid bundled font")
            .expect("bundled DejaVuSans.ttf must parse");
    });
}

/// The house colour cycle (colour-blind friendly, Okabe–Ito order).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),   // blue
    RGBColor(213, 94, 0),    // vermillion
    RGBColor(0, 158, 115),   // bluish green
    RGBColor(204, 121, 167), // reddish purple
    RGBColor(230, 159, 0),   // orange
    RGBColor(86, 180, 233),  // sky blue
    RGBColor(0, 0, 0),       // black
    RGBColor(240, 228, 66),  // yellow
];

/// Colour number `i` of the house cycle.
pub fn palette(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// Connected line.
    Line,
    /// Filled circles.
    Scatter,
    /// Line with circles at the points.
    LineScatter,
}

/// One data series.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label (empty: not shown in the legend).
    pub label: String,
    /// `(x, y)` points; non-finite points are skipped (and break a line).
    pub points: Vec<(f64, f64)>,
    /// Optional symmetric vertical error bars, one per point.
    pub y_err: Option<Vec<f64>>,
    /// How to draw it.
    pub mark: Mark,
    /// Explicit colour; `None` takes the next colour of [`PALETTE`].
    pub color: Option<RGBColor>,
    /// Line width / marker radius in pixels.
    pub size: u32,
}

impl Series {
    /// A line series.
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            y_err: None,
            mark: Mark::Line,
            color: None,
            size: 2,
        }
    }

    /// A scatter series.
    pub fn scatter(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            mark: Mark::Scatter,
            size: 3,
            ..Self::line(label, points)
        }
    }

    /// A line with point markers.
    pub fn line_scatter(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            mark: Mark::LineScatter,
            size: 2,
            ..Self::line(label, points)
        }
    }

    /// Attach symmetric vertical error bars (same length as `points`).
    pub fn with_y_err(mut self, err: Vec<f64>) -> Self {
        self.y_err = Some(err);
        self
    }

    /// Use an explicit colour.
    pub fn with_color(mut self, c: RGBColor) -> Self {
        self.color = Some(c);
        self
    }

    /// Set the line width / marker radius.
    pub fn with_size(mut self, s: u32) -> Self {
        self.size = s;
        self
    }
}

/// A single chart.
#[derive(Debug, Clone)]
pub struct Figure {
    /// Title above the chart (may be empty).
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// Logarithmic x axis (non-positive x are skipped).
    pub log_x: bool,
    /// Logarithmic y axis (non-positive y are skipped).
    pub log_y: bool,
    /// Explicit x range; `None` fits the data.
    pub x_range: Option<(f64, f64)>,
    /// Explicit y range; `None` fits the data (with 5 % margins).
    pub y_range: Option<(f64, f64)>,
    /// Horizontal reference lines (dashed grey), e.g. `y = 0` or a tolerance.
    pub h_lines: Vec<f64>,
    /// The data.
    pub series: Vec<Series>,
    /// Where the legend goes.
    pub legend: SeriesLabelPosition,
}

impl Figure {
    /// An empty linear-axes figure.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            log_x: false,
            log_y: false,
            x_range: None,
            y_range: None,
            h_lines: Vec::new(),
            series: Vec::new(),
            legend: SeriesLabelPosition::UpperRight,
        }
    }

    /// Add a series.
    pub fn with(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }

    /// Set log axes.
    pub fn log_axes(mut self, log_x: bool, log_y: bool) -> Self {
        self.log_x = log_x;
        self.log_y = log_y;
        self
    }
}

/// Plotting failure (the backend's error rendered as text, with the file concerned).
#[derive(Debug, thiserror::Error)]
#[error("cannot draw figure `{path}`: {message}")]
pub struct PlotError {
    /// Output file.
    pub path: String,
    /// What went wrong.
    pub message: String,
}

fn perr<E: std::fmt::Display>(path: &Path) -> impl Fn(E) -> PlotError + '_ {
    move |e| PlotError {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

fn usable(fig: &Figure, x: f64, y: f64) -> bool {
    x.is_finite() && y.is_finite() && (!fig.log_x || x > 0.0) && (!fig.log_y || y > 0.0)
}

fn data_range(fig: &Figure, axis_y: bool) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for s in &fig.series {
        for (i, &(x, y)) in s.points.iter().enumerate() {
            if !usable(fig, x, y) {
                continue;
            }
            let (a, b) = if axis_y {
                let e = s
                    .y_err
                    .as_ref()
                    .and_then(|e| e.get(i).copied())
                    .filter(|e| e.is_finite())
                    .unwrap_or(0.0);
                let a = if fig.log_y && y - e <= 0.0 { y } else { y - e };
                (a, y + e)
            } else {
                (x, x)
            };
            lo = lo.min(a);
            hi = hi.max(b);
        }
    }
    if axis_y {
        for &h in &fig.h_lines {
            if h.is_finite() && (!fig.log_y || h > 0.0) {
                lo = lo.min(h);
                hi = hi.max(h);
            }
        }
    }
    if !lo.is_finite() {
        return if (axis_y && fig.log_y) || (!axis_y && fig.log_x) {
            (1.0, 10.0)
        } else {
            (0.0, 1.0)
        };
    }
    let log = if axis_y { fig.log_y } else { fig.log_x };
    if log {
        let (l, h) = (lo.log10(), hi.log10());
        let pad = ((h - l) * 0.05).max(0.05);
        (10f64.powf(l - pad), 10f64.powf(h + pad))
    } else if hi > lo {
        let pad = if axis_y { (hi - lo) * 0.05 } else { 0.0 };
        (lo - pad, hi + pad)
    } else {
        (lo - 0.5 - lo.abs() * 0.05, hi + 0.5 + hi.abs() * 0.05)
    }
}

fn draw_chart<X, Y>(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    fig: &Figure,
    xr: X,
    yr: Y,
) -> Result<(), String>
where
    X: plotters::coord::ranged1d::AsRangedCoord<Value = f64>,
    Y: plotters::coord::ranged1d::AsRangedCoord<Value = f64>,
    X::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let (w, h) = area.dim_in_pixel();
    let base = (h.min(w) as f64 / 30.0).clamp(11.0, 22.0);
    let mut chart = ChartBuilder::on(area)
        .caption(&fig.title, (FONT_FAMILY, base * 1.25))
        .margin(12)
        .x_label_area_size((base * 3.0) as u32)
        .y_label_area_size((base * 5.5) as u32)
        .build_cartesian_2d(xr, yr)
        .map_err(|e| e.to_string())?;
    let logfmt = |v: &f64| format!("{v:.0e}");
    let linfmt = |v: &f64| {
        let a = v.abs();
        if a < 1e-12 {
            "0".to_string()
        } else if !(1e-3..1e4).contains(&a) {
            format!("{v:.1e}")
        } else {
            let s = format!("{v:.4}");
            let s = s.trim_end_matches('0').trim_end_matches('.');
            if s == "-0" {
                "0".to_string()
            } else {
                s.to_string()
            }
        }
    };
    let xf: &dyn Fn(&f64) -> String = if fig.log_x { &logfmt } else { &linfmt };
    let yf: &dyn Fn(&f64) -> String = if fig.log_y { &logfmt } else { &linfmt };
    chart
        .configure_mesh()
        .x_label_formatter(xf)
        .y_label_formatter(yf)
        .x_desc(&fig.x_label)
        .y_desc(&fig.y_label)
        .label_style((FONT_FAMILY, base))
        .axis_desc_style((FONT_FAMILY, base * 1.1))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(210, 210, 210))
        .x_labels(7)
        .y_labels(7)
        .draw()
        .map_err(|e| e.to_string())?;

    let (x0, x1) = {
        let r = chart.x_range();
        (r.start, r.end)
    };
    for &hl in &fig.h_lines {
        if hl.is_finite() && (!fig.log_y || hl > 0.0) {
            let grey = RGBColor(120, 120, 120);
            // Dashed: alternate short segments.
            let n = 60;
            let segs: Vec<Vec<(f64, f64)>> = (0..n)
                .step_by(2)
                .map(|i| {
                    let xa = interp_axis(x0, x1, i as f64 / n as f64, fig.log_x);
                    let xb = interp_axis(x0, x1, (i + 1) as f64 / n as f64, fig.log_x);
                    vec![(xa, hl), (xb, hl)]
                })
                .collect();
            for s in segs {
                chart
                    .draw_series(LineSeries::new(s, grey.stroke_width(1)))
                    .map_err(|e| e.to_string())?;
            }
        }
    }

    let mut auto = 0usize;
    let mut any_label = false;
    for s in &fig.series {
        let color = match s.color {
            Some(c) => c,
            None => {
                auto += 1;
                palette(auto - 1)
            }
        };
        let stroke = color.stroke_width(s.size.max(1));
        // Split into runs of usable points so gaps break lines.
        let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
        for &(x, y) in &s.points {
            if usable(fig, x, y) {
                runs.last_mut().expect("non-empty").push((x, y));
            } else if !runs.last().expect("non-empty").is_empty() {
                runs.push(Vec::new());
            }
        }
        let mut labelled = false;
        if matches!(s.mark, Mark::Line | Mark::LineScatter) {
            for r in runs.iter().filter(|r| !r.is_empty()) {
                let ann = chart
                    .draw_series(LineSeries::new(r.clone(), stroke))
                    .map_err(|e| e.to_string())?;
                if !labelled && !s.label.is_empty() {
                    ann.label(s.label.clone()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3))
                    });
                    labelled = true;
                    any_label = true;
                }
            }
        }
        if matches!(s.mark, Mark::Scatter | Mark::LineScatter) {
            let r = if s.mark == Mark::Scatter {
                s.size.max(1)
            } else {
                s.size + 1
            };
            let pts: Vec<(f64, f64)> = runs.concat();
            let ann = chart
                .draw_series(pts.into_iter().map(|p| Circle::new(p, r, color.filled())))
                .map_err(|e| e.to_string())?;
            if !labelled && !s.label.is_empty() {
                ann.label(s.label.clone())
                    .legend(move |(x, y)| Circle::new((x + 10, y), 4, color.filled()));
                any_label = true;
            }
        }
        if let Some(err) = &s.y_err {
            let bars: Vec<_> = s
                .points
                .iter()
                .zip(err)
                .filter(|(&(x, y), e)| usable(fig, x, y) && e.is_finite() && **e > 0.0)
                .map(|(&(x, y), &e)| {
                    let lo = if fig.log_y && y - e <= 0.0 { y } else { y - e };
                    (x, lo, y + e)
                })
                .collect();
            let st = color.stroke_width(1);
            chart
                .draw_series(
                    bars.iter()
                        .map(|&(x, lo, hi)| PathElement::new(vec![(x, lo), (x, hi)], st)),
                )
                .map_err(|e| e.to_string())?;
            let caps = bars
                .iter()
                .flat_map(|&(x, lo, hi)| [(x, lo), (x, hi)])
                .map(|p| EmptyElement::at(p) + PathElement::new(vec![(-3, 0), (3, 0)], st));
            chart.draw_series(caps).map_err(|e| e.to_string())?;
        }
    }
    if any_label {
        chart
            .configure_series_labels()
            .position(fig.legend.clone())
            .label_font((FONT_FAMILY, base))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(180, 180, 180))
            .draw()
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

fn interp_axis(a: f64, b: f64, t: f64, log: bool) -> f64 {
    if log {
        10f64.powf(a.log10() + t * (b.log10() - a.log10()))
    } else {
        a + t * (b - a)
    }
}

/// Draw `fig` into an existing drawing area (used for panels).
pub fn draw_figure(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    fig: &Figure,
) -> Result<(), String> {
    ensure_font();
    let (xa, xb) = fig.x_range.unwrap_or_else(|| data_range(fig, false));
    let (ya, yb) = fig.y_range.unwrap_or_else(|| data_range(fig, true));
    match (fig.log_x, fig.log_y) {
        (false, false) => draw_chart(area, fig, xa..xb, ya..yb),
        (true, false) => draw_chart(area, fig, (xa..xb).log_scale(), ya..yb),
        (false, true) => draw_chart(area, fig, xa..xb, (ya..yb).log_scale()),
        (true, true) => draw_chart(area, fig, (xa..xb).log_scale(), (ya..yb).log_scale()),
    }
}

/// Render `fig` to a PNG of `width` x `height` pixels at `path` (parent directory created).
/// The image is rendered in memory and written atomically.
pub fn save_png(fig: &Figure, path: &Path, width: u32, height: u32) -> Result<(), PlotError> {
    save_panels_png(std::slice::from_ref(fig), 1, path, width, height)
}

/// Render several figures as a grid of panels (`cols` per row, row-major) into one PNG.
/// The PNG is rendered to a temporary file next to `path` and renamed over it (atomic).
pub fn save_panels_png(
    figs: &[Figure],
    cols: usize,
    path: &Path,
    width: u32,
    height: u32,
) -> Result<(), PlotError> {
    ensure_font();
    let cols = cols.max(1);
    let rows = figs.len().div_ceil(cols).max(1);
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    std::fs::create_dir_all(&dir).map_err(perr(path))?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "figure".into());
    // The extension must stay `.png`: the encoder picks the format from it.
    let tmp = dir.join(format!(".{name}.tmp{}.png", std::process::id()));
    {
        let root = BitMapBackend::new(&tmp, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(perr(path))?;
        let areas = root.split_evenly((rows, cols));
        for (f, a) in figs.iter().zip(areas.iter()) {
            draw_figure(a, f).map_err(perr(path))?;
        }
        root.present().map_err(perr(path))?;
    }
    let f = std::fs::File::open(&tmp).map_err(perr(path))?;
    f.sync_all().map_err(perr(path))?;
    std::fs::rename(&tmp, path).map_err(perr(path))?;
    Ok(())
}
