//! Variance and convergence studies: error versus N for every sampler on integrands with known
//! answers, fitted rates with bootstrap intervals, bias checks, the exact check of the harness, and
//! the convergence gate.
//!
//! For each sampler x integrand x N, `replicates` independent randomisations (replicate r of a
//! point set = the sampler's "pixel" (r, 0)) each give one estimate `(1/N) sum f(x_i)`; from the
//! errors `e_r` against the closed-form integral come the RMSE, the mean error with its standard
//! error (bias check), the variance and the ratio of the independent sampler's MSE to this one's.
//!
//! The module holds the kind ([`Convergence`]) and the run's outline ([`run_with`]); each step is
//! its own file: [`spec`] (fields, names, limits), [`sampler`] (point sets), [`measure`] (the
//! replicate errors), [`records`] (per-cell statistics), [`series`] (slope fits and bias checks,
//! against [`theory`]), [`exact`] (the binomial check), [`scrambles`] (Owen vs XOR at fixed N),
//! [`result`] (what comes out) and [`report`] (the files).

pub mod exact;
pub mod measure;
pub mod records;
pub mod report;
pub mod result;
pub mod sampler;
pub mod scrambles;
pub mod series;
pub mod spec;
pub mod theory;

pub use crate::estimate::integrand::{Integrand, integrand_ids};
pub use result::{ConvergenceResult, ExactCheck, Record, Series, VarianceReduction};
pub use sampler::{SampleSet, StudySampler};
pub use spec::{
    IntegrandName, MAX_BOOTSTRAP, MAX_ERRORS, MAX_LIST, MAX_REPLICATES, MAX_SET_VALUES,
    MAX_TOTAL_POINTS, SamplerEntry, Spec, default_ladder,
};
pub use theory::expected_slope;

use super::SpecError;
use crate::sampler::SamplerKind;
use crate::stats::chi2::sidak;

/// Run a convergence study from its spec (validated here too: the limits keep a direct call from
/// allocating without bound).
pub fn run(spec: &Spec) -> Result<ConvergenceResult, SpecError> {
    spec.validate()?;
    let samplers: Vec<StudySampler> = spec.samplers.iter().map(StudySampler::from_entry).collect();
    run_with(spec, &samplers, &spec.parsed_integrands())
}

/// Run with explicit samplers and integrands (tests inject broken samplers here).
pub fn run_with(
    spec: &Spec,
    samplers: &[StudySampler],
    integrands: &[Integrand],
) -> Result<ConvergenceResult, SpecError> {
    let errors = measure::Errors::measure(spec, samplers, integrands)?;
    analyse(spec, samplers, integrands, &errors)
}

/// The errors of the replicates `reps` of the spec's samplers and integrands (a shard's part).
pub fn measure_replicates(
    spec: &Spec,
    reps: std::ops::Range<u32>,
) -> Result<measure::Errors, SpecError> {
    spec.validate()?;
    let samplers: Vec<StudySampler> = spec.samplers.iter().map(StudySampler::from_entry).collect();
    measure::Errors::measure_range(spec, &samplers, &spec.parsed_integrands(), reps)
}

/// The study from the errors of every replicate (shards' errors appended in replicate order).
pub fn analyse_errors(
    spec: &Spec,
    errors: &measure::Errors,
) -> Result<ConvergenceResult, SpecError> {
    spec.validate()?;
    let samplers: Vec<StudySampler> = spec.samplers.iter().map(StudySampler::from_entry).collect();
    analyse(spec, &samplers, &spec.parsed_integrands(), errors)
}

/// Everything after the measurement: records, fits, bias and exact checks, the gate.
fn analyse(
    spec: &Spec,
    samplers: &[StudySampler],
    integrands: &[Integrand],
    errors: &measure::Errors,
) -> Result<ConvergenceResult, SpecError> {
    let independent = samplers
        .iter()
        .position(|s| s.kind == SamplerKind::Independent);
    let m = spec.replicates as f64;
    let records = records::records(errors, samplers, integrands, independent, m);
    let bias_alpha = sidak(0.01, samplers.len() * integrands.len());
    let (series, mut failures) = series::series(spec, errors, samplers, integrands, bias_alpha);
    let exact_checks = match independent {
        Some(ii) => {
            let (checks, f) = exact::exact_checks(errors, integrands, ii, m);
            failures.extend(f);
            checks
        }
        None => Vec::new(),
    };
    let variance_per_sample = records::variance_per_sample(errors, integrands, independent, m);
    let scrambles = scrambles::compare(errors, samplers, integrands, &spec.n);
    Ok(ConvergenceResult {
        passed: failures.is_empty(),
        records,
        series,
        exact_checks,
        variance_per_sample,
        scrambles,
        bias_alpha,
        failures,
    })
}

/// The convergence study (`kind = "convergence"`).
pub struct Convergence;

impl super::Kind for Convergence {
    const NAME: &'static str = "convergence";
    type Spec = Spec;
    type Result = ConvergenceResult;
    fn validate(spec: &Spec) -> Result<(), SpecError> {
        spec.validate()
    }
    fn run(spec: &Spec, env: &mut super::Env) -> Result<ConvergenceResult, super::Error> {
        // One process runs every replicate through the shards' path, so n shards and one
        // process compute and combine the same errors.
        super::shard::run_whole::<Convergence>(spec, env)
    }
    fn write(
        dir: &std::path::Path,
        spec: &Spec,
        r: &ConvergenceResult,
        opts: super::WriteOptions,
    ) -> Result<(), super::Error> {
        Ok(report::write(dir, spec, r, opts.plots)?)
    }
    fn verdict(_: &Spec, r: &ConvergenceResult) -> super::Verdict {
        super::Verdict {
            passed: r.passed,
            summary: format!(
                "convergence: {} series, {}",
                r.series.len(),
                super::experiment::verdict_text(r.passed, &r.failures, "; ")
            ),
        }
    }
}

/// Sharded on replicates (see `study::shard`): each shard measures the errors of a range of
/// replicates, and the merge appends them in replicate order before any statistic is formed, so
/// RMSE, fits and bootstrap see the errors the unsharded run sees, in the same order.
impl super::shard::Sharded for Convergence {
    type Partial = measure::Errors;
    fn units(spec: &Spec) -> Result<u64, super::Error> {
        Ok(spec.replicates as u64)
    }
    fn run_units(
        spec: &Spec,
        range: std::ops::Range<u64>,
        _: &mut super::Env,
    ) -> Result<measure::Errors, super::Error> {
        let reps = range.start as u32..range.end as u32;
        Ok(measure_replicates(spec, reps)?)
    }
    fn assemble(
        spec: &Spec,
        parts: &mut dyn Iterator<Item = Result<measure::Errors, super::Error>>,
        _: &mut super::Env,
    ) -> Result<ConvergenceResult, super::Error> {
        let merge_err =
            |m: String| super::Error::other(super::shard::MergeError(format!("merge: {m}")));
        let mut all: Option<measure::Errors> = None;
        for p in parts {
            let p = p?;
            match all.as_mut() {
                None => all = Some(p),
                Some(a) => a.append(p).map_err(merge_err)?,
            }
        }
        let all = all.ok_or_else(|| merge_err("no partials".into()))?;
        if all.replicates() != Some(spec.replicates as usize) {
            return Err(merge_err(format!(
                "the partials hold {:?} replicates, the spec {}",
                all.replicates(),
                spec.replicates
            )));
        }
        Ok(analyse_errors(spec, &all)?)
    }
}
