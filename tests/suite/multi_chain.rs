//! The multi-chain perturbation: one-step stationarity against weighted BDPT candidates on
//! the glass scene, a wrong density that the test catches, and edge cases.
//!
//! **The stationarity test** is the one of `tests/suite/perturbations.rs`: BDPT draws candidate
//! paths `x_i` with weights `w_i` (each strategy's path weighted by `lum(w_{s,t} C_{s,t})`),
//! so `Σ w_i h(x_i)` estimates `∫ lum(f) h dμ`; one Metropolis–Hastings step of a mutation
//! with the right densities leaves `lum(f)` invariant, so the weighted change
//! `D = Σ w a (g(y) - g(x))` of any statistic `g` has mean zero. We test `D` against zero,
//! for `g` the one-hot vector of an image region with the Hotelling-type statistic
//! `Dᵀ S⁻¹ D` (chi-square), and for a scalar `g` by its standardised sum (normal). The BDPT
//! samples are independent; the strategies of one sample are summed before the squares are
//! taken. False-alarm rate 1e-3 per assertion (fixed seeds).
//!
//! The mutation applies to about 2% of the glass scene's weight and moves the image point by
//! about a pixel, so the image-region test has no power against wrong densities (measured:
//! p = 0.8 with symmetric densities on an 8 × 8 grid). The wrong densities are caught by the
//! drift of the quantity they get wrong instead: a chain with the densities multiplied by
//! `h(y)` (forward) and `h(x)` (reverse) is stationary for `f / h`, so `ln h` drifts down.

use crate::common::path_candidates::{
    check_proposals, find_path, image_region, not_applicable, scalar_drift, scene, stationarity,
};
use metropolis::mcmc::chain::Transition;
use metropolis::mlt::mutations::multi_chain::MultiChainPerturbation;
use metropolis::mlt::path_space::{LightPath, PathSpace};
use metropolis::rng;

const ALPHA: f64 = 1e-3;
const SIZE: u32 = 16;
const DEPTH: u32 = 6;
const SAMPLES: u64 = 50_000;

/// `ln Π p_d` of a path the mutation applies to (0 for the others, which never move). The
/// logarithm weights each change by how much it changes the wrong acceptance ratio
/// `Π p_d(x) / Π p_d(y)`, which gives the drift test its power.
fn log_middle_pdfs(m: &MultiChainPerturbation, x: &LightPath) -> f64 {
    MultiChainPerturbation::stop(&x.vertices).map_or(0.0, |s| m.middle_pdfs(&x.vertices, s).ln())
}

/// Eight proposals from each path the mutation applies to.
fn eight_if_applicable(x: &LightPath) -> usize {
    if MultiChainPerturbation::stop(&x.vertices).is_some() {
        8
    } else {
        0
    }
}

#[test]
fn multi_chain_perturbation_is_stationary_on_the_glass_scene() {
    let scene = scene("cornell-glass", SIZE);
    let space = PathSpace::new(&scene, Some(DEPTH));
    // Veach's defaults (r from 0.1 pixel to 5% of the diagonal, θ from 1e-4 to 0.1), and
    // larger turns.
    for (theta2, seed) in [(0.1, 21), (0.5, 22)] {
        let m = MultiChainPerturbation {
            theta2,
            ..MultiChainPerturbation::new(&space)
        };
        let o = stationarity(
            &space,
            SAMPLES,
            seed,
            16,
            &image_region(SIZE),
            &|_| 8,
            &|x, y, r| {
                let t = m.propose(x, y, r);
                if let Transition::Densities { forward: 0.0, .. } = t {
                    assert!(
                        MultiChainPerturbation::stop(&x.vertices).is_none(),
                        "an applicable path reported as not applicable: {t:?}"
                    );
                }
                t
            },
        );
        o.report(&format!(
            "multi-chain perturbation, θ2 = {theta2}, cornell-glass"
        ));
        assert!(o.p_value > ALPHA, "{o:?}");
        // The glass sphere's caustic and the floor seen through the sphere carry a share of
        // the image the mutation must reach.
        assert!(o.applicable_weight > 0.01, "{o:?}");
        assert!(o.applicable > 1000, "{o:?}");
    }
}

