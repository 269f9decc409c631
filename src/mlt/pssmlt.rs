//! Metropolis light transport in primary sample space, on bidirectional path tracing: a
//! chain's state is a [`PrimarySample`], and an [`Integrand`] turns its numbers into
//! contributions on the image, as one whole BDPT sample ([`Kelemen`]) or as one strategy of
//! one depth ([`Multiplexed`]). [`render_pss`] runs the chains and says what they estimate.
//! Book: chapter 5, *Primary sample space* and *PSSMLT and multiplexed MLT in code*.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use glam::DVec3;
use rayon::prelude::*;

use crate::film::{Film, luminance};
use crate::mcmc::chain::{Chain, MutationStats, Target};
use crate::mcmc::recording::{Recorder, Recording};
use crate::mlt::driver::{DIAGNOSED_CHAINS, MltError, render_direct, render_smooth};
use crate::mlt::path_space::MAX_VERTICES;
use crate::mlt::primary_sample::{
    CAMERA_STREAM, CONNECTION_STREAM, LIGHT_STREAM, PrimarySample, SmallStep, pss_mutations,
};
use crate::render::integrators::bdpt::{
    Bdpt, Subpaths, connect, first_specular, generate_camera_subpath, generate_light_subpath,
    mis_weight,
};
use crate::render::scene::{Scene, counting_rays};
use crate::render::vertex::Vertex;
use crate::rng::{self, Sampler};
use crate::stats::autocorr::{Iat, integrated_autocorrelation_time};
use crate::stats::sum::CompensatedSum;

mod bootstrap;

use bootstrap::{B_STREAMS, START_STREAM};
pub use bootstrap::{PssBootstrap, allocate};

/// A contribution (RGB) and the image point `(u, v)` in pixels it lands on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Splat {
    /// Image point, horizontal.
    pub u: f64,
    /// Image point, vertical.
    pub v: f64,
    /// The contribution.
    pub l: DVec3,
}

/// What a chain over primary samples computes from its numbers.
pub trait Integrand: Sync {
    /// The number of parts path space is split into, each with its own chains and `b`.
    fn parts(&self) -> usize;

    /// A short name of part `p` for reports.
    fn part_name(&self, p: usize) -> String;

    /// Fills `splats` (cleared first) with the contributions the numbers of `x` give in part
    /// `part`, using `paths` as scratch.
    fn evaluate(
        &self,
        part: usize,
        x: &mut PrimarySample,
        paths: &mut Subpaths,
        splats: &mut Vec<Splat>,
    );

    /// Estimates every part's `b_p` from `samples` samples of some better estimator than
    /// the chains' own uniform points; `None` (the default): from those points.
    fn estimate_b(&self, _samples: usize, _seed: u64) -> Option<BEstimate> {
        None
    }
}

/// Estimates of the parts' `b_p`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BEstimate {
    /// Per part: `b_p`.
    pub b: Vec<f64>,
    /// Per part: its standard error.
    pub b_std_error: Vec<f64>,
    /// The mean luminance of the paths in no part (longer than the last).
    pub beyond: f64,
    /// Samples with a NaN or infinite contribution (left out).
    pub invalid: u64,
    /// Rays the samples traced.
    pub rays: u64,
}

/// A uniform image point from the first two numbers of a stream.
fn image_point(scene: &Scene, s: &mut impl Sampler) -> (f64, f64) {
    let [a, b] = s.next_2d();
    (
        a * scene.camera.width() as f64,
        b * scene.camera.height() as f64,
    )
}

/// Draws a whole BDPT sample's image point and camera subpath from the camera stream of
/// `x`, and its light subpath from the light stream; returns the image point.
fn bdpt_subpaths(bdpt: &Bdpt, x: &mut PrimarySample, paths: &mut Subpaths) -> (f64, f64) {
    let scene = bdpt.scene;
    let mut s = x.stream(CAMERA_STREAM);
    let uv = image_point(scene, &mut s);
    generate_camera_subpath(
        scene,
        &scene.camera,
        uv,
        bdpt.max_depth,
        &mut s,
        &mut paths.camera,
    );
    drop(s);
    let mut s = x.stream(LIGHT_STREAM);
    generate_light_subpath(
        scene,
        &bdpt.lights,
        bdpt.max_depth,
        &mut s,
        &mut paths.light,
    );
    uv
}

