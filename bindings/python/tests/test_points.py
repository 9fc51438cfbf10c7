"""Point sets of the Rust samplers, and discrepancies equal to SciPy's."""

import numpy as np
import pytest
from scipy.stats import qmc

import mcverify


@pytest.mark.parametrize("sampler, randomize", [("independent", None), ("stratified", None), ("lhs", None),
                                                ("cmj", None), ("halton", "owen"), ("sobol", "owen"), ("sobol", "none")])
def test_points_shape_range_and_determinism(sampler, randomize):
    p = mcverify.points(sampler, 256, 2, seed=7, randomize=randomize)
    assert p.shape == (256, 2) and p.dtype == np.float64
    assert (p >= 0).all() and (p < 1).all()
    assert (p == mcverify.points(sampler, 256, 2, seed=7, randomize=randomize)).all()


def test_unrandomised_sobol_is_scipys_first_points():
    p = mcverify.points("sobol", 8, 2, randomize="none")
    s = qmc.Sobol(d=2, scramble=False).random(8)
    # The same points (SciPy enumerates them in Gray-code order).
    assert sorted(map(tuple, p)) == sorted(map(tuple, s))


def test_bad_sampler_arguments():
    with pytest.raises(ValueError, match="unknown sampler 'nope'; known samplers"):
        mcverify.points("nope", 16, 2)
    with pytest.raises(ValueError, match="unknown randomisation 'x' for sampler 'sobol'"):
        mcverify.points("sobol", 16, 2, randomize="x")
    with pytest.raises(ValueError, match="n = 0"):
        mcverify.points("independent", 0, 2)
    with pytest.raises(ValueError, match="n = -1 must be >= 0"):
        mcverify.points("independent", -1, 2)


@pytest.mark.parametrize("method", ["CD", "WD", "MD", "L2-star"])
@pytest.mark.parametrize("dims", [1, 2, 5])
def test_discrepancy_equals_scipy(method, dims):
    for sampler in ["independent", "sobol", "halton"]:
        x = mcverify.points(sampler, 32, dims, seed=3)
        ours = mcverify.discrepancy(x, method=method)
        theirs = qmc.discrepancy(x, method=method)
        assert abs(ours - theirs) <= 1e-10 * abs(theirs), (sampler, ours, theirs)
        # Larger good sets: the value is a 1e-6 difference of O(1) terms, so SciPy's own
        # (uncompensated) rounding is ~1e-12 absolute; agreement is to that.
        x = mcverify.points(sampler, 512, dims, seed=3)
        assert abs(mcverify.discrepancy(x, method=method) - qmc.discrepancy(x, method=method)) <= 1e-11


def test_discrepancy_is_the_more_accurate_where_they_differ():
    # Centred discrepancy of 512 Sobol points in 2D, in 80-bit long double as the reference.
    x = mcverify.points("sobol", 512, 2, seed=3)
    X = x.astype(np.longdouble)
    n = len(X)
    a = np.abs(X - np.longdouble(0.5))
    single = np.prod(1 + a / 2 - a * a / 2, axis=1).sum()
    g = np.ones((n, n), dtype=np.longdouble)
    for k in range(2):
        g *= 1 + a[:, None, k] / 2 + a[None, :, k] / 2 - np.abs(X[:, None, k] - X[None, :, k]) / 2
    ref = (np.longdouble(13) / 12) ** 2 - 2 / np.longdouble(n) * single + g.sum() / np.longdouble(n) ** 2
    ours = abs(mcverify.discrepancy(x, "CD") - ref) / ref
    theirs = abs(qmc.discrepancy(x, method="CD") - ref) / ref
    assert ours < 1e-10 and ours <= theirs


def test_discrepancy_bad_input():
    with pytest.raises(ValueError, match="unknown; choose one of: CD, WD, MD, L2-star"):
        mcverify.discrepancy(np.zeros((4, 2)), method="XD")
    with pytest.raises(ValueError, match="unit hypercube"):
        mcverify.discrepancy(np.full((4, 2), 2.0))
    with pytest.raises(ValueError, match="2-D"):
        mcverify.discrepancy(np.zeros(4))
