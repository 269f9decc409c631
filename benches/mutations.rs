//! Mutations per second of chapter 2's mix (10% mutate1, 90% mutate2, expected values into
//! a 50-bin histogram), next to the limit set by the random numbers alone, and what each
//! part of the library's step costs on top of the algorithm itself.
//!
//! - *RNG-bound limit*: three uniform draws per step (one to choose the mutation, one for
//!   the proposal, one for the accept test, as the chain draws them), each added into its
//!   own accumulator so that the loop waits on the generator and not on a chain of
//!   dependent additions.
//! - *Hand-written loops* with plain `f64` state and bins: with no recording at all (what
//!   the chain's serial dependency x → y → f(y) → accept → x costs), and with
//!   expected-values recording.
//! - *Four hand loops in turn*: four independent chains, each with its own stream and bins,
//!   stepped alternately in one loop, next to the limit for four streams. The processor can
//!   overlap their dependency chains; what they still cost is the arithmetic.
//! - *The library's pieces*, swapped into the hand loop one at a time: its [`Histogram`]
//!   (blocked compensated sums and counts per bin, checks for weights that are not numbers
//!   and samples outside the range); its [`acceptance`] (checks for NaN, zero and ranges
//!   where the ratio would lose digits); its per-mutation statistics. The last row has all
//!   three and matches the library chain. (The accept test is the hand loop's: one uniform
//!   on every step, accepted when it is below a.)
//! - *The library chain* itself, with expected-values and with plain recording.
//!
//! Every rate is measured [`repeats`] times, round-robin (this machine's speed wanders by
//! tens of percent over seconds, so each repeat sees all variants at about the same
//! speed), and the best of each is reported with its ratio to the first row's best.
//! Arguments choose the rows whose names contain them; the environment can shorten the
//! runs, e.g. for callgrind, and with `MUTATIONS_BENCH_SUMMARY` naming a file the table is
//! also written there as JSON (the date, the load average before and after, the steps and
//! repeats, and per row its key, name, rate and ratio), which the book quotes:
//!
//!     cargo bench --bench mutations
//!     MUTATIONS_BENCH_SUMMARY=book/pages/figures/speed/mutations.json cargo bench --bench mutations
//!     MUTATIONS_BENCH_STEPS=2000000 MUTATIONS_BENCH_REPEATS=1 valgrind --tool=callgrind \
//!         target/release/deps/mutations-* "library chain, expected"

mod common;

use std::hint::black_box;
use std::time::Instant;

use metropolis::mcmc::chain::{Transition, acceptance};
use metropolis::mcmc::recording::Recording;
use metropolis::one_dim::Strategy;
use metropolis::rng::{self, Rng};
use metropolis::stats::histogram::Histogram;
use metropolis::stats::sum::BlockedSum;

/// Steps per variant and run, unless `MUTATIONS_BENCH_STEPS` says otherwise (a few million
/// under callgrind).
fn steps() -> u64 {
    static STEPS: std::sync::OnceLock<u64> = std::sync::OnceLock::new();
    *STEPS.get_or_init(|| env_or("MUTATIONS_BENCH_STEPS", 20_000_000))
}

/// Runs of each variant, unless `MUTATIONS_BENCH_REPEATS` says otherwise.
fn repeats() -> usize {
    env_or("MUTATIONS_BENCH_REPEATS", 5)
}

fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    match std::env::var(name) {
        Ok(v) => v
            .parse()
            .unwrap_or_else(|_| panic!("{name}={v} is not a valid count")),
        Err(_) => default,
    }
}

/// Steps per second of `body`, which runs all [`steps`].
fn rate(body: impl FnOnce()) -> f64 {
    let t = Instant::now();
    body();
    steps() as f64 / t.elapsed().as_secs_f64()
}

fn chain_rate(recording: Recording) -> f64 {
    let mut chain = Strategy::mix(0.1, 0.1)
        .chain(recording, rng::stream(1, 0))
        .unwrap();
    let mut h = Histogram::new(0.0, 1.0, 50).unwrap();
    let r = rate(|| chain.run(steps(), &mut h));
    black_box(h.total_weight());
    r
}

/// The deck's f, inlined.
#[inline(always)]
fn f(x: f64) -> f64 {
    if (0.0..=1.0).contains(&x) {
        (x - 0.5) * (x - 0.5)
    } else {
        0.0
    }
}

