//! Chapter 3's experiment: motion blur rendered two ways at the same budget. Stratified
//! distribution ray tracing spends `spp` samples of L(u, v, t) on every pixel; Metropolis
//! sampling spends the same total number of samples on a few chains wandering over the
//! whole (u, v, t) domain, after a bootstrap that estimates the image's brightness b. Both
//! are compared with a long stratified reference image by their RMSE, against samples and
//! against seconds, and a parameter study shows what too large and too small perturbations
//! do to the acceptance rate and to the image.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::builder::TypedValueParser as _;
use serde::Serialize;
use serde_json::Value;

pub use super::{Error, Progress};
use crate::app::cli::{FlagsError, parse_positive, parse_probability, parse_size, parse_spp};
use crate::figures::error_image::{ErrorScale, error_image};
use crate::figures::output::{self, file_label};
use crate::figures::plot::{LineChart, Series, with_power_law};
use crate::film::{self, Film, Region};
use crate::mcmc::recording::Recording;
use crate::motion_blur::image_chain::{
    self, DiagnosticsConfig, Filter, ImagePerturbation, MetropolisConfig, MetropolisImage,
    UniformPerturbation, render_metropolis_with, render_stratified,
};
use crate::motion_blur::scene::MotionScene;

/// Settings of chapter 3, and the flags of `ch03_motion_blur` that set them.
#[derive(Clone, Debug, clap::Args)]
pub struct MotionBlurConfig {
    /// Seed of every random stream (the binary's `--seed`).
    #[arg(skip = crate::app::cli::DEFAULT_SEED)]
    pub seed: u64,
    /// Image width in pixels.
    #[arg(long, default_value = "320", value_parser = parse_size)]
    pub width: usize,
    /// Image height in pixels.
    #[arg(long, default_value = "240", value_parser = parse_size)]
    pub height: usize,
    /// Budgets in samples per pixel, comma-separated (e.g. 1,2,4,...,256 for the full
    /// study); each estimator gets `spp · width · height` samples.
    #[arg(long = "spp", value_name = "SPP", default_value = "1,2,4,8,16,32,64,128,256",
          value_delimiter = ',', value_parser = parse_spp)]
    pub spp_list: Vec<usize>,
    /// Samples per pixel of the stratified reference image (cached in the output folder).
    #[arg(long, default_value = "4096", value_parser = parse_spp)]
    pub reference_spp: usize,
    /// Metropolis chains per image.
    #[arg(long, default_value = "64",
          value_parser = clap::value_parser!(u64).range(1..=100_000).map(|n| n as usize))]
    pub chains: usize,
    /// Probability of the new-sample mutation (the perturbation otherwise).
    #[arg(long, default_value = "0.1", value_parser = parse_probability)]
    pub p_new: f64,
    /// Largest perturbation of u and v, in pixels.
    #[arg(long, default_value = "8", value_parser = parse_positive)]
    pub du: f64,
    /// Largest perturbation of the time t (the shutter is [0, 1]).
    #[arg(long, default_value = "0.01", value_parser = parse_positive)]
    pub dt: f64,
    /// Expected values (the default) or plain recording.
    #[arg(long = "plain", action = clap::ArgAction::SetTrue,
          value_parser = clap::builder::BoolishValueParser::new().map(recording),
          help = "Record the chain's state once per step instead of expected values")]
    pub recording: Recording,
    /// Reconstruction filter of the Metropolis images.
    #[arg(long, value_enum, default_value = "box")]
    pub filter: Filter,
    /// Budget (samples per pixel) of the perturbation-size study.
    #[arg(long, default_value = "16", value_parser = parse_spp)]
    pub study_spp: usize,
    /// Error images: full red or blue at an error of this fraction of the reference's mean
    /// luminance for a render of 256 samples per pixel, and sqrt(256 / n) times it for one
    /// of n (an error falls as one over the root of the samples)
    #[arg(long, value_name = "FRACTION", default_value_t = ErrorScale::DEFAULT,
          value_parser = parse_positive)]
    pub error_scale: f64,
}

impl crate::app::cli::ChapterFlags for MotionBlurConfig {
    type Config = MotionBlurConfig;
    /// The flags' settings with `--seed`, the budgets in increasing order, each once.
    fn config(
        mut self,
        common: &crate::app::cli::CommonArgs,
    ) -> Result<MotionBlurConfig, FlagsError> {
        self.seed = common.seed;
        self.spp_list.sort_unstable();
        self.spp_list.dedup();
        Ok(self)
    }
}

