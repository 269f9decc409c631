//! The book's charts: line charts (linear or log axes), histograms against an exact density,
//! and bar charts, drawn with [`plotters`] and written as SVG (for the book) or PNG (for a
//! quick look), chosen by the file extension. Bad input is a [`PlotError`] naming the file,
//! never a panic.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::drawing::*;

/// Default figure size in pixels (width, height): readable on a page and on a screen.
pub const DEFAULT_SIZE: (u32, u32) = (800, 500);

/// Size of a figure shown in one of two columns (about 400 pixels wide on the page): drawn
/// this small, its text keeps a readable size when the page scales it down.
pub const HALF_WIDTH_SIZE: (u32, u32) = (480, 360);

/// Why a figure could not be written: the output path and what went wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("figure {}: {problem}", path.display())]
pub struct PlotError {
    /// The figure file that was asked for.
    pub path: PathBuf,
    /// What went wrong.
    pub problem: FigureError,
}

/// What went wrong drawing or writing a figure ([`PlotError`] adds which file).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FigureError {
    /// The chart's data, its size or its file name cannot make a figure; the message says
    /// which and why.
    #[error("{0}")]
    Invalid(String),
    /// One of the embedded fonts (named) could not be registered.
    #[error("the built-in {0} font could not be read")]
    Font(&'static str),
    /// A label could not be measured.
    #[error("cannot measure text \"{text}\": {message}")]
    Text {
        /// The label.
        text: String,
        /// The font library's message.
        message: String,
    },
    /// plotters could not draw on its backend.
    #[error("drawing failed: {0}")]
    Drawing(String),
    /// The drawn pixels could not be encoded as PNG.
    #[error("PNG encoding failed: {0}")]
    Png(String),
    /// The encoded figure could not be written.
    #[error("cannot write the file: {0}")]
    Write(String),
}

/// A figure that cannot be made from what it was given, saying why.
pub(super) fn invalid<T>(message: impl Into<String>) -> Result<T, FigureError> {
    Err(FigureError::Invalid(message.into()))
}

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

    /// The dashed guide `y = c x^exponent` through `anchor`, over `x_range`: the rate a
    /// measured curve should follow (`exponent = -0.5` for Monte Carlo error against work).
    /// Drawn through its two ends, so it is straight only on log-log axes.
    pub fn power_law(
        name: impl Into<String>,
        exponent: f64,
        anchor: (f64, f64),
        x_range: (f64, f64),
    ) -> Self {
        let y = |x: f64| anchor.1 * (x / anchor.0).powf(exponent);
        Series::guide(
            name,
            vec![(x_range.0, y(x_range.0)), (x_range.1, y(x_range.1))],
        )
    }
}

/// `series` followed by the guide `c x^exponent` (see [`Series::power_law`]) through the
/// first positive point of the first series, across the positive x range of them all; for
/// log-log charts. The series come back unchanged when no point is positive.
pub fn with_power_law(series: Vec<Series>, name: &str, exponent: f64) -> Vec<Series> {
    with_shifted_power_law(series, name, exponent, 1.0)
}

/// [`with_power_law`] with the guide through `factor` times the first series' first
/// positive value instead, so that it runs beside that series rather than on it.
pub fn with_shifted_power_law(
    mut series: Vec<Series>,
    name: &str,
    exponent: f64,
    factor: f64,
) -> Vec<Series> {
    let positive = |&&(x, y): &&(f64, f64)| x.is_finite() && y.is_finite() && x > 0.0 && y > 0.0;
    let xs = || {
        series
            .iter()
            .flat_map(|s| s.points.iter().filter(positive).map(|p| p.0))
    };
    let lo = xs().fold(f64::INFINITY, f64::min);
    let hi = xs().fold(0.0, f64::max);
    let anchor = series
        .first()
        .and_then(|s| s.points.iter().find(positive).copied());
    if let Some((x, y)) = anchor {
        series.push(Series::power_law(name, exponent, (x, factor * y), (lo, hi)));
    }
    series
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
    /// Fixed vertical range `(low, high)` instead of fitting the data; lines are cut where
    /// they leave it.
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
            y_range: None,
            size: DEFAULT_SIZE,
        }
    }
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

