//! The probability of every cell of a grid under a density: each cell cut along the support's
//! pieces (see `plane` and `sphere`) and the smooth parts integrated by adaptive cubature.

use super::plane::planar_piece;
use super::sphere::spherical_piece;
use super::{Domain, DomainError, Grid};
use crate::stats::quadrature::{
    Tolerance, integrate_line, integrate_rect, take_error, take_unconverged,
};
use crate::support::{SphericalPiece, Support};
use glam::DVec2;
use rayon::prelude::*;

/// The density misbehaved at a quadrature point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DensityFault {
    /// Where (parameter coordinates).
    pub at: DVec2,
    /// The value returned (NaN, negative or infinite).
    pub value: f64,
}

/// Cell probabilities with their error bounds, and how many cells' values are less accurate
/// than required (0 whenever the support description is complete and the density smooth on each
/// piece).
#[derive(Debug, Clone, PartialEq)]
pub struct CellIntegrals {
    /// Integral over each cell, in cell-index order.
    pub values: Vec<f64>,
    /// Error bound of each cell's integral: the sum, over the rectangles whose values the
    /// adaptive cubature kept, of the difference `|G8 - G4|` of its two Gauss-Legendre rules (see
    /// [`crate::stats::quadrature::take_error`]).
    pub errors: Vec<f64>,
    /// Cells whose value may be less accurate than required: for a grid with
    /// [`Grid::with_samples`]`(n)`, those whose error bound exceeds [`count_tolerance`] even after
    /// refinement; for a grid without, those whose cubature hit its depth limit.
    pub unconverged: u32,
}

impl CellIntegrals {
    /// Error bound of the total `sum_i v_i`: the cells' bounds added, plus the rounding of the
    /// sum itself (`cells x eps x |total|`, a bound for summing in order).
    pub fn error_bound(&self) -> f64 {
        let total: f64 = self.values.iter().sum();
        self.errors.iter().sum::<f64>() + self.values.len() as f64 * f64::EPSILON * total.abs()
    }
}

/// The error a cell's probability `v` may have in a test of `n` samples (infinite for `n = 0`):
/// `0.1 sqrt(max(n v, 1)) / n`, so that the expected count `E = n v` errs by at most a tenth of
/// its Poisson noise `sqrt(E)` (counts below 1 are held to 0.1 of one count).
///
/// Why a tenth: an error `d` in `E` adds about `d^2 / E <= 0.01` to that cell's term of Pearson's
/// statistic, whose own standard deviation is `sqrt(2)` per cell; and the bound is on the coarser
/// rule's error, which the kept 8-point value usually beats by orders of magnitude.
pub fn count_tolerance(v: f64, n: u64) -> f64 {
    if n == 0 {
        return f64::INFINITY;
    }
    let n = n as f64;
    0.1 * (n * v).max(1.0).sqrt() / n
}

/// How far below the grid's relative tolerance the refinement of a cell may go: a density
/// computed in single precision is noisy at ~1e-7 relative (the reason its grid's tolerance is
/// 1e-5), and a rule cannot converge below its noise, only refine to its depth limit at great
/// cost; 1/100 of the tolerance stays above that noise for both precisions.
const REFINE_FLOOR: f64 = 1e-2;

/// Integral of `density` (a function of parameter coordinates) over every cell of `grid`,
/// restricted to `support`, in cell-index order, with each cell's error bound. Runs in parallel
/// over rows of cells; the result does not depend on the thread count (each cell is computed on
/// its own, in a fixed order).
///
/// Each cell is integrated at the grid's relative tolerance. For a grid serving `n` samples
/// ([`Grid::with_samples`]), a cell whose error bound exceeds [`count_tolerance`]`(v, n)` is
/// integrated again at the relative tolerance that bound asks for (`tol / (2 v)`, but no lower
/// than 1/100 of the grid's): refinement only where the test would notice. A cell whose cubature
/// hit its depth limit is not integrated again (a tighter tolerance refines only the leaves that
/// already met the old one); if its bound is too large it counts as unconverged.
///
/// Errors: the support is of the wrong kind for the domain, or a piece's fields are out of range
/// ([`Support::validate`]); or the density returned NaN, a
/// negative or an infinite value at some quadrature point (the first such cell's fault is returned).
pub fn cell_integrals<F>(
    grid: &Grid,
    support: &Support,
    density: F,
) -> Result<Result<CellIntegrals, DensityFault>, DomainError>
where
    F: Fn(DVec2) -> f64 + Sync,
{
    check_support(grid, support)?;
    // One row per work item: rows differ widely in cost (those outside the support are free). A
    // grid of one row (the resolution rule's strips along x) is split into its cells instead.
    let per_item = if grid.ny == 1 { 1 } else { grid.nx };
    let items = grid.cells() as u32 / per_item;
    let rows: Vec<Vec<CellValue>> = (0..items)
        .into_par_iter()
        .with_max_len(1)
        .map(|item| {
            (item * per_item..(item + 1) * per_item)
                .map(|i| cell_integral(grid, support, i, &mut |c| density(c)))
                .collect()
        })
        .collect();
    Ok(CellIntegrals::from_cells(rows.into_iter().flatten()))
}