/// The recording of `--plain`.
fn recording(plain: bool) -> Recording {
    if plain {
        Recording::Plain
    } else {
        Recording::ExpectedValues
    }
}

impl MotionBlurConfig {
    /// The chapter's defaults (those of the flags) at `width × height`: budgets 1, 2, 4, …,
    /// 256 spp, a 4096 spp reference, 64 chains, P(new sample) = 0.1, perturbations of ±8
    /// pixels and ±0.01 in time, expected values, box filter, the study at 16 spp, error
    /// images full at a quarter of the mean luminance at 256 spp.
    pub fn new(seed: u64, width: usize, height: usize) -> MotionBlurConfig {
        MotionBlurConfig {
            seed,
            width,
            height,
            ..crate::app::cli::defaults()
        }
    }
}

/// What the chapter prints and writes.
pub struct MotionBlurOutcome {
    /// The text report.
    pub report: String,
    /// The content of `summary.json`.
    pub summary: Value,
}

// ANCHOR: split_budget
/// Splits a budget of `total` samples into a bootstrap (a tenth, at least 1024, but never
/// more than half the budget and at least 2) and `chains` chains of equal length (at least
/// one mutation each). Returns (bootstrap samples, mutations per chain).
pub fn split_budget(total: u64, chains: usize) -> (usize, u64) {
    let bootstrap = (total / 10).max(1024).min(total / 2).max(2);
    let mutations = ((total.saturating_sub(bootstrap)) / chains.max(1) as u64).max(1);
    (bootstrap as usize, mutations)
}
// ANCHOR_END: split_budget

/// Checks that every budget (the sweep's and the study's) leaves each of the `--chains`
/// chains at least one mutation, so that no render takes more samples than its budget.
pub fn check_budgets(cfg: &MotionBlurConfig) -> Result<(), Error> {
    if cfg.spp_list.is_empty() || cfg.spp_list.contains(&0) || cfg.study_spp == 0 {
        return Err("the budgets (--spp, --study-spp) must be counts of at least 1".into());
    }
    let px = (cfg.width * cfg.height) as u64;
    let smallest = cfg
        .spp_list
        .iter()
        .copied()
        .chain([cfg.study_spp])
        .min()
        .unwrap_or(1);
    let total = smallest as u64 * px;
    let (bootstrap, _) = split_budget(total, cfg.chains);
    let room = total.saturating_sub(bootstrap as u64);
    if (cfg.chains as u64) > room {
        return Err(format!(
            "--chains {} is more than the {room} mutations left at {smallest} spp \
             ({total} samples, {bootstrap} of them for b): use at most {room} chains, or larger budgets",
            cfg.chains
        )
        .into());
    }
    Ok(())
}

/// The perturbation sizes of the study: the deck's too large, the default, and too small.
fn study_sizes(cfg: &MotionBlurConfig) -> [(f64, f64); 3] {
    [(80.0, 0.5), (cfg.du, cfg.dt), (0.5, 0.001)]
}

/// Units of progress `run` reports in total (samples of L).
pub fn work(cfg: &MotionBlurConfig) -> u64 {
    let px = (cfg.width * cfg.height) as u64;
    let sweep: u64 = cfg.spp_list.iter().map(|&s| 2 * s as u64 * px).sum();
    cfg.reference_spp as u64 * px + sweep + 3 * cfg.study_spp as u64 * px
}

/// The cached reference image's path in `out`.
pub fn reference_path(cfg: &MotionBlurConfig, out: &Path) -> PathBuf {
    out.join(format!(
        "reference_{}x{}_{}_seed{}.exr",
        cfg.width, cfg.height, cfg.reference_spp, cfg.seed
    ))
}

/// A seed for render `k`, so that no two renders (and not the reference) share streams.
pub fn render_seed(seed: u64, k: u64) -> u64 {
    seed ^ (k + 1).wrapping_mul(0x9e37_79b9_7f4a_7c15)
}

/// One estimator's measurements.
pub struct Measured {
    /// The estimator's name in reports.
    pub name: String,
    /// Its budget in samples per pixel.
    pub spp: usize,
    /// Samples of L it spent.
    pub samples: u64,
    /// Seconds it took.
    pub seconds: f64,
    /// RMSE of its image against the reference.
    pub rmse: f64,
    /// The Metropolis render, for a Metropolis estimator.
    pub metropolis: Option<MetropolisImage>,
}

