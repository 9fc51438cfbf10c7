//! The test itself: validate the settings and the grid, run the parallel phase (histogram, cell
//! integrals and the first samples' checks side by side), then judge its findings in order; the
//! outcome's reason is the first failed check (see [`super::reasons`]).

use super::binning::{histogram, histogram_units};
use super::cache::{IntegralCache, Integrals};
use super::checks::{Checks, check_first};
use super::coarse::{self, COARSE_CELLS};
use super::config::{Cells, Config, default_resolution};
use super::jacobian::{JacobianFinding, check_jacobian};
use super::part::{Counts, Failure};
use super::pearson::{chi2_sf, pearson};
use super::reasons::{self, Reason};
use super::source::{Bad, Source};
use super::{CoarseOutcome, Histogram, Outcome};
use crate::stats::domain::{Domain, DomainError, DomainPoint, Grid, Integrate, cell_integrals};
use crate::support::Support;
use glam::DVec2;

/// Test `samples` drawn by `src` against the density `pdf` on `domain`, whose support is described
/// by `support`; `inverse` (for maps) is checked on the first samples. See the module docs.
#[allow(clippy::too_many_arguments)]
pub fn run<P, S, D, I>(
    name: &str,
    domain: Domain,
    support: &Support,
    src: &S,
    pdf: D,
    inverse: Option<I>,
    cfg: &Config,
) -> Result<Outcome, DomainError>
where
    P: DomainPoint,
    S: Source<P>,
    D: Fn(P) -> f64 + Sync,
    I: Fn(P) -> Option<DVec2> + Sync,
{
    run_cached(name, domain, support, src, pdf, inverse, cfg, None)
}

/// The text of a panic payload (`panic!` with a message carries a `&str` or a `String`).
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(a panic without a message)".into())
}

/// [`run`] with an optional [`IntegralCache`] shared by repeated tests of the same density.
///
/// A panic in the code under test (the source, `pdf` or `inverse`, on any thread of the
/// parallel passes) is caught: the outcome is rejected, its reason "the warp panicked: " and the
/// panic's message. (The panic hook still prints the panic as usual, on standard error.) A
/// callback that fails ends the test through [`super::batch::abort`]: its reason is the callback's.
#[allow(clippy::too_many_arguments)]
pub fn run_cached<P, S, D, I>(
    name: &str,
    domain: Domain,
    support: &Support,
    src: &S,
    pdf: D,
    inverse: Option<I>,
    cfg: &Config,
    cache: Option<&IntegralCache>,
) -> Result<Outcome, DomainError>
where
    P: DomainPoint,
    S: Source<P>,
    D: Fn(P) -> f64 + Sync,
    I: Fn(P) -> Option<DVec2> + Sync,
{
    run_with(name, domain, support, src, pdf, inverse, cfg, cache, None)
}

/// [`run_cached`] on counts given by the shards of a test instead of its own histogram (see
/// [`super::part`]); the outcome is the one [`run_cached`] gives, bit for bit.
#[allow(clippy::too_many_arguments)]
pub(super) fn run_given<P, S, D, I>(
    name: &str,
    domain: Domain,
    support: &Support,
    src: &S,
    pdf: D,
    inverse: Option<I>,
    cfg: &Config,
    cache: Option<&IntegralCache>,
    counts: &Counts,
) -> Result<Outcome, DomainError>
where
    P: DomainPoint,
    S: Source<P>,
    D: Fn(P) -> f64 + Sync,
    I: Fn(P) -> Option<DVec2> + Sync,
{
    run_with(
        name,
        domain,
        support,
        src,
        pdf,
        inverse,
        cfg,
        cache,
        Some(counts),
    )
}

