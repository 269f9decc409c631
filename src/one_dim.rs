//! Chapter 2: sampling f(x) = (x − 0.5)² on [0, 1].
//!
//! The exact pdf is 12 (x − 0.5)², whose CDF F(x) = 4 (x − 0.5)³ + 1/2 inverts in closed
//! form, so exact samples are available to test the chain against. The deck's two
//! mutations are [`Uniform`] (mutate₁: x' = ξ, an independence sampler with T = 1) and
//! [`Perturbation1D`] (mutate₂: x' = x + 0.1 (ξ − 0.5), a random walk with T = 1/0.1 on
//! |x' − x| < 0.05). A [`Strategy`] mixes them with a probability `p1` of mutate₁ and says
//! where the chain starts; [`run`] runs one chain into a weighted histogram and measures its
//! error against the exact pdf as it goes.

use crate::mcmc::chain::{Chain, ChainError, Mutation, MutationStats, Transition};
use crate::mcmc::recording::{Recorder, Recording};
use crate::rng::{self, Rng};
use crate::stats::StatsError;
use crate::stats::autocorr;
use crate::stats::gof;
use crate::stats::histogram::Histogram;

/// Why a chapter 2 chain cannot be built or measured.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum OneDimError {
    /// A parameter out of its range: the message names it and its value.
    #[error("{0}")]
    Invalid(String),
    /// The chain refused its mutations or its start.
    #[error(transparent)]
    Chain(#[from] ChainError),
    /// The histogram or a statistic of the run could not be computed.
    #[error(transparent)]
    Stats(#[from] StatsError),
}

// ANCHOR: target
/// The target f(x) = (x − 0.5)² on [0, 1], zero elsewhere.
#[inline]
pub fn f(x: &f64) -> f64 {
    if (0.0..=1.0).contains(x) {
        (x - 0.5) * (x - 0.5)
    } else {
        0.0
    }
}

/// ∫₀¹ f = 1/12.
pub const INTEGRAL: f64 = 1.0 / 12.0;

/// The exact pdf f / ∫ f = 12 (x − 0.5)².
pub fn pdf(x: f64) -> f64 {
    f(&x) / INTEGRAL
}
// ANCHOR_END: target

/// The exact CDF 4 (x − 0.5)³ + 1/2, clamped to [0, 1] outside the domain.
pub fn cdf(x: f64) -> f64 {
    if x <= 0.0 {
        0.0
    } else if x >= 1.0 {
        1.0
    } else {
        4.0 * (x - 0.5).powi(3) + 0.5
    }
}

/// An exact sample of the pdf by inversion of the CDF: x = 0.5 + cbrt((u − 1/2) / 4).
pub fn sample_exact(rng: &mut Rng) -> f64 {
    let u = rng::uniform(rng);
    (0.5 + ((u - 0.5) / 4.0).cbrt()).clamp(0.0, 1.0)
}

// ANCHOR: mutate1
/// mutate₁: x' = ξ, uniform on [0, 1]. T(x → x') = 1 for every x, so it is symmetric.
#[derive(Clone, Copy, Debug, Default)]
pub struct Uniform;

impl Uniform {
    /// T(x → y) = 1 on [0, 1].
    pub fn density(&self, _x: f64, y: f64) -> f64 {
        if (0.0..=1.0).contains(&y) { 1.0 } else { 0.0 }
    }
}

impl Mutation<f64> for Uniform {
    fn name(&self) -> &str {
        "mutate1"
    }

    #[inline]
    fn propose(&self, _x: &f64, y: &mut f64, rng: &mut Rng) -> Transition {
        *y = rng::uniform(rng);
        Transition::Symmetric
    }
}
// ANCHOR_END: mutate1

// ANCHOR: mutate2
/// mutate₂: x' = x + w (ξ − 0.5), with w = 0.1 in the deck. T(x → x') = 1/w when
/// |x' − x| < w/2, a function of |x' − x| alone, so it is symmetric. Proposals outside
/// [0, 1] have f = 0 and are rejected.
#[derive(Clone, Copy, Debug)]
pub struct Perturbation1D {
    /// The width w of the uniform step.
    pub width: f64,
}

impl Perturbation1D {
    /// A perturbation of width `width` (finite, > 0).
    pub fn new(width: f64) -> Result<Self, OneDimError> {
        if !(width.is_finite() && width > 0.0) {
            return Err(OneDimError::Invalid(format!(
                "perturbation width {width} must be finite and > 0"
            )));
        }
        Ok(Perturbation1D { width })
    }

    /// T(x → y) = 1/w if |y − x| < w/2, else 0.
    pub fn density(&self, x: f64, y: f64) -> f64 {
        if (y - x).abs() < 0.5 * self.width {
            1.0 / self.width
        } else {
            0.0
        }
    }
}

impl Mutation<f64> for Perturbation1D {
    fn name(&self) -> &str {
        "mutate2"
    }

    #[inline]
    fn propose(&self, x: &f64, y: &mut f64, rng: &mut Rng) -> Transition {
        *y = x + self.width * (rng::uniform(rng) - 0.5);
        Transition::Symmetric
    }
}
// ANCHOR_END: mutate2

/// Where a chain starts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Start {
    /// x0 uniform on [0, 1] (p = 1), weight f(x0) / p(x0): no start-up bias.
    Uniform,
    /// x0 uniform on [0, 0.5) (p = 2), weight f(x0) / p(x0): the chain starts left of the
    /// zero of f at 0.5.
    BelowHalf,
}

