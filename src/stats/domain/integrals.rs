//! The probability of every cell of a grid under a density: each cell cut along the support's
//! pieces (see `plane` and `sphere`) and the smooth parts integrated by adaptive cubature.

use super::plane::planar_piece;
use super::sphere::spherical_piece;
use super::{Domain, DomainError, Grid};
use crate::stats::quadrature::{Tolerance, integrate_line, integrate_rect, take_unconverged};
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
    cell_integrals_with(grid, support, density, Tolerance::default())
}

/// [`cell_integrals`] with the cubature's tolerances `tol` (looser for a density computed in
/// single precision, whose rounding noise no rule can integrate to 1e-10).
pub fn cell_integrals_with<F>(
    grid: &Grid,
    support: &Support,
    density: F,
    tol: Tolerance,
) -> Result<Result<CellIntegrals, DensityFault>, DomainError>
where
    F: Fn(DVec2) -> f64 + Sync,
{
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
