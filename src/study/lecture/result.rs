//! What the lecture figures measure: the result structs, and a measured fraction with its exact
//! interval.

use glam::{DVec2, DVec3};
use serde::Serialize;

/// A measured probability with its exact 99 % interval, next to the value theory gives.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fraction {
    /// What is counted.
    pub what: String,
    /// Measured fraction.
    pub measured: f64,
    /// Clopper-Pearson 99 % interval.
    pub interval_99: [f64; 2],
    /// The theoretical value.
    pub expected: f64,
    /// Whether `expected` lies in the interval.
    pub consistent: bool,
}

/// `k` of `n` counted as `what`, against theory's `expected`.
pub(super) fn fraction(what: &str, k: u64, n: u64, expected: f64) -> Fraction {
    // Clopper-Pearson wants u32 counts. Unreachable below MAX_SAMPLES = 1e9 (4e9 / pi < 2^32);
    // above it, thinning both counts by s keeps the rate and widens the interval by ~sqrt(s).
    let (k32, n32) = if n <= u32::MAX as u64 {
        (k as u32, n as u32)
    } else {
        let s = n.div_ceil(u32::MAX as u64);
        ((k / s) as u32, (n / s) as u32)
    };
    let iv = crate::study::chi2::clopper_pearson(k32, n32, 0.01);
    Fraction {
        what: what.into(),
        measured: k as f64 / n as f64,
        interval_99: iv,
        expected,
        consistent: iv[0] <= expected && expected <= iv[1],
    }
}

/// One disk warp of the first figure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DiskPanel {
    /// Warp id.
    pub warp: String,
    /// Fraction of samples with `r < 1/2` (uniform: 1/4; naive polar: 1/2).
    pub inner_fraction: Fraction,
    /// Scatter points (not written to JSON).
    #[serde(skip)]
    pub points: Vec<DVec2>,
}

/// The polar-map histogram figure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PolarHistogram {
    /// Samples.
    pub samples: u64,
    /// Cells per axis over [-1, 1]^2.
    pub res: u32,
    /// Chi-square p-value of the samples against the Jacobian density `1/(2 pi r)`.
    pub p_value_jacobian: Option<f64>,
    /// Whether that test accepted (it should).
    pub accepted_jacobian: bool,
    /// Chi-square p-value of the same map against the uniform claim `1/pi`.
    pub p_value_uniform_claim: Option<f64>,
    /// Whether that test rejected (it should).
    pub rejected_uniform_claim: bool,
    /// Observed density per cell (count / (N area)), row-major, row 0 at `y = -1`.
    #[serde(skip)]
    pub observed_density: Vec<f64>,
    /// Jacobian density averaged over each cell (expected count / (N area)).
    #[serde(skip)]
    pub expected_density: Vec<f64>,
}

/// Rejection sampling from the square.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Rejection {
    /// Accepted samples.
    pub accepted: u64,
    /// Candidate points drawn (two uniforms each).
    pub candidates: u64,
    /// Acceptance rate against pi/4. The interval is Clopper-Pearson for `accepted` successes
    /// in `candidates` trials; the trial count is itself random (sampling stops at a fixed
    /// number of successes), so the interval is approximate, and very close at these counts.
    pub acceptance: Fraction,
    /// Uniforms consumed per accepted sample (theory 8/pi = 2.546).
    pub uniforms_per_sample: f64,
}

/// One hemisphere warp of the last figure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HemispherePanel {
    /// Warp id.
    pub warp: String,
    /// Mean of `cos theta` (uniform 1/2, cosine 2/3) and its standard error.
    pub mean_cos: [f64; 2],
    /// Theoretical mean of `cos theta`.
    pub mean_cos_expected: f64,
    /// Fraction with `cos theta > 1/2` (uniform 1/2, cosine 3/4).
    pub steep_fraction: Fraction,
    /// Directions (not written to JSON).
    #[serde(skip)]
    pub points: Vec<DVec3>,
}

/// Everything the lecture figures show.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LectureResult {
    /// Naive polar, sqrt polar, concentric.
    pub disks: Vec<DiskPanel>,
    /// Naive polar samples against the Jacobian density.
    pub polar_histogram: PolarHistogram,
    /// Rejection from the square.
    pub rejection: Rejection,
    /// Uniform and cosine-weighted hemisphere.
    pub hemispheres: Vec<HemispherePanel>,
    /// Whether every number agrees with theory (and the two chi-square tests went the right way).
    pub passed: bool,
    /// What did not agree.
    pub failures: Vec<String>,
}
