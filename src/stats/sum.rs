//! Compensated summation.
//!
//! A chain of 10^8 steps adds 10^8 small weights into one bin; a plain `f64` running sum then
//! loses the low digits of every addend once the total is large. [`CompensatedSum`] keeps the rounding
//! error of each addition in a second `f64` (compensated summation in the manner of Kahan and
//! Neumaier, with Knuth's branch-free two-sum), so the
//! result is as accurate as if it had been accumulated in roughly twice the precision.

/// A running sum of `f64` values with the rounding error of every addition kept.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CompensatedSum {
    sum: f64,
    c: f64,
}

impl CompensatedSum {
    pub const ZERO: CompensatedSum = CompensatedSum { sum: 0.0, c: 0.0 };

    // ANCHOR: add
    /// Adds `x`, keeping the rounding error of the addition in `c`. The error is found
    /// with Knuth's two-sum, which needs no branch: whichever of `sum` and `x` is larger,
    /// `(sum - (t - b)) + (x - b)` is exactly what `t = sum + x` rounded away.
    #[inline]
    pub fn add(&mut self, x: f64) {
        let t = self.sum + x;
        let b = t - self.sum;
        self.c += (self.sum - (t - b)) + (x - b);
        self.sum = t;
    }
    // ANCHOR_END: add

    /// Adds another compensated sum.
    pub fn merge(&mut self, other: &CompensatedSum) {
        self.add(other.sum);
        self.add(other.c);
    }

    /// The compensated total.
    #[inline]
    pub fn value(&self) -> f64 {
        self.sum + self.c
    }
}

impl std::iter::FromIterator<f64> for CompensatedSum {
    fn from_iter<I: IntoIterator<Item = f64>>(iter: I) -> Self {
        let mut s = CompensatedSum::ZERO;
        for x in iter {
            s.add(x);
        }
        s
    }
}

/// Addends per block of a [`BlockedSum`].
const BLOCK: u64 = 64;

// ANCHOR: blocked
/// A running sum for many addends of similar size (histogram weights, acceptance
/// probabilities): blocks of 64 are added in plain `f64`, each block's total then goes into
/// a [`CompensatedSum`]. A block of similar addends rounds by at most about 64 ulp of its
/// total, and the blocks are summed with compensation, so however many additions there are
/// the result stays within about 64 ε ≈ 7e-15 of the exact sum, relative (a plain `f64`
/// sum drifts by up to n ε); but one add costs a plain addition, where
/// [`CompensatedSum::add`] has a chain of six that a chain step would wait on when it hits
/// the same bin again. Unlike [`CompensatedSum`], it does not keep small addends next to a
/// much larger one inside a block. It counts its addends, which closes each block and is
/// the sample count a histogram bin needs anyway.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BlockedSum {
    total: CompensatedSum,
    block: f64,
    n: u64,
}

impl BlockedSum {
    pub const ZERO: BlockedSum = BlockedSum {
        total: CompensatedSum::ZERO,
        block: 0.0,
        n: 0,
    };

    /// Adds `x` to the current block, and the block to the compensated total when full.
    #[inline]
    pub fn add(&mut self, x: f64) {
        self.block += x;
        self.n += 1;
        if self.n.is_multiple_of(BLOCK) {
            self.total.add(self.block);
            self.block = 0.0;
        }
    }

    /// Adds another blocked sum (and closes this one's block, so that none holds more than
    /// 64 addends).
    pub fn merge(&mut self, other: &BlockedSum) {
        self.total.add(self.block);
        self.block = 0.0;
        self.total.merge(&other.total);
        self.total.add(other.block);
        self.n += other.n;
    }

    /// The number of addends (merged ones included).
    #[inline]
    pub fn count(&self) -> u64 {
        self.n
    }

    /// The total.
    pub fn value(&self) -> f64 {
        let mut t = self.total;
        t.add(self.block);
        t.value()
    }
}
// ANCHOR_END: blocked

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_small_addends_next_to_a_large_total() {
        // 1e16 + 1 + 1 + ... : a plain f64 sum drops every 1 (the spacing of f64 near 1e16 is 2).
        let mut s = CompensatedSum::ZERO;
        let mut plain = 0.0f64;
        s.add(1e16);
        plain += 1e16;
        for _ in 0..1000 {
            s.add(1.0);
            plain += 1.0;
        }
        assert_eq!(s.value(), 1e16 + 1000.0);
        assert_eq!(
            plain, 1e16,
            "the plain sum should lose the ones (test premise)"
        );
    }

    #[test]
    fn exact_for_ten_million_tenths() {
        // 0.1 is not representable; 1e7 additions of it drift by ~1e-4 in plain f64.
        let n = 10_000_000u64;
        let s: CompensatedSum = (0..n).map(|_| 0.1).collect();
        let exact = 0.1 * n as f64;
        assert!(
            (s.value() - exact).abs() <= 1e-9,
            "{} vs {}",
            s.value(),
            exact
        );
    }

    #[test]
    fn blocked_sum_is_exact_for_ten_million_tenths_and_merges() {
        let n = 10_000_000u64;
        let mut s = BlockedSum::ZERO;
        let mut plain = 0.0;
        for _ in 0..n {
            s.add(0.1);
            plain += 0.1;
        }
        let exact = 0.1 * n as f64;
        // The bound of the type: 64 ulp relative (the CompensatedSum gets within 1e-9 here)
        assert!(
            (s.value() - exact).abs() <= 64.0 * f64::EPSILON * exact,
            "{} vs {}",
            s.value(),
            exact
        );
        assert!(
            (plain - exact).abs() > 1e-6,
            "premise: the plain sum drifts"
        );
        let mut a = BlockedSum::ZERO;
        let mut b = BlockedSum::ZERO;
        (0..1000).for_each(|_| a.add(0.5));
        (0..7).for_each(|_| b.add(2.0));
        a.merge(&b);
        assert_eq!(a.value(), 514.0);
        assert_eq!(a.count(), 1007);
    }

    #[test]
    fn cancellation() {
        let s: CompensatedSum = [1.0, 1e100, 1.0, -1e100].into_iter().collect();
        assert_eq!(s.value(), 2.0);
    }
}
