//! The chain at the edges: a target spanning 1e-300 to 1e300, a chain of 1e8 steps, and no
//! heap allocation per step.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use metropolis::mcmc::chain::{BoxedMutation, Chain};
use metropolis::mcmc::recording::{Discard, Recording, Tally};
use metropolis::one_dim::{self, Perturbation1D, Strategy, Uniform};
use metropolis::rng;
use metropolis::stats::histogram::Histogram;
use metropolis::two_state::{self, State};

/// Counts allocations per thread so that a test can assert a chain step makes none, while
/// the other tests allocate on their own threads. It is the allocator of the whole test
/// program (every file of tests/suite), at the cost of a thread-local count per allocation.
struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn allocations() -> u64 {
    ALLOCATIONS.with(|c| c.get())
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn a_step_allocates_nothing() {
    let mut chain = Strategy::mix(0.1, 0.1)
        .chain(Recording::ExpectedValues, rng::stream(1, 0))
        .unwrap();
    let mut h = Histogram::new(0.0, 1.0, 50).unwrap();
    chain.run(1000, &mut h);
    let before = allocations();
    chain.run(1_000_000, &mut h);
    let after = allocations();
    assert_eq!(after - before, 0, "allocations in 1e6 steps");
    // The counter works: a Vec allocates
    let v: Vec<u64> = std::hint::black_box(Vec::with_capacity(4));
    assert_eq!(allocations(), after + 1);
    drop(v);
}

#[test]
fn f_from_1e_minus_300_to_1e300() {
    // f(x) = 10^(600 x - 300) on [0, 1]: the pdf is c e^{c (x - 1)} with c = 600 ln 10 (the
    // mass below x = 0.98 is e^{-27.6}, negligible). Started at f = 1e-300 the chain must
    // climb without overflow, and 1 - x is then exponential with mean 1/c.
    let f = |x: &f64| {
        if (0.0..=1.0).contains(x) {
            10f64.powf(600.0 * x - 300.0)
        } else {
            0.0
        }
    };
    let muts: Vec<(f64, BoxedMutation<f64>)> = vec![
        (0.1, Box::new(Uniform)),
        (0.9, Box::new(Perturbation1D::new(0.002).unwrap())),
    ];
    let mut c = Chain::new(f, muts, 0.0, rng::stream(3, 0)).unwrap();
    c.set_recording(Recording::Plain);
    c.burn_in(100_000);
    let n = 1_000_000;
    let mut trace = Vec::with_capacity(n);
    for _ in 0..n {
        c.step(&mut Discard);
        trace.push(1.0 - *c.state());
    }
    assert!(trace.iter().all(|v| v.is_finite()));
    let invalid: u64 = c.stats().iter().map(|s| s.invalid).sum();
    assert_eq!(invalid, 0);
    let mean = trace.iter().sum::<f64>() / n as f64;
    let c_rate = 600.0 * std::f64::consts::LN_10;
    let ess = metropolis::stats::autocorr::effective_sample_size(&trace).unwrap();
    // sd of the mean of an exponential: (1/c) / sqrt(ESS); 5 sd: false alarm < 1e-6
    let bound = 5.0 / c_rate / ess.sqrt();
    assert!(
        (mean - 1.0 / c_rate).abs() < bound,
        "mean {mean}, want {} +- {bound}",
        1.0 / c_rate
    );
}

#[test]
fn a_hundred_million_steps_keep_exact_counts_and_sums() {
    // Mutation I with expected values: every step records weights (1 - a) and a, which
    // must add up to exactly one per step.
    let m = &two_state::deck_mutations()[0];
    let mut c = two_state::chain(m, State::A, Recording::ExpectedValues, rng::stream(4, 0));
    let mut tally = Tally::new(|x: &State| x.index(), 2);
    let n: u64 = 100_000_000;
    c.run(n, &mut tally);
    let s = &c.stats()[0];
    assert_eq!(s.proposals, n);
    assert_eq!(c.steps(), n);
    assert!(
        (tally.total() - n as f64).abs() < 1e-6,
        "total weight {}",
        tally.total()
    );
    // sd of the fraction with tau = 2.6: sqrt(0.09 * 2.6 / 1e8) = 4.8e-5; 5 sd.
    assert!(
        (tally.fraction(0) - 0.9).abs() < 2.4e-4,
        "{}",
        tally.fraction(0)
    );
}

#[test]
fn the_one_dimensional_target_is_zero_outside_and_finite_on_the_boundary() {
    assert_eq!(one_dim::f(&0.0), 0.25);
    assert_eq!(one_dim::f(&1.0), 0.25);
    assert_eq!(one_dim::f(&(1.0 + f64::EPSILON)), 0.0);
    assert_eq!(one_dim::f(&f64::NAN), 0.0);
    // A chain sitting exactly on the boundary keeps working.
    let mut chain = Strategy::mix(0.1, 0.1)
        .chain(Recording::Plain, rng::stream(5, 0))
        .unwrap();
    chain.reset(1.0).unwrap();
    let mut h = Histogram::new(0.0, 1.0, 10).unwrap();
    chain.run(1000, &mut h);
    assert_eq!(h.outside_count(), 0);
    assert_eq!(h.count(), 1000);
}

#[test]
fn an_mlt_step_allocates_nothing() {
    use metropolis::mlt::driver::{Bootstrap, PathMutation, PathTarget, mutations};
    use metropolis::mlt::path_space::PathSpace;
    // The glass scene, so that every mutation applies to some paths.
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-glass/scene.json");
    let scene = metropolis::render::scene::Scene::load(&path).unwrap();
    let space = PathSpace::new(&scene, None);
    let boot = Bootstrap::run(&space, 2000, 1, 0);
    let mut x0 = boot.draw(&space, [0.3, 0.6]).unwrap();
    x0.vertices.reserve(space.max_vertices);
    let all = metropolis::mlt::driver::MutationMix {
        multi_chain: 0.1,
        ..Default::default()
    };
    let mix: Vec<(f64, PathMutation)> = mutations(&space, &all, 0, None);
    assert_eq!(mix.len(), 5);
    let mut chain = Chain::new(PathTarget { min_edges: 0 }, mix, x0, rng::stream(2, 0)).unwrap();
    chain.set_recording(Recording::ExpectedValues);
    let mut film = metropolis::film::Film::new(128, 128).unwrap();
    let mut rec = metropolis::mlt::driver::FilmRecorder { film: &mut film };
    chain.run(1000, &mut rec);
    let before = allocations();
    chain.run(100_000, &mut rec);
    assert_eq!(allocations() - before, 0, "allocations in 1e5 MLT steps");
    // The chain moved with every mutation but the caustic and multi-chain perturbations,
    // which apply to few paths (one chain may never meet one).
    for (s, (_, m)) in chain
        .stats()
        .iter()
        .zip(mutations(&space, &Default::default(), 0, None))
    {
        use metropolis::mcmc::chain::Mutation;
        assert!(
            s.accepted > 0 || m.name() == "caustic perturbation",
            "{}",
            m.name()
        );
    }
}
