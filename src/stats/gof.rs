//! Goodness of fit: is a sampler drawing from the distribution we meant?
//!
//! Pearson's [`chi_square`] on binned data, the [`total_variation`] distance between binned
//! distributions (for plots), and the Kolmogorov–Smirnov test [`ks`] on unbinned samples. The
//! tests assume independent samples: give them a chain's effective sample size, not its
//! length (see [`crate::stats::autocorr`]). Book: chapter 2, *How the tests check
//! stationarity*.

use statrs::function::gamma::checked_gamma_ur;

use crate::stats::StatsError;

/// Result of a Pearson chi-square test.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChiSquare {
    /// Σ (O - E)² / E over the pooled groups; `f64::INFINITY` if a sample fell in a bin of
    /// probability zero.
    pub statistic: f64,
    /// Degrees of freedom: number of pooled groups - 1.
    pub dof: usize,
    /// Probability that a correct sampler gives a statistic at least this large, in [0, 1].
    pub p_value: f64,
    /// Number of groups left after pooling bins with small expected counts.
    pub groups: usize,
    /// Observed (rescaled) count that fell into bins of zero probability: an impossible event,
    /// which forces `p_value = 0`.
    pub impossible: f64,
}

/// The smallest expected count a pooled group may have (the usual rule of thumb for the
/// chi-square approximation to hold).
pub const MIN_EXPECTED: f64 = 5.0;

/// Upper tail P(X ≥ statistic) of the chi-square distribution with `dof` degrees of freedom.
///
/// Returns 1 for a statistic ≤ 0, 0 for an infinite statistic, and an error for dof = 0 or a
/// NaN statistic.
pub fn chi_square_p_value(statistic: f64, dof: usize) -> Result<f64, StatsError> {
    if dof == 0 {
        return Err(StatsError(
            "chi_square_p_value: dof must be at least 1".to_string(),
        ));
    }
    if statistic.is_nan() {
        return Err(StatsError(
            "chi_square_p_value: statistic is NaN".to_string(),
        ));
    }
    if statistic <= 0.0 {
        return Ok(1.0);
    }
    if statistic == f64::INFINITY {
        return Ok(0.0);
    }
    // P(X ≥ s) = Q(k/2, s/2), the regularised upper incomplete gamma function.
    let p = checked_gamma_ur(0.5 * dof as f64, 0.5 * statistic)
        .map_err(|e| StatsError(format!("chi_square_p_value({statistic}, {dof}): {e}")))?;
    Ok(p.clamp(0.0, 1.0))
}

fn check_probabilities(name: &str, p: &[f64]) -> Result<(), StatsError> {
    if let Some((i, v)) = p
        .iter()
        .enumerate()
        .find(|(_, v)| !v.is_finite() || **v < 0.0)
    {
        return Err(StatsError(format!(
            "{name}[{i}] = {v}: probabilities must be finite and non-negative"
        )));
    }
    Ok(())
}