/// The mix's proposal from `x`: which mutation (0: mutate1, 1: mutate2) and y.
#[inline(always)]
fn propose(x: f64, r: &mut Rng) -> (usize, f64) {
    if rng::uniform(r) < 0.1 {
        (0, rng::uniform(r))
    } else {
        (1, x + 0.1 * (rng::uniform(r) - 0.5))
    }
}

/// The chain written out by hand with no abstraction: plain f64 state, inlined f, plain
/// f64 bins (or none), one uniform drawn for every accept test.
fn hand_written_rate(record: bool) -> f64 {
    let mut r = rng::stream(1, 0);
    let mut bins = [0.0f64; 50];
    let (mut x, mut fx) = (0.3, f(0.3));
    let rate = rate(|| {
        for _ in 0..steps() {
            let (_, y) = propose(x, &mut r);
            let fy = f(y);
            let a = if fx == 0.0 { 1.0 } else { (fy / fx).min(1.0) };
            if record {
                bins[((x * 50.0) as usize).min(49)] += 1.0 - a;
                if a > 0.0 {
                    bins[((y * 50.0) as usize).min(49)] += a;
                }
            }
            if rng::uniform(&mut r) < a {
                x = y;
                fx = fy;
            }
        }
    });
    black_box((bins, x));
    rate
}

/// Chains run side by side in the interleaved variants.
const LANES: usize = 4;

/// [`LANES`] independent hand loops (own streams, own bins) advanced in turn, one step each
/// per round: the processor can overlap the lanes' dependency chains x → y → f(y) → accept
/// → x, so what remains is the arithmetic. Counts steps over all lanes.
fn interleaved_rate(record: bool) -> f64 {
    let mut r: [Rng; LANES] = std::array::from_fn(|k| rng::stream(1, k as u64));
    let mut bins = [[0.0f64; 50]; LANES];
    let mut x = [0.3; LANES];
    let mut fx = [f(0.3); LANES];
    let rate = rate(|| {
        for _ in 0..steps() / LANES as u64 {
            for k in 0..LANES {
                let (_, y) = propose(x[k], &mut r[k]);
                let fy = f(y);
                let a = if fx[k] == 0.0 {
                    1.0
                } else {
                    (fy / fx[k]).min(1.0)
                };
                if record {
                    bins[k][((x[k] * 50.0) as usize).min(49)] += 1.0 - a;
                    if a > 0.0 {
                        bins[k][((y * 50.0) as usize).min(49)] += a;
                    }
                }
                if rng::uniform(&mut r[k]) < a {
                    x[k] = y;
                    fx[k] = fy;
                }
            }
        }
    });
    black_box((bins, x));
    rate
}

/// Which of the library's pieces the hand loop uses.
#[derive(Clone, Copy)]
struct Pieces {
    histogram: bool,
    acceptance: bool,
    stats: bool,
}

/// The hand loop with expected values and the chosen library pieces.
fn pieces_rate(p: Pieces) -> f64 {
    let mut r = rng::stream(1, 0);
    let mut bins = [0.0f64; 50];
    let mut h = Histogram::new(0.0, 1.0, 50).unwrap();
    // proposals, accepted, sum of a, per mutation
    let mut stats = [(0u64, 0u64, BlockedSum::ZERO); 2];
    let (mut x, mut fx) = (0.3, f(0.3));
    let rate = rate(|| {
        for _ in 0..steps() {
            let (i, y) = propose(x, &mut r);
            let fy = f(y);
            let a = if p.acceptance {
                acceptance(fx, fy, Transition::Symmetric).unwrap_or(0.0)
            } else if fx == 0.0 {
                1.0
            } else {
                (fy / fx).min(1.0)
            };
            if p.stats {
                stats[i].0 += 1;
                stats[i].2.add(a);
            }
            if p.histogram {
                h.add(x, 1.0 - a);
                if a > 0.0 {
                    h.add(y, a);
                }
            } else {
                bins[((x * 50.0) as usize).min(49)] += 1.0 - a;
                if a > 0.0 {
                    bins[((y * 50.0) as usize).min(49)] += a;
                }
            }
            if rng::uniform(&mut r) < a {
                x = y;
                fx = fy;
                if p.stats {
                    stats[i].1 += 1;
                }
            }
        }
    });
    black_box((bins, &h, &stats, x));
    rate
}

