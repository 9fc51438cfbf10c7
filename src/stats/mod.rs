//! Statistics. These modules know nothing of warps: they take closures (a sampler, a density),
//! point sets and geometric descriptions ([`crate::support::Support`]).

pub mod chi2;
pub mod digital_nets;
pub mod discrepancy;
pub mod domain;
pub mod fit;
pub mod nets;
pub mod projection;
pub mod quadrature;
pub mod spectrum;
pub mod stratification;

/// Two-sided exact binomial test of `k` successes in `n` trials of probability `p` (clamped to
/// [0, 1]): `min(1, 2 min(P(X <= k), P(X >= k)))`; `None` when statrs refuses the parameters.
pub fn binomial_two_sided(k: u64, n: u64, p: f64) -> Option<f64> {
    use statrs::distribution::{Binomial, DiscreteCDF};
    let b = Binomial::new(p.clamp(0.0, 1.0), n).ok()?;
    let lower = b.cdf(k);
    let upper = if k == 0 { 1.0 } else { b.sf(k - 1) };
    Some((2.0 * lower.min(upper)).min(1.0))
}