// ANCHOR: chi_square
/// Pearson's chi-square test of binned observations against exact bin probabilities.
///
/// * `observed`: what landed in each bin: counts, or weights in any unit. Only their
///   proportions are used: they are rescaled so that they sum to `n`.
/// * `expected_probs`: the exact probability of each bin; they must sum to 1 (within 10⁻⁶).
///   If the distribution has mass outside the histogram range, append an "outside" bin to both
///   slices (or renormalise the probabilities and count only samples inside the range).
/// * `n`: the number of *independent* samples the observations are worth. For independent
///   unweighted samples that is the total count. For the states of a Markov chain pass the
///   effective sample size N / τ ([`crate::stats::autocorr::effective_sample_size`]): the test is only
///   valid with it, and the raw N would make it reject correct chains.
///
/// Pooling rule: bins are scanned from left to right and gathered into a group until the
/// group's expected count n·Σp reaches [`MIN_EXPECTED`] (5); the group is then closed and a new
/// one begun. A final group that stays below 5 is merged into the group before it. Bins of zero
/// probability therefore join a neighbour, unless something was observed in one: that is an
/// impossible event, and the result has an infinite statistic and `p_value = 0`.
///
/// Fails on mismatched lengths, negative or non-finite inputs, probabilities that do not sum to
/// 1, no observations, or so few expected counts that fewer than two groups remain.
pub fn chi_square(
    observed: &[f64],
    expected_probs: &[f64],
    n: f64,
) -> Result<ChiSquare, StatsError> {
    // Step 1: check the input.
    if observed.len() != expected_probs.len() {
        return Err(StatsError(format!(
            "chi_square: {} observed bins but {} expected probabilities",
            observed.len(),
            expected_probs.len()
        )));
    }
    if !(n.is_finite() && n > 0.0) {
        return Err(StatsError(format!(
            "chi_square: n = {n} must be finite and positive"
        )));
    }
    if let Some((i, v)) = observed
        .iter()
        .enumerate()
        .find(|(_, v)| !v.is_finite() || **v < 0.0)
    {
        return Err(StatsError(format!(
            "chi_square: observed[{i}] = {v} must be finite and non-negative"
        )));
    }
    check_probabilities("chi_square: expected_probs", expected_probs)?;
    let p_total: f64 = expected_probs.iter().sum();
    if (p_total - 1.0).abs() > 1e-6 {
        return Err(StatsError(format!(
            "chi_square: expected probabilities sum to {p_total}, not 1 (add a bin for the mass \
             outside the histogram, or renormalise)"
        )));
    }
    let o_total: f64 = observed.iter().sum();
    if o_total <= 0.0 {
        return Err(StatsError(
            "chi_square: nothing observed (all bins are zero)".to_string(),
        ));
    }

    // Step 2: rescale the observations to n samples in total.
    let scale = n / o_total;
    let impossible: f64 = observed
        .iter()
        .zip(expected_probs)
        .filter(|&(_, &p)| p == 0.0)
        .map(|(&o, _)| o * scale)
        .sum();

    // Step 3: pool bins into groups with expected count >= MIN_EXPECTED.
    let mut groups: Vec<(f64, f64)> = Vec::new(); // (observed, expected)
    let (mut o_acc, mut e_acc) = (0.0, 0.0);
    for (&o, &p) in observed.iter().zip(expected_probs) {
        o_acc += o * scale;
        e_acc += p * n;
        if e_acc >= MIN_EXPECTED {
            groups.push((o_acc, e_acc));
            (o_acc, e_acc) = (0.0, 0.0);
        }
    }
    if o_acc > 0.0 || e_acc > 0.0 {
        match groups.last_mut() {
            Some(last) => {
                last.0 += o_acc;
                last.1 += e_acc;
            }
            None => groups.push((o_acc, e_acc)),
        }
    }
    if groups.len() < 2 {
        return Err(StatsError(format!(
            "chi_square: expected counts (n = {n}) are too small: fewer than two groups of \
             expected count >= {MIN_EXPECTED} remain after pooling"
        )));
    }
    let dof = groups.len() - 1;

    // Step 4: the statistic and its p-value.
    if impossible > 0.0 {
        return Ok(ChiSquare {
            statistic: f64::INFINITY,
            dof,
            p_value: 0.0,
            groups: groups.len(),
            impossible,
        });
    }
    let statistic: f64 = groups.iter().map(|&(o, e)| (o - e) * (o - e) / e).sum();
    Ok(ChiSquare {
        statistic,
        dof,
        p_value: chi_square_p_value(statistic, dof)?,
        groups: groups.len(),
        impossible,
    })
}
// ANCHOR_END: chi_square

// ANCHOR: total_variation
/// Total variation distance 0.5 · Σ |p_i - q_i| between two binned probability vectors (for
/// example [`crate::stats::histogram::Histogram::probabilities`] and
/// [`crate::stats::histogram::Histogram::bin_probabilities`]). It lies in [0, 1] when both sum to 1.
pub fn total_variation(p: &[f64], q: &[f64]) -> Result<f64, StatsError> {
    if p.len() != q.len() {
        return Err(StatsError(format!(
            "total_variation: lengths differ ({} vs {})",
            p.len(),
            q.len()
        )));
    }
    check_probabilities("total_variation: p", p)?;
    check_probabilities("total_variation: q", q)?;
    Ok(0.5 * p.iter().zip(q).map(|(a, b)| (a - b).abs()).sum::<f64>())
}
// ANCHOR_END: total_variation

