//! `mcv_support`: the histogram domain (line, plane or sphere), its bounds, and the support of
//! the claimed density as the core's [`Support`] pieces. A piece of another kind than the
//! domain is refused with the core's [`DomainError::SupportMismatch`] message; a support with no
//! pieces is [`Support::Whole`] (the density is assumed smooth everywhere).

use crate::{Error, deref, deref_mut, free_box, guard, write_out};
use glam::{DVec2, DVec3};
use mcverify_core::stats::domain::{Domain, DomainError, Grid};
use mcverify_core::support::{
    PlanarPiece, PointKind, SphericalPiece, Support, lat_long_edge_count,
};
use std::ffi::c_int;

/// Points on an interval of the real line (densities per unit length).
pub const MCV_LINE: c_int = 0;
/// Points of the plane (densities per unit area).
pub const MCV_PLANE: c_int = 1;
/// Unit directions (densities per steradian).
pub const MCV_SPHERE: c_int = 2;

/// Most vertices of a polygon or normals of a spherical polygon (2^20).
pub const MAX_VERTICES: usize = 1 << 20;

/// A domain with its bounds and support (opaque to C).
#[derive(Debug, Clone, PartialEq)]
pub struct McvSupport {
    /// Line, plane or sphere.
    pub kind: PointKind,
    /// Histogram bounds (line: the `x` components; the sphere has none).
    pub bounds: (DVec2, DVec2),
    /// The pieces added so far (`Whole` until the first).
    pub support: Support,
}

impl McvSupport {
    /// Add `piece` (of kind `kind`) after checking it fits the domain.
    fn add(&mut self, func: &str, kind: PointKind, piece: Piece) -> Result<(), Error> {
        if kind != self.kind {
            return Err(Error::invalid(
                func,
                DomainError::SupportMismatch {
                    support: kind.name(),
                    domain: self.kind.name(),
                },
            ));
        }
        match (&mut self.support, piece) {
            (Support::Line(v), Piece::Line(p)) => v.push(p),
            (Support::Plane(v), Piece::Plane(p)) => v.push(p),
            (Support::Sphere(v), Piece::Sphere(p)) => v.push(p),
            (s, piece) => {
                *s = match piece {
                    Piece::Line(p) => Support::Line(vec![p]),
                    Piece::Plane(p) => Support::Plane(vec![p]),
                    Piece::Sphere(p) => Support::Sphere(vec![p]),
                }
            }
        }
        Ok(())
    }
}

/// One piece of any kind.
enum Piece {
    Line([f64; 2]),
    Plane(PlanarPiece),
    Sphere(SphericalPiece),
}

/// `Err` naming `field` of `func` unless every value is finite.
fn finite(func: &str, field: &str, values: &[f64]) -> Result<(), Error> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(v) => Err(Error::invalid(func, format!("{field} = {v} is not finite"))),
        None => Ok(()),
    }
}

/// `Err` unless `lo < hi` (componentwise for boxes), naming the fields.
fn ordered(func: &str, what: &str, lo: f64, hi: f64) -> Result<(), Error> {
    if lo < hi {
        Ok(())
    } else {
        Err(Error::invalid(
            func,
            format!("{what}: the lower end {lo} must be below the upper end {hi}"),
        ))
    }
}

/// Create an empty support (no pieces: the density is assumed smooth over the whole domain)
/// on `domain` (`MCV_LINE`, `MCV_PLANE` or `MCV_SPHERE`) with the default bounds ([0, 1] on a
/// line, [-1, 1]^2 in the plane) in `*out`.
///
/// # Safety
/// `out` is NULL or valid for writing a pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_support_new(domain: c_int, out: *mut *mut McvSupport) -> c_int {
    const FUNC: &str = "mcv_support_new";
    guard(|| {
        let kind = match domain {
            MCV_LINE => PointKind::Line,
            MCV_PLANE => PointKind::Plane,
            MCV_SPHERE => PointKind::Sphere,
            _ => {
                return Err(Error::invalid(
                    FUNC,
                    format!(
                        "domain = {domain} is unknown: expected MCV_LINE ({MCV_LINE}), \
                         MCV_PLANE ({MCV_PLANE}) or MCV_SPHERE ({MCV_SPHERE})"
                    ),
                ));
            }
        };
        let p = Box::into_raw(Box::new(McvSupport {
            kind,
            bounds: kind.default_bounds(),
            support: Support::Whole,
        }));
        // SAFETY: the caller guarantees `out` is NULL or writable.
        unsafe { write_out(out, p, FUNC, "out") }.inspect_err(|_| {
            // SAFETY: `p` came from `Box::into_raw` just above and was never handed out.
            unsafe { free_box(p) }
        })
    })
}

