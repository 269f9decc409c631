//! The scenes of chapter 5: their files are reproduced by the generator below (run with
//! `REGENERATE_SCENES=1` to rewrite them), they load from disk and from the embedded copy
//! alike, and ray queries on them are exact and robust.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use glam::DVec3;
use metropolis::render::geometry::bvh::brute_force_intersect;
use metropolis::render::geometry::camera::Camera;
use metropolis::render::geometry::ray::{Ray, offset_origin};
use metropolis::render::material::Surface;
use metropolis::render::scene::{Scene, SceneDescription};
use metropolis::rng::{self, RngExt, uniform};

// ---------------------------------------------------------------------------------------
// The generator
// ---------------------------------------------------------------------------------------

/// A row-major 3 × 4 affine map (rotation/scale | translation).
type Affine = [[f64; 4]; 3];

fn apply(m: &Affine, p: [f64; 3]) -> DVec3 {
    let r = |k: usize| m[k][0] * p[0] + m[k][1] * p[1] + m[k][2] * p[2] + m[k][3];
    DVec3::new(r(0), r(1), r(2))
}

/// A number printed with at most 9 decimals and no trailing zeros.
fn num(x: f64) -> String {
    let s = format!("{x:.9}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

/// An OBJ file being written: vertices are numbered from 1 across the file.
struct Obj {
    text: String,
    vertices: usize,
}

impl Obj {
    fn new(header: &str, mtl: &str) -> Obj {
        Obj {
            text: format!("{header}mtllib {mtl}\n"),
            vertices: 0,
        }
    }

    fn object(&mut self, name: &str, material: &str) {
        writeln!(self.text, "o {name}\nusemtl {material}").unwrap();
    }

    fn vertex(&mut self, p: DVec3) -> usize {
        writeln!(self.text, "v {} {} {}", num(p.x), num(p.y), num(p.z)).unwrap();
        self.vertices += 1;
        self.vertices
    }

    fn face(&mut self, a: usize, b: usize, c: usize) {
        writeln!(self.text, "f {a} {b} {c}").unwrap();
    }

    /// The square [-1, 1]^2 of the local xy plane (front +z) mapped by `m`: two triangles.
    fn rectangle(&mut self, name: &str, material: &str, m: &Affine) {
        self.object(name, material);
        let v: Vec<usize> = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]
            .iter()
            .map(|c| self.vertex(apply(m, [c[0], c[1], 0.0])))
            .collect();
        self.face(v[0], v[1], v[2]);
        self.face(v[0], v[2], v[3]);
    }

    /// The cube [-1, 1]^3 mapped by `m`: 12 triangles wound outwards.
    fn cube(&mut self, name: &str, material: &str, m: &Affine) {
        self.object(name, material);
        let first = self.vertices + 1;
        for k in 0..8 {
            let c = [k & 1, (k >> 1) & 1, (k >> 2) & 1].map(|b| if b == 1 { 1.0 } else { -1.0 });
            self.vertex(apply(m, c));
        }
        let index = |c: [i32; 3]| {
            first + ((c[0] > 0) as usize) + 2 * ((c[1] > 0) as usize) + 4 * ((c[2] > 0) as usize)
        };
        for axis in 0..3 {
            for s in [-1, 1] {
                // Corners of the face, counter-clockwise seen from outside.
                let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                let square = [[-1, -1], [1, -1], [1, 1], [-1, 1]];
                let mut q: Vec<usize> = square
                    .iter()
                    .map(|uv| {
                        let mut c = [0; 3];
                        c[axis] = s;
                        c[u] = uv[0];
                        c[v] = uv[1];
                        index(c)
                    })
                    .collect();
                if s < 0 {
                    q.reverse();
                }
                self.face(q[0], q[1], q[2]);
                self.face(q[0], q[2], q[3]);
            }
        }
    }

    /// A sphere: an icosahedron subdivided `levels` times, pushed onto the sphere.
    fn icosphere(&mut self, name: &str, material: &str, centre: DVec3, radius: f64, levels: usize) {
        self.object(name, material);
        let g = (1.0 + 5f64.sqrt()) / 2.0;
        let mut points: Vec<DVec3> = [
            [-1.0, g, 0.0],
            [1.0, g, 0.0],
            [-1.0, -g, 0.0],
            [1.0, -g, 0.0],
            [0.0, -1.0, g],
            [0.0, 1.0, g],
            [0.0, -1.0, -g],
            [0.0, 1.0, -g],
            [g, 0.0, -1.0],
            [g, 0.0, 1.0],
            [-g, 0.0, -1.0],
            [-g, 0.0, 1.0],
        ]
        .iter()
        .map(|p| DVec3::from(*p).normalize())
        .collect();
        let mut faces: Vec<[usize; 3]> = vec![
            [0, 11, 5],
            [0, 5, 1],
            [0, 1, 7],
            [0, 7, 10],
            [0, 10, 11],
            [1, 5, 9],
            [5, 11, 4],
            [11, 10, 2],
            [10, 7, 6],
            [7, 1, 8],
            [3, 9, 4],
            [3, 4, 2],
            [3, 2, 6],
            [3, 6, 8],
            [3, 8, 9],
            [4, 9, 5],
            [2, 4, 11],
            [6, 2, 10],
            [8, 6, 7],
            [9, 8, 1],
        ];
        for _ in 0..levels {
            let mut mid: HashMap<(usize, usize), usize> = HashMap::new();
            let mut split = |a: usize, b: usize, points: &mut Vec<DVec3>| {
                *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                    points.push((points[a] + points[b]).normalize());
                    points.len() - 1
                })
            };
            let mut next = Vec::with_capacity(4 * faces.len());
            for [a, b, c] in faces {
                let (ab, bc, ca) = (
                    split(a, b, &mut points),
                    split(b, c, &mut points),
                    split(c, a, &mut points),
                );
                next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
            }
            faces = next;
        }
        let first = self.vertices + 1;
        for p in &points {
            self.vertex(centre + radius * *p);
        }
        for [a, b, c] in faces {
            self.face(first + a, first + b, first + c);
        }
    }
}

