//! The caustic perturbation (Veach and Guibas 1997), for caustics seen on a diffuse surface.
//!
//! For paths whose visible vertex is diffuse and followed by mirrors or glass, it turns the
//! direction leaving the next diffuse vertex (or the light) by a small log-uniform angle,
//! retraces the specular chain with the same lobes and joins the new visible vertex to the
//! pinhole. Its densities are a forced-lobe light walk's, divided by the density of the turned
//! direction. Book: chapter 5, *Small steps: the lens and caustic perturbations*.

use crate::mcmc::chain::Transition;
use crate::mlt::mutations::lens::{
    NOT_APPLICABLE, failed, follow_lobe, log_uniform, reflected_at, surface,
};
use crate::mlt::path_space::{Generation, LightPath, Lobes, PathSpace, dir};
use crate::render::bsdf::{self, orthonormal_basis};
use crate::render::integrators::bdpt::light_pdf_dir;
use crate::render::vertex::Vertex;
use crate::rng::{Rng, uniform};

/// The caustic perturbation over a scene's path space.
#[derive(Clone, Copy, Debug)]
pub struct CausticPerturbation<'a> {
    /// The path space.
    pub space: &'a PathSpace<'a>,
    /// The smallest angle the direction is turned by, in radians.
    pub theta1: f64,
    /// The largest angle, in radians (at most π).
    pub theta2: f64,
    /// **For demonstrating the tests only:** leave the correction `1 / p_j` out of both
    /// densities, a wrong `T` the stationarity test must catch.
    pub leave_out_junction_pdf: bool,
}

impl<'a> CausticPerturbation<'a> {
    /// The perturbation with the defaults `θ1 = 1e-4` and `θ2 = 0.1` radians.
    pub fn new(space: &'a PathSpace<'a>) -> CausticPerturbation<'a> {
        CausticPerturbation {
            space,
            theta1: 1e-4,
            theta2: 0.1,
            leave_out_junction_pdf: false,
        }
    }

    /// The perturbation with angles between `theta1` and `theta2` radians; an error unless
    /// `0 < θ1 ≤ θ2 ≤ π`.
    pub fn with_angles(
        space: &'a PathSpace<'a>,
        theta1: f64,
        theta2: f64,
    ) -> Result<CausticPerturbation<'a>, String> {
        if !(theta1 > 0.0 && theta1 <= theta2 && theta2 <= std::f64::consts::PI) {
            return Err(format!(
                "caustic perturbation: angles θ1 = {theta1}, θ2 = {theta2} radians must satisfy 0 < θ1 ≤ θ2 ≤ π"
            ));
        }
        Ok(CausticPerturbation {
            theta1,
            theta2,
            ..CausticPerturbation::new(space)
        })
    }

    /// The index `j` of the non-specular vertex the perturbation turns the direction at, or
    /// `None` if it does not apply to `x` (`x1` specular, `x2` not specular, too short).
    pub fn junction(x: &[Vertex]) -> Option<usize> {
        if x.len() < 4 || x[1].delta || !x[2].delta {
            return None;
        }
        (3..x.len()).find(|&i| !x[i].delta)
    }

    // ANCHOR: caustic_propose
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
        // 1. Turn w = dir(x_j → x_{j-1}) by a log-uniform angle in a uniform azimuth.
        let w = dir(&xv[j], &xv[j - 1]);
        let theta = log_uniform(self.theta1, self.theta2, uniform(rng));
        let phi = 2.0 * std::f64::consts::PI * uniform(rng);
        let (t, b) = orthonormal_basis(w);
        let mut w = (theta.cos() * w + theta.sin() * (phi.cos() * t + phi.sin() * b)).normalize();
        // 2. Start from a copy of x, then retrace y_{j-1} … y_1 from x_j.
        y.vertices.extend_from_slice(xv);
        for i in (1..j).rev() {
            let Some(hit) = space.trace(&y.vertices[i + 1], w) else {
                return failed(y);
            };
            y.vertices[i] = hit;
            if i == 1 {
                break;
            }
            let Some(s) = surface(space, &hit).filter(|_| hit.delta) else {
                return failed(y);
            };
            match follow_lobe(s, -w, hit.n_geo, reflected_at(xv, i)) {
                Some(next) => w = next,
                None => return failed(y),
            }
        }
        // 3. y1 must be non-specular and seen from the pinhole.
        if y.vertices[1].delta || !space.visible(&y.vertices[0], &y.vertices[1]) {
            return failed(y);
        }
        space.evaluate(y);
        if y.lum == 0.0 {
            return failed(y);
        }
        self.densities(x, y, j)
    }
    // ANCHOR_END: caustic_propose

    // ANCHOR: caustic_densities
    /// The solid-angle density with which a light walk would draw the direction from `x_j`
    /// towards `x_{j-1}`: the emission's at the light, the BSDF sample's at a diffuse vertex.
    pub fn junction_pdf(&self, x: &[Vertex], j: usize) -> f64 {
        let w = dir(&x[j], &x[j - 1]);
        let n = x[j].n_geo;
        if j == x.len() - 1 {
            light_pdf_dir(n, w)
        } else {
            match surface(self.space, &x[j]) {
                Some(s) => bsdf::pdf(s, dir(&x[j], &x[j + 1]), w, n),
                None => 0.0,
            }
        }
    }

    /// `T(x → y)` and `T(y → x)` up to the symmetric factor: the light-side generation of
    /// `1 … j-1` with forced lobes, divided by the junction's direction density.
    pub fn densities(&self, x: &LightPath, y: &LightPath, j: usize) -> Transition {
        let g = Generation {
            l: 0,
            c: 0,
            m: j,
            lobes: Lobes::Forced,
        };
        let density = |p: &LightPath| {
            let d = p.lum * self.space.density_over_target(&p.vertices, g);
            if self.leave_out_junction_pdf {
                return d;
            }
            let pj = self.junction_pdf(&p.vertices, j);
            if d > 0.0 && pj > 0.0 { d / pj } else { 0.0 }
        };
        Transition::Densities {
            forward: density(y),
            reverse: density(x),
        }
    }
    // ANCHOR_END: caustic_densities
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn turned_direction_makes_the_drawn_angle() {
        let w = DVec3::new(0.3, -0.4, 0.5).normalize();
        let (t, b) = orthonormal_basis(w);
        for (theta, phi) in [(1e-9, 0.3f64), (0.1, 2.0), (std::f64::consts::PI, 5.0)] {
            let v: DVec3 = theta.cos() * w + theta.sin() * (phi.cos() * t + phi.sin() * b);
            assert!((v.length() - 1.0).abs() < 1e-12);
            let angle = v.dot(w).clamp(-1.0, 1.0).acos();
            assert!((angle - theta).abs() < 1e-7, "{angle} vs {theta}");
        }
    }
}
