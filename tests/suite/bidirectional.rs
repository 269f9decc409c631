//! The bidirectional mutation's verification: one step of it leaves the path-space target
//! invariant (a paired Hotelling test on path statistics, for the right transition density
//! and a deliberately wrong one), the transition density it reports is the density it
//! samples (a chi-square test of where the one replaced vertex lands), and the extremes
//! (coincident vertices, a long chain, a scene without light) stay finite or give errors.

use std::sync::atomic::AtomicBool;

use crate::common::path_candidates::bdpt_sample;
use crate::common::stats_table;

use glam::DVec3;
use metropolis::mcmc::chain::{Chain, Transition, acceptance};
use metropolis::mcmc::recording::Recorder;
use metropolis::mlt::driver::{MltConfig, PathMutation, PathTarget, render_mlt};
use metropolis::mlt::mutations::bidirectional::Bidirectional;
use metropolis::mlt::path_space::{LightPath, PathSpace};
use metropolis::render::scene::{Scene, SceneDescription};
use metropolis::render::vertex::Vertex;
use metropolis::rng;
use metropolis::stats::gof;
use rayon::prelude::*;

/// A scene of `scenes/` with its camera at `size` × `size` pixels.
fn scene(name: &str, size: u32) -> Scene {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name);
    let mut d = SceneDescription::from_file(&dir.join("scene.json")).unwrap();
    d.resolution = [size, size];
    Scene::from_description(&d, &dir, name).unwrap()
}

// ---------------------------------------------------------------------------------------
// 1. Stationarity on path space.
// ---------------------------------------------------------------------------------------

/// The path statistics compared before and after the step, each a bin index.
const STATS: [&str; 3] = ["pixel region (4x4)", "path length", "first bounce surface"];

/// The bins of the three statistics (the surface bins are material × dominant normal axis).
fn bins(space: &PathSpace) -> [usize; 3] {
    [16, space.max_vertices - 1, 6 * space.scene.materials.len()]
}

/// The bin of each statistic for the path `x`.
fn stat_bins(space: &PathSpace, x: &LightPath) -> [usize; 3] {
    let cam = &space.scene.camera;
    let (w, h) = (cam.width() as f64, cam.height() as f64);
    let gx = ((x.image.0 / w * 4.0) as usize).min(3);
    let gy = ((x.image.1 / h * 4.0) as usize).min(3);
    let length = x.edges().clamp(1, space.max_vertices - 1) - 1;
    let v = &x.vertices[1];
    let n = v.n_geo;
    let axis = (0..3)
        .max_by(|&a, &b| n[a].abs().total_cmp(&n[b].abs()))
        .unwrap();
    let face = 2 * axis + usize::from(n[axis] < 0.0);
    let surface = 6 * v.material.unwrap_or(0) as usize + face;
    [gy * 4 + gx, length, surface]
}

/// Hotelling's `T² = Dᵀ S⁻¹ D` of paired differences with sum `d` and matrix of sums of
/// products `s`, on the directions `S` actually spans (an LDLᵀ factorisation that drops
/// pivots below 1e-10 of the largest diagonal: the bins' differences sum to zero, so one
/// direction always goes). Returns `(T², degrees of freedom)`.
fn hotelling(d: &[f64], s: &[Vec<f64>]) -> (f64, usize) {
    let b = d.len();
    let max_diag = (0..b).map(|i| s[i][i]).fold(0.0, f64::max);
    let mut a: Vec<Vec<f64>> = s.to_vec();
    let mut z = d.to_vec();
    let (mut t2, mut rank) = (0.0, 0);
    for k in 0..b {
        let pivot = a[k][k];
        if pivot.is_nan() || pivot <= 1e-10 * max_diag {
            continue;
        }
        rank += 1;
        t2 += z[k] * z[k] / pivot;
        let row_k = a[k].clone();
        for i in k + 1..b {
            let f = a[i][k] / pivot;
            if f == 0.0 {
                continue;
            }
            z[i] -= f * z[k];
            for (aij, akj) in a[i][k + 1..].iter_mut().zip(&row_k[k + 1..]) {
                *aij -= f * akj;
            }
        }
    }
    (t2, rank)
}

