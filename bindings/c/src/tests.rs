//! Tests of the extern functions from Rust: a warp given as `extern "C"` callbacks gets the
//! outcome the Rust adapter gives the same warp, to the bit; panics become status codes; and the
//! hand-written header declares exactly the functions, constants and struct fields this crate
//! exports, so the two cannot drift apart.

use super::*;
use crate::config::*;
use crate::outcome::*;
use crate::support::*;
use crate::warp::*;
use glam::{DVec2, DVec3};
use mcverify_core::stats::chi2::Config;
use mcverify_core::warp::{CosineHemisphere, Warp};
use std::ffi::{CStr, c_void};
use std::ptr::{null, null_mut};

/// Callback bodies must not unwind into their (Rust) caller's `extern "C"` frame; these cannot
/// panic (slices of the exact lengths promised by the row layout).
///
/// # Safety
/// `u` holds `2 n` doubles, `out` `3 n`.
unsafe extern "C" fn sample(u: *const f64, n: usize, out: *mut f64, _: *mut c_void) -> c_int {
    // SAFETY: the row layout of the header, which the library guarantees.
    let (u, out) = unsafe {
        (
            std::slice::from_raw_parts(u, 2 * n),
            std::slice::from_raw_parts_mut(out, 3 * n),
        )
    };
    for (u, o) in u.chunks(2).zip(out.chunks_mut(3)) {
        let p = CosineHemisphere.sample(DVec2::new(u[0], u[1]));
        o.copy_from_slice(&p.to_array());
    }
    0
}

/// # Safety
/// `p` holds `3 n` doubles, `out` `n`.
unsafe extern "C" fn pdf(p: *const f64, n: usize, out: *mut f64, _: *mut c_void) -> c_int {
    // SAFETY: the row layout of the header, which the library guarantees.
    let (p, out) = unsafe {
        (
            std::slice::from_raw_parts(p, 3 * n),
            std::slice::from_raw_parts_mut(out, n),
        )
    };
    for (p, o) in p.chunks(3).zip(out) {
        *o = CosineHemisphere.pdf(DVec3::from_slice(p));
    }
    0
}

/// # Safety
/// `p` holds `3 n` doubles, `out` `2 n`.
unsafe extern "C" fn inverse(p: *const f64, n: usize, out: *mut f64, _: *mut c_void) -> c_int {
    // SAFETY: the row layout of the header, which the library guarantees.
    let (p, out) = unsafe {
        (
            std::slice::from_raw_parts(p, 3 * n),
            std::slice::from_raw_parts_mut(out, 2 * n),
        )
    };
    for (p, o) in p.chunks(3).zip(out.chunks_mut(2)) {
        let u = CosineHemisphere
            .inverse(DVec3::from_slice(p))
            .unwrap_or(DVec2::NAN);
        o.copy_from_slice(&u.to_array());
    }
    0
}

unsafe extern "C" fn fails(_: *const f64, _: usize, _: *mut f64, _: *mut c_void) -> c_int {
    -3
}

fn cosine_warp(name: &CStr) -> McvWarp {
    McvWarp {
        struct_size: std::mem::size_of::<McvWarp>(),
        name: name.as_ptr(),
        user: null_mut(),
        sample: Some(sample),
        pdf: Some(pdf),
        inverse: Some(inverse),
        sample_f: None,
        pdf_f: None,
        inverse_f: None,
        sample_stream: None,
        sample_stream_f: None,
    }
}

/// Run `mcv_test_warp` with N samples and seed 3 on the hemisphere.
fn run_c(w: &McvWarp, threads: u32) -> Box<McvOutcome> {
    let (mut cfg, mut sup, mut out) = (null_mut(), null_mut(), null_mut());
    // SAFETY: every pointer is a live local or a handle just made; each handle is freed once.
    unsafe {
        assert_eq!(mcv_config_new(&mut cfg), MCV_OK);
        assert_eq!(mcv_config_set_samples(cfg, 300_000), MCV_OK);
        assert_eq!(mcv_config_set_seed(cfg, 3), MCV_OK);
        assert_eq!(mcv_config_set_threads(cfg, threads), MCV_OK);
        assert_eq!(mcv_support_new(MCV_SPHERE, &mut sup), MCV_OK);
        assert_eq!(mcv_support_add_hemisphere(sup), MCV_OK);
        let status = mcv_test_warp(cfg, sup, w, &mut out);
        assert_eq!(status, MCV_OK, "{:?}", CStr::from_ptr(mcv_last_error()));
        mcv_support_free(sup);
        mcv_config_free(cfg);
        Box::from_raw(out)
    }
}

