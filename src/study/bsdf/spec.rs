//! The spec of the BSDF gate (`kind = "bsdf"`) and its checks.

use crate::study::SpecError;
use serde::{Deserialize, Serialize};

fn all() -> Vec<String> {
    vec!["*".into()]
}
fn yes() -> bool {
    true
}
fn default_samples() -> u64 {
    100_000
}
fn default_checks() -> u64 {
    10_000
}
fn default_alpha() -> f64 {
    0.01
}

/// The BSDF gate's spec: every matched model at its sweep of incident directions
/// ([`crate::check::bsdf::incident_sweep`]), through [`crate::check::bsdf::test_bsdf_at`].
///
/// False alarms: the gate runs `T = sum over correct models of 3 K_m` statistical tests (three
/// per direction: returned fraction, chi-square, furnace mean weight); each runs at the Sidak
/// level `1 - (1 - family_alpha)^(1 / T)`, so the whole gate wrongly rejects some correct model
/// with probability `family_alpha` (independent tests; at most that by Bonferroni otherwise).
/// Planted bugs run at the same per-test level (the gate's power as users see it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// Model ids, names or globs (`["*"]` = every shipped model and, with `planted`, every
    /// planted bug). An id is the name up to its first `(`, e.g. `rough_conductor`.
    #[serde(default = "all")]
    pub models: Vec<String>,
    /// Whether to include the planted BSDFs matched by `models`.
    #[serde(default = "yes")]
    pub planted: bool,
    /// Returned directions per incident direction in the chi-square test.
    #[serde(default = "default_samples")]
    pub samples: u64,
    /// Samples per incident direction through the pointwise checks, the returned-fraction test
    /// and the furnace's mean weight.
    #[serde(default = "default_checks")]
    pub checks: u64,
    /// Chi-square samples for models with transmission (default: `samples`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transmission_samples: Option<u64>,
    /// Chi-square cells `[phi, z]` for models with transmission (default: the sphere's 101 x 50).
    /// Their cost is the cubature of the cells the total-internal-reflection circle crosses,
    /// which grows with the number of cells, not with `samples`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transmission_resolution: Option<[u32; 2]>,
    /// Whether the sweep of a model with transmission includes its directions from below
    /// (180, 135 and 100 degrees). Each costs about 5x a direction from above, in the cubature
    /// of the cells the total-internal-reflection circle crosses.
    #[serde(default = "yes")]
    pub from_below: bool,
    /// Master seed.
    #[serde(default)]
    pub seed: u64,
    /// Family-wise false-alarm rate of the whole gate (see the type's docs).
    #[serde(default = "default_alpha")]
    pub family_alpha: f64,
    /// The detection study: each planted bug over a ladder of sizes at several seeds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub detection: Option<Detection>,
}

impl Default for Spec {
    fn default() -> Self {
        Spec {
            models: all(),
            planted: true,
            samples: default_samples(),
            checks: default_checks(),
            transmission_samples: None,
            transmission_resolution: None,
            from_below: true,
            seed: 0,
            family_alpha: default_alpha(),
            detection: None,
        }
    }
}

/// The detection study: each planted bug at every `N` of `ladder` (samples = checks = `N`) and
/// seeds `seed .. seed + seeds`; its detection N is the smallest `N` at which every seed rejects
/// it for its expected check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Detection {
    /// Sample counts, increasing.
    pub ladder: Vec<u64>,
    /// Seeds per rung.
    pub seeds: u32,
}

/// Most samples (or checks) per incident direction (2^32).
pub const MAX_SAMPLES: u64 = 1 << 32;
/// Most rungs of the detection ladder.
pub const MAX_LADDER: usize = 16;
/// Most seeds per rung of the detection study.
pub const MAX_SEEDS: u32 = 1000;

fn validate_resolution(r: Option<[u32; 2]>) -> Result<(), SpecError> {
    match r {
        Some([nx, ny]) if !(1..=4096).contains(&nx) || !(1..=4096).contains(&ny) => {
            Err(SpecError::field(
                "transmission_resolution",
                format!("[{nx}, {ny}]"),
                "two values in 1..=4096",
            ))
        }
        _ => Ok(()),
    }
}

impl Spec {
    /// Check what serde cannot: `samples` and `transmission_samples` in 1..=2^32, `checks` in
    /// 2..=2^32, `family_alpha` in (0, 1), `transmission_resolution` sides in 1..=4096, a
    /// non-empty `models`, and a detection ladder of 1..=16 increasing sizes in 2..=2^32 with
    /// 1..=1000 seeds.
    pub fn validate(&self) -> Result<(), SpecError> {
        if self.samples == 0 || self.samples > MAX_SAMPLES {
            return Err(SpecError::field("samples", self.samples, "in 1..=2^32"));
        }
        if let Some(t) = self.transmission_samples
            && (t == 0 || t > MAX_SAMPLES)
        {
            return Err(SpecError::field("transmission_samples", t, "in 1..=2^32"));
        }
        if self.checks < 2 || self.checks > MAX_SAMPLES {
            return Err(SpecError::field("checks", self.checks, "in 2..=2^32"));
        }
        if !(self.family_alpha > 0.0 && self.family_alpha < 1.0) {
            return Err(SpecError::field(
                "family_alpha",
                self.family_alpha,
                "in (0, 1)",
            ));
        }
        if self.models.is_empty() {
            return Err(SpecError::field(
                "models",
                "[]",
                "a non-empty list of ids or globs",
            ));
        }
        validate_resolution(self.transmission_resolution)?;
        if let Some(d) = &self.detection {
            if d.ladder.is_empty() || d.ladder.len() > MAX_LADDER {
                return Err(SpecError::field(
                    "detection.ladder",
                    format!("{:?}", d.ladder),
                    "1..=16 sample counts",
                ));
            }
            if d.ladder.iter().any(|&n| !(2..=MAX_SAMPLES).contains(&n))
                || d.ladder.windows(2).any(|w| w[0] >= w[1])
            {
                return Err(SpecError::field(
                    "detection.ladder",
                    format!("{:?}", d.ladder),
                    "increasing sample counts in 2..=2^32",
                ));
            }
            if d.seeds == 0 || d.seeds > MAX_SEEDS {
                return Err(SpecError::field("detection.seeds", d.seeds, "in 1..=1000"));
            }
        }
        Ok(())
    }
}
