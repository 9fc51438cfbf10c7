//! What a render run returns: the deterministic numbers that go to `result.json` ([`Outcome`])
//! and, skipped by serde, the images the writer encodes ([`Images`]).

use crate::render::film::{self, Image};
use serde::Serialize;

/// One (spp, error) point.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Point {
    /// Samples per pixel.
    pub spp: u32,
    /// RMSE against the reference (reference variance subtracted).
    pub rmse: f64,
    /// Standard error of `rmse` (over pixels; see [`film::ErrorStats`]).
    pub rmse_se: f64,
    /// Relative MSE (reference variance subtracted).
    pub rel_mse: f64,
    /// Standard error of `rel_mse`.
    pub rel_mse_se: f64,
}

/// The convergence curve of one (strategy, sampler).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Curve {
    /// Estimator label, e.g. `direct-light`.
    pub strategy: String,
    /// Sampler name.
    pub sampler: String,
    /// Points, spp ascending.
    pub points: Vec<Point>,
    /// Least-squares slope of ln RMSE on ln spp over spp >= `fit_from_spp`.
    pub slope: f64,
    /// Standard error of the slope (from the fit residuals).
    pub slope_se: f64,
    /// MSE at the largest spp relative to the independent sampler's with the same strategy
    /// (`None` for the independent sampler itself, or when the study has none).
    pub mse_ratio: Option<f64>,
    /// Grid image file (relative to the report directory).
    pub grid_image: String,
}

/// The Mitsuba agreement check of a render study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MitsubaCheck {
    /// Our estimator label.
    pub strategy: String,
    /// Our spp.
    pub spp: u32,
    /// The statistics ([`film::agreement`]: a = ours, b = Mitsuba, whose variance is ours
    /// scaled by the spp ratio; family-wise false-alarm rate `agreement.alpha`).
    pub agreement: film::Agreement,
    /// What disagrees (empty: they agree).
    pub failures: Vec<String>,
    /// Whether they agree.
    pub passed: bool,
}

/// The images of a run, for the writer (not part of `result.json`).
#[derive(Debug, Clone, PartialEq)]
pub struct Images {
    /// The reference image (as cached: f32 values).
    pub reference: Image,
    /// The grid image of each curve, in curve order.
    pub grid: Vec<Image>,
    /// The scene's file name, for plot titles.
    pub scene_name: String,
}

/// Result of the study (deterministic: no times, no paths outside the report).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outcome {
    /// Reference estimator label.
    pub reference_strategy: String,
    /// Reference spp.
    pub reference_spp: u32,
    /// Hash of the reference's inputs (hex).
    pub reference_hash: String,
    /// Mean of the reference image per channel.
    pub reference_mean: [f64; 3],
    /// One curve per (strategy, sampler).
    pub curves: Vec<Curve>,
    /// The image grid file.
    pub grid: String,
    /// Agreement with Mitsuba 3, when the spec asks for it.
    pub mitsuba: Option<MitsubaCheck>,
    /// The images the writer encodes.
    #[serde(skip)]
    pub images: Images,
}

impl Outcome {
    /// Whether every check of the study passed (today: the Mitsuba agreement, if asked for).
    pub fn passed(&self) -> bool {
        self.mitsuba.as_ref().is_none_or(|m| m.passed)
    }
}
