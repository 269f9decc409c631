//! The bidirectional mutation (Veach and Guibas 1997): delete a piece of the path and grow
//! a new one from both ends, joined by one edge.
//!
//! A deletion (kd edges at a uniform position) and an addition (ka edges, split between the
//! two ends) are drawn; since any split could have made the new path, T(x → y) sums over the
//! splits. Book: chapter 5, *The bidirectional mutation*.

use crate::mcmc::chain::Transition;
use crate::mlt::path_space::{Generation, LightPath, Lobes, PathSpace};
use crate::rng::{Rng, uniform};

/// The bidirectional mutation over a scene's path space.
#[derive(Clone, Copy, Debug)]
pub struct Bidirectional<'a> {
    /// The path space.
    pub space: &'a PathSpace<'a>,
    /// **For demonstrating the tests only:** leave the split with this many camera-side
    /// vertices out of the transition density's sum, a wrong `T` the stationarity test
    /// must catch.
    pub leave_out_split: Option<usize>,
}

/// The unnormalised probability of deleting `kd` edges.
fn deletion_weight(kd: usize) -> f64 {
    match kd {
        1 => 0.25,
        2 => 0.5,
        _ => 0.5f64.powi(kd as i32),
    }
}

/// The number of places a deletion of `kd` edges can take in a path of `k` edges:
/// `0 ≤ l ≤ k - 1` (the light vertex is never kept on the camera side) and `l + kd ≤ k + 1`.
fn positions(k: usize, kd: usize) -> usize {
    if kd == 0 || kd > k + 1 {
        0
    } else {
        k.min(k + 2 - kd)
    }
}

// ANCHOR: deletion_probability
/// The probability of choosing one particular deletion of `kd` edges in a path of `k` edges.
pub fn deletion_probability(k: usize, kd: usize) -> f64 {
    let n = positions(k, kd);
    if n == 0 {
        return 0.0;
    }
    let total: f64 = (1..=k + 1)
        .filter(|&d| positions(k, d) > 0)
        .map(deletion_weight)
        .sum();
    deletion_weight(kd) / total / n as f64
}
// ANCHOR_END: deletion_probability

/// True if adding `ka` edges after deleting `kd` is allowed: at least one new vertex when
/// the light vertex was deleted, not the same path back (`kd = ka = 1`), and at most
/// `max_vertices` vertices in all (`kept` of them kept).
fn addition_allowed(kd: usize, ka: usize, light_deleted: bool, kept: usize, max: usize) -> bool {
    ka >= 1
        && !(light_deleted && ka < 2)
        && !(kd == 1 && ka == 1)
        && kept + ka - 1 <= max
        && ka.abs_diff(kd) <= 1
}

/// The unnormalised probability of adding `ka` edges after deleting `kd`.
fn addition_weight(kd: usize, ka: usize) -> f64 {
    if ka == kd { 0.5 } else { 0.25 }
}

// ANCHOR: addition_probability
/// The probability of adding `ka` edges after deleting `kd` (`kept` vertices kept, the
/// light vertex among the deleted ones or not, paths of at most `max` vertices).
pub fn addition_probability(
    kd: usize,
    ka: usize,
    light_deleted: bool,
    kept: usize,
    max: usize,
) -> f64 {
    if !addition_allowed(kd, ka, light_deleted, kept, max) {
        return 0.0;
    }
    let total: f64 = (kd.saturating_sub(1)..=kd + 1)
        .filter(|&a| addition_allowed(kd, a, light_deleted, kept, max))
        .map(|a| addition_weight(kd, a))
        .sum();
    addition_weight(kd, ka) / total
}
// ANCHOR_END: addition_probability

