"""One writer per output folder and one consistent report set in it: a second ``validate`` on a folder being
written exits 2 at once; the robot reports and the index are one all-or-nothing set; a rerun with other robots
removes the previous set's reports instead of leaving them beside an index that does not list them."""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
import time

import phasescrew
from phasescrew._io import folder_lock
from phasescrew.cli import main

SRC = os.path.dirname(os.path.dirname(os.path.abspath(phasescrew.__file__)))


def _run(*argv):
    out, err = io.StringIO(), io.StringIO()
    rc = main(list(argv), stdout=out, stderr=err)
    return rc, out.getvalue(), err.getvalue()


def test_a_second_run_on_a_folder_being_written_exits_2_at_once(tmp_path):
    out = tmp_path / "r"
    holder = subprocess.Popen([sys.executable, "-c", (
        "import sys, time; from phasescrew._io import folder_lock\n"
        f"with folder_lock({str(out)!r}):\n    print('held', flush=True); time.sleep(60)")],
        stdout=subprocess.PIPE, text=True, env={**os.environ, "PYTHONPATH": SRC})
    try:
        assert holder.stdout.readline().strip() == "held"
        t0 = time.monotonic()
        rc, _, err = _run("validate", "paper_1dof", "--samples", "3", "--out", str(out))
        assert rc == 2
        assert "another phasescrew validate is writing into" in err
        assert len(err.strip().splitlines()) == 1
        assert time.monotonic() - t0 < 30
        assert list(out.iterdir()) == []
    finally:
        holder.kill()
        holder.wait()
    rc, _, err = _run("validate", "paper_1dof", "--samples", "3", "--out", str(out))   # the lock went with it
    assert rc == 0, err


def test_a_rerun_with_other_robots_leaves_one_consistent_set(tmp_path):
    out = tmp_path / "r"
    assert _run("validate", "paper_1dof", "paper_2dof", "--samples", "3", "--out", str(out))[0] == 0
    assert _run("validate", "paper_2dof", "--samples", "3", "--out", str(out))[0] == 0
    index = json.loads((out / "index.json").read_text())
    listed = {name for robot in index["robots"] for name in robot["files"].values()}
    assert sorted(p.name for p in out.iterdir()) == sorted(listed | {"index.json", "index.md", "index.html"})
    assert not (out / "paper_1dof.json").exists()


def test_the_lock_is_released_after_the_block(tmp_path):
    with folder_lock(tmp_path):
        pass
    with folder_lock(tmp_path):
        pass
    assert list(tmp_path.iterdir()) == []


def test_a_robot_that_does_not_load_is_its_error_and_the_others_are_validated(tmp_path):
    bad = tmp_path / "broken.urdf"
    bad.write_text("<robot name='x'><link name='a'>")
    out = tmp_path / "r"
    rc, stdout, err = _run("validate", str(bad), "paper_1dof", "--samples", "3", "--out", str(out))
    assert rc == 2                                            # the worst outcome: an input error
    assert "broken.urdf" in err
    assert "did not load" in err
    assert "Traceback" not in err
    assert (out / "paper_1dof.json").exists()
    index = json.loads((out / "index.json").read_text())
    assert [e["robot"] for e in index["load_errors"]] == [str(bad)]
    assert index["passed"] is False
    assert [r["name"] for r in index["robots"]] == ["paper_1dof"]
    row = [line for line in stdout.splitlines() if line.startswith(str(bad))]
    assert row
    assert "ERROR" in row[0]
    assert "did not load" in row[0]
    assert "did not load" in (out / "index.md").read_text()
    assert "did not load" in (out / "index.html").read_text()
