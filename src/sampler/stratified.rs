//! Regular grid and stratified (jittered) sampling, padded across dimensions.

use super::hash::{dim_key, keep_in_stratum, permute, pixel_id, unit32};
use super::{Sampler, SamplerError};
use crate::rng::{self, derive};
use glam::{DVec2, UVec2};

/// 1D stratified value: stratum `pi(index)` of `n` strata, jittered (or centred), where `pi` is a
/// keyed permutation of the sample indices. Shared by every sampler whose 2D pattern has no natural
/// 1D analogue (pbrt-v4 `StratifiedSampler::Get1D`, PBRT 4th ed. §8.5).
#[inline]
pub(crate) fn stratified_1d(key: u64, index: u64, n: u32, jitter: bool) -> f64 {
    let Ok(index) = u32::try_from(index) else {
        return super::hash::pad(key, index);
    };
    let s = permute(index, n, key);
    let j = if jitter {
        unit32(key, index as u64)
    } else {
        0.5
    };
    keep_in_stratum((s as f64 + j) / n as f64, n, s)
}

/// Check a strata count: both sides at least 1 and a product that fits a `u32` sample index.
pub(crate) fn check_strata(sampler: &str, nx: u32, ny: u32) -> Result<(), SamplerError> {
    if nx == 0 || ny == 0 {
        return Err(SamplerError::ZeroStrata {
            sampler: sampler.into(),
            nx,
            ny,
        });
    }
    let n = nx as u64 * ny as u64;
    if n > u32::MAX as u64 {
        return Err(SamplerError::TooManyPoints {
            sampler: sampler.into(),
            n,
            limit: u32::MAX as u64,
            why: "the sample index is a u32",
        });
    }
    Ok(())
}

/// Stratified sampling of `nx x ny` strata (`spp = nx * ny`): 2D requests put sample `i` in stratum
/// `pi(i)` of the grid, jittered uniformly inside it (or at its centre for the regular grid); 1D
/// requests stratify `[0, 1)` into `spp` intervals.
///
/// **Padding across dimensions.** Each dimension pair gets its own keyed permutation `pi` of the
/// sample indices, so the strata used by dimensions (2, 3) are unrelated to those of (0, 1), as
/// pbrt's `StratifiedSampler` does it (PBRT 4th ed. §8.5). Without padding, pairs would be perfectly
/// correlated.
///
/// **Guarantees.** Every 2D pattern of `spp` samples has exactly one point per stratum; every 1D
/// pattern one per interval (tested; values are nudged by a few ulps at most so that
/// `floor(x * nx)` in `f64` gives the stratum). Jittered variance for smooth 2D integrands falls as
/// `O(N^-2)` (vs `N^-1` for independent samples).
///
/// **Regular grid** (`jitter = false`): the centres of the strata, deterministic, identical in every
/// pixel: the aliasing counter-example. Its error on a function with frequencies near the grid's
/// does not fall with N as it should, and its spectrum is a lattice of spikes.
#[derive(Clone, Debug)]
pub struct Stratified {
    nx: u32,
    ny: u32,
    jitter: bool,
    seed_key: u64,
    pixel_key: u64,
    index: u64,
    dim: u32,
}

impl Stratified {
    /// `nx x ny` strata, jittered or not; both at least 1 ([`SamplerError::ZeroStrata`]) and
    /// `nx * ny < 2^32` ([`SamplerError::TooManyPoints`]).
    pub fn new(nx: u32, ny: u32, jitter: bool, seed: u64) -> Result<Stratified, SamplerError> {
        let sampler = if jitter { "stratified" } else { "grid" };
        check_strata(sampler, nx, ny)?;
        let seed_key = rng::key(seed, sampler, 0);
        Ok(Stratified {
            nx,
            ny,
            jitter,
            seed_key,
            pixel_key: derive(seed_key, 0),
            index: 0,
            dim: 0,
        })
    }

    /// The strata `(nx, ny)`.
    pub fn strata(&self) -> (u32, u32) {
        (self.nx, self.ny)
    }

    #[inline]
    fn value_2d(&self, index: u64, dim: u32) -> DVec2 {
        let key = dim_key(self.pixel_key, dim, true);
        let Ok(index) = u32::try_from(index) else {
            return DVec2::new(super::hash::pad(key, index), super::hash::pad(!key, index));
        };
        let s = permute(index, self.nx * self.ny, key);
        let (sx, sy) = (s % self.nx, s / self.nx);
        let (jx, jy) = if self.jitter {
            (
                unit32(key, 2 * index as u64),
                unit32(key, 2 * index as u64 + 1),
            )
        } else {
            (0.5, 0.5)
        };
        DVec2::new(
            keep_in_stratum((sx as f64 + jx) / self.nx as f64, self.nx, sx),
            keep_in_stratum((sy as f64 + jy) / self.ny as f64, self.ny, sy),
        )
    }
}

impl Sampler for Stratified {
    fn name(&self) -> String {
        format!(
            "{}({}x{})",
            if self.jitter { "stratified" } else { "grid" },
            self.nx,
            self.ny
        )
    }
    fn samples_per_pixel(&self) -> u32 {
        self.nx * self.ny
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
            self.nx * self.ny,
            self.jitter,
        );
        self.dim = self.dim.saturating_add(1);
        v
    }
    fn next_2d(&mut self) -> DVec2 {
        let v = self.value_2d(self.index, self.dim);
        self.dim = self.dim.saturating_add(2);
        v
    }
}