impl Measured {
    /// Its entry in `summary.json`.
    pub fn entry(&self) -> EstimatorEntry {
        EstimatorEntry {
            name: self.name.clone(),
            spp: self.spp,
            samples: self.samples,
            seconds: self.seconds,
            rmse: self.rmse,
            metropolis: self.metropolis.as_ref().map(|m| MetropolisEntry {
                acceptance_rate: m
                    .stats
                    .iter()
                    .map(|s| (s.name.clone(), s.acceptance_rate()))
                    .collect(),
                b: m.b,
                b_std_error: m.b_std_error,
            }),
            study: false,
        }
    }

    /// Its line in the text report.
    pub fn line(&self) -> String {
        let mut s = format!(
            "{:<28} {:>5} spp {:>11} samples {:>9.3} s  RMSE {:.5}",
            self.name, self.spp, self.samples, self.seconds, self.rmse
        );
        if let Some(m) = &self.metropolis {
            for st in &m.stats {
                s.push_str(&format!("  accept {} {:.3}", st.name, st.acceptance_rate()));
            }
        }
        s.push('\n');
        s
    }

    /// The Metropolis image, if it is one.
    pub fn film(&self) -> Option<&Film> {
        self.metropolis.as_ref().map(|m| &m.film)
    }
}

/// How many times the book's crops of chapters 3 and 4 enlarge each pixel.
pub const CROP_SCALE: usize = 3;

/// The part of a `width × height` image of the scene that the book shows enlarged: the
/// blue ball's blur, the green ball's edge and the dim far floor behind them, where a
/// chain's grain shows first (two fifths of each side: 128 × 96 of the 320 × 240 image).
pub fn crop_region(width: usize, height: usize) -> Region {
    Region {
        x: width * 3 / 10,
        y: height * 7 / 30,
        width: (width * 2 / 5).max(1),
        height: (height * 2 / 5).max(1),
    }
}

/// The budget at which the error images are full at `--error-scale` times the reference's
/// mean luminance.
pub const ERROR_SCALE_SPP: usize = 256;

/// The scale of the error images of renders of `spp` samples per pixel against
/// `reference`: full at `error_scale · sqrt(256 / spp)` times its mean luminance, so that
/// two estimators equally efficient look equally bright at any budget.
pub fn error_scale(cfg: &MotionBlurConfig, reference: &Film, spp: usize) -> ErrorImageScale {
    let fraction = cfg.error_scale * (ERROR_SCALE_SPP as f64 / spp.max(1) as f64).sqrt();
    ErrorImageScale {
        spp,
        scale: ErrorScale::of(reference, None, fraction),
    }
}

/// The scale of the error images of one budget, in `summary.json`.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct ErrorImageScale {
    /// The renders' budget in samples per pixel.
    pub spp: usize,
    /// Full red or blue at an error of luminance `full`.
    #[serde(flatten)]
    pub scale: ErrorScale,
}

/// Writes `film` as `<stem>.png` (exposure 0), `<stem>.exr`, and [`crop_region`] enlarged
/// [`CROP_SCALE`] times as `<stem>_crop.png`; then its error against `reference` on
/// `scale` as `<stem>_error.png`, and that crop of it as `<stem>_error_crop.png`.
pub fn write_images(
    out: &Path,
    stem: &str,
    film: &Film,
    reference: &Film,
    scale: &ErrorScale,
) -> Result<(), Error> {
    film.write_png(&out.join(format!("{stem}.png")), 0.0)?;
    film.write_exr(&out.join(format!("{stem}.exr")))?;
    let region = crop_region(film.width(), film.height());
    film.write_png_enlarged(
        &out.join(format!("{stem}_crop.png")),
        0.0,
        region,
        CROP_SCALE,
    )?;
    let error = error_image(film, reference, None, scale)?;
    error.write_png(&out.join(format!("{stem}_error.png")), 0.0)?;
    error.write_png_enlarged(
        &out.join(format!("{stem}_error_crop.png")),
        0.0,
        region,
        CROP_SCALE,
    )?;
    Ok(())
}