/// The paired sums of one run: per statistic `D = Σ d_i` and `S = Σ d_i d_iᵀ`, with
/// `d_i = Σ_paths w a (onehot(stat(y)) - onehot(stat(x)))` over the paths of BDPT sample `i`.
struct Paired {
    d: Vec<Vec<f64>>,
    s: Vec<Vec<Vec<f64>>>,
    proposals: u64,
    accepted_weight: f64,
    total_weight: f64,
    specular_weight: f64,
    nan: u64,
}

impl Paired {
    fn new(bins: [usize; 3]) -> Paired {
        Paired {
            d: bins.iter().map(|&b| vec![0.0; b]).collect(),
            s: bins.iter().map(|&b| vec![vec![0.0; b]; b]).collect(),
            proposals: 0,
            accepted_weight: 0.0,
            total_weight: 0.0,
            specular_weight: 0.0,
            nan: 0,
        }
    }

    fn merge(&mut self, o: &Paired) {
        for q in 0..3 {
            for (a, b) in self.d[q].iter_mut().zip(&o.d[q]) {
                *a += b;
            }
            for (ra, rb) in self.s[q].iter_mut().zip(&o.s[q]) {
                for (a, b) in ra.iter_mut().zip(rb) {
                    *a += b;
                }
            }
        }
        self.proposals += o.proposals;
        self.accepted_weight += o.accepted_weight;
        self.total_weight += o.total_weight;
        self.specular_weight += o.specular_weight;
        self.nan += o.nan;
    }
}

/// Runs one step of `mutation` from every BDPT candidate of samples `0..n` and returns the
/// paired sums, samples summed in index order (deterministic whatever the threads).
fn one_step(space: &PathSpace, mutation: &Bidirectional, n: u64, seed: u64) -> Paired {
    let nb = bins(space);
    let chunk = 1024u64;
    let parts: Vec<Paired> = (0..n.div_ceil(chunk))
        .into_par_iter()
        .map(|c| {
            let mut part = Paired::new(nb);
            let mut y = LightPath::default();
            let mut di: Vec<Vec<f64>> = nb.iter().map(|&b| vec![0.0; b]).collect();
            let mut bufs = (Vec::new(), Vec::new());
            for i in c * chunk..((c + 1) * chunk).min(n) {
                for v in di.iter_mut() {
                    v.fill(0.0);
                }
                let mut r = rng::stream(seed ^ 0x5eed, i);
                bdpt_sample(space, seed, i, &mut bufs, &mut |x, w| {
                    let t = mutation.propose(x, &mut y, &mut r);
                    part.proposals += 1;
                    if let Transition::Densities { forward, reverse } = t
                        && (forward.is_nan() || reverse.is_nan())
                    {
                        part.nan += 1;
                    }
                    let a = acceptance(x.lum, y.lum, t).unwrap_or(0.0);
                    part.total_weight += w;
                    if x.vertices.iter().any(|v| v.delta) {
                        part.specular_weight += w;
                    }
                    if a > 0.0 {
                        part.accepted_weight += w * a;
                        let (bx, by) = (stat_bins(space, x), stat_bins(space, &y));
                        for q in 0..3 {
                            di[q][by[q]] += w * a;
                            di[q][bx[q]] -= w * a;
                        }
                    }
                });
                for q in 0..3 {
                    let b = nb[q];
                    for j in 0..b {
                        part.d[q][j] += di[q][j];
                        if di[q][j] != 0.0 {
                            for k in 0..b {
                                part.s[q][j][k] += di[q][j] * di[q][k];
                            }
                        }
                    }
                }
            }
            part
        })
        .collect();
    let mut all = Paired::new(nb);
    for p in &parts {
        all.merge(p);
    }
    all
}

/// `(T², dof, p)` of each statistic.
fn stationarity_tests(p: &Paired) -> Vec<(f64, usize, f64)> {
    (0..3)
        .map(|q| {
            let (t2, dof) = hotelling(&p.d[q], &p.s[q]);
            let pv = gof::chi_square_p_value(t2, dof.max(1)).unwrap();
            (t2, dof, pv)
        })
        .collect()
}

fn report(label: &str, p: &Paired, tests: &[(f64, usize, f64)]) {
    println!(
        "{label}: {} proposals, weighted acceptance {:.3}",
        p.proposals,
        p.accepted_weight / p.total_weight
    );
    for (q, (t2, dof, pv)) in tests.iter().enumerate() {
        println!(
            "  {:<22} T2 = {t2:9.2} on {dof:2} dof, p = {pv:.3e}",
            STATS[q]
        );
    }
}

