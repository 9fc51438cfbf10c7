#!/usr/bin/env python3
"""Render a scene with Mitsuba 3 (optional tooling; no test depends on it).

Makes the Mitsuba reference images that mcverify's tests and reports compare with, e.g. the
committed tests/data/cornell_direct_mitsuba_64px.exr:

    python3 scripts/mitsuba_reference.py experiments/scenes/cornell-box/cornell_box.xml \
        --res 64 --spp 65536 -o tests/data/cornell_direct_mitsuba_64px.exr

`--res` and `--spp` fill the scene's `$res` and `$spp` defaults. With `--passes K` the image is the
mean of K renders with seeds 0..K-1 and a second EXR `<out>.var.exr` holds the per-pixel variance
of that mean (sample variance of the K passes / K), an independent check of the noise model.
"""
import argparse
import time

import numpy as np


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scene")
    ap.add_argument("--res", type=int, default=256)
    ap.add_argument("--spp", type=int, default=1024)
    ap.add_argument("--passes", type=int, default=1)
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("-o", "--output", required=True)
    a = ap.parse_args()

    import mitsuba as mi

    mi.set_variant(a.variant)
    scene = mi.load_file(a.scene, res=a.res, spp=a.spp)
    imgs = []
    t0 = time.time()
    for k in range(a.passes):
        imgs.append(np.array(mi.render(scene, spp=a.spp, seed=k), dtype=np.float64)[..., :3])
    dt = time.time() - t0
    stack = np.stack(imgs)
    mean = stack.mean(axis=0)
    mi.Bitmap(mean.astype(np.float32)).write(a.output)
    if a.passes > 1:
        var = stack.var(axis=0, ddof=1) / a.passes
        mi.Bitmap(var.astype(np.float32)).write(a.output.replace(".exr", ".var.exr"))
    print(f"{a.output}: {a.res}x{a.res}, {a.spp} spp x {a.passes} passes, {a.variant}, {dt:.1f} s")


if __name__ == "__main__":
    main()
