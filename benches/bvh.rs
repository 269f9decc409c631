//! Rays per second of the BVH's closest-hit query on the Cornell box (36 triangles), and
//! on the glass-sphere box (1,300 triangles), single thread, against testing every
//! triangle (brute force) on the same rays in the same run.
//!
//! Two ray sets: the 128 × 128 camera rays through pixel centres, and one diffuse bounce
//! (cosine-distributed about the normal) from each camera ray's hit point: less coherent
//! rays starting on surfaces. Each figure is the best of several repeats.
//!
//!     cargo bench --bench bvh

use std::hint::black_box;
use std::time::Instant;

use metropolis::render::geometry::bvh::brute_force_intersect;
use metropolis::render::geometry::ray::{Ray, offset_origin};
use metropolis::render::scene::Scene;
use metropolis::rng::{self, uniform};

const REPEATS: usize = 5;

/// Best rays per second of `query` over `rays`, `passes` times per repeat.
fn rays_per_second(rays: &[Ray], passes: usize, query: impl Fn(&Ray) -> f64) -> f64 {
    let mut best = 0.0f64;
    for _ in 0..REPEATS {
        let start = Instant::now();
        let mut acc = 0.0;
        for _ in 0..passes {
            for ray in rays {
                acc += query(black_box(ray));
            }
        }
        black_box(acc);
        best = best.max((passes * rays.len()) as f64 / start.elapsed().as_secs_f64());
    }
    best
}

fn main() {
    let glass = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-glass");
    let scenes = [
        (
            "Cornell box",
            Scene::cornell_box([128, 128]).expect("the embedded Cornell box"),
        ),
        (
            "Cornell box, glass sphere",
            Scene::load(&glass).expect("scenes/cornell-glass"),
        ),
    ];
    for (name, scene) in &scenes {
        bench(name, scene);
    }
}

fn bench(scene_name: &str, scene: &Scene) {
    let cam = &scene.camera;
    let camera_rays: Vec<Ray> = (0..cam.height())
        .flat_map(|v| (0..cam.width()).map(move |u| (u, v)))
        .map(|(u, v)| cam.generate_ray(u as f64 + 0.5, v as f64 + 0.5))
        .collect();
    // One cosine-weighted bounce from each camera hit, on the side the ray came from.
    let mut r = rng::stream(1, 0);
    let bounce_rays: Vec<Ray> = camera_rays
        .iter()
        .filter_map(|ray| {
            let h = scene.intersect(ray, f64::INFINITY)?;
            let mut n = scene.triangle(&h).normal();
            if n.dot(ray.direction) > 0.0 {
                n = -n;
            }
            let (a, b) = (uniform(&mut r), uniform(&mut r));
            let (s, t) = (n.any_orthonormal_pair().0, n.any_orthonormal_pair().1);
            let phi = std::f64::consts::TAU * a;
            let d = (b.sqrt() * (phi.cos() * s + phi.sin() * t) + (1.0 - b).sqrt() * n).normalize();
            let p = ray.at(h.t);
            Some(Ray::new(offset_origin(p, n, d), d))
        })
        .collect();
    let triangles = scene.bvh.triangles();
    println!(
        "{scene_name}: {} triangles, {} BVH nodes; single thread, best of {REPEATS}",
        triangles.len(),
        scene.bvh.node_count()
    );
    for (name, rays) in [
        ("camera rays (128x128)", &camera_rays),
        ("diffuse bounce rays", &bounce_rays),
    ] {
        let bvh = rays_per_second(rays, 40, |ray| {
            scene.intersect(ray, f64::INFINITY).map_or(0.0, |h| h.t)
        });
        let brute = rays_per_second(rays, if triangles.len() > 100 { 1 } else { 10 }, |ray| {
            brute_force_intersect(triangles, ray, f64::INFINITY).map_or(0.0, |h| h.t)
        });
        println!(
            "{name:>22}: BVH {:6.2} M rays/s, brute force {:6.2} M rays/s, ratio {:.2}x ({} rays)",
            bvh / 1e6,
            brute / 1e6,
            bvh / brute,
            rays.len()
        );
    }
}
