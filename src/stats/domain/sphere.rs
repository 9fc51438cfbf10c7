//! Spherical pieces of a support intersected with a cell in (phi, z) exactly: bands, and convex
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
}
