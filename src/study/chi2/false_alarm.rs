//! The false-alarm study's run: every selected correct warp at many seeds, each test at the
//! uncorrected level, then the pooled rejection rate's exact interval and the p-values' KS
//! distance, and per warp its rejection count (exact binomial upper tail) and its p-values'
//! Anderson-Darling statistic, so that one warp with an inflated rate cannot hide in the pool.
//!
//! Under the resolution rule a test's p-value is Bonferroni's over its two resolutions,
//! `min(1, 2 min(p_fine, p_coarse))`: at most alpha under the null but not uniform (it is
//! conservative, with a mass at 1). So the rate is checked one-sided (not above alpha), and the
//! uniformity checks take the fine and the coarse p-values, each uniform under the null,
//! separately.

use super::FalseAlarmSpec;
use super::measures::{
    anderson_darling_uniform, binomial_upper_tail, clopper_pearson, detectable_inflation,
    flagged_count, ks_uniform,
};
use super::select::{CaseError, select};
use crate::stats::chi2::Config;
use crate::stats::chi2::sidak;
use crate::study::Error;
use crate::study::shard::MergeError;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Rejections of one warp over the seeds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FalseAlarmCase {
    /// Warp name.
    pub name: String,
    /// Tests run.
    pub tests: u32,
    /// Tests that rejected.
    pub rejections: u32,
    /// Kolmogorov-Smirnov distance of the (fine resolution's) p-values from the uniform
    /// distribution.
    pub ks_distance: f64,
    /// `P(X >= rejections)` for `X ~ Binomial(tests, alpha)`: small when the warp's false-alarm
    /// rate is inflated.
    pub p_inflation: f64,
    /// Anderson-Darling statistic of the warp's (fine resolution's) p-values against uniform.
    pub ad_statistic: f64,
    /// Its p-value (limiting distribution).
    pub ad_p: f64,
    /// Under the resolution rule: the Anderson-Darling statistic of the coarse resolution's
    /// p-values and its p-value.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coarse_ad: Option<[f64; 2]>,
    /// Reasons of the rejections that were not a small p-value (should be empty).
    pub other_failures: Vec<String>,
}

/// Family-wise level of the per-warp checks: 1 % over all warps, Sidak across warps (their
/// tests draw independent streams) and Bonferroni over each warp's checks (the rejection
/// count and the Anderson-Darling statistics come from the same tests): two on equal areas,
/// three under the resolution rule (its coarse p-values' Anderson-Darling statistic too).
pub const PER_WARP_FAMILY_ALPHA: f64 = 0.01;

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
    /// Whether the rate is as stated: `alpha` inside the interval (equal areas, whose p-value is
    /// exact), or under the resolution rule's Bonferroni p-value (conservative) the interval's
    /// lower end at most `alpha` (the rate is not above alpha).
    pub consistent: bool,
    /// Under the resolution rule: `true`, the rate is checked one-sided.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub one_sided: bool,
    /// KS distance of all (fine resolution's) p-values from uniform, and its 99 % critical value
    /// `1.628 / sqrt(n)`.
    pub ks_distance: f64,
    /// Under the resolution rule: the KS distance of all coarse p-values from uniform (the same
    /// critical value).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coarse_ks_distance: Option<f64>,
    /// Critical KS distance at level 0.01.
    pub ks_critical_99: f64,
    /// Level of each per-warp check: `sidak(PER_WARP_FAMILY_ALPHA, warps) / checks` (see
    /// [`PER_WARP_FAMILY_ALPHA`]).
    pub per_warp_level: f64,
    /// Rejection count from which a warp is flagged as inflated (its binomial upper tail below
    /// `per_warp_level`).
    pub flagged_from: u32,
    /// The smallest inflation of the false-alarm rate (as a multiple of `alpha`) that these
    /// seeds flag in one warp with probability at least 0.9; `None` if not even 100x.
    pub detectable_inflation_90: Option<f64>,
    /// Warps flagged by either per-warp check, with why.
    pub flagged: Vec<String>,
}

/// One test of the study: a warp at one seed (what a shard keeps of its outcome).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FalseAlarmTest {
    /// The p-value, if the test got that far.
    pub p_value: Option<f64>,
    /// Under the resolution rule: the fine and the coarse resolution's p-values (whose
    /// Bonferroni combination is `p_value`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resolutions: Option<[f64; 2]>,
    /// Whether the test rejected.
    pub rejected: bool,
    /// The reason of a rejection.
    pub reason: Option<String>,
}

/// The study's tests in one flat list, case-major: test `t` is case `t / seeds` at seed
/// `spec.seed + t % seeds` (so both cores stay busy to the end, and shards split it evenly).
pub fn tests_total(spec: &FalseAlarmSpec) -> Result<u64, Error> {
    Ok(select(&spec.warps, false)?.len() as u64 * spec.seeds as u64)
}

/// The tests `range` of the flat list (see [`tests_total`]).
pub fn run_tests(
    spec: &FalseAlarmSpec,
    range: std::ops::Range<u64>,
) -> Result<Vec<FalseAlarmTest>, Error> {
    spec.validate()?;
    let cases = select(&spec.warps, false)?;
    let seeds = spec.seeds as u64;
    let outcomes: Vec<Result<FalseAlarmTest, CaseError>> = range
        .into_par_iter()
        .map(|t| {
            let (c, s) = ((t / seeds) as usize, t % seeds);
            let cfg = Config {
                samples: spec.samples,
                seed: spec.seed.wrapping_add(s),
                alpha: spec.alpha,
                keep_points: 0,
                ..Config::default()
            };
            let o = cases[c]
                .run(&cfg)
                .map_err(|e| CaseError::new(&cases[c], e))?;
            Ok(FalseAlarmTest {
                p_value: o.p_value,
                resolutions: o.coarse.as_ref().map(|c| [c.fine_p_value, c.p_value]),
                rejected: !o.accepted,
                reason: (!o.accepted).then_some(o.reason),
            })
        })
        .collect();
    outcomes
        .into_iter()
        .collect::<Result<Vec<_>, _>>()
        .map_err(Error::other)
}

