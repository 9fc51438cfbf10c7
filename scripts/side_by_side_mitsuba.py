#!/usr/bin/env python3
"""Side by side: every planted bug of mcverify's registered chi-square suite and the correct
controls, through Mitsuba 3's `mitsuba.chi2.ChiSquareTest` at its defaults and through mcverify's
CLI, at several seeds and sample counts; writes the two detection tables next to each other with
the controls' false-alarm rates.

Optional tooling (like the other scripts here): needs Mitsuba 3 (`pip install mitsuba`, with
Debian's libllvm for the llvm variant) and numpy; the Rust tests never run it.

    python3 scripts/side_by_side_mitsuba.py [--seeds 10] [--samples 1000000,10000000]
        [--side both|mcverify|mitsuba|summary|diagnose] [--out reports/mitsuba-side-by-side]

mcverify side: the real registered cases through the CLI, one process per (seed, N):
`mcverify chi2 --samples N --seed S --json --no-plots` (the whole gate as a user runs it: every
correct warp, every planted bug and the BSDF part, at the gate's Sidak-corrected per-test level;
the subtle bugs are tested at the larger of N and their declared gate N, as the gate does). Its
verdict per case is `accepted`, its reason the JSON's `reason`.

Mitsuba side: numpy ports (float64 inside, float32 at Mitsuba's interface) of each bug's sample
and pdf functions and of the correct twins they were planted in (the controls), each run as
`ChiSquareTest(domain, sample_func, pdf_func, sample_dim, sample_count=N, seed=S).run(quiet=True)`:
Mitsuba's defaults (res = 101, ires = 4, significance level 0.01 with test_count = 1) except the
sample count and the seed. The seed is Mitsuba's own `seed` argument: its histogram draws the
uniforms from PCG32 streams keyed by `sample_tea_32(index, seed)`, so seeds 0..S-1 give
independent runs. Mitsuba's messages are captured and classified (pdf integral, statistic, sample
outside the domain / NaN, ...). Each test runs from a scratch directory (Mitsuba writes
`chi2_data.py` into the working directory on some failures).

Raw records go to OUT/results.json (one per run and case, both tools), the tables to
OUT/summary.md. With `--side mcverify` or `--side mitsuba` only that side is (re)run and the other
side's records in an existing results.json are kept; `--side summary` rewrites summary.md from
results.json; `--side diagnose` adds checks of the Mitsuba controls' false alarms (Mitsuba's own
warps at its defaults, the ports with finer cell integrals), kept apart from the tables.
"""
import argparse
import datetime
import glob
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

PI = math.pi
TAU = 2.0 * math.pi
F32 = np.float32

# --------------------------------------------------------------------------------------------
# Ports of mcverify's warps (src/warp/*.rs), vectorised over numpy float64 arrays.
# --------------------------------------------------------------------------------------------


def concentric(u1, u2):
    """Shirley-Chiu concentric map of [0,1]^2 onto the unit disk (disk.rs)."""
    a, b = 2.0 * u1 - 1.0, 2.0 * u2 - 1.0
    first = np.abs(a) > np.abs(b)
    r = np.where(first, a, b)
    num = np.where(first, b, a)
    with np.errstate(divide="ignore", invalid="ignore"):
        q = np.where(r == 0.0, 0.0, num / np.where(r == 0.0, 1.0, r))
    s, c = np.sin(PI / 4 * q), np.cos(PI / 4 * q)
    return r * np.where(first, c, s), r * np.where(first, s, c)


def disk_pdf(x, y):
    return np.where(x * x + y * y <= 1.0, 1.0 / PI, 0.0)


def naive_disk(u1, u2):
    return u1 * np.cos(TAU * u2), u1 * np.sin(TAU * u2)


def naive_disk_pdf(x, y):
    r = np.sqrt(x * x + y * y)
    with np.errstate(divide="ignore"):
        return np.where(r <= 1.0, 1.0 / (TAU * r), 0.0)


def from_z_phi(z, phi):
    r = np.sqrt(np.maximum(1.0 - z * z, 0.0))
    return r * np.cos(phi), r * np.sin(phi), z


def cosine_hemi(u1, u2):
    x, y = concentric(u1, u2)
    return x, y, np.sqrt(np.maximum(1.0 - x * x - y * y, 0.0))


def cosine_pdf(x, y, z):
    return np.where(z >= 0.0, z / PI, 0.0)


def uniform_hemi(u1, u2):
    return from_z_phi(u1, TAU * u2)


def uniform_hemi_pdf(x, y, z):
    return np.where(z >= 0.0, 1.0 / TAU, 0.0)


def uniform_sphere(u1, u2):
    return from_z_phi(1.0 - 2.0 * u1, TAU * u2)


def uniform_sphere_pdf(x, y, z):
    return np.full_like(z, 1.0 / (4.0 * PI))


def cone(u1, u2, cos_max):
    return from_z_phi(1.0 - u1 * (1.0 - cos_max), TAU * u2)


def cone_pdf(z, cos_max):
    return np.where(z >= cos_max, 1.0 / (TAU * (1.0 - cos_max)), 0.0)


def vmf(u1, u2, kappa):
    z = 1.0 + np.log1p((u1 - 1.0) * -np.expm1(-2.0 * kappa)) / kappa
    return from_z_phi(np.clip(z, -1.0, 1.0), TAU * u2)


def vmf_pdf(z, kappa):
    return kappa * np.exp(kappa * (z - 1.0)) / (TAU * -np.expm1(-2.0 * kappa))


def normalize(x, y, z):
    n = np.sqrt(x * x + y * y + z * z)
    return x / n, y / n, z / n


def beckmann(u1, u2, a):
    r = np.sqrt(np.maximum(-np.log1p(-u1), 0.0))
    return normalize(a * r * np.cos(TAU * u2), a * r * np.sin(TAU * u2), np.ones_like(u1))


def beckmann_d(x, y, z, a):
    z2 = z * z
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        e = (x * x + y * y) / (a * a) / z2
        d = np.exp(-e) / PI / (a * a * z2 * z2)
    return np.where(z > 0.0, d, 0.0)


def ggx(u1, u2, a):
    rho = np.sqrt(u1 / (1.0 - u1))
    return normalize(a * rho * np.cos(TAU * u2), a * rho * np.sin(TAU * u2), np.ones_like(u1))


def ggx_pdf(x, y, z, a):
    t = (x * x + y * y) / (a * a) + z * z
    return np.where(z > 0.0, 1.0 / (PI * a * a * t * t) * np.maximum(z, 0.0), 0.0)


def skew(t, e):
    """t + e t (1 - t) (planted/subtle.rs)."""
    return t + e * t * (1.0 - t)


