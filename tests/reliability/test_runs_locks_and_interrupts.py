"""Runs that stay apart: ``conformance --out`` takes validate's folder lock (a second run on the folder says so in
one line and exits 2); a KeyboardInterrupt or GeneratorExit raised by an implementation's ``prepare`` is that
implementation's error (in process and isolated), while a real SIGINT in ``prepare`` still interrupts."""

from __future__ import annotations

import io
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import phasescrew as ps
from phasescrew import engine
from phasescrew.cli import main
from phasescrew.errors import ImplementationError

SRC = str(Path(ps.__file__).resolve().parents[1])


def _run(*argv):
    out, err = io.StringIO(), io.StringIO()
    rc = main(list(argv), stdout=out, stderr=err)
    return rc, out.getvalue(), err.getvalue()


def _holder(folder: Path) -> subprocess.Popen:
    """Another process holding ``folder``'s lock (the one ``validate --out`` takes) until killed."""
    proc = subprocess.Popen([sys.executable, "-c", (
        "import time; from phasescrew._io import folder_lock\n"
        f"with folder_lock({str(folder)!r}):\n    print('held', flush=True); time.sleep(120)")],
        stdout=subprocess.PIPE, text=True, env={**os.environ, "PYTHONPATH": SRC})
    assert proc.stdout.readline().strip() == "held"
    return proc


def test_conformance_on_a_folder_another_run_is_writing_exits_2_in_one_line_and_writes_nothing(tmp_path):
    out = tmp_path / "m"
    holder = _holder(out)
    try:
        for extra in ([], ["--corpus"]):
            argv = ["conformance", "--peers", "phasescrew", "--samples", "2", "--out", str(out), *extra]
            if not extra:
                argv.insert(1, "paper_2dof")
            rc, stdout, err = _run(*argv)
            assert rc == 2, (stdout, err)
            lines = err.strip().splitlines()
            assert len(lines) == 1, err
            assert "is writing into" in lines[0], err
            assert str(out) in lines[0], err
            assert list(out.iterdir()) == []
    finally:
        holder.kill()
        holder.wait()


def test_conformance_releases_the_folder_lock_so_the_next_run_writes(tmp_path):
    out = tmp_path / "m"
    rc, _, err = _run("conformance", "paper_2dof", "--peers", "phasescrew", "--samples", "2", "--no-isolate",
                      "--out", str(out))
    assert rc == 0, err
    assert (out / "conformance.json").is_file()
    rc, _, err = _run("validate", "paper_2dof", "--samples", "2", "--out", str(out))   # the same lock, free again
    assert rc == 0, err


class _Gravity:
    def gravity_torque(self, chain, q):
        return engine.gravity_torque(chain, q)


class PrepareRaisesKeyboardInterrupt(_Gravity):
    def prepare(self, chain):
        raise KeyboardInterrupt("the licence server said no")


class PrepareRaisesGeneratorExit(_Gravity):
    def prepare(self, chain):
        raise GeneratorExit


@pytest.mark.parametrize("isolate", [False, True], ids=["in-process", "isolated"])
@pytest.mark.parametrize(("impl", "text"), [(PrepareRaisesKeyboardInterrupt, "KeyboardInterrupt: the licence server said no"),
                                       (PrepareRaisesGeneratorExit, "GeneratorExit")])
def test_an_interrupt_raised_in_prepare_is_the_implementations_error_not_ctrl_c(impl, text, isolate):
    with pytest.raises(ImplementationError) as caught:
        ps.validate("paper_2dof", samples=2, implementation=impl(), isolate=isolate, diagnose=False,
                    quantities=["gravity_torque"])
    message = str(caught.value)
    assert "prepare(chain) failed" in message
    assert text in message
    assert "no signal came" in message


