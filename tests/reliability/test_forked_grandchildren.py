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

#: How long the grandchild lives unless it is killed: a parent that waited for the pipe's end of file would
#: notice the death only once the grandchild has slept this long (and written that it did).
GRANDCHILD_SECONDS = 30


def _grandchild(pidfile) -> None:
    """Fork a grandchild that sleeps (holding every descriptor the child had) and, if nobody kills it first,
    writes ``slept`` beside its pid (``<pidfile>.slept``): a death noticed by the child's exit kills it long before;
    a death noticed by the end of the result pipe, which the grandchild holds, comes only after."""
    pid = os.fork()
    if pid == 0:                                     # the grandchild: no exec, it keeps the result pipe
        time.sleep(GRANDCHILD_SECONDS)
        with open(f"{pidfile}.slept", "a") as f:
            f.write(f"{os.getpid()}\n")
        os._exit(0)
    with open(pidfile, "a") as f:
        f.write(f"{pid}\n")


def _noticed_before_the_grandchild_ended(pidfile) -> bool:
    """The death was noticed (and the grandchild ended with its child) before the grandchild slept its time."""
    slept = pidfile.with_name(pidfile.name + ".slept")
    return not (slept.exists() and slept.read_text().strip())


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
    return ps.validate("paper_2dof", samples=2, implementation=impl(), isolate=True, diagnose=False,
                       quantities=["mass_matrix", "gravity_torque"], **kw)


@pytest.mark.parametrize(("impl", "why"), [(ForksThenSegfaults, "killed by SIGSEGV in mass_matrix"),
                                      (ForksThenExits, "exited with status 7 before sending its result in mass_matrix")])
def test_an_isolated_child_that_forked_then_died_is_named_at_once(pidfile, impl, why):
    report = _validate(impl)
    assert report.quantities["mass_matrix"].reason == why
    assert report.quantities["gravity_torque"].status.value == "passed"     # a new child for the rest
    assert _noticed_before_the_grandchild_ended(pidfile), "the death was noticed only when the grandchild ended"


def test_with_a_time_limit_a_segfault_after_a_fork_is_a_segfault_not_a_timeout(pidfile):
    report = _validate(ForksThenSegfaults, timeout=GRANDCHILD_SECONDS / 2)
    assert report.quantities["mass_matrix"].reason == "killed by SIGSEGV in mass_matrix"
    assert _noticed_before_the_grandchild_ended(pidfile)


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
    rc = main(["validate", "paper_2dof", "paper_1dof", "--samples", "2", "--jobs", "2", "--implementation",
               f"{__name__}:ForksThenExits", "--out", str(tmp_path / "r")], stdout=out, stderr=err)
    assert rc == 2, err.getvalue()
    assert "the worker process exited with status 7" in err.getvalue()
    assert _noticed_before_the_grandchild_ended(pidfile)
    pids = [int(x) for x in pidfile.read_text().split()]
    assert pids
    assert all(_ended(p) for p in pids), "a worker's forked grandchild outlived it (in its process group)"


def test_corpus_check_isolated_without_a_timeout_names_the_death_of_a_forking_implementation(pidfile):
    [result] = corpus.check(ForksThenSegfaults, entries=[corpus.ENTRIES[0].name], isolate=True, timeout=None)
    assert result.status == "error"
    assert result.quantities["mass_matrix"][2] == "killed by SIGSEGV in mass_matrix"
    assert _noticed_before_the_grandchild_ended(pidfile)
