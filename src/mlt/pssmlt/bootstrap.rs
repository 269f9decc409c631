//! The bootstrap of primary-sample MLT: each part's `b_p`, the chains' start points, and
//! the split of chains and mutations over the parts.

use rayon::prelude::*;

use super::{Integrand, PssPath, Splat, mean_and_std_error};
use crate::film::Film;
use crate::mlt::primary_sample::PrimarySample;
use crate::render::scene::counting_rays;
use crate::rng;
use crate::stats::sum::CompensatedSum;

/// Salts that keep the bootstrap's streams apart from the chains'.
const BOOTSTRAP_STREAMS: u64 = 1 << 41;
pub(super) const B_STREAMS: u64 = 1 << 42;
/// A salt for the streams of the chains' shared start offsets (one per part).
pub(super) const START_STREAM: u64 = 1 << 43;

/// The fewest uniform points a part's chains start from (multiplexed MLT), per chain and
/// in all; and the most tried while none carries light.
const START_POINTS_PER_CHAIN: usize = 16;
const MIN_START_POINTS: usize = 256;
const MAX_START_POINTS: usize = 1 << 16;

/// The bootstrap: each part's `b_p`, and uniform points of every part from which its chains
/// start, drawn in proportion to their targets.
#[derive(Clone, Debug)]
pub struct PssBootstrap {
    /// The samples that estimated `b` (uniform points per part, or whole BDPT samples).
    pub samples: usize,
    /// Per part: `b_p`, the part's mean luminance.
    pub b: Vec<f64>,
    /// Per part: the standard error of `b_p`.
    pub b_std_error: Vec<f64>,
    /// The mean luminance of paths in no part (not rendered).
    pub beyond: f64,
    /// Samples or points whose target was NaN or infinite (left out: weight zero).
    pub invalid: u64,
    /// Start points that carried no light.
    pub zero: u64,
    /// Rays the samples and start points traced.
    pub rays: u64,
    /// Per part: running sums of its start points' targets (empty: none drawn).
    cdf: Vec<Vec<f64>>,
    /// Per part: the target and contributions of each start point that carries light.
    lit: Vec<Vec<(f64, Vec<Splat>)>>,
    seed: u64,
}

impl PssBootstrap {
    /// The numbers of uniform point `i` of part `p`.
    fn point(&self, p: usize, i: usize) -> PrimarySample {
        let index = ((p as u64) << 32) + i as u64;
        PrimarySample::new(rng::stream(self.seed, BOOTSTRAP_STREAMS + index))
    }

    /// Estimates every part's `b_p` from `samples` samples: the integrand's own estimator
    /// if it has one, else `samples / parts` uniform points of each part, which then are
    /// also the chains' start points. Parallel; the result does not depend on the threads.
    pub fn run(integrand: &impl Integrand, samples: usize, seed: u64) -> PssBootstrap {
        let parts = integrand.parts();
        let mut boot = PssBootstrap {
            samples,
            b: Vec::new(),
            b_std_error: Vec::new(),
            beyond: 0.0,
            invalid: 0,
            zero: 0,
            rays: 0,
            cdf: vec![Vec::new(); parts],
            lit: vec![Vec::new(); parts],
            seed,
        };
        if let Some(est) = integrand.estimate_b(samples, seed) {
            (boot.b, boot.b_std_error, boot.beyond) = (est.b, est.b_std_error, est.beyond);
            boot.invalid = est.invalid;
            boot.rays = est.rays;
            return boot;
        }
        let per_part = samples / parts;
        boot.samples = per_part;
        for p in 0..parts {
            let (sum, sum2) = boot.draw_points(integrand, p, per_part);
            let (b, se) = mean_and_std_error(sum, sum2, per_part);
            boot.b.push(b);
            boot.b_std_error.push(se);
        }
        boot
    }

