//! Russian roulette: how every random walk of chapter 5's renderers ends (the path tracer's
//! camera paths, BDPT's camera and light subpaths, the walks that start MLT's chains).
//!
//! From [`ROULETTE_START`] bounces on, a walk continues with probability
//! `q = min(MAX_SURVIVAL, max channel of beta)` and divides its throughput `beta` by `q`
//! when it does: the estimate stays unbiased, and a walk whose throughput is still high
//! (a bright path, or one through glass) is rarely cut. The cap below one makes every walk
//! end, even in a closed box that loses no light, where `beta` never falls: there a walk
//! lasts about `1 / (1 - MAX_SURVIVAL)` bounces. The cap costs variance only where it
//! binds, where the albedo `ρ` exceeds it, and the variance stays finite while
//! `ρ² < MAX_SURVIVAL` (the weight grows as `(ρ / q)^k` and survives with `q^k`).
//! [`MAX_BOUNCES`] is a last guard far beyond any path that carries light.

use glam::DVec3;

use crate::rng::Sampler;

/// Bounces a walk makes before Russian roulette starts.
pub const ROULETTE_START: u32 = 3;

/// The largest survival probability: even a walk that loses no light ends with
/// probability `1 - MAX_SURVIVAL` at each bounce.
pub const MAX_SURVIVAL: f64 = 0.99;

/// The most bounces a walk ended by Russian roulette may make. A walk reaches it only in
/// a scene that reflects at least `MAX_SURVIVAL` of the light everywhere, and then with
/// probability below `MAX_SURVIVAL^(MAX_BOUNCES - ROULETTE_START)`, about 5e-5.
pub const MAX_BOUNCES: u32 = 1000;

// ANCHOR: roulette
/// Russian roulette after bounce number `bounces`: false if the walk ends here; true if it
/// continues, `beta` then divided by its survival probability. Before [`ROULETTE_START`]
/// bounces every walk continues (and draws no number from `sampler`); at [`MAX_BOUNCES`] every
/// walk ends. A NaN throughput ends the walk.
pub fn survives(beta: &mut DVec3, bounces: u32, sampler: &mut impl Sampler) -> bool {
    if bounces >= MAX_BOUNCES {
        return false;
    }
    if bounces < ROULETTE_START {
        return true;
    }
    let q = beta.max_element().min(MAX_SURVIVAL);
    // A NaN q (or a zero one) fails the comparison: the walk ends
    let survives = sampler.next_1d() < q;
    if survives {
        *beta /= q;
    }
    survives
}
// ANCHOR_END: roulette
