//! The point-set study's spec (`experiments/pointsets.toml`): its fields with their defaults, the
//! limits that keep a run from allocating without bound, and [`PointsetsSpec::validate`].
//!
//! Specs are read only through the registry ([`crate::study::parse_scaled`],
//! [`crate::study::load_scaled`], [`crate::study::load_kind`]); this file only says what they hold.

use crate::sampler::{HaltonRandomize, SamplerKind, SamplerSpec, SobolRandomize};
use crate::stats::discrepancy::Method;
use crate::study::SpecError;
use serde::{Deserialize, Serialize};

fn default_seed() -> u64 {
    7
}
fn default_n() -> u64 {
    1024
}
fn default_replicates() -> u32 {
    8
}
fn default_k() -> u32 {
    48
}
fn default_ladder() -> Vec<u64> {
    vec![64, 256, 1024, 4096]
}
fn default_methods() -> Vec<Method> {
    Method::ALL.to_vec()
}
fn default_scatter() -> usize {
    1024
}

/// Most replicates (discrepancy table and stratification proofs).
pub const MAX_REPLICATES: u32 = 1024;
/// Most points of any set of the study (the discrepancies are O(n^2)).
pub const MAX_POINTS: u64 = 1 << 16;
/// Most entries of each list in the spec.
pub const MAX_LIST: usize = 64;
/// Largest `m` of `nets.ms` (sets of `2^m <= MAX_POINTS` points).
pub const MAX_NET_M: u32 = 16;
/// Largest `nets.star_max_n`: the exact 2D star discrepancy is an O(n^2) sweep.
pub const MAX_STAR_N: u64 = 1 << 14;

/// The study spec (`experiments/pointsets.toml`). Every field has a default; unknown fields are
/// errors that name the field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointsetsSpec {
    /// Master seed.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Points per 2D set for the discrepancy table and spectra (a perfect square and a power of 2
    /// suits every sampler: 256, 1024, 4096).
    #[serde(default = "default_n")]
    pub n: u64,
    /// Independent randomisations per sampler (spectra and discrepancies are averaged over them).
    #[serde(default = "default_replicates")]
    pub replicates: u32,
    /// Spectrum frequencies `|k_x|, |k_y| <= spectrum_k`.
    #[serde(default = "default_k")]
    pub spectrum_k: u32,
    /// Discrepancies in the table.
    #[serde(default = "default_methods")]
    pub methods: Vec<Method>,
    /// Points shown in scatter plots (at most `n`).
    #[serde(default = "default_scatter")]
    pub scatter_points: usize,
    /// Samplers (default: every sampler and randomisation).
    #[serde(default)]
    pub samplers: Option<Vec<SamplerSpec>>,
    /// Discrepancy against `n`.
    #[serde(default)]
    pub convergence: ConvergenceSpec,
    /// Worst 2D projection of d-dimensional sets.
    #[serde(default)]
    pub projections: ProjectionSpec,
    /// Stratification proofs.
    #[serde(default)]
    pub stratification: StratificationSpec,
    /// Net quality: t-values and exact star discrepancy at powers of two.
    #[serde(default)]
    pub nets: NetsSpec,
    /// The lecture's figures.
    #[serde(default)]
    pub lecture: LectureSpec,
}

/// Discrepancy convergence settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConvergenceSpec {
    /// Point counts (each must suit every sampler: squares that are powers of 4 do).
    #[serde(default = "default_ladder")]
    pub ns: Vec<u64>,
    /// Discrepancy used.
    #[serde(default = "l2star")]
    pub method: Method,
}
fn l2star() -> Method {
    Method::L2Star
}
fn cd() -> Method {
    Method::Centered
}
impl Default for ConvergenceSpec {
    fn default() -> Self {
        ConvergenceSpec {
            ns: default_ladder(),
            method: l2star(),
        }
    }
}

