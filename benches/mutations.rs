//! Mutations per second of chapter 2's mix (10% mutate1, 90% mutate2, expected values into
//! a 50-bin histogram), next to the limit set by the random numbers alone: the same number
//! of uniform draws per step (one to choose the mutation, one for the proposal, one for the
//! accept test), summed so that the compiler cannot drop them. Both are measured in the
//! same run, several times, and the best of each is reported with their ratio.
//!
//!     cargo bench --bench mutations

use std::hint::black_box;
use std::time::Instant;

use metropolis::histogram::Histogram;
use metropolis::one_dim::Strategy;
use metropolis::recording::Recording;
use metropolis::rng;

const STEPS: u64 = 20_000_000;
const REPEATS: usize = 5;

fn chain_rate(recording: Recording) -> f64 {
    let mut chain = Strategy::mix(0.1, 0.1)
        .chain(recording, rng::stream(1, 0))
        .unwrap();
    let mut h = Histogram::new(0.0, 1.0, 50).unwrap();
    let t = Instant::now();
    chain.run(STEPS, &mut h);
    let s = t.elapsed().as_secs_f64();
    black_box(h.total_weight());
    STEPS as f64 / s
}

/// The same chain written out by hand with no abstraction (plain f64 state, inlined f,
/// plain f64 bins): what the algorithm itself costs, for comparison with the library chain.
fn hand_written_rate() -> f64 {
    let f = |x: f64| {
        if (0.0..=1.0).contains(&x) {
            (x - 0.5) * (x - 0.5)
        } else {
            0.0
        }
    };
    let mut r = rng::stream(1, 0);
    let mut bins = [0.0f64; 50];
    let mut x = 0.3;
    let mut fx = f(x);
    let t = Instant::now();
    for _ in 0..STEPS {
        let y = if rng::uniform(&mut r) < 0.1 {
            rng::uniform(&mut r)
        } else {
            x + 0.1 * (rng::uniform(&mut r) - 0.5)
        };
        let fy = f(y);
        let a = if fx == 0.0 { 1.0 } else { (fy / fx).min(1.0) };
        bins[((x * 50.0) as usize).min(49)] += 1.0 - a;
        if a > 0.0 {
            bins[((y * 50.0) as usize).min(49)] += a;
        }
        if rng::uniform(&mut r) < a {
            x = y;
            fx = fy;
        }
    }
    let s = t.elapsed().as_secs_f64();
    black_box(bins);
    STEPS as f64 / s
}

fn rng_rate() -> f64 {
    let mut r = rng::stream(1, 0);
    let t = Instant::now();
    let mut acc = 0.0;
    for _ in 0..STEPS {
        acc += rng::uniform(&mut r);
        acc += rng::uniform(&mut r);
        acc += rng::uniform(&mut r);
    }
    let s = t.elapsed().as_secs_f64();
    black_box(acc);
    STEPS as f64 / s
}

fn main() {
    let best = |f: &dyn Fn() -> f64| (0..REPEATS).map(|_| f()).fold(0.0, f64::max);
    let limit = best(&rng_rate);
    let ev = best(&|| chain_rate(Recording::ExpectedValues));
    let plain = best(&|| chain_rate(Recording::Plain));
    let hand = best(&hand_written_rate);
    println!("ch02 mix, {STEPS} steps, best of {REPEATS}:");
    println!(
        "  RNG-bound limit (3 uniforms/step): {:>7.1} M steps/s",
        limit / 1e6
    );
    println!(
        "  chain, expected values:            {:>7.1} M steps/s  ({:.2}x slower than the limit)",
        ev / 1e6,
        limit / ev
    );
    println!(
        "  hand-written loop, no abstraction: {:>7.1} M steps/s  ({:.2}x slower than the limit)",
        hand / 1e6,
        limit / hand
    );
    println!(
        "  chain, plain recording:            {:>7.1} M steps/s  ({:.2}x slower than the limit)",
        plain / 1e6,
        limit / plain
    );
}
