//! Statistics that measure a sampler against a known answer: compensated sums, weighted
//! histograms, goodness-of-fit tests and the autocorrelation of a chain.

pub mod autocorr;
pub mod gof;
pub mod histogram;
pub mod sum;

/// The error of the statistics layer: input a test or an estimator cannot use (an empty or
/// non-finite series, probabilities that are not a distribution, mismatched histograms),
/// with a message naming the function and the value.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct StatsError(pub String);

/// The message alone, for callers whose errors are messages.
impl From<StatsError> for String {
    fn from(e: StatsError) -> String {
        e.0
    }
}