def wobble(x, y, z, k, e):
    """The azimuth moved to phi + (e / k) sin(k phi) (planted/subtle.rs)."""
    r = np.sqrt(x * x + y * y)
    phi = np.arctan2(y, x)
    p = phi + e / k * np.sin(k * phi)
    return r * np.cos(p), r * np.sin(p), z


def uniform_triangle_bary(u1, u2):
    lower = u1 < u2
    b0 = np.where(lower, 0.5 * u1, u1 - 0.5 * u2)
    b1 = np.where(lower, u2 - 0.5 * u1, 0.5 * u2)
    return b0, b1, 1.0 - b0 - b1


TRI = (np.array([-0.9, -0.8]), np.array([0.7, -0.3]), np.array([0.1, 0.95]))


def cross2(a, b):
    return a[0] * b[1] - a[1] * b[0]


def tri_sample_from_bary(b0, b1, b2, tri=TRI):
    a, b, c = tri
    return a[0] * b0 + b[0] * b1 + c[0] * b2, a[1] * b0 + b[1] * b1 + c[1] * b2


def tri_pdf(x, y, tri=TRI):
    a, b, c = tri
    d = cross2(b - a, c - a)
    px, py = x - a[0], y - a[1]
    b1 = (px * (c - a)[1] - py * (c - a)[0]) / d
    b2 = ((b - a)[0] * py - (b - a)[1] * px) / d
    inside = (1.0 - b1 - b2 >= 0.0) & (b1 >= 0.0) & (b2 >= 0.0)
    return np.where(inside, 1.0 / (0.5 * abs(d)), 0.0)


def sample_linear(u, a, b):
    x = u * (a + b) / (a + np.sqrt((1.0 - u) * a * a + u * b * b))
    x = np.where((u == 0.0) & (a == 0.0), 0.0, x)
    return np.minimum(x, 1.0 - np.finfo(float).eps / 2)


def bilinear(u1, u2, w):
    y = sample_linear(u2, w[0] + w[1], w[2] + w[3])
    x = sample_linear(u1, (1.0 - y) * w[0] + y * w[2], (1.0 - y) * w[1] + y * w[3])
    return x, y


def bilinear_pdf(x, y, w):
    inside = (x >= 0) & (x <= 1) & (y >= 0) & (y <= 1)
    f = (1 - x) * (1 - y) * w[0] + x * (1 - y) * w[1] + (1 - x) * y * w[2] + x * y * w[3]
    return np.where(inside, 4.0 * f / sum(w), 0.0)


class Pc1:
    """PiecewiseConstant1D (distribution.rs)."""

    def __init__(self, func):
        self.func = np.asarray(func, dtype=float)
        n = len(self.func)
        cdf = np.concatenate([[0.0], np.cumsum(self.func / n)])
        self.integral = cdf[n]
        cdf = cdf / self.integral if self.integral > 0 else np.arange(n + 1) / n
        cdf[n] = 1.0
        self.cdf = cdf

    def sample(self, u):
        n = len(self.func)
        o = np.minimum(np.maximum(np.searchsorted(self.cdf, u, side="right") - 1, 0), n - 1)
        width = self.cdf[o + 1] - self.cdf[o]
        with np.errstate(divide="ignore", invalid="ignore"):
            du = np.where(width > 0, (u - self.cdf[o]) / np.where(width > 0, width, 1.0), 0.0)
        return np.minimum((o + du) / n, 1.0 - np.finfo(float).eps / 2), o


class Pc2:
    """PiecewiseConstant2D (distribution.rs): rows are v, each row a conditional in u; the
    marginal over rows may be given (the planted wrong marginal)."""

    def __init__(self, weights, nu, nv, marginal=None):
        w = np.asarray(weights, dtype=float).reshape(nv, nu)
        self.nu, self.nv, self.w = nu, nv, w
        self.cond = [Pc1(r) for r in w]
        self.correct_marginal = Pc1([c.integral for c in self.cond])
        self.marginal = marginal if marginal is not None else self.correct_marginal

    def sample(self, u1, u2):
        v, row = self.marginal.sample(u2)
        x = np.empty_like(u1)
        for r in np.unique(row):
            m = row == r
            x[m] = self.cond[r].sample(u1[m])[0]
        return x, v

    def weight_pdf(self, x, y):
        """weight(iu, iv) / integral, the density on [0,1]^2 (the correct table's)."""
        inside = (x >= 0) & (x <= 1) & (y >= 0) & (y <= 1)
        iv = np.minimum((np.clip(y, 0, 1) * self.nv).astype(int), self.nv - 1)
        iu = np.minimum((np.clip(x, 0, 1) * self.nu).astype(int), self.nu - 1)
        return np.where(inside, self.w[iv, iu] / self.correct_marginal.integral, 0.0)


def environment_weights_with_ground(nu, nv, ground):
    out = []
    for iv in range(nv):
        for iu in range(nu):
            x, y = (iu + 0.5) / nu, (iv + 0.5) / nv
            sky = 0.05 + 0.5 * math.sin(PI * y) * (1.0 + 0.5 * math.cos(TAU * x))
            sun = 8.0 * math.exp(-((x - 0.7) ** 2 + (y - 0.3) ** 2) / 0.005)
            out.append(ground if y > 0.875 else sky + sun)
    return out


def env2d_correct():
    return Pc2(environment_weights_with_ground(16, 16, 0.02), 16, 16)


def env2d_wrong():
    w = np.asarray(environment_weights_with_ground(16, 16, 0.02)).reshape(16, 16)
    columns = w.sum(axis=0) / 16.0
    return Pc2(w.ravel(), 16, 16, marginal=Pc1(columns))


# Triangle light (light.rs, example_triangle_light) and Arvo's spherical triangle.
LIGHT_X = np.zeros(3)
LIGHT_V = [np.array([1.0, 0.2, 0.4]), np.array([0.6, 1.0, 0.5]), np.array([1.1, 0.8, 1.2])]


def light_area(v=LIGHT_V):
    return 0.5 * np.linalg.norm(np.cross(v[1] - v[0], v[2] - v[0]))


def light_sample(u1, u2, v=LIGHT_V):
    b0, b1, b2 = uniform_triangle_bary(u1, u2)
    p = [v[0][k] * b0 + v[1][k] * b1 + v[2][k] * b2 - LIGHT_X[k] for k in range(3)]
    return normalize(*p)


def light_hit_t(x, y, z, v=LIGHT_V):
    """Moller-Trumbore from LIGHT_X along w: t where it hits, NaN where it misses."""
    e1, e2 = v[1] - v[0], v[2] - v[0]
    w = np.stack([x, y, z], axis=-1)
    p = np.cross(w, e2)
    det = p @ e1
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / det
        s = LIGHT_X - v[0]
        b1 = (p @ s) * inv
        q = np.cross(s, e1)
        b2 = (w @ q) * inv
        t = np.full_like(x, float(e2 @ q)) * inv
    hit = (np.abs(det) >= 1e-300) & (b1 >= 0) & (b2 >= 0) & (b1 + b2 <= 1) & (t > 0)
    return np.where(hit, t, np.nan)


