//! Chapter 1: the two-state example. Prints the acceptance tables of the deck's mutations,
//! checks detailed balance, runs chains and writes `summary.json` and the figures.
//!
//!     cargo run --release --bin ch01_two_state -- --help

use clap::Parser;
use metropolis::app::cli::{CommonArgs, parse_count};
use metropolis::app::experiments::ch01;

/// Chapter 1: Metropolis sampling on two states, f(a) = 9, f(b) = 1.
#[derive(Parser)]
#[command(version, long_about = None, allow_negative_numbers = true)]
struct Args {
    #[command(flatten)]
    common: CommonArgs,

    /// Steps per chain (e.g. 1000000 or 1e6).
    #[arg(long, default_value = "1000000", value_parser = parse_count)]
    steps: u64,

    /// Independent chains per mutation and recording mode (the error curves average them).
    #[arg(long, default_value_t = 16, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    chains: u64,
}

fn main() {
    let args = Args::parse();
    let cfg = ch01::Config {
        seed: args.common.seed,
        steps: args.steps,
        chains: args.chains as usize,
    };
    args.common
        .run_chapter("ch01_two_state", ch01::work(&cfg), |out, progress| {
            Ok(ch01::run(&cfg, out, progress)?.report)
        });
}
