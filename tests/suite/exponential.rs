//! Chapter 4's exponential perturbation: its step lengths against their exact distribution,
//! its stationarity on the analytic image at ordinary and extreme sizes, two wrong variants
//! that the stationarity test catches, bad parameters, and a render with its diagnostics.
//!
//! Every statistical check uses a fixed seed; the false-alarm rate of each is stated at it.

use metropolis::exponential::ExponentialPerturbation;
use metropolis::mcmc::chain::{Mutation, Transition};
use metropolis::mcmc::recording::Recording;
use metropolis::motion_blur::image_chain::{
    self, DiagnosticsConfig, Filter, ImageMutation, ImageSample, MetropolisConfig,
};
use metropolis::rng::{self, Rng};
use metropolis::stats::gof;

use crate::common::{Analytic, COLOUR, one_step_p_values};

/// Step lengths and time-step sizes of `n` proposals of `m`.
fn sizes(m: &ExponentialPerturbation, n: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut r = rng::stream(seed, 0);
    (0..n)
        .map(|_| {
            let (du, dv, dt) = m.sample_offset(&mut r);
            (du.hypot(dv), dt.abs())
        })
        .unzip()
}

// ANCHOR: ks_radius
#[test]
fn step_lengths_follow_their_exact_distribution() {
    // KS at alpha = 1e-3 per check: 6 checks, a false alarm in fewer than 1 run in 160
    for (i, m) in [
        ExponentialPerturbation::new(0.1, 16.0, 1e-4, 0.1).unwrap(),
        ExponentialPerturbation::new(1e-6, 400.0, 1e-6, 1.0).unwrap(),
        ExponentialPerturbation::new(3.0, 3.5, 0.2, 0.25).unwrap(),
    ]
    .iter()
    .enumerate()
    {
        let (r, t) = sizes(m, 50_000, 10 + i as u64);
        let pr = gof::ks(&r, |x| m.radius_cdf(x)).unwrap().p_value;
        let pt = gof::ks(&t, |x| m.time_step_cdf(x)).unwrap().p_value;
        assert!(pr > 1e-3, "{m:?}: KS p of r = {pr}");
        assert!(pt > 1e-3, "{m:?}: KS p of |dt| = {pt}");
    }
}
// ANCHOR_END: ks_radius

#[test]
fn the_ks_test_tells_log_uniform_from_uniform_lengths() {
    // Power: the lengths are not uniform on [r_min, r_max], and KS says so
    let m = ExponentialPerturbation::new(0.1, 16.0, 1e-4, 0.1).unwrap();
    let (r, _) = sizes(&m, 50_000, 3);
    let uniform = |x: f64| ((x - 0.1) / 15.9).clamp(0.0, 1.0);
    let p = gof::ks(&r, uniform).unwrap().p_value;
    assert!(p < 1e-9, "uniform lengths not rejected: p = {p}");
}

#[test]
fn a_fixed_radius_gives_exactly_that_length() {
    let m = ExponentialPerturbation::new(2.5, 2.5, 0.05, 0.05).unwrap();
    let (r, t) = sizes(&m, 1000, 4);
    assert!(r.iter().all(|&x| (x - 2.5).abs() < 1e-12), "{r:?}");
    assert!(t.iter().all(|&x| x == 0.05));
    // Both signs of dt, both halves of the circle
    let mut g = rng::stream(4, 1);
    let offsets: Vec<_> = (0..1000).map(|_| m.sample_offset(&mut g)).collect();
    assert!(offsets.iter().any(|o| o.2 < 0.0) && offsets.iter().any(|o| o.2 > 0.0));
    assert!(offsets.iter().any(|o| o.0 < 0.0) && offsets.iter().any(|o| o.0 > 0.0));
}

