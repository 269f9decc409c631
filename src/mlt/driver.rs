//! Metropolis light transport (Veach and Guibas 1997): many Markov chains over whole light
//! paths, every visited path splatted onto the image where it lands.
//!
//! A BDPT [`Bootstrap`] estimates b and starts each chain without bias; chains record by
//! expected values and are merged in a fixed order, so an image depends on the seed alone.
//! Book: chapter 5, *Metropolis light transport*.

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use crate::film::{Film, luminance};
use crate::mcmc::chain::{Chain, Mutation, MutationStats, Target, Transition};
use crate::mcmc::recording::{Recorder, Recording};
use crate::mlt::diagnosis::{
    Diagnosis, DiagnosisTally, ErrorProbe, class_code, diagnose, reference_term,
};
use crate::mlt::mutations::bidirectional::Bidirectional;
use crate::mlt::mutations::caustic::CausticPerturbation;
use crate::mlt::mutations::large_step::{LargeStep, StrategyTable, UNIFORM_SHARE, strategy_index};
use crate::mlt::mutations::lens::LensPerturbation;
use crate::mlt::mutations::lens_subpath::LensSubpath;
use crate::mlt::mutations::multi_chain::MultiChainPerturbation;
use crate::mlt::path_space::{LightPath, MAX_VERTICES, PathSpace};
use crate::render::integrators::bdpt::{
    connect, generate_camera_subpath, generate_light_subpath, mis_weight,
};
use crate::render::integrators::image_render;
use crate::render::integrators::path_tracer::PathTracer;
use crate::render::scene::{Scene, counting_rays};
use crate::render::vertex::Vertex;
use crate::rng::{self, Rng, uniform};
use crate::stats::autocorr::{Iat, integrated_autocorrelation_time};
use crate::stats::sum::CompensatedSum;

