//! Memory before work: a run estimates the memory its images and buffers take and is
//! refused at once, with the figures, if the machine does not have it, rather than
//! failing (or thrashing) half way.

/// One gigabyte, as the messages count.
const GB: f64 = 1e9;

/// The memory available to a new allocation now, in bytes (Linux's `MemAvailable`);
/// `None` where it cannot be read.
pub fn available() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib.saturating_mul(1024))
}

/// A run that needs more memory than the machine has: "needs N GB, have M GB".
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{what} needs {:.1} GB of memory, have {:.1} GB available", gb(*.needed), gb(*.available))]
pub struct MemoryError {
    /// What the memory is for ("a 4096 × 4096 render").
    pub what: String,
    /// The bytes it needs.
    pub needed: u64,
    /// The bytes available.
    pub available: u64,
}

/// Bytes in gigabytes.
fn gb(bytes: u64) -> f64 {
    bytes as f64 / GB
}

/// An error if `needed` bytes (for `what`) are more than `available`.
pub fn check_against(needed: u64, available: u64, what: &str) -> Result<(), MemoryError> {
    if needed > available {
        return Err(MemoryError {
            what: what.to_string(),
            needed,
            available,
        });
    }
    Ok(())
}

/// [`check_against`] the memory available now (no check where it cannot be read).
pub fn check(needed: u64, what: &str) -> Result<(), MemoryError> {
    match available() {
        Some(have) => check_against(needed, have, what),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_need_beyond_what_is_available_is_refused_with_both_figures() {
        assert!(check_against(10, 10, "x").is_ok());
        let e = check_against(110_000_000_000, 21_300_000_000, "a render").unwrap_err();
        assert_eq!(
            e.to_string(),
            "a render needs 110.0 GB of memory, have 21.3 GB available"
        );
        if cfg!(target_os = "linux") {
            assert!(available().unwrap() > 0);
            assert!(check(u64::MAX, "everything").is_err());
        }
    }
}
