//! # metropolis
//!
//! Metropolis sampling and Metropolis Light Transport, step by step. The library holds all
//! the logic of the book's chapters: a generic Metropolis–Hastings [`chain`](mcmc::chain) with its
//! [`recording`](mcmc::recording) modes, the statistics that measure a sampler against an exact answer, the
//! plots of the book, and one module per chapter's problem.
pub mod app;
pub mod exercises;
pub mod exponential;
pub mod figures;
pub mod film;
pub mod mcmc;
pub mod mlt;
pub mod motion_blur;
pub mod one_dim;
pub mod render;
pub mod rng;
pub mod stats;
pub mod two_state;
