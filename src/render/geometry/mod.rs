//! Rays, triangles, the bounding volume hierarchy that intersects them, and the pinhole
//! camera.

pub mod bvh;
pub mod camera;
pub mod ray;
pub mod triangle;
