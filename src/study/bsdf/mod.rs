//! The BSDF gate (`kind = "bsdf"`): every shipped model at its sweep of incident directions and
//! every planted BSDF, through the adapter [`crate::check::bsdf`] (the code path users run). It
//! passes iff every correct model is accepted at every direction and every planted bug is
//! rejected *for its expected check*. Optionally, the detection study: each planted bug's
//! smallest sample count (of a ladder) at which every seed rejects it for its expected check.
//!
//! Layout: [`spec`] (the spec and its checks), [`run`][run-mod] (models, units, records),
//! [`report`] (`result.json`, `summary.md`, heat maps, furnace plots). This file holds the result,
//! its assembly from the unit records, and the [`Kind`] and [`Sharded`] impls.
//!
//! [run-mod]: mod@run

pub mod report;
pub mod run;
pub mod spec;

pub use run::{Hist, Model, Plan, Unit, WiRecord, all_models, matching};
pub use spec::{Detection, Spec};

use super::experiment::verdict_text;
use super::shard::Sharded;
use super::{Env, Error, Kind, SpecError, Verdict, WriteOptions};
use serde::Serialize;
use std::ops::Range;
use std::path::Path;

/// One model's verdict over its sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelResult {
    /// Its id (name up to the first `(`).
    pub id: String,
    /// Its name with parameters.
    pub name: String,
    /// Whether it is a planted bug.
    pub planted: bool,
    /// For a planted bug: what is wrong.
    pub defect: Option<String>,
    /// For a planted bug: the check that must reject it.
    pub expected_check: Option<String>,
    /// Whether every direction passed.
    pub accepted: bool,
    /// The first failing direction's check.
    pub check: Option<String>,
    /// The first failing direction's reason, or a summary.
    pub reason: String,
    /// Whether it did what it should: a correct model accepted, a planted bug rejected by its
    /// expected check.
    pub pass: bool,
    /// Per direction of its sweep.
    pub incident: Vec<WiRecord>,
    /// The histograms of the chi-square tests, per direction (for the heat maps; not in
    /// `result.json`).
    #[serde(skip)]
    pub histograms: Vec<Option<Hist>>,
}

/// One planted bug's detection ladder.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DetectionResult {
    /// The model's id.
    pub id: String,
    /// Its expected check.
    pub expected_check: Option<String>,
    /// Per rung: `(N, seeds rejecting it for its expected check, seeds rejecting it at all)`.
    pub rungs: Vec<(u64, u32, u32)>,
    /// The smallest `N` at which every seed rejects it for its expected check.
    pub detection_n: Option<u64>,
}

/// The BSDF gate's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BsdfResult {
    /// Family-wise false-alarm rate of the gate.
    pub family_alpha: f64,
    /// Statistical tests over the correct models (3 per direction).
    pub tests: usize,
    /// Per-test level, Sidak: `1 - (1 - family_alpha)^(1 / tests)`.
    pub alpha_per_test: f64,
    /// The models, shipped first, in their fixed order.
    pub models: Vec<ModelResult>,
    /// Names of the models that did not pass.
    pub failures: Vec<String>,
    /// Every correct model accepted and every planted bug rejected by its expected check.
    pub passed: bool,
    /// The detection study (when the spec asks for it).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub detection: Option<Vec<DetectionResult>>,
}

/// Whether a model's outcome is what it should be.
fn judge(expected: Option<&str>, planted: bool, accepted: bool, check: Option<&str>) -> bool {
    if planted {
        !accepted && check.is_some() && check == expected
    } else {
        accepted
    }
}

