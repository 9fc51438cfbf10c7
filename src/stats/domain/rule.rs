//! The resolution rule: where a test's cells lie, from the claimed density and the declared
//! support alone (never from the samples), the same for registered warps and users' code.
//!
//! Along each axis of the parameter rectangle separately:
//! 1. the box: the support's area on [`BOX_STEPS`] equal strips of the whole extent; the box
//!    runs from the first strip with area to the last (so a small cap or spherical triangle gets
//!    the cells, not the empty rest of the sphere); what lies outside it becomes one cell of
//!    probability 0 on each side, where any sample is a stray;
//! 2. the lattice: the density's marginal and the support's area on
//!    `min(STEPS_PER_CELL n, MAX_LATTICE)` equal strips of the box;
//! 3. the cells: runs of lattice steps ending at the steps nearest the quantiles `k/n` of the
//!    marginal (k = 1..n-1), and at both ends of every run of steps with no area: cells of equal
//!    probability under each marginal (as Mann and Wald 1942 proposed for one dimension), to
//!    within a lattice step. Quantiles that meet on one step merge, so an axis may have fewer
//!    than `n` cells.
//!
//! The box and the empty runs come from the support's area (the integral of 1 over the declared
//! pieces, exact), not from the density's marginal: where a density is positive only in a thin
//! band of a long strip, the marginal's cubature can read 0 there, and a cell cut from that 0
//! would hold probability the density does have. The density only places the quantiles.
//!
//! The cells are the product of the two axes', so a cell's probability is not the product of its
//! row's and column's unless the density factorises; equal marginals still spread the expected
//! counts far more evenly than equal areas do (an isotropic lobe's z rows, a narrow cone's whole
//! cap in one row of an equal-area grid). The marginals are cell integrals of the same cubature
//! that gives the expected counts ([`super::cell_integrals`]), so the rule sees the density's mass
//! wherever the expected counts do.
//!
//! Under `chi2::Cells::EqualProbability` the test adds a second, coarse resolution merged from
//! this grid (`chi2::coarse`), since one fine grid dilutes an error spread over many cells.

use super::axis::Axis;
use super::{CellIntegrals, DensityFault, Domain, DomainError, Grid, cell_integrals};
use crate::support::Support;

/// Cell integrals of the claimed density over any grid, restricted to its support: for Rust code
/// [`super::cell_integrals`] itself, for foreign code the same with batched density calls.
pub type Integrate<'a> =
    dyn FnMut(&Grid) -> Result<Result<CellIntegrals, DensityFault>, DomainError> + 'a;

/// Strips of the whole extent on which the support's area finds the box.
pub const BOX_STEPS: u32 = 1024;
/// Lattice steps per requested cell.
pub const STEPS_PER_CELL: u32 = 32;
/// Most lattice steps of one axis.
pub const MAX_LATTICE: u32 = 8192;
/// Relative cubature tolerance of the marginals: cells need their edges to a fraction of a
/// lattice step, not the expected counts' accuracy (which the test's own cell integrals keep).
pub const RULE_TOLERANCE: f64 = 1e-3;
/// Absolute cubature tolerance of the marginals, as a share of the whole mass per strip (the
/// density's total is about 1): a strip of the tails needs no more digits than the peak's.
pub const RULE_ABS: f64 = 1e-7;

