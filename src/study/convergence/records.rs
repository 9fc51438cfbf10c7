//! The per-cell statistics of a convergence study: for every (sampler, integrand, N), the RMSE,
//! the mean error and its standard error, the variance and the MSE ratio to the independent
//! sampler; and the per-sample variance of each estimator under the independent sampler.

use super::measure::Errors;
use super::result::{Record, VarianceReduction};
use super::sampler::StudySampler;
use crate::estimate::integrand::Integrand;
use crate::stats::fit::rms;

/// Mean and unbiased variance of `m` replicate errors (the one formula every statistic of the
/// study uses, so that all of them see the same rounding).
pub(super) fn mean_var(e: &[f64], m: f64) -> (f64, f64) {
    let mean = e.iter().sum::<f64>() / m;
    let var = e.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (m - 1.0);
    (mean, var)
}

/// One record per (sampler, integrand, N), in that nesting order; `independent` is the position
/// of the independent sampler, whose MSE the ratios divide.
pub fn records(
    errors: &Errors,
    samplers: &[StudySampler],
    integrands: &[Integrand],
    independent: Option<usize>,
    m: f64,
) -> Vec<Record> {
    let mut records = Vec::new();
    for (si, s) in samplers.iter().enumerate() {
        for (k, f) in integrands.iter().enumerate() {
            for (i, &n) in errors.ladder.iter().enumerate() {
                let e = errors.at(si, k, i);
                let (mean, var) = mean_var(e, m);
                let rmse = rms(e);
                let ratio = independent.map(|ii| {
                    rms(errors.at(ii, k, i)).powi(2) / (rmse * rmse).max(f64::MIN_POSITIVE)
                });
                records.push(Record {
                    sampler: s.id.clone(),
                    integrand: f.id(),
                    n,
                    rmse,
                    mean_error: mean,
                    stderr: (var / m).sqrt(),
                    variance: var,
                    mse_ratio_to_independent: ratio,
                });
            }
        }
    }
    records
}

/// The variance of a single-sample estimate of each integrand (N x the variance at the largest
/// N) under the independent sampler; empty without it.
pub fn variance_per_sample(
    errors: &Errors,
    integrands: &[Integrand],
    independent: Option<usize>,
    m: f64,
) -> Vec<VarianceReduction> {
    let Some(ii) = independent else {
        return Vec::new();
    };
    let i = errors.ladder.len() - 1;
    integrands
        .iter()
        .enumerate()
        .map(|(k, f)| {
            let (_, var) = mean_var(errors.at(ii, k, i), m);
            VarianceReduction {
                integrand: f.id(),
                variance_per_sample: var * errors.ladder[i] as f64,
            }
        })
        .collect()
}
