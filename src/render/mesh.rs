//! Triangle meshes: OBJ (via `tobj`), PLY (ASCII and binary little-endian, parsed here), and the
//! analytic-shape meshes `rectangle` and `cube`; validation and Mitsuba-style vertex normals.
//!
//! Handling of bad geometry (documented and tested):
//! - a vertex or normal that is not finite (NaN, infinity) is an error naming the file and vertex;
//! - a face index out of range is an error naming the face;
//! - a triangle of zero area (repeated or collinear vertices) is dropped and counted in
//!   [`TriMesh::dropped_degenerate`]: it has no area, so it contributes nothing to any integral, and
//!   light sampling by area would never pick it anyway;
//! - a mesh with no triangle left is an error.

use glam::{DMat4, DVec3};
use std::path::Path;

/// Largest world-space coordinate (absolute, per axis) of any vertex, sphere or camera: the BVH
/// stores f32, which overflows to infinity at 3.4e38, and its box and triangle tests square
/// coordinates; 10^15 keeps every such product finite.
pub const MAX_COORDINATE: f64 = 1e15;

/// A world-space triangle mesh. `normals` is empty (flat shading with the geometric normal) or has
/// one unit normal per vertex, interpolated for shading as Mitsuba 3 does.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions.
    pub positions: Vec<DVec3>,
    /// Per-vertex shading normals, or empty.
    pub normals: Vec<DVec3>,
    /// Triangles as vertex-index triples; counter-clockwise seen from the front.
    pub triangles: Vec<[u32; 3]>,
    /// Zero-area triangles dropped by [`TriMesh::validate`].
    pub dropped_degenerate: usize,
}

impl TriMesh {
    /// Map to world space: points by `m`, normals by its inverse transpose (renormalised).
    pub fn transform(&mut self, m: &DMat4) {
        for p in &mut self.positions {
            *p = super::transform::point(m, *p);
        }
        let nm = super::transform::normal_matrix(m);
        for n in &mut self.normals {
            *n = (nm * *n).normalize_or_zero();
        }
    }

    /// Check finiteness and indices, drop zero-area triangles (see the module docs).
    pub fn validate(&mut self) -> Result<(), String> {
        if let Some((i, p)) = self
            .positions
            .iter()
            .enumerate()
            .find(|(_, p)| !p.is_finite())
        {
            return Err(format!(
                "vertex {i} is not finite ({}, {}, {})",
                p.x, p.y, p.z
            ));
        }
        if let Some((i, p)) = self
            .positions
            .iter()
            .enumerate()
            .find(|(_, p)| p.abs().max_element() > MAX_COORDINATE)
        {
            return Err(format!(
                "vertex {i} ({}, {}, {}) lies beyond {MAX_COORDINATE:e} on an axis (the BVH works in f32)",
                p.x, p.y, p.z
            ));
        }
        if !self.normals.is_empty() {
            if self.normals.len() != self.positions.len() {
                return Err(format!(
                    "{} normals for {} vertices",
                    self.normals.len(),
                    self.positions.len()
                ));
            }
            if let Some((i, _)) = self
                .normals
                .iter()
                .enumerate()
                .find(|(_, n)| !n.is_finite())
            {
                return Err(format!("normal {i} is not finite"));
            }
        }
        let nv = self.positions.len() as u32;
        if let Some((f, t)) = self
            .triangles
            .iter()
            .enumerate()
            .find(|(_, t)| t.iter().any(|&i| i >= nv))
        {
            return Err(format!(
                "face {f} refers to vertex {:?} but there are {nv} vertices",
                t
            ));
        }
        let before = self.triangles.len();
        let pos = &self.positions;
        self.triangles.retain(|t| {
            let (a, b, c) = (pos[t[0] as usize], pos[t[1] as usize], pos[t[2] as usize]);
            let area2 = (b - a).cross(c - a).length();
            // Relative test: an area below ~1e-14 of the edge scale is round-off, not a triangle.
            let scale = (b - a).length_squared().max((c - a).length_squared());
            area2 > 1e-14 * scale && area2.is_finite()
        });
        self.dropped_degenerate += before - self.triangles.len();
        if self.triangles.is_empty() {
            return Err("the mesh has no triangle of non-zero area".into());
        }
        Ok(())
    }