/// Writes the stationarity tests' statistics of a run of `samples` BDPT samples as the
/// book's table `name` (see [`stats_table`]).
fn record_stationarity(name: &str, samples: u64, tests: &[(f64, usize, f64)]) {
    let keys = ["pixel_region", "path_length", "first_bounce_surface"];
    let mut table = serde_json::Map::new();
    table.insert("samples".into(), samples.into());
    for (key, &(t2, dof, p)) in keys.iter().zip(tests) {
        table.insert(key.to_string(), stats_table::statistic(t2, dof, p));
    }
    stats_table::record(name, table.into());
}

/// False-alarm rate per statistic of the stationarity tests.
const ALPHA: f64 = 1e-3;

/// From BDPT's weighted candidates (expectation `lum(f)`), one step of the mutation must
/// leave the weighted distribution of pixel region, path length and first-bounce surface
/// unchanged: Hotelling's T² of the paired differences against chi-square, alpha 1e-3 each.
#[test]
fn one_step_keeps_the_cornell_box_path_distribution() {
    let scene = scene("cornell-box", 16);
    let space = PathSpace::new(&scene, Some(4));
    let mutation = Bidirectional::new(&space);
    let start = std::time::Instant::now();
    let samples = 600_000;
    let p = one_step(&space, &mutation, samples, 1);
    let tests = stationarity_tests(&p);
    report("cornell-box, right T", &p, &tests);
    println!("  {:.1} s", start.elapsed().as_secs_f64());
    assert_eq!(p.nan, 0, "NaN transition densities");
    assert!(
        p.accepted_weight > 0.05 * p.total_weight,
        "almost nothing accepted"
    );
    for (q, &(t2, dof, pv)) in tests.iter().enumerate() {
        assert!(dof >= 3, "{}: only {dof} dof", STATS[q]);
        assert!(
            pv > ALPHA,
            "{}: T2 = {t2} on {dof} dof, p = {pv:e}",
            STATS[q]
        );
    }
    record_stationarity("bidirectional_stationarity_cornell-box", samples, &tests);
}

/// The same on the box with a glass sphere: specular vertices, generated from either side
/// (3.6% of the weight is on paths through the glass).
#[test]
fn one_step_keeps_the_cornell_glass_path_distribution() {
    let scene = scene("cornell-glass", 16);
    let space = PathSpace::new(&scene, Some(4));
    let mutation = Bidirectional::new(&space);
    let start = std::time::Instant::now();
    let samples = 200_000;
    let p = one_step(&space, &mutation, samples, 2);
    let tests = stationarity_tests(&p);
    report("cornell-glass, right T", &p, &tests);
    let specular = p.specular_weight / p.total_weight;
    println!(
        "  {specular:.3} of the weight on paths through glass, {:.1} s",
        start.elapsed().as_secs_f64()
    );
    assert!(specular > 0.01, "the glass is hardly covered: {specular}");
    assert_eq!(p.nan, 0, "NaN transition densities");
    assert!(
        p.accepted_weight > 0.05 * p.total_weight,
        "almost nothing accepted"
    );
    for (q, &(t2, dof, pv)) in tests.iter().enumerate() {
        assert!(
            pv > ALPHA,
            "{}: T2 = {t2} on {dof} dof, p = {pv:e}",
            STATS[q]
        );
    }
    record_stationarity("bidirectional_stationarity_cornell-glass", samples, &tests);
}

/// Leaving the split with no camera-side vertex (all new vertices grown from the light) out
/// of `T` must be caught: p < 1e-6 for path length and pixel region (their T² is in the
/// hundreds at this size).
#[test]
fn one_step_with_the_light_split_left_out_breaks_stationarity() {
    let scene = scene("cornell-box", 16);
    let space = PathSpace::new(&scene, Some(4));
    let mutation = Bidirectional {
        leave_out_split: Some(0),
        ..Bidirectional::new(&space)
    };
    let samples = 40_000;
    let p = one_step(&space, &mutation, samples, 3);
    let tests = stationarity_tests(&p);
    report("cornell-box, split 0 left out", &p, &tests);
    for q in [0, 1] {
        let (t2, dof, pv) = tests[q];
        assert!(
            pv < 1e-6,
            "{}: wrong T not caught: T2 = {t2} on {dof} dof, p = {pv:e}",
            STATS[q]
        );
    }
    record_stationarity("bidirectional_stationarity_split_left_out", samples, &tests);
}

