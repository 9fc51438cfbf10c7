//! Latin hypercube sampling.

use super::hash::{dim_key, pixel_id};
use super::stratified::stratified_1d;
use super::{Sampler, SamplerError};
use crate::rng::{self, derive};
use glam::UVec2;

/// Latin hypercube sampling (McKay, Beckman and Conover 1979; PBRT 3rd ed. §7.3): with `N = spp`,
/// dimension `k` of sample `i` is `(pi_k(i) + u) / N` for an independent keyed permutation `pi_k` of
/// `0..N` per (seed, pixel, dimension) and a uniform jitter `u`.
///
/// **Guarantee.** In every dimension, each of the `N` intervals `[j/N, (j+1)/N)` holds exactly one
/// sample ("one per row and column" of any 2D projection; tested). Variance is never more than
/// `N/(N-1)` times that of independent sampling and removes the additive (main-effect) part of the
/// integrand's variance (Owen 1997), but 2D projections are not otherwise stratified.
#[derive(Clone, Debug)]
pub struct Lhs {
    spp: u32,
    seed_key: u64,
    pixel_key: u64,
    index: u64,
    dim: u32,
}

impl Lhs {
    /// `spp >= 1` samples per pixel ([`SamplerError::ZeroPoints`]).
    pub fn new(spp: u32, seed: u64) -> Result<Lhs, SamplerError> {
        if spp == 0 {
            return Err(SamplerError::ZeroPoints);
        }
        let seed_key = rng::key(seed, "lhs", 0);
        Ok(Lhs {
            spp,
            seed_key,
            pixel_key: derive(seed_key, 0),
            index: 0,
            dim: 0,
        })
    }
}

impl Sampler for Lhs {
    fn name(&self) -> String {
        "lhs".into()
    }
    fn samples_per_pixel(&self) -> u32 {
        self.spp
    }
    fn start(&mut self, pixel: UVec2, index: u64) {
        self.pixel_key = derive(self.seed_key, pixel_id(pixel));
        self.index = index;
        self.dim = 0;
    }
    fn next_1d(&mut self) -> f64 {
        let v = stratified_1d(
            dim_key(self.pixel_key, self.dim, false),
            self.index,
            self.spp,
            true,
        );
        self.dim = self.dim.saturating_add(1);
        v
    }
}
