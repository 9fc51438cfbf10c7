//! The hemisphere figure: uniform vs cosine-weighted directions (mean `cos theta` and the
//! fraction within 60 degrees of the normal).

use super::Spec;
use super::result::{HemispherePanel, fraction};
use super::run::uniform2;
use crate::rng;
use crate::warp;
use glam::{DVec2, DVec3};

/// The two hemisphere warps, each from its own stream.
pub(super) fn hemispheres(spec: &Spec) -> Vec<HemispherePanel> {
    type HemiMap = fn(DVec2) -> DVec3;
    let hemis: [(&str, HemiMap, f64, f64); 2] = [
        (
            "uniform_hemisphere",
            warp::square_to_uniform_hemisphere,
            0.5,
            0.5,
        ),
        (
            "cosine_hemisphere",
            warp::square_to_cosine_hemisphere,
            2.0 / 3.0,
            0.75,
        ),
    ];
    hemis
        .iter()
        .map(|&(id, map, mean_expected, steep_expected)| {
            panel(spec, id, map, mean_expected, steep_expected)
        })
        .collect()
}

fn panel(
    spec: &Spec,
    id: &str,
    map: fn(DVec2) -> DVec3,
    mean_expected: f64,
    steep_expected: f64,
) -> HemispherePanel {
    let n = spec.samples;
    let mut r = rng::stream(spec.seed, &format!("lecture/hemisphere/{id}"), 0);
    let mut points = Vec::with_capacity(spec.scatter_points);
    let (mut s, mut s2, mut steep) = (0.0, 0.0, 0u64);
    for i in 0..n {
        let w = map(uniform2(&mut r));
        s += w.z;
        s2 += w.z * w.z;
        steep += u64::from(w.z > 0.5);
        if (i as usize) < spec.scatter_points {
            points.push(w);
        }
    }
    let mean = s / n as f64;
    let var = (s2 / n as f64 - mean * mean).max(0.0);
    HemispherePanel {
        warp: id.into(),
        mean_cos: [mean, (var / n as f64).sqrt()],
        mean_cos_expected: mean_expected,
        steep_fraction: fraction("directions with cos theta > 1/2", steep, n, steep_expected),
        points,
    }
}
