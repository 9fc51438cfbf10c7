//! `mcv_bsdf` (a BSDF as C function pointers on batches of rows) and `mcv_test_bsdf`, which
//! runs the core's [`test_foreign_bsdf_at`] on it (the Rust BSDF adapter's checks and
//! reasons), and `mcv_bsdf_outcome`, the verdict per incident direction.
//!
//! Row layouts (row-major, `n` rows per call): `sample` reads rows of 6 doubles `(wi, u_lobe,
//! u1, u2)` and writes rows of 5 `(wo, pdf, weight)` plus one `int` flag per row (1: a direction
//! was returned, 0: none); `eval` and `pdf` read rows of 6 `(wi, wo)` and write one value per
//! row. The callbacks are called from one thread at a time (the thread running the test), so
//! they need not be reentrant. A non-zero return ends the test at that incident direction,
//! rejected with the check `callback` and a reason naming the callback, the BSDF and the code.

use crate::config::McvConfig;
use crate::{Error, c_string, deref, free_box, guard, write_out};
use mcverify_core::bsdf::Lobes;
use mcverify_core::check::bsdf::{BsdfConfig, BsdfOutcome, direction_at, incident_sweep};
use mcverify_core::check::foreign_bsdf::{ForeignBsdf, test_foreign_bsdf_at};
use mcverify_core::stats::chi2::BatchResult;
use std::ffi::{CStr, CString, c_char, c_int, c_void};

/// `int (*)(const double *in, size_t n, double *out, int *valid, void *user)`.
pub type BsdfSampleFn =
    unsafe extern "C" fn(*const f64, usize, *mut f64, *mut c_int, *mut c_void) -> c_int;
/// `int (*)(const double *in, size_t n, double *out, void *user)`.
pub type BsdfPairFn = unsafe extern "C" fn(*const f64, usize, *mut f64, *mut c_void) -> c_int;

/// Scatters to the side of `wi`.
pub const MCV_LOBE_REFLECTION: c_int = 1;
/// Scatters to the other side.
pub const MCV_LOBE_TRANSMISSION: c_int = 2;

/// A BSDF as callbacks; the C struct `mcv_bsdf` (same fields, same order).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct McvBsdf {
    /// `sizeof(mcv_bsdf)` of the caller's header, checked before any other field is read.
    pub struct_size: usize,
    /// The model's name (UTF-8, NUL-terminated): keys the random streams with the seed.
    pub name: *const c_char,
    /// Passed unchanged to every callback.
    pub user: *mut c_void,
    /// The sampler (required).
    pub sample: Option<BsdfSampleFn>,
    /// `f(wi, wo)` without the cosine (required).
    pub eval: Option<BsdfPairFn>,
    /// The density of `sample`'s `wo` w.r.t. solid angle (required).
    pub pdf: Option<BsdfPairFn>,
    /// `MCV_LOBE_REFLECTION`, `MCV_LOBE_TRANSMISSION` or both or-ed.
    pub lobes: c_int,
    /// Non-zero: the model claims reciprocity (checked).
    pub reciprocal: c_int,
    /// Non-zero: the model claims to lose no energy (albedo 1, checked).
    pub lossless: c_int,
    /// Index of refraction above the surface (z > 0).
    pub ior_above: f64,
    /// Index of refraction below.
    pub ior_below: f64,
    /// Samples per direction through the pointwise checks (0: 10^5).
    pub checks: u64,
    /// Polar angles of the incident directions in degrees (NULL: the default sweep).
    pub incident_deg: *const f64,
    /// Number of angles at `incident_deg`.
    pub n_incident: usize,
}

/// The user pointer (handed back to the caller's callbacks only, from one thread at a time).
#[derive(Clone, Copy)]
struct User(*mut c_void);

// SAFETY: the pointer is never dereferenced here, only passed to the caller's callbacks, which
// the foreign BSDF adapter calls from the thread running the test, one call at a time; `Sync`
// is needed only because the core's callback types are `Sync` (a test may run on a pool thread).
unsafe impl Send for User {}
// SAFETY: as for `Send` above.
unsafe impl Sync for User {}

impl User {
    fn ptr(self) -> *mut c_void {
        self.0
    }
}

