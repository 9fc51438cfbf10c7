//! Net quality of each sampler's 2D sets at `n = 2^m`: the t-value of dims 0-1 by counting points
//! in elementary intervals (every replicate of the `[nets]` section), for Sobol also from its
//! generator matrices (the two must agree: a gate), and the exact star discrepancy `D*_n` for
//! `n <= nets.star_max_n`.

use super::result::{NetRow, ProjectionResult};
use super::run::{build, mean_sd};
use super::spec::PointsetsSpec;
use crate::sampler::{PointSet, SamplerKind};
use crate::stats::digital_nets;
use crate::stats::discrepancy::star_discrepancy;
use crate::stats::nets::{self, PairT};
use crate::study::{Error, SpecError};

/// Every size check is done by validation; an error here names what it did not foresee.
fn net_error(what: String) -> Error {
    Error::Spec(SpecError::Invalid(what))
}

/// The t-value of dims `(a, b)` of all points of `ps` (a power of two) by counting.
fn counted_t(ps: &PointSet, a: usize, b: usize, sampler: &str) -> Result<u32, Error> {
    nets::t_value(ps, &[a, b], u64::MAX)
        .map_err(|e| net_error(format!("t-value of {sampler} dims {a}-{b}: {e}")))
}

/// The rows of one sampler: one per `m` of `spec.nets.ms`.
pub(super) fn net_rows(kind: &SamplerKind, spec: &PointsetsSpec) -> Result<Vec<NetRow>, Error> {
    let ns = &spec.nets;
    let id = kind.id();
    let mut rows = Vec::new();
    for &m in &ns.ms {
        let n = 1u64 << m;
        let mut t = Vec::new();
        let mut star = Vec::new();
        for rep in 0..ns.replicates {
            let ps = build(kind, n, 2, spec.seed, rep)?;
            t.push(counted_t(&ps, 0, 1, &id)?);
            if n <= ns.star_max_n {
                star.extend(star_discrepancy(&ps, u64::MAX));
            }
        }
        let t_matrices = match kind {
            SamplerKind::Sobol { .. } => Some(
                digital_nets::sobol_t_value(&[0, 1], m, digital_nets::DEFAULT_MAX_WORK)
                    .map_err(|e| net_error(format!("Sobol matrices, m = {m}: {e}")))?,
            ),
            _ => None,
        };
        rows.push(NetRow {
            sampler: id.clone(),
            m,
            n,
            t,
            t_matrices,
            star_discrepancy: (!star.is_empty()).then(|| mean_sd(&star)),
        });
    }
    Ok(rows)
}

/// The largest t-value over the 2D projections of a projection-study set (`n = 2^m` points),
/// by counting and, for Sobol, from the matrices: `(counted, matrices)`; `(None, None)` when `n`
/// is not a power of two.
pub(super) fn projection_nets(
    kind: &SamplerKind,
    ps: &PointSet,
) -> Result<(Option<PairT>, Option<PairT>), Error> {
    if !ps.n.is_power_of_two() {
        return Ok((None, None));
    }
    let m = ps.n.ilog2();
    let worst = |pairs: Vec<PairT>| pairs.into_iter().max_by_key(|p| (p.t, usize::MAX - p.a));
    let counted = nets::projection_t_values(ps, u64::MAX)
        .map_err(|e| net_error(format!("projection t-values of {}: {e}", kind.id())))?;
    let matrices = match kind {
        SamplerKind::Sobol { .. } => Some(
            digital_nets::sobol_projection_t_values(ps.dims, m)
                .map_err(|e| net_error(format!("Sobol projection matrices: {e}")))?,
        ),
        _ => None,
    };
    Ok((worst(counted), matrices.and_then(worst)))
}

