//! Microfacet normal distributions in the local shading frame (normal = +z): Beckmann and GGX
//! (Trowbridge-Reitz), sampled proportionally to `D(h) cos theta_h`, isotropic or anisotropic; and
//! visible normals for a given direction: GGX (Heitz 2018) and Beckmann (Heitz and d'Eon 2014);
//! and the Smith Lambda functions of both.
//!
//! Both full distributions are sampled in *slope space*: with slopes `(x~, y~) = (h_x, h_y) / h_z`,
//! `D(h) = P22(x~, y~) / cos^4 theta_h` and `d omega_h = cos^3 theta_h d x~ d y~`, hence
//! `D(h) cos theta_h d omega_h = P22 d x~ d y~`: drawing slopes from P22 and normalising
//! `(x~, y~, 1)` yields normals with solid-angle density `D(h) cos theta_h` (Walter et al.,
//! "Microfacet Models for Refraction through Rough Surfaces", EGSR 2007; Heitz, "Understanding the
//! Masking-Shadowing Function", JCGT 2014, §2).

use super::{SphericalPiece, Support, Warp, WarpError};
use crate::math::{FRAC_1_PI, INV_2PI, TAU, safe_sqrt, sin_cos, spherical_phi};
use glam::{DVec2, DVec3};

/// Beckmann normal with density `D(h) cos theta_h` (id `beckmann`), roughness `alpha_x`, `alpha_y`.
///
/// Slope distribution `P22 = exp(-x~^2/ax^2 - y~^2/ay^2) / (pi ax ay)`, a Gaussian: by Box-Muller,
/// `(x~, y~) = sqrt(-ln(1 - u1)) (ax cos 2 pi u2, ay sin 2 pi u2)`; `h = normalize(x~, y~, 1)`.
/// Domain z > 0; measure solid angle. PBRT 3rd ed. §8.4.3.
#[inline]
pub fn square_to_beckmann(u: DVec2, alpha_x: f64, alpha_y: f64) -> DVec3 {
    let r = safe_sqrt(-(-u.x).ln_1p());
    let (s, c) = sin_cos(TAU * u.y);
    DVec3::new(alpha_x * r * c, alpha_y * r * s, 1.0).normalize()
}

/// Beckmann `D(h) = exp(-tan^2 theta (cos^2 phi / ax^2 + sin^2 phi / ay^2)) / (pi ax ay cos^4 theta)`.
#[inline]
pub fn beckmann_d(h: DVec3, alpha_x: f64, alpha_y: f64) -> f64 {
    if h.z <= 0.0 {
        return 0.0;
    }
    let z2 = h.z * h.z;
    let e = (h.x * h.x / (alpha_x * alpha_x) + h.y * h.y / (alpha_y * alpha_y)) / z2;
    (-e).exp() * FRAC_1_PI / (alpha_x * alpha_y * z2 * z2)
}

/// Density of [`square_to_beckmann`]: `D(h) cos theta_h`.
#[inline]
pub fn square_to_beckmann_pdf(h: DVec3, alpha_x: f64, alpha_y: f64) -> f64 {
    beckmann_d(h, alpha_x, alpha_y) * h.z.max(0.0)
}

/// Inverse of [`square_to_beckmann`]: slopes back to the Gaussian's polar coordinates.
#[inline]
pub fn beckmann_to_square(h: DVec3, alpha_x: f64, alpha_y: f64) -> DVec2 {
    let s = DVec2::new(h.x / (h.z * alpha_x), h.y / (h.z * alpha_y));
    let phi = spherical_phi(DVec3::new(s.x, s.y, 0.0));
    DVec2::new(-(-s.length_squared()).exp_m1(), phi * INV_2PI)
}

