//! Python callables as the core's batch callbacks ([`mcverify::check::foreign::RowFn`],
//! [`mcverify::check::foreign::StreamFn`]), and the run that calls them.
//!
//! The test runs on a thread of its own while the calling (main) thread has detached from the
//! interpreter and wakes every [`POLL`] to run `check_signals`: CPython runs signal handlers on
//! the main thread only, so a Ctrl-C while the workers are busy is seen there, within a poll, and
//! cancels the test. Each callback attaches to the interpreter for its call alone, so the
//! harness bins, integrates and pools with the GIL released.
//!
//! What comes back from Python is checked before a byte of it is used: an exception becomes the
//! outcome's reason (`the pdf callback raised ZeroDivisionError: ...`), a KeyboardInterrupt
//! cancels the test and is re-raised to the caller, and a result of the wrong shape or dtype is a
//! rejection naming the callback, the shape expected and the shape returned.

use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Mutex, PoisonError};
use std::time::{Duration, Instant};

/// How often the detached caller wakes to look for a pending signal.
const POLL: Duration = Duration::from_millis(50);

/// The reason given to calls made after a cancel (the outcome is discarded: the caller gets the
/// KeyboardInterrupt).
const CANCELLED: &str = "the test was interrupted (KeyboardInterrupt)";

/// What the callbacks of one test share: the cancel flag and the exceptions to hand back.
pub struct Shared {
    cancelled: AtomicBool,
    /// A KeyboardInterrupt, from a callback or from the caller's signal check.
    interrupt: Mutex<Option<PyErr>>,
    /// The first other exception a callback raised (re-raised when `raise_errors`).
    first_error: Mutex<Option<PyErr>>,
    numpy: Py<PyModule>,
}

impl Shared {
    /// State for one test.
    pub fn new(py: Python<'_>) -> PyResult<Shared> {
        Ok(Shared {
            cancelled: AtomicBool::new(false),
            interrupt: Mutex::new(None),
            first_error: Mutex::new(None),
            numpy: py.import("numpy")?.unbind(),
        })
    }

    fn cancel(&self, e: PyErr) {
        self.cancelled.store(true, Ordering::SeqCst);
        let mut slot = self
            .interrupt
            .lock()
            .unwrap_or_else(PoisonError::into_inner);
        slot.get_or_insert(e);
    }

    /// The KeyboardInterrupt to re-raise, if the test was interrupted.
    pub fn take_interrupt(&self) -> Option<PyErr> {
        self.interrupt
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .take()
    }

    /// The first exception a callback raised, if any.
    pub fn take_error(&self) -> Option<PyErr> {
        self.first_error
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .take()
    }

    /// Turn a callback's exception into a reason (a KeyboardInterrupt cancels the test).
    fn reason(&self, py: Python<'_>, callback: &str, e: PyErr) -> String {
        if e.is_instance_of::<PyKeyboardInterrupt>(py) {
            self.cancel(e);
            return CANCELLED.into();
        }
        let ty = e
            .get_type(py)
            .qualname()
            .map(|s| s.to_string())
            .unwrap_or_else(|_| "Exception".into());
        let msg = e.value(py).str().map(|s| s.to_string()).unwrap_or_default();
        let mut slot = self
            .first_error
            .lock()
            .unwrap_or_else(PoisonError::into_inner);
        slot.get_or_insert(e);
        if msg.is_empty() {
            format!("the {callback} callback raised {ty}")
        } else {
            format!("the {callback} callback raised {ty}: {msg}")
        }
    }
}

/// The shape of what a callback must return: `rows` rows of `cols` values, or a flat array of
/// `rows` values when `cols` is `None`.
fn shape_text(rows: usize, cols: Option<usize>) -> String {
    match cols {
        Some(c) => format!("({rows}, {c})"),
        None => format!("({rows},)"),
    }
}

/// One Python callable with the shapes of its input and output.
pub struct Callback<'s> {
    /// `sample`, `pdf` or `inverse` (for messages).
    pub name: &'static str,
    /// The callable.
    pub func: Py<PyAny>,
    /// Columns of the input rows (`None`: passed as a flat array).
    pub in_cols: Option<usize>,
    /// Columns of the output rows (`None`: a flat array).
    pub out_cols: Option<usize>,
    /// The test's shared state.
    pub shared: &'s Shared,
    /// Most rows this callable may be given in one test (`u64::MAX`: no limit), and how many it
    /// was given so far. The pdf has one: a density whose rounding noise the cubature cannot
    /// integrate (single-precision code tested with `precision="f64"`) would make the cell
    /// integrals refine every cell level after level, for hours; past the budget the test is
    /// rejected with a reason that says so.
    pub budget: u64,
    /// Rows given so far.
    pub used: AtomicU64,
}

