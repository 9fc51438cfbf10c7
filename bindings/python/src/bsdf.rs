//! The BSDF adapter from Python (`bsdf_test`): a BSDF written with numpy, tested by
//! [`mcverify::check::foreign_bsdf`] (the Rust adapter's checks, outcome for outcome), plus the
//! shipped and planted Rust models by name (`bsdfs`, `rust_bsdf_test`) for comparison, and the
//! result object.
//!
//! The Python wrapper (`mcverify.bsdf_test`) turns the user's `sample(wi, u)`, `eval(wi, wo)`
//! and `pdf(wi, wo)` into functions of one `(n, 6)` array of rows (`wi, u` or `wi, wo`) and
//! checks the shapes they return, so here they are ordinary row callbacks
//! ([`crate::callbacks::Callback`]): exceptions become reasons, Ctrl-C cancels, the GIL is
//! released while Rust works.

use crate::callbacks::{Callback, Shared, run_detached};
use glam::DVec3;
use mcverify::bsdf::{Bsdf, Lobes};
use mcverify::check::bsdf::{BsdfConfig, direction_at, incident_sweep, test_bsdf_at};
use mcverify::check::foreign_bsdf::{ForeignBsdf, test_foreign_bsdf_at};
use mcverify::stats::chi2::BatchResult;
use numpy::{IntoPyArray, PyArray2};
use pyo3::exceptions::{PyIndexError, PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use std::sync::atomic::AtomicU64;

/// Most rows per callback call.
const MAX_BATCH: usize = 1 << 24;

/// Most values the `pdf` and `eval` callbacks are each asked for per incident direction, beyond
/// the pointwise and grid rows: a density whose rounding noise the cubature cannot integrate would
/// otherwise refine level after level (as in `chi2_test`).
const VALUE_BUDGET: u64 = 1 << 24;

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The sides named `lobes`.
fn parse_lobes(lobes: &str) -> PyResult<Lobes> {
    match lobes {
        "reflection" => Ok(Lobes::REFLECTION),
        "transmission" => Ok(Lobes {
            reflection: false,
            transmission: true,
        }),
        "both" => Ok(Lobes::BOTH),
        other => Err(value_error(format!(
            "lobes = '{other}' is unknown; choose one of: reflection, transmission, both"
        ))),
    }
}

/// The incident directions: polar angles in degrees (azimuth 1 rad), or the default sweep.
fn incident_dirs(incident: Option<Vec<f64>>, lobes: Lobes) -> PyResult<Vec<DVec3>> {
    match incident {
        None => Ok(incident_sweep(lobes)),
        Some(t) if t.is_empty() => Err(value_error("incident = []: give at least one angle")),
        Some(t) => {
            if let Some(x) = t.iter().find(|x| !(0.0..=180.0).contains(*x)) {
                return Err(value_error(format!(
                    "incident angle {x} must be in [0, 180] degrees"
                )));
            }
            Ok(t.into_iter().map(direction_at).collect())
        }
    }
}

fn config(samples: u64, checks: u64, seed: u64, alpha: f64) -> BsdfConfig {
    BsdfConfig {
        samples,
        checks,
        seed,
        family_alpha: alpha,
        ..BsdfConfig::default()
    }
}

/// The BSDF test of Python row callbacks; see `mcverify.bsdf_test` for the documented
/// interface (the wrapper there checks shapes and calls this). `ior` is `(n above, n below)`.
#[pyfunction]
#[pyo3(signature = (sample, eval, pdf, lobes, reciprocal, lossless, ior, incident, samples, checks, seed, alpha, name, batch, raise_errors))]
#[allow(clippy::too_many_arguments)] // one per keyword of `mcverify.bsdf_test`
pub fn bsdf_test(
    py: Python<'_>,
    sample: Bound<'_, PyAny>,
    eval: Bound<'_, PyAny>,
    pdf: Bound<'_, PyAny>,
    lobes: &str,
    reciprocal: bool,
    lossless: bool,
    ior: Option<(f64, f64)>,
    incident: Option<Vec<f64>>,
    samples: u64,
    checks: u64,
    seed: u64,
    alpha: f64,
    name: String,
    batch: usize,
    raise_errors: bool,
) -> PyResult<BsdfOutcome> {
    let lobes = parse_lobes(lobes)?;
    let wis = incident_dirs(incident, lobes)?;
    if !(1..=MAX_BATCH).contains(&batch) {
        return Err(value_error(format!(
            "batch = {batch} must be in 1..=2^24 = {MAX_BATCH} rows"
        )));
    }
    if let Some((a, b)) = ior
        && !(a.is_finite() && b.is_finite() && a > 0.0 && b > 0.0)
    {
        return Err(value_error(format!(
            "ior = ({a}, {b}): both indices must be finite and > 0"
        )));
    }
    let cfg = config(samples, checks, seed, alpha);
    let shared = Shared::new(py)?;
    let grid_rows = cfg.grid[0] as u64 * cfg.grid[1] as u64;
    // Per direction (the callbacks count the rows of the whole sweep).
    let budget = VALUE_BUDGET
        .saturating_add(2 * checks)
        .saturating_add(2 * grid_rows)
        .saturating_mul(wis.len() as u64);
    let cb = |name, func: &Bound<'_, PyAny>, out_cols, budget| Callback {
        name,
        func: func.clone().unbind(),
        in_cols: Some(6),
        out_cols,
        shared: &shared,
        budget,
        used: AtomicU64::new(0),
    };
    let sample_cb = cb("sample", &sample, Some(6), u64::MAX);
    let eval_cb = cb("eval", &eval, None, budget);
    let pdf_cb = cb("pdf", &pdf, None, budget);
    // The wrapper's sample returns rows (wo, pdf, weight, valid); valid is 1.0 or 0.0.
    let sample_fn = |rows: &[f64], out: &mut [f64], valid: &mut [bool]| -> BatchResult {
        let mut six = vec![0.0; valid.len() * 6];
        sample_cb.rows(rows, &mut six)?;
        for ((r, o), v) in six.chunks_exact(6).zip(out.chunks_exact_mut(5)).zip(valid) {
            o.copy_from_slice(&r[..5]);
            *v = r[5] != 0.0;
        }
        Ok(())
    };
    let eval_fn = |rows: &[f64], out: &mut [f64]| eval_cb.rows(rows, out);
    let pdf_fn = |rows: &[f64], out: &mut [f64]| pdf_cb.rows(rows, out);
    let ior_fn = ior.map(|(above, below)| move |w: DVec3| if w.z < 0.0 { below } else { above });
    let f = ForeignBsdf {
        name,
        lobes,
        reciprocal,
        lossless,
        ior: ior_fn.as_ref().map(|f| f as &(dyn Fn(DVec3) -> f64 + Sync)),
        support: None,
        batch,
        sample: &sample_fn,
        eval: &eval_fn,
        pdf: &pdf_fn,
    };
    // The callbacks attach for their calls alone; the test runs detached.
    let result = run_detached(py, &shared, || {
        test_foreign_bsdf_at(&f, &wis, &cfg).map_err(|e| e.to_string())
    })?;
    let outcome = result.map_err(PyValueError::new_err)?;
    if raise_errors && let Some(e) = shared.take_error() {
        return Err(e);
    }
    Ok(BsdfOutcome { inner: outcome })
}

