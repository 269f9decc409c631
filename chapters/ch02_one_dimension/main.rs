//! Chapter 2: sampling f(x) = (x - 0.5)^2 on [0, 1] with mutate1, mutate2 and their mix.
//! Writes the pdf histograms (CSV and figures), the error curves and `summary.json`.
//!
//!     cargo run --release --bin ch02_one_dimension -- --help

use metropolis::app::cli::Cli;
use metropolis::app::experiments::ch02;

fn main() {
    let (common, cfg) = Cli::<ch02::OneDimConfig>::parse_about(
        "Chapter 2: Metropolis sampling of f(x) = (x - 0.5)^2 in one dimension",
    );
    common.run_chapter("ch02_one_dimension", ch02::work(&cfg), |out, progress| {
        Ok(ch02::run(&cfg, out, progress)?.report)
    });
}