def light_pdf(x, y, z, v=LIGHT_V):
    t = light_hit_t(x, y, z, v)
    n = np.cross(v[1] - v[0], v[2] - v[0])
    n = n / np.linalg.norm(n)
    cos = np.abs(n[0] * x + n[1] * y + n[2] * z)
    with np.errstate(invalid="ignore", divide="ignore"):
        val = t * t / (light_area(v) * cos)
    return np.where(np.isnan(t), 0.0, val)


class SphTri:
    """SphericalTriangle with Arvo's sampling (light.rs)."""

    def __init__(self, d):
        d = [np.asarray(v, float) / np.linalg.norm(v) for v in d]
        self.d = d
        a, b, c = d
        self.omega = 2.0 * math.atan2(abs(a @ np.cross(b, c)), 1.0 + a @ b + b @ c + c @ a)
        cen = a + b + c
        self.normals = []
        for i in range(3):
            n = np.cross(d[i], d[(i + 1) % 3])
            self.normals.append(-n if n @ cen < 0 else n)

        def angle(p, q, r):
            m, n = np.cross(p, q), np.cross(p, r)
            return math.acos(max(-1.0, min(1.0, (m / np.linalg.norm(m)) @ (n / np.linalg.norm(n)))))

        self.alpha = angle(a, b, c)
        beta, gamma = angle(b, c, a), angle(c, a, b)
        self.area = self.alpha + beta + gamma - PI
        self.sin_alpha, self.cos_alpha = math.sin(self.alpha), math.cos(self.alpha)
        cp = c - a * (c @ a)
        self.c_perp = cp / np.linalg.norm(cp)
        self.cos_c = a @ b

    def sample(self, u1, u2):
        a, b = self.d[0], self.d[1]
        s, t = np.sin(u1 * self.area - self.alpha), np.cos(u1 * self.area - self.alpha)
        uu = t - self.cos_alpha
        vv = s + self.sin_alpha * self.cos_c
        den = (vv * s + uu * t) * self.sin_alpha
        with np.errstate(divide="ignore", invalid="ignore"):
            q = np.where(den == 0.0, 1.0,
                         np.clip(((vv * t - uu * s) * self.cos_alpha - vv) / np.where(den == 0, 1, den), -1, 1))
        sq = np.sqrt(np.maximum(1.0 - q * q, 0.0))
        ch = [a[k] * q + self.c_perp[k] * sq for k in range(3)]
        chb = ch[0] * b[0] + ch[1] * b[1] + ch[2] * b[2]
        z = 1.0 - u2 * (1.0 - chb)
        o = [ch[k] - b[k] * chb for k in range(3)]
        o = normalize(*o)
        sz = np.sqrt(np.maximum(1.0 - z * z, 0.0))
        return normalize(*[b[k] * z + o[k] * sz for k in range(3)])

    def pdf(self, x, y, z):
        inside = np.ones_like(x, dtype=bool)
        for n in self.normals:
            inside &= n[0] * x + n[1] * y + n[2] * z >= 0.0
        return np.where(inside, 1.0 / self.omega, 0.0)


def light_sph():
    return SphTri([v - LIGHT_X for v in LIGHT_V])


def small_sph():
    return SphTri([[0.40, 0.25, 0.88], [0.52, 0.22, 0.82], [0.46, 0.36, 0.81]])


# Environment map (envmap.rs): the procedural lat-long map at 32 x 16 texels.
def sq_to_dir(px, py):
    st, ct = np.sin(PI * py), np.cos(PI * py)
    return st * np.cos(TAU * px), st * np.sin(TAU * px), ct


def procedural_luminance(w, h):
    sx, sy, sz = sq_to_dir(np.array(1.2 / TAU), np.array(35.0 / 180.0))
    sun = np.array([float(sx), float(sy), float(sz)])
    cos_sun = math.cos(math.radians(6.0))
    out = []
    for j in range(h):
        for i in range(w):
            cx, cy = (i + 0.5) / w, (j + 0.5) / h
            d = np.array([float(v) for v in sq_to_dir(np.array(cx), np.array(cy))])
            if d[2] < 0.0:
                out.append(0.03)
            else:
                cos_a = d @ sun
                sky = 0.4 + 0.8 * (1.0 - d[2]) + 0.3 * math.cos(TAU * cx)
                glow = 20.0 * math.exp((cos_a - 1.0) * 40.0)
                disk = 2000.0 if cos_a >= cos_sun else 0.0
                out.append(sky + glow + disk)
    return out


class Env:
    def __init__(self, w=32, h=16, mean_sin=True):
        lum = np.asarray(procedural_luminance(w, h)).reshape(h, w)
        z = np.cos(PI * np.arange(h + 1) / h)
        z[0], z[h] = 1.0, -1.0
        self.z_edges = z
        s = (z[:-1] - z[1:]) * h / PI if mean_sin else np.ones(h)
        self.w, self.h = w, h
        self.dist = Pc2((lum * s[:, None]).ravel(), w, h)

    def sample_square(self, u1, u2):
        return self.dist.sample(u1, u2)

    def pdf(self, x, y, z):
        r = np.sqrt(x * x + y * y)
        # partition_point(e > z) over the interior edges z_edges[1..h].
        inner = self.z_edges[1:self.h]
        row = np.searchsorted(-inner, -z, side="left")
        row = np.minimum(row, self.h - 1)
        phi = np.arctan2(y, x)
        phi = np.where(phi < 0, phi + TAU, phi)
        col = np.minimum((phi / TAU * self.w).astype(int), self.w - 1)
        p = self.dist.w[row, col] / self.dist.correct_marginal.integral
        return p / (2.0 * PI * PI * np.maximum(r, 1e-300))

    def pdf_missing_sin(self, x, y, z):
        r = np.sqrt(x * x + y * y)
        phi = np.arctan2(y, x)
        phi = np.where(phi < 0, phi + TAU, phi)
        return self.dist.weight_pdf(phi / TAU, np.arctan2(r, z) / PI) / (2.0 * PI * PI)


def spherical_phi_fract(x):
    return x - np.floor(x)


def exp_sample(u, lam, x_max):
    mass = -math.expm1(-lam * x_max)
    return np.minimum(-np.log1p(-u * mass) / lam, x_max)


def exp_pdf(x, lam, x_max):
    mass = -math.expm1(-lam * x_max)
    return np.where((x >= 0) & (x <= x_max), lam * np.exp(-lam * x) / mass, 0.0)


# --------------------------------------------------------------------------------------------
# The cases. domain: "disk" ([-1,1]^2 plane), "unit" ([0,1]^2 plane), "sphere", "line" ([0,1]).
# sample(u1, u2) -> coordinates; pdf(coordinates) -> density. `twin` names the control a bug was
# planted in; `note` says what the port cannot express.
# --------------------------------------------------------------------------------------------


