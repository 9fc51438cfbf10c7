//! Subtle planted bugs: warps whose claimed density is exactly the correct warp's (so it integrates
//! to 1 and passes every pre-check) but whose samples follow a slightly different one, and which
//! declare no inverse (as sample-and-pdf-only renderer code does), so no pointwise check can see
//! them. Only the chi-square statistic can reject them, and only from some N on: each carries the
//! N at which the gate tests it ([`gate_samples`]), the smallest N of the power study's ladder at
//! which its power at the gate's level is at least 0.99 by the one-sided 95 % Clopper-Pearson
//! bound (`experiments/chi2-power.toml` at full scale).
//!
//! Every distortion `g` below is a monotone map of `[0, 1]` (or of an angle interval) onto itself
//! that fixes the end points, so the mass of the region it acts on is kept and only the shape
//! within it is wrong: the density of the samples is the claimed one divided by `g'`.

use super::super::*;
use super::{SQUARE_M1, Visitor, custom};
use glam::{DVec2, DVec3};

/// `t + e t (1 - t)`: monotone on [0, 1] for |e| < 1, fixes 0 and 1, slope `1 + e (1 - 2 t)`.
#[inline(always)]
fn skew(t: f64, e: f64) -> f64 {
    t + e * t * (1.0 - t)
}

/// The azimuth `phi` moved to `phi + (e / k) sin(k phi)`: monotone for |e| < 1, fixes the
/// multiples of `pi / k`; slope `1 + e cos(k phi)`.
#[inline(always)]
fn wobble(w: DVec3, k: f64, e: f64) -> DVec3 {
    let r = (w.x * w.x + w.y * w.y).sqrt();
    let phi = w.y.atan2(w.x);
    let p = phi + e / k * (k * phi).sin();
    DVec3::new(r * p.cos(), r * p.sin(), w.z)
}

/// The gate's sample count for each subtle bug (see the module doc), measured on the gate's
/// cells (the resolution rule, two resolutions) by
/// `mcverify run experiments/chi2-subtle-power.toml --scale full` (300 seeds per rung, level
/// 7.98e-5 = the gate's), detections out of 300 at N = 10^4, 3 10^4, 10^5, 3 10^5, 10^6, 3 10^6:
///
/// | bug | detections | gate N |
/// |---|---|---|
/// | concentric_octant_skew | 0, 0, 15, 264, 300, 300 | 10^6 |
/// | cosine_azimuthal_wobble | 0, 0, 0, 0, 194, 300 | 3 10^6 |
/// | cone_sampled_narrower | 0, 8, 288, 300, 300, 300 | 3 10^5 |
/// | spherical_triangle_skew | 34, 293, 300, 300, 300, 300 | 10^5 |
/// | narrow_cone_radial_skew | 29, 296, 300, 300, 300, 300 | 10^5 |
/// | ggx_alpha_0p8pct_no_inverse | 0, 0, 0, 15, 290, 300 | 3 10^6 |
/// | ggx_tail_mirror_shift | 0, 1, 52, 298, 300, 300 | 10^6 |
/// | exponential_rate_2pct | 0, 0, 20, 202, 300, 300 | 10^6 |
///
/// The gate tests a subtle bug at the larger of this and its own `samples`; the full-scale study
/// fails if a rung up to a declared N does not reach the power ([`crate::study::chi2::power`]).
const GATE_SAMPLES: [(&str, u64); 8] = [
    ("planted_concentric_octant_skew", 1_000_000),
    ("planted_cosine_azimuthal_wobble", 3_000_000),
    ("planted_cone_sampled_narrower", 300_000),
    ("planted_spherical_triangle_skew", 100_000),
    ("planted_narrow_cone_radial_skew", 100_000),
    ("planted_ggx_alpha_0p8pct_no_inverse", 3_000_000),
    ("planted_ggx_tail_mirror_shift", 1_000_000),
    ("planted_exponential_rate_2pct", 1_000_000),
];

/// The N at which the gate tests subtle bug `id`, or None if `id` is not a subtle bug.
pub fn gate_samples(id: &str) -> Option<u64> {
    GATE_SAMPLES.iter().find(|(i, _)| *i == id).map(|(_, n)| *n)
}

/// The small spherical triangle of `planted_spherical_triangle_skew` (solid angle about 0.01 sr).
fn small_triangle() -> SphericalTriangle {
    SphericalTriangle::new([
        DVec3::new(0.40, 0.25, 0.88),
        DVec3::new(0.52, 0.22, 0.82),
        DVec3::new(0.46, 0.36, 0.81),
    ])
    .expect("a valid triangle")
}

/// Visit the subtle bugs, planar ones first, then spherical, then the line.
pub(super) fn visit(v: &mut impl Visitor) {
    planar(v);
    spherical(v);
    line(v);
}

