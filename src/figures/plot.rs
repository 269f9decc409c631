//! Figures: line charts, histograms against an exact density, and bar charts.
//!
//! A Monte Carlo method is judged by pictures as much as by numbers: an error curve that falls
//! like one over the square root of the number of steps on a log-log plot, a histogram of the
//! samples that lies on the density it was meant to follow, a bar per mutation strategy showing
//! how much time the chain spent in each state. This module draws those three kinds of figure
//! with [`plotters`] and writes them as SVG (for the book) or PNG (for a quick look), chosen by
//! the file extension.
//!
//! Every chart is a plain struct with public fields ([`LineChart`], [`HistogramChart`],
//! [`BarChart`]) and a `write(path)` method; the free functions [`line_chart`],
//! [`histogram_chart`] and [`bar_chart`] are one-call shortcuts for the common cases. Text is
//! drawn with the DejaVu Sans font compiled into the program, so a machine with no system fonts
//! draws the same figure. Files are written atomically (with [`crate::figures::output::write_atomic`]):
//! a reader never sees half a figure. Bad input (no data, lengths that do not match, an unknown extension)
//! gives a [`PlotError`] that names the file, never a panic.
//!
//! Log axes work in base 10: points with a zero or negative coordinate cannot be shown there
//! and are skipped, and ticks sit on whole decades (10², 10³, ...) when the data spans a few.

use std::fmt;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontStyle, RGBColor, register_font};

/// Default figure size in pixels (width, height): readable on a page and on a screen.
pub const DEFAULT_SIZE: (u32, u32) = (800, 500);

/// The largest width or height accepted, to catch a swapped or garbage size early.
const MAX_SIDE: u32 = 16_384;

/// Samples of the exact density drawn over a histogram.
const PDF_SAMPLES: usize = 400;

// Layout in pixels.
const OUTER_MARGIN: u32 = 10;
const TITLE_SIZE: f64 = 22.0;
const TICK_SIZE: f64 = 14.0;
const DESC_SIZE: f64 = 16.0;
const LEGEND_SIZE: f64 = 14.0;
const LINE_WIDTH: u32 = 2;
const MARKER_RADIUS: f64 = 4.0;
const FONT: &str = "sans-serif";

/// A pixel position on the backend.
type BackendCoord = (i32, i32);

/// Colours of successive series: the Okabe-Ito palette, distinguishable with the common kinds
/// of colour blindness and in grey print (yellow is left out: it vanishes on white).
const PALETTE: [RGBColor; 7] = [
    RGBColor(0x00, 0x72, 0xB2), // blue
    RGBColor(0xD5, 0x5E, 0x00), // vermillion
    RGBColor(0x00, 0x9E, 0x73), // bluish green
    RGBColor(0xCC, 0x79, 0xA7), // reddish purple
    RGBColor(0xE6, 0x9F, 0x00), // orange
    RGBColor(0x56, 0xB4, 0xE9), // sky blue
    RGBColor(0x00, 0x00, 0x00), // black
];

/// Colour of reference lines (a target value, an expected answer).
const REFERENCE_COLOR: RGBColor = RGBColor(0x40, 0x40, 0x40);

/// Why a figure could not be written: the output path and what went wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotError {
    /// The figure file that was asked for.
    pub path: PathBuf,
    /// What went wrong, in words.
    pub message: String,
}

impl fmt::Display for PlotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "figure {}: {}", self.path.display(), self.message)
    }
}

impl std::error::Error for PlotError {}

/// One curve of a [`LineChart`]: a name for the legend and its points in drawing order.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// Points `(x, y)`, joined in this order. Non-finite points (and, on a log axis, points
    /// with a coordinate that is not positive) are skipped.
    pub points: Vec<(f64, f64)>,
    /// Draw a marker at every point (useful when a curve has only a few points).
    pub markers: bool,
    /// Draw the curve dashed: for guides such as a reference slope.
    pub dashed: bool,
}

impl Series {
    /// A solid curve with a marker at each point.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.into(),
            points,
            markers: true,
            dashed: false,
        }
    }

    /// A dashed guide line without markers, e.g. `C / sqrt(n)` drawn next to measured errors.
    pub fn guide(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.into(),
            points,
            markers: false,
            dashed: true,
        }
    }
}

/// Several curves on one pair of axes, each with its own colour and marker, and a legend.
///
/// Build it with struct syntax over [`Default`] and call [`LineChart::write`]:
/// `LineChart { title: "Error", series: &curves, log_x: true, log_y: true, ..Default::default() }`.
#[derive(Debug, Clone)]
pub struct LineChart<'a> {
    /// Title above the plot.
    pub title: &'a str,
    /// Description of the horizontal axis.
    pub x_label: &'a str,
    /// Description of the vertical axis.
    pub y_label: &'a str,
    /// The curves, drawn in this order (later ones on top).
    pub series: &'a [Series],
    /// Logarithmic horizontal axis (base 10).
    pub log_x: bool,
    /// Logarithmic vertical axis (base 10).
    pub log_y: bool,
    /// Fixed horizontal range `(low, high)` instead of fitting the data; parts outside are cut.
    pub x_range: Option<(f64, f64)>,
    /// Fixed vertical range `(low, high)` instead of fitting the data; parts outside are cut.
    pub y_range: Option<(f64, f64)>,
    /// Picture size in pixels (width, height); SVG uses it as its nominal size.
    pub size: (u32, u32),
}

impl Default for LineChart<'_> {
    fn default() -> Self {
        LineChart {
            title: "",
            x_label: "",
            y_label: "",
            series: &[],
            log_x: false,
            log_y: false,
            x_range: None,
            y_range: None,
            size: DEFAULT_SIZE,
        }
    }
}

/// Draws `series` on one plot with a legend and writes it to `path` (`.svg` or `.png`).
///
/// A shortcut for [`LineChart::write`] with the default size and ranges fitted to the data.
pub fn line_chart(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    log_x: bool,
    log_y: bool,
) -> Result<(), PlotError> {
    LineChart {
        title,
        x_label,
        y_label,
        series,
        log_x,
        log_y,
        ..Default::default()
    }
    .write(path)
}

/// A histogram drawn as bars of estimated density, with the exact density as a smooth curve
/// on top, so the eye can judge whether the samples follow the distribution they should.
pub struct HistogramChart<'a> {
    /// Title above the plot.
    pub title: &'a str,
    /// Description of the horizontal axis (the sampled variable).
    pub x_label: &'a str,
    /// Description of the vertical axis; "density" when left empty.
    pub y_label: &'a str,
    /// The `n + 1` bin edges, finite and strictly increasing.
    pub bin_edges: &'a [f64],
    /// The `n` estimated densities (count / (total × bin width)), finite and not negative.
    pub density: &'a [f64],
    /// The exact density, sampled at 400 points across the bins; non-finite values are skipped.
    pub exact_pdf: Option<&'a dyn Fn(f64) -> f64>,
    /// Legend text of the bars; "estimate" when left empty.
    pub estimate_name: &'a str,
    /// Legend text of the exact curve; "exact pdf" when left empty.
    pub exact_name: &'a str,
    /// Picture size in pixels (width, height).
    pub size: (u32, u32),
}

impl Default for HistogramChart<'_> {
    fn default() -> Self {
        HistogramChart {
            title: "",
            x_label: "",
            y_label: "",
            bin_edges: &[],
            density: &[],
            exact_pdf: None,
            estimate_name: "",
            exact_name: "",
            size: DEFAULT_SIZE,
        }
    }
}

/// Draws the histogram `density` over `bin_edges`, with `exact_pdf` overlaid when given, and
/// writes it to `path` (`.svg` or `.png`). A shortcut for [`HistogramChart::write`].
pub fn histogram_chart(
    path: &Path,
    title: &str,
    x_label: &str,
    bin_edges: &[f64],
    density: &[f64],
    exact_pdf: Option<&dyn Fn(f64) -> f64>,
) -> Result<(), PlotError> {
    HistogramChart {
        title,
        x_label,
        bin_edges,
        density,
        exact_pdf,
        ..Default::default()
    }
    .write(path)
}

/// One set of bars of a [`BarChart`]: one value per category, in one colour.
#[derive(Debug, Clone, PartialEq)]
pub struct BarGroup {
    /// Legend text (the legend is shown only when there are several groups or a reference).
    pub name: String,
    /// One value per category; a non-finite value leaves that bar out.
    pub values: Vec<f64>,
    /// Optional error-bar half-widths, one per value (e.g. two standard errors).
    pub errors: Option<Vec<f64>>,
}

/// Labelled bars, optionally several per label (grouped) and a horizontal reference line.
#[derive(Debug, Clone)]
pub struct BarChart<'a> {
    /// Title above the plot.
    pub title: &'a str,
    /// Description under the category labels (may be empty).
    pub x_label: &'a str,
    /// Description of the vertical axis.
    pub y_label: &'a str,
    /// One label per category, along the horizontal axis.
    pub categories: &'a [String],
    /// The bar sets; each has one value per category.
    pub groups: &'a [BarGroup],
    /// A horizontal dashed line `(legend text, value)`, e.g. the exact answer.
    pub reference: Option<(&'a str, f64)>,
    /// Write each bar's value above it.
    pub show_values: bool,
    /// Fixed vertical range `(low, high)`; by default it runs from 0 to above the highest bar.
    pub y_range: Option<(f64, f64)>,
    /// Picture size in pixels (width, height).
    pub size: (u32, u32),
}

impl Default for BarChart<'_> {
    fn default() -> Self {
        BarChart {
            title: "",
            x_label: "",
            y_label: "",
            categories: &[],
            groups: &[],
            reference: None,
            show_values: true,
            y_range: None,
            size: DEFAULT_SIZE,
        }
    }
}

