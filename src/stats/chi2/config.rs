//! The settings of one chi-square test, their limits, and the default resolution per domain.

use crate::stats::domain::{Domain, DomainError};
use serde::Serialize;

/// Settings of one test.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Config {
    /// Number of samples N.
    pub samples: u64,
    /// Master seed; the test's stream is keyed by (seed, test name).
    pub seed: u64,
    /// Cells `[nx, ny]` (sphere: `[phi, z]`); `None` picks [`default_resolution`].
    pub resolution: Option<[u32; 2]>,
    /// Significance level of this one test (its false-alarm rate).
    pub alpha: f64,
    /// Cells whose expected count is below this are pooled.
    pub min_expected: f64,
    /// How many of the first samples have their density checked (NaN, negative, zero).
    pub pdf_checks: u64,
    /// How many of the first samples have their inverse round trip checked.
    pub inverse_checks: u64,
    /// Largest allowed `|u - inverse(sample(u))|` (max norm).
    pub inverse_tolerance: f64,
    /// Largest allowed `|integral of pdf - 1|`.
    pub integral_tolerance: f64,
    /// How many of the first points to keep for scatter plots.
    pub keep_points: usize,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            samples: 1_000_000,
            seed: 0,
            resolution: None,
            alpha: 0.01,
            min_expected: 5.0,
            pdf_checks: 4096,
            inverse_checks: 4096,
            inverse_tolerance: 1e-6,
            integral_tolerance: 1e-3,
            keep_points: 2000,
        }
    }
}

/// Default resolution: 64 cells on a line, 50 x 50 in the plane, 101 (phi) x 50 (z) on the sphere.
pub fn default_resolution(domain: &Domain) -> [u32; 2] {
    match domain {
        Domain::Line { .. } => [64, 1],
        Domain::Plane { .. } => [50, 50],
        Domain::Sphere => [101, 50],
    }
}

/// Most samples of one test (2^40).
pub const MAX_SAMPLES: u64 = 1 << 40;
/// Most samples whose density, inverse or position are checked or kept (`pdf_checks`,
/// `inverse_checks`, `keep_points`): 2^24, as they are held in memory.
pub const MAX_CHECKS: u64 = 1 << 24;

impl Config {
    /// Check the settings before anything is allocated: `samples` at most 2^40; `pdf_checks`,
    /// `inverse_checks` and `keep_points` at most 2^24; `alpha` in [0, 1]; `min_expected` and the
    /// tolerances not NaN or negative. (The resolution is checked with the domain.)
    pub fn validate(&self) -> Result<(), DomainError> {
        let bad = |msg: String| Err(DomainError::Config(msg));
        if self.samples > MAX_SAMPLES {
            return bad(format!(
                "samples = {} is above the limit of 2^40 = {MAX_SAMPLES}",
                self.samples
            ));
        }
        for (field, v) in [
            ("pdf_checks", self.pdf_checks),
            ("inverse_checks", self.inverse_checks),
            ("keep_points", self.keep_points as u64),
        ] {
            if v > MAX_CHECKS {
                return bad(format!(
                    "{field} = {v} is above the limit of 2^24 = {MAX_CHECKS}"
                ));
            }
        }
        if !(0.0..=1.0).contains(&self.alpha) {
            return bad(format!("alpha = {} must lie in [0, 1]", self.alpha));
        }
        for (field, v) in [
            ("min_expected", self.min_expected),
            ("inverse_tolerance", self.inverse_tolerance),
            ("integral_tolerance", self.integral_tolerance),
        ] {
            if !(v >= 0.0) {
                return bad(format!("{field} = {v} must be a number >= 0"));
            }
        }
        Ok(())
    }
}
