//! Warps onto the unit square and [-1, 1]^2: identity, 2D tent, bilinear; and the 1D building block
//! `sample_linear` they share.

use super::{PlanarPiece, Support, Warp};
use glam::DVec2;

/// Identity map onto the unit square (id `uniform_square`).
///
/// Domain [0, 1)^2, measure area, density 1 on the square. The Jacobian is the identity.
///
/// ```
/// use mcverify::warp::*;
/// assert_eq!(square_to_uniform_square(glam::DVec2::new(0.25, 0.5)), glam::DVec2::new(0.25, 0.5));
/// ```
#[inline(always)]
pub fn square_to_uniform_square(u: DVec2) -> DVec2 {
    u
}

/// Density of [`square_to_uniform_square`]: 1 on [0, 1]^2, else 0.
#[inline]
pub fn square_to_uniform_square_pdf(p: DVec2) -> f64 {
    if (0.0..=1.0).contains(&p.x) && (0.0..=1.0).contains(&p.y) {
        1.0
    } else {
        0.0
    }
}

/// Inverse of [`square_to_uniform_square`].
#[inline]
pub fn uniform_square_to_square(p: DVec2) -> DVec2 {
    p
}

/// One axis of the tent: density `1 - |x|` on [-1, 1], by inverting its CDF piecewise:
/// `x = sqrt(2u) - 1` for u < 1/2, `x = 1 - sqrt(2 - 2u)` otherwise (PBRT 4th ed. §A.4.7).
#[inline(always)]
pub fn sample_tent_axis(u: f64) -> f64 {
    if u < 0.5 {
        (2.0 * u).sqrt() - 1.0
    } else {
        1.0 - (2.0 - 2.0 * u).sqrt()
    }
}

/// Inverse of [`sample_tent_axis`]: the CDF `(x + 1)^2 / 2` left of 0, `1 - (1 - x)^2 / 2` right.
#[inline]
pub fn invert_tent_axis(x: f64) -> f64 {
    if x < 0.0 {
        0.5 * (x + 1.0) * (x + 1.0)
    } else {
        1.0 - 0.5 * (1.0 - x) * (1.0 - x)
    }
}

/// Separable 2D tent on [-1, 1]^2 (id `tent`): each axis by [`sample_tent_axis`].
///
/// Domain [-1, 1]^2, measure area, density `(1 - |x|)(1 - |y|)`, the product of the two 1D
/// densities because the axes are independent (diagonal Jacobian). Kinks at x = 0 and y = 0, so the
/// support is given as a 2 x 2 grid of smooth pieces. Reference: PBRT 4th ed. §A.4.7; Mitsuba 3
/// `warp::square_to_tent`.
#[inline(always)]
pub fn square_to_tent(u: DVec2) -> DVec2 {
    DVec2::new(sample_tent_axis(u.x), sample_tent_axis(u.y))
}

/// Density of [`square_to_tent`].
#[inline]
pub fn square_to_tent_pdf(p: DVec2) -> f64 {
    if p.x.abs() <= 1.0 && p.y.abs() <= 1.0 {
        (1.0 - p.x.abs()) * (1.0 - p.y.abs())
    } else {
        0.0
    }
}

/// Inverse of [`square_to_tent`].
#[inline]
pub fn tent_to_square(p: DVec2) -> DVec2 {
    DVec2::new(invert_tent_axis(p.x), invert_tent_axis(p.y))
}

/// Sample the linear density `p(x) = 2((1 - x) a + x b) / (a + b)` on [0, 1] (a, b >= 0, a + b > 0)
/// by inverting its CDF `x((2 - x) a + x b) / (a + b)`; written as
/// `x = u (a + b) / (a + sqrt(lerp(u, a^2, b^2)))`, the root that does not cancel (PBRT 4th ed. §A.4.2).
#[inline(always)]
pub fn sample_linear(u: f64, a: f64, b: f64) -> f64 {
    if u == 0.0 && a == 0.0 {
        return 0.0;
    }
    let x = u * (a + b) / (a + ((1.0 - u) * a * a + u * b * b).sqrt());
    x.min(1.0 - f64::EPSILON / 2.0)
}

/// Density of [`sample_linear`].
#[inline]
pub fn linear_pdf(x: f64, a: f64, b: f64) -> f64 {
    if !(0.0..=1.0).contains(&x) {
        return 0.0;
    }
    2.0 * ((1.0 - x) * a + x * b) / (a + b)
}

/// CDF of the linear density: the inverse of [`sample_linear`].
#[inline]
pub fn invert_linear(x: f64, a: f64, b: f64) -> f64 {
    x * (a * (2.0 - x) + b * x) / (a + b)
}

