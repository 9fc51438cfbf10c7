//! `mcv_warp` (a warp as C function pointers on batches of rows), the keyed random stream a
//! stream sampler reads (`mcv_rng`), and `mcv_test_warp`, which runs the core's
//! [`test_foreign`] on them, in rayon's global pool or in a pool of the configured size. The
//! struct's leading `struct_size` and `MCV_ABI_VERSION` guard against a caller compiled against
//! another version of the header.
//!
//! Row layouts (row-major, `n` rows per call): a sampler maps rows of 2 uniforms to rows of
//! `dim` coordinates (line 1, plane 2, sphere 3); the density maps point rows to one value each;
//! the inverse maps point rows to rows of 2 uniforms (line: 1). The float variants take and fill
//! `float` rows; the harness converts (a uniform is rounded to a float below 1, so [0, 1) stays
//! [0, 1)); a float stream sampler's points are widened to doubles. A callback's non-zero
//! return ends the test, rejected, with a reason naming the callback, the warp and the code.

use crate::config::McvConfig;
use crate::outcome::McvOutcome;
use crate::support::{McvSupport, read as read_support};
use crate::{Error, deref, guard, guard_value, write_out};
use mcverify_core::check::foreign::{ForeignSampler, ForeignWarp, RowFn, StreamFn, test_foreign};
use mcverify_core::stats::chi2::BatchResult;
use mcverify_core::support::PointKind;
use rand::Rng;
use rand_pcg::Pcg64Mcg;
use std::ffi::{CStr, c_char, c_int, c_void};

/// `int (*)(const double *in, size_t n, double *out, void *user)`.
pub type MapFn = unsafe extern "C" fn(*const f64, usize, *mut f64, *mut c_void) -> c_int;
/// `int (*)(const float *in, size_t n, float *out, void *user)`.
pub type MapFnF = unsafe extern "C" fn(*const f32, usize, *mut f32, *mut c_void) -> c_int;
/// `int (*)(mcv_rng *rng, size_t n, double *out, void *user)`.
pub type StreamFnC = unsafe extern "C" fn(*mut McvRng, usize, *mut f64, *mut c_void) -> c_int;
/// `int (*)(mcv_rng *rng, size_t n, float *out, void *user)`.
pub type StreamFnCF = unsafe extern "C" fn(*mut McvRng, usize, *mut f32, *mut c_void) -> c_int;

/// The version of the C ABI (`MCV_ABI_VERSION` in the header): raised whenever a struct the
/// caller fills (`mcv_warp`) or a function's signature changes incompatibly. Version 1 is the
/// first with the version and `mcv_warp.struct_size` (the unversioned layout before it had no
/// leading size).
pub const MCV_ABI_VERSION: c_int = 1;

/// A warp as callbacks; the C struct `mcv_warp` (same fields, same order).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct McvWarp {
    /// `sizeof(mcv_warp)` as the caller's header declares it, checked against this library's
    /// before any other field is read: a caller compiled against another version of the header
    /// is refused with both sizes named instead of having its fields misread.
    pub struct_size: usize,
    /// The warp's name (UTF-8, NUL-terminated): keys the random stream with the seed.
    pub name: *const c_char,
    /// Passed unchanged to every callback.
    pub user: *mut c_void,
    /// Sampler on doubles (exactly one of `sample`, `sample_f`, `sample_stream`,
    /// `sample_stream_f`).
    pub sample: Option<MapFn>,
    /// Density on doubles (exactly one of `pdf`, `pdf_f`).
    pub pdf: Option<MapFn>,
    /// Inverse on doubles (optional; at most one of `inverse`, `inverse_f`).
    pub inverse: Option<MapFn>,
    /// Sampler on floats.
    pub sample_f: Option<MapFnF>,
    /// Density on floats.
    pub pdf_f: Option<MapFnF>,
    /// Inverse on floats.
    pub inverse_f: Option<MapFnF>,
    /// Sampler drawing from the harness's keyed stream (rejection sampling).
    pub sample_stream: Option<StreamFnC>,
    /// The same, writing float point rows.
    pub sample_stream_f: Option<StreamFnCF>,
}

/// The random stream of one chunk (opaque to C): a PCG-64 MCG (`rand_pcg::Pcg64Mcg`).
#[derive(Debug)]
pub struct McvRng(Pcg64Mcg);