    /// Per-vertex normals as Mitsuba 3 computes them for meshes without normals: the sum over
    /// adjacent faces of the unit face normal times the face's angle at the vertex (Thürmer and
    /// Wüthrich, "Computing vertex normals from polygonal facets", JGT 3(1), 1998), normalised.
    pub fn recompute_vertex_normals(&mut self) {
        let mut acc = vec![DVec3::ZERO; self.positions.len()];
        for t in &self.triangles {
            let v = [
                self.positions[t[0] as usize],
                self.positions[t[1] as usize],
                self.positions[t[2] as usize],
            ];
            let n = (v[1] - v[0]).cross(v[2] - v[0]).normalize_or_zero();
            for i in 0..3 {
                let d0 = (v[(i + 1) % 3] - v[i]).normalize_or_zero();
                let d1 = (v[(i + 2) % 3] - v[i]).normalize_or_zero();
                let angle = crate::math::safe_acos(d0.dot(d1));
                acc[t[i] as usize] += n * angle;
            }
        }
        // A vertex whose faces cancel keeps a zero normal; shading then falls back to the face
        // normal (see `World`).
        self.normals = acc.into_iter().map(|n| n.normalize_or_zero()).collect();
    }

    /// Total area.
    pub fn area(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let (a, b, c) = (
                    self.positions[t[0] as usize],
                    self.positions[t[1] as usize],
                    self.positions[t[2] as usize],
                );
                0.5 * (b - a).cross(c - a).length()
            })
            .sum()
    }
}

/// Mitsuba's `rectangle`: the square [-1, 1]^2 in the z = 0 plane, front side +z.
pub fn rectangle() -> TriMesh {
    TriMesh {
        positions: vec![
            DVec3::new(-1.0, -1.0, 0.0),
            DVec3::new(1.0, -1.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(-1.0, 1.0, 0.0),
        ],
        normals: vec![],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        dropped_degenerate: 0,
    }
}

/// Mitsuba's `cube`: [-1, 1]^3 with outward-facing flat faces (24 vertices so faces share none).
pub fn cube() -> TriMesh {
    let mut m = TriMesh::default();
    for axis in 0..3 {
        for sign in [-1.0, 1.0] {
            let n = DVec3::from_array(std::array::from_fn(|k| if k == axis { sign } else { 0.0 }));
            let (u, v) = {
                let a = DVec3::from_array(std::array::from_fn(|k| {
                    if k == (axis + 1) % 3 { 1.0 } else { 0.0 }
                }));
                let b = n.cross(a);
                (a, b)
            };
            let base = m.positions.len() as u32;
            for (su, sv) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                m.positions.push(n + u * su + v * sv);
            }
            // (u, v, n) is right-handed, so this winding faces +n (outward).
            m.triangles.push([base, base + 1, base + 2]);
            m.triangles.push([base, base + 2, base + 3]);
        }
    }
    m
}

/// Load a Wavefront OBJ file (all objects merged into one mesh, polygons triangulated, vertices
/// unified by (position, normal) index as Mitsuba does).
pub fn load_obj(path: &Path) -> Result<TriMesh, String> {
    if !path.is_file() {
        return Err(format!("mesh file {} not found", path.display()));
    }
    let (models, _materials) = tobj::load_obj(path, &OBJ_OPTIONS)
        .map_err(|e| format!("cannot read OBJ {}: {e}", path.display()))?;
    Ok(from_models(&models))
}

const OBJ_OPTIONS: tobj::LoadOptions = tobj::LoadOptions {
    single_index: true,
    triangulate: true,
    ignore_points: true,
    ignore_lines: true,
};

/// Parse OBJ text as [`load_obj`] does (`mtllib` references are not followed: materials are not
/// used).
pub fn parse_obj(text: &[u8]) -> Result<TriMesh, String> {
    let (models, _materials) =
        tobj::load_obj_buf(&mut std::io::BufReader::new(text), &OBJ_OPTIONS, |_| {
            Err(tobj::LoadError::OpenFileFailed)
        })
        .map_err(|e| format!("cannot read OBJ: {e}"))?;
    Ok(from_models(&models))
}

