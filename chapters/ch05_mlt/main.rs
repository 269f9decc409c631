//! Chapter 5: Metropolis light transport on path space. Renders the embedded Cornell box (or
//! `--scene`) with MLT (or the path tracing and BDPT references) and writes `image.png`,
//! `image.exr` and `summary.json`.
//! Ctrl-C (or SIGTERM) stops the render and still writes the image of the samples taken,
//! then exits with status 130 (143).
//!
//!     cargo run --release --bin ch05_mlt -- --help

use clap::{Parser, ValueEnum};
use metropolis::app::cli::{
    CommonArgs, parse_count, parse_positive, parse_probability, parse_size, parse_spp,
};
use metropolis::app::experiments::ch05::{self, Integrator};
use metropolis::app::experiments::ch05_compare::{self, CompareConfig};
use metropolis::app::signals::Interrupt;
use metropolis::mlt::driver::MutationMix;
use metropolis::mlt::primary_sample::SmallStep;

/// A number of chains: 1 to 1,000,000.
fn parse_chains(s: &str) -> Result<usize, String> {
    match parse_count(s)? {
        n if n <= 1_000_000 => Ok(n as usize),
        n => Err(format!("{n} chains is more than 1000000")),
    }
}

/// Bootstrap samples: at least two, so that b has a standard error.
fn parse_bootstrap(s: &str) -> Result<u64, String> {
    match parse_count(s)? {
        n if n >= 2 => Ok(n),
        n => Err(format!(
            "{n} bootstrap sample cannot estimate b and its standard error (need at least 2)"
        )),
    }
}

/// Repeats per budget: 1 to 100.
fn parse_repeats(s: &str) -> Result<usize, String> {
    match parse_count(s)? {
        n if n <= 100 => Ok(n as usize),
        n => Err(format!("{n} repeats is more than 100")),
    }
}

/// A mutation's selection weight: finite and at least zero.
fn parse_weight(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(w) if w.is_finite() && w >= 0.0 => Ok(w),
        _ => Err(format!("'{s}' is not a weight (a finite number >= 0)")),
    }
}

/// Mutations per pixel of an optional run: a positive number, or 0 for none.
fn parse_mpp_or_zero(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(0.0) => Ok(0.0),
        _ => parse_positive(s),
    }
}

/// An angle in radians from 0.0001 to pi.
fn parse_angle(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(a) if (1e-4..=std::f64::consts::PI).contains(&a) => Ok(a),
        _ => Err(format!(
            "'{s}' is not an angle from 0.0001 to 3.14159 radians"
        )),
    }
}

/// A fraction: a number in (0, 1].
fn parse_fraction(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(f) if f > 0.0 && f <= 1.0 => Ok(f),
        _ => Err(format!("'{s}' is not a fraction (above 0, at most 1)")),
    }
}

/// A small-step offset: a number in (0, 0.5].
fn parse_step(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(d) if d > 0.0 && d <= 0.5 => Ok(d),
        _ => Err(format!(
            "'{s}' is not a small-step offset (a number above 0 and at most 0.5)"
        )),
    }
}

/// The light transport algorithm.
#[derive(Clone, Copy, ValueEnum)]
enum IntegratorArg {
    /// Unidirectional path tracing with next-event estimation and MIS.
    Path,
    /// Bidirectional path tracing with MIS over all strategies.
    Bdpt,
    /// Metropolis light transport (Veach and Guibas), the default.
    Mlt,
    /// Primary-sample-space MLT on BDPT (Kelemen et al.).
    Pssmlt,
    /// Multiplexed primary-sample-space MLT, chains per path depth (Hachisuka et al.).
    Mmlt,
}

/// Chapter 5: render an OBJ scene by Metropolis light transport, or by path tracing or BDPT.
#[derive(Parser)]
#[command(version, long_about = None, allow_negative_numbers = true)]
struct Args {
    #[command(flatten)]
    common: CommonArgs,

    /// The integrator.
    #[arg(long, value_enum, default_value = "mlt")]
    integrator: IntegratorArg,

    /// A scene description (scene.json) or a folder holding one [default: the embedded
    /// Cornell box].
    #[arg(long, value_name = "PATH")]
    scene: Option<std::path::PathBuf>,

    /// Samples per pixel (path and bdpt).
    #[arg(long, default_value = "64", value_parser = parse_spp)]
    spp: usize,

