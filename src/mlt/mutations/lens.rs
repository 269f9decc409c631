//! The lens perturbation (Veach and Guibas 1997): move the image point a little and retrace
//! the path's specular start, keeping the rest of the path.
//!
//! The image point moves by a log-uniform length in a uniform direction (chapter 4's
//! distribution); the ray through it follows the old path's lobes to a non-specular vertex,
//! joined to the kept rest. The offset's density is symmetric and cancels; what remains is a
//! forced-lobe camera walk's density. Book: chapter 5, *Small steps: the lens and caustic
//! perturbations*.

use std::f64::consts::PI;

use glam::DVec3;

use crate::mcmc::chain::Transition;
use crate::mlt::path_space::{Generation, LightPath, Lobes, PathSpace, dir};
use crate::render::bsdf::{reflect, refract};
use crate::render::geometry::camera::Camera;
use crate::render::material::Surface;
use crate::render::vertex::Vertex;
use crate::rng::{Rng, uniform};

/// The lens perturbation over a scene's path space.
#[derive(Clone, Copy, Debug)]
pub struct LensPerturbation<'a> {
    /// The path space.
    pub space: &'a PathSpace<'a>,
    /// The smallest image-plane step, in pixels.
    pub r1: f64,
    /// The largest image-plane step, in pixels.
    pub r2: f64,
    /// **For demonstrating the tests only:** how the specular lobes enter the densities.
    /// [`Lobes::Forced`] is right; [`Lobes::Sampled`] divides by lobe probabilities the
    /// mutation never drew, a wrong `T` the stationarity test must catch.
    pub lobes: Lobes,
}

/// The direction leaving a specular vertex with normal `n` and surface `s` for the incoming
/// direction `wo` (pointing away from the vertex), by reflection or by refraction as
/// `reflection` says; `None` under total internal reflection or for a lobe the surface does
/// not have (a mirror cannot refract). The normal is turned to `wo`'s side and refraction
/// uses the relative index [`crate::render::bsdf::sample_f`] uses.
pub fn follow_lobe(s: &Surface, wo: DVec3, n: DVec3, reflection: bool) -> Option<DVec3> {
    let cos_o = wo.dot(n);
    if cos_o == 0.0 || !cos_o.is_finite() {
        return None;
    }
    let nf = if cos_o > 0.0 { n } else { -n };
    match (s, reflection) {
        (Surface::Mirror { .. } | Surface::Dielectric { .. }, true) => Some(reflect(wo, nf)),
        (Surface::Dielectric { eta }, false) => {
            let eta_rel = if cos_o > 0.0 { *eta } else { 1.0 / eta };
            refract(wo, nf, eta_rel)
        }
        _ => None,
    }
}

/// True if the old path reflected at its vertex `i` (both neighbours on one side).
pub fn reflected_at(x: &[Vertex], i: usize) -> bool {
    let n = x[i].n_geo;
    dir(&x[i], &x[i - 1]).dot(n) * dir(&x[i], &x[i + 1]).dot(n) > 0.0
}

/// The index of the first non-specular vertex after the pinhole (the light vertex at the
/// latest); `None` for a path of fewer than two vertices.
pub fn first_non_specular(x: &[Vertex]) -> Option<usize> {
    (1..x.len()).find(|&i| !x[i].delta)
}

/// Log-uniform size on `[lo, hi]`: `hi (lo / hi)^ξ` (the point `lo` if `lo = hi`).
pub fn log_uniform(lo: f64, hi: f64, xi: f64) -> f64 {
    (hi * (lo / hi).powf(xi)).clamp(lo, hi)
}

/// The image point `image` moved by a log-uniform distance on `[r1, r2]` pixels in a
/// uniform direction (two uniforms, in that order), or `None` if it leaves the image.
pub(crate) fn perturb_image_point(
    image: (f64, f64),
    r1: f64,
    r2: f64,
    cam: &Camera,
    rng: &mut Rng,
) -> Option<(f64, f64)> {
    let r = log_uniform(r1, r2, uniform(rng));
    let phi = 2.0 * PI * uniform(rng);
    let (u, v) = (image.0 + r * phi.cos(), image.1 + r * phi.sin());
    ((0.0..cam.width() as f64).contains(&u) && (0.0..cam.height() as f64).contains(&v))
        .then_some((u, v))
}

