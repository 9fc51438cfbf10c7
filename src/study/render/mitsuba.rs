//! The agreement check against Mitsuba 3's converged render of the same scene (`[mitsuba]`).

use super::outcome::MitsubaCheck;
use super::spec::MitsubaSpec;
use super::{Spec, StudyError};
use crate::render::film::{self, Image};
use crate::render::integrator::{self, RenderOptions};
use crate::render::samplers::SamplerName;
use crate::render::scene::SceneDesc;
use crate::render::world::World;
use crate::rng;

/// Render our image for the Mitsuba comparison and compare.
pub(super) fn check(spec: &Spec, m: &MitsubaSpec) -> Result<MitsubaCheck, StudyError> {
    let desc = SceneDesc::load(&spec.scene, &[("res".into(), m.res.to_string())])?;
    let world = World::new(&desc);
    let it = spec.integrator_for(m.strategy).map_err(StudyError::Spec)?;
    let reference = Image::read_exr(&m.reference)?;
    if (reference.width, reference.height) != (world.camera.width, world.camera.height) {
        return Err(StudyError::Spec(format!(
            "field 'mitsuba.reference': {} is {} x {}, but the scene at res = {} renders {} x {}",
            m.reference.display(),
            reference.width,
            reference.height,
            m.res,
            world.camera.width,
            world.camera.height
        )));
    }
    let s = SamplerName::INDEPENDENT
        .build(m.spp, rng::key(spec.seed, "render-mitsuba", 0))
        .map_err(|e| StudyError::Spec(format!("field 'mitsuba.spp': {e}")))?;
    let out = integrator::render(&world, &it, &s, &RenderOptions::default());
    // Mitsuba's image has no variance file: its per-pixel variance is ours scaled by the spp ratio.
    let scale = m.spp as f64 / m.reference_spp as f64;
    let ref_var = Image {
        width: out.variance.width,
        height: out.variance.height,
        data: out.variance.data.iter().map(|v| *v * scale).collect(),
    };
    let agreement = film::agreement(&out.image, &out.variance, &reference, &ref_var);
    let failures = agreement.failures();
    Ok(MitsubaCheck {
        strategy: it.label(),
        spp: m.spp,
        passed: failures.is_empty(),
        failures,
        agreement,
    })
}
