//! Path vertices: the points of a light path, as bidirectional path tracing and Metropolis
//! light transport store them.
//!
//! Paths run from the camera (`x0`, the pinhole) to the light; a light subpath is stored
//! from its own start. Each [`Vertex`] keeps `pdf_fwd` and `pdf_rev` in area measure and the
//! subpath throughput `beta`, as in pbrt-v4. Book: chapter 5, *Paths from the camera to a
//! light* and *Densities in area measure*.

use glam::DVec3;

use crate::render::bsdf;
use crate::render::geometry::bvh::Hit;
use crate::render::geometry::ray::Ray;
use crate::render::light::LightSample;
use crate::render::scene::Scene;

/// What kind of point a vertex is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VertexKind {
    /// The camera's pinhole.
    Camera,
    /// A point on a light (the end of a camera path, the start of a light path).
    Light,
    /// A scattering point on a surface.
    Surface,
}

/// One vertex of a light transport path (see the module's conventions).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vertex {
    /// What it is.
    pub kind: VertexKind,
    /// Its position.
    pub p: DVec3,
    /// The geometric normal (the triangle's front normal); zero for the camera.
    pub n_geo: DVec3,
    /// The shading normal (equal to `n_geo` for our flat triangles); zero for the camera.
    pub n_shading: DVec3,
    /// The triangle it lies on, if any.
    pub triangle: Option<u32>,
    /// The triangle's material, if any.
    pub material: Option<u32>,
    /// True if it scatters by a delta BSDF (mirror, dielectric): no connection can end here.
    pub delta: bool,
    /// Density (area measure) of generating it from the previous vertex of its subpath.
    pub pdf_fwd: f64,
    /// Density (area measure) of generating it from the next vertex, in the other direction.
    pub pdf_rev: f64,
    /// The subpath throughput up to this vertex (RGB).
    pub beta: DVec3,
}

impl Vertex {
    /// The camera vertex at the pinhole `p`, throughput one.
    pub fn camera(p: DVec3) -> Vertex {
        Vertex {
            kind: VertexKind::Camera,
            p,
            n_geo: DVec3::ZERO,
            n_shading: DVec3::ZERO,
            triangle: None,
            material: None,
            delta: false,
            pdf_fwd: 1.0,
            pdf_rev: 0.0,
            beta: DVec3::ONE,
        }
    }

    /// The surface vertex where `ray` hits the scene (`hit`), with throughput `beta` and its
    /// densities still zero.
    pub fn at_hit(scene: &Scene, ray: &Ray, hit: &Hit, beta: DVec3) -> Vertex {
        let triangle = scene.triangle(hit);
        let material = scene.material(triangle);
        let n = triangle.normal();
        Vertex {
            kind: VertexKind::Surface,
            p: ray.at(hit.t),
            n_geo: n,
            n_shading: n,
            triangle: Some(hit.triangle),
            material: Some(triangle.material),
            delta: bsdf::is_specular(&material.surface),
            pdf_fwd: 0.0,
            pdf_rev: 0.0,
            beta,
        }
    }

    /// The light vertex at the point `ls` drew on a light, with throughput one and its
    /// densities still zero.
    pub fn on_light(scene: &Scene, ls: &LightSample) -> Vertex {
        Vertex {
            kind: VertexKind::Light,
            p: ls.p,
            n_geo: ls.n,
            n_shading: ls.n,
            triangle: Some(ls.triangle),
            material: Some(scene.bvh.triangles()[ls.triangle as usize].material),
            delta: false,
            pdf_fwd: 0.0,
            pdf_rev: 0.0,
            beta: DVec3::ONE,
        }
    }

    /// True if it lies on a surface (surface or light vertices), so that cosines apply.
    pub fn is_on_surface(&self) -> bool {
        self.n_geo != DVec3::ZERO
    }