def build_cases():
    E2C, E2W = env2d_correct(), env2d_wrong()
    LS, SS = light_sph(), small_sph()
    ENV, ENV_NOSIN = Env(), Env(mean_sin=False)
    cos_max = 0.7
    tan_max = math.sqrt(1.0 - cos_max * cos_max) / cos_max

    def nan_disk(u1, u2):
        x, y = concentric(u1, u2)
        bad = np.maximum(np.abs(u1 - 0.5), np.abs(u2 - 0.5)) < 0.005
        return np.where(bad, np.nan, x), np.where(bad, np.nan, y)

    def octant_skew(u1, u2):
        a, b = 2.0 * u1 - 1.0, 2.0 * u2 - 1.0
        with np.errstate(divide="ignore", invalid="ignore"):
            q = np.where((a > np.abs(b)) & (b > 0.0), a * skew(b / np.where(a == 0, 1, a), 0.1), b)
        return concentric(u1, 0.5 * (q + 1.0))

    def cone_area(u1, u2):
        dx, dy = concentric(u1, u2)
        return normalize(dx * tan_max, dy * tan_max, np.ones_like(dx))

    def env_sample(env, kind=None):
        def f(u1, u2):
            px, py = env.sample_square(u1, u2)
            if kind == "half_texel":
                px = spherical_phi_fract(px + 0.5 / env.w)
            elif kind == "flip":
                py = 1.0 - py
            return sq_to_dir(px, py)
        return f

    def ggx_tail(u1, u2):
        x, y, z = ggx(u1, u2, 0.3)
        wx, wy, wz = wobble(x, y, z, 1.0, 0.1)
        t = u1 > 0.9
        return np.where(t, wx, x), np.where(t, wy, y), np.where(t, wz, z)

    C = []

    def add(cid, kind, domain, sample, pdf, twin=None, note=None, dim=2):
        C.append(dict(id=cid, kind=kind, domain=domain, sample=sample, pdf=pdf, twin=twin, note=note, dim=dim))

    # Controls: the correct warps the bugs are twins of (at the bugs' parameters).
    add("uniform_disk_concentric", "control", "disk", concentric, disk_pdf)
    add("naive_disk_polar", "control", "disk", naive_disk, naive_disk_pdf)
    add("piecewise_constant_2d(16x16 env weights)", "control", "unit", E2C.sample, E2C.weight_pdf)
    add("uniform_triangle", "control", "disk", lambda a, b: tri_sample_from_bary(*uniform_triangle_bary(a, b)), tri_pdf)
    add("bilinear(w=[1,2,3,4])", "control", "unit", lambda a, b: bilinear(a, b, [1, 2, 3, 4]), lambda x, y: bilinear_pdf(x, y, [1, 2, 3, 4]))
    add("cosine_hemisphere", "control", "sphere", cosine_hemi, cosine_pdf)
    add("uniform_hemisphere", "control", "sphere", uniform_hemi, uniform_hemi_pdf)
    add("uniform_sphere", "control", "sphere", uniform_sphere, uniform_sphere_pdf)
    add("beckmann(alpha=0.5)", "control", "sphere", lambda a, b: beckmann(a, b, 0.5), lambda x, y, z: beckmann_d(x, y, z, 0.5) * np.maximum(z, 0))
    add("light_triangle_area(example)", "control", "sphere", light_sample, light_pdf)
    add("spherical_triangle(example light)", "control", "sphere", LS.sample, LS.pdf)
    add("uniform_cone(cos_max=0.7)", "control", "sphere", lambda a, b: cone(a, b, 0.7), lambda x, y, z: cone_pdf(z, 0.7))
    add("ggx(alpha=0.3)", "control", "sphere", lambda a, b: ggx(a, b, 0.3), lambda x, y, z: ggx_pdf(x, y, z, 0.3))
    add("von_mises_fisher(kappa=10)", "control", "sphere", lambda a, b: vmf(a, b, 10.0), lambda x, y, z: vmf_pdf(z, 10.0))
    add("envmap(procedural 32x16)", "control", "sphere", env_sample(ENV), ENV.pdf)
    add("uniform_cone(cos_max=0.8)", "control", "sphere", lambda a, b: cone(a, b, 0.8), lambda x, y, z: cone_pdf(z, 0.8))
    add("spherical_triangle(small, 0.01 sr)", "control", "sphere", SS.sample, SS.pdf)
    add("uniform_cone(cos_max=0.95)", "control", "sphere", lambda a, b: cone(a, b, 0.95), lambda x, y, z: cone_pdf(z, 0.95))
    add("exponential_1d(lambda=2, x_max=1)", "control", "line", lambda u: exp_sample(u, 2.0, 1.0), lambda x: exp_pdf(x, 2.0, 1.0), dim=1)

    # The planted bugs, in registry order (src/warp/planted.rs, planted/envmap.rs, planted/subtle.rs).
    add("planted_naive_disk_claimed_uniform", "bug", "disk", naive_disk, disk_pdf, "uniform_disk_concentric")
    add("planted_distribution2d_wrong_marginal", "bug", "unit", E2W.sample, E2C.weight_pdf, "piecewise_constant_2d(16x16 env weights)")
    add("planted_triangle_missing_sqrt", "bug", "disk", lambda a, b: tri_sample_from_bary(1.0 - a, b * a, 1.0 - (1.0 - a) - b * a), tri_pdf, "uniform_triangle")
    add("planted_bilinear_transposed_weights", "bug", "unit", lambda a, b: bilinear(a, b, [1, 2, 3, 4]), lambda x, y: bilinear_pdf(x, y, [1, 3, 2, 4]), "bilinear(w=[1,2,3,4])")
    add("planted_disk_nan_at_center", "bug", "disk", nan_disk, disk_pdf, "uniform_disk_concentric")
    add("planted_cosine_claimed_uniform", "bug", "sphere", cosine_hemi, uniform_hemi_pdf, "cosine_hemisphere")
    add("planted_hemisphere_missing_sin", "bug", "sphere",
        lambda a, b: (np.sin(a * PI / 2) * np.cos(TAU * b), np.sin(a * PI / 2) * np.sin(TAU * b), np.cos(a * PI / 2)),
        uniform_hemi_pdf, "uniform_hemisphere")
    add("planted_pdf_times_two", "bug", "sphere", uniform_sphere, lambda x, y, z: 2.0 * uniform_sphere_pdf(x, y, z), "uniform_sphere")
    add("planted_beckmann_missing_cos", "bug", "sphere", lambda a, b: beckmann(a, b, 0.5), lambda x, y, z: beckmann_d(x, y, z, 0.5), "beckmann(alpha=0.5)")
    add("planted_light_missing_conversion", "bug", "sphere", light_sample,
        lambda x, y, z: np.where(light_pdf(x, y, z) > 0, 1.0 / light_area(), 0.0), "light_triangle_area(example)")
    add("planted_spherical_triangle_with_area_pdf", "bug", "sphere", LS.sample, light_pdf, "spherical_triangle(example light)")
    add("planted_cone_area_density", "bug", "sphere", cone_area, lambda x, y, z: cone_pdf(z, cos_max), "uniform_cone(cos_max=0.7)")
    add("planted_pdf_below_horizon", "bug", "sphere", cosine_hemi, lambda x, y, z: np.abs(z) / PI, "cosine_hemisphere")
    add("planted_ggx_alpha_1pct", "bug", "sphere", lambda a, b: ggx(a, b, 0.3), lambda x, y, z: ggx_pdf(x, y, z, 0.303), "ggx(alpha=0.3)")
    add("planted_vmf_kappa_2pct", "bug", "sphere", lambda a, b: vmf(a, b, 10.0), lambda x, y, z: vmf_pdf(z, 10.2), "von_mises_fisher(kappa=10)")
    add("planted_negative_pdf", "bug", "sphere", cosine_hemi, lambda x, y, z: np.where(z >= 0, (z - 0.05) / PI / 0.9025, 0.0), "cosine_hemisphere")
    add("planted_unnormalised_direction", "bug", "sphere", lambda a, b: tuple(1.01 * c for c in cosine_hemi(a, b)), cosine_pdf, "cosine_hemisphere")
    add("planted_cosine_wrong_inverse", "bug", "sphere", cosine_hemi, cosine_pdf, "cosine_hemisphere",
        note="ported, but its defect is in the inverse, which Mitsuba's test does not take: the port is the correct sample and pdf")
    add("planted_envmap_table_missing_sin", "bug", "sphere", env_sample(ENV_NOSIN), ENV.pdf, "envmap(procedural 32x16)")
    add("planted_envmap_pdf_missing_sin", "bug", "sphere", env_sample(ENV), ENV.pdf_missing_sin, "envmap(procedural 32x16)")
    add("planted_envmap_half_texel_offset", "bug", "sphere", env_sample(ENV, "half_texel"), ENV.pdf, "envmap(procedural 32x16)")
    add("planted_envmap_flipped_v", "bug", "sphere", env_sample(ENV, "flip"), ENV.pdf, "envmap(procedural 32x16)")
    add("planted_exponential_untruncated_pdf", "bug", "line", lambda u: exp_sample(u, 2.0, 1.0),
        lambda x: np.where((x >= 0) & (x <= 1), 2.0 * np.exp(-2.0 * x), 0.0), "exponential_1d(lambda=2, x_max=1)", dim=1)
    add("planted_concentric_octant_skew", "bug", "disk", octant_skew, disk_pdf, "uniform_disk_concentric")
    add("planted_cosine_azimuthal_wobble", "bug", "sphere", lambda a, b: wobble(*cosine_hemi(a, b), 4.0, 0.03), cosine_pdf, "cosine_hemisphere")
    add("planted_cone_sampled_narrower", "bug", "sphere", lambda a, b: cone(a * 0.99, b, 0.8), lambda x, y, z: cone_pdf(z, 0.8), "uniform_cone(cos_max=0.8)")
    add("planted_spherical_triangle_skew", "bug", "sphere", lambda a, b: SS.sample(skew(a, 0.1), b), SS.pdf, "spherical_triangle(small, 0.01 sr)")
    add("planted_narrow_cone_radial_skew", "bug", "sphere", lambda a, b: cone(skew(a, 0.1), b, 0.95), lambda x, y, z: cone_pdf(z, 0.95), "uniform_cone(cos_max=0.95)")
    add("planted_ggx_alpha_0p8pct_no_inverse", "bug", "sphere", lambda a, b: ggx(a, b, 0.3), lambda x, y, z: ggx_pdf(x, y, z, 0.3025), "ggx(alpha=0.3)")
    add("planted_ggx_tail_mirror_shift", "bug", "sphere", ggx_tail, lambda x, y, z: ggx_pdf(x, y, z, 0.3), "ggx(alpha=0.3)")
    add("planted_exponential_rate_2pct", "bug", "line", lambda u: exp_sample(u, 2.04, 1.0), lambda x: exp_pdf(x, 2.0, 1.0),
        "exponential_1d(lambda=2, x_max=1)", dim=1)
    return C


