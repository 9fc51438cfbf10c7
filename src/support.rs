//! Where a density lives: its support cut into pieces on which it is smooth.
//!
//! A chi-square test needs the probability of every histogram cell, `integral of pdf over the cell`.
//! Quadrature rules converge fast only for smooth integrands; a support boundary (the rim of a disk,
//! the edge of a triangle, the horizon of a hemisphere) that cuts a cell makes a point rule wrong by
//! a fraction of the cell, and a large-N test then rejects a correct warp (Mitsuba 3's `chi2` does so
//! for its own uniform triangle, cone and disk). A warp therefore describes its support exactly, as a
//! union of disjoint pieces inside each of which its density is smooth; `stats::domain` intersects
//! every cell with every piece exactly and integrates only smooth functions. [`PointKind`] names
//! the kind of point (line, plane, sphere) for warps and statistics alike.

use glam::{DVec2, DVec3};

/// The kind of point a density is defined on, which fixes the measure its values are taken in:
/// length on a line, area in the plane, solid angle on the unit sphere. One tag for both the warps
/// (the type of their output) and the statistics (the kind of histogram domain).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PointKind {
    /// A real number; densities w.r.t. length.
    Line,
    /// A point of the plane; densities w.r.t. area.
    Plane,
    /// A unit direction; densities w.r.t. solid angle (steradians).
    Sphere,
}

impl PointKind {
    /// The name used in messages and JSON: `"line"`, `"plane"` or `"sphere"`.
    pub const fn name(self) -> &'static str {
        match self {
            PointKind::Line => "line",
            PointKind::Plane => "plane",
            PointKind::Sphere => "sphere",
        }
    }

    /// The measure densities on this kind of point are taken with respect to.
    pub const fn measure(self) -> &'static str {
        match self {
            PointKind::Line => "length",
            PointKind::Plane => "area",
            PointKind::Sphere => "solid angle",
        }
    }

    /// The default bounding box of a warp's output, the one place it is defined: `[0, 1]` on a line
    /// (`x` components; `y` unused), `[-1, 1]^2` otherwise (the sphere ignores it).
    pub const fn default_bounds(self) -> (DVec2, DVec2) {
        match self {
            PointKind::Line => (DVec2::new(0.0, 0.0), DVec2::new(1.0, 1.0)),
            _ => (DVec2::splat(-1.0), DVec2::splat(1.0)),
        }
    }
}

/// A planar piece on which the density is smooth (as a function of x and y, except as noted).
#[derive(Debug, Clone, PartialEq)]
pub enum PlanarPiece {
    /// The axis-aligned rectangle [min, max].
    Rect {
        /// Lower corner.
        min: DVec2,
        /// Upper corner.
        max: DVec2,
    },
    /// The rectangle [min, max] cut into `nx` x `ny` equal sub-rectangles, smooth on each (e.g. a
    /// piecewise-constant density on a grid).
    Grid {
        /// Lower corner.
        min: DVec2,
        /// Upper corner.
        max: DVec2,
        /// Columns.
        nx: u32,
        /// Rows.
        ny: u32,
    },
    /// A convex polygon (vertices in order, either orientation).
    Polygon(Vec<DVec2>),
    /// A disk. The density times `r` must be smooth in polar coordinates about the centre, which
    /// allows an integrable 1/r singularity there (the naive polar map's density 1/(2 pi r)).
    Disk {
        /// Centre.
        center: DVec2,
        /// Radius.
        radius: f64,
    },
}

/// A piece of the unit sphere on which the density is smooth in the cylindrical coordinates
/// (phi, z) = (azimuth, cos theta), the equal-area coordinates in which `stats::domain` bins.
#[derive(Debug, Clone, PartialEq)]
pub enum SphericalPiece {
    /// All directions with `z0 <= z <= z1`: the sphere (-1, 1), a hemisphere (0, 1), a cap (c, 1).
    Band {
        /// Lowest z.
        z0: f64,
        /// Highest z.
        z1: f64,
    },
    /// A convex spherical polygon `{w : n_i . w >= 0 for all i}` (each `n_i` the inward normal of one
    /// great circle), e.g. a spherical triangle (3 normals) or a lune (2 normals).
    Polygon {
        /// Inward great-circle normals (need not be unit length).
        normals: Vec<DVec3>,
    },
}

