//! What the path-space mutation tests share: the chapter's scenes at a small size, and
//! BDPT's weighted candidate paths (each strategy's path with weight lum(w C)), whose
//! weighted distribution is the MLT target itself.
// Each test crate includes this module and uses only part of it.
#![allow(dead_code)]

use metropolis::bdpt::{connect, generate_camera_subpath, generate_light_subpath, mis_weight};
use metropolis::film::luminance;
use metropolis::path::Vertex;
use metropolis::path_space::{LightPath, PathSpace};
use metropolis::rng::{self, uniform};
use metropolis::scene::Scene;

/// A shipped scene (`scenes/<name>`) rendered at `size × size` pixels.
pub fn scene(name: &str, size: u32) -> Scene {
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

/// Calls `visit(path, weight)` for every strategy's path of BDPT sample `i`.
pub fn bdpt_sample(
    space: &PathSpace,
    seed: u64,
    i: u64,
    bufs: &mut (Vec<Vertex>, Vec<Vertex>),
    visit: &mut dyn FnMut(&LightPath, f64),
) {
    let scene = space.scene;
    let cam = &scene.camera;
    let mut r = rng::stream(seed, i);
    let uv = (
        uniform(&mut r) * cam.width() as f64,
        uniform(&mut r) * cam.height() as f64,
    );
    let max_depth = Some((space.max_vertices - 2) as u32);
    let nc = generate_camera_subpath(scene, cam, uv, max_depth, &mut r, &mut bufs.0);
    let nl = generate_light_subpath(scene, &space.lights, max_depth, &mut r, &mut bufs.1);
    let mut path = LightPath::default();
    for t in 1..=nc {
        for s in 0..=nl {
            if s + t < 2 || s + t > space.max_vertices {
                continue;
            }
            let (zs, ys) = (&bufs.0[..t], &bufs.1[..s]);
            let Some(c) = connect(scene, cam, zs, ys) else {
                continue;
            };
            let w = luminance((c.l * mis_weight(scene, &space.lights, cam, zs, ys)).to_array());
            if !(w > 0.0 && w.is_finite()) {
                continue;
            }
            path.vertices.clear();
            path.vertices.extend_from_slice(zs);
            path.vertices.extend(ys.iter().rev());
            if !space.end_on_light(&mut path.vertices) {
                continue;
            }
            space.evaluate(&mut path);
            if path.lum > 0.0 {
                visit(&path, w);
            }
        }
    }
}