# --------------------------------------------------------------------------------------------
# Mitsuba side
# --------------------------------------------------------------------------------------------

MITSUBA_CLASSES = [
    ("outside of the specified domain", "sample outside domain/NaN"),
    ("negative sample weights", "negative sample weight"),
    ("Sample weights add up", "sample weights > 1.1"),
    ("negative PDF value", "negative pdf"),
    ("PDF integrates to a value greater", "pdf integral > 1.1"),
    ("degrees of freedom is too low", "too few dof"),
    ("expected frequency 0", "samples where pdf = 0"),
    ("***** Rejected *****", "statistic"),
]


def mitsuba_classes(messages):
    return [c for key, c in MITSUBA_CLASSES if key in messages]


def make_mitsuba(variant):
    import drjit as dr
    import mitsuba as mi

    mi.set_variant(variant)
    from mitsuba.chi2 import ChiSquareTest, LineDomain, PlanarDomain, SphericalDomain

    def to_np(v):
        return np.asarray(v, dtype=np.float64)

    def f32(a):
        return mi.Float(np.ascontiguousarray(np.asarray(a, dtype=F32)))

    def adapt(case):
        dom, s, p = case["domain"], case["sample"], case["pdf"]
        if dom == "sphere":
            def sf(u):
                x, y, z = s(to_np(u.x), to_np(u.y))
                return mi.Vector3f(f32(x), f32(y), f32(z))

            def pf(w):
                return f32(p(to_np(w.x), to_np(w.y), to_np(w.z)))
            return SphericalDomain(), sf, pf
        if dom == "line":
            def sf(u):
                return mi.Vector1f(f32(s(to_np(u.x))))

            def pf(x):
                return f32(p(to_np(x)))
            return LineDomain(bounds=[0.0, 1.0]), sf, pf

        def sf(u):
            x, y = s(to_np(u.x), to_np(u.y))
            return mi.Vector2f(f32(x), f32(y))

        def pf(q):
            return f32(p(to_np(q.x), to_np(q.y)))
        bounds = mi.ScalarBoundingBox2f([-1, -1], [1, 1]) if dom == "disk" else mi.ScalarBoundingBox2f([0, 0], [1, 1])
        return PlanarDomain(bounds), sf, pf

    def run(case, n, seed, ires=None):
        domain, sf, pf = adapt(case)
        # ires only for the diagnostics (--side diagnose); the tables use Mitsuba's default.
        extra = {} if ires is None else dict(ires=ires)
        t = ChiSquareTest(domain=domain, sample_func=sf, pdf_func=pf, sample_dim=case["dim"],
                          sample_count=n, seed=seed, **extra)
        ok = bool(t.run(quiet=True))
        pv = t.p_value
        try:
            pv = float(pv[0]) if hasattr(pv, "__len__") else float(pv)
        except Exception:
            pv = None
        return ok, pv, t.messages

    return run, mi.__version__, dr.__version__


