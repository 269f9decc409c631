//! Chapter 5 exercises: Metropolis light transport over whole light paths x0 x1 … xk (x0 the
//! pinhole, xk on a light), in the Cornell box.
//!
//! Replace each `todo!()` with your answer, then run
//!
//!     cargo run --release --bin exercises -- ch05
//!
//! The checker tells you which case is wrong, what you returned and what it expected.
#![allow(unused_variables, unused_imports)]

use metropolis::film::{Rgb, luminance};
use metropolis::mlt::mutations::bidirectional::{addition_probability, deletion_probability};
use metropolis::mlt::path_space::PathSpace;
use metropolis::render::integrators::bdpt::{camera_pdf_dir, light_pdf_dir};
use metropolis::render::vertex::Vertex;

/// Exercise 5.1. Return the geometry term G(a, b) = |cos θ_a| |cos θ_b| / |a - b|² of the
/// edge between the vertices `a` and `b` (positions `.p`, unit normals `.n_geo`), where
/// θ_a is the angle between a's normal and the edge. Visibility is not your concern.
///
/// Hint: only a vertex on a surface has a cosine; the pinhole does not
/// (`Vertex::is_on_surface`). The cosine is n · w with w the *unit* direction of the edge,
/// and a normal may face away from the edge.
pub fn geometry_term(a: &Vertex, b: &Vertex) -> f64 {
    todo!("exercise 5.1: the geometry term")
}

/// Exercise 5.2. An MLT render of `pixels` pixels ran `mutations` mutations in all; `b` is
/// the image's mean luminance ∫ lum(f) dμ. Return the colour that one recorded sample, a
/// path of colour `f` recorded with weight `w` (1 - a for the current path, a for the
/// proposal), adds to its pixel in the final image.
///
/// Hint: the chain samples paths in proportion to lum(f), so each sample carries f / lum(f);
/// the image is scaled by b P / N at the end. A path with lum(f) = 0 adds nothing.
pub fn splat(b: f64, pixels: usize, mutations: u64, f: Rgb, w: f64) -> Rgb {
    let _ = luminance;
    todo!("exercise 5.2: the colour one recorded sample adds")
}

/// Exercise 5.3. The bidirectional mutation on a 3-vertex path x0 x1 x2 deletes both edges
/// around x1 (kd = 2 edges after x_l, l = 0) and adds two edges (ka = 2) through a new
/// vertex y1, which it samples either from the camera side (a uniform image point, then the
/// first surface the ray hits) or from the light side (cosine-weighted emission from x2 = y2),
/// and then joins to the other end. Given the new path `y` = [y0, y1, y2] (y1 diffuse),
/// return the transition density T(x → y) in area measure at y1.
///
/// Hint: T = P_d(kd | k) · P_a(ka | kd) · Σ over the splits of (1 / ka) · p_split(y1). Use
/// `deletion_probability(k, kd)` and `addition_probability(kd, ka, light_deleted, kept,
/// space.max_vertices)` (kept: the vertices not deleted). The camera's density of a
/// direction is `camera_pdf_dir(&space.scene.camera, w)`, the light's
/// `light_pdf_dir(n_light, w)`, both per solid angle: `Vertex::convert_density` turns them
/// into densities per area at y1.
pub fn split_density(space: &PathSpace<'_>, y: &[Vertex]) -> f64 {
    todo!("exercise 5.3: the bidirectional mutation's density")
}

/// Exercise 5.4. The lens perturbation moves the image point of a path by an offset
/// d = (du, dv) in pixels: a length r = r2 (r1 / r2)^ξ0 between r1 and r2 (0 < r1 < r2,
/// long steps at ξ0 = 0) and a uniform direction. Given two independent uniforms `xi` in
/// [0, 1), return d.
///
/// Hint: the length from `xi[0]` exactly as written, the angle from `xi[1]`.
pub fn lens_offset(r1: f64, r2: f64, xi: [f64; 2]) -> [f64; 2] {
    todo!("exercise 5.4: the lens perturbation's offset")
}

/// Exercise 5.5. Return the density of the offset `d` of exercise 5.4 over area in the
/// image plane (so that it integrates to one over the plane).
///
/// Hint: the length has the density p(r) = 1 / (r ln(r2 / r1)) on [r1, r2]; the direction
/// spreads it evenly over the circle |d| = r. How long is that circle? What is the density
/// of a length that is never proposed?
pub fn lens_offset_density(d: [f64; 2], r1: f64, r2: f64) -> f64 {
    todo!("exercise 5.5: the density of the lens perturbation's offset")
}
