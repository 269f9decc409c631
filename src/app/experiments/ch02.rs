//! Chapter 2's experiment: pdf histograms of f(x) = (x − 0.5)² for mutate₁ alone, the
//! 10%/90% mix and mutate₂ alone (the ergodicity lesson), with and without expected values,
//! and the histogram error against mutations and against seconds for each strategy.

use std::path::Path;

use clap::builder::TypedValueParser as _;
use serde::Serialize;
use serde_json::Value;

pub use super::{Error, Progress};
use crate::app::cli::{parse_count, parse_positive, parse_probability};
use crate::figures::output;
use crate::figures::plot::{
    DEFAULT_SIZE, HALF_WIDTH_SIZE, HistogramChart, LineChart, Series, with_shifted_power_law,
};
use crate::mcmc::checkpoints::log_checkpoints;
use crate::mcmc::recording::Recording;
use crate::one_dim::{self, RunConfig, RunResult, Strategy};
use crate::rng;

/// Settings of chapter 2.
#[derive(Clone, Debug, clap::Args)]
pub struct OneDimConfig {
    /// Seed of every random stream (the binary's `--seed`).
    #[arg(skip = crate::app::cli::DEFAULT_SEED)]
    pub seed: u64,
    /// Mutations of each pdf histogram (the deck's 10,000).
    #[arg(long, default_value = "10000", value_parser = parse_count)]
    pub mutations: u64,
    /// Mutations of the long mutate2-only run (the ergodicity lesson).
    #[arg(long, default_value = "300000", value_parser = parse_count)]
    pub long: u64,
    /// Histogram bins over [0, 1] (the deck's 50).
    #[arg(long, default_value = "50",
          value_parser = clap::value_parser!(u64).range(2..=100_000).map(|n| n as usize))]
    pub bins: usize,
    /// Probability of choosing mutate1 in the mix.
    #[arg(long, default_value = "0.1", value_parser = parse_probability)]
    pub p1: f64,
    /// Width of mutate2's step: x' = x + width (xi - 0.5).
    #[arg(long, default_value = "0.1", value_parser = parse_positive)]
    pub width: f64,
    /// Largest number of mutations of the error curves (from 100 up to this).
    #[arg(long, default_value = "1e7", value_parser = parse_count)]
    pub max_steps: u64,
    /// Independent chains averaged per error curve.
    #[arg(long, default_value = "4",
          value_parser = clap::value_parser!(u64).range(1..=1000).map(|n| n as usize))]
    pub repeats: usize,
}

crate::app::cli::flags_with_seed!(OneDimConfig);

/// What the chapter prints and writes.
pub struct OneDimOutcome {
    /// The text report.
    pub report: String,
    /// The content of `summary.json`.
    pub summary: Value,
}

/// The three strategies of the chapter.
pub fn strategies(cfg: &OneDimConfig) -> [Strategy; 3] {
    [
        Strategy::mutate1(),
        Strategy::mix(cfg.p1, cfg.width),
        Strategy::mutate2_from_below(cfg.width),
    ]
}

/// The histogram runs: (strategy, mutations).
fn histogram_runs(cfg: &OneDimConfig) -> Vec<(Strategy, u64)> {
    let [m1, mix, m2] = strategies(cfg);
    vec![
        (m1, cfg.mutations),
        (mix, cfg.mutations),
        (m2.clone(), cfg.mutations),
        (m2, cfg.long),
    ]
}

/// Units of progress `run` reports in total.
pub fn work(cfg: &OneDimConfig) -> u64 {
    let hist: u64 = histogram_runs(cfg).iter().map(|(_, n)| 2 * n).sum();
    hist.saturating_add((3 * cfg.repeats as u64).saturating_mul(cfg.max_steps))
}

fn mode_slug(r: Recording) -> &'static str {
    match r {
        Recording::Plain => "plain",
        Recording::ExpectedValues => "ev",
    }
}

