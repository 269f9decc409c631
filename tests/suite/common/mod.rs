//! What the integration tests share: here, for the image chain, an analytic L(u, v, t) with
//! exact pixel integrals and exact sampling, and the one-step stationarity check on it;
//! [`path_candidates`], the path-space mutations' stationarity harness on BDPT's weighted
//! candidates; [`cli`], running the chapter binaries; [`film_stats`], images against images
//! over independent runs; [`stats_table`], the statistics a test measured, written for the
//! book's tables.

pub mod cli;
pub mod film_stats;
pub mod path_candidates;
pub mod stats_table;

use std::f64::consts::PI;

use metropolis::film::Rgb;
use metropolis::mcmc::chain::{Chain, Mutation};
use metropolis::mcmc::recording::{Discard, Recording};
use metropolis::motion_blur::image_chain::{ImageFunction, ImageSample, ImageTarget};
use metropolis::rng::{self, Rng};
use metropolis::stats::gof;
use metropolis::stats::histogram::Histogram;

/// The colour of the analytic image.
pub const COLOUR: Rgb = [1.0, 0.6, 0.2];

/// L = COLOUR · g with g = 0 on the left half (a black region) and
/// g = (u / w)(1 + sin(2π v / h) / 2)(1/2 + t) on the right half.
pub struct Analytic {
    /// Width in pixels.
    pub w: usize,
    /// Height in pixels.
    pub h: usize,
}

impl Analytic {
    pub fn g(&self, u: f64, v: f64, t: f64) -> f64 {
        let (w, h) = (self.w as f64, self.h as f64);
        if !(0.0..=w).contains(&u)
            || !(0.0..=h).contains(&v)
            || !(0.0..=1.0).contains(&t)
            || u < 0.5 * w
        {
            return 0.0;
        }
        (u / w) * (1.0 + 0.5 * (2.0 * PI * v / h).sin()) * (0.5 + t)
    }

    /// ∫ over pixel (px, py) and t ∈ [0, 1] of g, in closed form.
    pub fn pixel(&self, px: usize, py: usize) -> f64 {
        let (w, h) = (self.w as f64, self.h as f64);
        if (px as f64) < 0.5 * w {
            return 0.0;
        }
        let iu = (px as f64 + 0.5) / w;
        let (a, b) = (py as f64, py as f64 + 1.0);
        let iv = 1.0 + 0.5 * h / (2.0 * PI) * ((2.0 * PI * a / h).cos() - (2.0 * PI * b / h).cos());
        iu * iv
    }

    /// An exact sample of f ∝ g: u by inversion (density ∝ u on [w/2, w]), t by inversion
    /// (∝ 1/2 + t), v by bisection on its CDF.
    pub fn sample_exact(&self, rng: &mut Rng) -> ImageSample {
        let (w, h) = (self.w as f64, self.h as f64);
        let u = (0.25 * w * w + rng::uniform(rng) * 0.75 * w * w).sqrt();
        // ∫0^t (1/2 + s) ds = t/2 + t²/2 = ξ  ->  t = (-1 + sqrt(1 + 8ξ)) / 2
        let t = 0.5 * (-1.0 + (1.0 + 8.0 * rng::uniform(rng)).sqrt());
        let cdf_v = |v: f64| (v + 0.5 * h / (2.0 * PI) * (1.0 - (2.0 * PI * v / h).cos())) / h;
        let target = rng::uniform(rng);
        let (mut lo, mut hi) = (0.0, h);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if cdf_v(mid) < target {
                lo = mid
            } else {
                hi = mid
            }
        }
        ImageSample {
            u,
            v: 0.5 * (lo + hi),
            t,
            ..Default::default()
        }
    }
}

impl ImageFunction for Analytic {
    fn width(&self) -> usize {
        self.w
    }
    fn height(&self) -> usize {
        self.h
    }
    fn radiance(&self, u: f64, v: f64, t: f64) -> Rgb {
        let g = self.g(u, v, t);
        [COLOUR[0] * g, COLOUR[1] * g, COLOUR[2] * g]
    }
}

/// One step from exact samples; the chi-square p-values (against the exact marginals) of
/// the u, v and t coordinates after the step.
pub fn one_step_p_values(m: impl Mutation<ImageSample> + Clone, seed: u64) -> [f64; 3] {
    let img = Analytic { w: 64, h: 48 };
    let n = 100_000;
    let x0 = img.sample_exact(&mut rng::stream(seed, 9));
    let mut chain = Chain::new(
        ImageTarget::new(&img),
        vec![(1.0, m)],
        x0,
        rng::stream(seed, 0),
    )
    .unwrap();
    chain.set_recording(Recording::Plain);
    let mut exact_rng = rng::stream(seed, 1);
    let mut hs =
        [(0.0, 64.0), (0.0, 48.0), (0.0, 1.0)].map(|(lo, hi)| Histogram::new(lo, hi, 32).unwrap());
    // ANCHOR: one_step
    for _ in 0..n {
        chain.reset(img.sample_exact(&mut exact_rng)).unwrap();
        chain.step(&mut Discard);
        let y = chain.state();
        for (h, v) in hs.iter_mut().zip([y.u, y.v, y.t]) {
            h.add(v, 1.0);
        }
    }
    // ANCHOR_END: one_step
    let (w, h) = (64.0f64, 48.0f64);
    let cdf_u = |u: f64| ((u * u - 0.25 * w * w) / (0.75 * w * w)).clamp(0.0, 1.0);
    let cdf_v = |v: f64| {
        ((v + 0.5 * h / (2.0 * PI) * (1.0 - (2.0 * PI * v / h).cos())) / h).clamp(0.0, 1.0)
    };
    let cdf_t = |t: f64| (0.5 * (t + t * t)).clamp(0.0, 1.0);
    let probs = [
        hs[0].bin_probabilities(cdf_u),
        hs[1].bin_probabilities(cdf_v),
        hs[2].bin_probabilities(cdf_t),
    ];
    [0, 1, 2].map(|i| {
        gof::chi_square(&hs[i].counts_f64(), &probs[i], n as f64)
            .unwrap()
            .p_value
    })
}
