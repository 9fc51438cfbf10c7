//! Keyed hashing for samplers: random-access permutations, unbiased-enough bounded integers, jitter,
//! and the stratum guard that keeps a jittered value inside its stratum after floating-point rounding.
//!
//! Everything here is a pure function of its arguments, which is what lets every sampler value be a
//! pure function of `(seed, pixel, index, dimension)`.

use crate::rng::{GOLDEN_GAMMA, derive, mix64};

/// Integer in `[0, n)` from 64 random bits by multiply-shift: `floor(bits * n / 2^64)`
/// (Lemire, "Fast random integer generation in an interval", ACM TOMACS 2019, without the rejection
/// step). The probability of any value differs from `1/n` by less than `n / 2^64` (below 2^-50 for
/// every `n` used here), far below anything a test of ours can resolve.
#[inline(always)]
pub fn below(bits: u64, n: u64) -> u64 {
    ((bits as u128 * n as u128) >> 64) as u64
}

/// A uniform double in `[0, 1)` with 53 random bits, the `i`-th value of the keyed stream `key`.
#[inline(always)]
pub fn unit(key: u64, i: u64) -> f64 {
    crate::rng::u64_to_unit(mix64(
        key.wrapping_add(i.wrapping_add(1).wrapping_mul(GOLDEN_GAMMA)),
    ))
}

/// 64 random bits, the `i`-th value of the keyed stream `key` (SplitMix64 evaluated at a counter).
#[inline(always)]
pub fn bits(key: u64, i: u64) -> u64 {
    mix64(key.wrapping_add(i.wrapping_add(1).wrapping_mul(GOLDEN_GAMMA)))
}

/// A uniform double in `[0, 1)` with 32 random bits: `bits / 2^32`. Used for jitter inside a
/// stratum so that `stratum + jitter` is exact in `f64` for every stratum index below 2^21.
#[inline(always)]
pub fn unit32(key: u64, i: u64) -> f64 {
    (bits(key, i) >> 32) as f64 * (1.0 / 4_294_967_296.0)
}

/// Element `i` of a keyed pseudo-random permutation of `[0, n)`, evaluated in O(1) expected time
/// and no memory (the idea of Kensler, "Correlated Multi-Jittered Sampling", Pixar TM 13-01, 2013,
/// also used by pbrt-v4's `PermutationElement`; this is our own round function).
///
/// Construction: a keyed bijection `f` on `w`-bit integers, `2^(w-1) < n <= 2^w`, built from
/// invertible steps (xor with a key, multiplication by an odd key mod 2^w, xor-shift right), applied
/// by *cycle walking*: `f(i), f(f(i)), ...` until the value falls below `n`. Because `f` is a
/// bijection of a finite set, the walk returns to `[0, n)` and the induced map is a bijection of
/// `[0, n)`; fewer than 2 steps are needed on average.
///
/// Guarantee used by the samplers: for a fixed key, `i -> permute(i, n, key)` is a bijection of
/// `[0, n)` (tested exhaustively for small `n`). It is not a uniformly random permutation; the
/// samplers only need the bijection (for stratification) and decorrelation between keys.
#[inline]
pub fn permute(i: u32, n: u32, key: u64) -> u32 {
    permute_words(i, n, mix64(key), mix64(key ^ GOLDEN_GAMMA))
}

/// [`permute`] with the two 64-bit key words given directly (already well mixed), for callers that
/// have a fresh hash at hand (Owen scrambling of Halton digits).
#[inline]
pub fn permute_words(i: u32, n: u32, a: u64, b: u64) -> u32 {
    if n <= 1 {
        return 0;
    }
    let w = 32 - (n - 1).leading_zeros();
    let mask = if w == 32 { u32::MAX } else { (1u32 << w) - 1 };
    let shift = w.div_ceil(2);
    let k = [a as u32, (a >> 32) as u32, b as u32, (b >> 32) as u32];
    let mut x = i & mask;
    loop {
        for r in 0..3 {
            x ^= k[r] & mask;
            x = x.wrapping_mul(k[r + 1] | 1) & mask;
            x ^= x >> shift;
        }
        x = x.wrapping_add(k[3]) & mask;
        x ^= x >> shift.div_ceil(2).max(1);
        if x < n {
            return x;
        }
    }
}