fn from_models(models: &[tobj::Model]) -> TriMesh {
    let mut m = TriMesh::default();
    let mut all_have_normals = true;
    for model in models {
        all_have_normals &= !model.mesh.normals.is_empty() || model.mesh.positions.is_empty();
    }
    for model in models {
        let mesh = &model.mesh;
        let base = m.positions.len() as u32;
        m.positions.extend(
            mesh.positions
                .chunks_exact(3)
                .map(|c| DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64)),
        );
        if all_have_normals {
            m.normals.extend(
                mesh.normals
                    .chunks_exact(3)
                    .map(|c| DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64)),
            );
        }
        m.triangles.extend(
            mesh.indices
                .chunks_exact(3)
                .map(|c| [base + c[0], base + c[1], base + c[2]]),
        );
    }
    for n in &mut m.normals {
        *n = n.normalize_or_zero();
    }
    m
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum PlyType {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl PlyType {
    fn parse(s: &str) -> Option<PlyType> {
        Some(match s {
            "char" | "int8" => PlyType::I8,
            "uchar" | "uint8" => PlyType::U8,
            "short" | "int16" => PlyType::I16,
            "ushort" | "uint16" => PlyType::U16,
            "int" | "int32" => PlyType::I32,
            "uint" | "uint32" => PlyType::U32,
            "float" | "float32" => PlyType::F32,
            "double" | "float64" => PlyType::F64,
            _ => return None,
        })
    }
    fn size(self) -> usize {
        match self {
            PlyType::I8 | PlyType::U8 => 1,
            PlyType::I16 | PlyType::U16 => 2,
            PlyType::I32 | PlyType::U32 | PlyType::F32 => 4,
            PlyType::F64 => 8,
        }
    }
    fn read_le(self, b: &[u8]) -> f64 {
        match self {
            PlyType::I8 => b[0] as i8 as f64,
            PlyType::U8 => b[0] as f64,
            PlyType::I16 => i16::from_le_bytes([b[0], b[1]]) as f64,
            PlyType::U16 => u16::from_le_bytes([b[0], b[1]]) as f64,
            PlyType::I32 => i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            PlyType::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            PlyType::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            PlyType::F64 => f64::from_le_bytes(b[..8].try_into().expect("8 bytes")),
        }
    }
}

#[derive(Debug, Clone)]
enum PlyProp {
    Scalar(String, PlyType),
    List(String, PlyType, PlyType),
}

#[derive(Debug, Clone)]
struct PlyElement {
    name: String,
    count: usize,
    props: Vec<PlyProp>,
}

/// A reader over either ASCII tokens or little-endian binary values.
enum PlyBody<'a> {
    Ascii {
        tokens: std::str::SplitAsciiWhitespace<'a>,
    },
    Binary {
        bytes: &'a [u8],
        pos: usize,
    },
}

impl<'a> PlyBody<'a> {
    /// A reader over the body bytes (which must be text when the format is ASCII).
    fn new(bytes: &'a [u8], binary: bool) -> Result<Self, String> {
        if binary {
            Ok(PlyBody::Binary { bytes, pos: 0 })
        } else {
            let text = std::str::from_utf8(bytes).map_err(|_| "ASCII body is not text")?;
            Ok(PlyBody::Ascii {
                tokens: text.split_ascii_whitespace(),
            })
        }
    }

    fn value(&mut self, t: PlyType) -> Result<f64, String> {
        match self {
            PlyBody::Ascii { tokens } => {
                let tok = tokens.next().ok_or("unexpected end of data")?;
                tok.parse::<f64>()
                    .map_err(|_| format!("bad number '{tok}'"))
            }
            PlyBody::Binary { bytes, pos } => {
                let n = t.size();
                let b = bytes.get(*pos..*pos + n).ok_or("unexpected end of data")?;
                *pos += n;
                Ok(t.read_le(b))
            }
        }
    }
}

/// Load a PLY file: `format ascii 1.0` or `format binary_little_endian 1.0`; element `vertex`
/// with float properties `x y z` (and optionally `nx ny nz`), element `face` with a list property
/// `vertex_indices` (or `vertex_index`); polygons are triangulated as fans; other elements and
/// properties are read and skipped. Big-endian files are rejected.
pub fn load_ply(path: &Path) -> Result<TriMesh, String> {
    let data = std::fs::read(path)
        .map_err(|e| format!("mesh file {} cannot be read: {e}", path.display()))?;
    parse_ply(&data).map_err(|e| format!("PLY {}: {e}", path.display()))
}

/// Parse PLY bytes (see [`load_ply`]).
pub fn parse_ply(data: &[u8]) -> Result<TriMesh, String> {
    let (header, body_start) = split_header(data)?;
    let (binary, elements) = parse_header(header)?;
    let mut body = PlyBody::new(&data[body_start..], binary)?;
    let mut m = TriMesh::default();
    for el in &elements {
        read_element(el, &mut body, &mut m)?;
    }
    if let PlyBody::Ascii { mut tokens } = body
        && let Some(extra) = tokens.next()
    {
        return Err(format!("trailing data after the last element ('{extra}')"));
    }
    Ok(m)
}

