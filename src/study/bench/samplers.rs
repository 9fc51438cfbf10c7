//! The sampler parts: values generated per second by every sampler (streaming, and into one
//! buffer), discrepancy timings, and `mcverify bench points` (both, against fixed targets).

use super::harness::{Repeat, measure};
use super::result::{DiscrepancyTime, SamplerRate};
use crate::sampler::{Sampler, SamplerError, SamplerKind, points};
use crate::stats::discrepancy::{Method, discrepancy};
use glam::UVec2;
use rayon::prelude::*;
use serde::Serialize;

/// Generation rates of every sampler of [`SamplerKind::catalog`] but `grid`, and ZSobol, at each of `dims`
/// (dimension counts a sampler does not support are skipped), `values` values per run.
/// Stratified and CMJ sets are rounded down to a square number of points, and sets above a
/// sampler's point limit are cut to it.
pub fn sampler_rates(
    values: u64,
    dims: &[u64],
    rep: Repeat,
    materialised: bool,
    progress: &mut dyn FnMut(&SamplerRate),
) -> Result<Vec<SamplerRate>, SamplerError> {
    let mut kinds = SamplerKind::catalog();
    kinds.retain(|k| !matches!(k, SamplerKind::Grid { .. }));
    // ZSobol is a renderer's sampler (not in the catalog); its rate is measured here too.
    kinds.push(SamplerKind::ZSobol);
    let mut rows = Vec::new();
    for kind in &kinds {
        for &d in dims {
            if kind.validate_dims(d).is_err() {
                continue;
            }
            // A sampler with a point limit (PMJ02's base sets) runs at its limit: the row's
            // `values` says how many were generated.
            let mut n = (values / d).max(1).min(kind.max_points().0);
            if matches!(
                kind,
                SamplerKind::Stratified { .. } | SamplerKind::Cmj { .. }
            ) {
                let s = n.isqrt();
                n = s * s;
            }
            let sampler = kind.build(n, 1)?;
            let chunk = points::CHUNK_POINTS * d as usize;
            let chunks = (n as usize * d as usize).div_ceil(chunk);
            // Streaming: each task fills a reused chunk buffer and consumes it (a sum), as an
            // integration study does; this measures generation, not the memory bus.
            let (streaming, _) = measure(rep, |_| {
                let sums: Vec<f64> = (0..chunks)
                    .into_par_iter()
                    .map_init(
                        || (sampler.clone(), vec![0.0; chunk]),
                        |(s, buf), c| {
                            let first = c * points::CHUNK_POINTS;
                            let len = ((n as usize - first).min(points::CHUNK_POINTS)) * d as usize;
                            s.fill(UVec2::ZERO, first as u64, d as u32, &mut buf[..len]);
                            buf[..len].iter().sum::<f64>()
                        },
                    )
                    .collect();
                Ok::<_, SamplerError>(sums)
            })?;
            // Materialised: the whole set written to one buffer (adds the memory bus).
            let mem = if materialised {
                let mut out = vec![0.0; (n * d) as usize];
                let (t, _) = measure(rep, |_| {
                    out.par_chunks_mut(chunk).enumerate().for_each_init(
                        || sampler.clone(),
                        |s, (c, o)| {
                            s.fill(UVec2::ZERO, (c * points::CHUNK_POINTS) as u64, d as u32, o)
                        },
                    );
                    Ok::<_, SamplerError>(())
                })?;
                std::hint::black_box(&out);
                Some(t)
            } else {
                None
            };
            let v = (n * d) as f64;
            let row = SamplerRate {
                sampler: kind.id(),
                dims: d,
                values: n * d,
                values_per_second: v / streaming.best,
                streaming,
                materialised_values_per_second: mem.as_ref().map(|t| v / t.best),
                materialised: mem,
            };
            progress(&row);
            rows.push(row);
        }
    }
    Ok(rows)
}

