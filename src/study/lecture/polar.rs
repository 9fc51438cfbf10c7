//! The polar-map histogram figure: naive polar samples binned against the density through the
//! map's Jacobian (the chi-square test accepts it) and against the uniform claim (it rejects).

use super::Spec;
use super::result::PolarHistogram;
use crate::stats::chi2::{Config, Outcome};
use crate::study::Error;
use crate::study::chi2::{CaseError, catalog};

/// A case the figure needs is missing from the chi-square catalog (a build defect, not a spec
/// error).
#[derive(Debug, thiserror::Error)]
#[error("the chi-square catalog has no case `{0}` (the lecture's polar-map figure needs it)")]
pub struct MissingCase(pub &'static str);

/// Run the catalog case `id` with `cfg`.
fn run_case(id: &'static str, cfg: &Config) -> Result<Outcome, Error> {
    let case = catalog::suite_where(|c| c == id)
        .into_iter()
        .find(|c| c.id == id)
        .ok_or_else(|| Error::other(MissingCase(id)))?;
    case.run(cfg)
        .map_err(|e| Error::other(CaseError::new(&case, e)))
}

/// The two tests of the naive polar map and its densities per cell.
pub(super) fn polar_histogram(spec: &Spec) -> Result<PolarHistogram, Error> {
    let cfg = Config {
        samples: spec.histogram_samples,
        seed: spec.seed,
        resolution: Some([spec.histogram_res; 2]),
        alpha: spec.alpha,
        ..Config::default()
    };
    let right = run_case("naive_disk_polar", &cfg)?;
    let wrong = run_case("planted_naive_disk_claimed_uniform", &cfg)?;
    let (mut obs, mut exp) = (Vec::new(), Vec::new());
    if let Some(h) = &right.histogram {
        // The naive polar warp's bounding box is [-1, 1]^2: cell area 4 / (nx ny).
        let area = 4.0 / (h.nx as f64 * h.ny as f64);
        let scale = 1.0 / (spec.histogram_samples as f64 * area);
        obs = h.observed.iter().map(|&c| c as f64 * scale).collect();
        exp = h.expected.iter().map(|&c| c * scale).collect();
    }
    Ok(PolarHistogram {
        samples: spec.histogram_samples,
        res: spec.histogram_res,
        p_value_jacobian: right.p_value,
        accepted_jacobian: right.accepted,
        p_value_uniform_claim: wrong.p_value,
        rejected_uniform_claim: !wrong.accepted,
        observed_density: obs,
        expected_density: exp,
    })
}
