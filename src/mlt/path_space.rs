//! Path space as Metropolis light transport walks it: a whole light path as one state
//! ([`LightPath`]), its contribution f(x), and the ratio f / p for every way a part of it can
//! be regenerated ([`Generation`]).
//!
//! Specular vertices stay in the state space by leaving their deltas out of f and of every
//! density alike; mutations work with the measure-free ratio f / p ([`PathSpace::ratio`]).
//! Book: chapter 5, *The state, the target and the image* and *Specular vertices*.

use std::f64::consts::PI;

use glam::DVec3;

use crate::film::luminance;
use crate::render::bsdf::{self, fresnel_dielectric};
use crate::render::geometry::ray::{Ray, offset_origin};
use crate::render::integrators::bdpt::{camera_pdf_dir, light_pdf_dir};
use crate::render::light::{LightSampler, emitted};
use crate::render::material::Surface;
use crate::render::scene::Scene;
use crate::render::vertex::{Vertex, VertexKind, geometry_term};
use crate::render::walk;
use crate::rng::{Rng, uniform};

/// The largest number of vertices a path may have when no `max_depth` is given: 62
/// bounces. Paths longer than this carry less than 1e-9 of the Cornell box's light.
pub const MAX_VERTICES: usize = 64;

/// A full light path, the state of an MLT chain. Cloning keeps the vertex buffer's capacity,
/// so a chain's proposal buffer (a clone of its start) never grows once the start reserved
/// room for the longest path.
#[derive(Debug, Default, PartialEq)]
pub struct LightPath {
    /// The vertices `x0` (the pinhole) to `xk` (on a light).
    pub vertices: Vec<Vertex>,
    /// The image point `(u, v)` in pixels where `x0 → x1` crosses the image.
    pub image: (f64, f64),
    /// The measurement contribution `f(x)` (camera convention; zero if the path carries
    /// no light).
    pub f: DVec3,
    /// `lum(f)`, the chain's target.
    pub lum: f64,
}

impl Clone for LightPath {
    fn clone(&self) -> Self {
        let mut vertices = Vec::with_capacity(self.vertices.capacity());
        vertices.extend_from_slice(&self.vertices);
        LightPath {
            vertices,
            image: self.image,
            f: self.f,
            lum: self.lum,
        }
    }
}

impl LightPath {
    /// The number of edges `k`.
    pub fn edges(&self) -> usize {
        self.vertices.len().saturating_sub(1)
    }

    /// Marks the path as carrying no light (a failed proposal).
    pub fn set_zero(&mut self) {
        self.f = DVec3::ZERO;
        self.lum = 0.0;
    }
}

/// How each specular vertex's lobe enters a weight.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lobes {
    /// The lobe was chosen at random as [`bsdf::sample_f`] chooses it: the weight is the
    /// lobe's value over its probability.
    Sampled,
    /// The lobe was fixed in advance (a perturbation follows the old path's lobes): the
    /// weight is the lobe's value.
    Forced,
}

/// Which vertices of a path were kept and which were regenerated from which side (see the
/// module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Generation {
    /// Last vertex kept on the camera side.
    pub l: usize,
    /// Last vertex sampled from the camera side (`l ≤ c`).
    pub c: usize,
    /// First vertex kept on the light side (`c < m ≤ k + 1`).
    pub m: usize,
    /// How specular lobes were chosen.
    pub lobes: Lobes,
}

/// The scene and the samplers every path-space computation needs.
#[derive(Clone, Debug)]
pub struct PathSpace<'a> {
    /// The scene (its camera included).
    pub scene: &'a Scene,
    /// Points on the lights.
    pub lights: LightSampler,
    /// The largest number of vertices of a path.
    pub max_vertices: usize,
}

/// The lobe of a specular vertex that sends `wo` to `wi`: reflection if both are on one side.
fn reflects(wo: DVec3, wi: DVec3, n: DVec3) -> bool {
    wo.dot(n) * wi.dot(n) > 0.0
}

/// A specular vertex's lobe value `D` for the pair `(wo, wi)` (the delta left out) and the
/// probability with which [`bsdf::sample_f`] picks that lobe when sampling from `wo`.
fn specular_lobe(surface: &Surface, wo: DVec3, wi: DVec3, n: DVec3) -> (DVec3, f64) {
    let reflect = reflects(wo, wi, n);
    match surface {
        Surface::Mirror { reflectance } if reflect => (DVec3::from(*reflectance), 1.0),
        Surface::Dielectric { eta } => {
            let r = fresnel_dielectric(wo.dot(n), *eta);
            if reflect {
                (DVec3::splat(r), r)
            } else {
                (DVec3::splat(1.0 - r), 1.0 - r)
            }
        }
        _ => (DVec3::ZERO, 0.0),
    }
}

