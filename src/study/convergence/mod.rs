//! Variance and convergence studies: error versus N for every sampler on integrands with known
//! answers, fitted rates with bootstrap intervals, bias checks, the exact check of the harness, and
//! the convergence gate.
//!
//! For each sampler x integrand x N, `replicates` independent randomisations (replicate r of a
//! point set = the sampler's "pixel" (r, 0)) each give one estimate `(1/N) sum f(x_i)`; from the
//! errors `e_r` against the closed-form integral come the RMSE, the mean error with its standard
//! error (bias check), the variance and the ratio of the independent sampler's MSE to this one's.

use super::SpecError;
use crate::estimate::integrands::{
    DiskEstimator, Hemisphere, HemisphereSampling, HighDim, SQUARE, Smoothness, Square,
    SquareInstance,
};
use crate::sampler::{Sampler, SamplerKind, SamplerSpec, square_strata};
use crate::stats::chi2::{chi2_sf, sidak};
use crate::stats::fit::{bootstrap_slope, fit_power_law, rms};
use glam::{DVec2, UVec2};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// An integrand of a study: a function of a point of [0, 1)^d with a known integral. Estimators
/// through a warp (`f(T(u)) / p(T(u))`) are integrands of `u` like any other.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "family")]
pub enum Integrand {
    /// Over the unit square.
    Square {
        /// Which one.
        f: Square,
    },
    /// The lecture's disk integral through a disk warp.
    Disk {
        /// Which estimator.
        estimator: DiskEstimator,
    },
    /// A hemisphere integral with uniform or cosine-weighted directions.
    Hemisphere {
        /// Which integrand.
        f: Hemisphere,
        /// Direction sampling.
        sampling: HemisphereSampling,
    },
    /// A smooth integrand in 6-8 dimensions.
    HighDim {
        /// Which one.
        f: HighDim,
    },
}

/// One replicate's instance of an integrand (families draw their parameters per replicate).
#[derive(Debug, Clone, Copy)]
enum Instance {
    Square(SquareInstance),
    Disk(DiskEstimator),
    Hemisphere(Hemisphere, HemisphereSampling),
    HighDim(HighDim),
}

impl Instance {
    #[inline]
    fn eval(&self, x: &[f64]) -> f64 {
        match self {
            Instance::Square(s) => s.eval(DVec2::new(x[0], x[1])),
            Instance::Disk(e) => e.eval(DVec2::new(x[0], x[1])),
            Instance::Hemisphere(h, s) => h.estimate(*s, DVec2::new(x[0], x[1])),
            Instance::HighDim(h) => h.eval(x),
        }
    }

    fn integral(&self) -> f64 {
        match self {
            Instance::Square(s) => s.integral(),
            Instance::Disk(_) => crate::estimate::integrands::disk_integral(),
            Instance::Hemisphere(h, _) => h.integral(),
            Instance::HighDim(h) => h.integral(),
        }
    }
}

impl Integrand {
    /// Id used in specs and reports, e.g. `gaussian`, `disk/concentric`, `hemisphere/cos_over_pi/cosine`.
    pub fn id(&self) -> String {
        match self {
            Integrand::Square { f } => f.id().to_string(),
            Integrand::Disk { estimator } => format!("disk/{}", estimator.id()),
            Integrand::Hemisphere { f, sampling } => format!(
                "hemisphere/{}/{}",
                f.id(),
                match sampling {
                    HemisphereSampling::Uniform => "uniform",
                    HemisphereSampling::Cosine => "cosine",
                }
            ),
            Integrand::HighDim { f } => f.id().to_string(),
        }
    }

    /// True for the estimator that is wrong on purpose (naive polar samples weighted as uniform):
    /// the study must detect its bias.
    pub fn biased_by_design(&self) -> bool {
        matches!(
            self,
            Integrand::Disk {
                estimator: DiskEstimator::NaivePolarClaimedUniform
            }
        )
    }

    /// True for the lecture's warped estimators (disk and hemisphere), whose structure as functions
    /// of the sample point (often one coordinate only) sets rates no 2D table predicts; only the
    /// independent sampler's N^-1/2 is held for them.
    pub fn structured(&self) -> bool {
        matches!(self, Integrand::Disk { .. } | Integrand::Hemisphere { .. })
    }

    /// Dimensions of the point set it needs.
    pub fn dims(&self) -> usize {
        match self {
            Integrand::HighDim { f } => f.dims(),
            _ => 2,
        }
    }

    /// Smooth or discontinuous as a function of the sample point (this sets the expected rates).
    pub fn smoothness(&self) -> Smoothness {
        match self {
            Integrand::Square { f } => f.smoothness(),
            Integrand::Disk { estimator } => match estimator {
                DiskEstimator::SquareRejection => Smoothness::Discontinuous,
                _ => Smoothness::Smooth,
            },
            Integrand::Hemisphere { f, .. } => match f {
                Hemisphere::OccludedCosine { .. } => Smoothness::Discontinuous,
                _ => Smoothness::Smooth,
            },
            Integrand::HighDim { .. } => Smoothness::Smooth,
        }
    }

