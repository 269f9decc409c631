//! Bidirectional path tracing against the path tracer and against closed forms: each
//! strategy alone is unbiased (it agrees with the MIS combination), BDPT and the path
//! tracer agree on the Cornell box (diffuse, and with a mirror and a glass box), the furnace
//! box gives `Le / (1 - rho)` at every pixel, the render loop sums exactly what the samples
//! give in whole-image passes, and the image does not depend on the number of threads.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use glam::DVec3;
use metropolis::render::integrators::bdpt::{
    Bdpt, Subpaths, connect, generate_camera_subpath, generate_light_subpath, mis_weight,
    render_bdpt,
};
use metropolis::render::integrators::image_render::{PixelIntegrator, Render, render};
use metropolis::render::integrators::path_tracer::PathTracer;
use metropolis::render::light::LightSampler;
use metropolis::render::scene::Scene;
use metropolis::rng::{self, uniform};
use rayon::prelude::*;

use crate::scenes_for_tests::{LE, RHO, furnace, furnace_with, specular_cornell};

/// The image mean and its standard error per channel from `spp` BDPT samples per pixel.
/// A sample's total (its pixel's estimate plus all its splats) is an independent estimate
/// of the image mean: its camera strategies estimate its pixel (a uniform pixel), its
/// splats, whose importance is normalised over the whole image, the mean of all pixels.
fn bdpt_image_mean(bdpt: &Bdpt, spp: usize) -> (DVec3, DVec3) {
    let cam = bdpt.scene.camera;
    let (w, h) = (cam.width() as usize, cam.height() as usize);
    // Rows in parallel, summed in row order.
    let rows: Vec<(DVec3, DVec3)> = (0..h)
        .into_par_iter()
        .map(|py| {
            let mut paths = Subpaths::default();
            let (mut sum, mut sum2) = (DVec3::ZERO, DVec3::ZERO);
            for px in 0..w {
                for s in 0..spp {
                    let mut splats = DVec3::ZERO;
                    let own = bdpt.sample(px, py, s, &mut paths, &mut |_, _, l| splats += l);
                    let total = own + splats;
                    sum += total;
                    sum2 += total * total;
                }
            }
            (sum, sum2)
        })
        .collect();
    mean_and_se(&rows, (w * h * spp) as f64)
}

/// The mean and standard error of the mean of `n` samples from row sums of x and x².
fn mean_and_se(rows: &[(DVec3, DVec3)], n: f64) -> (DVec3, DVec3) {
    let (mut sum, mut sum2) = (DVec3::ZERO, DVec3::ZERO);
    for (a, b) in rows {
        sum += *a;
        sum2 += *b;
    }
    let mean = sum / n;
    let var = (sum2 / n - mean * mean) * (n / (n - 1.0));
    (mean, (var / n).powf(0.5))
}

/// The path tracer's image mean and standard error (every sample estimates it).
fn path_image_mean(tracer: &PathTracer, spp: usize) -> (DVec3, DVec3) {
    let cam = tracer.scene.camera;
    let (w, h) = (cam.width() as usize, cam.height() as usize);
    let rows: Vec<(DVec3, DVec3)> = (0..h)
        .into_par_iter()
        .map(|py| {
            let (mut sum, mut sum2) = (DVec3::ZERO, DVec3::ZERO);
            for px in 0..w {
                for s in 0..spp {
                    let l = tracer.pixel_sample(px, py, s);
                    sum += l;
                    sum2 += l * l;
                }
            }
            (sum, sum2)
        })
        .collect();
    mean_and_se(&rows, (w * h * spp) as f64)
}

fn assert_agree(what: &str, a: (DVec3, DVec3), b: (DVec3, DVec3)) {
    for c in 0..3 {
        let se = (a.1[c] * a.1[c] + b.1[c] * b.1[c]).sqrt();
        assert!(
            se > 0.0 && se < 0.05 * a.0[c],
            "{what}: se {se} of {}",
            a.0[c]
        );
        assert!(
            (a.0[c] - b.0[c]).abs() < 5.0 * se,
            "{what}, channel {c}: {} vs {} (se {se})",
            a.0[c],
            b.0[c]
        );
    }
}