fn planar(v: &mut impl Visitor) {
    visit!(
        v,
        planar,
        custom(
            "planted_concentric_octant_skew",
            "the concentric disk map with its angle skewed inside one octant (q -> q + 0.1 q (1 - q) where 0 < b < a), claiming the uniform density 1/pi",
            |u: DVec2| {
                let (a, b) = (2.0 * u.x - 1.0, 2.0 * u.y - 1.0);
                let q = if a > b.abs() && b > 0.0 {
                    // In this octant the concentric angle is (pi/4)(b/a); skewing b/a keeps
                    // the octant's mass.
                    a * skew(b / a, 0.1)
                } else {
                    b
                };
                square_to_uniform_disk_concentric(DVec2::new(u.x, 0.5 * (q + 1.0)))
            },
            square_to_uniform_disk_pdf,
            Support::unit_disk(),
            SQUARE_M1,
        )
    );
}

fn spherical(v: &mut impl Visitor) {
    let tri = small_triangle();
    let support = tri.support();
    let (cos_wide, cos_narrow) = (0.8, 0.95);
    visit!(
        v,
        spherical,
        custom(
            "planted_cosine_azimuthal_wobble",
            "cosine hemisphere whose azimuth wobbles, phi + (0.03/4) sin(4 phi), as from a cheap periodic sin/cos approximation: every quadrant keeps its mass",
            |u| wobble(square_to_cosine_hemisphere(u), 4.0, 0.03),
            square_to_cosine_hemisphere_pdf,
            Support::hemisphere(),
            SQUARE_M1,
        )
    );
    visit!(
        v,
        spherical,
        custom(
            "planted_cone_sampled_narrower",
            "a uniform cone claimed with cos_max = 0.8 but sampled 1 % narrower in solid angle (its rim is never reached)",
            move |u: DVec2| square_to_uniform_cone(u * DVec2::new(0.99, 1.0), cos_wide),
            move |w| square_to_uniform_cone_pdf(w, cos_wide),
            Support::cap(cos_wide),
            SQUARE_M1,
        )
    );
    visit!(
        v,
        spherical,
        custom(
            "planted_spherical_triangle_skew",
            "Arvo's sampling of a small spherical triangle (0.01 sr) with its area fraction skewed (u1 -> u1 + 0.1 u1 (1 - u1)), claiming 1/Omega",
            move |u: DVec2| tri.sample(DVec2::new(skew(u.x, 0.1), u.y)),
            move |w| tri.pdf(w),
            support,
            SQUARE_M1,
        )
    );
    visit!(
        v,
        spherical,
        custom(
            "planted_narrow_cone_radial_skew",
            "a narrow uniform cone (cos_max = 0.95, 18 degrees) whose radial coordinate is skewed (1 - z scaled by u1 + 0.1 u1 (1 - u1)): the cap and its mass are right",
            move |u: DVec2| square_to_uniform_cone(DVec2::new(skew(u.x, 0.1), u.y), cos_narrow),
            move |w| square_to_uniform_cone_pdf(w, cos_narrow),
            Support::cap(cos_narrow),
            SQUARE_M1,
        )
    );
    visit!(
        v,
        spherical,
        custom(
            "planted_ggx_alpha_0p8pct_no_inverse",
            "GGX normals sampled with alpha = 0.3 but the pdf uses alpha = 0.3025 (0.83 % off), declared without an inverse",
            |u| square_to_ggx(u, 0.3, 0.3),
            |h| square_to_ggx_pdf(h, 0.3025, 0.3025),
            Support::hemisphere(),
            SQUARE_M1,
        )
    );
    visit!(
        v,
        spherical,
        custom(
            "planted_ggx_tail_mirror_shift",
            "GGX (alpha = 0.3) whose tail (u1 > 0.9, theta_h beyond 42 degrees) has its azimuth pulled towards -x (phi + 0.1 sin phi): mass moves from +x to -x, mirror-antisymmetric",
            |u: DVec2| {
                let h = square_to_ggx(u, 0.3, 0.3);
                if u.x > 0.9 { wobble(h, 1.0, 0.1) } else { h }
            },
            |h| square_to_ggx_pdf(h, 0.3, 0.3),
            Support::hemisphere(),
            SQUARE_M1,
        )
    );
}

fn line(v: &mut impl Visitor) {
    let claimed = Exponential1D {
        lambda: 2.0,
        x_max: 1.0,
    };
    let sampled = Exponential1D {
        lambda: 2.04,
        x_max: 1.0,
    };
    visit!(
        v,
        line,
        custom(
            "planted_exponential_rate_2pct",
            "truncated exponential on [0, 1] sampled with rate 2.04 but claiming rate 2 (a 2 % error in a normalised pdf)",
            move |u: DVec2| sampled.sample(u),
            move |x: f64| claimed.pdf(x),
            Support::Line(vec![[0.0, 1.0]]),
            (DVec2::ZERO, DVec2::ONE),
        )
    );
}
