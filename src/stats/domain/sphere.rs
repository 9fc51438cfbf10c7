//! Spherical pieces of a support intersected with a cell in (phi, z) exactly: bands, lat-long
//! grids (rows x azimuth sectors, found by binary search and index arithmetic), and convex
//! spherical polygons cut where their great circles cross the cell.

use crate::math::{TAU, sin_cos};
use crate::stats::quadrature::{Tolerance, integrate_rect};
use crate::support::SphericalPiece;
use glam::{DVec2, DVec3};

/// Integral of `f` over `piece` ∩ the cell [a, b] in (phi, z).
pub(super) fn spherical_piece(
    f: &mut impl FnMut(DVec2) -> f64,
    piece: &SphericalPiece,
    a: DVec2,
    b: DVec2,
    tol: Tolerance,
) -> f64 {
    match piece {
        SphericalPiece::Band { z0, z1 } => band_rect(f, a.x, b.x, a.y.max(*z0), b.y.min(*z1), tol),
        SphericalPiece::Polygon { normals } => spherical_polygon_in_cell(f, normals, a, b, tol),
        SphericalPiece::LatLong { z_edges, phi_cells } => {
            lat_long_in_cell(f, z_edges, *phi_cells, a, b, tol)
        }
    }
}

/// Integral over the rectangle phi in [p0, p1], z in [lo, hi] (empty if `hi <= lo`). A rectangle
/// reaching both poles is split at z = 0 so that each half has one pole to substitute at.
fn band_rect(
    f: &mut impl FnMut(DVec2) -> f64,
    p0: f64,
    p1: f64,
    lo: f64,
    hi: f64,
    tol: Tolerance,
) -> f64 {
    if hi <= lo || p1 <= p0 {
        return 0.0;
    }
    if lo <= -1.0 && hi >= 1.0 {
        return z_band(f, p0, p1, lo, 0.0, tol) + z_band(f, p0, p1, 0.0, hi, tol);
    }
    z_band(f, p0, p1, lo, hi, tol)
}