    fn instance(&self, seed: u64, replicate: u64) -> Instance {
        match *self {
            Integrand::Square { f } => Instance::Square(f.instance(seed, replicate)),
            Integrand::Disk { estimator } => Instance::Disk(estimator),
            Integrand::Hemisphere { f, sampling } => Instance::Hemisphere(f, sampling),
            Integrand::HighDim { f } => Instance::HighDim(f),
        }
    }

    /// Parse an id (see [`Integrand::id`]); the hemisphere ids accept `cos_over_pi`, `cos^N` and
    /// `occluded_cosine` (occluder half-angle 0.6 rad).
    pub fn parse(id: &str) -> Option<Integrand> {
        if let Some(f) = SQUARE.iter().find(|s| s.id() == id) {
            return Some(Integrand::Square { f: *f });
        }
        if let Some(e) = id.strip_prefix("disk/") {
            return crate::estimate::integrands::DISK
                .iter()
                .find(|d| d.id() == e)
                .map(|d| Integrand::Disk { estimator: *d });
        }
        if let Some(rest) = id.strip_prefix("hemisphere/") {
            let (name, sampling) = rest.rsplit_once('/')?;
            let sampling = match sampling {
                "uniform" => HemisphereSampling::Uniform,
                "cosine" => HemisphereSampling::Cosine,
                _ => return None,
            };
            let f = match name {
                "cos_over_pi" => Hemisphere::CosineOverPi,
                "occluded_cosine" => Hemisphere::OccludedCosine {
                    theta_occluder: 0.6,
                },
                n => Hemisphere::CosinePower {
                    n: n.strip_prefix("cos^")?.parse().ok()?,
                },
            };
            return Some(Integrand::Hemisphere { f, sampling });
        }
        [HighDim::Exponential6, HighDim::Oscillatory8]
            .into_iter()
            .find(|h| h.id() == id)
            .map(|f| Integrand::HighDim { f })
    }
}

/// Every known integrand id, for error messages.
pub fn integrand_ids() -> Vec<String> {
    let mut v: Vec<String> = SQUARE.iter().map(|s| s.id().to_string()).collect();
    v.extend(
        crate::estimate::integrands::DISK
            .iter()
            .map(|d| format!("disk/{}", d.id())),
    );
    for f in ["cos_over_pi", "cos^N", "occluded_cosine"] {
        for s in ["uniform", "cosine"] {
            v.push(format!("hemisphere/{f}/{s}"));
        }
    }
    v.push(HighDim::Exponential6.id().into());
    v.push(HighDim::Oscillatory8.id().into());
    v
}

fn default_samplers() -> Vec<SamplerSpec> {
    let s = |sampler: &str, randomize: Option<&str>| SamplerSpec {
        sampler: sampler.into(),
        randomize: randomize.map(str::to_string),
        strata: None,
    };
    vec![
        s("independent", None),
        s("stratified", None),
        s("lhs", None),
        s("cmj", None),
        s("halton", Some("permute")),
        s("halton", Some("owen")),
        s("sobol", Some("xor")),
        s("sobol", Some("owen")),
    ]
}

fn default_integrands() -> Vec<String> {
    SQUARE.iter().map(|s| s.id().to_string()).collect()
}

/// The default ladder: powers of 4 and 1.5 x powers of 4 from 4 to 2^16 (15 values; the
/// non-powers of two show how sequences behave between their nets; every N factors into nearly
/// square strata).
pub fn default_ladder() -> Vec<u64> {
    let mut v = Vec::new();
    let mut p = 4u64;
    while p <= 65536 {
        v.push(p);
        if p * 3 / 2 < 65536 {
            v.push(p * 3 / 2);
        }
        p *= 4;
    }
    v
}

fn default_replicates() -> u32 {
    256
}
fn default_fit_min() -> u64 {
    256
}
fn default_bootstrap() -> u32 {
    200
}

/// Spec of a convergence study (`kind = "convergence"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// Samplers (with their randomisation); stratified/grid/CMJ strata are chosen per N as the most
    /// nearly square factorisation unless given.
    #[serde(default = "default_samplers")]
    pub samplers: Vec<SamplerSpec>,
    /// Integrand ids (see [`integrand_ids`]).
    #[serde(default = "default_integrands")]
    pub integrands: Vec<String>,
    /// The ladder of sample counts.
    #[serde(default = "default_ladder")]
    pub n: Vec<u64>,
    /// Independent randomisations per (sampler, integrand, N).
    #[serde(default = "default_replicates")]
    pub replicates: u32,
    /// Master seed.
    #[serde(default)]
    pub seed: u64,
    /// Fits use the ladder's N >= this (the asymptotic part).
    #[serde(default = "default_fit_min")]
    pub fit_min_n: u64,
    /// Bootstrap resamples for the slope intervals.
    #[serde(default = "default_bootstrap")]
    pub bootstrap: u32,
}

