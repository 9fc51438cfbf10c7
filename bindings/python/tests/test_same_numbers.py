"""Same streams, same numbers: a numpy port of the Rust cosine_hemisphere warp, tested from Python
at seed 0 and N = 10^6 on the hemisphere support, bins into the counts the Rust warp gets when
tested in Rust."""

import numpy as np

import mcverify
from numpy_warps import (
    cosine_hemisphere,
    cosine_hemisphere_inplace,
    cosine_hemisphere_inverse,
    cosine_hemisphere_libm,
    cosine_hemisphere_pdf,
    cosine_hemisphere_polar,
    cosine_hemisphere_polar_inverse,
)

N = 10**6


def python_test(sample, inverse=cosine_hemisphere_inverse, name="cosine_hemisphere"):
    # The Rust case's name keys the stream: the same name and seed give the same uniforms.
    return mcverify.chi2_test(
        sample,
        cosine_hemisphere_pdf,
        domain="sphere",
        support=mcverify.Support.hemisphere(),
        inverse=inverse,
        samples=N,
        seed=0,
        name=name,
    )


def test_exact_port_gives_the_rust_counts():
    rust = mcverify._mcverify.rust_warp_test("cosine_hemisphere", N, 0)
    rust = mcverify.Chi2Result(rust)
    py = python_test(cosine_hemisphere)
    assert py.accepted and rust.accepted
    assert (py.observed == rust.observed).all()
    # Identical counts and identical expected counts (the pdf is the same function of the
    # same points): the same statistic and p-value to the bit.
    assert (py.expected == rust.expected).all()
    assert py.statistic == rust.statistic and py.p_value == rust.p_value and py.dof == rust.dof


def test_libm_port_differs_in_few_counts_if_any():
    rust = mcverify.Chi2Result(mcverify._mcverify.rust_warp_test("cosine_hemisphere", N, 0))
    py = python_test(cosine_hemisphere_libm)
    diff = np.abs(py.observed.astype(np.int64) - rust.observed.astype(np.int64))
    # numpy's sin/cos may differ from the Rust kernel by an ulp: only samples within ~1e-16 of
    # a cell edge can change cell. Say how many did.
    print(f"cells whose count differs: {int((diff > 0).sum())}, samples moved: {int(diff.sum()) // 2}")
    assert diff.sum() <= 10
    assert abs(py.statistic - rust.statistic) < 1e-3 * rust.statistic + 1


def test_inplace_port_is_the_libm_port():
    # The benchmark's warp (in-place operators, out=) computes what the plain numpy port does,
    # bit for bit, hence the same test.
    u = np.random.default_rng(5).random((100_000, 2))
    u[:4] = [[0.5, 0.5], [0.0, 0.0], [0.5, 0.25], [0.75, 0.5]]  # centre, corner, both axes
    assert np.array_equal(cosine_hemisphere_inplace(u), cosine_hemisphere_libm(u))


def test_polar_port_gives_the_rust_inversion_counts():
    # The crate's other cosine-weighted warp (z = sqrt(1 - u1), phi = 2 pi u2), ported with
    # numpy's sin and cos: again only samples within an ulp of a cell edge may move.
    name = "cosine_hemisphere_inversion"
    rust = mcverify.Chi2Result(mcverify._mcverify.rust_warp_test(name, N, 0))
    py = python_test(cosine_hemisphere_polar, cosine_hemisphere_polar_inverse, name)
    assert py.accepted and rust.accepted, (py.reason, rust.reason)
    diff = np.abs(py.observed.astype(np.int64) - rust.observed.astype(np.int64))
    print(f"cells whose count differs: {int((diff > 0).sum())}, samples moved: {int(diff.sum()) // 2}")
    assert diff.sum() <= 10
    assert abs(py.statistic - rust.statistic) < 1e-3 * rust.statistic + 1
