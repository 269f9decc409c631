//! Rays per second of chapter 3's ray tracer: `MotionScene::radiance` over the default scene at
//! 320 × 240, single thread, every pixel at a fixed grid of image points and times (no
//! random numbers, so only the tracer is timed). Each call traces one camera ray and one
//! shadow ray per light facing the hit point; both calls per second and rays per second
//! are reported, the best of several repeats.
//!
//! In the same run, samples per second of stratified and of Metropolis rendering (one
//! thread each, 16 samples per pixel), and the overhead of each over its own radiance
//! calls replayed alone in the same order (each render traced through a wrapper that logs
//! the points it asks for): what the sampler costs next to ray tracing. Two floors under
//! that overhead,
//! measured on the same free image: the same chain written out by hand as one loop (plain
//! state, the two mutations inlined, one box-filter splat per step into a plain film, no
//! statistics, no bootstrap), and the random numbers its steps draw, drawn alone.
//!
//!     cargo bench --bench tracer
//!     TRACER_BENCH_SUMMARY=book/pages/figures/speed/tracer.json cargo bench --bench tracer
//!
//! The second also writes what it prints there as JSON (the date, the load average before
//! and after, every rate and time, and the overheads and shares as fractions), which the
//! book quotes.
//!
//! With `--instructions stratified|metropolis|flat|hand` it runs one such render (or the
//! hand-written chain) and its replay for `tools/instructions.sh`, which counts their
//! instructions with callgrind: figures that do not wander with the machine's speed.

mod common;

use std::hint::black_box;
use std::sync::Mutex;
use std::time::Instant;

use metropolis::mcmc::recording::Recording;
use metropolis::motion_blur::image_chain::{self, Filter, MetropolisConfig, UniformPerturbation};
use metropolis::motion_blur::scene::MotionScene;

const REPEATS: usize = 5;
const TIMES: usize = 8;

/// Chapter 3's Metropolis settings for a `w` × `h` render at `spp` samples per pixel, with
/// `times` as many mutations.
fn metro_config(w: usize, h: usize, spp: usize, times: u64, seed: u64) -> MetropolisConfig {
    let total = (spp * w * h) as u64;
    MetropolisConfig {
        bootstrap: (total / 10) as usize,
        chains: 16,
        mutations: times * (total - total / 10) / 16,
        p_new: 0.1,
        perturbation: UniformPerturbation::new(8.0, 0.01).unwrap(),
        recording: Recording::ExpectedValues,
        filter: Filter::Box,
        seed,
    }
}