    // ANCHOR: convert_density
    /// Converts a solid-angle density `pdf` of the direction from `self` to `next` into an
    /// area density at `next`: `pdf · |cos θ_next| / d²` (no cosine if `next` is not on a
    /// surface). Zero for vertices closer than [`MIN_DISTANCE_RATIO`] allows.
    pub fn convert_density(&self, pdf: f64, next: &Vertex) -> f64 {
        let d = next.p - self.p;
        let dist2 = d.length_squared();
        if too_close(self.p, next.p, dist2) {
            return 0.0;
        }
        let mut pdf = pdf / dist2;
        if next.is_on_surface() {
            pdf *= next.n_geo.dot(d).abs() / dist2.sqrt();
        }
        pdf
    }
    // ANCHOR_END: convert_density
}

/// Two vertices closer than this times `1 + |largest coordinate|` are treated as one point:
/// they are a hair apart only through rounding (a path bouncing into a corner), their
/// connection has no meaningful direction and `1 / d²` would overflow.
pub const MIN_DISTANCE_RATIO: f64 = 1e-9;

fn too_close(a: DVec3, b: DVec3, dist2: f64) -> bool {
    let scale = MIN_DISTANCE_RATIO * (1.0 + a.abs().max_element().max(b.abs().max_element()));
    dist2.is_nan() || dist2 <= scale * scale
}

// ANCHOR: geometry_term
/// The geometry term `G(a, b) = |cos θ_a| |cos θ_b| / |a - b|²` (cosines only at vertices on
/// surfaces); visibility is not tested. **Rule:** vertices closer than
/// [`MIN_DISTANCE_RATIO`] (relative to the coordinates' size) give `G = 0`: such a connection
/// is dropped rather than allowed to be infinite. The energy lost is that of paths through
/// a ball of radius ~1e-9 scene units, far below any image's noise.
pub fn geometry_term(a: &Vertex, b: &Vertex) -> f64 {
    let d = b.p - a.p;
    let dist2 = d.length_squared();
    if too_close(a.p, b.p, dist2) {
        return 0.0;
    }
    let w = d / dist2.sqrt();
    let mut g = 1.0 / dist2;
    if a.is_on_surface() {
        g *= a.n_geo.dot(w).abs();
    }
    if b.is_on_surface() {
        g *= b.n_geo.dot(w).abs();
    }
    g
}
// ANCHOR_END: geometry_term

#[cfg(test)]
mod tests {
    use super::*;

    fn surface(p: DVec3, n: DVec3) -> Vertex {
        Vertex {
            kind: VertexKind::Surface,
            n_geo: n,
            n_shading: n,
            triangle: Some(0),
            material: Some(0),
            ..Vertex::camera(p)
        }
    }

    #[test]
    fn geometry_term_matches_the_formula() {
        let a = surface(DVec3::ZERO, DVec3::Y);
        let b = surface(DVec3::new(0.0, 2.0, 2.0), DVec3::NEG_Z);
        // d = 2√2, cos_a = cos_b = 1/√2: G = (1/2) / 8.
        assert!((geometry_term(&a, &b) - 1.0 / 16.0).abs() < 1e-15);
        assert_eq!(geometry_term(&a, &b), geometry_term(&b, &a));
        let c = Vertex::camera(DVec3::new(0.0, 2.0, 2.0));
        assert!((geometry_term(&a, &c) - (0.5f64.sqrt() / 8.0)).abs() < 1e-15);
        // The area density from a solid-angle density: pdf cos_b / d².
        let pdf = a.convert_density(1.0, &b);
        assert!((pdf - 0.5f64.sqrt() / 8.0).abs() < 1e-15);
    }

    #[test]
    fn vertices_a_hair_apart_give_a_finite_geometry_term() {
        let p = DVec3::new(0.3, -1.0, 0.7);
        let a = surface(p, DVec3::Y);
        let b = surface(p + DVec3::new(1e-12, 0.0, 0.0), DVec3::X);
        let g = geometry_term(&a, &b);
        assert!(g.is_finite());
        assert_eq!(g, 0.0);
        assert_eq!(a.convert_density(1.0, &b), 0.0);
        assert_eq!(geometry_term(&a, &a), 0.0);
        // Just above the threshold the formula is used again.
        let c = surface(p + DVec3::new(0.0, 1e-6, 0.0), DVec3::NEG_Y);
        assert!((geometry_term(&a, &c) - 1e12).abs() < 1e3);
    }
}
