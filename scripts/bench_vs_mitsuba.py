#!/usr/bin/env python3
"""Side-by-side throughput of mcverify and Mitsuba 3 on the shipped Cornell box (optional tooling).

Both render `direct` with one light and one BSDF sample combined by MIS (power heuristic), box
filter, independent sampler, at 256 x 256, on all cores, in one run of this script, alternating
renderers `--rounds` times and keeping each one's best time (the machine may be shared).
Mitsuba's `scalar_rgb` always runs; `llvm_ad_rgb` runs if it loads (needs Debian's libllvm19); a
warm-up render first pays for its JIT compilation.

    python3 scripts/bench_vs_mitsuba.py [--spp 64] [--json out.json]
"""
import argparse
import json
import os
import subprocess
import time

from bench_chi2_vs_mitsuba import find_exe  # builds and returns the release binary (scripts/ is on sys.path)

SCENE = "experiments/scenes/cornell-box/cornell_box.xml"


def mitsuba_rate(variant, spp, res):
    import mitsuba as mi

    mi.set_variant(variant)
    scene = mi.load_file(SCENE, res=res, spp=spp)
    mi.render(scene, spp=spp, seed=99)  # warm-up (JIT for llvm)
    t0, c0 = time.perf_counter(), time.process_time()
    img = mi.render(scene, spp=spp, seed=1)
    _ = float(img.numpy().sum()) if hasattr(img, "numpy") else img  # force evaluation
    dt, cpu = time.perf_counter() - t0, time.process_time() - c0
    return res * res * spp / dt, res * res * spp / cpu


def mcverify_rates(exe, spp, res):
    out = subprocess.run(
        [exe, "bench", "render", "--scene", SCENE, "--res", str(res), "--spp", str(spp), "--repeat", "1", "--big-mesh", "1000000", "--json", "/tmp/mcverify-bench.json"],
        check=True, capture_output=True, text=True,
    )
    rep = json.load(open("/tmp/mcverify-bench.json"))
    return {r["integrator"]: r for r in rep["renders"]}, rep["bvh"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--res", type=int, default=256)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--json")
    a = ap.parse_args()
    best = {}

    def keep(name, rate, per_cpu, extra=None):
        if name not in best or rate > best[name]["camera_samples_per_s"]:
            best[name] = {"camera_samples_per_s": rate, "camera_samples_per_cpu_s": per_cpu, **(extra or {})}

    variants = ["scalar_rgb"]
    try:
        import mitsuba as mi

        mi.set_variant("llvm_ad_rgb")
        variants.append("llvm_ad_rgb")
    except Exception as e:  # noqa: BLE001 - report and go on
        print("llvm_ad_rgb unavailable:", e)
    bvh = None
    exe = find_exe()  # once: it runs `cargo build`
    for _ in range(a.rounds):
        for v in variants:
            # Each Mitsuba variant in its own process, so variants and JITs do not interfere.
            code = f"import sys; sys.path.insert(0, 'scripts'); import bench_vs_mitsuba as b; r, c = b.mitsuba_rate('{v}', {a.spp}, {a.res}); print(r, c)"
            r, c = map(float, subprocess.run(["python3", "-c", code], check=True, capture_output=True, text=True).stdout.split()[-2:])
            keep("mitsuba " + v, r, c)
        ours, bvh = mcverify_rates(exe, a.spp, a.res)
        for k, r in ours.items():
            keep("mcverify " + k, r["camera_samples_per_s"], r["camera_samples_per_cpu_s"], {"rays_per_s": r["rays_per_s"]})
    base = best["mitsuba scalar_rgb"]["camera_samples_per_s"]
    base_cpu = best["mitsuba scalar_rgb"]["camera_samples_per_cpu_s"]
    print(f"Cornell box {a.res}x{a.res}, {a.spp} spp, {os.cpu_count()} cores, best of {a.rounds}")
    print("  (wall-clock rate; per CPU-second rate, which other load on the machine disturbs less)")
    for k, v in best.items():
        rays = f"  {v['rays_per_s'] / 1e6:6.2f} M rays/s" if "rays_per_s" in v else ""
        print(
            f"  {k:<28} {v['camera_samples_per_s'] / 1e6:6.2f} M camera samples/s ({v['camera_samples_per_s'] / base:4.2f}x scalar_rgb)"
            f"  {v['camera_samples_per_cpu_s'] / 1e6:6.2f} M per CPU-s ({v['camera_samples_per_cpu_s'] / base_cpu:4.2f}x){rays}"
        )
    for name, prims, secs in bvh:
        print(f"  BVH build {name}: {prims} primitives, {secs * 1e3:.2f} ms")
    if a.json:
        json.dump({"spp": a.spp, "res": a.res, "best": best, "bvh": bvh}, open(a.json, "w"), indent=2)


if __name__ == "__main__":
    main()
