//! The Metropolis–Hastings chain, generic over the state type.
//!
//! Each step picks a mutation (with weights independent of the state), lets it propose `y`
//! with its transition densities, accepts with a(x → y) = min(1, f(y) T(y → x) / (f(x) T(x →
//! y))) and records samples. Zero, NaN, infinite and negative `f`, impossible proposals and `f`
//! spanning 1e-300 to 1e300 all have defined, tested behaviour. Book: chapter 1, *One step of
//! the chain*.

use crate::mcmc::recording::{Discard, Recorder, Recording};
use crate::rng::{self, Rng};
use crate::stats::sum::BlockedSum;

/// The function the chain samples in proportion to. Any `Fn(&S) -> f64` is a target.
pub trait Target<S> {
    /// f(x) ≥ 0; zero outside the domain.
    fn f(&self, x: &S) -> f64;

    /// f(x), with the chance to store in `x` what evaluating f found out (a ray tracer's
    /// colour, say), so that recording the state later needs no second evaluation. The chain
    /// calls this one; by default it is [`Target::f`].
    #[inline]
    fn eval(&self, x: &mut S) -> f64 {
        self.f(x)
    }
}

impl<S, F: Fn(&S) -> f64> Target<S> for F {
    #[inline]
    fn f(&self, x: &S) -> f64 {
        self(x)
    }
}

/// What a mutation reports about the move it proposed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Transition {
    /// T(x → y) = T(y → x): the densities cancel in the acceptance ratio.
    Symmetric,
    /// The two transition densities, in any common measure.
    Densities {
        /// T(x → y), the density of proposing `y` from `x`.
        forward: f64,
        /// T(y → x), the density of proposing `x` back from `y`.
        reverse: f64,
    },
}

/// A way of proposing a new state from the current one.
pub trait Mutation<S> {
    /// A short name, used in statistics and reports.
    fn name(&self) -> &str;

    /// Writes a proposal into `y` (a reusable buffer, so that a step allocates nothing) and
    /// returns its transition densities.
    fn propose(&self, x: &S, y: &mut S, rng: &mut Rng) -> Transition;
}

/// A mutation behind a pointer, as a chain stores its mix of mutations.
pub type BoxedMutation<S> = Box<dyn Mutation<S> + Send + Sync>;

impl<S, M: Mutation<S> + ?Sized> Mutation<S> for Box<M> {
    fn name(&self) -> &str {
        (**self).name()
    }
    #[inline]
    fn propose(&self, x: &S, y: &mut S, rng: &mut Rng) -> Transition {
        (**self).propose(x, y, rng)
    }
}

/// Why a proposal was rejected without an acceptance probability.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rejection {
    /// f(y) was NaN, infinite or negative.
    InvalidTarget,
    /// The mutation reported T(x → y) = 0 (or a non-finite or negative density).
    ImpossibleProposal,
}

// ANCHOR: accept
/// The acceptance probability a(x → y) = min(1, f(y) T(y → x) / (f(x) T(x → y))).
///
/// `fx` is f at the current state (finite, ≥ 0). Returns `Err` for a proposal that must be
/// rejected and counted rather than weighed.
#[inline]
pub fn acceptance(fx: f64, fy: f64, t: Transition) -> Result<f64, Rejection> {
    // Reject what is not a density value
    if !(fy.is_finite() && fy >= 0.0) {
        return Err(Rejection::InvalidTarget);
    }
    let (forward, reverse) = match t {
        Transition::Symmetric => (1.0, 1.0),
        Transition::Densities { forward, reverse } => {
            // Reject a move the mutation could not have made
            if !(forward.is_finite() && forward > 0.0 && reverse.is_finite() && reverse >= 0.0) {
                return Err(Rejection::ImpossibleProposal);
            }
            (forward, reverse)
        }
    };
    // Form the ratio from two ratios; where all three are normal numbers (the usual case:
    // f(y), f(x) and T(y → x) are not zero, and nothing overflows), a(x → y) = min(1, r)
    let rf = fy / fx;
    let (rt, r) = match t {
        Transition::Symmetric => (1.0, rf),
        Transition::Densities { .. } => {
            let rt = reverse / forward;
            (rt, rf * rt)
        }
    };
    if rf.is_normal() && rt.is_normal() && r.is_normal() {
        return Ok(r.min(1.0));
    }
    // Outside the support of f, or a move that could never be reversed
    if fy == 0.0 || reverse == 0.0 {
        return Ok(0.0);
    }
    // Leave a state the chain should never have been in
    if fx == 0.0 {
        return Ok(1.0);
    }
    // Fall back to logarithms where a ratio left the normal range, so that f from 1e-300
    // to 1e300 neither overflows nor loses digits
    let ln_r = (fy.ln() - fx.ln()) + (reverse.ln() - forward.ln());
    Ok(ln_r.min(0.0).exp())
}
// ANCHOR_END: accept