#[test]
fn bdpt_and_the_path_tracer_agree_on_the_cornell_box() {
    // Unbounded paths (Russian roulette) in both; independent seeds. 3 channels at 5
    // combined standard errors: false alarm about 2e-6 (normal approximation, 65k samples).
    let scene = Scene::cornell_box([16, 16]).unwrap();
    let bdpt = bdpt_image_mean(&Bdpt::new(&scene, None, 31), 256);
    let path = path_image_mean(&PathTracer::new(&scene, None, 32), 256);
    assert_agree("Cornell box", bdpt, path);
    // Bounded paths: the same set of paths (at most 3 bounces) in both.
    let bdpt = bdpt_image_mean(&Bdpt::new(&scene, Some(3), 33), 256);
    let path = path_image_mean(&PathTracer::new(&scene, Some(3), 34), 256);
    assert_agree("Cornell box, 3 bounces", bdpt, path);
    // Without the bounces beyond the first the image is darker: the test can tell.
    let direct = path_image_mean(&PathTracer::new(&scene, Some(1), 35), 256);
    assert!(
        direct.0.x < bdpt.0.x - 10.0 * bdpt.1.x,
        "{direct:?} {bdpt:?}"
    );
}

#[test]
fn bdpt_and_the_path_tracer_agree_with_a_mirror_and_a_glass_box() {
    // Delta vertices cannot be connected through; their strategies get weight zero and the
    // others must make up for it. False alarm about 2e-6, as above. The image mean does not
    // depend on the resolution, so the (noisier) path tracer takes many samples of a
    // smaller image; giving the impossible strategies weight anyway loses about 4% of the
    // image, about 9 standard errors here.
    let bdpt = bdpt_image_mean(&Bdpt::new(&specular_cornell(12), None, 41), 768);
    let path = path_image_mean(&PathTracer::new(&specular_cornell(8), None, 42), 16384);
    assert_agree("specular Cornell box", bdpt, path);
}

#[test]
fn each_strategy_alone_agrees_with_the_mis_combination() {
    // For full paths of 2, 3 and 4 vertices, every strategy (s, t) with s + t vertices,
    // unweighted, estimates the same image mean as their MIS combination. Paired per-sample
    // differences; 9 strategies x 3 channels at 5 standard errors: false alarm about 2e-5.
    let scene = Scene::cornell_box([8, 8]).unwrap();
    let cam = scene.camera;
    let lights = LightSampler::new(&scene);
    let mut rng = rng::stream(51, 0);
    let (mut z, mut y) = (Vec::new(), Vec::new());
    let n = 200_000;
    // [length][s]: sums of (unweighted - combined) and of its square; the combined sums.
    let mut diff = [[DVec3::ZERO; 5]; 5];
    let mut diff2 = [[DVec3::ZERO; 5]; 5];
    let mut combined = [DVec3::ZERO; 5];
    for _ in 0..n {
        let uv = (8.0 * uniform(&mut rng), 8.0 * uniform(&mut rng));
        let nz = generate_camera_subpath(&scene, &cam, uv, Some(2), &mut rng, &mut z);
        let ny = generate_light_subpath(&scene, &lights, Some(2), &mut rng, &mut y);
        for len in 2..=4 {
            let mut each = [DVec3::ZERO; 5];
            let mut mis = DVec3::ZERO;
            for s in 0..len {
                let t = len - s;
                if t > nz || s > ny {
                    continue;
                }
                if let Some(c) = connect(&scene, &cam, &z[..t], &y[..s]) {
                    each[s] = c.l;
                    mis += c.l * mis_weight(&scene, &lights, &cam, &z[..t], &y[..s]);
                }
            }
            combined[len] += mis;
            for s in 0..len {
                let d = each[s] - mis;
                diff[len][s] += d;
                diff2[len][s] += d * d;
            }
        }
    }
    let nf = n as f64;
    for len in 2..=4 {
        assert!(
            combined[len].min_element() > 0.0,
            "{len}: {:?}",
            combined[len]
        );
        for s in 0..len {
            let mean = diff[len][s] / nf;
            let var = (diff2[len][s] / nf - mean * mean) * (nf / (nf - 1.0));
            let se = (var / nf).powf(0.5);
            for c in 0..3 {
                assert!(se[c] > 0.0, "{len} {s}");
                assert!(
                    mean[c].abs() < 5.0 * se[c],
                    "{len} vertices, s = {s}, channel {c}: mean difference {} (se {}), combined {}",
                    mean[c],
                    se[c],
                    combined[len][c] / nf
                );
            }
        }
    }
}

