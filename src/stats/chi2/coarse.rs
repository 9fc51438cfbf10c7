//! The coarse resolution of the resolution rule's two-resolution test.
//!
//! Under [`super::Cells::EqualProbability`] a test has a fine grid (about 101 x 50 cells of equal
//! probability along each axis on the sphere) and a coarse one: the fine cells merged into about
//! [`COARSE_CELLS`] groups of equal probability along each axis. Pearson's statistic on the fine
//! grid sees a local error; spread over thousands of degrees of freedom it misses a smooth one
//! (a lobe a fraction of a percent too wide, an area skew over a whole triangle), whose
//! noncentrality the coarse grid collects into a few dozen. The coarse cuts are a subset of the
//! fine ones, so its counts are sums of the fine counts and its expected counts sums of the
//! fine cells' exact integrals: no second binning, no second cubature, and shards' counts merge
//! the same way. The grouping uses only the expected counts (the claimed density and the
//! support), never the samples.
//!
//! The two statistics are dependent (the same samples), so the test combines them by
//! Bonferroni: `p = min(1, 2 min(p_fine, p_coarse))`, at most alpha under the null hypothesis
//! whatever the dependence.

use crate::stats::domain::nearest_quantile_boundaries;

/// Groups of equal probability per axis of the coarse grid (a line gets this many cells, a plane
/// or the sphere this many squared).
pub const COARSE_CELLS: u32 = 8;

/// The fine histogram merged into coarse groups.
pub(super) struct Coarse {
    /// Groups along x (phi).
    pub(super) nx: u32,
    /// Groups along y (z).
    pub(super) ny: u32,
    /// Observed counts per group, row-major.
    pub(super) observed: Vec<u64>,
    /// Expected counts per group, row-major.
    pub(super) expected: Vec<f64>,
}

/// Merge the fine `nx x ny` histogram (row-major) into about `k` groups of equal expected count
/// along each axis; an axis of one cell stays one group.
pub(super) fn merge(nx: u32, ny: u32, observed: &[u64], expected: &[f64], k: u32) -> Coarse {
    let (nxu, nyu) = (nx as usize, ny as usize);
    let mut mx = vec![0.0; nxu];
    let mut my = vec![0.0; nyu];
    for (i, &e) in expected.iter().enumerate() {
        mx[i % nxu] += e;
        my[i / nxu] += e;
    }
    let (gx, cx) = groups(&mx, k);
    let (gy, cy) = groups(&my, k);
    let cells = (cx * cy) as usize;
    let (mut o, mut e) = (vec![0u64; cells], vec![0.0; cells]);
    for (i, (&ob, &ex)) in observed.iter().zip(expected).enumerate() {
        let g = (gy[i / nxu] * cx + gx[i % nxu]) as usize;
        o[g] += ob;
        e[g] += ex;
    }
    Coarse {
        nx: cx,
        ny: cy,
        observed: o,
        expected: e,
    }
}

/// The group of each fine cell of one axis whose marginal masses are `m`, and the number of
/// groups: cuts at the fine boundaries nearest the quantiles `j/k` of the cumulative mass
/// (quantiles that meet on one boundary merge, so there may be fewer than `k` groups).
fn groups(m: &[f64], k: u32) -> (Vec<u32>, u32) {
    let mut cuts: Vec<usize> = nearest_quantile_boundaries(m, k)
        .into_iter()
        .filter(|&b| b > 0 && b < m.len())
        .collect();
    cuts.dedup();
    let mut group = Vec::with_capacity(m.len());
    let mut g = 0u32;
    for i in 0..m.len() {
        if cuts.get(g as usize) == Some(&i) {
            g += 1;
        }
        group.push(g);
    }
    (group, cuts.len() as u32 + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_hold_equal_mass_and_counts_add_up() {
        // 16 x 2 cells, mass 1 each: 4 groups of 4 columns, 2 rows stay 2.
        let expected = vec![1.0; 32];
        let observed: Vec<u64> = (0..32).collect();
        let c = merge(16, 2, &observed, &expected, 4);
        assert_eq!((c.nx, c.ny), (4, 2));
        assert_eq!(c.expected, vec![4.0; 8]);
        // Row 0, columns 0..4: 0 + 1 + 2 + 3.
        assert_eq!(c.observed[0], 6);
        assert_eq!(c.observed.iter().sum::<u64>(), observed.iter().sum::<u64>());
    }

    #[test]
    fn empty_ends_join_their_neighbours_and_one_cell_stays_one() {
        let (g, n) = groups(&[0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 0.0], 2);
        assert_eq!(n, 2);
        assert_eq!(g, vec![0, 0, 0, 0, 1, 1, 1]);
        assert_eq!(groups(&[3.0], 8), (vec![0], 1));
        // One cell holding most of the mass: quantiles merge.
        let (_, n) = groups(&[0.01, 10.0, 0.01], 8);
        assert!(n <= 3, "{n}");
    }
}
