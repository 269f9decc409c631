//! Checkers for chapter 1's exercises (the two-state example).
//!
//! The learner's stubs are in `chapters/exercises/ch01.rs`; [`EXERCISES`] lists them with
//! their checkers and hints.

use super::{Exercise, Verdict, close, show};
use crate::two_state::{self, State, TwoStateProposal};

/// The learner's answers, one function per exercise.
pub struct TwoStateAnswers {
    /// 1.1: a(x → y) for the proposal that picks a with probability `p_a`.
    pub acceptance: fn(f64, State, State) -> f64,
    /// 1.2: accept(f(x), f(y), T(x → y), T(y → x)).
    pub accept: fn(f64, f64, f64, f64) -> f64,
    /// 1.3: the two flows of detailed balance.
    pub balance_flows: fn(f64) -> [f64; 2],
    /// 1.4: the long-run acceptance rate.
    pub acceptance_rate: fn(f64) -> f64,
}

/// Chapter 1's exercises, in order.
pub const EXERCISES: &[Exercise<TwoStateAnswers>] = &[
    Exercise {
        id: "1.1",
        function: "acceptance",
        title: "the acceptance table a(x -> y)",
        hint: "T(x -> y) is the probability of proposing y, whatever x is. The acceptance is \
               a(x -> y) = min(1, f(y) T(y -> x) / (f(x) T(x -> y))). For p_a = 1/2 the proposal \
               is symmetric and a(a -> b) = f(b) / f(a) = 1/9.",
        check: |a| check_acceptance(a.acceptance),
    },
    Exercise {
        id: "1.2",
        function: "accept",
        title: "implement accept(f(x), f(y), T(x->y), T(y->x))",
        hint: "Handle the edge cases first: f(y) = 0 or T(y -> x) = 0 rejects (0); f(x) = 0 \
               accepts (1: the chain must leave a state it should never have been in). Then \
               f(y) T(y -> x) can overflow to infinity although the ratio is small: form the \
               two ratios f(y) / f(x) and T(y -> x) / T(x -> y) first and multiply those.",
        check: |a| check_accept(a.accept),
    },
    Exercise {
        id: "1.3",
        function: "balance_flows",
        title: "detailed balance: the two flows",
        hint: "Use your acceptance from 1.1 and the chapter's f: the flow a -> b is \
               f(a) T(a -> b) a(a -> b), with T(a -> b) = 1 - p_a. Detailed balance says the \
               two flows are equal; if yours are not, look at a(a -> b) first.",
        check: |a| check_balance_flows(a.balance_flows),
    },
    Exercise {
        id: "1.4",
        function: "acceptance_rate",
        title: "predict the acceptance rate",
        hint: "In the long run the chain is in a 90% of the time and in b 10%. From each state \
               x, the probability of accepting the next proposal is the sum over the proposals y \
               of T(x -> y) a(x -> y); weigh the two states by the time spent there. Mutation I \
               (p_a = 1/2) gives 0.9 (1/2 + 1/2 * 1/9) + 0.1 = 0.6.",
        check: |a| check_acceptance_rate(a.acceptance_rate),
    },
];

/// The proposal probabilities P(propose a) every checker tries: the deck's three and two
/// that no one would guess.
const P_A: [f64; 5] = [0.5, 0.9, 8.0 / 9.0, 0.3, 0.97];

fn proposal(p_a: f64) -> TwoStateProposal {
    TwoStateProposal::new("exercise", p_a).expect("valid p_a")
}

/// Exercise 1.1: a(x → y) for the proposal that picks a with probability `p_a`.
pub fn check_acceptance(answer: fn(f64, State, State) -> f64) -> Verdict {
    for p_a in P_A {
        let m = proposal(p_a);
        for x in State::ALL {
            for y in State::ALL {
                close(
                    &format!(
                        "a({} -> {}) with P(propose a) = {p_a}",
                        x.label(),
                        y.label()
                    ),
                    answer(p_a, x, y),
                    two_state::acceptance(&m, x, y),
                    1e-9,
                )?;
            }
        }
    }
    Ok(())
}

/// The cases of exercise 1.2: (f(x), f(y), T(x → y), T(y → x), a).
const ACCEPT_CASES: [(f64, f64, f64, f64, f64); 8] = [
    (9.0, 1.0, 0.5, 0.5, 1.0 / 9.0),
    (1.0, 9.0, 0.5, 0.5, 1.0),
    (9.0, 1.0, 0.1, 0.9, 1.0),
    (2.0, 3.0, 0.5, 0.25, 0.75),
    (1.0, 0.0, 0.5, 0.5, 0.0),
    (0.0, 2.0, 0.5, 0.5, 1.0),
    (5.0, 5.0, 0.2, 0.0, 0.0),
    // f(y) T(y -> x) and f(x) T(x -> y) both overflow; their ratio is 1e-10
    (1e200, 1e300, 1e120, 1e10, 1e-10),
];

/// Exercise 1.2: accept(f(x), f(y), T(x → y), T(y → x)).
pub fn check_accept(answer: fn(f64, f64, f64, f64) -> f64) -> Verdict {
    for (fx, fy, t_xy, t_yx, want) in ACCEPT_CASES {
        let hint = if fx > 1e100 {
            " (hint: f(y) T(y->x) overflows to infinity; form f(y)/f(x) and T(y->x)/T(x->y) first)"
        } else if fx == 0.0 {
            " (the chain must leave a state where f = 0)"
        } else {
            ""
        };
        close(
            &format!(
                "accept(f(x)={}, f(y)={}, T(x->y)={}, T(y->x)={}){hint}",
                show(fx),
                show(fy),
                show(t_xy),
                show(t_yx)
            ),
            answer(fx, fy, t_xy, t_yx),
            want,
            1e-9,
        )?;
    }
    Ok(())
}