/// Counts for one mutation of a chain.
#[derive(Clone, Debug, Default)]
pub struct MutationStats {
    /// The mutation's name.
    pub name: String,
    /// Proposals made.
    pub proposals: u64,
    /// Proposals accepted (the chain moved).
    pub accepted: u64,
    /// Proposals rejected because f(y) was NaN, infinite or negative.
    pub invalid: u64,
    /// Proposals rejected because the mutation reported T(x → y) = 0.
    pub impossible: u64,
    /// Proposals the mutation made (not impossible) whose f(y) was zero: a failed walk, a
    /// blocked connection, a path that carries no light.
    pub zero: u64,
    /// The sum of the acceptance probabilities a(x → y): its mean is a lower-variance
    /// estimate of the acceptance rate.
    pub acceptance_sum: BlockedSum,
}

impl MutationStats {
    /// Accepted proposals over proposals (0 if there were none).
    pub fn acceptance_rate(&self) -> f64 {
        if self.proposals == 0 {
            0.0
        } else {
            self.accepted as f64 / self.proposals as f64
        }
    }

    /// The mean acceptance probability.
    pub fn mean_acceptance(&self) -> f64 {
        if self.proposals == 0 {
            0.0
        } else {
            self.acceptance_sum.value() / self.proposals as f64
        }
    }

    /// Adds another chain's counts for the same mutation.
    pub fn merge(&mut self, other: &MutationStats) {
        self.proposals += other.proposals;
        self.accepted += other.accepted;
        self.invalid += other.invalid;
        self.impossible += other.impossible;
        self.zero += other.zero;
        self.acceptance_sum.merge(&other.acceptance_sum);
    }
}

/// What happened in one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    /// Index of the mutation that proposed.
    pub mutation: usize,
    /// The acceptance probability (0 for a rejected invalid or impossible proposal).
    pub acceptance: f64,
    /// Whether the chain moved to the proposal.
    pub accepted: bool,
}

/// An error in setting up a chain.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ChainError {
    /// No mutations, or weights that are negative, non-finite or all zero.
    #[error("invalid mutations: {0}")]
    BadMutations(String),
    /// The start state has a NaN, infinite or negative f, or a start pdf of zero.
    #[error("invalid start state: {0}")]
    BadStart(String),
}

/// A Metropolis–Hastings chain over states of type `S` with target `F` and mutations of
/// type `M`: by default boxed trait objects, so any mix of mutation types works; a chain
/// whose mutations are one enum or struct calls them without dynamic dispatch.
pub struct Chain<S, F, M = BoxedMutation<S>> {
    target: F,
    mutations: Vec<M>,
    /// Cumulative selection probabilities, the last exactly 1.
    cdf: Vec<f64>,
    stats: Vec<MutationStats>,
    x: S,
    fx: f64,
    y: S,
    weight: f64,
    recording: Recording,
    rng: Rng,
    steps: u64,
}