/// The pixel a splat at image point `(u, v)` lands in (the film's box filter).
fn splat_pixel(u: f64, v: f64, w: usize, h: usize) -> usize {
    (v as usize).min(h - 1) * w + (u as usize).min(w - 1)
}

#[test]
fn the_furnace_box_gives_le_over_one_minus_rho_at_every_pixel() {
    let size = 6;
    let scene = furnace(size as u32);
    assert_eq!(scene.emitters.len(), 12);
    let bdpt = Bdpt::new(&scene, None, 61);
    let pixels = size * size;
    let spp = 200;
    // A sample of pixel q adds X_j to every pixel j (its own estimate to j = q, its splats
    // anywhere). Pixel j's estimate is sum_q mean_q(X_j); its variance is
    // sum_q var_q(X_j) / spp, estimated from the samples of each pixel q.
    let mut sum = vec![DVec3::ZERO; pixels * pixels];
    let mut sum2 = vec![DVec3::ZERO; pixels * pixels];
    let mut paths = Subpaths::default();
    let mut x = vec![DVec3::ZERO; pixels];
    for q in 0..pixels {
        for s in 0..spp {
            x.fill(DVec3::ZERO);
            let own = bdpt.sample(q % size, q / size, s, &mut paths, &mut |u, v, l| {
                x[splat_pixel(u, v, size, size)] += l;
            });
            x[q] += own;
            for j in 0..pixels {
                sum[q * pixels + j] += x[j];
                sum2[q * pixels + j] += x[j] * x[j];
            }
        }
    }
    let n = spp as f64;
    let exact = DVec3::from_array(std::array::from_fn(|c| LE[c] / (1.0 - RHO[c])));
    let film = render_bdpt(&scene, spp, None, 61, &|_| {});
    for j in 0..pixels {
        let (mut estimate, mut var) = (DVec3::ZERO, DVec3::ZERO);
        for q in 0..pixels {
            let mean = sum[q * pixels + j] / n;
            estimate += mean;
            var += (sum2[q * pixels + j] / n - mean * mean) * (n / (n - 1.0)) / n;
        }
        let se = var.powf(0.5);
        for c in 0..3 {
            // 108 checks at 5 standard errors: false alarm about 6e-5 (normal approximation).
            assert!(se[c] > 0.0 && se[c] < 0.05 * exact[c], "pixel {j}: se {se}");
            assert!(
                (estimate[c] - exact[c]).abs() < 5.0 * se[c],
                "pixel {j} channel {c}: {} vs {} (se {})",
                estimate[c],
                exact[c],
                se[c]
            );
        }
        // render_bdpt sums exactly these samples (up to the order of the additions).
        let p = DVec3::from(film.pixels()[j]);
        assert!(
            (p - estimate).abs().max_element() < 1e-9 * exact.max_element(),
            "{p} {estimate}"
        );
    }
    assert_eq!(film.outside_count(), 0);
}

#[test]
fn the_image_does_not_depend_on_the_number_of_threads() {
    let scene = Scene::cornell_box([16, 12]).unwrap();
    let render = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| render_bdpt(&scene, 3, None, 9, &|_| {}))
    };
    let one = render(1);
    let three = render(3);
    assert_eq!(one.pixels(), three.pixels());
    assert!(one.mean().iter().all(|&m| m > 0.0));
    let other = render_bdpt(&scene, 3, None, 10, &|_| {});
    assert_ne!(one.pixels(), other.pixels());
    // Progress reports every sample once.
    let done = std::sync::atomic::AtomicU64::new(0);
    render_bdpt(&scene, 2, Some(2), 9, &|k| {
        done.fetch_add(k, std::sync::atomic::Ordering::Relaxed);
    });
    assert_eq!(done.into_inner(), 16 * 12 * 2);
}

/// A shipped scene at a small resolution (the image mean does not depend on it).
fn shipped(name: &str, size: u32) -> Scene {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name);
    let mut d =
        metropolis::render::scene::SceneDescription::from_file(&dir.join("scene.json")).unwrap();
    d.resolution = [size, size];
    Scene::from_description(&d, &dir, name).unwrap()
}