/// The shipped and planted Rust models: `[{name, planted, defect, check, lobes}]`.
#[pyfunction]
pub fn bsdfs(py: Python<'_>) -> PyResult<Vec<Bound<'_, PyDict>>> {
    let mut out = Vec::new();
    let lobes = |b: &dyn Bsdf| {
        let l = b.lobes();
        match (l.reflection, l.transmission) {
            (true, true) => "both",
            (false, true) => "transmission",
            _ => "reflection",
        }
    };
    for m in mcverify::bsdf::shipped() {
        let d = PyDict::new(py);
        d.set_item("name", m.name())?;
        d.set_item("planted", false)?;
        d.set_item("defect", py.None())?;
        d.set_item("check", py.None())?;
        d.set_item("lobes", lobes(m.as_ref()))?;
        out.push(d);
    }
    for p in mcverify::bsdf::planted::planted() {
        let d = PyDict::new(py);
        d.set_item("name", p.bsdf.name())?;
        d.set_item("planted", true)?;
        d.set_item("defect", p.defect)?;
        d.set_item("check", p.check)?;
        d.set_item("lobes", lobes(p.bsdf.as_ref()))?;
        out.push(d);
    }
    Ok(out)
}

/// The Rust adapter's test of the shipped or planted model named `name` (see [`bsdfs`]).
#[pyfunction]
#[pyo3(signature = (name, incident, samples, checks, seed, alpha))]
pub fn rust_bsdf_test(
    py: Python<'_>,
    name: &str,
    incident: Option<Vec<f64>>,
    samples: u64,
    checks: u64,
    seed: u64,
    alpha: f64,
) -> PyResult<BsdfOutcome> {
    let mut all: Vec<Box<dyn Bsdf>> = mcverify::bsdf::shipped();
    all.extend(
        mcverify::bsdf::planted::planted()
            .into_iter()
            .map(|p| p.bsdf),
    );
    let names: Vec<String> = all.iter().map(|m| m.name()).collect();
    let Some(k) = names.iter().position(|n| n == name) else {
        return Err(value_error(format!(
            "no shipped or planted BSDF named '{name}'; the names are: {}",
            names.join(", ")
        )));
    };
    let m = all.swap_remove(k);
    let wis = incident_dirs(incident, m.lobes())?;
    let cfg = config(samples, checks, seed, alpha);
    let out = py
        .detach(|| test_bsdf_at(m.as_ref(), &wis, &cfg))
        .map_err(value_error)?;
    Ok(BsdfOutcome { inner: out })
}

/// A BSDF test's outcome (wrapped by `mcverify.BsdfResult`).
#[pyclass(frozen, module = "mcverify._mcverify", name = "BsdfOutcome")]
pub struct BsdfOutcome {
    inner: mcverify::check::bsdf::BsdfOutcome,
}

impl BsdfOutcome {
    fn chi2(&self, k: usize) -> PyResult<Option<&mcverify::stats::chi2::Outcome>> {
        let n = self.inner.incident.len();
        let o = self.inner.incident.get(k).ok_or_else(|| {
            PyIndexError::new_err(format!(
                "incident = {k}: the test has {n} incident directions (0..{n})"
            ))
        })?;
        Ok(o.chi2.as_ref())
    }
}

/// `(ny, nx)` rows of `v` as a 2-D numpy array.
fn grid<'py, T: numpy::Element + Copy>(
    py: Python<'py>,
    v: &[T],
    nx: u32,
    ny: u32,
) -> PyResult<Bound<'py, PyArray2<T>>> {
    let a = numpy::ndarray::Array2::from_shape_vec((ny as usize, nx as usize), v.to_vec())
        .map_err(value_error)?;
    Ok(a.into_pyarray(py))
}

