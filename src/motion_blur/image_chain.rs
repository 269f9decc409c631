//! Metropolis sampling of an image, chapter 3's estimator: chains over x = (u, v, t) in
//! Ω = [0, w] × [0, h] × [0, 1] with target f = lum(L), each sample adding L / f through the
//! pixel filter and the image scaled by b / N, with b from stratified samples that also
//! seed the chains; chains grouped and merged in a fixed order, so an image depends on the
//! seed and never on the number of threads. Book: chapter 3, *The image contribution
//! function* to *Recording, filters and parallel chains*.

use std::cell::Cell;

use rayon::prelude::*;

use crate::film::{Film, FilmError, Rgb, luminance};
use crate::mcmc::chain::{Chain, ChainError, Mutation, MutationStats, Target, Transition};
use crate::mcmc::recording::{Recorder, Recording};
use crate::rng::{self, Rng};
use crate::stats::sum::CompensatedSum;

/// Why an image chain cannot run: a parameter out of its range or an image without light
/// (the message names it), or an error of the chain or the film beneath.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ImageChainError {
    /// A parameter or an image the chain cannot use.
    #[error("{0}")]
    Invalid(String),
    /// The chain refused its mutations or its start.
    #[error(transparent)]
    Chain(#[from] ChainError),
    /// A film could not be made or merged.
    #[error(transparent)]
    Film(#[from] FilmError),
}

/// A radiance function over the image plane and the shutter interval.
pub trait ImageFunction: Sync {
    /// Image width in pixels (u runs over [0, width]).
    fn width(&self) -> usize;
    /// Image height in pixels (v runs over [0, height]).
    fn height(&self) -> usize;
    /// L(u, v, t): deterministic, finite, zero outside Ω.
    fn radiance(&self, u: f64, v: f64, t: f64) -> Rgb;
}

/// A point of Ω with what the target found there.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ImageSample {
    /// Horizontal image position in pixels.
    pub u: f64,
    /// Vertical image position in pixels (down).
    pub v: f64,
    /// Shutter time in [0, 1].
    pub t: f64,
    /// L(u, v, t), filled in by the target.
    pub rgb: Rgb,
    /// f = luminance of `rgb`, filled in by the target.
    pub f: f64,
}

/// The chain's target: the luminance of L, zero outside Ω, caching L in the sample.
pub struct ImageTarget<'a, L: ImageFunction> {
    image: &'a L,
    w: f64,
    h: f64,
}

impl<'a, L: ImageFunction> ImageTarget<'a, L> {
    /// The target of `image`.
    pub fn new(image: &'a L) -> Self {
        ImageTarget {
            image,
            w: image.width() as f64,
            h: image.height() as f64,
        }
    }

    /// Whether (u, v, t) lies in Ω (borders included).
    pub fn contains(&self, x: &ImageSample) -> bool {
        (0.0..=self.w).contains(&x.u) && (0.0..=self.h).contains(&x.v) && (0.0..=1.0).contains(&x.t)
    }
}

impl<L: ImageFunction> Target<ImageSample> for ImageTarget<'_, L> {
    fn f(&self, x: &ImageSample) -> f64 {
        if self.contains(x) {
            luminance(self.image.radiance(x.u, x.v, x.t))
        } else {
            0.0
        }
    }

    // ANCHOR: eval
    fn eval(&self, x: &mut ImageSample) -> f64 {
        // Outside Ω, L = 0 and the proposal will be rejected
        x.rgb = if self.contains(x) {
            self.image.radiance(x.u, x.v, x.t)
        } else {
            [0.0; 3]
        };
        x.f = luminance(x.rgb);
        x.f
    }
    // ANCHOR_END: eval
}

// ANCHOR: mutations
/// A completely new point, uniform over Ω: T(x → y) = 1 / |Ω| for every x, so symmetric.
#[derive(Clone, Copy, Debug)]
pub struct NewSample {
    /// Image width in pixels.
    pub width: f64,
    /// Image height in pixels.
    pub height: f64,
}

