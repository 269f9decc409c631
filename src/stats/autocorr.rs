//! Autocorrelation and effective sample size of one Markov chain.
//!
//! The integrated autocorrelation time τ = 1 + 2 Σ_{t≥1} ρ(t) says how many chain steps are
//! worth one independent sample; N steps have the effective sample size N / τ. The sum is cut
//! off by Sokal's adaptive window ([`integrated_autocorrelation_time`]) or Geyer's initial
//! monotone sequence ([`integrated_autocorrelation_time_geyer`]); the autocorrelations come
//! from FFTs, block by block. A constant series has no τ and is an error. Book: chapter 1,
//! *How correlated the samples are*.

use realfft::RealFftPlanner;
use realfft::num_complex::Complex;

use crate::stats::StatsError;
use crate::stats::sum::CompensatedSum;

/// The window constant c of Sokal's rule M ≥ c · τ(M).
pub const SOKAL_C: f64 = 5.0;

/// An estimate of the integrated autocorrelation time of one series.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Iat {
    /// The estimated integrated autocorrelation time τ (floored at 1 / max(1, log10 n); see
    /// [`integrated_autocorrelation_time`]).
    pub tau: f64,
    /// The last lag included in the sum.
    pub window: usize,
    /// Length of the series.
    pub n: usize,
    /// Whether the cut-off rule was met before the lags ran out. If not, the series is too
    /// short for its correlation time and `tau` is a lower estimate.
    pub converged: bool,
}

impl Iat {
    /// Effective sample size n / τ.
    pub fn ess(&self) -> f64 {
        self.n as f64 / self.tau
    }

    /// Whether the estimate can be trusted: the window rule was met and the series is at least
    /// 50 τ long (a common rule of thumb; the relative error of τ is about √(2(2M+1)/n)).
    pub fn reliable(&self) -> bool {
        self.converged && self.n as f64 >= 50.0 * self.tau
    }
}

/// Checks the series (non-empty, finite, not constant) and returns its mean.
fn checked_mean(x: &[f64], who: &str) -> Result<f64, StatsError> {
    if x.is_empty() {
        return Err(StatsError(format!("{who}: the series is empty")));
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(StatsError(format!(
            "{who}: x[{i}] = {} is not finite",
            x[i]
        )));
    }
    if x.iter().all(|&v| v == x[0]) {
        return Err(StatsError(format!(
            "{who}: the series is constant (zero variance), so its autocorrelation is 0/0 and \
             undefined: the chain may be stuck, or the quantity may be constant under the target"
        )));
    }
    Ok(x.iter().copied().collect::<CompensatedSum>().value() / x.len() as f64)
}

/// The smallest block length of [`autocorrelation_of`]: blocks of 4096 samples make FFTs of
/// 8192 points, which stay in cache.
const MIN_BLOCK: usize = 4096;

/// Normalised autocorrelations ρ(0..=max_lag) of the series `x` with mean `mean`, for a checked
/// series (see [`checked_mean`]) and max_lag < x.len().
///
/// The lag products are summed block by block. With y = x - mean cut into blocks a_0, a_1, ...
/// of length B ≥ max_lag, block j contributes Σ_{s in a_j} y_s y_{s+t}, where y_{s+t} may lie in
/// the next block: it is the circular cross-correlation, at lags t ≤ max_lag, of a_j
/// zero-padded to 2B with the 2B samples [a_j, a_{j+1}]. In Fourier space that is
/// conj(A_j) · (A_j + (-1)^k A_{j+1}), where A_j is the transform of the zero-padded a_j (the
/// factor (-1)^k shifts a_{j+1} by B). So each block costs one forward and one inverse FFT of
/// 2B points, the work is O(n log B) and the memory O(B), whatever the length of the series.
fn autocorrelation_of(x: &[f64], mean: f64, max_lag: usize) -> Vec<f64> {
    let n = x.len();
    let block = (max_lag + 1)
        .next_power_of_two()
        .max(MIN_BLOCK)
        .min(n.next_power_of_two());
    let size = 2 * block;
    let mut planner = RealFftPlanner::<f64>::new();
    let (forward, inverse) = (
        planner.plan_fft_forward(size),
        planner.plan_fft_inverse(size),
    );
    let mut real = forward.make_input_vec();
    let mut scratch = forward.make_scratch_vec();
    // The transform of block j, zero-padded to `size` (all zeros past the end of the series).
    let mut transform = |j: usize, out: &mut Vec<Complex<f64>>| {
        let start = (j * block).min(n);
        let end = (start + block).min(n);
        real.iter_mut().for_each(|v| *v = 0.0);
        for (r, &v) in real.iter_mut().zip(&x[start..end]) {
            *r = v - mean;
        }
        out.resize(block + 1, Complex::default());
        forward
            .process_with_scratch(&mut real, out, &mut scratch)
            .expect("buffers sized by the plan");
    };
    let mut sums = vec![CompensatedSum::ZERO; max_lag + 1];
    let (mut cur, mut next) = (Vec::new(), Vec::new());
    let mut prod = inverse.make_input_vec();
    let mut lags = inverse.make_output_vec();
    let mut inverse_scratch = inverse.make_scratch_vec();
    transform(0, &mut cur);
    for j in 0..n.div_ceil(block) {
        transform(j + 1, &mut next);
        // conj(A_j) · (A_j + (-1)^k A_{j+1}) at each frequency k
        for (k, ((a, b), out)) in cur.iter().zip(&next).zip(prod.iter_mut()).enumerate() {
            let shifted = if k % 2 == 0 { a + b } else { a - b };
            *out = a.conj() * shifted;
        }
        // A real signal's transform has real ends; rounding must not say otherwise
        prod[0].im = 0.0;
        prod[block].im = 0.0;
        inverse
            .process_with_scratch(&mut prod, &mut lags, &mut inverse_scratch)
            .expect("buffers sized by the plan");
        for (sum, &c) in sums.iter_mut().zip(&lags) {
            sum.add(c);
        }
        std::mem::swap(&mut cur, &mut next);
    }
    // The 1/size of the inverse transform cancels in the ratio to lag 0.
    let c0 = sums[0].value();
    sums.iter().map(|c| c.value() / c0).collect()
}

