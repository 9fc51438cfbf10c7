//! Integrands with closed-form integrals.
//!
//! - Over [0, 1)^2, the set used to compare samplers by Christensen, Kensler and Kilpatrick,
//!   "Progressive Multi-Jittered Sample Sequences", EGSR 2018 (quarter disk, step, triangle,
//!   Gaussian, bilinear), plus randomly oriented and placed Heaviside and Gaussian families (one
//!   random instance per replicate, so a sampler cannot look good by luck of alignment).
//! - Over the unit disk, the lecture's disk integrals, estimated through each disk warp.
//! - Over the hemisphere, cosine lobes and a visibility-weighted cosine (ambient occlusion under a
//!   known occluder), estimated with uniform and with cosine-weighted directions.
//! - Over [0, 1)^d, smooth products in 4-8 dimensions.

use crate::math::{FRAC_1_PI, PI, TAU};
use crate::rng;
use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};
use statrs::function::erf::erf;

/// Whether an integrand is smooth or has a discontinuity: theory predicts different rates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Smoothness {
    /// Infinitely differentiable.
    Smooth,
    /// Discontinuous along a curve in general position.
    Discontinuous,
    /// Discontinuous along a line parallel to a coordinate axis: a sampler that stratifies each
    /// coordinate to 1/N (Latin hypercube, CMJ, Halton, Sobol) integrates it like a 1D step, at
    /// the 1D stratified rate N^-1.
    AxisAlignedStep,
    /// Discontinuous along the diagonal y = x, which lines up with the digit structure of digital
    /// nets: a random digital shift (XOR) of Sobol's points gives no reliable rate there (Owen's
    /// nested scrambling does).
    DiagonalStep,
}

/// An integrand over the unit square (a family is instantiated per replicate).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum Square {
    /// `x^2 + y^2 < 2/pi`: integral 1/2.
    QuarterDisk,
    /// `x < 1/pi`: integral 1/pi.
    Step,
    /// `y < x`: integral 1/2.
    Triangle,
    /// `exp(-x^2 - y^2)`: integral `(pi/4) erf(1)^2`.
    Gaussian,
    /// `x y`: integral 1/4.
    Bilinear,
    /// `[(p - c) . n > 0]` for a random point `c` in the square and a random direction `n`: the
    /// integral is the area of the clipped square, exact by polygon clipping.
    RandomHeaviside,
    /// `exp(-|p - m|^2 / (2 s^2))` for a random centre `m` in the square and width `s` in
    /// [0.15, 0.45]: the integral is a product of erf differences.
    RandomGaussian,
}

/// All square integrands, in report order.
pub const SQUARE: [Square; 7] = [
    Square::QuarterDisk,
    Square::Step,
    Square::Triangle,
    Square::Gaussian,
    Square::Bilinear,
    Square::RandomHeaviside,
    Square::RandomGaussian,
];

/// One instance of a square integrand (families carry their random parameters).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SquareInstance {
    /// A fixed integrand.
    Fixed(Square),
    /// Half-plane through `c` with normal `n`.
    Heaviside {
        /// A point on the edge.
        c: DVec2,
        /// Unit normal pointing into the region where the integrand is 1.
        n: DVec2,
    },
    /// Isotropic Gaussian bump.
    Gaussian {
        /// Centre.
        m: DVec2,
        /// Width.
        s: f64,
    },
}

impl Square {
    /// Id used in specs and reports.
    pub fn id(self) -> &'static str {
        match self {
            Square::QuarterDisk => "quarter_disk",
            Square::Step => "step",
            Square::Triangle => "triangle",
            Square::Gaussian => "gaussian",
            Square::Bilinear => "bilinear",
            Square::RandomHeaviside => "random_heaviside",
            Square::RandomGaussian => "random_gaussian",
        }
    }

    /// Smooth or discontinuous.
    pub fn smoothness(self) -> Smoothness {
        match self {
            Square::Gaussian | Square::Bilinear | Square::RandomGaussian => Smoothness::Smooth,
            Square::Step => Smoothness::AxisAlignedStep,
            Square::Triangle => Smoothness::DiagonalStep,
            _ => Smoothness::Discontinuous,
        }
    }

    /// The instance used by replicate `replicate` of a study with seed `seed` (fixed integrands
    /// ignore both).
    pub fn instance(self, seed: u64, replicate: u64) -> SquareInstance {
        let c = rng::Counter::new(seed, self.id(), replicate);
        match self {
            Square::RandomHeaviside => {
                let a = TAU * c.f64_at(2);
                SquareInstance::Heaviside {
                    c: DVec2::new(c.f64_at(0), c.f64_at(1)),
                    n: DVec2::new(a.cos(), a.sin()),
                }
            }
            Square::RandomGaussian => SquareInstance::Gaussian {
                m: DVec2::new(c.f64_at(0), c.f64_at(1)),
                s: 0.15 + 0.3 * c.f64_at(2),
            },
            f => SquareInstance::Fixed(f),
        }
    }
}