/// GGX / Trowbridge-Reitz normal with density `D(h) cos theta_h` (id `ggx`).
///
/// Slope distribution `P22 = 1 / (pi ax ay (1 + x~^2/ax^2 + y~^2/ay^2)^2)`. In stretched slopes
/// `s = (x~/ax, y~/ay)` it is radial with CDF `rho^2 / (1 + rho^2)` in `rho = |s|`, so
/// `rho = sqrt(u1 / (1 - u1))`, azimuth `2 pi u2`. Domain z > 0; measure solid angle.
/// Reference: Walter et al. 2007, eq. 35-36; PBRT 4th ed. §9.6.1.
#[inline]
pub fn square_to_ggx(u: DVec2, alpha_x: f64, alpha_y: f64) -> DVec3 {
    let rho = (u.x / (1.0 - u.x)).sqrt();
    let (s, c) = sin_cos(TAU * u.y);
    DVec3::new(alpha_x * rho * c, alpha_y * rho * s, 1.0).normalize()
}

/// GGX `D(h) = 1 / (pi ax ay cos^4 theta (1 + tan^2 theta (cos^2 phi / ax^2 + sin^2 phi / ay^2))^2)`.
#[inline]
pub fn ggx_d(h: DVec3, alpha_x: f64, alpha_y: f64) -> f64 {
    if h.z <= 0.0 {
        return 0.0;
    }
    // Written as 1 / (pi ax ay (x^2/ax^2 + y^2/ay^2 + z^2)^2) for a unit h, which is the same value.
    let t = h.x * h.x / (alpha_x * alpha_x) + h.y * h.y / (alpha_y * alpha_y) + h.z * h.z;
    FRAC_1_PI / (alpha_x * alpha_y * t * t)
}

/// Density of [`square_to_ggx`]: `D(h) cos theta_h`.
#[inline]
pub fn square_to_ggx_pdf(h: DVec3, alpha_x: f64, alpha_y: f64) -> f64 {
    ggx_d(h, alpha_x, alpha_y) * h.z.max(0.0)
}

/// Inverse of [`square_to_ggx`].
#[inline]
pub fn ggx_to_square(h: DVec3, alpha_x: f64, alpha_y: f64) -> DVec2 {
    let s = DVec2::new(h.x / (h.z * alpha_x), h.y / (h.z * alpha_y));
    let rho2 = s.length_squared();
    let phi = spherical_phi(DVec3::new(s.x, s.y, 0.0));
    DVec2::new(rho2 / (1.0 + rho2), phi * INV_2PI)
}

/// Smith masking `G1(w) = 1 / (1 + Lambda(w))` for GGX, with
/// `Lambda = (-1 + sqrt(1 + (ax^2 w_x^2 + ay^2 w_y^2) / w_z^2)) / 2` (Heitz 2014, eq. 86).
#[inline]
pub fn ggx_g1(w: DVec3, alpha_x: f64, alpha_y: f64) -> f64 {
    if w.z <= 0.0 {
        return 0.0;
    }
    let a2t2 = (alpha_x * alpha_x * w.x * w.x + alpha_y * alpha_y * w.y * w.y) / (w.z * w.z);
    2.0 / (1.0 + (1.0 + a2t2).sqrt())
}

/// GGX visible normal for the outgoing direction `wo` (z > 0) (id `ggx_visible`).
///
/// Heitz's construction: stretch `wo` to the unit-roughness configuration, sample the projected
/// area of the hemisphere seen from it (a uniform disk point, warped into the visible half-disk),
/// lift to the hemisphere and unstretch. Domain: `h . z > 0` and `h . wo > 0` (a lune); measure
/// solid angle; density `D_wo(h) = G1(wo) max(0, wo . h) D(h) / wo.z`. Reference: E. Heitz,
/// "Sampling the GGX Distribution of Visible Normals", JCGT 7(4), 2018.
#[inline]
pub fn square_to_ggx_visible(u: DVec2, wo: DVec3, alpha_x: f64, alpha_y: f64) -> DVec3 {
    let vh = DVec3::new(alpha_x * wo.x, alpha_y * wo.y, wo.z).normalize();
    let lensq = vh.x * vh.x + vh.y * vh.y;
    let t1 = if lensq > 0.0 {
        DVec3::new(-vh.y, vh.x, 0.0) / lensq.sqrt()
    } else {
        DVec3::X
    };
    let t2 = vh.cross(t1);
    let r = u.x.sqrt();
    let (s, c) = sin_cos(TAU * u.y);
    let p1 = r * c;
    let mut p2 = r * s;
    let blend = 0.5 * (1.0 + vh.z);
    p2 = (1.0 - blend) * safe_sqrt(1.0 - p1 * p1) + blend * p2;
    let nh = t1 * p1 + t2 * p2 + vh * safe_sqrt(1.0 - p1 * p1 - p2 * p2);
    DVec3::new(alpha_x * nh.x, alpha_y * nh.y, nh.z.max(0.0)).normalize()
}