/// The mutations of path space, for static dispatch in a chain.
#[derive(Clone, Debug)]
pub enum PathMutation<'a> {
    /// Delete a subpath and regenerate it from both ends.
    Bidirectional(Bidirectional<'a>),
    /// Move the image point a little and follow the path through its specular vertices.
    Lens(LensPerturbation<'a>),
    /// Turn the direction leaving the light-side diffuse vertex of a caustic a little.
    Caustic(CausticPerturbation<'a>),
    /// Replace the camera's part of the path up to its first diffuse vertex.
    LensSubpath(LensSubpath<'a>),
    /// Move the image point and turn the directions leaving diffuse vertices before
    /// specular chains, for paths seen through mirrors and glass (E S* D S+ ...).
    MultiChain(MultiChainPerturbation<'a>),
    /// Propose a fresh path by BDPT, whatever the current one is.
    LargeStep(LargeStep<'a>),
}

impl Mutation<LightPath> for PathMutation<'_> {
    fn name(&self) -> &str {
        match self {
            PathMutation::Bidirectional(_) => "bidirectional",
            PathMutation::Lens(_) => "lens perturbation",
            PathMutation::Caustic(_) => "caustic perturbation",
            PathMutation::LensSubpath(_) => "lens subpath",
            PathMutation::MultiChain(_) => "multi-chain perturbation",
            PathMutation::LargeStep(_) => "large step",
        }
    }

    fn propose(&self, x: &LightPath, y: &mut LightPath, rng: &mut Rng) -> Transition {
        match self {
            PathMutation::Bidirectional(m) => m.propose(x, y, rng),
            PathMutation::Lens(m) => m.propose(x, y, rng),
            PathMutation::Caustic(m) => m.propose(x, y, rng),
            PathMutation::LensSubpath(m) => m.propose(x, y, rng),
            PathMutation::MultiChain(m) => m.propose(x, y, rng),
            PathMutation::LargeStep(m) => m.propose(x, y, rng),
        }
    }
}

/// The chain's target: `lum(f(x))` (cached in the path by the mutation that made it), zero
/// for paths with fewer than `min_edges` edges.
#[derive(Clone, Copy, Debug)]
pub struct PathTarget {
    /// Paths with fewer edges are left to another estimator (direct lighting).
    pub min_edges: usize,
}

impl Target<LightPath> for PathTarget {
    fn f(&self, x: &LightPath) -> f64 {
        if x.edges() < self.min_edges {
            0.0
        } else {
            x.lum
        }
    }
}

/// Splats each recorded path's colour `f / lum(f)` at its image point.
pub struct FilmRecorder<'f> {
    /// The film splatted into.
    pub film: &'f mut Film,
}

impl Recorder<LightPath> for FilmRecorder<'_> {
    #[inline]
    fn record(&mut self, x: &LightPath, w: f64) {
        if w > 0.0 && x.lum > 0.0 {
            let c = x.f / x.lum;
            self.film.splat(x.image.0, x.image.1, c.to_array(), w);
        }
    }
}

/// An error that stops an MLT render before it starts.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct MltError(pub String);

/// The bootstrap: BDPT samples that estimate `b` and from which the chains start.
#[derive(Clone, Debug)]
pub struct Bootstrap {
    /// The number of BDPT samples.
    pub samples: usize,
    /// The estimate of `b = ∫ lum(f) dμ`, the image's mean luminance.
    pub b: f64,
    /// Its standard error.
    pub b_std_error: f64,
    /// The samples that carried light (total weight above zero).
    pub light_samples: usize,
    /// The samples' effective number, `(Σ w)² / Σ w²` of their total weights `w`: how many
    /// equally bright samples would give `b` the same relative error.
    pub effective_samples: f64,
    /// The weight per strategy `(k, s)` (indexed by [`strategy_index`]), summed over the
    /// samples and divided by their number: each strategy's share of `b`.
    pub strategies: Vec<f64>,
    /// Rays the samples traced.
    pub rays: u64,
    /// Running sums of the samples' total weights (for drawing a sample ∝ its weight).
    cdf: Vec<f64>,
    seed: u64,
    min_edges: usize,
}

/// The most chains per effective bootstrap sample ([`Bootstrap::chains`]).
pub const CHAINS_PER_EFFECTIVE_SAMPLE: f64 = 4.0;

/// A salt that keeps the bootstrap's streams apart from the chains'.
const BOOTSTRAP_STREAMS: u64 = 1 << 40;
/// A salt for the stream of the chains' shared start offset.
const START_STREAM: u64 = (1 << 40) + (1 << 39);

/// Receives a candidate path (its camera part, its light part) and its weight.
type Visit<'v> = dyn FnMut(&[Vertex], &[Vertex], f64) + 'v;

// ANCHOR: bootstrap_sample
/// Draws BDPT sample `i` (its own stream: a uniform image point, a camera and a light
/// subpath) and hands each strategy's full path (camera part, light part) and its weight
/// `lum(w_{s,t} C_{s,t})` to `visit`. Paths with fewer than `min_edges` edges or more than
/// the path space's vertices are left out.
fn bootstrap_sample(
    space: &PathSpace,
    seed: u64,
    i: usize,
    min_edges: usize,
    paths: &mut (Vec<Vertex>, Vec<Vertex>),
    visit: &mut Visit,
) {
    let scene = space.scene;
    let cam = &scene.camera;
    let mut rng = rng::stream(seed, BOOTSTRAP_STREAMS + i as u64);
    let uv = (
        uniform(&mut rng) * cam.width() as f64,
        uniform(&mut rng) * cam.height() as f64,
    );
    // Unbounded paths end by Russian roulette (walks of MAX_VERTICES would cost O(n²)
    // connections per sample); longer candidates than the path space allows are dropped.
    let max_depth = (space.max_vertices < MAX_VERTICES).then(|| (space.max_vertices - 2) as u32);
    let nc = generate_camera_subpath(scene, cam, uv, max_depth, &mut rng, &mut paths.0);
    let nl = generate_light_subpath(scene, &space.lights, max_depth, &mut rng, &mut paths.1);
    for t in 1..=nc {
        for s in 0..=nl {
            if s + t < 2 || s + t > space.max_vertices || s + t - 1 < min_edges {
                continue;
            }
            let (zs, ys) = (&paths.0[..t], &paths.1[..s]);
            let Some(c) = connect(scene, cam, zs, ys) else {
                continue;
            };
            let w = mis_weight(scene, &space.lights, cam, zs, ys);
            let weight = luminance((c.l * w).to_array());
            if weight > 0.0 && weight.is_finite() {
                visit(zs, ys, weight);
            }
        }
    }
}
// ANCHOR_END: bootstrap_sample

impl Bootstrap {
    /// Runs `n` BDPT samples (in parallel; the result does not depend on the threads).
    /// Paths of fewer than `min_edges` edges are not counted in `b`.
    pub fn run(space: &PathSpace, n: usize, seed: u64, min_edges: usize) -> Bootstrap {
        Bootstrap::run_with(space, n, seed, min_edges, &AtomicBool::new(false))
            .expect("nothing cancels it")
    }

    /// [`Bootstrap::run`], stopped by `cancel` (checked before every sample): `None` then.
    pub fn run_with(
        space: &PathSpace,
        n: usize,
        seed: u64,
        min_edges: usize,
        cancel: &AtomicBool,
    ) -> Option<Bootstrap> {
        // Chunks of samples in index order, each summing its strategies' weights in turn:
        // the sums do not depend on the threads.
        const CHUNK: usize = 1024;
        type Chunk = ((Vec<f64>, Vec<f64>), u64);
        let chunks: Vec<Chunk> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let (chunk, rays) = counting_rays(|| {
                    let mut paths = (Vec::new(), Vec::new());
                    let mut strategies = Vec::new();
                    let totals = (c * CHUNK..((c + 1) * CHUNK).min(n))
                        .map(|i| {
                            if cancel.load(Ordering::Relaxed) {
                                return None;
                            }
                            let mut total = 0.0;
                            bootstrap_sample(
                                space,
                                seed,
                                i,
                                min_edges,
                                &mut paths,
                                &mut |zs, ys, w| {
                                    total += w;
                                    let (k, s) = (zs.len() + ys.len() - 1, ys.len());
                                    let j = strategy_index(k, s);
                                    if strategies.len() <= j {
                                        strategies.resize(j + 1, 0.0);
                                    }
                                    strategies[j] += w;
                                },
                            );
                            Some(total)
                        })
                        .collect::<Option<_>>()?;
                    Some((totals, strategies))
                });
                Some((chunk?, rays))
            })
            .collect::<Option<_>>()?;
        let (mut sum, mut sum2) = (CompensatedSum::ZERO, CompensatedSum::ZERO);
        let mut cdf = Vec::with_capacity(n);
        let mut strategies: Vec<f64> = Vec::new();
        let mut light_samples = 0;
        let rays = chunks.iter().map(|c| c.1).sum();
        for ((totals, st), _) in &chunks {
            for &w in totals {
                light_samples += usize::from(w > 0.0);
                sum.add(w);
                sum2.add(w * w);
                cdf.push(sum.value());
            }
            if strategies.len() < st.len() {
                strategies.resize(st.len(), 0.0);
            }
            for (a, b) in strategies.iter_mut().zip(st) {
                *a += b;
            }
        }
        let nf = n.max(1) as f64;
        let b = sum.value() / nf;
        let var = (sum2.value() / nf - b * b).max(0.0) * nf / (nf - 1.0).max(1.0);
        let effective_samples = if sum2.value() > 0.0 {
            sum.value() * sum.value() / sum2.value()
        } else {
            0.0
        };
        Some(Bootstrap {
            samples: n,
            b,
            b_std_error: (var / nf).sqrt(),
            light_samples,
            effective_samples,
            strategies: strategies.iter().map(|w| w / nf).collect(),
            rays,
            cdf,
            seed,
            min_edges,
        })
    }

    // ANCHOR: chain_cap
    /// How many of `requested` chains to run (at least one): no more than
    /// [`CHAINS_PER_EFFECTIVE_SAMPLE`] per effective sample. Chains drawn from a few bright
    /// samples start on the same paths; short, they stay near them and splat the same
    /// blotches, where fewer, longer chains would move away.
    pub fn chains(&self, requested: usize) -> usize {
        let cap = (self.effective_samples * CHAINS_PER_EFFECTIVE_SAMPLE).ceil();
        if cap.is_finite() && cap < requested as f64 {
            (cap as usize).max(1)
        } else {
            requested.max(1)
        }
    }
    // ANCHOR_END: chain_cap

    /// The large step's strategy probabilities: the strategies' shares of `b` with a
    /// uniform floor of [`UNIFORM_SHARE`] (see [`StrategyTable::new`]).
    pub fn strategy_table(&self, space: &PathSpace) -> Option<StrategyTable> {
        StrategyTable::new(
            &self.strategies,
            UNIFORM_SHARE,
            self.min_edges,
            space.max_vertices,
        )
    }

    /// A path drawn in proportion to its weight among all the bootstrap's candidates, from
    /// two uniform numbers. `None` if `b = 0`.
    pub fn draw(&self, space: &PathSpace, u: [f64; 2]) -> Option<LightPath> {
        let total = *self.cdf.last()?;
        if total.is_nan() || total <= 0.0 {
            return None;
        }
        // 1. The sample, in proportion to its total weight.
        let target = u[0] * total;
        let i = self
            .cdf
            .partition_point(|&c| c <= target)
            .min(self.cdf.len() - 1);
        let w_i = self.cdf[i] - if i > 0 { self.cdf[i - 1] } else { 0.0 };
        // 2. Its strategy, in proportion to its weight.
        let mut paths = (Vec::new(), Vec::new());
        let mut left = u[1] * w_i;
        let mut chosen: Option<LightPath> = None;
        let mut last: Option<LightPath> = None;
        bootstrap_sample(
            space,
            self.seed,
            i,
            self.min_edges,
            &mut paths,
            &mut |zs, ys, w| {
                if chosen.is_some() {
                    return;
                }
                let mut path = LightPath::default();
                path.vertices.extend_from_slice(zs);
                path.vertices.extend(ys.iter().rev());
                left -= w;
                if left < 0.0 {
                    chosen = Some(path);
                } else {
                    last = Some(path);
                }
            },
        );
        let mut path = chosen.or(last)?;
        if !space.end_on_light(&mut path.vertices) {
            return None;
        }
        space.evaluate(&mut path);
        (path.lum > 0.0).then_some(path)
    }
}

