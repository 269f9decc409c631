//! Checkers for chapter 1's exercises (the two-state example).
//!
//! The learner's stubs are in `chapters/exercises/ch01.rs`; [`solution`] holds the
//! reference answers the tests check the checkers against.

use super::{Verdict, close};
use crate::two_state::{self, State, TwoStateProposal};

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
            &format!("accept(f(x)={fx}, f(y)={fy}, T(x->y)={t_xy}, T(y->x)={t_yx}){hint}"),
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
        let want = solution::balance_flows(p_a);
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
            solution::acceptance_rate(p_a),
            1e-9,
        )?;
    }
    Ok(())
}

/// Reference answers.
pub mod solution {
    use crate::two_state::{self, State, TwoStateProposal};

    fn t(p_a: f64, y: State) -> f64 {
        if y == State::A { p_a } else { 1.0 - p_a }
    }

    // ANCHOR: solution_acceptance
    /// a(x → y) = min(1, f(y) T(x) / (f(x) T(y))) for an independence sampler.
    pub fn acceptance(p_a: f64, x: State, y: State) -> f64 {
        let ratio = (two_state::f(&y) * t(p_a, x)) / (two_state::f(&x) * t(p_a, y));
        ratio.min(1.0)
    }
    // ANCHOR_END: solution_acceptance

    /// The chain's own acceptance.
    pub fn accept(fx: f64, fy: f64, t_xy: f64, t_yx: f64) -> f64 {
        crate::mcmc::chain::acceptance(
            fx,
            fy,
            crate::mcmc::chain::Transition::Densities {
                forward: t_xy,
                reverse: t_yx,
            },
        )
        .unwrap_or(0.0)
    }

    /// Both flows of detailed balance.
    pub fn balance_flows(p_a: f64) -> [f64; 2] {
        let (a, b) = (State::A, State::B);
        [
            two_state::f(&a) * t(p_a, b) * acceptance(p_a, a, b),
            two_state::f(&b) * t(p_a, a) * acceptance(p_a, b, a),
        ]
    }

    /// Σ_x π(x) Σ_y T(x → y) a(x → y), with π(a) = 0.9, π(b) = 0.1.
    pub fn acceptance_rate(p_a: f64) -> f64 {
        let m = TwoStateProposal::new("solution", p_a).expect("valid p_a");
        let pi = |x: State| if x == State::A { 0.9 } else { 0.1 };
        State::ALL
            .iter()
            .map(|&x| {
                pi(x)
                    * State::ALL
                        .iter()
                        .map(|&y| m.t(x, y) * two_state::acceptance(&m, x, y))
                        .sum::<f64>()
            })
            .sum()
    }
}

/// The exercises bound to a learner's answers, in order.
pub fn exercises(
    acceptance: fn(f64, State, State) -> f64,
    accept: fn(f64, f64, f64, f64) -> f64,
    balance_flows: fn(f64) -> [f64; 2],
    acceptance_rate: fn(f64) -> f64,
) -> Vec<super::Exercise> {
    vec![
        super::Exercise {
            id: "1.1",
            title: "the acceptance table a(x -> y)",
            check: Box::new(move || check_acceptance(acceptance)),
        },
        super::Exercise {
            id: "1.2",
            title: "implement accept(f(x), f(y), T(x->y), T(y->x))",
            check: Box::new(move || check_accept(accept)),
        },
        super::Exercise {
            id: "1.3",
            title: "detailed balance: the two flows",
            check: Box::new(move || check_balance_flows(balance_flows)),
        },
        super::Exercise {
            id: "1.4",
            title: "predict the acceptance rate",
            check: Box::new(move || check_acceptance_rate(acceptance_rate)),
        },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mcmc::recording::{Recording, Tally};
    use crate::rng;

    #[test]
    fn checkers_pass_the_reference_solutions() {
        check_acceptance(solution::acceptance).unwrap();
        check_accept(solution::accept).unwrap();
        check_balance_flows(solution::balance_flows).unwrap();
        check_acceptance_rate(solution::acceptance_rate).unwrap();
    }

    #[test]
    fn checkers_reject_known_wrong_answers() {
        // Forgetting the T ratio
        let e =
            check_acceptance(|_, x, y| (two_state::f(&y) / two_state::f(&x)).min(1.0)).unwrap_err();
        assert!(e.contains("a(a -> b) with P(propose a) = 0.9"), "{e}");
        // Multiplying the products: overflows
        let e = check_accept(|fx, fy, txy, tyx| ((fy * tyx) / (fx * txy)).min(1.0)).unwrap_err();
        assert!(e.contains("overflows"), "{e}");
        // Forgetting T altogether
        assert!(check_accept(|fx, fy, _, _| (fy / fx).min(1.0)).is_err());
        // Flows without the acceptance probability
        assert!(check_balance_flows(|p| [9.0 * (1.0 - p), p]).is_err());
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
        });
        assert!(e.is_err());
    }

    #[test]
    fn predicted_acceptance_rate_matches_a_chain() {
        // Mutation I: 0.9 (1/2 + 1/2 * 1/9) + 0.1 = 0.6
        assert!((solution::acceptance_rate(0.5) - 0.6).abs() < 1e-12);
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
}