/// Draws one labelled bar per `(label, value)` with an optional reference line
/// `(legend text, value)`, and writes it to `path` (`.svg` or `.png`).
/// A shortcut for [`BarChart::write`] with a single group and values printed on the bars.
pub fn bar_chart(
    path: &Path,
    title: &str,
    y_label: &str,
    bars: &[(String, f64)],
    reference: Option<(&str, f64)>,
) -> Result<(), PlotError> {
    let categories: Vec<String> = bars.iter().map(|(label, _)| label.clone()).collect();
    let groups = [BarGroup {
        name: y_label.to_string(),
        values: bars.iter().map(|&(_, v)| v).collect(),
        errors: None,
    }];
    BarChart {
        title,
        y_label,
        categories: &categories,
        groups: &groups,
        reference,
        ..Default::default()
    }
    .write(path)
}

// ---------------------------------------------------------------------------------------------
// Output: format by extension, fonts, backends.

/// The picture formats, chosen by file extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    Svg,
    Png,
}

impl Format {
    fn of(path: &Path) -> Result<Format, String> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("svg") => Ok(Format::Svg),
            Some("png") => Ok(Format::Png),
            Some(other) => Err(format!(
                "unknown figure format \".{other}\" (use .svg or .png)"
            )),
            None => Err("the file name has no extension (use .svg or .png)".to_string()),
        }
    }
}

/// Registers DejaVu Sans as "sans-serif" (regular and bold) the first time it is called.
fn ensure_fonts() -> Result<(), String> {
    static FONTS: OnceLock<Result<(), String>> = OnceLock::new();
    FONTS
        .get_or_init(|| {
            register_font(FONT, FontStyle::Normal, dejavu::sans::regular())
                .map_err(|_| "the built-in DejaVu Sans font could not be read".to_string())?;
            register_font(FONT, FontStyle::Bold, dejavu::sans::bold())
                .map_err(|_| "the built-in DejaVu Sans Bold font could not be read".to_string())
        })
        .clone()
}

/// A chart whose data has been checked, ready to be drawn on any backend.
trait Figure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// Turns a drawing error into a message.
fn drawing<E: fmt::Display>(e: E) -> String {
    format!("drawing failed: {e}")
}

/// Draws `figure` in the format `path` asks for and writes the file atomically.
fn render<F: Figure>(path: &Path, size: (u32, u32), figure: &F) -> Result<(), PlotError> {
    let fail = |message: String| PlotError {
        path: path.to_path_buf(),
        message,
    };
    let format = Format::of(path).map_err(fail)?;
    let (w, h) = size;
    if !(64..=MAX_SIDE).contains(&w) || !(64..=MAX_SIDE).contains(&h) {
        return Err(fail(format!(
            "size {w}x{h} pixels is out of range (64 to {MAX_SIDE} per side)"
        )));
    }
    ensure_fonts().map_err(fail)?;
    let bytes = match format {
        Format::Svg => {
            let mut svg = String::new();
            {
                let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
                figure.draw(&root).map_err(fail)?;
                root.present().map_err(|e| fail(drawing(e)))?;
            }
            svg.into_bytes()
        }
        Format::Png => {
            let mut rgb = vec![255u8; w as usize * h as usize * 3];
            {
                let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
                figure.draw(&root).map_err(fail)?;
                root.present().map_err(|e| fail(drawing(e)))?;
            }
            let image = image::RgbImage::from_raw(w, h, rgb)
                .ok_or_else(|| fail("pixel buffer has the wrong size".to_string()))?;
            let mut png = Vec::new();
            image
                .write_to(&mut io::Cursor::new(&mut png), image::ImageFormat::Png)
                .map_err(|e| fail(format!("PNG encoding failed: {e}")))?;
            png
        }
    };
    crate::figures::output::write_atomic(path, &bytes)
        .map_err(|e| fail(format!("cannot write the file: {}", e.message)))
}

/// Width and height of `text` in pixels at font `size` (bold for titles).
fn text_size(text: &str, size: f64, bold: bool) -> Result<(u32, u32), String> {
    if text.is_empty() {
        return Ok((0, 0));
    }
    let style = if bold {
        FontStyle::Bold
    } else {
        FontStyle::Normal
    };
    (FONT, size, style)
        .into_font()
        .box_size(text)
        .map_err(|e| format!("cannot measure text \"{text}\": {e}"))
}

// ---------------------------------------------------------------------------------------------
// Axes and ticks.

/// One axis: its range in drawing coordinates (log10 of the value on a log axis), the major
/// ticks with their labels, and the minor grid lines.
#[derive(Debug, Clone)]
struct Axis {
    log: bool,
    lo: f64,
    hi: f64,
    major: Vec<f64>,
    labels: Vec<String>,
    minor: Vec<f64>,
}

/// Maps a value to drawing coordinates: log10 on a log axis, where non-positive values have
/// no place (None), and None for non-finite values.
fn to_axis(v: f64, log: bool) -> Option<f64> {
    if !v.is_finite() {
        None
    } else if log {
        (v > 0.0).then(|| v.log10())
    } else {
        Some(v)
    }
}

/// Unicode superscript of an integer, for decade labels like 10⁻³.
fn superscript(n: i64) -> String {
    n.to_string()
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            '0' => '⁰',
            '1' => '¹',
            '2' => '²',
            '3' => '³',
            '4' => '⁴',
            '5' => '⁵',
            '6' => '⁶',
            '7' => '⁷',
            '8' => '⁸',
            _ => '⁹',
        })
        .collect()
}

/// `v` with `decimals` digits after the point, without a "-0".
fn fixed(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

/// A short label for a value known to about `digits` significant digits: plain for ordinary
/// magnitudes, `m×10ⁿ` for very large or small ones.
fn short_number(v: f64, digits: usize) -> String {
    if v == 0.0 || !v.is_finite() {
        return fixed(v, 0);
    }
    let e = v.abs().log10().floor() as i64;
    if (-3..6).contains(&e) {
        let decimals = (digits as i64 - 1 - e).max(0) as usize;
        fixed(v, decimals)
    } else {
        let m = v / 10f64.powi(e as i32);
        format!(
            "{}×10{}",
            fixed(m, digits.saturating_sub(1)),
            superscript(e)
        )
    }
}

/// Ticks of a linear axis over `lo..hi`: steps of 1, 2 or 5 times a power of ten giving about
/// `target` ticks. Returns (major, minor, step).
fn nice_ticks(lo: f64, hi: f64, target: usize) -> (Vec<f64>, Vec<f64>, f64) {
    let raw = (hi - lo) / target.max(1) as f64;
    let magnitude = 10f64.powf(raw.log10().floor());
    // Of the round steps near the raw one, the one giving a tick count nearest the target
    // (the larger step on a tie).
    let count = |step: f64| ((hi / step).floor() - (lo / step).ceil() + 1.0).max(0.0);
    let step = [10.0, 5.0, 2.0, 1.0]
        .into_iter()
        .map(|m| m * magnitude)
        .min_by(|&a, &b| {
            let miss = |s: f64| (count(s) - target as f64).abs();
            miss(a).total_cmp(&miss(b))
        })
        .unwrap_or(magnitude);
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    let major: Vec<f64> = (first..=last).map(|k| k as f64 * step).collect();
    let half = step / 2.0;
    let minor = ((lo / half).ceil() as i64..=(hi / half).floor() as i64)
        .filter(|k| k % 2 != 0)
        .map(|k| k as f64 * half)
        .collect();
    (major, minor, step)
}

impl Axis {
    /// A linear axis over `lo..hi` (already padded) with about 7 labelled ticks.
    fn linear(lo: f64, hi: f64) -> Axis {
        let (major, minor, step) = nice_ticks(lo, hi, 7);
        let largest = lo.abs().max(hi.abs());
        let labels = if largest >= 1e6 || (largest < 1e-3 && largest > 0.0) {
            // Scientific labels sharing one exponent.
            let e = largest.log10().floor() as i64;
            let decimals = (e - step.log10().floor() as i64).max(0) as usize;
            major
                .iter()
                .map(|&v| {
                    let m = v / 10f64.powi(e as i32);
                    if fixed(m, decimals).chars().all(|c| c == '0' || c == '.') {
                        "0".to_string()
                    } else {
                        format!("{}×10{}", fixed(m, decimals), superscript(e))
                    }
                })
                .collect()
        } else {
            let decimals = (-(step.log10().floor()) as i64).max(0) as usize;
            major.iter().map(|&v| fixed(v, decimals)).collect()
        };
        Axis {
            log: false,
            lo,
            hi,
            major,
            labels,
            minor,
        }
    }

    /// A base-10 log axis over `10^lo..10^hi` (exponents, already padded): whole decades when
    /// the range spans at least three, otherwise 1-2-5 or finer ticks in plain numbers.
    fn log(lo: f64, hi: f64) -> Axis {
        let eps = 1e-9;
        let first = (lo - eps).ceil() as i64;
        let last = (hi + eps).floor() as i64;
        let decades = (last - first + 1).max(0);
        let inside = |t: f64| t >= lo - eps && t <= hi + eps;
        let mut axis = Axis {
            log: true,
            lo,
            hi,
            major: vec![],
            labels: vec![],
            minor: vec![],
        };
        if decades >= 3 {
            // Label every `stride`-th decade so that at most ~10 labels appear.
            let stride = (decades as usize).div_ceil(10) as i64;
            for e in first..=last {
                if e.rem_euclid(stride) == 0 {
                    axis.major.push(e as f64);
                    axis.labels.push(format!("10{}", superscript(e)));
                } else {
                    axis.minor.push(e as f64);
                }
            }
            if stride == 1 {
                for e in first - 1..=last {
                    for m in 2..=9 {
                        let t = e as f64 + (m as f64).log10();
                        if inside(t) {
                            axis.minor.push(t);
                        }
                    }
                }
            }
            return axis;
        }
        // Short range: mantissa ticks, from coarse to fine, until at least three show, leaving
        // out any closer than 6% of the axis to the previous one (labels would touch).
        let tiers: [&[f64]; 3] = [
            &[1.0, 2.0, 5.0],
            &[1.0, 2.0, 3.0, 5.0],
            &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0],
        ];
        for mantissas in tiers {
            let mut ticks: Vec<(f64, f64)> = vec![];
            for e in first - 1..=last {
                for &m in mantissas {
                    let t = e as f64 + f64::log10(m);
                    let apart = ticks
                        .last()
                        .is_none_or(|&(prev, _)| t - prev >= 0.06 * (hi - lo));
                    if inside(t) && apart {
                        ticks.push((t, m * 10f64.powi(e as i32)));
                    }
                }
            }
            if ticks.len() >= 3 {
                axis.labels = ticks.iter().map(|&(_, v)| short_number(v, 1)).collect();
                axis.major = ticks.iter().map(|&(t, _)| t).collect();
                if mantissas.len() == 3 {
                    for e in first - 1..=last {
                        for m in [3.0, 4.0, 6.0, 7.0, 8.0, 9.0] {
                            let t = e as f64 + f64::log10(m);
                            if inside(t) {
                                axis.minor.push(t);
                            }
                        }
                    }
                }
                return axis;
            }
        }
        // Very narrow: linear ticks in value space, placed on the log axis.
        let (vlo, vhi) = (10f64.powf(lo), 10f64.powf(hi));
        let (major, _, step) = nice_ticks(vlo, vhi, 5);
        let digits = ((vhi.abs().log10() - step.log10()).floor() as i64 + 1).max(1) as usize;
        for v in major.into_iter().filter(|&v| v > 0.0) {
            axis.major.push(v.log10());
            axis.labels.push(short_number(v, digits));
        }
        axis
    }

    /// Fits an axis to data extent `lo..=hi` (drawing coordinates), padded by `pad` of the span
    /// on each side, or takes a fixed range given in values.
    fn fit(
        log: bool,
        extent: (f64, f64),
        pad: f64,
        fixed_range: Option<(f64, f64)>,
    ) -> Result<Axis, String> {
        let (lo, hi) = match fixed_range {
            Some((a, b)) => {
                let (ta, tb) = (to_axis(a, log), to_axis(b, log));
                match (ta, tb) {
                    (Some(ta), Some(tb)) if ta < tb => (ta, tb),
                    _ => {
                        return Err(format!(
                            "axis range ({a}, {b}) must be finite, increasing{}",
                            if log {
                                " and positive on a log axis"
                            } else {
                                ""
                            }
                        ));
                    }
                }
            }
            None => {
                let (mut lo, mut hi) = extent;
                if hi - lo <= f64::EPSILON * lo.abs().max(hi.abs()).max(1e-300) {
                    // A single value: open a window around it.
                    let half = if log {
                        0.5
                    } else if lo == 0.0 {
                        1.0
                    } else {
                        0.1 * lo.abs()
                    };
                    lo -= half;
                    hi += half;
                }
                let span = hi - lo;
                (lo - pad * span, hi + pad * span)
            }
        };
        if !(lo.is_finite() && hi.is_finite() && (hi - lo).is_finite()) {
            return Err(format!(
                "the data range [{lo:e}, {hi:e}] is too wide to draw"
            ));
        }
        Ok(if log {
            Axis::log(lo, hi)
        } else {
            Axis::linear(lo, hi)
        })
    }

    /// The label of the major tick at drawing coordinate `t`.
    fn label(&self, t: f64) -> String {
        let tol = 1e-9 * (self.hi - self.lo).abs().max(1e-300);
        self.major
            .iter()
            .position(|&m| (m - t).abs() <= tol)
            .map(|i| self.labels[i].clone())
            .unwrap_or_else(|| {
                let v = if self.log { 10f64.powf(t) } else { t };
                short_number(v, 3)
            })
    }

    /// The plotters coordinate for this axis: a linear range with our own ticks.
    fn coord(&self) -> Ticked {
        Ticked {
            lo: self.lo,
            hi: self.hi,
            major: self.major.clone(),
            minor: self.minor.clone(),
        }
    }

    /// The widest tick label in pixels.
    fn widest_label(&self) -> Result<u32, String> {
        let mut widest = 0;
        for l in &self.labels {
            widest = widest.max(text_size(l, TICK_SIZE, false)?.0);
        }
        Ok(widest)
    }
}

