//! The lens subpath mutation (Veach and Guibas 1997): replace the path's eye end, up to its
//! first non-specular vertex, by a new one through a fresh image point.
//!
//! The new lens subpath is a camera walk with a uniform image point and sampled lobes,
//! joined to the kept rest of the path; its densities are that walk's. With
//! [`LensSubpath::stratified`] the image points tour the pixels (Veach's choice), which makes
//! the proposals depend on the chain's history and biases the image. Book: chapter 5, *The
//! lens subpath mutation*.

use std::sync::atomic::{AtomicU64, Ordering};

use crate::mcmc::chain::Transition;
use crate::mlt::mutations::lens::{LensPerturbation, NOT_APPLICABLE, failed, surface};
use crate::mlt::path_space::{Generation, LightPath, Lobes, PathSpace, dir};
use crate::render::bsdf;
use crate::render::vertex::Vertex;
use crate::rng::{Rng, uniform};

/// The lens subpath mutation over a scene's path space. A clone continues the pixel cycle
/// from where the original is, with its own counter (one per chain).
#[derive(Debug)]
pub struct LensSubpath<'a> {
    /// The path space.
    pub space: &'a PathSpace<'a>,
    /// True: new image points cycle through the pixels (see the module documentation);
    /// false: uniform over the image.
    pub stratified: bool,
    /// The chain's first pixel in the stratified cycle.
    offset: u64,
    /// The step through the pixels, coprime to their number.
    stride: u64,
    /// Stratified proposals made so far.
    counter: AtomicU64,
}

impl Clone for LensSubpath<'_> {
    fn clone(&self) -> Self {
        LensSubpath {
            space: self.space,
            stratified: self.stratified,
            offset: self.offset,
            stride: self.stride,
            counter: AtomicU64::new(self.counter.load(Ordering::Relaxed)),
        }
    }
}

