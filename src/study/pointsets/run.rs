//! The pure run of the point-set study: the parts in their order (discrepancy table and spectra,
//! stratification proofs, discrepancy convergence, net quality, worst projections, lecture
//! figures, gates), and
//! the small helpers they share.

use super::result::{MeanSd, PointsetsResult};
use super::spec::PointsetsSpec;
use super::{convergence, gates, lecture, nets, projections, strata, table};
use crate::sampler::{PointSet, SamplerKind, points};
use crate::study::{Error, SpecError};

/// Run the study (pure: no printing, no files). Validates the spec first, so a direct call is
/// as safe as one through [`crate::study::execute`].
pub fn run(spec: &PointsetsSpec) -> Result<PointsetsResult, Error> {
    spec.validate()?;
    let kinds = spec.sampler_kinds()?;
    let samplers = kinds
        .iter()
        .map(|kind| table::sampler_result(kind, spec))
        .collect::<Result<Vec<_>, _>>()?;
    let mut stratification = Vec::new();
    for kind in &kinds {
        for rep in 0..spec.stratification.replicates {
            stratification.extend(strata::strat_rows(kind, spec, rep)?);
        }
    }
    let convergence = kinds
        .iter()
        .map(|kind| convergence::convergence_row(kind, spec))
        .collect::<Result<Vec<_>, _>>()?;
    let mut net_rows = Vec::new();
    for kind in &kinds {
        net_rows.extend(nets::net_rows(kind, spec)?);
    }
    let projections = spec
        .projection_kinds()?
        .iter()
        .map(|kind| projections::projection_result(kind, spec))
        .collect::<Result<Vec<_>, _>>()?;
    let lecture = lecture::lecture(spec)?;
    let gates = gates::gates(
        &spec.lecture,
        &stratification,
        &lecture,
        &nets::disagreements(&net_rows, &projections),
    );
    Ok(PointsetsResult {
        samplers,
        stratification,
        convergence,
        nets: net_rows,
        projections,
        lecture,
        gates,
    })
}

/// Replicate `rep` of `n` points in `dims` dimensions. Validation has checked every count the
/// spec asks for, so an error here names a combination it did not foresee.
pub(super) fn build(
    kind: &SamplerKind,
    n: u64,
    dims: u64,
    seed: u64,
    rep: u32,
) -> Result<PointSet, Error> {
    points(kind, n, dims, seed, rep).map_err(|e| {
        Error::Spec(SpecError::Invalid(format!(
            "sampler {} cannot build {n} points in {dims} dimensions: {e}",
            kind.id()
        )))
    })
}

/// The first `m` points of a set as (dim 0, dim 1) pairs, for the scatter plots.
pub(super) fn to_pairs(ps: &PointSet, m: usize) -> Vec<(f64, f64)> {
    ps.iter().take(m).map(|p| (p[0], p[1])).collect()
}

/// Mean and sample standard deviation (0 for one value).
pub(super) fn mean_sd(v: &[f64]) -> MeanSd {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    let sd = if v.len() > 1 {
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
    } else {
        0.0
    };
    MeanSd { mean: m, sd }
}