/// `summary.json` of chapter 2.
#[derive(Serialize)]
struct Summary {
    /// "ch02_one_dimension".
    chapter: &'static str,
    /// The seed of the first stream.
    seed: u64,
    /// Seconds the whole run took.
    seconds: f64,
    /// Histogram bins over [0, 1].
    bins: usize,
    /// The mix's probability of mutate1.
    p_mutate1: f64,
    /// mutate2's width.
    width: f64,
    /// One entry per histogram run.
    strategies: Vec<RunSummary>,
    /// The error curves, one per strategy.
    error_curves: Vec<ErrorCurve>,
}

/// The summary entry of one run.
#[derive(Serialize)]
struct RunSummary {
    /// The strategy (mutate1, mutate2, the mix).
    name: String,
    /// "plain" or "expected values".
    recording: &'static str,
    /// Mutations.
    steps: u64,
    /// The fraction of proposals accepted.
    acceptance_rate: f64,
    /// Each mutation's proposals and acceptance rate.
    mutations: Vec<MutationSummary>,
    /// Integrated autocorrelation time of x.
    tau: f64,
    /// Effective sample size of x.
    ess: f64,
    /// Total variation distance of the histogram from the exact pdf.
    tv_distance: f64,
    /// The chi-square test's p-value (`null` where it does not apply).
    chi_square_p: Option<f64>,
    /// The chi-square statistic.
    chi_square: Option<f64>,
    /// The fraction of the samples above x = 1/2.
    fraction_above_half: f64,
    /// Seconds the run took.
    seconds: f64,
}

/// One mutation's counts in a run.
#[derive(Serialize)]
struct MutationSummary {
    /// The mutation.
    name: String,
    /// Its proposals.
    proposals: u64,
    /// The fraction of them accepted.
    acceptance_rate: f64,
}

/// A strategy's error against mutations, averaged over independent chains.
#[derive(Serialize)]
struct ErrorCurve {
    /// The strategy.
    name: String,
    /// Always "expected values".
    recording: &'static str,
    /// Chains averaged.
    chains: usize,
    /// The curve.
    points: Vec<ErrorPoint>,
}

/// A point of an error curve.
#[derive(Serialize)]
struct ErrorPoint {
    /// Mutations so far.
    steps: u64,
    /// Seconds so far.
    seconds: f64,
    /// Total variation distance from the exact pdf.
    tv_distance: f64,
    /// Chi-square divergence from the exact pdf.
    chi_square_divergence: f64,
}

/// The summary entry of one run.
fn entry(strategy: &Strategy, recording: Recording, steps: u64, r: &RunResult) -> RunSummary {
    RunSummary {
        name: strategy.name.clone(),
        recording: recording.name(),
        steps,
        acceptance_rate: r.acceptance_rate(),
        mutations: r
            .stats
            .iter()
            .map(|s| MutationSummary {
                name: s.name.to_string(),
                proposals: s.proposals,
                acceptance_rate: s.acceptance_rate(),
            })
            .collect(),
        tau: r.tau,
        ess: r.ess,
        tv_distance: r.tv,
        chi_square_p: r.chi_square.map(|c| c.p_value),
        chi_square: r.chi_square.map(|c| c.statistic),
        fraction_above_half: r.fraction_above_half,
        seconds: r.seconds,
    }
}

