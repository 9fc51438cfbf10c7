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
//! smooth functions with adaptive Gauss-Legendre cubature ([`super::quadrature`]).

use super::quadrature::{Tolerance, integrate_line, integrate_rect, take_unconverged};
use crate::math::{TAU, atan2_approx_f32, cross2, sin_cos};
use crate::support::{PlanarPiece, SphericalPiece, Support};
use glam::{DVec2, DVec3};
use rayon::prelude::*;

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
/// for a line, `nx` cells and `ny = 1`). Cell `(ix, iy)` has index `iy * nx + ix`.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// The domain.
    pub domain: Domain,
    /// Cells along the first coordinate.
    pub nx: u32,
    /// Cells along the second coordinate.
    pub ny: u32,
    lo: DVec2,
    hi: DVec2,
    inv_d: DVec2,
    /// Largest cell index along each axis, as floats (for clamping before the cast).
    last: DVec2,
    /// Half-width (in units of one phi cell) of the band around phi-cell edges inside which the fast
    /// atan2 cannot be trusted to pick the cell.
    phi_eps: f64,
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
    /// A grid; `res = [nx, ny]` (ny is forced to 1 on a line).
    pub fn new(domain: Domain, res: [u32; 2]) -> Result<Grid, DomainError> {
        let (nx, ny) = match domain {
            Domain::Line { .. } => (res[0], 1),
            _ => (res[0], res[1]),
        };
        if !(1..=4096).contains(&nx) || !(1..=4096).contains(&ny) {
            return Err(DomainError::Resolution(res[0], res[1]));
        }
        let (lo, hi) = match domain {
            Domain::Line { min, max } => (DVec2::new(min, 0.0), DVec2::new(max, 1.0)),
            Domain::Plane { min, max } => (min, max),
            Domain::Sphere => (DVec2::new(0.0, -1.0), DVec2::new(TAU, 1.0)),
        };
        if !(lo.is_finite() && hi.is_finite() && hi.x > lo.x && hi.y > lo.y) {
            return Err(DomainError::Empty(domain));
        }
        let inv_d = DVec2::new(nx as f64, ny as f64) / (hi - lo);
        // The fast bin's cell coordinate `phi * nx / (2 pi)` is computed in f32: atan2_approx_f32
        // errs by < 1.3e-5 rad (kept with a margin of ~2x), and the product itself by a few f32
        // ulps of a value up to nx.
        let phi_eps = 2.4e-5 * inv_d.x + 8.0 * nx as f64 * f32::EPSILON as f64;
        let last = DVec2::new((nx - 1) as f64, (ny - 1) as f64);
        Ok(Grid {
            domain,
            nx,
            ny,
            lo,
            hi,
            inv_d,
            last,
            phi_eps,
        })
    }

    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.nx as usize * self.ny as usize
    }

    /// Lower and upper corners of cell `(ix, iy)` in parameter coordinates.
    pub fn cell_rect(&self, ix: u32, iy: u32) -> (DVec2, DVec2) {
        let d = (self.hi - self.lo) / DVec2::new(self.nx as f64, self.ny as f64);
        let a = self.lo + d * DVec2::new(ix as f64, iy as f64);
        // The last cell ends exactly at the domain's end.
        let bx = if ix + 1 == self.nx {
            self.hi.x
        } else {
            self.lo.x + d.x * (ix + 1) as f64
        };
        let by = if iy + 1 == self.ny {
            self.hi.y
        } else {
            self.lo.y + d.y * (iy + 1) as f64
        };
        (a, DVec2::new(bx, by))
    }

    /// The domain's extent in parameter coordinates.
    pub fn extent(&self) -> (DVec2, DVec2) {
        (self.lo, self.hi)
    }

    /// Cell coordinates of `c` (clamped to the grid, so a point on the far edge lands in the last
    /// cell), and whether `c` lies in the closed domain. `max`/`min` then truncate, instead of
    /// `floor`, `clamp` (which can panic) or 64-bit casts, keeps this vectorisable.
    #[inline(always)]
    fn index_fast(&self, c: DVec2) -> (u32, u32, bool) {
        let f = (c - self.lo) * self.inv_d;
        let (_, ix) = floor_u32(f.x.max(0.0).min(self.last.x));
        let (_, iy) = floor_u32(f.y.max(0.0).min(self.last.y));
        let inside = c.x >= self.lo.x && c.x <= self.hi.x && c.y >= self.lo.y && c.y <= self.hi.y;
        (ix, iy, inside)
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

/// A point type the histogram can bin: f64 (line), DVec2 (plane), DVec3 (sphere).
pub trait DomainPoint: Copy + Default + Send + Sync + std::fmt::Debug + 'static {
    /// Name of the domain kind this point type lives in.
    const DOMAIN: &'static str;
    /// Cell index, or [`SLOW`] when the exact path must decide (invalid points, or points too close
    /// to a cell edge for the fast arithmetic). Branch-free so that batches vectorise.
    fn bin_fast(self, grid: &Grid) -> u32;
    /// Exact cell index, or why there is none.
    fn bin_exact(self, grid: &Grid) -> Result<u32, Invalid>;
    /// Parameter coordinates of the point (see the module docs).
    fn to_param(self) -> DVec2;
    /// The point at parameter coordinates `c`.
    fn from_param(c: DVec2) -> Self;
}

