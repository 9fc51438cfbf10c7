//! What a convergence study produces: one record per (sampler, integrand, N), one fitted series
//! per (sampler, integrand), the exact checks, the per-sample variances and the verdict.

use serde::Serialize;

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
    /// Fitted RMSE slope (log-log least squares over N >= fit_min_n; powers of two only for Sobol and PMJ02).
    pub slope: Option<f64>,
    /// 99 % bootstrap interval of the slope (replicates resampled jointly across N; conditional
    /// on the N ladder).
    pub slope_interval: Option<[f64; 2]>,
    /// Theoretical slope.
    pub expected: Option<f64>,
    /// The band the gate holds the slope to.
    pub band: Option<[f64; 2]>,
    /// The Ns the fit used.
    pub fit_n: Vec<u64>,
    /// Bias statistic: sum over N of the chi-square(1) value of each N's two-sided t-test of the
    /// mean error (m - 1 degrees of freedom; chi-square with one dof per N under no bias).
    pub bias_chi2: f64,
    /// p-value of the bias statistic.
    pub bias_p: f64,
    /// Whether the slope is inside its band and its interval overlaps the band (true when there
    /// is no band).
    pub slope_ok: bool,
    /// Whether the bias check passed (at the Sidak-corrected level over the series).
    pub bias_ok: bool,
    /// Whether the sampler's replicates are different randomisations (always true for a
    /// deterministic sampler).
    pub replicates_differ: bool,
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
    /// Owen- against XOR-scrambled Sobol at the largest N on each integrand of 6 or more
    /// dimensions, when both are in the study (reported, not gated).
    pub scrambles: Vec<super::scrambles::ScrambleComparison>,
    /// Level of each bias check (Sidak over the series, family-wise 1 %).
    pub bias_alpha: f64,
    /// Names of failed series (slope out of band or biased) and failed exact checks.
    pub failures: Vec<String>,
    /// True when nothing failed.
    pub passed: bool,
}
