//! Light sampling seen from a shading point `x`: a uniform point on a triangle or parallelogram
//! light turned into a direction, and Arvo's exact solid-angle sampling of a spherical triangle.
//!
//! Area to solid angle (lecture slide 53, PBRT 4th ed. §4.2.3): a point `y` on a surface with unit
//! normal `n_y` at distance `r` subtends `d omega = |cos theta_y| dA / r^2`, with
//! `cos theta_y = n_y . (x - y) / r`. A density `p_A = 1 / A` over the light's area therefore becomes
//! `p_omega = r^2 / (A |cos theta_y|)` over the directions the light subtends.

use super::{SphericalPiece, Support, Warp, WarpError};
use crate::math::{PI, safe_acos, safe_sqrt};
use glam::{DVec2, DVec3};

/// Ray-triangle intersection (Moller-Trumbore): distance `t > 0` and barycentrics `(b1, b2)` of the
/// hit on (v0, v1, v2) along the unit direction `w` from `o`, or `None`.
pub fn intersect_triangle(
    o: DVec3,
    w: DVec3,
    v0: DVec3,
    v1: DVec3,
    v2: DVec3,
) -> Option<(f64, f64, f64)> {
    let e1 = v1 - v0;
    let e2 = v2 - v0;
    let p = w.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-300 {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - v0;
    let b1 = s.dot(p) * inv;
    let q = s.cross(e1);
    let b2 = w.dot(q) * inv;
    let t = e2.dot(q) * inv;
    if b1 < 0.0 || b2 < 0.0 || b1 + b2 > 1.0 || t <= 0.0 {
        return None;
    }
    Some((t, b1, b2))
}

/// Normals `n_i` (inward) of the convex spherical polygon whose vertices are the unit directions
/// `d` in order (either orientation): `{w : n_i . w >= 0}`.
pub fn spherical_polygon_normals(d: &[DVec3]) -> Vec<DVec3> {
    let centroid: DVec3 = d.iter().copied().sum();
    (0..d.len())
        .map(|i| {
            let n = d[i].cross(d[(i + 1) % d.len()]);
            if n.dot(centroid) < 0.0 { -n } else { n }
        })
        .collect()
}

/// Solid angle of the spherical triangle (a, b, c) (unit vectors), by the formula of Van Oosterom
/// and Strackee, `tan(Omega / 2) = |a . (b x c)| / (1 + a.b + b.c + c.a)`, stable for small triangles
/// (IEEE Trans. Biomed. Eng. 30(2), 1983).
pub fn spherical_triangle_area(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let num = a.dot(b.cross(c)).abs();
    let den = 1.0 + a.dot(b) + b.dot(c) + c.dot(a);
    2.0 * num.atan2(den)
}

/// Interior angle at vertex `a` of the spherical triangle (a, b, c): the dihedral angle between the
/// planes through (a, b) and (a, c).
fn vertex_angle(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    safe_acos(a.cross(b).normalize().dot(a.cross(c).normalize()))
}

/// Component of `v` orthogonal to the unit vector `n`, normalised.
fn orthonormalise(v: DVec3, n: DVec3) -> DVec3 {
    (v - n * v.dot(n)).normalize()
}

/// Direction uniformly distributed in solid angle over the spherical triangle (a, b, c) (unit
/// vectors), by Arvo's method (id `spherical_triangle`).
///
/// Domain: the spherical triangle; measure solid angle; density `1 / Omega`. Derivation: `u1`
/// selects the sub-triangle (a, b, c') of area `u1 Omega` (c' on arc ac, found in closed form from
/// the sub-area via the spherical law of cosines), then `u2` picks a point on arc b c' so that
/// `1 - cos` of its distance from b is uniform, which makes the density uniform along the
/// sub-triangle's edge sweep. Reference: J. Arvo, "Stratified Sampling of Spherical Triangles",
/// SIGGRAPH 1995; PBRT 4th ed. §A.5.6. This free function redoes the per-triangle set-up on every
/// call; [`SphericalTriangle`] does it once.
pub fn square_to_spherical_triangle(u: DVec2, a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    ArvoSetup::new(a, b, c).sample(u)
}

/// The per-triangle constants of Arvo's method.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ArvoSetup {
    a: DVec3,
    b: DVec3,
    /// c with its a-component removed, normalised.
    c_perp: DVec3,
    alpha: f64,
    sin_alpha: f64,
    cos_alpha: f64,
    /// cos of the arc length a-b.
    cos_c: f64,
    /// alpha + beta + gamma - pi.
    area: f64,
}

