//! The chi-square studies: the gate suite (every registered warp and planted bug, Sidak-corrected),
//! the false-alarm study (correct warps over many seeds at an uncorrected level) and the power study
//! (planted bugs over a ladder of sample counts).

use super::SpecError;
use super::catalog::{self, Case};
use crate::stats::chi2::{Config, Outcome, sidak};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

fn default_samples() -> u64 {
    1_000_000
}
fn default_alpha() -> f64 {
    0.01
}
fn all() -> Vec<String> {
    vec!["*".into()]
}
fn yes() -> bool {
    true
}

/// The gate suite's spec (`kind = "chi2"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// Samples per test.
    #[serde(default = "default_samples")]
    pub samples: u64,
    /// Master seed.
    #[serde(default)]
    pub seed: u64,
    /// Family-wise false-alarm rate over the correct warps of the run (Sidak-corrected per test).
    #[serde(default = "default_alpha")]
    pub alpha: f64,
    /// Warp ids, names or globs to run (`["*"]` = all).
    #[serde(default = "all")]
    pub warps: Vec<String>,
    /// Whether to include the planted bugs matched by `warps`.
    #[serde(default = "yes")]
    pub planted: bool,
    /// Histogram resolution for cases without their own (the isotropic lobes keep theirs).
    #[serde(default)]
    pub resolution: Option<[u32; 2]>,
}

impl Default for Spec {
    fn default() -> Self {
        Spec {
            samples: default_samples(),
            seed: 0,
            alpha: default_alpha(),
            warps: all(),
            planted: true,
            resolution: None,
        }
    }
}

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

/// Most samples of one test (2^40, about 10^12: an hour or more on a few cores).
pub const MAX_SAMPLES: u64 = 1 << 40;
/// Most seeds of the false-alarm and power studies.
pub const MAX_SEEDS: u32 = 1 << 16;
/// Most samples a false-alarm or power study draws per warp over all its tests (2^44).
pub const MAX_TOTAL_SAMPLES: u64 = 1 << 44;
/// Most sample counts in the power study's ladder.
pub const MAX_LADDER: usize = 64;

fn validate_common(samples: u64, alpha: f64) -> Result<(), SpecError> {
    if samples == 0 || samples > MAX_SAMPLES {
        return Err(SpecError::field("samples", samples, "in 1..=2^40"));
    }
    if !(alpha > 0.0 && alpha < 1.0) {
        return Err(SpecError::field("alpha", alpha, "in (0, 1)"));
    }
    Ok(())
}

fn validate_seeds(seeds: u32) -> Result<(), SpecError> {
    if seeds == 0 || seeds > MAX_SEEDS {
        return Err(SpecError::field("seeds", seeds, "in 1..=65536"));
    }
    Ok(())
}

fn validate_resolution(resolution: Option<[u32; 2]>) -> Result<(), SpecError> {
    match resolution {
        Some([nx, ny]) if !(1..=4096).contains(&nx) || !(1..=4096).contains(&ny) => {
            Err(SpecError::field(
                "resolution",
                format!("[{nx}, {ny}]"),
                "two values in 1..=4096",
            ))
        }
        _ => Ok(()),
    }
}

impl Spec {
    /// Check the values serde cannot: `samples` in 1..=2^40, `alpha` in (0, 1), `resolution`
    /// sides in 1..=4096 (the warps are matched when the suite runs).
    pub fn validate(&self) -> Result<(), SpecError> {
        validate_common(self.samples, self.alpha)?;
        validate_resolution(self.resolution)
    }
}

impl FalseAlarmSpec {
    /// Check the values serde cannot: as [`Spec::validate`], `seeds` in 1..=65536, and at most
    /// 2^44 samples per warp over all seeds.
    pub fn validate(&self) -> Result<(), SpecError> {
        validate_common(self.samples, self.alpha)?;
        validate_seeds(self.seeds)?;
        if self.samples.saturating_mul(self.seeds as u64) > MAX_TOTAL_SAMPLES {
            return Err(SpecError::field(
                "samples",
                self.samples,
                "at most 2^44 / seeds (samples x seeds is the work per warp)",
            )
            .with_hint(format!("seeds = {}", self.seeds)));
        }
        Ok(())
    }
}

