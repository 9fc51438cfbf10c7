//! Warps onto the sphere and hemisphere: uniform sphere, uniform hemisphere, cosine-weighted
//! hemisphere (Malley's method and direct inversion), uniform cone, von Mises-Fisher.
//!
//! Directions are unit vectors; densities are per steradian. In spherical coordinates
//! `d omega = sin theta d theta d phi = dz d phi` (z = cos theta; lecture slides 36-43), so a
//! density `p(theta, phi)` on the parameters becomes `p(omega) = p(theta, phi) / sin theta`.

use super::{Support, Warp, WarpError};
use crate::math::{INV_2PI, INV_4PI, TAU, safe_sqrt, sin_cos, spherical_phi};
use glam::{DVec2, DVec3};
use std::f64::consts::FRAC_1_PI;

#[inline(always)]
fn from_z_phi(z: f64, phi: f64) -> DVec3 {
    let r = safe_sqrt(1.0 - z * z);
    let (s, c) = sin_cos(phi);
    DVec3::new(r * c, r * s, z)
}

/// Uniform direction on the unit sphere (id `uniform_sphere`): `z = 1 - 2 u1`, `phi = 2 pi u2`.
///
/// Domain S^2; measure solid angle; density `1 / (4 pi)`. Derivation: `dz d phi = d omega`
/// (Archimedes' hat-box theorem) and `(z, phi)` is uniform on [-1, 1] x [0, 2 pi), area 4 pi.
/// Reference: PBRT 4th ed. §A.5.2.
///
/// ```
/// let w = mcverify::warp::square_to_uniform_sphere(glam::DVec2::new(0.0, 0.0));
/// assert_eq!(w, glam::DVec3::Z);
/// ```
#[inline(always)]
pub fn square_to_uniform_sphere(u: DVec2) -> DVec3 {
    from_z_phi(1.0 - 2.0 * u.x, TAU * u.y)
}

/// Density of [`square_to_uniform_sphere`]: `1 / (4 pi)`.
#[inline]
pub fn square_to_uniform_sphere_pdf(_w: DVec3) -> f64 {
    INV_4PI
}

/// Inverse of [`square_to_uniform_sphere`].
#[inline]
pub fn uniform_sphere_to_square(w: DVec3) -> DVec2 {
    DVec2::new(0.5 * (1.0 - w.z), spherical_phi(w) * INV_2PI)
}

/// Uniform direction on the upper hemisphere (id `uniform_hemisphere`): `theta = acos u1`, i.e.
/// `z = u1`, and `phi = 2 pi u2`.
///
/// Domain: z >= 0; measure solid angle; density `1 / (2 pi)`. Derivation (lecture slides 44-45):
/// `p(theta, phi) = sin theta / (2 pi)`; marginal `p(theta) = sin theta`, CDF `1 - cos theta`,
/// inverted `theta = acos u1` (using 1 - u1 ~ u1); conditional `1 / (2 pi)`. PBRT 4th ed. §A.5.2.
#[inline(always)]
pub fn square_to_uniform_hemisphere(u: DVec2) -> DVec3 {
    from_z_phi(u.x, TAU * u.y)
}

/// Density of [`square_to_uniform_hemisphere`]: `1 / (2 pi)` for z >= 0, else 0.
#[inline]
pub fn square_to_uniform_hemisphere_pdf(w: DVec3) -> f64 {
    if w.z >= 0.0 { INV_2PI } else { 0.0 }
}

/// Inverse of [`square_to_uniform_hemisphere`].
#[inline]
pub fn uniform_hemisphere_to_square(w: DVec3) -> DVec2 {
    DVec2::new(w.z, spherical_phi(w) * INV_2PI)
}

/// Cosine-weighted hemisphere by Malley's method (id `cosine_hemisphere`): a uniform point on the
/// disk (concentric map) lifted to the hemisphere, `z = sqrt(1 - x^2 - y^2)`.
///
/// Domain z >= 0; measure solid angle; density `cos theta / pi`. Why it works (lecture slide 51):
/// projecting the hemisphere onto the disk has Jacobian `d A = cos theta d omega`, so a uniform disk
/// density `1 / pi` becomes `cos theta / pi` per steradian. PBRT 4th ed. §A.5.3; Mitsuba 3
/// `warp::square_to_cosine_hemisphere`.
#[inline(always)]
pub fn square_to_cosine_hemisphere(u: DVec2) -> DVec3 {
    let d = super::square_to_uniform_disk_concentric(u);
    DVec3::new(d.x, d.y, safe_sqrt(1.0 - d.length_squared()))
}

/// Density of the cosine-weighted hemisphere: `max(z, 0) / pi`.
#[inline]
pub fn square_to_cosine_hemisphere_pdf(w: DVec3) -> f64 {
    if w.z >= 0.0 { w.z * FRAC_1_PI } else { 0.0 }
}

/// Inverse of [`square_to_cosine_hemisphere`]: drop z and invert the concentric map.
#[inline]
pub fn cosine_hemisphere_to_square(w: DVec3) -> DVec2 {
    super::uniform_disk_concentric_to_square(DVec2::new(w.x, w.y))
}

