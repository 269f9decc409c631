//! Checkers for chapter 2's exercises (f(x) = (x − 0.5)² on [0, 1]).
//!
//! The learner's stubs are in `chapters/exercises/ch02.rs`; [`solution`] holds the
//! reference answers the tests check the checkers against.

use super::{Verdict, close};
use crate::mcmc::recording::Recording;
use crate::one_dim::{self, Perturbation1D, Strategy};
use crate::rng;
use crate::stats::gof;
use crate::stats::histogram::Histogram;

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
        let want = solution::mix_acceptance(x, y);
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
        return Err(format!("inverse_cdf returned {bad}"));
    }
    let ks = gof::ks(&xs, one_dim::cdf)?;
    if ks.p_value < 1e-3 {
        return Err(format!(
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
        let r = one_dim::run(&strategy, &cfg, rng::stream(25, k)).unwrap();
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
        return Err(format!(
            "your predicted density differs from the measured histogram by a total variation of \
             {tv:.3} (allowed {PREDICTION_TV}); look at the weight on each side of x = 0.5"
        ));
    }
    Ok(())
}

/// Bin probabilities of a predicted density (midpoint rule with 20 points per bin).
fn predicted_probabilities(h: &Histogram, density: fn(f64) -> f64) -> Result<Vec<f64>, String> {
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
        return Err(
            "your predicted density is negative, NaN or infinite somewhere in [0, 1]".into(),
        );
    }
    let total: f64 = p.iter().sum();
    if total <= 0.0 {
        return Err("your predicted density is zero everywhere on [0, 1]".into());
    }
    p.iter_mut().for_each(|v| *v /= total);
    Ok(p)
}

/// Reference answers.
pub mod solution {
    use crate::one_dim;

    /// 1/w inside the window |y − x| < w/2.
    pub fn mutate2_density(x: f64, y: f64, width: f64) -> f64 {
        if (y - x).abs() < 0.5 * width {
            1.0 / width
        } else {
            0.0
        }
    }

    /// Both mutations are symmetric: a = min(1, f(y) / f(x)), 1 if f(x) = 0 < f(y).
    pub fn mix_acceptance(x: f64, y: f64) -> f64 {
        let (fx, fy) = (one_dim::f(&x), one_dim::f(&y));
        if fy == 0.0 {
            0.0
        } else if fx == 0.0 {
            1.0
        } else {
            (fy / fx).min(1.0)
        }
    }

    // ANCHOR: solution_record
    /// Record x with (1 − a) w and y with a w.
    pub fn record_expected(x: f64, y: f64, a: f64, w: f64, record: &mut dyn FnMut(f64, f64)) {
        record(x, (1.0 - a) * w);
        record(y, a * w);
    }
    // ANCHOR_END: solution_record

    /// x = 0.5 + cbrt((u − 1/2) / 4).
    pub fn inverse_cdf(u: f64) -> f64 {
        0.5 + ((u - 0.5) / 4.0).cbrt()
    }

    /// The chain stays left of 0.5: the pdf restricted there, 24 (x − 0.5)² on [0, 0.5).
    pub fn predicted_mutate2_density(x: f64) -> f64 {
        if (0.0..0.5).contains(&x) {
            24.0 * (x - 0.5) * (x - 0.5)
        } else {
            0.0
        }
    }
}

/// The exercises bound to a learner's answers, in order.
pub fn exercises(
    mutate2_density: fn(f64, f64, f64) -> f64,
    mix_acceptance: fn(f64, f64) -> f64,
    record_expected: RecordExpected,
    inverse_cdf: fn(f64) -> f64,
    predicted_density: fn(f64) -> f64,
) -> Vec<super::Exercise> {
    vec![
        super::Exercise {
            id: "2.1",
            title: "the transition density of mutate2",
            check: Box::new(move || check_mutate2_density(mutate2_density)),
        },
        super::Exercise {
            id: "2.2",
            title: "the acceptance probability in the mix",
            check: Box::new(move || check_mix_acceptance(mix_acceptance)),
        },
        super::Exercise {
            id: "2.3",
            title: "implement expected-values recording",
            check: Box::new(move || check_record_expected(record_expected)),
        },
        super::Exercise {
            id: "2.4",
            title: "exact samples by inverting the CDF",
            check: Box::new(move || check_inverse_cdf(inverse_cdf)),
        },
        super::Exercise {
            id: "2.5",
            title: "predict the mutate2-only histogram",
            check: Box::new(move || check_predicted_density(predicted_density)),
        },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checkers_pass_the_reference_solutions() {
        check_mutate2_density(solution::mutate2_density).unwrap();
        check_mix_acceptance(solution::mix_acceptance).unwrap();
        check_record_expected(solution::record_expected).unwrap();
        check_inverse_cdf(solution::inverse_cdf).unwrap();
        check_predicted_density(solution::predicted_mutate2_density).unwrap();
    }

    #[test]
    fn checkers_reject_known_wrong_answers() {
        // Forgetting the 1/w normalisation
        assert!(
            check_mutate2_density(|x, y, w| if (y - x).abs() < 0.5 * w { 1.0 } else { 0.0 })
                .is_err()
        );
        // The full width instead of the half width
        assert!(
            check_mutate2_density(|x, y, w| if (y - x).abs() < w { 1.0 / w } else { 0.0 }).is_err()
        );
        // The inverted ratio
        assert!(check_mix_acceptance(|x, y| (one_dim::f(&x) / one_dim::f(&y)).min(1.0)).is_err());
        // Only the accepted state recorded with the whole weight
        assert!(check_record_expected(|_, y, _, w, r| r(y, w)).is_err());
        // Weights swapped
        assert!(
            check_record_expected(|x, y, a, w, r| {
                r(x, a * w);
                r(y, (1.0 - a) * w)
            })
            .is_err()
        );
        // The identity is not the inverse CDF
        assert!(check_inverse_cdf(|u| u).is_err());
        // The exact pdf ignores that the chain never crosses 0.5
        assert!(check_predicted_density(one_dim::pdf).is_err());
    }

    #[test]
    fn prediction_tolerance_is_tight_enough() {
        let h = mutate2_only_histogram();
        let obs = h.probabilities();
        let good = predicted_probabilities(&h, solution::predicted_mutate2_density).unwrap();
        let wrong = predicted_probabilities(&h, one_dim::pdf).unwrap();
        let (tv_good, tv_wrong) = (
            gof::total_variation(&obs, &good).unwrap(),
            gof::total_variation(&obs, &wrong).unwrap(),
        );
        assert!(tv_good < 0.5 * PREDICTION_TV, "{tv_good}");
        assert!(tv_wrong > 2.5 * PREDICTION_TV, "{tv_wrong}");
    }
}
