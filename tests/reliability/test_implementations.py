"""What an implementation does is its result: its own KeyboardInterrupt or GeneratorExit is that quantity's error
(isolated or not), the helper processes it starts end with its isolated child, and what it prints is capped."""

from __future__ import annotations

import os
import subprocess
import sys
import time

import pytest

import phasescrew as ps
from phasescrew import engine
from phasescrew._io import MAX_CAPTURED_BYTES


class _Gravity:
    def gravity_torque(self, chain, q):
        return engine.gravity_torque(chain, q)


class RaisesKeyboardInterrupt(_Gravity):
    def mass_matrix(self, chain, q):
        raise KeyboardInterrupt("the solver gave up")


class RaisesGeneratorExit(_Gravity):
    def mass_matrix(self, chain, q):
        raise GeneratorExit


@pytest.mark.parametrize("isolate", [False, True], ids=["in-process", "isolated"])
@pytest.mark.parametrize(("impl", "text"), [(RaisesKeyboardInterrupt, "KeyboardInterrupt: the solver gave up"),
                                       (RaisesGeneratorExit, "GeneratorExit")])
def test_an_interrupt_raised_by_the_implementation_is_that_quantitys_error(impl, text, isolate):
    report = ps.validate("paper_2dof", samples=4, implementation=impl(), isolate=isolate, diagnose=False,
                         quantities=["mass_matrix", "gravity_torque"])
    m = report.quantities["mass_matrix"]
    assert m.status.value == "error"
    assert text in m.reason
    assert "no signal" in m.reason
    assert report.quantities["gravity_torque"].status.value == "passed"


def test_a_real_sigint_still_interrupts_the_library_run():
    """The other half: a SIGINT that arrives while the implementation runs is an interrupt, not a result."""
    code = r"""
import os, signal, sys
import phasescrew as ps
class Slow:
    def mass_matrix(self, chain, q):
        os.kill(os.getpid(), signal.SIGINT)
        import time; time.sleep(5)
try:
    ps.validate("paper_2dof", samples=2, implementation=Slow(), diagnose=False, quantities=["mass_matrix"])
except KeyboardInterrupt:
    print("interrupted")
else:
    print("not interrupted")
"""
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                         env={**os.environ, "PHASESCREW_BACKEND": "numpy"})
    assert run.stdout.strip() == "interrupted", run.stderr[-2000:]


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as f:          # a zombie is gone for our purpose
        return f.read().split(")")[-1].split()[0] != "Z"


class StartsHelperThenHangs(_Gravity):
    def __init__(self, pidfile):
        self.pidfile = pidfile

    def mass_matrix(self, chain, q):
        helper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)"])
        with open(self.pidfile, "w") as f:
            f.write(str(helper.pid))
        time.sleep(120)


class StartsHelperThenSegfaults(StartsHelperThenHangs):
    def mass_matrix(self, chain, q):
        helper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)"])
        with open(self.pidfile, "w") as f:
            f.write(str(helper.pid))
        import ctypes
        ctypes.string_at(0)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="/proc")
@pytest.mark.parametrize(("impl", "why"), [(StartsHelperThenHangs, "timed out"), (StartsHelperThenSegfaults, "SIGSEGV")])
def test_an_isolated_implementations_helper_process_ends_with_it(tmp_path, impl, why):
    pidfile = tmp_path / "helper.pid"
    report = ps.validate("paper_2dof", samples=2, implementation=impl(str(pidfile)), isolate=True, timeout=8,
                         diagnose=False, quantities=["mass_matrix", "gravity_torque"])
    assert why in report.quantities["mass_matrix"].reason
    pid = int(pidfile.read_text())
    deadline = time.monotonic() + 5
    while _alive(pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _alive(pid), "the implementation's helper process outlived its isolated child"


class PrintsALot(_Gravity):
    def mass_matrix(self, chain, q):
        os.write(1, b"x" * (3 * 2**20) + b"\n")           # one 3 MB line (at the C level, as libraries print)
        os.write(2, b"short line\n" * 20000)
        return engine.mass_matrix(chain, q)


def test_what_an_isolated_implementation_prints_is_capped_and_counted():
    report = ps.validate("paper_2dof", samples=2, implementation=PrintsALot(), isolate=True, diagnose=False,
                         quantities=["mass_matrix"])
    notes = " ".join(report.diagnostics["notes"])
    assert "more characters" in notes                       # the 3 MB line cut
    assert len(notes) < MAX_CAPTURED_BYTES
    assert report.quantities["mass_matrix"].status.value == "passed"


def test_read_capped_keeps_the_first_bytes_and_counts_the_rest(tmp_path):
    from phasescrew._io import capped_lines, read_capped
    path = tmp_path / "log"
    path.write_bytes(b"a" * 100 + b"\n" + b"b" * (MAX_CAPTURED_BYTES * 3))
    with open(path, "rb") as fh:
        text, dropped = read_capped(fh)
    assert len(text.encode()) == MAX_CAPTURED_BYTES
    assert dropped == 101 + MAX_CAPTURED_BYTES * 3 - MAX_CAPTURED_BYTES
    lines = capped_lines(text, dropped)
    assert lines[0] == "a" * 100
    assert "more characters" in lines[1]
    assert f"{dropped} more bytes" in lines[-1]