impl Default for Spec {
    fn default() -> Self {
        Spec {
            samplers: default_samplers(),
            integrands: default_integrands(),
            n: default_ladder(),
            replicates: default_replicates(),
            seed: 0,
            fit_min_n: default_fit_min(),
            bootstrap: default_bootstrap(),
        }
    }
}

impl Spec {
    /// The CI-scale gate: every default sampler on one smooth and one discontinuous integrand,
    /// 64 replicates, N from 16 to 16384.
    pub fn gate() -> Spec {
        Spec {
            integrands: vec!["gaussian".into(), "quarter_disk".into()],
            n: vec![16, 64, 256, 1024, 4096, 16384],
            replicates: 96,
            fit_min_n: 64,
            bootstrap: 100,
            ..Spec::default()
        }
    }
}

/// The theoretical RMSE slope of a sampler on an integrand of the given smoothness, and the band
/// the gate holds measured slopes to; `None` where theory gives no reliable rate.
///
/// In 2D (N points, h = N^-1/2 the stratum size):
/// - independent, Latin hypercube: N^-1/2 (LHS only removes the additive part of the variance);
/// - jittered: N^-3/4 on discontinuities (sqrt(N) strata are cut, each contributing O(h^2 / N)...
///   summed: O(N^-3/2) variance), N^-1 on smooth integrands (O(h^2) variance per stratum);
/// - Kensler's *correlated* multi-jittering: N^-3/4 on smooth and discontinuous integrands alike,
///   since one sub-cell permutation per column makes a smooth integrand's linear error terms add
///   coherently along each of the sqrt(N) columns (uncorrelated multi-jittering would reach N^-1);
/// - permuted/Owen Halton and XOR-scrambled Sobol: N^-3/4 on discontinuities, about N^-1 on smooth
///   integrands (log factors aside); Owen-scrambled Sobol: N^-3/2 on smooth integrands (Owen 1997;
///   MSE slope about -3), N^-3/4 on discontinuities;
/// - an axis-aligned step is a 1D problem for every sampler that stratifies each coordinate to
///   1/N (LHS, CMJ, Halton, Sobol): N^-1; jittered still sees sqrt(N) cut strata: N^-3/4;
/// - the diagonal step y < x lines up with the digit structure of digital nets, and an XOR digital
///   shift gives no reliable rate there (measured erratic), so it is reported but not held.
///
/// In 6-8 dimensions only independent-like samplers have a certain rate at these N; QMC must beat
/// N^-0.7.
pub fn expected_slope(
    sampler: &SamplerKind,
    smooth: Smoothness,
    dims: usize,
) -> Option<(f64, [f64; 2])> {
    use crate::sampler::{HaltonRandomize as H, SobolRandomize as S};
    use Smoothness::*;
    if dims > 2 {
        // Owen-scrambled nets are never asymptotically worse than plain Monte Carlo (variance at
        // most a constant times sigma^2 / N, Owen 1997) and approach N^-1 or better on smooth
        // integrands; Halton's and XOR-Sobol's (log N)^d factors leave no certain rate at these N
        // (measured: permuted Halton -0.64 on the 8D oscillatory integrand up to N = 16384).
        return match sampler {
            SamplerKind::Independent | SamplerKind::Lhs => Some((-0.5, [-0.62, -0.38])),
            SamplerKind::Sobol { randomize: S::Owen } => Some((-1.0, [-1.6, -0.7])),
            _ => None,
        };
    }
    let qmc = matches!(
        sampler,
        SamplerKind::Halton {
            randomize: H::Permute | H::Owen | H::Offset
        } | SamplerKind::Sobol {
            randomize: S::Xor | S::Owen
        }
    );
    let e = match (sampler, smooth) {
        (SamplerKind::Independent, _) => -0.5,
        (SamplerKind::Lhs, AxisAlignedStep) => -1.0,
        (SamplerKind::Lhs, _) => -0.5,
        (SamplerKind::Stratified { .. }, Smooth) => -1.0,
        (SamplerKind::Stratified { .. }, _) => -0.75,
        (SamplerKind::Cmj { .. }, AxisAlignedStep) => -1.0,
        (SamplerKind::Cmj { .. }, _) => -0.75,
        (SamplerKind::Sobol { randomize: S::Xor }, DiagonalStep) => return None,
        (SamplerKind::Sobol { randomize: S::Owen }, Smooth) => -1.5,
        (_, AxisAlignedStep) if qmc => -1.0,
        (_, Smooth) if qmc => -1.0,
        (_, _) if qmc => -0.75,
        _ => return None,
    };
    // Bands: +-0.1 around -0.5 (that rate is exact), +-0.15 around the other rates (which carry
    // log factors and pre-asymptotic terms at these N); Owen-Sobol on smooth integrands is held
    // to [-1.7, -1.3] (flatter than -1.3 means the scrambling is not nested).
    let band = if e == -0.5 {
        [-0.6, -0.4]
    } else if e == -1.5 {
        [-1.7, -1.3]
    } else {
        [e - 0.15, e + 0.15]
    };
    Some((e, band))
}

