//! Weighted one-dimensional histograms.
//!
//! To see whether a sampler draws from the right distribution we drop its samples into bins and
//! compare the bin contents with the exact probability of each bin. A [`Histogram`] covers the
//! interval [lo, hi] with `bins` bins of equal width. Every bin keeps two numbers: how many
//! samples fell into it (a `u64` count) and the sum of their weights (a compensated
//! [`BlockedSum`], so that 10^8 small weights still add up exactly). Samples outside
//! [lo, hi] are not dropped silently: they are tallied in an *outside* count and weight, and weights that are not
//! finite numbers are counted as *invalid* and otherwise ignored.
//!
//! The bins are half open, [edge_i, edge_{i+1}), except the last, which also holds x = hi: the
//! domain is the closed interval, so a sampler on [0, 1] that returns exactly 1 is not
//! "outside". [`Histogram::bin_probabilities`] turns an exact CDF into the exact mass of each
//! bin, the numbers a histogram should approach.

use crate::stats::StatsError;
use crate::stats::sum::BlockedSum;

/// A weighted histogram on [lo, hi] with equal-width bins.
#[derive(Clone, Debug)]
pub struct Histogram {
    lo: f64,
    hi: f64,
    /// bins / (hi - lo): the hot path multiplies instead of dividing.
    scale: f64,
    /// Index of the last bin (bins - 1).
    last: usize,
    /// Each bin's weight, and in it the count of its samples: adding a sample touches one
    /// place.
    bins: Vec<BlockedSum>,
    /// The weight and count of the samples outside [lo, hi].
    outside: BlockedSum,
    invalid_count: u64,
}

impl Histogram {
    /// A histogram of `bins` equal bins on [lo, hi].
    ///
    /// Fails if `bins` is zero, if `lo` or `hi` is not finite, if `lo >= hi`, or if the width
    /// of the range or of a bin cannot be represented (overflow or underflow).
    pub fn new(lo: f64, hi: f64, bins: usize) -> Result<Self, StatsError> {
        if bins == 0 {
            return Err(StatsError(
                "Histogram::new: bins must be at least 1, got 0".to_string(),
            ));
        }
        if !lo.is_finite() || !hi.is_finite() {
            return Err(StatsError(format!(
                "Histogram::new: range must be finite, got lo = {lo}, hi = {hi}"
            )));
        }
        if lo >= hi {
            return Err(StatsError(format!(
                "Histogram::new: need lo < hi, got lo = {lo}, hi = {hi}"
            )));
        }
        let width = hi - lo;
        let scale = bins as f64 / width;
        if !width.is_finite() || !scale.is_finite() || scale <= 0.0 {
            return Err(StatsError(format!(
                "Histogram::new: range [{lo}, {hi}] with {bins} bins has a bin width that f64 \
                 cannot represent"
            )));
        }
        Ok(Histogram {
            lo,
            hi,
            scale,
            last: bins - 1,
            bins: vec![BlockedSum::ZERO; bins],
            outside: BlockedSum::ZERO,
            invalid_count: 0,
        })
    }

    // ANCHOR: bin_index
    /// The bin holding `x`, or `None` if `x` is outside [lo, hi] or NaN.
    ///
    /// x = hi belongs to the last bin. A point within an ulp or so of an interior edge may land
    /// in either neighbouring bin (the index is computed as ⌊(x - lo) · bins / (hi - lo)⌋ in
    /// floating point).
    #[inline]
    pub fn bin_index(&self, x: f64) -> Option<usize> {
        // Both comparisons are false for NaN.
        if x >= self.lo && x <= self.hi {
            let t = (x - self.lo) * self.scale;
            // SAFETY: lo <= x <= hi, and `new` made hi - lo and scale finite and positive, so
            // t is a finite number in [0, bins] (up to rounding; bins is a vector's length),
            // far inside i64: converting it unchecked gives what the saturating cast gives,
            // without that cast's tests for NaN and overflow on every sample. (Through i64: a
            // signed conversion is one instruction, an unsigned one a dozen.) Rounding can
            // push x just below hi (and x = hi itself) to `bins`, which the clamp returns to
            // the last bin.
            let i = unsafe { t.to_int_unchecked::<i64>() } as usize;
            Some(i.min(self.last))
        } else {
            None
        }
    }
    // ANCHOR_END: bin_index