/// Exercise 1.3: the two probability flows f(a) T(a → b) a(a → b) and f(b) T(b → a) a(b → a).
pub fn check_balance_flows(answer: fn(f64) -> [f64; 2]) -> Verdict {
    for p_a in P_A {
        let [ab, ba] = answer(p_a);
        let want = flows(p_a);
        close(
            &format!("flow a -> b with P(propose a) = {p_a}"),
            ab,
            want[0],
            1e-9,
        )?;
        close(
            &format!("flow b -> a with P(propose a) = {p_a}"),
            ba,
            want[1],
            1e-9,
        )?;
    }
    Ok(())
}

/// Exercise 1.4: the long-run acceptance rate of a chain with P(propose a) = `p_a`.
pub fn check_acceptance_rate(answer: fn(f64) -> f64) -> Verdict {
    for p_a in P_A {
        close(
            &format!(
                "the acceptance rate with P(propose a) = {p_a} (weigh each state by the \
                 fraction of time the chain spends there)"
            ),
            answer(p_a),
            acceptance_rate(p_a),
            1e-9,
        )?;
    }
    Ok(())
}

/// [f(a) T(a → b) a(a → b), f(b) T(b → a) a(b → a)] from the library's acceptance.
fn flows(p_a: f64) -> [f64; 2] {
    let m = proposal(p_a);
    let flow = |x: State, y: State| two_state::f(&x) * m.t(x, y) * two_state::acceptance(&m, x, y);
    [flow(State::A, State::B), flow(State::B, State::A)]
}

/// One minus the rejection rate: in the long run the chain is in a 90% of the time and in b
/// 10%, and only a proposal of the other state can be rejected.
fn acceptance_rate(p_a: f64) -> f64 {
    let m = proposal(p_a);
    let rejected = |x: State, y: State| m.t(x, y) * (1.0 - two_state::acceptance(&m, x, y));
    1.0 - 0.9 * rejected(State::A, State::B) - 0.1 * rejected(State::B, State::A)
}

#[cfg(test)]
#[path = "../../tests/exercise_solutions/ch01.rs"]
mod solution;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mcmc::recording::{Recording, Tally};
    use crate::rng;

    fn solutions() -> TwoStateAnswers {
        TwoStateAnswers {
            acceptance: solution::acceptance,
            accept: solution::accept,
            balance_flows: solution::balance_flows,
            acceptance_rate: solution::acceptance_rate,
        }
    }

    #[test]
    fn every_exercise_passes_the_reference_solution() {
        super::super::assert_every_exercise_passes(EXERCISES, &solutions());
    }

    #[test]
    fn checkers_reject_known_wrong_answers() {
        // Forgetting the T ratio
        let e = check_acceptance(|_, x, y| (two_state::f(&y) / two_state::f(&x)).min(1.0))
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "a(a -> b) with P(propose a) = 0.9: you returned 0.1111111111111111, expected 1"
        );
        // Multiplying the products: overflows
        let e = check_accept(|fx, fy, txy, tyx| ((fy * tyx) / (fx * txy)).min(1.0))
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "accept(f(x)=1e200, f(y)=1e300, T(x->y)=1e120, T(y->x)=10000000000) (hint: f(y) \
             T(y->x) overflows to infinity; form f(y)/f(x) and T(y->x)/T(x->y) first): you \
             returned 1, expected 1e-10"
        );
        // Forgetting T altogether
        let e = check_accept(|fx, fy, _, _| (fy / fx).min(1.0))
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "accept(f(x)=9, f(y)=1, T(x->y)=0.1, T(y->x)=0.9): you returned 0.1111111111111111, expected 1"
        );
        // Flows without the acceptance probability
        let e = check_balance_flows(|p| [9.0 * (1.0 - p), p])
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "flow a -> b with P(propose a) = 0.5: you returned 4.5, expected 0.5"
        );
        // Averaging over states instead of weighting by the time spent there
        let e = check_acceptance_rate(|p| {
            let m = TwoStateProposal::new("w", p).unwrap();
            0.5 * State::ALL
                .iter()
                .map(|&x| {
                    State::ALL
                        .iter()
                        .map(|&y| m.t(x, y) * two_state::acceptance(&m, x, y))
                        .sum::<f64>()
                })
                .sum::<f64>()
        })
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with("the acceptance rate with P(propose a) = 0.5 (weigh each state by the fraction of time the chain spends there): you returned 0.7777777777777778, expected 0.6"),
            "{e}"
        );
    }

    #[test]
    fn predicted_acceptance_rate_matches_a_chain() {
        // Mutation I: 0.9 (1/2 + 1/2 * 1/9) + 0.1 = 0.6
        assert!((acceptance_rate(0.5) - 0.6).abs() < 1e-12);
        let m = &two_state::deck_mutations()[0];
        let mut c = two_state::chain(m, State::A, Recording::Plain, rng::stream(11, 0));
        let n = 400_000;
        c.run(n, &mut Tally::new(|x: &State| x.index(), 2));
        let rate = c.stats()[0].acceptance_rate();
        // The acceptance indicator is a correlated Bernoulli(0.6) series; with a generous
        // integrated autocorrelation time of 3, sd = sqrt(0.24 * 3 / n) = 1.34e-3, and the
        // bound below is 5 sd (false alarm < 1e-6).
        assert!((rate - 0.6).abs() < 6.7e-3, "{rate}");
    }

    #[test]
    fn the_flows_balance() {
        for p_a in P_A {
            let [ab, ba] = flows(p_a);
            assert!((ab - ba).abs() < 1e-12 * ab, "{p_a}: {ab} {ba}");
        }
    }
}
