//! Sample generators: every value is a pure function of `(seed, pixel, sample index, dimension)`.
//!
//! The same trait serves two uses:
//! - **point sets for integration studies**: a sampler built with `samples_per_pixel = N` gives an
//!   N-point set; `pixel = (replicate, 0)` selects an independent randomisation (replicate r);
//! - **per-pixel sampling in the renderer**: `start(pixel, index)` then `next_*` for each dimension.
//!
//! Calling `start` twice with the same `(pixel, index)`, in any order, gives identical values, so
//! parallel evaluation order never changes a result (pbrt-v4's `Sampler` contract, PBRT 4th ed. §8.3).
//!
//! Dimensions are consumed in call order: `next_1d` uses one, `next_2d` two. Samplers built on a 2D
//! pattern (grid, stratified, CMJ, PMJ02) give a 2D-stratified pair for `next_2d` and a 1D-stratified value
//! for `next_1d`, as pbrt does. A d-dimensional point set is `floor(d/2)` calls to `next_2d` and,
//! for odd `d`, one `next_1d` ([`Sampler::fill`]).
//!
//! Build samplers from names with [`SamplerKind`] (validated, `Result`), which gives an
//! [`AnySampler`]: an enum whose trait impl is a `match`, so hot loops have no dynamic dispatch.

use glam::{DVec2, UVec2};

mod cmj;
mod halton;
mod hash;
mod independent;
mod kind;
mod lhs;
mod naive;
mod owen_halton;
pub mod pmj02;
pub mod points;
pub mod radical_inverse;
mod sobol;
mod stratified;
pub mod zsobol;

pub use cmj::Cmj;
pub use halton::{Halton, HaltonRandomize};
pub use hash::permute;
pub use independent::Independent;
pub use kind::{
    AnySampler, GENERIC_MAX_DIMS, SAMPLER_NAMES, SamplerError, SamplerKind, SamplerSpec,
    parse_strata,
};
pub use lhs::Lhs;
pub use naive::Naive;
pub use pmj02::Pmj02;
pub use points::{PointSet, points};
pub use sobol::{SOBOL_DIMS, Sobol, SobolRandomize, sobol_generator_columns, sobol_u32, sobol_u64};
pub use stratified::Stratified;
pub use zsobol::ZSobol;

/// The most nearly square factorisation `nx * ny = n` with `nx <= ny` (for stratified-type
/// samplers at an arbitrary sample count; a prime n gives `1 x n`).
pub fn square_strata(n: u64) -> [u32; 2] {
    let mut nx = n.isqrt().max(1);
    while nx > 1 && !n.is_multiple_of(nx) {
        nx -= 1;
    }
    [nx as u32, (n / nx) as u32]
}

/// A generator of sample values in [0, 1).
pub trait Sampler: Clone + Send + Sync {
    /// Descriptive name with parameters, e.g. `"independent"`.
    fn name(&self) -> String;
    /// Number of samples per pixel (= points per set in integration studies).
    fn samples_per_pixel(&self) -> u32;
    /// Position the sampler at sample `index` of `pixel`, dimension 0.
    ///
    /// The index is 64-bit so that studies numbering points globally, and global-index samplers
    /// over a whole image ([`ZSobol`]), can go past 2^32. What a sampler gives past its own limit
    /// ([`SamplerKind::max_index`]) is stated on the sampler: Sobol and independent serve every
    /// index; set-based samplers (stratified, LHS, CMJ, PMJ02) give independent uniform padding
    /// beyond their sets' index range.
    fn start(&mut self, pixel: UVec2, index: u64);
    /// Next dimension's value in [0, 1).
    fn next_1d(&mut self) -> f64;
    /// Next two dimensions as a point in [0, 1)^2 (by default two calls of `next_1d`, x first;
    /// samplers that stratify pairs of dimensions jointly override it).
    #[inline]
    fn next_2d(&mut self) -> DVec2 {
        let x = self.next_1d();
        DVec2::new(x, self.next_1d())
    }
    /// The 2D sample used for the position inside the pixel (the first two dimensions by default).
    fn next_pixel_2d(&mut self) -> DVec2 {
        self.next_2d()
    }

    /// Write `out.len() / dims` consecutive `dims`-dimensional points of `pixel`, starting at sample
    /// index `first`, row-major (point `p` at `out[p * dims..]`).
    ///
    /// Point `i` is exactly what `start(pixel, i)` followed by `floor(dims / 2)` calls to `next_2d`
    /// and (odd `dims`) one `next_1d` gives; implementations may override this for speed but must
    /// stay bit-identical (tested for every sampler). Afterwards the sampler's position is
    /// unspecified: call `start` again.
    fn fill(&mut self, pixel: UVec2, first: u64, dims: u32, out: &mut [f64]) {
        fill_by_start(self, pixel, first, dims, out)
    }
}

/// [`Sampler::fill`] by its definition (`start`, then `next_2d` pairs and a last `next_1d`): the
/// default, and the fallback of samplers whose fast fill covers only part of the index range.
/// Indices wrap at 2^64.
pub(crate) fn fill_by_start<S: Sampler>(
    s: &mut S,
    pixel: UVec2,
    first: u64,
    dims: u32,
    out: &mut [f64],
) {
    let d = dims as usize;
    if d == 0 {
        return;
    }
    for (p, point) in out.chunks_exact_mut(d).enumerate() {
        s.start(pixel, first.wrapping_add(p as u64));
        let mut k = 0;
        while k + 1 < d {
            let v = s.next_2d();
            point[k] = v.x;
            point[k + 1] = v.y;
            k += 2;
        }
        if k < d {
            point[k] = s.next_1d();
        }
    }
}
