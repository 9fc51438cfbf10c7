//! `mcv_config`: the settings of one chi-square test (the core's [`Config`]) plus how the C
//! callbacks are called: rows per call (`batch`) and the number of threads that may call them.
//! Each setter checks its value at once, with the message [`Config::validate`] or the domain's
//! [`DomainError`] gives, and leaves the config unchanged when the value is bad. Every count and
//! tolerance of the core's `Config` has a setter except `keep_points` (the points kept for scatter
//! plots, which the C outcome does not expose).

use crate::{Error, deref_mut, free_box, guard, write_out};
use mcverify_core::stats::chi2::{Config, Precision};
use mcverify_core::stats::domain::DomainError;
use std::ffi::c_int;

/// Double precision (the default).
pub const MCV_F64: c_int = 0;
/// Single precision: looser floors under the tolerances (see the core's `Precision`).
pub const MCV_F32: c_int = 1;

/// Rows per callback call unless set: one rayon work unit of the core (2^16), so a million
/// samples spread over the threads while the per-call overhead stays negligible.
pub const DEFAULT_BATCH: usize = 1 << 16;
/// Most rows per callback call (2^24): the row buffers are allocated at that size.
pub const MAX_BATCH: usize = 1 << 24;
/// Most threads a test may start.
pub const MAX_THREADS: u32 = 1024;

/// A test's settings (opaque to C).
#[derive(Debug, Clone, PartialEq)]
pub struct McvConfig {
    /// The core's settings.
    pub cfg: Config,
    /// Rows per callback call.
    pub batch: usize,
    /// 0: rayon's global pool (all cores, or `RAYON_NUM_THREADS`); `n`: a pool of `n` threads
    /// made for the test (1: callbacks never run concurrently).
    pub threads: u32,
}

impl Default for McvConfig {
    fn default() -> Self {
        McvConfig {
            cfg: Config::default(),
            batch: DEFAULT_BATCH,
            threads: 0,
        }
    }
}

/// Change `cfg` through `edit`, keep the change only if the core's validation accepts it.
///
/// # Safety
/// `cfg` is NULL or a live config handle nothing else uses during the call.
unsafe fn set(
    cfg: *mut McvConfig,
    func: &'static str,
    edit: impl FnOnce(&mut McvConfig) -> Result<(), Error>,
) -> c_int {
    guard(|| {
        // SAFETY: forwarded from the caller's contract.
        let c = unsafe { deref_mut(cfg, func, "config") }?;
        let mut next = c.clone();
        edit(&mut next)?;
        next.cfg.validate().map_err(|e| Error::invalid(func, e))?;
        *c = next;
        Ok(())
    })
}

/// Create a config with the defaults (10^6 samples, seed 0, the domain's default resolution,
/// alpha 0.01, f64, batches of 2^16 rows, all threads) in `*out`.
///
/// # Safety
/// `out` is NULL or valid for writing a pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_config_new(out: *mut *mut McvConfig) -> c_int {
    guard(|| {
        let p = Box::into_raw(Box::default());
        // SAFETY: the caller guarantees `out` is NULL or writable.
        unsafe { write_out(out, p, "mcv_config_new", "out") }.inspect_err(|_| {
            // SAFETY: `p` came from `Box::into_raw` just above and was never handed out.
            unsafe { free_box(p) }
        })
    })
}

/// Free a config (NULL does nothing).
///
/// # Safety
/// `cfg` is NULL or a handle from `mcv_config_new`, not used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_config_free(cfg: *mut McvConfig) {
    // A panic cannot happen in a drop of plain data; the guard keeps that promise checked.
    guard(|| {
        // SAFETY: forwarded from the caller's contract.
        unsafe { free_box(cfg) };
        Ok(())
    });
}

/// Number of samples N (at most 2^40).
///
/// # Safety
/// `cfg` is NULL or a live config handle nothing else uses during the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_config_set_samples(cfg: *mut McvConfig, samples: u64) -> c_int {
    let body = |c: &mut McvConfig| {
        c.cfg.samples = samples;
        Ok(())
    };
    // SAFETY: forwarded from the caller's contract.
    unsafe { set(cfg, "mcv_config_set_samples", body) }
}