/// The user pointer, shared by the threads that call the callbacks.
#[derive(Clone, Copy)]
struct User(*mut c_void);

// SAFETY: the pointer is only handed back to the caller's own callbacks, never dereferenced
// here. The header's contract is that callbacks (and what `user` points to) are safe to call
// from several threads at once unless the config sets threads = 1, in which case one thread at a
// time calls them (rayon's pool of one thread), so moving and sharing the pointer is sound.
unsafe impl Send for User {}
// SAFETY: as for `Send` above.
unsafe impl Sync for User {}

impl User {
    /// The pointer (a method, so closures capture the whole `User`, not its raw field).
    fn ptr(self) -> *mut c_void {
        self.0
    }
}

/// Which callback, for reasons: `the pdf callback of warp "name" returned error code 3`.
struct Who<'a> {
    callback: &'static str,
    warp: &'a str,
}

impl Who<'_> {
    fn check(&self, code: c_int) -> BatchResult {
        if code == 0 {
            Ok(())
        } else {
            Err(format!(
                "the {} callback of warp \"{}\" returned error code {code}",
                self.callback, self.warp
            ))
        }
    }
    /// The row counts the core hands over, checked so the C side's `n` is exact.
    fn rows(
        &self,
        input: usize,
        in_dim: usize,
        output: usize,
        out_dim: usize,
    ) -> Result<usize, String> {
        let n = input / in_dim;
        if !input.is_multiple_of(in_dim) || output != n * out_dim {
            return Err(format!(
                "internal error: the {} callback got {input} inputs for {output} outputs",
                self.callback
            ));
        }
        Ok(n)
    }
}

/// A double-precision callback as the core's row function.
fn map_rows<'a>(
    f: MapFn,
    who: Who<'a>,
    user: User,
    in_dim: usize,
    out_dim: usize,
) -> impl Fn(&[f64], &mut [f64]) -> BatchResult + Sync + 'a {
    move |input, output| {
        let n = who.rows(input.len(), in_dim, output.len(), out_dim)?;
        if n == 0 {
            return Ok(());
        }
        // SAFETY: `input` holds `n * in_dim` readable doubles and `output` `n * out_dim`
        // writable ones (checked just above), both alive for the call; `f` is the caller's
        // function of the documented signature, and `user` is theirs (see `User`).
        who.check(unsafe { f(input.as_ptr(), n, output.as_mut_ptr(), user.ptr()) })
    }
}

/// A single-precision callback as the core's row function: rows converted to floats and back.
/// `uniform` inputs are rounded to a float below 1.
fn map_rows_f<'a>(
    f: MapFnF,
    who: Who<'a>,
    user: User,
    in_dim: usize,
    out_dim: usize,
    uniform: bool,
) -> impl Fn(&[f64], &mut [f64]) -> BatchResult + Sync + 'a {
    /// The largest float below 1 (1 - 2^-24), what pbrt calls `OneMinusEpsilon`.
    const BELOW_ONE: f32 = 1.0 - f32::EPSILON / 2.0;
    move |input, output| {
        let n = who.rows(input.len(), in_dim, output.len(), out_dim)?;
        if n == 0 {
            return Ok(());
        }
        let rows: Vec<f32> = if uniform {
            input.iter().map(|&u| (u as f32).min(BELOW_ONE)).collect()
        } else {
            input.iter().map(|&x| x as f32).collect()
        };
        let mut out = vec![0.0f32; output.len()];
        // SAFETY: `rows` holds `n * in_dim` readable floats and `out` `n * out_dim` writable
        // ones, both alive for the call; `f` and `user` are the caller's (see `User`).
        who.check(unsafe { f(rows.as_ptr(), n, out.as_mut_ptr(), user.ptr()) })?;
        for (o, v) in output.iter_mut().zip(out) {
            *o = v as f64;
        }
        Ok(())
    }
}

/// A stream callback as the core's stream function: the chunk's generator rebuilt from its
/// state and lent to the callback for the call.
fn stream_rows<'a>(
    f: StreamFnC,
    who: Who<'a>,
    user: User,
    dim: usize,
) -> impl Fn(u128, &mut [f64]) -> BatchResult + Sync + 'a {
    move |state, output| {
        let n = who.rows(output.len(), dim, output.len(), dim)?;
        if n == 0 {
            return Ok(());
        }
        let mut rng = McvRng(Pcg64Mcg::new(state));
        // SAFETY: `rng` lives on this frame for the whole call and only this call uses it;
        // `output` holds `n * dim` writable doubles; `f` and `user` are the caller's.
        who.check(unsafe { f(&mut rng, n, output.as_mut_ptr(), user.ptr()) })
    }
}

