//! The large step, chapter 2's `mutate1` carried to path space: an independence mutation
//! that throws the current path away and proposes a fresh one from bidirectional path
//! tracing, drawn by a strategy table `P(k, s)` from the bootstrap; its transition density
//! is BDPT's one-sample MIS density `T(y) = Σ_s P(k, s) p_s(y)`, whatever `x` is. Book:
//! chapter 5, *The large step: chapter 2's `mutate1` in path space*.

use crate::mcmc::chain::Transition;
use crate::mlt::mutations::lens::failed;
use crate::mlt::path_space::{Generation, LightPath, Lobes, PathSpace};
use crate::render::vertex::Vertex;
use crate::rng::{Rng, uniform};

/// The index of strategy `(k, s)` (`k ≥ 1` edges, `0 ≤ s ≤ k` light vertices) in a
/// flattened table: `(k - 1)(k + 2) / 2 + s`.
pub fn strategy_index(k: usize, s: usize) -> usize {
    debug_assert!(k >= 1 && s <= k);
    (k - 1) * (k + 2) / 2 + s
}

/// The strategy `(k, s)` of a flattened index.
pub fn strategy_of(index: usize) -> (usize, usize) {
    let mut k = 1;
    while strategy_index(k + 1, 0) <= index {
        k += 1;
    }
    (k, index - strategy_index(k, 0))
}

/// The probabilities `P(k, s)` with which the large step picks its strategy.
#[derive(Clone, Debug, PartialEq)]
pub struct StrategyTable {
    /// `P(k, s)` by [`strategy_index`].
    pub probabilities: Vec<f64>,
    /// Running sums of the probabilities, the last exactly 1.
    cdf: Vec<f64>,
}

/// The share of the large step's proposals spread uniformly over all strategies of the
/// lengths seen.
pub const UNIFORM_SHARE: f64 = 0.1;

impl StrategyTable {
    /// The table from the bootstrap's weight per strategy (indexed by [`strategy_index`]):
    /// `(1 - floor)` in proportion to the weights, `floor` spread uniformly over every
    /// strategy of the lengths `min_edges ≤ k ≤ k_max` (`k_max` the longest with weight,
    /// at most `max_vertices - 1`). `None` if no strategy is allowed.
    pub fn new(
        weights: &[f64],
        floor: f64,
        min_edges: usize,
        max_vertices: usize,
    ) -> Option<StrategyTable> {
        let k_limit = max_vertices.saturating_sub(1);
        let allowed = |i: usize| {
            let (k, _) = strategy_of(i);
            k >= min_edges.max(1) && k <= k_limit
        };
        let good = |w: f64| w.is_finite() && w > 0.0;
        let k_max = (0..weights.len())
            .filter(|&i| allowed(i) && good(weights[i]))
            .map(|i| strategy_of(i).0)
            .max()
            .unwrap_or(min_edges.max(1).min(k_limit));
        if k_max < min_edges.max(1) || k_max == 0 {
            return None;
        }
        let n = strategy_index(k_max, k_max) + 1;
        let total: f64 = (0..n)
            .filter(|&i| allowed(i))
            .map(|i| weights.get(i).copied().filter(|&w| good(w)).unwrap_or(0.0))
            .sum();
        let cells = (0..n).filter(|&i| allowed(i)).count() as f64;
        let floor = if total > 0.0 {
            floor.clamp(0.0, 1.0)
        } else {
            1.0
        };
        let probabilities: Vec<f64> = (0..n)
            .map(|i| {
                if !allowed(i) {
                    return 0.0;
                }
                let w = weights.get(i).copied().filter(|&w| good(w)).unwrap_or(0.0);
                let share = if total > 0.0 { w / total } else { 0.0 };
                (1.0 - floor) * share + floor / cells
            })
            .collect();
        let sum: f64 = probabilities.iter().sum();
        let mut acc = 0.0;
        let mut cdf: Vec<f64> = probabilities
            .iter()
            .map(|p| {
                acc += p / sum;
                acc
            })
            .collect();
        *cdf.last_mut()? = 1.0;
        Some(StrategyTable {
            probabilities: probabilities.iter().map(|p| p / sum).collect(),
            cdf,
        })
    }

    /// `P(k, s)` (zero outside the table).
    pub fn probability(&self, k: usize, s: usize) -> f64 {
        if k == 0 || s > k {
            return 0.0;
        }
        self.probabilities
            .get(strategy_index(k, s))
            .copied()
            .unwrap_or(0.0)
    }

    /// A strategy `(k, s)` from one uniform number.
    pub fn sample(&self, u: f64) -> (usize, usize) {
        let i = self
            .cdf
            .partition_point(|&c| c <= u)
            .min(self.cdf.len() - 1);
        strategy_of(i)
    }
}

/// The large step over a scene's path space.
#[derive(Clone, Debug)]
pub struct LargeStep<'a> {
    /// The path space.
    pub space: &'a PathSpace<'a>,
    /// The strategies' probabilities.
    pub table: StrategyTable,
    /// **For demonstrating the tests only:** leave the strategy with this many light
    /// vertices out of the density's sum, a wrong `T` the tests must catch.
    pub leave_out_strategy: Option<usize>,
}

