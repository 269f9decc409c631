//! Scenes: a camera and triangles with materials, loaded from OBJ + MTL files.
//!
//! A few lines of JSON (`scene.json`: the OBJ, the resolution, the camera) sit next to a
//! Wavefront OBJ file; [`Scene::load`] reads them and says what and where on bad input, never
//! panicking. The Cornell box of chapter 5 is embedded ([`Scene::cornell_box`]); its files are
//! in `scenes/cornell-box/`. Book: chapter 5, *The three scenes*.

use std::cell::{Cell, RefCell};
use std::path::{Path, PathBuf};

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::render::geometry::bvh::{Bvh, Hit};
use crate::render::geometry::camera::Camera;
use crate::render::geometry::ray::{MAX_COORDINATE, Ray};
use crate::render::geometry::triangle::Triangle;
use crate::render::material::{Material, Warning, parse_mtl};

pub use crate::render::error::SceneError;

/// The embedded Cornell box: its description, OBJ and MTL text.
pub const CORNELL_BOX_JSON: &str = include_str!("../../scenes/cornell-box/scene.json");
/// The embedded Cornell box OBJ (the same file as `scenes/cornell-box/cornell-box.obj`).
pub const CORNELL_BOX_OBJ: &str = include_str!("../../scenes/cornell-box/cornell-box.obj");
/// The embedded Cornell box MTL (the same file as `scenes/cornell-box/cornell-box.mtl`).
pub const CORNELL_BOX_MTL: &str = include_str!("../../scenes/cornell-box/cornell-box.mtl");

/// A pinhole camera as written in a scene description.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraDescription {
    /// The pinhole's position.
    pub origin: [f64; 3],
    /// A point it looks at.
    pub look_at: [f64; 3],
    /// The world direction that is up in the image.
    pub up: [f64; 3],
    /// Field of view along the smaller image axis, in degrees.
    pub fov_degrees: f64,
}

fn default_resolution() -> [u32; 2] {
    [128, 128]
}

/// A scene description: the OBJ file, the image size and the camera.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneDescription {
    /// The OBJ file, relative to the description's directory (or absolute).
    pub obj: String,
    /// Image width and height in pixels.
    #[serde(default = "default_resolution")]
    pub resolution: [u32; 2],
    /// The camera.
    pub camera: CameraDescription,
}

impl SceneDescription {
    /// Parses the JSON text of description file `file` (the name is used in errors).
    pub fn parse(text: &str, file: &str) -> Result<SceneDescription, SceneError> {
        serde_json::from_str(text).map_err(|e| {
            // An OBJ or MTL file given where the description belongs: say what is wanted
            let hint = if file.ends_with(".obj") || file.ends_with(".mtl") {
                " (--scene wants the scene.json that names the OBJ file, or its folder)"
            } else {
                ""
            };
            SceneError(format!("{file}: bad scene description: {e}{hint}"))
        })
    }

    /// Reads a description file.
    pub fn from_file(path: &Path) -> Result<SceneDescription, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            SceneError(format!(
                "{}: cannot read scene description: {e}",
                path.display()
            ))
        })?;
        SceneDescription::parse(&text, &path.display().to_string())
    }

    /// The camera this describes.
    pub fn camera(&self) -> Result<Camera, SceneError> {
        let c = &self.camera;
        let [w, h] = self.resolution;
        Camera::look_at(
            c.origin.into(),
            c.look_at.into(),
            c.up.into(),
            c.fov_degrees,
            w,
            h,
        )
    }
}

/// A loaded scene, ready for ray queries.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Where it came from (for messages).
    pub name: String,
    /// The triangles, in a BVH.
    pub bvh: Bvh,
    /// All materials; [`Triangle::material`] indexes this.
    pub materials: Vec<Material>,
    /// The camera.
    pub camera: Camera,
    /// Indices into [`Bvh::triangles`] of the emitting triangles.
    pub emitters: Vec<u32>,
    /// How many degenerate triangles were dropped.
    pub degenerate_dropped: usize,
    /// Problems that did not stop loading (unknown fields and materials, dropped triangles).
    pub warnings: Vec<Warning>,
}