/// The C path reproduces the Rust adapter's outcome bit for bit, on any thread count.
#[test]
fn c_callbacks_reproduce_the_rust_test() {
    let cfg = Config {
        samples: 300_000,
        seed: 3,
        ..Config::default()
    };
    let name = CosineHemisphere.name();
    let direct = mcverify_core::check::test_warp(&CosineHemisphere, &cfg).unwrap();
    let c_name = std::ffi::CString::new(name).unwrap();
    for threads in [0, 1, 2] {
        let out = run_c(&cosine_warp(&c_name), threads).outcome;
        assert!(out.accepted, "{}", out.reason);
        assert_eq!(out.statistic, direct.statistic);
        assert_eq!(out.p_value, direct.p_value);
        assert_eq!(out.histogram, direct.histogram);
        assert_eq!(out.pdf_integral, direct.pdf_integral);
        assert_eq!(out.max_inverse_error, direct.max_inverse_error);
    }
}

/// A callback's error code is the reason, naming the callback and the warp.
#[test]
fn a_failing_callback_is_named() {
    let w = McvWarp {
        inverse: Some(fails),
        ..cosine_warp(c"w")
    };
    let o = run_c(&w, 0);
    assert!(!o.outcome.accepted);
    assert_eq!(
        o.outcome.reason,
        "the inverse callback of warp \"w\" returned error code -3"
    );
    let mut p = 0.0;
    // SAFETY: `o` is a live outcome, `p` a local.
    assert_eq!(unsafe { mcv_outcome_p_value(&*o, &mut p) }, MCV_OK);
    assert!(p.is_nan());
}

/// Bad calls come back as codes and messages; a panic as `MCV_ERR_PANIC`, never an unwind.
#[test]
fn errors_are_codes_and_messages() {
    let last = || {
        // SAFETY: `mcv_last_error` never returns NULL and its string lives until the next call.
        unsafe { CStr::from_ptr(mcv_last_error()) }
            .to_string_lossy()
            .into_owned()
    };
    let mut out = null_mut();
    // SAFETY: NULL handles are allowed and reported; `out` is a local.
    let status = unsafe { mcv_test_warp(null(), null(), null(), &mut out) };
    assert_eq!(status, MCV_ERR_NULL);
    assert_eq!(last(), "mcv_test_warp: config is NULL");
    assert_eq!(guard(|| panic!("planted")), MCV_ERR_PANIC);
    assert!(last().ends_with("planted"), "{}", last());
    let mut cfg = null_mut();
    // SAFETY: `cfg` is a local, then a live handle freed once.
    unsafe {
        assert_eq!(mcv_config_new(&mut cfg), MCV_OK);
        assert_eq!(last(), "");
        assert_eq!(mcv_config_set_samples(cfg, (1 << 40) + 1), MCV_ERR_INVALID);
        assert_eq!(
            last(),
            "mcv_config_set_samples: chi-square config: samples = 1099511627777 is above the limit of 2^40 = 1099511627776"
        );
        assert_eq!(
            (*cfg).cfg.samples,
            1_000_000,
            "a refused value leaves the config as it was"
        );
        mcv_config_free(cfg);
    }
}

/// Names and values declared by `include/mcverify.h`: functions, `#define MCV_*` constants and
/// the fields of `mcv_warp`, in order.
fn header() -> (Vec<String>, Vec<(String, i64)>, Vec<String>) {
    let text = include_str!("../include/mcverify.h");
    let mut funcs = Vec::new();
    let mut consts = Vec::new();
    for line in text.lines() {
        let line = line.trim();
        if let Some(rest) = line.strip_prefix("#define MCV_") {
            let mut it = rest.split_whitespace();
            // An expression macro (MCV_WARP_INIT) is the header's own, not an exported constant.
            if let (Some(name), Some(v)) = (it.next(), it.next())
                && !v.ends_with(')')
            {
                consts.push((format!("MCV_{name}"), v.parse().unwrap()));
            }
        } else if let Some(i) = line.find("mcv_")
            && !line.starts_with('*')
            && !line.starts_with("/*")
            && !line.starts_with("typedef")
        {
            let name: String = line[i..]
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            if line[i + name.len()..].starts_with('(') && line.ends_with([';', ',']) {
                funcs.push(name);
            }
        }
    }
    let body = text
        .split("typedef struct mcv_warp {")
        .nth(1)
        .unwrap()
        .split("} mcv_warp;")
        .next()
        .unwrap();
    let fields = body
        .lines()
        .map(str::trim)
        .filter(|l| l.ends_with(';') && !l.starts_with('*') && !l.starts_with("/*"))
        .map(|l| {
            l.trim_end_matches(';')
                .rsplit([' ', '*'])
                .next()
                .unwrap()
                .to_string()
        })
        .collect();
    (funcs, consts, fields)
}