/// Density of [`square_to_ggx_visible`].
#[inline]
pub fn square_to_ggx_visible_pdf(h: DVec3, wo: DVec3, alpha_x: f64, alpha_y: f64) -> f64 {
    let cos = wo.dot(h);
    if cos <= 0.0 || h.z <= 0.0 || wo.z <= 0.0 {
        return 0.0;
    }
    ggx_g1(wo, alpha_x, alpha_y) * cos * ggx_d(h, alpha_x, alpha_y) / wo.z
}

fn check_alpha(warp: &'static str, ax: f64, ay: f64) -> Result<(), WarpError> {
    for (name, a) in [("alpha_x", ax), ("alpha_y", ay)] {
        if !a.is_finite() || a < 1e-4 {
            return Err(WarpError::param(warp, name, a, "finite and >= 1e-4"));
        }
    }
    Ok(())
}

fn alpha_name(id: &str, ax: f64, ay: f64) -> String {
    if ax == ay {
        format!("{id}(alpha={ax})")
    } else {
        format!("{id}(alpha_x={ax}, alpha_y={ay})")
    }
}

/// [`Warp`] for [`square_to_beckmann`].
#[derive(Debug, Clone, Copy)]
pub struct Beckmann {
    /// Roughness along x.
    pub alpha_x: f64,
    /// Roughness along y.
    pub alpha_y: f64,
}

impl Beckmann {
    /// Validated constructor (alphas finite, >= 1e-4).
    pub fn new(alpha_x: f64, alpha_y: f64) -> Result<Beckmann, WarpError> {
        check_alpha("beckmann", alpha_x, alpha_y)?;
        Ok(Beckmann { alpha_x, alpha_y })
    }
}

impl Warp for Beckmann {
    type Point = DVec3;
    fn name(&self) -> String {
        alpha_name("beckmann", self.alpha_x, self.alpha_y)
    }
    fn sample(&self, u: DVec2) -> DVec3 {
        square_to_beckmann(u, self.alpha_x, self.alpha_y)
    }
    fn pdf(&self, h: DVec3) -> f64 {
        square_to_beckmann_pdf(h, self.alpha_x, self.alpha_y)
    }
    fn inverse(&self, h: DVec3) -> Option<DVec2> {
        Some(beckmann_to_square(h, self.alpha_x, self.alpha_y))
    }
    fn support(&self) -> Support {
        Support::hemisphere()
    }
}

/// [`Warp`] for [`square_to_ggx`].
#[derive(Debug, Clone, Copy)]
pub struct Ggx {
    /// Roughness along x.
    pub alpha_x: f64,
    /// Roughness along y.
    pub alpha_y: f64,
}

impl Ggx {
    /// Validated constructor (alphas finite, >= 1e-4).
    pub fn new(alpha_x: f64, alpha_y: f64) -> Result<Ggx, WarpError> {
        check_alpha("ggx", alpha_x, alpha_y)?;
        Ok(Ggx { alpha_x, alpha_y })
    }
}

