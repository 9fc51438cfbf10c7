//! A small, fast CPU ray tracer whose only job is to make the lecture's estimators visible and
//! measurable: ambient occlusion and one-bounce direct lighting on Mitsuba-3-compatible XML scenes.
//!
//! Pipeline:
//! - [`scene`]: parse the documented Mitsuba-XML subset into a [`scene::SceneDesc`] (world-space
//!   meshes, spheres, materials, emitters, camera, film, sampler); anything outside the subset is an
//!   error naming file, line, element and attribute;
//! - [`world`]: flatten it into a [`world::World`] (primitives, light distributions, camera and the
//!   BVH of [`bvh`], the only file that sees `obvhs`);
//! - [`integrator`]: estimate the pixel integrals with any [`crate::sampler::Sampler`]: jittered box
//!   filter over each pixel, [`integrator::ao`] and [`integrator::direct`] per sample;
//! - [`film`]: linear float EXR and sRGB PNG, and the image error statistics (RMSE);
//! - [`agreement`]: whether two estimates of one image agree (luminance z-scores against their t
//!   reference, gates with a family-wise false-alarm rate);
//! - [`planted`]: deliberate renderer bugs, off by default, that the agreement check must catch.
//!
//! Units and conventions follow Mitsuba 3: radiance in linear RGB, directions unit vectors, solid
//! angle in steradians, one-sided diffuse BSDFs (black seen from behind) and area emitters that emit
//! on the front side only (the side the shading normal points to).

pub mod agreement;
pub mod bvh;
pub mod camera;
pub mod film;
pub mod integrator;
pub mod mesh;
pub mod planted;
pub mod ply;
pub mod samplers;
pub mod scene;
pub mod transform;
pub mod world;

use std::path::PathBuf;

/// Largest image the renderer makes or reads: 2^24 pixels (4096 x 4096; an RGB image in f64 takes
/// 384 MiB). Scenes, specs and EXR files asking for more are refused before anything is allocated.
pub const MAX_PIXELS: u64 = 1 << 24;

/// Largest samples per pixel of one image (2^20): scenes, `--spp` and render specs beyond it are
/// refused.
pub const MAX_SPP: u32 = 1 << 20;

/// Largest number of camera samples (pixels x spp) of one image, 2^36 (about 7 x 10^10, hours of
/// work on a few cores): larger requests are refused instead of running for days.
pub const MAX_CAMERA_SAMPLES: u64 = 1 << 36;

/// Check that a `width x height` image at `spp` samples per pixel is within [`MAX_PIXELS`],
/// [`MAX_SPP`] and [`MAX_CAMERA_SAMPLES`]; the message names the limit.
pub fn check_image_size(width: u32, height: u32, spp: u32) -> Result<(), String> {
    let pixels = width as u64 * height as u64;
    if width == 0 || height == 0 {
        return Err(format!("image size {width} x {height} must be positive"));
    }
    if pixels > MAX_PIXELS {
        return Err(format!(
            "image size {width} x {height} = {pixels} pixels is above the limit of {MAX_PIXELS} pixels (4096 x 4096)"
        ));
    }
    if spp == 0 || spp > MAX_SPP {
        return Err(format!(
            "{spp} samples per pixel is out of range 1..={MAX_SPP}"
        ));
    }
    let total = pixels * spp as u64;
    if total > MAX_CAMERA_SAMPLES {
        return Err(format!(
            "{width} x {height} pixels at {spp} spp = {total} camera samples is above the limit of {MAX_CAMERA_SAMPLES} (2^36)"
        ));
    }
    Ok(())
}

/// Errors of the renderer: every one names the file and, where there is one, the line.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// A problem in a scene file, at a known position.
    #[error("{file}:{line}:{col}: {msg}")]
    Scene {
        /// The scene (or included mesh) file.
        file: PathBuf,
        /// 1-based line.
        line: u32,
        /// 1-based column.
        col: u32,
        /// What is wrong (names the element and attribute).
        msg: String,
    },
    /// A problem with a whole file (missing, unreadable, not an image ...).
    #[error("{file}: {msg}")]
    File {
        /// The file.
        file: PathBuf,
        /// What is wrong.
        msg: String,
    },
    /// The scene is valid XML but cannot be rendered as asked (e.g. `direct` without an emitter).
    #[error("{0}")]
    Invalid(String),
}

impl RenderError {
    pub(crate) fn file(file: impl Into<PathBuf>, msg: impl Into<String>) -> RenderError {
        RenderError::File {
            file: file.into(),
            msg: msg.into(),
        }
    }
}