/// One set of bars of a [`BarChart`]: one value per category, in one colour.
#[derive(Debug, Clone, PartialEq)]
pub struct BarGroup {
    /// Legend text (the legend is shown only when there are several groups or a reference).
    pub name: String,
    /// One value per category; a non-finite value leaves that bar out.
    pub values: Vec<f64>,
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

macro_rules! writers {
    ($($chart:ident),*) => {$(
        impl $chart<'_> {
            /// Draws the chart and writes it to `path`; the extension (`.svg` or `.png`) picks
            /// the format. Bad data, a bad size or an unusable path is an error naming `path`.
            pub fn write(&self, path: &Path) -> Result<(), PlotError> {
                render(path, self)
            }

            /// Writes `dir/stem.svg` (for the book) and `dir/stem.png` (for a quick look).
            pub fn write_svg_and_png(&self, dir: &Path, stem: &str) -> Result<(), PlotError> {
                self.write(&dir.join(format!("{stem}.svg")))?;
                self.write(&dir.join(format!("{stem}.png")))
            }
        }
    )*};
}
writers!(LineChart, HistogramChart, BarChart);

// ---------------------------------------------------------------------------------------------
// Line charts.

impl Figure for LineChart<'_> {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        if self.series.is_empty() {
            return invalid("no series to draw");
        }
        // Step 1: the drawable points, and the ranges around them.
        let ok = |v: f64, log: bool| v.is_finite() && (!log || v > 0.0);
        let curves: Vec<Vec<(f64, f64)>> = self
            .series
            .iter()
            .map(|s| {
                let p = s.points.iter().copied();
                p.filter(|&(x, y)| ok(x, self.log_x) && ok(y, self.log_y))
                    .collect()
            })
            .collect();
        let all = || curves.iter().flatten();
        let extent = |v: Vec<f64>| {
            let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (lo <= hi).then_some((lo, hi))
        };
        let (Some(xs), Some(ys)) = (
            extent(all().map(|p| p.0).collect()),
            extent(all().map(|p| p.1).collect()),
        ) else {
            let log = if self.log_x || self.log_y {
                " or not positive on a log axis"
            } else {
                ""
            };
            return invalid(format!(
                "nothing to draw: every point of every series is non-finite{log}"
            ));
        };
        let fit = |e, log: bool, pad| {
            if log {
                log_padded(e, pad)
            } else {
                padded(e, pad)
            }
        };
        let x = fit(xs, self.log_x, 0.03);
        let mut y = match self.y_range {
            Some((lo, hi)) if lo < hi && (!self.log_y || lo > 0.0) => (lo, hi),
            Some((lo, hi)) => return invalid(format!("y range [{lo}, {hi}] is empty or invalid")),
            None => fit(ys, self.log_y, 0.05),
        };

        // Step 2: the legend's corner, raising the top of the range if no corner is free.
        let names: Vec<&str> = self.series.iter().map(|s| s.name.as_str()).collect();
        let at =
            |&(px, py): &(f64, f64)| (fraction(px, x, self.log_x), fraction(py, y, self.log_y));
        let mut ink: Vec<(f64, f64, bool)> = vec![];
        for w in curves.iter().flat_map(|c| c.windows(2)) {
            let ((x0, y0), (x1, y1)) = (at(&w[0]), at(&w[1]));
            ink.extend(
                (0..=8)
                    .map(|k| k as f64 / 8.0)
                    .map(|t| (x0 + t * (x1 - x0), y0 + t * (y1 - y0), false)),
            );
        }
        ink.extend(all().map(|p| (at(p).0, at(p).1, false)));
        let extent = legend_extent(&names, self.size)?;
        let (corner, raise) = legend_place(&ink, extent, self.y_range.is_none());
        if raise > 1.0 {
            y.1 = if self.log_y {
                y.0 * (y.1 / y.0).powf(raise)
            } else {
                y.0 + (y.1 - y.0) * raise
            };
        }

        // Step 3: axes, curves with their markers, legend.
        let area = title_area(root, self.title)?;
        let desc = (self.x_label, self.y_label);
        let fx = |v: &f64| tick_label(*v, self.log_x);
        let fy = |v: &f64| tick_label(*v, self.log_y);
        let (x, y) = ((x.0..x.1), (y.0..y.1));
        macro_rules! draw_on {
            ($xs:expr, $ys:expr) => {{
                let ticks = XTicks {
                    format: &fx,
                    count: 10,
                    size: TICK_SIZE,
                    grid: true,
                };
                let mut chart = frame(&area, ($xs, $ys), desc, ticks, &fy)?;
                for (i, (s, curve)) in self.series.iter().zip(&curves).enumerate() {
                    let color = PALETTE[i % PALETTE.len()];
                    for run in runs(curve, self.y_range) {
                        if s.dashed {
                            let line = DashedLineSeries::new(run, 9, 6, stroke(color));
                            chart.draw_series(line).map_err(drawing)?;
                        } else {
                            chart
                                .draw_series(LineSeries::new(run, stroke(color)))
                                .map_err(drawing)?;
                        }
                    }
                    let dots = curve
                        .iter()
                        .filter(|_| s.markers)
                        .filter(|p| self.y_range.is_none_or(|(lo, hi)| (lo..=hi).contains(&p.1)));
                    let shape = marker(i);
                    let anno = chart
                        .draw_series(dots.map(|&p| {
                            let mut ring = shape.clone();
                            ring.push(shape[0]);
                            // A thin white ring keeps overlapping markers apart
                            EmptyElement::at(p)
                                + Polygon::new(shape.clone(), color.filled())
                                + PathElement::new(ring, WHITE.stroke_width(1))
                        }))
                        .map_err(drawing)?;
                    if !s.name.is_empty() {
                        anno.label(s.name.as_str()).legend(glyph!(
                            color,
                            s.markers.then_some(i),
                            s.dashed
                        ));
                    }
                }
                legend(&mut chart, corner)
            }};
        }
        match (self.log_x, self.log_y) {
            (false, false) => draw_on!(x, y),
            (true, false) => draw_on!(x.log_scale(), y),
            (false, true) => draw_on!(x, y.log_scale()),
            (true, true) => draw_on!(x.log_scale(), y.log_scale()),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Histograms.

impl Figure for HistogramChart<'_> {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        let (edges, density) = (self.bin_edges, self.density);
        if density.is_empty() {
            return invalid("the histogram has no bins");
        }
        if edges.len() != density.len() + 1 {
            return invalid(format!(
                "{} bin edges for {} densities (need one edge more than densities)",
                edges.len(),
                density.len()
            ));
        }
        if let Some(i) = edges.iter().position(|e| !e.is_finite()) {
            return invalid(format!("bin edge {i} is {}", edges[i]));
        }
        if let Some(i) = edges.windows(2).position(|w| w[1] <= w[0]) {
            return invalid(format!(
                "bin edges must increase, but edge {} = {} is not above edge {i} = {}",
                i + 1,
                edges[i + 1],
                edges[i]
            ));
        }
        if let Some(i) = density.iter().position(|d| !d.is_finite() || *d < 0.0) {
            return invalid(format!(
                "density of bin {i} is {} (must be finite and not negative)",
                density[i]
            ));
        }
        let or =
            |s: &'static str, given: &str| if given.is_empty() { s } else { given }.to_string();
        let (y_label, estimate, exact) = (
            or("density", self.y_label),
            or("estimate", self.estimate_name),
            or("exact pdf", self.exact_name),
        );
        // Step 1: the exact curve, and the range over it and the bars.
        let (a, b) = (edges[0], edges[edges.len() - 1]);
        let pdf: Vec<(f64, f64)> = match self.exact_pdf {
            None => vec![],
            Some(f) => (0..=PDF_SAMPLES)
                .map(|i| a + (b - a) * i as f64 / PDF_SAMPLES as f64)
                .map(|x| (x, f(x)))
                .filter(|p| p.1.is_finite())
                .collect(),
        };
        if self.exact_pdf.is_some() && pdf.is_empty() {
            return invalid(format!("the exact pdf has no finite value on [{a}, {b}]"));
        }
        // The tallest bar or the exact curve, but a spike of the exact density (an integrable
        // pole) is cut at three times the tallest bar
        let d_max = density.iter().copied().fold(0.0, f64::max);
        let p_max = pdf.iter().map(|p| p.1).fold(0.0, f64::max);
        let top = match (d_max > 0.0, p_max > 0.0) {
            (true, _) => 1.05 * d_max.max(p_max.min(3.0 * d_max)),
            (false, true) => 1.05 * p_max,
            _ => 1.0,
        };
        let pdf: Vec<(f64, f64)> = pdf.into_iter().map(|(x, y)| (x, y.min(top))).collect();
        let x = padded((a, b), 0.02);

        // Step 2: the legend above the bars: the top goes up if it must
        let mut names = vec![estimate.as_str()];
        if !pdf.is_empty() {
            names.push(exact.as_str());
        }
        let bars = edges.windows(2).zip(density).flat_map(|(w, &d)| {
            let f = |v| fraction(v, x, false);
            [(f(w[0]), d / top, true), (f(w[1]), d / top, true)]
        });
        let curve = pdf
            .iter()
            .map(|p| (fraction(p.0, x, false), p.1 / top, false));
        let ink: Vec<_> = bars.chain(curve).collect();
        let (corner, raise) = legend_place(&ink, legend_extent(&names, self.size)?, true);
        let top = top * raise;

        // Step 3: axes, bars with their outline as a staircase, the exact curve, legend.
        let area = title_area(root, self.title)?;
        let f = |v: &f64| tick_label(*v, false);
        let desc = (self.x_label, y_label.as_str());
        let ticks = XTicks {
            format: &f,
            count: 10,
            size: TICK_SIZE,
            grid: true,
        };
        let mut chart = frame(&area, (x.0..x.1, 0.0..top), desc, ticks, &f)?;
        let bar = PALETTE[0];
        // One rectangle per bin rather than plotters' Histogram series: that series gathers
        // its bars in a randomly seeded HashMap, so their order in the SVG, and so the
        // file's bytes, would change from run to run; it also needs a discrete x axis,
        // where this one is continuous and shared with the exact curve.
        chart
            .draw_series(
                edges
                    .windows(2)
                    .zip(density)
                    .map(|(w, &d)| Rectangle::new([(w[0], 0.0), (w[1], d)], bar.mix(0.3).filled())),
            )
            .map_err(drawing)?
            .label(estimate.as_str())
            .legend(swatch!(bar, 0.3));
        let mut stairs = vec![(a, 0.0)];
        for (w, &d) in edges.windows(2).zip(density) {
            stairs.extend([(w[0], d), (w[1], d)]);
        }
        stairs.push((b, 0.0));
        chart
            .draw_series(LineSeries::new(stairs, bar.stroke_width(1)))
            .map_err(drawing)?;
        if !pdf.is_empty() {
            let color = PALETTE[1];
            chart
                .draw_series(LineSeries::new(pdf, stroke(color)))
                .map_err(drawing)?
                .label(exact.as_str())
                .legend(glyph!(color, None, false));
        }
        legend(&mut chart, corner)
    }
}

