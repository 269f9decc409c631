//! Tests of the charts: every kind written as SVG and PNG, bad input as errors naming the
//! file, and the pieces plotters does not provide (tick labels, ranges, cut lines, legend
//! placement).

use super::*;

/// A fresh, empty directory for one test's figures, removed when the test ends.
fn scratch_dir(test: &str) -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix(&format!("metropolis-plot-{test}-"))
        .tempdir()
        .expect("create test directory")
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

fn log_chart(series: &[Series]) -> LineChart<'_> {
    LineChart {
        title: "Error versus steps",
        x_label: "steps",
        y_label: "RMS error",
        series,
        log_x: true,
        log_y: true,
        ..Default::default()
    }
}

#[test]
fn line_chart_writes_svg_and_png() {
    let tmp = scratch_dir("line");
    let dir = tmp.path();
    let series = error_curves();
    let svg = dir.join("error.svg");
    log_chart(&series).write(&svg).expect("SVG line chart");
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
        size: (640, 400),
        ..log_chart(&series)
    }
    .write(&png)
    .expect("PNG line chart");
    assert_png(&png, (640, 400));
    // No temporary file is left beside the figures.
    assert_eq!(listing(dir), ["error.png", "error.svg"]);
}

#[test]
fn histogram_chart_writes_svg_and_png() {
    let tmp = scratch_dir("histogram");
    let dir = tmp.path();
    let edges: Vec<f64> = (0..=20).map(|i| i as f64 / 20.0).collect();
    let density: Vec<f64> = (0..20).map(|i| 2.0 * (i as f64 + 0.5) / 20.0).collect();
    let pdf = |x: f64| 2.0 * x;
    let chart = HistogramChart {
        title: "Density 2x",
        x_label: "x",
        bin_edges: &edges,
        density: &density,
        exact_pdf: Some(&pdf),
        size: (700, 450),
        ..Default::default()
    };
    chart.write_svg_and_png(dir, "hist").expect("histogram");
    assert_svg(
        &dir.join("hist.svg"),
        &["Density 2x", "x", "density", "estimate", "exact pdf"],
    );
    assert_png(&dir.join("hist.png"), (700, 450));
    assert_eq!(listing(dir), ["hist.png", "hist.svg"]);
}

