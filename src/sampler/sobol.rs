//! The Sobol sequence (32-bit, Joe-Kuo direction numbers) with XOR and Owen scrambling.

use super::hash::{self, pixel_id};
use super::radical_inverse::owen_hash_reversed;
use super::{Sampler, SamplerError};
use crate::rng::{self, derive, mix64};
use glam::UVec2;
use std::sync::OnceLock;

/// Number of Sobol dimensions with direction numbers (dimension 0 plus 1023 from Joe and Kuo).
pub const SOBOL_DIMS: usize = 1024;

/// How a Sobol sequence is randomised.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SobolRandomize {
    /// The plain sequence; identical for every seed and pixel.
    None,
    /// Random digital shift: `x XOR m` with a random mask `m` per (seed, pixel, dimension), on all 53
    /// bits of the value. Keeps the net property; a weak randomisation (every point moves the same way).
    Xor,
    /// Owen scrambling by a nested hash (Burley 2020), seeded per (seed, pixel, dimension).
    Owen,
}

impl SobolRandomize {
    /// All variants, in report order.
    pub const ALL: [SobolRandomize; 3] = [
        SobolRandomize::None,
        SobolRandomize::Xor,
        SobolRandomize::Owen,
    ];

    /// The name used on the command line and in specs.
    pub fn name(self) -> &'static str {
        match self {
            SobolRandomize::None => "none",
            SobolRandomize::Xor => "xor",
            SobolRandomize::Owen => "owen",
        }
    }
}

/// Direction numbers `v_k` (bit 31 = 1/2) of every dimension, and the same numbers bit-reversed.
struct Directions {
    v: Vec<[u32; 32]>,
    rev: Vec<[u32; 32]>,
}

fn directions() -> &'static Directions {
    static DIRS: OnceLock<Directions> = OnceLock::new();
    DIRS.get_or_init(|| {
        let text = include_str!("data/new-joe-kuo-6.1024.txt");
        let mut v = Vec::with_capacity(SOBOL_DIMS);
        v.push(std::array::from_fn(|k| 1u32 << (31 - k)));
        for line in text
            .lines()
            .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        {
            let nums: Vec<u32> = line
                .split_whitespace()
                .map(|t| t.parse().expect("direction table"))
                .collect();
            let (s, a, m) = (nums[0] as usize, nums[1], &nums[2..]);
            let mut d = [0u32; 32];
            for k in 0..32 {
                d[k] = if k < s {
                    m[k] << (31 - k)
                } else {
                    // V_k = V_(k-s) ^ (V_(k-s) >> s) ^ sum_(r=1..s-1) a_r V_(k-r)  (Joe and Kuo 2008, eq. 3).
                    let mut x = d[k - s] ^ (d[k - s] >> s);
                    for r in 1..s {
                        if (a >> (s - 1 - r)) & 1 == 1 {
                            x ^= d[k - r];
                        }
                    }
                    x
                };
            }
            v.push(d);
        }
        assert_eq!(v.len(), SOBOL_DIMS, "direction table size");
        let rev = v.iter().map(|d| d.map(u32::reverse_bits)).collect();
        Directions { v, rev }
    })
}

/// Dimension `dim < 1024` of the plain Sobol point `i`, as a 32-bit fraction (`x / 2^32`):
/// `x = XOR of v_k over the set bits k of i` (natural order, not Gray-code order).
#[inline]
pub fn sobol_u32(dim: usize, i: u32) -> u32 {
    xor_directions(&directions().v[dim], i)
}

/// The generator matrix `C` of Sobol dimension `dim < 1024` as its 32 columns (read-only, for net
/// analysis): column `k` is the direction number `v_k`, whose bit `31 - r` is entry `(r, k)` (row `r`
/// gives digit `2^-(r+1)`), so the plain point `i` is `C i` over GF(2). `None` past 1023.
pub fn sobol_generator_columns(dim: usize) -> Option<[u32; 32]> {
    directions().v.get(dim).copied()
}

#[inline(always)]
fn xor_directions(v: &[u32; 32], mut i: u32) -> u32 {
    let mut x = 0u32;
    while i != 0 {
        x ^= v[i.trailing_zeros() as usize];
        i &= i - 1;
    }
    x
}

