"""Precision: a float32 port is accepted with precision="f32", the same code with a pdf 1% off is
rejected, and precision="f64" rejects the correct f32 code on the inverse round trip."""

import numpy as np

import mcverify
from numpy_warps import (
    cosine_hemisphere_f32,
    cosine_hemisphere_inverse_f32,
    cosine_hemisphere_pdf_f32,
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


def test_f64_precision_rejects_correct_f32_code_on_the_inverse():
    # An f32 round trip misses by ~1e-7 typically and far more near the pole, above the f64
    # inverse tolerance of 1e-6; f32 directions are unit to ~1e-7, inside the f64 unit
    # tolerance of 1e-6, so it is the inverse that fails.
    r = mcverify.chi2_test(cosine_hemisphere_f32, cosine_hemisphere_pdf_f32,
                           inverse=cosine_hemisphere_inverse_f32, precision="f64", **KW)
    assert not r.accepted
    assert "inverse" in r.reason, r.reason
    # Without an inverse the f64 test accepts the same code: the f32 density and directions are
    # within the f64 tolerances.
    r = mcverify.chi2_test(cosine_hemisphere_f32, cosine_hemisphere_pdf_f32, precision="f64", **KW)
    assert r.accepted, r.reason
