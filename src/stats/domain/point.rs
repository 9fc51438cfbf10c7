//! The point types a histogram bins (f64 on a line, DVec2 in the plane, DVec3 on the sphere):
//! their parameter coordinates and the two paths that place them in a cell, the fast one (codes
//! computed in a vectorisable loop, then table lookups) and the exact one.

use super::{Grid, Invalid};
use crate::math::{TAU, atan2_approx_f32, sin_cos};
use crate::support::PointKind;
use glam::{DVec2, DVec3};

/// One point's codes for the fast binning path (see [`Grid::fast_codes`]).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct FastCodes {
    /// The first parameter coordinate (the sphere's approximate azimuth is checked against its
    /// cell's edges).
    pub(crate) x: f64,
    /// The first axis's code.
    pub(crate) sx: u32,
    /// The second axis's code (invalid for a point the fast path must not place).
    pub(crate) sy: u32,
}

/// A point type the histogram can bin: f64 (line), DVec2 (plane), DVec3 (sphere).
pub trait DomainPoint: Copy + Default + Send + Sync + std::fmt::Debug + 'static {
    /// The kind of domain this point type lives in.
    const KIND: PointKind;
    /// Whether [`DomainPoint::fast_param`]'s first coordinate is approximate (the sphere's f32
    /// azimuth): then points within the grid's margin of a cell edge take the exact path.
    const APPROX_FIRST: bool;
    /// The parameter coordinates the fast path bins, NaN where it must not be trusted (invalid
    /// points, or points the fast arithmetic cannot place). Branch-free and free of table lookups,
    /// so that a batch of points vectorises; [`Grid::bin_param`] then looks up the cell.
    fn fast_param(self, grid: &Grid) -> DVec2;
    /// Cell index, or [`SLOW`](super::SLOW) when the exact path must decide (invalid points, or
    /// points too close to a cell edge for the fast arithmetic).
    #[inline(always)]
    fn bin_fast(self, grid: &Grid) -> u32 {
        grid.bin_param::<Self>(self.fast_param(grid))
    }
    /// Exact cell index, or why there is none.
    fn bin_exact(self, grid: &Grid) -> Result<u32, Invalid>;
    /// Parameter coordinates of the point (see the module docs).
    fn to_param(self) -> DVec2;
    /// The point at parameter coordinates `c`.
    fn from_param(c: DVec2) -> Self;
    /// The point in 3D space (the line's `x` and the plane's `(x, y)` padded with zeros), where
    /// the output measure's area element of a map is `|dT/du1 x dT/du2|` (line: `|dT/du1|`).
    fn embed(self) -> DVec3;
}

impl DomainPoint for f64 {
    const KIND: PointKind = PointKind::Line;
    const APPROX_FIRST: bool = false;
    #[inline(always)]
    fn fast_param(self, _: &Grid) -> DVec2 {
        DVec2::new(self, 0.5)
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
    fn embed(self) -> DVec3 {
        DVec3::new(self, 0.0, 0.0)
    }
}

impl DomainPoint for DVec2 {
    const KIND: PointKind = PointKind::Plane;
    const APPROX_FIRST: bool = false;
    #[inline(always)]
    fn fast_param(self, _: &Grid) -> DVec2 {
        self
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
    fn embed(self) -> DVec3 {
        self.extend(0.0)
    }
}

impl DomainPoint for DVec3 {
    const KIND: PointKind = PointKind::Sphere;
    const APPROX_FIRST: bool = true;
    #[inline(always)]
    fn fast_param(self, grid: &Grid) -> DVec2 {
        let len2 = self.length_squared();
        let unit = (len2 - 1.0).abs() <= grid.unit_tol;
        // The azimuth in single precision (see `Grid::from_axes` for the error budget), trusted
        // to pick its cell only away from the cell's edges (`Grid::bin_param`).
        let phi = atan2_approx_f32(self.y as f32, self.x as f32);
        let phi = if phi < 0.0 {
            phi + std::f32::consts::TAU
        } else {
            phi
        } as f64;
        // Near a pole x and y may be too small for f32 to keep their ratio (subnormal or zero):
        // such points take the exact path.
        let tiny = self.x.abs().max(self.y.abs()) < 1e-30;
        // A unit vector's z is within [-1, 1] up to the unit tolerance: clamped, as the exact
        // path clamps it.
        let z = self.z.clamp(-1.0, 1.0);
        if unit && !tiny {
            DVec2::new(phi, z)
        } else {
            DVec2::NAN
        }
    }
    fn bin_exact(self, grid: &Grid) -> Result<u32, Invalid> {
        if !self.is_finite() {
            return Err(Invalid::NonFinite);
        }
        if (self.length_squared() - 1.0).abs() > grid.unit_tol {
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
    fn embed(self) -> DVec3 {
        self
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Axis, Domain, SLOW};
    use super::*;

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
                    // A uniform direction (Archimedes' map, written out: no warps in stats).
                    DVec3::from_param(DVec2::new(TAU * u.x, 1.0 - 2.0 * u.y))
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
            // margin of an edge (2 phi_tol of each cell's width): 0.08% at 101 cells, 4% at 4096.
            let expect = (n / 2) as f64 * g.phi_margin(0);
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

    /// The fast path's two halves (codes, then lookups) place every point of a plane whose axes
    /// have cells below and above their lattice boxes as the exact path does, and send the points
    /// outside the domain or NaN to the exact path: an invalid code's row lies past the last.
    #[test]
    fn codes_then_lookups_bin_as_the_exact_path() {
        let domain = Domain::Plane {
            min: DVec2::ZERO,
            max: DVec2::ONE,
        };
        // x: box [0.5, 0.9] of 8 steps in cells of 2, 5 and 1 (5 cells in all); y: box [0.25, 1]
        // of 3 steps, one cell each, and a cell below (4 cells).
        let g = Grid::from_axes(
            domain,
            Axis::on_lattice(0.0, 1.0, 0.5, 0.9, 8, &[0, 2, 7, 8]),
            Axis::on_lattice(0.0, 1.0, 0.25, 1.0, 3, &[0, 1, 2, 3]),
        );
        assert_eq!((g.nx, g.ny), (5, 4));
        let edges = [0.0, 0.25, 0.5, 0.6, 0.9, 1.0];
        let near = |e: f64| [e - 1e-12, e, e + 1e-12, e - 0.01, e + 0.01];
        let coords: Vec<f64> = edges.iter().flat_map(|&e| near(e)).collect();
        let mut inside = 0;
        for &x in &coords {
            for &y in &coords {
                let p = DVec2::new(x, y);
                let raw = g.cell_of_codes::<DVec2>(g.fast_codes(p.fast_param(&g)));
                match p.bin_exact(&g) {
                    Ok(c) => {
                        assert_eq!(raw, c, "{p}");
                        assert_eq!(p.bin_fast(&g), c, "{p}");
                        inside += 1;
                    }
                    Err(_) => {
                        assert!(raw as usize >= g.cells(), "{p}: {raw}");
                        assert_eq!(p.bin_fast(&g), SLOW, "{p}");
                    }
                }
            }
        }
        assert!(inside > 500, "{inside}");
        for p in [
            DVec2::new(f64::NAN, 0.5),
            DVec2::new(0.5, f64::NAN),
            DVec2::NAN,
        ] {
            assert!(g.cell_of_codes::<DVec2>(g.fast_codes(p.fast_param(&g))) as usize >= g.cells());
            assert_eq!(p.bin_fast(&g), SLOW);
        }
    }
}
