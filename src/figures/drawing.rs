//! What plotters lacks for the book's charts: one look for every figure (palette, markers,
//! the embedded DejaVu font), axis ranges and tick labels, a legend corner that avoids the
//! data, lines cut at a fixed range, and writing SVG or PNG by the file's extension.

use std::fmt;
use std::io;
use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;
use plotters::style::{FontStyle, RGBColor, register_font};

use super::plot::{FigureError, PlotError, invalid};

/// The largest width or height accepted, to catch a swapped or garbage size early.
pub(super) const MAX_SIDE: u32 = 16_384;

/// Samples of the exact density drawn over a histogram.
pub(super) const PDF_SAMPLES: usize = 400;

// Layout in pixels.
pub(super) const MARGIN: u32 = 10;
pub(super) const TITLE_SIZE: f64 = 22.0;
pub(super) const TICK_SIZE: f64 = 14.0;
pub(super) const DESC_SIZE: f64 = 16.0;
pub(super) const LEGEND_SIZE: f64 = 14.0;
pub(super) const VALUE_SIZE: f64 = 12.0;
pub(super) const LINE_WIDTH: u32 = 2;
pub(super) const MARKER_RADIUS: f64 = 4.0;
pub(super) const X_AREA: u32 = 50;
pub(super) const Y_AREA: u32 = 70;
pub(super) const FONT: &str = "sans-serif";

/// Colours of successive series: the Okabe-Ito palette, distinguishable with the common kinds
/// of colour blindness and in grey print (yellow is left out: it vanishes on white).
pub(super) const PALETTE: [RGBColor; 7] = [
    RGBColor(0x00, 0x72, 0xB2), // blue
    RGBColor(0xD5, 0x5E, 0x00), // vermillion
    RGBColor(0x00, 0x9E, 0x73), // bluish green
    RGBColor(0xCC, 0x79, 0xA7), // reddish purple
    RGBColor(0xE6, 0x9F, 0x00), // orange
    RGBColor(0x56, 0xB4, 0xE9), // sky blue
    RGBColor(0x00, 0x00, 0x00), // black
];

/// Colour of reference lines (a target value, an expected answer).
pub(super) const REFERENCE_COLOR: RGBColor = RGBColor(0x40, 0x40, 0x40);

/// A chart with checked data, ready to be drawn on any backend.
pub(super) trait Figure {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError>;
}

// ---------------------------------------------------------------------------------------------
// Output: format by extension, fonts, backends.

/// Registers DejaVu Sans as "sans-serif" (regular and bold) the first time it is called, so
/// that a machine without system fonts draws the same figure.
pub(super) fn ensure_fonts() -> Result<(), FigureError> {
    static FONTS: OnceLock<Result<(), FigureError>> = OnceLock::new();
    FONTS
        .get_or_init(|| {
            register_font(FONT, FontStyle::Normal, dejavu::sans::regular())
                .map_err(|_| FigureError::Font("DejaVu Sans"))?;
            register_font(FONT, FontStyle::Bold, dejavu::sans::bold())
                .map_err(|_| FigureError::Font("DejaVu Sans Bold"))
        })
        .clone()
}

/// A drawing error of plotters' backends.
pub(super) fn drawing<E: fmt::Display>(e: E) -> FigureError {
    FigureError::Drawing(e.to_string())
}

/// Draws `figure` in the format `path` asks for and writes the file atomically.
pub(super) fn render<F: Figure>(path: &Path, figure: &F) -> Result<(), PlotError> {
    let fail = |problem: FigureError| PlotError {
        path: path.to_path_buf(),
        problem,
    };
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let svg = match ext.as_deref() {
        Some("svg") => true,
        Some("png") => false,
        Some(other) => {
            return invalid(format!(
                "unknown figure format \".{other}\" (use .svg or .png)"
            ))
            .map_err(fail);
        }
        None => {
            return invalid("the file name has no extension (use .svg or .png)").map_err(fail);
        }
    };
    let size @ (w, h) = figure.size();
    if !(64..=MAX_SIDE).contains(&w) || !(64..=MAX_SIDE).contains(&h) {
        return invalid(format!(
            "size {w}x{h} pixels is out of range (64 to {MAX_SIDE} per side)"
        ))
        .map_err(fail);
    }
    ensure_fonts().map_err(fail)?;
    let bytes = if svg {
        let mut text = String::new();
        {
            let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
            figure.draw(&root).map_err(fail)?;
            root.present().map_err(|e| fail(drawing(e)))?;
        }
        text.into_bytes()
    } else {
        let mut rgb = vec![255u8; w as usize * h as usize * 3];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
            figure.draw(&root).map_err(fail)?;
            root.present().map_err(|e| fail(drawing(e)))?;
        }
        let image = image::RgbImage::from_raw(w, h, rgb).ok_or_else(|| {
            fail(FigureError::Invalid(
                "pixel buffer has the wrong size".into(),
            ))
        })?;
        let mut png = Vec::new();
        image
            .write_to(&mut io::Cursor::new(&mut png), image::ImageFormat::Png)
            .map_err(|e| fail(FigureError::Png(e.to_string())))?;
        png
    };
    crate::figures::output::write_atomic(path, &bytes)
        .map_err(|e| fail(FigureError::Write(e.message)))
}

