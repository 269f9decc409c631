//! Bidirectional path tracing (BDPT): paths built from both ends and joined, every way of
//! building them weighted by multiple importance sampling.
//!
//! A camera subpath and a light subpath ([`generate_camera_subpath`],
//! [`generate_light_subpath`]) are joined by every strategy (s, t) ([`connect`]), weighted by
//! the power heuristic through pbrt-v4's ratio walk ([`mis_weight`]); light tracing (t = 1)
//! splats. Vertices follow [`crate::render::vertex`]; the pinhole's importance gives camera
//! paths throughput one. A sample's first numbers (the point in the pixel and the camera's
//! first direction; the light, the point on it and the direction from it) are stratified
//! over the pixel's samples as the path tracer's are ([`PixelSampler`]).
//! Book: chapter 5, *Sampling f from both ends*.

use std::f64::consts::PI;
use std::sync::atomic::AtomicBool;

use glam::DVec3;

use crate::film::Film;
use crate::render::bsdf;
use crate::render::geometry::camera::Camera;
use crate::render::geometry::ray::{Ray, offset_origin};
use crate::render::integrators::image_render::{self, PixelIntegrator};
use crate::render::integrators::roulette;
use crate::render::light::{LightSampler, emitted, sends_light};
use crate::render::material::Material;
use crate::render::sampler::{PixelSampler, pixel_key};
use crate::render::scene::Scene;
use crate::render::vertex::{Vertex, VertexKind, geometry_term};
use crate::render::walk;
use crate::rng::{self, Rng, Sampler};

/// The density (solid angle) with which the pinhole draws the unit direction `w` through a
/// uniform point of its whole image, and equally its importance `We(w)`: `1 / (A cos³θ)`;
/// zero for directions that miss the image.
pub fn camera_pdf_dir(camera: &Camera, w: DVec3) -> f64 {
    let cos = w.dot(camera.forward());
    if cos <= 0.0 || camera.image_point(w).is_none() {
        return 0.0;
    }
    1.0 / (camera.image_plane_area() * cos * cos * cos)
}

/// The density (solid angle) with which a light at a point with front normal `n` emits
/// towards the unit direction `w`: cosine-weighted on the front side.
pub fn light_pdf_dir(n: DVec3, w: DVec3) -> f64 {
    let cos = n.dot(w);
    if cos > 0.0 { cos / PI } else { 0.0 }
}

/// The unit direction from `a` to `b` (zero if they coincide).
fn direction(a: &Vertex, b: &Vertex) -> DVec3 {
    (b.p - a.p).normalize_or_zero()
}

/// The material of a vertex's triangle (surface and light vertices have one).
fn material_of<'s>(scene: &'s Scene, v: &Vertex) -> Option<&'s Material> {
    v.material.map(|m| &scene.materials[m as usize])
}

// ANCHOR: random_walk
/// Extends `path` by a random walk that leaves its last vertex along the unit direction `w`,
/// chosen with solid-angle density `pdf_dir`, with throughput `beta` after that choice. The
/// walk goes on until it leaves the scene, a scattering fails, Russian roulette ends it
/// (`max_vertices = None`, [`roulette`]) or the path has `max_vertices` vertices. Each new
/// vertex gets its `pdf_fwd`; as each next direction is drawn, the vertex before gets its
/// `pdf_rev`. Each bounce draws two numbers from `sampler` for its direction and, once
/// Russian roulette starts, one more for it.
fn random_walk(
    scene: &Scene,
    mut w: DVec3,
    mut beta: DVec3,
    mut pdf_dir: f64,
    max_vertices: Option<usize>,
    sampler: &mut impl Sampler,
    path: &mut Vec<Vertex>,
) {
    let mut bounces = 0u32;
    loop {
        if max_vertices.is_some_and(|m| path.len() >= m) {
            break;
        }
        // 1. The next vertex, its forward density converted to area.
        let prev = path[path.len() - 1];
        let Some(mut v) = walk::trace(scene, &prev, w, beta) else {
            break;
        };
        v.pdf_fwd = prev.convert_density(pdf_dir, &v);
        path.push(v);
        if max_vertices.is_some_and(|m| path.len() >= m) {
            break;
        }
        // 2. The next direction from the BSDF; the reverse density goes to the vertex before.
        let wo = -w;
        let Some(bs) = walk::scatter(scene, &v, wo, sampler.next_2d()) else {
            break;
        };
        if bs.f == DVec3::ZERO {
            break;
        }
        let n = v.n_geo;
        beta *= bs.f * (bs.wi.dot(n).abs() / bs.pdf);
        let (fwd, rev) = match material_of(scene, &v) {
            Some(m) if !bs.specular => (bs.pdf, bsdf::pdf(&m.surface, bs.wi, wo, n)),
            _ => (0.0, 0.0),
        };
        let k = path.len();
        path[k - 2].pdf_rev = v.convert_density(rev, &prev);
        pdf_dir = fwd;
        w = bs.wi;
        bounces += 1;
        // 3. Russian roulette for unbounded paths.
        if max_vertices.is_none() && !roulette::survives(&mut beta, bounces, sampler) {
            break;
        }
    }
}
// ANCHOR_END: random_walk

