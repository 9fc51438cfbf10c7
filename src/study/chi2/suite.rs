//! The gate suite's run: every selected case once, and every BSDF model its `warps` patterns
//! match (shipped models and, with `planted`, the planted BSDFs) through the BSDF gate's own
//! units ([`crate::study::bsdf`]), all at one Sidak-corrected level: the family-wise rate is
//! split over the correct warps' tests plus the correct BSDFs' statistical tests (3 per
//! incident direction).

use super::Spec;
use super::catalog::Case;
use super::select::select;
use crate::stats::chi2::{Config, Counts, Outcome, SHARD_BLOCK, sidak};
use crate::stats::domain::DomainError;
use crate::study::SpecError;
use crate::study::bsdf::{self, BsdfResult, Plan};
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
    /// Names of cases (and BSDF models) that did not pass.
    pub failures: Vec<String>,
    /// True when every correct warp and BSDF was accepted and every planted bug rejected (a
    /// planted BSDF by its expected check).
    pub passed: bool,
    /// The BSDF models the patterns matched, at [`gate_bsdf_spec`]'s sizes (absent when none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bsdf: Option<BsdfResult>,
}

/// Chi-square samples per incident direction of a BSDF in the gate.
pub const BSDF_SAMPLES: u64 = 30_000;
/// Samples per incident direction through a BSDF's pointwise checks in the gate.
pub const BSDF_CHECKS: u64 = 10_000;

/// The BSDF part of the gate `spec`: the models `spec.warps` matches, at the BSDF experiment's
/// quick sizes (chosen by cost, so that the whole gate stays under 10 s on a 2-core machine; see
/// `experiments/bsdf.toml`): 30 000 chi-square samples and 10 000 checked samples per direction,
/// dielectrics from above only and on 24 x 12 cells (measured: the two dielectrics take 4.2 s of
/// CPU, every other model and planted bug together 1.8 s). Not 12 x 6 (2.8 s): on cells that
/// coarse the albedo cubature of the Beckmann dielectric at normal incidence is off by 1.3e-4
/// while its error bound claims less, and the furnace check rejects the correct model. Its `family_alpha` is unused: the gate sets
/// the per-test level. These sizes do not follow `spec.samples`; the `bsdf` kind's full scale is
/// where BSDFs get more.
pub fn gate_bsdf_spec(spec: &Spec) -> bsdf::Spec {
    bsdf::Spec {
        models: spec.warps.clone(),
        planted: spec.planted,
        samples: BSDF_SAMPLES,
        checks: BSDF_CHECKS,
        transmission_samples: None,
        transmission_resolution: Some([24, 12]),
        from_below: false,
        seed: spec.seed,
        family_alpha: spec.alpha,
        detection: None,
    }
}

/// Everything the gate runs: the warp cases, the BSDF plan (when a model matched) with its spec,
/// the number of tests the correction is over, the per-test level and the test settings.
struct Setup {
    cases: Vec<Case>,
    bsdf: Option<(bsdf::Spec, Plan)>,
    tests: usize,
    alpha_per_test: f64,
    cfg: Config,
}

fn setup(spec: &Spec) -> Result<Setup, SpecError> {
    spec.validate()?;
    let models = bsdf::matching(&spec.warps, spec.planted);
    // Patterns that name only BSDFs leave no warp case: that is fine when a BSDF matched.
    let cases = match select(&spec.warps, spec.planted) {
        Ok(c) => c,
        Err(_) if !models.is_empty() => Vec::new(),
        Err(e) => return Err(e),
    };
    let bsdf = (!models.is_empty()).then(|| {
        let bspec = gate_bsdf_spec(spec);
        let plan = Plan::new(&bspec, models, 0.0);
        (bspec, plan)
    });
    // Planted bugs are not null hypotheses: the family-wise rate is over the correct warps and
    // the correct BSDFs' statistical tests.
    let tests = (cases.iter().filter(|c| !c.planted).count()
        + bsdf.as_ref().map_or(0, |(_, p)| p.tests))
    .max(1);
    let alpha_per_test = sidak(spec.alpha, tests);
    let bsdf = bsdf.map(|(s, mut p)| {
        p.alpha_per_test = alpha_per_test;
        (s, p)
    });
    let cfg = Config {
        samples: spec.samples,
        seed: spec.seed,
        resolution: spec.resolution,
        cells: spec.cells,
        alpha: alpha_per_test,
        precision: spec.precision,
        ..Config::default()
    };
    Ok(Setup {
        cases,
        bsdf,
        tests,
        alpha_per_test,
        cfg,
    })
}