/// The test on its own histogram (`given` = None) or on the shards' counts.
#[allow(clippy::too_many_arguments)]
fn run_with<P, S, D, I>(
    name: &str,
    domain: Domain,
    support: &Support,
    src: &S,
    pdf: D,
    inverse: Option<I>,
    cfg: &Config,
    cache: Option<&IntegralCache>,
    given: Option<&Counts>,
) -> Result<Outcome, DomainError>
where
    P: DomainPoint,
    S: Source<P>,
    D: Fn(P) -> f64 + Sync,
    I: Fn(P) -> Option<DVec2> + Sync,
{
    cfg.validate()?;
    // The rule's grid integrates the density, which may panic: the guard's fallback grid (equal
    // cells, for the resolution a failure reports) is free.
    let fallback = uniform_grid(domain, cfg)?;
    guarded(name, &fallback, cfg, || {
        let mut integrate = |g: &Grid| cell_integrals(g, support, |c| pdf(P::from_param(c)));
        let grid = test_grid(name, domain, support, cfg, cache, &mut integrate)?;
        if let Some(c) = given {
            // The shards' failure decides, as it would have decided the one-piece test.
            if let Some(f) = &c.failure {
                return Ok(f.outcome(name, &grid, cfg));
            }
            if c.counts.len() != grid.cells() {
                return Err(DomainError::Config(format!(
                    "the shards' counts have {} cells, the test's grid {}",
                    c.counts.len(),
                    grid.cells()
                )));
            }
        }
        guarded(name, &grid, cfg, || {
            run_checked(
                name,
                grid.clone(),
                support,
                src,
                &pdf,
                inverse.as_ref(),
                cfg,
                cache,
                given,
            )
        })
    })
}

/// The grid a test of `cfg` on `domain` bins into: under [`Cells::EqualProbability`] (the
/// default) the resolution rule's ([`Grid::equal_probability`]: about `cfg.resolution` or the
/// domain's default cells of equal probability along each axis under the density `integrate`
/// integrates, memoised in `cache` per test name), under [`Cells::EqualArea`] equal cells
/// ([`uniform_grid`]); with the precision's unit-length and cubature tolerances and the number
/// of samples its expected counts serve.
pub fn test_grid(
    name: &str,
    domain: Domain,
    support: &Support,
    cfg: &Config,
    cache: Option<&IntegralCache>,
    integrate: &mut Integrate,
) -> Result<Grid, DomainError> {
    let res = resolution(domain, cfg);
    let rel = cfg.cubature_tolerance();
    if cfg.cells == Cells::EqualArea {
        return uniform_grid(domain, cfg);
    }
    let mut make = || Grid::equal_probability(domain, support, res, rel, integrate);
    let grid = match cache {
        Some(c) => c.grid_or_compute(name, domain, res, rel, make)?,
        None => make()?,
    };
    Ok(with_test_tolerances(grid, cfg))
}

/// Equal cells at `cfg.resolution` or the domain's default, with the test's tolerances: the grid
/// a failure before the rule's grid exists reports.
pub fn uniform_grid(domain: Domain, cfg: &Config) -> Result<Grid, DomainError> {
    Ok(with_test_tolerances(
        Grid::new(domain, resolution(domain, cfg))?,
        cfg,
    ))
}

/// `cfg.resolution`, or the domain's default.
fn resolution(domain: Domain, cfg: &Config) -> [u32; 2] {
    cfg.resolution
        .unwrap_or_else(|| default_resolution(&domain))
}

fn with_test_tolerances(grid: Grid, cfg: &Config) -> Grid {
    grid.with_unit_tolerance(cfg.unit_tolerance())
        .with_cubature_tolerance(cfg.cubature_tolerance())
        .with_samples(cfg.samples)
}

/// Run `body` (a test on `grid`) so that a panic of the code under test, or an [`Abort`], on any
/// thread, becomes a rejected outcome: rayon re-raises a worker's panic on this thread once its
/// parallel pass has finished.
///
/// [`Abort`]: super::Abort
pub fn guarded(
    name: &str,
    grid: &Grid,
    cfg: &Config,
    body: impl FnOnce() -> Result<Outcome, DomainError>,
) -> Result<Outcome, DomainError> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(body)).unwrap_or_else(|payload| {
        Ok(Failure::from_payload(payload.as_ref()).outcome(name, grid, cfg))
    })
}