/// Width of `text` in pixels at font `size` (bold for titles).
pub(super) fn text_width(text: &str, size: f64, bold: bool) -> Result<f64, FigureError> {
    let style = if bold {
        FontStyle::Bold
    } else {
        FontStyle::Normal
    };
    let (w, _) = (FONT, size, style)
        .into_font()
        .box_size(text)
        .map_err(|e| FigureError::Text {
            text: text.to_string(),
            message: e.to_string(),
        })?;
    Ok(w as f64)
}

/// Fills the background, draws the title (shrunk to fit the width) and returns the area left.
pub(super) fn title_area<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>, FigureError> {
    root.fill(&WHITE).map_err(drawing)?;
    let inner = root.margin(MARGIN, MARGIN, MARGIN, MARGIN);
    if title.is_empty() {
        return Ok(inner);
    }
    let width = inner.dim_in_pixel().0 as f64;
    let mut size = TITLE_SIZE;
    while size > 11.0 && text_width(title, size, true)? > width {
        size -= 1.0;
    }
    inner
        .titled(title, (FONT, size, FontStyle::Bold))
        .map_err(drawing)
}

// ---------------------------------------------------------------------------------------------
// Axes, legend and looks.

/// A range padded by `pad` of its span on both sides (a point gets a unit range).
pub(super) fn padded((lo, hi): (f64, f64), pad: f64) -> (f64, f64) {
    let span = hi - lo;
    if span > 0.0 {
        (lo - pad * span, hi + pad * span)
    } else {
        let d = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        (lo - d, hi + d)
    }
}

/// A log range padded by `pad` of its span in decades, widened to whole decades if fewer
/// than two powers of ten (plotters' ticks) would lie in it.
pub(super) fn log_padded((lo, hi): (f64, f64), pad: f64) -> (f64, f64) {
    let (a, b) = padded((lo.log10(), hi.log10()), pad);
    if b.floor() - a.ceil() >= 1.0 {
        (10f64.powf(a), 10f64.powf(b))
    } else {
        let (a, b) = (a.floor(), b.ceil());
        (10f64.powf(a), 10f64.powf(b.max(a + 1.0)))
    }
}

/// The value `v` with `digits` significant digits, all its integer digits if it has more
/// (in exponent form if it is very large or small).
pub(super) fn significant(v: f64, digits: usize) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let magnitude = v.abs().log10().floor() as i32;
    if !(-4..6).contains(&magnitude) {
        return format!("{:.*e}", digits.saturating_sub(1), v);
    }
    let decimals = (digits as i32 - 1 - magnitude).max(0) as usize;
    format!("{v:.decimals$}")
}