/// A linear plotters coordinate with given major (labelled) and minor (grid-only) ticks.
struct Ticked {
    lo: f64,
    hi: f64,
    major: Vec<f64>,
    minor: Vec<f64>,
}

impl Ranged for Ticked {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let s = (value - self.lo) / (self.hi - self.lo);
        let px = limit.0 as f64 + s * (limit.1 - limit.0) as f64;
        // Far-off values stay representable; clipping keeps them out of sight anyway.
        px.round().clamp(-1e6, 1e6) as i32
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.major.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

// ---------------------------------------------------------------------------------------------
// Geometry helpers: clipping, markers, legend placement.

/// Cuts a polyline to the rectangle `x0..x1 × y0..y1`, giving the pieces inside.
fn clip_polyline(points: &[(f64, f64)], x: (f64, f64), y: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let inside = |p: (f64, f64)| p.0 >= x.0 && p.0 <= x.1 && p.1 >= y.0 && p.1 <= y.1;
    let mut pieces: Vec<Vec<(f64, f64)>> = vec![];
    let mut current: Vec<(f64, f64)> = vec![];
    if points.len() == 1 && inside(points[0]) {
        return vec![points.to_vec()];
    }
    for pair in points.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        // Liang-Barsky: the part of a + s (b - a), s in [0, 1], inside the rectangle.
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let (mut s0, mut s1) = (0.0f64, 1.0f64);
        let mut visible = true;
        for (p, q) in [
            (-dx, a.0 - x.0),
            (dx, x.1 - a.0),
            (-dy, a.1 - y.0),
            (dy, y.1 - a.1),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    visible = false;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    s0 = s0.max(r);
                } else {
                    s1 = s1.min(r);
                }
            }
        }
        if !visible || s0 > s1 {
            if !current.is_empty() {
                pieces.push(std::mem::take(&mut current));
            }
            continue;
        }
        // Whole-segment ends are kept exactly, cut ends are interpolated.
        let start = if s0 == 0.0 {
            a
        } else {
            (a.0 + s0 * dx, a.1 + s0 * dy)
        };
        let end = if s1 == 1.0 {
            b
        } else {
            (a.0 + s1 * dx, a.1 + s1 * dy)
        };
        if current.is_empty() || s0 > 0.0 {
            if !current.is_empty() {
                pieces.push(std::mem::take(&mut current));
            }
            current.push(start);
        }
        current.push(end);
        if s1 < 1.0 {
            pieces.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        pieces.push(current);
    }
    pieces
}

/// Marker shapes, cycled through with the colours so curves differ in grey print too.
#[derive(Debug, Clone, Copy)]
enum Marker {
    Circle,
    Square,
    Triangle,
    Diamond,
    TriangleDown,
}

impl Marker {
    fn nth(i: usize) -> Marker {
        [
            Marker::Circle,
            Marker::Square,
            Marker::Triangle,
            Marker::Diamond,
            Marker::TriangleDown,
        ][i % 5]
    }

    /// Vertices of the marker around (0, 0), in pixels.
    fn outline(self) -> Vec<(i32, i32)> {
        let r = MARKER_RADIUS;
        let polar = |count: usize, radius: f64, phase: f64| -> Vec<(i32, i32)> {
            (0..count)
                .map(|k| {
                    let a = phase + std::f64::consts::TAU * k as f64 / count as f64;
                    (
                        (radius * a.cos()).round() as i32,
                        (radius * a.sin()).round() as i32,
                    )
                })
                .collect()
        };
        use std::f64::consts::FRAC_PI_2;
        match self {
            Marker::Circle => polar(16, r, 0.0),
            Marker::Square => polar(4, r * 1.2, FRAC_PI_2 / 2.0),
            Marker::Triangle => polar(3, r * 1.3, -FRAC_PI_2),
            Marker::Diamond => polar(4, r * 1.3, 0.0),
            Marker::TriangleDown => polar(3, r * 1.3, FRAC_PI_2),
        }
    }
}

/// The corners a legend can go in, in order of preference.
const CORNERS: [SeriesLabelPosition; 4] = [
    SeriesLabelPosition::UpperRight,
    SeriesLabelPosition::UpperLeft,
    SeriesLabelPosition::LowerRight,
    SeriesLabelPosition::LowerLeft,
];

/// Something drawn in the plot, in pixels of the plotting area (y down): a point, or with
/// `filled` the whole column from the point down to the bottom (a bar).
#[derive(Debug, Clone, Copy)]
struct Ink {
    x: f64,
    y: f64,
    filled: bool,
}

/// Legend entries' geometry, as plotters lays it out: returns (width, height) in pixels.
fn legend_size(names: &[&str]) -> Result<(f64, f64), String> {
    let mut width = 0u32;
    let mut line = 0u32;
    for n in names {
        let (w, h) = text_size(n, LEGEND_SIZE, false)?;
        width = width.max(w);
        line = line.max(h);
    }
    let line = (line as f64).max(LEGEND_SIZE);
    // 30 px of glyph, 10 px margin on each side, lines 1.25 apart; a few pixels of slack.
    Ok((
        width as f64 + 30.0 + 20.0 + 4.0,
        line * (1.25 * names.len() as f64 - 0.25) + 20.0 + 4.0,
    ))
}

/// The legend box for `corner` in a plotting area of `area` pixels: (x0, y0, x1, y1).
fn legend_box(corner: &SeriesLabelPosition, legend: (f64, f64), area: (f64, f64)) -> [f64; 4] {
    let (w, h) = legend;
    let (aw, ah) = area;
    let right = matches!(
        corner,
        SeriesLabelPosition::UpperRight | SeriesLabelPosition::LowerRight
    );
    let upper = matches!(
        corner,
        SeriesLabelPosition::UpperRight | SeriesLabelPosition::UpperLeft
    );
    let x0 = if right { aw - w - 5.0 } else { 5.0 };
    let y0 = if upper { 5.0 } else { ah - h - 5.0 };
    [x0, y0, x0 + w, y0 + h]
}