/// What the parallel phase found.
struct Phase<P> {
    observed: Vec<u64>,
    bad: Bad<P>,
    integrals: Result<Integrals, DomainError>,
    first: Vec<P>,
    checks: Checks,
    jacobian: JacobianFinding,
    points: Vec<DVec2>,
}

/// The body of [`run_cached`], on a validated config and grid: the checks in the order of the
/// module docs, each noting its failure in `fail` (the first one noted is the reason).
#[allow(clippy::too_many_arguments)]
fn run_checked<P, S, D, I>(
    name: &str,
    grid: Grid,
    support: &Support,
    src: &S,
    pdf: D,
    inverse: Option<I>,
    cfg: &Config,
    cache: Option<&IntegralCache>,
    given: Option<&Counts>,
) -> Result<Outcome, DomainError>
where
    P: DomainPoint,
    S: Source<P>,
    D: Fn(P) -> f64 + Sync,
    I: Fn(P) -> Option<DVec2> + Sync,
{
    let mut out = Outcome::blank(name.to_string(), grid.domain, [grid.nx, grid.ny], cfg);
    let Phase {
        observed,
        bad,
        integrals,
        first,
        checks,
        jacobian,
        points,
    } = parallel_phase(
        name,
        &grid,
        support,
        src,
        &pdf,
        inverse.as_ref(),
        cfg,
        cache,
        given,
    );
    if let Some(bad) = bad {
        out.reason = reasons::invalid_sample(bad);
        return Ok(out);
    }
    let mut fail = Reason::default();
    out.points = points;
    reasons::note_checks(&checks, &first, &mut fail);
    if inverse.is_some() {
        out.max_inverse_error = checks.max_inverse_error;
        out.max_jacobian_error = jacobian.max_error;
        reasons::note_jacobian(&jacobian, &first, &mut fail);
    }
    drop(first);

    // 3. Expected counts.
    let integrals = integrals?;
    let cells = match integrals.as_ref() {
        Ok(v) => {
            out.unconverged_cells = v.unconverged;
            v
        }
        Err(fault) => {
            fail.note(reasons::density_fault::<P>(fault));
            out.reason = fail.take();
            return Ok(out);
        }
    };
    let (expected, stray) = expected_counts(cells, &observed, &grid, cfg, &mut out, &mut fail);
    pearson_test(observed, expected, stray, &grid, cfg, &mut out, &mut fail);
    reasons::verdict(fail, &mut out, cfg);
    Ok(out)
}

/// Steps 1-3: the histogram (with the validity of every sample), the density and inverse checks of
/// first samples, and the cell integrals do not depend on each other: side by side they make one
/// parallel phase instead of two.
#[allow(clippy::too_many_arguments)]
fn parallel_phase<P, S, D, I>(
    name: &str,
    grid: &Grid,
    support: &Support,
    src: &S,
    pdf: &D,
    inverse: Option<&I>,
    cfg: &Config,
    cache: Option<&IntegralCache>,
    given: Option<&Counts>,
) -> Phase<P>
where
    P: DomainPoint,
    S: Source<P>,
    D: Fn(P) -> f64 + Sync,
    I: Fn(P) -> Option<DVec2> + Sync,
{
    let compute = || cell_integrals(grid, support, |c| pdf(P::from_param(c)));
    let ((observed, bad), (integrals, (first, checks, jacobian, points))) = rayon::join(
        || match given {
            None => histogram(src, grid, cfg.samples),
            Some(c) => (c.counts.clone(), first_invalid(src, grid, cfg.samples, c)),
        },
        || {
            rayon::join(
                || match cache {
                    Some(c) => c.get_or_compute(name, grid, compute),
                    None => compute().map(std::sync::Arc::new),
                },
                || {
                    let (first, checks, points) = check_first(src, grid, pdf, inverse, cfg);
                    // Only a map with an inverse is known to be one-to-one; a Rust warp's
                    // inverse closure always exists, so it must also answer at the first sample
                    // (a warp without one says None everywhere, and may be many-to-one).
                    let jacobian = match inverse {
                        Some(inv) if first.first().is_some_and(|&p| inv(p).is_some()) => {
                            check_jacobian(src, grid, &first, pdf, cfg)
                        }
                        _ => JacobianFinding::default(),
                    };
                    (first, checks, jacobian, points)
                },
            )
        },
    );
    Phase {
        observed,
        bad,
        integrals,
        first,
        checks,
        jacobian,
        points,
    }
}

