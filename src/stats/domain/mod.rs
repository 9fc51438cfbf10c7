//! Histogram domains for goodness-of-fit tests: a grid of cells over a parameter rectangle, fast
//! exact binning, and the exact probability of every cell under a density.
//!
//! Parameter coordinates, in which cells are rectangles and the measure is plain `dx dy`:
//! - line: `x` (cells are intervals; the second coordinate is unused);
//! - plane: `(x, y)`, measure area;
//! - sphere: `(phi, z)` with `phi` in [0, 2 pi) and `z = cos theta` in [-1, 1]: the cylindrical
//!   equal-area map, since `d omega = dz d phi`, so equal rectangles are equal solid angles.
//!
//! Cell probabilities are computed by cutting each cell along every boundary of every smooth piece
//! of the support ([`Support`]) — exactly: polygons are clipped, disks handled in polar coordinates,
//! spherical polygons by solving where their great circles cross the cell — then integrating only
//! smooth functions with adaptive Gauss-Legendre cubature ([`super::quadrature`]). Each cell's
//! value comes with an error bound (the rules' differences on the rectangles kept), so the total's
//! accuracy is known, and a grid that serves `N` samples refines each cell until its expected
//! count errs by at most a tenth of its Poisson noise ([`count_tolerance`]).
//!
//! This file holds the domain and the grid; `point` the point types and their binning,
//! `integrals` the cell probabilities, with the exact cuts of planar pieces in `plane` and of
//! spherical pieces in `sphere`.
//!
//! [`Support`]: crate::support::Support

mod axis;
mod integrals;
mod plane;
mod point;
mod rule;
mod sphere;

pub use integrals::{
    CellIntegrals, CellValue, DensityFault, cell_integral, cell_integrals, check_support,
    count_tolerance,
};
pub use point::DomainPoint;
pub(crate) use point::FastCodes;
pub(crate) use rule::nearest_quantile_boundaries;
pub use rule::{Integrate, MAX_LATTICE, STEPS_PER_CELL};

use axis::Axis;

use crate::math::TAU;
use crate::stats::quadrature::Tolerance;
use crate::support::PointKind;
use glam::DVec2;

/// The region a histogram covers.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Domain {
    /// The interval [min, max].
    Line {
        /// Lower end.
        min: f64,
        /// Upper end.
        max: f64,
    },
    /// The rectangle [min, max].
    Plane {
        /// Lower corner.
        min: DVec2,
        /// Upper corner.
        max: DVec2,
    },
    /// The unit sphere, in (phi, z) cells.
    Sphere,
}

impl Domain {
    /// The kind of point the domain holds.
    pub fn kind(&self) -> PointKind {
        match self {
            Domain::Line { .. } => PointKind::Line,
            Domain::Plane { .. } => PointKind::Plane,
            Domain::Sphere => PointKind::Sphere,
        }
    }

    /// The domain of a kind over the box `(lo, hi)`: `x` components on a line, the box in the
    /// plane; the sphere ignores it.
    pub fn of_kind(kind: PointKind, (lo, hi): (DVec2, DVec2)) -> Domain {
        match kind {
            PointKind::Line => Domain::Line {
                min: lo.x,
                max: hi.x,
            },
            PointKind::Plane => Domain::Plane { min: lo, max: hi },
            PointKind::Sphere => Domain::Sphere,
        }
    }
}

/// Bad domain or grid parameters.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DomainError {
    /// The resolution is zero or too large.
    #[error("histogram resolution {0} x {1} is invalid: each side must be in 1..=4096")]
    Resolution(u32, u32),
    /// The domain is empty or not finite.
    #[error("domain {0:?} is empty or not finite")]
    Empty(Domain),
    /// A test setting is out of range (the message gives the limit).
    #[error("chi-square config: {0}")]
    Config(String),
    /// A support piece's fields are out of range (the message names the field and the limit).
    #[error("support: {0}")]
    Support(#[from] crate::support::SupportError),
    /// The support does not describe this kind of domain.
    #[error("the support {support} does not fit a {domain} domain")]
    SupportMismatch {
        /// Support kind.
        support: &'static str,
        /// Domain kind.
        domain: &'static str,
    },
}

/// A grid of `nx` x `ny` cells over a [`Domain`] (for the sphere, `nx` cells in phi and `ny` in z;
/// for a line, `nx` cells and `ny = 1`). Cell `(ix, iy)` has index `iy * nx + ix`. Cells are
/// rectangles in parameter coordinates: equal ones ([`Grid::new`]) or, under the resolution
/// rule, runs of a fine lattice holding equal probability under the claimed density along each
/// axis ([`Grid::equal_probability`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// The domain.
    pub domain: Domain,
    /// Cells along the first coordinate.
    pub nx: u32,
    /// Cells along the second coordinate.
    pub ny: u32,
    ax: Axis,
    ay: Axis,
    /// Half-width (radians) of the band around phi-cell edges inside which the fast atan2 cannot
    /// be trusted to pick the cell.
    phi_tol: f64,
    /// Largest `|len^2 - 1|` of a direction that still counts as on the sphere.
    unit_tol: f64,
    /// Relative tolerance of the cell integrals' adaptive cubature.
    cubature_rel: f64,
    /// Absolute tolerance of the cell integrals' adaptive cubature (per cell).
    cubature_abs: f64,
    /// Number of samples the cell integrals serve as expected counts (0: none, only the
    /// relative tolerance applies); see [`count_tolerance`].
    samples: u64,
}

