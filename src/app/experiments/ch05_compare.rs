//! Chapter 5's measurement: path tracing, BDPT, MLT and its primary-sample forms (PSSMLT,
//! MMLT) on one scene at a series of growing budgets, each image's RMSE against a reference
//! ([`compare`] says which) and the time it took, the error-versus-time plot, and the images
//! of all methods at (nearly) equal time. Book: chapter 5, *Equal time: path tracing, BDPT
//! and MLT*.

use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use serde_json::Value;

use super::Error;
use super::ch05::{Integrator, LightTransportConfig};
use super::ch05_summary::{
    AblationRow, CompareSummary, DiagnosisSummary, EqualTime, PssAblationRow, ReferenceKey,
    RunSummary, acceptance_rates,
};
use crate::app::cli::{parse_count, parse_positive, parse_spp};
use crate::figures::error_image::{ErrorScale, error_image};
use crate::figures::output;
use crate::figures::plot::{BarChart, BarGroup, LineChart, Series, with_power_law};
use crate::film::{Film, luminance, rmse};
use crate::mlt::diagnosis::ErrorProbe;
use crate::mlt::driver::{MltConfig, MutationMix, render_mlt, render_mlt_with};
use crate::mlt::primary_sample::SmallStep;
use crate::mlt::pssmlt::{ChainPaths, PssConfig, PssRender, render_mmlt, render_pssmlt};
use crate::render::integrators::bdpt::Bdpt;
use crate::render::integrators::image_render::render;
use crate::render::integrators::path_tracer::PathTracer;
use crate::render::scene::Scene;

/// What the comparison runs: the flags of `ch05_mlt --compare` (the renders' settings,
/// seed, mutations, chains, bootstrap and reference, are chapter 5's [`LightTransportConfig`]).
#[derive(Clone, Debug, clap::Args)]
pub struct CompareConfig {
    /// Compare path tracing, BDPT and MLT instead of one render: each at doubling budgets,
    /// RMSE against a cached BDPT reference, the error-versus-time plot and equal-time images.
    #[arg(long = "compare")]
    pub run: bool,
    /// Samples per pixel of the BDPT reference (two halves; cached in the output folder).
    #[arg(long, default_value = "1024", value_parser = parse_spp)]
    pub reference_spp: usize,
    /// Stop a method's series after a run longer than half of this (seconds).
    #[arg(long, default_value = "16", value_parser = parse_positive)]
    pub max_seconds: f64,
    /// The budget of the equal-time images (seconds).
    #[arg(long, default_value = "4", value_parser = parse_positive)]
    pub equal_time: f64,
    /// Renders per method and budget (distinct seeds); RMSE is the root of their mean
    /// squared error.
    #[arg(long, default_value = "1", value_parser = repeats)]
    pub repeats: usize,
    /// Mutations per pixel of the PSSMLT and MMLT ablation runs (0: none).
    #[arg(long, default_value = "16", value_parser = mpp_or_zero)]
    pub pss_ablation_mpp: f64,
    /// Mutations per pixel of the ablation runs (each mutation left out in turn; 0: none).
    #[arg(long, default_value = "256", value_parser = mpp_or_zero)]
    pub ablation_mpp: f64,
}

/// Repeats per budget (a flag's value): 1 to 100.
fn repeats(s: &str) -> Result<usize, String> {
    match parse_count(s)? {
        n if n <= 100 => Ok(n as usize),
        n => Err(format!("{n} repeats is more than 100")),
    }
}

/// Mutations per pixel of an optional run (a flag's value): a positive number, or 0 for none.
fn mpp_or_zero(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(0.0) => Ok(0.0),
        _ => parse_positive(s),
    }
}

/// One render of the series.
#[derive(Clone, Debug)]
pub struct CompareRun {
    /// The method.
    pub method: &'static str,
    /// Samples per pixel, or mutations per pixel for MLT.
    pub effort: f64,
    /// Wall-clock seconds.
    pub seconds: f64,
    /// RMSE against the reference (mask applied): the root of the mean squared error over
    /// the repeats.
    pub rmse: f64,
    /// The smallest and largest RMSE of the repeats.
    pub rmse_range: (f64, f64),
    /// The image's mean over its repeats' means (all pixels), per channel.
    pub mean: [f64; 3],
    /// The image.
    pub film: Film,
}

