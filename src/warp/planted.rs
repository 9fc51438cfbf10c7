//! Planted bugs: warps whose claimed density is wrong in the ways real renderers get it wrong. The
//! chi-square gate must reject every one of them through the same code path users run
//! ([`crate::stats::chi2::test_warp`]); a gate that accepts one is broken.

use super::*;
use crate::math::{FRAC_PI_2, TAU};
use glam::{DVec2, DVec3};

mod envmap;
pub use envmap::{EnvMapBug, EnvMapDefect, envmap_bugs};
pub use subtle::gate_samples;

/// A warp assembled from a sampler and a (wrong) claimed density. Generic over both closures, so a
/// planted bug is sampled exactly as fast as a real warp (monomorphised, vectorisable).
pub struct Planted<P, S, D> {
    /// Case id, `planted_...`.
    pub id: &'static str,
    /// What is wrong, in one sentence.
    pub defect: &'static str,
    sample: S,
    pdf: D,
    support: Support,
    bounds: (DVec2, DVec2),
    _point: std::marker::PhantomData<fn() -> P>,
}

impl<P: WarpPoint, S: Fn(DVec2) -> P + Send + Sync, D: Fn(P) -> f64 + Send + Sync> Warp
    for Planted<P, S, D>
{
    type Point = P;
    fn name(&self) -> String {
        self.id.to_string()
    }
    #[inline(always)]
    fn sample(&self, u: DVec2) -> P {
        (self.sample)(u)
    }
    fn pdf(&self, p: P) -> f64 {
        (self.pdf)(p)
    }
    fn support(&self) -> Support {
        self.support.clone()
    }
    fn bounds(&self) -> (DVec2, DVec2) {
        self.bounds
    }
}

/// Receives each planted bug with its concrete type (the registry erases them; see
/// `study::catalog`).
pub trait Visitor {
    /// A planted bug on a line.
    fn line<W: Warp<Point = f64> + 'static>(
        &mut self,
        w: W,
        id: &'static str,
        defect: &'static str,
    );
    /// A planted bug in the plane.
    fn planar<W: Warp<Point = DVec2> + 'static>(
        &mut self,
        w: W,
        id: &'static str,
        defect: &'static str,
    );
    /// A planted bug on the sphere.
    fn spherical<W: Warp<Point = DVec3> + 'static>(
        &mut self,
        w: W,
        id: &'static str,
        defect: &'static str,
    );
}

/// Samples with `sampled`, claims the density, support and bounds of `claimed`.
pub struct Mismatch<A, B> {
    /// Case id, `planted_...`.
    pub id: &'static str,
    /// What is wrong, in one sentence.
    pub defect: &'static str,
    sampled: A,
    claimed: B,
}

impl<A: Warp, B: Warp<Point = A::Point>> Warp for Mismatch<A, B> {
    type Point = A::Point;
    fn name(&self) -> String {
        self.id.to_string()
    }
    #[inline(always)]
    fn sample(&self, u: DVec2) -> A::Point {
        self.sampled.sample(u)
    }
    fn pdf(&self, p: A::Point) -> f64 {
        self.claimed.pdf(p)
    }
    /// The sampled warp's inverse: the map is its map, so the inverse is right and the map is
    /// one-to-one (which lets the pointwise Jacobian check judge the wrong density).
    fn inverse(&self, p: A::Point) -> Option<DVec2> {
        self.sampled.inverse(p)
    }
    fn support(&self) -> Support {
        self.claimed.support()
    }
    fn bounds(&self) -> (DVec2, DVec2) {
        self.claimed.bounds()
    }
}

fn mismatch<A, B>(
    id: &'static str,
    defect: &'static str,
    sampled: A,
    claimed: B,
) -> Mismatch<A, B> {
    Mismatch {
        id,
        defect,
        sampled,
        claimed,
    }
}

fn custom<P: WarpPoint, S: Fn(DVec2) -> P + Send + Sync, D: Fn(P) -> f64 + Send + Sync>(
    id: &'static str,
    defect: &'static str,
    sample: S,
    pdf: D,
    support: Support,
    bounds: (DVec2, DVec2),
) -> Planted<P, S, D> {
    Planted {
        id,
        defect,
        sample,
        pdf,
        support,
        bounds,
        _point: std::marker::PhantomData,
    }
}

macro_rules! visit {
    ($v:expr, $kind:ident, $w:expr) => {{
        let w = $w;
        let (id, defect) = (w.id, w.defect);
        $v.$kind(w, id, defect);
    }};
}

const SQUARE_M1: (DVec2, DVec2) = (DVec2::splat(-1.0), DVec2::splat(1.0));

// Declared after `visit!` so the macro is in scope there.
mod subtle;

/// Visit every planted bug, in registry order.
pub fn visit_all(v: &mut impl Visitor) {
    planar(v);
    spherical(v);
    line(v);
    subtle::visit(v);
}

