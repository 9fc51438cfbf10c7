//! Small numeric helpers shared by every module: safe square roots, an orthonormal frame built from a
//! normal, spherical-coordinate conversions, and a vectorisable `sin`/`cos` pair.
//!
//! Everything here is pure and deterministic: no fused multiply-adds are introduced and there is no
//! fast-math, so `sin_cos` and `atan2_approx` give the same bits on every machine and at every SIMD
//! level. (Warps that call the platform's libm — `atan2`, `exp`, `ln_1p` — are deterministic on a
//! given machine, which is what makes reports byte-stable across thread counts; a different libm
//! build may differ in the last bit.)

use glam::{DVec2, DVec3};
pub use std::f64::consts::{FRAC_1_PI, FRAC_PI_2, FRAC_PI_4, PI, TAU};

/// 1 / (2 pi).
pub const INV_2PI: f64 = 0.5 * FRAC_1_PI;
/// 1 / (4 pi).
pub const INV_4PI: f64 = 0.25 * FRAC_1_PI;

/// `sqrt(max(x, 0))`: square root that treats tiny negative round-off as zero instead of returning NaN.
#[inline]
pub fn safe_sqrt(x: f64) -> f64 {
    x.max(0.0).sqrt()
}

/// `acos` with its argument clamped to [-1, 1].
#[inline]
pub fn safe_acos(x: f64) -> f64 {
    x.clamp(-1.0, 1.0).acos()
}

/// `asin` with its argument clamped to [-1, 1].
#[inline]
pub fn safe_asin(x: f64) -> f64 {
    x.clamp(-1.0, 1.0).asin()
}

/// `sin` and `cos` of `x`, accurate to about 1 ulp for |x| <= 2^20, written without branches or table
/// look-ups so that a loop calling it can be vectorised (libm's `sin`/`cos` cannot).
///
/// Method: Cody-Waite reduction by pi/2 with a three-part constant, then the minimax polynomials of
/// fdlibm's `__kernel_sin`/`__kernel_cos` on [-pi/4, pi/4], and a quadrant swap done with selects.
/// Reference: Muller, *Elementary Functions*, 3rd ed., ch. 11 (range reduction).
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    // pi/2 split so that k * PIO2_1 and k * PIO2_2 are exact for |k| < 2^20.
    const PIO2_1: f64 = 1.570_796_326_734_125_6; // first 33 bits of pi/2
    const PIO2_2: f64 = 6.077100506303966e-11; // next 33 bits
    const PIO2_3: f64 = 2.0222662487959506e-21; // the rest
    const INV_PIO2: f64 = std::f64::consts::FRAC_2_PI;
    // Round x * 2/pi to the nearest integer by adding 1.5 * 2^52: the sum's ulp is 1, so its low
    // mantissa bits are the integer (mod 4 here, as 1.5 * 2^52 is a multiple of 4). Unlike `round`
    // and float-to-int casts this vectorises on any SIMD level.
    const ROUNDER: f64 = 6_755_399_441_055_744.0;
    let t = x * INV_PIO2 + ROUNDER;
    let q = t.to_bits() & 3;
    let k = t - ROUNDER;
    let r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3;
    let (s, c) = sin_cos_quarter(r);
    // Quadrant q = k mod 4: (s, c), (c, -s), (-s, -c), (-c, s), as selects.
    let swap = q & 1 != 0;
    let (s0, c0) = if swap { (c, s) } else { (s, c) };
    let sin_v = if q & 2 != 0 { -s0 } else { s0 };
    let cos_v = if (q + 1) & 2 != 0 { -c0 } else { c0 };
    (sin_v, cos_v)
}

/// `sin` and `cos` of `r` for |r| <= pi/4 (no range reduction): the minimax polynomials of
/// fdlibm's `__kernel_sin`/`__kernel_cos`, about 1 ulp. [`sin_cos`] reduces to this range first.
#[inline(always)]
pub fn sin_cos_quarter(r: f64) -> (f64, f64) {
    let z = r * r;
    // fdlibm __kernel_sin coefficients (minimax on [-pi/4, pi/4]).
    const S1: f64 = -0.16666666666666632;
    const S2: f64 = 0.00833333333332249;
    const S3: f64 = -0.0001984126982985795;
    const S4: f64 = 2.7557313707070068e-06;
    const S5: f64 = -2.5050760253406863e-08;
    const S6: f64 = 1.58969099521155e-10;
    // fdlibm __kernel_cos coefficients.
    const C1: f64 = 0.0416666666666666;
    const C2: f64 = -0.001388888888887411;
    const C3: f64 = 2.480158728947673e-05;
    const C4: f64 = -2.7557314351390663e-07;
    const C5: f64 = 2.087572321298175e-09;
    const C6: f64 = -1.1359647557788195e-11;
    let ps = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
    let s = r + r * z * (S1 + z * ps);
    let pc = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
    // 1 - z/2 + z^2 pc, evaluated as fdlibm does to keep the last bit.
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let c = w + (((1.0 - w) - hz) + z * pc);
    (s, c)
}

