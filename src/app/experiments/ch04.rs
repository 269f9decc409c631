//! Chapter 4's experiment: exponentially distributed perturbation sizes on chapter 3's scene.
//!
//! The chapter renders the same motion-blurred image as chapter 3, against the same
//! stratified reference, with one more Metropolis perturbation: steps whose length is
//! log-uniform between r_min and r_max pixels (and time steps log-uniform between t_min and
//! t_max). The deck gives no values for the four sizes, so the chapter measures them first: a
//! study renders every (r_min, r_max) of a grid at one budget (with one time range), then
//! every (t_min, t_max) of a grid with the best space range, and keeps the pair of ranges with
//! the lowest RMSE. The budget sweep then compares, on one error-against-time plot,
//! stratified sampling, chapter 3's three fixed perturbations and the exponential one at the
//! chosen ranges and at a narrower and a wider one. Along the way it records what the chain
//! does with each size of step: the histogram of proposed step lengths against their exact
//! density, the acceptance rate by step length, and the effective sample size of the
//! indicator that the chain's state lies in a chosen block of pixels.

use std::path::Path;

use serde::Serialize;
use serde_json::Value;

use super::ch03::{self, Measured, Setup, render_seed};
pub use super::{Error, Progress};
use crate::app::cli::{
    ChapterFlags, CommonArgs, FlagsError, parse_positive, parse_probability, parse_size, parse_spp,
};
use crate::exponential::ExponentialPerturbation;
use crate::figures::error_image::ErrorScale;
use crate::figures::output::{self, file_label};
use crate::figures::plot::{HistogramChart, LineChart, Series, with_power_law};
use crate::motion_blur::image_chain::{ChainDiagnostics, DiagnosticsConfig, UniformPerturbation};
use crate::motion_blur::scene::MotionScene;
use crate::stats::autocorr;

/// Settings of chapter 4.
#[derive(Clone, Debug)]
pub struct ExponentialConfig {
    /// Chapter 3's settings: image size, seed, budgets (`spp_list`), reference, chains,
    /// P(new sample), recording, filter and the study budget (`study_spp`).
    pub base: ch03::MotionBlurConfig,
    /// The (r_min, r_max) ranges of the study, in pixels.
    pub study_r: Vec<(f64, f64)>,
    /// The (t_min, t_max) ranges of the study.
    pub study_t: Vec<(f64, f64)>,
    /// The time range used while the space ranges are compared.
    pub study_t_first: (f64, f64),
    /// The space ranges the sweep compares with the chosen one (with the chosen time range).
    pub compare_r: Vec<(f64, f64)>,
    /// The block [u0, u1) × [v0, v1) of pixels whose indicator's ESS is measured.
    pub region: [f64; 4],
    /// Bins per decade of the step-length histograms.
    pub bins_per_decade: usize,
}

impl ExponentialConfig {
    /// The chapter's defaults at `width × height`: budgets 1, 2, 4, …, 64 spp, chapter 3's
    /// reference (4096 spp), 64 chains, P(new sample) = 0.1, the study at 16 spp over
    /// r_max = 1%, 4%, 16% and 100% of the image diagonal (r_min = 0.1 px) and r_min = 0.01
    /// and 1 px (r_max = 4%), then over four time ranges; the sweep's other ranges are
    /// (0.1, 1% of the diagonal) and (0.1 px, the diagonal); the ESS block is the central
    /// quarter of the image's width and height.
    pub fn new(seed: u64, width: usize, height: usize) -> ExponentialConfig {
        let diag = (width as f64).hypot(height as f64);
        let base = ch03::MotionBlurConfig {
            spp_list: (0..=6).map(|k| 1 << k).collect(),
            ..ch03::MotionBlurConfig::new(seed, width, height)
        };
        let (w, h) = (width as f64, height as f64);
        ExponentialConfig {
            base,
            study_r: vec![
                (0.1, 0.01 * diag),
                (0.1, 0.04 * diag),
                (0.1, 0.16 * diag),
                (0.1, diag),
                (0.01, 0.04 * diag),
                (1.0, 0.04 * diag),
            ],
            study_t: vec![(1e-4, 0.01), (1e-4, 0.1), (1e-3, 0.1), (1e-4, 1.0)],
            study_t_first: (1e-4, 0.1),
            compare_r: vec![(0.1, 0.01 * diag), (0.1, diag)],
            region: [0.375 * w, 0.625 * w, 0.375 * h, 0.625 * h],
            bins_per_decade: 8,
        }
    }
}