/// Discrepancy timings (L2-star and centred) of independent points at a few (n, d): the cost of
/// the O(n^2 d) point-set analysis.
pub fn discrepancy_times(
    sizes: &[(u64, u64)],
    repeats: u32,
) -> Result<Vec<DiscrepancyTime>, SamplerError> {
    let mut out = Vec::new();
    for &(n, d) in sizes {
        let ps = points::points(&SamplerKind::Independent, n, d, 3, 0)?;
        for m in [Method::L2Star, Method::Centered] {
            let reps = if n > 8192 { 1 } else { repeats };
            let (time, _) = measure(Repeat::times(reps), |_| {
                Ok::<_, SamplerError>(discrepancy(&ps, m))
            })?;
            out.push(DiscrepancyTime {
                n,
                dims: d,
                method: m.name().into(),
                time,
            });
        }
    }
    Ok(out)
}

/// The (points, dimensions) of `mcverify bench points`' discrepancy timings.
pub const DISCREPANCY_SIZES: &[(u64, u64)] = &[(1024, 2), (4096, 2), (16384, 2), (4096, 8)];

/// Samplers that must generate at least [`MIN_VALUES_PER_SECOND`] 2D values per second.
pub const FAST_SAMPLERS: &[&str] = &["independent", "halton-permute", "sobol-owen"];

/// The generation target of [`FAST_SAMPLERS`] in 2D.
pub const MIN_VALUES_PER_SECOND: f64 = 1e8;

/// The time target of the L2-star discrepancy of 4096 2D points, in seconds.
pub const MAX_L2_STAR_4096_SECONDS: f64 = 0.05;

/// What `mcverify bench points` measured (its `--json` file).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointsBench {
    /// Rayon worker threads.
    pub threads: usize,
    /// Generation rates ([`sampler_rates`], materialised too).
    pub generation: Vec<SamplerRate>,
    /// Discrepancy timings at [`DISCREPANCY_SIZES`].
    pub discrepancy: Vec<DiscrepancyTime>,
}

/// Generation rates at `values` values per run over `dims` (best of `repeats`, each row handed
/// to `progress` as it is measured), then the discrepancy timings.
pub fn points_bench(
    values: u64,
    dims: &[u64],
    repeats: u32,
    progress: &mut dyn FnMut(&SamplerRate),
) -> Result<PointsBench, SamplerError> {
    let generation = sampler_rates(values, dims, Repeat::times(repeats), true, progress)?;
    let discrepancy = discrepancy_times(DISCREPANCY_SIZES, repeats)?;
    Ok(PointsBench {
        threads: rayon::current_num_threads(),
        generation,
        discrepancy,
    })
}

impl PointsBench {
    fn l2_star(&self, n: u64) -> Option<&DiscrepancyTime> {
        self.discrepancy
            .iter()
            .find(|r| r.n == n && r.dims == 2 && r.method == Method::L2Star.name())
    }

    /// The 2D point counts whose L2-star discrepancy takes `seconds` each, extrapolated as n^2
    /// (O(n^2 d)) from the largest 2D measurement; `None` without it.
    pub fn l2_star_points_in(&self, seconds: &[f64]) -> Option<Vec<f64>> {
        let r = self.l2_star(16384)?;
        Some(
            seconds
                .iter()
                .map(|s| (s / r.time.best).sqrt() * r.n as f64)
                .collect(),
        )
    }

    /// The targets missed, one line each (empty: all met).
    pub fn missed_targets(&self) -> Vec<String> {
        let mut failed = Vec::new();
        for id in FAST_SAMPLERS {
            if let Some(r) = self
                .generation
                .iter()
                .find(|r| r.sampler == *id && r.dims == 2)
                && r.values_per_second < MIN_VALUES_PER_SECOND
            {
                failed.push(format!("{id}: {:.3e} values/s < 1e8", r.values_per_second));
            }
        }
        if let Some(r) = self.l2_star(4096)
            && r.time.best >= MAX_L2_STAR_4096_SECONDS
        {
            failed.push(format!(
                "L2-star 4096x2: {:.1} ms >= 50 ms",
                r.time.best * 1e3
            ));
        }
        failed
    }
}