/// One (sampler, integrand, N) cell of the study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Record {
    /// Sampler id.
    pub sampler: String,
    /// Integrand id.
    pub integrand: String,
    /// Samples per estimate.
    pub n: u64,
    /// Root mean square error over the replicates.
    pub rmse: f64,
    /// Mean error (bias estimate).
    pub mean_error: f64,
    /// Standard error of the mean error.
    pub stderr: f64,
    /// Variance of the estimates (unbiased).
    pub variance: f64,
    /// MSE of the independent sampler at this N divided by this sampler's MSE (variance reduction
    /// factor), when the independent sampler is in the study.
    pub mse_ratio_to_independent: Option<f64>,
}

/// A fitted series: one sampler on one integrand.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Series {
    /// Sampler id.
    pub sampler: String,
    /// Integrand id.
    pub integrand: String,
    /// Fitted RMSE slope (log-log least squares over N >= fit_min_n; powers of two only for Sobol).
    pub slope: Option<f64>,
    /// 99 % bootstrap interval of the slope.
    pub slope_interval: Option<[f64; 2]>,
    /// Theoretical slope.
    pub expected: Option<f64>,
    /// The band the gate holds the slope to.
    pub band: Option<[f64; 2]>,
    /// The Ns the fit used.
    pub fit_n: Vec<u64>,
    /// Bias statistic: sum over N of (mean_error / stderr)^2 (chi-square with one dof per N under
    /// no bias), and its p-value.
    pub bias_chi2: f64,
    /// p-value of the bias statistic.
    pub bias_p: f64,
    /// Whether the slope is inside its band (true when there is no band).
    pub slope_ok: bool,
    /// Whether the bias check passed (at the Sidak-corrected level over the series).
    pub bias_ok: bool,
}

/// The exact check of the harness: independent sampler on an indicator of area p, where
/// `RMSE sqrt(N)` must equal `sqrt(p (1 - p))`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExactCheck {
    /// Integrand id.
    pub integrand: String,
    /// Area of the indicator.
    pub p: f64,
    /// `sqrt(p (1 - p))`.
    pub expected: f64,
    /// Measured `RMSE sqrt(N)` per N.
    pub measured: Vec<(u64, f64)>,
    /// Pooled z-score of `MSE - p(1-p)/N` using the exact variance of a binomial's squared error,
    /// `Var(e^2) = p q (1 + 2 N p q - 6 p q) / N^3`.
    pub z: f64,
    /// |z| < 3.29 (two-sided 0.1 % level).
    pub ok: bool,
}

/// Variance reduction of importance sampling and of each estimator, from the independent sampler.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VarianceReduction {
    /// Integrand (estimator) id.
    pub integrand: String,
    /// Variance of a single-sample estimate (N = 1 equivalent: N x variance at the largest N).
    pub variance_per_sample: f64,
}

/// Result of a convergence study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConvergenceResult {
    /// Every record.
    pub records: Vec<Record>,
    /// Every fitted series.
    pub series: Vec<Series>,
    /// The exact checks (when the independent sampler and indicator integrands are in the study).
    pub exact_checks: Vec<ExactCheck>,
    /// Per-sample variances of the independent sampler, per integrand.
    pub variance_per_sample: Vec<VarianceReduction>,
    /// Level of each bias check (Sidak over the series, family-wise 1 %).
    pub bias_alpha: f64,
    /// Names of failed series (slope out of band or biased) and failed exact checks.
    pub failures: Vec<String>,
    /// True when nothing failed.
    pub passed: bool,
}

/// Builds the N-point set of a sampler randomised by a seed.
type MakeSet = Box<dyn Fn(u64, u64) -> Result<Box<dyn SampleSet>, SpecError> + Send + Sync>;

/// A sampler the study can run: how to build an N-point set randomised by a seed.
pub struct StudySampler {
    /// Id in reports.
    pub id: String,
    /// What the expected rates are looked up by.
    pub kind: SamplerKind,
    make: MakeSet,
}

