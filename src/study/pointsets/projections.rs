//! The worst 2D projection of a d-dimensional set: every pair's discrepancy, the worst and the
//! median, and for `n = 2^m` the pair with the largest t-value (for Sobol also from its matrices).

use super::result::ProjectionResult;
use super::run::{build, to_pairs};
use super::spec::PointsetsSpec;
use crate::sampler::SamplerKind;
use crate::stats::projection;
use crate::study::{Error, SpecError};

/// The pair discrepancies of replicate 0 of one sampler.
pub(super) fn projection_result(
    kind: &SamplerKind,
    spec: &PointsetsSpec,
) -> Result<ProjectionResult, Error> {
    let pspec = &spec.projections;
    let ps = build(kind, pspec.n, pspec.dims, spec.seed, 0)?;
    let pairs = projection::pairwise(&ps, pspec.method);
    // Validation asks for at least 2 dimensions, so there is always a pair.
    let worst = projection::worst(&pairs)
        .ok_or_else(|| SpecError::field("projections.dims", pspec.dims, "at least 2"))?;
    let mut values: Vec<f64> = pairs.iter().map(|p| p.value).collect();
    values.sort_by(f64::total_cmp);
    let (t_worst, t_worst_matrices) = super::nets::projection_nets(kind, &ps)?;
    Ok(ProjectionResult {
        sampler: kind.id(),
        dims: ps.dims,
        n: ps.n,
        worst,
        median: values[values.len() / 2],
        worst_points: to_pairs(&ps.project2(worst.a, worst.b), ps.n),
        pairs,
        t_worst,
        t_worst_matrices,
    })
}
