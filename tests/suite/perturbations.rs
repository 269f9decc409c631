//! The lens perturbation, the caustic perturbation and the lens subpath mutation: one-step
//! stationarity against weighted BDPT candidates, acceptance rates, and edge cases.
//!
//! **The stationarity test.** BDPT draws candidate paths `x_i` with weights `w_i` (each
//! strategy's path, weighted by `lum(w_{s,t} C_{s,t})`), so `Σ w_i h(x_i)` is an unbiased
//! estimate of `∫ lum(f) h dμ` for any `h`. One Metropolis–Hastings step of a mutation with
//! the right densities leaves `lum(f)` invariant: with `a_i` the acceptance of the proposal
//! `y_i`, `h(x) = E[a (g(y) - g(x))]` has `∫ lum(f) h = 0` for any statistic `g`. We take
//! `g` = the one-hot vector of a region (of the image, or of the floor for caustics), sum
//! `d = w a (g(y) - g(x))` over each BDPT sample's strategies (the samples are independent,
//! the strategies of one sample are not), and test `D = Σ d` against zero with the
//! Hotelling-type statistic `Dᵀ S⁻¹ D`, `S = Σ d dᵀ`, over the regions minus one (the
//! components of `d` sum to zero), which is chi-square under the hypothesis. False-alarm
//! rate 1e-3 (fixed seeds: a correct mutation fails for about one seed in a thousand).

use crate::common::path_candidates::{
    check_proposals, find_path, image_region, not_applicable, scalar_drift, scene, stationarity,
};
use metropolis::mcmc::chain::Transition;
use metropolis::mlt::mutations::caustic::CausticPerturbation;
use metropolis::mlt::mutations::lens::LensPerturbation;
use metropolis::mlt::mutations::lens_subpath::LensSubpath;
use metropolis::mlt::path_space::{LightPath, Lobes, PathSpace};
use metropolis::rng;

const ALPHA: f64 = 1e-3;

/// `x1`'s region on the glass scene's floor (y = -1) in a 4 × 4 grid over the sphere's
/// caustic, and one region for everything else.
fn floor_region(x: &LightPath) -> usize {
    let p = x.vertices[1].p;
    if (p.y + 1.0).abs() > 1e-6 {
        return 16;
    }
    // Half the caustic's weight has x and z in [0.28, 0.44] (measured on BDPT candidates):
    // a 4 × 4 grid of 0.08 cells over [0.21, 0.53]².
    let (i, j) = ((p.x - 0.21) / 0.08, (p.z - 0.21) / 0.08);
    if !(0.0..4.0).contains(&i) || !(0.0..4.0).contains(&j) {
        return 16;
    }
    i as usize + 4 * j as usize
}

fn once(_: &LightPath) -> usize {
    1
}

const SIZE: u32 = 16;
const DEPTH: u32 = 4;

#[test]
fn lens_perturbation_is_stationary_on_the_cornell_box() {
    let scene = scene("cornell-box", SIZE);
    let space = PathSpace::new(&scene, Some(DEPTH));
    let m = LensPerturbation::new(&space);
    let o = stationarity(
        &space,
        100_000,
        1,
        16,
        &image_region(SIZE),
        &once,
        &|x, y, r| m.propose(x, y, r),
    );
    o.report("lens perturbation, cornell-box");
    assert!(o.p_value > ALPHA, "{o:?}");
    // Every Cornell-box path (no specular vertices) is one the lens perturbation handles.
    assert_eq!(o.applicable, o.candidates);
}

#[test]
fn lens_perturbation_is_stationary_on_the_glass_scene() {
    let scene = scene("cornell-glass", SIZE);
    let space = PathSpace::new(&scene, Some(DEPTH));
    let m = LensPerturbation::new(&space);
    let o = stationarity(
        &space,
        100_000,
        2,
        16,
        &image_region(SIZE),
        &once,
        &|x, y, r| m.propose(x, y, r),
    );
    o.report("lens perturbation, cornell-glass");
    assert!(o.p_value > ALPHA, "{o:?}");
    assert!(
        o.applicable < o.candidates,
        "some glass paths are not applicable"
    );
}

#[test]
fn lens_perturbation_with_symmetric_densities_fails_the_test() {
    // Symmetric densities leave out the Jacobian from the image point to y_j: wrong.
    let scene = scene("cornell-box", SIZE);
    let space = PathSpace::new(&scene, Some(DEPTH));
    let m = LensPerturbation::with_radii(&space, 0.1, 8.0).unwrap();
    let o = stationarity(
        &space,
        60_000,
        1,
        16,
        &image_region(SIZE),
        &once,
        &|x, y, r| match m.propose(x, y, r) {
            Transition::Densities { forward, .. } if forward > 0.0 => Transition::Symmetric,
            t => t,
        },
    );
    o.report("lens perturbation with symmetric densities");
    assert!(o.p_value < ALPHA, "{o:?}");
}