/// Writes the reference as `reference.png` and its crop as `reference_crop.png` (its EXR
/// is the cache, written where it is rendered).
pub fn write_reference_images(out: &Path, reference: &Film) -> Result<(), Error> {
    reference.write_png(&out.join("reference.png"), 0.0)?;
    let region = crop_region(reference.width(), reference.height());
    let crop = out.join("reference_crop.png");
    reference.write_png_enlarged(&crop, 0.0, region, CROP_SCALE)?;
    Ok(())
}

/// The reference image: read from the cache in `out` if there, else rendered and cached.
/// A cache file that cannot be read (corrupt, wrong size) is an error naming it.
pub fn reference(
    cfg: &MotionBlurConfig,
    scene: &MotionScene,
    out: &Path,
    progress: Progress,
) -> Result<(Film, bool), Error> {
    let path = reference_path(cfg, out);
    let units = (cfg.reference_spp * cfg.width * cfg.height) as u64;
    if path.exists() {
        let film = Film::read_exr(&path, cfg.width, cfg.height).map_err(|e| {
            format!("{e} (the cached reference image; delete it to render it again)")
        })?;
        progress(units);
        return Ok((film, true));
    }
    let film = render_stratified(scene, cfg.reference_spp, render_seed(cfg.seed, 0))?;
    film.write_exr(&path)?;
    // A cache for later runs, kept even if this one fails
    output::keep(&path);
    progress(units);
    Ok((film, false))
}

/// What every render of the chapter shares.
pub struct Setup<'a> {
    /// The chapter's settings (size, chains, P(new sample), recording, filter).
    pub cfg: &'a MotionBlurConfig,
    /// The scene.
    pub scene: &'a MotionScene,
    /// The reference image.
    pub reference: &'a Film,
    /// Where progress goes.
    pub progress: Progress<'a>,
}

/// Renders one Metropolis image with the budget of `spp` samples per pixel and
/// perturbations of ±`du` pixels, ±`dt` in time.
fn metropolis(
    setup: &Setup,
    spp: usize,
    (du, dt): (f64, f64),
    name: String,
    seed: u64,
) -> Result<Measured, Error> {
    let p = UniformPerturbation::new(du, dt)?;
    metropolis_with(setup, spp, p, None, name, seed)
}

/// Renders one stratified image with the budget of `spp` samples per pixel.
pub fn stratified_render(setup: &Setup, spp: usize, seed: u64) -> Result<(Measured, Film), Error> {
    let (cfg, scene) = (setup.cfg, setup.scene);
    let t0 = Instant::now();
    let film = render_stratified(scene, spp, seed)?;
    let seconds = t0.elapsed().as_secs_f64();
    (setup.progress)((spp * cfg.width * cfg.height) as u64);
    let s = Measured {
        name: "stratified".into(),
        spp,
        samples: (spp * cfg.width * cfg.height) as u64,
        seconds,
        rmse: film::rmse(&film, setup.reference, None)?,
        metropolis: None,
    };
    Ok((s, film))
}

/// Renders one Metropolis image with the budget of `spp` samples per pixel, the given
/// perturbation and optional chain diagnostics.
pub fn metropolis_with<P: ImagePerturbation>(
    setup: &Setup,
    spp: usize,
    perturbation: P,
    diagnostics: Option<DiagnosticsConfig>,
    name: String,
    seed: u64,
) -> Result<Measured, Error> {
    let Setup {
        cfg,
        scene,
        reference,
        progress,
    } = *setup;
    let total = (spp * cfg.width * cfg.height) as u64;
    let (bootstrap, mutations) = split_budget(total, cfg.chains);
    let mc = MetropolisConfig {
        bootstrap,
        chains: cfg.chains,
        mutations,
        p_new: cfg.p_new,
        perturbation,
        recording: cfg.recording,
        filter: cfg.filter,
        seed,
    };
    let start = Instant::now();
    let m = render_metropolis_with(scene, &mc, diagnostics.as_ref(), progress)?;
    let seconds = start.elapsed().as_secs_f64();
    progress(bootstrap as u64);
    Ok(Measured {
        name,
        spp,
        samples: m.samples,
        seconds,
        rmse: film::rmse(&m.film, reference, None)?,
        metropolis: Some(m),
    })
}

