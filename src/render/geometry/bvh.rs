//! A bounding volume hierarchy (BVH) over triangles: a tree of boxes, so that a ray that
//! misses a box skips every triangle inside it and a query costs about the logarithm of
//! the triangle count. It is built as a binary tree by the binned surface area heuristic,
//! then collapsed to four children per node, whose boxes are stored in single precision
//! (rounded outwards) and tested against a ray four at a time by a conservative test, so
//! the exact, watertight triangle test alone decides every hit (chapter 5, "The
//! renderer"). [`Bvh::intersect`] finds the closest hit, [`Bvh::occluded`] any hit.

use glam::DVec3;

use crate::render::geometry::ray::Ray;
use crate::render::geometry::triangle::{ShearedRay, Triangle, TriangleHit};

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
    #[inline(always)]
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

/// Children per node of the collapsed tree.
const WIDTH: usize = 4;

/// One node of the binary tree being built: a box, and either two children (`count == 0`;
/// the first child is the next node, the second is `offset`) or a leaf of `count`
/// triangles from `offset` on. Splits are scored by the surface area heuristic: a random
/// ray crossing a box crosses a sub-box with a chance about the ratio of their areas, so
/// a split costs `A_left N_left + A_right N_right` expected triangle tests (up to a
/// constant); only the borders of 16 equal bins of centroid position along the widest
/// axis are tried.
#[derive(Clone, Copy, Debug)]
struct BinaryNode {
    bounds: Aabb,
    offset: u32,
    count: u32,
}

/// One node of the collapsed tree: four children's boxes in single precision, rounded
/// outwards, as `bounds[3 * side + axis][child]` (side 0 the lower corners, 1 the upper), and
/// for each child a reference: an inner node's index, or [`LEAF`] plus the index of a
/// leaf in [`Bvh::leaves`]. An unused slot holds the empty box and the empty leaf.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct Node {
    bounds: [[f32; WIDTH]; 6],
    child: [u32; WIDTH],
}

/// A leaf: its triangles `start..start + count` and their box in double precision. Single
/// precision cannot tell a ray's origin, a tiny step off a surface, from that surface's
/// box, nor a shadow ray's end, stopped just short of a light, from the light's box; in
/// those two cases the exact box is tested before the triangles, and culls both leaves
/// for the cost of one box.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Leaf {
    bounds: Aabb,
    start: u32,
    count: u32,
}

/// The bit that marks a child reference as a leaf.
const LEAF: u32 = 1 << 31;

impl Node {
    /// A node whose four slots are unused.
    const UNUSED: Node = Node {
        bounds: [
            [f32::INFINITY; WIDTH],
            [f32::INFINITY; WIDTH],
            [f32::INFINITY; WIDTH],
            [f32::NEG_INFINITY; WIDTH],
            [f32::NEG_INFINITY; WIDTH],
            [f32::NEG_INFINITY; WIDTH],
        ],
        child: [LEAF; WIDTH],
    };
}

/// The largest f32 at most `x`.
fn round_down(x: f64) -> f32 {
    let y = x as f32;
    if f64::from(y) > x { y.next_down() } else { y }
}

/// The smallest f32 at least `x`.
fn round_up(x: f64) -> f32 {
    let y = x as f32;
    if f64::from(y) < x { y.next_up() } else { y }
}

/// A ray prepared for the four-box test: per axis `1 / direction` in single precision,
/// which face is entered first and which left (`near` and `far`, rows of
/// [`Node::bounds`]: the upper face is entered where the direction is negative, `-0.0`
/// included), and the origin moved at least one unit in the last place past the exact one
/// on each side: `origin[0]` towards the entry faces (so every entry parameter computed
/// from it is at most the exact one's rounding), `origin[1]` away from the exit faces.
#[derive(Clone, Copy, Debug)]
struct BoxRay {
    origin: [[f32; 3]; 2],
    inv: [f32; 3],
    near: [usize; 3],
    far: [usize; 3],
}

/// How much the exit parameter of a box is widened: four roundings (the reciprocal of the
/// direction, its conversion, the subtraction, the product) make each computed parameter
/// off by a factor within `(1 ± 2^-24)^4`, so entry and exit can swap only within a factor
/// of about `1 + 2^-21`; this is eight times that, and exactly representable.
const WIDEN: f32 = 1.0 + 8.0 * f32::EPSILON;