impl PowerSpec {
    /// Check the values serde cannot: 1..=64 sample counts, each in 1..=2^40, `alpha` in (0, 1),
    /// `seeds` in 1..=65536, and at most 2^44 samples per bug over the ladder and the seeds.
    pub fn validate(&self) -> Result<(), SpecError> {
        if self.samples.is_empty() {
            return Err(SpecError::field("samples", "[]", "a non-empty list"));
        }
        if self.samples.len() > MAX_LADDER {
            return Err(SpecError::field(
                "samples",
                format!("a list of {}", self.samples.len()),
                "at most 64 sample counts",
            ));
        }
        for &n in &self.samples {
            validate_common(n, self.alpha)?;
        }
        validate_seeds(self.seeds)?;
        let total = self
            .samples
            .iter()
            .fold(0u64, |a, &n| a.saturating_add(n))
            .saturating_mul(self.seeds as u64);
        if total > MAX_TOTAL_SAMPLES {
            return Err(SpecError::field(
                "samples",
                format!("{:?}", self.samples),
                "sample counts whose sum x seeds is at most 2^44",
            )
            .with_hint(format!("seeds = {}", self.seeds)));
        }
        Ok(())
    }
}

/// The cases of the registry matching `patterns`, planted ones only if `planted`.
pub fn select(patterns: &[String], planted: bool) -> Result<Vec<Case>, SpecError> {
    let cases: Vec<Case> = catalog::suite_where(|id| {
        (planted || !id.starts_with("planted_"))
            && patterns.iter().any(|p| catalog::may_match(p, id))
    })
    .into_iter()
    .filter(|c| (planted || !c.planted) && patterns.iter().any(|p| catalog::matches(p, c)))
    .collect();
    if cases.is_empty() {
        let ids: std::collections::BTreeSet<&str> = catalog::suite()
            .iter()
            .map(|c| c.id)
            .collect::<Vec<_>>()
            .into_iter()
            .collect();
        let known = ids.into_iter().collect::<Vec<_>>().join(", ");
        return Err(SpecError::field(
            "warps",
            format!("{patterns:?}"),
            "ids or globs matching at least one registered case",
        )
        .with_hint(format!("known ids: {known}")));
    }
    Ok(cases)
}

/// Run the gate suite.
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

/// The false-alarm study's spec (`kind = "chi2_false_alarm"`): every matched correct warp at
/// `seeds` seeds, each test at the uncorrected level `alpha`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FalseAlarmSpec {
    /// Samples per test.
    #[serde(default = "default_samples")]
    pub samples: u64,
    /// First seed; seeds `seed .. seed + seeds` are used.
    #[serde(default)]
    pub seed: u64,
    /// Number of seeds per warp.
    pub seeds: u32,
    /// Per-test level.
    #[serde(default = "default_alpha")]
    pub alpha: f64,
    /// Warps (correct ones only are used).
    #[serde(default = "all")]
    pub warps: Vec<String>,
}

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

/// Clopper-Pearson (exact binomial) interval for `k` successes in `n` trials at confidence `1 - a`.
pub fn clopper_pearson(k: u32, n: u32, a: f64) -> [f64; 2] {
    use statrs::distribution::{Beta, ContinuousCDF};
    let lo = if k == 0 {
        0.0
    } else {
        Beta::new(k as f64, (n - k + 1) as f64)
            .map(|b| b.inverse_cdf(a / 2.0))
            .unwrap_or(0.0)
    };
    let hi = if k == n {
        1.0
    } else {
        Beta::new((k + 1) as f64, (n - k) as f64)
            .map(|b| b.inverse_cdf(1.0 - a / 2.0))
            .unwrap_or(1.0)
    };
    [lo, hi]
}

/// Kolmogorov-Smirnov distance of a sample from the uniform distribution on [0, 1].
pub fn ks_uniform(values: &[f64]) -> f64 {
    let mut v: Vec<f64> = values.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len() as f64;
    v.iter()
        .enumerate()
        .map(|(i, &x)| (x - i as f64 / n).max((i + 1) as f64 / n - x))
        .fold(0.0, f64::max)
}