fn planar(v: &mut impl Visitor) {
    // A dim ground rather than a black one: every row then has mass under both marginals, so the
    // bug is caught by the statistic rather than by samples landing where the pdf is 0.
    let weights = crate::warp::environment_weights_with_ground(16, 16, 0.02);
    let correct = PiecewiseConstant2D::new(&weights, 16, 16).expect("valid weights");
    // The bug: the marginal is built from column integrals instead of row integrals (both have
    // 16 entries on a square grid, so nothing crashes).
    let conditional: Vec<PiecewiseConstant1D> = weights
        .chunks(16)
        .map(|r| PiecewiseConstant1D::new(r).expect("row"))
        .collect();
    let columns: Vec<f64> = (0..16)
        .map(|iu| (0..16).map(|iv| weights[iv * 16 + iu]).sum::<f64>() / 16.0)
        .collect();
    let wrong = PiecewiseConstant2D::from_parts(
        16,
        16,
        conditional,
        PiecewiseConstant1D::new(&columns).expect("columns"),
    );
    let tri = UniformTriangle::new(
        DVec2::new(-0.9, -0.8),
        DVec2::new(0.7, -0.3),
        DVec2::new(0.1, 0.95),
    )
    .expect("triangle");
    visit!(
        v,
        planar,
        mismatch(
            "planted_naive_disk_claimed_uniform",
            "the naive polar map r = u1 claims the uniform density 1/pi (its true density is 1/(2 pi r))",
            NaiveDiskPolar,
            UniformDiskConcentric,
        )
    );
    visit!(
        v,
        planar,
        mismatch(
            "planted_distribution2d_wrong_marginal",
            "the 2D distribution's marginal is summed over the wrong axis (columns instead of rows)",
            wrong,
            correct,
        )
    );
    visit!(
        v,
        planar,
        custom(
            "planted_triangle_missing_sqrt",
            "triangle sampling without the square root: b0 = 1 - u1, b1 = u2 u1, claimed uniform",
            move |u: DVec2| {
                let (b0, b1) = (1.0 - u.x, u.y * u.x);
                tri.a * b0 + tri.b * b1 + tri.c * (1.0 - b0 - b1)
            },
            move |p| tri.pdf(p),
            tri.support(),
            tri.bounds(),
        )
    );
    visit!(
        v,
        planar,
        mismatch(
            "planted_bilinear_transposed_weights",
            "bilinear sampled with corner weights [1, 2, 3, 4] but its pdf reads them transposed, [1, 3, 2, 4]",
            Bilinear {
                w: [1.0, 2.0, 3.0, 4.0],
            },
            Bilinear {
                w: [1.0, 3.0, 2.0, 4.0],
            },
        )
    );
    visit!(
        v,
        planar,
        custom(
            "planted_disk_nan_at_center",
            "the concentric map divides by zero at the centre and returns NaN there (u = (1/2, 1/2) region, 1 in 10^4)",
            |u: DVec2| {
                if (u - DVec2::splat(0.5)).abs().max_element() < 0.005 {
                    DVec2::NAN
                } else {
                    square_to_uniform_disk_concentric(u)
                }
            },
            square_to_uniform_disk_pdf,
            Support::unit_disk(),
            SQUARE_M1,
        )
    );
}

