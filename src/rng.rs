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
fn mix64(mut z: u64) -> u64 {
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
}