impl<'a> Bidirectional<'a> {
    /// The mutation over `space`.
    pub fn new(space: &'a PathSpace<'a>) -> Bidirectional<'a> {
        Bidirectional {
            space,
            leave_out_split: None,
        }
    }

    // ANCHOR: split_sum
    /// `Σ_s 1/(n+1) · p_s(x) / lum(f(x))` over the ways of sampling the `n` vertices of `x`
    /// between `l` and `m` (`n = m - l - 1`), `s` of them from the camera side.
    pub fn split_sum(&self, x: &[crate::render::vertex::Vertex], l: usize, m: usize) -> f64 {
        let n = m - l - 1;
        let mut sum = 0.0;
        for s in 0..=n {
            if self.leave_out_split == Some(s) {
                continue;
            }
            let g = Generation {
                l,
                c: l + s,
                m,
                lobes: Lobes::Sampled,
            };
            sum += self.space.density_over_target(x, g);
        }
        sum / (n + 1) as f64
    }
    // ANCHOR_END: split_sum

    /// Proposes `y` from `x` and returns the transition densities (see the module's
    /// documentation). A proposal that failed (a walk left the scene, a blocked or
    /// specular connection) is a `y` with `f = 0`, which the chain rejects.
    pub fn propose(&self, x: &LightPath, y: &mut LightPath, rng: &mut Rng) -> Transition {
        let space = self.space;
        let xv = &x.vertices;
        let k = x.edges();
        let failed = |y: &mut LightPath| {
            y.set_zero();
            Transition::Densities {
                forward: 1.0,
                reverse: 1.0,
            }
        };
        y.vertices.clear();
        if k == 0 {
            return failed(y);
        }
        // 1. The deletion: kd edges between x_l and x_m.
        let total: f64 = (1..=k + 1)
            .filter(|&d| positions(k, d) > 0)
            .map(deletion_weight)
            .sum();
        let mut u = uniform(rng) * total;
        let mut kd = k + 1;
        for d in 1..=k + 1 {
            if positions(k, d) == 0 {
                continue;
            }
            u -= deletion_weight(d);
            if u < 0.0 {
                kd = d;
                break;
            }
        }
        let l = ((uniform(rng) * positions(k, kd) as f64) as usize).min(positions(k, kd) - 1);
        let m = l + kd;
        let light_deleted = m == k + 1;
        let kept = (l + 1) + (k + 1 - m);
        // 2. The number of edges to add, and the split of the new vertices.
        let max = space.max_vertices;
        let u = uniform(rng);
        let mut ka = 0;
        let mut acc = 0.0;
        for a in kd.saturating_sub(1)..=kd + 1 {
            let p = addition_probability(kd, a, light_deleted, kept, max);
            if p > 0.0 {
                ka = a;
                acc += p;
                if u < acc {
                    break;
                }
            }
        }
        if ka == 0 {
            return failed(y);
        }
        let na = ka - 1;
        let s = ((uniform(rng) * ka as f64) as usize).min(na);
        let t = na - s;
        // 3. Keep x_0..x_l and grow s vertices from the camera side.
        y.vertices.extend_from_slice(&xv[..=l]);
        if !space.extend_from_camera(&mut y.vertices, s, rng) {
            return failed(y);
        }
        // 4. Grow t vertices from the light side (from x_m, or from a new light point),
        //    then put them in camera-to-light order and append the kept light side.
        let start = y.vertices.len();
        if light_deleted {
            if t == 0 && !space.end_on_light(&mut y.vertices) {
                return failed(y);
            }
            if !space.extend_from_light(&mut y.vertices, start, None, t, rng) {
                return failed(y);
            }
            y.vertices[start..].reverse();
        } else {
            y.vertices.push(xv[m]);
            if !space.extend_from_light(&mut y.vertices, start, xv.get(m + 1), t, rng) {
                return failed(y);
            }
            y.vertices[start..].reverse();
            y.vertices.extend_from_slice(&xv[m + 1..]);
        }
        // 5. Connect the camera and light walks.
        let c = l + s;
        let joined = light_deleted && t == 0;
        if !joined {
            let (a, b) = (&y.vertices[c], &y.vertices[c + 1]);
            if a.delta || b.delta || !space.visible(a, b) {
                return failed(y);
            }
        }
        space.evaluate(y);
        if y.lum == 0.0 {
            return failed(y);
        }
        // 6. The transition densities, each summed over all splits.
        self.densities(x, y, l, kd, ka)
    }

    // ANCHOR: densities
    /// The transition densities between `x` and `y` for the deletion of `kd` edges after
    /// `x_l` and the addition of `ka` in their place: `T(x → y)` and `T(y → x)`, each
    /// summed over its splits (camera convention; `y` already evaluated).
    pub fn densities(
        &self,
        x: &LightPath,
        y: &LightPath,
        l: usize,
        kd: usize,
        ka: usize,
    ) -> Transition {
        let (k, k_y) = (x.edges(), y.edges());
        let m = l + kd;
        let light_deleted = m == k + 1;
        let kept = (l + 1) + (k + 1 - m);
        let max = self.space.max_vertices;
        let forward = deletion_probability(k, kd)
            * addition_probability(kd, ka, light_deleted, kept, max)
            * self.split_sum(&y.vertices, l, l + ka)
            * y.lum;
        let reverse = deletion_probability(k_y, ka)
            * addition_probability(ka, kd, light_deleted, kept, max)
            * self.split_sum(&x.vertices, l, m)
            * x.lum;
        Transition::Densities { forward, reverse }
    }
    // ANCHOR_END: densities
}
