//! Independent uniform sampling.

use super::Sampler;
use crate::rng;
use glam::UVec2;
use rand::Rng;
use rand_pcg::Pcg64Mcg;

/// Independent uniform random samples: every `(pixel, index)` gets its own PCG stream keyed by
/// `hash(seed, pixel, index)`; dimension k is the k-th draw of that stream.
///
/// Error of a Monte Carlo estimate with N such samples falls as N^-1/2 (PBRT 4th ed. §2.1.4).
#[derive(Clone, Debug)]
pub struct Independent {
    spp: u32,
    key: u64,
    rng: Pcg64Mcg,
}

impl Independent {
    /// `spp` samples per pixel, randomised by `seed`.
    pub fn new(spp: u32, seed: u64) -> Independent {
        let key = rng::key(seed, "independent", 0);
        Independent {
            spp,
            key,
            rng: rng::stream_from_key(key),
        }
    }
}

impl Sampler for Independent {
    fn name(&self) -> String {
        "independent".into()
    }
    fn samples_per_pixel(&self) -> u32 {
        self.spp
    }
    fn start(&mut self, pixel: UVec2, index: u64) {
        let p = ((pixel.y as u64) << 32) | pixel.x as u64;
        self.rng = rng::stream_from_key(rng::derive(rng::derive(self.key, p), index));
    }
    fn next_1d(&mut self) -> f64 {
        rng::u64_to_unit(self.rng.next_u64())
    }

    /// Same values as `start` + `next_1d`, with the pixel's key derived once per call.
    fn fill(&mut self, pixel: UVec2, first: u64, dims: u32, out: &mut [f64]) {
        let d = dims as usize;
        if d == 0 {
            return;
        }
        let p = ((pixel.y as u64) << 32) | pixel.x as u64;
        let pixel_key = rng::derive(self.key, p);
        for (k, point) in out.chunks_exact_mut(d).enumerate() {
            let mut r = rng::stream_from_key(rng::derive(pixel_key, first.wrapping_add(k as u64)));
            for x in point.iter_mut() {
                *x = rng::u64_to_unit(r.next_u64());
            }
        }
        self.rng = rng::stream_from_key(0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn revisiting_gives_identical_values() {
        let mut s = Independent::new(16, 5);
        s.start(UVec2::new(3, 4), 7);
        let a: Vec<f64> = (0..5).map(|_| s.next_1d()).collect();
        s.start(UVec2::new(9, 9), 1);
        let _ = s.next_2d();
        s.start(UVec2::new(3, 4), 7);
        let b: Vec<f64> = (0..5).map(|_| s.next_1d()).collect();
        assert_eq!(a, b);
        s.start(UVec2::new(3, 4), 8);
        assert_ne!(a[0], s.next_1d());
    }
}