/// The first invalid sample of given counts, found again by recounting only its work unit (the
/// counts keep its index alone; the reason needs the sample and what is wrong with it).
fn first_invalid<P: DomainPoint, S: Source<P>>(
    src: &S,
    grid: &Grid,
    samples: u64,
    c: &Counts,
) -> super::source::Bad<P> {
    let i = c.first_invalid?;
    let u = i / src.unit().max(1);
    histogram_units(src, grid, samples, u..u + 1).1
}

/// The expected counts `N x integral` per cell, and the samples that fell where the density
/// integrates to 0; notes a total integral off 1 (beyond
/// [`Config::effective_integral_tolerance`] of the cubature's error bound), such stray samples,
/// and cells whose expected count may err by its whole Poisson noise or more (a rejection: at
/// that N the statistic would measure the cubature's error, which grows like N against the
/// noise's sqrt(N)); a smaller error, above a tenth of the noise, is a caveat to any verdict.
fn expected_counts(
    cells: &crate::stats::domain::CellIntegrals,
    observed: &[u64],
    grid: &Grid,
    cfg: &Config,
    out: &mut Outcome,
    fail: &mut Reason,
) -> (Vec<f64>, u64) {
    let values = &cells.values;
    let total: f64 = values.iter().sum();
    out.pdf_integral = Some(total);
    let bound = cells.error_bound();
    if !((total - 1.0).abs() <= cfg.effective_integral_tolerance(bound)) {
        fail.note(reasons::integral(total, bound, cfg));
    }
    let n = cfg.samples as f64;
    let expected: Vec<f64> = values.iter().map(|v| v * n).collect();
    let (mut stray, mut stray_cells, mut first_stray) = (0u64, 0u32, None);
    for (i, (&o, &e)) in observed.iter().zip(&expected).enumerate() {
        if e == 0.0 && o > 0 {
            stray += o;
            stray_cells += 1;
            first_stray.get_or_insert(i);
        }
    }
    if let Some(i) = first_stray {
        fail.note(format!(
            "{stray} samples fell in {stray_cells} cells where the pdf integrates to 0 (first: cell ({}, {}))",
            i as u32 % grid.nx,
            i as u32 / grid.nx
        ));
    }
    if cells.unconverged > 0 {
        if reasons::worst_cell(cells, cfg.samples).1 >= 1.0 {
            fail.note(reasons::unresolved(cells, grid, cfg.samples));
        } else {
            fail.caveat(reasons::unconverged(cells, grid, cfg.samples));
        }
    }
    (expected, stray)
}

