//! Materials, and how they are read from Wavefront MTL files ([`parse_mtl`]). Chapter 5's
//! renderer knows the fewest kinds of surface that show where Metropolis light transport
//! wins: a Lambertian reflector, a perfect mirror, a smooth dielectric (glass), and emission
//! on top of a surface kind, to the triangle's front side only. Book: chapter 5, *The three
//! factors of our scenes* and *The three scenes*.

use std::fmt;

use crate::film::Rgb;
use crate::render::error::SceneError;

/// The largest emitted radiance a material may have: far below the largest 32-bit float
/// (3.4e38), which an EXR pixel holds, so that a pixel lit by many bounces still fits.
pub const MAX_RADIANCE: f64 = 1e30;

/// The smallest non-zero emitted radiance a material may have: far above the smallest
/// normal 32-bit float (1.2e-38), so that its image is not rounded to black.
pub const MIN_RADIANCE: f64 = 1e-30;

/// How a surface scatters light.
#[derive(Clone, Debug, PartialEq)]
pub enum Surface {
    /// Ideal diffuse reflection with reflectance (albedo) per channel.
    Lambertian {
        /// Fraction of light reflected per channel, in [0, 1].
        reflectance: Rgb,
    },
    /// Perfect specular reflection.
    Mirror {
        /// Fraction of light reflected per channel.
        reflectance: Rgb,
    },
    /// A smooth boundary between air (outside, the front side) and a medium of index `eta`.
    Dielectric {
        /// Index of refraction (> 0; 1.5 is glass).
        eta: f64,
    },
}

/// A material: a surface kind plus (for a light) its emitted radiance.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// The name given by `newmtl`.
    pub name: String,
    /// How it scatters.
    pub surface: Surface,
    /// Radiance emitted from the front side (zero for non-emitters).
    pub emission: Rgb,
}

impl Material {
    /// True if it emits light.
    pub fn is_emitter(&self) -> bool {
        self.emission.iter().any(|&e| e > 0.0)
    }

    /// The material used for faces with no (or an unknown) material: grey Lambertian.
    pub fn fallback() -> Material {
        Material {
            name: "(default)".into(),
            surface: Surface::Lambertian {
                reflectance: [0.8; 3],
            },
            emission: [0.0; 3],
        }
    }
}

/// A problem in a scene file that does not stop loading.
#[derive(Clone, Debug, PartialEq)]
pub struct Warning {
    /// The file it is in.
    pub file: String,
    /// The line (1-based), if it is about one line.
    pub line: Option<usize>,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(l) => write!(f, "warning: {}:{}: {}", self.file, l, self.message),
            None => write!(f, "warning: {}: {}", self.file, self.message),
        }
    }
}

/// Fields of the MTL format that we accept and ignore.
const IGNORED: &[&str] = &[
    "Ka",
    "Ns",
    "sharpness",
    "Km",
    "Pr",
    "Pm",
    "Ps",
    "Pc",
    "Pcr",
    "aniso",
    "anisor",
];
/// Texture statements: the file named last on the line must exist.
const TEXTURES: &[&str] = &[
    "map_Ka", "map_Kd", "map_Ks", "map_Ke", "map_Ns", "map_d", "map_Bump", "map_bump", "bump",
    "disp", "decal", "refl", "norm", "map_Pr", "map_Pm",
];

/// Fields of one material as read, before deciding its kind.
#[derive(Default)]
struct Raw {
    name: String,
    line: usize,
    /// Each colour with the line it was read from.
    kd: Option<(Rgb, usize)>,
    ks: Option<(Rgb, usize)>,
    ke: Option<Rgb>,
    ni: Option<f64>,
    transparent: bool,
    illum: Option<(i64, usize)>,
}

