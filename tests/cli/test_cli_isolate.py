"""``validate --isolate``: a crash, abort or hang of the implementation is the error of one quantity, not the end.

The implementations below are named on the command line as
``test_cli_isolate:<Class>`` (pytest puts this folder on ``sys.path``).
"""

from __future__ import annotations

import ctypes
import io
import json
import os
import signal
import time

import numpy as np
import pytest

from phasescrew import engine
from phasescrew.cli import main

REPORTS = ["index.html", "index.json", "index.md", "paper_2dof.html", "paper_2dof.json", "paper_2dof.md",
           "ur5.html", "ur5.json", "ur5.md"]


def _run(*argv):
    out, err = io.StringIO(), io.StringIO()
    rc = main(list(argv), stdout=out, stderr=err)
    return rc, out.getvalue(), err.getvalue()


class _Gravity:
    def gravity_torque(self, chain, q):
        return engine.gravity_torque(chain, q)


class SegfaultInMassMatrix(_Gravity):
    def mass_matrix(self, chain, q):
        ctypes.string_at(0)                   # reads address 0: SIGSEGV


class SignalSegfault(_Gravity):
    def mass_matrix(self, chain, q):
        os.kill(os.getpid(), signal.SIGSEGV)


class AbortInMassMatrix(_Gravity):
    def mass_matrix(self, chain, q):
        os.abort()


class NaNMassMatrix(_Gravity):
    def mass_matrix(self, chain, q):
        return np.full((q.shape[0], chain.dof, chain.dof), np.nan)


class HangsInMassMatrix(_Gravity):
    def mass_matrix(self, chain, q):
        time.sleep(60)


class SegfaultInConstructor(_Gravity):
    def __init__(self, chain):
        ctypes.string_at(0)

    def mass_matrix(self, chain, q):
        return engine.mass_matrix(chain, q)


def _statuses(path):
    rep = json.loads(path.read_text())
    return {k: (e["status"], e.get("reason")) for k, e in rep["quantities"].items()}


@pytest.mark.parametrize(("impl", "signame"), [("SegfaultInMassMatrix", "SIGSEGV"), ("SignalSegfault", "SIGSEGV"),
                                           ("AbortInMassMatrix", "SIGABRT")])
def test_crash_in_mass_matrix_is_its_error_and_the_rest_is_written(tmp_path, impl, signame):
    rc, out, err = _run("validate", "ur5", "paper_2dof", "--samples", "8", "--isolate", "--out", str(tmp_path),
                        "--implementation", f"test_cli_isolate:{impl}")
    assert rc == 1, err
    assert "Traceback" not in err
    assert "Traceback" not in out
    assert sorted(p.name for p in tmp_path.iterdir()) == REPORTS
    for robot in ("ur5", "paper_2dof"):
        st = _statuses(tmp_path / f"{robot}.json")
        assert st["mass_matrix"] == ("error", f"killed by {signame} in mass_matrix")
        assert st["gravity_torque"] == ("passed", None)
    index = json.loads((tmp_path / "index.json").read_text())
    assert [r["failed"] for r in index["robots"]] == [["mass_matrix"], ["mass_matrix"]]


def test_nan_output_fails_without_traceback_and_every_report_is_written(tmp_path):
    rc, out, err = _run("validate", "ur5", "paper_2dof", "--samples", "6", "--isolate", "--out", str(tmp_path),
                        "--implementation", "test_cli_isolate:NaNMassMatrix")
    assert rc == 1
    assert "Traceback" not in err
    assert "Traceback" not in out
    assert sorted(p.name for p in tmp_path.iterdir()) == REPORTS
    st = _statuses(tmp_path / "ur5.json")
    assert st["mass_matrix"] == ("failed", "non-finite in 6 of 6 states")
    assert st["gravity_torque"] == ("passed", None)


def test_hang_is_ended_by_the_timeout(tmp_path):
    rc, out, err = _run("validate", "paper_2dof", "--samples", "4", "--timeout", "1", "--out", str(tmp_path),
                        "--implementation", "test_cli_isolate:HangsInMassMatrix")
    assert rc == 1, err
    st = _statuses(tmp_path / "paper_2dof.json")
    assert st["mass_matrix"] == ("error", "timed out after 1 s in mass_matrix")
    assert st["gravity_torque"][0] == "error"
    assert "not run" in st["gravity_torque"][1]


def test_crash_while_constructing_is_every_quantitys_error(tmp_path):
    rc, _, err = _run("validate", "paper_2dof", "--samples", "4", "--isolate", "--out", str(tmp_path),
                      "--implementation", "test_cli_isolate:SegfaultInConstructor")
    assert rc == 1, err
    st = _statuses(tmp_path / "paper_2dof.json")
    assert st["mass_matrix"] == st["gravity_torque"] == ("error", "killed by SIGSEGV in prepare(chain)")


def test_isolated_engine_gives_the_same_quantities_as_in_process(tmp_path):
    # One engine for both runs: under "auto" the in-process run uses the kernels this process has loaded, and
    # the isolated child computes every value in one call, on one engine for all of them.
    with engine.use_backend("compiled"):
        for flag, d in (([], "a"), (["--isolate"], "b")):
            rc, _, err = _run("validate", "paper_2dof", "--samples", "20", "--out", str(tmp_path / d), *flag)
            assert rc == 0, err
    a = json.loads((tmp_path / "a" / "paper_2dof.json").read_text())
    b = json.loads((tmp_path / "b" / "paper_2dof.json").read_text())
    assert a["quantities"] == b["quantities"]
    assert (a["settings"]["isolate"], b["settings"]["isolate"]) == (False, True)
