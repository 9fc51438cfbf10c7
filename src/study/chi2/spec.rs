//! The specs of the three chi-square kinds (gate suite, false alarm, power) and their checks.

use crate::stats::chi2::{Cells, Precision};
use crate::study::SpecError;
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
    /// Histogram resolution (absent: the domain's default), the same for every case.
    #[serde(default)]
    pub resolution: Option<[u32; 2]>,
    /// Precision of the code under test, `"f64"` (default) or `"f32"`: sets floors under the
    /// tolerances ([`Precision`]); written to the result only when not the default.
    #[serde(default, skip_serializing_if = "Precision::is_f64")]
    pub precision: Precision,
    /// Where the cells lie, `"equal_probability"` (default: the resolution rule, the same for
    /// every case: [`Cells`]) or `"equal_area"`; written to the result only when not the default.
    #[serde(default, skip_serializing_if = "Cells::is_default")]
    pub cells: Cells,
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
            precision: Precision::F64,
            cells: Cells::EqualProbability,
        }
    }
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
    /// Per-test level. Absent: the chi-square gate's own per-test level (`mcverify chi2` at its
    /// defaults, Sidak over every correct test of the registry), so the power measured is the
    /// gate's and follows the registry as it grows.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha: Option<f64>,
    /// Planted bugs to study.
    #[serde(default = "all")]
    pub warps: Vec<String>,
    /// Where the cells lie: `"equal_probability"` (the default: the resolution rule, the same for
    /// every case) or `"equal_area"`.
    #[serde(default, skip_serializing_if = "Cells::is_default")]
    pub cells: Cells,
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
            validate_common(n, self.alpha.unwrap_or(0.5))?;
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
