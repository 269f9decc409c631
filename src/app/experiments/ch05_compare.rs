//! Chapter 5's measurement: path tracing, BDPT and MLT on one scene at a series of growing
//! budgets, each image's RMSE against a long reference render and the time it took, the
//! error-versus-time plot, and the images of all methods at (nearly) equal time.
//!
//! **The reference** is two independent BDPT renders `A` and `B` of `reference_spp / 2`
//! samples per pixel each, cached in the output folder (`reference_a.exr`,
//! `reference_b.exr`, `reference.json`) and reused while the scene, size, seed and sample
//! count match. The reference is `(A + B) / 2`; its own RMSE is estimated as
//! `RMSE(A, B) / 2` and reported, so a reader can tell when a method's error is near the
//! reference's floor.
//!
//! **The mask.** Pixels that see an emitter (at their centre or any corner) are left out of
//! the RMSE, as the comparisons the issue quotes do: they are all emission and carry no
//! light transport.

use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use serde_json::{Value, json};

use super::Error;
use crate::figures::output::{self, number};
use crate::figures::plot::{BarChart, BarGroup, LineChart, Series};
use crate::film::{Film, rmse};
use crate::mlt::driver::{MltConfig, MutationMix, render_mlt};
use crate::render::integrators::bdpt::render_bdpt_with;
use crate::render::integrators::path_tracer::render_path_with;
use crate::render::scene::Scene;

/// What the comparison runs.
#[derive(Clone, Debug)]
pub struct CompareConfig {
    /// The seed of every render (each run adds its index).
    pub seed: u64,
    /// Samples per pixel of the reference (two halves).
    pub reference_spp: usize,
    /// No method's series goes on once a run took longer than this half of it.
    pub max_seconds: f64,
    /// The budget of the equal-time images.
    pub equal_time: f64,
    /// The mutations of the MLT runs.
    pub mix: MutationMix,
    /// Chains of the MLT runs.
    pub chains: usize,
    /// Bootstrap samples of the MLT runs.
    pub bootstrap: usize,
    /// Mutations per pixel of the ablation runs (0: no ablation).
    pub ablation_mpp: f64,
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
    /// RMSE against the reference (mask applied).
    pub rmse: f64,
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

/// The reference image and its own estimated RMSE (cached under `out`).
pub fn reference(
    scene: &Scene,
    cfg: &CompareConfig,
    out: &Path,
    cancel: &AtomicBool,
) -> Result<(Film, f64), Error> {
    let (w, h) = (
        scene.camera.width() as usize,
        scene.camera.height() as usize,
    );
    let key = json!({
        "scene": scene.name, "width": w, "height": h,
        "spp": cfg.reference_spp, "seed": cfg.seed, "integrator": "bdpt",
    });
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
        let half = (cfg.reference_spp / 2).max(1);
        let seed = cfg.seed ^ 0x5EED_0000_0000;
        let a = render_bdpt_with(scene, half, None, seed, &|_| {}, cancel);
        let b = render_bdpt_with(scene, half, None, seed + 1, &|_| {}, cancel);
        if !(a.complete && b.complete) {
            return Err("the reference render was interrupted".into());
        }
        a.film.write_exr(&pa)?;
        b.film.write_exr(&pb)?;
        output::write_json(&pj, &key)?;
        (a.film, b.film)
    };
    let mask = transport_mask(scene);
    let noise = rmse(&a, &b, Some(&mask))? / 2.0;
    let mut r = a;
    r.merge(&b)?;
    r.scale(0.5);
    Ok((r, noise))
}

/// Renders one method at one effort and measures it.
fn render_one(
    scene: &Scene,
    cfg: &CompareConfig,
    method: &'static str,
    effort: f64,
    index: u64,
    cancel: &AtomicBool,
) -> Result<(Film, f64), Error> {
    let seed = cfg.seed + index;
    let start = Instant::now();
    let film = match method {
        "path" => render_path_with(scene, effort as usize, None, seed, &|_| {}, cancel).film,
        "bdpt" => render_bdpt_with(scene, effort as usize, None, seed, &|_| {}, cancel).film,
        _ => {
            let pixels = scene.camera.width() as f64 * scene.camera.height() as f64;
            let mlt = MltConfig {
                chains: cfg.chains,
                bootstrap: cfg.bootstrap,
                mix: cfg.mix,
                direct_spp: (method == "mlt-direct").then(|| ((effort / 64.0) as usize).max(1)),
                ..MltConfig::new((effort * pixels) as u64, seed)
            };
            render_mlt(scene, &mlt, &|_| {}, cancel)
                .map_err(|e| e.to_string())?
                .film
        }
    };
    Ok((film, start.elapsed().as_secs_f64()))
}

/// The methods compared and the first effort of each.
pub const METHODS: [(&str, f64); 4] = [
    ("path", 1.0),
    ("bdpt", 1.0),
    ("mlt", 4.0),
    ("mlt-direct", 4.0),
];

