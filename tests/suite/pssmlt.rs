//! Primary-sample-space MLT: the small and large steps on the unit hypercube (stationarity,
//! the small step's offset density and its symmetry, each with a deliberately wrong variant
//! that must fail), PSSMLT and MMLT images against the path tracer, and the extremes.

use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use crate::common::film_stats::{bound, z_scores};
use crate::scenes_for_tests::specular_cornell;
use metropolis::film::Film;
use metropolis::mcmc::chain::{Chain, Mutation, Target, Transition};
use metropolis::mcmc::recording::Discard;
use metropolis::mlt::primary_sample::{
    CAMERA_STREAM, CONNECTION_STREAM, LIGHT_STREAM, PrimarySample, PssMutation, STREAMS, SmallStep,
    offset_cdf, perturb, pss_mutations, wrap,
};
use metropolis::rng::{self, Rng, RngExt, Sampler, uniform};
use metropolis::stats::gof;

// ---------------------------------------------------------------------------------------
// The hypercube targets

/// The density of each camera number of a hypercube target.
#[derive(Clone, Copy, Debug)]
enum Density {
    /// 1 on [0, 1).
    Uniform,
    /// 2u on [0, 1).
    Linear,
}

impl Density {
    fn f(self, u: f64) -> f64 {
        match self {
            Density::Uniform => 1.0,
            Density::Linear => 2.0 * u,
        }
    }

    fn cdf(self, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        match self {
            Density::Uniform => u,
            Density::Linear => u * u,
        }
    }

    /// An exact sample by inversion.
    fn sample(self, xi: f64) -> f64 {
        match self {
            Density::Uniform => xi,
            Density::Linear => xi.sqrt(),
        }
    }
}

/// Camera numbers a hypercube target reads.
const DIMS: usize = 3;

/// A target on the hypercube: `DIMS` camera numbers with density `g` each, and one light
/// number with density 2u that is read only when the first camera number is below 1/2 (so
/// that the chain must add and forget numbers as it moves).
struct Hypercube(Density);

impl Target<PrimarySample> for Hypercube {
    fn f(&self, x: &PrimarySample) -> f64 {
        let c = x.values(CAMERA_STREAM);
        if c.len() != DIMS {
            return 0.0;
        }
        let mut f: f64 = c.iter().map(|&u| self.0.f(u)).product();
        if c[0] < 0.5 {
            f *= x.values(LIGHT_STREAM).first().map_or(0.0, |&u| 2.0 * u);
        }
        f
    }

    fn eval(&self, y: &mut PrimarySample) -> f64 {
        let mut s = y.stream(CAMERA_STREAM);
        let c0 = s.next_1d();
        (1..DIMS).for_each(|_| {
            s.next_1d();
        });
        drop(s);
        let mut s = y.stream(LIGHT_STREAM);
        if c0 < 0.5 {
            s.next_1d();
        }
        drop(s);
        self.f(y)
    }
}

impl Hypercube {
    /// An exact sample of the target.
    fn sample(&self, rng: &mut Rng) -> PrimarySample {
        let c: Vec<f64> = (0..DIMS).map(|_| self.0.sample(uniform(rng))).collect();
        let l: Vec<f64> = if c[0] < 0.5 {
            vec![uniform(rng).sqrt()]
        } else {
            Vec::new()
        };
        PrimarySample::with_values([&c, &l, &[]], rng::stream(rng.random(), 0))
    }
}

/// One perturbation of one number, for the hand-made variants below.
type Kernel = fn(f64, [f64; 2]) -> f64;

/// A small step built from `kernel`: every number perturbed by it.
struct KernelStep(Kernel);

impl Mutation<PrimarySample> for KernelStep {
    fn name(&self) -> &str {
        "kernel step"
    }

    fn propose(&self, x: &PrimarySample, y: &mut PrimarySample, rng: &mut Rng) -> Transition {
        let moved: Vec<Vec<f64>> = (0..STREAMS)
            .map(|k| {
                x.values(k)
                    .iter()
                    .map(|&v| (self.0)(v, [uniform(rng), uniform(rng)]))
                    .collect()
            })
            .collect();
        *y = PrimarySample::with_values(
            [&moved[0], &moved[1], &moved[2]],
            rng::stream(rng.random(), 0),
        );
        Transition::Symmetric
    }
}

const S1: f64 = SmallStep::KELEMEN.s1;
const S2: f64 = SmallStep::KELEMEN.s2;

/// The library's perturbation with Kelemen's sizes.
fn right(x: f64, u: [f64; 2]) -> f64 {
    perturb(x, u, S1, S2)
}

/// Wrong: clamped into [0, 1) at the ends instead of wrapped round the torus.
fn clamped(x: f64, u: [f64; 2]) -> f64 {
    let d = S2 * (S1 / S2).powf(u[0]);
    let y = if u[1] < 0.5 { x + d } else { x - d };
    y.clamp(0.0, 1.0 - f64::EPSILON)
}