/// Run the false-alarm study.
pub fn run_false_alarm(spec: &FalseAlarmSpec) -> Result<FalseAlarmResult, SpecError> {
    spec.validate()?;
    let cases = select(&spec.warps, false)?;
    let jobs: Vec<(usize, u64)> = (0..cases.len())
        .flat_map(|c| (0..spec.seeds as u64).map(move |s| (c, s)))
        .collect();
    let outcomes: Vec<Outcome> = jobs
        .par_iter()
        .map(|&(c, s)| {
            let cfg = Config {
                samples: spec.samples,
                seed: spec.seed.wrapping_add(s),
                alpha: spec.alpha,
                keep_points: 0,
                ..Config::default()
            };
            cases[c]
                .run(&cfg)
                .expect("registered cases have valid domains")
        })
        .collect();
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
    let tests: u32 = out.iter().map(|c| c.tests).sum();
    let rejections: u32 = out.iter().map(|c| c.rejections).sum();
    let interval_99 = clopper_pearson(rejections, tests, 0.01);
    let ks = ks_uniform(&all_p);
    Ok(FalseAlarmResult {
        alpha: spec.alpha,
        cases: out,
        tests,
        rejections,
        rate: rejections as f64 / tests as f64,
        consistent: interval_99[0] <= spec.alpha && spec.alpha <= interval_99[1],
        interval_99,
        ks_distance: ks,
        ks_critical_99: 1.628 / (all_p.len() as f64).sqrt(),
    })
}

/// The power study's spec (`kind = "chi2_power"`): planted bugs over a ladder of sample counts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PowerSpec {
    /// Sample counts to try.
    pub samples: Vec<u64>,
    /// First seed.
    #[serde(default)]
    pub seed: u64,
    /// Seeds per (bug, N).
    pub seeds: u32,
    /// Per-test level (use the gate's Sidak-corrected level to measure the gate's own power).
    pub alpha: f64,
    /// Planted bugs to study.
    #[serde(default = "all")]
    pub warps: Vec<String>,
}

/// Detections of one bug at one N.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PowerPoint {
    /// Samples.
    pub samples: u64,
    /// Seeds at which the bug was rejected.
    pub detections: u32,
    /// Seeds tried.
    pub seeds: u32,
    /// Median p-value.
    pub median_p: f64,
}

/// The power curve of one bug.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PowerCase {
    /// Bug id.
    pub name: String,
    /// What is wrong.
    pub defect: String,
    /// One point per N.
    pub points: Vec<PowerPoint>,
    /// Smallest N of the ladder at which every seed detected the bug.
    pub certain_at: Option<u64>,
}

/// Result of the power study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PowerResult {
    /// Per-test level.
    pub alpha: f64,
    /// Per bug.
    pub cases: Vec<PowerCase>,
}

/// Run the power study.
pub fn run_power(spec: &PowerSpec) -> Result<PowerResult, SpecError> {
    spec.validate()?;
    let cases: Vec<Case> = select(&spec.warps, true)?
        .into_iter()
        .filter(|c| c.planted)
        .collect();
    let mut out = Vec::new();
    for case in &cases {
        let mut points = Vec::new();
        for &n in &spec.samples {
            let mut p: Vec<f64> = (0..spec.seeds as u64)
                .into_par_iter()
                .map(|s| {
                    let cfg = Config {
                        samples: n,
                        seed: spec.seed.wrapping_add(s),
                        alpha: spec.alpha,
                        keep_points: 0,
                        ..Config::default()
                    };
                    let o = case.run(&cfg).expect("registered cases have valid domains");
                    if o.accepted {
                        o.p_value.unwrap_or(1.0)
                    } else {
                        -o.p_value.unwrap_or(0.0) - 1.0
                    }
                })
                .collect();
            let detections = p.iter().filter(|&&x| x < 0.0).count() as u32;
            let mut raw: Vec<f64> = p
                .iter_mut()
                .map(|x| if *x < 0.0 { -*x - 1.0 } else { *x })
                .collect();
            raw.sort_by(f64::total_cmp);
            points.push(PowerPoint {
                samples: n,
                detections,
                seeds: spec.seeds,
                median_p: raw[raw.len() / 2],
            });
        }
        let certain_at = points
            .iter()
            .find(|p| p.detections == p.seeds)
            .map(|p| p.samples);
        out.push(PowerCase {
            name: case.name.clone(),
            defect: case.defect.unwrap_or("").to_string(),
            points,
            certain_at,
        });
    }
    Ok(PowerResult {
        alpha: spec.alpha,
        cases: out,
    })
}

/// The chi-square gate suite (`kind = "chi2"`).
pub struct Chi2;

