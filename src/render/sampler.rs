//! Stratified numbers for the first dimensions of the path tracer and of BDPT: the samples
//! of one pixel share a (0, 2)-sequence per pair of dimensions, so that any power-of-two
//! count of them puts exactly one point in each of that many equal boxes of the unit square.
//! Book: chapter 5, *Sampling f with a path tracer*.

use crate::rng::{Rng, Sampler, mix64, uniform};

/// Slots drawn from the scrambled sequence (the path tracer's point in the pixel, and its
/// first vertex's light choice, light point and BSDF direction); later ones come from the
/// stream.
pub const STRATIFIED_SLOTS: u32 = 4;

/// The Sobol sequence's first coordinate is the bit-reversed index (van der Corput). The
/// second coordinate's generator matrix has column `j` equal to `v_j`, with `v_0 = 2^31`
/// and `v_j = v_(j-1) ^ (v_(j-1) >> 1)` (Pascal's triangle modulo 2), applied a byte of the
/// index at a time by tables.
const SECOND: [[u32; 256]; 4] = second_dimension_tables();

const fn second_dimension_tables() -> [[u32; 256]; 4] {
    let mut columns = [0u32; 32];
    let mut v = 1u32 << 31;
    let mut j = 0;
    while j < 32 {
        columns[j] = v;
        v ^= v >> 1;
        j += 1;
    }
    let mut tables = [[0u32; 256]; 4];
    let mut byte = 0;
    while byte < 4 {
        let mut b = 0;
        while b < 256 {
            let mut x = 0;
            let mut k = 0;
            while k < 8 {
                if b & (1 << k) != 0 {
                    x ^= columns[8 * byte + k];
                }
                k += 1;
            }
            tables[byte][b] = x;
            b += 1;
        }
        byte += 1;
    }
    tables
}

/// The point number `i` of the two-dimensional Sobol sequence, as 32-bit fractions.
#[inline]
fn sobol_2d(i: u32) -> [u32; 2] {
    let [b0, b1, b2, b3] = i.to_le_bytes();
    let y = SECOND[0][b0 as usize]
        ^ SECOND[1][b1 as usize]
        ^ SECOND[2][b2 as usize]
        ^ SECOND[3][b3 as usize];
    [i.reverse_bits(), y]
}

/// A random permutation of 32-bit indices chosen by `seed` in which bit `j` of the result
/// depends only on bits `j` and above of `i` (a nested scramble in reversed bit order): the
/// `2^m` indices below `2^m` go to `2^m` indices that share their bits from `m` up.
#[inline]
fn shuffle(i: u32, seed: u32) -> u32 {
    // On the reversed bits each step changes a bit only by the bits below it.
    let mut x = i.reverse_bits();
    x = x.wrapping_add(seed);
    x ^= x.wrapping_mul(0x6c50_b47c);
    x ^= x.wrapping_mul(0xb82f_1e52);
    x ^= x.wrapping_mul(0xc7af_e638);
    x ^= x.wrapping_mul(0x8d22_f6e6);
    x.reverse_bits()
}