/// The pixels the RMSE counts: true unless the pixel sees an emitter at its centre or a
/// corner (the mask [`rmse`] takes selects the pixels where it is true).
pub fn transport_mask(scene: &Scene) -> Vec<bool> {
    let cam = &scene.camera;
    let (w, h) = (cam.width() as usize, cam.height() as usize);
    let mut mask = vec![true; w * h];
    for py in 0..h {
        for px in 0..w {
            let points = [
                (0.5, 0.5),
                (0.01, 0.01),
                (0.99, 0.01),
                (0.01, 0.99),
                (0.99, 0.99),
            ];
            mask[py * w + px] = !points.iter().any(|(du, dv)| {
                let ray = cam.generate_ray(px as f64 + du, py as f64 + dv);
                scene
                    .intersect(&ray, f64::INFINITY)
                    .is_some_and(|hit| scene.material(scene.triangle(&hit)).is_emitter())
            });
        }
    }
    mask
}

/// Luminance at or above which a reference pixel counts as seeing the light.
pub const BRIGHT: f64 = 3.0;

/// The pixels the RMSE counts: those whose reference luminance is below [`BRIGHT`] and
/// that lie more than 2 pixels (in x and y) from any pixel at or above it and from the
/// image's edge.
pub fn reference_mask(reference: &Film) -> Vec<bool> {
    let (w, h) = (reference.width(), reference.height());
    let px = reference.pixels();
    let mut mask = vec![true; w * h];
    for y in 0..h {
        for x in 0..w {
            if x < 2 || y < 2 || x + 2 >= w || y + 2 >= h {
                mask[y * w + x] = false;
            }
            if luminance(px[y * w + x]) >= BRIGHT {
                for yy in y.saturating_sub(2)..(y + 3).min(h) {
                    for xx in x.saturating_sub(2)..(x + 3).min(w) {
                        mask[yy * w + xx] = false;
                    }
                }
            }
        }
    }
    mask
}

/// The independent reference in `dir` and its own estimated RMSE (from the two halves of
/// its passes; 0 if it has fewer than two).
pub fn read_independent_reference(
    dir: &Path,
    scene: &Scene,
) -> Result<(Film, Option<Film>, Option<Film>), Error> {
    let (w, h) = (
        scene.camera.width() as usize,
        scene.camera.height() as usize,
    );
    let r = Film::read_exr(&dir.join("reference.exr"), w, h).map_err(|e| {
        format!(
            "{}: {e} (render it with tools/mitsuba_reference.py at {w} x {h})",
            dir.display()
        )
    })?;
    let mut passes = Vec::new();
    for i in 0.. {
        let p = dir.join(format!("pass-{i}.exr"));
        if !p.is_file() {
            break;
        }
        passes.push(Film::read_exr(&p, w, h)?);
    }
    if passes.len() < 2 {
        return Ok((r, None, None));
    }
    let half = passes.len() / 2;
    let mean = |fs: &[Film]| -> Result<Film, Error> {
        let mut m = Film::new(w, h)?;
        for f in fs {
            m.merge(f)?;
        }
        m.scale(1.0 / fs.len() as f64);
        Ok(m)
    };
    Ok((
        r,
        Some(mean(&passes[..half])?),
        Some(mean(&passes[half..2 * half])?),
    ))
}

/// The reference image and its own estimated RMSE (cached under `out`).
pub fn reference(
    scene: &Scene,
    cfg: &LightTransportConfig,
    out: &Path,
    cancel: &AtomicBool,
) -> Result<(Film, f64), Error> {
    if let Some(dir) = &cfg.reference {
        let (r, a, b) = read_independent_reference(dir, scene)?;
        let mask = reference_mask(&r);
        let noise = match (a, b) {
            (Some(a), Some(b)) => rmse(&a, &b, Some(&mask))? / 2.0,
            _ => 0.0,
        };
        return Ok((r, noise));
    }
    let (w, h) = (
        scene.camera.width() as usize,
        scene.camera.height() as usize,
    );
    let key = output::to_json(&ReferenceKey {
        scene: scene.name.clone(),
        width: w,
        height: h,
        spp: cfg.compare.reference_spp,
        seed: cfg.seed,
        integrator: "bdpt",
    })?;
    let (pa, pb, pj) = (
        out.join("reference_a.exr"),
        out.join("reference_b.exr"),
        out.join("reference.json"),
    );
    let cached = std::fs::read_to_string(&pj)
        .ok()
        .and_then(|t| serde_json::from_str::<Value>(&t).ok())
        .is_some_and(|v| v == key);
    let (a, b) = if cached && pa.is_file() && pb.is_file() {
        (Film::read_exr(&pa, w, h)?, Film::read_exr(&pb, w, h)?)
    } else {
        let half = (cfg.compare.reference_spp / 2).max(1);
        let seed = cfg.seed ^ 0x5EED_0000_0000;
        let a = render(&Bdpt::new(scene, None, seed), half, &|_| {}, cancel);
        let b = render(&Bdpt::new(scene, None, seed + 1), half, &|_| {}, cancel);
        if !(a.complete && b.complete) {
            return Err("the reference render was interrupted".into());
        }
        a.film.write_exr(&pa)?;
        b.film.write_exr(&pb)?;
        output::write_json(&pj, &key)?;
        // A cache for later runs, kept even if this one fails
        for p in [&pa, &pb, &pj] {
            output::keep(p);
        }
        (a.film, b.film)
    };
    let noise = rmse(&a, &b, Some(&reference_mask(&a)))? / 2.0;
    let mut r = a;
    r.merge(&b)?;
    r.scale(0.5);
    Ok((r, noise))
}