/// Projection settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProjectionSpec {
    /// Dimensions of the sets.
    #[serde(default = "default_proj_dims")]
    pub dims: u64,
    /// Points.
    #[serde(default = "default_proj_n")]
    pub n: u64,
    /// Discrepancy of each pair.
    #[serde(default = "cd")]
    pub method: Method,
    /// Samplers (default: independent, halton none/permute/owen, sobol owen).
    #[serde(default)]
    pub samplers: Option<Vec<SamplerSpec>>,
}
fn default_proj_dims() -> u64 {
    32
}
fn default_proj_n() -> u64 {
    512
}
impl Default for ProjectionSpec {
    fn default() -> Self {
        ProjectionSpec {
            dims: default_proj_dims(),
            n: default_proj_n(),
            method: cd(),
            samplers: None,
        }
    }
}

/// Stratification proof settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StratificationSpec {
    /// Sobol: elementary intervals for the first `2^m` points, `m = 0..=sobol_m`.
    #[serde(default = "default_sobol_m")]
    pub sobol_m: u32,
    /// Halton(2,3): boxes `2^-i x 3^-j` for `i <= halton_i`.
    #[serde(default = "default_hi")]
    pub halton_i: u32,
    /// ... and `j <= halton_j`.
    #[serde(default = "default_hj")]
    pub halton_j: u32,
    /// Replicates checked per sampler.
    #[serde(default = "default_strat_reps")]
    pub replicates: u32,
}
fn default_sobol_m() -> u32 {
    12
}
fn default_hi() -> u32 {
    6
}
fn default_hj() -> u32 {
    4
}
fn default_strat_reps() -> u32 {
    2
}
impl Default for StratificationSpec {
    fn default() -> Self {
        StratificationSpec {
            sobol_m: default_sobol_m(),
            halton_i: default_hi(),
            halton_j: default_hj(),
            replicates: default_strat_reps(),
        }
    }
}

/// Net quality settings: for each `m`, the t-value of dims 0-1 of `2^m` points by counting (and
/// for Sobol from its generator matrices), and the exact star discrepancy up to `star_max_n`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetsSpec {
    /// Exponents `m` (`n = 2^m`; even `m` gives squares, which stratified samplers need).
    #[serde(default = "default_net_ms")]
    pub ms: Vec<u32>,
    /// The exact star discrepancy for `n` up to this (an O(n^2) sweep per set).
    #[serde(default = "default_star_max_n")]
    pub star_max_n: u64,
    /// Replicates per sampler and `m`.
    #[serde(default = "default_net_reps")]
    pub replicates: u32,
}
fn default_net_ms() -> Vec<u32> {
    vec![2, 4, 6, 8, 10, 12]
}
fn default_star_max_n() -> u64 {
    1024
}
fn default_net_reps() -> u32 {
    2
}
impl Default for NetsSpec {
    fn default() -> Self {
        NetsSpec {
            ms: default_net_ms(),
            star_max_n: default_star_max_n(),
            replicates: default_net_reps(),
        }
    }
}

/// The lecture's figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LectureSpec {
    /// Points in the figures.
    #[serde(default = "default_lecture_n")]
    pub n: u64,
    /// The high Halton pair shown (0-based dimensions; 9 and 10 have bases 29 and 31).
    #[serde(default = "default_pair")]
    pub halton_pair: [usize; 2],
    /// Gate: plain Halton's CD of that pair must exceed the permuted one's by this factor.
    #[serde(default = "default_factor")]
    pub artefact_factor: f64,
}
fn default_lecture_n() -> u64 {
    1024
}
fn default_pair() -> [usize; 2] {
    [9, 10]
}
fn default_factor() -> f64 {
    5.0
}
impl Default for LectureSpec {
    fn default() -> Self {
        LectureSpec {
            n: default_lecture_n(),
            halton_pair: default_pair(),
            artefact_factor: default_factor(),
        }
    }
}