impl Warp for Ggx {
    type Point = DVec3;
    fn name(&self) -> String {
        alpha_name("ggx", self.alpha_x, self.alpha_y)
    }
    fn sample(&self, u: DVec2) -> DVec3 {
        square_to_ggx(u, self.alpha_x, self.alpha_y)
    }
    fn pdf(&self, h: DVec3) -> f64 {
        square_to_ggx_pdf(h, self.alpha_x, self.alpha_y)
    }
    fn inverse(&self, h: DVec3) -> Option<DVec2> {
        Some(ggx_to_square(h, self.alpha_x, self.alpha_y))
    }
    fn support(&self) -> Support {
        Support::hemisphere()
    }
}

/// [`Warp`] for [`square_to_ggx_visible`].
#[derive(Debug, Clone, Copy)]
pub struct GgxVisible {
    /// Outgoing direction (unit, z > 0).
    pub wo: DVec3,
    /// Roughness along x.
    pub alpha_x: f64,
    /// Roughness along y.
    pub alpha_y: f64,
}

impl GgxVisible {
    /// Validated constructor: `wo` is normalised and must point into the upper hemisphere.
    pub fn new(wo: DVec3, alpha_x: f64, alpha_y: f64) -> Result<GgxVisible, WarpError> {
        check_alpha("ggx_visible", alpha_x, alpha_y)?;
        let wo = wo.normalize_or_zero();
        if wo.z <= 1e-6 {
            return Err(WarpError::param(
                "ggx_visible",
                "wo",
                format!("{wo}"),
                "a direction with z > 0",
            ));
        }
        Ok(GgxVisible {
            wo,
            alpha_x,
            alpha_y,
        })
    }
}

impl Warp for GgxVisible {
    type Point = DVec3;
    fn name(&self) -> String {
        let a = alpha_name("ggx_visible", self.alpha_x, self.alpha_y);
        format!(
            "{}, wo=({:.4}, {:.4}, {:.4}))",
            &a[..a.len() - 1],
            self.wo.x,
            self.wo.y,
            self.wo.z
        )
    }
    fn sample(&self, u: DVec2) -> DVec3 {
        square_to_ggx_visible(u, self.wo, self.alpha_x, self.alpha_y)
    }
    fn pdf(&self, h: DVec3) -> f64 {
        square_to_ggx_visible_pdf(h, self.wo, self.alpha_x, self.alpha_y)
    }
    fn support(&self) -> Support {
        Support::Sphere(vec![SphericalPiece::Polygon {
            normals: vec![DVec3::Z, self.wo],
        }])
    }
}

/// Smith's `Lambda(w)` for GGX, `(-1 + sqrt(1 + (ax^2 w_x^2 + ay^2 w_y^2) / w_z^2)) / 2` (Heitz
/// 2014, eq. 86), with `G1 = 1 / (1 + Lambda)`. It depends on `w_z^2` only, so it serves
/// directions below the surface too (a BTDF's `wo`); infinite on the horizon.
#[inline]
pub fn ggx_lambda(w: DVec3, alpha_x: f64, alpha_y: f64) -> f64 {
    let a2t2 = (alpha_x * alpha_x * w.x * w.x + alpha_y * alpha_y * w.y * w.y) / (w.z * w.z);
    0.5 * ((1.0 + a2t2).sqrt() - 1.0)
}

/// Smith's `Lambda(w)` for Beckmann: with `a = |w_z| / sqrt(ax^2 w_x^2 + ay^2 w_y^2)` (one over
/// the roughness-scaled slope of `w`), `Lambda = (erf(a) - 1) / 2 + exp(-a^2) / (2 a sqrt(pi))`
/// (Walter et al. 2007, eq. 27; Heitz 2014, eq. 83): written as `(exp(-a^2) / (a sqrt pi) -
/// erfc(a)) / 2` so that it keeps its accuracy as `a` grows. 0 at normal incidence.
#[inline]
pub fn beckmann_lambda(w: DVec3, alpha_x: f64, alpha_y: f64) -> f64 {
    let s = (alpha_x * alpha_x * w.x * w.x + alpha_y * alpha_y * w.y * w.y).sqrt();
    if s == 0.0 {
        return 0.0;
    }
    let a = w.z.abs() / s;
    if a == 0.0 {
        return f64::INFINITY;
    }
    let inv_sqrt_pi = FRAC_1_PI.sqrt();
    (0.5 * ((-a * a).exp() * inv_sqrt_pi / a - statrs::function::erf::erfc(a))).max(0.0)
}