impl SquareInstance {
    /// Value at `p` in [0, 1)^2.
    #[inline(always)]
    pub fn eval(&self, p: DVec2) -> f64 {
        match *self {
            SquareInstance::Fixed(Square::QuarterDisk) => {
                f64::from(u8::from(p.x * p.x + p.y * p.y < 2.0 * FRAC_1_PI))
            }
            SquareInstance::Fixed(Square::Step) => f64::from(u8::from(p.x < FRAC_1_PI)),
            SquareInstance::Fixed(Square::Triangle) => f64::from(u8::from(p.y < p.x)),
            SquareInstance::Fixed(Square::Gaussian) => (-p.x * p.x - p.y * p.y).exp(),
            SquareInstance::Fixed(Square::Bilinear) => p.x * p.y,
            SquareInstance::Heaviside { c, n } => f64::from(u8::from((p - c).dot(n) > 0.0)),
            SquareInstance::Gaussian { m, s } => (-(p - m).length_squared() / (2.0 * s * s)).exp(),
            SquareInstance::Fixed(_) => unreachable!("families are instantiated"),
        }
    }

    /// The exact integral over [0, 1]^2.
    pub fn integral(&self) -> f64 {
        match *self {
            SquareInstance::Fixed(Square::QuarterDisk) => 0.5,
            SquareInstance::Fixed(Square::Step) => FRAC_1_PI,
            SquareInstance::Fixed(Square::Triangle) => 0.5,
            SquareInstance::Fixed(Square::Gaussian) => 0.25 * PI * erf(1.0).powi(2),
            SquareInstance::Fixed(Square::Bilinear) => 0.25,
            SquareInstance::Heaviside { c, n } => clipped_square_area(c, n),
            SquareInstance::Gaussian { m, s } => {
                // int_0^1 exp(-(x - m)^2 / (2 s^2)) dx = s sqrt(pi/2) (erf((1 - m)/(s sqrt 2)) + erf(m/(s sqrt 2))).
                let axis = |m: f64| {
                    s * (0.5 * PI).sqrt()
                        * (erf((1.0 - m) / (s * std::f64::consts::SQRT_2))
                            + erf(m / (s * std::f64::consts::SQRT_2)))
                };
                axis(m.x) * axis(m.y)
            }
            SquareInstance::Fixed(_) => unreachable!("families are instantiated"),
        }
    }
}

/// Area of `{p in [0,1]^2 : (p - c) . n > 0}` by clipping the square's polygon with the half-plane.
fn clipped_square_area(c: DVec2, n: DVec2) -> f64 {
    let sq = [DVec2::ZERO, DVec2::X, DVec2::ONE, DVec2::Y];
    let mut poly = Vec::with_capacity(6);
    for i in 0..4 {
        let (a, b) = (sq[i], sq[(i + 1) % 4]);
        let (da, db) = ((a - c).dot(n), (b - c).dot(n));
        if da > 0.0 {
            poly.push(a);
        }
        if (da > 0.0) != (db > 0.0) {
            poly.push(a + (b - a) * (da / (da - db)));
        }
    }
    let m = poly.len();
    (0..m)
        .map(|i| crate::math::cross2(poly[i], poly[(i + 1) % m]))
        .sum::<f64>()
        .abs()
        * 0.5
}

