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
use crate::mlt::mutations::bidirectional::Bidirectional;
use crate::mlt::mutations::caustic::CausticPerturbation;
use crate::mlt::mutations::lens::LensPerturbation;
use crate::mlt::mutations::lens_subpath::LensSubpath;
use crate::mlt::mutations::multi_chain::MultiChainPerturbation;
use crate::mlt::path_space::{LightPath, MAX_VERTICES, PathSpace};
use crate::render::integrators::bdpt::{
    connect, generate_camera_subpath, generate_light_subpath, mis_weight,
};
use crate::render::scene::Scene;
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
}

impl Mutation<LightPath> for PathMutation<'_> {
    fn name(&self) -> &str {
        match self {
            PathMutation::Bidirectional(_) => "bidirectional",
            PathMutation::Lens(_) => "lens perturbation",
            PathMutation::Caustic(_) => "caustic perturbation",
            PathMutation::LensSubpath(_) => "lens subpath",
            PathMutation::MultiChain(_) => "multi-chain perturbation",
        }
    }

    fn propose(&self, x: &LightPath, y: &mut LightPath, rng: &mut Rng) -> Transition {
        match self {
            PathMutation::Bidirectional(m) => m.propose(x, y, rng),
            PathMutation::Lens(m) => m.propose(x, y, rng),
            PathMutation::Caustic(m) => m.propose(x, y, rng),
            PathMutation::LensSubpath(m) => m.propose(x, y, rng),
            PathMutation::MultiChain(m) => m.propose(x, y, rng),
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
#[derive(Clone, Debug, PartialEq)]
pub struct MltError(pub String);

impl std::fmt::Display for MltError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for MltError {}

/// The bootstrap: BDPT samples that estimate `b` and from which the chains start.
#[derive(Clone, Debug)]
pub struct Bootstrap {
    /// The number of BDPT samples.
    pub samples: usize,
    /// The estimate of `b = ∫ lum(f) dμ`, the image's mean luminance.
    pub b: f64,
    /// Its standard error.
    pub b_std_error: f64,
    /// Running sums of the samples' total weights (for drawing a sample ∝ its weight).
    cdf: Vec<f64>,
    seed: u64,
    min_edges: usize,
}

/// A salt that keeps the bootstrap's streams apart from the chains'.
const BOOTSTRAP_STREAMS: u64 = 1 << 40;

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
        let totals: Vec<f64> = (0..n)
            .into_par_iter()
            .map_init(
                || (Vec::new(), Vec::new()),
                |paths, i| {
                    let mut total = 0.0;
                    bootstrap_sample(space, seed, i, min_edges, paths, &mut |_, _, w| total += w);
                    total
                },
            )
            .collect();
        let (mut sum, mut sum2) = (CompensatedSum::ZERO, CompensatedSum::ZERO);
        let mut cdf = Vec::with_capacity(n);
        for &w in &totals {
            sum.add(w);
            sum2.add(w * w);
            cdf.push(sum.value());
        }
        let nf = n.max(1) as f64;
        let b = sum.value() / nf;
        let var = (sum2.value() / nf - b * b).max(0.0) * nf / (nf - 1.0).max(1.0);
        Bootstrap {
            samples: n,
            b,
            b_std_error: (var / nf).sqrt(),
            cdf,
            seed,
            min_edges,
        }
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
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MutationMix {
    /// The bidirectional mutation.
    pub bidirectional: f64,
    /// The lens perturbation.
    pub lens: f64,
    /// The caustic perturbation.
    pub caustic: f64,
    /// The lens subpath mutation.
    pub lens_subpath: f64,
    /// The multi-chain perturbation (off by default; the ablation of `ch05_mlt --compare`
    /// measures what it changes).
    pub multi_chain: f64,
    /// Stratify the lens subpath mutation's image points over the pixels (Veach's
    /// heuristic). **Off by default: it biases the image** (the proposals then depend on
    /// the chain's history; `stratified_lens_subpaths_bias_the_image` in `tests/mlt.rs`
    /// measures it).
    pub stratified: bool,
}

impl Default for MutationMix {
    fn default() -> Self {
        MutationMix {
            bidirectional: 0.4,
            lens: 0.3,
            caustic: 0.1,
            lens_subpath: 0.2,
            multi_chain: 0.0,
            stratified: false,
        }
    }
}
// ANCHOR_END: mix

impl MutationMix {
    /// Only the bidirectional mutation.
    pub fn bidirectional_only() -> MutationMix {
        MutationMix {
            bidirectional: 1.0,
            lens: 0.0,
            caustic: 0.0,
            lens_subpath: 0.0,
            multi_chain: 0.0,
            stratified: false,
        }
    }
}

// ANCHOR: mutations
/// The mutations of chain number `chain` with their selection weights (those with weight
/// zero left out).
pub fn mutations<'a>(
    space: &'a PathSpace<'a>,
    mix: &MutationMix,
    chain: usize,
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
        (mix.lens, PathMutation::Lens(LensPerturbation::new(space))),
        (
            mix.caustic,
            PathMutation::Caustic(CausticPerturbation::new(space)),
        ),
        (mix.lens_subpath, PathMutation::LensSubpath(lens_subpath)),
        (
            mix.multi_chain,
            PathMutation::MultiChain(MultiChainPerturbation::new(space)),
        ),
    ];
    all.into_iter().filter(|(p, _)| *p > 0.0).collect()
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
    /// Render the direct lighting (paths of one or two edges) separately by BDPT with this
    /// many samples per pixel, and leave only the longer paths to the chains (Veach's
    /// choice); `None`: the chains sample everything.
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
    /// Chains whose proposals were all rejected.
    pub stuck_chains: usize,
    /// Rays traced (bootstrap, chains and direct lighting).
    pub rays: u64,
    /// For the first [`DIAGNOSED_CHAINS`] chains: the integrated autocorrelation time of
    /// the statistic "the path lands in the image's top half" (whose mean over the chains,
    /// times `b`, is the top half's share of the image), `None` if it could not be
    /// estimated (a chain that never moved between halves).
    pub diagnostics: Vec<Option<Iat>>,
    /// False if cancelled before the end.
    pub complete: bool,
}