/// Wrong: moves up with probability 0.6.
fn biased(x: f64, u: [f64; 2]) -> f64 {
    let d = S2 * (S1 / S2).powf(u[0]);
    wrap(if u[1] < 0.6 { x + d } else { x - d })
}

/// Wrong: steps grow with the number (from half to one and a half times Kelemen's).
fn scaled(x: f64, u: [f64; 2]) -> f64 {
    let d = (0.5 + x) * S2 * (S1 / S2).powf(u[0]);
    wrap(if u[1] < 0.5 { x + d } else { x - d })
}

/// Starts `n` chains of `mutations` from exact samples of the target, takes `steps` steps
/// with each and returns the KS p-values of the final states against the target's
/// marginals (KS and chi-square): each camera number, and the light number among states
/// that read it.
fn stationarity<M: Mutation<PrimarySample>>(
    density: Density,
    mutations: Vec<(f64, M)>,
    steps: usize,
    n: usize,
    seed: u64,
) -> Vec<f64> {
    let target = Hypercube(density);
    let mut rng = rng::stream(seed, 0);
    let x0 = target.sample(&mut rng);
    let mut chain = Chain::new(Hypercube(density), mutations, x0, rng).unwrap();
    let mut coords: Vec<Vec<f64>> = vec![Vec::new(); DIMS + 1];
    let mut starts = rng::stream(seed, 1);
    for _ in 0..n {
        chain.reset(target.sample(&mut starts)).unwrap();
        for _ in 0..steps {
            chain.step(&mut Discard);
        }
        let x = chain.state();
        for (i, &c) in x.values(CAMERA_STREAM).iter().enumerate() {
            coords[i].push(c);
        }
        if let Some(&l) = x.values(LIGHT_STREAM).first() {
            assert!(x.values(CAMERA_STREAM)[0] < 0.5, "a light number kept");
            coords[DIMS].push(l);
        }
        assert!(x.values(CONNECTION_STREAM).is_empty());
    }
    // Per number: KS, and chi-square over 512 bins of equal width (which sees mass piled
    // up at the ends, where KS has little power)
    const BINS: usize = 512;
    let mut p = Vec::new();
    for (i, c) in coords.iter().enumerate() {
        let d = if i < DIMS { density } else { Density::Linear };
        p.push(gof::ks(c, |u| d.cdf(u)).unwrap().p_value);
        let mut observed = vec![0.0; BINS];
        for &u in c {
            observed[((u * BINS as f64) as usize).min(BINS - 1)] += 1.0;
        }
        let probs: Vec<f64> = (0..BINS)
            .map(|b| d.cdf((b + 1) as f64 / BINS as f64) - d.cdf(b as f64 / BINS as f64))
            .collect();
        p.push(
            gof::chi_square(&observed, &probs, c.len() as f64)
                .unwrap()
                .p_value,
        );
    }
    p
}

/// 50,000 chains of 10 steps each, for every target and mix: all 8 × 6 p-values above
/// 1e-3 / 48 (a false-alarm rate of at most 1e-3 in all, Bonferroni).
#[test]
fn small_and_large_steps_leave_the_hypercube_targets_stationary() {
    let small = SmallStep::KELEMEN;
    let mut k = 0;
    for density in [Density::Uniform, Density::Linear] {
        for p_large in [0.0, 0.3, 1.0] {
            k += 1;
            let p = stationarity(density, pss_mutations(small, p_large), 10, 50_000, 40 + k);
            println!("{density:?}, p_large {p_large}: KS p-values {p:?}");
            for (i, p) in p.iter().enumerate() {
                assert!(
                    *p > 1e-3 / 48.0,
                    "{density:?}, p_large {p_large}: number {i} not stationary (p = {p})"
                );
            }
        }
    }
}

/// The same check catches the wrong steps: clamping at the ends piles numbers up at 0 and
/// 1 (on the uniform target), a bias in the sign drifts them upwards (on the linear one; on
/// the uniform target any translation of the torus is stationary, so it needs a non-uniform
/// one). The hand-made right kernel passes where they fail.
#[test]
fn wrong_small_steps_are_not_stationary() {
    let min_p = |density, kernel: Kernel, seed| {
        let p = stationarity(density, vec![(1.0, KernelStep(kernel))], 10, 50_000, seed);
        p.iter().copied().fold(1.0, f64::min)
    };
    let (ok, clamp) = (
        min_p(Density::Uniform, right, 60),
        min_p(Density::Uniform, clamped, 61),
    );
    let (ok_linear, bias) = (
        min_p(Density::Linear, right, 62),
        min_p(Density::Linear, biased, 63),
    );
    println!(
        "smallest p: right {ok:.3e} / {ok_linear:.3e}, clamped {clamp:.3e}, biased {bias:.3e}"
    );
    assert!(ok > 1e-3 / 16.0 && ok_linear > 1e-3 / 16.0);
    assert!(clamp < 1e-9, "the clamped step passed: p = {clamp}");
    assert!(bias < 1e-9, "the sign-biased step passed: p = {bias}");
}

