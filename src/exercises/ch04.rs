//! Checkers for chapter 4's exercises (exponentially distributed perturbation sizes).
//!
//! The learner's stubs are in `chapters/exercises/ch04.rs`; [`EXERCISES`] lists them with
//! their checkers and hints. The three exercises follow the
//! mutation of [`crate::exponential`]: draw its step length, write down the density of the
//! (du, dv) offset it proposes, and predict how often it is accepted next to the edge of a
//! bright region. Only the (u, v) part of the mutation appears; the time step works the same
//! way in one dimension.

use std::f64::consts::PI;

use super::{CheckError, Exercise, Verdict, wrong};
use crate::exponential::ExponentialPerturbation;
use crate::rng;
use crate::stats::gof;
use crate::stats::sum::CompensatedSum;

/// The learner's answers, one function per exercise.
pub struct ExponentialAnswers {
    /// 4.1: the step length by inversion.
    pub sample_radius: fn(f64, f64, f64) -> f64,
    /// 4.2: the density of the (du, dv) offset.
    pub offset_density: fn(f64, f64, f64, f64) -> f64,
    /// 4.3: the acceptance near the edge of a bright disc.
    pub disc_acceptance: fn(f64, f64, f64, f64) -> f64,
}

/// Chapter 4's exercises, in order.
pub const EXERCISES: &[Exercise<ExponentialAnswers>] = &[
    Exercise {
        id: "4.1",
        function: "sample_radius",
        title: "sample the step length by inversion",
        hint: "Write the CDF P(r' <= r) = ln(r / r_min) / ln(r_max / r_min) of such a length and \
               solve P = xi (or P = 1 - xi, as the deck does) for r. The checker tests the \
               distribution, the range, and that your r is one of these two inversions.",
        check: |a| check_sample_radius(a.sample_radius),
    },
    Exercise {
        id: "4.2",
        function: "offset_density",
        title: "the density of the (du, dv) offset",
        hint: "The direction spreads the length's density p(r) evenly over the circle |d| = r. \
               How long is that circle? A density over area integrates to 1 over the plane in \
               polar coordinates, dA = r dr dθ. And what is T for a length that is never \
               proposed?",
        check: |a| check_offset_density(a.offset_density),
    },
    Exercise {
        id: "4.3",
        function: "disc_acceptance",
        title: "the acceptance near the edge of a bright disc",
        hint: "Which proposals are accepted? For one length r, what fraction of the circle of \
               radius r around x lies inside the disc (the law of cosines gives the angle where \
               the circle crosses the edge)? Then average that fraction over the lengths with \
               their density; in s = ln r the density is constant. No closed form is needed: a \
               midpoint rule in s with a few thousand cells is accurate enough.",
        check: |a| check_disc_acceptance(a.disc_acceptance),
    },
];

/// Checks that `got` is within `tol` of `want` relative to |want| alone (the densities and
/// radii here are far from 1, so [`super::close`]'s floor of 1 would be too loose); a `want`
/// of 0 needs exactly 0.
fn close_relative(what: &str, got: f64, want: f64, tol: f64) -> Verdict {
    if got.is_nan() || (got - want).abs() > tol * want.abs() {
        wrong(format!("{what}: you returned {got}, expected {want}"))
    } else {
        Ok(())
    }
}

/// The step-length ranges (r_min, r_max) of exercise 4.1, in pixels: a range like the
/// chapter's, one spanning more than eight decades, a narrow one and a fixed length.
pub const RADIUS_RANGES: [(f64, f64); 4] = [(0.1, 12.0), (1e-6, 400.0), (2.0, 2.5), (3.0, 3.0)];

/// The uniforms ξ at which exercise 4.1 compares the learner's radius with the inverse CDF:
/// both ends of [0, 1) and points between.
const RADIUS_XI: [f64; 9] = [
    0.0,
    0.05,
    0.1,
    0.25,
    0.5,
    0.75,
    0.9,
    0.99,
    1.0 - f64::EPSILON / 2.0,
];

/// Samples per range in 4.1's Kolmogorov–Smirnov test.
const RADIUS_N: usize = 20_000;