fn main() {
    let (w, h) = (320usize, 240usize);
    let scene = MotionScene::default_scene(w, h).expect("default scene");
    // `tools/instructions.sh` runs one render and its replay under callgrind
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--instructions") {
        instructions(&scene, args.get(i + 1).map_or("", String::as_str));
        return;
    }
    let load_before = common::load_average();
    let (mut best_calls, mut best_rays) = (0.0f64, 0.0f64);
    for _ in 0..REPEATS {
        let (mut calls, mut rays, mut acc) = (0u64, 0u64, 0.0);
        let start = Instant::now();
        for k in 0..TIMES {
            let t = (k as f64 + 0.5) / TIMES as f64;
            for py in 0..h {
                for px in 0..w {
                    // Quarter-pixel offsets that change with t, so points differ per pass.
                    let u = px as f64 + 0.25 + 0.5 * (k % 2) as f64;
                    let v = py as f64 + 0.25 + 0.5 * ((k / 2) % 2) as f64;
                    let (l, n) = scene.radiance_and_rays(black_box(u), black_box(v), t);
                    acc += l[0] + l[1] + l[2];
                    calls += 1;
                    rays += n as u64;
                }
            }
        }
        let s = start.elapsed().as_secs_f64();
        black_box(acc);
        best_calls = best_calls.max(calls as f64 / s);
        best_rays = best_rays.max(rays as f64 / s);
    }
    println!(
        "radiance: {:.2} M calls/s, {:.2} M rays/s ({:.2} rays per call), single thread",
        best_calls / 1e6,
        best_rays / 1e6,
        best_rays / best_calls
    );

    // The bare calls at random points of the domain, as a chain visits them (less
    // coherent than the scanline grid above)
    let mut r = metropolis::rng::stream(7, 0);
    let points: Vec<(f64, f64, f64)> = (0..1_000_000)
        .map(|_| {
            let u = metropolis::rng::uniform(&mut r) * w as f64;
            let v = metropolis::rng::uniform(&mut r) * h as f64;
            (u, v, metropolis::rng::uniform(&mut r))
        })
        .collect();
    // Stratified and Metropolis rendering on one thread, at 16 spp
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let spp = 16;
    let total = (spp * w * h) as u64;
    let metro_cfg_times = |seed: u64, times: u64| metro_config(w, h, spp, times, seed);
    let metro_cfg = |seed: u64| metro_cfg_times(seed, 1);
    // Every repeat measures every rate in turn, and the shares of a radiance call are
    // taken within a repeat: this machine's speed wanders by up to 2x over seconds, so
    // rates from different moments do not divide into a meaningful ratio.
    let ns = |rate: f64| 1e9 / rate;
    let mut rows: Vec<[f64; 11]> = Vec::new();
    for r in 0..REPEATS {
        let random = points.len() as f64 / replay(&scene, &points);
        let start = Instant::now();
        let film = pool.install(|| image_chain::render_stratified(&scene, spp, r as u64).unwrap());
        let t_strat = start.elapsed().as_secs_f64();
        let strat = total as f64 / t_strat;
        black_box(film.mean());
        let start = Instant::now();
        let img = pool.install(|| {
            image_chain::render_metropolis(&scene, &metro_cfg(r as u64), &|_| {}).unwrap()
        });
        let t_metro = start.elapsed().as_secs_f64();
        let metro = img.samples as f64 / t_metro;
        black_box(img.film.mean());
        // Each render's own radiance calls, replayed alone in the order it made them: its
        // ray-tracing cost, as coherent as in the render. What the render takes beyond that
        // is its sampler's overhead.
        let strat_points = traced_points(&scene, |l| {
            pool.install(|| black_box(image_chain::render_stratified(l, spp, r as u64).unwrap()));
        });
        let metro_points = traced_points(&scene, |l| {
            pool.install(|| {
                black_box(image_chain::render_metropolis(l, &metro_cfg(r as u64), &|_| {}).unwrap())
            });
        });
        let t_strat_rays = replay(&scene, &strat_points);
        let t_metro_rays = replay(&scene, &metro_points);
        let strat_over = 100.0 * (t_strat / t_strat_rays - 1.0);
        let metro_over = 100.0 * (t_metro / t_metro_rays - 1.0);
        let metro_calls = metro_points.len() as f64 / t_metro_rays;
        // The chain alone: the same render of an image that costs almost nothing to evaluate
        let start = Instant::now();
        let img = pool.install(|| {
            image_chain::render_metropolis(&Flat(w, h), &metro_cfg(r as u64), &|_| {}).unwrap()
        });
        let seconds = start.elapsed().as_secs_f64();
        let chain = img.samples as f64 / seconds;
        black_box(img.film.mean());
        // The same with four times the mutations: the difference is steps alone, so it
        // splits the render into a cost per step and a fixed cost (the estimate of b, the
        // group films, their merge)
        let start = Instant::now();
        let img4 = pool.install(|| {
            image_chain::render_metropolis(&Flat(w, h), &metro_cfg_times(r as u64, 4), &|_| {})
                .unwrap()
        });
        let seconds4 = start.elapsed().as_secs_f64();
        black_box(img4.film.mean());
        let step = (seconds4 - seconds) / (img4.samples - img.samples) as f64;
        let fixed = seconds - step * (img.samples - total / 10) as f64;
        let (hand, draws) = hand_written_chain(w, h, r as u64);
        let rng = rng_rate(draws);
        rows.push([
            random,
            strat,
            metro,
            chain,
            hand,
            rng,
            1.0 / step,
            fixed,
            strat_over,
            metro_over,
            metro_calls,
        ]);
    }
    let best = |k: usize| rows.iter().map(|row| row[k]).fold(0.0, f64::max);
    // The median over repeats of a rate's cost as a share of a radiance call
    let share = |k: usize| {
        let mut v: Vec<f64> = rows.iter().map(|row| 100.0 * row[0] / row[k]).collect();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let median = |k: usize| {
        let mut v: Vec<f64> = rows.iter().map(|row| row[k]).collect();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    println!(
        "radiance at random points: {:.2} M calls/s ({:.0} ns/call)",
        best(0) / 1e6,
        ns(best(0))
    );
    println!(
        "stratified rendering: {:.2} M samples/s ({:.0} ns/sample)",
        best(1) / 1e6,
        ns(best(1))
    );
    println!(
        "Metropolis rendering: {:.2} M samples/s ({:.0} ns/sample)",
        best(2) / 1e6,
        ns(best(2))
    );
    println!(
        "radiance at the Metropolis render's own points, in its order: {:.2} M calls/s ({:.0} ns/call)",
        best(10) / 1e6,
        ns(best(10))
    );
    println!(
        "overhead of each render over its own radiance calls replayed alone: stratified {:.1}%, Metropolis {:.1}%",
        median(8),
        median(9)
    );
    println!(
        "Metropolis on a free image (the chain alone): {:.2} M samples/s ({:.0} ns/sample), {:.1}% of a radiance call at random points",
        best(3) / 1e6,
        ns(best(3)),
        share(3)
    );
    println!(
        "  of which: {:.0} ns per chain step ({:.1}% of a radiance call), and a fixed {:.1} ms \
         (estimate of b, group films, merge: {:.0} ns per sample of this render)",
        ns(median(6)),
        share(6),
        1e3 * median(7),
        1e9 * median(7) / total as f64
    );
    println!(
        "  floor 1, the chain written by hand on the free image: {:.2} M steps/s ({:.0} ns/step), {:.1}% of a radiance call",
        best(4) / 1e6,
        ns(best(4)),
        share(4)
    );
    println!(
        "  floor 2, its random numbers alone (4 uniforms/step): {:.0} ns/step, {:.1}% of a radiance call",
        ns(best(5)),
        share(5)
    );
    println!(
        "(rates: best of {REPEATS}; shares, step cost and fixed cost: medians over the repeats, shares of the ratio within each)"
    );
    if let Some(path) = std::env::var_os("TRACER_BENCH_SUMMARY") {
        // A rate in millions per second with its nanoseconds each, and (when given) its
        // cost as a fraction of a radiance call at random points
        let rate = |rate: f64, share: Option<f64>| {
            let mut r = serde_json::json!({ "m_per_second": rate / 1e6, "ns": ns(rate) });
            if let Some(share) = share {
                r["share_of_radiance_call"] = (share / 100.0).into();
            }
            r
        };
        let json = serde_json::json!({
            "date": common::today(),
            "load_average_before": load_before,
            "load_average_after": common::load_average(),
            "width": w,
            "height": h,
            "spp": spp,
            "repeats": REPEATS,
            "radiance_grid": {
                "m_calls_per_second": best_calls / 1e6,
                "m_rays_per_second": best_rays / 1e6,
                "rays_per_call": best_rays / best_calls,
            },
            "radiance_random": rate(best(0), None),
            "stratified": rate(best(1), None),
            "metropolis": rate(best(2), None),
            "metropolis_replay": rate(best(10), None),
            "overhead": {
                "stratified": median(8) / 100.0,
                "metropolis": median(9) / 100.0,
            },
            "flat": rate(best(3), Some(share(3))),
            "flat_step": rate(median(6), Some(share(6))),
            "flat_fixed": {
                "ms": 1e3 * median(7),
                "ns_per_sample": 1e9 * median(7) / total as f64,
            },
            "hand": rate(best(4), Some(share(4))),
            "hand_random_numbers": rate(best(5), Some(share(5))),
        });
        common::write_summary(std::path::Path::new(&path), &json);
    }
}

/// Steps of the hand-written loop.
const HAND_STEPS: u64 = 5_000_000;

/// Chapter 3's chain on a constant image written out by hand: 10% new samples, 90%
/// ±8 px / ±0.01 perturbations, proposals outside Ω rejected, f constant (so every other
/// proposal is accepted), expected values with one box-filter splat of the accepted
/// proposal per step into a plain f64 film. Steps per second and the uniforms drawn.
fn hand_written_chain(w: usize, h: usize, seed: u64) -> (f64, u64) {
    let mut r = metropolis::rng::stream(seed, 0);
    let uniform = metropolis::rng::uniform;
    let (wf, hf) = (w as f64, h as f64);
    let mut film = vec![[0.0f64; 3]; w * h];
    let rgb = [0.5; 3];
    let (mut u, mut v, mut t) = (0.5 * wf, 0.5 * hf, 0.5);
    let mut draws = 0u64;
    let start = Instant::now();
    for _ in 0..HAND_STEPS {
        let (yu, yv, yt) = if uniform(&mut r) < 0.1 {
            (wf * uniform(&mut r), hf * uniform(&mut r), uniform(&mut r))
        } else {
            (
                u + 8.0 * (2.0 * uniform(&mut r) - 1.0),
                v + 8.0 * (2.0 * uniform(&mut r) - 1.0),
                t + 0.01 * (2.0 * uniform(&mut r) - 1.0),
            )
        };
        draws += 4;
        // Inside Ω, f(y) = f(x) and a = 1; outside, f(y) = 0 and a = 0
        if (0.0..wf).contains(&yu) && (0.0..hf).contains(&yv) && (0.0..=1.0).contains(&yt) {
            let p = &mut film[yv as usize * w + yu as usize];
            for c in 0..3 {
                p[c] += rgb[c];
            }
            (u, v, t) = (yu, yv, yt);
        } else {
            let p = &mut film[v as usize * w + u as usize];
            for c in 0..3 {
                p[c] += rgb[c];
            }
        }
    }
    let rate = HAND_STEPS as f64 / start.elapsed().as_secs_f64();
    black_box(&film);
    (rate, draws)
}

/// Steps per second of drawing `draws` uniforms over [`HAND_STEPS`] steps, each into one
/// of four sums (so the loop waits on the generator, not on its additions).
fn rng_rate(draws: u64) -> f64 {
    let mut r = metropolis::rng::stream(1, 0);
    let mut acc = [0.0; 4];
    let start = Instant::now();
    for k in 0..draws {
        acc[(k % 4) as usize] += metropolis::rng::uniform(&mut r);
    }
    let rate = HAND_STEPS as f64 / start.elapsed().as_secs_f64();
    black_box(acc);
    rate
}

/// The scene, logging every point its radiance is asked for, in the order asked (on one
/// thread, the order in which the render traced them).
struct Logged<'a> {
    scene: &'a MotionScene,
    points: Mutex<Vec<(f64, f64, f64)>>,
}

