//! Renderer tests: the scene subset and its errors, transforms, intersections, the AO identity,
//! light-sampling densities, reproducibility, and agreement with committed Mitsuba 3 references.
//! Run with `cargo test --release` (ray tracing is ~20x slower in debug builds).
//!
//! Files: `parsing` (the scene subset and its errors), `sampling` (geometry, light-sampling
//! densities, integrators, reproducibility), `binary` (the CLI and the render study through
//! `mcverify run`), `light_chi2` (chi-square of light-sampled directions, the emitter shortcut);
//! this one holds the shared helpers.
//!
//! Statistical tests use fixed seeds, so each is deterministic; the stated false-alarm rates are
//! what the bounds would give for fresh random seeds.

use glam::{DVec2, DVec3};
use mcverify::render::RenderError;
use mcverify::render::bvh::Ray;
use mcverify::render::film::{self, Image};
use mcverify::render::integrator::{self, Integrator, RenderOptions};
use mcverify::render::scene::{FovAxis, Geometry, SceneDesc};
use mcverify::render::world::World;
use std::path::{Path, PathBuf};

const CORNELL: &str = "experiments/scenes/cornell-box/cornell_box.xml";
const CORNELL_AO: &str = "experiments/scenes/cornell-box/cornell_box_ao.xml";
const CORNELL_PRIM: &str = "experiments/scenes/cornell-box/cornell_box_primitives.xml";

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn load(rel: &str, res: u32) -> SceneDesc {
    SceneDesc::load(&root().join(rel), &[("res".into(), res.to_string())]).unwrap()
}

/// A fresh directory with the given files.
fn dir_with(name: &str, files: &[(&str, &[u8])]) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mcverify-render-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    for (f, c) in files {
        std::fs::write(d.join(f), c).unwrap();
    }
    d
}

fn render(
    world: &World,
    integ: &str,
    strategy: &str,
    spp: u32,
    seed: u64,
) -> integrator::RenderOutput {
    let i = Integrator::from_names(integ, Some(strategy), f64::INFINITY).unwrap();
    let s = mcverify::render::samplers::build("independent", spp, seed).unwrap();
    let out = integrator::render(world, &i, &s, &RenderOptions::default());
    assert_eq!(out.stats.nonfinite_samples, 0);
    out
}

/// A camera block for hand-written scenes.
const SENSOR: &str = r#"<sensor type="perspective"><float name="fov" value="60"/>
  <transform name="to_world"><lookat origin="0, 0, 5" target="0, 0, 0" up="0, 1, 0"/></transform>
  <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="6"/><rfilter type="box"/></film></sensor>"#;

fn parse(xml: &str, dir: &Path) -> Result<SceneDesc, RenderError> {
    SceneDesc::parse(xml, &dir.join("scene.xml"), &[])
}

mod ao_shading;
mod binary;
mod light_chi2;
mod parsing;
mod planted;
mod sampling;
