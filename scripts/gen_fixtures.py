#!/usr/bin/env python3
"""Generate tests/fixtures/scipy_qmc.json once; the Rust tests read the committed file (CI has no Python).

Contents:
- "discrepancy": point sets with the values of scipy.stats.qmc.discrepancy for the methods
  L2-star, CD, WD and MD, and the exact values ("exact": computed in rational arithmetic, rounded
  once; the L2-star square root is taken in floating point). Points are dyadic rationals k / 2^32
  stored as the integers k, so every side reads exactly the same numbers. SciPy sums in plain
  floating point, so on point sets whose discrepancy is tiny compared to the O(1) terms it cancels
  (e.g. 256 Sobol points) SciPy itself is off from the exact value by more than 1e-10.
- "sobol": scipy's unscrambled Sobol points (Gray-code order) as integers x * 2^32.
- "halton": scipy's unscrambled Halton points (floats).

Run: python3 scripts/gen_fixtures.py   (needs numpy and scipy; written with scipy 1.17.1)
"""
import json
import math
import os
from fractions import Fraction

import numpy as np
import scipy
from scipy.stats import qmc

here = os.path.dirname(os.path.abspath(__file__))
out = os.path.join(here, "..", "tests", "fixtures", "scipy_qmc.json")
rng = np.random.default_rng(12345)
TWO32 = 2.0**32


def dyadic(n, d):
    return rng.integers(0, 2**32, size=(n, d), dtype=np.uint64)


sets = []


def exact(ints, method):
    """The discrepancy in exact rational arithmetic (the formulas of the Rust module docs)."""
    pts = [[Fraction(int(v), 2**32) for v in p] for p in ints]
    n, d = len(pts), len(pts[0])
    h = Fraction(1, 2)

    def f(x):
        a = abs(x - h)
        return {"L2-star": 1 - x * x, "CD": 1 + a / 2 - a * a / 2, "WD": 1, "MD": Fraction(5, 3) - a / 4 - a * a / 4}[method]

    def g(x, y):
        a, b, t = abs(x - h), abs(y - h), abs(x - y)
        if method == "L2-star":
            return 1 - max(x, y)
        if method == "CD":
            return 1 + a / 2 + b / 2 - t / 2
        if method == "WD":
            return Fraction(3, 2) - t * (1 - t)
        return Fraction(15, 8) - a / 4 - b / 4 - 3 * t / 4 + t * t / 2

    def prod(it):
        r = Fraction(1)
        for v in it:
            r *= v
        return r

    single = sum(prod(f(x) for x in p) for p in pts)
    diag = sum(prod(g(x, x) for x in p) for p in pts)
    off = sum(prod(g(x, y) for x, y in zip(pts[i], pts[j])) for i in range(n) for j in range(i + 1, n))
    double = (diag + 2 * off) / (n * n)
    if method == "L2-star":
        return math.sqrt(float(Fraction(1, 3**d) - Fraction(2, 2**d) / n * single + double))
    if method == "CD":
        return float(Fraction(13, 12) ** d - Fraction(2, n) * single + double)
    if method == "WD":
        return float(-Fraction(4, 3) ** d + double)
    return float(Fraction(19, 12) ** d - Fraction(2, n) * single + double)


def add(name, ints):
    x = ints.astype(np.float64) / TWO32
    entry = {"name": name, "n": int(x.shape[0]), "dims": int(x.shape[1]), "points": ints.astype(int).tolist()}
    entry["exact"] = {}
    for method in ["L2-star", "CD", "WD", "MD"]:
        entry[method] = float(qmc.discrepancy(x, method=method))
        entry["exact"][method] = exact(ints, method)
    sets.append(entry)


for n, d in [(1, 1), (16, 1), (100, 2), (512, 2), (256, 3), (128, 5), (64, 8), (40, 12)]:
    add(f"uniform n={n} d={d}", dyadic(n, d))
sob = qmc.Sobol(d=2, scramble=False).random(256)
add("sobol unscrambled n=256 d=2", (sob * TWO32).astype(np.uint64))
g = (np.arange(16) + 0.5) / 16
grid = np.array([[gx, gy] for gy in g for gx in g])
add("grid 16x16 centres", (grid * TWO32).astype(np.uint64))

sobol = qmc.Sobol(d=16, scramble=False).random(512)
halton = qmc.Halton(d=12, scramble=False).random(200)
data = {
    "generator": f"scripts/gen_fixtures.py, scipy {scipy.__version__}, numpy {np.__version__}",
    "discrepancy": sets,
    "sobol": {"order": "gray", "n": 512, "dims": 16, "points": (sobol * TWO32).astype(np.uint64).astype(int).tolist()},
    "halton": {"n": 200, "dims": 12, "points": halton.tolist()},
}
with open(out, "w") as f:
    json.dump(data, f, separators=(",", ":"))
    f.write("\n")
print("wrote", out, os.path.getsize(out), "bytes")