/// Runs the chapter and writes `summary.json`, one CSV per histogram and the figures into `out`.
pub fn run(cfg: &OneDimConfig, out: &Path, progress: Progress) -> Result<OneDimOutcome, Error> {
    let start = std::time::Instant::now();
    let mut report = String::new();
    let mut entries = Vec::new();
    let mut stream = 0u64;
    // The pdf histograms
    for (strategy, steps) in histogram_runs(cfg) {
        for recording in [Recording::Plain, Recording::ExpectedValues] {
            let rc = RunConfig {
                steps,
                bins: cfg.bins,
                recording,
                checkpoints: vec![],
                trace_len: 1_000_000,
            };
            let r = one_dim::run(&strategy, &rc, rng::stream(cfg.seed, stream))?;
            stream += 1;
            progress(steps);
            let name = format!(
                "hist_{}_{}_{}",
                strategy.slug(),
                steps,
                mode_slug(recording)
            );
            write_histogram(out, &name, &strategy, steps, recording, &r)?;
            if recording == Recording::Plain && steps == cfg.mutations && strategy.p1 < 1.0 {
                write_trace(out, &strategy, &r.trace)?;
            }
            report.push_str(&format!(
                "{:<14} {:>8} mutations, {:<15}: TV {:.4}, chi-square p {}, acceptance {:.3}, ESS {:.0}, weight above 0.5: {:.3}\n",
                strategy.name,
                steps,
                recording.name(),
                r.tv,
                r.chi_square.map(|c| format!("{:.2e}", c.p_value)).unwrap_or_else(|| "n/a".into()),
                r.acceptance_rate(),
                r.ess,
                r.fraction_above_half
            ));
            entries.push(entry(&strategy, recording, steps, &r));
        }
    }
    // The error curves
    let checkpoints = log_checkpoints(100.min(cfg.max_steps), cfg.max_steps, 4);
    let mut curves = Vec::new();
    for strategy in strategies(cfg) {
        let mut tv = vec![0.0; checkpoints.len()];
        let mut chi = vec![0.0; checkpoints.len()];
        let mut secs = vec![0.0; checkpoints.len()];
        for _ in 0..cfg.repeats {
            let rc = RunConfig {
                steps: cfg.max_steps,
                bins: cfg.bins,
                recording: Recording::ExpectedValues,
                checkpoints: checkpoints.clone(),
                trace_len: 0,
            };
            let r = one_dim::run(&strategy, &rc, rng::stream(cfg.seed, stream))?;
            stream += 1;
            progress(cfg.max_steps);
            for (i, c) in r.checkpoints.iter().enumerate() {
                tv[i] += c.tv / cfg.repeats as f64;
                chi[i] += c.chi_square_divergence / cfg.repeats as f64;
                secs[i] += c.seconds / cfg.repeats as f64;
            }
        }
        report.push_str(&format!(
            "{:<14} error curve: TV {:.4} at {} mutations ({:.2} s), mean of {} chains\n",
            strategy.name,
            tv.last().copied().unwrap_or(f64::NAN),
            cfg.max_steps,
            secs.last().copied().unwrap_or(f64::NAN),
            cfg.repeats
        ));
        curves.push((strategy.name.clone(), checkpoints.clone(), secs, tv, chi));
    }
    write_error_figures(out, &curves)?;
    let error_curves = curves
        .iter()
        .map(|(name, n, s, tv, chi)| ErrorCurve {
            name: name.clone(),
            recording: "expected values",
            chains: cfg.repeats,
            points: (0..n.len())
                .map(|i| ErrorPoint {
                    steps: n[i],
                    seconds: s[i],
                    tv_distance: tv[i],
                    chi_square_divergence: chi[i],
                })
                .collect(),
        })
        .collect();
    let summary = output::to_json(&Summary {
        chapter: "ch02_one_dimension",
        seed: cfg.seed,
        seconds: start.elapsed().as_secs_f64(),
        bins: cfg.bins,
        p_mutate1: cfg.p1,
        width: cfg.width,
        strategies: entries,
        error_curves,
    })?;
    output::write_json(&out.join("summary.json"), &summary)?;
    Ok(OneDimOutcome { report, summary })
}

/// One histogram: its CSV (bin_lo, bin_hi, density) and its figure with the exact pdf.
fn write_histogram(
    out: &Path,
    name: &str,
    strategy: &Strategy,
    steps: u64,
    recording: Recording,
    r: &RunResult,
) -> Result<(), Error> {
    let h = &r.histogram;
    let density = h.density();
    let rows: Vec<Vec<f64>> = (0..h.bins())
        .map(|i| {
            let (lo, hi) = h.bin_edges(i);
            vec![lo, hi, density[i]]
        })
        .collect();
    output::write_csv(
        &out.join(format!("{name}.csv")),
        &["bin_lo", "bin_hi", "density"],
        &rows,
    )?;
    let title = format!(
        "{}, {} mutations, {}",
        strategy.name,
        steps,
        recording.name()
    );
    let exact = |x: f64| one_dim::pdf(x);
    HistogramChart {
        title: &title,
        x_label: "x",
        bin_edges: &h.edges(),
        density: &density,
        exact_pdf: Some(&exact),
        exact_name: "exact pdf 12 (x - 0.5)^2",
        size: HALF_WIDTH_SIZE,
        ..Default::default()
    }
    .write(&out.join(format!("{name}.svg")))?;
    Ok(())
}

