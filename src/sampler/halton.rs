//! The Halton sequence with four randomisations.

use super::hash::{self, pixel_id};
use super::owen_halton::OwenBatch;
use super::radical_inverse::{
    Base, DigitPermutations, PRIME_COUNT, bases, owen_numerator, radical_inverse_numerator, to_unit,
};
use super::{Sampler, SamplerError};
use crate::rng::{self, derive};
use glam::UVec2;

/// How a Halton sequence is randomised.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HaltonRandomize {
    /// The plain sequence `x_k(i) = Phi_(p_k)(i)`; identical for every seed and pixel.
    None,
    /// A random start: `x_k(i) = Phi_(p_k)(i + o)` with `o` uniform in `[0, 2^32)` per (seed, pixel),
    /// the same `o` in every dimension (the lecture's option 1). Keeps every artefact of the plain
    /// sequence, including the correlation of high-dimension pairs.
    Offset,
    /// Random digit permutations: an independent uniformly random permutation of the digits for each
    /// (dimension, digit position), trailing zero digits included (the lecture's option 2; pbrt-v4's
    /// `RandomizeStrategy::PermuteDigits`, PBRT 4th ed. §8.6.3).
    Permute,
    /// Owen scrambling: nested random permutations, each digit's permutation depending on the digits
    /// before it (Owen 1995; PBRT 4th ed. §8.6.4).
    Owen,
}

impl HaltonRandomize {
    /// All variants, in the order used by reports.
    pub const ALL: [HaltonRandomize; 4] = [
        HaltonRandomize::None,
        HaltonRandomize::Offset,
        HaltonRandomize::Permute,
        HaltonRandomize::Owen,
    ];

    /// The name used on the command line and in specs.
    pub fn name(self) -> &'static str {
        match self {
            HaltonRandomize::None => "none",
            HaltonRandomize::Offset => "offset",
            HaltonRandomize::Permute => "permute",
            HaltonRandomize::Owen => "owen",
        }
    }
}

/// The Halton sequence: dimension `k < 1024` of sample `i` is the radical inverse of `i` in the
/// `k`-th prime base (2, 3, 5, ..., 8161), randomised per [`HaltonRandomize`] (PBRT 4th ed. §8.6).
///
/// **Guarantees.** The first `b^m` points of dimension `k` fall one in each interval `[j b^-m,
/// (j+1) b^-m)`; the first `2^i 3^j` points of dimensions (0, 1) fall one in each `2^-i x 3^-j` box
/// (Chinese remainder theorem); both hold for all four randomisations and are tested exactly. The
/// star discrepancy is `O((log N)^d / N)`. Known weakness: pairs of high dimensions with close bases
/// (e.g. 29 and 31) are strongly correlated for `N` below about the product of the bases; random
/// digit permutations or Owen scrambling break the correlation, a start offset does not.
///
/// **Limits.** 1024 dimensions (dimensions from 1024 on are padded with independent uniform values
/// keyed by (seed, pixel, index, dimension)); index period `b^(n_b) > 2^38` per dimension (see
/// [`super::radical_inverse`]).
///
/// **Per-pixel decorrelation.** Each pixel (= replicate in point-set studies) gets its own
/// randomisation keyed by `hash(seed, pixel)` (random permutations, Owen seeds or start offset) and
/// uses the *first* `spp` indices of the sequence. pbrt-v4's `HaltonSampler` instead maps pixels to
/// disjoint indices of one globally randomised sequence, which needs the image resolution and makes
/// pixels share one randomisation. We hash because (1) the sampler needs no resolution, (2) pixel =
/// replicate is then an *independent* randomisation, which is what randomised-QMC error estimates
/// need, and (3) every pixel gets the best-stratified prefix of the sequence. The cost: permutation
/// tables are rebuilt when the pixel changes, lazily per dimension, `O(b * log_b(spp))` work per
/// (pixel, dimension); `None` is identical in every pixel, by definition. Within one realisation
/// the sample sequences of two pixels are related digit by digit (for `Permute` in base 2, by an
/// XOR); the scrambles are independent, so pixel *estimates* are independent (tested).
/// For `Permute`, evaluate a pixel's samples together (pixel-major order, one sampler clone per
/// thread): every switch to another pixel rebuilds the tables of the dimensions used.
#[derive(Clone, Debug)]
pub struct Halton {
    spp: u32,
    randomize: HaltonRandomize,
    seed_key: u64,
    pixel_key: u64,
    index: u64,
    dim: u32,
    offset: u64,
    /// Digit permutations per dimension, valid when the stamp equals `generation`.
    perms: Vec<(u64, DigitPermutations)>,
    generation: u64,
    /// Owen scrambling's batch buffers and numerator scratch (reused: no allocation once warm).
    owen: OwenBatch,
    owen_numerators: Vec<u64>,
}