#[test]
fn multi_chain_perturbation_needs_the_middle_pdfs() {
    // Without 1/Π p_d the chain is stationary for f / Π p_d instead of f: Π p_d drifts down.
    // With it, no drift.
    let scene = scene("cornell-glass", SIZE);
    let space = PathSpace::new(&scene, Some(DEPTH));
    for wrong in [false, true] {
        let m = MultiChainPerturbation {
            leave_out_vertex_pdfs: wrong,
            ..MultiChainPerturbation::with_parameters(&space, 0.1, 1.0, 1e-4, 0.5).unwrap()
        };
        let g = |x: &LightPath| log_middle_pdfs(&m, x);
        let (z, p) = scalar_drift(
            &space,
            8 * SAMPLES,
            23,
            &g,
            &eight_if_applicable,
            &|x, y, r| m.propose(x, y, r),
        );
        println!(
            "multi-chain perturbation, 1/Π p_d left out: {wrong}: drift of ln Π p_d z = {z:.2}, p = {p:.3e}"
        );
        if wrong {
            assert!(p < ALPHA && z < 0.0, "without 1/Π p_d: z = {z}");
        } else {
            assert!(p > ALPHA, "with 1/Π p_d: z = {z}");
        }
    }
}

/// A glass-scene candidate the mutation applies to, regenerating up to the light
/// (`to_light`) or up to an inner vertex, with at least `middles` middle diffuse vertices.
fn applicable_path(space: &PathSpace, seed: u64, to_light: bool, middles: usize) -> LightPath {
    find_path(space, seed, &|x| {
        MultiChainPerturbation::stop(&x.vertices).is_some_and(|m| {
            (m == x.edges()) == to_light
                && (1..m).filter(|&d| !x.vertices[d].delta).count() >= middles
        })
    })
}

#[test]
fn paths_it_cannot_handle_are_impossible_proposals() {
    let scene = scene("cornell-glass", SIZE);
    let space = PathSpace::new(&scene, Some(DEPTH));
    let m = MultiChainPerturbation::new(&space);
    let mut r = rng::stream(24, 0);
    let mut y = LightPath::default();
    // No specular vertex: the lens perturbation's paths.
    let x = find_path(&space, 25, &|x| x.vertices.iter().all(|v| !v.delta));
    assert!(not_applicable(m.propose(&x, &mut y, &mut r), &y));
    // Glass seen first, then two diffuse vertices: x_{j+1} is not specular.
    let x = find_path(&space, 26, &|x| {
        x.vertices.len() > 3 && x.vertices[1].delta && {
            let j = (1..x.vertices.len())
                .find(|&i| !x.vertices[i].delta)
                .unwrap();
            j + 1 < x.vertices.len() && !x.vertices[j + 1].delta
        }
    });
    assert!(not_applicable(m.propose(&x, &mut y, &mut r), &y));
    // Only specular vertices between the camera and the light (j = k).
    let x = find_path(&space, 27, &|x| {
        let k = x.edges();
        k >= 2 && x.vertices[1..k].iter().all(|v| v.delta)
    });
    assert!(not_applicable(m.propose(&x, &mut y, &mut r), &y));
    // Both kinds of path it does handle propose something.
    for to_light in [true, false] {
        let x = applicable_path(&space, 28, to_light, 1);
        let t = m.propose(&x, &mut y, &mut r);
        assert!(!not_applicable(t, &y), "{to_light}: {t:?}");
    }
}