/// The flags of `ch04_exponential`: chapter 3's that the chapter sets, with its own
/// defaults (budgets up to 64 spp); the study's ranges follow the image size.
#[derive(Clone, Debug, clap::Args)]
pub struct Flags {
    /// Image width in pixels.
    #[arg(long, default_value = "320", value_parser = parse_size)]
    pub width: usize,
    /// Image height in pixels.
    #[arg(long, default_value = "240", value_parser = parse_size)]
    pub height: usize,
    /// Budgets in samples per pixel, comma-separated.
    #[arg(long, default_value = "1,2,4,8,16,32,64", value_delimiter = ',', value_parser = parse_spp)]
    pub spp: Vec<usize>,
    /// Samples per pixel of the stratified reference image (cached in the output folder).
    #[arg(long, default_value = "4096", value_parser = parse_spp)]
    pub reference_spp: usize,
    /// Budget (samples per pixel) of the study that picks the perturbation sizes.
    #[arg(long, default_value = "16", value_parser = parse_spp)]
    pub study_spp: usize,
    /// Metropolis chains per image.
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    pub chains: u64,
    /// Probability of the new-sample mutation (the perturbation otherwise).
    #[arg(long, default_value = "0.1", value_parser = parse_probability)]
    pub p_new: f64,
    /// Error images: full red or blue at an error of this fraction of the reference's mean
    /// luminance for a render of 256 samples per pixel, and sqrt(256 / n) times it for one
    /// of n (an error falls as one over the root of the samples)
    #[arg(long, value_name = "FRACTION", default_value_t = ErrorScale::DEFAULT,
          value_parser = parse_positive)]
    pub error_scale: f64,
}

impl ChapterFlags for Flags {
    type Config = ExponentialConfig;
    /// The defaults of [`ExponentialConfig::new`] at the flags' size, with the flags' budgets (in
    /// increasing order, each once), reference, study budget, chains and P(new sample).
    fn config(self, common: &CommonArgs) -> Result<ExponentialConfig, FlagsError> {
        let mut spp_list = self.spp;
        spp_list.sort_unstable();
        spp_list.dedup();
        let defaults = ExponentialConfig::new(common.seed, self.width, self.height);
        Ok(ExponentialConfig {
            base: ch03::MotionBlurConfig {
                spp_list,
                reference_spp: self.reference_spp,
                study_spp: self.study_spp,
                chains: self.chains as usize,
                p_new: self.p_new,
                error_scale: self.error_scale,
                ..defaults.base.clone()
            },
            ..defaults
        })
    }
}

/// What the chapter prints and writes.
pub struct ExponentialOutcome {
    /// The text report.
    pub report: String,
    /// The content of `summary.json`.
    pub summary: Value,
}

/// Chapter 3's fixed perturbations (±du px, ±dt), compared in the sweep.
const FIXED: [(f64, f64); 3] = [(8.0, 0.01), (80.0, 0.5), (0.5, 0.001)];

/// Units of progress `run` reports in total (samples of L).
pub fn work(cfg: &ExponentialConfig) -> u64 {
    let b = &cfg.base;
    let px = (b.width * b.height) as u64;
    let methods = 1 + FIXED.len() as u64 + 1 + cfg.compare_r.len() as u64;
    let sweep: u64 = b.spp_list.iter().map(|&s| methods * s as u64 * px).sum();
    let study = (cfg.study_r.len() + cfg.study_t.len()) as u64 * b.study_spp as u64 * px;
    b.reference_spp as u64 * px + sweep + study
}

/// An exponential perturbation of the ranges `r` and `t`, with r_min lowered to r_max if
/// needed (so a grid relative to a tiny image still makes valid ranges).
fn exponential(
    (r_min, r_max): (f64, f64),
    (t_min, t_max): (f64, f64),
) -> Result<ExponentialPerturbation, Error> {
    Ok(ExponentialPerturbation::new(
        r_min.min(r_max),
        r_max,
        t_min.min(t_max),
        t_max,
    )?)
}

/// (t_min, t_max) of `p`.
fn times(p: &ExponentialPerturbation) -> (f64, f64) {
    (p.t_min, p.t_max)
}

