//! The adapter from a [`Warp`] to the chi-square test, which takes closures only: the warp's
//! bounds become the histogram's domain, its map, density, support and inverse the test's inputs.
//! It sits above both the warps and the statistics it calls (`stats` knows nothing of warps).
//! [`foreign`] is the same adapter for code that works on batches of rows (Python, C, C++), and
//! [`foreign_bsdf`] the BSDF adapter for such code.

pub mod bsdf;
pub mod foreign;
pub mod foreign_bsdf;

use crate::stats::chi2::{
    Config, Done, IntegralCache, MapSource, Outcome, Part, case_key, default_resolution,
    panic_message, run_part,
};
use crate::stats::domain::{Domain, DomainError, DomainPoint};
use crate::warp::{Warp, WarpPoint};

/// Histogram domain for a warp: its bounding box in the plane or on the line, the sphere for
/// directions.
pub fn warp_domain<W: Warp>(w: &W) -> Domain
where
    W::Point: DomainPoint,
{
    Domain::of_kind(W::KIND, w.bounds())
}

/// Test a [`Warp`]: its samples of uniform points against its `pdf`, with its support, bounds and
/// inverse. The stream is keyed by `(cfg.seed, warp name)`.
///
/// ```
/// use mcverify::stats::chi2::{test_warp, Config};
/// let out = test_warp(&mcverify::warp::CosineHemisphere, &Config { samples: 100_000, ..Config::default() }).unwrap();
/// assert!(out.accepted, "{}", out.reason);
/// ```
pub fn test_warp<W: Warp>(w: &W, cfg: &Config) -> Result<Outcome, DomainError>
where
    W::Point: DomainPoint,
{
    test_warp_cached(w, cfg, None)
}

/// [`test_warp`] with an optional [`IntegralCache`].
pub fn test_warp_cached<W: Warp>(
    w: &W,
    cfg: &Config,
    cache: Option<&IntegralCache>,
) -> Result<Outcome, DomainError>
where
    W::Point: DomainPoint,
{
    match test_warp_part(w, cfg, cache, Part::Whole)? {
        Done::Outcome(o) => Ok(*o),
        Done::Counts(_) => unreachable!("the whole test ends in an outcome"),
    }
}

/// [`test_warp_cached`] in parts, for sharding (see [`crate::stats::chi2::part`]). A warp whose
/// name, bounds or support panic gives empty counts, and its outcome when finished.
pub fn test_warp_part<W: Warp>(
    w: &W,
    cfg: &Config,
    cache: Option<&IntegralCache>,
    part: Part,
) -> Result<Done, DomainError>
where
    W::Point: DomainPoint,
{
    // The warp's own descriptions run under the same guard as its sampling (see `run_cached`).
    let described = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        (w.name(), warp_domain(w), w.support())
    }));
    let (name, domain, support) = match described {
        Ok(d) => d,
        Err(payload) => {
            // The domain the default bounds give, so the outcome still says where it would test.
            let kind = <W::Point as WarpPoint>::KIND;
            let domain = Domain::of_kind(kind, kind.default_bounds());
            let res = cfg
                .resolution
                .unwrap_or_else(|| default_resolution(&domain));
            if let Part::Count(_) = part {
                return Ok(Done::Counts(Default::default()));
            }
            let msg = panic_message(payload.as_ref());
            return Ok(Done::Outcome(Box::new(Outcome::panicked(
                "(unnamed warp)".into(),
                domain,
                res,
                cfg,
                &format!("{msg} (in name, bounds or support)"),
            ))));
        }
    };
    let key = case_key(cfg.seed, &name);
    let src = MapSource::new(key, |u| w.sample(u));
    run_part(
        &name,
        domain,
        &support,
        &src,
        |p| w.pdf(p),
        Some(|p| w.inverse(p)),
        cfg,
        cache,
        part,
    )
}
