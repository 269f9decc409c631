//! Checkers for chapter 3's exercises (motion blur: Metropolis over x = (u, v, t)).
//!
//! The learner's stubs are in `chapters/exercises/ch03.rs`; [`EXERCISES`] lists them with
//! their checkers and hints. Points of Ω are passed as plain `[u, v, t]` arrays so that the
//! stubs need no library types.

use super::{CheckError, Exercise, Verdict, close, wrong};
use crate::film::{Rgb, luminance};
use crate::mcmc::recording::Recording;
use crate::motion_blur::image_chain::{
    self, Filter, ImageFunction, ImageSample, MetropolisConfig, UniformPerturbation,
};
use crate::motion_blur::scene::MotionScene;
use crate::rng;
use crate::stats::gof;

/// The learner's answers, one function per exercise.
pub struct MotionBlurAnswers {
    /// 3.1: the colour a sample adds to the film.
    pub sample_colour: fn(Rgb) -> Rgb,
    /// 3.2: b of the ramp in closed form.
    pub ramp_b: fn(usize, usize, f64) -> f64,
    /// 3.3: the perturbation.
    pub perturb: fn([f64; 3], f64, f64, [f64; 3]) -> [f64; 3],
    /// 3.4: its density T(x → y).
    pub perturbation_density: fn([f64; 3], [f64; 3], f64, f64) -> f64,
    /// 3.5: the acceptance rates of three perturbation sizes.
    pub acceptance_rates: fn() -> [f64; 3],
}

/// Chapter 3's exercises, in order.
pub const EXERCISES: &[Exercise<MotionBlurAnswers>] = &[
    Exercise {
        id: "3.1",
        function: "sample_colour",
        title: "the colour a sample adds",
        hint: "The chain samples in proportion to f = Y(L), not to L, and an estimator divides \
               what it records by the density it sampled from (b / N scales the whole image \
               later). What luminance should the returned colour have?",
        check: |a| check_sample_colour(a.sample_colour),
    },
    Exercise {
        id: "3.2",
        function: "ramp_b",
        title: "b of a ramp in closed form",
        hint: "Three integrals, one per coordinate of Ω: u over [0, w], v over [0, h], t over \
               [0, 1]. And the chain's target is the luminance Y(L), not L: take the luminance \
               of the colour [0.9, 0.6, 0.3] (metropolis::film::luminance).",
        check: |a| check_ramp_b(a.ramp_b),
    },
    Exercise {
        id: "3.3",
        function: "perturb",
        title: "implement the perturbation",
        hint: "Each coordinate gets its own uniform: x + d (2 xi - 1) is uniform on [x - d, \
               x + d]. y may leave Ω; leave it there (f(y) = 0 rejects it). What would clamping \
               it onto the border do to the proposal's density?",
        check: |a| check_perturb(a.perturb),
    },
    Exercise {
        id: "3.4",
        function: "perturbation_density",
        title: "the perturbation's density",
        hint: "The proposals are uniform on a box centred on x; what is its volume? T is the \
               density of the proposal itself, whatever Ω is, and the chain relies on \
               T(x -> y) = T(y -> x).",
        check: |a| check_perturbation_density(a.perturbation_density),
    },
    Exercise {
        id: "3.5",
        function: "acceptance_rates",
        title: "the acceptance rates of three perturbation sizes",
        hint: "Predict first: which proposals are rejected, and how often does a step land on \
               black sky, in a shadow or on a darker surface? Then measure with `cargo run \
               --release --bin ch03_motion_blur -- --spp 1 --reference-spp 16` and read \
               \"accept perturbation\" on the three study lines.",
        check: |a| check_acceptance_rates(a.acceptance_rates),
    },
];

/// The names of the three channels, for messages.
const CHANNELS: [&str; 3] = ["R", "G", "B"];

/// Exercise 3.1: the colour L / f a sample adds to the film (before the b / N scale).
pub fn check_sample_colour(answer: fn(Rgb) -> Rgb) -> Verdict {
    let cases: [Rgb; 5] = [
        [2.0, 2.0, 2.0],
        [0.8, 0.1, 0.08],
        [3e-9, 1e-9, 2e-9],
        [0.0, 1e-3, 0.0],
        [130.0, 124.0, 112.0],
    ];
    for l in cases {
        let got = answer(l);
        let want = l.map(|c| c / luminance(l));
        for c in 0..3 {
            close(
                &format!(
                    "{} of the colour added by a sample with L = {l:?}",
                    CHANNELS[c]
                ),
                got[c],
                want[c],
                1e-9,
            )?;
        }
    }
    Ok(())
}

