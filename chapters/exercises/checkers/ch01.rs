//! Chapter 1's checker program: the answers in `chapters/exercises/ch01.rs` bound to the
//! library's checkers. Run it through `cargo run --release --bin exercises -- ch01`.

metropolis::exercise_checker!(ch01::TwoStateAnswers: acceptance, accept, balance_flows, acceptance_rate);