/// The densities of a proposal that failed (the chain rejects `f(y) = 0`).
pub(crate) fn failed(y: &mut LightPath) -> Transition {
    y.set_zero();
    Transition::Densities {
        forward: 1.0,
        reverse: 1.0,
    }
}

// ANCHOR: trace_from_new_image_point
/// Steps 1 and 2 of the perturbations that move the image point: moves `x`'s image point
/// by a log-uniform step of `r1` to `r2` pixels, then traces `y_1 … y_n` from the pinhole,
/// each `y_i` with `i < n` leaving along the direction `next(i, y_i, w)` gives it (`w` the
/// direction that reached `y_i`; `None` fails the proposal). False if the proposal failed.
pub(crate) fn trace_from_new_image_point(
    space: &PathSpace,
    x: &LightPath,
    y: &mut LightPath,
    (r1, r2): (f64, f64),
    n: usize,
    rng: &mut Rng,
    mut next: impl FnMut(usize, &Vertex, DVec3, &mut Rng) -> Option<DVec3>,
) -> bool {
    let cam = &space.scene.camera;
    let Some((u, v)) = perturb_image_point(x.image, r1, r2, cam, rng) else {
        return false;
    };
    y.vertices.push(x.vertices[0]);
    let mut w = cam.generate_ray(u, v).direction;
    for i in 1..=n {
        let Some(hit) = space.trace(&y.vertices[i - 1], w) else {
            return false;
        };
        y.vertices.push(hit);
        if i == n {
            break;
        }
        match next(i, &hit, w, rng) {
            Some(wi) => w = wi,
            None => return false,
        }
    }
    true
}
// ANCHOR_END: trace_from_new_image_point

/// The densities of a mutation that does not apply to `x`.
pub(crate) const NOT_APPLICABLE: Transition = Transition::Densities {
    forward: 0.0,
    reverse: 0.0,
};