impl Halton {
    /// Maximum number of dimensions with their own prime base.
    pub const MAX_DIMS: u32 = PRIME_COUNT as u32;

    /// A Halton sampler with `spp >= 1` samples per pixel (error [`SamplerError::ZeroPoints`]).
    pub fn new(spp: u32, randomize: HaltonRandomize, seed: u64) -> Result<Halton, SamplerError> {
        if spp == 0 {
            return Err(SamplerError::ZeroPoints);
        }
        let seed_key = rng::key(seed, "halton", randomize as u64);
        let mut h = Halton {
            spp,
            randomize,
            seed_key,
            pixel_key: 0,
            index: 0,
            dim: 0,
            offset: 0,
            perms: Vec::new(),
            generation: 0,
            owen: OwenBatch::default(),
            owen_numerators: Vec::new(),
        };
        h.set_pixel(UVec2::ZERO);
        Ok(h)
    }

    /// The randomisation.
    pub fn randomize(&self) -> HaltonRandomize {
        self.randomize
    }

    fn set_pixel(&mut self, pixel: UVec2) {
        let key = derive(self.seed_key, pixel_id(pixel));
        if key != self.pixel_key || self.generation == 0 {
            self.pixel_key = key;
            self.generation += 1;
            self.offset = match self.randomize {
                HaltonRandomize::Offset => hash::bits(key, u64::MAX) >> 32,
                _ => 0,
            };
        }
    }

    /// Make sure the permutation tables of `dim` are valid for this pixel and cover `index`.
    #[inline]
    fn ensure_perm(&mut self, base: &Base, dim: usize, index: u64) {
        if self.perms.len() <= dim {
            self.perms
                .resize_with(dim + 1, || (0, DigitPermutations::default()));
        }
        let (stamp, p) = &mut self.perms[dim];
        if *stamp != self.generation || !p.covers(index) {
            // Grow geometrically when the same pixel asks for more (amortised O(1) per index).
            let need = index.saturating_add(1).max(self.spp as u64);
            let covered = if *stamp == self.generation {
                need.saturating_mul(2)
            } else {
                need
            };
            p.rebuild(base, derive(self.pixel_key, dim as u64), covered);
            *stamp = self.generation;
        }
    }

    /// Dimension `dim` of sample `index` of the current pixel.
    #[inline]
    fn value(&mut self, index: u64, dim: u32) -> f64 {
        if dim >= Self::MAX_DIMS {
            return hash::unit(derive(self.pixel_key, dim as u64), index);
        }
        let base = &bases()[dim as usize];
        let numerator = match self.randomize {
            HaltonRandomize::None => radical_inverse_numerator(base, index),
            HaltonRandomize::Offset => {
                radical_inverse_numerator(base, index.wrapping_add(self.offset))
            }
            HaltonRandomize::Permute => {
                let i = base.reduce(index);
                self.ensure_perm(base, dim as usize, i);
                self.perms[dim as usize].1.numerator(base, i)
            }
            HaltonRandomize::Owen => {
                owen_numerator(base, base.reduce(index), derive(self.pixel_key, dim as u64))
            }
        };
        to_unit(numerator, base)
    }
}