/// `the eval callback of BSDF "name" returned error code 3`.
fn code(callback: &str, name: &str, code: c_int) -> BatchResult {
    if code == 0 {
        Ok(())
    } else {
        Err(format!(
            "the {callback} callback of BSDF \"{name}\" returned error code {code}"
        ))
    }
}

/// A BSDF outcome (opaque to C), with the C strings its accessors lend.
#[derive(Debug)]
pub struct McvBsdfOutcome {
    /// The core's outcome.
    pub outcome: BsdfOutcome,
    reason: CString,
    json: CString,
    /// Per direction: check name ("" when passed) and reason.
    incident: Vec<(CString, CString)>,
}

impl McvBsdfOutcome {
    fn new(outcome: BsdfOutcome) -> Self {
        let json =
            serde_json::to_string(&outcome).unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"));
        McvBsdfOutcome {
            reason: c_string(&outcome.reason),
            json: c_string(&json),
            incident: outcome
                .incident
                .iter()
                .map(|o| {
                    (
                        c_string(o.check.map_or("", |c| c.name())),
                        c_string(&o.reason),
                    )
                })
                .collect(),
            outcome,
        }
    }
}

/// The BSDF behind `bsdf` once its `struct_size` is this library's.
///
/// # Safety
/// `bsdf` is NULL or points to a caller's `mcv_bsdf` of any header version (each starts with
/// its `size_t struct_size`) that nothing writes during the call.
unsafe fn checked<'a>(bsdf: *const McvBsdf) -> Result<&'a McvBsdf, Error> {
    const FUNC: &str = "mcv_test_bsdf";
    if bsdf.is_null() {
        return Err(Error::null(FUNC, "bsdf"));
    }
    // SAFETY: not NULL; every version of the struct starts with an aligned `size_t`.
    let size = unsafe { bsdf.cast::<usize>().read() };
    let ours = std::mem::size_of::<McvBsdf>();
    if size != ours {
        return Err(Error::invalid(
            FUNC,
            format!(
                "bsdf->struct_size = {size}, but this library's mcv_bsdf is {ours} bytes: set it \
                 to sizeof(mcv_bsdf) (mcv_bsdf b = MCV_BSDF_INIT;) and compile against this \
                 library's mcverify.h"
            ),
        ));
    }
    // SAFETY: same size as ours, live and unwritten for the call by the caller's contract.
    unsafe { deref(bsdf, FUNC, "bsdf") }
}