/// Steps of the trace figures: enough for the mix to cross the middle many times, few
/// enough for each run of small steps to show.
const TRACE_STEPS: usize = 2000;

/// The trace figure `trace_<strategy>.svg`: the state x_i against the step i over the first
/// [`TRACE_STEPS`] steps, with the line x = 0.5 that separates the two halves of f.
fn write_trace(out: &Path, strategy: &Strategy, trace: &[f64]) -> Result<(), Error> {
    let trace = &trace[..trace.len().min(TRACE_STEPS)];
    let n = trace.len();
    let mut x = Series::new(
        "x_i",
        trace
            .iter()
            .enumerate()
            .map(|(i, &x)| ((i + 1) as f64, x))
            .collect(),
    );
    x.markers = false;
    let middle = Series::guide("x = 0.5", vec![(1.0, 0.5), (n as f64, 0.5)]);
    LineChart {
        title: &format!("{}: the first {n} states", strategy.name),
        x_label: "step i",
        y_label: "state x_i",
        series: &[x, middle],
        size: HALF_WIDTH_SIZE,
        ..Default::default()
    }
    .write_svg_and_png(out, &format!("trace_{}", strategy.slug()))?;
    Ok(())
}

type Curve = (String, Vec<u64>, Vec<f64>, Vec<f64>, Vec<f64>);

/// Where the guide lines of the error figures run: through this fraction of mutate₁'s first
/// value, so that they lie beside mutate₁'s curve, which follows the rate closely, not on it.
const GUIDE_SHIFT: f64 = 1.0 / 3.0;

/// Figures 2.x: TV against mutations and against seconds, chi-square divergence against mutations.
fn write_error_figures(out: &Path, curves: &[Curve]) -> Result<(), Error> {
    let make =
        |x: &dyn Fn(&Curve, usize) -> f64, y: &dyn Fn(&Curve, usize) -> f64| -> Vec<Series> {
            curves
                .iter()
                .map(|c| {
                    Series::new(
                        c.0.clone(),
                        (0..c.1.len()).map(|i| (x(c, i), y(c, i))).collect(),
                    )
                })
                .collect()
        };
    let tv_steps = with_shifted_power_law(
        make(&|c, i| c.1[i] as f64, &|c, i| c.3[i]),
        "1 / sqrt(mutations), 3x below mutate1",
        -0.5,
        GUIDE_SHIFT,
    );
    let tv_secs = with_shifted_power_law(
        make(&|c, i| c.2[i], &|c, i| c.3[i]),
        "1 / sqrt(seconds), 3x below mutate1",
        -0.5,
        GUIDE_SHIFT,
    );
    let chi_steps = with_shifted_power_law(
        make(&|c, i| c.1[i] as f64, &|c, i| c.4[i]),
        "1 / mutations, 3x below mutate1",
        -1.0,
        GUIDE_SHIFT,
    );
    // Figures 2.11 and 2.12 share a row of the page; 2.13 has the page's width
    for (file, title, x_label, y_label, series, size) in [
        (
            "tv_vs_mutations",
            "Histogram error against mutations",
            "mutations",
            "total variation distance",
            &tv_steps,
            HALF_WIDTH_SIZE,
        ),
        (
            "tv_vs_seconds",
            "Histogram error against time",
            "seconds",
            "total variation distance",
            &tv_secs,
            DEFAULT_SIZE,
        ),
        (
            "chi2_vs_mutations",
            "Chi-square divergence against mutations",
            "mutations",
            "chi-square divergence",
            &chi_steps,
            HALF_WIDTH_SIZE,
        ),
    ] {
        let chart = LineChart {
            title,
            x_label,
            y_label,
            series,
            log_x: true,
            log_y: true,
            size,
            ..Default::default()
        };
        chart.write_svg_and_png(out, file)?;
    }
    Ok(())
}
