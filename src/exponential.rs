//! Chapter 4: exponentially distributed perturbation sizes, steps of many sizes at once.
//!
//! The step length is log-uniform on [r_min, r_max] in a uniform direction, the time step
//! log-uniform on [t_min, t_max] with a fair sign, so every decade of sizes is tried equally
//! often. The offset's density depends on its lengths alone, so the mutation is symmetric;
//! it plugs into chapter 3's chain as an [`ImagePerturbation`]. Book: chapter 4, *The
//! mutation and its density*.

use std::f64::consts::PI;

use crate::motion_blur::image_chain::ImagePerturbation;
use crate::rng::{self, Rng};

/// Exponentially distributed perturbation sizes: (u, v) steps between `r_min` and `r_max`
/// pixels, time steps between `t_min` and `t_max`, each with log-uniform size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExponentialPerturbation {
    /// Smallest (u, v) step, in pixels.
    pub r_min: f64,
    /// Largest (u, v) step, in pixels.
    pub r_max: f64,
    /// Smallest time step.
    pub t_min: f64,
    /// Largest time step.
    pub t_max: f64,
}

/// Why an exponential perturbation cannot be built: a message naming the range and its ends.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("exponential perturbation: {0}")]
pub struct ExponentialError(pub String);

/// Checks one (min, max) range: both finite, min > 0, min ≤ max.
fn check_range(what: &str, unit: &str, lo: f64, hi: f64) -> Result<(), ExponentialError> {
    if !(lo.is_finite() && hi.is_finite()) {
        return Err(ExponentialError(format!(
            "{what} range [{lo}, {hi}]{unit} must be finite numbers"
        )));
    }
    if lo <= 0.0 {
        return Err(ExponentialError(format!(
            "smallest {what} {lo}{unit} must be > 0 (its logarithm is taken)"
        )));
    }
    if lo > hi {
        return Err(ExponentialError(format!(
            "smallest {what} {lo}{unit} is larger than the largest, {hi}{unit}"
        )));
    }
    Ok(())
}

// ANCHOR: log_uniform
/// Log-uniform size on [lo, hi]: hi · exp(−ln(hi / lo) ξ) for ξ in [0, 1).
#[inline]
pub fn log_uniform(lo: f64, hi: f64, xi: f64) -> f64 {
    // Clamp: rounding must never leave [lo, hi]
    (hi * (-(hi / lo).ln() * xi).exp()).clamp(lo, hi)
}

/// Density of a log-uniform size on [lo, hi] at s: 1 / (s ln(hi / lo)). For lo = hi the size
/// is the point mass at lo, which has no density: the result is 0 everywhere (see
/// [`ExponentialPerturbation::radius_pdf`]).
#[inline]
pub fn log_uniform_pdf(lo: f64, hi: f64, s: f64) -> f64 {
    if lo == hi || !(lo..=hi).contains(&s) {
        0.0
    } else {
        1.0 / (s * (hi / lo).ln())
    }
}
// ANCHOR_END: log_uniform

/// P(size ≤ s) of a log-uniform size on [lo, hi]: ln(s / lo) / ln(hi / lo), a unit step at
/// lo when lo = hi.
#[inline]
pub fn log_uniform_cdf(lo: f64, hi: f64, s: f64) -> f64 {
    if s < lo {
        0.0
    } else if s >= hi {
        1.0
    } else {
        (s / lo).ln() / (hi / lo).ln()
    }
}

impl ExponentialPerturbation {
    /// A perturbation with (u, v) steps in [`r_min`, `r_max`] pixels and time steps in
    /// [`t_min`, `t_max`]. All four must be finite, the minima > 0 and no larger than the
    /// maxima; equal ends give a fixed step size.
    pub fn new(r_min: f64, r_max: f64, t_min: f64, t_max: f64) -> Result<Self, ExponentialError> {
        check_range("step", " px", r_min, r_max)?;
        check_range("time step", "", t_min, t_max)?;
        Ok(ExponentialPerturbation {
            r_min,
            r_max,
            t_min,
            t_max,
        })
    }

    /// Whether the (u, v) step has one fixed length (r_min = r_max).
    pub fn fixed_radius(&self) -> bool {
        self.r_min == self.r_max
    }

    /// Whether the time step has one fixed size (t_min = t_max).
    pub fn fixed_time_step(&self) -> bool {
        self.t_min == self.t_max
    }

    // ANCHOR: sample
    /// The step length r for a uniform number ξ in [0, 1): log-uniform on [r_min, r_max].
    #[inline]
    pub fn sample_radius(&self, xi: f64) -> f64 {
        log_uniform(self.r_min, self.r_max, xi)
    }