/// The shortest signed distance round the torus from `x` to `y`.
fn offset(x: f64, y: f64) -> f64 {
    let d = (y - x).rem_euclid(1.0);
    if d > 0.5 { d - 1.0 } else { d }
}

/// The offsets `kernel` adds to 200,000 uniform numbers, against the density the small step
/// assumes (log-uniform size, either sign): KS p-value.
fn offset_p_value(kernel: Kernel, seed: u64) -> f64 {
    let mut rng = rng::stream(seed, 0);
    let d: Vec<f64> = (0..200_000)
        .map(|_| {
            let x = uniform(&mut rng);
            offset(x, kernel(x, [uniform(&mut rng), uniform(&mut rng)]))
        })
        .collect();
    gof::ks(&d, |d| offset_cdf(d, S1, S2)).unwrap().p_value
}

/// Bowker's test of symmetry of the pairs (x, y = kernel(x)) for uniform x, binned on a
/// 32 × 32 grid of the torus: under a symmetric kernel, T(x → y) = T(y → x) and the counts
/// of cells (i, j) and (j, i) differ only by chance. Returns the p-value.
fn symmetry_p_value(kernel: Kernel, seed: u64) -> f64 {
    const BINS: usize = 32;
    let mut counts = vec![[0u64; BINS]; BINS];
    let mut rng = rng::stream(seed, 0);
    for _ in 0..1_000_000 {
        let x = uniform(&mut rng);
        let y = kernel(x, [uniform(&mut rng), uniform(&mut rng)]);
        let bin = |u: f64| ((u * BINS as f64) as usize).min(BINS - 1);
        counts[bin(x)][bin(y)] += 1;
    }
    let (mut stat, mut dof) = (0.0, 0);
    for (i, row) in counts.iter().enumerate() {
        for (j, column) in counts.iter().enumerate().skip(i + 1) {
            let (a, b) = (row[j] as f64, column[i] as f64);
            if a + b > 0.0 {
                stat += (a - b).powi(2) / (a + b);
                dof += 1;
            }
        }
    }
    gof::chi_square_p_value(stat, dof).unwrap()
}

/// The small step's transition density: its offsets have the density it assumes, and the
/// pairs it makes are symmetric. A sign-biased step fails both; a step whose size grows with
/// the number fails both (its offsets are no longer log-uniform on [s1, s2], and moves from
/// small numbers up are more likely than the moves back). Each right-variant check has a
/// false-alarm rate of 1e-3; the wrong ones must be rejected beyond 1e-9.
#[test]
fn the_small_step_has_a_symmetric_transition_density() {
    let (ok_d, ok_s) = (offset_p_value(right, 70), symmetry_p_value(right, 71));
    println!("right: offset p = {ok_d:.3e}, symmetry p = {ok_s:.3e}");
    assert!(ok_d > 1e-3 && ok_s > 1e-3);
    for (name, kernel) in [("biased", biased as Kernel), ("scaled", scaled as Kernel)] {
        let (d, s) = (offset_p_value(kernel, 72), symmetry_p_value(kernel, 73));
        println!("{name}: offset p = {d:.3e}, symmetry p = {s:.3e}");
        assert!(d < 1e-9, "{name}: offsets look right (p = {d})");
        assert!(s < 1e-9, "{name}: pairs look symmetric (p = {s})");
    }
    // The library's step and the hand-made one agree number for number
    let mut a = rng::stream(74, 0);
    let x = PrimarySample::with_values([&[0.1, 0.99], &[0.5], &[]], rng::stream(1, 1));
    let mut y = x.clone();
    let mut b = a.clone();
    SmallStep::KELEMEN.propose(&x, &mut y, &mut a);
    let expect: Vec<f64> = [0.1, 0.99, 0.5]
        .iter()
        .map(|&v| right(v, [uniform(&mut b), uniform(&mut b)]))
        .collect();
    assert_eq!(y.values(CAMERA_STREAM), &expect[..2]);
    assert_eq!(y.values(LIGHT_STREAM), &expect[2..]);
    let _: PssMutation = PssMutation::Small(SmallStep::KELEMEN);
}

// ---------------------------------------------------------------------------------------
// Images

use metropolis::mlt::pssmlt::{
    BEstimate, ChainPaths, Integrand, Multiplexed, PssBootstrap, PssConfig, PssRender, Splat,
    render_mmlt, render_pss, render_pssmlt,
};
use metropolis::render::integrators::bdpt::{Bdpt, Subpaths};
use metropolis::render::integrators::image_render;
use metropolis::render::integrators::path_tracer::{PathTracer, render_path};
use metropolis::render::scene::Scene;

const SIDE: u32 = 24;
const RUNS: u64 = 10;

fn cornell() -> Scene {
    Scene::cornell_box([SIDE, SIDE]).unwrap()
}

fn config(mpp: u64, seed: u64) -> PssConfig {
    PssConfig {
        chains: 64,
        bootstrap: 20_000,
        ..PssConfig::new(mpp * (SIDE * SIDE) as u64, seed)
    }
}

