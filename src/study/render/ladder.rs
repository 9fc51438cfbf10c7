//! The convergence ladder of one (strategy, sampler): images at spp = 1, 2, 4, ..., `max_spp`
//! compared with the reference, the log-log slope of their RMSE, and the grid image.

use super::outcome::{Curve, Point};
use super::{Spec, StudyError};
use crate::render::film::{self, Image};
use crate::render::integrator::{self, Integrator, RenderOptions};
use crate::render::samplers::SamplerName;
use crate::render::world::World;
use crate::rng;
use crate::stats::fit::fit_line;

/// What the ladder compares against.
pub(super) struct Target<'a> {
    /// The scene.
    pub world: &'a World,
    /// The reference image.
    pub reference: &'a Image,
    /// Its per-pixel variance (subtracted from the squared errors).
    pub variance: &'a Image,
}

/// The curve and grid image of strategy `si` (estimator `it`) with sampler `ki` (`sampler`).
/// Image (s, k, n) uses seed `rng::key(seed, "render", s << 48 | k << 32 | n)`; the grid image
/// uses n = `u32::MAX`.
pub(super) fn curve(
    spec: &Spec,
    target: &Target,
    (si, it): (usize, &Integrator),
    (ki, sampler): (usize, SamplerName),
) -> Result<(Curve, Image), StudyError> {
    let seed_for = |n: u32| {
        rng::key(
            spec.seed,
            "render",
            ((si as u64) << 48) | ((ki as u64) << 32) | n as u64,
        )
    };
    let render = |spp: u32, seed: u64| -> Result<Image, StudyError> {
        let s = sampler
            .build(spp, seed)
            .map_err(|e| StudyError::Spec(format!("field 'samplers': {e}")))?;
        Ok(integrator::render(target.world, it, &s, &RenderOptions::default()).image)
    };
    let mut points = Vec::new();
    for n in (0..=spec.max_spp.trailing_zeros()).map(|k| 1u32 << k) {
        let image = render(n, seed_for(n))?;
        let e = film::error_stats(&image, target.reference, Some(target.variance));
        points.push(Point {
            spp: n,
            rmse: e.rmse,
            rmse_se: e.rmse_se,
            rel_mse: e.rel_mse,
            rel_mse_se: e.rel_mse_se,
        });
    }
    let fit: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| p.spp >= spec.fit_from_spp && p.rmse > 0.0)
        .map(|p| ((p.spp as f64).ln(), p.rmse.ln()))
        .collect();
    let (slope, slope_se) = fit_line(&fit).map_or((f64::NAN, f64::NAN), |l| (l.slope, l.slope_se));
    let grid = render(spec.grid_spp, seed_for(u32::MAX))?;
    let curve = Curve {
        strategy: it.label(),
        sampler: sampler.as_str().into(),
        points,
        slope,
        slope_se,
        grid_image: format!(
            "{}-{}-{}spp.png",
            it.label(),
            sampler.as_str(),
            spec.grid_spp
        ),
    };
    Ok((curve, grid))
}