/// The colour of exercise 3.2's image.
pub const RAMP_COLOUR: Rgb = [0.9, 0.6, 0.3];

/// Exercise 3.2's image: L(u, v, t) = c · (u / w) · t · [`RAMP_COLOUR`] on a w × h image,
/// a ramp that brightens to the right and during the shutter interval.
#[derive(Clone, Copy, Debug)]
pub struct Ramp {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// The brightness c.
    pub c: f64,
}

impl ImageFunction for Ramp {
    fn width(&self) -> usize {
        self.width
    }

    fn height(&self) -> usize {
        self.height
    }

    fn radiance(&self, u: f64, v: f64, t: f64) -> Rgb {
        let (w, h) = (self.width as f64, self.height as f64);
        if !((0.0..=w).contains(&u) && (0.0..=h).contains(&v) && (0.0..=1.0).contains(&t)) {
            return [0.0; 3];
        }
        let s = self.c * (u / w) * t;
        RAMP_COLOUR.map(|k| s * k)
    }
}

/// Standard errors the learner's b may differ from the Monte Carlo estimate in 3.2. The
/// estimate is deterministic (fixed seed); for a correct b a Gaussian error beyond 5
/// standard errors has probability 6 · 10⁻⁷, and Latin-hypercube errors are smaller still.
pub const B_STD_ERRORS: f64 = 5.0;

/// Exercise 3.2: b = ∫_Ω luminance(L) for the ramp, in closed form as a function of
/// (w, h, c).
pub fn check_ramp_b(answer: fn(usize, usize, f64) -> f64) -> Verdict {
    for (w, h, c) in [(320, 240, 1.0), (64, 48, 2.5), (7, 3, 0.1), (1, 1, 1.0)] {
        close(
            &format!("b of the ramp on a {w} x {h} image with c = {c}"),
            answer(w, h, c),
            ramp_b(w, h, c),
            1e-9,
        )?;
    }
    // The same b measured by standard Monte Carlo, as the chapter's bootstrap does
    let (w, h, c) = (40, 30, 3.0);
    let boot = image_chain::estimate_b(
        &Ramp {
            width: w,
            height: h,
            c,
        },
        20_000,
        7,
    )?;
    let got = answer(w, h, c);
    if got.is_nan() || (got - boot.b).abs() > B_STD_ERRORS * boot.std_error {
        return wrong(format!(
            "b of the ramp on a {w} x {h} image with c = {c}: you returned {got}, but \
             image_chain::estimate_b measures {:.5} ± {:.5} (more than {B_STD_ERRORS} standard \
             errors away)",
            boot.b, boot.std_error
        ));
    }
    Ok(())
}

/// The perturbation exercise 3.3 draws its proposals from: near the left border (u = 0.3)
/// and the start of the shutter (t = 0.004), so that a correct perturbation leaves Ω often.
const PERTURB_X: [f64; 3] = [0.3, 120.0, 0.004];
/// Its sizes (du, dt): the chapter's default.
const PERTURB_SIZE: (f64, f64) = (8.0, 0.01);
/// Proposals drawn in 3.3.
const PERTURB_N: usize = 100_000;
/// Bins per coordinate of the box in 3.3's chi-square test (6³ = 216 cells, about 460
/// proposals expected in each).
const PERTURB_BINS: usize = 6;
/// The false-alarm rate of 3.3's chi-square test.
pub const PERTURB_FALSE_ALARM: f64 = 1e-3;

