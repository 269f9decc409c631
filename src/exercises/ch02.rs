//! Checkers for chapter 2's exercises (f(x) = (x − 0.5)² on [0, 1]).
//!
//! The learner's stubs are in `chapters/exercises/ch02.rs`; [`EXERCISES`] lists them with
//! their checkers and hints.

use super::{CheckError, Exercise, Verdict, close, wrong};
use crate::mcmc::chain::{self, Transition};
use crate::mcmc::recording::Recording;
use crate::one_dim::{self, Perturbation1D, Strategy};
use crate::rng;
use crate::stats::gof;
use crate::stats::histogram::Histogram;

/// The learner's answers, one function per exercise.
pub struct OneDimAnswers {
    /// 2.1: T₂(x → y) of mutate₂ with step width `width`.
    pub mutate2_density: fn(f64, f64, f64) -> f64,
    /// 2.2: a(x → y) in the mix of mutate₁ and mutate₂.
    pub mix_acceptance: fn(f64, f64) -> f64,
    /// 2.3: expected-values recording of one step.
    pub record_expected: RecordExpected,
    /// 2.4: exact samples by inverting the CDF.
    pub inverse_cdf: fn(f64) -> f64,
    /// 2.5: the density the mutate₂-only histogram shows.
    pub predicted_density: fn(f64) -> f64,
}

/// Chapter 2's exercises, in order.
pub const EXERCISES: &[Exercise<OneDimAnswers>] = &[
    Exercise {
        id: "2.1",
        function: "mutate2_density",
        title: "the transition density of mutate2",
        hint: "y is uniform on an interval of length `width` centred on x. A density is \
               constant on that interval, zero outside it, and integrates to 1.",
        check: |a| check_mutate2_density(a.mutate2_density),
    },
    Exercise {
        id: "2.2",
        function: "mix_acceptance",
        title: "the acceptance probability in the mix",
        hint: "Are the two mutations symmetric, so that the T ratio is 1? What is f outside \
               [0, 1]? What should a chain do at x = 0.5, where f(x) = 0?",
        check: |a| check_mix_acceptance(a.mix_acceptance),
    },
    Exercise {
        id: "2.3",
        function: "record_expected",
        title: "implement expected-values recording",
        hint: "The deck's section 2: instead of recording only the state the chain moves to, \
               record both x and y, each weighted by the probability that the chain is there \
               after the step. The two weights add up to w.",
        check: |a| check_record_expected(a.record_expected),
    },
    Exercise {
        id: "2.4",
        function: "inverse_cdf",
        title: "exact samples by inverting the CDF",
        hint: "Integrate the pdf from 0 to x: F(x) = 4 (x - 0.5)^3 + 1/2. Solve F(x) = u for x; \
               f64::cbrt keeps the sign of a negative number, where powf(1.0 / 3.0) gives NaN.",
        check: |a| check_inverse_cdf(a.inverse_cdf),
    },
    Exercise {
        id: "2.5",
        function: "predicted_density",
        title: "predict the mutate2-only histogram",
        hint: "Can a step of at most 0.05 cross the zero of f at x = 0.5, where every proposal \
               is rejected? Run `cargo run --release --bin ch02_one_dimension` and look at the \
               mutate2-only figure if unsure.",
        check: |a| check_predicted_density(a.predicted_density),
    },
];

/// Exercise 2.1: the transition density T₂(x → y) of mutate₂ with step width `width`.
pub fn check_mutate2_density(answer: fn(f64, f64, f64) -> f64) -> Verdict {
    let cases = [
        (0.3, 0.32, 0.1),
        (0.3, 0.26, 0.1),
        (0.3, 0.36, 0.1),
        (0.3, 0.2, 0.1),
        (0.5, 0.7, 0.5),
        (0.5, 0.76, 0.5),
        (0.98, 1.02, 0.1),
    ];
    for (x, y, w) in cases {
        let want = Perturbation1D::new(w).unwrap().density(x, y);
        close(
            &format!("T2({x} -> {y}) with width {w}"),
            answer(x, y, w),
            want,
            1e-9,
        )?;
    }
    Ok(())
}

/// Exercise 2.2: the acceptance probability of a proposal x → y in the mix of mutate₁ and
/// mutate₂ (both symmetric).
pub fn check_mix_acceptance(answer: fn(f64, f64) -> f64) -> Verdict {
    let cases = [
        (0.2, 0.9),
        (0.9, 0.45),
        (0.1, 0.3),
        (0.7, 1.03),
        (0.02, -0.01),
        (0.5, 0.52),
        (0.5, 0.5),
    ];
    for (x, y) in cases {
        let want = chain::acceptance(one_dim::f(&x), one_dim::f(&y), Transition::Symmetric)
            .or_else(|e| wrong(format!("a({x} -> {y}): {e:?}")))?;
        let hint = if !(0.0..=1.0).contains(&y) {
            " (y is outside the domain)"
        } else if x == 0.5 {
            " (f(x) = 0: the chain must leave)"
        } else {
            ""
        };
        close(&format!("a({x} -> {y}){hint}"), answer(x, y), want, 1e-9)?;
    }
    Ok(())
}

