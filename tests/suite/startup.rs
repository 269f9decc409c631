//! Start-up bias: a chain started from a fixed state is biased for as long as it remembers
//! that state, while a chain started from x0 ~ p with weight f(x0) / p(x0) is unbiased for
//! any length (Veach's start-up rule). Both are measured on many 10-step chains of
//! mutate₂ alone, estimating ∫ x f(x) dx = 1/24 on f(x) = (x − 0.5)².

use metropolis::mcmc::chain::Chain;
use metropolis::mcmc::recording::{Recorder, Recording};
use metropolis::one_dim::{self, Mutation1D, Perturbation1D, Target1D};
use metropolis::rng;
use metropolis::stats::sum::CompensatedSum;

const CHAINS: u64 = 200_000;
const STEPS: u64 = 10;
const EXACT: f64 = 1.0 / 24.0;

/// Sums w · x over a chain's samples.
struct WeightedMean(CompensatedSum, u64);

impl Recorder<f64> for WeightedMean {
    fn record(&mut self, x: &f64, w: f64) {
        self.0.add(w * x);
        self.1 += 1;
    }
}

/// Per chain: (1/N) Σ W x_i; returns the mean over chains and its standard error.
fn estimate(start: impl Fn(&mut Chain<f64, Target1D, Mutation1D>), seed: u64) -> (f64, f64) {
    let m = Mutation1D::Perturbation(Perturbation1D::new(0.1).unwrap());
    let (mut s, mut s2) = (CompensatedSum::ZERO, CompensatedSum::ZERO);
    for k in 0..CHAINS {
        let mut c = Chain::new(Target1D, vec![(1.0, m)], 0.5, rng::stream(seed, k)).unwrap();
        c.set_recording(Recording::Plain);
        start(&mut c);
        let mut rec = WeightedMean(CompensatedSum::ZERO, 0);
        c.run(STEPS, &mut rec);
        let e = rec.0.value() / rec.1 as f64;
        s.add(e);
        s2.add(e * e);
    }
    let n = CHAINS as f64;
    let mean = s.value() / n;
    let var = (s2.value() / n - mean * mean).max(0.0);
    (mean, (var / n).sqrt())
}

#[test]
fn start_from_p_with_weight_f_over_p_is_unbiased() {
    let (mean, se) = estimate(|c| c.start_from_pdf(rng::uniform, |_| 1.0).unwrap(), 1);
    // 5 standard errors: false alarm < 1e-6
    assert!((mean - EXACT).abs() < 5.0 * se, "{mean} +- {se} vs {EXACT}");
    assert!(se < 0.02 * EXACT, "the test has no power: se {se}");
}

#[test]
fn a_fixed_start_with_burn_in_is_biased_for_short_chains() {
    // Start at x0 = 0.1 with the exact weight ∫ f = 1/12 and 10 steps of burn-in: the chain
    // still remembers its start, so the estimate is far from 1/24.
    let (mean, se) = estimate(
        |c| {
            c.reset(0.1).unwrap();
            c.set_weight(one_dim::INTEGRAL);
            c.burn_in(STEPS);
        },
        2,
    );
    assert!(
        (mean - EXACT).abs() > 20.0 * se,
        "no visible bias: {mean} +- {se}"
    );
    assert!(mean < 0.5 * EXACT, "{mean}");
}
