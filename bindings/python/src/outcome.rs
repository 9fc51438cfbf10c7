//! The native result of one test: the core's `Outcome`, serialised exactly as `mcverify chi2
//! --json` serialises a case, its histograms as numpy arrays, and the CLI's heat-map writer.

use numpy::{IntoPyArray, PyArray2};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use std::path::PathBuf;

/// One test's outcome (wrapped by `mcverify.Chi2Result`).
#[pyclass(frozen, module = "mcverify._mcverify", name = "Outcome")]
pub struct Outcome {
    inner: mcverify::stats::chi2::Outcome,
    /// For a gate case: its JSON (id, planted, defect, pass and the outcome's fields).
    case_json: Option<String>,
}

impl Outcome {
    /// Wrap an outcome; `case_json` is the gate case's own JSON, if it is one.
    pub fn new(inner: mcverify::stats::chi2::Outcome, case_json: Option<String>) -> Outcome {
        Outcome { inner, case_json }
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
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(a.into_pyarray(py))
}

#[pymethods]
impl Outcome {
    /// The fields of `mcverify chi2 --json`'s `cases[]` entries (for a gate case, the case's
    /// whole entry), as JSON text.
    fn json(&self) -> PyResult<String> {
        match &self.case_json {
            Some(s) => Ok(s.clone()),
            None => {
                serde_json::to_string(&self.inner).map_err(|e| PyValueError::new_err(e.to_string()))
            }
        }
    }

    /// Observed counts, shape `(ny, nx)` (uint64), or `None` when the test stopped before
    /// binning (a failed pre-check).
    fn observed<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<u64>>>> {
        self.inner
            .histogram
            .as_ref()
            .map(|h| grid(py, &h.observed, h.nx, h.ny))
            .transpose()
    }

    /// Expected counts, shape `(ny, nx)` (float64), or `None` like [`Outcome::observed`].
    fn expected<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        self.inner
            .histogram
            .as_ref()
            .map(|h| grid(py, &h.expected, h.nx, h.ny))
            .transpose()
    }

    /// Write the heat-map PNG the CLI writes for a case (observed, expected, standardised
    /// difference, scatter of the first points) to `path`. Raises `ValueError` when there is no
    /// histogram to draw and `OSError` when the file cannot be written.
    fn write_heatmap(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let canvas = mcverify::study::chi2::report::draw_case(&self.inner).ok_or_else(|| {
            PyValueError::new_err(format!(
                "no heat map to draw: the test stopped before binning ({})",
                self.inner.reason
            ))
        })?;
        py.detach(|| canvas.write_png(&path))
            .map_err(|e| PyOSError::new_err(e.to_string()))
    }
}
