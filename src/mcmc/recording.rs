//! Recording samples.
//!
//! A chain hands every sample to a [`Recorder`] with a weight. With [`Recording::Plain`] it
//! records the current state once per step, after the accept/reject decision. With
//! [`Recording::ExpectedValues`] (the deck's section 2) it records the current state `x`
//! with weight `(1 - a) w` and the proposal `y` with weight `a w` before deciding: the
//! expected value of what plain recording would record, so the result is the same in the
//! limit, with less variance, and dim regions that proposals visit but the chain rarely
//! enters still receive samples.

use crate::stats::sum::CompensatedSum;

/// How a chain records its samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Recording {
    /// record(x, w) once per step, after accepting or rejecting.
    Plain,
    /// record(x, (1 - a) w) and record(y, a w) every step.
    ExpectedValues,
}

impl Recording {
    /// "plain" or "expected values", as reports and summaries print it.
    pub fn name(self) -> &'static str {
        match self {
            Recording::Plain => "plain",
            Recording::ExpectedValues => "expected values",
        }
    }
}

/// Something that accumulates weighted samples of states `S`.
pub trait Recorder<S> {
    /// Adds the state `x` with weight `w`.
    fn record(&mut self, x: &S, w: f64);

    /// Sees every proposal `y` whose target is a valid number, with the chain's weight
    /// `w`, before the chain accepts or rejects it: for estimators that also count
    /// proposals as samples of their own (the large steps of primary-sample MLT). By
    /// default nothing.
    #[inline]
    fn proposed(&mut self, _y: &S, _w: f64) {}
}

impl<S, R: Recorder<S> + ?Sized> Recorder<S> for &mut R {
    #[inline]
    fn record(&mut self, x: &S, w: f64) {
        (**self).record(x, w)
    }
    #[inline]
    fn proposed(&mut self, y: &S, w: f64) {
        (**self).proposed(y, w)
    }
}

/// Two recorders fed with the same samples.
impl<S, A: Recorder<S>, B: Recorder<S>> Recorder<S> for (A, B) {
    #[inline]
    fn record(&mut self, x: &S, w: f64) {
        self.0.record(x, w);
        self.1.record(x, w);
    }
    #[inline]
    fn proposed(&mut self, y: &S, w: f64) {
        self.0.proposed(y, w);
        self.1.proposed(y, w);
    }
}

/// A recorder that keeps nothing (burn-in, or when only the trajectory matters).
#[derive(Clone, Copy, Debug, Default)]
pub struct Discard;

impl<S> Recorder<S> for Discard {
    #[inline]
    fn record(&mut self, _x: &S, _w: f64) {}
}

/// Weights per class of a discrete state space: `class(x)` maps a state to `0..n`.
pub struct Tally<S, C: Fn(&S) -> usize> {
    class: C,
    weights: Vec<CompensatedSum>,
    _state: std::marker::PhantomData<fn(&S)>,
}

impl<S, C: Fn(&S) -> usize> Tally<S, C> {
    /// A tally of `n` classes, all zero.
    pub fn new(class: C, n: usize) -> Self {
        Tally {
            class,
            weights: vec![CompensatedSum::ZERO; n],
            _state: std::marker::PhantomData,
        }
    }

    /// The total weight recorded in class `i`.
    pub fn weight(&self, i: usize) -> f64 {
        self.weights[i].value()
    }

    /// The total weight recorded in all classes.
    pub fn total(&self) -> f64 {
        let mut s = CompensatedSum::ZERO;
        for w in &self.weights {
            s.merge(w);
        }
        s.value()
    }

    /// The fraction of the total weight in class `i` (0 if nothing was recorded).
    pub fn fraction(&self, i: usize) -> f64 {
        let t = self.total();
        if t > 0.0 { self.weight(i) / t } else { 0.0 }
    }
}

impl<S, C: Fn(&S) -> usize> Recorder<S> for Tally<S, C> {
    #[inline]
    fn record(&mut self, x: &S, w: f64) {
        self.weights[(self.class)(x)].add(w);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tally_sums_and_fractions() {
        let mut t = Tally::new(|x: &u8| *x as usize, 3);
        t.record(&0, 1.0);
        t.record(&2, 3.0);
        let r = &mut t;
        r.record(&2, 1.0);
        assert_eq!(t.weight(2), 4.0);
        assert_eq!(t.total(), 5.0);
        assert_eq!(t.fraction(0), 0.2);
        assert_eq!(t.fraction(1), 0.0);
    }

    #[test]
    fn pair_records_into_both() {
        let mut p = (Tally::new(|_: &u8| 0, 1), Tally::new(|_: &u8| 0, 1));
        p.record(&0, 2.0);
        assert_eq!(p.0.weight(0), 2.0);
        assert_eq!(p.1.weight(0), 2.0);
    }
}