/// The support of a density, as pieces on which it is smooth.
#[derive(Debug, Clone, PartialEq)]
pub enum Support {
    /// No information: the density is assumed smooth over the whole domain. The cell integrals then
    /// rely on adaptive cubature alone, which converges slowly across a discontinuity: tell the
    /// harness where the support ends whenever you can.
    Whole,
    /// 1D: intervals `[a, b]` on which the density is smooth.
    Line(Vec<[f64; 2]>),
    /// Planar pieces.
    Plane(Vec<PlanarPiece>),
    /// Spherical pieces.
    Sphere(Vec<SphericalPiece>),
}

impl Support {
    /// The whole unit sphere.
    pub fn sphere() -> Support {
        Support::Sphere(vec![SphericalPiece::Band { z0: -1.0, z1: 1.0 }])
    }
    /// The upper hemisphere z >= 0.
    pub fn hemisphere() -> Support {
        Support::Sphere(vec![SphericalPiece::Band { z0: 0.0, z1: 1.0 }])
    }
    /// The spherical cap z >= cos_max about +z.
    pub fn cap(cos_max: f64) -> Support {
        Support::Sphere(vec![SphericalPiece::Band {
            z0: cos_max,
            z1: 1.0,
        }])
    }
    /// The unit disk centred at the origin.
    pub fn unit_disk() -> Support {
        Support::Plane(vec![PlanarPiece::Disk {
            center: DVec2::ZERO,
            radius: 1.0,
        }])
    }
    /// The rectangle [min, max].
    pub fn rect(min: DVec2, max: DVec2) -> Support {
        Support::Plane(vec![PlanarPiece::Rect { min, max }])
    }

    /// The kind of point the pieces describe (`None` for [`Support::Whole`], which fits any).
    pub fn kind(&self) -> Option<PointKind> {
        match self {
            Support::Whole => None,
            Support::Line(_) => Some(PointKind::Line),
            Support::Plane(_) => Some(PointKind::Plane),
            Support::Sphere(_) => Some(PointKind::Sphere),
        }
    }

    /// Whether the planar point `p` lies in the support (closed pieces). `Whole` contains everything.
    pub fn contains_2d(&self, p: DVec2) -> bool {
        match self {
            Support::Whole => true,
            Support::Plane(pieces) => pieces.iter().any(|piece| piece.contains(p)),
            _ => false,
        }
    }

    /// Whether the direction `w` lies in the support (closed pieces).
    pub fn contains_dir(&self, w: DVec3) -> bool {
        match self {
            Support::Whole => true,
            Support::Sphere(pieces) => pieces.iter().any(|piece| piece.contains(w)),
            _ => false,
        }
    }

    /// Whether `x` lies in the support (closed intervals).
    pub fn contains_1d(&self, x: f64) -> bool {
        match self {
            Support::Whole => true,
            Support::Line(iv) => iv.iter().any(|&[a, b]| a <= x && x <= b),
            _ => false,
        }
    }
}

impl PlanarPiece {
    /// Closed containment test.
    pub fn contains(&self, p: DVec2) -> bool {
        match self {
            PlanarPiece::Rect { min, max } | PlanarPiece::Grid { min, max, .. } => {
                p.x >= min.x && p.y >= min.y && p.x <= max.x && p.y <= max.y
            }
            PlanarPiece::Polygon(v) => {
                let side = |i: usize| {
                    let (a, b) = (v[i], v[(i + 1) % v.len()]);
                    crate::math::cross2(b - a, p - a)
                };
                (0..v.len()).all(|i| side(i) >= 0.0) || (0..v.len()).all(|i| side(i) <= 0.0)
            }
            PlanarPiece::Disk { center, radius } => {
                (p - *center).length_squared() <= radius * radius
            }
        }
    }

    /// Axis-aligned bounding box (min, max).
    pub fn bounds(&self) -> (DVec2, DVec2) {
        match self {
            PlanarPiece::Rect { min, max } | PlanarPiece::Grid { min, max, .. } => (*min, *max),
            PlanarPiece::Polygon(v) => v
                .iter()
                .fold((DVec2::INFINITY, DVec2::NEG_INFINITY), |(lo, hi), &p| {
                    (lo.min(p), hi.max(p))
                }),
            PlanarPiece::Disk { center, radius } => (
                *center - DVec2::splat(*radius),
                *center + DVec2::splat(*radius),
            ),
        }
    }
}

impl SphericalPiece {
    /// Closed containment test for a unit direction.
    pub fn contains(&self, w: DVec3) -> bool {
        match self {
            SphericalPiece::Band { z0, z1 } => w.z >= *z0 && w.z <= *z1,
            SphericalPiece::Polygon { normals } => normals.iter().all(|n| n.dot(w) >= 0.0),
        }
    }
}
