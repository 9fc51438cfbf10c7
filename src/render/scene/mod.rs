//! The documented subset of Mitsuba 3's XML scene format that mcverify reads.
//!
//! The same file renders in Mitsuba 3 and in mcverify. Supported (everything else is an error that
//! names the file, line, element and attribute; nothing is silently ignored):
//!
//! | element | types and parameters |
//! |---|---|
//! | `<scene version=..>` | children below; `<default name value>` and `$name` substitution in any attribute (overridable by the caller, like Mitsuba's `-D name=value`) |
//! | `<integrator>` | `direct` (optional `emitter_samples`, `bsdf_samples`, which must be 1): informational, the command line picks the estimator |
//! | `<sensor>` | `perspective`: `fov` (degrees, 0 < fov < 180), `fov_axis` (`x` default, `y`, `diagonal`, `smaller`, `larger`), `near_clip` (0.01), `far_clip` (10000), `to_world`; children `sampler`, `film` |
//! | `<sampler>` | `independent` (and the samplers of [`crate::render::samplers::NAMES`]): `sample_count`, `seed` |
//! | `<film>` | `hdrfilm`: `width`, `height` (default 768 x 576, as Mitsuba), `pixel_format` (`rgb`/`rgba`), a required `<rfilter type="box"/>` (Mitsuba's default is a Gaussian, which mcverify does not implement) |
//! | `<shape>` | `obj`, `ply` (`filename`, `face_normals`), `rectangle`, `cube`, `sphere` (`center`, `radius`); all with `to_world`; children one `bsdf` or `ref`, one `emitter type="area"` |
//! | `<bsdf>` | `diffuse` (`reflectance`: rgb or float, default 0.5), `twosided` (one nested BSDF for both sides, or two: front, back); `id` for `<ref id>` |
//! | `<emitter>` | `area` (`radiance`, inside a shape), `constant` (`radiance`, default 1, top level) |
//! | `<transform name="to_world">` | `lookat` (origin, target, up), `translate`, `rotate` (axis + angle in degrees), `scale`, `matrix` (16 numbers, row-major) |
//!
//! Shapes are converted to world space on load. A shape without a BSDF gets Mitsuba's default,
//! diffuse with reflectance 0.5. A mesh without normals gets Mitsuba's angle-weighted vertex
//! normals unless `face_normals` is true (see [`crate::render::mesh`]).

//!
//! Files: this one holds the parsed description ([`SceneDesc`] and its parts); `xml` the parse
//! context and typed readers of attributes and parameters; `root` the `<scene>` element, its
//! defaults and top-level emitter; `sensor` the camera, film and sampler; `shapes` the shapes,
//! BSDFs and area emitters.

mod root;
mod sensor;
mod shapes;
mod xml;

use super::RenderError;
use super::mesh::TriMesh;
use glam::{DMat4, DVec3};
use roxmltree::Document;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use xml::Ctx;

/// Which image axis `fov` spans.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FovAxis {
    /// Horizontal (Mitsuba's default).
    X,
    /// Vertical.
    Y,
    /// The image diagonal.
    Diagonal,
    /// The shorter image axis.
    Smaller,
    /// The longer image axis.
    Larger,
}

/// A perspective pinhole camera.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraDesc {
    /// Camera-to-world map (camera looks along +z, +y up, +x to the image's left).
    pub to_world: DMat4,
    /// Field of view in degrees along [`CameraDesc::fov_axis`].
    pub fov_deg: f64,
    /// The axis of `fov_deg`.
    pub fov_axis: FovAxis,
    /// Near clip distance (along the view axis).
    pub near_clip: f64,
    /// Far clip distance (along the view axis).
    pub far_clip: f64,
}

/// Film resolution (box reconstruction filter of radius one half pixel).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FilmDesc {
    /// Pixels across.
    pub width: u32,
    /// Pixels down.
    pub height: u32,
}

/// The scene's sampler choice.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SamplerDesc {
    /// Sampler name (`independent`, ...).
    pub kind: String,
    /// Samples per pixel.
    pub sample_count: u32,
    /// Seed, if given.
    pub seed: Option<u64>,
}

/// A diffuse BSDF: albedo on the front side, and on the back side only if two-sided.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bsdf {
    /// Reflectance seen from the front (the side the shading normal points to).
    pub front: DVec3,
    /// Reflectance seen from behind; `None` means black (Mitsuba's one-sided `diffuse`).
    pub back: Option<DVec3>,
}

/// Shape geometry in world space.
#[derive(Debug, Clone, PartialEq)]
pub enum Geometry {
    /// Triangles.
    Mesh(TriMesh),
    /// An analytic sphere; its front side faces outward.
    Sphere {
        /// Centre.
        center: DVec3,
        /// Radius (> 0).
        radius: f64,
    },
}

/// One shape with its material and optional area emitter.
#[derive(Debug, Clone, PartialEq)]
pub struct ShapeDesc {
    /// World-space geometry.
    pub geometry: Geometry,
    /// Material.
    pub bsdf: Bsdf,
    /// Radiance of an area emitter on the front side, if any.
    pub emitter: Option<DVec3>,
    /// Line of the `<shape>` element.
    pub line: u32,
}

/// A parsed scene.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneDesc {
    /// The file it came from.
    pub file: PathBuf,
    /// Camera.
    pub camera: CameraDesc,
    /// Film.
    pub film: FilmDesc,
    /// Sampler.
    pub sampler: SamplerDesc,
    /// Shapes.
    pub shapes: Vec<ShapeDesc>,
    /// Radiance of a constant environment emitter, if any.
    pub environment: Option<DVec3>,
}

impl SceneDesc {
    /// Read and parse a scene file; `defines` override `<default>` values (`name -> value`).
    pub fn load(path: &Path, defines: &[(String, String)]) -> Result<SceneDesc, RenderError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| RenderError::file(path, format!("cannot read scene: {e}")))?;
        SceneDesc::parse(&text, path, defines)
    }

    /// Parse scene text; relative mesh paths are resolved against `path`'s directory.
    pub fn parse(
        text: &str,
        path: &Path,
        defines: &[(String, String)],
    ) -> Result<SceneDesc, RenderError> {
        let doc = Document::parse(text).map_err(|e| {
            let p = e.pos();
            RenderError::Scene {
                file: path.into(),
                line: p.row,
                col: p.col,
                msg: format!("malformed XML: {e}"),
            }
        })?;
        let mut cx = Ctx {
            file: path,
            doc: &doc,
            vars: HashMap::new(),
            bsdfs: HashMap::new(),
            dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
        };
        cx.scene(defines)
    }

    /// Number of triangles over all meshes.
    pub fn triangle_count(&self) -> usize {
        self.shapes
            .iter()
            .map(|s| {
                if let Geometry::Mesh(m) = &s.geometry {
                    m.triangles.len()
                } else {
                    0
                }
            })
            .sum()
    }
}
