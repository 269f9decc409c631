//! Statistics that measure a sampler against a known answer: compensated sums, weighted
//! histograms, goodness-of-fit tests and the autocorrelation of a chain.

pub mod autocorr;
pub mod gof;
pub mod histogram;
pub mod sum;
