//! The gate suite's run: every selected case once, at the Sidak-corrected level of the run's
//! correct warps.

use super::Spec;
use super::select::select;
use crate::stats::chi2::{Config, Outcome, sidak};
use crate::study::SpecError;
use rayon::prelude::*;
use serde::Serialize;

/// One case of the suite with its verdict.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseResult {
    /// Warp id.
    pub id: String,
    /// Whether the case is a planted bug.
    pub planted: bool,
    /// For planted bugs, what is wrong.
    pub defect: Option<String>,
    /// The test's outcome (name, samples, statistic, dof, p_value, accepted, reason, ...).
    #[serde(flatten)]
    pub outcome: Outcome,
    /// Whether the case did what it should: a correct warp accepted, a planted bug rejected.
    pub pass: bool,
}

/// Result of the gate suite.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SuiteResult {
    /// Family-wise false-alarm rate.
    pub alpha: f64,
    /// Number of tests the correction is over (the correct warps of the run).
    pub tests: usize,
    /// Per-test significance level, `1 - (1 - alpha)^(1/tests)`.
    pub alpha_per_test: f64,
    /// The cases, in registry order.
    pub cases: Vec<CaseResult>,
    /// Names of cases that did not pass.
    pub failures: Vec<String>,
    /// True when every correct warp was accepted and every planted bug rejected.
    pub passed: bool,
}

/// Run the gate suite. A case the spec's `resolution` does not fit is an error naming that field.
pub fn run(spec: &Spec) -> Result<SuiteResult, SpecError> {
    spec.validate()?;
    let cases = select(&spec.warps, spec.planted)?;
    // Planted bugs are not null hypotheses: the family-wise rate is over the correct warps.
    let tests = cases.iter().filter(|c| !c.planted).count().max(1);
    let alpha_per_test = sidak(spec.alpha, tests);
    let cfg = Config {
        samples: spec.samples,
        seed: spec.seed,
        resolution: spec.resolution,
        alpha: alpha_per_test,
        precision: spec.precision,
        ..Config::default()
    };
    let results: Vec<Result<CaseResult, SpecError>> = cases
        .par_iter()
        .map(|c| {
            let outcome = c.run(&cfg).map_err(|e| {
                SpecError::field("resolution", format!("{:?}", spec.resolution), "valid")
                    .with_hint(e.to_string())
            })?;
            let pass = outcome.accepted != c.planted;
            Ok(CaseResult {
                id: c.id.to_string(),
                planted: c.planted,
                defect: c.defect.map(str::to_string),
                outcome,
                pass,
            })
        })
        .collect();
    let cases = results.into_iter().collect::<Result<Vec<_>, _>>()?;
    let failures: Vec<String> = cases
        .iter()
        .filter(|c| !c.pass)
        .map(|c| c.outcome.name.clone())
        .collect();
    Ok(SuiteResult {
        alpha: spec.alpha,
        tests,
        alpha_per_test,
        passed: failures.is_empty(),
        failures,
        cases,
    })
}