/// Run the BSDF adapter on `bsdf`: at each incident direction the pointwise checks, the grid
/// checks, the normalisation, the returned fraction and the chi-square test of the sampled
/// directions, and the white furnace (see `mcverify.h`). From `config`: samples, seed, alpha
/// (the sweep's family-wise rate), resolution, batch and threads. On `MCV_OK` `*out` holds the
/// outcome (free it with `mcv_bsdf_outcome_free`); on an error `*out` is NULL and
/// `mcv_last_error` says why.
///
/// # Safety
/// `config` is NULL or a live handle nobody writes during the call; `bsdf` is NULL or points to
/// an `mcv_bsdf` whose `name` is NULL or a NUL-terminated string, whose `incident_deg` is NULL
/// or holds `n_incident` doubles, and whose callbacks follow the header's contract; `out` is
/// NULL or valid for writing a pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_test_bsdf(
    config: *const McvConfig,
    bsdf: *const McvBsdf,
    out: *mut *mut McvBsdfOutcome,
) -> c_int {
    const FUNC: &str = "mcv_test_bsdf";
    guard(|| {
        if !out.is_null() {
            // SAFETY: not NULL and writable by the caller's contract.
            unsafe { out.write(std::ptr::null_mut()) };
        }
        // SAFETY: the caller's contract on each pointer.
        let (c, b) = unsafe { (deref(config, FUNC, "config")?, checked(bsdf)?) };
        if out.is_null() {
            return Err(Error::null(FUNC, "out"));
        }
        if b.name.is_null() {
            return Err(Error::null(FUNC, "bsdf->name"));
        }
        // SAFETY: not NULL; a NUL-terminated string alive for the call (caller's contract).
        let name = unsafe { CStr::from_ptr(b.name) }
            .to_str()
            .map_err(|e| Error::invalid(FUNC, format!("bsdf->name is not UTF-8: {e}")))?;
        let (Some(sample), Some(eval), Some(pdf)) = (b.sample, b.eval, b.pdf) else {
            return Err(Error::invalid(
                FUNC,
                "bsdf: sample, eval and pdf must all be set",
            ));
        };
        if !(1..=3).contains(&b.lobes) {
            return Err(Error::invalid(
                FUNC,
                format!(
                    "bsdf->lobes = {}: set MCV_LOBE_REFLECTION, MCV_LOBE_TRANSMISSION or both or-ed",
                    b.lobes
                ),
            ));
        }
        let lobes = Lobes {
            reflection: b.lobes & MCV_LOBE_REFLECTION != 0,
            transmission: b.lobes & MCV_LOBE_TRANSMISSION != 0,
        };
        for (field, v) in [("ior_above", b.ior_above), ("ior_below", b.ior_below)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid(
                    FUNC,
                    format!("bsdf->{field} = {v} must be finite and > 0"),
                ));
            }
        }
        let wis = if b.incident_deg.is_null() {
            incident_sweep(lobes)
        } else {
            if b.n_incident == 0 || b.n_incident > 1024 {
                return Err(Error::invalid(
                    FUNC,
                    format!("bsdf->n_incident = {} must be in 1..=1024", b.n_incident),
                ));
            }
            // SAFETY: not NULL and `n_incident` readable doubles by the caller's contract.
            let t = unsafe { std::slice::from_raw_parts(b.incident_deg, b.n_incident) };
            if let Some(x) = t.iter().find(|x| !(0.0..=180.0).contains(*x)) {
                return Err(Error::invalid(
                    FUNC,
                    format!("bsdf->incident_deg holds {x}: angles must be in [0, 180] degrees"),
                ));
            }
            t.iter().map(|&x| direction_at(x)).collect()
        };
        let cfg = BsdfConfig {
            samples: c.cfg.samples,
            checks: if b.checks == 0 { 100_000 } else { b.checks },
            seed: c.cfg.seed,
            resolution: c.cfg.resolution,
            family_alpha: c.cfg.alpha,
            ..BsdfConfig::default()
        };
        let user = User(b.user);
        let sample_fn = |rows: &[f64], o: &mut [f64], valid: &mut [bool]| -> BatchResult {
            let n = valid.len();
            if rows.len() != 6 * n || o.len() != 5 * n {
                return Err("internal error: the sample callback's rows do not match".into());
            }
            let mut flags: Vec<c_int> = vec![0; n];
            // SAFETY: `rows` holds 6n readable doubles, `o` 5n writable ones and `flags` n
            // writable ints, all alive for the call; `sample` and `user` are the caller's.
            let r = unsafe {
                sample(
                    rows.as_ptr(),
                    n,
                    o.as_mut_ptr(),
                    flags.as_mut_ptr(),
                    user.ptr(),
                )
            };
            code("sample", name, r)?;
            for (v, f) in valid.iter_mut().zip(flags) {
                *v = f != 0;
            }
            Ok(())
        };
        let pair = |f: BsdfPairFn, what: &'static str| {
            move |rows: &[f64], o: &mut [f64]| -> BatchResult {
                let n = o.len();
                if rows.len() != 6 * n {
                    return Err(format!(
                        "internal error: the {what} callback's rows do not match"
                    ));
                }
                // SAFETY: `rows` holds 6n readable doubles and `o` n writable ones, alive for
                // the call; `f` and `user` are the caller's.
                code(what, name, unsafe {
                    f(rows.as_ptr(), n, o.as_mut_ptr(), user.ptr())
                })
            }
        };
        let eval_fn = pair(eval, "eval");
        let pdf_fn = pair(pdf, "pdf");
        let (above, below) = (b.ior_above, b.ior_below);
        let ior = move |w: glam::DVec3| if w.z < 0.0 { below } else { above };
        let fb = ForeignBsdf {
            name: name.to_string(),
            lobes,
            reciprocal: b.reciprocal != 0,
            lossless: b.lossless != 0,
            ior: Some(&ior),
            support: None,
            batch: c.batch,
            sample: &sample_fn,
            eval: &eval_fn,
            pdf: &pdf_fn,
        };
        let run = || test_foreign_bsdf_at(&fb, &wis, &cfg);
        let result = match c.threads {
            0 => run(),
            n => rayon::ThreadPoolBuilder::new()
                .num_threads(n as usize)
                .build()
                .map_err(|e| Error::invalid(FUNC, format!("could not start {n} threads: {e}")))?
                .install(run),
        };
        let outcome = result.map_err(|e| Error::invalid(FUNC, e))?;
        let p = Box::into_raw(Box::new(McvBsdfOutcome::new(outcome)));
        // SAFETY: checked not NULL above, writable by the caller's contract.
        unsafe { write_out(out, p, FUNC, "out") }
    })
}

