"""How fast is the chi-square test from Python? (a benchmark, not a test)

Side by side, in one run, the same warp (the cosine-weighted hemisphere) at 10^6 and 10^7
samples, each harness used the way its users use it:

- mcverify from Python: numpy ports (examples/numpy_warps.py, np.sin/np.cos) through
  ``mcverify.chi2_test`` with its pdf, inverse and the hemisphere support: the plain port (a
  temporary per operation) and the in-place one (``out=``, what a numpy user who cares about speed
  writes; the same bits), each as a first run (the expected-count cache cleared before every run,
  so each run integrates) and as a cached run (the same pdf object again: no cubature), at the
  default batch (2^20 rows per call) and at 2^16 rows per call;
- the harness alone: a cached test at 2^16 rows per call whose callback returns precomputed rows
  (nothing computed per call; the test rejects, only its time is read), the floor under any
  callback;
- the numpy warp alone over the same N uniforms, in the same batches, on one thread and on two
  Python threads (numpy releases the GIL inside its loops): the floor under the Python test;
- the Rust test of the registered Rust warp, two ways: the CLI as a whole process
  (``mcverify chi2 --warp cosine_hemisphere --no-planted --no-plots``: start-up, test, JSON
  written) and in-process through the native module's private ``_rust_warp_test``;
- Mitsuba 3's ``mitsuba.chi2.ChiSquareTest`` with ``mi.warp.square_to_cosine_hemisphere`` and its
  pdf, ``SphericalDomain()``, its defaults and ``sample_count`` set, on the ``llvm_ad_rgb``
  variant (run in a scratch directory: it writes chi2_data.py when a test fails), its pdf
  clamped to 0 below the horizon (see ``mitsuba_setup``).

- the float32 port (``cosine_hemisphere_f32``, its pdf and inverse in float32, as Mitsuba's llvm
  variants compute) at ``precision="f32"``: first run, and cached at 2^16 rows per call;
- the float32 polar map (``cosine_hemisphere_polar_f32``: ``z = sqrt(1 - u1)``, ``phi = 2 pi u2``,
  no ``np.where``), the fastest numpy cosine-weighted warp, cached at 2^16 rows per call, and the
  harness alone on float32 rows (what that warp returns).

drjit's LLVM backend needs a libLLVM it can compile with: Debian 12's default libLLVM 15 aborts
the process ("LLVM ERROR: Cannot select ... fmaximum") in this test's kernels, so install
``libllvm19`` and set ``DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1``.

Prints the median wall time of ``--runs`` runs of each. Usage, from the repository root after
``cargo build --release`` and ``pip install ./bindings/python``:

    python bindings/python/bench/chi2_speed.py [--runs 3] [--sizes 1000000 10000000]
"""

import argparse
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import threading
import time

import numpy as np

import mcverify

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "examples"))
from numpy_warps import (  # noqa: E402
    cosine_hemisphere_f32,
    cosine_hemisphere_inplace,
    cosine_hemisphere_inverse,
    cosine_hemisphere_inverse_f32,
    cosine_hemisphere_libm,
    cosine_hemisphere_pdf,
    cosine_hemisphere_pdf_f32,
    cosine_hemisphere_polar_f32,
    cosine_hemisphere_polar_inverse_f32,
)

ROOT = HERE.parents[2]
CLI = ROOT / "target" / "x86_64-unknown-linux-gnu" / "release" / "mcverify"


PLAIN = "chi2_test, plain numpy warp, first run"
FIRST = "chi2_test, in-place numpy warp, first run"
CACHED = "chi2_test, in-place numpy warp, cached run"
SMALL = "chi2_test, in-place warp, cached, batch=2^16"
F32_FIRST = "chi2_test, float32 numpy warp, precision=f32, first run"
F32_SMALL = "chi2_test, float32 warp, f32, cached, batch=2^16"
POLAR = "chi2_test, float32 polar warp, f32, cached, 2^16"
HARNESS = "  harness alone, callback returns precomputed rows, 2^16"
HARNESS32 = "  harness alone, precomputed float32 rows, 2^16"
RUST = "Rust test in-process (_rust_warp_test)"
MITSUBA = "Mitsuba 3 ChiSquareTest (llvm_ad_rgb)"


