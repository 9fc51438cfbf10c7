//! Building samplers from names: [`SamplerKind`] (validated) and the enum-dispatch [`AnySampler`].

use super::{
    Cmj, Halton, HaltonRandomize, Independent, Lhs, Naive, Pmj02, Sampler, Sobol, SobolRandomize,
    Stratified, ZSobol, pmj02, radical_inverse,
};
use glam::{DVec2, UVec2};
use serde::{Deserialize, Serialize};

/// Sampler names accepted by [`SamplerKind::parse`].
pub const SAMPLER_NAMES: &str =
    "independent, naive, grid, stratified, lhs, cmj, pmj02, halton, sobol, zsobol";

/// Dimension limit of the samplers that have no structural limit (memory sanity for point sets).
pub const GENERIC_MAX_DIMS: u32 = 1 << 16;

/// Errors building a sampler or a point set: each names the bad value and the limit.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SamplerError {
    /// The sampler name is not known.
    #[error("unknown sampler '{0}'; known samplers: {SAMPLER_NAMES}")]
    UnknownSampler(String),
    /// The randomisation name is not known for this sampler.
    #[error("unknown randomisation '{name}' for sampler '{sampler}'; choose one of: {choices}")]
    UnknownRandomize {
        /// Sampler.
        sampler: String,
        /// The bad name.
        name: String,
        /// Valid names.
        choices: &'static str,
    },
    /// A randomisation was given to a sampler that has none.
    #[error("sampler '{sampler}' takes no randomisation (got '{name}'); only halton and sobol do")]
    NoRandomize {
        /// Sampler.
        sampler: String,
        /// The given name.
        name: String,
    },
    /// Strata were given to a sampler that has none.
    #[error(
        "sampler '{sampler}' takes no strata (got {nx}x{ny}); only grid, stratified and cmj do"
    )]
    NoStrata {
        /// Sampler.
        sampler: String,
        /// Given columns.
        nx: u32,
        /// Given rows.
        ny: u32,
    },
    /// `n = 0`.
    #[error("n = 0: a point set needs at least 1 point")]
    ZeroPoints,
    /// `dims = 0`.
    #[error("dims = 0: a point set needs at least 1 dimension")]
    ZeroDims,
    /// Too many dimensions for this sampler.
    #[error("dims = {dims} is above the limit {limit} of sampler '{sampler}'")]
    TooManyDims {
        /// Sampler.
        sampler: String,
        /// Requested.
        dims: u64,
        /// Limit.
        limit: u32,
    },
    /// Too many points for this sampler.
    #[error("n = {n} is above the limit {limit} of sampler '{sampler}' ({why})")]
    TooManyPoints {
        /// Sampler.
        sampler: String,
        /// Requested.
        n: u64,
        /// Limit.
        limit: u64,
        /// Why the limit exists.
        why: &'static str,
    },
    /// Strata do not multiply to `n`.
    #[error(
        "sampler '{sampler}': n = {n} is not nx * ny for the strata {nx}x{ny} (nx * ny = {product})"
    )]
    StrataMismatch {
        /// Sampler.
        sampler: String,
        /// Requested points.
        n: u64,
        /// Columns.
        nx: u32,
        /// Rows.
        ny: u32,
        /// Their product.
        product: u64,
    },
    /// A strata dimension is zero.
    #[error("sampler '{sampler}': strata {nx}x{ny} must both be at least 1")]
    ZeroStrata {
        /// Sampler.
        sampler: String,
        /// Columns.
        nx: u32,
        /// Rows.
        ny: u32,
    },
    /// No strata given and `n` is not a perfect square.
    #[error(
        "sampler '{sampler}': n = {n} is not a perfect square, so default square strata do not fit; \
         give strata NXxNY with nx * ny = n (nearest squares: {below} and {above})"
    )]
    NotSquare {
        /// Sampler.
        sampler: String,
        /// Requested points.
        n: u64,
        /// Largest square below.
        below: u64,
        /// Smallest square above.
        above: u64,
    },
    /// The point set would be too large to hold in memory.
    #[error("point set of n * dims = {values} values is above the limit {limit}")]
    TooLarge {
        /// Requested values.
        values: u64,
        /// Limit.
        limit: u64,
    },
    /// Strata text could not be parsed.
    #[error("strata '{0}' is not of the form NXxNY (e.g. 32x32)")]
    BadStrata(String),
}