/// Fills `path` (cleared first; its allocation is reused) with a camera subpath through the
/// image point `(u, v)`: the pinhole, then at most `max_depth + 1` scene vertices
/// (`None`: unbounded, Russian roulette). Returns its length.
pub fn generate_camera_subpath(
    scene: &Scene,
    camera: &Camera,
    (u, v): (f64, f64),
    max_depth: Option<u32>,
    sampler: &mut impl Sampler,
    path: &mut Vec<Vertex>,
) -> usize {
    path.clear();
    let max_vertices = max_depth.map(|d| d as usize + 2);
    if let Some(m) = max_vertices {
        // Room for the whole walk, unless a huge bound makes that a waste
        path.reserve(m.min(256));
    }
    let w = camera.generate_ray(u, v).direction;
    path.push(Vertex::camera(camera.origin()));
    let pdf_dir = camera_pdf_dir(camera, w);
    random_walk(scene, w, DVec3::ONE, pdf_dir, max_vertices, sampler, path);
    path.len()
}

/// Fills `path` (cleared first; its allocation is reused) with a light subpath: a point on
/// a light, then at most `max_depth` scene vertices (`None`: unbounded, Russian roulette).
/// Returns its length.
pub fn generate_light_subpath(
    scene: &Scene,
    lights: &LightSampler,
    max_depth: Option<u32>,
    sampler: &mut impl Sampler,
    path: &mut Vec<Vertex>,
) -> usize {
    path.clear();
    let max_vertices = max_depth.map(|d| d as usize + 1);
    if let Some(m) = max_vertices {
        // Room for the whole walk, unless a huge bound makes that a waste
        path.reserve(m.min(256));
    }
    // 1. A light, and a point on it: throughput Le / pdf_A.
    let pick = sampler.next_1d();
    let [u, v] = sampler.next_2d();
    let ls = lights.sample(scene, [pick, u, v]);
    let y0 = Vertex {
        pdf_fwd: ls.pdf_area,
        beta: ls.le / ls.pdf_area,
        ..Vertex::on_light(scene, &ls)
    };
    path.push(y0);
    // 2. A cosine-weighted direction on its front side: throughput × cos / pdf = π.
    let w = walk::emit(ls.n, sampler.next_2d());
    let pdf_dir = light_pdf_dir(ls.n, w);
    if pdf_dir <= 0.0 {
        return path.len();
    }
    let beta = y0.beta * (w.dot(ls.n) / pdf_dir);
    random_walk(scene, w, beta, pdf_dir, max_vertices, sampler, path);
    path.len()
}

/// The scattering factor at `v` for light passing between the unit direction `to_a` and the
/// vertex `b` in the unit direction `to_b` (both away from `v`): the BSDF at a surface, the
/// one-sided emission profile at a light vertex (1 if `b` is lit by it as next-event
/// estimation decides, [`sends_light`]; 0 otherwise: its radiance is in its throughput), 1
/// at the camera (its importance is applied by the caller).
fn scatter(scene: &Scene, v: &Vertex, to_a: DVec3, to_b: DVec3, b: &Vertex) -> DVec3 {
    match v.kind {
        VertexKind::Camera => DVec3::ONE,
        VertexKind::Light => {
            if sends_light(v.p, v.n_geo, b.p) {
                DVec3::ONE
            } else {
                DVec3::ZERO
            }
        }
        VertexKind::Surface => match material_of(scene, v) {
            Some(m) => bsdf::f(&m.surface, to_a, to_b, v.n_geo),
            None => DVec3::ZERO,
        },
    }
}

/// The solid-angle density with which `v` would send a walk towards `to_next`, having been
/// reached from `to_prev` (unit directions away from `v`; `None` if `v` starts its subpath).
fn pdf_dir_at(
    camera: &Camera,
    scene: &Scene,
    v: &Vertex,
    to_prev: Option<DVec3>,
    to_next: DVec3,
) -> f64 {
    match (v.kind, to_prev) {
        (VertexKind::Camera, _) => camera_pdf_dir(camera, to_next),
        (VertexKind::Light, None) => light_pdf_dir(v.n_geo, to_next),
        (_, None) => 0.0,
        (_, Some(wo)) => match material_of(scene, v) {
            Some(m) if !v.delta => bsdf::pdf(&m.surface, wo, to_next, v.n_geo),
            _ => 0.0,
        },
    }
}