/// Object-safe view of a sampler for the study: fill a point set.
pub trait SampleSet: Send + Sync {
    /// Write `n` points of `dims` dimensions for replicate `r` into `out` (`n * dims` values).
    fn fill_set(&mut self, replicate: u32, dims: u32, out: &mut [f64]);
    /// A copy (each worker thread fills from its own).
    fn box_clone(&self) -> Box<dyn SampleSet>;
}

impl<S: Sampler + 'static> SampleSet for S {
    fn fill_set(&mut self, replicate: u32, dims: u32, out: &mut [f64]) {
        self.fill(UVec2::new(replicate, 0), 0, dims, out);
    }
    fn box_clone(&self) -> Box<dyn SampleSet> {
        Box::new(self.clone())
    }
}

impl StudySampler {
    /// From a spec entry.
    pub fn from_spec(spec: &SamplerSpec) -> Result<StudySampler, SpecError> {
        let kind = SamplerKind::from_spec(spec).map_err(|e| {
            SpecError::field("samplers", format!("{spec:?}"), "a known sampler").with_hint(e)
        })?;
        let fixed_strata = spec.strata;
        let stratified = matches!(
            kind,
            SamplerKind::Stratified { .. } | SamplerKind::Grid { .. } | SamplerKind::Cmj { .. }
        );
        Ok(StudySampler {
            id: kind.id(),
            kind,
            make: Box::new(move |n, seed| {
                let k = match (stratified, fixed_strata, kind) {
                    (true, None, SamplerKind::Stratified { .. }) => SamplerKind::Stratified {
                        strata: Some(square_strata(n)),
                    },
                    (true, None, SamplerKind::Grid { .. }) => SamplerKind::Grid {
                        strata: Some(square_strata(n)),
                    },
                    (true, None, SamplerKind::Cmj { .. }) => SamplerKind::Cmj {
                        strata: Some(square_strata(n)),
                    },
                    _ => kind,
                };
                let s = k.build(n, seed).map_err(|e| {
                    SpecError::field("n", n, "valid for every sampler").with_hint(e)
                })?;
                Ok(Box::new(s) as Box<dyn SampleSet>)
            }),
        })
    }

    /// A custom sampler (tests use this for deliberately broken ones): `kind` selects the bands.
    pub fn custom<S: Sampler + 'static>(
        id: &str,
        kind: SamplerKind,
        make: impl Fn(u64, u64) -> S + Send + Sync + 'static,
    ) -> StudySampler {
        StudySampler {
            id: id.into(),
            kind,
            make: Box::new(move |n, seed| Ok(Box::new(make(n, seed)) as Box<dyn SampleSet>)),
        }
    }

    fn is_sobol(&self) -> bool {
        matches!(self.kind, SamplerKind::Sobol { .. })
    }
}

/// Most replicates per (sampler, integrand, N).
pub const MAX_REPLICATES: u32 = 1 << 16;
/// Most bootstrap resamples.
pub const MAX_BOOTSTRAP: u32 = 1 << 16;
/// Most entries in each of the lists `n`, `samplers` and `integrands`.
pub const MAX_LIST: usize = 64;
/// Most values (points x dimensions) of one point set: 2^26 f64, 512 MiB, per worker thread.
pub const MAX_SET_VALUES: u64 = 1 << 26;
/// Most replicate errors kept (samplers x integrands x N x replicates): 2^26 f64, 512 MiB.
pub const MAX_ERRORS: u64 = 1 << 26;
/// Most points drawn over the whole study (samplers x replicates x the sum of the ladder).
pub const MAX_TOTAL_POINTS: u64 = 1 << 40;

impl Spec {
    /// Check the values serde cannot, before anything is allocated (the messages give the
    /// limits): `replicates` in 2..=65536, `bootstrap` at most 65536, 1..=64 values of `n` each in
    /// 1..=2^24, 1..=64 known samplers and integrands, point sets of at most 2^26 values, at most
    /// 2^26 stored errors and 2^40 points in all.
    pub fn validate(&self) -> Result<(), SpecError> {
        validate(self).map(|_| ())
    }
}

