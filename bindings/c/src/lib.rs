//! The C API of mcverify (`include/mcverify.h` is its documented header): opaque handles for a
//! test's settings ([`config`]), its domain and support ([`support`]), the warp as C function
//! pointers and the test itself ([`warp`]), and the outcome's fields ([`outcome`]); a BSDF as
//! function pointers, its test and outcome ([`bsdf`]). This file
//! holds the status codes, the per-thread error message and the guard every entry point runs in.
//!
//! No Rust panic may unwind into C: every `extern "C"` function runs its body through [`guard`]
//! (or [`guard_value`]), which catches a panic and turns it into `MCV_ERR_PANIC` plus a message.
//! The C side never unwinds into Rust either: callbacks return error codes (the header tells C++
//! callers to catch their exceptions inside the callback).

pub mod bsdf;
pub mod config;
pub mod outcome;
pub mod support;
pub mod warp;

#[cfg(test)]
mod tests;

use std::cell::RefCell;
use std::ffi::{CString, c_char, c_int};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// Success.
pub const MCV_OK: c_int = 0;
/// A required pointer argument was NULL.
pub const MCV_ERR_NULL: c_int = 1;
/// An argument is out of range or of the wrong kind (the message names it and its limit).
pub const MCV_ERR_INVALID: c_int = 2;
/// A bug in mcverify: a Rust panic was caught at the boundary (the message is the panic's).
pub const MCV_ERR_PANIC: c_int = 3;

/// A failed call: its status code and the message `mcv_last_error` returns.
#[derive(Debug, Clone, PartialEq)]
pub struct Error {
    /// One of the `MCV_ERR_*` codes.
    pub code: c_int,
    /// What went wrong, naming the function and the argument.
    pub msg: String,
}

impl Error {
    /// `arg` of `func` was NULL.
    pub fn null(func: &str, arg: &str) -> Error {
        Error {
            code: MCV_ERR_NULL,
            msg: format!("{func}: {arg} is NULL"),
        }
    }

    /// A bad argument value of `func`; `msg` names the field and its limit.
    pub fn invalid(func: &str, msg: impl std::fmt::Display) -> Error {
        Error {
            code: MCV_ERR_INVALID,
            msg: format!("{func}: {msg}"),
        }
    }
}

thread_local! {
    /// The message of the last call on this thread (empty after a success).
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

/// A C string of `s`, with any interior NUL (which C cannot hold) shown as U+FFFD.
pub(crate) fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', "\u{FFFD}")).unwrap_or_default()
}

fn set_last_error(msg: &str) {
    LAST_ERROR.with(|e| *e.borrow_mut() = c_string(msg));
}

/// The text of a panic payload.
fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    mcverify_core::stats::chi2::panic_message(payload)
}

/// Run the body of an entry point: its error becomes the status code and this thread's last
/// error message, a panic becomes `MCV_ERR_PANIC` (never an unwind into C), success `MCV_OK`
/// with an empty message.
pub(crate) fn guard(body: impl FnOnce() -> Result<(), Error>) -> c_int {
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(())) => {
            set_last_error("");
            MCV_OK
        }
        Ok(Err(e)) => {
            set_last_error(&e.msg);
            e.code
        }
        Err(payload) => {
            // Dropping the payload could itself panic; forget it instead (a leak on a bug path).
            let msg = format!(
                "internal error in mcverify (a Rust panic, please report it): {}",
                panic_text(payload.as_ref())
            );
            std::mem::forget(payload);
            set_last_error(&msg);
            MCV_ERR_PANIC
        }
    }
}

/// Run the body of an entry point that returns a value rather than a status (the random stream's
/// draws, which callbacks call millions of times): a panic gives `fallback`. The last error is
/// left alone.
pub(crate) fn guard_value<T>(fallback: T, body: impl FnOnce() -> T) -> T {
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(v) => v,
        Err(payload) => {
            std::mem::forget(payload);
            fallback
        }
    }
}

/// The message of the last failed call on the calling thread, or `""` after a success. Never
/// NULL; valid until the next `mcv_*` call on this thread.
#[unsafe(no_mangle)]
pub extern "C" fn mcv_last_error() -> *const c_char {
    guard_value(c"".as_ptr(), || LAST_ERROR.with(|e| e.borrow().as_ptr()))
}

/// The library's version, e.g. `"0.1.0"` (a static string).
#[unsafe(no_mangle)]
pub extern "C" fn mcv_version() -> *const c_char {
    const VERSION: &str = concat!(env!("CARGO_PKG_VERSION"), "\0");
    VERSION.as_ptr().cast()
}

/// The reference behind a handle pointer, or the NULL error.
///
/// # Safety
/// `p` is NULL or points to a live `T` that nothing mutates for the returned lifetime.
pub(crate) unsafe fn deref<'a, T>(p: *const T, func: &str, arg: &str) -> Result<&'a T, Error> {
    // SAFETY: the caller guarantees `p` is NULL or valid and unaliased by writers; `as_ref`
    // maps NULL to None.
    unsafe { p.as_ref() }.ok_or_else(|| Error::null(func, arg))
}

/// The mutable reference behind a handle pointer, or the NULL error.
///
/// # Safety
/// `p` is NULL or points to a live `T` that nothing else reads or writes for the returned
/// lifetime.
pub(crate) unsafe fn deref_mut<'a, T>(
    p: *mut T,
    func: &str,
    arg: &str,
) -> Result<&'a mut T, Error> {
    // SAFETY: the caller guarantees `p` is NULL or valid and exclusively ours; `as_mut` maps
    // NULL to None.
    unsafe { p.as_mut() }.ok_or_else(|| Error::null(func, arg))
}

/// Store `value` through the out-pointer `out`, or the NULL error.
///
/// # Safety
/// `out` is NULL or valid for writing a `T`.
pub(crate) unsafe fn write_out<T>(
    out: *mut T,
    value: T,
    func: &str,
    arg: &str,
) -> Result<(), Error> {
    if out.is_null() {
        return Err(Error::null(func, arg));
    }
    // SAFETY: `out` is not NULL and the caller guarantees it is valid for a write of `T`;
    // `write` does not read or drop the old (possibly uninitialised) value.
    unsafe { out.write(value) };
    Ok(())
}

/// Free a handle made by `Box::into_raw` (NULL is allowed and does nothing).
///
/// # Safety
/// `p` is NULL or came from `Box::into_raw` of a `T` and is not used afterwards.
pub(crate) unsafe fn free_box<T>(p: *mut T) {
    if !p.is_null() {
        // SAFETY: the caller guarantees `p` came from `Box::into_raw` and is freed once.
        drop(unsafe { Box::from_raw(p) });
    }
}