/// Renders one method at one effort and measures it.
fn render_one(
    scene: &Scene,
    cfg: &LightTransportConfig,
    method: &'static str,
    effort: f64,
    index: u64,
    cancel: &AtomicBool,
) -> Result<(Film, f64), Error> {
    let seed = cfg.seed + index;
    let start = Instant::now();
    let film = match method {
        "path" => {
            let r = render(
                &PathTracer::new(scene, None, seed),
                effort as usize,
                &|_| {},
                cancel,
            );
            r.film
        }
        "bdpt" => {
            render(
                &Bdpt::new(scene, None, seed),
                effort as usize,
                &|_| {},
                cancel,
            )
            .film
        }
        "pssmlt" | "mmlt" => {
            let (p_large, small) = (cfg.p_large, cfg.small_step_of(pss_integrator(method)));
            render_pss_method(scene, cfg, method, effort, p_large, small, seed, cancel)?.film
        }
        _ => {
            let pixels = scene.camera.width() as f64 * scene.camera.height() as f64;
            let mlt = MltConfig {
                chains: cfg.chains_of(Integrator::Mlt),
                bootstrap: cfg.bootstrap_of((effort * pixels) as u64),
                mix: cfg.mix,
                direct_spp: (method == "mlt-direct").then(|| {
                    super::ch05::default_direct_spp(Integrator::Mlt, effort, ChainPaths::All)
                }),
                ..MltConfig::new((effort * pixels) as u64, seed)
            };
            render_mlt(scene, &mlt, &|_| {}, cancel)
                .map_err(|e| e.to_string())?
                .film
        }
    };
    // A series measured on interrupted renders would be wrong: no comparison then
    if cancel.load(std::sync::atomic::Ordering::Relaxed) {
        return Err("interrupted: the comparison is not written".into());
    }
    Ok((film, start.elapsed().as_secs_f64()))
}

/// Renders `scene` by PSSMLT or MMLT (`method`) at `effort` mutations per pixel.
#[allow(clippy::too_many_arguments)]
fn render_pss_method(
    scene: &Scene,
    cfg: &LightTransportConfig,
    method: &str,
    effort: f64,
    p_large: f64,
    small: SmallStep,
    seed: u64,
    cancel: &AtomicBool,
) -> Result<PssRender, Error> {
    let pixels = scene.camera.width() as f64 * scene.camera.height() as f64;
    let integrator = pss_integrator(method);
    let pss = PssConfig {
        chains: cfg.chains_of(integrator),
        bootstrap: cfg.bootstrap_of((effort * pixels) as u64),
        p_large,
        large_step_mis: cfg.large_step_mis,
        bootstrap_mis: cfg.bootstrap_mis,
        small,
        direct_spp: cfg.direct_spp_of(integrator, effort, scene),
        chain_paths: cfg.chain_paths_of(integrator, scene),
        ..PssConfig::new((effort * pixels) as u64, seed)
    };
    let render = if method == "pssmlt" {
        render_pssmlt
    } else {
        render_mmlt
    };
    Ok(render(scene, &pss, &|_| {}, cancel).map_err(|e| e.to_string())?)
}

/// The primary-sample integrator of `method` ("pssmlt" or "mmlt").
fn pss_integrator(method: &str) -> Integrator {
    if method == "pssmlt" {
        Integrator::Pssmlt
    } else {
        Integrator::Mmlt
    }
}