/// The target [`f`] as a type, so that a chain calls it directly (no function pointer).
#[derive(Clone, Copy, Debug, Default)]
pub struct Target1D;

impl crate::mcmc::chain::Target<f64> for Target1D {
    #[inline]
    fn f(&self, x: &f64) -> f64 {
        f(x)
    }
}

/// Either of the chapter's two mutations: a mix of them dispatches with a `match` rather
/// than through a pointer, so the compiler can inline both into the chain's step.
#[derive(Clone, Copy, Debug)]
pub enum Mutation1D {
    /// mutate₁.
    Uniform(Uniform),
    /// mutate₂.
    Perturbation(Perturbation1D),
}

impl Mutation<f64> for Mutation1D {
    fn name(&self) -> &str {
        match self {
            Mutation1D::Uniform(m) => m.name(),
            Mutation1D::Perturbation(m) => m.name(),
        }
    }

    #[inline]
    fn propose(&self, x: &f64, y: &mut f64, rng: &mut Rng) -> Transition {
        match self {
            Mutation1D::Uniform(m) => m.propose(x, y, rng),
            Mutation1D::Perturbation(m) => m.propose(x, y, rng),
        }
    }
}

/// The chain of this chapter: states in [0, 1], the target [`f`], the two mutations.
pub type Chain1D = Chain<f64, Target1D, Mutation1D>;

/// A mix of the two mutations and a start.
#[derive(Clone, Debug)]
pub struct Strategy {
    /// A short name for tables, files and figures.
    pub name: String,
    /// The probability of choosing mutate₁ at each step (mutate₂ otherwise).
    pub p1: f64,
    /// The width of mutate₂.
    pub width: f64,
    /// Where the chain starts.
    pub start: Start,
}

impl Strategy {
    /// mutate₁ alone.
    pub fn mutate1() -> Self {
        Strategy {
            name: "mutate1".into(),
            p1: 1.0,
            width: 0.1,
            start: Start::Uniform,
        }
    }

    /// The deck's mix: mutate₁ with probability `p1`, mutate₂ otherwise.
    pub fn mix(p1: f64, width: f64) -> Self {
        Strategy {
            name: format!("mix {:.0}/{:.0}", 100.0 * p1, 100.0 * (1.0 - p1)),
            p1,
            width,
            start: Start::Uniform,
        }
    }

    /// mutate₂ alone, started below 0.5: the ergodicity lesson.
    pub fn mutate2_from_below(width: f64) -> Self {
        Strategy {
            name: "mutate2 only".into(),
            p1: 0.0,
            width,
            start: Start::BelowHalf,
        }
    }

    /// A file-name friendly form of the name.
    pub fn slug(&self) -> String {
        self.name
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
            .collect::<String>()
            .replace("__", "_")
    }