const FLOOR: Affine = [
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, -1.0],
    [0.0, -1.0, 0.0, 0.0],
];
const CEILING: Affine = [
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, -1.0, 1.0],
    [0.0, 1.0, 0.0, 0.0],
];
const BACK: Affine = [
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, -1.0],
];
const GREEN_WALL: Affine = [
    [0.0, 0.0, -1.0, 1.0],
    [0.0, 1.0, 0.0, 0.0],
    [1.0, 0.0, 0.0, 0.0],
];
const RED_WALL: Affine = [
    [0.0, 0.0, 1.0, -1.0],
    [0.0, 1.0, 0.0, 0.0],
    [-1.0, 0.0, 0.0, 0.0],
];
const SMALL_BOX: Affine = [
    [0.286891, 0.0, -0.0877115, 0.335],
    [0.0, 0.3, 0.0, -0.7],
    [0.0877115, 0.0, 0.286891, 0.38],
];
const LARGE_BOX: Affine = [
    [0.28491, 0.0, 0.0939491, -0.33],
    [0.0, 0.61, 0.0, -0.4],
    [-0.0939491, 0.0, 0.28491, -0.28],
];
const LIGHT: Affine = [
    [0.23, 0.0, 0.0, 0.0],
    [0.0, 0.0, -0.19, 0.99],
    [0.0, 0.19, 0.0, 0.01],
];

const CORNELL_MTL: &str =
    "# The Cornell box materials of ../../../shared/scenes/cornell-box.md (linear RGB).
newmtl white
Kd 0.885809 0.698859 0.666422
illum 1
newmtl red
Kd 0.570068 0.0430135 0.0443706
illum 1
newmtl green
Kd 0.105421 0.37798 0.076425
illum 1
newmtl light
Kd 0.885809 0.698859 0.666422
Ke 18.387 13.9873 6.75357
illum 1
";

const GENERATED: &str =
    "# Generated by tests/suite/scene.rs (REGENERATE_SCENES=1 cargo test --test suite scene::).\n";

