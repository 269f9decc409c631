//! Primary sample space (Kelemen et al. 2002): a light path is whatever a sampling algorithm
//! makes of the uniform numbers it consumes, so a Markov chain can walk over those numbers
//! instead of over the path. A [`PrimarySample`] holds the numbers; [`SmallStep`] perturbs
//! them all and [`PssLargeStep`] replaces them all, both symmetric, so the chain's acceptance
//! is the ratio of the targets alone. Book: chapter 5, *Primary sample space*.

use rand::SeedableRng;

use crate::exponential::{log_uniform, log_uniform_cdf};
use crate::mcmc::chain::{Mutation, Transition};
use crate::mlt::driver::MltError;
use crate::rng::{Rng, RngExt, Sampler, uniform};

/// The number of streams.
pub const STREAMS: usize = 3;
/// The camera subpath's stream (the image point first).
pub const CAMERA_STREAM: usize = 0;
/// The light subpath's stream.
pub const LIGHT_STREAM: usize = 1;
/// The connection's stream (the strategy a multiplexed sample uses).
pub const CONNECTION_STREAM: usize = 2;

/// A point of primary sample space, a point of the unit hypercube of unbounded dimension:
/// the numbers its last evaluation read from each of [`STREAMS`] streams (camera subpath,
/// light subpath, connection), and where unread numbers come from. A number nobody has read
/// yet is a fresh uniform number, drawn when the evaluation first asks for it
/// ([`PrimarySample::stream`]).
///
/// **Why the unread numbers may be forgotten.** The target depends only on the numbers the
/// evaluation read, and which numbers it reads depends only on the ones it read before
/// them. Under the target's distribution every unread number is therefore uniform and
/// independent of the rest. Redrawing the unread numbers after each step is a Gibbs step
/// that leaves the target's distribution unchanged; a proposal that needs a number its
/// current state never read draws it fresh, which is that Gibbs step followed by a perturbed
/// (again uniform) or replaced number.
#[derive(Clone, Debug)]
pub struct PrimarySample {
    streams: [Vec<f64>; STREAMS],
    fresh: Rng,
    /// Whether the last mutation that made this point was a large step.
    pub large_step: bool,
}

/// Reads one stream of a [`PrimarySample`] from its start; dropping it forgets the numbers
/// it did not read.
pub struct StreamSampler<'a> {
    values: &'a mut Vec<f64>,
    read: usize,
    fresh: &'a mut Rng,
}

impl Sampler for StreamSampler<'_> {
    #[inline]
    fn next_1d(&mut self) -> f64 {
        if self.read == self.values.len() {
            self.values.push(uniform(self.fresh));
        }
        self.read += 1;
        self.values[self.read - 1]
    }
}

impl Drop for StreamSampler<'_> {
    fn drop(&mut self) {
        self.values.truncate(self.read);
    }
}

impl PrimarySample {
    /// A point none of whose numbers has been read: each is drawn from `fresh` when first
    /// asked for, so the point is uniform on the hypercube.
    pub fn new(fresh: Rng) -> PrimarySample {
        PrimarySample {
            streams: Default::default(),
            fresh,
            large_step: true,
        }
    }

    /// The point whose streams begin with `values` (read so far), the rest drawn from
    /// `fresh` when asked for.
    pub fn with_values(values: [&[f64]; STREAMS], fresh: Rng) -> PrimarySample {
        PrimarySample {
            streams: values.map(<[f64]>::to_vec),
            fresh,
            large_step: false,
        }
    }

    /// Stream `k` read from its start.
    pub fn stream(&mut self, k: usize) -> StreamSampler<'_> {
        StreamSampler {
            values: &mut self.streams[k],
            read: 0,
            fresh: &mut self.fresh,
        }
    }

    /// The numbers stream `k` read in the last evaluation.
    pub fn values(&self, k: usize) -> &[f64] {
        &self.streams[k]
    }

    /// The numbers read, over all streams.
    pub fn len(&self) -> usize {
        self.streams.iter().map(Vec::len).sum()
    }

    /// Whether no number has been read.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl AsRef<PrimarySample> for PrimarySample {
    fn as_ref(&self) -> &PrimarySample {
        self
    }
}

impl AsMut<PrimarySample> for PrimarySample {
    fn as_mut(&mut self) -> &mut PrimarySample {
        self
    }
}