fn validate(spec: &Spec) -> Result<(Vec<StudySampler>, Vec<Integrand>), SpecError> {
    if spec.replicates < 2 || spec.replicates > MAX_REPLICATES {
        return Err(SpecError::field(
            "replicates",
            spec.replicates,
            "in 2..=65536",
        ));
    }
    if spec.bootstrap > MAX_BOOTSTRAP {
        return Err(SpecError::field(
            "bootstrap",
            spec.bootstrap,
            "at most 65536",
        ));
    }
    if spec.n.is_empty() || spec.n.len() > MAX_LIST || spec.n.iter().any(|&n| n == 0 || n > 1 << 24)
    {
        return Err(SpecError::field(
            "n",
            format!("{:?}", spec.n),
            "a list of 1..=64 values, each in 1..=2^24",
        ));
    }
    if spec.samplers.is_empty() {
        return Err(SpecError::field("samplers", "[]", "a non-empty list"));
    }
    if spec.samplers.len() > MAX_LIST {
        return Err(SpecError::field(
            "samplers",
            format!("a list of {}", spec.samplers.len()),
            "at most 64 samplers",
        ));
    }
    if spec.integrands.len() > MAX_LIST {
        return Err(SpecError::field(
            "integrands",
            format!("a list of {}", spec.integrands.len()),
            "at most 64 integrands",
        ));
    }
    let samplers = spec
        .samplers
        .iter()
        .map(StudySampler::from_spec)
        .collect::<Result<Vec<_>, _>>()?;
    let mut integrands = Vec::new();
    for id in &spec.integrands {
        match Integrand::parse(id) {
            Some(f) => integrands.push(f),
            None => {
                return Err(SpecError::field("integrands", id, "a known integrand id")
                    .with_hint(format!("known: {}", integrand_ids().join(", "))));
            }
        }
    }
    if integrands.is_empty() {
        return Err(SpecError::field("integrands", "[]", "a non-empty list"));
    }
    let dims = integrands.iter().map(|f| f.dims()).max().unwrap_or(2) as u64;
    let n_max = spec.n.iter().copied().max().unwrap_or(0);
    if n_max.saturating_mul(dims) > MAX_SET_VALUES {
        return Err(SpecError::field(
            "n",
            n_max,
            "at most 2^26 / dims (the values of one point set)",
        )
        .with_hint(format!("the integrands need {dims} dimensions")));
    }
    let errors = (samplers.len() as u64)
        .saturating_mul(integrands.len() as u64)
        .saturating_mul(spec.n.len() as u64)
        .saturating_mul(spec.replicates as u64);
    if errors > MAX_ERRORS {
        return Err(SpecError::field(
            "replicates",
            spec.replicates,
            "small enough that samplers x integrands x N x replicates <= 2^26 (the stored errors)",
        )
        .with_hint(format!("that product is {errors}")));
    }
    let points = spec
        .n
        .iter()
        .fold(0u64, |a, &n| a.saturating_add(n))
        .saturating_mul(spec.replicates as u64)
        .saturating_mul(samplers.len() as u64);
    if points > MAX_TOTAL_POINTS {
        return Err(SpecError::field(
            "n",
            format!("{:?}", spec.n),
            "a ladder whose sum x replicates x samplers is at most 2^40 points",
        )
        .with_hint(format!("that product is {points}")));
    }
    Ok((samplers, integrands))
}

/// Run a convergence study from its spec.
pub fn run(spec: &Spec) -> Result<ConvergenceResult, SpecError> {
    let (samplers, integrands) = validate(spec)?;
    run_with(spec, &samplers, &integrands)
}

/// Per (sampler, N, replicate): the error of every integrand.
fn errors_for(
    s: &StudySampler,
    integrands: &[Integrand],
    n: u64,
    replicates: u32,
    seed: u64,
) -> Result<Vec<Vec<f64>>, SpecError> {
    let dims = integrands.iter().map(|f| f.dims()).max().unwrap_or(2) as u32;
    // Replicates in parallel, each filling its own point set once and scoring every integrand on
    // it; results are collected in replicate order, so they do not depend on the thread count.
    let proto = (s.make)(n, seed)?;
    let per_rep: Vec<Vec<f64>> = (0..replicates)
        .into_par_iter()
        .map_init(
            || (proto.box_clone(), Vec::<f64>::new()),
            |(set, buf), r| {
                buf.resize(n as usize * dims as usize, 0.0);
                set.fill_set(r, dims, buf);
                integrands
                    .iter()
                    .map(|f| {
                        let inst = f.instance(seed, r as u64);
                        let d = dims as usize;
                        let mut sum = 0.0;
                        for p in buf.chunks_exact(d) {
                            sum += inst.eval(p);
                        }
                        sum / n as f64 - inst.integral()
                    })
                    .collect()
            },
        )
        .collect();
    // Transpose to [integrand][replicate].
    Ok((0..integrands.len())
        .map(|k| per_rep.iter().map(|v| v[k]).collect())
        .collect())
}

