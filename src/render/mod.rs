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
//! - [`film`]: linear float EXR and sRGB PNG, and the image statistics (RMSE, agreement z-scores).
//!
//! Units and conventions follow Mitsuba 3: radiance in linear RGB, directions unit vectors, solid
//! angle in steradians, one-sided diffuse BSDFs (black seen from behind) and area emitters that emit
//! on the front side only (the side the shading normal points to).

pub mod bvh;
pub mod camera;
pub mod film;
pub mod integrator;
pub mod mesh;
pub mod samplers;
pub mod scene;
pub mod transform;
pub mod world;

use std::path::PathBuf;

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