/// A small step from the current point: a random offset (du, dv, dt) whose density is a
/// function of the offset alone, so that T(x → y) = T(y → x). Proposals that leave Ω have
/// f = 0 and are rejected (clamping them onto the border instead would pile density there
/// and break the symmetry). Chapter 3 uses [`UniformPerturbation`]; chapter 4 plugs in its
/// exponentially distributed sizes.
pub trait ImagePerturbation: Copy + Send + Sync {
    /// The name the chain's statistics report.
    fn name(&self) -> &str;
    /// A random offset (du, dv, dt) to add to the current point.
    fn sample_offset(&self, rng: &mut Rng) -> (f64, f64, f64);
}

/// Perturb u and v uniformly by up to ±`du` pixels and t by up to ±`dt`: the proposal
/// density is constant on a box centred on x.
#[derive(Clone, Copy, Debug)]
pub struct UniformPerturbation {
    /// Largest change of u and of v, in pixels.
    pub du: f64,
    /// Largest change of t.
    pub dt: f64,
}
// ANCHOR_END: mutations

impl UniformPerturbation {
    /// A perturbation of ±`du` pixels and ±`dt` in time; both finite and > 0.
    pub fn new(du: f64, dt: f64) -> Result<Self, ImageChainError> {
        if !(du.is_finite() && du > 0.0) {
            return Err(ImageChainError::Invalid(format!(
                "perturbation size {du} pixels must be finite and > 0"
            )));
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ImageChainError::Invalid(format!(
                "perturbation time size {dt} must be finite and > 0"
            )));
        }
        Ok(UniformPerturbation { du, dt })
    }

    /// T(x → y): 1 / (2du · 2du · 2dt) inside the box, else 0.
    pub fn density(&self, x: &ImageSample, y: &ImageSample) -> f64 {
        let inside = (y.u - x.u).abs() < self.du
            && (y.v - x.v).abs() < self.du
            && (y.t - x.t).abs() < self.dt;
        if inside {
            1.0 / (8.0 * self.du * self.du * self.dt)
        } else {
            0.0
        }
    }
}

impl ImagePerturbation for UniformPerturbation {
    fn name(&self) -> &str {
        "perturbation"
    }

    #[inline(always)]
    fn sample_offset(&self, rng: &mut Rng) -> (f64, f64, f64) {
        let du = self.du * (2.0 * rng::uniform(rng) - 1.0);
        let dv = self.du * (2.0 * rng::uniform(rng) - 1.0);
        let dt = self.dt * (2.0 * rng::uniform(rng) - 1.0);
        (du, dv, dt)
    }
}

/// The two mutations of a Metropolis image: a new point, or the perturbation `P`.
#[derive(Clone, Copy, Debug)]
pub enum ImageMutation<P = UniformPerturbation> {
    /// A new (u, v, t).
    New(NewSample),
    /// A small step.
    Perturb(P),
}

impl<P: ImagePerturbation> Mutation<ImageSample> for ImageMutation<P> {
    fn name(&self) -> &str {
        match self {
            ImageMutation::New(_) => "new sample",
            ImageMutation::Perturb(m) => m.name(),
        }
    }

    #[inline(always)]
    // ANCHOR: propose
    fn propose(&self, x: &ImageSample, y: &mut ImageSample, rng: &mut Rng) -> Transition {
        match self {
            ImageMutation::New(m) => {
                y.u = m.width * rng::uniform(rng);
                y.v = m.height * rng::uniform(rng);
                y.t = rng::uniform(rng);
            }
            ImageMutation::Perturb(m) => {
                // T depends on y - x alone: symmetric
                let (du, dv, dt) = m.sample_offset(rng);
                y.u = x.u + du;
                y.v = x.v + dv;
                y.t = x.t + dt;
            }
        }
        Transition::Symmetric
    }
    // ANCHOR_END: propose
}

/// The pixel reconstruction filter h_j.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Filter {
    /// One pixel, weight one.
    Box,
    /// A tent of radius one pixel, centred on the pixel centre (spreads over 2 × 2 pixels).
    Tent,
}