/// [`significant`] without trailing zeros.
pub(super) fn short_number(v: f64, digits: usize) -> String {
    let s = significant(v, digits);
    if s.contains('.') && !s.contains('e') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// A tick label: powers of ten on a log axis as 10ⁿ, other values as short numbers.
pub(super) fn tick_label(v: f64, log: bool) -> String {
    let e = v.log10().round();
    if log && (v / 10f64.powf(e) - 1.0).abs() < 1e-9 {
        const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
        let n = e as i64;
        let digits: String = n
            .unsigned_abs()
            .to_string()
            .chars()
            .map(|c| DIGITS[c as usize - '0' as usize])
            .collect();
        format!("10{}{digits}", if n < 0 { "⁻" } else { "" })
    } else {
        short_number(v, 4)
    }
}

/// Where a point lies across an axis range, from 0 (low end) to 1 (high end).
pub(super) fn fraction(v: f64, (lo, hi): (f64, f64), log: bool) -> f64 {
    if log {
        (v / lo).ln() / (hi / lo).ln()
    } else {
        (v - lo) / (hi - lo)
    }
}

/// The legend's size as fractions of the plotting area (of a figure of `size` pixels).
pub(super) fn legend_extent(names: &[&str], size: (u32, u32)) -> Result<(f64, f64), FigureError> {
    let mut widest: f64 = 0.0;
    for n in names {
        widest = widest.max(text_width(n, LEGEND_SIZE, false)?);
    }
    let (w, h) = (
        widest + 60.0,
        1.25 * LEGEND_SIZE * names.len() as f64 + 30.0,
    );
    let plot_w = size.0.saturating_sub(2 * MARGIN + Y_AREA).max(1) as f64;
    let plot_h = size.1.saturating_sub(2 * MARGIN + X_AREA + 40).max(1) as f64;
    Ok((w / plot_w, h / plot_h))
}

/// The first corner whose legend box holds none of `ink` (points as fractions of the
/// plotting area, y up; a bar is its top, and covers the box if it reaches into its height).
/// Without one: if the top of the vertical range can go up (`raise`), the upper corner with
/// the lowest ink and by what factor of its span the top must go for that ink to pass under
/// the box; else the corner that covers the fewest points, and 1.
pub(super) fn legend_place(
    ink: &[(f64, f64, bool)],
    (w, h): (f64, f64),
    raise: bool,
) -> (SeriesLabelPosition, f64) {
    use SeriesLabelPosition::*;
    let in_box = |corner: &SeriesLabelPosition, &(x, y, bar): &(f64, f64, bool)| {
        let right = matches!(corner, UpperRight | LowerRight);
        let upper = matches!(corner, UpperRight | UpperLeft);
        let in_x = if right { x >= 1.0 - w } else { x <= w };
        let in_y = if upper { y >= 1.0 - h } else { y <= h || bar };
        in_x && in_y
    };
    let covered = |c: &SeriesLabelPosition| ink.iter().filter(|p| in_box(c, p)).count();
    let corners = [UpperRight, UpperLeft, LowerRight, LowerLeft];
    if let Some(free) = corners.iter().position(|c| covered(c) == 0) {
        return (corners.into_iter().nth(free).expect("a corner"), 1.0);
    }
    if !raise {
        let fewest = (0..4)
            .min_by_key(|&i| covered(&corners[i]))
            .expect("four corners");
        return (corners.into_iter().nth(fewest).expect("a corner"), 1.0);
    }
    let top_under = |corner: &SeriesLabelPosition| {
        ink.iter()
            .filter(|p| in_box(corner, &(p.0, 1.0, false)))
            .map(|p| p.1)
            .fold(0.0, f64::max)
    };
    let [right, left] = [UpperRight, UpperLeft].map(|c| (top_under(&c), c));
    let (top, corner) = if left.0 < right.0 { left } else { right };
    (corner, (top / (1.0 - h).max(0.35)).max(1.0))
}

/// A stroke of `color` and the standard width.
pub(super) fn stroke(color: RGBColor) -> ShapeStyle {
    color.stroke_width(LINE_WIDTH)
}

/// The vertices of marker `i` (circle, square, triangle, diamond, down triangle) around
/// (0, 0), in pixels.
pub(super) fn marker(i: usize) -> Vec<(i32, i32)> {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};
    let r = MARKER_RADIUS;
    let (count, radius, phase) = [
        (16, r, 0.0),
        (4, 1.2 * r, FRAC_PI_4),
        (3, 1.3 * r, -FRAC_PI_2),
        (4, 1.3 * r, 0.0),
        (3, 1.3 * r, FRAC_PI_2),
    ][i % 5];
    (0..count)
        .map(|k| {
            let a = phase + std::f64::consts::TAU * k as f64 / count as f64;
            (
                (radius * a.cos()).round() as i32,
                (radius * a.sin()).round() as i32,
            )
        })
        .collect()
}

