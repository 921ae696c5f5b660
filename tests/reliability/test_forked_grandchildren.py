"""A child's death is noticed by its exit, not by the end of its result pipe: an implementation that forks a Python
grandchild (which inherits the pipe's write end) and then crashes or exits is named by its signal or status at once,
isolated or not, with or without a time limit, in ``validate``, ``--jobs`` and ``corpus.check``."""

from __future__ import annotations

import ctypes
import io
import os
import signal
import time

import pytest

import phasescrew as ps
from phasescrew import corpus, engine
from phasescrew._proc import child as _child
from phasescrew.cli import main

pytestmark = pytest.mark.skipif(not _child.can_fork(), reason="needs os.fork")

#: How long the grandchild lives: a parent that waited for the pipe's end of file would take this long.
GRANDCHILD_SECONDS = 30
#: A death noticed by the exit takes well under this (the fork, Pinocchio on 2 states, the report).
NOTICED_WITHIN = 15


def _grandchild(pidfile) -> None:
    """Fork a grandchild that sleeps (holding every descriptor the child had), write its pid."""
    pid = os.fork()
    if pid == 0:                                     # the grandchild: no exec, it keeps the result pipe
        time.sleep(GRANDCHILD_SECONDS)
        os._exit(0)
    with open(pidfile, "a") as f:
        f.write(f"{pid}\n")


class _Gravity:
    pidfile = os.environ.get("PS_TEST_PIDFILE", "/dev/null")

    def gravity_torque(self, chain, q):
        return engine.gravity_torque(chain, q)


class ForksThenSegfaults(_Gravity):
    def mass_matrix(self, chain, q):
        _grandchild(self.pidfile)
        ctypes.string_at(0)


class ForksThenExits(_Gravity):
    def mass_matrix(self, chain, q):
        _grandchild(self.pidfile)
        os._exit(7)


@pytest.fixture
def pidfile(tmp_path, monkeypatch):
    path = tmp_path / "grandchildren"
    path.write_text("")
    monkeypatch.setattr(_Gravity, "pidfile", str(path))
    monkeypatch.setenv("PHASESCREW_BACKEND", "numpy")
    yield path
    for line in path.read_text().split():
        try:
            os.kill(int(line), signal.SIGKILL)
        except ProcessLookupError:
            pass


def _validate(impl, **kw):
    t0 = time.monotonic()
    report = ps.validate("paper_2dof", samples=2, implementation=impl(), isolate=True, diagnose=False,
                         quantities=["mass_matrix", "gravity_torque"], **kw)
    return report, time.monotonic() - t0


@pytest.mark.parametrize(("impl", "why"), [(ForksThenSegfaults, "killed by SIGSEGV in mass_matrix"),
                                      (ForksThenExits, "exited with status 7 before sending its result in mass_matrix")])
def test_an_isolated_child_that_forked_then_died_is_named_at_once(pidfile, impl, why):
    report, seconds = _validate(impl)
    assert report.quantities["mass_matrix"].reason == why
    assert report.quantities["gravity_torque"].status.value == "passed"     # a new child for the rest
    assert seconds < NOTICED_WITHIN, f"the death was noticed after {seconds:.1f} s"


def test_with_a_time_limit_a_segfault_after_a_fork_is_a_segfault_not_a_timeout(pidfile):
    report, seconds = _validate(ForksThenSegfaults, timeout=NOTICED_WITHIN)
    assert report.quantities["mass_matrix"].reason == "killed by SIGSEGV in mass_matrix"
    assert seconds < NOTICED_WITHIN


def test_the_grandchild_of_an_isolated_child_is_killed_with_it(pidfile):
    _validate(ForksThenSegfaults)
    pid = int(pidfile.read_text().split()[0])
    assert _ended(pid), "the grandchild outlived its isolated child"


def _ended(pid: int, within: float = 5) -> bool:
    deadline = time.monotonic() + within
    while time.monotonic() < deadline:
        try:
            with open(f"/proc/{pid}/stat") as f:
                if f.read().rsplit(")", 1)[-1].split()[0] == "Z":
                    return True
        except OSError:
            return True
        time.sleep(0.05)
    return False


def test_a_worker_of_jobs_2_that_forked_then_died_is_a_named_worker_death(pidfile, tmp_path):
    out, err = io.StringIO(), io.StringIO()
    t0 = time.monotonic()
    rc = main(["validate", "paper_2dof", "paper_1dof", "--samples", "2", "--jobs", "2", "--implementation",
               f"{__name__}:ForksThenExits", "--out", str(tmp_path / "r")], stdout=out, stderr=err)
    seconds = time.monotonic() - t0
    assert rc == 2, err.getvalue()
    assert "the worker process exited with status 7" in err.getvalue()
    assert seconds < NOTICED_WITHIN
    pids = [int(x) for x in pidfile.read_text().split()]
    assert pids
    assert all(_ended(p) for p in pids), "a worker's forked grandchild outlived it (in its process group)"


def test_corpus_check_isolated_without_a_timeout_names_the_death_of_a_forking_implementation(pidfile):
    t0 = time.monotonic()
    [result] = corpus.check(ForksThenSegfaults, entries=[corpus.ENTRIES[0].name], isolate=True, timeout=None)
    assert result.status == "error"
    assert result.quantities["mass_matrix"][2] == "killed by SIGSEGV in mass_matrix"
    assert time.monotonic() - t0 < NOTICED_WITHIN