/// The box's walls and light, shared by the Cornell box and the glass scene.
fn cornell_walls(obj: &mut Obj) {
    obj.rectangle("floor", "white", &FLOOR);
    obj.rectangle("ceiling", "white", &CEILING);
    obj.rectangle("back", "white", &BACK);
    obj.rectangle("green-wall", "green", &GREEN_WALL);
    obj.rectangle("red-wall", "red", &RED_WALL);
}

/// Where the glass sphere floats: its caustic from the ceiling light lands on the floor.
const SPHERE_CENTRE: [f64; 3] = [0.3, -0.55, 0.3];
const SPHERE_RADIUS: f64 = 0.25;

/// The door-ajar scene's gap: the partition wall x in [WALL.0, WALL.1] is open for
/// z in [GAP.0, GAP.1] below y = GAP_TOP.
const WALL: (f64, f64) = (0.95, 1.05);
const GAP: (f64, f64) = (0.2, 0.24);
const GAP_TOP: f64 = 0.5;

/// An axis-aligned box from `lo` to `hi` as an affine map of [-1, 1]^3.
fn aligned(lo: [f64; 3], hi: [f64; 3]) -> Affine {
    let c = |k: usize| 0.5 * (lo[k] + hi[k]);
    let h = |k: usize| 0.5 * (hi[k] - lo[k]);
    [
        [h(0), 0.0, 0.0, c(0)],
        [0.0, h(1), 0.0, c(1)],
        [0.0, 0.0, h(2), c(2)],
    ]
}

/// Every generated file: (path under `scenes/`, text).
fn generated_files() -> Vec<(&'static str, String)> {
    let cornell_json = r#"{
  "obj": "cornell-box.obj",
  "resolution": [128, 128],
  "camera": { "origin": [0, 0, 3.9], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov_degrees": 39.3077 }
}
"#;
    let mut cornell = Obj::new(GENERATED, "cornell-box.mtl");
    cornell_walls(&mut cornell);
    cornell.cube("small-box", "white", &SMALL_BOX);
    cornell.cube("large-box", "white", &LARGE_BOX);
    cornell.rectangle("light", "light", &LIGHT);

    // The glass scene: the small box gives way to a glass sphere.
    let glass_mtl = format!("{CORNELL_MTL}newmtl glass\nNi 1.5\nillum 7\n");
    let mut glass = Obj::new(GENERATED, "cornell-glass.mtl");
    cornell_walls(&mut glass);
    glass.cube("large-box", "white", &LARGE_BOX);
    glass.rectangle("light", "light", &LIGHT);
    glass.icosphere(
        "glass-sphere",
        "glass",
        SPHERE_CENTRE.into(),
        SPHERE_RADIUS,
        3,
    );
    let glass_json = cornell_json.replace("cornell-box.obj", "cornell-glass.obj");

    // Door ajar: one long box cut by a partition wall at x = 1 with a narrow gap; the
    // light on the far room's ceiling, the camera in the near room.
    let door_mtl = "newmtl white\nKd 0.7 0.7 0.7\nillum 1\nnewmtl floor\nKd 0.6 0.5 0.4\nillum 1\n\
                    newmtl light\nKd 0.7 0.7 0.7\nKe 40 34 26\nillum 1\n";
    let mut door = Obj::new(GENERATED, "door-ajar.mtl");
    let room = ([-1.0, -1.0, -1.0], [3.0, 1.0, 1.0]);
    let (lo, hi) = room;
    // The room's six faces, seen from inside.
    let inward = |axis: usize, at_max: bool| -> Affine {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        let mut m = [[0.0; 4]; 3];
        let s = if at_max { -1.0 } else { 1.0 };
        m[axis][2] = s;
        m[axis][3] = if at_max { hi[axis] } else { lo[axis] };
        m[u][0] = 0.5 * (hi[u] - lo[u]);
        m[u][3] = 0.5 * (hi[u] + lo[u]);
        m[v][1] = s * 0.5 * (hi[v] - lo[v]);
        m[v][3] = 0.5 * (hi[v] + lo[v]);
        m
    };
    for (name, axis, at_max, material) in [
        ("near-end", 0, false, "white"),
        ("far-end", 0, true, "white"),
        ("floor", 1, false, "floor"),
        ("ceiling", 1, true, "white"),
        ("side-back", 2, false, "white"),
        ("side-front", 2, true, "white"),
    ] {
        door.rectangle(name, material, &inward(axis, at_max));
    }
    // The partition: three blocks around the gap, reaching a little into the outer walls
    // so that no face lies on a wall.
    let e = 0.01;
    door.cube(
        "wall-left",
        "white",
        &aligned([WALL.0, -1.0 - e, -1.0 - e], [WALL.1, 1.0 + e, GAP.0]),
    );
    door.cube(
        "wall-right",
        "white",
        &aligned([WALL.0, -1.0 - e, GAP.1], [WALL.1, 1.0 + e, 1.0 + e]),
    );
    door.cube(
        "lintel",
        "white",
        &aligned([WALL.0, GAP_TOP, GAP.0], [WALL.1, 1.0 + e, GAP.1]),
    );
    door.rectangle(
        "light",
        "light",
        &[
            [0.3, 0.0, 0.0, 2.1],
            [0.0, 0.0, -0.3, 0.99],
            [0.0, 0.3, 0.0, 0.0],
        ],
    );
    let door_json = r#"{
  "obj": "door-ajar.obj",
  "resolution": [128, 128],
  "camera": { "origin": [-0.9, 0.4, -0.7], "look_at": [0.6, -0.7, 0.3], "up": [0, 1, 0], "fov_degrees": 60 }
}
"#;
    vec![
        ("cornell-box/cornell-box.obj", cornell.text),
        ("cornell-box/cornell-box.mtl", CORNELL_MTL.to_string()),
        ("cornell-box/scene.json", cornell_json.to_string()),
        ("cornell-glass/cornell-glass.obj", glass.text),
        ("cornell-glass/cornell-glass.mtl", glass_mtl),
        ("cornell-glass/scene.json", glass_json),
        ("door-ajar/door-ajar.obj", door.text),
        ("door-ajar/door-ajar.mtl", door_mtl.to_string()),
        ("door-ajar/scene.json", door_json.to_string()),
    ]
}

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes")
}