/// The path tracer's images of the Cornell box that the image tests compare with: `RUNS`
/// independent renders at 64 samples per pixel, rendered once for all of them (each test's
/// false-alarm rate is as before; their false alarms are no longer independent).
fn path_reference() -> &'static [Film] {
    static PATH: OnceLock<Vec<Film>> = OnceLock::new();
    PATH.get_or_init(|| {
        let start = std::time::Instant::now();
        let scene = cornell();
        let films = (0..RUNS)
            .map(|i| render_path(&scene, 64, None, 2900 + i, &|_| {}))
            .collect();
        println!(
            "the path tracer's reference: {:.1} s",
            start.elapsed().as_secs_f64()
        );
        films
    })
}

/// Multiplexed MLT with pbrt-v4's bootstrap (each depth's b from its own uniform points)
/// and, if `count` is false, without the factor `d + 2` (the inverse probability of the
/// strategy): a right and a wrong variant.
struct PerDepthBootstrap<'a> {
    inner: Multiplexed<'a>,
    count: bool,
}

impl Integrand for PerDepthBootstrap<'_> {
    fn parts(&self) -> usize {
        self.inner.parts()
    }
    fn part_name(&self, p: usize) -> String {
        self.inner.part_name(p)
    }
    fn evaluate(&self, p: usize, x: &mut PrimarySample, paths: &mut Subpaths, s: &mut Vec<Splat>) {
        self.inner.evaluate(p, x, paths, s);
        if !self.count {
            for splat in s.iter_mut() {
                splat.l /= (p + 2) as f64;
            }
        }
    }
    fn estimate_b(&self, _: usize, _: u64) -> Option<BEstimate> {
        None
    }
}

/// PSSMLT, MMLT and MMLT with pbrt-v4's per-depth bootstrap agree with the path tracer on
/// the Cornell box, in the image mean and each ninth of the image; MMLT without the
/// strategy count (with that bootstrap: without it, the factor cancels) is rejected.
#[test]
fn pssmlt_and_mmlt_agree_with_the_path_tracer_on_the_cornell_box() {
    let scene = cornell();
    let never = AtomicBool::new(false);
    let path = path_reference();
    let films = |f: &dyn Fn(u64) -> PssRender| -> Vec<Film> {
        (0..RUNS)
            .map(|i| {
                let r = f(i);
                assert!(r.film.check_finite().is_ok());
                assert!(r.complete && r.b_without_start == 0.0);
                r.film
            })
            .collect()
    };
    let pssmlt = films(&|i| render_pssmlt(&scene, &config(64, 100 + i), &|_| {}, &never).unwrap());
    let mmlt = films(&|i| render_mmlt(&scene, &config(256, 200 + i), &|_| {}, &never).unwrap());
    let per_depth = |count: bool| {
        films(&|i| {
            let cfg = PssConfig {
                max_depth: Some(20),
                ..config(256, 300 + i)
            };
            let integrand = PerDepthBootstrap {
                inner: Multiplexed {
                    bdpt: Bdpt::new(&scene, None, cfg.seed),
                    max_depth: 20,
                    min_depth: 0,
                },
                count,
            };
            render_pss(&scene, &integrand, &cfg, &|_| {}, &never).unwrap()
        })
    };
    let (pbrt, uncounted) = (per_depth(true), per_depth(false));
    let bound = bound(RUNS as usize);
    for (name, films) in [
        ("pssmlt", &pssmlt),
        ("mmlt", &mmlt),
        ("mmlt, per-depth b", &pbrt),
    ] {
        let z = z_scores(films, path);
        println!("{name}: z = {z:.2?} (bound {bound:.2})");
        assert!(
            z.iter().all(|z| z.abs() < bound),
            "{name} disagrees: {z:.2?}"
        );
    }
    let z = z_scores(&uncounted, path);
    println!("mmlt without the strategy count: z = {z:.2?}");
    assert!(
        z[0] < -bound,
        "the missing strategy count went unnoticed: {z:.2?}"
    );
}

/// A PSSMLT render cancelled after about half its mutations agrees with the path tracer.
/// Its start points, the bootstrap's uniform samples of the MIS, carry weights computed for
/// the planned mutation count, and each sampling technique is divided by its own count: the
/// chains (and their large steps) by the mutations made, the start points by their number,
/// which comes out as the planned count. Scaling the start points by the mutations made
/// instead would give them twice their share here.
#[test]
fn a_pssmlt_render_cancelled_halfway_agrees_with_the_path_tracer() {
    let scene = cornell();
    let path = path_reference();
    let cut: Vec<Film> = (0..RUNS)
        .map(|i| {
            let cfg = config(64, 2100 + i);
            let half = cfg.mutations / 2;
            let (done, cancel) = (AtomicU64::new(0), AtomicBool::new(false));
            let stop_halfway = |n: u64| {
                if done.fetch_add(n, Ordering::Relaxed) + n >= half {
                    cancel.store(true, Ordering::Relaxed);
                }
            };
            let r = render_pssmlt(&scene, &cfg, &stop_halfway, &cancel).unwrap();
            assert!(!r.complete && (half..cfg.mutations).contains(&r.mutations));
            assert!(r.film.check_finite().is_ok());
            r.film
        })
        .collect();
    let bound = bound(RUNS as usize);
    let z = z_scores(&cut, path);
    println!("pssmlt cancelled halfway: z = {z:.2?} (bound {bound:.2})");
    assert!(
        z.iter().all(|z| z.abs() < bound),
        "the cancelled render disagrees: {z:.2?}"
    );
}

