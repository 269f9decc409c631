//! Stationarity of chapter 2's mutations: start from exact samples of f, apply one step of
//! the chain, and the distribution must still be f. Each chi-square test below has a
//! false-alarm rate of 1e-3 (p-value threshold) with a fixed seed, so a pass is
//! reproducible and a failure means the kernel is wrong.
//!
//! The same test must catch a wrong acceptance: an independence sampler whose transition
//! densities are left out of the ratio (as if it were symmetric) fails it.

use metropolis::mcmc::chain::{BoxedMutation, Chain, Mutation, Transition};
use metropolis::mcmc::recording::{Discard, Recording};
use metropolis::one_dim::{self, Perturbation1D, Uniform};
use metropolis::rng::{self, Rng};
use metropolis::stats::gof;
use metropolis::stats::histogram::Histogram;

const SAMPLES: usize = 200_000;
const BINS: usize = 50;
const ALPHA: f64 = 1e-3;

// ANCHOR: forgets_t
/// An independence sampler with p(x) = 2x on [0, 1] (x = sqrt(ξ)): not symmetric.
struct Linear;

impl Mutation<f64> for Linear {
    fn name(&self) -> &str {
        "linear independence sampler"
    }
    fn propose(&self, x: &f64, y: &mut f64, rng: &mut Rng) -> Transition {
        *y = rng::uniform(rng).sqrt();
        Transition::Densities {
            forward: 2.0 * *y,
            reverse: 2.0 * *x,
        }
    }
}

/// The same sampler with its densities forgotten: a broken acceptance.
struct ForgetsT;

impl Mutation<f64> for ForgetsT {
    fn name(&self) -> &str {
        "linear sampler, T left out"
    }
    fn propose(&self, x: &f64, y: &mut f64, rng: &mut Rng) -> Transition {
        Linear.propose(x, y, rng);
        Transition::Symmetric
    }
}
// ANCHOR_END: forgets_t

// ANCHOR: one_step
/// One chain step from each of SAMPLES exact samples; the chi-square p-value of the result.
fn one_step_p_value(mutations: Vec<(f64, BoxedMutation<f64>)>, seed: u64) -> f64 {
    let mut chain = Chain::new(
        one_dim::f as fn(&f64) -> f64,
        mutations,
        0.3,
        rng::stream(seed, 0),
    )
    .unwrap();
    chain.set_recording(Recording::Plain);
    let mut exact_rng = rng::stream(seed, 1);
    let mut h = Histogram::new(0.0, 1.0, BINS).unwrap();
    for _ in 0..SAMPLES {
        chain.reset(one_dim::sample_exact(&mut exact_rng)).unwrap();
        chain.step(&mut Discard);
        h.add(*chain.state(), 1.0);
    }
    let probs = h.bin_probabilities(one_dim::cdf);
    gof::chi_square(&h.counts_f64(), &probs, SAMPLES as f64)
        .unwrap()
        .p_value
}
// ANCHOR_END: one_step

fn boxed(m: impl Mutation<f64> + Send + Sync + 'static) -> BoxedMutation<f64> {
    Box::new(m)
}

#[test]
fn exact_samples_follow_the_pdf() {
    // The premise of every test below: sample_exact is exact.
    let mut r = rng::stream(9, 0);
    let xs: Vec<f64> = (0..SAMPLES)
        .map(|_| one_dim::sample_exact(&mut r))
        .collect();
    let ks = gof::ks(&xs, one_dim::cdf).unwrap();
    assert!(ks.p_value > ALPHA, "KS p = {}", ks.p_value);
}

#[test]
fn mutate1_keeps_f_stationary() {
    let p = one_step_p_value(vec![(1.0, boxed(Uniform))], 10);
    assert!(p > ALPHA, "p = {p}");
}

#[test]
fn mutate2_keeps_f_stationary() {
    let p = one_step_p_value(vec![(1.0, boxed(Perturbation1D::new(0.1).unwrap()))], 2);
    assert!(p > ALPHA, "p = {p}");
}

// ANCHOR: mix_stationary
#[test]
fn the_mix_keeps_f_stationary() {
    let mix = vec![
        (0.1, boxed(Uniform)),
        (0.9, boxed(Perturbation1D::new(0.1).unwrap())),
    ];
    let p = one_step_p_value(mix, 3);
    assert!(p > ALPHA, "p = {p}");
}
// ANCHOR_END: mix_stationary

#[test]
fn extreme_perturbation_widths_stay_correct() {
    // 1e-12: every proposal is accepted or nearly so, and the chain barely moves;
    // 1e6: almost every proposal lands outside [0, 1] and is rejected. Both are correct.
    for (w, seed) in [(1e-12, 4), (1e6, 5)] {
        let p = one_step_p_value(vec![(1.0, boxed(Perturbation1D::new(w).unwrap()))], seed);
        assert!(p > ALPHA, "width {w}: p = {p}");
    }
}

#[test]
fn a_non_symmetric_mutation_with_its_densities_is_stationary() {
    let p = one_step_p_value(vec![(1.0, boxed(Linear))], 6);
    assert!(p > ALPHA, "p = {p}");
}

