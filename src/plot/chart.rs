//! Draws stacked panels of line and point series to an SVG or PNG file with
//! plotters. Knows nothing of controllers: [`super::figures`] makes the data.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::PlotError;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    Line,
    Dashed,
    Points,
    /// One larger marker (a design point, a crossover).
    Marker,
}

/// One named series.
#[derive(Debug, Clone)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    pub style: Style,
    /// Index into the palette; series with the same index share a colour.
    pub color: usize,
}

/// One panel: axes, labels, series.
#[derive(Debug, Clone, Default)]
pub struct Panel {
    pub caption: String,
    pub x_label: String,
    pub y_label: String,
    /// The x values are log10 of the quantity; ticks show the quantity.
    pub log_x: bool,
    /// Fixed axis ranges (default: the data's, padded).
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
    pub series: Vec<Series>,
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(90, 90, 90),
];

fn draw_err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Draw(e.to_string())
}

/// Data bounds of a panel, padded by 5 %.
fn bounds(p: &Panel) -> ((f64, f64), (f64, f64)) {
    let pts = p.series.iter().flat_map(|s| s.points.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in pts.filter(|(x, y)| x.is_finite() && y.is_finite()) {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 > x1 {
        return ((0.0, 1.0), (0.0, 1.0));
    }
    let pad = |a: f64, b: f64| {
        let d = if b > a { (b - a) * 0.05 } else { 0.5 };
        (a - d, b + d)
    };
    (pad(x0, x1), pad(y0, y1))
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
) -> Result<(), PlotError> {
    let (bx, by) = bounds(p);
    let ((x0, x1), (y0, y1)) = (p.x_range.unwrap_or(bx), p.y_range.unwrap_or(by));
    // Enough decimals to tell the ticks apart.
    let decimals = |span: f64| match span {
        s if s >= 20.0 => 0,
        s if s >= 2.0 => 1,
        s if s >= 0.2 => 2,
        _ => 3,
    };
    let (dx, dy) = (decimals(x1 - x0), decimals(y1 - y0));
    let mut chart = ChartBuilder::on(area)
        .caption(&p.caption, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(38)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(draw_err)?;
    let fmt_x = |x: &f64| {
        if p.log_x {
            let v = 10f64.powf(*x);
            if v >= 10.0 {
                format!("{v:.0}")
            } else {
                format!("{v:.2}")
            }
        } else {
            format!("{x:.dx$}")
        }
    };
    let fmt_y = |y: &f64| format!("{y:.dy$}");
    chart
        .configure_mesh()
        .x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .x_label_formatter(&fmt_x)
        .y_label_formatter(&fmt_y)
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(draw_err)?;
    for s in &p.series {
        let c = PALETTE[s.color % PALETTE.len()];
        let pts = s
            .points
            .iter()
            .copied()
            .filter(|(x, y)| x.is_finite() && y.is_finite());
        let anno = match s.style {
            Style::Line => chart
                .draw_series(LineSeries::new(pts, c.stroke_width(2)))
                .map_err(draw_err)?,
            Style::Dashed => chart
                .draw_series(DashedLineSeries::new(pts, 6, 4, c.stroke_width(1)))
                .map_err(draw_err)?,
            Style::Points => chart
                .draw_series(pts.map(|q| Circle::new(q, 3, c.filled())))
                .map_err(draw_err)?,
            Style::Marker => chart
                .draw_series(pts.map(|q| Cross::new(q, 7, c.stroke_width(3))))
                .map_err(draw_err)?,
        };
        if !s.name.is_empty() {
            anno.label(s.name.as_str())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], c.stroke_width(2)));
        }
    }
    if p.series.iter().any(|s| !s.name.is_empty()) {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.3))
            .position(SeriesLabelPosition::UpperRight)
            .label_font(("sans-serif", 13))
            .draw()
            .map_err(draw_err)?;
    }
    Ok(())
}

fn draw_all<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    panels: &[Panel],
) -> Result<(), PlotError> {
    root.fill(&WHITE).map_err(draw_err)?;
    let root = root.titled(title, ("sans-serif", 22)).map_err(draw_err)?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (a, p) in areas.iter().zip(panels) {
        draw_panel(a, p)?;
    }
    root.present().map_err(draw_err)
}

/// Writes `panels`, stacked, to `path`: SVG or PNG by its extension.
pub fn render(path: &Path, title: &str, panels: &[Panel]) -> Result<(), PlotError> {
    let size = (900u32, 330 * panels.len().max(1) as u32 + 40);
    let ext = path.extension().and_then(|e| e.to_str());
    if !matches!(ext, Some("svg" | "png")) {
        return Err(PlotError::Format(path.display().to_string()));
    }
    // Text is laid out (and for PNG rasterised) from a font file.
    super::font::ensure()?;
    if ext == Some("svg") {
        draw_all(
            SVGBackend::new(path, size).into_drawing_area(),
            title,
            panels,
        )
    } else {
        draw_all(
            BitMapBackend::new(path, size).into_drawing_area(),
            title,
            panels,
        )
    }
}