def median_time(f, runs):
    times, out = [], None
    for _ in range(runs):
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def python_numpy(n, warp, first_run=True, batch=2**20):
    if first_run:
        mcverify.clear_cache()
    r = mcverify.chi2_test(warp, cosine_hemisphere_pdf, domain="sphere",
                           support=mcverify.Support.hemisphere(), inverse=cosine_hemisphere_inverse,
                           samples=n, seed=0, name="cosine_hemisphere", batch=batch)
    return f"accepted={r.accepted} p={r.p_value:.3f} chi2={r.statistic:.3f}"


def python_f32(n, first_run=True, batch=2**20):
    """The float32 port (what Mitsuba's llvm variants and pbrt-v4 compute) at precision="f32"."""
    if first_run:
        mcverify.clear_cache()
    r = mcverify.chi2_test(cosine_hemisphere_f32, cosine_hemisphere_pdf_f32, domain="sphere",
                           support=mcverify.Support.hemisphere(),
                           inverse=cosine_hemisphere_inverse_f32, samples=n, seed=0,
                           name="cosine_hemisphere", batch=batch, precision="f32")
    return f"accepted={r.accepted} p={r.p_value:.3f} chi2={r.statistic:.3f}"


def python_polar_f32(n, batch=2**16):
    """The float32 polar map, cached (run once before timing to fill the cache)."""
    r = mcverify.chi2_test(cosine_hemisphere_polar_f32, cosine_hemisphere_pdf_f32, domain="sphere",
                           support=mcverify.Support.hemisphere(),
                           inverse=cosine_hemisphere_polar_inverse_f32, samples=n, seed=0,
                           name="cosine_hemisphere_polar", batch=batch, precision="f32")
    return f"accepted={r.accepted} p={r.p_value:.3f} chi2={r.statistic:.3f}"


def precomputed_rows(batch=2**16):
    """One batch of the in-place warp's output, for ``harness_alone`` (computed before timing)."""
    return cosine_hemisphere_inplace(np.random.default_rng(1).random((batch, 2)))


def harness_alone(n, rows, precision="f64"):
    """The harness's own floor: a callback that returns precomputed rows (slices of ``rows``, so
    nothing is computed per call) through the same cached test, ``len(rows)`` rows per call.
    The test rejects (every batch repeats the same points); only its time is read."""
    batch = len(rows)
    r = mcverify.chi2_test(lambda u: rows[:len(u)], cosine_hemisphere_pdf, domain="sphere",
                           support=mcverify.Support.hemisphere(), samples=n, seed=0,
                           name="harness", batch=batch, precision=precision)
    return f"accepted={r.accepted} (expected: repeated rows)"