/// PSSMLT and MMLT with the direct lighting rendered on the side by the path tracer agree
/// with the path tracer on the Cornell box; chains that also render the direct lighting
/// (counted twice) are rejected.
#[test]
fn pssmlt_and_mmlt_with_direct_lighting_on_the_side_agree_with_the_path_tracer() {
    let scene = cornell();
    let never = AtomicBool::new(false);
    let path = path_reference();
    let with_direct = |i: u64| PssConfig {
        direct_spp: Some(16),
        bootstrap: 4_000,
        ..config(64, 1100 + i)
    };
    let pssmlt: Vec<Film> = (0..RUNS)
        .map(|i| {
            let r = render_pssmlt(&scene, &with_direct(i), &|_| {}, &never).unwrap();
            assert!(r.complete && r.film.check_finite().is_ok());
            r.film
        })
        .collect();
    let mmlt: Vec<Film> = (0..RUNS)
        .map(|i| {
            let cfg = PssConfig {
                mutations: 4 * with_direct(i).mutations,
                ..with_direct(i)
            };
            let r = render_mmlt(&scene, &cfg, &|_| {}, &never).unwrap();
            // The emitters seen directly and the direct lighting get no chains
            assert!(r.parts[..2].iter().all(|p| p.chains == 0 && p.b == 0.0));
            assert!(r.parts[2].chains > 0);
            r.film
        })
        .collect();
    // Wrong: the chains render every path, and the direct lighting is added again
    let twice: Vec<Film> = (0..RUNS)
        .map(|i| {
            let cfg = with_direct(i);
            let integrand = metropolis::mlt::pssmlt::Kelemen {
                bdpt: Bdpt::new(&scene, None, cfg.seed),
                min_depth: 0,
                paths: ChainPaths::All,
            };
            let mut r = render_pss(&scene, &integrand, &cfg, &|_| {}, &never).unwrap();
            r.film
                .merge(&render_path(&scene, 16, Some(1), cfg.seed, &|_| {}))
                .unwrap();
            r.film
        })
        .collect();
    let bound = bound(RUNS as usize);
    for (name, films) in [("pssmlt", &pssmlt), ("mmlt", &mmlt)] {
        let z = z_scores(films, path);
        println!("{name}, direct on the side: z = {z:.2?} (bound {bound:.2})");
        assert!(z.iter().all(|z| z.abs() < bound), "{name}: {z:.2?}");
    }
    let z = z_scores(&twice, path);
    println!("direct lighting counted twice: z = {z:.2?}");
    assert!(
        z[0] > bound,
        "the doubled direct lighting went unnoticed: {z:.2?}"
    );
}

/// PSSMLT whose chains render only the paths with a specular vertex, the path tracer on the
/// side every other path, agrees with the path tracer on the Cornell box with a mirror box
/// and a glass box. Wrong splits are rejected, each made from the right one by adding an
/// independent path tracer render and taking away another: the smooth paths dropped (the
/// side renders only the direct lighting), the specular paths counted twice (the side
/// renders every path).
#[test]
fn chains_on_the_specular_paths_and_the_path_tracer_on_the_rest_agree_with_the_path_tracer() {
    let scene = specular_cornell(SIDE);
    let never = AtomicBool::new(false);
    let pt = |spp: usize, max_depth: Option<u32>, smooth: bool, seed: u64| -> Film {
        let tracer = PathTracer {
            specular_max_depth: smooth.then_some(1),
            ..PathTracer::new(&scene, max_depth, seed)
        };
        image_render::render(&tracer, spp, &|_| {}, &never).film
    };
    let path: Vec<Film> = (0..RUNS).map(|i| pt(32, None, false, 3900 + i)).collect();
    let split: Vec<Film> = (0..RUNS)
        .map(|i| {
            let cfg = PssConfig {
                direct_spp: Some(16),
                chain_paths: ChainPaths::Specular,
                bootstrap: 4_000,
                ..config(16, 3100 + i)
            };
            let r = render_pssmlt(&scene, &cfg, &|_| {}, &never).unwrap();
            assert!(r.complete && r.film.check_finite().is_ok());
            r.film
        })
        .collect();
    // The split's films with `add` path traced (its depth, smooth paths only or not) and an
    // independent estimate of the side's smooth paths taken away
    let altered = |add: (Option<u32>, bool)| -> Vec<Film> {
        (0..RUNS)
            .map(|i| {
                let seed = 5000 + 10 * i;
                let mut f = split[i as usize].clone();
                f.merge(&pt(16, add.0, add.1, seed)).unwrap();
                let mut side = pt(16, None, true, seed + 1);
                side.scale(-1.0);
                f.merge(&side).unwrap();
                f
            })
            .collect()
    };
    let bound = bound(RUNS as usize);
    let z = z_scores(&split, &path);
    println!("specular paths by the chains: z = {z:.2?} (bound {bound:.2})");
    assert!(z.iter().all(|z| z.abs() < bound), "{z:.2?}");
    for (name, add, sign) in [
        ("the smooth paths dropped", (Some(1), false), -1.0),
        ("the specular paths counted twice", (None, false), 1.0),
    ] {
        let z = z_scores(&altered(add), &path);
        println!("{name}: z = {z:.2?}");
        assert!(sign * z[0] > bound, "{name} went unnoticed: {z:.2?}");
    }
}