/// Padding past a set-based sampler's index range (stratified, LHS, CMJ at indices `>= 2^32`,
/// where their `u32` permutations end): an independent uniform value keyed by
/// `(key, index)`, so every `u64` index gets a value and none aliases an index below `2^32`.
#[inline(always)]
pub fn pad(key: u64, index: u64) -> f64 {
    unit(key ^ PAD_KEY, index)
}

/// Separates padding streams from the sampler's own streams of the same key.
const PAD_KEY: u64 = 0x7061_645f_7061_6421;

/// Key of dimension `dim` of the sample stream of `pixel_key` (distinct for 1D and 2D requests).
#[inline(always)]
pub fn dim_key(pixel_key: u64, dim: u32, two_d: bool) -> u64 {
    derive(pixel_key, ((dim as u64) << 1) | two_d as u64)
}

/// Encode a pixel as one 64-bit integer: `y << 32 | x`.
#[inline(always)]
pub fn pixel_id(pixel: glam::UVec2) -> u64 {
    ((pixel.y as u64) << 32) | pixel.x as u64
}

/// `x` moved by the fewest ulps needed so that `floor(x * n) == s` holds **in `f64` arithmetic**
/// (the way a user bins a value), with the result kept in `[0, 1)`.
///
/// A jittered value `(s + j) / n` with `j` close to 1 can round onto the next stratum's boundary; the
/// guard undoes that, so "one point per stratum" holds exactly for the values we return. It is a
/// no-op for all but a few values in 2^32.
#[inline]
pub fn keep_in_stratum(mut x: f64, n: u32, s: u32) -> f64 {
    let nf = n as f64;
    let sf = s as f64;
    // Bounded loops: each step moves one ulp; a handful suffice (the error is a few ulps at most).
    for _ in 0..64 {
        if (x * nf).floor() > sf || x >= 1.0 {
            x = x.next_down();
        } else if (x * nf).floor() < sf {
            x = x.next_up();
        } else {
            break;
        }
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permute_is_a_bijection() {
        for n in [
            1u32, 2, 3, 4, 5, 7, 8, 9, 16, 17, 31, 100, 255, 256, 257, 1000, 4096,
        ] {
            for key in [0u64, 1, 0xdead_beef, u64::MAX] {
                let mut seen = vec![false; n as usize];
                for i in 0..n {
                    let p = permute(i, n, key);
                    assert!(p < n);
                    assert!(!seen[p as usize], "n={n} key={key} repeats {p}");
                    seen[p as usize] = true;
                }
            }
        }
    }

    #[test]
    fn permute_depends_on_the_key() {
        let a: Vec<u32> = (0..64).map(|i| permute(i, 64, 1)).collect();
        let b: Vec<u32> = (0..64).map(|i| permute(i, 64, 2)).collect();
        assert_ne!(a, b);
        assert_ne!(a, (0..64).collect::<Vec<_>>());
    }

    #[test]
    fn permute_of_two_is_a_fair_coin() {
        // Over 4000 keys the swap frequency is binomial(4000, 1/2): sd 31.6; 6 sd bound
        // (false-alarm rate 2e-9).
        let swaps = (0..4000u64).filter(|&k| permute(0, 2, k) == 1).count() as f64;
        assert!((swaps - 2000.0).abs() < 6.0 * 31.7, "swaps {swaps}");
    }

    #[test]
    fn stratum_guard() {
        let x = (1000.0 + (1.0 - 2f64.powi(-53))) / 1001.0;
        let y = keep_in_stratum(x, 1001, 1000);
        assert!(y < 1.0 && (y * 1001.0).floor() == 1000.0);
        let z = keep_in_stratum(0.5, 4, 2);
        assert_eq!(z, 0.5);
        for s in 0..7 {
            let v = keep_in_stratum((s as f64 + 0.999_999_999_999_999_9) / 7.0, 7, s);
            assert_eq!((v * 7.0).floor() as u32, s);
        }
    }

    #[test]
    fn below_is_in_range() {
        assert_eq!(below(u64::MAX, 7), 6);
        assert_eq!(below(0, 7), 0);
    }
}
