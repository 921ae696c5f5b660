"""The committed verdict reports/paper/paper.json: reproducible, complete, counterexamples re-run."""

from __future__ import annotations

import io
import json
import sys
import types
from pathlib import Path

import numpy as np
import pytest

from phasescrew.paper import verdict as V
from phasescrew.cli import main
from phasescrew.paper.report import DEFAULT_SAMPLES, SCHEMA

REPORT = Path(__file__).resolve().parents[2] / "reports" / "paper" / "paper.json"

#: Equations 20..66 with a computable claim and the extra ones that must appear.
REQUIRED = ["20", "23", "24", "25", "26", "27", "32", "33", "34", "35", "36-37", "39", "40", "41", "42", "43/46",
            "44", "45", "47", "48", "49", "51", "52", "53", "54", "55", "56", "57", "58", "59", "60", "61", "62",
            "63", "64", "65", "66", "67", "68", "69", "70", "71", "A3", "A4", "A9", "A15"]


@pytest.fixture(scope="module")
def committed():
    if not REPORT.exists():
        pytest.fail(f"{REPORT} is missing: run `phasescrew paper`")
    return json.loads(REPORT.read_text())


def test_schema_and_fields(committed):
    assert committed["schema"] == SCHEMA
    for key in ("equations", "controllers", "figures", "bounds"):
        assert isinstance(committed[key], list)
    for row in committed["equations"]:
        assert set(row) >= {"eq", "form", "robot", "max_rel_error", "verdict", "note", "counterexample"}
        assert row["form"] in ("as printed", "corrected")
        assert row["variant"].startswith(row["form"])
        assert (row["reading"] is None or row["reading"] in row["variant"])
        assert row["verdict"] in ("holds", "fails", "undefined")
        if row["verdict"] == "undefined":
            assert row["max_rel_error"] is None
            assert row["note"]
        else:
            assert (row["max_rel_error"] <= V.TOLERANCE) == (row["verdict"] == "holds")
        assert (row["counterexample"] is not None) == (row["verdict"] == "fails")


def test_coverage_and_corrections(committed):
    rows = committed["equations"]
    eqs = {r["eq"] for r in rows}
    assert set(REQUIRED) <= eqs, sorted(set(REQUIRED) - eqs)
    robots = {r["robot"] for r in rows}
    assert {"paper_1dof", "paper_2dof", "ur5", "xarm7", "panda", "kinova", "z1"} <= robots
    assert sum(r.startswith("random_tree_") for r in robots) >= 3
    bad = [(r["eq"], r["robot"]) for r in rows if r["form"] == "corrected" and r["verdict"] != "holds"]
    assert not bad, bad
    # Every (eq, form) whose print fails or is undefined somewhere has a corrected form or a holding reading.
    for eq in eqs:
        forms = [r for r in rows if r["eq"] == eq]
        if any(r["verdict"] != "holds" for r in forms if r["form"] == "as printed"):
            holding_reading = any(all(r["verdict"] == "holds" for r in forms if r["variant"] == variant)
                                  for variant in {r["variant"] for r in forms if r["form"] == "as printed"})
            assert holding_reading or any(r["form"] == "corrected" for r in forms), eq


def test_counterexamples_fail_again(committed):
    seed = committed["seed"]
    rows = [r for r in committed["equations"] if r["verdict"] == "fails"]
    assert rows
    for row in rows:
        err, vals = V.recheck(row, seed)
        ce = row["counterexample"]
        assert err > V.TOLERANCE, (row["eq"], row["variant"], row["robot"])
        scale = ce["denominator"]
        assert np.allclose(vals["value"], ce["value"], rtol=1e-9, atol=1e-12 * scale), (row["eq"], row["robot"])
        assert np.allclose(vals["reference"], ce["reference"], rtol=1e-9, atol=1e-12 * scale)
        assert np.allclose(vals["p"], ce["p"], rtol=1e-12, atol=1e-12)


def test_regenerated_verdicts_match_committed(committed):
    assert committed["samples"] == DEFAULT_SAMPLES
    fresh = V.run_equations(seed=committed["seed"], samples=committed["samples"])
    key = lambda r: (r["eq"], r["variant"], r["robot"])  # noqa: E731
    old = {key(r): r["verdict"] for r in committed["equations"]}
    new = {key(r): r["verdict"] for r in fresh["equations"]}
    assert new == old


def _fake(name, func, result=None, error=None):
    mod = types.ModuleType(f"phasescrew.{name}")

    def run(out_dir, *, seed=0, quick=False):
        if error:
            raise error
        return result
    setattr(mod, func, run)
    return mod


def test_cli_reports_missing_parts(tmp_path, monkeypatch):
    monkeypatch.setattr(V, "robot_list", lambda: ["paper_1dof", "paper_2dof"])
    monkeypatch.setitem(sys.modules, "phasescrew.paper.controllers",
                        _fake("controllers", "run_controllers", error=RuntimeError("simulation blew up")))
    monkeypatch.setitem(sys.modules, "phasescrew.paper.bound", _fake("bound", "run_bound", result={
        "bounds": [{"n": 1, "quantity": "M", "max_rel_error": 1e-16}], "fit": {"M": {"c": 0.5, "k": 1.25}},
        "figures": ["bound.png"]}))
    out, err = io.StringIO(), io.StringIO()
    rc = main(["paper", "--out", str(tmp_path), "--samples", "6", "--seed", "3"], stdout=out, stderr=err)
    assert rc == 1
    assert "controllers did not run: RuntimeError: simulation blew up" in err.getvalue()
    report = json.loads((tmp_path / "paper.json").read_text())
    assert report["schema"] == SCHEMA
    assert report["seed"] == 3
    assert report["samples"] == 6
    assert report["controllers"] == []
    assert "controllers" in report["errors"]
    assert report["fit"] == {"M": {"c": 0.5, "k": 1.25}}
    assert report["figures"] == ["bound.png"]
    md = (tmp_path / "paper.md").read_text()
    assert "The controllers part did not produce results" in md
    assert "simulation blew up" in md
    assert "| M | 0.5 | 1.25 |" in md
    assert "![bound.png](bound.png)" in md
    assert "| 36-37 | as printed |" in md


def test_cli_bad_samples(tmp_path):
    err = io.StringIO()
    assert main(["paper", "--out", str(tmp_path), "--samples", "0"], stdout=io.StringIO(), stderr=err) == 2
    assert "--samples" in err.getvalue()