/// The overall false-alarm rate of 4.1's Kolmogorov–Smirnov tests: each of the three ranges
/// with r_min < r_max is tested at a third of it (Bonferroni), so a correct sampler fails
/// with probability at most 10⁻³ for a random seed (and never for the fixed one).
pub const RADIUS_FALSE_ALARM: f64 = 1e-3;

/// How far (relative) a radius may stray outside [r_min, r_max] by rounding alone in 4.1:
/// exp(±ln(r_max / r_min) ξ) loses a few units in the last place (about 10⁻¹⁵).
const RADIUS_RANGE_SLACK: f64 = 1e-12;

/// How close (relative) a radius must be to the inverse CDF in 4.1: rounding differences
/// between equivalent formulas are about 10⁻¹⁵; a wrong formula is off by far more.
const RADIUS_TOL: f64 = 1e-9;

/// Exercise 4.1: the step length r = sample_radius(r_min, r_max, ξ), log-uniform on
/// [r_min, r_max], drawn by inversion.
///
/// Checks, for each of [`RADIUS_RANGES`]:
/// 1. every r (on a grid of ξ and for 20,000 uniforms from a fixed seed) is finite and in
///    [r_min, r_max], so a fixed range gives r = r_min;
/// 2. the 20,000 radii follow the CDF ln(r / r_min) / ln(r_max / r_min) (a KS test, see
///    [`RADIUS_FALSE_ALARM`]): this is what the chain needs;
/// 3. r is the inverse CDF of ξ, in either orientation: r_max exp(−ln(r_max / r_min) ξ)
///    (the deck's, F⁻¹(1 − ξ)) or r_min exp(ln(r_max / r_min) ξ) (F⁻¹(ξ)), both sampling the
///    same distribution. The orientation is the one closer at ξ = 0, the same for all ξ.
///
/// Step 3 asks for inversion, not only for the right distribution: a monotone map keeps
/// stratified or low-discrepancy ξ well spread, and a mutation that nudges the uniforms ξ
/// themselves relies on nearby ξ giving nearby r. A sampler with the right distribution that is not
/// an inversion (such as one that reuses ξ as frac(2ξ)) is therefore told so and fails.
pub fn check_sample_radius(answer: fn(f64, f64, f64) -> f64) -> Verdict {
    let tested = RADIUS_RANGES.iter().filter(|(lo, hi)| lo < hi).count();
    for (k, &(r_min, r_max)) in RADIUS_RANGES.iter().enumerate() {
        let call = |xi: f64| format!("sample_radius(r_min = {r_min}, r_max = {r_max}, xi = {xi})");
        // 1. Every radius in range, on the grid and on random uniforms
        let mut r = rng::stream(4, 1 + k as u64);
        let random: Vec<f64> = (0..RADIUS_N).map(|_| rng::uniform(&mut r)).collect();
        let mut radii = Vec::with_capacity(RADIUS_N);
        for (i, &xi) in RADIUS_XI.iter().chain(&random).enumerate() {
            let s = answer(r_min, r_max, xi);
            let inside =
                s >= r_min * (1.0 - RADIUS_RANGE_SLACK) && s <= r_max * (1.0 + RADIUS_RANGE_SLACK);
            if !inside {
                return wrong(format!(
                    "{} returned {s}, which is not in [r_min, r_max] = [{r_min}, {r_max}]",
                    call(xi)
                ));
            }
            if i >= RADIUS_XI.len() {
                radii.push(s);
            }
        }
        if r_min == r_max {
            continue;
        }
        // 2. The distribution: log-uniform
        let exact = ExponentialPerturbation::new(r_min, r_max, 1.0, 1.0)?;
        let ks = gof::ks(&radii, |s| exact.radius_cdf(s))?;
        let alarm = RADIUS_FALSE_ALARM / tested as f64;
        if ks.p_value < alarm {
            return wrong(format!(
                "the radii of sample_radius(r_min = {r_min}, r_max = {r_max}, xi) are not \
                 log-uniform: over {RADIUS_N} uniforms xi their largest gap from the CDF \
                 ln(r / r_min) / ln(r_max / r_min) is {:.4}, p = {:.2e} (a KS test, false alarm \
                 {alarm:.1e}); every decade between r_min and r_max must be equally likely, so \
                 ln r (not r) is uniform",
                ks.statistic, ks.p_value
            ));
        }
        // 3. By inversion, in the orientation the answer takes at ξ = 0
        let log_ratio = (r_max / r_min).ln();
        let decreasing = |xi: f64| r_max * (-log_ratio * xi).exp();
        let increasing = |xi: f64| r_min * (log_ratio * xi).exp();
        let at_zero = answer(r_min, r_max, 0.0);
        let (form, name): (&dyn Fn(f64) -> f64, &str) =
            if (at_zero - r_max).abs() <= (at_zero - r_min).abs() {
                (&decreasing, "r_max exp(-ln(r_max / r_min) xi)")
            } else {
                (&increasing, "r_min exp(ln(r_max / r_min) xi)")
            };
        for xi in RADIUS_XI {
            let (got, want) = (answer(r_min, r_max, xi), form(xi));
            if got.is_nan() || (got - want).abs() > RADIUS_TOL * want {
                return wrong(format!(
                    "{} returned {got}, but the inverse CDF {name} gives {want}: your radii \
                     look log-uniform, but r must be a monotone function of xi (the inverse of \
                     the CDF at xi or at 1 - xi), so that nearby xi give nearby r",
                    call(xi)
                ));
            }
        }
    }
    Ok(())
}