/// The number of vertices of `path` before its first one on a specular surface (a mirror,
/// a dielectric): its length if it has none. A strategy `(s, t)` makes a path with a
/// specular vertex if and only if `t` is more than this for the camera subpath or `s` for
/// the light subpath; every strategy of one path agrees.
pub fn first_specular(scene: &Scene, path: &[Vertex]) -> usize {
    path.iter()
        .position(|v| material_of(scene, v).is_some_and(|m| bsdf::is_specular(&m.surface)))
        .unwrap_or(path.len())
}

/// An unweighted contribution of one strategy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contribution {
    /// The path's contribution `f / p` (RGB), visibility included.
    pub l: DVec3,
    /// For light tracing (`t = 1`), the image point it lands on; `None` for the sample's own
    /// pixel.
    pub image_point: Option<(f64, f64)>,
}

// ANCHOR: connect
/// The unweighted contribution of strategy `(s, t)` = (`light.len()`, `camera.len()`):
/// the camera prefix `camera` (starting at the pinhole, `t ≥ 1`) joined to the light prefix
/// `light`. `None` if it is zero (no light reached, blocked, a delta end, off the image).
pub fn connect(
    scene: &Scene,
    cam: &Camera,
    camera: &[Vertex],
    light: &[Vertex],
) -> Option<Contribution> {
    let (s, t) = (light.len(), camera.len());
    if t == 0 {
        return None;
    }
    let z = &camera[t - 1];
    if s == 0 {
        // The camera subpath ends on a light.
        if t < 2 {
            return None;
        }
        let m = material_of(scene, z)?;
        let le = emitted(m, z.n_geo, direction(z, &camera[t - 2]));
        let l = z.beta * le;
        return (l != DVec3::ZERO).then_some(Contribution {
            l,
            image_point: None,
        });
    }
    let y = &light[s - 1];
    if z.delta || y.delta {
        return None;
    }
    let zy = direction(z, y);
    let (fz, image_point) = if t == 1 {
        let uv = cam.image_point(y.p - z.p)?;
        (DVec3::splat(camera_pdf_dir(cam, zy)), Some(uv))
    } else {
        (scatter(scene, z, direction(z, &camera[t - 2]), zy, y), None)
    };
    let to_y_prev = if s >= 2 {
        direction(y, &light[s - 2])
    } else {
        DVec3::ZERO
    };
    let fy = scatter(scene, y, to_y_prev, -zy, z);
    let l = z.beta * fz * geometry_term(z, y) * fy * y.beta;
    if l == DVec3::ZERO || !l.is_finite() {
        return None;
    }
    // Visibility, as the path tracer's shadow rays test it.
    let origin = offset_origin(z.p, z.n_geo, zy);
    let target = offset_origin(y.p, y.n_geo, -zy);
    if scene.occluded(&Ray::new(origin, target - origin), 1.0 - 1e-6) {
        return None;
    }
    Some(Contribution { l, image_point })
}
// ANCHOR_END: connect

/// Counts a zero density as one in the ratio walk (densities through delta vertices).
fn remap0(p: f64) -> f64 {
    if p == 0.0 { 1.0 } else { p }
}

// ANCHOR: mis_weight
/// The power-heuristic weight of strategy `(s, t)` = (`light.len()`, `camera.len()`) for
/// the full path it makes. The reverse densities of the two connecting vertices and of
/// their predecessors depend on the connection and are recomputed here; all others are read
/// from the subpaths. `lights` gives the density of light points (for `s = 0`).
pub fn mis_weight(
    scene: &Scene,
    lights: &LightSampler,
    cam: &Camera,
    camera: &[Vertex],
    light: &[Vertex],
) -> f64 {
    let (s, t) = (light.len(), camera.len());
    // 1. The four connection-dependent reverse densities (area measure).
    let z = camera[t - 1];
    let (z_rev, mut z_prev_rev, mut y_rev, mut y_prev_rev);
    (z_prev_rev, y_rev, y_prev_rev) = (0.0, 0.0, 0.0);
    if s == 0 {
        // z is on a light: a light subpath would start there and emit towards z_{t-2}.
        z_rev = lights.pdf_area();
        if t >= 2 {
            let zp = &camera[t - 2];
            z_prev_rev = z.convert_density(light_pdf_dir(z.n_geo, direction(&z, zp)), zp);
        }
    } else {
        let y = light[s - 1];
        let y_prev = (s >= 2).then(|| direction(&y, &light[s - 2]));
        let z_prev = (t >= 2).then(|| direction(&z, &camera[t - 2]));
        let zy = direction(&z, &y);
        z_rev = y.convert_density(pdf_dir_at(cam, scene, &y, y_prev, -zy), &z);
        y_rev = z.convert_density(pdf_dir_at(cam, scene, &z, z_prev, zy), &y);
        if t >= 2 {
            let zp = &camera[t - 2];
            let d = pdf_dir_at(cam, scene, &z, Some(zy), direction(&z, zp));
            z_prev_rev = z.convert_density(d, zp);
        }
        if s >= 2 {
            let yp = &light[s - 2];
            let d = pdf_dir_at(cam, scene, &y, Some(-zy), direction(&y, yp));
            y_prev_rev = y.convert_density(d, yp);
        }
    }
    let camera_rev = |i: usize| match t - 1 - i {
        0 => z_rev,
        1 => z_prev_rev,
        _ => camera[i].pdf_rev,
    };
    let light_rev = |i: usize| match s - 1 - i {
        0 => y_rev,
        1 => y_prev_rev,
        _ => light[i].pdf_rev,
    };
    // 2. Walk towards the camera: strategies with fewer camera vertices.
    let mut sum = 0.0;
    let mut r = 1.0;
    for i in (1..t).rev() {
        r *= remap0(camera_rev(i)) / remap0(camera[i].pdf_fwd);
        if !camera[i].delta && !camera[i - 1].delta {
            sum += r * r;
        }
    }
    // 3. Walk towards the light: strategies with fewer light vertices.
    let mut r = 1.0;
    for i in (0..s).rev() {
        r *= remap0(light_rev(i)) / remap0(light[i].pdf_fwd);
        let prev_delta = i > 0 && light[i - 1].delta;
        if !light[i].delta && !prev_delta {
            sum += r * r;
        }
    }
    1.0 / (1.0 + sum)
}
// ANCHOR_END: mis_weight