/// Read one value of the outcome behind `o` into `*out`.
///
/// # Safety
/// `o` is NULL or a live outcome handle; `out` is NULL or valid for writing a `T`.
unsafe fn field<T>(
    o: *const McvBsdfOutcome,
    out: *mut T,
    func: &'static str,
    get: impl FnOnce(&McvBsdfOutcome) -> Result<T, Error>,
) -> c_int {
    guard(|| {
        // SAFETY: forwarded from the caller's contract.
        let o = unsafe { deref(o, func, "outcome") }?;
        let v = get(o)?;
        // SAFETY: forwarded from the caller's contract.
        unsafe { write_out(out, v, func, "out") }
    })
}

/// Direction `k` of `o`, or the error naming the range.
fn at<'a>(
    o: &'a McvBsdfOutcome,
    k: usize,
    func: &str,
) -> Result<&'a mcverify_core::check::bsdf::IncidentOutcome, Error> {
    let n = o.outcome.incident.len();
    o.outcome
        .incident
        .get(k)
        .ok_or_else(|| Error::invalid(func, format!("k = {k}: the outcome has {n} directions")))
}

/// Free a BSDF outcome (NULL does nothing).
///
/// # Safety
/// `o` is NULL or a handle from `mcv_test_bsdf`, not used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_bsdf_outcome_free(o: *mut McvBsdfOutcome) {
    guard(|| {
        // SAFETY: forwarded from the caller's contract.
        unsafe { free_box(o) };
        Ok(())
    });
}

/// 1 if every incident direction passed every check, else 0.
///
/// # Safety
/// `o` is NULL or a live outcome handle; `out` is NULL or valid for writing an `int`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_bsdf_outcome_accepted(
    o: *const McvBsdfOutcome,
    out: *mut c_int,
) -> c_int {
    // SAFETY: forwarded from the caller's contract.
    unsafe {
        field(o, out, "mcv_bsdf_outcome_accepted", |o| {
            Ok(o.outcome.passed as c_int)
        })
    }
}

/// The first failing direction's reason, or a summary; valid until the outcome is freed.
///
/// # Safety
/// `o` is NULL or a live outcome handle; `out` is NULL or valid for writing a pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_bsdf_outcome_reason(
    o: *const McvBsdfOutcome,
    out: *mut *const c_char,
) -> c_int {
    // SAFETY: forwarded from the caller's contract.
    unsafe { field(o, out, "mcv_bsdf_outcome_reason", |o| Ok(o.reason.as_ptr())) }
}

/// The whole outcome as JSON; valid until the outcome is freed.
///
/// # Safety
/// `o` is NULL or a live outcome handle; `out` is NULL or valid for writing a pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_bsdf_outcome_json(
    o: *const McvBsdfOutcome,
    out: *mut *const c_char,
) -> c_int {
    // SAFETY: forwarded from the caller's contract.
    unsafe { field(o, out, "mcv_bsdf_outcome_json", |o| Ok(o.json.as_ptr())) }
}

/// Number of incident directions tested.
///
/// # Safety
/// `o` is NULL or a live outcome handle; `out` is NULL or valid for writing a `size_t`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_bsdf_outcome_incidents(
    o: *const McvBsdfOutcome,
    out: *mut usize,
) -> c_int {
    // SAFETY: forwarded from the caller's contract.
    unsafe {
        field(o, out, "mcv_bsdf_outcome_incidents", |o| {
            Ok(o.outcome.incident.len())
        })
    }
}

/// Direction `k`'s polar angle (degrees) and whether it passed (1) or not (0).
///
/// # Safety
/// `o` is NULL or a live outcome handle; `theta_deg` and `passed` are NULL or valid for one
/// write each.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_bsdf_outcome_incident(
    o: *const McvBsdfOutcome,
    k: usize,
    theta_deg: *mut f64,
    passed: *mut c_int,
) -> c_int {
    const FUNC: &str = "mcv_bsdf_outcome_incident";
    guard(|| {
        // SAFETY: forwarded from the caller's contract.
        let o = unsafe { deref(o, FUNC, "outcome") }?;
        let i = at(o, k, FUNC)?;
        // SAFETY: forwarded from the caller's contract.
        unsafe {
            write_out(theta_deg, i.theta_deg, FUNC, "theta_deg")?;
            write_out(passed, i.passed as c_int, FUNC, "passed")
        }
    })
}