fn spherical(v: &mut impl Visitor) {
    let light = crate::warp::example_triangle_light();
    let spherical = SphericalTriangle::from_light(&light).expect("light");
    let cos_max: f64 = 0.7;
    let tan_max = (1.0 - cos_max * cos_max).sqrt() / cos_max;
    visit!(
        v,
        spherical,
        mismatch(
            "planted_cosine_claimed_uniform",
            "cosine-weighted samples claim the uniform hemisphere density 1/(2 pi)",
            CosineHemisphere,
            UniformHemisphere,
        )
    );
    visit!(
        v,
        spherical,
        custom(
            "planted_hemisphere_missing_sin",
            "uniform hemisphere sampled with theta = u1 pi/2 (missing the sin theta Jacobian), claimed 1/(2 pi)",
            |u: DVec2| {
                let theta = u.x * FRAC_PI_2;
                crate::math::spherical_direction(theta.sin(), theta.cos(), TAU * u.y)
            },
            square_to_uniform_hemisphere_pdf,
            Support::hemisphere(),
            SQUARE_M1,
        )
    );
    visit!(
        v,
        spherical,
        custom(
            "planted_pdf_times_two",
            "uniform sphere whose pdf is off by a factor 2 (2/(4 pi))",
            square_to_uniform_sphere,
            |w| 2.0 * square_to_uniform_sphere_pdf(w),
            Support::sphere(),
            SQUARE_M1,
        )
    );
    visit!(
        v,
        spherical,
        custom(
            "planted_beckmann_missing_cos",
            "Beckmann normals sampled proportional to D(h) cos(theta_h) but the pdf returns D(h) alone",
            |u| square_to_beckmann(u, 0.5, 0.5),
            |h| beckmann_d(h, 0.5, 0.5),
            Support::hemisphere(),
            SQUARE_M1,
        )
    );
    visit!(
        v,
        spherical,
        custom(
            "planted_light_missing_conversion",
            "triangle light sampled by area, but the pdf is the area density 1/A, without the r^2/cos conversion to solid angle",
            move |u| light.sample(u),
            move |w| {
                if light.pdf(w) > 0.0 {
                    1.0 / light.area()
                } else {
                    0.0
                }
            },
            light.support(),
            SQUARE_M1,
        )
    );
    visit!(
        v,
        spherical,
        mismatch(
            "planted_spherical_triangle_with_area_pdf",
            "Arvo's solid-angle sampling of a triangle light evaluated with the area-sampling pdf r^2/(A cos) (a classic MIS mix-up)",
            spherical,
            light,
        )
    );
    visit!(
        v,
        spherical,
        custom(
            "planted_cone_area_density",
            "cone directions drawn uniformly by area on the disk the cone cuts from the plane z = 1, claimed uniform in solid angle",
            move |u| {
                let d = square_to_uniform_disk_concentric(u) * tan_max;
                DVec3::new(d.x, d.y, 1.0).normalize()
            },
            move |w| square_to_uniform_cone_pdf(w, cos_max),
            Support::cap(cos_max),
            SQUARE_M1,
        )
    );
    visit!(
        v,
        spherical,
        custom(
            "planted_pdf_below_horizon",
            "cosine hemisphere whose pdf is |cos theta|/pi, nonzero below the horizon",
            square_to_cosine_hemisphere,
            |w: DVec3| w.z.abs() * crate::math::FRAC_1_PI,
            Support::sphere(),
            SQUARE_M1,
        )
    );
    visit!(
        v,
        spherical,
        mismatch(
            "planted_ggx_alpha_1pct",
            "GGX normals sampled with alpha = 0.30 but the pdf uses alpha = 0.303 (a 1 % error)",
            Ggx {
                alpha_x: 0.3,
                alpha_y: 0.3,
            },
            Ggx {
                alpha_x: 0.303,
                alpha_y: 0.303,
            },
        )
    );
    visit!(
        v,
        spherical,
        mismatch(
            "planted_vmf_kappa_2pct",
            "von Mises-Fisher sampled with kappa = 10 but evaluated with kappa = 10.2 (a 2 % error)",
            VonMisesFisher { kappa: 10.0 },
            VonMisesFisher { kappa: 10.2 },
        )
    );
    visit!(
        v,
        spherical,
        custom(
            "planted_negative_pdf",
            "a cosine lobe minus a constant: the pdf is negative near the horizon",
            square_to_cosine_hemisphere,
            |w: DVec3| {
                if w.z >= 0.0 {
                    (w.z - 0.05) * crate::math::FRAC_1_PI / 0.9025
                } else {
                    0.0
                }
            },
            Support::hemisphere(),
            SQUARE_M1,
        )
    );
    visit!(
        v,
        spherical,
        custom(
            "planted_unnormalised_direction",
            "cosine hemisphere directions returned with length 1.01 (a missing normalize)",
            |u| square_to_cosine_hemisphere(u) * 1.01,
            square_to_cosine_hemisphere_pdf,
            Support::hemisphere(),
            SQUARE_M1,
        )
    );
    visit!(
        v,
        spherical,
        WrongInverse {
            id: "planted_cosine_wrong_inverse",
            defect: "a correct cosine hemisphere whose inverse forgets to undo the concentric map (returns ((x + 1)/2, (y + 1)/2))",
        }
    );
    for bug in envmap_bugs() {
        visit!(v, spherical, bug);
    }
}

/// Malley's cosine hemisphere with a wrong inverse: the density is right, the round trip is not.
pub struct WrongInverse {
    /// Case id.
    pub id: &'static str,
    /// What is wrong.
    pub defect: &'static str,
}

impl Warp for WrongInverse {
    type Point = DVec3;
    fn name(&self) -> String {
        self.id.to_string()
    }
    fn sample(&self, u: DVec2) -> DVec3 {
        square_to_cosine_hemisphere(u)
    }
    fn pdf(&self, w: DVec3) -> f64 {
        square_to_cosine_hemisphere_pdf(w)
    }
    fn inverse(&self, w: DVec3) -> Option<DVec2> {
        Some(DVec2::new(0.5 * (w.x + 1.0), 0.5 * (w.y + 1.0)))
    }
    fn support(&self) -> Support {
        Support::hemisphere()
    }
}

fn line(v: &mut impl Visitor) {
    visit!(
        v,
        line,
        custom(
            "planted_exponential_untruncated_pdf",
            "truncated exponential (rate 2 on [0, 1]) whose pdf omits the truncation's renormalisation",
            |u: DVec2| {
                Exponential1D {
                    lambda: 2.0,
                    x_max: 1.0,
                }
                .sample(u)
            },
            |x: f64| {
                if (0.0..=1.0).contains(&x) {
                    2.0 * (-2.0 * x).exp()
                } else {
                    0.0
                }
            },
            Support::Line(vec![[0.0, 1.0]]),
            (DVec2::ZERO, DVec2::ONE),
        )
    );
}
