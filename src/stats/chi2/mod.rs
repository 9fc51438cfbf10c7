//! Pearson's chi-square goodness-of-fit test of a sampler against the density it claims.
//!
//! Procedure (after Mitsuba 3's `mitsuba.chi2`, with exact cell probabilities):
//! 1. draw N samples in fixed chunks of 2^16, each chunk from its own keyed stream, and count them
//!    in the cells of a [`Grid`] (integer counts, so the histogram is the same for any thread count);
//! 2. fail at once, with the reason, if a sample is NaN/infinite or leaves the domain, if the claimed
//!    density is NaN, negative or zero at a sampled point, if an inverse misses its round trip, or
//!    if a map with an inverse breaks `pdf(T(u)) |det DT(u)| = 1` (the `jacobian` check);
//! 3. expected count per cell = N x the integral of the density over the cell
//!    ([`super::domain::cell_integrals`], exact at support boundaries); fail if the density returns
//!    NaN/negative values, integrates to something other than 1 (beyond the largest of the bias
//!    budget 1e-6, the precision's floor and the cubature's own error bound), or if samples land in
//!    cells where it integrates to 0; cells are refined until each expected count errs by at most a
//!    tenth of its Poisson noise, and the reason says when some cannot be;
//! 4. pool cells with expected count < 5 (ascending order, as Mitsuba does), compute
//!    `X^2 = sum (O - E)^2 / E` with `dof = cells - 1`, and the p-value `P(chi^2_dof >= X^2)` with
//!    statrs' survival function (accurate far into the tail, unlike `1 - cdf`);
//! 5. accept iff every check passed and `p >= alpha`. Under the null hypothesis, p is uniform, so a
//!    correct sampler is rejected with probability alpha: the test's false-alarm rate.
//!
//! Files, one job each: [`config`] (settings and limits), [`source`] (where samples come from),
//! [`batch`] (sources whose code works on batches: other languages' callbacks),
//! `binning` (the observed counts), `checks` (the first samples' density and inverse), `cache`
//! (cell integrals shared across seeds), `pearson` (pooling, statistic, tail probabilities),
//! `run` (the test's steps in order) and `reasons` (the outcome's words). The statistics take
//! closures only; testing a warp is the job of the adapter `warp::check`.
//!
//! [`Grid`]: crate::stats::domain::Grid

pub mod batch;
mod binning;
mod cache;
mod checks;
mod coarse;
pub mod config;
mod jacobian;
pub mod part;
mod pearson;
mod reasons;
mod run;
pub mod source;

pub use batch::{Abort, BatchMapSource, BatchResult, BatchStreamSource, abort};
pub use binning::{histogram, histogram_units, simd_path};
pub use cache::{IntegralCache, Integrals};
pub use coarse::COARSE_CELLS;
pub use config::{Cells, Config, MAX_CHECKS, MAX_SAMPLES, Precision, default_resolution};
pub use part::{Counts, Done, Part, SHARD_BLOCK, run_part};
pub use pearson::{chi2_sf, sidak};
pub use run::{guarded, panic_message, run, run_cached, test_grid, uniform_grid};
pub use source::{
    Bad, CHUNK, DEFAULT_STREAM_BUDGET, MAP_UNIT, MapSource, Source, StreamRng, StreamSource,
};

// The one place the statistics name the adapter above them: the README's public path of the test.
pub use crate::check::test_warp; // README's public path

use crate::rng;
use crate::stats::domain::Domain;
use glam::DVec2;
use serde::Serialize;

/// Observed and expected counts per cell (for plots; not serialised).
#[derive(Debug, Clone, PartialEq)]
pub struct Histogram {
    /// Cells along x (phi on the sphere).
    pub nx: u32,
    /// Cells along y (z on the sphere).
    pub ny: u32,
    /// Observed counts, row-major.
    pub observed: Vec<u64>,
    /// Expected counts, row-major.
    pub expected: Vec<f64>,
}