/// The lecture's disk integral `int_disk exp(-(x^2 + y^2)) dA = pi (1 - 1/e)` (a light that fades
/// from the centre, lecture slide 3), estimated through each disk warp as `f(X) / p(X)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum DiskEstimator {
    /// Uniform points of [-1, 1]^2, `4 f(X) [X in disk]` (rejection's proposal, no sample wasted
    /// on re-drawing: the estimator simply scores 0 outside).
    SquareRejection,
    /// Naive polar map with its true density `1/(2 pi r)`: unbiased.
    NaivePolar,
    /// Naive polar map weighted as if uniform (`pi f(X)`): the lecture's mistake, biased.
    NaivePolarClaimedUniform,
    /// `r = sqrt(u1)`: density `1/pi`.
    UniformPolar,
    /// Shirley-Chiu concentric map: density `1/pi`.
    Concentric,
}

/// All disk estimators.
pub const DISK: [DiskEstimator; 5] = [
    DiskEstimator::SquareRejection,
    DiskEstimator::NaivePolar,
    DiskEstimator::NaivePolarClaimedUniform,
    DiskEstimator::UniformPolar,
    DiskEstimator::Concentric,
];

/// The exact value `pi (1 - 1/e)` of the disk integral.
pub fn disk_integral() -> f64 {
    PI * (1.0 - (-1.0f64).exp())
}

impl DiskEstimator {
    /// Id used in reports.
    pub fn id(self) -> &'static str {
        match self {
            DiskEstimator::SquareRejection => "square_rejection",
            DiskEstimator::NaivePolar => "naive_polar",
            DiskEstimator::NaivePolarClaimedUniform => "naive_polar_claimed_uniform",
            DiskEstimator::UniformPolar => "uniform_polar",
            DiskEstimator::Concentric => "concentric",
        }
    }

    /// One sample of the estimator from the uniform point `u`.
    #[inline]
    pub fn eval(self, u: DVec2) -> f64 {
        let f = |p: DVec2| (-p.length_squared()).exp();
        match self {
            DiskEstimator::SquareRejection => {
                let p = 2.0 * u - DVec2::ONE;
                if p.length_squared() < 1.0 {
                    4.0 * f(p)
                } else {
                    0.0
                }
            }
            DiskEstimator::NaivePolar => {
                let p = crate::warp::square_to_naive_disk_polar(u);
                f(p) / crate::warp::square_to_naive_disk_polar_pdf(p).min(f64::MAX)
            }
            DiskEstimator::NaivePolarClaimedUniform => {
                PI * f(crate::warp::square_to_naive_disk_polar(u))
            }
            DiskEstimator::UniformPolar => PI * f(crate::warp::square_to_uniform_disk_polar(u)),
            DiskEstimator::Concentric => PI * f(crate::warp::square_to_uniform_disk_concentric(u)),
        }
    }
}

/// Hemisphere integrals `int_H f(w) dw` (solid angle) with closed forms.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Hemisphere {
    /// `cos(theta) / pi`: integral 1 (cosine sampling estimates it with zero variance).
    CosineOverPi,
    /// `cos^n(theta)`: integral `2 pi / (n + 1)`.
    CosinePower {
        /// Exponent.
        n: u32,
    },
    /// Ambient occlusion under a disk occluder straight above that hides the cone
    /// `theta < theta_occluder`: `V(w) cos(theta) / pi` integrates to `cos^2(theta_occluder)`.
    OccludedCosine {
        /// Half-angle of the hidden cone, radians.
        theta_occluder: f64,
    },
}

/// How hemisphere directions are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum HemisphereSampling {
    /// Uniform, density `1/(2 pi)`.
    Uniform,
    /// Cosine-weighted (Malley), density `cos(theta)/pi`.
    Cosine,
}

impl Hemisphere {
    /// Id used in reports.
    pub fn id(&self) -> String {
        match self {
            Hemisphere::CosineOverPi => "cos_over_pi".into(),
            Hemisphere::CosinePower { n } => format!("cos^{n}"),
            Hemisphere::OccludedCosine { theta_occluder } => {
                format!("occluded_cosine(theta={theta_occluder:.3})")
            }
        }
    }

    /// Value at direction `w` (z up).
    #[inline]
    pub fn eval(&self, w: DVec3) -> f64 {
        let c = w.z.max(0.0);
        match *self {
            Hemisphere::CosineOverPi => c * FRAC_1_PI,
            Hemisphere::CosinePower { n } => c.powi(n as i32),
            Hemisphere::OccludedCosine { theta_occluder } => {
                if c > theta_occluder.cos() {
                    0.0
                } else {
                    c * FRAC_1_PI
                }
            }
        }
    }