/// The product of the probabilities with which `bsdf::sample_f` would pick the lobes of the
/// specular vertices before `x`'s first non-specular one (1 if there are none).
fn eye_lobe_probability(space: &PathSpace, x: &LightPath) -> f64 {
    let xv = &x.vertices;
    let j = LensPerturbation::junction(xv).unwrap_or(0);
    let mut p = 1.0;
    for i in 1..j {
        let n = xv[i].n_geo;
        let wo = (xv[i - 1].p - xv[i].p).normalize();
        let wi = (xv[i + 1].p - xv[i].p).normalize();
        let m = &space.scene.materials[xv[i].material.unwrap() as usize];
        if let metropolis::render::material::Surface::Dielectric { eta } = m.surface {
            let r = metropolis::render::bsdf::fresnel_dielectric(wo.dot(n), eta);
            p *= if wo.dot(n) * wi.dot(n) > 0.0 {
                r
            } else {
                1.0 - r
            };
        }
    }
    p
}

#[test]
fn lens_perturbation_lobes_forced_is_stationary_and_sampled_is_not() {
    // The wrong densities (sampled lobes) multiply T by the lobe probabilities ΠP of the
    // eye's specular vertices, which makes the chain stationary for f / ΠP instead of f:
    // ΠP drifts down. Measure its drift on the glass scene (only paths whose x1 is
    // specular can change it; 16 proposals from each).
    let scene = scene("cornell-glass", SIZE);
    let space = PathSpace::new(&scene, Some(DEPTH));
    let g = |x: &LightPath| eye_lobe_probability(&space, x);
    let repeats = |x: &LightPath| if x.vertices[1].delta { 16 } else { 0 };
    for (lobes, seed) in [(Lobes::Forced, 7), (Lobes::Sampled, 7)] {
        let m = LensPerturbation {
            lobes,
            ..LensPerturbation::with_radii(&space, 0.1, 8.0).unwrap()
        };
        let (z, p) = scalar_drift(&space, 100_000, seed, &g, &repeats, &|x, y, r| {
            m.propose(x, y, r)
        });
        println!("lens perturbation, {lobes:?} lobes: drift of ΠP z = {z:.2}, p = {p:.3e}");
        if lobes == Lobes::Forced {
            assert!(p > ALPHA, "forced lobes: z = {z}");
        } else {
            assert!(p < ALPHA, "sampled lobes: z = {z}");
        }
    }
}

#[test]
fn caustic_perturbation_is_stationary_on_the_glass_scene() {
    let scene = scene("cornell-glass", SIZE);
    let space = PathSpace::new(&scene, Some(DEPTH));
    let repeats = |_: &LightPath| 32;
    for (theta2, seed) in [(0.1, 3), (0.5, 6)] {
        let m = CausticPerturbation::with_angles(&space, 1e-4, theta2).unwrap();
        let o = stationarity(
            &space,
            200_000,
            seed,
            17,
            &floor_region,
            &repeats,
            &|x, y, r| m.propose(x, y, r),
        );
        o.report(&format!(
            "caustic perturbation, θ2 = {theta2}, cornell-glass"
        ));
        assert!(o.p_value > ALPHA, "{o:?}");
        assert!(o.applicable > 1000, "{o:?}");
    }
}

/// The junction's direction density `p_j` of a path the caustic perturbation applies to (0
/// for the others).
fn junction_pdf(m: &CausticPerturbation, x: &LightPath) -> f64 {
    CausticPerturbation::junction(&x.vertices).map_or(0.0, |j| m.junction_pdf(&x.vertices, j))
}

#[test]
fn caustic_perturbation_needs_the_junction_pdf() {
    // Without 1/p_j the chain is stationary for f/p_j instead of f: p_j drifts down. With
    // it, no drift.
    let scene = scene("cornell-glass", SIZE);
    let space = PathSpace::new(&scene, Some(DEPTH));
    let repeats = |_: &LightPath| 32;
    for wrong in [false, true] {
        let m = CausticPerturbation {
            leave_out_junction_pdf: wrong,
            ..CausticPerturbation::with_angles(&space, 1e-4, 0.5).unwrap()
        };
        let g = |x: &LightPath| junction_pdf(&m, x);
        let (z, p) = scalar_drift(&space, 200_000, 6, &g, &repeats, &|x, y, r| {
            m.propose(x, y, r)
        });
        println!(
            "caustic perturbation, 1/p_j left out: {wrong}: drift of p_j z = {z:.2}, p = {p:.3e}"
        );
        if wrong {
            assert!(p < ALPHA && z < 0.0, "without 1/p_j: z = {z}");
        } else {
            assert!(p > ALPHA, "with 1/p_j: z = {z}");
        }
    }
}

