//! When the chapters measure a chain's error: step counts spaced evenly on a log scale, so
//! that an error curve against the number of steps has as many points per decade (book
//! chapters 1 and 2).

/// Log-spaced step counts from `lo` to `hi` with `per_decade` points per decade (both
/// ends included, duplicates removed).
pub fn log_checkpoints(lo: u64, hi: u64, per_decade: u32) -> Vec<u64> {
    let mut out = Vec::new();
    if lo == 0 || hi < lo {
        return out;
    }
    let (a, b) = ((lo as f64).log10(), (hi as f64).log10());
    let n = ((b - a) * per_decade as f64).ceil().max(0.0) as u32;
    for i in 0..=n {
        let v = 10f64.powf(a + (b - a) * i as f64 / n.max(1) as f64).round() as u64;
        let v = v.clamp(lo, hi);
        if out.last() != Some(&v) {
            out.push(v);
        }
    }
    if out.last() != Some(&hi) {
        out.push(hi);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checkpoints_are_log_spaced_and_span_the_range() {
        let c = log_checkpoints(100, 10_000_000, 2);
        assert_eq!(c.first(), Some(&100));
        assert_eq!(c.last(), Some(&10_000_000));
        assert_eq!(c.len(), 11);
        assert!(c.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(log_checkpoints(5, 5, 3), vec![5]);
    }
}