    /// The chain for this strategy, started as [`Strategy::start`] says.
    pub fn chain(&self, recording: Recording, rng: Rng) -> Result<Chain1D, OneDimError> {
        if !(0.0..=1.0).contains(&self.p1) {
            return Err(OneDimError::Invalid(format!(
                "P(mutate1) = {} is not in [0, 1]",
                self.p1
            )));
        }
        let mut muts = Vec::new();
        if self.p1 > 0.0 {
            muts.push((self.p1, Mutation1D::Uniform(Uniform)));
        }
        if self.p1 < 1.0 {
            let m = Perturbation1D::new(self.width)?;
            muts.push((1.0 - self.p1, Mutation1D::Perturbation(m)));
        }
        let mut c = Chain::new(Target1D, muts, 0.5, rng)?;
        c.set_recording(recording);
        // ANCHOR: start
        match self.start {
            Start::Uniform => c.start_from_pdf(rng::uniform, |_| 1.0),
            Start::BelowHalf => c.start_from_pdf(|r| 0.5 * rng::uniform(r), |_| 2.0),
        }?;
        // ANCHOR_END: start
        Ok(c)
    }
}

impl Recorder<f64> for Histogram {
    #[inline]
    fn record(&mut self, x: &f64, w: f64) {
        self.add(*x, w);
    }
}

/// The error of a histogram against the exact pdf at one moment of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Checkpoint {
    /// Mutations so far.
    pub steps: u64,
    /// Seconds since the chain started.
    pub seconds: f64,
    /// Total-variation distance between the histogram's bin probabilities and the exact ones.
    pub tv: f64,
    /// The chi-square divergence Σ (p̂ − p)² / p over bins (0 for a perfect histogram).
    pub chi_square_divergence: f64,
}

/// The result of one chain.
pub struct RunResult {
    /// The weighted histogram of all recorded samples.
    pub histogram: Histogram,
    /// Errors at the requested checkpoints.
    pub checkpoints: Vec<Checkpoint>,
    /// Per-mutation counts.
    pub stats: Vec<MutationStats>,
    /// The chain's first `trace_len` states x_1, x_2, ... (its trace).
    pub trace: Vec<f64>,
    /// Integrated autocorrelation time of x along the chain (from the first `trace_len` steps).
    pub tau: f64,
    /// Effective sample size: steps / tau.
    pub ess: f64,
    /// The fraction of recorded weight above x = 0.5.
    pub fraction_above_half: f64,
    /// Total variation between the final histogram and the exact pdf.
    pub tv: f64,
    /// Pearson's chi-square test of the final histogram against the exact pdf, with the
    /// counts scaled to the effective sample size (a chain's samples are correlated, so its
    /// raw count would overstate the evidence). `None` when the ESS is too small for the
    /// test (fewer than two pooled groups).
    pub chi_square: Option<gof::ChiSquare>,
    /// Seconds for the whole run.
    pub seconds: f64,
}

impl RunResult {
    /// Accepted over proposed, all mutations together.
    pub fn acceptance_rate(&self) -> f64 {
        let (acc, prop) = self
            .stats
            .iter()
            .fold((0, 0), |(a, p), s| (a + s.accepted, p + s.proposals));
        if prop == 0 {
            0.0
        } else {
            acc as f64 / prop as f64
        }
    }
}

/// Settings of [`run`].
#[derive(Clone, Debug)]
pub struct RunConfig {
    /// Mutations in total.
    pub steps: u64,
    /// Histogram bins over [0, 1].
    pub bins: usize,
    /// Plain or expected values.
    pub recording: Recording,
    /// Step counts (ascending) at which to measure the error.
    pub checkpoints: Vec<u64>,
    /// How many states of the trajectory to keep for the autocorrelation time.
    pub trace_len: usize,
}

/// Chi-square divergence of estimated from exact bin probabilities.
fn chi_square_divergence(est: &[f64], exact: &[f64]) -> f64 {
    est.iter()
        .zip(exact)
        .filter(|(_, q)| **q > 0.0)
        .map(|(p, q)| (p - q) * (p - q) / q)
        .sum()
}

