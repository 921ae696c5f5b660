"""``phasescrew conformance``: the matrix of peers × robots, its files, its schema and its exit codes.

The peers used here are the fast ones (MuJoCo, iDynTree, PyBullet); each
test skips when its peer is not installed. What each peer does on each robot
is established in ``tests/peers``; here only the wiring is checked, with
facts from there: MuJoCo refuses ``paper_2dof`` (zero rotational inertia),
iDynTree agrees everywhere, PyBullet's Jacobian is single precision.
"""

from __future__ import annotations

import io
import json
import lzma
import re
import sys
import types

import pytest

import phasescrew as ps

from phasescrew import schemas
from phasescrew.reference.quantities import CENTROIDAL_NAMES, DERIVATIVE_NAMES, FRAME_NAMES, NAMES
from phasescrew.cli import main


def _run(*argv):
    out, err = io.StringIO(), io.StringIO()
    rc = main(list(argv), stdout=out, stderr=err)
    return rc, out.getvalue(), err.getvalue()


def _validate_schema(doc):
    jsonschema = pytest.importorskip("jsonschema")
    schema = schemas.schema(schemas.CONFORMANCE)
    jsonschema.Draft202012Validator.check_schema(schema)
    jsonschema.Draft202012Validator(schema).validate(doc)


@pytest.fixture(scope="module")
def matrix(tmp_path_factory):
    pytest.importorskip("mujoco")
    pytest.importorskip("idyntree.swig")
    out = tmp_path_factory.mktemp("conformance")
    rc, stdout, stderr = _run("conformance", "ur5", "paper_2dof", "--peers", "mujoco,idyntree", "--samples", "4",
                              "--out", str(out))
    return out, rc, stdout, stderr, json.loads((out / "conformance.json").read_text())


def test_conformance_completes_and_writes_the_matrix_and_every_report(matrix):
    out, rc, stdout, stderr, doc = matrix
    assert rc == 0, stderr
    assert stderr == ""                               # no progress bar when stderr is not a terminal
    assert {"conformance.json", "conformance.md", "conformance.html"} <= {p.name for p in out.iterdir()}
    for peer in ("phasescrew", "mujoco", "idyntree"):
        assert sorted(p.name for p in (out / peer).iterdir()) == sorted(
            ["index.md", "reports.md", "reports.json.xz"])
        bundle = json.loads(lzma.decompress((out / peer / "reports.json.xz").read_bytes()))
        assert sorted(bundle) == ["paper_2dof", "ur5"]
        assert bundle["ur5"]["schema"] == "phasescrew.validate/1"
    assert "3 implementations x 2 robots" in stdout


def test_conformance_json_follows_its_schema(matrix):
    doc = matrix[4]
    _validate_schema(doc)
    assert doc["schema"] == "phasescrew.conformance/1"
    assert [p["name"] for p in doc["peers"]] == ["phasescrew", "mujoco", "idyntree"]
    assert all(p["available"] and p["reason"] is None for p in doc["peers"])
    assert doc["settings"]["robots"] == ["ur5", "paper_2dof"]
    assert doc["settings"]["isolate"] is True


def test_rows_say_who_agrees_and_who_refuses(matrix):
    doc = matrix[4]
    rows = {(r["peer"], r["robot"], r["quantity"]): r for r in doc["rows"]}
    assert all(r["status"] == "passed" for (p, _, k), r in rows.items() if p == "phasescrew"
               or p == "idyntree" and k not in CENTROIDAL_NAMES)
    # iDynTree's centre of mass counts ur5's base_link, welded to the world (Pinocchio's does not): explained
    com = rows[("idyntree", "ur5", "center_of_mass")]
    assert com["status"] == "failed"
    assert com["diagnosis"][0]["hypothesis"] == "com_convention"
    assert com["diagnosis"][0]["explains"]
    assert {r["quantity"] for (p, rb, _), r in rows.items() if p == "phasescrew" and rb == "ur5"} == set(
        json.loads(lzma.decompress((matrix[0] / "phasescrew" / "reports.json.xz").read_bytes()))["ur5"]["quantities"])
    refused = [r for (p, rb, _), r in rows.items() if p == "mujoco" and rb == "paper_2dof"]
    assert refused
    assert all(r["status"] == "error" and "mjMINVAL" in r["reason"] for r in refused)
    mm = rows[("idyntree", "ur5", "mass_matrix")]
    assert mm["max_rel_error"] <= 1e-9
    assert mm["worst_state"] is None                  # a passing row's worst state: in the peer's reports.json.xz
    assert mm["dtype"] == "float64"
    assert "precision_tolerance" not in mm
    assert "agrees_at_precision" not in mm
    assert com["precision_tolerance"] > 0
    assert com["agrees_at_precision"] is False
    assert mm["diagnosis"] == []
    # a failing row keeps its worst state: the index and the inputs the quantity takes
    assert set(com["worst_state"]) == {"index", "q"}
    assert com["worst_state"]["index"] in range(4)
    assert len(com["worst_state"]["q"]) == 6