/// Result of a one-sample Kolmogorov–Smirnov test.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ks {
    /// D = sup |F_n(x) - F(x)|, the largest gap between empirical and exact CDF.
    pub statistic: f64,
    /// Asymptotic p-value P(D ≥ observed), in [0, 1].
    pub p_value: f64,
    /// Number of samples.
    pub n: usize,
}

// ANCHOR: kolmogorov_sf
/// Survival function of the Kolmogorov distribution, P(K > λ), where K is the limit of
/// √n · D_n for independent samples from a continuous distribution.
///
/// Two series represent it. For large λ the alternating series
/// Q(λ) = 2 Σ_{k≥1} (-1)^{k-1} exp(-2k²λ²) converges after a few terms; for small λ it
/// converges slowly, and the equivalent (Jacobi theta) form
/// P(K ≤ λ) = (√(2π) / λ) Σ_{k≥1} exp(-(2k-1)² π² / (8λ²)) is used instead. The switch is at
/// λ = 1.18, where both need only a handful of terms. The result is clamped to [0, 1];
/// λ ≤ 0 gives 1 and NaN gives NaN.
pub fn kolmogorov_sf(lambda: f64) -> f64 {
    if lambda.is_nan() {
        return f64::NAN;
    }
    if lambda <= 0.0 {
        return 1.0;
    }
    let sf = if lambda >= 1.18 {
        let mut sum = 0.0;
        let mut sign = 1.0;
        for k in 1..=100 {
            let k = k as f64;
            let term = (-2.0 * k * k * lambda * lambda).exp();
            sum += sign * term;
            if term <= 1e-17 * sum.abs() {
                break;
            }
            sign = -sign;
        }
        2.0 * sum
    } else {
        let a = -std::f64::consts::PI * std::f64::consts::PI / (8.0 * lambda * lambda);
        let mut sum = 0.0;
        for k in 1..=100 {
            let m = (2 * k - 1) as f64;
            let term = (a * m * m).exp();
            sum += term;
            if term <= 1e-17 * sum {
                break;
            }
        }
        1.0 - (2.0 * std::f64::consts::PI).sqrt() / lambda * sum
    };
    sf.clamp(0.0, 1.0)
}
// ANCHOR_END: kolmogorov_sf

/// One-sample Kolmogorov–Smirnov test of `samples` against the exact CDF `cdf` (of a
/// continuous distribution). Copies and sorts the samples; see [`ks_sorted`] to avoid the copy.
///
/// The p-value is the asymptotic Kolmogorov distribution evaluated at
/// λ = (√n + 0.12 + 0.11/√n) · D (Stephens' correction), which keeps the false-alarm rate
/// close to its level down to a few samples (a test below checks n = 10).
///
/// Fails on an empty sample, a NaN sample, or a CDF value outside [0, 1] or NaN.
pub fn ks(samples: &[f64], cdf: impl Fn(f64) -> f64) -> Result<Ks, StatsError> {
    if let Some(i) = samples.iter().position(|x| x.is_nan()) {
        return Err(StatsError(format!("ks: sample {i} is NaN")));
    }
    let mut sorted = samples.to_vec();
    sorted.sort_unstable_by(f64::total_cmp);
    ks_sorted(&sorted, cdf)
}

