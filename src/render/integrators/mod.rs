//! The unbiased integrators: unidirectional path tracing and bidirectional path tracing.

pub mod bdpt;
pub mod path_tracer;
