//! Chapter 3: motion blur. A small ray-traced scene of moving spheres, L(u, v, t), and the
//! Metropolis chain that samples an image of it.

pub mod image_chain;
pub mod scene;