fn rng_rate() -> f64 {
    let mut r = rng::stream(1, 0);
    let mut acc = [0.0; 3];
    let rate = rate(|| {
        for _ in 0..steps() {
            acc[0] += rng::uniform(&mut r);
            acc[1] += rng::uniform(&mut r);
            acc[2] += rng::uniform(&mut r);
        }
    });
    black_box(acc);
    rate
}

/// The limit for the interleaved variants: three uniforms per step from [`LANES`] streams
/// in turn.
fn interleaved_rng_rate() -> f64 {
    let mut r: [Rng; LANES] = std::array::from_fn(|k| rng::stream(1, k as u64));
    let mut acc = [[0.0; 3]; LANES];
    let rate = rate(|| {
        for _ in 0..steps() / LANES as u64 {
            for (r, acc) in r.iter_mut().zip(&mut acc) {
                acc[0] += rng::uniform(r);
                acc[1] += rng::uniform(r);
                acc[2] += rng::uniform(r);
            }
        }
    });
    black_box(acc);
    rate
}

/// A rate to measure: its key in the JSON summary, its name, and the run.
type Variant = (&'static str, &'static str, Box<dyn Fn() -> f64>);

/// The hand loop with the library pieces `p`, as a variant named `name`.
fn pieces(key: &'static str, name: &'static str, p: Pieces) -> Variant {
    (key, name, Box::new(move || pieces_rate(p)))
}

fn main() {
    let none = Pieces {
        histogram: false,
        acceptance: false,
        stats: false,
    };
    let variants: Vec<Variant> = vec![
        (
            "limit",
            "RNG-bound limit (3 uniforms/step)",
            Box::new(rng_rate),
        ),
        (
            "hand",
            "hand loop, no recording",
            Box::new(|| hand_written_rate(false)),
        ),
        (
            "hand_ev",
            "hand loop, expected values",
            Box::new(|| hand_written_rate(true)),
        ),
        pieces(
            "hand_ev_histogram",
            "  + library Histogram",
            Pieces {
                histogram: true,
                ..none
            },
        ),
        pieces(
            "hand_ev_acceptance",
            "  + library acceptance()",
            Pieces {
                acceptance: true,
                ..none
            },
        ),
        pieces(
            "hand_ev_statistics",
            "  + library statistics",
            Pieces {
                stats: true,
                ..none
            },
        ),
        pieces(
            "hand_ev_all",
            "  + all three",
            Pieces {
                histogram: true,
                acceptance: true,
                stats: true,
            },
        ),
        (
            "chain_ev",
            "library chain, expected values",
            Box::new(|| chain_rate(Recording::ExpectedValues)),
        ),
        (
            "chain_plain",
            "library chain, plain recording",
            Box::new(|| chain_rate(Recording::Plain)),
        ),
        (
            "limit_4",
            "RNG limit, 4 streams in turn",
            Box::new(interleaved_rng_rate),
        ),
        (
            "hand_4",
            "4 hand loops in turn, no recording",
            Box::new(|| interleaved_rate(false)),
        ),
        (
            "hand_ev_4",
            "4 hand loops in turn, expected values",
            Box::new(|| interleaved_rate(true)),
        ),
    ];
    let filter: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let variants: Vec<Variant> = variants
        .into_iter()
        .filter(|(_, n, _)| filter.is_empty() || filter.iter().any(|f| n.contains(f.as_str())))
        .collect();
    let load_before = common::load_average();
    let mut best = vec![0.0f64; variants.len()];
    for _ in 0..repeats() {
        for (b, (_, _, run)) in best.iter_mut().zip(&variants) {
            *b = b.max(run());
        }
    }
    println!(
        "ch02 mix, {} steps, best of {} (round-robin):",
        steps(),
        repeats()
    );
    let mut rows = Vec::new();
    for ((key, name, _), b) in variants.iter().zip(&best) {
        println!(
            "  {name:<40} {:>7.1} M steps/s  ({:.2}x slower than the limit)",
            b / 1e6,
            best[0] / b
        );
        rows.push(serde_json::json!({
            "key": key,
            "name": name.trim(),
            "m_steps_per_second": b / 1e6,
            "slower_than_first": best[0] / b,
        }));
    }
    if let Some(path) = std::env::var_os("MUTATIONS_BENCH_SUMMARY") {
        let json = serde_json::json!({
            "date": common::today(),
            "steps": steps(),
            "repeats": repeats(),
            "load_average_before": load_before,
            "load_average_after": common::load_average(),
            "rows": rows,
        });
        common::write_summary(std::path::Path::new(&path), &json);
    }
}