/// The methods compared and the first effort of each.
pub const METHODS: [(&str, f64); 6] = [
    ("path", 1.0),
    ("bdpt", 1.0),
    ("mlt", 4.0),
    ("mlt-direct", 4.0),
    ("pssmlt", 1.0),
    ("mmlt", 4.0),
];

// ANCHOR: compare
/// Runs every method at doubling efforts until a run takes more than half of
/// `max_seconds`, writes `summary.json`, `rmse_vs_seconds.svg/png` and the equal-time
/// images `equal_time_<method>.png`, and returns the runs and a report.
///
/// **The reference** is two independent BDPT renders `A` and `B` of `reference_spp / 2`
/// samples per pixel each, cached in the output folder (`reference_a.exr`,
/// `reference_b.exr`, `reference.json`) and reused while the scene, size, seed and sample
/// count match. The reference is `(A + B) / 2`; its own RMSE is estimated as
/// `RMSE(A, B) / 2` and reported, so a reader can tell when a method's error is near the
/// reference's floor.
///
/// **An independent reference.** With `cfg.reference` (`--mitsuba-reference`) naming a
/// folder written by `tools/mitsuba_reference.py` (`reference.exr`, the mean of `pass-<i>.exr`), that image
/// is the reference instead, and its own error is estimated from two halves of its passes.
///
/// **The runs.** The methods take turns at each budget (interleaved, so that a change of
/// the machine's load falls on all of them), each budget `repeats` times with distinct
/// seeds; a run's RMSE is the root of the mean squared error over its repeats.
///
/// The RMSE counts the pixels of [`reference_mask`].
pub fn compare(
    scene: &Scene,
    cfg: &LightTransportConfig,
    out: &Path,
    cancel: &AtomicBool,
) -> Result<(Vec<CompareRun>, String), Error> {
    let (reference, noise) = reference(scene, cfg, out, cancel)?;
    let mask = reference_mask(&reference);
    let mut runs = Vec::new();
    // Each budget level in turn, every method still going at that level (interleaved).
    let mut active: Vec<bool> = vec![true; METHODS.len()];
    for i in 0.. {
        if !active.iter().any(|&a| a) {
            break;
        }
        for (m, (method, first)) in METHODS.iter().enumerate() {
            if !active[m] {
                continue;
            }
            let effort = first * 2f64.powi(i);
            let mut films = Vec::new();
            let (mut seconds, mut mse, mut range) = (0.0, 0.0, (f64::INFINITY, 0.0f64));
            let mut mean = [0.0; 3];
            let repeats = cfg.compare.repeats.max(1);
            for rep in 0..repeats {
                let index = (m * 100 + i as usize) as u64 + 10_000 * rep as u64;
                let (film, sec) = render_one(scene, cfg, method, effort, index, cancel)?;
                let e = rmse(&film, &reference, Some(&mask))?;
                seconds += sec / repeats as f64;
                mse += e * e / repeats as f64;
                range = (range.0.min(e), range.1.max(e));
                for (c, v) in mean.iter_mut().zip(film.mean()) {
                    *c += v / repeats as f64;
                }
                films.push(film);
            }
            runs.push(CompareRun {
                method,
                effort,
                seconds,
                rmse: mse.sqrt(),
                rmse_range: range,
                mean,
                film: films.swap_remove(0),
            });
            if seconds * 2.0 > cfg.compare.max_seconds || effort > 1e6 {
                active[m] = false;
            }
        }
    }
    // The error-versus-time plot, with the rate 1 / sqrt(t) of an unbiased method
    let series: Vec<Series> = METHODS
        .iter()
        .map(|(method, _)| {
            let points = runs
                .iter()
                .filter(|r| r.method == *method)
                .map(|r| (r.seconds, r.rmse))
                .collect();
            Series::new(*method, points)
        })
        .chain(std::iter::once(Series::guide(
            "reference's own error",
            vec![
                (
                    runs.iter().map(|r| r.seconds).fold(f64::INFINITY, f64::min),
                    noise,
                ),
                (runs.iter().map(|r| r.seconds).fold(0.0, f64::max), noise),
            ],
        )))
        .collect();
    let series = with_power_law(series, "1 / sqrt(seconds)", -0.5);
    LineChart {
        title: &format!("{}: RMSE against time", scene.name),
        x_label: "seconds",
        y_label: "RMSE against the reference",
        series: &series,
        log_x: true,
        log_y: true,
        ..Default::default()
    }
    .write_svg_and_png(out, "rmse_vs_seconds")?;
    // The equal-time images: each method's run closest to the budget in log time.
    let source = match &cfg.reference {
        Some(_) => "independent (Mitsuba 3)".to_string(),
        None => format!("BDPT {} spp", cfg.compare.reference_spp),
    };
    let mut report = format!(
        "{}: reference {source} (own RMSE {:.5}, mean [{:.4}, {:.4}, {:.4}]), {} pixels masked, {} repeats per budget\n",
        scene.name,
        noise,
        reference.mean()[0],
        reference.mean()[1],
        reference.mean()[2],
        mask.iter().filter(|&&m| !m).count(),
        cfg.compare.repeats.max(1),
    );
    let mut equal = Vec::new();
    let scale = ErrorScale::of(&reference, Some(&mask), cfg.error_scale);
    for (method, _) in METHODS {
        let Some(r) = runs.iter().filter(|r| r.method == method).min_by(|a, b| {
            let d = |r: &CompareRun| (r.seconds / cfg.compare.equal_time).ln().abs();
            d(a).total_cmp(&d(b))
        }) else {
            continue;
        };
        r.film
            .write_png(&out.join(format!("equal_time_{method}.png")), 1.0)?;
        error_image(&r.film, &reference, Some(&mask), &scale)?
            .write_png(&out.join(format!("equal_time_{method}_error.png")), 0.0)?;
        report.push_str(&format!(
            "  {method:>10}: effort {:>8} in {:.2} s, RMSE {:.5} (repeats {:.5} to {:.5})\n",
            r.effort, r.seconds, r.rmse, r.rmse_range.0, r.rmse_range.1
        ));
        equal.push(EqualTime {
            method,
            effort: r.effort,
            seconds: r.seconds,
            rmse: r.rmse,
        });
    }
    let diagnosis = diagnose_equal_time(scene, cfg, &runs, &reference, &mask, out, cancel)?;
    if let Some(d) = &diagnosis {
        report.push_str(&d.report());
    }
    reference.write_png(&out.join("reference.png"), 1.0)?;
    let ablation = ablation(scene, cfg, out, &reference, &mask, cancel)?;
    let ablation_pss = pss_ablation(scene, cfg, out, &reference, &mask, cancel)?;
    for a in &ablation_pss {
        report.push_str(&format!(
            "  ablation {:>30}: RMSE {:.5} in {:.2} s\n",
            a.variant, a.rmse, a.seconds,
        ));
    }
    for a in &ablation {
        report.push_str(&format!(
            "  ablation {:>22}: RMSE {:.5} in {:.2} s\n",
            a.mix, a.rmse, a.seconds,
        ));
    }
    let run_rows = run_summaries(&runs, &equal);
    let summary = CompareSummary {
        chapter: "ch05_mlt",
        scene: scene.name.clone(),
        width: scene.camera.width(),
        height: scene.camera.height(),
        reference: source,
        reference_spp: cfg.compare.reference_spp,
        reference_rmse: noise,
        reference_mean: reference.mean().to_vec(),
        repeats: cfg.compare.repeats.max(1),
        pssmlt_chain_paths: cfg.chain_paths_of(Integrator::Pssmlt, scene).name(),
        diagnosis,
        masked_pixels: mask.iter().filter(|&&m| !m).count(),
        error_image: scale,
        equal_time_seconds: cfg.compare.equal_time,
        equal_time: equal,
        ablation_mutations_per_pixel: cfg.compare.ablation_mpp,
        ablation,
        ablation_pss_mutations_per_pixel: cfg.compare.pss_ablation_mpp,
        ablation_pss,
        runs: run_rows,
    };
    let summary = output::to_json(&summary)?;
    output::write_json(&out.join("summary.json"), &summary)?;
    Ok((runs, report))
}
// ANCHOR_END: compare

