//! Chapter 5: a path-space renderer for OBJ scenes. Renders the embedded Cornell box (or
//! `--scene`) with path tracing and writes `image.png`, `image.exr` and `summary.json`.
//! Ctrl-C stops the render and still writes the image of the samples taken.
//!
//!     cargo run --release --bin ch05_mlt -- --help

use std::sync::atomic::{AtomicBool, Ordering};

use clap::{Parser, ValueEnum};
use metropolis::cli::{CommonArgs, parse_size, parse_spp};
use metropolis::experiments::ch05::{self, Integrator};

/// The light transport algorithm.
#[derive(Clone, Copy, ValueEnum)]
enum IntegratorArg {
    /// Unidirectional path tracing with next-event estimation and MIS.
    Path,
    /// Bidirectional path tracing with MIS over all strategies.
    Bdpt,
    /// Metropolis light transport (not implemented yet).
    Mlt,
}

/// Chapter 5: render an OBJ scene with a path-space integrator.
#[derive(Parser)]
#[command(version, long_about = None)]
struct Args {
    #[command(flatten)]
    common: CommonArgs,

    /// The integrator.
    #[arg(long, value_enum, default_value = "path")]
    integrator: IntegratorArg,

    /// A scene description (scene.json) or a folder holding one [default: the embedded
    /// Cornell box].
    #[arg(long, value_name = "PATH")]
    scene: Option<std::path::PathBuf>,

    /// Samples per pixel.
    #[arg(long, default_value = "64", value_parser = parse_spp)]
    spp: usize,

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

/// Set by Ctrl-C; the renderer checks it before each row.
static CANCEL: AtomicBool = AtomicBool::new(false);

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
        },
        ..ch05::Config::new(args.common.seed)
    };
    let scene = match ch05::load_scene(&cfg) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    };
    for w in &scene.warnings {
        eprintln!("{w}");
    }
    if let Err(e) = ctrlc::set_handler(|| CANCEL.store(true, Ordering::Relaxed)) {
        eprintln!("warning: cannot catch Ctrl-C ({e}); it will stop without writing");
    }
    args.common
        .run_chapter("ch05_mlt", ch05::work(&scene, &cfg), |out, progress| {
            Ok(ch05::run(&cfg, &scene, out, progress, &CANCEL)?.report)
        });
}
