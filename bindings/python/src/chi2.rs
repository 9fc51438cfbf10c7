//! The chi-square test of Python callables (`chi2_test`) and its expected-count cache.
//!
//! The cache: the cell integrals of a claimed density depend on the density, its support and the
//! grid, not on the seed or the sampler, so repeated tests of one pdf (over seeds, or a fixed
//! sampler against the same pdf) integrate once. Entries are keyed by the pdf object's identity,
//! with a strong reference held so that its id cannot be reused by another object, and the
//! support's debug text; each holds a core [`IntegralCache`], which keys further on the test's
//! name, domain and resolution. At most [`CACHE_ENTRIES`] are kept (oldest dropped first).

use crate::callbacks::{Callback, Shared, run_detached};
use crate::outcome::Outcome;
use glam::DVec2;
use mcverify::check::foreign::{ForeignSampler, ForeignWarp, test_foreign};
use mcverify::stats::chi2::{Config, IntegralCache, Precision, default_resolution};
use mcverify::stats::domain::Domain;
use mcverify::support::PointKind;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::sync::atomic::AtomicU64;
use std::sync::{Arc, Mutex, PoisonError};

/// Most (pdf, support) pairs whose expected counts are kept.
const CACHE_ENTRIES: usize = 32;

/// Most rows per callback call (each batch is held in memory a few times over).
const MAX_BATCH: usize = 1 << 26;

/// Most density values one test asks of the pdf callback, or [`PDF_PER_CELL`] per histogram
/// cell if that is more. A smooth density needs fewer, though the resolution rule's marginals
/// (strips spanning the whole domain, cut along the support) take most of them: measured with a
/// counting callback at 10^4 samples, the cosine hemisphere 7.9e5 values in all, the uniform disk
/// 3.8e6 (its strips are cut in polar coordinates). The cubature's levels grow four-fold each,
/// so a density it cannot converge on crosses this bound within a few levels.
const PDF_BUDGET: u64 = 1 << 24;
/// See [`PDF_BUDGET`].
const PDF_PER_CELL: u64 = 256;

type Entry = (Py<PyAny>, String, Arc<IntegralCache>);

static CACHE: Mutex<Vec<Entry>> = Mutex::new(Vec::new());

/// The core cache of `pdf` on `support` (made on first use).
fn cache_for(pdf: &Bound<'_, PyAny>, support: &str) -> Arc<IntegralCache> {
    let mut cache = CACHE.lock().unwrap_or_else(PoisonError::into_inner);
    if let Some(e) = cache
        .iter()
        .find(|(p, s, _)| p.as_ptr() == pdf.as_ptr() && s == support)
    {
        return e.2.clone();
    }
    if cache.len() >= CACHE_ENTRIES {
        cache.remove(0);
    }
    let c = Arc::new(IntegralCache::default());
    cache.push((pdf.clone().unbind(), support.to_string(), c.clone()));
    c
}

/// Forget every cached expected count (and release the pdf objects held).
#[pyfunction]
pub fn clear_cache() {
    CACHE.lock().unwrap_or_else(PoisonError::into_inner).clear();
}

/// Number of (pdf, support) entries in the cache.
#[pyfunction]
pub fn cache_size() -> usize {
    CACHE.lock().unwrap_or_else(PoisonError::into_inner).len()
}

fn value_error<T>(msg: impl Into<String>) -> PyResult<T> {
    Err(PyValueError::new_err(msg.into()))
}

/// The kind of point named `domain`.
fn point_kind(domain: &str) -> PyResult<PointKind> {
    match domain {
        "line" => Ok(PointKind::Line),
        "plane" => Ok(PointKind::Plane),
        "sphere" => Ok(PointKind::Sphere),
        other => value_error(format!(
            "domain = '{other}' is unknown; choose one of: line, plane, sphere"
        )),
    }
}