#[test]
fn scene_files_match_their_generator() {
    let regenerate = std::env::var_os("REGENERATE_SCENES").is_some();
    for (path, text) in generated_files() {
        let file = scenes_dir().join(path);
        if regenerate {
            std::fs::create_dir_all(file.parent().unwrap()).unwrap();
            std::fs::write(&file, &text).unwrap();
        }
        let on_disk = std::fs::read_to_string(&file).unwrap_or_default();
        assert!(
            on_disk == text,
            "{} differs from its generator; rerun with REGENERATE_SCENES=1",
            file.display()
        );
    }
}

// ---------------------------------------------------------------------------------------
// Loading
// ---------------------------------------------------------------------------------------

fn load(name: &str) -> Scene {
    let s = Scene::load(&scenes_dir().join(name)).unwrap_or_else(|e| panic!("{e}"));
    assert!(s.warnings.is_empty(), "{name}: {:?}", s.warnings);
    s
}

#[test]
fn cornell_box_from_files_equals_the_embedded_copy() {
    let disk = load("cornell-box");
    let embedded = Scene::cornell_box([128, 128]).unwrap();
    // 5 walls and the light (2 triangles each) and two cubes (12 each).
    assert_eq!(disk.bvh.triangles().len(), 36);
    assert_eq!(embedded.bvh.triangles(), disk.bvh.triangles());
    assert_eq!(embedded.materials, disk.materials);
    assert_eq!(embedded.camera, disk.camera);
    let b = disk.bvh.bounds();
    // The walls span [-1, 1]^3; the large box (y = -0.4 ± 0.61) reaches 0.01 into the floor.
    assert_eq!(
        (b.min, b.max),
        (DVec3::new(-1.0, -1.01, -1.0), DVec3::splat(1.0))
    );
    assert_eq!(embedded.bvh.bounds(), b);
    // The light: two triangles facing down at y = 0.99 with the given radiance.
    assert_eq!(disk.emitters.len(), 2);
    for &i in &disk.emitters {
        let t = &disk.bvh.triangles()[i as usize];
        assert_eq!(t.normal(), DVec3::NEG_Y);
        assert!(t.p.iter().all(|p| (p.y - 0.99).abs() < 1e-12));
        assert_eq!(disk.material(t).emission, [18.387, 13.9873, 6.75357]);
    }
    let area: f64 = disk
        .emitters
        .iter()
        .map(|&i| disk.bvh.triangles()[i as usize].area())
        .sum();
    assert!((area - 0.46 * 0.38).abs() < 1e-12, "{area}");
}

