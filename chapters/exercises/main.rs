//! Checks the learner's answers to the exercises in `chapters/exercises/chNN.rs`.
//!
//!     cargo run --release --bin exercises            # every chapter
//!     cargo run --release --bin exercises -- ch03    # one chapter

mod ch01;
mod ch02;
mod ch03;
mod ch04;
mod ch05;

use clap::Parser;
use metropolis::exercises::{self, Exercise};

/// Check your answers to the book's exercises.
#[derive(Parser)]
#[command(version)]
struct Args {
    /// Chapters to check (ch01, ch02, ch03, ch04, ch05); all if none given.
    #[arg(value_parser = ["ch01", "ch02", "ch03", "ch04", "ch05"])]
    chapters: Vec<String>,
}

fn chapter(name: &str) -> Vec<Exercise> {
    match name {
        "ch01" => exercises::ch01::exercises(
            ch01::acceptance,
            ch01::accept,
            ch01::balance_flows,
            ch01::acceptance_rate,
        ),
        "ch02" => exercises::ch02::exercises(
            ch02::mutate2_density,
            ch02::mix_acceptance,
            ch02::record_expected,
            ch02::inverse_cdf,
            ch02::predicted_density,
        ),
        "ch03" => exercises::ch03::exercises(
            ch03::sample_colour,
            ch03::ramp_b,
            ch03::perturb,
            ch03::perturbation_density,
            ch03::acceptance_rates,
        ),
        "ch04" => exercises::ch04::exercises(
            ch04::sample_radius,
            ch04::offset_density,
            ch04::disc_acceptance,
        ),
        "ch05" => exercises::ch05::exercises(
            ch05::geometry_term,
            ch05::splat,
            ch05::split_density,
            ch05::lens_offset,
            ch05::lens_offset_density,
        ),
        _ => unreachable!("clap restricts the chapter names"),
    }
}

fn main() {
    let args = Args::parse();
    let names: Vec<String> = if args.chapters.is_empty() {
        vec![
            "ch01".into(),
            "ch02".into(),
            "ch03".into(),
            "ch04".into(),
            "ch05".into(),
        ]
    } else {
        // Each chapter once, in the order first named
        let mut names = args.chapters;
        let mut seen = std::collections::HashSet::new();
        names.retain(|n| seen.insert(n.clone()));
        names
    };
    let (mut passed, mut total) = (0, 0);
    for name in &names {
        println!("{name} (chapters/exercises/{name}.rs):");
        let ex = chapter(name);
        total += ex.len();
        passed += exercises::report(&ex);
    }
    println!("{passed} of {total} exercises pass");
    if passed < total {
        std::process::exit(1);
    }
}
