//! The path tracer against closed forms: a furnace (a closed, uniformly emitting and
//! reflecting box) whose radiance is `Le / (1 - rho)` everywhere, directly visible light
//! only at depth 0, thread-count independence, and extreme cameras.

use std::sync::atomic::AtomicBool;

use glam::DVec3;
use metropolis::app::experiments::ch05;
use metropolis::render::integrators::image_render::render;
use metropolis::render::integrators::path_tracer::{PathTracer, render_path};
use metropolis::render::scene::{Scene, SceneDescription};

use crate::scenes_for_tests::{LE, RHO, furnace, specular_cornell};

#[test]
fn the_furnace_box_gives_le_over_one_minus_rho_at_every_pixel() {
    let scene = furnace(6);
    // Every wall faces the inside of the box.
    for t in scene.bvh.triangles() {
        assert!(t.normal().dot(-t.centroid()) > 0.0);
    }
    assert_eq!(scene.emitters.len(), 12);
    let tracer = PathTracer::new(&scene, None, 77);
    let exact: Vec<f64> = (0..3).map(|c| LE[c] / (1.0 - RHO[c])).collect();
    let n = 400;
    let rays0 = metropolis::render::scene::rays_on_this_thread();
    let (mut pooled_sum, mut pooled_var) = (DVec3::ZERO, DVec3::ZERO);
    let pixels = 36.0;
    for py in 0..6 {
        for px in 0..6 {
            let (mut sum, mut sum2) = (DVec3::ZERO, DVec3::ZERO);
            for s in 0..n {
                let l = tracer.pixel_sample(px, py, s);
                sum += l;
                sum2 += l * l;
            }
            let mean = sum / n as f64;
            let var = (sum2 / n as f64 - mean * mean) * (n as f64 / (n as f64 - 1.0));
            pooled_sum += mean;
            pooled_var += var / n as f64;
            for c in 0..3 {
                // 108 checks at 5 standard errors: false alarm about 6e-5 (normal
                // approximation to the mean of 400 samples).
                let se = (var[c] / n as f64).sqrt();
                assert!(se > 0.0);
                assert!(
                    (mean[c] - exact[c]).abs() < 5.0 * se,
                    "pixel ({px}, {py}) channel {c}: {} vs {} (se {se})",
                    mean[c],
                    exact[c]
                );
            }
        }
    }
    // All pixels together: a tighter check of the same mean (false alarm 6e-7 per channel).
    let mean = pooled_sum / pixels;
    let se = (pooled_var / (pixels * pixels)).powf(0.5);
    for c in 0..3 {
        assert!(
            (mean[c] - exact[c]).abs() < 5.0 * se[c],
            "channel {c}: {} vs {} (se {})",
            mean[c],
            exact[c],
            se[c]
        );
    }
    assert!(metropolis::render::scene::rays_on_this_thread() - rays0 > 36 * n as u64);
}

#[test]
fn at_depth_zero_only_the_directly_seen_light_appears() {
    let scene = Scene::cornell_box([24, 24]).unwrap();
    let film = render_path(&scene, 4, Some(0), 1, &|_| {});
    let le = [18.387, 13.9873, 6.75357];
    let mut lit = 0;
    for p in film.pixels() {
        // A pixel's mean is (seen light samples / 4) · Le.
        let k = p[0] / le[0] * 4.0;
        assert!(
            (k - k.round()).abs() < 1e-9 && (0.0..=4.0 + 1e-9).contains(&k),
            "{p:?}"
        );
        for c in 0..3 {
            assert!((p[c] - k / 4.0 * le[c]).abs() < 1e-9);
        }
        if k > 0.5 {
            lit += 1;
        }
    }
    // The light is seen from below; it is a few pixels, not none and not the whole image.
    assert!(lit > 0 && lit < 24 * 24 / 4, "{lit}");
}

#[test]
fn the_image_does_not_depend_on_the_number_of_threads() {
    let scene = Scene::cornell_box([16, 12]).unwrap();
    let render = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| render_path(&scene, 3, None, 9, &|_| {}))
    };
    let one = render(1);
    let three = render(3);
    assert_eq!(one.pixels(), three.pixels());
    assert!(one.mean().iter().all(|&m| m > 0.0));
    // A different seed gives a different image (the seed is used).
    let other = render_path(&scene, 3, None, 10, &|_| {});
    assert_ne!(one.pixels(), other.pixels());
}

#[test]
fn a_camera_inside_a_closed_box_sees_a_finite_black_image() {
    // Inside the Cornell box's large box: closed, no light inside.
    let mut d: SceneDescription = Scene::cornell_box_description();
    d.resolution = [8, 8];
    d.camera.origin = [-0.33, -0.4, -0.28];
    d.camera.look_at = [0.0, -0.4, 0.5];
    d.camera.fov_degrees = 120.0;
    let scene = Scene::from_memory(
        &d,
        "inside",
        &[
            (
                "cornell-box.obj",
                metropolis::render::scene::CORNELL_BOX_OBJ,
            ),
            (
                "cornell-box.mtl",
                metropolis::render::scene::CORNELL_BOX_MTL,
            ),
        ],
    )
    .unwrap();
    let film = render_path(&scene, 8, None, 3, &|_| {});
    film.check_finite().unwrap();
    assert!(film.pixels().iter().all(|p| *p == [0.0; 3]));
}

