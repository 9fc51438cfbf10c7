//! The power study's run: each selected planted bug over the ladder of sample counts, many seeds
//! at each, counting detections.

use super::PowerSpec;
use super::catalog::Case;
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

/// The study's tests in one flat list: test `t` is bug `t / (L S)` at ladder step `(t / S) % L`
/// and seed `spec.seed + t % S` (`L` ladder steps, `S` seeds).
pub fn tests_total(spec: &PowerSpec) -> Result<u64, Error> {
    Ok(bugs(spec)?.len() as u64 * spec.samples.len() as u64 * spec.seeds as u64)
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
                alpha: spec.alpha,
                keep_points: 0,
                // The power of the statistic itself: the pointwise Jacobian check, which finds
                // the lobe bugs at any N, would make every curve a step at the smallest N.
                jacobian_checks: 0,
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
    }
}
