//! Chapter 4's checker program: the answers in `chapters/exercises/ch04.rs` bound to the
//! library's checkers. Run it through `cargo run --release --bin exercises -- ch04`.

metropolis::exercise_checker!(ch04::ExponentialAnswers: sample_radius, offset_density, disc_acceptance);