/// A stream callback on float rows: as [`stream_rows`], the points written as floats and
/// widened to doubles (exactly: every float is a double).
fn stream_rows_f<'a>(
    f: StreamFnCF,
    who: Who<'a>,
    user: User,
    dim: usize,
) -> impl Fn(u128, &mut [f64]) -> BatchResult + Sync + 'a {
    move |state, output| {
        let n = who.rows(output.len(), dim, output.len(), dim)?;
        if n == 0 {
            return Ok(());
        }
        let mut rng = McvRng(Pcg64Mcg::new(state));
        let mut out = vec![0.0f32; output.len()];
        // SAFETY: `rng` lives on this frame for the whole call and only this call uses it;
        // `out` holds `n * dim` writable floats; `f` and `user` are the caller's.
        who.check(unsafe { f(&mut rng, n, out.as_mut_ptr(), user.ptr()) })?;
        for (o, v) in output.iter_mut().zip(out) {
            *o = v as f64;
        }
        Ok(())
    }
}

/// The warp's callbacks as the core's row functions, boxed so `ForeignWarp` can borrow them.
struct Callbacks<'a> {
    sample: Sampler<'a>,
    pdf: Box<RowFn<'a>>,
    inverse: Option<Box<RowFn<'a>>>,
}

enum Sampler<'a> {
    Map(Box<RowFn<'a>>),
    Stream(Box<StreamFn<'a>>),
}

/// Check that the struct names exactly one sampler and one density, and wrap them.
fn callbacks<'a>(w: &McvWarp, name: &'a str, kind: PointKind) -> Result<Callbacks<'a>, Error> {
    const FUNC: &str = "mcv_test_warp";
    let user = User(w.user);
    let dim = match kind {
        PointKind::Line => 1,
        PointKind::Plane => 2,
        PointKind::Sphere => 3,
    };
    let inv_dim = dim.min(2);
    let who = |callback| Who {
        callback,
        warp: name,
    };
    let sample = match (w.sample, w.sample_f, w.sample_stream, w.sample_stream_f) {
        (Some(f), None, None, None) => {
            Sampler::Map(Box::new(map_rows(f, who("sample"), user, 2, dim)))
        }
        (None, Some(f), None, None) => {
            Sampler::Map(Box::new(map_rows_f(f, who("sample_f"), user, 2, dim, true)))
        }
        (None, None, Some(f), None) => {
            Sampler::Stream(Box::new(stream_rows(f, who("sample_stream"), user, dim)))
        }
        (None, None, None, Some(f)) => Sampler::Stream(Box::new(stream_rows_f(
            f,
            who("sample_stream_f"),
            user,
            dim,
        ))),
        _ => {
            return Err(Error::invalid(
                FUNC,
                "warp: set exactly one of sample, sample_f, sample_stream and sample_stream_f",
            ));
        }
    };
    let pdf: Box<RowFn> = match (w.pdf, w.pdf_f) {
        (Some(f), None) => Box::new(map_rows(f, who("pdf"), user, dim, 1)),
        (None, Some(f)) => Box::new(map_rows_f(f, who("pdf_f"), user, dim, 1, false)),
        _ => {
            return Err(Error::invalid(
                FUNC,
                "warp: set exactly one of pdf and pdf_f",
            ));
        }
    };
    let inverse: Option<Box<RowFn>> = match (w.inverse, w.inverse_f) {
        (None, None) => None,
        (Some(f), None) => Some(Box::new(map_rows(f, who("inverse"), user, dim, inv_dim))),
        (None, Some(f)) => Some(Box::new(map_rows_f(
            f,
            who("inverse_f"),
            user,
            dim,
            inv_dim,
            false,
        ))),
        _ => {
            return Err(Error::invalid(
                FUNC,
                "warp: set at most one of inverse and inverse_f",
            ));
        }
    };
    if inverse.is_some() && matches!(sample, Sampler::Stream(_)) {
        return Err(Error::invalid(
            FUNC,
            "warp: an inverse needs a map of uniforms (sample or sample_f), not a stream sampler (sample_stream or sample_stream_f)",
        ));
    }
    Ok(Callbacks {
        sample,
        pdf,
        inverse,
    })
}