    /// MLT: mutations per pixel, over all chains.
    #[arg(long, default_value = "256", value_parser = parse_positive)]
    mutations_per_pixel: f64,

    /// MLT, PSSMLT and MMLT: the number of Markov chains [default: the integrator's, as
    /// measured best at equal time].
    #[arg(long, value_parser = parse_chains)]
    chains: Option<usize>,

    /// MLT, PSSMLT and MMLT: BDPT samples that estimate b and seed the chains (at least 2)
    /// [default: an eighth of the mutations, 10,000 to 100,000].
    #[arg(long, value_parser = parse_bootstrap)]
    bootstrap: Option<u64>,

    /// MLT: render direct lighting (paths of one or two edges) separately by BDPT with this
    /// many samples per pixel, and the rest by MLT (as Veach does); 0: MLT renders every
    /// path [default: half the mutations per pixel, at least 1].
    #[arg(long, value_parser = clap::value_parser!(u32).range(0..=1_000_000))]
    direct_spp: Option<u32>,

    /// MLT: selection weight of the bidirectional mutation.
    #[arg(long, default_value = "0.4", value_parser = parse_weight)]
    bidirectional: f64,

    /// MLT: selection weight of the lens perturbation.
    #[arg(long, default_value = "0.3", value_parser = parse_weight)]
    lens: f64,

    /// MLT: selection weight of the caustic perturbation.
    #[arg(long, default_value = "0.1", value_parser = parse_weight)]
    caustic: f64,

    /// MLT: the caustic perturbation's largest angle (radians, 0.0001 to 3.14159).
    #[arg(long, default_value = "0.1", value_parser = parse_angle)]
    caustic_max_angle: f64,

    /// MLT: the lens perturbation's largest step, as a fraction of the image diagonal
    /// (above 0, at most 1).
    #[arg(long, default_value = "0.05", value_parser = parse_fraction)]
    lens_max_step: f64,

    /// MLT: selection weight of the multi-chain perturbation (paths seen through mirrors and
    /// glass, E S* D S+ ...).
    #[arg(long, default_value = "0", value_parser = parse_weight)]
    multi_chain: f64,

    /// MLT: selection weight of the large step (a fresh path from BDPT, an independence
    /// proposal).
    #[arg(long, default_value = "0", value_parser = parse_weight)]
    large_step: f64,

    /// MLT: selection weight of the lens subpath mutation.
    #[arg(long, default_value = "0.2", value_parser = parse_weight)]
    lens_subpath: f64,

    /// MLT: tour the pixels with the lens subpath mutation's image points (Veach's
    /// stratification) instead of drawing them uniformly. It makes the proposals depend on
    /// the chain's history and measurably biases the image: for demonstration only.
    #[arg(long)]
    stratified: bool,

    /// MLT: plain recording (the current path only) instead of expected values.
    #[arg(long)]
    plain_recording: bool,

    /// PSSMLT and MMLT: the probability of a large step (all numbers drawn afresh).
    #[arg(long, default_value = "0.3", value_parser = parse_probability)]
    p_large: f64,

    /// PSSMLT and MMLT: the smallest offset of a small step.
    #[arg(long, default_value = "0.0009765625", value_parser = parse_step)]
    small_step_min: f64,

    /// PSSMLT and MMLT: the largest offset of a small step (at most 0.5).
    #[arg(long, default_value = "0.015625", value_parser = parse_step)]
    small_step_max: f64,

    /// Compare path tracing, BDPT and MLT instead of one render: each at doubling budgets,
    /// RMSE against a cached BDPT reference, the error-versus-time plot and equal-time images.
    #[arg(long)]
    compare: bool,

    /// --compare: samples per pixel of the BDPT reference (cached in the output folder).
    #[arg(long, default_value = "1024", value_parser = parse_spp)]
    reference_spp: usize,

    /// --compare: stop a method's series after a run longer than half of this (seconds).
    #[arg(long, default_value = "16", value_parser = parse_positive)]
    max_seconds: f64,

    /// --compare: the budget of the equal-time images (seconds).
    #[arg(long, default_value = "4", value_parser = parse_positive)]
    equal_time: f64,

    /// Measure against an independent reference in DIR (`reference.exr` and its
    /// `pass-<i>.exr`, as tools/mitsuba_reference.py writes them): --compare uses it instead
    /// of the BDPT reference; a single render reports its RMSE against it (an MLT render
    /// also where the error comes from, per chain and path class, and writes error.png).
    #[arg(long, value_name = "DIR")]
    mitsuba_reference: Option<std::path::PathBuf>,