impl<S: Clone, F: Target<S>, M: Mutation<S>> Chain<S, F, M> {
    /// A chain from the start state `x0`, with mutations chosen with the given weights
    /// (normalised here), drawing from `rng`. Each recorded sample has weight 1 until
    /// [`Chain::set_weight`] or [`Chain::start_from_pdf`] changes it.
    pub fn new(target: F, mutations: Vec<(f64, M)>, x0: S, rng: Rng) -> Result<Self, ChainError> {
        if mutations.is_empty() {
            return Err(ChainError::BadMutations("no mutations given".into()));
        }
        let total: f64 = mutations.iter().map(|(w, _)| *w).sum();
        if let Some((w, m)) = mutations
            .iter()
            .find(|(w, _)| !(w.is_finite() && *w >= 0.0))
        {
            return Err(ChainError::BadMutations(format!(
                "weight {w} of mutation '{}' is not a finite non-negative number",
                m.name()
            )));
        }
        if !(total > 0.0 && total.is_finite()) {
            return Err(ChainError::BadMutations(format!(
                "the mutation weights sum to {total}"
            )));
        }
        let mut acc = 0.0;
        let mut cdf = Vec::with_capacity(mutations.len());
        for (w, _) in &mutations {
            acc += w / total;
            cdf.push(acc);
        }
        *cdf.last_mut().unwrap() = 1.0;
        let stats = mutations
            .iter()
            .map(|(_, m)| MutationStats {
                name: m.name().to_string(),
                ..Default::default()
            })
            .collect();
        let mut x0 = x0;
        let fx = target.eval(&mut x0);
        if !(fx.is_finite() && fx >= 0.0) {
            return Err(ChainError::BadStart(format!("f(x0) = {fx}")));
        }
        Ok(Chain {
            target,
            mutations: mutations.into_iter().map(|(_, m)| m).collect(),
            cdf,
            stats,
            y: x0.clone(),
            x: x0,
            fx,
            weight: 1.0,
            recording: Recording::ExpectedValues,
            rng,
            steps: 0,
        })
    }

    // ANCHOR: start_from_pdf
    /// Starts from x0 drawn from a known pdf p, and gives every recorded sample the weight
    /// f(x0) / p(x0). Averaged over start states this weight is ∫ f, so the chain's
    /// estimates carry no start-up bias, however short the chain.
    pub fn start_from_pdf(
        &mut self,
        sample_p: impl FnOnce(&mut Rng) -> S,
        pdf_p: impl Fn(&S) -> f64,
    ) -> Result<(), ChainError> {
        let mut x0 = sample_p(&mut self.rng);
        let fx = self.target.eval(&mut x0);
        let p = pdf_p(&x0);
        if !(fx.is_finite() && fx >= 0.0) {
            return Err(ChainError::BadStart(format!("f(x0) = {fx}")));
        }
        if !(p.is_finite() && p > 0.0) {
            return Err(ChainError::BadStart(format!(
                "p(x0) = {p}: the start pdf must be positive where it samples"
            )));
        }
        self.x = x0;
        self.fx = fx;
        self.weight = fx / p;
        Ok(())
    }
    // ANCHOR_END: start_from_pdf

    /// Runs `n` steps without recording, to forget the start state (plain burn-in).
    pub fn burn_in(&mut self, n: u64) {
        let mut skip = Discard;
        for _ in 0..n {
            self.step(&mut skip);
        }
    }

    /// The weight each recorded sample carries (before the expected-values split).
    pub fn set_weight(&mut self, w: f64) {
        self.weight = w;
    }

    /// The weight each recorded sample carries.
    pub fn weight(&self) -> f64 {
        self.weight
    }

    /// Plain recording or expected values (the default).
    pub fn set_recording(&mut self, recording: Recording) {
        self.recording = recording;
    }

    /// Moves the chain to `x` (keeping its weight and statistics), e.g. to apply one step
    /// to many exact samples in a stationarity test.
    pub fn reset(&mut self, x: S) -> Result<(), ChainError> {
        let mut x = x;
        let fx = self.target.eval(&mut x);
        if !(fx.is_finite() && fx >= 0.0) {
            return Err(ChainError::BadStart(format!("f(x) = {fx}")));
        }
        self.x = x;
        self.fx = fx;
        Ok(())
    }

    /// The current state.
    pub fn state(&self) -> &S {
        &self.x
    }

    /// f at the current state.
    pub fn f_current(&self) -> f64 {
        self.fx
    }

