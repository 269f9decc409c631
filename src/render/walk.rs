//! The steps every random walk through a scene is made of: from a vertex along a direction
//! to the next vertex ([`trace`]), the direction a surface vertex scatters to ([`scatter`])
//! and the one a light point emits to ([`emit`]). Bidirectional path tracing's subpaths and
//! the path-space mutations of Metropolis light transport are walks of these steps; each
//! adds only its own bookkeeping (BDPT its throughputs and densities, a mutation its number
//! of vertices). Book: chapter 5, *Sampling f from both ends*.

use glam::DVec3;

use crate::render::bsdf::{self, BsdfSample};
use crate::render::geometry::ray::{Ray, offset_origin};
use crate::render::scene::Scene;
use crate::render::vertex::Vertex;

// ANCHOR: walk_steps
/// The vertex a walk reaches from `from` along the unit direction `w`, with throughput
/// `beta` and its densities still zero; `None` if the ray leaves the scene. From a surface
/// the ray starts a hair off it, on the side `w` leaves to.
pub fn trace(scene: &Scene, from: &Vertex, w: DVec3, beta: DVec3) -> Option<Vertex> {
    let origin = if from.is_on_surface() {
        offset_origin(from.p, from.n_geo, w)
    } else {
        from.p
    };
    let ray = Ray::new(origin, w);
    let hit = scene.intersect(&ray, f64::INFINITY)?;
    Some(Vertex::at_hit(scene, &ray, &hit, beta))
}

/// The direction in which a walk leaves the surface vertex `v`, which it reached from the
/// unit direction `wo` (pointing away from `v`): a sample of `v`'s BSDF drawn from `u`.
/// `None` if `v` has no material or its BSDF draws no direction with a positive density.
pub fn scatter(scene: &Scene, v: &Vertex, wo: DVec3, u: [f64; 2]) -> Option<BsdfSample> {
    let surface = &scene.materials[v.material? as usize].surface;
    bsdf::sample_f(surface, wo, v.n_geo, u).filter(|bs| bs.pdf > 0.0)
}

/// The direction in which a light subpath leaves its light point (front normal `n`):
/// cosine-weighted on the front side, drawn from `u`.
pub fn emit(n: DVec3, u: [f64; 2]) -> DVec3 {
    let local = bsdf::cosine_hemisphere(u);
    let (t, b) = bsdf::orthonormal_basis(n);
    (local.x * t + local.y * b + local.z * n).normalize()
}
// ANCHOR_END: walk_steps
