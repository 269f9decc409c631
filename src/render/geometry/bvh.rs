//! A bounding volume hierarchy (BVH) over triangles.
//!
//! Testing a ray against every triangle costs time proportional to their number. A BVH
//! groups the triangles into a binary tree of axis-aligned boxes: a ray that misses a box
//! skips everything inside it, so a query costs roughly the logarithm of the count.
//!
//! The tree is built top-down with the *surface area heuristic* (SAH): the chance that a
//! random ray crossing a box also crosses a sub-box is about the ratio of their surface
//! areas, so a split into left and right is scored `A_left N_left + A_right N_right` (the
//! expected number of triangle tests, up to a constant) and the cheapest one wins. Only
//! splits between 16 equal *bins* of centroid position along the widest axis are tried
//! ("binned SAH"), which is nearly as good as trying every split and much faster.
//!
//! Queries walk the tree with an explicit stack (no recursion), visiting the child nearer
//! the ray first so the closest hit found so far prunes the other. [`Bvh::intersect`]
//! finds the closest hit; [`Bvh::occluded`] (for shadow rays) stops at the first.

use glam::DVec3;

use crate::render::geometry::ray::Ray;
use crate::render::geometry::triangle::{ShearedRay, Triangle};

/// An axis-aligned box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// The lower corner.
    pub min: DVec3,
    /// The upper corner.
    pub max: DVec3,
}

impl Aabb {
    /// The empty box (the identity of [`Aabb::union`]).
    pub const EMPTY: Aabb = Aabb {
        min: DVec3::INFINITY,
        max: DVec3::NEG_INFINITY,
    };

    /// The smallest box holding both.
    pub fn union(self, other: Aabb) -> Aabb {
        Aabb {
            min: self.min.min(other.min),
            max: self.max.max(other.max),
        }
    }

    /// The smallest box holding this one and the point `p`.
    pub fn grow(self, p: DVec3) -> Aabb {
        Aabb {
            min: self.min.min(p),
            max: self.max.max(p),
        }
    }

    /// The box around a triangle.
    pub fn of_triangle(t: &Triangle) -> Aabb {
        Aabb::EMPTY.grow(t.p[0]).grow(t.p[1]).grow(t.p[2])
    }

    /// The surface area (zero for an empty box).
    pub fn surface_area(&self) -> f64 {
        let d = (self.max - self.min).max(DVec3::ZERO);
        2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
    }

    /// True if the ray's parameter interval inside the box meets `[0, t_max]`. `inv` is
    /// `1 / direction` per axis and `negative` is 1 on the axes where it is negative
    /// (`-0.0` gives `-∞`, so negative zero counts), which decide per axis which face the
    /// ray enters by and which it leaves by. A zero direction component with the origin
    /// exactly on that face's plane makes `0 · ∞ = NaN`; [`max_skip_nan`] and
    /// [`min_skip_nan`] skip it, so that axis sets no limit (the ray runs inside the closed
    /// slab). The far end is widened by a few rounding errors so a box is never missed by
    /// rounding.
    #[inline]
    fn hit(&self, origin: DVec3, inv: DVec3, negative: [usize; 3], t_max: f64) -> bool {
        // The face entered and the face left on each axis.
        let corner = [self.min, self.max];
        let [nx, ny, nz] = negative;
        let near = (DVec3::new(corner[nx].x, corner[ny].y, corner[nz].z) - origin) * inv;
        let far = (DVec3::new(corner[1 - nx].x, corner[1 - ny].y, corner[1 - nz].z) - origin) * inv;
        let t_near = max_skip_nan(near.z, max_skip_nan(near.y, max_skip_nan(near.x, 0.0)));
        let t_far = min_skip_nan(far.z, min_skip_nan(far.y, min_skip_nan(far.x, t_max)));
        let t_far = t_far * (1.0 + 4.0 * f64::EPSILON);
        t_near <= t_far
    }
}

/// The larger of `x` and `acc`, or `acc` if `x` is NaN (one `maxsd` on x86-64, where
/// `f64::max`, which also skips a NaN `acc`, costs several instructions).
#[inline]
fn max_skip_nan(x: f64, acc: f64) -> f64 {
    if x > acc { x } else { acc }
}

/// The smaller of `x` and `acc`, or `acc` if `x` is NaN.
#[inline]
fn min_skip_nan(x: f64, acc: f64) -> f64 {
    if x < acc { x } else { acc }
}

