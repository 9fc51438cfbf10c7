//! The one owner of randomness.
//!
//! Every random number in mcverify comes from a stream whose key is a hash of
//! `(seed, experiment label, index...)`. Work is cut into chunks whose size never depends on the
//! thread count, and chunk `c` always reads the stream keyed by `c`, so results are identical for any
//! `RAYON_NUM_THREADS`.
//!
//! Two kinds of stream:
//! - [`stream`]: a `rand_pcg::Pcg64Mcg` for sequential consumers (rejection sampling, shuffles);
//! - [`Counter`]: a counter-based generator (SplitMix64 evaluated at `key + i * gamma`), whose value
//!   `i` is a pure function of `(key, i)`, for vectorised loops and random access.

use rand_pcg::Pcg64Mcg;

/// The SplitMix64 increment (2^64 / golden ratio, odd).
pub const GOLDEN_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// SplitMix64's output function (Steele, Lea, Flood, "Fast splittable pseudorandom number
/// generators", OOPSLA 2014): a bijective 64-bit mixer with full avalanche.
#[inline(always)]
pub const fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// FNV-1a hash of a label: stable across platforms and Rust versions (unlike `std::hash`).
pub const fn hash_str(s: &str) -> u64 {
    let b = s.as_bytes();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut i = 0;
    while i < b.len() {
        h ^= b[i] as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
        i += 1;
    }
    h
}

/// Combine a key with one more index (order matters): `mix64(key + gamma * (index + 1))` chained
/// through another mix so that (a, b) and (b, a) give unrelated keys.
#[inline]
pub const fn derive(key: u64, index: u64) -> u64 {
    mix64(mix64(key ^ GOLDEN_GAMMA).wrapping_add(index.wrapping_add(1).wrapping_mul(GOLDEN_GAMMA)))
}

/// Key of the stream `(seed, experiment, index)`.
#[inline]
pub const fn key(seed: u64, experiment: &str, index: u64) -> u64 {
    derive(derive(seed, hash_str(experiment)), index)
}

/// A sequential PCG stream for `(seed, experiment, index)`.
pub fn stream(seed: u64, experiment: &str, index: u64) -> Pcg64Mcg {
    stream_from_key(key(seed, experiment, index))
}

/// A sequential PCG stream from a key made by [`key`] / [`derive()`].
pub fn stream_from_key(k: u64) -> Pcg64Mcg {
    // Pcg64Mcg needs a 128-bit state; spread the key over both halves (the MCG forces it odd).
    let state = ((mix64(k) as u128) << 64) | (mix64(k ^ 0x5851_F42D_4C95_7F2D) as u128);
    Pcg64Mcg::new(state | 1)
}

/// Map 64 random bits to a double uniform on [0, 1): the top 53 bits times 2^-53.
#[inline(always)]
pub fn u64_to_unit(x: u64) -> f64 {
    (x >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Map 64 random bits to a double uniform on [0, 1) with 52 random bits, by bit construction
/// (`1.m - 1`): branch-free and free of integer-to-float conversion, so loops using it vectorise
/// even without AVX-512.
#[inline(always)]
pub fn u64_to_unit52(x: u64) -> f64 {
    f64::from_bits(0x3FF0_0000_0000_0000 | (x >> 12)) - 1.0
}

/// Map 32 random bits to a double uniform on [0, 1) (multiples of 2^-32).
#[inline(always)]
pub fn u32_to_unit(x: u32) -> f64 {
    x as f64 * (1.0 / 4_294_967_296.0)
}

/// Counter-based uniform generator: value `i` is `SplitMix64(key + (i + 1) * gamma)`, i.e. exactly the
/// `i`-th output of a SplitMix64 generator seeded with `key`, computed without state. Passes BigCrush
/// (Steele et al. 2014); vectorises because each value is independent of the others.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Counter {
    /// Stream key.
    pub key: u64,
}

impl Counter {
    /// Counter stream for `(seed, experiment, index)`.
    pub const fn new(seed: u64, experiment: &str, index: u64) -> Counter {
        Counter {
            key: key(seed, experiment, index),
        }
    }

    /// The `i`-th 64-bit value.
    #[inline(always)]
    pub fn u64_at(&self, i: u64) -> u64 {
        mix64(
            self.key
                .wrapping_add(i.wrapping_add(1).wrapping_mul(GOLDEN_GAMMA)),
        )
    }

    /// The `i`-th uniform double on [0, 1).
    #[inline(always)]
    pub fn f64_at(&self, i: u64) -> f64 {
        u64_to_unit(self.u64_at(i))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn keys_differ_and_are_stable() {
        assert_ne!(key(1, "chi2", 0), key(1, "chi2", 1));
        assert_ne!(key(1, "chi2", 0), key(2, "chi2", 0));
        assert_ne!(key(1, "chi2", 0), key(1, "conv", 0));
        assert_ne!(derive(derive(7, 1), 2), derive(derive(7, 2), 1));
        // Pinned so that a refactor cannot silently change every report.
        assert_eq!(hash_str(""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(mix64(0), 0);
        assert_eq!(Counter { key: 0 }.u64_at(0), 0xE220_A839_7B1D_CDAF);
    }

    #[test]
    fn unit_maps_stay_in_range() {
        assert_eq!(u64_to_unit(0), 0.0);
        assert!(u64_to_unit(u64::MAX) < 1.0);
        assert!(u32_to_unit(u32::MAX) < 1.0);
    }

    #[test]
    fn counter_mean_and_variance() {
        // Moments of 2^20 uniforms: mean 1/2 (sd 2.8e-4), variance 1/12; 5-sigma bounds.
        let c = Counter::new(3, "test", 0);
        let n = 1u64 << 20;
        let (mut s, mut s2) = (0.0, 0.0);
        for i in 0..n {
            let u = c.f64_at(i);
            s += u;
            s2 += u * u;
        }
        let m = s / n as f64;
        let v = s2 / n as f64 - m * m;
        assert!(
            (m - 0.5).abs() < 5.0 * (1.0 / 12.0f64 / n as f64).sqrt(),
            "mean {m}"
        );
        assert!((v - 1.0 / 12.0).abs() < 1e-3, "var {v}");
    }

    #[test]
    fn pcg_stream_is_reproducible() {
        let a: Vec<u64> = (0..4).map(|_| stream(9, "x", 3).next_u64()).collect();
        assert!(a.windows(2).all(|w| w[0] == w[1]));
        let mut s = stream(9, "x", 3);
        let b = s.next_u64();
        assert_ne!(b, s.next_u64());
    }
}
