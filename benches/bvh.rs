//! Rays per second of the BVH's queries on the three scenes of chapter 5 (the Cornell box,
//! 36 triangles; the glass-sphere box, 1,304; the door scene, 50), single thread, against
//! testing every triangle (brute force) on the same rays in the same run.
//!
//! Three ray sets: the 128 × 128 camera rays through pixel centres, and one diffuse bounce
//! (cosine-distributed about the normal) from each camera ray's hit point: less coherent
//! rays starting on surfaces, both asking for the closest hit; and a shadow ray from each
//! bounce's hit point to a point on a light, asking only whether anything is in the way
//! (the next-event-estimation query). Each figure is the best of several repeats.
//!
//!     cargo bench --bench bvh
//!     BVH_BENCH_SUMMARY=book/pages/figures/speed/bvh.json cargo bench --bench bvh
//!
//! The second also writes what it prints there as JSON (the date, the load average before
//! and after, and per scene its triangles, nodes and one row per ray set), which the book
//! quotes.

mod common;

use std::hint::black_box;
use std::time::Instant;

use metropolis::render::geometry::bvh::brute_force_intersect;
use metropolis::render::geometry::ray::{Ray, offset_origin};
use metropolis::render::light::LightSampler;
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
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let load = |name: &str| Scene::load(&dir.join(name)).expect("a scene of scenes/");
    let scenes = [
        (
            "cornell-box",
            "Cornell box",
            Scene::cornell_box([128, 128]).expect("the embedded Cornell box"),
        ),
        (
            "cornell-glass",
            "Cornell box, glass sphere",
            load("cornell-glass"),
        ),
        ("door-ajar", "door ajar", load("door-ajar")),
    ];
    let load_before = common::load_average();
    let summaries: Vec<serde_json::Value> = scenes
        .iter()
        .map(|(key, name, scene)| bench(key, name, scene))
        .collect();
    if let Some(path) = std::env::var_os("BVH_BENCH_SUMMARY") {
        let json = serde_json::json!({
            "date": common::today(),
            "repeats": REPEATS,
            "load_average_before": load_before,
            "load_average_after": common::load_average(),
            "scenes": summaries,
        });
        common::write_summary(std::path::Path::new(&path), &json);
    }
}

/// Times the three ray sets on `scene` and prints them; the scene's part of the summary.
fn bench(key: &str, scene_name: &str, scene: &Scene) -> serde_json::Value {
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
    // From each bounce's hit point towards a point on a light: t = 1 is the light point.
    let lights = LightSampler::new(scene);
    let shadow_rays: Vec<Ray> = bounce_rays
        .iter()
        .filter_map(|ray| {
            let h = scene.intersect(ray, f64::INFINITY)?;
            let p = ray.at(h.t);
            let n = scene.triangle(&h).normal();
            let u = [uniform(&mut r), uniform(&mut r), uniform(&mut r)];
            let ls = lights.sample(scene, u);
            let origin = offset_origin(p, n, ls.p - p);
            Some(Ray::new(origin, ls.p - origin))
        })
        .collect();
    let triangles = scene.bvh.triangles();
    println!(
        "{scene_name}: {} triangles, {} BVH nodes; single thread, best of {REPEATS}",
        triangles.len(),
        scene.bvh.node_count()
    );
    let mut rows = Vec::new();
    for (set, name, rays) in [
        ("camera", "camera rays (128x128)", &camera_rays),
        ("bounce", "diffuse bounce rays", &bounce_rays),
    ] {
        let bvh = rays_per_second(rays, 40, |ray| {
            scene.intersect(ray, f64::INFINITY).map_or(0.0, |h| h.t)
        });
        let brute = rays_per_second(rays, if triangles.len() > 100 { 1 } else { 10 }, |ray| {
            brute_force_intersect(triangles, ray, f64::INFINITY).map_or(0.0, |h| h.t)
        });
        rows.push(report(set, name, bvh, brute, rays.len()));
    }
    // Shadow rays stop short of the light point, as the path tracer's do.
    let t_max = 1.0 - 1e-6;
    let bvh = rays_per_second(&shadow_rays, 40, |ray| {
        f64::from(u8::from(scene.occluded(ray, t_max)))
    });
    let brute = rays_per_second(
        &shadow_rays,
        if triangles.len() > 100 { 1 } else { 10 },
        |ray| {
            f64::from(u8::from(
                brute_force_intersect(triangles, ray, t_max).is_some(),
            ))
        },
    );
    let blocked = shadow_rays
        .iter()
        .filter(|ray| scene.occluded(ray, t_max))
        .count();
    let mut shadow = report(
        "shadow",
        &format!("shadow rays ({blocked} blocked)"),
        bvh,
        brute,
        shadow_rays.len(),
    );
    shadow["blocked"] = blocked.into();
    rows.push(shadow);
    serde_json::json!({
        "scene": key,
        "triangles": triangles.len(),
        "nodes": scene.bvh.node_count(),
        "rays": rows,
    })
}

/// Prints one ray set's rates; its row of the summary (`set`: camera, bounce or shadow).
fn report(set: &str, name: &str, bvh: f64, brute: f64, rays: usize) -> serde_json::Value {
    println!(
        "{name:>30}: BVH {:6.2} M rays/s, brute force {:6.2} M rays/s, ratio {:.2}x ({rays} rays)",
        bvh / 1e6,
        brute / 1e6,
        bvh / brute,
    );
    serde_json::json!({
        "set": set,
        "rays": rays,
        "bvh_m_rays_per_second": bvh / 1e6,
        "brute_force_m_rays_per_second": brute / 1e6,
        "ratio": bvh / brute,
    })
}
