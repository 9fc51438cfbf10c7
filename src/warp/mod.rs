//! Warps: maps from the unit square [0, 1)^2 to a planar or spherical domain, each with the density
//! of its output (and its inverse where one exists).
//!
//! Naming follows Mitsuba 3 (`core/warp.h`): for a warp with id `cosine_hemisphere`,
//! `square_to_cosine_hemisphere(u)` is the forward map, `square_to_cosine_hemisphere_pdf(w)` the
//! density at the output point (exactly 0 off the support) and `cosine_hemisphere_to_square(w)` the
//! inverse. The struct `CosineHemisphere` implements [`Warp`] for the test harness.
//!
//! Densities are with respect to the measure of the output domain ([`Measure`]): length on a line,
//! area in the plane, solid angle on the sphere. The density of a map `T` at `y = T(u)` is
//! `1 / |det J_T(u)|` for a uniform `u` (the change-of-variables rule, PBRT 4th ed. §2.4.1).

use glam::{DVec2, DVec3};

pub use crate::support::{PlanarPiece, SphericalPiece, Support};

/// The measure a density is expressed in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Measure {
    /// Length on the real line (1D warps).
    Length,
    /// Area in the plane.
    Area,
    /// Solid angle on the unit sphere (steradians).
    SolidAngle,
}

/// A point type a warp can produce: a real number, a planar point or a unit direction.
pub trait WarpPoint: Copy + Send + Sync + std::fmt::Debug + 'static {
    /// The measure densities on this point type are taken with respect to.
    const MEASURE: Measure;
}

impl WarpPoint for f64 {
    const MEASURE: Measure = Measure::Length;
}
impl WarpPoint for DVec2 {
    const MEASURE: Measure = Measure::Area;
}
impl WarpPoint for DVec3 {
    const MEASURE: Measure = Measure::SolidAngle;
}

/// A warp from [0, 1)^2 with a claimed density. Implement it for your own type to test it with
/// [`crate::stats::chi2::test_warp`].
pub trait Warp: Send + Sync {
    /// Output point type.
    type Point: WarpPoint;
    /// The measure of [`Warp::pdf`]; fixed by the point type.
    const MEASURE: Measure = <Self::Point as WarpPoint>::MEASURE;
    /// Id plus parameters, e.g. `"uniform_cone(cos_max=0.5)"`.
    fn name(&self) -> String;
    /// The forward map. 1D warps read `u.x` only.
    fn sample(&self, u: DVec2) -> Self::Point;
    /// The claimed density at `p` w.r.t. [`Warp::MEASURE`]; 0 off the support.
    fn pdf(&self, p: Self::Point) -> f64;
    /// The inverse map, where one exists.
    fn inverse(&self, _p: Self::Point) -> Option<DVec2> {
        None
    }
    /// Pieces of the support on which the density is smooth (see [`Support`]); the default says
    /// nothing and makes the harness rely on adaptive cubature.
    fn support(&self) -> Support {
        Support::Whole
    }
    /// For planar warps: the bounding box of the output, which becomes the histogram's domain
    /// (default [-1, 1]^2). For 1D warps: `x` components give the interval (default [0, 1]).
    fn bounds(&self) -> (DVec2, DVec2) {
        match <Self::Point as WarpPoint>::MEASURE {
            Measure::Length => (DVec2::new(0.0, 0.0), DVec2::new(1.0, 1.0)),
            _ => (DVec2::splat(-1.0), DVec2::splat(1.0)),
        }
    }
}

mod disk;
mod distribution;
mod light;
mod line;
mod microfacet;
pub mod planted;
mod sphere;
mod square;
mod triangle;

pub use disk::*;
pub use distribution::*;
pub use light::*;
pub use line::*;
pub use microfacet::*;
pub use sphere::*;
pub use square::*;
pub use triangle::*;

/// Invalid warp parameters.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WarpError {
    /// A parameter is outside its valid range.
    #[error("{warp}: parameter `{param}` = {value} is invalid: must be {expected}")]
    Param {
        /// Warp id.
        warp: &'static str,
        /// Parameter name.
        param: &'static str,
        /// The value given.
        value: String,
        /// What is allowed.
        expected: &'static str,
    },
}

impl WarpError {
    /// Shorthand for [`WarpError::Param`].
    pub fn param(
        warp: &'static str,
        param: &'static str,
        value: impl std::fmt::Display,
        expected: &'static str,
    ) -> WarpError {
        WarpError::Param {
            warp,
            param,
            value: value.to_string(),
            expected,
        }
    }
}
