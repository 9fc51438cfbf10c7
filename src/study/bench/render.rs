//! The render parts: camera samples and rays per second on a scene (`render`), BVH build and
//! render time against the triangle count of the procedural height field (`render_scaling`),
//! and `mcverify bench render` (throughput and BVH build times).

use super::BenchError;
use super::harness::{Repeat, Timing, measure};
use super::machine::process_cpu_seconds;
use super::result::{RenderRate, RenderScaling, TrianglePoint};
use super::scene::{heightfield_mesh, heightfield_scene};
use super::spec::Spec;
use crate::render::RenderError;
use crate::render::integrator::{self, Integrator, RenderOptions};
use crate::render::samplers;
use crate::render::scene::SceneDesc;
use crate::render::world::World;
use crate::stats::fit::fit_power_law;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Load `scene` with its `$res` and `$spp` defaults set.
pub fn load_scene(scene: &Path, res: u32, spp: u32) -> Result<SceneDesc, RenderError> {
    let defines = vec![
        ("res".to_string(), res.to_string()),
        ("spp".to_string(), spp.to_string()),
    ];
    SceneDesc::load(scene, &defines)
}

/// Throughput of ao (cosine) and, when the scene has an emitter, direct (MIS, power heuristic)
/// on `world` at `spp`, the fastest of the renders `rep` asks for after one warm-up render at
/// 1 spp.
pub fn render_rates(
    world: &World,
    scene: &str,
    spp: u32,
    rep: Repeat,
) -> Result<Vec<RenderRate>, RenderError> {
    let mut out = Vec::new();
    for integ in [
        Integrator::from_names("ao", Some("cosine"), f64::INFINITY),
        Integrator::from_names("direct", Some("mis"), 0.0),
    ] {
        let integ = integ.map_err(RenderError::Invalid)?;
        if matches!(integ, Integrator::Direct { .. }) && world.emitters.is_empty() {
            continue;
        }
        let sampler = samplers::build("independent", spp, 1).map_err(RenderError::Invalid)?;
        let warm = samplers::build("independent", 1, 0).map_err(RenderError::Invalid)?;
        integrator::render(world, &integ, &warm, &RenderOptions::default());
        let (mut runs, mut best) = (Vec::new(), None::<(f64, u64, u64, Option<f64>)>);
        while rep.more(runs.len() as u32, runs.iter().sum()) {
            let c0 = process_cpu_seconds();
            let st = integrator::render(world, &integ, &sampler, &RenderOptions::default()).stats;
            let cpu = process_cpu_seconds().zip(c0).map(|(a, b)| a - b);
            runs.push(st.seconds);
            if best.is_none_or(|b| st.seconds < b.0) {
                best = Some((st.seconds, st.camera_samples, st.rays, cpu));
            }
        }
        let (secs, cs, rays, cpu) = best.expect("at least one run");
        out.push(RenderRate {
            scene: scene.to_string(),
            integrator: integ.label(),
            width: world.camera.width,
            height: world.camera.height,
            spp,
            time: Timing::from_runs(runs),
            camera_samples: cs,
            rays,
            camera_samples_per_s: cs as f64 / secs,
            rays_per_s: rays as f64 / secs,
            cpu_seconds: cpu,
            camera_samples_per_cpu_s: cpu.filter(|c| *c > 0.0).map(|c| cs as f64 / c),
        });
    }
    Ok(out)
}

