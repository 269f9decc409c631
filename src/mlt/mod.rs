//! Chapter 5: Metropolis light transport. Path space as a chain's state, Veach's mutations,
//! and the driver that bootstraps and runs the chains into an image; primary sample space
//! as a chain's state, and the primary-sample integrators (PSSMLT, multiplexed MLT) on
//! bidirectional path tracing.

pub mod diagnosis;
pub mod driver;
pub mod mutations;
pub mod path_space;
pub mod primary_sample;
pub mod pssmlt;