/// Four numbers, one per child; the helpers below are written lane by lane without
/// branches so that the compiler turns each into one vector instruction.
type Lanes = [f32; WIDTH];

/// Per lane the larger of `x` and `acc`, or `acc` where `x` is NaN.
#[inline(always)]
fn max_lanes(x: Lanes, acc: Lanes) -> Lanes {
    std::array::from_fn(|i| if x[i] > acc[i] { x[i] } else { acc[i] })
}

/// Per lane the smaller of `x` and `acc`, or `acc` where `x` is NaN.
#[inline(always)]
fn min_lanes(x: Lanes, acc: Lanes) -> Lanes {
    std::array::from_fn(|i| if x[i] < acc[i] { x[i] } else { acc[i] })
}

/// Per lane the ray parameter `(plane - origin) · inv` of one axis.
#[inline(always)]
fn slab_lanes(plane: Lanes, origin: f32, inv: f32) -> Lanes {
    std::array::from_fn(|i| (plane[i] - origin) * inv)
}

impl BoxRay {
    /// `inv` is `1 / ray.direction` in double precision.
    fn new(ray: &Ray, inv: DVec3) -> BoxRay {
        let mut r = BoxRay {
            origin: [[0.0; 3]; 2],
            inv: [0.0; 3],
            near: [0; 3],
            far: [0; 3],
        };
        for a in 0..3 {
            // The sign is kept: -0.0 and -1e-310 give -∞.
            r.inv[a] = inv[a] as f32;
            let negative = r.inv[a] < 0.0;
            let side = usize::from(negative);
            (r.near[a], r.far[a]) = (3 * side + a, 3 * (1 - side) + a);
            // |o| ε is at least o's unit in the last place (and the smallest normal
            // number covers zero and subnormals); rounding to nearest keeps the order.
            let o = ray.origin[a] as f32;
            let step = o.abs() * f32::EPSILON + f32::MIN_POSITIVE;
            let (below, above) = (o - step, o + step);
            // Entry parameters shrink and exit parameters grow.
            r.origin[0][a] = if negative { below } else { above };
            r.origin[1][a] = if negative { above } else { below };
        }
        r
    }

    /// The entry parameters of the four boxes of `node`, and a mask with bit `i` set if
    /// the ray meets box `i` within `[0, t_max]`. A NaN (a zero direction component with
    /// the shifted origin exactly on a face) sets no limit on that axis.
    #[inline(always)]
    fn hit(&self, node: &Node, t_max: f32) -> (Lanes, u32) {
        let mut t_near = [0.0f32; WIDTH];
        let mut t_far = [t_max; WIDTH];
        for a in 0..3 {
            let near = node.bounds[self.near[a]];
            let far = node.bounds[self.far[a]];
            t_near = max_lanes(slab_lanes(near, self.origin[0][a], self.inv[a]), t_near);
            t_far = min_lanes(slab_lanes(far, self.origin[1][a], self.inv[a]), t_far);
        }
        let mut mask = 0;
        for i in 0..WIDTH {
            mask |= u32::from(t_near[i] <= t_far[i] * WIDEN) << i;
        }
        (t_near, mask)
    }
}

/// The hierarchy; it owns the triangles, reordered so each leaf's are contiguous.
#[derive(Clone, Debug)]
pub struct Bvh {
    nodes: Vec<Node>,
    /// The leaves; leaf 0 is the empty leaf of unused slots.
    leaves: Vec<Leaf>,
    triangles: Vec<Triangle>,
    bounds: Aabb,
    /// The number of levels of nodes (0 for an empty tree).
    depth: usize,
}

const BINS: usize = 16;
const MAX_LEAF: usize = 4;
/// Cost of visiting a node relative to one triangle test.
const TRAVERSAL_COST: f64 = 0.5;
/// The binary tree's largest depth (deeper, a node is a leaf however many triangles it
/// holds); the collapsed tree is no deeper.
const MAX_DEPTH: usize = 64;
/// Entries a query's stack holds at most: each node visited replaces its entry by at most
/// four.
const STACK: usize = 3 * MAX_DEPTH + 1;