def run_mitsuba(cases, samples, seeds, variant, threads, log):
    import drjit as dr
    run, mver, dver = make_mitsuba(variant)
    if variant.startswith("llvm"):
        dr.set_thread_count(threads)
    scratch = tempfile.mkdtemp(prefix="mitsuba-chi2-")
    cwd = os.getcwd()
    os.chdir(scratch)
    records = []
    t0 = time.time()
    try:
        for n in samples:
            for case in cases:
                for s in range(seeds):
                    t = time.time()
                    ok, pv, msg = run(case, n, s)
                    cls = mitsuba_classes(msg)
                    records.append(dict(tool="mitsuba", id=case["id"], kind=case["kind"], samples=n, seed=s,
                                        accepted=ok, p_value=pv if pv is None or math.isfinite(pv) else str(pv),
                                        classes=cls, messages=msg.strip(), seconds=round(time.time() - t, 3)))
                log(f"mitsuba N={n} {case['id']}: rejected {sum(not r['accepted'] for r in records[-seeds:])}/{seeds}")
    finally:
        os.chdir(cwd)
        shutil.rmtree(scratch, ignore_errors=True)
    return records, dict(mitsuba=mver, drjit=dver, variant=variant, threads=threads,
                         seconds=round(time.time() - t0, 1))


def run_diagnostics(cases, res, variant, threads, log):
    """Whether the Mitsuba controls' false alarms come from the ports or from Mitsuba's test: (1)
    Mitsuba's own `mi.warp` versions of three controls through the same default test at the first N,
    seeds 0..2; (2) every control rejected at half the seeds or more, ported as in the tables, with
    finer cell integrals (ires = 32) at the first N, seed 0. Not part of the tables."""
    import drjit as dr
    run, _, _ = make_mitsuba(variant)
    import mitsuba as mi
    from mitsuba.chi2 import ChiSquareTest, PlanarDomain, SphericalDomain
    if variant.startswith("llvm"):
        dr.set_thread_count(threads)
    n = res["meta"]["samples"][0]
    own = [
        ("uniform_disk_concentric", "mi.warp.square_to_uniform_disk_concentric",
         PlanarDomain(mi.ScalarBoundingBox2f([-1, -1], [1, 1])), mi.warp.square_to_uniform_disk_concentric,
         lambda p: dr.select(dr.norm(p) <= 1, mi.warp.square_to_uniform_disk_concentric_pdf(p), 0)),
        ("uniform_cone(cos_max=0.8)", "mi.warp.square_to_uniform_cone(u, 0.8)", SphericalDomain(),
         lambda u: mi.warp.square_to_uniform_cone(u, 0.8),
         lambda v: dr.select(v.z >= 0.8, mi.warp.square_to_uniform_cone_pdf(v, 0.8), 0)),
        ("uniform_cone(cos_max=0.95)", "mi.warp.square_to_uniform_cone(u, 0.95)", SphericalDomain(),
         lambda u: mi.warp.square_to_uniform_cone(u, 0.95),
         lambda v: dr.select(v.z >= 0.95, mi.warp.square_to_uniform_cone_pdf(v, 0.95), 0)),
    ]
    scratch = tempfile.mkdtemp(prefix="mitsuba-chi2-")
    cwd = os.getcwd()
    os.chdir(scratch)
    out = dict(samples=n, own=[], fine=[])
    try:
        for control, fn, dom, sf, pf in own:
            acc = [bool(ChiSquareTest(domain=dom, sample_func=sf, pdf_func=pf, sample_dim=2, sample_count=n,
                                      seed=seed).run(quiet=True)) for seed in range(3)]
            out["own"].append(dict(control=control, function=fn, seeds=[0, 1, 2], accepted=acc))
            log(f"diagnose: {fn} at N={n}: accepted {acc}")
        recs = res.get("mitsuba", {}).get("records", [])
        for c in [c for c in cases if c["kind"] == "control"]:
            rs = [r for r in recs if r["id"] == c["id"] and r["samples"] == n]
            if rs and 2 * sum(not r["accepted"] for r in rs) >= len(rs):
                ok, pv, msg = run(c, n, 0, ires=32)
                out["fine"].append(dict(control=c["id"], ires=32, seed=0, accepted=ok, p_value=pv,
                                        classes=mitsuba_classes(msg)))
                log(f"diagnose: {c['id']} with ires = 32 at N={n}: accepted {ok}")
    finally:
        os.chdir(cwd)
        shutil.rmtree(scratch, ignore_errors=True)
    return out


# --------------------------------------------------------------------------------------------
# mcverify side
# --------------------------------------------------------------------------------------------


def mcverify_class(reason, accepted):
    if accepted:
        return []
    r = reason or ""
    for key, c in [("pdf(T(u)) |det DT(u)|", "Jacobian (pdf x det DT != 1)"),
                   ("the pdf integrates to", "pdf integral"),
                   ("is not finite", "sample NaN/inf"),
                   ("the pdf is -", "negative pdf"),
                   ("not a unit vector", "sample off domain (not unit)"),
                   ("inverse misses its round trip", "inverse round trip"),
                   ("the samples do not follow the claimed pdf", "statistic"),
                   ("outside", "sample outside support")]:
        if key in r:
            return [c]
    return ["other: " + r[:60]]


def find_exe():
    repo = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
    root = os.path.join(repo, "target")
    found = glob.glob(os.path.join(root, "*", "release", "mcverify")) + glob.glob(os.path.join(root, "release", "mcverify"))
    if not found:
        raise SystemExit("no mcverify binary under target/: run `cargo build --release` first or pass --exe")
    return max(found, key=os.path.getmtime)