/// The signature of exercise 2.3: (x, y, a, w, record).
pub type RecordExpected = fn(f64, f64, f64, f64, &mut dyn FnMut(f64, f64));

/// Exercise 2.3: expected-values recording of one step.
pub fn check_record_expected(answer: RecordExpected) -> Verdict {
    for (x, y, a, w) in [
        (0.2, 0.8, 0.3, 1.0),
        (0.1, 0.15, 1.0, 2.5),
        (0.9, 0.4, 0.0, 0.5),
    ] {
        let mut got: Vec<(f64, f64)> = Vec::new();
        answer(x, y, a, w, &mut |s, wt| got.push((s, wt)));
        let at = |s: f64| {
            got.iter()
                .filter(|(v, _)| *v == s)
                .map(|(_, wt)| wt)
                .sum::<f64>()
        };
        let total: f64 = got.iter().map(|(_, wt)| wt).sum();
        close(
            &format!("total weight recorded for x={x}, y={y}, a={a}, w={w}"),
            total,
            w,
            1e-12,
        )?;
        close(
            &format!("weight recorded at x={x} (a={a}, w={w})"),
            at(x),
            (1.0 - a) * w,
            1e-12,
        )?;
        close(
            &format!("weight recorded at y={y} (a={a}, w={w})"),
            at(y),
            a * w,
            1e-12,
        )?;
    }
    Ok(())
}

/// Exercise 2.4: exact samples by inverting the CDF.
pub fn check_inverse_cdf(answer: fn(f64) -> f64) -> Verdict {
    for i in 0..=20 {
        let u = (i as f64 / 20.0).clamp(1e-9, 1.0 - 1e-9);
        let x = answer(u);
        close(
            &format!("F(inverse_cdf({u})), which should give back u"),
            one_dim::cdf(x),
            u,
            1e-9,
        )?;
    }
    // A KS test of 20,000 samples made with the learner's function (false alarm 1e-3).
    let mut r = rng::stream(2, 4);
    let xs: Vec<f64> = (0..20_000).map(|_| answer(rng::uniform(&mut r))).collect();
    if let Some(bad) = xs.iter().find(|x| !x.is_finite()) {
        return wrong(format!("inverse_cdf returned {bad}"));
    }
    let ks = gof::ks(&xs, one_dim::cdf)?;
    if ks.p_value < 1e-3 {
        return wrong(format!(
            "samples of inverse_cdf(xi) do not follow 12 (x - 0.5)^2: KS statistic {:.4}, p = {:.2e}",
            ks.statistic, ks.p_value
        ));
    }
    Ok(())
}

/// The TV distance a prediction of exercise 2.5 may have from the measured histogram. The
/// averaged histogram of 8 chains of 10,000 mutations is itself noisy; 0.15 was chosen from
/// `prediction_tolerance_is_tight_enough` below: the reference prediction measures 0.061
/// and the exact pdf (the answer that ignores the ergodicity problem) 0.44.
pub const PREDICTION_TV: f64 = 0.15;

/// The seed of 2.5's chains. About one chain in six of 10,000 mutate₂-only steps from below
/// 0.5 does cross it (52 of 320 chains measured), so on some seeds the histogram has one of
/// its 8 chains partly on the right; this seed's has none.
const PREDICTION_SEED: u64 = 26;

/// The histogram of exercise 2.5: 8 chains of 10,000 mutate₂-only steps started below 0.5,
/// expected values, 50 bins, merged.
pub fn mutate2_only_histogram() -> Histogram {
    let strategy = Strategy::mutate2_from_below(0.1);
    let mut merged = Histogram::new(0.0, 1.0, 50).unwrap();
    for k in 0..8 {
        let cfg = one_dim::RunConfig {
            steps: 10_000,
            bins: 50,
            recording: Recording::ExpectedValues,
            checkpoints: vec![],
            trace_len: 0,
        };
        let r = one_dim::run(&strategy, &cfg, rng::stream(PREDICTION_SEED, k)).unwrap();
        // Each chain's histogram normalised alone, so chains count equally
        let mut h = Histogram::new(0.0, 1.0, 50).unwrap();
        for (i, p) in r.histogram.probabilities().iter().enumerate() {
            h.add(h.bin_center(i), *p);
        }
        merged.merge(&h).unwrap();
    }
    merged
}