// ANCHOR: mix
/// The selection weights of the mutations (normalised by the chain), chosen independently
/// of the current path. A mutation that does not apply to the current path (a lens
/// perturbation of a path whose second vertex is specular, a caustic perturbation of a
/// path that is not a caustic) proposes nothing: the step keeps the path and the mutation
/// counts it as "not applicable".
#[derive(Clone, Copy, Debug, PartialEq, clap::Args)]
pub struct MutationMix {
    /// Selection weight of the bidirectional mutation.
    #[arg(long, default_value_t = 0.4, value_parser = weight)]
    pub bidirectional: f64,
    /// Selection weight of the lens perturbation.
    #[arg(long, default_value_t = 0.3, value_parser = weight)]
    pub lens: f64,
    /// Selection weight of the caustic perturbation.
    #[arg(long, default_value_t = 0.1, value_parser = weight)]
    pub caustic: f64,
    /// Selection weight of the lens subpath mutation.
    #[arg(long, default_value_t = 0.2, value_parser = weight)]
    pub lens_subpath: f64,
    /// Selection weight of the multi-chain perturbation (paths seen through mirrors and
    /// glass, E S* D S+ ...).
    #[arg(long, default_value_t = 0.0, value_parser = weight)]
    pub multi_chain: f64,
    /// Selection weight of the large step (a fresh path from BDPT, an independence
    /// proposal).
    #[arg(long, default_value_t = 0.0, value_parser = weight)]
    pub large_step: f64,
    /// Tour the pixels with the lens subpath mutation's image points (Veach's
    /// stratification) instead of drawing them uniformly. It makes the proposals depend on
    /// the chain's history and measurably biases the image: for demonstration only.
    #[arg(long)]
    pub stratified: bool,
    /// The caustic perturbation's largest angle θ2 (radians, 0.0001 to 3.14159).
    #[arg(long = "caustic-max-angle", value_name = "CAUSTIC_MAX_ANGLE")]
    #[arg(default_value_t = 0.1, value_parser = angle)]
    pub caustic_theta2: f64,
    /// The lens perturbation's largest step r2, as a fraction of the image diagonal
    /// (above 0, at most 1).
    #[arg(long = "lens-max-step", value_name = "LENS_MAX_STEP")]
    #[arg(default_value_t = 0.05, value_parser = fraction)]
    pub lens_r2: f64,
}

