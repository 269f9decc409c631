//! Chapter 2 exercises: f(x) = (x − 0.5)² on [0, 1], exact pdf 12 (x − 0.5)².
//!
//! Replace each `todo!()` with your answer, then run
//!
//!     cargo run --release --bin exercises -- ch02
//!
//! The checker tells you which case is wrong, what you returned and what it expected.
#![allow(unused_variables)]

/// The target of the chapter, zero outside [0, 1].
fn f(x: f64) -> f64 {
    metropolis::one_dim::f(&x)
}

/// Exercise 2.1. mutate₂ proposes y = x + width · (ξ − 0.5). Return its transition
/// density T₂(x → y).
///
/// Hint: y is uniform on an interval of length `width` centred on x; a density integrates to 1.
pub fn mutate2_density(x: f64, y: f64, width: f64) -> f64 {
    todo!("exercise 2.1: T2(x -> y)")
}

/// Exercise 2.2. In the mix (10% mutate₁, 90% mutate₂), return the acceptance probability
/// of a proposal x → y.
///
/// Hint: are the two mutations symmetric? What is f outside [0, 1]? What should a chain do
/// at x = 0.5, where f(x) = 0?
pub fn mix_acceptance(x: f64, y: f64) -> f64 {
    let _ = f;
    todo!("exercise 2.2: a(x -> y) in the mix")
}

/// Exercise 2.3. Expected-values recording: the chain is at `x`, proposed `y`, accepts with
/// probability `a`, and each step carries weight `w`. Call `record(state, weight)` for what
/// this step records.
///
/// Hint: the deck's section 2.
pub fn record_expected(x: f64, y: f64, a: f64, w: f64, record: &mut dyn FnMut(f64, f64)) {
    todo!("exercise 2.3: expected-values recording")
}

/// Exercise 2.4. Return the x with F(x) = u, where F is the CDF of 12 (x − 0.5)², so that
/// x = inverse_cdf(ξ) is an exact sample of the pdf.
///
/// Hint: integrate the pdf from 0 to x, then solve for x; `f64::cbrt` keeps the sign.
pub fn inverse_cdf(u: f64) -> f64 {
    todo!("exercise 2.4: invert the CDF")
}

/// Exercise 2.5. A chain that uses mutate₂ only starts at a point below 0.5. Predict the
/// pdf its histogram shows after 10,000 mutations (return its density at x; it need not be
/// normalised).
///
/// Hint: can a step of at most ±0.05 cross the zero of f at x = 0.5? Run
/// `cargo run --release --bin ch02_one_dimension` and look at the figure if unsure.
pub fn predicted_density(x: f64) -> f64 {
    todo!("exercise 2.5: predict the mutate2-only histogram")
}