/// Run the false-alarm study. A spec error, or a case whose test cannot be set up.
pub fn run_false_alarm(spec: &FalseAlarmSpec) -> Result<FalseAlarmResult, Error> {
    let tests = run_tests(spec, 0..tests_total(spec)?)?;
    assemble(spec, tests)
}

/// The study's result from every test's record, in the flat list's order.
pub fn assemble(
    spec: &FalseAlarmSpec,
    tests: Vec<FalseAlarmTest>,
) -> Result<FalseAlarmResult, Error> {
    let cases = select(&spec.warps, false)?;
    let seeds = spec.seeds as usize;
    if tests.len() != cases.len() * seeds {
        return Err(Error::other(MergeError(format!(
            "the false-alarm study has {} tests, the records hold {}",
            cases.len() * seeds,
            tests.len()
        ))));
    }
    let mut out = Vec::new();
    let (mut all_p, mut all_coarse) = (Vec::new(), Vec::new());
    for (c, case) in cases.iter().enumerate() {
        let o = &tests[c * seeds..(c + 1) * seeds];
        // The fine resolution's p-value where there are two, else the test's.
        let p: Vec<f64> = o
            .iter()
            .filter_map(|x| x.resolutions.map_or(x.p_value, |r| Some(r[0])))
            .collect();
        let coarse: Vec<f64> = o
            .iter()
            .filter_map(|x| x.resolutions.map(|r| r[1]))
            .collect();
        all_p.extend(&p);
        all_coarse.extend(&coarse);
        let other: Vec<String> = o
            .iter()
            .filter(|x| x.rejected && x.p_value.is_none_or(|p| p >= spec.alpha))
            .map(|x| x.reason.clone().unwrap_or_default())
            .collect();
        let rejections = o.iter().filter(|x| x.rejected).count() as u32;
        let (ad_statistic, ad_p) = anderson_darling_uniform(&p);
        out.push(FalseAlarmCase {
            name: case.name.clone(),
            tests: spec.seeds,
            rejections,
            ks_distance: ks_uniform(&p),
            p_inflation: binomial_upper_tail(rejections, spec.seeds, spec.alpha),
            ad_statistic,
            ad_p,
            coarse_ad: (!coarse.is_empty()).then(|| {
                let (a, p) = anderson_darling_uniform(&coarse);
                [a, p]
            }),
            other_failures: other,
        });
    }
    Ok(summarise(spec, out, &all_p, &all_coarse))
}

/// The study's totals over its cases, and the per-warp checks.
fn summarise(
    spec: &FalseAlarmSpec,
    cases: Vec<FalseAlarmCase>,
    all_p: &[f64],
    all_coarse: &[f64],
) -> FalseAlarmResult {
    let tests: u32 = cases.iter().map(|c| c.tests).sum();
    let rejections: u32 = cases.iter().map(|c| c.rejections).sum();
    let interval_99 = clopper_pearson(rejections, tests, 0.01);
    let ks = ks_uniform(all_p);
    let one_sided = !all_coarse.is_empty();
    let checks = if one_sided { 3.0 } else { 2.0 };
    let level = sidak(PER_WARP_FAMILY_ALPHA, cases.len().max(1)) / checks;
    let flagged = cases
        .iter()
        .flat_map(|c| {
            let mut why = Vec::new();
            if c.p_inflation < level {
                why.push(format!(
                    "{}: {} of {} tests rejected at alpha = {} (binomial P(X >= {}) = {:.2e} < {level:.2e}): its false-alarm rate is inflated",
                    c.name, c.rejections, c.tests, spec.alpha, c.rejections, c.p_inflation
                ));
            }
            if c.ad_p < level {
                why.push(format!(
                    "{}: its p-values are not uniform (Anderson-Darling A^2 = {:.3}, p = {:.2e} < {level:.2e})",
                    c.name, c.ad_statistic, c.ad_p
                ));
            }
            if let Some([a, p]) = c.coarse_ad.filter(|[_, p]| *p < level) {
                why.push(format!(
                    "{}: its coarse resolution's p-values are not uniform (Anderson-Darling A^2 = {a:.3}, p = {p:.2e} < {level:.2e})",
                    c.name
                ));
            }
            why
        })
        .collect();
    FalseAlarmResult {
        alpha: spec.alpha,
        cases,
        tests,
        rejections,
        rate: rejections as f64 / tests as f64,
        consistent: interval_99[0] <= spec.alpha && (one_sided || spec.alpha <= interval_99[1]),
        one_sided,
        interval_99,
        ks_distance: ks,
        coarse_ks_distance: one_sided.then(|| ks_uniform(all_coarse)),
        ks_critical_99: 1.628 / (all_p.len() as f64).sqrt(),
        per_warp_level: level,
        flagged_from: flagged_count(spec.seeds, spec.alpha, level),
        detectable_inflation_90: detectable_inflation(spec.seeds, spec.alpha, level, 0.9),
        flagged,
    }
}