/// A sampler as written in a spec file or on the command line.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SamplerSpec {
    /// Sampler name (see [`SAMPLER_NAMES`]).
    pub sampler: String,
    /// Randomisation (halton: none|offset|permute|owen, default permute; sobol: none|xor|owen,
    /// default owen).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub randomize: Option<String>,
    /// Strata `[nx, ny]` for grid, stratified and cmj (default: square, `n` must be a square).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub strata: Option<[u32; 2]>,
}

/// Which sampler, with its discrete parameters; [`SamplerKind::build`] validates the rest.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", tag = "sampler")]
pub enum SamplerKind {
    /// [`Independent`].
    Independent,
    /// [`Naive`]: what not to do.
    Naive,
    /// Regular grid: [`Stratified`] without jitter.
    Grid {
        /// `[nx, ny]`; `None` = square.
        strata: Option<[u32; 2]>,
    },
    /// [`Stratified`] (jittered).
    Stratified {
        /// `[nx, ny]`; `None` = square.
        strata: Option<[u32; 2]>,
    },
    /// [`Lhs`].
    Lhs,
    /// [`Cmj`].
    Cmj {
        /// `[m, n]`; `None` = square.
        strata: Option<[u32; 2]>,
    },
    /// [`Pmj02`]: progressive multi-jittered (0,2) sequences.
    Pmj02,
    /// [`Halton`].
    Halton {
        /// Randomisation.
        randomize: HaltonRandomize,
    },
    /// [`Sobol`].
    Sobol {
        /// Randomisation.
        randomize: SobolRandomize,
    },
    /// [`ZSobol`]: one Owen-scrambled Sobol sequence over the image in permuted Morton order (a
    /// renderer's sampler: not in [`SamplerKind::catalog`], whose studies need independent
    /// replicates).
    #[serde(rename = "zsobol")]
    ZSobol,
}

/// Parse `"32x32"` into `[32, 32]`.
pub fn parse_strata(s: &str) -> Result<[u32; 2], SamplerError> {
    let bad = || SamplerError::BadStrata(s.to_string());
    let (a, b) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    Ok([
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    ])
}

impl SamplerKind {
    /// Parse a sampler name, optional randomisation and optional strata.
    pub fn parse(
        name: &str,
        randomize: Option<&str>,
        strata: Option<[u32; 2]>,
    ) -> Result<SamplerKind, SamplerError> {
        let name = name.trim().to_ascii_lowercase();
        let kind = match name.as_str() {
            "independent" | "random" => SamplerKind::Independent,
            "naive" => SamplerKind::Naive,
            "grid" => SamplerKind::Grid { strata },
            "stratified" | "jittered" => SamplerKind::Stratified { strata },
            "lhs" | "latin" => SamplerKind::Lhs,
            "cmj" => SamplerKind::Cmj { strata },
            "pmj02" | "pmj" => SamplerKind::Pmj02,
            "halton" => {
                let randomize = match randomize.map(|r| r.trim().to_ascii_lowercase()).as_deref() {
                    None | Some("permute") => HaltonRandomize::Permute,
                    Some("none") => HaltonRandomize::None,
                    Some("offset") => HaltonRandomize::Offset,
                    Some("owen") => HaltonRandomize::Owen,
                    Some(other) => {
                        return Err(SamplerError::UnknownRandomize {
                            sampler: name,
                            name: other.to_string(),
                            choices: "none, offset, permute, owen",
                        });
                    }
                };
                SamplerKind::Halton { randomize }
            }
            "sobol" => {
                let randomize = match randomize.map(|r| r.trim().to_ascii_lowercase()).as_deref() {
                    None | Some("owen") => SobolRandomize::Owen,
                    Some("none") => SobolRandomize::None,
                    Some("xor") => SobolRandomize::Xor,
                    Some(other) => {
                        return Err(SamplerError::UnknownRandomize {
                            sampler: name,
                            name: other.to_string(),
                            choices: "none, xor, owen",
                        });
                    }
                };
                SamplerKind::Sobol { randomize }
            }
            "zsobol" => SamplerKind::ZSobol,
            _ => return Err(SamplerError::UnknownSampler(name)),
        };
        if let (Some(r), false) = (
            randomize,
            matches!(kind, SamplerKind::Halton { .. } | SamplerKind::Sobol { .. }),
        ) {
            return Err(SamplerError::NoRandomize {
                sampler: kind.family().into(),
                name: r.to_string(),
            });
        }
        if let (Some([nx, ny]), None) = (strata, kind.strata_param()) {
            return Err(SamplerError::NoStrata {
                sampler: kind.family().into(),
                nx,
                ny,
            });
        }
        Ok(kind)
    }

