//! The lecture-figures spec (`kind = "lecture"`) and its checks.

use crate::study::SpecError;
use serde::{Deserialize, Serialize};

/// Spec of the lecture-figures experiment (`kind = "lecture"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// Master seed.
    #[serde(default)]
    pub seed: u64,
    /// Points per scatter panel.
    #[serde(default = "default_scatter")]
    pub scatter_points: usize,
    /// Samples behind every measured fraction and mean.
    #[serde(default = "default_samples")]
    pub samples: u64,
    /// Samples in the polar-map histogram (the lecture uses 100k).
    #[serde(default = "default_histogram_samples")]
    pub histogram_samples: u64,
    /// Histogram cells per axis over [-1, 1]^2.
    #[serde(default = "default_histogram_res")]
    pub histogram_res: u32,
    /// Significance level of the figure's chi-square tests.
    #[serde(default = "default_alpha")]
    pub alpha: f64,
}

fn default_scatter() -> usize {
    2000
}
fn default_samples() -> u64 {
    1_000_000
}
fn default_histogram_samples() -> u64 {
    100_000
}
fn default_histogram_res() -> u32 {
    50
}
fn default_alpha() -> f64 {
    0.01
}

impl Default for Spec {
    fn default() -> Self {
        Spec {
            seed: 0,
            scatter_points: default_scatter(),
            samples: default_samples(),
            histogram_samples: default_histogram_samples(),
            histogram_res: default_histogram_res(),
            alpha: default_alpha(),
        }
    }
}

/// Largest sample count a lecture spec may ask for (the figures are illustrations).
pub const MAX_SAMPLES: u64 = 1_000_000_000;

impl Spec {
    /// Check every field: `scatter_points` in 1..=10^6, `samples` and `histogram_samples` in
    /// 1000..=10^9, `histogram_res` in 2..=1024, `alpha` in (0, 1).
    pub fn validate(&self) -> Result<(), SpecError> {
        if self.scatter_points == 0 || self.scatter_points > 1_000_000 {
            return Err(SpecError::field(
                "scatter_points",
                self.scatter_points,
                "in 1..=1000000",
            ));
        }
        for (name, v) in [
            ("samples", self.samples),
            ("histogram_samples", self.histogram_samples),
        ] {
            if !(1000..=MAX_SAMPLES).contains(&v) {
                return Err(SpecError::field(name, v, "in 1000..=1000000000"));
            }
        }
        if !(2..=1024).contains(&self.histogram_res) {
            return Err(SpecError::field(
                "histogram_res",
                self.histogram_res,
                "in 2..=1024",
            ));
        }
        if !(self.alpha > 0.0 && self.alpha < 1.0) {
            return Err(SpecError::field("alpha", self.alpha, "in (0, 1)"));
        }
        Ok(())
    }
}