/// The chi-square test of Python callables; see `mcverify.chi2_test` for the documented
/// interface (the wrapper there normalises the arguments and calls this).
#[pyfunction]
#[pyo3(signature = (sample, pdf, domain, support_kind, support_pieces, bounds, inverse, samples, seed, resolution, alpha, batch, precision, name, stream, raise_errors, cache))]
#[allow(clippy::too_many_arguments)]
pub fn chi2_test(
    py: Python<'_>,
    sample: Bound<'_, PyAny>,
    pdf: Bound<'_, PyAny>,
    domain: &str,
    support_kind: &str,
    support_pieces: Bound<'_, PyAny>,
    bounds: Option<([f64; 2], [f64; 2])>,
    inverse: Option<Bound<'_, PyAny>>,
    samples: u64,
    seed: u64,
    resolution: Option<[u32; 2]>,
    alpha: f64,
    batch: usize,
    precision: &str,
    name: String,
    stream: bool,
    raise_errors: bool,
    cache: bool,
) -> PyResult<Outcome> {
    let kind = point_kind(domain)?;
    let support = crate::support::parse(support_kind, &support_pieces)?;
    let precision = match Precision::parse(precision) {
        Some(p) => p,
        None => {
            return value_error(format!(
                "precision = '{precision}' is unknown; choose one of: f64, f32"
            ));
        }
    };
    if !(1..=MAX_BATCH).contains(&batch) {
        return value_error(format!(
            "batch = {batch} must be in 1..=2^26 = {MAX_BATCH} rows"
        ));
    }
    for (what, f) in [
        ("sample", Some(&sample)),
        ("pdf", Some(&pdf)),
        ("inverse", inverse.as_ref()),
    ] {
        if let Some(f) = f
            && !f.is_callable()
        {
            return Err(pyo3::exceptions::PyTypeError::new_err(format!(
                "{what} must be callable, not {}",
                f.get_type().qualname()?
            )));
        }
    }
    let bounds = match (kind, bounds) {
        (PointKind::Sphere, Some(_)) => {
            return value_error("bounds do not apply on the sphere domain (leave them None)");
        }
        (_, Some((lo, hi))) => (DVec2::from(lo), DVec2::from(hi)),
        (_, None) => kind.default_bounds(),
    };
    let cfg = Config {
        samples,
        seed,
        resolution,
        alpha,
        precision,
        ..Config::default()
    };
    // Settings errors before any callback runs, with the core's words.
    cfg.validate()
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let dim = match kind {
        PointKind::Line => None,
        PointKind::Plane => Some(2),
        PointKind::Sphere => Some(3),
    };
    let uv = if kind == PointKind::Line {
        None
    } else {
        Some(2)
    };
    let shared = Shared::new(py)?;
    let cb = |name, func: &Bound<'_, PyAny>, in_cols, out_cols, budget| Callback {
        name,
        func: func.clone().unbind(),
        in_cols,
        out_cols,
        shared: &shared,
        budget,
        used: AtomicU64::new(0),
    };
    let [nx, ny] = resolution
        .unwrap_or_else(|| default_resolution(&Domain::of_kind(kind, kind.default_bounds())));
    let cells = nx as u64
        * if kind == PointKind::Line {
            1
        } else {
            ny as u64
        };
    let pdf_budget = PDF_BUDGET.max(PDF_PER_CELL.saturating_mul(cells));
    let sample_cb = cb("sample", &sample, Some(2), dim, u64::MAX);
    let pdf_cb = cb("pdf", &pdf, dim, None, pdf_budget);
    let inv_cb = inverse
        .as_ref()
        .map(|f| cb("inverse", f, dim, uv, u64::MAX));
    let cache = cache.then(|| cache_for(&pdf, &format!("{support:?}")));
    let map = |u: &[f64], out: &mut [f64]| sample_cb.rows(u, out);
    let draw = |state: u128, out: &mut [f64]| sample_cb.stream(state, out);
    let pdf_fn = |p: &[f64], out: &mut [f64]| pdf_cb.rows(p, out);
    let inv_fn = |p: &[f64], out: &mut [f64]| inv_cb.as_ref().map_or(Ok(()), |c| c.rows(p, out));
    let warp = ForeignWarp {
        name,
        kind,
        bounds,
        support,
        batch,
        sample: if stream {
            ForeignSampler::Stream(&draw)
        } else {
            ForeignSampler::Map(&map)
        },
        pdf: &pdf_fn,
        inverse: if inv_cb.is_some() {
            Some(&inv_fn)
        } else {
            None
        },
    };
    let result = run_detached(py, &shared, || {
        test_foreign(&warp, &cfg, cache.as_deref()).map_err(|e| e.to_string())
    })?;
    let outcome = result.map_err(PyValueError::new_err)?;
    if raise_errors && let Some(e) = shared.take_error() {
        return Err(e);
    }
    Ok(Outcome::new(outcome, None))
}