/// The per-test level the gate `spec` tests each case at (Sidak over its correct tests).
pub fn alpha_per_test(spec: &Spec) -> Result<f64, SpecError> {
    Ok(setup(spec)?.alpha_per_test)
}

/// The BSDF part's error as the suite's (its units fail only on settings).
fn spec_error(e: crate::study::Error) -> SpecError {
    match e {
        crate::study::Error::Spec(e) => e,
        e => SpecError::Invalid(e.to_string()),
    }
}

/// A test that cannot be set up: the spec's `resolution` does not fit the case.
fn resolution_error(spec: &Spec, e: DomainError) -> SpecError {
    SpecError::field("resolution", format!("{:?}", spec.resolution), "valid")
        .with_hint(e.to_string())
}

/// Run the gate suite. A case the spec's `resolution` does not fit is an error naming that field.
pub fn run(spec: &Spec) -> Result<SuiteResult, SpecError> {
    let st = setup(spec)?;
    let (results, bsdf) = rayon::join(
        || -> Vec<Result<CaseResult, SpecError>> {
            st.cases
                .par_iter()
                .map(|c| {
                    let outcome = c
                        .run(&case_cfg(spec, &st.cfg, c))
                        .map_err(|e| resolution_error(spec, e))?;
                    Ok(case_result(c, outcome))
                })
                .collect()
        },
        || {
            st.bsdf
                .as_ref()
                .map(|(s, p)| bsdf::run_plan(p, s).map_err(spec_error))
                .transpose()
        },
    );
    let cases = results.into_iter().collect::<Result<Vec<_>, _>>()?;
    Ok(summarise(spec, &st, cases, bsdf?))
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
    st: &Setup,
    cases: Vec<CaseResult>,
    bsdf: Option<BsdfResult>,
) -> SuiteResult {
    let mut failures: Vec<String> = cases
        .iter()
        .filter(|c| !c.pass)
        .map(|c| c.outcome.name.clone())
        .collect();
    if let Some(b) = &bsdf {
        failures.extend(b.failures.iter().cloned());
    }
    SuiteResult {
        alpha: spec.alpha,
        tests: st.tests,
        alpha_per_test: st.alpha_per_test,
        passed: failures.is_empty(),
        failures,
        cases,
        bsdf,
    }
}

/// The samples the gate tests `case` with: the spec's, or a subtle planted bug's gate N if that is
/// larger (below it the bug's power is not known to be 0.99).
fn case_samples(spec: &Spec, case: &Case) -> u64 {
    spec.samples.max(case.gate_samples.unwrap_or(0))
}

/// The test settings of `case`: `cfg` with the case's samples.
fn case_cfg(spec: &Spec, cfg: &Config, case: &Case) -> Config {
    Config {
        samples: case_samples(spec, case),
        ..cfg.clone()
    }
}

/// Blocks of [`SHARD_BLOCK`] samples of `case` (the last one possibly short).
fn blocks(spec: &Spec, case: &Case) -> u64 {
    case_samples(spec, case).div_ceil(SHARD_BLOCK).max(1)
}

