//! The spherical warps of the catalog (sphere and hemisphere maps, cone, lobes, lights, the environment map), in suite
//! order, with the geometry their parameter settings use.

use super::{Group, warp_case};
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
        vec![warp_case("uniform_sphere", warp::UniformSphere)]
    }),
    ("uniform_hemisphere", || {
        vec![warp_case("uniform_hemisphere", warp::UniformHemisphere)]
    }),
    // Through the same generic path as every warp (and as a user's warp): the benchmark times it.
    ("cosine_hemisphere", || {
        vec![warp_case("cosine_hemisphere", warp::CosineHemisphere)]
    }),
    ("cosine_hemisphere_inversion", || {
        vec![warp_case(
            "cosine_hemisphere_inversion",
            warp::CosineHemisphereInversion,
        )]
    }),
    ("uniform_cone", || {
        vec![
            warp_case("uniform_cone", warp::UniformCone::new(0.5).expect("cone")),
            warp_case("uniform_cone", warp::UniformCone::new(0.95).expect("cone")),
            warp_case("uniform_cone", warp::UniformCone::new(-0.3).expect("cone")),
        ]
    }),
    ("von_mises_fisher", || {
        vec![
            warp_case(
                "von_mises_fisher",
                warp::VonMisesFisher::new(1.0).expect("k"),
            ),
            warp_case(
                "von_mises_fisher",
                warp::VonMisesFisher::new(10.0).expect("k"),
            ),
            warp_case(
                "von_mises_fisher",
                warp::VonMisesFisher::new(100.0).expect("k"),
            ),
        ]
    }),
    ("beckmann", || {
        vec![
            warp_case("beckmann", warp::Beckmann::new(0.1, 0.1).expect("a")),
            warp_case("beckmann", warp::Beckmann::new(0.5, 0.5).expect("a")),
            warp_case("beckmann", warp::Beckmann::new(0.2, 0.6).expect("a")),
        ]
    }),
    ("ggx", || {
        vec![
            warp_case("ggx", warp::Ggx::new(0.1, 0.1).expect("a")),
            warp_case("ggx", warp::Ggx::new(0.3, 0.3).expect("a")),
            warp_case("ggx", warp::Ggx::new(0.5, 0.5).expect("a")),
            warp_case("ggx", warp::Ggx::new(0.2, 0.6).expect("a")),
        ]
    }),
    ("ggx_visible", || {
        vec![
            warp_case(
                "ggx_visible",
                warp::GgxVisible::new(DVec3::new(0.3, 0.2, s(0.36)), 0.5, 0.5).expect("v"),
            ),
            warp_case(
                "ggx_visible",
                warp::GgxVisible::new(DVec3::new(0.9, 0.0, s(0.9)), 0.2, 0.6).expect("v"),
            ),
            warp_case(
                "ggx_visible",
                warp::GgxVisible::new(DVec3::Z, 0.3, 0.3).expect("v"),
            ),
        ]
    }),
    ("light_triangle_area", || {
        vec![
            warp_case("light_triangle_area", warp::example_triangle_light()),
            warp_case("light_triangle_area", near_light()),
        ]
    }),
    ("light_parallelogram_area", || {
        vec![
            warp_case("light_parallelogram_area", quad()),
            warp_case("light_parallelogram_area", grazing_quad()),
        ]
    }),
    ("spherical_triangle", || {
        vec![
            warp_case(
                "spherical_triangle",
                warp::SphericalTriangle::from_light(&warp::example_triangle_light()).expect("st"),
            ),
            warp_case(
                "spherical_triangle",
                warp::SphericalTriangle::from_light(&near_light()).expect("st"),
            ),
        ]
    }),
    ("envmap", || {
        vec![warp_case("envmap", warp::EnvMap::procedural())]
    }),
];
