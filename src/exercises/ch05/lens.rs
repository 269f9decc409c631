//! Exercises 5.6 and 5.7: the lens perturbation's image-plane offset and its density, with
//! their checkers (see the parent module).

use std::f64::consts::PI;

use super::{Verdict, near};
use crate::exercises::wrong;
use crate::exponential::ExponentialPerturbation;
use crate::rng::{self, uniform};
use crate::stats::gof;
use crate::stats::sum::CompensatedSum;

/// The radius ranges (r1, r2) of 5.6 and 5.7, in pixels: Veach's r1 = 0.1 pixel with r2 a
/// tenth of a 128-pixel image, a wide range and a narrow one.
pub const LENS_RANGES: [(f64, f64); 3] = [(0.1, 12.8), (0.1, 100.0), (1.0, 1.5)];

/// The uniforms ξ0 at which 5.6 compares |d| with r2 (r1 / r2)^ξ0.
const LENS_XI: [f64; 7] = [0.0, 0.1, 0.25, 0.5, 0.75, 0.9, 1.0 - f64::EPSILON / 2.0];

/// Offsets per range in 5.6's tests.
pub const LENS_N: usize = 20_000;

/// The overall false-alarm rate of 5.6's three statistical tests (the radius and the angle
/// by Kolmogorov–Smirnov, their independence by chi-square) over the three ranges: each of
/// the nine tests runs at a ninth of it (Bonferroni), so a correct sampler fails with
/// probability at most 10⁻³ for a random seed (and never for the fixed one).
pub const LENS_FALSE_ALARM: f64 = 1e-3;

/// How close (relative) |d| must be to r2 (r1 / r2)^ξ0 in 5.6.
pub const LENS_TOL: f64 = 1e-9;

/// Exercise 5.6: the lens perturbation's image-plane offset d = lens_offset(r1, r2, ξ) from
/// two uniforms: length r = r2 (r1 / r2)^ξ0 (log-uniform on [r1, r2]) and a uniform
/// direction drawn from ξ1.
///
/// Checks, for each of [`LENS_RANGES`], on [`LENS_N`] uniform pairs (fixed seed): every
/// offset finite with |d| in [r1, r2]; the lengths follow the CDF ln(r / r1) / ln(r2 / r1)
/// and the angles are uniform (KS tests); the length and the direction are independent
/// (a chi-square test on 4 × 4 cells of length quartile and quadrant); and |d| equals
/// r2 (r1 / r2)^ξ0 on a grid of ξ0 to a relative [`LENS_TOL`] (the inversion the mutation
/// uses, so that nearby ξ give nearby offsets). See [`LENS_FALSE_ALARM`].
pub fn check_lens_offset(answer: fn(f64, f64, [f64; 2]) -> [f64; 2]) -> Verdict {
    let alarm = LENS_FALSE_ALARM / (3 * LENS_RANGES.len()) as f64;
    for (k, &(r1, r2)) in LENS_RANGES.iter().enumerate() {
        let call = |xi: [f64; 2]| format!("lens_offset(r1 = {r1}, r2 = {r2}, xi = {xi:?})");
        let exact = ExponentialPerturbation::new(r1, r2, 1.0, 1.0)?;
        // 1. Finite offsets of length in [r1, r2]
        let mut r = rng::stream(5, 20 + k as u64);
        let (mut lengths, mut angles) = (Vec::with_capacity(LENS_N), Vec::with_capacity(LENS_N));
        let mut cells = [0.0; 16];
        for _ in 0..LENS_N {
            let xi = [uniform(&mut r), uniform(&mut r)];
            let d = answer(r1, r2, xi);
            let len = d[0].hypot(d[1]);
            if !(d[0].is_finite() && d[1].is_finite())
                || len < r1 * (1.0 - 1e-12)
                || len > r2 * (1.0 + 1e-12)
            {
                return wrong(format!(
                    "{} returned {d:?} of length {len}, which is not in [r1, r2] = [{r1}, {r2}]",
                    call(xi)
                ));
            }
            let angle = (d[1].atan2(d[0]) + PI) / (2.0 * PI);
            let quartile = ((exact.radius_cdf(len) * 4.0) as usize).min(3);
            let quadrant = ((angle * 4.0) as usize).min(3);
            cells[4 * quartile + quadrant] += 1.0;
            lengths.push(len);
            angles.push(angle);
        }
        // 2. Log-uniform lengths, uniform directions, independent of each other
        let ks = gof::ks(&lengths, |s| exact.radius_cdf(s))?;
        if ks.p_value < alarm {
            return wrong(format!(
                "the lengths |d| of lens_offset(r1 = {r1}, r2 = {r2}, xi) are not log-uniform: \
                 over {LENS_N} uniform pairs their largest gap from the CDF ln(r / r1) / \
                 ln(r2 / r1) is {:.4}, p = {:.2e} (a KS test, false alarm {alarm:.1e}); ln |d| \
                 must be uniform between ln r1 and ln r2",
                ks.statistic, ks.p_value
            ));
        }
        let ks = gof::ks(&angles, |a| a.clamp(0.0, 1.0))?;
        if ks.p_value < alarm {
            return wrong(format!(
                "the directions of lens_offset(r1 = {r1}, r2 = {r2}, xi) are not uniform: over \
                 {LENS_N} uniform pairs the largest gap of their angle's CDF from θ / 2π is \
                 {:.4}, p = {:.2e} (a KS test, false alarm {alarm:.1e}); the angle must be \
                 2π times a uniform number",
                ks.statistic, ks.p_value
            ));
        }
        let chi = gof::chi_square(&cells, &[1.0 / 16.0; 16], LENS_N as f64)?;
        if chi.p_value < alarm {
            return wrong(format!(
                "the length and the direction of lens_offset(r1 = {r1}, r2 = {r2}, xi) are not \
                 independent: counted in 4 × 4 cells (length quartile × quadrant), \
                 chi-square = {:.1} with {} degrees of freedom, p = {:.2e} (false alarm \
                 {alarm:.1e}); draw the length from xi[0] and the angle from xi[1]",
                chi.statistic, chi.dof, chi.p_value
            ));
        }
        // 3. The length by the inversion r2 (r1 / r2)^ξ0
        for (i, &xi0) in LENS_XI.iter().enumerate() {
            let xi = [xi0, (i as f64 + 0.5) / LENS_XI.len() as f64];
            let d = answer(r1, r2, xi);
            let (got, want) = (d[0].hypot(d[1]), r2 * (r1 / r2).powf(xi0));
            if !near(got, want, LENS_TOL) {
                return wrong(format!(
                    "{} returned {d:?} of length {got}, but r2 (r1 / r2)^xi[0] = {want}: your \
                     lengths look log-uniform, but the length must be this function of xi[0] \
                     (the mutation's inversion, long steps at xi[0] = 0)",
                    call(xi)
                ));
            }
        }
    }
    Ok(())
}

