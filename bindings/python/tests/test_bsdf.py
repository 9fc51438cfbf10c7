"""The BSDF adapter from Python (mcverify.bsdf_test): a numpy Lambertian gets the numbers the
Rust lambertian gets at the same seed and sizes; a numpy GGX conductor is accepted; planted
bugs written in numpy are rejected by the check their defect implies; a raising callback, wrong
shapes and NaN directions are reasons or ValueErrors, never crashes. Seeds and sizes were fixed
before the first run; each accepted model is a test at family-wise false-alarm rate 1 %."""

import pathlib
import runpy

import numpy as np
import pytest

import mcverify
from numpy_warps import cosine_hemisphere

ROOT = pathlib.Path(__file__).resolve().parents[1]
SIZES = dict(samples=100_000, checks=20_000)


def up(w):
    return w[:, 2] > 0


# --- a Lambertian, ported bit for bit from the Rust model -------------------------------------


def lambert(albedo=1.0):
    def sample(wi, u):
        wo = cosine_hemisphere(u[:, 1:])
        valid = up(wi) & up(wo)
        return wo, wo[:, 2] * (1 / np.pi), np.full(len(wo), albedo), valid

    def eval(wi, wo):
        return np.where(up(wi) & up(wo), albedo * (1 / np.pi), 0.0)

    def pdf(wi, wo):
        return np.where(up(wi) & up(wo), wo[:, 2] * (1 / np.pi), 0.0)

    return sample, eval, pdf


def test_shipped_models_are_listed():
    names = [m["name"] for m in mcverify.bsdfs()]
    assert "lambertian(albedo=1)" in names
    assert any(m["planted"] and m["check"] == "weight" for m in mcverify.bsdfs())


def test_numpy_lambertian_gets_the_rust_numbers():
    py = mcverify.bsdf_test(*lambert(), lossless=True, name="lambertian(albedo=1)", seed=3, **SIZES)
    rust = mcverify.rust_bsdf_test("lambertian(albedo=1)", seed=3, **SIZES)
    assert py.accepted and rust.accepted, (py.reason, rust.reason)
    assert len(py.incident) == len(rust.incident) == 3
    for a, b in zip(py.incident, rust.incident):
        assert (a.observed == b.observed).all()
        assert a.statistic == b.statistic and a.p_value == b.p_value
        assert a.albedo == b.albedo and a.mean_weight == b.mean_weight
        assert a.pdf_integral == b.pdf_integral and a.returned_fraction == b.returned_fraction
    strip = lambda d: {k: v for k, v in d.items() if k != "incident"}
    assert strip(py.to_dict()) == strip(rust.to_dict())


# --- a GGX conductor (visible normals, Heitz 2018), F = 1 -------------------------------------


def ggx(ax, ay, frame_bug=False):
    def lam(w):
        return 0.5 * (-1 + np.sqrt(1 + ((ax * w[:, 0]) ** 2 + (ay * w[:, 1]) ** 2) / w[:, 2] ** 2))

    def d(h, ax=ax, ay=ay):
        t = (h[:, 0] / ax) ** 2 + (h[:, 1] / ay) ** 2 + h[:, 2] ** 2
        return np.where(h[:, 2] > 0, 1 / (np.pi * ax * ay * t * t), 0.0)

    def lam_of(w, ax, ay):
        return 0.5 * (-1 + np.sqrt(1 + ((ax * w[:, 0]) ** 2 + (ay * w[:, 1]) ** 2) / w[:, 2] ** 2))

    def pdf_of(wi, h, ax=ax, ay=ay):
        return d(h, ax, ay) / (1 + lam_of(wi, ax, ay)) / (4 * wi[:, 2])

    def sample(wi, u):
        vh = np.stack([ax * wi[:, 0], ay * wi[:, 1], wi[:, 2]], axis=1)
        vh /= np.linalg.norm(vh, axis=1, keepdims=True)
        lensq = vh[:, 0] ** 2 + vh[:, 1] ** 2
        safe = np.where(lensq > 0, np.sqrt(np.where(lensq > 0, lensq, 1)), 1)
        t1 = np.where((lensq > 0)[:, None], np.stack([-vh[:, 1], vh[:, 0], 0 * vh[:, 0]], axis=1) / safe[:, None], [1.0, 0, 0])
        t2 = np.cross(vh, t1)
        r, phi = np.sqrt(u[:, 1]), 2 * np.pi * u[:, 2]
        p1, p2 = r * np.cos(phi), r * np.sin(phi)
        s = 0.5 * (1 + vh[:, 2])
        p2 = (1 - s) * np.sqrt(np.maximum(1 - p1 * p1, 0)) + s * p2
        nh = p1[:, None] * t1 + p2[:, None] * t2 + np.sqrt(np.maximum(1 - p1 * p1 - p2 * p2, 0))[:, None] * vh
        h = np.stack([ax * nh[:, 0], ay * nh[:, 1], np.maximum(nh[:, 2], 0)], axis=1)
        h /= np.linalg.norm(h, axis=1, keepdims=True)
        wo = 2 * np.sum(wi * h, axis=1, keepdims=True) * h - wi
        valid = up(wi) & up(wo)
        with np.errstate(all="ignore"):
            # The planted bug: the pdf evaluated with the roughnesses swapped (tangents swapped).
            p = pdf_of(wi, h, ay, ax) if frame_bug else pdf_of(wi, h)
            weight = (1 + lam(wi)) / (1 + lam(wi) + lam(wo))  # G2 / G1(wi)
        return wo, p, weight, valid

    def half(wi, wo):
        h = wi + wo
        return h / np.linalg.norm(h, axis=1, keepdims=True)

    def eval(wi, wo):
        ok = up(wi) & up(wo)
        with np.errstate(all="ignore"):
            f = d(half(wi, wo)) / (1 + lam(wi) + lam(wo)) / (4 * wi[:, 2] * wo[:, 2])
        return np.where(ok, f, 0.0)

    def pdf(wi, wo):
        ok = up(wi) & up(wo)
        with np.errstate(all="ignore"):
            p = pdf_of(wi, half(wi, wo))
        return np.where(ok, p, 0.0)

    return sample, eval, pdf