/// The summary's rows of `runs`, each placed against its method's equal-time run and its
/// longest run, so that the book can name a run by where it stands.
fn run_summaries(runs: &[CompareRun], equal: &[EqualTime]) -> Vec<RunSummary> {
    runs.iter()
        .enumerate()
        .map(|(i, r)| {
            let nearest = equal.iter().find(|e| e.method == r.method);
            RunSummary {
                method: r.method,
                effort: r.effort,
                seconds: r.seconds,
                rmse: r.rmse,
                rmse_range: [r.rmse_range.0, r.rmse_range.1],
                mean: r.mean.to_vec(),
                // Efforts double from one run to the next
                from_equal_time: nearest.map_or(0, |e| (r.effort / e.effort).log2().round() as i32),
                before_last: runs[i + 1..]
                    .iter()
                    .filter(|s| s.method == r.method)
                    .count(),
            }
        })
        .collect()
}

/// Renders the equal-time MLT run again (same seed and effort, so the same image) with a
/// probe that finds where its error comes from; writes its per-class error images'
/// source, and returns the diagnosis as JSON (`None` if there was no MLT run).
fn diagnose_equal_time(
    scene: &Scene,
    cfg: &LightTransportConfig,
    runs: &[CompareRun],
    reference: &Film,
    mask: &[bool],
    out: &Path,
    cancel: &AtomicBool,
) -> Result<Option<DiagnosisSummary>, Error> {
    let Some((m, r)) = METHODS
        .iter()
        .position(|(name, _)| *name == "mlt")
        .and_then(|m| {
            runs.iter()
                .enumerate()
                .filter(|(_, r)| r.method == "mlt")
                .min_by(|a, b| {
                    let d = |r: &CompareRun| (r.seconds / cfg.compare.equal_time).ln().abs();
                    d(a.1).total_cmp(&d(b.1))
                })
                .map(|(_, r)| (m, r))
        })
    else {
        return Ok(None);
    };
    let level = (r.effort / METHODS[m].1).log2().round() as u64;
    let seed = cfg.seed + m as u64 * 100 + level;
    let pixels = scene.camera.width() as f64 * scene.camera.height() as f64;
    let mlt = MltConfig {
        chains: cfg.chains_of(Integrator::Mlt),
        bootstrap: cfg.bootstrap_of((r.effort * pixels) as u64),
        mix: cfg.mix,
        ..MltConfig::new((r.effort * pixels) as u64, seed)
    };
    let probe = ErrorProbe {
        reference: reference.pixels().to_vec(),
        mask: mask.to_vec(),
    };
    let rendered =
        render_mlt_with(scene, &mlt, Some(&probe), &|_| {}, cancel).map_err(|e| e.to_string())?;
    let d = rendered.diagnosis.expect("a probe gives a diagnosis");
    rendered
        .film
        .write_png(&out.join("diagnosed_mlt.png"), 1.0)?;
    let scale = ErrorScale::of(reference, Some(mask), cfg.error_scale);
    error_image(&rendered.film, reference, Some(mask), &scale)?
        .write_png(&out.join("diagnosed_mlt_error.png"), 0.0)?;
    Ok(Some(DiagnosisSummary::new(&d, r.effort)))
}