def test_the_bundle_keeps_a_passing_worst_state_without_its_values_and_a_failing_one_whole(matrix):
    out, doc = matrix[0], matrix[4]
    report = json.loads(lzma.decompress((out / "idyntree" / "reports.json.xz").read_bytes()))["ur5"]
    schemas.check(report)                                       # still a phasescrew.validate/1 report
    passing, failing = report["quantities"]["mass_matrix"], report["quantities"]["center_of_mass"]
    assert (passing["status"], failing["status"]) == ("passed", "failed")
    assert set(passing["worst_state"]) == {"index", "q"}
    assert len(passing["worst_state"]["q"]) == 6
    assert {"index", "q", "v", "a", "tau", "p", "ours", "ref"} <= set(failing["worst_state"])
    row = next(r for r in doc["rows"] if (r["peer"], r["robot"], r["quantity"]) == ("idyntree", "ur5",
                                                                                     "center_of_mass"))
    assert row["worst_state"] == {"index": failing["worst_state"]["index"], "q": failing["worst_state"]["q"]}
    assert row["diagnosis"][0] == failing["diagnosis"][0]


def test_reports_md_shows_every_quantity_of_a_failing_robot_once_with_its_verdict(matrix):
    out, doc = matrix[0], matrix[4]
    page = (out / "idyntree" / "reports.md").read_text()
    assert page.count("**Error measure.**") == 1                # once, at the top
    section = page.split("## phasescrew validate: `ur5`")[1].split("\n---\n")[0]
    for r in (r for r in doc["rows"] if r["peer"] == "idyntree" and r["robot"] == "ur5"):
        k = r["quantity"]
        if r["status"] == "failed":
            assert re.search(rf"^\| {k} \| FAIL \|", section, re.M), k
            assert re.search(rf"^<details><summary>.*\b{k}\(q[^)]*\).* at state {r['worst_state']['index']}<",
                             section, re.M), k
        elif r["status"] == "passed":
            assert re.search(rf"^\| {k}( \([^)]*\))? \| [0-9.e+-]+ \|", section, re.M), k
        else:
            assert re.search(rf"^- \*\*{r['status']}\*\* \([^)]*\b{k}\b", section, re.M), k


def test_markdown_and_html_link_every_cell_to_its_report(matrix):
    out = matrix[0]
    md = (out / "conformance.md").read_text()
    assert "| robot | phasescrew | mujoco | idyntree |" in md
    assert "[error](mujoco/reports.md)" in md      # iDynTree's CoM: reports.md
    assert "(idyntree/reports.md)" in md
    assert "paper_2dof" in (out / "mujoco" / "reports.md").read_text()
    links = re.findall(r'href="([^"]+)"', (out / "conformance.html").read_text())
    assert "idyntree/reports.md" in links
    assert "mujoco/reports.md" in links
    assert all((out / link).is_file() for link in links)
    html = (out / "conformance.html").read_text()
    assert "<script" not in html
    assert "http" not in html.replace("http-equiv", "")
    assert 'class="tol"' in html                      # the tolerance marked on the colour bar


def test_missing_peer_is_listed_unavailable_and_the_run_goes_on(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)       # import mujoco now raises ImportError
    rc, stdout, stderr = _run("conformance", "paper_2dof", "--peers", "mujoco", "--samples", "3", "--out",
                              str(tmp_path))
    assert rc == 0, stderr
    doc = json.loads((tmp_path / "conformance.json").read_text())
    _validate_schema(doc)
    mujoco = doc["peers"][1]
    assert mujoco["name"] == "mujoco"
    assert mujoco["available"] is False
    assert "mujoco" in mujoco["reason"]
    assert {r["peer"] for r in doc["rows"]} == {"phasescrew"}
    assert "not available: mujoco" in stdout


def test_fail_on_disagreement_exits_1(tmp_path):
    pytest.importorskip("pybullet")
    argv = ["conformance", "paper_2dof", "--peers", "pybullet", "--samples", "3", "--no-isolate"]
    assert _run(*argv, "--out", str(tmp_path / "a"))[0] == 0
    rc, stdout, stderr = _run(*argv, "--out", str(tmp_path / "b"), "--fail-on-disagreement")
    assert rc == 1, stderr
    doc = json.loads((tmp_path / "b" / "conformance.json").read_text())
    failed = {r["quantity"] for r in doc["rows"] if r["status"] == "failed"}
    # single-precision link poses: its space Jacobian, its poses and the frame Jacobians converted with them
    assert failed == {"space_jacobian", "frame_poses", "frame_jacobian_local", "frame_jacobian_world"}
    assert doc["settings"]["isolate"] is False
    assert doc["settings"]["timeout"] is None


@pytest.mark.parametrize(("argv", "needle"), [
    (["conformance", "ur5", "--peers", "nosuchpeer"], "nosuchpeer"),
    (["conformance", "ur5", "--timeout", "3", "--no-isolate"], "--timeout"),
    (["conformance", "no_such_robot"], "unknown robot"),
    (["conformance", "ur5", "--samples", "0"], "--samples"),
])
def test_bad_input_exits_2_with_one_line(tmp_path, argv, needle):
    rc, _, err = _run(*argv, "--out", str(tmp_path / "r"))
    assert rc == 2
    assert needle in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "r").exists()