// ANCHOR: mtl_mapping
impl Raw {
    /// The material these fields describe (see the module documentation); an error if its
    /// reflectance is above 1.
    fn finish(self, file: &str, warnings: &mut Vec<Warning>) -> Result<Material, SceneError> {
        let kd = self.kd.map_or([0.8; 3], |(c, _)| c);
        let lambertian = Surface::Lambertian { reflectance: kd };
        let eta = self.ni.unwrap_or(1.5);
        let dielectric = Surface::Dielectric { eta };
        let glassy = self.transparent && eta > 1.0;
        let surface = match self.illum {
            None | Some((0..=2, _)) if glassy => dielectric,
            None | Some((0..=2, _)) => lambertian,
            Some((3 | 5 | 8, _)) => Surface::Mirror {
                reflectance: self.ks.map_or([1.0; 3], |(c, _)| c),
            },
            Some((4 | 6 | 7 | 9, _)) => dielectric,
            Some((n, line)) => {
                warnings.push(Warning {
                    file: file.into(),
                    line: Some(line),
                    message: format!(
                        "material '{}': illum {n} is not supported; read as Lambertian",
                        self.name
                    ),
                });
                lambertian
            }
        };
        // A surface cannot reflect more light than arrives
        let (field, reflectance) = match &surface {
            Surface::Lambertian { reflectance } => ("Kd", reflectance),
            Surface::Mirror { reflectance } => ("Ks", reflectance),
            Surface::Dielectric { .. } => ("", &[0.0; 3]),
        };
        let line = match field {
            "Kd" => self.kd.map(|(_, l)| l),
            _ => self.ks.map(|(_, l)| l),
        };
        if reflectance.iter().any(|&r| r > 1.0) {
            return Err(SceneError(format!(
                "{file}:{}: material '{}': {field} {} {} {} reflects more light than arrives; \
                 a reflectance is at most 1",
                line.unwrap_or(self.line),
                self.name,
                reflectance[0],
                reflectance[1],
                reflectance[2]
            )));
        }
        if field == "Kd" && reflectance.contains(&1.0) {
            warnings.push(Warning {
                file: file.into(),
                line: line.or(Some(self.line)),
                message: format!(
                    "material '{}': Kd 1 reflects all light of a channel; in a closed scene of \
                     such surfaces the radiance is unbounded, and paths end only by Russian \
                     roulette's cap",
                    self.name
                ),
            });
        }
        if let Surface::Dielectric { eta } = surface
            && eta <= 0.0
        {
            warnings.push(Warning {
                file: file.into(),
                line: Some(self.line),
                message: format!(
                    "material '{}': index of refraction {eta} is not positive; 1.5 used",
                    self.name
                ),
            });
            return Ok(Material {
                name: self.name,
                surface: Surface::Dielectric { eta: 1.5 },
                emission: self.ke.unwrap_or([0.0; 3]),
            });
        }
        Ok(Material {
            name: self.name,
            surface,
            emission: self.ke.unwrap_or([0.0; 3]),
        })
    }
}
// ANCHOR_END: mtl_mapping

/// Parses `count` non-negative finite numbers after the keyword.
fn numbers<const N: usize>(
    rest: &[&str],
    what: &str,
    file: &str,
    line: usize,
) -> Result<[f64; N], SceneError> {
    let bad = || {
        SceneError(format!(
            "{file}:{line}: '{what}' needs {N} non-negative numbers, found '{}'",
            rest.join(" ")
        ))
    };
    // `Kd`/`Ks`/`Ke` may also be written `spectral ...` or `xyz ...`: not supported.
    if rest.len() < N
        || (N == 3 && rest.len() != 3 && rest.len() != 1)
        || (N == 1 && rest.len() != 1)
    {
        // "Kd 0.5" means grey 0.5 in the MTL format.
        return Err(bad());
    }
    let mut out = [0.0; N];
    for (k, o) in out.iter_mut().enumerate() {
        let s = rest[k.min(rest.len() - 1)];
        let x: f64 = s.parse().map_err(|_| bad())?;
        if !(x.is_finite() && x >= 0.0) {
            return Err(bad());
        }
        *o = x;
    }
    Ok(out)
}

