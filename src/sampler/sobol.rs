//! The Sobol sequence (64-bit Joe-Kuo direction numbers, every `u64` index) with XOR and Owen
//! scrambling.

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

/// Direction numbers of every dimension: 32-bit `v_k` (bit 31 = 1/2) and the same numbers
/// bit-reversed (the fast path for indices below 2^32), and 64-bit `v_k` (bit 63 = 1/2) with their
/// reversals (every index). For `k < 32` the 64-bit numbers are the 32-bit ones shifted up by 32.
struct Directions {
    v: Vec<[u32; 32]>,
    rev: Vec<[u32; 32]>,
    v64: Vec<[u64; 64]>,
    rev64: Vec<[u64; 64]>,
}

fn directions() -> &'static Directions {
    static DIRS: OnceLock<Directions> = OnceLock::new();
    DIRS.get_or_init(|| {
        let text = include_str!("data/new-joe-kuo-6.1024.txt");
        let mut v64 = Vec::with_capacity(SOBOL_DIMS);
        v64.push(std::array::from_fn(|k| 1u64 << (63 - k)));
        for line in text
            .lines()
            .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        {
            let nums: Vec<u32> = line
                .split_whitespace()
                .map(|t| t.parse().expect("direction table"))
                .collect();
            let (s, a, m) = (nums[0] as usize, nums[1], &nums[2..]);
            let mut d = [0u64; 64];
            for k in 0..64 {
                d[k] = if k < s {
                    (m[k] as u64) << (63 - k)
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
            v64.push(d);
        }
        assert_eq!(v64.len(), SOBOL_DIMS, "direction table size");
        // v_(k+1) = m_(k+1) 2^(63-k) with m_(k+1) < 2^(k+1): for k < 32 the low 32 bits are zero and
        // the high half is the 32-bit direction number (the recurrence's shifts drop no bits there).
        let v: Vec<[u32; 32]> = v64
            .iter()
            .map(|d| std::array::from_fn(|k| (d[k] >> 32) as u32))
            .collect();
        let rev = v.iter().map(|d| d.map(u32::reverse_bits)).collect();
        let rev64 = v64.iter().map(|d| d.map(u64::reverse_bits)).collect();
        Directions { v, rev, v64, rev64 }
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

/// Dimension `dim < 1024` of the plain Sobol point `i`, as a 64-bit fraction (`x / 2^64`):
/// `x = XOR of v_k over the set bits k of i`, with the 64-bit direction numbers
/// `v_k = m_k 2^(64-k)` (`k = 1..64`). For `i < 2^32`, `sobol_u64(dim, i) >> 32 == sobol_u32(dim, i)`
/// and the low 32 bits are zero. The 64 x 64 generator matrix is upper triangular with a unit
/// diagonal, so the `2^64` indices give `2^64` distinct points in every dimension.
#[inline]
pub fn sobol_u64(dim: usize, i: u64) -> u64 {
    xor_directions64(&directions().v64[dim], i)
}

#[inline(always)]
fn xor_directions64(v: &[u64; 64], mut i: u64) -> u64 {
    let mut x = 0u64;
    while i != 0 {
        x ^= v[i.trailing_zeros() as usize];
        i &= i - 1;
    }
    x
}

/// The index `i0 < 2^32` whose plain point has the leading 32 digits `x32` in dimension `dim`
/// (the 32 x 32 generator matrix is unit upper triangular: solve from the last digit up).
#[inline]
fn index_of_leading_digits(dim: usize, x32: u32) -> u32 {
    let v = &directions().v[dim];
    let (mut y, mut i) = (x32, 0u32);
    // v_k's lowest set bit is bit 31 - k and it has no bits below: bit p of y is settled by v_(31-p)
    // once the v_k with k > 31 - p are removed.
    for p in 0..32 {
        if (y >> p) & 1 == 1 {
            let k = 31 - p;
            i |= 1 << k;
            y ^= v[k];
        }
    }
    i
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
/// integrands (Owen 1997). That is asymptotic: at practical N a digital shift can be lower (4-8x on
/// the 6D exponential product up to N = 2^24), a property of the integrand and these generator
/// matrices that exact variances reproduce (`study::convergence::scrambles::FINDING`).
///
/// **Limits.** Every `u64` index: 64-bit direction numbers `v_k = m_k 2^(64-k)` (Joe and Kuo's
/// `m_k`, extended by their recurrence to `k = 64`) give `2^64` distinct points per dimension, no
/// repeats; values keep the leading 53 digits, so indices past 2^53 can round onto a neighbour's
/// double. 1024 dimensions (from 1024 on, dimensions are padded with independent uniform values).
/// Below index 2^32 the values are those of the 32-bit construction, bit for bit (pinned in
/// `tests/sobol64.rs`): the 32 leading bits come from the sequence; for XOR the 21 bits below are
/// the mask's, for Owen they are random per point (the scramble of digits the index does not have).
///
/// **Owen scrambling past 2^32.** Digits 1-32 go through the 32-bit nested hash as below 2^32.
/// Digits 33-53 are scrambled by a flip tree keyed by the node (the original leading 32 digits,
/// then the digits above): along the all-zero path below a depth-32 node the flips are the 21
/// random bits that index `i0 < 2^32` (the one point with those leading digits) already uses, so the
/// points below 2^32 keep their values and stay consistent with the ones above; off that path a
/// second nested hash seeded by the node gives the flips (each digit's flip depends only on the
/// digits before it). So the map is one nested uniform scramble of all 53 digits, and every
/// elementary-interval count of the plain sequence is kept, at every index.
///
/// The low part of Owen values at index `>= 2^32` costs a 32-step solve for `i0` and two hashes per
/// dimension; XOR and plain values cost the same as below 2^32.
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
    index: u64,
    dim: u32,
}

/// 21 low bits.
const LOW_MASK: u64 = (1 << 21) - 1;

/// A 53-bit fraction as a double in `[0, 1)` (exact: the signed conversion is a single instruction).
#[inline(always)]
fn to_unit53(bits: u64) -> f64 {
    (bits as i64) as f64 * (1.0 / (1u64 << 53) as f64)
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
    fn low_bits(&self, dim: u32, index: u64) -> u64 {
        (hash::bits(self.low_key(dim / 3), index) >> (21 * (dim % 3))) & ((1 << 21) - 1)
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
        to_unit53(bits)
    }

    /// The value's 53 bits at an index `>= 2^32` from the bit-reversed 64-bit fraction `rev`.
    #[inline]
    fn bits64(&self, randomize: SobolRandomize, dim: u32, rev: u64, param: u64) -> u64 {
        match randomize {
            SobolRandomize::None => rev.reverse_bits() >> 11,
            SobolRandomize::Xor => (rev.reverse_bits() >> 11) ^ (param >> 11),
            SobolRandomize::Owen => self.owen_bits64(dim, rev, param),
        }
    }

    /// Owen-scrambled 53 bits at an index `>= 2^32` (see the type's docs, "Owen scrambling past
    /// 2^32"). `rev` is the reversed 64-bit plain fraction: digit 1 in bit 0.
    #[inline]
    fn owen_bits64(&self, dim: u32, rev: u64, param: u64) -> u64 {
        let top_rev = rev as u32;
        let top = owen_scramble_reversed(top_rev, param as u32) as u64;
        // The depth-32 node: the original leading digits, and the index below 2^32 that has them.
        let lead = top_rev.reverse_bits();
        let i0 = index_of_leading_digits(dim as usize, lead);
        // Digits 33..53, digit 33 in bit 0, and the flips along the all-zero path (the 21 low bits
        // point i0 uses, reversed into digit order).
        let r = (rev >> 32) & LOW_MASK;
        let zero_path = self.low_bits(dim, i0 as u64).reverse_bits() >> 43;
        // Digits 33 + t for t <= z (z = leading zero digits of the low part) have an all-zero prefix.
        let z = r.trailing_zeros().min(21);
        let on_path = (2u64 << z) - 1;
        let node_seed = mix64(derive(param, 1 << 33 | lead as u64)) as u32;
        let off_path = owen_hash_reversed(r as u32, node_seed) as u64;
        let scrambled = (((r ^ zero_path) & on_path) | (off_path & !on_path)) & LOW_MASK;
        (top << 21) | (scrambled.reverse_bits() >> 43)
    }

    #[inline]
    fn value(&self, index: u64, dim: u32) -> f64 {
        if dim >= Self::MAX_DIMS {
            return hash::unit(derive(self.pixel_key, dim as u64), index);
        }
        let Ok(index) = u32::try_from(index) else {
            let rev = xor_directions64(&directions().rev64[dim as usize], index);
            return to_unit53(self.bits64(self.randomize, dim, rev, self.dim_param(dim)));
        };
        let reversed = xor_directions(&directions().rev[dim as usize], index);
        let low = if self.randomize == SobolRandomize::Owen {
            self.low_bits(dim, index as u64)
        } else {
            0
        };
        Self::finish(self.randomize, reversed, self.dim_param(dim), low)
    }

    /// The fill loop for indices `>= 2^32` (no wrap inside): the same incremental update on the
    /// reversed 64-bit fractions.
    fn fill_loop64(&self, randomize: SobolRandomize, first: u64, d: usize, out: &mut [f64]) {
        let own = d.min(SOBOL_DIMS);
        let dirs = directions();
        let mut state: Vec<(u64, u64, [u64; 64])> = (0..own)
            .map(|k| {
                let r = &dirs.rev64[k];
                let mut prefix = [0u64; 64];
                let mut acc = 0u64;
                for (p, &v) in prefix.iter_mut().zip(r) {
                    acc ^= v;
                    *p = acc;
                }
                (xor_directions64(r, first), self.dim_param(k as u32), prefix)
            })
            .collect();
        let count = out.len() / d;
        for (p, point) in out.chunks_exact_mut(d).enumerate() {
            let index = first + p as u64;
            for (k, (x, (rev, param, _))) in point.iter_mut().zip(&state).enumerate() {
                *x = to_unit53(self.bits64(randomize, k as u32, *rev, *param));
            }
            if p + 1 < count {
                let c = (index.trailing_ones() as usize).min(63);
                for (rev, _, prefix) in state.iter_mut() {
                    *rev ^= prefix[c];
                }
            }
            for (k, x) in point.iter_mut().enumerate().skip(own) {
                *x = hash::unit(derive(self.pixel_key, k as u64), index);
            }
        }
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
    fn start(&mut self, pixel: UVec2, index: u64) {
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
    /// the result is bit-identical to the direct formula. Indices below 2^32 take the 32-bit loop,
    /// the others the 64-bit one; indices wrap at 2^64.
    fn fill(&mut self, pixel: UVec2, first: u64, dims: u32, out: &mut [f64]) {
        let d = dims as usize;
        if d == 0 {
            return;
        }
        self.start(pixel, first);
        let count = out.len() / d;
        let (mut at, mut rest) = (first, &mut out[..count * d]);
        while !rest.is_empty() {
            let left = rest.len() / d;
            let (n, wide) = match u32::try_from(at) {
                Ok(_) => (left.min(((1u64 << 32) - at) as usize), false),
                // Up to u64::MAX inclusive; what is left wraps to index 0.
                Err(_) => {
                    let room = u64::MAX - at;
                    let n = if left as u64 - 1 <= room {
                        left
                    } else {
                        room as usize + 1
                    };
                    (n, true)
                }
            };
            let (head, tail) = rest.split_at_mut(n * d);
            match (self.randomize, wide) {
                (SobolRandomize::None, false) => {
                    self.fill_loop(SobolRandomize::None, at as u32, d, head)
                }
                (SobolRandomize::Xor, false) => {
                    self.fill_loop(SobolRandomize::Xor, at as u32, d, head)
                }
                (SobolRandomize::Owen, false) => {
                    self.fill_loop(SobolRandomize::Owen, at as u32, d, head)
                }
                (r, true) => self.fill_loop64(r, at, d, head),
            }
            at = at.wrapping_add(n as u64);
            rest = tail;
        }
        self.index = first.wrapping_add(count as u64).wrapping_sub(1);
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
            s.start(UVec2::new(1, 2), i as u64);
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