    /// Steps taken so far (burn-in included).
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Per-mutation counts, in the order the mutations were given.
    pub fn stats(&self) -> &[MutationStats] {
        &self.stats
    }

    /// The chain's random stream (for drawing outside the chain, e.g. a start state).
    pub fn rng(&mut self) -> &mut Rng {
        &mut self.rng
    }

    // ANCHOR: step
    /// One step: choose a mutation, propose, record, accept or reject.
    #[inline]
    pub fn step(&mut self, rec: &mut impl Recorder<S>) -> Step {
        // Choose a mutation independently of the current state
        let i = if self.cdf.len() == 1 {
            0
        } else {
            let u = rng::uniform(&mut self.rng);
            self.cdf
                .iter()
                .position(|&c| u < c)
                .unwrap_or(self.cdf.len() - 1)
        };
        // Propose y and find its acceptance probability
        let t = self.mutations[i].propose(&self.x, &mut self.y, &mut self.rng);
        let fy = self.target.eval(&mut self.y);
        let stats = &mut self.stats[i];
        stats.proposals += 1;
        let a = match acceptance(self.fx, fy, t) {
            Ok(a) => {
                stats.zero += u64::from(fy == 0.0);
                rec.proposed(&self.y, self.weight);
                a
            }
            Err(Rejection::InvalidTarget) => {
                stats.invalid += 1;
                0.0
            }
            Err(Rejection::ImpossibleProposal) => {
                stats.impossible += 1;
                0.0
            }
        };
        stats.acceptance_sum.add(a);
        // Expected values: record both states, weighted by their probabilities
        if self.recording == Recording::ExpectedValues {
            rec.record(&self.x, (1.0 - a) * self.weight);
            if a > 0.0 {
                rec.record(&self.y, a * self.weight);
            }
        }
        // Accept with probability a: one uniform u in [0, 1) on every step, so a = 0 never
        // accepts, a = 1 always does, and every step uses the same count of random numbers
        let u = rng::uniform(&mut self.rng);
        let accepted = u < a;
        if accepted {
            std::mem::swap(&mut self.x, &mut self.y);
            self.fx = fy;
            stats.accepted += 1;
        }
        if self.recording == Recording::Plain {
            rec.record(&self.x, self.weight);
        }
        self.steps += 1;
        Step {
            mutation: i,
            acceptance: a,
            accepted,
        }
    }
    // ANCHOR_END: step

    /// Runs `n` steps into `rec`.
    pub fn run(&mut self, n: u64, rec: &mut impl Recorder<S>) {
        for _ in 0..n {
            self.step(rec);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mcmc::recording::Tally;

    #[test]
    fn acceptance_is_the_metropolis_hastings_ratio() {
        let sym = Transition::Symmetric;
        assert_eq!(acceptance(9.0, 1.0, sym), Ok(1.0 / 9.0));
        assert_eq!(acceptance(1.0, 9.0, sym), Ok(1.0));
        let t = Transition::Densities {
            forward: 0.1,
            reverse: 0.9,
        };
        // f(a) = 9, proposing b with T = 0.1, back with 0.9: (1 * 0.9) / (9 * 0.1) = 1
        assert!((acceptance(9.0, 1.0, t).unwrap() - 1.0).abs() < 1e-15);
        let t = Transition::Densities {
            forward: 0.5,
            reverse: 0.25,
        };
        assert!((acceptance(2.0, 3.0, t).unwrap() - 0.75).abs() < 1e-15);
    }

    #[test]
    fn zero_f_at_proposal_rejects_and_zero_f_at_current_accepts() {
        let sym = Transition::Symmetric;
        assert_eq!(acceptance(1.0, 0.0, sym), Ok(0.0));
        assert_eq!(acceptance(0.0, 1e-300, sym), Ok(1.0));
        assert_eq!(acceptance(0.0, 0.0, sym), Ok(0.0));
    }

    #[test]
    fn nan_inf_and_negative_f_are_invalid() {
        let sym = Transition::Symmetric;
        for fy in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -1.0] {
            assert_eq!(
                acceptance(1.0, fy, sym),
                Err(Rejection::InvalidTarget),
                "{fy}"
            );
        }
    }

    #[test]
    fn impossible_proposals_are_flagged() {
        for forward in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let t = Transition::Densities {
                forward,
                reverse: 1.0,
            };
            assert_eq!(
                acceptance(1.0, 1.0, t),
                Err(Rejection::ImpossibleProposal),
                "{forward}"
            );
        }
        // A move that cannot be reversed has acceptance zero.
        let t = Transition::Densities {
            forward: 1.0,
            reverse: 0.0,
        };
        assert_eq!(acceptance(1.0, 1.0, t), Ok(0.0));
    }