/// The ranges (r_min, r_max) of exercise 4.2, in pixels: the chapter's kind, a wide one and
/// a narrow one.
pub const DENSITY_RANGES: [(f64, f64); 3] = [(0.1, 12.0), (1.0, 400.0), (0.5, 0.6)];

/// How far ∫ T over the plane may be from 1 in 4.2. The integral is a midpoint rule in
/// s = ln |d| whose cells end exactly at ln r_min and ln r_max; for the correct density
/// |d|² T is constant on each cell (1 / (2π ln(r_max / r_min)) inside, 0 outside), so the rule
/// is exact up to rounding (about 10⁻¹² with a compensated sum). The forgotten Jacobian or a
/// missing 2π are off by O(1).
pub const INTEGRAL_TOL: f64 = 1e-6;

/// How close (relative) T must be to the library's density at each point of 4.2.
const DENSITY_TOL: f64 = 1e-9;

/// The integral of `answer` over the (du, dv) plane for one range, in polar coordinates with
/// s = ln r (area r dr dθ = r² ds dθ): 4000 cells across the annulus and 1000 on each side of
/// it (a factor 2 in r), 16 directions off the axes.
fn plane_integral(answer: fn(f64, f64, f64, f64) -> f64, r_min: f64, r_max: f64) -> f64 {
    let (lo, hi) = (r_min.ln(), r_max.ln());
    let segments = [
        (lo - 2f64.ln(), lo, 1000),
        (lo, hi, 4000),
        (hi, hi + 2f64.ln(), 1000),
    ];
    let n_theta = 16;
    let mut total = CompensatedSum::ZERO;
    for (s0, s1, n) in segments {
        let ds = (s1 - s0) / n as f64;
        for i in 0..n {
            let r = (s0 + ds * (i as f64 + 0.5)).exp();
            for j in 0..n_theta {
                let theta = 2.0 * PI * (j as f64 + 0.3) / n_theta as f64;
                let t = answer(r * theta.sin(), r * theta.cos(), r_min, r_max);
                total.add(t * r * r * ds * 2.0 * PI / n_theta as f64);
            }
        }
    }
    total.value()
}