impl Default for MutationMix {
    /// The defaults of the flags above.
    fn default() -> Self {
        use clap::{Args, Command, FromArgMatches};
        let matches = MutationMix::augment_args(Command::new("mix")).get_matches_from(["mix"]);
        MutationMix::from_arg_matches(&matches).expect("the defaults parse")
    }
}
// ANCHOR_END: mix

/// A selection weight (a flag's value): finite and at least zero.
fn weight(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(w) if w.is_finite() && w >= 0.0 => Ok(w),
        _ => Err(format!("'{s}' is not a weight (a finite number >= 0)")),
    }
}

/// An angle in radians from 0.0001 to pi (a flag's value).
fn angle(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(a) if (1e-4..=std::f64::consts::PI).contains(&a) => Ok(a),
        _ => Err(format!(
            "'{s}' is not an angle from 0.0001 to 3.14159 radians"
        )),
    }
}

/// A fraction in (0, 1] (a flag's value).
fn fraction(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(f) if f > 0.0 && f <= 1.0 => Ok(f),
        _ => Err(format!("'{s}' is not a fraction (above 0, at most 1)")),
    }
}

impl MutationMix {
    /// Only the bidirectional mutation.
    pub fn bidirectional_only() -> MutationMix {
        MutationMix {
            bidirectional: 1.0,
            lens: 0.0,
            caustic: 0.0,
            lens_subpath: 0.0,
            multi_chain: 0.0,
            large_step: 0.0,
            stratified: false,
            caustic_theta2: 0.1,
            lens_r2: 0.05,
        }
    }
}

/// The lens perturbation with `mix`'s largest step (at least Veach's smallest, 0.1 pixel).
fn lens_perturbation<'a>(space: &'a PathSpace<'a>, mix: &MutationMix) -> LensPerturbation<'a> {
    let cam = &space.scene.camera;
    let r2 = mix.lens_r2 * (cam.width() as f64).hypot(cam.height() as f64);
    let default = LensPerturbation::new(space);
    LensPerturbation::with_radii(space, default.r1, r2.max(default.r1)).unwrap_or(default)
}

/// The caustic perturbation with `mix`'s largest angle (at least its smallest).
fn caustic_perturbation<'a>(
    space: &'a PathSpace<'a>,
    mix: &MutationMix,
) -> CausticPerturbation<'a> {
    let default = CausticPerturbation::new(space);
    let theta2 = mix
        .caustic_theta2
        .clamp(default.theta1, std::f64::consts::PI);
    CausticPerturbation::with_angles(space, default.theta1, theta2).unwrap_or(default)
}