// ANCHOR: exponential_stationary
#[test]
fn the_exponential_mutation_keeps_f_stationary() {
    // The analytic image is 64 x 48 pixels (diagonal 80). Chi-square of the u, v and t
    // marginals after one step from exact samples, each at alpha = 1e-3: 21 checks, a false
    // alarm in about 1 run in 50 at most; the seeds are fixed, so a run is repeatable.
    for (r_min, r_max, t_min, t_max, seed) in [
        // An ordinary range
        (0.1, 4.0, 1e-4, 0.1, 1),
        // Down to 1e-6 px, up to the diagonal
        (1e-6, 80.0, 1e-6, 0.1, 2),
        // A fixed radius (and a fixed time step)
        (3.0, 3.0, 0.02, 0.02, 3),
        // Time steps reaching the shutter's ends
        (0.1, 8.0, 1e-3, 1.0, 4),
        (0.1, 8.0, 1.0, 1.0, 5),
        // Large space steps with tiny time steps
        (10.0, 80.0, 1e-6, 1e-6, 6),
        // A radius range of 1e-6 px only
        (1e-6, 1e-6, 1e-6, 1e-6, 7),
    ] {
        let m = ExponentialPerturbation::new(r_min, r_max, t_min, t_max).unwrap();
        let p = one_step_p_values(ImageMutation::Perturb(m), seed);
        for (axis, pv) in ["u", "v", "t"].iter().zip(p) {
            assert!(pv > 1e-3, "{m:?}: {axis} marginal p = {pv}");
        }
    }
}
// ANCHOR_END: exponential_stationary

// ANCHOR: wrong_variants
/// The exponential mutation with its proposals clamped onto Ω instead of rejected.
#[derive(Clone)]
struct Clamped(ExponentialPerturbation);

impl Mutation<ImageSample> for Clamped {
    fn name(&self) -> &str {
        "clamped exponential perturbation"
    }
    fn propose(&self, x: &ImageSample, y: &mut ImageSample, rng: &mut Rng) -> Transition {
        let t = ImageMutation::Perturb(self.0).propose(x, y, rng);
        y.u = y.u.clamp(0.0, 64.0);
        y.v = y.v.clamp(0.0, 48.0);
        y.t = y.t.clamp(0.0, 1.0);
        t
    }
}

/// The exponential mutation with dt always positive, still claiming to be symmetric.
#[derive(Clone)]
struct Forward(ExponentialPerturbation);

impl Mutation<ImageSample> for Forward {
    fn name(&self) -> &str {
        "forward-only exponential perturbation"
    }
    fn propose(&self, x: &ImageSample, y: &mut ImageSample, rng: &mut Rng) -> Transition {
        let t = ImageMutation::Perturb(self.0).propose(x, y, rng);
        y.t = x.t + (y.t - x.t).abs();
        t
    }
}

#[test]
fn wrong_exponential_mutations_are_caught() {
    let m = ExponentialPerturbation::new(0.1, 8.0, 0.01, 0.5).unwrap();
    let p = one_step_p_values(Clamped(m), 2);
    assert!(p[2] < 1e-9, "clamping t passed: p = {p:?}");
    let p = one_step_p_values(Forward(m), 3);
    assert!(p[2] < 1e-9, "forward-only dt passed: p = {p:?}");
}
// ANCHOR_END: wrong_variants

#[test]
fn bad_parameters_get_a_clear_error() {
    let nan = f64::NAN;
    for (args, needle) in [
        ((0.0, 1.0, 0.01, 0.1), "smallest step 0 px must be > 0"),
        ((-1.0, 1.0, 0.01, 0.1), "must be > 0"),
        ((2.0, 1.0, 0.01, 0.1), "larger than the largest"),
        ((nan, 1.0, 0.01, 0.1), "finite"),
        ((0.1, nan, 0.01, 0.1), "finite"),
        ((0.1, f64::INFINITY, 0.01, 0.1), "finite"),
        ((0.1, 1.0, 0.0, 0.1), "smallest time step 0 must be > 0"),
        ((0.1, 1.0, 0.2, 0.1), "time step 0.2 is larger"),
        ((0.1, 1.0, 0.01, nan), "time step range"),
    ] {
        let e = ExponentialPerturbation::new(args.0, args.1, args.2, args.3)
            .unwrap_err()
            .to_string();
        assert!(e.contains(needle), "{args:?}: {e}");
    }
}

