//! A chi-square test in parts, for sharding: shards count ranges of samples into integer
//! histograms ([`Counts`], which add exactly), and the merge finishes the test on their sum with
//! the same checks, integrals and statistic as a test run in one piece.

use super::Outcome;
use super::batch::Abort;
use super::binning::histogram_units;
use super::cache::IntegralCache;
use super::config::Config;
use super::run::{panic_message, run_cached, run_given, test_grid};
use super::source::Source;
use crate::stats::domain::{Domain, DomainError, DomainPoint, Grid, cell_integrals};
use crate::support::Support;
use glam::DVec2;
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// Samples per shard block: every source's work unit (2^14 for maps, 2^16 for streams) divides
/// it, so blocks are whole units and their counts are those the one-piece test forms.
pub const SHARD_BLOCK: u64 = 1 << 20;

/// What went wrong while counting: the code under test panicked, or a callback aborted the test.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Failure {
    /// A panic's message.
    Panic(String),
    /// An [`Abort`]'s reason.
    Abort(String),
}

impl Failure {
    /// The failure an unwinding payload carries: an [`Abort`]'s reason, or a panic's message.
    pub(super) fn from_payload(payload: &(dyn std::any::Any + Send)) -> Failure {
        match payload.downcast_ref::<Abort>() {
            Some(Abort(why)) => Failure::Abort(why.clone()),
            None => Failure::Panic(panic_message(payload)),
        }
    }

    /// The rejected outcome of a test on `grid` that ended in this failure.
    pub(super) fn outcome(&self, name: &str, grid: &Grid, cfg: &Config) -> Outcome {
        let res = [grid.nx, grid.ny];
        match self {
            Failure::Abort(why) => {
                let mut out = Outcome::blank(name.to_string(), grid.domain, res, cfg);
                out.reason = why.clone();
                out
            }
            Failure::Panic(msg) => Outcome::panicked(name.to_string(), grid.domain, res, cfg, msg),
        }
    }
}

/// The observed counts of a range of samples.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Counts {
    /// Samples per cell, row-major (empty when nothing was counted).
    pub counts: Vec<u64>,
    /// Index of the first invalid sample (NaN, outside the domain), if any.
    pub first_invalid: Option<u64>,
    /// The first failure of the code under test, if any.
    pub failure: Option<Failure>,
}

impl Counts {
    /// Add the counts of the next range: cells add, the lower-indexed invalid sample and the
    /// earlier range's failure are kept (so any split of the samples gives the same sum).
    pub fn add(&mut self, other: Counts) {
        if self.counts.is_empty() {
            self.counts = other.counts;
        } else if !other.counts.is_empty() {
            for (a, b) in self.counts.iter_mut().zip(&other.counts) {
                *a += b;
            }
        }
        self.first_invalid = match (self.first_invalid, other.first_invalid) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        if self.failure.is_none() {
            self.failure = other.failure;
        }
    }
}

/// Which part of a test to compute.
pub enum Part<'a> {
    /// The whole test.
    Whole,
    /// Only the counts of the samples in the range (its ends multiples of [`SHARD_BLOCK`], or the
    /// end `cfg.samples`).
    Count(Range<u64>),
    /// The rest of the test, given the counts of every sample.
    Given(&'a Counts),
}

/// What a [`Part`] computes.
#[derive(Debug, Clone, PartialEq)]
pub enum Done {
    /// A finished test (boxed: an outcome is four times the size of counts).
    Outcome(Box<Outcome>),
    /// Counts of a range.
    Counts(Counts),
}

/// [`run_cached`] in parts (see [`Part`]): `Given` with the sum of the counts
/// of ranges covering every sample gives the outcome `Whole` gives, bit for bit.
#[allow(clippy::too_many_arguments)]
pub fn run_part<P, S, D, I>(
    name: &str,
    domain: Domain,
    support: &Support,
    src: &S,
    pdf: D,
    inverse: Option<I>,
    cfg: &Config,
    cache: Option<&IntegralCache>,
    part: Part,
) -> Result<Done, DomainError>
where
    P: DomainPoint,
    S: Source<P>,
    D: Fn(P) -> f64 + Sync,
    I: Fn(P) -> Option<DVec2> + Sync,
{
    match part {
        Part::Whole => run_cached(name, domain, support, src, pdf, inverse, cfg, cache)
            .map(|o| Done::Outcome(Box::new(o))),
        Part::Count(range) => {
            count(name, domain, support, src, &pdf, cfg, cache, range).map(Done::Counts)
        }
        Part::Given(counts) => {
            run_given(name, domain, support, src, pdf, inverse, cfg, cache, counts)
                .map(|o| Done::Outcome(Box::new(o)))
        }
    }
}

/// The counts of the samples `range` of a test (on the rule's grid, which integrates `pdf`).
#[allow(clippy::too_many_arguments)]
fn count<P: DomainPoint, S: Source<P>>(
    name: &str,
    domain: Domain,
    support: &Support,
    src: &S,
    pdf: &(impl Fn(P) -> f64 + Sync),
    cfg: &Config,
    cache: Option<&IntegralCache>,
    range: Range<u64>,
) -> Result<Counts, DomainError> {
    cfg.validate()?;
    let grid = match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let mut integrate = |g: &Grid| cell_integrals(g, support, |c| pdf(P::from_param(c)));
        test_grid(name, domain, support, cfg, cache, &mut integrate)
    })) {
        Ok(g) => g?,
        // The density panicked while the rule integrated it: the shard's failure.
        Err(payload) => {
            return Ok(Counts {
                failure: Some(Failure::from_payload(payload.as_ref())),
                ..Counts::default()
            });
        }
    };
    let unit = src.unit().max(1);
    let aligned = |x: u64| x.is_multiple_of(SHARD_BLOCK) || x == cfg.samples;
    if !SHARD_BLOCK.is_multiple_of(unit)
        || !aligned(range.start)
        || !aligned(range.end)
        || range.end > cfg.samples
    {
        return Err(DomainError::Config(format!(
            "samples {}..{} are not whole blocks of {SHARD_BLOCK} samples of a test of {} (work unit {unit})",
            range.start, range.end, cfg.samples
        )));
    }
    let units = range.start / unit..range.end.div_ceil(unit);
    let counted = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        histogram_units(src, &grid, cfg.samples, units)
    }));
    Ok(match counted {
        Ok((counts, bad)) => Counts {
            counts,
            first_invalid: bad.map(|b| b.0),
            failure: None,
        },
        Err(payload) => Counts {
            failure: Some(Failure::from_payload(payload.as_ref())),
            ..Counts::default()
        },
    })
}
