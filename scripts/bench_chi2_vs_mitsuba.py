#!/usr/bin/env python3
"""Side-by-side timing of one chi-square test of the cosine-weighted hemisphere at 10^6 samples:
mcverify as a whole process versus Mitsuba 3's `mitsuba.chi2.ChiSquareTest` in process (warm
kernel cache, the way Mitsuba's own numbers are quoted).

Optional tooling: needs `pip install mitsuba` (and Debian's libllvm19 for the llvm variant). The Rust
tests never run it.

    python3 scripts/bench_chi2_vs_mitsuba.py [--repeat 30] [--threads 2] [--rounds 1]

With `--rounds R` the whole comparison runs R times (host noise on a shared VM moves both sides
from one minute to the next) and a summary gives the rounds each side won and the median over all
runs of each.
"""
import argparse
import os
import statistics
import subprocess
import time


def find_exe():
    """Build (`cargo build --release`, a no-op when up to date) and return the binary a user gets:
    target/<host triple>/release/mcverify (see .cargo/config.toml) or target/release/mcverify.
    Building here matters: `cargo test --release` leaves a binary built with the dev-dependencies'
    features at the same path, and here the two builds of one source differed by 0.2-0.5 ms per
    run (in either direction), so compare the build users run."""
    import glob
    repo = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
    subprocess.run(["cargo", "build", "--release", "--quiet", "--bin", "mcverify"], cwd=repo, check=True)
    root = os.path.join(repo, "target")
    found = glob.glob(os.path.join(root, "*", "release", "mcverify")) + glob.glob(os.path.join(root, "release", "mcverify"))
    if not found:
        raise SystemExit("`cargo build --release` left no mcverify binary under target/")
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
    # Warm the page cache; a failure shows its output.
    subprocess.run(cmd, env=env, check=True, capture_output=True)
    # Timed runs write to /dev/null, as hyperfine does by default: reading a pipe would wake this
    # script while the process is still running and compete with it for one of the two cores.
    ours, theirs = [], []
    for _ in range(repeat):
        t = time.perf_counter()
        subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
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
    ap.add_argument("--exe", default=None, help="the mcverify binary (default: build with `cargo build --release` and use that)")
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--rounds", type=int, default=1)
    a = ap.parse_args()
    a.exe = a.exe or find_exe()
    all_ours, all_theirs, wins = [], [], 0
    for r in range(a.rounds):
        ours, theirs, res = bench(a.exe, a.variant, a.repeat, a.threads)
        all_ours += ours
        all_theirs += theirs
        wins += statistics.median(ours) < statistics.median(theirs)
        if a.rounds > 1:
            print(f"round {r + 1}: ", end="")
        print(f"threads: {a.threads}, repetitions: {a.repeat}")
        print(f"mcverify chi2 --warp cosine_hemisphere --samples 1000000 (whole process, 101 x 50 cells): "
              f"median {statistics.median(ours) * 1e3:.2f} ms, min {min(ours) * 1e3:.2f} ms")
        print(f"Mitsuba {a.variant} ChiSquareTest.run() at 10^6 samples, res {res} (in process, warm): "
              f"median {statistics.median(theirs) * 1e3:.2f} ms, min {min(theirs) * 1e3:.2f} ms", flush=True)
    if a.rounds > 1:
        q = lambda v, f: sorted(v)[int(f * (len(v) - 1))] * 1e3
        print(f"summary over {a.rounds} rounds: mcverify's median lower in {wins}, Mitsuba's in {a.rounds - wins}")
        for name, v in (("mcverify", all_ours), ("Mitsuba", all_theirs)):
            print(f"  {name}: all {len(v)} runs: p25 {q(v, 0.25):.2f} ms, median {q(v, 0.5):.2f} ms, "
                  f"p75 {q(v, 0.75):.2f} ms, min {min(v) * 1e3:.2f} ms")


if __name__ == "__main__":
    main()
