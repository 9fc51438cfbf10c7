//! Correlated multi-jittered sampling (Kensler 2013).

use super::hash::{dim_key, keep_in_stratum, permute, pixel_id, unit32};
use super::stratified::stratified_1d;
use super::{Sampler, SamplerError};
use crate::rng::{self, derive};
use glam::{DVec2, UVec2};

/// Correlated multi-jittered sampling (Kensler, "Correlated Multi-Jittered Sampling", Pixar Technical
/// Memo 13-01, 2013), `N = m x n` samples.
///
/// Sample `i` is first shuffled to `s = pi(i)`, which selects the coarse cell (column `c = s mod m`,
/// row `r = s div m`). Inside the cell the point sits in sub-column `sigma_y(r)` of `n` and sub-row
/// `sigma_x(c)` of `m`, with one permutation `sigma_y` of `0..n` shared by all columns and one
/// `sigma_x` of `0..m` shared by all rows (the "correlation"), plus jitter:
/// `x = (c n + sigma_y(r) + u) / N`, `y = (r m + sigma_x(c) + v) / N`.
///
/// **Guarantees** (tested): one point in each of the `m x n` cells, and one point in each of the `N`
/// columns `[j/N, (j+1)/N)` and each of the `N` rows (the N-rooks / Latin property), so it is both
/// jittered and Latin. 1D requests fall back to 1D stratification; dimension pairs are padded with
/// independent keys as in [`super::Stratified`].
#[derive(Clone, Debug)]
pub struct Cmj {
    m: u32,
    n: u32,
    seed_key: u64,
    pixel_key: u64,
    index: u64,
    dim: u32,
}

impl Cmj {
    /// `m` columns by `n` rows (`spp = m n`): both at least 1 and `m n < 2^32`.
    pub fn new(m: u32, n: u32, seed: u64) -> Result<Cmj, SamplerError> {
        super::stratified::check_strata("cmj", m, n)?;
        let seed_key = rng::key(seed, "cmj", 0);
        Ok(Cmj {
            m,
            n,
            seed_key,
            pixel_key: derive(seed_key, 0),
            index: 0,
            dim: 0,
        })
    }

    #[inline]
    fn value_2d(&self, index: u64, dim: u32) -> DVec2 {
        let key = dim_key(self.pixel_key, dim, true);
        let Ok(index) = u32::try_from(index) else {
            return DVec2::new(super::hash::pad(key, index), super::hash::pad(!key, index));
        };
        let (m, n) = (self.m, self.n);
        let big = m * n;
        let s = permute(index, big, key);
        let (c, r) = (s % m, s / m);
        let sy = permute(r, n, derive(key, 1));
        let sx = permute(c, m, derive(key, 2));
        let (u, v) = (
            unit32(key, 2 * index as u64),
            unit32(key, 2 * index as u64 + 1),
        );
        let (fx, fy) = (c * n + sy, r * m + sx);
        let x = keep_in_stratum((fx as f64 + u) / big as f64, big, fx);
        let y = keep_in_stratum((fy as f64 + v) / big as f64, big, fy);
        // The coarse cell follows from the fine one in exact arithmetic; re-check it in f64 too.
        let x = keep_in_stratum(keep_in_stratum(x, m, c), big, fx);
        let y = keep_in_stratum(keep_in_stratum(y, n, r), big, fy);
        DVec2::new(x, y)
    }
}

impl Sampler for Cmj {
    fn name(&self) -> String {
        format!("cmj({}x{})", self.m, self.n)
    }
    fn samples_per_pixel(&self) -> u32 {
        self.m * self.n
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
            self.m * self.n,
            true,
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