/// The integral of `answer` over the ring a ≤ |d| ≤ b in polar coordinates with s = ln r
/// (area r dr dθ = r² ds dθ): `n` midpoint cells in s, 16 directions off the axes. For the
/// correct density r² T is constant in s, so the rule is exact up to rounding.
pub(super) fn ring_integral(
    answer: fn([f64; 2], f64, f64) -> f64,
    r1: f64,
    r2: f64,
    a: f64,
    b: f64,
    n: usize,
) -> f64 {
    let (lo, hi) = (a.ln(), b.ln());
    let ds = (hi - lo) / n as f64;
    let n_theta = 16;
    let mut total = CompensatedSum::ZERO;
    for i in 0..n {
        let r = (lo + ds * (i as f64 + 0.5)).exp();
        for j in 0..n_theta {
            let theta = 2.0 * PI * (j as f64 + 0.3) / n_theta as f64;
            let t = answer([r * theta.cos(), r * theta.sin()], r1, r2);
            total.add(t * r * r * ds * 2.0 * PI / n_theta as f64);
        }
    }
    total.value()
}

/// The rings of 5.7: `LENS_RINGS` rings of equal width in r between r1 and r2 (so unequal
/// probabilities: most offsets are short).
pub const LENS_RINGS: usize = 10;

/// Offsets drawn per range for 5.7's ring frequencies.
pub const RING_N: usize = 100_000;

/// The false-alarm rate of 5.7's chi-square test of the ring frequencies, per range (a
/// correct density fails with probability at most 3 · 10⁻⁴ in all for a random seed).
pub const RING_FALSE_ALARM: f64 = 1e-4;

/// How far ∫ T over the annulus, and each ring's probability, may be from exact in 5.7.
pub const RING_TOL: f64 = 1e-6;

