//! Checkers for chapter 5's exercises (the renderer's densities, then Metropolis light
//! transport over whole paths).
//!
//! The learner's stubs are in `chapters/exercises/ch05.rs`; [`EXERCISES`] lists them with
//! their checkers and hints. The seven exercises are the pieces of a renderer and of an MLT
//! renderer one can get subtly wrong: the geometry term of an edge, the Lambertian BSDF's
//! density, a light point's density per solid angle, the colour one recorded sample adds to
//! its pixel, the bidirectional mutation's transition density summed over its splits, and
//! the lens perturbation's offset with its density. Each is checked against the library's
//! own computation ([`crate::render::vertex::geometry_term`], [`bsdf::pdf`],
//! [`area_to_solid_angle`], [`crate::mlt::driver::FilmRecorder`] with the film's `b P / N`
//! scale, [`Bidirectional::densities`], [`crate::exponential::ExponentialPerturbation`]) or
//! a closed form, and a wrong answer is told which ingredient it most likely lacks.

use std::f64::consts::PI;

use glam::DVec3;

use super::{Exercise, Verdict, wrong};
use crate::film::{Film, Rgb, luminance};
use crate::mcmc::chain::Transition;
use crate::mcmc::recording::Recorder;
use crate::mlt::driver::FilmRecorder;
use crate::mlt::mutations::bidirectional::{
    Bidirectional, addition_probability, deletion_probability,
};
use crate::mlt::path_space::{LightPath, PathSpace};
use crate::render::bsdf;
use crate::render::integrators::bdpt::{camera_pdf_dir, light_pdf_dir};
use crate::render::light::area_to_solid_angle;
use crate::render::material::Surface;
use crate::render::scene::Scene;
use crate::render::vertex::{Vertex, VertexKind, geometry_term};
use crate::rng::{self, Rng, uniform};

mod lens;
pub use lens::*;