/// The result of one test.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outcome {
    /// Warp name with parameters.
    pub name: String,
    /// Histogram domain.
    pub domain: Domain,
    /// Number of samples drawn.
    pub samples: u64,
    /// Cells `[nx, ny]`.
    pub resolution: [u32; 2],
    /// Pearson's statistic, when it could be computed.
    pub statistic: Option<f64>,
    /// Degrees of freedom (pooled cells - 1).
    pub dof: Option<u32>,
    /// P-value `P(chi^2_dof >= statistic)`.
    pub p_value: Option<f64>,
    /// Significance level the p-value was compared to.
    pub alpha: f64,
    /// Whether the test accepted the claimed density.
    pub accepted: bool,
    /// Why it was accepted or rejected (the first failed check).
    pub reason: String,
    /// Integral of the claimed density over the domain.
    pub pdf_integral: Option<f64>,
    /// Cells that entered the statistic after pooling.
    pub cells_used: u32,
    /// Cells merged into pools because their expected count was small.
    pub cells_pooled: u32,
    /// Largest inverse round-trip error seen, if the warp has an inverse.
    pub max_inverse_error: Option<f64>,
    /// Largest `|pdf(T(u)) |det DT(u)| - 1|` of the pointwise Jacobian check, if the warp is a
    /// map with an inverse (see `jacobian`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_jacobian_error: Option<f64>,
    /// Cells whose expected count may err by more than a tenth of its Poisson noise even after
    /// the cubature's refinement (0 when the support is described completely; otherwise the
    /// reason says so and names the worst cell; see `stats::domain::count_tolerance`).
    pub unconverged_cells: u32,
    /// Under the resolution rule, the coarse half of its two-resolution test (see `coarse`);
    /// `p_value` is then the Bonferroni combination of the two.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coarse: Option<CoarseOutcome>,
    /// Counts, for plots.
    #[serde(skip)]
    pub histogram: Option<Histogram>,
    /// First points in parameter coordinates, for scatter plots.
    #[serde(skip)]
    pub points: Vec<DVec2>,
}

/// The two resolutions of a test under the resolution rule: the fine grid's own p-value and
/// the coarse grid's statistic (the outcome's `statistic` and `dof` are the fine grid's).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CoarseOutcome {
    /// Groups `[nx, ny]` of the coarse grid.
    pub resolution: [u32; 2],
    /// Pearson's statistic on the coarse grid.
    pub statistic: f64,
    /// Its degrees of freedom (pooled groups - 1).
    pub dof: u32,
    /// Its p-value.
    pub p_value: f64,
    /// The fine grid's p-value.
    pub fine_p_value: f64,
}

impl Outcome {
    /// A rejected outcome with nothing measured yet (the reason is empty).
    fn blank(name: String, domain: Domain, resolution: [u32; 2], cfg: &Config) -> Outcome {
        Outcome {
            name,
            domain,
            samples: cfg.samples,
            resolution,
            statistic: None,
            dof: None,
            p_value: None,
            alpha: cfg.alpha,
            accepted: false,
            reason: String::new(),
            pdf_integral: None,
            cells_used: 0,
            cells_pooled: 0,
            max_inverse_error: None,
            max_jacobian_error: None,
            unconverged_cells: 0,
            coarse: None,
            histogram: None,
            points: Vec::new(),
        }
    }

    /// A rejected outcome for a test whose code under test panicked with message `msg`.
    pub fn panicked(
        name: String,
        domain: Domain,
        resolution: [u32; 2],
        cfg: &Config,
        msg: &str,
    ) -> Outcome {
        Outcome {
            reason: format!("the warp panicked: {msg}"),
            ..Outcome::blank(name, domain, resolution, cfg)
        }
    }
}

/// Stream key of the test named `name` under `seed`.
pub fn case_key(seed: u64, name: &str) -> u64 {
    rng::derive(rng::key(seed, "chi2", 0), rng::hash_str(name))
}
