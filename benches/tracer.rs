//! Rays per second of chapter 3's ray tracer: `Scene::radiance` over the default scene at
//! 320 × 240, single thread, every pixel at a fixed grid of image points and times (no
//! random numbers, so only the tracer is timed). Each call traces one camera ray and one
//! shadow ray per light facing the hit point; both calls per second and rays per second
//! are reported, the best of several repeats.
//!
//! In the same run, samples per second of stratified and of Metropolis rendering (one
//! thread each, 16 samples per pixel), and the overhead of each over the bare radiance
//! calls: what the chain itself costs next to ray tracing.
//!
//!     cargo bench --bench tracer

use std::hint::black_box;
use std::time::Instant;

use metropolis::image_chain::{self, Filter, MetropolisConfig, Perturbation};
use metropolis::motion_scene::Scene;
use metropolis::recording::Recording;

const REPEATS: usize = 5;
const TIMES: usize = 8;

fn main() {
    let (w, h) = (320usize, 240usize);
    let scene = Scene::default_scene(w, h).expect("default scene");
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
    let mut best_random = 0.0f64;
    for _ in 0..REPEATS {
        let start = Instant::now();
        let mut acc = 0.0;
        for &(u, v, t) in &points {
            acc += scene.radiance(black_box(u), v, t)[1];
        }
        black_box(acc);
        best_random = best_random.max(points.len() as f64 / start.elapsed().as_secs_f64());
    }
    println!(
        "radiance at random points: {:.2} M calls/s",
        best_random / 1e6
    );

    // Stratified and Metropolis rendering on one thread, at 16 spp
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let spp = 16;
    let total = (spp * w * h) as u64;
    let metro_cfg = |seed: u64| MetropolisConfig {
        bootstrap: (total / 10) as usize,
        chains: 16,
        mutations: (total - total / 10) / 16,
        p_new: 0.1,
        perturbation: Perturbation::new(8.0, 0.01).unwrap(),
        recording: Recording::ExpectedValues,
        filter: Filter::Box,
        seed,
    };
    let (mut best_strat, mut best_metro, mut best_chain) = (0.0f64, 0.0f64, 0.0f64);
    for r in 0..REPEATS {
        let start = Instant::now();
        let film = pool.install(|| image_chain::render_stratified(&scene, spp, r as u64).unwrap());
        best_strat = best_strat.max(total as f64 / start.elapsed().as_secs_f64());
        black_box(film.mean());
        let start = Instant::now();
        let img = pool.install(|| {
            image_chain::render_metropolis(&scene, &metro_cfg(r as u64), &|_| {}).unwrap()
        });
        best_metro = best_metro.max(img.samples as f64 / start.elapsed().as_secs_f64());
        black_box(img.film.mean());
        // The chain alone: the same render of an image that costs almost nothing to evaluate
        let start = Instant::now();
        let img = pool.install(|| {
            image_chain::render_metropolis(&Flat(w, h), &metro_cfg(r as u64), &|_| {}).unwrap()
        });
        best_chain = best_chain.max(img.samples as f64 / start.elapsed().as_secs_f64());
        black_box(img.film.mean());
    }
    let ns = |rate: f64| 1e9 / rate;
    println!(
        "stratified rendering: {:.2} M samples/s ({:.0} ns/sample)",
        best_strat / 1e6,
        ns(best_strat)
    );
    println!(
        "Metropolis rendering: {:.2} M samples/s ({:.0} ns/sample)",
        best_metro / 1e6,
        ns(best_metro)
    );
    println!(
        "Metropolis on a free image (the chain alone): {:.2} M samples/s ({:.0} ns/sample), {:.1}% of a radiance call at random points ({:.0} ns)",
        best_chain / 1e6,
        ns(best_chain),
        100.0 * ns(best_chain) / ns(best_random),
        ns(best_random)
    );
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
