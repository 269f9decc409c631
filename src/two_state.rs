//! Chapter 1: the two-state example.
//!
//! Ω = {a, b}, f(a) = 9, f(b) = 1, so the chain should spend 9/10 of its time in a. Every
//! mutation of the deck proposes a with a fixed probability `p_a` whatever the current state
//! (an independence sampler), so T(x → a) = p_a and T(x → b) = 1 − p_a:
//! mutation I has p_a = 1/2, mutation II p_a = 9/10 (proportional to f, so everything is
//! accepted), and the variant the extracted slides suggest has p_a = 8/9.
//!
//! Because the state space has two points, everything about such a chain is known in
//! closed form: its acceptance table, its transition matrix and hence its integrated
//! autocorrelation time. The chapter compares the measured numbers with these.

use crate::mcmc::chain::{self, BoxedMutation, Chain, Mutation, Transition};
use crate::mcmc::recording::{Recording, Tally};
use crate::rng::{self, Rng};

/// A state of the two-state example.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum State {
    A,
    B,
}

impl State {
    /// Both states, in table order.
    pub const ALL: [State; 2] = [State::A, State::B];

    /// 0 for a, 1 for b.
    pub fn index(self) -> usize {
        match self {
            State::A => 0,
            State::B => 1,
        }
    }

    /// "a" or "b".
    pub fn label(self) -> &'static str {
        match self {
            State::A => "a",
            State::B => "b",
        }
    }
}

// ANCHOR: target
/// The target: f(a) = 9, f(b) = 1.
pub fn f(x: &State) -> f64 {
    match x {
        State::A => 9.0,
        State::B => 1.0,
    }
}

/// The exact fraction of time a correct chain spends in a: 9 / (9 + 1).
pub const FRACTION_A: f64 = 0.9;
// ANCHOR_END: target

/// Why a two-state proposal cannot be built: a message naming the mutation and the value.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct TwoStateError(pub String);

// ANCHOR: proposal
/// Proposes a with probability `p_a` and b otherwise, whatever the current state.
#[derive(Clone, Debug)]
pub struct TwoStateProposal {
    /// The name used in tables and figures.
    pub name: String,
    /// The probability of proposing a.
    pub p_a: f64,
}

impl TwoStateProposal {
    /// A proposal with P(a) = `p_a`; `p_a` must lie in (0, 1).
    pub fn new(name: &str, p_a: f64) -> Result<Self, TwoStateError> {
        if !(p_a > 0.0 && p_a < 1.0) {
            return Err(TwoStateError(format!(
                "mutation '{name}': P(propose a) = {p_a} must lie strictly between 0 and 1"
            )));
        }
        Ok(TwoStateProposal {
            name: name.to_string(),
            p_a,
        })
    }

    /// T(x → y): the probability of proposing y (independent of x).
    pub fn t(&self, _x: State, y: State) -> f64 {
        match y {
            State::A => self.p_a,
            State::B => 1.0 - self.p_a,
        }
    }
}

impl Mutation<State> for TwoStateProposal {
    fn name(&self) -> &str {
        &self.name
    }

    fn propose(&self, x: &State, y: &mut State, rng: &mut Rng) -> Transition {
        *y = if rng::uniform(rng) < self.p_a {
            State::A
        } else {
            State::B
        };
        Transition::Densities {
            forward: self.t(*x, *y),
            reverse: self.t(*y, *x),
        }
    }
}
// ANCHOR_END: proposal

/// The deck's three mutations: I (1/2, 1/2), II (9/10, 1/10) and the 8/9 variant.
pub fn deck_mutations() -> Vec<TwoStateProposal> {
    vec![
        TwoStateProposal::new("I: 1/2, 1/2", 0.5).unwrap(),
        TwoStateProposal::new("II: 9/10, 1/10", 0.9).unwrap(),
        TwoStateProposal::new("variant: 8/9, 1/9", 8.0 / 9.0).unwrap(),
    ]
}

/// The acceptance probability a(x → y) for a mutation, from the chain's own formula.
pub fn acceptance(m: &TwoStateProposal, x: State, y: State) -> f64 {
    let t = Transition::Densities {
        forward: m.t(x, y),
        reverse: m.t(y, x),
    };
    chain::acceptance(f(&x), f(&y), t).expect("the two-state example has valid densities")
}

/// The table a(x → y) for all four pairs, keyed "a->a", "a->b", "b->a", "b->b".
pub fn acceptance_table(m: &TwoStateProposal) -> Vec<(String, f64)> {
    let mut table = Vec::with_capacity(4);
    for x in State::ALL {
        for y in State::ALL {
            table.push((format!("{}->{}", x.label(), y.label()), acceptance(m, x, y)));
        }
    }
    table
}

