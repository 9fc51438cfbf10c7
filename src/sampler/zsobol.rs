//! ZSobol: one Owen-scrambled Sobol (0,2)-sequence over the whole image, pixels in Morton order
//! with randomly permuted base-4 digits (Ahmed and Wonka 2020; PBRT 4th ed. §8.7.7).

use super::hash::{self, pixel_id};
use super::radical_inverse::{owen_hash_reversed, owen_scramble_u32};
use super::{Sampler, SamplerError, sobol_u64};
use crate::rng::{self, derive, mix64};
use glam::{DVec2, UVec2};

/// Pixels per axis of the Morton square every image is placed in (its top-left corner at pixel 0).
pub const SQUARE_LOG2: u32 = 16;

/// The 24 permutations of `{0, 1, 2, 3}`.
const PERMS: [[u8; 4]; 24] = {
    let mut out = [[0u8; 4]; 24];
    let mut n = 0;
    let mut a = 0;
    while a < 4 {
        let mut b = 0;
        while b < 4 {
            let mut c = 0;
            while c < 4 {
                if a != b && b != c && a != c {
                    out[n] = [a, b, c, 6 - a - b - c];
                    n += 1;
                }
                c += 1;
            }
            b += 1;
        }
        a += 1;
    }
    out
};

/// Bits of `v < 2^16` spread to the even positions (bit k to bit 2k).
#[inline(always)]
fn spread(v: u32) -> u64 {
    let mut x = v as u64 & 0xffff;
    x = (x | (x << 8)) & 0x00ff_00ff;
    x = (x | (x << 4)) & 0x0f0f_0f0f;
    x = (x | (x << 2)) & 0x3333_3333;
    (x | (x << 1)) & 0x5555_5555
}

/// Morton (Z-order) code of a pixel of the `2^16 x 2^16` square: `x` in the even bits, `y` in the
/// odd ones, so the pixels of any aligned `2^k x 2^k` sub-square have consecutive codes.
#[inline(always)]
pub fn morton(x: u32, y: u32) -> u64 {
    spread(x) | (spread(y) << 1)
}

/// The ZSobol sampler (Ahmed and Wonka, "Screen-space blue-noise diffusion of Monte Carlo sampling
/// error via hierarchical ordering of pixels", SIGGRAPH Asia 2020; pbrt-v4's `ZSobolSampler`, PBRT
/// 4th ed. §8.7.7).
///
/// **Construction.** With `L = ceil(log2 spp)`, sample `i` of pixel `(x, y)` gets the global index
/// `g = morton(x, y) 2^L + i` (for `i < 2^L`; see the limits for more). The base-4 digits of `g`
/// (with a lone base-2 digit at the bottom when `L` is odd) are permuted from the top down: digit
/// `k` goes through one of the 24 permutations of `{0..3}`, chosen by a hash of the digits above it,
/// the dimension and the seed. Dimension pair `(2j, 2j + 1)` is then dimensions 0 and 1 of the Sobol
/// sequence at the permuted index, Owen-scrambled with seeds per (seed, dimension); a 1D request is
/// dimension 0 alone. Every pair thus comes from a (0, 2)-sequence, decorrelated from the other pairs
/// by its own digit permutations and scramble.
///
/// **Why it stays a (0, 2)-sequence.** The permutation of a digit depends only on the digits above
/// it, so the map `g -> g'` sends every aligned block of `4^k` (or `2 4^k`) indices onto an aligned
/// block of the same size; an aligned block of a (0, 2)-sequence in base 2 is a (0, m, 2)-net, and
/// Owen scrambling keeps nets. Hence (tested by counting, `tests/zsobol.rs`): each pixel's `2^L`
/// samples are a (0, L, 2)-net, every aligned `2^k x 2^k` group of pixels at `spp = 2^L` is a
/// (0, 2k + L, 2)-net, and so is a whole `2^k x 2^k` image. Neighbouring pixels get complementary
/// parts of one net, which is what makes the error blue-noise in screen space.
///
/// **No resolution needed.** pbrt-v4 sizes the Morton square to the image; here it is fixed at
/// `2^16 x 2^16` pixels. The pixels of a `2^k x 2^k` image at the origin have exactly the Morton
/// codes `[0, 4^k)`, an aligned prefix, so the guarantees above are the same; the extra zero digits
/// above are permuted too, which moves the image to another aligned block of the sequence. Pixels
/// past `2^16` on an axis fold into the square and key the seed with their tile, so every pixel is
/// valid. pbrt-v4 rounds `spp` up to a power of two; here a pixel uses the first `spp` of its `2^L`
/// indices, so any `spp` works (each pixel is then a prefix of a scrambled (0, 2)-sequence).
///
/// **Limits.** `spp <= 2^32 - 1`; sample index `i < 2^32` per pixel: indices `i >= 2^L` continue
/// above the whole square (`g = (i >> L) 2^(32 + L) + morton 2^L + (i mod 2^L)`, the next round over
/// the image), which fits 64 bits exactly for `i < 2^32`; from 2^32 on, values are independent
/// uniform padding. Dimensions: no limit (pairs are keyed by their index). Point-set replicates
/// (`pixel = (replicate, 0)`) are pixels of one randomisation, not independent randomisations,
/// so ZSobol is not in the point-set and convergence catalog: it is a renderer's sampler.
#[derive(Clone, Debug)]
pub struct ZSobol {
    spp: u32,
    /// `L = ceil(log2 spp)`.
    log2_block: u32,
    seed_key: u64,
    /// Key of the current pixel's tile of the Morton square (the seed for pixels inside it).
    tile_key: u64,
    morton: u64,
    pixel_key: u64,
    index: u64,
    dim: u32,
}

