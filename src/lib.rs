//! # metropolis
//!
//! Metropolis sampling and Metropolis light transport, step by step: the library behind the
//! book's five chapters. Each chapter binary (`chapters/chNN_*/main.rs`) parses its flags
//! and calls one experiment of [`app::experiments`]; everything else lives here.
//!
//! ## Layers
//!
//! Read from the bottom up. A module uses only the modules listed above it (tests aside):
//!
//! | Module | What it holds | Book |
//! |---|---|---|
//! | [`rng`] | seeded random streams, the only source of randomness | all |
//! | [`stats`] | compensated sums, histograms, goodness-of-fit tests, autocorrelation | all |
//! | [`mcmc`] | the Metropolis–Hastings [`Chain`](mcmc::chain::Chain), generic over its state, target and mutations, and how it records samples | 1, 2 |
//! | [`figures`] | the charts and the output files the binaries write | all |
//! | [`film`] | the RGB image that chapters 3 and 5 accumulate, compare and write | 3, 5 |
//! | [`two_state`] | two states, f(a) = 9, f(b) = 1 | 1 |
//! | [`one_dim`] | f(x) = (x − 0.5)² on [0, 1], mutate₁ and mutate₂ | 2 |
//! | [`motion_blur`] | a ray-traced scene L(u, v, t) and the chain that samples its image | 3 |
//! | [`exponential`] | exponentially distributed perturbation sizes, plugged into chapter 3's chain | 4 |
//! | [`render`] | chapter 5's renderer: geometry, scenes, BSDFs, lights, path vertices and the steps of a walk between them, path tracing and BDPT | 5 |
//! | [`mlt`] | Metropolis light transport: path space, Veach's mutations, the driver; primary sample space and its integrators (PSSMLT, multiplexed MLT) | 5 |
//! | [`app`] | what the binaries share (flags, output folder, progress) and one experiment per chapter | all |
//! | [`exercises`] | the checkers of the learners' answers in `chapters/exercises/`, and the `exercises` program that runs them | all |
//!
//! So chapter 3 knows nothing of chapter 5 (they share only [`film`]), chapter 4 plugs its
//! perturbation into chapter 3's chain through [`ImagePerturbation`](motion_blur::image_chain::ImagePerturbation),
//! and [`mlt`] builds on [`render`], never the other way.
//!
//! ## Where new code goes
//!
//! - **A mutation of light paths**: a file in [`mlt::mutations`] with a `propose` that
//!   returns its [`Transition`](mcmc::chain::Transition) densities, a variant of
//!   [`PathMutation`](mlt::driver::PathMutation) and a weight in
//!   [`MutationMix`](mlt::driver::MutationMix); its stationarity test goes in `tests/suite/`.
//! - **An unbiased integrator**: a file in [`render::integrators`], rendering a
//!   [`Scene`](render::scene::Scene) into a [`Film`](film::Film); the experiment of
//!   [`app::experiments::ch05`] selects it.
//! - **A mutation of a chapter 1–4 problem**: an implementation of
//!   [`Mutation`](mcmc::chain::Mutation) beside the problem it mutates.
//! - **A new chapter**: its problem module between [`exponential`] and [`render`] (or after
//!   [`mlt`] if it builds on it), its experiment in [`app::experiments`], its binary in
//!   `chapters/`, its page in `book/pages/` and its exercises: a checker module in
//!   [`exercises`] (its `EXERCISES`, one line in [`exercises::chapters`]), the learner's stub
//!   `chapters/exercises/chNN.rs`, its checker program in `chapters/exercises/checkers/` and
//!   its reference solution in `tests/exercise_solutions/`.

// The exercises' reference solutions name the crate `metropolis`, as a learner's file does
#[cfg(test)]
extern crate self as metropolis;

// Foundations
pub mod rng;

pub mod stats;

pub mod mcmc;

pub mod figures;

pub mod film;

// One module per chapter's problem
pub mod two_state;

pub mod one_dim;

pub mod motion_blur;

pub mod exponential;

pub mod render;

pub mod mlt;

// The programs
pub mod app;

pub mod exercises;

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;
    use std::path::{Path, PathBuf};

    /// Every `.rs` file under `dir`, recursively.
    fn sources(dir: &Path, files: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(dir).expect("src/ is readable") {
            let path = entry.expect("a readable entry").path();
            if path.is_dir() {
                sources(&path, files);
            } else if path.extension().is_some_and(|e| e == "rs") {
                files.push(path);
            }
        }
    }

    /// The names declared by `pub struct`, `pub enum`, `pub type` and `pub trait` in `text`.
    fn public_types(text: &str) -> Vec<&str> {
        let mut names = vec![];
        for keyword in ["pub struct ", "pub enum ", "pub type ", "pub trait "] {
            for (at, _) in text.match_indices(keyword) {
                let rest = &text[at + keyword.len()..];
                let end = rest
                    .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                    .unwrap_or(rest.len());
                if end > 0 {
                    names.push(&rest[..end]);
                }
            }
        }
        names
    }

    /// One name, one concept: no two public types of the library share a name, so that a
    /// name found in the docs or an error message says which chapter's type it is.
    #[test]
    fn no_two_public_types_share_a_name() {
        let mut files = vec![];
        sources(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("src"),
            &mut files,
        );
        assert!(files.len() > 50, "found only {} sources", files.len());
        let texts: Vec<(PathBuf, String)> = files
            .into_iter()
            .map(|f| {
                let text = std::fs::read_to_string(&f).expect("a readable source");
                (f, text)
            })
            .collect();
        let mut wherever: BTreeMap<&str, Vec<&Path>> = BTreeMap::new();
        for (file, text) in &texts {
            for name in public_types(text) {
                wherever.entry(name).or_default().push(file);
            }
        }
        let shared: Vec<_> = wherever.iter().filter(|(_, at)| at.len() > 1).collect();
        assert!(
            shared.is_empty(),
            "public types that share a name: {shared:?}"
        );
        // Split so that this file declares no such names itself
        let sample = concat!(
            "pub ",
            "struct A<T>; pub(crate) struct B; pub ",
            "enum C {}"
        );
        assert_eq!(public_types(sample), ["A", "C"]);
    }
}