/// The same, from this crate's sources.
fn exported() -> (Vec<String>, Vec<(String, i64)>, Vec<String>) {
    let sources = [
        include_str!("lib.rs"),
        include_str!("config.rs"),
        include_str!("support.rs"),
        include_str!("warp.rs"),
        include_str!("outcome.rs"),
        include_str!("bsdf.rs"),
    ];
    let mut funcs = Vec::new();
    let mut consts = Vec::new();
    for line in sources.iter().flat_map(|s| s.lines()) {
        if let Some(i) = line.find("extern \"C\" fn mcv_") {
            let name: String = line[i + 14..]
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            funcs.push(name);
        } else if let Some(rest) = line.strip_prefix("pub const MCV_") {
            let (name, v) = rest.split_once(": c_int = ").unwrap();
            consts.push((
                format!("MCV_{name}"),
                v.trim_end_matches(';').parse().unwrap(),
            ));
        }
    }
    let warp = include_str!("warp.rs");
    let body = warp
        .split("pub struct McvWarp {")
        .nth(1)
        .unwrap()
        .split("\n}")
        .next()
        .unwrap();
    let fields = body
        .lines()
        .filter_map(|l| l.trim().strip_prefix("pub "))
        .map(|l| l.split(':').next().unwrap().to_string())
        .collect();
    (funcs, consts, fields)
}

/// The header and the library agree on every name, value and field.
#[test]
fn the_header_matches_the_library() {
    let (mut hf, mut hc, hw) = header();
    let (mut rf, mut rc, rw) = exported();
    for v in [&mut hf, &mut rf] {
        v.sort();
    }
    hc.sort();
    rc.sort();
    assert!(
        hf.len() > 30,
        "parsed {} functions from the header",
        hf.len()
    );
    assert_eq!(hf, rf, "functions: header vs library");
    assert_eq!(hc, rc, "constants: header vs library");
    assert_eq!(hw, rw, "mcv_warp fields: header vs library");
    assert_eq!(
        std::mem::size_of::<McvWarp>(),
        11 * std::mem::size_of::<usize>()
    );
}

/// A struct of another header version is refused before any field past its size is read, with
/// both sizes named; the library reports the header's ABI version.
#[test]
fn a_warp_of_another_size_is_refused() {
    assert_eq!(mcv_abi_version(), MCV_ABI_VERSION);
    let ours = std::mem::size_of::<McvWarp>();
    let (mut cfg, mut sup, mut out) = (null_mut(), null_mut(), null_mut());
    // SAFETY: live locals and handles made here, each freed once; the warps are whole structs.
    unsafe {
        assert_eq!(mcv_config_new(&mut cfg), MCV_OK);
        assert_eq!(mcv_support_new(MCV_SPHERE, &mut sup), MCV_OK);
        for size in [0, ours - 8, ours + 8] {
            let w = McvWarp {
                struct_size: size,
                ..cosine_warp(c"w")
            };
            assert_eq!(mcv_test_warp(cfg, sup, &w, &mut out), MCV_ERR_INVALID);
            assert!(out.is_null());
            let msg = CStr::from_ptr(mcv_last_error())
                .to_string_lossy()
                .into_owned();
            assert!(
                msg.starts_with(&format!("mcv_test_warp: warp->struct_size = {size}"))
                    && msg.contains(&format!("this library's mcv_warp is {ours} bytes")),
                "{msg}"
            );
        }
        mcv_support_free(sup);
        mcv_config_free(cfg);
    }
}