impl DomainPoint for f64 {
    const DOMAIN: &'static str = "line";
    #[inline(always)]
    fn bin_fast(self, grid: &Grid) -> u32 {
        let (ix, _, inside) = grid.index_fast(DVec2::new(self, 0.5));
        if inside { ix } else { SLOW }
    }
    fn bin_exact(self, grid: &Grid) -> Result<u32, Invalid> {
        if !self.is_finite() {
            return Err(Invalid::NonFinite);
        }
        let (ix, _, inside) = grid.index_fast(DVec2::new(self, 0.5));
        if inside {
            Ok(ix)
        } else {
            Err(Invalid::Outside)
        }
    }
    fn to_param(self) -> DVec2 {
        DVec2::new(self, 0.5)
    }
    fn from_param(c: DVec2) -> f64 {
        c.x
    }
}

impl DomainPoint for DVec2 {
    const DOMAIN: &'static str = "plane";
    #[inline(always)]
    fn bin_fast(self, grid: &Grid) -> u32 {
        let (ix, iy, inside) = grid.index_fast(self);
        if inside { iy * grid.nx + ix } else { SLOW }
    }
    fn bin_exact(self, grid: &Grid) -> Result<u32, Invalid> {
        if !self.is_finite() {
            return Err(Invalid::NonFinite);
        }
        let (ix, iy, inside) = grid.index_fast(self);
        if !inside {
            return Err(Invalid::Outside);
        }
        Ok(iy * grid.nx + ix)
    }
    fn to_param(self) -> DVec2 {
        self
    }
    fn from_param(c: DVec2) -> DVec2 {
        c
    }
}

/// Directions farther than this from unit length are rejected as outside the sphere.
pub const UNIT_TOLERANCE: f64 = 1e-6;

impl DomainPoint for DVec3 {
    const DOMAIN: &'static str = "sphere";
    #[inline(always)]
    fn bin_fast(self, grid: &Grid) -> u32 {
        let len2 = self.length_squared();
        let unit = (len2 - 1.0).abs() <= UNIT_TOLERANCE;
        // The azimuth's cell in single precision (see `Grid::new` for the error budget).
        let phi = atan2_approx_f32(self.y as f32, self.x as f32);
        let phi = if phi < 0.0 {
            phi + std::f32::consts::TAU
        } else {
            phi
        };
        let fx = (phi * grid.inv_d.x as f32)
            .max(0.0)
            .min(grid.last.x as f32 + 1.0);
        let fl = fx.floor();
        // floor(fx) < 2^23 as an integer from the mantissa of fl + 2^23 (as in `floor_u32`).
        let ix = (fl + 8_388_608.0).to_bits() & 0x7f_ffff;
        let frac = (fx - fl) as f64;
        let near_edge = frac < grid.phi_eps || frac > 1.0 - grid.phi_eps;
        let (_, iz) = floor_u32(((self.z + 1.0) * grid.inv_d.y).max(0.0).min(grid.last.y));
        // Near a pole x and y may be too small for f32 to keep their ratio (subnormal or zero):
        // such points take the exact path.
        let tiny = self.x.abs().max(self.y.abs()) < 1e-30;
        // A unit vector's z is within [-1, 1] up to the unit tolerance, and iz is clamped.
        let ok = unit && !near_edge && !tiny && ix < grid.nx;
        if ok { iz * grid.nx + ix } else { SLOW }
    }
    fn bin_exact(self, grid: &Grid) -> Result<u32, Invalid> {
        if !self.is_finite() {
            return Err(Invalid::NonFinite);
        }
        if (self.length_squared() - 1.0).abs() > UNIT_TOLERANCE {
            return Err(Invalid::NotUnit(self.length()));
        }
        let c = self.to_param();
        let (ix, iy, _) = grid.index_fast(DVec2::new(c.x, c.y.clamp(-1.0, 1.0)));
        Ok(iy * grid.nx + ix)
    }
    fn to_param(self) -> DVec2 {
        let phi = self.y.atan2(self.x);
        DVec2::new(if phi < 0.0 { phi + TAU } else { phi }, self.z)
    }
    #[inline(always)]
    fn from_param(c: DVec2) -> DVec3 {
        let r = (1.0 - c.y * c.y).max(0.0).sqrt();
        let (s, co) = sin_cos(c.x);
        DVec3::new(r * co, r * s, c.y)
    }
}