// ANCHOR: chain_paths
/// The paths the chains render.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum ChainPaths {
    /// Every path.
    #[default]
    All,
    /// Only the paths with at least one specular vertex (a mirror, a dielectric): the
    /// others, smooth, are left to the path tracer on the side.
    Specular,
}

impl ChainPaths {
    /// Whether strategy `(s, t)` of two subpaths whose first specular vertices are
    /// `first = (camera, light)` ([`first_specular`]) makes a path the chains render. The
    /// class is the path's: every strategy of a path agrees, so the MIS weights of the
    /// strategies kept still sum to one on each path kept.
    pub fn keeps(self, first: (usize, usize), (s, t): (usize, usize)) -> bool {
        match self {
            ChainPaths::All => true,
            ChainPaths::Specular => first.0 < t || first.1 < s,
        }
    }

    /// The name used on the command line and in `summary.json`.
    pub fn name(self) -> &'static str {
        match self {
            ChainPaths::All => "all",
            ChainPaths::Specular => "specular",
        }
    }
}
// ANCHOR_END: chain_paths

/// The first specular vertices of the two subpaths of `paths`, `(camera, light)`, as
/// [`ChainPaths::keeps`] takes them; none looked for if the chains render every path.
fn first_speculars(scene: &Scene, which: ChainPaths, paths: &Subpaths) -> (usize, usize) {
    match which {
        ChainPaths::All => (0, 0),
        ChainPaths::Specular => (
            first_specular(scene, &paths.camera),
            first_specular(scene, &paths.light),
        ),
    }
}

/// Kelemen's PSSMLT (Kelemen et al. 2002): the numbers are one whole BDPT sample, a camera
/// and a light subpath joined by every strategy; the target is the luminance of the sum of
/// its MIS-weighted contributions.
#[derive(Clone, Debug)]
pub struct Kelemen<'a> {
    /// The bidirectional path tracer (its `max_depth` bounds the subpaths).
    pub bdpt: Bdpt<'a>,
    /// The smallest depth (bounces) the chains render: shallower strategies are left to
    /// another estimator (0: every path).
    pub min_depth: usize,
    /// The paths the chains render (the others are left to another estimator).
    pub paths: ChainPaths,
}

// ANCHOR: kelemen
impl Integrand for Kelemen<'_> {
    fn parts(&self) -> usize {
        1
    }

    fn part_name(&self, _p: usize) -> String {
        "all".into()
    }

    fn evaluate(
        &self,
        _part: usize,
        x: &mut PrimarySample,
        paths: &mut Subpaths,
        splats: &mut Vec<Splat>,
    ) {
        splats.clear();
        let uv = bdpt_subpaths(&self.bdpt, x, paths);
        // Every strategy of depth min_depth or more making a path of the chains' class:
        // light tracing lands anywhere, the rest at the image point
        let first = first_speculars(self.bdpt.scene, self.paths, paths);
        let mut own = DVec3::ZERO;
        self.bdpt.for_each_strategy_from(
            self.min_depth,
            paths,
            &mut |st, c, w| match c.image_point {
                _ if !self.paths.keeps(first, st) => {}
                Some((u, v)) => splats.push(Splat { u, v, l: c.l * w }),
                None => own += c.l * w,
            },
        );
        if own != DVec3::ZERO {
            splats.push(Splat {
                u: uv.0,
                v: uv.1,
                l: own,
            });
        }
    }
}
// ANCHOR_END: kelemen

/// Multiplexed MLT (Hachisuka et al. 2014, as pbrt-v4 uses it): path space is split by
/// depth (edges minus one) into parts, each with its own chains; a sample of depth `d`
/// chooses one of its `d + 2` strategies `(s, t)` by a number of the connection stream,
/// builds subpaths of exactly `t` and `s` vertices, and contributes that strategy's
/// MIS-weighted contribution times `d + 2` (the inverse of the probability of choosing it).
#[derive(Clone, Debug)]
pub struct Multiplexed<'a> {
    /// The bidirectional path tracer (its `max_depth` is not used: depths are parts).
    pub bdpt: Bdpt<'a>,
    /// The largest depth (bounces); parts are the depths `0..=max_depth`.
    pub max_depth: u32,
    /// The smallest depth the chains render: shallower parts get no light and no chains
    /// (left to another estimator).
    pub min_depth: usize,
}

