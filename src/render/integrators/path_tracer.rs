//! Unidirectional path tracing: the reference renderer of chapter 5.
//!
//! Next-event estimation and BSDF sampling at every non-specular vertex, combined by the power
//! heuristic; Russian roulette from the fourth vertex (or an optional maximum depth). Sample s
//! of a pixel uses its own random stream, so images do not depend on the number of threads.
//! Book: chapter 5, *Sampling f with a path tracer*.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use glam::DVec3;
use rayon::prelude::*;

use crate::film::Film;
use crate::render::bsdf;
use crate::render::geometry::ray::{Ray, offset_origin};
use crate::render::light::{LightSampler, area_to_solid_angle, emitted};
use crate::render::scene::Scene;
use crate::rng::{self, Rng, uniform};

/// Vertices a path has before Russian roulette starts.
pub const ROULETTE_START: u32 = 3;

/// The path tracer for one scene: its light sampler and settings.
#[derive(Clone, Debug)]
pub struct PathTracer<'a> {
    /// The scene.
    pub scene: &'a Scene,
    /// Points on its lights.
    pub lights: LightSampler,
    /// The largest number of bounces, or `None` for unbounded paths (Russian roulette).
    pub max_depth: Option<u32>,
    /// The seed of all streams.
    pub seed: u64,
    /// Next-event estimation on (the default). Off, lights are found only by BSDF sampling:
    /// a slower estimator of the same image, which the tests compare against.
    pub nee: bool,
}

/// The power heuristic with exponent 2 for one sample of density `pa` against `pb`.
pub fn power_heuristic(pa: f64, pb: f64) -> f64 {
    let (a, b) = (pa * pa, pb * pb);
    if a == 0.0 { 0.0 } else { a / (a + b) }
}