// ANCHOR: compare
/// Runs every method at doubling efforts until a run takes more than half of
/// `max_seconds`, writes `summary.json`, `rmse_vs_seconds.svg/png` and the equal-time
/// images `equal_time_<method>.png`, and returns the runs and a report.
pub fn compare(
    scene: &Scene,
    cfg: &CompareConfig,
    out: &Path,
    cancel: &AtomicBool,
) -> Result<(Vec<CompareRun>, String), Error> {
    let (reference, noise) = reference(scene, cfg, out, cancel)?;
    let mask = transport_mask(scene);
    let mut runs = Vec::new();
    for (m, (method, first)) in METHODS.iter().enumerate() {
        let mut effort = *first;
        for i in 0.. {
            let (film, seconds) =
                render_one(scene, cfg, method, effort, (m * 100 + i) as u64, cancel)?;
            let e = rmse(&film, &reference, Some(&mask))?;
            runs.push(CompareRun {
                method,
                effort,
                seconds,
                rmse: e,
                film,
            });
            if seconds * 2.0 > cfg.max_seconds || effort > 1e6 {
                break;
            }
            effort *= 2.0;
        }
    }
    // The error-versus-time plot.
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
    let mut report = format!(
        "{}: reference BDPT {} spp (own RMSE {:.5}), {} pixels masked\n",
        scene.name,
        cfg.reference_spp,
        noise,
        mask.iter().filter(|&&m| !m).count()
    );
    let mut equal = Vec::new();
    for (method, _) in METHODS {
        let Some(r) = runs.iter().filter(|r| r.method == method).min_by(|a, b| {
            let d = |r: &CompareRun| (r.seconds / cfg.equal_time).ln().abs();
            d(a).total_cmp(&d(b))
        }) else {
            continue;
        };
        r.film
            .write_png(&out.join(format!("equal_time_{method}.png")), 1.0)?;
        report.push_str(&format!(
            "  {method:>10}: effort {:>8} in {:.2} s, RMSE {:.5}\n",
            r.effort, r.seconds, r.rmse
        ));
        equal.push(json!({"method": method, "effort": r.effort, "seconds": number(r.seconds), "rmse": number(r.rmse)}));
    }
    reference.write_png(&out.join("reference.png"), 1.0)?;
    let ablation = ablation(scene, cfg, out, &reference, &mask, cancel)?;
    for a in &ablation {
        report.push_str(&format!(
            "  ablation {:>22}: RMSE {:.5} in {:.2} s\n",
            a["mix"].as_str().unwrap_or("?"),
            a["rmse"].as_f64().unwrap_or(f64::NAN),
            a["seconds"].as_f64().unwrap_or(f64::NAN),
        ));
    }
    let summary = json!({
        "chapter": "ch05_mlt",
        "scene": scene.name,
        "width": scene.camera.width(),
        "height": scene.camera.height(),
        "reference_spp": cfg.reference_spp,
        "reference_rmse": number(noise),
        "masked_pixels": mask.iter().filter(|&&m| !m).count(),
        "equal_time_seconds": cfg.equal_time,
        "equal_time": equal,
        "ablation_mutations_per_pixel": cfg.ablation_mpp,
        "ablation": ablation,
        "runs": runs.iter().map(|r| json!({
            "method": r.method, "effort": r.effort,
            "seconds": number(r.seconds), "rmse": number(r.rmse),
        })).collect::<Vec<_>>(),
    });
    output::write_json(&out.join("summary.json"), &summary)?;
    Ok((runs, report))
}
// ANCHOR_END: compare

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
    cfg: &CompareConfig,
    out: &Path,
    reference: &Film,
    mask: &[bool],
    cancel: &AtomicBool,
) -> Result<Vec<Value>, Error> {
    if cfg.ablation_mpp <= 0.0 {
        return Ok(Vec::new());
    }
    let pixels = scene.camera.width() as f64 * scene.camera.height() as f64;
    let mut rows = Vec::new();
    for (i, (name, mix)) in ablation_mixes(cfg.mix).into_iter().enumerate() {
        let mlt = MltConfig {
            chains: cfg.chains,
            bootstrap: cfg.bootstrap,
            mix,
            ..MltConfig::new(
                (cfg.ablation_mpp * pixels) as u64,
                cfg.seed + 1000 + i as u64,
            )
        };
        let start = Instant::now();
        let r = render_mlt(scene, &mlt, &|_| {}, cancel).map_err(|e| e.to_string())?;
        let seconds = start.elapsed().as_secs_f64();
        let e = rmse(&r.film, reference, Some(mask))?;
        rows.push(json!({
            "mix": name,
            "rmse": number(e),
            "seconds": number(seconds),
            "acceptance_rate": r.stats.iter().map(|(n, s)| (n.clone(), number(s.acceptance_rate()))).collect::<serde_json::Map<_, _>>(),
        }));
    }
    let categories: Vec<String> = rows
        .iter()
        .map(|r| r["mix"].as_str().unwrap_or("?").to_string())
        .collect();
    let groups = [BarGroup {
        name: "RMSE".into(),
        values: rows
            .iter()
            .map(|r| r["rmse"].as_f64().unwrap_or(f64::NAN))
            .collect(),
        errors: None,
    }];
    BarChart {
        title: &format!(
            "{}: MLT with one mutation left out, {} mutations per pixel",
            scene.name, cfg.ablation_mpp
        ),
        y_label: "RMSE against the reference",
        categories: &categories,
        groups: &groups,
        ..Default::default()
    }
    .write_svg_and_png(out, "ablation")?;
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
}