/// Exercise 3.3: the perturbation y = perturb(x, du, dt, [ξ₁, ξ₂, ξ₃]).
///
/// Checks, on 100,000 proposals from x = (0.3, 120, 0.004) with du = 8, dt = 0.01 and
/// uniforms from a fixed seed: every y lies in the box |y − x| ≤ (du, du, dt); some y have
/// u < 0 and some t < 0 (nothing is clamped onto the border of Ω); and the proposals fill
/// the box uniformly and jointly (a chi-square test over 6 × 6 × 6 cells, false alarm 10⁻³).
pub fn check_perturb(answer: fn([f64; 3], f64, f64, [f64; 3]) -> [f64; 3]) -> Verdict {
    let x = PERTURB_X;
    let (du, dt) = PERTURB_SIZE;
    let d = [du, du, dt];
    let call = format!("perturb({x:?}, du = {du}, dt = {dt}, xi)");
    let mut r = rng::stream(3, 3);
    let mut counts = vec![0.0; PERTURB_BINS.pow(3)];
    let (mut below_u, mut below_t) = (0usize, 0usize);
    for _ in 0..PERTURB_N {
        let xi = [0, 1, 2].map(|_| rng::uniform(&mut r));
        let y = answer(x, du, dt, xi);
        if y.iter().any(|c| !c.is_finite()) {
            return wrong(format!("{call} returned {y:?} for xi = {xi:?}"));
        }
        // Inside the box ±du × ±du × ±dt
        let mut cell = 0;
        for k in 0..3 {
            let off = y[k] - x[k];
            if off.abs() > d[k] * (1.0 + 1e-12) {
                return wrong(format!(
                    "{call} returned y = {y:?} for xi = {xi:?}: y.{} − x.{} = {off} is outside \
                     ±{}",
                    ["u", "v", "t"][k],
                    ["u", "v", "t"][k],
                    d[k]
                ));
            }
            let s = ((off + d[k]) / (2.0 * d[k]) * PERTURB_BINS as f64) as usize;
            cell = cell * PERTURB_BINS + s.min(PERTURB_BINS - 1);
        }
        counts[cell] += 1.0;
        below_u += usize::from(y[0] < 0.0);
        below_t += usize::from(y[2] < 0.0);
    }
    // Proposals that leave Ω must stay where they are (and be rejected), not be clamped
    for (n, what, expected) in [(below_u, "u", 0.48), (below_t, "t", 0.3)] {
        if n == 0 {
            return wrong(format!(
                "none of {PERTURB_N} proposals of {call} has y.{what} < 0 (about {:.0}% should): \
                 proposals outside Ω must be kept, they have f = 0 and are rejected; clamping \
                 them piles density on the border and breaks the symmetry",
                100.0 * expected
            ));
        }
    }
    let probs = vec![1.0 / counts.len() as f64; counts.len()];
    let chi = gof::chi_square(&counts, &probs, PERTURB_N as f64)?;
    if chi.p_value < PERTURB_FALSE_ALARM {
        return wrong(format!(
            "the proposals of {call} do not fill the box ±{du} × ±{du} × ±{dt} uniformly: \
             chi-square {:.1} with {} degrees of freedom over {} cells, p = {:.2e} (false alarm \
             {PERTURB_FALSE_ALARM:e}); each of u, v and t needs its own uniform, spread over \
             the whole width ±du (or ±dt)",
            chi.statistic,
            chi.dof,
            counts.len(),
            chi.p_value
        ));
    }
    Ok(())
}

/// Exercise 3.4: the perturbation's density T(x → y).
///
/// Checks T(x → y) = T(y → x) and T against the library's
/// [`image_chain::UniformPerturbation::density`] on a few fixed pairs, then on 300 random pairs
/// (fixed seed) of three sizes, with points on both sides of Ω's borders and about a third
/// of the pairs inside the box.
pub fn check_perturbation_density(answer: fn([f64; 3], [f64; 3], f64, f64) -> f64) -> Verdict {
    let mut pairs = vec![
        ([10.0, 10.0, 0.5], [17.9, 2.1, 0.509], 8.0, 0.01),
        ([10.0, 10.0, 0.5], [18.1, 10.0, 0.5], 8.0, 0.01),
        ([10.0, 10.0, 0.5], [10.0, 10.0, 0.489], 8.0, 0.01),
        ([0.2, 5.0, 0.0005], [-0.2, 5.3, -0.0003], 0.5, 0.001),
        ([3.0, 200.0, 0.7], [-60.0, 150.0, 1.1], 80.0, 0.5),
    ];
    let mut r = rng::stream(3, 4);
    for k in 0..300 {
        let (du, dt) = [(8.0, 0.01), (0.5, 0.001), (80.0, 0.5)][k % 3];
        let d = [du, du, dt];
        // x near the corner u = v = t = 0 of Ω, y within ±1.5 box half-widths of it
        let x = [0, 1, 2].map(|i| d[i] * (3.0 * rng::uniform(&mut r) - 1.0));
        let y = [0, 1, 2].map(|i| x[i] + d[i] * (3.0 * rng::uniform(&mut r) - 1.5));
        pairs.push((x, y, du, dt));
    }
    for (x, y, du, dt) in pairs {
        let (forward, reverse) = (answer(x, y, du, dt), answer(y, x, du, dt));
        if forward.is_nan()
            || reverse.is_nan()
            || (forward - reverse).abs() > 1e-9 * forward.abs().max(reverse.abs()).max(1.0)
        {
            return wrong(format!(
                "T(x -> y) = {forward} but T(y -> x) = {reverse} for x = {x:?}, y = {y:?}, \
                 du = {du}, dt = {dt}: the perturbation is symmetric (its density depends on \
                 y − x alone, whatever Ω is)"
            ));
        }
        let want = UniformPerturbation::new(du, dt)?.density(&sample(x), &sample(y));
        close(
            &format!("T(x -> y) for x = {x:?}, y = {y:?}, du = {du}, dt = {dt}"),
            forward,
            want,
            1e-9,
        )?;
    }
    Ok(())
}

