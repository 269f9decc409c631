//! Rays.
//!
//! A ray is a half-line: every point `origin + t * direction` with `t > 0`. The renderer of
//! chapter 5 shoots them from the camera, from surfaces (bounces) and towards lights (shadow
//! rays). A ray leaving a surface must not hit that same surface again at `t ≈ 0` because of
//! rounding; [`offset_origin`] moves its origin a tiny, scale-aware step off the surface, to
//! the side the ray is going.

use glam::DVec3;

/// The largest coordinate (in absolute value) of a point in a scene: far enough from the
/// largest `f64` that the renderer's products of coordinates (areas, squared distances,
/// the intersection test's determinants) stay finite.
pub const MAX_COORDINATE: f64 = 1e30;

/// A ray `origin + t * direction`, `t > 0`. The direction need not be unit length, but the
/// constructors used by the renderer give unit directions, so `t` is a distance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Where the ray starts.
    pub origin: DVec3,
    /// Where it goes.
    pub direction: DVec3,
}

impl Ray {
    /// The ray from `origin` along `direction`.
    pub fn new(origin: DVec3, direction: DVec3) -> Ray {
        Ray { origin, direction }
    }

    /// The point at parameter `t`.
    pub fn at(&self, t: f64) -> DVec3 {
        self.origin + t * self.direction
    }
}

// ANCHOR: offset_origin
/// How far from a surface a ray leaving the point `p` on it starts ([`offset_origin`]):
/// points closer than this to a surface are taken to be on it. The step grows with the size
/// of the coordinates, since rounding error does.
pub fn surface_offset(p: DVec3) -> f64 {
    1e-9 * (1.0 + p.abs().max_element())
}

/// A point next to the surface point `p` (geometric normal `n`), on the side `direction`
/// leaves to, so that a ray started there does not hit the surface it starts on.
pub fn offset_origin(p: DVec3, n: DVec3, direction: DVec3) -> DVec3 {
    let step = n * surface_offset(p);
    if n.dot(direction) >= 0.0 {
        p + step
    } else {
        p - step
    }
}
// ANCHOR_END: offset_origin

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offset_moves_to_the_side_of_the_direction() {
        let p = DVec3::new(3.0, -1.0, 0.5);
        let n = DVec3::Y;
        let up = offset_origin(p, n, DVec3::new(0.3, 1.0, 0.0));
        let down = offset_origin(p, n, DVec3::new(0.3, -1.0, 0.0));
        assert!(up.y > p.y && down.y < p.y);
        assert!((up - p).length() < 1e-8);
        assert_eq!(Ray::new(p, n).at(2.0), DVec3::new(3.0, 1.0, 0.5));
    }
}