// ANCHOR: multiplexed
impl Integrand for Multiplexed<'_> {
    fn parts(&self) -> usize {
        self.max_depth as usize + 1
    }

    fn part_name(&self, p: usize) -> String {
        format!("depth {p}")
    }

    fn evaluate(
        &self,
        depth: usize,
        x: &mut PrimarySample,
        paths: &mut Subpaths,
        splats: &mut Vec<Splat>,
    ) {
        let bdpt = &self.bdpt;
        let (scene, cam) = (bdpt.scene, &bdpt.scene.camera);
        splats.clear();
        if depth < self.min_depth {
            return;
        }
        // 1. The strategy (s, t), s + t = depth + 2, t ≥ 1, from the connection stream
        let n = depth + 2;
        let u = x.stream(CONNECTION_STREAM).next_1d();
        let s = ((u * n as f64) as usize).min(n - 1);
        let t = n - s;
        // 2. A camera subpath of exactly t vertices (the pinhole alone for light tracing)
        let mut uv = None;
        let mut cs = x.stream(CAMERA_STREAM);
        if t >= 2 {
            let p = image_point(scene, &mut cs);
            let d = Some(t as u32 - 2);
            if generate_camera_subpath(scene, cam, p, d, &mut cs, &mut paths.camera) < t {
                return;
            }
            uv = Some(p);
        } else {
            paths.camera.clear();
            paths.camera.push(Vertex::camera(cam.origin()));
        }
        drop(cs);
        // 3. A light subpath of exactly s vertices
        let mut ls = x.stream(LIGHT_STREAM);
        if s >= 1 {
            let d = Some(s as u32 - 1);
            if generate_light_subpath(scene, &bdpt.lights, d, &mut ls, &mut paths.light) < s {
                return;
            }
        } else {
            paths.light.clear();
        }
        drop(ls);
        // 4. The strategy's weighted contribution over the probability of choosing it
        let (zs, ys) = (&paths.camera[..t], &paths.light[..s]);
        let Some(c) = connect(scene, cam, zs, ys) else {
            return;
        };
        let w = mis_weight(scene, &bdpt.lights, cam, zs, ys);
        let Some((u, v)) = c.image_point.or(uv) else {
            return;
        };
        splats.push(Splat {
            u,
            v,
            l: c.l * (w * n as f64),
        });
    }

    /// `b_d` from whole BDPT samples (unbounded, Russian roulette): the luminance of each
    /// sample's weighted contributions of depth `d`. This uses every strategy of a sample
    /// where a uniform point of depth `d` uses one.
    fn estimate_b(&self, samples: usize, seed: u64) -> Option<BEstimate> {
        let bdpt = Bdpt {
            max_depth: None,
            ..self.bdpt.clone()
        };
        let parts = self.parts();
        // Fixed chunks summed in order: the result does not depend on the threads
        const CHUNK: usize = 1024;
        type Sums = (Vec<(CompensatedSum, CompensatedSum)>, u64, u64);
        let chunks: Vec<Sums> = (0..samples.div_ceil(CHUNK))
            .into_par_iter()
            .map_init(
                || (Subpaths::default(), vec![0.0; parts + 1]),
                |(paths, per_depth), k| {
                    let mut sums = vec![(CompensatedSum::ZERO, CompensatedSum::ZERO); parts + 1];
                    let mut invalid = 0;
                    let ((), rays) = counting_rays(|| {
                        for i in k * CHUNK..((k + 1) * CHUNK).min(samples) {
                            let stream = rng::stream(seed, B_STREAMS + i as u64);
                            bdpt_subpaths(&bdpt, &mut PrimarySample::new(stream), paths);
                            per_depth.fill(0.0);
                            let min = self.min_depth;
                            bdpt.for_each_strategy_from(min, paths, &mut |(s, t), c, w| {
                                per_depth[(s + t - 2).min(parts)] +=
                                    luminance((c.l * w).to_array());
                            });
                            if per_depth.iter().all(|f| f.is_finite()) {
                                for (sum, &f) in sums.iter_mut().zip(per_depth.iter()) {
                                    sum.0.add(f);
                                    sum.1.add(f * f);
                                }
                            } else {
                                invalid += 1;
                            }
                        }
                    });
                    (sums, invalid, rays)
                },
            )
            .collect();
        let mut total = vec![(CompensatedSum::ZERO, CompensatedSum::ZERO); parts + 1];
        let mut est = BEstimate::default();
        for (sums, invalid, rays) in &chunks {
            for (t, s) in total.iter_mut().zip(sums) {
                t.0.merge(&s.0);
                t.1.merge(&s.1);
            }
            est.invalid += invalid;
            est.rays += rays;
        }
        for (d, (sum, sum2)) in total.iter().enumerate() {
            let (b, se) = mean_and_std_error(sum.value(), sum2.value(), samples);
            if d < parts {
                est.b.push(b);
                est.b_std_error.push(se);
            } else {
                est.beyond = b;
            }
        }
        Some(est)
    }
}
// ANCHOR_END: multiplexed