// ANCHOR: mutations
/// The mutations of chain number `chain` with their selection weights (those with weight
/// zero left out; the large step also when there is no strategy table).
pub fn mutations<'a>(
    space: &'a PathSpace<'a>,
    mix: &MutationMix,
    chain: usize,
    strategies: Option<&StrategyTable>,
) -> Vec<(f64, PathMutation<'a>)> {
    let lens_subpath = if mix.stratified {
        // Each chain starts its tour of the pixels somewhere else.
        let offset = (uniform(&mut rng::stream(chain as u64, 0x1E45)) * 2f64.powi(53)) as u64;
        LensSubpath::stratified(space, offset)
    } else {
        LensSubpath::new(space)
    };
    let all = [
        (
            mix.bidirectional,
            PathMutation::Bidirectional(Bidirectional::new(space)),
        ),
        (mix.lens, PathMutation::Lens(lens_perturbation(space, mix))),
        (
            mix.caustic,
            PathMutation::Caustic(caustic_perturbation(space, mix)),
        ),
        (mix.lens_subpath, PathMutation::LensSubpath(lens_subpath)),
        (
            mix.multi_chain,
            PathMutation::MultiChain(MultiChainPerturbation::new(space)),
        ),
    ];
    let large = strategies.filter(|_| mix.large_step > 0.0).map(|t| {
        (
            mix.large_step,
            PathMutation::LargeStep(LargeStep::new(space, t.clone())),
        )
    });
    all.into_iter()
        .filter(|(p, _)| *p > 0.0)
        .chain(large)
        .collect()
}
// ANCHOR_END: mutations

/// What an MLT render does.
#[derive(Clone, Debug)]
pub struct MltConfig {
    /// Mutations in all chains together.
    pub mutations: u64,
    /// The number of chains.
    pub chains: usize,
    /// BDPT samples of the bootstrap.
    pub bootstrap: usize,
    /// The largest number of bounces (`None`: [`crate::mlt::path_space::MAX_VERTICES`] vertices).
    pub max_depth: Option<u32>,
    /// The mutations and their probabilities.
    pub mix: MutationMix,
    /// Expected values (default) or plain recording.
    pub recording: Recording,
    /// Render the direct lighting (paths of one or two edges) separately by the path tracer
    /// with this many samples per pixel, and leave only the longer paths to the chains
    /// (Veach's choice); `None`: the chains sample everything.
    pub direct_spp: Option<usize>,
    /// The seed of all streams.
    pub seed: u64,
}

impl MltConfig {
    /// The defaults: `mutations` in 1024 chains (pbrt-v4 uses 1000; with more chains a
    /// chain stuck on a rare bright path weighs less), 100,000 bootstrap samples, the
    /// default mix.
    pub fn new(mutations: u64, seed: u64) -> MltConfig {
        MltConfig {
            mutations,
            chains: 1024,
            bootstrap: 100_000,
            max_depth: None,
            mix: MutationMix::default(),
            recording: Recording::ExpectedValues,
            direct_spp: None,
            seed,
        }
    }
}

/// An MLT render and what it measured.
#[derive(Clone, Debug)]
pub struct MltRender {
    /// The image (linear RGB).
    pub film: Film,
    /// The bootstrap's `b` and its standard error.
    pub b: f64,
    /// The standard error of `b`.
    pub b_std_error: f64,
    /// The mutations made.
    pub mutations: u64,
    /// Per mutation: its name and counts, summed over the chains.
    pub stats: Vec<(String, MutationStats)>,
    /// The chains run: [`MltConfig::chains`] at most, fewer if the bootstrap found fewer
    /// light-carrying samples to start them from ([`Bootstrap::chains`]).
    pub chains: usize,
    /// The bootstrap's samples that carried light.
    pub bootstrap_light_samples: usize,
    /// The bootstrap's effective number of samples ([`Bootstrap::effective_samples`]).
    pub bootstrap_effective_samples: f64,
    /// Chains whose proposals were all rejected.
    pub stuck_chains: usize,
    /// Chains none of whose mutations applied to their path at any step (a path no
    /// mutation of the mix can change).
    pub immobile_chains: usize,
    /// Chains that could not start (no bootstrap path drawn for them); their mutations
    /// are not made and the image is scaled by the mutations made.
    pub unstarted_chains: usize,
    /// True if no bootstrap path carried light (`b = 0`): the image is black, which is
    /// the estimate, and no chain ran.
    pub no_light: bool,
    /// Rays traced (bootstrap, chains and direct lighting).
    pub rays: u64,
    /// For the first [`DIAGNOSED_CHAINS`] chains: the integrated autocorrelation time of
    /// the statistic "the path lands in the image's top half" (whose mean over the chains,
    /// times `b`, is the top half's share of the image), `None` if it could not be
    /// estimated (a chain that never moved between halves).
    pub diagnostics: Vec<Option<Iat>>,
    /// Where the error comes from, if the render was given a reference.
    pub diagnosis: Option<Diagnosis>,
    /// False if cancelled before the end.
    pub complete: bool,
}

/// How many chains record the series of a statistic for [`MltRender::diagnostics`].
pub const DIAGNOSED_CHAINS: usize = 4;

/// The chains are dealt to this many groups, each with its own film.
const GROUPS: usize = 16;