/// `atan2(y, x)` in [-pi, pi] in single precision, with absolute error below 1.3e-5 rad
/// (Abramowitz & Stegun 4.4.49, whose own error is 1e-5, plus f32 rounding); branch-free so that
/// loops vectorise. Used only to *guess* a histogram bin, which is then confirmed exactly (see
/// `stats::domain`), never to compute a reported value. Single precision because it is only a
/// guess: eight f32 lanes fill half a 512-bit register and its divider is far cheaper than the
/// f64 one, which made the whole sampling-and-binning loop of a sphere test ~12% faster.
#[inline(always)]
pub fn atan2_approx_f32(y: f32, x: f32) -> f32 {
    use std::f32::consts::{FRAC_PI_2, PI};
    let ax = x.abs();
    let ay = y.abs();
    let mx = ax.max(ay);
    let mn = ax.min(ay);
    let t = if mx > 0.0 { mn / mx } else { 0.0 };
    // Abramowitz & Stegun 4.4.49: odd polynomial for atan on [0, 1], |error| <= 1e-5.
    let t2 = t * t;
    let p = t
        * (0.999_866
            + t2 * (-0.330_299_5 + t2 * (0.180_141 + t2 * (-0.085_133 + t2 * 0.020_835_1))));
    let a = if ay > ax { FRAC_PI_2 - p } else { p };
    let a = if x < 0.0 { PI - a } else { a };
    if y < 0.0 { -a } else { a }
}

/// Direction from spherical coordinates: `(sin_theta cos phi, sin_theta sin phi, cos_theta)`.
#[inline(always)]
pub fn spherical_direction(sin_theta: f64, cos_theta: f64, phi: f64) -> DVec3 {
    let (sp, cp) = sin_cos(phi);
    DVec3::new(sin_theta * cp, sin_theta * sp, cos_theta)
}

/// Azimuth of `w` about +z, in [0, 2 pi).
#[inline]
pub fn spherical_phi(w: DVec3) -> f64 {
    let p = w.y.atan2(w.x);
    if p < 0.0 { p + TAU } else { p }
}

/// Polar angle of the unit vector `w` from +z, in [0, pi].
#[inline]
pub fn spherical_theta(w: DVec3) -> f64 {
    safe_acos(w.z)
}

/// An orthonormal frame (`s`, `t`, `n`): `n` is the given unit normal.
///
/// Built with the branchless construction of Duff et al., "Building an Orthonormal Basis, Revisited",
/// JCGT 6(1), 2017: no branch, and no singularity at n.z = -1 thanks to the sign trick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// First tangent.
    pub s: DVec3,
    /// Second tangent (`n x s`).
    pub t: DVec3,
    /// Normal.
    pub n: DVec3,
}

impl Frame {
    /// Frame whose third axis is the unit vector `n`.
    #[inline]
    pub fn from_z(n: DVec3) -> Frame {
        let sign = 1.0f64.copysign(n.z);
        let a = -1.0 / (sign + n.z);
        let b = n.x * n.y * a;
        let s = DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
        let t = DVec3::new(b, sign + n.y * n.y * a, -n.y);
        Frame { s, t, n }
    }

    /// Express the world vector `v` in this frame.
    #[inline]
    pub fn to_local(&self, v: DVec3) -> DVec3 {
        DVec3::new(v.dot(self.s), v.dot(self.t), v.dot(self.n))
    }

    /// Map the local vector `v` back to world space.
    #[inline]
    pub fn to_world(&self, v: DVec3) -> DVec3 {
        self.s * v.x + self.t * v.y + self.n * v.z
    }
}

/// Signed area of the triangle (a, b, c) times two (positive when counter-clockwise).
#[inline]
pub fn cross2(a: DVec2, b: DVec2) -> f64 {
    a.x * b.y - a.y * b.x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sin_cos_matches_libm() {
        let mut worst = 0.0f64;
        for i in -20000..=20000 {
            let x = i as f64 * 1e-3 * PI;
            let (s, c) = sin_cos(x);
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
        }
        assert!(worst < 4e-16, "worst abs error {worst}");
    }

    #[test]
    fn atan2_approx_is_close() {
        // Dense in angle, at several radii (the f32 inputs round differently at each).
        let mut worst = 0.0f64;
        for i in 0..1_000_000 {
            let a = i as f64 / 1_000_000.0 * TAU - PI;
            let r = [1.0, 3.0, 1e-3, 7e4][i % 4];
            let (s, c) = (a.sin() * r, a.cos() * r);
            let d = (atan2_approx_f32(s as f32, c as f32) as f64 - s.atan2(c)).abs();
            let d = d.min((d - TAU).abs());
            worst = worst.max(d);
        }
        assert!(worst < 1.3e-5, "worst {worst}");
        assert_eq!(atan2_approx_f32(0.0, 0.0), 0.0);
    }

    #[test]
    fn frame_is_orthonormal() {
        for n in [
            DVec3::Z,
            -DVec3::Z,
            DVec3::new(0.3, -0.4, 0.5).normalize(),
            DVec3::X,
        ] {
            let f = Frame::from_z(n);
            assert!((f.s.dot(f.t)).abs() < 1e-14 && (f.s.dot(f.n)).abs() < 1e-14);
            assert!((f.s.length() - 1.0).abs() < 1e-14 && (f.t.length() - 1.0).abs() < 1e-14);
            let v = DVec3::new(0.1, 0.2, 0.3);
            assert!((f.to_world(f.to_local(v)) - v).length() < 1e-14);
        }
    }
}
