"""Signals: SIGTERM is handled like Ctrl-C, workers end with their parent, report sets are whole or absent.

Each test runs ``python -m phasescrew`` in a subprocess and signals it. The
worker processes are found through ``/proc`` (Linux); a zombie counts as
ended (it runs no code and holds no file).
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from phasescrew import engine

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")

HERE = Path(__file__).parent


class Slow:
    """For ``--implementation test_signals:Slow``: its mass matrix takes a minute."""

    def mass_matrix(self, chain, q):
        time.sleep(60)
        return engine.mass_matrix(chain, q)


def _stat(pid: int):
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except (FileNotFoundError, ProcessLookupError):
        return None
    fields = text[text.rindex(")") + 2:].split()
    return fields[0], int(fields[1])          # state, ppid


def _alive(pid: int) -> bool:
    st = _stat(pid)
    return st is not None and st[0] != "Z"


def _children(pid: int) -> list[int]:
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            st = _stat(int(entry))
            if st is not None and st[1] == pid and st[0] != "Z":
                out.append(int(entry))
    return out


def _start(*argv, cwd=HERE):
    return subprocess.Popen([sys.executable, "-m", "phasescrew", *argv], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _wait_for_children(proc, n: int, timeout: float) -> list[int]:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        kids = _children(proc.pid)
        if len(kids) >= n:
            return kids
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    raise AssertionError(f"fewer than {n} worker processes after {timeout} s")


def _gone_within(pids, seconds: float) -> list[int]:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        left = [p for p in pids if _alive(p)]
        if not left:
            return []
        time.sleep(0.05)
    return [p for p in pids if _alive(p)]


def _sets_whole_or_absent(out: Path, stems) -> None:
    if not out.exists():
        return
    names = {p.name for p in out.iterdir()}
    assert not [n for n in names if n.endswith(".tmp")], names
    for stem in list(stems) + ["index"]:
        present = {f"{stem}.{ext}" for ext in ("json", "md", "html")} & names
        assert len(present) in (0, 3), (stem, sorted(present))


ROBOTS = ["paper_1dof", "paper_2dof", "double_pendulum"]


@pytest.mark.parametrize(("signum", "code"), [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_terminating_validate_jobs_ends_its_workers_and_exits_128_plus_signal(tmp_path, signum, code):
    proc = _start("validate", *ROBOTS, "--samples", "4", "--jobs", "2", "--out", str(tmp_path / "r"),
                  "--implementation", "test_signals:Slow")
    try:
        kids = _wait_for_children(proc, 2, 30)
        proc.send_signal(signum)
        assert proc.wait(timeout=60) == code
        assert _gone_within(kids, 30) == []
        assert "Traceback" not in proc.stderr.read()
        _sets_whole_or_absent(tmp_path / "r", ROBOTS)
    finally:
        proc.kill()
        proc.wait()


def test_workers_notice_their_parent_was_killed(tmp_path):
    proc = _start("validate", *ROBOTS, "--samples", "4", "--jobs", "2", "--out", str(tmp_path / "r"),
                  "--implementation", "test_signals:Slow")
    try:
        kids = _wait_for_children(proc, 2, 30)
        proc.kill()                                  # SIGKILL: the parent cannot clean up
        proc.wait(timeout=60)
        assert _gone_within(kids, 30) == []
        _sets_whole_or_absent(tmp_path / "r", ROBOTS)
    finally:
        for pid in _children(proc.pid):
            os.kill(pid, signal.SIGKILL)


def test_isolated_child_ends_with_its_parent(tmp_path):
    proc = _start("validate", "paper_2dof", "--samples", "4", "--isolate", "--out", str(tmp_path / "r"),
                  "--implementation", "test_signals:Slow")
    try:
        kids = _wait_for_children(proc, 1, 30)
        proc.kill()
        proc.wait(timeout=60)
        assert _gone_within(kids, 30) == []
    finally:
        proc.kill()


@pytest.mark.slow
def test_report_sets_are_whole_or_absent_after_interrupts_at_random_moments(tmp_path):
    rng = random.Random(20240611)
    robots = ["paper_1dof", "paper_2dof", "double_pendulum", "ur5", "xarm7"]
    for trial in range(4):
        out = tmp_path / f"t{trial}"
        signum = signal.SIGTERM if trial % 2 == 0 else signal.SIGINT
        proc = _start("validate", *robots, "--samples", "300", "--jobs", "2", "--out", str(out))
        # At a random moment of the work: after the first worker started (an interrupt while Python itself
        # is still starting up ends it before anything is written, by the signal's default action).
        _wait_for_children(proc, 1, 60)
        time.sleep(rng.uniform(0.0, 2.5))
        proc.send_signal(signum)
        rc = proc.wait(timeout=60)          # what is checked is the files, not the time (that is tested above)
        assert rc in (0, 128 + signum), (rc, proc.stderr.read())
        _sets_whole_or_absent(out, robots)


@pytest.mark.slow
def test_paper_exits_130_on_ctrl_c_with_its_pool_running(tmp_path):
    proc = _start("paper", "--out", str(tmp_path / "p"), "--samples", "20")
    try:
        kids = _wait_for_children(proc, 2, 120)      # the controller pool (after the equations)
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=60) == 130
        assert _gone_within(kids, 30) == []
        assert not (tmp_path / "p" / "paper.json").exists()
    finally:
        proc.kill()
        proc.wait()
