//! Area lights: [`LightSampler`] draws points uniformly over the scene's emitting area `A`
//! (an emitter with probability proportional to its area, then a uniform point on it:
//! density `1 / A`), [`area_to_solid_angle`] converts that density to solid angle at a
//! receiving point, and [`emitted`] is the one-sided emission (the triangle's front side,
//! where its winding normal points). Book: chapter 5, *Densities in area measure*.

use glam::DVec3;

use crate::render::geometry::ray::surface_offset;
use crate::render::material::Material;
use crate::render::scene::Scene;

/// A point drawn on a light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSample {
    /// The point.
    pub p: DVec3,
    /// The light triangle's front (winding) normal.
    pub n: DVec3,
    /// The emitted radiance towards the front side.
    pub le: DVec3,
    /// The density of `p` in area measure (the same for every point: `1 / A`).
    pub pdf_area: f64,
    /// Index of the triangle in the scene's [`Bvh::triangles`](crate::render::geometry::bvh::Bvh::triangles).
    pub triangle: u32,
}

impl LightSample {
    /// Whether the light point sends light to the point `p` ([`sends_light`]).
    pub fn lights(&self, p: DVec3) -> bool {
        sends_light(self.p, self.n, p)
    }
}

/// Whether the light point `p_light` (front normal `n_light`) sends light to the point `p`:
/// `p` must lie in front of the light's plane by more than a surface offset
/// ([`surface_offset`]). A point on that plane (on the emitter itself, or on a coplanar
/// surface) sees the light edge-on and receives nothing; the sign of the cosine alone would
/// light it with cosines of rounding size. The path tracer's next-event estimation
/// ([`LightSample::lights`]) and BDPT's connections to a light vertex both use it.
pub fn sends_light(p_light: DVec3, n_light: DVec3, p: DVec3) -> bool {
    n_light.dot(p - p_light) > surface_offset(p.abs().max(p_light.abs()))
}

/// Picks points on the emitters of a scene, uniformly over their total area.
#[derive(Clone, Debug)]
pub struct LightSampler {
    /// The emitter triangles' indices (the scene's order).
    emitters: Vec<u32>,
    /// Running sums of their areas, normalised to end at 1.
    cdf: Vec<f64>,
    /// The total emitting area.
    total_area: f64,
}

impl LightSampler {
    /// The sampler for the emitters of `scene` (which has at least one: [`Scene`] checks).
    pub fn new(scene: &Scene) -> LightSampler {
        let triangles = scene.bvh.triangles();
        let mut running = 0.0;
        let mut cdf = Vec::with_capacity(scene.emitters.len());
        for &e in &scene.emitters {
            running += triangles[e as usize].area();
            cdf.push(running);
        }
        for c in &mut cdf {
            *c /= running;
        }
        LightSampler {
            emitters: scene.emitters.clone(),
            cdf,
            total_area: running,
        }
    }

    /// The total emitting area `A`.
    pub fn total_area(&self) -> f64 {
        self.total_area
    }

    /// The area density of any point on a light: `1 / A`.
    pub fn pdf_area(&self) -> f64 {
        1.0 / self.total_area
    }

    // ANCHOR: light_sample
    /// A point on the lights from three uniform numbers in [0, 1).
    pub fn sample(&self, scene: &Scene, u: [f64; 3]) -> LightSample {
        // 1. A triangle with probability ∝ area (binary search of the running sums).
        let k = self
            .cdf
            .partition_point(|&c| c <= u[0])
            .min(self.cdf.len() - 1);
        let index = self.emitters[k];
        let triangle = &scene.bvh.triangles()[index as usize];
        // 2. A uniform point on it (the square-root warp of the unit square).
        let su = u[1].sqrt();
        let b0 = 1.0 - su;
        let b1 = u[2] * su;
        let p = triangle.point([b0, b1, 1.0 - b0 - b1]);
        LightSample {
            p,
            n: triangle.normal(),
            le: DVec3::from(scene.material(triangle).emission),
            pdf_area: self.pdf_area(),
            triangle: index,
        }
    }
    // ANCHOR_END: light_sample
}

/// Converts a density `pdf_area` of a point `p_light` (normal `n_light`) in area measure to
/// solid angle as seen from `p_ref`; zero if the light is seen edge-on.
pub fn area_to_solid_angle(pdf_area: f64, p_ref: DVec3, p_light: DVec3, n_light: DVec3) -> f64 {
    let d = p_ref - p_light;
    let dist2 = d.length_squared();
    if dist2 == 0.0 {
        return 0.0;
    }
    let cos = n_light.dot(d).abs() / dist2.sqrt();
    if cos == 0.0 {
        return 0.0;
    }
    pdf_area * dist2 / cos
}

/// The radiance a material emits from a point with front normal `n` towards the unit
/// direction `w` (pointing away from the light): its `Ke` on the front side, zero behind.
pub fn emitted(material: &Material, n: DVec3, w: DVec3) -> DVec3 {
    if n.dot(w) > 0.0 {
        DVec3::from(material.emission)
    } else {
        DVec3::ZERO
    }
}

