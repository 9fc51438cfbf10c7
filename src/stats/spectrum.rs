//! Fourier power spectrum (periodogram) of 2D point sets and its radial average.
//!
//! For points `x_1..x_n` in `[0, 1)^2` and an integer frequency `k`, the periodogram is
//! `P(k) = |sum_j exp(-2 pi i k . x_j)|^2 / n` (Ulichney 1987; Heck, Schlömer and Deussen, "Blue
//! noise sampling with controlled aliasing", ACM TOG 2013; pbrt's `pspec` tool). `P(0) = n`; for
//! independent uniform points `E[P(k)] = 1` at every `k != 0`, so values below 1 at low frequencies
//! mean blue-noise-like stratification and isolated spikes mean lattice structure (aliasing).
//! Averaging over independent replicates estimates the expected spectrum.
//!
//! Cost `O(n K^2)` for frequencies `|k_x|, |k_y| <= K`; `P(-k) = P(k)` halves it. Work is split over
//! fixed chunks of points combined in chunk order: bit-identical for any thread count.

use crate::sampler::PointSet;
use rayon::prelude::*;
use serde::Serialize;

/// Points per parallel chunk.
pub const CHUNK: usize = 256;

/// A periodogram on the integer frequencies `-K..=K` in both axes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Spectrum {
    /// `K`.
    pub k_max: u32,
    /// Row-major `(2K+1)^2` values; row `r` is `k_y = r - K`, column `c` is `k_x = c - K`.
    pub power: Vec<f64>,
}

impl Spectrum {
    /// Side length `2K + 1`.
    pub fn side(&self) -> usize {
        2 * self.k_max as usize + 1
    }

    /// `P(kx, ky)`.
    pub fn at(&self, kx: i32, ky: i32) -> f64 {
        let k = self.k_max as i32;
        self.power[((ky + k) * (2 * k + 1) + kx + k) as usize]
    }
}

/// Real and imaginary parts of `sum_j exp(-2 pi i k . x_j)` for `k_y` in `0..=K`, `k_x` in `-K..=K`.
fn partial_sums(points: &[f64], k: usize) -> (Vec<f64>, Vec<f64>) {
    let side = 2 * k + 1;
    let (mut re, mut im) = (vec![0.0; (k + 1) * side], vec![0.0; (k + 1) * side]);
    let (mut cx, mut sx) = (vec![0.0; side], vec![0.0; side]);
    let (mut cy, mut sy) = (vec![0.0; k + 1], vec![0.0; k + 1]);
    for p in points.chunks_exact(2) {
        // exp(-2 pi i f x) with the argument reduced to [0, 1) turns first (exact for integer f).
        for (c, f) in (-(k as i64)..=k as i64).enumerate() {
            let (s, co) =
                crate::math::sin_cos(std::f64::consts::TAU * (f as f64 * p[0]).rem_euclid(1.0));
            cx[c] = co;
            sx[c] = -s;
        }
        for f in 0..=k {
            let (s, co) =
                crate::math::sin_cos(std::f64::consts::TAU * (f as f64 * p[1]).rem_euclid(1.0));
            cy[f] = co;
            sy[f] = -s;
        }
        for ky in 0..=k {
            let (a, b) = (cy[ky], sy[ky]);
            let row_re = &mut re[ky * side..(ky + 1) * side];
            let row_im = &mut im[ky * side..(ky + 1) * side];
            for c in 0..side {
                // (cx + i sx)(a + i b)
                row_re[c] += cx[c] * a - sx[c] * b;
                row_im[c] += cx[c] * b + sx[c] * a;
            }
        }
    }
    (re, im)
}