impl super::Kind for Chi2 {
    const NAME: &'static str = "chi2";
    type Spec = Spec;
    type Result = SuiteResult;
    fn seed(spec: &Spec) -> u64 {
        spec.seed
    }
    fn validate(spec: &Spec) -> Result<(), SpecError> {
        spec.validate()
    }
    fn run(spec: &Spec, _: &mut super::Env) -> Result<SuiteResult, super::Error> {
        Ok(run(spec)?)
    }
    fn write(
        dir: &std::path::Path,
        spec: &Spec,
        r: &SuiteResult,
        opts: super::WriteOptions,
    ) -> Result<(), super::Error> {
        Ok(crate::report::chi2::write(dir, spec, r, opts.plots)?)
    }
    fn verdict(spec: &Spec, r: &SuiteResult) -> super::Verdict {
        super::Verdict {
            passed: r.passed,
            summary: format!(
                "chi-square gate: {} cases ({} planted bugs) at N = {}: {}",
                r.cases.len(),
                r.cases.iter().filter(|c| c.planted).count(),
                spec.samples,
                super::experiment::verdict_text(r.passed, &r.failures, ", ")
            ),
        }
    }
}

/// The chi-square false-alarm study (`kind = "chi2_false_alarm"`).
pub struct Chi2FalseAlarm;

impl super::Kind for Chi2FalseAlarm {
    const NAME: &'static str = "chi2_false_alarm";
    type Spec = FalseAlarmSpec;
    type Result = FalseAlarmResult;
    fn seed(spec: &FalseAlarmSpec) -> u64 {
        spec.seed
    }
    fn validate(spec: &FalseAlarmSpec) -> Result<(), SpecError> {
        spec.validate()
    }
    fn run(spec: &FalseAlarmSpec, _: &mut super::Env) -> Result<FalseAlarmResult, super::Error> {
        Ok(run_false_alarm(spec)?)
    }
    fn write(
        dir: &std::path::Path,
        spec: &FalseAlarmSpec,
        r: &FalseAlarmResult,
        _: super::WriteOptions,
    ) -> Result<(), super::Error> {
        Ok(crate::report::chi2_studies::write_false_alarm(
            dir, spec, r,
        )?)
    }
    fn verdict(_: &FalseAlarmSpec, r: &FalseAlarmResult) -> super::Verdict {
        super::Verdict {
            passed: r.consistent,
            summary: format!(
                "chi-square false alarms: {} / {} = {:.4} at alpha = {}, 99% interval [{:.4}, {:.4}]: {}",
                r.rejections,
                r.tests,
                r.rate,
                r.alpha,
                r.interval_99[0],
                r.interval_99[1],
                if r.consistent {
                    "consistent"
                } else {
                    "INCONSISTENT"
                }
            ),
        }
    }
}

/// The chi-square power study (`kind = "chi2_power"`).
pub struct Chi2Power;

impl super::Kind for Chi2Power {
    const NAME: &'static str = "chi2_power";
    type Spec = PowerSpec;
    type Result = PowerResult;
    fn seed(spec: &PowerSpec) -> u64 {
        spec.seed
    }
    fn validate(spec: &PowerSpec) -> Result<(), SpecError> {
        spec.validate()
    }
    fn run(spec: &PowerSpec, _: &mut super::Env) -> Result<PowerResult, super::Error> {
        Ok(run_power(spec)?)
    }
    fn write(
        dir: &std::path::Path,
        spec: &PowerSpec,
        r: &PowerResult,
        _: super::WriteOptions,
    ) -> Result<(), super::Error> {
        Ok(crate::report::chi2_studies::write_power(dir, spec, r)?)
    }
    fn verdict(_: &PowerSpec, r: &PowerResult) -> super::Verdict {
        let uncertain: Vec<&str> = r
            .cases
            .iter()
            .filter(|c| c.certain_at.is_none())
            .map(|c| c.name.as_str())
            .collect();
        super::Verdict {
            passed: true,
            summary: format!(
                "chi-square power: {} planted bugs; not certain within the ladder: {:?}",
                r.cases.len(),
                uncertain
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clopper_pearson_brackets_the_rate() {
        let [lo, hi] = clopper_pearson(20, 2000, 0.01);
        assert!(
            lo < 0.01 && 0.01 < hi && lo > 0.004 && hi < 0.018,
            "{lo} {hi}"
        );
        assert_eq!(clopper_pearson(0, 10, 0.01)[0], 0.0);
    }

    #[test]
    fn ks_of_a_uniform_grid_is_small() {
        let v: Vec<f64> = (0..1000).map(|i| (i as f64 + 0.5) / 1000.0).collect();
        assert!(ks_uniform(&v) <= 0.0005 + 1e-12);
    }
}