/// Step 4: Pearson's statistic and its p-value, into `out` with the histogram; notes too few
/// cells and, when no sample strayed (which already explains a rejection), a p-value below alpha.
fn pearson_test(
    observed: Vec<u64>,
    expected: Vec<f64>,
    stray: u64,
    grid: &Grid,
    cfg: &Config,
    out: &mut Outcome,
    fail: &mut Reason,
) {
    let pr = pearson(&observed, &expected, cfg.min_expected);
    let dof = pr.cells.saturating_sub(1);
    let fine_p = chi2_sf(pr.statistic, dof);
    out.coarse = match cfg.cells {
        Cells::EqualProbability => coarse_test(&observed, &expected, grid, cfg, fine_p),
        Cells::EqualArea => None,
    };
    // Bonferroni over the two resolutions (see `coarse`).
    let p = match &out.coarse {
        Some(c) => (2.0 * fine_p.min(c.p_value)).min(1.0),
        None => fine_p,
    };
    out.statistic = Some(pr.statistic);
    out.dof = Some(dof);
    out.p_value = Some(p);
    out.cells_used = pr.cells;
    out.cells_pooled = pr.pooled;
    out.histogram = Some(Histogram {
        nx: grid.nx,
        ny: grid.ny,
        observed,
        expected,
    });
    if dof == 0 {
        fail.note(format!(
            "too few samples for a test: after pooling cells with expected count < {}, {} cell(s) remain (dof = 0)",
            cfg.min_expected, pr.cells
        ));
    }
    if stray == 0 && !(p >= cfg.alpha) {
        let two = match &out.coarse {
            Some(c) => format!(
                "; coarse {}x{}: chi^2 = {:.1}, dof = {}, p = {:.3e}; Bonferroni over the two",
                c.resolution[0], c.resolution[1], c.statistic, c.dof, c.p_value
            ),
            None => String::new(),
        };
        fail.note(format!(
            "p = {p:.3e} < alpha = {:.3e}: the samples do not follow the claimed pdf (chi^2 = {:.1}, dof = {dof}{two})",
            cfg.alpha, pr.statistic
        ));
    }
}

/// The coarse half of the rule's two-resolution test, when the coarse grid is coarser than the
/// fine one and leaves at least one degree of freedom (otherwise the fine test stands alone,
/// at the whole alpha).
fn coarse_test(
    observed: &[u64],
    expected: &[f64],
    grid: &Grid,
    cfg: &Config,
    fine_p: f64,
) -> Option<CoarseOutcome> {
    let c = coarse::merge(grid.nx, grid.ny, observed, expected, COARSE_CELLS);
    if c.nx * c.ny >= grid.nx * grid.ny {
        return None;
    }
    let pr = pearson(&c.observed, &c.expected, cfg.min_expected);
    let dof = pr.cells.checked_sub(1).filter(|&d| d > 0)?;
    Some(CoarseOutcome {
        resolution: [c.nx, c.ny],
        statistic: pr.statistic,
        dof,
        p_value: chi2_sf(pr.statistic, dof),
        fine_p_value: fine_p,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::domain::CellIntegrals;

    /// Deterministic: the verdict of fixed cell integrals at fixed N (no false-alarm rate).
    #[test]
    fn unconverged_cells_reject_once_their_error_reaches_the_noise() {
        let domain = Domain::Plane {
            min: DVec2::ZERO,
            max: DVec2::ONE,
        };
        let grid = Grid::new(domain, [2, 2]).unwrap();
        // One cell's probability 0.25 known to +-1e-7: at N = 1e12 its count errs by up to 1e5,
        // 0.2 of its noise 5e5 (a caveat); at N = 2^50 by 1.1e8, 6.7x its noise 1.7e7 (rejected).
        let cells = CellIntegrals {
            values: vec![0.25; 4],
            errors: vec![0.0, 1e-7, 0.0, 0.0],
            unconverged: 1,
        };
        let observed = [250_000u64; 4];
        let verdict = |n: u64| {
            let cfg = Config {
                samples: n,
                ..Config::default()
            };
            let mut out = Outcome::blank("t".into(), domain, [2, 2], &cfg);
            let mut fail = Reason::default();
            expected_counts(&cells, &observed, &grid, &cfg, &mut out, &mut fail);
            (fail.0, fail.1)
        };
        let (rejected, caveat) = verdict(1_000_000_000_000);
        assert!(rejected.is_none(), "{rejected:?}");
        assert!(caveat.is_some_and(|c| c.contains("0.1 sqrt(count)")));
        let (rejected, _) = verdict(1 << 50);
        let r = rejected.expect("rejected at N = 2^50");
        assert!(
            r.contains("cannot test at N") && r.contains("cell (1, 0)"),
            "{r}"
        );
    }
}
