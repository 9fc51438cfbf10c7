"""Mitsuba 3's warps through mcverify (examples/mitsuba_warps.py), when mitsuba is installed."""

import pytest

pytest.importorskip("mitsuba")

import mitsuba_warps  # noqa: E402  (examples/, on the path via conftest)


def test_mitsuba_warps_are_accepted():
    results = mitsuba_warps.main()
    assert len(results) == 2
    for r in results:
        assert r.accepted, r.reason