    // ANCHOR: add
    /// Adds a sample at `x` with weight `w`.
    ///
    /// A non-finite `w` (NaN or infinite) is counted in [`Histogram::invalid_count`] and
    /// otherwise ignored; an `x` outside [lo, hi] (or NaN) goes to the outside tally.
    #[inline]
    pub fn add(&mut self, x: f64, w: f64) {
        if !w.is_finite() {
            self.invalid_count += 1;
            return;
        }
        // An index past the bins stands for "outside": one test both places the sample and
        // checks the index
        let i = self.bin_index(x).unwrap_or(usize::MAX);
        match self.bins.get_mut(i) {
            Some(bin) => bin.add(w),
            None => self.outside.add(w),
        }
    }
    // ANCHOR_END: add

    /// Adds the contents of `other`, which must have exactly the same range and bin count.
    pub fn merge(&mut self, other: &Histogram) -> Result<(), StatsError> {
        if self.lo != other.lo || self.hi != other.hi || self.bins.len() != other.bins.len() {
            return Err(StatsError(format!(
                "Histogram::merge: binning differs: [{}, {}] with {} bins vs [{}, {}] with {} bins",
                self.lo,
                self.hi,
                self.bins(),
                other.lo,
                other.hi,
                other.bins()
            )));
        }
        for (a, b) in self.bins.iter_mut().zip(&other.bins) {
            a.merge(b);
        }
        self.outside.merge(&other.outside);
        self.invalid_count += other.invalid_count;
        Ok(())
    }

    /// Lower end of the range.
    pub fn lo(&self) -> f64 {
        self.lo
    }

    /// Upper end of the range (included in the last bin).
    pub fn hi(&self) -> f64 {
        self.hi
    }

    /// Number of bins.
    pub fn bins(&self) -> usize {
        self.bins.len()
    }

    /// Width of every bin, (hi - lo) / bins.
    pub fn bin_width(&self) -> f64 {
        (self.hi - self.lo) / self.bins() as f64
    }

    /// Edge number `k` for k in 0..=bins; edge 0 is lo and edge `bins` is exactly hi.
    fn edge(&self, k: usize) -> f64 {
        if k >= self.bins() {
            self.hi
        } else {
            self.lo + (self.hi - self.lo) * (k as f64 / self.bins() as f64)
        }
    }

    /// The edges (left, right) of bin `i`.
    ///
    /// # Panics
    /// If `i >= bins()`, like slice indexing.
    pub fn bin_edges(&self, i: usize) -> (f64, f64) {
        assert!(
            i < self.bins(),
            "Histogram::bin_edges: bin {i} out of range (histogram has {} bins)",
            self.bins()
        );
        (self.edge(i), self.edge(i + 1))
    }

    /// All bins + 1 edges, from lo to hi.
    pub fn edges(&self) -> Vec<f64> {
        (0..=self.bins()).map(|k| self.edge(k)).collect()
    }

    /// The centre of bin `i`.
    ///
    /// # Panics
    /// If `i >= bins()`.
    pub fn bin_center(&self, i: usize) -> f64 {
        let (a, b) = self.bin_edges(i);
        0.5 * (a + b)
    }

    /// Total weight in bin `i`.
    ///
    /// # Panics
    /// If `i >= bins()`.
    pub fn bin_weight(&self, i: usize) -> f64 {
        self.bins[i].value()
    }

    /// Number of samples in bin `i`.
    ///
    /// # Panics
    /// If `i >= bins()`.
    pub fn bin_count(&self, i: usize) -> u64 {
        self.bins[i].count()
    }

    /// The weight of every bin.
    pub fn weights(&self) -> Vec<f64> {
        self.bins.iter().map(|b| b.value()).collect()
    }

