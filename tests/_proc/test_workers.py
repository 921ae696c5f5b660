"""The process management of ``phasescrew._proc``: forked children, their results, failures and deaths."""

from __future__ import annotations

import os
import signal

import pytest

from phasescrew._proc import child, jobs, signals
from phasescrew.errors import InvalidInputError

pytestmark = pytest.mark.skipif(not child.can_fork(), reason="needs os.fork")


def _square(x):
    return x * x, os.getpid()


def _fails(x):
    raise InvalidInputError(f"bad {x}")


def _bug(x):
    return {}["missing"]


def _dies(x):
    os.kill(os.getpid(), signal.SIGKILL)


def test_parallel_results_reach_the_parent_from_other_processes():
    got = {}
    jobs.run_jobs(_square, [(k,) for k in range(5)], lambda i, r: got.__setitem__(i, r), jobs=2)
    assert {i: r[0] for i, r in got.items()} == {k: k * k for k in range(5)}
    assert os.getpid() not in {r[1] for r in got.values()}


def test_one_job_runs_here():
    got = []
    jobs.run_jobs(_square, [(3,)], lambda i, r: got.append(r), jobs=4)
    assert got == [(9, os.getpid())]


def test_a_tasks_exception_is_raised_in_the_parent_with_its_type():
    with pytest.raises(InvalidInputError, match=r"bad [12]"):     # whichever worker reports first
        jobs.run_parallel(_fails, [(1,), (2,)], 2, lambda i, r: None)
    with pytest.raises(KeyError) as info:
        jobs.run_parallel(_bug, [(1,), (2,)], 2, lambda i, r: None)
    assert "raised in a worker process" in "".join(getattr(info.value, "__notes__", []))


def test_a_worker_killed_by_a_signal_is_named():
    with pytest.raises(jobs.WorkerDied, match="robot 'x': the worker process was killed by SIGKILL"):
        jobs.run_parallel(_dies, [(1,), (2,)], 2, lambda i, r: None, describe=lambda i: "robot 'x'")


def test_exit_descriptions_and_interrupt_codes():
    assert signals.describe_exit(-signal.SIGSEGV) == "killed by SIGSEGV"
    assert signals.describe_exit(3) == "exited with status 3 before sending its result"
    assert signals.interrupt_exit_code(signals.Terminated(signal.SIGTERM)) == 143
    assert signals.interrupt_exit_code(KeyboardInterrupt()) == 130
    assert isinstance(signals.Terminated(signal.SIGTERM), KeyboardInterrupt)