/// Stratified slots of the camera subpath: the point in the pixel, the first direction.
const CAMERA_SLOTS: u32 = 2;

/// Stratified slots of the light subpath: the light, the point on it, the direction from it.
const LIGHT_SLOTS: u32 = 3;

/// Salts the light subpath's pixel key apart from the camera subpath's.
const LIGHT_KEY: u64 = 0x6c62_272e_07bb_0142;

/// Receives a strategy `(s, t)`, its unweighted contribution and its MIS weight.
pub type StrategyVisit<'v> = dyn FnMut((usize, usize), &Contribution, f64) + 'v;

/// The bidirectional path tracer for one scene.
#[derive(Clone, Debug)]
pub struct Bdpt<'a> {
    /// The scene.
    pub scene: &'a Scene,
    /// Points on its lights.
    pub lights: LightSampler,
    /// The largest number of bounces, or `None` for unbounded paths (Russian roulette).
    pub max_depth: Option<u32>,
    /// The seed of all streams.
    pub seed: u64,
}

/// The two subpaths' storage, reused from sample to sample.
#[derive(Clone, Debug, Default)]
pub struct Subpaths {
    /// The camera subpath.
    pub camera: Vec<Vertex>,
    /// The light subpath.
    pub light: Vec<Vertex>,
}