/// Cosine-weighted hemisphere by direct inversion (id `cosine_hemisphere_inversion`): `sin theta =
/// sqrt(u1)`, `phi = 2 pi u2` (the lecture's exercise, slide 50).
///
/// Derivation: `p(omega) = cos theta / pi` gives `p(theta, phi) = cos theta sin theta / pi`; marginal
/// `p(theta) = 2 sin theta cos theta`, CDF `sin^2 theta` = u1; conditional `1 / (2 pi)`.
/// Density `cos theta / pi` per steradian.
#[inline(always)]
pub fn square_to_cosine_hemisphere_inversion(u: DVec2) -> DVec3 {
    from_z_phi(safe_sqrt(1.0 - u.x), TAU * u.y)
}

/// Density of [`square_to_cosine_hemisphere_inversion`] (= [`square_to_cosine_hemisphere_pdf`]).
#[inline]
pub fn square_to_cosine_hemisphere_inversion_pdf(w: DVec3) -> f64 {
    square_to_cosine_hemisphere_pdf(w)
}

/// Inverse of [`square_to_cosine_hemisphere_inversion`]: `(1 - z^2, phi / 2 pi)`.
#[inline]
pub fn cosine_hemisphere_inversion_to_square(w: DVec3) -> DVec2 {
    DVec2::new(w.x * w.x + w.y * w.y, spherical_phi(w) * INV_2PI)
}

/// Uniform direction in the cone `theta <= theta_max` about +z (id `uniform_cone`):
/// `z = 1 - u1 (1 - cos_max)`, `phi = 2 pi u2`.
///
/// Domain: the spherical cap z >= cos_max; measure solid angle; density `1 / (2 pi (1 - cos_max))`,
/// the reciprocal of the cap's solid angle (z is uniform on [cos_max, 1] because `d omega = dz d phi`).
/// Reference: PBRT 4th ed. §A.5.4 (`SampleUniformCone`).
#[inline(always)]
pub fn square_to_uniform_cone(u: DVec2, cos_max: f64) -> DVec3 {
    from_z_phi(1.0 - u.x * (1.0 - cos_max), TAU * u.y)
}

/// Density of [`square_to_uniform_cone`].
#[inline]
pub fn square_to_uniform_cone_pdf(w: DVec3, cos_max: f64) -> f64 {
    if w.z >= cos_max {
        INV_2PI / (1.0 - cos_max)
    } else {
        0.0
    }
}

/// Inverse of [`square_to_uniform_cone`].
#[inline]
pub fn uniform_cone_to_square(w: DVec3, cos_max: f64) -> DVec2 {
    DVec2::new((1.0 - w.z) / (1.0 - cos_max), spherical_phi(w) * INV_2PI)
}

/// Von Mises-Fisher direction about +z with concentration `kappa >= 0` (id `von_mises_fisher`).
///
/// Domain S^2; measure solid angle; density `kappa exp(kappa (z - 1)) / (2 pi (1 - exp(-2 kappa)))`
/// (= `kappa e^{kappa z} / (4 pi sinh kappa)`, rewritten so it never overflows). Derivation: the
/// density depends on z only and `d omega = dz d phi`, so z has density proportional to
/// `e^{kappa z}` on [-1, 1]; inverting its CDF gives
/// `z = 1 + ln(u1 + (1 - u1) e^{-2 kappa}) / kappa`, evaluated with `ln_1p`/`exp_m1` for small kappa.
/// kappa = 0 is the uniform sphere. Reference: W. Jakob, "Numerically stable sampling of the von
/// Mises-Fisher distribution on S^2", 2012; Mitsuba 3 `warp::square_to_von_mises_fisher`.
#[inline]
pub fn square_to_von_mises_fisher(u: DVec2, kappa: f64) -> DVec3 {
    let z = if kappa == 0.0 {
        1.0 - 2.0 * u.x
    } else {
        // u1 + (1 - u1) e^{-2k} = 1 + (u1 - 1)(1 - e^{-2k}); 1 - e^{-2k} = -expm1(-2k).
        1.0 + ((u.x - 1.0) * -(-2.0 * kappa).exp_m1()).ln_1p() / kappa
    };
    from_z_phi(z.clamp(-1.0, 1.0), TAU * u.y)
}

/// Density of [`square_to_von_mises_fisher`].
#[inline]
pub fn square_to_von_mises_fisher_pdf(w: DVec3, kappa: f64) -> f64 {
    if kappa == 0.0 {
        return INV_4PI;
    }
    kappa * (kappa * (w.z - 1.0)).exp() / (TAU * -(-2.0 * kappa).exp_m1())
}

