//! Triangles, every surface of an OBJ scene, and the watertight ray–triangle test of Woop,
//! Benthin and Wald (2013) ([`ShearedRay`], [`Triangle::intersect`]). A triangle whose
//! corners (nearly) coincide or lie on one line is dropped when a scene is loaded
//! ([`Triangle::is_degenerate`]). Book: chapter 5, *The three factors of our scenes*.

use glam::DVec3;

use crate::render::geometry::ray::Ray;

/// A triangle with the index of its material in the scene's material list.
///
/// Its *winding* (the order of its three corners) fixes its front side: the geometric normal
/// is `(p1 - p0) × (p2 - p0)`, normalised, and a one-sided area light emits only to that side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle {
    /// The corners, in winding order (read them; a triangle with other corners is made by
    /// [`Triangle::new`], which computes its normal).
    pub p: [DVec3; 3],
    /// Index into the scene's materials.
    pub material: u32,
    /// The unit front normal (zero for a degenerate triangle), computed once: every hit
    /// and every point drawn on a light asks for it.
    n: DVec3,
}

/// A ray prepared for the watertight test: the axis permutation and shear that take its
/// direction to +z. Computed once per ray, used for every triangle it meets.
///
/// With the ray moved to the origin and sheared to run along +z, the three signed edge
/// functions of the projected triangle decide inside/outside. Two triangles sharing an edge
/// compute that edge's function from the same numbers with opposite signs, so a ray exactly
/// through the edge cannot slip between them (a gap a light path could leak through);
/// Möller–Trumbore, with its per-triangle edge vectors, gives no such guarantee.
#[derive(Clone, Copy, Debug)]
pub struct ShearedRay {
    origin: DVec3,
    /// The axis along which the direction is largest: it becomes z, and the next two in
    /// cyclic order become x and y.
    kz: usize,
    /// The shear: `x' = a_kx - s_x a_kz`, `y' = a_ky - s_y a_kz`, `z' = s_z a_kz`.
    shear: DVec3,
}

impl ShearedRay {
    // ANCHOR: shear
    /// Prepares `ray` (a non-zero, finite direction) for [`Triangle::intersect`].
    pub fn new(ray: &Ray) -> ShearedRay {
        let d = ray.direction;
        // The axis along which the direction is largest becomes z. (For a negative z
        // the projected triangle is mirrored: every edge function changes sign, which
        // the test accepts, and their ratios, the hit, do not change.)
        let kz = d.abs().max_position();
        let (kx, ky) = ((kz + 1) % 3, (kz + 2) % 3);
        ShearedRay {
            origin: ray.origin,
            kz,
            shear: DVec3::new(d[kx] / d[kz], d[ky] / d[kz], 1.0 / d[kz]),
        }
    }
    // ANCHOR_END: shear

    /// The axis that becomes z (0, 1 or 2): [`Triangle::intersect_along`]'s `KZ`.
    pub fn axis(&self) -> usize {
        self.kz
    }
}

/// Where a ray meets a triangle: the ray parameter and the barycentric weights of the
/// three corners (they sum to one).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    /// The ray parameter of the hit.
    pub t: f64,
    /// Weights of `p[0]`, `p[1]`, `p[2]`.
    pub barycentric: [f64; 3],
}

/// How thin a triangle may be before it counts as degenerate: twice its area over its
/// longest edge squared (about its smallest height over its longest edge).
pub const DEGENERATE_RATIO: f64 = 1e-8;

impl Triangle {
    /// The triangle with corners `p0, p1, p2` (in winding order) and material `material`.
    pub fn new(p0: DVec3, p1: DVec3, p2: DVec3, material: u32) -> Triangle {
        let n = (p1 - p0).cross(p2 - p0).normalize_or_zero();
        Triangle {
            p: [p0, p1, p2],
            material,
            n,
        }
    }

    /// `(p1 - p0) × (p2 - p0)`: along the front normal, with length twice the area.
    pub fn cross(&self) -> DVec3 {
        (self.p[1] - self.p[0]).cross(self.p[2] - self.p[0])
    }

    /// The unit geometric normal on the front side (fixed by the winding).
    pub fn normal(&self) -> DVec3 {
        self.n
    }

    /// The area.
    pub fn area(&self) -> f64 {
        0.5 * self.cross().length()
    }

    /// The centroid.
    pub fn centroid(&self) -> DVec3 {
        (self.p[0] + self.p[1] + self.p[2]) / 3.0
    }

