//! Warps onto the unit disk: the lecture's naive polar map and its fix, Shirley-Chiu's concentric
//! map, and rejection from the square.

use super::{Support, Warp};
use crate::math::{FRAC_PI_2, FRAC_PI_4, INV_2PI, TAU, sin_cos, sin_cos_quarter};
use glam::DVec2;
use std::f64::consts::FRAC_1_PI;

/// The lecture's naive polar map (id `naive_disk_polar`): `r = u1`, `theta = 2 pi u2`.
///
/// Domain: unit disk; measure area. It is *not* uniform: the polar map has Jacobian
/// `|d(x, y) / d(r, theta)| = r`, and `(r, theta)` has density `1 / (2 pi)`, so the true density is
/// `p(x, y) = 1 / (2 pi r)`: samples clump at the centre (lecture slides 11-12, 26). It is listed as a
/// correct warp *with that density*; claiming `1 / pi` for it is a planted bug.
#[inline(always)]
pub fn square_to_naive_disk_polar(u: DVec2) -> DVec2 {
    let (s, c) = sin_cos(TAU * u.y);
    DVec2::new(u.x * c, u.x * s)
}

/// Density of [`square_to_naive_disk_polar`]: `1 / (2 pi r)` inside the disk (infinite at r = 0).
#[inline]
pub fn square_to_naive_disk_polar_pdf(p: DVec2) -> f64 {
    let r = p.length();
    if r <= 1.0 { INV_2PI / r } else { 0.0 }
}

/// Inverse of [`square_to_naive_disk_polar`]: `(r, theta / 2 pi)`.
#[inline]
pub fn naive_disk_polar_to_square(p: DVec2) -> DVec2 {
    let phi = p.y.atan2(p.x);
    DVec2::new(
        p.length(),
        if phi < 0.0 { phi + TAU } else { phi } * INV_2PI,
    )
}

/// Uniform disk by the polar map with `r = sqrt(u1)` (id `uniform_disk_polar`).
///
/// Domain: unit disk; measure area; density `1 / pi`. Derivation (lecture slides 32-34, PBRT 4th ed.
/// §A.5.1): want `p(x, y) = 1 / pi`, so `p(r, theta) = r p(x, y) = r / pi`; marginal `p(r) = 2r`,
/// CDF `r^2`, inverted `r = sqrt(u1)`; conditional `p(theta | r) = 1 / (2 pi)`, `theta = 2 pi u2`.
#[inline(always)]
pub fn square_to_uniform_disk_polar(u: DVec2) -> DVec2 {
    let r = u.x.sqrt();
    let (s, c) = sin_cos(TAU * u.y);
    DVec2::new(r * c, r * s)
}

/// Density of the uniform disk: `1 / pi` inside, 0 outside.
#[inline]
pub fn square_to_uniform_disk_pdf(p: DVec2) -> f64 {
    if p.length_squared() <= 1.0 {
        FRAC_1_PI
    } else {
        0.0
    }
}

/// Density of [`square_to_uniform_disk_polar`] (= [`square_to_uniform_disk_pdf`]).
#[inline]
pub fn square_to_uniform_disk_polar_pdf(p: DVec2) -> f64 {
    square_to_uniform_disk_pdf(p)
}

/// Inverse of [`square_to_uniform_disk_polar`]: `(r^2, theta / 2 pi)`.
#[inline]
pub fn uniform_disk_polar_to_square(p: DVec2) -> DVec2 {
    let phi = p.y.atan2(p.x);
    DVec2::new(
        p.length_squared(),
        if phi < 0.0 { phi + TAU } else { phi } * INV_2PI,
    )
}

/// Shirley-Chiu concentric map (id `uniform_disk_concentric`): concentric squares of [-1, 1]^2 go
/// to concentric circles, which keeps strata compact (less distortion than the polar map).
///
/// Domain: unit disk; measure area; density `1 / pi`. With `(a, b) = 2u - 1`, in the wedge
/// |a| > |b|: `r = a`, `theta = (pi/4)(b/a)`; else `r = b`, `theta = pi/2 - (pi/4)(a/b)`. In each
/// wedge the map is area-preserving up to the constant `pi / 4` (its Jacobian determinant with
/// respect to (a, b) is `pi / 4`, and (a, b) has density 1/4): `1/4 / (pi/4) = 1/pi`.
/// Reference: Shirley and Chiu, "A Low Distortion Map Between Disk and Square", JGT 1997;
/// PBRT 4th ed. §A.5.1.
#[inline(always)]
pub fn square_to_uniform_disk_concentric(u: DVec2) -> DVec2 {
    let a = 2.0 * u.x - 1.0;
    let b = 2.0 * u.y - 1.0;
    // Branch-free wedge choice so that loops over this function vectorise.
    let first = a.abs() > b.abs();
    let r = if first { a } else { b };
    let num = if first { b } else { a };
    let q = if r == 0.0 { 0.0 } else { num / r };
    // theta = phi in the first wedge and pi/2 - phi in the second, with phi = (pi/4) q in
    // [-pi/4, pi/4]: so (cos theta, sin theta) is (cos phi, sin phi) or (sin phi, cos phi), and
    // no range reduction is needed.
    let (s, c) = sin_cos_quarter(FRAC_PI_4 * q);
    let (cos_t, sin_t) = if first { (c, s) } else { (s, c) };
    DVec2::new(r * cos_t, r * sin_t)
}

