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
    /// A lat-long grid: the band `z_edges[0] <= z <= z_edges[last]` cut at every z edge into rows
    /// and into `phi_cells` equal azimuth sectors `[2 pi i / phi_cells, 2 pi (i + 1) / phi_cells]`,
    /// the density smooth on each row x sector (e.g. an environment map's texels, constant in phi
    /// within a texel, whose row edges are `z = cos(pi j / H)`). A histogram cell meets the rows and
    /// sectors found by binary search and index arithmetic, each meeting a rectangle in (phi, z),
    /// so the cost per cell is the number of texels it overlaps, not the number of texels.
    /// Build it with [`SphericalPiece::lat_long`], which checks the fields.
    LatLong {
        /// Row boundaries in z, strictly ascending, inside [-1, 1] (at least two).
        z_edges: Vec<f64>,
        /// Equal azimuth sectors (1..=[`LAT_LONG_MAX_CELLS`]).
        phi_cells: u32,
    },
}

/// Most rows or azimuth sectors of a [`SphericalPiece::LatLong`] (2^16): each histogram cell is
/// cut along every row and sector edge it meets, so the cost grows with them.
pub const LAT_LONG_MAX_CELLS: u32 = 1 << 16;

/// A support piece whose fields are out of range: the message names the field and the limit
/// (the bindings prefix it with their function's name, [`Support::validate`] with the piece's).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct SupportError(pub String);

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
    /// A checked [`SphericalPiece::LatLong`]: `z_edges` finite, strictly ascending, inside
    /// [-1, 1], with 2..=2^16 + 1 entries; `phi_cells` in 1..=2^16.
    pub fn lat_long(z_edges: Vec<f64>, phi_cells: u32) -> Result<SphericalPiece, SupportError> {
        let piece = SphericalPiece::LatLong { z_edges, phi_cells };
        piece.validate()?;
        Ok(piece)
    }

    /// Check the piece's fields (only [`SphericalPiece::LatLong`] has any to check here; the
    /// bindings check bands and polygons with their own messages).
    pub fn validate(&self) -> Result<(), SupportError> {
        let SphericalPiece::LatLong { z_edges, phi_cells } = self else {
            return Ok(());
        };
        let bad = |msg: String| Err(SupportError(msg));
        lat_long_edge_count(z_edges.len())?;
        if let Some(k) = z_edges.iter().position(|z| !(-1.0..=1.0).contains(z)) {
            return bad(format!(
                "z_edges[{k}] = {} must be finite and inside [-1, 1] (z is the cosine of the polar angle)",
                z_edges[k]
            ));
        }
        if let Some(k) = z_edges.windows(2).position(|e| !(e[0] < e[1])) {
            return bad(format!(
                "z_edges[{}] = {} must be above z_edges[{k}] = {} (the edges must strictly ascend)",
                k + 1,
                z_edges[k + 1],
                z_edges[k]
            ));
        }
        if !(1..=LAT_LONG_MAX_CELLS).contains(phi_cells) {
            return bad(format!(
                "phi_cells = {phi_cells} must be in 1..=2^16 = {LAT_LONG_MAX_CELLS}"
            ));
        }
        Ok(())
    }

    /// Closed containment test for a unit direction.
    pub fn contains(&self, w: DVec3) -> bool {
        match self {
            SphericalPiece::Band { z0, z1 } => w.z >= *z0 && w.z <= *z1,
            SphericalPiece::Polygon { normals } => normals.iter().all(|n| n.dot(w) >= 0.0),
            SphericalPiece::LatLong { z_edges, .. } => match (z_edges.first(), z_edges.last()) {
                (Some(z0), Some(z1)) => w.z >= *z0 && w.z <= *z1,
                _ => false,
            },
        }
    }

    /// The z-range `(lowest, highest)` the piece can reach (a polygon's is not computed: the
    /// whole [-1, 1]).
    pub fn z_bounds(&self) -> (f64, f64) {
        match self {
            SphericalPiece::Band { z0, z1 } => (*z0, *z1),
            SphericalPiece::Polygon { .. } => (-1.0, 1.0),
            SphericalPiece::LatLong { z_edges, .. } => match (z_edges.first(), z_edges.last()) {
                (Some(z0), Some(z1)) => (*z0, *z1),
                _ => (1.0, -1.0),
            },
        }
    }
}

/// `Err` unless `n` is a valid number of [`SphericalPiece::LatLong`] edges (2..=2^16 + 1), in
/// [`SphericalPiece::validate`]'s words (for callers that must check a length before reading).
pub fn lat_long_edge_count(n: usize) -> Result<(), SupportError> {
    let max = LAT_LONG_MAX_CELLS as usize + 1;
    if (2..=max).contains(&n) {
        Ok(())
    } else {
        Err(SupportError(format!(
            "z_edges has {n} values: need 2..={max} (1..=2^16 rows)"
        )))
    }
}

impl Support {
    /// Check every piece's fields (see [`SphericalPiece::validate`]); the first bad piece's
    /// error, prefixed with the piece's kind and index (`lat_long piece 0: z_edges[1] = ...`).
    pub fn validate(&self) -> Result<(), SupportError> {
        let Support::Sphere(pieces) = self else {
            return Ok(());
        };
        for (i, p) in pieces.iter().enumerate() {
            p.validate()
                .map_err(|e| SupportError(format!("lat_long piece {i}: {}", e.0)))?;
        }
        Ok(())
    }
}