/// Free a support (NULL does nothing).
///
/// # Safety
/// `s` is NULL or a handle from `mcv_support_new`, not used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_support_free(s: *mut McvSupport) {
    guard(|| {
        // SAFETY: forwarded from the caller's contract.
        unsafe { free_box(s) };
        Ok(())
    });
}

/// Run `edit` on the support behind `s`.
///
/// # Safety
/// `s` is NULL or a live support handle nothing else uses during the call.
unsafe fn edit(
    s: *mut McvSupport,
    func: &'static str,
    edit: impl FnOnce(&mut McvSupport) -> Result<(), Error>,
) -> c_int {
    guard(|| {
        // SAFETY: forwarded from the caller's contract.
        let s = unsafe { deref_mut(s, func, "support") }?;
        edit(s)
    })
}

/// The histogram's bounds: the box [xmin, xmax] x [ymin, ymax] in the plane, the interval
/// [xmin, xmax] on a line (`ymin`, `ymax` ignored). The sphere has no bounds (an error).
///
/// # Safety
/// `s` is NULL or a live support handle nothing else uses during the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_support_set_bounds(
    s: *mut McvSupport,
    xmin: f64,
    ymin: f64,
    xmax: f64,
    ymax: f64,
) -> c_int {
    const FUNC: &str = "mcv_support_set_bounds";
    let body = |s: &mut McvSupport| {
        let bounds = match s.kind {
            PointKind::Sphere => {
                return Err(Error::invalid(
                    FUNC,
                    "a sphere domain has no bounds (it is always the whole unit sphere)",
                ));
            }
            PointKind::Line => (DVec2::new(xmin, 0.0), DVec2::new(xmax, 1.0)),
            PointKind::Plane => (DVec2::new(xmin, ymin), DVec2::new(xmax, ymax)),
        };
        // The grid's own check, at the default resolution, with its message.
        Grid::new(Domain::of_kind(s.kind, bounds), [1, 1]).map_err(|e| Error::invalid(FUNC, e))?;
        s.bounds = bounds;
        Ok(())
    };
    // SAFETY: forwarded from the caller's contract.
    unsafe { edit(s, FUNC, body) }
}

/// Line: the interval [a, b] (a < b) on which the density is smooth.
///
/// # Safety
/// `s` is NULL or a live support handle nothing else uses during the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_support_add_interval(s: *mut McvSupport, a: f64, b: f64) -> c_int {
    const FUNC: &str = "mcv_support_add_interval";
    let body = |s: &mut McvSupport| {
        finite(FUNC, "a, b", &[a, b])?;
        ordered(FUNC, "interval [a, b]", a, b)?;
        s.add(FUNC, PointKind::Line, Piece::Line([a, b]))
    };
    // SAFETY: forwarded from the caller's contract.
    unsafe { edit(s, FUNC, body) }
}

/// Plane: the rectangle [x0, x1] x [y0, y1].
///
/// # Safety
/// `s` is NULL or a live support handle nothing else uses during the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_support_add_rect(
    s: *mut McvSupport,
    x0: f64,
    y0: f64,
    x1: f64,
    y1: f64,
) -> c_int {
    const FUNC: &str = "mcv_support_add_rect";
    let body = |s: &mut McvSupport| {
        finite(FUNC, "corner", &[x0, y0, x1, y1])?;
        ordered(FUNC, "x0, x1", x0, x1)?;
        ordered(FUNC, "y0, y1", y0, y1)?;
        let (min, max) = (DVec2::new(x0, y0), DVec2::new(x1, y1));
        s.add(
            FUNC,
            PointKind::Plane,
            Piece::Plane(PlanarPiece::Rect { min, max }),
        )
    };
    // SAFETY: forwarded from the caller's contract.
    unsafe { edit(s, FUNC, body) }
}

/// Plane: the rectangle [x0, x1] x [y0, y1] cut into `nx` x `ny` equal cells, the density smooth
/// on each (e.g. piecewise constant on an image's pixels).
///
/// # Safety
/// `s` is NULL or a live support handle nothing else uses during the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_support_add_grid(
    s: *mut McvSupport,
    x0: f64,
    y0: f64,
    x1: f64,
    y1: f64,
    nx: u32,
    ny: u32,
) -> c_int {
    const FUNC: &str = "mcv_support_add_grid";
    let body = |s: &mut McvSupport| {
        finite(FUNC, "corner", &[x0, y0, x1, y1])?;
        ordered(FUNC, "x0, x1", x0, x1)?;
        ordered(FUNC, "y0, y1", y0, y1)?;
        if !(1..=65536).contains(&nx) || !(1..=65536).contains(&ny) {
            return Err(Error::invalid(
                FUNC,
                format!("grid {nx} x {ny} is invalid: each side must be in 1..=65536"),
            ));
        }
        let (min, max) = (DVec2::new(x0, y0), DVec2::new(x1, y1));
        let piece = PlanarPiece::Grid { min, max, nx, ny };
        s.add(FUNC, PointKind::Plane, Piece::Plane(piece))
    };
    // SAFETY: forwarded from the caller's contract.
    unsafe { edit(s, FUNC, body) }
}