/// The diagnostics every exponential render records.
fn diagnostics(cfg: &ExponentialConfig) -> DiagnosticsConfig {
    let b = &cfg.base;
    let diag = (b.width as f64).hypot(b.height as f64);
    // From 1e-3 px to past the diagonal, whole decades
    let decades = (diag * 2.0).log10().ceil() as i32 + 3;
    DiagnosticsConfig {
        size_lo: 1e-3,
        size_hi: 10f64.powi(decades - 3),
        size_bins: decades as usize * cfg.bins_per_decade,
        region: cfg.region,
        trace_len: 1 << 22,
    }
}

// ANCHOR: ess
/// The first chain's ESS of the region indicator, if the trace is long enough to tell and
/// not constant.
fn ess(d: Option<&ChainDiagnostics>) -> Option<f64> {
    let trace = &d?.trace;
    autocorr::integrated_autocorrelation_time(trace)
        .ok()
        .map(|iat| iat.ess())
}
// ANCHOR_END: ess

/// The perturbation's acceptance rate (the mutation that is not the new sample).
fn acceptance(m: &Measured) -> Option<f64> {
    m.metropolis.as_ref().and_then(|r| {
        r.stats
            .iter()
            .find(|s| s.name != "new sample")
            .map(|s| s.acceptance_rate())
    })
}

/// `summary.json` of chapter 4.
#[derive(Serialize)]
struct Summary {
    /// "ch04_exponential".
    chapter: &'static str,
    /// Chapter 3's settings.
    #[serde(flatten)]
    settings: ch03::Settings,
    /// The error images' scale (all at the largest budget).
    error_images: Vec<ch03::ErrorImageScale>,
    /// Each estimator at each budget, then the study's.
    estimators: Vec<Entry>,
    /// The exponential perturbation's ranges the study chose.
    chosen: Ranges,
    /// The block [u0, u1, v0, v1) of pixels whose indicator's ESS is measured.
    ess_region: [f64; 4],
    /// Each method at the largest budget.
    table: Vec<TableRow>,
}

/// An estimator's entry: chapter 3's, its ESS and its exponential ranges.
#[derive(Serialize)]
struct Entry {
    /// Chapter 3's entry.
    #[serde(flatten)]
    m: ch03::EstimatorEntry,
    /// The ESS of the region's indicator (`null` without one).
    ess: Option<f64>,
    /// The ranges of an exponential perturbation.
    #[serde(flatten)]
    exponential: Option<Ranges>,
}

/// The ranges of an exponential perturbation.
#[derive(Serialize)]
struct Ranges {
    /// Smallest step in space, pixels.
    r_min: f64,
    /// Largest step in space, pixels.
    r_max: f64,
    /// Smallest step in time.
    t_min: f64,
    /// Largest step in time.
    t_max: f64,
}

impl Ranges {
    fn of(p: &ExponentialPerturbation) -> Ranges {
        Ranges {
            r_min: p.r_min,
            r_max: p.r_max,
            t_min: p.t_min,
            t_max: p.t_max,
        }
    }
}

/// A method's row of the table.
#[derive(Serialize)]
struct TableRow {
    /// The method.
    method: String,
    /// Samples of L it spent.
    samples: u64,
    /// Seconds it took.
    seconds: f64,
    /// RMSE against the reference.
    rmse: f64,
    /// The perturbation's acceptance rate (`null` for stratified sampling).
    acceptance_rate: Option<f64>,
    /// The ESS of the region's indicator.
    ess: Option<f64>,
}

/// A perturbation of the sweep: one of chapter 3's fixed sizes or an exponential one.
#[derive(Clone, Copy)]
enum Method {
    Fixed(UniformPerturbation),
    Exponential(ExponentialPerturbation),
}

/// A measured estimator with its ESS and its exponential ranges, if any.
struct Row {
    m: Measured,
    exponential: Option<ExponentialPerturbation>,
}

impl Row {
    fn ess(&self) -> Option<f64> {
        ess(self
            .m
            .metropolis
            .as_ref()
            .and_then(|r| r.diagnostics.as_ref()))
    }

    fn entry(&self) -> Entry {
        Entry {
            m: self.m.entry(),
            ess: self.ess(),
            exponential: self.exponential.as_ref().map(Ranges::of),
        }
    }