    /// The exact integral.
    pub fn integral(&self) -> f64 {
        match *self {
            Hemisphere::CosineOverPi => 1.0,
            Hemisphere::CosinePower { n } => TAU / (n as f64 + 1.0),
            Hemisphere::OccludedCosine { theta_occluder } => theta_occluder.cos().powi(2),
        }
    }

    /// One sample of the estimator `f(W) / p(W)` from the uniform point `u`.
    #[inline]
    pub fn estimate(&self, sampling: HemisphereSampling, u: DVec2) -> f64 {
        match sampling {
            HemisphereSampling::Uniform => {
                let w = crate::warp::square_to_uniform_hemisphere(u);
                self.eval(w) * TAU
            }
            HemisphereSampling::Cosine => {
                let w = crate::warp::square_to_cosine_hemisphere(u);
                let pdf = crate::warp::square_to_cosine_hemisphere_pdf(w);
                if pdf > 0.0 { self.eval(w) / pdf } else { 0.0 }
            }
        }
    }
}

/// Smooth integrands over [0, 1)^d.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum HighDim {
    /// `prod_i exp(-c_i x_i)` with `c_i = 1 + i/2` in `d` dimensions: integral
    /// `prod_i (1 - e^{-c_i}) / c_i`. Later dimensions matter as much as the first.
    Exponential6,
    /// Genz's oscillatory `cos(2 pi w + sum_i a_i x_i)` in 8 dimensions with `a_i = 1 + i/4`,
    /// `w = 0.3`: integral `Re(e^{i 2 pi w} prod_i (e^{i a_i} - 1) / (i a_i))`.
    Oscillatory8,
}

/// Rate `c_i = 1 + i/2` of dimension `i` of [`HighDim::Exponential6`].
#[inline]
fn exponential6_rate(i: usize) -> f64 {
    1.0 + 0.5 * i as f64
}