    /// The sample count of every bin.
    pub fn counts(&self) -> Vec<u64> {
        self.bins.iter().map(|b| b.count()).collect()
    }

    /// The sample count of every bin as `f64`, the form [`crate::stats::gof::chi_square`] takes.
    pub fn counts_f64(&self) -> Vec<f64> {
        self.bins.iter().map(|b| b.count() as f64).collect()
    }

    /// Total weight in the bins (outside samples not included).
    pub fn total_weight(&self) -> f64 {
        let mut total = BlockedSum::ZERO;
        for b in &self.bins {
            total.merge(b);
        }
        total.value()
    }

    /// Number of samples in the bins (outside and invalid samples not included).
    pub fn count(&self) -> u64 {
        self.bins.iter().map(|b| b.count()).sum()
    }

    /// Total weight of the samples that fell outside [lo, hi] (or had a NaN position).
    pub fn outside_weight(&self) -> f64 {
        self.outside.value()
    }

    /// Number of samples that fell outside [lo, hi] (or had a NaN position).
    pub fn outside_count(&self) -> u64 {
        self.outside.count()
    }

    /// Number of samples skipped because their weight was NaN or infinite.
    pub fn invalid_count(&self) -> u64 {
        self.invalid_count
    }

    /// Bin weights divided by the total bin weight: the estimated probability of each bin
    /// given that a sample lands in [lo, hi]. All zeros if the total weight is zero.
    pub fn probabilities(&self) -> Vec<f64> {
        let total = self.total_weight();
        if total == 0.0 {
            return vec![0.0; self.bins()];
        }
        self.bins.iter().map(|b| b.value() / total).collect()
    }

    // ANCHOR: density
    /// The estimated density in each bin, weight_i / (total · width), which integrates to one
    /// over [lo, hi] (the outside weight is not part of the total). All zeros if the total
    /// weight is zero.
    pub fn density(&self) -> Vec<f64> {
        let total = self.total_weight();
        if total == 0.0 {
            return vec![0.0; self.bins()];
        }
        let norm = 1.0 / (total * self.bin_width());
        self.bins.iter().map(|b| b.value() * norm).collect()
    }
    // ANCHOR_END: density

    // ANCHOR: bin_probabilities
    /// The exact probability of each bin, cdf(right edge) - cdf(left edge), for a distribution
    /// with the cumulative distribution function `cdf`.
    ///
    /// These are masses of the whole distribution: they sum to cdf(hi) - cdf(lo), which is
    /// less than one if the distribution has mass outside [lo, hi].
    pub fn bin_probabilities(&self, cdf: impl Fn(f64) -> f64) -> Vec<f64> {
        let mut left = cdf(self.lo);
        (1..=self.bins())
            .map(|k| {
                let right = cdf(self.edge(k));
                let p = right - left;
                left = right;
                p
            })
            .collect()
    }
    // ANCHOR_END: bin_probabilities
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{stream, uniform};

    #[test]
    fn rejects_bad_binning() {
        assert!(Histogram::new(0.0, 1.0, 0).unwrap_err().0.contains("bins"));
        assert!(
            Histogram::new(1.0, 1.0, 4)
                .unwrap_err()
                .0
                .contains("lo < hi")
        );
        assert!(Histogram::new(2.0, 1.0, 4).is_err());
        assert!(Histogram::new(f64::NAN, 1.0, 4).is_err());
        assert!(Histogram::new(0.0, f64::INFINITY, 4).is_err());
        assert!(Histogram::new(-f64::MAX, f64::MAX, 4).is_err());
        assert!(Histogram::new(0.0, 1.0, 4).is_ok());
    }

