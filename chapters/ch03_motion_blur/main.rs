//! Chapter 3: motion blur, Metropolis sampling over L(u, v, t) against stratified
//! distribution ray tracing at the same number of samples. Writes the images, the RMSE
//! figures and `summary.json`.
//!
//!     cargo run --release --bin ch03_motion_blur -- --help

use clap::{Parser, ValueEnum};
use metropolis::app::cli::{CommonArgs, parse_positive, parse_probability, parse_size, parse_spp};
use metropolis::app::experiments::ch03;
use metropolis::mcmc::recording::Recording;
use metropolis::motion_blur::image_chain::Filter;

/// The pixel reconstruction filter of the Metropolis images.
#[derive(Clone, Copy, ValueEnum)]
enum FilterArg {
    /// One pixel, weight one.
    Box,
    /// A tent of radius one pixel (spreads each sample over 2 x 2 pixels).
    Tent,
}

/// Chapter 3: Metropolis sampling of a motion-blurred image against stratified sampling.
#[derive(Parser)]
#[command(version, long_about = None, allow_negative_numbers = true)]
struct Args {
    #[command(flatten)]
    common: CommonArgs,

    /// Image width in pixels.
    #[arg(long, default_value = "320", value_parser = parse_size)]
    width: usize,

    /// Image height in pixels.
    #[arg(long, default_value = "240", value_parser = parse_size)]
    height: usize,

    /// Budgets in samples per pixel, comma-separated (e.g. 1,2,4,...,256 for the full study).
    #[arg(long, default_value = "1,2,4,8,16,32,64,128,256", value_delimiter = ',', value_parser = parse_spp)]
    spp: Vec<usize>,

    /// Samples per pixel of the stratified reference image (cached in the output folder).
    #[arg(long, default_value = "4096", value_parser = parse_spp)]
    reference_spp: usize,

    /// Budget (samples per pixel) of the perturbation-size study.
    #[arg(long, default_value = "16", value_parser = parse_spp)]
    study_spp: usize,

    /// Metropolis chains per image.
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    chains: u64,

    /// Probability of the new-sample mutation (the perturbation otherwise).
    #[arg(long, default_value = "0.1", value_parser = parse_probability)]
    p_new: f64,

    /// Largest perturbation of u and v, in pixels.
    #[arg(long, default_value = "8", value_parser = parse_positive)]
    du: f64,

    /// Largest perturbation of the time t (the shutter is [0, 1]).
    #[arg(long, default_value = "0.01", value_parser = parse_positive)]
    dt: f64,

    /// Record the chain's state once per step instead of expected values.
    #[arg(long)]
    plain: bool,

    /// Reconstruction filter of the Metropolis images.
    #[arg(long, value_enum, default_value = "box")]
    filter: FilterArg,
}

fn main() {
    let args = Args::parse();
    let mut spp_list = args.spp.clone();
    spp_list.sort_unstable();
    spp_list.dedup();
    let cfg = ch03::Config {
        spp_list,
        reference_spp: args.reference_spp,
        chains: args.chains as usize,
        p_new: args.p_new,
        du: args.du,
        dt: args.dt,
        recording: if args.plain {
            Recording::Plain
        } else {
            Recording::ExpectedValues
        },
        filter: match args.filter {
            FilterArg::Box => Filter::Box,
            FilterArg::Tent => Filter::Tent,
        },
        study_spp: args.study_spp,
        ..ch03::Config::new(args.common.seed, args.width, args.height)
    };
    args.common
        .run_chapter("ch03_motion_blur", ch03::work(&cfg), |out, progress| {
            Ok(ch03::run(&cfg, out, progress)?.report)
        });
}