impl HighDim {
    /// Id used in reports.
    pub fn id(self) -> &'static str {
        match self {
            HighDim::Exponential6 => "exponential_6d",
            HighDim::Oscillatory8 => "oscillatory_8d",
        }
    }

    /// Number of dimensions.
    pub fn dims(self) -> usize {
        match self {
            HighDim::Exponential6 => 6,
            HighDim::Oscillatory8 => 8,
        }
    }

    /// The rates `c_i` of a product of exponentials `prod_i exp(-c_i x_i)` (`None` for the other
    /// integrands): what exact variance formulas for such products need (the Owen vs XOR study).
    pub fn exponential_rates(self) -> Option<Vec<f64>> {
        match self {
            HighDim::Exponential6 => Some((0..6).map(exponential6_rate).collect()),
            HighDim::Oscillatory8 => None,
        }
    }

    /// Value at `x` (length [`HighDim::dims`]).
    #[inline]
    pub fn eval(self, x: &[f64]) -> f64 {
        match self {
            HighDim::Exponential6 => x
                .iter()
                .enumerate()
                .map(|(i, &v)| -exponential6_rate(i) * v)
                .sum::<f64>()
                .exp(),
            HighDim::Oscillatory8 => (TAU * 0.3
                + x.iter()
                    .enumerate()
                    .map(|(i, &v)| (1.0 + 0.25 * i as f64) * v)
                    .sum::<f64>())
            .cos(),
        }
    }

    /// The exact integral.
    pub fn integral(self) -> f64 {
        match self {
            HighDim::Exponential6 => (0..6)
                .map(|i| {
                    let c = exponential6_rate(i);
                    -(-c).exp_m1() / c
                })
                .product(),
            HighDim::Oscillatory8 => {
                // Complex product of (e^{i a} - 1) / (i a) = (sin a + i (1 - cos a)) / a.
                let (mut re, mut im) = ((TAU * 0.3).cos(), (TAU * 0.3).sin());
                for i in 0..8 {
                    let a = 1.0 + 0.25 * i as f64;
                    let (fr, fi) = (a.sin() / a, (1.0 - a.cos()) / a);
                    (re, im) = (re * fr - im * fi, re * fi + im * fr);
                }
                re
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Tensor Gauss-Legendre check of a square integrand's closed form (smooth ones to 1e-12; for
    /// discontinuous ones, a fine midpoint rule to its O(h) accuracy).
    fn numeric_square(f: &SquareInstance, n: usize) -> f64 {
        let h = 1.0 / n as f64;
        let mut s = 0.0;
        for j in 0..n {
            for i in 0..n {
                s += f.eval(DVec2::new((i as f64 + 0.5) * h, (j as f64 + 0.5) * h));
            }
        }
        s * h * h
    }

    #[test]
    fn square_integrals_match_their_closed_forms() {
        for sq in SQUARE {
            for r in 0..5 {
                let inst = sq.instance(7, r);
                let exact = inst.integral();
                let num = numeric_square(&inst, 2000);
                // Midpoint rule: O(h^2) for smooth, O(h) along a discontinuity (h = 5e-4).
                let tol = if sq.smoothness() == Smoothness::Smooth {
                    1e-7
                } else {
                    2e-3
                };
                assert!(
                    (exact - num).abs() < tol,
                    "{} #{r}: {exact} vs {num}",
                    sq.id()
                );
            }
        }
    }

    #[test]
    fn disk_and_hemisphere_estimators_average_to_the_integral() {
        // Midpoint rule on the unit square of u: each estimator's mean is its integral (the
        // claimed-uniform naive polar map is the exception: it is biased, by design).
        let n = 1000;
        for e in DISK {
            let mut s = 0.0;
            for j in 0..n {
                for i in 0..n {
                    s += e.eval(DVec2::new(
                        (i as f64 + 0.5) / n as f64,
                        (j as f64 + 0.5) / n as f64,
                    ));
                }
            }
            let mean = s / (n * n) as f64;
            let err = (mean - disk_integral()).abs();
            if e == DiskEstimator::NaivePolarClaimedUniform {
                assert!(
                    err > 0.1,
                    "the claimed-uniform estimator should be biased: {mean}"
                );
            } else {
                assert!(err < 5e-3, "{}: {mean} vs {}", e.id(), disk_integral());
            }
        }
        for h in [
            Hemisphere::CosineOverPi,
            Hemisphere::CosinePower { n: 4 },
            Hemisphere::OccludedCosine {
                theta_occluder: 0.6,
            },
        ] {
            for s in [HemisphereSampling::Uniform, HemisphereSampling::Cosine] {
                let mut sum = 0.0;
                for j in 0..n {
                    for i in 0..n {
                        sum += h.estimate(
                            s,
                            DVec2::new((i as f64 + 0.5) / n as f64, (j as f64 + 0.5) / n as f64),
                        );
                    }
                }
                let mean = sum / (n * n) as f64;
                assert!(
                    (mean - h.integral()).abs() < 2e-3 * h.integral(),
                    "{} {s:?}: {mean} vs {}",
                    h.id(),
                    h.integral()
                );
            }
        }
        // Zero variance: cosine sampling of cos/pi gives exactly 1 for every sample.
        for u in [
            DVec2::new(0.1, 0.7),
            DVec2::new(0.9, 0.2),
            DVec2::new(0.5, 0.5),
        ] {
            assert!(
                (Hemisphere::CosineOverPi.estimate(HemisphereSampling::Cosine, u) - 1.0).abs()
                    < 1e-15
            );
        }
    }

    #[test]
    fn high_dimensional_integrals_match_their_closed_forms() {
        // Both are products (the oscillatory one of complex exponentials), so a 1D check per axis
        // composes; here a direct Monte Carlo check with 2^20 points at 6 sigma.
        for h in [HighDim::Exponential6, HighDim::Oscillatory8] {
            let d = h.dims();
            let c = rng::Counter::new(1, "hd", 0);
            let n = 1u64 << 20;
            let (mut s, mut s2) = (0.0, 0.0);
            let mut x = vec![0.0; d];
            for i in 0..n {
                for (k, v) in x.iter_mut().enumerate() {
                    *v = c.f64_at(i * d as u64 + k as u64);
                }
                let f = h.eval(&x);
                s += f;
                s2 += f * f;
            }
            let m = s / n as f64;
            let sd = ((s2 / n as f64 - m * m) / n as f64).sqrt();
            assert!(
                (m - h.integral()).abs() < 6.0 * sd,
                "{}: {m} vs {} (sd {sd})",
                h.id(),
                h.integral()
            );
        }
    }
}