    /// Evaluates `n` uniform points of part `p` as its start points; returns the sum of
    /// their targets and of their squares.
    fn draw_points(&mut self, integrand: &impl Integrand, p: usize, n: usize) -> (f64, f64) {
        let points: Vec<((f64, Vec<Splat>), u64)> = (0..n)
            .into_par_iter()
            .map_init(
                || PssPath::new(self.point(p, 0)),
                |state, i| {
                    state.x = self.point(p, i);
                    counting_rays(|| {
                        let f = state.evaluate(integrand, p);
                        let splats = if f.is_finite() && f > 0.0 {
                            state.splats.clone()
                        } else {
                            Vec::new()
                        };
                        (f, splats)
                    })
                },
            )
            .collect();
        self.rays += points.iter().map(|p| p.1).sum::<u64>();
        let (mut sum, mut sum2) = (CompensatedSum::ZERO, CompensatedSum::ZERO);
        let (cdf, lit) = (&mut self.cdf[p], &mut self.lit[p]);
        cdf.clear();
        lit.clear();
        for ((w, splats), _) in points {
            let w = if w.is_finite() {
                w
            } else {
                self.invalid += 1;
                0.0
            };
            self.zero += u64::from(w == 0.0);
            sum.add(w);
            sum2.add(w * w);
            cdf.push(sum.value());
            if w > 0.0 {
                lit.push((w, splats));
            }
        }
        (sum.value(), sum2.value())
    }

    /// The uniform points part `p`'s chains start from (those without light included).
    pub fn points(&self, p: usize) -> usize {
        self.cdf[p].len()
    }

    /// Splats part `p`'s start points as uniform samples of large-step MIS: each
    /// contribution `c` of a point of target `F` with weight `1 / (F + m)`.
    pub fn splat_points(&self, p: usize, film: &mut Film, m: f64) {
        for (f, splats) in &self.lit[p] {
            for s in splats {
                film.splat(s.u, s.v, s.l.to_array(), 1.0 / (f + m));
            }
        }
    }

    /// Draws start points for every part with chains that has none yet: 16 per chain (at
    /// least 256), doubled while none carries light, up to 65,536.
    pub fn prepare_starts(&mut self, integrand: &impl Integrand, chains: &[u64]) {
        for (p, &c) in chains.iter().enumerate() {
            if c == 0 || !self.cdf[p].is_empty() {
                continue;
            }
            let mut n =
                (c as usize * START_POINTS_PER_CHAIN).clamp(MIN_START_POINTS, MAX_START_POINTS);
            while self.draw_points(integrand, p, n).0 <= 0.0 && n < MAX_START_POINTS {
                n = (2 * n).min(MAX_START_POINTS);
            }
        }
    }

    /// A state of part `p` drawn among its start points in proportion to the target, from
    /// one uniform number; `None` if none carries light.
    pub fn draw(&self, integrand: &impl Integrand, p: usize, u: f64) -> Option<PssPath> {
        let cdf = &self.cdf[p];
        let total = *cdf.last()?;
        if total.is_nan() || total <= 0.0 {
            return None;
        }
        let i = cdf.partition_point(|&c| c <= u * total).min(cdf.len() - 1);
        let mut state = PssPath::new(self.point(p, i));
        (state.evaluate(integrand, p) > 0.0).then_some(state)
    }
}

/// Splits `total` over the parts in proportion to `weights` (largest remainders), giving
/// at least `min` to every part of positive weight and nothing to the others.
pub fn allocate(weights: &[f64], total: u64, min: u64) -> Vec<u64> {
    let sum: f64 = weights.iter().filter(|w| **w > 0.0).sum();
    if sum.is_nan() || sum <= 0.0 {
        return vec![0; weights.len()];
    }
    let exact: Vec<f64> = weights
        .iter()
        .map(|&w| if w > 0.0 { w / sum * total as f64 } else { 0.0 })
        .collect();
    let mut n: Vec<u64> = exact.iter().map(|e| e.floor() as u64).collect();
    let mut left = total.saturating_sub(n.iter().sum());
    let mut order: Vec<usize> = (0..weights.len()).collect();
    order.sort_by(|&a, &b| (exact[b] - exact[b].floor()).total_cmp(&(exact[a] - exact[a].floor())));
    for &i in &order {
        if left == 0 {
            break;
        }
        if weights[i] > 0.0 {
            n[i] += 1;
            left -= 1;
        }
    }
    for (n, &w) in n.iter_mut().zip(weights) {
        if w > 0.0 {
            *n = (*n).max(min);
        }
    }
    n
}
