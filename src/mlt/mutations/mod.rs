//! Veach's mutations of a light path: the bidirectional mutation, the lens, caustic and
//! multi-chain perturbations, and the lens subpath mutation.

pub mod bidirectional;
pub mod caustic;
pub mod large_step;
pub mod lens;
pub mod lens_subpath;
pub mod multi_chain;