    /// The size |dt| of the time step for a uniform number ξ in [0, 1).
    #[inline]
    pub fn sample_time_step(&self, xi: f64) -> f64 {
        log_uniform(self.t_min, self.t_max, xi)
    }

    /// A random offset (du, dv, dt): log-uniform length, uniform direction, and a time step of
    /// log-uniform size with a fair sign.
    #[inline]
    pub fn sample_offset(&self, rng: &mut Rng) -> (f64, f64, f64) {
        let r = self.sample_radius(rng::uniform(rng));
        let theta = 2.0 * PI * rng::uniform(rng);
        let dt = self.sample_time_step(rng::uniform(rng));
        let sign = if rng::uniform(rng) < 0.5 { -1.0 } else { 1.0 };
        (r * theta.sin(), r * theta.cos(), sign * dt)
    }
    // ANCHOR_END: sample

    // ANCHOR: density
    /// The density of the step length: 1 / (r ln(r_max / r_min)) on [r_min, r_max], else 0.
    ///
    /// With r_min = r_max the length is always r_min: a point mass (a delta), which no finite
    /// density describes. This returns 0 for every r then; [`Self::radius_cdf`] (a unit step
    /// at r_min) and [`Self::offset_density`] (a density on the circle) describe it instead.
    pub fn radius_pdf(&self, r: f64) -> f64 {
        log_uniform_pdf(self.r_min, self.r_max, r)
    }

    /// P(step length ≤ r): ln(r / r_min) / ln(r_max / r_min) on [r_min, r_max].
    pub fn radius_cdf(&self, r: f64) -> f64 {
        log_uniform_cdf(self.r_min, self.r_max, r)
    }

    /// P(|dt| ≤ s): ln(s / t_min) / ln(t_max / t_min) on [t_min, t_max].
    pub fn time_step_cdf(&self, s: f64) -> f64 {
        log_uniform_cdf(self.t_min, self.t_max, s)
    }

    /// The transition density T(x → y) of the offset d = (du, dv) = y − x and dt = y_t − x_t:
    ///
    /// ```text
    /// T = p(|d|) / (2π |d|) · q(|dt|) / 2,
    /// ```
    ///
    /// p and q the densities of the length and of |dt|, the 2π|d| spreading the length over
    /// its circle and the 2 splitting |dt| between its two signs. It is a density over area in
    /// (du, dv) and length in dt. A fixed length (r_min = r_max) puts all offsets on the circle
    /// |d| = r_min: the factor p(|d|) / (2π|d|) becomes 1 / (2π r_min), a density over arc
    /// length on that circle (and 0 off it, up to a relative rounding tolerance of 1e-9). A
    /// fixed time step makes q(|dt|) / 2 the probability 1/2 of each sign. Either way T
    /// depends on |d| and |dt| alone, which are the same from y back to x: T(x → y) =
    /// T(y → x) in the same measure, so T cancels from the acceptance probability.
    pub fn offset_density(&self, du: f64, dv: f64, dt: f64) -> f64 {
        let r = du.hypot(dv);
        let spatial = if self.fixed_radius() {
            if (r - self.r_min).abs() <= 1e-9 * self.r_min {
                1.0 / (2.0 * PI * self.r_min)
            } else {
                0.0
            }
        } else if r > 0.0 {
            self.radius_pdf(r) / (2.0 * PI * r)
        } else {
            0.0
        };
        let s = dt.abs();
        let temporal = if self.fixed_time_step() {
            if (s - self.t_min).abs() <= 1e-9 * self.t_min {
                0.5
            } else {
                0.0
            }
        } else {
            0.5 * log_uniform_pdf(self.t_min, self.t_max, s)
        };
        spatial * temporal
    }
    // ANCHOR_END: density
}

// ANCHOR: image_perturbation
/// Chapter 4's perturbation in chapter 3's image chain: the chain adds the offset to its
/// current point. T depends on |y − x| and |y_t − x_t| alone, so the chain treats it as
/// symmetric.
impl ImagePerturbation for ExponentialPerturbation {
    fn name(&self) -> &str {
        "exponential perturbation"
    }

