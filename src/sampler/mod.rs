//! Sample generators: every value is a pure function of `(seed, pixel, sample index, dimension)`.
//!
//! The same trait serves two uses:
//! - **point sets for integration studies**: a sampler built with `samples_per_pixel = N` gives an
//!   N-point set; `pixel = (replicate, 0)` selects an independent randomisation (replicate r);
//! - **per-pixel sampling in the renderer**: `start(pixel, index)` then `next_*` for each dimension.
//!
//! Calling `start` twice with the same `(pixel, index)`, in any order, gives identical values, so
//! parallel evaluation order never changes a result (pbrt-v4's `Sampler` contract, PBRT 4th ed. §8.3).

use glam::{DVec2, UVec2};

mod independent;
pub use independent::Independent;

/// A generator of sample values in [0, 1).
pub trait Sampler: Clone + Send + Sync {
    /// Descriptive name with parameters, e.g. `"independent"`.
    fn name(&self) -> String;
    /// Number of samples per pixel (= points per set in integration studies).
    fn samples_per_pixel(&self) -> u32;
    /// Position the sampler at sample `index` of `pixel`, dimension 0.
    fn start(&mut self, pixel: UVec2, index: u32);
    /// Next dimension's value in [0, 1).
    fn next_1d(&mut self) -> f64;
    /// Next two dimensions as a point in [0, 1)^2.
    fn next_2d(&mut self) -> DVec2;
    /// The 2D sample used for the position inside the pixel (the first two dimensions by default).
    fn next_pixel_2d(&mut self) -> DVec2 {
        self.next_2d()
    }
}