// ANCHOR: detailed_balance
/// The largest relative violation of detailed balance,
/// |f(x) T(x → y) a(x → y) − f(y) T(y → x) a(y → x)| / max(both), over all pairs.
pub fn detailed_balance_error(m: &TwoStateProposal, a: impl Fn(State, State) -> f64) -> f64 {
    let mut worst: f64 = 0.0;
    for x in State::ALL {
        for y in State::ALL {
            let flow_xy = f(&x) * m.t(x, y) * a(x, y);
            let flow_yx = f(&y) * m.t(y, x) * a(y, x);
            let scale = flow_xy.abs().max(flow_yx.abs());
            if scale > 0.0 {
                worst = worst.max((flow_xy - flow_yx).abs() / scale);
            }
        }
    }
    worst
}
// ANCHOR_END: detailed_balance

// ANCHOR: exact_iat
/// The probability P(x → y) that one step moves the chain from x to y ≠ x.
pub fn move_probability(m: &TwoStateProposal, x: State, y: State) -> f64 {
    m.t(x, y) * acceptance(m, x, y)
}

/// The exact integrated autocorrelation time of any function of the state: a two-state
/// chain's autocorrelation at lag k is λ^k with λ = 1 − P(a → b) − P(b → a), so
/// τ = 1 + 2 Σ λ^k = (1 + λ) / (1 − λ).
pub fn exact_iat(m: &TwoStateProposal) -> f64 {
    let lambda =
        1.0 - move_probability(m, State::A, State::B) - move_probability(m, State::B, State::A);
    (1.0 + lambda) / (1.0 - lambda)
}
// ANCHOR_END: exact_iat

/// A chain on the two states with a single mutation, started in `x0`.
pub fn chain(
    m: &TwoStateProposal,
    x0: State,
    recording: Recording,
    rng: Rng,
) -> Chain<State, fn(&State) -> f64> {
    let muts: Vec<(f64, BoxedMutation<State>)> = vec![(1.0, Box::new(m.clone()))];
    let mut c = Chain::new(f as fn(&State) -> f64, muts, x0, rng).expect("valid chain");
    c.set_recording(recording);
    c
}

/// The most states of a trajectory [`run`] keeps: enough for its autocorrelation time, and
/// 32 MB however many steps the chain makes.
pub const MAX_TRACE: u64 = 1 << 22;

/// One chain's result: the fraction of time in a and the indicator trace for diagnostics.
pub struct Run {
    /// Recorded weight in a over total, per checkpoint (cumulative), with the step count.
    pub checkpoints: Vec<(u64, f64, f64)>,
    /// Fraction in a after all steps.
    pub fraction_a: f64,
    /// Accepted over proposed.
    pub acceptance_rate: f64,
    /// 1.0 where the chain was in a after step i, else 0.0 (the plain trajectory), for the
    /// first [`MAX_TRACE`] steps.
    pub trace: Vec<f64>,
}