/// Why a sample could not be binned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Invalid {
    /// A coordinate is NaN or infinite.
    NonFinite,
    /// The point lies outside the domain.
    Outside,
    /// A direction is not of unit length (its length is given).
    NotUnit(f64),
}

/// Bin code meaning "decide with the exact, slow path".
pub const SLOW: u32 = u32::MAX;

impl Grid {
    /// A grid of equal cells; `res = [nx, ny]` (ny is forced to 1 on a line).
    pub fn new(domain: Domain, res: [u32; 2]) -> Result<Grid, DomainError> {
        let (nx, ny) = Grid::checked_resolution(domain, res)?;
        let (lo, hi) = Grid::domain_extent(domain)?;
        Ok(Grid::from_axes(
            domain,
            Axis::uniform(lo.x, hi.x, nx),
            Axis::uniform(lo.y, hi.y, ny),
        ))
    }

    /// `[nx, ny]` of `res` on `domain` (ny forced to 1 on a line), each in 1..=4096.
    fn checked_resolution(domain: Domain, res: [u32; 2]) -> Result<(u32, u32), DomainError> {
        let (nx, ny) = match domain {
            Domain::Line { .. } => (res[0], 1),
            _ => (res[0], res[1]),
        };
        if !(1..=4096).contains(&nx) || !(1..=4096).contains(&ny) {
            return Err(DomainError::Resolution(res[0], res[1]));
        }
        Ok((nx, ny))
    }

    /// The domain's parameter rectangle, checked finite and non-empty.
    fn domain_extent(domain: Domain) -> Result<(DVec2, DVec2), DomainError> {
        let (lo, hi) = match domain {
            Domain::Line { min, max } => (DVec2::new(min, 0.0), DVec2::new(max, 1.0)),
            Domain::Plane { min, max } => (min, max),
            Domain::Sphere => (DVec2::new(0.0, -1.0), DVec2::new(TAU, 1.0)),
        };
        if !(lo.is_finite() && hi.is_finite() && hi.x > lo.x && hi.y > lo.y) {
            return Err(DomainError::Empty(domain));
        }
        Ok((lo, hi))
    }

    fn from_axes(domain: Domain, ax: Axis, ay: Axis) -> Grid {
        // The fast bin's azimuth is computed in f32: atan2_approx_f32 errs by < 1.3e-5 rad (kept
        // with a margin of ~2x), and its rounding to f32 by a few ulps of a value up to 2 pi.
        let phi_tol = 2.4e-5 + 8.0 * TAU * f32::EPSILON as f64;
        Grid {
            domain,
            nx: ax.cells(),
            ny: ay.cells(),
            ax,
            ay,
            phi_tol,
            unit_tol: UNIT_TOLERANCE,
            cubature_rel: Tolerance::default().rel,
            cubature_abs: Tolerance::default().abs,
            samples: 0,
        }
    }

    /// The cell edges along the first coordinate (phi on the sphere), `nx + 1` of them.
    pub fn x_edges(&self) -> &[f64] {
        self.ax.edges()
    }

    /// The cell edges along the second coordinate (z on the sphere), `ny + 1` of them.
    pub fn y_edges(&self) -> &[f64] {
        self.ay.edges()
    }

    /// Share of phi cell `ix`'s width within which a direction's azimuth takes the exact path.
    #[cfg(test)]
    fn phi_margin(&self, ix: u32) -> f64 {
        let (a, b) = self.ax.cell(ix);
        2.0 * self.phi_tol / (b - a)
    }

    /// The same grid with another unit-length tolerance for directions (`|len^2 - 1| <= tol`), e.g.
    /// for code computing in single precision.
    pub fn with_unit_tolerance(mut self, tol: f64) -> Grid {
        self.unit_tol = tol;
        self
    }

    /// The same grid with another relative tolerance for the cell integrals' cubature, e.g. for a
    /// density computed in single precision, whose values are noisy at ~1e-7 relative: a
    /// cubature asked for 1e-10 would refine every cell to its depth limit chasing that noise.
    pub fn with_cubature_tolerance(mut self, rel: f64) -> Grid {
        self.cubature_rel = rel;
        self
    }