// ---------------------------------------------------------------------------------------
// 2. The transition density.
// ---------------------------------------------------------------------------------------

// ---------------------------------------------------------------------------------------
// 3. Extremes.
// ---------------------------------------------------------------------------------------
/// The vertex where the ray from `from` towards `target` first meets the scene.
fn hit_towards(space: &PathSpace, from: &Vertex, target: DVec3) -> Vertex {
    let v = space
        .trace(from, (target - from.p).normalize())
        .expect("the ray hits the box");
    assert!(
        (v.p - target).length() < 1e-6,
        "{target} is hidden from {}: hit {}",
        from.p,
        v.p
    );
    v
}

/// The fixed path of the density check: camera → floor → red wall → light (three edges,
/// all diffuse, every edge unblocked).
fn floor_wall_light(space: &PathSpace) -> LightPath {
    let x0 = Vertex::camera(space.scene.camera.origin());
    let x1 = hit_towards(space, &x0, DVec3::new(-0.3, -1.0, 0.6));
    let x2 = hit_towards(space, &x1, DVec3::new(-1.0, 0.2, 0.6));
    let x3 = hit_towards(space, &x2, DVec3::new(0.0, 0.99, 0.0));
    let mut x = LightPath {
        vertices: vec![x0, x1, x2, x3],
        ..LightPath::default()
    };
    assert!(space.end_on_light(&mut x.vertices));
    space.evaluate(&mut x);
    assert!(x.lum > 0.0, "the fixed path carries light");
    x
}

/// Cells per triangle edge: each scene triangle is cut into `CUTS²` cells.
const CUTS: usize = 3;
/// Cell slots per triangle (`(i, j, upper)` of the `CUTS × CUTS` grid of barycentric squares).
const SLOTS: usize = 2 * CUTS * CUTS;

/// The cell slot of the point `p` on `tri`: its barycentric coordinates `(b1, b2)` (along
/// `p1 - p0` and `p2 - p0`) on a `CUTS × CUTS` grid, each square cut along its diagonal.
fn cell_slot(tri: &metropolis::render::geometry::triangle::Triangle, p: DVec3) -> usize {
    let (e1, e2, q) = (tri.p[1] - tri.p[0], tri.p[2] - tri.p[0], p - tri.p[0]);
    let (a, b, c) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
    let (r1, r2) = (q.dot(e1), q.dot(e2));
    let det = a * c - b * b;
    let b1 = ((c * r1 - b * r2) / det).clamp(0.0, 1.0) * CUTS as f64;
    let b2 = ((a * r2 - b * r1) / det).clamp(0.0, 1.0) * CUTS as f64;
    let (i, j) = ((b1 as usize).min(CUTS - 1), (b2 as usize).min(CUTS - 1));
    let upper = usize::from(b1 - i as f64 + b2 - j as f64 > 1.0);
    (i * CUTS + j) * 2 + upper
}

/// Quadrature points per cell edge: each cell's integral is the mean over the centroids of
/// its `QUAD²` sub-triangles times its area. Shadow edges cross the cells, so the midpoint
/// rule converges slowly: at 16 the expected count of vertex 2's cells was 0.6% high
/// (3 standard errors at 4M proposals); at 48 it is within 0.05% of the counts.
const QUAD: usize = 48;

/// The barycentric corners `(b1, b2)` of cell `slot` (empty if it lies outside the triangle).
fn cell_corners(slot: usize) -> Option<[(f64, f64); 3]> {
    let (ij, upper) = (slot / 2, slot % 2 == 1);
    let (i, j) = ((ij / CUTS) as f64, (ij % CUTS) as f64);
    if i + j > (CUTS - 1) as f64 || (upper && i + j == (CUTS - 1) as f64) {
        return None;
    }
    let n = CUTS as f64;
    Some(if upper {
        [
            ((i + 1.0) / n, j / n),
            ((i + 1.0) / n, (j + 1.0) / n),
            (i / n, (j + 1.0) / n),
        ]
    } else {
        [
            (i / n, j / n),
            ((i + 1.0) / n, j / n),
            (i / n, (j + 1.0) / n),
        ]
    })
}

