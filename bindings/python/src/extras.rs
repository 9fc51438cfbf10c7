//! Everything else the package reaches: point sets from the Rust samplers, discrepancies, the
//! registered warps and the chi-square gate, a registered warp's test in Rust, and the stream
//! helpers the tests use to prove that numpy's PCG64 reads the core's streams.

use crate::outcome::Outcome;
use mcverify::sampler::{PointSet, SamplerKind};
use mcverify::stats::chi2::{Config, case_key};
use mcverify::stats::discrepancy::Method;
use mcverify::study::chi2::{Spec, select};
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rand::Rng;

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// `n` points of a Rust sampler in `dims` dimensions, shape `(n, dims)`.
#[pyfunction]
#[pyo3(signature = (sampler, n, dims, seed, randomize, strata, replicate))]
#[allow(clippy::too_many_arguments)] // one per keyword of `mcverify.points`
pub fn points<'py>(
    py: Python<'py>,
    sampler: &str,
    n: u64,
    dims: u64,
    seed: u64,
    randomize: Option<String>,
    strata: Option<[u32; 2]>,
    replicate: u32,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let kind = SamplerKind::parse(sampler, randomize.as_deref(), strata).map_err(value_error)?;
    let ps = py
        .detach(|| mcverify::sampler::points(&kind, n, dims, seed, replicate))
        .map_err(value_error)?;
    let a =
        numpy::ndarray::Array2::from_shape_vec((ps.n, ps.dims), ps.data).map_err(value_error)?;
    Ok(a.into_pyarray(py))
}

/// The discrepancy `method` of the points `x` (rows in `[0, 1]^d`).
#[pyfunction]
pub fn discrepancy(py: Python<'_>, x: PyReadonlyArray2<'_, f64>, method: &str) -> PyResult<f64> {
    let m = Method::parse(method).ok_or_else(|| {
        value_error(format!(
            "method = '{method}' is unknown; choose one of: CD, WD, MD, L2-star"
        ))
    })?;
    let view = x.as_array();
    let (n, d) = view.dim();
    if n == 0 || d == 0 {
        return Err(value_error(format!(
            "points of shape ({n}, {d}): a discrepancy needs at least one point of at least one dimension"
        )));
    }
    let data: Vec<f64> = view.iter().copied().collect();
    if let Some(v) = data.iter().find(|v| !(0.0..=1.0).contains(*v)) {
        return Err(value_error(format!(
            "points must lie in the unit hypercube [0, 1]^d; found {v}"
        )));
    }
    let ps = PointSet::new(d, data);
    Ok(py.detach(|| mcverify::stats::discrepancy::discrepancy(&ps, m)))
}

/// The registered chi-square cases: `[{id, name, planted, defect}]`.
#[pyfunction]
pub fn warps(py: Python<'_>) -> PyResult<Vec<Bound<'_, PyDict>>> {
    mcverify::study::catalog::suite()
        .iter()
        .map(|c| {
            let d = PyDict::new(py);
            d.set_item("id", c.id)?;
            d.set_item("name", &c.name)?;
            d.set_item("planted", c.planted)?;
            d.set_item("defect", c.defect)?;
            Ok(d)
        })
        .collect()
}

/// Run the registered gate (`mcverify chi2`): the suite's JSON without its cases, and each case.
#[pyfunction]
#[pyo3(signature = (warps, samples, seed, alpha, planted, resolution))]
pub fn gate(
    py: Python<'_>,
    warps: Vec<String>,
    samples: u64,
    seed: u64,
    alpha: f64,
    planted: bool,
    resolution: Option<[u32; 2]>,
) -> PyResult<(String, Vec<Outcome>)> {
    let spec = Spec {
        samples,
        seed,
        alpha,
        warps,
        planted,
        resolution,
        precision: Default::default(),
        cells: Default::default(),
    };
    let mut r = py
        .detach(|| mcverify::study::chi2::run(&spec))
        .map_err(value_error)?;
    let cases = std::mem::take(&mut r.cases)
        .into_iter()
        .map(|c| {
            let json = serde_json::to_string(&c).map_err(value_error)?;
            Ok(Outcome::new(c.outcome, Some(json)))
        })
        .collect::<PyResult<Vec<_>>>()?;
    Ok((serde_json::to_string(&r).map_err(value_error)?, cases))
}

/// The Rust test of the registered warp `warp` (id or name) at `samples` and `seed`, with the
/// default settings (alpha 0.01, the case's or domain's resolution): what the Python port of that
/// warp is compared with.
#[pyfunction]
#[pyo3(signature = (warp, samples, seed, resolution=None))]
pub fn rust_warp_test(
    py: Python<'_>,
    warp: &str,
    samples: u64,
    seed: u64,
    resolution: Option<[u32; 2]>,
) -> PyResult<Outcome> {
    let cases = select(&[warp.to_string()], true).map_err(value_error)?;
    let case = cases
        .iter()
        .find(|c| c.id == warp || c.name == warp)
        .or(cases.first())
        .ok_or_else(|| value_error(format!("no registered warp '{warp}'")))?;
    let cfg = Config {
        samples,
        seed,
        resolution,
        ..Config::default()
    };
    let out = py
        .detach(|| case.run(&cfg))
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok(Outcome::new(out, None))
}

/// The first `k` outputs of Rust's `Pcg64Mcg` at 128-bit `state`.
#[pyfunction]
pub fn pcg64_first(state: u128, k: usize) -> Vec<u64> {
    let mut r = rand_pcg_state(state);
    (0..k.min(1 << 20)).map(|_| r.next_u64()).collect()
}

fn rand_pcg_state(state: u128) -> impl Rng {
    // The generator the core hands a stream sampler's chunk (see `BatchStreamSource`).
    rand_pcg::Pcg64Mcg::new(state)
}

/// The 128-bit states of the first `k` chunks of the test named `name` at `seed`: what a stream
/// sampler's `rng` starts from.
#[pyfunction]
pub fn chunk_states(seed: u64, name: &str, k: u64) -> Vec<u128> {
    let key = case_key(seed, name);
    (0..k.min(1 << 20))
        .map(|c| mcverify::rng::stream_from_key(mcverify::rng::derive(key, c)).state())
        .collect()
}