impl image_chain::ImageFunction for Logged<'_> {
    fn width(&self) -> usize {
        self.scene.width()
    }
    fn height(&self) -> usize {
        self.scene.height()
    }
    fn radiance(&self, u: f64, v: f64, t: f64) -> [f64; 3] {
        self.points.lock().unwrap().push((u, v, t));
        self.scene.radiance(u, v, t)
    }
}

/// Seconds to trace `points` in order: the ray-tracing part of the render they came from.
fn replay(scene: &MotionScene, points: &[(f64, f64, f64)]) -> f64 {
    let start = Instant::now();
    black_box(replay_once(scene, points));
    start.elapsed().as_secs_f64()
}

/// The points a render traces, in order.
fn traced_points(scene: &MotionScene, render: impl FnOnce(&Logged)) -> Vec<(f64, f64, f64)> {
    let logged = Logged {
        scene,
        points: Mutex::new(Vec::new()),
    };
    render(&logged);
    logged.points.into_inner().unwrap()
}

/// Which render [`render_once`] makes.
#[derive(Clone, Copy)]
enum Render {
    Stratified,
    Metropolis,
    /// Metropolis on the constant image: the chain alone.
    Flat,
    /// The hand-written chain on the constant image ([`HAND_STEPS`] steps).
    Hand,
}