impl Bvh {
    /// Builds the hierarchy over `triangles` (finite corners, fewer than 2^31). An empty
    /// list gives a tree that nothing hits.
    pub fn new(triangles: Vec<Triangle>) -> Bvh {
        assert!(
            triangles.len() < LEAF as usize,
            "a BVH holds fewer than 2^31 triangles"
        );
        let mut bvh = Bvh {
            nodes: Vec::new(),
            leaves: vec![Leaf {
                bounds: Aabb::EMPTY,
                start: 0,
                count: 0,
            }],
            triangles,
            bounds: Aabb::EMPTY,
            depth: 0,
        };
        if !bvh.triangles.is_empty() {
            let info: Vec<(Aabb, DVec3)> = bvh
                .triangles
                .iter()
                .map(|t| (Aabb::of_triangle(t), t.centroid()))
                .collect();
            let mut order: Vec<u32> = (0..bvh.triangles.len() as u32).collect();
            let mut binary = Vec::with_capacity(2 * bvh.triangles.len());
            build(&mut binary, &info, &mut order, 0, 0);
            bvh.triangles = order.iter().map(|&i| bvh.triangles[i as usize]).collect();
            bvh.bounds = binary[0].bounds;
            bvh.depth = bvh.collapse(&binary, 0).1;
        }
        bvh
    }

    /// Appends the collapsed node standing for binary node `root` (and, depth first, the
    /// nodes below it) and returns its index and the number of levels from it down.
    fn collapse(&mut self, binary: &[BinaryNode], root: usize) -> (u32, usize) {
        let index = self.nodes.len();
        self.nodes.push(Node::UNUSED);
        let is_inner = |b: usize| binary[b].count == 0;
        let children = |b: usize| [b + 1, binary[b].offset as usize];
        // Open the largest inner child until there are four.
        let mut slots: Vec<usize> = if is_inner(root) {
            children(root).to_vec()
        } else {
            vec![root]
        };
        while slots.len() < WIDTH {
            let Some(k) = (0..slots.len())
                .filter(|&k| is_inner(slots[k]))
                .max_by(|&a, &b| {
                    let area = |k: usize| binary[slots[k]].bounds.surface_area();
                    area(a).total_cmp(&area(b))
                })
            else {
                break;
            };
            let opened = slots.remove(k);
            slots.extend(children(opened));
        }
        let mut depth = 1;
        for (slot, &b) in slots.iter().enumerate() {
            let bounds = binary[b].bounds;
            let child = if is_inner(b) {
                let (child, below) = self.collapse(binary, b);
                depth = depth.max(below + 1);
                child
            } else {
                self.leaves.push(Leaf {
                    bounds,
                    start: binary[b].offset,
                    count: binary[b].count,
                });
                LEAF | (self.leaves.len() - 1) as u32
            };
            let node = &mut self.nodes[index];
            node.child[slot] = child;
            for a in 0..3 {
                // One more unit in the last place outwards: a margin far above the
                // double-precision rounding of the triangle test.
                node.bounds[a][slot] = round_down(bounds.min[a]).next_down();
                node.bounds[3 + a][slot] = round_up(bounds.max[a]).next_up();
            }
        }
        (index as u32, depth)
    }

    /// The triangles, in the tree's order; [`Hit::triangle`] indexes this.
    pub fn triangles(&self) -> &[Triangle] {
        &self.triangles
    }

    /// The box around everything (`Aabb::EMPTY` for no triangles), in double precision.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// The number of nodes of the (four-wide) tree.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    // ANCHOR: traverse
    /// Walks the tree with an explicit stack: at a node all four boxes are tested and the
    /// children hit are kept nearest on top, so the closest hit found so far prunes the
    /// others (a kept child whose entry lies beyond it is skipped). `ANY` stops at the
    /// first hit. The stack is an array as small as the tree's depth allows, a power of
    /// two (it is cleared on every call: up to ten levels, 32 entries of 8 bytes, by a few
    /// vector stores in place, where a larger one costs a call to `memset`).
    fn traverse<const ANY: bool>(&self, ray: &Ray, t_max: f64) -> Option<Hit> {
        match self.depth {
            0 => None,
            1..=4 => self.walk::<ANY, 16>(ray, t_max),
            5..=10 => self.walk::<ANY, 32>(ray, t_max),
            11..=20 => self.walk::<ANY, 64>(ray, t_max),
            _ => self.walk::<ANY, { STACK.next_power_of_two() }>(ray, t_max),
        }
    }