/// The mean of `n` numbers and its standard error from their sum and sum of squares.
fn mean_and_std_error(sum: f64, sum2: f64, n: usize) -> (f64, f64) {
    let n = n.max(1) as f64;
    let mean = sum / n;
    let var = (sum2 / n - mean * mean).max(0.0) * n / (n - 1.0).max(1.0);
    (mean, (var / n).sqrt())
}

/// A chain's state: the numbers and what they gave.
#[derive(Clone, Debug)]
pub struct PssPath {
    /// The numbers.
    pub x: PrimarySample,
    /// Their contributions.
    pub splats: Vec<Splat>,
    /// The target `F`: the luminance of all contributions together.
    pub lum: f64,
    paths: Subpaths,
}

impl PssPath {
    /// The state of the numbers `x`, not yet evaluated.
    pub fn new(x: PrimarySample) -> PssPath {
        PssPath {
            x,
            splats: Vec::new(),
            lum: 0.0,
            paths: Subpaths::default(),
        }
    }

    /// Evaluates the numbers in part `part` and returns the target.
    pub fn evaluate(&mut self, integrand: &impl Integrand, part: usize) -> f64 {
        integrand.evaluate(part, &mut self.x, &mut self.paths, &mut self.splats);
        self.lum = self.splats.iter().map(|s| luminance(s.l.to_array())).sum();
        self.lum
    }

    /// The share of the target that lands in the image's top half (rows above `top`).
    pub fn top_share(&self, top: f64) -> f64 {
        if self.lum > 0.0 {
            let up: f64 = self
                .splats
                .iter()
                .filter(|s| s.v < top)
                .map(|s| luminance(s.l.to_array()))
                .sum();
            up / self.lum
        } else {
            0.0
        }
    }
}

impl AsRef<PrimarySample> for PssPath {
    fn as_ref(&self) -> &PrimarySample {
        &self.x
    }
}

impl AsMut<PrimarySample> for PssPath {
    fn as_mut(&mut self) -> &mut PrimarySample {
        &mut self.x
    }
}

/// The chain's target in one part.
struct PssTarget<'i, I> {
    integrand: &'i I,
    part: usize,
}

impl<I: Integrand> Target<PssPath> for PssTarget<'_, I> {
    fn f(&self, x: &PssPath) -> f64 {
        x.lum
    }

    #[inline]
    fn eval(&self, y: &mut PssPath) -> f64 {
        y.evaluate(self.integrand, self.part)
    }
}

// ANCHOR: pss_recorder
/// Splats each contribution `c` of a recorded state with weight `w` as `w c / (F + m)`,
/// and, with large-step MIS (`large`), each large step's proposal once more as an
/// independent sample, `w c / (F + m)`. `m = b_p (p_large + n_p / N_p)` counts the
/// uniform samples of both kinds; with no MIS (`m = 0`): `w c / F`.
struct PssRecorder<'f> {
    film: &'f mut Film,
    m: f64,
    large: bool,
}

impl PssRecorder<'_> {
    #[inline]
    fn splat(&mut self, x: &PssPath, w: f64) {
        if w > 0.0 && x.lum > 0.0 {
            let k = w / (x.lum + self.m);
            for s in &x.splats {
                self.film.splat(s.u, s.v, s.l.to_array(), k);
            }
        }
    }
}

impl Recorder<PssPath> for PssRecorder<'_> {
    #[inline]
    fn record(&mut self, x: &PssPath, w: f64) {
        self.splat(x, w);
    }

    #[inline]
    fn proposed(&mut self, y: &PssPath, w: f64) {
        if self.large && y.x.large_step {
            self.splat(y, w);
        }
    }
}
// ANCHOR_END: pss_recorder

