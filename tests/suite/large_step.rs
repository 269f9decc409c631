//! The large step (an independence proposal from BDPT): one step of it leaves the target
//! invariant (the paired Hotelling test of `tests/suite/perturbations.rs`), the density it reports
//! is the density it samples (an importance-sampling identity per path length), and a
//! deliberately wrong density fails both.
//!
//! **The density test.** If the large step proposes `y` with density `T(y)`, then
//! `E[lum f(y) / T(y) · 1(k(y) = k)] = b_k`, the share of the image carried by paths of `k`
//! edges, whatever `T` is, as long as it is the density actually sampled. BDPT's weighted
//! candidates estimate the same `b_k` independently. Per length, `z_k` is the difference
//! over its standard error; `Σ z_k²` is chi-square with one degree of freedom per length
//! under the hypothesis. False-alarm rate 1e-3, fixed seeds.

use crate::common::path_candidates::{bdpt_sample, image_region, scene, stationarity};
use crate::common::stats_table;
use metropolis::mcmc::chain::Transition;
use metropolis::mlt::driver::Bootstrap;
use metropolis::mlt::mutations::large_step::{LargeStep, StrategyTable};
use metropolis::mlt::path_space::{LightPath, PathSpace};
use metropolis::rng;
use metropolis::stats::gof::chi_square_p_value;

const ALPHA: f64 = 1e-3;
const SIZE: u32 = 16;
const DEPTH: u32 = 4;

/// The strategy table of a bootstrap of `n` samples.
fn table(space: &PathSpace, n: usize) -> StrategyTable {
    Bootstrap::run(space, n, 77, 0)
        .strategy_table(space)
        .expect("light reaches the camera")
}

fn path_length(x: &LightPath) -> usize {
    x.edges()
}

fn once(_: &LightPath) -> usize {
    1
}

/// Mean and standard error per path length of `lum f / T` over `n` large-step proposals.
fn importance_estimates(m: &LargeStep, n: u64, seed: u64, lengths: usize) -> Vec<(f64, f64)> {
    let (mut sum, mut sum2) = (vec![0.0; lengths], vec![0.0; lengths]);
    let mut r = rng::stream(seed, 0);
    let x = LightPath::default();
    let mut y = LightPath::default();
    for _ in 0..n {
        let t = m.propose(&x, &mut y, &mut r);
        if y.lum == 0.0 {
            continue;
        }
        let Transition::Densities { forward, .. } = t else {
            panic!("the large step reports densities");
        };
        assert!(forward.is_finite() && forward > 0.0, "{t:?}");
        let v = y.lum / forward;
        sum[y.edges()] += v;
        sum2[y.edges()] += v * v;
    }
    let nf = n as f64;
    (0..lengths)
        .map(|k| {
            let mean = sum[k] / nf;
            (mean, ((sum2[k] / nf - mean * mean).max(0.0) / nf).sqrt())
        })
        .collect()
}

/// Mean and standard error per path length of BDPT's weights (sample totals per length).
fn bdpt_estimates(space: &PathSpace, n: u64, seed: u64, lengths: usize) -> Vec<(f64, f64)> {
    let (mut sum, mut sum2) = (vec![0.0; lengths], vec![0.0; lengths]);
    let mut bufs = (Vec::new(), Vec::new());
    let mut per = vec![0.0; lengths];
    for i in 0..n {
        per.fill(0.0);
        bdpt_sample(space, seed, i, &mut bufs, &mut |x, w| per[x.edges()] += w);
        for k in 0..lengths {
            sum[k] += per[k];
            sum2[k] += per[k] * per[k];
        }
    }
    let nf = n as f64;
    (0..lengths)
        .map(|k| {
            let mean = sum[k] / nf;
            (mean, ((sum2[k] / nf - mean * mean).max(0.0) / nf).sqrt())
        })
        .collect()
}

/// `(Σ z_k², lengths, p)` of the large step's estimates against BDPT's.
fn density_test(m: &LargeStep, n: u64, seed: u64) -> (f64, usize, f64) {
    let lengths = m.space.max_vertices;
    let a = importance_estimates(m, n, seed, lengths);
    let b = bdpt_estimates(m.space, n / 4, seed + 1, lengths);
    let (mut chi2, mut dof) = (0.0, 0);
    for k in 1..lengths {
        let se2 = a[k].1.powi(2) + b[k].1.powi(2);
        if se2 > 0.0 {
            let z = (a[k].0 - b[k].0) / se2.sqrt();
            println!(
                "  k = {k}: large step {:.5} ± {:.5}, BDPT {:.5} ± {:.5}, z = {z:.2}",
                a[k].0, a[k].1, b[k].0, b[k].1
            );
            chi2 += z * z;
            dof += 1;
        }
    }
    (chi2, dof, chi_square_p_value(chi2, dof.max(1)).unwrap())
}