def run_mcverify(exe, samples, seeds, threads, log):
    env = dict(os.environ, RAYON_NUM_THREADS=str(threads))
    out = tempfile.mkdtemp(prefix="mcverify-chi2-")
    records, meta = [], {}
    t0 = time.time()
    try:
        for n in samples:
            for s in range(seeds):
                cmd = [exe, "chi2", "--samples", str(n), "--seed", str(s), "--json", "--no-plots", "--out", out]
                t = time.time()
                p = subprocess.run(cmd, env=env, capture_output=True, text=True)
                # Exit code 0 is a passing gate, another one a failing gate; both print the run.
                if not p.stdout.strip().startswith("{"):
                    raise SystemExit(f"{' '.join(cmd)} failed ({p.returncode}):\n{p.stderr}")
                d = json.loads(p.stdout)
                meta = dict(alpha=d["alpha"], alpha_per_test=d["alpha_per_test"], tests=d["tests"])
                for c in d["cases"]:
                    records.append(dict(tool="mcverify", id=c["id"], name=c["name"],
                                        kind="bug" if c["planted"] else "control", samples_requested=n,
                                        samples=c["samples"], seed=s, accepted=c["accepted"],
                                        p_value=c["p_value"], reason=c["reason"],
                                        classes=mcverify_class(c["reason"], c["accepted"])))
                log(f"mcverify N={n} seed={s}: {time.time() - t:.1f} s, gate passed={d['passed']}")
    finally:
        shutil.rmtree(out, ignore_errors=True)
    meta.update(exe=os.path.relpath(exe), threads=threads, seconds=round(time.time() - t0, 1),
                command="mcverify chi2 --samples N --seed S --json --no-plots --out TMP")
    return records, meta


# --------------------------------------------------------------------------------------------
# Summary
# --------------------------------------------------------------------------------------------


def fmt_n(n):
    e = int(math.floor(math.log10(n) + 1e-9))
    m = n / 10 ** e
    return f"1e{e}" if m == 1 else f"{m:g}e{e}"


