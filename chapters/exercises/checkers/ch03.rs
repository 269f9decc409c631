//! Chapter 3's checker program: the answers in `chapters/exercises/ch03.rs` bound to the
//! library's checkers. Run it through `cargo run --release --bin exercises -- ch03`.

metropolis::exercise_checker!(
    ch03::MotionBlurAnswers: sample_colour,
    ramp_b,
    perturb,
    perturbation_density,
    acceptance_rates
);