/// Every count and tolerance setter stores its value or refuses it with the core's words,
/// leaving the config as it was.
#[test]
fn check_counts_and_tolerances_are_validated() {
    let last = || {
        // SAFETY: `mcv_last_error` never returns NULL and its string lives until the next call.
        unsafe { CStr::from_ptr(mcv_last_error()) }
            .to_string_lossy()
            .into_owned()
    };
    let mut cfg = null_mut();
    // SAFETY: `cfg` is a local, then a live handle freed once.
    unsafe {
        assert_eq!(mcv_config_new(&mut cfg), MCV_OK);
        type SetF = unsafe extern "C" fn(*mut McvConfig, f64) -> c_int;
        let floats: [(SetF, &str); 3] = [
            (mcv_config_set_integral_tolerance, "integral_tolerance"),
            (mcv_config_set_inverse_tolerance, "inverse_tolerance"),
            (mcv_config_set_min_expected, "min_expected"),
        ];
        for (set, field) in floats {
            let before = (*cfg).clone();
            assert_eq!(set(cfg, -1.0), MCV_ERR_INVALID);
            assert!(
                last().ends_with(&format!("{field} = -1 must be a number >= 0")),
                "{}",
                last()
            );
            assert_eq!(set(cfg, f64::NAN), MCV_ERR_INVALID);
            assert_eq!(*cfg, before);
            assert_eq!(set(cfg, 0.25), MCV_OK);
        }
        let c = &(*cfg).cfg;
        assert_eq!(
            (c.integral_tolerance, c.inverse_tolerance, c.min_expected),
            (0.25, 0.25, 0.25)
        );
        type SetN = unsafe extern "C" fn(*mut McvConfig, u64) -> c_int;
        let counts: [(SetN, &str); 3] = [
            (mcv_config_set_pdf_checks, "pdf_checks"),
            (mcv_config_set_inverse_checks, "inverse_checks"),
            (mcv_config_set_jacobian_checks, "jacobian_checks"),
        ];
        for (set, field) in counts {
            assert_eq!(set(cfg, (1 << 24) + 1), MCV_ERR_INVALID);
            assert!(
                last().ends_with(&format!(
                    "{field} = 16777217 is above the limit of 2^24 = 16777216"
                )),
                "{}",
                last()
            );
            assert_eq!(set(cfg, 7), MCV_OK);
        }
        let c = &(*cfg).cfg;
        assert_eq!(
            (c.pdf_checks, c.inverse_checks, c.jacobian_checks),
            (7, 7, 7)
        );
        mcv_config_free(cfg);
    }
}

/// # Safety
/// `out` holds `2 n` floats; `rng` is the call's live stream.
unsafe extern "C" fn square_stream_f(
    rng: *mut McvRng,
    n: usize,
    out: *mut f32,
    _: *mut c_void,
) -> c_int {
    // SAFETY: the row layout of the header (plane: 2 floats per row), which the library
    // guarantees; `rng` is the stream lent for this call.
    unsafe {
        let out = std::slice::from_raw_parts_mut(out, 2 * n);
        for o in out {
            *o = mcv_rng_uniform_f(rng);
        }
    }
    0
}

/// # Safety
/// `out` holds `n` doubles.
unsafe extern "C" fn square_pdf(_: *const f64, n: usize, out: *mut f64, _: *mut c_void) -> c_int {
    // SAFETY: the row layout of the header, which the library guarantees.
    unsafe { std::slice::from_raw_parts_mut(out, n) }.fill(1.0);
    0
}

/// A float stream sampler (uniform on the unit square, float uniforms from the test's stream)
/// is accepted; it cannot be combined with another sampler.
#[test]
fn a_float_stream_sampler_is_tested() {
    let (mut cfg, mut sup, mut out) = (null_mut(), null_mut(), null_mut());
    let w = McvWarp {
        sample: None,
        pdf: Some(square_pdf),
        inverse: None,
        sample_stream_f: Some(square_stream_f),
        ..cosine_warp(c"uniform square (float stream)")
    };
    // SAFETY: live locals and handles made here, each freed once.
    unsafe {
        assert_eq!(mcv_config_new(&mut cfg), MCV_OK);
        assert_eq!(mcv_config_set_samples(cfg, 200_000), MCV_OK);
        assert_eq!(mcv_config_set_precision(cfg, MCV_F32), MCV_OK);
        assert_eq!(mcv_support_new(MCV_PLANE, &mut sup), MCV_OK);
        assert_eq!(mcv_support_set_bounds(sup, 0.0, 0.0, 1.0, 1.0), MCV_OK);
        assert_eq!(mcv_support_add_rect(sup, 0.0, 0.0, 1.0, 1.0), MCV_OK);
        assert_eq!(mcv_test_warp(cfg, sup, &w, &mut out), MCV_OK);
        let o = Box::from_raw(out);
        assert!(o.outcome.accepted, "{}", o.outcome.reason);
        let two = McvWarp {
            sample: Some(sample),
            ..w
        };
        assert_eq!(mcv_test_warp(cfg, sup, &two, &mut out), MCV_ERR_INVALID);
        let msg = CStr::from_ptr(mcv_last_error())
            .to_string_lossy()
            .into_owned();
        assert!(
            msg.contains("exactly one of sample, sample_f, sample_stream and sample_stream_f"),
            "{msg}"
        );
        mcv_support_free(sup);
        mcv_config_free(cfg);
    }
}