/// The density misbehaved at a quadrature point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DensityFault {
    /// Where (parameter coordinates).
    pub at: DVec2,
    /// The value returned (NaN, negative or infinite).
    pub value: f64,
}

/// Cell probabilities, and how many cells' adaptive cubature stopped at its depth limit without
/// meeting the tolerance (0 whenever the support description is complete and the density smooth on
/// each piece).
#[derive(Debug, Clone, PartialEq)]
pub struct CellIntegrals {
    /// Integral over each cell, in cell-index order.
    pub values: Vec<f64>,
    /// Cells whose value may be less accurate than the tolerance.
    pub unconverged: u32,
}

/// Integral of `density` (a function of parameter coordinates) over every cell of `grid`,
/// restricted to `support`, in cell-index order. Runs in parallel over rows of cells; the result
/// does not depend on the thread count (each cell is computed on its own, in a fixed order).
///
/// Errors: the support is of the wrong kind for the domain; or the density returned NaN, a
/// negative or an infinite value at some quadrature point (the first such cell's fault is returned).
pub fn cell_integrals<F>(
    grid: &Grid,
    support: &Support,
    density: F,
) -> Result<Result<CellIntegrals, DensityFault>, DomainError>
where
    F: Fn(DVec2) -> f64 + Sync,
{
    match (grid.domain, support) {
        (_, Support::Whole)
        | (Domain::Line { .. }, Support::Line(_))
        | (Domain::Plane { .. }, Support::Plane(_))
        | (Domain::Sphere, Support::Sphere(_)) => {}
        (d, s) => {
            let support = match s {
                Support::Line(_) => "line",
                Support::Plane(_) => "plane",
                Support::Sphere(_) => "sphere",
                Support::Whole => "whole",
            };
            let domain = match d {
                Domain::Line { .. } => "line",
                Domain::Plane { .. } => "plane",
                Domain::Sphere => "sphere",
            };
            return Err(DomainError::SupportMismatch { support, domain });
        }
    }
    let tol = Tolerance::default();
    // One row per work item: rows differ widely in cost (those outside the support are free).
    let rows: Vec<(Vec<f64>, Option<DensityFault>, u32)> = (0..grid.ny as usize)
        .into_par_iter()
        .with_max_len(1)
        .map(|iy| {
            let mut fault: Option<DensityFault> = None;
            let mut out = Vec::with_capacity(grid.nx as usize);
            let mut unconverged = 0;
            for ix in 0..grid.nx {
                let (a, b) = grid.cell_rect(ix, iy as u32);
                let mut f = |c: DVec2| {
                    let v = density(c);
                    if v.is_finite() && v >= 0.0 {
                        v
                    } else {
                        if fault.is_none() {
                            fault = Some(DensityFault { at: c, value: v });
                        }
                        0.0
                    }
                };
                take_unconverged();
                out.push(integrate_cell(&mut f, grid, support, a, b, tol));
                unconverged += u32::from(take_unconverged() > 0);
            }
            (out, fault, unconverged)
        })
        .collect();
    let mut values = Vec::with_capacity(grid.cells());
    let mut unconverged = 0;
    for (row, fault, u) in rows {
        if let Some(f) = fault {
            return Ok(Err(f));
        }
        values.extend(row);
        unconverged += u;
    }
    Ok(Ok(CellIntegrals {
        values,
        unconverged,
    }))
}

fn integrate_cell(
    f: &mut impl FnMut(DVec2) -> f64,
    grid: &Grid,
    support: &Support,
    a: DVec2,
    b: DVec2,
    tol: Tolerance,
) -> f64 {
    match (support, grid.domain) {
        (Support::Whole, Domain::Line { .. }) => {
            integrate_line(&mut |x| f(DVec2::new(x, 0.5)), a.x, b.x, tol)
        }
        (Support::Whole, Domain::Sphere) => {
            spherical_piece(f, &SphericalPiece::Band { z0: -1.0, z1: 1.0 }, a, b, tol)
        }
        (Support::Whole, _) => integrate_rect(f, a, b, tol),
        (Support::Line(iv), _) => iv
            .iter()
            .map(|&[lo, hi]| {
                integrate_line(
                    &mut |x| f(DVec2::new(x, 0.5)),
                    lo.max(a.x),
                    hi.min(b.x),
                    tol,
                )
            })
            .sum(),
        (Support::Plane(pieces), _) => pieces.iter().map(|p| planar_piece(f, p, a, b, tol)).sum(),
        (Support::Sphere(pieces), _) => pieces
            .iter()
            .map(|p| spherical_piece(f, p, a, b, tol))
            .sum(),
    }
}

// ---------------------------------------------------------------------------------------------
// Planar pieces