def test_default_run_says_fixed_base(matrix):
    doc = matrix[4]
    assert doc["settings"]["floating_base"] is False
    assert doc["settings"]["mimic"] is False
    assert "; fixed base." in (matrix[0] / "conformance.md").read_text()


def test_floating_base_run_compares_two_peers_on_the_free_flyer_model(tmp_path):
    pytest.importorskip("mujoco")
    pytest.importorskip("idyntree.swig")
    rc, stdout, stderr = _run("conformance", "solo12", "--floating-base", "--peers", "mujoco,idyntree",
                              "--samples", "4", "--out", str(tmp_path))
    assert rc == 0, stderr
    doc = json.loads((tmp_path / "conformance.json").read_text())
    _validate_schema(doc)
    assert doc["settings"]["floating_base"] is True
    assert doc["settings"]["mimic"] is False
    assert "floating base" in stdout
    assert "free-flyer" in (tmp_path / "conformance.md").read_text()
    for peer in ("phasescrew", "mujoco", "idyntree"):
        report = json.loads(lzma.decompress((tmp_path / peer / "reports.json.xz").read_bytes()))["solo12"]
        assert report["robot"]["base"] == "floating"
        assert report["robot"]["nq"] == 19
        assert report["robot"]["dof"] == 18
    rows = {(r["peer"], r["quantity"]): r for r in doc["rows"]}
    # every value row of both passes; MuJoCo's derivative adapter is fixed-base only (skipped, with the reason),
    # and MuJoCo fuses solo12's feet (fixed joints) into the lower legs: no frame of their own (skipped)
    assert all(r["status"] == "passed" for (p, _), r in rows.items() if p == "phasescrew"), rows
    assert all(r["status"] == "passed" or (r["status"] == "skipped" and (k in DERIVATIVE_NAMES or k in FRAME_NAMES))
               for (p, k), r in rows.items() if p == "mujoco"), rows
    assert all(rows[("mujoco", k)]["status"] == "passed" for k in NAMES if ("mujoco", k) in rows
               and k not in FRAME_NAMES)
    for k in ("mass_matrix", "gravity_torque", "inverse_dynamics", "bias_force", "forward_dynamics"):
        assert rows[("idyntree", k)]["status"] == "passed"
        assert rows[("idyntree", k)]["max_rel_error"] <= 1e-9
    assert rows[("idyntree", "coriolis_matrix")]["status"] == "failed"      # see tests/peers/test_peer_floating.py


def test_mimic_run_skips_a_peer_without_coupled_joints(tmp_path):
    pytest.importorskip("mujoco")
    rc, stdout, stderr = _run("conformance", "panda", "--mimic", "--peers", "mujoco", "--samples", "3",
                              "--no-isolate", "--out", str(tmp_path))
    assert rc == 0, stderr
    doc = json.loads((tmp_path / "conformance.json").read_text())
    _validate_schema(doc)
    assert doc["settings"]["mimic"] is True
    assert "mimic joints coupled" in stdout
    mujoco = [r for r in doc["rows"] if r["peer"] == "mujoco"]
    assert mujoco
    assert all(r["status"] == "skipped" and "coupled coordinates" in r["reason"] for r in mujoco)
    assert all(r["status"] == "passed" for r in doc["rows"] if r["peer"] == "phasescrew")


def _without_times(doc):
    """The document without what is measured, not computed: the implementations' seconds."""
    return {k: v for k, v in doc.items() if k != "timings_s"}


def test_the_library_call_returns_the_document_the_cli_writes(matrix):
    import phasescrew.conformance
    out, _, _, _, written = matrix
    doc = phasescrew.conformance.run(["ur5", "paper_2dof"], peers=["mujoco", "idyntree"], samples=4)
    _validate_schema(doc)
    assert _without_times(doc) == _without_times(written)
    assert set(doc["timings_s"]) == set(written["timings_s"])      # the same cells were timed


def test_a_peer_whose_prepare_raises_is_guarded_into_per_quantity_errors():
    from phasescrew.conformance import Guarded
    from phasescrew.compare.protocol import provided
    calls = []
    adapter = types.SimpleNamespace(__name__="fake_peer", batched=True,
                                    prepare=lambda chain: (_ for _ in ()).throw(ValueError("bad mesh")),
                                    mass_matrix=lambda state, q: calls.append(q))
    guard = Guarded(adapter)
    assert provided(guard) == ("mass_matrix",)
    assert guard.batched is True
    r = ps.validate("paper_2dof", samples=3, implementation=guard, diagnose=False)
    e = r.quantities["mass_matrix"]
    assert e.status == "error"
    assert "PeerRefused: prepare(chain) raised ValueError: bad mesh" in e.reason
    assert calls == []                          # the adapter's function never ran on a refused robot