/// The closest hit of a ray: its parameter, which triangle (an index into
/// [`Bvh::triangles`]) and the barycentric weights of its corners.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// The ray parameter.
    pub t: f64,
    /// Index into [`Bvh::triangles`].
    pub triangle: u32,
    /// Weights of the triangle's corners `p[0]`, `p[1]`, `p[2]`.
    pub barycentric: [f64; 3],
}

/// One node: a box, and either two children (`count == 0`; the first child is the next
/// node, the second is `offset`) or a leaf of `count` triangles from `offset` on.
#[derive(Clone, Copy, Debug)]
struct Node {
    bounds: Aabb,
    offset: u32,
    count: u32,
    axis: u8,
}

/// The hierarchy; it owns the triangles, reordered so each leaf's are contiguous.
#[derive(Clone, Debug)]
pub struct Bvh {
    nodes: Vec<Node>,
    triangles: Vec<Triangle>,
}

const BINS: usize = 16;
const MAX_LEAF: usize = 4;
/// Cost of visiting a node relative to one triangle test.
const TRAVERSAL_COST: f64 = 0.5;
const STACK: usize = 64;

impl Bvh {
    /// Builds the hierarchy over `triangles` (finite corners). An empty list gives a tree
    /// that nothing hits.
    pub fn new(triangles: Vec<Triangle>) -> Bvh {
        let mut bvh = Bvh {
            nodes: Vec::with_capacity(2 * triangles.len()),
            triangles,
        };
        if !bvh.triangles.is_empty() {
            let info: Vec<(Aabb, DVec3)> = bvh
                .triangles
                .iter()
                .map(|t| (Aabb::of_triangle(t), t.centroid()))
                .collect();
            let mut order: Vec<u32> = (0..bvh.triangles.len() as u32).collect();
            bvh.build(&info, &mut order, 0, 0);
            bvh.triangles = order.iter().map(|&i| bvh.triangles[i as usize]).collect();
        }
        bvh
    }

    // ANCHOR: build
    /// Builds the subtree over `order` (indices of triangles; `first` is the position of
    /// `order[0]` in the final list), depth first, and returns its node index.
    fn build(&mut self, info: &[(Aabb, DVec3)], order: &mut [u32], first: usize, depth: usize) {
        let node = self.nodes.len();
        let bounds = order
            .iter()
            .fold(Aabb::EMPTY, |b, &i| b.union(info[i as usize].0));
        let leaf = Node {
            bounds,
            offset: first as u32,
            count: order.len() as u32,
            axis: 0,
        };
        self.nodes.push(leaf);
        let n = order.len();
        // Split along the axis where the centroids spread most.
        let cb = order
            .iter()
            .fold(Aabb::EMPTY, |b, &i| b.grow(info[i as usize].1));
        let extent = cb.max - cb.min;
        let axis = extent.max_position();
        if n <= 1 || extent[axis] <= 0.0 || depth + 1 >= STACK {
            return; // all centroids coincide: nothing to split
        }
        // Count triangles and grow boxes per bin.
        let bin_of = |c: DVec3| {
            let x = (c[axis] - cb.min[axis]) / extent[axis];
            ((x * BINS as f64) as usize).min(BINS - 1)
        };
        let mut bins = [(Aabb::EMPTY, 0usize); BINS];
        for &i in order.iter() {
            let b = &mut bins[bin_of(info[i as usize].1)];
            b.0 = b.0.union(info[i as usize].0);
            b.1 += 1;
        }
        // Sweep from the right to know each suffix's area and count, then from the left.
        let mut right = [(0.0, 0usize); BINS];
        let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
        for k in (1..BINS).rev() {
            acc = acc.union(bins[k].0);
            cnt += bins[k].1;
            right[k] = (acc.surface_area(), cnt);
        }
        let (mut best, mut best_cost) = (0, f64::INFINITY);
        let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
        for k in 0..BINS - 1 {
            acc = acc.union(bins[k].0);
            cnt += bins[k].1;
            let (ra, rc) = right[k + 1];
            if cnt == 0 || rc == 0 {
                continue;
            }
            let cost = acc.surface_area() * cnt as f64 + ra * rc as f64;
            if cost < best_cost {
                (best, best_cost) = (k, cost);
            }
        }
        let split_cost = TRAVERSAL_COST + best_cost / bounds.surface_area().max(f64::MIN_POSITIVE);
        if !best_cost.is_finite() || (n <= MAX_LEAF && split_cost >= n as f64) {
            return; // a leaf is cheaper
        }
        // Partition: bins 0..=best to the left.
        let mut mid = 0;
        for j in 0..n {
            if bin_of(info[order[j] as usize].1) <= best {
                order.swap(j, mid);
                mid += 1;
            }
        }
        let (left, right) = order.split_at_mut(mid);
        self.build(info, left, first, depth + 1);
        let second = self.nodes.len() as u32;
        self.build(info, right, first + mid, depth + 1);
        self.nodes[node].offset = second;
        self.nodes[node].count = 0;
        self.nodes[node].axis = axis as u8;
    }
    // ANCHOR_END: build

