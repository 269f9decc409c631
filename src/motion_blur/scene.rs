//! Chapter 3's scene: the radiance L(u, v, t) of a few moving spheres, by ray tracing.
//!
//! The chain samples points x = (u, v, t) of the image and the shutter interval, so L must be
//! a deterministic function of x: one camera ray and one shadow ray per point light, no
//! random numbers. Spheres move linearly over the shutter, an optional ground plane, a
//! pinhole camera, Lambertian albedo (a colour or a checker), direct light only; L is exactly
//! 0 where no light arrives and outside Ω. Book: chapter 3, *The scene and its radiance*.

use std::f64::consts::PI;

use glam::DVec3;

use crate::film::{Rgb, luminance};

/// An error in a scene's description, saying what and where.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct MotionSceneError {
    /// What is wrong.
    pub message: String,
}

fn error(message: impl Into<String>) -> Result<(), MotionSceneError> {
    Err(MotionSceneError {
        message: message.into(),
    })
}

/// A ray `o + s d` (s > 0) at the instant `time` of the shutter interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionRay {
    /// The origin.
    pub o: DVec3,
    /// The direction (not necessarily unit length: distances are in units of `|d|`).
    pub d: DVec3,
    /// The time in [0, 1] at which the ray looks at the scene.
    pub time: f64,
}

impl MotionRay {
    /// The point at parameter `s` along the ray.
    #[inline]
    pub fn at(&self, s: f64) -> DVec3 {
        self.o + s * self.d
    }
}

/// A surface's Lambertian albedo, as a function of its 2D surface coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Texture {
    /// The same albedo everywhere.
    Solid(Rgb),
    /// A checkerboard of albedos `a` and `b` with `frequency[k]` squares per unit of
    /// surface coordinate `k`.
    Checker {
        /// The albedo of the squares where `⌊s f₀⌋ + ⌊t f₁⌋` is even.
        a: Rgb,
        /// The albedo of the other squares.
        b: Rgb,
        /// Squares per unit of each surface coordinate.
        frequency: [f64; 2],
    },
}

impl Texture {
    /// The albedo at surface coordinates `st`.
    #[inline]
    pub fn albedo(&self, st: [f64; 2]) -> Rgb {
        match *self {
            Texture::Solid(c) => c,
            Texture::Checker { a, b, frequency } => {
                let k = (st[0] * frequency[0]).floor() + (st[1] * frequency[1]).floor();
                if k.rem_euclid(2.0) == 0.0 { a } else { b }
            }
        }
    }

    fn check(&self, what: &str) -> Result<(), MotionSceneError> {
        let albedo_ok = |c: Rgb| c.iter().all(|x| (0.0..=1.0).contains(x));
        match *self {
            Texture::Solid(c) if !albedo_ok(c) => {
                error(format!("{what}: albedo must be in [0, 1], got {c:?}"))
            }
            Texture::Checker { a, b, .. } if !albedo_ok(a) || !albedo_ok(b) => error(format!(
                "{what}: checker albedos must be in [0, 1], got {a:?} and {b:?}"
            )),
            Texture::Checker { frequency, .. }
                if !frequency.iter().all(|f| f.is_finite() && *f > 0.0) =>
            {
                error(format!(
                    "{what}: checker frequencies must be positive and finite, got {frequency:?}"
                ))
            }
            _ => Ok(()),
        }
    }
}

/// A sphere whose centre moves linearly from `center0` at `t = 0` to `center1` at `t = 1`.
/// Its surface coordinates are longitude and latitude around its own centre, in `[0, 1]`,
/// so a checker on it paints a beach ball that travels with it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MovingSphere {
    /// The centre at t = 0.
    pub center0: DVec3,
    /// The centre at t = 1.
    pub center1: DVec3,
    /// The radius, > 0.
    pub radius: f64,
    /// The albedo.
    pub texture: Texture,
}

impl MovingSphere {
    /// The centre at time `t`: `c0 + t (c1 − c0)`.
    #[inline]
    pub fn center(&self, t: f64) -> DVec3 {
        self.center0 + t * (self.center1 - self.center0)
    }

