"""The program's shutdown: the run's objects are left to the process's exit, the exit handlers still run."""

from __future__ import annotations

import json
import subprocess
import sys

_PROGRAM = r"""
import atexit, gc, json, sys
from phasescrew.cli.main import entry
out = sys.argv.pop()
atexit.register(lambda: open(out, "w").write(json.dumps({"frozen": gc.get_freeze_count(),
                                                         "collector_on": gc.isenabled()})))
sys.argv = ["phasescrew", "validate", "paper_1dof", "--samples", "20", "--out", sys.argv.pop()]
entry()
"""


def test_the_finished_run_freezes_its_objects_and_still_runs_the_exit_handlers(tmp_path):
    seen = tmp_path / "atexit.json"
    proc = subprocess.run([sys.executable, "-c", _PROGRAM, str(tmp_path / "reports"), str(seen)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "reports" / "paper_1dof.json").exists()
    state = json.loads(seen.read_text())            # written by a handler registered before the run
    assert state["collector_on"] is False
    assert state["frozen"] > 10_000                 # numpy's and phasescrew's modules alone hold more
