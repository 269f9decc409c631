//! Chapter 5: Metropolis light transport. Path space as a chain's state, Veach's mutations,
//! and the driver that bootstraps and runs the chains into an image.

pub mod diagnosis;
pub mod driver;
pub mod mutations;
pub mod path_space;
