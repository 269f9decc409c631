//! The Metropolis–Hastings chain every chapter runs, generic over its state, and the ways it
//! records its samples (book chapters 1 and 2).

pub mod chain;
pub mod checkpoints;
pub mod recording;