/// Plane: the disk of centre (cx, cy) and radius `r` > 0 (the density times the distance to the
/// centre smooth in polar coordinates, which allows a 1/r singularity at the centre).
///
/// # Safety
/// `s` is NULL or a live support handle nothing else uses during the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_support_add_disk(
    s: *mut McvSupport,
    cx: f64,
    cy: f64,
    r: f64,
) -> c_int {
    const FUNC: &str = "mcv_support_add_disk";
    let body = |s: &mut McvSupport| {
        finite(FUNC, "centre", &[cx, cy])?;
        if !(r > 0.0 && r.is_finite()) {
            return Err(Error::invalid(
                FUNC,
                format!("radius = {r} must be finite and > 0"),
            ));
        }
        let piece = PlanarPiece::Disk {
            center: DVec2::new(cx, cy),
            radius: r,
        };
        s.add(FUNC, PointKind::Plane, Piece::Plane(piece))
    };
    // SAFETY: forwarded from the caller's contract.
    unsafe { edit(s, FUNC, body) }
}

/// `n` rows of `dim` doubles at `p` (checked: not NULL, `min..=MAX_VERTICES` rows, finite).
///
/// # Safety
/// `p` is NULL or valid for reading `n * dim` doubles.
unsafe fn rows<'a>(
    func: &str,
    what: &str,
    p: *const f64,
    n: usize,
    dim: usize,
    min: usize,
) -> Result<&'a [f64], Error> {
    if p.is_null() {
        return Err(Error::null(func, what));
    }
    if !(min..=MAX_VERTICES).contains(&n) {
        return Err(Error::invalid(
            func,
            format!("n = {n} {what} is invalid: need {min}..=2^20 = {MAX_VERTICES}"),
        ));
    }
    // SAFETY: `p` is not NULL and the caller guarantees `n * dim` readable doubles (n * dim
    // cannot overflow: n <= 2^20, dim <= 3).
    let v = unsafe { std::slice::from_raw_parts(p, n * dim) };
    finite(func, what, v)?;
    Ok(v)
}

/// Plane: the convex polygon of `n` >= 3 vertices `xy[0..2n]` (x, y pairs, in order, either
/// orientation). The vertices are copied.
///
/// # Safety
/// `s` is NULL or a live support handle nothing else uses during the call; `xy` is NULL or
/// valid for reading `2 n` doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_support_add_polygon(
    s: *mut McvSupport,
    xy: *const f64,
    n: usize,
) -> c_int {
    const FUNC: &str = "mcv_support_add_polygon";
    let body = |s: &mut McvSupport| {
        // SAFETY: the caller guarantees `xy` is NULL or holds `2 n` doubles.
        let v = unsafe { rows(FUNC, "vertices", xy, n, 2, 3) }?;
        let pts = v.chunks(2).map(|r| DVec2::new(r[0], r[1])).collect();
        s.add(
            FUNC,
            PointKind::Plane,
            Piece::Plane(PlanarPiece::Polygon(pts)),
        )
    };
    // SAFETY: forwarded from the caller's contract.
    unsafe { edit(s, FUNC, body) }
}

/// Sphere: the band of directions with z0 <= z <= z1 (-1 <= z0 < z1 <= 1).
///
/// # Safety
/// `s` is NULL or a live support handle nothing else uses during the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_support_add_band(s: *mut McvSupport, z0: f64, z1: f64) -> c_int {
    // SAFETY: forwarded from the caller's contract.
    unsafe { add_band(s, "mcv_support_add_band", z0, z1) }
}

/// Sphere: the cap z >= cos_max about +z (-1 <= cos_max < 1).
///
/// # Safety
/// `s` is NULL or a live support handle nothing else uses during the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_support_add_cap(s: *mut McvSupport, cos_max: f64) -> c_int {
    // SAFETY: forwarded from the caller's contract.
    unsafe { add_band(s, "mcv_support_add_cap", cos_max, 1.0) }
}

/// Sphere: the upper hemisphere z >= 0.
///
/// # Safety
/// `s` is NULL or a live support handle nothing else uses during the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_support_add_hemisphere(s: *mut McvSupport) -> c_int {
    // SAFETY: forwarded from the caller's contract.
    unsafe { add_band(s, "mcv_support_add_hemisphere", 0.0, 1.0) }
}

