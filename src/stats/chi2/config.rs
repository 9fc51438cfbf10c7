//! The settings of one chi-square test, their limits, and the default resolution per domain.

use crate::stats::domain::{Domain, DomainError, UNIT_TOLERANCE};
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
    /// How many of the first samples of a map with an inverse have `pdf |det DT| = 1` checked
    /// (the pointwise Jacobian check).
    pub jacobian_checks: u64,
    /// Largest allowed `|u - inverse(sample(u))|` (max norm).
    pub inverse_tolerance: f64,
    /// The bias budget of the normalisation check: the largest `|integral of pdf - 1|` allowed
    /// whatever the cubature's error bound and the precision's floor (the check's tolerance is
    /// the largest of the three, see [`Config::effective_integral_tolerance`]). A density off by
    /// a factor `1 - eps` biases every estimator that divides by it by `eps`, while Pearson's
    /// statistic sees such a uniform scale only through about `N eps^2`: the check, not the
    /// statistic, must catch it. Default 1e-6.
    pub integral_tolerance: f64,
    /// How many of the first points to keep for scatter plots.
    pub keep_points: usize,
    /// Floating-point precision of the code under test; it sets floors under the tolerances
    /// (see [`Precision`]). Not serialised when it is the default, `f64`.
    #[serde(skip_serializing_if = "Precision::is_f64")]
    pub precision: Precision,
    /// Where the cells lie: the resolution rule's equal probabilities (the default) or equal
    /// areas. Not serialised when it is the default.
    #[serde(skip_serializing_if = "Cells::is_default")]
    pub cells: Cells,
}

/// Where a test's cells lie.
///
/// The default is the resolution rule: its cells depend only on the claimed density and the
/// declared support, never on the samples, and every test gets them the same way, a registered
/// warp, a planted bug or a user's code (no case has a grid of its own). Equal areas stay
/// available for comparison (`--cells equal_area`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Cells {
    /// Equal areas in parameter coordinates over the whole domain
    /// ([`crate::stats::domain::Grid::new`]), one resolution.
    EqualArea,
    /// The resolution rule ([`crate::stats::domain::Grid::equal_probability`]): equal probability
    /// along each axis under the claimed density, inside the support's box, tested at two
    /// resolutions (that grid and its coarse merge, see `coarse`) with Bonferroni over the two.
    #[default]
    EqualProbability,
}

impl Cells {
    /// Whether this is the default (for serde's `skip_serializing_if`).
    pub fn is_default(&self) -> bool {
        *self == Cells::default()
    }

    /// Parse `"equal_area"` or `"equal_probability"`.
    pub fn parse(s: &str) -> Option<Cells> {
        match s {
            "equal_area" => Some(Cells::EqualArea),
            "equal_probability" => Some(Cells::EqualProbability),
            _ => None,
        }
    }
}

/// The floating-point precision the code under test computes in. Correct code rounds, and a test
/// must not reject it for rounding alone: each tolerance the test applies is the larger of the
/// configured one and this precision's floor.
///
/// Floors for `f32` (machine epsilon 2^-23 = 1.2e-7): a normalised f32 direction's `|len^2 - 1|`
/// is a few ulps, so 1e-5 leaves a margin of ~50; an inverse round trip loses up to ~sqrt(eps) =
/// 3.5e-4 near a pole, where maps take square roots of `1 - z` (d sqrt(x) = dx / (2 sqrt(x))), so
/// 1e-3; a density summed over the cells in f32 arithmetic errs by ~1e-6, so the integral's
/// floor is 1e-5 (above the f64 bias budget of 1e-6). The cell integrals' cubature (relative
/// tolerance 1e-10) gets the floor 1e-5 too: an f32 density's values are noisy at ~1e-7 relative,
/// which no cubature can integrate to 1e-10. An expected count `E` off by 1e-5 relative is inside
/// a tenth of its Poisson noise only while `E <= 1e8`; cells beyond are refined further, to the
/// tolerance their count needs (see [`crate::stats::domain::count_tolerance`]). `f64` adds no
/// floor (its roundings are far below the defaults).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    /// Double precision (the default): the configured tolerances apply as they are.
    #[default]
    F64,
    /// Single precision (Mitsuba's vectorised variants, pbrt-v4's `Float`).
    F32,
}

impl Precision {
    /// Whether this is the default `f64` (for serde's `skip_serializing_if`).
    pub fn is_f64(&self) -> bool {
        *self == Precision::F64
    }

    /// Parse `"f64"` or `"f32"`.
    pub fn parse(s: &str) -> Option<Precision> {
        match s {
            "f64" => Some(Precision::F64),
            "f32" => Some(Precision::F32),
            _ => None,
        }
    }

    /// Floors under (unit length, inverse, integral) tolerances.
    fn floors(self) -> (f64, f64, f64) {
        match self {
            Precision::F64 => (0.0, 0.0, 0.0),
            Precision::F32 => (1e-5, 1e-3, 1e-5),
        }
    }

    /// Floor under the cell integrals' relative cubature tolerance (see the type's docs).
    fn cubature_floor(self) -> f64 {
        match self {
            Precision::F64 => 0.0,
            Precision::F32 => 1e-5,
        }
    }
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
            jacobian_checks: 2048,
            inverse_tolerance: 1e-6,
            integral_tolerance: 1e-6,
            keep_points: 2000,
            precision: Precision::F64,
            cells: Cells::default(),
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
/// `inverse_checks`, `jacobian_checks`, `keep_points`): 2^24, as they are held in memory.
pub const MAX_CHECKS: u64 = 1 << 24;

impl Config {
    /// Largest allowed `|len^2 - 1|` of a direction: [`UNIT_TOLERANCE`] or the precision's floor.
    pub fn unit_tolerance(&self) -> f64 {
        UNIT_TOLERANCE.max(self.precision.floors().0)
    }

    /// Largest allowed inverse round-trip error: `inverse_tolerance` or the precision's floor.
    pub fn effective_inverse_tolerance(&self) -> f64 {
        self.inverse_tolerance.max(self.precision.floors().1)
    }

    /// Largest allowed `|integral - 1|` when the cubature bounds the computed integral's error by
    /// `cubature_error` (see [`crate::stats::domain::CellIntegrals::error_bound`]): the largest of
    /// the bias budget `integral_tolerance`, the precision's floor ([`Config::integral_floor`])
    /// and that bound. A deviation within the bound may be the cubature's own; one within the
    /// floor, the rounding of correct code; anything beyond both and beyond the budget is the
    /// density's. (A bound that is not finite excuses nothing: it is ignored.)
    pub fn effective_integral_tolerance(&self, cubature_error: f64) -> f64 {
        let bound = if cubature_error.is_finite() {
            cubature_error
        } else {
            0.0
        };
        self.integral_tolerance
            .max(self.integral_floor())
            .max(bound)
    }

    /// The precision's floor under the integral tolerance (0 for f64, 1e-5 for f32).
    pub fn integral_floor(&self) -> f64 {
        self.precision.floors().2
    }

    /// Relative tolerance of the cell integrals' cubature: the default (1e-10) or the precision's
    /// floor.
    pub fn cubature_tolerance(&self) -> f64 {
        crate::stats::quadrature::Tolerance::default()
            .rel
            .max(self.precision.cubature_floor())
    }

    /// Check the settings before anything is allocated: `samples` at most 2^40; `pdf_checks`,
    /// `inverse_checks`, `jacobian_checks` and `keep_points` at most 2^24; `alpha` in [0, 1]; `min_expected` and the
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
            ("jacobian_checks", self.jacobian_checks),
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
