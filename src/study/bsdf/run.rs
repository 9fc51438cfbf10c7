//! The BSDF gate's run: the models a spec picks, its units (one per (model, incident direction),
//! then one per (planted bug, detection rung, seed)), each unit's record, and the result
//! assembled from the records in unit order.
//!
//! Every unit calls [`test_bsdf_at`] (the user's entry point; [`crate::check::bsdf::test_bsdf`]
//! is it over the whole sweep) on one direction, with `family_alpha = 1 - (1 - a)^3` so that
//! its three statistical tests each run at the gate's per-test level `a`. A direction's
//! streams are keyed by (seed, model name, `wi`) alone, so a unit's record is what the sweep
//! would have found at that direction.

use super::spec::Spec;
use crate::bsdf::{self, Bsdf};
use crate::check::bsdf::{
    BsdfConfig, IncidentOutcome, incident_sweep, mean_weight_p_value, test_bsdf_at,
};
use crate::stats::chi2::sidak;
use crate::study::chi2::catalog::glob;
use crate::study::{Error, SpecError};
use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// One model of the gate: a shipped model, or a planted bug with the check that must reject it.
pub struct Model {
    /// The model.
    pub bsdf: Box<dyn Bsdf>,
    /// Whether it is a planted bug.
    pub planted: bool,
    /// For a planted bug: what is wrong.
    pub defect: Option<String>,
    /// For a planted bug: the name of the check that must reject it
    /// ([`crate::check::bsdf::Check::name`]); `None` for a correct model.
    pub expected: Option<String>,
}

impl Model {
    /// Its name ([`Bsdf::name`]).
    pub fn name(&self) -> String {
        self.bsdf.name()
    }
    /// Its id: the name up to the first `(`.
    pub fn id(&self) -> String {
        let n = self.name();
        n.split('(').next().unwrap_or(&n).to_string()
    }
}

/// Every shipped model, then every planted bug with its expected check (the table of
/// [`crate::bsdf::planted::planted`]), in that fixed order.
pub fn all_models() -> Vec<Model> {
    let mut v: Vec<Model> = bsdf::shipped()
        .into_iter()
        .map(|b| Model {
            bsdf: b,
            planted: false,
            defect: None,
            expected: None,
        })
        .collect();
    v.extend(bsdf::planted::planted().into_iter().map(|p| Model {
        bsdf: p.bsdf,
        planted: true,
        defect: Some(p.defect.to_string()),
        expected: Some(p.check.to_string()),
    }));
    v
}

/// The models of [`all_models`] matching `patterns` (id or name, globs), planted ones only if
/// `planted`; possibly none.
pub fn matching(patterns: &[String], planted: bool) -> Vec<Model> {
    all_models()
        .into_iter()
        .filter(|m| planted || !m.planted)
        .filter(|m| {
            let (id, name) = (m.id(), m.name());
            patterns.iter().any(|p| glob(p, &id) || glob(p, &name))
        })
        .collect()
}

/// The models a spec picks: an error naming `models` when none matches.
pub fn select(spec: &Spec) -> Result<Vec<Model>, SpecError> {
    let m = matching(&spec.models, spec.planted);
    if m.is_empty() {
        let known: Vec<String> = all_models().iter().map(Model::id).collect();
        return Err(SpecError::field(
            "models",
            format!("{:?}", spec.models),
            "ids, names or globs matching at least one model",
        )
        .with_hint(format!("known ids: {}", known.join(", "))));
    }
    Ok(m)
}

/// Model `m`'s sweep under `spec`: [`incident_sweep`], without the directions from below
/// unless `spec.from_below`.
pub fn sweep(spec: &Spec, m: &Model) -> Vec<DVec3> {
    let mut s = incident_sweep(m.bsdf.lobes());
    if !spec.from_below {
        s.retain(|w| w.z > 0.0);
    }
    s
}

/// The observed and expected counts of a chi-square test (for the heat maps).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Hist {
    /// Cells along phi.
    pub nx: u32,
    /// Cells along z.
    pub ny: u32,
    /// Observed counts, row-major (rows from z = -1).
    pub observed: Vec<u64>,
    /// Expected counts.
    pub expected: Vec<f64>,
}

