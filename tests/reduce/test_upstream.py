"""The committed upstream reproducers (``reports/upstream/``): every peer finding of the committed matrix has its
set, each set is small and complete, a cause local to a link or joint is reduced to at most 3 moving joints, and
each ``reproduce.py`` still shows its disagreement where its peer is installed -- so a bug fixed upstream shows
up here as a failing test (then regenerate with ``python tools/upstream_findings.py`` and say so)."""

from __future__ import annotations

import importlib.util
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from phasescrew import schemas
from phasescrew.reduce.findings import MAX_SET_BYTES, plan
from phasescrew.reduce.scripts import PEER_SCRIPTS

ROOT = Path(__file__).resolve().parents[2]
UPSTREAM = ROOT / "reports" / "upstream"
INDEX = json.loads((UPSTREAM / "index.json").read_text())
MATRIX = json.loads((ROOT / "reports" / "conformance" / "conformance.json").read_text())
#: the import that tells a peer is installed
MODULES = {"pybullet": "pybullet", "rtb": "roboticstoolbox", "urdf2casadi": "urdf2casadi"}

#: Runs every script given in one interpreter (one import of the peer) and writes their exit codes as JSON.
DRIVER = """
import contextlib, io, json, runpy, sys
codes = {}
for path in sys.argv[2:]:
    out = io.StringIO()
    try:
        with contextlib.redirect_stdout(out):
            runpy.run_path(path, run_name="__main__")
        code = 0
    except SystemExit as exc:
        code = exc.code
    codes[path] = [code, out.getvalue()]
open(sys.argv[1], "w").write(json.dumps(codes))
"""


def test_the_index_follows_its_schema():
    schemas.check(INDEX)


def test_every_peer_finding_of_the_committed_matrix_is_reproduced_or_listed_with_its_reason():
    listed = {(e["peer"], c["robot"], c["hypothesis"]) for e in INDEX["findings"] for c in e["cells"]}
    listed |= {(f["peer"], f["robot"], f["hypothesis"]) for f in INDEX["not_reduced"]}
    wanted = {(c.peer, c.robot, c.hypothesis) for c in plan(MATRIX) if c.peer in PEER_SCRIPTS}
    assert wanted
    assert wanted <= listed


def test_each_set_is_complete_small_and_free_of_phasescrew():
    for e in INDEX["findings"]:
        folder = UPSTREAM / e["path"]
        names = sorted(p.name for p in folder.iterdir())
        assert names == ["REPORT.md", "reduced.urdf", "reproduce.py"], folder
        assert sum(p.stat().st_size for p in folder.iterdir()) <= MAX_SET_BYTES
        script = (folder / "reproduce.py").read_text()
        assert not re.search(r"^\s*(import|from)\s+phasescrew", script, re.M), e["path"]
        assert e["script_exit"] == 1


def test_a_cause_local_to_a_link_or_joint_is_reduced_to_at_most_three_moving_joints():
    local = [e for e in INDEX["findings"] if e["local"]]
    assert {e["peer"] for e in local} == {"pybullet", "rtb", "urdf2casadi"}
    for e in local:
        assert e["moving_joints"] <= 3, e["path"]
        assert e["targets"], e["path"]


@pytest.mark.parametrize("peer", sorted(MODULES))
def test_each_reproducer_still_shows_its_disagreement(peer, tmp_path):
    if importlib.util.find_spec(MODULES[peer]) is None:
        pytest.skip(f"{peer} is not installed")
    scripts = [str(UPSTREAM / e["path"] / "reproduce.py") for e in INDEX["findings"] if e["peer"] == peer]
    assert scripts
    result = tmp_path / "codes.json"
    subprocess.run([sys.executable, "-c", DRIVER, str(result), *scripts], check=True, timeout=600,
                   capture_output=True)
    codes = json.loads(result.read_text())
    for path, (code, printed) in codes.items():
        assert code == 1, f"{path} no longer shows its disagreement:\n{printed}"
        assert "the bug is there" in printed, printed