/// An emitting square (two triangles) in the tilted plane z = 0.3 x + 0.7 y, whose
/// points have rounding in every coordinate.
#[cfg(test)]
pub(crate) fn tilted_square_light() -> Scene {
    let description = crate::render::scene::SceneDescription::parse(
        r#"{"obj": "square.obj", "resolution": [4, 4], "camera": {"origin": [0, 0, 3], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov_degrees": 40}}"#,
        "square/scene.json",
    )
    .unwrap();
    let obj = "mtllib square.mtl\nusemtl light\nv -0.5 -0.5 -0.5\nv 0.5 -0.5 -0.2\nv 0.5 0.5 0.5\nv -0.5 0.5 0.2\nf 1 2 3 4\n";
    let mtl = "newmtl light\nKd 0.5 0.5 0.5\nKe 1 1 1\n";
    Scene::from_memory(
        &description,
        "square",
        &[("square.obj", obj), ("square.mtl", mtl)],
    )
    .unwrap()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{self, uniform};

    #[test]
    fn cornell_light_points_are_uniform_on_the_light_with_density_one_over_area() {
        let scene = Scene::cornell_box([8, 8]).unwrap();
        let lights = LightSampler::new(&scene);
        // The light is the rectangle x in [-0.23, 0.23], z in [-0.18, 0.20] at y = 0.99.
        let area = 0.46 * 0.38;
        assert!(
            (lights.total_area() - area).abs() < 1e-9,
            "{}",
            lights.total_area()
        );
        let mut rng = rng::stream(3, 0);
        let count = 40_000;
        let mut left = 0.0;
        for _ in 0..count {
            let s = lights.sample(
                &scene,
                [uniform(&mut rng), uniform(&mut rng), uniform(&mut rng)],
            );
            assert!((s.p.y - 0.99).abs() < 1e-12);
            assert!(s.p.x.abs() <= 0.23 + 1e-12 && (-0.18 - 1e-12..=0.2 + 1e-12).contains(&s.p.z));
            assert!((s.n - DVec3::NEG_Y).length() < 1e-12);
            assert_eq!(s.pdf_area, 1.0 / lights.total_area());
            if s.p.x < 0.0 {
                left += 1.0;
            }
        }
        // Half the light is at x < 0: binomial, 5 standard deviations (false alarm ~6e-7).
        let sd = (0.25 * count as f64).sqrt();
        assert!((left - 0.5 * count as f64).abs() < 5.0 * sd, "{left}");
    }

    #[test]
    fn points_on_the_lights_plane_receive_nothing_from_it() {
        let scene = tilted_square_light();
        let lights = LightSampler::new(&scene);
        assert_eq!(scene.emitters.len(), 2);
        let mut rng = rng::stream(11, 0);
        let mut draw = || {
            lights.sample(
                &scene,
                [uniform(&mut rng), uniform(&mut rng), uniform(&mut rng)],
            )
        };
        // Points on the emitter itself (either triangle) and on its plane outside it: the
        // cosine's sign is rounding there, positive for some pairs, yet none is lit.
        let (mut pairs, mut rounding_front) = (0, 0);
        let along = DVec3::new(1.0, 0.0, 0.3).normalize();
        for _ in 0..2000 {
            let (ls, on) = (draw(), draw());
            for p in [on.p, on.p * 7.5, on.p + 3.0 * along] {
                assert!(!ls.lights(p), "{p} from {}", ls.p);
                pairs += 1;
                if ls.n.dot(p - ls.p) > 0.0 {
                    rounding_front += 1;
                }
            }
        }
        assert!(
            rounding_front > 0 && rounding_front < pairs,
            "{rounding_front}"
        );
        // Grazing: just in front of the plane a point is lit, just behind it is not.
        for _ in 0..200 {
            let ls = draw();
            for (d, h) in [(1.0, 1e-6), (1e3, 1e-3), (1e-3, 1e-7)] {
                let p = ls.p + d * along;
                assert!(ls.lights(p + h * ls.n), "{p} from {}", ls.p);
                assert!(!ls.lights(p - h * ls.n));
            }
        }
        // The light point itself.
        let ls = draw();
        assert!(!ls.lights(ls.p));
    }

    #[test]
    fn one_sided_emission_and_the_solid_angle_conversion() {
        let scene = Scene::cornell_box([8, 8]).unwrap();
        let m =
            &scene.materials[scene.bvh.triangles()[scene.emitters[0] as usize].material as usize];
        assert_eq!(
            emitted(m, DVec3::NEG_Y, DVec3::NEG_Y),
            DVec3::from(m.emission)
        );
        assert_eq!(emitted(m, DVec3::NEG_Y, DVec3::Y), DVec3::ZERO);
        // A point 2 below the light, seen at 60 degrees from its normal: pdf · d² / cos.
        let p_light = DVec3::ZERO;
        let dir = DVec3::new(3f64.sqrt() / 2.0, -0.5, 0.0);
        let p_ref = 2.0 * dir;
        let w = area_to_solid_angle(0.5, p_ref, p_light, DVec3::NEG_Y);
        assert!((w - 0.5 * 4.0 / 0.5).abs() < 1e-12, "{w}");
        assert_eq!(area_to_solid_angle(0.5, p_ref, p_light, DVec3::Z), 0.0);
    }
}