impl<'a> PathSpace<'a> {
    /// The path space of `scene` with paths of at most `max_depth` bounces (`None`:
    /// [`MAX_VERTICES`] vertices).
    pub fn new(scene: &'a Scene, max_depth: Option<u32>) -> PathSpace<'a> {
        PathSpace {
            scene,
            lights: LightSampler::new(scene),
            max_vertices: max_depth.map_or(MAX_VERTICES, |d| (d as usize + 2).min(MAX_VERTICES)),
        }
    }

    fn surface(&self, v: &Vertex) -> Option<&'a Surface> {
        v.material
            .map(|m| &self.scene.materials[m as usize].surface)
    }

    /// `Le` leaving the light vertex `x[k]` towards `x[k-1]`; zero if `x[k]` does not emit.
    fn le(&self, x: &[Vertex]) -> DVec3 {
        let k = x.len() - 1;
        match x[k].material {
            Some(m) => emitted(
                &self.scene.materials[m as usize],
                x[k].n_geo,
                dir(&x[k], &x[k - 1]),
            ),
            None => DVec3::ZERO,
        }
    }

    /// The factor of vertex `j` in `f`: `We` at the camera, `Le` at the light, the BSDF (or,
    /// at a specular vertex, its lobe value) elsewhere.
    fn vertex_factor(&self, x: &[Vertex], j: usize) -> DVec3 {
        let k = x.len() - 1;
        if j == 0 {
            return DVec3::splat(camera_pdf_dir(&self.scene.camera, dir(&x[0], &x[1])));
        }
        if j == k {
            return self.le(x);
        }
        let Some(s) = self.surface(&x[j]) else {
            return DVec3::ZERO;
        };
        let (wo, wi) = (dir(&x[j], &x[j - 1]), dir(&x[j], &x[j + 1]));
        if x[j].delta {
            specular_lobe(s, wo, wi, x[j].n_geo).0
        } else {
            bsdf::f(s, wo, wi, x[j].n_geo)
        }
    }

    // ANCHOR: contribution
    /// The measurement contribution `f(x) = We G fs G … fs G Le` of the path `x` (camera
    /// convention: a specular vertex consumes the geometry term of the edge towards the
    /// light). Visibility is not tested. Zero for paths of fewer than two vertices.
    pub fn contribution(&self, x: &[Vertex]) -> DVec3 {
        if x.len() < 2 {
            return DVec3::ZERO;
        }
        let k = x.len() - 1;
        let mut f = self.vertex_factor(x, k);
        for j in 0..k {
            f *= self.vertex_factor(x, j);
            if !x[j].delta {
                f *= geometry_term(&x[j], &x[j + 1]);
            }
        }
        f
    }
    // ANCHOR_END: contribution

    /// The weight `fs |cos| / pdf` of sampling `x[j+1]` from `x[j]` by a walk from the
    /// camera (the camera draws a uniform image point: weight one). `None` if that sampling
    /// could not have produced `x[j+1]`.
    fn eye_step(&self, x: &[Vertex], j: usize, lobes: Lobes) -> Option<DVec3> {
        let wi = dir(&x[j], &x[j + 1]);
        if j == 0 {
            return (camera_pdf_dir(&self.scene.camera, wi) > 0.0).then_some(DVec3::ONE);
        }
        let s = self.surface(&x[j])?;
        let n = x[j].n_geo;
        let wo = dir(&x[j], &x[j - 1]);
        step_weight(s, x[j].delta, wo, wi, n, lobes, wi)
    }

    /// The weight of sampling `x[j-1]` from `x[j]` by a walk from the light (`x[k]` emits
    /// cosine-weighted: weight `π Le`). `None` if that sampling could not have produced it.
    fn light_step(&self, x: &[Vertex], j: usize, lobes: Lobes) -> Option<DVec3> {
        let k = x.len() - 1;
        let w = dir(&x[j], &x[j - 1]);
        if j == k {
            let le = self.le(x);
            return (light_pdf_dir(x[k].n_geo, w) > 0.0 && le != DVec3::ZERO).then_some(PI * le);
        }
        let s = self.surface(&x[j])?;
        let n = x[j].n_geo;
        let from = dir(&x[j], &x[j + 1]);
        // The BSDF in the camera convention (wo towards the camera), sampled from the light side.
        let (f, pdf) = if x[j].delta {
            let (d, p) = specular_lobe(s, from, w, n);
            (d, p)
        } else {
            (bsdf::f(s, w, from, n), bsdf::pdf(s, from, w, n))
        };
        lobe_weight(x[j].delta, f, pdf, w.dot(n).abs(), lobes)
    }

