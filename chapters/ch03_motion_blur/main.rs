//! Chapter 3: motion blur, Metropolis sampling over L(u, v, t) against stratified
//! distribution ray tracing at the same number of samples. Writes the images, the RMSE
//! figures and `summary.json`.
//!
//!     cargo run --release --bin ch03_motion_blur -- --help

use metropolis::app::cli::Cli;
use metropolis::app::experiments::ch03;

fn main() {
    let (common, cfg) = Cli::<ch03::MotionBlurConfig>::parse_about(
        "Chapter 3: Metropolis sampling of a motion-blurred image against stratified sampling",
    );
    common.run_chapter("ch03_motion_blur", ch03::work(&cfg), |out, progress| {
        Ok(ch03::run(&cfg, out, progress)?.report)
    });
}
