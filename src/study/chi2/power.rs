//! The power study's run: each selected planted bug over the ladder of sample counts, many seeds
//! at each, counting detections.

use super::PowerSpec;
use super::catalog::Case;
use super::select::{CaseError, select};
use crate::stats::chi2::Config;
use crate::study::Error;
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

/// Run the power study. A spec error, or a case whose test cannot be set up.
pub fn run_power(spec: &PowerSpec) -> Result<PowerResult, Error> {
    spec.validate()?;
    let cases: Vec<Case> = select(&spec.warps, true)?
        .into_iter()
        .filter(|c| c.planted)
        .collect();
    let mut out = Vec::new();
    for case in &cases {
        let points = spec
            .samples
            .iter()
            .map(|&n| power_point(spec, case, n))
            .collect::<Result<Vec<_>, _>>()
            .map_err(Error::other)?;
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

/// One bug at `n` samples over the spec's seeds.
fn power_point(spec: &PowerSpec, case: &Case, n: u64) -> Result<PowerPoint, CaseError> {
    // A rejection is encoded as `-p - 1` (negative) and decoded as `-x - 1`; the round trip
    // rounds tiny p-values, and the committed medians carry that rounding, so it stays.
    let mut p: Vec<f64> = (0..spec.seeds as u64)
        .into_par_iter()
        .map(|s| {
            let cfg = Config {
                samples: n,
                seed: spec.seed.wrapping_add(s),
                alpha: spec.alpha,
                keep_points: 0,
                // The power of the statistic itself: the pointwise Jacobian check, which finds
                // the lobe bugs at any N, would make every curve a step at the smallest N.
                jacobian_checks: 0,
                ..Config::default()
            };
            let o = case.run(&cfg).map_err(|e| CaseError::new(case, e))?;
            Ok(if o.accepted {
                o.p_value.unwrap_or(1.0)
            } else {
                -o.p_value.unwrap_or(0.0) - 1.0
            })
        })
        .collect::<Result<Vec<f64>, CaseError>>()?;
    let detections = p.iter().filter(|&&x| x < 0.0).count() as u32;
    let mut raw: Vec<f64> = p
        .iter_mut()
        .map(|x| if *x < 0.0 { -*x - 1.0 } else { *x })
        .collect();
    raw.sort_by(f64::total_cmp);
    Ok(PowerPoint {
        samples: n,
        detections,
        seeds: spec.seeds,
        median_p: raw[raw.len() / 2],
    })
}