impl ZSobol {
    /// A ZSobol sampler with `spp >= 1` samples per pixel.
    pub fn new(spp: u32, seed: u64) -> Result<ZSobol, SamplerError> {
        if spp == 0 {
            return Err(SamplerError::ZeroPoints);
        }
        let seed_key = rng::key(seed, "zsobol", 0);
        let mut z = ZSobol {
            spp,
            log2_block: (spp as u64).next_power_of_two().trailing_zeros(),
            seed_key,
            tile_key: 0,
            morton: 0,
            pixel_key: 0,
            index: 0,
            dim: 0,
        };
        z.start(UVec2::ZERO, 0);
        Ok(z)
    }

    /// The global index of sample `index` of the current pixel, before the digit permutation, or
    /// `None` past the 64-bit range (`index >= 2^32`).
    #[inline]
    fn global_index(&self, index: u64) -> Option<u64> {
        let l = self.log2_block;
        let round = index >> l;
        if index >> 32 != 0 {
            return None;
        }
        let above = if round == 0 {
            0
        } else {
            round << (2 * SQUARE_LOG2 + l)
        };
        Some(above | (self.morton << l) | (index & ((1u64 << l) - 1)))
    }

    /// `g` with its digits permuted for dimension key `dkey`: base-4 digits at bit positions
    /// `low + 2t`, `low = L mod 2`, up to the top of the Morton square and the sample bits; a lone
    /// bottom bit when `L` is odd; digits above (the round of an index past `2^L`) are kept.
    #[inline]
    fn permute_digits(&self, g: u64, dkey: u64) -> u64 {
        let l = self.log2_block;
        let low = l & 1;
        let top = 2 * SQUARE_LOG2 + l; // bits below this are the square's and the sample's
        let mut out = if top >= 64 {
            0
        } else {
            g & !((1u64 << top) - 1)
        };
        let mut shift = top;
        while shift >= low + 2 {
            shift -= 2;
            let digit = ((g >> shift) & 3) as usize;
            let higher = g >> (shift + 2);
            let h = mix64(higher ^ dkey ^ (shift as u64).wrapping_mul(rng::GOLDEN_GAMMA));
            let p = ((h >> 32) * 24) >> 32;
            out |= (PERMS[p as usize][digit] as u64) << shift;
        }
        if low == 1 {
            // The base-2 digit: a flip keyed by all digits above it.
            out |= (g & 1) ^ (mix64((g >> 1) ^ dkey ^ 0x5a5a) & 1);
        }
        out
    }