    /// The factor of the connecting edge `(c, c+1)`: both vertex factors and `G`. `None` if
    /// either end is specular (a delta cannot be hit by a connection).
    fn connection(&self, x: &[Vertex], c: usize) -> Option<DVec3> {
        if x[c].delta || x[c + 1].delta {
            return None;
        }
        let g = geometry_term(&x[c], &x[c + 1]);
        Some(self.vertex_factor(x, c) * g * self.vertex_factor(x, c + 1))
    }

    // ANCHOR: ratio
    /// The ratio `C = f(x) / p(x)` of the path `x` regenerated as `g` says: `p` is the density
    /// (in `g`'s own convention) of sampling the regenerated vertices given the kept ones,
    /// and `f` the contribution in the same convention. `None` if `g` could not have
    /// produced `x` (density zero: a connection at a specular vertex, a sample on the wrong
    /// side of a surface, a light that does not emit).
    pub fn ratio(&self, x: &[Vertex], g: Generation) -> Option<DVec3> {
        let k = x.len() - 1;
        let Generation { l, c, m, lobes } = g;
        debug_assert!(l <= c && c < m && m <= k + 1 && l < k);
        // 1. The kept camera side: its factors and geometry terms (camera convention).
        let mut r = DVec3::ONE;
        for j in 0..l {
            r *= self.vertex_factor(x, j);
            if !x[j].delta {
                r *= geometry_term(&x[j], &x[j + 1]);
            }
        }
        // 2. The vertices sampled from the camera side.
        for j in l..c {
            r *= self.eye_step(x, j, lobes)?;
        }
        // 3. The join: a connecting edge, or the camera walk ended on the light.
        if c == k {
            if x[k].kind != VertexKind::Light {
                return None;
            }
            r *= self.le(x);
        } else {
            r *= self.connection(x, c)?;
        }
        // 4. The vertices sampled from the light side; a new light point has density 1/A.
        for j in (c + 2..=m).rev() {
            if j == k + 1 {
                if x[k].kind != VertexKind::Light {
                    return None;
                }
                r /= self.lights.pdf_area();
            } else {
                r *= self.light_step(x, j, lobes)?;
            }
        }
        // 5. The kept light side (light convention: a specular vertex consumes the edge
        //    towards the camera).
        for j in m + 1..=k {
            r *= self.vertex_factor(x, j);
            if !x[j].delta {
                r *= geometry_term(&x[j - 1], &x[j]);
            }
        }
        Some(r)
    }
    // ANCHOR_END: ratio

    /// `1 / lum(C)` for the generation `g` of `x`, or zero if `g` could not have produced it:
    /// the density of `g` over the target, the term a transition density is made of.
    pub fn density_over_target(&self, x: &[Vertex], g: Generation) -> f64 {
        match self.ratio(x, g) {
            Some(c) => {
                let l = luminance(c.to_array());
                if l > 0.0 && l.is_finite() {
                    1.0 / l
                } else {
                    0.0
                }
            }
            None => 0.0,
        }
    }

    /// Sets `path.image`, `path.f` and `path.lum` from its vertices (zero if it has no
    /// image point or fewer than two vertices).
    pub fn evaluate(&self, path: &mut LightPath) {
        path.set_zero();
        let x = &path.vertices;
        if x.len() < 2 || x.len() > self.max_vertices || x[x.len() - 1].kind != VertexKind::Light {
            return;
        }
        let Some(uv) = self.scene.camera.image_point(x[1].p - x[0].p) else {
            return;
        };
        path.image = uv;
        let f = self.contribution(x);
        let lum = luminance(f.to_array());
        if lum > 0.0 && lum.is_finite() && f.is_finite() {
            path.f = f;
            path.lum = lum;
        }
    }

    /// The first vertex along `w` from `from` (a surface vertex; `None` if the ray leaves).
    pub fn trace(&self, from: &Vertex, w: DVec3) -> Option<Vertex> {
        walk::trace(self.scene, from, w, DVec3::ONE)
    }

    /// True if the segment between `a` and `b` is unblocked.
    pub fn visible(&self, a: &Vertex, b: &Vertex) -> bool {
        let w = dir(a, b);
        let origin = if a.is_on_surface() {
            offset_origin(a.p, a.n_geo, w)
        } else {
            a.p
        };
        let target = if b.is_on_surface() {
            offset_origin(b.p, b.n_geo, -w)
        } else {
            b.p
        };
        !self
            .scene
            .occluded(&Ray::new(origin, target - origin), 1.0 - 1e-6)
    }

    /// Makes the last vertex of `x` a light vertex if it lies on an emitter; false if not.
    pub fn end_on_light(&self, x: &mut [Vertex]) -> bool {
        let Some(v) = x.last_mut() else {
            return false;
        };
        let emits = v
            .material
            .is_some_and(|m| self.scene.materials[m as usize].is_emitter());
        if emits {
            v.kind = VertexKind::Light;
            v.delta = false;
        }
        emits
    }