    #[test]
    fn extreme_ratios_neither_overflow_nor_lose_digits() {
        let sym = Transition::Symmetric;
        assert_eq!(acceptance(1e300, 1e-300, sym), Ok(0.0));
        assert_eq!(acceptance(1e-300, 1e300, sym), Ok(1.0));
        // Each ratio overflows or underflows alone, their product is moderate:
        // (1e-300 / 1e300) * (1e300 / 1e-300) = 1 * 0.5 (with the 0.5 in the densities)
        let t = Transition::Densities {
            forward: 2e-300,
            reverse: 1e300,
        };
        let a = acceptance(1e300, 1e-300, t).unwrap();
        assert!((a - 0.5).abs() < 1e-12, "{a}");
        // Subnormal f: the ratio 4e-310 / 8e-310 = 0.5 exactly in real arithmetic.
        let a = acceptance(8e-310, 4e-310, sym).unwrap();
        assert!((a - 0.5).abs() < 1e-3, "{a}");
        let t = Transition::Densities {
            forward: 1e-310,
            reverse: 1e-310,
        };
        let a = acceptance(1e-300, 5e-301, t).unwrap();
        assert!((a - 0.5).abs() < 1e-12, "{a}");
    }

    /// Proposes a fixed value, with a fixed transition.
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

    fn chain_with(f: impl Fn(&f64) -> f64, x0: f64, m: Fixed) -> Chain<f64, impl Fn(&f64) -> f64> {
        Chain::new(f, vec![(1.0, Box::new(m) as _)], x0, rng::stream(1, 0)).unwrap()
    }

    #[test]
    fn invalid_and_impossible_proposals_are_counted_and_never_recorded() {
        let f = |x: &f64| if *x < 0.0 { f64::NAN } else { 1.0 };
        let mut c = chain_with(f, 0.5, Fixed(-1.0, Transition::Symmetric));
        let mut tally = Tally::new(|x: &f64| if *x < 0.0 { 1 } else { 0 }, 2);
        c.run(100, &mut tally);
        assert_eq!(c.stats()[0].invalid, 100);
        assert_eq!(c.stats()[0].accepted, 0);
        assert_eq!(*c.state(), 0.5);
        assert_eq!(tally.weight(1), 0.0);
        assert_eq!(tally.weight(0), 100.0);

        let t = Transition::Densities {
            forward: 0.0,
            reverse: 1.0,
        };
        let mut c = chain_with(|_: &f64| 1.0, 0.5, Fixed(0.7, t));
        c.run(10, &mut Discard);
        assert_eq!(c.stats()[0].impossible, 10);
        assert_eq!(*c.state(), 0.5);
    }

    #[test]
    fn a_chain_leaves_a_zero_state() {
        let mut c = chain_with(
            |x: &f64| if *x > 1.0 { 2.0 } else { 0.0 },
            0.0,
            Fixed(2.0, Transition::Symmetric),
        );
        let s = c.step(&mut Discard);
        assert!(s.accepted);
        assert_eq!(c.f_current(), 2.0);
    }