/// An [`ImageSample`] at `[u, v, t]`.
fn sample(x: [f64; 3]) -> ImageSample {
    ImageSample {
        u: x[0],
        v: x[1],
        t: x[2],
        ..Default::default()
    }
}

/// The perturbation sizes (du, dt) of exercise 3.5: the deck's too large, the chapter's
/// default and the deck's too small.
pub const STUDY_SIZES: [(f64, f64); 3] = [(80.0, 0.5), (8.0, 0.01), (0.5, 0.001)];

/// The largest difference allowed in 3.5 between a predicted and a measured acceptance
/// rate: several times the seed-to-seed spread of the checker's own measurement (16 chains ×
/// 10,000 mutations per size) and of the chapter's study, yet far below the gaps between the
/// three rates.
pub const RATE_TOL: f64 = 0.02;

/// In 3.5 the predicted rejection rate 1 − a must also be within this fraction of the
/// measured one. For the smallest perturbation this bound is tighter than [`RATE_TOL`], so
/// that the naive guess "small steps are always accepted" (a = 1) fails; it is still several
/// times the checker's seed-to-seed spread there.
pub const REJECTION_TOL: f64 = 0.25;

/// The tolerance of 3.5 for a measured rate `m`: min([`RATE_TOL`], [`REJECTION_TOL`] (1 − m)).
pub fn rate_tolerance(m: f64) -> f64 {
    RATE_TOL.min(REJECTION_TOL * (1.0 - m))
}

/// Measures the acceptance rate of the perturbation for each of [`STUDY_SIZES`] on the
/// chapter's default scene at 320 × 240, with P(new sample) = 0.1 as in the chapter: 16
/// chains of 10,000 mutations per size, started in proportion to f (so in the stationary
/// regime from the first step).
fn measured_acceptance_rates(seed: u64) -> Result<[f64; 3], CheckError> {
    let scene = MotionScene::default_scene(320, 240)?;
    let mut rates = [0.0; 3];
    for (rate, &(du, dt)) in rates.iter_mut().zip(&STUDY_SIZES) {
        let cfg = MetropolisConfig {
            bootstrap: 4096,
            chains: 16,
            mutations: 10_000,
            p_new: 0.1,
            perturbation: UniformPerturbation::new(du, dt)?,
            recording: Recording::ExpectedValues,
            filter: Filter::Box,
            seed,
        };
        let m = image_chain::render_metropolis(&scene, &cfg, &|_| {})?;
        *rate = m
            .stats
            .iter()
            .find(|s| s.name == "perturbation")
            .ok_or(CheckError::NoMutationStatistics("perturbation"))?
            .acceptance_rate();
    }
    Ok(rates)
}

/// The seed of 3.5's measurement.
const RATE_SEED: u64 = 36;

/// Exercise 3.5: predict (or measure) the perturbation's acceptance rate on the default
/// scene for the three sizes of [`STUDY_SIZES`], in that order. Each must be within
/// [`rate_tolerance`] of the checker's measurement; the measured values are not revealed.
pub fn check_acceptance_rates(answer: fn() -> [f64; 3]) -> Verdict {
    let got = answer();
    if let Some(a) = got.iter().find(|a| !(0.0..=1.0).contains(*a)) {
        return wrong(format!(
            "you returned the rates {got:?}: {a} is not a probability in [0, 1]"
        ));
    }
    let measured = measured_acceptance_rates(RATE_SEED)?;
    for ((&a, &m), &(du, dt)) in got.iter().zip(&measured).zip(&STUDY_SIZES) {
        let tol = rate_tolerance(m);
        if (a - m).abs() > tol {
            let side = if a > m { "too high" } else { "too low" };
            return wrong(format!(
                "the acceptance rate you gave for the ±{du} pixel, ±{dt} perturbation, {a}, is \
                 {side} (allowed: ±{tol:.4} of the measured rate); which proposals are rejected \
                 at this size?"
            ));
        }
    }
    Ok(())
}