/// The mixes of the ablation: the default mix, each of its mutations left out, the
/// bidirectional mutation alone, and the default mix with the multi-chain perturbation.
pub fn ablation_mixes(all: MutationMix) -> Vec<(&'static str, MutationMix)> {
    vec![
        ("all", all),
        (
            "no bidirectional",
            MutationMix {
                bidirectional: 0.0,
                ..all
            },
        ),
        ("no lens perturbation", MutationMix { lens: 0.0, ..all }),
        (
            "no caustic perturbation",
            MutationMix {
                caustic: 0.0,
                ..all
            },
        ),
        (
            "no lens subpath",
            MutationMix {
                lens_subpath: 0.0,
                ..all
            },
        ),
        ("bidirectional only", MutationMix::bidirectional_only()),
        (
            "with multi-chain perturbation",
            MutationMix {
                multi_chain: 0.1,
                ..all
            },
        ),
    ]
}

/// MLT with each mutation turned off in turn at the same number of mutations: RMSE,
/// seconds and acceptance rates, and the bar chart `ablation.svg/png`.
fn ablation(
    scene: &Scene,
    cfg: &LightTransportConfig,
    out: &Path,
    reference: &Film,
    mask: &[bool],
    cancel: &AtomicBool,
) -> Result<Vec<AblationRow>, Error> {
    if cfg.compare.ablation_mpp <= 0.0 {
        return Ok(Vec::new());
    }
    let pixels = scene.camera.width() as f64 * scene.camera.height() as f64;
    let mut rows = Vec::new();
    for (i, (name, mix)) in ablation_mixes(cfg.mix).into_iter().enumerate() {
        let mlt = MltConfig {
            chains: cfg.chains_of(Integrator::Mlt),
            bootstrap: cfg.bootstrap_of((cfg.compare.ablation_mpp * pixels) as u64),
            mix,
            ..MltConfig::new(
                (cfg.compare.ablation_mpp * pixels) as u64,
                cfg.seed + 1000 + i as u64,
            )
        };
        let start = Instant::now();
        let r = render_mlt(scene, &mlt, &|_| {}, cancel).map_err(|e| e.to_string())?;
        let seconds = start.elapsed().as_secs_f64();
        let e = rmse(&r.film, reference, Some(mask))?;
        rows.push(AblationRow {
            mix: name,
            rmse: e,
            seconds,
            acceptance_rate: acceptance_rates(&r.stats),
        });
    }
    let title = format!(
        "{}: MLT with one mutation left out, {} mutations per pixel",
        scene.name, cfg.compare.ablation_mpp
    );
    let bars = rows.iter().map(|r| (r.mix.to_string(), r.rmse));
    write_rmse_bars(out, "ablation", &title, bars)?;
    Ok(rows)
}