/// A 32-bit fraction and 21 further random bits as a number in [0, 1) (53 bits, exact).
#[inline]
fn to_unit(bits: u32, low: u64) -> f64 {
    (((bits as u64) << 21) | (low >> 43)) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// The key of pixel number `pixel` (row-major) of the run seeded with `seed`, from which
/// its samplers' scrambles derive.
#[inline]
pub fn pixel_key(seed: u64, pixel: u64) -> u64 {
    mix64(mix64(seed) ^ pixel.wrapping_mul(0x9e37_79b9_7f4a_7c15))
}

/// The numbers of one sample of one pixel: stratified slots, then its stream.
///
/// The `k`-th call of [`Sampler::next_1d`] or [`Sampler::next_2d`] takes slot `k`, the first
/// (or both) coordinates of a point of the two-dimensional Sobol sequence. Each slot of each
/// pixel has its own random permutation of the sample indices (a nested scramble of the
/// index bits, which maps the first `2^m` samples onto an aligned block of `2^m` points of
/// the sequence, itself a net) and its own random digital shift (an XOR of the point's bits
/// with uniform random bits), plus random bits below the last of the sequence. The shift
/// alone makes every point exactly uniform on [0, 1)² and the slots independent of each
/// other, so each sample is distributed as with independent numbers and the image's mean is
/// unchanged; only the spread of a pixel's samples shrinks. After the sampler's slots
/// ([`STRATIFIED_SLOTS`] unless it is made with others) the numbers come from the sample's
/// stream.
#[derive(Clone, Debug)]
pub struct PixelSampler {
    /// The pixel's key: every slot's scramble derives from it.
    key: u64,
    /// The sample's index among the pixel's.
    index: u32,
    /// The next slot.
    slot: u32,
    /// The number of stratified slots.
    slots: u32,
    /// The numbers after the stratified slots.
    rng: Rng,
}

impl PixelSampler {
    /// Sample `index` of the pixel whose scrambles derive from `key` (a hash of the seed and
    /// the pixel), with [`STRATIFIED_SLOTS`] slots, continuing with `rng` after them.
    pub fn new(key: u64, index: u32, rng: Rng) -> PixelSampler {
        PixelSampler::with_slots(key, index, STRATIFIED_SLOTS, rng)
    }

    /// [`PixelSampler::new`] with `slots` stratified slots.
    pub fn with_slots(key: u64, index: u32, slots: u32, rng: Rng) -> PixelSampler {
        PixelSampler {
            key,
            index,
            slot: 0,
            slots,
            rng,
        }
    }

    /// The stream that follows the stratified slots, where this sampler left it.
    pub fn into_rng(self) -> Rng {
        self.rng
    }

    // ANCHOR: stratified
    /// The next slot's point, if it is a stratified one.
    #[inline]
    fn stratified(&mut self) -> Option<[f64; 2]> {
        if self.slot >= self.slots {
            return None;
        }
        let k = self.key ^ u64::from(self.slot).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        self.slot += 1;
        let (a, b) = (mix64(k), mix64(k ^ 0xd1b5_4a32_d192_ed03));
        let c = mix64(b);
        let [x, y] = sobol_2d(shuffle(self.index, a as u32));
        // The digital shift (the high halves of `a` and `b`) makes each point uniform.
        let (x, y) = (x ^ (a >> 32) as u32, y ^ (b >> 32) as u32);
        Some([to_unit(x, c), to_unit(y, c << 21)])
    }
    // ANCHOR_END: stratified
}

impl Sampler for PixelSampler {
    #[inline]
    fn next_1d(&mut self) -> f64 {
        match self.stratified() {
            Some([u, _]) => u,
            None => uniform(&mut self.rng),
        }
    }

    #[inline]
    fn next_2d(&mut self) -> [f64; 2] {
        match self.stratified() {
            Some(u) => u,
            None => [uniform(&mut self.rng), uniform(&mut self.rng)],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The points of slot `slot` of the first `n` samples of the pixel `key`.
    fn points(key: u64, n: u32, slot: u32) -> Vec<[f64; 2]> {
        (0..n)
            .map(|i| {
                let mut s = PixelSampler::new(key, i, crate::rng::stream(0, 0));
                for _ in 0..slot {
                    s.next_2d();
                }
                s.next_2d()
            })
            .collect()
    }

    #[test]
    fn every_power_of_two_prefix_fills_each_elementary_box_once() {
        // A (0, 2)-sequence: the first 2^m points put one in each box of every shape
        // 2^a × 2^(m-a), in every slot and for every pixel key.
        for key in [0, 1, 0xdead_beef, u64::MAX] {
            for slot in 0..STRATIFIED_SLOTS {
                for m in [0, 1, 4, 7, 10] {
                    let n = 1u32 << m;
                    let p = points(key, n, slot);
                    for a in 0..=m {
                        let (nx, ny) = (1u32 << a, 1u32 << (m - a));
                        let mut seen = vec![false; n as usize];
                        for q in &p {
                            assert!((0.0..1.0).contains(&q[0]) && (0.0..1.0).contains(&q[1]));
                            let cell = (q[0] * nx as f64) as u32 * ny + (q[1] * ny as f64) as u32;
                            assert!(!seen[cell as usize], "key {key} slot {slot} m {m} a {a}");
                            seen[cell as usize] = true;
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn each_sample_is_uniform_over_pixel_keys_and_slots_are_independent() {
        // Over many pixels, one sample index's points are uniform on the unit square (each
        // coordinate by KS) and two slots' first coordinates uncorrelated, at a false-alarm
        // rate of 1e-4 each; a sampler without the digital shift fails the first.
        let n = 20_000;
        let draws: Vec<(f64, f64, f64)> = (0..n)
            .map(|key| {
                let mut s = PixelSampler::new(mix64(key), 3, crate::rng::stream(0, key));
                let [u, v] = s.next_2d();
                (u, v, s.next_1d())
            })
            .collect();
        let uniform_cdf = |x: f64| x.clamp(0.0, 1.0);
        for coordinate in [
            draws.iter().map(|d| d.0).collect::<Vec<_>>(),
            draws.iter().map(|d| d.1).collect(),
            draws.iter().map(|d| d.2).collect(),
        ] {
            let ks = crate::stats::gof::ks(&coordinate, uniform_cdf).unwrap();
            assert!(ks.p_value > 1e-4, "{ks:?}");
        }
        // Pearson correlation of slot 0's u and slot 1's u: |r| sqrt(n) < 3.9 (p = 1e-4).
        let mean =
            |f: &dyn Fn(&(f64, f64, f64)) -> f64| draws.iter().map(f).sum::<f64>() / n as f64;
        let (mu, mw) = (mean(&|d| d.0), mean(&|d| d.2));
        let cov = mean(&|d| (d.0 - mu) * (d.2 - mw));
        let r = cov / (mean(&|d| (d.0 - mu).powi(2)) * mean(&|d| (d.2 - mw).powi(2))).sqrt();
        assert!(r.abs() * (n as f64).sqrt() < 3.9, "r = {r}");
        // The sequence without its scrambles gives every pixel the same point: not uniform.
        let unshifted: Vec<f64> = (0..n)
            .map(|key| to_unit(sobol_2d(3)[0], mix64(key)))
            .collect();
        assert!(
            crate::stats::gof::ks(&unshifted, uniform_cdf)
                .unwrap()
                .p_value
                < 1e-4
        );
    }

    #[test]
    fn later_slots_come_from_the_stream() {
        let mut s = PixelSampler::new(5, 9, crate::rng::stream(4, 2));
        for _ in 0..STRATIFIED_SLOTS {
            s.next_2d();
        }
        let mut rng = crate::rng::stream(4, 2);
        assert_eq!(s.next_1d(), uniform(&mut rng));
        assert_eq!(s.next_2d(), [uniform(&mut rng), uniform(&mut rng)]);
    }
}
