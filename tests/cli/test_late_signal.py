"""A signal that arrives after the run is over (while the interpreter shuts down) leaves its exit code alone."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import pytest


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_after_the_last_line_does_not_kill_the_finished_run(tmp_path, signum):
    proc = subprocess.Popen([sys.executable, "-m", "phasescrew", "validate", "paper_1dof", "--samples", "20",
                             "--out", str(tmp_path)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        for line in proc.stdout:
            if "reports in" in line:                  # the last line: the work is done, shutdown follows
                time.sleep(0.03)
                proc.send_signal(signum)
                break
        assert proc.wait(timeout=60) == 0, proc.stderr.read()
    finally:
        proc.kill()
        proc.wait()
    assert (tmp_path / "paper_1dof.json").exists()