/// A salt that keeps the direct lighting's streams apart from the bootstrap's and the
/// chains'.
const DIRECT_SEED: u64 = 0xD1EC_7000_0000_0000;

/// The direct lighting that MLT, PSSMLT and MMLT can leave out of their chains: paths of
/// at most one bounce, rendered by the path tracer with `spp` samples per pixel from
/// streams of `seed` salted apart from the bootstrap's and the chains'.
pub(crate) fn render_direct(
    scene: &Scene,
    spp: usize,
    seed: u64,
    cancel: &AtomicBool,
) -> image_render::Render {
    let tracer = PathTracer::new(scene, Some(1), seed ^ DIRECT_SEED);
    image_render::render(&tracer, spp, &|_| {}, cancel)
}

/// Renders by the path tracer with `spp` samples per pixel the direct lighting (paths of
/// at most one bounce) and every path of at most `max_depth` bounces (`None`: unbounded)
/// with no specular vertex: the part of the image that chains rendering only the paths
/// with a specular vertex (of two bounces or more) leave out.
pub(crate) fn render_smooth(
    scene: &Scene,
    spp: usize,
    max_depth: Option<u32>,
    seed: u64,
    cancel: &AtomicBool,
) -> image_render::Render {
    let tracer = PathTracer {
        specular_max_depth: Some(1),
        ..PathTracer::new(scene, max_depth, seed ^ DIRECT_SEED)
    };
    image_render::render(&tracer, spp, &|_| {}, cancel)
}

/// The most states of a diagnosed chain whose statistic is kept (8 bytes each).
const MAX_SERIES: usize = 1 << 20;

/// The memory an MLT render of `cfg` on a `width × height` image takes at its peak, in
/// bytes: the groups' films and the final one, the bootstrap's weights and running sums,
/// the diagnosed chains' series, and the separate direct lighting's render (made first,
/// its image kept while the chains run).
pub fn memory(width: usize, height: usize, cfg: &MltConfig) -> u64 {
    let film = Film::bytes(width, height);
    let films = (GROUPS.min(cfg.chains) as u64 + 1) * film;
    // The bootstrap may leave fewer chains, each then longer
    let per_chain = cfg.mutations + 1;
    let series = DIAGNOSED_CHAINS as u64 * per_chain.min(MAX_SERIES as u64) * 8;
    let (direct, kept) = match cfg.direct_spp {
        Some(_) => (image_render::memory(width, height, false), film),
        None => (0, 0),
    };
    direct.max(films + series + kept) + 16 * cfg.bootstrap as u64
}

/// Splats into the film and into the diagnosis' tally.
struct TallyRecorder<'f> {
    film: &'f mut Film,
    tally: &'f mut DiagnosisTally,
}

impl Recorder<LightPath> for TallyRecorder<'_> {
    fn record(&mut self, x: &LightPath, w: f64) {
        if w > 0.0 && x.lum > 0.0 {
            let c = (x.f / x.lum).to_array();
            if self.film.splat(x.image.0, x.image.1, c, w) {
                let p = x.image.1 as usize * self.film.width() + x.image.0 as usize;
                self.tally.splat(class_code(&x.vertices), p, c, w);
            }
        }
    }
}

/// Renders `scene` by MLT; see [`render_mlt_with`].
pub fn render_mlt(
    scene: &Scene,
    cfg: &MltConfig,
    progress: &(dyn Fn(u64) + Sync),
    cancel: &AtomicBool,
) -> Result<MltRender, MltError> {
    render_mlt_with(scene, cfg, None, progress, cancel)
}

