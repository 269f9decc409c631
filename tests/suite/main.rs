//! The integration tests, one test program: each file beside this one is a module of it
//! (`cli`, `mlt`, `pssmlt`, ...), so a test's full name is `<file>::<test>` and
//! `cargo test --test suite <file>::` runs one file's tests. One program links the library
//! once instead of once per file, which is most of the optimised test build's time.
//!
//! [`common`] and [`scenes_for_tests`] are what the files share.

mod common;
mod scenes_for_tests;

mod bdpt;
mod bidirectional;
mod chain;
mod cli;
mod exercises;
mod exponential;
mod extremes;
mod image_chain;
mod large_step;
mod mlt;
mod multi_chain;
mod path_tracer;
mod perturbations;
mod pssmlt;
mod reliability;
mod scene;
mod startup;
mod stationarity;
mod summary_keys;
mod two_state;