    // ANCHOR: join_kept
    /// The shared end of the perturbations: `y`, traced up to the vertex that replaces the
    /// last of `x`'s changed ones, is joined to `x`'s kept vertices `kept` (or, if there are
    /// none, its last vertex must lie on a light) and evaluated. False if the connection is
    /// blocked, the end is not on a light, or `y` carries no light.
    pub fn join_kept(&self, y: &mut LightPath, kept: &[Vertex]) -> bool {
        match kept.first() {
            None => {
                if !self.end_on_light(&mut y.vertices) {
                    return false;
                }
            }
            Some(next) => {
                let last = y.vertices.last().expect("a traced vertex");
                if !self.visible(last, next) {
                    return false;
                }
                y.vertices.extend_from_slice(kept);
            }
        }
        self.evaluate(y);
        y.lum != 0.0
    }
    // ANCHOR_END: join_kept

    // ANCHOR: extend
    /// Appends `n` vertices to `x` by a walk from the camera side: from the pinhole a uniform
    /// image point, from a surface vertex a BSDF sample for the direction back to its
    /// predecessor. False if the walk left the scene or a sample failed.
    pub fn extend_from_camera(&self, x: &mut Vec<Vertex>, n: usize, rng: &mut Rng) -> bool {
        for _ in 0..n {
            let j = x.len() - 1;
            let w = if j == 0 {
                let cam = &self.scene.camera;
                let u = uniform(rng) * cam.width() as f64;
                let v = uniform(rng) * cam.height() as f64;
                cam.generate_ray(u, v).direction
            } else {
                let u = [uniform(rng), uniform(rng)];
                match walk::scatter(self.scene, &x[j], dir(&x[j], &x[j - 1]), u) {
                    Some(bs) => bs.wi,
                    None => return false,
                }
            };
            match self.trace(&x[j], w) {
                Some(v) => x.push(v),
                None => return false,
            }
        }
        true
    }

    /// Appends `n` vertices to `x[start..]`, a light-side subpath stored *from the light*
    /// (`x[start]` its light end), by a walk from the light side: if `x[start..]` is empty
    /// the first is a new point on a light, then a cosine-weighted emission, then BSDF
    /// samples. `beyond` is the vertex on the light side of `x[start]` if that is a kept
    /// inner vertex (the walk continues away from it), `None` if `x[start]` is on the light.
    /// Each step draws three numbers. False if the walk failed.
    pub fn extend_from_light(
        &self,
        x: &mut Vec<Vertex>,
        start: usize,
        beyond: Option<&Vertex>,
        n: usize,
        rng: &mut Rng,
    ) -> bool {
        for _ in 0..n {
            let u = [uniform(rng), uniform(rng), uniform(rng)];
            if x.len() == start {
                let ls = self.lights.sample(self.scene, u);
                x.push(Vertex::on_light(self.scene, &ls));
                continue;
            }
            let j = x.len() - 1;
            let prev = if j == start { beyond } else { Some(&x[j - 1]) };
            let u = [u[0], u[1]];
            let w = match prev {
                None => walk::emit(x[j].n_geo, u),
                Some(p) => match walk::scatter(self.scene, &x[j], dir(&x[j], p), u) {
                    Some(bs) => bs.wi,
                    None => return false,
                },
            };
            match self.trace(&x[j], w) {
                Some(v) => x.push(v),
                None => return false,
            }
        }
        true
    }
    // ANCHOR_END: extend
}

/// The weight of a walk's step at a vertex with surface `s` from `wo` to `w_next`.
fn step_weight(
    s: &Surface,
    delta: bool,
    wo: DVec3,
    wi: DVec3,
    n: DVec3,
    lobes: Lobes,
    w_next: DVec3,
) -> Option<DVec3> {
    let (f, pdf) = if delta {
        specular_lobe(s, wo, wi, n)
    } else {
        (bsdf::f(s, wo, wi, n), bsdf::pdf(s, wo, wi, n))
    };
    lobe_weight(delta, f, pdf, w_next.dot(n).abs(), lobes)
}

/// `f |cos| / pdf` for a diffuse step, `D / P` (sampled) or `D` (forced) for a specular one.
fn lobe_weight(delta: bool, f: DVec3, pdf: f64, cos: f64, lobes: Lobes) -> Option<DVec3> {
    if pdf.is_nan() || pdf <= 0.0 {
        return None;
    }
    Some(match (delta, lobes) {
        (true, Lobes::Forced) => f,
        (true, Lobes::Sampled) => f / pdf,
        (false, _) => f * (cos / pdf),
    })
}

/// The unit direction from `a` to `b`.
pub fn dir(a: &Vertex, b: &Vertex) -> DVec3 {
    (b.p - a.p).normalize_or_zero()
}