/// Sobol rows and projections whose counted t-values differ from the matrices' (empty when every
/// one agrees): what the gate reports.
pub(super) fn disagreements(rows: &[NetRow], projections: &[ProjectionResult]) -> Vec<String> {
    let mut out = Vec::new();
    for r in rows {
        if let Some(tm) = r.t_matrices
            && let Some((rep, &t)) = r.t.iter().enumerate().find(|(_, t)| **t != tm)
        {
            out.push(format!(
                "{} m={} rep {rep}: counted t = {t}, matrices t = {tm}",
                r.sampler, r.m
            ));
        }
    }
    for p in projections {
        if let (Some(c), Some(mx)) = (p.t_worst, p.t_worst_matrices)
            && c.t != mx.t
        {
            out.push(format!(
                "{} projections: worst counted t = {} (dims {}-{}), matrices t = {} (dims {}-{})",
                p.sampler, c.t, c.a, c.b, mx.t, mx.a, mx.b
            ));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::SobolRandomize;
    use crate::study::pointsets::spec::NetsSpec;

    /// The star discrepancy by its definition: every anchored box `[0, x) x [0, y)` and
    /// `[0, x] x [0, y]` with corners on the coordinates and 1, counted directly.
    fn brute_star(ps: &PointSet) -> f64 {
        let mut xs: Vec<f64> = ps.iter().map(|p| p[0]).chain([1.0]).collect();
        let mut ys: Vec<f64> = ps.iter().map(|p| p[1]).chain([1.0]).collect();
        xs.sort_by(f64::total_cmp);
        ys.sort_by(f64::total_cmp);
        let n = ps.n as f64;
        let mut d = 0.0f64;
        for &x in &xs {
            for &y in &ys {
                let open = ps.iter().filter(|p| p[0] < x && p[1] < y).count() as f64;
                let closed = ps.iter().filter(|p| p[0] <= x && p[1] <= y).count() as f64;
                d = d.max(x * y - open / n).max(closed / n - x * y);
            }
        }
        d
    }

    /// The t-value by its definition: the smallest t such that every box of every shape
    /// `2^-i x 2^-(m - t - i)` holds exactly `2^t` points, boxes enumerated one by one.
    fn brute_t(ps: &PointSet) -> u32 {
        let m = ps.n.ilog2();
        (0..=m)
            .find(|&t| {
                (0..=m - t).all(|i| {
                    let j = m - t - i;
                    (0..1u64 << i).all(|a| {
                        (0..1u64 << j).all(|b| {
                            let (wa, wb) = (0.5f64.powi(i as i32), 0.5f64.powi(j as i32));
                            let inside = ps
                                .iter()
                                .filter(|p| {
                                    p[0] >= a as f64 * wa
                                        && p[0] < (a + 1) as f64 * wa
                                        && p[1] >= b as f64 * wb
                                        && p[1] < (b + 1) as f64 * wb
                                })
                                .count();
                            inside == 1 << t
                        })
                    })
                })
            })
            .unwrap_or(m)
    }

    #[test]
    fn study_rows_match_brute_force_on_small_sets() {
        let spec = PointsetsSpec {
            nets: NetsSpec {
                ms: vec![2, 4, 6],
                star_max_n: 16,
                replicates: 2,
            },
            ..toml::from_str("").unwrap()
        };
        let mut kinds = SamplerKind::catalog();
        kinds.retain(|k| k.validate_n(64).is_ok() && k.validate_n(4).is_ok());
        assert!(kinds.len() >= 10);
        let mut positive = 0;
        for kind in &kinds {
            let rows = net_rows(kind, &spec).unwrap();
            assert_eq!(rows.len(), 3);
            for r in &rows {
                for rep in 0..2 {
                    let ps = build(kind, r.n, 2, spec.seed, rep).unwrap();
                    assert_eq!(r.t[rep as usize], brute_t(&ps), "{} m={}", r.sampler, r.m);
                    positive += (r.t[rep as usize] > 0) as u32;
                }
                match r.star_discrepancy {
                    Some(s) => {
                        let v: Vec<f64> = (0..2)
                            .map(|rep| brute_star(&build(kind, r.n, 2, spec.seed, rep).unwrap()))
                            .collect();
                        let want = mean_sd(&v);
                        assert!(
                            (s.mean - want.mean).abs() < 1e-12,
                            "{} m={}",
                            r.sampler,
                            r.m
                        );
                        assert!((s.sd - want.sd).abs() < 1e-12);
                    }
                    None => assert!(r.n > 16),
                }
                assert_eq!(
                    r.t_matrices.is_some(),
                    matches!(kind, SamplerKind::Sobol { .. })
                );
            }
        }
        // Independent points and plain grids are not nets: t > 0 occurs.
        assert!(positive > 0);
    }

    #[test]
    fn the_gate_names_a_disagreement() {
        let row = |t: Vec<u32>| NetRow {
            sampler: "sobol-owen".into(),
            m: 4,
            n: 16,
            t,
            t_matrices: Some(0),
            star_discrepancy: None,
        };
        assert!(disagreements(&[row(vec![0, 0])], &[]).is_empty());
        let d = disagreements(&[row(vec![0, 2])], &[]);
        assert_eq!(d.len(), 1);
        assert!(
            d[0].contains("rep 1: counted t = 2, matrices t = 0"),
            "{d:?}"
        );
        let kind = SamplerKind::Sobol {
            randomize: SobolRandomize::Owen,
        };
        let ps = build(&kind, 256, 6, 1, 0).unwrap();
        let (c, m) = projection_nets(&kind, &ps).unwrap();
        assert_eq!(c.map(|p| p.t), m.map(|p| p.t));
        assert!(c.unwrap().t > 0);
    }
}
