//! The samplers a scene or a command line can name, behind one enum so that the render loop stays
//! generic and monomorphic (a `match` per call, no `dyn`). Add a variant when `crate::sampler` gains
//! a sampler.

use crate::sampler::{Independent, Sampler};
use glam::{DVec2, UVec2};

/// Sampler names accepted in `<sampler type=..>` and `--sampler`.
pub const NAMES: &[&str] = &["independent"];

/// One of the crate's samplers.
#[derive(Clone, Debug)]
pub enum AnySampler {
    /// [`Independent`].
    Independent(Independent),
}

impl AnySampler {
    /// Build sampler `name` with `spp` samples per pixel and `seed`; `Err` lists the known names.
    pub fn new(name: &str, spp: u32, seed: u64) -> Result<AnySampler, String> {
        match name {
            "independent" => Ok(AnySampler::Independent(Independent::new(spp, seed))),
            _ => Err(format!(
                "unknown sampler '{name}' (known: {})",
                NAMES.join(", ")
            )),
        }
    }
}

impl Sampler for AnySampler {
    fn name(&self) -> String {
        match self {
            AnySampler::Independent(s) => s.name(),
        }
    }
    fn samples_per_pixel(&self) -> u32 {
        match self {
            AnySampler::Independent(s) => s.samples_per_pixel(),
        }
    }
    #[inline]
    fn start(&mut self, pixel: UVec2, index: u32) {
        match self {
            AnySampler::Independent(s) => s.start(pixel, index),
        }
    }
    #[inline]
    fn next_1d(&mut self) -> f64 {
        match self {
            AnySampler::Independent(s) => s.next_1d(),
        }
    }
    #[inline]
    fn next_2d(&mut self) -> DVec2 {
        match self {
            AnySampler::Independent(s) => s.next_2d(),
        }
    }
    #[inline]
    fn next_pixel_2d(&mut self) -> DVec2 {
        match self {
            AnySampler::Independent(s) => s.next_pixel_2d(),
        }
    }
}
