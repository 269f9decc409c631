//! MLT on path space: the path-space ratios against BDPT's own contributions, and MLT images
//! against BDPT references.

use std::sync::atomic::AtomicBool;

use metropolis::bdpt::{
    connect, generate_camera_subpath, generate_light_subpath, mis_weight, render_bdpt,
};
use metropolis::film::luminance;
use metropolis::mlt::{MltConfig, render_mlt};
use metropolis::path_space::{Generation, LightPath, Lobes, PathSpace};
use metropolis::rng::{self, uniform};
use metropolis::scene::Scene;

fn scene(name: &str, size: u32) -> Scene {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name)
        .join("scene.json");
    let mut s = Scene::load(&path).unwrap();
    let c = s.camera;
    s.camera = metropolis::camera::Camera::look_at(
        c.origin(),
        c.origin() + c.forward(),
        glam::DVec3::Y,
        39.3077,
        size,
        size,
    )
    .unwrap();
    s
}

#[test]
fn ratio_equals_bdpt_contribution_for_every_strategy() {
    for name in ["cornell-box", "cornell-glass", "door-ajar"] {
        let scene = Scene::load(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("scenes")
                .join(name)
                .join("scene.json"),
        )
        .unwrap();
        let space = PathSpace::new(&scene, Some(5));
        let cam = &scene.camera;
        let (mut zs, mut ys) = (Vec::new(), Vec::new());
        let mut checked = 0;
        let mut mis_checked = 0;
        // Rounding: BDPT's densities use the sampled directions, ours the directions between
        // the stored vertices, which differ by the ray origins' 1e-9 offsets.
        let (mut worst, mut loose) = (0.0f64, 0usize);
        for i in 0..4000u64 {
            let mut r = rng::stream(11, i);
            let uv = (
                uniform(&mut r) * cam.width() as f64,
                uniform(&mut r) * cam.height() as f64,
            );
            let nc = generate_camera_subpath(&scene, cam, uv, Some(5), &mut r, &mut zs);
            let nl = generate_light_subpath(&scene, &space.lights, Some(5), &mut r, &mut ys);
            for t in 1..=nc {
                for s in 0..=nl {
                    if s + t < 2 || s + t > 7 {
                        continue;
                    }
                    let Some(c) = connect(&scene, cam, &zs[..t], &ys[..s]) else {
                        continue;
                    };
                    let mut path = LightPath::default();
                    path.vertices.extend_from_slice(&zs[..t]);
                    path.vertices.extend(ys[..s].iter().rev());
                    assert!(space.end_on_light(&mut path.vertices));
                    let k = path.vertices.len() - 1;
                    let g = Generation {
                        l: 0,
                        c: t - 1,
                        m: k + 1,
                        lobes: Lobes::Sampled,
                    };
                    let ratio = space
                        .ratio(&path.vertices, g)
                        .expect("a strategy that made the path");
                    let rel = (ratio - c.l).abs().max_element() / c.l.abs().max_element();
                    assert!(
                        rel < 1e-8,
                        "{name} s={s} t={t}: ratio {ratio} vs bdpt {}",
                        c.l
                    );
                    checked += 1;
                    // MIS weight from the ratios of every strategy that could make this path.
                    let w = mis_weight(&scene, &space.lights, cam, &zs[..t], &ys[..s]);
                    let mut sum = 0.0;
                    for c2 in 0..=k {
                        let g2 = Generation {
                            l: 0,
                            c: c2,
                            m: k + 1,
                            lobes: Lobes::Sampled,
                        };
                        let d = space.density_over_target(&path.vertices, g2);
                        sum += d * d;
                    }
                    let d = space.density_over_target(&path.vertices, g);
                    let w2 = d * d / sum;
                    if !path.vertices.iter().any(|v| v.delta) {
                        let e = (w - w2).abs() / w.max(1e-300);
                        worst = worst.max(e);
                        loose += usize::from(e > 1e-6);
                        mis_checked += 1;
                    }
                }
            }
        }
        println!(
            "{name}: {checked} strategies, {mis_checked} MIS weights, worst {worst:e}, {loose} above 1e-6"
        );
        assert!(checked > 500 && mis_checked > 500, "{name}: too few paths");
        assert!(worst < 1e-4, "{name}: an MIS weight differs by {worst:e}");
        assert!(
            loose * 50 < mis_checked,
            "{name}: {loose} MIS weights differ by more than 1e-6"
        );
    }
}

#[test]
fn mlt_quick_look() {
    let scene = scene("cornell-box", 32);
    let cfg = MltConfig {
        bootstrap: 20_000,
        ..MltConfig::new(2_000_000, 1)
    };
    let r = render_mlt(&scene, &cfg, &|_| {}, &AtomicBool::new(false)).unwrap();
    let bd = render_bdpt(&scene, 256, None, 2, &|_| {});
    println!("b = {} ± {}", r.b, r.b_std_error);
    println!("mlt mean {:?} bdpt mean {:?}", r.film.mean(), bd.mean());
    println!(
        "lum mlt {} bdpt {}",
        luminance(r.film.mean()),
        luminance(bd.mean())
    );
    for (n, s) in &r.stats {
        println!(
            "{n}: {} proposals, {} accepted, {} invalid {} impossible",
            s.proposals, s.accepted, s.invalid, s.impossible
        );
    }
}