/// The periodogram of the 2D point set `ps` (dims must be 2) for `|k_x|, |k_y| <= k_max`.
pub fn periodogram(ps: &PointSet, k_max: u32) -> Spectrum {
    assert_eq!(ps.dims, 2, "periodogram needs 2D points");
    let k = k_max as usize;
    let side = 2 * k + 1;
    let parts: Vec<(Vec<f64>, Vec<f64>)> = ps
        .data
        .par_chunks(2 * CHUNK)
        .map(|chunk| partial_sums(chunk, k))
        .collect();
    let (mut re, mut im) = (vec![0.0; (k + 1) * side], vec![0.0; (k + 1) * side]);
    for (pr, pi) in &parts {
        for (a, b) in re.iter_mut().zip(pr) {
            *a += b;
        }
        for (a, b) in im.iter_mut().zip(pi) {
            *a += b;
        }
    }
    let n = ps.n.max(1) as f64;
    let mut power = vec![0.0; side * side];
    for ky in 0..=k {
        for c in 0..side {
            let p = (re[ky * side + c].powi(2) + im[ky * side + c].powi(2)) / n;
            // Row for +ky and the mirrored entry for (-kx, -ky).
            power[(ky + k) * side + c] = p;
            power[(k - ky) * side + (side - 1 - c)] = p;
        }
    }
    Spectrum { k_max, power }
}

/// The mean of several spectra of the same size (in the given order).
pub fn mean(spectra: &[Spectrum]) -> Spectrum {
    let first = &spectra[0];
    let mut power = vec![0.0; first.power.len()];
    for s in spectra {
        for (a, b) in power.iter_mut().zip(&s.power) {
            *a += b;
        }
    }
    let m = spectra.len() as f64;
    power.iter_mut().for_each(|p| *p /= m);
    Spectrum {
        k_max: first.k_max,
        power,
    }
}

/// Radial average: the mean of `P(k)` over `k != 0` with `round(|k|) = r`, for `r = 1..=K`.
pub fn radial(s: &Spectrum) -> Vec<(f64, f64)> {
    let k = s.k_max as i32;
    let mut sum = vec![0.0; k as usize + 1];
    let mut count = vec![0u32; k as usize + 1];
    for ky in -k..=k {
        for kx in -k..=k {
            let r = ((kx * kx + ky * ky) as f64).sqrt().round() as usize;
            if r >= 1 && r <= k as usize {
                sum[r] += s.at(kx, ky);
                count[r] += 1;
            }
        }
    }
    (1..=k as usize)
        .map(|r| (r as f64, sum[r] / count[r] as f64))
        .collect()
}

/// Mean of `P(k)` over `0 < |k| <= r` (low-frequency energy; 1 for independent points, below 1 for
/// stratified ones).
pub fn low_frequency_mean(s: &Spectrum, r: f64) -> f64 {
    let k = s.k_max as i32;
    let (mut sum, mut count) = (0.0, 0u32);
    for ky in -k..=k {
        for kx in -k..=k {
            let d = ((kx * kx + ky * ky) as f64).sqrt();
            if d > 0.0 && d <= r {
                sum += s.at(kx, ky);
                count += 1;
            }
        }
    }
    sum / count.max(1) as f64
}

/// Largest `P(k)` over `k != 0`, with its frequency (spikes reveal lattice structure).
pub fn peak(s: &Spectrum) -> (f64, i32, i32) {
    let k = s.k_max as i32;
    let mut best = (f64::NEG_INFINITY, 0, 0);
    for ky in -k..=k {
        for kx in -k..=k {
            if (kx, ky) != (0, 0) && s.at(kx, ky) > best.0 {
                best = (s.at(kx, ky), kx, ky);
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn single_point_is_flat() {
        let s = periodogram(&PointSet::new(2, vec![0.3, 0.7]), 4);
        assert!(s.power.iter().all(|&p| (p - 1.0).abs() < 1e-12));
    }

    #[test]
    fn grid_spectrum_is_a_lattice_of_spikes() {
        // m x m grid centres: P(k) = n when m divides both kx and ky, else 0.
        let m = 8usize;
        let data = (0..m * m).flat_map(|i| {
            [
                ((i % m) as f64 + 0.5) / m as f64,
                ((i / m) as f64 + 0.5) / m as f64,
            ]
        });
        let s = periodogram(&PointSet::new(2, data.collect()), 20);
        for ky in -20..=20i32 {
            for kx in -20..=20i32 {
                let expect = if kx % 8 == 0 && ky % 8 == 0 {
                    64.0
                } else {
                    0.0
                };
                assert!(
                    (s.at(kx, ky) - expect).abs() < 1e-9,
                    "({kx},{ky}) {}",
                    s.at(kx, ky)
                );
            }
        }
        assert_eq!(peak(&s).0.round(), 64.0);
    }
}