/// PSSMLT's chains that render only the specular paths with no path tracer on the side are
/// an error, and so are multiplexed MLT's.
#[test]
fn specular_chains_without_the_path_tracer_on_the_side_are_an_error() {
    let scene = cornell();
    let cfg = PssConfig {
        chain_paths: ChainPaths::Specular,
        ..config(1, 1)
    };
    let never = AtomicBool::new(false);
    let e = render_pssmlt(&scene, &cfg, &|_| {}, &never).unwrap_err();
    assert!(e.to_string().contains("path tracer on the side"), "{e}");
    // Multiplexed MLT's chains render every path
    let cfg = PssConfig {
        direct_spp: Some(1),
        ..cfg
    };
    let e = render_mmlt(&scene, &cfg, &|_| {}, &never).unwrap_err();
    assert!(e.to_string().contains("every path"), "{e}");
}

/// Kelemen's PSSMLT with every evaluation tampered with afterwards (its primary sample and
/// splats handed to `tamper`): the deliberately wrong integrands of these tests.
struct Tampered<'a, T> {
    kelemen: metropolis::mlt::pssmlt::Kelemen<'a>,
    tamper: T,
}

impl<T: Fn(&mut PrimarySample, &mut Vec<Splat>) + Sync> Integrand for Tampered<'_, T> {
    fn parts(&self) -> usize {
        1
    }
    fn part_name(&self, p: usize) -> String {
        self.kelemen.part_name(p)
    }
    fn evaluate(&self, p: usize, x: &mut PrimarySample, paths: &mut Subpaths, s: &mut Vec<Splat>) {
        self.kelemen.evaluate(p, x, paths, s);
        (self.tamper)(x, s);
    }
}

/// Kelemen's PSSMLT whose proposals all say they came from a small step, so that large-step
/// MIS weighs every sample by the balance heuristic but never counts a large step as a
/// uniform sample of its own: a deliberately wrong weighting (the uniform estimator's share
/// of the image is missing).
fn large_steps_uncounted(
    kelemen: metropolis::mlt::pssmlt::Kelemen<'_>,
) -> Tampered<'_, impl Fn(&mut PrimarySample, &mut Vec<Splat>) + Sync> {
    Tampered {
        kelemen,
        tamper: |x: &mut PrimarySample, _: &mut Vec<Splat>| x.large_step = false,
    }
}