/// Integral over (lat-long grid) ∩ cell [a, b] in (phi, z): each row `[z_edges[k], z_edges[k+1]]`
/// and sector `[2 pi i / n, 2 pi (i + 1) / n]` meeting the cell meets it in a rectangle, on which
/// the density is smooth. The rows meeting the cell are found by binary search in `z_edges`, the
/// sectors by dividing the cell's azimuths by the sector width (widened by one on each side
/// against rounding: an extra sector's intersection is empty), so a cell costs the texels it
/// overlaps. Edges are computed as `2 pi i / n`, the same expression for both neighbours, so
/// adjacent sectors meet exactly.
fn lat_long_in_cell(
    f: &mut impl FnMut(DVec2) -> f64,
    z_edges: &[f64],
    phi_cells: u32,
    a: DVec2,
    b: DVec2,
    tol: Tolerance,
) -> f64 {
    let (Some(&zmin), Some(&zmax)) = (z_edges.first(), z_edges.last()) else {
        return 0.0;
    };
    let (lo, hi) = (a.y.max(zmin), b.y.min(zmax));
    if hi <= lo || phi_cells == 0 {
        return 0.0;
    }
    let n = phi_cells as f64;
    let edge = |i: u32| {
        if i >= phi_cells {
            TAU
        } else {
            TAU * i as f64 / n
        }
    };
    // Sector range: floor(a.x n / 2 pi) - 1 ..= floor(b.x n / 2 pi) + 1, clamped (the casts
    // saturate, and a.x, b.x are in [0, 2 pi]).
    let first = ((a.x / TAU * n).floor() as u32).saturating_sub(1);
    let last = ((b.x / TAU * n).floor() as u32)
        .saturating_add(1)
        .min(phi_cells - 1);
    // Rows k with z_edges[k] < hi and z_edges[k + 1] > lo.
    let k0 = z_edges.partition_point(|&z| z <= lo).saturating_sub(1);
    let k1 = z_edges.partition_point(|&z| z < hi).min(z_edges.len() - 1);
    let mut sum = 0.0;
    for k in k0..k1 {
        let (r0, r1) = (z_edges[k].max(lo), z_edges[k + 1].min(hi));
        if r1 <= r0 {
            continue;
        }
        for i in first..=last {
            let (p0, p1) = (edge(i).max(a.x), edge(i + 1).min(b.x));
            sum += band_rect(f, p0, p1, r0, r1, tol);
        }
    }
    sum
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
    use super::super::integrals::total;
    use super::super::{Domain, Grid};
    use crate::math::TAU;
    use crate::support::{SphericalPiece, Support};
    use glam::DVec3;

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
        // Inward normals of the counter-clockwise triangle, and its area by Van Oosterom and
        // Strackee's formula (written out here: statistics do not depend on the warps).
        let normals = vec![p.cross(q), q.cross(r), r.cross(p)];
        assert!(normals.iter().all(|n| n.dot(p + q + r) > 0.0));
        let tri = Support::Sphere(vec![SphericalPiece::Polygon { normals }]);
        let exact = 2.0
            * p.dot(q.cross(r))
                .atan2(1.0 + p.dot(q) + q.dot(r) + r.dot(p));
        assert!((total(&g, &tri, |_| 1.0) - exact).abs() < 1e-11);
    }

    /// Row edges of a lat-long grid: `cos(pi j / h)` ascending, ends exactly -1 and 1 (as an
    /// environment map's), or an uneven band inside the sphere.
    fn lat_long_edges(h: usize) -> Vec<f64> {
        let mut z: Vec<f64> = (0..=h)
            .map(|j| -(std::f64::consts::PI * j as f64 / h as f64).cos())
            .collect();
        (z[0], z[h]) = (-1.0, 1.0);
        z
    }

    /// A density constant on each row x sector (values 1..11 in a pattern with no symmetry),
    /// and its exact integral: the sum of value x (2 pi / n)(z_{k+1} - z_k).
    fn texel_density(z: &[f64], n: u32) -> (impl Fn(glam::DVec2) -> f64 + Sync + '_, f64) {
        let value = |k: usize, i: usize| 1.0 + ((3 * k + 7 * i + k * i) % 11) as f64;
        let f = move |c: glam::DVec2| {
            if c.y < z[0] || c.y > z[z.len() - 1] {
                return 0.0;
            }
            let k = z[1..z.len() - 1].partition_point(|&e| e <= c.y);
            let i = ((c.x / TAU * n as f64) as usize).min(n as usize - 1);
            value(k, i)
        };
        let mut exact = 0.0;
        for k in 0..z.len() - 1 {
            for i in 0..n as usize {
                exact += value(k, i) * TAU / n as f64 * (z[k + 1] - z[k]);
            }
        }
        (f, exact)
    }

    #[test]
    fn a_lat_long_grid_has_the_solid_angle_of_its_band() {
        let g = Grid::new(Domain::Sphere, [101, 50]).unwrap();
        for z in [lat_long_edges(32), vec![-0.3, 0.1, 0.15, 0.7, 0.9]] {
            let (z0, z1) = (z[0], z[z.len() - 1]);
            let s = Support::Sphere(vec![SphericalPiece::lat_long(z, 64).unwrap()]);
            let area = total(&g, &s, |_| 1.0);
            // Relative: the ~20000 rectangles' roundings add up to ~1e-13 of the total.
            assert!((area - TAU * (z1 - z0)).abs() < 1e-12 * area, "{area}");
        }
    }

    /// Piecewise-constant densities on a 64 x 32 lat-long grid (and an uneven band with 13
    /// sectors) integrate to their exact sums at histograms whose cells do not line up with the
    /// texels. With one band per row instead (nothing cuts the columns), the same cubature misses
    /// the jumps inside the cells by far more than 1e-12: the reason the piece exists.
    #[test]
    fn piecewise_constant_densities_integrate_exactly_at_misaligned_grids() {
        for (z, n) in [
            (lat_long_edges(32), 64),
            (vec![-0.3, 0.1, 0.15, 0.7, 0.9], 13),
        ] {
            let (f, exact) = texel_density(&z, n);
            let latlong = Support::Sphere(vec![SphericalPiece::lat_long(z.clone(), n).unwrap()]);
            let bands = Support::Sphere(
                z.windows(2)
                    .map(|e| SphericalPiece::Band { z0: e[0], z1: e[1] })
                    .collect(),
            );
            for res in [[101, 50], [37, 19]] {
                let g = Grid::new(Domain::Sphere, res).unwrap();
                let c = super::super::cell_integrals(&g, &latlong, &f)
                    .unwrap()
                    .unwrap();
                let sum: f64 = c.values.iter().sum();
                assert!(
                    (sum - exact).abs() < 1e-12 * exact,
                    "{res:?} n = {n}: {sum} vs {exact}"
                );
                assert_eq!(c.unconverged, 0);
                let banded = total(&g, &bands, &f);
                assert!(
                    (banded - exact).abs() > 1e-9 * exact,
                    "{res:?} n = {n}: bands alone {banded} vs {exact}"
                );
            }
        }
    }

    #[test]
    fn bad_lat_long_grids_are_errors_naming_the_field() {
        let err = |z: Vec<f64>, n: u32| SphericalPiece::lat_long(z, n).unwrap_err().to_string();
        assert!(err(vec![0.0], 4).contains("z_edges has 1 values: need 2.."));
        assert!(
            err(vec![0.0, f64::NAN], 4)
                .contains("z_edges[1] = NaN must be finite and inside [-1, 1]")
        );
        assert!(err(vec![-1.5, 0.0], 4).contains("z_edges[0] = -1.5"));
        assert!(
            err(vec![0.0, 0.5, 0.5], 4).contains("z_edges[2] = 0.5 must be above z_edges[1] = 0.5")
        );
        assert!(err(vec![0.0, 1.0], 0).contains("phi_cells = 0 must be in 1..=2^16"));
        assert!(err(vec![0.0, 1.0], (1 << 16) + 1).contains("phi_cells = 65537"));
        // The cell integrals refuse an unchecked piece with the same message.
        let bad = Support::Sphere(vec![SphericalPiece::LatLong {
            z_edges: vec![0.5, 0.0],
            phi_cells: 4,
        }]);
        let g = Grid::new(Domain::Sphere, [8, 8]).unwrap();
        let e = super::super::cell_integrals(&g, &bad, |_| 1.0).unwrap_err();
        assert!(
            e.to_string()
                .contains("support: lat_long piece 0: z_edges[1] = 0 must be above"),
            "{e}"
        );
    }
}
