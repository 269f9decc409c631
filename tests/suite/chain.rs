//! The chain's guards and its recorders' edges, each a line that a wrong version of the
//! chain would get wrong: bad start and reset values, burn-in, what a rejection records,
//! the acceptance ratio's fallback for subnormal intermediate ratios, forwarding recorders,
//! which proposals a recorder is shown, and the fraction of an empty tally.

use std::sync::atomic::{AtomicUsize, Ordering};

use metropolis::mcmc::chain::{BoxedMutation, Chain, Mutation, Transition, acceptance};
use metropolis::mcmc::recording::{Discard, Recorder, Recording, Tally};
use metropolis::rng::{self, Rng};

/// Proposes a fixed value with fixed densities.
struct Fixed(f64, Transition);

impl Mutation<f64> for Fixed {
    fn name(&self) -> &str {
        "fixed"
    }
    fn propose(&self, _x: &f64, y: &mut f64, _rng: &mut Rng) -> Transition {
        *y = self.0;
        self.1
    }
}

/// f(x) = x itself, so that a state can carry any value of f.
fn identity_chain(x0: f64, to: f64) -> Chain<f64, fn(&f64) -> f64> {
    let m: BoxedMutation<f64> = Box::new(Fixed(to, Transition::Symmetric));
    Chain::new(
        (|x: &f64| *x) as fn(&f64) -> f64,
        vec![(1.0, m)],
        x0,
        rng::stream(1, 0),
    )
    .unwrap()
}

#[test]
fn a_start_or_reset_with_a_negative_or_infinite_f_is_refused() {
    for bad in [-1.0, f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
        let mut c = identity_chain(0.5, 0.25);
        assert!(c.start_from_pdf(|_| bad, |_| 1.0).is_err(), "start {bad}");
        assert!(c.reset(bad).is_err(), "reset {bad}");
        // The chain is unchanged
        assert_eq!((*c.state(), c.f_current(), c.weight()), (0.5, 0.5, 1.0));
    }
    let mut c = identity_chain(0.5, 0.25);
    for p in [f64::INFINITY, f64::NAN, -1.0] {
        assert!(c.start_from_pdf(|_| 0.5, |_| p).is_err(), "pdf {p}");
    }
    c.start_from_pdf(|_| 0.75, |_| 0.5).unwrap();
    assert_eq!((*c.state(), c.weight()), (0.75, 1.5));
    c.reset(0.0).unwrap();
    assert_eq!(c.f_current(), 0.0);
}

/// Counts the calls and sums the weights it is given.
#[derive(Default)]
struct Calls(u64, f64);

impl Recorder<f64> for Calls {
    fn record(&mut self, _x: &f64, w: f64) {
        self.0 += 1;
        self.1 += w;
    }
}

#[test]
fn burn_in_steps_without_recording() {
    let mut c = identity_chain(0.5, 0.25);
    c.burn_in(7);
    assert_eq!(c.steps(), 7);
    assert_eq!(c.stats()[0].proposals, 7);
    let mut calls = Calls::default();
    c.run(3, &mut calls);
    assert_eq!((c.steps(), calls.0), (10, 3 * 2));
}

#[test]
fn a_proposal_with_acceptance_zero_is_never_recorded() {
    // f(y) = 0: a = 0, so expected values record only the current state, once per step
    let mut c = identity_chain(0.5, 0.0);
    let mut calls = Calls::default();
    c.run(5, &mut calls);
    assert_eq!(calls.0, 5);
    assert_eq!(calls.1, 5.0);
    // A proposal that cannot be reversed has a = 0 too
    let t = Transition::Densities {
        forward: 1.0,
        reverse: 0.0,
    };
    let m: BoxedMutation<f64> = Box::new(Fixed(0.9, t));
    let mut c = Chain::new(|_: &f64| 1.0, vec![(1.0, m)], 0.5, rng::stream(2, 0)).unwrap();
    let mut calls = Calls::default();
    c.run(4, &mut calls);
    assert_eq!(calls.0, 4);
    // Plain recording: once per step whatever happens
    c.set_recording(Recording::Plain);
    let mut calls = Calls::default();
    c.run(4, &mut calls);
    assert_eq!(calls.0, 4);
}