def summarize(res, cases):
    samples, seeds = res["meta"]["samples"], res["meta"]["seeds"]
    mc = [r for r in res.get("mcverify", {}).get("records", [])]
    for r in mc:  # the classes follow from the reason: reclassify with this version's labels
        r["classes"] = mcverify_class(r["reason"], r["accepted"])
    mt = [r for r in res.get("mitsuba", {}).get("records", [])]
    mcm, mtm = res.get("mcverify", {}).get("meta", {}), res.get("mitsuba", {}).get("meta", {})

    def tally(recs, cid, n, key="samples"):
        rs = [r for r in recs if r["id"] == cid and r[key] == n]
        return sum(not r["accepted"] for r in rs), len(rs), rs

    def classes(rs):
        seen = {}
        for r in rs:
            if not r["accepted"]:
                for c in r["classes"] or ["(none)"]:
                    seen[c] = seen.get(c, 0) + 1
        return ", ".join(f"{c} {k}" if len(seen) > 1 else c for c, k in sorted(seen.items(), key=lambda t: -t[1])) or "-"

    L = []
    L.append("# Side by side with Mitsuba 3: planted bugs and controls")
    L.append("")
    L.append("Produced by `scripts/side_by_side_mitsuba.py` (a committed, script-produced table: `mcverify report` "
             "does not regenerate it). Command:")
    L.append("")
    L.append("```text")
    L.append(res["meta"]["command"])
    L.append("```")
    L.append("")
    L.append(f"(defaults: `--seeds 10 --samples 1000000,10000000 --variant llvm_ad_rgb --threads 2`; run with "
             "`nice -n 10` and a Python with Mitsuba 3 and numpy.)")
    L.append("")
    L.append(f"Date (start of the run): {res['meta']['date']}. Seeds per cell: {seeds} (0..{seeds - 1} on each side); sample counts: "
             + ", ".join(fmt_n(n) for n in samples) + ".")
    if mtm:
        L.append(f"Mitsuba {mtm.get('mitsuba')} (drjit {mtm.get('drjit')}), variant `{mtm.get('variant')}` "
                 f"(float32), {mtm.get('threads')} threads; its side took {mtm.get('seconds')} s.")
    if mcm:
        L.append(f"mcverify: `{mcm.get('command')}` (the whole gate per seed and N: {mcm.get('tests')} corrected tests), "
                 f"{mcm.get('threads')} threads; its side took {mcm.get('seconds')} s.")
    L.append("")
    L.append("**Significance levels.** Mitsuba: `ChiSquareTest.run()` at its defaults, level 0.01 per test "
             "(`test_count = 1`, no correction), res = 101, ires = 4 (trapezoid cell integrals), verdict `run()`; "
             f"seed = Mitsuba's `seed` argument (its PCG32 streams are keyed by `sample_tea_32(index, seed)`). "
             f"mcverify: the gate's level, {mcm.get('alpha', 0.01)} family-wise, Sidak-corrected to "
             f"{mcm.get('alpha_per_test', float('nan')):.3e} per test, with its pre-checks (pdf integral, pointwise "
             "Jacobian, inverse round trip, finiteness, unit length) ahead of the statistic. "
             "So Mitsuba tests each case at a level 125x looser than mcverify's: more power per test, "
             "and about 1 % false alarms per correct case.")
    L.append("")
    L.append("**How the two sides run.** mcverify runs the real registered Rust cases through its CLI; the subtle "
             "bugs are tested at the larger of N and their declared gate N (the `mcverify N` columns give the N "
             "actually used where it differs). Mitsuba runs numpy ports of the same sample and pdf functions "
             "(float64 inside, float32 at Mitsuba's interface) on `PlanarDomain` ([-1,1]^2 for disk and triangle "
             "cases, [0,1]^2 for the bilinear and 2D table cases), `SphericalDomain` or `LineDomain([0, 1])`. "
             "A detection is a rejection (`accepted == false` / `run() == False`).")
    L.append("")
    hdr = "| bug | " + " | ".join(f"Mitsuba {fmt_n(n)}" for n in samples) + " | Mitsuba reason | " + \
        " | ".join(f"mcverify {fmt_n(n)}" for n in samples) + " | mcverify reason |"
    L.append("## Planted bugs: detections out of seeds")
    L.append("")
    L.append(hdr)
    L.append("|" + "---|" * (2 * len(samples) + 3))
    det = {("mitsuba", n): 0 for n in samples}
    det.update({("mcverify", n): 0 for n in samples})
    ported = [c for c in cases if c["kind"] == "bug"]
    bug_ids = [c["id"] for c in ported]
    twin_of = {c["id"]: c["twin"] for c in ported}
    explained = {n: 0 for n in samples}
    for cid in bug_ids:
        cells, mrs, crs = [], [], []
        for n in samples:
            k, m, rs = tally(mt, cid, n)
            mrs += rs
            # The twin control rejected at half the seeds or more: Mitsuba's rejection of the bug
            # is then no evidence of the bug (its test rejects the correct warp as well).
            tk, tm, _ = tally(mt, twin_of[cid], n)
            dagger = " &dagger;" if tm and 2 * tk >= tm else ""
            cells.append((f"{k}/{m}" if m else "n/a") + dagger)
            det[("mitsuba", n)] += (k == m and m > 0)
            explained[n] += (k == m and m > 0 and bool(dagger))
        row = f"| `{cid}` | " + " | ".join(cells) + f" | {classes(mrs)} | "
        cells = []
        for n in samples:
            k, m, rs = tally(mc, cid, n, "samples_requested")
            crs += rs
            used = sorted({r["samples"] for r in rs})
            extra = f" (at {fmt_n(used[0])})" if used and used != [n] else ""
            cells.append((f"{k}/{m}" if m else "n/a") + extra)
            det[("mcverify", n)] += (k == m and m > 0)
        row += " | ".join(cells) + f" | {classes(crs)} |"
        L.append(row)
    L.append("")
    L.append("&dagger;: Mitsuba also rejects this bug's correct twin (its control below) at half the seeds or "
             "more at this N, so its rejection of the bug is no evidence of the bug.")
    L.append("")
    L.append(f"**Bugs detected at every seed**, out of {len(bug_ids)} planted bugs (all ported): " + "; ".join(
        f"Mitsuba {fmt_n(n)}: {det[('mitsuba', n)]} ({explained[n]} of them &dagger;)" for n in samples) + "; " + "; ".join(
        f"mcverify {fmt_n(n)}: {det[('mcverify', n)]}" for n in samples) + ".")
    notes = [c for c in cases if c.get("note")]
    if notes:
        L.append("")
        for c in notes:
            L.append(f"- `{c['id']}`: {c['note']}.")
    L.append("")
    L.append("## Controls: false alarms out of seeds")
    L.append("")
    L.append("Mitsuba: the correct twins of the bugs (ported like the bugs, at the bugs' parameters). "
             "mcverify: every correct case of its registered suite.")
    L.append("")
    L.append("| Mitsuba control | " + " | ".join(fmt_n(n) for n in samples) + " | reason |")
    L.append("|---|" + "---|" * (len(samples) + 1))
    tot = {n: [0, 0] for n in samples}
    for c in [c for c in cases if c["kind"] == "control"]:
        cells, rs_all = [], []
        for n in samples:
            k, m, rs = tally(mt, c["id"], n)
            tot[n][0] += k
            tot[n][1] += m
            rs_all += rs
            cells.append(f"{k}/{m}")
        L.append(f"| `{c['id']}` | " + " | ".join(cells) + f" | {classes(rs_all)} |")
    L.append("| **all** | " + " | ".join(f"**{k}/{m}** ({(k / m if m else 0):.1%})" for k, m in tot.values()) + " | |")
    L.append("")
    L.append("At its level 0.01 per test Mitsuba would reject about 1 % of the runs of correct warps if its cell "
             "integrals were exact; the excess comes from its trapezoid rule (4 x 4 points per cell) on densities "
             "with sharp support edges or singularities (disk, cone and triangle rims, texel edges, the lat-long "
             "map's 1/sin theta at the poles, small supports), whose error grows against the noise as N grows.")
    L.append("")
    dg = res.get("diagnostics")
    if dg:
        L.append(f"Diagnostics (`--side diagnose`, not part of the tables), at N = {fmt_n(dg['samples'])}: "
                 "Mitsuba's own warps through the same default test:")
        L.append("")
        for o in dg["own"]:
            L.append(f"- `{o['function']}` (control `{o['control']}`): accepted at seeds {o['seeds']}: {o['accepted']}.")
        L.append("")
        L.append("The controls rejected at half the seeds or more, ported as above but with finer cell integrals "
                 "(`ires = 32`), seed 0:")
        L.append("")
        for f in dg["fine"]:
            L.append(f"- `{f['control']}`: " + ("accepted" if f["accepted"] else
                     "rejected (" + (", ".join(f["classes"]) or "-") + f", p = {f['p_value']:.3g})") + ".")
        L.append("")
    L.append("| mcverify control | " + " | ".join(fmt_n(n) for n in samples) + " | reason |")
    L.append("|---|" + "---|" * (len(samples) + 1))
    names = []
    for r in mc:
        if r["kind"] == "control" and r["name"] not in names:
            names.append(r["name"])
    tot = {n: [0, 0] for n in samples}
    for name in names:
        cells, rs_all = [], []
        for n in samples:
            rs = [r for r in mc if r["name"] == name and r["samples_requested"] == n]
            k = sum(not r["accepted"] for r in rs)
            tot[n][0] += k
            tot[n][1] += len(rs)
            rs_all += rs
            cells.append(f"{k}/{len(rs)}")
        L.append(f"| `{name}` | " + " | ".join(cells) + f" | {classes(rs_all)} |")
    L.append("| **all** | " + " | ".join(f"**{k}/{m}** ({(k / m if m else 0):.2%})" for k, m in tot.values()) + " | |")
    L.append("")
    a = mcm.get("alpha_per_test")
    if a:
        k = next(iter(tot.values()))[1]
        L.append(f"Expected false alarms per N at mcverify's per-test level: {k} x {a:.3e} = {k * a:.3f}.")
        L.append("")
    L.append("Raw per-run records (verdict, p-value, reason or Mitsuba's messages, seconds): `results.json`.")
    return "\n".join(L) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--samples", default="1000000,10000000")
    ap.add_argument("--side", choices=["both", "mcverify", "mitsuba", "summary", "diagnose"], default="both")
    ap.add_argument("--only", default=None, help="case ids separated by ';' (Mitsuba side; for trying a port)")
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--exe", default=None)
    ap.add_argument("--out", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "reports", "mitsuba-side-by-side"))
    a = ap.parse_args()
    samples = [int(float(x)) for x in a.samples.split(",")]
    cases = build_cases()
    if a.only:
        keep = set(a.only.split(";"))
        cases = [c for c in cases if c["id"] in keep]
    os.makedirs(a.out, exist_ok=True)
    path = os.path.join(a.out, "results.json")
    res = json.load(open(path)) if os.path.exists(path) and a.side != "both" else {}
    if a.side not in ("summary", "diagnose"):
        res["meta"] = dict(samples=samples, seeds=a.seeds, date=datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
                           command="python3 scripts/side_by_side_mitsuba.py " + " ".join(sys.argv[1:]))

    def log(msg):
        print(msg, flush=True)

    if a.side in ("both", "mcverify"):
        recs, meta = run_mcverify(a.exe or find_exe(), samples, a.seeds, a.threads, log)
        res["mcverify"] = dict(meta=meta, records=recs)
        json.dump(res, open(path, "w"), indent=1)
    if a.side in ("both", "mitsuba"):
        recs, meta = run_mitsuba(cases, samples, a.seeds, a.variant, a.threads, log)
        res["mitsuba"] = dict(meta=meta, records=recs)
        json.dump(res, open(path, "w"), indent=1)
    if a.side == "diagnose":
        res["diagnostics"] = run_diagnostics(cases, res, a.variant, a.threads, log)
    text = summarize(res, build_cases())
    if a.side in ("summary", "diagnose"):
        json.dump(res, open(path, "w"), indent=1)
    open(os.path.join(a.out, "summary.md"), "w").write(text)
    log(f"wrote {path} and summary.md")


if __name__ == "__main__":
    main()