pub(super) fn render_scaling_part(
    spec: &Spec,
    progress: &mut dyn FnMut(&str),
) -> Result<RenderScaling, BenchError> {
    let s = &spec.render_scaling;
    let integ = Integrator::from_names("ao", Some("cosine"), f64::INFINITY)
        .map_err(RenderError::Invalid)?;
    let sampler = samplers::build("independent", s.spp, 1).map_err(RenderError::Invalid)?;
    let mut ladder = s.triangles.clone();
    ladder.sort_unstable();
    ladder.dedup();
    let mut points: Vec<TrianglePoint> = Vec::new();
    for &t in &ladder {
        let mut mesh = heightfield_mesh(t);
        mesh.validate().map_err(RenderError::Invalid)?;
        let triangles = mesh.triangles.len() as u64;
        if points.iter().any(|p| p.triangles == triangles) {
            continue;
        }
        let desc = heightfield_scene(mesh, s.res, s.spp);
        let mut world: Option<World> = None;
        let mut bvh = Vec::new();
        let (world_build, ()) = measure(spec.repeat(), |_| {
            drop(world.take());
            let w = World::new(&desc);
            bvh.push(w.bvh_build_time.as_secs_f64());
            world = Some(w);
            Ok::<_, BenchError>(())
        })?;
        drop(desc);
        let world = world.expect("built at least once");
        let warm = samplers::build("independent", 1, 0).map_err(RenderError::Invalid)?;
        integrator::render(&world, &integ, &warm, &RenderOptions::default());
        let mut rays = 0;
        let (render, ()) = measure(spec.repeat(), |_| {
            let st = integrator::render(&world, &integ, &sampler, &RenderOptions::default()).stats;
            rays = st.rays;
            Ok::<_, BenchError>(())
        })?;
        let p = TrianglePoint {
            triangles,
            world_build,
            bvh_build: Timing::from_runs(bvh),
            rays_per_s: rays as f64 / render.best,
            render,
            rays,
        };
        progress(&format!(
            "render scaling: {:>9} triangles: world {:>9.2} ms (BVH {:>9.2} ms), render {:>8.2} ms = {:>6.2} M rays/s",
            p.triangles,
            p.world_build.best * 1e3,
            p.bvh_build.best * 1e3,
            p.render.best * 1e3,
            p.rays_per_s / 1e6
        ));
        points.push(p);
    }
    let f = |y: &dyn Fn(&TrianglePoint) -> f64| {
        fit_power_law(
            &points
                .iter()
                .map(|p| (p.triangles as f64, y(p)))
                .collect::<Vec<_>>(),
        )
    };
    Ok(RenderScaling {
        integrator: integ.label(),
        res: s.res,
        spp: s.spp,
        bvh_build_vs_triangles: f(&|p| p.bvh_build.best),
        world_build_vs_triangles: f(&|p| p.world_build.best),
        render_vs_triangles: f(&|p| p.render.best),
        points,
    })
}

/// Largest procedural mesh `bench render --big-mesh` builds (72 bytes a triangle before the BVH).
pub const MAX_BIG_MESH: usize = 1 << 22;

/// What `mcverify bench render` times (its flags).
#[derive(Debug, Clone, PartialEq)]
pub struct RenderBenchSpec {
    /// The scene whose throughput is timed.
    pub scene: PathBuf,
    /// A large mesh scene whose BVH build is timed too (skipped if it is not a file).
    pub mesh_scene: PathBuf,
    /// Film width and height.
    pub res: u32,
    /// Samples per pixel per timed render.
    pub spp: u32,
    /// Timed renders (the best is reported).
    pub repeat: u32,
    /// Triangles of a procedural mesh whose BVH build is timed (0: none; at most
    /// [`MAX_BIG_MESH`]).
    pub big_mesh: usize,
}

/// The name of the procedural mesh's row in [`RenderBench::bvh`].
pub const PROCEDURAL: &str = "procedural height field";

/// One BVH build: what was built, its primitives, seconds.
pub type BvhTime = (String, usize, f64);

/// What `mcverify bench render` measured (its `--json` file).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RenderBench {
    /// Throughput of each integrator on the scene.
    pub renders: Vec<RenderRate>,
    /// BVH builds of the scene, the mesh scene and the procedural mesh.
    pub bvh: Vec<BvhTime>,
}

/// Run `mcverify bench render`: [`render_rates`] on the scene, then the BVH build times.
pub fn render_bench(s: &RenderBenchSpec) -> Result<RenderBench, RenderError> {
    let world = World::new(&load_scene(&s.scene, s.res, s.spp)?);
    let renders = render_rates(
        &world,
        &s.scene.display().to_string(),
        s.spp,
        Repeat::times(s.repeat),
    )?;
    drop(world);
    let mut bvh = Vec::new();
    for p in [&s.scene, &s.mesh_scene] {
        if !p.is_file() {
            continue;
        }
        let w = World::new(&load_scene(p, s.res, 1)?);
        bvh.push((
            p.display().to_string(),
            w.primitive_count(),
            w.bvh_build_time.as_secs_f64(),
        ));
    }
    // A procedural height field of `big_mesh` triangles: BVH build time at scale.
    if s.big_mesh > 0 {
        let mesh = heightfield_mesh(s.big_mesh as u64);
        let n = mesh.triangles.len();
        let w = World::new(&heightfield_scene(mesh, s.res, 1));
        bvh.push((PROCEDURAL.into(), n, w.bvh_build_time.as_secs_f64()));
    }
    Ok(RenderBench { renders, bvh })
}