/// Adds `rgb · w` to the film at (u, v) through the filter.
#[inline(always)]
fn splat(film: &mut Film, filter: Filter, u: f64, v: f64, rgb: Rgb, w: f64) {
    match filter {
        Filter::Box => {
            film.splat(u, v, rgb, w);
        }
        Filter::Tent => splat_tent(film, u, v, rgb, w),
    }
}

/// The tent filter's splat (kept out of line, so that the box filter's stays small).
#[inline(never)]
fn splat_tent(film: &mut Film, u: f64, v: f64, rgb: Rgb, w: f64) {
    // The four pixel centres around (u, v), each weighted by the tent (1-|dx|)(1-|dy|)
    let (cx, cy) = (u - 0.5, v - 0.5);
    let (x0, y0) = (cx.floor(), cy.floor());
    let (fx, fy) = (cx - x0, cy - y0);
    for (px, wx) in [(x0, 1.0 - fx), (x0 + 1.0, fx)] {
        for (py, wy) in [(y0, 1.0 - fy), (y0 + 1.0, fy)] {
            if px >= 0.0 && py >= 0.0 {
                let _ = film.add(px as usize, py as usize, rgb, w * wx * wy);
            }
        }
    }
}

/// Records samples into a film: colour L / f, times the chain's weight.
struct FilmRecorder {
    film: Film,
    filter: Filter,
}

impl Recorder<ImageSample> for FilmRecorder {
    #[inline(always)]
    fn record(&mut self, x: &ImageSample, w: f64) {
        // ANCHOR: record
        if x.f > 0.0 && w != 0.0 {
            // The colour L / f, times the weight: one division
            splat(&mut self.film, self.filter, x.u, x.v, x.rgb, w / x.f);
        }
        // ANCHOR_END: record
    }
}

/// The estimate of b = ∫_Ω f from stratified samples.
#[derive(Clone, Debug)]
pub struct ImageBootstrap {
    /// The estimate of b.
    pub b: f64,
    /// Its standard error (computed as for independent samples: an upper bound for
    /// Latin-hypercube samples of a function that is additive, a close one otherwise).
    pub std_error: f64,
    /// The samples, with their f, to start chains from.
    pub samples: Vec<ImageSample>,
    /// Running sums of f over the samples, for drawing starts in proportion to f.
    cdf: Vec<f64>,
}

/// A random permutation of 0..n (Fisher–Yates).
fn permutation(n: usize, rng: &mut Rng) -> Vec<usize> {
    let mut p: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = ((i + 1) as f64 * rng::uniform(rng)) as usize;
        p.swap(i, j.min(i));
    }
    p
}

// ANCHOR: estimate_b
/// Estimates b = ∫_Ω f with `n` Latin-hypercube samples: u, v and t are each stratified
/// into n strata, paired by random permutations.
pub fn estimate_b<L: ImageFunction>(
    image: &L,
    n: usize,
    seed: u64,
) -> Result<ImageBootstrap, ImageChainError> {
    if n < 2 {
        return Err(ImageChainError::Invalid(format!(
            "{n} samples cannot estimate b (need at least 2)"
        )));
    }
    let target = ImageTarget::new(image);
    let mut rng = rng::stream(seed, u64::MAX);
    let (pv, pt) = (permutation(n, &mut rng), permutation(n, &mut rng));
    let (w, h) = (image.width() as f64, image.height() as f64);
    let volume = w * h;
    let mut samples = Vec::with_capacity(n);
    let (mut s, mut s2) = (CompensatedSum::ZERO, CompensatedSum::ZERO);
    let mut cdf = Vec::with_capacity(n);
    for i in 0..n {
        let mut x = ImageSample {
            u: w * (i as f64 + rng::uniform(&mut rng)) / n as f64,
            v: h * (pv[i] as f64 + rng::uniform(&mut rng)) / n as f64,
            t: (pt[i] as f64 + rng::uniform(&mut rng)) / n as f64,
            ..Default::default()
        };
        let f = target.eval(&mut x);
        if !f.is_finite() || f < 0.0 {
            return Err(ImageChainError::Invalid(format!(
                "L({}, {}, {}) has luminance {f}",
                x.u, x.v, x.t
            )));
        }
        s.add(f * volume);
        s2.add(f * volume * f * volume);
        cdf.push(s.value());
        samples.push(x);
    }
    let b = s.value() / n as f64;
    let var = (s2.value() / n as f64 - b * b).max(0.0) / (n - 1) as f64;
    if b <= 0.0 {
        return Err(ImageChainError::Invalid(format!(
            "the image is black at all {n} samples (b = 0): no light reaches the camera, \
             so there is nothing for the chain to sample"
        )));
    }
    Ok(ImageBootstrap {
        b,
        std_error: var.sqrt(),
        samples,
        cdf,
    })
}
// ANCHOR_END: estimate_b

