#!/usr/bin/env python3
"""Render a scene with Mitsuba 3 (optional tooling; no test depends on it).

Makes the Mitsuba reference images that mcverify's tests and reports compare with, e.g. the
committed tests/data/cornell_direct_mitsuba_64px.exr:

    python3 scripts/mitsuba_reference.py experiments/scenes/cornell-box/cornell_box.xml \
        --res 64 --spp 65536 -o tests/data/cornell_direct_mitsuba_64px.exr

`--res` and `--spp` fill the scene's `$res` and `$spp` defaults. With `--passes K` the image is the
mean of K renders with seeds 0..K-1 and a second EXR `<out>.var.exr` holds the per-pixel variance
of that mean (sample variance of the K passes / K), an independent check of the noise model.
Run it from a scratch directory if Mitsuba writes files next to it; commit only the EXRs.

Guards (see experiments/scenes/ao-detail/README.md for the measurements behind them):

* AO scenes are detected from the XML (`is_ao_scene`): a `direct` integrator, a single emitter
  that is a top-level `constant` of radiance 1, and every shape with a white (reflectance 1)
  `diffuse` BSDF; `--ao yes|no` overrides the detection. An AO scene is rendered with cosine
  (BSDF) sampling only, never emitter sampling, so no shadow ray of the constant emitter (whose
  length comes from the scene's bounding box) enters. `--ao-integrator` picks how:
  - `ao` (default): a small Python integrator on Mitsuba's own intersection, shading frame,
    `spawn_ray`, `ray_test` and cosine warp, computing mcverify's definition of AO: the cosine-
    weighted visible fraction of the hemisphere about the shading normal turned to the side of
    the surface the camera sees (the geometric side). Needs a vectorised variant (llvm_ad_rgb) to
    be fast; in scalar_rgb it runs one Python call per sample.
  - `direct`: Mitsuba's `direct` with `emitter_samples = 0, bsdf_samples = 1`. Identical to `ao`
    except where the interpolated shading normal faces away from the camera while the face does
    not: there Mitsuba's one-sided diffuse BSDF returns 0 (its `cos_theta_i > 0` test), which is
    not AO (0.14 % of the AO-detail tile's camera samples, +0.03 % on its image mean, z = 4).
* The scene is loaded with `optimize=False`: Mitsuba 3.9's mesh merging (the default) joins
  shapes that share a BSDF into one mesh whose bounding box omits the `rectangle`s converted into
  it, so the scene's bounding box is too small (the constant emitter's shadow rays stop short of
  occluders). After loading, `shapes_outside` checks that the scene's bounding box holds every
  shape's box and, for meshes, the box of its vertices; otherwise the script exits with status 2
  naming the shape (`--skip-bbox-check` to render anyway).

The pure logic (`is_ao_scene`, `bbox_contains`, `shapes_outside`) needs no Mitsuba; it is tested by
`python3 -m pytest scripts/tests`.
"""
import argparse
import re
import sys
import time
import xml.etree.ElementTree as ET


def _is_one(value):
    """Whether an XML colour/float value string ("1", "1, 1, 1", "1 1 1") is exactly 1."""
    try:
        parts = [float(p) for p in re.split(r"[,\s]+", value.strip()) if p]
    except ValueError:
        return False
    return len(parts) in (1, 3) and all(p == 1.0 for p in parts)


def _white_diffuse(bsdf):
    """Whether a `<bsdf>` element is a diffuse BSDF of reflectance exactly 1."""
    if bsdf.get("type") != "diffuse":
        return False
    refl = [c for c in bsdf if c.get("name") == "reflectance"]
    return len(refl) == 1 and refl[0].tag in ("rgb", "float") and _is_one(refl[0].get("value", ""))


def is_ao_scene(xml_text):
    """(is_ao, reason): whether the scene's `direct` radiance equals unbounded ambient occlusion.

    True when the integrator is `direct`, the only emitter is a top-level `constant` of radiance 1
    and every shape has (by reference or inline) a white diffuse BSDF: then
    L(x) = (1/pi) * integral of V cos dw, mcverify's `ao` integrator. `reason` says why not."""
    root = ET.fromstring(xml_text)
    integ = root.findall("integrator")
    if len(integ) != 1 or integ[0].get("type") != "direct":
        return False, "the integrator is not `direct`"
    emitters = root.findall(".//emitter")
    if len(emitters) != 1 or emitters[0] not in list(root) or emitters[0].get("type") != "constant":
        return False, "the emitters are not a single top-level `constant`"
    rad = [c for c in emitters[0] if c.get("name") == "radiance"]
    if len(rad) != 1 or not _is_one(rad[0].get("value", "")):
        return False, "the constant emitter's radiance is not 1"
    named = {b.get("id"): b for b in root.iter("bsdf") if b.get("id")}
    for i, shape in enumerate(root.iter("shape")):
        inline = shape.findall("bsdf")
        refs = [named.get(r.get("id")) for r in shape.findall("ref")]
        bsdfs = inline + [b for b in refs if b is not None]
        if len(bsdfs) != 1 or not _white_diffuse(bsdfs[0]):
            name = shape.get("id") or f"#{i} ({shape.get('type')})"
            return False, f"shape {name} has no white diffuse BSDF"
    return True, "direct integrator, unit constant sky, white diffuse shapes"


def bbox_contains(outer, inner, rel_tol=1e-5):
    """Whether box `outer` = (min, max) holds box `inner` (3-vectors), up to `rel_tol` times the
    outer box's largest extent (f32 round-off). An empty inner box (min > max) is held."""
    (omin, omax), (imin, imax) = outer, inner
    if any(imin[k] > imax[k] for k in range(3)):
        return True
    tol = rel_tol * max(1.0, max(omax[k] - omin[k] for k in range(3)))
    return all(imin[k] >= omin[k] - tol and imax[k] <= omax[k] + tol for k in range(3))