/// Master seed; the random stream is keyed by (seed, warp name).
///
/// # Safety
/// `cfg` is NULL or a live config handle nothing else uses during the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_config_set_seed(cfg: *mut McvConfig, seed: u64) -> c_int {
    let body = |c: &mut McvConfig| {
        c.cfg.seed = seed;
        Ok(())
    };
    // SAFETY: forwarded from the caller's contract.
    unsafe { set(cfg, "mcv_config_set_seed", body) }
}

/// Histogram cells `nx` x `ny` (sphere: phi x z; line: `ny` = 1), each in 1..=4096, or 0 x 0
/// for the domain's default.
///
/// # Safety
/// `cfg` is NULL or a live config handle nothing else uses during the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_config_set_resolution(cfg: *mut McvConfig, nx: u32, ny: u32) -> c_int {
    const FUNC: &str = "mcv_config_set_resolution";
    let body = |c: &mut McvConfig| {
        c.cfg.resolution = match (nx, ny) {
            (0, 0) => None,
            _ if (1..=4096).contains(&nx) && (1..=4096).contains(&ny) => Some([nx, ny]),
            _ => return Err(Error::invalid(FUNC, DomainError::Resolution(nx, ny))),
        };
        Ok(())
    };
    // SAFETY: forwarded from the caller's contract.
    unsafe { set(cfg, FUNC, body) }
}

/// Significance level in [0, 1] (the false-alarm rate of a correct warp).
///
/// # Safety
/// `cfg` is NULL or a live config handle nothing else uses during the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_config_set_alpha(cfg: *mut McvConfig, alpha: f64) -> c_int {
    let body = |c: &mut McvConfig| {
        c.cfg.alpha = alpha;
        Ok(())
    };
    // SAFETY: forwarded from the caller's contract.
    unsafe { set(cfg, "mcv_config_set_alpha", body) }
}

/// `MCV_F64` or `MCV_F32`: the precision the code under test computes in.
///
/// # Safety
/// `cfg` is NULL or a live config handle nothing else uses during the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_config_set_precision(cfg: *mut McvConfig, precision: c_int) -> c_int {
    const FUNC: &str = "mcv_config_set_precision";
    let body = |c: &mut McvConfig| {
        c.cfg.precision = match precision {
            MCV_F64 => Precision::F64,
            MCV_F32 => Precision::F32,
            _ => {
                return Err(Error::invalid(
                    FUNC,
                    format!(
                        "precision = {precision} is unknown: expected MCV_F64 ({MCV_F64}) or MCV_F32 ({MCV_F32})"
                    ),
                ));
            }
        };
        Ok(())
    };
    // SAFETY: forwarded from the caller's contract.
    unsafe { set(cfg, FUNC, body) }
}

/// Rows per callback call, in 1..=2^24.
///
/// # Safety
/// `cfg` is NULL or a live config handle nothing else uses during the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_config_set_batch(cfg: *mut McvConfig, batch: usize) -> c_int {
    const FUNC: &str = "mcv_config_set_batch";
    let body = |c: &mut McvConfig| {
        if !(1..=MAX_BATCH).contains(&batch) {
            return Err(Error::invalid(
                FUNC,
                format!("batch = {batch} must lie in 1..=2^24 = {MAX_BATCH}"),
            ));
        }
        c.batch = batch;
        Ok(())
    };
    // SAFETY: forwarded from the caller's contract.
    unsafe { set(cfg, FUNC, body) }
}

/// Threads that may call the callbacks: 0 (the default) for rayon's global pool, `n` in
/// 1..=1024 for a pool of `n` threads; 1 means the callbacks never run concurrently.
///
/// # Safety
/// `cfg` is NULL or a live config handle nothing else uses during the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_config_set_threads(cfg: *mut McvConfig, threads: u32) -> c_int {
    const FUNC: &str = "mcv_config_set_threads";
    let body = |c: &mut McvConfig| {
        if threads > MAX_THREADS {
            return Err(Error::invalid(
                FUNC,
                format!("threads = {threads} is above the limit of {MAX_THREADS}"),
            ));
        }
        c.threads = threads;
        Ok(())
    };
    // SAFETY: forwarded from the caller's contract.
    unsafe { set(cfg, FUNC, body) }
}

