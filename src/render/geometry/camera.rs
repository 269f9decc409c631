//! The pinhole camera: [`Camera::generate_ray`] maps an image point to the ray through it,
//! [`Camera::image_point`] a world direction back to the image point it lands on (lens
//! perturbations move a path's first vertex on the image; light tracing joins scene points
//! to the camera). Book: chapter 5, *The three factors of our scenes*.

use glam::DVec3;

use crate::render::error::SceneError;
use crate::render::geometry::ray::{MAX_COORDINATE, Ray};

/// A pinhole perspective camera with an image of `width × height` pixels.
///
/// The camera sits at a point `origin`, looks towards `look_at`, and holds its image upright
/// along `up`. An *image point* `(u, v)` is a position in pixel units, `u` from 0 (left edge)
/// to `width` (right edge) and `v` from 0 (top) to `height` (bottom), so pixel `(i, j)`
/// covers `[i, i+1) × [j, j+1)`.
///
/// The field of view is the angle spanned along the *smaller* image axis (for a square
/// image, both), as in the Cornell box description. Through a plane at distance 1 in front
/// of the pinhole, the image covers `[-tx, tx] × [-ty, ty]` with `min(tx, ty) = tan(fov / 2)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    origin: DVec3,
    right: DVec3,
    up: DVec3,
    forward: DVec3,
    width: u32,
    height: u32,
    /// Half the image extent on the plane at distance 1, along right and up.
    tan_half: [f64; 2],
}

impl Camera {
    /// The camera at `origin` looking at `look_at` with `up` pointing up in the image, a
    /// field of view of `fov_degrees` along the smaller image axis and `width × height`
    /// pixels. Errors if the view direction is zero, `up` is parallel to it, the field of
    /// view is not in (0, 180) degrees or the image is empty.
    pub fn look_at(
        origin: DVec3,
        look_at: DVec3,
        up: DVec3,
        fov_degrees: f64,
        width: u32,
        height: u32,
    ) -> Result<Camera, SceneError> {
        if !(origin.is_finite() && look_at.is_finite() && up.is_finite()) {
            return Err(SceneError(
                "camera: origin, look-at and up must be finite".into(),
            ));
        }
        for (name, p) in [("origin", origin), ("look-at point", look_at), ("up", up)] {
            if p.abs().max_element() > MAX_COORDINATE {
                return Err(SceneError(format!(
                    "camera: {name} [{:e}, {:e}, {:e}] has a coordinate beyond ±{MAX_COORDINATE:e}, \
                     the range the renderer computes in",
                    p.x, p.y, p.z
                )));
            }
        }
        if !(fov_degrees > 0.0 && fov_degrees < 180.0) {
            return Err(SceneError(format!(
                "camera: field of view {fov_degrees} is not in (0, 180) degrees"
            )));
        }
        if width == 0 || height == 0 {
            return Err(SceneError(format!("camera: empty image {width}x{height}")));
        }
        let forward = (look_at - origin).normalize_or_zero();
        if forward == DVec3::ZERO {
            return Err(SceneError(
                "camera: look-at point equals the camera origin".into(),
            ));
        }
        // Right-handed: image-right = forward × up.
        let right = forward.cross(up).normalize_or_zero();
        if right == DVec3::ZERO || forward.cross(up).length() < 1e-9 * up.length() {
            return Err(SceneError(
                "camera: up vector is zero or parallel to the view direction".into(),
            ));
        }
        let up = right.cross(forward);
        let t = (0.5 * fov_degrees.to_radians()).tan();
        let (w, h) = (width as f64, height as f64);
        let small = w.min(h);
        let tan_half = [t * w / small, t * h / small];
        Ok(Camera {
            origin,
            right,
            up,
            forward,
            width,
            height,
            tan_half,
        })
    }

    /// The image width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// The image height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The pinhole's position.
    pub fn origin(&self) -> DVec3 {
        self.origin
    }

    /// The unit view direction (through the image centre).
    pub fn forward(&self) -> DVec3 {
        self.forward
    }

    /// The area of the image on the plane at distance 1 in front of the pinhole.
    pub fn image_plane_area(&self) -> f64 {
        4.0 * self.tan_half[0] * self.tan_half[1]
    }

