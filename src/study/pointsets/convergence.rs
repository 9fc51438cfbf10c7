//! Discrepancy against the number of points for one sampler, and the log-log slope.

use super::result::ConvergenceRow;
use super::run::{build, mean_sd};
use super::spec::PointsetsSpec;
use crate::sampler::SamplerKind;
use crate::stats::discrepancy::discrepancy;
use crate::stats::fit::fit_power_law;
use crate::study::Error;

/// The mean discrepancy over replicates at each `n` of the ladder, and its slope.
pub(super) fn convergence_row(
    kind: &SamplerKind,
    spec: &PointsetsSpec,
) -> Result<ConvergenceRow, Error> {
    let mut pts = Vec::new();
    for &n in &spec.convergence.ns {
        let mut v = Vec::new();
        for r in 0..spec.replicates {
            let ps = build(kind, n, 2, spec.seed, r)?;
            v.push(discrepancy(&ps, spec.convergence.method));
        }
        pts.push((n, mean_sd(&v).mean));
    }
    Ok(ConvergenceRow {
        sampler: kind.id(),
        slope: slope(&pts),
        points: pts,
    })
}

/// Least-squares slope of log discrepancy against log n: the one power-law fit of
/// [`crate::stats::fit`] (same sums in the same order as the study's former copy, so the same
/// bits); NaN, as that copy gave, when fewer than two points can be fitted.
fn slope(points: &[(u64, f64)]) -> f64 {
    let xy: Vec<(f64, f64)> = points.iter().map(|&(n, v)| (n as f64, v)).collect();
    fit_power_law(&xy).map_or(f64::NAN, |f| f.slope)
}
