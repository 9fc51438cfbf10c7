//! The procedural scene of the render scaling ladder: a height field tessellated into any number
//! of triangles, built in memory through the renderer's public types.

use crate::render::mesh::TriMesh;
use crate::render::scene::{
    Bsdf, CameraDesc, FilmDesc, FovAxis, Geometry, SamplerDesc, SceneDesc, ShapeDesc,
};
use crate::render::transform;
use glam::DVec3;
use std::path::PathBuf;

/// A height field over [-1, 1]^2 of about `triangles` triangles (`2 n^2` for the nearest `n`):
/// smooth bumps, `z = 0.15 sin(5x) cos(4y) + 0.05 sin(13x + 7y)`, the same surface at every
/// tessellation, so only the triangle count changes between sizes. Front side +z, flat shading.
pub fn heightfield_mesh(triangles: u64) -> TriMesh {
    let n = ((triangles as f64 / 2.0).sqrt().round() as usize).max(1);
    let h = |x: f64, y: f64| {
        0.15 * (5.0 * x).sin() * (4.0 * y).cos() + 0.05 * (13.0 * x + 7.0 * y).sin()
    };
    let mut positions = Vec::with_capacity((n + 1) * (n + 1));
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (
                -1.0 + 2.0 * i as f64 / n as f64,
                -1.0 + 2.0 * j as f64 / n as f64,
            );
            positions.push(DVec3::new(x, y, h(x, y)));
        }
    }
    let mut tris = Vec::with_capacity(2 * n * n);
    let row = (n + 1) as u32;
    for j in 0..n as u32 {
        for i in 0..n as u32 {
            let a = j * row + i;
            let (b, c, d) = (a + 1, a + row + 1, a + row);
            tris.push([a, b, c]);
            tris.push([a, c, d]);
        }
    }
    TriMesh {
        positions,
        normals: Vec::new(),
        triangles: tris,
        dropped_degenerate: 0,
    }
}

/// A scene of `mesh` (grey diffuse) under a white constant environment, seen from above at an
/// angle that fills the `res` x `res` film with the height field of [`heightfield_mesh`].
pub fn heightfield_scene(mesh: TriMesh, res: u32, spp: u32) -> SceneDesc {
    let to_world = transform::look_at(
        DVec3::new(0.0, -0.6, 2.0),
        DVec3::ZERO,
        DVec3::new(0.0, 0.0, 1.0),
    )
    .expect("a valid look-at");
    SceneDesc {
        file: PathBuf::from("<procedural height field>"),
        camera: CameraDesc {
            to_world,
            fov_deg: 40.0,
            fov_axis: FovAxis::X,
            near_clip: 1e-3,
            far_clip: 1e4,
        },
        film: FilmDesc {
            width: res,
            height: res,
        },
        sampler: SamplerDesc {
            kind: "independent".into(),
            sample_count: spp,
            seed: None,
        },
        shapes: vec![ShapeDesc {
            geometry: Geometry::Mesh(mesh),
            bsdf: Bsdf {
                front: DVec3::splat(0.5),
                back: None,
            },
            emitter: None,
            line: 0,
        }],
        environment: Some(DVec3::ONE),
    }
}
