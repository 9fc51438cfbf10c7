//! Planar pieces of a support intersected with a cell exactly: rectangles, grids, convex polygons
//! (clipped, then cut into trapezoids) and disks (in polar coordinates about the centre).

use crate::math::{cross2, sin_cos};
use crate::stats::quadrature::{Tolerance, integrate_rect};
use crate::support::PlanarPiece;
use glam::DVec2;

/// Integral of `f` over `piece` ∩ the cell [a, b].
pub(super) fn planar_piece(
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
    let angles = polar_cuts(c, r2, a, b, corners);
    polar_integral(f, c, radius, a, b, tol, &angles)
}

/// The sorted, distinct angles about `c` where the radial limits of disk(c, sqrt(r2)) ∩ [a, b]
/// change form: the axes, the corners, and the circle's crossings of the edges.
fn polar_cuts(c: DVec2, r2: f64, a: DVec2, b: DVec2, corners: [DVec2; 4]) -> Vec<f64> {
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
    angles
}

/// Sum of the polar integrals over the sectors between consecutive `angles` (those the region
/// reaches), each in (angle, normalised radius) coordinates.
fn polar_integral(
    f: &mut impl FnMut(DVec2) -> f64,
    c: DVec2,
    radius: f64,
    a: DVec2,
    b: DVec2,
    tol: Tolerance,
    angles: &[f64],
) -> f64 {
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

#[cfg(test)]
mod tests {
    use super::super::integrals::total;
    use super::super::{Domain, Grid, cell_integrals};
    use crate::math::cross2;
    use crate::support::{PlanarPiece, Support};
    use glam::DVec2;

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
}
