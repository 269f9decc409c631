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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{self, Sampler};
    use crate::stats::gof;

    #[test]
    fn emitted_directions_are_cosine_weighted_on_the_front_side() {
        // About a tilted normal, cos²θ and the azimuth are uniform for a cosine-weighted
        // direction (KS, fixed seed, false alarm 1e-4 each).
        let n = DVec3::new(0.3, -0.8, 0.5).normalize();
        let (t, b) = bsdf::orthonormal_basis(n);
        let mut r = rng::stream(4, 0);
        let (mut cos2, mut azimuth) = (vec![], vec![]);
        for _ in 0..20_000 {
            let w = emit(n, r.next_2d());
            assert!((w.length() - 1.0).abs() < 1e-12 && w.dot(n) > 0.0, "{w}");
            cos2.push(w.dot(n).powi(2));
            azimuth.push(w.dot(b).atan2(w.dot(t)));
        }
        let cos2 = gof::ks(&cos2, |c| c.clamp(0.0, 1.0)).unwrap();
        let pi = std::f64::consts::PI;
        let azimuth = gof::ks(&azimuth, |a| ((a + pi) / (2.0 * pi)).clamp(0.0, 1.0)).unwrap();
        assert!(cos2.p_value > 1e-4, "cos²θ: {cos2:?}");
        assert!(azimuth.p_value > 1e-4, "azimuth: {azimuth:?}");
    }

    #[test]
    fn a_trace_finds_the_camera_rays_hit_and_never_the_surface_it_leaves() {
        let scene = Scene::cornell_box([8, 8]).unwrap();
        let cam = scene.camera;
        let eye = Vertex::camera(cam.origin());
        let mut r = rng::stream(9, 0);
        let mut bounces = 0;
        for _ in 0..500 {
            let [u, v] = r.next_2d();
            let ray = cam.generate_ray(8.0 * u, 8.0 * v);
            let Some(x1) = trace(&scene, &eye, ray.direction, DVec3::ONE) else {
                assert!(scene.intersect(&ray, f64::INFINITY).is_none());
                continue;
            };
            let hit = scene.intersect(&ray, f64::INFINITY).unwrap();
            assert_eq!((x1.p, x1.triangle), (ray.at(hit.t), Some(hit.triangle)));
            assert_eq!((x1.pdf_fwd, x1.pdf_rev, x1.beta), (0.0, 0.0, DVec3::ONE));
            // Scattering from x1 and tracing on: the next vertex is a real distance away
            // (the ray does not hit x1's own triangle at t ≈ 0), and no material, no sample.
            let wo = -ray.direction;
            let Some(bs) = scatter(&scene, &x1, wo, r.next_2d()) else {
                continue;
            };
            assert!(bs.pdf > 0.0 && bs.wi.dot(x1.n_geo) * wo.dot(x1.n_geo) > 0.0);
            if let Some(x2) = trace(&scene, &x1, bs.wi, DVec3::ONE) {
                assert!((x2.p - x1.p).length() > 1e-6, "{x1:?} -> {x2:?}");
                bounces += 1;
            }
            assert!(scatter(&scene, &eye, wo, [0.5, 0.5]).is_none());
        }
        assert!(bounces > 300, "{bounces}");
    }
}