/// The centroids of the `QUAD²` sub-triangles of the triangle with corners `c`.
fn quadrature_points(c: [(f64, f64); 3], quad: usize) -> Vec<(f64, f64)> {
    let lerp = |u: f64, v: f64| {
        (
            c[0].0 + u * (c[1].0 - c[0].0) + v * (c[2].0 - c[0].0),
            c[0].1 + u * (c[1].1 - c[0].1) + v * (c[2].1 - c[0].1),
        )
    };
    let q = quad as f64;
    let mut pts = Vec::with_capacity(quad * quad);
    for i in 0..quad {
        for j in 0..quad - i {
            let (i, j) = (i as f64, j as f64);
            pts.push(lerp((i + 1.0 / 3.0) / q, (j + 1.0 / 3.0) / q));
            if i + j < q - 1.0 {
                pts.push(lerp((i + 2.0 / 3.0) / q, (j + 2.0 / 3.0) / q));
            }
        }
    }
    pts
}

/// `T(x → y)` (area measure at the new vertex) by each of `ms` for `y` = `x` with vertex `j`
/// moved to `p` on triangle `tri`, zero where the proposal could not make it (hidden from a
/// neighbour, no light carried).
fn density_at(ms: &[&Bidirectional], x: &LightPath, j: usize, tri: u32, p: DVec3) -> Vec<f64> {
    let space = ms[0].space;
    let zero = vec![0.0; ms.len()];
    let from = &x.vertices[j - 1];
    let Some(v) = space.trace(from, (p - from.p).normalize()) else {
        return zero;
    };
    if v.triangle != Some(tri) || (v.p - p).length() > 1e-7 {
        return zero;
    }
    if !space.visible(&v, &x.vertices[j + 1]) {
        return zero;
    }
    let mut y = x.clone();
    y.vertices[j] = v;
    space.evaluate(&mut y);
    if y.lum == 0.0 {
        return zero;
    }
    ms.iter()
        .map(|m| match m.densities(x, &y, j - 1, 2, 2) {
            Transition::Densities { forward, .. } => forward,
            Transition::Symmetric => panic!("the bidirectional mutation is not symmetric"),
        })
        .collect()
}

/// The probability, by each of `ms`'s densities, that a proposal from `x` moves vertex `j`
/// (and only it) into each cell: `∫_cell T(x → y) dA` by the midpoint rule on `quad²`
/// sub-triangles, cells in slot order triangle by triangle.
fn cell_probabilities(
    ms: &[&Bidirectional],
    x: &LightPath,
    j: usize,
    quad: usize,
) -> Vec<Vec<f64>> {
    let tris = ms[0].space.scene.bvh.triangles();
    let per_cell: Vec<Vec<f64>> = (0..tris.len() * SLOTS)
        .into_par_iter()
        .map(|cell| {
            let (t, slot) = (cell / SLOTS, cell % SLOTS);
            let mut sum = vec![0.0; ms.len()];
            let Some(c) = cell_corners(slot) else {
                return sum;
            };
            let tri = &tris[t];
            let pts = quadrature_points(c, quad);
            for &(b1, b2) in &pts {
                let p = tri.point([1.0 - b1 - b2, b1, b2]);
                for (s, d) in sum.iter_mut().zip(density_at(ms, x, j, t as u32, p)) {
                    *s += d;
                }
            }
            let scale = tri.area() / (CUTS * CUTS) as f64 / pts.len() as f64;
            sum.iter().map(|s| s * scale).collect()
        })
        .collect();
    (0..ms.len())
        .map(|k| per_cell.iter().map(|c| c[k]).collect())
        .collect()
}

