//! Checks the learner's answers to the exercises in `chapters/exercises/chNN.rs`.
//!
//!     cargo run --release --bin exercises               # progress: every exercise
//!     cargo run --release --bin exercises -- ch03 1.2   # a chapter, an exercise
//!     cargo run --release --bin exercises -- hint 1.2   # a hint

use clap::Parser;
use metropolis::exercises::cli::{Args, run};

fn main() -> std::process::ExitCode {
    run(Args::parse())
}