#[test]
fn cornell_walls_face_inwards_and_boxes_outwards() {
    let s = load("cornell-box");
    for t in s.bvh.triangles() {
        let c = t.centroid();
        let n = t.normal();
        if s.material(t).is_emitter() {
            continue; // the light, checked above
        }
        let on_wall = t.area() > 1.0;
        if on_wall {
            assert!(n.dot(c) < 0.0, "wall triangle at {c} faces out");
        } else {
            // Box faces: the normal points away from the box's centre.
            let centre = if c.x > 0.0 {
                DVec3::new(0.335, -0.7, 0.38)
            } else {
                DVec3::new(-0.33, -0.4, -0.28)
            };
            assert!(n.dot(c - centre) > 0.0, "box triangle at {c} faces in");
        }
    }
}

#[test]
fn camera_rays_near_the_image_centre_hit_the_back_wall() {
    let s = load("cornell-box");
    // Above the large box, around the centre column.
    let mut count = 0;
    for v in 30..48 {
        for u in 54..74 {
            let ray = s.camera.generate_ray(u as f64 + 0.5, v as f64 + 0.5);
            let h = s.intersect(&ray, f64::INFINITY).expect("a hit");
            let p = ray.at(h.t);
            assert!((p.z + 1.0).abs() < 1e-12, "pixel ({u}, {v}) hit {p}");
            assert_eq!(s.triangle(&h).normal(), DVec3::Z);
            count += 1;
        }
    }
    assert_eq!(count, 360);
    // The exact centre clips the top corner of the large box (y = 0 < 0.21, the box's top).
    let ray = s.camera.generate_ray(64.0, 64.0);
    let p = ray.at(s.intersect(&ray, f64::INFINITY).unwrap().t);
    assert!(p.z > -0.28 && p.z < 0.0 && p.y.abs() < 1e-12, "{p}");
}

#[test]
fn bvh_closest_hit_equals_brute_force_on_all_three_scenes() {
    for (k, name) in ["cornell-box", "cornell-glass", "door-ajar"]
        .into_iter()
        .enumerate()
    {
        let s = load(name);
        let mut r = rng::stream(11, k as u64);
        let b = s.bvh.bounds();
        let (mut hits, mut ties) = (0, 0);
        let n = 4000;
        for i in 0..n {
            let ray = if i % 2 == 0 {
                let (w, h) = (s.camera.width() as f64, s.camera.height() as f64);
                s.camera
                    .generate_ray(uniform(&mut r) * w, uniform(&mut r) * h)
            } else {
                let o = b.min
                    + (b.max - b.min)
                        * DVec3::new(uniform(&mut r), uniform(&mut r), uniform(&mut r));
                let d = DVec3::new(
                    uniform(&mut r) - 0.5,
                    uniform(&mut r) - 0.5,
                    uniform(&mut r) - 0.5,
                );
                Ray::new(o, d.normalize())
            };
            let t_max = if i % 7 == 0 { 0.5 } else { f64::INFINITY };
            let a = s.intersect(&ray, t_max);
            let brute = brute_force_intersect(s.bvh.triangles(), &ray, t_max);
            // Equal distances; the triangle may differ only where two coplanar faces meet
            // (the boxes stand on the floor), and then both are hit at that distance.
            assert_eq!(a.map(|h| h.t), brute.map(|h| h.t), "{name}: ray {i}");
            if let (Some(a), Some(b)) = (a, brute)
                && a.triangle != b.triangle
            {
                let ta = s.bvh.triangles()[a.triangle as usize];
                let tb = s.bvh.triangles()[b.triangle as usize];
                assert_eq!(
                    ta.normal().cross(tb.normal()).length(),
                    0.0,
                    "{name}: ray {i}: {ta:?} {tb:?}"
                );
                ties += 1;
            }
            assert_eq!(s.occluded(&ray, t_max), brute.is_some());
            hits += a.is_some() as usize;
        }
        // Closed rooms: every unlimited ray hits something.
        // The Cornell box is open towards the camera; the door scene is closed.
        let least = if name == "door-ajar" {
            n * 6 / 7 - 10
        } else {
            n / 2
        };
        assert!(hits >= least, "{name}: {hits}");
        assert!(ties < 10, "{name}: {ties} ties");
    }
}

