//! The multi-chain perturbation (Veach's thesis, section 11.4.3), for paths seen through
//! several specular chains in a row (a caustic seen through glass).
//!
//! It moves the image point as the lens perturbation does, retraces the first specular chain
//! with the same lobes, turns the old direction a little at each diffuse vertex followed by a
//! specular chain, and joins the end to the kept rest of the path. Its densities are a camera
//! walk's with forced lobes, divided by the BSDF densities of the turned directions. Book:
//! chapter 5, *Small steps: the lens and caustic perturbations*.

use std::f64::consts::PI;

use crate::mcmc::chain::Transition;
use crate::mlt::mutations::lens::{
    LensPerturbation, NOT_APPLICABLE, failed, first_non_specular, follow_lobe, log_uniform,
    reflected_at, surface, trace_from_new_image_point,
};
use crate::mlt::path_space::{Generation, LightPath, Lobes, PathSpace, dir};
use crate::render::bsdf::{self, orthonormal_basis};
use crate::render::vertex::Vertex;
use crate::rng::{Rng, uniform};

/// The multi-chain perturbation over a scene's path space.
#[derive(Clone, Copy, Debug)]
pub struct MultiChainPerturbation<'a> {
    /// The path space.
    pub space: &'a PathSpace<'a>,
    /// The smallest image-plane step, in pixels.
    pub r1: f64,
    /// The largest image-plane step, in pixels.
    pub r2: f64,
    /// The smallest angle a middle vertex's direction is turned by, in radians.
    pub theta1: f64,
    /// The largest angle, in radians (at most π).
    pub theta2: f64,
    /// **For demonstrating the tests only:** leave the correction `1 / Π p_d` out of both
    /// densities, a wrong `T` the stationarity test must catch.
    pub leave_out_vertex_pdfs: bool,
}

impl<'a> MultiChainPerturbation<'a> {
    /// The perturbation with the lens perturbation's radii (0.1 pixel to 5% of the image
    /// diagonal) and the caustic perturbation's angles (1e-4 to 0.1 radians).
    pub fn new(space: &'a PathSpace<'a>) -> MultiChainPerturbation<'a> {
        let lens = LensPerturbation::new(space);
        MultiChainPerturbation {
            space,
            r1: lens.r1,
            r2: lens.r2,
            theta1: 1e-4,
            theta2: 0.1,
            leave_out_vertex_pdfs: false,
        }
    }

    /// The perturbation with image steps between `r1` and `r2` pixels and turns between
    /// `theta1` and `theta2` radians; an error unless `0 < r1 ≤ r2` (finite) and
    /// `0 < θ1 ≤ θ2 ≤ π`.
    pub fn with_parameters(
        space: &'a PathSpace<'a>,
        r1: f64,
        r2: f64,
        theta1: f64,
        theta2: f64,
    ) -> Result<MultiChainPerturbation<'a>, String> {
        if !(r1.is_finite() && r2.is_finite() && r1 > 0.0 && r1 <= r2) {
            return Err(format!(
                "multi-chain perturbation: radii r1 = {r1}, r2 = {r2} pixels must be finite with 0 < r1 ≤ r2"
            ));
        }
        if !(theta1 > 0.0 && theta1 <= theta2 && theta2 <= PI) {
            return Err(format!(
                "multi-chain perturbation: angles θ1 = {theta1}, θ2 = {theta2} radians must satisfy 0 < θ1 ≤ θ2 ≤ π"
            ));
        }
        Ok(MultiChainPerturbation {
            r1,
            r2,
            theta1,
            theta2,
            ..MultiChainPerturbation::new(space)
        })
    }

    /// The index `m` of the vertex the perturbation regenerates up to (the first diffuse
    /// vertex followed by a non-specular one, or the light), or `None` if it does not apply
    /// to `x` (the vertex after the first non-specular one is not specular, or `x` is too
    /// short or does not end on a non-specular vertex).
    pub fn stop(x: &[Vertex]) -> Option<usize> {
        let k = x.len().checked_sub(1)?;
        let mut d = first_non_specular(x)?;
        if d == k || !x[d + 1].delta {
            return None;
        }
        loop {
            let e = (d + 1..=k).find(|&i| !x[i].delta)?;
            if e == k || !x[e + 1].delta {
                return Some(e);
            }
            d = e;
        }
    }

    // ANCHOR: multi_chain_propose
    /// Proposes `y` from `x` and returns the transition densities (see the module's
    /// documentation). A failed proposal (off the image, a lobe that does not exist, a hit of
    /// the wrong kind, a blocked connection, a last vertex off the light) is a `y` with
    /// `f = 0`; a path the mutation does not handle gives `forward = 0`.
    pub fn propose(&self, x: &LightPath, y: &mut LightPath, rng: &mut Rng) -> Transition {
        let space = self.space;
        let xv = &x.vertices;
        y.vertices.clear();
        let Some(m) = Self::stop(xv) else {
            y.set_zero();
            return NOT_APPLICABLE;
        };
        // 1. The new image point: a log-uniform step in a uniform direction.
        // 2. Trace y1 … y_m: through specular vertices by x's lobes, from each middle
        //    diffuse vertex along x's old direction turned a little. Each vertex must be of
        //    x's kind (specular where x is, diffuse where x is).
        let traced = trace_from_new_image_point(
            space,
            x,
            y,
            (self.r1, self.r2),
            m,
            rng,
            |i, hit, w, rng| {
                if hit.delta != xv[i].delta {
                    None
                } else if hit.delta {
                    follow_lobe(surface(space, hit)?, -w, hit.n_geo, reflected_at(xv, i))
                } else {
                    let theta = log_uniform(self.theta1, self.theta2, uniform(rng));
                    let phi = 2.0 * PI * uniform(rng);
                    Some(turn(dir(&xv[i], &xv[i + 1]), theta, phi))
                }
            },
        );
        // 3. y_m ends the path on a light, or is joined to the kept x_{m+1}.
        if !traced || y.vertices[m].delta != xv[m].delta || !space.join_kept(y, &xv[m + 1..]) {
            return failed(y);
        }
        match self.densities(x, y, m) {
            Transition::Densities { forward, .. } if forward.is_nan() || forward <= 0.0 => {
                failed(y)
            }
            t => t,
        }
    }
    // ANCHOR_END: multi_chain_propose

    // ANCHOR: multi_chain_densities
    /// `Π_d p_d`: the product over the middle diffuse vertices `d < m` of the solid-angle
    /// density with which a camera walk's BSDF sample at `x_d` would draw the direction
    /// towards `x_{d+1}` (1 if there are none).
    pub fn middle_pdfs(&self, x: &[Vertex], m: usize) -> f64 {
        let mut p = 1.0;
        for d in (1..m).filter(|&d| !x[d].delta) {
            let Some(s) = surface(self.space, &x[d]) else {
                return 0.0;
            };
            p *= bsdf::pdf(s, dir(&x[d], &x[d - 1]), dir(&x[d], &x[d + 1]), x[d].n_geo);
        }
        p
    }

    /// `T(x → y)` and `T(y → x)` up to the symmetric factor: each path's camera-side
    /// generation up to `x_m` with forced lobes, joined by the edge `(m, m + 1)` (or ending on
    /// the light), divided by the middle vertices' direction densities.
    pub fn densities(&self, x: &LightPath, y: &LightPath, m: usize) -> Transition {
        let g = Generation {
            l: 0,
            c: m,
            m: m + 1,
            lobes: Lobes::Forced,
        };
        let density = |p: &LightPath| {
            let d = p.lum * self.space.density_over_target(&p.vertices, g);
            if self.leave_out_vertex_pdfs {
                return d;
            }
            let pd = self.middle_pdfs(&p.vertices, m);
            if d > 0.0 && pd > 0.0 { d / pd } else { 0.0 }
        };
        Transition::Densities {
            forward: density(y),
            reverse: density(x),
        }
    }
    // ANCHOR_END: multi_chain_densities
}