    /// The table row: method, samples, seconds, RMSE, acceptance rate, ESS.
    fn table_line(&self) -> String {
        let opt = |x: Option<f64>, p: usize| x.map_or("-".to_string(), |x| format!("{x:.p$}"));
        format!(
            "{:<46} {:>4} spp {:>10} {:>8.3} s  RMSE {:.5}  accept {:>5}  ESS {:>8}\n",
            self.m.name,
            self.m.spp,
            self.m.samples,
            self.m.seconds,
            self.m.rmse,
            opt(acceptance(&self.m), 3),
            opt(self.ess(), 0),
        )
    }
}

/// The name of an exponential estimator.
fn exp_name(p: &ExponentialPerturbation) -> String {
    format!(
        "exponential r {}..{} px, t {}..{}",
        short(p.r_min),
        short(p.r_max),
        short(p.t_min),
        short(p.t_max)
    )
}

/// A number in three significant digits (in exponent form when very large or small).
fn short(x: f64) -> String {
    file_label(format!("{x:.2e}").parse::<f64>().unwrap_or(x))
}

/// Runs the chapter and writes the images, the figures and `summary.json` into `out`.
pub fn run(
    cfg: &ExponentialConfig,
    out: &Path,
    progress: Progress,
) -> Result<ExponentialOutcome, Error> {
    let start = std::time::Instant::now();
    let b = &cfg.base;
    ch03::check_budgets(b)?;
    if cfg.study_r.is_empty() || cfg.study_t.is_empty() {
        return Err("the study needs at least one space range and one time range".into());
    }
    let scene = MotionScene::default_scene(b.width, b.height)?;
    let mut report = String::new();
    // The reference image: chapter 3's, rendered and cached the same way
    let (reference, cached) = ch03::reference(b, &scene, out, progress)?;
    report.push_str(&format!(
        "reference: {} spp stratified, {} ({})\n",
        b.reference_spp,
        ch03::reference_path(b, out).display(),
        if cached { "cached" } else { "rendered" }
    ));
    ch03::write_reference_images(out, &reference)?;
    let setup = Setup {
        cfg: b,
        scene: &scene,
        reference: &reference,
        progress,
    };
    let diag = diagnostics(cfg);
    let render = |p: ExponentialPerturbation, spp: usize, seed: u64| -> Result<Row, Error> {
        let m = ch03::metropolis_with(&setup, spp, p, Some(diag.clone()), exp_name(&p), seed)?;
        Ok(Row {
            m,
            exponential: Some(p),
        })
    };
    // ANCHOR: study
    // The study: all renders share one seed, so their differences are the ranges', not noise
    let study_seed = render_seed(b.seed, 1000);
    report.push_str(&format!("study at {} spp:\n", b.study_spp));
    let mut study = Vec::new();
    for &r in &cfg.study_r {
        let row = render(exponential(r, cfg.study_t_first)?, b.study_spp, study_seed)?;
        report.push_str(&row.table_line());
        study.push(row);
    }
    let best_r = study
        .iter()
        .min_by(|a, b| a.m.rmse.total_cmp(&b.m.rmse))
        .and_then(|row| row.exponential)
        .map(|p| (p.r_min, p.r_max))
        .ok_or("the study rendered nothing")?;
    // The time ranges with the best space range (its first render is among them already)
    let first_best = study
        .iter()
        .position(|row| row.exponential.map(|p| (p.r_min, p.r_max)) == Some(best_r))
        .ok_or("the study rendered nothing")?;
    let mut candidates = vec![first_best];
    for &t in &cfg.study_t {
        let p = exponential(best_r, t)?;
        if (p.t_min, p.t_max) == times(&exponential(best_r, cfg.study_t_first)?) {
            continue;
        }
        let row = render(p, b.study_spp, study_seed)?;
        report.push_str(&row.table_line());
        candidates.push(study.len());
        study.push(row);
    }
    let best_t = candidates
        .iter()
        .map(|&i| &study[i])
        .min_by(|a, b| a.m.rmse.total_cmp(&b.m.rmse))
        .and_then(|row| row.exponential)
        .map(|p| times(&p))
        .ok_or("the study rendered nothing")?;
    let chosen = exponential(best_r, best_t)?;
    // ANCHOR_END: study
    report.push_str(&format!("chosen: {}\n", exp_name(&chosen)));
    // The sweep: every method at every budget
    let mut methods: Vec<Method> = FIXED
        .iter()
        .map(|&(du, dt)| Ok(Method::Fixed(UniformPerturbation::new(du, dt)?)))
        .collect::<Result<_, Error>>()?;
    methods.push(Method::Exponential(chosen));
    for &r in &cfg.compare_r {
        methods.push(Method::Exponential(exponential(r, best_t)?));
    }
    let mut curves: Vec<Vec<Row>> = (0..=methods.len()).map(|_| Vec::new()).collect();
    let mut seed_index = 1;
    let largest = b.spp_list.iter().copied().max().unwrap_or(1);
    let error_images = ch03::error_scale(b, &reference, largest);
    for &spp in &b.spp_list {
        let (s, film) = ch03::stratified_render(&setup, spp, render_seed(b.seed, seed_index))?;
        seed_index += 1;
        if spp == largest {
            let stem = format!("stratified_{spp}spp");
            ch03::write_images(out, &stem, &film, &reference, &error_images.scale)?;
        }
        curves[0].push(Row {
            m: s,
            exponential: None,
        });
        for (i, kind) in methods.iter().enumerate() {
            let seed = render_seed(b.seed, seed_index);
            seed_index += 1;
            let row = match *kind {
                Method::Exponential(p) => render(p, spp, seed)?,
                Method::Fixed(p) => {
                    let name = format!("metropolis ±{}px ±{}", file_label(p.du), file_label(p.dt));
                    let m = ch03::metropolis_with(&setup, spp, p, Some(diag.clone()), name, seed)?;
                    Row {
                        m,
                        exponential: None,
                    }
                }
            };
            if spp == largest
                && let Some(f) = row.m.film()
            {
                let stem = match kind {
                    Method::Fixed(p) => {
                        format!("metropolis_{spp}spp_{}px", file_label(p.du))
                    }
                    Method::Exponential(p) if *p == chosen => {
                        format!("exponential_{spp}spp")
                    }
                    Method::Exponential(p) => {
                        format!(
                            "exponential_{spp}spp_r{}-{}",
                            short(p.r_min),
                            short(p.r_max)
                        )
                    }
                };
                ch03::write_images(out, &stem, f, &reference, &error_images.scale)?;
            }
            curves[i + 1].push(row);
        }
    }
    // The table at the largest budget
    report.push_str(&format!("at {largest} spp:\n"));
    for c in &curves {
        if let Some(row) = c.last() {
            report.push_str(&row.table_line());
        }
    }
    // The chosen exponential render at the largest budget shows the step lengths
    let chosen_row = curves[FIXED.len() + 1]
        .last()
        .ok_or("the sweep rendered nothing")?;
    let sizes = chosen_row
        .m
        .metropolis
        .as_ref()
        .and_then(|m| m.diagnostics.as_ref())
        .ok_or("the chosen render recorded no step lengths")?;
    for skipped in write_figures(out, &curves, &chosen, sizes)? {
        report.push_str(&format!("{skipped}\n"));
    }
    let table = curves
        .iter()
        .filter_map(|c| c.last())
        .map(|row| TableRow {
            method: row.m.name.clone(),
            samples: row.m.samples,
            seconds: row.m.seconds,
            rmse: row.m.rmse,
            acceptance_rate: acceptance(&row.m),
            ess: row.ess(),
        })
        .collect();
    let estimators = curves
        .iter()
        .flat_map(|c| c.iter().map(Row::entry))
        .chain(study.iter().map(|row| {
            let mut e = row.entry();
            e.m.study = true;
            e
        }))
        .collect();
    // Chapter 3's keys (its du, dt: the first fixed perturbation), then this chapter's
    let summary = output::to_json(&Summary {
        chapter: "ch04_exponential",
        settings: ch03::Settings::new(b, start.elapsed().as_secs_f64(), cached),
        error_images: vec![error_images],
        estimators,
        chosen: Ranges::of(&chosen),
        ess_region: cfg.region,
        table,
    })?;
    output::write_json(&out.join("summary.json"), &summary)?;
    Ok(ExponentialOutcome { report, summary })
}