/// The legend glyph of a curve, as a closure for `SeriesAnno::legend`: a short line (dashed
/// or solid) with marker `$marker` (an `Option<usize>`) in its middle. A macro because the
/// closure returns a composed element whose type names the backend.
macro_rules! glyph {
    ($color:expr, $marker:expr, $dashed:expr) => {{
        let (color, marker_index, dashed): (RGBColor, Option<usize>, bool) =
            ($color, $marker, $dashed);
        move |at: (i32, i32)| {
            let pieces: [(i32, i32); 3] = if dashed {
                [(0, 6), (9, 15), (18, 24)]
            } else {
                [(0, 8), (8, 16), (16, 24)]
            };
            let [a, b, c] =
                pieces.map(|(x0, x1)| PathElement::new(vec![(x0, 0), (x1, 0)], stroke(color)));
            // Without a marker the polygon is empty: backends skip it
            let dot: Vec<(i32, i32)> = marker_index
                .map(|i| marker(i).into_iter().map(|(x, y)| (x + 12, y)).collect())
                .unwrap_or_default();
            EmptyElement::at(at) + a + b + c + Polygon::new(dot, color.filled())
        }
    }};
}

/// The legend glyph of bars, as a closure: a filled swatch with an outline.
macro_rules! swatch {
    ($color:expr, $alpha:expr) => {{
        let (color, alpha): (RGBColor, f64) = ($color, $alpha);
        move |at: (i32, i32)| {
            EmptyElement::at(at)
                + Rectangle::new([(0, -6), (24, 6)], color.mix(alpha).filled())
                + Rectangle::new([(0, -6), (24, 6)], color.stroke_width(1))
        }
    }};
}

/// How the horizontal axis of a chart is labelled.
pub(super) struct XTicks<'f> {
    /// Formats a tick's value.
    pub(super) format: &'f dyn Fn(&f64) -> String,
    /// About how many labels plotters should put.
    pub(super) count: usize,
    /// Label font size.
    pub(super) size: f64,
    /// Vertical grid lines at the ticks.
    pub(super) grid: bool,
}

/// Builds the chart on `area` over `x` × `y` and draws the grid, ticks and descriptions.
#[allow(clippy::type_complexity)]
pub(super) fn frame<'a, DB, X, Y>(
    area: &'a DrawingArea<DB, Shift>,
    (x, y): (X, Y),
    (x_desc, y_desc): (&str, &str),
    x_ticks: XTicks<'_>,
    y_fmt: &dyn Fn(&f64) -> String,
) -> Result<ChartContext<'a, DB, Cartesian2d<X::CoordDescType, Y::CoordDescType>>, FigureError>
where
    DB: DrawingBackend,
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .margin_right(24)
        .x_label_area_size(if x_desc.is_empty() {
            X_AREA - 20
        } else {
            X_AREA
        })
        .y_label_area_size(Y_AREA)
        .build_cartesian_2d(x, y)
        .map_err(drawing)?;
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(x_desc)
        .y_desc(y_desc)
        .x_labels(x_ticks.count)
        .y_labels(8)
        .x_label_formatter(x_ticks.format)
        .y_label_formatter(y_fmt)
        .label_style((FONT, TICK_SIZE))
        .x_label_style((FONT, x_ticks.size))
        .axis_desc_style((FONT, DESC_SIZE))
        .bold_line_style(BLACK.mix(0.12))
        .light_line_style(BLACK.mix(0.04))
        .axis_style(BLACK.mix(0.8));
    if !x_ticks.grid {
        mesh.disable_x_mesh();
    }
    mesh.draw().map_err(drawing)?;
    Ok(chart)
}

/// Draws the legend of `chart` in `corner`.
pub(super) fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    corner: SeriesLabelPosition,
) -> Result<(), FigureError> {
    chart
        .configure_series_labels()
        .position(corner)
        .margin(10)
        .legend_area_size(30)
        .label_font((FONT, LEGEND_SIZE))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK.mix(0.35))
        .draw()
        .map_err(drawing)
}

/// `points` cut into the runs whose y lies in `range` (all of it without a range).
pub(super) fn runs(points: &[(f64, f64)], range: Option<(f64, f64)>) -> Vec<Vec<(f64, f64)>> {
    let inside = |y: f64| range.is_none_or(|(lo, hi)| (lo..=hi).contains(&y));
    let mut out: Vec<Vec<(f64, f64)>> = vec![];
    let mut open = false;
    for &p in points {
        match (inside(p.1), open) {
            (true, true) => out.last_mut().expect("an open run").push(p),
            (true, false) => out.push(vec![p]),
            (false, _) => {}
        }
        open = inside(p.1);
    }
    out
}

pub(super) use {glyph, swatch};