/// Runs a chain for `steps` steps, started from the stationary distribution itself (x0 = a
/// with probability 0.9) so that there is no start-up bias, recording the cumulative
/// fraction in a at each of `checkpoints` (step counts, ascending) together with the
/// elapsed seconds. Keeps the state trajectory (its first [`MAX_TRACE`] states) if
/// `keep_trace`.
pub fn run(
    m: &TwoStateProposal,
    recording: Recording,
    steps: u64,
    checkpoints: &[u64],
    keep_trace: bool,
    mut rng: Rng,
) -> Run {
    let x0 = if rng::uniform(&mut rng) < FRACTION_A {
        State::A
    } else {
        State::B
    };
    let mut c = chain(m, x0, recording, rng);
    let mut tally = Tally::new(|x: &State| x.index(), 2);
    let kept = if keep_trace { steps.min(MAX_TRACE) } else { 0 };
    let mut trace = Vec::with_capacity(kept as usize);
    let mut out = Vec::with_capacity(checkpoints.len());
    let mut next = checkpoints.iter().copied().peekable();
    let start = std::time::Instant::now();
    for i in 1..=steps {
        c.step(&mut tally);
        if i <= kept {
            trace.push(if *c.state() == State::A { 1.0 } else { 0.0 });
        }
        while next.peek() == Some(&i) {
            out.push((i, start.elapsed().as_secs_f64(), tally.fraction(0)));
            next.next();
        }
    }
    Run {
        checkpoints: out,
        fraction_a: tally.fraction(0),
        acceptance_rate: c.stats()[0].acceptance_rate(),
        trace,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn get(table: &[(String, f64)], key: &str) -> f64 {
        table.iter().find(|(k, _)| k == key).unwrap().1
    }

    #[test]
    fn acceptance_tables_match_the_deck() {
        let [one, two, variant] = deck_mutations().try_into().unwrap();
        let t = acceptance_table(&one);
        assert!((get(&t, "a->b") - 1.0 / 9.0).abs() < 1e-15);
        for k in ["a->a", "b->a", "b->b"] {
            assert_eq!(get(&t, k), 1.0, "{k}");
        }
        let t = acceptance_table(&two);
        for (k, a) in &t {
            assert!((a - 1.0).abs() < 1e-15, "{k}: {a}");
        }
        let t = acceptance_table(&variant);
        assert!((get(&t, "a->b") - 8.0 / 9.0).abs() < 1e-15);
        assert_eq!(get(&t, "b->a"), 1.0);
    }

    #[test]
    fn detailed_balance_holds_for_metropolis_and_fails_for_always_accept() {
        for m in deck_mutations() {
            assert!(detailed_balance_error(&m, |x, y| acceptance(&m, x, y)) < 1e-15);
        }
        let one = &deck_mutations()[0];
        // Accepting everything breaks detailed balance for mutation I: 9 * 1/2 vs 1 * 1/2.
        let e = detailed_balance_error(one, |_, _| 1.0);
        assert!((e - 8.0 / 9.0).abs() < 1e-15, "{e}");
    }

    #[test]
    fn exact_iat_values() {
        let [one, two, variant] = deck_mutations().try_into().unwrap();
        assert!((exact_iat(&one) - 2.6).abs() < 1e-12);
        assert!((exact_iat(&two) - 1.0).abs() < 1e-12);
        assert!((exact_iat(&variant) - 82.0 / 80.0).abs() < 1e-12);
    }

    #[test]
    fn bad_probabilities_are_rejected() {
        for p in [0.0, 1.0, -0.1, f64::NAN] {
            assert!(TwoStateProposal::new("x", p).is_err(), "{p}");
        }
    }
}

/// The measurements of one mutation and one recording mode over several chains.
#[derive(Clone, Debug)]
pub struct Study {
    /// The mutation's name.
    pub name: String,
    /// Plain or expected values.
    pub recording: Recording,
    /// Steps per chain.
    pub steps: u64,
    /// Chains run.
    pub chains: usize,
    /// Per checkpoint: steps, mean seconds, root-mean-square over chains of |estimate − 0.9|.
    pub error_curve: Vec<(u64, f64, f64)>,
    /// The fraction of time in a, averaged over chains.
    pub fraction_a: f64,
    /// |fraction_a − 0.9|.
    pub error: f64,
    /// Accepted over proposed, over all chains.
    pub acceptance_rate: f64,
    /// The integrated autocorrelation time of the indicator of a, measured on the first chain.
    pub tau: f64,
    /// The exact integrated autocorrelation time.
    pub tau_exact: f64,
    /// Effective sample size of the first chain: steps / tau.
    pub ess: f64,
    /// Seconds for all chains.
    pub seconds: f64,
}

/// Runs `chains` chains of `steps` steps for mutation `m` (streams `seed`, `stream0 + k`),
/// measuring the error against 0.9 at log-spaced checkpoints.
pub fn study(
    m: &TwoStateProposal,
    recording: Recording,
    steps: u64,
    chains: usize,
    seed: u64,
    stream0: u64,
    mut progress: impl FnMut(u64),
) -> Study {
    let checkpoints = crate::mcmc::checkpoints::log_checkpoints(10.min(steps), steps, 4);
    let mut sq = vec![0.0; checkpoints.len()];
    let mut secs = vec![0.0; checkpoints.len()];
    let mut fraction = 0.0;
    let mut accepted = 0.0;
    let mut tau = f64::NAN;
    let start = std::time::Instant::now();
    for k in 0..chains {
        let r = run(
            m,
            recording,
            steps,
            &checkpoints,
            k == 0,
            rng::stream(seed, stream0 + k as u64),
        );
        for (i, (_, s, fr)) in r.checkpoints.iter().enumerate() {
            sq[i] += (fr - FRACTION_A).powi(2);
            secs[i] += s;
        }
        if k == 0 {
            tau = crate::stats::autocorr::integrated_autocorrelation_time(&r.trace)
                .map(|iat| iat.tau)
                .unwrap_or(steps as f64);
        }
        fraction += r.fraction_a;
        accepted += r.acceptance_rate;
        progress(steps);
    }
    let n = chains as f64;
    let fraction_a = fraction / n;
    Study {
        name: m.name.clone(),
        recording,
        steps,
        chains,
        error_curve: checkpoints
            .iter()
            .enumerate()
            .map(|(i, &c)| (c, secs[i] / n, (sq[i] / n).sqrt()))
            .collect(),
        fraction_a,
        error: (fraction_a - FRACTION_A).abs(),
        acceptance_rate: accepted / n,
        tau,
        tau_exact: exact_iat(m),
        ess: steps as f64 / tau.max(1.0),
        seconds: start.elapsed().as_secs_f64(),
    }
}
