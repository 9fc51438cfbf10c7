//! The pointwise Jacobian check: a one-to-one map `T` of the unit square (a warp that declares an
//! inverse) has density `1 / |det DT(u)|` at `T(u)`, so the claimed density must satisfy
//! `pdf(T(u)) |det DT(u)| = 1` at every `u` (change of variables; pbrt-v4 section 2.4.1). Here
//! `|det DT|` is the area element of the output measure: `|dT/du1|` on the line,
//! `|dT/du1 x dT/du2|` in the plane (the determinant) and on the sphere (solid angle).
//!
//! It needs no histogram, so it sees a local error of the density at a few thousand points, where
//! the statistic would need ~10^8 samples, and it names the first `u` where it fails.
//!
//! Derivatives by finite differences with step `h = min(h_max, 10^-3 d)` per axis, `d` the
//! distance of `u` to the square's edge along that axis (so a square-root singularity at the edge
//! is resolved), `h_max = 10^-6` for f64 code (truncation ~h^2, rounding ~eps / h = 2e-10) and
//! `10^-3` for f32 code (rounding ~1.2e-7 / h). Piecewise maps (the concentric map's octants) have
//! kinks where a central difference straddles two pieces, so the check tries the central and both
//! one-sided differences on each axis: a correct map meets the tolerance with at least one of them
//! unless `u` lies within `h` of two kinks at once. Each estimate is repeated at step `4h`, and
//! the tolerance widened by 4 times the change: a map that loses digits (the spherical triangle's
//! near `u1 = 0`, where it degenerates) has noisy differences, and the change shows how noisy.

use super::config::{Config, Precision};
use super::source::Source;
use crate::stats::domain::{DomainPoint, Grid, SLOW};
use crate::support::PointKind;
use glam::DVec2;

/// The first failing point: sample index, its uniform input, and `pdf * |det DT|` there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct JacobianFault {
    pub(super) index: usize,
    pub(super) u: DVec2,
    pub(super) value: f64,
}

/// What the check found: the largest `|pdf |det DT| - 1|` over the checked points (`None` when
/// nothing was checked) and the first point beyond the tolerance.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct JacobianFinding {
    pub(super) max_error: Option<f64>,
    pub(super) fault: Option<JacobianFault>,
}

/// Largest allowed `|pdf |det DT| - 1|` (f64, f32).
fn tolerance(p: Precision) -> (f64, f64) {
    match p {
        Precision::F64 => (1e-4, 1e-6),
        Precision::F32 => (1e-2, 1e-3),
    }
}

/// Step along one axis at coordinate `x` in [0, 1], or `None` when `x` is too close to an edge.
fn step(x: f64, h_max: f64) -> Option<f64> {
    let d = x.min(1.0 - x);
    (d > 1e-9).then(|| h_max.min(1e-3 * d))
}

/// Check the first `cfg.jacobian_checks` samples of `first` (their inputs from `src`, the map at
/// shifted inputs from [`Source::map_at`], the density from `pdf`); samples the histogram
/// rejects or whose density is not positive are left to the other checks.
pub(super) fn check_jacobian<P, S, D>(
    src: &S,
    grid: &Grid,
    first: &[P],
    pdf: &D,
    cfg: &Config,
) -> JacobianFinding
where
    P: DomainPoint,
    S: Source<P>,
    D: Fn(P) -> f64 + Sync,
{
    let (tol, h_max) = tolerance(cfg.precision);
    let line = P::KIND == PointKind::Line;
    let n = (cfg.jacobian_checks as usize).min(first.len());
    // (index, u, h1, h2, pdf) of the points to check.
    let mut todo = Vec::new();
    for (i, &p) in first[..n].iter().enumerate() {
        if p.bin_fast(grid) == SLOW && p.bin_exact(grid).is_err() {
            continue;
        }
        let Some(u) = src.input_of(i as u64) else {
            return JacobianFinding::default();
        };
        let (Some(h1), Some(h2)) = (
            step(u.x, h_max),
            if line { Some(0.0) } else { step(u.y, h_max) },
        ) else {
            continue;
        };
        let v = pdf(p);
        if v > 0.0 && v.is_finite() {
            todo.push((i, u, h1, h2, v));
        }
    }
    // Each point's map at u +- h and u +- 4h along each axis.
    let inputs: Vec<DVec2> = todo
        .iter()
        .flat_map(|&(_, u, h1, h2, _)| {
            let (e1, e2) = (DVec2::new(h1, 0.0), DVec2::new(0.0, h2));
            [
                u + e1,
                u - e1,
                u + e2,
                u - e2,
                u + 4.0 * e1,
                u - 4.0 * e1,
                u + 4.0 * e2,
                u - 4.0 * e2,
            ]
        })
        .collect();
    let Some(shifted) = src.map_at(&inputs) else {
        return JacobianFinding::default();
    };
    let mut found = JacobianFinding::default();
    for (&(i, u, h1, h2, v), t) in todo.iter().zip(shifted.chunks_exact(8)) {
        let t0 = first[i].embed();
        let t: [glam::DVec3; 8] = std::array::from_fn(|k| t[k].embed());
        // Central, forward and backward differences at step h (k = 0) and 4h (k = 1).
        let diffs = |k: usize, axis: usize, h: f64| {
            let (p, m, h) = (
                t[4 * k + 2 * axis],
                t[4 * k + 2 * axis + 1],
                h * [1.0, 4.0][k],
            );
            [(p - m) / (2.0 * h), (p - t0) / h, (t0 - m) / h]
        };
        let area = |a: glam::DVec3, b: glam::DVec3| {
            if line {
                a.length()
            } else {
                a.cross(b).length()
            }
        };
        let (d1, d2) = (diffs(0, 0, h1), diffs(0, 1, h2));
        let (c1, c2) = (diffs(1, 0, h1), diffs(1, 1, h2));
        let mut err = f64::INFINITY;
        let mut value = f64::NAN;
        let mut fails = true;
        for a in 0..3 {
            for b in if line { 0..1 } else { 0..3 } {
                let j = v * area(d1[a], d2[b]);
                // How far the estimate moves between the two steps: its own error bar (truncation
                // grows with the step, the map's rounding noise shrinks with it), so a map that
                // cancels digits near an edge of the square is not blamed for its differences.
                let spread = (j - v * area(c1[a], c2[b])).abs();
                let e = (j - 1.0).abs();
                if e < err {
                    (err, value) = (e, j);
                }
                fails &= !(e <= tol + 4.0 * spread);
            }
        }
        if !err.is_finite() {
            continue;
        }
        found.max_error = Some(found.max_error.map_or(err, |m: f64| m.max(err)));
        if fails && found.fault.is_none() {
            found.fault = Some(JacobianFault { index: i, u, value });
        }
    }
    found
}