    #[test]
    fn every_step_draws_one_accept_number_and_a_of_0_or_1_is_certain() {
        // f(0) = 3, f(1) = 1, f(2) = 0: from 0 the proposal 2 has a = 0, from 1 the proposal
        // 0 has a = 1 (and so does 0 from 0), from 0 the proposal 1 has a = 1/3. The fixed
        // mutations draw nothing and one mutation needs no choice, so the stream advances by
        // the accept numbers alone: one per step, whatever a is.
        let f = |x: &f64| [3.0, 1.0, 0.0][*x as usize];
        let n = 10_000;
        for (x0, y, moves) in [(0.0, 2.0, Some(0)), (1.0, 0.0, Some(n)), (0.0, 1.0, None)] {
            let mut c = chain_with(f, x0, Fixed(y, Transition::Symmetric));
            c.run(n, &mut Discard);
            if let Some(m) = moves {
                assert_eq!(c.stats()[0].accepted, m, "x0 = {x0}, y = {y}");
            }
            let mut r = rng::stream(1, 0);
            for _ in 0..n {
                rng::uniform(&mut r);
            }
            assert_eq!(
                rng::uniform(c.rng()),
                rng::uniform(&mut r),
                "x0 = {x0}, y = {y}"
            );
        }
    }

    #[test]
    fn bad_setups_are_errors() {
        let r = Chain::<f64, _>::new(|_: &f64| 1.0, vec![], 0.0, rng::stream(0, 0));
        assert!(matches!(r, Err(ChainError::BadMutations(_))));
        let m = || Box::new(Fixed(0.0, Transition::Symmetric)) as BoxedMutation<f64>;
        for w in [f64::NAN, -1.0, 0.0] {
            let r = Chain::new(|_: &f64| 1.0, vec![(w, m())], 0.0, rng::stream(0, 0));
            assert!(matches!(r, Err(ChainError::BadMutations(_))), "{w}");
        }
        let r = Chain::new(|_: &f64| f64::NAN, vec![(1.0, m())], 0.0, rng::stream(0, 0));
        assert!(matches!(r, Err(ChainError::BadStart(_))));
        let mut c = Chain::new(|_: &f64| 1.0, vec![(1.0, m())], 0.0, rng::stream(0, 0)).unwrap();
        assert!(c.start_from_pdf(|_| 0.5, |_| 0.0).is_err());
        c.start_from_pdf(|_| 0.5, |_| 0.25).unwrap();
        assert_eq!(c.weight(), 4.0);
    }

    #[test]
    fn mixture_weights_select_mutations_in_proportion() {
        let ms: Vec<(f64, BoxedMutation<f64>)> = vec![
            (0.1, Box::new(Fixed(0.2, Transition::Symmetric))),
            (0.9, Box::new(Fixed(0.4, Transition::Symmetric))),
        ];
        let mut c = Chain::new(|_: &f64| 1.0, ms, 0.0, rng::stream(3, 0)).unwrap();
        let n = 1_000_000;
        c.run(n, &mut Discard);
        let p = c.stats()[0].proposals as f64 / n as f64;
        // Binomial standard deviation sqrt(0.09 / 1e6) = 3e-4; 5 sigma: false alarm ~6e-7.
        assert!((p - 0.1).abs() < 5.0 * 3e-4, "{p}");
        assert_eq!(c.stats()[0].proposals + c.stats()[1].proposals, n);
        assert_eq!(c.steps(), n);
    }

    #[test]
    fn expected_values_split_the_weight_and_plain_records_once() {
        // f(0) = 3, f(1) = 1: from 0 the proposal 1 has a = 1/3.
        let f = |x: &f64| if *x == 0.0 { 3.0 } else { 1.0 };
        let mut c = chain_with(f, 0.0, Fixed(1.0, Transition::Symmetric));
        c.set_weight(2.0);
        let mut tally = Tally::new(|x: &f64| *x as usize, 2);
        let s = c.step(&mut tally);
        assert!((s.acceptance - 1.0 / 3.0).abs() < 1e-15);
        assert!((tally.weight(0) - 2.0 * 2.0 / 3.0).abs() < 1e-15);
        assert!((tally.weight(1) - 2.0 / 3.0).abs() < 1e-15);

        let mut c = chain_with(f, 0.0, Fixed(1.0, Transition::Symmetric));
        c.set_recording(Recording::Plain);
        let mut tally = Tally::new(|x: &f64| *x as usize, 2);
        let s = c.step(&mut tally);
        let at = if s.accepted { 1 } else { 0 };
        assert_eq!(tally.weight(at), 1.0);
        assert_eq!(tally.weight(1 - at), 0.0);
    }
}