/// The warp behind `warp`, once its `struct_size` says the caller's `mcv_warp` is this
/// library's: a caller built against another header version gets an error naming both sizes
/// rather than having the fields after the size misread.
///
/// # Safety
/// `warp` is NULL or points to a caller's `mcv_warp` of any header version (each starts with
/// its `size_t struct_size`) that nothing writes during the call.
unsafe fn checked_warp<'a>(warp: *const McvWarp) -> Result<&'a McvWarp, Error> {
    const FUNC: &str = "mcv_test_warp";
    if warp.is_null() {
        return Err(Error::null(FUNC, "warp"));
    }
    // SAFETY: not NULL; every version of `mcv_warp` starts with a `size_t` at offset 0 and is
    // aligned for it (it holds pointers), so one `usize` is readable whatever the caller's
    // version, and the rest of the struct is read only once its size is known to be ours.
    let size = unsafe { warp.cast::<usize>().read() };
    let ours = std::mem::size_of::<McvWarp>();
    if size != ours {
        let hint = if size == 0 { " (0: never set)" } else { "" };
        return Err(Error::invalid(
            FUNC,
            format!(
                "warp->struct_size = {size}{hint}, but this library's mcv_warp is {ours} bytes \
                 (ABI version {MCV_ABI_VERSION}): set it to sizeof(mcv_warp) (mcv_warp w = \
                 MCV_WARP_INIT;) and compile against this library's mcverify.h"
            ),
        ));
    }
    // SAFETY: the caller's struct is ours (same size, same ABI version), live and unwritten for
    // the call by the caller's contract.
    unsafe { deref(warp, FUNC, "warp") }
}

/// Run the chi-square test of `warp` with the settings `config` on the domain and support
/// `support`; on `MCV_OK`, `*out` holds the outcome (accepted or rejected, with its reason),
/// to be freed with `mcv_outcome_free`. On an error `*out` is NULL and nothing was called.
///
/// # Safety
/// `config` and `support` are NULL or live handles nobody writes during the call; `warp` is NULL
/// or points to an `mcv_warp` whose `name` is NULL or a NUL-terminated string and whose
/// callbacks follow the header's contract; `out` is NULL or valid for writing a pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_test_warp(
    config: *const McvConfig,
    support: *const McvSupport,
    warp: *const McvWarp,
    out: *mut *mut McvOutcome,
) -> c_int {
    const FUNC: &str = "mcv_test_warp";
    guard(|| {
        if !out.is_null() {
            // SAFETY: `out` is not NULL and the caller guarantees it is writable.
            unsafe { out.write(std::ptr::null_mut()) };
        }
        // SAFETY: the caller's contract on each pointer (the warp's size is checked before the
        // warp is read as a whole).
        let (c, s, w) = unsafe {
            (
                deref(config, FUNC, "config")?,
                read_support(support, FUNC)?,
                checked_warp(warp)?,
            )
        };
        if out.is_null() {
            return Err(Error::null(FUNC, "out"));
        }
        if w.name.is_null() {
            return Err(Error::null(FUNC, "warp->name"));
        }
        // SAFETY: not NULL, and the caller guarantees a NUL-terminated string alive for the call.
        let name = unsafe { CStr::from_ptr(w.name) }
            .to_str()
            .map_err(|e| Error::invalid(FUNC, format!("warp->name is not UTF-8: {e}")))?;
        let cb = callbacks(w, name, s.kind)?;
        let fw = ForeignWarp {
            name: name.to_string(),
            kind: s.kind,
            bounds: s.bounds,
            support: s.support.clone(),
            batch: c.batch,
            sample: match &cb.sample {
                Sampler::Map(f) => ForeignSampler::Map(f.as_ref()),
                Sampler::Stream(f) => ForeignSampler::Stream(f.as_ref()),
            },
            pdf: cb.pdf.as_ref(),
            inverse: cb.inverse.as_deref(),
        };
        let run = || test_foreign(&fw, &c.cfg, None);
        let result = match c.threads {
            0 => run(),
            n => rayon::ThreadPoolBuilder::new()
                .num_threads(n as usize)
                .thread_name(|i| format!("mcverify-{i}"))
                .build()
                .map_err(|e| Error::invalid(FUNC, format!("could not start {n} threads: {e}")))?
                .install(run),
        };
        let outcome = result.map_err(|e| Error::invalid(FUNC, e))?;
        let p = Box::into_raw(Box::new(McvOutcome::new(outcome)));
        // SAFETY: `out` was checked not NULL above and is writable by the caller's contract.
        unsafe { write_out(out, p, FUNC, "out") }
    })
}

