//! What the path-space mutation tests share: the chapter's scenes at a small size, and
//! BDPT's weighted candidate paths (each strategy's path with weight lum(w C)), whose
//! weighted distribution is the MLT target itself.

use metropolis::film::luminance;
use metropolis::mcmc::chain::{Transition, acceptance};
use metropolis::mlt::path_space::{LightPath, PathSpace};
use metropolis::render::integrators::bdpt::{
    connect, generate_camera_subpath, generate_light_subpath, mis_weight,
};
use metropolis::render::scene::Scene;
use metropolis::render::vertex::Vertex;
use metropolis::rng::Rng;
use metropolis::rng::{self, uniform};
use metropolis::stats::gof::chi_square_p_value;

/// A shipped scene (`scenes/<name>`) rendered at `size × size` pixels.
pub fn scene(name: &str, size: u32) -> Scene {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name)
        .join("scene.json");
    let mut s = Scene::load(&path).unwrap();
    let c = s.camera;
    s.camera = metropolis::render::geometry::camera::Camera::look_at(
        c.origin(),
        c.origin() + c.forward(),
        glam::DVec3::Y,
        39.3077,
        size,
        size,
    )
    .unwrap();
    s
}

/// Calls `visit(path, weight)` for every strategy's path of BDPT sample `i`.
pub fn bdpt_sample(
    space: &PathSpace,
    seed: u64,
    i: u64,
    bufs: &mut (Vec<Vertex>, Vec<Vertex>),
    visit: &mut dyn FnMut(&LightPath, f64),
) {
    let scene = space.scene;
    let cam = &scene.camera;
    let mut r = rng::stream(seed, i);
    let uv = (
        uniform(&mut r) * cam.width() as f64,
        uniform(&mut r) * cam.height() as f64,
    );
    let max_depth = Some((space.max_vertices - 2) as u32);
    let nc = generate_camera_subpath(scene, cam, uv, max_depth, &mut r, &mut bufs.0);
    let nl = generate_light_subpath(scene, &space.lights, max_depth, &mut r, &mut bufs.1);
    let mut path = LightPath::default();
    for t in 1..=nc {
        for s in 0..=nl {
            if s + t < 2 || s + t > space.max_vertices {
                continue;
            }
            let (zs, ys) = (&bufs.0[..t], &bufs.1[..s]);
            let Some(c) = connect(scene, cam, zs, ys) else {
                continue;
            };
            let w = luminance((c.l * mis_weight(scene, &space.lights, cam, zs, ys)).to_array());
            if !(w > 0.0 && w.is_finite()) {
                continue;
            }
            path.vertices.clear();
            path.vertices.extend_from_slice(zs);
            path.vertices.extend(ys.iter().rev());
            if !space.end_on_light(&mut path.vertices) {
                continue;
            }
            space.evaluate(&mut path);
            if path.lum > 0.0 {
                visit(&path, w);
            }
        }
    }
}

/// A mutation's proposal, as the helpers below call it.
pub type Propose<'p> = dyn Fn(&LightPath, &mut LightPath, &mut Rng) -> Transition + 'p;

/// `vᵀ M⁻¹ v` for a symmetric positive definite `n × n` matrix `M` (Cholesky).
pub fn solve_quadratic_form(m: &mut [f64], v: &mut [f64], n: usize) -> f64 {
    for j in 0..n {
        let mut diag = m[j * n + j];
        for k in 0..j {
            diag -= m[j * n + k] * m[j * n + k];
        }
        assert!(diag > 0.0, "covariance not positive definite");
        let l = diag.sqrt();
        m[j * n + j] = l;
        for i in j + 1..n {
            let mut x = m[i * n + j];
            for k in 0..j {
                x -= m[i * n + k] * m[j * n + k];
            }
            m[i * n + j] = x / l;
        }
    }
    // Forward substitution: L z = v, then vᵀ M⁻¹ v = |z|².
    let mut q = 0.0;
    for i in 0..n {
        let mut x = v[i];
        for k in 0..i {
            x -= m[i * n + k] * v[k];
        }
        v[i] = x / m[i * n + i];
        q += v[i] * v[i];
    }
    q
}