def test_numpy_ggx_conductor_is_accepted():
    out = mcverify.bsdf_test(*ggx(0.3, 0.3), seed=1, **SIZES)
    assert out.accepted, out.reason
    for inc in out.incident:
        assert inc.albedo <= 1 + 1e-6


def test_anisotropic_ggx_is_accepted_and_its_frame_bug_rejected():
    out = mcverify.bsdf_test(*ggx(0.15, 0.5), seed=1, **SIZES)
    assert out.accepted, out.reason
    bad = mcverify.bsdf_test(*ggx(0.15, 0.5, frame_bug=True), seed=1, **SIZES)
    assert not bad.accepted and bad.check == "sample_pdf", bad.reason
    assert bad.reason.startswith("sample pdf")


# --- planted bugs in numpy ----------------------------------------------------------------------


def test_weight_missing_the_cosine_is_a_weight_failure():
    sample, eval, pdf = lambert(0.5)

    def no_cos(wi, u):
        wo, p, _, valid = sample(wi, u)
        return wo, p, (0.5 / np.pi) / p, valid

    out = mcverify.bsdf_test(no_cos, eval, pdf, **SIZES)
    assert out.check == "weight" and out.reason.startswith("weight"), out.reason


def test_a_non_reciprocal_eval_is_a_reciprocity_failure():
    # f = (1 + wi_z) / (2 pi): consistent weights (pi f / cos... = (1 + wi_z) / 2) and an albedo
    # of at most 1, but f(wi, wo) != f(wo, wi).
    sample, _, pdf = lambert()

    def s(wi, u):
        wo, p, _, valid = sample(wi, u)
        return wo, p, (1 + wi[:, 2]) / 2, valid

    def eval(wi, wo):
        return np.where(up(wi) & up(wo), (1 + wi[:, 2]) / (2 * np.pi), 0.0)

    out = mcverify.bsdf_test(s, eval, pdf, **SIZES)
    assert out.check == "reciprocity" and out.reason.startswith("reciprocity"), out.reason


def test_energy_gain_is_a_furnace_failure():
    out = mcverify.bsdf_test(*lambert(1.2), **SIZES)
    assert out.check == "furnace" and "creates energy" in out.reason, out.reason


# --- bad behaviour --------------------------------------------------------------------------------


def test_a_raising_callback_is_the_reason_or_is_raised():
    sample, eval, _ = lambert()

    def pdf(wi, wo):
        return 1 / 0

    out = mcverify.bsdf_test(sample, eval, pdf, **SIZES)
    assert not out.accepted and out.check == "callback"
    assert "the pdf callback raised ZeroDivisionError: division by zero" in out.reason, out.reason
    with pytest.raises(ZeroDivisionError):
        mcverify.bsdf_test(sample, eval, pdf, raise_errors=True, **SIZES)


def test_wrong_shapes_are_value_errors_with_both_shapes():
    sample, eval, pdf = lambert()
    with pytest.raises(ValueError, match=r"eval's result has shape \(\d+, 1\), expected \(\d+,\)"):
        mcverify.bsdf_test(sample, lambda wi, wo: eval(wi, wo)[:, None], pdf, **SIZES)

    def short(wi, u):
        wo, p, w, v = sample(wi, u)
        return wo[:, :2], p, w, v

    with pytest.raises(ValueError, match=r"sample's wo has shape \(\d+, 2\), expected \(\d+, 3\)"):
        mcverify.bsdf_test(short, eval, pdf, **SIZES)
    with pytest.raises(ValueError, match="lobes = 'up' is unknown"):
        mcverify.bsdf_test(sample, eval, pdf, lobes="up")
    with pytest.raises(TypeError, match="pdf must be callable"):
        mcverify.bsdf_test(sample, eval, 3)


def test_nan_directions_are_a_sample_failure():
    sample, eval, pdf = lambert()

    def nan(wi, u):
        wo, p, w, v = sample(wi, u)
        wo[::7] = np.nan
        return wo, p, w, v

    out = mcverify.bsdf_test(nan, eval, pdf, **SIZES)
    assert out.check == "sample" and "not a finite unit direction" in out.reason, out.reason


def test_heatmap_is_written(tmp_path):
    out = mcverify.bsdf_test(*lambert(), incident=[30.0], **SIZES)
    assert out.accepted, out.reason
    out.write_heatmap(tmp_path / "h.png", incident=0)
    assert (tmp_path / "h.png").stat().st_size > 0
    with pytest.raises(IndexError):
        out.write_heatmap(tmp_path / "x.png", incident=3)


# --- the README's example -------------------------------------------------------------------------


def readme_block():
    text = (ROOT / "README.md").read_text()
    section = text.split("## Test your own BSDF from Python", 1)[1]
    return section.split("```python\n", 1)[1].split("```", 1)[0]


def test_readme_bsdf_example_is_the_example_file_and_runs(tmp_path, monkeypatch):
    assert readme_block() == (ROOT / "examples" / "bsdf_example.py").read_text()
    monkeypatch.chdir(tmp_path)
    runpy.run_path(str(ROOT / "examples" / "bsdf_example.py"), run_name="__main__")
    assert (tmp_path / "bsdf_chi2.png").exists()