    /// [`Bvh::traverse`] with a stack of `N` entries, a power of two at least `3 d + 1`
    /// for a tree of depth `d`: each inner node visited replaces its entry by at most
    /// four, so the stack never holds more, and its positions are taken modulo `N` (a
    /// mask, where an index checked against the length costs a compare and a branch).
    fn walk<const ANY: bool, const N: usize>(&self, ray: &Ray, t_max: f64) -> Option<Hit> {
        const { assert!(N.is_power_of_two()) };
        let pos = |k: usize| k & (N - 1);
        let sheared = ShearedRay::new(ray);
        let inv = ray.direction.recip();
        let box_ray = BoxRay::new(ray, inv);
        let negative = [inv.x, inv.y, inv.z].map(|v| usize::from(v < 0.0));
        let mut closest: Option<Hit> = None;
        let mut t_max = t_max;
        // The boxes' bound on the ray parameter (rounded up), and the widened one that
        // decides whether a kept child is still worth visiting.
        let mut box_t_max = round_up(t_max);
        let mut limit = box_t_max * WIDEN;
        // Kept children: entry parameter and reference; the root first.
        let mut stack = [(0.0f32, 0u32); N];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let (t, at) = stack[pos(top)];
            if t > limit {
                continue; // beyond the closest hit found since it was kept
            }
            if at & LEAF == 0 {
                // An inner node: test its four boxes and keep the children hit, the
                // nearest on top.
                let node = &self.nodes[at as usize];
                let (entry, mut mask) = box_ray.hit(node, box_t_max);
                let base = top;
                while mask != 0 {
                    let i = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    let kept = (entry[i], node.child[i]);
                    let mut k = top;
                    // Any hit will do: no order is worth its cost.
                    while !ANY && k > base && stack[pos(k - 1)].0 < kept.0 {
                        stack[pos(k)] = stack[pos(k - 1)];
                        k -= 1;
                    }
                    stack[pos(k)] = kept;
                    top += 1;
                }
            } else {
                // A leaf: its exact box where single precision cannot tell (the ray starts
                // inside the rounded box, or enters it about where it ends), then its
                // triangles.
                let leaf = &self.leaves[(at & !LEAF) as usize];
                let coarse = t <= 0.0 || t * WIDEN >= box_t_max;
                if coarse && !leaf.bounds.hit(ray.origin, inv, negative, t_max) {
                    continue;
                }
                let start = leaf.start as usize;
                let triangles = &self.triangles[start..start + leaf.count as usize];
                let found = match sheared.axis() {
                    0 => closest_in::<ANY, 0>(triangles, &sheared, t_max),
                    1 => closest_in::<ANY, 1>(triangles, &sheared, t_max),
                    _ => closest_in::<ANY, 2>(triangles, &sheared, t_max),
                };
                if let Some((k, h)) = found {
                    t_max = h.t;
                    box_t_max = round_up(t_max);
                    limit = box_t_max * WIDEN;
                    closest = Some(Hit {
                        t: h.t,
                        triangle: (start + k) as u32,
                        barycentric: h.barycentric,
                    });
                    if ANY {
                        return closest;
                    }
                }
            }
        }
        closest
    }
    // ANCHOR_END: traverse

    /// The closest hit with `0 < t < t_max`, if any.
    pub fn intersect(&self, ray: &Ray, t_max: f64) -> Option<Hit> {
        self.traverse::<false>(ray, t_max)
    }

    /// True if anything is hit with `0 < t < t_max` (a shadow ray's question).
    pub fn occluded(&self, ray: &Ray, t_max: f64) -> bool {
        self.traverse::<true>(ray, t_max).is_some()
    }
}