def shapes_outside(scene_box, shapes, rel_tol=1e-5):
    """Names and boxes of the shapes whose box is not held by `scene_box`.

    `shapes` is a list of (name, box); a mesh appears twice, with its own box and with the box of
    its vertices (a stale box is what Mitsuba's mesh merging leaves)."""
    return [(name, box) for name, box in shapes if not bbox_contains(scene_box, box, rel_tol)]


def _fmt(v):
    return "(" + ", ".join(f"{float(x):.6g}" for x in v) + ")"


def _shape_boxes(mi, scene):
    """(name, box) for every shape of a loaded scene: its bbox(), and for meshes its vertices'."""
    import numpy as np

    out = []
    for i, sh in enumerate(scene.shapes()):
        m = re.search(r'name = "([^"]*)"', str(sh))
        name = sh.id() or (m.group(1).strip() if m else "") or f"#{i}"
        name = f"{name!r} ({type(sh).__name__})"
        b = sh.bbox()
        out.append((name, (list(b.min), list(b.max))))
        if sh.is_mesh():
            p = mi.traverse(sh).get("vertex_positions")
            if p is not None and len(p) >= 3:
                v = np.array(p, dtype=np.float64).reshape(-1, 3)
                out.append((name + " vertices", (list(v.min(0)), list(v.max(0)))))
    return out


def _ao_integrator(mi):
    """A Mitsuba integrator for AO as mcverify defines it (see the module docstring)."""
    import drjit as dr

    class AoIntegrator(mi.SamplingIntegrator):
        def __init__(self, props=None):
            super().__init__(props if props is not None else mi.Properties())

        def sample(self, scene, sampler, ray, medium=None, active=True):
            si = scene.ray_intersect(ray, active)
            hit = active & si.is_valid()
            wo = -ray.d
            side = dr.select(dr.dot(si.n, wo) >= 0, si.n, -si.n)
            ns = si.sh_frame.n
            n = dr.select(dr.dot(ns, side) >= 0, ns, -ns)
            local = mi.warp.square_to_cosine_hemisphere(sampler.next_2d(active))
            w = mi.Frame3f(n).to_world(local)
            blocked = scene.ray_test(si.spawn_ray(w), hit)
            # Estimate V (pdf cos/pi cancels the cosine and 1/pi); a camera ray that escapes sees
            # the unit sky.
            val = dr.select(hit, dr.select(blocked, 0.0, 1.0), 1.0)
            return mi.Spectrum(val), active, []

        def aov_names(self):
            return []

        def to_string(self):
            return "AoIntegrator[mcverify definition]"

    return AoIntegrator()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scene")
    ap.add_argument("--res", type=int, default=256)
    ap.add_argument("--spp", type=int, default=1024)
    ap.add_argument("--passes", type=int, default=1)
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--ao", choices=["auto", "yes", "no"], default="auto",
                    help="render as ambient occlusion (auto: detect from the scene)")
    ap.add_argument("--ao-integrator", choices=["ao", "direct"], default="ao",
                    help="AO only: the Python AO integrator or Mitsuba's direct with BSDF sampling only")
    ap.add_argument("--optimize", action="store_true",
                    help="let Mitsuba merge meshes (its default; see the docstring)")
    ap.add_argument("--skip-bbox-check", action="store_true")
    ap.add_argument("-o", "--output", required=True)
    a = ap.parse_args()

    with open(a.scene, encoding="utf-8") as f:
        ao, why = is_ao_scene(f.read())
    if a.ao != "auto":
        ao, why = a.ao == "yes", f"--ao {a.ao}"

    import numpy as np
    import mitsuba as mi

    mi.set_variant(a.variant)
    scene = mi.load_file(a.scene, optimize=a.optimize, res=a.res, spp=a.spp)
    bad = shapes_outside((list(scene.bbox().min), list(scene.bbox().max)), _shape_boxes(mi, scene))
    if bad and not a.skip_bbox_check:
        b = scene.bbox()
        for name, (lo, hi) in bad:
            print(f"error: the scene's bounding box {_fmt(b.min)}..{_fmt(b.max)} does not hold shape "
                  f"{name}: {_fmt(lo)}..{_fmt(hi)}", file=sys.stderr)
        print("(shadow rays of a constant emitter would be too short; see the docstring)", file=sys.stderr)
        sys.exit(2)
    integrator = None
    if ao:
        if a.ao_integrator == "ao":
            integrator = _ao_integrator(mi)
        else:
            integrator = mi.load_dict({"type": "direct", "emitter_samples": 0, "bsdf_samples": 1})
    imgs = []
    t0 = time.time()
    for k in range(a.passes):
        img = mi.render(scene, spp=a.spp, seed=k, integrator=integrator)
        imgs.append(np.array(img, dtype=np.float64)[..., :3])
    dt = time.time() - t0
    stack = np.stack(imgs)
    mean = stack.mean(axis=0)
    mi.Bitmap(mean.astype(np.float32)).write(a.output)
    if a.passes > 1:
        var = stack.var(axis=0, ddof=1) / a.passes
        mi.Bitmap(var.astype(np.float32)).write(a.output.replace(".exr", ".var.exr"))
    mode = f"AO ({a.ao_integrator}; {why})" if ao else "scene integrator"
    print(f"{a.output}: {a.res}x{a.res}, {a.spp} spp x {a.passes} passes, {a.variant}, {mode}, {dt:.1f} s")


if __name__ == "__main__":
    main()