/// Errors of [`cell_integrals`] that concern the support alone: of the wrong kind for the
/// grid's domain, or a piece's fields out of range ([`Support::validate`]). [`cell_integral`]
/// expects a support this accepted.
pub fn check_support(grid: &Grid, support: &Support) -> Result<(), DomainError> {
    // `Whole` fits every domain; otherwise the support's kind must be the domain's.
    let domain = grid.domain.kind();
    if let Some(kind) = support.kind()
        && kind != domain
    {
        return Err(DomainError::SupportMismatch {
            support: kind.name(),
            domain: domain.name(),
        });
    }
    Ok(support.validate()?)
}

/// One cell's integral (see [`cell_integral`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellValue {
    /// The density's integral over the cell, restricted to the support.
    pub value: f64,
    /// Its error bound (see [`CellIntegrals::errors`]).
    pub error: f64,
    /// Whether it may be less accurate than required (see [`CellIntegrals::unconverged`]).
    pub missed: bool,
    /// The density's first fault in the cell, in evaluation order.
    pub fault: Option<DensityFault>,
}

impl CellIntegrals {
    /// The cells' values in cell-index order, or the first faulty cell's fault.
    pub fn from_cells(cells: impl IntoIterator<Item = CellValue>) -> Result<Self, DensityFault> {
        let (mut values, mut errors, mut unconverged) = (Vec::new(), Vec::new(), 0);
        for c in cells {
            if let Some(f) = c.fault {
                return Err(f);
            }
            values.push(c.value);
            errors.push(c.error);
            unconverged += u32::from(c.missed);
        }
        Ok(CellIntegrals {
            values,
            errors,
            unconverged,
        })
    }
}

/// The integral of `density` over cell `i` of `grid` (index `ix + nx iy`), restricted to
/// `support` (which [`check_support`] accepted), as [`cell_integrals`] computes each cell: it
/// depends on nothing but the cell and the density's values, so callers may compute any subset
/// of cells, in any order, on any thread. `density` is called in a fixed order, a function of
/// the values it returned before.
pub fn cell_integral(
    grid: &Grid,
    support: &Support,
    i: u32,
    density: &mut impl FnMut(DVec2) -> f64,
) -> CellValue {
    let tol = Tolerance {
        rel: grid.cubature_tolerance(),
        abs: grid.cubature_abs(),
        ..Tolerance::default()
    };
    let n = grid.samples();
    let mut fault: Option<DensityFault> = None;
    let (ix, iy) = (i % grid.nx, i / grid.nx);
    let (a, b) = grid.cell_rect(ix, iy);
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
    let (mut v, mut err, mut hit_depth) = measured(&mut f, grid, support, a, b, tol);
    let need = count_tolerance(v, n);
    if err > need && !hit_depth {
        let rel = (0.5 * need / v).max(REFINE_FLOOR * tol.rel);
        let finer = Tolerance {
            rel: rel.min(tol.rel),
            abs: tol.abs.min(0.5 * need),
            ..tol
        };
        (v, err, hit_depth) = measured(&mut f, grid, support, a, b, finer);
    }
    CellValue {
        value: v,
        error: err,
        missed: if n == 0 { hit_depth } else { err > need },
        fault,
    }
}