#[pymethods]
impl BsdfOutcome {
    /// The outcome as JSON text (the fields of `check::bsdf::BsdfOutcome`).
    fn json(&self) -> PyResult<String> {
        serde_json::to_string(&self.inner).map_err(value_error)
    }

    /// Observed counts of the chi-square test at incident direction `k`, shape `(ny, nx)`, or
    /// `None` when that direction stopped before the test.
    fn observed<'py>(
        &self,
        py: Python<'py>,
        k: usize,
    ) -> PyResult<Option<Bound<'py, PyArray2<u64>>>> {
        self.chi2(k)?
            .and_then(|o| o.histogram.as_ref())
            .map(|h| grid(py, &h.observed, h.nx, h.ny))
            .transpose()
    }

    /// Expected counts at incident direction `k`, like [`BsdfOutcome::observed`].
    fn expected<'py>(
        &self,
        py: Python<'py>,
        k: usize,
    ) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        self.chi2(k)?
            .and_then(|o| o.histogram.as_ref())
            .map(|h| grid(py, &h.expected, h.nx, h.ny))
            .transpose()
    }

    /// Write the CLI's heat-map PNG of the chi-square test at incident direction `k`.
    fn write_heatmap(&self, py: Python<'_>, path: PathBuf, k: usize) -> PyResult<()> {
        let o = self.chi2(k)?.ok_or_else(|| {
            value_error(format!(
                "no heat map to draw: incident direction {k} stopped before its chi-square test ({})",
                self.inner.incident[k].reason
            ))
        })?;
        let canvas = mcverify::study::chi2::report::draw_case(o).ok_or_else(|| {
            value_error(format!(
                "no heat map to draw: the chi-square test stopped before binning ({})",
                o.reason
            ))
        })?;
        py.detach(|| canvas.write_png(&path))
            .map_err(|e| PyOSError::new_err(e.to_string()))
    }
}