#[test]
fn rays_exactly_through_the_floor_diagonal_hit_the_floor() {
    let s = load("cornell-box");
    // The floor's two triangles share the diagonal from (-1, -1, 1) to (1, -1, -1).
    let (a, b) = (DVec3::new(-1.0, -1.0, 1.0), DVec3::new(1.0, -1.0, -1.0));
    let mut r = rng::stream(12, 0);
    for _ in 0..20_000 {
        let target = a + uniform(&mut r) * (b - a);
        let o = DVec3::new(
            1.8 * uniform(&mut r) - 0.9,
            1.8 * uniform(&mut r) - 0.9,
            1.8 * uniform(&mut r) - 0.9,
        );
        let ray = Ray::new(o, (target - o).normalize());
        let h = s.intersect(&ray, f64::INFINITY);
        let h = h.unwrap_or_else(|| panic!("ray from {o} to {target} slipped through"));
        let p = ray.at(h.t);
        // Either the floor, or a box standing in the way.
        let tri = s.triangle(&h);
        assert!(tri.normal() == DVec3::Y || p.y > -1.0 + 1e-9, "{p}");
    }
}

#[test]
fn a_camera_inside_a_box_still_gets_finite_hits() {
    let mut d = Scene::cornell_box_description();
    d.camera.origin = [-0.33, -0.4, -0.28]; // the centre of the large box
    let s = Scene::from_description(&d, &scenes_dir().join("cornell-box"), "inside").unwrap();
    for v in 0..32 {
        for u in 0..32 {
            let ray = s
                .camera
                .generate_ray(4.0 * u as f64 + 0.5, 4.0 * v as f64 + 0.5);
            let h = s
                .intersect(&ray, f64::INFINITY)
                .expect("inside a closed box every ray hits");
            assert!(h.t.is_finite() && h.t > 0.0 && h.t < 0.75, "{}", h.t);
            assert!(s.camera.image_point(ray.direction).is_some());
        }
    }
}

// ---------------------------------------------------------------------------------------
// The two MLT scenes do what they are for
// ---------------------------------------------------------------------------------------

fn refract(d: DVec3, n: DVec3, eta: f64) -> Option<DVec3> {
    // d unit, n unit facing against d; eta = n_from / n_to.
    let cos_i = -d.dot(n);
    let k = 1.0 - eta * eta * (1.0 - cos_i * cos_i);
    (k >= 0.0).then(|| eta * d + (eta * cos_i - k.sqrt()) * n)
}