/// Direction `k`'s failed check (`"weight"`, `"sample pdf"`, `"furnace"`, `"callback"`, ...; `""`
/// when it passed) and its reason; both valid until the outcome is freed.
///
/// # Safety
/// `o` is NULL or a live outcome handle; `check` and `reason` are NULL or valid for one write
/// each.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_bsdf_outcome_incident_reason(
    o: *const McvBsdfOutcome,
    k: usize,
    check: *mut *const c_char,
    reason: *mut *const c_char,
) -> c_int {
    const FUNC: &str = "mcv_bsdf_outcome_incident_reason";
    guard(|| {
        // SAFETY: forwarded from the caller's contract.
        let o = unsafe { deref(o, FUNC, "outcome") }?;
        at(o, k, FUNC)?;
        let (c, r) = &o.incident[k];
        // SAFETY: forwarded from the caller's contract.
        unsafe {
            write_out(check, c.as_ptr(), FUNC, "check")?;
            write_out(reason, r.as_ptr(), FUNC, "reason")
        }
    })
}

/// Direction `k`'s numbers, each NaN when its step did not run: the chi-square p-value, the pdf's
/// integral, the returned fraction, the furnace albedo (cubature) and the mean weight.
///
/// # Safety
/// `o` is NULL or a live outcome handle; each other pointer is NULL or valid for one write.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_bsdf_outcome_incident_values(
    o: *const McvBsdfOutcome,
    k: usize,
    p_value: *mut f64,
    pdf_integral: *mut f64,
    returned_fraction: *mut f64,
    albedo: *mut f64,
    mean_weight: *mut f64,
) -> c_int {
    const FUNC: &str = "mcv_bsdf_outcome_incident_values";
    guard(|| {
        // SAFETY: forwarded from the caller's contract.
        let o = unsafe { deref(o, FUNC, "outcome") }?;
        let i = at(o, k, FUNC)?;
        let nan = f64::NAN;
        let f = i.furnace.as_ref();
        // SAFETY: forwarded from the caller's contract.
        unsafe {
            write_out(
                p_value,
                i.chi2.as_ref().and_then(|c| c.p_value).unwrap_or(nan),
                FUNC,
                "p_value",
            )?;
            write_out(
                pdf_integral,
                i.pdf_integral.unwrap_or(nan),
                FUNC,
                "pdf_integral",
            )?;
            write_out(
                returned_fraction,
                i.returned_fraction.unwrap_or(nan),
                FUNC,
                "returned_fraction",
            )?;
            write_out(albedo, f.map_or(nan, |f| f.cubature), FUNC, "albedo")?;
            write_out(
                mean_weight,
                f.map_or(nan, |f| f.mean_weight),
                FUNC,
                "mean_weight",
            )
        }
    })
}

#[cfg(test)]
mod tests {
    /// The fields of `mcv_bsdf` in the header, in order, are those of [`McvBsdf`].
    #[test]
    fn the_header_struct_matches() {
        let header = include_str!("../include/mcverify.h");
        let body = header
            .split("typedef struct mcv_bsdf {")
            .nth(1)
            .unwrap()
            .split("} mcv_bsdf;")
            .next()
            .unwrap();
        let h: Vec<&str> = body
            .lines()
            .map(str::trim)
            .filter(|l| l.ends_with(';') && !l.starts_with('*') && !l.starts_with("/*"))
            .map(|l| l.trim_end_matches(';').rsplit([' ', '*']).next().unwrap())
            .collect();
        let src = include_str!("bsdf.rs");
        let body = src
            .split("pub struct McvBsdf {")
            .nth(1)
            .unwrap()
            .split("\n}")
            .next()
            .unwrap();
        let r: Vec<&str> = body
            .lines()
            .filter_map(|l| l.trim().strip_prefix("pub "))
            .map(|l| l.split(':').next().unwrap())
            .collect();
        assert_eq!(h, r);
        assert_eq!(h.len(), 14);
    }
}