impl<'a> Bdpt<'a> {
    /// The bidirectional path tracer of `scene`.
    pub fn new(scene: &'a Scene, max_depth: Option<u32>, seed: u64) -> Bdpt<'a> {
        Bdpt {
            scene,
            lights: LightSampler::new(scene),
            max_depth,
            seed,
        }
    }

    /// The numbers of the camera subpath of sample `sample` of pixel number `pixel`
    /// (row-major): the point in the pixel and the first direction stratified over the
    /// pixel's samples ([`PixelSampler`]), then the sample's stream.
    pub fn camera_sampler(&self, pixel: u64, sample: usize) -> PixelSampler {
        let rng = rng::stream(self.seed, (pixel << 24) | sample as u64);
        let key = pixel_key(self.seed, pixel);
        PixelSampler::with_slots(key, sample as u32, CAMERA_SLOTS, rng)
    }

    /// The numbers of the light subpath of the same sample, continuing with `rng` (the
    /// camera subpath's stream, where it left it): the light, the point on it and the
    /// direction from it stratified, with scrambles of their own.
    pub fn light_sampler(&self, pixel: u64, sample: usize, rng: Rng) -> PixelSampler {
        let key = rng::mix64(pixel_key(self.seed, pixel) ^ LIGHT_KEY);
        PixelSampler::with_slots(key, sample as u32, LIGHT_SLOTS, rng)
    }

    // ANCHOR: sample
    /// One sample for pixel `(px, py)`, its number `sample` among the pixel's (its numbers
    /// from [`Bdpt::camera_sampler`] and [`Bdpt::light_sampler`]): returns the weighted sum
    /// of the strategies with `t ≥ 2` (the pixel's own estimate) and hands each weighted
    /// light-tracing contribution to `splat` with its image point.
    pub fn sample(
        &self,
        px: usize,
        py: usize,
        sample: usize,
        paths: &mut Subpaths,
        splat: &mut dyn FnMut(f64, f64, DVec3),
    ) -> DVec3 {
        let scene = self.scene;
        let cam = &scene.camera;
        let pixel = (py * cam.width() as usize + px) as u64;
        // 1. The camera subpath through a point of the pixel.
        let mut sampler = self.camera_sampler(pixel, sample);
        let [du, dv] = sampler.next_2d();
        let uv = (px as f64 + du, py as f64 + dv);
        generate_camera_subpath(
            scene,
            cam,
            uv,
            self.max_depth,
            &mut sampler,
            &mut paths.camera,
        );
        // 2. The light subpath, its stream continuing the camera subpath's.
        let mut sampler = self.light_sampler(pixel, sample, sampler.into_rng());
        generate_light_subpath(
            scene,
            &self.lights,
            self.max_depth,
            &mut sampler,
            &mut paths.light,
        );
        self.connect_all(paths, splat)
    }
    // ANCHOR_END: sample

    // ANCHOR: connect_all
    /// Joins the two subpaths of `paths` by every strategy `(s, t)` with `t ≥ 1` (within
    /// `max_depth`): returns the weighted sum of those with `t ≥ 2` (the estimate for the
    /// image point the camera subpath went through) and hands each weighted light-tracing
    /// contribution to `splat` with its image point.
    pub fn connect_all(&self, paths: &Subpaths, splat: &mut dyn FnMut(f64, f64, DVec3)) -> DVec3 {
        let mut l = DVec3::ZERO;
        self.for_each_strategy(paths, &mut |_, c, w| match c.image_point {
            Some((u, v)) => splat(u, v, c.l * w),
            None => l += c.l * w,
        });
        l
    }
    // ANCHOR_END: connect_all

    /// Hands every strategy `(s, t)` of the two subpaths with a nonzero contribution (within
    /// `max_depth`, in the order `t = 1, 2, …`, then `s = 0, 1, …`) to `visit`, with its
    /// unweighted contribution and its MIS weight.
    pub fn for_each_strategy(&self, paths: &Subpaths, visit: &mut StrategyVisit) {
        self.for_each_strategy_from(0, paths, visit);
    }

    /// As [`Bdpt::for_each_strategy`], for the strategies of depth `min_depth` (bounces) or
    /// more only: the shallower ones are neither joined nor weighted.
    pub fn for_each_strategy_from(
        &self,
        min_depth: usize,
        paths: &Subpaths,
        visit: &mut StrategyVisit,
    ) {
        let (scene, cam) = (self.scene, &self.scene.camera);
        let min_vertices = min_depth + 2;
        for t in 1..=paths.camera.len() {
            for s in 0..=paths.light.len() {
                if s + t < min_vertices || self.max_depth.is_some_and(|d| s + t > d as usize + 2) {
                    continue;
                }
                let (zs, ys) = (&paths.camera[..t], &paths.light[..s]);
                let Some(c) = connect(scene, cam, zs, ys) else {
                    continue;
                };
                visit((s, t), &c, mis_weight(scene, &self.lights, cam, zs, ys));
            }
        }
    }
}

impl PixelIntegrator for Bdpt<'_> {
    type Scratch = Subpaths;

    fn scene(&self) -> &Scene {
        self.scene
    }

    fn splats(&self) -> bool {
        true
    }

    fn evaluate_pixel_sample(
        &self,
        px: usize,
        py: usize,
        sample: usize,
        paths: &mut Subpaths,
        splats: &mut Film,
    ) -> DVec3 {
        self.sample(px, py, sample, paths, &mut |u, v, l| {
            splats.splat(u, v, l.to_array(), 1.0);
        })
    }
}