#[test]
fn a_subnormal_ratio_of_f_with_a_normal_product_keeps_its_digits() {
    // f(y) / f(x) = 1e-322 is subnormal (two digits left); times T(y → x) / T(x → y) = 1e22
    // the ratio is the normal 1e-300, which the logarithms give to full precision
    let t = Transition::Densities {
        forward: 1.0,
        reverse: 1e22,
    };
    let a = acceptance(1e22, 1e-300, t).unwrap();
    assert!((a / 1e-300 - 1.0).abs() < 1e-12, "{a:e}");
    // And a subnormal ratio of densities with a normal product
    let t = Transition::Densities {
        forward: 1e22,
        reverse: 1e-300,
    };
    let a = acceptance(1e-22, 1.0, t).unwrap();
    assert!((a / 1e-300 - 1.0).abs() < 1e-12, "{a:e}");
}

/// Proposes the values of a list in turn, each with its own transition.
struct Cycle(Vec<(f64, Transition)>, AtomicUsize);

impl Mutation<f64> for Cycle {
    fn name(&self) -> &str {
        "cycle"
    }
    fn propose(&self, _x: &f64, y: &mut f64, _rng: &mut Rng) -> Transition {
        let i = self.1.fetch_add(1, Ordering::Relaxed) % self.0.len();
        *y = self.0[i].0;
        self.0[i].1
    }
}

/// The proposals it was shown, with their weights.
#[derive(Default)]
struct Proposals(Vec<(f64, f64)>);

impl Recorder<f64> for Proposals {
    fn record(&mut self, _x: &f64, _w: f64) {}
    fn proposed(&mut self, y: &f64, w: f64) {
        self.0.push((*y, w));
    }
}

#[test]
fn every_proposal_with_a_valid_target_is_shown_once_with_the_chains_weight() {
    let sym = Transition::Symmetric;
    let impossible = Transition::Densities {
        forward: 0.0,
        reverse: 1.0,
    };
    for recording in [Recording::ExpectedValues, Recording::Plain] {
        // f = identity: 0.25 and 0.0 are valid targets (the second of acceptance zero), NaN
        // and -1 invalid ones, and 0.75 an impossible proposal
        let values = vec![
            (0.25, sym),
            (f64::NAN, sym),
            (0.0, sym),
            (-1.0, sym),
            (0.75, impossible),
        ];
        let m: BoxedMutation<f64> = Box::new(Cycle(values, AtomicUsize::new(0)));
        let f = (|x: &f64| *x) as fn(&f64) -> f64;
        let mut c = Chain::new(f, vec![(1.0, m)], 0.5, rng::stream(4, 0)).unwrap();
        c.set_recording(recording);
        c.set_weight(3.0);
        // Through the pair, which forwards to both
        let mut pair = (Proposals::default(), Proposals::default());
        c.run(10, &mut pair);
        for shown in [&pair.0.0, &pair.1.0] {
            assert_eq!(shown, &[(0.25, 3.0), (0.0, 3.0), (0.25, 3.0), (0.0, 3.0)]);
        }
        assert_eq!(c.stats()[0].invalid + c.stats()[0].impossible, 6);
    }
}

/// Feeds two samples to any recorder.
fn feed(mut r: impl Recorder<u8>) {
    r.record(&0, 1.5);
    r.record(&1, 0.5);
}

#[test]
fn a_recorder_behind_a_mutable_reference_records_into_the_original() {
    let mut tally = Tally::new(|x: &u8| *x as usize, 2);
    feed(&mut tally);
    feed(&mut tally);
    assert_eq!((tally.weight(0), tally.weight(1)), (3.0, 1.0));
    let mut pair = (Discard, Tally::new(|x: &u8| *x as usize, 2));
    feed(&mut pair);
    assert_eq!(pair.1.total(), 2.0);
}

#[test]
fn an_empty_tally_has_fraction_zero_not_nan() {
    let tally = Tally::new(|x: &u8| *x as usize, 2);
    assert_eq!(tally.total(), 0.0);
    assert_eq!(tally.fraction(0), 0.0);
    assert_eq!(tally.fraction(1), 0.0);
}