impl ImageBootstrap {
    /// A sample drawn in proportion to its f.
    pub fn draw(&self, rng: &mut Rng) -> ImageSample {
        let total = *self.cdf.last().expect("at least two samples");
        let u = rng::uniform(rng) * total;
        let i = self
            .cdf
            .partition_point(|&c| c <= u)
            .min(self.samples.len() - 1);
        self.samples[i]
    }
}

/// Settings of a Metropolis render, with the perturbation `P` it mixes with new samples.
#[derive(Clone, Debug)]
pub struct MetropolisConfig<P = UniformPerturbation> {
    /// Samples used to estimate b (counted in the budget).
    pub bootstrap: usize,
    /// Independent chains.
    pub chains: usize,
    /// Mutations per chain.
    pub mutations: u64,
    /// Probability of the new-sample mutation (the perturbation otherwise).
    pub p_new: f64,
    /// The perturbation.
    pub perturbation: P,
    /// Expected values (default) or plain recording.
    pub recording: Recording,
    /// The reconstruction filter.
    pub filter: Filter,
    /// Seed of all streams.
    pub seed: u64,
}

/// What a render records about its chains, to see how the perturbation behaves.
#[derive(Clone, Debug, PartialEq)]
pub struct DiagnosticsConfig {
    /// Smallest (u, v) step length of the log-spaced bins, in pixels (> 0).
    pub size_lo: f64,
    /// Largest (u, v) step length of the bins, in pixels.
    pub size_hi: f64,
    /// Number of bins.
    pub size_bins: usize,
    /// The region [u0, u1) × [v0, v1) whose indicator is traced along the first chain.
    pub region: [f64; 4],
    /// The most steps of the first chain traced.
    pub trace_len: usize,
}

/// What was recorded about the chains: proposals and acceptances of the perturbation by the
/// length of its (u, v) step (all chains), and a trace of the first chain.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ChainDiagnostics {
    /// The `size_bins + 1` bin edges, log-spaced from `size_lo` to `size_hi`.
    pub size_edges: Vec<f64>,
    /// Perturbation proposals per bin of the step length |(du, dv)|.
    pub proposed: Vec<u64>,
    /// Of those, the accepted ones.
    pub accepted: Vec<u64>,
    /// Perturbation proposals whose step length fell outside the bins.
    pub outside: u64,
    /// Along the first chain, one value per step: 1 if the state after the step lies in the
    /// region, else 0.
    pub trace: Vec<f64>,
}

impl ChainDiagnostics {
    /// Empty bins of `d`, with room for a trace of `trace` values.
    fn new(d: &DiagnosticsConfig, trace: usize) -> Self {
        let (a, b) = (d.size_lo.ln(), d.size_hi.ln());
        ChainDiagnostics {
            size_edges: (0..=d.size_bins)
                .map(|i| (a + (b - a) * i as f64 / d.size_bins as f64).exp())
                .collect(),
            proposed: vec![0; d.size_bins],
            accepted: vec![0; d.size_bins],
            outside: 0,
            trace: Vec::with_capacity(trace),
        }
    }

    /// Counts one perturbation proposal of step length `r`.
    #[inline]
    fn add(&mut self, r: f64, accepted: bool) {
        let n = self.proposed.len();
        let (lo, hi) = (self.size_edges[0], self.size_edges[n]);
        if !(r >= lo && r < hi) {
            self.outside += 1;
            return;
        }
        let i = (((r / lo).ln() / (hi / lo).ln() * n as f64) as usize).min(n - 1);
        self.proposed[i] += 1;
        self.accepted[i] += accepted as u64;
    }