/// Samples per pixel of the renders counted by `tools/instructions.sh`.
const COUNTED_SPP: usize = 16;

/// One render on the calling thread; its film's mean, so that nothing is optimised away.
#[inline(never)]
fn render_once(scene: &MotionScene, what: Render) -> f64 {
    let (w, h) = (scene.width(), scene.height());
    let cfg = metro_config(w, h, COUNTED_SPP, 1, 1);
    let film = match what {
        Render::Stratified => image_chain::render_stratified(scene, COUNTED_SPP, 1).unwrap(),
        Render::Metropolis => {
            image_chain::render_metropolis(scene, &cfg, &|_| {})
                .unwrap()
                .film
        }
        Render::Flat => {
            image_chain::render_metropolis(&Flat(w, h), &cfg, &|_| {})
                .unwrap()
                .film
        }
        Render::Hand => return hand_written_chain(w, h, 1).0,
    };
    film.mean()[1]
}

/// The radiance calls at `points`, in order.
#[inline(never)]
fn replay_once(scene: &MotionScene, points: &[(f64, f64, f64)]) -> f64 {
    let mut acc = 0.0;
    for &(u, v, t) in points {
        acc += scene.radiance(black_box(u), v, t)[1];
    }
    acc
}

/// For callgrind, which counts the instructions of `render_once` and of `replay_once`
/// (one at a time, with `--toggle-collect`): the render named `what`, then the radiance
/// calls it made, replayed alone. Prints how many samples and calls that was.
fn instructions(scene: &MotionScene, what: &str) {
    let what = match what {
        "stratified" => Render::Stratified,
        "metropolis" => Render::Metropolis,
        "flat" => Render::Flat,
        "hand" => Render::Hand,
        _ => {
            eprintln!("--instructions needs one of: stratified, metropolis, flat, hand");
            std::process::exit(2);
        }
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let (w, h) = (scene.width(), scene.height());
    let points = match what {
        Render::Stratified => traced_points(scene, |l| {
            pool.install(|| black_box(image_chain::render_stratified(l, COUNTED_SPP, 1).unwrap()));
        }),
        Render::Metropolis => traced_points(scene, |l| {
            let cfg = metro_config(w, h, COUNTED_SPP, 1, 1);
            pool.install(|| black_box(image_chain::render_metropolis(l, &cfg, &|_| {}).unwrap()));
        }),
        Render::Flat | Render::Hand => Vec::new(),
    };
    black_box(pool.install(|| render_once(scene, what)));
    black_box(replay_once(scene, &points));
    let samples = match what {
        Render::Hand => HAND_STEPS as usize,
        _ => COUNTED_SPP * w * h,
    };
    println!("samples {samples} calls {}", points.len());
}

/// An image that costs next to nothing: constant grey.
struct Flat(usize, usize);

impl image_chain::ImageFunction for Flat {
    fn width(&self) -> usize {
        self.0
    }
    fn height(&self) -> usize {
        self.1
    }
    fn radiance(&self, _: f64, _: f64, _: f64) -> [f64; 3] {
        [0.5; 3]
    }
}
