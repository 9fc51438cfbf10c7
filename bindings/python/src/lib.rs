//! The native module `mcverify._mcverify`: the Rust chi-square test, samplers, discrepancies and
//! the registered gate, reachable from Python with numpy arrays in and out. The pure-Python
//! package `mcverify` (python/mcverify/) wraps these functions in the documented API; names with
//! a leading underscore are private helpers for its tests.
//!
//! Files: [`callbacks`] (Python callables as the core's batch callbacks: shapes, dtypes,
//! exceptions, Ctrl-C), [`support`] (support pieces from Python values), [`chi2`] (the test and
//! its expected-count cache), [`outcome`] (the result object), [`bsdf`] (the BSDF adapter and
//! the Rust models by name), [`extras`] (points, discrepancy,
//! the registered warps and gate, and the stream check).

mod bsdf;
mod callbacks;
mod chi2;
mod extras;
mod outcome;
mod support;

use pyo3::prelude::*;

/// The native half of the `mcverify` package.
#[pymodule]
fn _mcverify(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<outcome::Outcome>()?;
    m.add_class::<bsdf::BsdfOutcome>()?;
    m.add_function(wrap_pyfunction!(bsdf::bsdf_test, m)?)?;
    m.add_function(wrap_pyfunction!(bsdf::bsdfs, m)?)?;
    m.add_function(wrap_pyfunction!(bsdf::rust_bsdf_test, m)?)?;
    m.add_function(wrap_pyfunction!(chi2::chi2_test, m)?)?;
    m.add_function(wrap_pyfunction!(chi2::clear_cache, m)?)?;
    m.add_function(wrap_pyfunction!(chi2::cache_size, m)?)?;
    m.add_function(wrap_pyfunction!(support::check_support, m)?)?;
    m.add_function(wrap_pyfunction!(extras::points, m)?)?;
    m.add_function(wrap_pyfunction!(extras::discrepancy, m)?)?;
    m.add_function(wrap_pyfunction!(extras::warps, m)?)?;
    m.add_function(wrap_pyfunction!(extras::gate, m)?)?;
    m.add_function(wrap_pyfunction!(extras::rust_warp_test, m)?)?;
    m.add_function(wrap_pyfunction!(extras::pcg64_first, m)?)?;
    m.add_function(wrap_pyfunction!(extras::chunk_states, m)?)?;
    m.add("MAX_SAMPLES", mcverify::stats::chi2::MAX_SAMPLES)?;
    m.add("CHUNK", mcverify::stats::chi2::CHUNK)?;
    Ok(())
}
