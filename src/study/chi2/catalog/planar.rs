//! The planar warps of the catalog (the square, the disk maps, the triangle and the tabulated 2D
//! density), in suite order, with the rejection-sampled disk that needs a stream of uniforms.

use super::{Case, Group, warp_case};
use crate::stats::chi2::{self, IntegralCache, StreamSource, case_key};
use crate::stats::domain::Domain;
use crate::support::Support;
use crate::warp;
use glam::DVec2;
use rand::Rng;

/// The rejection-sampled disk, which consumes a stream instead of a point of the square.
fn rejection_disk_case() -> Case {
    let name = "uniform_disk_rejection".to_string();
    let run_name = name.clone();
    Case {
        id: "uniform_disk_rejection",
        name,
        planted: false,
        defect: None,
        gate_samples: None,
        run: Box::new(move |cfg, cache, part| {
            let src = StreamSource::new(
                case_key(cfg.seed, &run_name),
                |rng: &mut chi2::source::StreamRng| {
                    warp::sample_uniform_disk_rejection(|| crate::rng::u64_to_unit(rng.next_u64()))
                },
            );
            let domain = Domain::Plane {
                min: DVec2::splat(-1.0),
                max: DVec2::ONE,
            };
            let no_inverse = None::<fn(DVec2) -> Option<DVec2>>;
            chi2::run_part(
                &run_name,
                domain,
                &Support::unit_disk(),
                &src,
                warp::square_to_uniform_disk_pdf,
                no_inverse,
                cfg,
                Some(cache),
                part,
            )
        }),
        cache: IntegralCache::default(),
    }
}

fn ragged_weights() -> Vec<f64> {
    let mut ragged = warp::environment_weights(5, 3);
    ragged[5..10].iter_mut().for_each(|w| *w = 0.0);
    ragged
}

/// The planar groups, in suite order.
pub(super) const GROUPS: &[Group] = &[
    ("uniform_square", || {
        vec![warp_case("uniform_square", warp::UniformSquare)]
    }),
    ("tent", || vec![warp_case("tent", warp::Tent)]),
    ("bilinear", || {
        vec![
            warp_case(
                "bilinear",
                warp::Bilinear::new([1.0, 2.0, 3.0, 4.0]).expect("w"),
            ),
            warp_case(
                "bilinear",
                warp::Bilinear::new([0.0, 1.0, 1.0, 0.0]).expect("w"),
            ),
            warp_case(
                "bilinear",
                warp::Bilinear::new([0.2, 5.0, 1.0, 0.5]).expect("w"),
            ),
        ]
    }),
    ("naive_disk_polar", || {
        vec![warp_case("naive_disk_polar", warp::NaiveDiskPolar)]
    }),
    ("uniform_disk_polar", || {
        vec![warp_case("uniform_disk_polar", warp::UniformDiskPolar)]
    }),
    ("uniform_disk_concentric", || {
        vec![warp_case(
            "uniform_disk_concentric",
            warp::UniformDiskConcentric,
        )]
    }),
    ("uniform_disk_rejection", || vec![rejection_disk_case()]),
    ("uniform_triangle", || {
        vec![
            warp_case(
                "uniform_triangle",
                warp::UniformTriangle::new(
                    DVec2::new(-0.9, -0.8),
                    DVec2::new(0.7, -0.3),
                    DVec2::new(0.1, 0.95),
                )
                .expect("t"),
            ),
            warp_case(
                "uniform_triangle",
                warp::UniformTriangle::new(
                    DVec2::new(0.0, 0.0),
                    DVec2::new(1.0, 0.12),
                    DVec2::new(0.33, 0.9),
                )
                .expect("t"),
            ),
        ]
    }),
    ("piecewise_constant_2d", || {
        vec![
            warp_case(
                "piecewise_constant_2d",
                warp::PiecewiseConstant2D::new(&warp::environment_weights(16, 8), 16, 8)
                    .expect("env"),
            ),
            warp_case(
                "piecewise_constant_2d",
                warp::PiecewiseConstant2D::new(&ragged_weights(), 5, 3).expect("ragged"),
            ),
        ]
    }),
];
