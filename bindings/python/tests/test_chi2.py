"""chi2_test: verdicts, reasons, bad callbacks, bad arguments, interrupts, the result object."""

import signal
import time

import numpy as np
import pytest

import mcverify
from mcverify import Support
from numpy_warps import (
    cosine_hemisphere,
    cosine_hemisphere_inverse,
    cosine_hemisphere_pdf,
)

N = 200_000


def disk_sample(u):
    r = np.sqrt(u[:, 0])
    phi = 2 * np.pi * u[:, 1]
    return np.stack([r * np.cos(phi), r * np.sin(phi)], axis=1)


def disk_pdf(p):
    return np.full(len(p), 1 / np.pi)


def cosine(**kw):
    args = dict(domain="sphere", support=Support.hemisphere(), inverse=cosine_hemisphere_inverse, samples=N)
    args.update(kw)
    return mcverify.chi2_test(cosine_hemisphere, cosine_hemisphere_pdf, **args)


def test_accepts_a_correct_warp():
    r = cosine()
    assert r.accepted, r.reason
    assert r.samples == N and r.dof > 100 and 0.01 <= r.p_value <= 1
    assert abs(r.pdf_integral - 1) < 1e-9
    assert r.max_inverse_error < 1e-9
    # The resolution rule's cells: 50 rows of equal probability over the hemisphere (the
    # support's box) and one empty row below it, where any sample is a stray.
    assert r.observed.shape == (51, 101) and r.observed.dtype == np.uint64
    assert r.expected.shape == (51, 101) and r.expected[0].sum() == 0
    assert int(r.observed.sum()) == N
    assert abs(r.expected.sum() - N) < 1e-3 * N


def test_plane_and_line_domains():
    r = mcverify.chi2_test(disk_sample, disk_pdf, domain="plane", support=Support.disk(), samples=N)
    assert r.accepted, r.reason
    line = mcverify.chi2_test(
        lambda u: u[:, 0] ** 0.5,  # density 2x on [0, 1]
        lambda x: 2 * x,
        domain="line",
        support=Support.intervals([[0, 1]]),
        inverse=lambda x: x * x,
        samples=N,
        resolution=32,
    )
    assert line.accepted, line.reason
    assert line.resolution == [32, 1] and line.observed.shape == (1, 32)


def test_rejects_a_wrong_pdf_with_its_reason():
    r = mcverify.chi2_test(disk_sample, lambda p: np.ones(len(p)), domain="plane", support=Support.disk(), samples=N)
    assert not r.accepted
    assert "integra" in r.reason and "3.14" in r.reason, r.reason
    # A density of the right integral but the wrong shape fails on the statistic.
    r = mcverify.chi2_test(
        disk_sample,
        lambda p: 2 * np.hypot(p[:, 0], p[:, 1]) * 3 / (2 * np.pi) * 2 / 2,
        domain="plane",
        support=Support.disk(),
        samples=N,
    )
    assert not r.accepted and r.p_value is not None and r.p_value < 1e-6, r


def test_result_object():
    r = cosine(name="my cosine", seed=3)
    d = r.to_dict()
    for k in ["name", "accepted", "p_value", "statistic", "dof", "samples", "reason", "pdf_integral",
              "resolution", "cells_used", "cells_pooled", "max_inverse_error", "unconverged_cells",
              "alpha", "domain"]:
        assert k in d, k
    assert d["name"] == "my cosine" and d["domain"] == "sphere"
    assert "accepted=True" in repr(r) and "my cosine" in repr(r)


def test_heatmap_is_the_cli_png(tmp_path):
    r = cosine()
    path = tmp_path / "h.png"
    r.write_heatmap(path)
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    # The CLI's sphere panel canvas: 4 panels of 240 x 120 with 6-pixel gaps.
    width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    assert (width, height) == (4 * 240 + 5 * 6, 120 + 12)
    bad = mcverify.chi2_test(lambda u: np.full((len(u), 3), np.nan), cosine_hemisphere_pdf, domain="sphere", samples=1000)
    with pytest.raises(ValueError, match="no heat map"):
        bad.write_heatmap(tmp_path / "none.png")


def test_same_seed_same_numbers_and_seed_changes_them():
    a, b, c = cosine(seed=5), cosine(seed=5), cosine(seed=6)
    assert (a.observed == b.observed).all() and a.statistic == b.statistic
    assert a.statistic != c.statistic
    # The name keys the stream too.
    assert cosine(seed=5, name="other").statistic != a.statistic


def test_batch_size_does_not_change_the_counts():
    a = cosine(samples=100_000)
    b = cosine(samples=100_000, batch=4096)
    assert (a.observed == b.observed).all() and a.p_value == b.p_value