/// Bilinear warp on [0, 1]^2 (id `bilinear`) for corner weights `w = [w00, w10, w01, w11]`
/// (at (0,0), (1,0), (0,1), (1,1)).
///
/// Domain [0, 1]^2, measure area, density `4 bilerp(w; x, y) / (w00 + w10 + w01 + w11)`. Derivation:
/// the marginal of y is linear with end weights `w00 + w10` and `w01 + w11`; given y, x is linear
/// between `lerp(y, w00, w01)` and `lerp(y, w10, w11)`: two 1D inversions (the marginal/conditional
/// method), triangular Jacobian. Reference: PBRT 4th ed. §A.4.3 (`SampleBilinear`).
#[inline(always)]
pub fn square_to_bilinear(u: DVec2, w: [f64; 4]) -> DVec2 {
    let y = sample_linear(u.y, w[0] + w[1], w[2] + w[3]);
    let x = sample_linear(
        u.x,
        (1.0 - y) * w[0] + y * w[2],
        (1.0 - y) * w[1] + y * w[3],
    );
    DVec2::new(x, y)
}

/// Density of [`square_to_bilinear`].
#[inline]
pub fn square_to_bilinear_pdf(p: DVec2, w: [f64; 4]) -> f64 {
    if !(0.0..=1.0).contains(&p.x) || !(0.0..=1.0).contains(&p.y) {
        return 0.0;
    }
    let (x, y) = (p.x, p.y);
    let f =
        (1.0 - x) * (1.0 - y) * w[0] + x * (1.0 - y) * w[1] + (1.0 - x) * y * w[2] + x * y * w[3];
    4.0 * f / (w[0] + w[1] + w[2] + w[3])
}

/// Inverse of [`square_to_bilinear`].
#[inline]
pub fn bilinear_to_square(p: DVec2, w: [f64; 4]) -> DVec2 {
    let uy = invert_linear(p.y, w[0] + w[1], w[2] + w[3]);
    let ux = invert_linear(
        p.x,
        (1.0 - p.y) * w[0] + p.y * w[2],
        (1.0 - p.y) * w[1] + p.y * w[3],
    );
    DVec2::new(ux, uy)
}

/// [`Warp`] for [`square_to_uniform_square`].
#[derive(Debug, Clone, Copy, Default)]
pub struct UniformSquare;

impl Warp for UniformSquare {
    type Point = DVec2;
    fn name(&self) -> String {
        "uniform_square".into()
    }
    fn sample(&self, u: DVec2) -> DVec2 {
        square_to_uniform_square(u)
    }
    fn pdf(&self, p: DVec2) -> f64 {
        square_to_uniform_square_pdf(p)
    }
    fn inverse(&self, p: DVec2) -> Option<DVec2> {
        Some(uniform_square_to_square(p))
    }
    fn support(&self) -> Support {
        Support::rect(DVec2::ZERO, DVec2::ONE)
    }
    fn bounds(&self) -> (DVec2, DVec2) {
        (DVec2::ZERO, DVec2::ONE)
    }
}

/// [`Warp`] for [`square_to_tent`].
#[derive(Debug, Clone, Copy, Default)]
pub struct Tent;

impl Warp for Tent {
    type Point = DVec2;
    fn name(&self) -> String {
        "tent".into()
    }
    fn sample(&self, u: DVec2) -> DVec2 {
        square_to_tent(u)
    }
    fn pdf(&self, p: DVec2) -> f64 {
        square_to_tent_pdf(p)
    }
    fn inverse(&self, p: DVec2) -> Option<DVec2> {
        Some(tent_to_square(p))
    }
    fn support(&self) -> Support {
        Support::Plane(vec![PlanarPiece::Grid {
            min: DVec2::splat(-1.0),
            max: DVec2::ONE,
            nx: 2,
            ny: 2,
        }])
    }
}

/// [`Warp`] for [`square_to_bilinear`].
#[derive(Debug, Clone, Copy)]
pub struct Bilinear {
    /// Corner weights `[w00, w10, w01, w11]`.
    pub w: [f64; 4],
}

impl Bilinear {
    /// Validate the weights: finite, non-negative, positive sum.
    pub fn new(w: [f64; 4]) -> Result<Bilinear, super::WarpError> {
        if w.iter().any(|v| !v.is_finite() || *v < 0.0) || w.iter().sum::<f64>() <= 0.0 {
            return Err(super::WarpError::param(
                "bilinear",
                "w",
                format!("{w:?}"),
                "finite, >= 0, positive sum",
            ));
        }
        Ok(Bilinear { w })
    }
}

impl Warp for Bilinear {
    type Point = DVec2;
    fn name(&self) -> String {
        let w = self.w;
        format!("bilinear(w=[{}, {}, {}, {}])", w[0], w[1], w[2], w[3])
    }
    fn sample(&self, u: DVec2) -> DVec2 {
        square_to_bilinear(u, self.w)
    }
    fn pdf(&self, p: DVec2) -> f64 {
        square_to_bilinear_pdf(p, self.w)
    }
    fn inverse(&self, p: DVec2) -> Option<DVec2> {
        Some(bilinear_to_square(p, self.w))
    }
    fn support(&self) -> Support {
        Support::rect(DVec2::ZERO, DVec2::ONE)
    }
    fn bounds(&self) -> (DVec2, DVec2) {
        (DVec2::ZERO, DVec2::ONE)
    }
}
