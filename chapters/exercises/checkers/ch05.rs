//! Chapter 5's checker program: the answers in `chapters/exercises/ch05.rs` bound to the
//! library's checkers. Run it through `cargo run --release --bin exercises -- ch05`.

metropolis::exercise_checker!(
    ch05::LightTransportAnswers:
    geometry_term,
    lambertian_pdf,
    light_pdf_solid_angle,
    splat,
    split_density,
    lens_offset,
    lens_offset_density
);