/// How many ink points the legend box would cover (with a marker's radius of slack).
fn covered(ink: &[Ink], b: [f64; 4]) -> usize {
    let m = MARKER_RADIUS + 1.0;
    ink.iter()
        .filter(|p| {
            p.x >= b[0] - m && p.x <= b[2] + m && p.y <= b[3] + m && (p.filled || p.y >= b[1] - m)
        })
        .count()
}

/// Where the legend goes and how much the vertical axis must grow to make room for it.
struct LegendPlan {
    corner: SeriesLabelPosition,
    /// New top of the vertical range (drawing coordinates), if it has to be raised.
    raise_top_to: Option<f64>,
}

/// Picks the first corner where the legend covers no ink; if every corner covers some, picks
/// the upper corner needing least room and computes how high the vertical range must reach for
/// the ink under the box to sit below it (unless the range is fixed, `can_raise` false).
fn plan_legend(
    ink: &[Ink],
    legend: (f64, f64),
    area: (f64, f64),
    y: (f64, f64),
    can_raise: bool,
) -> LegendPlan {
    let mut best = (usize::MAX, SeriesLabelPosition::UpperRight);
    for corner in CORNERS {
        let n = covered(ink, legend_box(&corner, legend, area));
        if n == 0 {
            return LegendPlan {
                corner,
                raise_top_to: None,
            };
        }
        if n < best.0 {
            best = (n, corner);
        }
    }
    if !can_raise {
        return LegendPlan {
            corner: best.1,
            raise_top_to: None,
        };
    }
    // Highest ink (smallest pixel y) under each upper box.
    let mut choice: Option<(f64, SeriesLabelPosition)> = None;
    for corner in [
        SeriesLabelPosition::UpperRight,
        SeriesLabelPosition::UpperLeft,
    ] {
        let b = legend_box(&corner, legend, area);
        let m = MARKER_RADIUS + 1.0;
        let top = ink
            .iter()
            .filter(|p| p.x >= b[0] - m && p.x <= b[2] + m)
            .map(|p| p.y)
            .fold(f64::INFINITY, f64::min);
        if choice.as_ref().is_none_or(|(best_top, _)| top > *best_top) {
            choice = Some((top, corner));
        }
    }
    let (top_px, corner) = choice.expect("two corners were tried");
    let b = legend_box(&corner, legend, area);
    // Ink at pixel `top_px` has height fraction h = 1 - top_px / ah; it must end up at pixel
    // b[3] + slack, i.e. at height fraction 1 - (b[3] + slack) / ah of the new range.
    let ah = area.1;
    let h = (1.0 - top_px / ah).clamp(0.0, 1.0);
    let room = (1.0 - (b[3] + MARKER_RADIUS + 4.0) / ah).max(0.35);
    let (lo, hi) = y;
    let top = lo + (hi - lo) * h / room;
    LegendPlan {
        corner,
        raise_top_to: (top > hi).then_some(top),
    }
}

/// Where things go around the plotting area, in pixels.
struct Layout {
    /// Height of the band under the plot holding tick labels and the axis description.
    x_area: u32,
    /// Width of the band left of the plot holding tick labels and the axis description.
    y_area: u32,
    /// Right margin: room for half of the last tick label.
    right: u32,
    /// Width and height of the plotting area itself.
    plot: (f64, f64),
}

// Margins between the area under the title and the chart, in pixels.
const MARGIN_TOP: u32 = 8;
const MARGIN_LEFT: u32 = 4;
const MARGIN_BOTTOM: u32 = 4;

/// Lays out a chart with axes `x`, `y` in an area of `body` pixels (what is left under the
/// title), measuring the tick labels; errors if the labels leave no room for the plot.
fn layout(body: (u32, u32), x: &Axis, y: &Axis, x_desc: &str) -> Result<Layout, String> {
    let tick_h = text_size("10⁸", TICK_SIZE, false)?.1.max(TICK_SIZE as u32);
    let desc_h = text_size("Ag", DESC_SIZE, false)?.1.max(DESC_SIZE as u32);
    let x_area = tick_h + 12 + if x_desc.is_empty() { 0 } else { desc_h + 2 };
    let y_area = y.widest_label()? + 12 + desc_h + 6;
    let last_label = x
        .labels
        .last()
        .map_or(Ok((0, 0)), |l| text_size(l, TICK_SIZE, false))?;
    let right = (last_label.0 / 2 + 6).max(20);
    let plot = (
        body.0 as f64 - (MARGIN_LEFT + right + y_area) as f64,
        body.1 as f64 - (MARGIN_TOP + MARGIN_BOTTOM + x_area) as f64,
    );
    if plot.0 < 50.0 || plot.1 < 50.0 {
        return Err("the figure is too small for its labels".to_string());
    }
    Ok(Layout {
        x_area,
        y_area,
        right,
        plot,
    })
}

/// Maps drawing coordinates to pixels of the plotting area.
fn to_pixel(p: (f64, f64), x: &Axis, y: &Axis, plot: (f64, f64)) -> (f64, f64) {
    (
        (p.0 - x.lo) / (x.hi - x.lo) * plot.0,
        (1.0 - (p.1 - y.lo) / (y.hi - y.lo)) * plot.1,
    )
}

/// Samples a polyline (drawing coordinates) every few pixels, as ink.
fn polyline_ink(points: &[(f64, f64)], x: &Axis, y: &Axis, plot: (f64, f64), ink: &mut Vec<Ink>) {
    let px: Vec<(f64, f64)> = points.iter().map(|&p| to_pixel(p, x, y, plot)).collect();
    if let Some(&(x0, y0)) = px.first() {
        ink.push(Ink {
            x: x0,
            y: y0,
            filled: false,
        });
    }
    for pair in px.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        let steps = ((len / 3.0).ceil() as usize).clamp(1, 10_000);
        for k in 1..=steps {
            let s = k as f64 / steps as f64;
            ink.push(Ink {
                x: a.0 + s * (b.0 - a.0),
                y: a.1 + s * (b.1 - a.1),
                filled: false,
            });
        }
    }
}

/// The title font size: 22 px, smaller for a title too wide for the figure.
fn title_size(title: &str, width: u32) -> Result<f64, String> {
    let mut size = TITLE_SIZE;
    while size > 11.0 && text_size(title, size, true)?.0 + 2 * OUTER_MARGIN > width {
        size -= 1.0;
    }
    Ok(size)
}

/// Fills the background, draws the title and returns the area left below it.
fn title_area<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>, String> {
    root.fill(&WHITE).map_err(drawing)?;
    let inner = root.margin(OUTER_MARGIN, OUTER_MARGIN, OUTER_MARGIN, OUTER_MARGIN);
    if title.is_empty() {
        return Ok(inner);
    }
    let size = title_size(title, root.dim_in_pixel().0)?;
    inner
        .titled(title, (FONT, size, FontStyle::Bold))
        .map_err(drawing)
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<Ticked, Ticked>>;

/// Builds the chart on `body` with the given axes and draws the grid, ticks and axis labels.
fn frame<'a, DB: DrawingBackend>(
    body: &'a DrawingArea<DB, Shift>,
    x: &Axis,
    y: &Axis,
    desc: (&str, &str),
    x_grid: bool,
    x_tick_size: f64,
) -> Result<Chart<'a, DB>, String> {
    let (x_desc, y_desc) = desc;
    let lay = layout(body.dim_in_pixel(), x, y, x_desc)?;
    let mut chart = ChartBuilder::on(body)
        .margin_top(MARGIN_TOP)
        .margin_left(MARGIN_LEFT)
        .margin_bottom(MARGIN_BOTTOM)
        .margin_right(lay.right)
        .x_label_area_size(lay.x_area)
        .y_label_area_size(lay.y_area)
        .build_cartesian_2d(x.coord(), y.coord())
        .map_err(drawing)?;
    let x_fmt = |t: &f64| x.label(*t);
    let y_fmt = |t: &f64| y.label(*t);
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(x_desc)
        .y_desc(y_desc)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style((FONT, TICK_SIZE))
        .x_label_style((FONT, x_tick_size))
        .axis_desc_style((FONT, DESC_SIZE))
        .bold_line_style(BLACK.mix(0.12))
        .light_line_style(BLACK.mix(0.04))
        .axis_style(BLACK.mix(0.8));
    if !x_grid {
        mesh.disable_x_mesh();
    }
    mesh.draw().map_err(drawing)?;
    Ok(chart)
}

/// Draws the legend of `chart` in `corner`.
fn draw_legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    corner: SeriesLabelPosition,
) -> Result<(), String> {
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

/// A stroke of `color` and the standard width.
fn stroke(color: RGBColor) -> ShapeStyle {
    ShapeStyle {
        color: color.to_rgba(),
        filled: false,
        stroke_width: LINE_WIDTH,
    }
}

/// The legend glyph of a curve, as a closure for `SeriesAnno::legend`: a short line sample
/// (`dashed` or solid) with an optional `Marker` in its middle. A macro rather than a function
/// because the closure returns a composed element type that a signature cannot spell.
macro_rules! legend_glyph {
    ($color:expr, $marker:expr, $dashed:expr) => {{
        let (color, marker, dashed): (RGBColor, Option<Marker>, bool) = ($color, $marker, $dashed);
        move |(x, y): BackendCoord| {
            let style = stroke(color);
            let pieces: &[(i32, i32)] = if dashed {
                &[(0, 6), (9, 15), (18, 24)]
            } else {
                &[(0, 8), (8, 16), (16, 24)]
            };
            let line = EmptyElement::at((x, y))
                + PathElement::new(vec![(pieces[0].0, 0), (pieces[0].1, 0)], style)
                + PathElement::new(vec![(pieces[1].0, 0), (pieces[1].1, 0)], style)
                + PathElement::new(vec![(pieces[2].0, 0), (pieces[2].1, 0)], style);
            // Without a marker the polygon is empty and transparent: backends skip it.
            let (dot, fill): (Vec<(i32, i32)>, ShapeStyle) = match marker {
                Some(m) => (
                    m.outline()
                        .into_iter()
                        .map(|(dx, dy)| (dx + 12, dy))
                        .collect(),
                    color.filled(),
                ),
                None => (vec![], TRANSPARENT.filled()),
            };
            line + Polygon::new(dot, fill)
        }
    }};
}

/// The legend glyph of a bar-like series, as a closure: a filled swatch with an outline.
macro_rules! swatch {
    ($color:expr, $alpha:expr) => {{
        let (color, alpha): (RGBColor, f64) = ($color, $alpha);
        move |(x, y): BackendCoord| {
            EmptyElement::at((x, y))
                + Rectangle::new([(0, -6), (24, 6)], color.mix(alpha).filled())
                + Rectangle::new([(0, -6), (24, 6)], stroke(color).stroke_width(1))
        }
    }};
}

// ---------------------------------------------------------------------------------------------
// Line charts.

/// A line chart whose points have been mapped to drawing coordinates.
struct PreparedLines<'c> {
    chart: &'c LineChart<'c>,
    /// Per series, its drawable points in drawing coordinates.
    curves: Vec<Vec<(f64, f64)>>,
    x_extent: (f64, f64),
    y_extent: (f64, f64),
}

