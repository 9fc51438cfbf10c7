//! The false-alarm study's run: every selected correct warp at many seeds, each test at the
//! uncorrected level, then the rejection rate's exact interval and the p-values' KS distance.

use super::FalseAlarmSpec;
use super::measures::{clopper_pearson, ks_uniform};
use super::select::{CaseError, select};
use crate::stats::chi2::{Config, Outcome};
use crate::study::Error;
use rayon::prelude::*;
use serde::Serialize;

/// Rejections of one warp over the seeds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FalseAlarmCase {
    /// Warp name.
    pub name: String,
    /// Tests run.
    pub tests: u32,
    /// Tests that rejected.
    pub rejections: u32,
    /// Kolmogorov-Smirnov distance of the p-values from the uniform distribution.
    pub ks_distance: f64,
    /// Reasons of the rejections that were not a small p-value (should be empty).
    pub other_failures: Vec<String>,
}

/// Result of the false-alarm study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FalseAlarmResult {
    /// Per-test level.
    pub alpha: f64,
    /// Per warp.
    pub cases: Vec<FalseAlarmCase>,
    /// All tests.
    pub tests: u32,
    /// All rejections.
    pub rejections: u32,
    /// Observed rate.
    pub rate: f64,
    /// Two-sided 99 % Clopper-Pearson interval of the rate.
    pub interval_99: [f64; 2],
    /// Whether `alpha` lies inside the interval (the test's false-alarm rate is as stated).
    pub consistent: bool,
    /// KS distance of all p-values from uniform, and its 99 % critical value `1.628 / sqrt(n)`.
    pub ks_distance: f64,
    /// Critical KS distance at level 0.01.
    pub ks_critical_99: f64,
}

/// Run the false-alarm study. A spec error, or a case whose test cannot be set up.
pub fn run_false_alarm(spec: &FalseAlarmSpec) -> Result<FalseAlarmResult, Error> {
    spec.validate()?;
    let cases = select(&spec.warps, false)?;
    // One flat job list (case-major), so both cores stay busy to the end.
    let jobs: Vec<(usize, u64)> = (0..cases.len())
        .flat_map(|c| (0..spec.seeds as u64).map(move |s| (c, s)))
        .collect();
    let outcomes: Vec<Result<Outcome, CaseError>> = jobs
        .par_iter()
        .map(|&(c, s)| {
            let cfg = Config {
                samples: spec.samples,
                seed: spec.seed.wrapping_add(s),
                alpha: spec.alpha,
                keep_points: 0,
                ..Config::default()
            };
            cases[c].run(&cfg).map_err(|e| CaseError::new(&cases[c], e))
        })
        .collect();
    let outcomes = outcomes
        .into_iter()
        .collect::<Result<Vec<_>, _>>()
        .map_err(Error::other)?;
    let mut out = Vec::new();
    let mut all_p = Vec::new();
    for (c, case) in cases.iter().enumerate() {
        let o = &outcomes[c * spec.seeds as usize..(c + 1) * spec.seeds as usize];
        let p: Vec<f64> = o.iter().filter_map(|x| x.p_value).collect();
        all_p.extend(&p);
        let other: Vec<String> = o
            .iter()
            .filter(|x| !x.accepted && x.p_value.is_none_or(|p| p >= spec.alpha))
            .map(|x| x.reason.clone())
            .collect();
        out.push(FalseAlarmCase {
            name: case.name.clone(),
            tests: spec.seeds,
            rejections: o.iter().filter(|x| !x.accepted).count() as u32,
            ks_distance: ks_uniform(&p),
            other_failures: other,
        });
    }
    Ok(summarise(spec, out, &all_p))
}

/// The study's totals over its cases.
fn summarise(spec: &FalseAlarmSpec, cases: Vec<FalseAlarmCase>, all_p: &[f64]) -> FalseAlarmResult {
    let tests: u32 = cases.iter().map(|c| c.tests).sum();
    let rejections: u32 = cases.iter().map(|c| c.rejections).sum();
    let interval_99 = clopper_pearson(rejections, tests, 0.01);
    let ks = ks_uniform(all_p);
    FalseAlarmResult {
        alpha: spec.alpha,
        cases,
        tests,
        rejections,
        rate: rejections as f64 / tests as f64,
        consistent: interval_99[0] <= spec.alpha && spec.alpha <= interval_99[1],
        interval_99,
        ks_distance: ks,
        ks_critical_99: 1.628 / (all_p.len() as f64).sqrt(),
    }
}