/// Smith masking `G1(w) = 1 / (1 + Lambda(w))` for Beckmann ([`beckmann_lambda`]); 0 for `w.z <= 0`.
#[inline]
pub fn beckmann_g1(w: DVec3, alpha_x: f64, alpha_y: f64) -> f64 {
    if !(w.z > 0.0) {
        return 0.0;
    }
    1.0 / (1.0 + beckmann_lambda(w, alpha_x, alpha_y))
}

/// `erf^-1(2 u - 1)` for `u` in [0, 1), kept finite at `u = 0` (an N(0, 1/2) deviate: the
/// standard normal over sqrt 2).
fn half_normal_deviate(u: f64) -> f64 {
    let t = (2.0 * u - 1.0).clamp(-1.0 + f64::EPSILON, 1.0 - f64::EPSILON);
    statrs::function::erf::erf_inv(t)
}

/// The stretched visible slope along the incident azimuth for Beckmann at unit roughness:
/// `x > -c` with density proportional to `(c + x) exp(-x^2)`, `c = cot theta_i`, drawn by
/// inverting its CDF `F(x) = c sqrt(pi)/2 (erf x + erf c) + (exp(-c^2) - exp(-x^2)) / 2` with
/// safeguarded Newton steps (a bisection bracket is kept; a step leaving it bisects instead).
fn beckmann_visible_slope(u: f64, cot: f64) -> f64 {
    use statrs::function::erf::erf;
    if cot.is_infinite() {
        return half_normal_deviate(u);
    }
    let half_sqrt_pi = 0.5 * std::f64::consts::PI.sqrt();
    let ec = (-cot * cot).exp();
    let erf_c = erf(cot);
    let total = cot * half_sqrt_pi * (1.0 + erf_c) + 0.5 * ec;
    let target = u * total;
    let cdf = |x: f64| cot * half_sqrt_pi * (erf(x) + erf_c) + 0.5 * (ec - (-x * x).exp());
    // Beyond |x| = 10 the Gaussian factor is below e^-100: no double u reaches there.
    let (mut lo, mut hi) = ((-cot).max(-10.0), 10.0f64);
    let mut x = half_normal_deviate(u).clamp(lo, hi);
    for _ in 0..100 {
        let g = cdf(x) - target;
        if g < 0.0 {
            lo = x;
        } else {
            hi = x;
        }
        let d = (cot + x) * (-x * x).exp();
        let mut next = x - g / d;
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        if (next - x).abs() <= 1e-15 * (1.0 + x.abs()) || hi - lo <= 1e-15 * (1.0 + x.abs()) {
            return next;
        }
        x = next;
    }
    x
}