    /// Adds another group's counts (the trace is kept from whichever has one).
    fn merge(&mut self, other: ChainDiagnostics) {
        self.proposed
            .iter_mut()
            .zip(&other.proposed)
            .for_each(|(a, b)| *a += b);
        self.accepted
            .iter_mut()
            .zip(&other.accepted)
            .for_each(|(a, b)| *a += b);
        self.outside += other.outside;
        if self.trace.is_empty() {
            self.trace = other.trace;
        }
    }
}

/// A mutation that leaves the length of its last (u, v) step in a cell, for the diagnostics.
struct Traced<'c, P> {
    mutation: ImageMutation<P>,
    last: &'c Cell<f64>,
}

impl<P: ImagePerturbation> Mutation<ImageSample> for Traced<'_, P> {
    fn name(&self) -> &str {
        self.mutation.name()
    }
    #[inline]
    fn propose(&self, x: &ImageSample, y: &mut ImageSample, rng: &mut Rng) -> Transition {
        let t = self.mutation.propose(x, y, rng);
        self.last.set((y.u - x.u).hypot(y.v - x.v));
        t
    }
}

/// How one chain of a render with diagnostics runs: the perturbation's step lengths binned,
/// the first chain's region indicator traced.
struct TracedChain<'m, P> {
    mutations: &'m [(f64, ImageMutation<P>)],
    perturb_index: Option<usize>,
    region: [f64; 4],
    trace_cap: usize,
}

impl<P: ImagePerturbation> TracedChain<'_, P> {
    /// Runs `cfg.mutations` steps into `rec` and `diag`; returns the chain's statistics.
    #[allow(clippy::too_many_arguments)]
    fn run<L: ImageFunction>(
        &self,
        target: ImageTarget<'_, L>,
        x0: ImageSample,
        rng: Rng,
        cfg: &MetropolisConfig<P>,
        rec: &mut FilmRecorder,
        diag: &mut ChainDiagnostics,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<Vec<MutationStats>, ImageChainError> {
        let last = Cell::new(0.0);
        let traced = self
            .mutations
            .iter()
            .map(|&(p, mutation)| {
                (
                    p,
                    Traced {
                        mutation,
                        last: &last,
                    },
                )
            })
            .collect();
        let mut c = Chain::new(target, traced, x0, rng)?;
        c.set_recording(cfg.recording);
        let [u0, u1, v0, v1] = self.region;
        let chunk = 10_000;
        let mut done = 0;
        while done < cfg.mutations {
            let n = chunk.min(cfg.mutations - done);
            for _ in 0..n {
                // ANCHOR: diagnostics
                let s = c.step(rec);
                if Some(s.mutation) == self.perturb_index {
                    diag.add(last.get(), s.accepted);
                }
                // Within the capacity reserved up front: no allocation here
                if diag.trace.len() < self.trace_cap {
                    let x = c.state();
                    let inside = (u0..u1).contains(&x.u) && (v0..v1).contains(&x.v);
                    diag.trace.push(inside as u8 as f64);
                }
                // ANCHOR_END: diagnostics
            }
            progress(n);
            done += n;
        }
        Ok(c.stats().to_vec())
    }
}

/// Adds one chain's statistics to a group's.
fn merge_stats(stats: &mut Vec<MutationStats>, chain: &[MutationStats]) {
    if stats.is_empty() {
        *stats = chain.to_vec();
    } else {
        stats.iter_mut().zip(chain).for_each(|(a, b)| a.merge(b));
    }
}

/// A Metropolis image and what was measured making it.
pub struct MetropolisImage {
    /// The image estimate I_j.
    pub film: Film,
    /// The estimate of b and its standard error.
    pub b: f64,
    /// Standard error of b.
    pub b_std_error: f64,
    /// Per-mutation statistics summed over all chains.
    pub stats: Vec<MutationStats>,
    /// Samples of L in all: bootstrap plus mutations.
    pub samples: u64,
    /// What was recorded about the chains, if the config asked for it.
    pub diagnostics: Option<ChainDiagnostics>,
}

