//! Uniform sampling of a triangle.

use super::{PlanarPiece, Support, Warp, WarpError};
use crate::math::cross2;
use glam::{DVec2, DVec3};

/// Uniform barycentrics `(b0, b1, b2)` on a triangle by Heitz's low-distortion map (id
/// `uniform_triangle`): if `u1 < u2`, `b0 = u1 / 2`, `b1 = u2 - b0`; else `b1 = u2 / 2`,
/// `b0 = u1 - b1`; `b2 = 1 - b0 - b1`.
///
/// The map is piecewise linear with `|det J| = 1/2` on each half of the square, so `(b0, b1)` is
/// uniform on the reference triangle (area 1/2) and the point `b0 a + b1 b + b2 c` has area density
/// `1 / A`. Reference: E. Heitz, "A Low-Distortion Map Between Triangle and Square", 2019;
/// PBRT 4th ed. §6.5.4 (`SampleUniformTriangle`).
///
/// ```
/// let b = mcverify::warp::square_to_uniform_triangle(glam::DVec2::new(0.5, 0.5));
/// assert!((b.x + b.y + b.z - 1.0).abs() < 1e-15);
/// ```
#[inline(always)]
pub fn square_to_uniform_triangle(u: DVec2) -> DVec3 {
    let lower = u.x < u.y;
    let b0 = if lower { 0.5 * u.x } else { u.x - 0.5 * u.y };
    let b1 = if lower { u.y - 0.5 * u.x } else { 0.5 * u.y };
    DVec3::new(b0, b1, 1.0 - b0 - b1)
}

/// Inverse of [`square_to_uniform_triangle`]: from barycentrics back to the square.
#[inline]
pub fn uniform_triangle_to_square(b: DVec3) -> DVec2 {
    if b.x < b.y {
        DVec2::new(2.0 * b.x, b.y + b.x)
    } else {
        DVec2::new(b.x + b.y, 2.0 * b.y)
    }
}

/// A triangle in the plane with uniform sampling ([`square_to_uniform_triangle`]).
///
/// Domain: the triangle (a, b, c); measure area; density `1 / A` inside, 0 outside.
#[derive(Debug, Clone, Copy)]
pub struct UniformTriangle {
    /// First vertex.
    pub a: DVec2,
    /// Second vertex.
    pub b: DVec2,
    /// Third vertex.
    pub c: DVec2,
}

impl UniformTriangle {
    /// A triangle; fails if it is degenerate (zero area) or has non-finite vertices.
    pub fn new(a: DVec2, b: DVec2, c: DVec2) -> Result<UniformTriangle, WarpError> {
        let area = 0.5 * cross2(b - a, c - a);
        if !area.is_finite() || area.abs() < 1e-300 {
            return Err(WarpError::param(
                "uniform_triangle",
                "vertices",
                format!("{a}, {b}, {c}"),
                "a triangle of non-zero finite area",
            ));
        }
        Ok(UniformTriangle { a, b, c })
    }

    /// Area of the triangle.
    pub fn area(&self) -> f64 {
        0.5 * cross2(self.b - self.a, self.c - self.a).abs()
    }

    /// Barycentrics of `p` (with respect to a, b, c).
    pub fn barycentrics(&self, p: DVec2) -> DVec3 {
        let d = cross2(self.b - self.a, self.c - self.a);
        let b1 = cross2(p - self.a, self.c - self.a) / d;
        let b2 = cross2(self.b - self.a, p - self.a) / d;
        DVec3::new(1.0 - b1 - b2, b1, b2)
    }
}

impl Warp for UniformTriangle {
    type Point = DVec2;
    fn name(&self) -> String {
        format!(
            "uniform_triangle(a=({}, {}), b=({}, {}), c=({}, {}))",
            self.a.x, self.a.y, self.b.x, self.b.y, self.c.x, self.c.y
        )
    }
    fn sample(&self, u: DVec2) -> DVec2 {
        let b = square_to_uniform_triangle(u);
        self.a * b.x + self.b * b.y + self.c * b.z
    }
    fn pdf(&self, p: DVec2) -> f64 {
        let b = self.barycentrics(p);
        if b.x >= 0.0 && b.y >= 0.0 && b.z >= 0.0 {
            1.0 / self.area()
        } else {
            0.0
        }
    }
    fn inverse(&self, p: DVec2) -> Option<DVec2> {
        Some(uniform_triangle_to_square(self.barycentrics(p)))
    }
    fn support(&self) -> Support {
        // Counter-clockwise order for the polygon piece.
        let v = if cross2(self.b - self.a, self.c - self.a) > 0.0 {
            vec![self.a, self.b, self.c]
        } else {
            vec![self.a, self.c, self.b]
        };
        Support::Plane(vec![PlanarPiece::Polygon(v)])
    }
    fn bounds(&self) -> (DVec2, DVec2) {
        (
            self.a.min(self.b).min(self.c),
            self.a.max(self.b).max(self.c),
        )
    }
}
