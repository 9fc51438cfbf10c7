//! The lecture run: every figure in turn, then the list of numbers that disagree with theory.
//!
//! Every random stream is keyed by (seed, figure name), and each figure draws sequentially from
//! one stream: the result does not depend on the thread count.

use super::Spec;
use super::disk::{disks, rejection};
use super::hemisphere::hemispheres;
use super::polar::polar_histogram;
use super::result::LectureResult;
use crate::rng;
use crate::study::Error;
use glam::DVec2;
use rand::Rng;

/// A uniform point of the unit square from two draws of `r`.
pub(super) fn uniform2(r: &mut impl Rng) -> DVec2 {
    DVec2::new(
        rng::u64_to_unit(r.next_u64()),
        rng::u64_to_unit(r.next_u64()),
    )
}

/// Run the lecture figures: a spec error, or a chi-square test that cannot be set up.
pub fn run(spec: &Spec) -> Result<LectureResult, Error> {
    spec.validate()?;
    let mut failures = Vec::new();
    let disks = disks(spec);
    for d in &disks {
        if !d.inner_fraction.consistent {
            failures.push(format!("{}: r < 1/2 fraction", d.warp));
        }
    }
    let polar_histogram = polar_histogram(spec)?;
    if !polar_histogram.accepted_jacobian {
        failures.push("naive polar rejected against its Jacobian density".into());
    }
    if !polar_histogram.rejected_uniform_claim {
        failures.push("naive polar accepted as uniform".into());
    }
    let rejection = rejection(spec);
    if !rejection.acceptance.consistent {
        failures.push("rejection acceptance rate vs pi/4".into());
    }
    let hemispheres = hemispheres(spec);
    for h in &hemispheres {
        // 3.29 standard errors: the two-sided 0.1 % level.
        if (h.mean_cos[0] - h.mean_cos_expected).abs() > 3.29 * h.mean_cos[1] {
            failures.push(format!("{}: mean cos theta", h.warp));
        }
        if !h.steep_fraction.consistent {
            failures.push(format!("{}: cos theta > 1/2 fraction", h.warp));
        }
    }
    Ok(LectureResult {
        disks,
        polar_histogram,
        rejection,
        hemispheres,
        passed: failures.is_empty(),
        failures,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_run_agrees_with_theory() {
        // Seven interval checks at 99 % and two chi-square tests at 1 %: a false alarm on some
        // seed has probability about 8 %; seed 0 is fixed, so this is a regression test of the
        // numbers, and the planted claim must be rejected (its power at 10^5 samples is ~1).
        let r = run(&Spec {
            samples: 100_000,
            ..Spec::default()
        })
        .unwrap();
        assert!(r.passed, "{:?}", r.failures);
        assert!((r.disks[0].inner_fraction.measured - 0.5).abs() < 0.01);
        assert!((r.rejection.uniforms_per_sample - 8.0 / std::f64::consts::PI).abs() < 0.02);
        assert_eq!(
            r.polar_histogram.observed_density.len(),
            (r.polar_histogram.res * r.polar_histogram.res) as usize
        );
    }

    #[test]
    fn bad_fields_are_named() {
        let e = run(&Spec {
            samples: 10,
            ..Spec::default()
        })
        .unwrap_err();
        assert!(matches!(e, Error::Spec(_)), "{e}");
        assert!(e.to_string().contains("samples"), "{e}");
        let e = run(&Spec {
            histogram_res: 0,
            ..Spec::default()
        })
        .unwrap_err();
        assert!(e.to_string().contains("histogram_res"), "{e}");
    }
}