/// What a primary-sample render does.
#[derive(Clone, Debug)]
pub struct PssConfig {
    /// Mutations in all chains together.
    pub mutations: u64,
    /// Chains in all parts together (at least one per part with light).
    pub chains: usize,
    /// Uniform points of the bootstrap, over all parts together (split evenly).
    pub bootstrap: usize,
    /// The largest number of bounces (`None`: unbounded for PSSMLT, ended by Russian
    /// roulette; for MMLT the path space's longest paths, [`MAX_VERTICES`] vertices).
    pub max_depth: Option<u32>,
    /// The probability of a large step.
    pub p_large: f64,
    /// The small step's sizes.
    pub small: SmallStep,
    /// Expected values (default) or plain recording.
    pub recording: Recording,
    /// Kelemen's multiple importance sampling of the large steps: each large step's
    /// proposal also counts as a uniform sample, and every sample is weighted by the
    /// balance heuristic of the two estimators (see the module's notes).
    pub large_step_mis: bool,
    /// The chains' start points (uniform points of their part, already evaluated) counted
    /// as uniform samples of the same MIS too, beside the large steps.
    pub bootstrap_mis: bool,
    /// Render the direct lighting (paths of one or two edges) separately by the path tracer
    /// with this many samples per pixel, and only the longer paths by the chains (`None`:
    /// the chains render every path).
    pub direct_spp: Option<usize>,
    /// The paths the chains render; with [`ChainPaths::Specular`] the path tracer on the
    /// side (`direct_spp`, which must then be set) renders, beside the direct lighting,
    /// every path with no specular vertex.
    pub chain_paths: ChainPaths,
    /// The seed of all streams.
    pub seed: u64,
}

impl PssConfig {
    /// The defaults: `mutations` in 1024 chains from 100,000 bootstrap points, large steps
    /// with probability 0.3 and counted as uniform samples too (large-step MIS), Kelemen's
    /// small step, every path rendered by the chains.
    pub fn new(mutations: u64, seed: u64) -> PssConfig {
        PssConfig {
            mutations,
            chains: 1024,
            bootstrap: 100_000,
            max_depth: None,
            p_large: 0.3,
            small: SmallStep::KELEMEN,
            recording: Recording::ExpectedValues,
            large_step_mis: true,
            bootstrap_mis: true,
            direct_spp: None,
            chain_paths: ChainPaths::All,
            seed,
        }
    }
}

/// One part's share of a render.
#[derive(Clone, Debug)]
pub struct PartReport {
    /// Its name ("all", "depth 3").
    pub name: String,
    /// Its `b_p`.
    pub b: f64,
    /// The standard error of `b_p`.
    pub b_std_error: f64,
    /// Its chains.
    pub chains: u64,
    /// Its mutations made.
    pub mutations: u64,
}

/// A primary-sample render and what it measured.
#[derive(Clone, Debug)]
pub struct PssRender {
    /// The image (linear RGB).
    pub film: Film,
    /// `b = Σ b_p`, the image's mean luminance.
    pub b: f64,
    /// Its standard error.
    pub b_std_error: f64,
    /// Per part.
    pub parts: Vec<PartReport>,
    /// The mutations made.
    pub mutations: u64,
    /// Per mutation: its name and counts (NaN or infinite targets are its `invalid`).
    pub stats: Vec<(String, MutationStats)>,
    /// The samples that estimated `b` (uniform points per part, or whole BDPT samples).
    pub bootstrap: usize,
    /// The bootstrap's wall-clock seconds (start points included).
    pub bootstrap_seconds: f64,
    /// The mean luminance of paths in no part (longer than the last depth): not rendered.
    pub b_beyond: f64,
    /// The `b_p` of parts with light whose chains found no start point: not rendered.
    pub b_without_start: f64,
    /// Bootstrap samples or points with a NaN or infinite target (left out).
    pub bootstrap_invalid: u64,
    /// Start points that carried no light.
    pub bootstrap_zero: u64,
    /// Chains whose proposals were all rejected.
    pub stuck_chains: usize,
    /// Start points (with light or not) counted as uniform samples of the MIS.
    pub uniform_points: u64,
    /// Rays traced.
    pub rays: u64,
    /// For the first [`DIAGNOSED_CHAINS`] chains of the brightest part (after depth 0, the
    /// emitters seen directly, if there are parts): the integrated autocorrelation time of
    /// the share of the target landing in the image's top half.
    pub diagnostics: Vec<Option<Iat>>,
    /// False if cancelled before the end.
    pub complete: bool,
}

/// The chains of a part are dealt to at most this many groups, each with its own film.
const GROUPS: usize = 16;

/// What one group of chains returns: its film, its counts per mutation, mutations made,
/// stuck chains, rays, and its diagnosed chains' series statistics.
type Group = (
    Film,
    Vec<MutationStats>,
    u64,
    usize,
    u64,
    Vec<(usize, Option<Iat>)>,
);

