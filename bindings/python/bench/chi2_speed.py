"""How fast is the chi-square test from Python? (a benchmark, not a test)

Side by side, in one run, the same warp (the cosine-weighted hemisphere) at 10^6 and 10^7
samples, each harness used the way its users use it:

- mcverify from Python: a numpy port (examples/numpy_warps.py, np.sin/np.cos as a numpy user
  writes it) through ``mcverify.chi2_test`` with its pdf, inverse and the hemisphere support;
  the expected-count cache is cleared before every run, so each run integrates as a first run
  does;
- the Rust test of the registered Rust warp, two ways: the CLI as a whole process
  (``mcverify chi2 --warp cosine_hemisphere --no-planted --no-plots``: start-up, test, JSON
  written) and in-process through the native module's private ``_rust_warp_test``;
- Mitsuba 3's ``mitsuba.chi2.ChiSquareTest`` with ``mi.warp.square_to_cosine_hemisphere`` and its
  pdf, ``SphericalDomain()``, its defaults and ``sample_count`` set, on the ``llvm_ad_rgb``
  variant (run in a scratch directory: it writes chi2_data.py when a test fails), its pdf
  clamped to 0 below the horizon (see ``mitsuba_setup``).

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
import time

import numpy as np

import mcverify

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "examples"))
from numpy_warps import cosine_hemisphere_inverse, cosine_hemisphere_libm, cosine_hemisphere_pdf  # noqa: E402

ROOT = HERE.parents[2]
CLI = ROOT / "target" / "x86_64-unknown-linux-gnu" / "release" / "mcverify"


def median_time(f, runs):
    times, out = [], None
    for _ in range(runs):
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def python_numpy(n):
    mcverify.clear_cache()
    r = mcverify.chi2_test(cosine_hemisphere_libm, cosine_hemisphere_pdf, domain="sphere",
                           support=mcverify.Support.hemisphere(), inverse=cosine_hemisphere_inverse,
                           samples=n, seed=0, name="cosine_hemisphere")
    return f"accepted={r.accepted} p={r.p_value:.3f}"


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
    except Exception as e:  # no LLVM >= 15 here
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
                entries = [("mcverify.chi2_test (numpy warp)", lambda: python_numpy(n)),
                           ("Rust test in-process (_rust_warp_test)", lambda: rust_in_process(n))]
                if CLI.exists():
                    entries.append(("Rust CLI whole process (mcverify chi2)",
                                    lambda: rust_cli(n, pathlib.Path(scratch) / "cli")))
                if mitsuba is not None:
                    entries.append(("Mitsuba 3 ChiSquareTest (llvm_ad_rgb)", lambda: mitsuba(n)))
                for label, f in entries:
                    t, what = median_time(f, args.runs)
                    rows.append((n, label, t, what))
                    print(f"N = {n:>9}  {label:<42} {t:8.3f} s  {what}", flush=True)
        finally:
            os.chdir(cwd)
    print()
    print(f"median of {args.runs} runs, {os.cpu_count()} cores")
    for n in args.sizes:
        base = {label: t for m, label, t, _ in rows if m == n}
        py = base["mcverify.chi2_test (numpy warp)"]
        rust = base["Rust test in-process (_rust_warp_test)"]
        line = f"N = {n}: python/rust = {py / rust:.2f}x"
        cli = base.get("Rust CLI whole process (mcverify chi2)")
        if cli:
            line += f", python/rust CLI = {py / cli:.2f}x"
        mit = base.get("Mitsuba 3 ChiSquareTest (llvm_ad_rgb)")
        if mit:
            line += f", mitsuba/python = {mit / py:.2f}x"
        print(line)


if __name__ == "__main__":
    main()
