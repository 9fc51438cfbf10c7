//! The power study's run: each selected planted bug over the ladder of sample counts, many seeds
//! at each, counting detections.

use super::PowerSpec;
use super::catalog::Case;
use super::measures::clopper_pearson;
use super::select::{CaseError, select};
use crate::stats::chi2::Config;
use crate::study::Error;
use crate::study::shard::MergeError;
use rayon::prelude::*;
use serde::Serialize;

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
    /// One-sided 95 % Clopper-Pearson lower bound on the power ([`POWER_CONFIDENCE`]).
    pub power_lower: f64,
}

/// Confidence of the lower bound on each point's power: 95 %, one-sided (the lower end of the
/// two-sided 90 % Clopper-Pearson interval). With every seed rejecting, the bound is `0.05^(1/S)`:
/// it reaches [`GATE_POWER`] only from S = 299 seeds on.
pub const POWER_CONFIDENCE: f64 = 0.95;

/// The power a bug's gate N must have by that lower bound.
pub const GATE_POWER: f64 = 0.99;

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
    /// Smallest N of the ladder at which the power's lower bound is at least [`GATE_POWER`]: the N
    /// at which a gate may test this bug and be sure (to that confidence) to reject it whatever
    /// the stream. None when no rung reaches it (always so with fewer than 299 seeds).
    pub gate_at: Option<u64>,
    /// For a subtle bug: the N the gate tests it with ([`crate::warp::planted::gate_samples`]).
    pub gate_samples: Option<u64>,
}

impl PowerCase {
    /// Why the gate's N for this bug is not backed by this study's measurement, if it is not: the
    /// study has the seeds to bound the power (at least [`GATE_SEEDS`]) and no rung up to the
    /// gate's N reaches [`GATE_POWER`]. None when the bug has no gate N, or the study cannot tell.
    pub fn gate_shortfall(&self) -> Option<String> {
        let declared = self.gate_samples?;
        let seeds = self.points.first()?.seeds;
        if seeds < GATE_SEEDS || self.points.iter().all(|p| p.samples > declared) {
            return None;
        }
        match self.gate_at {
            Some(n) if n <= declared => None,
            _ => Some(format!(
                "{}: the gate tests it at N = {declared}, but its power there is not shown to be >= {GATE_POWER} (gate at {})",
                self.name,
                self.gate_at.map_or("> ladder".into(), |n| n.to_string())
            )),
        }
    }
}

/// Fewest seeds whose Clopper-Pearson bound can reach [`GATE_POWER`] (`0.05^(1/299) >= 0.99`).
pub const GATE_SEEDS: u32 = 299;

/// Result of the power study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PowerResult {
    /// Per-test level.
    pub alpha: f64,
    /// Per bug.
    pub cases: Vec<PowerCase>,
}

/// The study's tests in one flat list: test `t` is bug `t / (L S)` at ladder step `(t / S) % L`
/// and seed `spec.seed + t % S` (`L` ladder steps, `S` seeds).
pub fn tests_total(spec: &PowerSpec) -> Result<u64, Error> {
    Ok(bugs(spec)?.len() as u64 * spec.samples.len() as u64 * spec.seeds as u64)
}

/// The study's per-test level: the spec's, or the gate's own (see [`PowerSpec::alpha`]).
pub fn level(spec: &PowerSpec) -> Result<f64, Error> {
    match spec.alpha {
        Some(a) => Ok(a),
        None => Ok(super::suite::alpha_per_test(&super::Spec::default())?),
    }
}

fn bugs(spec: &PowerSpec) -> Result<Vec<Case>, Error> {
    Ok(select(&spec.warps, true)?
        .into_iter()
        .filter(|c| c.planted)
        .collect())
}

/// The tests `range` of the flat list (see [`tests_total`]): each one's p-value, negative for a
/// rejection (encoded as `-p - 1`).
pub fn run_tests(spec: &PowerSpec, range: std::ops::Range<u64>) -> Result<Vec<f64>, Error> {
    spec.validate()?;
    let alpha = level(spec)?;
    let cases = bugs(spec)?;
    let (steps, seeds) = (spec.samples.len() as u64, spec.seeds as u64);
    range
        .into_par_iter()
        .map(|t| {
            let case = &cases[(t / (steps * seeds)) as usize];
            let n = spec.samples[((t / seeds) % steps) as usize];
            let cfg = Config {
                samples: n,
                seed: spec.seed.wrapping_add(t % seeds),
                alpha,
                keep_points: 0,
                // The power of the statistic itself: the pointwise Jacobian check, which finds
                // the lobe bugs at any N, would make every curve a step at the smallest N.
                jacobian_checks: 0,
                cells: spec.cells,
                ..Config::default()
            };
            let o = case.run(&cfg).map_err(|e| CaseError::new(case, e))?;
            // A rejection is encoded as `-p - 1` (negative) and decoded as `-x - 1`; the round
            // trip rounds tiny p-values, and the committed medians carry that rounding, so it
            // stays.
            Ok(if o.accepted {
                o.p_value.unwrap_or(1.0)
            } else {
                -o.p_value.unwrap_or(0.0) - 1.0
            })
        })
        .collect::<Result<Vec<f64>, CaseError>>()
        .map_err(Error::other)
}