def test_exception_in_a_callback_is_the_reason():
    def pdf(p):
        raise ZeroDivisionError("no density today")

    r = mcverify.chi2_test(disk_sample, pdf, domain="plane", support=Support.disk(), samples=10_000)
    assert not r.accepted
    assert r.reason == "the pdf callback raised ZeroDivisionError: no density today"

    def sample(u):
        raise RuntimeError("sampler broke")

    r = mcverify.chi2_test(sample, disk_pdf, domain="plane", samples=10_000)
    assert r.reason == "the sample callback raised RuntimeError: sampler broke"
    with pytest.raises(RuntimeError, match="sampler broke"):
        mcverify.chi2_test(sample, disk_pdf, domain="plane", samples=10_000, raise_errors=True)

    def inverse(p):
        raise KeyError("inv")

    r = cosine(inverse=inverse, samples=10_000)
    assert r.reason.startswith("the inverse callback raised KeyError"), r.reason


@pytest.mark.parametrize(
    "ret, words",
    [
        (lambda u: np.zeros((len(u), 3)), "returned shape (N, 3) for N inputs (expected (N, 2))"),
        (lambda u: np.zeros((len(u) - 1, 2)), "returned shape (M, 2) for N inputs (expected (N, 2))"),
        (lambda u: np.zeros(len(u) * 2), "returned shape (2N,) for N inputs (expected (N, 2))"),
        (lambda u: np.zeros((len(u), 2), dtype=complex), "dtype complex128"),
        (lambda u: "points", "dtype <U6"),
        (lambda u: None, "dtype object"),
    ],
)
def test_wrong_shapes_and_dtypes_are_rejections(ret, words):
    n = 4096  # the first call is for the first 4096 samples' checks
    r = mcverify.chi2_test(ret, disk_pdf, domain="plane", samples=n, batch=n)
    assert not r.accepted
    want = words.replace("2N", str(2 * n)).replace("N", str(n)).replace("M", str(n - 1))
    assert r.reason.startswith("the sample callback"), r.reason
    assert want in r.reason, r.reason


def test_wrong_pdf_shape_names_the_pdf():
    r = mcverify.chi2_test(disk_sample, lambda p: np.ones((len(p), 1)), domain="plane", samples=10_000)
    assert r.reason.startswith("the pdf callback returned shape (") and "(expected (" in r.reason, r.reason


def test_array_likes_and_float32_are_accepted():
    class Wrapped:
        def __init__(self, a):
            self.a = a

        def __array__(self, dtype=None, copy=None):
            return self.a

    r = mcverify.chi2_test(
        lambda u: Wrapped(disk_sample(u).astype(np.float32)),
        lambda p: [1 / np.pi] * len(p),
        domain="plane",
        support=Support.disk(),
        samples=N,
        precision="f32",
    )
    assert r.accepted, r.reason


def test_nan_is_a_rejection():
    def sample(u):
        p = disk_sample(u)
        p[17] = np.nan
        return p

    r = mcverify.chi2_test(sample, disk_pdf, domain="plane", support=Support.disk(), samples=10_000)
    assert not r.accepted and "NaN" in r.reason or "finite" in r.reason, r.reason
    r = mcverify.chi2_test(disk_sample, lambda p: np.full(len(p), np.nan), domain="plane", support=Support.disk(), samples=10_000)
    assert not r.accepted and "NaN" in r.reason, r.reason


def test_bad_arguments_raise_with_the_core_messages():
    f = disk_sample
    with pytest.raises(ValueError, match="domain = 'torus' is unknown; choose one of: line, plane, sphere"):
        mcverify.chi2_test(f, disk_pdf, domain="torus")
    with pytest.raises(ValueError, match=r"samples = 1099511627777 is above the limit of 2\^40 = 1099511627776"):
        mcverify.chi2_test(f, disk_pdf, samples=2**40 + 1)
    with pytest.raises(ValueError, match=r"samples = 1e\+30|samples = 10+ is above"):
        mcverify.chi2_test(f, disk_pdf, samples=10**30)
    with pytest.raises(ValueError, match="samples = -1 must be >= 0"):
        mcverify.chi2_test(f, disk_pdf, samples=-1)
    with pytest.raises(ValueError, match=r"histogram resolution 0 x 5 is invalid: each side must be in 1..=4096"):
        mcverify.chi2_test(f, disk_pdf, resolution=(0, 5))
    with pytest.raises(ValueError, match=r"histogram resolution 5000 x 5000 is invalid"):
        mcverify.chi2_test(f, disk_pdf, resolution=5000)
    with pytest.raises(ValueError, match=r"alpha = 2 must lie in \[0, 1\]"):
        mcverify.chi2_test(f, disk_pdf, alpha=2)
    with pytest.raises(ValueError, match="precision = 'f16' is unknown"):
        mcverify.chi2_test(f, disk_pdf, precision="f16")
    with pytest.raises(ValueError, match="the support sphere does not fit a plane domain"):
        mcverify.chi2_test(f, disk_pdf, support=Support.hemisphere(), samples=1000)
    with pytest.raises(ValueError, match="bounds do not apply on the sphere"):
        mcverify.chi2_test(cosine_hemisphere, cosine_hemisphere_pdf, domain="sphere", bounds=((0, 0), (1, 1)))
    with pytest.raises(ValueError, match="is empty or not finite"):
        mcverify.chi2_test(f, disk_pdf, bounds=((1, 1), (0, 0)), samples=1000)
    with pytest.raises(TypeError, match="sample must be callable, not int"):
        mcverify.chi2_test(3, disk_pdf)
    with pytest.raises(TypeError, match="samples must be an integer, not float"):
        mcverify.chi2_test(f, disk_pdf, samples=1e6)
    with pytest.raises(ValueError, match="batch = 0"):
        mcverify.chi2_test(f, disk_pdf, batch=0)