/// The Sobol sequence (Sobol' 1967) in base 2 with the direction numbers of Joe and Kuo (2008,
/// `new-joe-kuo-6.21201`, first 1023 dimensions after the van der Corput dimension 0): dimension `k`
/// of point `i` is `XOR_j b_j(i) v_(k,j)` (PBRT 4th ed. §8.7).
///
/// **Guarantees.** Dimension 0 is the van der Corput sequence. Every block of `2^m` points starting at
/// a multiple of `2^m` is a `(t, m, s)`-net in base 2; dimensions (0, 1) form a (0, 2)-sequence, so the
/// first `2^m` points put exactly one point in every elementary interval of area `2^-m` (tested for
/// all three randomisations). XOR and Owen scrambling preserve the net property; Owen scrambling
/// makes every point uniform on `[0, 1)^d` and gives variance `O(N^-3 (log N)^(d-1))` for smooth
/// integrands (Owen 1997).
///
/// **Limits.** Index `< 2^32` (the trait's `u32` index; 32-bit direction numbers give 2^32 distinct
/// points per dimension, no repeats), 1024 dimensions (from 1024 on, dimensions are padded with
/// independent uniform values). The 32 leading bits come from the sequence; for XOR the 21 bits below
/// are the mask's, for Owen they are random per point (the scramble of digits the index does not
/// have), so values use all 53 bits of the mantissa.
///
/// **Per-pixel decorrelation.** Scrambling seeds are `hash(seed, pixel, dimension)` and every pixel
/// uses the first `spp` points (pbrt-v4's `PaddedSobolSampler` / `ZSobolSampler` hash seeds the same
/// way; its `SobolSampler` maps pixels into one global sequence instead, which needs the resolution).
/// See [`super::Halton`] for why we hash. `None` is identical in every pixel by definition.
#[derive(Clone, Debug)]
pub struct Sobol {
    spp: u32,
    randomize: SobolRandomize,
    seed_key: u64,
    pixel_key: u64,
    index: u32,
    dim: u32,
}

impl Sobol {
    /// Maximum number of dimensions with direction numbers.
    pub const MAX_DIMS: u32 = SOBOL_DIMS as u32;

    /// A Sobol sampler with `spp >= 1` samples per pixel (error [`SamplerError::ZeroPoints`]); the
    /// `u32` count keeps every index below the 2^32 limit of the 32-bit direction numbers.
    pub fn new(spp: u32, randomize: SobolRandomize, seed: u64) -> Result<Sobol, SamplerError> {
        if spp == 0 {
            return Err(SamplerError::ZeroPoints);
        }
        let seed_key = rng::key(seed, "sobol", randomize as u64);
        Ok(Sobol {
            spp,
            randomize,
            seed_key,
            pixel_key: derive(seed_key, 0),
            index: 0,
            dim: 0,
        })
    }

    /// The randomisation.
    pub fn randomize(&self) -> SobolRandomize {
        self.randomize
    }

    /// Scrambling parameter of one dimension for the current pixel: XOR mask or Owen seed.
    #[inline(always)]
    fn dim_param(&self, dim: u32) -> u64 {
        mix64(derive(self.pixel_key, dim as u64))
    }

    /// Key of the random low bits (below 2^-32) of Owen-scrambled dimensions `3g..3g+2`: one 64-bit
    /// hash per (point, group of three dimensions), 21 bits each.
    #[inline(always)]
    fn low_key(&self, group: u32) -> u64 {
        derive(self.pixel_key, (1u64 << 40) | group as u64)
    }

    #[inline(always)]
    fn low_bits(&self, dim: u32, index: u32) -> u64 {
        (hash::bits(self.low_key(dim / 3), index as u64) >> (21 * (dim % 3))) & ((1 << 21) - 1)
    }

