//! Support pieces from Python values: the `mcverify.Support` class hands over its kind
//! (`"whole"`, `"line"`, `"plane"`, `"sphere"`) and its pieces as tuples, checked here so that a
//! bad piece is a `ValueError` naming the constructor, the field and the limit when the support
//! is made, not a strange verdict later.

use glam::{DVec2, DVec3};
use mcverify::support::{PlanarPiece, SphericalPiece, Support};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Most cells of a `Support.grid` piece (each is cut out of every histogram cell it meets).
const MAX_GRID_CELLS: u64 = 1 << 24;

fn bad<T>(msg: String) -> PyResult<T> {
    Err(PyValueError::new_err(msg))
}

fn finite2(ctor: &str, field: &str, v: [f64; 2]) -> PyResult<DVec2> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(DVec2::from(v))
    } else {
        bad(format!(
            "Support.{ctor}: {field} = {v:?} must have finite coordinates"
        ))
    }
}

/// One piece of a sphere support: `("band", z0, z1)`, `("polygon", normals)` or
/// `("lat_long", z_edges, phi_cells)` (checked by the core, whose message is kept).
fn spherical(piece: &Bound<'_, PyAny>) -> PyResult<SphericalPiece> {
    let tag: String = piece.get_item(0)?.extract()?;
    match tag.as_str() {
        "band" => {
            let (_, z0, z1): (String, f64, f64) = piece.extract()?;
            if !(-1.0..=1.0).contains(&z0) || !(-1.0..=1.0).contains(&z1) || !(z0 < z1) {
                return bad(format!(
                    "Support.band: z0 = {z0}, z1 = {z1} must satisfy -1 <= z0 < z1 <= 1"
                ));
            }
            Ok(SphericalPiece::Band { z0, z1 })
        }
        "polygon" => {
            let (_, normals): (String, Vec<[f64; 3]>) = piece.extract()?;
            if normals.len() < 2 {
                return bad(format!(
                    "Support.spherical_polygon: {} normals given, at least 2 are needed (a lune)",
                    normals.len()
                ));
            }
            let normals: Vec<DVec3> = normals.into_iter().map(DVec3::from).collect();
            if let Some(n) = normals
                .iter()
                .find(|n| !n.is_finite() || n.length_squared() == 0.0)
            {
                return bad(format!(
                    "Support.spherical_polygon: normal {n} must be finite and non-zero"
                ));
            }
            Ok(SphericalPiece::Polygon { normals })
        }
        "lat_long" => {
            let (_, z_edges, phi_cells): (String, Vec<f64>, i64) = piece.extract()?;
            // A count outside u32 is outside the core's range too: its fields are checked with
            // a valid count, then the count is refused in the core's words.
            let cells = u32::try_from(phi_cells).ok();
            match SphericalPiece::lat_long(z_edges, cells.unwrap_or(1)) {
                Err(e) => bad(format!("Support.lat_long: {e}")),
                Ok(_) if cells.is_none() => bad(format!(
                    "Support.lat_long: phi_cells = {phi_cells} must be in 1..=2^16 = {}",
                    mcverify::support::LAT_LONG_MAX_CELLS
                )),
                Ok(p) => Ok(p),
            }
        }
        other => bad(format!("unknown spherical support piece '{other}'")),
    }
}

/// Twice the signed area of a polygon, and whether it is convex (every turn the same way).
fn convex(v: &[DVec2]) -> (f64, bool) {
    let n = v.len();
    let (mut pos, mut neg, mut area) = (false, false, 0.0);
    for i in 0..n {
        let (a, b, c) = (v[i], v[(i + 1) % n], v[(i + 2) % n]);
        let turn = (b - a).perp_dot(c - b);
        pos |= turn > 0.0;
        neg |= turn < 0.0;
        area += a.perp_dot(b);
    }
    (area, !(pos && neg))
}