    /// The triangles, in the tree's order; [`Hit::triangle`] indexes this.
    pub fn triangles(&self) -> &[Triangle] {
        &self.triangles
    }

    /// The box around everything (`Aabb::EMPTY` for no triangles).
    pub fn bounds(&self) -> Aabb {
        self.nodes.first().map_or(Aabb::EMPTY, |n| n.bounds)
    }

    /// The number of nodes of the tree.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    // ANCHOR: traverse
    /// Walks the tree; `any` stops at the first hit found.
    fn traverse(&self, ray: &Ray, t_max: f64, any: bool) -> Option<Hit> {
        if self.nodes.is_empty() {
            return None;
        }
        let sheared = ShearedRay::new(ray);
        let inv = ray.direction.recip();
        let negative = [inv.x, inv.y, inv.z].map(|v| usize::from(v < 0.0));
        let mut closest: Option<Hit> = None;
        let mut t_max = t_max;
        let mut stack = [0u32; STACK];
        let mut top = 0;
        let mut at = 0usize;
        loop {
            let node = &self.nodes[at];
            if node.bounds.hit(ray.origin, inv, negative, t_max) {
                if node.count > 0 {
                    // A leaf: test its triangles.
                    let start = node.offset as usize;
                    for (k, tri) in self.triangles[start..start + node.count as usize]
                        .iter()
                        .enumerate()
                    {
                        if let Some(h) = tri.intersect(&sheared, t_max) {
                            t_max = h.t;
                            let triangle = (start + k) as u32;
                            closest = Some(Hit {
                                t: h.t,
                                triangle,
                                barycentric: h.barycentric,
                            });
                            if any {
                                return closest;
                            }
                        }
                    }
                } else {
                    // Visit the nearer child first; keep the other for later.
                    let (near, far) = if negative[node.axis as usize] == 1 {
                        (node.offset as usize, at + 1)
                    } else {
                        (at + 1, node.offset as usize)
                    };
                    stack[top] = far as u32;
                    top += 1;
                    at = near;
                    continue;
                }
            }
            if top == 0 {
                return closest;
            }
            top -= 1;
            at = stack[top] as usize;
        }
    }
    // ANCHOR_END: traverse

    /// The closest hit with `0 < t < t_max`, if any.
    pub fn intersect(&self, ray: &Ray, t_max: f64) -> Option<Hit> {
        self.traverse(ray, t_max, false)
    }

    /// True if anything is hit with `0 < t < t_max` (a shadow ray's question).
    pub fn occluded(&self, ray: &Ray, t_max: f64) -> bool {
        self.traverse(ray, t_max, true).is_some()
    }
}