#[test]
fn the_glass_sphere_focuses_the_light_onto_the_floor() {
    let s = load("cornell-glass");
    let glass = s
        .materials
        .iter()
        .position(|m| m.surface == Surface::Dielectric { eta: 1.5 })
        .unwrap();
    let centre = DVec3::from(SPHERE_CENTRE);
    let mut r = rng::stream(13, 0);
    let (mut landed, mut through) = (Vec::new(), 0);
    for _ in 0..4000 {
        // A light point, towards a random point of the sphere's disc seen from it.
        let light = &s.bvh.triangles()[s.emitters[r.random_range(0..s.emitters.len())] as usize];
        let (mut a, mut b) = (uniform(&mut r), uniform(&mut r));
        if a + b > 1.0 {
            (a, b) = (1.0 - a, 1.0 - b);
        }
        let o = light.point([1.0 - a - b, a, b]);
        let axis = (centre - o).normalize();
        let side = axis.cross(DVec3::X).normalize();
        let up = axis.cross(side);
        let (rr, phi) = (
            SPHERE_RADIUS * 0.7 * uniform(&mut r).sqrt(),
            std::f64::consts::TAU * uniform(&mut r),
        );
        let target = centre + rr * (phi.cos() * side + phi.sin() * up);
        let mut ray = Ray::new(o, (target - o).normalize());
        // Follow refractions through the glass (paraxial rays: no total internal reflection).
        let mut inside = false;
        let mut end = None;
        for _ in 0..6 {
            let Some(h) = s.intersect(&ray, f64::INFINITY) else {
                break;
            };
            let tri = s.triangle(&h);
            let p = ray.at(h.t);
            if tri.material as usize != glass {
                end = Some((p, tri.normal()));
                break;
            }
            let n = tri.normal();
            let (n_facing, eta) = if inside { (-n, 1.5) } else { (n, 1.0 / 1.5) };
            let Some(d) = refract(ray.direction, n_facing, eta) else {
                break;
            };
            inside = !inside;
            ray = Ray::new(offset_origin(p, n, d), d.normalize());
        }
        if let Some((p, n)) = end
            && !inside
        {
            through += 1;
            if n == DVec3::Y && (p.y + 1.0).abs() < 1e-12 {
                landed.push(p);
            }
        }
    }
    // Nearly all light through the sphere reaches the floor, in a small spot.
    assert!(
        through > 3800 && landed.len() > through * 95 / 100,
        "{through} {}",
        landed.len()
    );
    let mean = landed.iter().copied().sum::<DVec3>() / landed.len() as f64;
    let spread = (landed
        .iter()
        .map(|p| (*p - mean).length_squared())
        .sum::<f64>()
        / landed.len() as f64)
        .sqrt();
    assert!(
        spread < 0.3 * SPHERE_RADIUS,
        "caustic spread {spread} at {mean}"
    );
    // And the camera sees the spot.
    let (u, v) = s
        .camera
        .image_point(mean - s.camera.origin())
        .expect("caustic in view");
    let ray = s.camera.generate_ray(u, v);
    let p = ray.at(s.intersect(&ray, f64::INFINITY).unwrap().t);
    assert!(
        (p - mean).length() < 1e-9,
        "the caustic at {mean} is hidden behind {p}"
    );
}

#[test]
fn in_the_door_scene_light_reaches_the_near_room_only_through_the_gap() {
    let s = load("door-ajar");
    let mut r = rng::stream(14, 0);
    let (mut seen, mut lit) = (0, 0);
    for v in 0..64 {
        for u in 0..64 {
            let ray = s
                .camera
                .generate_ray(2.0 * u as f64 + 1.0, 2.0 * v as f64 + 1.0);
            let h = s.intersect(&ray, f64::INFINITY).unwrap();
            let p = ray.at(h.t);
            let n = s.triangle(&h).normal();
            if p.x > WALL.0 + 1e-9 {
                continue; // seen through the gap
            }
            seen += 1;
            // A shadow ray to a random point of the light.
            let light =
                &s.bvh.triangles()[s.emitters[r.random_range(0..s.emitters.len())] as usize];
            let (mut a, mut b) = (uniform(&mut r), uniform(&mut r));
            if a + b > 1.0 {
                (a, b) = (1.0 - a, 1.0 - b);
            }
            let q = light.point([1.0 - a - b, a, b]);
            let d = q - p;
            let o = offset_origin(p, n, d);
            if !s.occluded(&Ray::new(o, d), 1.0 - 1e-6) {
                lit += 1;
                // It passed the partition inside the gap.
                let t = (0.5 * (WALL.0 + WALL.1) - o.x) / d.x;
                let c = o + t * d;
                assert!(
                    c.z > GAP.0 && c.z < GAP.1 && c.y < GAP_TOP,
                    "light passed at {c}"
                );
            }
        }
    }
    // The near room fills the view, and only a small part of what is seen is lit directly.
    assert!(seen > 64 * 64 * 9 / 10, "{seen}");
    assert!(lit >= 10 && lit < seen / 20, "{lit} of {seen} directly lit");
}