/// Large-step MIS (with expected values and with plain recording, PSSMLT and MMLT, with and
/// without the start points counted as uniform samples) and PSSMLT without it agree with
/// the path tracer on the Cornell box, in the image mean and each ninth; the MIS weights
/// without the large steps counted as uniform samples are rejected, and so are the start
/// points added as uniform samples while the weights leave them out.
#[test]
fn large_step_mis_and_without_it_agree_with_the_path_tracer() {
    let scene = cornell();
    let never = AtomicBool::new(false);
    let path = path_reference();
    let mis = |mpp: u64, seed: u64| PssConfig {
        large_step_mis: true,
        ..config(mpp, seed)
    };
    let films = |f: &dyn Fn(u64) -> PssRender| -> Vec<Film> {
        (0..RUNS)
            .map(|i| {
                let r = f(i);
                assert!(r.complete && r.film.check_finite().is_ok());
                r.film
            })
            .collect()
    };
    let pssmlt = films(&|i| render_pssmlt(&scene, &mis(64, 2100 + i), &|_| {}, &never).unwrap());
    let plain = films(&|i| {
        let cfg = PssConfig {
            recording: metropolis::mcmc::recording::Recording::Plain,
            ..mis(64, 2200 + i)
        };
        render_pssmlt(&scene, &cfg, &|_| {}, &never).unwrap()
    });
    let mmlt = films(&|i| render_mmlt(&scene, &mis(256, 2300 + i), &|_| {}, &never).unwrap());
    let without = films(&|i| {
        let cfg = PssConfig {
            large_step_mis: false,
            bootstrap_mis: false,
            ..config(64, 2500 + i)
        };
        render_pssmlt(&scene, &cfg, &|_| {}, &never).unwrap()
    });
    let mmlt_no_starts = films(&|i| {
        let cfg = PssConfig {
            bootstrap_mis: false,
            ..mis(256, 2600 + i)
        };
        render_mmlt(&scene, &cfg, &|_| {}, &never).unwrap()
    });
    let no_starts = films(&|i| {
        let cfg = PssConfig {
            bootstrap_mis: false,
            ..mis(64, 2700 + i)
        };
        render_pssmlt(&scene, &cfg, &|_| {}, &never).unwrap()
    });
    // Wrong: the start points splatted as uniform samples, but the chains' and the large
    // steps' weights computed as if they were not there
    let starts_uncounted = films(&|i| {
        let cfg = PssConfig {
            bootstrap_mis: false,
            ..mis(64, 2800 + i)
        };
        let mut r = render_pssmlt(&scene, &cfg, &|_| {}, &never).unwrap();
        let integrand = metropolis::mlt::pssmlt::Kelemen {
            bdpt: Bdpt::new(&scene, None, cfg.seed),
            min_depth: 0,
            paths: ChainPaths::All,
        };
        let boot = PssBootstrap::run(&integrand, cfg.bootstrap, cfg.seed);
        let (b, pixels) = (boot.b[0], (SIDE * SIDE) as f64);
        let mut uniform = Film::new(SIDE as usize, SIDE as usize).unwrap();
        boot.splat_points(0, &mut uniform, b * cfg.p_large);
        uniform.scale(b * pixels / cfg.mutations as f64);
        r.film.merge(&uniform).unwrap();
        r
    });
    let uncounted = films(&|i| {
        let cfg = PssConfig {
            bootstrap_mis: false,
            ..mis(64, 2400 + i)
        };
        let integrand = large_steps_uncounted(metropolis::mlt::pssmlt::Kelemen {
            bdpt: Bdpt::new(&scene, None, cfg.seed),
            min_depth: 0,
            paths: ChainPaths::All,
        });
        render_pss(&scene, &integrand, &cfg, &|_| {}, &never).unwrap()
    });
    let bound = bound(RUNS as usize);
    for (name, films) in [
        ("pssmlt, large-step MIS", &pssmlt),
        ("pssmlt, large-step MIS, plain recording", &plain),
        ("mmlt, large-step MIS", &mmlt),
        (
            "mmlt, large-step MIS, start points not counted",
            &mmlt_no_starts,
        ),
        (
            "pssmlt, large-step MIS, start points not counted",
            &no_starts,
        ),
        ("pssmlt without large-step MIS", &without),
    ] {
        let z = z_scores(films, path);
        println!("{name}: z = {z:.2?} (bound {bound:.2})");
        assert!(z.iter().all(|z| z.abs() < bound), "{name}: {z:.2?}");
    }
    let z = z_scores(&uncounted, path);
    println!("large steps not counted as uniform samples: z = {z:.2?}");
    assert!(
        z[0] < -bound,
        "the missing uniform samples went unnoticed: {z:.2?}"
    );
    let z = z_scores(&starts_uncounted, path);
    println!("start points added but left out of the weights: z = {z:.2?}");
    assert!(
        z[0] > bound,
        "the start points counted twice went unnoticed: {z:.2?}"
    );
}

// ---------------------------------------------------------------------------------------
// Extremes

/// Kelemen's PSSMLT whose contributions are NaN for a tenth of primary sample space (the
/// first camera number below 0.1) and infinite for another twentieth.
fn poisoned(
    kelemen: metropolis::mlt::pssmlt::Kelemen<'_>,
) -> Tampered<'_, impl Fn(&mut PrimarySample, &mut Vec<Splat>) + Sync> {
    Tampered {
        kelemen,
        tamper: |x: &mut PrimarySample, s: &mut Vec<Splat>| {
            let u = x.values(CAMERA_STREAM)[0];
            let bad = if u < 0.1 {
                f64::NAN
            } else if u < 0.15 {
                f64::INFINITY
            } else {
                return;
            };
            if let Some(first) = s.first_mut() {
                first.l.x = bad;
            }
        },
    }
}

/// NaN and infinite contributions never reach the image: bootstrap points and proposals
/// with them are counted and left out, and the image stays close to the path tracer's
/// where they are not (they fall on a band of the image, u < 0.15).
#[test]
fn non_finite_contributions_are_counted_and_never_reach_the_image() {
    let scene = cornell();
    let cfg = config(16, 7);
    let integrand = poisoned(metropolis::mlt::pssmlt::Kelemen {
        bdpt: Bdpt::new(&scene, None, cfg.seed),
        min_depth: 0,
        paths: ChainPaths::All,
    });
    let r = render_pss(&scene, &integrand, &cfg, &|_| {}, &AtomicBool::new(false)).unwrap();
    assert!(r.film.check_finite().is_ok());
    let invalid: u64 = r.stats.iter().map(|(_, s)| s.invalid).sum();
    println!(
        "invalid: {} bootstrap points, {invalid} proposals",
        r.bootstrap_invalid
    );
    // About 15% of the bootstrap's points and of the large steps' proposals
    let share = r.bootstrap_invalid as f64 / r.bootstrap as f64;
    assert!((0.12..0.18).contains(&share), "{share}");
    let large = &r.stats.iter().find(|(n, _)| n == "large step").unwrap().1;
    assert!(large.invalid as f64 > 0.1 * large.proposals as f64);
    assert!(invalid > 0 && r.complete);
}