    // ANCHOR: sphere_intersect
    /// The smallest ray parameter `s` in `(0, s_max)` where the ray meets the sphere at the
    /// ray's time, or `None`.
    ///
    /// `|o + s d − c|² = r²` is the quadratic `a s² + 2 b s + c' = 0` with `a = d·d`,
    /// `b = (o − c)·d`, `c' = |o − c|² − r²`. Its discriminant `b² − a c'` is computed as
    /// `a (r² − |f|²)` with `f = (o − c) − (b / a) d`, the offset from the centre to the
    /// closest point of the line: this does not cancel when the sphere is small and far.
    /// The roots come from `q = −b − sign(b) √disc` as `q / a` and `c' / q`, so neither is a
    /// difference of nearly equal numbers. A tangent ray has `disc = 0` and one root.
    #[inline]
    pub fn intersect(&self, ray: &MotionRay, s_max: f64) -> Option<f64> {
        let oc = ray.o - self.center(ray.time);
        let a = ray.d.length_squared();
        let b = oc.dot(ray.d);
        let c = oc.length_squared() - self.radius * self.radius;
        let f = oc - (b / a) * ray.d;
        let disc = a * (self.radius * self.radius - f.length_squared());
        // A negative discriminant is a miss, and so is NaN (a zero direction).
        if disc.is_nan() || disc < 0.0 {
            return None;
        }
        let q = -b - disc.sqrt().copysign(b);
        if q == 0.0 {
            // b = 0 and disc = 0: the double root s = 0.
            return None;
        }
        let (r0, r1) = (q / a, c / q);
        let (near, far) = if r0 <= r1 { (r0, r1) } else { (r1, r0) };
        if near > 0.0 && near < s_max {
            Some(near)
        } else if far > 0.0 && far < s_max {
            Some(far)
        } else {
            None
        }
    }
    // ANCHOR_END: sphere_intersect

    /// Longitude and latitude of the point `p` on the sphere at time `t`, both in [0, 1].
    fn surface_coordinates(&self, p: DVec3, t: f64) -> [f64; 2] {
        let l = (p - self.center(t)) / self.radius;
        let longitude = 0.5 + l.z.atan2(l.x) / (2.0 * PI);
        let latitude = l.y.clamp(-1.0, 1.0).acos() / PI;
        [longitude, latitude]
    }
}

/// The horizontal plane `y = height`, seen from either side, with surface coordinates
/// `(x, z)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ground {
    /// The plane's height.
    pub height: f64,
    /// The albedo.
    pub texture: Texture,
}

impl Ground {
    /// The ray parameter in `(0, s_max)` where the ray crosses the plane, or `None` (a ray
    /// parallel to the plane never crosses it).
    #[inline]
    pub fn intersect(&self, ray: &MotionRay, s_max: f64) -> Option<f64> {
        let s = (self.height - ray.o.y) / ray.d.y;
        (s > 0.0 && s < s_max && s.is_finite()).then_some(s)
    }
}

/// A point light of radiant intensity `intensity` (per channel, W/sr): at distance `r`,
/// facing it, the irradiance is `intensity / r²`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointLight {
    /// Where the light is.
    pub position: DVec3,
    /// Its intensity, ≥ 0 per channel.
    pub intensity: Rgb,
}

/// A pinhole camera mapping image points `(u, v)` in pixels to rays.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionCamera {
    eye: DVec3,
    forward: DVec3,
    right: DVec3,
    up: DVec3,
    tan_half_fov: f64,
    width: f64,
    height: f64,
}

impl MotionCamera {
    /// A camera at `eye` looking at `look_at`, with `up` giving the image's upward
    /// direction, a vertical field of view of `vfov_degrees` and an image of
    /// `width × height` pixels.
    pub fn new(
        eye: DVec3,
        look_at: DVec3,
        up: DVec3,
        vfov_degrees: f64,
        width: usize,
        height: usize,
    ) -> Result<MotionCamera, MotionSceneError> {
        if !(eye.is_finite() && look_at.is_finite() && up.is_finite()) {
            error(format!(
                "camera: eye {eye}, look_at {look_at} and up {up} must be finite"
            ))?;
        }
        if width == 0 || height == 0 {
            error(format!(
                "camera: the image needs at least one pixel each way, got {width} × {height}"
            ))?;
        }
        if !(vfov_degrees > 0.0 && vfov_degrees < 180.0) {
            error(format!(
                "camera: the field of view must be in (0, 180) degrees, got {vfov_degrees}"
            ))?;
        }
        let forward = (look_at - eye).normalize_or_zero();
        let right = forward.cross(up).normalize_or_zero();
        if forward == DVec3::ZERO || right == DVec3::ZERO {
            error(format!(
                "camera: eye {eye} and look_at {look_at} must differ and up {up} must not be \
                 parallel to the view direction"
            ))?;
        }
        Ok(MotionCamera {
            eye,
            forward,
            right,
            up: right.cross(forward),
            tan_half_fov: (0.5 * vfov_degrees.to_radians()).tan(),
            width: width as f64,
            height: height as f64,
        })
    }

