//! Chapter 5's experiment: render an OBJ scene (by default the embedded Cornell box) with a
//! path-space integrator and write the image (PNG for viewing, EXR with linear radiance for
//! comparisons) and `summary.json`. For now the integrator is unidirectional path tracing
//! with next-event estimation ([`crate::path_tracer`]); BDPT and MLT will join it.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use serde_json::{Value, json};

pub use super::{Error, Progress};
use crate::bdpt::render_bdpt_with;
use crate::output::{self, number};
use crate::path_tracer::{Render, render_path_with};
use crate::scene::{Scene, SceneDescription};

/// The integrators of chapter 5.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integrator {
    /// Unidirectional path tracing with next-event estimation and MIS.
    Path,
    /// Bidirectional path tracing with MIS over all strategies.
    Bdpt,
    /// Metropolis light transport (not implemented yet).
    Mlt,
}

impl Integrator {
    /// The name used on the command line and in `summary.json`.
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Path => "path",
            Integrator::Bdpt => "bdpt",
            Integrator::Mlt => "mlt",
        }
    }
}

/// Settings of chapter 5.
#[derive(Clone, Debug)]
pub struct Config {
    /// Seed of every random stream.
    pub seed: u64,
    /// A scene description file or a folder holding `scene.json`; `None`: the embedded
    /// Cornell box.
    pub scene: Option<PathBuf>,
    /// Image width override (the scene's resolution otherwise).
    pub width: Option<u32>,
    /// Image height override.
    pub height: Option<u32>,
    /// Samples per pixel.
    pub spp: usize,
    /// Largest number of bounces; `None`: unbounded (Russian roulette).
    pub max_depth: Option<u32>,
    /// The integrator.
    pub integrator: Integrator,
}

impl Config {
    /// The defaults: the embedded Cornell box at its own resolution, 64 spp, unbounded
    /// paths, path tracing.
    pub fn new(seed: u64) -> Config {
        Config {
            seed,
            scene: None,
            width: None,
            height: None,
            spp: 64,
            max_depth: None,
            integrator: Integrator::Path,
        }
    }
}

/// What the chapter prints and writes.
pub struct Outcome {
    /// The text report.
    pub report: String,
    /// The content of `summary.json`.
    pub summary: Value,
    /// The render.
    pub render: Render,
}

/// The largest image side chapter 5 renders (the `--width`/`--height` limit).
pub const MAX_SIDE: u32 = 16_384;

/// Loads the configured scene with the resolution overrides applied; errors if it cannot be
/// loaded or its image is larger than [`MAX_SIDE`] on a side.
pub fn load_scene(cfg: &Config) -> Result<Scene, Error> {
    let apply = |d: &mut SceneDescription| {
        if let Some(w) = cfg.width {
            d.resolution[0] = w;
        }
        if let Some(h) = cfg.height {
            d.resolution[1] = h;
        }
    };
    let scene = match &cfg.scene {
        None => {
            let mut d = Scene::cornell_box_description();
            apply(&mut d);
            Scene::cornell_box(d.resolution)?
        }
        Some(path) => {
            let file = if path.is_dir() {
                path.join("scene.json")
            } else {
                path.clone()
            };
            let mut d = SceneDescription::from_file(&file)?;
            apply(&mut d);
            let dir = file.parent().map(Path::to_path_buf).unwrap_or_default();
            Scene::from_description(&d, &dir, &file.display().to_string())?
        }
    };
    let (w, h) = (scene.camera.width(), scene.camera.height());
    if w > MAX_SIDE || h > MAX_SIDE {
        return Err(format!(
            "{}: resolution {w} x {h} is larger than {MAX_SIDE} pixels on a side",
            scene.name
        )
        .into());
    }
    Ok(scene)
}

/// Units of progress `run` reports for `scene` (samples).
pub fn work(scene: &Scene, cfg: &Config) -> u64 {
    scene.camera.width() as u64 * scene.camera.height() as u64 * cfg.spp as u64
}

// ANCHOR: run
/// Renders `scene` as `cfg` says and writes `image.png`, `image.exr` and `summary.json` to
/// `out`. If `cancel` is set during (or before) the render, the image it has so far is
/// written (each row the mean of the samples it got) and the summary says `interrupted`.
pub fn run(
    cfg: &Config,
    scene: &Scene,
    out: &Path,
    progress: Progress,
    cancel: &AtomicBool,
) -> Result<Outcome, Error> {
    let start = Instant::now();
    let render = match cfg.integrator {
        Integrator::Path => {
            render_path_with(scene, cfg.spp, cfg.max_depth, cfg.seed, progress, cancel)
        }
        Integrator::Bdpt => {
            render_bdpt_with(scene, cfg.spp, cfg.max_depth, cfg.seed, progress, cancel)
        }
        Integrator::Mlt => {
            return Err(
                "integrator 'mlt' is not implemented yet (only 'path' and 'bdpt' are)".into(),
            );
        }
    };
    let seconds = start.elapsed().as_secs_f64();
    render.film.check_finite()?;
    render.film.write_png(&out.join("image.png"), 1.0)?;
    render.film.write_exr(&out.join("image.exr"))?;
    let rays_per_second = render.rays as f64 / seconds.max(1e-9);
    let mean = render.film.mean();
    let summary = json!({
        "chapter": "ch05_mlt",
        "scene": scene.name,
        "integrator": cfg.integrator.name(),
        "seed": cfg.seed,
        "width": scene.camera.width(),
        "height": scene.camera.height(),
        "spp": cfg.spp,
        "max_depth": cfg.max_depth,
        "samples": render.samples,
        "interrupted": !render.complete,
        "rays": render.rays,
        "seconds": number(seconds),
        "rays_per_second": number(rays_per_second),
        "mean_radiance": mean.iter().map(|&m| number(m)).collect::<Vec<_>>(),
        "warnings": scene.warnings.iter().map(|w| w.to_string()).collect::<Vec<_>>(),
    });
    output::write_json(&out.join("summary.json"), &summary)?;
    let mut report = String::new();
    report.push_str(&format!(
        "{}: {} x {} at {} spp ({}), {:.2} s, {:.3} Mrays/s, mean radiance [{:.4}, {:.4}, {:.4}]\n",
        scene.name,
        scene.camera.width(),
        scene.camera.height(),
        cfg.spp,
        cfg.integrator.name(),
        seconds,
        rays_per_second * 1e-6,
        mean[0],
        mean[1],
        mean[2],
    ));
    if !render.complete {
        report.push_str(&format!(
            "interrupted: wrote the image of the {} samples taken\n",
            render.samples
        ));
    }
    report.push_str(&format!("wrote {}\n", out.join("image.png").display()));
    Ok(Outcome {
        report,
        summary,
        render,
    })
}
// ANCHOR_END: run
