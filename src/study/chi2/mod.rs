//! The chi-square kinds: the gate suite (every registered warp and planted bug, Sidak-corrected,
//! `kind = "chi2"`), the false-alarm study (correct warps over many seeds at an uncorrected level,
//! `chi2_false_alarm`) and the power study (planted bugs over a ladder of sample counts,
//! `chi2_power`).
//!
//! Layout: [`spec`] (the specs and their checks), [`catalog`] (the registered cases),
//! [`select`](mod@select) (which cases a spec picks), one file per run ([`suite`],
//! [`false_alarm`], [`power`]), [`measures`] (exact binomial interval, KS distance), and the
//! writers ([`report`] for the suite, [`report_studies`] for the two studies). This file holds
//! the three [`Kind`]s.

pub mod catalog;
pub mod false_alarm;
pub mod measures;
pub mod power;
pub mod report;
pub mod report_studies;
pub mod select;
pub mod spec;
pub mod suite;

pub use false_alarm::{FalseAlarmCase, FalseAlarmResult, run_false_alarm};
pub use measures::{clopper_pearson, ks_uniform};
pub use power::{GATE_POWER, POWER_CONFIDENCE, PowerCase, PowerPoint, PowerResult, run_power};
pub use select::{CaseError, select};
pub use spec::{
    FalseAlarmSpec, MAX_LADDER, MAX_SAMPLES, MAX_SEEDS, MAX_TOTAL_SAMPLES, PowerSpec, Spec,
};
pub use suite::{CaseResult, SuiteResult, alpha_per_test, run};

use super::experiment::verdict_text;
use super::shard::Sharded;
use super::{Env, Error, Kind, SpecError, Verdict, WriteOptions};
use std::ops::Range;
use std::path::Path;

/// The chi-square gate suite (`kind = "chi2"`).
pub struct Chi2;

impl Kind for Chi2 {
    const NAME: &'static str = "chi2";
    type Spec = Spec;
    type Result = SuiteResult;
    fn validate(spec: &Spec) -> Result<(), SpecError> {
        spec.validate()
    }
    fn run(spec: &Spec, _: &mut Env) -> Result<SuiteResult, Error> {
        Ok(run(spec)?)
    }
    fn write(dir: &Path, spec: &Spec, r: &SuiteResult, opts: WriteOptions) -> Result<(), Error> {
        Ok(report::write(dir, spec, r, opts.plots)?)
    }
    fn verdict(spec: &Spec, r: &SuiteResult) -> Verdict {
        Verdict {
            passed: r.passed,
            summary: format!(
                "chi-square gate: {} cases ({} planted bugs) at N = {}{}: {}",
                r.cases.len(),
                r.cases.iter().filter(|c| c.planted).count(),
                spec.samples,
                r.bsdf.as_ref().map_or(String::new(), |b| format!(
                    ", {} BSDFs ({} planted) at {} directions",
                    b.models.len(),
                    b.models.iter().filter(|m| m.planted).count(),
                    b.models.iter().map(|m| m.incident.len()).sum::<usize>()
                )),
                verdict_text(r.passed, &r.failures, ", ")
            ),
        }
    }
}

/// The chi-square false-alarm study (`kind = "chi2_false_alarm"`).
pub struct Chi2FalseAlarm;

impl Kind for Chi2FalseAlarm {
    const NAME: &'static str = "chi2_false_alarm";
    type Spec = FalseAlarmSpec;
    type Result = FalseAlarmResult;
    fn validate(spec: &FalseAlarmSpec) -> Result<(), SpecError> {
        spec.validate()
    }
    fn run(spec: &FalseAlarmSpec, _: &mut Env) -> Result<FalseAlarmResult, Error> {
        run_false_alarm(spec)
    }
    fn write(
        dir: &Path,
        spec: &FalseAlarmSpec,
        r: &FalseAlarmResult,
        _: WriteOptions,
    ) -> Result<(), Error> {
        Ok(report_studies::write_false_alarm(dir, spec, r)?)
    }
    fn verdict(_: &FalseAlarmSpec, r: &FalseAlarmResult) -> Verdict {
        Verdict {
            passed: r.consistent && r.flagged.is_empty(),
            summary: format!(
                "chi-square false alarms: {} / {} = {:.4} at alpha = {}, 99% interval [{:.4}, {:.4}]: {}; per warp: {}",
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
                },
                if r.flagged.is_empty() {
                    format!("none flagged ({} warps)", r.cases.len())
                } else {
                    r.flagged.join("; ")
                }
            ),
        }
    }
}