/// The bar chart `<name>.svg/png` of each variant's RMSE.
fn write_rmse_bars(
    out: &Path,
    name: &str,
    title: &str,
    bars: impl Iterator<Item = (String, f64)>,
) -> Result<(), Error> {
    let (categories, values): (Vec<String>, Vec<f64>) = bars.unzip();
    let groups = [BarGroup {
        name: "RMSE".into(),
        values,
    }];
    BarChart {
        title,
        y_label: "RMSE against the reference",
        categories: &categories,
        groups: &groups,
        ..Default::default()
    }
    .write_svg_and_png(out, name)?;
    Ok(())
}

/// A variant of the primary-sample ablation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PssVariant {
    /// "pssmlt" or "mmlt".
    pub method: &'static str,
    /// What differs from the defaults.
    pub variant: &'static str,
    /// The probability of a large step.
    pub p_large: f64,
    /// The small step.
    pub small: SmallStep,
    /// Whether the direct lighting is on the side, as the settings say (else in the chains).
    pub direct: bool,
    /// Whether the large steps (and the start points) are weighted against the chains by
    /// MIS, as the settings say (else the chains' samples alone).
    pub large_step_mis: bool,
    /// The paths the chains render (`None`: as the settings say).
    pub paths: Option<ChainPaths>,
}

/// The variants of the primary-sample ablation: each integrator with its default mix of
/// small and large steps, with small steps only, with large steps only, with small steps
/// four times as large, with the direct lighting rendered by the chains instead of on the
/// side, and without large-step MIS; and if PSSMLT's chains render only the paths with a
/// specular vertex (`pssmlt_split`), PSSMLT with its chains on every path. `small` gives
/// each integrator's small step.
pub fn pss_ablation_variants(
    p_large: f64,
    small: impl Fn(Integrator) -> SmallStep,
    pssmlt_split: bool,
) -> Vec<PssVariant> {
    let mut v = Vec::new();
    for method in ["pssmlt", "mmlt"] {
        let small = small(pss_integrator(method));
        let larger = SmallStep {
            s1: (4.0 * small.s1).min(0.5),
            s2: (4.0 * small.s2).min(0.5),
        };
        let defaults = PssVariant {
            method,
            variant: "defaults",
            p_large,
            small,
            direct: true,
            large_step_mis: true,
            paths: None,
        };
        v.push(defaults);
        v.push(PssVariant {
            variant: "small steps only",
            p_large: 0.0,
            ..defaults
        });
        v.push(PssVariant {
            variant: "large steps only",
            p_large: 1.0,
            ..defaults
        });
        v.push(PssVariant {
            variant: "small steps x4",
            small: larger,
            ..defaults
        });
        v.push(PssVariant {
            variant: "direct lighting in the chains",
            direct: false,
            paths: Some(ChainPaths::All),
            ..defaults
        });
        if method == "pssmlt" && pssmlt_split {
            v.push(PssVariant {
                variant: "chains on every path",
                paths: Some(ChainPaths::All),
                ..defaults
            });
        }
        v.push(PssVariant {
            variant: "without large-step MIS",
            large_step_mis: false,
            ..defaults
        });
    }
    v
}

