//! Chapter 1: the two-state example. Prints the acceptance tables of the deck's mutations,
//! checks detailed balance, runs chains and writes `summary.json` and the figures.
//!
//!     cargo run --release --bin ch01_two_state -- --help

use metropolis::app::cli::Cli;
use metropolis::app::experiments::ch01;

fn main() {
    let (common, cfg) = Cli::<ch01::TwoStateConfig>::parse_about(
        "Chapter 1: Metropolis sampling on two states, f(a) = 9, f(b) = 1",
    );
    common.run_chapter("ch01_two_state", ch01::work(&cfg), |out, progress| {
        Ok(ch01::run(&cfg, out, progress)?.report)
    });
}