    /// The image width in pixels (`u_max`).
    pub fn width(&self) -> usize {
        self.width as usize
    }

    /// The image height in pixels (`v_max`).
    pub fn height(&self) -> usize {
        self.height as usize
    }

    /// Where the camera is.
    pub fn eye(&self) -> DVec3 {
        self.eye
    }

    // ANCHOR: camera_ray
    /// The ray through image point `(u, v)` at time `t`, with a unit direction. The image
    /// centre looks along the view direction; `v` grows downwards.
    #[inline]
    pub fn ray(&self, u: f64, v: f64, t: f64) -> MotionRay {
        let x = (2.0 * u / self.width - 1.0) * self.tan_half_fov * (self.width / self.height);
        let y = (1.0 - 2.0 * v / self.height) * self.tan_half_fov;
        MotionRay {
            o: self.eye,
            d: (self.forward + x * self.right + y * self.up).normalize(),
            time: t,
        }
    }
    // ANCHOR_END: camera_ray
}

/// What a ray hits first: where, the surface normal facing the ray, and the albedo there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionHit {
    /// The ray parameter of the hit.
    pub distance: f64,
    /// The hit point.
    pub point: DVec3,
    /// The unit normal, turned to face the incoming ray.
    pub normal: DVec3,
    /// The Lambertian albedo at the hit point.
    pub albedo: Rgb,
}

/// A small moving world seen through a camera: the function `L(u, v, t)`.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionScene {
    camera: MotionCamera,
    spheres: Vec<MovingSphere>,
    ground: Option<Ground>,
    lights: Vec<PointLight>,
    /// The size of the scene, for the shadow rays' offset.
    extent: f64,
}

/// Shadow rays start this far (relative to the scene's size) off the surface, so that
/// rounding errors in the hit point do not make a surface shadow itself.
const RELATIVE_EPSILON: f64 = 1e-9;

impl MotionScene {
    /// A scene from its parts. Every number must be finite, radii positive, albedos in
    /// [0, 1] and intensities non-negative. A scene without light is accepted here (it is a
    /// valid function, zero everywhere) but refused by [`MotionScene::validate`].
    pub fn new(
        camera: MotionCamera,
        spheres: Vec<MovingSphere>,
        ground: Option<Ground>,
        lights: Vec<PointLight>,
    ) -> Result<MotionScene, MotionSceneError> {
        for (i, s) in spheres.iter().enumerate() {
            if !(s.center0.is_finite() && s.center1.is_finite()) {
                error(format!(
                    "sphere {i}: centres {} and {} must be finite",
                    s.center0, s.center1
                ))?;
            }
            if !(s.radius.is_finite() && s.radius > 0.0) {
                error(format!(
                    "sphere {i}: the radius must be positive and finite, got {}",
                    s.radius
                ))?;
            }
            s.texture.check(&format!("sphere {i}"))?;
        }
        if let Some(g) = &ground {
            if !g.height.is_finite() {
                error(format!(
                    "ground: the height must be finite, got {}",
                    g.height
                ))?;
            }
            g.texture.check("ground")?;
        }
        for (i, l) in lights.iter().enumerate() {
            if !l.position.is_finite() {
                error(format!(
                    "light {i}: the position must be finite, got {}",
                    l.position
                ))?;
            }
            if !l.intensity.iter().all(|x| x.is_finite() && *x >= 0.0) {
                error(format!(
                    "light {i}: the intensity must be finite and non-negative, got {:?}",
                    l.intensity
                ))?;
            }
        }
        // The size of the scene: the largest coordinate of anything in it.
        let mut extent = camera.eye.abs().max_element();
        for s in &spheres {
            extent = extent
                .max(s.center0.abs().max_element() + s.radius)
                .max(s.center1.abs().max_element() + s.radius);
        }
        for l in &lights {
            extent = extent.max(l.position.abs().max_element());
        }
        if let Some(g) = &ground {
            extent = extent.max(g.height.abs());
        }
        Ok(MotionScene {
            camera,
            spheres,
            ground,
            lights,
            extent: extent.max(1.0),
        })
    }