#[test]
fn bar_chart_writes_svg_and_png() {
    let tmp = scratch_dir("bars");
    let dir = tmp.path();
    let categories: Vec<String> = ["uniform", "flip", "lazy"].map(String::from).to_vec();
    let one = [BarGroup {
        name: "fraction".into(),
        values: vec![0.901, 0.899, 0.905],
    }];
    let chart = BarChart {
        title: "Time in state a",
        y_label: "fraction",
        categories: &categories,
        groups: &one,
        reference: Some(("exact 0.9", 0.9)),
        ..Default::default()
    };
    chart.write(&dir.join("bars.svg")).expect("SVG");
    assert_svg(
        &dir.join("bars.svg"),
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
    // Grouped bars, as PNG and SVG.
    let two = [
        BarGroup {
            name: "plain".into(),
            values: vec![0.901, 0.899, f64::NAN],
        },
        BarGroup {
            name: "expected values".into(),
            values: vec![0.9003, 0.8998, 0.9],
        },
    ];
    let grouped = BarChart {
        title: "Plain versus expected values",
        groups: &two,
        size: (600, 420),
        ..chart
    };
    grouped.write_svg_and_png(dir, "grouped").expect("grouped");
    assert_png(&dir.join("grouped.png"), (600, 420));
    assert_svg(
        &dir.join("grouped.svg"),
        &["plain", "expected values", "exact 0.9"],
    );
    assert_eq!(listing(dir), ["bars.svg", "grouped.png", "grouped.svg"]);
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
    let tmp = scratch_dir("logskip");
    let dir = tmp.path();
    let chart = LineChart {
        series: &series,
        log_x: true,
        log_y: true,
        ..Default::default()
    };
    chart
        .write(&dir.join("skip.svg"))
        .expect("two points survive");
    // The axes span the two points' decades: 10¹ to 10⁵ and 10⁻³ to 10⁰.
    let texts = svg_texts(&std::fs::read_to_string(dir.join("skip.svg")).unwrap());
    for t in ["10¹", "10⁵", "10⁻³", "10⁰"] {
        assert!(texts.iter().any(|s| s == t), "no tick {t} in {texts:?}");
    }
    // On linear axes the zero and negative points are drawn too.
    LineChart {
        series: &series,
        ..Default::default()
    }
    .write(&dir.join("linear.png"))
    .expect("linear");
}

#[test]
fn nothing_drawable_is_an_error_naming_the_file() {
    let tmp = scratch_dir("nan");
    let dir = tmp.path();
    let path = dir.join("nan.svg");
    let lines = |series: &[Series], log_y: bool| {
        LineChart {
            series,
            log_y,
            ..Default::default()
        }
        .write(&path)
        .unwrap_err()
    };
    let err = lines(
        &[Series::new("nan", vec![(f64::NAN, 1.0), (2.0, f64::NAN)])],
        false,
    );
    assert_eq!(err.path, path);
    assert!(err.to_string().contains("nan.svg"), "{err}");
    assert!(err.problem.to_string().contains("non-finite"), "{err}");
    // Positive-only data on a log axis: all points at or below zero fail too.
    let err = lines(&[Series::new("neg", vec![(1.0, -1.0), (2.0, 0.0)])], true);
    assert!(err.problem.to_string().contains("log axis"), "{err}");
    assert!(lines(&[], false).problem.to_string().contains("no series"));
    let categories = ["a".to_string()];
    let nan = [BarGroup {
        name: "g".into(),
        values: vec![f64::NAN],
    }];
    let bars = BarChart {
        categories: &categories,
        groups: &nan,
        ..Default::default()
    };
    let err = bars.write(&path).unwrap_err();
    assert!(
        err.problem.to_string().contains("non-finite") && err.path == path,
        "{err}"
    );
    assert!(
        listing(dir).is_empty(),
        "a failed figure left {:?}",
        listing(dir)
    );
}

#[test]
fn unknown_or_missing_extension_is_an_error() {
    let tmp = scratch_dir("ext");
    let dir = tmp.path();
    let series = error_curves();
    for name in ["figure.jpg", "figure", "figure.svg.txt"] {
        let path = dir.join(name);
        let err = log_chart(&series).write(&path).unwrap_err();
        assert_eq!(err.path, path);
        assert!(err.problem.to_string().contains(".svg or .png"), "{err}");
    }
    // Upper case is accepted.
    log_chart(&series)
        .write(&dir.join("upper.PNG"))
        .expect("PNG");
    assert_eq!(listing(dir), ["upper.PNG"]);
}

#[test]
fn bad_histograms_and_bars_are_errors() {
    let path = Path::new("never-written.svg");
    let one = |edges: &[f64], density: &[f64], pdf: Option<&dyn Fn(f64) -> f64>| {
        HistogramChart {
            bin_edges: edges,
            density,
            exact_pdf: pdf,
            ..Default::default()
        }
        .write(path)
        .unwrap_err()
        .problem
        .to_string()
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
            .problem
            .to_string()
            .contains("1 values for 2")
    );
    let fine = [BarGroup {
        name: "g".into(),
        values: vec![1.0, 2.0],
    }];
    let chart = BarChart {
        groups: &fine,
        reference: Some(("r", f64::INFINITY)),
        ..chart
    };
    assert!(
        chart
            .write(path)
            .unwrap_err()
            .problem
            .to_string()
            .contains("reference \"r\"")
    );
    let chart = BarChart {
        reference: None,
        size: (10, 500),
        ..chart
    };
    assert!(
        chart
            .write(path)
            .unwrap_err()
            .problem
            .to_string()
            .contains("out of range")
    );
    assert!(!path.exists());
}

#[test]
fn missing_directory_is_an_error_naming_the_file() {
    let tmp = scratch_dir("missing");
    let dir = tmp.path();
    let path = dir.join("no-such-folder").join("error.svg");
    let err = log_chart(&error_curves()).write(&path).unwrap_err();
    assert_eq!(err.path, path);
    assert!(err.to_string().contains("error.svg"), "{err}");
    assert!(listing(dir).is_empty());
}

#[test]
fn tick_labels_write_decades_as_powers_and_others_shortly() {
    assert_eq!(tick_label(100.0, true), "10²");
    assert_eq!(tick_label(1e-3, true), "10⁻³");
    assert_eq!(tick_label(1e12, true), "10¹²");
    assert_eq!(tick_label(1.0, true), "10⁰");
    assert_eq!(tick_label(200.0, true), "200");
    assert_eq!(tick_label(100.0, false), "100");
    assert_eq!(tick_label(0.30000000000000004, false), "0.3");
    assert_eq!(tick_label(-12.5, false), "-12.5");
    assert_eq!(tick_label(2.5e7, false), "2.500e7");
    assert_eq!(short_number(0.31127, 3), "0.311");
    assert_eq!(short_number(0.0, 3), "0");
    assert_eq!(significant(0.9, 3), "0.900");
    assert_eq!(significant(1234.6, 3), "1235");
    assert_eq!(significant(2.5e-7, 2), "2.5e-7");
}

#[test]
fn log_ranges_hold_at_least_two_decades() {
    // Several decades: padded, not widened.
    let (lo, hi) = log_padded((10.0, 2e4), 0.03);
    assert!(lo < 10.0 && lo > 7.0 && hi > 2e4 && hi < 3e4, "{lo} {hi}");
    // Within one decade: widened to its whole decades.
    assert_eq!(log_padded((0.2, 0.5), 0.05), (0.1, 1.0));
    // One point: a decade around it.
    let (lo, hi) = log_padded((3.0, 3.0), 0.05);
    assert!(lo <= 1.0 && hi >= 10.0, "{lo} {hi}");
}

#[test]
fn fixed_ranges_cut_lines_into_runs() {
    let p = [(0.0, 0.5), (1.0, 1.5), (2.0, 0.5), (3.0, 0.7)];
    assert_eq!(
        runs(&p, Some((0.0, 1.0))),
        [vec![(0.0, 0.5)], vec![(2.0, 0.5), (3.0, 0.7)]]
    );
    assert_eq!(runs(&p, None), [p.to_vec()]);
    assert!(runs(&p, Some((5.0, 6.0))).is_empty());
}

#[test]
fn legend_avoids_ink_or_makes_room() {
    let legend = (0.3, 0.2);
    // Ink in the upper right only: the legend goes to the upper left.
    let ink: Vec<_> = (0..50)
        .map(|k| (0.75 + 0.005 * k as f64, 0.95, false))
        .collect();
    assert_eq!(
        legend_place(&ink, legend, true),
        (SeriesLabelPosition::UpperLeft, 1.0)
    );
    // Bars everywhere reaching 90% of the height: the top rises until they pass under the
    // legend box (the lower 80% of the new height).
    let bars: Vec<_> = (0..100).map(|k| (k as f64 / 100.0, 0.9, true)).collect();
    let (corner, raise) = legend_place(&bars, legend, true);
    assert!(matches!(
        corner,
        SeriesLabelPosition::UpperRight | SeriesLabelPosition::UpperLeft
    ));
    assert!((raise - 0.9 / 0.8).abs() < 1e-12, "{raise}");
    // With a fixed range nothing is raised: the corner covering the fewest points. Bars
    // under every corner, and points up on the right: the lower right covers least.
    let mut mixed: Vec<_> = (0..100)
        .map(|k| (k as f64 / 100.0, if k < 50 { 0.9 } else { 0.85 }, true))
        .collect();
    mixed.extend((0..10).map(|_| (0.9, 0.95, false)));
    assert_eq!(
        legend_place(&mixed, legend, false),
        (SeriesLabelPosition::LowerRight, 1.0)
    );
}

#[test]
fn power_law_guides_pass_through_the_first_point_with_the_given_slope() {
    let g = Series::power_law("1 / sqrt(n)", -0.5, (100.0, 0.2), (10.0, 1e6));
    assert!(g.dashed && !g.markers);
    assert_eq!(g.points.len(), 2);
    let (a, b) = (g.points[0], g.points[1]);
    assert_eq!(a.0, 10.0);
    assert!((a.1 - 0.2 * 10f64.sqrt()).abs() < 1e-12, "{a:?}");
    let slope = (b.1 / a.1).log10() / (b.0 / a.0).log10();
    assert!((slope + 0.5).abs() < 1e-12, "{slope}");
    // Anchored at the first series' first positive point, over every series' x range
    let curves = vec![
        Series::new("a", vec![(0.0, 1.0), (4.0, 0.5), (16.0, 0.25)]),
        Series::new("b", vec![(1.0, 3.0), (64.0, f64::INFINITY), (32.0, 0.1)]),
    ];
    let with = with_power_law(curves.clone(), "guide", -0.5);
    assert_eq!(with.len(), 3);
    assert_eq!(with[..2], curves[..]);
    let g = &with[2].points;
    assert_eq!(g.len(), 2);
    assert_eq!(g[0], (1.0, 1.0));
    assert_eq!(g[1].0, 32.0);
    assert!((g[1].1 - 1.0 / 32f64.sqrt()).abs() < 1e-12, "{g:?}");
    // Nothing positive: no guide
    let flat = vec![Series::new("z", vec![(0.0, 0.0)])];
    assert_eq!(with_power_law(flat.clone(), "guide", -0.5), flat);
}