impl Halton {
    /// Numerator of index `j` (a multiple of `b^G`) without its first digit group's contribution:
    /// the part of `N` that stays constant while the first group counts up.
    #[inline]
    fn high_part(&self, base: &Base, dim: usize, j: u64) -> u64 {
        if self.randomize == HaltonRandomize::Permute {
            let p = &self.perms[dim].1;
            p.numerator(base, j) - p.group0(0)
        } else {
            radical_inverse_numerator(base, j)
        }
    }

    /// Fill for `None`, `Offset` and `Permute` with consecutive indices: the first digit group is a
    /// counter, so `N(i) = T_0[i mod b^G] + H(i - i mod b^G)` costs one table load and one add, and
    /// `H` is recomputed once per `b^G` points. Exact integer arithmetic: bit-identical to the
    /// direct formula. Base 2 uses the direct formula (a bit reversal).
    fn fill_incremental(&self, first: u64, d: usize, own: usize, out: &mut [f64]) {
        let bases = bases();
        let start = first + self.offset;
        let permute = self.randomize == HaltonRandomize::Permute;
        // Indices stay below 2^33 < every period (> 2^38): no reduction needed. State per dimension:
        // base 2: (reversed index, XOR mask); others: (first-group counter, high part).
        let mut state: Vec<(u64, u64)> = bases[..own]
            .iter()
            .enumerate()
            .map(|(k, base)| {
                let c0 = start % base.group_size;
                if base.b == 2 {
                    // (reversed bits of the index, the permutation's XOR mask = N(0))
                    let mask = if permute {
                        self.perms[k].1.numerator(base, 0)
                    } else {
                        0
                    };
                    (radical_inverse_numerator(base, start), mask)
                } else {
                    (c0, self.high_part(base, k, start - c0))
                }
            })
            .collect();
        for (p, point) in out.chunks_exact_mut(d).enumerate() {
            let i = start + p as u64;
            for (k, ((x, base), (c0, high))) in point
                .iter_mut()
                .zip(&bases[..own])
                .zip(state.iter_mut())
                .enumerate()
            {
                let numerator = if base.b == 2 {
                    // Reversed counter: i -> i + 1 flips bits 0..=c (c = trailing ones of i), which
                    // are the top c + 1 of the reversed field.
                    let n = *c0 ^ *high;
                    let c = i.trailing_ones();
                    *c0 ^= ((2u64 << c) - 1) << (base.digits - 1 - c.min(base.digits - 1));
                    n
                } else {
                    if *c0 == base.group_size {
                        *c0 = 0;
                        *high = self.high_part(base, k, i);
                    }
                    let low = if permute {
                        self.perms[k].1.group0(*c0)
                    } else {
                        base.identity_group0(*c0)
                    };
                    *c0 += 1;
                    low + *high
                };
                *x = to_unit(numerator, base);
            }
            for (k, x) in point.iter_mut().enumerate().skip(own) {
                *x = hash::unit(derive(self.pixel_key, k as u64), first + p as u64);
            }
        }
    }
}