    /// Checks that some light can reach the camera: without a light (or with only black
    /// lights) every pixel is black, `b = ∫ f = 0`, and there is nothing to sample.
    pub fn validate(&self) -> Result<(), MotionSceneError> {
        if self.lights.is_empty() {
            error("the scene has no light: every pixel is black, b = 0")?;
        }
        if self.lights.iter().all(|l| l.intensity == [0.0; 3]) {
            error("every light of the scene has zero intensity: every pixel is black, b = 0")?;
        }
        if self.spheres.is_empty() && self.ground.is_none() {
            error("the scene has no surface: every pixel is black, b = 0")?;
        }
        Ok(())
    }

    // ANCHOR: default_scene
    /// The chapter's scene for an image of `width × height` pixels (320 × 240 by default):
    /// four beach balls over a checkered floor under two point lights. From left to right:
    /// a red ball rolling fast to the right, a blue ball rising, a green ball at rest (sharp,
    /// for comparison) and, in front, a small yellow ball racing towards the camera. The
    /// sky and the deepest shadows are black.
    pub fn default_scene(width: usize, height: usize) -> Result<MotionScene, MotionSceneError> {
        let camera = MotionCamera::new(
            DVec3::new(0.0, 2.2, -6.5),
            DVec3::new(0.0, 0.7, 1.0),
            DVec3::Y,
            40.0,
            width,
            height,
        )?;
        let ball = |a: Rgb| Texture::Checker {
            a,
            b: [0.9, 0.9, 0.85],
            frequency: [8.0, 4.0],
        };
        let spheres = vec![
            MovingSphere {
                center0: DVec3::new(2.3, 0.6, 1.0),
                center1: DVec3::new(1.3, 0.6, 1.0),
                radius: 0.6,
                texture: ball([0.8, 0.1, 0.08]),
            },
            MovingSphere {
                center0: DVec3::new(-0.1, 0.5, 0.2),
                center1: DVec3::new(-0.1, 1.3, 0.2),
                radius: 0.5,
                texture: ball([0.1, 0.2, 0.8]),
            },
            MovingSphere {
                center0: DVec3::new(-1.9, 0.8, 2.2),
                center1: DVec3::new(-1.9, 0.8, 2.2),
                radius: 0.8,
                texture: ball([0.1, 0.6, 0.15]),
            },
            MovingSphere {
                center0: DVec3::new(-1.4, 0.3, 0.2),
                center1: DVec3::new(-0.7, 0.3, -1.6),
                radius: 0.3,
                texture: ball([0.85, 0.7, 0.05]),
            },
        ];
        let ground = Ground {
            height: 0.0,
            texture: Texture::Checker {
                a: [0.75, 0.75, 0.75],
                b: [0.2, 0.2, 0.2],
                frequency: [1.0, 1.0],
            },
        };
        let lights = vec![
            PointLight {
                position: DVec3::new(2.5, 6.0, -3.0),
                intensity: [130.0, 124.0, 112.0],
            },
            PointLight {
                position: DVec3::new(-5.0, 3.0, -1.0),
                intensity: [8.0, 9.0, 11.0],
            },
        ];
        MotionScene::new(camera, spheres, Some(ground), lights)
    }
    // ANCHOR_END: default_scene

    /// The default scene with its lights removed: a valid function that is zero everywhere,
    /// refused by [`MotionScene::validate`].
    pub fn no_light(width: usize, height: usize) -> Result<MotionScene, MotionSceneError> {
        let mut s = MotionScene::default_scene(width, height)?;
        s.lights.clear();
        Ok(s)
    }

    /// The camera.
    pub fn camera(&self) -> &MotionCamera {
        &self.camera
    }

    /// The image width in pixels, `u_max`.
    pub fn width(&self) -> usize {
        self.camera.width()
    }

    /// The image height in pixels, `v_max`.
    pub fn height(&self) -> usize {
        self.camera.height()
    }

    /// The moving spheres.
    pub fn spheres(&self) -> &[MovingSphere] {
        &self.spheres
    }

    /// The ground plane, if any.
    pub fn ground(&self) -> Option<&Ground> {
        self.ground.as_ref()
    }

    /// The lights.
    pub fn lights(&self) -> &[PointLight] {
        &self.lights
    }