impl ArvoSetup {
    fn new(a: DVec3, b: DVec3, c: DVec3) -> ArvoSetup {
        let alpha = vertex_angle(a, b, c);
        let beta = vertex_angle(b, c, a);
        let gamma = vertex_angle(c, a, b);
        let (sin_alpha, cos_alpha) = alpha.sin_cos();
        ArvoSetup {
            a,
            b,
            c_perp: orthonormalise(c, a),
            alpha,
            sin_alpha,
            cos_alpha,
            cos_c: a.dot(b),
            area: alpha + beta + gamma - PI,
        }
    }

    #[inline]
    fn sample(&self, u: DVec2) -> DVec3 {
        let (s, t) = crate::math::sin_cos(u.x * self.area - self.alpha);
        let uu = t - self.cos_alpha;
        let vv = s + self.sin_alpha * self.cos_c;
        let den = (vv * s + uu * t) * self.sin_alpha;
        let q = if den == 0.0 {
            1.0
        } else {
            (((vv * t - uu * s) * self.cos_alpha - vv) / den).clamp(-1.0, 1.0)
        };
        let c_hat = self.a * q + self.c_perp * safe_sqrt(1.0 - q * q);
        let z = 1.0 - u.y * (1.0 - c_hat.dot(self.b));
        let p = self.b * z + orthonormalise(c_hat, self.b) * safe_sqrt(1.0 - z * z);
        p.normalize()
    }
}

/// Inverse of [`square_to_spherical_triangle`]: `c'` is where the great circle through b and w meets
/// arc ac; `u1` = area(a, b, c') / area(a, b, c), `u2 = (1 - w.b) / (1 - c'.b)`.
pub fn spherical_triangle_to_square(w: DVec3, a: DVec3, b: DVec3, c: DVec3) -> DVec2 {
    let mut c_hat = b.cross(w).cross(c.cross(a)).normalize();
    if c_hat.dot(a + c) < 0.0 {
        c_hat = -c_hat;
    }
    let u1 = spherical_triangle_area(a, b, c_hat) / spherical_triangle_area(a, b, c);
    let u2 = (1.0 - w.dot(b)) / (1.0 - c_hat.dot(b));
    DVec2::new(u1.clamp(0.0, 1.0), u2.clamp(0.0, 1.0))
}

/// A triangle light seen from a shading point: uniform area sampling converted to solid angle
/// (id `light_triangle_area`).
///
/// Domain: the directions from `x` through the triangle; measure solid angle; density
/// `r^2 / (A |cos theta_y|)` there (see the module docs), 0 elsewhere.
#[derive(Debug, Clone, Copy)]
pub struct TriangleLight {
    /// Shading point.
    pub x: DVec3,
    /// Light vertices.
    pub v: [DVec3; 3],
}

impl TriangleLight {
    /// Validates a non-degenerate triangle that does not contain `x` in its plane.
    pub fn new(x: DVec3, v: [DVec3; 3]) -> Result<TriangleLight, WarpError> {
        let n = (v[1] - v[0]).cross(v[2] - v[0]);
        if !(n.length() > 1e-12) || !x.is_finite() {
            return Err(WarpError::param(
                "light_triangle_area",
                "vertices",
                format!("{v:?}"),
                "a non-degenerate finite triangle",
            ));
        }
        if (n.normalize().dot(x - v[0])).abs() < 1e-9 {
            return Err(WarpError::param(
                "light_triangle_area",
                "x",
                format!("{x}"),
                "a point off the light's plane",
            ));
        }
        Ok(TriangleLight { x, v })
    }

    /// Light area.
    pub fn area(&self) -> f64 {
        0.5 * (self.v[1] - self.v[0])
            .cross(self.v[2] - self.v[0])
            .length()
    }

    /// Unit normal of the light.
    pub fn normal(&self) -> DVec3 {
        (self.v[1] - self.v[0])
            .cross(self.v[2] - self.v[0])
            .normalize()
    }