#[test]
fn a_render_with_the_exponential_mutation_is_unbiased_and_records_its_steps() {
    let img = Analytic { w: 16, h: 12 };
    let m = ExponentialPerturbation::new(0.05, 10.0, 1e-3, 0.5).unwrap();
    let cfg = |seed| MetropolisConfig {
        bootstrap: 4096,
        chains: 8,
        mutations: 20_000,
        p_new: 0.1,
        perturbation: m,
        recording: Recording::ExpectedValues,
        filter: Filter::Box,
        seed,
    };
    let mut diag = DiagnosticsConfig {
        size_lo: 0.01,
        size_hi: 100.0,
        size_bins: 32,
        region: [8.0, 12.0, 0.0, 6.0],
        trace_len: 5000,
    };
    let k = 12;
    let renders: Vec<_> = (0..k)
        .map(|s| {
            image_chain::render_metropolis_with(&img, &cfg(40 + s), Some(&diag), &|_| {}).unwrap()
        })
        .collect();
    // The lit half's total against its exact integral: Student t with 11 dof,
    // P(|t| > 6) < 1e-4
    let exact: f64 = (8..16)
        .flat_map(|x| (0..12).map(move |y| (x, y)))
        .map(|(x, y)| img.pixel(x, y))
        .sum::<f64>()
        * COLOUR[1];
    let est: Vec<f64> = renders
        .iter()
        .map(|r| {
            (8..16)
                .flat_map(|x| (0..12).map(move |y| (x, y)))
                .map(|(x, y)| r.film.get(x, y).unwrap()[1])
                .sum::<f64>()
        })
        .collect();
    let mean = est.iter().sum::<f64>() / k as f64;
    let se = (est.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / ((k - 1) * k) as f64).sqrt();
    assert!((mean - exact).abs() < 6.0 * se, "{mean} +- {se} vs {exact}");
    assert!(se < 0.02 * exact, "no power: se {se} for {exact}");
    // The diagnostics count every perturbation proposal once, in the bins or outside
    let r = &renders[0];
    let d = r.diagnostics.as_ref().unwrap();
    let perturb = r
        .stats
        .iter()
        .find(|s| s.name == "exponential perturbation")
        .unwrap();
    let binned: u64 = d.proposed.iter().sum();
    assert_eq!(binned + d.outside, perturb.proposals);
    assert_eq!(
        d.outside, 0,
        "all lengths lie in [0.05, 10] inside the bins"
    );
    assert_eq!(d.accepted.iter().sum::<u64>(), perturb.accepted);
    assert!(d.accepted.iter().zip(&d.proposed).all(|(a, p)| a <= p));
    // Bins outside [0.05, 10] get nothing; those inside about their exact share (within 6 sd)
    for (i, e) in d.size_edges.windows(2).enumerate() {
        let p = (m.radius_cdf(e[1]) - m.radius_cdf(e[0])).max(0.0);
        let n = binned as f64;
        let sd = (n * p * (1.0 - p)).sqrt();
        let c = d.proposed[i] as f64;
        assert!(
            (c - n * p).abs() <= 6.0 * sd,
            "bin {i} {e:?}: {c} vs {}",
            n * p
        );
    }
    // The trace: the first chain's first 5000 states, 0 or 1, and both seen
    assert_eq!(d.trace.len(), 5000);
    assert!(d.trace.iter().all(|&x| x == 0.0 || x == 1.0));
    assert!(d.trace.contains(&0.0) && d.trace.contains(&1.0));
    // Bad bins are an error, not a panic
    diag.size_lo = 0.0;
    let e = image_chain::render_metropolis_with(&img, &cfg(1), Some(&diag), &|_| {})
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("diagnostics"), "{e}");
}

#[test]
fn fixed_step_sizes_are_matched_with_a_relative_tolerance() {
    // A fixed length or time step puts every offset on one circle or at one |dt|; rounding
    // may move it by a few ulps, relatively, whatever the size
    for size in [1e-6, 1.0, 1e6] {
        let m = ExponentialPerturbation::new(size, size, size, size).unwrap();
        let near = size * (1.0 + 1e-12);
        let far = size * (1.0 + 1e-7);
        let density = 1.0 / (2.0 * std::f64::consts::PI * size) * 0.5;
        assert_eq!(m.offset_density(near, 0.0, size), density, "{size}");
        assert_eq!(m.offset_density(size, 0.0, -near), density, "{size}");
        assert_eq!(m.offset_density(far, 0.0, size), 0.0, "{size}");
        assert_eq!(m.offset_density(size, 0.0, far), 0.0, "{size}");
    }
}
