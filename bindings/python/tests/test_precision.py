"""Precision: a float32 port is accepted with precision="f32", the same code with a pdf 1% off is
rejected, and precision="f64" rejects the correct f32 code (its density's rounding noise defeats the
f64 cubature tolerance; the reason says to pass precision="f32")."""

import numpy as np

import mcverify
from numpy_warps import (
    cosine_hemisphere_f32,
    cosine_hemisphere_inverse_f32,
    cosine_hemisphere_pdf_f32,
    cosine_hemisphere_polar_f32,
    cosine_hemisphere_polar_inverse_f32,
)

KW = dict(domain="sphere", support=mcverify.Support.hemisphere(), samples=10**6, seed=0, cache=False)


def test_correct_f32_code_is_accepted_with_f32_precision():
    r = mcverify.chi2_test(cosine_hemisphere_f32, cosine_hemisphere_pdf_f32,
                           inverse=cosine_hemisphere_inverse_f32, precision="f32", **KW)
    assert r.accepted, r.reason
    assert 1e-7 < r.max_inverse_error < 1e-3


def test_f32_code_with_a_pdf_one_percent_off_is_rejected():
    r = mcverify.chi2_test(cosine_hemisphere_f32, lambda w: cosine_hemisphere_pdf_f32(w) * np.float32(1.01),
                           inverse=cosine_hemisphere_inverse_f32, precision="f32", **KW)
    assert not r.accepted
    assert "integra" in r.reason, r.reason


def test_f64_precision_rejects_correct_f32_code():
    # Under f64 tolerances the f32 density's rounding noise (~1e-7 relative) keeps the cubature's
    # two rules from agreeing to 1e-10, so the cell integrals refine level after level; the pdf
    # budget stops that and the reason points at precision="f32". (The f32 inverse, off by
    # ~1e-7 and more near the pole, would fail the f64 round-trip tolerance of 1e-6 as well.)
    r = mcverify.chi2_test(cosine_hemisphere_f32, cosine_hemisphere_pdf_f32,
                           inverse=cosine_hemisphere_inverse_f32, precision="f64", **KW)
    assert not r.accepted
    assert "cell integrals would need more than" in r.reason and 'precision="f32"' in r.reason, r.reason


def test_polar_f32_code_is_accepted_and_a_uniform_pdf_claim_rejected():
    # The benchmark's fastest numpy warp: accepted at precision="f32". Claimed with the uniform
    # hemisphere's density 1 / (2 pi), whose integral is right too, only the histogram can tell.
    r = mcverify.chi2_test(cosine_hemisphere_polar_f32, cosine_hemisphere_pdf_f32,
                           inverse=cosine_hemisphere_polar_inverse_f32, precision="f32", **KW)
    assert r.accepted, r.reason
    uniform = lambda w: np.full(len(w), 1 / (2 * np.pi), dtype=np.float32)  # noqa: E731
    r = mcverify.chi2_test(cosine_hemisphere_polar_f32, uniform, precision="f32", **KW)
    assert not r.accepted
    assert r.p_value < 1e-12 and abs(r.pdf_integral - 1) < 1e-5, (r.reason, r.p_value)
