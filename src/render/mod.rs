//! Chapter 5's renderer: scenes of triangles with materials and area lights, BSDFs, path
//! vertices, the steps of the random walks between them, and the unbiased integrators (path
//! tracing, bidirectional path tracing) that MLT builds on and is compared with.

pub mod bsdf;
pub mod error;
pub mod geometry;
pub mod integrators;
pub mod light;
pub mod material;
pub mod sampler;
pub mod scene;
pub mod vertex;
pub mod walk;
