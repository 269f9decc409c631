//! Chapter 4: exponentially distributed perturbation sizes on chapter 3's motion-blur scene.
//! Picks the sizes by a study, then compares stratified sampling, chapter 3's fixed
//! perturbations and the exponential one by their error against time. Writes the images, the
//! figures and `summary.json`.
//!
//!     cargo run --release --bin ch04_exponential -- --help

use clap::Parser;
use metropolis::app::cli::{CommonArgs, parse_probability, parse_size, parse_spp};
use metropolis::app::experiments::ch04;

/// Chapter 4: exponentially distributed perturbation sizes, and what they buy.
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

    /// Budgets in samples per pixel, comma-separated.
    #[arg(long, default_value = "1,2,4,8,16,32,64", value_delimiter = ',', value_parser = parse_spp)]
    spp: Vec<usize>,

    /// Samples per pixel of the stratified reference image (cached in the output folder).
    #[arg(long, default_value = "4096", value_parser = parse_spp)]
    reference_spp: usize,

    /// Budget (samples per pixel) of the study that picks the perturbation sizes.
    #[arg(long, default_value = "16", value_parser = parse_spp)]
    study_spp: usize,

    /// Metropolis chains per image.
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    chains: u64,

    /// Probability of the new-sample mutation (the perturbation otherwise).
    #[arg(long, default_value = "0.1", value_parser = parse_probability)]
    p_new: f64,
}

fn main() {
    let args = Args::parse();
    let mut spp_list = args.spp.clone();
    spp_list.sort_unstable();
    spp_list.dedup();
    let defaults = ch04::Config::new(args.common.seed, args.width, args.height);
    let cfg = ch04::Config {
        base: metropolis::app::experiments::ch03::Config {
            spp_list,
            reference_spp: args.reference_spp,
            study_spp: args.study_spp,
            chains: args.chains as usize,
            p_new: args.p_new,
            ..defaults.base.clone()
        },
        ..defaults
    };
    args.common
        .run_chapter("ch04_exponential", ch04::work(&cfg), |out, progress| {
            Ok(ch04::run(&cfg, out, progress)?.report)
        });
}