    /// The scrambled 53-bit value of Sobol dimension `sd` (0 or 1) at index `s`, seed `seed`:
    /// digits 1-32 by the nested hash of [`owen_scramble_u32`], digits 33-53 by a second nested hash
    /// seeded by the depth-32 node (the original leading 32 digits), so all 53 digits form one nested
    /// (Owen) scramble.
    #[inline]
    fn owen_value(sd: usize, s: u64, seed: u64) -> f64 {
        let x = sobol_u64(sd, s);
        let lead = (x >> 32) as u32;
        let top = owen_scramble_u32(lead, seed as u32) as u64;
        let node_seed = mix64(derive(seed, lead as u64)) as u32;
        let low_rev = ((x as u32).reverse_bits()) & ((1 << 21) - 1);
        let low = (owen_hash_reversed(low_rev, node_seed) & ((1 << 21) - 1)).reverse_bits() >> 11;
        let bits = (top << 21) | low as u64;
        (bits as i64) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Permutation and scramble keys of the dimension pair (or 1D request) starting at `dim`.
    #[inline(always)]
    fn keys(&self, dim: u32, two_d: bool) -> (u64, u64) {
        let k = hash::dim_key(self.tile_key, dim, two_d);
        (mix64(k), mix64(k ^ rng::GOLDEN_GAMMA))
    }
}

impl Sampler for ZSobol {
    fn name(&self) -> String {
        "zsobol".into()
    }
    fn samples_per_pixel(&self) -> u32 {
        self.spp
    }
    fn start(&mut self, pixel: UVec2, index: u64) {
        let tile = UVec2::new(pixel.x >> SQUARE_LOG2, pixel.y >> SQUARE_LOG2);
        self.tile_key = derive(self.seed_key, pixel_id(tile));
        let m = (1u32 << SQUARE_LOG2) - 1;
        self.morton = morton(pixel.x & m, pixel.y & m);
        self.pixel_key = derive(self.tile_key, 1 << 40 | self.morton);
        self.index = index;
        self.dim = 0;
    }
    fn next_1d(&mut self) -> f64 {
        let (pkey, skey) = self.keys(self.dim, false);
        self.dim = self.dim.saturating_add(1);
        match self.global_index(self.index) {
            Some(g) => Self::owen_value(0, self.permute_digits(g, pkey), skey),
            None => hash::pad(derive(self.pixel_key, pkey), self.index),
        }
    }
    fn next_2d(&mut self) -> DVec2 {
        let (pkey, skey) = self.keys(self.dim, true);
        self.dim = self.dim.saturating_add(2);
        match self.global_index(self.index) {
            Some(g) => {
                let s = self.permute_digits(g, pkey);
                DVec2::new(
                    Self::owen_value(0, s, skey),
                    Self::owen_value(1, s, mix64(skey)),
                )
            }
            None => {
                let k = derive(self.pixel_key, pkey);
                DVec2::new(hash::pad(k, self.index), hash::pad(!k, self.index))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permutations_are_the_24_distinct_ones() {
        let mut all: Vec<[u8; 4]> = PERMS.to_vec();
        all.sort();
        all.dedup();
        assert_eq!(all.len(), 24);
        for p in PERMS {
            let mut q = p;
            q.sort();
            assert_eq!(q, [0, 1, 2, 3]);
        }
    }

    #[test]
    fn morton_interleaves() {
        assert_eq!(morton(0, 0), 0);
        assert_eq!(morton(1, 0), 1);
        assert_eq!(morton(0, 1), 2);
        assert_eq!(morton(3, 3), 15);
        assert_eq!(morton(0xffff, 0xffff), u32::MAX as u64);
    }

    #[test]
    fn digit_permutation_is_a_bijection_of_aligned_blocks() {
        for spp in [1u32, 2, 4, 8, 16] {
            let z = ZSobol::new(spp, 3).unwrap();
            let l = z.log2_block;
            // All indices of a 64-pixel prefix: the images are one aligned block.
            let n = 64u64 << l;
            let mut seen = vec![false; n as usize];
            let base = z.permute_digits(0, 99) & !(n - 1);
            for g in 0..n {
                let p = z.permute_digits(g, 99);
                assert_eq!(p & !(n - 1), base, "spp {spp}: block moved apart");
                assert!(!seen[(p - base) as usize]);
                seen[(p - base) as usize] = true;
            }
        }
    }
}
