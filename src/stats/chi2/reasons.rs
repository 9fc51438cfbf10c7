//! The words of an outcome: why a test rejected (the first failed check, in the order of the
//! module docs) or why it accepted.

use super::Outcome;
use super::checks::Checks;
use super::config::Config;
use super::jacobian::JacobianFinding;
use crate::stats::domain::{DensityFault, DomainPoint, Invalid};

/// The first failed check's message; later failures are not reported.
#[derive(Default)]
pub(super) struct Reason(Option<String>);

impl Reason {
    /// Keep `msg` unless an earlier check already failed.
    pub(super) fn note(&mut self, msg: String) {
        if self.0.is_none() {
            self.0 = Some(msg);
        }
    }

    /// The message noted first (empty if none).
    pub(super) fn take(&mut self) -> String {
        self.0.take().unwrap_or_default()
    }
}

fn fmt_point(c: impl std::fmt::Debug) -> String {
    format!("{c:?}")
}

/// Why the histogram rejected a sample (it ends the test at once).
pub(super) fn invalid_sample<P: DomainPoint>((i, why, p): (u64, Invalid, P)) -> String {
    match why {
        Invalid::NonFinite => format!("sample {i} is not finite: {}", fmt_point(p)),
        Invalid::Outside => format!(
            "sample {i} lies outside the {} domain: {}",
            P::KIND.name(),
            fmt_point(p)
        ),
        Invalid::NotUnit(len) => format!(
            "sample {i} is not a unit vector (length {len}): {}",
            fmt_point(p)
        ),
    }
}

/// Note what the checks of the first samples found: a density that is not positive at a sample,
/// then an inverse that misses its round trip (`None` from the inverse means "no inverse here":
/// such samples were skipped).
pub(super) fn note_checks<P: DomainPoint>(checks: &Checks, first: &[P], fail: &mut Reason) {
    if let Some((i, v)) = checks.bad_pdf {
        let p = first[i];
        let msg = if v == 0.0 {
            format!(
                "the pdf is 0 at sample {i} = {}: the warp produces points its density calls impossible",
                fmt_point(p)
            )
        } else {
            format!("the pdf is {v} at sample {i} = {}", fmt_point(p))
        };
        fail.note(msg);
    }
    if let Some((i, err, u, back)) = checks.bad_inverse {
        fail.note(format!(
            "the inverse misses its round trip by {err:.3e} at sample {i}: u = {}, inverse(sample(u)) = {}",
            fmt_point(u),
            fmt_point(back)
        ));
    }
}

/// Note a failed pointwise Jacobian check: where, and what `pdf |det DT|` was instead of 1.
pub(super) fn note_jacobian<P: DomainPoint>(
    found: &JacobianFinding,
    first: &[P],
    fail: &mut Reason,
) {
    if let Some(f) = found.fault {
        fail.note(format!(
            "pdf(T(u)) |det DT(u)| = {:.6} at sample {} (u = {}, T(u) = {}), not 1: the pdf is not the density of the map there",
            f.value,
            f.index,
            fmt_point(f.u),
            fmt_point(first[f.index])
        ));
    }
}

/// The density returned NaN, a negative or an infinite value while being integrated.
pub(super) fn density_fault<P: DomainPoint>(&DensityFault { at, value }: &DensityFault) -> String {
    format!(
        "the pdf is {value} at {} (found while integrating it)",
        fmt_point(P::from_param(at))
    )
}

/// Set the outcome's verdict: rejected with the first failure, or accepted with its p-value; and
/// say when some cells' expected counts may be off.
pub(super) fn verdict(mut fail: Reason, out: &mut Outcome, cfg: &Config) {
    match fail.0.take() {
        Some(msg) => out.reason = msg,
        None => {
            let p = out.p_value.unwrap_or(f64::NAN);
            out.accepted = true;
            out.reason = format!("p = {p:.3e} >= alpha = {:.3e}", cfg.alpha);
        }
    }
    if out.unconverged_cells > 0 {
        out.reason.push_str(&format!(
            " ({} cells' expected counts did not reach the cubature tolerance: describe the density's support and kinks with `Warp::support`)",
            out.unconverged_cells
        ));
    }
}