#[test]
fn a_render_cancelled_before_it_starts_writes_nothing() {
    let tmp = tempfile::Builder::new()
        .prefix("metropolis-ch05-cancel-")
        .tempdir()
        .unwrap();
    let out = tmp.path();
    let cfg = ch05::LightTransportConfig {
        width: Some(8),
        height: Some(6),
        spp: 4,
        bootstrap: Some(500),
        chains: Some(4),
        ..ch05::LightTransportConfig::new(1)
    };
    let scene = ch05::load_scene(&cfg).unwrap();
    // Path tracing, BDPT, and MLT stopped in its bootstrap: no sample, no image
    for integrator in [
        ch05::Integrator::Path,
        ch05::Integrator::Bdpt,
        ch05::Integrator::Mlt,
    ] {
        let cfg = ch05::LightTransportConfig {
            integrator,
            ..cfg.clone()
        };
        let e = ch05::run(&cfg, &scene, out, &|_| {}, &AtomicBool::new(true))
            .err()
            .unwrap();
        assert!(e.to_string().contains("nothing written"), "{e}");
        assert_eq!(std::fs::read_dir(out).unwrap().count(), 0);
    }
    // Not cancelled: complete, every sample taken.
    let tracer = PathTracer::new(&scene, None, 1);
    let done = render(&tracer, 2, &|_| {}, &AtomicBool::new(false));
    assert!(done.complete);
    assert_eq!((done.samples, done.spp_done), (8 * 6 * 2, 2));
}

/// The image mean and its standard error per channel, from `spp` samples per pixel.
fn image_mean(tracer: &PathTracer, size: usize, spp: usize) -> (DVec3, DVec3) {
    let (mut sum, mut sum2) = (DVec3::ZERO, DVec3::ZERO);
    for py in 0..size {
        for px in 0..size {
            for s in 0..spp {
                let l = tracer.pixel_sample(px, py, s);
                sum += l;
                sum2 += l * l;
            }
        }
    }
    // Every sample is an independent estimate of the image mean.
    let n = (size * size * spp) as f64;
    let mean = sum / n;
    let var = (sum2 / n - mean * mean) * (n / (n - 1.0));
    (mean, (var / n).powf(0.5))
}

#[test]
fn next_event_estimation_with_mis_agrees_with_bsdf_sampling_alone() {
    // Diffuse, mirror and glass surfaces; the two estimators share no sampling decision
    // about the lights. 3 channels at 5 standard errors: false alarm about 2e-6.
    let scene = specular_cornell(8);
    let with = PathTracer::new(&scene, None, 21);
    let without = PathTracer {
        nee: false,
        seed: 22,
        ..with.clone()
    };
    let (a, sa) = image_mean(&with, 8, 1024);
    let (b, sb) = image_mean(&without, 8, 4096);
    for c in 0..3 {
        let se = (sa[c] * sa[c] + sb[c] * sb[c]).sqrt();
        assert!(se > 0.0 && se < 0.05 * a[c], "se {se} of {}", a[c]);
        assert!(
            (a[c] - b[c]).abs() < 5.0 * se,
            "channel {c}: NEE+MIS {} vs BSDF only {} (se {se})",
            a[c],
            b[c]
        );
    }
    // Light sampling is the point of NEE: its per-sample standard deviation (se · √n, with
    // four times fewer samples) must be smaller than that of BSDF sampling alone.
    let (sd_a, sd_b) = (sa * 1.0, sb * 2.0);
    assert!(sd_a.x < sd_b.x, "{sd_a} vs {sd_b}");
}

/// A lone emitter seen from behind lights nothing: every point the camera sees is on the
/// emitter's plane, where next-event estimation's light points meet it edge-on. Every
/// sample is exactly zero, not zero up to rounding.
#[test]
fn an_emitter_seen_from_behind_is_exactly_black() {
    let description = SceneDescription::parse(
        r#"{"obj": "away.obj", "resolution": [8, 8], "camera": {"origin": [0, 0, 3.9], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov_degrees": 39.3}}"#,
        "away/scene.json",
    )
    .unwrap();
    let obj = "mtllib away.mtl\nusemtl light\nv -0.5 -0.5 0\nv -0.5 0.5 0\nv 0.5 0.5 0\nv 0.5 -0.5 0\nf 1 2 3 4\n";
    let mtl = "newmtl light\nKd 0.5 0.5 0.5\nKe 10 10 10\n";
    let scene = Scene::from_memory(
        &description,
        "away",
        &[("away.obj", obj), ("away.mtl", mtl)],
    )
    .unwrap();
    for max_depth in [Some(1), None] {
        let tracer = PathTracer::new(&scene, max_depth, 5);
        for py in 0..8 {
            for px in 0..8 {
                for s in 0..64 {
                    let l = tracer.pixel_sample(px, py, s);
                    assert_eq!(l, DVec3::ZERO, "pixel ({px}, {py}) sample {s}");
                }
            }
        }
    }
}
