//! Chapter 3's image estimator on an analytic L(u, v, t), independent of the ray tracer:
//! unbiasedness against the exact pixel integrals, stationarity of the perturbation on
//! (u, v, t), independence of the thread count, and the extremes.

use metropolis::film::{Rgb, luminance};
use metropolis::mcmc::chain::Mutation;
use metropolis::mcmc::recording::Recording;
use metropolis::motion_blur::image_chain::{
    self, Filter, ImageFunction, ImageMutation, ImageSample, ImageTarget, MetropolisConfig,
    UniformPerturbation,
};
use metropolis::rng::{self, Rng};
use metropolis::stats::gof;
use metropolis::stats::histogram::Histogram;

use crate::common::{Analytic, COLOUR, one_step_p_values};

fn config(seed: u64) -> MetropolisConfig {
    MetropolisConfig {
        bootstrap: 4096,
        chains: 16,
        mutations: 20_000,
        p_new: 0.1,
        perturbation: UniformPerturbation::new(2.0, 0.1).unwrap(),
        recording: Recording::ExpectedValues,
        filter: Filter::Box,
        seed,
    }
}

#[test]
fn the_metropolis_image_is_unbiased_on_an_analytic_target() {
    let img = Analytic { w: 16, h: 12 };
    let k = 16;
    let renders: Vec<_> = (0..k)
        .map(|s| image_chain::render_metropolis(&img, &config(100 + s), &|_| {}).unwrap())
        .collect();
    // Regions: the top and the bottom of the lit right half, and its left half (the black
    // left half of the image is checked pixel by pixel below)
    let regions: [(usize, usize, usize, usize); 3] =
        [(8, 16, 0, 6), (8, 16, 6, 12), (8, 12, 0, 12)];
    // ANCHOR: unbiased_regions
    for (x0, x1, y0, y1) in regions {
        let exact: f64 = (x0..x1)
            .flat_map(|x| (y0..y1).map(move |y| (x, y)))
            .map(|(x, y)| img.pixel(x, y))
            .sum();
        let est: Vec<f64> = renders
            .iter()
            .map(|r| {
                (x0..x1)
                    .flat_map(|x| (y0..y1).map(move |y| (x, y)))
                    .map(|(x, y)| r.film.get(x, y).unwrap()[0])
                    .sum::<f64>()
            })
            .collect();
        let mean = est.iter().sum::<f64>() / k as f64;
        let var = est.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (k - 1) as f64;
        let se = (var / k as f64).sqrt();
        // Student t with 15 dof: P(|t| > 5) = 1.6e-4 per region
        assert!(
            (mean - exact).abs() < 5.0 * se,
            "region {x0}..{x1} x {y0}..{y1}: {mean} +- {se} vs {exact}"
        );
        assert!(se < 0.02 * exact, "no power: se {se} for {exact}");
    }
    // ANCHOR_END: unbiased_regions
    // The black half gets exactly nothing
    for r in &renders {
        for x in 0..8 {
            for y in 0..12 {
                assert_eq!(r.film.get(x, y).unwrap(), [0.0; 3]);
            }
        }
    }
    // b = ∫ luminance(L) over Ω, within its standard error
    let b_exact = luminance(COLOUR)
        * (0..16)
            .flat_map(|x| (0..12).map(move |y| (x, y)))
            .map(|(x, y)| img.pixel(x, y))
            .sum::<f64>();
    let r = &renders[0];
    assert!(
        (r.b - b_exact).abs() < 5.0 * r.b_std_error,
        "b {} +- {} vs {b_exact}",
        r.b,
        r.b_std_error
    );
    assert_eq!(r.samples, 4096 + 16 * 20_000);
}

#[test]
fn the_stratified_image_is_unbiased_too() {
    let img = Analytic { w: 16, h: 12 };
    let film = image_chain::render_stratified(&img, 64, 1).unwrap();
    let (mut est, mut exact) = (0.0, 0.0);
    for x in 0..16 {
        for y in 0..12 {
            est += film.get(x, y).unwrap()[1];
            exact += COLOUR[1] * img.pixel(x, y);
        }
    }
    // 64 strata per pixel: the total's relative error is far below 1%
    assert!((est - exact).abs() < 0.005 * exact, "{est} vs {exact}");
    assert!(image_chain::render_stratified(&img, 0, 1).is_err());
}

#[test]
fn the_image_does_not_depend_on_the_number_of_threads() {
    let img = Analytic { w: 16, h: 12 };
    let cfg = MetropolisConfig {
        chains: 24,
        mutations: 2000,
        ..config(5)
    };
    // ANCHOR: threads
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| image_chain::render_metropolis(&img, &cfg, &|_| {}).unwrap())
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.film.pixels(), b.film.pixels());
    // ANCHOR_END: threads
}