// ANCHOR: render_pss
/// Renders `scene` with chains over primary samples evaluated by `integrand`. `progress` is
/// called with the number of mutations done after each batch; `cancel` stops the chains
/// (the parts rendered so far are returned, `complete` false). A scene where the bootstrap
/// finds no light gives a black image with `b = 0`. Errors on empty or invalid settings.
///
/// **The estimate.** Part `p` with `b_p` = the mean target of a uniform point (from the
/// bootstrap) and `N_p` recorded steps contributes `b_p P / N_p Σ_i c / F(x_i)` for each
/// contribution `c` of each recorded state `x_i` (`F` its target, `P` the pixel count), into
/// the pixel it lands on. Chains and mutations are dealt to the parts in proportion to
/// `b_p`, at least one chain to every part that the bootstrap found light in.
///
/// **Large-step MIS** (Kelemen et al. 2002, section 4). A large step's proposal `y` is a
/// uniform point, whatever the chain's state: `N_p p_large` of them (on average) are an
/// estimator of their own, with density 1, beside the `N_p` states of density `F / b_p`.
/// The balance heuristic over the two sample sets weights a sample `z` of either by
/// `1 / (N_p (p_large + F(z) / b_p))` in place of `c / F(z)` over the two densities'
/// weighted sum; with expected values, a step records `x` with `1 - a` and `y` with `a`,
/// plus 1 if `y` is a large step. Each of the two estimators is unbiased for its share of
/// the integral (the uniform one exactly, the chains' as the plain estimate is), and the
/// two shares' weights sum to one at every point, so their sum estimates the image. Where
/// `F` is small against `b_p p_large` the estimate is the uniform sampler's, where it is
/// large the chains'. Multiplexed MLT does this per depth, with each depth's `b_d`, `N_d`
/// and its one-strategy uniform points. The `n_p` uniform points the chains' start points
/// are drawn from are a third set of density 1, evaluated already: counted too, the weight
/// is `1 / (N_p (p_large + n_p / N_p + F(z) / b_p))`, and each point is recorded once.
///
/// **Reproducible.** Chain `i` has its own stream; within a part the chains are dealt to
/// groups with a film each, merged in group order, so the image does not depend on the
/// number of threads.
pub fn render_pss<I: Integrand>(
    scene: &Scene,
    integrand: &I,
    cfg: &PssConfig,
    progress: &(dyn Fn(u64) + Sync),
    cancel: &AtomicBool,
) -> Result<PssRender, MltError> {
    if cfg.chains == 0 || cfg.bootstrap < 2 * integrand.parts() {
        return Err(MltError(format!(
            "primary-sample MLT needs at least one chain and two bootstrap points per part ({} parts), got {} and {}",
            integrand.parts(),
            cfg.chains,
            cfg.bootstrap
        )));
    }
    if !(0.0..=1.0).contains(&cfg.p_large) {
        return Err(MltError(format!(
            "the large-step probability {} is not in [0, 1]",
            cfg.p_large
        )));
    }
    let (w, h) = (
        scene.camera.width() as usize,
        scene.camera.height() as usize,
    );
    // 1. The bootstrap: each part's b and its chains' starts; chains and mutations per part
    let boot_start = Instant::now();
    let mut boot = PssBootstrap::run(integrand, cfg.bootstrap, cfg.seed);
    let chains = allocate(&boot.b, cfg.chains as u64, 1);
    boot.prepare_starts(integrand, &chains);
    let bootstrap_seconds = boot_start.elapsed().as_secs_f64();
    let mutations: Vec<u64> = allocate(&boot.b, cfg.mutations, 1)
        .iter()
        .zip(&chains)
        .map(|(&m, &c)| m.max(c))
        .collect();
    // Depth 0 of multiplexed MLT is the emitters seen directly: leave it out of the choice
    let brightest = (usize::from(boot.b.len() > 1)..boot.b.len())
        .max_by(|&a, &b| boot.b[a].total_cmp(&boot.b[b]))
        .unwrap_or(0);
    let mix = pss_mutations(cfg.small, cfg.p_large);
    let names: Vec<String> = mix
        .iter()
        .map(|(_, m)| crate::mcmc::chain::Mutation::<PssPath>::name(m).to_string())
        .collect();
    let mut film = Film::new(w, h).expect("the camera's size is a valid film size");
    let mut stats = vec![MutationStats::default(); names.len()];
    let (mut done, mut stuck_chains) = (0u64, 0usize);
    // Every piece counted where it ran: the bootstrap and the groups.
    let mut rays = boot.rays;
    let mut diagnostics = Vec::new();
    let mut parts = Vec::new();
    let mut first_chain = 0u64;
    let mut b_without_start = 0.0;
    let mut uniform_points = 0u64;
    for p in 0..integrand.parts() {
        let (n_chains, n_mutations) = (chains[p], mutations[p]);
        let offset = first_chain;
        first_chain += n_chains;
        if n_chains == 0 || cancel.load(Ordering::Relaxed) {
            parts.push(PartReport {
                name: integrand.part_name(p),
                b: boot.b[p],
                b_std_error: boot.b_std_error[p],
                chains: 0,
                mutations: 0,
            });
            continue;
        }
        // 2. This part's chains, group by group
        let groups = GROUPS.min(n_chains as usize);
        let per_chain = n_mutations / n_chains;
        let extra = n_mutations % n_chains;
        // The uniform samples beside the N_p states: large steps and start points
        let points = if cfg.bootstrap_mis { boot.points(p) } else { 0 };
        let large = if cfg.large_step_mis { cfg.p_large } else { 0.0 };
        let m = boot.b[p] * (large + points as f64 / n_mutations as f64);
        let results: Vec<Group> = (0..groups)
            .into_par_iter()
            .map(|g| -> Result<Group, MltError> {
                let rays0 = crate::render::scene::rays_on_this_thread();
                let mut film = Film::new(w, h).expect("the camera's size is a valid film size");
                let mut stats = vec![MutationStats::default(); names.len()];
                let (mut done, mut stuck) = (0u64, 0usize);
                let mut tau = Vec::new();
                for c in (g as u64..n_chains).step_by(groups) {
                    let rng = rng::stream(cfg.seed, offset + c);
                    // Start points stratified over the chains of the part
                    let u = rng::systematic(cfg.seed, START_STREAM + p as u64, c, n_chains);
                    let Some(x0) = boot.draw(integrand, p, u) else {
                        continue;
                    };
                    let target = PssTarget { integrand, part: p };
                    let mut ch = Chain::new(target, mix.clone(), x0, rng)
                        .map_err(|e| MltError(format!("chain {}: {e}", offset + c)))?;
                    ch.set_recording(cfg.recording);
                    let n = per_chain + u64::from(c < extra);
                    let mut rec = PssRecorder {
                        film: &mut film,
                        m,
                        large: cfg.large_step_mis,
                    };
                    let diagnosed = p == brightest && (c as usize) < DIAGNOSED_CHAINS;
                    let mut series = Vec::new();
                    let top = h as f64 / 2.0;
                    let mut left = n;
                    while left > 0 && !cancel.load(Ordering::Relaxed) {
                        let batch = left.min(4096);
                        if diagnosed {
                            for _ in 0..batch {
                                ch.step(&mut rec);
                                series.push(ch.state().top_share(top));
                            }
                        } else {
                            ch.run(batch, &mut rec);
                        }
                        left -= batch;
                        progress(batch);
                    }
                    if diagnosed {
                        tau.push((c as usize, integrated_autocorrelation_time(&series).ok()));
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
        // 3. Merge in group order and scale by b_p P / N_p
        let mut part_film = Film::new(w, h).expect("the camera's size is a valid film size");
        let mut part_done = 0;
        for (f, s, d, st, r, t) in &results {
            part_film.merge(f).expect("same size");
            for (a, b) in stats.iter_mut().zip(s) {
                a.merge(b);
            }
            part_done += d;
            stuck_chains += st;
            rays += r;
            diagnostics.extend(t.iter().copied());
        }
        if part_done > 0 {
            part_film.scale(boot.b[p] * (w * h) as f64 / part_done as f64);
            film.merge(&part_film).expect("same size");
        }
        // The start points as uniform samples, weighted as the chains' planned states are
        if points > 0 {
            let mut uniform = Film::new(w, h).expect("the camera's size is a valid film size");
            boot.splat_points(p, &mut uniform, m);
            uniform.scale(boot.b[p] * (w * h) as f64 / n_mutations as f64);
            film.merge(&uniform).expect("same size");
            uniform_points += points as u64;
        }
        if part_done == 0 && !cancel.load(Ordering::Relaxed) {
            b_without_start += boot.b[p];
        }
        done += part_done;
        parts.push(PartReport {
            name: integrand.part_name(p),
            b: boot.b[p],
            b_std_error: boot.b_std_error[p],
            chains: n_chains,
            mutations: part_done,
        });
    }
    let planned: u64 = mutations.iter().sum();
    Ok(PssRender {
        film,
        b: boot.b.iter().sum(),
        b_std_error: boot.b_std_error.iter().map(|s| s * s).sum::<f64>().sqrt(),
        parts,
        mutations: done,
        stats: names.into_iter().zip(stats).collect(),
        bootstrap: boot.samples,
        bootstrap_seconds,
        b_beyond: boot.beyond,
        b_without_start,
        bootstrap_invalid: boot.invalid,
        bootstrap_zero: boot.zero,
        stuck_chains,
        uniform_points,
        rays,
        diagnostics: {
            diagnostics.sort_by_key(|d| d.0);
            diagnostics.into_iter().map(|d| d.1).collect()
        },
        complete: done == planned && !cancel.load(Ordering::Relaxed),
    })
}
// ANCHOR_END: render_pss

/// Renders `scene` by Kelemen's PSSMLT; see [`render_pss`].
pub fn render_pssmlt(
    scene: &Scene,
    cfg: &PssConfig,
    progress: &(dyn Fn(u64) + Sync),
    cancel: &AtomicBool,
) -> Result<PssRender, MltError> {
    let integrand = Kelemen {
        bdpt: Bdpt::new(scene, cfg.max_depth, cfg.seed),
        min_depth: direct_depth(cfg),
        paths: cfg.chain_paths,
    };
    with_direct(scene, cfg, cfg.max_depth, cancel, || {
        render_pss(scene, &integrand, cfg, progress, cancel)
    })
}

/// The smallest depth the chains render: 2 if the direct lighting is rendered on the side.
fn direct_depth(cfg: &PssConfig) -> usize {
    if cfg.direct_spp.is_some() { 2 } else { 0 }
}

// ANCHOR: with_direct
/// Runs `render` and, if `cfg` asks for it, adds what the path tracer renders on the side
/// with `cfg.direct_spp` samples per pixel: the direct lighting (paths of at most one
/// bounce) and, if the chains render only the paths with a specular vertex, every path
/// without one too, of at most `max_depth` bounces (`None`: unbounded). Errors if the
/// chains leave paths to a path tracer that is not asked for.
fn with_direct(
    scene: &Scene,
    cfg: &PssConfig,
    max_depth: Option<u32>,
    cancel: &AtomicBool,
    render: impl FnOnce() -> Result<PssRender, MltError>,
) -> Result<PssRender, MltError> {
    let Some(spp) = cfg.direct_spp else {
        if cfg.chain_paths != ChainPaths::All {
            return Err(MltError(format!(
                "chains that render only the {} paths need the path tracer on the side for the others (direct lighting samples per pixel at least 1)",
                cfg.chain_paths.name()
            )));
        }
        return render();
    };
    let direct = match cfg.chain_paths {
        ChainPaths::All => render_direct(scene, spp, cfg.seed, cancel),
        ChainPaths::Specular => render_smooth(scene, spp, max_depth, cfg.seed, cancel),
    };
    let mut r = render()?;
    r.film.merge(&direct.film).expect("same size");
    r.rays += direct.rays;
    r.complete &= direct.complete;
    Ok(r)
}
// ANCHOR_END: with_direct

/// The largest depth multiplexed MLT renders when none is given: the path space's.
pub const MMLT_MAX_DEPTH: u32 = MAX_VERTICES as u32 - 2;

/// Renders `scene` by multiplexed MLT with depths up to `cfg.max_depth` (default
/// [`MMLT_MAX_DEPTH`]); see [`render_pss`].
pub fn render_mmlt(
    scene: &Scene,
    cfg: &PssConfig,
    progress: &(dyn Fn(u64) + Sync),
    cancel: &AtomicBool,
) -> Result<PssRender, MltError> {
    if cfg.chain_paths != ChainPaths::All {
        return Err(MltError(format!(
            "multiplexed MLT's chains render every path, not only the {} ones",
            cfg.chain_paths.name()
        )));
    }
    let max_depth = cfg.max_depth.unwrap_or(MMLT_MAX_DEPTH);
    let integrand = Multiplexed {
        bdpt: Bdpt::new(scene, None, cfg.seed),
        max_depth,
        min_depth: direct_depth(cfg),
    };
    with_direct(scene, cfg, Some(max_depth), cancel, || {
        render_pss(scene, &integrand, cfg, progress, cancel)
    })
}