/// Sphere: the whole sphere.
///
/// # Safety
/// `s` is NULL or a live support handle nothing else uses during the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_support_add_sphere(s: *mut McvSupport) -> c_int {
    // SAFETY: forwarded from the caller's contract.
    unsafe { add_band(s, "mcv_support_add_sphere", -1.0, 1.0) }
}

/// # Safety
/// `s` is NULL or a live support handle nothing else uses during the call.
unsafe fn add_band(s: *mut McvSupport, func: &'static str, z0: f64, z1: f64) -> c_int {
    let body = |s: &mut McvSupport| {
        finite(func, "z0, z1", &[z0, z1])?;
        ordered(func, "band [z0, z1]", z0, z1)?;
        if z0 < -1.0 || z1 > 1.0 {
            return Err(Error::invalid(
                func,
                format!("band [{z0}, {z1}] leaves [-1, 1] (z is the cosine of the polar angle)"),
            ));
        }
        s.add(
            func,
            PointKind::Sphere,
            Piece::Sphere(SphericalPiece::Band { z0, z1 }),
        )
    };
    // SAFETY: forwarded from the caller's contract.
    unsafe { edit(s, func, body) }
}

/// Sphere: the convex spherical polygon {w : n_i . w >= 0 for all i} of `n` >= 1 inward
/// great-circle normals `normals[0..3n]` (x, y, z triples, any length but not zero); e.g. 3 for
/// a spherical triangle, 2 for a lune. The normals are copied.
///
/// # Safety
/// `s` is NULL or a live support handle nothing else uses during the call; `normals` is NULL or
/// valid for reading `3 n` doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_support_add_spherical_polygon(
    s: *mut McvSupport,
    normals: *const f64,
    n: usize,
) -> c_int {
    const FUNC: &str = "mcv_support_add_spherical_polygon";
    let body = |s: &mut McvSupport| {
        // SAFETY: the caller guarantees `normals` is NULL or holds `3 n` doubles.
        let v = unsafe { rows(FUNC, "normals", normals, n, 3, 1) }?;
        let normals: Vec<DVec3> = v.chunks(3).map(|r| DVec3::new(r[0], r[1], r[2])).collect();
        if let Some(i) = normals.iter().position(|n| n.length_squared() == 0.0) {
            return Err(Error::invalid(FUNC, format!("normal {i} is zero")));
        }
        let piece = SphericalPiece::Polygon { normals };
        s.add(FUNC, PointKind::Sphere, Piece::Sphere(piece))
    };
    // SAFETY: forwarded from the caller's contract.
    unsafe { edit(s, FUNC, body) }
}

/// Sphere: the lat-long grid of the band `z_edges[0] <= z <= z_edges[n - 1]`, cut at every z
/// edge into rows and into `phi_cells` equal azimuth sectors, the density smooth on each row x
/// sector (an environment map's texels: `z_edges[j] = cos(pi (H - j) / H)`, `phi_cells = W`).
/// `z_edges`: `n` = 2..=2^16 + 1 doubles, finite, strictly ascending, inside [-1, 1] (copied);
/// `phi_cells`: 1..=2^16. The messages are the core's ([`SphericalPiece::validate`]).
///
/// # Safety
/// `s` is NULL or a live support handle nothing else uses during the call; `z_edges` is NULL or
/// valid for reading `n` doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_support_add_lat_long(
    s: *mut McvSupport,
    z_edges: *const f64,
    n: usize,
    phi_cells: u32,
) -> c_int {
    const FUNC: &str = "mcv_support_add_lat_long";
    let body = |s: &mut McvSupport| {
        if z_edges.is_null() {
            return Err(Error::null(FUNC, "z_edges"));
        }
        // The length first: nothing is read past what the core would accept.
        lat_long_edge_count(n).map_err(|e| Error::invalid(FUNC, e))?;
        // SAFETY: `z_edges` is not NULL and the caller guarantees `n` readable doubles (n is at
        // most 2^16 + 1, checked just above).
        let z = unsafe { std::slice::from_raw_parts(z_edges, n) }.to_vec();
        let piece = SphericalPiece::lat_long(z, phi_cells).map_err(|e| Error::invalid(FUNC, e))?;
        s.add(FUNC, PointKind::Sphere, Piece::Sphere(piece))
    };
    // SAFETY: forwarded from the caller's contract.
    unsafe { edit(s, FUNC, body) }
}

/// The domain of a support handle, for `mcv_test_warp`.
///
/// # Safety
/// `s` is NULL or a live support handle nothing writes during the call.
pub(crate) unsafe fn read<'a>(s: *const McvSupport, func: &str) -> Result<&'a McvSupport, Error> {
    // SAFETY: forwarded from the caller's contract.
    unsafe { deref(s, func, "support") }
}