#[test]
fn tiny_and_huge_steps_give_valid_densities() {
    let scene = scene("cornell-glass", SIZE);
    let space = PathSpace::new(&scene, Some(DEPTH));
    let diagonal = (2.0f64).sqrt() * SIZE as f64;
    let pi = std::f64::consts::PI;
    // The defaults: the lens perturbation's radii and the caustic perturbation's angles.
    let d = MultiChainPerturbation::new(&space);
    assert!(d.r1 == 0.1 && (d.r2 - 0.05 * diagonal).abs() < 1e-12);
    assert!(d.theta1 == 1e-4 && d.theta2 == 0.1 && !d.leave_out_vertex_pdfs);
    // One specular chain into the light, one to an inner vertex, and two chains (two middle
    // vertices) into the light.
    for (to_light, middles, seed) in [(true, 1, 29), (false, 1, 30), (true, 2, 31)] {
        let x = applicable_path(&space, seed, to_light, middles);
        for (r1, r2, t1, t2, at_least) in [
            (1e-9, 1e-9, 1e-9, 1e-9, 0.99),
            (1e-9, diagonal, 1e-9, pi, 0.0),
            (diagonal, diagonal, pi, pi, 0.0),
            (0.1, 0.05 * diagonal, 1e-4, 0.1, 0.0),
        ] {
            let m = MultiChainPerturbation::with_parameters(&space, r1, r2, t1, t2).unwrap();
            let a = check_proposals(&x, 2000, &|x, y, r| m.propose(x, y, r));
            println!(
                "{} edges, {middles} middle vertices, m = k: {to_light}; r in [{r1:e}, {r2:e}], θ in [{t1:e}, {t2:e}]: accepted {a:.4}",
                x.edges()
            );
            assert!(a >= at_least, "{a}");
        }
    }
    // Bad parameters are errors that say what is wrong.
    for (r1, r2, t1, t2, what) in [
        (0.0, 1.0, 0.1, 0.2, "r1"),
        (2.0, 1.0, 0.1, 0.2, "r1"),
        (f64::NAN, 1.0, 0.1, 0.2, "r1"),
        (1.0, f64::INFINITY, 0.1, 0.2, "r1"),
        (0.1, 1.0, 0.0, 0.2, "θ1"),
        (0.1, 1.0, 0.5, 0.2, "θ1"),
        (0.1, 1.0, 0.1, 4.0, "θ1"),
        (0.1, 1.0, f64::NAN, 0.2, "θ1"),
    ] {
        let e = MultiChainPerturbation::with_parameters(&space, r1, r2, t1, t2).unwrap_err();
        assert!(
            e.contains("multi-chain perturbation") && e.contains(what),
            "{e}"
        );
    }
}

#[test]
fn proposals_reuse_the_vertex_buffer() {
    let scene = scene("cornell-glass", SIZE);
    let space = PathSpace::new(&scene, Some(DEPTH));
    let x = applicable_path(&space, 31, true, 2);
    let m = MultiChainPerturbation::new(&space);
    let mut y = LightPath::default();
    y.vertices.reserve(space.max_vertices);
    let buffer = y.vertices.as_ptr();
    let mut r = rng::stream(32, 0);
    for _ in 0..1000 {
        m.propose(&x, &mut y, &mut r);
        assert_eq!(
            y.vertices.as_ptr(),
            buffer,
            "a proposal reallocated the vertices"
        );
    }
}

/// `ln T(x → ·)` up to a constant: the logarithm of the density the mutation reports for
/// a path it applies to (0 for the others, which never move).
fn log_density(m: &MultiChainPerturbation, x: &LightPath) -> f64 {
    match MultiChainPerturbation::stop(&x.vertices) {
        Some(s) => match m.densities(x, x, s) {
            Transition::Densities { reverse, .. } => reverse.ln(),
            Transition::Symmetric => 0.0,
        },
        None => 0.0,
    }
}

#[test]
fn multi_chain_perturbation_with_symmetric_densities_fails_the_test() {
    // Symmetric densities leave out the Jacobian from the image point and the turned
    // directions to the path's vertices, which makes the chain stationary for f · T(x → ·)
    // instead of f: ln T drifts up. With the right densities it does not. (The image-region test has no power against this: the
    // mutation applies to 2% of the weight and moves the image point by about a pixel.)
    let scene = scene("cornell-glass", SIZE);
    let space = PathSpace::new(&scene, Some(DEPTH));
    let m = MultiChainPerturbation::with_parameters(&space, 0.1, 1.0, 1e-4, 0.5).unwrap();
    let g = |x: &LightPath| log_density(&m, x);
    for symmetric in [false, true] {
        let (z, p) = scalar_drift(
            &space,
            4 * SAMPLES,
            33,
            &g,
            &eight_if_applicable,
            &|x, y, r| match m.propose(x, y, r) {
                Transition::Densities { forward, .. } if symmetric && forward > 0.0 => {
                    Transition::Symmetric
                }
                t => t,
            },
        );
        println!(
            "multi-chain perturbation, symmetric densities: {symmetric}: drift of ln T z = {z:.2}, p = {p:.3e}"
        );
        if symmetric {
            assert!(p < ALPHA && z > 0.0, "symmetric densities: z = {z}");
        } else {
            assert!(p > ALPHA, "the right densities: z = {z}");
        }
    }
}