    /// The first surface the ray meets, at the ray's time.
    pub fn intersect(&self, ray: &MotionRay) -> Option<MotionHit> {
        // Step 1: the nearest of all surfaces.
        let mut nearest = f64::INFINITY;
        let mut which = None;
        for (i, s) in self.spheres.iter().enumerate() {
            if let Some(d) = s.intersect(ray, nearest) {
                nearest = d;
                which = Some(i);
            }
        }
        let ground = self.ground.and_then(|g| g.intersect(ray, nearest));
        // Step 2: its point, normal and albedo.
        let (distance, point, normal, albedo) = match (ground, which) {
            (Some(d), _) => {
                let g = self.ground.as_ref()?;
                let p = ray.at(d);
                (d, p, DVec3::Y, g.texture.albedo([p.x, p.z]))
            }
            (None, Some(i)) => {
                let s = &self.spheres[i];
                let p = ray.at(nearest);
                let n = (p - s.center(ray.time)) / s.radius;
                let st = s.surface_coordinates(p, ray.time);
                (nearest, p, n, s.texture.albedo(st))
            }
            (None, None) => return None,
        };
        let normal = if normal.dot(ray.d) > 0.0 {
            -normal
        } else {
            normal
        };
        Some(MotionHit {
            distance,
            point,
            normal,
            albedo,
        })
    }

    /// Whether any surface lies on the ray strictly between `s = 0` and `s_max`.
    pub fn occluded(&self, ray: &MotionRay, s_max: f64) -> bool {
        self.spheres
            .iter()
            .any(|s| s.intersect(ray, s_max).is_some())
            || self
                .ground
                .is_some_and(|g| g.intersect(ray, s_max).is_some())
    }

    // ANCHOR: radiance
    /// The radiance `L(u, v, t)` reaching the camera through image point `(u, v)` at time
    /// `t`: 0 outside `[0, width] × [0, height] × [0, 1]` (and for NaN), deterministic.
    #[inline]
    pub fn radiance(&self, u: f64, v: f64, t: f64) -> Rgb {
        self.radiance_and_rays(u, v, t).0
    }

    /// [`MotionScene::radiance`] and the number of rays it traced (camera and shadow rays).
    pub fn radiance_and_rays(&self, u: f64, v: f64, t: f64) -> (Rgb, u32) {
        let inside = (0.0..=self.camera.width).contains(&u)
            && (0.0..=self.camera.height).contains(&v)
            && (0.0..=1.0).contains(&t);
        if !inside {
            return ([0.0; 3], 0);
        }
        // Step 1: the camera ray and the first surface it meets (none: the black sky).
        let ray = self.camera.ray(u, v, t);
        let mut rays = 1;
        let Some(hit) = self.intersect(&ray) else {
            return ([0.0; 3], rays);
        };
        // Step 2: shadow rays start a little off the surface, on the side facing the camera.
        let offset = RELATIVE_EPSILON * (self.extent + hit.point.abs().max_element());
        let origin = hit.point + offset * hit.normal;
        // Step 3: each light that faces the surface and is visible from it, at time t.
        let mut l = DVec3::ZERO;
        for light in &self.lights {
            let to_light = light.position - hit.point;
            let r2 = to_light.length_squared();
            let cos = hit.normal.dot(to_light) / r2.sqrt();
            // Facing away, or NaN for a light exactly on the surface.
            if cos.is_nan() || cos <= 0.0 {
                continue;
            }
            let shadow = MotionRay {
                o: origin,
                d: light.position - origin,
                time: t,
            };
            rays += 1;
            // The shadow ray's direction reaches the light at s = 1.
            if self.occluded(&shadow, 1.0) {
                continue;
            }
            l += DVec3::from_array(light.intensity) * (cos / r2);
        }
        let albedo = DVec3::from_array(hit.albedo) / PI;
        ((albedo * l).to_array(), rays)
    }
    // ANCHOR_END: radiance

    /// The luminance of [`MotionScene::radiance`]: the chain's scalar target `f(u, v, t)`.
    #[inline]
    pub fn luminance(&self, u: f64, v: f64, t: f64) -> f64 {
        luminance(self.radiance(u, v, t))
    }
}

/// The scene is the image function chapter 3's chain samples.
impl crate::motion_blur::image_chain::ImageFunction for MotionScene {
    fn width(&self) -> usize {
        MotionScene::width(self)
    }
    fn height(&self) -> usize {
        MotionScene::height(self)
    }
    fn radiance(&self, u: f64, v: f64, t: f64) -> Rgb {
        MotionScene::radiance(self, u, v, t)
    }
}

#[cfg(test)]
#[path = "scene_tests.rs"]
mod tests;
