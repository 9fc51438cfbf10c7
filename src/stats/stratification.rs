//! Exact stratification checks: count points in every box of a partition and compare with the count
//! a construction guarantees.
//!
//! - **Elementary intervals** in base 2 (Niederreiter 1992, §4.1): for `m >= 0` and every split
//!   `m = i + j`, the boxes `[a 2^-i, (a+1) 2^-i) x [c 2^-j, (c+1) 2^-j)` of area `2^-m`. The first
//!   `2^m` points of a (0, 2)-sequence in base 2 (Sobol dimensions 0 and 1, scrambled or not) put
//!   exactly one point in each; a `(t, m, 2)`-net puts `2^t` in each box of area `2^(t-m)`.
//! - **Halton boxes**: the first `2^i 3^j` points of Halton(2, 3) put one point in each
//!   `2^-i x 3^-j` box (Chinese remainder theorem).
//! - **Strata**: one point per cell of an `nx x ny` grid (jittered sampling).
//! - **Latin**: one point per interval `[k/n, (k+1)/n)` in each dimension (Latin hypercube).
//!
//! Points are binned as `floor(x * cells)` in `f64`, the way a user bins them.

use crate::sampler::PointSet;
use serde::Serialize;

/// The outcome of one box-count check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BoxCheck {
    /// What was checked, e.g. `"2^3 x 2^5 boxes, first 256 points"`.
    pub check: String,
    /// Number of boxes.
    pub boxes: u64,
    /// Points counted.
    pub points: u64,
    /// The count every box must have.
    pub expected: u64,
    /// Smallest count over the boxes.
    pub min: u64,
    /// Largest count.
    pub max: u64,
    /// `min == max == expected`.
    pub pass: bool,
}

#[inline]
fn bin(x: f64, cells: u64) -> u64 {
    ((x * cells as f64).floor().max(0.0) as u64).min(cells - 1)
}

/// Count the first `points` points of dimensions `(a, b)` in an `nx x ny` grid; every cell must hold
/// `expected`.
pub fn grid_counts(
    ps: &PointSet,
    a: usize,
    b: usize,
    nx: u64,
    ny: u64,
    points: usize,
    check: String,
) -> BoxCheck {
    let points = points.min(ps.n);
    let mut counts = vec![0u64; (nx * ny) as usize];
    for p in ps.iter().take(points) {
        counts[(bin(p[b], ny) * nx + bin(p[a], nx)) as usize] += 1;
    }
    let expected = points as u64 / (nx * ny);
    let (min, max) = (
        *counts.iter().min().unwrap_or(&0),
        *counts.iter().max().unwrap_or(&0),
    );
    BoxCheck {
        check,
        boxes: nx * ny,
        points: points as u64,
        expected,
        min,
        max,
        pass: min == expected && max == expected && expected * nx * ny == points as u64,
    }
}

/// Elementary intervals of area `2^-m` in base 2 for the first `2^m` points of dimensions `(a, b)`:
/// one check per split `m = i + j`.
pub fn elementary_intervals(ps: &PointSet, a: usize, b: usize, m: u32) -> Vec<BoxCheck> {
    (0..=m)
        .map(|i| {
            let j = m - i;
            grid_counts(
                ps,
                a,
                b,
                1 << i,
                1 << j,
                1 << m,
                format!("2^-{i} x 2^-{j} boxes, first 2^{m} points"),
            )
        })
        .collect()
}

/// The quality parameter `t` of the first `2^m` points of dimensions `(a, b)` as a `(t, m, 2)`-net in
/// base 2: the smallest `t` such that every elementary interval of area `2^(t-m)` holds exactly
/// `2^t` points. `None` if fewer than `2^m` points.
pub fn net_t(ps: &PointSet, a: usize, b: usize, m: u32) -> Option<u32> {
    if ps.n < 1 << m {
        return None;
    }
    (0..=m).find(|&t| {
        (0..=m - t).all(|i| {
            let j = m - t - i;
            grid_counts(ps, a, b, 1 << i, 1 << j, 1 << m, String::new()).pass
        })
    })
}

/// Halton(2, 3) boxes: the first `2^i 3^j` points of dimensions `(a, b)` in the `2^i x 3^j` grid.
pub fn halton_boxes(ps: &PointSet, a: usize, b: usize, i: u32, j: u32) -> BoxCheck {
    let (nx, ny) = (1u64 << i, 3u64.pow(j));
    grid_counts(
        ps,
        a,
        b,
        nx,
        ny,
        (nx * ny) as usize,
        format!("2^-{i} x 3^-{j} boxes, first {} points", nx * ny),
    )
}

/// Jittered strata: one point per cell of the `nx x ny` grid for dimensions `(a, b)`, all points.
pub fn strata(ps: &PointSet, a: usize, b: usize, nx: u64, ny: u64) -> BoxCheck {
    grid_counts(ps, a, b, nx, ny, ps.n, format!("{nx} x {ny} strata"))
}

/// Latin property of dimension `k`: one point per interval `[l/n, (l+1)/n)`.
pub fn latin(ps: &PointSet, k: usize) -> BoxCheck {
    let n = ps.n as u64;
    let mut counts = vec![0u64; ps.n];
    for p in ps.iter() {
        counts[bin(p[k], n) as usize] += 1;
    }
    let (min, max) = (
        *counts.iter().min().unwrap_or(&0),
        *counts.iter().max().unwrap_or(&0),
    );
    BoxCheck {
        check: format!("dimension {k}: {n} intervals"),
        boxes: n,
        points: n,
        expected: 1,
        min,
        max,
        pass: min == 1 && max == 1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bad_set_fails_and_a_good_one_passes() {
        // The first 4 Sobol points form a (0,2,2)-net; the 2x2 grid centres only a (1,2,2)-net;
        // four points in one corner a (2,2,2)-net.
        let sobol = PointSet::new(2, vec![0.0, 0.0, 0.5, 0.5, 0.25, 0.75, 0.75, 0.25]);
        assert!(elementary_intervals(&sobol, 0, 1, 2).iter().all(|c| c.pass));
        assert_eq!(net_t(&sobol, 0, 1, 2), Some(0));
        let good = PointSet::new(2, vec![0.25, 0.25, 0.75, 0.25, 0.25, 0.75, 0.75, 0.75]);
        assert!(
            !elementary_intervals(&good, 0, 1, 2).iter().all(|c| c.pass),
            "grid fails the 4x1 split"
        );
        assert_eq!(net_t(&good, 0, 1, 2), Some(1));
        let bad = PointSet::new(2, vec![0.1, 0.1, 0.2, 0.1, 0.1, 0.2, 0.2, 0.2]);
        assert_eq!(net_t(&bad, 0, 1, 2), Some(2));
        assert!(!strata(&bad, 0, 1, 2, 2).pass);
        assert!(latin(&PointSet::new(1, vec![0.1, 0.6]), 0).pass);
        assert!(!latin(&PointSet::new(1, vec![0.1, 0.2]), 0).pass);
    }
}