/// Runs the chapter and writes the images, the figures and `summary.json` into `out`.
pub fn run(
    cfg: &MotionBlurConfig,
    out: &Path,
    progress: Progress,
) -> Result<MotionBlurOutcome, Error> {
    let start = Instant::now();
    check_budgets(cfg)?;
    let scene = MotionScene::default_scene(cfg.width, cfg.height)?;
    let mut report = String::new();
    // The reference image
    let (reference, cached) = reference(cfg, &scene, out, progress)?;
    report.push_str(&format!(
        "reference: {} spp stratified, {} ({})\n",
        cfg.reference_spp,
        reference_path(cfg, out).display(),
        if cached { "cached" } else { "rendered" }
    ));
    write_reference_images(out, &reference)?;
    // The budget sweep: stratified and Metropolis at the same number of samples
    let setup = Setup {
        cfg,
        scene: &scene,
        reference: &reference,
        progress,
    };
    let mut stratified = Vec::new();
    let mut metro = Vec::new();
    let mut seed_index = 1;
    let largest = cfg.spp_list.iter().copied().max().unwrap_or(1);
    let error_images = [
        error_scale(cfg, &reference, largest),
        error_scale(cfg, &reference, cfg.study_spp),
    ];
    for &spp in &cfg.spp_list {
        let (s, film) = stratified_render(&setup, spp, render_seed(cfg.seed, seed_index))?;
        let m = metropolis(
            &setup,
            spp,
            (cfg.du, cfg.dt),
            "metropolis".into(),
            render_seed(cfg.seed, seed_index + 1),
        )?;
        seed_index += 2;
        // Images at the largest budget
        if spp == largest {
            let scale = &error_images[0].scale;
            write_images(
                out,
                &format!("stratified_{spp}spp"),
                &film,
                &reference,
                scale,
            )?;
            if let Some(f) = m.film() {
                write_images(out, &format!("metropolis_{spp}spp"), f, &reference, scale)?;
            }
        }
        report.push_str(&s.line());
        report.push_str(&m.line());
        stratified.push(s);
        metro.push(m);
    }
    // The perturbation-size study at one budget
    let mut study = Vec::new();
    for (du, dt) in study_sizes(cfg) {
        let m = metropolis(
            &setup,
            cfg.study_spp,
            (du, dt),
            format!("metropolis ±{}px ±{}", file_label(du), file_label(dt)),
            render_seed(cfg.seed, seed_index),
        )?;
        seed_index += 1;
        if let Some(f) = m.film() {
            let stem = format!("metropolis_{}spp_{}px", cfg.study_spp, file_label(du));
            write_images(out, &stem, f, &reference, &error_images[1].scale)?;
        }
        report.push_str(&m.line());
        study.push(m);
    }
    write_figures(out, &stratified, &metro)?;
    let estimators = stratified
        .iter()
        .zip(&metro)
        .flat_map(|(s, m)| [s.entry(), m.entry()])
        .chain(study.iter().map(|m| EstimatorEntry {
            study: true,
            ..m.entry()
        }))
        .collect();
    let summary = output::to_json(&Summary {
        chapter: "ch03_motion_blur",
        settings: Settings::new(cfg, start.elapsed().as_secs_f64(), cached),
        error_images: error_images.to_vec(),
        estimators,
    })?;
    output::write_json(&out.join("summary.json"), &summary)?;
    Ok(MotionBlurOutcome { report, summary })
}

/// `summary.json` of chapter 3.
#[derive(Serialize)]
struct Summary {
    /// "ch03_motion_blur".
    chapter: &'static str,
    /// The settings.
    #[serde(flatten)]
    settings: Settings,
    /// The error images' scales: the sweep's largest budget, then the study's.
    error_images: Vec<ErrorImageScale>,
    /// Each estimator at each budget, then the study's.
    estimators: Vec<EstimatorEntry>,
}

/// The settings part of `summary.json`, shared with the chapters that build on this one.
#[derive(Serialize)]
pub struct Settings {
    /// The seed of every stream.
    pub seed: u64,
    /// Seconds the whole run took.
    pub seconds: f64,
    /// Image width in pixels.
    pub width: usize,
    /// Image height in pixels.
    pub height: usize,
    /// Samples per pixel of the reference.
    pub reference_spp: usize,
    /// Whether the reference was read from the cache.
    pub reference_cached: bool,
    /// Metropolis chains per render.
    pub chains: usize,
    /// Probability of the new-sample mutation.
    pub p_new: f64,
    /// Largest perturbation of u and v, in pixels.
    pub du: f64,
    /// Largest perturbation of t.
    pub dt: f64,
    /// "plain" or "expected values".
    pub recording: &'static str,
    /// "box" or "tent".
    pub filter: &'static str,
    /// The study's budget in samples per pixel.
    pub study_spp: usize,
    /// The error images' scale at 256 samples per pixel, a fraction of the mean luminance.
    pub error_scale: f64,
}