/// Chains are merged in this many fixed groups, whatever the number of threads.
const GROUPS: usize = 16;

/// Renders `image` with Metropolis sampling.
pub fn render_metropolis<L: ImageFunction, P: ImagePerturbation>(
    image: &L,
    cfg: &MetropolisConfig<P>,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<MetropolisImage, ImageChainError> {
    render_metropolis_with(image, cfg, None, progress)
}

// ANCHOR: render
/// Renders `image` with Metropolis sampling, recording `diagnostics` if given.
pub fn render_metropolis_with<L: ImageFunction, P: ImagePerturbation>(
    image: &L,
    cfg: &MetropolisConfig<P>,
    diagnostics: Option<&DiagnosticsConfig>,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<MetropolisImage, ImageChainError> {
    if !(0.0..=1.0).contains(&cfg.p_new) {
        return Err(ImageChainError::Invalid(format!(
            "P(new sample) = {} is not in [0, 1]",
            cfg.p_new
        )));
    }
    if cfg.chains == 0 {
        return Err(ImageChainError::Invalid(
            "at least one chain is needed".into(),
        ));
    }
    // Estimate b by standard Monte Carlo
    let boot = estimate_b(image, cfg.bootstrap, cfg.seed)?;
    let (w, h) = (image.width(), image.height());
    let new = ImageMutation::New(NewSample {
        width: w as f64,
        height: h as f64,
    });
    let perturb = ImageMutation::Perturb(cfg.perturbation);
    let mut mutations = Vec::new();
    if cfg.p_new > 0.0 {
        mutations.push((cfg.p_new, new));
    }
    if cfg.p_new < 1.0 {
        mutations.push((1.0 - cfg.p_new, perturb));
    }
    // The index of the perturbation among the mutations, if it is used
    let perturb_index = (cfg.p_new < 1.0).then(|| mutations.len() - 1);
    if let Some(d) = diagnostics
        && !(d.size_lo > 0.0 && d.size_lo < d.size_hi && d.size_hi.is_finite() && d.size_bins > 0)
    {
        return Err(ImageChainError::Invalid(format!(
            "diagnostics: step-length bins [{}, {}] px ({} bins) need 0 < low < high < ∞ \
             and one bin or more",
            d.size_lo, d.size_hi, d.size_bins
        )));
    }
    let chunk = 10_000;
    // Run the chains in fixed groups: group g fills its own film with chains g, g + groups,
    // g + 2 groups, ... in that order
    let groups = GROUPS.min(cfg.chains);
    type GroupResult = (Vec<MutationStats>, Option<ChainDiagnostics>);
    let run_group = |g: usize, rec: &mut FilmRecorder| -> Result<GroupResult, ImageChainError> {
        let mut stats: Vec<MutationStats> = Vec::new();
        // The first chain (k = 0) is in group 0: only it is traced
        let trace_len = |d: &DiagnosticsConfig| {
            if g == 0 {
                d.trace_len.min(cfg.mutations as usize)
            } else {
                0
            }
        };
        let mut diag = diagnostics.map(|d| ChainDiagnostics::new(d, trace_len(d)));
        for k in (g..cfg.chains).step_by(groups) {
            let mut rng = rng::stream(cfg.seed, k as u64);
            // Start in proportion to f among the bootstrap samples: no start-up bias
            let x0 = boot.draw(&mut rng);
            let target = ImageTarget::new(image);
            let (Some(diag), Some(d)) = (diag.as_mut(), diagnostics) else {
                let mut c = Chain::new(target, mutations.clone(), x0, rng)?;
                c.set_recording(cfg.recording);
                let mut done = 0;
                while done < cfg.mutations {
                    let n = chunk.min(cfg.mutations - done);
                    c.run(n, rec);
                    progress(n);
                    done += n;
                }
                merge_stats(&mut stats, c.stats());
                continue;
            };
            // With diagnostics: step by step, reading each proposal's step length
            let trace_cap = if k == 0 { trace_len(d) } else { 0 };
            let chain = TracedChain {
                mutations: &mutations,
                perturb_index,
                region: d.region,
                trace_cap,
            };
            let s = chain.run(target, x0, rng, cfg, rec, diag, progress)?;
            merge_stats(&mut stats, &s);
        }
        Ok((stats, diag))
    };
    // Waves of as many groups as there are threads run in parallel; their films are merged
    // in group order, cleared, and reused by the next wave (fresh 1.8 MB films for all 16
    // groups cost the system more than the chains of a small render). The order of every
    // addition is the same whatever the number of threads.
    let threads = rayon::current_num_threads().clamp(1, groups);
    let mut recorders = (0..threads)
        .map(|_| {
            Film::new(w, h).map(|film| FilmRecorder {
                film,
                filter: cfg.filter,
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut film = Film::new(w, h)?;
    let mut stats: Vec<MutationStats> = Vec::new();
    let mut traced: Option<ChainDiagnostics> = None;
    for wave in (0..groups).step_by(threads) {
        let results: Vec<Result<GroupResult, ImageChainError>> = recorders
            .par_iter_mut()
            .zip(wave..(wave + threads).min(groups))
            .map(|(rec, g)| run_group(g, rec))
            .collect();
        // Merge in group order
        for (rec, r) in recorders.iter_mut().zip(results) {
            let (s, d) = r?;
            film.merge(&rec.film)?;
            rec.film.clear();
            merge_stats(&mut stats, &s);
            if let Some(d) = d {
                match traced.as_mut() {
                    None => traced = Some(d),
                    Some(all) => all.merge(d),
                }
            }
        }
    }
    // Scale by b / N
    let n = cfg.chains as f64 * cfg.mutations as f64;
    // Each step records a total weight of one; pixel values are per unit area
    film.scale(boot.b / n);
    Ok(MetropolisImage {
        film,
        b: boot.b,
        b_std_error: boot.std_error,
        stats,
        samples: cfg.bootstrap as u64 + cfg.chains as u64 * cfg.mutations,
        diagnostics: traced,
    })
}
// ANCHOR_END: render

// ANCHOR: stratified
/// Stratified distribution ray tracing: `spp` samples per pixel, jittered over a
/// sx × sy = spp grid in (u, v) (sx the largest divisor of spp up to √spp, so every cell
/// gets one sample) and over `spp` strata of t paired with the cells by a random permutation.
pub fn render_stratified<L: ImageFunction>(
    image: &L,
    spp: usize,
    seed: u64,
) -> Result<Film, ImageChainError> {
    if spp == 0 {
        return Err(ImageChainError::Invalid(
            "at least one sample per pixel is needed".into(),
        ));
    }
    let (w, h) = (image.width(), image.height());
    let sx = (1..=spp)
        .take_while(|d| d * d <= spp)
        .filter(|d| spp.is_multiple_of(*d))
        .max()
        .unwrap_or(1);
    let sy = spp / sx;
    let rows: Vec<Vec<Rgb>> = (0..h)
        .into_par_iter()
        .map(|py| {
            let mut rng = rng::stream(seed, (1u64 << 40) + py as u64);
            (0..w)
                .map(|px| {
                    let pt = permutation(spp, &mut rng);
                    let mut sum = [CompensatedSum::ZERO; 3];
                    for (i, &ti) in pt.iter().enumerate() {
                        // Cell i of the sx × sy grid
                        let (cx, cy) = (i % sx, i / sx);
                        let u = px as f64 + (cx as f64 + rng::uniform(&mut rng)) / sx as f64;
                        let v = py as f64 + (cy as f64 + rng::uniform(&mut rng)) / sy as f64;
                        let t = (ti as f64 + rng::uniform(&mut rng)) / spp as f64;
                        let l = image.radiance(u, v, t);
                        for c in 0..3 {
                            sum[c].add(l[c]);
                        }
                    }
                    [0, 1, 2].map(|c| sum[c].value() / spp as f64)
                })
                .collect()
        })
        .collect();
    let mut film = Film::new(w, h)?;
    for (py, row) in rows.iter().enumerate() {
        for (px, rgb) in row.iter().enumerate() {
            film.set(px, py, *rgb)?;
        }
    }
    Ok(film)
}
// ANCHOR_END: stratified