impl PointsetsSpec {
    /// Check the values serde cannot, before anything is allocated (each message names the field
    /// and the limit): replicate counts in 1..=1024, point counts at most 2^16 (the discrepancies
    /// are O(n^2)), `spectrum_k` in 1..=256, projections of 2..=64 dimensions and at most 2^14
    /// points, `sobol_m` at most 16, `2^halton_i x 3^halton_j` at most 2^16, `nets.ms` entries at
    /// most 16, `nets.star_max_n` at most 2^14, `nets.replicates` in 1..=1024, the lecture's Halton
    /// pair `a < b < 1024`, a finite positive `artefact_factor`, lists of at most 64 entries, and
    /// samplers that can be built and take every point count asked of them.
    pub fn validate(&self) -> Result<(), SpecError> {
        self.validate_sizes()?;
        self.validate_projections()?;
        self.validate_stratification()?;
        self.validate_nets()?;
        self.validate_lecture()?;
        self.validate_samplers()
    }

    fn validate_sizes(&self) -> Result<(), SpecError> {
        if self.replicates == 0 || self.replicates > MAX_REPLICATES {
            return Err(SpecError::field(
                "replicates",
                self.replicates,
                "in 1..=1024",
            ));
        }
        if self.spectrum_k == 0 || self.spectrum_k > 256 {
            return Err(SpecError::field(
                "spectrum_k",
                self.spectrum_k,
                "in 1..=256",
            ));
        }
        if self.n > MAX_POINTS {
            return Err(SpecError::field("n", self.n, "at most 65536")
                .with_hint("the discrepancies are O(n^2)"));
        }
        if self.methods.is_empty() {
            return Err(SpecError::field(
                "methods",
                "[]",
                "a list of at least one method",
            ));
        }
        for (field, len) in [
            ("methods", self.methods.len()),
            ("samplers", self.samplers.as_ref().map_or(0, Vec::len)),
            ("convergence.ns", self.convergence.ns.len()),
            (
                "projections.samplers",
                self.projections.samplers.as_ref().map_or(0, Vec::len),
            ),
        ] {
            if len > MAX_LIST {
                return Err(SpecError::field(
                    field,
                    format!("a list of {len}"),
                    "a list of at most 64 entries",
                ));
            }
        }
        if let Some(&n) = self.convergence.ns.iter().find(|&&n| n > MAX_POINTS) {
            return Err(
                SpecError::field("convergence.ns", n, "at most 65536 in every entry")
                    .with_hint("the discrepancies are O(n^2)"),
            );
        }
        Ok(())
    }

    fn validate_projections(&self) -> Result<(), SpecError> {
        let pr = &self.projections;
        if !(2..=64).contains(&pr.dims) {
            return Err(SpecError::field("projections.dims", pr.dims, "in 2..=64"));
        }
        if pr.n == 0 || pr.n > 1 << 14 {
            return Err(SpecError::field("projections.n", pr.n, "in 1..=16384")
                .with_hint("the pair discrepancies are O(dims^2 n^2)"));
        }
        Ok(())
    }

    fn validate_stratification(&self) -> Result<(), SpecError> {
        let st = &self.stratification;
        if st.sobol_m > 16 {
            return Err(
                SpecError::field("stratification.sobol_m", st.sobol_m, "at most 16")
                    .with_hint("2^16 points"),
            );
        }
        let halton_n = 2u64
            .checked_pow(st.halton_i)
            .zip(3u64.checked_pow(st.halton_j))
            .and_then(|(a, b)| a.checked_mul(b));
        if halton_n.is_none_or(|n| n > MAX_POINTS) {
            return Err(SpecError::field(
                "stratification.halton_i",
                format!("{} (halton_j = {})", st.halton_i, st.halton_j),
                "such that 2^halton_i x 3^halton_j is at most 65536",
            ));
        }
        if st.replicates > MAX_REPLICATES {
            return Err(SpecError::field(
                "stratification.replicates",
                st.replicates,
                "at most 1024",
            ));
        }
        Ok(())
    }