/// One cell's integral at `tol`, its error bound, and whether the cubature hit its depth limit
/// (read from the quadrature's per-thread tallies, which this resets first).
fn measured(
    f: &mut impl FnMut(DVec2) -> f64,
    grid: &Grid,
    support: &Support,
    a: DVec2,
    b: DVec2,
    tol: Tolerance,
) -> (f64, f64, bool) {
    take_unconverged();
    take_error();
    let v = integrate_cell(f, grid, support, a, b, tol);
    (v, take_error(), take_unconverged() > 0)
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

/// Sum of the cell integrals (for tests of exact areas).
#[cfg(test)]
pub(super) fn total(grid: &Grid, support: &Support, f: impl Fn(DVec2) -> f64 + Sync) -> f64 {
    cell_integrals(grid, support, f)
        .unwrap()
        .unwrap()
        .values
        .iter()
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::TAU;

    fn square(n: u32) -> Grid {
        Grid::new(
            Domain::Plane {
                min: DVec2::ZERO,
                max: DVec2::ONE,
            },
            [n, n],
        )
        .unwrap()
    }

    /// A narrow Gaussian bump at (0.37, 0.61), width 0.04, and its integral over [0, 1]^2
    /// (the mass outside the square is below 1e-40).
    fn bump(c: DVec2) -> f64 {
        let d = c - DVec2::new(0.37, 0.61);
        (-d.length_squared() / (2.0 * 0.04 * 0.04)).exp()
    }
    const BUMP_MASS: f64 = TAU * 0.04 * 0.04;

    #[test]
    fn the_error_bound_covers_the_total_error() {
        let c = cell_integrals(&square(10), &Support::Whole, bump)
            .unwrap()
            .unwrap();
        let total: f64 = c.values.iter().sum();
        let bound = c.error_bound();
        assert!((total - BUMP_MASS).abs() <= bound, "{total} {bound:e}");
        // At relative tolerance 1e-10 per cell the total is known to about that.
        assert!(bound < 1e-10 * BUMP_MASS * 10.0, "{bound:e}");
        assert_eq!(c.unconverged, 0);
        // A discontinuity the support does not describe (a step at x = 1/3, inside a cell of
        // 64): the cubature stops at its depth limit there, and its bound still covers the error.
        let line = Grid::new(Domain::Line { min: 0.0, max: 1.0 }, [64, 1]).unwrap();
        let step = |c: DVec2| if c.x < 1.0 / 3.0 { 0.5 } else { 1.25 };
        let c = cell_integrals(&line, &Support::Whole, step)
            .unwrap()
            .unwrap();
        let total: f64 = c.values.iter().sum();
        let exact = 0.5 / 3.0 + 1.25 * 2.0 / 3.0;
        assert!((total - exact).abs() <= c.error_bound(), "{total} {exact}");
        assert!(c.error_bound() > 1e-12, "{:e}", c.error_bound());
        assert_eq!(c.unconverged, 1, "no samples: the depth limit counts");
    }

    #[test]
    fn cells_are_refined_to_a_tenth_of_their_counts_noise() {
        // At a loose tolerance (1e-3) the bump's cells meet their counts' noise at 10^4 samples,
        // but not at the count `n` where the first cell's bound reaches a tenth of its noise
        // (times 4): there those cells are integrated again, and then meet it.
        let g = square(10).with_cubature_tolerance(1e-3);
        let coarse = cell_integrals(&g, &Support::Whole, bump).unwrap().unwrap();
        // e > 0.1 sqrt(v / n) once n > 0.01 v / e^2.
        let first = coarse
            .values
            .iter()
            .zip(&coarse.errors)
            .filter(|&(_, &e)| e > 0.0)
            .map(|(&v, &e)| 0.01 * v / (e * e))
            .fold(f64::INFINITY, f64::min);
        let n = (4.0 * first).ceil() as u64;
        assert!(n <= 1 << 40, "first cell to miss at n = {first:e}");
        let missed = |c: &CellIntegrals| {
            c.values
                .iter()
                .zip(&c.errors)
                .filter(|&(&v, &e)| e > count_tolerance(v, n))
                .count()
        };
        assert!(missed(&coarse) > 0, "n = {n}");
        let fine = cell_integrals(&g.clone().with_samples(n), &Support::Whole, bump)
            .unwrap()
            .unwrap();
        assert_eq!(missed(&fine), 0, "n = {n}");
        assert_eq!(fine.unconverged, 0);
        let total: f64 = fine.values.iter().sum();
        assert!((total - BUMP_MASS).abs() <= fine.error_bound());
        let small = cell_integrals(&g.with_samples(10_000), &Support::Whole, bump)
            .unwrap()
            .unwrap();
        assert_eq!(small, coarse, "nothing to refine at 10^4");
    }

    #[test]
    fn an_unconverged_cell_counts_only_where_it_matters() {
        let line = Grid::new(Domain::Line { min: 0.0, max: 1.0 }, [64, 1]).unwrap();
        let step = |c: DVec2| if c.x < 1.0 / 3.0 { 0.5 } else { 1.25 };
        let at = |n: u64| {
            cell_integrals(&line.clone().with_samples(n), &Support::Whole, step)
                .unwrap()
                .unwrap()
        };
        // The step's cell errs by far less than a tenth of its count's noise at 10^4 samples,
        // and by more at 2^40: there it is reported.
        let few = at(10_000);
        assert_eq!(few.unconverged, 0);
        let many = at(1 << 40);
        assert_eq!(many.unconverged, 1);
        assert_eq!(
            many.values, few.values,
            "a depth-limited cell is not redone"
        );
        // Declared, the step is a boundary: every cell converges at any count.
        let support = Support::Line(vec![[0.0, 1.0 / 3.0], [1.0 / 3.0, 1.0]]);
        let c = cell_integrals(&line.with_samples(1 << 40), &support, step)
            .unwrap()
            .unwrap();
        assert_eq!(c.unconverged, 0);
    }
}