/// The closest hit by testing every triangle: the reference the BVH is checked against.
pub fn brute_force_intersect(triangles: &[Triangle], ray: &Ray, t_max: f64) -> Option<Hit> {
    let sheared = ShearedRay::new(ray);
    let mut closest = None;
    let mut t_max = t_max;
    for (i, tri) in triangles.iter().enumerate() {
        if let Some(h) = tri.intersect(&sheared, t_max) {
            t_max = h.t;
            closest = Some(Hit {
                t: h.t,
                triangle: i as u32,
                barycentric: h.barycentric,
            });
        }
    }
    closest
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{self, uniform};

    fn random_point(r: &mut rng::Rng, scale: f64) -> DVec3 {
        DVec3::new(uniform(r) - 0.5, uniform(r) - 0.5, uniform(r) - 0.5) * scale
    }

    fn soup(n: usize, seed: u64) -> Vec<Triangle> {
        let mut r = rng::stream(seed, 0);
        (0..n)
            .map(|_| {
                let c = random_point(&mut r, 10.0);
                Triangle::new(
                    c + random_point(&mut r, 1.0),
                    c + random_point(&mut r, 1.0),
                    c + random_point(&mut r, 1.0),
                    0,
                )
            })
            .collect()
    }

    #[test]
    fn closest_hit_and_occlusion_match_brute_force_on_a_triangle_soup() {
        let tris = soup(2000, 1);
        let bvh = Bvh::new(tris);
        assert!(
            bvh.node_count() > 100,
            "the tree was not split: {}",
            bvh.node_count()
        );
        let mut r = rng::stream(1, 1);
        let mut hits = 0;
        for _ in 0..5000 {
            let ray = Ray::new(random_point(&mut r, 14.0), random_point(&mut r, 1.0));
            let t_max = if uniform(&mut r) < 0.5 {
                f64::INFINITY
            } else {
                5.0 * uniform(&mut r)
            };
            let a = bvh.intersect(&ray, t_max);
            let b = brute_force_intersect(bvh.triangles(), &ray, t_max);
            assert_eq!(a.map(|h| h.t), b.map(|h| h.t));
            assert_eq!(bvh.occluded(&ray, t_max), b.is_some());
            hits += b.is_some() as usize;
        }
        assert!(
            hits > 500 && hits < 4500,
            "test rays too easy or too hard: {hits} hits"
        );
    }

    #[test]
    fn empty_and_single_triangle_trees() {
        let ray = Ray::new(DVec3::new(0.1, 0.1, 1.0), DVec3::NEG_Z);
        assert!(Bvh::new(vec![]).intersect(&ray, f64::INFINITY).is_none());
        let one = Bvh::new(vec![Triangle::new(DVec3::ZERO, DVec3::X, DVec3::Y, 3)]);
        let h = one.intersect(&ray, f64::INFINITY).unwrap();
        assert_eq!((h.t, h.triangle), (1.0, 0));
        assert_eq!(one.triangles()[0].material, 3);
    }

    #[test]
    fn many_identical_triangles_make_a_leaf_not_a_crash() {
        let t = Triangle::new(DVec3::ZERO, DVec3::X, DVec3::Y, 0);
        let bvh = Bvh::new(vec![t; 100]);
        assert_eq!(bvh.node_count(), 1);
        let ray = Ray::new(DVec3::new(0.2, 0.2, -1.0), DVec3::Z);
        assert_eq!(bvh.intersect(&ray, f64::INFINITY).map(|h| h.t), Some(1.0));
    }

    #[test]
    fn axis_parallel_rays_on_box_faces_are_not_lost() {
        // A unit square in the plane x = 0 and rays running inside that plane's box slab
        // (direction components exactly zero, origins on the box boundary).
        let tris = vec![
            Triangle::new(
                DVec3::new(0.0, 0.0, 0.0),
                DVec3::new(0.0, 1.0, 0.0),
                DVec3::new(0.0, 1.0, 1.0),
                0,
            ),
            Triangle::new(
                DVec3::new(0.0, 0.0, 0.0),
                DVec3::new(0.0, 1.0, 1.0),
                DVec3::new(0.0, 0.0, 1.0),
                0,
            ),
        ];
        let bvh = Bvh::new(tris);
        let ray = Ray::new(DVec3::new(-1.0, 0.0, 0.5), DVec3::X);
        assert_eq!(bvh.intersect(&ray, f64::INFINITY).map(|h| h.t), Some(1.0));
        assert_eq!(
            brute_force_intersect(bvh.triangles(), &ray, f64::INFINITY).map(|h| h.t),
            Some(1.0)
        );
        // A negative zero and subnormal components (1 / d = ±∞) on the same boundary, and
        // rays along the other face of the box's y slab (origin on its upper plane).
        for dy in [-0.0, 1e-310, -1e-310] {
            let ray = Ray::new(DVec3::new(-1.0, 0.0, 0.5), DVec3::new(1.0, dy, 0.0));
            assert_eq!(
                bvh.intersect(&ray, f64::INFINITY).map(|h| h.t),
                brute_force_intersect(bvh.triangles(), &ray, f64::INFINITY).map(|h| h.t),
                "direction y = {dy:e}"
            );
            // Below y = 0 at x = 0 (off the square) only for the negative subnormal.
            let hits = bvh.intersect(&ray, f64::INFINITY).is_some();
            assert_eq!(hits, dy >= 0.0, "dy = {dy:e}");
        }
        for dy in [0.0, -0.0] {
            let ray = Ray::new(DVec3::new(-1.0, 1.0, 0.5), DVec3::new(1.0, dy, 0.0));
            assert!(
                bvh.intersect(&ray, f64::INFINITY).is_some(),
                "top, dy = {dy:e}"
            );
        }
    }
}