fn planar_piece(
    f: &mut impl FnMut(DVec2) -> f64,
    piece: &PlanarPiece,
    a: DVec2,
    b: DVec2,
    tol: Tolerance,
) -> f64 {
    let (pmin, pmax) = piece.bounds();
    let lo = a.max(pmin);
    let hi = b.min(pmax);
    if !(hi.x > lo.x && hi.y > lo.y) {
        return 0.0;
    }
    match piece {
        PlanarPiece::Rect { .. } => integrate_rect(f, lo, hi, tol),
        PlanarPiece::Grid { min, max, nx, ny } => {
            let xs = grid_splits(lo.x, hi.x, min.x, max.x, *nx);
            let ys = grid_splits(lo.y, hi.y, min.y, max.y, *ny);
            let mut sum = 0.0;
            for j in 0..ys.len() - 1 {
                for i in 0..xs.len() - 1 {
                    sum += integrate_rect(
                        f,
                        DVec2::new(xs[i], ys[j]),
                        DVec2::new(xs[i + 1], ys[j + 1]),
                        tol,
                    );
                }
            }
            sum
        }
        PlanarPiece::Polygon(v) => polygon_in_rect(f, v, lo, hi, tol),
        PlanarPiece::Disk { center, radius } => disk_in_rect(f, *center, *radius, lo, hi, tol),
    }
}

/// `[lo, grid lines strictly inside (lo, hi)..., hi]` for `n` equal cells on [min, max].
fn grid_splits(lo: f64, hi: f64, min: f64, max: f64, n: u32) -> Vec<f64> {
    let mut v = vec![lo];
    let d = (max - min) / n as f64;
    let first = ((lo - min) / d).floor() as i64 + 1;
    let mut k = first.max(1);
    while k < n as i64 {
        let x = if k == n as i64 {
            max
        } else {
            min + d * k as f64
        };
        if x >= hi {
            break;
        }
        if x > lo {
            v.push(x);
        }
        k += 1;
    }
    v.push(hi);
    v
}

/// Sutherland-Hodgman clip of a convex polygon (counter-clockwise) to the rectangle [a, b].
fn clip_to_rect(poly: &[DVec2], a: DVec2, b: DVec2) -> Vec<DVec2> {
    let mut cur: Vec<DVec2> = poly.to_vec();
    // Each half-plane as (axis, bound, keep_greater).
    for (axis, bound, greater) in [
        (0, a.x, true),
        (0, b.x, false),
        (1, a.y, true),
        (1, b.y, false),
    ] {
        if cur.is_empty() {
            break;
        }
        let inside = |p: DVec2| {
            if greater {
                p[axis] >= bound
            } else {
                p[axis] <= bound
            }
        };
        let mut next = Vec::with_capacity(cur.len() + 2);
        for i in 0..cur.len() {
            let p = cur[i];
            let q = cur[(i + 1) % cur.len()];
            let (pin, qin) = (inside(p), inside(q));
            if pin {
                next.push(p);
            }
            if pin != qin {
                let t = (bound - p[axis]) / (q[axis] - p[axis]);
                let mut x = p + (q - p) * t;
                x[axis] = bound;
                next.push(x);
            }
        }
        cur = next;
    }
    cur
}

/// Integral over (convex polygon) ∩ [a, b], by vertical trapezoids mapped to rectangles.
fn polygon_in_rect(
    f: &mut impl FnMut(DVec2) -> f64,
    poly: &[DVec2],
    a: DVec2,
    b: DVec2,
    tol: Tolerance,
) -> f64 {
    let mut q = clip_to_rect(poly, a, b);
    if q.len() < 3 {
        return 0.0;
    }
    // Either orientation is accepted: the slab decomposition below needs counter-clockwise.
    if polygon_area(&q) < 0.0 {
        q.reverse();
    }
    if polygon_area(&q) == 0.0 {
        return 0.0;
    }
    let mut xs: Vec<f64> = q.iter().map(|p| p.x).collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    let mut sum = 0.0;
    for w in xs.windows(2) {
        let (xl, xr) = (w[0], w[1]);
        if xr - xl <= 0.0 {
            continue;
        }
        // In a counter-clockwise polygon, edges running left to right form the lower chain.
        let mut lower = None;
        let mut upper = None;
        for i in 0..q.len() {
            let (p, r) = (q[i], q[(i + 1) % q.len()]);
            if p.x <= xl && r.x >= xr && r.x > p.x {
                lower = Some((p, r));
            } else if r.x <= xl && p.x >= xr && p.x > r.x {
                upper = Some((r, p));
            }
        }
        let (Some((l0, l1)), Some((u0, u1))) = (lower, upper) else {
            continue;
        };
        let at = |(p, r): (DVec2, DVec2), x: f64| p.y + (r.y - p.y) * (x - p.x) / (r.x - p.x);
        let mut g = |c: DVec2| {
            let lo = at((l0, l1), c.x);
            let hi = at((u0, u1), c.x);
            let h = hi - lo;
            if h <= 0.0 {
                0.0
            } else {
                f(DVec2::new(c.x, lo + c.y * h)) * h
            }
        };
        sum += integrate_rect(&mut g, DVec2::new(xl, 0.0), DVec2::new(xr, 1.0), tol);
    }
    sum
}