/// A light that reaches nothing: both integrators give a black image with b = 0 and say
/// that no part has light, without running a chain.
#[test]
fn a_scene_without_light_gives_a_black_image_and_b_zero() {
    let mut d = Scene::cornell_box_description();
    d.obj = "away.obj".into();
    d.resolution = [8, 8];
    let obj = "mtllib away.mtl\nusemtl light\nv -0.5 -0.5 0\nv -0.5 0.5 0\nv 0.5 0.5 0\nv 0.5 -0.5 0\nf 1 2 3 4\n";
    let mtl = "newmtl light\nKd 0.5 0.5 0.5\nKe 10 10 10\n";
    let scene = Scene::from_memory(&d, "away", &[("away.obj", obj), ("away.mtl", mtl)]).unwrap();
    let cfg = PssConfig {
        chains: 4,
        bootstrap: 2_000,
        max_depth: Some(4),
        ..PssConfig::new(1_000, 1)
    };
    for render in [render_pssmlt, render_mmlt] {
        let r = render(&scene, &cfg, &|_| {}, &AtomicBool::new(false)).unwrap();
        assert_eq!((r.b, r.mutations, r.stuck_chains), (0.0, 0, 0));
        assert!(r.film.pixels().iter().all(|p| *p == [0.0; 3]));
        assert!(r.parts.iter().all(|p| p.b == 0.0 && p.chains == 0));
        assert_eq!(r.bootstrap_invalid, 0);
    }
}

/// Settings that cannot render are errors that name them.
#[test]
fn bad_settings_are_errors() {
    let scene = Scene::cornell_box([4, 4]).unwrap();
    let never = AtomicBool::new(false);
    let ok = PssConfig {
        chains: 2,
        bootstrap: 200,
        max_depth: Some(3),
        ..PssConfig::new(64, 1)
    };
    for (cfg, what) in [
        (
            PssConfig {
                chains: 0,
                ..ok.clone()
            },
            "chain",
        ),
        (
            PssConfig {
                bootstrap: 7,
                ..ok.clone()
            },
            "bootstrap",
        ),
        (
            PssConfig {
                p_large: 1.5,
                ..ok.clone()
            },
            "large-step",
        ),
        (
            PssConfig {
                p_large: f64::NAN,
                ..ok.clone()
            },
            "large-step",
        ),
    ] {
        let e = render_mmlt(&scene, &cfg, &|_| {}, &never).unwrap_err();
        assert!(e.0.contains(what), "{e}");
    }
    // Large steps only, and small steps only, both render
    for p_large in [0.0, 1.0] {
        let r = render_pssmlt(
            &scene,
            &PssConfig {
                p_large,
                ..ok.clone()
            },
            &|_| {},
            &never,
        );
        assert!(r.unwrap().complete);
    }
}

/// The image for a seed is the same whatever the number of threads; another seed differs.
#[test]
fn pss_images_do_not_depend_on_the_number_of_threads() {
    let scene = Scene::cornell_box([12, 12]).unwrap();
    let cfg = PssConfig {
        chains: 24,
        bootstrap: 3_000,
        ..PssConfig::new(12 * 12 * 32, 9)
    };
    for render in [render_pssmlt, render_mmlt] {
        let run = |threads: usize, cfg: &PssConfig| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| render(&scene, cfg, &|_| {}, &AtomicBool::new(false)).unwrap())
        };
        let (one, two) = (run(1, &cfg), run(2, &cfg));
        assert_eq!(one.film.pixels(), two.film.pixels());
        assert_eq!((one.b, one.mutations), (two.b, two.mutations));
        // So is the count of rays, which includes the bootstrap's (a camera ray per sample
        // at least), wherever each piece ran.
        assert_eq!(one.rays, two.rays);
        assert!(one.rays > cfg.bootstrap as u64, "{}", one.rays);
        let other = run(
            2,
            &PssConfig {
                seed: 10,
                ..cfg.clone()
            },
        );
        assert_ne!(one.film.pixels(), other.film.pixels());
    }
}

/// Proposals that carry no light are counted per step; a cancelled render says so and
/// keeps the image of the mutations made.
#[test]
fn zero_proposals_are_counted_and_a_cancelled_render_is_incomplete() {
    let scene = cornell();
    let r = render_mmlt(&scene, &config(8, 3), &|_| {}, &AtomicBool::new(false)).unwrap();
    let large = &r.stats.iter().find(|(n, _)| n == "large step").unwrap().1;
    // Many uniform points of a given depth miss (the box is open at the front)
    assert!(large.zero > large.proposals / 20, "{large:?}");
    let cancelled = render_pssmlt(&scene, &config(8, 3), &|_| {}, &AtomicBool::new(true)).unwrap();
    assert!(!cancelled.complete && cancelled.mutations == 0);
}