/// The header text (before `end_header`) and the offset where the body starts.
fn split_header(data: &[u8]) -> Result<(&str, usize), String> {
    const END: &[u8] = b"end_header";
    let end = data
        .windows(END.len())
        .position(|w| w == END)
        .ok_or("no end_header")?;
    let mut body_start = end + END.len();
    // The header ends with "end_header" and one line break (\n or \r\n).
    if data.get(body_start) == Some(&b'\r') {
        body_start += 1;
    }
    if data.get(body_start) == Some(&b'\n') {
        body_start += 1;
    }
    let header = std::str::from_utf8(&data[..end]).map_err(|_| "header is not text")?;
    Ok((header, body_start))
}

/// Whether the body is binary, and the declared elements in order.
fn parse_header(header: &str) -> Result<(bool, Vec<PlyElement>), String> {
    let mut lines = header.lines().enumerate();
    match lines.next() {
        Some((_, l)) if l.trim() == "ply" => {}
        _ => return Err("header line 1: expected 'ply'".into()),
    }
    let mut binary = None;
    let mut elements: Vec<PlyElement> = Vec::new();
    for (i, line) in lines {
        header_line(i + 1, line, &mut binary, &mut elements)?;
    }
    let binary = binary.ok_or("header has no format line")?;
    Ok((binary, elements))
}

/// One header line (`ln` counts from 1): a format, an element or a property; comments are skipped.
fn header_line(
    ln: usize,
    line: &str,
    binary: &mut Option<bool>,
    elements: &mut Vec<PlyElement>,
) -> Result<(), String> {
    let w: Vec<&str> = line.split_whitespace().collect();
    match w.as_slice() {
        [] => {}
        ["comment", ..] | ["obj_info", ..] => {}
        ["format", f, _v] => {
            *binary = Some(match *f {
                "ascii" => false,
                "binary_little_endian" => true,
                other => {
                    return Err(format!(
                        "header line {ln}: format '{other}' is not supported (ascii and binary_little_endian are)"
                    ));
                }
            })
        }
        ["element", name, count] => {
            let count = count
                .parse()
                .map_err(|_| format!("header line {ln}: bad element count '{count}'"))?;
            elements.push(PlyElement {
                name: name.to_string(),
                count,
                props: vec![],
            })
        }
        ["property", "list", ct, it, name] => {
            let (ct, it) = match (PlyType::parse(ct), PlyType::parse(it)) {
                (Some(a), Some(b)) => (a, b),
                _ => return Err(format!("header line {ln}: unknown property type")),
            };
            elements
                .last_mut()
                .ok_or(format!("header line {ln}: property before any element"))?
                .props
                .push(PlyProp::List(name.to_string(), ct, it));
        }
        ["property", t, name] => {
            let t = PlyType::parse(t)
                .ok_or(format!("header line {ln}: unknown property type '{t}'"))?;
            elements
                .last_mut()
                .ok_or(format!("header line {ln}: property before any element"))?
                .props
                .push(PlyProp::Scalar(name.to_string(), t));
        }
        _ => return Err(format!("header line {ln}: cannot parse '{line}'")),
    }
    Ok(())
}

/// Read every item of one element: vertices and fan-triangulated faces go into `m`, anything else
/// is read and dropped.
fn read_element(el: &PlyElement, body: &mut PlyBody<'_>, m: &mut TriMesh) -> Result<(), String> {
    let find = |n: &str| {
        el.props
            .iter()
            .position(|p| matches!(p, PlyProp::Scalar(s, _) if s == n))
    };
    let is_vertex = el.name == "vertex";
    let is_face = el.name == "face";
    let (xi, yi, zi) = (find("x"), find("y"), find("z"));
    let (nxi, nyi, nzi) = (find("nx"), find("ny"), find("nz"));
    let mut has_normals = false;
    if is_vertex {
        if xi.is_none() || yi.is_none() || zi.is_none() {
            return Err("element vertex lacks x, y or z".into());
        }
        has_normals = nxi.is_some() && nyi.is_some() && nzi.is_some();
    }
    let list_idx = el.props.iter().position(
        |p| matches!(p, PlyProp::List(s, ..) if s == "vertex_indices" || s == "vertex_index"),
    );
    if is_face && list_idx.is_none() {
        return Err("element face lacks a vertex_indices list".into());
    }
    let mut vals = vec![0.0f64; el.props.len()];
    let mut poly: Vec<u32> = Vec::with_capacity(8);
    for item in 0..el.count {
        for (k, p) in el.props.iter().enumerate() {
            match p {
                PlyProp::Scalar(_, t) => {
                    vals[k] = body
                        .value(*t)
                        .map_err(|e| format!("{} {item}: {e}", el.name))?
                }
                PlyProp::List(_, ct, it) => {
                    read_list(body, el, item, *ct, *it, &mut poly)?;
                    if is_face && Some(k) == list_idx {
                        push_fan(m, item, &poly)?;
                    }
                }
            }
        }
        if is_vertex {
            let g = |i: Option<usize>| vals[i.expect("checked")];
            m.positions.push(DVec3::new(g(xi), g(yi), g(zi)));
            if has_normals {
                m.normals
                    .push(DVec3::new(g(nxi), g(nyi), g(nzi)).normalize_or_zero());
            }
        }
    }
    Ok(())
}

