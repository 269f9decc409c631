//! Chapter 5: Metropolis light transport on path space. Renders the embedded Cornell box (or
//! `--scene`) with MLT (or the path tracing and BDPT references) and writes `image.png`,
//! `image.exr` and `summary.json`.
//! Ctrl-C (or SIGTERM) stops the render and still writes the image of the samples taken,
//! then exits with status 130 (143).
//!
//!     cargo run --release --bin ch05_mlt -- --help

use metropolis::app::cli::Cli;
use metropolis::app::experiments::{ch05, ch05_compare};
use metropolis::app::signals::Interrupt;

fn main() {
    let (common, cfg) = Cli::<ch05::LightTransportConfig>::parse_about(
        "Chapter 5: render an OBJ scene by Metropolis light transport, or by path tracing or BDPT",
    );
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
    if cfg.compare.run {
        common.run_interruptible("ch05_mlt", 0, &interrupt, |out, _| {
            Ok(ch05_compare::compare(&scene, &cfg, out, cancel)?.1)
        });
        return;
    }
    let work = ch05::work(&scene, &cfg);
    common.run_interruptible("ch05_mlt", work, &interrupt, |out, progress| {
        Ok(ch05::run(&cfg, &scene, out, progress, cancel)?.report)
    });
}