/// What the gate keeps of one (model, incident direction).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WiRecord {
    /// Polar angle of `wi`, degrees (above 90: from below).
    pub theta_deg: f64,
    /// The incident direction.
    pub wi: [f64; 3],
    /// Whether every check passed.
    pub passed: bool,
    /// The first failing check's name.
    pub check: Option<String>,
    /// The reason (or the summary of what passed).
    pub reason: String,
    /// Integral `A` of `pdf(wi, .)` over the sphere.
    pub pdf_integral: Option<f64>,
    /// Fraction of the checked samples that `sample` returned.
    pub returned_fraction: Option<f64>,
    /// p-value of the returned fraction against Binomial(checks, A) (two-sided, exact).
    pub p_fraction: Option<f64>,
    /// p-value of the chi-square test of the returned directions.
    pub p_chi2: Option<f64>,
    /// The chi-square statistic and its degrees of freedom.
    pub chi2: Option<(f64, u32)>,
    /// p-value of the furnace's mean weight against the albedo by the empirical Bernstein bound
    /// ([`crate::check::bsdf::mean_weight_p_value`]), with the check's tolerance taken off the
    /// difference first (so it rejects iff `p < alpha`).
    pub p_furnace: Option<f64>,
    /// The albedo `integral of eval |cos theta_o|` by exact cell integrals.
    pub albedo: Option<f64>,
    /// Mean weight of the checked samples.
    pub mean_weight: Option<f64>,
    /// Its standard error.
    pub standard_error: Option<f64>,
}

/// One unit's record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Unit {
    /// A gate unit: the record and, when the chi-square test ran, its histogram.
    Gate(Box<WiRecord>, Option<Hist>),
    /// A detection unit: whether the model was rejected, and by which check.
    Detect {
        /// Rejected at some direction of its sweep.
        rejected: bool,
        /// The first failing check.
        check: Option<String>,
    },
}

/// A unit's place: gate unit `(model, direction)` or detection unit `(planted model, rung,
/// seed)`, indices into the selected models.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Place {
    /// Model `m` at direction `k` of its sweep.
    Gate(usize, usize),
    /// Model `m` at rung `r`, seed offset `s`.
    Detect(usize, usize, u32),
}

/// Everything a run needs: the models, the per-test level, and the units in order.
pub struct Plan {
    /// The selected models.
    pub models: Vec<Model>,
    /// Sweeps, per model.
    pub sweeps: Vec<Vec<DVec3>>,
    /// Statistical tests over the correct models.
    pub tests: usize,
    /// Per-test level.
    pub alpha_per_test: f64,
    /// The units, in order.
    pub units: Vec<Place>,
}

impl Plan {
    /// The plan of `spec` with its models, each test at level `alpha_per_test` (a caller that
    /// splits a family rate over more tests sets it after counting [`Plan::tests`]).
    pub fn new(spec: &Spec, models: Vec<Model>, alpha_per_test: f64) -> Plan {
        let sweeps: Vec<Vec<DVec3>> = models.iter().map(|m| sweep(spec, m)).collect();
        let mut units = Vec::new();
        for (m, s) in sweeps.iter().enumerate() {
            units.extend((0..s.len()).map(|k| Place::Gate(m, k)));
        }
        if let Some(d) = &spec.detection {
            for m in (0..models.len()).filter(|&m| models[m].planted) {
                for r in 0..d.ladder.len() {
                    units.extend((0..d.seeds).map(|s| Place::Detect(m, r, s)));
                }
            }
        }
        // Planted bugs are not null hypotheses: the family-wise rate is over the correct models.
        let tests = models
            .iter()
            .zip(&sweeps)
            .filter(|(m, _)| !m.planted)
            .map(|(_, s)| 3 * s.len())
            .sum();
        Plan {
            tests,
            models,
            sweeps,
            alpha_per_test,
            units,
        }
    }

    /// The plan of a spec run on its own: its models, the family rate split over their tests.
    pub fn of(spec: &Spec) -> Result<Plan, SpecError> {
        spec.validate()?;
        let mut plan = Plan::new(spec, select(spec)?, 0.0);
        plan.alpha_per_test = sidak(spec.family_alpha, plan.tests.max(1));
        Ok(plan)
    }

