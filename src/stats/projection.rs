//! 2D projections of d-dimensional point sets: the discrepancy of every pair of dimensions and the
//! worst pair, which exposes correlated dimensions (e.g. high Halton bases, PBRT 4th ed. §8.6.2).

use super::discrepancy::{Method, discrepancy_seq};
use crate::sampler::PointSet;
use rayon::prelude::*;
use serde::Serialize;

/// The discrepancy of one 2D projection.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PairDiscrepancy {
    /// First dimension.
    pub a: usize,
    /// Second dimension (`a < b`).
    pub b: usize,
    /// Discrepancy of the projection (convention of [`Method`]).
    pub value: f64,
}

/// The discrepancy of every projection `(a, b)`, `a < b`, in lexicographic order (parallel over
/// pairs, each pair computed sequentially: bit-identical for any thread count). `O(d^2 n^2)`.
pub fn pairwise(ps: &PointSet, m: Method) -> Vec<PairDiscrepancy> {
    let d = ps.dims;
    let pairs: Vec<(usize, usize)> = (0..d)
        .flat_map(|a| (a + 1..d).map(move |b| (a, b)))
        .collect();
    pairs
        .par_iter()
        .map(|&(a, b)| PairDiscrepancy {
            a,
            b,
            value: discrepancy_seq(&ps.project2(a, b), m),
        })
        .collect()
}

/// The pair with the largest discrepancy (first one on ties); `None` for fewer than 2 dimensions.
pub fn worst(pairs: &[PairDiscrepancy]) -> Option<PairDiscrepancy> {
    pairs.iter().copied().fold(None, |best, p| match best {
        Some(b) if b.value >= p.value => Some(b),
        _ => Some(p),
    })
}
