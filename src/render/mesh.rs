//! Triangle meshes: OBJ (via `tobj`), PLY (ASCII and binary little-endian, in [`super::ply`]), and the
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

pub use super::ply::{load_ply, parse_ply};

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
