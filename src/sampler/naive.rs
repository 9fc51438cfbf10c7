//! The naive "one generator per dimension with fixed seeds" pattern: an example of what not to do.

use super::{Sampler, SamplerError};
use glam::UVec2;

/// The modulus of `minstd_rand0`, `2^31 - 1`.
const M: u64 = (1 << 31) - 1;
/// The multiplier of `minstd_rand0` (Park and Miller 1988), `std::default_random_engine` in libstdc++.
const A: u64 = 16807;

fn pow_mod(mut base: u64, mut e: u64) -> u64 {
    let mut r = 1u64;
    base %= M;
    while e > 0 {
        if e & 1 == 1 {
            r = r * base % M;
        }
        base = base * base % M;
        e >>= 1;
    }
    r
}

/// The lecture's naive two-engine pattern, generalised to `d` dimensions: dimension `k` draws from its
/// own `minstd_rand0` engine (`x <- 16807 x mod (2^31 - 1)`, the default engine of libstdc++) seeded
/// with the fixed seed `k + 1`, and sample `i` takes the `(i+1)`-th output of every engine, mapped to
/// `x / 2^31`.
///
/// **What is wrong with it** (the report measures each point):
/// - the engines are the *same* linear recurrence, so engine `k` is exactly `(k + 1)` times engine 0
///   modulo `2^31 - 1`: dimension 1 is `2 x mod 1` of dimension 0 and every 2D point lies on two
///   lines; the discrepancy of the pair does not fall with `N`;
/// - the seeds are fixed, so the `seed` of an experiment, the replicate and the pixel are all
///   ignored: every pixel gets the same samples and replicates cannot estimate an error.
///
/// Every value is still a pure function of `(index, dimension)`. Period `2^31 - 2`; 64 dimensions.
#[derive(Clone, Debug)]
pub struct Naive {
    spp: u32,
    state0: u64,
    dim: u32,
}

impl Naive {
    /// Maximum dimensions.
    pub const MAX_DIMS: u32 = 64;
    /// Period of the engines: sample indices from this on repeat earlier ones.
    pub const PERIOD: u64 = M - 1;

    /// `spp` samples per pixel, `1 <= spp <= 2^31 - 2` (the period). There is deliberately no seed.
    pub fn new(spp: u32) -> Result<Naive, SamplerError> {
        if spp == 0 {
            return Err(SamplerError::ZeroPoints);
        }
        if spp as u64 > Self::PERIOD {
            return Err(SamplerError::TooManyPoints {
                sampler: "naive".into(),
                n: spp as u64,
                limit: Self::PERIOD,
                why: "period of minstd_rand0",
            });
        }
        Ok(Naive {
            spp,
            state0: A,
            dim: 0,
        })
    }
}

impl Sampler for Naive {
    fn name(&self) -> String {
        "naive".into()
    }
    fn samples_per_pixel(&self) -> u32 {
        self.spp
    }
    fn start(&mut self, _pixel: UVec2, index: u64) {
        // Output i+1 of the engine seeded with 1 is 16807^(i+1) mod M; engine k is (k+1) times it.
        // 16807 is a primitive root mod M (order M - 1 = PERIOD), so reducing the exponent mod
        // PERIOD changes no value and keeps `index + 1` from overflowing at u64::MAX.
        self.state0 = pow_mod(A, index % Self::PERIOD + 1);
        self.dim = 0;
    }
    fn next_1d(&mut self) -> f64 {
        let seed = (self.dim as u64 % Self::MAX_DIMS as u64) + 1;
        self.dim = self.dim.saturating_add(1);
        (seed * self.state0 % M) as f64 * (1.0 / (1u64 << 31) as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_minstd_rand0() {
        // minstd_rand0 seeded with 1: 16807, 282475249, 1622650073, ... (C++ [rand.predef]: the
        // 10000th output is 1043618065).
        let mut s = Naive::new(4).unwrap();
        for (i, expect) in [16807u64, 282_475_249, 1_622_650_073].iter().enumerate() {
            s.start(UVec2::ZERO, i as u64);
            assert_eq!(s.next_1d(), *expect as f64 / 2f64.powi(31));
        }
        s.start(UVec2::ZERO, 9999);
        assert_eq!(s.next_1d(), 1_043_618_065.0 / 2f64.powi(31));
    }
}
