//! `mcv_outcome`: a finished test's verdict and numbers (the core's [`Outcome`]), with the C
//! strings and arrays its accessors lend out; they stay valid until `mcv_outcome_free`.

use crate::{Error, c_string, deref, free_box, guard, write_out};
use mcverify_core::stats::chi2::Outcome;
use std::ffi::{CString, c_char, c_int};

/// A test's outcome (opaque to C).
#[derive(Debug)]
pub struct McvOutcome {
    /// The core's outcome.
    pub outcome: Outcome,
    name: CString,
    reason: CString,
    json: CString,
}

impl McvOutcome {
    /// Wrap `outcome`, making the C strings its accessors return.
    pub fn new(outcome: Outcome) -> McvOutcome {
        let json =
            serde_json::to_string(&outcome).unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"));
        McvOutcome {
            name: c_string(&outcome.name),
            reason: c_string(&outcome.reason),
            json: c_string(&json),
            outcome,
        }
    }
}

/// Read one field of the outcome behind `o` into `*out`.
///
/// # Safety
/// `o` is NULL or a live outcome handle; `out` is NULL or valid for writing a `T`.
unsafe fn field<T>(
    o: *const McvOutcome,
    out: *mut T,
    func: &'static str,
    get: impl FnOnce(&McvOutcome) -> T,
) -> c_int {
    guard(|| {
        // SAFETY: forwarded from the caller's contract.
        let o = unsafe { deref(o, func, "outcome") }?;
        // SAFETY: forwarded from the caller's contract.
        unsafe { write_out(out, get(o), func, "out") }
    })
}

/// Free an outcome (NULL does nothing); its strings and arrays go with it.
///
/// # Safety
/// `o` is NULL or a handle from `mcv_test_warp`, not used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_outcome_free(o: *mut McvOutcome) {
    guard(|| {
        // SAFETY: forwarded from the caller's contract.
        unsafe { free_box(o) };
        Ok(())
    });
}

/// 1 if the test accepted the claimed density, 0 if it rejected it.
///
/// # Safety
/// `o` is NULL or a live outcome handle; `out` is NULL or valid for writing an `int`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_outcome_accepted(o: *const McvOutcome, out: *mut c_int) -> c_int {
    // SAFETY: forwarded from the caller's contract.
    unsafe {
        field(o, out, "mcv_outcome_accepted", |o| {
            o.outcome.accepted as c_int
        })
    }
}

/// The p-value P(chi^2_dof >= statistic), NaN when the test stopped before it.
///
/// # Safety
/// `o` is NULL or a live outcome handle; `out` is NULL or valid for writing a `double`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_outcome_p_value(o: *const McvOutcome, out: *mut f64) -> c_int {
    // SAFETY: forwarded from the caller's contract.
    unsafe {
        field(o, out, "mcv_outcome_p_value", |o| {
            o.outcome.p_value.unwrap_or(f64::NAN)
        })
    }
}

/// Pearson's statistic, NaN when the test stopped before it.
///
/// # Safety
/// `o` is NULL or a live outcome handle; `out` is NULL or valid for writing a `double`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_outcome_statistic(o: *const McvOutcome, out: *mut f64) -> c_int {
    // SAFETY: forwarded from the caller's contract.
    unsafe {
        field(o, out, "mcv_outcome_statistic", |o| {
            o.outcome.statistic.unwrap_or(f64::NAN)
        })
    }
}

/// Degrees of freedom (pooled cells - 1), -1 when the test stopped before the statistic.
///
/// # Safety
/// `o` is NULL or a live outcome handle; `out` is NULL or valid for writing an `int64_t`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_outcome_dof(o: *const McvOutcome, out: *mut i64) -> c_int {
    // SAFETY: forwarded from the caller's contract.
    unsafe {
        field(o, out, "mcv_outcome_dof", |o| {
            o.outcome.dof.map_or(-1, i64::from)
        })
    }
}

/// Samples drawn (the configured N).
///
/// # Safety
/// `o` is NULL or a live outcome handle; `out` is NULL or valid for writing a `uint64_t`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_outcome_samples(o: *const McvOutcome, out: *mut u64) -> c_int {
    // SAFETY: forwarded from the caller's contract.
    unsafe { field(o, out, "mcv_outcome_samples", |o| o.outcome.samples) }
}