fn polygon_area(q: &[DVec2]) -> f64 {
    (0..q.len())
        .map(|i| cross2(q[i], q[(i + 1) % q.len()]))
        .sum::<f64>()
        * 0.5
}

/// Distances `[enter, exit]` along the ray `c + t d` through the rectangle [a, b] (slab method);
/// `enter > exit` when it misses.
#[inline]
fn ray_box(c: DVec2, d: DVec2, a: DVec2, b: DVec2) -> (f64, f64) {
    let mut t0 = f64::NEG_INFINITY;
    let mut t1 = f64::INFINITY;
    for k in 0..2 {
        if d[k] == 0.0 {
            if c[k] < a[k] || c[k] > b[k] {
                return (1.0, 0.0);
            }
        } else {
            let (ta, tb) = ((a[k] - c[k]) / d[k], (b[k] - c[k]) / d[k]);
            t0 = t0.max(ta.min(tb));
            t1 = t1.min(ta.max(tb));
        }
    }
    (t0, t1)
}

/// Integral over disk(c, R) ∩ [a, b]. Cells inside the disk and away from its centre are smooth in
/// Cartesian coordinates; the others are integrated in polar coordinates about the centre, cut at
/// every angle where the radial limits change form.
fn disk_in_rect(
    f: &mut impl FnMut(DVec2) -> f64,
    c: DVec2,
    radius: f64,
    a: DVec2,
    b: DVec2,
    tol: Tolerance,
) -> f64 {
    let corners = [a, DVec2::new(b.x, a.y), b, DVec2::new(a.x, b.y)];
    let r2 = radius * radius;
    let centre_in = c.x >= a.x && c.x <= b.x && c.y >= a.y && c.y <= b.y;
    if !centre_in && corners.iter().all(|p| (*p - c).length_squared() <= r2) {
        return integrate_rect(f, a, b, tol);
    }
    if corners.iter().all(|p| (*p - c).length_squared() >= r2) {
        // All corners outside: the disk still overlaps if the centre's nearest point is inside.
        let near = c.clamp(a, b);
        if (near - c).length_squared() >= r2 {
            return 0.0;
        }
    }
    let mut angles = vec![
        -std::f64::consts::PI,
        -std::f64::consts::FRAC_PI_2,
        0.0,
        std::f64::consts::FRAC_PI_2,
        std::f64::consts::PI,
    ];
    for p in corners {
        let d = p - c;
        if d != DVec2::ZERO {
            angles.push(d.y.atan2(d.x));
        }
    }
    // Where the circle crosses the rectangle's edges.
    for (axis, v, lo, hi) in [
        (0, a.x, a.y, b.y),
        (0, b.x, a.y, b.y),
        (1, a.y, a.x, b.x),
        (1, b.y, a.x, b.x),
    ] {
        let other = 1 - axis;
        let dv = v - c[axis];
        let h2 = r2 - dv * dv;
        if h2 < 0.0 {
            continue;
        }
        let h = h2.sqrt();
        for s in [-h, h] {
            let w = c[other] + s;
            if w >= lo && w <= hi {
                let mut d = DVec2::ZERO;
                d[axis] = dv;
                d[other] = s;
                angles.push(d.y.atan2(d.x));
            }
        }
    }
    angles.sort_by(f64::total_cmp);
    angles.dedup();
    let limits = |phi: f64| {
        let (s, co) = sin_cos(phi);
        let (t0, t1) = ray_box(c, DVec2::new(co, s), a, b);
        (t0.max(0.0), t1.min(radius), DVec2::new(co, s))
    };
    let mut sum = 0.0;
    for w in angles.windows(2) {
        let (p0, p1) = (w[0], w[1]);
        if p1 - p0 <= 1e-15 {
            continue;
        }
        let (r0, r1, _) = limits(0.5 * (p0 + p1));
        if r1 <= r0 {
            continue;
        }
        let mut g = |q: DVec2| {
            let (r0, r1, d) = limits(q.x);
            let h = r1 - r0;
            if h <= 0.0 {
                return 0.0;
            }
            let r = r0 + q.y * h;
            f(c + d * r) * r * h
        };
        sum += integrate_rect(&mut g, DVec2::new(p0, 0.0), DVec2::new(p1, 1.0), tol);
    }
    sum
}

// ---------------------------------------------------------------------------------------------
// Spherical pieces, in (phi, z) coordinates