/// Figures 4.x: step lengths against their density, acceptance by step length, and error
/// against time for every method. Returns a line for each figure left out for want of data.
fn write_figures(
    out: &Path,
    curves: &[Vec<Row>],
    chosen: &ExponentialPerturbation,
    sizes: &ChainDiagnostics,
) -> Result<Vec<String>, Error> {
    let mut skipped = Vec::new();
    // Histogram of log10 of the proposed step length, against its exact density: flat,
    // 1 / log10(r_max / r_min) on [log10 r_min, log10 r_max], shown averaged over the bins
    let edges: Vec<f64> = sizes.size_edges.iter().map(|e| e.log10()).collect();
    let total = sizes.proposed.iter().sum::<u64>() + sizes.outside;
    let density: Vec<f64> = sizes
        .proposed
        .iter()
        .zip(edges.windows(2))
        .map(|(&c, e)| c as f64 / (total.max(1) as f64 * (e[1] - e[0])))
        .collect();
    // The exact density averaged over each bin, as the bars are: P(bin) / width
    let exact_bins: Vec<f64> = sizes
        .size_edges
        .windows(2)
        .zip(edges.windows(2))
        .map(|(r, e)| (chosen.radius_cdf(r[1]) - chosen.radius_cdf(r[0])) / (e[1] - e[0]))
        .collect();
    let exact = |x: f64| {
        let i = edges.partition_point(|&e| e <= x);
        if i == 0 || i > exact_bins.len() {
            0.0
        } else {
            exact_bins[i - 1]
        }
    };
    let title = format!(
        "Proposed step lengths, r from {} to {} px",
        short(chosen.r_min),
        short(chosen.r_max)
    );
    let chart = HistogramChart {
        title: &title,
        x_label: "log10 of the step length |(du, dv)| in pixels",
        y_label: "density of log10 r",
        bin_edges: &edges,
        density: &density,
        exact_pdf: Some(&exact),
        estimate_name: "proposals of the chain",
        exact_name: "exact, averaged over each bin",
        ..Default::default()
    };
    for ext in ["svg", "png"] {
        chart.write(&out.join(format!("step_lengths.{ext}")))?;
    }
    // Acceptance by step length, for every Metropolis method at the largest budget
    let by_size: Vec<Series> = curves
        .iter()
        .filter_map(|c| c.last())
        .filter_map(|row| {
            let d = row.m.metropolis.as_ref()?.diagnostics.as_ref()?;
            let points = d
                .proposed
                .iter()
                .zip(&d.accepted)
                .zip(d.size_edges.windows(2))
                // Bins with too few proposals to show a rate are left out
                .filter(|((p, _), _)| **p >= MIN_PROPOSALS)
                .map(|((&p, &a), e)| ((e[0] * e[1]).sqrt(), a as f64 / p as f64))
                .collect::<Vec<_>>();
            (!points.is_empty()).then(|| Series::new(row.m.name.clone(), points))
        })
        .collect();
    if by_size.is_empty() {
        skipped.push(format!(
            "acceptance_by_step_length: not drawn, no step-length bin got {MIN_PROPOSALS} \
             perturbations at this budget (a larger --spp, or --p-new below 1, fills them)"
        ));
    } else {
        LineChart {
            title: "Acceptance rate by proposed step length",
            x_label: "step length |(du, dv)| in pixels",
            y_label: "acceptance rate",
            series: &by_size,
            log_x: true,
            y_range: Some((0.0, 1.0)),
            ..Default::default()
        }
        .write_svg_and_png(out, "acceptance_by_step_length")?;
    }
    // Error against time
    let by_seconds: Vec<Series> = curves
        .iter()
        .filter(|c| !c.is_empty())
        .map(|c| {
            Series::new(
                c[0].m.name.clone(),
                c.iter().map(|r| (r.m.seconds, r.m.rmse)).collect(),
            )
        })
        .collect();
    let by_seconds = with_power_law(by_seconds, "1 / sqrt(seconds)", -0.5);
    LineChart {
        title: "Image error against time",
        x_label: "seconds",
        y_label: "RMSE against the reference",
        series: &by_seconds,
        log_x: true,
        log_y: true,
        ..Default::default()
    }
    .write_svg_and_png(out, "rmse_vs_seconds")?;
    Ok(skipped)
}

/// Proposals a step-length bin needs for its acceptance rate to be drawn.
const MIN_PROPOSALS: u64 = 100;