/// Exercise 4.2: the density T(d) = offset_density(du, dv, r_min, r_max) of the (du, dv)
/// offset the exponential perturbation proposes (r_min < r_max), a density over area.
///
/// Checks, for each of [`DENSITY_RANGES`]: T = 0 at d = 0, just inside r_min, just outside
/// r_max and far away; T finite, ≥ 0 and T(d) = T(−d) at 200 random points (fixed seed);
/// ∫ T over the plane = 1 (see [`INTEGRAL_TOL`]); and T equal to the library's
/// [`ExponentialPerturbation::offset_density`] (without its time factor) at 20 points
/// across the annulus, to a relative 10⁻⁹.
pub fn check_offset_density(answer: fn(f64, f64, f64, f64) -> f64) -> Verdict {
    for (k, &(r_min, r_max)) in DENSITY_RANGES.iter().enumerate() {
        let call = |du: f64, dv: f64| {
            format!("offset_density(du = {du}, dv = {dv}, r_min = {r_min}, r_max = {r_max})")
        };
        // Zero where no offset is ever proposed
        let (c, s) = (0.6, 0.8);
        for r in [
            0.0,
            r_min * (1.0 - 1e-6),
            r_max * (1.0 + 1e-6),
            10.0 * r_max,
        ] {
            let (du, dv) = (r * c, -r * s);
            let t = answer(du, dv, r_min, r_max);
            if t != 0.0 {
                return wrong(format!(
                    "{} returned {t}, expected 0: the step length |d| = {r} is outside \
                     [r_min, r_max], so no such offset is ever proposed",
                    call(du, dv)
                ));
            }
        }
        // Finite, non-negative and symmetric at random points in and around the annulus
        let mut g = rng::stream(4, 20 + k as u64);
        let (lo, hi) = ((r_min / 2.0).ln(), (2.0 * r_max).ln());
        for _ in 0..200 {
            let r = (lo + (hi - lo) * rng::uniform(&mut g)).exp();
            let theta = 2.0 * PI * rng::uniform(&mut g);
            let (du, dv) = (r * theta.sin(), r * theta.cos());
            let (t, back) = (answer(du, dv, r_min, r_max), answer(-du, -dv, r_min, r_max));
            if !(t.is_finite() && t >= 0.0) {
                return wrong(format!(
                    "{} returned {t}: a density is a finite number ≥ 0",
                    call(du, dv)
                ));
            }
            if (t - back).abs() > 1e-12 * t.max(back) {
                return wrong(format!(
                    "{} = {t} but {} = {back}: the offset's density depends on |d| alone, so \
                     d and -d are equally likely (which makes the mutation symmetric)",
                    call(du, dv),
                    call(-du, -dv)
                ));
            }
        }
        // One over the plane
        let integral = plane_integral(answer, r_min, r_max);
        if integral.is_nan() || (integral - 1.0).abs() > INTEGRAL_TOL {
            return wrong(format!(
                "offset_density(du, dv, r_min = {r_min}, r_max = {r_max}) integrates to \
                 {integral} over the (du, dv) plane, not 1: it is a density over area, and the \
                 length density p(r) = 1 / (r ln(r_max / r_min)) is spread over a circle of \
                 circumference 2 pi r"
            ));
        }
        // The library's values, with its time factor (1/2 per sign of a fixed dt) divided out
        let lib = ExponentialPerturbation::new(r_min, r_max, 0.01, 0.01)?;
        for i in 0..20 {
            let frac = (i as f64 + 0.5) / 20.0;
            let r = r_min * (r_max / r_min).powf(frac);
            let theta = 2.0 * PI * (0.37 * i as f64).fract();
            let (du, dv) = (r * theta.sin(), r * theta.cos());
            close_relative(
                &call(du, dv),
                answer(du, dv, r_min, r_max),
                2.0 * lib.offset_density(du, dv, 0.01),
                DENSITY_TOL,
            )?;
        }
    }
    Ok(())
}

/// The cases (ρ, R, r_min, r_max) of exercise 4.3: a state at distance ρ from the centre of
/// a disc of radius R, perturbed with steps in [r_min, r_max]. From the centre, halfway out,
/// near the edge with two ranges, a small disc with a wide range, and a fixed step length.
pub const DISC_CASES: [(f64, f64, f64, f64); 6] = [
    (0.0, 10.0, 0.1, 12.0),
    (5.0, 10.0, 0.1, 12.0),
    (9.5, 10.0, 0.1, 12.0),
    (9.9, 10.0, 0.5, 40.0),
    (2.0, 3.0, 0.1, 100.0),
    (5.0, 10.0, 8.0, 8.0),
];

