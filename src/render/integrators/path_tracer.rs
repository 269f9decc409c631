//! Unidirectional path tracing: the reference renderer of chapter 5.
//!
//! Next-event estimation and BSDF sampling at every non-specular vertex, combined by the power
//! heuristic; Russian roulette ([`roulette`]) from the fourth vertex (or an optional maximum
//! depth). Sample s of a pixel draws its numbers from the pixel and s alone, the first ones
//! stratified over the pixel's samples ([`PixelSampler`]), so images do not depend on the
//! number of threads; the render loop is [`image_render::render`].
//! Book: chapter 5, *Sampling f with a path tracer*.

use std::sync::atomic::AtomicBool;

use glam::DVec3;

use crate::film::Film;
use crate::render::bsdf;
use crate::render::geometry::ray::{Ray, offset_origin};
use crate::render::integrators::image_render::{self, PixelIntegrator};
use crate::render::integrators::roulette;
use crate::render::light::{LightSampler, area_to_solid_angle, emitted};
use crate::render::sampler::{PixelSampler, pixel_key};
use crate::render::scene::Scene;
use crate::rng::{self, Rng, Sampler};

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
    /// The largest depth (bounces) of the paths through a specular vertex it renders
    /// (`None`: every depth). The paths with no specular vertex are rendered at every
    /// depth: with `Some(d)` a walk ends at its first specular vertex once its depth
    /// passes `d`, and the deeper specular paths are left to another estimator.
    pub specular_max_depth: Option<u32>,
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
            specular_max_depth: None,
        }
    }

    /// The random stream of sample `sample` of pixel `(px, py)`.
    pub fn stream(&self, px: usize, py: usize, sample: usize) -> Rng {
        let pixel = (py * self.scene.camera.width() as usize + px) as u64;
        rng::stream(self.seed, (pixel << 24) | sample as u64)
    }

    /// One radiance estimate for pixel `(px, py)` (a uniform point in the pixel, box filter)
    /// from its sample number `sample`: the first numbers stratified over the pixel's
    /// samples ([`PixelSampler`]), the rest from the sample's stream.
    pub fn pixel_sample(&self, px: usize, py: usize, sample: usize) -> DVec3 {
        let pixel = (py * self.scene.camera.width() as usize + px) as u64;
        let key = pixel_key(self.seed, pixel);
        let mut sampler = PixelSampler::new(key, sample as u32, self.stream(px, py, sample));
        let [du, dv] = sampler.next_2d();
        let ray = self
            .scene
            .camera
            .generate_ray(px as f64 + du, py as f64 + dv);
        self.li(ray, &mut sampler)
    }

    // ANCHOR: li
    /// The radiance arriving along `ray` (unit direction), estimated with one path.
    pub fn li(&self, mut ray: Ray, sampler: &mut impl Sampler) -> DVec3 {
        let scene = self.scene;
        let mut radiance = DVec3::ZERO;
        let mut beta = DVec3::ONE;
        let mut depth = 0u32;
        // The previous bounce: was it specular, and its BSDF density (solid angle).
        let mut specular_bounce = true;
        let mut pdf_bsdf = 0.0;
        // Has the path a specular vertex, and may a path of `depth` bounces through one count
        let mut through_specular = false;
        let counts = |through: bool, depth: u32| {
            !through || self.specular_max_depth.is_none_or(|d| depth <= d)
        };
        while let Some(hit) = scene.intersect(&ray, f64::INFINITY) {
            let triangle = scene.triangle(&hit);
            let material = scene.material(triangle);
            let p = ray.at(hit.t);
            let n = triangle.normal();
            let wo = -ray.direction;
            through_specular |= bsdf::is_specular(&material.surface);
            // 1. Light found by the previous bounce, MIS-weighted against light sampling.
            let le = emitted(material, n, wo);
            if le != DVec3::ZERO && counts(through_specular, depth) {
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
            // The deeper paths through a specular vertex are left to another estimator.
            if !counts(through_specular, depth + 1) {
                break;
            }
            let surface = &material.surface;
            // 2. Next-event estimation: a point on a light, MIS-weighted against the BSDF.
            if self.nee && !bsdf::is_specular(surface) {
                let pick = sampler.next_1d();
                let [u, v] = sampler.next_2d();
                let ls = self.lights.sample(scene, [pick, u, v]);
                let to_light = ls.p - p;
                let dist = to_light.length();
                let wi = to_light / dist;
                let f = bsdf::f(surface, wo, wi, n);
                let le = if ls.lights(p) { ls.le } else { DVec3::ZERO };
                if f != DVec3::ZERO && le != DVec3::ZERO {
                    let origin = offset_origin(p, n, wi);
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
            let Some(bs) = bsdf::sample_f(surface, wo, n, sampler.next_2d()) else {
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
            if self.max_depth.is_none() && !roulette::survives(&mut beta, depth, sampler) {
                break;
            }
        }
        radiance
    }
    // ANCHOR_END: li
}

impl PixelIntegrator for PathTracer<'_> {
    type Scratch = ();

    fn scene(&self) -> &Scene {
        self.scene
    }

    fn splats(&self) -> bool {
        false
    }

    fn evaluate_pixel_sample(
        &self,
        px: usize,
        py: usize,
        sample: usize,
        _: &mut (),
        _: &mut Film,
    ) -> DVec3 {
        self.pixel_sample(px, py, sample)
    }
}

/// Renders `scene` with `spp` samples per pixel and paths of at most `max_depth` bounces
/// (`None`: unbounded); `progress` is called with the samples done.
///
/// # Panics
/// If the camera's image is larger than [`film::MAX_SIDE`](crate::film::MAX_SIDE) on a
/// side (callers taking sizes from users check first, as chapter 5's `load_scene` does).
pub fn render_path(
    scene: &Scene,
    spp: usize,
    max_depth: Option<u32>,
    seed: u64,
    progress: &(dyn Fn(u64) + Sync),
) -> Film {
    let tracer = PathTracer::new(scene, max_depth, seed);
    image_render::render(&tracer, spp, progress, &AtomicBool::new(false)).film
}