// ANCHOR: run
/// Runs one chain of `strategy` and measures its histogram against the exact pdf.
pub fn run(strategy: &Strategy, cfg: &RunConfig, rng: Rng) -> Result<RunResult, OneDimError> {
    let mut chain = strategy.chain(cfg.recording, rng)?;
    let mut hist = Histogram::new(0.0, 1.0, cfg.bins)?;
    let exact = hist.bin_probabilities(cdf);
    let mut trace = Vec::with_capacity(cfg.trace_len.min(cfg.steps as usize));
    let mut checkpoints = Vec::with_capacity(cfg.checkpoints.len());
    let mut next = cfg
        .checkpoints
        .iter()
        .copied()
        .filter(|&c| c <= cfg.steps)
        .peekable();
    let start = std::time::Instant::now();
    let mut done = 0u64;
    while done < cfg.steps {
        // Run to the next checkpoint (or the end), keeping the first trace_len states
        let until = next.peek().copied().unwrap_or(cfg.steps);
        while done < until {
            chain.step(&mut hist);
            if trace.len() < cfg.trace_len {
                trace.push(*chain.state());
            }
            done += 1;
        }
        if next.peek() == Some(&done) {
            next.next();
            let est = hist.probabilities();
            checkpoints.push(Checkpoint {
                steps: done,
                seconds: start.elapsed().as_secs_f64(),
                tv: gof::total_variation(&est, &exact)?,
                chi_square_divergence: chi_square_divergence(&est, &exact),
            });
        }
    }
    let seconds = start.elapsed().as_secs_f64();
    // A constant trace means the chain never moved: it is worth one sample
    let tau = match autocorr::integrated_autocorrelation_time(&trace) {
        Ok(iat) => iat.tau.max(1.0),
        Err(_) => trace.len().max(1) as f64,
    };
    let ess = cfg.steps as f64 / tau;
    let est = hist.probabilities();
    let tv = gof::total_variation(&est, &exact)?;
    let counts: Vec<f64> = est.iter().map(|p| p * ess).collect();
    let chi_square = gof::chi_square(&counts, &exact, ess).ok();
    let above: f64 = (0..hist.bins())
        .filter(|&i| hist.bin_edges(i).0 >= 0.5)
        .map(|i| hist.bin_weight(i))
        .sum();
    let total = hist.total_weight();
    Ok(RunResult {
        fraction_above_half: if total > 0.0 { above / total } else { 0.0 },
        histogram: hist,
        checkpoints,
        stats: chain.stats().to_vec(),
        trace,
        tau,
        ess,
        tv,
        chi_square,
        seconds,
    })
}
// ANCHOR_END: run

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pdf_cdf_and_inverse_agree() {
        assert!((cdf(0.0)).abs() < 1e-15 && (cdf(1.0) - 1.0).abs() < 1e-15);
        assert!((cdf(0.5) - 0.5).abs() < 1e-15);
        // dF/dx = pdf at a few points (central differences)
        for x in [0.1, 0.3, 0.7, 0.95] {
            let h = 1e-6;
            let d = (cdf(x + h) - cdf(x - h)) / (2.0 * h);
            assert!((d - pdf(x)).abs() < 1e-6, "{x}: {d} vs {}", pdf(x));
        }
        // The inverse: F(F^-1(u)) = u
        for u in [0.0, 0.01, 0.25, 0.5, 0.75, 0.999] {
            let x = 0.5 + ((u - 0.5) / 4.0f64).cbrt();
            assert!((cdf(x) - u).abs() < 1e-12, "{u}");
        }
        assert_eq!(f(&-0.1), 0.0);
        assert_eq!(f(&1.1), 0.0);
        assert_eq!(f(&1.0), 0.25);
    }

    #[test]
    fn perturbation_rejects_bad_widths() {
        for w in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(Perturbation1D::new(w).is_err(), "{w}");
        }
    }

    #[test]
    fn strategies_build_chains_with_the_right_mutations() {
        let c = Strategy::mix(0.1, 0.1)
            .chain(Recording::Plain, rng::stream(0, 0))
            .unwrap();
        let names: Vec<_> = c.stats().iter().map(|s| s.name.as_str()).collect();
        assert_eq!(names, ["mutate1", "mutate2"]);
        let c = Strategy::mutate2_from_below(0.1)
            .chain(Recording::Plain, rng::stream(0, 0))
            .unwrap();
        assert_eq!(c.stats().len(), 1);
        assert!(*c.state() < 0.5);
        // weight f(x0) / p(x0) with p = 2 on [0, 0.5)
        let x0 = *c.state();
        assert!((c.weight() - f(&x0) / 2.0).abs() < 1e-15);
        assert!(
            Strategy::mix(1.5, 0.1)
                .chain(Recording::Plain, rng::stream(0, 0))
                .is_err()
        );
    }
}
