//! Chapter 1 exercises: the two-state example (Ω = {a, b}, f(a) = 9, f(b) = 1).
//!
//! Replace each `todo!()` with your answer, then run
//!
//!     cargo run --bin exercises -- ch01
//!
//! The checker tells you which case is wrong, what you returned and what it expected.
#![allow(unused_variables)]

use metropolis::two_state::State;

/// The target of the chapter.
fn f(x: State) -> f64 {
    metropolis::two_state::f(&x)
}

/// Exercise 1.1. A mutation proposes a with probability `p_a` and b with probability
/// 1 − p_a, whatever the current state. Return the acceptance probability a(x → y).
///
/// Hint: T(x → y) is the probability of proposing y; a = min(1, f(y) T(y → x) / (f(x) T(x → y))).
/// For p_a = 1/2 you should find a(a → b) = 1/9.
pub fn acceptance(p_a: f64, x: State, y: State) -> f64 {
    todo!("exercise 1.1: the acceptance probability a(x -> y)")
}

/// Exercise 1.2. Implement the acceptance probability from its four ingredients:
/// f(x), f(y), T(x → y) and T(y → x).
///
/// Hint: handle f(y) = 0 (reject), f(x) = 0 (the chain must leave such a state), and f or
/// T values so large that f(y) · T(y → x) overflows: form two ratios before multiplying.
pub fn accept(fx: f64, fy: f64, t_xy: f64, t_yx: f64) -> f64 {
    todo!("exercise 1.2: accept")
}

/// Exercise 1.3. With P(propose a) = `p_a`, return the two probability flows of detailed
/// balance, [f(a) T(a → b) a(a → b), f(b) T(b → a) a(b → a)].
///
/// Hint: use your `acceptance`. Detailed balance says the two are equal.
pub fn balance_flows(p_a: f64) -> [f64; 2] {
    let _ = f;
    todo!("exercise 1.3: the two flows")
}

/// Exercise 1.4. Predict the long-run acceptance rate (accepted proposals over all
/// proposals, a → a counted as accepted) of the chain with P(propose a) = `p_a`.
///
/// Hint: in the long run the chain is in a 90% of the time. From each state, sum over the
/// proposals y of T(x → y) a(x → y). Mutation I (p_a = 1/2) gives 0.6.
pub fn acceptance_rate(p_a: f64) -> f64 {
    todo!("exercise 1.4: predict the acceptance rate")
}