/// Wraps `y` onto [0, 1) (the hypercube is a torus).
#[inline]
pub fn wrap(y: f64) -> f64 {
    let y = y - y.floor();
    // 1 - 1e-17 rounds to 1: that point is 0 on the torus
    if y < 1.0 { y } else { 0.0 }
}

// ANCHOR: perturb
/// Kelemen's perturbation of one number: an offset of log-uniform size in `[s1, s2]` (from
/// `u[0]`, as chapter 4 draws its step sizes) and random sign (from `u[1]`), wrapped onto
/// [0, 1). The offset's distribution is the same for `+d` and `-d` and does not depend on
/// `x`, so `T(x → y) = T(y → x)`.
#[inline]
pub fn perturb(x: f64, u: [f64; 2], s1: f64, s2: f64) -> f64 {
    let d = log_uniform(s1, s2, u[0]);
    wrap(if u[1] < 0.5 { x + d } else { x - d })
}
// ANCHOR_END: perturb

/// P(D ≤ d) for the signed offset `D` that [`perturb`] adds (as the shortest way round the
/// torus, in `[-1/2, 1/2]`; `s2 ≤ 1/2`): each sign with probability one half, the size
/// log-uniform.
pub fn offset_cdf(d: f64, s1: f64, s2: f64) -> f64 {
    if d < 0.0 {
        0.5 * (1.0 - log_uniform_cdf(s1, s2, -d))
    } else {
        0.5 + 0.5 * log_uniform_cdf(s1, s2, d)
    }
}

/// The small step: every number perturbed by [`perturb`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmallStep {
    /// The smallest offset of a small step.
    pub s1: f64,
    /// The largest offset of a small step (at most 0.5).
    pub s2: f64,
}

/// A small-step offset (a flag's value): a number in (0, 0.5].
pub fn parse_offset(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(d) if d > 0.0 && d <= 0.5 => Ok(d),
        _ => Err(format!(
            "'{s}' is not a small-step offset (a number above 0 and at most 0.5)"
        )),
    }
}

impl SmallStep {
    /// Kelemen's sizes: offsets from 1/1024 to 1/64.
    pub const KELEMEN: SmallStep = SmallStep {
        s1: 1.0 / 1024.0,
        s2: 1.0 / 64.0,
    };

    /// A small step with offsets in `[s1, s2]`: `0 < s1 ≤ s2 ≤ 1/2`.
    pub fn new(s1: f64, s2: f64) -> Result<SmallStep, MltError> {
        if !(s1.is_finite() && s2.is_finite() && s1 > 0.0 && s1 <= s2 && s2 <= 0.5) {
            return Err(MltError(format!(
                "small step sizes [{s1}, {s2}]: need 0 < smallest <= largest <= 0.5"
            )));
        }
        Ok(SmallStep { s1, s2 })
    }
}

/// A fresh source of unread numbers for a proposal, from the chain's stream.
fn fresh(rng: &mut Rng) -> Rng {
    Rng::seed_from_u64(rng.random::<u64>())
}

// ANCHOR: small_step
impl<S: AsRef<PrimarySample> + AsMut<PrimarySample>> Mutation<S> for SmallStep {
    fn name(&self) -> &str {
        "small step"
    }

    fn propose(&self, x: &S, y: &mut S, rng: &mut Rng) -> Transition {
        let (x, y) = (x.as_ref(), y.as_mut());
        for (from, to) in x.streams.iter().zip(&mut y.streams) {
            to.clear();
            to.extend(
                from.iter()
                    .map(|&v| perturb(v, [uniform(rng), uniform(rng)], self.s1, self.s2)),
            );
        }
        // Numbers x never read: fresh (a perturbed uniform number is uniform)
        y.fresh = fresh(rng);
        y.large_step = false;
        Transition::Symmetric
    }
}
// ANCHOR_END: small_step

/// The large step: every number replaced by a fresh one (an independence proposal with
/// the uniform density, so `T(x → y) = T(y → x) = 1`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PssLargeStep;

impl<S: AsRef<PrimarySample> + AsMut<PrimarySample>> Mutation<S> for PssLargeStep {
    fn name(&self) -> &str {
        "large step"
    }

    fn propose(&self, _x: &S, y: &mut S, rng: &mut Rng) -> Transition {
        let y = y.as_mut();
        for s in &mut y.streams {
            s.clear();
        }
        y.fresh = fresh(rng);
        y.large_step = true;
        Transition::Symmetric
    }
}

