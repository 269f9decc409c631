//! Chapter 2's checker program: the answers in `chapters/exercises/ch02.rs` bound to the
//! library's checkers. Run it through `cargo run --release --bin exercises -- ch02`.

metropolis::exercise_checker!(
    ch02::OneDimAnswers: mutate2_density,
    mix_acceptance,
    record_expected,
    inverse_cdf,
    predicted_density
);
