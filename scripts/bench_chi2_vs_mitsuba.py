#!/usr/bin/env python3
"""Side-by-side timing of one chi-square test of the cosine-weighted hemisphere at 10^6 samples:
mcverify as a whole process versus Mitsuba 3's `mitsuba.chi2.ChiSquareTest` in process (warm
kernel cache, the way Mitsuba's own numbers are quoted).

Optional tooling: needs `pip install mitsuba` (and Debian's libllvm19 for the llvm variant). The Rust
tests never run it.

    cargo build --release && python3 scripts/bench_chi2_vs_mitsuba.py [--repeat 30] [--threads 2]
"""
import argparse
import os
import statistics
import subprocess
import time


def find_exe():
    """The newest release build: target/<host triple>/release/mcverify (see .cargo/config.toml) or
    target/release/mcverify."""
    import glob
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "target")
    found = glob.glob(os.path.join(root, "*", "release", "mcverify")) + glob.glob(os.path.join(root, "release", "mcverify"))
    if not found:
        raise SystemExit("no release build of mcverify: run `cargo build --release` first")
    return max(found, key=os.path.getmtime)


def make_mitsuba_test(variant, threads):
    import drjit as dr
    import mitsuba as mi

    mi.set_variant(variant)
    if variant.startswith("llvm"):
        dr.set_thread_count(threads)
    from mitsuba.chi2 import ChiSquareTest, SphericalDomain

    def make():
        return ChiSquareTest(
            domain=SphericalDomain(),
            sample_func=lambda s: mi.warp.square_to_cosine_hemisphere(s),
            # Mitsuba's warp PDFs do not check their domain (z < 0 gives a negative value), so
            # mask the lower hemisphere as its own tests do.
            pdf_func=lambda v: dr.select(v.z >= 0, mi.warp.square_to_cosine_hemisphere_pdf(v), 0),
            sample_dim=2,
            sample_count=1000000,
            res=101,
        )

    t = make()
    if not t.run():  # also compiles and caches the kernels
        raise SystemExit("Mitsuba's own test failed:\n" + t.messages)
    return make, tuple(int(v) for v in t.res)


def bench(exe, variant, repeat, threads):
    """mcverify's runs first, then Mitsuba's, each back to back (warm, the way Mitsuba's numbers
    are quoted). They are not interleaved: Dr.Jit's worker threads keep spinning for a while after
    a kernel and would slow whatever runs next on this 2-core machine."""
    env = dict(os.environ, RAYON_NUM_THREADS=str(threads))
    cmd = [exe, "chi2", "--warp", "cosine_hemisphere", "--samples", "1000000", "--out", "/tmp/mcverify-bench-chi2"]
    subprocess.run(cmd, env=env, check=True, capture_output=True)  # warm the page cache
    ours, theirs = [], []
    for _ in range(repeat):
        t = time.perf_counter()
        subprocess.run(cmd, env=env, check=True, capture_output=True)
        ours.append(time.perf_counter() - t)
    make, res = make_mitsuba_test(variant, threads)
    for _ in range(repeat):
        test = make()
        t = time.perf_counter()
        test.run()
        theirs.append(time.perf_counter() - t)
    return ours, theirs, res


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=30)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--exe", default=None, help="the mcverify binary (default: the newest release build)")
    ap.add_argument("--variant", default="llvm_ad_rgb")
    a = ap.parse_args()
    a.exe = a.exe or find_exe()
    ours, theirs, res = bench(a.exe, a.variant, a.repeat, a.threads)
    print(f"threads: {a.threads}, repetitions: {a.repeat}")
    print(f"mcverify chi2 --warp cosine_hemisphere --samples 1000000 (whole process, 101 x 50 cells): "
          f"median {statistics.median(ours) * 1e3:.2f} ms, min {min(ours) * 1e3:.2f} ms")
    print(f"Mitsuba {a.variant} ChiSquareTest.run() at 10^6 samples, res {res} (in process, warm): "
          f"median {statistics.median(theirs) * 1e3:.2f} ms, min {min(theirs) * 1e3:.2f} ms")


if __name__ == "__main__":
    main()