// ---------------------------------------------------------------------------------------
// Bad files on disk
// ---------------------------------------------------------------------------------------

/// A fresh folder holding `files` (name, text), removed when the test ends.
fn temp_scene(tag: &str, files: &[(&str, &str)]) -> tempfile::TempDir {
    let dir = tempfile::Builder::new()
        .prefix(&format!("metropolis-scene-test-{tag}-"))
        .tempdir()
        .unwrap();
    for (name, text) in files {
        std::fs::write(dir.path().join(name), text).unwrap();
    }
    dir
}

const JSON: &str = r#"{"obj": "t.obj", "camera": {"origin": [0, 0, 3], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov_degrees": 40}}"#;
const OBJ: &str = "mtllib t.mtl\nusemtl light\nv -1 -1 0\nv 1 -1 0\nv 0 1 0\nf 1 2 3\n";

#[test]
fn unknown_mtl_field_is_a_warning_with_file_and_line() {
    let tmp = temp_scene(
        "warn",
        &[
            ("scene.json", JSON),
            ("t.obj", OBJ),
            ("t.mtl", "newmtl light\nKe 1 1 1\nglow 3\n"),
        ],
    );
    let dir = tmp.path();
    let s = Scene::load(dir).unwrap();
    assert_eq!(s.warnings.len(), 1);
    let w = &s.warnings[0];
    assert_eq!(
        (Path::new(&w.file), w.line),
        (dir.join("t.mtl").as_path(), Some(3))
    );
    assert!(w.message.contains("glow"));
}

#[test]
fn missing_files_and_nan_are_errors_naming_the_file() {
    let tmp = temp_scene("missing", &[("scene.json", JSON), ("t.obj", OBJ)]);
    let dir = tmp.path();
    let e = Scene::load(dir).unwrap_err().0;
    assert!(
        e.contains("t.obj:1: material library not found") && e.contains("t.mtl"),
        "{e}"
    );
    std::fs::write(
        dir.join("t.mtl"),
        "newmtl light\nKe 1 1 1\nmap_Kd wood.png\n",
    )
    .unwrap();
    let e = Scene::load(dir).unwrap_err().0;
    assert!(e.contains("t.mtl:3: texture 'wood.png' not found"), "{e}");
    std::fs::write(dir.join("t.mtl"), "newmtl light\nKe 1 1 1\n").unwrap();
    assert!(Scene::load(dir).is_ok());
    std::fs::write(dir.join("t.obj"), OBJ.replace("v 0 1 0", "v 0 nan 0")).unwrap();
    let e = Scene::load(dir).unwrap_err().0;
    assert!(
        e.contains(&format!("{}:5:", dir.join("t.obj").display())) && e.contains("not finite"),
        "{e}"
    );
    std::fs::remove_file(dir.join("t.obj")).unwrap();
    let e = Scene::load(dir).unwrap_err().0;
    assert!(e.contains("t.obj: cannot read"), "{e}");
    let e = Scene::load(&dir.join("nosuch.json")).unwrap_err().0;
    assert!(
        e.contains("nosuch.json: cannot read scene description"),
        "{e}"
    );
}

#[test]
fn embedded_description_parses_and_matches_the_file() {
    let file = SceneDescription::from_file(&scenes_dir().join("cornell-box/scene.json")).unwrap();
    assert_eq!(Scene::cornell_box_description(), file);
    let cam: Camera = file.camera().unwrap();
    assert_eq!((cam.width(), cam.height()), (128, 128));
}