// ANCHOR: forgets_t_caught
#[test]
fn forgetting_the_transition_densities_is_caught() {
    let p = one_step_p_value(vec![(1.0, boxed(ForgetsT))], 6);
    assert!(p < 1e-9, "the broken acceptance passed: p = {p}");
}
// ANCHOR_END: forgets_t_caught

#[test]
fn long_chain_of_the_mix_matches_the_pdf() {
    // One chain of the deck's mix with expected values, through the chapter's `run`: its
    // histogram tested with the counts scaled to the effective sample size of its trace.
    // That scaling is conservative for expected values, which gain more than the plain
    // trace's ESS says (p = 1.000 on each of seeds 0-59), so the total variation is the
    // sharper check here: 0.002-0.006 on those seeds.
    let cfg = one_dim::RunConfig {
        steps: 2_000_000,
        bins: BINS,
        recording: Recording::ExpectedValues,
        checkpoints: vec![],
        trace_len: 1_000_000,
    };
    let r = one_dim::run(&one_dim::Strategy::mix(0.1, 0.1), &cfg, rng::stream(7, 0)).unwrap();
    let chi = r.chi_square.unwrap();
    assert!(chi.p_value > ALPHA, "p = {} (ESS {})", chi.p_value, r.ess);
    assert!(r.tv < 0.02, "TV {}", r.tv);
}

/// Independent chains of the ergodicity test, each on its own stream.
const CHAINS: u64 = 20_000;

/// Runs CHAINS independent chains of `strategy` for `steps` steps each; the chi-square
/// p-value of their final states against the pdf.
fn final_states_p_value(strategy: &one_dim::Strategy, steps: u64, seed: u64) -> f64 {
    let mut h = Histogram::new(0.0, 1.0, BINS).unwrap();
    for k in 0..CHAINS {
        let mut chain = strategy
            .chain(Recording::Plain, rng::stream(seed, k))
            .unwrap();
        chain.burn_in(steps);
        h.add(*chain.state(), 1.0);
    }
    let probs = h.bin_probabilities(one_dim::cdf);
    gof::chi_square(&h.counts_f64(), &probs, CHAINS as f64)
        .unwrap()
        .p_value
}

#[test]
fn chains_started_below_half_reach_the_pdf_only_with_mutate1() {
    // Start 20,000 independent chains uniformly below 0.5 and test where they are after 600
    // steps. The final states are independent, so the chi-square is exact up to how far the
    // chains still are from f. For the mix that is proven small: each step proposes mutate1
    // with probability 0.1, which accepts y with probability at least pdf(y) / 3 (the pdf
    // is at most 3), so the distance to f shrinks by at least 1 - 1/30 per step, to below
    // 1.5e-9 after 600 steps (3e-5 for all 20,000 chains together). The false-alarm rate is
    // therefore 1e-3 (+ 3e-5); over seeds 0-199 the mix's p-values spread evenly (7 below
    // 0.05, none below 0.01).
    let mix_from_below = one_dim::Strategy {
        start: one_dim::Start::BelowHalf,
        ..one_dim::Strategy::mix(0.1, 0.1)
    };
    let p = final_states_p_value(&mix_from_below, 600, 11);
    assert!(p > ALPHA, "the mix from below: p = {p}");
    // mutate2 alone has to walk down to f ≈ 0 at 0.5 to cross, and few of its chains do in
    // 600 steps: the same test rejects it with p < 1e-300 on each of seeds 0-199.
    let p = final_states_p_value(&one_dim::Strategy::mutate2_from_below(0.1), 600, 11);
    assert!(p < 1e-9, "mutate2 alone from below passed: p = {p}");
}

#[test]
fn proposal_frequencies_match_the_transition_densities() {
    // mutate2 from x = 0.3 and the linear sampler: histogram the proposals y and compare
    // with the densities the mutations claim (chi-square, false alarm 1e-3 each).
    let n = 400_000;
    let x = 0.3;
    let w = Perturbation1D::new(0.1).unwrap();
    let mut r = rng::stream(8, 0);
    let mut h = Histogram::new(0.25, 0.35, 40).unwrap();
    let mut y = 0.0;
    for _ in 0..n {
        w.propose(&x, &mut y, &mut r);
        h.add(y, 1.0);
    }
    assert_eq!(h.outside_count(), 0);
    let probs: Vec<f64> = (0..h.bins())
        .map(|i| {
            let (lo, hi) = h.bin_edges(i);
            w.density(x, 0.5 * (lo + hi)) * (hi - lo)
        })
        .collect();
    let p = gof::chi_square(&h.counts_f64(), &probs, n as f64)
        .unwrap()
        .p_value;
    assert!(p > ALPHA, "mutate2: p = {p}");

    let mut h = Histogram::new(0.0, 1.0, 40).unwrap();
    for _ in 0..n {
        Linear.propose(&x, &mut y, &mut r);
        h.add(y, 1.0);
    }
    let probs = h.bin_probabilities(|y| y * y);
    let p = gof::chi_square(&h.counts_f64(), &probs, n as f64)
        .unwrap()
        .p_value;
    assert!(p > ALPHA, "linear: p = {p}");
    // The claimed density must be the one sampled: a uniform claim fails.
    let uniform = h.bin_probabilities(|y| y);
    assert!(
        gof::chi_square(&h.counts_f64(), &uniform, n as f64)
            .unwrap()
            .p_value
            < 1e-9
    );
}