def test_keyboard_interrupt_raised_by_a_callback_stops_the_test():
    calls = []

    def sample(u):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return disk_sample(u)

    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        mcverify.chi2_test(sample, disk_pdf, domain="plane", samples=10**9, batch=2**14)
    assert time.perf_counter() - t0 < 2.0
    assert len(calls) < 10


def test_ctrl_c_during_a_long_test_stops_it_within_a_second():
    calls = []

    def sample(u):
        calls.append(time.perf_counter())
        if len(calls) == 3:
            signal.raise_signal(signal.SIGINT)  # what Ctrl-C does; the callback itself goes on
        return disk_sample(u)

    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        mcverify.chi2_test(sample, disk_pdf, domain="plane", samples=10**9, batch=2**14)
    assert time.perf_counter() - calls[2] < 1.0
    assert time.perf_counter() - t0 < 3.0
    # The module still works afterwards.
    assert mcverify.chi2_test(disk_sample, disk_pdf, support=Support.disk(), samples=10_000).accepted


def test_stream_form_rejection_sampler():
    calls = []

    def sample(rng, n):
        calls.append(n)
        out = np.empty((0, 2))
        while len(out) < n:
            p = 2 * rng.random((2 * n, 2)) - 1
            out = np.concatenate([out, p[(p * p).sum(axis=1) < 1]])
        return out[:n]

    r = mcverify.chi2_test(sample, disk_pdf, domain="plane", support=Support.disk(), samples=300_000, stream=True)
    assert r.accepted, r.reason
    assert max(calls) == mcverify._mcverify.CHUNK
    again = mcverify.chi2_test(sample, disk_pdf, domain="plane", support=Support.disk(), samples=300_000, stream=True)
    assert again.statistic == r.statistic


def test_stream_generator_is_the_rust_pcg64_stream():
    states = mcverify._mcverify.chunk_states(0, "python warp", 3)
    seen = []

    def sample(rng, n):
        seen.append(rng.bit_generator.random_raw(8).tolist())
        return np.zeros((n, 2))

    mcverify.chi2_test(sample, disk_pdf, domain="plane", samples=3 * 65536, stream=True)
    for s in states:
        rust = mcverify._mcverify.pcg64_first(s, 8)
        bg = np.random.PCG64()
        bg.state = {"bit_generator": "PCG64", "state": {"state": s, "inc": 0}, "has_uint32": 0, "uinteger": 0}
        assert bg.random_raw(8).tolist() == rust
        assert rust in seen
    # rng.random() is the Rust crate's u64_to_unit: top 53 bits times 2^-53.
    bg = np.random.PCG64()
    bg.state = {"bit_generator": "PCG64", "state": {"state": states[0], "inc": 0}, "has_uint32": 0, "uinteger": 0}
    raw = mcverify._mcverify.pcg64_first(states[0], 4)
    assert np.random.Generator(bg).random(4).tolist() == [(x >> 11) * 2.0**-53 for x in raw]


def test_expected_counts_are_cached_per_pdf_and_support():
    mcverify.clear_cache()

    def pdf(w):
        pdf.calls += 1
        return cosine_hemisphere_pdf(w)

    pdf.calls = 0
    kw = dict(domain="sphere", support=Support.hemisphere(), samples=50_000)
    a = mcverify.chi2_test(cosine_hemisphere, pdf, seed=1, **kw)
    first = pdf.calls
    b = mcverify.chi2_test(cosine_hemisphere, pdf, seed=2, **kw)
    assert pdf.calls - first < first  # only the first samples' checks, no cubature rounds
    assert (a.expected == b.expected).all()
    assert mcverify._mcverify.cache_size() == 1
    mcverify.chi2_test(cosine_hemisphere, pdf, seed=2, cache=False, **kw)
    assert mcverify._mcverify.cache_size() == 1
    mcverify.clear_cache()
    assert mcverify._mcverify.cache_size() == 0