impl Settings {
    /// The settings of `cfg`, for a run of `seconds`.
    pub fn new(cfg: &MotionBlurConfig, seconds: f64, reference_cached: bool) -> Settings {
        Settings {
            seed: cfg.seed,
            seconds,
            width: cfg.width,
            height: cfg.height,
            reference_spp: cfg.reference_spp,
            reference_cached,
            chains: cfg.chains,
            p_new: cfg.p_new,
            du: cfg.du,
            dt: cfg.dt,
            recording: match cfg.recording {
                Recording::Plain => "plain",
                Recording::ExpectedValues => "expected values",
            },
            filter: match cfg.filter {
                image_chain::Filter::Box => "box",
                image_chain::Filter::Tent => "tent",
            },
            study_spp: cfg.study_spp,
            error_scale: cfg.error_scale,
        }
    }
}

/// An estimator's entry in `summary.json`.
#[derive(Serialize)]
pub struct EstimatorEntry {
    /// The estimator.
    pub name: String,
    /// Its budget in samples per pixel.
    pub spp: usize,
    /// Samples of L it spent.
    pub samples: u64,
    /// Seconds it took.
    pub seconds: f64,
    /// RMSE of its image against the reference.
    pub rmse: f64,
    /// A Metropolis estimator's chains.
    #[serde(flatten)]
    pub metropolis: Option<MetropolisEntry>,
    /// An estimator of the perturbation-size study (the key only where true).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub study: bool,
}

/// The part of an [`EstimatorEntry`] of a Metropolis estimator.
#[derive(Serialize)]
pub struct MetropolisEntry {
    /// Each mutation's acceptance rate.
    pub acceptance_rate: BTreeMap<String, f64>,
    /// The bootstrap's estimate of the image's brightness b.
    pub b: f64,
    /// Its standard error.
    pub b_std_error: f64,
}

/// Figures 3.x: RMSE against samples and against seconds, stratified against Metropolis.
fn write_figures(out: &Path, stratified: &[Measured], metro: &[Measured]) -> Result<(), Error> {
    let curve = |ms: &[Measured], x: &dyn Fn(&Measured) -> f64| -> Series {
        let name = ms.first().map(|m| m.name.clone()).unwrap_or_default();
        Series::new(name, ms.iter().map(|m| (x(m), m.rmse)).collect())
    };
    let by_samples = with_power_law(
        vec![
            curve(stratified, &|m| m.samples as f64),
            curve(metro, &|m| m.samples as f64),
        ],
        "1 / sqrt(samples)",
        -0.5,
    );
    let by_seconds = with_power_law(
        vec![
            curve(stratified, &|m| m.seconds),
            curve(metro, &|m| m.seconds),
        ],
        "1 / sqrt(seconds)",
        -0.5,
    );
    for (file, title, x_label, series) in [
        (
            "rmse_vs_samples",
            "Image error against samples",
            "samples of L(u, v, t)",
            &by_samples,
        ),
        (
            "rmse_vs_seconds",
            "Image error against time",
            "seconds",
            &by_seconds,
        ),
    ] {
        let chart = LineChart {
            title,
            x_label,
            y_label: "RMSE against the reference",
            series,
            log_x: true,
            log_y: true,
            ..Default::default()
        };
        chart.write_svg_and_png(out, file)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_budget_split_spends_the_budget() {
        // Large budgets: a tenth to the bootstrap, the rest to the chains (less the remainder)
        let (b, m) = split_budget(1_000_000, 64);
        assert_eq!(b, 100_000);
        assert_eq!(m, 900_000 / 64);
        assert!(b as u64 + 64 * m <= 1_000_000 && 1_000_000 - (b as u64 + 64 * m) < 64);
        // Small budgets: at least 1024 bootstrap samples, never more than half
        assert_eq!(split_budget(5000, 4), (1024, (5000 - 1024) / 4));
        assert_eq!(split_budget(768, 4), (384, 96));
        // Tiny ones still give a usable split
        assert_eq!(split_budget(3, 8), (2, 1));
    }
}