#[cfg(test)]
mod tests {
    use crate::stats::chi2::{Config, MapSource, run};
    use crate::stats::domain::Domain;
    use crate::support::Support;
    use glam::DVec2;
    use std::f64::consts::{PI, TAU};

    /// The polar map of the unit disk, `(sqrt(u1) cos 2 pi u2, sqrt(u1) sin 2 pi u2)`, density
    /// `1 / pi`, with `scale` applied to the claimed density in the sector `0 <= phi < pi / 4` and
    /// `2 - scale` in the next one (so the claimed density still integrates to 1).
    fn disk_test(scale: f64, samples: u64) -> crate::stats::chi2::Outcome {
        let map = |u: DVec2| {
            let (s, c) = (TAU * u.y).sin_cos();
            u.x.sqrt() * DVec2::new(c, s)
        };
        let pdf = move |p: DVec2| {
            let phi = p.y.atan2(p.x);
            let inside = p.length_squared() <= 1.0;
            if !inside {
                0.0
            } else if (0.0..PI / 4.0).contains(&phi) {
                scale / PI
            } else if (PI / 4.0..PI / 2.0).contains(&phi) {
                (2.0 - scale) / PI
            } else {
                1.0 / PI
            }
        };
        let inverse = |p: DVec2| {
            let phi = p.y.atan2(p.x);
            Some(DVec2::new(
                p.length_squared(),
                if phi < 0.0 { phi + TAU } else { phi } / TAU,
            ))
        };
        let cfg = Config {
            samples,
            ..Config::default()
        };
        let domain = Domain::Plane {
            min: DVec2::splat(-1.0),
            max: DVec2::splat(1.0),
        };
        run(
            "polar disk",
            domain,
            &Support::unit_disk(),
            &MapSource::new(1, map),
            pdf,
            Some(inverse),
            &cfg,
        )
        .unwrap()
    }

    /// A correct map passes with a small error; a density 2 % off in two octants (up in one, down in
    /// the next, so its integral stays 1) is caught by the
    /// Jacobian check (deterministic: the first samples' inputs are fixed by the seed, and with
    /// 2048 checked points ~256 land in the octant), at a sample size where the statistic alone
    /// has little power (at 10^4 samples an octant holds ~1250, whose count a 2 % error moves by
    /// 25, under one standard deviation).
    #[test]
    fn a_local_density_error_is_found_pointwise() {
        let good = disk_test(1.0, 10_000);
        assert!(good.accepted, "{}", good.reason);
        let e = good.max_jacobian_error.unwrap();
        assert!(e < 1e-6, "{e}");
        let bad = disk_test(1.02, 10_000);
        assert!(!bad.accepted);
        let r = &bad.reason;
        assert!(
            r.starts_with("pdf(T(u)) |det DT(u)| = 1.0200")
                || r.starts_with("pdf(T(u)) |det DT(u)| = 0.9800"),
            "{r}"
        );
    }
}
