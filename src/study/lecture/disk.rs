//! The disk figures: naive polar, sqrt polar and concentric samples (fraction inside `r < 1/2`),
//! and rejection sampling from the square (acceptance rate against pi/4).

use super::Spec;
use super::result::{DiskPanel, Rejection, fraction};
use super::run::uniform2;
use crate::rng;
use crate::warp;
use glam::DVec2;
use rand::Rng;

/// The three disk warps, each from its own stream.
pub(super) fn disks(spec: &Spec) -> Vec<DiskPanel> {
    let n = spec.samples;
    type DiskMap = fn(DVec2) -> DVec2;
    let maps: [(&str, DiskMap, f64); 3] = [
        ("naive_disk_polar", warp::square_to_naive_disk_polar, 0.5),
        (
            "uniform_disk_polar",
            warp::square_to_uniform_disk_polar,
            0.25,
        ),
        (
            "uniform_disk_concentric",
            warp::square_to_uniform_disk_concentric,
            0.25,
        ),
    ];
    maps.iter()
        .map(|&(id, map, expected)| {
            let mut r = rng::stream(spec.seed, &format!("lecture/disk/{id}"), 0);
            let mut points = Vec::with_capacity(spec.scatter_points);
            let mut inner = 0u64;
            for i in 0..n {
                let p = map(uniform2(&mut r));
                inner += u64::from(p.length_squared() < 0.25);
                if (i as usize) < spec.scatter_points {
                    points.push(p);
                }
            }
            DiskPanel {
                warp: id.into(),
                inner_fraction: fraction("samples with r < 1/2", inner, n, expected),
                points,
            }
        })
        .collect()
}

/// `samples` disk points by rejection from the square, counting the uniforms consumed.
pub(super) fn rejection(spec: &Spec) -> Rejection {
    let n = spec.samples;
    let mut r = rng::stream(spec.seed, "lecture/rejection", 0);
    let mut uniforms = 0u64;
    let mut next = || {
        uniforms += 1;
        rng::u64_to_unit(r.next_u64())
    };
    for _ in 0..n {
        // Only the count of uniforms matters; black_box keeps the sampling from being elided.
        std::hint::black_box(warp::sample_uniform_disk_rejection(&mut next));
    }
    let candidates = uniforms / 2;
    Rejection {
        accepted: n,
        candidates,
        acceptance: fraction(
            "accepted candidates",
            n,
            candidates,
            std::f64::consts::FRAC_PI_4,
        ),
        uniforms_per_sample: uniforms as f64 / n as f64,
    }
}