// ANCHOR: ks
/// [`ks`] for samples already sorted in increasing order (checked).
pub fn ks_sorted(sorted: &[f64], cdf: impl Fn(f64) -> f64) -> Result<Ks, StatsError> {
    let n = sorted.len();
    if n == 0 {
        return Err(StatsError("ks: no samples".to_string()));
    }
    let nf = n as f64;
    let mut d: f64 = 0.0;
    let mut prev = f64::NEG_INFINITY;
    for (i, &x) in sorted.iter().enumerate() {
        if x.is_nan() || x < prev {
            return Err(StatsError(format!(
                "ks_sorted: samples are not sorted at index {i} ({x})"
            )));
        }
        prev = x;
        let f = cdf(x);
        if !(0.0..=1.0).contains(&f) {
            return Err(StatsError(format!("ks: cdf({x}) = {f} is not in [0, 1]")));
        }
        // The empirical CDF jumps from i/n to (i+1)/n at x: check the gap on both sides.
        d = d.max((i + 1) as f64 / nf - f).max(f - i as f64 / nf);
    }
    let sqrt_n = nf.sqrt();
    let lambda = (sqrt_n + 0.12 + 0.11 / sqrt_n) * d;
    Ok(Ks {
        statistic: d,
        p_value: kolmogorov_sf(lambda),
        n,
    })
}
// ANCHOR_END: ks

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{Rng, stream, uniform};
    use crate::stats::histogram::Histogram;

    #[test]
    fn chi_square_p_values_match_tables() {
        // Upper 5 %, 1 % and 0.1 % points of the chi-square distribution (standard tables,
        // given to 6+ significant digits).
        let table = [
            (3.841459, 1, 0.05),
            (6.634897, 1, 0.01),
            (10.827566, 1, 0.001),
            (5.991465, 2, 0.05),
            (18.307038, 10, 0.05),
            (23.209251, 10, 0.01),
            (124.342113, 100, 0.05),
        ];
        for (x, k, p) in table {
            let got = chi_square_p_value(x, k).unwrap();
            assert!(
                (got - p).abs() < 1e-6 * p.max(0.01),
                "P(chi2_{k} > {x}) = {got}, not {p}"
            );
        }
        // dof = 2 has the closed form exp(-x/2).
        for x in [0.01, 0.5, 3.0, 20.0, 100.0, 700.0] {
            let got = chi_square_p_value(x, 2).unwrap();
            let exact = (-0.5 * x).exp();
            assert!(
                (got - exact).abs() <= 1e-10 * exact,
                "x = {x}: {got} vs {exact}"
            );
        }
        assert_eq!(chi_square_p_value(0.0, 3).unwrap(), 1.0);
        assert_eq!(chi_square_p_value(f64::INFINITY, 3).unwrap(), 0.0);
        assert!(chi_square_p_value(1.0, 0).is_err());
        assert!(chi_square_p_value(f64::NAN, 1).is_err());
    }

    #[test]
    fn chi_square_statistic_by_hand() {
        // Expected 25 each: (225 + 25 + 25 + 225) / 25 = 20 with 3 dof.
        let r = chi_square(&[10.0, 20.0, 30.0, 40.0], &[0.25; 4], 100.0).unwrap();
        assert!((r.statistic - 20.0).abs() < 1e-12);
        assert_eq!(r.dof, 3);
        // dof = 3: P(X > x) = erfc(√(x/2)) + √(2x/π) e^{-x/2}.
        let x: f64 = 20.0;
        let exact = statrs::function::erf::erfc((x / 2.0).sqrt())
            + (2.0 * x / std::f64::consts::PI).sqrt() * (-x / 2.0).exp();
        assert!(
            (r.p_value - exact).abs() < 1e-10 * exact,
            "{} vs {exact}",
            r.p_value
        );

        // Weights in another unit with the same proportions and n give the same answer.
        let w = chi_square(&[0.1, 0.2, 0.3, 0.4], &[0.25; 4], 100.0).unwrap();
        assert!((w.statistic - 20.0).abs() < 1e-12);
        // Effective n scales the statistic: a quarter of the samples, a quarter of the statistic.
        let e = chi_square(&[10.0, 20.0, 30.0, 40.0], &[0.25; 4], 25.0).unwrap();
        assert!((e.statistic - 5.0).abs() < 1e-12);
    }

    #[test]
    fn chi_square_pools_small_bins() {
        // Expected counts 1, 2, 47, 47, 2, 1: groups {1, 2, 47} and {47} form left to right; the
        // leftover {2, 1} (3 < 5) joins the last group, giving {0,1,2} and {3,4,5}.
        let probs = [0.01, 0.02, 0.47, 0.47, 0.02, 0.01];
        let obs = [3.0, 0.0, 40.0, 50.0, 5.0, 2.0];
        let r = chi_square(&obs, &probs, 100.0).unwrap();
        assert_eq!(r.groups, 2);
        assert_eq!(r.dof, 1);
        // Groups observe 43 and 57 against 50 and 50: (49 + 49) / 50.
        assert!((r.statistic - 1.96).abs() < 1e-12, "{}", r.statistic);

        // Zero-probability bins with nothing in them are harmless.
        let r = chi_square(&[0.0, 50.0, 50.0, 0.0], &[0.0, 0.5, 0.5, 0.0], 100.0).unwrap();
        assert_eq!(r.statistic, 0.0);
        assert_eq!(r.p_value, 1.0);
        // Too few samples for two groups.
        assert!(
            chi_square(&[1.0, 2.0], &[0.5, 0.5], 9.0)
                .unwrap_err()
                .0
                .contains("too small")
        );
    }

    #[test]
    fn chi_square_impossible_event_gives_p_zero() {
        let r = chi_square(&[10.0, 1.0, 10.0], &[0.5, 0.0, 0.5], 21.0).unwrap();
        assert_eq!(r.p_value, 0.0);
        assert_eq!(r.statistic, f64::INFINITY);
        assert!((r.impossible - 1.0).abs() < 1e-12);
    }

    #[test]
    fn chi_square_rejects_bad_input() {
        assert!(
            chi_square(&[1.0, 2.0], &[1.0], 3.0)
                .unwrap_err()
                .0
                .contains("observed")
        );
        assert!(
            chi_square(&[1.0, 2.0], &[0.5, 0.6], 3.0)
                .unwrap_err()
                .0
                .contains("sum")
        );
        assert!(chi_square(&[1.0, -2.0], &[0.5, 0.5], 3.0).is_err());
        assert!(chi_square(&[1.0, f64::NAN], &[0.5, 0.5], 3.0).is_err());
        assert!(chi_square(&[1.0, 2.0], &[0.5, f64::NAN], 3.0).is_err());
        assert!(chi_square(&[1.0, 2.0], &[0.5, 0.5], 0.0).is_err());
        assert!(chi_square(&[0.0, 0.0], &[0.5, 0.5], 10.0).is_err());
    }

    /// Inverse CDF of the density 1 + 0.2 (x - 1/2) on [0, 1]: F(x) = 0.9 x + 0.1 x².
    fn tilted(u: f64) -> f64 {
        2.0 * u / (0.9 + (0.81 + 0.4 * u).sqrt())
    }
    fn tilted_cdf(x: f64) -> f64 {
        let x = x.clamp(0.0, 1.0);
        0.9 * x + 0.1 * x * x
    }

    fn fill(rng: &mut Rng, n: usize, sample: impl Fn(f64) -> f64) -> Histogram {
        let mut h = Histogram::new(0.0, 1.0, 100).unwrap();
        for _ in 0..n {
            h.add(sample(uniform(rng)), 1.0);
        }
        h
    }

    #[test]
    fn chi_square_passes_right_and_fails_wrong_distribution() {
        // False-alarm rate of each "passes" assertion: 1e-3 (the threshold), fixed seed.
        let n = 1_000_000;
        let mut rng = stream(2024, 0);
        let uniform_probs = Histogram::new(0.0, 1.0, 100)
            .unwrap()
            .bin_probabilities(|x| x);

        let h = fill(&mut rng, n, |u| u);
        let r = chi_square(&h.counts_f64(), &uniform_probs, h.count() as f64).unwrap();
        assert_eq!(r.dof, 99);
        assert!(r.p_value > 1e-3, "uniform samples rejected: {r:?}");

        let h = fill(&mut rng, n, tilted);
        let r = chi_square(&h.counts_f64(), &uniform_probs, h.count() as f64).unwrap();
        // Non-centrality n ∫ (0.2 (x - 1/2))² dx ≈ 3300: the test must reject.
        assert!(
            r.p_value < 1e-3,
            "tilted samples accepted as uniform: {r:?}"
        );
        // ...and accept them against their own exact bin masses.
        let r = chi_square(&h.counts_f64(), &h.bin_probabilities(tilted_cdf), n as f64).unwrap();
        assert!(
            r.p_value > 1e-3,
            "tilted samples rejected against tilted cdf: {r:?}"
        );
    }

    #[test]
    fn chi_square_false_alarm_rate_is_calibrated() {
        // 4000 tests of 1000 uniform samples in 10 bins: the fraction with p < 0.05 must be
        // 0.05 ± 0.015 (binomial sd 0.0034, so this 4.4-sigma band fails by chance ~1e-5).
        let reps = 4000;
        let mut rng = stream(77, 0);
        let probs = vec![0.1; 10];
        let mut rejected = 0;
        for _ in 0..reps {
            let mut counts = [0.0; 10];
            for _ in 0..1000 {
                counts[(uniform(&mut rng) * 10.0) as usize] += 1.0;
            }
            if chi_square(&counts, &probs, 1000.0).unwrap().p_value < 0.05 {
                rejected += 1;
            }
        }
        let rate = rejected as f64 / reps as f64;
        assert!((rate - 0.05).abs() < 0.015, "rejection rate {rate}");
    }

    #[test]
    fn total_variation_values() {
        assert!((total_variation(&[0.5, 0.5], &[0.25, 0.75]).unwrap() - 0.25).abs() < 1e-15);
        assert_eq!(total_variation(&[1.0, 0.0], &[0.0, 1.0]).unwrap(), 1.0);
        assert_eq!(total_variation(&[0.3, 0.7], &[0.3, 0.7]).unwrap(), 0.0);
        assert!(total_variation(&[0.5], &[0.5, 0.5]).is_err());
        assert!(total_variation(&[f64::NAN], &[1.0]).is_err());

        // Sampling noise with 100 bins and 1e6 samples: E[TV] ≈ 0.5 √(2/π) √(bins/n) ≈ 0.004
        // (sd ≈ 1e-4). The tilted density is 0.5 ∫ |0.2 (x - 1/2)| dx = 0.025 away.
        let mut rng = stream(99, 0);
        let exact = Histogram::new(0.0, 1.0, 100)
            .unwrap()
            .bin_probabilities(|x| x);
        let h = fill(&mut rng, 1_000_000, |u| u);
        let tv = total_variation(&h.probabilities(), &exact).unwrap();
        assert!(tv < 0.005, "uniform vs uniform TV = {tv}");
        let h = fill(&mut rng, 1_000_000, tilted);
        let tv = total_variation(&h.probabilities(), &exact).unwrap();
        assert!((tv - 0.025).abs() < 0.003, "tilted vs uniform TV = {tv}");
    }

    #[test]
    fn ks_statistic_by_hand() {
        // Samples 0.1, 0.4, 0.7 against U(0,1): gaps above 1/3-0.1, 2/3-0.4, 1-0.7 and below
        // 0.1, 0.4-1/3, 0.7-2/3; the largest is 0.3.
        let r = ks(&[0.7, 0.1, 0.4], |x| x).unwrap();
        assert!((r.statistic - 0.3).abs() < 1e-15, "{}", r.statistic);
        assert_eq!(r.n, 3);
        let lambda = (3f64.sqrt() + 0.12 + 0.11 / 3f64.sqrt()) * 0.3;
        assert!((r.p_value - kolmogorov_sf(lambda)).abs() < 1e-14);
        // A single sample at the median: D = 1/2.
        assert!((ks(&[0.5], |x| x).unwrap().statistic - 0.5).abs() < 1e-15);
    }

    #[test]
    fn ks_rejects_bad_input() {
        assert!(ks(&[], |x| x).is_err());
        assert!(ks(&[0.1, f64::NAN], |x| x).unwrap_err().0.contains("NaN"));
        assert!(ks(&[0.5], |_| 1.5).unwrap_err().0.contains("cdf"));
        assert!(ks(&[0.5], |_| f64::NAN).is_err());
        assert!(
            ks_sorted(&[0.5, 0.1], |x| x)
                .unwrap_err()
                .0
                .contains("sorted")
        );
    }

    #[test]
    fn kolmogorov_distribution_known_values() {
        // Critical values of the Kolmogorov distribution (5 decimals) and the brief's values.
        let table = [
            (1.22385, 0.10, 2e-5),
            (1.35810, 0.05, 2e-5),
            (1.62762, 0.01, 2e-5),
            (1.94947, 0.001, 2e-6),
            (1.36, 0.0494, 1e-4),
            (1.63, 0.0098, 1e-4),
        ];
        for (lambda, p, tol) in table {
            let got = kolmogorov_sf(lambda);
            assert!((got - p).abs() < tol, "P(K > {lambda}) = {got}, not {p}");
        }
        // The CDF at 0.5 and 1 (tabulated: 0.036055, 0.730000) lie on the small-λ branch.
        assert!((kolmogorov_sf(0.5) - (1.0 - 0.036055)).abs() < 1e-6);
        assert!((kolmogorov_sf(1.0) - (1.0 - 0.730000)).abs() < 1e-6);
        assert_eq!(kolmogorov_sf(0.0), 1.0);
        assert_eq!(kolmogorov_sf(-1.0), 1.0);
        assert_eq!(kolmogorov_sf(0.05), 1.0);
        assert_eq!(kolmogorov_sf(50.0), 0.0);
        assert_eq!(kolmogorov_sf(f64::INFINITY), 0.0);
    }

    #[test]
    fn kolmogorov_series_agree_and_are_monotone() {
        // Evaluate both series on both sides of the switch: they must agree to ~1e-14, and the
        // survival function must fall monotonically from 1 to 0 without NaN.
        let alternating = |l: f64| -> f64 {
            (1..=2000)
                .map(|k| {
                    let k = k as f64;
                    let s = if k as u64 % 2 == 1 { 1.0 } else { -1.0 };
                    2.0 * s * (-2.0 * k * k * l * l).exp()
                })
                .sum()
        };
        let theta = |l: f64| -> f64 {
            let a = std::f64::consts::PI.powi(2) / (8.0 * l * l);
            1.0 - (2.0 * std::f64::consts::PI).sqrt() / l
                * (1..=2000)
                    .map(|k| (-a * ((2 * k - 1) as f64).powi(2)).exp())
                    .sum::<f64>()
        };
        for i in 1..=60 {
            let l = 0.5 + 0.025 * i as f64; // 0.525 ..= 2.0
            assert!(
                (alternating(l) - theta(l)).abs() < 1e-13,
                "series differ at {l}"
            );
            assert!(
                (kolmogorov_sf(l) - theta(l)).abs() < 1e-14,
                "sf wrong at {l}"
            );
        }
        let mut prev = 1.0;
        for i in 0..=1000 {
            let p = kolmogorov_sf(0.005 * i as f64);
            assert!(
                (0.0..=1.0).contains(&p) && p <= prev,
                "at {}: {p} after {prev}",
                0.005 * i as f64
            );
            prev = p;
        }
    }

    #[test]
    fn ks_uniform_passes_shifted_fails() {
        // False-alarm rate of the "passes" assertion: 1e-3, fixed seed.
        let mut rng = stream(4242, 0);
        let x: Vec<f64> = (0..100_000).map(|_| uniform(&mut rng)).collect();
        let cdf = |x: f64| x.clamp(0.0, 1.0);
        let r = ks(&x, cdf).unwrap();
        assert!(r.p_value > 1e-3, "uniform rejected: {r:?}");
        // Shift by 0.01: D ≈ 0.01, λ ≈ 3.2, p ≈ 1e-9.
        let shifted: Vec<f64> = x.iter().map(|v| v + 0.01).collect();
        let r = ks(&shifted, cdf).unwrap();
        assert!(r.p_value < 1e-3, "shifted accepted: {r:?}");
        assert!((r.statistic - 0.01).abs() < 0.005);
    }

    #[test]
    fn ks_small_n_false_alarm_rate_is_calibrated() {
        // With Stephens' correction the asymptotic p-value is already good at n = 10: over
        // 20 000 tests the fraction with p < 0.05 must be 0.05 ± 0.008 (binomial sd 0.0015:
        // 5 sigma, chance failure < 1e-6 if the approximation were exact).
        let mut rng = stream(5, 1);
        let reps = 20_000;
        let mut rejected = 0;
        let mut x = [0.0; 10];
        for _ in 0..reps {
            x.iter_mut().for_each(|v| *v = uniform(&mut rng));
            if ks(&x, |v| v).unwrap().p_value < 0.05 {
                rejected += 1;
            }
        }
        let rate = rejected as f64 / reps as f64;
        assert!((rate - 0.05).abs() < 0.008, "rejection rate {rate}");
    }
}