fn spherical_piece(
    f: &mut impl FnMut(DVec2) -> f64,
    piece: &SphericalPiece,
    a: DVec2,
    b: DVec2,
    tol: Tolerance,
) -> f64 {
    match piece {
        SphericalPiece::Band { z0, z1 } => {
            let (lo, hi) = (a.y.max(*z0), b.y.min(*z1));
            if hi <= lo {
                return 0.0;
            }
            // A cell reaching both poles is split so that each half has one pole to substitute at.
            if lo <= -1.0 && hi >= 1.0 {
                return z_band(f, a.x, b.x, lo, 0.0, tol) + z_band(f, a.x, b.x, 0.0, hi, tol);
            }
            z_band(f, a.x, b.x, lo, hi, tol)
        }
        SphericalPiece::Polygon { normals } => spherical_polygon_in_cell(f, normals, a, b, tol),
    }
}

/// Integral over phi in [p0, p1], z in [lo, hi], through [`z_map`].
fn z_band(
    f: &mut impl FnMut(DVec2) -> f64,
    p0: f64,
    p1: f64,
    lo: f64,
    hi: f64,
    tol: Tolerance,
) -> f64 {
    let mut g = |q: DVec2| {
        let (z, dz) = z_map(lo, hi, q.y);
        f(DVec2::new(q.x, z)) * dz
    };
    integrate_rect(&mut g, DVec2::new(p0, 0.0), DVec2::new(p1, 1.0), tol)
}

/// Map t in [0, 1] to z in [lo, hi], returning (z, dz/dt). Near a pole, smooth functions of the
/// direction are not smooth in z (x = sqrt(1 - z^2) cos phi has an infinite derivative at z = 1),
/// but they are smooth in `s = sqrt(1 - z)`: so an interval ending at z = 1 uses
/// `z = hi - (hi - lo)(1 - t)^2` (and one starting at z = -1 the mirror image), which restores
/// the fast convergence of Gauss-Legendre there.
#[inline]
fn z_map(lo: f64, hi: f64, t: f64) -> (f64, f64) {
    let d = hi - lo;
    if hi >= 1.0 && lo > -1.0 {
        let s = 1.0 - t;
        (hi - d * s * s, 2.0 * d * s)
    } else if lo <= -1.0 && hi < 1.0 {
        (lo + d * t * t, 2.0 * d * t)
    } else {
        (lo + d * t, d)
    }
}

/// The z-interval of the meridian at azimuth `phi` inside `{n_i . w >= 0}` ∩ [za, zb].
///
/// On the meridian `w = (sqrt(1 - z^2) cos phi, sqrt(1 - z^2) sin phi, z)`, `n . w >= 0` holds on one
/// interval ending at a pole: `z >= -s / sqrt(n_z^2 + s^2)` if `n_z > 0`, `z <= s / sqrt(...)` if
/// `n_z < 0`, with `s = n_x cos phi + n_y sin phi`; if `n_z = 0` it holds on the whole meridian when
/// `s >= 0` and nowhere otherwise.
#[inline]
fn meridian_range(normals: &[DVec3], phi: f64, za: f64, zb: f64) -> (f64, f64) {
    let (sp, cp) = sin_cos(phi);
    let (mut lo, mut hi) = (za, zb);
    for n in normals {
        let s = n.x * cp + n.y * sp;
        if n.z > 0.0 {
            lo = lo.max(-s / (n.z * n.z + s * s).sqrt());
        } else if n.z < 0.0 {
            hi = hi.min(s / (n.z * n.z + s * s).sqrt());
        } else if s < 0.0 {
            return (1.0, -1.0);
        }
    }
    (lo, hi)
}

/// Azimuths in [0, 2 pi) where `n_x cos phi + n_y sin phi = target`.
fn solve_azimuth(n: DVec3, target: f64, out: &mut Vec<f64>) {
    let rho = (n.x * n.x + n.y * n.y).sqrt();
    if rho < 1e-300 || target.abs() > rho {
        return;
    }
    let psi = n.y.atan2(n.x);
    let delta = (target / rho).clamp(-1.0, 1.0).acos();
    for p in [psi + delta, psi - delta] {
        out.push(p.rem_euclid(TAU));
    }
}

