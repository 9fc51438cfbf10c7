//! Private stand-ins for the warps the lead is writing in `crate::warp` (same names, same maths).
//! Deleted as soon as `main` has the real ones.

#![allow(dead_code)]

use crate::math::{FRAC_1_PI, INV_2PI, INV_4PI, PI, TAU, safe_sqrt, sin_cos};
use glam::{DVec2, DVec3};

/// Uniform on the upper hemisphere, density 1/(2 pi) per steradian.
#[inline]
pub fn square_to_uniform_hemisphere(u: DVec2) -> DVec3 {
    let z = u.x;
    let r = safe_sqrt(1.0 - z * z);
    let (s, c) = sin_cos(TAU * u.y);
    DVec3::new(r * c, r * s, z)
}

/// Density of [`square_to_uniform_hemisphere`].
#[inline]
pub fn square_to_uniform_hemisphere_pdf(w: DVec3) -> f64 {
    if w.z >= 0.0 { INV_2PI } else { 0.0 }
}

/// Shirley-Chiu concentric map of the square onto the unit disk (area-preserving).
#[inline]
pub fn square_to_uniform_disk_concentric(u: DVec2) -> DVec2 {
    let a = 2.0 * u.x - 1.0;
    let b = 2.0 * u.y - 1.0;
    if a == 0.0 && b == 0.0 {
        return DVec2::ZERO;
    }
    let (r, phi) = if a * a > b * b {
        (a, (PI / 4.0) * (b / a))
    } else {
        (b, PI / 2.0 - (PI / 4.0) * (a / b))
    };
    let (s, c) = sin_cos(phi);
    DVec2::new(r * c, r * s)
}

/// Malley's method: concentric disk point lifted to the hemisphere, density cos(theta)/pi.
#[inline]
pub fn square_to_cosine_hemisphere(u: DVec2) -> DVec3 {
    let d = square_to_uniform_disk_concentric(u);
    DVec3::new(d.x, d.y, safe_sqrt(1.0 - d.length_squared()))
}

/// Density of [`square_to_cosine_hemisphere`].
#[inline]
pub fn square_to_cosine_hemisphere_pdf(w: DVec3) -> f64 {
    if w.z >= 0.0 { w.z * FRAC_1_PI } else { 0.0 }
}

/// Uniform barycentrics (b0, b1, b2) on a triangle (square-root parametrisation).
#[inline]
pub fn square_to_uniform_triangle(u: DVec2) -> DVec3 {
    let su = u.x.sqrt();
    let b0 = 1.0 - su;
    let b1 = u.y * su;
    DVec3::new(b0, b1, 1.0 - b0 - b1)
}

/// Uniform on the unit sphere, density 1/(4 pi).
#[inline]
pub fn square_to_uniform_sphere(u: DVec2) -> DVec3 {
    let z = 1.0 - 2.0 * u.x;
    let r = safe_sqrt(1.0 - z * z);
    let (s, c) = sin_cos(TAU * u.y);
    DVec3::new(r * c, r * s, z)
}

/// Density of [`square_to_uniform_sphere`].
#[inline]
pub fn square_to_uniform_sphere_pdf(_w: DVec3) -> f64 {
    INV_4PI
}

/// Uniform on the cap of directions within angle acos(cos_max) of +z, density 1/(2 pi (1 - cos_max)).
#[inline]
pub fn square_to_uniform_cone(u: DVec2, cos_max: f64) -> DVec3 {
    let z = 1.0 - u.x * (1.0 - cos_max);
    let r = safe_sqrt(1.0 - z * z);
    let (s, c) = sin_cos(TAU * u.y);
    DVec3::new(r * c, r * s, z)
}