impl Grid {
    /// The grid of the resolution rule (see the module docs): about `res = [nx, ny]` cells of
    /// equal probability along each axis under the density `integrate` integrates over
    /// `support`, at relative cubature tolerance `rel` or `RULE_TOLERANCE` (1e-3), whichever is
    /// looser. Falls back to [`Grid::new`]'s equal cells when the support or the density has no
    /// mass or the density faults (NaN, negative, infinite), so that the test's own cell
    /// integrals report that.
    pub fn equal_probability(
        domain: Domain,
        support: &Support,
        res: [u32; 2],
        rel: f64,
        integrate: &mut Integrate,
    ) -> Result<Grid, DomainError> {
        let (nx, ny) = Grid::checked_resolution(domain, res)?;
        let (lo, hi) = Grid::domain_extent(domain)?;
        let uniform = Grid::new(domain, res)?;
        let sides = [(lo.x, hi.x), (lo.y, hi.y)];
        let mut area = |g: &Grid| cell_integrals(g, support, |_| 1.0);
        let Some(ax) = rule_axis(domain, 0, sides, nx, rel, &mut area, integrate)? else {
            return Ok(uniform);
        };
        let ay = match domain {
            Domain::Line { .. } => Axis::uniform(lo.y, hi.y, 1),
            _ => match rule_axis(domain, 1, sides, ny, rel, &mut area, integrate)? {
                Some(a) => a,
                None => return Ok(uniform),
            },
        };
        if ax.cells() > 4096 || ay.cells() > 4096 {
            return Ok(uniform);
        }
        Ok(Grid::from_axes(domain, ax, ay))
    }
}

/// The rule's cells along axis `along` (0: x or phi, 1: y or z), or None when the support or the
/// marginal has no mass or the density faults. `area` integrates 1 over the support.
fn rule_axis(
    domain: Domain,
    along: usize,
    sides: [(f64, f64); 2],
    n: u32,
    rel: f64,
    area: &mut Integrate,
    integrate: &mut Integrate,
) -> Result<Option<Axis>, DomainError> {
    let (lo, hi) = sides[along];
    let Some(a) = strips(domain, along, sides, (lo, hi), BOX_STEPS, rel, area)? else {
        return Ok(None);
    };
    let Some((j0, j1)) = positive_span(&a) else {
        return Ok(None);
    };
    let w = (hi - lo) / BOX_STEPS as f64;
    let box_lo = if j0 == 0 { lo } else { lo + w * j0 as f64 };
    let box_hi = if j1 + 1 == a.len() {
        hi
    } else {
        lo + w * (j1 + 1) as f64
    };
    let fine = (STEPS_PER_CELL * n).clamp(n, MAX_LATTICE.max(n));
    let span = (box_lo, box_hi);
    let Some(a) = strips(domain, along, sides, span, fine, rel, area)? else {
        return Ok(None);
    };
    let Some(m) = strips(domain, along, sides, span, fine, rel, integrate)? else {
        return Ok(None);
    };
    if !m.iter().any(|&v| v > 0.0) {
        return Ok(None);
    }
    let cuts = equal_probability_cuts(&m, &a, n);
    Ok(Some(Axis::on_lattice(lo, hi, box_lo, box_hi, fine, &cuts)))
}

/// The density's mass on `steps` equal strips of `[a, b]` along axis `along`, each spanning the
/// whole other axis; None if the density faults.
fn strips(
    domain: Domain,
    along: usize,
    sides: [(f64, f64); 2],
    (a, b): (f64, f64),
    steps: u32,
    rel: f64,
    integrate: &mut Integrate,
) -> Result<Option<Vec<f64>>, DomainError> {
    let (o0, o1) = sides[1 - along];
    let (s, o) = (Axis::uniform(a, b, steps), Axis::uniform(o0, o1, 1));
    let (ax, ay) = if along == 0 { (s, o) } else { (o, s) };
    let g = Grid::from_axes(domain, ax, ay)
        .with_cubature_tolerance(rel.max(RULE_TOLERANCE))
        .with_cubature_abs(RULE_ABS / steps as f64);
    Ok(integrate(&g)?.ok().map(|c| c.values))
}