/// Largest allowed `|integral of pdf - 1|` (default 1e-3; a number >= 0). With `MCV_F32` the
/// test applies the larger of this and the precision's floor.
///
/// # Safety
/// `cfg` is NULL or a live config handle nothing else uses during the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_config_set_integral_tolerance(
    cfg: *mut McvConfig,
    tolerance: f64,
) -> c_int {
    let body = |c: &mut McvConfig| {
        c.cfg.integral_tolerance = tolerance;
        Ok(())
    };
    // SAFETY: forwarded from the caller's contract.
    unsafe { set(cfg, "mcv_config_set_integral_tolerance", body) }
}

/// Largest allowed inverse round-trip error `|u - inverse(sample(u))|`, max norm (default
/// 1e-6; a number >= 0). With `MCV_F32` the larger of this and the precision's floor applies.
///
/// # Safety
/// `cfg` is NULL or a live config handle nothing else uses during the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_config_set_inverse_tolerance(
    cfg: *mut McvConfig,
    tolerance: f64,
) -> c_int {
    let body = |c: &mut McvConfig| {
        c.cfg.inverse_tolerance = tolerance;
        Ok(())
    };
    // SAFETY: forwarded from the caller's contract.
    unsafe { set(cfg, "mcv_config_set_inverse_tolerance", body) }
}

/// Cells whose expected count is below this are pooled before the statistic (default 5; a
/// number >= 0).
///
/// # Safety
/// `cfg` is NULL or a live config handle nothing else uses during the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_config_set_min_expected(
    cfg: *mut McvConfig,
    min_expected: f64,
) -> c_int {
    let body = |c: &mut McvConfig| {
        c.cfg.min_expected = min_expected;
        Ok(())
    };
    // SAFETY: forwarded from the caller's contract.
    unsafe { set(cfg, "mcv_config_set_min_expected", body) }
}

/// How many of the first samples have their density checked (NaN, negative, zero), at most
/// 2^24 (default 4096; 0 skips the check).
///
/// # Safety
/// `cfg` is NULL or a live config handle nothing else uses during the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_config_set_pdf_checks(cfg: *mut McvConfig, checks: u64) -> c_int {
    let body = |c: &mut McvConfig| {
        c.cfg.pdf_checks = checks;
        Ok(())
    };
    // SAFETY: forwarded from the caller's contract.
    unsafe { set(cfg, "mcv_config_set_pdf_checks", body) }
}

/// How many of the first samples have their inverse round trip checked, at most 2^24 (default
/// 4096; 0 skips the check).
///
/// # Safety
/// `cfg` is NULL or a live config handle nothing else uses during the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_config_set_inverse_checks(cfg: *mut McvConfig, checks: u64) -> c_int {
    let body = |c: &mut McvConfig| {
        c.cfg.inverse_checks = checks;
        Ok(())
    };
    // SAFETY: forwarded from the caller's contract.
    unsafe { set(cfg, "mcv_config_set_inverse_checks", body) }
}

/// How many of the first samples of a map with an inverse have the pointwise Jacobian check
/// `pdf(T(u)) |det DT(u)| = 1`, at most 2^24 (default 2048; 0 skips the check).
///
/// # Safety
/// `cfg` is NULL or a live config handle nothing else uses during the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mcv_config_set_jacobian_checks(cfg: *mut McvConfig, checks: u64) -> c_int {
    let body = |c: &mut McvConfig| {
        c.cfg.jacobian_checks = checks;
        Ok(())
    };
    // SAFETY: forwarded from the caller's contract.
    unsafe { set(cfg, "mcv_config_set_jacobian_checks", body) }
}