/// Run with explicit samplers and integrands (tests inject broken samplers here).
pub fn run_with(
    spec: &Spec,
    samplers: &[StudySampler],
    integrands: &[Integrand],
) -> Result<ConvergenceResult, SpecError> {
    let mut ladder = spec.n.clone();
    ladder.sort_unstable();
    ladder.dedup();
    // errors[s][k][i] = replicate errors of sampler s, integrand k, N = ladder[i].
    let mut errors: Vec<Vec<Vec<Vec<f64>>>> = Vec::new();
    for (si, s) in samplers.iter().enumerate() {
        let seed = crate::rng::derive(
            crate::rng::key(spec.seed, "convergence", si as u64),
            crate::rng::hash_str(&s.id),
        );
        let mut per_n = Vec::new();
        for &n in &ladder {
            // Integrands of equal dimension share one point set per replicate.
            let mut per_k: Vec<Vec<f64>> = vec![Vec::new(); integrands.len()];
            let mut dims: Vec<usize> = integrands.iter().map(|f| f.dims()).collect();
            dims.sort_unstable();
            dims.dedup();
            for d in dims {
                let idx: Vec<usize> = (0..integrands.len())
                    .filter(|&k| integrands[k].dims() == d)
                    .collect();
                let group: Vec<Integrand> = idx.iter().map(|&k| integrands[k]).collect();
                let e = errors_for(s, &group, n, spec.replicates, crate::rng::derive(seed, n))?;
                for (j, k) in idx.into_iter().enumerate() {
                    per_k[k] = e[j].clone();
                }
            }
            per_n.push(per_k);
        }
        errors.push(
            (0..integrands.len())
                .map(|k| per_n.iter().map(|v| v[k].clone()).collect())
                .collect(),
        );
    }
    let independent = samplers
        .iter()
        .position(|s| s.kind == SamplerKind::Independent);
    let m = spec.replicates as f64;
    let mut records = Vec::new();
    for (si, s) in samplers.iter().enumerate() {
        for (k, f) in integrands.iter().enumerate() {
            for (i, &n) in ladder.iter().enumerate() {
                let e = &errors[si][k][i];
                let mean = e.iter().sum::<f64>() / m;
                let var = e.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (m - 1.0);
                let rmse = rms(e);
                let ratio = independent.map(|ii| {
                    rms(&errors[ii][k][i]).powi(2) / (rmse * rmse).max(f64::MIN_POSITIVE)
                });
                records.push(Record {
                    sampler: s.id.clone(),
                    integrand: f.id(),
                    n,
                    rmse,
                    mean_error: mean,
                    stderr: (var / m).sqrt(),
                    variance: var,
                    mse_ratio_to_independent: ratio,
                });
            }
        }
    }
    let n_series = samplers.len() * integrands.len();
    let bias_alpha = sidak(0.01, n_series);
    let mut series = Vec::new();
    let mut failures = Vec::new();
    for (si, s) in samplers.iter().enumerate() {
        for (k, f) in integrands.iter().enumerate() {
            let fit_idx: Vec<usize> = (0..ladder.len())
                .filter(|&i| {
                    ladder[i] >= spec.fit_min_n && (!s.is_sobol() || ladder[i].is_power_of_two())
                })
                .collect();
            let fit_n: Vec<u64> = fit_idx.iter().map(|&i| ladder[i]).collect();
            let pts: Vec<(f64, f64)> = fit_idx
                .iter()
                .map(|&i| (ladder[i] as f64, rms(&errors[si][k][i])))
                .collect();
            let slope = fit_power_law(&pts).map(|p| p.slope);
            let ns: Vec<f64> = fit_n.iter().map(|&n| n as f64).collect();
            let errs: Vec<Vec<f64>> = fit_idx.iter().map(|&i| errors[si][k][i].clone()).collect();
            let interval = bootstrap_slope(
                &ns,
                &errs,
                spec.bootstrap as usize,
                0.01,
                crate::rng::derive(spec.seed, (si * 1000 + k) as u64),
            );
            let exp = if f.biased_by_design() {
                None
            } else if f.structured() && s.kind != SamplerKind::Independent {
                // Warped lecture estimators are often functions of one coordinate (the polar
                // maps' radius), where 1D-stratifying samplers reach N^-3/2: no 2D rate applies.
                None
            } else {
                expected_slope(&s.kind, f.smoothness(), f.dims())
            };
            // Zero-variance estimators (cosine sampling of cos/pi) have no slope to hold.
            let zero_variance = pts.iter().all(|p| p.1 < 1e-13);
            let slope_ok = zero_variance
                || match (exp, slope) {
                    (Some((_, [lo, hi])), Some(sl)) => sl >= lo && sl <= hi,
                    (Some(_), None) => false,
                    (None, _) => true,
                };
            // Bias: sum over N of (mean / stderr)^2 ~ chi^2_{#N} when unbiased.
            let mut chi = 0.0;
            let mut dof = 0;
            // Indicator integrands (values 0 or 1) give estimates on a lattice of spacing 1/N.
            let lattice =
                matches!(f, Integrand::Square { .. }) && f.smoothness() != Smoothness::Smooth;
            for (e, &n) in errors[si][k].iter().zip(&ladder) {
                let mean = e.iter().sum::<f64>() / m;
                let var = e.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (m - 1.0);
                if var > 1e-30 {
                    chi += mean * mean / (var / m);
                    dof += 1;
                } else if mean.abs() > if lattice { 1.0 / n as f64 } else { 1e-12 } {
                    // A deterministic error: infinitely significant bias. For an indicator, an
                    // error below 1/N can be an unbiased estimator on a lattice of values that
                    // every replicate happened to land on the same point of (Owen-scrambled Sobol
                    // on the step x < 1/pi at N = 1024 gives 326/1024 with probability 0.95, so
                    // 32 replicates agree 19 % of the time): not testable at this N.
                    chi = f64::INFINITY;
                    dof += 1;
                }
            }
            let bias_p = if dof == 0 { 1.0 } else { chi2_sf(chi, dof) };
            // The lecture's wrongly weighted estimator must be *found* biased.
            let bias_ok = (bias_p >= bias_alpha) != f.biased_by_design();
            let name = format!("{} on {}", s.id, f.id());
            if !slope_ok {
                failures.push(format!(
                    "{name}: slope {slope:?} outside {:?}",
                    exp.map(|e| e.1)
                ));
            }
            if !bias_ok {
                if f.biased_by_design() {
                    failures.push(format!(
                        "{name}: its bias (by design) went undetected (p = {bias_p:.2e})"
                    ));
                } else {
                    failures.push(format!("{name}: biased (p = {bias_p:.2e})"));
                }
            }
            series.push(Series {
                sampler: s.id.clone(),
                integrand: f.id(),
                slope,
                slope_interval: interval,
                expected: exp.map(|e| e.0),
                band: exp.map(|e| e.1),
                fit_n,
                bias_chi2: chi,
                bias_p,
                slope_ok,
                bias_ok,
            });
        }
    }
    let mut exact_checks = Vec::new();
    if let Some(ii) = independent {
        for (k, f) in integrands.iter().enumerate() {
            let p = match f {
                Integrand::Square {
                    f: Square::QuarterDisk,
                }
                | Integrand::Square {
                    f: Square::Triangle,
                } => 0.5,
                Integrand::Square { f: Square::Step } => crate::math::FRAC_1_PI,
                _ => continue,
            };
            let q = 1.0 - p;
            let mut z_sum = 0.0;
            let mut measured = Vec::new();
            for (i, &n) in ladder.iter().enumerate() {
                let e = &errors[ii][k][i];
                let mse = e.iter().map(|x| x * x).sum::<f64>() / m;
                let nf = n as f64;
                let var_e2 = p * q * (1.0 + 2.0 * nf * p * q - 6.0 * p * q) / (nf * nf * nf);
                z_sum += (mse - p * q / nf) / (var_e2 / m).sqrt();
                measured.push((n, mse.sqrt() * nf.sqrt()));
            }
            let z = z_sum / (ladder.len() as f64).sqrt();
            let ok = z.abs() < 3.29;
            if !ok {
                failures.push(format!("exact check on {}: z = {z:.2}", f.id()));
            }
            exact_checks.push(ExactCheck {
                integrand: f.id(),
                p,
                expected: (p * q).sqrt(),
                measured,
                z,
                ok,
            });
        }
    }
    let variance_per_sample = match independent {
        Some(ii) => integrands
            .iter()
            .enumerate()
            .map(|(k, f)| {
                let i = ladder.len() - 1;
                let e = &errors[ii][k][i];
                let mean = e.iter().sum::<f64>() / m;
                let var = e.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (m - 1.0);
                VarianceReduction {
                    integrand: f.id(),
                    variance_per_sample: var * ladder[i] as f64,
                }
            })
            .collect(),
        None => Vec::new(),
    };
    Ok(ConvergenceResult {
        passed: failures.is_empty(),
        records,
        series,
        exact_checks,
        variance_per_sample,
        bias_alpha,
        failures,
    })
}

/// The convergence study (`kind = "convergence"`).
pub struct Convergence;

impl super::Kind for Convergence {
    const NAME: &'static str = "convergence";
    type Spec = Spec;
    type Result = ConvergenceResult;
    fn seed(spec: &Spec) -> u64 {
        spec.seed
    }
    fn validate(spec: &Spec) -> Result<(), SpecError> {
        spec.validate()
    }
    fn run(spec: &Spec, _: &mut super::Env) -> Result<ConvergenceResult, super::Error> {
        Ok(run(spec)?)
    }
    fn write(
        dir: &std::path::Path,
        spec: &Spec,
        r: &ConvergenceResult,
        opts: super::WriteOptions,
    ) -> Result<(), super::Error> {
        Ok(crate::report::convergence::write(dir, spec, r, opts.plots)?)
    }
    fn verdict(_: &Spec, r: &ConvergenceResult) -> super::Verdict {
        super::Verdict {
            passed: r.passed,
            summary: format!(
                "convergence: {} series, {}",
                r.series.len(),
                super::experiment::verdict_text(r.passed, &r.failures, "; ")
            ),
        }
    }
}