/// Exercise 5.7: the density lens_offset_density(d, r1, r2) of the lens perturbation's
/// offset d over area in the image plane: p(|d|) / (2π |d|) on the annulus r1 ≤ |d| ≤ r2,
/// p(r) = 1 / (r ln(r2 / r1)), and 0 elsewhere.
///
/// Checks, for each of [`LENS_RANGES`]: T = 0 at d = 0, just inside r1, just outside r2
/// and far away; T finite, ≥ 0 and unchanged by rotating d, at 200 random points (fixed
/// seed); ∫ T over the annulus = 1 ([`RING_TOL`]); the probabilities T gives the
/// [`LENS_RINGS`] rings match how often [`RING_N`] offsets of the library's perturbation
/// land in them (chi-square, [`RING_FALSE_ALARM`]) and their exact values
/// ln(b / a) / ln(r2 / r1) ([`RING_TOL`]); and T equals p(|d|) / (2π |d|) (with the library's
/// [`ExponentialPerturbation::radius_pdf`]) at 20 points across the annulus, to 10⁻⁹.
pub fn check_lens_offset_density(answer: fn([f64; 2], f64, f64) -> f64) -> Verdict {
    for (k, &(r1, r2)) in LENS_RANGES.iter().enumerate() {
        let call = |d: [f64; 2]| format!("lens_offset_density(d = {d:?}, r1 = {r1}, r2 = {r2})");
        let exact = ExponentialPerturbation::new(r1, r2, 1.0, 1.0)?;
        // 1. Zero where no offset is proposed
        for len in [0.0, r1 * (1.0 - 1e-6), r2 * (1.0 + 1e-6), 10.0 * r2] {
            let d = [0.8 * len, -0.6 * len];
            let t = answer(d, r1, r2);
            if t != 0.0 {
                return wrong(format!(
                    "{} returned {t}, expected 0: the length |d| = {len} is outside [r1, r2], \
                     so the perturbation never proposes it",
                    call(d)
                ));
            }
        }
        // 2. Finite, non-negative and the same in every direction
        let mut g = rng::stream(5, 30 + k as u64);
        let (lo, hi) = ((r1 / 2.0).ln(), (2.0 * r2).ln());
        for _ in 0..200 {
            let len = (lo + (hi - lo) * uniform(&mut g)).exp();
            let (a, b) = (2.0 * PI * uniform(&mut g), 2.0 * PI * uniform(&mut g));
            let (d, e) = (
                [len * a.cos(), len * a.sin()],
                [len * b.cos(), len * b.sin()],
            );
            let (t, u) = (answer(d, r1, r2), answer(e, r1, r2));
            if !(t.is_finite() && t >= 0.0) {
                return wrong(format!(
                    "{} returned {t}: a density is a finite number ≥ 0",
                    call(d)
                ));
            }
            if (t - u).abs() > 1e-9 * t.max(u) {
                return wrong(format!(
                    "{} = {t} but {} = {u}: the direction is uniform, so the density depends \
                     on |d| alone",
                    call(d),
                    call(e)
                ));
            }
        }
        // 3. One over the annulus
        let total = ring_integral(answer, r1, r2, r1, r2, 4000);
        if total.is_nan() || (total - 1.0).abs() > RING_TOL {
            return wrong(format!(
                "lens_offset_density(d, r1 = {r1}, r2 = {r2}) integrates to {total} over the \
                 annulus r1 ≤ |d| ≤ r2, not 1: it must be a density over area in the image \
                 plane, the length's density p(r) = 1 / (r ln(r2 / r1)) spread over the circle \
                 of circumference 2π r"
            ));
        }
        // 4. The rings: the density's probabilities against the perturbation's frequencies
        let edges: Vec<f64> = (0..=LENS_RINGS)
            .map(|i| r1 + (r2 - r1) * i as f64 / LENS_RINGS as f64)
            .collect();
        let probs: Vec<f64> = edges
            .windows(2)
            .map(|e| ring_integral(answer, r1, r2, e[0], e[1], 400) / total)
            .collect();
        let mut counts = vec![0.0; LENS_RINGS];
        let mut r = rng::stream(5, 40 + k as u64);
        for _ in 0..RING_N {
            let (du, dv, _) = exact.sample_offset(&mut r);
            let len = du.hypot(dv);
            let ring = edges[1..].partition_point(|&e| e < len).min(LENS_RINGS - 1);
            counts[ring] += 1.0;
        }
        let chi = gof::chi_square(&counts, &probs, RING_N as f64)?;
        if chi.p_value < RING_FALSE_ALARM {
            let worst = (0..LENS_RINGS)
                .max_by(|&a, &b| {
                    let z = |i: usize| (counts[i] / RING_N as f64 - probs[i]).abs();
                    z(a).total_cmp(&z(b))
                })
                .unwrap_or(0);
            return wrong(format!(
                "lens_offset_density(d, r1 = {r1}, r2 = {r2}) integrates to one, but not in the \
                 right places: it gives the ring {:.3} ≤ |d| < {:.3} the probability {:.4}, and \
                 the perturbation lands there {:.4} of the time ({RING_N} offsets; chi-square \
                 over {LENS_RINGS} rings p = {:.2e}, false alarm {RING_FALSE_ALARM:.0e}). Short \
                 offsets are far more likely than long ones",
                edges[worst],
                edges[worst + 1],
                probs[worst],
                counts[worst] / RING_N as f64,
                chi.p_value
            ));
        }
        let log_ratio = (r2 / r1).ln();
        for (i, e) in edges.windows(2).enumerate() {
            let want = (e[1] / e[0]).ln() / log_ratio;
            if (probs[i] - want).abs() > RING_TOL {
                return wrong(format!(
                    "lens_offset_density(d, r1 = {r1}, r2 = {r2}) gives the ring {} ≤ |d| < {} \
                     the probability {}, expected ln(b / a) / ln(r2 / r1) = {want}",
                    e[0], e[1], probs[i]
                ));
            }
        }
        // 5. The closed form, point by point
        for i in 0..20 {
            let len = r1 * (r2 / r1).powf((i as f64 + 0.5) / 20.0);
            let a = 0.7 + i as f64;
            let d = [len * a.cos(), len * a.sin()];
            let want = exact.radius_pdf(len) / (2.0 * PI * len);
            let got = answer(d, r1, r2);
            if !near(got, want, 1e-9) {
                return wrong(format!(
                    "{}: you returned {got}, expected p(|d|) / (2π |d|) = {want}",
                    call(d)
                ));
            }
        }
    }
    Ok(())
}
