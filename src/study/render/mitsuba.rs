//! The agreement check against Mitsuba 3's converged render of the same scene (`[mitsuba]`).

use super::outcome::MitsubaCheck;
use super::spec::MitsubaSpec;
use super::{Spec, StudyError};
use crate::render::film::{self, Image};
use crate::render::integrator::RenderOutput;
use crate::render::scene::SceneDesc;

/// Compare Mitsuba's image with ours, `render()` (rendered only once the reference's size is
/// known to fit, so a wrong file fails before the work).
pub(super) fn check(
    spec: &Spec,
    m: &MitsubaSpec,
    render: impl FnOnce() -> Result<RenderOutput, StudyError>,
) -> Result<MitsubaCheck, StudyError> {
    let desc = SceneDesc::load(&spec.scene, &[("res".into(), m.res.to_string())])?;
    let reference = Image::read_exr(&m.reference)?;
    if (reference.width, reference.height) != (desc.film.width, desc.film.height) {
        return Err(StudyError::Spec(format!(
            "field 'mitsuba.reference': {} is {} x {}, but the scene at res = {} renders {} x {}",
            m.reference.display(),
            reference.width,
            reference.height,
            m.res,
            desc.film.width,
            desc.film.height
        )));
    }
    let it = spec.integrator_for(m.strategy).map_err(StudyError::Spec)?;
    let out = render()?;
    // Mitsuba's image has no variance file: its per-pixel variance is ours scaled by the spp ratio
    // (the same estimator), so the z-scores have our variance's spp - 1 degrees of freedom.
    let agreement = film::agreement(
        &out.estimate(),
        &film::Other::Scaled {
            image: &reference,
            factor: m.spp as f64 / m.reference_spp as f64,
        },
    );
    let failures = agreement.failures();
    Ok(MitsubaCheck {
        strategy: it.label(),
        spp: m.spp,
        passed: failures.is_empty(),
        failures,
        agreement,
    })
}
