//! The lecture's sampling figures, computed live, each with the number that explains it
//! (*Monte Carlo Integration II*: disk warps, the polar map's Jacobian, rejection sampling,
//! uniform vs cosine-weighted hemisphere directions).
//!
//! - Disk samples by the naive polar map `r = u1`, the sqrt polar map `r = sqrt(u1)` and the
//!   concentric map (Shirley and Chiu 1997): the fraction of samples inside `r < 1/2` is `1/2`
//!   for the naive map (its density `1/(2 pi r)` clumps at the centre) and `1/4` for the uniform
//!   maps.
//! - A histogram of naive polar samples against the density computed through the Jacobian of
//!   `(u1, u2) -> (u1 cos 2 pi u2, u1 sin 2 pi u2)`, `|J| = 2 pi r`, so `p(x) = 1/(2 pi r)`: the
//!   chi-square test accepts that density and rejects the uniform `1/pi` claim.
//! - Rejection sampling from the square: the acceptance rate against `pi/4` with its exact
//!   binomial interval.
//! - Uniform vs cosine-weighted hemisphere directions: `E[cos theta]` is `1/2` and `2/3`
//!   (PBRT 4th ed. §A.5.3), the fraction within 60 degrees of the normal (`cos theta > 1/2`) is
//!   `1/2` and `3/4`.
//!
//! Every random stream is keyed by (seed, figure name), and each figure draws sequentially from
//! one stream: the result does not depend on the thread count.
//!
//! Layout: [`spec`], the result structs ([`result`]), one file per figure (`disk`, [`polar`],
//! `hemisphere`), the run that composes them ([`run`][run-mod]) and the writer ([`report`]). This
//! file holds the [`Kind`].
//!
//! [run-mod]: mod@run

mod disk;
mod hemisphere;
pub mod polar;
pub mod report;
pub mod result;
pub mod run;
pub mod spec;

pub use polar::MissingCase;
pub use result::{DiskPanel, Fraction, HemispherePanel, LectureResult, PolarHistogram, Rejection};
pub use run::run;
pub use spec::{MAX_SAMPLES, Spec};

use super::experiment::verdict_text;
use super::{Env, Error, Kind, SpecError, Verdict, WriteOptions};
use std::path::Path;

/// The lecture's sampling figures with their numbers (`kind = "lecture"`).
pub struct Lecture;

impl Kind for Lecture {
    const NAME: &'static str = "lecture";
    type Spec = Spec;
    type Result = LectureResult;
    fn validate(spec: &Spec) -> Result<(), SpecError> {
        spec.validate()
    }
    fn run(spec: &Spec, _: &mut Env) -> Result<LectureResult, Error> {
        run(spec)
    }
    fn write(dir: &Path, spec: &Spec, r: &LectureResult, _: WriteOptions) -> Result<(), Error> {
        Ok(report::write(dir, spec, r)?)
    }
    fn verdict(_: &Spec, r: &LectureResult) -> Verdict {
        Verdict {
            passed: r.passed,
            summary: format!(
                "lecture figures: naive polar {:.3} inside r < 1/2 (uniform 0.25), rejection acceptance {:.4} (pi/4 = 0.7854), mean cos uniform {:.3} / cosine {:.3}: {}",
                r.disks[0].inner_fraction.measured,
                r.rejection.acceptance.measured,
                r.hemispheres[0].mean_cos[0],
                r.hemispheres[1].mean_cos[0],
                verdict_text(r.passed, &r.failures, "; ")
            ),
        }
    }
}