#[test]
fn caustic_perturbation_with_symmetric_densities_fails_the_test() {
    let scene = scene("cornell-glass", SIZE);
    let space = PathSpace::new(&scene, Some(DEPTH));
    let m = CausticPerturbation::with_angles(&space, 1e-4, 0.5).unwrap();
    let o = stationarity(
        &space,
        200_000,
        6,
        17,
        &floor_region,
        &|_| 32,
        &|x, y, r| match m.propose(x, y, r) {
            Transition::Densities { forward, .. } if forward > 0.0 => Transition::Symmetric,
            t => t,
        },
    );
    o.report("caustic perturbation with symmetric densities");
    assert!(o.p_value < ALPHA, "{o:?}");
}

#[test]
fn lens_subpath_is_stationary_on_both_scenes() {
    for (name, seed) in [("cornell-box", 4), ("cornell-glass", 5)] {
        let scene = scene(name, SIZE);
        let space = PathSpace::new(&scene, Some(DEPTH));
        let m = LensSubpath::new(&space);
        let o = stationarity(
            &space,
            50_000,
            seed,
            16,
            &image_region(SIZE),
            &once,
            &|x, y, r| m.propose(x, y, r),
        );
        o.report(&format!("lens subpath, {name}"));
        assert!(o.p_value > ALPHA, "{name}: {o:?}");
    }
}

#[test]
fn lens_subpath_with_a_wrong_density_fails_the_test() {
    let scene = scene("cornell-box", SIZE);
    let space = PathSpace::new(&scene, Some(DEPTH));
    let m = LensSubpath::new(&space);
    let o = stationarity(
        &space,
        30_000,
        4,
        16,
        &image_region(SIZE),
        &once,
        &|x, y, r| match m.propose(x, y, r) {
            Transition::Densities { forward, .. } if forward > 0.0 => Transition::Symmetric,
            t => t,
        },
    );
    o.report("lens subpath with symmetric densities");
    assert!(o.p_value < ALPHA, "{o:?}");
}

#[test]
fn paths_a_mutation_cannot_handle_are_impossible_proposals() {
    let scene = scene("cornell-glass", SIZE);
    let space = PathSpace::new(&scene, Some(DEPTH));
    let mut r = rng::stream(9, 0);
    let mut y = LightPath::default();
    // x1 diffuse, x2 glass: no lens move can reconnect to a specular x2.
    let x = find_path(&space, 10, &|x| {
        x.vertices.len() > 3 && !x.vertices[1].delta && x.vertices[2].delta
    });
    let lens = LensPerturbation::new(&space);
    let subpath = LensSubpath::new(&space);
    let caustic = CausticPerturbation::new(&space);
    assert!(not_applicable(lens.propose(&x, &mut y, &mut r), &y));
    assert!(not_applicable(subpath.propose(&x, &mut y, &mut r), &y));
    // ... and the caustic perturbation handles it (x_j after x2's glass chain).
    assert!(!not_applicable(caustic.propose(&x, &mut y, &mut r), &y));
    // x1 specular: no caustic perturbation; a path without glass: none either.
    let x = find_path(&space, 11, &|x| x.vertices[1].delta);
    assert!(not_applicable(caustic.propose(&x, &mut y, &mut r), &y));
    let x = find_path(&space, 12, &|x| x.vertices.iter().all(|v| !v.delta));
    assert!(not_applicable(caustic.propose(&x, &mut y, &mut r), &y));
    assert!(!not_applicable(lens.propose(&x, &mut y, &mut r), &y));
}