// ---------------------------------------------------------------------------------------------
// Bar charts.

impl Figure for BarChart<'_> {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        let (n, groups) = (self.categories.len(), self.groups.len());
        if n == 0 {
            return invalid("the bar chart has no categories");
        }
        if groups == 0 {
            return invalid("the bar chart has no values");
        }
        if let Some(g) = self.groups.iter().find(|g| g.values.len() != n) {
            return invalid(format!(
                "group \"{}\" has {} values for {n} categories",
                g.name,
                g.values.len()
            ));
        }
        let values = || self.groups.iter().flat_map(|g| &g.values).copied();
        if !values().any(f64::is_finite) {
            return invalid("nothing to draw: every bar value is non-finite");
        }
        if let Some((name, r)) = self.reference
            && !r.is_finite()
        {
            return invalid(format!("reference \"{name}\" is {r}"));
        }
        // Step 1: the vertical range: from 0 (or below the lowest bar) to above the highest,
        // with room for the printed values.
        let finite = values()
            .filter(|v| v.is_finite())
            .chain(self.reference.map(|r| r.1));
        let (lo, hi) = finite.fold((0.0f64, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
        let hi = if hi > lo { hi } else { lo + 1.0 };
        let span = hi - lo;
        let room = if self.show_values { 0.12 } else { 0.05 };
        let mut y = self.y_range.unwrap_or((
            if lo < 0.0 { lo - 0.05 * span } else { 0.0 },
            hi + room * span,
        ));
        if y.0 >= y.1 || y.0.is_nan() || y.1.is_nan() {
            return invalid(format!("y range [{}, {}] is empty", y.0, y.1));
        }
        // Category i spans [i - 0.5, i + 0.5] (so that plotters puts its ticks on the
        // categories); group j's bar takes its share of the middle 80%.
        let bar = |i: usize, j: usize| {
            let w = 0.8 / groups as f64;
            let gap = if groups > 1 { 0.06 * w } else { 0.0 };
            let l = i as f64 - 0.4 + w * j as f64;
            (l + gap, l + w - gap)
        };

        // Step 2: the legend (several groups, or a reference) where the bars leave room.
        let mut names: Vec<&str> = vec![];
        if groups > 1 {
            names.extend(self.groups.iter().map(|g| g.name.as_str()));
        }
        names.extend(self.reference.map(|r| r.0));
        names.retain(|s| !s.is_empty());
        let mut corner = None;
        if !names.is_empty() {
            let mut ink = vec![];
            for (j, g) in self.groups.iter().enumerate() {
                for (i, &v) in g.values.iter().enumerate().filter(|p| p.1.is_finite()) {
                    let (l, r) = bar(i, j);
                    let h = fraction(v + (room - 0.05) * span, y, false);
                    let f = |v: f64| (v + 0.5) / n as f64;
                    ink.extend([(f(l), h, true), (f(r), h, true)]);
                }
            }
            if let Some((_, r)) = self.reference {
                let h = fraction(r, y, false);
                ink.extend((0..=20).map(|k| (k as f64 / 20.0, h, false)));
            }
            let extent = legend_extent(&names, self.size)?;
            let (c, raise) = legend_place(&ink, extent, self.y_range.is_none());
            y.1 = y.0 + (y.1 - y.0) * raise;
            corner = Some(c);
        }

        // Step 3: axes with a label under each category, bars, reference line, values.
        let area = title_area(root, self.title)?;
        let label = |v: &f64| {
            let i = v.round();
            let name = (i >= 0.0 && (v - i).abs() < 1e-9).then(|| self.categories.get(i as usize));
            name.flatten().cloned().unwrap_or_default()
        };
        let fy = |v: &f64| tick_label(*v, false);
        let x = -0.5..n as f64 - 0.5;
        let desc = (self.x_label, self.y_label);
        // Category labels shrink (down to 10 px) when they would run into each other
        let slot = (self.size.0.saturating_sub(2 * MARGIN + Y_AREA + 32)) as f64 / n as f64;
        let mut widest: f64 = 0.0;
        for c in self.categories {
            widest = widest.max(text_width(c, TICK_SIZE, false)?);
        }
        let size = (TICK_SIZE * (slot - 6.0) / widest.max(1.0)).clamp(10.0, TICK_SIZE);
        let ticks = XTicks {
            format: &label,
            count: n,
            size,
            grid: false,
        };
        let mut chart = frame(&area, (x, y.0..y.1), desc, ticks, &fy)?;
        let base = 0.0f64.clamp(y.0, y.1);
        let clamp = |v: f64| v.clamp(y.0, y.1);
        for (j, g) in self.groups.iter().enumerate() {
            let color = PALETTE[j % PALETTE.len()];
            let finite = || g.values.iter().enumerate().filter(|p| p.1.is_finite());
            let anno = chart
                .draw_series(finite().map(|(i, &v)| {
                    let (l, r) = bar(i, j);
                    Rectangle::new([(l, base), (r, clamp(v))], color.mix(0.75).filled())
                }))
                .map_err(drawing)?;
            if groups > 1 && !g.name.is_empty() {
                anno.label(g.name.as_str()).legend(swatch!(color, 0.75));
            }
            chart
                .draw_series(finite().map(|(i, &v)| {
                    let (l, r) = bar(i, j);
                    Rectangle::new([(l, base), (r, clamp(v))], color.stroke_width(1))
                }))
                .map_err(drawing)?;
        }
        if let Some((name, r)) = self.reference {
            let ends = [(-0.5, r), (n as f64 - 0.5, r)];
            let line = DashedLineSeries::new(ends, 9, 6, stroke(REFERENCE_COLOR));
            let anno = chart.draw_series(line).map_err(drawing)?;
            if !name.is_empty() {
                anno.label(name).legend(glyph!(REFERENCE_COLOR, None, true));
            }
        }
        // Values last, on a white backing, so that the reference line cannot hide them
        if self.show_values {
            let style = TextStyle::from((FONT, VALUE_SIZE).into_font())
                .pos(Pos::new(HPos::Center, VPos::Bottom));
            for (j, g) in self.groups.iter().enumerate() {
                let mut labels = vec![];
                for (i, &v) in g.values.iter().enumerate() {
                    if !(y.0..=y.1).contains(&v) {
                        continue;
                    }
                    let (l, r) = bar(i, j);
                    let text = significant(v, 3);
                    let w = (text_width(&text, VALUE_SIZE, false)? / 2.0) as i32 + 2;
                    let h = VALUE_SIZE as i32;
                    labels.push(
                        EmptyElement::at(((l + r) / 2.0, v.max(base)))
                            + Rectangle::new([(-w, -h - 7), (w, -3)], WHITE.mix(0.85).filled())
                            + Text::new(text, (0, -4), style.clone()),
                    );
                }
                chart.draw_series(labels).map_err(drawing)?;
            }
        }
        match corner {
            Some(c) => legend(&mut chart, c),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
#[path = "plot_tests.rs"]
mod tests;