/// The suite's units for sharding: every case's samples in blocks of [`SHARD_BLOCK`], case-major,
/// then the BSDF plan's units ((model, direction) in its fixed order).
pub fn units_total(spec: &Spec) -> Result<u64, SpecError> {
    let st = setup(spec)?;
    Ok(warp_units(spec, &st) + st.bsdf.as_ref().map_or(0, |(_, p)| p.units.len() as u64))
}

fn warp_units(spec: &Spec, st: &Setup) -> u64 {
    st.cases.iter().map(|c| blocks(spec, c)).sum()
}

/// A shard's records: the warp cases' counts and the BSDF units' records.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Partial {
    /// Counts of the warp cases the range touches.
    pub counts: Vec<CaseCounts>,
    /// Records of the BSDF units in the range, in unit order.
    #[serde(default)]
    pub bsdf: Vec<bsdf::Unit>,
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

/// The records of the units `range` (see [`units_total`]): one count record per case the range
/// touches, and the BSDF units' records.
pub fn run_units(spec: &Spec, range: Range<u64>) -> Result<Partial, crate::study::Error> {
    let st = setup(spec)?;
    let w = warp_units(spec, &st);
    let counts = count_units(spec, &st, range.start.min(w)..range.end.min(w))?;
    let bsdf = match &st.bsdf {
        Some((s, p)) if range.end > w => p.run_units(s, range.start.max(w) - w..range.end - w)?,
        _ => Vec::new(),
    };
    Ok(Partial { counts, bsdf })
}

/// The counts of the warp units `range`, one record per case the range touches.
fn count_units(spec: &Spec, st: &Setup, range: Range<u64>) -> Result<Vec<CaseCounts>, SpecError> {
    let cases = &st.cases;
    // Case c's blocks are the units lo..hi, case-major.
    let mut lo = 0;
    let mut touched: Vec<(usize, Range<u64>)> = Vec::new();
    for (c, case) in cases.iter().enumerate() {
        let hi = lo + blocks(spec, case);
        let (a, b) = (range.start.max(lo), range.end.min(hi));
        if a < b {
            touched.push((c, a - lo..b - lo));
        }
        lo = hi;
    }
    touched
        .par_iter()
        .map(|(c, r)| {
            let case = &cases[*c];
            let cfg = case_cfg(spec, &st.cfg, case);
            let samples = |b: u64| (b * SHARD_BLOCK).min(cfg.samples);
            let counts = case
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
    records: &mut dyn Iterator<Item = Result<Partial, crate::study::Error>>,
) -> Result<SuiteResult, crate::study::Error> {
    let st = setup(spec)?;
    let (cases, cfg) = (&st.cases, &st.cfg);
    let mut sums: Vec<(u64, Counts)> = vec![(0, Counts::default()); cases.len()];
    let mut units = Vec::new();
    for part in records {
        let part = part?;
        units.extend(part.bsdf);
        for r in part.counts {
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
    if let Some(c) = (0..cases.len()).find(|&c| sums[c].0 != blocks(spec, &cases[c])) {
        return Err(missing(format!(
            "case {} ({}) has counts for {} of its {} blocks",
            c,
            cases[c].name,
            sums[c].0,
            blocks(spec, &cases[c])
        )));
    }
    let results: Vec<Result<CaseResult, SpecError>> = cases
        .par_iter()
        .zip(&sums)
        .map(|(c, (_, counts))| {
            let outcome = c
                .finish(&case_cfg(spec, cfg, c), counts)
                .map_err(|e| resolution_error(spec, e))?;
            Ok(case_result(c, outcome))
        })
        .collect();
    let done = results.into_iter().collect::<Result<Vec<_>, _>>()?;
    let bsdf = match &st.bsdf {
        Some((s, p)) => Some(bsdf::assemble(p, s, units)?),
        None => None,
    };
    Ok(summarise(spec, &st, done, bsdf))
}

fn missing(msg: String) -> crate::study::Error {
    crate::study::Error::other(crate::study::shard::MergeError(format!("merge: {msg}")))
}