/// Greatest common divisor.
fn gcd(mut a: u64, mut b: u64) -> u64 {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

/// A stride through `p` pixels coprime to `p`, near `p` times the golden ratio's fraction so
/// that consecutive pixels lie far apart.
fn coprime_stride(p: u64) -> u64 {
    if p <= 1 {
        return 1;
    }
    let mut s = ((p as f64 * 0.618_033_988_749_895) as u64).max(1);
    while gcd(s, p) != 1 {
        s += 1;
    }
    s % p
}

impl<'a> LensSubpath<'a> {
    /// The unstratified mutation: new image points uniform over the image.
    pub fn new(space: &'a PathSpace<'a>) -> LensSubpath<'a> {
        LensSubpath {
            stratified: false,
            ..LensSubpath::stratified(space, 0)
        }
    }

    /// The stratified mutation for a chain starting its pixel cycle at `offset` (e.g. the
    /// chain's index scaled by a large odd number).
    pub fn stratified(space: &'a PathSpace<'a>, offset: u64) -> LensSubpath<'a> {
        let cam = &space.scene.camera;
        let p = cam.width() as u64 * cam.height() as u64;
        LensSubpath {
            space,
            stratified: true,
            offset: offset % p.max(1),
            stride: coprime_stride(p),
            counter: AtomicU64::new(0),
        }
    }

    /// The image point of the next proposal: uniform, or jittered in the next pixel of the
    /// cycle.
    fn image_point(&self, rng: &mut Rng) -> (f64, f64) {
        let cam = &self.space.scene.camera;
        let (w, h) = (cam.width() as u64, cam.height() as u64);
        let (ju, jv) = (uniform(rng), uniform(rng));
        if self.stratified {
            let n = self.counter.fetch_add(1, Ordering::Relaxed);
            let pixel = (self.offset + (n % (w * h)) * self.stride) % (w * h);
            ((pixel % w) as f64 + ju, (pixel / w) as f64 + jv)
        } else {
            (ju * w as f64, jv * h as f64)
        }
    }

    /// The index `j` of the lens subpath's last vertex, or `None` if the mutation does not
    /// apply to `x` (the vertex after `x_j` is specular, or `x` is too short).
    pub fn junction(x: &[Vertex]) -> Option<usize> {
        // The same vertex the lens perturbation reconnects from.
        LensPerturbation::junction(x)
    }

    // ANCHOR: lens_subpath_propose
    /// Proposes `y` from `x` and returns the transition densities (see the module's
    /// documentation). A failed proposal is a `y` with `f = 0`; a path the mutation does not
    /// handle gives `forward = 0`.
    pub fn propose(&self, x: &LightPath, y: &mut LightPath, rng: &mut Rng) -> Transition {
        let space = self.space;
        let xv = &x.vertices;
        y.vertices.clear();
        let Some(j) = Self::junction(xv) else {
            y.set_zero();
            return NOT_APPLICABLE;
        };
        let k = x.edges();
        let kept = k - j;
        // 1. A new image point and the ray through it.
        let (u, v) = self.image_point(rng);
        y.vertices.push(xv[0]);
        let mut w = space.scene.camera.generate_ray(u, v).direction;
        // 2. Walk through specular hits with sampled lobes to the first non-specular one.
        loop {
            if y.vertices.len() + 1 + kept > space.max_vertices {
                return failed(y);
            }
            let last = *y.vertices.last().expect("the pinhole");
            let Some(hit) = space.trace(&last, w) else {
                return failed(y);
            };
            y.vertices.push(hit);
            if !hit.delta {
                break;
            }
            let Some(s) = surface(space, &hit) else {
                return failed(y);
            };
            let wo = dir(&hit, &last);
            match bsdf::sample_f(s, wo, hit.n_geo, [uniform(rng), uniform(rng)]) {
                Some(bs) if bs.pdf > 0.0 => w = bs.wi,
                _ => return failed(y),
            }
        }
        let jy = y.vertices.len() - 1;
        // 3. Join to x_{j+1}, or end on a light if x had nothing after x_j.
        if !space.join_kept(y, &xv[j + 1..]) {
            return failed(y);
        }
        self.densities(x, y, j, jy)
    }
    // ANCHOR_END: lens_subpath_propose

    // ANCHOR: lens_subpath_densities
    /// `T(x → y)` and `T(y → x)`: each path's lens subpath as a camera walk with sampled
    /// lobes (`y`'s up to `y_{jy}`, `x`'s up to `x_j`), joined to the kept rest.
    pub fn densities(&self, x: &LightPath, y: &LightPath, j: usize, jy: usize) -> Transition {
        let g = |c: usize| Generation {
            l: 0,
            c,
            m: c + 1,
            lobes: Lobes::Sampled,
        };
        Transition::Densities {
            forward: y.lum * self.space.density_over_target(&y.vertices, g(jy)),
            reverse: x.lum * self.space.density_over_target(&x.vertices, g(j)),
        }
    }
    // ANCHOR_END: lens_subpath_densities
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::scene::Scene;
    use crate::rng;

    #[test]
    fn stratified_image_points_visit_every_pixel_once_per_cycle() {
        let scene = Scene::cornell_box([12, 10]).unwrap();
        let space = PathSpace::new(&scene, Some(4));
        let m = LensSubpath::stratified(&space, 1_000_003);
        let mut r = rng::stream(1, 0);
        for cycle in 0..3 {
            let mut seen = vec![0u32; 120];
            for _ in 0..120 {
                let (u, v) = m.image_point(&mut r);
                assert!((0.0..12.0).contains(&u) && (0.0..10.0).contains(&v));
                seen[u as usize + 12 * v as usize] += 1;
            }
            assert!(seen.iter().all(|&c| c == 1), "cycle {cycle}: {seen:?}");
        }
        // A clone carries on from the same place with its own counter.
        let c = m.clone();
        let a = c.image_point(&mut rng::stream(2, 0));
        assert_eq!(a, m.image_point(&mut rng::stream(2, 0)));
        // The unstratified form is uniform: no counter involved.
        let u = LensSubpath::new(&space);
        u.image_point(&mut r);
        assert_eq!(u.counter.load(Ordering::Relaxed), 0);
    }

    #[test]
    fn the_mutation_can_be_shared_between_threads() {
        fn send_sync<T: Send + Sync>() {}
        send_sync::<LensSubpath>();
    }

    #[test]
    fn stride_is_coprime_and_visits_every_pixel_once_per_cycle() {
        for p in [1u64, 2, 12, 256, 1000, 16384, 97] {
            let s = coprime_stride(p);
            assert_eq!(gcd(s.max(1), p), 1, "p = {p}, stride {s}");
            let mut seen = vec![false; p as usize];
            for n in 0..p {
                let pixel = ((7 % p) + n * s) % p;
                assert!(!seen[pixel as usize], "p = {p}: pixel {pixel} twice");
                seen[pixel as usize] = true;
            }
        }
    }
}
