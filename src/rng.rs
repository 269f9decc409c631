//! Seeded random streams.
//!
//! Every random number in the crate comes from a [`Rng`] made by [`stream`] from an explicit
//! seed and a stream index (one stream per chain, per tile, per repetition). A stream depends
//! only on the pair `(seed, index)`, never on which thread runs it or in what order, so a
//! figure made with a fixed `--seed` is reproduced exactly with any number of threads.
//!
//! A path generator draws its numbers through a [`Sampler`]: a stream is one, and so is a
//! Markov chain's vector of primary samples (chapter 5), which replays and perturbs the
//! numbers of an earlier path instead of drawing new ones.

use rand::SeedableRng;

/// The generator used throughout: xoshiro256++, a fast generator with a documented,
/// portable output sequence.
pub type Rng = rand::rngs::Xoshiro256PlusPlus;

pub use rand::RngExt;

/// SplitMix64's finaliser: a bijective mix of 64 bits.
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

// ANCHOR: stream
/// The random stream number `index` of the run seeded with `seed`.
pub fn stream(seed: u64, index: u64) -> Rng {
    let key = mix64(seed ^ mix64(index.wrapping_add(0x9e37_79b9_7f4a_7c15)));
    Rng::seed_from_u64(key)
}
// ANCHOR_END: stream

/// A uniform sample in [0, 1) with 53 random bits.
#[inline]
pub fn uniform(rng: &mut Rng) -> f64 {
    rng.random::<f64>()
}

/// Number `i` of `n` stratified uniform numbers: `(i + u) / n`, with one offset `u` drawn
/// from stream `index` of `seed` and shared by all `i` (systematic sampling): number `i`
/// is uniform on `[i / n, (i + 1) / n)`, so the `n` numbers put exactly one in each of
/// those intervals, and one of them chosen at random is uniform on [0, 1).
pub fn systematic(seed: u64, index: u64, i: u64, n: u64) -> f64 {
    let u = uniform(&mut stream(seed, index));
    ((i as f64 + u) / n.max(1) as f64).min(1.0 - f64::EPSILON / 2.0)
}

// ANCHOR: sampler
/// A source of uniform numbers in [0, 1), consumed one at a time in a fixed order.
pub trait Sampler {
    /// The next number.
    fn next_1d(&mut self) -> f64;

    /// The next two numbers.
    #[inline]
    fn next_2d(&mut self) -> [f64; 2] {
        let u = self.next_1d();
        [u, self.next_1d()]
    }
}
// ANCHOR_END: sampler

/// A stream is a sampler of fresh independent numbers.
impl Sampler for Rng {
    #[inline]
    fn next_1d(&mut self) -> f64 {
        uniform(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: Vec<u64> = (0..4).map(|_| stream(7, 3).random::<u64>()).collect();
        assert!(a.windows(2).all(|w| w[0] == w[1]));
        let mut s1 = stream(7, 3);
        let mut s2 = stream(7, 4);
        let mut s3 = stream(8, 3);
        let x1: Vec<u64> = (0..8).map(|_| s1.random()).collect();
        let x2: Vec<u64> = (0..8).map(|_| s2.random()).collect();
        let x3: Vec<u64> = (0..8).map(|_| s3.random()).collect();
        assert_ne!(x1, x2);
        assert_ne!(x1, x3);
    }

    #[test]
    fn uniform_in_unit_interval() {
        let mut r = stream(1, 0);
        for _ in 0..100_000 {
            let u = uniform(&mut r);
            assert!((0.0..1.0).contains(&u));
        }
    }

    #[test]
    fn systematic_numbers_fill_every_stratum_once_and_each_is_uniform() {
        // One number per stratum, for every seed
        for seed in 0..100 {
            let n = 7;
            for i in 0..n {
                let u = systematic(seed, 5, i, n);
                assert!((i as f64 / n as f64..(i + 1) as f64 / n as f64).contains(&u));
            }
        }
        // Each uniform on its interval over the seeds: KS at a false-alarm rate of 1e-4
        let u: Vec<f64> = (0..20_000)
            .map(|seed| 7.0 * systematic(seed, 5, 3, 7) - 3.0)
            .collect();
        let ks = crate::stats::gof::ks(&u, |x| x.clamp(0.0, 1.0)).unwrap();
        assert!(ks.p_value > 1e-4, "{ks:?}");
        // A shared offset that is not uniform fails
        let wrong: Vec<f64> = u.iter().map(|&x| x * x).collect();
        assert!(
            crate::stats::gof::ks(&wrong, |x| x.clamp(0.0, 1.0))
                .unwrap()
                .p_value
                < 1e-4
        );
    }
}