/// Smallest and largest of `values`.
fn extent(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values.fold(None, |acc, v| match acc {
        None => Some((v, v)),
        Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
    })
}

impl LineChart<'_> {
    /// Writes `dir/stem.svg` (for the book) and `dir/stem.png` (for a quick look).
    pub fn write_svg_and_png(&self, dir: &Path, stem: &str) -> Result<(), PlotError> {
        self.write(&dir.join(format!("{stem}.svg")))?;
        self.write(&dir.join(format!("{stem}.png")))
    }

    /// Draws the chart and writes it to `path`; the extension (`.svg` or `.png`) picks the
    /// format. Non-finite points, and on log axes points with a coordinate that is not
    /// positive, are skipped; it is an error if no point is left, or the path is unusable.
    pub fn write(&self, path: &Path) -> Result<(), PlotError> {
        let prepared = self.prepare().map_err(|message| PlotError {
            path: path.to_path_buf(),
            message,
        })?;
        render(path, self.size, &prepared)
    }

    fn prepare(&self) -> Result<PreparedLines<'_>, String> {
        if self.series.is_empty() {
            return Err("no series to draw".to_string());
        }
        let curves: Vec<Vec<(f64, f64)>> = self
            .series
            .iter()
            .map(|s| {
                s.points
                    .iter()
                    .filter_map(|&(x, y)| Some((to_axis(x, self.log_x)?, to_axis(y, self.log_y)?)))
                    .collect()
            })
            .collect();
        let all = || curves.iter().flatten();
        let (Some(x_extent), Some(y_extent)) =
            (extent(all().map(|p| p.0)), extent(all().map(|p| p.1)))
        else {
            let log = if self.log_x || self.log_y {
                " or not positive on a log axis"
            } else {
                ""
            };
            return Err(format!(
                "nothing to draw: every point of every series is non-finite{log}"
            ));
        };
        Ok(PreparedLines {
            chart: self,
            curves,
            x_extent,
            y_extent,
        })
    }
}

impl Figure for PreparedLines<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let c = self.chart;
        let body = title_area(root, c.title)?;
        let x = Axis::fit(c.log_x, self.x_extent, 0.03, c.x_range)?;
        let mut y = Axis::fit(c.log_y, self.y_extent, 0.05, c.y_range)?;
        let plot = layout(body.dim_in_pixel(), &x, &y, c.x_label)?.plot;

        // Step 1: cut curves to the axes and note where ink falls, for the legend.
        let pieces: Vec<Vec<Vec<(f64, f64)>>> = self
            .curves
            .iter()
            .map(|curve| clip_polyline(curve, (x.lo, x.hi), (y.lo, y.hi)))
            .collect();
        let mut ink = vec![];
        for (s, (curve, parts)) in c.series.iter().zip(self.curves.iter().zip(&pieces)) {
            for part in parts {
                polyline_ink(part, &x, &y, plot, &mut ink);
            }
            if s.markers {
                for &p in curve {
                    let (px, py) = to_pixel(p, &x, &y, plot);
                    ink.push(Ink {
                        x: px,
                        y: py,
                        filled: false,
                    });
                }
            }
        }

        // Step 2: choose the legend corner, raising the top of the plot if it must.
        let names: Vec<&str> = c
            .series
            .iter()
            .map(|s| s.name.as_str())
            .filter(|n| !n.is_empty())
            .collect();
        let mut corner = None;
        if !names.is_empty() {
            let plan = plan_legend(
                &ink,
                legend_size(&names)?,
                plot,
                (y.lo, y.hi),
                c.y_range.is_none(),
            );
            if let Some(top) = plan.raise_top_to {
                y = if c.log_y {
                    Axis::log(y.lo, top)
                } else {
                    Axis::linear(y.lo, top)
                };
            }
            corner = Some(plan.corner);
        }

        // Step 3: axes, then each curve with its markers, then the legend.
        let mut chart = frame(&body, &x, &y, (c.x_label, c.y_label), true, TICK_SIZE)?;
        for (i, (s, (curve, parts))) in c
            .series
            .iter()
            .zip(self.curves.iter().zip(&pieces))
            .enumerate()
        {
            let color = PALETTE[i % PALETTE.len()];
            let marker = s.markers.then(|| Marker::nth(i));
            if !s.name.is_empty() {
                chart
                    .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                    .map_err(drawing)?
                    .label(s.name.as_str())
                    .legend(legend_glyph!(color, marker, s.dashed));
            }
            for part in parts {
                if s.dashed {
                    chart
                        .draw_series(DashedLineSeries::new(
                            part.iter().copied(),
                            9,
                            6,
                            stroke(color),
                        ))
                        .map_err(drawing)?;
                } else {
                    chart
                        .draw_series(LineSeries::new(part.iter().copied(), stroke(color)))
                        .map_err(drawing)?;
                }
            }
            if let Some(m) = marker {
                let outline = m.outline();
                // A thin white ring keeps overlapping markers apart.
                let mut ring = outline.clone();
                ring.push(outline[0]);
                let inside = curve
                    .iter()
                    .filter(|p| p.0 >= x.lo && p.0 <= x.hi && p.1 >= y.lo && p.1 <= y.hi);
                chart
                    .draw_series(inside.map(|&p| {
                        EmptyElement::at(p)
                            + Polygon::new(outline.clone(), color.filled())
                            + PathElement::new(ring.clone(), WHITE.stroke_width(1))
                    }))
                    .map_err(drawing)?;
            }
        }
        if let Some(corner) = corner {
            draw_legend(&mut chart, corner)?;
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// Histograms.

/// A histogram whose bins have been checked, with the exact density sampled.
struct PreparedHistogram<'c> {
    chart: &'c HistogramChart<'c>,
    pdf: Vec<(f64, f64)>,
    top: f64,
}

impl HistogramChart<'_> {
    /// Draws the histogram and writes it to `path` (`.svg` or `.png`). Errors if the bins are
    /// malformed (lengths, order, non-finite or negative values) or the exact density has no
    /// finite value over the bins.
    pub fn write(&self, path: &Path) -> Result<(), PlotError> {
        let prepared = self.prepare().map_err(|message| PlotError {
            path: path.to_path_buf(),
            message,
        })?;
        render(path, self.size, &prepared)
    }

    fn prepare(&self) -> Result<PreparedHistogram<'_>, String> {
        let (edges, density) = (self.bin_edges, self.density);
        if density.is_empty() {
            return Err("the histogram has no bins".to_string());
        }
        if edges.len() != density.len() + 1 {
            return Err(format!(
                "{} bin edges for {} densities (need one edge more than densities)",
                edges.len(),
                density.len()
            ));
        }
        if let Some(i) = edges.iter().position(|e| !e.is_finite()) {
            return Err(format!("bin edge {i} is {}", edges[i]));
        }
        if let Some(i) = edges.windows(2).position(|w| w[1] <= w[0]) {
            return Err(format!(
                "bin edges must increase, but edge {} = {} is not above edge {i} = {}",
                i + 1,
                edges[i + 1],
                edges[i]
            ));
        }
        if let Some(i) = density.iter().position(|d| !d.is_finite() || *d < 0.0) {
            return Err(format!(
                "density of bin {i} is {} (must be finite and not negative)",
                density[i]
            ));
        }
        let (a, b) = (edges[0], edges[edges.len() - 1]);
        let mut pdf = vec![];
        if let Some(f) = self.exact_pdf {
            pdf = (0..PDF_SAMPLES)
                .map(|k| {
                    let x = a + (b - a) * k as f64 / (PDF_SAMPLES - 1) as f64;
                    (x, f(x))
                })
                .filter(|p| p.1.is_finite())
                .collect();
            if pdf.is_empty() {
                return Err(format!("the exact pdf has no finite value on [{a}, {b}]"));
            }
        }
        // Height: the tallest bar, or the exact curve, but a spike of the exact density
        // (e.g. an integrable pole) is cut at three times the tallest bar.
        let d_max = density.iter().copied().fold(0.0, f64::max);
        let p_max = pdf.iter().map(|p| p.1).fold(0.0, f64::max);
        let top = if d_max > 0.0 {
            d_max.max(p_max.min(3.0 * d_max))
        } else if p_max > 0.0 {
            p_max
        } else {
            1.0
        };
        Ok(PreparedHistogram {
            chart: self,
            pdf,
            top,
        })
    }
}