/// Proposes `n` paths from `x` and counts, for `j` = 1 and 2, the proposals that moved
/// vertex `j` only, by the cell it landed in.
fn replaced_vertex_counts(m: &Bidirectional, x: &LightPath, n: u64, seed: u64) -> [Vec<f64>; 2] {
    let tris = m.space.scene.bvh.triangles();
    let cells = tris.len() * SLOTS;
    let chunk = 8192u64;
    let parts: Vec<[Vec<f64>; 2]> = (0..n.div_ceil(chunk))
        .into_par_iter()
        .map(|c| {
            let mut counts = [vec![0.0; cells], vec![0.0; cells]];
            let mut y = LightPath::default();
            let mut r = rng::stream(seed, c);
            for _ in c * chunk..((c + 1) * chunk).min(n) {
                m.propose(x, &mut y, &mut r);
                if y.lum == 0.0 || y.vertices.len() != 4 || y.vertices[3].p != x.vertices[3].p {
                    continue;
                }
                let moved: Vec<usize> = (1..3)
                    .filter(|&j| y.vertices[j].p != x.vertices[j].p)
                    .collect();
                if let [j] = moved[..] {
                    let v = &y.vertices[j];
                    let t = v.triangle.expect("a surface vertex") as usize;
                    counts[j - 1][t * SLOTS + cell_slot(&tris[t], v.p)] += 1.0;
                }
            }
            counts
        })
        .collect();
    let mut all = [vec![0.0; cells], vec![0.0; cells]];
    for p in &parts {
        for j in 0..2 {
            for (a, b) in all[j].iter_mut().zip(&p[j]) {
                *a += b;
            }
        }
    }
    all
}

/// Pearson's test of the cell counts (plus "everything else") against the density's
/// probabilities.
fn density_test(counts: &[f64], probs: &[f64], n: u64) -> gof::ChiSquare {
    let inside: f64 = probs.iter().sum();
    assert!(inside < 1.0, "cell probabilities sum to {inside} > 1");
    let mut obs = counts.to_vec();
    obs.push(n as f64 - counts.iter().sum::<f64>());
    let mut p = probs.to_vec();
    p.push(1.0 - inside);
    gof::chi_square(&obs, &p, n as f64).unwrap()
}

/// From the fixed path camera → floor → red wall → light, the proposals that moved vertex 1
/// (or 2) and nothing else land in the cells of the scene's triangles with the probabilities
/// `∫_cell T(x → y) dA` of the reported density (Pearson, alpha 1e-3 each); the density
/// with the light split left out must fail (p < 1e-6).
#[test]
fn replaced_vertex_lands_by_the_reported_density() {
    let scene = scene("cornell-box", 16);
    let space = PathSpace::new(&scene, Some(4));
    let x = floor_wall_light(&space);
    let right = Bidirectional::new(&space);
    let wrong = Bidirectional {
        leave_out_split: Some(0),
        ..Bidirectional::new(&space)
    };
    let (n, seed) = (4_000_000, 21);
    let start = std::time::Instant::now();
    let counts = replaced_vertex_counts(&right, &x, n, seed);
    let mut table = serde_json::Map::new();
    table.insert("proposals".into(), n.into());
    for j in 1..3 {
        let c = &counts[j - 1];
        let [right_p, wrong_p]: [Vec<f64>; 2] = cell_probabilities(&[&right, &wrong], &x, j, QUAD)
            .try_into()
            .unwrap();
        let ok = density_test(c, &right_p, n);
        let bad = density_test(c, &wrong_p, n);
        println!(
            "vertex {j}: {} moved (expected {:.0}); right T: chi2 = {:.1} on {} dof, p = {:.3e}; \
             split 0 left out: chi2 = {:.1}, p = {:.3e}",
            c.iter().sum::<f64>(),
            n as f64 * right_p.iter().sum::<f64>(),
            ok.statistic,
            ok.dof,
            ok.p_value,
            bad.statistic,
            bad.p_value
        );
        table.insert(
            format!("vertex_{j}"),
            serde_json::json!({
                "right": stats_table::statistic(ok.statistic, ok.dof, ok.p_value),
                "split_left_out": stats_table::statistic(bad.statistic, bad.dof, bad.p_value),
            }),
        );
        assert!(ok.dof >= 20, "vertex {j}: only {} dof", ok.dof);
        assert!(ok.p_value > 1e-3, "vertex {j}: {ok:?}");
        assert!(
            bad.p_value < 1e-6,
            "vertex {j}: the wrong density passed: {bad:?}"
        );
    }
    stats_table::record("bidirectional_replaced_vertex", table.into());
    println!("  {:.1} s", start.elapsed().as_secs_f64());
}

// ---------------------------------------------------------------------------------------
// 3. Extremes.
// ---------------------------------------------------------------------------------------

