//! The spherical warps of the catalog (sphere and hemisphere maps, cone, lobes, lights, the environment map), in suite
//! order, with the geometry their parameter settings use.

use super::{Group, LOBE, NARROW_LOBE, warp_case};
use crate::warp;
use glam::DVec3;

fn near_light() -> warp::TriangleLight {
    warp::TriangleLight::new(
        DVec3::ZERO,
        [
            DVec3::new(0.3, -0.2, 0.25),
            DVec3::new(-0.1, 0.5, 0.3),
            DVec3::new(0.6, 0.4, 0.2),
        ],
    )
    .expect("light")
}

fn quad() -> warp::ParallelogramLight {
    warp::ParallelogramLight::new(
        DVec3::ZERO,
        DVec3::new(0.5, -0.4, 0.8),
        DVec3::new(0.0, 0.9, 0.1),
        DVec3::new(0.6, 0.0, 0.3),
    )
    .expect("quad")
}

fn grazing_quad() -> warp::ParallelogramLight {
    warp::ParallelogramLight::new(
        DVec3::new(0.0, 0.0, 0.05),
        DVec3::new(-1.0, 0.3, 0.0),
        DVec3::new(2.0, 0.0, 0.0),
        DVec3::new(0.0, 1.5, 0.0),
    )
    .expect("quad")
}

fn s(v: f64) -> f64 {
    (1.0 - v * v).sqrt()
}

/// The spherical groups, in suite order.
pub(super) const GROUPS: &[Group] = &[
    ("uniform_sphere", || {
        vec![warp_case("uniform_sphere", warp::UniformSphere, None)]
    }),
    ("uniform_hemisphere", || {
        vec![warp_case(
            "uniform_hemisphere",
            warp::UniformHemisphere,
            None,
        )]
    }),
    // Through the same generic path as every warp (and as a user's warp): the benchmark times it.
    ("cosine_hemisphere", || {
        vec![warp_case("cosine_hemisphere", warp::CosineHemisphere, None)]
    }),
    ("cosine_hemisphere_inversion", || {
        vec![warp_case(
            "cosine_hemisphere_inversion",
            warp::CosineHemisphereInversion,
            None,
        )]
    }),
    ("uniform_cone", || {
        vec![
            warp_case(
                "uniform_cone",
                warp::UniformCone::new(0.5).expect("cone"),
                None,
            ),
            warp_case(
                "uniform_cone",
                warp::UniformCone::new(0.95).expect("cone"),
                None,
            ),
            warp_case(
                "uniform_cone",
                warp::UniformCone::new(-0.3).expect("cone"),
                None,
            ),
        ]
    }),
    ("von_mises_fisher", || {
        vec![
            warp_case(
                "von_mises_fisher",
                warp::VonMisesFisher::new(1.0).expect("k"),
                LOBE,
            ),
            warp_case(
                "von_mises_fisher",
                warp::VonMisesFisher::new(10.0).expect("k"),
                LOBE,
            ),
            warp_case(
                "von_mises_fisher",
                warp::VonMisesFisher::new(100.0).expect("k"),
                NARROW_LOBE,
            ),
        ]
    }),
    ("beckmann", || {
        vec![
            warp_case(
                "beckmann",
                warp::Beckmann::new(0.1, 0.1).expect("a"),
                NARROW_LOBE,
            ),
            warp_case("beckmann", warp::Beckmann::new(0.5, 0.5).expect("a"), LOBE),
            warp_case("beckmann", warp::Beckmann::new(0.2, 0.6).expect("a"), None),
        ]
    }),
    ("ggx", || {
        vec![
            warp_case("ggx", warp::Ggx::new(0.1, 0.1).expect("a"), NARROW_LOBE),
            warp_case("ggx", warp::Ggx::new(0.3, 0.3).expect("a"), LOBE),
            warp_case("ggx", warp::Ggx::new(0.5, 0.5).expect("a"), LOBE),
            warp_case("ggx", warp::Ggx::new(0.2, 0.6).expect("a"), None),
        ]
    }),
    ("ggx_visible", || {
        vec![
            warp_case(
                "ggx_visible",
                warp::GgxVisible::new(DVec3::new(0.3, 0.2, s(0.36)), 0.5, 0.5).expect("v"),
                None,
            ),
            warp_case(
                "ggx_visible",
                warp::GgxVisible::new(DVec3::new(0.9, 0.0, s(0.9)), 0.2, 0.6).expect("v"),
                None,
            ),
            warp_case(
                "ggx_visible",
                warp::GgxVisible::new(DVec3::Z, 0.3, 0.3).expect("v"),
                None,
            ),
        ]
    }),
    ("light_triangle_area", || {
        vec![
            warp_case("light_triangle_area", warp::example_triangle_light(), None),
            warp_case("light_triangle_area", near_light(), None),
        ]
    }),
    ("light_parallelogram_area", || {
        vec![
            warp_case("light_parallelogram_area", quad(), None),
            warp_case("light_parallelogram_area", grazing_quad(), None),
        ]
    }),
    ("spherical_triangle", || {
        vec![
            warp_case(
                "spherical_triangle",
                warp::SphericalTriangle::from_light(&warp::example_triangle_light()).expect("st"),
                None,
            ),
            warp_case(
                "spherical_triangle",
                warp::SphericalTriangle::from_light(&near_light()).expect("st"),
                None,
            ),
        ]
    }),
    ("envmap", || {
        vec![warp_case("envmap", warp::EnvMap::procedural(), None)]
    }),
];