    /// Unit directions from `x` to the vertices.
    pub fn directions(&self) -> [DVec3; 3] {
        self.v.map(|p| (p - self.x).normalize())
    }

    /// The area-sampled point on the light for `u`.
    pub fn sample_point(&self, u: DVec2) -> DVec3 {
        let b = super::square_to_uniform_triangle(u);
        self.v[0] * b.x + self.v[1] * b.y + self.v[2] * b.z
    }
}

impl Warp for TriangleLight {
    type Point = DVec3;
    fn name(&self) -> String {
        format!(
            "light_triangle_area(x={}, v0={}, v1={}, v2={})",
            self.x, self.v[0], self.v[1], self.v[2]
        )
    }
    fn sample(&self, u: DVec2) -> DVec3 {
        (self.sample_point(u) - self.x).normalize()
    }
    fn pdf(&self, w: DVec3) -> f64 {
        match intersect_triangle(self.x, w, self.v[0], self.v[1], self.v[2]) {
            Some((t, _, _)) => t * t / (self.area() * self.normal().dot(w).abs()),
            None => 0.0,
        }
    }
    fn inverse(&self, w: DVec3) -> Option<DVec2> {
        let (_, b1, b2) = intersect_triangle(self.x, w, self.v[0], self.v[1], self.v[2])?;
        Some(super::uniform_triangle_to_square(DVec3::new(
            1.0 - b1 - b2,
            b1,
            b2,
        )))
    }
    fn support(&self) -> Support {
        Support::Sphere(vec![SphericalPiece::Polygon {
            normals: spherical_polygon_normals(&self.directions()),
        }])
    }
}

/// A parallelogram light `corner + s e1 + t e2`, (s, t) in [0, 1]^2, seen from `x`: uniform area
/// sampling converted to solid angle (id `light_parallelogram_area`).
///
/// Domain: the directions from `x` through the parallelogram; measure solid angle; density
/// `r^2 / (A |cos theta_y|)` with `A = |e1 x e2|`.
#[derive(Debug, Clone, Copy)]
pub struct ParallelogramLight {
    /// Shading point.
    pub x: DVec3,
    /// One corner.
    pub corner: DVec3,
    /// First edge.
    pub e1: DVec3,
    /// Second edge.
    pub e2: DVec3,
}

impl ParallelogramLight {
    /// Validates a non-degenerate parallelogram with `x` off its plane.
    pub fn new(
        x: DVec3,
        corner: DVec3,
        e1: DVec3,
        e2: DVec3,
    ) -> Result<ParallelogramLight, WarpError> {
        let n = e1.cross(e2);
        if !(n.length() > 1e-12) || !x.is_finite() || !corner.is_finite() {
            return Err(WarpError::param(
                "light_parallelogram_area",
                "edges",
                format!("{e1}, {e2}"),
                "non-parallel finite edges",
            ));
        }
        if (n.normalize().dot(x - corner)).abs() < 1e-9 {
            return Err(WarpError::param(
                "light_parallelogram_area",
                "x",
                format!("{x}"),
                "a point off the light's plane",
            ));
        }
        Ok(ParallelogramLight { x, corner, e1, e2 })
    }

    /// Light area `|e1 x e2|`.
    pub fn area(&self) -> f64 {
        self.e1.cross(self.e2).length()
    }

    /// Hit of the ray from `x` along `w`: distance and (s, t), or None.
    fn hit(&self, w: DVec3) -> Option<(f64, f64, f64)> {
        let n = self.e1.cross(self.e2);
        let denom = n.dot(w);
        if denom.abs() < 1e-300 {
            return None;
        }
        let t = n.dot(self.corner - self.x) / denom;
        if t <= 0.0 {
            return None;
        }
        let q = self.x + w * t - self.corner;
        // Solve q = s e1 + t e2 with the dual basis (exact for any parallelogram).
        let nn = n.dot(n);
        let s = q.cross(self.e2).dot(n) / nn;
        let tt = self.e1.cross(q).dot(n) / nn;
        if !(0.0..=1.0).contains(&s) || !(0.0..=1.0).contains(&tt) {
            return None;
        }
        Some((t, s, tt))
    }
}