impl<'a> LargeStep<'a> {
    /// The large step over `space` with strategy probabilities `table`.
    pub fn new(space: &'a PathSpace<'a>, table: StrategyTable) -> LargeStep<'a> {
        LargeStep {
            space,
            table,
            leave_out_strategy: None,
        }
    }

    // ANCHOR: large_step_density
    /// `T(y) / lum(f(y)) = Σ_s P(k, s) p_s(y) / lum(f(y))`: the one-sample MIS density of
    /// the path `y` over its target (zero for a path no strategy can make).
    pub fn density_over_target(&self, y: &[Vertex]) -> f64 {
        let Some(k) = y.len().checked_sub(1).filter(|&k| k >= 1) else {
            return 0.0;
        };
        let mut sum = 0.0;
        for s in 0..=k {
            let p = self.table.probability(k, s);
            if p == 0.0 || self.leave_out_strategy == Some(s) {
                continue;
            }
            let g = Generation {
                l: 0,
                c: k - s,
                m: k + 1,
                lobes: Lobes::Sampled,
            };
            sum += p * self.space.density_over_target(y, g);
        }
        sum
    }
    // ANCHOR_END: large_step_density

    // ANCHOR: large_step_propose
    /// Proposes a fresh path `y` (whatever `x` is) and returns the transition densities. A
    /// failed proposal (a walk left the scene, a blocked or specular connection, a path
    /// that carries no light) is a `y` with `f = 0`, which the chain rejects.
    pub fn propose(&self, x: &LightPath, y: &mut LightPath, rng: &mut Rng) -> Transition {
        let space = self.space;
        y.vertices.clear();
        // 1. The strategy: k edges, s vertices from the light, t from the camera.
        let (k, s) = self.table.sample(uniform(rng));
        let t = k + 1 - s;
        // 2. The camera walk: the pinhole, then t - 1 vertices through a uniform image point.
        y.vertices.push(Vertex::camera(space.scene.camera.origin()));
        if !space.extend_from_camera(&mut y.vertices, t - 1, rng) {
            return failed(y);
        }
        // 3. The light walk (stored from the light, then turned to camera-to-light order),
        //    joined to the camera walk; with s = 0 the camera walk must have hit a light.
        let start = y.vertices.len();
        if s == 0 {
            if !space.end_on_light(&mut y.vertices) {
                return failed(y);
            }
        } else {
            if !space.extend_from_light(&mut y.vertices, start, None, s, rng) {
                return failed(y);
            }
            y.vertices[start..].reverse();
            let (a, b) = (&y.vertices[t - 1], &y.vertices[t]);
            if a.delta || b.delta || !space.visible(a, b) {
                return failed(y);
            }
        }
        space.evaluate(y);
        if y.lum == 0.0 {
            return failed(y);
        }
        // 4. The densities: each path's one-sample MIS density.
        Transition::Densities {
            forward: y.lum * self.density_over_target(&y.vertices),
            reverse: x.lum * self.density_over_target(&x.vertices),
        }
    }
    // ANCHOR_END: large_step_propose
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strategy_indices_are_a_bijection() {
        let mut i = 0;
        for k in 1..40 {
            for s in 0..=k {
                assert_eq!(strategy_index(k, s), i);
                assert_eq!(strategy_of(i), (k, s));
                i += 1;
            }
        }
    }

    #[test]
    fn the_table_mixes_the_weights_with_a_uniform_floor() {
        // Weight only on (2, 1); lengths up to 2 seen: 5 cells, floor 0.1 over them.
        let mut w = vec![0.0; strategy_index(2, 2) + 1];
        w[strategy_index(2, 1)] = 3.0;
        let t = StrategyTable::new(&w, 0.1, 0, 64).unwrap();
        assert!((t.probability(2, 1) - (0.9 + 0.02)).abs() < 1e-12);
        assert!((t.probability(1, 0) - 0.02).abs() < 1e-12);
        assert_eq!(t.probability(3, 0), 0.0);
        assert!((t.probabilities.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        // Sampling follows the probabilities' running sums.
        assert_eq!(t.sample(0.0), (1, 0));
        assert_eq!(t.sample(0.5), (2, 1));
        assert_eq!(t.sample(0.999_999), (2, 2));
        // Lengths below min_edges get nothing; no weight at all gives the floor alone.
        let t = StrategyTable::new(&w, 0.1, 2, 64).unwrap();
        assert_eq!(t.probability(1, 1), 0.0);
        let t = StrategyTable::new(&[0.0; 5], 0.1, 0, 64).unwrap();
        assert!((t.probability(1, 1) - 0.5).abs() < 1e-12);
        // Non-finite weights are ignored rather than spread.
        let t = StrategyTable::new(&[f64::NAN, 1.0], 0.0, 0, 64).unwrap();
        assert_eq!(t.probability(1, 0), 0.0);
        assert_eq!(t.probability(1, 1), 1.0);
    }
}