impl<'a> LensPerturbation<'a> {
    /// The perturbation with Veach's defaults: `r1 = 0.1` pixel, `r2` = 5% of the image
    /// diagonal (but at least `r1`: on an image of a pixel or two every step is 0.1 pixel).
    pub fn new(space: &'a PathSpace<'a>) -> LensPerturbation<'a> {
        let cam = &space.scene.camera;
        let diagonal = (cam.width() as f64).hypot(cam.height() as f64);
        LensPerturbation {
            space,
            r1: 0.1,
            r2: (0.05 * diagonal).max(0.1),
            lobes: Lobes::Forced,
        }
    }

    /// The perturbation with steps between `r1` and `r2` pixels; an error unless
    /// `0 < r1 ≤ r2` and both are finite.
    pub fn with_radii(
        space: &'a PathSpace<'a>,
        r1: f64,
        r2: f64,
    ) -> Result<LensPerturbation<'a>, String> {
        if !(r1.is_finite() && r2.is_finite() && r1 > 0.0 && r1 <= r2) {
            return Err(format!(
                "lens perturbation: radii r1 = {r1}, r2 = {r2} pixels must be finite with 0 < r1 ≤ r2"
            ));
        }
        Ok(LensPerturbation {
            r1,
            r2,
            ..LensPerturbation::new(space)
        })
    }

    /// The index `j` of the vertex the perturbation reconnects from, or `None` if it does not
    /// apply to `x` (the vertex after `x_j` is specular, or `x` is too short).
    pub fn junction(x: &[Vertex]) -> Option<usize> {
        let j = first_non_specular(x)?;
        match x.get(j + 1) {
            Some(v) if v.delta => None,
            _ => Some(j),
        }
    }

    // ANCHOR: lens_propose
    /// Proposes `y` from `x` and returns the transition densities (see the module's
    /// documentation). A failed proposal (off the image, a lobe that does not exist, a
    /// non-specular hit where a specular one is needed, a blocked connection) is a `y` with
    /// `f = 0`; a path the mutation does not handle gives `forward = 0`.
    pub fn propose(&self, x: &LightPath, y: &mut LightPath, rng: &mut Rng) -> Transition {
        let space = self.space;
        let xv = &x.vertices;
        y.vertices.clear();
        let Some(j) = Self::junction(xv) else {
            y.set_zero();
            return NOT_APPLICABLE;
        };
        // 1. The new image point: a log-uniform step in a uniform direction.
        // 2. Trace from the pinhole through the specular vertices, following x's lobes.
        let traced =
            trace_from_new_image_point(space, x, y, (self.r1, self.r2), j, rng, |i, hit, w, _| {
                // A specular vertex is needed here.
                let s = surface(space, hit).filter(|_| hit.delta)?;
                follow_lobe(s, -w, hit.n_geo, reflected_at(xv, i))
            });
        // 3. y_j must be non-specular: on a light if it ends the path, else joined to x_{j+1}.
        if !traced || y.vertices[j].delta || !space.join_kept(y, &xv[j + 1..]) {
            return failed(y);
        }
        self.densities(x, y, j)
    }
    // ANCHOR_END: lens_propose

    // ANCHOR: lens_densities
    /// `T(x → y)` and `T(y → x)` up to the symmetric factor: each path's camera-side
    /// generation up to `x_j` with forced lobes, joined by the edge `(j, j + 1)`.
    pub fn densities(&self, x: &LightPath, y: &LightPath, j: usize) -> Transition {
        let g = Generation {
            l: 0,
            c: j,
            m: j + 1,
            lobes: self.lobes,
        };
        Transition::Densities {
            forward: y.lum * self.space.density_over_target(&y.vertices, g),
            reverse: x.lum * self.space.density_over_target(&x.vertices, g),
        }
    }
    // ANCHOR_END: lens_densities
}

/// The surface of a vertex's material.
pub(crate) fn surface<'s>(space: &PathSpace<'s>, v: &Vertex) -> Option<&'s Surface> {
    v.material
        .map(|m| &space.scene.materials[m as usize].surface)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_uniform_stays_in_range_and_is_log_uniform() {
        for (lo, hi) in [(0.1, 1.0), (1e-9, 1e3), (2.0, 2.0)] {
            for i in 0..=100 {
                let s = log_uniform(lo, hi, i as f64 / 100.0);
                assert!((lo..=hi).contains(&s), "{s} outside [{lo}, {hi}]");
            }
        }
        // The median of a log-uniform size is the geometric mean.
        assert!((log_uniform(0.01, 100.0, 0.5) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn follow_lobe_reflects_refracts_and_refuses_missing_lobes() {
        let n = DVec3::Z;
        let wo = DVec3::new(0.6, 0.0, 0.8);
        let glass = Surface::Dielectric { eta: 1.5 };
        let mirror = Surface::Mirror {
            reflectance: [1.0; 3],
        };
        let r = follow_lobe(&mirror, wo, n, true).unwrap();
        assert!((r - DVec3::new(-0.6, 0.0, 0.8)).length() < 1e-15);
        assert!(follow_lobe(&mirror, wo, n, false).is_none());
        let t = follow_lobe(&glass, wo, n, false).unwrap();
        assert!((0.6 - 1.5 * t.x.abs()).abs() < 1e-12 && t.z < 0.0);
        // From inside beyond the critical angle: no refraction.
        let inside = DVec3::new(0.9, 0.0, -(1.0f64 - 0.81).sqrt());
        assert!(follow_lobe(&glass, inside, n, false).is_none());
        assert!(follow_lobe(&glass, inside, n, true).is_some());
        // The way back through the refraction retraces it.
        let back = follow_lobe(&glass, t, n, false).unwrap();
        assert!((back - wo).length() < 1e-12, "{back}");
    }
}