/// Beckmann visible normal for the direction `wi` (z > 0) (id `beckmann_visible`).
///
/// Derivation (Heitz and d'Eon, "Importance Sampling Microfacet-Based BSDFs using the
/// Distribution of Visible Normals", EGSR 2014): in slope space `h = normalize(s_x, s_y, 1)`,
/// `wi . h = cos theta_h (wi_x s_x + wi_y s_y + wi_z)` and `D(h) d omega_h = P22(s) ds / cos
/// theta_h`, so the visible density `D_wi(h) d omega_h = G1(wi) max(0, wi . h) D(h) / wi_z d
/// omega_h` is `G1 / wi_z max(0, wi_x s_x + wi_y s_y + wi_z) P22(s) ds`. Stretching `s = (ax
/// sigma_x, ay sigma_y)` turns P22 into the unit-roughness Gaussian `exp(-|sigma|^2) / pi` and the
/// factor into `max(0, wi' . (sigma, 1))` with `wi' = (ax wi_x, ay wi_y, wi_z)`; rotated so that
/// `wi'` lies at azimuth 0 and polar angle theta, the slope across it is an independent N(0, 1/2)
/// deviate and the slope along it has density `(cot theta + x) exp(-x^2)` on `x > -cot theta`
/// (`beckmann_visible_slope`). Domain: `h . z > 0` and `h . wi > 0`; measure solid angle;
/// density [`square_to_beckmann_visible_pdf`].
pub fn square_to_beckmann_visible(u: DVec2, wi: DVec3, alpha_x: f64, alpha_y: f64) -> DVec3 {
    let ws = DVec3::new(alpha_x * wi.x, alpha_y * wi.y, wi.z).normalize();
    let sin = safe_sqrt(1.0 - ws.z * ws.z);
    let (cos_phi, sin_phi, cot) = if sin > 0.0 {
        (ws.x / sin, ws.y / sin, ws.z / sin)
    } else {
        (1.0, 0.0, f64::INFINITY)
    };
    let x = beckmann_visible_slope(u.x, cot);
    let y = half_normal_deviate(u.y);
    let sx = cos_phi * x - sin_phi * y;
    let sy = sin_phi * x + cos_phi * y;
    DVec3::new(alpha_x * sx, alpha_y * sy, 1.0).normalize()
}

/// Density of [`square_to_beckmann_visible`]: `D_wi(h) = G1(wi) max(0, wi . h) D(h) / wi.z`.
#[inline]
pub fn square_to_beckmann_visible_pdf(h: DVec3, wi: DVec3, alpha_x: f64, alpha_y: f64) -> f64 {
    let cos = wi.dot(h);
    if cos <= 0.0 || h.z <= 0.0 || wi.z <= 0.0 {
        return 0.0;
    }
    beckmann_g1(wi, alpha_x, alpha_y) * cos * beckmann_d(h, alpha_x, alpha_y) / wi.z
}

/// [`Warp`] for [`square_to_beckmann_visible`].
#[derive(Debug, Clone, Copy)]
pub struct BeckmannVisible {
    /// Incident direction (unit, z > 0).
    pub wi: DVec3,
    /// Roughness along x.
    pub alpha_x: f64,
    /// Roughness along y.
    pub alpha_y: f64,
}

impl BeckmannVisible {
    /// Validated constructor: `wi` is normalised and must point into the upper hemisphere.
    pub fn new(wi: DVec3, alpha_x: f64, alpha_y: f64) -> Result<BeckmannVisible, WarpError> {
        check_alpha("beckmann_visible", alpha_x, alpha_y)?;
        let wi = wi.normalize_or_zero();
        if wi.z <= 1e-6 {
            return Err(WarpError::param(
                "beckmann_visible",
                "wi",
                format!("{wi}"),
                "a direction with z > 0",
            ));
        }
        Ok(BeckmannVisible {
            wi,
            alpha_x,
            alpha_y,
        })
    }
}

impl Warp for BeckmannVisible {
    type Point = DVec3;
    fn name(&self) -> String {
        let a = alpha_name("beckmann_visible", self.alpha_x, self.alpha_y);
        format!(
            "{}, wi=({:.4}, {:.4}, {:.4}))",
            &a[..a.len() - 1],
            self.wi.x,
            self.wi.y,
            self.wi.z
        )
    }
    fn sample(&self, u: DVec2) -> DVec3 {
        square_to_beckmann_visible(u, self.wi, self.alpha_x, self.alpha_y)
    }
    fn pdf(&self, h: DVec3) -> f64 {
        square_to_beckmann_visible_pdf(h, self.wi, self.alpha_x, self.alpha_y)
    }
    fn support(&self) -> Support {
        Support::Sphere(vec![SphericalPiece::Polygon {
            normals: vec![DVec3::Z, self.wi],
        }])
    }
}