// ANCHOR: parse_mtl
/// Parses the MTL text `text` of file `file`. `texture_exists` says whether a texture file
/// named in it exists. Problems that do not stop loading are pushed to `warnings`;
/// malformed lines and missing textures are errors naming the file and line.
///
/// # The MTL mapping
///
/// Read fields (all others that the MTL format defines are accepted and ignored, anything
/// else is a warning naming the file and line):
///
/// | field | meaning here |
/// | --- | --- |
/// | `newmtl name` | starts a material |
/// | `Kd r g b` | diffuse reflectance (default 0.8 grey) |
/// | `Ks r g b` | mirror reflectance (default 1) |
/// | `Ke r g b` | emitted radiance; any component > 0 makes the material an emitter |
/// | `Ni eta` | index of refraction of a dielectric (default 1.5) |
/// | `d a` / `Tr 1-a` / `Tf r g b` | transparency; only used to recognise glass |
/// | `illum n` | the surface kind, below |
///
/// `illum` 0, 1, 2 give a Lambertian surface (illum 2's highlight is ignored) unless the
/// material is transparent (`d < 1`, `Tr > 0` or `Tf` not zero) with `Ni > 1`: then a
/// dielectric. 3, 5 and 8 give a mirror; 4, 6, 7 and 9 a dielectric. Other values are
/// warned about and read as Lambertian. Ignored without a warning: `Ka`, `Ns`, `sharpness`
/// and the other colour/illumination fields of the format. Texture maps (`map_Kd`, `bump`,
/// ...) are not used: an existing texture file gives a warning, a missing one an error.
/// Numbers that do not parse, are not finite or are negative are errors, and so are values
/// that cannot be rendered: a reflectance (`Kd` of a diffuse surface, `Ks` of a mirror)
/// above 1, and an emitted radiance outside what an image of 32-bit floats holds with room
/// to spare (each `Ke` value 0 or within [`MIN_RADIANCE`, `MAX_RADIANCE`]). A diffuse
/// reflectance of exactly 1 is allowed with a warning: a closed scene of such surfaces has
/// unbounded radiance.
pub fn parse_mtl(
    text: &str,
    file: &str,
    texture_exists: &dyn Fn(&str) -> bool,
    warnings: &mut Vec<Warning>,
) -> Result<Vec<Material>, SceneError> {
    let mut done: Vec<Material> = Vec::new();
    let mut current: Option<Raw> = None;
    for (k, raw_line) in text.lines().enumerate() {
        let line = k + 1;
        let content = raw_line.split('#').next().unwrap_or("");
        let words: Vec<&str> = content.split_whitespace().collect();
        let Some((&key, rest)) = words.split_first() else {
            continue;
        };
        let warn = |warnings: &mut Vec<Warning>, message: String| {
            warnings.push(Warning {
                file: file.into(),
                line: Some(line),
                message,
            });
        };
        if key == "newmtl" {
            if let Some(m) = current.take() {
                done.push(m.finish(file, warnings)?);
            }
            let name = content.trim_start()[6..].trim().to_string();
            if name.is_empty() {
                return Err(SceneError(format!(
                    "{file}:{line}: 'newmtl' without a name"
                )));
            }
            if done.iter().any(|m| m.name == name) {
                warn(
                    warnings,
                    format!("material '{name}' is defined again; the later one is used"),
                );
            }
            current = Some(Raw {
                name,
                line,
                ..Raw::default()
            });
            continue;
        }
        let Some(m) = current.as_mut() else {
            return Err(SceneError(format!(
                "{file}:{line}: '{key}' before any 'newmtl'"
            )));
        };
        match key {
            "Kd" => m.kd = Some((numbers::<3>(rest, key, file, line)?, line)),
            "Ks" => m.ks = Some((numbers::<3>(rest, key, file, line)?, line)),
            "Ke" => {
                let ke = numbers::<3>(rest, key, file, line)?;
                if ke
                    .iter()
                    .any(|&e| e != 0.0 && !(MIN_RADIANCE..=MAX_RADIANCE).contains(&e))
                {
                    return Err(SceneError(format!(
                        "{file}:{line}: 'Ke {}': each emitted radiance must be 0 or within \
                         {MIN_RADIANCE:e} to {MAX_RADIANCE:e}, what an image can hold",
                        rest.join(" ")
                    )));
                }
                m.ke = Some(ke);
            }
            "Tf" => {
                m.transparent |= numbers::<3>(rest, key, file, line)?
                    .iter()
                    .any(|&t| t > 0.0)
            }
            "Ni" => m.ni = Some(numbers::<1>(rest, key, file, line)?[0]),
            "d" => m.transparent |= numbers::<1>(rest, key, file, line)?[0] < 1.0,
            "Tr" => m.transparent |= numbers::<1>(rest, key, file, line)?[0] > 0.0,
            "illum" => {
                let n = rest
                    .first()
                    .and_then(|s| s.parse::<i64>().ok())
                    .filter(|_| rest.len() == 1);
                let n = n.ok_or_else(|| {
                    SceneError(format!(
                        "{file}:{line}: 'illum' needs one integer, found '{}'",
                        rest.join(" ")
                    ))
                })?;
                m.illum = Some((n, line));
            }
            _ if IGNORED.contains(&key) => {}
            _ if TEXTURES.contains(&key) => {
                let Some(name) = rest.last() else {
                    return Err(SceneError(format!(
                        "{file}:{line}: '{key}' without a file name"
                    )));
                };
                if !texture_exists(name) {
                    return Err(SceneError(format!(
                        "{file}:{line}: texture '{name}' not found"
                    )));
                }
                warn(
                    warnings,
                    format!("texture '{name}' ({key}) is ignored: textures are not supported"),
                );
            }
            _ => warn(warnings, format!("unknown MTL field '{key}' ignored")),
        }
    }
    if let Some(m) = current.take() {
        done.push(m.finish(file, warnings)?);
    }
    Ok(done)
}
// ANCHOR_END: parse_mtl

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> (Result<Vec<Material>, SceneError>, Vec<Warning>) {
        let mut w = Vec::new();
        let r = parse_mtl(text, "t.mtl", &|name| name == "here.png", &mut w);
        (r, w)
    }

    #[test]
    fn the_four_kinds_are_read() {
        let text = "# comment\nnewmtl white\nKd 0.5 0.6 0.7\nKa 1 1 1\nNs 10\nillum 2\n\
                    newmtl mirror\nKs 0.9 0.9 0.9\nillum 3\n\
                    newmtl glass\nNi 1.45\nillum 7\n\
                    newmtl glass2\nNi 1.33\nd 0.2\n\
                    newmtl light\nKd 0.1 0.1 0.1\nKe 10 5 0\n";
        let (r, w) = parse(text);
        let m = r.unwrap();
        assert!(w.is_empty(), "{w:?}");
        assert_eq!(m.len(), 5);
        assert_eq!(
            m[0].surface,
            Surface::Lambertian {
                reflectance: [0.5, 0.6, 0.7]
            }
        );
        assert!(!m[0].is_emitter());
        assert_eq!(
            m[1].surface,
            Surface::Mirror {
                reflectance: [0.9; 3]
            }
        );
        assert_eq!(m[2].surface, Surface::Dielectric { eta: 1.45 });
        assert_eq!(m[3].surface, Surface::Dielectric { eta: 1.33 });
        assert_eq!(
            m[4].surface,
            Surface::Lambertian {
                reflectance: [0.1; 3]
            }
        );
        assert_eq!(m[4].emission, [10.0, 5.0, 0.0]);
        assert!(m[4].is_emitter());
    }

    #[test]
    fn unknown_fields_and_illum_values_warn_with_file_and_line() {
        let (r, w) = parse("newmtl a\nKd 0.5 1 1\nfrobnicate 3\nillum 11\nmap_Kd here.png\n");
        assert_eq!(
            r.unwrap()[0].surface,
            Surface::Lambertian {
                reflectance: [0.5, 1.0, 1.0]
            }
        );
        // Kd 1 itself: allowed, with a warning of its own (read when the material ends)
        let kd_one = w.iter().position(|w| w.message.contains("reflects all"));
        let w: Vec<Warning> = w
            .iter()
            .enumerate()
            .filter(|(i, _)| Some(*i) != kd_one)
            .map(|(_, w)| w.clone())
            .collect();
        assert!(kd_one.is_some());
        let lines: Vec<Option<usize>> = w.iter().map(|w| w.line).collect();
        assert_eq!(lines, vec![Some(3), Some(5), Some(4)]);
        assert!(w.iter().all(|w| w.file == "t.mtl"));
        assert!(w[0].message.contains("frobnicate"));
        assert!(w[0].to_string().starts_with("warning: t.mtl:3:"));
    }

    #[test]
    fn malformed_lines_and_missing_textures_are_errors_with_file_and_line() {
        for (text, line) in [
            ("newmtl a\nKd 1 x 1\n", 2),
            ("newmtl a\nKd 1 1\n", 2),
            ("newmtl a\n\nKe 1 NaN 1\n", 3),
            ("newmtl a\nKd -1 0 0\n", 2),
            ("Kd 1 1 1\n", 1),
            ("newmtl a\nillum two\n", 2),
            ("newmtl a\nmap_Kd gone.png\n", 2),
            ("newmtl\n", 1),
            // Values that cannot be rendered
            ("newmtl a\nKd 2 2 2\n", 2),
            ("newmtl a\n\nKd 0.5 0.5 1.0001\n", 3),
            ("newmtl a\nKs 1.5 1 1\nillum 3\n", 2),
            ("newmtl a\nKe 1e39 1 1\n", 2),
            ("newmtl a\nKe 1e308 1 1\n", 2),
            ("newmtl a\nKe 1e-320 0 0\n", 2),
        ] {
            let err = parse(text).0.unwrap_err();
            assert!(
                err.0.starts_with(&format!("t.mtl:{line}:")),
                "{text:?}: {err}"
            );
        }
    }

    #[test]
    fn reflectances_of_one_and_radiances_at_the_limits_are_read() {
        let (r, w) = parse("newmtl a\nKd 0.5 0.5 0.5\nKs 3 3 3\nKe 1e30 1e-30 0\nillum 1\n");
        // Ks is not used by a diffuse surface: its value does not matter
        assert_eq!(r.unwrap()[0].emission, [1e30, 1e-30, 0.0]);
        assert!(w.is_empty(), "{w:?}");
        let (r, w) = parse("newmtl a\nKs 1 1 1\nillum 3\nnewmtl b\nKd 1 0.5 0.5\n");
        assert_eq!(r.unwrap().len(), 2);
        assert_eq!(w.len(), 1, "{w:?}");
        assert_eq!(w[0].line, Some(5));
        assert!(w[0].message.contains("'b'"), "{}", w[0]);
    }
}