/// How many chains record the series of a statistic for [`MltRender::diagnostics`].
pub const DIAGNOSED_CHAINS: usize = 4;

/// The chains are dealt to this many groups, each with its own film.
const GROUPS: usize = 16;

// ANCHOR: render_mlt
/// Renders `scene` by MLT. `progress` is called with the number of mutations done after
/// each batch; `cancel` stops all chains (the image of the mutations made so far is
/// returned). Errors if no light reaches the camera (`b = 0`) or the settings are empty.
pub fn render_mlt(
    scene: &Scene,
    cfg: &MltConfig,
    progress: &(dyn Fn(u64) + Sync),
    cancel: &AtomicBool,
) -> Result<MltRender, MltError> {
    if cfg.chains == 0 || cfg.bootstrap < 2 {
        return Err(MltError(format!(
            "MLT needs at least one chain and two bootstrap samples (for b and its standard error), got {} and {}",
            cfg.chains, cfg.bootstrap
        )));
    }
    let m = &cfg.mix;
    let weights = [
        m.bidirectional,
        m.lens,
        m.caustic,
        m.lens_subpath,
        m.multi_chain,
    ];
    let total: f64 = weights.iter().sum();
    if weights.iter().any(|w| !(w.is_finite() && *w >= 0.0)) || !total.is_finite() {
        return Err(MltError(format!(
            "the mutation weights (bidirectional, lens, caustic, lens subpath, multi-chain) {weights:?} must be finite, at least zero, and have a finite sum (they sum to {total})"
        )));
    }
    let space = PathSpace::new(scene, cfg.max_depth);
    let min_edges = if cfg.direct_spp.is_some() { 3 } else { 0 };
    let rays_at_start = crate::render::scene::rays_on_this_thread();
    // 1. The bootstrap: b and the chains' starting paths.
    let boot = Bootstrap::run(&space, cfg.bootstrap, cfg.seed, min_edges);
    if boot.b.is_nan() || boot.b <= 0.0 {
        return Err(MltError(format!(
            "no light reaches the camera in {} bootstrap paths of {}: b = 0, nothing to render",
            cfg.bootstrap, scene.name
        )));
    }
    let names: Vec<String> = mutations(&space, &cfg.mix, 0)
        .iter()
        .map(|(_, m)| m.name().to_string())
        .collect();
    if names.is_empty() {
        return Err(MltError("all mutation probabilities are zero".into()));
    }
    let (w, h) = (
        scene.camera.width() as usize,
        scene.camera.height() as usize,
    );
    let per_chain = cfg.mutations / cfg.chains as u64;
    let extra = cfg.mutations % cfg.chains as u64;
    // 2. Run the chains, group by group.
    type Group = (
        Film,
        Vec<MutationStats>,
        u64,
        usize,
        u64,
        Vec<(usize, Option<Iat>)>,
    );
    let groups: Vec<Group> = (0..GROUPS.min(cfg.chains))
        .into_par_iter()
        .map(|g| -> Result<Group, MltError> {
            let rays0 = crate::render::scene::rays_on_this_thread();
            let mut film = Film::new(w, h).expect("the camera's size is a valid film size");
            let mut stats = vec![MutationStats::default(); names.len()];
            let (mut done, mut stuck) = (0u64, 0usize);
            let mut tau = Vec::new();
            for chain in (g..cfg.chains).step_by(GROUPS) {
                let mut rng = rng::stream(cfg.seed, chain as u64);
                let u = [uniform(&mut rng), uniform(&mut rng)];
                let Some(mut x0) = boot.draw(&space, u) else {
                    continue;
                };
                // Room for the longest path, in the state and (by cloning) the proposal.
                x0.vertices.reserve(space.max_vertices);
                let target = PathTarget { min_edges };
                let mut ch = Chain::new(target, mutations(&space, &cfg.mix, chain), x0, rng)
                    .map_err(|e| MltError(format!("chain {chain}: {e}")))?;
                ch.set_recording(cfg.recording);
                let n = per_chain + u64::from((chain as u64) < extra);
                let mut rec = FilmRecorder { film: &mut film };
                let mut left = n;
                // The first chains also keep the series of a statistic for their diagnostics.
                let mut series = Vec::new();
                let top = h as f64 / 2.0;
                while left > 0 && !cancel.load(Ordering::Relaxed) {
                    let batch = left.min(4096);
                    if chain < DIAGNOSED_CHAINS {
                        for _ in 0..batch {
                            ch.step(&mut rec);
                            series.push(f64::from(u8::from(ch.state().image.1 < top)));
                        }
                    } else {
                        ch.run(batch, &mut rec);
                    }
                    left -= batch;
                    progress(batch);
                }
                if chain < DIAGNOSED_CHAINS {
                    tau.push((chain, integrated_autocorrelation_time(&series).ok()));
                }
                done += n - left;
                if ch.stats().iter().all(|s| s.accepted == 0) && ch.steps() > 0 {
                    stuck += 1;
                }
                for (s, c) in stats.iter_mut().zip(ch.stats()) {
                    s.merge(c);
                }
            }
            let rays = crate::render::scene::rays_on_this_thread() - rays0;
            Ok((film, stats, done, stuck, rays, tau))
        })
        .collect::<Result<_, _>>()?;
    // 3. Merge in group order and scale by b P / N.
    let mut film = Film::new(w, h).expect("the camera's size is a valid film size");
    let mut stats = vec![MutationStats::default(); names.len()];
    let (mut done, mut stuck_chains) = (0u64, 0usize);
    let mut rays = crate::render::scene::rays_on_this_thread() - rays_at_start;
    let mut diagnostics = Vec::new();
    for (f, s, d, st, r, t) in &groups {
        rays += r;
        diagnostics.extend(t.iter().copied());
        film.merge(f).expect("same size");
        for (a, b) in stats.iter_mut().zip(s) {
            a.merge(b);
        }
        done += d;
        stuck_chains += st;
    }
    film.scale(if done > 0 {
        boot.b * (w * h) as f64 / done as f64
    } else {
        0.0
    });
    // 4. The direct lighting, if it is left out of the chains.
    if let Some(spp) = cfg.direct_spp {
        let direct = crate::render::integrators::bdpt::render_bdpt_with(
            scene,
            spp,
            Some(1),
            cfg.seed,
            &|_| {},
            cancel,
        );
        film.merge(&direct.film).expect("same size");
        rays += direct.rays;
    }
    Ok(MltRender {
        film,
        b: boot.b,
        b_std_error: boot.b_std_error,
        mutations: done,
        stats: names.into_iter().zip(stats).collect(),
        stuck_chains,
        rays,
        diagnostics: {
            diagnostics.sort_by_key(|d| d.0);
            diagnostics.into_iter().map(|d| d.1).collect()
        },
        complete: done == cfg.mutations && !cancel.load(Ordering::Relaxed),
    })
}
// ANCHOR_END: render_mlt
