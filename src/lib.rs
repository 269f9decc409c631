//! # metropolis
//!
//! Metropolis sampling and Metropolis Light Transport, step by step. The library holds all
//! the logic of the book's chapters: a generic Metropolis–Hastings [`chain`] with its
//! [`recording`] modes, the statistics that measure a sampler against an exact answer, the
//! plots of the book, and one module per chapter's problem.
pub mod autocorr;
pub mod bdpt;
pub mod bidirectional;
pub mod bsdf;
pub mod bvh;
pub mod camera;
pub mod caustic_perturbation;
pub mod chain;
pub mod cli;
pub mod exercises;
pub mod experiments;
pub mod exponential;
pub mod film;
pub mod gof;
pub mod histogram;
pub mod image_chain;
pub mod lens_perturbation;
pub mod lens_subpath;
pub mod light;
pub mod material;
pub mod mlt;
pub mod motion_scene;
pub mod multi_chain_perturbation;
pub mod one_dim;
pub mod output;
pub mod path;
pub mod path_space;
pub mod path_tracer;
pub mod plot;
pub mod ray;
pub mod recording;
pub mod rng;
pub mod scene;
pub mod sum;
pub mod triangle;
pub mod two_state;
