//! The checks of the first samples: the claimed density is positive where samples land, and the
//! inverse (for maps) returns each sample's uniform input; also the points kept for plots.

use super::config::Config;
use super::source::Source;
use crate::stats::domain::{DomainPoint, Grid, SLOW};
use crate::support::PointKind;
use glam::DVec2;
use rayon::prelude::*;

/// What the checks of the first samples found: the first sample (lowest index) whose density is
/// not positive, the first whose inverse misses its round trip (index, error, u, inverse), and the
/// largest round-trip error.
#[derive(Default)]
pub(super) struct Checks {
    pub(super) bad_pdf: Option<(usize, f64)>,
    pub(super) bad_inverse: Option<(usize, f64, DVec2, DVec2)>,
    pub(super) max_inverse_error: Option<f64>,
}

impl Checks {
    /// Combine two blocks' findings (associative, so the result is the same for any split).
    fn merge(a: Checks, b: Checks) -> Checks {
        fn lowest<T>(x: Option<(usize, T)>, y: Option<(usize, T)>) -> Option<(usize, T)> {
            match (x, y) {
                (Some(x), Some(y)) => Some(if y.0 < x.0 { y } else { x }),
                (x, None) => x,
                (None, y) => y,
            }
        }
        let bad_inverse = lowest(
            a.bad_inverse.map(|(i, e, u, v)| (i, (e, u, v))),
            b.bad_inverse.map(|(i, e, u, v)| (i, (e, u, v))),
        )
        .map(|(i, (e, u, v))| (i, e, u, v));
        Checks {
            bad_pdf: lowest(a.bad_pdf, b.bad_pdf),
            bad_inverse,
            max_inverse_error: match (a.max_inverse_error, b.max_inverse_error) {
                (Some(x), Some(y)) => Some(x.max(y)),
                (x, y) => x.or(y),
            },
        }
    }
}

/// The first samples, what their checks found, and the first `keep_points` of them in parameter
/// coordinates. One parallel pass checks everything, without a per-sample record: each block keeps
/// only its first offence and its largest round-trip error.
pub(super) fn check_first<P, S, D, I>(
    src: &S,
    grid: &Grid,
    pdf: &D,
    inverse: Option<&I>,
    cfg: &Config,
) -> (Vec<P>, Checks, Vec<DVec2>)
where
    P: DomainPoint,
    S: Source<P>,
    D: Fn(P) -> f64 + Sync,
    I: Fn(P) -> Option<DVec2> + Sync,
{
    let n_first = cfg
        .pdf_checks
        .max(cfg.inverse_checks)
        .max(cfg.jacobian_checks)
        .max(cfg.keep_points as u64)
        .min(cfg.samples);
    let first = src.first(n_first);
    let n_pdf = (cfg.pdf_checks as usize).min(first.len());
    let n_inv = if inverse.is_some() {
        (cfg.inverse_checks as usize).min(first.len())
    } else {
        0
    };
    let inverse_tolerance = cfg.effective_inverse_tolerance();
    let probe = |i: usize, p: P| {
        let mut c = Checks::default();
        // A sample the histogram rejects (not finite, outside the domain) ends the test with
        // that reason; the density and inverse are never asked about it.
        if p.bin_fast(grid) == SLOW && p.bin_exact(grid).is_err() {
            return c;
        }
        if i < n_pdf {
            let v = pdf(p);
            if !(v > 0.0) {
                c.bad_pdf = Some((i, v));
            }
        }
        if let (true, Some(inv)) = (i < n_inv, inverse)
            && let Some(u) = src.input_of(i as u64)
            && let Some(back) = inv(p)
        {
            let err = round_trip_error::<P>(u, back);
            c.max_inverse_error = Some(err);
            if err > inverse_tolerance {
                c.bad_inverse = Some((i, err, u, back));
            }
        }
        c
    };
    let checks = first[..n_pdf.max(n_inv)]
        .par_iter()
        .with_min_len(256)
        .enumerate()
        .map(|(i, &p)| probe(i, p))
        .reduce(Checks::default, Checks::merge);
    let points: Vec<DVec2> = first[..cfg.keep_points.min(first.len())]
        .par_iter()
        .with_min_len(256)
        .map(|p| p.to_param())
        .collect();
    (first, checks, points)
}

/// `|u - inverse(sample(u))|` in the max norm (1D warps read `u.x` only); NaN counts as infinite.
fn round_trip_error<P: DomainPoint>(u: DVec2, back: DVec2) -> f64 {
    let err = if P::KIND == PointKind::Line {
        (back.x - u.x).abs()
    } else {
        (back - u).abs().max_element()
    };
    if err.is_nan() { f64::INFINITY } else { err }
}