// ANCHOR: autocorrelation
/// The normalised autocorrelation ρ(t) for t = 0..=max_lag (ρ(0) = 1) of the series `x`.
///
/// Uses the standard estimator ρ(t) = Σ_{s<n-t} y_s y_{s+t} / Σ_s y_s² with y = x - mean (the
/// same 1/n normalisation at every lag, which keeps the sequence positive definite).
///
/// Fails if the series is empty, holds a non-finite value, is constant, or if
/// `max_lag >= x.len()`.
pub fn autocorrelation(x: &[f64], max_lag: usize) -> Result<Vec<f64>, StatsError> {
    let mean = checked_mean(x, "autocorrelation")?;
    if max_lag >= x.len() {
        return Err(StatsError(format!(
            "autocorrelation: max_lag {max_lag} must be less than the series length {}",
            x.len()
        )));
    }
    Ok(autocorrelation_of(x, mean, max_lag))
}
// ANCHOR_END: autocorrelation

/// The floor of τ: 1 / max(1, log10 n), i.e. an effective sample size of at most
/// n · max(1, log10 n). Strongly anti-correlated series can make the raw sum tiny or negative;
/// this bound (the one Stan applies) keeps the effective sample size finite and positive.
fn tau_floor(n: usize) -> f64 {
    1.0 / (n as f64).log10().max(1.0)
}

/// The first lag limit tried by the window searches.
const FIRST_LAGS: usize = 256;

/// Runs a window search `scan` (returning τ, window, converged) on the autocorrelations up to a
/// lag limit that starts at [`FIRST_LAGS`] and grows fourfold, up to `cap`, until the search
/// converges; then floors τ (see [`tau_floor`]).
fn with_growing_lags(
    x: &[f64],
    mean: f64,
    cap: usize,
    scan: impl Fn(&[f64]) -> (f64, usize, bool),
) -> Result<Iat, StatsError> {
    let mut lags = FIRST_LAGS.min(cap);
    loop {
        let rho = autocorrelation_of(x, mean, lags);
        let (tau, window, converged) = scan(&rho);
        if converged || lags == cap {
            return Ok(Iat {
                tau: tau.max(tau_floor(x.len())),
                window,
                n: x.len(),
                converged,
            });
        }
        lags = (4 * lags).min(cap);
    }
}