/// Renders `scene` by bidirectional path tracing with `spp` samples per pixel and paths of
/// at most `max_depth` bounces (`None`: unbounded); `progress` is called with the samples
/// done.
///
/// # Panics
/// If the camera's image is larger than [`film::MAX_SIDE`](crate::film::MAX_SIDE) on a side.
pub fn render_bdpt(
    scene: &Scene,
    spp: usize,
    max_depth: Option<u32>,
    seed: u64,
    progress: &(dyn Fn(u64) + Sync),
) -> Film {
    let bdpt = Bdpt::new(scene, max_depth, seed);
    image_render::render(&bdpt, spp, progress, &AtomicBool::new(false)).film
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::uniform;

    /// Relative closeness.
    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * a.abs().max(b.abs()).max(1e-300)
    }

    /// The Cornell box light's area (the rectangle 0.46 × 0.38 of chapter 5's scene).
    const LIGHT_AREA: f64 = 0.46 * 0.38;

    /// `|cos|` at `v` towards `w` (1 at the pinhole, which has no surface).
    fn cos_at(v: &Vertex, w: DVec3) -> f64 {
        if v.kind == VertexKind::Camera {
            1.0
        } else {
            v.n_geo.dot(w).abs()
        }
    }

    /// The area density at `b` of a Lambertian (or light) vertex `a` sampling `b`
    /// cosine-weighted, recomputed from the formula `|cos_a| / π · |cos_b| / d²`.
    fn cosine_density(a: &Vertex, b: &Vertex) -> f64 {
        let d = b.p - a.p;
        let w = d.normalize();
        cos_at(a, w) / PI * cos_at(b, w) / d.length_squared()
    }

    /// The pinhole's area density at `b`: `1 / (A cos³θ) · |cos_b| / d²`.
    fn camera_density(cam: &Camera, b: &Vertex) -> f64 {
        let d = b.p - cam.origin();
        let w = d.normalize();
        let cos = w.dot(cam.forward());
        1.0 / (cam.image_plane_area() * cos.powi(3)) * cos_at(b, w) / d.length_squared()
    }

    fn reflectance(scene: &Scene, v: &Vertex) -> DVec3 {
        match scene.materials[v.material.unwrap() as usize].surface {
            crate::render::material::Surface::Lambertian { reflectance } => {
                DVec3::from(reflectance)
            }
            _ => panic!("the Cornell box is Lambertian"),
        }
    }

    #[test]
    fn stored_densities_equal_the_recomputed_ones() {
        let scene = Scene::cornell_box([8, 8]).unwrap();
        let cam = scene.camera;
        let lights = LightSampler::new(&scene);
        let mut rng = rng::stream(11, 0);
        let (mut z, mut y) = (Vec::new(), Vec::new());
        let mut checked = [0usize; 4];
        // The walks aim from points offset by ~1e-9 off the surfaces; the formulas use the
        // vertices themselves: their directions differ by ~1e-9 / distance (relative), which
        // matters for vertices close together in a corner.
        const TOL: f64 = 1e-6;
        let tol = |a: &Vertex, b: &Vertex| TOL + 1e-7 / (a.p - b.p).length();
        for _ in 0..2000 {
            let uv = (8.0 * uniform(&mut rng), 8.0 * uniform(&mut rng));
            let nz = generate_camera_subpath(&scene, &cam, uv, Some(4), &mut rng, &mut z);
            assert!((1..=6).contains(&nz), "{nz}");
            assert_eq!(z[0].kind, VertexKind::Camera);
            if nz == 1 {
                // The ray left through the box's open front.
                continue;
            }
            assert!(close(z[1].pdf_fwd, camera_density(&cam, &z[1]), TOL));
            let mut beta = DVec3::ONE;
            for i in 1..nz {
                if i >= 2 {
                    assert!(close(
                        z[i].pdf_fwd,
                        cosine_density(&z[i - 1], &z[i]),
                        tol(&z[i - 1], &z[i])
                    ));
                    checked[0] += 1;
                }
                if i + 2 < nz {
                    assert!(close(
                        z[i].pdf_rev,
                        cosine_density(&z[i + 1], &z[i]),
                        tol(&z[i + 1], &z[i])
                    ));
                    checked[1] += 1;
                }
                // Lambertian: each bounce multiplies the throughput by the reflectance.
                assert!((z[i].beta - beta).abs().max_element() < 1e-12);
                beta *= reflectance(&scene, &z[i]);
            }
            let ny = generate_light_subpath(&scene, &lights, Some(4), &mut rng, &mut y);
            assert!((1..=5).contains(&ny), "{ny}");
            assert_eq!(y[0].kind, VertexKind::Light);
            assert!(close(y[0].pdf_fwd, 1.0 / LIGHT_AREA, TOL));
            let le = DVec3::new(18.387, 13.9873, 6.75357);
            assert!((y[0].beta - le * LIGHT_AREA).abs().max_element() < TOL);
            for i in 1..ny {
                assert!(close(
                    y[i].pdf_fwd,
                    cosine_density(&y[i - 1], &y[i]),
                    tol(&y[i - 1], &y[i])
                ));
                checked[2] += 1;
                if i + 2 < ny {
                    assert!(close(
                        y[i].pdf_rev,
                        cosine_density(&y[i + 1], &y[i]),
                        tol(&y[i + 1], &y[i])
                    ));
                    checked[3] += 1;
                }
            }
            if ny >= 3 {
                assert!(close(
                    y[0].pdf_rev,
                    cosine_density(&y[1], &y[0]),
                    tol(&y[1], &y[0])
                ));
            }
        }
        assert!(checked.iter().all(|&c| c > 500), "{checked:?}");
    }

    #[test]
    fn a_light_vertex_lights_only_what_next_event_estimation_lights() {
        // A surface point on the light's own plane, beyond its edge, facing the light (a
        // wall meeting the light's plane): the light sees it edge-on, yet the cosine's sign
        // there is rounding, positive for some pairs. The connection (s, t) = (1, 2) to it
        // must carry nothing, as the path tracer's next-event estimation gives nothing;
        // lifted just in front of the plane it is lit, just behind it it is not.
        let scene = crate::render::light::tilted_square_light();
        let cam = scene.camera;
        let lights = LightSampler::new(&scene);
        let mut rng = rng::stream(11, 0);
        let along = DVec3::new(1.0, 0.0, 0.3).normalize();
        let (mut pairs, mut rounding_front) = (0, 0);
        for _ in 0..2000 {
            let ls = lights.sample(
                &scene,
                [uniform(&mut rng), uniform(&mut rng), uniform(&mut rng)],
            );
            let y = Vertex {
                beta: ls.le / ls.pdf_area,
                ..Vertex::on_light(&scene, &ls)
            };
            for d in [2.0, 3.0, 5.0] {
                let on_plane = ls.p + d * along;
                for (h, lit) in [(0.0, false), (1e-6, true), (-1e-6, false)] {
                    let p = on_plane + h * ls.n;
                    assert_eq!(ls.lights(p), lit, "{p} from {}", ls.p);
                    let z = Vertex {
                        kind: VertexKind::Surface,
                        p,
                        n_geo: -along,
                        n_shading: -along,
                        beta: DVec3::ONE,
                        ..y
                    };
                    let camera = [Vertex::camera(p - along + 0.5 * ls.n), z];
                    let c = connect(&scene, &cam, &camera, &[y]);
                    assert_eq!(c.is_some(), lit, "{p} from {}: {c:?}", ls.p);
                    if h == 0.0 {
                        pairs += 1;
                        if ls.n.dot(p - ls.p) > 0.0 {
                            rounding_front += 1;
                        }
                    }
                }
            }
        }
        assert!(
            rounding_front > 0 && rounding_front < pairs,
            "{rounding_front} of {pairs}"
        );
    }

    #[test]
    fn a_samples_first_numbers_are_stratified_and_its_subpaths_independent() {
        let scene = Scene::cornell_box([8, 8]).unwrap();
        let bdpt = Bdpt::new(&scene, None, 3);
        // The numbers of one sample: the camera's two slots, the light's three (the
        // light's choice uses the first coordinate of its slot), then the stream's.
        let draws = |pixel: u64, s: usize| {
            let mut c = bdpt.camera_sampler(pixel, s);
            let camera = [c.next_2d(), c.next_2d()];
            let mut rest = c.clone();
            let mut l = bdpt.light_sampler(pixel, s, c.into_rng());
            let light = [[l.next_1d(), 0.5], l.next_2d(), l.next_2d()];
            (camera, light, rest.next_1d(), l.next_1d())
        };
        // Over the 64 samples of a pixel each slot puts one point in each of 8 × 8 boxes
        // (the light's choice one in each of 64 intervals); the numbers after the slots do
        // not (64 independent points fill all 64 boxes with probability 64!/64^64).
        for pixel in [0, 17, 63] {
            let mut boxes = [[false; 64]; 7];
            for s in 0..64 {
                let (camera, light, after_camera, after_light) = draws(pixel, s);
                for (k, p) in camera.iter().chain(&light).enumerate() {
                    let cell = if k == 2 {
                        (p[0] * 64.0) as usize
                    } else {
                        (p[0] * 8.0) as usize * 8 + (p[1] * 8.0) as usize
                    };
                    assert!(!boxes[k][cell], "pixel {pixel}, slot {k}, sample {s}");
                    boxes[k][cell] = true;
                }
                boxes[5][(after_camera * 64.0) as usize] = true;
                boxes[6][(after_light * 64.0) as usize] = true;
            }
            assert!(!boxes[5].iter().all(|&b| b) && !boxes[6].iter().all(|&b| b));
        }
        // Over 20,000 pixels at one sample index, the light's slots are uncorrelated with
        // the camera's (Pearson |r| sqrt(n) < 3.9 per pair, false alarm 1e-4 each): with
        // the camera's key the light's first slot would repeat the point in the pixel.
        let n = 20_000;
        let samples: Vec<_> = (0..n).map(|pixel| draws(pixel, 5)).collect();
        let correlation = |x: &dyn Fn(usize) -> f64, y: &dyn Fn(usize) -> f64| {
            let mean = |f: &dyn Fn(usize) -> f64| (0..n as usize).map(f).sum::<f64>() / n as f64;
            let (mx, my) = (mean(x), mean(y));
            let cov = mean(&|i| (x(i) - mx) * (y(i) - my));
            cov / (mean(&|i| (x(i) - mx).powi(2)) * mean(&|i| (y(i) - my).powi(2))).sqrt()
        };
        for a in 0..2 {
            for b in 0..3 {
                // (The light's choice has no second coordinate.)
                for (ca, cb) in [(0, 0), (1, 1)]
                    .into_iter()
                    .filter(|&p| b > 0 || p == (0, 0))
                {
                    let r = correlation(&|i| samples[i].0[a][ca], &|i| samples[i].1[b][cb]);
                    assert!(r.abs() * (n as f64).sqrt() < 3.9, "slots {a}, {b}: r = {r}");
                }
            }
        }
    }

    #[test]
    fn reused_subpath_storage_allocates_nothing_after_warm_up() {
        let scene = Scene::cornell_box([8, 8]).unwrap();
        let lights = LightSampler::new(&scene);
        let mut rng = rng::stream(5, 0);
        let (mut z, mut y) = (Vec::new(), Vec::new());
        generate_camera_subpath(&scene, &scene.camera, (4.0, 4.0), Some(6), &mut rng, &mut z);
        generate_light_subpath(&scene, &lights, Some(6), &mut rng, &mut y);
        let before = (z.as_ptr(), z.capacity(), y.as_ptr(), y.capacity());
        let mut longest = 0;
        for _ in 0..2000 {
            let uv = (8.0 * uniform(&mut rng), 8.0 * uniform(&mut rng));
            longest = longest.max(generate_camera_subpath(
                &scene,
                &scene.camera,
                uv,
                Some(6),
                &mut rng,
                &mut z,
            ));
            generate_light_subpath(&scene, &lights, Some(6), &mut rng, &mut y);
        }
        assert_eq!(longest, 8);
        assert_eq!(before, (z.as_ptr(), z.capacity(), y.as_ptr(), y.capacity()));
    }

    /// The densities of a full path `x0 … xk` (camera to light) with which a camera walk
    /// (`p_cam[i]`, from `x_{i-1}`) and a light walk (`p_light[i]`, from `x_{i+1}`) make each
    /// vertex, from the formulas.
    fn full_path_densities(cam: &Camera, x: &[Vertex]) -> (Vec<f64>, Vec<f64>) {
        let k = x.len() - 1;
        let mut p_cam = vec![1.0; k + 1];
        let mut p_light = vec![1.0 / LIGHT_AREA; k + 1];
        for i in 1..=k {
            p_cam[i] = if i == 1 {
                camera_density(cam, &x[1])
            } else {
                cosine_density(&x[i - 1], &x[i])
            };
        }
        for i in 0..k {
            p_light[i] = cosine_density(&x[i + 1], &x[i]);
        }
        (p_cam, p_light)
    }

    #[test]
    fn mis_weights_of_all_strategies_of_a_path_sum_to_one() {
        let scene = Scene::cornell_box([8, 8]).unwrap();
        let cam = scene.camera;
        let lights = LightSampler::new(&scene);
        let mut rng = rng::stream(21, 0);
        let (mut z, mut y) = (Vec::new(), Vec::new());
        let mut paths = 0;
        let mut lengths = [0usize; 10];
        while paths < 300 {
            let uv = (8.0 * uniform(&mut rng), 8.0 * uniform(&mut rng));
            let nz = generate_camera_subpath(&scene, &cam, uv, Some(3), &mut rng, &mut z);
            let ny = generate_light_subpath(&scene, &lights, Some(3), &mut rng, &mut y);
            // Join the whole subpaths; a joinable pair makes one full path.
            if connect(&scene, &cam, &z[..nz], &y[..ny]).is_none() {
                continue;
            }
            paths += 1;
            let x: Vec<Vertex> = z.iter().chain(y.iter().rev()).copied().collect();
            let k = x.len() - 1;
            lengths[k] += 1;
            let (p_cam, p_light) = full_path_densities(&cam, &x);
            // Each split (s, t) with the same vertices, densities set as the walks set them.
            let mut weights = Vec::new();
            let mut strategy_pdf = Vec::new();
            for t in 1..=k + 1 {
                let camera: Vec<Vertex> = (0..t)
                    .map(|i| Vertex {
                        pdf_fwd: p_cam[i],
                        pdf_rev: p_light[i],
                        ..x[i]
                    })
                    .collect();
                let light: Vec<Vertex> = (t..=k)
                    .rev()
                    .map(|i| Vertex {
                        pdf_fwd: p_light[i],
                        pdf_rev: p_cam[i],
                        ..x[i]
                    })
                    .collect();
                weights.push(mis_weight(&scene, &lights, &cam, &camera, &light));
                let p: f64 = p_cam[..t].iter().chain(&p_light[t..]).product();
                strategy_pdf.push(p);
            }
            let sum: f64 = weights.iter().sum();
            assert!((sum - 1.0).abs() < 1e-9, "{weights:?}");
            // And each is the power heuristic of the independently computed densities.
            let total: f64 = strategy_pdf.iter().map(|p| p * p).sum();
            for (w, p) in weights.iter().zip(&strategy_pdf) {
                assert!((w - p * p / total).abs() < 1e-9, "{w} vs {}", p * p / total);
            }
        }
        // Paths of several lengths were checked (2 to 8 vertices are possible).
        assert!(
            lengths.iter().filter(|&&c| c > 10).count() >= 4,
            "{lengths:?}"
        );
    }
}