    fn validate_nets(&self) -> Result<(), SpecError> {
        let nets = &self.nets;
        if nets.ms.len() > MAX_LIST {
            return Err(SpecError::field(
                "nets.ms",
                format!("a list of {}", nets.ms.len()),
                "a list of at most 64 entries",
            ));
        }
        if let Some(&m) = nets.ms.iter().find(|&&m| m > MAX_NET_M) {
            return Err(SpecError::field("nets.ms", m, "at most 16 in every entry")
                .with_hint("2^16 points, the study's limit"));
        }
        if nets.star_max_n > MAX_STAR_N {
            return Err(
                SpecError::field("nets.star_max_n", nets.star_max_n, "at most 16384")
                    .with_hint("the exact star discrepancy is an O(n^2) sweep"),
            );
        }
        if nets.replicates == 0 || nets.replicates > MAX_REPLICATES {
            return Err(SpecError::field(
                "nets.replicates",
                nets.replicates,
                "in 1..=1024",
            ));
        }
        Ok(())
    }

    fn validate_lecture(&self) -> Result<(), SpecError> {
        let lec = &self.lecture;
        if lec.n == 0 || lec.n > MAX_POINTS {
            return Err(SpecError::field("lecture.n", lec.n, "in 1..=65536"));
        }
        let [a, b] = lec.halton_pair;
        if a >= b || b >= 1024 {
            return Err(SpecError::field(
                "lecture.halton_pair",
                format!("[{a}, {b}]"),
                "a pair [a, b] with a < b < 1024",
            ));
        }
        if !(lec.artefact_factor.is_finite() && lec.artefact_factor > 0.0) {
            return Err(SpecError::field(
                "lecture.artefact_factor",
                lec.artefact_factor,
                "finite and positive",
            ));
        }
        Ok(())
    }

    /// Every sampler can be built and takes each point count it is asked for (a stratified
    /// sampler needs a perfect square), so a run never stops half-way on a sampler.
    fn validate_samplers(&self) -> Result<(), SpecError> {
        let counts = |field: &'static str, kinds: &[SamplerKind], ns: &[u64]| {
            for (index, k) in kinds.iter().enumerate() {
                for &n in ns {
                    k.validate_n(n).map_err(|e| {
                        SpecError::field(field, n, "a point count every sampler takes")
                            .with_hint(format!("sampler {index} ({}): {e}", k.id()))
                    })?;
                }
            }
            Ok(())
        };
        let mut ns = vec![self.n];
        ns.extend(&self.convergence.ns);
        counts("n", &self.sampler_kinds()?, &ns)?;
        let net_ns: Vec<u64> = self.nets.ms.iter().map(|&m| 1u64 << m).collect();
        counts("nets.ms", &self.sampler_kinds()?, &net_ns)?;
        counts(
            "projections.n",
            &self.projection_kinds()?,
            &[self.projections.n],
        )
    }

    /// The samplers of the discrepancy table, spectra, stratification and convergence (default:
    /// every sampler and randomisation).
    pub fn sampler_kinds(&self) -> Result<Vec<SamplerKind>, SpecError> {
        resolve("samplers", &self.samplers, SamplerKind::catalog())
    }

    /// The samplers of the projection study (default: independent, Halton none/offset/permute/owen,
    /// Sobol owen, PMJ02).
    pub fn projection_kinds(&self) -> Result<Vec<SamplerKind>, SpecError> {
        let mut default = vec![SamplerKind::Independent];
        default.extend(HaltonRandomize::ALL.map(|randomize| SamplerKind::Halton { randomize }));
        default.push(SamplerKind::Sobol {
            randomize: SobolRandomize::Owen,
        });
        default.push(SamplerKind::Pmj02);
        resolve("projections.samplers", &self.projections.samplers, default)
    }
}

/// The samplers of list `field`, or `default` when the spec leaves it out.
fn resolve(
    field: &'static str,
    list: &Option<Vec<SamplerSpec>>,
    default: Vec<SamplerKind>,
) -> Result<Vec<SamplerKind>, SpecError> {
    let Some(list) = list else {
        return Ok(default);
    };
    list.iter()
        .enumerate()
        .map(|(index, s)| {
            SamplerKind::from_spec(s).map_err(|e| {
                SpecError::field(field, &s.sampler, "a sampler that can be built")
                    .with_hint(format!("entry {index}: {e}"))
            })
        })
        .collect()
}