// ANCHOR: sokal
/// Integrated autocorrelation time with Sokal's adaptive window.
///
/// τ(M) = 1 + 2 Σ_{t=1}^{M} ρ(t); the window M is the smallest with
/// M ≥ [`SOKAL_C`] · max(τ(M), 1). The max is a small departure from Sokal's rule: for an
/// anti-correlated series τ(1) = 1 + 2ρ(1) can be near zero, and the plain rule would stop at
/// M = 1, before the alternating terms ρ(2), ρ(3), ... are summed; with it the window is always
/// at least c lags, the right length for a correlation time of one step. (For such a series
/// the tail beyond c lags is dropped: AR(1) with φ = -1/2 gives 0.3125 instead of 1/3.)
/// The search stops at lag n/4 (beyond that the estimate is dominated by noise and by the
/// zero-sum constraint); if no window is found there, `converged` is false and `tau` is τ(n/4).
/// The result is floored at 1 / max(1, log10 n) (see [`Iat::tau`]).
///
/// Fails like [`autocorrelation`] (empty, non-finite or constant series).
pub fn integrated_autocorrelation_time(x: &[f64]) -> Result<Iat, StatsError> {
    let mean = checked_mean(x, "integrated_autocorrelation_time")?;
    let n = x.len();
    let cap = (n / 4).clamp(1, n - 1);
    with_growing_lags(x, mean, cap, |rho| {
        let mut tau = 1.0;
        for (m, r) in rho.iter().enumerate().skip(1) {
            tau += 2.0 * r;
            if m as f64 >= SOKAL_C * tau.max(1.0) {
                return (tau, m, true);
            }
        }
        (tau, rho.len() - 1, false)
    })
}
// ANCHOR_END: sokal

// ANCHOR: geyer
/// Integrated autocorrelation time with Geyer's initial monotone sequence estimator.
///
/// With pair sums Γ_k = ρ(2k) + ρ(2k+1), τ = -1 + 2 Σ_{k=0}^{K} Γ_k, where K is the last index
/// before the first Γ_k ≤ 0 and each Γ_k is lowered to the previous one if it is larger (the
/// monotone step). `window` is the last lag used, 2K + 1. `converged` is false if the lags ran
/// out before a non-positive pair was met. Floored like [`integrated_autocorrelation_time`].
///
/// Meant for reversible chains (Metropolis–Hastings is), for which the true Γ_k are positive and
/// decreasing. Fails like [`autocorrelation`].
pub fn integrated_autocorrelation_time_geyer(x: &[f64]) -> Result<Iat, StatsError> {
    let mean = checked_mean(x, "integrated_autocorrelation_time_geyer")?;
    let n = x.len();
    with_growing_lags(x, mean, n - 1, |rho| {
        let (mut sum, mut prev, mut window) = (0.0, f64::INFINITY, 0);
        for (k, pair) in rho.chunks_exact(2).enumerate() {
            let gamma = pair[0] + pair[1];
            if gamma <= 0.0 {
                return (-1.0 + 2.0 * sum, window, true);
            }
            let gamma = gamma.min(prev); // the monotone step
            sum += gamma;
            prev = gamma;
            window = 2 * k + 1;
        }
        (-1.0 + 2.0 * sum, window, false)
    })
}
// ANCHOR_END: geyer