    /// --compare: renders per method and budget (distinct seeds); RMSE is the root of
    /// their mean squared error.
    #[arg(long, default_value = "1", value_parser = parse_repeats)]
    repeats: usize,

    /// --compare: mutations per pixel of the PSSMLT and MMLT ablation runs (0: none).
    #[arg(long, default_value = "16", value_parser = parse_mpp_or_zero)]
    pss_ablation_mpp: f64,

    /// --compare: mutations per pixel of the ablation runs (each mutation left out in turn;
    /// 0: none).
    #[arg(long, default_value = "256", value_parser = parse_mpp_or_zero)]
    ablation_mpp: f64,

    /// Largest number of bounces [default: unbounded, ended by Russian roulette].
    #[arg(long, value_parser = clap::value_parser!(u32).range(0..=100_000))]
    max_depth: Option<u32>,

    /// Image width in pixels [default: the scene's].
    #[arg(long, value_parser = parse_size)]
    width: Option<usize>,

    /// Image height in pixels [default: the scene's].
    #[arg(long, value_parser = parse_size)]
    height: Option<usize>,
}

fn main() {
    let args = Args::parse();
    let cfg = ch05::Config {
        scene: args.scene.clone(),
        width: args.width.map(|w| w as u32),
        height: args.height.map(|h| h as u32),
        spp: args.spp,
        max_depth: args.max_depth,
        integrator: match args.integrator {
            IntegratorArg::Path => Integrator::Path,
            IntegratorArg::Bdpt => Integrator::Bdpt,
            IntegratorArg::Mlt => Integrator::Mlt,
            IntegratorArg::Pssmlt => Integrator::Pssmlt,
            IntegratorArg::Mmlt => Integrator::Mmlt,
        },
        mutations_per_pixel: args.mutations_per_pixel,
        chains: args.chains,
        bootstrap: args.bootstrap.map(|b| b as usize),
        direct_spp: args.direct_spp.map(|n| n as usize),
        reference: args.mitsuba_reference.clone(),
        mix: MutationMix {
            bidirectional: args.bidirectional,
            lens: args.lens,
            caustic: args.caustic,
            lens_subpath: args.lens_subpath,
            multi_chain: args.multi_chain,
            large_step: args.large_step,
            stratified: args.stratified,
            caustic_theta2: args.caustic_max_angle,
            lens_r2: args.lens_max_step,
        },
        expected_values: !args.plain_recording,
        p_large: args.p_large,
        small_step: match SmallStep::new(args.small_step_min, args.small_step_max) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("error: --small-step-min/--small-step-max: {e}");
                std::process::exit(2);
            }
        },
        ..ch05::Config::new(args.common.seed)
    };
    // Everything that can be refused is refused before the output folder is touched
    let scene = match ch05::load_scene(&cfg).and_then(|s| ch05::check(&cfg, &s).map(|_| s)) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    };
    for w in &scene.warnings {
        eprintln!("{w}");
    }
    // Ctrl-C and SIGTERM stop the render, which then writes what it has
    let interrupt = Interrupt::install().unwrap_or_else(|e| {
        eprintln!("warning: cannot catch Ctrl-C ({e}); it will stop without writing");
        Interrupt::default()
    });
    let cancel = interrupt.flag();
    if args.compare {
        let compare = CompareConfig {
            seed: args.common.seed,
            reference_spp: args.reference_spp,
            max_seconds: args.max_seconds,
            equal_time: args.equal_time,
            mix: cfg.mix,
            chains: args.chains,
            bootstrap: cfg.bootstrap,
            ablation_mpp: args.ablation_mpp,
            mitsuba_reference: args.mitsuba_reference.clone(),
            repeats: args.repeats,
            p_large: cfg.p_large,
            small_step: cfg.small_step,
            pss_ablation_mpp: args.pss_ablation_mpp,
        };
        args.common
            .run_interruptible("ch05_mlt", 0, &interrupt, |out, _| {
                Ok(ch05_compare::compare(&scene, &compare, out, cancel)?.1)
            });
        return;
    }
    let work = ch05::work(&scene, &cfg);
    args.common
        .run_interruptible("ch05_mlt", work, &interrupt, |out, progress| {
            Ok(ch05::run(&cfg, &scene, out, progress, cancel)?.report)
        });
}