impl Callback<'_> {
    /// Copy the callable's return value `ret` into `out`, checking dtype and shape.
    fn store(
        &self,
        py: Python<'_>,
        ret: Bound<'_, PyAny>,
        rows: usize,
        out: &mut [f64],
    ) -> Result<(), String> {
        let np = self.shared.numpy.bind(py);
        let name = self.name;
        let expected = shape_text(rows, self.out_cols);
        let arr = np.call_method1("asarray", (ret,)).map_err(|e| {
            format!(
                "the {name} callback returned something numpy cannot read as an array (expected shape {expected}): {e}"
            )
        })?;
        let got = |what: &str| -> Result<String, String> {
            arr.getattr(what)
                .and_then(|v| v.str())
                .map(|s| s.to_string())
                .map_err(|e| format!("the {name} callback's result has no {what}: {e}"))
        };
        let kind: String = arr
            .getattr("dtype")
            .and_then(|d| d.getattr("kind"))
            .and_then(|k| k.extract())
            .map_err(|e| format!("the {name} callback's result has no dtype: {e}"))?;
        if !matches!(kind.as_str(), "f" | "i" | "u") {
            return Err(format!(
                "the {name} callback returned an array of dtype {} (expected float64 or float32, shape {expected})",
                got("dtype")?
            ));
        }
        let shape: Vec<usize> = arr
            .getattr("shape")
            .and_then(|s| s.extract())
            .map_err(|e| format!("the {name} callback's result has no shape: {e}"))?;
        let want: Vec<usize> = match self.out_cols {
            Some(c) => vec![rows, c],
            None => vec![rows],
        };
        if shape != want {
            return Err(format!(
                "the {name} callback returned shape {} for {rows} inputs (expected {expected})",
                got("shape")?
            ));
        }
        let itemsize: usize = arr
            .getattr("dtype")
            .and_then(|d| d.getattr("itemsize"))
            .and_then(|k| k.extract())
            .map_err(|e| format!("the {name} callback's result has no dtype: {e}"))?;
        // float32 (what single-precision code returns) is widened while it is copied in: one
        // pass over the values, no float64 array made first (which took a pass and fresh pages).
        let single = kind == "f" && itemsize == 4;
        let kwargs = PyDict::new(py);
        let dtype = if single { "float32" } else { "float64" };
        kwargs
            .set_item("dtype", np.getattr(dtype).map_err(|e| e.to_string())?)
            .map_err(|e| e.to_string())?;
        let flat = np
            .call_method("ascontiguousarray", (arr,), Some(&kwargs))
            .and_then(|a| a.call_method1("reshape", (-1,)))
            .map_err(|e| format!("the {name} callback's result cannot be read as {dtype}: {e}"))?;
        let unreadable =
            |e: &dyn std::fmt::Display| format!("the {name} callback's result cannot be read: {e}");
        if single {
            let ro: numpy::PyReadonlyArray1<'_, f32> =
                flat.extract().map_err(|e| unreadable(&e))?;
            let values = ro.as_slice().map_err(|e| unreadable(&e))?;
            for (o, &v) in out.iter_mut().zip(values) {
                *o = f64::from(v);
            }
        } else {
            let ro: numpy::PyReadonlyArray1<'_, f64> =
                flat.extract().map_err(|e| unreadable(&e))?;
            out.copy_from_slice(ro.as_slice().map_err(|e| unreadable(&e))?);
        }
        Ok(())
    }

    /// Call the callable on input rows, filling `out`.
    pub fn rows(&self, input: &[f64], out: &mut [f64]) -> Result<(), String> {
        if self.shared.cancelled.load(Ordering::SeqCst) {
            return Err(CANCELLED.into());
        }
        let rows = input.len() / self.in_cols.unwrap_or(1);
        let used = self.used.fetch_add(rows as u64, Ordering::SeqCst) + rows as u64;
        if used > self.budget {
            return Err(format!(
                "the cell integrals would need more than {} values of the {} callback: the cubature \
                 refines while its rules disagree, and rounding noise (a density computed in single \
                 precision) never lets them agree to 1e-10; if the density is float32 code, pass \
                 precision=\"f32\"",
                self.budget, self.name
            ));
        }
        // The input is copied before attaching, so the other worker's call need not wait for
        // the copy; numpy then owns the vector without copying it again.
        let input = input.to_vec();
        Python::attach(|py| {
            let arr = numpy::PyArray1::from_vec(py, input);
            let arg = match self.in_cols {
                Some(c) => {
                    use numpy::PyArrayMethods;
                    arr.reshape([rows, c])
                        .map_err(|e| format!("cannot shape the {} input: {e}", self.name))?
                        .into_any()
                }
                None => arr.into_any(),
            };
            match self.func.bind(py).call1((arg,)) {
                Ok(ret) => self.store(py, ret, rows, out),
                Err(e) => Err(self.shared.reason(py, self.name, e)),
            }
        })
    }

    /// Call the stream form `sample(rng, n)`, `rng` a numpy Generator over the PCG64 stream of
    /// 128-bit state `state` with increment 0 (the core's `Pcg64Mcg`: numpy's PCG64 steps
    /// `state * multiplier + inc` and then outputs XSL-RR, as rand_pcg's MCG does).
    pub fn stream(&self, state: u128, out: &mut [f64]) -> Result<(), String> {
        if self.shared.cancelled.load(Ordering::SeqCst) {
            return Err(CANCELLED.into());
        }
        Python::attach(|py| {
            let rows = out.len() / self.out_cols.unwrap_or(1);
            let rng = generator(py, self.shared.numpy.bind(py), state)
                .map_err(|e| format!("cannot make the numpy Generator for a chunk: {e}"))?;
            match self.func.bind(py).call1((rng, rows)) {
                Ok(ret) => self.store(py, ret, rows, out),
                Err(e) => Err(self.shared.reason(py, self.name, e)),
            }
        })
    }
}