/// Proposals per case in 4.3's Monte Carlo estimate (standard error at most 0.0016).
pub const DISC_N: usize = 100_000;

/// Standard errors the learner's acceptance may differ from 4.3's Monte Carlo estimate (on
/// top of [`DISC_TOL`]). The estimate is deterministic (fixed seed); for a correct answer a
/// binomial error beyond 5 standard errors has probability about 6 · 10⁻⁷ per case.
pub const DISC_STD_ERRORS: f64 = 5.0;

/// How far the learner's acceptance may be from the exact value in 4.3 (absolute). The
/// answer is an integral the learner evaluates numerically. Its integrand has a step at
/// r = R when ρ = 0, where a midpoint rule of n cells in ln r errs by up to 1 / (2n), and
/// square-root kinks at r = R ∓ ρ otherwise: 10⁻³ lets 1000 cells or more pass (measured:
/// 1000 and 2000 cells are within 10⁻⁴ in every case) while 100 cells, off by
/// 1.9 · 10⁻³ from the centre, fail. It is comparable to the
/// Monte Carlo standard error (0.0006 to 0.0016), and far below the error of ignoring the
/// dark outside of the disc (1 − a = 0.04 to 0.64).
pub const DISC_TOL: f64 = 1e-3;

/// The fraction of the circle of radius r about the point (ρ, 0) inside the disc of radius
/// R about the origin: the directions θ with |(ρ, 0) + r (cos θ, sin θ)| < R, that is
/// cos θ < k = (R² − ρ² − r²) / (2ρr), a fraction 1 − arccos(k) / π of them.
fn inside_fraction(rho: f64, radius: f64, r: f64) -> f64 {
    if rho == 0.0 {
        return f64::from(u8::from(r <= radius));
    }
    let k = (radius * radius - rho * rho - r * r) / (2.0 * rho * r);
    1.0 - k.clamp(-1.0, 1.0).acos() / PI
}

/// The acceptance of 4.3 to about 10⁻⁶: [`inside_fraction`] integrated against
/// the log-uniform length by the midpoint rule in ln r, with 100,000 cells between each pair
/// of the points ln r_min, ln(R − ρ), ln(R + ρ), ln r_max where the integrand has a kink or
/// a step (so no cell straddles one).
fn disc_acceptance_exact(rho: f64, radius: f64, r_min: f64, r_max: f64) -> f64 {
    if r_min == r_max {
        return inside_fraction(rho, radius, r_min);
    }
    let (lo, hi) = (r_min.ln(), r_max.ln());
    let mut cuts = vec![lo, hi];
    for r in [radius - rho, radius + rho] {
        if r > r_min && r < r_max {
            cuts.push(r.ln());
        }
    }
    cuts.sort_by(f64::total_cmp);
    let n = 100_000;
    let mut sum = CompensatedSum::ZERO;
    for w in cuts.windows(2) {
        let ds = (w[1] - w[0]) / n as f64;
        for i in 0..n {
            let r = (w[0] + ds * (i as f64 + 0.5)).exp();
            sum.add(inside_fraction(rho, radius, r) * ds);
        }
    }
    sum.value() / (hi - lo)
}

/// The acceptance of 4.3 measured with the library's mutation: [`DISC_N`] offsets of
/// [`ExponentialPerturbation::sample_offset`] from (ρ, 0), accepted when they land in the
/// disc. Returns the estimate and its standard error.
fn disc_acceptance_measured(
    case: usize,
    rho: f64,
    radius: f64,
    r_min: f64,
    r_max: f64,
) -> Result<(f64, f64), CheckError> {
    let m = ExponentialPerturbation::new(r_min, r_max, 0.01, 0.01)?;
    let mut g = rng::stream(43, case as u64);
    let mut accepted = 0usize;
    for _ in 0..DISC_N {
        let (du, dv, _) = m.sample_offset(&mut g);
        // f is constant on the disc: a = min(1, f(y) / f(x)) is 1 inside, 0 outside
        accepted += usize::from((rho + du).hypot(dv) < radius);
    }
    let a = accepted as f64 / DISC_N as f64;
    Ok((a, (a * (1.0 - a) / DISC_N as f64).sqrt()))
}