/// The image point's region in a 4 × 4 grid.
pub fn image_region(size: u32) -> impl Fn(&LightPath) -> usize {
    move |x| {
        let cell = size as f64 / 4.0;
        let (i, j) = (
            ((x.image.0 / cell) as usize).min(3),
            ((x.image.1 / cell) as usize).min(3),
        );
        i + 4 * j
    }
}

/// One MH step from each candidate (`repeats(x)` proposals, averaged); the drift
/// `D = Σ w a (g(y) - g(x))` of a scalar statistic, standardised by its sample deviation
/// (`z`, normal under the hypothesis), and the two-sided p-value.
pub fn scalar_drift(
    space: &PathSpace,
    samples: u64,
    seed: u64,
    g: &dyn Fn(&LightPath) -> f64,
    repeats: &dyn Fn(&LightPath) -> usize,
    propose: &Propose,
) -> (f64, f64) {
    let mut bufs = (Vec::new(), Vec::new());
    let mut y = LightPath::default();
    let (mut total, mut squares) = (0.0, 0.0);
    for i in 0..samples {
        let mut r = rng::stream(seed ^ 0x5eed, i);
        let mut d = 0.0;
        bdpt_sample(space, seed, i, &mut bufs, &mut |x, w| {
            let repeats = repeats(x);
            for _ in 0..repeats {
                let t = propose(x, &mut y, &mut r);
                let a = acceptance(x.lum, y.lum, t).unwrap_or(0.0);
                if a > 0.0 {
                    d += w * a * (g(&y) - g(x)) / repeats as f64;
                }
            }
        });
        total += d;
        squares += d * d;
    }
    assert!(squares > 0.0, "the statistic never changed");
    let z = total / squares.sqrt();
    (z, chi_square_p_value(z * z, 1).unwrap())
}

/// The first BDPT candidate (seed `seed`) that `pred` accepts.
pub fn find_path(space: &PathSpace, seed: u64, pred: &dyn Fn(&LightPath) -> bool) -> LightPath {
    let mut bufs = (Vec::new(), Vec::new());
    let mut found = None;
    for i in 0..200_000 {
        bdpt_sample(space, seed, i, &mut bufs, &mut |x, _| {
            if found.is_none() && pred(x) {
                found = Some(x.clone());
            }
        });
        if let Some(x) = found {
            return x;
        }
    }
    panic!("no candidate path of the kind asked for");
}

/// True if the proposal reported the mutation as not applicable, with `y` zero.
pub fn not_applicable(t: Transition, y: &LightPath) -> bool {
    t == (Transition::Densities {
        forward: 0.0,
        reverse: 0.0,
    }) && y.lum == 0.0
}

/// Runs `n` proposals from `x` and checks every transition is a valid density pair (finite,
/// non-negative, positive for a `y` with light); returns the mean acceptance.
pub fn check_proposals(x: &LightPath, n: usize, propose: &Propose) -> f64 {
    let mut r = rng::stream(13, 0);
    let mut y = LightPath::default();
    let mut accepted = 0.0;
    for _ in 0..n {
        let t = propose(x, &mut y, &mut r);
        let Transition::Densities { forward, reverse } = t else {
            panic!("the mutations report densities");
        };
        assert!(forward.is_finite() && reverse.is_finite(), "{t:?}");
        assert!(forward >= 0.0 && reverse >= 0.0, "{t:?}");
        assert!(y.lum.is_finite() && y.lum >= 0.0);
        if y.lum > 0.0 {
            assert!(forward > 0.0 && reverse > 0.0, "a path with light: {t:?}");
        }
        accepted += acceptance(x.lum, y.lum, t).unwrap();
    }
    accepted / n as f64
}