/// The claimed density's integral over the domain (1 for a normalised density), NaN when not
/// computed.
///
/// # Safety
/// `o` is NULL or a live outcome handle; `out` is NULL or valid for writing a `double`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_outcome_pdf_integral(o: *const McvOutcome, out: *mut f64) -> c_int {
    // SAFETY: forwarded from the caller's contract.
    unsafe {
        field(o, out, "mcv_outcome_pdf_integral", |o| {
            o.outcome.pdf_integral.unwrap_or(f64::NAN)
        })
    }
}

/// The largest inverse round-trip error |u - inverse(sample(u))| seen, NaN without an inverse.
///
/// # Safety
/// `o` is NULL or a live outcome handle; `out` is NULL or valid for writing a `double`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_outcome_max_inverse_error(
    o: *const McvOutcome,
    out: *mut f64,
) -> c_int {
    // SAFETY: forwarded from the caller's contract.
    unsafe {
        field(o, out, "mcv_outcome_max_inverse_error", |o| {
            o.outcome.max_inverse_error.unwrap_or(f64::NAN)
        })
    }
}

/// Why the test accepted or rejected (the first failed check), valid until the outcome is freed.
///
/// # Safety
/// `o` is NULL or a live outcome handle; `out` is NULL or valid for writing a pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_outcome_reason(
    o: *const McvOutcome,
    out: *mut *const c_char,
) -> c_int {
    // SAFETY: forwarded from the caller's contract.
    unsafe { field(o, out, "mcv_outcome_reason", |o| o.reason.as_ptr()) }
}

/// The warp's name, valid until the outcome is freed.
///
/// # Safety
/// `o` is NULL or a live outcome handle; `out` is NULL or valid for writing a pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_outcome_name(o: *const McvOutcome, out: *mut *const c_char) -> c_int {
    // SAFETY: forwarded from the caller's contract.
    unsafe { field(o, out, "mcv_outcome_name", |o| o.name.as_ptr()) }
}

/// The outcome as one JSON object (the fields `chi2 --json` gives each case: name, accepted,
/// p_value, statistic, dof, samples, reason, pdf_integral, ...), valid until the outcome is freed.
///
/// # Safety
/// `o` is NULL or a live outcome handle; `out` is NULL or valid for writing a pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_outcome_json(o: *const McvOutcome, out: *mut *const c_char) -> c_int {
    // SAFETY: forwarded from the caller's contract.
    unsafe { field(o, out, "mcv_outcome_json", |o| o.json.as_ptr()) }
}

/// The histogram: `nx` x `ny` cells (row-major, cell (ix, iy) at iy * nx + ix; the sphere's x is
/// phi, its y is z), observed counts and expected counts, valid until the outcome is freed. A
/// test rejected before binning has none: 0 x 0 and NULL arrays (still `MCV_OK`).
///
/// # Safety
/// `o` is NULL or a live outcome handle; each other pointer is NULL or valid for one write.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_outcome_histogram(
    o: *const McvOutcome,
    nx: *mut u32,
    ny: *mut u32,
    observed: *mut *const u64,
    expected: *mut *const f64,
) -> c_int {
    const FUNC: &str = "mcv_outcome_histogram";
    guard(|| {
        // SAFETY: forwarded from the caller's contract.
        let o = unsafe { deref(o, FUNC, "outcome") }?;
        if nx.is_null() || ny.is_null() || observed.is_null() || expected.is_null() {
            return Err(Error::null(
                FUNC,
                "an out pointer (nx, ny, observed or expected)",
            ));
        }
        let (x, y, obs, exp) = match &o.outcome.histogram {
            Some(h) => (h.nx, h.ny, h.observed.as_ptr(), h.expected.as_ptr()),
            None => (0, 0, std::ptr::null(), std::ptr::null()),
        };
        // SAFETY: all four checked not NULL; the caller guarantees they are writable.
        unsafe {
            write_out(nx, x, FUNC, "nx")?;
            write_out(ny, y, FUNC, "ny")?;
            write_out(observed, obs, FUNC, "observed")?;
            write_out(expected, exp, FUNC, "expected")
        }
    })
}