/// Effective sample size n / τ of the series, with τ from Sokal's adaptive window
/// ([`integrated_autocorrelation_time`]). Fails like it.
pub fn effective_sample_size(x: &[f64]) -> Result<f64, StatsError> {
    Ok(integrated_autocorrelation_time(x)?.ess())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{stream, uniform};

    /// A stationary AR(1) series x_{t+1} = φ x_t + e_t with uniform noise e_t in [-1, 1):
    /// ρ(t) = φ^t, τ = (1 + φ) / (1 - φ).
    fn ar1(phi: f64, n: usize, seed: u64) -> Vec<f64> {
        let mut rng = stream(seed, 0);
        let mut x = 0.0;
        for _ in 0..10_000 {
            x = phi * x + 2.0 * uniform(&mut rng) - 1.0; // burn-in
        }
        (0..n)
            .map(|_| {
                x = phi * x + 2.0 * uniform(&mut rng) - 1.0;
                x
            })
            .collect()
    }

    /// The definition, lag by lag (O(n · max_lag)).
    fn direct(x: &[f64], max_lag: usize) -> Vec<f64> {
        let mean = x.iter().sum::<f64>() / x.len() as f64;
        let y: Vec<f64> = x.iter().map(|v| v - mean).collect();
        let c = |t: usize| (0..y.len() - t).map(|s| y[s] * y[s + t]).sum::<f64>();
        let c0 = c(0);
        (0..=max_lag).map(|t| c(t) / c0).collect()
    }

    #[test]
    fn blocked_autocorrelation_matches_direct_sum_for_short_lags() {
        // Several blocks, a series length that is not a multiple of the block, lags around the
        // block length.
        let x = ar1(0.8, 3 * MIN_BLOCK + 777, 9);
        for max_lag in [
            0,
            1,
            7,
            100,
            MIN_BLOCK - 1,
            MIN_BLOCK,
            MIN_BLOCK + 1,
            2 * MIN_BLOCK + 5,
        ] {
            let rho = autocorrelation(&x, max_lag).unwrap();
            let d = direct(&x, max_lag);
            assert_eq!(rho.len(), max_lag + 1);
            for (t, (a, b)) in rho.iter().zip(&d).enumerate() {
                assert!(
                    (a - b).abs() < 1e-12,
                    "max_lag {max_lag}, lag {t}: {a} vs {b}"
                );
            }
        }
    }

    #[test]
    fn fft_autocorrelation_matches_direct_sum() {
        for (n, seed) in [
            (1usize, 1),
            (2, 2),
            (3, 3),
            (17, 4),
            (1000, 5),
            (1024, 6),
            (4097, 7),
        ] {
            let x = if n == 1 { vec![1.0] } else { ar1(0.7, n, seed) };
            let max_lag = n - 1;
            match autocorrelation(&x, max_lag) {
                Ok(rho) => {
                    let d = direct(&x, max_lag);
                    assert_eq!(rho.len(), max_lag + 1);
                    assert_eq!(rho[0], 1.0);
                    for (t, (a, b)) in rho.iter().zip(&d).enumerate() {
                        assert!((a - b).abs() < 1e-12, "n = {n}, lag {t}: {a} vs {b}");
                    }
                }
                Err(e) => assert!(n == 1 && e.0.contains("constant"), "{e}"),
            }
        }
    }

    #[test]
    fn autocorrelation_rejects_bad_input() {
        assert!(autocorrelation(&[], 0).unwrap_err().0.contains("empty"));
        assert!(
            autocorrelation(&[1.0, f64::NAN], 0)
                .unwrap_err()
                .0
                .contains("x[1]")
        );
        assert!(
            autocorrelation(&[1.0, 2.0, 3.0], 3)
                .unwrap_err()
                .0
                .contains("max_lag")
        );
        assert!(autocorrelation(&[1.0, 2.0, 3.0], 2).is_ok());
    }

    #[test]
    fn iid_series_has_tau_near_one() {
        // n = 1e5: the Sokal window is ~5 lags, sd(τ̂) ≈ √(2·11/n) ≈ 0.015; the band 0.08 is
        // > 5 sd (false alarm < 1e-6).
        let mut rng = stream(31, 0);
        let x: Vec<f64> = (0..100_000).map(|_| uniform(&mut rng)).collect();
        let s = integrated_autocorrelation_time(&x).unwrap();
        assert!((s.tau - 1.0).abs() < 0.08, "{s:?}");
        assert!(s.converged && s.reliable());
        assert!(s.window <= 10, "{s:?}");
        let g = integrated_autocorrelation_time_geyer(&x).unwrap();
        assert!((g.tau - 1.0).abs() < 0.08, "{g:?}");
        let ess = effective_sample_size(&x).unwrap();
        assert!((ess / x.len() as f64 - 1.0).abs() < 0.09, "ess {ess}");
    }

    #[test]
    fn ar1_tau_matches_exact_value() {
        // φ = 0.9: τ = 19. With n = 1e6 the Sokal window is ≈ 95 and sd(τ̂)/τ ≈ √(2·191/n) ≈ 2 %
        // (measured over 40 seeds: 1.8 % for Sokal, 1.5 % for Geyer, no visible bias). The 8 %
        // band is > 4.5 sd for both (false alarm < 1e-5).
        let phi = 0.9;
        let exact = (1.0 + phi) / (1.0 - phi);
        let x = ar1(phi, 1_000_000, 2718);
        let s = integrated_autocorrelation_time(&x).unwrap();
        assert!(
            (s.tau / exact - 1.0).abs() < 0.08,
            "Sokal {s:?}, exact {exact}"
        );
        assert!(s.converged && s.reliable());
        let w = s.window as f64;
        assert!(w >= SOKAL_C * s.tau && w < SOKAL_C * s.tau + 5.0, "{s:?}");
        let g = integrated_autocorrelation_time_geyer(&x).unwrap();
        assert!(
            (g.tau / exact - 1.0).abs() < 0.08,
            "Geyer {g:?}, exact {exact}"
        );
        assert!(g.converged);

        // The first autocorrelations follow φ^t: sd of ρ̂(t) is below √(τ/n) ≈ 0.0044 (Bartlett),
        // so the band 0.02 is > 4.5 sd.
        let rho = autocorrelation(&x, 10).unwrap();
        for (t, r) in rho.iter().enumerate() {
            assert!((r - phi.powi(t as i32)).abs() < 0.02, "lag {t}: {r}");
        }
    }

    #[test]
    fn negatively_correlated_ar1() {
        // φ = -0.5: τ = 1/3, ESS = 3n. Sokal's window is then the minimum c = 5 lags, whose sum
        // is τ(5) = 1 + 2 Σ_{t=1}^{5} (-1/2)^t = 0.3125 (the dropped tail is the bias). Measured
        // sd at n = 1e5: 0.0075, so the 0.04 band around 0.3125 is 5.3 sd. Geyer's estimator
        // has no such truncation.
        let x = ar1(-0.5, 100_000, 8);
        let s = integrated_autocorrelation_time(&x).unwrap();
        assert!((s.tau - 0.3125).abs() < 0.04, "{s:?}");
        assert_eq!(s.window, 5);
        let g = integrated_autocorrelation_time_geyer(&x).unwrap();
        assert!((g.tau - 1.0 / 3.0).abs() < 0.04, "{g:?}");
        // A perfectly alternating series: the raw sum is ~0; the floor keeps ESS finite.
        let alt: Vec<f64> = (0..1000)
            .map(|t| if t % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let a = integrated_autocorrelation_time(&alt).unwrap();
        assert_eq!(a.tau, 1.0 / 3.0); // log10(1000) = 3
        let g = integrated_autocorrelation_time_geyer(&alt).unwrap();
        assert_eq!(g.tau, 1.0 / 3.0);
        assert!(effective_sample_size(&alt).unwrap().is_finite());
    }

    #[test]
    fn ess_agrees_with_batch_means() {
        // The meaning of τ: the variance of the mean of B steps is Var(x) τ / B for B ≫ τ.
        // For AR(1) with φ = 0.9 and B = 1000 the exact ratio B Var(mean_B) / Var(x) is
        // τ - 2φ(1 - φ^B) / (B (1 - φ)²) = 18.82. 1000 batches estimate it with relative sd
        // √(2/999) ≈ 4.5 % (measured over 40 seeds: ratio to Sokal's τ 0.993 ± 0.043); the 20 %
        // band is 4.5 sd (false alarm ~1e-5).
        let x = ar1(0.9, 1_000_000, 161);
        let b = 1000;
        let mean = x.iter().sum::<f64>() / x.len() as f64;
        let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / x.len() as f64;
        let batch: Vec<f64> = x
            .chunks(b)
            .map(|c| c.iter().sum::<f64>() / b as f64)
            .collect();
        let var_b =
            batch.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / (batch.len() - 1) as f64;
        let tau_batch = b as f64 * var_b / var;
        let iat = integrated_autocorrelation_time(&x).unwrap();
        assert!(
            (tau_batch / iat.tau - 1.0).abs() < 0.2,
            "batch {tau_batch} vs {iat:?}"
        );
        let ess = effective_sample_size(&x).unwrap();
        assert_eq!(ess, x.len() as f64 / iat.tau);
        assert_eq!(ess, iat.ess());
    }

    #[test]
    fn constant_series_is_an_error_not_nan() {
        let x = vec![0.25; 1000];
        for r in [
            autocorrelation(&x, 5).map(|_| ()),
            integrated_autocorrelation_time(&x).map(|_| ()),
            integrated_autocorrelation_time_geyer(&x).map(|_| ()),
            effective_sample_size(&x).map(|_| ()),
        ] {
            assert!(r.unwrap_err().0.contains("constant"));
        }
        // One move in the whole chain is not constant: a finite, large τ.
        let mut y = vec![0.0; 1000];
        y[500..].iter_mut().for_each(|v| *v = 1.0);
        let s = integrated_autocorrelation_time(&y).unwrap();
        assert!(s.tau.is_finite() && s.tau > 10.0 && !s.reliable(), "{s:?}");
    }

    #[test]
    fn long_series_is_fast() {
        // n = 1e6: all lags in one FFT pass. Generous bound (the machine is shared); typical
        // time is printed with --nocapture.
        let x = ar1(0.99, 1_000_000, 3);
        let t0 = std::time::Instant::now();
        let rho = autocorrelation(&x, 5000).unwrap();
        let s = integrated_autocorrelation_time(&x).unwrap();
        let dt = t0.elapsed().as_secs_f64();
        println!(
            "autocorrelation + Sokal tau on 1e6 samples: {dt:.3} s, tau = {}",
            s.tau
        );
        assert_eq!(rho.len(), 5001);
        assert!(dt < 2.0, "took {dt} s");
    }
}