/// The learner's answers, one function per exercise.
pub struct LightTransportAnswers {
    /// 5.1: the geometry term of an edge.
    pub geometry_term: fn(&Vertex, &Vertex) -> f64,
    /// 5.2: the Lambertian BSDF's density of `wi` for `wo` at normal `n`.
    pub lambertian_pdf: fn(DVec3, DVec3, DVec3) -> f64,
    /// 5.3: a light point's density per solid angle (pdf_area, p_ref, p_light, n_light).
    pub light_pdf_solid_angle: fn(f64, DVec3, DVec3, DVec3) -> f64,
    /// 5.4: the colour one recorded sample adds to its pixel.
    pub splat: fn(f64, usize, u64, Rgb, f64) -> Rgb,
    /// 5.5: the bidirectional mutation's density of a new 3-vertex path.
    pub split_density: fn(&PathSpace<'_>, &[Vertex]) -> f64,
    /// 5.6: the lens perturbation's offset.
    pub lens_offset: fn(f64, f64, [f64; 2]) -> [f64; 2],
    /// 5.7: the density of that offset.
    pub lens_offset_density: fn([f64; 2], f64, f64) -> f64,
}

/// Chapter 5's exercises, in order.
pub const EXERCISES: &[Exercise<LightTransportAnswers>] = &[
    Exercise {
        id: "5.1",
        function: "geometry_term",
        title: "the geometry term of an edge",
        hint: "Only a vertex on a surface has a cosine; the pinhole does not \
               (Vertex::is_on_surface). The cosine is n . w with w the unit direction of the \
               edge, and a normal may face away from the edge: G is never negative.",
        check: |a| check_geometry_term(a.geometry_term),
    },
    Exercise {
        id: "5.2",
        function: "lambertian_pdf",
        title: "the Lambertian BSDF's density",
        hint: "Cosine-weighted directions on the side of wo have the density cos θi / π (the \
               integral of cos θ over a hemisphere is π). The surface is two-sided: the side of \
               wo may be the one the normal points away from. And the density of a direction on \
               the other side of the surface, or in its plane?",
        check: |a| check_lambertian_pdf(a.lambertian_pdf),
    },
    Exercise {
        id: "5.3",
        function: "light_pdf_solid_angle",
        title: "a light point's density per solid angle",
        hint: "A small patch dA of the light, seen from p_ref at the distance d, covers the \
               solid angle dω = |cos θ| dA / d², θ the angle between n_light and the direction \
               to p_ref. A density converts the other way round: p_ω = p_A dA / dω.",
        check: |a| check_light_pdf_solid_angle(a.light_pdf_solid_angle),
    },
    Exercise {
        id: "5.4",
        function: "splat",
        title: "the colour one recorded sample adds to its pixel",
        hint: "The chain samples paths in proportion to lum(f), so each sample carries \
               f / lum(f), times its recording weight w; the image is scaled by b P / N at the \
               end. A path with lum(f) = 0 adds nothing.",
        check: |a| check_splat(a.splat),
    },
    Exercise {
        id: "5.5",
        function: "split_density",
        title: "the bidirectional mutation's density, summed over its splits",
        hint: "T = P_d(kd | k) · P_a(ka | kd) · Σ over the splits of (1 / ka) · p_split(y1): two \
               splits here (y1 from the camera, y1 from the light), each chosen with probability \
               1/2. The direction densities are per solid angle; Vertex::convert_density turns \
               them into densities per area at y1. P_a depends on space.max_vertices.",
        check: |a| check_split_density(a.split_density),
    },
    Exercise {
        id: "5.6",
        function: "lens_offset",
        title: "sample the lens perturbation's offset",
        hint: "The length from xi[0] exactly as the stub writes it, r = r2 (r1 / r2)^xi[0]; the \
               angle 2π xi[1]; then d = (r cos θ, r sin θ). Two uniforms, one for each.",
        check: |a| check_lens_offset(a.lens_offset),
    },
    Exercise {
        id: "5.7",
        function: "lens_offset_density",
        title: "the density of the lens perturbation's offset",
        hint: "The direction spreads the length's density p(r) evenly over the circle |d| = r. \
               How long is that circle? What is the density of a length that is never proposed?",
        check: |a| check_lens_offset_density(a.lens_offset_density),
    },
];

/// True if `got` is within `tol` of `want` relative to |want| (a `want` of 0 needs 0).
fn near(got: f64, want: f64, tol: f64) -> bool {
    !got.is_nan() && (got - want).abs() <= tol * want.abs()
}

// ---------------------------------------------------------------------------------------
// Exercise 5.1: the geometry term
// ---------------------------------------------------------------------------------------

/// How close the geometry term must be in 5.1: relative `G_TOL` plus an absolute
/// `G_TOL_ABS / |a - b|²` (the size of G without its cosines), which covers the rounding of
/// a cosine near grazing, where n · (b - a) loses digits to cancellation.
pub const G_TOL: f64 = 1e-9;
/// The absolute part of 5.1's tolerance (see [`G_TOL`]).
pub const G_TOL_ABS: f64 = 1e-12;

/// A vertex of `kind` at `p` with unit normal `n` (the camera gets no normal).
fn vertex(kind: VertexKind, p: DVec3, n: DVec3) -> Vertex {
    match kind {
        VertexKind::Camera => Vertex::camera(p),
        _ => Vertex {
            kind,
            n_geo: n,
            n_shading: n,
            triangle: Some(0),
            material: Some(0),
            ..Vertex::camera(p)
        },
    }
}

/// A unit vector uniform on the sphere.
fn unit(r: &mut Rng) -> DVec3 {
    let z = 2.0 * uniform(r) - 1.0;
    let phi = 2.0 * PI * uniform(r);
    let s = (1.0 - z * z).max(0.0).sqrt();
    DVec3::new(s * phi.cos(), s * phi.sin(), z)
}

/// How a vertex reads in a verdict.
fn describe(v: &Vertex) -> String {
    match v.kind {
        VertexKind::Camera => format!("the pinhole at {}", v.p),
        VertexKind::Light => format!("a light point at {} with normal {}", v.p, v.n_geo),
        VertexKind::Surface => format!("a surface point at {} with normal {}", v.p, v.n_geo),
    }
}

/// The configurations of 5.1: hand-picked ones (two different cosines, normals facing away,
/// a pinhole end, exactly and nearly grazing edges, a light end), then
/// 600 random ones (fixed seed) with ends at distances from 10⁻³ to 10³, random normals and
/// random kinds, at most one end the pinhole.
pub fn geometry_cases() -> Vec<(Vertex, Vertex)> {
    use VertexKind::{Camera, Light, Surface};
    let v = |k, p: [f64; 3], n: [f64; 3]| vertex(k, DVec3::from(p), DVec3::from(n).normalize());
    let mut cases = vec![
        (
            v(Surface, [0.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
            v(Surface, [0.0, 2.0, 3.0], [0.0, 0.0, -1.0]),
        ),
        (
            v(Surface, [0.0, 0.0, 0.0], [0.0, -1.0, 0.0]),
            v(Surface, [0.0, 2.0, 2.0], [0.0, 0.0, 1.0]),
        ),
        (
            v(Camera, [0.0, 1.0, 3.0], [0.0, 0.0, 0.0]),
            v(Surface, [0.5, 0.0, 0.0], [0.0, 1.0, 0.0]),
        ),
        (
            v(Surface, [0.5, 0.0, 0.0], [0.3, 1.0, 0.2]),
            v(Camera, [0.0, 1.0, 3.0], [0.0, 0.0, 0.0]),
        ),
        (
            v(Surface, [0.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
            v(Surface, [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]),
        ),
        (
            v(Surface, [0.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
            v(Surface, [1.0, 1e-7, 0.0], [-1.0, 0.0, 0.0]),
        ),
        (
            v(Surface, [0.2, 0.0, 0.1], [0.0, 1.0, 0.0]),
            v(Light, [0.0, 1.9, 0.0], [0.0, -1.0, 0.0]),
        ),
    ];
    let mut r = rng::stream(5, 1);
    for i in 0..600 {
        let scale = [1e-3, 1.0, 1e3][i % 3];
        let pa = DVec3::new(uniform(&mut r), uniform(&mut r), uniform(&mut r)) * 4.0 - 2.0;
        let pb = pa + unit(&mut r) * scale * (0.1 + uniform(&mut r));
        let kinds = [Surface, Surface, Light, Camera];
        let ka = kinds[(uniform(&mut r) * 4.0) as usize % 4];
        let kb = if ka == Camera {
            kinds[(uniform(&mut r) * 3.0) as usize % 3]
        } else {
            kinds[(uniform(&mut r) * 4.0) as usize % 4]
        };
        let (na, nb) = (unit(&mut r), unit(&mut r));
        cases.push((vertex(ka, pa, na), vertex(kb, pb, nb)));
    }
    cases
}

/// A likely reason why `got` differs from G(a, b), or the formula.
fn geometry_hint(a: &Vertex, b: &Vertex, got: f64, want: f64) -> String {
    let d = b.p - a.p;
    let dist2 = d.length_squared();
    let w = d / dist2.sqrt();
    let cos = |v: &Vertex| {
        if v.is_on_surface() {
            v.n_geo.dot(w)
        } else {
            1.0
        }
    };
    let (ca, cb) = (cos(a), cos(b));
    // A candidate mistake matches if `got` is near it and it is not near the right answer
    let tol = |x: f64| (got - x).abs() <= 1e-6 * x.abs().max(1e-300) && !near(x, want, 1e-6);
    if got < 0.0 {
        return "G is never negative: the cosines enter with their absolute values, whichever \
                side of the surface the edge leaves from"
            .into();
    }
    if got == 0.0 && want > 0.0 && (!a.is_on_surface() || !b.is_on_surface()) {
        return "a pinhole has no surface, so it has no cosine (its n_geo is zero: test \
                Vertex::is_on_surface before taking a cosine)"
            .into();
    }
    if a.is_on_surface() && tol((cb / dist2).abs()) {
        return "you left out the cosine at a".into();
    }
    if b.is_on_surface() && tol((ca / dist2).abs()) {
        return "you left out the cosine at b".into();
    }
    if tol(1.0 / dist2) {
        return "you left out both cosines".into();
    }
    if tol((ca * cb).abs() / dist2.sqrt()) {
        return "you divided by the distance |a - b|, not by its square".into();
    }
    if tol((ca * cb).abs()) {
        return "you left out the 1 / |a - b|²".into();
    }
    "G(a, b) = |cos θ_a| |cos θ_b| / |a - b|², with cos θ_a = n_a · (b - a) / |b - a| (no \
     cosine at the pinhole)"
        .into()
}

/// Exercise 5.1: the geometry term G(a, b) = |cos θ_a| |cos θ_b| / |a - b|² between two
/// vertices, with a cosine only at vertices on a surface (not at the pinhole).
///
/// Checks every configuration of [`geometry_cases`] against
/// [`crate::render::vertex::geometry_term`], to a relative [`G_TOL`] plus [`G_TOL_ABS`] / |a - b|².
/// (The library's rule that vertices closer than 10⁻⁹ give G = 0 is not tested: no case
/// comes that close.)
pub fn check_geometry_term(answer: fn(&Vertex, &Vertex) -> f64) -> Verdict {
    for (a, b) in geometry_cases() {
        let (got, want) = (answer(&a, &b), geometry_term(&a, &b));
        let slack = G_TOL * want + G_TOL_ABS / (b.p - a.p).length_squared();
        if got.is_nan() || (got - want).abs() > slack {
            return wrong(format!(
                "geometry_term(a, b) with a = {}, b = {}: you returned {got}, expected \
                 {want}; {}",
                describe(&a),
                describe(&b),
                geometry_hint(&a, &b, got, want)
            ));
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Exercise 5.2: the Lambertian BSDF's density
// ---------------------------------------------------------------------------------------

/// How close (relative) the density must be in 5.2 and 5.3.
pub const PDF_TOL: f64 = 1e-9;

/// The (wo, wi, n) of 5.2: hand-picked ones (along the normal, at 60°, the other side, both
/// below a normal that faces away, in the plane), then 600 random unit triples (fixed seed).
pub fn lambertian_cases() -> Vec<(DVec3, DVec3, DVec3)> {
    let (z, down) = (DVec3::Z, DVec3::new(0.0, 0.0, -1.0));
    let s = 3f64.sqrt() / 2.0;
    let (tilted, below) = (DVec3::new(s, 0.0, 0.5), DVec3::new(-s, 0.0, -0.5));
    let mut cases = vec![
        (z, z, z),
        (z, tilted, z),
        (z, below, z),
        (down, below, z),
        (z, tilted, down),
        (z, DVec3::X, z),
    ];
    let mut r = rng::stream(5, 60);
    for _ in 0..600 {
        cases.push((unit(&mut r), unit(&mut r), unit(&mut r)));
    }
    cases
}

/// A likely reason why `got` differs from the density `want` of `wi` for `wo` at `n`.
fn lambertian_hint(wo: DVec3, wi: DVec3, n: DVec3, got: f64, want: f64) -> String {
    let (cos_i, cos_o) = (wi.dot(n), wo.dot(n));
    let is = |x: f64| near(got, x, 1e-6) && !near(x, want, 1e-6);
    if got < 0.0 {
        "a density is never negative: use |cos θi|, since the normal may face away from wo \
         and wi"
            .into()
    } else if want == 0.0 && cos_o * cos_i < 0.0 {
        "wi is on the other side of the surface from wo: a Lambertian surface only reflects, \
         so the density there is 0"
            .into()
    } else if want == 0.0 {
        "wi lies in the surface's plane, where cosine-weighted sampling never goes: 0".into()
    } else if got == 0.0 && cos_o < 0.0 {
        "the surface is two-sided: with wo below the normal, turn the normal to wo's side".into()
    } else if is(cos_i.abs()) {
        "you left out the 1 / π: ∫ cos θ dω over the hemisphere is π".into()
    } else if is(0.5 / PI) {
        "1 / (2π) is the density of uniform directions on the hemisphere; these are \
         cosine-weighted"
            .into()
    } else if is(cos_o.abs() / PI) {
        "the cosine is that of wi, the direction drawn, not that of wo".into()
    } else {
        "pdf(wo, wi) = |n · wi| / π with wi on the side of wo, 0 otherwise".into()
    }
}

/// Exercise 5.2: lambertian_pdf(wo, wi, n), the density (solid angle) with which the
/// Lambertian surface's sampling draws `wi` for `wo` at normal `n`: |cos θi| / π with wi on
/// the side of wo, 0 on the other side or in the plane.
///
/// Checks every case of [`lambertian_cases`] against [`bsdf::pdf`] of a Lambertian surface,
/// to a relative [`PDF_TOL`] (exactly 0 where 0 is expected).
pub fn check_lambertian_pdf(answer: fn(DVec3, DVec3, DVec3) -> f64) -> Verdict {
    let surface = Surface::Lambertian {
        reflectance: [0.5; 3],
    };
    for (wo, wi, n) in lambertian_cases() {
        let (got, want) = (answer(wo, wi, n), bsdf::pdf(&surface, wo, wi, n));
        if !near(got, want, PDF_TOL) {
            return wrong(format!(
                "lambertian_pdf(wo = {wo}, wi = {wi}, n = {n}): you returned {got}, expected \
                 {want}; {}",
                lambertian_hint(wo, wi, n, got, want)
            ));
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Exercise 5.3: a light point's density per solid angle
// ---------------------------------------------------------------------------------------

/// The (pdf_area, p_ref, p_light, n_light) of 5.3: hand-picked ones (straight above, at 45°,
/// from behind, edge-on), then 600 random ones (fixed seed) at distances from 10⁻² to 10²,
/// none closer to edge-on than cos θ = 10⁻³.
pub fn light_cases() -> Vec<(f64, DVec3, DVec3, DVec3)> {
    let o = DVec3::ZERO;
    let mut cases = vec![
        (0.25, DVec3::new(0.0, 0.0, 2.0), o, DVec3::Z),
        (0.25, DVec3::new(2.0, 0.0, 2.0), o, DVec3::Z),
        (0.25, DVec3::new(0.0, 1.0, -3.0), o, DVec3::Z),
        (0.25, DVec3::new(3.0, 1.0, 0.0), o, DVec3::Z),
    ];
    let mut r = rng::stream(5, 70);
    while cases.len() < 604 {
        let pdf_area = [1.0 / 0.0169, 1.0, 3.7][cases.len() % 3];
        let p_light = DVec3::new(uniform(&mut r), uniform(&mut r), uniform(&mut r)) * 4.0 - 2.0;
        let n = unit(&mut r);
        let w = unit(&mut r);
        if n.dot(w).abs() < 1e-3 {
            continue;
        }
        let distance = 10f64.powf(4.0 * uniform(&mut r) - 2.0);
        cases.push((pdf_area, p_light + distance * w, p_light, n));
    }
    cases
}

/// A likely reason why `got` differs from the density `want` of 5.3.
fn light_hint(
    pdf_area: f64,
    p_ref: DVec3,
    p_light: DVec3,
    n: DVec3,
    got: f64,
    want: f64,
) -> String {
    let d = p_ref - p_light;
    let (dist2, dist) = (d.length_squared(), d.length());
    let cos = n.dot(d) / dist;
    let is = |x: f64| near(got, x, 1e-6) && !near(x, want, 1e-6);
    if want == 0.0 {
        "the light is seen exactly edge-on: it covers no solid angle, so return 0 rather than \
         dividing by a zero cosine"
            .into()
    } else if got < 0.0 {
        "a density is never negative: divide by |cos θ| (here the light faces away from p_ref, \
         which the sampling does not know)"
            .into()
    } else if is(pdf_area * cos.abs() / dist2) {
        "that converts a density per solid angle into one per area; here it is the other way \
         round: p_ω = p_A d² / |cos θ|"
            .into()
    } else if is(pdf_area * dist / cos.abs()) {
        "the solid angle falls with the square of the distance: d², not d".into()
    } else if is(pdf_area * dist2) {
        "you left out the cosine at the light".into()
    } else if is(pdf_area * dist2 * cos.abs()) {
        "divide by the cosine at the light, do not multiply by it".into()
    } else if is(pdf_area / cos.abs()) {
        "you left out the squared distance".into()
    } else {
        "p_ω = p_A d² / |cos θ|, θ between n_light and the direction to p_ref".into()
    }
}

/// Exercise 5.3: light_pdf_solid_angle(pdf_area, p_ref, p_light, n_light), the density per
/// solid angle, seen from `p_ref`, of a light point drawn with `pdf_area` per area:
/// pdf_area · d² / |cos θ|, and 0 for a light seen edge-on.
///
/// Checks every case of [`light_cases`] against [`area_to_solid_angle`], to a relative
/// [`PDF_TOL`] (exactly 0 where 0 is expected).
pub fn check_light_pdf_solid_angle(answer: fn(f64, DVec3, DVec3, DVec3) -> f64) -> Verdict {
    for (pdf_area, p_ref, p_light, n) in light_cases() {
        let got = answer(pdf_area, p_ref, p_light, n);
        let want = area_to_solid_angle(pdf_area, p_ref, p_light, n);
        if !near(got, want, PDF_TOL) {
            return wrong(format!(
                "light_pdf_solid_angle(pdf_area = {pdf_area}, p_ref = {p_ref}, p_light = \
                 {p_light}, n_light = {n}): you returned {got}, expected {want}; {}",
                light_hint(pdf_area, p_ref, p_light, n, got, want)
            ));
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Exercise 5.4: the splat of one recorded sample
// ---------------------------------------------------------------------------------------

/// The cases (b, film width, film height, N) of 5.4: the image has P = width · height pixels.
pub const SPLAT_FILMS: [(f64, usize, usize, u64); 4] = [
    (0.37, 1, 1, 1000),
    (12.5, 3, 2, 64),
    (0.052, 64, 48, 10_000_000),
    (2.0, 256, 256, 1 << 40),
];

/// The path colours f of 5.4: grey, saturated red, a faint blue, a mixed colour and black.
pub const SPLAT_COLOURS: [Rgb; 5] = [
    [0.5, 0.5, 0.5],
    [2.0, 0.0, 0.0],
    [0.0, 0.0, 0.02],
    [1.2, 0.4, 0.05],
    [0.0, 0.0, 0.0],
];

/// The recording weights w of 5.4 (1 - a for the current path, a for the proposal).
pub const SPLAT_WEIGHTS: [f64; 3] = [1.0, 0.25, 0.0];

/// How close each channel must be in 5.4, relative to the largest channel expected.
pub const SPLAT_TOL: f64 = 1e-12;

/// What the library adds to the pixel for one recorded path of colour `f` with weight `w`:
/// a [`FilmRecorder`] splats `f / lum(f)` with weight `w` into a `width × height` film, which
/// is then scaled by `b P / N` as [`crate::mlt::driver::render_mlt`] scales its image.
fn library_splat(b: f64, width: usize, height: usize, n: u64, f: Rgb, w: f64) -> Rgb {
    let Ok(mut film) = Film::new(width, height) else {
        return [f64::NAN; 3];
    };
    let x = LightPath {
        vertices: Vec::new(),
        image: (0.5, 0.5),
        f: DVec3::from(f),
        lum: luminance(f),
    };
    FilmRecorder { film: &mut film }.record(&x, w);
    film.scale(b * (width * height) as f64 / n as f64);
    film.get(0, 0).unwrap_or([f64::NAN; 3])
}

/// A likely reason why `got` differs from `want` in 5.4.
fn splat_hint(b: f64, p: usize, n: u64, f: Rgb, w: f64, got: Rgb, want: Rgb) -> String {
    let y = luminance(f);
    let scale = w * b * p as f64 / n as f64;
    let matches = |c: [f64; 3]| {
        let m = c.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let differs = (0..3).any(|i| (want[i] - c[i]).abs() > 1e-6 * m);
        m > 0.0 && differs && (0..3).all(|i| (got[i] - c[i]).abs() <= 1e-9 * m)
    };
    let times = |s: f64| f.map(|c| c * s);
    if y == 0.0 {
        return "a path with lum(f) = 0 carries no light and adds nothing (return zero rather \
                than dividing by zero)"
            .into();
    }
    if w == 0.0 {
        return "a sample recorded with weight w = 0 adds nothing".into();
    }
    let hints: [(Rgb, &str); 8] = [
        (times(scale), "you left out the division by lum(f)"),
        (
            times(scale * y * y),
            "multiply f by 1 / lum(f), not by lum(f)",
        ),
        (
            times(scale / (y * p as f64)),
            "you left out the number of pixels P",
        ),
        (times(scale / (y * b)), "you left out b"),
        (times(scale * n as f64 / y), "you left out the 1 / N"),
        (times(scale / (y * w)), "you left out the weight w"),
        (
            times(scale * 3.0 / (f[0] + f[1] + f[2])),
            "lum(f) is the luminance 0.2126 R + 0.7152 G + 0.0722 B, not the mean of the channels",
        ),
        (
            times(scale / f.iter().fold(0.0f64, |m, &v| m.max(v))),
            "lum(f) is the luminance 0.2126 R + 0.7152 G + 0.0722 B, not the largest channel",
        ),
    ];
    for (c, why) in hints {
        if matches(c) {
            return why.into();
        }
    }
    "the sample adds w · b · P / N · f / lum(f)".into()
}

/// Exercise 5.4: the colour splat(b, P, N, f, w) that one recorded sample, a path of colour
/// `f` recorded with weight `w`, adds to its pixel in the final image:
/// w · b · P / N · f / lum(f) (zero for a path with lum(f) = 0).
///
/// Checks every combination of [`SPLAT_FILMS`], [`SPLAT_COLOURS`] and [`SPLAT_WEIGHTS`]
/// against what the library adds (a [`FilmRecorder`] splat into a film of that size, scaled
/// by `b P / N` as [`crate::mlt::driver::render_mlt`] scales its image), channel by channel
/// to [`SPLAT_TOL`] relative to the largest expected channel (exactly zero where zero is
/// expected).
pub fn check_splat(answer: fn(f64, usize, u64, Rgb, f64) -> Rgb) -> Verdict {
    for (b, width, height, n) in SPLAT_FILMS {
        let p = width * height;
        for f in SPLAT_COLOURS {
            for w in SPLAT_WEIGHTS {
                let got = answer(b, p, n, f, w);
                let want = library_splat(b, width, height, n, f, w);
                let m = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let ok =
                    (0..3).all(|i| !got[i].is_nan() && (got[i] - want[i]).abs() <= SPLAT_TOL * m);
                if !ok {
                    return wrong(format!(
                        "splat(b = {b}, pixels = {p}, mutations = {n}, f = {f:?}, w = {w}): you \
                         returned {got:?}, expected {want:?}; {}",
                        splat_hint(b, p, n, f, w, got, want)
                    ));
                }
            }
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Exercise 5.5: the bidirectional mutation's split sum
// ---------------------------------------------------------------------------------------

/// The image size of the Cornell box in 5.5.
const SPLIT_RESOLUTION: [u32; 2] = [24, 18];

/// The path spaces of 5.5 by their `max_depth`: unlimited, and one bounce (paths of at most
/// three vertices, which changes the probability of adding two edges).
pub const SPLIT_DEPTHS: [Option<u32>; 2] = [None, Some(1)];

/// The number of paths per path space in 5.5.
pub const SPLIT_PATHS: usize = 60;

/// How close (relative) T(x → y) must be in 5.5: the library multiplies `1 / lum(f / p)` by
/// `lum(f)`, which returns p to rounding (about 10⁻¹⁵).
pub const SPLIT_TOL: f64 = 1e-9;

/// A 3-vertex path x0 x1 x2 of the Cornell box with `f > 0`: a uniform image point, the
/// first diffuse surface it sees, and a uniform point on the light visible from it. `None`
/// after 10,000 failed tries (which the Cornell box never needs).
pub fn three_vertex_path(space: &PathSpace, r: &mut Rng) -> Option<LightPath> {
    for _ in 0..10_000 {
        let mut v = vec![Vertex::camera(space.scene.camera.origin())];
        if !space.extend_from_camera(&mut v, 1, r) || v[1].delta {
            continue;
        }
        let ls = space
            .lights
            .sample(space.scene, [uniform(r), uniform(r), uniform(r)]);
        let light = Vertex::on_light(space.scene, &ls);
        if !space.visible(&v[1], &light) {
            continue;
        }
        v.push(light);
        let mut path = LightPath {
            vertices: v,
            ..LightPath::default()
        };
        space.evaluate(&mut path);
        if path.lum > 0.0 {
            return Some(path);
        }
    }
    None
}

/// The ingredients of T(x → y) in 5.5: P_d, P_a, and the area densities at y1 of the two
/// splits (y1 sampled from the camera, y1 sampled from the light).
struct SplitParts {
    p_delete: f64,
    p_add: f64,
    p_add_unlimited: f64,
    camera: f64,
    light: f64,
    camera_solid_angle: f64,
    light_solid_angle: f64,
}

fn split_parts(space: &PathSpace, y: &[Vertex]) -> SplitParts {
    let w01 = (y[1].p - y[0].p).normalize();
    let w21 = (y[1].p - y[2].p).normalize();
    let camera_solid_angle = camera_pdf_dir(&space.scene.camera, w01);
    let light_solid_angle = light_pdf_dir(y[2].n_geo, w21);
    SplitParts {
        p_delete: deletion_probability(2, 2),
        p_add: addition_probability(2, 2, false, 2, space.max_vertices),
        p_add_unlimited: addition_probability(2, 2, false, 2, crate::mlt::path_space::MAX_VERTICES),
        camera: y[0].convert_density(camera_solid_angle, &y[1]),
        light: y[2].convert_density(light_solid_angle, &y[1]),
        camera_solid_angle,
        light_solid_angle,
    }
}

/// A likely reason why `got` differs from T(x → y) in 5.5.
fn split_hint(s: &SplitParts, got: f64, want: f64) -> String {
    let pp = s.p_delete * s.p_add;
    let half = 0.5 * (s.camera + s.light);
    let hints = [
        (
            pp * (s.camera + s.light),
            "you left out the 1/2: the new vertex is sampled from the camera side or from \
             the light side with probability 1/2 each",
        ),
        (
            pp * 0.5 * s.camera,
            "you left out the split in which y1 is sampled from the light",
        ),
        (
            pp * s.camera,
            "you left out the split in which y1 is sampled from the light (and the 1/2)",
        ),
        (
            pp * 0.5 * s.light,
            "you left out the split in which y1 is sampled from the camera",
        ),
        (
            pp * s.light,
            "you left out the split in which y1 is sampled from the camera (and the 1/2)",
        ),
        (
            half,
            "you left out the probabilities of choosing this deletion (P_d) and this addition \
             (P_a)",
        ),
        (
            s.p_add * half,
            "you left out the probability P_d of deleting these two edges",
        ),
        (
            s.p_delete * half,
            "you left out the probability P_a of adding two edges",
        ),
        (
            s.p_delete * s.p_add_unlimited * half,
            "P_a depends on the longest path the space allows: pass space.max_vertices",
        ),
        (
            pp * 0.5 * (s.camera_solid_angle + s.light_solid_angle),
            "the two densities are per solid angle: convert them to area at y1 (|cos θ1| / \
             |y1 - y0|², Vertex::convert_density)",
        ),
        (
            pp * 0.5 * (s.camera + s.light_solid_angle),
            "the light's density is per solid angle: convert it to area at y1",
        ),
        (
            pp * 0.5 * (s.camera_solid_angle + s.light),
            "the camera's density is per solid angle: convert it to area at y1",
        ),
    ];
    for (h, why) in hints {
        if near(got, h, 1e-6) && !near(h, want, 1e-6) {
            return why.into();
        }
    }
    "T(x → y) = P_d · P_a · (p_camera(y1) + p_light(y1)) / 2".into()
}

/// Exercise 5.5: T(x → y) = split_density(space, y) for the bidirectional mutation of a
/// 3-vertex path x0 x1 x2 that deletes both edges around x1 (l = 0, m = 2, kd = 2) and adds
/// two edges through a new vertex y1 (ka = 2):
/// P_d(kd = 2 | k = 2) · P_a(ka = 2 | kd = 2) · (p_camera(y1) + p_light(y1)) / 2, the two
/// densities in area measure at y1.
///
/// Checks [`SPLIT_PATHS`] paths of the Cornell box from [`three_vertex_path`] (fixed seed)
/// in each path space of [`SPLIT_DEPTHS`] against the forward density the library's
/// [`Bidirectional::densities`] hands to the chain (`split_sum · lum(f(y))` times the two
/// probabilities), to a relative [`SPLIT_TOL`].
pub fn check_split_density(answer: fn(&PathSpace<'_>, &[Vertex]) -> f64) -> Verdict {
    let scene = Scene::cornell_box(SPLIT_RESOLUTION)?;
    for (k, depth) in SPLIT_DEPTHS.into_iter().enumerate() {
        let space = PathSpace::new(&scene, depth);
        let mutation = Bidirectional::new(&space);
        let mut r = rng::stream(5, 10 + k as u64);
        let Some(mut x) = three_vertex_path(&space, &mut r) else {
            return wrong("split_density: no 3-vertex path of the Cornell box found".into());
        };
        for i in 0..SPLIT_PATHS {
            let Some(y) = three_vertex_path(&space, &mut r) else {
                return wrong("split_density: no 3-vertex path of the Cornell box found".into());
            };
            let Transition::Densities { forward: want, .. } = mutation.densities(&x, &y, 0, 2, 2)
            else {
                return wrong("split_density: the library returned no densities".into());
            };
            let got = answer(&space, &y.vertices);
            if !near(got, want, SPLIT_TOL) {
                let s = split_parts(&space, &y.vertices);
                let v = &y.vertices;
                return wrong(format!(
                    "split_density(space with max_vertices = {}, y) for path {i} with y0 = {}, \
                     y1 = {} (normal {}), y2 = {} (normal {}): you returned {got}, expected \
                     {want}; {}. Here P_d = {}, P_a = {}, p_camera(y1) = {} and p_light(y1) = {} \
                     (area measure)",
                    space.max_vertices,
                    v[0].p,
                    v[1].p,
                    v[1].n_geo,
                    v[2].p,
                    v[2].n_geo,
                    split_hint(&s, got, want),
                    s.p_delete,
                    s.p_add,
                    s.camera,
                    s.light
                ));
            }
            x = y;
        }
    }
    Ok(())
}

#[cfg(test)]
#[path = "../../tests/exercise_solutions/ch05.rs"]
mod solution;

#[cfg(test)]
#[path = "ch05_tests.rs"]
mod tests;
