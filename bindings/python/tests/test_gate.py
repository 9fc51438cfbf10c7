"""The registered warps and the Rust gate from Python."""

import mcverify


def test_warps_lists_the_catalog():
    ws = mcverify.warps()
    ids = {w["id"] for w in ws}
    assert "cosine_hemisphere" in ids and any(w["planted"] for w in ws)
    assert all({"id", "name", "planted", "defect"} <= set(w) for w in ws)


def test_gate_runs_the_registered_cases():
    g = mcverify.gate(["cosine_hemisphere", "uniform_cone"], samples=10**5)
    assert g.passed, g.failures
    assert len(g.cases) > 1
    c = g.cases[0]
    assert c.id == "cosine_hemisphere" and c.passed and c.accepted
    assert c.observed.shape == (51, 101)  # the rule's 50 rows and one empty row below
    d = g.to_dict()
    assert d["cases"][0]["id"] == "cosine_hemisphere" and "pass" in d["cases"][0]