/// Reads files named relative to a scene (OBJ, MTL, textures) from disk or from memory.
struct Source<'a> {
    /// A file's text, or an error naming it.
    read: &'a dyn Fn(&str) -> Result<String, SceneError>,
    /// Whether a file exists.
    exists: &'a dyn Fn(&str) -> bool,
    /// The name used for a file in messages.
    label: &'a dyn Fn(&str) -> String,
}

thread_local! {
    /// Rays traced on this thread through [`Scene::intersect`] and [`Scene::occluded`].
    static RAYS: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
}

/// The rays this thread has traced so far, through any scene (take differences to count a
/// piece of work done on one thread).
pub fn rays_on_this_thread() -> u64 {
    RAYS.with(|c| c.get())
}

/// Runs `f` and returns what it returns with the rays it traced (on this thread): the way
/// to count the rays of work spread over threads, piece by piece.
pub fn counting_rays<T>(f: impl FnOnce() -> T) -> (T, u64) {
    let start = rays_on_this_thread();
    let value = f();
    (value, rays_on_this_thread() - start)
}

impl Scene {
    /// Loads the scene described by the JSON file `path`, or by `path/scene.json` if `path`
    /// is a directory.
    ///
    /// A scene is described by a few lines of JSON next to a Wavefront OBJ file:
    ///
    /// ```json
    /// {
    ///   "obj": "cornell-box.obj",
    ///   "resolution": [128, 128],
    ///   "camera": { "origin": [0, 0, 3.9], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov_degrees": 39.3077 }
    /// }
    /// ```
    ///
    /// `obj` is relative to the description's directory; `fov_degrees` spans the smaller
    /// image axis; `resolution` (width, height) defaults to 128 × 128. The OBJ names its MTL
    /// files with `mtllib` and assigns materials with `usemtl`; the MTL fields read are listed
    /// in [`crate::render::material`]. Polygons are cut into triangles, and degenerate
    /// (zero-area) triangles are dropped with a count among the warnings.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let file = if path.is_dir() {
            path.join("scene.json")
        } else {
            path.to_path_buf()
        };
        let description = SceneDescription::from_file(&file)?;
        let dir = file.parent().map(Path::to_path_buf).unwrap_or_default();
        Scene::from_description(&description, &dir, &file.display().to_string())
    }

    /// Loads the OBJ of `description` (relative names are taken from `dir`); `name` is
    /// used in messages. Binaries that take the camera from flags build the description
    /// themselves and call this.
    pub fn from_description(
        description: &SceneDescription,
        dir: &Path,
        name: &str,
    ) -> Result<Scene, SceneError> {
        let path_of = |f: &str| -> PathBuf { dir.join(f) };
        let read = |f: &str| {
            std::fs::read_to_string(path_of(f))
                .map_err(|e| SceneError(format!("{}: cannot read: {e}", path_of(f).display())))
        };
        let exists = |f: &str| path_of(f).is_file();
        let label = |f: &str| path_of(f).display().to_string();
        Scene::build(
            description,
            name,
            &Source {
                read: &read,
                exists: &exists,
                label: &label,
            },
        )
    }

    /// The description of the embedded Cornell box.
    pub fn cornell_box_description() -> SceneDescription {
        SceneDescription::parse(CORNELL_BOX_JSON, "embedded cornell-box/scene.json")
            .expect("the embedded Cornell box description is valid (checked by a test)")
    }

    /// The Cornell box of chapter 5, from the copy embedded in the library, with its camera
    /// at `resolution` (width, height).
    pub fn cornell_box(resolution: [u32; 2]) -> Result<Scene, SceneError> {
        let mut description = Scene::cornell_box_description();
        description.resolution = resolution;
        Scene::from_memory(
            &description,
            "embedded cornell-box",
            &[
                ("cornell-box.obj", CORNELL_BOX_OBJ),
                ("cornell-box.mtl", CORNELL_BOX_MTL),
            ],
        )
    }

    /// A scene from files held in memory as `(name, text)` pairs (tests, embedded scenes).
    pub fn from_memory(
        description: &SceneDescription,
        name: &str,
        files: &[(&str, &str)],
    ) -> Result<Scene, SceneError> {
        let find = |f: &str| files.iter().find(|(n, _)| *n == f).map(|(_, t)| *t);
        let read = |f: &str| {
            find(f)
                .map(str::to_string)
                .ok_or_else(|| SceneError(format!("{name}/{f}: no such file")))
        };
        let exists = |f: &str| find(f).is_some();
        let label = |f: &str| format!("{name}/{f}");
        Scene::build(
            description,
            name,
            &Source {
                read: &read,
                exists: &exists,
                label: &label,
            },
        )
    }

    // ANCHOR: build
    fn build(
        description: &SceneDescription,
        name: &str,
        source: &Source,
    ) -> Result<Scene, SceneError> {
        let camera = description
            .camera()
            .map_err(|e| SceneError(format!("{name}: {e}")))?;
        let obj_label = (source.label)(&description.obj);
        let obj_text = (source.read)(&description.obj)?;
        // 1. tobj reads the OBJ (polygons cut into triangles); its material loader reads
        //    each `mtllib` file with our MTL parser, so its material ids index our list.
        let materials = RefCell::new(Vec::new());
        let warnings = RefCell::new(Vec::new());
        let mtl_error: RefCell<Option<SceneError>> = RefCell::new(None);
        let libraries = Cell::new(0usize);
        let loader = |path: &Path| -> tobj::MTLLoadResult {
            let k = libraries.get();
            libraries.set(k + 1);
            let file = path.to_string_lossy();
            let read = (source.read)(&file).map_err(|e| {
                let line = keyword_line(&obj_text, "mtllib", k).unwrap_or(0);
                SceneError(format!(
                    "{obj_label}:{line}: material library not found: {e}"
                ))
            });
            let mats = read.and_then(|text| {
                parse_mtl(
                    &text,
                    &(source.label)(&file),
                    source.exists,
                    &mut warnings.borrow_mut(),
                )
            });
            let mats = mats.map_err(|e| {
                mtl_error.borrow_mut().get_or_insert(e);
                tobj::LoadError::OpenFileFailed
            })?;
            let map = mats
                .iter()
                .enumerate()
                .map(|(i, m)| (m.name.clone(), i))
                .collect();
            let names = mats
                .iter()
                .map(|m| tobj::Material {
                    name: m.name.clone(),
                    ..Default::default()
                })
                .collect();
            materials.borrow_mut().extend(mats);
            Ok((names, map))
        };
        let options = tobj::LoadOptions {
            triangulate: true,
            ignore_points: true,
            ignore_lines: true,
            ..Default::default()
        };
        let loaded = tobj::load_obj_buf(&mut obj_text.as_bytes(), &options, loader);
        if let Some(e) = mtl_error.into_inner() {
            return Err(e);
        }
        // 2. What tobj refuses or lets through (coordinates that are not finite or beyond
        //    the renderer's range) is explained by the first bad line.
        let explain = |e: &dyn std::fmt::Display| {
            SceneError(
                obj_line_error(&obj_text, &obj_label)
                    .unwrap_or_else(|| format!("{obj_label}: malformed OBJ: {e}")),
            )
        };
        let (models, _) = loaded.map_err(|e| explain(&e))?;
        if let Some(c) = models
            .iter()
            .flat_map(|m| &m.mesh.positions)
            .find(|c| !c.is_finite() || c.abs() > MAX_COORDINATE)
        {
            return Err(explain(&format!("vertex coordinate {c} out of range")));
        }
        let mut warnings = warnings.into_inner();
        let mut materials = materials.into_inner();
        let unknown = models.iter().any(|m| m.mesh.material_id.is_none())
            && warn_unknown_materials(&obj_text, &obj_label, &materials, &mut warnings);
        // 3. Triangles, dropping degenerate ones.
        let mut fallback: Option<u32> = None;
        let mut triangles = Vec::new();
        let mut dropped = 0;
        for model in &models {
            let mesh = &model.mesh;
            let material = match mesh.material_id {
                Some(m) if m < materials.len() => m as u32,
                _ => *fallback.get_or_insert_with(|| {
                    materials.push(Material::fallback());
                    (materials.len() - 1) as u32
                }),
            };
            let p = |i: u32| {
                let i = 3 * i as usize;
                DVec3::new(
                    mesh.positions[i],
                    mesh.positions[i + 1],
                    mesh.positions[i + 2],
                )
            };
            for f in mesh.indices.chunks_exact(3) {
                let t = Triangle::new(p(f[0]), p(f[1]), p(f[2]), material);
                if t.is_degenerate() {
                    dropped += 1;
                } else {
                    triangles.push(t);
                }
            }
        }
        if fallback.is_some() && !unknown {
            warnings.push(Warning {
                file: obj_label.clone(),
                line: None,
                message: "faces without a material; grey Lambertian used".into(),
            });
        }
        if dropped > 0 {
            warnings.push(Warning {
                file: obj_label.clone(),
                line: None,
                message: format!("dropped {dropped} degenerate (zero-area) triangles"),
            });
        }
        if triangles.is_empty() {
            return Err(SceneError(format!(
                "{obj_label}: no (non-degenerate) triangles"
            )));
        }
        // 4. The hierarchy, and the emitters in its order.
        let bvh = Bvh::new(triangles);
        let emitters: Vec<u32> = (0..bvh.triangles().len() as u32)
            .filter(|&i| materials[bvh.triangles()[i as usize].material as usize].is_emitter())
            .collect();
        if emitters.is_empty() {
            return Err(SceneError(format!(
                "{obj_label}: the scene has no emitter (no triangle's material has Ke > 0)"
            )));
        }
        Ok(Scene {
            name: name.into(),
            bvh,
            materials,
            camera,
            emitters,
            degenerate_dropped: dropped,
            warnings,
        })
    }
    // ANCHOR_END: build

    /// The closest hit with `0 < t < t_max`.
    pub fn intersect(&self, ray: &Ray, t_max: f64) -> Option<Hit> {
        RAYS.with(|c| c.set(c.get() + 1));
        self.bvh.intersect(ray, t_max)
    }

    /// True if anything is hit with `0 < t < t_max`.
    pub fn occluded(&self, ray: &Ray, t_max: f64) -> bool {
        RAYS.with(|c| c.set(c.get() + 1));
        self.bvh.occluded(ray, t_max)
    }

    /// The triangle a hit is on.
    pub fn triangle(&self, hit: &Hit) -> &Triangle {
        &self.bvh.triangles()[hit.triangle as usize]
    }

    /// The material of a triangle.
    pub fn material(&self, triangle: &Triangle) -> &Material {
        &self.materials[triangle.material as usize]
    }
}

