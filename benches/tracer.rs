//! Rays per second of chapter 3's ray tracer: `Scene::radiance` over the default scene at
//! 320 × 240, single thread, every pixel at a fixed grid of image points and times (no
//! random numbers, so only the tracer is timed). Each call traces one camera ray and one
//! shadow ray per light facing the hit point; both calls per second and rays per second
//! are reported, the best of several repeats.
//!
//!     cargo bench --bench tracer

use std::hint::black_box;
use std::time::Instant;

use metropolis::motion_scene::Scene;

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
}