    // ANCHOR: generate_ray
    /// The ray from the pinhole through image point `(u, v)` (pixel units, `v` down), with
    /// a unit direction.
    pub fn generate_ray(&self, u: f64, v: f64) -> Ray {
        // Image point -> [-1, 1]^2 (y up) -> the plane at distance 1.
        let x = (2.0 * u / self.width as f64 - 1.0) * self.tan_half[0];
        let y = (1.0 - 2.0 * v / self.height as f64) * self.tan_half[1];
        let d = self.forward + x * self.right + y * self.up;
        Ray::new(self.origin, d.normalize())
    }
    // ANCHOR_END: generate_ray

    // ANCHOR: image_point
    /// The image point `(u, v)` that a ray from the pinhole along `direction` passes
    /// through, or `None` if the direction points away from the image or misses it.
    pub fn image_point(&self, direction: DVec3) -> Option<(f64, f64)> {
        let z = direction.dot(self.forward);
        if z.is_nan() || z <= 0.0 {
            return None;
        }
        // Project onto the plane at distance 1, then undo generate_ray's scaling.
        let x = direction.dot(self.right) / z / self.tan_half[0];
        let y = direction.dot(self.up) / z / self.tan_half[1];
        let u = 0.5 * (x + 1.0) * self.width as f64;
        let v = 0.5 * (1.0 - y) * self.height as f64;
        let inside =
            (0.0..=self.width as f64).contains(&u) && (0.0..=self.height as f64).contains(&v);
        inside.then_some((u, v))
    }
    // ANCHOR_END: image_point
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{self, uniform};

    fn cornell(width: u32, height: u32) -> Camera {
        Camera::look_at(
            DVec3::new(0.0, 0.0, 3.9),
            DVec3::ZERO,
            DVec3::Y,
            39.3077,
            width,
            height,
        )
        .unwrap()
    }

    #[test]
    fn image_point_inverts_generate_ray() {
        for (w, h) in [(128, 128), (320, 180), (90, 200)] {
            let cam = cornell(w, h);
            let mut r = rng::stream(3, w as u64);
            for _ in 0..10_000 {
                let (u, v) = (uniform(&mut r) * w as f64, uniform(&mut r) * h as f64);
                let ray = cam.generate_ray(u, v);
                assert!((ray.direction.length() - 1.0).abs() < 1e-12);
                // Any positive multiple of the direction is the same image point.
                let (u2, v2) = cam.image_point(ray.direction * 7.5).unwrap();
                assert!(
                    (u - u2).abs() < 1e-9 && (v - v2).abs() < 1e-9,
                    "{u},{v} -> {u2},{v2}"
                );
            }
        }
    }

    #[test]
    fn orientation_and_field_of_view() {
        let cam = cornell(200, 100);
        // Centre looks forward; image right is +x, image top is +y.
        let c = cam.generate_ray(100.0, 50.0);
        assert!((c.direction - DVec3::NEG_Z).length() < 1e-15);
        assert!(cam.generate_ray(199.0, 50.0).direction.x > 0.0);
        assert!(cam.generate_ray(100.0, 1.0).direction.y > 0.0);
        // The smaller (vertical) axis spans the field of view.
        let top = cam.generate_ray(100.0, 0.0).direction;
        let bottom = cam.generate_ray(100.0, 100.0).direction;
        let angle = top.angle_between(bottom).to_degrees();
        assert!((angle - 39.3077).abs() < 1e-9, "{angle}");
        // Behind and beside the image: no image point.
        assert!(cam.image_point(DVec3::Z).is_none());
        assert!(cam.image_point(DVec3::new(1.0, 0.0, -0.1)).is_none());
    }

    #[test]
    fn bad_cameras_are_errors() {
        let o = DVec3::new(0.0, 0.0, 3.9);
        assert!(Camera::look_at(o, o, DVec3::Y, 40.0, 8, 8).is_err());
        assert!(Camera::look_at(o, DVec3::ZERO, DVec3::Z, 40.0, 8, 8).is_err());
        assert!(Camera::look_at(o, DVec3::ZERO, DVec3::Y, 180.0, 8, 8).is_err());
        assert!(Camera::look_at(o, DVec3::ZERO, DVec3::Y, 40.0, 0, 8).is_err());
        assert!(Camera::look_at(o, DVec3::new(f64::NAN, 0.0, 0.0), DVec3::Y, 40.0, 8, 8).is_err());
    }
}
