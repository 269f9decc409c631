//! The scenes the integrator tests share: the furnace (the inside of a closed box whose walls
//! all emit `LE` and reflect `RHO` diffusely, so that the radiance is `LE / (1 - RHO)`
//! everywhere) and the Cornell box with a mirror and a glass box (delta vertices).

use glam::DVec3;
use metropolis::render::scene::Scene;

pub const LE: [f64; 3] = [1.0, 2.0, 0.5];
pub const RHO: [f64; 3] = [0.5, 0.3, 0.8];

/// The OBJ of the inside of the cube [-1, 1]^3: six quads wound so that their front
/// (winding) normals point inwards.
pub fn inward_cube_obj() -> String {
    let mut obj = String::from("mtllib furnace.mtl\nusemtl wall\n");
    let mut count = 0;
    for axis in 0..3 {
        for sign in [-1.0, 1.0] {
            let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
            let mut quad = Vec::new();
            for (s, t) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                let mut p = [0.0; 3];
                p[axis] = sign;
                p[a] = s;
                p[b] = t;
                quad.push(DVec3::from(p));
            }
            // The winding normal is along +axis for this order; inwards is -sign.
            if sign > 0.0 {
                quad.reverse();
            }
            for p in &quad {
                obj.push_str(&format!("v {} {} {}\n", p.x, p.y, p.z));
            }
            obj.push_str(&format!(
                "f {} {} {} {}\n",
                count + 1,
                count + 2,
                count + 3,
                count + 4
            ));
            count += 4;
        }
    }
    obj
}

/// The furnace box at `size` × `size` pixels, the camera inside it.
pub fn furnace(size: u32) -> Scene {
    furnace_with(size, RHO, LE)
}

/// The furnace box with reflectance `rho` and emitted radiance `le` on every wall.
pub fn furnace_with(size: u32, rho: [f64; 3], le: [f64; 3]) -> Scene {
    let mut d = Scene::cornell_box_description();
    d.obj = "furnace.obj".into();
    d.resolution = [size, size];
    d.camera.origin = [0.1, -0.2, 0.3];
    d.camera.look_at = [0.5, 0.3, -1.0];
    d.camera.fov_degrees = 100.0;
    let mtl = format!(
        "newmtl wall\nKd {} {} {}\nKe {} {} {}\n",
        rho[0], rho[1], rho[2], le[0], le[1], le[2]
    );
    let obj = inward_cube_obj();
    Scene::from_memory(
        &d,
        "furnace",
        &[("furnace.obj", &obj), ("furnace.mtl", &mtl)],
    )
    .unwrap()
}

/// The Cornell box with a mirror small box and a glass large box (delta vertices).
pub fn specular_cornell(size: u32) -> Scene {
    let mut d = Scene::cornell_box_description();
    d.resolution = [size, size];
    let mut obj = String::new();
    let mut object = "";
    for line in metropolis::render::scene::CORNELL_BOX_OBJ.lines() {
        if let Some(name) = line.strip_prefix("o ") {
            object = name.trim();
        }
        let line = match (object, line.starts_with("usemtl")) {
            ("small-box", true) => "usemtl mirror",
            ("large-box", true) => "usemtl glass",
            _ => line,
        };
        obj.push_str(line);
        obj.push('\n');
    }
    let mtl = format!(
        "{}newmtl mirror\nKs 0.9 0.9 0.9\nillum 3\nnewmtl glass\nNi 1.5\nillum 7\n",
        metropolis::render::scene::CORNELL_BOX_MTL
    );
    let scene = Scene::from_memory(
        &d,
        "specular",
        &[("cornell-box.obj", &obj), ("cornell-box.mtl", &mtl)],
    )
    .unwrap();
    assert!(scene.warnings.is_empty(), "{:?}", scene.warnings);
    scene
}