    /// The adapter's settings for model `m` at `samples` and `checks`.
    fn config(&self, spec: &Spec, m: usize, samples: u64, checks: u64, seed: u64) -> BsdfConfig {
        let transmissive = self.models[m].bsdf.lobes().transmission;
        let a = self.alpha_per_test;
        BsdfConfig {
            samples: if transmissive {
                spec.transmission_samples.unwrap_or(samples).min(samples)
            } else {
                samples
            },
            checks,
            seed,
            resolution: if transmissive {
                spec.transmission_resolution
            } else {
                None
            },
            // Three tests per direction at level a each.
            family_alpha: 1.0 - (1.0 - a).powi(3),
            ..BsdfConfig::default()
        }
    }

    /// Run unit `u`.
    pub fn run_unit(&self, spec: &Spec, u: usize) -> Result<Unit, Error> {
        match self.units[u] {
            Place::Gate(m, k) => {
                let cfg = self.config(spec, m, spec.samples, spec.checks, spec.seed);
                let out = test_bsdf_at(self.models[m].bsdf.as_ref(), &[self.sweeps[m][k]], &cfg)
                    .map_err(|e| Error::Spec(SpecError::Invalid(format!("bsdf gate: {e}"))))?;
                let o = &out.incident[0];
                Ok(Unit::Gate(Box::new(record(o, &cfg, out.alpha)), hist(o)))
            }
            Place::Detect(m, r, s) => {
                let d = spec
                    .detection
                    .as_ref()
                    .expect("detection units need a ladder");
                let n = d.ladder[r];
                let cfg = self.config(spec, m, n, n, spec.seed + s as u64);
                // The sweep's directions in order, stopping at the first failure: the model's
                // verdict is its first failing direction's, as in `test_bsdf`.
                for wi in &self.sweeps[m] {
                    let out = test_bsdf_at(self.models[m].bsdf.as_ref(), &[*wi], &cfg)
                        .map_err(|e| Error::Spec(SpecError::Invalid(format!("bsdf gate: {e}"))))?;
                    if !out.passed {
                        return Ok(Unit::Detect {
                            rejected: true,
                            check: out.check.map(|c| c.name().to_string()),
                        });
                    }
                }
                Ok(Unit::Detect {
                    rejected: false,
                    check: None,
                })
            }
        }
    }

    /// Run the units `range` (in parallel; records in unit order).
    pub fn run_units(&self, spec: &Spec, range: Range<u64>) -> Result<Vec<Unit>, Error> {
        let r = range.start as usize..(range.end as usize).min(self.units.len());
        r.into_par_iter().map(|u| self.run_unit(spec, u)).collect()
    }
}

fn hist(o: &IncidentOutcome) -> Option<Hist> {
    let h = o.chi2.as_ref()?.histogram.as_ref()?;
    Some(Hist {
        nx: h.nx,
        ny: h.ny,
        observed: h.observed.clone(),
        expected: h.expected.clone(),
    })
}

fn record(o: &IncidentOutcome, cfg: &BsdfConfig, _alpha: f64) -> WiRecord {
    let f = o.furnace.as_ref();
    let p_fraction = match (o.returned_fraction, o.pdf_integral) {
        (Some(frac), Some(a)) => {
            let k = (frac * cfg.checks as f64).round() as u64;
            crate::stats::binomial_two_sided(k, cfg.checks, a.min(1.0))
        }
        _ => None,
    };
    let p_furnace = f.map(|f| {
        let tol = cfg.integral_tolerance.max(f.cubature_error);
        let excess = (f.mean_weight - f.cubature).abs() - tol;
        mean_weight_p_value(excess, f.standard_error, cfg.checks, f.weight_range)
    });
    let c = o.chi2.as_ref();
    WiRecord {
        theta_deg: o.theta_deg,
        wi: o.wi.to_array(),
        passed: o.passed,
        check: o.check.map(|c| c.name().to_string()),
        reason: o.reason.clone(),
        pdf_integral: o.pdf_integral,
        returned_fraction: o.returned_fraction,
        p_fraction,
        p_chi2: c.and_then(|c| c.p_value),
        chi2: c.and_then(|c| Some((c.statistic?, c.dof?))),
        p_furnace,
        albedo: f.map(|f| f.cubature),
        mean_weight: f.map(|f| f.mean_weight),
        standard_error: f.map(|f| f.standard_error),
    }
}