    /// The same grid with another absolute tolerance for each cell integral (default 1e-15):
    /// for cells whose values need only a few digits (the resolution rule's marginals).
    pub fn with_cubature_abs(mut self, abs: f64) -> Grid {
        self.cubature_abs = abs;
        self
    }

    /// Absolute tolerance of each cell integral's cubature.
    pub fn cubature_abs(&self) -> f64 {
        self.cubature_abs
    }

    /// Relative tolerance of the cell integrals' cubature.
    pub fn cubature_tolerance(&self) -> f64 {
        self.cubature_rel
    }

    /// The same grid for a test of `n` samples: each cell's integral `v` is then refined until
    /// its error bound is at most [`count_tolerance`]`(v, n)`, so that its expected count `n v`
    /// errs by at most a tenth of that count's Poisson noise (see [`cell_integrals`]).
    pub fn with_samples(mut self, n: u64) -> Grid {
        self.samples = n;
        self
    }

    /// Number of samples the cell integrals serve (0: none).
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.nx as usize * self.ny as usize
    }

    /// Lower and upper corners of cell `(ix, iy)` in parameter coordinates.
    pub fn cell_rect(&self, ix: u32, iy: u32) -> (DVec2, DVec2) {
        let ((x0, x1), (y0, y1)) = (self.ax.cell(ix), self.ay.cell(iy));
        (DVec2::new(x0, y0), DVec2::new(x1, y1))
    }

    /// The domain's extent in parameter coordinates.
    pub fn extent(&self) -> (DVec2, DVec2) {
        (
            DVec2::new(self.ax.lo, self.ay.lo),
            DVec2::new(self.ax.hi, self.ay.hi),
        )
    }

    /// Cell coordinates of `c` (clamped to the grid, so a point on the far edge lands in the last
    /// cell), and whether `c` lies in the closed domain.
    #[inline(always)]
    fn index_fast(&self, c: DVec2) -> (u32, u32, bool) {
        let (ix, iy) = (self.ax.index(c.x), self.ay.index(c.y));
        let inside =
            c.x >= self.ax.lo && c.x <= self.ax.hi && c.y >= self.ay.lo && c.y <= self.ay.hi;
        (ix, iy, inside)
    }

    /// The cell of parameter coordinates `c` from [`DomainPoint::fast_param`], or [`SLOW`]: when
    /// `c` is NaN or outside the domain, or when `P`'s first coordinate is approximate and lies
    /// within the margin of its cell's edges.
    #[inline(always)]
    pub fn bin_param<P: DomainPoint>(&self, c: DVec2) -> u32 {
        let b = self.cell_of_codes::<P>(self.fast_codes(c));
        if (b as usize) < self.cells() { b } else { SLOW }
    }

    /// The first half of [`Grid::bin_param`]: the axes' codes of `c` (the second coordinate's
    /// invalid when `c` is NaN or outside the domain), arithmetic and selects only, so that a
    /// batch of them vectorises.
    #[inline(always)]
    pub(crate) fn fast_codes(&self, c: DVec2) -> FastCodes {
        let inside =
            c.x >= self.ax.lo && c.x <= self.ax.hi && c.y >= self.ay.lo && c.y <= self.ay.hi;
        FastCodes {
            x: c.x,
            sx: self.ax.code(c.x),
            sy: if inside {
                self.ay.code(c.y)
            } else {
                self.ay.invalid_code()
            },
        }
    }

    /// The second half of [`Grid::bin_param`], the lookups: the cell of `k`, or an index of no
    /// cell (at least [`Grid::cells`]) when the exact path must decide.
    #[inline(always)]
    pub(crate) fn cell_of_codes<P: DomainPoint>(&self, k: FastCodes) -> u32 {
        let ix = self.ax.cell_of_code(k.sx);
        // An invalid second code gives the row one past the last, so the index is past the end.
        let b = self.ay.cell_of_code(k.sy) * self.nx + ix;
        if P::APPROX_FIRST {
            let (e0, e1) = self.ax.cell(ix);
            let trusted = k.x - e0 >= self.phi_tol && e1 - k.x >= self.phi_tol;
            if trusted { b } else { SLOW }
        } else {
            b
        }
    }
}

/// `(floor(x), floor(x) as u32)` for `x` in [0, 2^31], NaN excluded: `floor`, then the integer
/// read from the low mantissa bits of `floor(x) + 2^52` (whose ulp is 1). Unlike a float-to-int
/// cast, whose saturating semantics LLVM lowers lane by lane, this vectorises.
#[inline(always)]
fn floor_u32(x: f64) -> (f64, u32) {
    let f = x.floor();
    (f, (f + 4_503_599_627_370_496.0).to_bits() as u32)
}

/// Directions farther than this from unit length (`|len^2 - 1|`) are rejected as outside the sphere,
/// unless the grid was given another tolerance ([`Grid::with_unit_tolerance`]).
pub const UNIT_TOLERANCE: f64 = 1e-6;