#[test]
fn bdpt_and_the_path_tracer_agree_on_the_glass_sphere_and_door_ajar_scenes() {
    // False alarm about 2e-6 per scene, as above (the power check inside assert_agree
    // requires a standard error under 5% of the mean, so neither can pass by being noisy).
    let glass = shipped("cornell-glass", 12);
    let bdpt = bdpt_image_mean(&Bdpt::new(&glass, None, 51), 512);
    let path = path_image_mean(
        &PathTracer::new(&shipped("cornell-glass", 8), None, 52),
        8192,
    );
    assert_agree("glass sphere", bdpt, path);
    let door = shipped("door-ajar", 12);
    let bdpt = bdpt_image_mean(&Bdpt::new(&door, None, 53), 512);
    let path = path_image_mean(&PathTracer::new(&shipped("door-ajar", 8), None, 54), 8192);
    assert_agree("door ajar", bdpt, path);
}

/// Renders `spp` samples per pixel with `integrator`, cancelled once `stop_after` samples
/// per pixel are done.
fn render_cancelled_after<I: PixelIntegrator>(
    integrator: &I,
    spp: usize,
    stop_after: u64,
) -> Render {
    let (w, h) = integrator.resolution();
    let cancel = AtomicBool::new(false);
    let done = AtomicU64::new(0);
    let progress = |n: u64| {
        let total = done.fetch_add(n, Ordering::Relaxed) + n;
        if total >= stop_after * (w * h) as u64 {
            cancel.store(true, Ordering::Relaxed);
        }
    };
    render(integrator, spp, &progress, &cancel)
}

#[test]
fn a_render_stopped_after_k_passes_is_the_render_of_k_samples() {
    // Whole-image passes: stopped after pass k, every pixel has k samples, bit for bit the
    // image of a k-sample render (both integrators; BDPT's splats are scaled by the samples
    // taken)
    let scene = Scene::cornell_box([12, 10]).unwrap();
    let bdpt = Bdpt::new(&scene, None, 5);
    let path = PathTracer::new(&scene, None, 6);
    for k in [1, 3] {
        let cut = render_cancelled_after(&bdpt, 64, k);
        assert!(!cut.complete);
        assert_eq!((cut.spp_done, cut.samples), (k as usize, k * 120));
        assert_eq!(
            cut.film,
            render(&bdpt, k as usize, &|_| {}, &AtomicBool::new(false)).film
        );
        let cut = render_cancelled_after(&path, 64, k);
        assert_eq!(cut.spp_done, k as usize);
        assert_eq!(
            cut.film,
            render(&path, k as usize, &|_| {}, &AtomicBool::new(false)).film
        );
    }
    // Stopped within the first pass: the pixels done have one sample, the others none
    let cut = render_cancelled_after(&bdpt, 64, 0);
    assert!(cut.samples > 0 && cut.samples < 120, "{}", cut.samples);
    assert_eq!(cut.spp_done, 0);
    cut.film.check_finite().unwrap();
}

#[test]
fn a_furnace_at_the_roulette_cap_gives_le_over_one_minus_rho() {
    // Albedo 0.99: the walks keep every channel of beta at most 0.99, as the cap; paths
    // last about 100 bounces. Albedo 0.992: the cap binds, the weights grow as
    // (0.992 / 0.99)^k while the walk survives with 0.99^k, and the variance stays finite
    // (0.992^2 < 0.99). Each check at 5 standard errors (false alarm about 6e-7, normal
    // approximation), with the power check that the error is under 5% of the answer (10%
    // for BDPT, whose 256 samples of ~100-bounce subpaths take seconds: a walk that forgot
    // to divide by its survival probability would be off by half).
    for rho in [0.99, 0.992] {
        let exact = 1.0 / (1.0 - rho);
        let path = path_image_mean(
            &PathTracer::new(&furnace_with(4, [rho; 3], [1.0; 3]), None, 71),
            256,
        );
        let bdpt = bdpt_image_mean(
            &Bdpt::new(&furnace_with(4, [rho; 3], [1.0; 3]), None, 72),
            16,
        );
        for (name, (mean, se), power) in [("path", path, 0.05), ("bdpt", bdpt, 0.1)] {
            println!("{name} at {rho}: {} ± {} (exact {exact})", mean.x, se.x);
            assert!(se.x < power * exact, "{name} at {rho}: se {}", se.x);
            assert!(
                (mean.x - exact).abs() < 5.0 * se.x,
                "{name} at {rho}: {} vs {exact} (se {})",
                mean.x,
                se.x
            );
        }
    }
}