/// For each quantile `k/n` (k = 1..n-1) of the cumulative mass of `m`, the boundary index in
/// `0..=m.len()` nearest it: the first whose cumulative mass reaches it, or the one before if
/// that is nearer. Non-decreasing in k.
pub(crate) fn nearest_quantile_boundaries(m: &[f64], n: u32) -> Vec<usize> {
    let mut cum = Vec::with_capacity(m.len() + 1);
    let mut s = 0.0;
    cum.push(s);
    for &v in m {
        s += v;
        cum.push(s);
    }
    (1..n)
        .map(|k| {
            let t = s * k as f64 / n as f64;
            let j = cum.partition_point(|&c| c < t);
            if j > 0 && t - cum[j - 1] < cum[j] - t {
                j - 1
            } else {
                j
            }
        })
        .collect()
}

/// First and last index with positive mass.
fn positive_span(m: &[f64]) -> Option<(usize, usize)> {
    let j0 = m.iter().position(|&v| v > 0.0)?;
    let j1 = m.iter().rposition(|&v| v > 0.0)?;
    Some((j0, j1))
}

/// Lattice indices where cells end (see the module docs, step 3): 0 and `m.len()`, the index
/// nearest each quantile `k/n` of the cumulative mass `m`, and the ends of runs of zero area `a`
/// (the support's, on the same steps); increasing, without repeats.
fn equal_probability_cuts(m: &[f64], a: &[f64], n: u32) -> Vec<u32> {
    let mut cuts = vec![0, m.len() as u32];
    cuts.extend(
        nearest_quantile_boundaries(m, n)
            .into_iter()
            .map(|j| j as u32),
    );
    for j in 1..a.len() {
        if (a[j - 1] > 0.0) != (a[j] > 0.0) {
            cuts.push(j as u32);
        }
    }
    cuts.sort_unstable();
    cuts.dedup();
    cuts
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;

    #[test]
    fn cuts_split_the_mass_evenly_and_isolate_empty_runs() {
        // Mass 1 on each of 8 steps: 4 cells of 2 steps.
        assert_eq!(
            equal_probability_cuts(&[1.0; 8], &[1.0; 8], 4),
            vec![0, 2, 4, 6, 8]
        );
        // A run without area in the middle is a cell of its own.
        let m = [1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0];
        let cuts = equal_probability_cuts(&m, &m, 2);
        assert!(cuts.contains(&2) && cuts.contains(&5), "{cuts:?}");
        // Where the support has area, a marginal that reads 0 cuts no cell: the steps join their
        // neighbours, whose own integrals then hold what mass the density has there.
        let cuts = equal_probability_cuts(&m, &[1.0; 10], 2);
        assert!(!cuts.contains(&2) && !cuts.contains(&5), "{cuts:?}");
        // One step holding most of the mass merges quantiles.
        let cuts = equal_probability_cuts(&[0.01, 10.0, 0.01], &[1.0; 3], 10);
        assert!(cuts.len() <= 4, "{cuts:?}");
    }

    #[test]
    fn a_narrow_cap_gets_every_row_and_a_zero_row_below() {
        // The cap z >= 0.995 of a uniform cone: an equal-area grid puts it in one z row of 50.
        let cap = Support::cap(0.995);
        let pdf = |_c: DVec2| 1.0 / (std::f64::consts::TAU * 0.005);
        let mut integrate = |g: &Grid| cell_integrals(g, &cap, pdf);
        let g = Grid::equal_probability(Domain::Sphere, &cap, [101, 50], 1e-10, &mut integrate)
            .unwrap();
        let z = g.y_edges();
        assert_eq!(z[0], -1.0);
        assert!(z[1] > 0.99 && z[1] <= 0.995, "{:?}", &z[..3]);
        assert!(g.ny >= 40, "{} rows", g.ny);
        // Equal probability: the rows inside the cap have equal heights in z (uniform in z).
        let h: Vec<f64> = z.windows(2).skip(2).map(|w| w[1] - w[0]).collect();
        let (min, max) = h
            .iter()
            .fold((f64::MAX, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        assert!(max / min < 1.6, "row heights {min} .. {max}");
        assert_eq!(g.nx, 101);
    }
}