/// Density of [`square_to_uniform_disk_concentric`] (= [`square_to_uniform_disk_pdf`]).
#[inline]
pub fn square_to_uniform_disk_concentric_pdf(p: DVec2) -> f64 {
    square_to_uniform_disk_pdf(p)
}

/// Inverse of [`square_to_uniform_disk_concentric`]: recover the wedge from |x| vs |y|, the signed
/// radius from the sign of the dominant coordinate, and the angle by `atan`.
#[inline]
pub fn uniform_disk_concentric_to_square(p: DVec2) -> DVec2 {
    let r = p.length();
    let (a, b);
    if r == 0.0 {
        (a, b) = (0.0, 0.0);
    } else if p.x.abs() >= p.y.abs() {
        // theta in [-pi/4, pi/4] and r = a carries the sign of x.
        a = r.copysign(p.x);
        let theta = (p.y / p.x).atan();
        b = a * theta / FRAC_PI_4;
    } else {
        // theta in [pi/4, 3pi/4] measured from the direction of p / b.
        b = r.copysign(p.y);
        let theta = (p.y / b).atan2(p.x / b);
        a = b * (FRAC_PI_2 - theta) / FRAC_PI_4;
    }
    DVec2::new(0.5 * (a + 1.0), 0.5 * (b + 1.0))
}

/// Rejection sampling of the unit disk (id `uniform_disk_rejection`): draw `(x, y)` uniform on
/// [-1, 1]^2 until `x^2 + y^2 < 1` (lecture slides 8-9: target `f = 1` on the disk, proposal
/// density 1/4 on the square, bound c = 4). Consumes a stream of uniforms (`next` returns values in
/// [0, 1)); acceptance probability pi/4, so 8/pi uniforms per sample on average.
///
/// Domain: unit disk; measure area; density `1 / pi` (the proposal restricted to the accepted set
/// and renormalised: `(1/4) / (pi/4)`).
#[inline]
pub fn sample_uniform_disk_rejection(mut next: impl FnMut() -> f64) -> DVec2 {
    loop {
        let x = 2.0 * next() - 1.0;
        let y = 2.0 * next() - 1.0;
        if x * x + y * y < 1.0 {
            return DVec2::new(x, y);
        }
    }
}

macro_rules! disk_warp {
    ($(#[$doc:meta])* $ty:ident, $id:literal, $fwd:ident, $pdf:ident, $inv:ident, $support:expr) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, Default)]
        pub struct $ty;

        impl Warp for $ty {
            type Point = DVec2;
            fn name(&self) -> String {
                $id.into()
            }
            fn sample(&self, u: DVec2) -> DVec2 {
                $fwd(u)
            }
            fn pdf(&self, p: DVec2) -> f64 {
                $pdf(p)
            }
            fn inverse(&self, p: DVec2) -> Option<DVec2> {
                Some($inv(p))
            }
            fn support(&self) -> Support {
                $support
            }
        }
    };
}

disk_warp!(
    /// [`Warp`] for [`square_to_naive_disk_polar`] with its true density `1 / (2 pi r)`.
    NaiveDiskPolar, "naive_disk_polar", square_to_naive_disk_polar, square_to_naive_disk_polar_pdf,
    naive_disk_polar_to_square, Support::unit_disk()
);
disk_warp!(
    /// [`Warp`] for [`square_to_uniform_disk_polar`].
    UniformDiskPolar, "uniform_disk_polar", square_to_uniform_disk_polar, square_to_uniform_disk_polar_pdf,
    uniform_disk_polar_to_square, Support::unit_disk()
);
disk_warp!(
    /// [`Warp`] for [`square_to_uniform_disk_concentric`].
    UniformDiskConcentric, "uniform_disk_concentric", square_to_uniform_disk_concentric,
    square_to_uniform_disk_concentric_pdf, uniform_disk_concentric_to_square, Support::unit_disk()
);