    /// From a spec entry.
    pub fn from_spec(spec: &SamplerSpec) -> Result<SamplerKind, SamplerError> {
        SamplerKind::parse(&spec.sampler, spec.randomize.as_deref(), spec.strata)
    }

    /// The spec that parses back to this kind.
    pub fn to_spec(&self) -> SamplerSpec {
        let randomize = match self {
            SamplerKind::Halton { randomize } => Some(randomize.name().to_string()),
            SamplerKind::Sobol { randomize } => Some(randomize.name().to_string()),
            _ => None,
        };
        SamplerSpec {
            sampler: self.family().into(),
            randomize,
            strata: self.strata_param().flatten(),
        }
    }

    /// The sampler family name (`"halton"`).
    pub fn family(&self) -> &'static str {
        match self {
            SamplerKind::Independent => "independent",
            SamplerKind::Naive => "naive",
            SamplerKind::Grid { .. } => "grid",
            SamplerKind::Stratified { .. } => "stratified",
            SamplerKind::Lhs => "lhs",
            SamplerKind::Cmj { .. } => "cmj",
            SamplerKind::Pmj02 => "pmj02",
            SamplerKind::Halton { .. } => "halton",
            SamplerKind::Sobol { .. } => "sobol",
            SamplerKind::ZSobol => "zsobol",
        }
    }

    /// A short identifier usable as a file name: `"halton-permute"`, `"stratified"`.
    pub fn id(&self) -> String {
        match self {
            SamplerKind::Halton { randomize } => format!("halton-{}", randomize.name()),
            SamplerKind::Sobol { randomize } => format!("sobol-{}", randomize.name()),
            other => other.family().to_string(),
        }
    }

    fn strata_param(&self) -> Option<Option<[u32; 2]>> {
        match self {
            SamplerKind::Grid { strata }
            | SamplerKind::Stratified { strata }
            | SamplerKind::Cmj { strata } => Some(*strata),
            _ => None,
        }
    }

    /// The largest number of dimensions this sampler supports in point sets.
    pub fn max_dims(&self) -> u32 {
        match self {
            SamplerKind::Naive => Naive::MAX_DIMS,
            SamplerKind::Halton { .. } => radical_inverse::PRIME_COUNT as u32,
            SamplerKind::Sobol { .. } => Sobol::MAX_DIMS,
            _ => GENERIC_MAX_DIMS,
        }
    }

    /// The largest number of points (samples per pixel, a `u32` in [`Sampler::samples_per_pixel`])
    /// and why. Sample *indices* can go further: [`SamplerKind::max_index`].
    pub fn max_points(&self) -> (u64, &'static str) {
        match self {
            SamplerKind::Naive => (Naive::PERIOD, "period of minstd_rand0"),
            SamplerKind::Sobol { .. } => (
                u32::MAX as u64,
                "a set or pixel holds a u32 count of points; indices run to 2^64 - 1",
            ),
            SamplerKind::Pmj02 => (pmj02::MAX_POINTS, pmj02::LIMIT_WHY),
            _ => (u32::MAX as u64, "the sample index is a u32"),
        }
    }

    /// The largest sample index (of [`Sampler::start`], a `u64`) at which the sampler's own
    /// construction and guarantees hold, and why; past it values are the stated padding.
    pub fn max_index(&self) -> (u64, &'static str) {
        match self {
            SamplerKind::Independent => (u64::MAX, "keyed by the u64 index: every index"),
            SamplerKind::Naive => (
                Naive::PERIOD - 1,
                "period of minstd_rand0: later indices repeat earlier ones",
            ),
            SamplerKind::Sobol { .. } => (
                u64::MAX,
                "64-bit direction numbers: 2^64 distinct points, 53 digits kept",
            ),
            SamplerKind::Halton { .. } => (
                1 << 38,
                "indices are reduced modulo b^(n_b) > 2^38 (the smallest over the bases)",
            ),
            SamplerKind::ZSobol => (
                u32::MAX as u64,
                "global index = round, Morton code (2^16 x 2^16 pixels) and sample bits in 64 bits",
            ),
            SamplerKind::Pmj02 => (
                pmj02::MAX_POINTS - 1,
                "base sets end at 2^22 points; later indices get independent uniform values",
            ),
            _ => (
                u32::MAX as u64,
                "set permutations are on u32 indices; from 2^32 on, independent uniform values",
            ),
        }
    }

    /// Resolve the strata of a 2D-pattern sampler for `n` points.
    fn resolve_strata(&self, n: u64) -> Result<Option<(u32, u32)>, SamplerError> {
        let Some(strata) = self.strata_param() else {
            return Ok(None);
        };
        let sampler = self.family().to_string();
        match strata {
            Some([nx, ny]) => {
                if nx == 0 || ny == 0 {
                    return Err(SamplerError::ZeroStrata { sampler, nx, ny });
                }
                let product = nx as u64 * ny as u64;
                if product != n {
                    return Err(SamplerError::StrataMismatch {
                        sampler,
                        n,
                        nx,
                        ny,
                        product,
                    });
                }
                Ok(Some((nx, ny)))
            }
            None => {
                let r = n.isqrt();
                if r * r != n {
                    return Err(SamplerError::NotSquare {
                        sampler,
                        n,
                        below: r * r,
                        above: (r + 1) * (r + 1),
                    });
                }
                Ok(Some((r as u32, r as u32)))
            }
        }
    }

    /// Check `n` points (samples per pixel) against this sampler's limits.
    pub fn validate_n(&self, n: u64) -> Result<(), SamplerError> {
        if n == 0 {
            return Err(SamplerError::ZeroPoints);
        }
        let (limit, why) = self.max_points();
        if n > limit {
            return Err(SamplerError::TooManyPoints {
                sampler: self.id(),
                n,
                limit,
                why,
            });
        }
        self.resolve_strata(n).map(|_| ())
    }

    /// Check a dimension count against this sampler's limit.
    pub fn validate_dims(&self, dims: u64) -> Result<(), SamplerError> {
        if dims == 0 {
            return Err(SamplerError::ZeroDims);
        }
        if dims > self.max_dims() as u64 {
            return Err(SamplerError::TooManyDims {
                sampler: self.id(),
                dims,
                limit: self.max_dims(),
            });
        }
        Ok(())
    }

    /// Build the sampler with `spp` samples per pixel (points per set), randomised by `seed`.
    pub fn build(&self, spp: u64, seed: u64) -> Result<AnySampler, SamplerError> {
        self.validate_n(spp)?;
        let n = spp as u32;
        let strata = self.resolve_strata(spp)?;
        Ok(match *self {
            SamplerKind::Independent => AnySampler::Independent(Independent::new(n, seed)),
            SamplerKind::Naive => AnySampler::Naive(Naive::new(n)?),
            SamplerKind::Grid { .. } => {
                let (nx, ny) = strata.expect("resolved");
                AnySampler::Stratified(Stratified::new(nx, ny, false, seed)?)
            }
            SamplerKind::Stratified { .. } => {
                let (nx, ny) = strata.expect("resolved");
                AnySampler::Stratified(Stratified::new(nx, ny, true, seed)?)
            }
            SamplerKind::Lhs => AnySampler::Lhs(Lhs::new(n, seed)?),
            SamplerKind::Cmj { .. } => {
                let (m, k) = strata.expect("resolved");
                AnySampler::Cmj(Cmj::new(m, k, seed)?)
            }
            SamplerKind::Pmj02 => AnySampler::Pmj02(Pmj02::new(n, seed)?),
            SamplerKind::Halton { randomize } => {
                AnySampler::Halton(Halton::new(n, randomize, seed)?)
            }
            SamplerKind::Sobol { randomize } => AnySampler::Sobol(Sobol::new(n, randomize, seed)?),
            SamplerKind::ZSobol => AnySampler::ZSobol(ZSobol::new(n, seed)?),
        })
    }

    /// Every sampler and randomisation with default parameters, in report order.
    pub fn catalog() -> Vec<SamplerKind> {
        let mut v = vec![
            SamplerKind::Independent,
            SamplerKind::Naive,
            SamplerKind::Grid { strata: None },
            SamplerKind::Stratified { strata: None },
            SamplerKind::Lhs,
            SamplerKind::Cmj { strata: None },
            SamplerKind::Pmj02,
        ];
        v.extend(HaltonRandomize::ALL.map(|randomize| SamplerKind::Halton { randomize }));
        v.extend(SobolRandomize::ALL.map(|randomize| SamplerKind::Sobol { randomize }));
        v
    }
}

