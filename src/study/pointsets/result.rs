//! The point-set study's result: what `result.json` holds (in this field order) plus the points
//! and spectra the plots need, which are not written to JSON.

use crate::sampler::SamplerSpec;
use crate::stats::nets::PairT;
use crate::stats::projection::PairDiscrepancy;
use crate::stats::spectrum::Spectrum;
use crate::stats::stratification::BoxCheck;
use serde::Serialize;

/// Mean and sample standard deviation of one discrepancy over replicates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MeanSd {
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (0 for one replicate).
    pub sd: f64,
}

/// Everything measured for one sampler's 2D sets.
#[derive(Debug, Clone, Serialize)]
pub struct SamplerResult {
    /// Identifier (file names).
    pub id: String,
    /// The spec that builds it.
    pub spec: SamplerSpec,
    /// Discrepancy per method name, over replicates.
    pub discrepancy: std::collections::BTreeMap<String, MeanSd>,
    /// Mean periodogram over `0 < |k| <= 8` (1 for independent points).
    pub low_frequency_power: f64,
    /// Largest periodogram value at `k != 0` and its frequency.
    pub peak_power: (f64, i32, i32),
    /// Radial average of the mean periodogram: (|k|, power).
    pub radial: Vec<(f64, f64)>,
    /// Mean periodogram (for the spectrum image; not written to JSON).
    #[serde(skip)]
    pub spectrum: Spectrum,
    /// The first points of replicate 0 (for the scatter plot; not written to JSON).
    #[serde(skip)]
    pub scatter: Vec<(f64, f64)>,
}

/// One row of the stratification table.
#[derive(Debug, Clone, Serialize)]
pub struct StratRow {
    /// Sampler id.
    pub sampler: String,
    /// Replicate.
    pub replicate: u32,
    /// Property name.
    pub property: String,
    /// Whether the construction guarantees it (a failure is then a bug); `false` rows are contrasts.
    pub guaranteed: bool,
    /// The box count.
    pub result: BoxCheck,
}

/// Discrepancy against `n` for one sampler.
#[derive(Debug, Clone, Serialize)]
pub struct ConvergenceRow {
    /// Sampler id.
    pub sampler: String,
    /// (n, mean discrepancy over replicates).
    pub points: Vec<(u64, f64)>,
    /// Least-squares slope of log discrepancy against log n.
    pub slope: f64,
}

/// Worst 2D projection of a d-dimensional set.
#[derive(Debug, Clone, Serialize)]
pub struct ProjectionResult {
    /// Sampler id.
    pub sampler: String,
    /// Dimensions.
    pub dims: usize,
    /// Points.
    pub n: usize,
    /// The worst pair.
    pub worst: PairDiscrepancy,
    /// Median over pairs.
    pub median: f64,
    /// Every pair in lexicographic order.
    pub pairs: Vec<PairDiscrepancy>,
    /// For `n = 2^m`: the pair with the largest t-value as a `(t, m, 2)`-net, by counting.
    pub t_worst: Option<PairT>,
    /// For Sobol: the same from the generator matrices (must equal `t_worst`'s t).
    pub t_worst_matrices: Option<PairT>,
    /// Points of the worst projection (for its scatter; not written to JSON).
    #[serde(skip)]
    pub worst_points: Vec<(f64, f64)>,
}

/// Net quality of one sampler's 2D sets (dims 0-1) at `n = 2^m`.
#[derive(Debug, Clone, Serialize)]
pub struct NetRow {
    /// Sampler id.
    pub sampler: String,
    /// `m`.
    pub m: u32,
    /// Points, `2^m`.
    pub n: u64,
    /// The t-value as a `(t, m, 2)`-net in base 2 by counting, per replicate (0 is optimal).
    pub t: Vec<u32>,
    /// For Sobol: the t-value from the generator matrices (scrambling keeps it).
    pub t_matrices: Option<u32>,
    /// The exact star discrepancy `D*_n` over replicates (for `n <= nets.star_max_n`).
    pub star_discrepancy: Option<MeanSd>,
}

/// One panel of a lecture figure.
#[derive(Debug, Clone, Serialize)]
pub struct LecturePanel {
    /// Title.
    pub label: String,
    /// Centered discrepancy (squared, SciPy `CD`) of the 2D set.
    pub cd: f64,
    /// L2-star discrepancy.
    pub l2_star: f64,
    /// Largest periodogram value at `0 < |k| <= 16` (lattice spikes; about 1-10 for random sets).
    pub peak_power: f64,
    /// The points (not written to JSON).
    #[serde(skip)]
    pub points: Vec<(f64, f64)>,
}

/// The lecture's figures with the numbers that make their point.
#[derive(Debug, Clone, Serialize)]
pub struct Lecture {
    /// Default RNG (independent) vs plain Halton(2, 3).
    pub rng_vs_halton23: Vec<LecturePanel>,
    /// Halton dimensions with bases 29 and 31: plain, offset, permuted, Owen.
    pub halton_high_pair: Vec<LecturePanel>,
    /// Bases of the pair.
    pub bases: [u32; 2],
    /// CD(plain) / CD(permuted) for the high pair: the size of the artefact.
    pub artefact_ratio: f64,
}

/// A pass/fail check of the study.
#[derive(Debug, Clone, Serialize)]
pub struct Gate {
    /// Name.
    pub name: String,
    /// Outcome.
    pub pass: bool,
    /// What was compared.
    pub detail: String,
}

/// The study's result.
#[derive(Debug, Clone, Serialize)]
pub struct PointsetsResult {
    /// Per sampler, in spec order.
    pub samplers: Vec<SamplerResult>,
    /// Stratification table.
    pub stratification: Vec<StratRow>,
    /// Discrepancy against n.
    pub convergence: Vec<ConvergenceRow>,
    /// Net quality (t-values, exact star discrepancy) at powers of two.
    pub nets: Vec<NetRow>,
    /// Worst projections.
    pub projections: Vec<ProjectionResult>,
    /// Lecture figures.
    pub lecture: Lecture,
    /// Gates.
    pub gates: Vec<Gate>,
}

impl PointsetsResult {
    /// All gates passed.
    pub fn passed(&self) -> bool {
        self.gates.iter().all(|g| g.pass)
    }
}