/// The next 64 random bits of the stream (0 if `rng` is NULL).
///
/// # Safety
/// `rng` is NULL or the stream a `sample_stream` callback was given, used during that call on
/// that callback's thread.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_rng_next_u64(rng: *mut McvRng) -> u64 {
    guard_value(0, || {
        // SAFETY: the caller's contract: NULL or the live stream of the current callback call.
        unsafe { rng.as_mut() }.map_or(0, |r| r.0.next_u64())
    })
}

/// A double uniform on [0, 1) from the next 64 bits (the top 53 bits times 2^-53, as the Rust
/// streams draw them); NaN if `rng` is NULL.
///
/// # Safety
/// As for `mcv_rng_next_u64`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_rng_uniform(rng: *mut McvRng) -> f64 {
    guard_value(f64::NAN, || {
        // SAFETY: the caller's contract: NULL or the live stream of the current callback call.
        unsafe { rng.as_mut() }.map_or(f64::NAN, |r| {
            mcverify_core::rng::u64_to_unit(r.0.next_u64())
        })
    })
}

/// A float uniform on [0, 1) from the next 64 bits (their top 24 bits times 2^-24, so never
/// 1.0f, as a uniform double rounded to float can be); NaN if `rng` is NULL.
///
/// # Safety
/// As for `mcv_rng_next_u64`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_rng_uniform_f(rng: *mut McvRng) -> f32 {
    guard_value(f32::NAN, || {
        // SAFETY: the caller's contract: NULL or the live stream of the current callback call.
        unsafe { rng.as_mut() }.map_or(f32::NAN, |r| {
            (r.0.next_u64() >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
        })
    })
}

/// The ABI version this library was built with (`MCV_ABI_VERSION` of its header); a caller
/// compares it with the `MCV_ABI_VERSION` it was compiled against.
#[unsafe(no_mangle)]
pub extern "C" fn mcv_abi_version() -> c_int {
    MCV_ABI_VERSION
}

/// Fill `out[0..n]` with uniforms as `mcv_rng_uniform` draws them, in order.
///
/// # Safety
/// As for `mcv_rng_next_u64`; `out` is NULL or valid for writing `n` doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_rng_fill_uniform(rng: *mut McvRng, out: *mut f64, n: usize) -> c_int {
    guard(|| {
        const FUNC: &str = "mcv_rng_fill_uniform";
        // SAFETY: the caller's contract: NULL or the live stream of the current callback call.
        let r = unsafe { rng.as_mut() }.ok_or_else(|| Error::null(FUNC, "rng"))?;
        if out.is_null() {
            return Err(Error::null(FUNC, "out"));
        }
        // SAFETY: not NULL, and the caller guarantees `n` writable doubles.
        let out = unsafe { std::slice::from_raw_parts_mut(out, n) };
        for o in out {
            *o = mcverify_core::rng::u64_to_unit(r.0.next_u64());
        }
        Ok(())
    })
}

/// The stream's current 128-bit state (`hi`, `lo` halves), for code that runs its own PCG-64:
/// each step multiplies the state by 0x2360ED051FC65DA44385DF649FCCF645 (mod 2^128) and then
/// outputs the XSL-RR of the new state (numpy's `PCG64` with increment 0).
///
/// # Safety
/// As for `mcv_rng_next_u64`; `hi` and `lo` are NULL or valid for writing a `uint64_t`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_rng_state(rng: *const McvRng, hi: *mut u64, lo: *mut u64) -> c_int {
    guard(|| {
        const FUNC: &str = "mcv_rng_state";
        // SAFETY: the caller's contract: NULL or the live stream of the current callback call.
        let r = unsafe { deref(rng, FUNC, "rng") }?;
        let s = r.0.state();
        // SAFETY: the caller's contract on `hi` and `lo`.
        unsafe {
            write_out(hi, (s >> 64) as u64, FUNC, "hi")?;
            write_out(lo, s as u64, FUNC, "lo")
        }
    })
}