// ANCHOR: render_mlt
/// Renders `scene` by MLT. `progress` is called with the number of mutations done after
/// each batch; `cancel` stops all chains (the image of the mutations made so far is
/// returned). With a `probe` (a reference image and mask) it also finds where the error
/// comes from ([`MltRender::diagnosis`]); the image is the same. Errors if the settings
/// are empty; a scene whose light reaches no camera (`b = 0`) gives a black image with
/// [`MltRender::no_light`] set.
pub fn render_mlt_with(
    scene: &Scene,
    cfg: &MltConfig,
    probe: Option<&ErrorProbe>,
    progress: &(dyn Fn(u64) + Sync),
    cancel: &AtomicBool,
) -> Result<MltRender, MltError> {
    if cfg.chains == 0 || cfg.bootstrap < 2 {
        return Err(MltError(format!(
            "MLT needs at least one chain and two bootstrap samples (for b and its standard error), got {} and {}",
            cfg.chains, cfg.bootstrap
        )));
    }
    if cfg.mutations == 0 {
        return Err(MltError("MLT needs at least one mutation, got 0".into()));
    }
    let m = &cfg.mix;
    let weights = [
        m.bidirectional,
        m.lens,
        m.caustic,
        m.lens_subpath,
        m.multi_chain,
        m.large_step,
    ];
    let total: f64 = weights.iter().sum();
    if weights.iter().any(|w| !(w.is_finite() && *w >= 0.0)) || !total.is_finite() {
        return Err(MltError(format!(
            "the mutation weights (bidirectional, lens, caustic, lens subpath, multi-chain, large step) {weights:?} must be finite, at least zero, and have a finite sum (they sum to {total})"
        )));
    }
    let space = PathSpace::new(scene, cfg.max_depth);
    let min_edges = if cfg.direct_spp.is_some() { 3 } else { 0 };
    let rays_at_start = crate::render::scene::rays_on_this_thread();
    let (w, h) = (
        scene.camera.width() as usize,
        scene.camera.height() as usize,
    );
    if let Some(p) = probe
        && (p.reference.len() != w * h || p.mask.len() != w * h)
    {
        return Err(MltError(format!(
            "the reference has {} pixels and the mask {}, the image {}",
            p.reference.len(),
            p.mask.len(),
            w * h
        )));
    }
    // A render stopped by `cancel` before it has an image of the whole scene
    let nothing = |rays: u64| MltRender {
        film: Film::new(w, h).expect("the camera's size is a valid film size"),
        b: f64::NAN,
        b_std_error: f64::NAN,
        mutations: 0,
        stats: Vec::new(),
        chains: 0,
        bootstrap_light_samples: 0,
        bootstrap_effective_samples: 0.0,
        stuck_chains: 0,
        immobile_chains: 0,
        unstarted_chains: 0,
        no_light: false,
        rays,
        diagnostics: Vec::new(),
        diagnosis: None,
        complete: false,
    };
    // 1. The direct lighting, if it is left out of the chains: a whole pass at least.
    let direct = match cfg.direct_spp {
        Some(spp) => {
            let direct = render_direct(scene, spp, cfg.seed, cancel);
            if direct.spp_done == 0 {
                return Ok(nothing(direct.rays));
            }
            Some(direct)
        }
        None => None,
    };
    // 2. The bootstrap: b and the chains' starting paths.
    let Some(boot) = Bootstrap::run_with(&space, cfg.bootstrap, cfg.seed, min_edges, cancel) else {
        let rays = crate::render::scene::rays_on_this_thread() - rays_at_start;
        return Ok(nothing(rays + direct.map_or(0, |d| d.rays)));
    };
    let table = boot.strategy_table(&space);
    let names: Vec<String> = mutations(&space, &cfg.mix, 0, table.as_ref())
        .iter()
        .map(|(_, m)| m.name().to_string())
        .collect();
    if names.is_empty() {
        return Err(MltError("all mutation probabilities are zero".into()));
    }
    let no_light = boot.b.is_nan() || boot.b <= 0.0;
    let chains = boot.chains(cfg.chains);
    let per_chain = cfg.mutations / chains as u64;
    let extra = cfg.mutations % chains as u64;
    let scale_planned = boot.b * (w * h) as f64 / cfg.mutations.max(1) as f64;
    let ref_term = probe.map_or(0.0, |p| reference_term(p, chains));
    // 3. Run the chains, group by group.
    struct Group {
        film: Film,
        stats: Vec<MutationStats>,
        done: u64,
        stuck: usize,
        immobile: usize,
        unstarted: usize,
        skipped: u64,
        rays: u64,
        tau: Vec<(usize, Option<Iat>)>,
        tally: Option<DiagnosisTally>,
    }
    let groups: Vec<Group> = (0..GROUPS.min(chains))
        .into_par_iter()
        .map(|g| -> Result<Group, MltError> {
            let rays0 = crate::render::scene::rays_on_this_thread();
            let mut out = Group {
                film: Film::new(w, h).expect("the camera's size is a valid film size"),
                stats: vec![MutationStats::default(); names.len()],
                done: 0,
                stuck: 0,
                immobile: 0,
                unstarted: 0,
                skipped: 0,
                rays: 0,
                tau: Vec::new(),
                tally: probe.map(|_| DiagnosisTally::new(w * h)),
            };
            for chain in (g..chains).step_by(GROUPS) {
                if no_light {
                    break;
                }
                let mut rng = rng::stream(cfg.seed, chain as u64);
                // Start paths stratified over the chains (one offset shared by all)
                let u = [
                    rng::systematic(cfg.seed, START_STREAM, chain as u64, chains as u64),
                    uniform(&mut rng),
                ];
                let n = per_chain + u64::from((chain as u64) < extra);
                let Some(mut x0) = boot.draw(&space, u) else {
                    out.unstarted += 1;
                    out.skipped += n;
                    continue;
                };
                // Room for the longest path, in the state and (by cloning) the proposal.
                x0.vertices.reserve(space.max_vertices);
                let start_class = class_code(&x0.vertices);
                let target = PathTarget { min_edges };
                let mut ch = Chain::new(
                    target,
                    mutations(&space, &cfg.mix, chain, table.as_ref()),
                    x0,
                    rng,
                )
                .map_err(|e| MltError(format!("chain {chain}: {e}")))?;
                ch.set_recording(cfg.recording);
                let mut left = n;
                // The first chains also keep the series of a statistic for their diagnostics.
                let mut series = Vec::new();
                let top = h as f64 / 2.0;
                let mut moved = 0u64;
                while left > 0 && !cancel.load(Ordering::Relaxed) {
                    let batch = left.min(4096);
                    if let Some(tally) = out.tally.as_mut() {
                        for _ in 0..batch {
                            let code = class_code(&ch.state().vertices);
                            let before: u64 = ch.stats().iter().map(|s| s.impossible).sum();
                            let mut rec = TallyRecorder {
                                film: &mut out.film,
                                tally,
                            };
                            let st = ch.step(&mut rec);
                            let after: u64 = ch.stats().iter().map(|s| s.impossible).sum();
                            tally.step(code, st.mutation, st.accepted, after > before);
                            moved += u64::from(st.accepted);
                            if chain < DIAGNOSED_CHAINS && series.len() < MAX_SERIES {
                                series.push(f64::from(u8::from(ch.state().image.1 < top)));
                            }
                        }
                    } else {
                        let mut rec = FilmRecorder {
                            film: &mut out.film,
                        };
                        if chain < DIAGNOSED_CHAINS {
                            for _ in 0..batch {
                                ch.step(&mut rec);
                                if series.len() < MAX_SERIES {
                                    series.push(f64::from(u8::from(ch.state().image.1 < top)));
                                }
                            }
                        } else {
                            ch.run(batch, &mut rec);
                        }
                    }
                    left -= batch;
                    progress(batch);
                }
                if chain < DIAGNOSED_CHAINS {
                    out.tau
                        .push((chain, integrated_autocorrelation_time(&series).ok()));
                }
                out.done += n - left;
                if ch.stats().iter().all(|s| s.accepted == 0) && ch.steps() > 0 {
                    out.stuck += 1;
                }
                if ch.stats().iter().all(|s| s.impossible == s.proposals) && ch.steps() > 0 {
                    out.immobile += 1;
                }
                if let (Some(tally), Some(p)) = (out.tally.as_mut(), probe) {
                    tally.end_chain(
                        chain,
                        start_class,
                        ch.steps(),
                        moved,
                        p,
                        scale_planned,
                        chains,
                        ref_term,
                    );
                }
                for (s, c) in out.stats.iter_mut().zip(ch.stats()) {
                    s.merge(c);
                }
            }
            out.rays = crate::render::scene::rays_on_this_thread() - rays0;
            Ok(out)
        })
        .collect::<Result<_, _>>()?;
    // 4. Merge in group order and scale by b P / N.
    let mut film = Film::new(w, h).expect("the camera's size is a valid film size");
    let mut stats = vec![MutationStats::default(); names.len()];
    let (mut done, mut skipped) = (0, 0);
    let (mut stuck_chains, mut immobile_chains, mut unstarted_chains) = (0, 0, 0);
    // Every piece counted where it ran: the bootstrap, the groups, the direct lighting.
    let mut rays = boot.rays;
    let mut diagnostics = Vec::new();
    let mut tally = probe.map(|_| DiagnosisTally::default());
    for g in groups {
        rays += g.rays;
        diagnostics.extend(g.tau.iter().copied());
        film.merge(&g.film).expect("same size");
        for (a, b) in stats.iter_mut().zip(&g.stats) {
            a.merge(b);
        }
        done += g.done;
        stuck_chains += g.stuck;
        immobile_chains += g.immobile;
        unstarted_chains += g.unstarted;
        skipped += g.skipped;
        if let (Some(t), Some(gt)) = (tally.as_mut(), g.tally) {
            t.merge(gt);
        }
    }
    let scale = if done > 0 {
        boot.b * (w * h) as f64 / done as f64
    } else {
        0.0
    };
    film.scale(scale);
    // 5. The direct lighting added.
    let direct_complete = direct.as_ref().is_none_or(|d| d.complete);
    if let Some(direct) = direct {
        film.merge(&direct.film).expect("same size");
        rays += direct.rays;
    }
    let diagnosis = match (tally, probe) {
        (Some(t), Some(p)) => Some(diagnose(&t, scale, film.pixels(), p, &names)),
        _ => None,
    };
    let planned = if no_light { 0 } else { cfg.mutations };
    Ok(MltRender {
        film,
        b: if no_light { 0.0 } else { boot.b },
        b_std_error: boot.b_std_error,
        mutations: done,
        stats: names.into_iter().zip(stats).collect(),
        chains: if no_light { 0 } else { chains },
        bootstrap_light_samples: boot.light_samples,
        bootstrap_effective_samples: boot.effective_samples,
        stuck_chains,
        immobile_chains,
        unstarted_chains,
        no_light,
        rays,
        diagnostics: {
            diagnostics.sort_by_key(|d| d.0);
            diagnostics.into_iter().map(|d| d.1).collect()
        },
        diagnosis,
        complete: done + skipped == planned && direct_complete && !cancel.load(Ordering::Relaxed),
    })
}
// ANCHOR_END: render_mlt
