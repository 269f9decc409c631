//! Chapter 2: sampling f(x) = (x - 0.5)^2 on [0, 1] with mutate1, mutate2 and their mix.
//! Writes the pdf histograms (CSV and figures), the error curves and `summary.json`.
//!
//!     cargo run --release --bin ch02_one_dimension -- --help

use clap::Parser;
use metropolis::app::cli::{CommonArgs, parse_count, parse_positive, parse_probability};
use metropolis::app::experiments::ch02;

/// Chapter 2: Metropolis sampling of f(x) = (x - 0.5)^2 in one dimension.
#[derive(Parser)]
#[command(version, long_about = None, allow_negative_numbers = true)]
struct Args {
    #[command(flatten)]
    common: CommonArgs,

    /// Mutations of each pdf histogram (the deck's 10,000).
    #[arg(long, default_value = "10000", value_parser = parse_count)]
    mutations: u64,

    /// Mutations of the long mutate2-only run (the ergodicity lesson).
    #[arg(long, default_value = "300000", value_parser = parse_count)]
    long: u64,

    /// Histogram bins over [0, 1].
    #[arg(long, default_value_t = 50, value_parser = clap::value_parser!(u64).range(2..=100_000))]
    bins: u64,

    /// Probability of choosing mutate1 in the mix.
    #[arg(long, default_value = "0.1", value_parser = parse_probability)]
    p1: f64,

    /// Width of mutate2's step: x' = x + width (xi - 0.5).
    #[arg(long, default_value = "0.1", value_parser = parse_positive)]
    width: f64,

    /// Largest number of mutations of the error curves (from 100 up to this).
    #[arg(long, default_value = "1e7", value_parser = parse_count)]
    max_steps: u64,

    /// Independent chains averaged per error curve.
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u64).range(1..=1000))]
    repeats: u64,
}

fn main() {
    let args = Args::parse();
    let cfg = ch02::Config {
        seed: args.common.seed,
        mutations: args.mutations,
        long: args.long,
        bins: args.bins as usize,
        p1: args.p1,
        width: args.width,
        max_steps: args.max_steps,
        repeats: args.repeats as usize,
    };
    args.common
        .run_chapter("ch02_one_dimension", ch02::work(&cfg), |out, progress| {
            Ok(ch02::run(&cfg, out, progress)?.report)
        });
}