impl Figure for PreparedHistogram<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let c = self.chart;
        let (edges, density) = (c.bin_edges, c.density);
        let y_label = if c.y_label.is_empty() {
            "density"
        } else {
            c.y_label
        };
        let estimate = if c.estimate_name.is_empty() {
            "estimate"
        } else {
            c.estimate_name
        };
        let exact = if c.exact_name.is_empty() {
            "exact pdf"
        } else {
            c.exact_name
        };
        let body = title_area(root, c.title)?;
        let (a, b) = (edges[0], edges[edges.len() - 1]);
        let x = Axis::fit(false, (a, b), 0.02, None)?;
        let mut y = Axis::linear(0.0, self.top * 1.05);
        let plot = layout(body.dim_in_pixel(), &x, &y, c.x_label)?.plot;

        // Step 1: ink of the bars (filled columns) and of the exact curve.
        let mut ink = vec![];
        for (w, &d) in edges.windows(2).zip(density) {
            let (x0, top) = to_pixel((w[0], d), &x, &y, plot);
            let x1 = to_pixel((w[1], d), &x, &y, plot).0;
            let steps = (((x1 - x0) / 3.0).ceil() as usize).clamp(1, 10_000);
            for k in 0..=steps {
                ink.push(Ink {
                    x: x0 + (x1 - x0) * k as f64 / steps as f64,
                    y: top,
                    filled: true,
                });
            }
        }
        let pdf_pieces = clip_polyline(&self.pdf, (x.lo, x.hi), (y.lo, y.hi));
        for part in &pdf_pieces {
            polyline_ink(part, &x, &y, plot, &mut ink);
        }

        // Step 2: the legend goes in an upper corner, above the bars.
        let names: Vec<&str> = if self.pdf.is_empty() {
            vec![estimate]
        } else {
            vec![estimate, exact]
        };
        let plan = plan_legend(&ink, legend_size(&names)?, plot, (y.lo, y.hi), true);
        let mut pdf_pieces = pdf_pieces;
        if let Some(top) = plan.raise_top_to {
            y = Axis::linear(0.0, top);
            pdf_pieces = clip_polyline(&self.pdf, (x.lo, x.hi), (y.lo, y.hi));
        }

        // Step 3: bars, their outline as a staircase, the exact curve, the legend.
        let mut chart = frame(&body, &x, &y, (c.x_label, y_label), true, TICK_SIZE)?;
        let bar = PALETTE[0];
        chart
            .draw_series(edges.windows(2).zip(density).map(|(w, &d)| {
                Rectangle::new([(w[0], 0.0), (w[1], d.min(y.hi))], bar.mix(0.3).filled())
            }))
            .map_err(drawing)?
            .label(estimate)
            .legend(swatch!(bar, 0.3));
        let mut stairs = vec![(a, 0.0)];
        for (w, &d) in edges.windows(2).zip(density) {
            stairs.push((w[0], d.min(y.hi)));
            stairs.push((w[1], d.min(y.hi)));
        }
        stairs.push((b, 0.0));
        chart
            .draw_series(LineSeries::new(stairs, bar.stroke_width(1)))
            .map_err(drawing)?;
        if !self.pdf.is_empty() {
            let curve = PALETTE[1];
            chart
                .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                .map_err(drawing)?
                .label(exact)
                .legend(legend_glyph!(curve, None, false));
            for part in pdf_pieces {
                chart
                    .draw_series(LineSeries::new(part, stroke(curve)))
                    .map_err(drawing)?;
            }
        }
        draw_legend(&mut chart, plan.corner)
    }
}

// ---------------------------------------------------------------------------------------------
// Bar charts.

/// A bar chart whose values have been checked.
struct PreparedBars<'c> {
    chart: &'c BarChart<'c>,
    /// Lowest and highest ink (bar ends, error-bar ends, reference and zero).
    y_extent: (f64, f64),
}

/// Font size of the values printed on bars.
const VALUE_SIZE: f64 = 12.0;

impl BarChart<'_> {
    /// Writes `dir/stem.svg` (for the book) and `dir/stem.png` (for a quick look).
    pub fn write_svg_and_png(&self, dir: &Path, stem: &str) -> Result<(), PlotError> {
        self.write(&dir.join(format!("{stem}.svg")))?;
        self.write(&dir.join(format!("{stem}.png")))
    }

    /// Draws the bars and writes them to `path` (`.svg` or `.png`). Errors if there are no
    /// categories or groups, lengths do not match, or no value is finite.
    pub fn write(&self, path: &Path) -> Result<(), PlotError> {
        let prepared = self.prepare().map_err(|message| PlotError {
            path: path.to_path_buf(),
            message,
        })?;
        render(path, self.size, &prepared)
    }

    fn prepare(&self) -> Result<PreparedBars<'_>, String> {
        let n = self.categories.len();
        if n == 0 {
            return Err("the bar chart has no categories".to_string());
        }
        if self.groups.is_empty() {
            return Err("the bar chart has no values".to_string());
        }
        let mut ends = vec![0.0];
        for g in self.groups {
            if g.values.len() != n {
                return Err(format!(
                    "group \"{}\" has {} values for {n} categories",
                    g.name,
                    g.values.len()
                ));
            }
            if let Some(errors) = &g.errors {
                if errors.len() != n {
                    return Err(format!(
                        "group \"{}\" has {} error bars for {n} categories",
                        g.name,
                        errors.len()
                    ));
                }
                if let Some(i) = errors.iter().position(|e| !e.is_finite() || *e < 0.0) {
                    return Err(format!(
                        "group \"{}\": error bar {i} is {} (must be finite and not negative)",
                        g.name, errors[i]
                    ));
                }
            }
            for (i, &v) in g.values.iter().enumerate() {
                if v.is_finite() {
                    let e = g.errors.as_ref().map_or(0.0, |e| e[i]);
                    ends.extend([v - e, v + e]);
                }
            }
        }
        if ends.len() == 1 {
            return Err("nothing to draw: every bar value is non-finite".to_string());
        }
        if let Some((name, r)) = self.reference {
            if !r.is_finite() {
                return Err(format!("reference \"{name}\" is {r}"));
            }
            ends.push(r);
        }
        let y_extent = extent(ends.into_iter()).expect("ends holds zero");
        Ok(PreparedBars {
            chart: self,
            y_extent,
        })
    }
}

/// Horizontal span `(left, right)` of bar `j` of `groups` in category `i`.
fn bar_span(i: usize, j: usize, groups: usize) -> (f64, f64) {
    let width = 0.8 / groups as f64;
    let gap = if groups > 1 { 0.06 * width } else { 0.0 };
    let left = i as f64 - 0.4 + j as f64 * width;
    (left + gap, left + width - gap)
}