impl Halton {
    /// Fill for `Owen`: dimension by dimension, base 2 by a branch-free loop (vector code on AVX2,
    /// `owen_halton::base2_numerators`, which takes `u64` indices, so past 2^32 too), other bases
    /// by [`OwenBatch`] (consecutive indices in lockstep with a shared top of the scrambling tree),
    /// bit-identical to [`owen_numerator`]. `fill` calls it only for indices below 2^33, below
    /// every period, so no index needs reducing.
    fn fill_owen(&mut self, first: u64, d: usize, own: usize, out: &mut [f64]) {
        let count = out.len() / d;
        let mut nums = std::mem::take(&mut self.owen_numerators);
        nums.clear();
        nums.resize(count, 0);
        for (k, base) in bases()[..own].iter().enumerate() {
            let key = derive(self.pixel_key, k as u64);
            if base.b == 2 {
                super::owen_halton::base2_numerators(base, key, first, &mut nums);
            } else {
                self.owen.numerators(base, key, first, &mut nums);
            }
            for (point, &n) in out.chunks_exact_mut(d).zip(&nums) {
                point[k] = to_unit(n, base);
            }
        }
        if own < d {
            for (p, point) in out.chunks_exact_mut(d).enumerate() {
                let index = first + p as u64;
                for (k, x) in point.iter_mut().enumerate().skip(own) {
                    *x = hash::unit(derive(self.pixel_key, k as u64), index);
                }
            }
        }
        self.owen_numerators = nums;
    }
}

impl Sampler for Halton {
    fn name(&self) -> String {
        format!("halton-{}", self.randomize.name())
    }
    fn samples_per_pixel(&self) -> u32 {
        self.spp
    }
    fn start(&mut self, pixel: UVec2, index: u64) {
        self.set_pixel(pixel);
        self.index = index;
        self.dim = 0;
    }
    #[inline]
    fn next_1d(&mut self) -> f64 {
        let v = self.value(self.index, self.dim);
        self.dim = self.dim.saturating_add(1);
        v
    }

    /// The fast paths below cover indices (with the offset) below 2^33, where no index reaches a
    /// period; a fill going past 2^33 takes the definition's path (`start` per point), whose
    /// `value` reduces every index modulo the period.
    fn fill(&mut self, pixel: UVec2, first: u64, dims: u32, out: &mut [f64]) {
        let d = dims as usize;
        if d == 0 {
            return;
        }
        let count = out.len() / d;
        let end = first
            .checked_add(self.offset)
            .and_then(|s| s.checked_add(count as u64));
        if end.is_none_or(|e| e > 1 << 33) {
            super::fill_by_start(self, pixel, first, dims, out);
            return;
        }
        self.set_pixel(pixel);
        let last = first + count.saturating_sub(1) as u64;
        let bases = bases();
        let own = d.min(PRIME_COUNT);
        if self.randomize == HaltonRandomize::Permute {
            for (k, base) in bases.iter().enumerate().take(own) {
                // Reduced indices of this fill are at most min(last, period - 1).
                self.ensure_perm(base, k, last.min(base.period - 1));
            }
        }
        if self.randomize == HaltonRandomize::Owen {
            self.fill_owen(first, d, own, out);
        } else {
            self.fill_incremental(first, d, own, out);
        }
        self.index = (first + count as u64).wrapping_sub(1);
        self.dim = dims;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_halton_matches_the_definition() {
        // Phi_2: 0, 1/2, 1/4, 3/4, 1/8, ...; Phi_3: 0, 1/3, 2/3, 1/9, 4/9, 7/9, 2/9, ...
        let mut h = Halton::new(8, HaltonRandomize::None, 0).unwrap();
        let expect = [
            (0.0, 0.0),
            (0.5, 1.0 / 3.0),
            (0.25, 2.0 / 3.0),
            (0.75, 1.0 / 9.0),
            (0.125, 4.0 / 9.0),
            (0.625, 7.0 / 9.0),
            (0.375, 2.0 / 9.0),
            (0.875, 5.0 / 9.0),
        ];
        for (i, &(x, y)) in expect.iter().enumerate() {
            h.start(UVec2::new(5, 6), i as u64);
            let p = h.next_2d();
            assert_eq!(p.x, x);
            assert!((p.y - y).abs() < 1e-14, "{i}: {} vs {y}", p.y);
        }
    }

    #[test]
    fn owen_fill_matches_the_definition_across_2_32() {
        // `fill` (batched numerators) against `start` + `next_1d` (the per-index definition).
        let mut a = Halton::new(64, HaltonRandomize::Owen, 9).unwrap();
        let mut b = a.clone();
        let pixel = UVec2::new(2, 5);
        for (first, count, dims) in [
            ((1u64 << 32) - 150, 300usize, 3u32),
            ((1 << 32) + 1, 100, 17),
            ((1 << 33) - 200, 200, 2),
        ] {
            let mut out = vec![0.0; count * dims as usize];
            a.fill(pixel, first, dims, &mut out);
            for (p, point) in out.chunks_exact(dims as usize).enumerate() {
                b.start(pixel, first + p as u64);
                for (k, &x) in point.iter().enumerate() {
                    let y = b.next_1d();
                    assert_eq!(
                        x.to_bits(),
                        y.to_bits(),
                        "index {} dim {k}",
                        first + p as u64
                    );
                }
            }
        }
    }
}

/// Pinned values: a hash of the bit patterns of a few thousand Owen-scrambled (and other) Halton
/// values, computed from the implementation as of the commit that added this test, so that a
/// faster implementation can be proved to give bit-identical points.
#[cfg(test)]
mod pinned {
    use super::*;
    use crate::rng::mix64;
    use crate::sampler::radical_inverse::{base, owen_numerator};