def warp_alone(n, warp, batch, threads):
    """The warp over n uniforms in batches, on `threads` Python threads (batches dealt round robin)."""
    u = np.random.default_rng(0).random((min(n, batch), 2))
    calls = -(-n // batch)

    def work(k):
        for _ in range(k, calls, threads):
            warp(u)

    pool = [threading.Thread(target=work, args=(k,)) for k in range(threads)]
    for t in pool:
        t.start()
    for t in pool:
        t.join()
    return f"{calls} calls of {len(u)} rows"


def rust_in_process(n):
    r = mcverify.Chi2Result(mcverify._mcverify.rust_warp_test("cosine_hemisphere", n, 0))
    return f"accepted={r.accepted} p={r.p_value:.3f}"


def rust_cli(n, out_dir):
    subprocess.run([str(CLI), "chi2", "--warp", "cosine_hemisphere", "--no-planted", "--no-plots",
                    "--samples", str(n), "--out", str(out_dir)], check=True, capture_output=True)
    return "exit 0"


def mitsuba_setup():
    try:
        import mitsuba as mi
    except ImportError:
        return None
    try:
        mi.set_variant("llvm_ad_rgb")
        np.asarray(mi.warp.square_to_cosine_hemisphere(mi.Point2f([0.1], [0.2])))
    except Exception as e:  # no usable libLLVM (see the module docs)
        print(f"mitsuba llvm_ad_rgb unavailable ({e}); skipping Mitsuba")
        return None
    import drjit as dr
    from mitsuba.chi2 import ChiSquareTest, SphericalDomain

    def run(n):
        test = ChiSquareTest(
            domain=SphericalDomain(),
            sample_func=lambda s: mi.warp.square_to_cosine_hemisphere(s),
            # Mitsuba's pdf is z / pi for every z (negative below the horizon, where its
            # cubature also evaluates it and then stops: "negative PDF value"), so clamp it.
            pdf_func=lambda v: dr.select(v.z >= 0, mi.warp.square_to_cosine_hemisphere_pdf(v), 0),
            sample_dim=2,
            sample_count=n,
        )
        ok = test.run()
        return f"accepted={bool(ok)} p={float(test.p_value):.3f}"

    return run


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--sizes", type=int, nargs="+", default=[10**6, 10**7])
    args = ap.parse_args()
    mitsuba = mitsuba_setup()
    rows = []
    with tempfile.TemporaryDirectory() as scratch:
        cwd = os.getcwd()
        os.chdir(scratch)
        try:
            for n in args.sizes:
                # Warm the cache for the cached runs (same pdf object, support and grid).
                python_numpy(n, cosine_hemisphere_inplace)
                python_polar_f32(n)
                harness_rows = precomputed_rows()
                rows32 = harness_rows.astype(np.float32)
                harness_alone(n, rows32, "f32")
                entries = [
                    (PLAIN, lambda: python_numpy(n, cosine_hemisphere_libm)),
                    (FIRST, lambda: python_numpy(n, cosine_hemisphere_inplace)),
                    (CACHED, lambda: python_numpy(n, cosine_hemisphere_inplace, False)),
                    (SMALL, lambda: python_numpy(n, cosine_hemisphere_inplace, False, 2**16)),
                    (F32_FIRST, lambda: python_f32(n)),
                    (F32_SMALL, lambda: python_f32(n, False, 2**16)),
                    (POLAR, lambda: python_polar_f32(n)),
                    (HARNESS, lambda: harness_alone(n, harness_rows)),
                    (HARNESS32, lambda: harness_alone(n, rows32, "f32")),
                    ("  in-place warp alone, 2^20 rows/call, 1 thread",
                     lambda: warp_alone(n, cosine_hemisphere_inplace, 2**20, 1)),
                    ("  in-place warp alone, 2^20 rows/call, 2 threads",
                     lambda: warp_alone(n, cosine_hemisphere_inplace, 2**20, 2)),
                    ("  in-place warp alone, 2^16 rows/call, 2 threads",
                     lambda: warp_alone(n, cosine_hemisphere_inplace, 2**16, 2)),
                    ("  float32 warp alone, 2^16 rows/call, 2 threads",
                     lambda: warp_alone(n, cosine_hemisphere_f32, 2**16, 2)),
                    ("  float32 polar warp alone, 2^16 rows/call, 2 threads",
                     lambda: warp_alone(n, cosine_hemisphere_polar_f32, 2**16, 2)),
                    (RUST, lambda: rust_in_process(n)),
                ]
                if CLI.exists():
                    entries.append(("Rust CLI whole process (mcverify chi2)",
                                    lambda: rust_cli(n, pathlib.Path(scratch) / "cli")))
                if mitsuba is not None:
                    entries.append((MITSUBA, lambda: mitsuba(n)))
                for label, f in entries:
                    t, what = median_time(f, args.runs)
                    rows.append((n, label, t, what))
                    print(f"N = {n:>9}  {label:<52} {t:8.3f} s  {what}", flush=True)
        finally:
            os.chdir(cwd)
    print()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"median of {args.runs} runs, {os.cpu_count()} cores, load average {load:.2f} at the end")
    for n in args.sizes:
        base = {label: t for m, label, t, _ in rows if m == n}
        rust = base[RUST]
        mit = base.get(MITSUBA)
        for label in (PLAIN, FIRST, CACHED, SMALL, F32_FIRST, F32_SMALL, POLAR):
            py = base[label]
            line = f"N = {n}: {label.strip()}: python/rust = {py / rust:.2f}x"
            if mit:
                line += f", mitsuba/python = {mit / py:.2f}x"
            print(line)


if __name__ == "__main__":
    main()