impl Figure for PreparedBars<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let c = self.chart;
        let n = c.categories.len();
        let body = title_area(root, c.title)?;
        let x = Axis {
            log: false,
            lo: -0.5,
            hi: n as f64 - 0.5,
            major: (0..n).map(|i| i as f64).collect(),
            labels: c.categories.to_vec(),
            minor: vec![],
        };
        let (lo, hi) = self.y_extent;
        // All bars zero and no reference: show 0 to 1.
        let hi = if hi > lo { hi } else { lo + 1.0 };
        let span = hi - lo;
        let mut y = match c.y_range {
            Some(r) => Axis::fit(false, (lo, hi), 0.0, Some(r))?,
            None => Axis::linear(
                if lo < 0.0 { lo - 0.05 * span } else { 0.0 },
                hi + 0.05 * span,
            ),
        };
        let lay = layout(body.dim_in_pixel(), &x, &y, c.x_label)?;
        let plot = lay.plot;

        // Category labels shrink (down to 10 px) when they would run into each other.
        let slot = plot.0 / n as f64;
        let mut x_tick = TICK_SIZE;
        while x_tick > 10.0 && x.widest_label()? as f64 * x_tick / TICK_SIZE > slot - 6.0 {
            x_tick -= 1.0;
        }

        // Values are printed only if they fit across their bars.
        let bar_px = slot * (bar_span(0, 0, c.groups.len()).1 - bar_span(0, 0, c.groups.len()).0);
        let text = |v: f64| short_number(v, 3);
        let mut widest_value = 0;
        let mut value_h = 0;
        for g in c.groups {
            for &v in g.values.iter().filter(|v| v.is_finite()) {
                let (w, h) = text_size(&text(v), VALUE_SIZE, false)?;
                widest_value = widest_value.max(w);
                value_h = value_h.max(h);
            }
        }
        let show_values = c.show_values && (widest_value as f64) <= bar_px + 8.0;

        // Step 1: make room above the highest bar for its printed value.
        if show_values && c.y_range.is_none() {
            let room = (1.0 - (value_h as f64 + 8.0) / plot.1).max(0.5);
            let top = y.lo + (hi - y.lo) / room;
            if top > y.hi {
                y = Axis::linear(y.lo, top);
            }
        }

        // Step 2: the ink of bars, printed values and reference line; then the legend plan.
        let base = 0.0f64.clamp(y.lo, y.hi);
        let mut ink = vec![];
        for (j, g) in c.groups.iter().enumerate() {
            for (i, &v) in g.values.iter().enumerate().filter(|(_, v)| v.is_finite()) {
                let (l, r) = bar_span(i, j, c.groups.len());
                let e = g.errors.as_ref().map_or(0.0, |e| e[i]);
                let mut top = to_pixel((l, v.max(base) + e), &x, &y, plot).1;
                if show_values {
                    top -= value_h as f64 + 6.0;
                }
                let (pl, pr) = (
                    to_pixel((l, 0.0), &x, &y, plot).0,
                    to_pixel((r, 0.0), &x, &y, plot).0,
                );
                let steps = (((pr - pl) / 3.0).ceil() as usize).clamp(1, 10_000);
                for k in 0..=steps {
                    ink.push(Ink {
                        x: pl + (pr - pl) * k as f64 / steps as f64,
                        y: top,
                        filled: true,
                    });
                }
            }
        }
        if let Some((_, r)) = c.reference {
            polyline_ink(&[(x.lo, r), (x.hi, r)], &x, &y, plot, &mut ink);
        }
        let mut names: Vec<&str> = vec![];
        if c.groups.len() > 1 {
            names.extend(c.groups.iter().map(|g| g.name.as_str()));
        }
        if let Some((name, _)) = c.reference {
            names.push(name);
        }
        names.retain(|n| !n.is_empty());
        let mut corner = None;
        if !names.is_empty() {
            let plan = plan_legend(
                &ink,
                legend_size(&names)?,
                plot,
                (y.lo, y.hi),
                c.y_range.is_none(),
            );
            if let Some(top) = plan.raise_top_to {
                y = Axis::linear(y.lo, top);
            }
            corner = Some(plan.corner);
        }

        // Step 3: axes, bars, error bars, values, reference line and legend.
        let mut chart = frame(&body, &x, &y, (c.x_label, c.y_label), false, x_tick)?;
        let clamp = |v: f64| v.clamp(y.lo, y.hi);
        for (j, g) in c.groups.iter().enumerate() {
            let color = PALETTE[j % PALETTE.len()];
            let finite = || g.values.iter().enumerate().filter(|(_, v)| v.is_finite());
            let anno = chart
                .draw_series(finite().map(|(i, &v)| {
                    let (l, r) = bar_span(i, j, c.groups.len());
                    Rectangle::new([(l, base), (r, clamp(v))], color.mix(0.75).filled())
                }))
                .map_err(drawing)?;
            if c.groups.len() > 1 && !g.name.is_empty() {
                anno.label(g.name.as_str()).legend(swatch!(color, 0.75));
            }
            chart
                .draw_series(finite().map(|(i, &v)| {
                    let (l, r) = bar_span(i, j, c.groups.len());
                    Rectangle::new([(l, base), (r, clamp(v))], stroke(color).stroke_width(1))
                }))
                .map_err(drawing)?;
            if let Some(errors) = &g.errors {
                for (i, &v) in finite() {
                    let (l, r) = bar_span(i, j, c.groups.len());
                    let (mid, cap) = ((l + r) / 2.0, (r - l) * 0.2);
                    let (e0, e1) = (clamp(v - errors[i]), clamp(v + errors[i]));
                    let style = stroke(BLACK).stroke_width(1);
                    for line in [
                        vec![(mid, e0), (mid, e1)],
                        vec![(mid - cap, e0), (mid + cap, e0)],
                        vec![(mid - cap, e1), (mid + cap, e1)],
                    ] {
                        chart
                            .draw_series(std::iter::once(PathElement::new(line, style)))
                            .map_err(drawing)?;
                    }
                }
            }
        }
        if let Some((name, r)) = c.reference {
            let anno = chart
                .draw_series(DashedLineSeries::new(
                    [(x.lo, r), (x.hi, r)],
                    9,
                    6,
                    stroke(REFERENCE_COLOR),
                ))
                .map_err(drawing)?;
            if !name.is_empty() {
                anno.label(name)
                    .legend(legend_glyph!(REFERENCE_COLOR, None, true));
            }
        }
        // Values last, on a white backing, so that the reference line cannot hide them.
        if show_values {
            let style = TextStyle::from((FONT, VALUE_SIZE).into_font())
                .pos(Pos::new(HPos::Center, VPos::Bottom));
            for (j, g) in c.groups.iter().enumerate() {
                let mut labels = vec![];
                for (i, &v) in g.values.iter().enumerate() {
                    if !(y.lo..=y.hi).contains(&v) {
                        continue;
                    }
                    let (l, r) = bar_span(i, j, c.groups.len());
                    let e = g.errors.as_ref().map_or(0.0, |e| e[i]);
                    let at = ((l + r) / 2.0, clamp(v.max(base) + e));
                    let label = text(v);
                    let (w, h) = text_size(&label, VALUE_SIZE, false)?;
                    let (w, h) = (w as i32 / 2 + 2, h as i32);
                    labels.push(
                        EmptyElement::at(at)
                            + Rectangle::new([(-w, -h - 7), (w, -3)], WHITE.mix(0.85).filled())
                            + Text::new(label, (0, -4), style.clone()),
                    );
                }
                chart.draw_series(labels).map_err(drawing)?;
            }
        }
        if let Some(corner) = corner {
            draw_legend(&mut chart, corner)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh, empty directory for one test's figures.
    fn scratch_dir(test: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("metropolis-plot-{}-{test}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("create test directory");
        dir
    }

    /// The file names in `dir`, sorted.
    fn listing(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .expect("read test directory")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    /// The trimmed contents of every `<text>` element of an SVG document.
    fn svg_texts(svg: &str) -> Vec<String> {
        let mut texts = vec![];
        let mut rest = svg;
        while let Some(start) = rest.find("<text") {
            let after = &rest[start..];
            let open_end = after.find('>').expect("unterminated <text> tag") + 1;
            let close = after.find("</text>").expect("missing </text>");
            texts.push(after[open_end..close].trim().to_string());
            rest = &after[close..];
        }
        texts
    }

    /// Checks that `path` holds one complete SVG document with the given strings as text.
    fn assert_svg(path: &Path, texts: &[&str]) {
        let svg = std::fs::read_to_string(path).expect("read SVG");
        assert!(
            svg.starts_with("<svg"),
            "{} does not start with <svg",
            path.display()
        );
        assert!(
            svg.trim_end().ends_with("</svg>"),
            "{} is not closed",
            path.display()
        );
        assert_eq!(svg.matches("<svg").count(), 1);
        let found = svg_texts(&svg);
        for t in texts {
            assert!(
                found.iter().any(|f| f == t),
                "{}: no <text> element reads {t:?}; texts are {found:?}",
                path.display()
            );
        }
    }

    /// Checks that `path` is a PNG of `size` pixels that is not one flat colour.
    fn assert_png(path: &Path, size: (u32, u32)) {
        let image = image::open(path).expect("decode PNG").to_rgb8();
        assert_eq!(image.dimensions(), size, "{}", path.display());
        let first = *image.get_pixel(0, 0);
        let dark = image
            .pixels()
            .filter(|p| p.0.iter().all(|&c| c < 100))
            .count();
        assert!(
            image.pixels().any(|p| *p != first) && dark > 500,
            "{} looks blank ({dark} dark pixels)",
            path.display()
        );
    }

    fn error_curves() -> Vec<Series> {
        let n: Vec<f64> = (0..12)
            .map(|k| 10f64.powf(2.0 + k as f64 * 5.0 / 11.0))
            .collect();
        vec![
            Series::new(
                "independent",
                n.iter().map(|&n| (n, 0.5 / n.sqrt())).collect(),
            ),
            Series::new(
                "Metropolis",
                n.iter().map(|&n| (n, 2.0 / n.sqrt())).collect(),
            ),
            Series::guide(
                "slope -1/2",
                n.iter().map(|&n| (n, 1.0 / n.sqrt())).collect(),
            ),
        ]
    }

    #[test]
    fn line_chart_writes_svg_and_png() {
        let dir = scratch_dir("line");
        let series = error_curves();
        let svg = dir.join("error.svg");
        line_chart(
            &svg,
            "Error versus steps",
            "steps",
            "RMS error",
            &series,
            true,
            true,
        )
        .expect("SVG line chart");
        assert_svg(
            &svg,
            &[
                "Error versus steps",
                "steps",
                "RMS error",
                "independent",
                "Metropolis",
                "slope -1/2",
                "10²",
                "10⁷",
            ],
        );
        let png = dir.join("error.png");
        LineChart {
            title: "Error versus steps",
            x_label: "steps",
            y_label: "RMS error",
            series: &series,
            log_x: true,
            log_y: true,
            size: (640, 400),
            ..Default::default()
        }
        .write(&png)
        .expect("PNG line chart");
        assert_png(&png, (640, 400));
        // No temporary file is left beside the figures.
        assert_eq!(listing(&dir), ["error.png", "error.svg"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn histogram_chart_writes_svg_and_png() {
        let dir = scratch_dir("histogram");
        let edges: Vec<f64> = (0..=20).map(|i| i as f64 / 20.0).collect();
        let density: Vec<f64> = (0..20).map(|i| 2.0 * (i as f64 + 0.5) / 20.0).collect();
        let pdf = |x: f64| 2.0 * x;
        let svg = dir.join("hist.svg");
        histogram_chart(&svg, "Density 2x", "x", &edges, &density, Some(&pdf)).expect("SVG");
        assert_svg(
            &svg,
            &["Density 2x", "x", "density", "estimate", "exact pdf"],
        );
        let png = dir.join("hist.png");
        HistogramChart {
            title: "Density 2x",
            x_label: "x",
            bin_edges: &edges,
            density: &density,
            exact_pdf: Some(&pdf),
            size: (700, 450),
            ..Default::default()
        }
        .write(&png)
        .expect("PNG");
        assert_png(&png, (700, 450));
        assert_eq!(listing(&dir), ["hist.png", "hist.svg"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn bar_chart_writes_svg_and_png() {
        let dir = scratch_dir("bars");
        let bars: Vec<(String, f64)> = [("uniform", 0.901), ("flip", 0.899), ("lazy", 0.905)]
            .iter()
            .map(|&(l, v)| (l.to_string(), v))
            .collect();
        let svg = dir.join("bars.svg");
        bar_chart(
            &svg,
            "Time in state a",
            "fraction",
            &bars,
            Some(("exact 0.9", 0.9)),
        )
        .expect("SVG");
        assert_svg(
            &svg,
            &[
                "Time in state a",
                "fraction",
                "uniform",
                "flip",
                "lazy",
                "exact 0.9",
                "0.901",
            ],
        );
        // Grouped bars with error bars, as PNG.
        let categories: Vec<String> = ["uniform", "flip"].iter().map(|s| s.to_string()).collect();
        let groups = [
            BarGroup {
                name: "plain".into(),
                values: vec![0.901, 0.899],
                errors: Some(vec![0.004, 0.005]),
            },
            BarGroup {
                name: "expected values".into(),
                values: vec![0.9003, 0.8998],
                errors: None,
            },
        ];
        let chart = BarChart {
            title: "Plain versus expected values",
            y_label: "estimate",
            categories: &categories,
            groups: &groups,
            reference: Some(("exact", 0.9)),
            size: (600, 420),
            ..Default::default()
        };
        let png = dir.join("grouped.png");
        chart.write(&png).expect("PNG");
        assert_png(&png, (600, 420));
        let grouped_svg = dir.join("grouped.svg");
        chart.write(&grouped_svg).expect("SVG");
        assert_svg(&grouped_svg, &["plain", "expected values", "exact"]);
        assert_eq!(listing(&dir), ["bars.svg", "grouped.png", "grouped.svg"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn log_axes_skip_non_positive_and_non_finite_points() {
        let series = [Series::new(
            "s",
            vec![
                (10.0, 1.0),
                (0.0, 1.0),
                (-5.0, 2.0),
                (100.0, 0.0),
                (1000.0, -3.0),
                (f64::NAN, 1.0),
                (1e4, f64::INFINITY),
                (1e5, 1e-3),
            ],
        )];
        let chart = LineChart {
            series: &series,
            log_x: true,
            log_y: true,
            ..Default::default()
        };
        let prepared = chart.prepare().expect("two points survive");
        assert_eq!(prepared.curves, [vec![(1.0, 0.0), (5.0, -3.0)]]);
        assert_eq!(prepared.x_extent, (1.0, 5.0));
        assert_eq!(prepared.y_extent, (-3.0, 0.0));
        // On linear axes the zero and negative points stay.
        let linear = LineChart {
            series: &series,
            ..Default::default()
        };
        assert_eq!(linear.prepare().expect("linear").curves[0].len(), 6);
        // And the figure is written.
        let dir = scratch_dir("logskip");
        chart.write(&dir.join("skip.png")).expect("write");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn nothing_drawable_is_an_error_naming_the_file() {
        let dir = scratch_dir("nan");
        let path = dir.join("nan.svg");
        let nan = [Series::new("nan", vec![(f64::NAN, 1.0), (2.0, f64::NAN)])];
        let err = line_chart(&path, "t", "x", "y", &nan, false, false).unwrap_err();
        assert_eq!(err.path, path);
        assert!(err.to_string().contains("nan.svg"), "{err}");
        assert!(err.message.contains("non-finite"), "{err}");
        // Positive-only data on a log axis: all points below zero fail too.
        let negative = [Series::new("neg", vec![(1.0, -1.0), (2.0, 0.0)])];
        let err = line_chart(&path, "t", "x", "y", &negative, false, true).unwrap_err();
        assert!(err.message.contains("log axis"), "{err}");
        let err = line_chart(&path, "t", "x", "y", &[], false, false).unwrap_err();
        assert!(err.message.contains("no series"), "{err}");
        let bars = [("a".to_string(), f64::NAN)];
        let err = bar_chart(&path, "t", "y", &bars, None).unwrap_err();
        assert!(
            err.message.contains("non-finite") && err.path == path,
            "{err}"
        );
        assert!(
            listing(&dir).is_empty(),
            "a failed figure left {:?}",
            listing(&dir)
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn unknown_or_missing_extension_is_an_error() {
        let dir = scratch_dir("ext");
        let series = error_curves();
        for name in ["figure.jpg", "figure", "figure.svg.txt"] {
            let path = dir.join(name);
            let err = line_chart(&path, "t", "x", "y", &series, true, true).unwrap_err();
            assert_eq!(err.path, path);
            assert!(err.message.contains(".svg or .png"), "{err}");
        }
        // Upper case is accepted.
        line_chart(&dir.join("upper.PNG"), "t", "x", "y", &series, true, true).expect("PNG");
        assert_eq!(listing(&dir), ["upper.PNG"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn bad_histograms_and_bars_are_errors() {
        let path = Path::new("never-written.svg");
        let one = |edges: &[f64], density: &[f64], pdf: Option<&dyn Fn(f64) -> f64>| {
            histogram_chart(path, "t", "x", edges, density, pdf)
                .unwrap_err()
                .message
        };
        assert!(one(&[0.0, 1.0], &[], None).contains("no bins"));
        assert!(one(&[0.0, 1.0], &[1.0, 2.0], None).contains("2 bin edges for 2 densities"));
        assert!(one(&[0.0, 1.0, 1.0], &[1.0, 2.0], None).contains("must increase"));
        assert!(one(&[0.0, f64::NAN, 2.0], &[1.0, 2.0], None).contains("edge 1"));
        assert!(one(&[0.0, 1.0, 2.0], &[1.0, -2.0], None).contains("bin 1"));
        let nan_pdf = |_: f64| f64::NAN;
        assert!(one(&[0.0, 1.0], &[1.0], Some(&nan_pdf)).contains("no finite value"));

        let categories = ["a".to_string(), "b".to_string()];
        let short = [BarGroup {
            name: "g".into(),
            values: vec![1.0],
            errors: None,
        }];
        let chart = BarChart {
            categories: &categories,
            groups: &short,
            ..Default::default()
        };
        assert!(
            chart
                .write(path)
                .unwrap_err()
                .message
                .contains("1 values for 2")
        );
        let bad_errors = [BarGroup {
            name: "g".into(),
            values: vec![1.0, 2.0],
            errors: Some(vec![0.1, -0.1]),
        }];
        let chart = BarChart {
            categories: &categories,
            groups: &bad_errors,
            ..Default::default()
        };
        assert!(
            chart
                .write(path)
                .unwrap_err()
                .message
                .contains("error bar 1")
        );
        assert!(!path.exists());
    }

    #[test]
    fn missing_directory_is_an_error_naming_the_file() {
        let dir = scratch_dir("missing");
        let path = dir.join("no-such-folder").join("error.svg");
        let err = line_chart(&path, "t", "x", "y", &error_curves(), true, true).unwrap_err();
        assert_eq!(err.path, path);
        assert!(err.to_string().contains("error.svg"), "{err}");
        assert!(listing(&dir).is_empty());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn log_ticks_sit_on_decades() {
        let axis = Axis::log(1.9, 7.1);
        assert_eq!(axis.major, [2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
        assert_eq!(axis.labels, ["10²", "10³", "10⁴", "10⁵", "10⁶", "10⁷"]);
        // Minor lines at 2..9 times each decade, none outside the range.
        assert!(axis.minor.iter().all(|&t| (1.9..=7.1).contains(&t)));
        assert!(
            axis.minor
                .iter()
                .any(|&t| (t - 5.0f64.log10() - 3.0).abs() < 1e-12)
        );
        // Negative exponents.
        assert_eq!(
            Axis::log(-4.2, -0.9).labels,
            ["10⁻⁴", "10⁻³", "10⁻²", "10⁻¹"]
        );
        // Very wide ranges label every k-th decade, at most ten or so labels.
        let wide = Axis::log(-300.0, 0.0);
        assert!((5..=11).contains(&wide.labels.len()), "{:?}", wide.labels);
        // Short ranges use 1-2-5 ticks in plain numbers.
        let short = Axis::log(0.5f64.log10(), 20f64.log10());
        assert_eq!(short.labels, ["0.5", "1", "2", "5", "10", "20"]);
        // Narrower still: at least three ticks, increasing.
        let narrow = Axis::log(1.1f64.log10(), 1.6f64.log10());
        assert!(narrow.major.len() >= 3, "{:?}", narrow.labels);
        assert!(narrow.major.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn linear_ticks_are_round_numbers() {
        // About seven ticks wanted over 0.96: a step of 0.2 (five ticks) is the nearest.
        let axis = Axis::linear(-0.03, 0.93);
        assert_eq!(axis.labels, ["0.0", "0.2", "0.4", "0.6", "0.8"]);
        assert_eq!(axis.minor.len(), 5);
        // Large values share one exponent.
        let axis = Axis::linear(0.0, 2.0e7);
        assert_eq!(
            axis.labels,
            ["0", "0.5×10⁷", "1.0×10⁷", "1.5×10⁷", "2.0×10⁷"]
        );
        let axis = Axis::linear(-12.0, 48.0);
        assert_eq!(axis.labels, ["-10", "0", "10", "20", "30", "40"]);
    }

    #[test]
    fn clipping_cuts_lines_at_the_border() {
        // Up out of the box and back in: two pieces, with ends on the border.
        let pieces = clip_polyline(
            &[(0.0, 0.5), (1.0, 1.5), (2.0, 0.5)],
            (0.0, 2.0),
            (0.0, 1.0),
        );
        assert_eq!(
            pieces,
            [vec![(0.0, 0.5), (0.5, 1.0)], vec![(1.5, 1.0), (2.0, 0.5)]]
        );
        // Entirely outside: nothing.
        assert!(clip_polyline(&[(5.0, 5.0), (6.0, 6.0)], (0.0, 1.0), (0.0, 1.0)).is_empty());
        // Entirely inside: unchanged.
        let inside = [(0.1, 0.1), (0.2, 0.3), (0.9, 0.2)];
        assert_eq!(
            clip_polyline(&inside, (0.0, 1.0), (0.0, 1.0)),
            [inside.to_vec()]
        );
    }

    #[test]
    fn legend_avoids_ink_or_makes_room() {
        let area = (600.0, 400.0);
        let legend = (150.0, 60.0);
        // Ink in the upper right only: the legend goes to the upper left.
        let ink: Vec<Ink> = (0..50)
            .map(|k| Ink {
                x: 450.0 + 3.0 * k as f64,
                y: 20.0,
                filled: false,
            })
            .collect();
        let plan = plan_legend(&ink, legend, area, (0.0, 1.0), true);
        assert_eq!(plan.corner, SeriesLabelPosition::UpperLeft);
        assert_eq!(plan.raise_top_to, None);
        // Bars everywhere reaching 90% of the height: the top must rise so that the bars end
        // below the legend box (bottom at 5 + 60 px of 400).
        let bars: Vec<Ink> = (0..200)
            .map(|k| Ink {
                x: 3.0 * k as f64,
                y: 40.0,
                filled: true,
            })
            .collect();
        let plan = plan_legend(&bars, legend, area, (0.0, 1.0), true);
        let top = plan.raise_top_to.expect("raised");
        // The bar top (height 0.9) must now sit below pixel 65 + slack.
        let bar_px = (1.0 - 0.9 / top) * area.1;
        assert!(
            (65.0..90.0).contains(&bar_px),
            "bar top at {bar_px} px, top {top}"
        );
        // With a fixed range nothing is raised.
        assert_eq!(
            plan_legend(&bars, legend, area, (0.0, 1.0), false).raise_top_to,
            None
        );
    }
}
