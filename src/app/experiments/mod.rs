//! The chapters' experiments: what each chapter binary runs, measures and writes.
//!
//! A chapter binary parses its flags and calls one `run` here; everything it prints, every
//! figure and `summary.json` come from these functions, so the tests can run a chapter end
//! to end at a small budget and check its outputs.

pub mod ch01;
pub mod ch02;
pub mod ch03;
pub mod ch04;
pub mod ch05;
pub mod ch05_compare;
pub mod ch05_summary;

/// An error of an experiment, with a message saying what and where.
pub use crate::app::cli::Error;

/// Reports progress: called with a number of units done since the last call.
pub type Progress<'a> = &'a (dyn Fn(u64) + Sync);
