//! Chapter 1's chain measured against its closed forms.

use metropolis::mcmc::recording::{Recording, Tally};
use metropolis::rng;
use metropolis::stats::autocorr;
use metropolis::two_state::{self, State};

#[test]
fn fraction_in_a_within_the_ess_bound_and_tau_matches_the_exact_value() {
    for (k, m) in two_state::deck_mutations().iter().enumerate() {
        for recording in [Recording::Plain, Recording::ExpectedValues] {
            let mut c = two_state::chain(m, State::A, recording, rng::stream(21, k as u64));
            let mut tally = Tally::new(|x: &State| x.index(), 2);
            let n = 1_000_000;
            let mut trace = Vec::with_capacity(n);
            for _ in 0..n {
                c.step(&mut tally);
                trace.push(if *c.state() == State::A { 1.0 } else { 0.0 });
            }
            let iat = autocorr::integrated_autocorrelation_time(&trace).unwrap();
            let ess = n as f64 / iat.tau;
            // Binomial variance over the effective sample size; 5 sd: false alarm < 1e-6.
            // (Expected values can only reduce the variance, so the same bound holds.)
            let bound = 5.0 * (0.09 / ess).sqrt();
            let frac = tally.fraction(0);
            assert!(
                (frac - 0.9).abs() < bound,
                "{} {recording:?}: {frac} +- {bound}",
                m.name
            );
            let exact = two_state::exact_iat(m);
            assert!(
                (iat.tau - exact).abs() < 0.1 * exact,
                "{}: tau {} vs exact {exact}",
                m.name,
                iat.tau
            );
        }
    }
}

#[test]
fn mutation_two_accepts_everything_and_mutation_one_does_not() {
    let ms = two_state::deck_mutations();
    let mut c = two_state::chain(&ms[1], State::B, Recording::Plain, rng::stream(22, 0));
    c.run(10_000, &mut Tally::new(|x: &State| x.index(), 2));
    assert_eq!(c.stats()[0].accepted, 10_000);
    let mut c = two_state::chain(&ms[0], State::A, Recording::Plain, rng::stream(22, 1));
    c.run(10_000, &mut Tally::new(|x: &State| x.index(), 2));
    assert!(c.stats()[0].accepted < 10_000);
}