impl Warp for ParallelogramLight {
    type Point = DVec3;
    fn name(&self) -> String {
        format!(
            "light_parallelogram_area(x={}, corner={}, e1={}, e2={})",
            self.x, self.corner, self.e1, self.e2
        )
    }
    fn sample(&self, u: DVec2) -> DVec3 {
        (self.corner + self.e1 * u.x + self.e2 * u.y - self.x).normalize()
    }
    fn pdf(&self, w: DVec3) -> f64 {
        match self.hit(w) {
            Some((t, _, _)) => {
                t * t / (self.area() * self.e1.cross(self.e2).normalize().dot(w).abs())
            }
            None => 0.0,
        }
    }
    fn inverse(&self, w: DVec3) -> Option<DVec2> {
        self.hit(w).map(|(_, s, t)| DVec2::new(s, t))
    }
    fn support(&self) -> Support {
        let c = [
            self.corner,
            self.corner + self.e1,
            self.corner + self.e1 + self.e2,
            self.corner + self.e2,
        ];
        let d = c.map(|p| (p - self.x).normalize());
        Support::Sphere(vec![SphericalPiece::Polygon {
            normals: spherical_polygon_normals(&d),
        }])
    }
}

/// [`Warp`] for [`square_to_spherical_triangle`]: the triangle light's directions sampled exactly in
/// solid angle.
#[derive(Debug, Clone, Copy)]
pub struct SphericalTriangle {
    /// Unit vertex directions.
    pub d: [DVec3; 3],
    /// Solid angle.
    pub omega: f64,
    /// Inward great-circle normals of the edges.
    pub normals: [DVec3; 3],
    setup: ArvoSetup,
}

impl SphericalTriangle {
    /// The spherical triangle with vertex directions `d` (normalised here); fails if degenerate.
    pub fn new(d: [DVec3; 3]) -> Result<SphericalTriangle, WarpError> {
        let d = d.map(|v| v.normalize_or_zero());
        let omega = spherical_triangle_area(d[0], d[1], d[2]);
        if !(omega > 1e-9) || d.contains(&DVec3::ZERO) {
            return Err(WarpError::param(
                "spherical_triangle",
                "vertices",
                format!("{d:?}"),
                "a spherical triangle of solid angle > 1e-9",
            ));
        }
        let n = spherical_polygon_normals(&d);
        Ok(SphericalTriangle {
            d,
            omega,
            normals: [n[0], n[1], n[2]],
            setup: ArvoSetup::new(d[0], d[1], d[2]),
        })
    }

    /// The spherical triangle a triangle light subtends from its shading point.
    pub fn from_light(light: &TriangleLight) -> Result<SphericalTriangle, WarpError> {
        SphericalTriangle::new(light.directions())
    }

    fn inside(&self, w: DVec3) -> bool {
        self.normals.iter().all(|n| n.dot(w) >= 0.0)
    }
}

impl Warp for SphericalTriangle {
    type Point = DVec3;
    fn name(&self) -> String {
        format!(
            "spherical_triangle(a={:.4}, b={:.4}, c={:.4})",
            self.d[0], self.d[1], self.d[2]
        )
    }
    fn sample(&self, u: DVec2) -> DVec3 {
        self.setup.sample(u)
    }
    fn pdf(&self, w: DVec3) -> f64 {
        if self.inside(w) {
            1.0 / self.omega
        } else {
            0.0
        }
    }
    fn inverse(&self, w: DVec3) -> Option<DVec2> {
        Some(spherical_triangle_to_square(
            w, self.d[0], self.d[1], self.d[2],
        ))
    }
    fn support(&self) -> Support {
        Support::Sphere(vec![SphericalPiece::Polygon {
            normals: self.normals.to_vec(),
        }])
    }
}

/// The triangle light used by the test suite: seen from the origin, off to the side (its spherical
/// triangle contains neither pole), at distances 1.1-1.8.
pub fn example_triangle_light() -> TriangleLight {
    TriangleLight {
        x: DVec3::ZERO,
        v: [
            DVec3::new(1.0, 0.2, 0.4),
            DVec3::new(0.6, 1.0, 0.5),
            DVec3::new(1.1, 0.8, 1.2),
        ],
    }
}