/// Integral over (convex spherical polygon) ∩ cell [a, b] in (phi, z). The phi-range is cut where
/// the active boundary changes: where two great circles meet (the points ±(n_i x n_j)), where a
/// great circle crosses the cell's z-bounds, and where a circle is vertical (s = 0). Between cuts
/// the meridian interval's ends are smooth functions of phi, and (phi, t) -> z = z_map(lo, hi, t)
/// maps a rectangle onto the region (with the pole substitution where it reaches a pole).
fn spherical_polygon_in_cell(
    f: &mut impl FnMut(DVec2) -> f64,
    normals: &[DVec3],
    a: DVec2,
    b: DVec2,
    tol: Tolerance,
) -> f64 {
    let mut cuts = vec![a.x, b.x];
    for (i, n) in normals.iter().enumerate() {
        for c in [a.y, b.y] {
            if c.abs() < 1.0 {
                solve_azimuth(*n, -c * n.z / (1.0 - c * c).sqrt(), &mut cuts);
            }
        }
        solve_azimuth(*n, 0.0, &mut cuts);
        for m in &normals[i + 1..] {
            let d = n.cross(*m);
            if d.x * d.x + d.y * d.y > 1e-300 {
                for e in [d, -d] {
                    cuts.push(e.y.atan2(e.x).rem_euclid(TAU));
                }
            }
        }
    }
    cuts.retain(|&p| p >= a.x && p <= b.x);
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    let mut sum = 0.0;
    for w in cuts.windows(2) {
        let (p0, p1) = (w[0], w[1]);
        if p1 - p0 <= 1e-15 {
            continue;
        }
        let (lo, hi) = meridian_range(normals, 0.5 * (p0 + p1), a.y, b.y);
        if hi <= lo {
            continue;
        }
        let mut g = |q: DVec2| {
            let (lo, hi) = meridian_range(normals, q.x, a.y, b.y);
            if hi <= lo {
                return 0.0;
            }
            let (z, dz) = z_map(lo, hi, q.y);
            f(DVec2::new(q.x, z)) * dz
        };
        sum += integrate_rect(&mut g, DVec2::new(p0, 0.0), DVec2::new(p1, 1.0), tol);
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    fn total(grid: &Grid, support: &Support, f: impl Fn(DVec2) -> f64 + Sync) -> f64 {
        cell_integrals(grid, support, f)
            .unwrap()
            .unwrap()
            .values
            .iter()
            .sum()
    }

    #[test]
    fn areas_of_supports_are_exact() {
        let g = Grid::new(
            Domain::Plane {
                min: DVec2::splat(-1.0),
                max: DVec2::ONE,
            },
            [7, 9],
        )
        .unwrap();
        let disk = total(&g, &Support::unit_disk(), |_| 1.0);
        assert!(
            (disk - std::f64::consts::PI).abs() < 1e-12,
            "disk area {disk}"
        );
        let tri = Support::Plane(vec![PlanarPiece::Polygon(vec![
            DVec2::new(-0.9, -0.8),
            DVec2::new(0.7, -0.3),
            DVec2::new(0.1, 0.95),
        ])]);
        let exact = 0.5 * cross2(DVec2::new(1.6, 0.5), DVec2::new(1.0, 1.75));
        assert!((total(&g, &tri, |_| 1.0) - exact).abs() < 1e-13);
        // 1 / (2 pi r) integrates to 1 over the unit disk despite the singularity.
        let naive = total(&g, &Support::unit_disk(), |p| {
            1.0 / (std::f64::consts::TAU * p.length())
        });
        assert!((naive - 1.0).abs() < 1e-10, "naive {naive}");
        // Off-centre disk cut by the domain edge: half of it inside.
        let half = Support::Plane(vec![PlanarPiece::Disk {
            center: DVec2::new(1.0, 0.0),
            radius: 0.5,
        }]);
        assert!((total(&g, &half, |_| 1.0) - std::f64::consts::PI * 0.125).abs() < 1e-12);
    }

    #[test]
    fn per_cell_disk_areas_match_a_closed_form() {
        // Area of the unit disk in the quadrant cell [0, 1]^2 split 2 x 2: compare with the exact
        // integral of sqrt(1 - x^2) over each column, by symmetry.
        let g = Grid::new(
            Domain::Plane {
                min: DVec2::ZERO,
                max: DVec2::ONE,
            },
            [2, 2],
        )
        .unwrap();
        let cells = cell_integrals(&g, &Support::unit_disk(), |_| 1.0)
            .unwrap()
            .unwrap()
            .values;
        // F(x) = int_0^x sqrt(1 - t^2) dt = (x sqrt(1 - x^2) + asin x) / 2.
        let big_f = |x: f64| 0.5 * (x * (1.0 - x * x).sqrt() + x.asin());
        let xh = 0.5f64;
        let ys = (1.0 - xh * xh).sqrt(); // circle height at x = 1/2
        // Cell (0, 0) = [0, .5]^2 is fully inside.
        assert!((cells[0] - 0.25).abs() < 1e-14);
        // Cell (1, 0) = [.5, 1] x [0, .5]: int over x of min(.5, sqrt(1 - x^2)).
        let xc = (1.0 - 0.25f64).sqrt(); // where the circle height is 1/2
        let c10 = 0.5 * (xc - xh) + (big_f(1.0) - big_f(xc));
        assert!((cells[1] - c10).abs() < 1e-13, "{} vs {c10}", cells[1]);
        // Cell (1, 1) = [.5, 1]^2: int over x of max(0, sqrt(1 - x^2) - 1/2).
        let c11 = (big_f(xc) - big_f(xh)) - 0.5 * (xc - xh);
        assert!((cells[3] - c11).abs() < 1e-13, "{} vs {c11}", cells[3]);
        let _ = ys;
    }

    #[test]
    fn spherical_pieces_have_the_right_solid_angle() {
        let g = Grid::new(Domain::Sphere, [13, 7]).unwrap();
        let cap = total(&g, &Support::cap(0.3), |_| 1.0);
        assert!((cap - TAU * 0.7).abs() < 1e-12);
        // The octant x, y, z >= 0 as a spherical polygon: solid angle pi / 2.
        let oct = Support::Sphere(vec![SphericalPiece::Polygon {
            normals: vec![DVec3::X, DVec3::Y, DVec3::Z],
        }]);
        assert!((total(&g, &oct, |_| 1.0) - std::f64::consts::FRAC_PI_2).abs() < 1e-11);
        // A lune between the hemisphere z > 0 and a tilted hemisphere.
        let n = DVec3::new(0.6, 0.0, 0.8);
        let lune = Support::Sphere(vec![SphericalPiece::Polygon {
            normals: vec![DVec3::Z, n],
        }]);
        let dihedral = std::f64::consts::PI - n.dot(DVec3::Z).acos();
        assert!((total(&g, &lune, |_| 1.0) - 2.0 * dihedral).abs() < 1e-10);
        // A spherical triangle away from the poles, against Van Oosterom-Strackee.
        let (p, q, r) = (
            DVec3::new(1.0, 0.1, 0.2).normalize(),
            DVec3::new(0.2, 1.0, 0.3).normalize(),
            DVec3::new(0.5, 0.4, 1.0).normalize(),
        );
        let normals = crate::warp::spherical_polygon_normals(&[p, q, r]);
        let tri = Support::Sphere(vec![SphericalPiece::Polygon { normals }]);
        let exact = crate::warp::spherical_triangle_area(p, q, r);
        assert!((total(&g, &tri, |_| 1.0) - exact).abs() < 1e-11);
    }

    #[test]
    fn binning_agrees_with_the_exact_path() {
        let rng = crate::rng::Counter::new(1, "bin", 0);
        for res in [[101, 50], [7, 3], [1, 1], [4096, 4096], [4095, 17]] {
            let g = Grid::new(Domain::Sphere, res).unwrap();
            let dphi = TAU / res[0] as f64;
            let mut slow = 0;
            let n = 200_000u64;
            for i in 0..n {
                let u = DVec2::new(rng.f64_at(2 * i), rng.f64_at(2 * i + 1));
                let w = if i % 2 == 0 {
                    crate::warp::square_to_uniform_sphere(u)
                } else {
                    // Right at a cell edge in phi, give or take a few ulps to 1e-5 cells.
                    let k = (u.x * res[0] as f64).floor();
                    let off = [0.0, 1e-15, -1e-15, 1e-9, -1e-9, 1e-5, -1e-5][i as usize / 2 % 7];
                    DVec3::from_param(DVec2::new((k + off) * dphi, 2.0 * u.y - 1.0))
                };
                let fast = w.bin_fast(&g);
                let exact = w.bin_exact(&g).unwrap();
                assert!(
                    fast == SLOW || fast == exact,
                    "{res:?} {w:?}: {fast} vs {exact}"
                );
                slow += u64::from(fast == SLOW && i % 2 == 0);
            }
            // Random directions need the exact path about as often as they fall within the
            // margin of an edge (2 phi_eps of each cell's width): 0.08% at 101 cells, 4% at 4096.
            let expect = (n / 2) as f64 * 2.0 * g.phi_eps;
            assert!(
                (slow as f64) < 1.3 * expect + 50.0,
                "{res:?}: {slow} of {} slow, expected about {expect:.0}",
                n / 2
            );
        }
        let g = Grid::new(Domain::Sphere, [101, 50]).unwrap();
        // At a pole, azimuths of directions whose x and y underflow f32 are still placed exactly.
        for (x, y) in [
            (1.0e-45, 1.9e-45),
            (1e-44, 2e-44),
            (-3e-40, 1e-40),
            (1e-200, -1e-200),
        ] {
            let w = DVec3::new(x, y, 1.0);
            let exact = w.bin_exact(&g).unwrap();
            assert!(w.bin_fast(&g) == SLOW || w.bin_fast(&g) == exact, "{w:?}");
        }
        assert_eq!(DVec3::new(f64::NAN, 0.0, 1.0).bin_fast(&g), SLOW);
        assert_eq!(
            DVec3::new(0.0, 0.0, 1.1).bin_exact(&g),
            Err(Invalid::NotUnit(1.1))
        );
        let p = Grid::new(
            Domain::Plane {
                min: DVec2::ZERO,
                max: DVec2::ONE,
            },
            [4, 4],
        )
        .unwrap();
        assert_eq!(DVec2::new(1.0, 1.0).bin_exact(&p), Ok(15));
        assert_eq!(
            DVec2::new(1.0 + 1e-12, 0.5).bin_exact(&p),
            Err(Invalid::Outside)
        );
    }
}