def test_the_cli_reports_an_interrupt_raised_in_prepare_in_one_line_with_exit_2(tmp_path, monkeypatch):
    (tmp_path / "prep_interrupts.py").write_text(textwrap.dedent("""
        from phasescrew import engine
        def prepare(chain):
            raise KeyboardInterrupt("the licence server said no")
        def gravity_torque(chain, q):
            return engine.gravity_torque(chain, q)
    """))
    monkeypatch.syspath_prepend(str(tmp_path))
    rc, _, err = _run("validate", "paper_2dof", "--samples", "2", "--implementation", "prep_interrupts",
                      "--out", str(tmp_path / "r"))
    assert rc == 2, err                                       # not 130: no signal came
    assert len(err.strip().splitlines()) == 1
    assert "KeyboardInterrupt" in err
    assert "no signal came" in err


def test_a_real_sigint_during_prepare_still_interrupts_the_library_run():
    code = textwrap.dedent("""
        import os, signal, time
        import phasescrew as ps
        class Slow:
            def prepare(self, chain):
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(5)
            def gravity_torque(self, chain, q):
                return q
        try:
            ps.validate("paper_2dof", samples=2, implementation=Slow(), diagnose=False, quantities=["gravity_torque"])
        except KeyboardInterrupt:
            print("interrupted")
        else:
            print("not interrupted")
    """)
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                         env={**os.environ, "PYTHONPATH": SRC, "PHASESCREW_BACKEND": "numpy"})
    assert run.stdout.strip() == "interrupted", run.stderr[-2000:]


# --------------------------------------------------------------------------- helpers in a session of their own

def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:           # a zombie is gone for our purpose
            return f.read().rsplit(")", 1)[-1].split()[0] != "Z"
    except OSError:
        return False


class StartsSessionHelpersThenHangs(_Gravity):
    """Starts two ``sleep 60`` in sessions of their own (out of the child's process group), one with the
    environment it inherits and one with a fresh one (no mark: found by its parent chain), then hangs."""

    def __init__(self, pidfile):
        self.pidfile = pidfile

    def _start(self):
        helpers = [subprocess.Popen(["sleep", "60"], start_new_session=True, env=env)
                   for env in (None, {"PATH": "/usr/bin:/bin"})]
        with open(self.pidfile, "w") as f:
            f.write(" ".join(str(h.pid) for h in helpers))

    def mass_matrix(self, chain, q):
        self._start()
        import time
        time.sleep(60)


class StartsSessionHelpersThenSegfaults(StartsSessionHelpersThenHangs):
    def mass_matrix(self, chain, q):
        self._start()
        import ctypes
        ctypes.string_at(0)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="/proc, prctl")
@pytest.mark.parametrize(("impl", "why", "marked"), [(StartsSessionHelpersThenHangs, "timed out", 2),
                                             (StartsSessionHelpersThenSegfaults, "SIGSEGV", 1)])
def test_a_helper_in_a_session_of_its_own_ends_with_the_isolated_implementation(tmp_path, impl, why, marked):
    """A hang: both helpers end (the mark, and the parent chain of the living child). A crash: the helper with
    the inherited environment ends (the mark); the one with a fresh environment has lost its parent with the
    child, so nothing leads to it (the documented limit), and the test ends it."""
    pidfile = tmp_path / "helper.pid"
    report = ps.validate("paper_2dof", samples=2, implementation=impl(str(pidfile)), isolate=True, timeout=4,
                         diagnose=False, quantities=["mass_matrix"])
    assert why in report.quantities["mass_matrix"].reason
    pids = [int(x) for x in pidfile.read_text().split()]
    try:
        for pid in pids[:marked]:
            assert not _alive(pid), "a helper in its own session outlived the isolated implementation"
    finally:
        for pid in pids:
            if _alive(pid):
                os.kill(pid, 9)


def test_kill_descendants_spares_processes_without_the_mark_or_the_ancestry():
    from phasescrew._proc.child import kill_descendants
    bystander = subprocess.Popen(["sleep", "30"], start_new_session=True)
    try:
        assert kill_descendants(1 << 22, "not-a-mark-anyone-has") == 0    # no such process, nobody marked
        assert bystander.poll() is None
    finally:
        bystander.kill()
        bystander.wait()