    /// The point with barycentric weights `b`.
    pub fn point(&self, b: [f64; 3]) -> DVec3 {
        b[0] * self.p[0] + b[1] * self.p[1] + b[2] * self.p[2]
    }

    /// True if the triangle is too thin to have a reliable normal: zero area, corners a
    /// hair apart next to a long edge, or corners on one line (see [`DEGENERATE_RATIO`]).
    pub fn is_degenerate(&self) -> bool {
        let longest = (self.p[1] - self.p[0])
            .length_squared()
            .max((self.p[2] - self.p[1]).length_squared())
            .max((self.p[0] - self.p[2]).length_squared());
        self.cross().length() <= DEGENERATE_RATIO * longest
    }

    // ANCHOR: intersect
    /// The hit of `ray` (prepared by [`ShearedRay::new`]) with this triangle, from either
    /// side, with `0 < t < t_max`; `None` if it misses.
    pub fn intersect(&self, ray: &ShearedRay, t_max: f64) -> Option<TriangleHit> {
        match ray.kz {
            0 => self.intersect_along::<0>(ray, t_max),
            1 => self.intersect_along::<1>(ray, t_max),
            _ => self.intersect_along::<2>(ray, t_max),
        }
    }

    /// [`Triangle::intersect`] for a ray whose axis [`ShearedRay::axis`] is `KZ`: the
    /// permutation is fixed at compile time, so a caller testing many triangles against
    /// one ray picks it once.
    #[inline(always)]
    pub fn intersect_along<const KZ: usize>(
        &self,
        ray: &ShearedRay,
        t_max: f64,
    ) -> Option<TriangleHit> {
        debug_assert_eq!(ray.kz, KZ);
        let (kx, ky) = ((KZ + 1) % 3, (KZ + 2) % 3);
        let s = ray.shear;
        // The corners relative to the ray origin, permuted and sheared so the ray runs
        // along +z (x and y now; z only for a hit).
        let rel = self.p.map(|p| (p - ray.origin).to_array());
        let [a, b, c] = rel.map(|r| (r[kx] - s.x * r[KZ], r[ky] - s.y * r[KZ]));
        // Signed edge functions: twice the areas of the sub-triangles seen by the ray.
        let u = c.0 * b.1 - c.1 * b.0;
        let v = a.0 * c.1 - a.1 * c.0;
        let w = b.0 * a.1 - b.1 * a.0;
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return None;
        }
        let det = u + v + w;
        if det == 0.0 {
            return None;
        }
        // The hit distance, interpolated from the corners' sheared z.
        let [az, bz, cz] = rel.map(|r| s.z * r[KZ]);
        let t = (u * az + v * bz + w * cz) / det;
        if !(t > 0.0 && t < t_max) {
            return None;
        }
        Some(TriangleHit {
            t,
            barycentric: [u / det, v / det, w / det],
        })
    }
    // ANCHOR_END: intersect
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{self, uniform};

    fn tri(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> Triangle {
        Triangle::new(a.into(), b.into(), c.into(), 0)
    }

    #[test]
    fn hit_point_and_barycentrics_agree() {
        let t = tri([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        let ray = Ray::new(DVec3::new(0.2, 0.3, 2.0), DVec3::new(0.0, 0.0, -1.0));
        let h = t.intersect(&ShearedRay::new(&ray), f64::INFINITY).unwrap();
        assert!((h.t - 2.0).abs() < 1e-15);
        let p = t.point(h.barycentric);
        assert!((p - DVec3::new(0.2, 0.3, 0.0)).length() < 1e-15);
        // Too far, behind, beside
        assert!(t.intersect(&ShearedRay::new(&ray), 1.5).is_none());
        let back = Ray::new(ray.origin, -ray.direction);
        assert!(
            t.intersect(&ShearedRay::new(&back), f64::INFINITY)
                .is_none()
        );
        let beside = Ray::new(DVec3::new(0.6, 0.6, 2.0), ray.direction);
        assert!(
            t.intersect(&ShearedRay::new(&beside), f64::INFINITY)
                .is_none()
        );
        assert_eq!(t.normal(), DVec3::Z);
        assert_eq!(t.area(), 0.5);
    }

    #[test]
    fn rays_through_shared_edges_and_a_shared_corner_never_slip_through() {
        // A tilted quad cut into four triangles around an inner point q: the four edges
        // from q to the corners, and q itself, are shared. Rays from random origins on
        // both sides aimed exactly at points of those edges (and at q) must hit one of
        // the triangles.
        let p = [
            DVec3::new(-1.0, -0.9, 0.13),
            DVec3::new(1.1, -1.0, -0.21),
            DVec3::new(0.9, 1.05, 0.37),
            DVec3::new(-1.0, 1.0, -0.05),
        ];
        let q = DVec3::new(0.07, 0.03, 0.011);
        let tris: Vec<Triangle> = (0..4)
            .map(|k| Triangle::new(q, p[k], p[(k + 1) % 4], 0))
            .collect();
        let mut r = rng::stream(5, 0);
        let mut misses = 0;
        for i in 0..40_000 {
            let s = if i % 50 == 0 { 0.0 } else { uniform(&mut r) };
            let target = q + s * (p[i % 4] - q);
            let o = DVec3::new(
                4.0 * uniform(&mut r) - 2.0,
                4.0 * uniform(&mut r) - 2.0,
                if i % 2 == 0 { 3.0 } else { -3.0 },
            );
            let sr = ShearedRay::new(&Ray::new(o, target - o));
            if tris
                .iter()
                .all(|t| t.intersect(&sr, f64::INFINITY).is_none())
            {
                misses += 1;
            }
        }
        assert_eq!(misses, 0);
    }

    #[test]
    fn a_hit_is_the_same_from_either_sense_along_every_axis() {
        // A ray and its reverse through the same point of the triangle: for the negative
        // sense the projected triangle is mirrored (every edge function changes sign),
        // which must not move the hit; each axis in turn is the largest direction
        // component. The stored normal is the winding normal.
        let t = tri([0.3, -0.2, 0.1], [1.1, 0.4, -0.3], [-0.2, 0.9, 0.5]);
        assert_eq!(t.normal(), t.cross().normalize());
        let mut r = rng::stream(9, 0);
        for i in 0..3000 {
            let (a, b) = (uniform(&mut r), uniform(&mut r));
            let (a, b) = if a + b > 1.0 {
                (1.0 - a, 1.0 - b)
            } else {
                (a, b)
            };
            let target = t.point([1.0 - a - b, a, b]);
            let mut d = DVec3::new(
                uniform(&mut r) - 0.5,
                uniform(&mut r) - 0.5,
                uniform(&mut r) - 0.5,
            );
            d[i % 3] = 2.0;
            let forward = Ray::new(target - 3.0 * d, d);
            let backward = Ray::new(target + 3.0 * d, -d);
            let f = t
                .intersect(&ShearedRay::new(&forward), f64::INFINITY)
                .unwrap();
            let g = t
                .intersect(&ShearedRay::new(&backward), f64::INFINITY)
                .unwrap();
            assert_eq!(ShearedRay::new(&forward).axis(), i % 3);
            assert!((f.t - 3.0).abs() < 1e-12 && (g.t - 3.0).abs() < 1e-12);
            // Rounding errors grow as the ray grazes the plane.
            let tolerance = 1e-14 / d.normalize().dot(t.normal()).abs();
            for k in 0..3 {
                let e = (f.barycentric[k] - g.barycentric[k]).abs();
                assert!(e < tolerance, "ray {i}: {e:e}");
            }
            assert!((t.point(f.barycentric) - target).length() < tolerance);
        }
    }

    #[test]
    fn thin_triangles_are_degenerate_and_fair_ones_are_not() {
        let sliver = tri([0.0, 0.0, 0.0], [1e-9, 0.0, 0.0], [0.3, 1.0, 0.0]);
        assert!(sliver.is_degenerate());
        let collinear = tri([0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [2.0, 2.0, 2.0]);
        assert!(collinear.is_degenerate());
        let point = tri([1.0, 2.0, 3.0], [1.0, 2.0, 3.0], [1.0, 2.0, 3.0]);
        assert!(point.is_degenerate());
        let thin_but_fine = tri([0.0, 0.0, 0.0], [1e-6, 0.0, 0.0], [0.0, 1.0, 0.0]);
        assert!(!thin_but_fine.is_degenerate());
        let small_but_fine = tri([0.0, 0.0, 0.0], [1e-7, 0.0, 0.0], [0.0, 1e-7, 0.0]);
        assert!(!small_but_fine.is_degenerate());
    }
}
