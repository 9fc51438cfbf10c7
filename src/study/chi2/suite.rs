//! The gate suite's run: every selected case once, at the Sidak-corrected level of the run's
//! correct warps.

use super::Spec;
use super::catalog::Case;
use super::select::select;
use crate::stats::chi2::{Config, Counts, Outcome, SHARD_BLOCK, sidak};
use crate::stats::domain::DomainError;
use crate::study::SpecError;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::ops::Range;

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

/// The suite's cases, the number of tests its correction is over, the per-test level and the
/// test settings.
fn setup(spec: &Spec) -> Result<(Vec<Case>, usize, f64, Config), SpecError> {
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
    Ok((cases, tests, alpha_per_test, cfg))
}

/// A test that cannot be set up: the spec's `resolution` does not fit the case.
fn resolution_error(spec: &Spec, e: DomainError) -> SpecError {
    SpecError::field("resolution", format!("{:?}", spec.resolution), "valid")
        .with_hint(e.to_string())
}

/// Run the gate suite. A case the spec's `resolution` does not fit is an error naming that field.
pub fn run(spec: &Spec) -> Result<SuiteResult, SpecError> {
    let (cases, tests, alpha_per_test, cfg) = setup(spec)?;
    let results: Vec<Result<CaseResult, SpecError>> = cases
        .par_iter()
        .map(|c| {
            let outcome = c.run(&cfg).map_err(|e| resolution_error(spec, e))?;
            Ok(case_result(c, outcome))
        })
        .collect();
    let cases = results.into_iter().collect::<Result<Vec<_>, _>>()?;
    Ok(summarise(spec, tests, alpha_per_test, cases))
}

fn case_result(c: &Case, outcome: Outcome) -> CaseResult {
    let pass = outcome.accepted != c.planted;
    CaseResult {
        id: c.id.to_string(),
        planted: c.planted,
        defect: c.defect.map(str::to_string),
        outcome,
        pass,
    }
}

fn summarise(
    spec: &Spec,
    tests: usize,
    alpha_per_test: f64,
    cases: Vec<CaseResult>,
) -> SuiteResult {
    let failures: Vec<String> = cases
        .iter()
        .filter(|c| !c.pass)
        .map(|c| c.outcome.name.clone())
        .collect();
    SuiteResult {
        alpha: spec.alpha,
        tests,
        alpha_per_test,
        passed: failures.is_empty(),
        failures,
        cases,
    }
}

/// Blocks of [`SHARD_BLOCK`] samples per case (the last one possibly short).
fn blocks(spec: &Spec) -> u64 {
    spec.samples.div_ceil(SHARD_BLOCK).max(1)
}

/// The suite's units for sharding: every case's samples in blocks of [`SHARD_BLOCK`], case-major.
pub fn units_total(spec: &Spec) -> Result<u64, SpecError> {
    Ok(setup(spec)?.0.len() as u64 * blocks(spec))
}

/// The counts of one case over some of its blocks (a shard's record of that case).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseCounts {
    /// The case's position in the suite.
    pub case: u32,
    /// How many of its blocks these counts cover.
    pub blocks: u64,
    /// The counts.
    pub counts: Counts,
}

/// The counts of the units `range` (see [`units_total`]), one record per case the range touches.
pub fn count_units(spec: &Spec, range: Range<u64>) -> Result<Vec<CaseCounts>, SpecError> {
    let (cases, _, _, cfg) = setup(spec)?;
    let per = blocks(spec);
    let touched: Vec<(usize, Range<u64>)> = (0..cases.len())
        .filter_map(|c| {
            let (lo, hi) = (c as u64 * per, (c as u64 + 1) * per);
            let (a, b) = (range.start.max(lo), range.end.min(hi));
            (a < b).then_some((c, a - lo..b - lo))
        })
        .collect();
    let samples = |b: u64| (b * SHARD_BLOCK).min(spec.samples);
    touched
        .par_iter()
        .map(|(c, r)| {
            let counts = cases[*c]
                .count(&cfg, samples(r.start)..samples(r.end))
                .map_err(|e| resolution_error(spec, e))?;
            Ok(CaseCounts {
                case: *c as u32,
                blocks: r.end - r.start,
                counts,
            })
        })
        .collect()
}

/// The suite from the counts of every block of every case (records in unit order): the counts
/// add up per case, and each test is finished on its sum, as [`run`] finishes it on its own.
pub fn assemble(
    spec: &Spec,
    records: &mut dyn Iterator<Item = Result<Vec<CaseCounts>, crate::study::Error>>,
) -> Result<SuiteResult, crate::study::Error> {
    let (cases, tests, alpha_per_test, cfg) = setup(spec)?;
    let mut sums: Vec<(u64, Counts)> = vec![(0, Counts::default()); cases.len()];
    for part in records {
        for r in part? {
            let Some(slot) = sums.get_mut(r.case as usize) else {
                return Err(missing(format!(
                    "counts for case {} of {}",
                    r.case,
                    cases.len()
                )));
            };
            slot.0 += r.blocks;
            slot.1.add(r.counts);
        }
    }
    if let Some(c) = sums.iter().position(|s| s.0 != blocks(spec)) {
        return Err(missing(format!(
            "case {} ({}) has counts for {} of its {} blocks",
            c,
            cases[c].name,
            sums[c].0,
            blocks(spec)
        )));
    }
    let results: Vec<Result<CaseResult, SpecError>> = cases
        .par_iter()
        .zip(&sums)
        .map(|(c, (_, counts))| {
            let outcome = c
                .finish(&cfg, counts)
                .map_err(|e| resolution_error(spec, e))?;
            Ok(case_result(c, outcome))
        })
        .collect();
    let cases = results.into_iter().collect::<Result<Vec<_>, _>>()?;
    Ok(summarise(spec, tests, alpha_per_test, cases))
}

fn missing(msg: String) -> crate::study::Error {
    crate::study::Error::other(crate::study::shard::MergeError(format!("merge: {msg}")))
}