    #[test]
    fn bin_assignment_at_edges() {
        let mut h = Histogram::new(0.0, 1.0, 4).unwrap();
        assert_eq!(h.bin_index(0.0), Some(0));
        assert_eq!(h.bin_index(-0.0), Some(0));
        assert_eq!(h.bin_index(0.25f64.next_down()), Some(0));
        assert_eq!(h.bin_index(0.25), Some(1)); // interior edges are exact here (dyadic)
        assert_eq!(h.bin_index(0.5), Some(2));
        assert_eq!(h.bin_index(0.75), Some(3));
        assert_eq!(h.bin_index(1.0f64.next_down()), Some(3));
        assert_eq!(h.bin_index(1.0), Some(3)); // closed right end
        assert_eq!(h.bin_index(1.0f64.next_up()), None);
        assert_eq!(h.bin_index(0.0f64.next_down()), None);
        assert_eq!(h.bin_index(f64::NAN), None);
        assert_eq!(h.bin_index(f64::INFINITY), None);
        assert_eq!(h.bin_index(f64::NEG_INFINITY), None);

        for x in [0.0, 1.0, 1.5, -0.1, f64::NAN, 0.3] {
            h.add(x, 2.0);
        }
        assert_eq!(h.counts(), [1, 1, 0, 1]);
        assert_eq!(h.count(), 3);
        assert_eq!(h.outside_count(), 3);
        assert_eq!(h.outside_weight(), 6.0);
        assert_eq!(h.total_weight(), 6.0);
        assert_eq!(h.invalid_count(), 0);
    }