/// The two steps, for static dispatch in a chain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PssMutation {
    /// Perturb every number.
    Small(SmallStep),
    /// Replace every number.
    Large(PssLargeStep),
}

impl<S: AsRef<PrimarySample> + AsMut<PrimarySample>> Mutation<S> for PssMutation {
    fn name(&self) -> &str {
        match self {
            PssMutation::Small(m) => Mutation::<S>::name(m),
            PssMutation::Large(m) => Mutation::<S>::name(m),
        }
    }

    #[inline]
    fn propose(&self, x: &S, y: &mut S, rng: &mut Rng) -> Transition {
        match self {
            PssMutation::Small(m) => m.propose(x, y, rng),
            PssMutation::Large(m) => m.propose(x, y, rng),
        }
    }
}

/// The mix of a primary-sample chain: large steps with probability `p_large`, small steps
/// otherwise (those with probability zero left out).
pub fn pss_mutations(small: SmallStep, p_large: f64) -> Vec<(f64, PssMutation)> {
    [
        (1.0 - p_large, PssMutation::Small(small)),
        (p_large, PssMutation::Large(PssLargeStep)),
    ]
    .into_iter()
    .filter(|(p, _)| *p > 0.0)
    .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::stream;

    #[test]
    fn unread_numbers_are_drawn_once_and_forgotten_when_not_read_again() {
        let mut x = PrimarySample::new(stream(1, 0));
        let a: Vec<f64> = {
            let mut s = x.stream(LIGHT_STREAM);
            (0..5).map(|_| s.next_1d()).collect()
        };
        assert_eq!(x.values(LIGHT_STREAM), &a[..]);
        assert!(x.values(CAMERA_STREAM).is_empty());
        // Read again: the same numbers; read fewer: the rest are forgotten
        let b: Vec<f64> = {
            let mut s = x.stream(LIGHT_STREAM);
            (0..3).map(|_| s.next_1d()).collect()
        };
        assert_eq!(b, a[..3]);
        assert_eq!(x.len(), 3);
    }

    #[test]
    fn perturb_stays_in_the_unit_interval_and_moves_by_the_offset() {
        let mut rng = stream(2, 0);
        for x in [0.0, 1e-300, 0.3, 0.5, 1.0 - 1e-16, 1.0 - f64::EPSILON / 2.0] {
            for _ in 0..10_000 {
                let u = [uniform(&mut rng), uniform(&mut rng)];
                let y = perturb(x, u, 1e-3, 0.1);
                assert!((0.0..1.0).contains(&y), "{x} -> {y}");
                // The distance round the torus is the offset drawn
                let d = (y - x).rem_euclid(1.0);
                let d = d.min(1.0 - d);
                let size = log_uniform(1e-3, 0.1, u[0]);
                assert!((d - size).abs() < 1e-12, "{x} -> {y}: {d} vs {size}");
            }
        }
        assert_eq!(wrap(-1e-17), 0.0);
        assert_eq!(wrap(1.0), 0.0);
    }

    #[test]
    fn small_step_sizes_are_checked() {
        assert!(SmallStep::new(1e-3, 1e-2).is_ok());
        assert!(SmallStep::new(1e-2, 1e-2).is_ok());
        for (a, b) in [
            (0.0, 0.1),
            (0.2, 0.1),
            (0.1, 0.6),
            (f64::NAN, 0.1),
            (-1.0, 0.1),
        ] {
            assert!(SmallStep::new(a, b).is_err(), "[{a}, {b}]");
        }
    }

    #[test]
    fn large_steps_forget_every_number_and_small_steps_keep_their_count() {
        let mut rng = stream(3, 0);
        let mut x = PrimarySample::new(stream(3, 1));
        {
            let mut s = x.stream(CAMERA_STREAM);
            (0..4).for_each(|_| {
                s.next_1d();
            });
        }
        let mut y = x.clone();
        let t = SmallStep::KELEMEN.propose(&x, &mut y, &mut rng);
        assert_eq!(t, Transition::Symmetric);
        assert_eq!(y.values(CAMERA_STREAM).len(), 4);
        assert_ne!(y.values(CAMERA_STREAM), x.values(CAMERA_STREAM));
        assert!(!y.large_step);
        PssLargeStep.propose(&x, &mut y, &mut rng);
        assert!(y.is_empty() && y.large_step);
    }
}