/// ∫₀^w ∫₀^h ∫₀¹ c (u / w) t Y dt dv du = c w h Y / 4, with Y the luminance of
/// [`RAMP_COLOUR`].
fn ramp_b(w: usize, h: usize, c: f64) -> f64 {
    c * (w * h) as f64 * luminance(RAMP_COLOUR) / 4.0
}

#[cfg(test)]
#[path = "../../tests/exercise_solutions/ch03.rs"]
mod solution;

#[cfg(test)]
mod tests {
    use super::*;

    /// The luminance of the ramp's colour (for the wrong answers).
    fn ramp_luminance() -> f64 {
        luminance(RAMP_COLOUR)
    }

    fn solutions() -> MotionBlurAnswers {
        MotionBlurAnswers {
            sample_colour: solution::sample_colour,
            ramp_b: solution::ramp_b,
            perturb: solution::perturb,
            perturbation_density: solution::perturbation_density,
            acceptance_rates: solution::acceptance_rates,
        }
    }

    #[test]
    fn every_exercise_passes_the_reference_solution() {
        super::super::assert_every_exercise_passes(EXERCISES, &solutions());
    }

    #[test]
    fn sample_colour_rejects_known_wrong_answers() {
        // L itself
        let e = check_sample_colour(|l| l).unwrap_err().to_string();
        assert!(
            e.contains("R of the colour added by a sample with L = [2.0, 2.0, 2.0]: you returned 2, expected 1"),
            "{e}"
        );
        // L over its largest channel: right for grey, wrong for a colour
        let e = check_sample_colour(|l| {
            let m = l[0].max(l[1]).max(l[2]);
            l.map(|c| c / m)
        })
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with("R of the colour added by a sample with L = [0.8, 0.1, 0.08]: you returned 1, expected 3.23"),
            "{e}"
        );
    }

    #[test]
    fn ramp_b_rejects_known_wrong_answers() {
        // Forgetting the t integral (a factor 1/2)
        let e = check_ramp_b(|w, h, c| c * (w * h) as f64 * ramp_luminance() / 2.0)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("b of the ramp on a 320 x 240 image with c = 1: you returned 24657.408, expected 12328.704"),
            "{e}"
        );
        // Forgetting the pixel area w h
        let e = check_ramp_b(|_, _, c| c * ramp_luminance() / 4.0)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("b of the ramp on a 320 x 240 image with c = 1: you returned 0.16"),
            "{e}"
        );
        // Integrating L's red channel instead of its luminance
        let e = check_ramp_b(|w, h, c| c * (w * h) as f64 * RAMP_COLOUR[0] / 4.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("you returned 17280, expected 12328.7"), "{e}");
    }

    #[test]
    fn ramp_b_agrees_with_monte_carlo() {
        // The closed form and the bootstrap estimator measure the same b
        let boot = image_chain::estimate_b(
            &Ramp {
                width: 40,
                height: 30,
                c: 3.0,
            },
            20_000,
            7,
        )
        .unwrap();
        let want = solution::ramp_b(40, 30, 3.0);
        assert!(
            (boot.b - want).abs() < B_STD_ERRORS * boot.std_error,
            "{}",
            boot.b
        );
        // and the Monte Carlo comparison alone would catch a forgotten factor 1/2
        assert!(2.0 * want - boot.b > B_STD_ERRORS * boot.std_error);
    }

    #[test]
    fn perturb_rejects_known_wrong_answers() {
        // Clamping onto the borders of Ω (u and v ≥ 0, t in [0, 1])
        let e = check_perturb(|x, du, dt, xi| {
            let y = solution::perturb(x, du, dt, xi);
            [y[0].max(0.0), y[1].max(0.0), y[2].clamp(0.0, 1.0)]
        })
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with(
                "none of 100000 proposals of perturb([0.3, 120.0, 0.004], du = 8, dt = 0.01, xi) \
                 has y.u < 0 (about 48% should)"
            ),
            "{e}"
        );
        // A box of ±du/2: inside the box, but not filling it
        let e = check_perturb(|x, du, dt, xi| {
            let d = [du, du, dt];
            [0, 1, 2].map(|k| x[k] + 0.5 * d[k] * (2.0 * xi[k] - 1.0))
        })
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with("the proposals of perturb([0.3, 120.0, 0.004], du = 8, dt = 0.01, xi) do not fill the box ±8 × ±8 × ±0.01 uniformly"),
            "{e}"
        );
        // A box of ±2du: leaves the box
        let e = check_perturb(|x, du, dt, xi| {
            let d = [du, du, dt];
            [0, 1, 2].map(|k| x[k] + 2.0 * d[k] * (2.0 * xi[k] - 1.0))
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("y.u − x.u = "), "{e}");
        assert!(e.contains("is outside ±8"), "{e}");
        // One uniform for all three coordinates: uniform marginals, wrong joint
        let e = check_perturb(|x, du, dt, xi| {
            let d = [du, du, dt];
            [0, 1, 2].map(|k| x[k] + d[k] * (2.0 * xi[0] - 1.0))
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("do not fill the box"), "{e}");
    }

    #[test]
    fn perturbation_density_rejects_known_wrong_answers() {
        // Zero when y leaves Ω: T(x -> y) = 0 but T(y -> x) > 0
        let e = check_perturbation_density(|x, y, du, dt| {
            if y[0] < 0.0 || y[1] < 0.0 || !(0.0..=1.0).contains(&y[2]) {
                0.0
            } else {
                solution::perturbation_density(x, y, du, dt)
            }
        })
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with(
                "T(x -> y) = 0 but T(y -> x) = 500 for x = [0.2, 5.0, 0.0005], \
                 y = [-0.2, 5.3, -0.0003], du = 0.5, dt = 0.001"
            ),
            "{e}"
        );
        // Forgetting the normalisation
        let e = check_perturbation_density(|x, y, du, dt| {
            (solution::perturbation_density(x, y, du, dt) > 0.0) as u8 as f64
        })
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with(
                "T(x -> y) for x = [10.0, 10.0, 0.5], y = [17.9, 2.1, 0.509], du = 8, dt = 0.01: \
                 you returned 1, expected 0.1953125"
            ),
            "{e}"
        );
        // The density of a box of ±du/2
        let e = check_perturbation_density(|x, y, du, dt| {
            solution::perturbation_density(x, y, du / 2.0, dt / 2.0)
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("you returned 0, expected 0.1953125"), "{e}");
    }

    #[test]
    fn acceptance_rates_rejects_known_wrong_answers() {
        // "Small steps are always accepted"
        let e = check_acceptance_rates(|| [0.28, 0.80, 1.0])
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with(
                "the acceptance rate you gave for the ±0.5 pixel, ±0.001 perturbation, 1, is too \
                 high"
            ),
            "{e}"
        );
        // The trend the wrong way round
        let e = check_acceptance_rates(|| [0.983, 0.80, 0.28])
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("the acceptance rate you gave for the ±80 pixel, ±0.5 perturbation, 0.983, is too high"),
            "{e}"
        );
        // Not a probability
        let e = check_acceptance_rates(|| [28.0, 80.0, 98.3])
            .unwrap_err()
            .to_string();
        assert!(e.contains("28 is not a probability"), "{e}");
    }

    #[test]
    fn acceptance_tolerance_is_tight_enough() {
        // Another seed measures the same rates to well within the tolerance, so a correct
        // measurement passes, and the tolerance still separates the naive guesses. (Half the
        // tolerance is about 2 standard deviations of the difference for the smallest
        // perturbation, whose rate varies by about 0.0008 between seeds: a false alarm rate
        // of about 5% for a pair of seeds.)
        let (a, b) = (
            measured_acceptance_rates(RATE_SEED).unwrap(),
            measured_acceptance_rates(RATE_SEED + 1).unwrap(),
        );
        for k in 0..3 {
            let tol = rate_tolerance(a[k]);
            assert!((a[k] - b[k]).abs() < 0.5 * tol, "{a:?} {b:?}");
            assert!(
                (solution::acceptance_rates()[k] - a[k]).abs() < 0.5 * tol,
                "{a:?}"
            );
        }
        assert!(a[0] < a[1] && a[1] < a[2], "{a:?}");
        assert!(1.0 - a[2] > 2.0 * rate_tolerance(a[2]), "{a:?}");
    }
}