/// A `numpy.random.Generator` whose bit generator is PCG64 at `state` with increment 0.
pub fn generator<'py>(
    py: Python<'py>,
    np: &Bound<'py, PyModule>,
    state: u128,
) -> PyResult<Bound<'py, PyAny>> {
    let random = np.getattr("random")?;
    // Seeded with 0 only to skip the OS entropy read: the state is replaced at once.
    let bg = random.getattr("PCG64")?.call1((0,))?;
    let inner = PyDict::new(py);
    inner.set_item("state", state)?;
    inner.set_item("inc", 0)?;
    let st = PyDict::new(py);
    st.set_item("bit_generator", "PCG64")?;
    st.set_item("state", inner)?;
    st.set_item("has_uint32", 0)?;
    st.set_item("uinteger", 0)?;
    bg.setattr("state", st)?;
    random.getattr("Generator")?.call1(PyTuple::new(py, [bg])?)
}

/// Run `body` on a thread of its own with the caller detached from the interpreter, checking
/// for signals every [`POLL`]: a pending KeyboardInterrupt cancels the test (callbacks return at
/// once) and is returned after the thread ends. A panic on the thread is a `RuntimeError`.
pub fn run_detached<T: Send>(
    py: Python<'_>,
    shared: &Shared,
    body: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    let done = AtomicBool::new(false);
    let joined = std::thread::scope(|s| {
        let handle = s.spawn(|| {
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(body));
            done.store(true, Ordering::SeqCst);
            r
        });
        loop {
            py.detach(|| {
                let t0 = Instant::now();
                while !done.load(Ordering::SeqCst) && t0.elapsed() < POLL {
                    std::thread::sleep(Duration::from_millis(1));
                }
            });
            if done.load(Ordering::SeqCst) {
                break;
            }
            if let Err(e) = py.check_signals() {
                shared.cancel(e);
            }
        }
        // The thread has finished its body; joining only collects it.
        py.detach(|| handle.join())
    });
    if let Some(e) = shared.take_interrupt() {
        return Err(e);
    }
    match joined {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(payload)) | Err(payload) => Err(PyRuntimeError::new_err(format!(
            "mcverify panicked (a bug: please report it): {}",
            mcverify::stats::chi2::panic_message(payload.as_ref())
        ))),
    }
}
