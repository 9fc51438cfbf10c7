"""Mitsuba 3's own warps through mcverify's exact chi-square test.

Tests ``mi.warp.square_to_cosine_hemisphere`` and ``mi.warp.square_to_uniform_cone`` with their
pdfs (and inverses), converting numpy arrays to Mitsuba's vectorised types and back. The
vectorised variants compute in float32, so the tests run with ``precision="f32"``.

Run it directly (``python mitsuba_warps.py``) or through pytest (tests/test_mitsuba.py, skipped
when mitsuba is not installed). The ``llvm_ad_rgb`` variant needs LLVM >= 15 (Debian:
``apt-get install libllvm19``; Dr.Jit finds it, or set ``DRJIT_LIBLLVM_PATH``); without it the
example falls back on ``scalar_rgb``, one Python call per point, at fewer samples.
"""

import numpy as np

import mcverify


def set_variant():
    """The vectorised LLVM variant if it works here, else scalar; returns (mi, vectorised)."""
    import mitsuba as mi

    try:
        mi.set_variant("llvm_ad_rgb")
        # Compile and run one kernel now: a too-old LLVM fails here, not in the middle of a test.
        w = mi.warp.square_to_cosine_hemisphere(mi.Point2f([0.3, 0.7], [0.2, 0.9]))
        np.asarray(w)
        return mi, True
    except Exception:
        mi.set_variant("scalar_rgb")
        return mi, False


def _vectorised(mi):
    def p2(u):
        u = np.ascontiguousarray(u, dtype=np.float32)
        return mi.Point2f(u[:, 0], u[:, 1])

    def v3(w):
        w = np.ascontiguousarray(w, dtype=np.float32)
        return mi.Vector3f(w[:, 0], w[:, 1], w[:, 2])

    def rows(x):
        # Dr.Jit arrays convert to numpy as (components, n).
        return np.asarray(x).T

    def flat(x, n):
        # A constant density (the cone's) comes back as one value: broadcast it to every point.
        return np.broadcast_to(np.asarray(x, dtype=np.float32).reshape(-1), (n,))

    return p2, v3, rows, flat


def _scalar(mi):
    def per_point(f, make):
        return lambda a: np.array([np.asarray(f(make(*row))) for row in np.asarray(a, dtype=np.float64)])

    return per_point


def warps(mi, vectorised, cos_max=0.5):
    """(name, sample, pdf, inverse, support) of the two warps, as numpy callbacks."""
    W = mi.warp
    if vectorised:
        p2, v3, rows, flat = _vectorised(mi)
        return [
            ("mi.warp.square_to_cosine_hemisphere",
             lambda u: rows(W.square_to_cosine_hemisphere(p2(u))),
             lambda w: flat(W.square_to_cosine_hemisphere_pdf(v3(w)), len(w)),
             lambda w: rows(W.cosine_hemisphere_to_square(v3(w))),
             mcverify.Support.hemisphere()),
            (f"mi.warp.square_to_uniform_cone(cos_cutoff={cos_max})",
             lambda u: rows(W.square_to_uniform_cone(p2(u), cos_max)),
             lambda w: flat(W.square_to_uniform_cone_pdf(v3(w), cos_max), len(w)),
             lambda w: rows(W.uniform_cone_to_square(v3(w), cos_max)),
             mcverify.Support.cap(cos_max)),
        ]
    per_point = _scalar(mi)
    return [
        ("mi.warp.square_to_cosine_hemisphere",
         per_point(W.square_to_cosine_hemisphere, mi.Point2f),
         per_point(W.square_to_cosine_hemisphere_pdf, mi.Vector3f),
         per_point(W.cosine_hemisphere_to_square, mi.Vector3f),
         mcverify.Support.hemisphere()),
        (f"mi.warp.square_to_uniform_cone(cos_cutoff={cos_max})",
         per_point(lambda p: W.square_to_uniform_cone(p, cos_max), mi.Point2f),
         per_point(lambda v: W.square_to_uniform_cone_pdf(v, cos_max), mi.Vector3f),
         per_point(lambda v: W.uniform_cone_to_square(v, cos_max), mi.Vector3f),
         mcverify.Support.cap(cos_max)),
    ]


def main(samples=None):
    mi, vectorised = set_variant()
    if samples is None:
        samples = 10**6 if vectorised else 20_000
    results = []
    for name, sample, pdf, inverse, support in warps(mi, vectorised):
        r = mcverify.chi2_test(sample, pdf, domain="sphere", support=support, inverse=inverse,
                               samples=samples, precision="f32", name=name,
                               resolution=None if vectorised else (20, 10))
        print(f"{mi.variant()}: {r}")
        results.append(r)
    return results


if __name__ == "__main__":
    for r in main():
        assert r.accepted, r.reason