/// The result from the plan and the records of all its units, in unit order.
pub fn assemble(plan: &Plan, spec: &Spec, records: Vec<Unit>) -> Result<BsdfResult, Error> {
    if records.len() != plan.units.len() {
        return Err(Error::other(super::shard::MergeError(format!(
            "merge: {} unit records for {} units",
            records.len(),
            plan.units.len()
        ))));
    }
    let mut models: Vec<ModelResult> = plan
        .models
        .iter()
        .map(|m| ModelResult {
            id: m.id(),
            name: m.name(),
            planted: m.planted,
            defect: m.defect.clone(),
            expected_check: m.expected.clone(),
            accepted: true,
            check: None,
            reason: String::new(),
            pass: false,
            incident: Vec::new(),
            histograms: Vec::new(),
        })
        .collect();
    let mut detection: Vec<Option<DetectionResult>> = plan.models.iter().map(|_| None).collect();
    let ladder = spec.detection.as_ref().map(|d| d.ladder.clone());
    for (place, rec) in plan.units.iter().zip(records) {
        match (*place, rec) {
            (run::Place::Gate(m, _), Unit::Gate(r, h)) => {
                models[m].incident.push(*r);
                models[m].histograms.push(h);
            }
            (run::Place::Detect(m, r, _), Unit::Detect { rejected, check }) => {
                let ladder = ladder.as_deref().unwrap_or(&[]);
                let d = detection[m].get_or_insert_with(|| DetectionResult {
                    id: plan.models[m].id(),
                    expected_check: plan.models[m].expected.clone(),
                    rungs: ladder.iter().map(|&n| (n, 0, 0)).collect(),
                    detection_n: None,
                });
                let rung = &mut d.rungs[r];
                rung.2 += rejected as u32;
                rung.1 += (rejected && check == plan.models[m].expected) as u32;
            }
            _ => {
                return Err(Error::other(super::shard::MergeError(
                    "merge: a unit record of the wrong type".into(),
                )));
            }
        }
    }
    for m in &mut models {
        let first = m.incident.iter().find(|o| !o.passed);
        m.accepted = first.is_none();
        m.check = first.and_then(|o| o.check.clone());
        m.reason = match first {
            Some(o) => o.reason.clone(),
            None => format!("all checks passed at {} directions", m.incident.len()),
        };
        m.pass = judge(
            m.expected_check.as_deref(),
            m.planted,
            m.accepted,
            m.check.as_deref(),
        );
    }
    let seeds = spec.detection.as_ref().map_or(0, |d| d.seeds);
    let detection = spec.detection.as_ref().map(|_| {
        detection
            .into_iter()
            .flatten()
            .map(|mut d| {
                d.detection_n = d.rungs.iter().find(|r| r.1 == seeds).map(|r| r.0);
                d
            })
            .collect()
    });
    let failures: Vec<String> = models
        .iter()
        .filter(|m| !m.pass)
        .map(|m| m.name.clone())
        .collect();
    Ok(BsdfResult {
        family_alpha: spec.family_alpha,
        tests: plan.tests,
        alpha_per_test: plan.alpha_per_test,
        passed: failures.is_empty(),
        failures,
        models,
        detection,
    })
}

/// Run the gate of `spec` over its own models.
pub fn run(spec: &Spec) -> Result<BsdfResult, Error> {
    let plan = Plan::of(spec)?;
    run_plan(&plan, spec)
}

/// Run every unit of `plan` and assemble the result (the one-process run: the same two steps
/// as a sharded run and its merge).
pub fn run_plan(plan: &Plan, spec: &Spec) -> Result<BsdfResult, Error> {
    let records = plan.run_units(spec, 0..plan.units.len() as u64)?;
    assemble(plan, spec, records)
}

/// One line per failing model: its name and what went wrong.
pub fn failure_lines(r: &BsdfResult) -> Vec<String> {
    r.models
        .iter()
        .filter(|m| !m.pass)
        .map(|m| match (&m.expected_check, m.accepted) {
            (Some(e), true) => format!("{} (planted, expected `{e}`) was accepted", m.name),
            (Some(e), false) => format!(
                "{} (planted, expected `{e}`) was rejected by `{}`",
                m.name,
                m.check.as_deref().unwrap_or("?")
            ),
            (None, _) => format!("{}: {}", m.name, m.reason),
        })
        .collect()
}

/// The BSDF gate (`kind = "bsdf"`).
pub struct BsdfGate;

impl Kind for BsdfGate {
    const NAME: &'static str = "bsdf";
    type Spec = Spec;
    type Result = BsdfResult;
    fn validate(spec: &Spec) -> Result<(), SpecError> {
        spec.validate()?;
        run::select(spec).map(|_| ())
    }
    fn run(spec: &Spec, _: &mut Env) -> Result<BsdfResult, Error> {
        run(spec)
    }
    fn write(dir: &Path, spec: &Spec, r: &BsdfResult, opts: WriteOptions) -> Result<(), Error> {
        Ok(report::write(dir, spec, r, opts.plots)?)
    }
    fn verdict(_: &Spec, r: &BsdfResult) -> Verdict {
        let planted = r.models.iter().filter(|m| m.planted).count();
        let dirs: usize = r.models.iter().map(|m| m.incident.len()).sum();
        Verdict {
            passed: r.passed,
            summary: format!(
                "BSDF gate: {} models ({planted} planted bugs) at {dirs} incident directions, {} tests at alpha = {:.2e} each (family-wise {}): {}",
                r.models.len(),
                r.tests,
                r.alpha_per_test,
                r.family_alpha,
                verdict_text(r.passed, &failure_lines(r), "; ")
            ),
        }
    }
}

impl Sharded for BsdfGate {
    type Partial = Vec<Unit>;
    fn units(spec: &Spec) -> Result<u64, Error> {
        Ok(Plan::of(spec)?.units.len() as u64)
    }
    fn run_units(spec: &Spec, range: Range<u64>, _: &mut Env) -> Result<Vec<Unit>, Error> {
        Plan::of(spec)?.run_units(spec, range)
    }
    fn assemble(
        spec: &Spec,
        parts: &mut dyn Iterator<Item = Result<Vec<Unit>, Error>>,
        _: &mut Env,
    ) -> Result<BsdfResult, Error> {
        let plan = Plan::of(spec)?;
        let mut records = Vec::with_capacity(plan.units.len());
        for p in parts {
            records.extend(p?);
        }
        assemble(&plan, spec, records)
    }
}