/// Any sampler, dispatched by `match` (no `dyn`): what [`SamplerKind::build`] returns.
#[derive(Clone, Debug)]
pub enum AnySampler {
    /// [`Independent`].
    Independent(Independent),
    /// [`Naive`].
    Naive(Naive),
    /// [`Stratified`] (grid or jittered).
    Stratified(Stratified),
    /// [`Lhs`].
    Lhs(Lhs),
    /// [`Cmj`].
    Cmj(Cmj),
    /// [`Pmj02`].
    Pmj02(Pmj02),
    /// [`Halton`].
    Halton(Halton),
    /// [`Sobol`].
    Sobol(Sobol),
    /// [`ZSobol`].
    ZSobol(ZSobol),
}

macro_rules! dispatch {
    ($self:expr, $s:ident => $body:expr) => {
        match $self {
            AnySampler::Independent($s) => $body,
            AnySampler::Naive($s) => $body,
            AnySampler::Stratified($s) => $body,
            AnySampler::Lhs($s) => $body,
            AnySampler::Cmj($s) => $body,
            AnySampler::Pmj02($s) => $body,
            AnySampler::Halton($s) => $body,
            AnySampler::Sobol($s) => $body,
            AnySampler::ZSobol($s) => $body,
        }
    };
}

impl Sampler for AnySampler {
    fn name(&self) -> String {
        dispatch!(self, s => s.name())
    }
    fn samples_per_pixel(&self) -> u32 {
        dispatch!(self, s => s.samples_per_pixel())
    }
    #[inline]
    fn start(&mut self, pixel: UVec2, index: u64) {
        dispatch!(self, s => s.start(pixel, index))
    }
    #[inline]
    fn next_1d(&mut self) -> f64 {
        dispatch!(self, s => s.next_1d())
    }
    #[inline]
    fn next_2d(&mut self) -> DVec2 {
        dispatch!(self, s => s.next_2d())
    }
    #[inline]
    fn next_pixel_2d(&mut self) -> DVec2 {
        dispatch!(self, s => s.next_pixel_2d())
    }
    fn fill(&mut self, pixel: UVec2, first: u64, dims: u32, out: &mut [f64]) {
        dispatch!(self, s => s.fill(pixel, first, dims, out))
    }
}
