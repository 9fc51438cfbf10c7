//! The measurement of a convergence study: for every sampler, N and replicate, one point set and
//! the error of each integrand's estimate on it. Everything after this works on the errors alone.

use super::sampler::StudySampler;
use crate::estimate::integrand::Integrand;
use crate::study::SpecError;
use rayon::prelude::*;

/// The replicate errors of a study: `errors[s][k][i]` are those of sampler `s`, integrand `k` at
/// `N = ladder[i]`, one per replicate of a range (a shard measures a range; [`Errors::append`]
/// joins consecutive ranges into the errors of the whole study).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Errors {
    /// The ladder, sorted and without repeats.
    pub ladder: Vec<u64>,
    errors: Vec<Vec<Vec<Vec<f64>>>>,
}

impl Errors {
    /// Measure every sampler on every integrand along the spec's ladder.
    pub fn measure(
        spec: &super::Spec,
        samplers: &[StudySampler],
        integrands: &[Integrand],
    ) -> Result<Errors, SpecError> {
        Errors::measure_range(spec, samplers, integrands, 0..spec.replicates)
    }

    /// The errors of the replicates `reps` only: each replicate's point sets and integrand
    /// instances are keyed by its index, so they are the ones the whole study draws.
    pub fn measure_range(
        spec: &super::Spec,
        samplers: &[StudySampler],
        integrands: &[Integrand],
        reps: std::ops::Range<u32>,
    ) -> Result<Errors, SpecError> {
        let mut ladder = spec.n.clone();
        ladder.sort_unstable();
        ladder.dedup();
        let mut errors = Vec::new();
        for (si, s) in samplers.iter().enumerate() {
            let mut per_n = Vec::new();
            for &n in &ladder {
                let seed_n = set_seed(spec, si, s, n);
                per_n.push(errors_at(s, integrands, n, reps.clone(), seed_n)?);
            }
            // Transpose [N][integrand] to [integrand][N].
            errors.push(
                (0..integrands.len())
                    .map(|k| per_n.iter().map(|v| v[k].clone()).collect())
                    .collect(),
            );
        }
        Ok(Errors { ladder, errors })
    }

    /// Append the errors of the next range of replicates (same samplers, integrands, ladder).
    pub fn append(&mut self, next: Errors) -> Result<(), String> {
        let shape = |e: &Errors| -> Vec<usize> {
            e.errors
                .iter()
                .flat_map(|s| s.iter().map(|k| k.len()))
                .collect()
        };
        if next.ladder != self.ladder || shape(&next) != shape(self) {
            return Err("the replicate errors of the shards have different shapes".into());
        }
        for (a, b) in self.errors.iter_mut().zip(next.errors) {
            for (a, b) in a.iter_mut().zip(b) {
                for (a, b) in a.iter_mut().zip(b) {
                    a.extend(b);
                }
            }
        }
        Ok(())
    }

    /// Replicates held (per sampler, integrand and N; `None` when they differ or there are none).
    pub fn replicates(&self) -> Option<usize> {
        let mut lens = self.errors.iter().flatten().flatten().map(Vec::len);
        let first = lens.next()?;
        lens.all(|l| l == first).then_some(first)
    }

    /// The replicate errors of sampler `s` on integrand `k`, per N of the ladder.
    pub fn series(&self, s: usize, k: usize) -> &[Vec<f64>] {
        &self.errors[s][k]
    }

    /// The replicate errors of sampler `s` on integrand `k` at `N = ladder[i]`.
    pub fn at(&self, s: usize, k: usize, i: usize) -> &[f64] {
        &self.errors[s][k][i]
    }
}

/// The seed of sampler `si`'s `N`-point sets (replicate `r` is pixel `(r, 0)` of the set).
pub(super) fn set_seed(spec: &super::Spec, si: usize, s: &StudySampler, n: u64) -> u64 {
    let seed = crate::rng::derive(
        crate::rng::key(spec.seed, "convergence", si as u64),
        crate::rng::hash_str(&s.id),
    );
    crate::rng::derive(seed, n)
}

/// Per integrand, the replicate errors of one sampler at one N. Integrands of equal dimension
/// share one point set per replicate.
fn errors_at(
    s: &StudySampler,
    integrands: &[Integrand],
    n: u64,
    replicates: std::ops::Range<u32>,
    seed: u64,
) -> Result<Vec<Vec<f64>>, SpecError> {
    let mut per_k: Vec<Vec<f64>> = vec![Vec::new(); integrands.len()];
    let mut dims: Vec<usize> = integrands.iter().map(|f| f.dims()).collect();
    dims.sort_unstable();
    dims.dedup();
    for d in dims {
        let idx: Vec<usize> = (0..integrands.len())
            .filter(|&k| integrands[k].dims() == d)
            .collect();
        let group: Vec<Integrand> = idx.iter().map(|&k| integrands[k]).collect();
        let e = errors_for(s, &group, n, replicates.clone(), seed)?;
        for (j, k) in idx.into_iter().enumerate() {
            per_k[k] = e[j].clone();
        }
    }
    Ok(per_k)
}

/// Per (sampler, N, replicate): the error of every integrand (all of one dimension).
fn errors_for(
    s: &StudySampler,
    integrands: &[Integrand],
    n: u64,
    replicates: std::ops::Range<u32>,
    seed: u64,
) -> Result<Vec<Vec<f64>>, SpecError> {
    let dims = integrands.iter().map(|f| f.dims()).max().unwrap_or(2) as u32;
    // Replicates in parallel, each filling its own point set once and scoring every integrand on
    // it; results are collected in replicate order, so they do not depend on the thread count.
    let proto = s.build(n, seed)?;
    let per_rep: Vec<Vec<f64>> = replicates
        .into_par_iter()
        .map_init(
            || (proto.box_clone(), Vec::<f64>::new()),
            |(set, buf), r| {
                buf.resize(n as usize * dims as usize, 0.0);
                set.fill_set(r, dims, buf);
                integrands
                    .iter()
                    .map(|f| {
                        let inst = f.instance(seed, r as u64);
                        let d = dims as usize;
                        let mut sum = 0.0;
                        for p in buf.chunks_exact(d) {
                            sum += inst.eval(p);
                        }
                        sum / n as f64 - inst.integral()
                    })
                    .collect()
            },
        )
        .collect();
    // Transpose to [integrand][replicate].
    Ok((0..integrands.len())
        .map(|k| per_rep.iter().map(|v| v[k]).collect())
        .collect())
}