/// Exercise 4.3: the expected acceptance probability disc_acceptance(ρ, R, r_min, r_max) of
/// the exponential perturbation (its (du, dv) part) from a state at distance ρ < R from the
/// centre of a disc of radius R, with f constant on the disc and 0 outside.
///
/// Checks, for each of [`DISC_CASES`]: the answer is a probability; it is within
/// [`DISC_STD_ERRORS`] standard errors (plus [`DISC_TOL`]) of a Monte Carlo estimate made
/// with the library's mutation; and within [`DISC_TOL`] of the exact value.
pub fn check_disc_acceptance(answer: fn(f64, f64, f64, f64) -> f64) -> Verdict {
    for (k, &(rho, radius, r_min, r_max)) in DISC_CASES.iter().enumerate() {
        let call = format!(
            "disc_acceptance(rho = {rho}, radius = {radius}, r_min = {r_min}, r_max = {r_max})"
        );
        let got = answer(rho, radius, r_min, r_max);
        if !(0.0..=1.0).contains(&got) {
            return wrong(format!("{call} returned {got}, which is not a probability"));
        }
        let (mc, se) = disc_acceptance_measured(k, rho, radius, r_min, r_max)?;
        if (got - mc).abs() > DISC_STD_ERRORS * se + DISC_TOL {
            let side = if got > mc { "too high" } else { "too low" };
            return wrong(format!(
                "{call} returned {got}, {side}: the library's exponential perturbation, run \
                 {DISC_N} times from (rho, 0), accepts {mc:.4} ± {se:.4} of its proposals (you \
                 are more than {DISC_STD_ERRORS} standard errors + {DISC_TOL} away). A proposal is \
                 accepted only if it lands in the disc, where f > 0"
            ));
        }
        let exact = disc_acceptance_exact(rho, radius, r_min, r_max);
        if (got - exact).abs() > DISC_TOL {
            return wrong(format!(
                "{call}: you returned {got}, expected {exact:.6} (to within {DISC_TOL}); is \
                 your integral over the step length fine enough, and weighted by its density?"
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
#[path = "../../tests/exercise_solutions/ch04.rs"]
mod solution;

#[cfg(test)]
mod tests {
    use super::*;

    fn solutions() -> ExponentialAnswers {
        ExponentialAnswers {
            sample_radius: solution::sample_radius,
            offset_density: solution::offset_density,
            disc_acceptance: solution::disc_acceptance,
        }
    }

    #[test]
    fn every_exercise_passes_the_reference_solution() {
        super::super::assert_every_exercise_passes(EXERCISES, &solutions());
    }

    #[test]
    fn the_inside_fraction_is_the_solution_s_circle_fraction() {
        for (rho, radius) in [(0.0, 10.0), (5.0, 10.0), (9.9, 10.0), (2.0, 3.0)] {
            for r in [
                0.01, 0.1, 1.0, 4.9, 5.0, 5.1, 9.0, 10.0, 14.9, 15.0, 20.0, 100.0,
            ] {
                let (a, b) = (
                    inside_fraction(rho, radius, r),
                    solution::circle_fraction(rho, radius, r),
                );
                // Where the circle touches the edge (r = R - ρ) the arccos has a square-root
                // kink: rounding of k near 1 moves the fraction by up to ~1e-8 there
                assert!((a - b).abs() < 1e-7, "{rho} {radius} {r}: {a} {b}");
            }
        }
    }

    #[test]
    fn sample_radius_accepts_the_other_inversion() {
        // F⁻¹(ξ) instead of F⁻¹(1 − ξ): the same distribution, also an inversion
        check_sample_radius(|lo, hi, xi| lo * ((hi / lo).ln() * xi).exp()).unwrap();
        // and the library's own sampler
        check_sample_radius(|lo, hi, xi| {
            ExponentialPerturbation::new(lo, hi, 1.0, 1.0)
                .unwrap()
                .sample_radius(xi)
        })
        .unwrap();
    }

    #[test]
    fn sample_radius_rejects_known_wrong_answers() {
        // Uniform in r: in range, but most steps are large
        let e = check_sample_radius(|lo, hi, xi| lo + (hi - lo) * xi)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with(
                "the radii of sample_radius(r_min = 0.1, r_max = 12, xi) are not log-uniform"
            ),
            "{e}"
        );
        assert!(e.contains("false alarm 3.3e-4"), "{e}");
        // The wrong sign in the exponent: grows past r_max
        let e = check_sample_radius(|lo, hi, xi| hi * ((hi / lo).ln() * xi).exp())
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("sample_radius(r_min = 0.1, r_max = 12, xi = 0.05) returned 15.24")
                && e.ends_with("which is not in [r_min, r_max] = [0.1, 12]"),
            "{e}"
        );
        // Starting from r_min with the deck's sign: shrinks below r_min
        let e = check_sample_radius(|lo, hi, xi| lo * (-(hi / lo).ln() * xi).exp())
            .unwrap_err()
            .to_string();
        assert!(e.contains("xi = 0.05) returned 0.07"), "{e}");
        // A decimal logarithm: in range, but the lengths stop short of r_min
        let e = check_sample_radius(|lo, hi, xi| hi * (-(hi / lo).log10() * xi).exp())
            .unwrap_err()
            .to_string();
        assert!(e.contains("are not log-uniform"), "{e}");
        // The right distribution, but not an inversion: ξ reused as frac(2ξ)
        let e =
            check_sample_radius(|lo, hi, xi| solution::sample_radius(lo, hi, (2.0 * xi).fract()))
                .unwrap_err()
                .to_string();
        assert!(
            e.starts_with("sample_radius(r_min = 0.1, r_max = 12, xi = 0.05) returned 7.4346")
                && e.contains("but the inverse CDF r_max exp(-ln(r_max / r_min) xi) gives 9.4454"),
            "{e}"
        );
        assert!(e.contains("your radii look log-uniform"), "{e}");
    }

    #[test]
    fn offset_density_rejects_known_wrong_answers() {
        // Forgetting the 1 / (2π r) that spreads the length over its circle
        let e = check_offset_density(|du, dv, lo, hi| {
            let r = du.hypot(dv);
            if (lo..=hi).contains(&r) {
                1.0 / (r * (hi / lo).ln())
            } else {
                0.0
            }
        })
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with("offset_density(du, dv, r_min = 0.1, r_max = 12) integrates to 15.6")
                && e.contains("over the (du, dv) plane, not 1"),
            "{e}"
        );
        // Forgetting only the 2π
        let e = check_offset_density(|du, dv, lo, hi| {
            2.0 * PI * solution::offset_density(du, dv, lo, hi)
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("integrates to 6.28318"), "{e}");
        // Uniform on the annulus: integrates to one, wrong shape
        let e = check_offset_density(|du, dv, lo, hi| {
            let r = du.hypot(dv);
            if (lo..=hi).contains(&r) {
                1.0 / (PI * (hi * hi - lo * lo))
            } else {
                0.0
            }
        })
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with(
                "offset_density(du = 0, dv = 0.11271443311841459, r_min = 0.1, r_max = 12): you \
                 returned 0.0022"
            ),
            "{e}"
        );
        // No support: 1 / (2π r² ln(r_max / r_min)) everywhere
        let e = check_offset_density(|du, dv, lo, hi| {
            1.0 / (2.0 * PI * (du * du + dv * dv) * (hi / lo).ln())
        })
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with(
                "offset_density(du = 0, dv = -0, r_min = 0.1, r_max = 12) returned inf, \
                 expected 0"
            ),
            "{e}"
        );
        // Not symmetric: only offsets to the right
        let e = check_offset_density(|du, dv, lo, hi| {
            2.0 * solution::offset_density(du, dv, lo, hi) * f64::from(u8::from(du > 0.0))
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("d and -d are equally likely"), "{e}");
    }

    #[test]
    fn the_plane_integral_is_exact_for_the_density() {
        for (lo, hi) in DENSITY_RANGES {
            let i = plane_integral(solution::offset_density, lo, hi);
            assert!((i - 1.0).abs() < 1e-9, "{lo} {hi}: {i}");
        }
    }

    #[test]
    fn disc_acceptance_rejects_known_wrong_answers() {
        // Every proposal accepted, as if f were positive outside the disc
        let e = check_disc_acceptance(|_, _, _, _| 1.0)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with(
                "disc_acceptance(rho = 0, radius = 10, r_min = 0.1, r_max = 12) returned 1, too \
                 high: the library's exponential perturbation, run 100000 times from (rho, 0), \
                 accepts 0.96"
            ),
            "{e}"
        );
        // Lengths uniform in [r_min, r_max] instead of log-uniform
        let e = check_disc_acceptance(|rho, radius, lo, hi| {
            if lo == hi {
                return solution::circle_fraction(rho, radius, lo);
            }
            let n = 2000;
            (0..n)
                .map(|i| {
                    let r = lo + (hi - lo) * (i as f64 + 0.5) / n as f64;
                    solution::circle_fraction(rho, radius, r)
                })
                .sum::<f64>()
                / n as f64
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("too low"), "{e}");
        // Close, but not close enough: off by 2.5 · 10⁻³ (within the Monte Carlo bound)
        let e = check_disc_acceptance(|rho, radius, lo, hi| {
            solution::disc_acceptance(rho, radius, lo, hi) - 2.5e-3
        })
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with(
                "disc_acceptance(rho = 0, radius = 10, r_min = 0.1, r_max = 12): you returned 0.95"
            ) && e.contains("(to within 0.001)"),
            "{e}"
        );
        // Not a probability
        let e = check_disc_acceptance(|_, _, _, _| -0.5)
            .unwrap_err()
            .to_string();
        assert!(
            e.ends_with("returned -0.5, which is not a probability"),
            "{e}"
        );
    }

    /// A learner's midpoint rule with `n` cells in ln r.
    fn midpoint(rho: f64, radius: f64, lo: f64, hi: f64, n: usize) -> f64 {
        if lo == hi {
            return solution::circle_fraction(rho, radius, lo);
        }
        let ds = (hi / lo).ln() / n as f64;
        let total: f64 = (0..n)
            .map(|i| {
                let r = (lo.ln() + ds * (i as f64 + 0.5)).exp();
                solution::circle_fraction(rho, radius, r)
            })
            .sum();
        total / n as f64
    }

    #[test]
    fn disc_tolerance_needs_a_fine_enough_quadrature() {
        check_disc_acceptance(|rho, radius, lo, hi| midpoint(rho, radius, lo, hi, 1000)).unwrap();
        let e = check_disc_acceptance(|rho, radius, lo, hi| midpoint(rho, radius, lo, hi, 100))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("is your integral over the step length fine enough"),
            "{e}"
        );
    }

    #[test]
    fn disc_acceptance_exact_matches_the_mutation() {
        for (k, &(rho, radius, lo, hi)) in DISC_CASES.iter().enumerate() {
            let exact = disc_acceptance_exact(rho, radius, lo, hi);
            let (mc, se) = disc_acceptance_measured(k, rho, radius, lo, hi).unwrap();
            // The exact value and the library's mutation agree (5 standard errors: false
            // alarm 6e-7 per case), the reference's coarse quadrature is well within DISC_TOL
            assert!(
                (exact - mc).abs() < DISC_STD_ERRORS * se,
                "{k}: {exact} {mc} {se}"
            );
            let reference = solution::disc_acceptance(rho, radius, lo, hi);
            assert!(
                (reference - exact).abs() < 0.1 * DISC_TOL,
                "{k}: {reference} {exact}"
            );
            // and the answer "always accepted" is beyond the Monte Carlo bound in every case
            assert!(1.0 - mc > DISC_STD_ERRORS * se + DISC_TOL, "{k}: {mc}");
        }
        // From the centre the answer is P(r < R), known in closed form
        let centre = disc_acceptance_exact(0.0, 10.0, 0.1, 12.0);
        assert!(
            (centre - (100f64).ln() / (120f64).ln()).abs() < 1e-6,
            "{centre}"
        );
    }
}