/// Exercise 2.5: predict the pdf that mutate₂ alone, started below 0.5, shows after
/// 10,000 mutations.
pub fn check_predicted_density(answer: fn(f64) -> f64) -> Verdict {
    let h = mutate2_only_histogram();
    let observed = h.probabilities();
    let predicted = predicted_probabilities(&h, answer)?;
    let tv = gof::total_variation(&observed, &predicted)?;
    if tv > PREDICTION_TV {
        return wrong(format!(
            "your predicted density differs from the measured histogram by a total variation of \
             {tv:.3} (allowed {PREDICTION_TV}); look at the weight on each side of x = 0.5"
        ));
    }
    Ok(())
}

/// Bin probabilities of a predicted density (midpoint rule with 20 points per bin).
fn predicted_probabilities(h: &Histogram, density: fn(f64) -> f64) -> Result<Vec<f64>, CheckError> {
    let mut p: Vec<f64> = (0..h.bins())
        .map(|i| {
            let (lo, hi) = h.bin_edges(i);
            (0..20)
                .map(|k| density(lo + (k as f64 + 0.5) * (hi - lo) / 20.0))
                .sum::<f64>()
                / 20.0
        })
        .collect();
    if p.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
        return wrong(
            "your predicted density is negative, NaN or infinite somewhere in [0, 1]".into(),
        );
    }
    let total: f64 = p.iter().sum();
    if total <= 0.0 {
        return wrong("your predicted density is zero everywhere on [0, 1]".into());
    }
    p.iter_mut().for_each(|v| *v /= total);
    Ok(p)
}

#[cfg(test)]
#[path = "../../tests/exercise_solutions/ch02.rs"]
mod solution;

#[cfg(test)]
mod tests {
    use super::*;

    fn solutions() -> OneDimAnswers {
        OneDimAnswers {
            mutate2_density: solution::mutate2_density,
            mix_acceptance: solution::mix_acceptance,
            record_expected: solution::record_expected,
            inverse_cdf: solution::inverse_cdf,
            predicted_density: solution::predicted_density,
        }
    }

    #[test]
    fn every_exercise_passes_the_reference_solution() {
        super::super::assert_every_exercise_passes(EXERCISES, &solutions());
    }

    #[test]
    fn checkers_reject_known_wrong_answers() {
        // Forgetting the 1/w normalisation
        let e = check_mutate2_density(|x, y, w| if (y - x).abs() < 0.5 * w { 1.0 } else { 0.0 })
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "T2(0.3 -> 0.32) with width 0.1: you returned 1, expected 10"
        );
        // The full width instead of the half width
        let e = check_mutate2_density(|x, y, w| if (y - x).abs() < w { 1.0 / w } else { 0.0 })
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "T2(0.3 -> 0.36) with width 0.1: you returned 10, expected 0"
        );
        // The inverted ratio
        let e = check_mix_acceptance(|x, y| (one_dim::f(&x) / one_dim::f(&y)).min(1.0))
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "a(0.2 -> 0.9): you returned 0.5624999999999999, expected 1"
        );
        // Forgetting that f = 0 outside [0, 1]: the formula of f extended
        let e = check_mix_acceptance(|x, y| ((y - 0.5) * (y - 0.5) / one_dim::f(&x)).min(1.0))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("a(0.7 -> 1.03) (y is outside the domain): you returned 1, expected 0"),
            "{e}"
        );
        // Only the accepted state recorded with the whole weight
        let e = check_record_expected(|_, y, _, w, r| r(y, w))
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "weight recorded at x=0.2 (a=0.3, w=1): you returned 0, expected 0.7"
        );
        // Weights swapped
        let e = check_record_expected(|x, y, a, w, r| {
            r(x, a * w);
            r(y, (1.0 - a) * w)
        })
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with("weight recorded at x=0.2 (a=0.3, w=1): you returned 0.3"),
            "{e}"
        );
        // The identity is not the inverse CDF
        let e = check_inverse_cdf(|u| u).unwrap_err().to_string();
        assert!(
            e.starts_with("F(inverse_cdf(0.000000001)), which should give back u: you returned 3"),
            "{e}"
        );
        // The exact pdf ignores that the chain never crosses 0.5
        let e = check_predicted_density(one_dim::pdf)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("your predicted density differs from the measured histogram by a total variation of 0.5")
                && e.ends_with("look at the weight on each side of x = 0.5"),
            "{e}"
        );
    }

    #[test]
    fn prediction_tolerance_is_tight_enough() {
        let h = mutate2_only_histogram();
        let obs = h.probabilities();
        let good = predicted_probabilities(&h, solution::predicted_density).unwrap();
        let wrong = predicted_probabilities(&h, one_dim::pdf).unwrap();
        let (tv_good, tv_wrong) = (
            gof::total_variation(&obs, &good).unwrap(),
            gof::total_variation(&obs, &wrong).unwrap(),
        );
        assert!(tv_good < 0.5 * PREDICTION_TV, "{tv_good}");
        assert!(tv_wrong > 2.5 * PREDICTION_TV, "{tv_wrong}");
    }
}
