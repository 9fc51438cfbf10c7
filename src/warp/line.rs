//! One-dimensional warps (read `u.x` only): linear, tent and truncated exponential densities,
//! each by inverting its CDF. Measure: length.

use super::{Support, Warp, WarpError, invert_linear, linear_pdf, sample_linear};
use glam::DVec2;

/// [`Warp`] for [`sample_linear`] (id `linear_1d`): density `2((1 - x) a + x b) / (a + b)` on [0, 1].
#[derive(Debug, Clone, Copy)]
pub struct Linear1D {
    /// Density weight at 0.
    pub a: f64,
    /// Density weight at 1.
    pub b: f64,
}

impl Linear1D {
    /// Weights finite, >= 0, positive sum.
    pub fn new(a: f64, b: f64) -> Result<Linear1D, WarpError> {
        if !(a.is_finite() && b.is_finite() && a >= 0.0 && b >= 0.0 && a + b > 0.0) {
            return Err(WarpError::param(
                "linear_1d",
                "a, b",
                format!("{a}, {b}"),
                "finite, >= 0, positive sum",
            ));
        }
        Ok(Linear1D { a, b })
    }
}

impl Warp for Linear1D {
    type Point = f64;
    fn name(&self) -> String {
        format!("linear_1d(a={}, b={})", self.a, self.b)
    }
    fn sample(&self, u: DVec2) -> f64 {
        sample_linear(u.x, self.a, self.b)
    }
    fn pdf(&self, x: f64) -> f64 {
        linear_pdf(x, self.a, self.b)
    }
    fn inverse(&self, x: f64) -> Option<DVec2> {
        Some(DVec2::new(invert_linear(x, self.a, self.b), 0.5))
    }
    fn support(&self) -> Support {
        Support::Line(vec![[0.0, 1.0]])
    }
}

/// 1D tent of half-width `r` (id `tent_1d`): density `(1 - |x|/r) / r` on [-r, r], sampled as
/// `r * sample_tent_axis(u)` (scaling by r divides the density by r).
#[derive(Debug, Clone, Copy)]
pub struct Tent1D {
    /// Half-width, > 0.
    pub radius: f64,
}

impl Tent1D {
    /// Half-width finite and > 0.
    pub fn new(radius: f64) -> Result<Tent1D, WarpError> {
        if !(radius.is_finite() && radius > 0.0) {
            return Err(WarpError::param(
                "tent_1d",
                "radius",
                radius,
                "finite and > 0",
            ));
        }
        Ok(Tent1D { radius })
    }
}

impl Warp for Tent1D {
    type Point = f64;
    fn name(&self) -> String {
        format!("tent_1d(radius={})", self.radius)
    }
    fn sample(&self, u: DVec2) -> f64 {
        self.radius * super::sample_tent_axis(u.x)
    }
    fn pdf(&self, x: f64) -> f64 {
        let t = x.abs() / self.radius;
        if t <= 1.0 {
            (1.0 - t) / self.radius
        } else {
            0.0
        }
    }
    fn inverse(&self, x: f64) -> Option<DVec2> {
        Some(DVec2::new(super::invert_tent_axis(x / self.radius), 0.5))
    }
    fn support(&self) -> Support {
        Support::Line(vec![[-self.radius, 0.0], [0.0, self.radius]])
    }
    fn bounds(&self) -> (DVec2, DVec2) {
        (DVec2::splat(-self.radius), DVec2::splat(self.radius))
    }
}

/// Exponential with rate `lambda` truncated to [0, x_max] (id `exponential_1d`): density
/// `lambda e^{-lambda x} / (1 - e^{-lambda x_max})`, CDF `(1 - e^{-lambda x}) / (1 - e^{-lambda x_max})`,
/// inverted as `x = -ln(1 - u (1 - e^{-lambda x_max})) / lambda` (with `ln_1p`/`exp_m1`).
/// Reference: PBRT 4th ed. §A.4.4 (`SampleExponential`), truncated.
#[derive(Debug, Clone, Copy)]
pub struct Exponential1D {
    /// Rate, > 0.
    pub lambda: f64,
    /// Truncation point, > 0.
    pub x_max: f64,
}

impl Exponential1D {
    /// Rate and truncation finite and > 0.
    pub fn new(lambda: f64, x_max: f64) -> Result<Exponential1D, WarpError> {
        if !(lambda.is_finite() && lambda > 0.0 && x_max.is_finite() && x_max > 0.0) {
            return Err(WarpError::param(
                "exponential_1d",
                "lambda, x_max",
                format!("{lambda}, {x_max}"),
                "finite and > 0",
            ));
        }
        Ok(Exponential1D { lambda, x_max })
    }

    fn mass(&self) -> f64 {
        -(-self.lambda * self.x_max).exp_m1()
    }
}

impl Warp for Exponential1D {
    type Point = f64;
    fn name(&self) -> String {
        format!(
            "exponential_1d(lambda={}, x_max={})",
            self.lambda, self.x_max
        )
    }
    fn sample(&self, u: DVec2) -> f64 {
        (-(-u.x * self.mass()).ln_1p() / self.lambda).min(self.x_max)
    }
    fn pdf(&self, x: f64) -> f64 {
        if (0.0..=self.x_max).contains(&x) {
            self.lambda * (-self.lambda * x).exp() / self.mass()
        } else {
            0.0
        }
    }
    fn inverse(&self, x: f64) -> Option<DVec2> {
        Some(DVec2::new(-(-self.lambda * x).exp_m1() / self.mass(), 0.5))
    }
    fn support(&self) -> Support {
        Support::Line(vec![[0.0, self.x_max]])
    }
    fn bounds(&self) -> (DVec2, DVec2) {
        (DVec2::ZERO, DVec2::splat(self.x_max))
    }
}