/// camera → back wall → green wall → light with the two wall vertices `gap` apart near the
/// corner where the walls meet.
fn corner_path(space: &PathSpace, gap: f64) -> LightPath {
    let x0 = Vertex::camera(space.scene.camera.origin());
    let mut x1 = hit_towards(space, &x0, DVec3::new(0.9, 0.0, -1.0));
    let mut x2 = hit_towards(space, &x0, DVec3::new(1.0, 0.0, -0.8));
    let x3 = hit_towards(space, &x0, DVec3::new(0.0, 0.99, 0.0));
    x1.p = DVec3::new(1.0 - gap / 2f64.sqrt(), 0.0, -1.0);
    x2.p = DVec3::new(1.0, 0.0, -1.0 + gap / 2f64.sqrt());
    let mut x = LightPath {
        vertices: vec![x0, x1, x2, x3],
        ..LightPath::default()
    };
    assert!(space.end_on_light(&mut x.vertices));
    space.evaluate(&mut x);
    x
}

fn assert_finite_transition(t: Transition, what: &str) {
    if let Transition::Densities { forward, reverse } = t {
        assert!(
            forward.is_finite() && forward >= 0.0 && reverse.is_finite() && reverse >= 0.0,
            "{what}: T = {forward}, {reverse}"
        );
    }
}

/// Vertices 1e-12 apart (below the geometry term's cut-off) and 1e-8 apart (a huge but
/// finite `G`): every density is a finite number, every proposal a finite acceptance or a
/// rejection.
#[test]
fn nearly_coincident_vertices_give_finite_densities() {
    let scene = scene("cornell-box", 16);
    let space = PathSpace::new(&scene, Some(4));
    let m = Bidirectional::new(&space);
    let good = floor_wall_light(&space);
    for gap in [1e-12, 1e-8] {
        let x = corner_path(&space, gap);
        assert!(
            x.lum.is_finite() && x.f.is_finite(),
            "gap {gap}: f = {}",
            x.f
        );
        if gap < 1e-9 {
            assert_eq!(
                x.lum, 0.0,
                "gap {gap}: vertices a hair apart carry no light"
            );
        } else {
            assert!(
                x.lum > 0.0,
                "gap {gap}: a short but real edge carries light"
            );
        }
        // 1. Every generation's density over the target is a number.
        for l in 0..3 {
            for c in l..4 {
                for mm in c + 1..=4 {
                    let g = metropolis::mlt::path_space::Generation {
                        l,
                        c,
                        m: mm,
                        lobes: metropolis::mlt::path_space::Lobes::Sampled,
                    };
                    let d = space.density_over_target(&x.vertices, g);
                    assert!(d.is_finite() && d >= 0.0, "gap {gap} {g:?}: {d}");
                }
            }
        }
        // 2. The densities between it and a normal path, both ways (x1 and x2 replaced).
        if x.lum > 0.0 {
            assert_finite_transition(m.densities(&good, &x, 0, 3, 3), "good -> corner");
            assert_finite_transition(m.densities(&x, &good, 0, 3, 3), "corner -> good");
            let a = acceptance(good.lum, x.lum, m.densities(&good, &x, 0, 3, 3));
            assert!(a.is_err() || a.unwrap().is_finite());
        }
        // 3. Proposals from it: finite densities, an acceptance in [0, 1] or a rejection.
        let mut y = LightPath::default();
        let mut r = rng::stream(5, (gap * 1e12) as u64);
        let mut accepted = 0;
        for _ in 0..20_000 {
            let t = m.propose(&x, &mut y, &mut r);
            assert_finite_transition(t, "proposal");
            assert!(y.lum.is_finite() && y.f.is_finite());
            if let Ok(a) = acceptance(x.lum, y.lum, t) {
                assert!((0.0..=1.0).contains(&a), "gap {gap}: a = {a}");
                accepted += usize::from(a > 0.0);
            }
        }
        println!(
            "gap {gap:e}: lum {:e}, {accepted} of 20000 proposals with a > 0",
            x.lum
        );
        // A path with f = 0 cannot be left (T(y → x) carries f(x) = 0): a chain never holds
        // one. The short real edge must be left.
        if x.lum > 0.0 {
            assert!(accepted > 0, "gap {gap}: no proposal can leave the path");
        }
    }
}