/// What one stationarity run measured.
#[derive(Debug)]
pub struct Outcome {
    pub statistic: f64,
    pub dof: usize,
    pub p_value: f64,
    pub candidates: usize,
    pub applicable: usize,
    /// The share of the candidates' weight on paths the mutation applies to.
    pub applicable_weight: f64,
    /// The summed acceptance probability of the applicable candidates' proposals.
    pub accepted: f64,
}

impl Outcome {
    pub fn report(&self, what: &str) {
        println!(
            "{what}: T² = {:.2} on {} dof, p = {:.3e}; {} candidates, {} applicable ({:.1}%, \
             {:.1}% of the weight), mean acceptance of applicable {:.3}",
            self.statistic,
            self.dof,
            self.p_value,
            self.candidates,
            self.applicable,
            100.0 * self.applicable as f64 / self.candidates as f64,
            100.0 * self.applicable_weight,
            self.accepted / self.applicable.max(1) as f64
        );
    }
}

/// One MH step from each of the candidates of `samples` BDPT samples (`repeats`
/// independent proposals from each, averaged: less noise from the proposals); the Hotelling
/// statistic of the weighted change of `stat` (a region index below `bins`).
pub fn stationarity(
    space: &PathSpace,
    samples: u64,
    seed: u64,
    bins: usize,
    stat: &dyn Fn(&LightPath) -> usize,
    repeats: &dyn Fn(&LightPath) -> usize,
    propose: &Propose,
) -> Outcome {
    let mut total = vec![0.0; bins];
    let mut s = vec![0.0; bins * bins];
    let mut bufs = (Vec::new(), Vec::new());
    let mut y = LightPath::default();
    let mut d = vec![0.0; bins];
    let (mut candidates, mut applicable, mut accepted) = (0, 0, 0.0);
    let (mut weight, mut applicable_weight) = (0.0, 0.0);
    for i in 0..samples {
        let mut r = rng::stream(seed ^ 0x5eed, i);
        d.iter_mut().for_each(|v| *v = 0.0);
        bdpt_sample(space, seed, i, &mut bufs, &mut |x, w| {
            candidates += 1;
            weight += w;
            let repeats = repeats(x);
            for rep in 0..repeats {
                let t = propose(x, &mut y, &mut r);
                if let Transition::Densities { forward: 0.0, .. } = t {
                    return;
                }
                if rep == 0 {
                    applicable += 1;
                    applicable_weight += w;
                }
                let a = acceptance(x.lum, y.lum, t).unwrap_or(0.0);
                assert!((0.0..=1.0).contains(&a), "acceptance {a}");
                accepted += a / repeats as f64;
                if a > 0.0 {
                    let wa = w * a / repeats as f64;
                    d[stat(&y)] += wa;
                    d[stat(x)] -= wa;
                }
            }
        });
        for a in 0..bins {
            total[a] += d[a];
            for b in 0..bins {
                s[a * bins + b] += d[a] * d[b];
            }
        }
    }
    // The bins that ever changed, less one (the changes sum to zero).
    let mut active: Vec<usize> = (0..bins).filter(|&a| s[a * bins + a] > 0.0).collect();
    active.pop();
    let n = active.len();
    assert!(n >= 2, "too few regions changed: {n}");
    let mut m: Vec<f64> = active
        .iter()
        .flat_map(|&a| active.iter().map(move |&b| (a, b)))
        .map(|(a, b)| s[a * bins + b])
        .collect();
    let mut v: Vec<f64> = active.iter().map(|&a| total[a]).collect();
    let statistic = solve_quadratic_form(&mut m, &mut v, n);
    Outcome {
        statistic,
        dof: n,
        p_value: chi_square_p_value(statistic, n).unwrap(),
        candidates,
        applicable,
        applicable_weight: applicable_weight / weight,
        accepted,
    }
}