    #[test]
    fn value_just_below_hi_that_rounds_to_bins_goes_to_last_bin() {
        // Find a range where (hi.next_down() - lo) * scale rounds up to `bins`: without the
        // clamp that sample would index one past the last bin.
        let mut found = None;
        'search: for bins in 1..200usize {
            for k in 1..50 {
                let (lo, hi) = (0.1 * k as f64, 0.1 * k as f64 + 0.7);
                let h = Histogram::new(lo, hi, bins).unwrap();
                let x = hi.next_down();
                if ((x - lo) * h.scale) as usize >= bins {
                    found = Some((h, x));
                    break 'search;
                }
            }
        }
        let (h, x) = found.expect("test premise: some range rounds just-below-hi up");
        assert_eq!(h.bin_index(x), Some(h.bins() - 1));
        assert_eq!(h.bin_index(h.hi()), Some(h.bins() - 1));
        assert_eq!(h.bin_index(h.hi().next_up()), None);
        assert_eq!(h.bin_index(h.lo()), Some(0));
        assert_eq!(h.bin_index(h.lo().next_down()), None);
    }

    #[test]
    fn index_agrees_with_edges() {
        // Every sample lies within its bin's edges, up to rounding at the edges themselves.
        let h = Histogram::new(-1.3, 2.9, 37).unwrap();
        let mut rng = stream(11, 0);
        for _ in 0..100_000 {
            let x = -1.3 + 4.2 * uniform(&mut rng);
            let i = h.bin_index(x).unwrap();
            let (a, b) = h.bin_edges(i);
            let slack = 4.0 * f64::EPSILON * 3.0;
            assert!(
                x >= a - slack && x <= b + slack,
                "{x} in bin {i} = [{a}, {b})"
            );
        }
        assert_eq!(h.edges().len(), 38);
        assert_eq!(h.edges()[0], -1.3);
        assert_eq!(h.edges()[37], 2.9);
    }

    #[test]
    fn invalid_weights_are_skipped() {
        let mut h = Histogram::new(0.0, 1.0, 2).unwrap();
        h.add(0.2, f64::NAN);
        h.add(0.2, f64::INFINITY);
        h.add(0.7, f64::NEG_INFINITY);
        h.add(5.0, f64::NAN);
        h.add(0.7, 0.5);
        assert_eq!(h.invalid_count(), 4);
        assert_eq!(h.counts(), [0, 1]);
        assert_eq!(h.outside_count(), 0);
        assert_eq!(h.weights(), vec![0.0, 0.5]);
    }

    #[test]
    fn density_integrates_to_one() {
        let mut h = Histogram::new(-2.0, 3.0, 50).unwrap();
        let mut rng = stream(3, 0);
        for _ in 0..10_000 {
            let x = -2.5 + 6.0 * uniform(&mut rng); // some samples fall outside
            h.add(x, 0.1 + uniform(&mut rng));
        }
        assert!(h.outside_count() > 0);
        let integral: f64 = h.density().iter().map(|d| d * h.bin_width()).sum();
        assert!((integral - 1.0).abs() < 1e-12, "integral {integral}");
        let p: f64 = h.probabilities().iter().sum();
        assert!((p - 1.0).abs() < 1e-12, "probabilities sum to {p}");
        // An empty histogram has no density: zeros, not NaN.
        let empty = Histogram::new(0.0, 1.0, 3).unwrap();
        assert_eq!(empty.density(), vec![0.0; 3]);
    }

    #[test]
    fn merge_equals_single_fill() {
        let mut whole = Histogram::new(0.0, 2.0, 16).unwrap();
        let mut a = whole.clone();
        let mut b = whole.clone();
        let mut rng = stream(5, 0);
        for k in 0..20_000 {
            let x = 2.2 * uniform(&mut rng) - 0.1;
            let w = if k % 97 == 0 {
                f64::NAN
            } else {
                uniform(&mut rng)
            };
            whole.add(x, w);
            if k % 2 == 0 { a.add(x, w) } else { b.add(x, w) }
        }
        a.merge(&b).unwrap();
        assert_eq!(a.counts(), whole.counts());
        assert_eq!(a.outside_count(), whole.outside_count());
        assert_eq!(a.invalid_count(), whole.invalid_count());
        for (x, y) in a.weights().iter().zip(whole.weights()) {
            assert!((x - y).abs() <= 1e-13 * y.abs(), "{x} vs {y}");
        }
        assert!((a.outside_weight() - whole.outside_weight()).abs() < 1e-12);

        let other = Histogram::new(0.0, 2.0, 15).unwrap();
        assert!(a.merge(&other).unwrap_err().0.contains("binning"));
        let shifted = Histogram::new(0.0, 2.5, 16).unwrap();
        assert!(a.merge(&shifted).is_err());
    }

    #[test]
    fn hundred_million_equal_weights_stay_exact() {
        // 1e8 additions of 0.1 spread over the bins. The exact total is n * 0.1 (that product is
        // correctly rounded); a plain f64 running sum drifts far from it.
        let n = 100_000_000u64;
        let w = 0.1;
        let mut h = Histogram::new(0.0, 1.0, 8).unwrap();
        let mut plain = 0.0f64;
        for k in 0..n {
            // a cheap deterministic spread over [0, 1)
            let x = ((k.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 11) as f64)
                * (1.0 / (1u64 << 53) as f64);
            h.add(x, w);
            plain += w;
        }
        let exact = n as f64 * w;
        assert_eq!(h.count(), n);
        assert!(
            (h.total_weight() - exact).abs() <= 1e-7,
            "{} vs {exact}",
            h.total_weight()
        );
        for i in 0..h.bins() {
            let e = h.bin_count(i) as f64 * w;
            assert!(
                (h.bin_weight(i) - e).abs() <= 1e-8,
                "bin {i}: {} vs {e}",
                h.bin_weight(i)
            );
        }
        assert!(
            (plain - exact).abs() > 1e-4,
            "test premise: plain f64 sum should drift ({plain})"
        );
    }

    #[test]
    fn bin_probabilities_from_cdf() {
        let h = Histogram::new(0.0, 1.0, 4).unwrap();
        let p = h.bin_probabilities(|x| x.clamp(0.0, 1.0));
        assert_eq!(p, vec![0.25; 4]);
        // Exponential(1) on [0, 2]: masses e^{-a} - e^{-b}, total 1 - e^{-2}.
        let h = Histogram::new(0.0, 2.0, 5).unwrap();
        let p = h.bin_probabilities(|x| 1.0 - (-x).exp());
        for (i, pi) in p.iter().enumerate() {
            let (a, b) = h.bin_edges(i);
            let e = (-a).exp() - (-b).exp();
            assert!((pi - e).abs() < 1e-15, "bin {i}: {pi} vs {e}");
        }
        let total: f64 = p.iter().sum();
        assert!((total - (1.0 - (-2.0f64).exp())).abs() < 1e-15);
    }
}