/// One piece of a plane support: rect, grid, polygon or disk.
fn planar(piece: &Bound<'_, PyAny>) -> PyResult<PlanarPiece> {
    let tag: String = piece.get_item(0)?.extract()?;
    let rect = |ctor: &str, min: [f64; 2], max: [f64; 2]| -> PyResult<(DVec2, DVec2)> {
        let (lo, hi) = (finite2(ctor, "min", min)?, finite2(ctor, "max", max)?);
        if !(lo.x < hi.x && lo.y < hi.y) {
            return bad(format!(
                "Support.{ctor}: min = {min:?} must be below max = {max:?} in both coordinates"
            ));
        }
        Ok((lo, hi))
    };
    match tag.as_str() {
        "rect" => {
            let (_, min, max): (String, [f64; 2], [f64; 2]) = piece.extract()?;
            let (min, max) = rect("rect", min, max)?;
            Ok(PlanarPiece::Rect { min, max })
        }
        "grid" => {
            let (_, min, max, nx, ny): (String, [f64; 2], [f64; 2], i64, i64) = piece.extract()?;
            let (min, max) = rect("grid", min, max)?;
            if nx < 1 || ny < 1 || (nx as u64).saturating_mul(ny as u64) > MAX_GRID_CELLS {
                return bad(format!(
                    "Support.grid: nx = {nx}, ny = {ny} must be >= 1 with nx * ny at most 2^24 = {MAX_GRID_CELLS}"
                ));
            }
            Ok(PlanarPiece::Grid {
                min,
                max,
                nx: nx as u32,
                ny: ny as u32,
            })
        }
        "polygon" => {
            let (_, vs): (String, Vec<[f64; 2]>) = piece.extract()?;
            if vs.len() < 3 {
                return bad(format!(
                    "Support.polygon: {} vertices given, a polygon needs at least 3",
                    vs.len()
                ));
            }
            let vs = vs
                .into_iter()
                .map(|v| finite2("polygon", "vertex", v))
                .collect::<PyResult<Vec<_>>>()?;
            let (area, is_convex) = convex(&vs);
            if !is_convex || area == 0.0 {
                return bad(format!(
                    "Support.polygon: the vertices {vs:?} must form a convex polygon of non-zero area (in order, either orientation)"
                ));
            }
            Ok(PlanarPiece::Polygon(vs))
        }
        "disk" => {
            let (_, center, radius): (String, [f64; 2], f64) = piece.extract()?;
            let center = finite2("disk", "center", center)?;
            if !(radius.is_finite() && radius > 0.0) {
                return bad(format!(
                    "Support.disk: radius = {radius} must be a finite number > 0"
                ));
            }
            Ok(PlanarPiece::Disk { center, radius })
        }
        other => bad(format!("unknown planar support piece '{other}'")),
    }
}

/// An interval `("interval", a, b)` of a line support.
fn interval(piece: &Bound<'_, PyAny>) -> PyResult<[f64; 2]> {
    let (tag, a, b): (String, f64, f64) = piece.extract()?;
    if tag != "interval" {
        return bad(format!("unknown line support piece '{tag}'"));
    }
    if !(a.is_finite() && b.is_finite() && a < b) {
        return bad(format!(
            "Support.intervals: [{a}, {b}] must be finite with a < b"
        ));
    }
    Ok([a, b])
}

/// The support of kind `kind` made of `pieces` (a sequence of tuples).
pub fn parse(kind: &str, pieces: &Bound<'_, PyAny>) -> PyResult<Support> {
    let items: Vec<Bound<'_, PyAny>> = pieces.try_iter()?.collect::<PyResult<_>>()?;
    if kind != "whole" && items.is_empty() {
        return bad(format!("a {kind} support needs at least one piece"));
    }
    Ok(match kind {
        "whole" => Support::Whole,
        "line" => Support::Line(items.iter().map(interval).collect::<PyResult<_>>()?),
        "plane" => Support::Plane(items.iter().map(planar).collect::<PyResult<_>>()?),
        "sphere" => Support::Sphere(items.iter().map(spherical).collect::<PyResult<_>>()?),
        other => {
            return bad(format!(
                "unknown support kind '{other}'; choose one of: whole, line, plane, sphere"
            ));
        }
    })
}

/// Check a support description; returns the Rust support's debug text (what the expected-count
/// cache keys on), or raises `ValueError` naming the bad field.
#[pyfunction]
pub fn check_support(kind: &str, pieces: &Bound<'_, PyAny>) -> PyResult<String> {
    Ok(format!("{:?}", parse(kind, pieces)?))
}