impl<'a> PathTracer<'a> {
    /// The path tracer of `scene`.
    pub fn new(scene: &'a Scene, max_depth: Option<u32>, seed: u64) -> PathTracer<'a> {
        PathTracer {
            scene,
            lights: LightSampler::new(scene),
            max_depth,
            seed,
            nee: true,
        }
    }

    /// The random stream of sample `sample` of pixel `(px, py)`.
    pub fn stream(&self, px: usize, py: usize, sample: usize) -> Rng {
        let pixel = (py * self.scene.camera.width() as usize + px) as u64;
        rng::stream(self.seed, (pixel << 24) | sample as u64)
    }

    /// One radiance estimate for pixel `(px, py)` (a uniform point in the pixel, box filter)
    /// from its stream number `sample`; `rays` counts the rays traced.
    pub fn pixel_sample(&self, px: usize, py: usize, sample: usize, rays: &mut u64) -> DVec3 {
        let mut rng = self.stream(px, py, sample);
        let u = px as f64 + uniform(&mut rng);
        let v = py as f64 + uniform(&mut rng);
        let ray = self.scene.camera.generate_ray(u, v);
        self.li(ray, &mut rng, rays)
    }

    // ANCHOR: li
    /// The radiance arriving along `ray` (unit direction), estimated with one path.
    pub fn li(&self, mut ray: Ray, rng: &mut Rng, rays: &mut u64) -> DVec3 {
        let scene = self.scene;
        let mut radiance = DVec3::ZERO;
        let mut beta = DVec3::ONE;
        let mut depth = 0u32;
        // The previous bounce: was it specular, and its BSDF density (solid angle).
        let mut specular_bounce = true;
        let mut pdf_bsdf = 0.0;
        loop {
            *rays += 1;
            let Some(hit) = scene.intersect(&ray, f64::INFINITY) else {
                break;
            };
            let triangle = scene.triangle(&hit);
            let material = scene.material(triangle);
            let p = ray.at(hit.t);
            let n = triangle.normal();
            let wo = -ray.direction;
            // 1. Light found by the previous bounce, MIS-weighted against light sampling.
            let le = emitted(material, n, wo);
            if le != DVec3::ZERO {
                let weight = if specular_bounce || !self.nee {
                    1.0
                } else {
                    let pdf_light = area_to_solid_angle(self.lights.pdf_area(), ray.origin, p, n);
                    power_heuristic(pdf_bsdf, pdf_light)
                };
                radiance += beta * le * weight;
            }
            if self.max_depth.is_some_and(|m| depth >= m) {
                break;
            }
            let surface = &material.surface;
            // 2. Next-event estimation: a point on a light, MIS-weighted against the BSDF.
            if self.nee && !bsdf::is_specular(surface) {
                let ls = self
                    .lights
                    .sample(scene, [uniform(rng), uniform(rng), uniform(rng)]);
                let to_light = ls.p - p;
                let dist = to_light.length();
                let wi = to_light / dist;
                let f = bsdf::f(surface, wo, wi, n);
                let le = if ls.n.dot(-wi) > 0.0 {
                    ls.le
                } else {
                    DVec3::ZERO
                };
                if f != DVec3::ZERO && le != DVec3::ZERO {
                    let origin = offset_origin(p, n, wi);
                    *rays += 1;
                    // Unnormalised direction: t = 1 is the light point; stop just short.
                    let shadow = Ray::new(origin, ls.p - origin);
                    if !scene.occluded(&shadow, 1.0 - 1e-6) {
                        let pdf_light = area_to_solid_angle(ls.pdf_area, p, ls.p, ls.n);
                        let weight = power_heuristic(pdf_light, bsdf::pdf(surface, wo, wi, n));
                        radiance += beta * f * le * (wi.dot(n).abs() * weight / pdf_light);
                    }
                }
            }
            // 3. The next direction from the BSDF.
            let Some(bs) = bsdf::sample_f(surface, wo, n, [uniform(rng), uniform(rng)]) else {
                break;
            };
            if bs.pdf <= 0.0 || bs.f == DVec3::ZERO {
                break;
            }
            beta *= bs.f * (bs.wi.dot(n).abs() / bs.pdf);
            specular_bounce = bs.specular;
            pdf_bsdf = bs.pdf;
            ray = Ray::new(offset_origin(p, n, bs.wi), bs.wi);
            depth += 1;
            // 4. Russian roulette (only for unbounded paths).
            if self.max_depth.is_none() && depth >= ROULETTE_START {
                let q = beta.max_element().min(1.0);
                if uniform(rng) >= q {
                    break;
                }
                beta /= q;
            }
        }
        radiance
    }
    // ANCHOR_END: li
}

/// A finished (or interrupted) render.
#[derive(Clone, Debug)]
pub struct Render {
    /// The image: per pixel the mean of the samples its row got.
    pub film: Film,
    /// Rays traced (camera, bounce and shadow rays).
    pub rays: u64,
    /// Samples taken, over all pixels.
    pub samples: u64,
    /// False if the cancel flag stopped the render early.
    pub complete: bool,
}

/// Renders `scene` with `spp` samples per pixel; see [`render_path_with`].
pub fn render_path(
    scene: &Scene,
    spp: usize,
    max_depth: Option<u32>,
    seed: u64,
    progress: &(dyn Fn(u64) + Sync),
) -> Film {
    render_path_with(
        scene,
        spp,
        max_depth,
        seed,
        progress,
        &AtomicBool::new(false),
    )
    .film
}

// ANCHOR: render_path
/// Renders `scene` with `spp` samples per pixel, paths of at most `max_depth` bounces
/// (`None`: unbounded), in parallel over rows. `progress` is called with the number of
/// samples done after each row of each pass. If `cancel` becomes true, the rows not yet
/// started are skipped and each pixel is the mean of the samples its row got (zero if none).
///
/// # Panics
/// If the camera's image is larger than [`film::MAX_SIDE`](crate::film::MAX_SIDE) on a
/// side (callers taking sizes from users check first, as chapter 5's `load_scene` does).
pub fn render_path_with(
    scene: &Scene,
    spp: usize,
    max_depth: Option<u32>,
    seed: u64,
    progress: &(dyn Fn(u64) + Sync),
    cancel: &AtomicBool,
) -> Render {
    let tracer = PathTracer::new(scene, max_depth, seed);
    let (w, h) = (
        scene.camera.width() as usize,
        scene.camera.height() as usize,
    );
    let mut rows: Vec<(Vec<DVec3>, u64)> = vec![(vec![DVec3::ZERO; w], 0); h];
    let rays = AtomicU64::new(0);
    let mut complete = true;
    for sample in 0..spp {
        if cancel.load(Ordering::Relaxed) {
            complete = false;
            break;
        }
        rows.par_iter_mut()
            .enumerate()
            .for_each(|(py, (row, count))| {
                if cancel.load(Ordering::Relaxed) {
                    return;
                }
                let mut local = 0u64;
                for (px, sum) in row.iter_mut().enumerate() {
                    *sum += tracer.pixel_sample(px, py, sample, &mut local);
                }
                *count += 1;
                rays.fetch_add(local, Ordering::Relaxed);
                progress(w as u64);
            });
    }
    complete &= rows.iter().all(|(_, c)| *c == spp as u64);
    let samples = rows.iter().map(|(_, c)| c * w as u64).sum();
    let film = Film::from_fn(w, h, |x, y| {
        let (row, count) = &rows[y];
        let mean = row[x] / (*count).max(1) as f64;
        mean.to_array()
    })
    .expect("the camera's size is a valid film size");
    Render {
        film,
        rays: rays.into_inner(),
        samples,
        complete,
    }
}
// ANCHOR_END: render_path
