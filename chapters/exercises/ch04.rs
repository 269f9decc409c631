//! Chapter 4 exercises: perturbations of exponentially distributed size. The step length r
//! is log-uniform on [r_min, r_max] (every decade of sizes equally likely), the direction θ
//! uniform, and the offset (du, dv) = (r sin θ, r cos θ).
//!
//! Replace each `todo!()` with your answer, then run
//!
//!     cargo run --release --bin exercises -- ch04
//!
//! The checker tells you which case is wrong, what you returned and what it expected.
#![allow(unused_variables)]

/// Exercise 4.1. Given a uniform `xi` in [0, 1), return a step length r in
/// [r_min, r_max] (0 < r_min ≤ r_max) whose logarithm is uniform between ln r_min and
/// ln r_max, by inversion: r must be a monotone function of `xi`. With r_min = r_max the
/// length is fixed.
///
/// Hint: write the CDF P(r' ≤ r) of such a length and solve P = ξ (or P = 1 − ξ, as the
/// deck does) for r. The checker tests the distribution, the range, and that your r is one
/// of these two inversions.
pub fn sample_radius(r_min: f64, r_max: f64, xi: f64) -> f64 {
    todo!("exercise 4.1: the step length")
}

/// Exercise 4.2. Return the density T(d) of the offset d = (du, dv) that the perturbation
/// proposes (r_min < r_max): a density over area in the (du, dv) plane, so that its
/// integral over the plane is 1.
///
/// Hint: the length has the density p(r) = 1 / (r ln(r_max / r_min)) on [r_min, r_max];
/// the direction spreads it evenly over the circle |d| = r. How long is that circle? And
/// what is T for a length that is never proposed?
pub fn offset_density(du: f64, dv: f64, r_min: f64, r_max: f64) -> f64 {
    todo!("exercise 4.2: the offset's density")
}

/// Exercise 4.3. A bright disc: f is constant inside the disc of radius `radius` centred
/// at the origin, and 0 outside. The chain is at x = (rho, 0), inside the disc
/// (0 ≤ rho < radius), and proposes y = x + d with the perturbation's offset d. Return the
/// acceptance probability min(1, f(y) / f(x)) averaged over the proposals (r_min ≤ r_max;
/// r_min = r_max is a fixed step length). It must be within 0.001 of the exact value.
///
/// Hint: which proposals are accepted? For one length r, what fraction of the circle of
/// radius r around x lies inside the disc (the law of cosines gives the angle where the
/// circle crosses the edge)? Then average that fraction over the lengths with their density;
/// in s = ln r the density is constant. No closed form is needed: a midpoint rule in s with
/// a few thousand cells is accurate enough.
pub fn disc_acceptance(rho: f64, radius: f64, r_min: f64, r_max: f64) -> f64 {
    todo!("exercise 4.3: the acceptance near the edge of a bright disc")
}