#[test]
fn an_all_specular_eye_path_is_perturbed_and_regenerated() {
    // x0 → glass … glass → light: the lens perturbation's j is k and y must end on the light.
    let scene = scene("cornell-glass", SIZE);
    let space = PathSpace::new(&scene, Some(DEPTH));
    let x = find_path(&space, 14, &|x| {
        let k = x.edges();
        k >= 2 && x.vertices[1..k].iter().all(|v| v.delta)
    });
    assert_eq!(LensPerturbation::junction(&x.vertices), Some(x.edges()));
    let tiny = LensPerturbation::with_radii(&space, 1e-9, 1e-9).unwrap();
    let a = check_proposals(&x, 2000, &|x, y, r| tiny.propose(x, y, r));
    println!(
        "all-specular eye path of {} edges: tiny lens steps accepted {a:.4}",
        x.edges()
    );
    assert!(
        a > 0.99,
        "a step of 1e-9 pixel changes next to nothing: {a}"
    );
    let lens = LensPerturbation::new(&space);
    let a = check_proposals(&x, 2000, &|x, y, r| lens.propose(x, y, r));
    println!("  default lens steps accepted {a:.4}");
    let subpath = LensSubpath::new(&space);
    let a = check_proposals(&x, 2000, &|x, y, r| subpath.propose(x, y, r));
    println!("  lens subpaths accepted {a:.4}");
    assert!(a > 0.0, "some new lens subpaths reach the light");
    let mut y = LightPath::default();
    let caustic = CausticPerturbation::new(&space);
    assert!(not_applicable(
        caustic.propose(&x, &mut y, &mut rng::stream(1, 1)),
        &y
    ));
}

#[test]
fn tiny_and_huge_steps_give_valid_densities() {
    let glass = scene("cornell-glass", SIZE);
    let space = PathSpace::new(&glass, Some(DEPTH));
    let diagonal = (2.0f64).sqrt() * SIZE as f64;
    let diffuse = find_path(&space, 15, &|x| {
        x.edges() >= 3 && x.vertices.iter().all(|v| !v.delta)
    });
    let caustic_path = find_path(&space, 16, &|x| {
        CausticPerturbation::junction(&x.vertices).is_some()
    });
    for (r1, r2, at_least) in [
        (1e-9, 1e-9, 0.99),
        (1e-9, diagonal, 0.0),
        (diagonal, diagonal, 0.0),
    ] {
        let m = LensPerturbation::with_radii(&space, r1, r2).unwrap();
        let a = check_proposals(&diffuse, 2000, &|x, y, r| m.propose(x, y, r));
        println!("lens r1 = {r1:e}, r2 = {r2:e}: accepted {a:.4}");
        assert!(a >= at_least, "{a}");
    }
    // The defaults: Veach's 0.1 pixel to 5% of the diagonal, and 1e-4 to 0.1 radians.
    let d = LensPerturbation::new(&space);
    assert!(d.r1 == 0.1 && (d.r2 - 0.05 * diagonal).abs() < 1e-12 && d.lobes == Lobes::Forced);
    let d = CausticPerturbation::new(&space);
    assert!(d.theta1 == 1e-4 && d.theta2 == 0.1 && !d.leave_out_junction_pdf);
    let pi = std::f64::consts::PI;
    for (t1, t2, at_least) in [(1e-9, 1e-9, 0.99), (1e-9, pi, 0.0), (pi, pi, 0.0)] {
        let m = CausticPerturbation::with_angles(&space, t1, t2).unwrap();
        let a = check_proposals(&caustic_path, 2000, &|x, y, r| m.propose(x, y, r));
        println!("caustic θ1 = {t1:e}, θ2 = {t2:e}: accepted {a:.4}");
        assert!(a >= at_least, "{a}");
    }
    // Bad parameters are errors that say what is wrong.
    for (r1, r2) in [
        (0.0, 1.0),
        (2.0, 1.0),
        (f64::NAN, 1.0),
        (1.0, f64::INFINITY),
    ] {
        let e = LensPerturbation::with_radii(&space, r1, r2).unwrap_err();
        assert!(e.contains("lens perturbation") && e.contains("r1"), "{e}");
    }
    for (t1, t2) in [(0.0, 1.0), (0.5, 0.1), (0.1, 4.0), (f64::NAN, 1.0)] {
        let e = CausticPerturbation::with_angles(&space, t1, t2).unwrap_err();
        assert!(e.contains("caustic perturbation"), "{e}");
    }
}

#[test]
fn proposals_reuse_the_vertex_buffer() {
    let scene = scene("cornell-glass", SIZE);
    let space = PathSpace::new(&scene, Some(DEPTH));
    let x = find_path(&space, 17, &|x| {
        CausticPerturbation::junction(&x.vertices).is_some()
    });
    let lens = LensPerturbation::new(&space);
    let caustic = CausticPerturbation::new(&space);
    let subpath = LensSubpath::new(&space);
    let mut y = LightPath::default();
    y.vertices.reserve(space.max_vertices);
    let buffer = y.vertices.as_ptr();
    let mut r = rng::stream(18, 0);
    for _ in 0..1000 {
        lens.propose(&x, &mut y, &mut r);
        caustic.propose(&x, &mut y, &mut r);
        subpath.propose(&x, &mut y, &mut r);
        assert_eq!(
            y.vertices.as_ptr(),
            buffer,
            "a proposal reallocated the vertices"
        );
    }
}