#[test]
fn large_step_proposes_with_the_density_it_reports() {
    for name in ["cornell-box", "cornell-glass"] {
        let scene = scene(name, SIZE);
        let space = PathSpace::new(&scene, Some(DEPTH));
        let m = LargeStep::new(&space, table(&space, 20_000));
        let (chi2, dof, p) = density_test(&m, 400_000, 5);
        println!("{name}, right T: chi2 = {chi2:.2} on {dof} dof, p = {p:.3e}");
        assert!(dof >= 4, "{dof} lengths");
        assert!(p > ALPHA, "{name}: chi2 = {chi2} on {dof} dof, p = {p:e}");
        stats_table::record(
            &format!("large_step_density_{name}"),
            stats_table::statistic(chi2, dof, p),
        );
    }
}

#[test]
fn large_step_with_a_strategy_left_out_of_its_density_fails_the_density_test() {
    let scene = scene("cornell-box", SIZE);
    let space = PathSpace::new(&scene, Some(DEPTH));
    let m = LargeStep {
        leave_out_strategy: Some(1),
        ..LargeStep::new(&space, table(&space, 20_000))
    };
    let (chi2, dof, p) = density_test(&m, 100_000, 6);
    println!("cornell-box, s = 1 left out: chi2 = {chi2:.2} on {dof} dof, p = {p:.3e}");
    assert!(p < 1e-6, "wrong T not caught: chi2 = {chi2} on {dof} dof");
    stats_table::record(
        "large_step_density_left_out",
        stats_table::statistic(chi2, dof, p),
    );
}

#[test]
fn large_step_is_stationary_on_both_scenes() {
    for (name, seed) in [("cornell-box", 11), ("cornell-glass", 12)] {
        let scene = scene(name, SIZE);
        let space = PathSpace::new(&scene, Some(DEPTH));
        let m = LargeStep::new(&space, table(&space, 20_000));
        let region = image_region(SIZE);
        let mut stats = serde_json::Map::new();
        for (what, key, bins, stat) in [
            (
                "pixel region",
                "pixel_region",
                16,
                &region as &dyn Fn(&LightPath) -> usize,
            ),
            (
                "path length",
                "path_length",
                space.max_vertices,
                &path_length,
            ),
        ] {
            let o = stationarity(&space, 60_000, seed, bins, stat, &once, &|x, y, r| {
                m.propose(x, y, r)
            });
            o.report(&format!("{name}, large step, {what}"));
            stats.insert(
                key.into(),
                stats_table::statistic(o.statistic, o.dof, o.p_value),
            );
            assert!(
                o.applicable == o.candidates,
                "the large step always applies"
            );
            assert!(
                o.accepted > 0.1 * o.candidates as f64,
                "almost nothing accepted"
            );
            assert!(o.p_value > ALPHA, "{name} {what}: {o:?}");
        }
        stats_table::record(&format!("large_step_stationarity_{name}"), stats.into());
    }
}

#[test]
fn large_step_with_a_strategy_left_out_breaks_stationarity() {
    let scene = scene("cornell-box", SIZE);
    let space = PathSpace::new(&scene, Some(DEPTH));
    let m = LargeStep {
        leave_out_strategy: Some(1),
        ..LargeStep::new(&space, table(&space, 20_000))
    };
    let o = stationarity(
        &space,
        30_000,
        13,
        space.max_vertices,
        &path_length,
        &once,
        &|x, y, r| m.propose(x, y, r),
    );
    o.report("cornell-box, large step with s = 1 left out, path length");
    assert!(o.p_value < 1e-6, "wrong T not caught: {o:?}");
    stats_table::record(
        "large_step_stationarity_left_out",
        serde_json::json!({
            "path_length": stats_table::statistic(o.statistic, o.dof, o.p_value),
        }),
    );
}

#[test]
fn a_large_step_from_a_path_no_strategy_makes_is_accepted_and_failures_are_zero() {
    // From a state the table cannot produce (T(x) = 0, here the empty path), any proposal
    // with light has reverse density 0 and is never accepted by the chain: it cannot come
    // back. A proposal that carries no light is a zero path with valid densities.
    let scene = scene("cornell-box", SIZE);
    let space = PathSpace::new(&scene, Some(DEPTH));
    let m = LargeStep::new(&space, table(&space, 5_000));
    let x = LightPath::default();
    let mut y = LightPath::default();
    let mut r = rng::stream(3, 0);
    let (mut zero, mut light) = (0, 0);
    for _ in 0..2000 {
        match m.propose(&x, &mut y, &mut r) {
            Transition::Densities { forward, reverse } if y.lum > 0.0 => {
                assert!(forward > 0.0 && forward.is_finite());
                assert_eq!(reverse, 0.0);
                light += 1;
            }
            Transition::Densities { forward, reverse } => {
                assert_eq!((forward, reverse), (1.0, 1.0));
                zero += 1;
            }
            t => panic!("{t:?}"),
        }
    }
    assert!(
        light > 100 && zero > 100,
        "{light} with light, {zero} without"
    );
}