// ANCHOR: perturbation_stationary
#[test]
fn the_perturbation_keeps_f_stationary() {
    for (du, dt, seed) in [
        (8.0, 0.01, 1),
        (2.0, 0.3, 2),
        (1e-9, 1e-9, 3),
        (1e9, 1e9, 4),
    ] {
        let p = one_step_p_values(
            ImageMutation::Perturb(UniformPerturbation::new(du, dt).unwrap()),
            seed,
        );
        for (axis, pv) in ["u", "v", "t"].iter().zip(p) {
            assert!(pv > 1e-3, "du {du}, dt {dt}: {axis} marginal p = {pv}");
        }
    }
}
// ANCHOR_END: perturbation_stationary

// ANCHOR: clamped
/// The perturbation with its proposals clamped onto Ω instead of rejected: the mass that
/// would have left Ω piles up on the border, so T(x → y) ≠ T(y → x) there.
#[derive(Clone)]
struct Clamped(UniformPerturbation);

impl Mutation<ImageSample> for Clamped {
    fn name(&self) -> &str {
        "clamped perturbation"
    }
    fn propose(
        &self,
        x: &ImageSample,
        y: &mut ImageSample,
        rng: &mut Rng,
    ) -> metropolis::mcmc::chain::Transition {
        let t = ImageMutation::Perturb(self.0).propose(x, y, rng);
        y.u = y.u.clamp(0.0, 64.0);
        y.v = y.v.clamp(0.0, 48.0);
        y.t = y.t.clamp(0.0, 1.0);
        t
    }
}

#[test]
fn a_clamping_perturbation_is_caught() {
    let p = one_step_p_values(Clamped(UniformPerturbation::new(2.0, 0.3).unwrap()), 2);
    assert!(
        p[2] < 1e-9,
        "clamping t passed the stationarity test: p = {:?}",
        p
    );
}
// ANCHOR_END: clamped

#[test]
fn the_perturbation_density_matches_its_proposals() {
    let m = UniformPerturbation::new(8.0, 0.01).unwrap();
    let x = ImageSample {
        u: 30.0,
        v: 20.0,
        t: 0.5,
        ..Default::default()
    };
    let mut r = rng::stream(6, 0);
    let mut y = x;
    let mut hu = Histogram::new(22.0, 38.0, 16).unwrap();
    let mut ht = Histogram::new(0.49, 0.51, 16).unwrap();
    let n = 200_000;
    for _ in 0..n {
        ImageMutation::Perturb(m).propose(&x, &mut y, &mut r);
        assert!(m.density(&x, &y) > 0.0);
        hu.add(y.u, 1.0);
        ht.add(y.t, 1.0);
    }
    let flat = vec![1.0 / 16.0; 16];
    for h in [&hu, &ht] {
        let p = gof::chi_square(&h.counts_f64(), &flat, n as f64)
            .unwrap()
            .p_value;
        assert!(p > 1e-3, "p = {p}");
    }
    let far = ImageSample { u: 39.0, ..x };
    assert_eq!(m.density(&x, &far), 0.0);
    assert!((m.density(&x, &x) - 1.0 / (8.0 * 64.0 * 0.01)).abs() < 1e-9);
}

#[test]
fn borders_and_black_images() {
    let img = Analytic { w: 16, h: 12 };
    let target = ImageTarget::new(&img);
    for (u, v, t) in [
        (16.0, 12.0, 1.0),
        (16.0, 0.0, 0.0),
        (8.0, 6.0, 0.0),
        (0.0, 0.0, 0.0),
    ] {
        let mut s = ImageSample {
            u,
            v,
            t,
            ..Default::default()
        };
        let f = metropolis::mcmc::chain::Target::eval(&target, &mut s);
        assert!(f.is_finite() && f >= 0.0, "{u} {v} {t}: {f}");
    }
    let mut outside = ImageSample {
        u: 16.0 + 1e-9,
        v: 1.0,
        t: 0.5,
        ..Default::default()
    };
    assert_eq!(
        metropolis::mcmc::chain::Target::eval(&target, &mut outside),
        0.0
    );
    struct Black;
    impl ImageFunction for Black {
        fn width(&self) -> usize {
            8
        }
        fn height(&self) -> usize {
            8
        }
        fn radiance(&self, _: f64, _: f64, _: f64) -> Rgb {
            [0.0; 3]
        }
    }
    let e = image_chain::render_metropolis(&Black, &config(1), &|_| {})
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("b = 0"), "{e}");
    assert!(UniformPerturbation::new(0.0, 0.1).is_err());
    assert!(UniformPerturbation::new(1.0, f64::NAN).is_err());
}