/// PSSMLT and MMLT in each variant of [`pss_ablation_variants`] at the same number of
/// mutations: RMSE, seconds and acceptance rates, and the bar chart `ablation_pss.svg/png`.
fn pss_ablation(
    scene: &Scene,
    cfg: &LightTransportConfig,
    out: &Path,
    reference: &Film,
    mask: &[bool],
    cancel: &AtomicBool,
) -> Result<Vec<PssAblationRow>, Error> {
    if cfg.compare.pss_ablation_mpp <= 0.0 {
        return Ok(Vec::new());
    }
    let mut rows = Vec::new();
    let split = cfg.chain_paths_of(Integrator::Pssmlt, scene) == ChainPaths::Specular;
    let variants = pss_ablation_variants(cfg.p_large, |i| cfg.small_step_of(i), split);
    for (i, v) in variants.into_iter().enumerate() {
        let PssVariant {
            method,
            variant,
            p_large,
            small,
            ..
        } = v;
        let start = Instant::now();
        let seed = cfg.seed + 2000 + i as u64;
        let mpp = cfg.compare.pss_ablation_mpp;
        let cfg = &LightTransportConfig {
            direct_spp: if v.direct { cfg.direct_spp } else { Some(0) },
            chain_paths: v.paths.or(cfg.chain_paths),
            large_step_mis: cfg.large_step_mis && v.large_step_mis,
            bootstrap_mis: cfg.bootstrap_mis && v.large_step_mis,
            ..cfg.clone()
        };
        let r = render_pss_method(scene, cfg, method, mpp, p_large, small, seed, cancel)?;
        let seconds = start.elapsed().as_secs_f64();
        rows.push(PssAblationRow {
            variant: format!("{method}, {variant}"),
            p_large,
            large_step_mis: cfg.large_step_mis,
            bootstrap_mis: cfg.bootstrap_mis,
            small_step: [small.s1, small.s2],
            rmse: rmse(&r.film, reference, Some(mask))?,
            seconds,
            acceptance_rate: acceptance_rates(&r.stats),
        });
    }
    let title = format!(
        "{}: PSSMLT and MMLT, small and large steps, {} mutations per pixel",
        scene.name, cfg.compare.pss_ablation_mpp
    );
    let bars = rows.iter().map(|r| (r.variant.clone(), r.rmse));
    write_rmse_bars(out, "ablation_pss", &title, bars)?;
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mask_leaves_out_exactly_the_pixels_that_see_the_light() {
        let scene = Scene::cornell_box([32, 32]).unwrap();
        let mask = transport_mask(&scene);
        let cam = &scene.camera;
        let mut left_out = 0;
        for (i, &keep) in mask.iter().enumerate() {
            let (px, py) = ((i % 32) as f64, (i / 32) as f64);
            let sees = |du: f64, dv: f64| {
                let hit = scene.intersect(&cam.generate_ray(px + du, py + dv), f64::INFINITY);
                hit.is_some_and(|h| scene.material(scene.triangle(&h)).is_emitter())
            };
            // A pixel whose centre sees the light is left out; one that sees it nowhere is kept.
            if sees(0.5, 0.5) {
                assert!(!keep, "pixel {i} sees the light but is kept");
            }
            if !sees(0.5, 0.5)
                && !sees(0.01, 0.01)
                && !sees(0.99, 0.99)
                && !sees(0.01, 0.99)
                && !sees(0.99, 0.01)
            {
                assert!(keep, "pixel {i} is left out");
            }
            left_out += usize::from(!keep);
        }
        // The light is a small rectangle near the top of the image.
        assert!((4..60).contains(&left_out), "{left_out} pixels left out");
        assert!(mask[32 * 31..].iter().all(|&k| k), "the bottom row is kept");
    }

    #[test]
    fn each_run_is_placed_against_its_methods_equal_time_run_and_its_longest() {
        // Two methods taking turns, as `compare` runs them: path at 1, 2, 4 and 8 samples,
        // MLT at 4 and 8 mutations per pixel
        let run = |method, effort| CompareRun {
            method,
            effort,
            seconds: effort,
            rmse: 1.0,
            rmse_range: (1.0, 1.0),
            mean: [0.0; 3],
            film: Film::new(1, 1).unwrap(),
        };
        let runs = [
            run("path", 1.0),
            run("mlt", 4.0),
            run("path", 2.0),
            run("mlt", 8.0),
            run("path", 4.0),
            run("path", 8.0),
        ];
        let equal = |method, effort| EqualTime {
            method,
            effort,
            seconds: effort,
            rmse: 1.0,
        };
        let rows = run_summaries(&runs, &[equal("path", 2.0), equal("mlt", 8.0)]);
        let placed: Vec<(&str, i32, usize)> = rows
            .iter()
            .map(|r| (r.method, r.from_equal_time, r.before_last))
            .collect();
        assert_eq!(
            placed,
            [
                ("path", -1, 3),
                ("mlt", -1, 1),
                ("path", 0, 2),
                ("mlt", 0, 0),
                ("path", 1, 1),
                ("path", 2, 0),
            ]
        );
    }
}