/// The line number of the `k`-th (from 0) line of `text` that starts with `keyword`.
fn keyword_line(text: &str, keyword: &str, k: usize) -> Option<usize> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| l.split_whitespace().next() == Some(keyword))
        .nth(k)
        .map(|(i, _)| i + 1)
}

/// Warns, with its line, about each `usemtl` name that no loaded MTL defines; returns
/// whether there was one.
fn warn_unknown_materials(
    text: &str,
    label: &str,
    materials: &[Material],
    warnings: &mut Vec<Warning>,
) -> bool {
    let mut any = false;
    for (k, raw) in text.lines().enumerate() {
        if raw.split_whitespace().next() != Some("usemtl") {
            continue;
        }
        let name = raw.trim_start()[6..].trim();
        if !materials.iter().any(|m| m.name == name) {
            any = true;
            warnings.push(Warning {
                file: label.into(),
                line: Some(k + 1),
                message: format!("unknown material '{name}'; grey Lambertian used"),
            });
        }
    }
    any
}

/// The first malformed `v` or `f` line of an OBJ, as a message naming the file and line:
/// a vertex without three finite numbers in the renderer's range, a face of fewer than
/// three vertices or with an index that is not one of the vertices so far.
fn obj_line_error(text: &str, label: &str) -> Option<String> {
    let mut vertices = 0i64;
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        let words: Vec<&str> = raw.split_whitespace().collect();
        let Some((&key, rest)) = words.split_first() else {
            continue;
        };
        match key {
            "v" => {
                let coords: Vec<f64> = rest.iter().take(3).filter_map(|s| s.parse().ok()).collect();
                if coords.len() != 3 {
                    return Some(format!(
                        "{label}:{line}: vertex needs three numbers: '{}'",
                        raw.trim()
                    ));
                }
                if coords.iter().any(|c| !c.is_finite()) {
                    return Some(format!(
                        "{label}:{line}: vertex coordinate is not finite (NaN or infinite): '{}'",
                        raw.trim()
                    ));
                }
                if coords.iter().any(|c| c.abs() > MAX_COORDINATE) {
                    return Some(format!(
                        "{label}:{line}: vertex coordinate beyond ±{MAX_COORDINATE:e}, the range \
                         the renderer computes in: '{}'",
                        raw.trim()
                    ));
                }
                vertices += 1;
            }
            "f" => {
                if rest.len() < 3 {
                    return Some(format!(
                        "{label}:{line}: face needs at least three vertices: '{}'",
                        raw.trim()
                    ));
                }
                for w in rest {
                    let index = w.split('/').next().and_then(|s| s.parse::<i64>().ok());
                    let ok = index
                        .is_some_and(|i| (i > 0 && i <= vertices) || (i < 0 && -i <= vertices));
                    if !ok {
                        return Some(format!(
                            "{label}:{line}: face vertex '{w}' is not one of the {vertices} vertices so far"
                        ));
                    }
                }
            }
            _ => {}
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn description() -> SceneDescription {
        Scene::cornell_box_description()
    }

    const LIGHT_MTL: &str = "newmtl light\nKd 0.5 0.5 0.5\nKe 1 1 1\n";

    fn load(obj: &str, mtl: &str) -> Result<Scene, SceneError> {
        let mut d = description();
        d.obj = "t.obj".into();
        Scene::from_memory(&d, "mem", &[("t.obj", obj), ("t.mtl", mtl)])
    }

    const QUAD: &str =
        "mtllib t.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nusemtl light\nf 1 2 3 4\n";

    #[test]
    fn a_second_library_missing_names_its_line_and_materials_of_both_are_found() {
        let two = QUAD.replace("mtllib t.mtl\n", "mtllib t.mtl\nmtllib u.mtl\n");
        let e = load(&two, LIGHT_MTL).unwrap_err().0;
        assert!(
            e.starts_with("mem/t.obj:2: material library not found") && e.contains("u.mtl"),
            "{e}"
        );
        let mut d = description();
        d.obj = "t.obj".into();
        let obj = two.replace("usemtl light", "usemtl grey\nf 1 2 3\nusemtl light");
        let files = [
            ("t.obj", obj.as_str()),
            ("t.mtl", LIGHT_MTL),
            ("u.mtl", "newmtl grey\nKd 0.5 0.5 0.5\n"),
        ];
        let s = Scene::from_memory(&d, "mem", &files).unwrap();
        assert!(s.warnings.is_empty(), "{:?}", s.warnings);
        let used: Vec<&str> = s
            .bvh
            .triangles()
            .iter()
            .map(|t| s.material(t).name.as_str())
            .collect();
        assert!(
            used.contains(&"grey") && used.contains(&"light"),
            "{used:?}"
        );
    }

    #[test]
    fn a_quad_becomes_two_triangles_of_an_emitter() {
        let s = load(QUAD, LIGHT_MTL).unwrap();
        assert_eq!(s.bvh.triangles().len(), 2);
        assert_eq!(s.emitters.len(), 2);
        assert!(s.warnings.is_empty(), "{:?}", s.warnings);
        for t in s.bvh.triangles() {
            assert_eq!(t.normal(), DVec3::Z);
        }
    }

    #[test]
    fn nan_and_malformed_obj_are_errors_naming_the_file_and_line() {
        let nan = QUAD.replace("v 1 1 0", "v 1 NaN 0");
        let e = load(&nan, LIGHT_MTL).unwrap_err().0;
        assert!(
            e.starts_with("mem/t.obj:4:") && e.contains("not finite"),
            "{e}"
        );
        let inf = QUAD.replace("v 1 1 0", "v 1 inf 0");
        assert!(
            load(&inf, LIGHT_MTL)
                .unwrap_err()
                .0
                .starts_with("mem/t.obj:4:")
        );
        let short = QUAD.replace("v 1 1 0", "v 1 1");
        assert!(
            load(&short, LIGHT_MTL)
                .unwrap_err()
                .0
                .starts_with("mem/t.obj:4:")
        );
        let bad_face = QUAD.replace("f 1 2 3 4", "f 1 2 9");
        assert!(
            load(&bad_face, LIGHT_MTL)
                .unwrap_err()
                .0
                .starts_with("mem/t.obj:7:")
        );
        let word_face = QUAD.replace("f 1 2 3 4", "f 1 two 3");
        assert!(
            load(&word_face, LIGHT_MTL)
                .unwrap_err()
                .0
                .starts_with("mem/t.obj:7:")
        );
        let bad_scale = QUAD.replace("v 1 1 0", "v 1 1 0 0");
        let e = load(&bad_scale, LIGHT_MTL).unwrap_err().0;
        assert!(e.starts_with("mem/t.obj: malformed OBJ"), "{e}");
    }

    #[test]
    fn missing_mtl_is_an_error_and_unknown_material_a_warning() {
        let mut d = description();
        d.obj = "t.obj".into();
        let e = Scene::from_memory(&d, "mem", &[("t.obj", QUAD)])
            .unwrap_err()
            .0;
        assert!(
            e.starts_with("mem/t.obj:1: material library not found") && e.contains("t.mtl"),
            "{e}"
        );
        let two = format!("{QUAD}usemtl nosuch\nf 1 3 4\n");
        let s = load(&two, LIGHT_MTL).unwrap();
        assert_eq!(s.warnings.len(), 1, "{:?}", s.warnings);
        assert_eq!(
            (s.warnings[0].file.as_str(), s.warnings[0].line),
            ("mem/t.obj", Some(8))
        );
        assert_eq!(s.bvh.triangles().len(), 3);
        assert_eq!(s.materials.last().unwrap(), &Material::fallback());
    }

    #[test]
    fn no_emitter_and_no_triangles_are_errors() {
        let dark = "newmtl light\nKd 0.5 0.5 0.5\n";
        let e = load(QUAD, dark).unwrap_err().0;
        assert!(
            e.contains("no emitter") && e.starts_with("mem/t.obj"),
            "{e}"
        );
        let e = load("mtllib t.mtl\nv 0 0 0\n", LIGHT_MTL).unwrap_err().0;
        assert!(e.contains("no (non-degenerate) triangles"), "{e}");
    }

    #[test]
    fn degenerate_triangles_are_dropped_and_counted() {
        let obj = format!("{QUAD}v 0 0 1\nv 1e-9 0 1\nv 0.5 1 1\nf 5 6 7\nf 5 5 7\n");
        let s = load(&obj, LIGHT_MTL).unwrap();
        assert_eq!(s.degenerate_dropped, 2);
        assert_eq!(s.bvh.triangles().len(), 2);
        assert!(
            s.warnings
                .iter()
                .any(|w| w.message.contains("dropped 2 degenerate")),
            "{:?}",
            s.warnings
        );
    }

    #[test]
    fn bad_descriptions_are_errors() {
        let e = SceneDescription::parse("{\"obj\": \"a.obj\"}", "x.json")
            .unwrap_err()
            .0;
        assert!(e.starts_with("x.json: bad scene description"), "{e}");
        let e = SceneDescription::parse("v 0 0 0\n", "box.obj")
            .unwrap_err()
            .0;
        assert!(e.contains("wants the scene.json"), "{e}");
        let e = SceneDescription::parse(&CORNELL_BOX_JSON.replace("\"obj\"", "\"objx\""), "x.json");
        assert!(e.is_err());
        let mut d = description();
        d.camera.fov_degrees = 0.0;
        let e = Scene::from_memory(&d, "mem", &[]).unwrap_err().0;
        assert!(e.starts_with("mem: camera"), "{e}");
    }
}
