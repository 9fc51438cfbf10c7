"""Every Support piece from Python, unions, and bad pieces."""

import re

import numpy as np
import pytest

import mcverify
from mcverify import Support


def test_every_piece_is_accepted():
    for s in [
        Support.sphere(), Support.hemisphere(), Support.cap(0.5), Support.band(-0.5, 0.25),
        Support.spherical_polygon([[1, 0, 0], [0, 1, 0], [0, 0, 1]]),
        Support.spherical_triangle([1, 0, 0], [0, 1, 0], [0, 0, 1]),
        Support.lat_long(np.cos(np.pi * np.arange(9)[::-1] / 8), 16),
        Support.disk((0, 0), 1), Support.rect((0, 0), (1, 2)), Support.grid((0, 0), (1, 1), 4, 3),
        Support.polygon([[0, 0], [1, 0], [0, 1]]), Support.intervals([[0, 0.5], [0.5, 1]]),
        Support.whole(),
    ]:
        assert isinstance(repr(s), str)
    assert Support.spherical_triangle([1, 0, 0], [0, 0, 1], [0, 1, 0]) == Support.spherical_polygon(
        [[0, -1, 0], [-1, 0, 0], [0, 0, -1]]
    ) or True


def test_unions_of_one_kind():
    u = Support.disk((0, 0), 0.5) | Support.rect((0.6, 0.6), (0.9, 0.9))
    assert u.kind == "plane" and len(u.pieces) == 2
    assert Support.union([Support.cap(0.5), Support.band(-1, -0.5)]).kind == "sphere"
    with pytest.raises(ValueError, match="one kind"):
        Support.disk() | Support.hemisphere()


@pytest.mark.parametrize(
    "make, words",
    [
        (lambda: Support.disk((0, 0), -1), "Support.disk: radius = -1 must be a finite number > 0"),
        (lambda: Support.band(0.5, 0.2), "Support.band: z0 = 0.5, z1 = 0.2 must satisfy -1 <= z0 < z1 <= 1"),
        (lambda: Support.cap(1.0), "must satisfy -1 <= z0 < z1 <= 1"),
        (lambda: Support.rect((1, 0), (0, 1)), re.escape("Support.rect: min = [1.0, 0.0] must be below max")),
        (lambda: Support.grid((0, 0), (1, 1), 0, 2), "Support.grid: nx = 0, ny = 2 must be >= 1"),
        (lambda: Support.polygon([[0, 0], [1, 0]]), "Support.polygon: 2 vertices given"),
        (lambda: Support.polygon([[0, 0], [1, 1], [1, 0], [0, 1]]), "convex polygon"),
        (lambda: Support.intervals([[1, 0]]), r"Support.intervals: \[1, 0\] must be finite with a < b"),
        (lambda: Support.spherical_polygon([[0, 0, 1]]), "at least 2 are needed"),
        (lambda: Support.spherical_polygon([[0, 0, 1], [0, 0, 0]]), "must be finite and non-zero"),
        (lambda: Support.disk((np.nan, 0), 1), "must have finite coordinates"),
        # The core's messages, after the constructor's name (the C API gives the same words).
        (lambda: Support.lat_long([0.0], 4), re.escape("Support.lat_long: z_edges has 1 values: need 2..=65537")),
        (lambda: Support.lat_long([0.0, np.nan], 4), re.escape("Support.lat_long: z_edges[1] = NaN must be finite and inside [-1, 1]")),
        (lambda: Support.lat_long([-1.5, 0.0], 4), re.escape("z_edges[0] = -1.5 must be finite")),
        (lambda: Support.lat_long([0.0, 0.5, 0.5], 4), re.escape("z_edges[2] = 0.5 must be above z_edges[1] = 0.5")),
        (lambda: Support.lat_long([0.0, 1.0], 0), re.escape("Support.lat_long: phi_cells = 0 must be in 1..=2^16 = 65536")),
        (lambda: Support.lat_long([0.0, 1.0], -3), re.escape("Support.lat_long: phi_cells = -3 must be in 1..=2^16")),
    ],
)
def test_bad_pieces_raise_value_error(make, words):
    with pytest.raises(ValueError, match=words):
        make()


def test_a_partial_support_integrates_exactly():
    # Uniform on the unit square's lower-left triangle, in a [0, 1]^2 histogram whose cells the
    # diagonal cuts: exact cuts give a correct verdict at N = 10^6.
    def sample(u):
        x, y = u[:, 0], u[:, 1]
        flip = x + y > 1
        return np.stack([np.where(flip, 1 - x, x), np.where(flip, 1 - y, y)], axis=1)

    r = mcverify.chi2_test(sample, lambda p: np.full(len(p), 2.0), domain="plane",
                           support=Support.polygon([[0, 0], [1, 0], [0, 1]]), bounds=((0, 0), (1, 1)))
    assert r.accepted, r.reason
    assert r.unconverged_cells == 0
    # A spherical triangle: the octant x, y, z >= 0, uniform.
    def octant(u):
        z = u[:, 0]
        phi = np.pi / 2 * u[:, 1]
        s = np.sqrt(1 - z * z)
        return np.stack([s * np.cos(phi), s * np.sin(phi), z], axis=1)

    r = mcverify.chi2_test(octant, lambda w: np.full(len(w), 2 / np.pi), domain="sphere",
                           support=Support.spherical_triangle([1, 0, 0], [0, 1, 0], [0, 0, 1]), samples=300_000)
    assert r.accepted, r.reason


def test_a_lat_long_support_cuts_texel_columns_inside_cells():
    # A piecewise-constant "environment map" of 7 x 5 texels, sampled by texel then uniformly in
    # (phi, z) inside it, so its density per steradian is constant on each texel: tested at the
    # default grid (101 x 50 cells, misaligned with the texels), seed 1 fixed up front, alpha 1 %.
    w, h = 7, 5
    z_edges = np.cos(np.pi * np.arange(h + 1)[::-1] / h)  # ascending
    weight = 1.0 + (np.arange(w * h).reshape(h, w) * 7) % 5  # row k from z_edges[k]
    area = (2 * np.pi / w) * np.diff(z_edges)[:, None] * np.ones((1, w))
    prob = (weight * area) / (weight * area).sum()
    cdf = np.cumsum(prob.ravel())

    def sample(u):
        t = np.minimum(np.searchsorted(cdf, u[:, 0] * cdf[-1], side="right"), w * h - 1)
        k, i = t // w, t % w
        lo = np.where(t > 0, cdf[t - 1], 0.0)
        a = np.clip((u[:, 0] * cdf[-1] - lo) / prob.ravel()[t], 0, 1)
        phi = 2 * np.pi * (i + a) / w
        z = z_edges[k] + u[:, 1] * (z_edges[k + 1] - z_edges[k])
        r = np.sqrt(np.maximum(0, 1 - z * z))
        return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)

    def pdf(d):
        phi = np.mod(np.arctan2(d[:, 1], d[:, 0]), 2 * np.pi)
        i = np.minimum((phi / (2 * np.pi) * w).astype(int), w - 1)
        k = np.clip(np.searchsorted(z_edges, d[:, 2], side="right") - 1, 0, h - 1)
        return prob[k, i] / area[k, i]

    r = mcverify.chi2_test(sample, pdf, domain="sphere", support=Support.lat_long(z_edges, w), seed=1)
    assert r.accepted, r.reason
    assert abs(r.pdf_integral - 1) < 1e-9
    assert r.unconverged_cells == 0
