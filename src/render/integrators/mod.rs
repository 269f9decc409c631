//! The unbiased integrators: unidirectional path tracing and bidirectional path tracing,
//! the render loop they share ([`image_render`]) and how their walks end ([`roulette`]).

pub mod bdpt;
pub mod image_render;
pub mod path_tracer;
pub mod roulette;
