//! Chapter 4: exponentially distributed perturbation sizes on chapter 3's motion-blur scene.
//! Picks the sizes by a study, then compares stratified sampling, chapter 3's fixed
//! perturbations and the exponential one by their error against time. Writes the images, the
//! figures and `summary.json`.
//!
//!     cargo run --release --bin ch04_exponential -- --help

use metropolis::app::cli::Cli;
use metropolis::app::experiments::ch04;

fn main() {
    let (common, cfg) = Cli::<ch04::Flags>::parse_about(
        "Chapter 4: exponentially distributed perturbation sizes, and what they buy",
    );
    common.run_chapter("ch04_exponential", ch04::work(&cfg), |out, progress| {
        Ok(ch04::run(&cfg, out, progress)?.report)
    });
}