/// Counts what a chain records: total weight, non-finite states, path lengths.
#[derive(Default)]
struct Tally {
    weight: f64,
    non_finite: u64,
    lengths: [f64; 8],
}

impl Recorder<LightPath> for Tally {
    fn record(&mut self, x: &LightPath, w: f64) {
        self.weight += w;
        if !(x.lum.is_finite() && x.lum > 0.0 && x.f.is_finite() && w.is_finite()) {
            self.non_finite += 1;
        }
        self.lengths[x.edges().min(7)] += w;
    }
}

/// 200,000 steps on the Cornell box with unbounded path length: no non-finite state, no
/// invalid or impossible proposal, a nonzero acceptance, several path lengths visited.
#[test]
fn long_chain_on_the_cornell_box_stays_finite_and_moves() {
    let scene = scene("cornell-box", 16);
    let space = PathSpace::new(&scene, None);
    let x0 = floor_wall_light(&space);
    let mutations = vec![(1.0, PathMutation::Bidirectional(Bidirectional::new(&space)))];
    let mut chain = Chain::new(
        PathTarget { min_edges: 0 },
        mutations,
        x0,
        rng::stream(8, 0),
    )
    .unwrap();
    let mut tally = Tally::default();
    let steps = 200_000;
    let start = std::time::Instant::now();
    chain.run(steps, &mut tally);
    let s = &chain.stats()[0];
    println!(
        "{} proposals, {} accepted ({:.3}), mean a {:.3}, {} invalid, {} impossible; lengths {:?}; {:.1} s",
        s.proposals,
        s.accepted,
        s.acceptance_rate(),
        s.mean_acceptance(),
        s.invalid,
        s.impossible,
        tally
            .lengths
            .map(|w| (w / steps as f64 * 1000.0).round() / 1000.0),
        start.elapsed().as_secs_f64()
    );
    assert_eq!(s.proposals, steps);
    assert_eq!(tally.non_finite, 0, "non-finite states recorded");
    assert!((tally.weight - steps as f64).abs() < 1e-6 * steps as f64);
    assert_eq!(s.invalid, 0, "proposals with a non-finite f");
    assert_eq!(
        s.impossible, 0,
        "proposals made that the mutation calls impossible"
    );
    assert!(
        s.accepted > steps / 100,
        "acceptance {}",
        s.acceptance_rate()
    );
    assert!(s.mean_acceptance().is_finite() && s.mean_acceptance() > 0.01);
    assert!(chain.f_current() > 0.0 && chain.f_current().is_finite());
    // The chain changes length: at least four path lengths hold 1% of the time each.
    let visited = tally
        .lengths
        .iter()
        .filter(|&&w| w > 0.01 * steps as f64)
        .count();
    assert!(visited >= 4, "lengths {:?}", tally.lengths);
}

/// `b = 0` (no light reaches the camera): a black image (the estimate), reported as such,
/// with no chain run and no mutation counted.
#[test]
fn a_light_that_reaches_nothing_gives_a_black_image_reported_as_no_light() {
    let mut d = Scene::cornell_box_description();
    d.obj = "away.obj".into();
    d.resolution = [16, 16];
    // One emitting square facing away from the camera (its winding normal is -z) and
    // nothing else: camera rays see its back, its light leaves the scene.
    let obj = "mtllib away.mtl\nusemtl light\nv -0.5 -0.5 0\nv -0.5 0.5 0\nv 0.5 0.5 0\nv 0.5 -0.5 0\nf 1 2 3 4\n";
    let mtl = "newmtl light\nKd 0.5 0.5 0.5\nKe 10 10 10\n";
    let scene = Scene::from_memory(&d, "away", &[("away.obj", obj), ("away.mtl", mtl)]).unwrap();
    assert_eq!(scene.emitters.len(), 2);
    let cfg = MltConfig {
        bootstrap: 5_000,
        chains: 4,
        ..MltConfig::new(1_000, 1)
    };
    let r = render_mlt(&scene, &cfg, &|_| {}, &AtomicBool::new(false)).unwrap();
    assert!(r.no_light);
    assert_eq!((r.b, r.mutations), (0.0, 0));
    assert!(r.film.pixels().iter().all(|p| *p == [0.0; 3]));
    assert!(r.stats.iter().all(|(_, s)| s.proposals == 0));
    assert!(r.complete);
}
