//! The discrepancy table and the mean spectrum of one sampler's 2D sets, over the replicates.

use super::result::SamplerResult;
use super::run::{build, mean_sd, to_pairs};
use super::spec::PointsetsSpec;
use crate::sampler::SamplerKind;
use crate::stats::discrepancy::discrepancy;
use crate::stats::spectrum;
use crate::study::Error;

/// Every method's discrepancy (mean and sd over replicates), the mean periodogram with its
/// summaries, and replicate 0's first points for the scatter plot.
pub(super) fn sampler_result(
    kind: &SamplerKind,
    spec: &PointsetsSpec,
) -> Result<SamplerResult, Error> {
    let mut disc: Vec<Vec<f64>> = vec![Vec::new(); spec.methods.len()];
    let mut spectra = Vec::new();
    let mut scatter = Vec::new();
    for r in 0..spec.replicates {
        let ps = build(kind, spec.n, 2, spec.seed, r)?;
        for (v, &m) in disc.iter_mut().zip(&spec.methods) {
            v.push(discrepancy(&ps, m));
        }
        spectra.push(spectrum::periodogram(&ps, spec.spectrum_k));
        if r == 0 {
            scatter = to_pairs(&ps, spec.scatter_points);
        }
    }
    let mean = spectrum::mean(&spectra);
    Ok(SamplerResult {
        id: kind.id(),
        spec: kind.to_spec(),
        discrepancy: spec
            .methods
            .iter()
            .zip(&disc)
            .map(|(m, v)| (m.name().to_string(), mean_sd(v)))
            .collect(),
        low_frequency_power: spectrum::low_frequency_mean(&mean, 8.0),
        peak_power: spectrum::peak(&mean),
        radial: spectrum::radial(&mean),
        spectrum: mean,
        scatter,
    })
}