/// The closest hit with `0 < t < t_max` among `triangles` (the first hit if `ANY`) and its
/// index, for a ray whose [`ShearedRay::axis`] is `KZ`.
#[inline(always)]
fn closest_in<const ANY: bool, const KZ: usize>(
    triangles: &[Triangle],
    ray: &ShearedRay,
    mut t_max: f64,
) -> Option<(usize, TriangleHit)> {
    let mut closest = None;
    for (k, tri) in triangles.iter().enumerate() {
        if let Some(h) = tri.intersect_along::<KZ>(ray, t_max) {
            t_max = h.t;
            closest = Some((k, h));
            if ANY {
                break;
            }
        }
    }
    closest
}

// ANCHOR: build
/// Appends the binary subtree over `order` (indices of triangles; `first` is the position
/// of `order[0]` in the final list) to `nodes`, depth first.
fn build(
    nodes: &mut Vec<BinaryNode>,
    info: &[(Aabb, DVec3)],
    order: &mut [u32],
    first: usize,
    depth: usize,
) {
    let node = nodes.len();
    let bounds = order
        .iter()
        .fold(Aabb::EMPTY, |b, &i| b.union(info[i as usize].0));
    nodes.push(BinaryNode {
        bounds,
        offset: first as u32,
        count: order.len() as u32,
    });
    let n = order.len();
    // Split along the axis where the centroids spread most.
    let cb = order
        .iter()
        .fold(Aabb::EMPTY, |b, &i| b.grow(info[i as usize].1));
    let extent = cb.max - cb.min;
    let axis = extent.max_position();
    if n <= 1 || extent[axis] <= 0.0 || depth + 1 >= MAX_DEPTH {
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
    build(nodes, info, left, first, depth + 1);
    let second = nodes.len() as u32;
    build(nodes, info, right, first + mid, depth + 1);
    nodes[node].offset = second;
    nodes[node].count = 0;
}
// ANCHOR_END: build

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
    fn single_precision_boxes_lose_no_hit_at_any_scale_or_offset() {
        // The boxes are rounded to single precision, coarser than the triangles' corners
        // at every scale: rays from random points, and rays from points a relative 1e-9
        // off a triangle (as bounces and shadow rays start) towards points of other
        // triangles (a third of them a corner, a third on an edge: on the boxes' faces),
        // find what testing every triangle finds.
        for (k, scale) in [1e-6, 1e-2, 1.0, 1e3, 1e7].into_iter().enumerate() {
            let tris: Vec<Triangle> = soup(400, 10 + k as u64)
                .into_iter()
                .map(|t| Triangle::new(t.p[0] * scale, t.p[1] * scale, t.p[2] * scale, 0))
                .collect();
            let bvh = Bvh::new(tris);
            let tris = bvh.triangles();
            let mut r = rng::stream(2, k as u64);
            let mut hits = 0;
            for i in 0..4000 {
                let ray = if i % 2 == 0 {
                    Ray::new(
                        random_point(&mut r, 14.0 * scale),
                        random_point(&mut r, 1.0),
                    )
                } else {
                    let pick = |r: &mut rng::Rng, i: usize| {
                        let t = tris[(uniform(r) * tris.len() as f64) as usize];
                        let (a, b) = match i % 3 {
                            0 => (0.0, 0.0),
                            1 => (0.0, uniform(r)),
                            _ => (uniform(r), uniform(r)),
                        };
                        let (a, b) = if a + b > 1.0 {
                            (1.0 - a, 1.0 - b)
                        } else {
                            (a, b)
                        };
                        (t.point([1.0 - a - b, a, b]), t.normal())
                    };
                    let (p, n) = pick(&mut r, 2);
                    let (q, _) = pick(&mut r, i / 2);
                    let o = crate::render::geometry::ray::offset_origin(p, n, q - p);
                    Ray::new(o, q - o)
                };
                let t_max = if i % 3 == 0 {
                    1.0 - 1e-6
                } else {
                    f64::INFINITY
                };
                let a = bvh.intersect(&ray, t_max);
                let b = brute_force_intersect(tris, &ray, t_max);
                assert_eq!(a.map(|h| h.t), b.map(|h| h.t), "scale {scale}, ray {i}");
                assert_eq!(bvh.occluded(&ray, t_max), b.is_some(), "scale {scale}");
                hits += b.is_some() as usize;
            }
            assert!(hits > 1000, "scale {scale}: only {hits} hits");
        }
    }

    #[test]
    fn rays_inside_a_face_plane_at_a_coordinate_single_precision_cannot_hold() {
        // A triangle standing on the plane x = c (one edge in it) for values of c that no
        // f32 holds, and rays from origins exactly on that plane aimed at that edge, with
        // an x direction of +0 or -0 (inside the plane: the edge is hit) or of ±1e-310
        // (the subnormal leaves the plane to the triangle's side or away from it): the
        // box around the triangle is rounded outwards, and the ray's shifted origin keeps
        // it inside the closed slab, so the tree agrees with testing the triangle.
        for c in [0.1, -0.3, 1.0 / 3.0, 12_345.678_9, 1e-5 / 3.0] {
            let target = Triangle::new(
                DVec3::new(c, -1.0, 2.0),
                DVec3::new(c, 1.0, 2.0),
                DVec3::new(c + 1.0, 0.0, 2.0),
                0,
            );
            let bvh = Bvh::new(vec![target]);
            for dx in [0.0, -0.0, 1e-310, -1e-310] {
                for y in [-0.5, 0.0, 0.25] {
                    let ray = Ray::new(DVec3::new(c, y, 0.0), DVec3::new(dx, 0.0, 1.0));
                    let b = brute_force_intersect(bvh.triangles(), &ray, f64::INFINITY);
                    assert_eq!(b.is_some(), dx >= 0.0, "c {c}, dx {dx:e}, y {y}");
                    assert_eq!(
                        bvh.intersect(&ray, f64::INFINITY).map(|h| h.t),
                        b.map(|h| h.t),
                        "c {c}, dx {dx:e}, y {y}"
                    );
                    assert_eq!(bvh.occluded(&ray, f64::INFINITY), b.is_some());
                }
            }
        }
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
        // One node whose one used slot is a leaf of all 100.
        assert_eq!(bvh.node_count(), 1);
        assert_eq!(
            bvh.leaves.iter().map(|l| l.count).collect::<Vec<_>>(),
            [0, 100]
        );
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

    #[test]
    fn deep_trees_lose_no_hit_with_any_stack_size() {
        // Triangles shrinking geometrically towards a point make a tree that grows deeper
        // with their number (each split cuts off the largest few): the query's stack is
        // sized by the depth, and every size must hold what a query keeps.
        let nested = |n: usize| -> Vec<Triangle> {
            (0..n)
                .map(|k| {
                    let s = 1.3f64.powi(-(k as i32));
                    let c = DVec3::new(s, 0.3 * s, -0.2 * s);
                    Triangle::new(
                        c,
                        c + DVec3::new(0.0, s, 0.1 * s),
                        c + DVec3::new(0.1 * s, 0.0, s),
                        0,
                    )
                })
                .collect()
        };
        let mut depths = Vec::new();
        let mut r = rng::stream(3, 0);
        for n in [3, 12, 40, 90, 200] {
            let bvh = Bvh::new(nested(n));
            depths.push(bvh.depth);
            let mut hits = 0;
            for _ in 0..2000 {
                // From around the cluster towards a random point of a random triangle.
                let t = bvh.triangles()[(uniform(&mut r) * n as f64) as usize];
                let p = t.point([0.2, 0.3, 0.5]) + random_point(&mut r, 0.05 * t.area().sqrt());
                let o = p + random_point(&mut r, 4.0);
                let ray = Ray::new(o, p - o);
                let a = bvh.intersect(&ray, f64::INFINITY);
                let b = brute_force_intersect(bvh.triangles(), &ray, f64::INFINITY);
                assert_eq!(a.map(|h| h.t), b.map(|h| h.t), "{n} triangles");
                assert_eq!(bvh.occluded(&ray, f64::INFINITY), b.is_some());
                hits += usize::from(b.is_some());
            }
            assert!(hits > 200, "{n} triangles: only {hits} hits");
        }
        // Every stack size of the query is used: up to 4, 10, 20 levels and deeper.
        let sizes = [1..=4, 5..=10, 11..=20, 21..=MAX_DEPTH];
        for range in sizes {
            assert!(
                depths.iter().any(|d| range.contains(d)),
                "no tree of depth {range:?}: {depths:?}"
            );
        }
    }
}
