//! The PLY reader (ASCII and binary little-endian), parsed here: a header of elements and
//! properties, then vertices (x, y, z and optional normals) and faces (polygons fanned into
//! triangles). The result is a [`TriMesh`] before validation.

use super::mesh::TriMesh;
use glam::DVec3;
use std::path::Path;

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
