//! Scenes: a camera and triangles with materials, loaded from OBJ + MTL files.
//!
//! A few lines of JSON (`scene.json`: the OBJ, the resolution, the camera) sit next to a
//! Wavefront OBJ file; [`Scene::load`] reads them and says what and where on bad input, never
//! panicking. The Cornell box of chapter 5 is embedded ([`Scene::cornell_box`]); its files are
//! in `scenes/cornell-box/`. Book: chapter 5, *The three scenes*.

use std::cell::Cell;
use std::path::{Path, PathBuf};

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::render::geometry::bvh::{Bvh, Hit};
use crate::render::geometry::camera::Camera;
use crate::render::geometry::ray::{MAX_COORDINATE, Ray};
use crate::render::geometry::triangle::Triangle;
use crate::render::material::{Material, Warning, parse_mtl};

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

/// Why a scene could not be loaded: a message naming the file (and line, where known).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct SceneError(pub String);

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
    pub fn camera(&self) -> Result<Camera, String> {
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
    /// A file's text, or an error message naming it.
    read: &'a dyn Fn(&str) -> Result<String, String>,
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
                .map_err(|e| format!("{}: cannot read: {e}", path_of(f).display()))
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
                .ok_or_else(|| format!("{name}/{f}: no such file"))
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
        let obj_text = (source.read)(&description.obj).map_err(SceneError)?;
        let mut warnings = Vec::new();
        // 1. Our own pass over the OBJ: check vertices and faces with line numbers, load
        //    the MTL files and note unknown materials.
        let scan = scan_obj(&obj_text, &obj_label, source, &mut warnings).map_err(SceneError)?;
        // 2. tobj for the faces (polygons cut into triangles); its material loader hands
        //    back the names we already read, so its material ids index our list.
        let calls = Cell::new(0usize);
        let loader = |_: &Path| -> tobj::MTLLoadResult {
            let k = calls.get();
            calls.set(k + 1);
            let names = scan.libraries.get(k).cloned().unwrap_or_default();
            let map = names
                .iter()
                .enumerate()
                .map(|(i, n)| (n.clone(), i))
                .collect();
            let mats = names
                .into_iter()
                .map(|name| tobj::Material {
                    name,
                    ..Default::default()
                })
                .collect();
            Ok((mats, map))
        };
        let options = tobj::LoadOptions {
            triangulate: true,
            ignore_points: true,
            ignore_lines: true,
            ..Default::default()
        };
        let (models, _) = tobj::load_obj_buf(&mut obj_text.as_bytes(), &options, loader)
            .map_err(|e| SceneError(format!("{obj_label}: malformed OBJ: {e}")))?;
        // 3. Triangles, dropping degenerate ones.
        let mut materials = scan.materials;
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
        if fallback.is_some() && !scan.warned_unknown {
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

/// What our pass over an OBJ found.
struct ObjScan {
    /// All materials of all `mtllib` files, in order.
    materials: Vec<Material>,
    /// The material names of each `mtllib` line, in order (tobj asks for them in turn).
    libraries: Vec<Vec<String>>,
    /// Whether an unknown `usemtl` was warned about.
    warned_unknown: bool,
}

/// Checks `v` and `f` lines, loads the MTL files named by `mtllib` lines and warns about
/// `usemtl` names no loaded MTL defines.
fn scan_obj(
    text: &str,
    label: &str,
    source: &Source,
    warnings: &mut Vec<Warning>,
) -> Result<ObjScan, String> {
    let mut scan = ObjScan {
        materials: Vec::new(),
        libraries: Vec::new(),
        warned_unknown: false,
    };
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
                    return Err(format!(
                        "{label}:{line}: vertex needs three numbers: '{}'",
                        raw.trim()
                    ));
                }
                if coords.iter().any(|c| !c.is_finite()) {
                    return Err(format!(
                        "{label}:{line}: vertex coordinate is not finite (NaN or infinite): '{}'",
                        raw.trim()
                    ));
                }
                if coords.iter().any(|c| c.abs() > MAX_COORDINATE) {
                    return Err(format!(
                        "{label}:{line}: vertex coordinate beyond ±{MAX_COORDINATE:e}, the range \
                         the renderer computes in: '{}'",
                        raw.trim()
                    ));
                }
                vertices += 1;
            }
            "f" => {
                if rest.len() < 3 {
                    return Err(format!(
                        "{label}:{line}: face needs at least three vertices: '{}'",
                        raw.trim()
                    ));
                }
                for w in rest {
                    let index = w.split('/').next().and_then(|s| s.parse::<i64>().ok());
                    let ok = index
                        .is_some_and(|i| (i > 0 && i <= vertices) || (i < 0 && -i <= vertices));
                    if !ok {
                        return Err(format!(
                            "{label}:{line}: face vertex '{w}' is not one of the {vertices} vertices so far"
                        ));
                    }
                }
            }
            "mtllib" => {
                let file = raw.trim_start()[6..].trim();
                let mtl_text = (source.read)(file)
                    .map_err(|e| format!("{label}:{line}: material library not found: {e}"))?;
                let mtl_label = (source.label)(file);
                let mats = parse_mtl(&mtl_text, &mtl_label, source.exists, warnings)?;
                scan.libraries
                    .push(mats.iter().map(|m| m.name.clone()).collect());
                scan.materials.extend(mats);
            }
            "usemtl" => {
                let name = raw.trim_start()[6..].trim();
                if !scan.materials.iter().any(|m| m.name == name) {
                    scan.warned_unknown = true;
                    warnings.push(Warning {
                        file: label.into(),
                        line: Some(line),
                        message: format!("unknown material '{name}'; grey Lambertian used"),
                    });
                }
            }
            _ => {}
        }
    }
    Ok(scan)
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