/// Read one list property of item `item` of `el` into `poly` (as vertex indices).
fn read_list(
    body: &mut PlyBody<'_>,
    el: &PlyElement,
    item: usize,
    ct: PlyType,
    it: PlyType,
    poly: &mut Vec<u32>,
) -> Result<(), String> {
    let n = body
        .value(ct)
        .map_err(|e| format!("{} {item}: {e}", el.name))?;
    if !(0.0..=1e6).contains(&n) {
        return Err(format!("{} {item}: bad list length {n}", el.name));
    }
    poly.clear();
    for _ in 0..n as usize {
        let v = body
            .value(it)
            .map_err(|e| format!("{} {item}: {e}", el.name))?;
        if v < 0.0 || v.fract() != 0.0 {
            return Err(format!("{} {item}: bad vertex index {v}", el.name));
        }
        poly.push(v as u32);
    }
    Ok(())
}

/// Append face `item` (the polygon `poly`) to `m` as a triangle fan around its first vertex.
fn push_fan(m: &mut TriMesh, item: usize, poly: &[u32]) -> Result<(), String> {
    if poly.len() < 3 {
        return Err(format!("face {item} has {} vertices", poly.len()));
    }
    for j in 1..poly.len() - 1 {
        m.triangles.push([poly[0], poly[j], poly[j + 1]]);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cube_faces_point_outward() {
        let c = cube();
        assert_eq!(c.triangles.len(), 12);
        for t in &c.triangles {
            let v: Vec<DVec3> = t.iter().map(|&i| c.positions[i as usize]).collect();
            let n = (v[1] - v[0]).cross(v[2] - v[0]);
            let centroid = (v[0] + v[1] + v[2]) / 3.0;
            assert!(n.dot(centroid) > 0.0);
        }
        assert!((c.area() - 24.0).abs() < 1e-12);
        assert!((rectangle().area() - 4.0).abs() < 1e-12);
    }

    #[test]
    fn ply_ascii_and_binary_agree() {
        let ascii = b"ply\nformat ascii 1.0\ncomment x\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0 1\n1 0 0 2\n1 1 0 3\n0 1 0 4\n4 0 1 2 3\n";
        let a = parse_ply(ascii).unwrap();
        let mut bin = b"ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n".to_vec();
        for (x, y) in [(0.0f32, 0.0f32), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
            for v in [x, y, 0.0] {
                bin.extend_from_slice(&v.to_le_bytes());
            }
            bin.push(7);
        }
        bin.push(4);
        for i in 0..4i32 {
            bin.extend_from_slice(&i.to_le_bytes());
        }
        let b = parse_ply(&bin).unwrap();
        assert_eq!(a, b);
        assert_eq!(a.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert!(
            parse_ply(b"ply\nformat binary_big_endian 1.0\nend_header\n")
                .unwrap_err()
                .contains("binary_big_endian")
        );
        assert!(
            parse_ply(&bin[..bin.len() - 2])
                .unwrap_err()
                .contains("end of data")
        );
    }

    #[test]
    fn validation_drops_degenerate_and_rejects_nan() {
        let mut m = rectangle();
        m.triangles.push([0, 0, 1]);
        m.validate().unwrap();
        assert_eq!((m.triangles.len(), m.dropped_degenerate), (2, 1));
        m.positions[2].x = f64::NAN;
        assert!(m.validate().unwrap_err().contains("vertex 2 is not finite"));
        let mut m = rectangle();
        m.triangles.push([0, 1, 9]);
        assert!(m.validate().unwrap_err().contains("face 2"));
    }

    #[test]
    fn vertex_normals_of_a_flat_mesh_are_its_normal() {
        let mut m = rectangle();
        m.recompute_vertex_normals();
        assert!(m.normals.iter().all(|n| (*n - DVec3::Z).length() < 1e-15));
    }
}