    #[inline]
    fn sample_offset(&self, rng: &mut Rng) -> (f64, f64, f64) {
        ExponentialPerturbation::sample_offset(self, rng)
    }
}
// ANCHOR_END: image_perturbation

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_density_is_symmetric() {
        let m = ExponentialPerturbation::new(0.1, 12.0, 1e-4, 0.05).unwrap();
        let mut r = rng::stream(3, 0);
        for _ in 0..1000 {
            let (du, dv, dt) = m.sample_offset(&mut r);
            let f = m.offset_density(du, dv, dt);
            assert!(f > 0.0, "{du} {dv} {dt}");
            assert_eq!(f, m.offset_density(-du, -dv, -dt));
        }
        // Off the support in space or in time: zero
        assert_eq!(m.offset_density(20.0, 0.0, 0.01), 0.0);
        assert_eq!(m.offset_density(0.01, 0.0, 0.01), 0.0);
        assert_eq!(m.offset_density(1.0, 0.0, 0.5), 0.0);
        assert_eq!(m.offset_density(1.0, 0.0, 0.0), 0.0);
    }

    #[test]
    fn the_density_integrates_to_one() {
        let m = ExponentialPerturbation::new(0.1, 12.0, 1e-4, 0.05).unwrap();
        // Over the plane, in polar coordinates with s = ln r (area r dr dθ = r² ds dθ), and a
        // direction that is not along an axis; midpoint rule over a range wider than the support
        let (s0, s1, ns, nth) = ((0.05f64).ln(), (20.0f64).ln(), 4000, 64);
        let mut plane = 0.0;
        for i in 0..ns {
            let s = s0 + (s1 - s0) * (i as f64 + 0.5) / ns as f64;
            let r = s.exp();
            for j in 0..nth {
                let th = 2.0 * PI * (j as f64 + 0.3) / nth as f64;
                // Divide out the time factor at a fixed |dt|
                let dt = 0.01;
                let f = m.offset_density(r * th.sin(), r * th.cos(), dt)
                    / (0.5 / (dt * (m.t_max / m.t_min).ln()));
                plane += f * r * r * (s1 - s0) / ns as f64 * 2.0 * PI / nth as f64;
            }
        }
        assert!((plane - 1.0).abs() < 2e-3, "∫ over the plane = {plane}");
        // Over signed dt, again in log coordinates, both signs
        let r = 1.0;
        let spatial = 1.0 / (2.0 * PI * r * (m.r_max / m.r_min).ln());
        let (a0, a1, na) = ((1e-5f64).ln(), (0.1f64).ln(), 20_000);
        let mut time = 0.0;
        for i in 0..na {
            let s = (a0 + (a1 - a0) * (i as f64 + 0.5) / na as f64).exp();
            for dt in [s, -s] {
                time += m.offset_density(r, 0.0, dt) / spatial * s * (a1 - a0) / na as f64;
            }
        }
        assert!((time - 1.0).abs() < 2e-3, "∫ over dt = {time}");
    }

    #[test]
    fn sizes_stay_in_their_ranges() {
        let m = ExponentialPerturbation::new(1e-6, 400.0, 1e-6, 1.0).unwrap();
        assert_eq!(m.sample_radius(0.0), 400.0);
        let r = m.sample_radius(1.0 - f64::EPSILON / 2.0);
        assert!((1e-6..=1.1e-6).contains(&r), "{r}");
        let fixed = ExponentialPerturbation::new(2.0, 2.0, 0.01, 0.01).unwrap();
        assert!(fixed.fixed_radius() && fixed.fixed_time_step());
        for xi in [0.0, 0.3, 0.999] {
            assert_eq!(fixed.sample_radius(xi), 2.0);
            assert_eq!(fixed.sample_time_step(xi), 0.01);
        }
        // A fixed radius: the point mass shows in the CDF, the circle in the offset density
        assert_eq!(fixed.radius_pdf(2.0), 0.0);
        assert_eq!((fixed.radius_cdf(1.999), fixed.radius_cdf(2.0)), (0.0, 1.0));
        let d = fixed.offset_density(2.0 * 0.6, 2.0 * 0.8, -0.01);
        assert!((d - 0.5 / (4.0 * PI)).abs() < 1e-12, "{d}");
        assert_eq!(fixed.offset_density(2.1, 0.0, 0.01), 0.0);
    }

    #[test]
    fn bad_parameters_are_errors() {
        let ok = (0.1, 10.0, 1e-3, 0.1);
        for (lo, hi, what) in [
            (0.0, 10.0, "must be > 0"),
            (-1.0, 10.0, "must be > 0"),
            (11.0, 10.0, "larger than the largest"),
            (f64::NAN, 10.0, "finite"),
            (0.1, f64::INFINITY, "finite"),
        ] {
            let e = ExponentialPerturbation::new(lo, hi, ok.2, ok.3)
                .unwrap_err()
                .to_string();
            assert!(e.contains(what) && e.contains("step"), "{e}");
            let e = ExponentialPerturbation::new(ok.0, ok.1, lo, hi)
                .unwrap_err()
                .to_string();
            assert!(e.contains(what) && e.contains("time step"), "{e}");
        }
        assert!(ExponentialPerturbation::new(ok.0, ok.1, ok.2, ok.3).is_ok());
    }
}