    /// The value's 53 bits from the bit-reversed 32-bit Sobol fraction.
    #[inline(always)]
    fn finish(randomize: SobolRandomize, reversed: u32, param: u64, low: u64) -> f64 {
        let bits = match randomize {
            SobolRandomize::None => (reversed.reverse_bits() as u64) << 21,
            SobolRandomize::Xor => ((reversed.reverse_bits() as u64) << 21) ^ (param >> 11),
            SobolRandomize::Owen => {
                ((owen_scramble_reversed(reversed, param as u32) as u64) << 21) | low
            }
        };
        // bits < 2^53: the signed conversion is exact and a single instruction.
        (bits as i64) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    #[inline]
    fn value(&self, index: u32, dim: u32) -> f64 {
        if dim >= Self::MAX_DIMS {
            return hash::unit(derive(self.pixel_key, dim as u64), index as u64);
        }
        let reversed = xor_directions(&directions().rev[dim as usize], index);
        let low = if self.randomize == SobolRandomize::Owen {
            self.low_bits(dim, index)
        } else {
            0
        };
        Self::finish(self.randomize, reversed, self.dim_param(dim), low)
    }

    /// The fill loop for one randomisation (monomorphised so the match leaves the loop).
    #[inline(always)]
    fn fill_loop(&self, randomize: SobolRandomize, first: u32, d: usize, out: &mut [f64]) {
        let own = d.min(SOBOL_DIMS);
        let dirs = directions();
        // Per-dimension state: reversed x, scrambling parameter, prefix XORs of reversed directions.
        let mut state: Vec<(u32, u64, [u32; 32])> = (0..own)
            .map(|k| {
                let r = &dirs.rev[k];
                let mut prefix = [0u32; 32];
                let mut acc = 0u32;
                for (p, &v) in prefix.iter_mut().zip(r) {
                    acc ^= v;
                    *p = acc;
                }
                (xor_directions(r, first), self.dim_param(k as u32), prefix)
            })
            .collect();
        let low_keys: Vec<u64> = (0..own.div_ceil(3) as u32)
            .map(|g| self.low_key(g))
            .collect();
        let count = out.len() / d;
        for (p, point) in out.chunks_exact_mut(d).enumerate() {
            let index = first.wrapping_add(p as u32);
            for (g, (xs, st)) in point[..own].chunks_mut(3).zip(state.chunks(3)).enumerate() {
                let low = if randomize == SobolRandomize::Owen {
                    hash::bits(low_keys[g], index as u64)
                } else {
                    0
                };
                for (t, (x, (rev, param, _))) in xs.iter_mut().zip(st).enumerate() {
                    *x = Self::finish(randomize, *rev, *param, (low >> (21 * t)) & ((1 << 21) - 1));
                }
            }
            if p + 1 < count {
                let c = (index.trailing_ones() as usize).min(31);
                for (rev, _, prefix) in state.iter_mut() {
                    *rev ^= prefix[c];
                }
            }
            for (k, x) in point.iter_mut().enumerate().skip(own) {
                *x = hash::unit(derive(self.pixel_key, k as u64), index as u64);
            }
        }
    }
}

/// [`super::radical_inverse::owen_scramble_u32`] for an input that is already bit-reversed: one
/// reversal instead of three.
#[inline(always)]
fn owen_scramble_reversed(reversed: u32, seed: u32) -> u32 {
    owen_hash_reversed(reversed, seed).reverse_bits()
}

impl Sampler for Sobol {
    fn name(&self) -> String {
        format!("sobol-{}", self.randomize.name())
    }
    fn samples_per_pixel(&self) -> u32 {
        self.spp
    }
    fn start(&mut self, pixel: UVec2, index: u32) {
        self.pixel_key = derive(self.seed_key, pixel_id(pixel));
        self.index = index;
        self.dim = 0;
    }
    #[inline]
    fn next_1d(&mut self) -> f64 {
        let v = self.value(self.index, self.dim);
        self.dim = self.dim.saturating_add(1);
        v
    }

    /// Points `first..` in natural order, updated incrementally: going from `i` to `i + 1` flips bits
    /// `0..=c` of the index (`c` = trailing ones of `i`), so `x(i + 1) = x(i) XOR (v_0 ^ .. ^ v_c)`;
    /// the result is bit-identical to the direct formula.
    fn fill(&mut self, pixel: UVec2, first: u32, dims: u32, out: &mut [f64]) {
        let d = dims as usize;
        if d == 0 {
            return;
        }
        self.start(pixel, first);
        match self.randomize {
            SobolRandomize::None => self.fill_loop(SobolRandomize::None, first, d, out),
            SobolRandomize::Xor => self.fill_loop(SobolRandomize::Xor, first, d, out),
            SobolRandomize::Owen => self.fill_loop(SobolRandomize::Owen, first, d, out),
        }
        let count = out.len() / d;
        self.index = first.wrapping_add(count as u32).wrapping_sub(1);
        self.dim = dims;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_points_are_the_published_ones() {
        // Natural-order Sobol points, dimensions 0-2 (scipy's unscrambled `qmc.Sobol` lists the same
        // points in Gray-code order: its row r is our point r ^ (r >> 1)).
        let expect: [[f64; 3]; 8] = [
            [0.0, 0.0, 0.0],
            [0.5, 0.5, 0.5],
            [0.25, 0.75, 0.75],
            [0.75, 0.25, 0.25],
            [0.125, 0.625, 0.375],
            [0.625, 0.125, 0.875],
            [0.375, 0.375, 0.625],
            [0.875, 0.875, 0.125],
        ];
        let mut s = Sobol::new(8, SobolRandomize::None, 3).unwrap();
        for (i, e) in expect.iter().enumerate() {
            s.start(UVec2::new(1, 2), i as u32);
            let got = [s.next_1d(), s.next_1d(), s.next_1d()];
            assert_eq!(&got, e, "point {i}");
        }
    }

    #[test]
    fn generator_matrices_are_unit_triangular() {
        // m_k odd, so v_k has its lowest set bit at 2^(31-k): the generator matrix is upper triangular
        // with a unit diagonal, hence nonsingular (each dimension alone is a (0, 1)-sequence).
        for d in &directions().v {
            for (k, &v) in d.iter().enumerate() {
                assert_eq!(v.trailing_zeros() as usize, 31 - k);
            }
        }
    }
}