/// The chi-square power study (`kind = "chi2_power"`).
pub struct Chi2Power;

impl Kind for Chi2Power {
    const NAME: &'static str = "chi2_power";
    type Spec = PowerSpec;
    type Result = PowerResult;
    fn validate(spec: &PowerSpec) -> Result<(), SpecError> {
        spec.validate()
    }
    fn run(spec: &PowerSpec, _: &mut Env) -> Result<PowerResult, Error> {
        run_power(spec)
    }
    fn write(dir: &Path, spec: &PowerSpec, r: &PowerResult, _: WriteOptions) -> Result<(), Error> {
        Ok(report_studies::write_power(dir, spec, r)?)
    }
    fn verdict(_: &PowerSpec, r: &PowerResult) -> Verdict {
        let uncertain: Vec<&str> = r
            .cases
            .iter()
            .filter(|c| c.certain_at.is_none())
            .map(|c| c.name.as_str())
            .collect();
        let short: Vec<String> = r.cases.iter().filter_map(|c| c.gate_shortfall()).collect();
        Verdict {
            passed: short.is_empty(),
            summary: if short.is_empty() {
                format!(
                    "chi-square power: {} planted bugs; not certain within the ladder: {:?}",
                    r.cases.len(),
                    uncertain
                )
            } else {
                format!("chi-square power: {}", short.join("; "))
            },
        }
    }
}

// Sharding (see `study::shard`): the suite on blocks of samples of its cases (partials are
// integer histograms, which add exactly), the two studies on their tests (seeds).

impl Sharded for Chi2 {
    type Partial = suite::Partial;
    fn units(spec: &Spec) -> Result<u64, Error> {
        Ok(suite::units_total(spec)?)
    }
    fn run_units(spec: &Spec, range: Range<u64>, _: &mut Env) -> Result<Self::Partial, Error> {
        suite::run_units(spec, range)
    }
    fn assemble(
        spec: &Spec,
        parts: &mut dyn Iterator<Item = Result<Self::Partial, Error>>,
        _: &mut Env,
    ) -> Result<SuiteResult, Error> {
        suite::assemble(spec, parts)
    }
}

impl Sharded for Chi2FalseAlarm {
    type Partial = Vec<false_alarm::FalseAlarmTest>;
    fn units(spec: &FalseAlarmSpec) -> Result<u64, Error> {
        false_alarm::tests_total(spec)
    }
    fn run_units(
        spec: &FalseAlarmSpec,
        range: Range<u64>,
        _: &mut Env,
    ) -> Result<Self::Partial, Error> {
        false_alarm::run_tests(spec, range)
    }
    fn assemble(
        spec: &FalseAlarmSpec,
        parts: &mut dyn Iterator<Item = Result<Self::Partial, Error>>,
        _: &mut Env,
    ) -> Result<FalseAlarmResult, Error> {
        let mut tests = Vec::new();
        for p in parts {
            tests.extend(p?);
        }
        false_alarm::assemble(spec, tests)
    }
}

impl Sharded for Chi2Power {
    type Partial = Vec<f64>;
    fn units(spec: &PowerSpec) -> Result<u64, Error> {
        power::tests_total(spec)
    }
    fn run_units(spec: &PowerSpec, range: Range<u64>, _: &mut Env) -> Result<Vec<f64>, Error> {
        power::run_tests(spec, range)
    }
    fn assemble(
        spec: &PowerSpec,
        parts: &mut dyn Iterator<Item = Result<Vec<f64>, Error>>,
        _: &mut Env,
    ) -> Result<PowerResult, Error> {
        let mut tests = Vec::new();
        for p in parts {
            tests.extend(p?);
        }
        power::assemble(spec, &tests)
    }
}