/// The unit direction at angle `theta` from the unit vector `w`, at azimuth `phi` about it.
fn turn(w: glam::DVec3, theta: f64, phi: f64) -> glam::DVec3 {
    let (t, b) = orthonormal_basis(w);
    (theta.cos() * w + theta.sin() * (phi.cos() * t + phi.sin() * b)).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::vertex::VertexKind;
    use glam::DVec3;

    fn vertex(delta: bool, kind: VertexKind) -> Vertex {
        Vertex {
            kind,
            p: DVec3::ZERO,
            n_geo: DVec3::Z,
            n_shading: DVec3::Z,
            triangle: None,
            material: None,
            delta,
            pdf_fwd: 0.0,
            pdf_rev: 0.0,
            beta: DVec3::ONE,
        }
    }

    /// A path from a pattern: `S` specular, `D` diffuse, the pinhole and light implied.
    fn pattern(inner: &str) -> Vec<Vertex> {
        let mut x = vec![vertex(false, VertexKind::Camera)];
        x.extend(inner.chars().map(|c| vertex(c == 'S', VertexKind::Surface)));
        x.push(vertex(false, VertexKind::Light));
        x
    }

    #[test]
    fn stop_finds_the_last_regenerated_vertex() {
        // x0 D S S L: one chain into the light, m = k.
        assert_eq!(MultiChainPerturbation::stop(&pattern("DSS")), Some(4));
        // x0 D S D L: the floor seen from a lit point through glass, m = 3.
        assert_eq!(MultiChainPerturbation::stop(&pattern("DSD")), Some(3));
        // x0 S D S S D D L: m = 5 (the diffuse vertex followed by a diffuse one).
        assert_eq!(MultiChainPerturbation::stop(&pattern("SDSSDD")), Some(5));
        // x0 D S D S L: two middle vertices, into the light.
        assert_eq!(MultiChainPerturbation::stop(&pattern("DSDS")), Some(5));
        // Not applicable: x_{j+1} diffuse, or j = k.
        assert_eq!(MultiChainPerturbation::stop(&pattern("DD")), None);
        assert_eq!(MultiChainPerturbation::stop(&pattern("SDD")), None);
        assert_eq!(MultiChainPerturbation::stop(&pattern("D")), None);
        assert_eq!(MultiChainPerturbation::stop(&pattern("SS")), None);
        assert_eq!(MultiChainPerturbation::stop(&pattern("")), None);
        assert_eq!(MultiChainPerturbation::stop(&[]), None);
    }

    #[test]
    fn turn_makes_the_drawn_angle() {
        let w = DVec3::new(-0.2, 0.7, 0.1).normalize();
        for (theta, phi) in [(1e-9, 1.0f64), (0.3, 4.0), (PI, 0.5)] {
            let v = turn(w, theta, phi);
            assert!((v.length() - 1.0).abs() < 1e-12);
            let angle = v.dot(w).clamp(-1.0, 1.0).acos();
            assert!((angle - theta).abs() < 1e-7, "{angle} vs {theta}");
        }
    }
}