/// Run the power study. A spec error, or a case whose test cannot be set up.
pub fn run_power(spec: &PowerSpec) -> Result<PowerResult, Error> {
    let tests = run_tests(spec, 0..tests_total(spec)?)?;
    assemble(spec, &tests)
}

/// The study's result from every test's encoded p-value, in the flat list's order.
pub fn assemble(spec: &PowerSpec, tests: &[f64]) -> Result<PowerResult, Error> {
    let cases = bugs(spec)?;
    let seeds = spec.seeds as usize;
    if tests.len() != cases.len() * spec.samples.len() * seeds {
        return Err(Error::other(MergeError(format!(
            "the power study has {} tests, the records hold {}",
            cases.len() * spec.samples.len() * seeds,
            tests.len()
        ))));
    }
    let mut out = Vec::new();
    let mut at = tests.chunks_exact(seeds);
    for case in &cases {
        let points: Vec<PowerPoint> = spec
            .samples
            .iter()
            .map(|&n| power_point(spec, n, at.next().expect("counted above")))
            .collect();
        let certain_at = points
            .iter()
            .find(|p| p.detections == p.seeds)
            .map(|p| p.samples);
        let gate_at = points
            .iter()
            .find(|p| p.power_lower >= GATE_POWER)
            .map(|p| p.samples);
        out.push(PowerCase {
            name: case.name.clone(),
            defect: case.defect.unwrap_or("").to_string(),
            points,
            certain_at,
            gate_at,
            gate_samples: case.gate_samples,
        });
    }
    Ok(PowerResult {
        alpha: level(spec)?,
        cases: out,
    })
}

/// One bug at `n` samples from its seeds' encoded p-values.
fn power_point(spec: &PowerSpec, n: u64, p: &[f64]) -> PowerPoint {
    let detections = p.iter().filter(|&&x| x < 0.0).count() as u32;
    let mut raw: Vec<f64> = p
        .iter()
        .map(|&x| if x < 0.0 { -x - 1.0 } else { x })
        .collect();
    raw.sort_by(f64::total_cmp);
    PowerPoint {
        samples: n,
        detections,
        seeds: spec.seeds,
        median_p: raw[raw.len() / 2],
        power_lower: clopper_pearson(detections, spec.seeds, 2.0 * (1.0 - POWER_CONFIDENCE))[0],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(samples: u64, detections: u32, seeds: u32) -> PowerPoint {
        PowerPoint {
            samples,
            detections,
            seeds,
            median_p: 0.0,
            power_lower: clopper_pearson(detections, seeds, 2.0 * (1.0 - POWER_CONFIDENCE))[0],
        }
    }

    fn case(points: Vec<PowerPoint>, gate_samples: Option<u64>) -> PowerCase {
        let gate_at = points
            .iter()
            .find(|p| p.power_lower >= GATE_POWER)
            .map(|p| p.samples);
        PowerCase {
            name: "planted_x".into(),
            defect: String::new(),
            certain_at: None,
            gate_at,
            gate_samples,
            points,
        }
    }

    /// `0.05^(1/S) >= 0.99` exactly from S = 299 on: fewer seeds cannot back a gate N, and one
    /// miss in 300 cannot either.
    #[test]
    fn the_lower_bound_reaches_0_99_only_from_299_clean_seeds() {
        assert!(point(1, 299, 299).power_lower >= GATE_POWER);
        assert!(point(1, 298, 298).power_lower < GATE_POWER);
        assert!(point(1, 299, 300).power_lower < GATE_POWER);
        assert!((point(1, 300, 300).power_lower - 0.05f64.powf(1.0 / 300.0)).abs() < 1e-9);
    }

    /// A declared gate N is flagged when the study has the seeds and its rungs up to that N do not
    /// reach the power; not flagged when backed, when the study is too small to tell, or when the
    /// ladder starts above it.
    #[test]
    fn a_gate_n_without_measured_power_is_flagged() {
        let ladder = |k: u32, s: u32| vec![point(1000, 0, s), point(10000, k, s)];
        assert!(
            case(ladder(300, 300), Some(10000))
                .gate_shortfall()
                .is_none()
        );
        let short = case(ladder(297, 300), Some(10000))
            .gate_shortfall()
            .unwrap();
        assert!(
            short.contains("N = 10000") && short.contains("> ladder"),
            "{short}"
        );
        assert!(
            case(ladder(300, 300), Some(1000))
                .gate_shortfall()
                .is_some()
        );
        assert!(case(ladder(20, 20), Some(10000)).gate_shortfall().is_none());
        assert!(case(ladder(0, 300), Some(100)).gate_shortfall().is_none());
        assert!(case(ladder(0, 300), None).gate_shortfall().is_none());
    }
}