/// Inverse of [`square_to_von_mises_fisher`]: the CDF of z, `(e^{k(z-1)} - e^{-2k}) / (1 - e^{-2k})`.
#[inline]
pub fn von_mises_fisher_to_square(w: DVec3, kappa: f64) -> DVec2 {
    let u1 = if kappa == 0.0 {
        0.5 * (1.0 - w.z)
    } else {
        let e2 = (-2.0 * kappa).exp_m1();
        ((kappa * (w.z - 1.0)).exp_m1() - e2) / -e2
    };
    DVec2::new(u1, spherical_phi(w) * INV_2PI)
}

macro_rules! simple_sphere_warp {
    ($(#[$doc:meta])* $ty:ident, $id:literal, $fwd:ident, $pdf:ident, $inv:ident, $support:expr) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, Default)]
        pub struct $ty;

        impl Warp for $ty {
            type Point = DVec3;
            fn name(&self) -> String {
                $id.into()
            }
            fn sample(&self, u: DVec2) -> DVec3 {
                $fwd(u)
            }
            fn pdf(&self, w: DVec3) -> f64 {
                $pdf(w)
            }
            fn inverse(&self, w: DVec3) -> Option<DVec2> {
                Some($inv(w))
            }
            fn support(&self) -> Support {
                $support
            }
        }
    };
}

simple_sphere_warp!(
    /// [`Warp`] for [`square_to_uniform_sphere`].
    UniformSphere, "uniform_sphere", square_to_uniform_sphere, square_to_uniform_sphere_pdf,
    uniform_sphere_to_square, Support::sphere()
);
simple_sphere_warp!(
    /// [`Warp`] for [`square_to_uniform_hemisphere`].
    UniformHemisphere, "uniform_hemisphere", square_to_uniform_hemisphere, square_to_uniform_hemisphere_pdf,
    uniform_hemisphere_to_square, Support::hemisphere()
);
simple_sphere_warp!(
    /// [`Warp`] for [`square_to_cosine_hemisphere`] (Malley's method).
    CosineHemisphere, "cosine_hemisphere", square_to_cosine_hemisphere, square_to_cosine_hemisphere_pdf,
    cosine_hemisphere_to_square, Support::hemisphere()
);
simple_sphere_warp!(
    /// [`Warp`] for [`square_to_cosine_hemisphere_inversion`].
    CosineHemisphereInversion, "cosine_hemisphere_inversion", square_to_cosine_hemisphere_inversion,
    square_to_cosine_hemisphere_inversion_pdf, cosine_hemisphere_inversion_to_square, Support::hemisphere()
);

/// [`Warp`] for [`square_to_uniform_cone`].
#[derive(Debug, Clone, Copy)]
pub struct UniformCone {
    /// Cosine of the half-angle, in [-1, 1).
    pub cos_max: f64,
}

impl UniformCone {
    /// A cone with `cos_max` in [-1, 1).
    pub fn new(cos_max: f64) -> Result<UniformCone, WarpError> {
        if !(-1.0..1.0).contains(&cos_max) {
            return Err(WarpError::param(
                "uniform_cone",
                "cos_max",
                cos_max,
                "in [-1, 1)",
            ));
        }
        Ok(UniformCone { cos_max })
    }
}

impl Warp for UniformCone {
    type Point = DVec3;
    fn name(&self) -> String {
        format!("uniform_cone(cos_max={})", self.cos_max)
    }
    fn sample(&self, u: DVec2) -> DVec3 {
        square_to_uniform_cone(u, self.cos_max)
    }
    fn pdf(&self, w: DVec3) -> f64 {
        square_to_uniform_cone_pdf(w, self.cos_max)
    }
    fn inverse(&self, w: DVec3) -> Option<DVec2> {
        Some(uniform_cone_to_square(w, self.cos_max))
    }
    fn support(&self) -> Support {
        Support::cap(self.cos_max)
    }
}

/// [`Warp`] for [`square_to_von_mises_fisher`].
#[derive(Debug, Clone, Copy)]
pub struct VonMisesFisher {
    /// Concentration, >= 0.
    pub kappa: f64,
}

impl VonMisesFisher {
    /// A vMF lobe; `kappa` finite and >= 0 (densities overflow nowhere: see the density's form).
    pub fn new(kappa: f64) -> Result<VonMisesFisher, WarpError> {
        if !kappa.is_finite() || kappa < 0.0 {
            return Err(WarpError::param(
                "von_mises_fisher",
                "kappa",
                kappa,
                "finite and >= 0",
            ));
        }
        Ok(VonMisesFisher { kappa })
    }
}

impl Warp for VonMisesFisher {
    type Point = DVec3;
    fn name(&self) -> String {
        format!("von_mises_fisher(kappa={})", self.kappa)
    }
    fn sample(&self, u: DVec2) -> DVec3 {
        square_to_von_mises_fisher(u, self.kappa)
    }
    fn pdf(&self, w: DVec3) -> f64 {
        square_to_von_mises_fisher_pdf(w, self.kappa)
    }
    fn inverse(&self, w: DVec3) -> Option<DVec2> {
        Some(von_mises_fisher_to_square(w, self.kappa))
    }
    fn support(&self) -> Support {
        Support::sphere()
    }
}
