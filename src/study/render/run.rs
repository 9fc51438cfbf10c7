//! The pure run of the render study: load the scene, take the reference from its cache (or
//! render it), run the ladder of every (strategy, sampler), then the Mitsuba check. Nothing is
//! written here but the reference cache; the images go back in [`Outcome::images`].

use super::ladder::{self, Target};
use super::outcome::{Images, Outcome};
use super::reference::{self, Reference};
use super::{Spec, StudyError, mitsuba};
use crate::render::integrator::{self, RenderOptions};
use crate::render::samplers::SamplerName;
use crate::render::scene::SceneDesc;
use crate::render::world::World;
use crate::rng;
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

/// Volatile facts of a run (they go to `run.json`).
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct RunFacts {
    /// Whether the cached reference was reused.
    pub reference_reused: bool,
    /// Seconds per phase.
    pub timings: BTreeMap<String, f64>,
}

/// Run the study; `cache_dir` holds the reference cache (the only files it touches).
pub fn run(spec: &Spec, cache_dir: &Path) -> Result<(Outcome, RunFacts), StudyError> {
    spec.validate().map_err(StudyError::Spec)?;
    let mut facts = RunFacts::default();
    let t0 = Instant::now();
    let desc = SceneDesc::load(&spec.scene, &[("res".into(), spec.res.to_string())])?;
    // A scene whose film ignores `$res` brings its own size.
    spec.check_film(desc.film.width, desc.film.height)
        .map_err(|e| StudyError::Spec(format!("{}: {e}", spec.scene.display())))?;
    let world = World::new(&desc);
    let integrators = spec
        .integrators()
        .map_err(|e| StudyError::Spec(e.to_string()))?;
    if spec.integrator == crate::render::integrator::IntegratorName::Direct {
        world.require_emitter(&spec.scene)?;
    }
    facts
        .timings
        .insert("load".into(), t0.elapsed().as_secs_f64());

    let t1 = Instant::now();
    let (reference, ref_label, hash) = reference_of(spec, &desc, &world, cache_dir)?;
    facts.reference_reused = reference.reused;
    facts
        .timings
        .insert("reference".into(), t1.elapsed().as_secs_f64());

    let t2 = Instant::now();
    let target = Target {
        world: &world,
        reference: &reference.image,
        variance: &reference.variance,
    };
    let (mut curves, mut grid) = (Vec::new(), Vec::new());
    for (si, it) in integrators.iter().enumerate() {
        for (ki, sampler) in spec.samplers.iter().enumerate() {
            let (c, img) = ladder::curve(spec, &target, (si, it), (ki, *sampler))?;
            curves.push(c);
            grid.push(img);
        }
    }
    facts
        .timings
        .insert("ladder".into(), t2.elapsed().as_secs_f64());
    let t3 = Instant::now();
    let mitsuba = spec
        .mitsuba
        .as_ref()
        .map(|m| mitsuba::check(spec, m))
        .transpose()?;
    facts
        .timings
        .insert("mitsuba_check".into(), t3.elapsed().as_secs_f64());
    let outcome = Outcome {
        reference_strategy: ref_label,
        reference_spp: spec.reference_spp(),
        reference_hash: hash,
        reference_mean: reference.image.mean().to_array(),
        curves,
        grid: "grid.png".into(),
        mitsuba,
        images: Images {
            reference: reference.image,
            grid,
            scene_name: desc
                .file
                .file_name()
                .map(|s| s.to_string_lossy().to_string())
                .unwrap_or_default(),
        },
    };
    Ok((outcome, facts))
}

/// The reference (cached under the hash of the parsed scene, estimator, spp, seed and crate
/// version), its estimator label and the hash.
fn reference_of(
    spec: &Spec,
    desc: &SceneDesc,
    world: &World,
    cache_dir: &Path,
) -> Result<(Reference, String, String), StudyError> {
    let ref_integ = spec
        .integrator_for(spec.reference_strategy())
        .map_err(StudyError::Spec)?;
    let ref_spp = spec.reference_spp();
    let ref_seed = rng::key(spec.seed, "render-reference", 0);
    let hash = reference::hash_hex(&[
        format!("{desc:?}"),
        format!("{ref_integ:?}"),
        ref_spp.to_string(),
        ref_seed.to_string(),
        env!("CARGO_PKG_VERSION").into(),
    ]);
    let size = (world.camera.width, world.camera.height);
    let sampler = SamplerName::INDEPENDENT
        .build(ref_spp, ref_seed)
        .map_err(|e| StudyError::Spec(format!("field 'reference_spp': {e}")))?;
    let r = reference::cached_or_render(cache_dir, &hash, size, || {
        let out = integrator::render(world, &ref_integ, &sampler, &RenderOptions::default());
        (out.image, out.variance)
    })?;
    Ok((r, ref_integ.label(), hash))
}