    fn fold(h: u64, v: u64) -> u64 {
        mix64(h ^ v).wrapping_add(0x9E37_79B9_7F4A_7C15)
    }

    /// Fill and next_1d values over seeds, pixels, dimension counts and start indices up to 2^32 - 1.
    fn sampler_hash(randomize: HaltonRandomize) -> u64 {
        let mut h = 0u64;
        for seed in [0u64, 1, 0xdead_beef] {
            let mut s = Halton::new(64, randomize, seed).unwrap();
            for pixel in [UVec2::ZERO, UVec2::new(3, 7)] {
                for dims in [1u32, 2, 3, 16, 41] {
                    for first in [0u64, 5, 1000, 123_456, (1 << 31) + 7, u32::MAX as u64 - 9] {
                        let count = 10usize;
                        let mut out = vec![0.0; count * dims as usize];
                        s.fill(pixel, first, dims, &mut out);
                        for v in &out {
                            h = fold(h, v.to_bits());
                        }
                    }
                }
                for index in [0u64, 77, 99_999, u32::MAX as u64] {
                    s.start(pixel, index);
                    for _ in 0..1030 {
                        h = fold(h, s.next_1d().to_bits());
                    }
                }
            }
        }
        h
    }

    #[test]
    fn owen_halton_values_are_pinned() {
        assert_eq!(
            sampler_hash(HaltonRandomize::Owen),
            14_964_177_500_077_757_880
        );
    }

    #[test]
    fn other_halton_values_are_pinned() {
        let got: Vec<u64> = [
            HaltonRandomize::None,
            HaltonRandomize::Offset,
            HaltonRandomize::Permute,
        ]
        .into_iter()
        .map(sampler_hash)
        .collect();
        assert_eq!(
            got,
            [
                2_858_054_715_688_942_516,
                9_278_635_198_644_191_495,
                7_079_946_644_942_322_474
            ]
        );
    }

    #[test]
    fn owen_numerators_are_pinned() {
        let mut h = 0u64;
        let mut x = 42u64;
        for dim in (0..PRIME_COUNT).step_by(7) {
            let b = base(dim);
            for _ in 0..8 {
                x = mix64(x.wrapping_add(1));
                let i = b.reduce(x >> (x % 40));
                h = fold(h, owen_numerator(b, i, mix64(x ^ 5)));
            }
        }
        // Was 11_242_833_925_298_428_900 until base 2's digits below 2^-32 became a nested
        // scramble past index 2^32 (`owen_low`): 7 of the 8 base-2 indices here are >= 2^32 and
        // move in those 16 digits only. Checked when changed: the old implementation with just
        // those 7 entries' low digits replaced by `owen_low` gives this hash; nothing else moved.
        assert_eq!(h, 14_458_459_203_332_743_773);
    }
}
